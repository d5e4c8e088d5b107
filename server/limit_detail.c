/*
 * limit_detail.c — which limit an error is about, for the error body (see limit_detail.h).
 */
#include "limit_detail.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

/* "(--json-max-depth 32)" anywhere in the text: name and value. */
static json_t *option_detail(const char *text)
{
    const char *p = strstr(text, "(--");
    if (!p)
        return NULL;
    p += 3;
    char name[64];
    size_t n = 0;
    while ((islower((unsigned char)*p) || *p == '-') && n + 1 < sizeof name)
        name[n++] = *p++;
    name[n] = 0;
    if (!n || *p != ' ' || !isdigit((unsigned char)p[1]))
        return NULL;
    char *end;
    unsigned long long v = strtoull(p + 1, &end, 10);
    if (*end != ')')
        return NULL;
    return json_pack("{s:s, s:I}", "limit", name, "value", (json_int_t)v);
}

json_t *limit_detail(const server_config *cfg, const swkdd_error *e)
{
    if (e->code != SWKDD_ERR_LIMIT && e->code != APP_ERR_TOO_LARGE &&
        e->code != APP_ERR_BAD_REQUEST)
        return NULL;
    json_t *d = option_detail(e->text);
    if (d || e->code != SWKDD_ERR_LIMIT || !strstr(e->text, "read limit"))
        return d;
    if (strstr(e->text, "vert"))
        return json_pack("{s:s, s:I}", "limit", "max-vertices-read", "value",
                         (json_int_t)cfg->limits.max_vertices);
    return json_pack("{s:s, s:I}", "limit", "max-faces-read", "value",
                     (json_int_t)cfg->limits.max_faces);
}
