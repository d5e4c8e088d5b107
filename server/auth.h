/*
 * auth.h — the daemon's access control and audit glue between the HTTP layer, the API
 * keys and the audit log.
 *
 * auth.c: who is calling (Authorization: Bearer, checked against the api_keys table on
 * every request, so a revocation applies at the next request), whether the route's role
 * allows it (401 / 403 with the JSON error body), and the start-up rules (no anonymous
 * access and no key-less database off loopback). audit_http.c: the audit entry of a
 * request and the answering callback that writes the rows of reads and of refused or
 * failed attempts.
 */
#ifndef SWKDD_AUTH_H
#define SWKDD_AUTH_H

#include "apikeys.h"
#include "audit.h"
#include "server.h"

/* http_options.authorize and .answering (ctx = the server). */
int auth_authorize(void *srv, http_request *r, int role);
void auth_answering(void *srv, http_request *r);

/* Refuses to start, with a message saying what to do, when listening off loopback with
 * --allow-anonymous or with no valid key in the database. */
int auth_startup_check(server *s, swkdd_error *e);
/* 1 when every address host resolves to is a loopback address. */
int auth_host_is_loopback(const char *host);

/* An audit entry for what this request does: who, from where, the case number given
 * (the X-Case-Number header; else case_number, e.g. the enrolled record's). */
typedef struct {
    audit_entry a;
    char case_number[129];
} request_audit;

void request_audit_init(request_audit *ra, http_request *r, const char *action, int status,
                        const char *case_number);
/* Marks the request's audit row as written inside its change's transaction. */
void request_audit_written(http_request *r);

#endif
