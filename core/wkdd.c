/*
 * wkdd.c — from the spectral embedding of the samples to wkdd_svd, wkdd_cdf and SWKDD
 * (SPEC §7, paper eqs. 6–14).
 *
 * D is formed from the Gram matrix of the embedding (one dsyrk), z-scored with the
 * sample measure, and summarised two ways: the magnitudes of the eigenvalues of the
 * measure-weighted operator diag(sqrt mu) Dz diag(sqrt mu) (its singular values), and
 * the measure-weighted CDF of the off-diagonal distances. The CDF's thresholds start at
 * distance 0 by default rather than at the closest pair of samples (SPEC's reading, kept
 * as SWKDD_CDF_RANGE_MIN): the closest pair shrinks as samples get denser, so it tied
 * every bin to the mesh's resolution (docs/method.md, docs/benchmarks.md format 1). Because sum mu_a mu_b Dz_ab^2
 * = 1, the singular values lie in [0, 1] and exp() of them cannot overflow.
 */
#include "descriptor_stages.h"

#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* D_ab = |psi_a - psi_b| in the full m x m array (row-major, symmetric). */
static void distance_matrix(const double *psi, int m, int kdim, double *D)
{
    cblas_dsyrk(CblasRowMajor, CblasUpper, CblasNoTrans, m, kdim, 1.0, psi, kdim, 0.0, D, m);
    for (int a = 0; a < m; a++) {
        for (int b = a + 1; b < m; b++) {
            double d2 = D[(size_t)a * m + a] + D[(size_t)b * m + b] - 2.0 * D[(size_t)a * m + b];
            D[(size_t)a * m + b] = d2 > 0.0 ? sqrt(d2) : 0.0;
        }
    }
    for (int a = 0; a < m; a++) {
        D[(size_t)a * m + a] = 0.0;
        for (int b = a + 1; b < m; b++)
            D[(size_t)b * m + a] = D[(size_t)a * m + b];
    }
}

/* Dz = (D - mean) / std with the product measure mu x mu over all pairs; *zero_z is
 * where distance 0 lands, -mean / std. */
static int zscore_with_measure(double *D, int m, const double *mu, double *zero_z,
                               swkdd_error *e)
{
    double mean = 0.0;
    for (int a = 0; a < m; a++) {
        double row = 0.0;
        for (int b = 0; b < m; b++)
            row += mu[b] * D[(size_t)a * m + b];
        mean += mu[a] * row;
    }
    double var = 0.0;
    for (int a = 0; a < m; a++) {
        double row = 0.0;
        for (int b = 0; b < m; b++) {
            double d = D[(size_t)a * m + b] - mean;
            row += mu[b] * d * d;
        }
        var += mu[a] * row;
    }
    double sd = sqrt(var);
    if (!(sd > 0.0) || !isfinite(sd))
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "wave kernel distances do not vary (std %g): degenerate shape",
                               sd);
    for (size_t i = 0; i < (size_t)m * m; i++)
        D[i] = (D[i] - mean) / sd;
    *zero_z = -mean / sd;
    return 0;
}

static int compare_desc(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a < b) - (a > b);
}

/* wkdd_svd: exp of the largest `bins` singular values of diag(sqrt mu) Dz diag(sqrt mu).
 * Uses a scratch copy because dsyevd destroys its input. */
static int singular_values(const double *Dz, int m, const double *mu, int bins, double *svd,
                           swkdd_error *e)
{
    double *K = swkdd_alloc_array((size_t)m * m, sizeof *K);
    double *ev = swkdd_alloc_array((size_t)m, sizeof *ev);
    if (!K || !ev) {
        free(K);
        free(ev);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for the %d x %d kernel", m, m);
    }
    for (int a = 0; a < m; a++) {
        double sa = sqrt(mu[a]);
        for (int b = 0; b < m; b++)
            K[(size_t)a * m + b] = sa * Dz[(size_t)a * m + b] * sqrt(mu[b]);
    }
    lapack_int info = LAPACKE_dsyevd(LAPACK_ROW_MAJOR, 'N', 'U', m, K, m, ev);
    free(K);
    if (info != 0) {
        free(ev);
        return swkdd_error_set(e, SWKDD_ERR_NUMERIC, "dsyevd failed (info %d)", (int)info);
    }
    for (int i = 0; i < m; i++)
        ev[i] = fabs(ev[i]);
    qsort(ev, (size_t)m, sizeof *ev, compare_desc);
    for (int j = 0; j < bins; j++)
        svd[j] = exp(j < m ? ev[j] : 0.0);
    free(ev);
    return 0;
}

/* wkdd_cdf: the measure of off-diagonal pairs with Dz <= t_j, t_j = lo + j (max-lo)/I,
 * lo = the smallest off-diagonal Dz (SPEC §7) or, for SWKDD_CDF_RANGE_ZERO, zero_z, where
 * distance 0 lands. No distance is negative, so no pair falls below zero_z. */
static void distance_cdf(const double *Dz, int m, const double *mu, int bins,
                         swkdd_cdf_range range, double zero_z, double *cdf)
{
    double lo = INFINITY, hi = -INFINITY;
    for (int a = 0; a < m; a++) {
        for (int b = a + 1; b < m; b++) {
            double d = Dz[(size_t)a * m + b];
            lo = fmin(lo, d);
            hi = fmax(hi, d);
        }
    }
    if (range == SWKDD_CDF_RANGE_ZERO)
        lo = fmin(lo, zero_z);
    double step = (hi - lo) / bins;
    for (int j = 0; j < bins; j++)
        cdf[j] = 0.0;
    double total = 0.0;
    for (int a = 0; a < m; a++) {
        for (int b = a + 1; b < m; b++) {
            double d = Dz[(size_t)a * m + b], w = mu[a] * mu[b];
            /* the first j with d <= t_j, rounding corrected against t_j itself */
            int j = step > 0.0 ? (int)ceil((d - lo) / step) - 1 : 0;
            if (j < 0)
                j = 0;
            if (j > bins - 1)
                j = bins - 1;
            while (j > 0 && d <= lo + j * step)
                j--;
            while (j < bins - 1 && d > lo + (j + 1) * step)
                j++;
            cdf[j] += w;
            total += w;
        }
    }
    double run = 0.0;
    for (int j = 0; j < bins; j++) {
        run += cdf[j];
        cdf[j] = total > 0.0 ? run / total : 0.0;
    }
    cdf[bins - 1] = 1.0; /* t_I = max: every pair, exactly */
}

int swkdd_wkdd_vectors(const double *psi, int m, int kdim, const double *mu, int bins,
                       swkdd_cdf_range range, double *swkdd, double *cdf, double *svd,
                       swkdd_error *e)
{
    if (m < 3)
        return swkdd_error_set(e, SWKDD_ERR_MESH, "%d sample points: need at least 3", m);
    double *D = swkdd_alloc_array((size_t)m * m, sizeof *D);
    if (!D)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %d x %d distances", m, m);
    distance_matrix(psi, m, kdim, D);
    double zero_z = 0.0;
    int rc = zscore_with_measure(D, m, mu, &zero_z, e);
    if (rc == 0)
        rc = singular_values(D, m, mu, bins, svd, e);
    if (rc == 0) {
        distance_cdf(D, m, mu, bins, range, zero_z, cdf);
        for (int j = 0; j < bins; j++)
            swkdd[j] = svd[j] * cdf[j];
        swkdd_zscore(swkdd, bins);
    }
    free(D);
    return rc;
}
