/*
 * server.h — the daemon's parts and configuration, shared by cmd_serve.c and the routes.
 *
 * One `server` per process, created by cmd_serve and handed to every route handler as
 * its context (no globals): the configuration, the registry (store + index), the
 * compute pool, the bulk-job runner, metrics and the logger.
 */
#ifndef SWKDD_SERVER_H
#define SWKDD_SERVER_H

#include <limits.h>
#include <stdatomic.h>
#include <stddef.h>

#include "http.h"
#include "json_limits.h"
#include "log.h"
#include "metrics.h"
#include "open_set.h"
#include "pool.h"
#include "registry.h"

typedef struct job_runner job_runner;
typedef struct audit_queue audit_queue;
typedef struct estimator estimator;

typedef struct {
    char host[256];
    int port;
    char db[PATH_MAX];
    char port_file[PATH_MAX]; /* written with the bound port once listening ("" = none) */
    int workers;              /* descriptor threads */
    int queue;                /* interactive compute queue length before 503 */
    int http_threads;
    size_t max_upload;        /* bytes */
    unsigned connection_limit, connection_timeout_s;
    int max_k;
    int log_requests;
    log_level level;
    size_t archive_max_entries;
    size_t archive_max_bytes; /* uncompressed, whole archive */
    double verify_sample;     /* share of a job's imported descriptors described again */
    swkdd_read_limits limits;
    json_limits json;         /* depth and string length of every JSON body */
    size_t max_header_bytes;  /* request line + headers; more is 431 */
    unsigned max_headers;     /* header fields; more is 431 */
    unsigned per_ip_connection_limit; /* 0 = none */
    unsigned request_timeout_s;       /* headers, and the body at the minimum rate */
    size_t min_upload_rate;   /* bytes/s a body must keep up after request_timeout_s */
    unsigned header_timeout_s; /* the request line and header fields */
    size_t body_budget;       /* bytes of request bodies held at once, all connections */
    size_t max_json_body;     /* an application/json request body */
    char tls_priorities[512]; /* GnuTLS priority string */
    int allow_anonymous;      /* /v1 without an API key (refused on non-loopback) */
    int metrics_public;       /* /metrics without an API key */
    int audit_sync;           /* write each read's audit row before answering */
    char tls_cert[PATH_MAX];  /* PEM files for HTTPS ("" = plain HTTP) */
    char tls_key[PATH_MAX];
    http_trusted trusted_proxies; /* whose X-Forwarded-For names the client */
    int estimate_min_per_class; /* labelled records of each class a model needs */
    char open_set_file[PATH_MAX]; /* the open-set calibration ("" = the one built in) */
} server_config;

void server_config_init(server_config *c);

typedef struct server {
    server_config cfg;
    registry *reg;
    compute_pool *pool;
    job_runner *jobs;
    estimator *est;     /* the trained models and their trainer (estimator.h) */
    audit_queue *audit; /* rows of reads and refused attempts (NULL with --audit-sync) */
    metrics *metrics;
    logger *log;
    http_server *http;
    atomic_int ready;    /* index loaded */
    atomic_llong redescribed, redescribe_total; /* a format upgrade in progress (registry.h);
                                                   total 0 when none */
    int64_t redescribe_blocked;    /* records that kept the upgrade from moving the database
                                      (set before ready, read-only after) */
    char redescribe_message[1024]; /* what it said then ("" when nothing was blocked) */
    atomic_int stopping; /* SIGTERM received */
    double started_ms;
    char *tls_cert_pem, *tls_key_pem; /* the files' text, alive while HTTP runs */
    open_set_calibration open_set; /* loaded before HTTP starts, read-only after */
} server;

/* The routing table (routes.c) and the route handlers (routes_*.c). */
const http_route *server_routes(int *count);

http_result route_healthz(void *srv, http_request *r);
http_result route_readyz(void *srv, http_request *r);
http_result route_metrics(void *srv, http_request *r);
http_result route_openapi(void *srv, http_request *r);
http_result route_skulls_create(void *srv, http_request *r);
http_result route_skulls_list(void *srv, http_request *r);
http_result route_skulls_get(void *srv, http_request *r);
http_result route_skulls_patch(void *srv, http_request *r);
http_result route_skulls_delete(void *srv, http_request *r);
http_result route_skulls_mesh(void *srv, http_request *r);
http_result route_search(void *srv, http_request *r);
http_result route_compare(void *srv, http_request *r);
http_result route_jobs_create(void *srv, http_request *r);
http_result route_jobs_list(void *srv, http_request *r);
http_result route_jobs_get(void *srv, http_request *r);
http_result route_jobs_delete(void *srv, http_request *r);
http_result route_audit_list(void *srv, http_request *r);   /* routes_audit.c */
http_result route_keys_create(void *srv, http_request *r);
http_result route_keys_list(void *srv, http_request *r);
http_result route_keys_revoke(void *srv, http_request *r);
http_result route_whoami(void *srv, http_request *r);          /* routes_whoami.c */
http_result route_skull_preview(void *srv, http_request *r);   /* routes_preview.c */
http_result route_skull_thumbnail(void *srv, http_request *r);
http_result route_preview(void *srv, http_request *r);
http_result route_web(void *srv, http_request *r);             /* routes_web.c */
http_result route_estimate(void *srv, http_request *r);        /* routes_estimate.c */
http_result route_model_get(void *srv, http_request *r);       /* routes_models.c */
http_result route_model_train(void *srv, http_request *r);

#endif
