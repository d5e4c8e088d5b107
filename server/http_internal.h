/*
 * http_internal.h — the request and server objects of the HTTP layer, shared by
 * http.c (libmicrohttpd glue, routing) and http_request.c (accessors and responses).
 */
#ifndef SWKDD_HTTP_INTERNAL_H
#define SWKDD_HTTP_INTERNAL_H

#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>

#include "http.h"
#include "record.h"

#define QUERY_MAX 64
#define HEADERS_OUT_MAX 8

struct http_server {
    struct MHD_Daemon *d;
    http_options opt;
    atomic_int inflight;
    atomic_ullong seq;
    int port;
};

struct http_request {
    http_server *hs;
    struct MHD_Connection *conn;
    int route; /* index into opt.routes, opt.nroutes when unmatched */
    char method[16];
    char *path;
    char param[SKULL_ID_SIZE * 2];
    int has_param;
    const char *qk[QUERY_MAX], *qv[QUERY_MAX];
    int nquery, query_overflow;
    char *body;
    size_t len, cap;
    int too_large;
    /* response */
    int status;
    char *resp;
    size_t resp_len;
    int resp_static;
    const char *ctype;
    char *hname[HEADERS_OUT_MAX], *hvalue[HEADERS_OUT_MAX];
    int nheaders;
    json_t *log_fields;
    /* deferral */
    pthread_mutex_t mu;
    int deferred, done, suspended;
    double t0;
    char id[24], client[64];
};

/* Frees the response body kept in the request (if it owns it). */
void http_clear_response(http_request *r);

#endif
