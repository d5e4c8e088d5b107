/*
 * http_internal.h — the request and server objects of the HTTP layer, shared by
 * http.c (libmicrohttpd glue, routing) and http_request.c (accessors and responses).
 */
#ifndef SWKDD_HTTP_INTERNAL_H
#define SWKDD_HTTP_INTERNAL_H

#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <sys/socket.h>

#include "http.h"
#include "ids_time.h"

#define QUERY_MAX 64
#define HEADERS_OUT_MAX 8

typedef struct http_guard http_guard;           /* http_guard.c */
typedef struct http_conn_state http_conn_state; /* one per connection */
typedef struct http_linger http_linger;         /* http_linger.c */
typedef struct http_acceptor http_acceptor;     /* http_accept.c */

/* What the URI callback saw in the raw request line of the connection's current request
 * (libmicrohttpd decodes the path to a C string, so a %00 there is gone by the time the
 * handler is called), and whether the connection must linger when it closes. */
typedef struct {
    int path_nul;     /* the path has a %00 */
    int query_params; /* parameters in the raw query (counted up to QUERY_MAX + 1) */
    int linger;       /* answered with the body unread: read it away before closing */
} http_conn_flags;

struct http_server {
    struct MHD_Daemon *d; /* NULL for an offline server (http_offline.c) */
    http_options opt;
    atomic_int inflight;
    atomic_size_t body_reserved; /* bytes of bodies held (or announced) now: body_budget */
    atomic_int quiescing; /* set at shutdown: new requests get 503 (see http_quiesce) */
    atomic_ullong seq;
    /* "rq" and six random characters, drawn when the server is made: request ids are
     * BOOT-SEQ, so an id in the audit log or the request log names one request even
     * across restarts, when SEQ starts again at 0 */
    char boot[9];
    /* "timeout=N" for the Keep-Alive header of every answer: one second less than the
     * guard gives a kept-alive connection to send its next request's headers
     * (header_timeout_s), so that a client that honours it (Node's fetch, Python's
     * urllib3, ...) closes an idle connection before the guard drops it, instead of
     * sending its next request into a socket that is being shut. */
    char keep_alive[24];
    int port;
    http_guard *guard;
    http_acceptor *acceptor; /* our accept thread (NULL offline) */
    /* libmicrohttpd's messages, at most HTTP_MHD_LOG_PER_S a second (a connection flood
     * is one message per refused connection) */
    atomic_llong log_second;
    atomic_int log_count, log_suppressed;
};
#define HTTP_MHD_LOG_PER_S 10

struct http_request {
    http_server *hs;
    struct MHD_Connection *conn;
    int route; /* index into opt.routes, opt.nroutes when unmatched */
    char method[16];
    char *path;
    char param[OPAQUE_ID_SIZE * 2];
    int has_param;
    const char *qk[QUERY_MAX], *qv[QUERY_MAX];
    int nquery, query_overflow, query_nul;
    const char **hk, **hv; /* request header fields (opt.max_headers of room) */
    int nheaders_in, header_overflow;
    size_t header_bytes;   /* request line + header fields */
    http_conn_state *cs;   /* the connection's guard state (NULL offline) */
    char *body;
    size_t len, cap;
    int too_large;  /* 1: over max_body; 2: an application/json body over max_json_body */
    int is_json;    /* Content-Type application/json */
    size_t reserved; /* bytes of hs->body_reserved held by this request */
    int over_budget; /* a body without Content-Length outgrew the budget: 503 at its end */
    /* response */
    int status;
    char *resp;
    size_t resp_len;
    int resp_static;
    const char *ctype;
    char *hname[HEADERS_OUT_MAX], *hvalue[HEADERS_OUT_MAX];
    int nheaders;
    json_t *log_fields;
    json_t *audit;       /* http_audit_set */
    int audit_lost;      /* a fact of it could not be kept: the answer is refused */
    char principal[64];  /* http_set_principal */
    int principal_role;
    /* deferral */
    pthread_mutex_t mu;
    pthread_cond_t cv; /* offline: signalled by http_complete */
    int deferred, done, suspended;
    double t0;
    char id[32], client[64];
    char proxy[64];                /* the peer, when client is from its X-Forwarded-For */
    const char *forwarded_refused; /* static text, see http_forwarded_refused */
};

/* Runs the answering callback (once): http.c and http_offline.c call it just before a
 * response goes out. */
void http_answering(http_server *hs, http_request *r);
/* Frees the response body kept in the request (if it owns it). */
void http_clear_response(http_request *r);

/* http.c, shared with http_offline.c: the request's life without libmicrohttpd. */
http_request *http_request_alloc(http_server *hs, const char *url, const char *method);
int http_request_add_header(http_request *r, const char *name, const char *value);
int http_request_add_query(http_request *r, const char *key, size_t key_size,
                           const char *value, size_t value_size); /* value NULL: "?flag" */
int http_early_checks(http_server *hs, http_request *r); /* 1 = answered */
/* http_proxy.c: replaces r->client by the address a trusted peer forwarded. */
void http_forwarded(http_server *hs, http_request *r, const struct sockaddr *peer);
/* http_fields.c: copying the fields from libmicrohttpd, and the checks on them (1 =
 * answered: 431 / 400). */
void http_collect_fields(http_request *r, struct MHD_Connection *c);
int http_header_limits(http_server *hs, http_request *r);
int http_query_text(http_request *r);
int http_append_body(http_server *hs, http_request *r, const char *data, size_t n);
void http_too_large(http_server *hs, http_request *r);
void http_request_finish(http_server *hs, http_request *r, int completed);

/* The defaults of the limits in http_options. */
#define HTTP_DEFAULT_MAX_HEADER_BYTES ((size_t)16 << 10)
#define HTTP_DEFAULT_MAX_HEADERS 100u
#define HTTP_DEFAULT_REQUEST_TIMEOUT_S 60u
#define HTTP_DEFAULT_MIN_UPLOAD_RATE ((size_t)64 << 10)
#define HTTP_DEFAULT_HEADER_TIMEOUT_S 5u
#define HTTP_DEFAULT_CONNECTION_LIMIT 1024u
#define HTTP_DEFAULT_BODY_BUDGET ((size_t)1 << 30)
#define HTTP_DEFAULT_MAX_JSON_BODY ((size_t)256 << 10)
#define HTTP_TRIM_AFTER ((size_t)1 << 20) /* freeing a body this big returns memory */
void http_over_budget(http_server *hs, http_request *r); /* 503 + Retry-After */

/* ---- the connection guard (http_guard.c): slow clients are dropped ----
 * libmicrohttpd's connection timeout is an idle timeout, which a client sending one
 * byte a second never trips. The guard follows each connection's phase and a sweeper
 * thread shuts down the socket of one whose headers take longer than the request
 * timeout, or whose body falls behind the minimum rate after it. */
enum { GUARD_HEADERS = 0, GUARD_BODY, GUARD_BUSY, GUARD_SENDING };
http_guard *http_guard_start(http_server *hs);
void http_guard_stop(http_guard *g); /* before MHD_stop_daemon; frees at http_guard_free */
void http_guard_free(http_guard *g);  /* after MHD_stop_daemon */
/* MHD_OPTION_NOTIFY_CONNECTION callback (cls = the guard). */
void http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode code);
http_conn_state *http_guard_state(struct MHD_Connection *c);
void http_guard_phase(http_guard *g, http_conn_state *cs, int phase);
void http_guard_bytes(http_guard *g, http_conn_state *cs, size_t n);
/* The response (n bytes) is queued: it must leave within the timeout plus n at the
 * minimum rate. */
void http_guard_sending(http_guard *g, http_conn_state *cs, size_t n);

/* The connection's flags (NULL when it is not guarded). */
http_conn_flags *http_guard_flags(http_conn_state *cs);

/* ---- lingering close (http_linger.c) ----
 * A connection answered before its body was read (401, 403, 413, 503) would be closed
 * with the client's data unread, and the kernel then answers with a reset that can
 * overtake the response: the client sees ECONNRESET instead of the JSON error. Like
 * nginx's lingering close, the descriptor is kept (a dup, taken just before
 * libmicrohttpd closes its own), the write side is shut after the response, and what
 * the client still sends is read and dropped until it closes, goes quiet for
 * HTTP_LINGER_IDLE_MS, or HTTP_LINGER_TOTAL_MS have passed. */
#define HTTP_LINGER_IDLE_MS 2000
#define HTTP_LINGER_TOTAL_MS 10000
#define HTTP_LINGER_MAX 512 /* lingering sockets at once; beyond, closed at once */
http_linger *http_linger_start(void);
void http_linger_add(http_linger *l, int fd); /* dups fd */
void http_linger_stop(http_linger *l);        /* closes what is left, frees */

/* ---- accepting (http_accept.c) ---- */
/* A listening socket on ss (non-blocking, backlog 4096); -1 on failure (errno). */
int http_listen_socket(const struct sockaddr_storage *ss, int v6);
/* Accepts every queued connection on listen_fd and hands it to d; stop closes it. */
http_acceptor *http_acceptor_start(struct MHD_Daemon *d, int listen_fd);
void http_acceptor_stop(http_acceptor *a);

/* A server object with the options copied and their defaults filled in, not listening:
 * shared by http_start and http_offline_start (http.c). */
http_server *http_server_alloc(const http_options *opt, swkdd_error *error);

#endif
