/*
 * routes_preview.c — what the intranet page draws, so that no original mesh (up to the
 * upload limit, 256 MB) is ever pushed into a browser:
 *   GET  /v1/skulls/{id}/preview    the record's simplified mesh (binary PLY)
 *   GET  /v1/skulls/{id}/thumbnail  its thumbnail (PNG)
 *   POST /v1/preview                a mesh sent in the body (the search query) → its
 *                                   simplified copy, nothing stored
 *
 * A record's pair is made on the compute pool at its first request, from the stored
 * original, and kept in skull_previews (preview.h); later requests are a read on the HTTP
 * thread. Both answers are for a mesh that never changes under its id, so they may be
 * cached privately. Reading them is not audited: a preview is a simplified picture, not
 * the evidence file (GET /v1/skulls/{id}/mesh, the export, is).
 */
#include "routes.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "preview.h"

typedef struct {
    server *srv;
    http_request *req;
    char id[SKULL_ID_SIZE];
    int which;        /* PREVIEW_PLY / PREVIEW_PNG */
    upload u;         /* POST /v1/preview */
    size_t max_faces;
} preview_task;

typedef struct {
    const char *id;
    int which;
    void *bytes;
    size_t size;
    skull_record rec;
} preview_read;

static void answer_blob(http_request *r, int which, void *bytes, size_t size)
{
    http_add_header(r, "Cache-Control", "private, max-age=86400");
    http_bytes(r, 200, which == PREVIEW_PNG ? "image/png" : "model/ply", bytes, size);
}

/* Keeps the pair; a failure (a full disk) only costs making it again next time. */
static void cache_store(server *s, const char *id, const preview *pv)
{
    swkdd_error e = {0};
    store *st = registry_store(s->reg);
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, &e);
    if (rc == 0 && (rc = store_preview_put(w, id, pv, &e)) == 0)
        rc = store_commit(w, &e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    if (rc < 0)
        log_event(s->log, LOG_WARN, "preview not cached",
                  json_pack("{s:s, s:s}", "id", id, "error", e.text));
}

static void record_preview_run(void *arg)
{
    preview_task *t = arg;
    http_request *r = t->req;
    swkdd_error e = {0};
    preview_read p = {.id = t->id};
    preview pv = {0};
    int found = registry_get_original(t->srv->reg, p.id, &p.rec, &p.bytes, &p.size, &e);
    if (found < 0)
        http_error(r, &e, NULL);
    else if (!found)
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
    else if (!p.bytes)
        http_fail(r, APP_ERR_NO_ORIGINAL,
                  "this record was enrolled from a descriptor; there is no mesh to preview", NULL);
    else if (preview_build(p.bytes, p.size, swkdd_format_from_name(p.rec.mesh_format),
                           &t->srv->cfg.limits, PREVIEW_DEFAULT_FACES, 1, &pv, &e) < 0)
        http_error(r, &e, NULL);
    else {
        cache_store(t->srv, t->id, &pv);
        answer_blob(r, t->which, t->which == PREVIEW_PNG ? (void *)pv.png : (void *)pv.ply,
                    t->which == PREVIEW_PNG ? pv.png_size : pv.ply_size);
        if (t->which == PREVIEW_PNG)
            pv.png = NULL; /* the response owns it */
        else
            pv.ply = NULL;
    }
    preview_free(&pv);
    free(p.bytes);
    if (found > 0)
        record_free(&p.rec);
    free(t);
    http_complete(r);
}

static http_result record_preview(server *s, http_request *r, int which)
{
    swkdd_error e = {0};
    preview_read p = {.id = http_param(r), .which = which};
    int found = 0;
    if (query_check(r, NULL, NULL, &e) < 0 ||
        (id_valid(p.id) &&
         (found = registry_get_preview(s->reg, p.id, p.which, &p.bytes, &p.size, &e)) < 0)) {
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    if (!id_valid(p.id)) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    if (found) {
        answer_blob(r, which, p.bytes, p.size);
        return HTTP_DONE;
    }
    preview_task *t = calloc(1, sizeof *t);
    if (!t) {
        http_fail(r, SWKDD_ERR_NOMEM, "out of memory", NULL);
        return HTTP_DONE;
    }
    *t = (preview_task){.srv = s, .req = r, .which = which};
    snprintf(t->id, sizeof t->id, "%s", p.id);
    if (defer_compute(s, r, record_preview_run, t) == 0)
        return HTTP_DEFERRED;
    free(t);
    return HTTP_DONE;
}

http_result route_skull_preview(void *ctx, http_request *r)
{
    return record_preview(ctx, r, PREVIEW_PLY);
}

http_result route_skull_thumbnail(void *ctx, http_request *r)
{
    return record_preview(ctx, r, PREVIEW_PNG);
}

static void count_header(http_request *r, const char *name, size_t n)
{
    char text[32];
    snprintf(text, sizeof text, "%zu", n);
    http_add_header(r, name, text);
}

static void query_preview_run(void *arg)
{
    preview_task *t = arg;
    http_request *r = t->req;
    swkdd_error e = {0};
    preview pv = {0};
    if (preview_build(t->u.data, t->u.size, t->u.hint, &t->srv->cfg.limits, t->max_faces, 0,
                      &pv, &e) < 0) {
        http_error(r, &e, NULL);
    } else {
        count_header(r, "X-Preview-Vertices", pv.vertices);
        count_header(r, "X-Preview-Faces", pv.faces);
        count_header(r, "X-Source-Vertices", pv.source_vertices);
        count_header(r, "X-Source-Faces", pv.source_faces);
        http_bytes(r, 200, "model/ply", pv.ply, pv.ply_size);
        pv.ply = NULL;
    }
    preview_free(&pv);
    upload_free(&t->u);
    free(t);
    http_complete(r);
}

static int max_faces_of(http_request *r, size_t *out, swkdd_error *e)
{
    const char *v = http_query(r, "max_faces");
    *out = PREVIEW_DEFAULT_FACES;
    if (!v)
        return 0;
    char *end;
    errno = 0;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || errno == ERANGE || x < PREVIEW_MIN_FACES || x > PREVIEW_MAX_FACES)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "max_faces=%.40s: not an integer in "
                             "[%d, %d]", v, PREVIEW_MIN_FACES, PREVIEW_MAX_FACES);
    *out = (size_t)x;
    return 0;
}

http_result route_preview(void *ctx, http_request *r)
{
    server *s = ctx;
    static const char *const allowed[] = {"max_faces", "format", "name", NULL};
    swkdd_error e = {0};
    preview_task *t = calloc(1, sizeof *t);
    if (!t) {
        http_fail(r, SWKDD_ERR_NOMEM, "out of memory", NULL);
        return HTTP_DONE;
    }
    t->srv = s;
    t->req = r;
    if (query_check(r, allowed, NULL, &e) < 0 || max_faces_of(r, &t->max_faces, &e) < 0 ||
        upload_read(r, ACCEPT_MESH | ACCEPT_MULTIPART, "mesh", &t->u, &e) < 0) {
        http_error(r, &e, NULL);
    } else if (defer_compute(s, r, query_preview_run, t) == 0) {
        return HTTP_DEFERRED;
    }
    upload_free(&t->u);
    free(t);
    return HTTP_DONE;
}
