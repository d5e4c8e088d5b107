/*
 * perturb_partial.h — partial copies of a skull that the accuracy benchmark and the tests
 * share: half a skull (a plane cut keeping half the area, in a random pose), and the same
 * skull published at another extent (one end removed behind a plane across the long axis,
 * as a cranium-only file lacks the face; or the inner surface removed, as a file of the
 * outer surface alone). Header-only, deterministic (perturb.h's seeded generator).
 */
#ifndef SWKDD_PERTURB_PARTIAL_H
#define SWKDD_PERTURB_PARTIAL_H

#include "perturb.h"

/* Half a skull: everything behind a random plane removed, the plane placed so that half
 * the area is gone, then a random rotation and translation (scale 1): a fragment found
 * in any pose. */
static inline swkdd_mesh *perturb_half_fragment(const swkdd_mesh *m, uint64_t seed)
{
    swkdd_mesh *half = perturb_plane_cut(m, 0.5, seed);
    if (half)
        perturb_rigid(half, 1.0, seed + 7919);
    return half;
}

/* One end removed: the `fraction` of the area at the high end of the first principal axis
 * (the long axis: on a skull, the face or the occiput) gone behind a plane across it. */
static inline swkdd_mesh *perturb_extent_end(const swkdd_mesh *m, double fraction)
{
    size_t nf = swkdd_mesh_face_count(m);
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent);
    swkdd_mesh *out = NULL;
    if (area && cent) {
        double axes[3][3], mean[3];
        perturb_principal_frame(area, cent, nf, perturb_face_geometry(m, area, cent), axes,
                                mean);
        out = perturb_plane_cut_along(m, axes[0], fraction);
    }
    free(area);
    free(cent);
    return out;
}

enum { PERTURB_INNER_BINS = 48 }; /* direction bins per axis: 2 x 48^2 over the sphere */

/* The direction bin of v (a vector from the centre): latitude by z, longitude by atan2. */
static inline size_t perturb_direction_bin(const double v[3])
{
    double r = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double z = r > 0 ? v[2] / r : 0, lon = atan2(v[1], v[0]);
    int i = (int)((z + 1) * 0.5 * PERTURB_INNER_BINS), j = (int)((lon + M_PI) / (2 * M_PI) *
                                                                 2 * PERTURB_INNER_BINS);
    i = i < 0 ? 0 : i >= PERTURB_INNER_BINS ? PERTURB_INNER_BINS - 1 : i;
    j = j < 0 ? 0 : j >= 2 * PERTURB_INNER_BINS ? 2 * PERTURB_INNER_BINS - 1 : j;
    return (size_t)i * 2 * PERTURB_INNER_BINS + (size_t)j;
}

/* The inner surface removed: seen from the area-weighted centre, every face more than
 * `depth` x the RMS radius inside the outermost face of its direction (bins of about 4
 * degrees) is gone; a skull with a cranial vault loses the vault's inside, a single
 * outer shell loses only its deep pockets (orbits, foramina). */
static inline swkdd_mesh *perturb_extent_outer(const swkdd_mesh *m, double depth)
{
    size_t nf = swkdd_mesh_face_count(m), nb = 2 * PERTURB_INNER_BINS * PERTURB_INNER_BINS;
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent);
    double *radius = malloc(nf * sizeof *radius), *outer = calloc(nb, sizeof *outer);
    size_t *bin = malloc(nf * sizeof *bin);
    unsigned char *gone = malloc(nf ? nf : 1);
    swkdd_mesh *out = NULL;
    if (area && cent && radius && outer && bin && gone) {
        double total = perturb_face_geometry(m, area, cent), c[3] = {0, 0, 0}, rms = 0;
        for (size_t i = 0; i < nf; i++)
            for (int a = 0; a < 3; a++)
                c[a] += area[i] * cent[3 * i + a] / total;
        for (size_t i = 0; i < nf; i++) {
            double v[3] = {cent[3 * i] - c[0], cent[3 * i + 1] - c[1], cent[3 * i + 2] - c[2]};
            radius[i] = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            rms += area[i] * radius[i] * radius[i] / total;
            bin[i] = perturb_direction_bin(v);
            outer[bin[i]] = radius[i] > outer[bin[i]] ? radius[i] : outer[bin[i]];
        }
        for (size_t i = 0; i < nf; i++)
            gone[i] = radius[i] < outer[bin[i]] - depth * sqrt(rms);
        out = perturb_without(m, gone);
    }
    free(area);
    free(cent);
    free(radius);
    free(outer);
    free(bin);
    free(gone);
    return out;
}

#endif
