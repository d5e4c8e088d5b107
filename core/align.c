/*
 * align.c — verification by superimposition: the rotation (det +1), uniform scale and
 * translation that bring a moving mesh onto a fixed one, and the moving vertices'
 * distances to the fixed surface (swkdd.h, "Alignment"; docs/method.md).
 *
 * It owns the search for the transform; align_geom.c owns the closed forms.
 *   - Global start: the two meshes' area-weighted frames (centroid, RMS radius, principal
 *     axes). The moving frame is turned onto the fixed one by each of the 24 proper
 *     rotations of the cube (every axis permutation and sign with det +1), plus one
 *     that keeps the moving mesh's orientation as it is; each of these 25 from 7 places
 *     (centroid onto centroid, and 6 offsets along the fixed axes, for a fragment whose
 *     centroid is not the whole's); and SPREAD_ROTATIONS rotations spread evenly over all
 *     of SO(3), centroid onto centroid, because a fragment's principal axes need not be
 *     its skull's: 375 starts; scale = ratio of the RMS radii. With params->partial (a
 *     part, whose centroid and principal axes are both off its skull's) the spread
 *     rotations start from all 7 places too: 1,575 starts.
 *   - Trimmed ICP (Chetverikov's TrICP, Phillips' FICP): each iteration pairs every
 *     moving point with its nearest fixed point, keeps the share f of the closest pairs
 *     that minimises sqrt(RMS(f)^2 + noise^2) / f^lambda, f in [min_overlap, 1], and
 *     fits the similarity to them in closed form (Umeyama, reflections excluded, so a
 *     mirror image is never aligned as identical). The scale is held within a factor
 *     of 4 of the start's.
 *   - Search (search_transform's plan): every start runs 3 iterations on 30 moving
 *     points against SPARSE_TREE fixed vertices; the SCREEN_KEEP best 8 more on 150; the
 *     KEEP_STARTS best run on coarse_points against COARSE_TREE fixed vertices (partial:
 *     the PARTIAL_SCREEN_KEEP and PARTIAL_KEEP_STARTS best); the best
 *     of those is refined on fine_points against every fixed vertex, then polished with
 *     the pairs on the fixed surface. Starts are compared by the objective divided by the
 *     scale, i.e. in the moving mesh's units, so that shrinking the moving mesh onto a
 *     patch of the fixed one never looks like a better fit.
 *   - Distances: nearest fixed vertex (FLANN, one exact k-d tree, unlimited checks, one
 *     core), refined to the closest point of the triangles around that vertex.
 * Units: the fixed mesh's; *_rel figures divide by its RMS radius. Tolerances: ICP stops
 * when an iteration improves neither its objective nor its kept RMS by a relative 1e-4
 * (an exact copy lands on its transform to rounding: its pairs become exact);
 * distances below NOISE_FLOOR of the radius count as noise when the trim is chosen; the
 * overlap counts moving vertices within params->tolerance * RMS radius.
 * Deterministic: the subsamples are evenly spaced vertex indices, the search is exact,
 * ties are broken by index. Thread-safe: a target is read-only once built. FLANN's C API
 * writes its logger's level (a process global) on every call: we always pass
 * FLANN_LOG_NONE, so every such write stores the same value and FLANN never prints.
 * Limits: the basin of ICP is some 10-20 degrees for a fragment, about the spacing of the
 * spread rotations, so a fragment in an arbitrary pose is found most of the time, not
 * always (11 of 12 fragments holding 75 % of odedstein_skull_low in random poses). Half
 * of odedstein_skull in 12 poses (4 cut planes, 3 rotations): 9 found by the default
 * search, 12 by the partial one (more spread rotations alone, 1,000 from the centroid:
 * 11; a start scale of 0.8 the radius ratio: 8).
 */
#include "align_internal.h"

#include <flann/flann.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ROTATIONS 25          /* the 24 cube rotations and the moving mesh's own */
#define PLACED (7 * ROTATIONS) /* each from 7 places: centroid on centroid and 6 offsets */
#define SPREAD_ROTATIONS 200   /* rotations spread evenly over all of SO(3) (super-Fibonacci) */
#define STARTS (PLACED + SPREAD_ROTATIONS)
#define PARTIAL_SPREAD 200 /* partial: spread rotations at each of PARTIAL_PLACES places */
#define PARTIAL_PLACES 7
#define PARTIAL_STARTS (PLACED + PARTIAL_PLACES * PARTIAL_SPREAD)
#define OFFSET_SHARE 0.35     /* of the fixed radius, along each fixed axis both ways */
#define SCREEN_KEEP 10
#define KEEP_STARTS 2
#define PARTIAL_SCREEN_KEEP 60 /* partial: more of the screened starts go on */
#define PARTIAL_KEEP_STARTS 8
#define POLISH_ITERATIONS 5
#define SPARSE_TREE 400  /* fixed vertices in the tree of the screening stages */
#define COARSE_TREE 2000 /* and in the tree of the coarse refinement */
#define TRIM_STEPS 200
#define SCALE_RANGE 4.0
#define MIN_VERTICES 4
#define NOISE_FLOOR 0.005 /* of the fixed RMS radius: distances below it are scan noise */

/* A k-d tree over some of the fixed vertices. */
typedef struct {
    flann_index_t index;
    double *xyz; /* the points it was built on (owned unless they are the mesh's) */
    size_t n;
} align_tree;

/* How a moving point finds its pair: the nearest vertex of the sparse, coarse or full
 * tree, or the closest point of the fixed surface (full tree, then the triangles). */
typedef enum { PAIR_SPARSE, PAIR_COARSE, PAIR_VERTEX, PAIR_SURFACE } pair_mode;

struct swkdd_align_target {
    swkdd_mesh *mesh;
    uint32_t *vf_start, *vf; /* the faces around each vertex (CSR) */
    align_tree full;         /* every fixed vertex */
    align_tree coarse;       /* COARSE_TREE evenly spaced ones */
    align_tree sparse;       /* SPARSE_TREE evenly spaced ones: far-off starts make a
                              * k-d search visit most leaves, so screen on few */
    align_frame frame;
};

struct swkdd_alignment {
    swkdd_align_figures figures;
    double *deviations;
};

void swkdd_align_params_init(swkdd_align_params *p)
{
    p->tolerance = 0.02;
    p->min_overlap = 0.3;
    p->trim_lambda = 2.0;
    p->allow_scale = 1;
    p->coarse_points = 600;
    p->fine_points = 1000;
    p->max_iterations = 25;
    p->partial = 0;
}

int swkdd_align_params_check(const swkdd_align_params *p, swkdd_error *e)
{
    if (!(p->tolerance > 0.0 && p->tolerance <= 1.0))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "tolerance %g is not in (0, 1]",
                               p->tolerance);
    if (!(p->min_overlap >= 0.05 && p->min_overlap <= 1.0))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "min_overlap %g is not in [0.05, 1]",
                               p->min_overlap);
    if (!(p->trim_lambda >= 0.0 && p->trim_lambda <= 10.0))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "trim_lambda %g is not in [0, 10]",
                               p->trim_lambda);
    if (p->coarse_points < 16 || p->fine_points < 16)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "coarse_points and fine_points must be "
                               "at least 16");
    if (p->max_iterations < 1 || p->max_iterations > 1000)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "max_iterations %d is not in [1, 1000]",
                               p->max_iterations);
    if (p->partial != 0 && p->partial != 1)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "partial %d is not 0 or 1", p->partial);
    return 0;
}

/* Exact nearest neighbour: one k-d tree, every leaf that can hold a closer point. */
static struct FLANNParameters exact_search(void)
{
    struct FLANNParameters p;
    memset(&p, 0, sizeof p);
    p.algorithm = FLANN_INDEX_KDTREE_SINGLE;
    p.checks = FLANN_CHECKS_UNLIMITED;
    p.eps = 0.0f;
    p.cores = 1;
    p.trees = 1;
    p.leaf_max_size = 8;
    p.log_level = FLANN_LOG_NONE;
    p.random_seed = 0; /* 0: FLANN does not reseed the process's rand() */
    return p;
}

static int check_mesh(const swkdd_mesh *m, const char *role, int need_faces, swkdd_error *e)
{
    if (!m)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "%s mesh missing", role);
    if (m->nv < MIN_VERTICES)
        return swkdd_error_set(e, SWKDD_ERR_MESH, "%s mesh has %zu vertices: alignment needs "
                               "at least %d", role, m->nv, MIN_VERTICES);
    if (m->nv > (size_t)INT_MAX)
        return swkdd_error_set(e, SWKDD_ERR_LIMIT, "%s mesh has %zu vertices: more than %d",
                               role, m->nv, INT_MAX);
    if (need_faces && m->nf == 0)
        return swkdd_error_set(e, SWKDD_ERR_MESH, "%s mesh has no triangles: its surface "
                               "is needed to measure distances", role);
    return 0;
}

static int build_vertex_faces(swkdd_align_target *t, swkdd_error *e)
{
    const swkdd_mesh *m = t->mesh;
    t->vf_start = swkdd_calloc_array(m->nv + 1, sizeof *t->vf_start);
    t->vf = swkdd_alloc_array(3 * m->nf, sizeof *t->vf);
    if (!t->vf_start || !t->vf)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu faces", m->nf);
    for (size_t i = 0; i < 3 * m->nf; i++)
        t->vf_start[m->tri[i] + 1]++;
    for (size_t v = 0; v < m->nv; v++)
        t->vf_start[v + 1] += t->vf_start[v];
    uint32_t *fill = swkdd_alloc_array(m->nv, sizeof *fill);
    if (!fill)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu faces", m->nf);
    memcpy(fill, t->vf_start, m->nv * sizeof *fill);
    for (size_t i = 0; i < 3 * m->nf; i++)
        t->vf[fill[m->tri[i]]++] = (uint32_t)(i / 3);
    free(fill);
    return 0;
}

static int build_tree(align_tree *tree, double *xyz, size_t n, swkdd_error *e)
{
    struct FLANNParameters p = exact_search();
    float speedup = 0.0f;
    tree->index = flann_build_index_double(xyz, (int)n, 3, &speedup, &p);
    if (!tree->index)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "the nearest-neighbour index of %zu "
                               "vertices could not be built", n);
    tree->n = n;
    if (!tree->xyz)
        tree->xyz = xyz;
    return 0;
}

/* A tree over `count` evenly spaced fixed vertices; none (the full tree stands in) when
 * the mesh has no more than that. */
static int build_subtree(swkdd_align_target *t, align_tree *tree, size_t count, swkdd_error *e)
{
    if (t->mesh->nv <= count)
        return 0;
    double *sub = swkdd_alloc_array(3 * count, sizeof *sub);
    if (!sub)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    for (size_t j = 0; j < count; j++)
        memcpy(sub + 3 * j, t->mesh->xyz + 3 * (j * t->mesh->nv / count), 3 * sizeof *sub);
    tree->xyz = sub; /* owned from here, also if the build fails */
    return build_tree(tree, sub, count, e);
}

static const align_tree *pair_tree(const swkdd_align_target *t, pair_mode mode)
{
    if (mode == PAIR_SPARSE && t->sparse.index)
        return &t->sparse;
    if ((mode == PAIR_SPARSE || mode == PAIR_COARSE) && t->coarse.index)
        return &t->coarse;
    return &t->full;
}

swkdd_align_target *swkdd_align_target_new(const swkdd_mesh *fixed, swkdd_error *e)
{
    if (check_mesh(fixed, "fixed", 1, e) < 0)
        return NULL;
    swkdd_align_target *t = calloc(1, sizeof *t);
    if (!t) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    if (align_frame_of(fixed, "fixed", &t->frame, e) < 0)
        goto fail;
    t->mesh = swkdd_mesh_copy(fixed);
    if (!t->mesh) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for a %zu-vertex mesh", fixed->nv);
        goto fail;
    }
    if (build_vertex_faces(t, e) < 0)
        goto fail;
    if (build_tree(&t->full, t->mesh->xyz, t->mesh->nv, e) < 0)
        goto fail;
    if (build_subtree(t, &t->coarse, COARSE_TREE, e) < 0 ||
        build_subtree(t, &t->sparse, SPARSE_TREE, e) < 0)
        goto fail;
    return t;
fail:
    swkdd_align_target_free(t);
    return NULL;
}

void swkdd_align_target_free(swkdd_align_target *t)
{
    if (!t)
        return;
    struct FLANNParameters p = exact_search();
    if (t->full.index)
        flann_free_index_double(t->full.index, &p);
    align_tree *subtrees[2] = {&t->coarse, &t->sparse};
    for (int i = 0; i < 2; i++) {
        if (subtrees[i]->index)
            flann_free_index_double(subtrees[i]->index, &p);
        free(subtrees[i]->xyz);
    }
    swkdd_mesh_free(t->mesh);
    free(t->vf_start);
    free(t->vf);
    free(t);
}

double swkdd_align_target_radius(const swkdd_align_target *t)
{
    return t->frame.radius;
}

/* ---- ICP on one set of moving points ---------------------------------------------- */

typedef struct {
    double d2;
    size_t i;
} residual;


typedef struct {
    const swkdd_align_target *t;
    const swkdd_align_params *p;
    const double *x;  /* moving points as given, 3 n */
    size_t n;
    pair_mode mode;
    double s_min, s_max;
    double *q, *y, *yk, *d2;
    int *idx;
    size_t *sel;
    residual *res;
} icp_work;

typedef struct {
    align_similarity T;
    double psi;       /* sqrt(RMS(f)^2 + floor^2) / f^lambda, fixed units */
    double rms;       /* RMS of the kept pairs, fixed units */
    double score;     /* psi / scale: moving units, to compare starts */
    size_t kept;
    int iterations;
    int start;
} icp_state;

static void icp_work_free(icp_work *w)
{
    free(w->q);
    free(w->y);
    free(w->yk);
    free(w->d2);
    free(w->idx);
    free(w->sel);
    free(w->res);
}

static int icp_work_init(icp_work *w, const swkdd_align_target *t, const swkdd_align_params *p,
                         const double *x, size_t n, pair_mode mode, swkdd_error *e)
{
    memset(w, 0, sizeof *w);
    w->t = t;
    w->p = p;
    w->x = x;
    w->n = n;
    w->mode = mode;
    w->q = swkdd_alloc_array(3 * n, sizeof *w->q);
    w->y = swkdd_alloc_array(3 * n, sizeof *w->y);
    w->yk = swkdd_alloc_array(3 * n, sizeof *w->yk);
    w->d2 = swkdd_alloc_array(n, sizeof *w->d2);
    w->idx = swkdd_alloc_array(n, sizeof *w->idx);
    w->sel = swkdd_alloc_array(n, sizeof *w->sel);
    w->res = swkdd_alloc_array(n, sizeof *w->res);
    if (!w->q || !w->y || !w->yk || !w->d2 || !w->idx || !w->sel || !w->res) {
        icp_work_free(w);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu points", n);
    }
    return 0;
}

/* The closest point to p on the triangles around fixed vertex v (v itself if none). */
static double surface_point(const swkdd_align_target *t, const double *p, int v, double *out)
{
    const double *xyz = t->mesh->xyz;
    const uint32_t *tri = t->mesh->tri;
    double best = INFINITY, q[3];
    memcpy(out, xyz + 3 * (size_t)v, 3 * sizeof *out);
    for (uint32_t k = t->vf_start[v]; k < t->vf_start[v + 1]; k++) {
        const uint32_t *f = tri + 3 * (size_t)t->vf[k];
        double d = align_point_triangle(p, xyz + 3 * (size_t)f[0], xyz + 3 * (size_t)f[1],
                                        xyz + 3 * (size_t)f[2], q);
        if (d < best) {
            best = d;
            memcpy(out, q, sizeof q);
        }
    }
    if (best == INFINITY) {
        double d[3] = {p[0] - out[0], p[1] - out[1], p[2] - out[2]};
        best = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    }
    return best;
}

/* Nearest fixed points in `tree` of the n points q: squared distances d2, the points
 * into y (y may be NULL); with surface (tree = the full one) on the triangles. */
static int nearest_points(const swkdd_align_target *t, const align_tree *tree, double *q,
                          size_t n, int surface, int *idx, double *d2, double *y,
                          swkdd_error *e)
{
    struct FLANNParameters p = exact_search();
    if (flann_find_nearest_neighbors_index_double(tree->index, q, (int)n, idx, d2, 1, &p) < 0)
        return swkdd_error_set(e, SWKDD_ERR_NUMERIC, "nearest-neighbour search failed");
    double scratch[3];
    for (size_t i = 0; i < n; i++) {
        double *out = y ? y + 3 * i : scratch;
        if (surface)
            d2[i] = surface_point(t, q + 3 * i, idx[i], out);
        else if (y)
            memcpy(out, tree->xyz + 3 * (size_t)idx[i], 3 * sizeof *out);
    }
    return 0;
}

static int residual_order(const void *a, const void *b)
{
    const residual *x = a, *y = b;
    if (x->d2 != y->d2)
        return x->d2 < y->d2 ? -1 : 1;
    return x->i < y->i ? -1 : x->i > y->i;
}

/* Sorts res[0..n) and picks the kept share: the k >= min_overlap n minimising
 * sqrt(RMS(k)^2 + floor2) / (k/n)^lambda (ties to the larger k), k on a grid of
 * TRIM_STEPS steps. The floor (NOISE_FLOOR of the fixed radius, squared) stops a patch
 * of exactly coincident vertices from making the smallest share look best when the
 * rest is within scan noise. Returns k; *psi the minimum. */
static size_t choose_trim(residual *res, size_t n, double min_overlap, double lambda,
                          double floor2, double *psi, double *rms)
{
    qsort(res, n, sizeof *res, residual_order);
    size_t k_min = (size_t)ceil(min_overlap * (double)n);
    if (k_min < 3)
        k_min = n < 3 ? n : 3;
    double sum = 0.0, best = INFINITY, best_rms = 0.0;
    size_t best_k = n, step = (n - k_min) / TRIM_STEPS + 1;
    for (size_t k = 1; k <= n; k++) {
        sum += res[k - 1].d2;
        if (k < k_min || (k != n && (k - k_min) % step))
            continue;
        double f = (double)k / (double)n;
        double value = sqrt(sum / (double)k + floor2) / pow(f, lambda);
        if (value <= best) {
            best = value;
            best_k = k;
            best_rms = sqrt(sum / (double)k);
        }
    }
    *psi = best;
    *rms = best_rms;
    return best_k;
}

/* Pairs the points under T and fills the state's objective; the kept pairs in sel/yk. */
static int icp_evaluate(icp_work *w, icp_state *st, swkdd_error *e)
{
    for (size_t i = 0; i < w->n; i++)
        align_apply(&st->T, w->x + 3 * i, w->q + 3 * i);
    const align_tree *tree = pair_tree(w->t, w->mode);
    if (nearest_points(w->t, tree, w->q, w->n, w->mode == PAIR_SURFACE, w->idx, w->d2, w->y,
                       e) < 0)
        return -1;
    for (size_t i = 0; i < w->n; i++)
        w->res[i] = (residual){w->d2[i], i};
    double floor = NOISE_FLOOR * w->t->frame.radius;
    st->kept = choose_trim(w->res, w->n, w->p->min_overlap, w->p->trim_lambda, floor * floor,
                           &st->psi, &st->rms);
    st->score = st->psi / st->T.s;
    for (size_t k = 0; k < st->kept; k++) {
        w->sel[k] = w->res[k].i;
        memcpy(w->yk + 3 * k, w->y + 3 * w->res[k].i, 3 * sizeof *w->yk);
    }
    return 0;
}

/* Up to `iterations` fit-and-pair rounds from st (already evaluated); stops when the
 * objective improves by less than tol relative, and never keeps a worse transform. */
static int icp_iterate(icp_work *w, icp_state *st, int iterations, double tol, swkdd_error *e)
{
    for (int it = 0; it < iterations; it++) {
        icp_state next = *st;
        double fixed_scale = w->p->allow_scale ? 0.0 : 1.0;
        if (align_umeyama(w->x, w->sel, w->yk, st->kept, fixed_scale, &next.T) < 0)
            break;
        if (next.T.s < w->s_min || next.T.s > w->s_max) {
            fixed_scale = next.T.s < w->s_min ? w->s_min : w->s_max;
            if (align_umeyama(w->x, w->sel, w->yk, st->kept, fixed_scale, &next.T) < 0)
                break;
        }
        if (icp_evaluate(w, &next, e) < 0)
            return -1;
        next.iterations = st->iterations + 1;
        if (next.psi > st->psi) { /* keep the better transform; its pairs are not reused */
            st->iterations = next.iterations;
            break;
        }
        /* converged when neither the objective nor the kept pairs' own RMS improves: the
         * noise floor in psi hides the last digits of an exact fit, and the RMS alone
         * rises whenever the kept share grows */
        double radius = w->t->frame.radius;
        int converged = !(st->psi - next.psi > tol * st->psi) &&
                        (!(st->rms - next.rms > tol * st->rms) || next.rms <= 1e-13 * radius);
        *st = next;
        if (converged)
            break;
    }
    return 0;
}

/* ---- the search over starts --------------------------------------------------------- */

/* count evenly spaced vertices of m (all of them when count >= nv), 3 per point. */
static double *spaced_points(const swkdd_mesh *m, size_t count, size_t *out_n, swkdd_error *e)
{
    size_t n = count < m->nv ? count : m->nv;
    double *x = swkdd_alloc_array(3 * n, sizeof *x);
    if (!x) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu points", n);
        return NULL;
    }
    for (size_t j = 0; j < n; j++)
        memcpy(x + 3 * j, m->xyz + 3 * (j * m->nv / n), 3 * sizeof *x);
    *out_n = n;
    return x;
}

/* Start = offset * ROTATIONS + rotation. Rotation r < 24: the moving frame turned onto
 * the fixed one by cube rotation r; r = 24: the moving mesh's own orientation. Offset 0
 * puts the centroid onto the fixed centroid, offsets 1..6 OFFSET_SHARE of the fixed
 * radius away from it along the fixed axes (a fragment's centroid is not the whole's).
 * Scale = radius ratio. */
/* Rotation i of n spread evenly over SO(3): Alexa's super-Fibonacci spiral (CVPR 2022). */
static void spread_rotation(int i, int n, double R[9])
{
    const double phi = sqrt(2.0), psi = 1.533751168755204288118041;
    double s = i + 0.5, r = sqrt(s / n), R1 = sqrt(1.0 - s / n);
    double a = 2.0 * M_PI * s / phi, b = 2.0 * M_PI * s / psi;
    double w = r * sin(a), x = r * cos(a), y = R1 * sin(b), z = R1 * cos(b);
    double q[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                   2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
    memcpy(R, q, sizeof q);
}

static void start_transform(const align_frame *fm, const align_frame *ff, int start,
                            double s0, int partial, align_similarity *T)
{
    int rotation = start % ROTATIONS, offset = start / ROTATIONS;
    int spread = partial ? PARTIAL_SPREAD : SPREAD_ROTATIONS;
    double C[9], FC[9];
    if (start >= PLACED) { /* offset 0 unless partial: then from every place */
        spread_rotation((start - PLACED) % spread, spread, T->R);
        offset = (start - PLACED) / spread;
    } else if (rotation < ROTATIONS - 1) {
        align_cube_rotation(rotation, C);
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                FC[3 * r + c] = ff->axes[3 * r] * C[c] + ff->axes[3 * r + 1] * C[3 + c] +
                                ff->axes[3 * r + 2] * C[6 + c];
        for (int r = 0; r < 3; r++) /* R = Ff C Fm^T */
            for (int c = 0; c < 3; c++)
                T->R[3 * r + c] = FC[3 * r] * fm->axes[3 * c] +
                                  FC[3 * r + 1] * fm->axes[3 * c + 1] +
                                  FC[3 * r + 2] * fm->axes[3 * c + 2];
    } else {
        static const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        memcpy(T->R, identity, sizeof identity);
    }
    double target[3];
    memcpy(target, ff->centroid, sizeof target);
    if (offset > 0) {
        int axis = (offset - 1) / 2;
        double d = (offset % 2 ? 1.0 : -1.0) * OFFSET_SHARE * ff->radius;
        for (int r = 0; r < 3; r++)
            target[r] += d * ff->axes[3 * r + axis];
    }
    T->s = s0;
    for (int r = 0; r < 3; r++)
        T->t[r] = target[r] - s0 * (T->R[3 * r] * fm->centroid[0] +
                                    T->R[3 * r + 1] * fm->centroid[1] +
                                    T->R[3 * r + 2] * fm->centroid[2]);
}

static int by_score(const void *a, const void *b)
{
    const icp_state *x = a, *y = b;
    double sx = x->score == x->score ? x->score : INFINITY; /* NaN sorts last */
    double sy = y->score == y->score ? y->score : INFINITY;
    if (sx != sy)
        return sx < sy ? -1 : 1;
    return (x->start > y->start) - (x->start < y->start);
}

/* One stage: every state in st[0..n) evaluated on the points and iterated. */
static int run_stage(const swkdd_align_target *t, const swkdd_align_params *p, const double *x,
                     size_t nx, pair_mode mode, double s0, icp_state *st, int n, int iterations,
                     double tol, swkdd_error *e)
{
    icp_work w;
    if (icp_work_init(&w, t, p, x, nx, mode, e) < 0)
        return -1;
    w.s_min = p->allow_scale ? s0 / SCALE_RANGE : 1.0;
    w.s_max = p->allow_scale ? s0 * SCALE_RANGE : 1.0;
    int rc = 0;
    for (int i = 0; i < n && rc == 0; i++) {
        rc = icp_evaluate(&w, &st[i], e);
        if (rc == 0)
            rc = icp_iterate(&w, &st[i], iterations, tol, e);
    }
    icp_work_free(&w);
    return rc;
}

/* The stages of the search: how many states enter, on how many moving points, how many
 * iterations, and how the pairs are found. */
typedef struct {
    int states;
    size_t points;
    int iterations;
    pair_mode mode;
} stage_plan;

static int search_transform(const swkdd_align_target *t, const swkdd_mesh *m,
                            const align_frame *fm, const swkdd_align_params *p,
                            icp_state *best, swkdd_error *e)
{
    int starts = p->partial ? PARTIAL_STARTS : STARTS;
    const stage_plan plan[] = {
        {starts, 30, 3, PAIR_SPARSE},
        {p->partial ? PARTIAL_SCREEN_KEEP : SCREEN_KEEP, 150, 8, PAIR_SPARSE},
        {p->partial ? PARTIAL_KEEP_STARTS : KEEP_STARTS, p->coarse_points, p->max_iterations,
         PAIR_COARSE},
        {1, p->fine_points, p->max_iterations, PAIR_VERTEX},
        {1, p->fine_points, POLISH_ITERATIONS, PAIR_SURFACE},
    };
    double s0 = p->allow_scale ? t->frame.radius / fm->radius : 1.0;
    icp_state *st = swkdd_calloc_array((size_t)starts, sizeof *st);
    if (!st)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %d starts", starts);
    for (int i = 0; i < starts; i++) {
        start_transform(fm, &t->frame, i, s0, p->partial, &st[i].T);
        st[i].start = i;
    }
    int rc = 0;
    for (size_t k = 0; k < sizeof plan / sizeof plan[0] && rc == 0; k++) {
        size_t n;
        double *x = spaced_points(m, plan[k].points, &n, e);
        rc = x ? run_stage(t, p, x, n, plan[k].mode, s0, st, plan[k].states,
                           plan[k].iterations, 1e-4, e)
               : -1;
        free(x);
        qsort(st, (size_t)plan[k].states, sizeof *st, by_score);
    }
    *best = st[0];
    free(st);
    return rc;
}

/* ---- the figures -------------------------------------------------------------------- */

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The q-quantile of sorted v[0..n) by linear interpolation. */
static double quantile(const double *v, size_t n, double q)
{
    double pos = q * (double)(n - 1);
    size_t lo = (size_t)floor(pos);
    size_t hi = lo + 1 < n ? lo + 1 : lo;
    return v[lo] + (pos - (double)lo) * (v[hi] - v[lo]);
}

/* Deviations of every moving vertex under T and the figures drawn from them. */
static int measure(const swkdd_align_target *t, const swkdd_mesh *m, const swkdd_align_params *p,
                   const icp_state *st, swkdd_alignment *a, swkdd_error *e)
{
    size_t n = m->nv;
    double *q = swkdd_alloc_array(3 * n, sizeof *q), *sorted = swkdd_alloc_array(n, sizeof *sorted);
    int *idx = swkdd_alloc_array(n, sizeof *idx);
    residual *res = swkdd_alloc_array(n, sizeof *res);
    a->deviations = swkdd_alloc_array(n, sizeof *a->deviations);
    int rc = -1;
    if (!q || !sorted || !idx || !res || !a->deviations) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu deviations", n);
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        align_apply(&st->T, m->xyz + 3 * i, q + 3 * i);
    if (nearest_points(t, &t->full, q, n, 1, idx, sorted, NULL, e) < 0)
        goto done;
    swkdd_align_figures *f = &a->figures;
    f->fixed_radius = t->frame.radius;
    f->tolerance = p->tolerance * t->frame.radius;
    double sum = 0.0;
    size_t within = 0;
    for (size_t i = 0; i < n; i++) {
        res[i] = (residual){sorted[i], i};
        sum += sorted[i];
        a->deviations[i] = sqrt(sorted[i]);
        within += a->deviations[i] <= f->tolerance;
        sorted[i] = a->deviations[i];
    }
    qsort(sorted, n, sizeof *sorted, by_value);
    double psi, kept_rms, floor = NOISE_FLOOR * t->frame.radius;
    size_t kept = choose_trim(res, n, p->min_overlap, p->trim_lambda, floor * floor, &psi,
                              &kept_rms);
    f->rms = sqrt(sum / (double)n);
    f->rms_trimmed = kept_rms;
    f->median = quantile(sorted, n, 0.5);
    f->p90 = quantile(sorted, n, 0.9);
    f->rms_rel = f->rms / f->fixed_radius;
    f->rms_trimmed_rel = f->rms_trimmed / f->fixed_radius;
    f->median_rel = f->median / f->fixed_radius;
    f->p90_rel = f->p90 / f->fixed_radius;
    f->overlap = (double)within / (double)n;
    f->trim_fraction = (double)kept / (double)n;
    f->vertices = n;
    rc = 0;
done:
    free(q);
    free(sorted);
    free(idx);
    free(res);
    return rc;
}

static void fill_transform(const align_similarity *T, swkdd_align_figures *f)
{
    memcpy(f->rotation, T->R, sizeof f->rotation);
    f->scale = T->s;
    memcpy(f->translation, T->t, sizeof f->translation);
    for (int i = 0; i < 9; i++)
        f->transform[i] = T->s * T->R[i];
    memcpy(f->transform + 9, T->t, 3 * sizeof *f->transform);
}

swkdd_alignment *swkdd_align(const swkdd_mesh *moving, const swkdd_align_target *fixed,
                             const swkdd_align_params *params, swkdd_error *e)
{
    swkdd_align_params defaults;
    if (!params) {
        swkdd_align_params_init(&defaults);
        params = &defaults;
    }
    if (!fixed)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "alignment target missing"), NULL;
    align_frame fm;
    if (swkdd_align_params_check(params, e) < 0 || check_mesh(moving, "moving", 0, e) < 0 ||
        align_frame_of(moving, "moving", &fm, e) < 0)
        return NULL;
    swkdd_alignment *a = calloc(1, sizeof *a);
    if (!a) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    icp_state best;
    if (search_transform(fixed, moving, &fm, params, &best, e) < 0 ||
        measure(fixed, moving, params, &best, a, e) < 0) {
        swkdd_alignment_free(a);
        return NULL;
    }
    fill_transform(&best.T, &a->figures);
    a->figures.start = best.start;
    a->figures.iterations = best.iterations;
    return a;
}

swkdd_alignment *swkdd_align_meshes(const swkdd_mesh *moving, const swkdd_mesh *fixed,
                                    const swkdd_align_params *params, swkdd_error *e)
{
    swkdd_align_target *t = swkdd_align_target_new(fixed, e);
    if (!t)
        return NULL;
    swkdd_alignment *a = swkdd_align(moving, t, params, e);
    swkdd_align_target_free(t);
    return a;
}

void swkdd_alignment_free(swkdd_alignment *a)
{
    if (!a)
        return;
    free(a->deviations);
    free(a);
}

const swkdd_align_figures *swkdd_alignment_figures(const swkdd_alignment *a)
{
    return &a->figures;
}

const double *swkdd_alignment_deviations(const swkdd_alignment *a, size_t *count)
{
    if (count)
        *count = a->figures.vertices;
    return a->deviations;
}
