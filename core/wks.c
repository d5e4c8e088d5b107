/*
 * wks.c — wave kernel signature band weights (SPEC §5, paper eqs. 4–5).
 *
 * Averaging the wave kernel distance over E log-energies collapses into one weight per
 * eigenpair, w_i = (1/E) sum_j C_j g_j(lambda_i); the spectral embedding
 * psi(x) = (sqrt(w_i) phi_i(x)) then turns wave kernel distances into Euclidean ones.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>

int swkdd_first_nonzero_mode(const double *evals, int k)
{
    double top = 0.0;
    for (int i = 0; i < k; i++)
        top = fmax(top, fabs(evals[i]));
    int first = 0;
    while (first < k && fabs(evals[first]) <= SWKDD_ZERO_MODE_RATIO * top)
        first++;
    return first;
}

int swkdd_wks_weights(const double *evals, int kept, int energies, double variance,
                      double *w, swkdd_error *e)
{
    if (kept < 2)
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "only %d non-zero eigenvalue(s): the WKS band needs two", kept);
    for (int i = 0; i < kept; i++) {
        if (!(evals[i] > 0.0) || !isfinite(evals[i]))
            return swkdd_error_set(e, SWKDD_ERR_NUMERIC, "eigenvalue %d is %g, not positive",
                                   i, evals[i]);
    }
    double e_min = log(evals[0]), e_max = log(evals[kept - 1]);
    if (!(e_max > e_min))
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "the kept eigenvalues span no energy band (all %g)", evals[0]);
    double sigma = variance * (e_max - e_min) / energies;
    double lo = e_min + 2.0 * sigma, hi = e_max - 2.0 * sigma;
    double *g = malloc((size_t)kept * sizeof *g);
    if (!g)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    for (int i = 0; i < kept; i++)
        w[i] = 0.0;
    for (int j = 0; j < energies; j++) {
        double ej = energies > 1 ? lo + (hi - lo) * j / (energies - 1) : 0.5 * (lo + hi);
        double sum = 0.0;
        for (int i = 0; i < kept; i++) {
            double d = ej - log(evals[i]);
            g[i] = exp(-d * d / (2.0 * sigma * sigma));
            sum += g[i];
        }
        /* sum > 0 always holds for lo <= ej <= hi in exact arithmetic; guard underflow. */
        if (sum <= 0.0)
            continue;
        for (int i = 0; i < kept; i++)
            w[i] += g[i] / sum;
    }
    free(g);
    for (int i = 0; i < kept; i++)
        w[i] /= energies;
    return 0;
}
