/*
 * routes_estimate.c — POST /v1/estimate: the class of a skull (sex by default) from the
 * attribute's current model (estimator.h), with its probability, the model's
 * cross-validated AUC and interval, the counts per class it stands on, and the query's
 * typicality; `atypical` when the query lies farther from the labelled skulls than the
 * model's atypical percentile of their own spread, and the answer then says so.
 *
 * The query is a mesh (raw body or the form part "mesh", described on the compute pool),
 * {"id": ...} (an enrolled record: its comparable vectors from the index; a labelled one
 * is left out of its own typicality) or {"descriptor": {...}}; attribute= as a query
 * parameter or a JSON field. 409 no_model when no model can exist (too few labelled
 * records of a class, naming the counts), 422 unknown_attribute, 503 while the first
 * model is being trained. Every answer's audit row names the model version.
 */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "estimator.h"
#include "json_build.h"
#include "descriptor_json.h"
#include "sha256.h"

typedef struct {
    server *srv;
    http_request *req;
    upload u;
    char attribute[32];
    estimator_model *model;
} estimate_task;

static void task_free(estimate_task *t)
{
    estimator_release(t->srv->est, t->model);
    upload_free(&t->u);
    free(t);
}

/* The model's facts every answer carries. */
json_t *estimate_model_json(const estimator_model *m)
{
    return json_pack("{s:s, s:I, s:s, s:f, s:f, s:f, s:[ff], s:O, s:s, s:I}", "attribute",
                     m->row.attribute, "version", (json_int_t)m->row.version, "reading",
                     m->row.reading, "C", m->row.c, "gamma", m->row.gamma, "auc", m->row.auc,
                     "auc_interval", m->row.auc_lo, m->row.auc_hi, "counts", m->counts,
                     "trained_at", m->row.trained_at, "seed", (json_int_t)m->row.seed);
}

/* The model to answer with, or the answer why there is none (0). */
static int pick_model(server *s, http_request *r, estimate_task *t)
{
    swkdd_error e = {0};
    if (!models_attribute_valid(t->attribute)) {
        app_error_set(&e, APP_ERR_UNKNOWN_ATTRIBUTE, "no model can be trained for \"%.40s\": "
                      "the attributes are sex and population", t->attribute);
        http_error(r, &e, NULL);
        return 0;
    }
    estimator_state st;
    estimator_state_get(s->est, t->attribute, &st);
    if (st.checked && st.message[0] && !st.training) {
        app_error_set(&e, APP_ERR_NO_MODEL, "%s", st.message);
        http_error(r, &e, json_pack("{s:{s:i, s:i}, s:i}", "counts", st.names[0], st.counts[0],
                                    st.names[1], st.counts[1], "min_per_class",
                                    estimator_min_per_class(s->est)));
        return 0;
    }
    t->model = estimator_current(s->est, t->attribute);
    if (!t->model && st.train_error[0]) {
        app_error_set(&e, APP_ERR_NO_MODEL, "no %s model: training failed: %.200s", t->attribute,
                      st.train_error);
        http_error(r, &e, NULL);
        return 0;
    }
    if (!t->model) {
        http_add_header(r, "Retry-After", "2");
        app_error_set(&e, APP_ERR_UNAVAILABLE, "the first %s model is being trained: try again "
                      "in a few seconds", t->attribute);
        http_error(r, &e, NULL);
        return 0;
    }
    return 1;
}

/* The index of a labelled record among the model's references, -1 when not one. */
static int reference_index(const estimator_model *m, const char *id)
{
    size_t i;
    json_t *rec;
    json_array_foreach(m->records, i, rec)
        if (id && !strcmp(json_string_value(json_array_get(rec, 0)), id))
            return (int)i;
    return -1;
}

static void answer(server *s, http_request *r, const estimator_model *m,
                   const double *const *comparable, const char *id,
                   json_t *query)
{
    (void)s;
    const model_classifier *c = m->classifier;
    double *x = malloc((size_t)c->dim * sizeof *x);
    if (!x) {
        json_decref(query);
        http_json(r, 200, NULL); /* 503 out_of_memory */
        return;
    }
    model_reading_from_comparable(comparable, c->reading, c->bins, x);
    model_estimate est;
    model_classify(c, x, reference_index(m, id), &est);
    free(x);
    const char *cls = c->class_name[est.cls];
    json_t *typ = json_pack("{s:f, s:f, s:b, s:f, s:i}", "distance", est.distance, "percentile",
                            est.percentile, "atypical", est.atypical, "atypical_percentile",
                            c->atypical_percentile, "neighbours", c->knn);
    json_t *probs = json_pack("{s:f, s:f}", c->class_name[0], 1.0 - est.p_class1, c->class_name[1],
                              est.p_class1);
    json_t *o = json_pack("{s:s, s:s, s:f, s:o, s:o, s:o, s:o, s:f}", "attribute", m->row.attribute,
                          "class", cls, "probability", est.probability, "probabilities", probs,
                          "typicality", typ, "model", estimate_model_json(m), "query", query,
                          "took_ms", http_elapsed_ms(r));
    int bad = !o;
    if (o && est.atypical) {
        char text[320];
        snprintf(text, sizeof text, "atypical: this skull lies farther from the %d labelled "
                 "skulls than %.0f %% of them lie from their own %d nearest; the model's "
                 "probability does not apply to it", c->nref, c->atypical_percentile, c->knn);
        jb_set(o, "message", json_string(text), &bad);
    }
    http_audit_set(r, "detail", json_pack("{s:s, s:I, s:s, s:f, s:b, s:f}", "attribute",
                                          m->row.attribute, "model_version",
                                          (json_int_t)m->row.version, "class", cls,
                                          "probability", est.probability, "atypical",
                                          est.atypical, "percentile", est.percentile));
    http_json(r, 200, jb_done(o, bad));
}

static void estimate_mesh_run(void *arg)
{
    estimate_task *t = arg;
    server *s = t->srv;
    swkdd_error e = {0};
    const char *data = t->u.data;
    size_t size = t->u.size;
    swkdd_format hint = t->u.hint;
    if (t->u.kind == UPLOAD_MULTIPART) {
        data = t->u.parts[0].data;
        size = t->u.parts[0].size;
        hint = format_hint(t->u.parts[0].filename, t->u.parts[0].content_type);
    }
    char sha[65];
    sha256_hex(data, size, sha);
    http_audit_set(t->req, "query_sha256", json_string(sha));
    swkdd_descriptor *d = swkdd_describe_bytes(data, size, hint, &s->cfg.limits,
                                               registry_params(s->reg), &e);
    if (!d) {
        http_error(t->req, &e, NULL);
    } else {
        int bins = swkdd_descriptor_bins(d);
        double *buf = malloc((size_t)SWKDD_VARIANT_COUNT * bins * sizeof *buf);
        const double *cv[SWKDD_VARIANT_COUNT];
        for (int v = 0; v < SWKDD_VARIANT_COUNT && buf; v++) {
            swkdd_descriptor_comparable(d, (swkdd_variant)v, buf + (size_t)v * bins);
            cv[v] = buf + (size_t)v * bins;
        }
        if (buf)
            answer(s, t->req, t->model, cv, NULL,
                   json_pack("{s:s, s:o}", "sha256", sha, "warnings", descriptor_warnings_json(d)));
        else
            http_json(t->req, 200, NULL);
        free(buf);
    }
    swkdd_descriptor_free(d);
    http_request *r = t->req;
    task_free(t);
    http_complete(r);
}

static void estimate_vectors(server *s, http_request *r, estimate_task *t, const json_t *id,
                             const json_t *desc, double (*buf)[INDEX_MAX_BINS],
                             const double *const *cv);

/* {"id"} or {"descriptor"}, and "attribute"; answered here. */
static void estimate_json(server *s, http_request *r, estimate_task *t)
{
    swkdd_error e = {0};
    const char *key;
    json_t *v;
    json_object_foreach(t->u.json, key, v) {
        if (!strcmp(key, "attribute") && json_is_string(v))
            snprintf(t->attribute, sizeof t->attribute, "%s", json_string_value(v));
        else if (strcmp(key, "id") && strcmp(key, "descriptor")) {
            app_error_set(&e, APP_ERR_BAD_REQUEST, "unknown or bad field \"%.60s\"", key);
            http_error(r, &e, NULL);
            return;
        }
    }
    const json_t *id = json_object_get(t->u.json, "id"), *desc = json_object_get(t->u.json, "descriptor");
    if (!!id == !!desc || (id && !json_is_string(id))) {
        http_fail(r, APP_ERR_BAD_REQUEST, "give exactly one of \"id\" (a string) and \"descriptor\"", NULL);
        return;
    }
    if (!pick_model(s, r, t))
        return;
    double (*buf)[INDEX_MAX_BINS] = malloc(SWKDD_VARIANT_COUNT * sizeof *buf);
    if (!buf) {
        http_json(r, 200, NULL);
        return;
    }
    const double *cv[SWKDD_VARIANT_COUNT];
    for (int k = 0; k < SWKDD_VARIANT_COUNT; k++)
        cv[k] = buf[k];
    estimate_vectors(s, r, t, id, desc, buf, cv);
    free(buf);
}

static void estimate_vectors(server *s, http_request *r, estimate_task *t, const json_t *id,
                             const json_t *desc, double (*buf)[INDEX_MAX_BINS],
                             const double *const *cv)
{
    swkdd_error e = {0};
    if (id) {
        const char *sid = json_string_value(id);
        for (int k = 0; k < SWKDD_VARIANT_COUNT; k++) {
            int found = id_valid(sid) ? skull_index_vector(registry_index(s->reg), sid, k, buf[k], &e)
                                      : 0;
            if (found < 0) {
                http_error(r, &e, NULL);
                return;
            }
            if (!found) {
                http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
                return;
            }
        }
        http_audit_set(r, "targets", json_pack("[s]", sid));
        answer(s, r, t->model, cv, sid, json_pack("{s:s}", "id", sid));
        return;
    }
    swkdd_descriptor *d = descriptor_from_json(desc, &e);
    if (!d || registry_check_descriptor(s->reg, d, &e) < 0) {
        swkdd_descriptor_free(d);
        http_error(r, &e, NULL);
        return;
    }
    for (int k = 0; k < SWKDD_VARIANT_COUNT; k++)
        swkdd_descriptor_comparable(d, (swkdd_variant)k, buf[k]);
    swkdd_descriptor_free(d);
    size_t size;
    const char *body = http_body(r, &size);
    char sha[65];
    sha256_hex(body, size, sha);
    http_audit_set(r, "query_sha256", json_string(sha));
    answer(s, r, t->model, cv, NULL, json_pack("{s:b}", "descriptor", 1));
}

http_result route_estimate(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    estimate_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    t->srv = s;
    t->req = r;
    snprintf(t->attribute, sizeof t->attribute, "sex");
    static const char *const allowed[] = {"attribute", "format", "name", NULL};
    if (query_check(r, allowed, NULL, &e) < 0) {
        http_error(r, &e, NULL);
        task_free(t);
        return HTTP_DONE;
    }
    for (int i = 0; i < http_query_count(r); i++)
        if (!strcmp(http_query_key(r, i), "attribute"))
            snprintf(t->attribute, sizeof t->attribute, "%s", http_query_value(r, i));
    if (upload_read(r, ACCEPT_MESH | ACCEPT_MULTIPART | ACCEPT_JSON, "mesh", &t->u, &e) < 0)
        http_error(r, &e, NULL);
    else if (t->u.kind == UPLOAD_JSON)
        estimate_json(s, r, t);
    else if (t->u.kind == UPLOAD_MULTIPART && t->u.nparts != 1)
        http_fail(r, APP_ERR_BAD_REQUEST, "the estimate form takes one part, \"mesh\"", NULL);
    else if (pick_model(s, r, t) && defer_compute(s, r, estimate_mesh_run, t) == 0)
        return HTTP_DEFERRED;
    task_free(t);
    return HTTP_DONE;
}
