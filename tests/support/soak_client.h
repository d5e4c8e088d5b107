/*
 * soak_client.h — one soak client: its operations, its mix and its loop (see soak.h).
 *
 * Every answer is checked against what the client knows, not only by status: a search
 * with the exact descriptor of one of its live records must rank that record first, a
 * search by id must leave the record itself out, a GET must show the label of the last
 * acknowledged PATCH. Contradictions are counted as wrong answers and fail the test.
 */
#ifndef SWKDD_SOAK_CLIENT_H
#define SWKDD_SOAK_CLIENT_H

static inline soak_rec *soak_add(soak_client *c)
{
    if (c->nrecs == c->caprecs) {
        size_t cap = c->caprecs ? 2 * c->caprecs : 256;
        soak_rec *p = realloc(c->recs, cap * sizeof *p);
        if (!p)
            return NULL;
        c->recs = p;
        c->caprecs = cap;
    }
    soak_rec *r = &c->recs[c->nrecs++];
    memset(r, 0, sizeof *r);
    return r;
}

/* A random live record of this client, NULL when none. */
static inline soak_rec *soak_pick_live(soak_client *c, int descriptor_only)
{
    if (!c->live)
        return NULL;
    for (int tries = 0; tries < 64; tries++) {
        soak_rec *r = &c->recs[(size_t)(soak_uniform(&c->rng) * (double)c->nrecs) % c->nrecs];
        if (r->state == REC_LIVE && (!descriptor_only || r->kind == KIND_DESC))
            return r;
    }
    for (size_t i = c->nrecs; i-- > 0;) /* recent records first */
        if (c->recs[i].state == REC_LIVE && (!descriptor_only || c->recs[i].kind == KIND_DESC))
            return &c->recs[i];
    return NULL;
}

static inline char *soak_descriptor_body(uint64_t seed, const char *label, int as_query)
{
    swkdd_descriptor *d = soak_descriptor(seed);
    json_t *o = d ? descriptor_to_json(d, NULL, NULL, 0) : NULL;
    swkdd_descriptor_free(d);
    if (!o)
        return NULL;
    if (as_query)
        o = json_pack("{s:o, s:i}", "descriptor", o, "k", 5);
    else
        json_object_set_new(o, "metadata", json_pack("{s:s, s:s, s:[s]}", "label", label,
                                                     "sex", "unknown", "tags", "soak"));
    char *text = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    return text;
}

static inline void soak_enrol(soak_client *c, int kind, int counted)
{
    uint64_t seed = soak_mix(c->rng ^ ((uint64_t)c->index << 48) ^ (uint64_t)c->nrecs);
    soak_rec probe = {.seed = seed, .kind = kind};
    char label[80], path[200], *body;
    size_t len = 0;
    soak_label(&probe, label, sizeof label);
    const char *ctype;
    if (kind == KIND_DESC) {
        body = soak_descriptor_body(seed, label, 0);
        len = body ? strlen(body) : 0;
        ctype = "application/json";
        snprintf(path, sizeof path, "/v1/skulls");
    } else {
        body = soak_mesh_bytes(c->s, kind, seed, &len);
        ctype = kind == KIND_SKULL ? "model/stl" : "model/obj";
        char *q = curl_easy_escape(c->curl, label, 0);
        snprintf(path, sizeof path, "/v1/skulls?label=%s&sex=unknown&tags=soak&name=%s", q,
                 kind == KIND_SKULL ? "skull.stl" : "sphere.obj");
        curl_free(q);
    }
    if (!body)
        return;
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "POST", path, ctype, body, len, &r);
    int op = kind == KIND_DESC ? OP_ENROL_DESC : OP_ENROL_MESH;
    if (counted ? soak_count(c, op, 201, &r, harness_now_ms() - t) : r.status == 201) {
        json_t *j = resp_json(&r);
        const char *id = json_string_value(json_object_get(j, "id"));
        soak_rec *rec = id ? soak_add(c) : NULL;
        if (rec) {
            *rec = probe;
            snprintf(rec->id, sizeof rec->id, "%s", id);
            c->live++;
        } else {
            soak_problem(c, "enrol: 201 without an id: %.200s", soak_body(&r));
        }
        json_decref(j);
    } else if (r.status == 0) {
        c->unsure_enrols++;
    } else if (!counted) {
        soak_problem(c, "preload enrolment failed %ld: %.200s", r.status, soak_body(&r));
    }
    http_resp_free(&r);
    free(body);
}

static inline void soak_search(soak_client *c, int op)
{
    soak_rec *own = op == OP_SEARCH_DESC ? NULL : soak_pick_live(c, op == OP_SEARCH_OWN);
    if (op != OP_SEARCH_DESC && !own)
        return;
    char *body;
    if (op == OP_SEARCH_ID) {
        json_t *o = json_pack("{s:s, s:i}", "id", own->id, "k", 5);
        body = json_dumps(o, JSON_COMPACT);
        json_decref(o);
    } else {
        body = soak_descriptor_body(own ? own->seed : soak_mix(c->rng + 7) ^ 0x5eed, NULL, 1);
    }
    if (!body)
        return;
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    if (soak_count(c, op, 200, &r, harness_now_ms() - t)) {
        json_t *j = resp_json(&r), *res = json_object_get(j, "results");
        const char *first = json_string_value(json_object_get(json_array_get(res, 0), "id"));
        if (!json_is_array(res))
            soak_problem(c, "%s: no results array: %.200s", SOAK_OP_NAMES[op], soak_body(&r));
        else if (op == OP_SEARCH_OWN && (!first || strcmp(first, own->id)))
            soak_problem(c, "search: the exact descriptor of %s did not rank it first: %.200s",
                         own->id, soak_body(&r));
        else if (op == OP_SEARCH_ID)
            for (size_t i = 0; i < json_array_size(res); i++)
                if (!strcmp(json_string_value(json_object_get(json_array_get(res, i), "id")) ?: "",
                            own->id))
                    soak_problem(c, "search by id %s returned the query itself: %.200s",
                                 own->id, soak_body(&r));
        json_decref(j);
    }
    http_resp_free(&r);
    free(body);
}

static inline void soak_get(soak_client *c)
{
    soak_rec *own = soak_pick_live(c, 0);
    if (!own)
        return;
    char path[96], label[80];
    snprintf(path, sizeof path, "/v1/skulls/%s", own->id);
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "GET", path, NULL, NULL, 0, &r);
    if (soak_count(c, OP_GET, 200, &r, harness_now_ms() - t) && own->patches >= 0) {
        json_t *j = resp_json(&r);
        soak_label(own, label, sizeof label);
        if (strcmp(json_string_value(json_object_get(j, "label")) ?: "", label))
            soak_problem(c, "get %s: not the label of the last acknowledged patch (%s): %.200s",
                         own->id, label, soak_body(&r));
        json_decref(j);
    }
    http_resp_free(&r);
}

static inline void soak_list(soak_client *c)
{
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "GET", "/v1/skulls?limit=20&tag=soak", NULL, NULL, 0, &r);
    if (soak_count(c, OP_LIST, 200, &r, harness_now_ms() - t)) {
        json_t *j = resp_json(&r);
        if (!json_is_array(json_object_get(j, "skulls")))
            soak_problem(c, "list: no skulls array: %.200s", soak_body(&r));
        json_decref(j);
    }
    http_resp_free(&r);
}

static inline void soak_patch(soak_client *c)
{
    soak_rec *own = soak_pick_live(c, 0);
    if (!own || own->patches < 0)
        return;
    soak_rec next = *own;
    next.patches++;
    char label[80], path[96];
    soak_label(&next, label, sizeof label);
    json_t *o = json_pack("{s:s, s:s}", "label", label, "notes", "edited under load");
    char *body = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    snprintf(path, sizeof path, "/v1/skulls/%s", own->id);
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "PATCH", path, "application/json", body, strlen(body), &r);
    if (soak_count(c, OP_PATCH, 200, &r, harness_now_ms() - t))
        own->patches++;
    else if (r.status == 0)
        own->patches = -1; /* applied or not: unknown */
    http_resp_free(&r);
    free(body);
}

static inline void soak_delete(soak_client *c)
{
    soak_rec *own = soak_pick_live(c, 0);
    if (!own)
        return;
    char path[96];
    snprintf(path, sizeof path, "/v1/skulls/%s", own->id);
    http_resp r;
    double t = harness_now_ms();
    soak_http(c, "DELETE", path, NULL, NULL, 0, &r);
    if (soak_count(c, OP_DELETE, 204, &r, harness_now_ms() - t)) {
        own->state = REC_DELETED;
        c->live--;
    } else if (r.status == 0) {
        own->state = REC_UNSURE;
        c->live--;
    }
    http_resp_free(&r);
}

/* One operation of the mix. Writes keep the client near per_client live records. */
static inline void soak_step(soak_client *c)
{
    double u = soak_uniform(&c->rng);
    if (u < 0.18)
        soak_search(c, OP_SEARCH_DESC);
    else if (u < 0.30)
        soak_search(c, OP_SEARCH_OWN);
    else if (u < 0.44)
        soak_search(c, OP_SEARCH_ID);
    else if (u < 0.54)
        soak_get(c);
    else if (u < 0.56)
        soak_list(c);
    else if (u < 0.66)
        soak_patch(c);
    else {
        int target = c->s->cfg.per_client;
        int enrol = c->live < target || (c->live == target && soak_uniform(&c->rng) < 0.5);
        if (!enrol) {
            soak_delete(c);
            return;
        }
        double k = soak_uniform(&c->rng);
        int kind = k < 0.85 ? KIND_DESC : (k < 0.97 || !c->s->skull) ? KIND_SPHERE : KIND_SKULL;
        soak_enrol(c, kind, 1);
    }
}

/* n mesh enrolments at once, far more than workers + queue: some must meet 503. */
static inline void soak_burst(soak_client *c, int n)
{
    http_req_spec req[64];
    http_resp resp[64];
    soak_rec probe[64];
    char *body[64], path[64][200], label[80];
    n = n > 64 ? 64 : n;
    for (int i = 0; i < n; i++) {
        size_t len = 0;
        probe[i] = (soak_rec){.seed = soak_mix(c->rng + (uint64_t)i), .kind = KIND_SPHERE};
        soak_label(&probe[i], label, sizeof label);
        body[i] = soak_mesh_bytes(c->s, KIND_SPHERE, probe[i].seed, &len);
        *strchr(label, ' ') = '+'; /* "soak HEX": the only character to escape */
        snprintf(path[i], sizeof path[i], "/v1/skulls?label=%s&tags=soak&name=burst.obj", label);
        req[i] = (http_req_spec){"POST", path[i], "model/obj", body[i], len};
    }
    double t = harness_now_ms();
    http_many(c->s->d, req, resp, n);
    for (int i = 0; i < n; i++) {
        if (soak_count(c, OP_ENROL_BURST, 201, &resp[i], harness_now_ms() - t)) {
            json_t *j = resp_json(&resp[i]);
            soak_rec *rec = soak_add(c);
            if (rec && json_string_value(json_object_get(j, "id"))) {
                *rec = probe[i];
                snprintf(rec->id, sizeof rec->id, "%s", json_string_value(json_object_get(j, "id")));
                c->live++;
            }
            json_decref(j);
        } else if (resp[i].status == 0) {
            c->unsure_enrols++;
        }
        http_resp_free(&resp[i]);
        free(body[i]);
    }
}

static inline void *soak_client_main(void *arg)
{
    soak_client *c = arg;
    c->curl = curl_easy_init();
    for (int i = 0; i < c->s->cfg.per_client; i++) /* preload: not timed */
        soak_enrol(c, KIND_DESC, 0);
    pthread_barrier_wait(&c->s->start);
    pthread_barrier_wait(&c->s->go);
    for (long n = 0; n < 100000000L && !atomic_load(&c->s->stop); n++) {
        if (harness_now_ms() >= c->s->deadline)
            break;
        soak_step(c);
    }
    return NULL;
}

#endif
