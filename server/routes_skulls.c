/*
 * routes_skulls.c — POST/GET /v1/skulls, GET/PATCH/DELETE /v1/skulls/{id},
 * GET /v1/skulls/{id}/mesh.
 *
 * Enrolment takes a mesh (raw body or the "mesh" part of a form, metadata from query
 * parameters and/or a "metadata" JSON part) or a descriptor computed elsewhere (the
 * `swkdd describe --json` object). Identical bytes are detected by SHA-256 before any
 * computation and again, race-free, by the UNIQUE constraint when the record is stored.
 */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "auth.h"
#include "descriptor_json.h"
#include "enrol.h"
#include "json_build.h"
#include "sha256.h"

typedef struct {
    server *srv;
    http_request *req;
    upload u;
    skull_meta meta;
    char sha[65];
    double queued_ms;
} enrol_task;

static void task_free(enrol_task *t)
{
    upload_free(&t->u);
    meta_free(&t->meta);
    free(t);
}

static http_result fail(http_request *r, const swkdd_error *e, json_t *detail)
{
    http_error(r, e, detail);
    return HTTP_DONE;
}

static void conflict(http_request *r, const char *existing)
{
    char msg[96];
    snprintf(msg, sizeof msg, "already enrolled as %s", existing);
    http_fail(r, APP_ERR_CONFLICT, msg, json_pack("{s:s}", "id", existing));
    http_log_field(r, "skull", json_string(existing));
    http_audit_set(r, "targets", json_pack("[s]", existing));
}

/* Answers 201 with the stored record plus how long things took. */
static void created(server *s, http_request *r, const char *id, json_t *timings, double queue_ms)
{
    swkdd_error e = {0};
    skull_record rec;
    if (registry_get_record(s->reg, id, 0, &rec, &e) != 1) {
        json_decref(timings);
        http_error(r, &e, NULL);
        return;
    }
    json_t *o = record_to_json(&rec, 0);
    record_free(&rec);
    int bad = 0;
    if (timings)
        jb_set(o, "timings_ms", timings, &bad);
    jb_set(o, "queue_ms", json_real(queue_ms), &bad);
    jb_set(o, "took_ms", json_real(http_elapsed_ms(r)), &bad);
    o = jb_done(o, bad); /* NULL: 503 out_of_memory, though the record is stored */
    char location[96];
    snprintf(location, sizeof location, "/v1/skulls/%s", id);
    http_add_header(r, "Location", location);
    http_log_field(r, "skull", json_string(id));
    http_json(r, 201, o);
}

/* The enrolment's audit warnings, {"record": [codes]}, or NULL. */
static json_t *record_warnings_audit(const swkdd_descriptor *d)
{
    json_t *list = descriptor_warnings_json(d);
    json_t *obj = NULL;
    audit_add_warnings(&obj, "record", list);
    json_decref(list);
    return obj;
}

/* The request's audit row, with the enrolment's SHA-256 and warnings, in the record's
 * transaction. */
typedef struct {
    request_audit ra;
    json_t *warned;
} upload_audit;

static int upload_audit_hook(store_conn *c, void *ctx, const char *id, const enrol_facts *f,
                             swkdd_error *e)
{
    upload_audit *u = ctx;
    json_decref(u->warned);
    u->warned = NULL;
    audit_add_warnings(&u->warned, "record", f->warnings);
    u->ra.a.mesh_sha256 = f->sha;
    u->ra.a.warnings = u->warned;
    return audit_hook(c, &u->ra.a, id, e);
}

static void enrol_run(void *arg)
{
    enrol_task *t = arg;
    server *s = t->srv;
    upload_audit audit = {0};
    request_audit_init(&audit.ra, t->req, "enrol", 201, t->meta.case_number);
    enrol_request rq = {"upload", t->u.data, t->u.size, t->u.name[0] ? t->u.name : NULL,
                        t->u.hint, &s->cfg.limits, &t->meta, t->sha, upload_audit_hook, &audit,
                        NULL, NULL};
    enrol_result res;
    enrol_mesh(s->reg, &rq, &res);
    if (res.described)
        metrics_compute(s->metrics, 0, res.compute_ms / 1000.0, res.outcome != ENROL_REJECTED);
    if (res.outcome == ENROL_STORED) {
        request_audit_written(t->req);
        created(s, t->req, res.id, json_incref(res.timings), res.started_ms - t->queued_ms);
    } else if (res.outcome == ENROL_DUPLICATE) {
        conflict(t->req, res.id);
    } else {
        http_error(t->req, &res.error, NULL);
    }
    json_decref(audit.warned);
    enrol_result_free(&res);
    http_request *r = t->req;
    task_free(t);
    http_complete(r); /* last: the request may be freed right after */
}

static const char *const DESCRIPTOR_KEYS[] = {"file", "format", "mesh", "params", "eigenvalues",
                                              "swkdd", "wkdd_cdf", "wkdd_svd", "spectrum", "timings_ms",
                                              "warnings", "metadata", NULL};

static int known_key(const char *const *keys, const char *k)
{
    for (; *keys; keys++)
        if (!strcmp(*keys, k))
            return 1;
    return 0;
}

/* POST /v1/skulls with the describe --json object: no computation, no original. */
static http_result enrol_descriptor(server *s, http_request *r, enrol_task *t)
{
    swkdd_error e = {0};
    json_t *o = t->u.json, *v;
    const char *key;
    json_object_foreach(o, key, v)
        if (!known_key(DESCRIPTOR_KEYS, key)) {
            app_error_set(&e, APP_ERR_BAD_REQUEST, "unknown field \"%.60s\" in a descriptor", key);
            return fail(r, &e, NULL);
        }
    const json_t *fmt = json_object_get(o, "format");
    if (fmt && !json_is_null(fmt) && (!json_is_string(fmt) || (strcmp(json_string_value(fmt), "obj") &&
                                         strcmp(json_string_value(fmt), "ply") &&
                                         strcmp(json_string_value(fmt), "stl") &&
                                         strcmp(json_string_value(fmt), "off")))) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "\"format\" of a descriptor: one of \"obj\", "
                      "\"ply\", \"stl\", \"off\"");
        return fail(r, &e, NULL);
    }
    skull_meta m;
    if (json_object_get(o, "metadata")) {
        if (meta_from_json(json_object_get(o, "metadata"), &m, &e) < 0 ||
            meta_apply(&t->meta, &m, &e) < 0) {
            meta_free(&m);
            return fail(r, &e, NULL);
        }
        meta_free(&m);
    }
    swkdd_descriptor *d = descriptor_from_json(o, &e);
    if (!d || registry_check_descriptor(s->reg, d, &e) < 0) {
        swkdd_descriptor_free(d);
        return fail(r, &e, NULL);
    }
    char existing[SKULL_ID_SIZE];
    int found = registry_find_descriptor(s->reg, d, existing, &e);
    if (found) {
        swkdd_descriptor_free(d);
        if (found < 0)
            return fail(r, &e, NULL);
        conflict(r, existing);
        return HTTP_DONE;
    }
    skull_new n;
    memset(&n, 0, sizeof n);
    make_id("sk_", n.id, sizeof n.id);
    n.source = "descriptor";
    n.descriptor_origin = "imported_unchecked";
    n.meta = t->meta;
    n.mesh_name = json_string_value(json_object_get(o, "file"));
    n.mesh_format = json_string_value(json_object_get(o, "format"));
    n.stats = mesh_stats_to_json(swkdd_descriptor_stats(d));
    n.descriptor = d;
    now_iso8601(n.created_at);
    request_audit ra;
    request_audit_init(&ra, r, "enrol", 201, t->meta.case_number);
    json_t *warned = record_warnings_audit(d);
    ra.a.warnings = warned;
    if (registry_enrol(s->reg, &n, audit_hook, &ra.a, existing, &e) == 0) {
        request_audit_written(r);
        created(s, r, n.id, NULL, 0);
    } else if (e.code == APP_ERR_CONFLICT)
        conflict(r, existing);
    else
        http_error(r, &e, NULL);
    json_decref(warned);
    json_decref(n.stats);
    swkdd_descriptor_free(d);
    return HTTP_DONE;
}

/* The form's "metadata" part (JSON) over the query's metadata; no other parts. */
static int form_metadata(enrol_task *t, swkdd_error *e)
{
    for (int i = 0; i < t->u.nparts; i++) {
        const multipart_part *p = &t->u.parts[i];
        if (!strcmp(p->name, "mesh"))
            continue;
        if (strcmp(p->name, "metadata"))
            return app_error_set(e, APP_ERR_BAD_REQUEST, "unknown form part \"%.60s\"", p->name);
        json_t *j = json_load_limited(p->data, p->size, &t->srv->cfg.json, "the metadata part",
                                      APP_ERR_BAD_REQUEST, e);
        if (!j)
            return -1;
        skull_meta m;
        int rc = meta_from_json(j, &m, e);
        json_decref(j);
        if (rc == 0)
            rc = meta_apply(&t->meta, &m, e);
        meta_free(&m);
        if (rc < 0)
            return -1;
    }
    return 0;
}

http_result route_skulls_create(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    enrol_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        return fail(r, &e, NULL);
    }
    t->srv = s;
    t->req = r;
    t->queued_ms = wall_ms();
    static const char *const allowed[] = {"format", "name", NULL};
    http_result res = HTTP_DONE;
    if (query_check(r, allowed, &t->meta, &e) < 0 ||
        upload_read(r, ACCEPT_MESH | ACCEPT_MULTIPART | ACCEPT_JSON, "mesh", &t->u, &e) < 0 ||
        (t->u.kind == UPLOAD_MULTIPART && form_metadata(t, &e) < 0)) {
        http_error(r, &e, NULL);
    } else if (t->u.kind == UPLOAD_JSON) {
        res = enrol_descriptor(s, r, t);
    } else {
        char existing[SKULL_ID_SIZE];
        sha256_hex(t->u.data, t->u.size, t->sha);
        http_audit_set(r, "mesh_sha256", json_string(t->sha));
        int found = registry_find_mesh(s->reg, t->sha, existing, &e);
        if (found > 0)
            conflict(r, existing);
        else if (found < 0)
            http_error(r, &e, NULL);
        else if (defer_compute(s, r, enrol_run, t) == 0)
            return HTTP_DEFERRED; /* the task owns t now */
    }
    task_free(t);
    return res;
}

http_result route_skulls_get(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    if (query_check(r, NULL, NULL, &e) < 0)
        return fail(r, &e, NULL);
    skull_record rec;
    int found = id_valid(http_param(r))
                    ? registry_get_record(s->reg, http_param(r), STORE_WITH_DESCRIPTOR, &rec, &e)
                    : 0;
    if (found < 0)
        return fail(r, &e, NULL);
    if (!found) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    http_json(r, 200, record_to_json(&rec, 1));
    record_free(&rec);
    return HTTP_DONE;
}

http_result route_skulls_patch(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    upload u;
    skull_meta patch;
    skull_record rec;
    if (query_check(r, NULL, NULL, &e) < 0 || upload_read(r, ACCEPT_JSON, NULL, &u, &e) < 0)
        return fail(r, &e, NULL);
    int rc = meta_from_json(u.json, &patch, &e);
    upload_free(&u);
    if (rc < 0)
        return fail(r, &e, NULL);
    request_audit ra;
    request_audit_init(&ra, r, "patch", 200, (patch.set & META_CASE_NUMBER) ? patch.case_number : NULL);
    rc = id_valid(http_param(r))
             ? registry_patch(s->reg, http_param(r), &patch, &rec, audit_hook, &ra.a, &e)
             : 0;
    if (rc == 1)
        request_audit_written(r);
    meta_free(&patch);
    if (rc < 0)
        return fail(r, &e, NULL);
    if (!rc) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    http_log_field(r, "skull", json_string(rec.id));
    http_json(r, 200, record_to_json(&rec, 0));
    record_free(&rec);
    return HTTP_DONE;
}

http_result route_skulls_delete(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    if (query_check(r, NULL, NULL, &e) < 0)
        return fail(r, &e, NULL);
    request_audit ra;
    request_audit_init(&ra, r, "delete", 204, NULL);
    int rc = id_valid(http_param(r)) ? registry_delete(s->reg, http_param(r), audit_hook, &ra.a, &e) : 0;
    if (rc == 1)
        request_audit_written(r);
    if (rc < 0)
        return fail(r, &e, NULL);
    if (!rc) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    http_log_field(r, "skull", json_string(http_param(r)));
    http_text(r, 204, NULL, "", 0);
    return HTTP_DONE;
}
