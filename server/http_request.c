/*
 * http_request.c — what a handler sees of a request and how it answers (see http.h).
 *
 * A response is kept in the request until the HTTP thread sends it, so a deferred task
 * can set it from a worker thread; errors always take the JSON error body.
 */
#include "http_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"
#include "json_build.h"

/* ---- request accessors ---- */
const char *http_method(const http_request *r) { return r->method; }
const char *http_path(const http_request *r) { return r->path; }
const char *http_param(const http_request *r) { return r->has_param ? r->param : NULL; }
const char *http_client(const http_request *r) { return r->client; }
const char *http_request_id(const http_request *r) { return r->id; }
double http_elapsed_ms(const http_request *r) { return wall_ms() - r->t0; }
int http_query_count(const http_request *r) { return r->nquery; }
const char *http_query_key(const http_request *r, int i) { return r->qk[i]; }
const char *http_query_value(const http_request *r, int i) { return r->qv[i]; }

void *http_context(const http_request *r) { return r->hs->opt.ctx; }

/* The first field of that name, case-insensitively (as libmicrohttpd looks them up). */
const char *http_header(const http_request *r, const char *name)
{
    for (int i = 0; i < r->nheaders_in; i++)
        if (!strcasecmp(r->hk[i], name))
            return r->hv[i];
    return NULL;
}

const char *http_query(const http_request *r, const char *key)
{
    for (int i = 0; i < r->nquery; i++)
        if (!strcmp(r->qk[i], key))
            return r->qv[i];
    return NULL;
}

const char *http_body(const http_request *r, size_t *size)
{
    *size = r->len;
    return r->body ? r->body : "";
}

const char *http_route_name(const http_request *r)
{
    return r->route < r->hs->opt.nroutes ? r->hs->opt.routes[r->route].name : NULL;
}

int http_status(const http_request *r) { return r->status; }

void http_set_principal(http_request *r, const char *name, int role)
{
    snprintf(r->principal, sizeof r->principal, "%s", name);
    r->principal_role = role;
}

const char *http_principal(const http_request *r) { return r->principal[0] ? r->principal : NULL; }
int http_principal_role(const http_request *r) { return r->principal_role; }

int http_audit_set(http_request *r, const char *key, json_t *value)
{
    int lost = 0;
    if (!r->audit)
        r->audit = json_object();
    jb_set(r->audit, key, value, &lost);
    r->audit_lost |= lost;
    return lost ? -1 : 0;
}

json_t *http_audit_get(const http_request *r, const char *key)
{
    return r->audit ? json_object_get(r->audit, key) : NULL;
}

void http_log_field(http_request *r, const char *key, json_t *value)
{
    if (!r->log_fields)
        r->log_fields = json_object();
    json_object_set_new(r->log_fields, key, value);
}

/* ---- responses ---- */
void http_clear_response(http_request *r)
{
    if (!r->resp_static)
        free(r->resp);
    r->resp = NULL;
    r->resp_len = 0;
}

void http_json(http_request *r, int status, json_t *body)
{
    http_clear_response(r);
    r->status = status;
    r->ctype = "application/json";
    r->resp_static = 0;
    r->resp = body ? jb_dumps(body, JSON_COMPACT) : NULL;
    json_decref(body);
    if (!r->resp) { /* out of memory while answering: a fixed body */
        r->status = 503;
        r->resp = (char *)"{\"error\":{\"code\":\"out_of_memory\",\"message\":\"out of memory\",\"detail\":null}}";
        r->resp_static = 1;
    }
    r->resp_len = strlen(r->resp);
}

void http_bytes(http_request *r, int status, const char *content_type, void *bytes, size_t size)
{
    http_clear_response(r);
    r->status = status;
    r->ctype = content_type;
    r->resp = bytes;
    r->resp_len = size;
    r->resp_static = 0;
}

void http_text(http_request *r, int status, const char *content_type, const char *text,
               size_t size)
{
    http_clear_response(r);
    r->status = status;
    r->ctype = content_type;
    r->resp = (char *)text;
    r->resp_len = size;
    r->resp_static = 1;
}

void http_add_header(http_request *r, const char *name, const char *value)
{
    if (r->nheaders == HEADERS_OUT_MAX)
        return;
    r->hname[r->nheaders] = strdup(name);
    r->hvalue[r->nheaders] = strdup(value);
    r->nheaders++;
}

void http_fail_status(http_request *r, int status, int code, const char *message,
                      json_t *detail)
{
    const char *name = app_error_code_name(code);
    http_json(r, status,
              json_pack("{s:{s:s, s:s, s:o}}", "error", "code", name, "message", message,
                        "detail", detail ? detail : json_null()));
    http_log_field(r, "error", json_string(name));
}

void http_fail(http_request *r, int code, const char *message, json_t *detail)
{
    http_fail_status(r, app_error_http_status(code), code, message, detail);
}

void http_error(http_request *r, const swkdd_error *e, json_t *detail)
{
    if (!detail && r->hs->opt.error_detail &&
        (detail = r->hs->opt.error_detail(r->hs->opt.ctx, e)) && e->offset >= 0)
        json_object_set_new(detail, "offset", json_integer(e->offset));
    if (!detail && (e->line > 0 || e->offset >= 0))
        detail = json_pack("{s:I, s:I}", "line", (json_int_t)e->line, "offset",
                           (json_int_t)e->offset);
    http_fail(r, e->code, e->text[0] ? e->text : "failed", detail);
}

void http_complete(http_request *r)
{
    /* Once resumed, the connection may be answered and the request freed at once on an
     * HTTP thread, so nothing of r is touched after the resume (not even its mutex). A
     * suspended connection cannot complete, so resuming after the unlock is safe. */
    pthread_mutex_lock(&r->mu);
    r->done = 1;
    int suspended = r->suspended;
    struct MHD_Connection *conn = r->conn;
    if (!conn) /* offline: the caller waits on the condition */
        pthread_cond_signal(&r->cv);
    pthread_mutex_unlock(&r->mu);
    if (suspended)
        MHD_resume_connection(conn);
}
