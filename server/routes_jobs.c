/*
 * routes_jobs.c — POST/GET /v1/jobs, GET/DELETE /v1/jobs/{id} (placeholder).
 */
#include "jobs.h"
#include "routes.h"

static http_result not_yet(http_request *r)
{
    http_fail(r, 501, "not_implemented", "bulk jobs are not implemented yet", NULL);
    return HTTP_DONE;
}

http_result route_jobs_create(void *s, http_request *r) { (void)s; return not_yet(r); }
http_result route_jobs_list(void *s, http_request *r) { (void)s; return not_yet(r); }
http_result route_jobs_get(void *s, http_request *r) { (void)s; return not_yet(r); }
http_result route_jobs_delete(void *s, http_request *r) { (void)s; return not_yet(r); }
job_runner *jobs_start(server *s, swkdd_error *e) { (void)s; (void)e; return NULL; }
void jobs_stop(job_runner *j) { (void)j; }
int jobs_active(job_runner *j) { (void)j; return 0; }
