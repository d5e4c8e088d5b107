/*
 * align_geom.c — the closed forms of the alignment (see align_internal.h): a mesh's
 * frame, the Umeyama similarity fit, the closest point of a triangle and the cube's
 * rotations. Every sum is taken about a mean first (two passes), so that an exact copy
 * gives its transform back to rounding.
 */
#include "align_internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double det3(const double *a)
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}

/* A third of each incident triangle's area per vertex; NULL weights if there is none. */
static double *vertex_weights(const swkdd_mesh *m, swkdd_error *e)
{
    double *w = swkdd_calloc_array(m->nv, sizeof *w);
    if (!w) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu vertex weights", m->nv);
        return NULL;
    }
    double total = 0.0;
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        const double *a = m->xyz + 3 * (size_t)t[0], *b = m->xyz + 3 * (size_t)t[1],
                     *c = m->xyz + 3 * (size_t)t[2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                       u[0] * v[1] - u[1] * v[0]};
        double third = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) / 6.0;
        for (int k = 0; k < 3; k++)
            w[t[k]] += third;
        total += 3.0 * third;
    }
    if (!(total > 0.0) || !isfinite(total))
        for (size_t i = 0; i < m->nv; i++)
            w[i] = 1.0;
    return w;
}

/* Columns of `axes` from dsyev's ascending eigenvectors: largest first, each with its
 * largest entry positive, the last flipped if needed so that det = +1. */
static void proper_axes(const double *evec, double *axes)
{
    for (int c = 0; c < 3; c++) {
        int src = 2 - c, big = 0;
        for (int r = 1; r < 3; r++)
            if (fabs(evec[3 * r + src]) > fabs(evec[3 * big + src]))
                big = r;
        double sign = evec[3 * big + src] < 0.0 ? -1.0 : 1.0;
        for (int r = 0; r < 3; r++)
            axes[3 * r + c] = sign * evec[3 * r + src];
    }
    if (det3(axes) < 0.0)
        for (int r = 0; r < 3; r++)
            axes[3 * r + 2] = -axes[3 * r + 2];
}

int align_frame_of(const swkdd_mesh *m, const char *role, align_frame *f, swkdd_error *e)
{
    for (size_t i = 0; i < 3 * m->nv; i++)
        if (!isfinite(m->xyz[i]))
            return swkdd_error_set(e, SWKDD_ERR_MESH,
                                   "%s mesh: vertex %zu has a non-finite coordinate", role,
                                   i / 3);
    double *w = vertex_weights(m, e);
    if (!w)
        return -1;
    double sw = 0.0, c[3] = {0, 0, 0}, cov[9] = {0};
    for (size_t i = 0; i < m->nv; i++) {
        sw += w[i];
        for (int k = 0; k < 3; k++)
            c[k] += w[i] * m->xyz[3 * i + k];
    }
    for (int k = 0; k < 3; k++)
        c[k] /= sw;
    for (size_t i = 0; i < m->nv; i++) {
        double d[3] = {m->xyz[3 * i] - c[0], m->xyz[3 * i + 1] - c[1], m->xyz[3 * i + 2] - c[2]};
        for (int r = 0; r < 3; r++)
            for (int k = 0; k < 3; k++)
                cov[3 * r + k] += w[i] * d[r] * d[k] / sw;
    }
    free(w);
    double radius = sqrt(cov[0] + cov[4] + cov[8]);
    double scale = fmax(fmax(fabs(c[0]), fabs(c[1])), fabs(c[2]));
    if (!(radius > 1e-12 * fmax(scale, 1e-300)) || !isfinite(radius))
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "%s mesh: all %zu vertices are at one point (no extent to "
                               "align)", role, m->nv);
    double evec[9], eval[3];
    memcpy(evec, cov, sizeof evec);
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 3, evec, 3, eval) != 0)
        return swkdd_error_set(e, SWKDD_ERR_NUMERIC, "%s mesh: principal axes failed", role);
    memcpy(f->centroid, c, sizeof c);
    f->radius = radius;
    proper_axes(evec, f->axes);
    return 0;
}

void align_apply(const align_similarity *T, const double *x, double *out)
{
    for (int r = 0; r < 3; r++)
        out[r] = T->s * (T->R[3 * r] * x[0] + T->R[3 * r + 1] * x[1] + T->R[3 * r + 2] * x[2]) +
                 T->t[r];
}

static const double *pick(const double *x, const size_t *sel, size_t i)
{
    return x + 3 * (sel ? sel[i] : i);
}

int align_umeyama(const double *x, const size_t *sel, const double *y, size_t n,
                  double fixed_scale, align_similarity *T)
{
    if (n < 3)
        return -1;
    double mx[3] = {0, 0, 0}, my[3] = {0, 0, 0};
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            mx[k] += pick(x, sel, i)[k];
            my[k] += y[3 * i + k];
        }
    for (int k = 0; k < 3; k++) {
        mx[k] /= (double)n;
        my[k] /= (double)n;
    }
    double S[9] = {0}, var_x = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double *p = pick(x, sel, i);
        double a[3] = {p[0] - mx[0], p[1] - mx[1], p[2] - mx[2]};
        double b[3] = {y[3 * i] - my[0], y[3 * i + 1] - my[1], y[3 * i + 2] - my[2]};
        var_x += a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                S[3 * r + c] += b[r] * a[c];
    }
    if (!(var_x > 0.0) || !isfinite(var_x))
        return -1;
    double U[9], VT[9], d[3], superb[2];
    if (LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'A', 3, 3, S, 3, d, U, 3, VT, 3, superb) != 0)
        return -1;
    double sign = det3(U) * det3(VT) < 0.0 ? -1.0 : 1.0;
    align_similarity out;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            out.R[3 * r + c] = U[3 * r] * VT[c] + U[3 * r + 1] * VT[3 + c] +
                               sign * U[3 * r + 2] * VT[6 + c];
    out.s = fixed_scale > 0.0 ? fixed_scale : (d[0] + d[1] + sign * d[2]) / var_x;
    if (!(out.s > 0.0) || !isfinite(out.s))
        return -1;
    for (int r = 0; r < 3; r++)
        out.t[r] = my[r] - out.s * (out.R[3 * r] * mx[0] + out.R[3 * r + 1] * mx[1] +
                                    out.R[3 * r + 2] * mx[2]);
    *T = out;
    return 0;
}

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void combine(const double *a, const double *ab, double v, const double *ac, double w,
                    double *out)
{
    for (int k = 0; k < 3; k++)
        out[k] = a[k] + v * ab[k] + w * ac[k];
}

double align_point_triangle(const double *p, const double *a, const double *b,
                            const double *c, double *q)
{
    double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double ac[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    double bp[3] = {p[0] - b[0], p[1] - b[1], p[2] - b[2]};
    double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    double cp[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d1 <= 0.0 && d2 <= 0.0)
        memcpy(q, a, 3 * sizeof *q);
    else if (d3 >= 0.0 && d4 <= d3)
        memcpy(q, b, 3 * sizeof *q);
    else if (d6 >= 0.0 && d5 <= d6)
        memcpy(q, c, 3 * sizeof *q);
    else if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
        combine(a, ab, d1 / (d1 - d3), ac, 0.0, q);
    else if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
        combine(a, ab, 0.0, ac, d2 / (d2 - d6), q);
    else if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
    } else {
        double denom = va + vb + vc;
        if (!(denom > 0.0)) /* a degenerate triangle: its first corner */
            memcpy(q, a, 3 * sizeof *q);
        else
            combine(a, ab, vb / denom, ac, vc / denom, q);
    }
    double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    return dot3(d, d);
}

void align_cube_rotation(int index, double R[9])
{
    static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                    {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int found = 0;
    for (int p = 0; p < 6; p++)
        for (int signs = 0; signs < 8; signs++) {
            memset(R, 0, 9 * sizeof *R);
            for (int r = 0; r < 3; r++)
                R[3 * r + perms[p][r]] = (signs >> r) & 1 ? -1.0 : 1.0;
            if (det3(R) > 0.0 && found++ == index)
                return;
        }
}
