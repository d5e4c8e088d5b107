/*
 * synth_descriptor.h — plausible synthetic descriptors for storage/index tests and the
 * search benchmark, without running the pipeline.
 *
 * The vectors have the shape of real ones (SPEC §7): wkdd_cdf a smooth non-decreasing
 * CDF in [0, 1], wkdd_svd a decreasing exp(singular value) in [1, e], swkdd the z-scored
 * product; a handful of random shape parameters per descriptor (like real skulls, whose
 * descriptors are smooth curves, not white noise), plus a little jitter.
 */
#ifndef SWKDD_SYNTH_DESCRIPTOR_H
#define SWKDD_SYNTH_DESCRIPTOR_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "swkdd.h"

/* xorshift64*: reproducible across platforms, unlike rand(). */
static inline double synth_uniform(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ULL) >> 11) / 9007199254740992.0;
}

/* ev[k], ascending as an eigensolver gives them: a zero mode, then Weyl's law of an area-1
 * surface (4 pi i) bent by a smooth random shape term, exp(sum_m c_m sin(m pi t) / m) with
 * t = i / k and c_m uniform in +-SYNTH_SPECTRUM_SHAPE, and 1 % noise per eigenvalue. Why the
 * shape term: without it every synthetic record has nearly the same spectrum (median
 * pair 0.94 by the spectrum ranking), which no gallery of real skulls does, and the
 * search benchmark then measured a scan in which no row can be skipped. With 0.1 the
 * median pair of 200 synthetic records scores 0.52 (5-95 %: 0.30-0.75), against 0.54
 * (0.34-0.66) for the benchmark's different-skull pairs (bench/calibration.tsv). */
#define SYNTH_SPECTRUM_SHAPE 0.1
static inline void synth_eigenvalues(uint64_t *seed, int k, double *ev)
{
    double c[4];
    for (int m = 0; m < 4; m++)
        c[m] = SYNTH_SPECTRUM_SHAPE * (2.0 * synth_uniform(seed) - 1.0);
    ev[0] = 1e-12;
    for (int i = 1; i < k; i++) {
        double t = (double)i / k, bend = 0.0;
        for (int m = 0; m < 4; m++)
            bend += c[m] * sin((m + 1) * 3.14159265358979323846 * t) / (m + 1);
        ev[i] = 4.0 * 3.14159265358979323846 * i * exp(bend) *
                (1.0 + 0.01 * (2.0 * synth_uniform(seed) - 1.0));
        for (int j = i; j > 1 && ev[j] < ev[j - 1]; j--) { /* the noise may swap neighbours */
            double x = ev[j];
            ev[j] = ev[j - 1];
            ev[j - 1] = x;
        }
    }
}

/* Fills ev[k], sw[bins], cdf[bins], svd[bins]. */
static inline void synth_vectors(uint64_t *seed, int k, int bins, double *ev, double *sw,
                                 double *cdf, double *svd)
{
    double centre = 0.25 + 0.5 * synth_uniform(seed), width = 0.05 + 0.15 * synth_uniform(seed);
    double amp = 0.3 + 0.7 * synth_uniform(seed), tau = 0.03 + 0.2 * synth_uniform(seed);
    double acc = 0.0, mean = 0.0, var = 0.0;
    for (int j = 0; j < bins; j++) {
        double t = (j + 1.0) / bins;
        double inc = 1.0 / (1.0 + exp(-(t - centre) / width));
        acc = acc > inc ? acc : inc;
        cdf[j] = acc * (0.995 + 0.005 * synth_uniform(seed));
        if (j && cdf[j] < cdf[j - 1])
            cdf[j] = cdf[j - 1];
        if (j == bins - 1)
            cdf[j] = 1.0;
        double s = amp * exp(-t / tau) * (0.98 + 0.02 * synth_uniform(seed));
        svd[j] = exp(s > 1 ? 1 : s);
        if (j && svd[j] > svd[j - 1])
            svd[j] = svd[j - 1];
        sw[j] = svd[j] * cdf[j];
        mean += sw[j];
    }
    mean /= bins;
    for (int j = 0; j < bins; j++)
        var += (sw[j] - mean) * (sw[j] - mean);
    double sd = sqrt(var / bins);
    for (int j = 0; j < bins; j++)
        sw[j] = sd > 0 ? (sw[j] - mean) / sd : 0.0;
    synth_eigenvalues(seed, k, ev);
}

/* The same plus the spectrum variant's vector (what a descriptor derives from ev). */
static inline void synth_vectors4(uint64_t *seed, int k, int bins, double *ev,
                                  double *raw[SWKDD_VARIANT_COUNT])
{
    synth_vectors(seed, k, bins, ev, raw[SWKDD_VARIANT_SWKDD], raw[SWKDD_VARIANT_CDF],
                  raw[SWKDD_VARIANT_SVD]);
    swkdd_spectrum_vector(ev, k, bins, raw[SWKDD_VARIANT_SPECTRUM], NULL);
}

/* A descriptor with the default parameters. Its spectrum (a stored part with the default
 * mixed mass) is the one its eigenvalues give, which is a well-formed spectrum. */
static inline swkdd_descriptor *synth_descriptor(uint64_t *seed)
{
    swkdd_params p;
    swkdd_params_init(&p);
    double ev[2048], sw[4096], cdf[4096], svd[4096], spectrum[4096];
    synth_vectors(seed, p.k, p.bins, ev, sw, cdf, svd);
    swkdd_spectrum_vector(ev, p.k, p.bins, spectrum, NULL);
    return swkdd_descriptor_from_parts(&p, SWKDD_FORMAT_VERSION, ev, p.k, sw, cdf, svd, spectrum,
                                       p.bins, NULL, NULL);
}

/* The synthetic descriptor of a seed: distinct seeds give distinct descriptors. */
static inline swkdd_descriptor *synth_descriptor_of(uint64_t seed)
{
    uint64_t s = 2 * seed + 1; /* xorshift needs a non-zero state; distinct seeds stay distinct */
    return synth_descriptor(&s);
}

#endif
