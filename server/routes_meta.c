/*
 * routes_meta.c — GET /healthz, /readyz, /metrics and /v1/openapi.json.
 *
 * healthz answers whenever the process serves HTTP (liveness); readyz only once the
 * index is loaded and until shutdown begins (readiness: a load balancer stops sending
 * traffic first). The OpenAPI document is docs/openapi.json compiled into the binary.
 */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "embed.h"
#include "apperr.h"
#include "jobs.h"

EMBED(swkdd_openapi_json, "docs/openapi.json");

http_result route_healthz(void *ctx, http_request *r)
{
    server *s = ctx;
    http_json(r, 200, json_pack("{s:s, s:f}", "status", "ok", "uptime_s",
                                (wall_ms() - s->started_ms) / 1000.0));
    return HTTP_DONE;
}

http_result route_readyz(void *ctx, http_request *r)
{
    server *s = ctx;
    long long total = atomic_load(&s->redescribe_total);
    if (!atomic_load(&s->stopping) && !atomic_load(&s->ready) && total > 0) {
        /* a format upgrade describing every record again: minutes for a large collection */
        http_add_header(r, "Retry-After", "10");
        http_json(r, 503, json_pack("{s:s, s:I, s:I}", "status", "upgrading", "described",
                                    (json_int_t)atomic_load(&s->redescribed), "records",
                                    (json_int_t)total));
        return HTTP_DONE;
    }
    if (atomic_load(&s->stopping) || !atomic_load(&s->ready)) {
        http_add_header(r, "Retry-After", "1");
        http_json(r, 503, json_pack("{s:s}", "status",
                                    atomic_load(&s->stopping) ? "stopping" : "loading"));
        return HTTP_DONE;
    }
    json_t *body = json_pack("{s:s, s:I}", "status", "ready", "enrolled",
                             (json_int_t)skull_index_count(registry_index(s->reg)));
    if (body && s->redescribe_blocked) /* ready, on the old reading: say so on every probe */
        json_object_set_new(body, "upgrade_blocked",
                            json_pack("{s:I, s:s}", "records", (json_int_t)s->redescribe_blocked,
                                      "message", s->redescribe_message));
    http_json(r, 200, body);
    return HTTP_DONE;
}

http_result route_metrics(void *ctx, http_request *r)
{
    server *s = ctx;
    int nroutes;
    const http_route *routes = server_routes(&nroutes);
    const char *names[64];
    for (int i = 0; i < nroutes && i < 63; i++)
        names[i] = routes[i].name;
    names[nroutes < 63 ? nroutes : 63] = "unmatched";
    metrics_gauge g[] = {
        {"swkdd_enrolled_skulls", "Records in the search index.",
         (double)skull_index_count(registry_index(s->reg))},
        {"swkdd_compute_queue_depth", "Descriptor computations waiting for a worker.",
         (double)pool_queued(s->pool)},
        {"swkdd_compute_running", "Descriptor computations in progress.",
         (double)pool_running(s->pool)},
        {"swkdd_compute_workers", "Descriptor worker threads.", (double)pool_workers(s->pool)},
        {"swkdd_jobs_active", "Bulk jobs queued or running.", (double)jobs_active(s->jobs)},
        {"swkdd_jobs_paused", "Active bulk jobs paused: their progress cannot be stored (disk full).",
         (double)job_pauses_count(jobs_pauses(s->jobs))},
        {"swkdd_http_inflight_requests", "Requests being handled.",
         (double)http_inflight(s->http)},
        {"swkdd_ready", "1 once the index is loaded.", (double)atomic_load(&s->ready)},
        {"swkdd_upgrade_blocked_records",
         "Records that keep a descriptor format upgrade from moving the database (0: none).",
         (double)s->redescribe_blocked},
        {"swkdd_uptime_seconds", "Seconds since start.", (wall_ms() - s->started_ms) / 1000.0},
    };
    char *text = metrics_render(s->metrics, names, g, (int)(sizeof g / sizeof g[0]));
    if (!text) {
        http_fail(r, SWKDD_ERR_NOMEM, "out of memory", NULL);
        return HTTP_DONE;
    }
    http_bytes(r, 200, "text/plain; version=0.0.4", text, strlen(text));
    return HTTP_DONE;
}

http_result route_openapi(void *ctx, http_request *r)
{
    (void)ctx;
    http_text(r, 200, "application/json", swkdd_openapi_json,
              (size_t)(swkdd_openapi_json_end - swkdd_openapi_json));
    return HTTP_DONE;
}
