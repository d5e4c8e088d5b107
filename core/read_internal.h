/*
 * read_internal.h — what the mesh readers (read_*.c) share: the growing mesh they fill,
 * a bounded text cursor that knows its line number and byte offset, and the number
 * parsers.
 *
 * The input is never NUL-terminated: every helper here takes the end pointer and never
 * reads at or past it. Counts taken from a file never drive an allocation on their own;
 * rd_mesh_reserve_* is called only with counts already checked against what the bytes
 * can hold, and the push functions grow geometrically under the read limits.
 */
#ifndef SWKDD_READ_INTERNAL_H
#define SWKDD_READ_INTERNAL_H

#include "internal.h"

/* The object files call these by swkdd_-prefixed names, so that libswkdd.a exports
 * nothing outside its prefix (tests/boundaries.test.sh checks); the source keeps the
 * short names of the readers. */
#define rd_error swkdd_rd_error
#define rd_error_byte swkdd_rd_error_byte
#define rd_looks_like_text swkdd_rd_looks_like_text
#define rd_mesh_free swkdd_rd_mesh_free
#define rd_mesh_grow_faces swkdd_rd_mesh_grow_faces
#define rd_mesh_grow_vertices swkdd_rd_mesh_grow_vertices
#define rd_mesh_init swkdd_rd_mesh_init
#define rd_mesh_reserve_faces swkdd_rd_mesh_reserve_faces
#define rd_mesh_reserve_vertices swkdd_rd_mesh_reserve_vertices
#define rd_next_line swkdd_rd_next_line
#define rd_number_error swkdd_rd_number_error
#define rd_parse_double swkdd_rd_parse_double
#define rd_parse_double_range swkdd_rd_parse_double_range
#define rd_parse_int swkdd_rd_parse_int
#define rd_skip_space swkdd_rd_skip_space
#define rd_text_done swkdd_rd_text_done
#define rd_text_init swkdd_rd_text_init
#define rd_token_is swkdd_rd_token_is
#define rd_token_preview swkdd_rd_token_preview

#include <locale.h>

/* The mesh a reader builds: vertex records as they appear (before welding) and
 * triangles after fan triangulation. */
typedef struct {
    double *xyz;
    size_t nv, cap_v;
    uint32_t *tri;
    size_t nf, cap_f;
    size_t max_vertices; /* effective limits: the caller's, capped by 32-bit indices */
    size_t max_faces;
} rd_mesh;

void rd_mesh_init(rd_mesh *m, const swkdd_read_limits *limits);
void rd_mesh_free(rd_mesh *m);
/* Makes room for `n` more vertex records / triangles; LIMIT or NOMEM errors. */
int rd_mesh_reserve_vertices(rd_mesh *m, size_t n, swkdd_error *error);
int rd_mesh_reserve_faces(rd_mesh *m, size_t n, swkdd_error *error);
/* The slow paths of the pushes below (grow, then push). */
int rd_mesh_grow_vertices(rd_mesh *m, swkdd_error *error);
int rd_mesh_grow_faces(rd_mesh *m, swkdd_error *error);

static inline int rd_push_vertex(rd_mesh *m, double x, double y, double z,
                                 swkdd_error *error)
{
    if (m->nv == m->cap_v && rd_mesh_grow_vertices(m, error) < 0)
        return -1;
    double *p = m->xyz + 3 * m->nv++;
    p[0] = x;
    p[1] = y;
    p[2] = z;
    return 0;
}

/* Indices must already be checked against the vertex count. */
static inline int rd_push_tri(rd_mesh *m, uint32_t a, uint32_t b, uint32_t c,
                              swkdd_error *error)
{
    if (m->nf == m->cap_f && rd_mesh_grow_faces(m, error) < 0)
        return -1;
    uint32_t *t = m->tri + 3 * m->nf++;
    t[0] = a;
    t[1] = b;
    t[2] = c;
    return 0;
}

/* A cursor over text bytes. `line` is the 1-based line that `p` is on. */
typedef struct {
    const char *base, *p, *end;
    long line;
    locale_t c_locale; /* made on first use by the strtod fallback, then kept */
} rd_text;

void rd_text_init(rd_text *t, const void *data, size_t size);
void rd_text_done(rd_text *t);

static inline long long rd_offset(const rd_text *t) { return (long long)(t->p - t->base); }

static inline int rd_is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}
static inline int rd_is_space(char c) { return rd_is_blank(c) || c == '\n'; }

/* Skips blanks on the current line (never the newline). */
static inline void rd_skip_blank(rd_text *t)
{
    while (t->p < t->end && rd_is_blank(*t->p))
        t->p++;
}

/* True at the end of the current line (newline or end of input), after blanks. */
static inline int rd_at_eol(rd_text *t)
{
    rd_skip_blank(t);
    return t->p == t->end || *t->p == '\n';
}

/* Moves to the start of the next line (or the end of input). */
void rd_next_line(rd_text *t);

/* Skips whitespace including newlines; with `comment` nonzero, also from that
 * character to the end of its line. */
void rd_skip_space(rd_text *t, char comment);

/* Length of the token at p (up to whitespace or the end). */
static inline size_t rd_token_length(const rd_text *t)
{
    const char *q = t->p;
    while (q < t->end && !rd_is_space(*q))
        q++;
    return (size_t)(q - t->p);
}

/* Case-insensitive: is the token at p exactly `word`? (Does not advance.) */
int rd_token_is(const rd_text *t, const char *word);

/* Parses one number token (up to whitespace) at p into *out and advances past it.
 * Accepts what strtod accepts in the C locale, including nan and inf. Returns 0, or -1
 * leaving p at the token when it is not exactly a number. */
int rd_parse_double(rd_text *t, double *out);

/* Parses [+-]digits at p (stops at the first non-digit) and advances. Returns 0, -1 if
 * there is no digit, -2 on overflow of a 64-bit integer (p is then past the digits). */
int rd_parse_int(rd_text *t, long long *out);

/* The same as rd_parse_double on a bounded byte range [p, end); *stop is set past the
 * number. Used by the binary-free paths too. */
int rd_parse_double_range(const char *p, const char *end, double *out, const char **stop,
                          locale_t *c_locale);

/* PARSE errors that start with where they are: "line N: ..." for text (line and byte
 * offset set from the cursor), "byte N: ..." for binary (line 0). Return -1. */
int rd_error(swkdd_error *error, const rd_text *t, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int rd_error_byte(swkdd_error *error, long long offset, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* "bad <what> "<token>"" for the number token at the cursor, or, for a token longer
 * than any number we parse, says so. Returns -1. */
int rd_number_error(swkdd_error *error, const rd_text *t, const char *what);
/* The token at the cursor, shortened and made printable, for quoting in a message. */
const char *rd_token_preview(const rd_text *t, char *buffer, size_t size);

/* Text-looking bytes: no NUL and few control characters in the first `probe` bytes. */
int rd_looks_like_text(const unsigned char *data, size_t size, size_t probe);

/* The readers; each fills `m` or sets `error` and returns -1. */
int swkdd_read_obj(const char *data, size_t size, rd_mesh *m, swkdd_error *error);
int swkdd_read_ply(const char *data, size_t size, rd_mesh *m, swkdd_error *error);
int swkdd_read_stl(const char *data, size_t size, rd_mesh *m, swkdd_error *error);
int swkdd_read_off(const char *data, size_t size, rd_mesh *m, swkdd_error *error);

/* OFF's first-line keyword ([ST][C][N][4][n]OFF): 0 if the token is not one, else a
 * mask of RD_OFF_* saying which columns the vertex lines carry (read_off.c). */
enum { RD_OFF = 1, RD_OFF_ST = 2, RD_OFF_C = 4, RD_OFF_N = 8, RD_OFF_4 = 16, RD_OFF_NDIM = 32 };
int swkdd_off_keyword(const char *p, size_t n);

/* Detection with the caller's hint for the ambiguous cases (read.c and detect.c). */
swkdd_format swkdd_detect_format_hint(const void *data, size_t size, swkdd_format hint);

#endif
