/*
 * topology.c — edge table, components, vertex fans and boundary loops.
 *
 * The edge table comes from two stable counting sorts of the half-edges (by the higher,
 * then by the lower endpoint), so it is linear in the mesh size, needs no hashing and
 * comes out in the same order on every run. The rest is union-find over vertices (for
 * components) or corners (for fans) and a fan-following walk of the boundary.
 */
#include "topology.h"

#include <stdlib.h>
#include <string.h>

void swkdd_edges_free(swkdd_edges *e)
{
    if (!e)
        return;
    free(e->edge_v);
    free(e->edge_start);
    free(e->he);
    free(e->he_edge);
    memset(e, 0, sizeof *e);
}

/* Stable counting sort of the half-edges in `in` (n of them) by key(h) < nv. */
static void sort_by_vertex(const uint32_t *in, size_t n, const uint32_t *key, size_t nv,
                           uint32_t *count, uint32_t *out)
{
    memset(count, 0, (nv + 1) * sizeof *count);
    for (size_t k = 0; k < n; k++)
        count[key[in[k]] + 1]++;
    for (size_t v = 0; v < nv; v++)
        count[v + 1] += count[v];
    for (size_t k = 0; k < n; k++)
        out[count[key[in[k]]]++] = in[k];
}

int swkdd_edges_build(const swkdd_mesh *m, swkdd_edges *e, swkdd_error *error)
{
    memset(e, 0, sizeof *e);
    size_t nh = 3 * m->nf;
    if (m->nf > UINT32_MAX / 3 || m->nv >= UINT32_MAX)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT, "mesh too large for the edge table");
    uint32_t *lo = swkdd_alloc_array(nh, sizeof *lo), *hi = swkdd_alloc_array(nh, sizeof *hi);
    uint32_t *count = swkdd_alloc_array(m->nv + 1, sizeof *count);
    uint32_t *tmp = swkdd_alloc_array(nh, sizeof *tmp);
    e->he = swkdd_alloc_array(nh, sizeof *e->he);
    e->he_edge = swkdd_alloc_array(nh, sizeof *e->he_edge);
    if (!lo || !hi || !count || !tmp || !e->he || !e->he_edge)
        goto nomem;
    size_t n = 0;
    for (uint32_t h = 0; h < nh; h++) {
        uint32_t a = swkdd_he_from(m, h), b = swkdd_he_to(m, h);
        lo[h] = a < b ? a : b;
        hi[h] = a < b ? b : a;
        e->he_edge[h] = UINT32_MAX;
        if (a != b)
            e->he[n++] = h;
    }
    sort_by_vertex(e->he, n, hi, m->nv, count, tmp);
    sort_by_vertex(tmp, n, lo, m->nv, count, e->he); /* now by (lo, hi, h) */
    size_t ne = 0;
    for (size_t k = 0; k < n; k++)
        if (k == 0 || lo[e->he[k]] != lo[e->he[k - 1]] || hi[e->he[k]] != hi[e->he[k - 1]])
            ne++;
    e->ne = ne;
    e->edge_v = swkdd_alloc_array(2 * ne + 1, sizeof *e->edge_v);
    e->edge_start = swkdd_alloc_array(ne + 1, sizeof *e->edge_start);
    if (!e->edge_v || !e->edge_start)
        goto nomem;
    size_t edge = (size_t)-1;
    for (size_t k = 0; k < n; k++) {
        uint32_t h = e->he[k];
        if (k == 0 || lo[h] != lo[e->he[k - 1]] || hi[h] != hi[e->he[k - 1]]) {
            edge++;
            e->edge_v[2 * edge] = lo[h];
            e->edge_v[2 * edge + 1] = hi[h];
            e->edge_start[edge] = (uint32_t)k;
        }
        e->he_edge[h] = (uint32_t)edge;
    }
    e->edge_start[ne] = (uint32_t)n;
    free(lo);
    free(hi);
    free(count);
    free(tmp);
    return 0;
nomem:
    free(lo);
    free(hi);
    free(count);
    free(tmp);
    swkdd_edges_free(e);
    return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the edge table");
}

static uint32_t find_root(uint32_t *parent, uint32_t x)
{
    while (parent[x] != x) {
        parent[x] = parent[parent[x]]; /* path halving */
        x = parent[x];
    }
    return x;
}

/* Joins the sets of x and y (the smaller root becomes the root); 1 if they were apart. */
static int join(uint32_t *parent, uint32_t x, uint32_t y)
{
    x = find_root(parent, x);
    y = find_root(parent, y);
    if (x == y)
        return 0;
    if (x < y)
        parent[y] = x;
    else
        parent[x] = y;
    return 1;
}

int swkdd_mesh_components(const swkdd_mesh *m, uint32_t *label, size_t *count,
                          swkdd_error *error)
{
    uint32_t *parent = swkdd_alloc_array(m->nv ? m->nv : 1, sizeof *parent);
    if (!parent)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for components");
    for (size_t v = 0; v < m->nv; v++) {
        parent[v] = (uint32_t)v;
        label[v] = UINT32_MAX;
    }
    for (size_t f = 0; f < m->nf; f++) {
        join(parent, m->tri[3 * f], m->tri[3 * f + 1]);
        join(parent, m->tri[3 * f], m->tri[3 * f + 2]);
    }
    for (size_t i = 0; i < 3 * m->nf; i++)
        label[m->tri[i]] = 0; /* referenced */
    /* With the smaller root winning, every root is its set's smallest vertex, so visiting
     * vertices in order numbers components by their smallest vertex. */
    size_t n = 0;
    for (size_t v = 0; v < m->nv; v++) {
        if (label[v] == UINT32_MAX)
            continue;
        uint32_t r = find_root(parent, (uint32_t)v);
        label[v] = r == v ? (uint32_t)n++ : label[r];
    }
    free(parent);
    *count = n;
    return 0;
}

/* Corner of vertex x in face f (0..2), or 3 if x is not a corner of f. */
static int corner_of(const swkdd_mesh *m, size_t f, uint32_t x)
{
    for (int j = 0; j < 3; j++)
        if (m->tri[3 * f + j] == x)
            return j;
    return 3;
}

int swkdd_vertex_fans(const swkdd_mesh *m, const swkdd_edges *e, uint32_t *fans,
                      swkdd_error *error)
{
    size_t nc = 3 * m->nf;
    uint32_t *parent = swkdd_alloc_array(nc ? nc : 1, sizeof *parent);
    if (!parent)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for vertex fans");
    for (size_t v = 0; v < m->nv; v++)
        fans[v] = 0;
    for (size_t c = 0; c < nc; c++) {
        parent[c] = (uint32_t)c;
        fans[m->tri[c]]++;
    }
    /* Faces around an edge are joined at both of its endpoints. A face with a repeated
     * vertex contributes two corners of that vertex; they are joined through the face. */
    for (size_t f = 0; f < m->nf; f++)
        for (int i = 0; i < 3; i++)
            for (int j = i + 1; j < 3; j++)
                if (m->tri[3 * f + i] == m->tri[3 * f + j] &&
                    join(parent, (uint32_t)(3 * f + i), (uint32_t)(3 * f + j)))
                    fans[m->tri[3 * f + i]]--;
    for (size_t edge = 0; edge < e->ne; edge++) {
        uint32_t first = e->he[e->edge_start[edge]] / 3;
        for (uint32_t k = e->edge_start[edge] + 1; k < e->edge_start[edge + 1]; k++) {
            uint32_t f = e->he[k] / 3;
            for (int end = 0; end < 2; end++) {
                uint32_t x = e->edge_v[2 * edge + end];
                uint32_t c0 = 3 * first + (uint32_t)corner_of(m, first, x);
                uint32_t c1 = 3 * f + (uint32_t)corner_of(m, f, x);
                if (join(parent, c0, c1))
                    fans[x]--;
            }
        }
    }
    free(parent);
    return 0;
}

/* The side of face f other than `side` that touches vertex x. */
static int other_side_at(const swkdd_mesh *m, uint32_t f, int side, uint32_t x)
{
    int j = corner_of(m, f, x); /* sides touching corner j: j (out) and j+2 (in) */
    return side == j ? (j + 2) % 3 : j;
}

/* Rotates around x, starting in face f across its other side at x, through edges with two
 * faces, until reaching a boundary edge; returns it, or UINT32_MAX when the fan ends at a
 * non-manifold edge (or does not end within the face count). */
static uint32_t next_boundary_edge(const swkdd_mesh *m, const swkdd_edges *e, uint32_t f,
                                   int side, uint32_t x)
{
    for (size_t steps = 0; steps <= m->nf; steps++) {
        side = other_side_at(m, f, side, x);
        uint32_t edge = e->he_edge[3 * f + (uint32_t)side];
        if (edge == UINT32_MAX)
            return UINT32_MAX;
        uint32_t nfaces = swkdd_edge_faces(e, edge);
        if (nfaces == 1)
            return edge;
        if (nfaces != 2)
            return UINT32_MAX;
        uint32_t h0 = e->he[e->edge_start[edge]], h1 = e->he[e->edge_start[edge] + 1];
        uint32_t h = h0 / 3 == f ? h1 : h0;
        if (h / 3 == f)
            return UINT32_MAX;
        f = h / 3;
        side = (int)(h % 3);
    }
    return UINT32_MAX;
}

uint32_t swkdd_border_after(const swkdd_mesh *m, const swkdd_edges *e, uint32_t edge,
                            uint32_t x)
{
    uint32_t h = e->he[e->edge_start[edge]];
    return next_boundary_edge(m, e, h / 3, (int)(h % 3), x);
}

/* Boundary edges at each vertex, as a CSR (start has nv + 1 entries). */
static int boundary_at_vertices(const swkdd_mesh *m, const swkdd_edges *e, uint32_t **start,
                                uint32_t **list)
{
    *start = swkdd_calloc_array(m->nv + 1, sizeof **start);
    size_t nb = 0;
    for (size_t edge = 0; edge < e->ne; edge++)
        nb += swkdd_edge_faces(e, edge) == 1;
    *list = swkdd_alloc_array(2 * nb + 1, sizeof **list);
    if (!*start || !*list)
        return -1;
    for (size_t edge = 0; edge < e->ne; edge++)
        if (swkdd_edge_faces(e, edge) == 1) {
            (*start)[e->edge_v[2 * edge] + 1]++;
            (*start)[e->edge_v[2 * edge + 1] + 1]++;
        }
    for (size_t v = 0; v < m->nv; v++)
        (*start)[v + 1] += (*start)[v];
    uint32_t *fill = swkdd_alloc_array(m->nv + 1, sizeof *fill);
    if (!fill)
        return -1;
    memcpy(fill, *start, (m->nv + 1) * sizeof *fill);
    for (size_t edge = 0; edge < e->ne; edge++)
        if (swkdd_edge_faces(e, edge) == 1) {
            (*list)[fill[e->edge_v[2 * edge]]++] = (uint32_t)edge;
            (*list)[fill[e->edge_v[2 * edge + 1]]++] = (uint32_t)edge;
        }
    free(fill);
    return 0;
}

/* Boundary edges at each vertex (CSR) and the marks of the walk. */
typedef struct {
    uint32_t *start, *list;
    unsigned char *seen;
} boundary_walk;

/* Follows the boundary from `edge`, leaving it at vertex x, marking the edges passed.
 * Returns 1 when it comes back to a marked edge (a closed loop), 0 at a dead end. */
static int follow_boundary(const swkdd_mesh *m, const swkdd_edges *e, boundary_walk *w,
                           uint32_t edge, uint32_t x)
{
    for (;;) {
        uint32_t h = e->he[e->edge_start[edge]];
        uint32_t next = next_boundary_edge(m, e, h / 3, (int)(h % 3), x);
        if (next != UINT32_MAX && w->seen[next])
            return 1;
        if (next == UINT32_MAX) {
            /* The fan ends at a non-manifold edge: go on with any unmarked boundary edge
             * at x (lowest number first, for determinism), else this is a dead end. */
            for (uint32_t k = w->start[x]; k < w->start[x + 1]; k++)
                if (!w->seen[w->list[k]]) {
                    next = w->list[k];
                    break;
                }
            if (next == UINT32_MAX)
                return 0;
        }
        w->seen[next] = 1;
        edge = next;
        x = e->edge_v[2 * edge] == x ? e->edge_v[2 * edge + 1] : e->edge_v[2 * edge];
    }
}

int swkdd_boundary_loops(const swkdd_mesh *m, const swkdd_edges *e, size_t *loops,
                         swkdd_error *error)
{
    boundary_walk w = {NULL, NULL, swkdd_calloc_array(e->ne + 1, 1)};
    if (!w.seen || boundary_at_vertices(m, e, &w.start, &w.list) < 0) {
        free(w.seen);
        free(w.start);
        free(w.list);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for boundary loops");
    }
    size_t n = 0;
    for (size_t e0 = 0; e0 < e->ne; e0++) {
        if (swkdd_edge_faces(e, e0) != 1 || w.seen[e0])
            continue;
        n++;
        w.seen[e0] = 1;
        uint32_t h = e->he[e->edge_start[e0]];
        /* An open chain (through non-manifold places) is walked both ways from e0. */
        if (!follow_boundary(m, e, &w, (uint32_t)e0, swkdd_he_to(m, h)))
            follow_boundary(m, e, &w, (uint32_t)e0, swkdd_he_from(m, h));
    }
    free(w.seen);
    free(w.start);
    free(w.list);
    *loops = n;
    return 0;
}

int swkdd_topology_compute(const swkdd_mesh *m, swkdd_topology *t, swkdd_error *error)
{
    memset(t, 0, sizeof *t);
    swkdd_edges e;
    if (swkdd_edges_build(m, &e, error) < 0)
        return -1;
    uint32_t *work = swkdd_alloc_array(m->nv ? m->nv : 1, sizeof *work);
    int rc = -1;
    if (!work) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for topology");
        goto out;
    }
    t->edges = e.ne;
    t->faces = m->nf;
    for (size_t edge = 0; edge < e.ne; edge++) {
        uint32_t k = swkdd_edge_faces(&e, edge);
        t->boundary_edges += k == 1;
        t->nonmanifold_edges += k > 2;
        if (k == 1) {
            const double *a = m->xyz + 3 * (size_t)e.edge_v[2 * edge];
            const double *b = m->xyz + 3 * (size_t)e.edge_v[2 * edge + 1];
            t->boundary_length += swkdd_dist3(a, b);
        }
    }
    if (swkdd_boundary_loops(m, &e, &t->boundary_loops, error) < 0 ||
        swkdd_vertex_fans(m, &e, work, error) < 0)
        goto out;
    for (size_t v = 0; v < m->nv; v++) {
        t->vertices += work[v] > 0;
        t->nonmanifold_vertices += work[v] > 1;
    }
    if (swkdd_mesh_components(m, work, &t->components, error) < 0)
        goto out;
    t->euler = (long)t->vertices - (long)t->edges + (long)t->faces;
    rc = 0;
out:
    free(work);
    swkdd_edges_free(&e);
    return rc;
}
