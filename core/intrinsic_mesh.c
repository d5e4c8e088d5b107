/*
 * intrinsic_mesh.c — the tufted cover of a triangle mesh and intrinsic Delaunay flipping
 * on it (Sharp & Crane 2020, "A Laplacian for Nonmanifold Triangle Meshes"; flips as in
 * Fisher et al. 2006 / Bobenko & Springborn 2007).
 *
 * Why a cover: edge flips need every edge to have exactly two sides. Doubling each face
 * (one copy per orientation) and gluing the 2j face-sides around an edge with j faces in a
 * cycle gives a closed, edge-manifold complex whatever the input (boundaries, non-manifold
 * edges, inconsistent orientation). Its cotan Laplacian before any flip is exactly twice
 * the mesh's; flipping to intrinsic Delaunay then removes negative weights without moving
 * a vertex, so the surface's metric, and its spectrum in the limit, are unchanged.
 *
 * Only lengths are tracked (no signposts): the Laplacian needs nothing else.
 */
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void swkdd_cover_free(swkdd_cover *c)
{
    if (!c)
        return;
    free(c->vert);
    free(c->twin);
    free(c->edge);
    free(c->edge_slot);
    free(c->len);
    memset(c, 0, sizeof *c);
}

/* One side of a mesh edge: used face u, corner c (its side runs v_c -> v_c+1). */
typedef struct {
    uint32_t lo, hi;
    int face, corner;
} side;

static int side_cmp(const void *pa, const void *pb)
{
    const side *a = pa, *b = pb;
    if (a->hi != b->hi)
        return a->hi < b->hi ? -1 : 1;
    return a->face < b->face ? -1 : a->face > b->face;
}

static void sort_bucket(side *s, size_t len)
{
    if (len > 16) {
        qsort(s, len, sizeof *s, side_cmp);
        return;
    }
    for (size_t a = 1; a < len; a++) { /* buckets are a vertex's edges: usually ~6 */
        side x = s[a];
        size_t b = a;
        while (b > 0 && side_cmp(&s[b - 1], &x) > 0) {
            s[b] = s[b - 1];
            b--;
        }
        s[b] = x;
    }
}

/* Sorts the sides by (lo, hi, face): a counting sort on lo, then each vertex's short
 * bucket by (hi, face). Deterministic, O(sides) for bounded valence. */
static side *sort_sides(const side *in, size_t count, size_t nv)
{
    side *out = swkdd_alloc_array(count, sizeof *out);
    size_t *start = swkdd_calloc_array(nv + 1, sizeof *start);
    if (!out || !start) {
        free(out);
        free(start);
        return NULL;
    }
    for (size_t s = 0; s < count; s++)
        start[in[s].lo + 1]++;
    for (size_t v = 0; v < nv; v++)
        start[v + 1] += start[v];
    for (size_t s = 0; s < count; s++)
        out[start[in[s].lo]++] = in[s];
    size_t begin = 0;
    for (size_t v = 0; v < nv; v++) { /* start[v] is now the end of bucket v */
        sort_bucket(out + begin, start[v] - begin);
        begin = start[v];
    }
    free(start);
    return out;
}

static double distance3(const double *p, const double *q)
{
    double d0 = p[0] - q[0], d1 = p[1] - q[1], d2 = p[2] - q[2];
    return sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

static int cover_alloc(swkdd_cover *c, int used, int sheets)
{
    memset(c, 0, sizeof *c);
    c->sheets = sheets;
    c->faces = sheets * used;
    c->edges = 3 * used * sheets / 2;
    size_t slots = 3 * (size_t)c->faces;
    c->vert = swkdd_alloc_array(slots, sizeof *c->vert);
    c->twin = swkdd_alloc_array(slots, sizeof *c->twin);
    c->edge = swkdd_alloc_array(slots, sizeof *c->edge);
    c->edge_slot = swkdd_alloc_array((size_t)c->edges, sizeof *c->edge_slot);
    c->len = swkdd_alloc_array((size_t)c->edges, sizeof *c->len);
    return c->vert && c->twin && c->edge && c->edge_slot && c->len ? 0 : -1;
}

static void glue(swkdd_cover *c, int s, int t, int e, double len)
{
    c->twin[s] = t;
    c->twin[t] = s;
    c->edge[s] = c->edge[t] = e;
    c->edge_slot[e] = s;
    c->len[e] = len;
}

/* Slot of used face u's side at corner k running from v_k to v_k+1 (+ sheet) or back
 * (- sheet, which exists only with two sheets: faces 2u as given, 2u+1 reversed as
 * v0 v2 v1, where the reverse of + slot k is slot 2 - k). */
static int plus_slot(const swkdd_cover *c, const side *s)
{
    return c->sheets == 1 ? 3 * s->face + s->corner : 6 * s->face + s->corner;
}

static int minus_slot(const side *s) { return 6 * s->face + 3 + (2 - s->corner); }

/* Glues the j sides of one mesh edge, sides[0..j), as a cycle: the lo -> hi side of face
 * a to the hi -> lo side of face a+1. With one sheet (closed oriented manifold) the two
 * + sides are glued directly. */
static void glue_edge(swkdd_cover *c, const side *sides, int j, int *next_edge,
                      const double *xyz)
{
    double len = distance3(xyz + 3 * (size_t)sides[0].lo, xyz + 3 * (size_t)sides[0].hi);
    if (c->sheets == 1) {
        glue(c, plus_slot(c, &sides[0]), plus_slot(c, &sides[1]), (*next_edge)++, len);
        return;
    }
    for (int a = 0; a < j; a++) {
        const side *p = &sides[a], *q = &sides[(a + 1) % j];
        int p_plus = plus_slot(c, p), q_plus = plus_slot(c, q);
        int p_up = c->vert[p_plus] == p->lo ? p_plus : minus_slot(p);   /* runs lo -> hi */
        int q_down = c->vert[q_plus] == q->lo ? minus_slot(q) : q_plus; /* runs hi -> lo */
        glue(c, p_up, q_down, (*next_edge)++, len);
    }
}

/* 1 if every edge has exactly two faces that cross it in opposite directions: then the
 * cover is two disjoint mirror copies that flip identically, and one sheet suffices. */
static int closed_oriented_manifold(const side *sides, size_t count, const uint32_t *tri,
                                    const int *face_of)
{
    if (count % 2)
        return 0;
    for (size_t s = 0; s < count; s += 2) {
        const side *p = &sides[s], *q = &sides[s + 1];
        if (q->lo != p->lo || q->hi != p->hi ||
            (s + 2 < count && sides[s + 2].lo == p->lo && sides[s + 2].hi == p->hi))
            return 0;
        int p_up = tri[3 * (size_t)face_of[p->face] + p->corner] == p->lo;
        int q_up = tri[3 * (size_t)face_of[q->face] + q->corner] == q->lo;
        if (p_up == q_up)
            return 0;
    }
    return 1;
}

/* The sides of the used faces (no repeated vertex); face_of maps used -> mesh face. */
static side *collect_sides(const swkdd_mesh *mesh, size_t used, int *face_of)
{
    side *raw = swkdd_alloc_array(3 * used, sizeof *raw);
    if (!raw)
        return NULL;
    int u = 0;
    for (size_t f = 0; f < mesh->nf; f++) {
        const uint32_t *t = mesh->tri + 3 * f;
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
            continue;
        face_of[u] = (int)f;
        for (int k = 0; k < 3; k++) {
            uint32_t a = t[k], b = t[(k + 1) % 3];
            raw[3 * (size_t)u + k] = (side){a < b ? a : b, a < b ? b : a, u, k};
        }
        u++;
    }
    side *sorted = sort_sides(raw, 3 * used, mesh->nv);
    free(raw);
    return sorted;
}

static void fill_vertices(swkdd_cover *c, const swkdd_mesh *mesh, const int *face_of, int used)
{
    for (int u = 0; u < used; u++) {
        const uint32_t *t = mesh->tri + 3 * (size_t)face_of[u];
        uint32_t *plus = c->vert + 3 * (size_t)c->sheets * u;
        plus[0] = t[0], plus[1] = t[1], plus[2] = t[2];
        if (c->sheets == 2) {
            uint32_t *minus = plus + 3;
            minus[0] = t[0], minus[1] = t[2], minus[2] = t[1];
        }
    }
}

int swkdd_cover_build(const swkdd_mesh *mesh, swkdd_cover *c, size_t *faces_skipped,
                      swkdd_error *error)
{
    memset(c, 0, sizeof *c);
    size_t used = 0;
    for (size_t f = 0; f < mesh->nf; f++) {
        const uint32_t *t = mesh->tri + 3 * f;
        used += t[0] != t[1] && t[1] != t[2] && t[2] != t[0];
    }
    if (faces_skipped)
        *faces_skipped = mesh->nf - used;
    if (used == 0)
        return swkdd_error_set(error, SWKDD_ERR_MESH, "no triangle has three distinct vertices");
    int *face_of = swkdd_alloc_array(used, sizeof *face_of);
    side *sides = face_of ? collect_sides(mesh, used, face_of) : NULL;
    int sheets = sides && closed_oriented_manifold(sides, 3 * used, mesh->tri, face_of) ? 1 : 2;
    if (!sides || cover_alloc(c, (int)used, sheets) < 0) {
        free(face_of);
        free(sides);
        swkdd_cover_free(c);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the tufted cover");
    }
    fill_vertices(c, mesh, face_of, (int)used);
    int next_edge = 0;
    for (size_t s = 0; s < 3 * used;) {
        size_t e = s + 1;
        while (e < 3 * used && sides[e].lo == sides[s].lo && sides[e].hi == sides[s].hi)
            e++;
        glue_edge(c, sides + s, (int)(e - s), &next_edge, mesh->xyz);
        s = e;
    }
    free(face_of);
    free(sides);
    return 0;
}

static int next_slot(int s) { return s - s % 3 + (s % 3 + 1) % 3; }

/* Cotangent of the corner opposite slot s in its face (the corner at the tail of
 * next(next(s))), from the face's three lengths. */
static double opposite_cot(const swkdd_cover *c, int s)
{
    int s1 = next_slot(s), s2 = next_slot(s1);
    double cot[3];
    swkdd_triangle_cots(c->len[c->edge[s]], c->len[c->edge[s1]], c->len[c->edge[s2]], cot);
    return cot[0];
}

double swkdd_cover_edge_weight(const swkdd_cover *c, int e)
{
    int s = c->edge_slot[e];
    return opposite_cot(c, s) + opposite_cot(c, c->twin[s]);
}

/* Length of the other diagonal k-l of the quad (i, l, j, k) made of the faces on both
 * sides of edge ij, from a planar layout with i at the origin and j on the +x axis; -1 if
 * the quad is not strictly convex (k-l would leave it: the flip is not allowed). With
 * exact cotangents a negative weight implies convexity, but clamped needles need not. */
static double flipped_length(double lij, double ljk, double lki, double lil, double llj)
{
    double cot[3];
    double area_a = swkdd_triangle_cots(lij, ljk, lki, cot);
    double area_b = swkdd_triangle_cots(lij, lil, llj, cot);
    double xk = (lij * lij + lki * lki - ljk * ljk) / (2.0 * lij), yk = 2.0 * area_a / lij;
    double xl = (lij * lij + lil * lil - llj * llj) / (2.0 * lij), yl = -2.0 * area_b / lij;
    if (!(yk - yl > 0.0))
        return -1.0;
    double cross = xk + (xl - xk) * yk / (yk - yl); /* where k-l meets the line of ij */
    if (!(cross > 0.0 && cross < lij))
        return -1.0;
    return hypot(xk - xl, yk - yl);
}

/* Flips edge e (faces A = i j k and B = j i l) to k-l, rewiring the six slots in place:
 * A becomes l k i, B becomes k l j. Returns 0, or -1 if e cannot be flipped. */
static int flip_edge(swkdd_cover *c, int e)
{
    int h = c->edge_slot[e], t = c->twin[h];
    if (h / 3 == t / 3)
        return -1; /* both sides in one face: no quad to flip in */
    int hn = next_slot(h), hnn = next_slot(hn), tn = next_slot(t), tnn = next_slot(tn);
    double lij = c->len[e];
    if (!(lij > 0.0))
        return -1;
    uint32_t i = c->vert[h], k = c->vert[hnn], l = c->vert[tnn];
    double ljk = c->len[c->edge[hn]], lki = c->len[c->edge[hnn]];
    double lil = c->len[c->edge[tn]], llj = c->len[c->edge[tnn]];
    double lkl = flipped_length(lij, ljk, lki, lil, llj);
    if (lkl < 0.0)
        return -1;
    int old[4] = {hn, hnn, tn, tnn}, moved[4] = {tnn, hn, hnn, tn}; /* old[a] -> moved[a] */
    int twin_old[4], edge_old[4];
    for (int a = 0; a < 4; a++) {
        twin_old[a] = c->twin[old[a]];
        edge_old[a] = c->edge[old[a]];
    }
    uint32_t tails[4] = {c->vert[hn], k, i, l}; /* j, k, i, l: tails of the moved sides */
    for (int a = 0; a < 4; a++) {
        int s = moved[a], x = twin_old[a];
        for (int b = 0; b < 4; b++)
            if (x == old[b]) {
                x = moved[b];
                break;
            }
        c->vert[s] = tails[a];
        c->edge[s] = edge_old[a];
        c->twin[s] = x;
        c->twin[x] = s;
        c->edge_slot[edge_old[a]] = s;
    }
    c->vert[h] = l;
    c->vert[t] = k;
    c->len[e] = lkl;
    return 0;
}

long swkdd_cover_delaunay(swkdd_cover *c, long max_flips, swkdd_error *error)
{
    int ne = c->edges;
    int *queue = swkdd_alloc_array((size_t)ne, sizeof *queue);
    unsigned char *queued = swkdd_alloc_array((size_t)ne, 1);
    if (!queue || !queued) {
        free(queue);
        free(queued);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for edge flips");
    }
    /* FIFO ring over edge ids: each edge at most once, so ne slots suffice. */
    for (int e = 0; e < ne; e++) {
        queue[e] = e;
        queued[e] = 1;
    }
    size_t head = 0, size = (size_t)ne;
    long flips = 0;
    while (size > 0 && flips < max_flips) {
        int e = queue[head];
        head = (head + 1) % (size_t)ne;
        size--;
        queued[e] = 0;
        if (swkdd_cover_edge_weight(c, e) >= -SWKDD_FLIP_TOL || flip_edge(c, e) < 0)
            continue;
        flips++;
        int h = c->edge_slot[e], t = c->twin[h];
        int around[4] = {next_slot(h), next_slot(next_slot(h)), next_slot(t),
                         next_slot(next_slot(t))};
        for (int a = 0; a < 4; a++) {
            int f = c->edge[around[a]];
            if (!queued[f]) {
                queued[f] = 1;
                queue[(head + size) % (size_t)ne] = f;
                size++;
            }
        }
    }
    free(queue);
    free(queued);
    return flips;
}
