/*
 * cap_fill.c — the shape of the caps: each cap holes.c made is bent into the thin-plate
 * fill of its hole (params.holes = capped, descriptor format 6; docs/method.md "Capped
 * holes").
 *
 * Why: holes.c closes a loop with a cone onto the loop's centroid, flat where the loop is
 * planar. A skull with a quarter cut away behind a plane is then closed by a flat lid
 * across the cut, a shape the whole skull is not: the surface at the cut runs on past it
 * and curves round. The fill that continues it is the one that bends least: with the
 * loop's vertices and the rest of the mesh held, the cap's vertices x_c minimise
 *
 *     E = sum over the cap's vertices and the loop's of |x_i - mean of i's neighbours|^2,
 *
 * the discrete thin-plate (biharmonic) energy with the umbrella operator (Liepa 2003,
 * "Filling holes in meshes", SGP; Botsch et al., "Polygon Mesh Processing", 2010, 6.4).
 * Its terms at the loop involve the mesh's vertices next to it, so the fill leaves the
 * border with the surface's own slope (a harmonic fill, the cap's terms alone, would stay
 * flat across a planar cut). On the benchmark the default ranking found 19 of 32
 * fragments with the cones, 22 with the fill, 24 with the fill and the pinched loops that
 * holes.c now caps too (docs/benchmarks.md, format 6).
 *
 * Why uniform weights: the energy also places the cap's vertices along the surface, and
 * with the umbrella they stay evenly spread as holes.c laid them out; cotangent weights
 * leave the tangential placement free (a singular system on a flat cap). Nothing here
 * depends on the mesh's scale: E is quadratic in x, so a scaled mesh gets the scaled fill.
 *
 * How: E = |A_c x_c + A_f x_f|^2 over the rows (the cap's and the loop's vertices), A the
 * umbrella operator split into the cap's columns c and the fixed ones f. Its minimum
 * solves A_c' A_c x_c = -A_c' A_f x_f, for the three coordinates at once. A_c' A_c is
 * positive definite (every cap touches its loop, so A_c has full column rank); CHOLMOD
 * factorises it given B = A_c' (its unsymmetric mode factorises B B'). Exact to rounding,
 * no iteration to converge: 5-15 ms on the bench's pieced and holed skulls, about 60 ms for
 * the 6,560 cap vertices of a quarter cut from the 50k skull (docs/benchmarks.md).
 *
 * Units: the mesh's own. Checked against (tests/test_holes.c): the sphere a cap was cut
 * from (the fill bulges towards it, its apex at 0.815 for a quarter cut away where the
 * cone's is at 0.5 and the pole at 1, and stays inside it to 1e-3); a scaled and shifted
 * copy (the scaled and shifted fill, to 1e-9 of the coordinates); a flat square (its cap
 * stays in the plane exactly).
 */
#include "topology.h"

#include <cholmod.h>
#include <stdlib.h>

/* Each vertex's distinct neighbours, ascending: v's are nb[start[v] .. start[v + 1]). */
typedef struct {
    size_t *start;
    uint32_t *nb;
} neighbours;

static void neighbours_free(neighbours *a)
{
    free(a->start);
    free(a->nb);
}

/* Every vertex's neighbours, from the edge table (topology.h): the edges are distinct and
 * numbered in (lo, hi) order, so each vertex's list comes out ascending. */
static int neighbours_build(const swkdd_mesh *m, neighbours *a)
{
    swkdd_edges e;
    if (swkdd_edges_build(m, &e, NULL) < 0)
        return -1;
    a->start = swkdd_calloc_array(m->nv + 2, sizeof *a->start);
    a->nb = swkdd_alloc_array(2 * e.ne + 1, sizeof *a->nb);
    if (a->start && a->nb) {
        for (size_t edge = 0; edge < e.ne; edge++)
            a->start[e.edge_v[2 * edge] + 2]++, a->start[e.edge_v[2 * edge + 1] + 2]++;
        for (size_t v = 0; v < m->nv; v++)
            a->start[v + 2] += a->start[v + 1];
        for (size_t edge = 0; edge < e.ne; edge++) { /* start[v + 1]: v's next free slot */
            uint32_t lo = e.edge_v[2 * edge], hi = e.edge_v[2 * edge + 1];
            a->nb[a->start[lo + 1]++] = hi;
            a->nb[a->start[hi + 1]++] = lo;
        }
    }
    swkdd_edges_free(&e);
    return a->start && a->nb ? 0 : -1;
}

/* A' (nv x nv, column v = row v of the umbrella operator A: 1 at v, -1/deg(v) at each
 * neighbour), sorted. */
static cholmod_sparse *umbrella_transposed(const swkdd_mesh *m, const neighbours *a,
                                           cholmod_common *c)
{
    size_t nnz = m->nv + a->start[m->nv];
    cholmod_sparse *At = cholmod_allocate_sparse(m->nv, m->nv, nnz, 1, 1, 0, CHOLMOD_REAL, c);
    if (!At)
        return NULL;
    int *p = At->p, *ix = At->i;
    double *x = At->x;
    size_t at = 0;
    for (size_t v = 0; v < m->nv; v++) {
        size_t deg = a->start[v + 1] - a->start[v];
        double w = deg ? 1.0 / (double)deg : 0.0;
        int self_done = 0;
        p[v] = (int)at;
        for (size_t j = a->start[v]; j < a->start[v + 1]; j++) {
            uint32_t u = a->nb[j]; /* ascending: v itself goes in before the first above it */
            if (!self_done && u > v)
                ix[at] = (int)v, x[at++] = 1.0, self_done = 1;
            ix[at] = (int)u, x[at++] = -w;
        }
        if (!self_done)
            ix[at] = (int)v, x[at++] = 1.0;
    }
    p[m->nv] = (int)at;
    return At;
}

/* Minimises |A x|^2 over the cap's coordinates: with B = the cap's rows of A', B B' x_c =
 * -B A x_f, written into the cap's vertices. */
static int solve_fill(swkdd_mesh *m, size_t first, cholmod_sparse *At, cholmod_common *c)
{
    size_t nc = m->nv - first, nv = m->nv;
    int *cap = swkdd_alloc_array(nc, sizeof *cap);
    cholmod_dense *xf = cholmod_zeros(nv, 3, CHOLMOD_REAL, c);
    cholmod_dense *y = cholmod_zeros(nv, 3, CHOLMOD_REAL, c);
    cholmod_dense *rhs = cholmod_zeros(nc, 3, CHOLMOD_REAL, c), *x = NULL;
    cholmod_sparse *B = NULL;
    cholmod_factor *L = NULL;
    double one[2] = {1, 0}, minus_one[2] = {-1, 0}, zero[2] = {0, 0};
    int ok = cap && xf && y && rhs;
    if (!cap)
        c->status = CHOLMOD_OUT_OF_MEMORY; /* what CHOLMOD says of its own */
    for (size_t v = 0; ok && v < nc; v++)
        cap[v] = (int)(first + v);
    for (size_t v = 0; ok && v < first; v++)
        for (int d = 0; d < 3; d++)
            ((double *)xf->x)[v + (size_t)d * nv] = m->xyz[3 * v + d];
    ok = ok && (B = cholmod_submatrix(At, cap, (long)nc, NULL, -1, 1, 1, c)) != NULL &&
         cholmod_sdmult(At, 1, one, zero, xf, y, c) &&
         cholmod_sdmult(B, 0, minus_one, zero, y, rhs, c) &&
         (L = cholmod_analyze(B, c)) != NULL && cholmod_factorize(B, L, c) &&
         c->status == CHOLMOD_OK && (x = cholmod_solve(CHOLMOD_A, L, rhs, c)) != NULL;
    for (size_t v = 0; ok && v < nc; v++)
        for (int d = 0; d < 3; d++)
            m->xyz[3 * (first + v) + d] = ((double *)x->x)[v + (size_t)d * nc];
    free(cap);
    cholmod_free_dense(&x, c);
    cholmod_free_dense(&rhs, c);
    cholmod_free_dense(&y, c);
    cholmod_free_dense(&xf, c);
    cholmod_free_sparse(&B, c);
    cholmod_free_factor(&L, c);
    return ok ? 0 : -1;
}

int swkdd_mesh_fill_caps(swkdd_mesh *m, size_t first, swkdd_error *e)
{
    if (first >= m->nv)
        return 0;
    neighbours a = {NULL, NULL};
    if (neighbours_build(m, &a) < 0) {
        neighbours_free(&a);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory filling the caps");
    }
    cholmod_common c;
    cholmod_start(&c);
    c.print = 0;
    c.error_handler = NULL;
    cholmod_sparse *At = umbrella_transposed(m, &a, &c);
    int rc = At ? solve_fill(m, first, At, &c) : -1;
    int status = c.status;
    cholmod_free_sparse(&At, &c);
    cholmod_finish(&c);
    neighbours_free(&a);
    if (rc < 0 && status == CHOLMOD_OUT_OF_MEMORY)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory filling the caps");
    if (rc < 0) /* B B' is positive definite (the header): this is a numerical failure */
        return swkdd_error_set(e, SWKDD_ERR_NUMERIC,
                               "filling the caps: the thin-plate system could not be "
                               "factorised (CHOLMOD status %d)", status);
    return 0;
}
