/*
 * eigs_dense.c — the dense oracle: all eigenpairs of L phi = lambda M phi by LAPACK's
 * divide-and-conquer generalized solver (dsygvd), keeping the k smallest.
 *
 * O(n^3) time and 2 n^2 doubles of memory, so only for small meshes (swkdd_eigs uses it
 * below SWKDD_DENSE_MAX_N vertices) and as the reference the sparse solvers are tested
 * against. dsygvd returns ascending eigenvalues and B-orthonormal vectors (Z' M Z = I),
 * exactly the contract of the sparse paths.
 */
#include "spectral.h"

#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

int swkdd_eigs_dense(const swkdd_csc *L, const double *mass, int k, double *evals,
                     double *evecs, swkdd_eigs_info *info, swkdd_error *error)
{
    int n = L->n;
    if (k < 1 || n < k + 2)
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "%d vertices: k = %d eigenpairs need at least %d", n, k, k + 2);
    if (n > SWKDD_DENSE_LIMIT_N)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT,
                               "dense eigensolver refuses %d vertices (limit %d)", n,
                               SWKDD_DENSE_LIMIT_N);
    size_t nn = (size_t)n * (size_t)n;
    double *a = swkdd_calloc_array(nn, sizeof *a);
    double *b = swkdd_calloc_array(nn, sizeof *b);
    double *w = swkdd_alloc_array((size_t)n, sizeof *w);
    if (!a || !b || !w) {
        free(a);
        free(b);
        free(w);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for a dense %d x %d problem",
                               n, n);
    }
    /* Column-major upper triangle, which is what the CSC holds. */
    for (int j = 0; j < n; j++) {
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            a[L->rowind[p] + (size_t)j * n] = L->val[p];
        b[j + (size_t)j * n] = mass[j];
    }
    lapack_int rc = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'U', n, a, n, b, n, w);
    if (rc != 0) {
        free(a);
        free(b);
        free(w);
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "dsygvd failed (info %d)", (int)rc);
    }
    memcpy(evals, w, (size_t)k * sizeof *evals);
    memcpy(evecs, a, (size_t)n * k * sizeof *evecs);
    free(a);
    free(b);
    free(w);
    /* M's conditioning blurs light vertices */
    if (swkdd_eigs_polish(L, mass, k, evals, evecs) < 0)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory (eigenvector polish)");
    swkdd_eigs_fix_signs(n, k, evecs);
    if (info) {
        info->solves = 0;
        info->iterations = 0;
        info->method = "dense-dsygvd";
        if (swkdd_eigs_residual(L, mass, k, evals, evecs, &info->max_residual) < 0)
            return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory (eigenpair residuals)");
    }
    return 0;
}
