/*
 * read_off.c — the OFF (Object File Format, Geomview) reader.
 *
 * Layout: an optional keyword line ([ST][C][N]OFF), a counts line "nv nf ne", nv
 * vertex lines, nf face lines "k i1 ... ik [colour]". '#' starts a comment anywhere.
 * Vertex and face lines are read one per line, so the extra columns of COFF (colour),
 * NOFF (normal) and STOFF (texture) and a face's trailing colour are skipped without
 * having to know how many there are. Indices are 0-based. Before anything is
 * allocated, the counts are checked against the body (see check_counts) and the
 * reservation is capped by the smallest well-formed records ("0 0 0\n" per vertex,
 * "3 0 0 0\n" per face). 4OFF, nOFF and binary OFF are refused.
 */
#include "read_internal.h"

#include <string.h>

#define MIN_VERTEX_BYTES 6
#define MIN_FACE_BYTES 8

int swkdd_off_keyword(const char *p, size_t n)
{
    int mask = RD_OFF;
    size_t i = 0;
    if (n >= 2 && p[0] == 'S' && p[1] == 'T')
        mask |= RD_OFF_ST, i += 2;
    if (i < n && p[i] == 'C')
        mask |= RD_OFF_C, i++;
    if (i < n && p[i] == 'N')
        mask |= RD_OFF_N, i++;
    if (i < n && p[i] == '4')
        mask |= RD_OFF_4, i++;
    if (i < n && p[i] == 'n')
        mask |= RD_OFF_NDIM, i++;
    return n - i == 3 && memcmp(p + i, "OFF", 3) == 0 ? mask : 0;
}

static int read_keyword(rd_text *t, swkdd_error *error)
{
    char shown[40];
    rd_skip_space(t, '#');
    size_t n = rd_token_length(t);
    int mask = swkdd_off_keyword(t->p, n);
    if (!mask)
        return 0; /* the keyword line is optional */
    if (mask & (RD_OFF_4 | RD_OFF_NDIM))
        return rd_error(error, t, "%s: 4D and n-dimensional OFF are not supported",
                        rd_token_preview(t, shown, sizeof shown));
    t->p += n;
    rd_skip_blank(t);
    if (rd_token_is(t, "binary"))
        return rd_error(error, t, "binary OFF is not supported");
    return 0;
}

static int read_count(rd_text *t, const char *what, long long *out, swkdd_error *error)
{
    char shown[40];
    rd_skip_space(t, '#');
    rd_text at = *t;
    int rc = rd_parse_int(t, out);
    if (rc == -2)
        return rd_error(error, &at, "OFF header: %s count %s is too large", what,
                        rd_token_preview(&at, shown, sizeof shown));
    if (rc < 0 || (t->p < t->end && !rd_is_space(*t->p) && *t->p != '#'))
        return rd_error(error, &at, "OFF header: bad %s count \"%s\"", what,
                        rd_token_preview(&at, shown, sizeof shown));
    if (*out < 0)
        return rd_error(error, &at, "OFF header: negative %s count %lld", what, *out);
    return 0;
}

/* A count the body cannot back even at two bytes per record ("0\n") is refused outright;
 * below that, the readers report precisely where the data runs out. */
static int check_counts(const rd_text *counts, const rd_text *t, long long nv, long long nf,
                        swkdd_error *error)
{
    size_t body = (size_t)(t->end - t->p);
    if ((unsigned long long)nv > body / 2)
        return rd_error(error, counts, "OFF header: vertex count %lld but the body has %zu "
                        "bytes", nv, body);
    if ((unsigned long long)nf > (body - (size_t)nv * 2) / 2)
        return rd_error(error, counts, "OFF header: face count %lld but the body after %lld "
                        "vertices has at most %zu bytes", nf, nv, body - (size_t)nv * 2);
    return 0;
}

/* Room for the records the body can hold at their smallest well-formed size, so that
 * a count backed only by junk bytes reserves no more than a few times the file size. */
static int reserve(rd_mesh *m, const rd_text *t, long long nv, long long nf, swkdd_error *error)
{
    if ((size_t)nv > m->max_vertices)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT, "OFF header: %lld vertices, more than "
                               "the read limit of %zu", nv, m->max_vertices);
    if ((size_t)nf > m->max_faces)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT, "OFF header: %lld faces, more than "
                               "the read limit of %zu triangles", nf, m->max_faces);
    size_t body = (size_t)(t->end - t->p);
    size_t vertices = (size_t)nv < body / MIN_VERTEX_BYTES ? (size_t)nv : body / MIN_VERTEX_BYTES;
    size_t faces = (size_t)nf < body / MIN_FACE_BYTES ? (size_t)nf : body / MIN_FACE_BYTES;
    return rd_mesh_reserve_vertices(m, vertices, error) < 0 ||
                   rd_mesh_reserve_faces(m, faces, error) < 0
               ? -1
               : 0;
}

static int read_vertex(rd_text *t, rd_mesh *m, long long index, long long nv,
                       swkdd_error *error)
{
    double c[3];
    rd_skip_space(t, '#');
    if (t->p == t->end)
        return rd_error(error, t, "the file ends after %lld of %lld vertices", index, nv);
    for (int i = 0; i < 3; i++) {
        if (rd_at_eol(t) || *t->p == '#')
            return rd_error(error, t, "vertex %lld has %d coordinate%s (3 needed)", index, i,
                            i == 1 ? "" : "s");
        if (rd_parse_double(t, &c[i]) < 0)
            return rd_number_error(error, t, "vertex coordinate");
    }
    rd_next_line(t); /* colour, normal, texture columns */
    return rd_push_vertex(m, c[0], c[1], c[2], error);
}

static int read_index(rd_text *t, long long nv, uint32_t *out, swkdd_error *error)
{
    char shown[40];
    rd_text at = *t;
    long long index;
    int rc = rd_parse_int(t, &index);
    if (rc == -2 || (rc == 0 && (index < 0 || index >= nv)))
        return rd_error(error, &at, "face index %s out of range (file has %lld vertices)",
                        rd_token_preview(&at, shown, sizeof shown), nv);
    if (rc < 0 || (t->p < t->end && !rd_is_space(*t->p)))
        return rd_error(error, &at, "bad face index \"%s\"",
                        rd_token_preview(&at, shown, sizeof shown));
    *out = (uint32_t)index;
    return 0;
}

static int read_face(rd_text *t, rd_mesh *m, long long index, long long nf, long long nv,
                     swkdd_error *error)
{
    long long corners;
    rd_skip_space(t, '#');
    if (t->p == t->end)
        return rd_error(error, t, "the file ends after %lld of %lld faces", index, nf);
    rd_text start = *t;
    if (read_count(t, "face vertex", &corners, error) < 0)
        return -1;
    if (corners < 3)
        return rd_error(error, &start, "face %lld has %lld vert%s (at least 3 needed)", index,
                        corners, corners == 1 ? "ex" : "ices");
    uint32_t first = 0, previous = 0, v = 0;
    for (long long i = 0; i < corners; i++) {
        if (rd_at_eol(t) || *t->p == '#')
            return rd_error(error, t, "face %lld has %lld of its %lld indices", index, i,
                            corners);
        if (read_index(t, nv, &v, error) < 0)
            return -1;
        if (i == 0)
            first = v;
        else if (i >= 2 && rd_push_tri(m, first, previous, v, error) < 0)
            return -1;
        previous = v;
    }
    rd_next_line(t); /* a face colour */
    return 0;
}

static int read_body(rd_text *t, rd_mesh *m, swkdd_error *error)
{
    long long nv, nf;
    if (read_keyword(t, error) < 0)
        return -1;
    rd_skip_space(t, '#');
    rd_text counts = *t;
    if (read_count(t, "vertex", &nv, error) < 0 || read_count(t, "face", &nf, error) < 0)
        return -1;
    rd_next_line(t); /* the edge count is not used */
    if (check_counts(&counts, t, nv, nf, error) < 0 || reserve(m, t, nv, nf, error) < 0)
        return -1;
    for (long long i = 0; i < nv; i++)
        if (read_vertex(t, m, i, nv, error) < 0)
            return -1;
    for (long long i = 0; i < nf; i++)
        if (read_face(t, m, i, nf, nv, error) < 0)
            return -1;
    return 0;
}

int swkdd_read_off(const char *data, size_t size, rd_mesh *m, swkdd_error *error)
{
    rd_text t;
    rd_text_init(&t, data, size);
    int rc = read_body(&t, m, error);
    rd_text_done(&t);
    return rc;
}
