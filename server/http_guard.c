/*
 * http_guard.c — drops clients that send a request too slowly (see http_internal.h).
 *
 * The slowloris attack keeps a connection alive by sending a byte just before each idle
 * timeout; a few hundred such connections take every slot of the connection limit.
 * libmicrohttpd has no total-time limit and does not call the application before the
 * headers are complete, so the guard keeps its own record of every connection (created
 * and destroyed by libmicrohttpd's connection notifications), the HTTP threads note the
 * phase of its current request, and a sweeper thread shuts down the socket of one that
 * is late: the headers (counted from the connection's start, or the end of the previous
 * request on a kept-alive connection) after request_timeout_s, the body after
 * request_timeout_s plus its length at min_upload_rate; likewise the response, from the
 * moment it is queued (a client reading it a byte at a time holds its memory). The time a
 * request spends being computed does not count. shutdown() leaves the descriptor
 * open, so libmicrohttpd sees the connection end and closes it the ordinary way; the
 * record is unlinked under the same mutex before libmicrohttpd closes the descriptor,
 * so a descriptor the sweeper shuts down is always still that connection's.
 */
#include "http_internal.h"

#include <arpa/inet.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "record.h"

#define SWEEP_MS 200

struct http_conn_state {
    http_conn_state *prev, *next;
    MHD_socket fd;
    int phase;
    double start_ms; /* this request's start (or the connection's) */
    size_t bytes;    /* body bytes received */
    int dropped;
    char client[64];
};

struct http_guard {
    http_server *hs;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    http_conn_state *head;
    int stop, running;
    pthread_t thread;
    double timeout_ms, rate; /* bytes per ms */
};

static void client_of(struct MHD_Connection *c, char *out, size_t size)
{
    snprintf(out, size, "?");
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    if (!ci || !ci->client_addr)
        return;
    const struct sockaddr *sa = ci->client_addr;
    if (sa->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in *)(const void *)sa)->sin_addr, out,
                  (socklen_t)size);
    else if (sa->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr, out,
                  (socklen_t)size);
}

void http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode code)
{
    http_guard *g = cls;
    if (code == MHD_CONNECTION_NOTIFY_STARTED) {
        http_conn_state *cs = calloc(1, sizeof *cs);
        const union MHD_ConnectionInfo *ci =
            MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
        *socket_context = cs;
        if (!cs || !ci) /* not guarded: the idle timeout still applies */
            return;
        cs->fd = ci->connect_fd;
        cs->start_ms = wall_ms();
        client_of(c, cs->client, sizeof cs->client);
        pthread_mutex_lock(&g->mu);
        cs->next = g->head;
        if (g->head)
            g->head->prev = cs;
        g->head = cs;
        pthread_mutex_unlock(&g->mu);
        return;
    }
    http_conn_state *cs = *socket_context;
    *socket_context = NULL;
    if (!cs)
        return;
    pthread_mutex_lock(&g->mu);
    if (cs->prev || g->head == cs) { /* linked (not when FD info was missing) */
        if (cs->prev)
            cs->prev->next = cs->next;
        else
            g->head = cs->next;
        if (cs->next)
            cs->next->prev = cs->prev;
    }
    pthread_mutex_unlock(&g->mu);
    free(cs);
}

http_conn_state *http_guard_state(struct MHD_Connection *c)
{
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
    return ci ? ci->socket_context : NULL;
}

void http_guard_phase(http_guard *g, http_conn_state *cs, int phase)
{
    if (!g || !cs)
        return;
    pthread_mutex_lock(&g->mu);
    if (phase == GUARD_HEADERS) { /* a new request begins on this connection */
        cs->start_ms = wall_ms();
        cs->bytes = 0;
    }
    cs->phase = phase;
    pthread_mutex_unlock(&g->mu);
}

void http_guard_sending(http_guard *g, http_conn_state *cs, size_t n)
{
    if (!g || !cs)
        return;
    pthread_mutex_lock(&g->mu);
    cs->phase = GUARD_SENDING;
    cs->start_ms = wall_ms();
    cs->bytes = n;
    pthread_mutex_unlock(&g->mu);
}

void http_guard_bytes(http_guard *g, http_conn_state *cs, size_t n)
{
    if (!g || !cs)
        return;
    pthread_mutex_lock(&g->mu);
    cs->bytes += n;
    pthread_mutex_unlock(&g->mu);
}

/* Whether the connection is behind its deadline at now. */
static int late(const http_guard *g, const http_conn_state *cs, double now)
{
    double elapsed = now - cs->start_ms;
    if (cs->phase == GUARD_HEADERS)
        return elapsed > g->timeout_ms;
    if (cs->phase == GUARD_BODY || cs->phase == GUARD_SENDING)
        return elapsed > g->timeout_ms + (double)cs->bytes / g->rate;
    return 0; /* being answered: the handler's time is not the client's */
}

static void sweep(http_guard *g)
{
    double now = wall_ms();
    int n = 0;
    char who[4][64];
    int phase[4];
    pthread_mutex_lock(&g->mu);
    for (http_conn_state *cs = g->head; cs; cs = cs->next) {
        if (cs->dropped || !late(g, cs, now))
            continue;
        cs->dropped = 1;
        shutdown(cs->fd, SHUT_RDWR);
        if (n < 4) {
            snprintf(who[n], sizeof who[n], "%s", cs->client);
            phase[n] = cs->phase;
        }
        n++;
    }
    pthread_mutex_unlock(&g->mu);
    for (int i = 0; i < n && i < 4; i++) /* logged outside the lock */
        log_event(g->hs->opt.log, LOG_WARN, "dropped a slow client",
                  json_pack("{s:s, s:s, s:i}", "client", who[i], "phase",
                            phase[i] == GUARD_HEADERS ? "headers"
                            : phase[i] == GUARD_BODY  ? "body"
                                                      : "response",
                            "timeout_s",
                            (int)(g->timeout_ms / 1000)));
}

static void *sweeper(void *arg)
{
    http_guard *g = arg;
    pthread_mutex_lock(&g->mu);
    while (!g->stop) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += SWEEP_MS * 1000000L;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&g->cv, &g->mu, &ts);
        if (g->stop)
            break;
        pthread_mutex_unlock(&g->mu);
        sweep(g);
        pthread_mutex_lock(&g->mu);
    }
    pthread_mutex_unlock(&g->mu);
    return NULL;
}

http_guard *http_guard_start(http_server *hs)
{
    http_guard *g = calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->hs = hs;
    g->timeout_ms = 1000.0 * (hs->opt.request_timeout_s ? hs->opt.request_timeout_s
                                                        : HTTP_DEFAULT_REQUEST_TIMEOUT_S);
    g->rate = (double)(hs->opt.min_upload_rate ? hs->opt.min_upload_rate
                                               : HTTP_DEFAULT_MIN_UPLOAD_RATE) / 1000.0;
    pthread_mutex_init(&g->mu, NULL);
    pthread_cond_init(&g->cv, NULL);
    if (pthread_create(&g->thread, NULL, sweeper, g) == 0)
        g->running = 1;
    return g;
}

void http_guard_stop(http_guard *g)
{
    if (!g || !g->running)
        return;
    pthread_mutex_lock(&g->mu);
    g->stop = 1;
    pthread_cond_signal(&g->cv);
    pthread_mutex_unlock(&g->mu);
    pthread_join(g->thread, NULL);
    g->running = 0;
}

void http_guard_free(http_guard *g)
{
    if (!g)
        return;
    http_guard_stop(g);
    pthread_mutex_destroy(&g->mu);
    pthread_cond_destroy(&g->cv);
    free(g);
}
