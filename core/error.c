/*
 * error.c — filling swkdd_error, the clock and checked allocation.
 *
 * Small helpers every stage uses; kept apart so that no stage owns them.
 */
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

const char *swkdd_error_code_name(swkdd_error_code code)
{
    switch (code) {
    case SWKDD_OK: return "ok";
    case SWKDD_ERR_USAGE: return "usage";
    case SWKDD_ERR_FORMAT: return "format";
    case SWKDD_ERR_PARSE: return "parse";
    case SWKDD_ERR_MESH: return "mesh";
    case SWKDD_ERR_LIMIT: return "limit";
    case SWKDD_ERR_NOMEM: return "nomem";
    case SWKDD_ERR_NUMERIC: return "numeric";
    case SWKDD_ERR_MISMATCH: return "mismatch";
    }
    return "unknown";
}

static void error_vset(swkdd_error *error, swkdd_error_code code, long line,
                       long long offset, const char *fmt, va_list ap)
{
    if (!error)
        return;
    error->code = code;
    error->line = line;
    error->offset = offset;
    vsnprintf(error->text, sizeof error->text, fmt, ap);
}

int swkdd_error_set(swkdd_error *error, swkdd_error_code code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(error, code, 0, -1, fmt, ap);
    va_end(ap);
    return -1;
}

int swkdd_error_at(swkdd_error *error, swkdd_error_code code, long line, long long offset,
                   const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    error_vset(error, code, line, offset, fmt, ap);
    va_end(ap);
    return -1;
}

void swkdd_error_clear(swkdd_error *error)
{
    if (!error)
        return;
    error->code = SWKDD_OK;
    error->line = 0;
    error->offset = -1;
    error->text[0] = '\0';
}

double swkdd_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

void *swkdd_alloc_array(size_t n, size_t size)
{
    if (size && n > (size_t)-1 / size)
        return NULL;
    size_t bytes = n * size;
    return malloc(bytes ? bytes : 1);
}

void *swkdd_calloc_array(size_t n, size_t size)
{
    if (size && n > (size_t)-1 / size)
        return NULL;
    return calloc(n ? n : 1, size ? size : 1);
}
