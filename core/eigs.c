/*
 * eigs.c — choosing the eigensolver, and what every solver's output goes through: the
 * shift, the deterministic sign convention and the residual check.
 *
 * swkdd_eigs uses the dense oracle for small meshes (below SWKDD_DENSE_MAX_N vertices
 * LAPACK on the full matrices is both simplest and fast) and the block shift-invert
 * Lanczos otherwise (eigs_block.c; ARPACK in eigs_sparse.c is the slower, serialised
 * reference). It then refuses results whose residual shows the solve went wrong, so a bad
 * factorisation becomes an error rather than a plausible-looking descriptor.
 */
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

double swkdd_eigs_shift(const double *mass, int n)
{
    double total = 0.0;
    for (int i = 0; i < n; i++)
        total += mass[i];
    return -SWKDD_SHIFT_REL * 4.0 * M_PI / (total > 0.0 ? total : 1.0);
}

void swkdd_eigs_fix_signs(int n, int k, double *evecs)
{
    for (int j = 0; j < k; j++) {
        double *v = evecs + (size_t)j * n, best = 0.0;
        int at = 0;
        for (int i = 0; i < n; i++)
            if (fabs(v[i]) > best) {
                best = fabs(v[i]);
                at = i;
            }
        if (v[at] < 0.0)
            for (int i = 0; i < n; i++)
                v[i] = -v[i];
    }
}

double swkdd_eigs_residual(const swkdd_csc *L, const double *mass, int k,
                           const double *evals, const double *evecs)
{
    int n = L->n;
    double *r = malloc((size_t)n * sizeof *r), worst = 0.0;
    if (!r)
        return NAN;
    for (int j = 0; j < k; j++) {
        const double *v = evecs + (size_t)j * n;
        swkdd_csc_symv(L, v, r);
        double sum = 0.0;
        for (int i = 0; i < n; i++) {
            double ri = r[i] - evals[j] * mass[i] * v[i];
            sum += ri * ri / mass[i];
        }
        double rel = sqrt(sum) / fmax(1.0, fabs(evals[j]));
        if (!(rel <= worst)) /* NaN propagates */
            worst = rel;
    }
    free(r);
    return worst;
}

int swkdd_eigs(const swkdd_csc *L, const double *mass, int k, double *evals, double *evecs,
               swkdd_eigs_info *info, swkdd_error *error)
{
    int n = L->n;
    if (k < 1 || n < k + 2)
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "%d usable vertices: k = %d eigenpairs need at least %d", n, k,
                               k + 2);
    swkdd_eigs_info local;
    if (!info)
        info = &local;
    memset(info, 0, sizeof *info);
    int rc = n <= SWKDD_DENSE_MAX_N
                 ? swkdd_eigs_dense(L, mass, k, evals, evecs, info, error)
                 : swkdd_eigs_block(L, mass, k, evals, evecs, info, error);
    if (rc < 0)
        return rc;
    if (!(info->max_residual <= SWKDD_RESIDUAL_MAX))
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                               "eigensolver (%s) residual %.3g exceeds %.1g", info->method,
                               info->max_residual, SWKDD_RESIDUAL_MAX);
    return 0;
}
