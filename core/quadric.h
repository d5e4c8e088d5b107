/*
 * quadric.h — the error quadrics of Garland & Heckbert (1997), for core/simplify.c.
 *
 * A quadric is the symmetric 4x4 matrix Q = sum w (n, d)(n, d)^T of weighted planes
 * n.x + d = 0; v^T Q v with v = (x, 1) is the weighted sum of squared distances of x to
 * those planes. Only the 10 distinct entries are stored. Header only: these are small
 * and called in the innermost loop.
 */
#ifndef SWKDD_QUADRIC_H
#define SWKDD_QUADRIC_H

#include <math.h>

/* a00 a01 a02 a03 a11 a12 a13 a22 a23 a33 */
typedef struct {
    double a[10];
} swkdd_quadric;

/* Below this relative determinant the 3x3 system is treated as singular. */
#define QUADRIC_SINGULAR 1e-10

static inline void quadric_add_plane(swkdd_quadric *q, const double n[3], double d,
                                     double w)
{
    q->a[0] += w * n[0] * n[0];
    q->a[1] += w * n[0] * n[1];
    q->a[2] += w * n[0] * n[2];
    q->a[3] += w * n[0] * d;
    q->a[4] += w * n[1] * n[1];
    q->a[5] += w * n[1] * n[2];
    q->a[6] += w * n[1] * d;
    q->a[7] += w * n[2] * n[2];
    q->a[8] += w * n[2] * d;
    q->a[9] += w * d * d;
}

static inline void quadric_sum(swkdd_quadric *out, const swkdd_quadric *x,
                               const swkdd_quadric *y)
{
    for (int i = 0; i < 10; i++)
        out->a[i] = x->a[i] + y->a[i];
}

static inline void quadric_accumulate(swkdd_quadric *q, const swkdd_quadric *x)
{
    for (int i = 0; i < 10; i++)
        q->a[i] += x->a[i];
}

/* v^T Q v for v = (p, 1). */
static inline double quadric_error(const swkdd_quadric *q, const double p[3])
{
    const double *a = q->a;
    double x = p[0], y = p[1], z = p[2];
    return a[0] * x * x + 2 * a[1] * x * y + 2 * a[2] * x * z + 2 * a[3] * x +
           a[4] * y * y + 2 * a[5] * y * z + 2 * a[6] * y + a[7] * z * z + 2 * a[8] * z +
           a[9];
}

/* The minimiser of the error: solves A x = -b (A the 3x3 block, b the last column) by
 * the adjugate. Returns 0 if A is too close to singular relative to its size. */
static inline int quadric_optimum(const swkdd_quadric *q, double x[3])
{
    const double *a = q->a;
    double c00 = a[4] * a[7] - a[5] * a[5];
    double c01 = a[2] * a[5] - a[1] * a[7];
    double c02 = a[1] * a[5] - a[2] * a[4];
    double c11 = a[0] * a[7] - a[2] * a[2];
    double c12 = a[1] * a[2] - a[0] * a[5];
    double c22 = a[0] * a[4] - a[1] * a[1];
    double det = a[0] * c00 + a[1] * c01 + a[2] * c02;
    double trace = a[0] + a[4] + a[7];
    if (!(trace > 0.0) || !(fabs(det) > QUADRIC_SINGULAR * trace * trace * trace))
        return 0;
    double b0 = -a[3], b1 = -a[6], b2 = -a[8];
    x[0] = (c00 * b0 + c01 * b1 + c02 * b2) / det;
    x[1] = (c01 * b0 + c11 * b1 + c12 * b2) / det;
    x[2] = (c02 * b0 + c12 * b1 + c22 * b2) / det;
    return isfinite(x[0]) && isfinite(x[1]) && isfinite(x[2]);
}

/* The minimiser on the segment p + t (r - p), t in [0, 1]: the error is quadratic in t. */
static inline double quadric_segment_optimum(const swkdd_quadric *q, const double p[3],
                                             const double r[3], double x[3])
{
    const double *a = q->a;
    double d[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    double ad[3] = {a[0] * d[0] + a[1] * d[1] + a[2] * d[2],
                    a[1] * d[0] + a[4] * d[1] + a[5] * d[2],
                    a[2] * d[0] + a[5] * d[1] + a[7] * d[2]};
    double dad = d[0] * ad[0] + d[1] * ad[1] + d[2] * ad[2];
    /* gradient term d^T (A p + b) */
    double g = d[0] * (a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + a[3]) +
               d[1] * (a[1] * p[0] + a[4] * p[1] + a[5] * p[2] + a[6]) +
               d[2] * (a[2] * p[0] + a[5] * p[1] + a[7] * p[2] + a[8]);
    double t;
    if (dad > 0.0) {
        t = -g / dad;
        t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    } else {
        t = quadric_error(q, r) < quadric_error(q, p) ? 1.0 : 0.0;
    }
    for (int k = 0; k < 3; k++)
        x[k] = p[k] + t * d[k];
    return quadric_error(q, x);
}

#endif
