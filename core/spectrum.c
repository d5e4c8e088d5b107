/*
 * spectrum.c — the spectrum variant: the normalised Laplace-Beltrami spectrum as one
 * bins-long vector (ShapeDNA, Reuter et al. 2006, read the way SPEC §8 reads vectors).
 *
 * From the k eigenvalues of the area-1 surface (SPEC §2-4): drop the zero mode(s) as
 * SPEC §5 does, take l_i = log lambda_i over the K kept ones, resample l at bins evenly
 * spaced mode positions t_j = j (K - 1) / (bins - 1) by linear interpolation, z-score
 * (population std), and multiply by SWKDD_SPECTRUM_SCALE. The z-score removes the level
 * and the spread of the log spectrum, which Weyl's law fixes for every surface of area
 * 1 (lambda_i ~ 4 pi i), so what is left is how this shape's spectrum departs from it.
 * Eigenvalues barely move under cuts, holes, noise and remeshing (README, "Choosing the
 * defaults"), where the wave-kernel distance distribution follows its most extreme
 * pairs; that is why this vector ranks by shape. A function of the eigenvalues alone:
 * a stored descriptor's spectrum is recomputed from its eigenvalues, bit for bit.
 */
#include "descriptor_stages.h"

#include <math.h>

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
    for (int j = 0; j < bins; j++) {
        double t = (double)j * (kept - 1) / (bins - 1);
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
