/*
 * limit_detail.h — the error detail of a request that broke one of the daemon's limits.
 *
 * Every limit is a `swkdd serve` option, and a client that hits one should learn which
 * and what it is set to, so that the lab's admin knows what to raise: the error body's
 * detail is {"limit": "max-vertices-read", "value": 20000000}. Convention: a server-side
 * limit message ends with "(--OPTION VALUE)" (the option and its value as configured);
 * the core's mesh-read limits are recognised by their "read limit" wording and mapped to
 * --max-vertices-read / --max-faces-read.
 */
#ifndef SWKDD_LIMIT_DETAIL_H
#define SWKDD_LIMIT_DETAIL_H

#include <jansson.h>

#include "server.h"

/* The detail object for a limit error, or NULL when e is not one. New reference. */
json_t *limit_detail(const server_config *cfg, const swkdd_error *e);

#endif
