/*
 * verification_score.c — the verified search's score (see verification_score.h): the 90th
 * percentile of the query's vertices' distances to the candidate's surface, divided by the
 * candidate's RMS radius (p90_rel), chosen among ten candidates by FNIR at FPIR 0.1 % and
 * 1 % on one fold of make bench-accuracy's open-set searches (docs/method.md "Open-set
 * decisions"); and the query's roughness, one of the candidates' inputs.
 */
#include "verification_score.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Per vertex: the area-weighted normal and the sum of its neighbours over the faces
 * (each neighbour counted once per face it shares); then |n . (x - mean)|. */
double verification_roughness(const swkdd_mesh *mesh)
{
    size_t nv = swkdd_mesh_vertex_count(mesh), nf = swkdd_mesh_face_count(mesh), m = 0;
    const double *x = swkdd_mesh_vertices(mesh);
    const uint32_t *f = swkdd_mesh_faces(mesh);
    double *acc = calloc(7 * (nv ? nv : 1), sizeof *acc); /* normal[3], sum[3], count */
    if (!acc || !nf) {
        free(acc);
        return 0;
    }
    for (size_t t = 0; t < nf; t++) {
        const double *a = x + 3 * (size_t)f[3 * t], *b = x + 3 * (size_t)f[3 * t + 1],
                     *c = x + 3 * (size_t)f[3 * t + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
               w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                       u[0] * w[1] - u[1] * w[0]};
        for (int k = 0; k < 3; k++) {
            double *v = acc + 7 * (size_t)f[3 * t + k];
            const double *p = x + 3 * (size_t)f[3 * t + (k + 1) % 3],
                         *q = x + 3 * (size_t)f[3 * t + (k + 2) % 3];
            for (int d = 0; d < 3; d++)
                v[d] += n[d], v[3 + d] += p[d] + q[d];
            v[6] += 2;
        }
    }
    for (size_t i = 0; i < nv; i++) {
        const double *v = acc + 7 * i, *p = x + 3 * i;
        double len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), dot = 0;
        if (v[6] <= 0 || len <= 0)
            continue;
        for (int d = 0; d < 3; d++)
            dot += v[d] / len * (p[d] - v[3 + d] / v[6]);
        acc[m++] = fabs(dot); /* m <= i: the slot written was read already */
    }
    qsort(acc, m, sizeof *acc, compare_doubles);
    double r = m ? (m % 2 ? acc[m / 2] : 0.5 * (acc[m / 2 - 1] + acc[m / 2])) : 0;
    free(acc);
    return r;
}

double verification_score(const swkdd_alignment *alignment, const swkdd_mesh *query,
                          const swkdd_mesh *candidate)
{
    (void)query;
    (void)candidate;
    const swkdd_align_figures *f = alignment ? swkdd_alignment_figures(alignment) : NULL;
    if (!f || !isfinite(f->p90_rel) || f->p90_rel < 0)
        return -1.0;
    return f->p90_rel;
}

const char *verification_score_name(void)
{
    return "p90_rel";
}
