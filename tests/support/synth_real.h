/*
 * synth_real.h — synthetic descriptors made from real skulls' descriptors, spread as the
 * real ones are: for the million-record benchmark (bench/bench_million.c).
 *
 * A record is two real skulls a and b (drawn with replacement) mixed with a weight w in
 * [0, 1], plus a smooth seeded perturbation per vector (four sines, like the difference
 * between two real curves, not white noise), and then made well formed again: the CDF
 * non-decreasing in [0, 1] ending at 1, wkdd_svd non-increasing and at least 1, SWKDD the
 * z-scored product (SPEC §7), the spectrum ascending, z-scored and scaled as
 * swkdd_spectrum_vector leaves it. Mixing alone makes records nearer each other than real
 * skulls are; the perturbation's amplitude per variant (synth_real_tune) is chosen so that
 * the median similarity of pairs of synthetic records equals that of pairs of the real
 * skulls, variant by variant (SWKDD follows from the CDF and wkdd_svd and is only
 * reported). Why not tests/support/synth_descriptor.h: its curves are shaped like real
 * ones, but its spread was sized to an older format; this one measures the real spread of
 * whatever format the build describes.
 */
#ifndef SWKDD_SYNTH_REAL_H
#define SWKDD_SYNTH_REAL_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "swkdd.h"
#include "synth_descriptor.h" /* synth_uniform */

#define SYNTH_REAL_MAX_K 256
#define SYNTH_REAL_MAX_BINS 256
#define SYNTH_REAL_TUNE_RECORDS 200

/* The stored parts of one descriptor. */
typedef struct {
    int k, bins;
    double ev[SYNTH_REAL_MAX_K];
    double vec[SWKDD_VARIANT_COUNT][SYNTH_REAL_MAX_BINS];
} synth_parts;

/* Amplitude of the perturbation per variant (the SWKDD entry is unused). */
typedef struct {
    double amp[SWKDD_VARIANT_COUNT];
} synth_scales;

/* 0 when d fits; copies its parts. */
static inline int synth_parts_of(const swkdd_descriptor *d, synth_parts *p)
{
    int k = 0;
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    p->bins = swkdd_descriptor_bins(d);
    p->k = k;
    if (k > SYNTH_REAL_MAX_K || p->bins > SYNTH_REAL_MAX_BINS)
        return -1;
    memcpy(p->ev, ev, (size_t)k * sizeof *ev);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        memcpy(p->vec[v], swkdd_descriptor_vector(d, (swkdd_variant)v),
               (size_t)p->bins * sizeof(double));
    return 0;
}

/* A smooth random curve on t in [0, 1] of amplitude about 1: four sines of falling weight
 * and random phase, sum_m c_m sin((m + 1) pi t + phase_m) / (m + 1), kept as the weights of
 * sin((m + 1) pi t) and cos((m + 1) pi t) so that a million records need no sines. */
typedef struct {
    double s[4], c[4];
} synth_wave;

static inline void synth_wave_draw(uint64_t *seed, synth_wave *w)
{
    for (int m = 0; m < 4; m++) {
        double c = 2.0 * synth_uniform(seed) - 1.0;
        double phase = 6.283185307179586 * synth_uniform(seed);
        w->s[m] = c * cos(phase) / (m + 1);
        w->c[m] = c * sin(phase) / (m + 1);
    }
}

/* sin and cos of (m + 1) pi j / (bins - 1), for the one bins of a run. */
typedef struct {
    int bins;
    double sin[4][SYNTH_REAL_MAX_BINS], cos[4][SYNTH_REAL_MAX_BINS];
} synth_basis;

static inline const synth_basis *synth_basis_of(int bins)
{
    static synth_basis b;
    if (b.bins != bins) {
        for (int m = 0; m < 4; m++)
            for (int j = 0; j < bins; j++) {
                double t = bins > 1 ? (double)j / (bins - 1) : 0.0;
                b.sin[m][j] = sin((m + 1) * 3.14159265358979323846 * t);
                b.cos[m][j] = cos((m + 1) * 3.14159265358979323846 * t);
            }
        b.bins = bins;
    }
    return &b;
}

static inline double synth_wave_at(const synth_wave *w, const synth_basis *b, int j)
{
    double s = 0.0;
    for (int m = 0; m < 4; m++)
        s += w->s[m] * b->sin[m][j] + w->c[m] * b->cos[m][j];
    return s;
}

/* The mixed and perturbed curves of one record (see the file comment). */
static inline void synth_real_curves(const synth_parts *a, const synth_parts *b, double w,
                                     const synth_scales *s, const synth_wave wave[3],
                                     synth_parts *out)
{
    int n = a->bins;
    double *cdf = out->vec[SWKDD_VARIANT_CDF], *svd = out->vec[SWKDD_VARIANT_SVD];
    double *sp = out->vec[SWKDD_VARIANT_SPECTRUM], *sw = out->vec[SWKDD_VARIANT_SWKDD];
    const synth_basis *basis = synth_basis_of(n);
    for (int j = 0; j < n; j++) {
        double c = (1 - w) * a->vec[SWKDD_VARIANT_CDF][j] + w * b->vec[SWKDD_VARIANT_CDF][j] +
                   s->amp[SWKDD_VARIANT_CDF] * synth_wave_at(&wave[0], basis, j);
        c = c < 0 ? 0 : c > 1 ? 1 : c;
        cdf[j] = j && c < cdf[j - 1] ? cdf[j - 1] : c;
        double y = (1 - w) * log(a->vec[SWKDD_VARIANT_SVD][j]) +
                   w * log(b->vec[SWKDD_VARIANT_SVD][j]);
        y *= exp(s->amp[SWKDD_VARIANT_SVD] * synth_wave_at(&wave[1], basis, j));
        y = y < 0 ? 0 : y;
        svd[j] = j && exp(y) > svd[j - 1] ? svd[j - 1] : exp(y);
        double x = (1 - w) * a->vec[SWKDD_VARIANT_SPECTRUM][j] +
                   w * b->vec[SWKDD_VARIANT_SPECTRUM][j] +
                   s->amp[SWKDD_VARIANT_SPECTRUM] * synth_wave_at(&wave[2], basis, j);
        sp[j] = j && x < sp[j - 1] ? sp[j - 1] : x;
    }
    cdf[n - 1] = 1.0;
    for (int j = 0; j < n; j++)
        sw[j] = svd[j] * cdf[j];
    swkdd_zscore(sw, n);
    swkdd_zscore(sp, n);
    for (int j = 0; j < n; j++)
        sp[j] *= SWKDD_SPECTRUM_SCALE;
}

/* One synthetic record from the real set (n >= 1) and the seed's next draws. */
static inline void synth_real_make(const synth_parts *real, int n, const synth_scales *s,
                                   uint64_t *seed, synth_parts *out)
{
    const synth_parts *a = &real[(int)(synth_uniform(seed) * n) % n];
    const synth_parts *b = &real[(int)(synth_uniform(seed) * n) % n];
    double w = synth_uniform(seed);
    synth_wave wave[3];
    for (int i = 0; i < 3; i++)
        synth_wave_draw(seed, &wave[i]);
    out->k = a->k;
    out->bins = a->bins;
    /* eigenvalues (stored, not searched): geometric mix where both are non-zero modes */
    for (int i = 0; i < a->k; i++) {
        double x = a->ev[i], y = i < b->k ? b->ev[i] : x;
        out->ev[i] = x > 1e-6 && y > 1e-6 ? exp((1 - w) * log(x) + w * log(y)) : x;
        if (i && out->ev[i] < out->ev[i - 1])
            out->ev[i] = out->ev[i - 1];
    }
    synth_real_curves(a, b, w, s, wave, out);
}

/* exp(-mean |x - y|) of the comparable vectors (SPEC §8: the CDF and wkdd_svd z-scored). */
static inline void synth_comparable(const synth_parts *p, swkdd_variant v, double *out)
{
    memcpy(out, p->vec[v], (size_t)p->bins * sizeof *out);
    if (v == SWKDD_VARIANT_CDF || v == SWKDD_VARIANT_SVD)
        swkdd_zscore(out, p->bins);
}

static int synth_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The median similarity under v over all pairs of p[0..n-1]. */
static inline double synth_median_pair(const synth_parts *p, int n, swkdd_variant v)
{
    int bins = p[0].bins;
    double *cmp = malloc((size_t)n * (size_t)bins * sizeof *cmp);
    double *sim = malloc((size_t)n * (size_t)n / 2 * sizeof *sim + sizeof *sim);
    size_t m = 0;
    if (!cmp || !sim) {
        free(cmp);
        free(sim);
        return NAN;
    }
    for (int i = 0; i < n; i++)
        synth_comparable(&p[i], v, cmp + (size_t)i * bins);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double d = 0.0;
            for (int x = 0; x < bins; x++)
                d += fabs(cmp[(size_t)i * bins + x] - cmp[(size_t)j * bins + x]);
            sim[m++] = exp(-d / bins);
        }
    qsort(sim, m, sizeof *sim, synth_cmp_double);
    double med = m ? (m % 2 ? sim[m / 2] : 0.5 * (sim[m / 2 - 1] + sim[m / 2])) : NAN;
    free(cmp);
    free(sim);
    return med;
}

/* The median pair similarity of SYNTH_REAL_TUNE_RECORDS records made with s from seed. */
static inline double synth_real_median(const synth_parts *real, int n, const synth_scales *s,
                                       uint64_t seed, swkdd_variant v)
{
    synth_parts *p = malloc(SYNTH_REAL_TUNE_RECORDS * sizeof *p);
    if (!p)
        return NAN;
    uint64_t st = 2 * seed + 1;
    for (int i = 0; i < SYNTH_REAL_TUNE_RECORDS; i++)
        synth_real_make(real, n, s, &st, &p[i]);
    double med = synth_median_pair(p, SYNTH_REAL_TUNE_RECORDS, v);
    free(p);
    return med;
}

/* Per variant (the CDF, wkdd_svd, the spectrum), the amplitude in [0, 4] at which the
 * synthetic median pair similarity meets the real one, by bisection (the same draws for
 * every amplitude, so the median falls steadily as it grows). */
static inline void synth_real_tune(const synth_parts *real, int n, uint64_t seed,
                                   synth_scales *s)
{
    static const swkdd_variant tuned[3] = {SWKDD_VARIANT_CDF, SWKDD_VARIANT_SVD,
                                           SWKDD_VARIANT_SPECTRUM};
    memset(s, 0, sizeof *s);
    for (int i = 0; i < 3; i++) {
        swkdd_variant v = tuned[i];
        double target = synth_median_pair(real, n, v), lo = 0.0, hi = 4.0;
        for (int it = 0; it < 20; it++) {
            s->amp[v] = 0.5 * (lo + hi);
            if (synth_real_median(real, n, s, seed, v) > target)
                lo = s->amp[v];
            else
                hi = s->amp[v];
        }
        s->amp[v] = 0.5 * (lo + hi);
    }
}

/* The descriptor of a record with the default parameters (NULL on a malformed one). */
static inline swkdd_descriptor *synth_real_descriptor(const synth_parts *p,
                                                     const swkdd_params *params)
{
    return swkdd_descriptor_from_parts(params, SWKDD_FORMAT_VERSION, p->ev, p->k,
                                       p->vec[SWKDD_VARIANT_SWKDD], p->vec[SWKDD_VARIANT_CDF],
                                       p->vec[SWKDD_VARIANT_SVD],
                                       p->vec[SWKDD_VARIANT_SPECTRUM], p->bins, NULL, NULL);
}

#endif
