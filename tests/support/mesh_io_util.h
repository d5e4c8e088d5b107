/*
 * mesh_io_util.h — helpers the reader and writer tests share: reading a file into
 * memory, reading a sample skull of the data directory, parsing a string or exact-size
 * copy (so ASan sees any read past the end), and checking that a read fails with a given
 * code, message part and position.
 */
#ifndef SWKDD_MESH_IO_UTIL_H
#define SWKDD_MESH_IO_UTIL_H

#include "check.h"
#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static inline char *io_slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *data = NULL;
    size_t cap = 0, n = 0, got;
    do {
        if (cap - n < 65536) {
            cap = cap ? 2 * cap : 1 << 20;
            char *p = realloc(data, cap);
            if (!p) {
                free(data);
                fclose(f);
                return NULL;
            }
            data = p;
        }
        got = fread(data + n, 1, cap - n, f);
        n += got;
    } while (got > 0);
    fclose(f);
    *size = n;
    return data;
}

/* Parses exactly `size` bytes from a fresh allocation of that size. */
static inline swkdd_mesh *io_read_exact(const void *data, size_t size, swkdd_format hint,
                                        const swkdd_read_limits *limits, swkdd_error *error)
{
    char *copy = malloc(size ? size : 1);
    if (size)
        memcpy(copy, data, size);
    swkdd_mesh *m = swkdd_mesh_read(size ? copy : NULL, size, hint, limits, error);
    free(copy);
    return m;
}

static inline swkdd_mesh *io_read_text(const char *text, swkdd_format hint, swkdd_error *error)
{
    return io_read_exact(text, strlen(text), hint, NULL, error);
}

/* A failed read is "clean": a known code, a message, and a position only for parses. */
static inline int io_error_is_clean(const swkdd_error *e)
{
    int known = e->code == SWKDD_ERR_FORMAT || e->code == SWKDD_ERR_PARSE ||
                e->code == SWKDD_ERR_MESH || e->code == SWKDD_ERR_LIMIT;
    return known && e->text[0] != '\0' && strlen(e->text) < SWKDD_ERROR_TEXT_LENGTH;
}

/* Reads bytes that must fail with `code`, a text containing `part`, and (when line > 0)
 * that line; offset_wanted >= 0 also checks the byte offset. */
#define EXPECT_READ_ERROR(data, size, hint, code_, part, line_, offset_wanted)                \
    do {                                                                                      \
        swkdd_error e_;                                                                       \
        swkdd_mesh *m_ = io_read_exact((data), (size), (hint), NULL, &e_);                    \
        CHECK(m_ == NULL, "expected an error containing \"%s\"", (part));                     \
        swkdd_mesh_free(m_);                                                                  \
        if (!m_) {                                                                            \
            CHECK(e_.code == (code_), "code %s, wanted %s (%s)",                              \
                  swkdd_error_code_name(e_.code), swkdd_error_code_name(code_), e_.text);     \
            CHECK(strstr(e_.text, (part)) != NULL, "\"%s\" does not contain \"%s\"",          \
                  e_.text, (part));                                                           \
            if ((line_) > 0)                                                                  \
                CHECK(e_.line == (line_), "line %ld, wanted %ld (%s)", e_.line,               \
                      (long)(line_), e_.text);                                                \
            if ((offset_wanted) >= 0)                                                         \
                CHECK(e_.offset == (offset_wanted), "offset %lld, wanted %lld (%s)",          \
                      e_.offset, (long long)(offset_wanted), e_.text);                        \
        }                                                                                     \
    } while (0)

#define EXPECT_TEXT_ERROR(text, hint, code_, part, line_)                                     \
    EXPECT_READ_ERROR((text), strlen(text), (hint), (code_), (part), (line_), -1)

/* The sample skull `name` of the data directory (check_data_dir), read; NULL, and a failed
 * check naming the file and the reader's error, if it does not read. */
static inline swkdd_mesh *io_read_skull(const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), name);
    size_t size = 0;
    char *data = io_slurp(path, &size);
    swkdd_error err = {0};
    swkdd_mesh *m = data ? swkdd_mesh_read(data, size, swkdd_format_from_name(name), NULL, &err)
                         : NULL;
    free(data);
    CHECK(m != NULL, "cannot read %s: %s", path, data ? err.text : "no such file");
    return m;
}

#endif
