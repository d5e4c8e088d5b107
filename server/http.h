/*
 * http.h — the HTTP layer over libmicrohttpd: routing, bodies, JSON responses, errors,
 * request logs and metrics, deferred responses, graceful stop.
 *
 * Threading: libmicrohttpd's internal poll threads (a pool of them) run the handlers.
 * A handler either answers at once (HTTP_DONE) or hands the work to the compute pool and
 * returns HTTP_DEFERRED; the connection is then suspended (it costs no thread while the
 * descriptor is computed) and the task resumes it with http_complete once the response
 * is set. Every error is the JSON body {"error": {"code", "message", "detail"}}.
 */
#ifndef SWKDD_HTTP_H
#define SWKDD_HTTP_H

#include <jansson.h>
#include <stddef.h>

#include "log.h"
#include "metrics.h"
#include "swkdd.h"

typedef struct http_request http_request;
typedef struct http_server http_server;

typedef enum { HTTP_DONE = 0, HTTP_DEFERRED = 1 } http_result;
typedef http_result (*http_handler)(void *ctx, http_request *req);

typedef struct {
    const char *method;
    const char *pattern; /* "/v1/skulls/{id}/mesh": {id} matches one path segment */
    const char *name;    /* metrics / log label */
    http_handler fn;
    int needs_ready;     /* 503 while the index is loading or the server is stopping */
    int role;            /* the least role a caller needs (0 = open; see authorize) */
} http_route;

/* The reverse proxies whose X-Forwarded-For is believed (http_proxy.c). */
#define HTTP_TRUSTED_MAX 32
typedef struct {
    int family; /* AF_INET or AF_INET6 */
    unsigned char addr[16];
    int bits;   /* prefix length: 32 / 128 for one address */
} http_trusted_net;
typedef struct {
    http_trusted_net net[HTTP_TRUSTED_MAX];
    int n;
} http_trusted;
/* Adds a comma list of IPv4/IPv6 addresses or ADDR/BITS networks; -1 with a message
 * naming the bad entry (at most 64 bytes of it) in bad when one is not, or the list is
 * full (t->n == HTTP_TRUSTED_MAX). */
int http_trusted_parse(http_trusted *t, const char *list, char *bad, size_t size);

typedef struct {
    const char *host; /* numeric address or name; "127.0.0.1" */
    int port;         /* 0 = any free port (see http_port) */
    int threads;      /* libmicrohttpd polling threads */
    size_t max_body;  /* bytes; larger bodies get 413 */
    unsigned connection_limit;
    unsigned connection_timeout_s; /* idle: no byte in either direction */
    const http_route *routes;
    int nroutes;
    void *ctx;                   /* handed to handlers */
    int (*is_ready)(void *ctx);  /* for needs_ready routes */
    metrics *metrics;            /* route i = routes[i]; nroutes = "unmatched" */
    logger *log;
    /* Hostile-client limits (0 = the default in brackets). */
    size_t max_header_bytes;      /* request line + header fields [16 KB]; more is 431 */
    unsigned max_headers;         /* header fields [100]; more is 431 */
    unsigned per_ip_connection_limit; /* [0 = none] */
    unsigned request_timeout_s;   /* [60] headers must be in within this; the body within
                                     this plus its size at min_upload_rate */
    size_t min_upload_rate;       /* bytes per second [64 KB] */
    unsigned header_timeout_s;    /* [5] the request line and headers (also the wait for
                                     the next request on a kept-alive connection) */
    size_t body_budget;           /* bytes of request bodies held at once, all connections
                                     together [1 GB]; beyond it a body gets 503 + Retry-After */
    size_t max_json_body;         /* an application/json body [256 KB]; more is 413 */
    const char *tls_priorities;   /* GnuTLS priority string [HTTP_DEFAULT_TLS_PRIORITIES] */
    /* The error detail for an error without one (limits: which and its value); NULL =
     * none. New reference or NULL. */
    json_t *(*error_detail)(void *ctx, const swkdd_error *e);
    /* Access control: called for a route with a role once it is matched, before the body
     * is read; to refuse, it answers (401/403) and returns 1. NULL = all open. */
    int (*authorize)(void *ctx, http_request *r, int role);
    /* Called once per request with its final response set, just before it goes out
     * (the audit row of a read is written here). NULL = none. */
    void (*answering)(void *ctx, http_request *r);
    /* HTTPS: the PEM text of the certificate (chain) and of its private key; NULL =
     * plain HTTP. */
    const char *tls_cert_pem, *tls_key_pem;
    /* Peers whose X-Forwarded-For names the client (http_client); NULL = none, the
     * header is ignored. */
    const http_trusted *trusted_proxies;
} http_options;

/* TLS 1.2 and 1.3 only, AEAD ciphers with forward secrecy. */
#define HTTP_DEFAULT_TLS_PRIORITIES                                                        \
    "NORMAL:-VERS-ALL:+VERS-TLS1.3:+VERS-TLS1.2:-CIPHER-ALL:+AES-256-GCM:+AES-128-GCM:"    \
    "+CHACHA20-POLY1305:-MAC-ALL:+AEAD:-KX-ALL:+ECDHE-ECDSA:+ECDHE-RSA"

http_server *http_start(const http_options *opt, swkdd_error *e);
int http_port(const http_server *hs);
/* Stops accepting connections; requests in progress continue. */
void http_quiesce(http_server *hs);
/* Requests received but not yet completed (including deferred ones). */
int http_inflight(http_server *hs);
void http_stop(http_server *hs);

/* ---- the request ---- */
const char *http_method(const http_request *r);
const char *http_path(const http_request *r);
const char *http_param(const http_request *r); /* the {id} segment, or NULL */
const char *http_header(const http_request *r, const char *name);
const char *http_query(const http_request *r, const char *key); /* NULL if absent */
int http_query_count(const http_request *r);
const char *http_query_key(const http_request *r, int i);
const char *http_query_value(const http_request *r, int i); /* "" for "?flag" */
const char *http_body(const http_request *r, size_t *size);
const char *http_client(const http_request *r); /* behind a trusted proxy: the address
                                                  it forwarded */
/* The trusted proxy the request came through when http_client is the address it
 * forwarded, else NULL; and why a trusted proxy's X-Forwarded-For was not used ("too
 * long", "too many hops", "malformed"; http_client is then the proxy), else NULL. */
const char *http_proxy(const http_request *r);
const char *http_forwarded_refused(const http_request *r);
void *http_context(const http_request *r); /* http_options.ctx */
const char *http_request_id(const http_request *r);
double http_elapsed_ms(const http_request *r);
/* The matched route's name (NULL when unmatched) and the response status set so far. */
const char *http_route_name(const http_request *r);
int http_status(const http_request *r);
/* Who is calling, as the authorize callback decided (NULL / 0 before). */
void http_set_principal(http_request *r, const char *name, int role);
const char *http_principal(const http_request *r);
int http_principal_role(const http_request *r);
/* Audit facts a handler leaves for the answering callback (value stolen); get returns
 * a borrowed reference or NULL. A fact that cannot be kept (value NULL, out of memory)
 * makes set return -1 and the request's answer a 503 out_of_memory: nothing is answered
 * with a trail that lacks part of it. */
int http_audit_set(http_request *r, const char *key, json_t *value);
json_t *http_audit_get(const http_request *r, const char *key);
/* Extra fields for this request's log line (value stolen). */
void http_log_field(http_request *r, const char *key, json_t *value);

/* ---- the response (set exactly once) ---- */
void http_json(http_request *r, int status, json_t *body);
void http_bytes(http_request *r, int status, const char *content_type, void *bytes, size_t size);
void http_text(http_request *r, int status, const char *content_type, const char *text,
               size_t size); /* static text, not copied */
void http_add_header(http_request *r, const char *name, const char *value);
/* The error answer {"error": {code, message, detail}} for a core or app code (apperr.h):
 * its status and name come from apperr.c's one table. detail stolen (NULL = null). */
void http_fail(http_request *r, int code, const char *message, json_t *detail);
/* The same with a status the caller decides: only for an alignment that could not be
 * made, which POST /v1/compare answers 422 whatever kept it from being made. */
void http_fail_status(http_request *r, int status, int code, const char *message,
                      json_t *detail);
/* http_fail from an error: detail stolen (NULL = null or the parse position when the
 * error has one). */
void http_error(http_request *r, const swkdd_error *e, json_t *detail);
/* A deferred handler's task calls this once the response is set; it must not touch the
 * request afterwards. */
void http_complete(http_request *r);

/* ---- without a socket (tests and fuzzing) ----
 * A server that routes and answers requests handed to it as values, through the same
 * checks, routes and handlers as the daemon (deferred handlers are waited for). The
 * URL is the request target ("/v1/skulls?label=a%20b"); its query is split and
 * percent-decoded as libmicrohttpd does. */
typedef struct {
    const char *name, *value;
} http_field;

typedef struct {
    int status;
    char *body; /* malloc'ed, NUL-terminated */
    size_t size;
    char content_type[128];
} http_answer;

http_server *http_offline_start(const http_options *opt, swkdd_error *e);
int http_offline_handle(http_server *hs, const char *method, const char *url,
                        const http_field *headers, int nheaders, const void *body, size_t size,
                        http_answer *out);
void http_answer_free(http_answer *a);

#endif
