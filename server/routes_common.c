/*
 * routes_common.c — upload parsing, query checks, id checks and the hand-off to the
 * compute pool, shared by the route files (see routes.h; search options are
 * routes_options.c, the search itself search.c).
 *
 * Strictness is deliberate: an unknown query parameter or JSON field is a 400 that names
 * it, because a misspelt filter silently ignored would give a lab a wrong ranking.
 */
#include "routes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"

static const struct {
    const char *type;
    swkdd_format format;
} MESH_TYPES[] = {
    {"application/octet-stream", SWKDD_FORMAT_UNKNOWN}, {"text/plain", SWKDD_FORMAT_UNKNOWN},
    {"model/stl", SWKDD_FORMAT_STL}, {"model/x.stl-binary", SWKDD_FORMAT_STL},
    {"model/x.stl-ascii", SWKDD_FORMAT_STL}, {"application/sla", SWKDD_FORMAT_STL},
    {"application/vnd.ms-pki.stl", SWKDD_FORMAT_STL}, {"model/obj", SWKDD_FORMAT_OBJ},
    {"text/x-obj", SWKDD_FORMAT_OBJ}, {"model/ply", SWKDD_FORMAT_PLY},
    {"application/ply", SWKDD_FORMAT_PLY}, {"text/x-ply", SWKDD_FORMAT_PLY},
    {"model/off", SWKDD_FORMAT_OFF}, {"text/x-off", SWKDD_FORMAT_OFF},
};
#define NMESH_TYPES (sizeof MESH_TYPES / sizeof MESH_TYPES[0])

static int mesh_type(const char *type, swkdd_format *f)
{
    for (size_t i = 0; i < NMESH_TYPES; i++)
        if (!strcmp(type, MESH_TYPES[i].type)) {
            *f = MESH_TYPES[i].format;
            return 1;
        }
    return 0;
}

swkdd_format format_hint(const char *name, const char *content_type)
{
    swkdd_format f = name && *name ? swkdd_format_from_name(name) : SWKDD_FORMAT_UNKNOWN;
    char type[128];
    if (f == SWKDD_FORMAT_UNKNOWN && content_type && *content_type &&
        content_type_parse(content_type, type, sizeof type, NULL, 0) == 0)
        mesh_type(type, &f);
    return f;
}

void upload_free(upload *u)
{
    json_decref(u->json);
    memset(u, 0, sizeof *u);
}

int upload_empty(swkdd_error *e)
{
    return app_error_set(e, APP_ERR_BAD_REQUEST, "the uploaded file is empty (0 bytes)");
}

static int read_json(const server *s, const char *body, size_t size, upload *u, swkdd_error *e)
{
    u->json = json_load_limited(body, size, &s->cfg.json, "the JSON body", APP_ERR_BAD_REQUEST, e);
    if (!u->json)
        return -1;
    if (!json_is_object(u->json))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "the JSON body must be an object");
    u->kind = UPLOAD_JSON;
    return 0;
}

static int read_multipart(const char *body, size_t size, const char *boundary,
                          const char *mesh_part, upload *u, swkdd_error *e)
{
    if (!*boundary)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "multipart/form-data without a boundary");
    if (multipart_parse(body, size, boundary, u->parts, &u->nparts, e) < 0)
        return -1;
    u->kind = UPLOAD_MULTIPART;
    if (!mesh_part)
        return 0;
    const multipart_part *p = multipart_find(u->parts, u->nparts, mesh_part);
    if (!p || !p->has_filename)
        return app_error_set(e, APP_ERR_BAD_REQUEST,
                             "the form has no file part named \"%s\"", mesh_part);
    if (!p->size)
        return upload_empty(e);
    u->data = p->data;
    u->size = p->size;
    snprintf(u->name, sizeof u->name, "%s", p->filename);
    u->hint = format_hint(p->filename, p->content_type);
    return 0;
}

int upload_read(http_request *r, unsigned accept, const char *mesh_part, upload *u,
                swkdd_error *e)
{
    memset(u, 0, sizeof *u);
    size_t size;
    const char *body = http_body(r, &size);
    const char *ct = http_header(r, "Content-Type");
    char type[128], boundary[128];
    if (!ct)
        ct = "application/octet-stream";
    if (content_type_parse(ct, type, sizeof type, boundary, sizeof boundary) < 0)
        return app_error_set(e, APP_ERR_MEDIA_TYPE, "malformed Content-Type \"%.80s\"", ct);
    swkdd_format f = SWKDD_FORMAT_UNKNOWN;
    if (!strcmp(type, "application/json") && (accept & ACCEPT_JSON))
        return read_json(http_context(r), body, size, u, e);
    if (!strcmp(type, "multipart/form-data") && (accept & ACCEPT_MULTIPART))
        return read_multipart(body, size, boundary, mesh_part, u, e);
    if (!(accept & ACCEPT_MESH) || !mesh_type(type, &f))
        return app_error_set(e, APP_ERR_MEDIA_TYPE,
                             "Content-Type %.80s is not accepted here (send a mesh as "
                             "application/octet-stream or model/*%s%s)", type,
                             (accept & ACCEPT_MULTIPART) ? ", multipart/form-data" : "",
                             (accept & ACCEPT_JSON) ? " or application/json" : "");
    if (!size)
        return upload_empty(e);
    u->kind = UPLOAD_MESH;
    u->data = body;
    u->size = size;
    const char *fmt = http_query(r, "format"), *name = http_query(r, "name");
    if (name)
        snprintf(u->name, sizeof u->name, "%s", name);
    if (fmt) {
        if ((u->hint = swkdd_format_from_name(fmt)) == SWKDD_FORMAT_UNKNOWN)
            return app_error_set(e, APP_ERR_BAD_REQUEST,
                                 "format=%.40s: not one of obj, ply, stl, off", fmt);
    } else {
        u->hint = f != SWKDD_FORMAT_UNKNOWN ? f : format_hint(u->name, NULL);
    }
    return 0;
}

int query_check(http_request *r, const char *const *allowed, skull_meta *meta, swkdd_error *e)
{
    for (int i = 0; i < http_query_count(r); i++) {
        const char *k = http_query_key(r, i);
        int ok = 0;
        for (const char *const *a = allowed; a && *a && !ok; a++)
            ok = !strcmp(*a, k);
        if (ok)
            continue;
        int m = meta ? meta_set_text(meta, k, http_query_value(r, i), e) : 0;
        if (m < 0)
            return -1;
        if (m == 0)
            return app_error_set(e, APP_ERR_BAD_REQUEST, "unknown query parameter \"%.60s\"", k);
    }
    return 0;
}

int id_valid(const char *id)
{
    size_t n = strlen(id);
    if (n == 0 || n >= SKULL_ID_SIZE)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!(id[i] == '_' || id[i] == '-' || (id[i] >= '0' && id[i] <= '9') ||
              (id[i] >= 'a' && id[i] <= 'z') || (id[i] >= 'A' && id[i] <= 'Z')))
            return 0;
    return 1;
}

int defer_compute(server *s, http_request *r, pool_fn fn, void *task)
{
    swkdd_error e = {0};
    if (pool_submit(s->pool, fn, task, &e) == 0)
        return 0;
    if (e.code == APP_ERR_BUSY || e.code == APP_ERR_UNAVAILABLE) {
        char secs[16];
        int retry = pool_retry_after(s->pool);
        snprintf(secs, sizeof secs, "%d", retry);
        http_add_header(r, "Retry-After", secs);
        http_error(r, &e, json_pack("{s:i}", "retry_after", retry));
    } else {
        http_error(r, &e, NULL);
    }
    return -1;
}
