/*
 * routes_jobs.c — POST/GET /v1/jobs, GET/DELETE /v1/jobs/{id}.
 *
 * The archive is checked on the compute pool (decompressing a large upload must not
 * hold an HTTP thread); the answer is 202 with the job, whose entries then proceed in
 * the background.
 */
#include "jobs.h"
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "auth.h"

static const char *const ARCHIVE_TYPES[] = {
    "application/x-tar", "application/tar", "application/gzip", "application/x-gzip",
    "application/x-compressed-tar", "application/x-gtar", "application/zip",
    "application/x-zip-compressed", "application/octet-stream", NULL};

typedef struct {
    server *srv;
    http_request *req;
    const char *data;
    size_t size;
    char name[MULTIPART_NAME_MAX];
    skull_meta defaults;
    upload u;
} create_task;

static void job_error(http_request *r, const swkdd_error *e)
{
    if (e->code == SWKDD_ERR_PARSE) /* the archive, not a mesh in it */
        http_fail(r, APP_ERR_ARCHIVE, e->text, NULL);
    else
        http_error(r, e, NULL);
}

static void create_run(void *arg)
{
    create_task *t = arg;
    server *s = t->srv;
    swkdd_error e = {0};
    char id[SKULL_ID_SIZE];
    request_audit ra; /* the audit row commits with the job */
    request_audit_init(&ra, t->req, "job_create", 202,
                       (t->defaults.set & META_CASE_NUMBER) ? t->defaults.case_number : NULL);
    if (jobs_create(s->jobs, t->data, t->size, t->name[0] ? t->name : NULL, &t->defaults,
                    audit_hook, &ra.a, id, &e) < 0) {
        job_error(t->req, &e);
    } else {
        request_audit_written(t->req);
        json_t *status = jobs_status(s->jobs, id, 0, &e);
        char location[96];
        snprintf(location, sizeof location, "/v1/jobs/%s", id);
        http_add_header(t->req, "Location", location);
        http_log_field(t->req, "job", json_string(id));
        if (status)
            http_json(t->req, 202, status);
        else
            http_error(t->req, &e, NULL);
    }
    http_request *r = t->req;
    meta_free(&t->defaults);
    upload_free(&t->u);
    free(t);
    http_complete(r);
}

/* The archive bytes: the raw body with an archive Content-Type, or the form's
 * "archive" file part. */
static int archive_body(http_request *r, create_task *t, swkdd_error *e)
{
    const char *ct = http_header(r, "Content-Type");
    char type[128], boundary[128];
    if (!ct || content_type_parse(ct, type, sizeof type, boundary, sizeof boundary) < 0)
        return app_error_set(e, APP_ERR_MEDIA_TYPE, "send the archive with its Content-Type "
                             "(application/x-tar, application/gzip, application/zip)");
    if (!strcmp(type, "multipart/form-data")) {
        if (upload_read(r, ACCEPT_MULTIPART, "archive", &t->u, e) < 0)
            return -1;
        if (t->u.nparts != 1)
            return app_error_set(e, APP_ERR_BAD_REQUEST, "the form takes one part, \"archive\"");
        t->data = t->u.data;
        t->size = t->u.size;
        snprintf(t->name, sizeof t->name, "%s", t->u.name);
        return 0;
    }
    int ok = 0;
    for (const char *const *a = ARCHIVE_TYPES; *a && !ok; a++)
        ok = !strcmp(type, *a);
    if (!ok)
        return app_error_set(e, APP_ERR_MEDIA_TYPE, "Content-Type %.80s is not an archive type", type);
    t->data = http_body(r, &t->size);
    if (!t->size)
        return upload_empty(e);
    const char *name = http_query(r, "name");
    if (name)
        snprintf(t->name, sizeof t->name, "%s", name);
    return 0;
}

http_result route_jobs_create(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    create_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    t->srv = s;
    t->req = r;
    meta_init(&t->defaults);
    static const char *const allowed[] = {"name", NULL};
    if (query_check(r, allowed, &t->defaults, &e) < 0 || archive_body(r, t, &e) < 0)
        http_error(r, &e, NULL);
    else if (defer_compute(s, r, create_run, t) == 0)
        return HTTP_DEFERRED;
    meta_free(&t->defaults);
    upload_free(&t->u);
    free(t);
    return HTTP_DONE;
}

http_result route_jobs_get(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    static const char *const allowed[] = {"entries", NULL};
    const char *entries = http_query(r, "entries");
    if (query_check(r, allowed, NULL, &e) < 0 || (entries && strcmp(entries, "all"))) {
        if (!e.code)
            app_error_set(&e, APP_ERR_BAD_REQUEST, "entries=%.40s: only \"all\"", entries);
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    json_t *o = id_valid(http_param(r)) ? jobs_status(s->jobs, http_param(r), entries != NULL, &e)
                                        : (app_error_set(&e, APP_ERR_NOT_FOUND, "no job with this id"), NULL);
    if (o)
        http_json(r, 200, o);
    else
        http_error(r, &e, NULL);
    return HTTP_DONE;
}

http_result route_jobs_list(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    static const char *const allowed[] = {"limit", NULL};
    int limit = 50;
    const char *v = http_query(r, "limit");
    char *end = NULL;
    if (v)
        limit = (int)strtol(v, &end, 10);
    if (query_check(r, allowed, NULL, &e) < 0 || (v && (*end || limit < 1 || limit > 1000))) {
        if (!e.code)
            app_error_set(&e, APP_ERR_BAD_REQUEST, "limit=%.40s: an integer in [1, 1000]", v);
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    json_t *list = jobs_list(s->jobs, limit, &e);
    if (list)
        http_json(r, 200, json_pack("{s:o}", "jobs", list));
    else
        http_error(r, &e, NULL);
    return HTTP_DONE;
}

http_result route_jobs_delete(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    request_audit ra;
    request_audit_init(&ra, r, "job_cancel", 200, NULL);
    if (query_check(r, NULL, NULL, &e) < 0 || !id_valid(http_param(r)) ||
        jobs_cancel(s->jobs, http_param(r), audit_hook, &ra.a, &e) < 0) {
        if (!e.code)
            app_error_set(&e, APP_ERR_NOT_FOUND, "no job with this id");
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    request_audit_written(r);
    json_t *o = jobs_status(s->jobs, http_param(r), 0, &e);
    if (o)
        http_json(r, 200, o);
    else
        http_error(r, &e, NULL);
    return HTTP_DONE;
}
