/*
 * metrics.c — counters and fixed-bucket histograms in relaxed atomics (see metrics.h).
 *
 * Why fixed buckets: Prometheus aggregates histograms across scrapes and instances
 * only if the bucket bounds never change. Status codes are counted per route for the
 * statuses the API uses; anything else goes to "other".
 */
#include "metrics.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double LATENCY_BOUNDS[] = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                        0.1,    0.25,  0.5,    1,     2.5,  5,     10};
#define NLAT (sizeof LATENCY_BOUNDS / sizeof LATENCY_BOUNDS[0])
static const double COMPUTE_BOUNDS[] = {0.05, 0.1, 0.25, 0.5, 1, 2, 4, 8, 16, 32, 64};
#define NCOMP (sizeof COMPUTE_BOUNDS / sizeof COMPUTE_BOUNDS[0])
static const int STATUSES[] = {200, 201, 202, 204, 400, 401, 403, 404, 405, 409,
                               413, 415, 422, 429, 431, 500, 503, 507};
#define NSTATUS (sizeof STATUSES / sizeof STATUSES[0])

typedef struct {
    _Atomic uint64_t status[NSTATUS + 1];
    _Atomic uint64_t bucket[NLAT + 1];
    _Atomic uint64_t sum_us;
} route_stats;

typedef struct {
    _Atomic uint64_t bucket[NCOMP + 1];
    _Atomic uint64_t sum_us, ok, failed;
} compute_stats;

struct metrics {
    int routes;
    route_stats *r;
    compute_stats c[2];
};

metrics *metrics_new(int routes)
{
    metrics *m = calloc(1, sizeof *m);
    if (!m || !(m->r = calloc((size_t)routes, sizeof *m->r))) {
        free(m);
        return NULL;
    }
    m->routes = routes;
    return m;
}

void metrics_free(metrics *m)
{
    if (m)
        free(m->r);
    free(m);
}

static size_t bucket_of(const double *bounds, size_t n, double x)
{
    size_t i = 0;
    while (i < n && x > bounds[i])
        i++;
    return i;
}

void metrics_request(metrics *m, int route, int status, double seconds)
{
    if (!m || route < 0 || route >= m->routes)
        return;
    route_stats *r = &m->r[route];
    size_t s = 0;
    while (s < NSTATUS && STATUSES[s] != status)
        s++;
    atomic_fetch_add_explicit(&r->status[s], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&r->bucket[bucket_of(LATENCY_BOUNDS, NLAT, seconds)], 1,
                              memory_order_relaxed);
    atomic_fetch_add_explicit(&r->sum_us, (uint64_t)(seconds * 1e6), memory_order_relaxed);
}

void metrics_compute(metrics *m, int kind, double seconds, int ok)
{
    if (!m || kind < 0 || kind > 1)
        return;
    compute_stats *c = &m->c[kind];
    atomic_fetch_add_explicit(&c->bucket[bucket_of(COMPUTE_BOUNDS, NCOMP, seconds)], 1,
                              memory_order_relaxed);
    atomic_fetch_add_explicit(&c->sum_us, (uint64_t)(seconds * 1e6), memory_order_relaxed);
    atomic_fetch_add_explicit(ok ? &c->ok : &c->failed, 1, memory_order_relaxed);
}

typedef struct {
    char *buf;
    size_t len, cap;
} text;

__attribute__((format(printf, 2, 3))) static void put(text *t, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int n = vsnprintf(t->buf + t->len, t->cap - t->len, fmt, ap);
        va_end(ap);
        if (n < 0)
            return;
        if (t->len + (size_t)n < t->cap) {
            t->len += (size_t)n;
            return;
        }
        size_t cap = 2 * t->cap + (size_t)n;
        char *p = realloc(t->buf, cap);
        if (!p)
            return;
        t->buf = p;
        t->cap = cap;
    }
}

static uint64_t load(_Atomic uint64_t *x) { return atomic_load_explicit(x, memory_order_relaxed); }

static void histogram(text *t, const char *name, const char *labels, const double *bounds,
                      size_t n, _Atomic uint64_t *bucket, uint64_t sum_us)
{
    uint64_t cum = 0;
    const char *sep = *labels ? "," : "";
    for (size_t i = 0; i <= n; i++) {
        cum += load(&bucket[i]);
        if (i < n)
            put(t, "%s_bucket{%s%sle=\"%g\"} %llu\n", name, labels, sep, bounds[i],
                (unsigned long long)cum);
        else
            put(t, "%s_bucket{%s%sle=\"+Inf\"} %llu\n", name, labels, sep, (unsigned long long)cum);
    }
    put(t, "%s_sum{%s} %.6f\n%s_count{%s} %llu\n", name, labels, (double)sum_us / 1e6, name,
        labels, (unsigned long long)cum);
}

char *metrics_render(metrics *m, const char *const *names, const metrics_gauge *g, int ng)
{
    text t = {malloc(16384), 0, 16384};
    if (!t.buf)
        return NULL;
    t.buf[0] = 0;
    put(&t, "# HELP swkdd_http_requests_total HTTP requests by route and status.\n"
            "# TYPE swkdd_http_requests_total counter\n");
    for (int r = 0; r < m->routes; r++)
        for (size_t s = 0; s <= NSTATUS; s++) {
            uint64_t v = load(&m->r[r].status[s]);
            if (!v)
                continue;
            if (s < NSTATUS)
                put(&t, "swkdd_http_requests_total{route=\"%s\",status=\"%d\"} %llu\n", names[r],
                    STATUSES[s], (unsigned long long)v);
            else
                put(&t, "swkdd_http_requests_total{route=\"%s\",status=\"other\"} %llu\n",
                    names[r], (unsigned long long)v);
        }
    put(&t, "# HELP swkdd_http_request_duration_seconds Request latency by route.\n"
            "# TYPE swkdd_http_request_duration_seconds histogram\n");
    for (int r = 0; r < m->routes; r++) {
        char labels[96];
        snprintf(labels, sizeof labels, "route=\"%s\"", names[r]);
        histogram(&t, "swkdd_http_request_duration_seconds", labels, LATENCY_BOUNDS, NLAT,
                  m->r[r].bucket, load(&m->r[r].sum_us));
    }
    put(&t, "# HELP swkdd_descriptor_compute_seconds Descriptor computations (parse to vector).\n"
            "# TYPE swkdd_descriptor_compute_seconds histogram\n");
    static const char *kinds[] = {"request", "job"};
    for (int k = 0; k < 2; k++) {
        char labels[32];
        snprintf(labels, sizeof labels, "source=\"%s\"", kinds[k]);
        histogram(&t, "swkdd_descriptor_compute_seconds", labels, COMPUTE_BOUNDS, NCOMP,
                  m->c[k].bucket, load(&m->c[k].sum_us));
    }
    put(&t, "# HELP swkdd_descriptor_compute_failures_total Meshes rejected or failed.\n"
            "# TYPE swkdd_descriptor_compute_failures_total counter\n");
    for (int k = 0; k < 2; k++)
        put(&t, "swkdd_descriptor_compute_failures_total{source=\"%s\"} %llu\n", kinds[k],
            (unsigned long long)load(&m->c[k].failed));
    for (int i = 0; i < ng; i++)
        put(&t, "# HELP %s %s\n# TYPE %s gauge\n%s %.17g\n", g[i].name, g[i].help, g[i].name,
            g[i].name, g[i].value);
    return t.buf;
}
