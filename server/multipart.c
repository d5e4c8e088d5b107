/*
 * multipart.c — multipart/form-data over a buffered body (see multipart.h).
 *
 * Why our own parser: libmicrohttpd's post processor streams parts to a callback,
 * which is the wrong shape for a mesh that must be hashed and parsed as a whole, and
 * it is lenient where we want errors. The body is already bounded by the upload limit.
 */
#include "multipart.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"
#include "text_check.h"

#define HEADER_LINE_MAX 1024

static int bad(swkdd_error *e, const char *what)
{
    return app_error_set(e, APP_ERR_BAD_REQUEST, "multipart body: %s", what);
}

/* Reads a parameter value (token or quoted-string) at p; advances *pp. */
static int param_value(const char **pp, char *out, size_t size)
{
    const char *p = *pp;
    size_t n = 0;
    if (*p == '"') {
        for (p++; *p && *p != '"'; p++) {
            if (*p == '\\' && p[1])
                p++;
            if (n + 1 >= size)
                return -1;
            out[n++] = *p;
        }
        if (*p != '"')
            return -1;
        p++;
    } else {
        for (; *p && *p != ';' && !isspace((unsigned char)*p); p++) {
            if (n + 1 >= size)
                return -1;
            out[n++] = *p;
        }
    }
    out[n] = 0;
    *pp = p;
    return 0;
}

/* Calls back for each "; key=value" after the first token of a header value. */
static int each_param(const char *p, int (*fn)(void *, const char *, const char *), void *ctx)
{
    while (*p) {
        while (isspace((unsigned char)*p))
            p++;
        if (*p != ';')
            return *p ? -1 : 0;
        p++;
        while (isspace((unsigned char)*p))
            p++;
        char key[64], value[MULTIPART_NAME_MAX];
        size_t k = 0;
        while (*p && *p != '=' && *p != ';' && !isspace((unsigned char)*p)) {
            if (k + 1 >= sizeof key)
                return -1;
            key[k++] = (char)tolower((unsigned char)*p++);
        }
        key[k] = 0;
        if (*p != '=')
            return -1;
        p++;
        if (param_value(&p, value, sizeof value) < 0 || fn(ctx, key, value) < 0)
            return -1;
    }
    return 0;
}

typedef struct {
    char *boundary;
    size_t size;
} boundary_ctx;

static int boundary_param(void *ctx, const char *key, const char *value)
{
    boundary_ctx *b = ctx;
    if (!strcmp(key, "boundary") && b->boundary) {
        if (strlen(value) + 1 > b->size)
            return -1;
        strcpy(b->boundary, value);
    }
    return 0;
}

int content_type_parse(const char *header, char *type, size_t type_size, char *boundary,
                       size_t boundary_size)
{
    if (boundary && boundary_size)
        boundary[0] = 0;
    const char *p = header;
    while (isspace((unsigned char)*p))
        p++;
    size_t n = 0;
    while (*p && *p != ';' && !isspace((unsigned char)*p)) {
        if (n + 1 >= type_size)
            return -1;
        type[n++] = (char)tolower((unsigned char)*p++);
    }
    type[n] = 0;
    if (!n || !strchr(type, '/'))
        return -1;
    boundary_ctx b = {boundary, boundary_size};
    return each_param(p, boundary_param, &b);
}

static int disposition_param(void *ctx, const char *key, const char *value)
{
    multipart_part *part = ctx;
    if (!strcmp(key, "name"))
        snprintf(part->name, sizeof part->name, "%s", value);
    else if (!strcmp(key, "filename")) {
        snprintf(part->filename, sizeof part->filename, "%s", value);
        part->has_filename = 1;
    }
    return 0;
}

/* One header line of a part (without CRLF). */
static int part_header(multipart_part *part, const char *line, swkdd_error *e)
{
    const char *colon = strchr(line, ':');
    if (!colon)
        return bad(e, "a part header line without ':'");
    size_t klen = (size_t)(colon - line);
    const char *v = colon + 1;
    while (isspace((unsigned char)*v))
        v++;
    if (klen == 19 && !strncasecmp(line, "Content-Disposition", klen)) {
        if (strncasecmp(v, "form-data", 9) || each_param(v + 9, disposition_param, part) < 0)
            return bad(e, "a Content-Disposition that is not form-data with parameters");
    } else if (klen == 12 && !strncasecmp(line, "Content-Type", klen)) {
        snprintf(part->content_type, sizeof part->content_type, "%s", v);
    }
    return 0; /* other headers (Content-Transfer-Encoding is deprecated) are ignored */
}

static int part_headers(multipart_part *part, const char **pp, const char *end, swkdd_error *e)
{
    const char *p = *pp;
    for (;;) {
        const char *eol = memmem(p, (size_t)(end - p), "\r\n", 2);
        if (!eol)
            return bad(e, "part headers do not end");
        if (eol == p) { /* blank line: data follows */
            *pp = eol + 2;
            size_t at;
            if (!part->name[0])
                return bad(e, "a part without a name");
            if (text_check(part->name, strlen(part->name), &at) ||
                text_check(part->filename, strlen(part->filename), &at))
                return bad(e, "a part name or file name that is not UTF-8 text");
            return 0;
        }
        size_t len = (size_t)(eol - p);
        if (len >= HEADER_LINE_MAX)
            return bad(e, "a part header line is too long");
        char line[HEADER_LINE_MAX];
        memcpy(line, p, len);
        line[len] = 0;
        if (memchr(line, 0, len))
            return bad(e, "NUL in a part header");
        if (part_header(part, line, e) < 0)
            return -1;
        p = eol + 2;
    }
}

int multipart_parse(const char *body, size_t size, const char *boundary,
                    multipart_part *parts, int *count, swkdd_error *e)
{
    *count = 0;
    size_t blen = strlen(boundary);
    if (!blen || blen > 70)
        return bad(e, "the boundary parameter is missing or longer than 70 characters");
    char delim[80];
    snprintf(delim, sizeof delim, "\r\n--%s", boundary);
    size_t dlen = blen + 4;
    const char *end = body + size, *p;
    /* the first delimiter may start the body (no CRLF before it) or follow a preamble */
    if (size >= dlen - 2 && !memcmp(body, delim + 2, dlen - 2))
        p = body + dlen - 2;
    else if ((p = memmem(body, size, delim, dlen)))
        p += dlen;
    else
        return bad(e, "no opening boundary");
    for (;;) {
        if (end - p >= 2 && p[0] == '-' && p[1] == '-')
            return *count ? 0 : bad(e, "no parts");
        while (p < end && (*p == ' ' || *p == '\t')) /* transport padding */
            p++;
        if (end - p < 2 || p[0] != '\r' || p[1] != '\n')
            return bad(e, "a boundary line not followed by CRLF");
        p += 2;
        if (*count == MULTIPART_MAX_PARTS)
            return bad(e, "too many parts");
        multipart_part *part = &parts[*count];
        memset(part, 0, sizeof *part);
        if (part_headers(part, &p, end, e) < 0)
            return -1;
        const char *next = memmem(p, (size_t)(end - p), delim, dlen);
        if (!next)
            return bad(e, "a part is not closed by a boundary (truncated upload?)");
        part->data = p;
        part->size = (size_t)(next - p);
        (*count)++;
        p = next + dlen;
    }
}

const multipart_part *multipart_find(const multipart_part *parts, int count, const char *name)
{
    for (int i = 0; i < count; i++)
        if (!strcmp(parts[i].name, name))
            return &parts[i];
    return NULL;
}
