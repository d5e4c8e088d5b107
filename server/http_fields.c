/*
 * http_fields.c — a request's query parameters and header fields: copied into the
 * request object (pointers to libmicrohttpd's strings, valid for the request's life, or
 * to the offline caller's), and the checks made on them before routing: too many or too
 * large header fields are a 431 naming the limit, and a query parameter that is not
 * UTF-8 text (a NUL, a control character, an invalid byte) is a 400.
 */
#include "http_internal.h"

#include <stdio.h>
#include <string.h>

#include "apperr.h"
#include "text_check.h"

int http_request_add_query(http_request *r, const char *key, size_t key_size,
                           const char *value, size_t value_size)
{
    r->header_bytes += key_size + (value ? value_size + 1 : 0) + 1;
    if (strlen(key) != key_size || (value && strlen(value) != value_size))
        r->query_nul = 1; /* "%00" decoded: the C string would silently lose the rest */
    if (r->nquery == QUERY_MAX) {
        r->query_overflow = 1;
        return 0;
    }
    r->qk[r->nquery] = key;
    r->qv[r->nquery] = value ? value : "";
    r->nquery++;
    return 0;
}

/* The strings stay valid for the request's life (libmicrohttpd's, or the caller's). */
int http_request_add_header(http_request *r, const char *name, const char *value)
{
    r->header_bytes += strlen(name) + (value ? strlen(value) : 0) + 4;
    if ((unsigned)r->nheaders_in >= r->hs->opt.max_headers) {
        r->header_overflow = 1;
        return 0;
    }
    r->hk[r->nheaders_in] = name;
    r->hv[r->nheaders_in] = value ? value : "";
    r->nheaders_in++;
    return 0;
}

static enum MHD_Result collect_query(void *cls, enum MHD_ValueKind kind, const char *key,
                                     size_t key_size, const char *value, size_t value_size)
{
    (void)kind;
    http_request_add_query(cls, key, key_size, value, value_size);
    return MHD_YES;
}

/* 400 for a query parameter that is not text: NUL, control characters, not UTF-8. Every
 * parameter becomes a filter, a name or metadata, and none of those may be binary. */
int http_query_text(http_request *r)
{
    char msg[160];
    if (r->query_nul) {
        http_fail(r, APP_ERR_BAD_REQUEST, "a query parameter contains a NUL byte (%00)", NULL);
        return 1;
    }
    for (int i = 0; i < r->nquery; i++) {
        size_t at;
        const char *bad = text_check(r->qk[i], strlen(r->qk[i]), &at) ? r->qk[i]
                          : text_check(r->qv[i], strlen(r->qv[i]), &at) ? r->qv[i] : NULL;
        if (!bad)
            continue;
        snprintf(msg, sizeof msg, "query parameter \"%.40s\": %s at byte %zu",
                 bad == r->qk[i] ? "(its name)" : r->qk[i],
                 text_check(bad, strlen(bad), &at) == -1 ? "not valid UTF-8" : "a control character",
                 at);
        http_fail(r, APP_ERR_BAD_REQUEST, msg, NULL);
        return 1;
    }
    return 0;
}

static enum MHD_Result collect_header(void *cls, enum MHD_ValueKind kind, const char *key,
                                      const char *value)
{
    (void)kind;
    http_request_add_header(cls, key, value);
    return MHD_YES;
}

void http_collect_fields(http_request *r, struct MHD_Connection *c)
{
    MHD_get_connection_values_n(c, MHD_GET_ARGUMENT_KIND, collect_query, r);
    MHD_get_connection_values(c, MHD_HEADER_KIND, collect_header, r);
}

/* 431 for too many or too large header fields, naming the limit. */
int http_header_limits(http_server *hs, http_request *r)
{
    char msg[160];
    if (r->header_overflow) {
        snprintf(msg, sizeof msg, "the request has more than %u header fields (--max-headers %u)",
                 hs->opt.max_headers, hs->opt.max_headers);
        http_fail(r, APP_ERR_HEADERS_TOO_LARGE, msg,
                  json_pack("{s:s, s:I}", "limit", "max-headers", "value",
                            (json_int_t)hs->opt.max_headers));
        return 1;
    }
    if (r->header_bytes > hs->opt.max_header_bytes) {
        snprintf(msg, sizeof msg, "the request line and header fields exceed %zu bytes "
                 "(--max-header-kb %zu)", hs->opt.max_header_bytes, hs->opt.max_header_bytes >> 10);
        http_fail(r, APP_ERR_HEADERS_TOO_LARGE, msg,
                  json_pack("{s:s, s:I}", "limit", "max-header-kb", "value",
                            (json_int_t)(hs->opt.max_header_bytes >> 10)));
        return 1;
    }
    return 0;
}
