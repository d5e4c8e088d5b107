/*
 * client.h — the command line's HTTP client for a running daemon (libcurl).
 *
 * One blocking request at a time per call; `swkdd enroll` runs several threads, each
 * with its own handle. Network failures are reported as APP_ERR_UNAVAILABLE with
 * libcurl's message; HTTP error statuses come back as the status and the body.
 */
#ifndef SWKDD_CLIENT_H
#define SWKDD_CLIENT_H

#include <jansson.h>
#include <stddef.h>

#include "swkdd.h"

typedef struct {
    long status;
    json_t *body;    /* the JSON answer, NULL if it was not JSON */
    int retry_after; /* seconds, 0 when absent */
} client_response;

void client_global_init(void);
/* POST base + path (path includes the query) with the body; the response is filled
 * (free with client_response_free) unless the request could not be made (-1). */
int client_post(const char *base, const char *path, const char *content_type, const void *body,
                size_t size, client_response *out, swkdd_error *e);
/* GET base + path, the same way. */
int client_get(const char *base, const char *path, client_response *out, swkdd_error *e);
void client_response_free(client_response *r);
/* URL-encodes a query value (malloc'ed). */
char *client_escape(const char *value);
/* The message of an API error body ("code: message"), or a generic one. */
void client_error_text(const client_response *r, char *out, size_t size);

#endif
