/*
 * simplify_check.c — may this edge collapse happen? (for core/simplify.c)
 *
 * A collapse that pinches the surface, closes a hole, folds a triangle over or leaves a
 * sliver makes the Laplacian of the result wrong in ways no cost function sees, so each
 * collapse the heap proposes is checked here first: topology by the link condition,
 * geometry by the normals and shapes of the triangles that move.
 */
#include "simplify_internal.h"

#include <math.h>

/* A collapse may turn a face normal by at most this much (cosine): ~90 degrees. */
#define MIN_NORMAL_COSINE 0.0
/* A collapse may not create a face of quality below this unless the worst face it
 * touches is already worse (quality 1 = equilateral, 0 = degenerate). */
#define MIN_QUALITY 0.1
/* New faces whose area is below this fraction of the old one are degenerate. */
#define MIN_AREA_RATIO 1e-12

static void face_normal(const double *a, const double *b, const double *c, double n[3])
{
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

static double dot3(const double *x, const double *y)
{
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

static double dist2(const double *x, const double *y)
{
    double d[3] = {x[0] - y[0], x[1] - y[1], x[2] - y[2]};
    return dot3(d, d);
}

/* 4 sqrt(3) area / sum of squared edges, from the unnormalised normal n. */
static double quality(const double *a, const double *b, const double *c, const double *n)
{
    double l = dist2(a, b) + dist2(b, c) + dist2(c, a);
    return l > 0.0 ? 2.0 * sqrt(3.0) * sqrt(dot3(n, n)) / l : 0.0;
}

int swkdd_simplify_shared_faces(const swkdd_simplifier *s, uint32_t a, uint32_t with,
                                uint32_t opp[2])
{
    int n = 0;
    FOR_CORNERS(s, a, c) {
        if (s->dead[c / 3] || !simplify_face_has(s, c / 3, with))
            continue;
        uint32_t x, y;
        simplify_others(s, c, &x, &y);
        if (n < 2)
            opp[n] = x == with ? y : x;
        n++;
    }
    return n;
}

/* Live faces around v that contain x and y. */
static int faces_with(const swkdd_simplifier *s, uint32_t v, uint32_t x, uint32_t y)
{
    int n = 0;
    FOR_CORNERS(s, v, c) {
        n += !s->dead[c / 3] && simplify_face_has(s, c / 3, x) &&
             simplify_face_has(s, c / 3, y);
    }
    return n;
}

/* Sets mark[w] = stamp for the neighbours of v, and asks for their positions, which the
 * geometry check reads next. */
static void mark_neighbours(swkdd_simplifier *s, uint32_t v, uint32_t stamp)
{
    FOR_CORNERS(s, v, c) {
        if (s->dead[c / 3])
            continue;
        uint32_t x, y;
        simplify_others(s, c, &x, &y);
        s->mark[x] = stamp;
        s->mark[y] = stamp;
        __builtin_prefetch(simplify_pos(s, x));
        __builtin_prefetch(simplify_pos(s, y));
    }
}

/* The link condition of a triangulated surface (Dey, Edelsbrunner et al. 1999) with a
 * virtual vertex joined to every boundary vertex: the common neighbours of a and b must
 * be exactly the vertices opposite the edge, and no triangle over the edge's link may
 * exist on both sides. This refuses pinches, closing holes and flattened tetrahedra. */
static int link_condition_holds(swkdd_simplifier *s, uint32_t a, uint32_t b, int nshared,
                                const uint32_t opp[2])
{
    int a_bnd = (s->flag[a] & SIMPLIFY_BOUNDARY) != 0;
    int b_bnd = (s->flag[b] & SIMPLIFY_BOUNDARY) != 0;
    if (a_bnd && b_bnd && nshared == 2)
        return 0; /* an inner edge between two boundary points: would pinch */
    uint32_t first = simplify_stamp(s), second = ++s->stamp;
    mark_neighbours(s, a, first);
    int common = 0;
    FOR_CORNERS(s, b, c) {
        if (s->dead[c / 3])
            continue;
        uint32_t xy[2];
        simplify_others(s, c, &xy[0], &xy[1]);
        __builtin_prefetch(simplify_pos(s, xy[0])); /* for the geometry check */
        __builtin_prefetch(simplify_pos(s, xy[1]));
        for (int k = 0; k < 2; k++)
            if (xy[k] != a && s->mark[xy[k]] == first) {
                s->mark[xy[k]] = second;
                common++;
            }
    }
    if (common != nshared)
        return 0;
    if (nshared == 2) /* faces (a, o1, o2) and (b, o1, o2) both present: a tetrahedron */
        return !(faces_with(s, a, opp[0], opp[1]) && faces_with(s, b, opp[0], opp[1]));
    /* Boundary edge: its triangle must not have all three sides on the boundary. */
    return !(faces_with(s, a, opp[0], a) == 1 && faces_with(s, b, opp[0], b) == 1);
}

/* Normals and shapes of the faces that move with v -> p (those not containing `other`). */
static int geometry_ok_around(const swkdd_simplifier *s, uint32_t v, uint32_t other,
                              const double *p, double *worst_old, double *worst_new)
{
    FOR_CORNERS(s, v, c) {
        uint32_t f = c / 3;
        if (s->dead[f] || simplify_face_has(s, f, other))
            continue;
        uint32_t x, y;
        simplify_others(s, c, &x, &y);
        const double *px = simplify_pos(s, x), *py = simplify_pos(s, y);
        double n0[3], n1[3];
        face_normal(simplify_pos(s, v), px, py, n0);
        face_normal(p, px, py, n1);
        double l0 = dot3(n0, n0), l1 = dot3(n1, n1);
        if (!(l1 > MIN_AREA_RATIO * MIN_AREA_RATIO * l0) ||
            dot3(n0, n1) <= MIN_NORMAL_COSINE * sqrt(l0 * l1))
            return 0;
        double q0 = quality(simplify_pos(s, v), px, py, n0), q1 = quality(p, px, py, n1);
        if (q0 < *worst_old)
            *worst_old = q0;
        if (q1 < *worst_new)
            *worst_new = q1;
    }
    return 1;
}

int swkdd_simplify_collapse_allowed(swkdd_simplifier *s, const swkdd_collapse *c,
                                    const double p[3], uint32_t opp[2])
{
    opp[0] = opp[1] = SIMPLIFY_NONE;
    int nshared = swkdd_simplify_shared_faces(s, c->a, c->b, opp);
    if (nshared < 1 || nshared > 2)
        return 0;
    if (!link_condition_holds(s, c->a, c->b, nshared, opp))
        return 0;
    double worst_old = 1.0, worst_new = 1.0;
    if (!geometry_ok_around(s, c->a, c->b, p, &worst_old, &worst_new) ||
        !geometry_ok_around(s, c->b, c->a, p, &worst_old, &worst_new))
        return 0;
    return worst_new >= MIN_QUALITY || worst_new >= worst_old;
}
