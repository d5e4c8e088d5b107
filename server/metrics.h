/*
 * metrics.h — Prometheus counters and histograms of the daemon.
 *
 * Lock-free (relaxed atomics): a request records its route, status and latency; a
 * descriptor computation its stage time. The text exposition (GET /metrics) adds the
 * gauges the caller reads at that moment (queue depth, enrolled count, ...).
 */
#ifndef SWKDD_METRICS_H
#define SWKDD_METRICS_H

#include <stddef.h>

typedef struct metrics metrics;

metrics *metrics_new(int routes);
void metrics_free(metrics *m);
void metrics_request(metrics *m, int route, int status, double seconds);
/* kind: 0 = interactive (an API request), 1 = bulk job entry; ok = 0 for a failure. */
void metrics_compute(metrics *m, int kind, double seconds, int ok);

typedef struct {
    const char *name, *help;
    double value;
} metrics_gauge;

/* The exposition text (malloc'ed). route_names[i] labels route i. */
char *metrics_render(metrics *m, const char *const *route_names, const metrics_gauge *gauges,
                     int ngauges);

#endif
