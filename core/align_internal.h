/*
 * align_internal.h — what core/align.c (the search for the transform) and
 * core/align_geom.c (its closed forms) share: similarity transforms, the frame of a
 * mesh (centroid, RMS radius, principal axes), the Umeyama fit, the closest point of a
 * triangle and the 24 proper rotations of the cube.
 */
#ifndef SWKDD_ALIGN_INTERNAL_H
#define SWKDD_ALIGN_INTERNAL_H

#include "internal.h"

/* The object files call these by swkdd_-prefixed names, so that libswkdd.a exports
 * nothing outside its prefix (tests/boundaries.test.sh checks); the source keeps the
 * short names of the alignment. */
#define align_apply swkdd_align_apply
#define align_cube_rotation swkdd_align_cube_rotation
#define align_frame_of swkdd_align_frame_of
#define align_point_triangle swkdd_align_point_triangle
#define align_umeyama swkdd_align_umeyama

/* x -> s R x + t, R row-major with det +1. */
typedef struct {
    double R[9];
    double s;
    double t[3];
} align_similarity;

/* The area-weighted frame of a mesh (vertex weights = a third of the incident triangles'
 * areas; uniform when there is no area): centroid, RMS radius about it and the principal
 * axes as the columns of a proper rotation, the largest spread first. */
typedef struct {
    double centroid[3];
    double radius;
    double axes[9];
} align_frame;

/* 0, or -1 (SWKDD_ERR_MESH named with `role`, "fixed" or "moving") for a non-finite
 * coordinate or a zero radius; SWKDD_ERR_NOMEM. */
int align_frame_of(const swkdd_mesh *m, const char *role, align_frame *f, swkdd_error *e);

void align_apply(const align_similarity *T, const double *x, double *out);

/* The similarity that takes x[sel[i]] closest to y[i] in the least-squares sense
 * (Umeyama 1991 with the reflection excluded), n pairs, sel = NULL meaning x[i]; with
 * fixed_scale > 0 the scale is that one (1 for a rigid motion) and only R and t are fit.
 * Returns -1 when the points are degenerate (all at one place) or LAPACK fails; T is
 * then unchanged. */
int align_umeyama(const double *x, const size_t *sel, const double *y, size_t n,
                  double fixed_scale, align_similarity *T);

/* Squared distance from p to the triangle abc and the closest point (Ericson,
 * Real-Time Collision Detection 5.1.5). */
double align_point_triangle(const double *p, const double *a, const double *b,
                            const double *c, double *closest);

/* The i-th (0..23) of the rotations that permute the axes with signs, det +1. */
void align_cube_rotation(int i, double R[9]);

#endif
