/*
 * json_limits.c — the depth / string-length pre-scan of JSON bodies (see json_limits.h).
 *
 * Outside strings only '[' '{' ']' '}' and '"' matter; inside a string only '\\' and
 * '"'. Escapes are counted at their decoded size so that the limit means the same as the
 * metadata limits it sits in front of (a 64 KB note is 64 KB whether or not its quotes
 * are escaped). Unbalanced brackets are left to jansson to report.
 */
#include "json_limits.h"

#include <stdio.h>
#include <string.h>

#include "apperr.h"

void json_limits_init(json_limits *l)
{
    l->max_depth = JSON_DEFAULT_MAX_DEPTH;
    l->max_string = JSON_DEFAULT_MAX_STRING;
}

static int hex4(const char *p, const char *end, unsigned *cp)
{
    if (end - p < 4)
        return -1;
    unsigned v = 0;
    for (int i = 0; i < 4; i++) {
        char c = p[i];
        v <<= 4;
        if (c >= '0' && c <= '9') v |= (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f') v |= (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F') v |= (unsigned)(c - 'A' + 10);
        else return -1;
    }
    *cp = v;
    return 0;
}

/* The decoded UTF-8 size of the escape at p (just after the backslash); advances *pp. */
static size_t escape_size(const char **pp, const char *end)
{
    const char *p = *pp;
    unsigned cp;
    if (p < end && *p == 'u' && hex4(p + 1, end, &cp) == 0) {
        *pp = p + 5;
        if (cp >= 0xD800 && cp <= 0xDFFF)
            return 2; /* half of a surrogate pair: the pair decodes to 4 bytes */
        return cp < 0x80 ? 1 : cp < 0x800 ? 2 : 3;
    }
    *pp = p < end ? p + 1 : p;
    return 1;
}

json_limit_hit json_limits_scan(const char *text, size_t size, const json_limits *l,
                                size_t *offset)
{
    const char *p = text, *end = text + size;
    long depth = 0;
    while (p < end) {
        char c = *p;
        if (c == '[' || c == '{') {
            if (++depth > l->max_depth) {
                *offset = (size_t)(p - text);
                return JSON_TOO_DEEP;
            }
            p++;
        } else if (c == ']' || c == '}') {
            if (depth > 0)
                depth--;
            p++;
        } else if (c == '"') {
            const char *start = p++;
            size_t n = 0;
            while (p < end && *p != '"') {
                if (*p == '\\') {
                    p++;
                    n += escape_size(&p, end);
                } else {
                    p++;
                    n++;
                }
                if (n > l->max_string) {
                    *offset = (size_t)(start - text);
                    return JSON_STRING_TOO_LONG;
                }
            }
            p++; /* the closing quote (or the end: jansson reports the open string) */
        } else {
            p++;
        }
    }
    return JSON_WITHIN;
}

json_t *json_load_limited(const char *text, size_t size, const json_limits *l, const char *what,
                          swkdd_error_code code, swkdd_error *e)
{
    json_limits def;
    if (!l) {
        json_limits_init(&def);
        l = &def;
    }
    size_t at = 0;
    switch (json_limits_scan(text, size, l, &at)) {
    case JSON_TOO_DEEP:
        app_error_at(e, APP_ERR_BAD_REQUEST, 0, (long long)at,
                     "%s nests arrays/objects deeper than %d levels (--json-max-depth %d)", what,
                     l->max_depth, l->max_depth);
        return NULL;
    case JSON_STRING_TOO_LONG:
        app_error_at(e, APP_ERR_BAD_REQUEST, 0, (long long)at,
                     "%s has a string longer than %zu bytes (--json-max-string-kb %zu)", what,
                     l->max_string, l->max_string >> 10);
        return NULL;
    case JSON_WITHIN:
        break;
    }
    json_error_t je;
    json_t *j = json_loadb(text, size, JSON_REJECT_DUPLICATES, &je);
    if (!j)
        app_error_at(e, code, je.line, je.position, "%s is malformed: %s", what, je.text);
    return j;
}
