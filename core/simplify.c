/*
 * simplify.c — swkdd_mesh_simplify: quadric error edge collapse (Garland & Heckbert 1997).
 *
 * CT skulls arrive with 0.5–2 million vertices; the spectral step wants tens of
 * thousands, and the accuracy benchmark wants decimations that keep the shape. The error
 * of collapsing an edge is that of the summed quadrics of its ends at the best position
 * (the 3x3 solve, or the best point of the edge when that is ill-conditioned). Face
 * planes are weighted by area; boundary edges add a heavy plane through the edge
 * perpendicular to its face, so open holes keep their shape, as the paper asks.
 * Non-manifold edges and vertices are left alone (their vertices are frozen).
 *
 * This file owns the set-up (connectivity, quadrics), the collapse itself and the final
 * compaction. Which edge goes next is decided by simplify_greedy.c (cheapest first, a
 * heap with version counters) and, on large meshes far above the target, first by
 * simplify_mc.c (multiple choice, no queue). simplify_check.c refuses collapses that
 * would break the surface. Every choice is deterministic.
 *
 * Every vertex keeps a singly linked list of its corners, so merging two vertices is a
 * splice; faces are only marked dead until the end.
 */
#include "simplify_internal.h"
#include "topology.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NONE SIMPLIFY_NONE
/* Above MC_MIN_FACES faces and MC_FACTOR times the target, collapses are chosen by
 * multiple choice (simplify_mc.c) instead of the exact greedy order. */
#define MC_MIN_FACES 250000
#define MC_FACTOR 4
/* Weight of the boundary planes, times the edge length squared (so it scales with the
 * area weights of the face planes). */
#define BOUNDARY_WEIGHT 1000.0
/* How many faces ahead init_quadrics asks for the quadrics it will add to. */
#define FACE_AHEAD 8

static double dot3(const double *x, const double *y)
{
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

static double dist2(const double *x, const double *y)
{
    double d[3] = {x[0] - y[0], x[1] - y[1], x[2] - y[2]};
    return dot3(d, d);
}

static void cross3(const double *u, const double *v, double *n)
{
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

/* Unnormalised normal of face f. */
static void face_normal(const swkdd_simplifier *s, const uint32_t *t, double n[3])
{
    const double *a = simplify_pos(s, t[0]), *b = simplify_pos(s, t[1]);
    const double *c = simplify_pos(s, t[2]);
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    cross3(u, v, n);
}

/* Plane quadrics of the faces (area weighted) and of the boundary edges. */
static void init_quadrics(swkdd_simplifier *s, const swkdd_edges *e)
{
    const swkdd_mesh *m = s->m;
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        if (f + FACE_AHEAD < m->nf) /* the quadrics a later face adds to */
            for (int j = 0; j < 3; j++)
                __builtin_prefetch(&s->q[t[3 * FACE_AHEAD + j]], 1);
        double n[3];
        face_normal(s, t, n);
        double len = sqrt(dot3(n, n));
        if (!(len > 0.0))
            continue;
        double u[3] = {n[0] / len, n[1] / len, n[2] / len};
        swkdd_quadric fq = {{0}};
        quadric_add_plane(&fq, u, -dot3(u, simplify_pos(s, t[0])), 0.5 * len);
        for (int j = 0; j < 3; j++)
            quadric_accumulate(&s->q[t[j]], &fq);
    }
    for (size_t edge = 0; edge < e->ne; edge++) {
        if (swkdd_edge_faces(e, edge) != 1)
            continue;
        uint32_t h = e->he[e->edge_start[edge]];
        uint32_t from = swkdd_he_from(m, h), to = swkdd_he_to(m, h);
        const double *p = simplify_pos(s, from), *r = simplify_pos(s, to);
        double n[3], d[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]}, c[3];
        face_normal(s, m->tri + (h - h % 3), n);
        cross3(d, n, c); /* in the face's plane, across the edge */
        double len = sqrt(dot3(c, c));
        if (!(len > 0.0))
            continue;
        for (int k = 0; k < 3; k++)
            c[k] /= len;
        swkdd_quadric bq = {{0}};
        quadric_add_plane(&bq, c, -dot3(c, p), BOUNDARY_WEIGHT * dot3(d, d));
        quadric_accumulate(&s->q[from], &bq);
        quadric_accumulate(&s->q[to], &bq);
    }
}

void swkdd_simplify_evaluate(const swkdd_simplifier *s, uint32_t a, uint32_t b,
                             swkdd_collapse *c, double p[3])
{
    if (a > b) { /* the same edge must give bit-identical costs from either end */
        uint32_t t = a;
        a = b;
        b = t;
    }
    swkdd_quadric q;
    quadric_sum(&q, &s->q[a], &s->q[b]);
    const double *pa = simplify_pos(s, a), *pb = simplify_pos(s, b);
    c->a = a;
    c->b = b;
    c->va = (uint16_t)s->version[c->a];
    c->vb = (uint16_t)s->version[c->b];
    double x[3], mid[3] = {(pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, (pa[2] + pb[2]) / 2};
    double error;
    /* The free optimum is trusted only near the edge; otherwise the best point on it. */
    if (quadric_optimum(&q, x) && dist2(x, mid) <= dist2(pa, pb)) {
        error = quadric_error(&q, x);
        memcpy(p, x, sizeof x);
    } else {
        error = quadric_segment_optimum(&q, pa, pb, p);
    }
    double cost = s->cost_scale * error;
    c->cost = cost > 0.0 ? (float)cost : 0.0f; /* < 0 is rounding; NaN needs NaN input */
}

/* Unlinks the corners of dead faces from v's list; returns how many faces are left. */
static size_t prune(swkdd_simplifier *s, uint32_t v)
{
    uint32_t *link = &s->head[v];
    size_t n = 0;
    while (*link != NONE) {
        if (s->dead[*link / 3]) {
            *link = s->next[*link];
        } else {
            link = &s->next[*link];
            n++;
        }
    }
    return n;
}

void swkdd_simplify_merge(swkdd_simplifier *s, uint32_t a, uint32_t b, const double p[3],
                          const uint32_t opp[2])
{
    uint32_t tail = NONE;
    for (int k = 0; k < 2; k++) /* pruned below */
        if (opp[k] != NONE)
            __builtin_prefetch(&s->head[opp[k]]);
    FOR_CORNERS(s, b, k) {
        tail = k;
        uint32_t f = k / 3;
        if (s->dead[f])
            continue;
        if (simplify_face_has(s, f, a)) {
            s->dead[f] = 1;
            s->faces_alive--;
        } else {
            s->m->tri[k] = a;
        }
    }
    if (tail != NONE) { /* splice b's corners in front of a's */
        s->next[tail] = s->head[a];
        s->head[a] = s->head[b];
        s->head[b] = NONE;
    }
    if (prune(s, a) > SIMPLIFY_MAX_VALENCE)
        s->flag[a] |= SIMPLIFY_FROZEN;
    for (int k = 0; k < 2; k++) /* frozen lists are never walked: a hub's stays as is */
        if (opp[k] != NONE && !(s->flag[opp[k]] & SIMPLIFY_FROZEN))
            prune(s, opp[k]);
    quadric_accumulate(&s->q[a], &s->q[b]);
    memcpy(s->m->xyz + 3 * (size_t)a, p, 3 * sizeof *p);
    s->flag[a] |= s->flag[b] & SIMPLIFY_BOUNDARY;
    s->flag[b] &= (unsigned char)~SIMPLIFY_ALIVE;
    s->best[b].a = NONE;
    s->version[a]++;
    s->version[b]++;
    s->vertices_alive--;
}

static void simplifier_free(swkdd_simplifier *s)
{
    free(s->q);
    free(s->head);
    free(s->next);
    free(s->version);
    free(s->mark);
    free(s->flag);
    free(s->dead);
    free(s->best);
    free(s->ring.v);
    free(s->around.v);
    free(s->pool);
    collapse_heap_free(&s->heap);
}

/* Vertex flags from the edge table and the fans; face flags and the corner lists. */
static void init_connectivity(swkdd_simplifier *s, const swkdd_edges *e, const uint32_t *fans)
{
    swkdd_mesh *m = s->m;
    for (size_t v = 0; v < m->nv; v++) {
        s->head[v] = NONE;
        s->best[v].a = NONE;
        s->flag[v] = fans[v] ? SIMPLIFY_ALIVE : 0;
        s->flag[v] |= fans[v] > 1 ? SIMPLIFY_FROZEN : 0;
        s->vertices_alive += fans[v] > 0;
    }
    for (size_t c = 3 * m->nf; c-- > 0;) {
        s->next[c] = s->head[m->tri[c]];
        s->head[m->tri[c]] = (uint32_t)c;
        if (++s->version[m->tri[c]] > SIMPLIFY_MAX_VALENCE) /* versions count faces here */
            s->flag[m->tri[c]] |= SIMPLIFY_FROZEN;
    }
    memset(s->version, 0, m->nv * sizeof *s->version);
    for (size_t f = 0; f < m->nf; f++) { /* a repeated vertex: the face is not a triangle */
        const uint32_t *t = m->tri + 3 * f;
        s->dead[f] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
        s->faces_alive += !s->dead[f];
    }
    for (size_t edge = 0; edge < e->ne; edge++) {
        uint32_t k = swkdd_edge_faces(e, edge), *ends = e->edge_v + 2 * edge;
        for (int j = 0; j < 2; j++)
            s->flag[ends[j]] |= k == 1 ? SIMPLIFY_BOUNDARY : k > 2 ? SIMPLIFY_FROZEN : 0;
    }
}

static int simplifier_init(swkdd_simplifier *s, swkdd_mesh *m, swkdd_error *error)
{
    memset(s, 0, sizeof *s);
    s->m = m;
    size_t nv = m->nv ? m->nv : 1;
    swkdd_edges e;
    if (swkdd_edges_build(m, &e, error) < 0)
        return -1;
    s->q = swkdd_calloc_array(nv, sizeof *s->q);
    s->head = swkdd_alloc_array(nv, sizeof *s->head);
    s->next = swkdd_alloc_array(3 * m->nf + 1, sizeof *s->next);
    s->version = swkdd_calloc_array(nv, sizeof *s->version);
    s->mark = swkdd_calloc_array(nv, sizeof *s->mark);
    s->flag = swkdd_calloc_array(nv, 1);
    s->dead = swkdd_calloc_array(m->nf + 1, 1);
    s->best = swkdd_alloc_array(nv, sizeof *s->best);
    uint32_t *fans = s->mark; /* borrowed until the queue is built */
    if (!s->q || !s->head || !s->next || !s->version || !s->mark || !s->flag || !s->dead ||
        !s->best || swkdd_vertex_fans(m, &e, fans, error) < 0) {
        swkdd_edges_free(&e);
        simplifier_free(s);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for simplification");
    }
    init_connectivity(s, &e, fans);
    memset(s->mark, 0, nv * sizeof *s->mark);
    double mean_area = s->faces_alive ? swkdd_mesh_area(m, NULL) / (double)s->faces_alive : 0;
    s->cost_scale = mean_area > 0.0 ? 1.0 / (mean_area * mean_area) : 1.0;
    init_quadrics(s, &e);
    swkdd_edges_free(&e);
    return 0;
}

void swkdd_simplify_compact(swkdd_simplifier *s)
{
    swkdd_mesh *m = s->m;
    uint32_t *remap = s->mark; /* free between collapses */
    for (size_t v = 0; v < m->nv; v++)
        remap[v] = NONE;
    size_t nf = 0;
    for (size_t f = 0; f < m->nf; f++) {
        if (s->dead[f])
            continue;
        memmove(m->tri + 3 * nf, m->tri + 3 * f, 3 * sizeof *m->tri);
        for (int j = 0; j < 3; j++)
            remap[m->tri[3 * nf + (size_t)j]] = 0;
        nf++;
    }
    size_t nv = 0;
    for (size_t v = 0; v < m->nv; v++)
        if (remap[v] != NONE) { /* nv <= v: moving down in order is safe */
            remap[v] = (uint32_t)nv;
            memmove(m->xyz + 3 * nv, m->xyz + 3 * v, 3 * sizeof *m->xyz);
            s->q[nv] = s->q[v];
            s->flag[nv] = s->flag[v];
            nv++;
        }
    for (size_t i = 0; i < 3 * nf; i++)
        m->tri[i] = remap[m->tri[i]];
    m->nv = nv;
    m->nf = nf;
    for (size_t v = 0; v < nv; v++) {
        s->head[v] = NONE;
        s->version[v] = 0;
        s->mark[v] = 0;
        s->best[v].a = NONE;
    }
    for (size_t c = 3 * nf; c-- > 0;) {
        s->next[c] = s->head[m->tri[c]];
        s->head[m->tri[c]] = (uint32_t)c;
    }
    memset(s->dead, 0, nf);
    s->stamp = 0;
    s->faces_alive = nf;
    s->vertices_alive = nv;
}

/* The final compaction, then the arrays shrink to fit (if realloc fails, the old
 * larger blocks are still valid). */
static void compact_mesh(swkdd_simplifier *s)
{
    swkdd_simplify_compact(s);
    swkdd_mesh *m = s->m;
    double *x = realloc(m->xyz, (3 * m->nv + 1) * sizeof *x);
    uint32_t *t = realloc(m->tri, (3 * m->nf + 1) * sizeof *t);
    if (x)
        m->xyz = x;
    if (t)
        m->tri = t;
}

static int check_input(const swkdd_mesh *m, swkdd_error *error)
{
    if (!m)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "no mesh to simplify");
    for (size_t i = 0; i < 3 * m->nf; i++) {
        const double *p = m->xyz + 3 * (size_t)m->tri[i];
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
            return swkdd_error_set(error, SWKDD_ERR_MESH,
                                   "vertex %u has a non-finite coordinate: clean the mesh "
                                   "before simplifying",
                                   m->tri[i]);
    }
    return 0;
}

/* Collapses until at most target_faces faces or target_vertices vertices remain, or no
 * allowed collapse is left. */
static int simplify(swkdd_mesh *m, size_t target_faces, size_t target_vertices,
                    swkdd_error *error)
{
    if (check_input(m, error) < 0)
        return -1;
    swkdd_simplifier s;
    if (simplifier_init(&s, m, error) < 0)
        return -1;
    /* Large meshes first go most of the way by multiple choice, cheaply; the exact
     * greedy order takes over for the last steps, where the shape is decided. */
    size_t mc_faces = MC_FACTOR * target_faces, mc_vertices = MC_FACTOR * target_vertices;
    if (mc_faces < MC_MIN_FACES)
        mc_faces = MC_MIN_FACES;
    if (mc_vertices < MC_MIN_FACES / 2)
        mc_vertices = MC_MIN_FACES / 2;
    size_t before = s.faces_alive;
    int rc = swkdd_simplify_multiple_choice(&s, mc_faces, mc_vertices);
    if (rc == 0 && s.faces_alive < before)
        swkdd_simplify_compact(&s); /* dense arrays again for the greedy phase */
    if (rc == 0)
        rc = swkdd_simplify_greedy(&s, target_faces, target_vertices);
    if (rc < 0)
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for simplification");
    /* Even after a failure the mesh is valid: every applied collapse was complete. */
    compact_mesh(&s);
    simplifier_free(&s);
    return rc;
}

int swkdd_mesh_simplify(swkdd_mesh *mesh, size_t target_faces, swkdd_error *error)
{
    if (mesh && mesh->nf <= target_faces)
        return 0;
    return simplify(mesh, target_faces, 0, error);
}

int swkdd_mesh_simplify_to_vertices(swkdd_mesh *mesh, size_t max_vertices, swkdd_error *error)
{
    if (mesh && mesh->nv <= max_vertices)
        return 0;
    return simplify(mesh, 0, max_vertices, error);
}
