/*
 * read_stl.c — the STL reader, binary and ASCII.
 *
 * Binary: an 80-byte header, a little-endian uint32 triangle count, then 50 bytes per
 * triangle (normal, three corners as float32, a 2-byte attribute). Many binary files
 * start their header with "solid", so the size rule 84 + 50 * count == size is tried
 * before anything else; a count that the size does not back is reported with both
 * numbers, never allocated. ASCII: solid / facet normal / outer loop / vertex x y z ... /
 * endloop / endfacet / endsolid, keywords case-insensitive, several solids allowed.
 * The file's normals are ignored (the geometry defines them). Every corner is its own
 * vertex record; read.c welds them.
 */
#include "read_internal.h"

#include <string.h>

#define STL_HEADER 80
#define STL_RECORD 50

static uint32_t load_le32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static double load_float_le(const unsigned char *b)
{
    uint32_t u = load_le32(b);
    float f;
    memcpy(&f, &u, sizeof f);
    return (double)f;
}

static int read_binary(const unsigned char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    if (size < STL_HEADER + 4)
        return rd_error_byte(error, (long long)size,
                             "binary STL is %zu bytes, shorter than its 84-byte header", size);
    uint64_t count = load_le32(data + STL_HEADER);
    uint64_t holds = (size - STL_HEADER - 4) / STL_RECORD;
    if (count != holds)
        return rd_error_byte(error, STL_HEADER,
                             "binary STL claims %llu triangles but the file holds %llu",
                             (unsigned long long)count, (unsigned long long)holds);
    if (rd_mesh_reserve_vertices(m, 3 * (size_t)count, error) < 0 ||
        rd_mesh_reserve_faces(m, (size_t)count, error) < 0)
        return -1;
    const unsigned char *p = data + STL_HEADER + 4;
    for (size_t i = 0; i < count; i++, p += STL_RECORD) {
        for (int corner = 0; corner < 3; corner++) {
            const unsigned char *c = p + 12 + 12 * corner; /* after the normal */
            rd_push_vertex(m, load_float_le(c), load_float_le(c + 4), load_float_le(c + 8),
                           error); /* reserved above: cannot fail */
        }
        uint32_t v = (uint32_t)(3 * i);
        rd_push_tri(m, v, v + 1, v + 2, error);
    }
    return 0;
}

/* Moves to the next token, which must be `word`, and past it. */
static int expect(rd_text *t, const char *word, swkdd_error *error)
{
    char shown[40];
    rd_skip_space(t, 0);
    if (!rd_token_is(t, word))
        return rd_error(error, t, "expected \"%s\" but found \"%s\"", word,
                        rd_token_preview(t, shown, sizeof shown));
    t->p += strlen(word);
    return 0;
}

static int read_numbers(rd_text *t, double *out, int n, const char *what, swkdd_error *error)
{
    for (int i = 0; i < n; i++) {
        rd_skip_space(t, 0);
        if (rd_parse_double(t, &out[i]) < 0)
            return rd_number_error(error, t, what);
    }
    return 0;
}

static int read_facet(rd_text *t, rd_mesh *m, swkdd_error *error)
{
    double xyz[3];
    rd_text start = *t;
    if (expect(t, "facet", error) < 0 || expect(t, "normal", error) < 0 ||
        read_numbers(t, xyz, 3, "normal coordinate", error) < 0 || expect(t, "outer", error) < 0 ||
        expect(t, "loop", error) < 0)
        return -1;
    size_t first = m->nv, corners = 0;
    for (;;) {
        rd_skip_space(t, 0);
        if (!rd_token_is(t, "vertex"))
            break;
        t->p += 6;
        if (read_numbers(t, xyz, 3, "vertex coordinate", error) < 0 ||
            rd_push_vertex(m, xyz[0], xyz[1], xyz[2], error) < 0)
            return -1;
        if (++corners >= 3 &&
            rd_push_tri(m, (uint32_t)first, (uint32_t)(m->nv - 2), (uint32_t)(m->nv - 1),
                        error) < 0)
            return -1;
    }
    if (corners < 3)
        return rd_error(error, &start, "facet has %zu vert%s (at least 3 needed)", corners,
                        corners == 1 ? "ex" : "ices");
    return expect(t, "endloop", error) < 0 || expect(t, "endfacet", error) < 0 ? -1 : 0;
}

static int read_ascii(const char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    rd_text t;
    rd_text_init(&t, data, size);
    int rc = 0;
    rd_skip_space(&t, 0);
    while (rc == 0 && t.p < t.end) {
        if ((rc = expect(&t, "solid", error)) < 0)
            break;
        rd_next_line(&t); /* the name */
        for (;;) {
            rd_skip_space(&t, 0);
            if (t.p == t.end) {
                rc = rd_error(error, &t, "ASCII STL ends before \"endsolid\" (truncated?)");
                break;
            }
            if (rd_token_is(&t, "endsolid")) {
                rd_next_line(&t);
                break;
            }
            if ((rc = read_facet(&t, m, error)) < 0)
                break;
        }
        rd_skip_space(&t, 0);
    }
    rd_text_done(&t);
    return rc;
}

static int starts_with_solid(const char *data, size_t size)
{
    rd_text t;
    rd_text_init(&t, data, size);
    rd_skip_space(&t, 0);
    return rd_token_is(&t, "solid");
}

int swkdd_read_stl(const char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    const unsigned char *bytes = (const unsigned char *)data;
    int size_rule = size >= STL_HEADER + 4 &&
                    (uint64_t)STL_HEADER + 4 + (uint64_t)STL_RECORD * load_le32(bytes + 80) ==
                        (uint64_t)size;
    if (!size_rule && starts_with_solid(data, size) && rd_looks_like_text(bytes, size, 4096))
        return read_ascii(data, size, m, error);
    return read_binary(bytes, size, m, error);
}
