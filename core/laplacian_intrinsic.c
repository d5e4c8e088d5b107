/*
 * laplacian_intrinsic.c — the robust operator of SPEC §3: cotan Laplacian and lumped mass
 * of the intrinsic Delaunay triangulation of the mesh's tufted cover (Sharp & Crane 2020).
 *
 * The cover (intrinsic_mesh.c) doubles every face (unless one sheet suffices), so its
 * operator is divided by the number of sheets here. On a
 * manifold mesh that is already Delaunay no edge flips and the result equals the cotan
 * operator to rounding; elsewhere every weight is >= -SWKDD_FLIP_TOL (a maximum principle
 * holds) and needles stop producing huge, negative entries. Cotangents come from lengths
 * only, (b^2 + c^2 - a^2) / (4 area) with Kahan's Heron (swkdd_triangle_cots).
 *
 * Flipping always terminates in exact arithmetic; the cap of SWKDD_FLIP_CAP_PER_EDGE flips
 * per edge only guards against rounding cycles, and if hit we keep the (valid, merely
 * not fully Delaunay) triangulation reached so far and report it in the info.
 */
#include "spectral.h"

#include <stdlib.h>
#include <string.h>

#define SWKDD_FLIP_CAP_PER_EDGE 50

/* Off-diagonal triplets (-cot / 2 per corner, divided by the number of sheets) and
 * masses (area / 3 per corner, likewise) of every cover face. Edges that became loops
 * (both ends the same vertex) carry no energy and are skipped. */
static size_t assemble(const swkdd_cover *c, int *row, int *col, double *val, double *mass)
{
    size_t count = 0;
    double wscale = 0.5 / c->sheets, mscale = 1.0 / (3.0 * c->sheets);
    for (int f = 0; f < c->faces; f++) {
        const uint32_t *v = c->vert + 3 * (size_t)f;
        const int *e = c->edge + 3 * (size_t)f;
        double cot[3];
        /* Side (c+1) runs from v[c+1] to v[c+2], opposite corner c. */
        double area = swkdd_triangle_cots(c->len[e[1]], c->len[e[2]], c->len[e[0]], cot);
        for (int k = 0; k < 3; k++) {
            uint32_t i = v[(k + 1) % 3], j = v[(k + 2) % 3];
            mass[v[k]] += area * mscale;
            if (i == j)
                continue;
            row[count] = (int)(i < j ? i : j);
            col[count] = (int)(i < j ? j : i);
            val[count] = -wscale * cot[k];
            count++;
        }
    }
    return count;
}

int swkdd_laplacian_intrinsic(const swkdd_mesh *mesh, swkdd_csc *L, double *mass,
                              swkdd_intrinsic_info *info, swkdd_error *error)
{
    memset(L, 0, sizeof *L);
    swkdd_cover cover;
    size_t skipped = 0;
    if (swkdd_cover_build(mesh, &cover, &skipped, error) < 0)
        return -1;
    long cap = SWKDD_FLIP_CAP_PER_EDGE * (long)cover.edges;
    long flips = swkdd_cover_delaunay(&cover, cap, error);
    if (flips < 0) {
        swkdd_cover_free(&cover);
        return -1;
    }
    if (info) {
        info->edges = (size_t)cover.edges;
        info->flips = (size_t)flips;
        info->flip_cap_reached = flips >= cap;
        info->faces_skipped = skipped;
    }
    size_t cap_triplets = 3 * (size_t)cover.faces;
    int *row = swkdd_alloc_array(cap_triplets, sizeof *row);
    int *col = swkdd_alloc_array(cap_triplets, sizeof *col);
    double *val = swkdd_alloc_array(cap_triplets, sizeof *val);
    int rc = -1;
    if (!row || !col || !val) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the Laplacian");
        goto done;
    }
    int n = (int)mesh->nv;
    memset(mass, 0, (size_t)n * sizeof *mass);
    size_t count = assemble(&cover, row, col, val, mass);
    rc = swkdd_csc_from_offdiag(n, count, row, col, val, L, error);
    if (rc == 0)
        swkdd_mass_floor(mass, n);
done:
    free(row);
    free(col);
    free(val);
    swkdd_cover_free(&cover);
    return rc;
}
