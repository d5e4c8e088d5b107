/*
 * write_mesh.c — swkdd_mesh_write: OBJ, PLY (ascii, binary LE/BE), STL (ascii, binary),
 * OFF, into a malloc'ed buffer.
 *
 * Text coordinates are written with the shortest of %.15g / %.17g that reads back to
 * the same double, so any mesh survives a round trip through any text format bit for
 * bit (after welding). PLY stores doubles, so binary PLY is exact too. STL can only hold
 * float32: a mesh whose coordinates are not floats (e.g. OBJ input) comes back rounded
 * to float. Numbers are formatted in the C locale whatever the process locale (a
 * per-thread uselocale, so other threads are not affected).
 */
#include "internal.h"

#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    char *data;
    size_t size, cap;
    int failed; /* out of memory: later writes are no-ops */
} wbuf;

static int wb_reserve(wbuf *b, size_t extra)
{
    if (b->failed)
        return -1;
    if (extra <= b->cap - b->size)
        return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap - b->size < extra) {
        if (cap > (size_t)-1 / 2) {
            b->failed = 1;
            return -1;
        }
        cap *= 2;
    }
    char *p = realloc(b->data, cap);
    if (!p) {
        b->failed = 1;
        return -1;
    }
    b->data = p;
    b->cap = cap;
    return 0;
}

static void wb_put(wbuf *b, const void *bytes, size_t n)
{
    if (n && wb_reserve(b, n) == 0) {
        memcpy(b->data + b->size, bytes, n);
        b->size += n;
    }
}

static void wb_printf(wbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void wb_printf(wbuf *b, const char *fmt, ...)
{
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (n > 0)
        wb_put(b, text, (size_t)n < sizeof text ? (size_t)n : sizeof text - 1);
}

/* The shortest of 15 or 17 significant digits that reads back as x exactly. */
static void wb_number(wbuf *b, double x)
{
    char text[40];
    int n = snprintf(text, sizeof text, "%.15g", x);
    if (strtod(text, NULL) != x)
        n = snprintf(text, sizeof text, "%.17g", x);
    wb_put(b, text, (size_t)n);
}

static void wb_point(wbuf *b, const char *prefix, const double *p, const char *suffix)
{
    wb_put(b, prefix, strlen(prefix));
    for (int i = 0; i < 3; i++) {
        if (i)
            wb_put(b, " ", 1);
        wb_number(b, p[i]);
    }
    wb_put(b, suffix, strlen(suffix));
}

static void put_u32(wbuf *b, uint32_t v, int big)
{
    unsigned char o[4];
    for (int i = 0; i < 4; i++)
        o[big ? 3 - i : i] = (unsigned char)(v >> (8 * i));
    wb_put(b, o, 4);
}

static void put_f64(wbuf *b, double x, int big)
{
    uint64_t v;
    memcpy(&v, &x, sizeof v);
    unsigned char o[8];
    for (int i = 0; i < 8; i++)
        o[big ? 7 - i : i] = (unsigned char)(v >> (8 * i));
    wb_put(b, o, 8);
}

static void put_f32(wbuf *b, double x)
{
    float f = (float)x;
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    put_u32(b, v, 0);
}

static void write_obj(const swkdd_mesh *m, wbuf *b)
{
    wb_printf(b, "# written by swkdd: %zu vertices, %zu triangles\n", m->nv, m->nf);
    for (size_t i = 0; i < m->nv; i++)
        wb_point(b, "v ", m->xyz + 3 * i, "\n");
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        wb_printf(b, "f %lu %lu %lu\n", (unsigned long)t[0] + 1, (unsigned long)t[1] + 1,
                  (unsigned long)t[2] + 1);
    }
}

static void write_off(const swkdd_mesh *m, wbuf *b)
{
    wb_printf(b, "OFF\n%zu %zu 0\n", m->nv, m->nf);
    for (size_t i = 0; i < m->nv; i++)
        wb_point(b, "", m->xyz + 3 * i, "\n");
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        wb_printf(b, "3 %u %u %u\n", t[0], t[1], t[2]);
    }
}

static void write_ply(const swkdd_mesh *m, swkdd_encoding enc, wbuf *b)
{
    const char *format = enc == SWKDD_ENCODING_ASCII       ? "ascii"
                         : enc == SWKDD_ENCODING_BINARY_BE ? "binary_big_endian"
                                                           : "binary_little_endian";
    wb_printf(b, "ply\nformat %s 1.0\ncomment written by swkdd\nelement vertex %zu\n"
                 "property double x\nproperty double y\nproperty double z\n"
                 "element face %zu\nproperty list uchar uint vertex_indices\nend_header\n",
              format, m->nv, m->nf);
    int big = enc == SWKDD_ENCODING_BINARY_BE;
    for (size_t i = 0; i < m->nv; i++) {
        if (enc == SWKDD_ENCODING_ASCII) {
            wb_point(b, "", m->xyz + 3 * i, "\n");
        } else {
            for (int k = 0; k < 3; k++)
                put_f64(b, m->xyz[3 * i + k], big);
        }
    }
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        if (enc == SWKDD_ENCODING_ASCII) {
            wb_printf(b, "3 %u %u %u\n", t[0], t[1], t[2]);
        } else {
            wb_put(b, "\3", 1);
            for (int k = 0; k < 3; k++)
                put_u32(b, t[k], big);
        }
    }
}

/* The unit normal of face f (zero for a degenerate face): STL insists on one. */
static void face_normal(const swkdd_mesh *m, size_t f, double n[3])
{
    const double *a = m->xyz + 3 * (size_t)m->tri[3 * f];
    const double *b = m->xyz + 3 * (size_t)m->tri[3 * f + 1];
    const double *c = m->xyz + 3 * (size_t)m->tri[3 * f + 2];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int i = 0; i < 3; i++)
        n[i] = len > 0 && isfinite(len) ? n[i] / len : 0.0;
}

/* Each vertex's "x y z" text, formatted once: a vertex is a corner of ~6 facets, and
 * formatting is most of the cost of ASCII STL. Returns 0, or -1 if out of memory. */
static int format_vertices(const swkdd_mesh *m, wbuf *text, size_t *start)
{
    for (size_t i = 0; i < m->nv; i++) {
        start[i] = text->size;
        wb_point(text, "", m->xyz + 3 * i, "");
    }
    start[m->nv] = text->size;
    return text->failed ? -1 : 0;
}

static void write_stl_ascii(const swkdd_mesh *m, wbuf *b)
{
    wbuf text = {NULL, 0, 0, 0};
    size_t *start = swkdd_alloc_array(m->nv + 1, sizeof *start);
    if (!start || format_vertices(m, &text, start) < 0) {
        free(start);
        free(text.data);
        b->failed = 1;
        return;
    }
    wb_printf(b, "solid swkdd\n");
    for (size_t f = 0; f < m->nf; f++) {
        double n[3];
        face_normal(m, f, n);
        wb_printf(b, "  facet normal %.9g %.9g %.9g\n    outer loop\n", n[0], n[1], n[2]);
        for (int k = 0; k < 3; k++) {
            uint32_t v = m->tri[3 * f + k];
            wb_put(b, "      vertex ", 13);
            wb_put(b, text.data + start[v], start[v + 1] - start[v]);
            wb_put(b, "\n", 1);
        }
        wb_put(b, "    endloop\n  endfacet\n", 23);
    }
    wb_printf(b, "endsolid swkdd\n");
    free(start);
    free(text.data);
}

static void write_stl_binary(const swkdd_mesh *m, wbuf *b)
{
    char header[80];
    memset(header, ' ', sizeof header);
    memcpy(header, "binary STL written by swkdd", 27); /* never "solid...": see read_stl.c */
    wb_put(b, header, sizeof header);
    put_u32(b, (uint32_t)m->nf, 0);
    for (size_t f = 0; f < m->nf; f++) {
        double n[3];
        face_normal(m, f, n);
        for (int k = 0; k < 3; k++)
            put_f32(b, n[k]);
        for (int k = 0; k < 3; k++) {
            const double *p = m->xyz + 3 * (size_t)m->tri[3 * f + k];
            put_f32(b, p[0]);
            put_f32(b, p[1]);
            put_f32(b, p[2]);
        }
        wb_put(b, "\0\0", 2);
    }
}

static int check_request(const swkdd_mesh *mesh, swkdd_format format, swkdd_encoding encoding,
                         char **out, size_t *out_size, swkdd_error *error)
{
    if (!mesh || !out || !out_size)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "swkdd_mesh_write: missing argument");
    if (format < SWKDD_FORMAT_OBJ || format > SWKDD_FORMAT_OFF)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "cannot write format %d", (int)format);
    if (encoding < SWKDD_ENCODING_ASCII || encoding > SWKDD_ENCODING_BINARY_BE)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "unknown encoding %d", (int)encoding);
    if (format == SWKDD_FORMAT_STL && encoding != SWKDD_ENCODING_ASCII && mesh->nf > UINT32_MAX)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT, "binary STL holds at most 2^32-1 "
                               "triangles, the mesh has %zu", mesh->nf);
    return 0;
}

int swkdd_mesh_write(const swkdd_mesh *mesh, swkdd_format format, swkdd_encoding encoding,
                     char **out, size_t *out_size, swkdd_error *error)
{
    if (check_request(mesh, format, encoding, out, out_size, error) < 0)
        return -1;
    locale_t c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    locale_t previous = c_locale ? uselocale(c_locale) : (locale_t)0;
    wbuf b = {NULL, 0, 0, 0};
    switch (format) {
    case SWKDD_FORMAT_OBJ: write_obj(mesh, &b); break;
    case SWKDD_FORMAT_OFF: write_off(mesh, &b); break;
    case SWKDD_FORMAT_PLY: write_ply(mesh, encoding, &b); break;
    default:
        if (encoding == SWKDD_ENCODING_ASCII)
            write_stl_ascii(mesh, &b);
        else
            write_stl_binary(mesh, &b);
        break;
    }
    if (c_locale) {
        uselocale(previous);
        freelocale(c_locale);
    }
    if (b.failed || wb_reserve(&b, 1) < 0) {
        free(b.data);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory writing a %zu-vertex "
                               "mesh", mesh->nv);
    }
    b.data[b.size] = '\0'; /* convenient for text formats; not counted in the size */
    *out = b.data;
    *out_size = b.size;
    return 0;
}
