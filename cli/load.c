/*
 * load.c — files into descriptors for the command line (see load.h).
 */
#include "load.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "descriptor_json.h"
#include "apperr.h"
#include "ids_time.h"

int cli_read_file(const char *path, char **data, size_t *size, swkdd_error *e)
{
    FILE *f = strcmp(path, "-") ? fopen(path, "rb") : stdin;
    if (!f)
        return app_error_set(e, SWKDD_ERR_USAGE, "cannot open: %s", strerror(errno));
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (len < cap)
            break;
        char *grown = cap > ((size_t)-1 >> 2) ? NULL : realloc(buf, 2 * cap + 1);
        if (!grown) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = grown;
        cap *= 2;
    }
    int failed = ferror(f);
    if (f != stdin)
        fclose(f);
    if (!buf)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory reading the file");
    if (failed) {
        free(buf);
        return app_error_set(e, SWKDD_ERR_USAGE, "read error");
    }
    buf[len] = '\0';
    *data = buf;
    *size = len;
    return 0;
}

int cli_looks_like_json(const char *data, size_t size)
{
    size_t i = 0;
    while (i < size && (data[i] == ' ' || data[i] == '\t' || data[i] == '\r' || data[i] == '\n'))
        i++;
    return i < size && data[i] == '{';
}

static swkdd_descriptor *descriptor_from_json_text(const char *data, size_t size,
                                                   swkdd_error *e)
{
    json_error_t jerr;
    json_t *obj = json_loadb(data, size, JSON_REJECT_DUPLICATES, &jerr);
    if (!obj) {
        app_error_at(e, SWKDD_ERR_PARSE, jerr.line, jerr.position, "JSON: %s", jerr.text);
        return NULL;
    }
    swkdd_descriptor *d = descriptor_from_json(obj, e);
    json_decref(obj);
    return d;
}

swkdd_descriptor *cli_load_descriptor(const char *path, const swkdd_params *params,
                                      double *read_ms, const char **format, swkdd_error *e)
{
    double t0 = wall_ms();
    char *data = NULL;
    size_t size = 0;
    if (cli_read_file(path, &data, &size, e) < 0)
        return NULL;
    if (read_ms)
        *read_ms = wall_ms() - t0;
    swkdd_descriptor *d;
    if (cli_looks_like_json(data, size)) {
        d = descriptor_from_json_text(data, size, e);
        if (format)
            *format = "json";
    } else {
        swkdd_format hint = swkdd_format_from_name(path);
        d = swkdd_describe_bytes(data, size, hint, NULL, params, e);
        if (format)
            *format = swkdd_format_name(swkdd_detect_format(data, size) != SWKDD_FORMAT_UNKNOWN
                                            ? swkdd_detect_format(data, size)
                                            : hint);
    }
    free(data);
    if (d)
        cli_print_warnings(path, d);
    return d;
}

void cli_print_warning_list(const char *path, const json_t *list)
{
    size_t i;
    const json_t *w;
    json_array_foreach(list, i, w)
        fprintf(stderr, "swkdd: %s: warning: %s: %s\n", path,
                json_string_value(json_object_get(w, "code")) ?: "?",
                json_string_value(json_object_get(w, "message")) ?: "");
}

void cli_print_warnings(const char *path, const swkdd_descriptor *d)
{
    json_t *list = descriptor_warnings_json(d);
    cli_print_warning_list(path, list);
    json_decref(list);
}

void cli_print_error(const char *path, const swkdd_error *e)
{
    fprintf(stderr, "swkdd: %s: %s", path, e->text);
    if (e->line > 0 && e->offset >= 0)
        fprintf(stderr, " (line %ld, byte %lld)", e->line, e->offset);
    else if (e->line > 0)
        fprintf(stderr, " (line %ld)", e->line);
    else if (e->offset >= 0)
        fprintf(stderr, " (byte %lld)", e->offset);
    fputc('\n', stderr);
}

int cli_exit_code(const swkdd_error *e)
{
    switch (e->code) {
    case SWKDD_ERR_FORMAT:
    case SWKDD_ERR_PARSE:
    case SWKDD_ERR_MESH:
    case SWKDD_ERR_LIMIT:
    case SWKDD_ERR_MISMATCH:
    case SWKDD_ERR_USAGE: /* a file we cannot open is bad input too */
        return EXIT_BADINPUT;
    default:
        return EXIT_FAIL;
    }
}
