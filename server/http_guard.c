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
 * request spends being computed does not count. The headers have their own, short
 * header_timeout_s (a well-behaved client sends them in one packet).
 *
 * The guard also owns the connection limits. libmicrohttpd's own limit is set far above
 * ours and never reached: at its limit libmicrohttpd 0.9.75's epoll threads stop
 * noticing peers that closed (CLOSE-WAIT until a timeout), so the daemon went off the air
 * for minutes after a flood. Instead each new connection is counted here by address:
 * beyond the per-address limit it is shut at once; at the global limit a newcomer takes
 * the slot of the oldest connection still waiting for its headers from the address that
 * holds the most (when that address holds more than the newcomer's plus one), else it is
 * shut. So one address cannot take every slot, and a client on an address with few
 * connections is served while another address floods. shutdown() leaves the descriptor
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

#include "ids_time.h"

#define SWEEP_MS 200
#define ADDR_BUCKETS 1024

typedef struct addr_slot addr_slot;
struct addr_slot { /* one client address and its live connections, oldest first */
    addr_slot *next;
    unsigned char key[17]; /* family byte + address */
    unsigned live;
    http_conn_state *first, *last;
};

/* (the fields flagged by the URI callback are in http_internal.h's http_conn_flags) */
struct http_conn_state {
    http_conn_state *prev, *next;   /* every connection */
    http_conn_state *aprev, *anext; /* the live ones of its address */
    addr_slot *slot;                /* NULL once it no longer counts */
    MHD_socket fd;
    int phase;
    double start_ms; /* this request's start (or the connection's) */
    size_t bytes;    /* body bytes received */
    double last_ms;  /* the last body bytes (or the start of the body) */
    int dropped;
    http_conn_flags flags;
    char client[64];
};

struct http_guard {
    http_server *hs;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    http_conn_state *head;
    addr_slot *addr[ADDR_BUCKETS];
    unsigned live, limit, per_ip;
    long refused_per_ip, refused_full, evicted; /* since the last report */
    int stop, running;
    pthread_t thread;
    double timeout_ms, header_ms, rate; /* bytes per ms */
    http_linger *linger;
};

/* The client's address as text and as a hash key (family byte + address bytes). */
static void client_of(struct MHD_Connection *c, char *out, size_t size, unsigned char key[17])
{
    snprintf(out, size, "?");
    memset(key, 0, 17);
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    if (!ci || !ci->client_addr)
        return;
    const struct sockaddr *sa = ci->client_addr;
    if (sa->sa_family == AF_INET) {
        const struct in_addr *a = &((const struct sockaddr_in *)(const void *)sa)->sin_addr;
        inet_ntop(AF_INET, a, out, (socklen_t)size);
        key[0] = 4;
        memcpy(key + 1, a, 4);
    } else if (sa->sa_family == AF_INET6) {
        const struct in6_addr *a = &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr;
        inet_ntop(AF_INET6, a, out, (socklen_t)size);
        key[0] = 6;
        memcpy(key + 1, a, 16);
    }
}

static addr_slot **bucket_of(http_guard *g, const unsigned char key[17])
{
    unsigned h = 2166136261u;
    for (int i = 0; i < 17; i++)
        h = (h ^ key[i]) * 16777619u;
    return &g->addr[h % ADDR_BUCKETS];
}

static addr_slot *slot_get(http_guard *g, const unsigned char key[17])
{
    addr_slot **b = bucket_of(g, key);
    for (addr_slot *a = *b; a; a = a->next)
        if (!memcmp(a->key, key, 17))
            return a;
    addr_slot *a = calloc(1, sizeof *a);
    if (a) {
        memcpy(a->key, key, 17);
        a->next = *b;
        *b = a;
    }
    return a;
}

/* An address with no live connection left is forgotten. */
static void slot_forget(http_guard *g, addr_slot *a)
{
    if (a->live)
        return;
    addr_slot **p = bucket_of(g, a->key);
    while (*p != a)
        p = &(*p)->next;
    *p = a->next;
    free(a);
}

/* The connection stops counting against its address and the limit (under g->mu). */
static void uncount(http_guard *g, http_conn_state *cs)
{
    addr_slot *a = cs->slot;
    if (!a)
        return;
    if (cs->aprev)
        cs->aprev->anext = cs->anext;
    else
        a->first = cs->anext;
    if (cs->anext)
        cs->anext->aprev = cs->aprev;
    else
        a->last = cs->aprev;
    cs->slot = NULL;
    g->live--;
    a->live--;
    slot_forget(g, a);
}

static void count(http_guard *g, http_conn_state *cs, addr_slot *a)
{
    cs->slot = a;
    cs->aprev = a->last;
    if (a->last)
        a->last->anext = cs;
    else
        a->first = cs;
    a->last = cs;
    a->live++;
    g->live++;
}

/* Shuts the connection's socket; libmicrohttpd then closes it as a client that left. */
static void drop(http_guard *g, http_conn_state *cs)
{
    cs->dropped = 1;
    uncount(g, cs);
    shutdown(cs->fd, SHUT_RDWR);
}

/* At the global limit: the oldest connection waiting for its headers, from the address
 * that holds the most connections, when that is more than newcomers + 1. */
static http_conn_state *eviction_victim(http_guard *g, unsigned newcomers)
{
    http_conn_state *victim = NULL;
    unsigned most = newcomers + 1;
    for (int b = 0; b < ADDR_BUCKETS; b++)
        for (addr_slot *a = g->addr[b]; a; a = a->next) {
            if (a->live <= most)
                continue;
            for (http_conn_state *cs = a->first; cs; cs = cs->anext)
                if (cs->phase == GUARD_HEADERS) {
                    victim = cs;
                    most = a->live;
                    break;
                }
        }
    return victim;
}

/* Whether a new connection from slot a may stay (under g->mu); may evict another. */
static int admit(http_guard *g, addr_slot *a)
{
    if (g->per_ip && a->live >= g->per_ip) {
        g->refused_per_ip++;
        return 0;
    }
    if (g->live < g->limit)
        return 1;
    http_conn_state *victim = eviction_victim(g, a->live);
    if (!victim) {
        g->refused_full++;
        return 0;
    }
    drop(g, victim);
    g->evicted++;
    return 1;
}

static void connection_started(http_guard *g, struct MHD_Connection *c, void **socket_context)
{
    http_conn_state *cs = calloc(1, sizeof *cs);
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    *socket_context = cs;
    if (!cs || !ci) /* not guarded: the idle timeout still applies */
        return;
    unsigned char key[17];
    cs->fd = ci->connect_fd;
    cs->start_ms = wall_ms();
    client_of(c, cs->client, sizeof cs->client, key);
    pthread_mutex_lock(&g->mu);
    cs->next = g->head;
    if (g->head)
        g->head->prev = cs;
    g->head = cs;
    addr_slot *a = slot_get(g, key);
    if (a && admit(g, a))
        count(g, cs, a);
    else if (a)
        slot_forget(g, a);
    if (!cs->slot) {
        cs->dropped = 1;
        shutdown(cs->fd, SHUT_RDWR);
    }
    pthread_mutex_unlock(&g->mu);
}

void http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
                       enum MHD_ConnectionNotificationCode code)
{
    http_guard *g = cls;
    if (code == MHD_CONNECTION_NOTIFY_STARTED) {
        connection_started(g, c, socket_context);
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
        uncount(g, cs);
    }
    int linger = cs->flags.linger && !cs->dropped;
    pthread_mutex_unlock(&g->mu);
    if (linger) /* the descriptor is still open: libmicrohttpd closes it after this */
        http_linger_add(g->linger, cs->fd);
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
    if (phase == GUARD_BODY)
        cs->last_ms = wall_ms();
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
    cs->last_ms = wall_ms();
    pthread_mutex_unlock(&g->mu);
}

/* Whether the connection is behind its deadline at now. */
static int late(const http_guard *g, const http_conn_state *cs, double now)
{
    double elapsed = now - cs->start_ms;
    if (cs->phase == GUARD_HEADERS)
        return elapsed > g->header_ms;
    /* a body that stops arriving for twice the header time is dropped too: the average
     * rate would let it sit for minutes, and under heavy load libmicrohttpd 0.9.75 was
     * seen to miss a peer's close on such a connection until its idle timeout; the
     * shutdown wakes it */
    if (cs->phase == GUARD_BODY && now - cs->last_ms > 2 * g->header_ms)
        return 1;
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
        drop(g, cs);
        if (n < 4) {
            snprintf(who[n], sizeof who[n], "%s", cs->client);
            phase[n] = cs->phase;
        }
        n++;
    }
    long per_ip = g->refused_per_ip, full = g->refused_full, evicted = g->evicted;
    unsigned live = g->live;
    g->refused_per_ip = g->refused_full = g->evicted = 0;
    pthread_mutex_unlock(&g->mu);
    for (int i = 0; i < n && i < 4; i++) /* logged outside the lock */
        log_event(g->hs->opt.log, LOG_WARN, "dropped a slow client",
                  json_pack("{s:s, s:s, s:i}", "client", who[i], "phase",
                            phase[i] == GUARD_HEADERS ? "headers"
                            : phase[i] == GUARD_BODY  ? "body"
                                                      : "response",
                            "timeout_s",
                            (int)((phase[i] == GUARD_HEADERS ? g->header_ms : g->timeout_ms) /
                                  1000)));
    if (per_ip || full || evicted) /* a flood is one line per sweep, not one per socket */
        log_event(g->hs->opt.log, LOG_WARN, "connections refused",
                  json_pack("{s:I, s:I, s:I, s:i, s:i, s:i}", "over_per_address_limit",
                            (json_int_t)per_ip, "over_connection_limit", (json_int_t)full,
                            "idle_evicted", (json_int_t)evicted, "open", (int)live,
                            "connection_limit", (int)g->limit, "per_address_limit",
                            (int)g->per_ip));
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
    g->header_ms = 1000.0 * hs->opt.header_timeout_s; /* its default set by http_server_alloc */
    g->rate = (double)(hs->opt.min_upload_rate ? hs->opt.min_upload_rate
                                               : HTTP_DEFAULT_MIN_UPLOAD_RATE) / 1000.0;
    g->limit = hs->opt.connection_limit ? hs->opt.connection_limit
                                        : HTTP_DEFAULT_CONNECTION_LIMIT;
    g->per_ip = hs->opt.per_ip_connection_limit;
    if (!(g->linger = http_linger_start())) {
        free(g);
        return NULL;
    }
    pthread_mutex_init(&g->mu, NULL);
    pthread_cond_init(&g->cv, NULL);
    if (pthread_create(&g->thread, NULL, sweeper, g) == 0)
        g->running = 1;
    return g;
}

http_conn_flags *http_guard_flags(http_conn_state *cs) { return cs ? &cs->flags : NULL; }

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
    http_linger_stop(g->linger); /* after the daemon: no connection adds to it now */
    for (int b = 0; b < ADDR_BUCKETS; b++)
        while (g->addr[b]) {
            addr_slot *a = g->addr[b];
            g->addr[b] = a->next;
            free(a);
        }
    pthread_mutex_destroy(&g->mu);
    pthread_cond_destroy(&g->cv);
    free(g);
}
