/*
 * http.c — libmicrohttpd glue: one request object per HTTP request (see http.h).
 *
 * The access handler is called (1) once the headers are in: route, early refusals
 * (404/405, 413 by Content-Length, 503 while loading) that skip reading the body;
 * (2) for each chunk of body: appended up to the limit; (3) when the body is complete:
 * the route's handler runs. A deferred handler's connection is suspended until its task
 * calls http_complete; a per-request mutex orders "suspend" before "resume", which
 * libmicrohttpd requires. The completion callback logs the request, records metrics
 * and frees it. The request's header fields are copied into the request object, so
 * that the handlers never need the connection (http_offline.c drives them without one);
 * their limits and text rules are in http_fields.c; slow clients are dropped by the guard
 * (http_guard.c); behind a trusted reverse proxy the client's address is the one the
 * proxy forwarded (http_proxy.c).
 */
#include "http_internal.h"

#include <arpa/inet.h>
#include <malloc.h>
#include <sys/resource.h>
#include <microhttpd.h>
#include <errno.h>
#include <netdb.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "apperr.h"
#include "ids_time.h"

void http_answering(http_server *hs, http_request *r)
{
    if (!r->status)
        http_fail(r, APP_ERR_INTERNAL, "the handler set no response", NULL);
    if (r->audit_lost)
        http_fail(r, SWKDD_ERR_NOMEM, "out of memory (the request's audit facts)", NULL);
    if (hs->opt.answering)
        hs->opt.answering(hs->opt.ctx, r);
}

/* On every answer, so that no response of the daemon can be framed, sniffed into
 * another type, leak its URL in a Referer, or run a script that is not one of the page's
 * own files (the intranet page, routes_web.c: no inline script, no eval). */
static const char *const SECURITY_HEADERS[][2] = {
    {"Content-Security-Policy",
     "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
     "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'none'; "
     "frame-ancestors 'none'"},
    {"X-Content-Type-Options", "nosniff"},
    {"X-Frame-Options", "DENY"},
    {"Referrer-Policy", "no-referrer"},
    {"Cross-Origin-Opener-Policy", "same-origin"},
};

static enum MHD_Result send_response(http_request *r)
{
    http_answering(r->hs, r);
    struct MHD_Response *resp;
    if (r->resp_static)
        resp = MHD_create_response_from_buffer(r->resp_len, r->resp, MHD_RESPMEM_PERSISTENT);
    else {
        resp = MHD_create_response_from_buffer(r->resp_len, r->resp, MHD_RESPMEM_MUST_FREE);
        if (resp)
            r->resp = NULL; /* MHD owns it now */
    }
    if (!resp)
        return MHD_NO;
    if (r->ctype)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, r->ctype);
    MHD_add_response_header(resp, "X-Request-Id", r->id);
    MHD_add_response_header(resp, "Keep-Alive", r->hs->keep_alive);
    for (size_t i = 0; i < sizeof SECURITY_HEADERS / sizeof SECURITY_HEADERS[0]; i++)
        MHD_add_response_header(resp, SECURITY_HEADERS[i][0], SECURITY_HEADERS[i][1]);
    for (int i = 0; i < r->nheaders; i++)
        if (r->hname[i] && r->hvalue[i])
            MHD_add_response_header(resp, r->hname[i], r->hvalue[i]);
    /* a client that reads the answer a byte at a time is dropped like a slow sender */
    http_guard_sending(r->hs->guard, r->cs, r->resp_len);
    enum MHD_Result ok = MHD_queue_response(r->conn, (unsigned)r->status, resp);
    MHD_destroy_response(resp);
    return ok;
}

/* ---- routing ---- */

/* Matches path against pattern; a {id} segment captures into r->param. */
static int match(const char *pattern, const char *path, http_request *r)
{
    const char *p = pattern, *s = path;
    while (*p && *s) {
        if (*p == '{') {
            const char *close = strchr(p, '}');
            size_t n = strcspn(s, "/");
            if (!close || n == 0 || n >= sizeof r->param)
                return 0;
            memcpy(r->param, s, n);
            r->param[n] = 0;
            r->has_param = 1;
            p = close + 1;
            s += n;
        } else if (*p++ != *s++) {
            return 0;
        }
    }
    return !*p && !*s;
}

/* The route index, nroutes when none; *path_known when another method would match. */
static int route_of(http_server *hs, http_request *r, int *path_known)
{
    *path_known = 0;
    for (int i = 0; i < hs->opt.nroutes; i++) {
        r->has_param = 0;
        if (!match(hs->opt.routes[i].pattern, r->path, r))
            continue;
        if (!strcmp(hs->opt.routes[i].method, r->method))
            return i;
        *path_known = 1;
    }
    r->has_param = 0;
    return hs->opt.nroutes;
}

static void allow_header(http_server *hs, http_request *r)
{
    char allow[64] = "";
    http_request probe = *r;
    for (int i = 0; i < hs->opt.nroutes; i++)
        if (match(hs->opt.routes[i].pattern, r->path, &probe) &&
            strlen(allow) + strlen(hs->opt.routes[i].method) + 3 < sizeof allow) {
            if (*allow)
                strcat(allow, ", ");
            strcat(allow, hs->opt.routes[i].method);
        }
    http_add_header(r, "Allow", allow);
}

static void client_address(http_request *r)
{
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(r->conn, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    snprintf(r->client, sizeof r->client, "?");
    if (!ci || !ci->client_addr)
        return;
    const struct sockaddr *sa = ci->client_addr;
    if (sa->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in *)(const void *)sa)->sin_addr, r->client,
                  sizeof r->client);
    else if (sa->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr,
                  r->client, sizeof r->client);
    http_forwarded(r->hs, r, sa);
}

http_request *http_request_alloc(http_server *hs, const char *url, const char *method)
{
    http_request *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    r->hs = hs;
    r->path = strdup(url);
    r->hk = calloc(hs->opt.max_headers + 1, sizeof *r->hk);
    r->hv = calloc(hs->opt.max_headers + 1, sizeof *r->hv);
    if (!r->path || !r->hk || !r->hv) {
        free(r->path);
        free(r->hk);
        free(r->hv);
        free(r);
        return NULL;
    }
    r->t0 = wall_ms();
    r->route = hs->opt.nroutes; /* "unmatched" until routed (a 431 comes before routing) */
    snprintf(r->method, sizeof r->method, "%s", method);
    snprintf(r->id, sizeof r->id, "%s-%llx", hs->boot,
             (unsigned long long)atomic_fetch_add(&hs->seq, 1));
    r->header_bytes = strlen(method) + strlen(url) + 11; /* " HTTP/1.1\r\n" */
    pthread_mutex_init(&r->mu, NULL);
    pthread_cond_init(&r->cv, NULL);
    atomic_fetch_add(&hs->inflight, 1);
    return r;
}

static http_request *request_new(http_server *hs, struct MHD_Connection *c, const char *url,
                                 const char *method)
{
    http_request *r = http_request_alloc(hs, url, method);
    if (!r)
        return NULL;
    r->conn = c;
    http_collect_fields(r, c);
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_REQUEST_HEADER_SIZE);
    if (ci && ci->header_size) /* exact, where libmicrohttpd says */
        r->header_bytes = ci->header_size;
    client_address(r);
    r->cs = http_guard_state(c);
    return r;
}

static void request_free(http_request *r)
{
    http_clear_response(r);
    for (int i = 0; i < r->nheaders; i++) {
        free(r->hname[i]);
        free(r->hvalue[i]);
    }
    json_decref(r->log_fields);
    json_decref(r->audit);
    pthread_mutex_destroy(&r->mu);
    pthread_cond_destroy(&r->cv);
    size_t held = r->cap;
    if (r->reserved)
        atomic_fetch_sub(&r->hs->body_reserved, r->reserved);
    free(r->body);
    free(r->path);
    free(r->hk);
    free(r->hv);
    free(r);
    if (held >= HTTP_TRIM_AFTER) /* a big body's pages go back to the system at once */
        malloc_trim(0);
}

/* Whether the Content-Type is application/json (parameters aside). */
static int json_content(const http_request *r)
{
    const char *ct = http_header(r, MHD_HTTP_HEADER_CONTENT_TYPE);
    if (!ct)
        return 0;
    while (*ct == ' ' || *ct == '\t')
        ct++;
    size_t n = strlen("application/json");
    return !strncasecmp(ct, "application/json", n) &&
           (!ct[n] || ct[n] == ';' || ct[n] == ' ' || ct[n] == '\t');
}

/* Takes n bytes of the body budget for r; 0 when there is not that much left. */
static int budget_take(http_server *hs, http_request *r, size_t n)
{
    size_t was = atomic_load(&hs->body_reserved);
    do {
        if (was + n > hs->opt.body_budget || was + n < was)
            return 0;
    } while (!atomic_compare_exchange_weak(&hs->body_reserved, &was, was + n));
    r->reserved += n;
    return 1;
}

void http_over_budget(http_server *hs, http_request *r)
{
    char msg[200];
    snprintf(msg, sizeof msg, "the uploads in progress fill the daemon's body budget of %zu MB "
             "(--body-budget-mb); retry shortly", hs->opt.body_budget >> 20);
    http_add_header(r, "Retry-After", "2");
    http_fail(r, APP_ERR_BUSY, msg,
              json_pack("{s:s, s:I, s:i}", "limit", "body-budget-mb", "value",
                        (json_int_t)(hs->opt.body_budget >> 20), "retry_after", 2));
}

/* The body's size limits and budget, from Content-Length. 1 = answered or refused
 * (r->too_large set: the caller answers 413). */
static int body_checks(http_server *hs, http_request *r)
{
    r->is_json = json_content(r);
    const char *cl = http_header(r, MHD_HTTP_HEADER_CONTENT_LENGTH);
    unsigned long long n = cl ? strtoull(cl, NULL, 10) : 0;
    /* A client waiting for "100 Continue" gets the answer before sending anything; one
     * that sends the body anyway is read away by the lingering close. */
    if (r->is_json && n > hs->opt.max_json_body)
        return r->too_large = 2;
    if (n > hs->opt.max_body)
        return r->too_large = 1;
    if (hs->opt.routes[r->route].needs_ready && hs->opt.is_ready &&
        !hs->opt.is_ready(hs->opt.ctx)) {
        http_add_header(r, "Retry-After", "1");
        http_fail(r, APP_ERR_UNAVAILABLE, "the server is starting or stopping", NULL);
        return 1;
    }
    if (n && !budget_take(hs, r, (size_t)n)) {
        http_over_budget(hs, r);
        return 1;
    }
    return 0;
}

/* 400 for a query repeated ("k=1&k=2": which one was meant?), too many parameters, or
 * one that is not text. */
static int query_checks(http_server *hs, http_request *r)
{
    char msg[160];
    http_conn_flags *f = http_guard_flags(r->cs);
    if (r->query_overflow || (f && f->query_params > QUERY_MAX)) {
        snprintf(msg, sizeof msg, "too many query parameters (more than %d)", QUERY_MAX);
        http_fail(r, APP_ERR_BAD_REQUEST, msg, NULL);
        return 1;
    }
    for (int i = 0; i < r->nquery; i++)
        for (int k = 0; k < i; k++)
            if (!strcmp(r->qk[i], r->qk[k])) {
                snprintf(msg, sizeof msg, "query parameter \"%.60s\" is given more than once",
                         r->qk[i]);
                http_fail(r, APP_ERR_BAD_REQUEST, msg, NULL);
                return 1;
            }
    (void)hs;
    return http_query_text(r);
}

/* First call: decide what can be decided from the headers alone. 1 = answered. */
int http_early_checks(http_server *hs, http_request *r)
{
    if (http_header_limits(hs, r))
        return 1;
    http_conn_flags *f = http_guard_flags(r->cs);
    if (f && f->path_nul) {
        http_fail(r, APP_ERR_BAD_REQUEST, "the path contains a NUL byte (%00)", NULL);
        return 1;
    }
    int known;
    r->route = route_of(hs, r, &known);
    if (r->route == hs->opt.nroutes) {
        if (known) {
            allow_header(hs, r);
            http_fail(r, APP_ERR_METHOD, "this path does not accept this method", NULL);
        } else {
            http_fail(r, APP_ERR_NOT_FOUND, "no such route", NULL);
        }
        return 1;
    }
    if (query_checks(hs, r))
        return 1;
    /* before the body: an unknown caller's upload is never read */
    int role = hs->opt.routes[r->route].role;
    if (role && hs->opt.authorize && hs->opt.authorize(hs->opt.ctx, r, role))
        return 1;
    return body_checks(hs, r);
}

void http_too_large(http_server *hs, http_request *r)
{
    /* the JSON routes' own limit (too_large = 2) or the upload limit: one answer shape */
    int json = r->too_large == 2;
    size_t max = json ? hs->opt.max_json_body : hs->opt.max_body, shift = json ? 10 : 20;
    const char *what = json ? "JSON body" : "request body", *flag = json ? "json-max-kb" : "max-upload-mb";
    char msg[160];
    snprintf(msg, sizeof msg, "the %s exceeds the limit of %zu bytes (--%s %zu)", what, max, flag,
             max >> shift);
    http_fail(r, APP_ERR_TOO_LARGE, msg,
              json_pack("{s:s, s:I, s:I}", "limit", flag, "value", (json_int_t)(max >> shift),
                        "max_bytes", (json_int_t)max));
}

int http_append_body(http_server *hs, http_request *r, const char *data, size_t n)
{
    size_t limit = r->is_json ? hs->opt.max_json_body : hs->opt.max_body;
    if (r->too_large || r->over_budget || r->len + n > limit) {
        /* keep reading (and dropping) so the client gets its 413 */
        if (!r->too_large && !r->over_budget)
            r->too_large = r->is_json ? 2 : 1;
        return 0;
    }
    if (r->len + n > r->cap) {
        size_t cap = r->cap ? r->cap : 65536;
        while (cap < r->len + n)
            cap *= 2;
        if (cap > limit)
            cap = limit;
        if (r->reserved >= r->len + n && r->reserved < cap)
            cap = r->reserved; /* the Content-Length taken in body_checks */
        /* without Content-Length the budget is taken as the body grows */
        if (cap > r->reserved && !budget_take(hs, r, cap - r->reserved)) {
            r->over_budget = 1;
            return 0;
        }
        char *p = realloc(r->body, cap);
        if (!p)
            return -1;
        r->body = p;
        r->cap = cap;
    }
    memcpy(r->body + r->len, data, n);
    r->len += n;
    return 0;
}

static enum MHD_Result refuse_while_stopping(struct MHD_Connection *c);

/* Answered from the headers alone: when a body is on its way, the connection closes
 * after the answer and lingers, reading the body away, so that the client reads the
 * answer instead of a reset. */
static void answered_early(http_request *r)
{
    const char *cl = http_header(r, MHD_HTTP_HEADER_CONTENT_LENGTH);
    const char *te = http_header(r, MHD_HTTP_HEADER_TRANSFER_ENCODING);
    http_conn_flags *f = http_guard_flags(r->cs);
    if (!((cl && strtoull(cl, NULL, 10) > 0) || te))
        return;
    http_add_header(r, "Connection", "close");
    if (f)
        f->linger = 1;
}

/* Called with the raw request line's target before libmicrohttpd decodes the path and
 * splits the query: a %00 in the path is noted (the decoded path would end there), and a
 * query of more than QUERY_MAX parameters is run together before libmicrohttpd stores them
 * (thousands would exhaust the connection's memory pool, and the client would get no
 * answer at all); the request is then refused with a 400. */
static void *uri_seen(void *cls, const char *uri, struct MHD_Connection *c)
{
    (void)cls;
    http_conn_flags *f = http_guard_flags(http_guard_state(c));
    if (!f)
        return NULL;
    const char *q = strchr(uri, '?');
    size_t path = q ? (size_t)(q - uri) : strlen(uri);
    f->path_nul = 0;
    for (size_t i = 0; i + 2 < path; i++)
        if (uri[i] == '%' && uri[i + 1] == '0' && uri[i + 2] == '0')
            f->path_nul = 1;
    f->query_params = 0;
    for (char *p = (char *)q; p; p = strchr(p + 1, '&')) {
        f->query_params += p[1] && p[1] != '&';
        /* the buffer is libmicrohttpd's own copy of the request line, split after this
         * call: past the limit the separators go, so it stores one long parameter */
        if (f->query_params > QUERY_MAX && *p == '&')
            *p = '_';
    }
    return NULL;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version,
                                  const char *upload_data, size_t *upload_size, void **con_cls)
{
    (void)version;
    http_server *hs = cls;
    http_request *r = *con_cls;
    if (!r) {
        if (atomic_load(&hs->quiescing))
            return refuse_while_stopping(c);
        if (!(r = request_new(hs, c, url, method)))
            return MHD_NO;
        *con_cls = r;
        if (!http_early_checks(hs, r)) {
            http_guard_phase(hs->guard, r->cs, GUARD_BODY);
            return MHD_YES;
        }
        http_guard_phase(hs->guard, r->cs, GUARD_BUSY);
        if (r->too_large)
            http_too_large(hs, r);
        answered_early(r);
        return send_response(r);
    }
    if (*upload_size) {
        http_guard_bytes(hs->guard, r->cs, *upload_size);
        if (http_append_body(hs, r, upload_data, *upload_size) < 0)
            return MHD_NO;
        *upload_size = 0;
        return MHD_YES;
    }
    if (r->deferred) /* resumed: the task has set the response */
        return send_response(r);
    http_guard_phase(hs->guard, r->cs, GUARD_BUSY);
    if (r->too_large || r->over_budget) {
        if (r->too_large)
            http_too_large(hs, r);
        else
            http_over_budget(hs, r);
        return send_response(r);
    }
    const http_route *route = &hs->opt.routes[r->route];
    if (route->fn(hs->opt.ctx, r) == HTTP_DONE)
        return send_response(r);
    pthread_mutex_lock(&r->mu);
    r->deferred = 1;
    int done = r->done;
    if (!done) {
        r->suspended = 1;
        MHD_suspend_connection(c);
    }
    pthread_mutex_unlock(&r->mu);
    return done ? send_response(r) : MHD_YES;
}

/* Logs the request, records its metrics and frees it; completed = 0 when the client
 * went away or the connection failed before the response was sent. */
void http_request_finish(http_server *hs, http_request *r, int completed)
{
    double ms = wall_ms() - r->t0;
    int status = completed ? r->status : 0;
    const char *name = r->route < hs->opt.nroutes ? hs->opt.routes[r->route].name : "unmatched";
    metrics_request(hs->opt.metrics, r->route, status, ms / 1000.0);
    if (logger_requests(hs->opt.log) || status >= 500 || status == 0) {
        json_t *f = json_pack("{s:s, s:s, s:s, s:s, s:i, s:f, s:I, s:I, s:s}", "request_id", r->id,
                              "method", r->method, "path", r->path, "route", name, "status",
                              status, "ms", ms, "bytes_in", (json_int_t)r->len, "bytes_out",
                              (json_int_t)r->resp_len, "client", r->client);
        if (f && r->log_fields)
            json_object_update(f, r->log_fields);
        if (r->proxy[0])
            json_object_set_new(f, "proxy", json_string(r->proxy));
        if (r->forwarded_refused)
            json_object_set_new(f, "forwarded_for", json_string(r->forwarded_refused));
        if (status == 0)
            json_object_set_new(f, "aborted", json_true());
        log_event(hs->opt.log, status >= 500 || status == 0 ? LOG_WARN : LOG_INFO, "request", f);
    }
    atomic_fetch_sub(&hs->inflight, 1);
    request_free(r);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    http_server *hs = cls;
    http_request *r = *con_cls;
    if (!r)
        return;
    http_guard_phase(hs->guard, r->cs, GUARD_HEADERS); /* the next request's clock */
    (void)c;
    http_request_finish(hs, r, toe == MHD_REQUEST_TERMINATED_COMPLETED_OK);
    *con_cls = NULL;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    http_server *hs = cls;
    char msg[512];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    while (n && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = 0;
    long long now = (long long)(wall_ms() / 1000), was = atomic_load(&hs->log_second);
    if (was != now && atomic_compare_exchange_strong(&hs->log_second, &was, now))
        atomic_store(&hs->log_count, 0);
    if (atomic_fetch_add(&hs->log_count, 1) >= HTTP_MHD_LOG_PER_S) {
        atomic_fetch_add(&hs->log_suppressed, 1); /* reported with the next line */
        return;
    }
    json_t *f = json_pack("{s:s}", "detail", msg);
    int suppressed = atomic_exchange(&hs->log_suppressed, 0);
    if (suppressed && f)
        json_object_set_new(f, "suppressed_before", json_integer(suppressed));
    log_event(hs->opt.log, LOG_WARN, "libmicrohttpd", f);
}

static int resolve(const char *host, int port, struct sockaddr_storage *ss, int *v6,
                   swkdd_error *e)
{
    struct addrinfo hints = {0}, *res = NULL;
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE;
    char service[16];
    snprintf(service, sizeof service, "%d", port);
    int rc = getaddrinfo(host, service, &hints, &res);
    if (rc || !res)
        return app_error_set(e, SWKDD_ERR_USAGE, "listen address %s: %s", host, gai_strerror(rc));
    memcpy(ss, res->ai_addr, res->ai_addrlen);
    *v6 = res->ai_family == AF_INET6;
    freeaddrinfo(res);
    return 0;
}

http_server *http_server_alloc(const http_options *opt, swkdd_error *e)
{
    http_server *hs = calloc(1, sizeof *hs);
    if (!hs) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    hs->opt = *opt;
    make_id("rq", hs->boot, sizeof hs->boot); /* rq + six random characters */
    if (!hs->opt.header_timeout_s)
        hs->opt.header_timeout_s = HTTP_DEFAULT_HEADER_TIMEOUT_S;
    unsigned idle_s = hs->opt.header_timeout_s;
    snprintf(hs->keep_alive, sizeof hs->keep_alive, "timeout=%u", idle_s > 1 ? idle_s - 1 : 1);
    if (!hs->opt.max_header_bytes)
        hs->opt.max_header_bytes = HTTP_DEFAULT_MAX_HEADER_BYTES;
    if (!hs->opt.max_headers)
        hs->opt.max_headers = HTTP_DEFAULT_MAX_HEADERS;
    if (!hs->opt.body_budget)
        hs->opt.body_budget = HTTP_DEFAULT_BODY_BUDGET;
    if (!hs->opt.max_json_body)
        hs->opt.max_json_body = HTTP_DEFAULT_MAX_JSON_BODY;
    if (!hs->opt.connection_limit)
        hs->opt.connection_limit = HTTP_DEFAULT_CONNECTION_LIMIT;
    return hs;
}

/* libmicrohttpd's own connection limit: never reached (see http_guard.c). Each of its
 * threads takes an equal share, and a thread can accept more than its share of a burst,
 * so the share is our whole limit plus room for the connections being refused; the
 * descriptor limit is raised to its hard maximum to make room. */
static unsigned mhd_connection_limit(http_server *hs)
{
    unsigned threads = (unsigned)(hs->opt.threads > 0 ? hs->opt.threads : 2);
    unsigned want = (hs->opt.connection_limit + 256) * threads;
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) == 0) {
        if (rl.rlim_cur < rl.rlim_max) {
            rl.rlim_cur = rl.rlim_max;
            setrlimit(RLIMIT_NOFILE, &rl);
            getrlimit(RLIMIT_NOFILE, &rl);
        }
        if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur > 128 && want > rl.rlim_cur - 64)
            want = (unsigned)(rl.rlim_cur - 64);
    }
    unsigned share = want / threads;
    if (share < hs->opt.connection_limit + 128) { /* too few descriptors for our limit */
        unsigned was = hs->opt.connection_limit;
        hs->opt.connection_limit = share > 256 ? share - 128 : share / 2;
        log_event(hs->opt.log, LOG_WARN, "connection limit lowered to fit the descriptor limit",
                  json_pack("{s:i, s:i, s:i}", "asked", (int)was, "connection_limit",
                            (int)hs->opt.connection_limit, "open_files", (int)want));
    }
    return want;
}

static int bound_port(int fd, int asked)
{
    struct sockaddr_storage bound;
    socklen_t len = sizeof bound;
    if (getsockname(fd, (struct sockaddr *)&bound, &len) < 0)
        return asked;
    return ntohs(bound.ss_family == AF_INET6 ? ((struct sockaddr_in6 *)(void *)&bound)->sin6_port
                                             : ((struct sockaddr_in *)(void *)&bound)->sin_port);
}

http_server *http_start(const http_options *opt, swkdd_error *e)
{
    http_server *hs = http_server_alloc(opt, e);
    if (!hs)
        return NULL;
    struct sockaddr_storage ss;
    int v6 = 0;
    if (resolve(opt->host, opt->port, &ss, &v6, e) < 0) {
        free(hs);
        return NULL;
    }
    /* poll(), not epoll: libmicrohttpd 0.9.75's edge-triggered epoll threads were seen to
     * miss a peer's close (CLOSE-WAIT) at their connection limit and, in the soak with
     * hostile clients, on uploads until the idle timeout; poll is level-triggered, and
     * a thousand descriptors a turn cost it little */
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_POLL | MHD_ALLOW_SUSPEND_RESUME |
                     MHD_USE_ERROR_LOG | MHD_USE_NO_LISTEN_SOCKET | MHD_USE_ITC |
                     (v6 ? MHD_USE_IPv6 : 0); /* we accept: http_accept.c */
    /* HTTPS through libmicrohttpd's GnuTLS; the PEM text is copied by libmicrohttpd */
    const char *priorities = opt->tls_priorities ? opt->tls_priorities
                                                 : HTTP_DEFAULT_TLS_PRIORITIES;
    struct MHD_OptionItem tls[] = {{MHD_OPTION_HTTPS_MEM_CERT, 0, (void *)opt->tls_cert_pem},
                                   {MHD_OPTION_HTTPS_MEM_KEY, 0, (void *)opt->tls_key_pem},
                                   {MHD_OPTION_HTTPS_PRIORITIES, 0, (void *)priorities},
                                   {MHD_OPTION_END, 0, NULL}};
    int use_tls = opt->tls_cert_pem && opt->tls_key_pem;
    if (use_tls && MHD_is_feature_supported(MHD_FEATURE_TLS) != MHD_YES) {
        free(hs);
        app_error_set(e, SWKDD_ERR_USAGE, "this libmicrohttpd was built without TLS support");
        return NULL;
    }
    if (use_tls)
        flags |= MHD_USE_TLS;
    else
        tls[0].option = MHD_OPTION_END;
    /* Room for headers a little over our limit, so that we answer them with our 431
     * (libmicrohttpd answers a request that does not fit in the pool itself). */
    size_t pool = 2 * hs->opt.max_header_bytes + ((size_t)16 << 10);
    if (pool < ((size_t)32 << 10))
        pool = (size_t)32 << 10;
    unsigned mhd_limit = mhd_connection_limit(hs);
    /* bodies and buffers over HTTP_TRIM_AFTER are their own mappings, returned to the
     * system when freed (a fixed threshold: glibc's sliding one would move up to 32 MB
     * after the first big free and keep later bodies in the heap) */
    mallopt(M_MMAP_THRESHOLD, (int)HTTP_TRIM_AFTER);
    int lfd = http_listen_socket(&ss, v6);
    if (lfd < 0) {
        app_error_set(e, APP_ERR_UNAVAILABLE, "cannot listen on %s:%d: %s", opt->host, opt->port,
                      strerror(errno));
        free(hs);
        return NULL;
    }
    if (!(hs->guard = http_guard_start(hs))) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        close(lfd);
        free(hs);
        return NULL;
    }
    hs->d = MHD_start_daemon(
        flags, 0, NULL, NULL, on_request, hs, MHD_OPTION_EXTERNAL_LOGGER, mhd_log, hs,
        MHD_OPTION_THREAD_POOL_SIZE, (unsigned)(opt->threads > 0 ? opt->threads : 2),
        MHD_OPTION_CONNECTION_LIMIT, mhd_limit, MHD_OPTION_URI_LOG_CALLBACK, uri_seen, hs,
        MHD_OPTION_CONNECTION_TIMEOUT, opt->connection_timeout_s ? opt->connection_timeout_s : 60u,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, hs,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, pool,
        MHD_OPTION_NOTIFY_CONNECTION, http_guard_notify, hs->guard, MHD_OPTION_ARRAY, tls,
        MHD_OPTION_END);
    if (hs->d && !(hs->acceptor = http_acceptor_start(hs->d, lfd))) {
        MHD_stop_daemon(hs->d);
        hs->d = NULL;
    }
    if (!hs->d) {
        close(lfd);
        http_guard_free(hs->guard);
        if (use_tls)
            app_error_set(e, SWKDD_ERR_USAGE, "cannot start HTTPS on %s:%d: is the address in "
                          "use, are the certificate and key not a matching PEM pair, or is "
                          "--tls-priorities not a GnuTLS priority string? (see the "
                          "libmicrohttpd lines of the log)", opt->host, opt->port);
        else
            app_error_set(e, APP_ERR_UNAVAILABLE, "cannot listen on %s:%d (in use, or not an "
                          "address of this machine?)", opt->host, opt->port);
        free(hs);
        return NULL;
    }
    hs->port = bound_port(lfd, opt->port);
    return hs;
}

int http_port(const http_server *hs) { return hs->port; }
/* Stops taking new work: requests that arrive from now on are answered 503 with
 * Retry-After while the ones in flight finish. MHD_quiesce_daemon is not used: with an
 * epoll thread pool (as this daemon had), libmicrohttpd 0.9.75 aborts the process ("Failed to remove listen FD
 * from epoll set") when a worker had already dropped the listen socket at its
 * connection limit. */
void http_quiesce(http_server *hs)
{
    atomic_store(&hs->quiescing, 1);
}

static enum MHD_Result refuse_while_stopping(struct MHD_Connection *c)
{
    static const char body[] = "{\"error\": {\"code\": \"shutting_down\", \"message\": "
                               "\"the daemon is shutting down\", \"detail\": null}}";
    struct MHD_Response *resp = MHD_create_response_from_buffer(
        sizeof body - 1, (void *)body, MHD_RESPMEM_PERSISTENT);
    if (!resp)
        return MHD_NO;
    MHD_add_response_header(resp, "Content-Type", "application/json");
    MHD_add_response_header(resp, "Retry-After", "5");
    MHD_add_response_header(resp, "Connection", "close");
    enum MHD_Result ret = MHD_queue_response(c, MHD_HTTP_SERVICE_UNAVAILABLE, resp);
    MHD_destroy_response(resp);
    return ret;
}
int http_inflight(http_server *hs) { return atomic_load(&hs->inflight); }

void http_stop(http_server *hs)
{
    if (!hs)
        return;
    http_acceptor_stop(hs->acceptor); /* no new connection from here on */
    http_guard_stop(hs->guard); /* the sweeper goes first: the daemon frees the states */
    if (hs->d)
        MHD_stop_daemon(hs->d);
    http_guard_free(hs->guard);
    free(hs);
}
