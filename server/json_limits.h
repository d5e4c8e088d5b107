/*
 * json_limits.h — bounds on every JSON body the daemon parses: nesting depth and string
 * length, checked by a linear pre-scan of the bytes before jansson sees them.
 *
 * Why a pre-scan: jansson has no depth or string-length option (only a compile-time
 * depth of 2048), and a hostile body of a million '[' or one 200 MB string should be a
 * 400 that names the limit, not a deep recursion or a huge allocation. The scan does not
 * validate JSON (jansson does that next); it only counts, so it is a few lines and
 * cannot disagree with jansson about what is inside a string.
 */
#ifndef SWKDD_JSON_LIMITS_H
#define SWKDD_JSON_LIMITS_H

#include <jansson.h>
#include <stddef.h>

#include "swkdd.h"

#define JSON_DEFAULT_MAX_DEPTH 32
#define JSON_DEFAULT_MAX_STRING 65536

typedef struct {
    int max_depth;     /* nested arrays/objects; the top-level value is depth 1 */
    size_t max_string; /* decoded bytes of one string (keys included) */
} json_limits;

void json_limits_init(json_limits *l);

/* Which limit a body breaks, if any. */
typedef enum { JSON_WITHIN = 0, JSON_TOO_DEEP, JSON_STRING_TOO_LONG } json_limit_hit;

/* Scans bytes; the byte offset of the offending token in *offset. */
json_limit_hit json_limits_scan(const char *text, size_t size, const json_limits *l,
                                size_t *offset);

/* json_loadb with JSON_REJECT_DUPLICATES after the scan (l NULL = defaults). `what`
 * names the body in messages ("the JSON body", "manifest.json"). A broken limit is
 * APP_ERR_BAD_REQUEST whose message names the serve option and its value the way
 * limit_detail.h describes; malformed JSON is `code` with the line and position. */
json_t *json_load_limited(const char *text, size_t size, const json_limits *l, const char *what,
                          swkdd_error_code code, swkdd_error *e);

#endif
