/*
 * descriptor.c — the descriptor object: allocation, accessors, rebuilding from stored
 * parts, and the comparable (z-scored) form of each variant.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

swkdd_descriptor *swkdd_descriptor_alloc(const swkdd_params *params, int k, int bins)
{
    swkdd_descriptor *d = calloc(1, sizeof *d);
    if (!d)
        return NULL;
    d->params = *params;
    d->version = SWKDD_FORMAT_VERSION;
    d->k = k;
    d->bins = bins;
    d->eigenvalues = calloc((size_t)(k > 0 ? k : 1), sizeof(double));
    int ok = d->eigenvalues != NULL;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        d->vec[v] = calloc((size_t)bins, sizeof(double));
        ok = ok && d->vec[v];
    }
    if (!ok) {
        swkdd_descriptor_free(d);
        return NULL;
    }
    return d;
}

void swkdd_descriptor_free(swkdd_descriptor *d)
{
    if (!d)
        return;
    free(d->eigenvalues);
    free(d->mixed_modes);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        free(d->vec[v]);
    free(d);
}

static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

/* The spectrum of a rebuilt descriptor: recomputed from the eigenvalues (lumped; a given
 * one must agree), or the given one, which must look like what swkdd_spectrum_vector
 * leaves (mixed): finite, mean 0 and standard deviation SWKDD_SPECTRUM_SCALE. */
static int rebuilt_spectrum(swkdd_descriptor *d, const double *given, swkdd_error *e)
{
    double *out = d->vec[SWKDD_VARIANT_SPECTRUM];
    int bins = d->bins;
    if (d->params.spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED) {
        if (swkdd_spectrum_vector(d->eigenvalues, d->k, bins, out, e) < 0)
            return -1;
        for (int j = 0; given && j < bins; j++)
            if (!(fabs(given[j] - out[j]) <= 1e-9 * (1.0 + fabs(out[j]))))
                return swkdd_error_set(e, SWKDD_ERR_USAGE,
                                       "spectrum[%d] = %.17g: the eigenvalues give %.17g", j,
                                       given[j], out[j]);
        return 0;
    }
    if (!given || !all_finite(given, bins))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "spectrum is missing or not finite (with "
                                                   "spectrum_mass mixed it is a stored part)");
    double mean = 0.0, var = 0.0;
    for (int j = 0; j < bins; j++)
        mean += given[j] / bins;
    for (int j = 0; j < bins; j++)
        var += (given[j] - mean) * (given[j] - mean) / bins;
    double sd = sqrt(var);
    if (!(fabs(mean) <= 1e-6 * SWKDD_SPECTRUM_SCALE) ||
        !(fabs(sd - SWKDD_SPECTRUM_SCALE) <= 1e-6 * SWKDD_SPECTRUM_SCALE))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "spectrum has mean %.3g and standard "
                               "deviation %.6g: a spectrum has 0 and %g", mean, sd,
                               SWKDD_SPECTRUM_SCALE);
    memcpy(out, given, (size_t)bins * sizeof *out);
    return 0;
}

swkdd_descriptor *swkdd_descriptor_from_parts(const swkdd_params *params, int version,
                                              const double *eigenvalues, int k,
                                              const double *swkdd, const double *wkdd_cdf,
                                              const double *wkdd_svd, const double *spectrum,
                                              int bins, const swkdd_mesh_stats *stats,
                                              swkdd_error *e)
{
    if (version != SWKDD_FORMAT_VERSION) {
        swkdd_error_set(e, SWKDD_ERR_MISMATCH,
                        "descriptor format version %d; this build reads version %d", version,
                        SWKDD_FORMAT_VERSION);
        return NULL;
    }
    if (swkdd_params_check(params, e) < 0)
        return NULL;
    if (k != params->k || bins != params->bins) {
        swkdd_error_set(e, SWKDD_ERR_USAGE,
                        "%d eigenvalues and %d bins given, parameters say k = %d, bins = %d", k,
                        bins, params->k, params->bins);
        return NULL;
    }
    const double *src[SWKDD_VARIANT_SPECTRUM] = {swkdd, wkdd_cdf, wkdd_svd};
    for (int v = 0; v < SWKDD_VARIANT_SPECTRUM; v++) {
        if (!src[v] || !all_finite(src[v], bins)) {
            swkdd_error_set(e, SWKDD_ERR_USAGE, "%s is missing or not finite",
                            swkdd_variant_name((swkdd_variant)v));
            return NULL;
        }
    }
    if (!eigenvalues || !all_finite(eigenvalues, k)) {
        swkdd_error_set(e, SWKDD_ERR_USAGE, "eigenvalues are missing or not finite");
        return NULL;
    }
    swkdd_descriptor *d = swkdd_descriptor_alloc(params, k, bins);
    if (!d) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    memcpy(d->eigenvalues, eigenvalues, (size_t)k * sizeof(double));
    for (int v = 0; v < SWKDD_VARIANT_SPECTRUM; v++)
        memcpy(d->vec[v], src[v], (size_t)bins * sizeof(double));
    if (rebuilt_spectrum(d, spectrum, e) < 0) {
        swkdd_descriptor_free(d);
        return NULL;
    }
    if (stats)
        d->stats = *stats;
    return d;
}

const swkdd_params *swkdd_descriptor_params(const swkdd_descriptor *d) { return &d->params; }
int swkdd_descriptor_version(const swkdd_descriptor *d) { return d->version; }
const swkdd_mesh_stats *swkdd_descriptor_stats(const swkdd_descriptor *d) { return &d->stats; }
const swkdd_timings *swkdd_descriptor_timings(const swkdd_descriptor *d) { return &d->timings; }
swkdd_format swkdd_descriptor_source_format(const swkdd_descriptor *d) { return d->source_format; }
int swkdd_descriptor_bins(const swkdd_descriptor *d) { return d->bins; }

const double *swkdd_descriptor_vector(const swkdd_descriptor *d, swkdd_variant v)
{
    return (unsigned)v < SWKDD_VARIANT_COUNT ? d->vec[v] : NULL;
}

const double *swkdd_descriptor_eigenvalues(const swkdd_descriptor *d, int *count)
{
    if (count)
        *count = d->k;
    return d->eigenvalues;
}

const double *swkdd_descriptor_spectrum_modes(const swkdd_descriptor *d, int *count)
{
    const double *modes =
        d->params.spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED ? d->eigenvalues : d->mixed_modes;
    if (count)
        *count = modes ? d->k : 0;
    return modes;
}

void swkdd_descriptor_comparable(const swkdd_descriptor *d, swkdd_variant v, double *out)
{
    memcpy(out, d->vec[v], (size_t)d->bins * sizeof *out);
    /* SWKDD is z-scored by definition (eq. 14) and the spectrum when it is made; the
     * other two are z-scored here (SPEC §8). */
    if (!swkdd_variant_is_comparable(v))
        swkdd_zscore(out, d->bins);
}
