/*
 * spectrum.c — the spectrum variant: the normalised Laplace-Beltrami spectrum as one
 * bins-long vector (ShapeDNA, Reuter et al. 2006, read the way SPEC §8 reads vectors).
 *
 * From the k eigenvalues of the area-1 surface (SPEC §2-4): drop the zero mode(s) as
 * SPEC §5 does and take l_i = log lambda_i over the K kept ones. Entry j is l_j, one mode
 * per entry, for the first bins modes (j = 0 .. bins - 1; format 7). Only when fewer than
 * bins modes are kept is l resampled, at t_j = j (K - 1) / (bins - 1) by linear
 * interpolation, so that every mode is still read. Then z-score (population std) and
 * multiply by SWKDD_SPECTRUM_SCALE.
 *
 * Why one mode per entry: formats 2 to 6 resampled the K = 99 kept modes of k = 100 at 64
 * points. Points 1.55 modes apart read a mode that falls on one fully and the modes between
 * two by interpolation, so the distance weighed the modes unevenly, by where they fell
 * on the grid: a mode half-way between two points weighed 0.45 of one on a point
 * (aliasing).
 * The modes are what the eigensolver measures; the vector should read each as it is. On
 * make bench-accuracy any vector of the first N modes, N = 40 to 99, finds 598-600 of 616
 * copies first, where the 64 interpolated points found 595; this one (N = 64) finds 599,
 * with ROC AUC 0.985 against 0.981. The modes above 64 are the ones a coarse mesh resolves
 * least (docs/benchmarks.md "Why one mode per entry").
 *
 * The z-score removes the level and the spread of the log spectrum, which Weyl's law fixes
 * for every surface of area 1 (lambda_i ~ 4 pi i), so what is left is how this shape's
 * spectrum departs from it.
 * Eigenvalues barely move under cuts, holes, noise and remeshing (docs/benchmarks.md,
 * format 2), where the wave-kernel distance distribution follows its most extreme
 * pairs; that is why this vector ranks by shape.
 *
 * Which eigenvalues (params->spectrum_mass): LUMPED reads the eigenvalues as solved, so
 * the vector is a function of the stored eigenvalues and is recomputed from them, bit for
 * bit. MIXED (the default) reads, for each eigenpair, its Rayleigh quotient under the
 * mixed mass matrix M_x = (M_l + M_c) / 2, the average of the lumped mass M_l the solver
 * used (SPEC §3) and the consistent linear-element mass M_c (per triangle of area A,
 * A/12 [2 1 1; 1 2 1; 1 1 2]): lambda_x = x'L x / x'M_x x = lambda x'M_l x / x'M_x x.
 * Why: linear elements with M_c overestimate an eigenvalue and with M_l underestimate it,
 * by errors of the same leading order O(lambda^2 h^2) and opposite sign, which the
 * average cancels (Marfurt 1984, Geophysics 49(5); checked in tests/test_spectrum_mass.c
 * against the sphere's l(l+1) and the square's pi^2 (a^2 + b^2)). The top of a 100-mode
 * spectrum has lambda h^2 of order 1 on a mesh of a few thousand vertices, so with M_l
 * alone a decimated copy of a skull drifts away from its source; with M_x it does not
 * (docs/benchmarks.md "The mass of the spectrum"). The quotient with the lumped eigenvector is the
 * mixed problem's eigenvalue to second order in the eigenvector's change (a Rayleigh
 * quotient), so no second solve is needed: one pass over the triangles per eigenpair.
 * Units: eigenvalues of the area-1 surface, as SPEC §2-4 has them.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>

int swkdd_spectrum_vector(const double *evals, int k, int bins, double *out, swkdd_error *e)
{
    int first = swkdd_first_nonzero_mode(evals, k), kept = k - first;
    if (kept < 2 || bins < 2)
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "%d non-zero eigenvalues: the spectrum needs at least 2", kept);
    for (int i = first; i < k; i++)
        if (!(evals[i] > 0.0) || !isfinite(evals[i]) || (i > first && evals[i] < evals[i - 1]))
            return swkdd_error_set(e, SWKDD_ERR_USAGE,
                                   "eigenvalue %d (%g) is not positive and ascending", i + 1,
                                   evals[i]);
    const double *l = evals + first;
    int read = kept < bins ? kept : bins; /* the modes the vector reads */
    for (int j = 0; j < bins; j++) {
        double t = (double)j * (read - 1) / (bins - 1); /* = j when read = bins */
        int i = (int)t;
        if (i >= kept - 1)
            i = kept - 2;
        double f = t - i;
        out[j] = (1.0 - f) * log(l[i]) + f * log(l[i + 1]);
    }
    swkdd_zscore(out, bins);
    for (int j = 0; j < bins; j++)
        out[j] *= SWKDD_SPECTRUM_SCALE;
    return 0;
}

/* x'M_c x over the triangles, for the consistent mass A/12 [2 1 1; 1 2 1; 1 1 2]. */
static double consistent_norm(const swkdd_mesh *m, const double *area, const double *x)
{
    double s = 0.0;
    for (size_t t = 0; t < m->nf; t++) {
        const uint32_t *f = m->tri + 3 * t;
        double a = x[f[0]], b = x[f[1]], c = x[f[2]];
        s += area[t] / 6.0 * (a * a + b * b + c * c + a * b + b * c + c * a);
    }
    return s;
}

int swkdd_mixed_mass_eigenvalues(const swkdd_mesh *m, const double *mass, const double *evals,
                                 const double *evecs, int k, double *out, swkdd_error *e)
{
    size_t n = m->nv;
    double *area = swkdd_alloc_array(m->nf > 0 ? m->nf : 1, sizeof *area);
    if (!area)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %zu faces", m->nf);
    swkdd_mesh_area(m, area);
    for (int i = 0; i < k; i++) {
        const double *x = evecs + (size_t)i * n;
        double lumped = 0.0;
        for (size_t v = 0; v < n; v++)
            lumped += mass[v] * x[v] * x[v];
        double mixed = 0.5 * (lumped + consistent_norm(m, area, x));
        out[i] = mixed > 0.0 ? evals[i] * lumped / mixed : evals[i];
    }
    free(area);
    /* The quotients are estimates of ascending eigenvalues, not always in order where two
     * are close: sort them (insertion sort, k is small and nearly sorted). */
    for (int i = 1; i < k; i++) {
        double v = out[i];
        int j = i - 1;
        for (; j >= 0 && out[j] > v; j--)
            out[j + 1] = out[j];
        out[j + 1] = v;
    }
    return 0;
}
