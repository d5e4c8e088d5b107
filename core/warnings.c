/*
 * warnings.c — when a descriptor is computed but deserves less trust than usual.
 *
 * A forensic comparison that silently rests on a degraded descriptor misleads; one that
 * says so can be weighed. The conditions are derived from the mesh stats and the
 * parameters every descriptor carries, so a descriptor read back from JSON or the
 * database gets the same warnings as when it was computed, and nothing is stored.
 *
 * coarse_mesh: below m vertices every vertex is a sample point, so the sampling no
 * longer averages over the surface and the descriptor follows the triangulation.
 * `make bench-accuracy` (resolution sweep) measures the effect: copies of the sample
 * skulls simplified below m = 1000 vertices score clearly lower against their source
 * than copies at or above it (README, "Identification").
 */
#include "internal.h"

#include <stdio.h>

unsigned swkdd_warnings(const swkdd_mesh_stats *stats, const swkdd_params *params)
{
    unsigned w = 0;
    if (stats && params && stats->vertices > 0 && params->samples > 0 &&
        stats->vertices < (size_t)params->samples)
        w |= SWKDD_WARNING_COARSE_MESH;
    return w;
}

unsigned swkdd_descriptor_warnings(const swkdd_descriptor *d)
{
    return d ? swkdd_warnings(swkdd_descriptor_stats(d), swkdd_descriptor_params(d)) : 0;
}

const char *swkdd_warning_name(swkdd_warning w)
{
    return w == SWKDD_WARNING_COARSE_MESH ? "coarse_mesh" : NULL;
}

const char *swkdd_warning_message(swkdd_warning w, const swkdd_mesh_stats *stats,
                                  const swkdd_params *params, char *buf, size_t size)
{
    if (!buf || !size)
        return buf;
    if (w == SWKDD_WARNING_COARSE_MESH && stats && params)
        snprintf(buf, size,
                 "%zu vertices used, fewer than the %d sample points: every vertex is a "
                 "sample, so the descriptor drifts with the mesh's resolution and "
                 "similarities to it are less reliable; use a finer mesh for identification",
                 stats->vertices, params->samples);
    else
        snprintf(buf, size, "unknown warning");
    return buf;
}
