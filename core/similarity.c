/*
 * similarity.c — distance and similarity between descriptors (SPEC §8, eqs. 15–16).
 *
 * d = (1/I) sum |p_j - q_j| on z-scored vectors, S = exp(-d). Descriptors computed with
 * different parameters or versions are refused: a number there would mean nothing.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>

void swkdd_zscore(double *v, int n)
{
    if (n <= 0)
        return;
    double mean = 0.0;
    for (int i = 0; i < n; i++)
        mean += v[i];
    mean /= n;
    double var = 0.0;
    for (int i = 0; i < n; i++)
        var += (v[i] - mean) * (v[i] - mean);
    double sd = sqrt(var / n);
    for (int i = 0; i < n; i++)
        v[i] = sd > 0.0 ? (v[i] - mean) / sd : 0.0;
}

double swkdd_vector_distance(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += fabs(a[i] - b[i]);
    return n > 0 ? s / n : 0.0;
}

int swkdd_params_comparable(const swkdd_params *p, const swkdd_params *q, swkdd_error *e)
{
    if (p->k != q->k)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "k differs (%d vs %d)", p->k, q->k);
    if (p->energies != q->energies)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "energies differ (%d vs %d)",
                               p->energies, q->energies);
    if (p->wks_variance != q->wks_variance)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "wks_variance differs (%g vs %g)",
                               p->wks_variance, q->wks_variance);
    if (p->samples != q->samples)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "samples differ (%d vs %d)", p->samples,
                               q->samples);
    if (p->bins != q->bins)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "bins differ (%d vs %d)", p->bins,
                               q->bins);
    if (p->cdf_range != q->cdf_range)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "cdf_range differs (%s vs %s)",
                               swkdd_cdf_range_name(p->cdf_range),
                               swkdd_cdf_range_name(q->cdf_range));
    if (p->laplacian != q->laplacian)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "laplacian differs (%s vs %s)",
                               swkdd_laplacian_name(p->laplacian),
                               swkdd_laplacian_name(q->laplacian));
    if (p->holes != q->holes)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "holes differ (%s vs %s)",
                               swkdd_holes_name(p->holes), swkdd_holes_name(q->holes));
    if (p->fairing != q->fairing)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "fairing differs (%s vs %s)",
                               swkdd_fairing_name(p->fairing), swkdd_fairing_name(q->fairing));
    if (p->spectrum_mass != q->spectrum_mass)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "spectrum_mass differs (%s vs %s)",
                               swkdd_spectrum_mass_name(p->spectrum_mass),
                               swkdd_spectrum_mass_name(q->spectrum_mass));
    return 0;
}

int swkdd_check_comparable(const swkdd_descriptor *a, const swkdd_descriptor *b,
                           swkdd_error *e)
{
    if (a->version != b->version)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "format versions differ (%d vs %d)",
                               a->version, b->version);
    if (swkdd_params_comparable(&a->params, &b->params, e) < 0)
        return -1;
    if (a->bins != b->bins)
        return swkdd_error_set(e, SWKDD_ERR_MISMATCH, "bins differ (%d vs %d)", a->bins, b->bins);
    return 0;
}

int swkdd_compare(const swkdd_descriptor *a, const swkdd_descriptor *b, swkdd_variant v,
                  double *distance, double *similarity, swkdd_error *e)
{
    if ((unsigned)v >= SWKDD_VARIANT_COUNT)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown variant %d", (int)v);
    if (swkdd_check_comparable(a, b, e) < 0)
        return -1;
    int n = a->bins;
    double *x = malloc(2 * (size_t)n * sizeof *x);
    if (!x)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    swkdd_descriptor_comparable(a, v, x);
    swkdd_descriptor_comparable(b, v, x + n);
    double d = swkdd_vector_distance(x, x + n, n);
    free(x);
    if (distance)
        *distance = d;
    if (similarity)
        *similarity = exp(-d);
    return 0;
}
