/*
 * routes.c — the routing table of the daemon: method, path pattern, metrics name,
 * handler, whether the route waits for the index (see http.h), and the least role of
 * the caller's API key.
 */
#include "apikeys.h"
#include "server.h"

/* Roles (apikeys.h): reader reads and searches, writer also enrols, edits and runs bulk
 * jobs, admin also deletes, reads the audit log and manages keys. /healthz and /readyz
 * are open (probes carry no key); /metrics is open only with --metrics-public. */
static const http_route ROUTES[] = {
    {"GET", "/healthz", "healthz", route_healthz, 0, ROLE_OPEN},
    {"GET", "/readyz", "readyz", route_readyz, 0, ROLE_OPEN},
    {"GET", "/metrics", "metrics", route_metrics, 0, ROLE_READER},
    {"GET", "/v1/openapi.json", "openapi", route_openapi, 0, ROLE_READER},
    {"POST", "/v1/skulls", "skulls_create", route_skulls_create, 1, ROLE_WRITER},
    {"GET", "/v1/skulls", "skulls_list", route_skulls_list, 1, ROLE_READER},
    {"GET", "/v1/skulls/{id}", "skulls_get", route_skulls_get, 1, ROLE_READER},
    {"PATCH", "/v1/skulls/{id}", "skulls_patch", route_skulls_patch, 1, ROLE_WRITER},
    {"DELETE", "/v1/skulls/{id}", "skulls_delete", route_skulls_delete, 1, ROLE_ADMIN},
    {"GET", "/v1/skulls/{id}/mesh", "skulls_mesh", route_skulls_mesh, 1, ROLE_READER},
    {"POST", "/v1/search", "search", route_search, 1, ROLE_READER},
    {"POST", "/v1/compare", "compare", route_compare, 1, ROLE_READER},
    {"POST", "/v1/jobs", "jobs_create", route_jobs_create, 1, ROLE_WRITER},
    {"GET", "/v1/jobs", "jobs_list", route_jobs_list, 1, ROLE_WRITER},
    {"GET", "/v1/jobs/{id}", "jobs_get", route_jobs_get, 1, ROLE_WRITER},
    {"DELETE", "/v1/jobs/{id}", "jobs_delete", route_jobs_delete, 1, ROLE_WRITER},
    {"GET", "/v1/audit", "audit", route_audit_list, 0, ROLE_ADMIN},
    {"POST", "/v1/keys", "keys_create", route_keys_create, 0, ROLE_ADMIN},
    {"GET", "/v1/keys", "keys_list", route_keys_list, 0, ROLE_ADMIN},
    {"DELETE", "/v1/keys/{id}", "keys_revoke", route_keys_revoke, 0, ROLE_ADMIN},
    {"GET", "/v1/whoami", "whoami", route_whoami, 0, ROLE_READER},
    {"GET", "/v1/skulls/{id}/preview", "skulls_preview", route_skull_preview, 1, ROLE_READER},
    {"GET", "/v1/skulls/{id}/thumbnail", "skulls_thumbnail", route_skull_thumbnail, 1,
     ROLE_READER},
    {"POST", "/v1/preview", "preview", route_preview, 1, ROLE_READER},
    {"POST", "/v1/estimate", "estimate", route_estimate, 1, ROLE_READER},
    {"GET", "/v1/models/{id}", "models_get", route_model_get, 0, ROLE_READER},
    {"POST", "/v1/models/{id}/train", "models_train", route_model_train, 0, ROLE_WRITER},
    /* the intranet page (routes_web.c): open, it holds no data */
    {"GET", "/", "web_index", route_web, 0, ROLE_OPEN},
    {"GET", "/web/{id}", "web_asset", route_web, 0, ROLE_OPEN},
    {"GET", "/web/vendor/three/{id}", "web_vendor", route_web, 0, ROLE_OPEN},
};

const http_route *server_routes(int *count)
{
    *count = (int)(sizeof ROUTES / sizeof ROUTES[0]);
    return ROUTES;
}
