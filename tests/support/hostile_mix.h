/*
 * hostile_mix.h — a mix of hostile clients against a running daemon, with one
 * well-behaved client on another address whose searches are timed: shared by the
 * hostile-load test (tests/test_hostile_load.c) and `make soak` (bench/soak.c).
 *
 * The attackers, each a thread on its own loopback source addresses (bind()):
 * slowloris (headers a byte at a time, 127.0.0.2-3), slow bodies (127.0.0.4), oversized
 * bodies sent at full speed (a 250 MB Content-Length, a 2 MB JSON array, and 7 MB of
 * garbage as a mesh, which is read whole, 127.0.0.5), floods of half-open connections
 * beyond the connection limit (127.0.0.6-13), and 7 MB uploads held open but for their
 * last byte (127.0.0.14). The well-behaved client
 * (127.0.0.20) sends one search every 50 ms on a fresh connection and records how long
 * each took to be answered (-1 when it was not within 5 s: closed, refused, not a 200, or
 * a 200 without the expected text). Every loop is bounded by the stop flag; only loopback
 * addresses are used. How many took longer than MIX_SEARCH_BUDGET_MS is a figure that
 * `make soak` reports; the test asserts only that each was answered, correctly.
 *
 * Include server_harness.h and raw_client.h first.
 */
#ifndef SWKDD_HOSTILE_MIX_H
#define SWKDD_HOSTILE_MIX_H

#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <sys/time.h>

#define MIX_MAX_SOCKS 64

typedef struct {
    int port;
    const char *search; /* the well-behaved client's JSON body */
    const char *expect; /* text every answer must hold (NULL: any 200) */
    atomic_int stop;
    pthread_t t[6];
    int nthreads;
    /* the well-behaved client */
    double *ms;         /* per search; < 0 = not answered with a 200 */
    size_t n, cap;
    pthread_mutex_t mu;
    atomic_long attacks; /* attacking connections opened */
    /* why searches went unanswered: no connection, no answer in 5 s, another status, a
     * 200 without the expected text */
    atomic_long no_connect, no_answer, not_200, wrong;
    char last_status[64];
} hostile_mix;

/* A connected socket from src, with send/receive timeouts; -1 when not possible. */
static inline int mix_connect(int port, const char *src, int timeout_ms)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    struct sockaddr_in from = {.sin_family = AF_INET};
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    inet_pton(AF_INET, src, &from.sin_addr);
    if (fd < 0)
        return -1;
    /* a connection the daemon does not accept must not hold the attacker forever */
    struct pollfd p = {fd, POLLOUT, 0};
    int err = 0;
    socklen_t len = sizeof err;
    if (bind(fd, (struct sockaddr *)&from, sizeof from) < 0 ||
        (connect(fd, (struct sockaddr *)&a, sizeof a) < 0 &&
         (errno != EINPROGRESS || poll(&p, 1, timeout_ms) != 1 ||
          getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0 || err))) {
        close(fd);
        return -1;
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    struct timeval tv = {timeout_ms / 1000, (timeout_ms % 1000) * 1000};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    return fd;
}

/* Whether the server has closed fd (without waiting); data waiting is dropped. */
static inline int mix_gone(int fd)
{
    char buf[4096];
    ssize_t k = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return k == 0 || (k < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
}

/* Keeps up to per_addr connections on each source open, each sending its text a byte
 * (or step bytes) every interval_ms; a closed one is opened again. */
static inline void mix_drip(hostile_mix *m, const char *const *src, int nsrc, int per_addr,
                            const char *head, const char *drip, size_t step, int interval_ms)
{
    int fd[MIX_MAX_SOCKS];
    size_t at[MIX_MAX_SOCKS];
    int n = nsrc * per_addr > MIX_MAX_SOCKS ? MIX_MAX_SOCKS : nsrc * per_addr;
    for (int i = 0; i < n; i++)
        fd[i] = -1;
    while (!atomic_load(&m->stop)) {
        for (int i = 0; i < n && !atomic_load(&m->stop); i++) {
            if (fd[i] >= 0 && mix_gone(fd[i])) {
                close(fd[i]);
                fd[i] = -1;
            }
            if (fd[i] < 0 && (fd[i] = mix_connect(m->port, src[i % nsrc], 1000)) >= 0) {
                atomic_fetch_add(&m->attacks, 1);
                at[i] = 0;
                if (head && raw_send(fd[i], head, strlen(head)) < 0) {
                    close(fd[i]);
                    fd[i] = -1;
                }
                continue;
            }
            if (fd[i] < 0)
                continue;
            size_t len = strlen(drip), k = step < len - at[i] ? step : len - at[i];
            if (k && send(fd[i], drip + at[i], k, MSG_NOSIGNAL | MSG_DONTWAIT) > 0)
                at[i] += k;
        }
        harness_sleep_ms(interval_ms);
    }
    for (int i = 0; i < n; i++)
        if (fd[i] >= 0)
            close(fd[i]);
}

static inline void *mix_slowloris(void *arg)
{
    static const char *const src[] = {"127.0.0.2", "127.0.0.3"};
    static const char text[] = "POST /v1/search HTTP/1.1\r\nHost: x\r\nX-A: aaaaaaaaaaaaaaaaaaaa"
                               "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n";
    mix_drip(arg, src, 2, 24, NULL, text, 1, 300);
    return NULL;
}

static inline void *mix_slow_body(void *arg)
{
    static const char *const src[] = {"127.0.0.4"};
    static const char head[] = "POST /v1/skulls HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
                               "Content-Length: 2000000\r\n\r\n";
    static char body[4096];
    for (size_t i = 0; i + 1 < sizeof body; i++)
        body[i] = i % 16 == 15 ? '\n' : 'v';
    mix_drip(arg, src, 1, 12, head, body, 64, 300);
    return NULL;
}

/* Sends up to max bytes of filler as fast as the server takes them, then closes. */
static inline void mix_blast(hostile_mix *m, const char *src, const char *head, size_t max)
{
    static char chunk[65536];
    memset(chunk, '1', sizeof chunk);
    int fd = mix_connect(m->port, src, 500);
    if (fd < 0)
        return;
    atomic_fetch_add(&m->attacks, 1);
    size_t sent = 0;
    if (raw_send(fd, head, strlen(head)) == 0)
        while (sent < max && !atomic_load(&m->stop)) {
            ssize_t k = send(fd, chunk, sizeof chunk, MSG_NOSIGNAL);
            if (k <= 0)
                break;
            sent += (size_t)k;
        }
    close(fd);
}

static inline void *mix_oversized(void *arg)
{
    hostile_mix *m = arg;
    static const char huge[] = "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: model/stl\r\n"
                               "Content-Length: 250000000\r\n\r\n";
    static const char json[] = "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: "
                               "application/json\r\nContent-Length: 2000000\r\n\r\n[";
    static const char whole[] = "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: "
                                "model/stl\r\nContent-Length: 7000000\r\n\r\n";
    const char *const kinds[] = {huge, json, whole};
    for (int i = 0; !atomic_load(&m->stop); i++) {
        /* the third is read whole (7 MB within the upload limit), then refused */
        mix_blast(m, "127.0.0.5", kinds[i % 3], i % 3 == 2 ? 7000000 : (size_t)4 << 20);
        harness_sleep_ms(20);
    }
    return NULL;
}

/* 320 connections at once from eight addresses (more than a 256 connection limit), each
 * with half a request, held half a second, then all closed by the client. */
static inline void *mix_flood(void *arg)
{
    enum { FLOOD = 320 };
    hostile_mix *m = arg;
    const char *partial = "POST /v1/skulls HTTP/1.1\r\nHost: x\r\n";
    char src[8][24];
    for (unsigned a = 0; a < 8; a++)
        snprintf(src[a], sizeof src[a], "127.0.0.%u", (6 + a) & 0xffu);
    int fd[FLOOD];
    while (!atomic_load(&m->stop)) {
        for (int i = 0; i < FLOOD; i++) {
            fd[i] = mix_connect(m->port, src[i % 8], 500);
            if (fd[i] >= 0) {
                atomic_fetch_add(&m->attacks, 1);
                send(fd[i], partial, strlen(partial), MSG_NOSIGNAL | MSG_DONTWAIT);
            }
        }
        harness_sleep_ms(500);
        for (int i = 0; i < FLOOD; i++)
            if (fd[i] >= 0)
                close(fd[i]);
        harness_sleep_ms(100);
    }
    return NULL;
}

/* Ten uploads of 7 MB (within the upload limit) sent but for their last byte and held
 * (127.0.0.14): bodies the daemon holds in memory until the client goes. */
static inline void *mix_held(void *arg)
{
    enum { HELD = 10, SIZE = 7000000 };
    hostile_mix *m = arg;
    static const char head[] = "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: model/stl\r\n"
                               "Content-Length: 7000000\r\n\r\n";
    char *body = calloc(1, SIZE);
    int fd[HELD];
    while (body && !atomic_load(&m->stop)) {
        for (int i = 0; i < HELD && !atomic_load(&m->stop); i++)
            if ((fd[i] = mix_connect(m->port, "127.0.0.14", 500)) >= 0) {
                atomic_fetch_add(&m->attacks, 1);
                if (raw_send(fd[i], head, sizeof head - 1) == 0)
                    raw_send(fd[i], body, SIZE - 1);
            }
        for (int t = 0; t < 40 && !atomic_load(&m->stop); t++) /* 2 s */
            harness_sleep_ms(50);
        for (int i = 0; i < HELD; i++)
            if (fd[i] >= 0)
                close(fd[i]);
    }
    free(body);
    return NULL;
}

/* One search on a fresh connection from 127.0.0.20: ms until the 200, -1 otherwise. */
static inline double mix_search_once(hostile_mix *m)
{
    char head[256], resp[2048];
    double t0 = harness_now_ms();
    int fd = mix_connect(m->port, "127.0.0.20", 5000);
    if (fd < 0) {
        atomic_fetch_add(&m->no_connect, 1);
        return -1;
    }
    int n = snprintf(head, sizeof head, "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: "
                     "application/json\r\nContent-Length: %zu\r\nConnection: close\r\n\r\n",
                     strlen(m->search));
    resp[0] = 0;
    if (raw_send(fd, head, (size_t)n) == 0 && raw_send(fd, m->search, strlen(m->search)) == 0)
        raw_closed(fd, 5000, resp, sizeof resp);
    close(fd);
    if (!strncmp(resp, "HTTP/1.1 200", 12) && (!m->expect || strstr(resp, m->expect)))
        return harness_now_ms() - t0;
    if (!strncmp(resp, "HTTP/1.1 200", 12)) {
        atomic_fetch_add(&m->wrong, 1);
        return -1;
    }
    atomic_fetch_add(resp[0] ? &m->not_200 : &m->no_answer, 1);
    if (resp[0]) {
        pthread_mutex_lock(&m->mu);
        snprintf(m->last_status, sizeof m->last_status, "%.*s", (int)strcspn(resp, "\r\n"), resp);
        pthread_mutex_unlock(&m->mu);
    }
    return -1;
}

static inline void *mix_good_client(void *arg)
{
    hostile_mix *m = arg;
    while (!atomic_load(&m->stop)) {
        double ms = mix_search_once(m);
        pthread_mutex_lock(&m->mu);
        if (m->n == m->cap) {
            size_t cap = m->cap ? 2 * m->cap : 1024;
            double *p = realloc(m->ms, cap * sizeof *p);
            if (p) {
                m->ms = p;
                m->cap = cap;
            }
        }
        if (m->n < m->cap)
            m->ms[m->n++] = ms;
        pthread_mutex_unlock(&m->mu);
        harness_sleep_ms(50);
    }
    return NULL;
}

/* 0 when every thread started (the 127.0.0.x sources must be bindable); attackers 0:
 * the well-behaved client alone (the figures to compare with). expect: see hostile_mix. */
static inline int hostile_mix_start(hostile_mix *m, int port, const char *search,
                                    const char *expect, int attackers)
{
    memset(m, 0, sizeof *m);
    m->port = port;
    m->search = search;
    m->expect = expect;
    pthread_mutex_init(&m->mu, NULL);
    int probe = mix_connect(port, "127.0.0.20", 1000);
    if (probe < 0)
        return -1;
    close(probe);
    void *(*fn[])(void *) = {mix_good_client, mix_slowloris, mix_slow_body, mix_oversized,
                             mix_flood, mix_held};
    int want = attackers ? 6 : 1;
    for (int i = 0; i < want; i++)
        if (pthread_create(&m->t[m->nthreads], NULL, fn[i], m) == 0)
            m->nthreads++;
    return m->nthreads == want ? 0 : -1;
}

static inline void hostile_mix_stop(hostile_mix *m)
{
    atomic_store(&m->stop, 1);
    for (int i = 0; i < m->nthreads; i++)
        pthread_join(m->t[i], NULL);
    m->nthreads = 0;
}

static inline int mix_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The well-behaved client's latency budget: a benchmark's figure (`make soak` reports the
 * searches over it), never a test's assertion. */
#define MIX_SEARCH_BUDGET_MS 1000.0

/* The well-behaved client's figures: searches, unanswered, p50, p99, max (ms), and the
 * answered searches that took longer than MIX_SEARCH_BUDGET_MS. */
typedef struct {
    size_t searches, unanswered;
    double p50, p99, max;
    size_t over_budget;
} mix_latency;

static inline mix_latency hostile_mix_latency(hostile_mix *m)
{
    mix_latency l = {m->n, 0, 0, 0, 0, 0};
    double *ok = malloc((m->n + 1) * sizeof *ok);
    size_t k = 0;
    for (size_t i = 0; ok && i < m->n; i++) {
        if (m->ms[i] < 0)
            l.unanswered++;
        else {
            l.over_budget += m->ms[i] > MIX_SEARCH_BUDGET_MS;
            ok[k++] = m->ms[i];
        }
    }
    if (ok && k) {
        qsort(ok, k, sizeof *ok, mix_cmp);
        l.p50 = ok[k / 2];
        l.p99 = ok[(size_t)(0.99 * (double)(k - 1))];
        l.max = ok[k - 1];
    }
    free(ok);
    return l;
}

static inline void hostile_mix_free(hostile_mix *m)
{
    free(m->ms);
    pthread_mutex_destroy(&m->mu);
}

#endif
