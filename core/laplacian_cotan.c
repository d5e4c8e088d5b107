/*
 * laplacian_cotan.c — the cotangent Laplacian and lumped mass on the mesh as given, and
 * the triangle formulas both operators share.
 *
 * L_ij = -(cot alpha_ij + cot beta_ij) / 2 summed over the faces at edge ij (one term on
 * a boundary edge: natural Neumann condition; j terms on a non-manifold edge with j
 * faces), diagonal = minus the row sum. M_ii = one third of the incident face areas.
 *
 * Degenerate geometry never yields NaN or Inf: a face with a repeated vertex is skipped
 * (it has no area and no angles), and corner cotangents use a floored common denominator
 * (see SWKDD_COT_EPS in spectral.h), which scales a near-degenerate face's element matrix
 * down instead of distorting it, so L stays positive semidefinite. Such faces can still
 * give negative edge weights; the intrinsic operator is the cure for that.
 */
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Kahan's stable Heron formula for side lengths; 0 when rounding breaks the triangle
 * inequality (a flat triangle). */
static double heron_area(double a, double b, double c)
{
    double t;
    if (a < b) { t = a; a = b; b = t; }
    if (b < c) { t = b; b = c; c = t; }
    if (a < b) { t = a; a = b; b = t; }
    double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    return p > 0.0 ? 0.25 * sqrt(p) : 0.0;
}

double swkdd_triangle_cots(double a, double b, double c, double cot[3])
{
    double area = heron_area(a, b, c);
    double lmax = fmax(a, fmax(b, c));
    double den = fmax(4.0 * area, 2.0 * SWKDD_COT_EPS * lmax * lmax);
    double a2 = a * a, b2 = b * b, c2 = c * c;
    if (!(den > 0.0)) { /* all three lengths zero: no angles at all */
        cot[0] = cot[1] = cot[2] = 0.0;
        return 0.0;
    }
    cot[0] = (b2 + c2 - a2) / den;
    cot[1] = (c2 + a2 - b2) / den;
    cot[2] = (a2 + b2 - c2) / den;
    return area;
}

static void sub3(const double *p, const double *q, double *d)
{
    d[0] = p[0] - q[0];
    d[1] = p[1] - q[1];
    d[2] = p[2] - q[2];
}

static double dot3(const double *u, const double *v)
{
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

/* Corner cotangents of one embedded triangle from vectors (more accurate than lengths
 * for needles); returns its area. cot[c] belongs to corner c, facing the opposite edge. */
static double face_cots(const double *x0, const double *x1, const double *x2, double cot[3])
{
    double e0[3], e1[3], e2[3]; /* e_c is the edge opposite corner c */
    sub3(x2, x1, e0);
    sub3(x0, x2, e1);
    sub3(x1, x0, e2);
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    double twice_area = sqrt(dot3(n, n));
    double lmax2 = fmax(dot3(e0, e0), fmax(dot3(e1, e1), dot3(e2, e2)));
    double den = fmax(twice_area, SWKDD_COT_EPS * lmax2);
    if (!(den > 0.0)) {
        cot[0] = cot[1] = cot[2] = 0.0;
        return 0.0;
    }
    /* The angle at corner c is between the two edges leaving it: -e_{c+1} and e_{c+2}. */
    cot[0] = -dot3(e1, e2) / den;
    cot[1] = -dot3(e2, e0) / den;
    cot[2] = -dot3(e0, e1) / den;
    return 0.5 * twice_area;
}

int swkdd_laplacian_cotan(const swkdd_mesh *mesh, swkdd_csc *L, double *mass,
                          swkdd_error *error)
{
    int n = (int)mesh->nv;
    size_t cap = 3 * mesh->nf;
    int *row = swkdd_alloc_array(cap, sizeof *row);
    int *col = swkdd_alloc_array(cap, sizeof *col);
    double *val = swkdd_alloc_array(cap, sizeof *val);
    if (!row || !col || !val) {
        free(row);
        free(col);
        free(val);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the Laplacian");
    }
    memset(mass, 0, (size_t)n * sizeof *mass);
    size_t count = 0;
    for (size_t f = 0; f < mesh->nf; f++) {
        const uint32_t *t = mesh->tri + 3 * f;
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
            continue;
        double cot[3];
        double area = face_cots(mesh->xyz + 3 * (size_t)t[0], mesh->xyz + 3 * (size_t)t[1],
                                mesh->xyz + 3 * (size_t)t[2], cot);
        for (int c = 0; c < 3; c++) {
            int i = (int)t[(c + 1) % 3], j = (int)t[(c + 2) % 3];
            row[count] = i < j ? i : j;
            col[count] = i < j ? j : i;
            val[count] = -0.5 * cot[c];
            count++;
            mass[t[c]] += area / 3.0;
        }
    }
    int rc = swkdd_csc_from_offdiag(n, count, row, col, val, L, error);
    free(row);
    free(col);
    free(val);
    if (rc == 0)
        swkdd_mass_floor(mass, n);
    return rc;
}
