/*
 * routes_skulls_read.c — GET /v1/skulls (paged, filtered) and GET /v1/skulls/{id}/mesh
 * (the original upload, byte for byte, with its SHA-256 in a header).
 */
#include "routes.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

#define LIST_DEFAULT 50
#define LIST_MAX 1000

typedef struct {
    skull_filter f;
    int64_t after;
    int limit;
    skull_record *rows;
    int count;
    int64_t next, total;
} list_ctx;

static int parse_int(const char *key, const char *v, long long lo, long long hi, long long *out,
                     swkdd_error *e)
{
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || errno == ERANGE || x < lo || x > hi) /* no clamped overflow */
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s=%.40s: not an integer in [%lld, %lld]",
                             key, v, lo, hi);
    *out = x;
    return 0;
}

static int list_query(http_request *r, list_ctx *l, swkdd_error *e)
{
    static const char *const allowed[] = {"limit", "cursor", "sex", "tag", "label_prefix",
                                          "population", "case_number", NULL};
    if (query_check(r, allowed, NULL, e) < 0)
        return -1;
    long long x;
    l->limit = LIST_DEFAULT;
    const char *v;
    if ((v = http_query(r, "limit"))) {
        if (parse_int("limit", v, 1, LIST_MAX, &x, e) < 0)
            return -1;
        l->limit = (int)x;
    }
    if ((v = http_query(r, "cursor"))) {
        if (parse_int("cursor", v, 0, INT64_MAX, &x, e) < 0)
            return -1;
        l->after = x;
    }
    if ((v = http_query(r, "sex"))) {
        static const char *const sexes[] = {"female", "male", "unknown"};
        l->f.sex = NULL;
        for (int i = 0; i < 3; i++)
            if (!strcmp(v, sexes[i]))
                l->f.sex = sexes[i];
        if (!l->f.sex)
            return app_error_set(e, APP_ERR_BAD_REQUEST, "sex=%.40s: not female, male or unknown", v);
    }
    l->f.tag = http_query(r, "tag");
    l->f.label_prefix = http_query(r, "label_prefix");
    l->f.population = http_query(r, "population");
    l->f.case_number = http_query(r, "case_number");
    return 0;
}

http_result route_skulls_list(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    list_ctx l;
    memset(&l, 0, sizeof l);
    if (list_query(r, &l, &e) < 0 ||
        registry_list(s->reg, &l.f, l.after, l.limit, &l.rows, &l.count, &l.next, &l.total,
                      &e) < 0) {
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    json_t *items = json_array();
    for (int i = 0; i < l.count; i++) {
        json_array_append_new(items, record_to_json(&l.rows[i], 0));
        record_free(&l.rows[i]);
    }
    free(l.rows);
    char next[32];
    snprintf(next, sizeof next, "%lld", (long long)l.next);
    http_json(r, 200, json_pack("{s:o, s:o, s:I}", "skulls", items, "next_cursor",
                                l.next ? json_string(next) : json_null(), "total",
                                (json_int_t)l.total));
    return HTTP_DONE;
}

typedef struct {
    const char *id;
    void *bytes;
    size_t size;
    skull_record rec;
} mesh_ctx;

static const char *mesh_content_type(const char *format)
{
    if (!format)
        return "application/octet-stream";
    if (!strcmp(format, "stl")) return "model/stl";
    if (!strcmp(format, "obj")) return "model/obj";
    if (!strcmp(format, "ply")) return "model/ply";
    if (!strcmp(format, "off")) return "model/off";
    return "application/octet-stream";
}

/* The download name: the original file's base name without characters that could
 * break the header, else id.format. */
static void download_name(const skull_record *rec, char *out, size_t size)
{
    const char *base = rec->mesh_name ? strrchr(rec->mesh_name, '/') : NULL;
    base = base ? base + 1 : rec->mesh_name;
    size_t n = 0;
    for (const char *p = base; p && *p && n + 1 < size; p++)
        out[n++] = (*p >= 0x20 && *p < 0x7f && *p != '"' && *p != '\\') ? *p : '_';
    out[n] = 0;
    if (!n)
        snprintf(out, size, "%s.%s", rec->id, rec->mesh_format ? rec->mesh_format : "bin");
}

http_result route_skulls_mesh(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    mesh_ctx m;
    memset(&m, 0, sizeof m);
    m.id = http_param(r);
    int found = 0;
    if (query_check(r, NULL, NULL, &e) < 0 ||
        (id_valid(m.id) &&
         (found = registry_get_original(s->reg, m.id, &m.rec, &m.bytes, &m.size, &e)) < 0)) {
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    if (!found) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    if (!m.bytes) {
        http_fail(r, APP_ERR_NO_ORIGINAL,
                  "this record was enrolled from a descriptor; no original mesh is stored", NULL);
    } else {
        char name[200], disposition[256];
        download_name(&m.rec, name, sizeof name);
        snprintf(disposition, sizeof disposition, "attachment; filename=\"%s\"", name);
        http_add_header(r, "Content-Disposition", disposition);
        if (m.rec.mesh_sha256) {
            http_add_header(r, "X-Content-SHA256", m.rec.mesh_sha256);
            http_audit_set(r, "mesh_sha256", json_string(m.rec.mesh_sha256)); /* what left */
        }
        http_bytes(r, 200, mesh_content_type(m.rec.mesh_format), m.bytes, m.size);
    }
    record_free(&m.rec);
    return HTTP_DONE;
}
