/*
 * sampling.c — farthest-point samples and their area measure (SPEC §6).
 *
 * The measure mu (each sample weighs the mass of the vertices nearest to it) is what
 * makes the descriptor nearly independent of vertex count: a denser mesh gives more,
 * lighter vertices to the same cells.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* The vertex farthest from the mass-weighted centroid; ties go to the lowest index. */
static int farthest_from_centroid(const double *xyz, const double *mass, int n)
{
    double c[3] = {0, 0, 0}, total = 0.0;
    for (int i = 0; i < n; i++) {
        for (int d = 0; d < 3; d++)
            c[d] += mass[i] * xyz[3 * i + d];
        total += mass[i];
    }
    for (int d = 0; d < 3; d++)
        c[d] /= total > 0.0 ? total : 1.0;
    int best = 0;
    double best_d = -1.0;
    for (int i = 0; i < n; i++) {
        double d = dist2(xyz + 3 * i, c);
        if (d > best_d) {
            best_d = d;
            best = i;
        }
    }
    return best;
}

int swkdd_sample_farthest(const double *xyz, const double *mass, int n, int requested,
                          int *samples, double *mu, swkdd_error *e)
{
    int m = requested < n ? requested : n;
    double *nearest_d = swkdd_alloc_array((size_t)n, sizeof *nearest_d);
    int *owner = swkdd_alloc_array((size_t)n, sizeof *owner);
    if (!nearest_d || !owner) {
        free(nearest_d);
        free(owner);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for sampling");
    }
    for (int i = 0; i < n; i++) {
        nearest_d[i] = INFINITY;
        owner[i] = -1;
    }
    int next = farthest_from_centroid(xyz, mass, n);
    for (int s = 0; s < m; s++) {
        samples[s] = next;
        const double *p = xyz + 3 * next;
        double far_d = -1.0;
        int far_i = 0;
        for (int i = 0; i < n; i++) {
            double d = dist2(xyz + 3 * i, p);
            if (d < nearest_d[i]) {
                nearest_d[i] = d;
                owner[i] = s;
            }
            if (nearest_d[i] > far_d) {
                far_d = nearest_d[i];
                far_i = i;
            }
        }
        next = far_i;
    }
    double total = 0.0;
    for (int s = 0; s < m; s++)
        mu[s] = 0.0;
    for (int i = 0; i < n; i++) {
        mu[owner[i]] += mass[i];
        total += mass[i];
    }
    for (int s = 0; s < m; s++)
        mu[s] /= total;
    free(nearest_d);
    free(owner);
    return m;
}
