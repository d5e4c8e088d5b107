/*
 * read_ply.c — the PLY reader's header half: ascii, binary_little_endian and
 * binary_big_endian headers, element counts, and the entry point swkdd_read_ply.
 *
 * The header is parsed into a table of elements and properties; read_ply_body.c then
 * walks the body element by element in file order, which is the only way to skip unknown
 * elements (edge, material, ...) correctly. The vertex element gives x, y, z (any
 * scalar type, any position among other properties); the face element gives the list
 * named vertex_indices (or vertex_index) with any integer count and index types, fan
 * triangulated. Everything else is skipped.
 *
 * Before anything is allocated, each element's count is checked against the least
 * number of body bytes its records can take (binary: the fixed bytes of a record, list
 * counts included; ascii: two characters per value), so a header that claims 4e9
 * vertices for a 1 KB body is an error, not a 100 GB malloc. In binary, every list
 * length is checked against the bytes left before it is read.
 */
#include "read_ply.h"

#include <stdlib.h>
#include <string.h>

static const struct { const char *name; ply_type type; } type_names[] = {
    {"char", PLY_INT8},     {"int8", PLY_INT8},       {"uchar", PLY_UINT8},
    {"uint8", PLY_UINT8},   {"short", PLY_INT16},     {"int16", PLY_INT16},
    {"ushort", PLY_UINT16}, {"uint16", PLY_UINT16},   {"int", PLY_INT32},
    {"int32", PLY_INT32},   {"uint", PLY_UINT32},     {"uint32", PLY_UINT32},
    {"int64", PLY_INT64},   {"uint64", PLY_UINT64},   {"float", PLY_FLOAT32},
    {"float32", PLY_FLOAT32}, {"double", PLY_FLOAT64}, {"float64", PLY_FLOAT64}};

static int word_is(const char *w, size_t n, const char *s)
{
    return strlen(s) == n && memcmp(w, s, n) == 0;
}

/* The next blank-separated word on the header line; n = 0 at the end of the line. */
static const char *next_word(rd_text *t, size_t *n)
{
    rd_skip_blank(t);
    const char *w = t->p;
    *n = rd_token_length(t);
    t->p += *n;
    return w;
}

static ply_type parse_type(const char *w, size_t n)
{
    for (size_t i = 0; i < sizeof type_names / sizeof type_names[0]; i++)
        if (word_is(w, n, type_names[i].name))
            return type_names[i].type;
    return PLY_NONE;
}

static int header_error(rd_text *t, swkdd_error *error, const char *what, const char *w,
                        size_t n)
{
    return rd_error(error, t, "PLY header: %s \"%.*s\"", what, (int)(n < 40 ? n : 40), w);
}

static int parse_format(rd_text *t, ply_header *h, swkdd_error *error)
{
    size_t n;
    const char *w = next_word(t, &n);
    if (word_is(w, n, "ascii"))
        h->encoding = PLY_ASCII;
    else if (word_is(w, n, "binary_little_endian"))
        h->encoding = PLY_LITTLE;
    else if (word_is(w, n, "binary_big_endian"))
        h->encoding = PLY_BIG;
    else
        return header_error(t, error, "unknown format", w, n);
    return 0;
}

static int parse_element(rd_text *t, ply_header *h, swkdd_error *error)
{
    size_t n;
    if (h->nelements == PLY_MAX_ELEMENTS)
        return rd_error(error, t, "PLY header: more than %d elements", PLY_MAX_ELEMENTS);
    ply_element *e = &h->elements[h->nelements];
    memset(e, 0, sizeof *e);
    e->name = next_word(t, &e->name_length);
    e->line = t->line;
    if (e->name_length == 0)
        return rd_error(error, t, "PLY header: element without a name");
    rd_skip_blank(t);
    const char *count = t->p;
    long long c;
    int rc = rd_parse_int(t, &c);
    n = (size_t)(t->p - count) + rd_token_length(t);
    if (rc == -2)
        return header_error(t, error, "element count too large", count, n);
    if (rc < 0 || !rd_at_eol(t))
        return header_error(t, error, "bad element count", count, n);
    if (c < 0)
        return rd_error(error, t, "PLY header: negative %.*s element count %lld",
                        (int)(e->name_length < 40 ? e->name_length : 40), e->name, c);
    e->count = (unsigned long long)c;
    h->nelements++;
    return 0;
}

static int parse_property(rd_text *t, ply_header *h, swkdd_error *error)
{
    size_t n;
    if (h->nelements == 0)
        return rd_error(error, t, "PLY header: property before any element");
    ply_element *e = &h->elements[h->nelements - 1];
    if (e->nprops == PLY_MAX_PROPERTIES)
        return rd_error(error, t, "PLY header: more than %d properties in an element",
                        PLY_MAX_PROPERTIES);
    ply_property *p = &e->props[e->nprops];
    const char *w = next_word(t, &n);
    p->count_type = PLY_NONE;
    if (word_is(w, n, "list")) {
        w = next_word(t, &n);
        p->count_type = parse_type(w, n);
        if (!ply_is_integer_type(p->count_type))
            return header_error(t, error, "list count type must be an integer type, not", w, n);
        w = next_word(t, &n);
    }
    p->type = parse_type(w, n);
    if (p->type == PLY_NONE)
        return header_error(t, error, "unknown property type", w, n);
    p->name = next_word(t, &p->name_length);
    if (p->name_length == 0)
        return rd_error(error, t, "PLY header: property without a name");
    e->nprops++;
    return 0;
}

static int find_property(const ply_element *e, const char *name)
{
    for (int i = 0; i < e->nprops; i++)
        if (word_is(e->props[i].name, e->props[i].name_length, name))
            return i;
    return -1;
}

/* Finds the vertex and face elements and the properties that matter in them. */
static int assign_roles(rd_text *t, ply_header *h, swkdd_error *error)
{
    h->vertex = h->face = -1;
    for (int i = 0; i < h->nelements; i++) {
        const ply_element *e = &h->elements[i];
        if (h->vertex < 0 && word_is(e->name, e->name_length, "vertex"))
            h->vertex = i;
        else if (h->face < 0 && word_is(e->name, e->name_length, "face"))
            h->face = i;
    }
    if (h->vertex < 0)
        return rd_error(error, t, "PLY header: no vertex element");
    const ply_element *v = &h->elements[h->vertex];
    h->x = find_property(v, "x");
    h->y = find_property(v, "y");
    h->z = find_property(v, "z");
    if (h->x < 0 || h->y < 0 || h->z < 0)
        return rd_error(error, t, "PLY header: the vertex element lacks property x, y or z");
    if (v->props[h->x].count_type || v->props[h->y].count_type || v->props[h->z].count_type)
        return rd_error(error, t, "PLY header: vertex x, y and z must be scalars, not lists");
    h->indices = -1;
    if (h->face < 0)
        return 0;
    const ply_element *f = &h->elements[h->face];
    h->indices = find_property(f, "vertex_indices");
    if (h->indices < 0)
        h->indices = find_property(f, "vertex_index");
    if (h->indices < 0 || !f->props[h->indices].count_type)
        return rd_error(error, t, "PLY header: the face element has no vertex_indices list");
    if (!ply_is_integer_type(f->props[h->indices].type))
        return rd_error(error, t, "PLY header: face vertex indices must be of an integer type");
    return 0;
}

/* Record sizes, then every count against the body bytes that could back it; the error
 * names the element's header line. */
static int check_counts(rd_text *t, ply_header *h, size_t body, swkdd_error *error)
{
    size_t left = body + (h->encoding == PLY_ASCII); /* no separator after the last value */
    for (int i = 0; i < h->nelements; i++) {
        ply_element *e = &h->elements[i];
        size_t fixed = 0, min_bytes = 0;
        int has_list = 0;
        for (int j = 0; j < e->nprops; j++) {
            const ply_property *p = &e->props[j];
            has_list |= p->count_type != PLY_NONE;
            size_t bytes = ply_type_size(p->count_type ? p->count_type : p->type);
            fixed += bytes;
            min_bytes += h->encoding == PLY_ASCII ? 2 : bytes;
        }
        e->fixed_size = has_list ? 0 : fixed;
        e->min_bytes = min_bytes;
        if (min_bytes && e->count > left / min_bytes)
            return swkdd_error_at(error, SWKDD_ERR_PARSE, e->line, rd_offset(t),
                                  "line %ld: PLY header: %.*s element count %llu but the body "
                                  "has %zu bytes", e->line,
                                  (int)(e->name_length < 40 ? e->name_length : 40), e->name,
                                  e->count, body);
        left -= (size_t)e->count * min_bytes;
    }
    return 0;
}

static int parse_header_line(rd_text *t, ply_header *h, swkdd_error *error, int *done)
{
    size_t n;
    const char *w = next_word(t, &n);
    if (word_is(w, n, "end_header"))
        *done = 1;
    else if (word_is(w, n, "format"))
        return parse_format(t, h, error);
    else if (word_is(w, n, "element"))
        return parse_element(t, h, error);
    else if (word_is(w, n, "property"))
        return parse_property(t, h, error);
    else if (n && !word_is(w, n, "comment") && !word_is(w, n, "obj_info"))
        return header_error(t, error, "unknown line", w, n);
    return 0;
}

static int parse_header(rd_text *t, ply_header *h, swkdd_error *error)
{
    int done = 0;
    h->encoding = -1;
    rd_next_line(t); /* "ply" */
    while (!done) {
        if (t->p == t->end)
            return rd_error(error, t, "PLY header ends without end_header (truncated?)");
        if (parse_header_line(t, h, error, &done) < 0)
            return -1;
        rd_next_line(t);
    }
    if (h->encoding < 0)
        return rd_error(error, t, "PLY header: no format line");
    if (assign_roles(t, h, error) < 0)
        return -1;
    return check_counts(t, h, (size_t)(t->end - t->p), error);
}

int swkdd_read_ply(const char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    ply_header *h = calloc(1, sizeof *h);
    if (!h)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory");
    rd_text t;
    rd_text_init(&t, data, size);
    if (size >= 3 && memcmp(data, "\xEF\xBB\xBF", 3) == 0)
        t.p += 3; /* a UTF-8 byte order mark */
    int rc = parse_header(&t, h, error);
    if (rc == 0) {
        const ply_element *v = &h->elements[h->vertex];
        size_t faces = h->face >= 0 ? (size_t)h->elements[h->face].count : 0;
        rc = rd_mesh_reserve_vertices(m, (size_t)v->count, error);
        if (rc == 0)
            rc = rd_mesh_reserve_faces(m, faces, error);
    }
    if (rc == 0)
        rc = swkdd_ply_read_body(&t, h, m, error);
    rd_text_done(&t);
    free(h);
    return rc;
}
