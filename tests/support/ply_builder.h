/*
 * ply_builder.h — writes PLY test files value by value in any of the three encodings,
 * so one description of a file yields its ascii, little- and big-endian versions.
 */
#ifndef SWKDD_PLY_BUILDER_H
#define SWKDD_PLY_BUILDER_H

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { PB_ASCII = 0, PB_LE = 1, PB_BE = 2 };

typedef struct {
    char *data;
    size_t size, cap;
    int encoding;
} pbuf;

static inline void pb_put(pbuf *b, const void *p, size_t n)
{
    if (b->cap - b->size < n) {
        while (b->cap - b->size < n)
            b->cap = b->cap ? 2 * b->cap : 1024;
        b->data = realloc(b->data, b->cap);
    }
    memcpy(b->data + b->size, p, n);
    b->size += n;
}

static inline void pb_printf(pbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static inline void pb_printf(pbuf *b, const char *fmt, ...)
{
    char text[4096];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    pb_put(b, text, (size_t)n);
}

static inline const char *pb_format_name(int encoding)
{
    return encoding == PB_ASCII ? "ascii"
           : encoding == PB_LE  ? "binary_little_endian"
                                : "binary_big_endian";
}

static inline size_t pb_type_size(const char *type)
{
    static const struct { const char *name; size_t size; } t[] = {
        {"char", 1},   {"int8", 1},    {"uchar", 1},  {"uint8", 1},   {"short", 2},
        {"int16", 2},  {"ushort", 2},  {"uint16", 2}, {"int", 4},     {"int32", 4},
        {"uint", 4},   {"uint32", 4},  {"float", 4},  {"float32", 4}, {"double", 8},
        {"float64", 8}, {"int64", 8},  {"uint64", 8}};
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++)
        if (strcmp(type, t[i].name) == 0)
            return t[i].size;
    return 0;
}

static inline int pb_is_real(const char *type)
{
    return strncmp(type, "float", 5) == 0 || strcmp(type, "double") == 0;
}

/* Appends one value of `type`; in ascii followed by a space. */
static inline void pb_value(pbuf *b, const char *type, double v)
{
    if (b->encoding == PB_ASCII) {
        if (pb_is_real(type))
            pb_printf(b, "%.17g ", v);
        else
            pb_printf(b, "%lld ", (long long)v);
        return;
    }
    size_t size = pb_type_size(type);
    uint64_t bits;
    if (pb_is_real(type) && size == 4) {
        float f = (float)v;
        uint32_t u;
        memcpy(&u, &f, 4);
        bits = u;
    } else if (pb_is_real(type)) {
        memcpy(&bits, &v, 8);
    } else {
        bits = (uint64_t)(int64_t)v;
    }
    unsigned char out[8];
    for (size_t i = 0; i < size; i++)
        out[b->encoding == PB_BE ? size - 1 - i : i] = (unsigned char)(bits >> (8 * i));
    pb_put(b, out, size);
}

/* Ends a record: a newline in ascii, nothing in binary. */
static inline void pb_end_record(pbuf *b)
{
    if (b->encoding == PB_ASCII)
        pb_put(b, "\n", 1);
}

#endif
