/*
 * fairing.c — implicit fairing of the prepared surface before its spectrum is taken
 * (params.fairing = implicit; docs/method.md "Fairing").
 *
 * Why: vertex noise (a scanner's or a CT segmentation's, of the order of the mesh's own
 * edge) roughens the surface at the finest scale, and a rough surface has another
 * intrinsic geometry: its area, its geodesics and so the whole spectrum move, by an amount
 * that depends on the noise, not on the skull. On the benchmark the default ranking found
 * 69 % of the copies with noise of 0.6 mean edge and 56 % at 1.0 before this step, and
 * 100 % and 91 % after it (README "Fairing").
 *
 * What: one backward-Euler step of the mean-curvature flow (Desbrun, Meyer, Schroeder and
 * Barr 1999, "Implicit fairing of irregular meshes using diffusion and curvature flow",
 * SIGGRAPH), (M + t L) x' = M x for each coordinate, with the cotangent stiffness L and the
 * lumped mass M of the surface as it is (the Laplacian the parameters name), the vertices
 * of open borders, of non-manifold edges and of the caps pinned (pin_borders). It is a
 * low-pass filter: geometry of spatial frequency w (L's eigenvalue w^2) is multiplied by
 * 1 / (1 + t w^2). On the area-1 surface Weyl's law puts the k-th eigenvalue at about
 * 4 pi k, and t = 1 / (32 pi k) = 1 / (8 * 4 pi k): geometry at the scale of the highest
 * mode the descriptor reads is kept to within 11 % (1 / (1 + 1/8)), geometry at a third of
 * that wavelength is halved, and noise at the edge of a 20,000-vertex surface (w^2 of order
 * 10^5) is cut to a tenth. Nothing is fitted to a mesh: t follows from k alone, and the
 * filter, the discretisation of a flow on the surface, acts alike at any resolution.
 *
 * Properties (tests/test_fairing.c): the mass-weighted centroid does not move (1'L = 0;
 * with pinned vertices, the centroid under their heavier mass);
 * a sphere only shrinks, which the rescaling to area 1 undoes; pieces are faired each on
 * its own (the glue's bridges are not part of L here), so none is pulled towards another.
 * Cost: one Cholesky factorisation and three solves on the (at most budget-sized) mesh.
 * Units: the mesh is the area-1 surface; t is in its units of area.
 */
#include "topology.h"

#include <math.h>
#include <stdlib.h>

#include "spectral.h"

/* How much heavier a pinned vertex is in M: it moves 1e-6 of what it would free. */
#define PIN_WEIGHT 1e6

/* Vertices on an edge of one face (an open border the caps left: a glued seam, a loop
 * through a pinched vertex) or of more than two (non-manifold), and the vertices of the
 * caps' faces (from first_cap_face on: the cap and its rim) are pinned, by a mass
 * PIN_WEIGHT times theirs. Why the borders: under the flow a free border shrinks along its
 * own curvature, so two halves glued along a seam would pull apart from each other (a
 * sphere cut in two and glued: eigenvalues 3.4 % off the whole sphere's, free, where
 * tests/test_glue.c asks for 0.5 %, which pinned they are within); pinned, the border is
 * the boundary condition of the flow. Why the caps: a cap is a construction (a cone of the
 * rim's resolution, core/holes.c), not a scanned surface with noise, and the flow would
 * round the crease between cap and rim, a shape no skull has: with the caps free, the
 * copies with 10 % of their area cut away were found 87.5 % of the time, with them pinned
 * 90.6 % (full bench, session 10). */
static int pin_borders(const swkdd_mesh *m, size_t first_cap_face, double *mass,
                       swkdd_error *e)
{
    swkdd_edges edges;
    if (swkdd_edges_build(m, &edges, e) < 0)
        return -1;
    unsigned char *pinned = calloc(m->nv, 1);
    if (!pinned) {
        swkdd_edges_free(&edges);
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for fairing");
    }
    for (size_t i = 0; i < edges.ne; i++)
        if (swkdd_edge_faces(&edges, i) != 2)
            pinned[edges.edge_v[2 * i]] = pinned[edges.edge_v[2 * i + 1]] = 1;
    for (size_t t = first_cap_face; t < m->nf; t++)
        pinned[m->tri[3 * t]] = pinned[m->tri[3 * t + 1]] = pinned[m->tri[3 * t + 2]] = 1;
    for (size_t v = 0; v < m->nv; v++)
        if (pinned[v])
            mass[v] *= PIN_WEIGHT;
    free(pinned);
    swkdd_edges_free(&edges);
    return 0;
}

/* t = 1 / (8 * 4 pi k): see above. */
static double fairing_time(int k) { return 1.0 / (8.0 * 4.0 * M_PI * (double)k); }

/* x' = (M + t L)^-1 M x for the three coordinates; through the shifted factorisation
 * the eigensolver uses, K = L - sigma M with sigma = -1 / t, so x' = K^-1 (M x / t). */
static int solve_coordinates(swkdd_mesh *m, const swkdd_csc *L, const double *mass, double t,
                             swkdd_error *e)
{
    int n = (int)m->nv;
    double sigma = -1.0 / t;
    swkdd_chol *c = swkdd_chol_factor(L, mass, &sigma, e);
    double *b = swkdd_alloc_array((size_t)n, sizeof *b);
    double *x = swkdd_alloc_array((size_t)n, sizeof *x);
    int rc = c && b && x ? 0 : -1;
    if (c && (!b || !x))
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for fairing %d vertices", n);
    for (int d = 0; rc == 0 && d < 3; d++) {
        for (int i = 0; i < n; i++)
            b[i] = -sigma * mass[i] * m->xyz[3 * (size_t)i + d];
        rc = swkdd_chol_solve_one(c, b, x, e);
        for (int i = 0; rc == 0 && i < n; i++)
            m->xyz[3 * (size_t)i + d] = x[i];
    }
    swkdd_chol_free(c);
    free(b);
    free(x);
    return rc;
}

int swkdd_mesh_fair(swkdd_mesh *m, swkdd_laplacian kind, int k, size_t first_cap_face,
                    swkdd_error *e)
{
    if (m->nv == 0)
        return 0;
    swkdd_csc L = {0};
    double *mass = swkdd_alloc_array(m->nv, sizeof *mass);
    if (!mass)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for fairing %zu vertices",
                               m->nv);
    int rc = swkdd_laplacian_build(m, kind, &L, mass, e);
    if (rc == 0)
        rc = pin_borders(m, first_cap_face, mass, e);
    if (rc == 0)
        rc = solve_coordinates(m, &L, mass, fairing_time(k), e);
    swkdd_csc_free(&L);
    free(mass);
    return rc;
}
