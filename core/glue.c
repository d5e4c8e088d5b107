/*
 * glue.c — describing a skull in pieces as one surface (components = glued, the default).
 *
 * Segmented and printed skulls come in pieces: myohub_skull.stl is 33 bones whose
 * largest holds 16 % of the area, strixman_skull.obj has its mandible apart, openforge
 * e has teeth and a jaw split off by small gaps. Describing the largest piece alone
 * describes a different shape. Pieces that touch are glued instead: two pieces are in
 * contact where a vertex of one lies within a gap g of the other, g = SWKDD_GLUE_GAP
 * times the median edge length (the sampling the mesh itself resolves, so the rule does
 * not depend on units or resolution). The pieces in contact with the largest one,
 * directly or through others, are kept; the rest (loose fragments, a far-away part) are
 * dropped and reported in the stats like the largest-component rule reports them.
 *
 * A bridge joins two vertices of different pieces that are each other's nearest across
 * the gap (mutual nearest neighbours: one row of bridges along a contact, as one row of
 * mesh edges would cross it). Its stiffness is that of a strip of surface spanning the
 * gap: a strip of width d and length h (the spacing of the bridges, the median edge
 * length) has Dirichlet energy (du)^2 h / d, so the weight is h / d, capped at
 * SWKDD_GLUE_MAX_WEIGHT for pieces whose seam vertices coincide (d = 0: the cap makes
 * them one vertex to within 1 %). The Laplacian then sees one connected surface (one
 * zero mode) and the eigenfunctions cross the seams; tests/test_glue.c checks that a
 * sphere split into two hemispheres along a seam keeps its spectrum. Mass is unchanged
 * (the lumped vertex areas): bridges add no surface.
 *
 * Loose pieces (descriptor format 5) are not glued: a piece in contact but held by a bridge
 * or two would vibrate on its own among the modes the descriptor reads (mark_loose), so it
 * is dropped as a far piece is; tests/test_glue.c puts debris around a real skull.
 *
 * Nearest neighbours come from FLANN's exact single k-d tree (no hand-written tree).
 * Deterministic: contacts are sorted before use, so the bridge list does not depend on
 * the tree's traversal order.
 */
#include "internal.h"
#include "topology.h"

#include <flann/flann.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { GLUE_MAX_NN = 32 };

static uint32_t find_root(uint32_t *parent, uint32_t x)
{
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    return x;
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int compare_pair(const void *a, const void *b)
{
    const uint32_t *x = a, *y = b;
    return x[0] != y[0] ? (x[0] > y[0]) - (x[0] < y[0]) : (x[1] > y[1]) - (x[1] < y[1]);
}

/* Median length of the faces' edges (each interior edge counted twice: same median);
 * -1 when out of memory. */
static double median_edge(const swkdd_mesh *m)
{
    size_t n = 3 * m->nf;
    double *len = swkdd_alloc_array(n, sizeof *len);
    if (!len)
        return -1.0;
    for (size_t f = 0; f < m->nf; f++)
        for (int c = 0; c < 3; c++) {
            const double *p = m->xyz + 3 * (size_t)m->tri[3 * f + c];
            const double *q = m->xyz + 3 * (size_t)m->tri[3 * f + (c + 1) % 3];
            len[3 * f + c] = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                  (p[2] - q[2]) * (p[2] - q[2]));
        }
    qsort(len, n, sizeof *len, compare_double);
    double med = len[n / 2];
    free(len);
    return med;
}

/* For every vertex, its nearest vertex of another piece within `gap` (pairs lo < hi,
 * sorted, unique). Returns the count or -1. */
static long find_contacts(const swkdd_mesh *m, const uint32_t *label, double gap,
                          uint32_t **pairs_out, swkdd_error *e)
{
    struct FLANNParameters fp = DEFAULT_FLANN_PARAMETERS;
    fp.algorithm = FLANN_INDEX_KDTREE_SINGLE;
    fp.checks = FLANN_CHECKS_UNLIMITED;
    fp.cores = 1;
    fp.sorted = 1;
    fp.log_level = FLANN_LOG_NONE;
    float speedup;
    uint32_t *pairs = swkdd_alloc_array(2 * m->nv, sizeof *pairs); /* n <= nv / 2 pairs */
    flann_index_t ix = pairs ? flann_build_index_double(m->xyz, (int)m->nv, 3, &speedup, &fp)
                             : NULL;
    if (!ix) {
        free(pairs);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for the pieces' k-d tree");
    }
    int idx[GLUE_MAX_NN];
    double dist[GLUE_MAX_NN];
    uint32_t *near = pairs + m->nv; /* second half: each vertex's nearest other-piece vertex */
    for (size_t v = 0; v < m->nv; v++) {
        int found = flann_radius_search_double(ix, m->xyz + 3 * v, idx, dist, GLUE_MAX_NN,
                                               (float)(gap * gap), &fp);
        near[v] = UINT32_MAX;
        for (int i = 0; i < found && near[v] == UINT32_MAX; i++)
            if ((size_t)idx[i] < m->nv && label[idx[i]] != label[v])
                near[v] = (uint32_t)idx[i];
    }
    flann_free_index_double(ix, &fp);
    /* Mutual nearest pairs only: one row of bridges along a contact, as one row of mesh
     * edges would cross it (every vertex within the gap would stack several rows). */
    long n = 0;
    for (size_t v = 0; v < m->nv; v++) {
        uint32_t u = near[v];
        if (u != UINT32_MAX && u > v && near[u] == (uint32_t)v) {
            pairs[2 * n] = (uint32_t)v;
            pairs[2 * n + 1] = u;
            n++;
        }
    }
    qsort(pairs, (size_t)n, 2 * sizeof *pairs, compare_pair);
    long u = 0;
    for (long i = 0; i < n; i++)
        if (u == 0 || compare_pair(pairs + 2 * i, pairs + 2 * (u - 1))) {
            pairs[2 * u] = pairs[2 * i];
            pairs[2 * u + 1] = pairs[2 * i + 1];
            u++;
        }
    *pairs_out = pairs;
    return u;
}

/* Stiffness h / d of each bridge (see the file's top), capped. */
static double *bridge_weights(const swkdd_mesh *m, const uint32_t *pairs, long n, double h)
{
    double *w = swkdd_alloc_array(n > 0 ? (size_t)n : 1, sizeof *w);
    for (long i = 0; w && i < n; i++) {
        const double *p = m->xyz + 3 * (size_t)pairs[2 * i], *q = m->xyz + 3 * (size_t)pairs[2 * i + 1];
        double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]));
        w[i] = d * SWKDD_GLUE_MAX_WEIGHT > h ? h / d : SWKDD_GLUE_MAX_WEIGHT;
    }
    return w;
}

/* Marks the loose pieces: those (never the largest) whose bridges hold them so weakly that
 * they would vibrate on their own among the k modes the descriptor reads. The trial
 * function 1 on a piece P and 0 elsewhere has Rayleigh quotient S_P / a_P, S_P the sum of
 * P's bridge stiffnesses and a_P its area; on the area-1 surface that is S_P A / a_P (A the
 * whole mesh's area, which errs towards keeping). Weyl's law puts the k-th eigenvalue at
 * about 4 pi k there. A piece with S_P A / a_P < SWKDD_GLUE_LOOSE * 4 pi k adds a mode of
 * the glue, not of the skull, to the spectrum (the quotient bounds that mode from above,
 * hence the margin), and every mode after it moves up one place. Debris of a CT
 * segmentation does that: 30 chips of 2 % of the skull's diagonal within 5 % of the
 * clayscan skull, 15 of them in contact, took its spectrum to 0.698 against the clean
 * one's, an impostor's score; dropped as loose, 0.966 (with a margin of 1, 0.873;
 * tests/test_glue.c). The bench's skulls' own pieces (teeth, mandibles, myohub's bones)
 * have quotients of 1.3 to 470 times 4 pi k; the margin drops openforge b's two loosest
 * teeth (1.29, 1.40).
 * Only a piece under SWKDD_GLUE_LOOSE_AREA (1 %) of the surface can be loose: dropping it
 * moves the area, and so every eigenvalue, by under 1 % (what a 50 % decimation does),
 * while its mode would cost a whole place in the spectrum. A larger piece (a bone, a
 * mandible, a piece split off) shapes the low modes and is kept, held or not: without that
 * bound the bench's decimated and split copies lost pieces their gallery skulls keep (the
 * glue's stiffness h / d follows the resolution: myohub decimated to 6.5 % kept 15 of its
 * 304 vertices and could not be described). Returns 0 or -1 (OOM). */
static int mark_loose(const swkdd_mesh *m, const uint32_t *label, size_t ncomp,
                      const double *carea, size_t largest, double total, const uint32_t *pairs,
                      long npairs, double h, int k, unsigned char *loose)
{
    double *w = bridge_weights(m, pairs, npairs, h);
    double *stiffness = swkdd_calloc_array(ncomp, sizeof *stiffness);
    if (!w || !stiffness) {
        free(w);
        free(stiffness);
        return -1;
    }
    for (long i = 0; i < npairs; i++) {
        stiffness[label[pairs[2 * i]]] += w[i];
        stiffness[label[pairs[2 * i + 1]]] += w[i];
    }
    double top = SWKDD_GLUE_LOOSE * 4.0 * M_PI * (double)k;
    for (size_t c = 0; c < ncomp; c++)
        loose[c] = c != largest && carea[c] > 0.0 && carea[c] < SWKDD_GLUE_LOOSE_AREA * total &&
                   stiffness[c] * total / carea[c] < top;
    free(w);
    free(stiffness);
    return 0;
}

/* Joins the pieces in contact (union-find in parent) but for loose ones: a loose piece
 * joins nothing, so it is dropped, and so is what hangs on it alone. */
static void join_held(const uint32_t *label, const unsigned char *loose, const uint32_t *pairs,
                      long npairs, uint32_t *parent)
{
    for (long i = 0; i < npairs; i++) {
        if (loose[label[pairs[2 * i]]] || loose[label[pairs[2 * i + 1]]])
            continue;
        uint32_t a = find_root(parent, label[pairs[2 * i]]);
        uint32_t b = find_root(parent, label[pairs[2 * i + 1]]);
        if (a != b)
            parent[a > b ? a : b] = a > b ? b : a;
    }
}

/* Keeps the faces of the pieces whose root is `keep_root`, renumbering vertices; the
 * bridges are renumbered with them (both ends are kept pieces). */
static int keep_cluster(swkdd_mesh *m, const uint32_t *label, uint32_t *parent,
                        uint32_t keep_root, uint32_t *pairs, long npairs, swkdd_error *e)
{
    uint32_t *map = swkdd_alloc_array(m->nv, sizeof *map);
    if (!map)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory while gluing pieces");
    size_t nv = 0, nf = 0;
    for (size_t v = 0; v < m->nv; v++) {
        int kept = find_root(parent, label[v]) == keep_root;
        map[v] = kept ? (uint32_t)nv : UINT32_MAX;
        if (kept) {
            memmove(m->xyz + 3 * nv, m->xyz + 3 * v, 3 * sizeof *m->xyz);
            nv++;
        }
    }
    for (size_t f = 0; f < m->nf; f++)
        if (map[m->tri[3 * f]] != UINT32_MAX) {
            for (int c = 0; c < 3; c++)
                m->tri[3 * nf + (size_t)c] = map[m->tri[3 * f + (size_t)c]];
            nf++;
        }
    for (long i = 0; i < 2 * npairs; i++)
        pairs[i] = map[pairs[i]];
    m->nv = nv;
    m->nf = nf;
    free(map);
    return 0;
}

void swkdd_bridges_free(swkdd_bridges *b)
{
    free(b->pairs);
    free(b->weight);
    b->pairs = NULL;
    b->weight = NULL;
    b->count = 0;
}


long swkdd_mesh_glue(swkdd_mesh *m, int k, swkdd_bridges *bridges, swkdd_mesh_stats *st,
                     swkdd_error *e)
{
    bridges->pairs = NULL;
    bridges->weight = NULL;
    bridges->count = 0;
    size_t ncomp = 0;
    uint32_t *label = swkdd_alloc_array(m->nv, sizeof *label);
    uint32_t *parent = NULL, *pairs = NULL;
    double *farea = swkdd_alloc_array(m->nf, sizeof *farea), *carea = NULL;
    unsigned char *loose = NULL;
    long rc = -1, npairs = 0;
    if (!label || !farea) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory while gluing pieces");
        goto done;
    }
    if (swkdd_mesh_components(m, label, &ncomp, e) < 0)
        goto done;
    if (ncomp < 2) {
        rc = 0;
        goto done;
    }
    double total = swkdd_mesh_area(m, farea), h = median_edge(m), gap = SWKDD_GLUE_GAP * h;
    parent = swkdd_alloc_array(ncomp, sizeof *parent);
    carea = swkdd_calloc_array(ncomp, sizeof *carea);
    loose = swkdd_calloc_array(ncomp, 1);
    if (!parent || !carea || !loose || h < 0.0) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory while gluing pieces");
        goto done;
    }
    if (!isfinite(gap)) { /* coordinates that are not finite, or whose differences overflow */
        swkdd_error_set(e, SWKDD_ERR_MESH, "the median edge length is %g: no gap to glue the "
                        "pieces across", h);
        goto done;
    }
    if ((npairs = find_contacts(m, label, gap, &pairs, e)) < 0)
        goto done;
    size_t largest = 0;
    for (size_t f = 0; f < m->nf; f++)
        carea[label[m->tri[3 * f]]] += farea[f];
    for (size_t c = 0; c < ncomp; c++) {
        parent[c] = (uint32_t)c;
        if (carea[c] > carea[largest])
            largest = c;
    }
    if (mark_loose(m, label, ncomp, carea, largest, total, pairs, npairs, h, k, loose) < 0) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory while gluing pieces");
        goto done;
    }
    join_held(label, loose, pairs, npairs, parent);
    uint32_t root = find_root(parent, (uint32_t)largest);
    double kept = 0.0;
    size_t pieces = 0;
    for (size_t c = 0; c < ncomp; c++)
        if (find_root(parent, (uint32_t)c) == root) {
            kept += carea[c];
            pieces++;
        }
    long nb = 0; /* contacts between two kept pieces (a kept piece's contact with a loose one
                  * is not a bridge) */
    for (long i = 0; i < npairs; i++)
        if (find_root(parent, label[pairs[2 * i]]) == root &&
            find_root(parent, label[pairs[2 * i + 1]]) == root) {
            pairs[2 * nb] = pairs[2 * i];
            pairs[2 * nb + 1] = pairs[2 * i + 1];
            nb++;
        }
    if (keep_cluster(m, label, parent, root, pairs, nb, e) < 0)
        goto done;
    if (!(bridges->weight = bridge_weights(m, pairs, nb, h))) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory while gluing pieces");
        goto done;
    }
    st->components_kept = pieces;
    if (pieces < ncomp) { /* all kept: the figures stand as cleaning gave them */
        st->kept_area_fraction *= total > 0.0 ? kept / total : 0.0;
        st->area *= total > 0.0 ? kept / total : 0.0;
    }
    bridges->pairs = pairs;
    bridges->count = nb;
    pairs = NULL;
    rc = nb;
done:
    free(label);
    free(parent);
    free(pairs);
    free(farea);
    free(carea);
    free(loose);
    return rc;
}
