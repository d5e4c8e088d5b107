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
 * than copies at or above it (docs/benchmarks.md, "Resolution sweep").
 *
 * open_border: the kept surface's open border L is longer than sqrt(pi) sqrt(A), the rim
 * of a round hole of a quarter of its area A: the mesh is a fragment or a large part of
 * it is cut away. Every global reading describes such a part as another shape (make
 * bench-accuracy: a skull with a quarter gone behind a plane is found first 56 % of the
 * time, against 100 % for a 3 % cut) and may leave the right skull outside the top 10,
 * while alignment of the whole shortlist finds every one (--verify 20: 32 of 32), so the
 * message says to verify, and more widely. Whole skulls of the benchmark have L / sqrt(A)
 * from 0 to 1.05 (the rat skull, 14 loops; the CT skull with 118 small loops 0.50); make
 * bench-accuracy counts, per perturbation, the copies it is raised on. A skull broken in
 * two with both pieces present and the fracture surfaces open raises it too (the bench's
 * "split-off 12% kept", which the ranking still finds): the border cannot tell a missing
 * piece from one lying beside it, so the message names both.
 */
#include "internal.h"

#include <math.h>
#include <stdio.h>

unsigned swkdd_warnings(const swkdd_mesh_stats *stats, const swkdd_params *params)
{
    unsigned w = 0;
    if (stats && params && stats->vertices > 0 && params->samples > 0 &&
        stats->vertices < (size_t)params->samples)
        w |= SWKDD_WARNING_COARSE_MESH;
    if (stats && stats->area > 0.0 &&
        stats->boundary_length > SWKDD_OPEN_BORDER_RATIO * sqrt(stats->area))
        w |= SWKDD_WARNING_OPEN_BORDER;
    return w;
}

unsigned swkdd_descriptor_warnings(const swkdd_descriptor *d)
{
    return d ? swkdd_warnings(swkdd_descriptor_stats(d), swkdd_descriptor_params(d)) : 0;
}

const char *swkdd_warning_name(swkdd_warning w)
{
    return w == SWKDD_WARNING_COARSE_MESH   ? "coarse_mesh"
           : w == SWKDD_WARNING_OPEN_BORDER ? "open_border"
                                            : NULL;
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
    else if (w == SWKDD_WARNING_OPEN_BORDER && stats && stats->area > 0.0)
        snprintf(buf, size,
                 "the open border is %.2f times the square root of the area, longer than "
                 "the rim of a hole a quarter of the surface in size (%.2f): a fragment, a "
                 "skull with a large part missing, or pieces broken apart with open "
                 "fracture surfaces; a global descriptor ranks a fragment far less reliably, "
                 "so verify by alignment, and align more of the shortlist than for a whole "
                 "skull",
                 stats->boundary_length / sqrt(stats->area), SWKDD_OPEN_BORDER_RATIO);
    else
        snprintf(buf, size, "unknown warning");
    return buf;
}
