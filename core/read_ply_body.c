/*
 * read_ply_body.c — the PLY reader's body half: walks every element in file order,
 * in ascii or binary of either byte order, keeping the vertex x, y, z and the face
 * vertex index lists and skipping everything else.
 *
 * Binary loads go byte by byte into an integer (no unaligned access, no dependence on
 * the host's byte order). Every read is preceded by a check of the bytes left, and a
 * list's length is checked against them before its items are touched. A vertex
 * element without lists (the usual case) takes a fixed-stride fast path.
 */
#include "read_ply.h"

#include <limits.h>
#include <string.h>

/* The triangle fan of one face being read. */
typedef struct {
    uint32_t first, previous;
    unsigned long long corners;
} fan;

static int fan_add(fan *f, uint32_t v, rd_mesh *m, swkdd_error *error)
{
    if (f->corners == 0)
        f->first = v;
    else if (f->corners >= 2 && rd_push_tri(m, f->first, f->previous, v, error) < 0)
        return -1;
    f->previous = v;
    f->corners++;
    return 0;
}

static int name_width(const ply_element *e) { return (int)(e->name_length < 40 ? e->name_length : 40); }

/* ---- binary ---------------------------------------------------------------------- */

typedef struct {
    const unsigned char *base, *p, *end;
    int big;
} bin;

static size_t bin_left(const bin *b) { return (size_t)(b->end - b->p); }
static long long bin_offset(const bin *b) { return (long long)(b->p - b->base); }

static uint64_t load_bits(const unsigned char *p, size_t size, int big)
{
    uint64_t v = 0;
    if (big)
        for (size_t i = 0; i < size; i++)
            v = v << 8 | p[i];
    else
        for (size_t i = size; i-- > 0;)
            v = v << 8 | p[i];
    return v;
}

/* Integers saturate at LLONG_MAX (uint64 beyond it), which no range check accepts. */
static long long load_int(const unsigned char *p, ply_type t, int big)
{
    uint64_t b = load_bits(p, ply_type_size(t), big);
    switch (t) {
    case PLY_INT8: return (int8_t)b;
    case PLY_INT16: return (int16_t)b;
    case PLY_INT32: return (int32_t)b;
    case PLY_INT64: return (int64_t)b;
    case PLY_UINT64: return b > (uint64_t)LLONG_MAX ? LLONG_MAX : (long long)b;
    default: return (long long)b; /* uint8/16/32 */
    }
}

static double load_real(const unsigned char *p, ply_type t, int big)
{
    if (t == PLY_FLOAT32) {
        uint32_t u = (uint32_t)load_bits(p, 4, big);
        float f;
        memcpy(&f, &u, sizeof f);
        return f;
    }
    if (t == PLY_FLOAT64) {
        uint64_t u = load_bits(p, 8, big);
        double d;
        memcpy(&d, &u, sizeof d);
        return d;
    }
    if (t == PLY_UINT64)
        return (double)load_bits(p, 8, big);
    return (double)load_int(p, t, big);
}

static int bin_truncated(const bin *b, const ply_element *e, unsigned long long r,
                         swkdd_error *error)
{
    return rd_error_byte(error, bin_offset(b), "the file ends inside %.*s record %llu of %llu",
                         name_width(e), e->name, r + 1, e->count);
}

static int bin_face(bin *b, const ply_property *p, long long n, unsigned long long r,
                    unsigned long long nv, rd_mesh *m, swkdd_error *error)
{
    if (n < 3)
        return rd_error_byte(error, bin_offset(b), "face %llu has %lld vert%s (at least 3 "
                             "needed)", r, n, n == 1 ? "ex" : "ices");
    size_t size = ply_type_size(p->type);
    fan f = {0, 0, 0};
    for (long long k = 0; k < n; k++, b->p += size) {
        long long index = load_int(b->p, p->type, b->big);
        if (index < 0 || (unsigned long long)index >= nv)
            return rd_error_byte(error, bin_offset(b), "face index %lld out of range (file "
                                 "has %llu vertices)", index, nv);
        if (fan_add(&f, (uint32_t)index, m, error) < 0)
            return -1;
    }
    return 0;
}

static int bin_record(bin *b, const ply_header *h, int ei, unsigned long long r, rd_mesh *m,
                      swkdd_error *error)
{
    const ply_element *e = &h->elements[ei];
    unsigned long long nv = h->elements[h->vertex].count;
    double c[3] = {0, 0, 0};
    for (int j = 0; j < e->nprops; j++) {
        const ply_property *p = &e->props[j];
        size_t size = ply_type_size(p->count_type ? p->count_type : p->type);
        if (bin_left(b) < size)
            return bin_truncated(b, e, r, error);
        if (!p->count_type) {
            if (ei == h->vertex && (j == h->x || j == h->y || j == h->z))
                c[j == h->x ? 0 : j == h->y ? 1 : 2] = load_real(b->p, p->type, b->big);
            b->p += size;
            continue;
        }
        long long n = load_int(b->p, p->count_type, b->big);
        b->p += size;
        size_t item = ply_type_size(p->type);
        if (n < 0 || (unsigned long long)n > bin_left(b) / item)
            return rd_error_byte(error, bin_offset(b) - (long long)size,
                                 "%.*s record %llu: list of %lld items but %zu bytes are left",
                                 name_width(e), e->name, r + 1, n, bin_left(b));
        if (ei == h->face && j == h->indices) {
            if (bin_face(b, p, n, r + 1, nv, m, error) < 0)
                return -1;
        } else {
            b->p += (size_t)n * item;
        }
    }
    if (ei == h->vertex)
        return rd_push_vertex(m, c[0], c[1], c[2], error);
    return 0;
}

static int bin_element(bin *b, const ply_header *h, int ei, rd_mesh *m, swkdd_error *error)
{
    const ply_element *e = &h->elements[ei];
    if (e->nprops == 0)
        return 0;
    if (e->fixed_size) { /* no lists (so never the face element) */
        if (e->count > bin_left(b) / e->fixed_size)
            return bin_truncated(b, e, bin_left(b) / e->fixed_size, error);
        if (ei == h->vertex) { /* fixed stride: the x, y, z offsets never change */
            size_t off[3] = {0, 0, 0};
            for (int j = 0, o = 0; j < e->nprops; o += (int)ply_type_size(e->props[j].type), j++)
                if (j == h->x || j == h->y || j == h->z)
                    off[j == h->x ? 0 : j == h->y ? 1 : 2] = (size_t)o;
            ply_type tx = e->props[h->x].type, ty = e->props[h->y].type, tz = e->props[h->z].type;
            for (unsigned long long r = 0; r < e->count; r++, b->p += e->fixed_size)
                if (rd_push_vertex(m, load_real(b->p + off[0], tx, b->big),
                                   load_real(b->p + off[1], ty, b->big),
                                   load_real(b->p + off[2], tz, b->big), error) < 0)
                    return -1;
        } else {
            b->p += (size_t)e->count * e->fixed_size;
        }
        return 0;
    }
    for (unsigned long long r = 0; r < e->count; r++)
        if (bin_record(b, h, ei, r, m, error) < 0)
            return -1;
    return 0;
}

/* ---- ascii ----------------------------------------------------------------------- */

/* Moves to the next value of record r; an error at the end of the input. */
static int ascii_next(rd_text *t, const ply_element *e, unsigned long long r, swkdd_error *error)
{
    rd_skip_space(t, 0);
    if (t->p == t->end)
        return rd_error(error, t, "the file ends inside %.*s record %llu of %llu",
                        name_width(e), e->name, r + 1, e->count);
    return 0;
}

/* An integer token; one beyond 64 bits is an error naming `what` as out of range. */
static int ascii_int(rd_text *t, const char *what, long long *out, swkdd_error *error)
{
    char shown[40];
    rd_text at = *t;
    int rc = rd_parse_int(t, out);
    if (rc == -2)
        return rd_error(error, &at, "%s %s out of range", what,
                        rd_token_preview(&at, shown, sizeof shown));
    if (rc < 0 || (t->p < t->end && !rd_is_space(*t->p)))
        return rd_error(error, &at, "bad %s \"%s\"", what,
                        rd_token_preview(&at, shown, sizeof shown));
    return 0;
}

static int ascii_list(rd_text *t, const ply_header *h, int ei, int j, unsigned long long r,
                      rd_mesh *m, swkdd_error *error)
{
    const ply_element *e = &h->elements[ei];
    unsigned long long nv = h->elements[h->vertex].count;
    int is_face = ei == h->face && j == h->indices;
    rd_text at = *t;
    long long n;
    if (ascii_int(t, "list count", &n, error) < 0)
        return -1;
    if (n < 0 || (is_face && n < 3))
        return rd_error(error, &at, "%s %llu has %lld %s", is_face ? "face" : "list", r + 1, n,
                        is_face ? "vertices (at least 3 needed)" : "items");
    fan f = {0, 0, 0};
    for (long long k = 0; k < n; k++) {
        if (ascii_next(t, e, r, error) < 0)
            return -1;
        if (!is_face) {
            t->p += rd_token_length(t);
            continue;
        }
        rd_text item = *t;
        long long index;
        if (ascii_int(t, "face index", &index, error) < 0)
            return -1;
        if (index < 0 || (unsigned long long)index >= nv)
            return rd_error(error, &item, "face index %lld out of range (file has %llu "
                            "vertices)", index, nv);
        if (fan_add(&f, (uint32_t)index, m, error) < 0)
            return -1;
    }
    return 0;
}

static int ascii_record(rd_text *t, const ply_header *h, int ei, unsigned long long r,
                        rd_mesh *m, swkdd_error *error)
{
    const ply_element *e = &h->elements[ei];
    double c[3] = {0, 0, 0};
    for (int j = 0; j < e->nprops; j++) {
        if (ascii_next(t, e, r, error) < 0)
            return -1;
        if (e->props[j].count_type) {
            if (ascii_list(t, h, ei, j, r, m, error) < 0)
                return -1;
        } else if (ei == h->vertex && (j == h->x || j == h->y || j == h->z)) {
            if (rd_parse_double(t, &c[j == h->x ? 0 : j == h->y ? 1 : 2]) < 0)
                return rd_number_error(error, t, "vertex coordinate");
        } else {
            t->p += rd_token_length(t);
        }
    }
    if (ei == h->vertex)
        return rd_push_vertex(m, c[0], c[1], c[2], error);
    return 0;
}

int swkdd_ply_read_body(rd_text *t, const ply_header *h, rd_mesh *m, swkdd_error *error)
{
    bin b = {(const unsigned char *)t->base, (const unsigned char *)t->p,
             (const unsigned char *)t->end, h->encoding == PLY_BIG};
    for (int ei = 0; ei < h->nelements; ei++) {
        const ply_element *e = &h->elements[ei];
        if (h->encoding != PLY_ASCII) {
            if (bin_element(&b, h, ei, m, error) < 0)
                return -1;
            continue;
        }
        for (unsigned long long r = 0; e->nprops && r < e->count; r++)
            if (ascii_record(t, h, ei, r, m, error) < 0)
                return -1;
    }
    return 0;
}
