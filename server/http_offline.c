/*
 * http_offline.c — the HTTP layer without a socket: a request given as values goes
 * through the same header limits, routing, early refusals, body limit and handlers as
 * one that libmicrohttpd delivers (see http.h).
 *
 * Why: the request handlers are the daemon's largest attack surface, and a fuzzer
 * drives them far faster in-process than over TCP; the test of the regression corpus
 * replays the same way. The URL is split and percent-decoded with libmicrohttpd's own
 * unescaper, so handlers see what they would see behind a socket. A deferred handler is
 * waited for on the request's condition variable, which http_complete signals when the
 * request has no connection.
 */
#include "http_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

http_server *http_offline_start(const http_options *opt, swkdd_error *e)
{
    return http_server_alloc(opt, e);
}

/* "a=1&b&c=%20" into the request's query, decoded in place (q stays alive). */
static void split_query(http_request *r, char *q)
{
    while (q && *q) {
        char *amp = strchr(q, '&');
        if (amp)
            *amp = 0;
        if (*q) {
            char *eq = strchr(q, '=');
            size_t vn = 0;
            if (eq) {
                *eq = 0;
                vn = MHD_http_unescape(eq + 1);
            }
            size_t kn = MHD_http_unescape(q);
            http_request_add_query(r, q, kn, eq ? eq + 1 : NULL, vn);
        }
        q = amp ? amp + 1 : NULL;
    }
}

static void run(http_server *hs, http_request *r, const void *body, size_t size)
{
    if (http_early_checks(hs, r)) {
        if (r->too_large)
            http_too_large(hs, r);
        return;
    }
    if (size && http_append_body(hs, r, body, size) < 0) {
        http_fail(r, SWKDD_ERR_NOMEM, "out of memory", NULL);
        return;
    }
    if (r->too_large || r->over_budget) {
        if (r->too_large)
            http_too_large(hs, r);
        else
            http_over_budget(hs, r);
        return;
    }
    if (hs->opt.routes[r->route].fn(hs->opt.ctx, r) == HTTP_DONE)
        return;
    pthread_mutex_lock(&r->mu);
    r->deferred = 1;
    while (!r->done)
        pthread_cond_wait(&r->cv, &r->mu);
    pthread_mutex_unlock(&r->mu);
}

int http_offline_handle(http_server *hs, const char *method, const char *url,
                        const http_field *headers, int nheaders, const void *body, size_t size,
                        http_answer *out)
{
    memset(out, 0, sizeof *out);
    char *target = strdup(url);
    if (!target)
        return -1;
    char *q = strchr(target, '?');
    if (q)
        *q++ = 0;
    MHD_http_unescape(target);
    http_request *r = http_request_alloc(hs, target, method);
    if (!r) {
        free(target);
        return -1;
    }
    snprintf(r->client, sizeof r->client, "offline");
    split_query(r, q);
    for (int i = 0; i < nheaders; i++)
        http_request_add_header(r, headers[i].name, headers[i].value);
    run(hs, r, body, size);
    http_answering(hs, r);
    out->status = r->status;
    out->size = r->resp_len;
    out->body = malloc(r->resp_len + 1);
    if (out->body) {
        if (r->resp_len)
            memcpy(out->body, r->resp, r->resp_len);
        out->body[r->resp_len] = 0;
    }
    snprintf(out->content_type, sizeof out->content_type, "%s", r->ctype ? r->ctype : "");
    http_request_finish(hs, r, 1);
    free(target);
    return out->body ? 0 : -1;
}

void http_answer_free(http_answer *a)
{
    free(a->body);
    memset(a, 0, sizeof *a);
}
