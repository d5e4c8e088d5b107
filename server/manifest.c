/*
 * manifest.c — parsing bulk-job manifests (see manifest.h).
 *
 * Errors carry the CSV line number, because the person fixing a 2,000-row manifest
 * needs to know which row is wrong.
 */
#include "manifest.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

#define MANIFEST_MAX_ROWS 100000
#define CSV_MAX_COLUMNS 16

void manifest_free(manifest *m)
{
    for (int i = 0; i < m->count; i++) {
        free(m->rows[i].file);
        meta_free(&m->rows[i].meta);
    }
    free(m->rows);
    m->rows = NULL;
    m->count = 0;
}

static manifest_row *add_row(manifest *m, const char *file, swkdd_error *e)
{
    if (m->count >= MANIFEST_MAX_ROWS) {
        app_error_set(e, SWKDD_ERR_PARSE, "manifest: more than %d rows", MANIFEST_MAX_ROWS);
        return NULL;
    }
    for (int i = 0; i < m->count; i++)
        if (!strcmp(m->rows[i].file, file)) {
            app_error_set(e, SWKDD_ERR_PARSE, "manifest: \"%.100s\" appears twice", file);
            return NULL;
        }
    manifest_row *rows = realloc(m->rows, (size_t)(m->count + 1) * sizeof *rows);
    if (!rows) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    m->rows = rows;
    manifest_row *r = &rows[m->count];
    memset(r, 0, sizeof *r);
    meta_init(&r->meta);
    if (!(r->file = strdup(file))) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    m->count++;
    return r;
}

/* ---- CSV ---- */
typedef struct {
    const char *p, *end;
    long line;
} csv;

/* One field into out (malloc'ed); *last = 1 at the end of the record. */
static int csv_field(csv *c, char **out, int *last, swkdd_error *e)
{
    size_t cap = 64, n = 0;
    char *buf = malloc(cap);
    if (!buf)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    int quoted = c->p < c->end && *c->p == '"';
    if (quoted)
        c->p++;
    for (;;) {
        if (c->p >= c->end) {
            if (quoted) {
                free(buf);
                return app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv line %ld: unclosed quote",
                                     c->line);
            }
            *last = 1;
            break;
        }
        char ch = *c->p;
        if (quoted && ch == '"') {
            if (c->p + 1 < c->end && c->p[1] == '"') {
                c->p += 2;
                ch = '"';
            } else {
                quoted = 0;
                c->p++;
                continue;
            }
        } else if (!quoted && (ch == ',' || ch == '\n' || ch == '\r')) {
            if (ch == ',') {
                c->p++;
                *last = 0;
            } else {
                c->p += (ch == '\r' && c->p + 1 < c->end && c->p[1] == '\n') ? 2 : 1;
                c->line++;
                *last = 1;
            }
            break;
        } else {
            if (ch == '\n')
                c->line++;
            if (ch == 0) {
                free(buf);
                return app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv line %ld: NUL byte", c->line);
            }
            c->p++;
        }
        if (n + 2 > cap) {
            char *b = realloc(buf, cap *= 2);
            if (!b) {
                free(buf);
                return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
            }
            buf = b;
        }
        buf[n++] = ch;
    }
    buf[n] = 0;
    *out = buf;
    return 0;
}

/* A record's fields; *n = 0 for a blank line. */
static int csv_record(csv *c, char **fields, int *n, swkdd_error *e)
{
    *n = 0;
    int last = 0;
    while (!last) {
        if (*n == CSV_MAX_COLUMNS) {
            for (int i = 0; i < *n; i++)
                free(fields[i]);
            return app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv line %ld: more than %d columns",
                                 c->line, CSV_MAX_COLUMNS);
        }
        if (csv_field(c, &fields[*n], &last, e) < 0) {
            for (int i = 0; i < *n; i++)
                free(fields[i]);
            return -1;
        }
        (*n)++;
    }
    if (*n == 1 && !fields[0][0]) {
        free(fields[0]);
        *n = 0;
    }
    return 0;
}

static void free_fields(char **f, int n)
{
    for (int i = 0; i < n; i++)
        free(f[i]);
}

int manifest_parse_csv(const char *text, size_t size, manifest *m, swkdd_error *e)
{
    memset(m, 0, sizeof *m);
    csv c = {text, text + size, 1};
    if (size >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3))
        c.p += 3;
    char *head[CSV_MAX_COLUMNS], *f[CSV_MAX_COLUMNS];
    int nh = 0, file_col = -1;
    while (c.p < c.end && nh == 0)
        if (csv_record(&c, head, &nh, e) < 0)
            return -1;
    skull_meta probe;
    meta_init(&probe);
    for (int i = 0; i < nh; i++) {
        if (!strcmp(head[i], "file")) {
            file_col = i;
            continue;
        }
        if (meta_set_text(&probe, head[i], "", e) != 1) {
            app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv: unknown column \"%.60s\"", head[i]);
            meta_free(&probe);
            free_fields(head, nh);
            return -1;
        }
    }
    meta_free(&probe);
    if (file_col < 0) {
        free_fields(head, nh);
        return app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv: no \"file\" column in the header");
    }
    int rc = 0;
    while (rc == 0 && c.p < c.end) {
        long line = c.line;
        int n;
        if ((rc = csv_record(&c, f, &n, e)) < 0 || n == 0)
            continue;
        if (n != nh) {
            rc = app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv line %ld: %d fields, the header has %d",
                               line, n, nh);
        } else {
            manifest_row *r = add_row(m, f[file_col], e);
            for (int i = 0; r && i < n && rc == 0; i++)
                if (i != file_col && f[i][0] && meta_set_text(&r->meta, head[i], f[i], e) < 0) {
                    char text2[SWKDD_ERROR_TEXT_LENGTH];
                    snprintf(text2, sizeof text2, "%s", e ? e->text : "");
                    rc = app_error_set(e, SWKDD_ERR_PARSE, "manifest.csv line %ld: %.180s", line, text2);
                }
            if (!r)
                rc = -1;
        }
        free_fields(f, n);
    }
    free_fields(head, nh);
    if (rc < 0)
        manifest_free(m);
    return rc;
}

/* ---- JSON ---- */
static int json_row(manifest *m, const char *file, const json_t *obj, int with_file, swkdd_error *e)
{
    json_t *copy = json_deep_copy(obj);
    if (!copy)
        return app_error_set(e, SWKDD_ERR_PARSE, "manifest.json: an entry is not an object");
    if (with_file)
        json_object_del(copy, "file");
    manifest_row *r = add_row(m, file, e);
    int rc = r ? meta_from_json(copy, &r->meta, e) : -1;
    if (rc < 0 && r) {
        char text[SWKDD_ERROR_TEXT_LENGTH];
        snprintf(text, sizeof text, "%s", e ? e->text : "");
        app_error_set(e, SWKDD_ERR_PARSE, "manifest.json, %.60s: %.160s", file, text);
    }
    json_decref(copy);
    return rc;
}

int manifest_parse_json(const char *text, size_t size, const json_limits *limits, manifest *m,
                        swkdd_error *e)
{
    memset(m, 0, sizeof *m);
    json_t *j = json_load_limited(text, size, limits, "manifest.json", SWKDD_ERR_PARSE, e);
    if (!j)
        return -1;
    int rc = 0;
    if (json_is_array(j)) {
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v) {
            const char *file = json_string_value(json_object_get(v, "file"));
            if (!json_is_object(v) || !file) {
                rc = app_error_set(e, SWKDD_ERR_PARSE, "manifest.json[%zu]: an object with \"file\"", i);
                break;
            }
            if ((rc = json_row(m, file, v, 1, e)) < 0)
                break;
        }
    } else if (json_is_object(j)) {
        const char *file;
        json_t *v;
        json_object_foreach(j, file, v)
            if ((rc = json_row(m, file, v, 0, e)) < 0)
                break;
    } else {
        rc = app_error_set(e, SWKDD_ERR_PARSE, "manifest.json: an array or an object");
    }
    json_decref(j);
    if (rc < 0)
        manifest_free(m);
    return rc;
}

manifest_row *manifest_find(manifest *m, const char *name)
{
    for (int i = 0; i < m->count; i++)
        if (!strcmp(m->rows[i].file, name))
            return &m->rows[i];
    const char *base = strrchr(name, '/');
    base = base ? base + 1 : name;
    manifest_row *found = NULL;
    for (int i = 0; i < m->count; i++)
        if (!strcmp(m->rows[i].file, base)) {
            if (found)
                return NULL; /* ambiguous */
            found = &m->rows[i];
        }
    return found;
}
