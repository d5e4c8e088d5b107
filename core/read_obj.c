/*
 * read_obj.c — the Wavefront OBJ reader: `v` and `f` statements, nothing else.
 *
 * A first pass counts the `v` lines, for two reasons: the vertex array is allocated
 * once, and a positive face index can be checked against the file's vertex count on
 * the line where it appears ("line 17: face index 1200 out of range (file has 1024
 * vertices)") even when it points forward. Negative indices are relative to the
 * vertices read so far, as the OBJ specification says. `f a/b/c`, `f a//c` and `f a/b`
 * use only the vertex part; polygons are fan-triangulated (a, b, c), (a, c, d), ...
 * Other statements (vt, vn, g, o, s, usemtl, mtllib, l, p, curves) are skipped, as are
 * extra columns on `v` lines (w, or the r g b of vertex colours).
 */
#include "read_internal.h"

/* Is the statement on this line the one-letter keyword `c`? */
static int is_statement(const char *p, const char *end, char c)
{
    return p < end && *p == c && (p + 1 == end || rd_is_space(p[1]));
}

static size_t count_vertex_lines(const char *data, size_t size)
{
    rd_text t;
    rd_text_init(&t, data, size);
    size_t count = 0;
    while (t.p < t.end) {
        rd_skip_blank(&t);
        count += is_statement(t.p, t.end, 'v');
        rd_next_line(&t);
    }
    return count;
}

static int read_vertex(rd_text *t, rd_mesh *m, swkdd_error *error)
{
    double c[3];
    t->p++; /* the 'v' */
    for (int i = 0; i < 3; i++) {
        if (rd_at_eol(t))
            return rd_error(error, t, "vertex has %d coordinate%s (3 needed)", i,
                            i == 1 ? "" : "s");
        if (rd_parse_double(t, &c[i]) < 0)
            return rd_number_error(error, t, "vertex coordinate");
    }
    return rd_push_vertex(m, c[0], c[1], c[2], error);
}

/* Parses one face corner ("12", "-3", "12/4/7", "12//7") into a 0-based vertex index. */
static int read_corner(rd_text *t, const rd_mesh *m, size_t file_vertices, uint32_t *out,
                       swkdd_error *error)
{
    char shown[40];
    rd_text at = *t; /* for messages: the corner's own offset */
    long long index;
    int rc = rd_parse_int(t, &index);
    if (rc == -2)
        return rd_error(error, &at, "face index %s is too large (file has %zu vertices)",
                        rd_token_preview(&at, shown, sizeof shown), file_vertices);
    if (rc < 0 || (t->p < t->end && !rd_is_space(*t->p) && *t->p != '/'))
        return rd_error(error, &at, "bad face index \"%s\"",
                        rd_token_preview(&at, shown, sizeof shown));
    while (t->p < t->end && !rd_is_space(*t->p))
        t->p++; /* the texture and normal indices are not used */
    if (index == 0)
        return rd_error(error, &at, "face index 0 is invalid (OBJ indices start at 1)");
    if (index > 0) {
        if ((unsigned long long)index > file_vertices)
            return rd_error(error, &at, "face index %lld out of range (file has %zu vertices)",
                            index, file_vertices);
        *out = (uint32_t)(index - 1);
    } else {
        if ((unsigned long long)-index > m->nv)
            return rd_error(error, &at,
                            "relative face index %lld reaches before the first vertex "
                            "(%zu vertices so far)", index, m->nv);
        *out = (uint32_t)((long long)m->nv + index);
    }
    return 0;
}

static int read_face(rd_text *t, rd_mesh *m, size_t file_vertices, swkdd_error *error)
{
    rd_text start = *t;
    uint32_t first = 0, previous = 0, v = 0;
    size_t corners = 0;
    t->p++; /* the 'f' */
    while (!rd_at_eol(t)) {
        if (read_corner(t, m, file_vertices, &v, error) < 0)
            return -1;
        if (corners == 0)
            first = v;
        else if (corners >= 2 && rd_push_tri(m, first, previous, v, error) < 0)
            return -1;
        previous = v;
        corners++;
    }
    if (corners < 3)
        return rd_error(error, &start, "face has %zu vert%s (at least 3 needed)", corners,
                        corners == 1 ? "ex" : "ices");
    return 0;
}

int swkdd_read_obj(const char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    size_t file_vertices = count_vertex_lines(data, size);
    if (rd_mesh_reserve_vertices(m, file_vertices, error) < 0)
        return -1;
    rd_text t;
    rd_text_init(&t, data, size);
    int rc = 0;
    while (rc == 0 && t.p < t.end) {
        rd_skip_blank(&t);
        if (is_statement(t.p, t.end, 'v'))
            rc = read_vertex(&t, m, error);
        else if (is_statement(t.p, t.end, 'f'))
            rc = read_face(&t, m, file_vertices, error);
        rd_next_line(&t);
    }
    rd_text_done(&t);
    return rc;
}
