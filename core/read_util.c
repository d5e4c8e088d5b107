/*
 * read_util.c — the helpers behind read_internal.h: the growing reader mesh, the text
 * cursor and the number parsers.
 *
 * Numbers are the hot path of every text reader (a 50k-vertex OBJ has 150k of them), so
 * the common case — a short decimal such as "-1.234567" — is converted exactly by hand
 * (Clinger's fast path: a mantissa below 2^53 and a power of ten below 10^23 are both
 * exact doubles, so one multiplication or division rounds correctly). Everything else
 * (17-digit round-trip output, exponents out of range, nan, inf, hex) is copied into a
 * bounded local buffer, NUL-terminated there, and given to strtod_l in the C locale, so
 * the result never depends on the process locale and never reads past the input.
 */
#include "read_internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Longest number token we accept; longer ones are reported, not truncated. */
#define RD_MAX_NUMBER 400

void rd_mesh_init(rd_mesh *m, const swkdd_read_limits *limits)
{
    memset(m, 0, sizeof *m);
    m->max_vertices = limits->max_vertices;
    if (m->max_vertices > (size_t)UINT32_MAX)
        m->max_vertices = (size_t)UINT32_MAX; /* faces hold 32-bit indices */
    m->max_faces = limits->max_faces;
    if (m->max_faces > (size_t)-1 / (3 * sizeof(uint32_t)))
        m->max_faces = (size_t)-1 / (3 * sizeof(uint32_t));
}

void rd_mesh_free(rd_mesh *m)
{
    free(m->xyz);
    free(m->tri);
    m->xyz = NULL;
    m->tri = NULL;
    m->nv = m->nf = m->cap_v = m->cap_f = 0;
}

static int resize_vertices(rd_mesh *m, size_t cap, swkdd_error *error)
{
    if (cap > (size_t)-1 / (3 * sizeof(double)))
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for %zu vertices", cap);
    double *p = realloc(m->xyz, (cap ? cap : 1) * 3 * sizeof(double));
    if (!p)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for %zu vertices", cap);
    m->xyz = p;
    m->cap_v = cap;
    return 0;
}

static int resize_faces(rd_mesh *m, size_t cap, swkdd_error *error)
{
    uint32_t *p = realloc(m->tri, (cap ? cap : 1) * 3 * sizeof(uint32_t));
    if (!p)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for %zu triangles", cap);
    m->tri = p;
    m->cap_f = cap;
    return 0;
}

static int vertex_limit_error(const rd_mesh *m, swkdd_error *error)
{
    return swkdd_error_set(error, SWKDD_ERR_LIMIT,
                           "the file has more than %zu vertex records (the read limit)",
                           m->max_vertices);
}

static int face_limit_error(const rd_mesh *m, swkdd_error *error)
{
    return swkdd_error_set(error, SWKDD_ERR_LIMIT,
                           "the file has more than %zu triangles (the read limit)",
                           m->max_faces);
}

int rd_mesh_reserve_vertices(rd_mesh *m, size_t n, swkdd_error *error)
{
    if (n > m->max_vertices - m->nv)
        return vertex_limit_error(m, error);
    if (m->nv + n <= m->cap_v)
        return 0;
    return resize_vertices(m, m->nv + n, error);
}

int rd_mesh_reserve_faces(rd_mesh *m, size_t n, swkdd_error *error)
{
    if (n > m->max_faces - m->nf)
        return face_limit_error(m, error);
    if (m->nf + n <= m->cap_f)
        return 0;
    return resize_faces(m, m->nf + n, error);
}

int rd_mesh_grow_vertices(rd_mesh *m, swkdd_error *error)
{
    if (m->nv >= m->max_vertices)
        return vertex_limit_error(m, error);
    size_t cap = m->cap_v < 1024 ? 1024 : m->cap_v * 2;
    if (cap > m->max_vertices || cap < m->cap_v)
        cap = m->max_vertices;
    return resize_vertices(m, cap, error);
}

int rd_mesh_grow_faces(rd_mesh *m, swkdd_error *error)
{
    if (m->nf >= m->max_faces)
        return face_limit_error(m, error);
    size_t cap = m->cap_f < 1024 ? 1024 : m->cap_f * 2;
    if (cap > m->max_faces || cap < m->cap_f)
        cap = m->max_faces;
    return resize_faces(m, cap, error);
}

void rd_text_init(rd_text *t, const void *data, size_t size)
{
    t->base = t->p = data;
    t->end = t->base + size;
    t->line = 1;
    t->c_locale = (locale_t)0;
}

void rd_text_done(rd_text *t)
{
    if (t->c_locale)
        freelocale(t->c_locale);
    t->c_locale = (locale_t)0;
}

void rd_next_line(rd_text *t)
{
    const char *nl = memchr(t->p, '\n', (size_t)(t->end - t->p));
    if (nl) {
        t->p = nl + 1;
        t->line++;
    } else {
        t->p = t->end;
    }
}

void rd_skip_space(rd_text *t, char comment)
{
    while (t->p < t->end) {
        char c = *t->p;
        if (c == '\n') {
            t->line++;
            t->p++;
        } else if (rd_is_blank(c)) {
            t->p++;
        } else if (comment && c == comment) {
            const char *nl = memchr(t->p, '\n', (size_t)(t->end - t->p));
            t->p = nl ? nl : t->end; /* the newline itself is counted above */
        } else {
            return;
        }
    }
}

int rd_token_is(const rd_text *t, const char *word)
{
    size_t n = strlen(word);
    if ((size_t)(t->end - t->p) < n)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = t->p[i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != word[i])
            return 0;
    }
    return t->p + n == t->end || rd_is_space(t->p[n]);
}

static const double exact_powers_of_ten[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* The exact fast path; returns 0 with *out set, or -1 to defer to strtod. */
static int parse_decimal_fast(const char *p, const char *end, double *out)
{
    int negative = 0, any_digit = 0, dropped = 0, significant = 0;
    long exponent = 0;
    uint64_t mantissa = 0;
    if (p < end && (*p == '-' || *p == '+'))
        negative = *p++ == '-';
    for (; p < end && is_digit(*p); p++) {
        any_digit = 1;
        if (mantissa == 0 && *p == '0')
            continue;
        if (significant < 19) {
            mantissa = mantissa * 10 + (uint64_t)(*p - '0');
            significant++;
        } else {
            dropped = 1;
            exponent++;
        }
    }
    if (p < end && *p == '.') {
        for (p++; p < end && is_digit(*p); p++) {
            any_digit = 1;
            if (mantissa == 0 && *p == '0') {
                exponent--;
                continue;
            }
            if (significant < 19) {
                mantissa = mantissa * 10 + (uint64_t)(*p - '0');
                significant++;
                exponent--;
            } else {
                dropped = 1;
            }
        }
    }
    if (!any_digit)
        return -1;
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        int exp_negative = 0;
        long e = 0;
        if (p < end && (*p == '-' || *p == '+'))
            exp_negative = *p++ == '-';
        if (p == end || !is_digit(*p))
            return -1;
        for (; p < end && is_digit(*p); p++)
            if (e < 100000)
                e = e * 10 + (*p - '0');
        exponent += exp_negative ? -e : e;
    }
    if (p != end || dropped)
        return -1;
    if (mantissa == 0) {
        *out = negative ? -0.0 : 0.0;
        return 0;
    }
    if (mantissa > (UINT64_C(1) << 53) || exponent < -22 || exponent > 22)
        return -1;
    double v = (double)mantissa;
    v = exponent < 0 ? v / exact_powers_of_ten[-exponent] : v * exact_powers_of_ten[exponent];
    *out = negative ? -v : v;
    return 0;
}

int rd_parse_double_range(const char *p, const char *end, double *out, const char **stop,
                          locale_t *c_locale)
{
    const char *token_end = p;
    while (token_end < end && !rd_is_space(*token_end))
        token_end++;
    size_t length = (size_t)(token_end - p);
    if (length == 0)
        return -1;
    if (parse_decimal_fast(p, token_end, out) == 0) {
        *stop = token_end;
        return 0;
    }
    if (length > RD_MAX_NUMBER)
        return -1;
    char buffer[RD_MAX_NUMBER + 1];
    memcpy(buffer, p, length);
    buffer[length] = '\0';
    if (!*c_locale)
        *c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    char *parsed_end;
    double v = *c_locale ? strtod_l(buffer, &parsed_end, *c_locale)
                         : strtod(buffer, &parsed_end);
    if (parsed_end != buffer + length)
        return -1;
    *out = v;
    *stop = token_end;
    return 0;
}

int rd_parse_double(rd_text *t, double *out)
{
    const char *stop;
    if (rd_parse_double_range(t->p, t->end, out, &stop, &t->c_locale) < 0)
        return -1;
    t->p = stop;
    return 0;
}

int rd_parse_int(rd_text *t, long long *out)
{
    const char *p = t->p;
    int negative = 0;
    if (p < t->end && (*p == '-' || *p == '+'))
        negative = *p++ == '-';
    if (p == t->end || !is_digit(*p))
        return -1;
    unsigned long long v = 0;
    int overflow = 0;
    for (; p < t->end && is_digit(*p); p++) {
        unsigned d = (unsigned)(*p - '0');
        if (v > (9223372036854775807ULL - d) / 10)
            overflow = 1;
        else
            v = v * 10 + d;
    }
    t->p = p;
    if (overflow)
        return -2;
    *out = negative ? -(long long)v : (long long)v;
    return 0;
}

int rd_looks_like_text(const unsigned char *data, size_t size, size_t probe)
{
    size_t n = size < probe ? size : probe, control = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = data[i];
        if (c == 0)
            return 0;
        if (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v')
            control++;
    }
    return control * 100 <= n; /* a stray control byte or two is still text */
}

int rd_error(swkdd_error *error, const rd_text *t, const char *fmt, ...)
{
    char text[SWKDD_ERROR_TEXT_LENGTH];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    return swkdd_error_at(error, SWKDD_ERR_PARSE, t->line, rd_offset(t), "line %ld: %s",
                          t->line, text);
}

int rd_error_byte(swkdd_error *error, long long offset, const char *fmt, ...)
{
    char text[SWKDD_ERROR_TEXT_LENGTH];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    return swkdd_error_at(error, SWKDD_ERR_PARSE, 0, offset, "byte %lld: %s", offset, text);
}

const char *rd_token_preview(const rd_text *t, char *buffer, size_t size)
{
    size_t n = rd_token_length(t), shown = n < size - 4 ? n : size - 4;
    for (size_t i = 0; i < shown; i++) {
        unsigned char c = (unsigned char)t->p[i];
        buffer[i] = c >= 0x20 && c < 0x7f ? (char)c : '?';
    }
    if (shown < n)
        memcpy(buffer + shown, "...", 4);
    else
        buffer[shown] = '\0';
    if (n == 0)
        snprintf(buffer, size, "%s", t->p == t->end ? "end of file" : "end of line");
    return buffer;
}

int rd_number_error(swkdd_error *error, const rd_text *t, const char *what)
{
    char shown[40];
    size_t n = rd_token_length(t);
    if (n > RD_MAX_NUMBER)
        return rd_error(error, t, "bad %s: a number of %zu characters (at most %d)", what, n,
                        RD_MAX_NUMBER);
    return rd_error(error, t, "bad %s \"%s\"", what, rd_token_preview(t, shown, sizeof shown));
}
