/*
 * routes.c — the routing table of the daemon: method, path pattern, metrics name,
 * handler, and whether the route waits for the index (see http.h).
 */
#include "server.h"

static const http_route ROUTES[] = {
    {"GET", "/healthz", "healthz", route_healthz, 0},
    {"GET", "/readyz", "readyz", route_readyz, 0},
    {"GET", "/metrics", "metrics", route_metrics, 0},
    {"GET", "/v1/openapi.json", "openapi", route_openapi, 0},
    {"POST", "/v1/skulls", "skulls_create", route_skulls_create, 1},
    {"GET", "/v1/skulls", "skulls_list", route_skulls_list, 1},
    {"GET", "/v1/skulls/{id}", "skulls_get", route_skulls_get, 1},
    {"PATCH", "/v1/skulls/{id}", "skulls_patch", route_skulls_patch, 1},
    {"DELETE", "/v1/skulls/{id}", "skulls_delete", route_skulls_delete, 1},
    {"GET", "/v1/skulls/{id}/mesh", "skulls_mesh", route_skulls_mesh, 1},
    {"POST", "/v1/search", "search", route_search, 1},
    {"POST", "/v1/compare", "compare", route_compare, 1},
    {"POST", "/v1/jobs", "jobs_create", route_jobs_create, 1},
    {"GET", "/v1/jobs", "jobs_list", route_jobs_list, 1},
    {"GET", "/v1/jobs/{id}", "jobs_get", route_jobs_get, 1},
    {"DELETE", "/v1/jobs/{id}", "jobs_delete", route_jobs_delete, 1},
};

const http_route *server_routes(int *count)
{
    *count = (int)(sizeof ROUTES / sizeof ROUTES[0]);
    return ROUTES;
}
