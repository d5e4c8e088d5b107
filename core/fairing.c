/*
 * fairing.c — implicit fairing of the prepared surface before its spectrum is taken
 * (params.fairing = implicit; docs/method.md "Fairing").
 *
 * Why: vertex noise (a scanner's or a CT segmentation's, of the order of the mesh's own
 * edge) roughens the surface at the finest scale, and a rough surface has another
 * intrinsic geometry: its area, its geodesics and so the whole spectrum move, by an amount
 * that depends on the noise, not on the skull. On the benchmark the default ranking found
 * 69 % of the copies with noise of 0.6 mean edge and 56 % at 1.0 before this step, and
 * 100 % and 91 % after it (docs/benchmarks.md, format 4).
 *
 * What: one backward-Euler step of the mean-curvature flow (Desbrun, Meyer, Schroeder and
 * Barr 1999, "Implicit fairing of irregular meshes using diffusion and curvature flow",
 * SIGGRAPH), (M + t L) x' = M x for each coordinate, with the cotangent stiffness L and the
 * lumped mass M of the surface as it is (the Laplacian the parameters name), the vertices
 * of open borders, of non-manifold edges and of the caps pinned (pin_borders), solved by
 * conjugate gradients (cg_solve), or where those do not converge (slivers) by a Cholesky
 * factorisation (cholesky_solve). It is a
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
 * a sphere only shrinks, which the rescaling to area 1 undoes; a turned and shifted mesh
 * is faired into the turned and shifted result (solved about its centroid, by block CG:
 * solve_coordinates, cg_solve); pieces are faired each on
 * its own (the glue's bridges are not part of L here), so none is pulled towards another.
 * Cost: 13 to 135 conjugate-gradient iterations on the bench's 16 skulls (13 to 76 on the six
 * of 20,000 vertices), 10-40 ms; a skull full of slivers, CG_MOST of them and a Cholesky
 * factorisation (0.43 s in all for the 6,103-vertex test_sliver_skull).
 * Units: the mesh is the area-1 surface; t is in its units of area.
 */
#include "spectral.h"
#include "topology.h"

#include <math.h>
#include <stdlib.h>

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
 * 90.6 % (full bench, format 4). */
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

/* y = (M + t L) x for the three coordinates at once, x and y interleaved (n x 3, as the
 * mesh holds them); L is stored as its upper triangle (laplacian.c). One pass over L serves
 * all three. */
static void apply3(const swkdd_csc *L, const double *mass, double t, const double *x,
                   double *y)
{
    int n = L->n;
    for (size_t i = 0; i < 3 * (size_t)n; i++)
        y[i] = 0.0;
    for (int j = 0; j < n; j++) {
        const double *xj = x + 3 * (size_t)j;
        double acc[3] = {0.0, 0.0, 0.0};
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++) {
            int i = L->rowind[p];
            double v = L->val[p];
            for (int d = 0; d < 3; d++)
                acc[d] += v * x[3 * (size_t)i + d];
            if (i != j)
                for (int d = 0; d < 3; d++)
                    y[3 * (size_t)i + d] += v * xj[d]; /* the mirrored lower entry */
        }
        for (int d = 0; d < 3; d++)
            y[3 * (size_t)j + d] += acc[d];
    }
    for (int i = 0; i < n; i++)
        for (int d = 0; d < 3; d++)
            y[3 * (size_t)i + d] = mass[i] * x[3 * (size_t)i + d] + t * y[3 * (size_t)i + d];
}

/* Solves (M + t L) x' = M x for the three coordinates by conjugate gradients with the
 * diagonal as preconditioner, from x' = x, until the residual is under CG_TOLERANCE of
 * the right-hand side (norms over the three coordinates): 0, or 1 if it is not within
 * CG_MOST iterations (cholesky_solve then takes over). Why not the eigensolver's Cholesky: its
 * factorisation took 60-80 ms of the 50k skull's describe (its target is 1 s), CG 10-38 ms
 * on the bench's 20,000-vertex skulls: the diagonal M dominates tL but at the finest
 * scales, so the system is well conditioned (13 to 135 iterations), and one pass over L per
 * iteration serves the three coordinates. Deterministic: a fixed sequence of
 * floating-point operations. Checked against the Cholesky solution of the same system:
 * within 3.1e-7 on closed bench skulls (coordinates ~0.3), far inside what the eigensolver
 * resolves (residual 1e-5, SWKDD_BLOCK_TOL). */
#define CG_TOLERANCE 1e-8
#define CG_MOST 400

typedef struct {
    double *r, *z, *p, *q, *diag, *start;
} cg_work;

static double dot(const double *a, const double *b, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* Global CG: the three coordinates as one n x 3 block X with one step length and one
 * direction update for all three, from inner products over the whole block. Why not three
 * separate runs: those stop at different iterations and take different steps when the mesh
 * is turned, so the faired skull would depend on its orientation (by ~1e-8, enough to move
 * a farthest-point sample and SWKDD with it: test_pipeline's rigid motion). Block inner
 * products do not change when X turns (X R, R orthogonal), so neither does any step:
 * fairing a turned mesh gives the turned faired mesh, up to rounding. A shift of X changes
 * no residual (L 1 = 0). */
static int cg_solve(const swkdd_csc *L, const double *mass, double t, double *x, cg_work *w)
{
    size_t n3 = 3 * (size_t)L->n;
    apply3(L, mass, t, x, w->q);
    for (size_t i = 0; i < n3; i++) {
        double b = mass[i / 3] * x[i];
        w->r[i] = b - w->q[i];
        w->z[i] = w->r[i] / w->diag[i / 3];
        w->p[i] = w->z[i];
        w->q[i] = b; /* for the norm of b below */
    }
    double rz = dot(w->r, w->z, n3), goal = CG_TOLERANCE * sqrt(dot(w->q, w->q, n3));
    int done = sqrt(dot(w->r, w->r, n3)) <= goal;
    for (int it = 0; it < CG_MOST && !done; it++) {
        apply3(L, mass, t, w->p, w->q);
        double alpha = rz / dot(w->p, w->q, n3), rr = 0.0, rz_new = 0.0;
        for (size_t i = 0; i < n3; i++) {
            x[i] += alpha * w->p[i];
            w->r[i] -= alpha * w->q[i];
            w->z[i] = w->r[i] / w->diag[i / 3];
            rr += w->r[i] * w->r[i];
            rz_new += w->r[i] * w->z[i];
        }
        done = sqrt(rr) <= goal;
        double beta = rz_new / rz;
        rz = rz_new;
        for (size_t i = 0; !done && i < n3; i++)
            w->p[i] = w->z[i] + beta * w->p[i];
    }
    return done ? 0 : 1;
}

/* The fallback when CG has not converged in CG_MOST iterations (3 times the most the
 * bench's skulls take, 135): the same system as (L - sigma M) x' = M x / t, sigma = -1 / t,
 * by the eigensolver's Cholesky factorisation (cholesky.c), one coordinate at a time.
 * Why: sliver triangles, which marching cubes and STL exports leave by the thousand, put
 * cotangent weights of 1 / (their thinness) into L. M + t L stays positive definite, but
 * its condition grows with them and the diagonal preconditioner cannot follow: a skull
 * with a third of its faces split by a vertex 1e-6 of an edge from it took more than 2,000
 * iterations (tests/test_fairing.c, test_sliver_skull), and could not be described. A
 * direct solve does not care; it costs 60-80 ms on 20,000 vertices, only for such meshes.
 * A solve is linear in x, so a turned mesh is still faired alike. */
static int cholesky_solve(const swkdd_csc *L, const double *mass, double t, double *x,
                          double *scratch, swkdd_error *e)
{
    size_t n = (size_t)L->n;
    double sigma = -1.0 / t;
    swkdd_chol *c = swkdd_chol_factor(L, mass, &sigma, e);
    if (!c)
        return -1;
    int rc = 0;
    if (sigma != -1.0 / t) /* the factorisation had to enlarge the shift: another system */
        rc = swkdd_error_set(e, SWKDD_ERR_NUMERIC,
                             "fairing: M + t L is not positive definite (the Laplacian is "
                             "broken)");
    double *b = scratch, *y = scratch + n;
    for (int d = 0; rc == 0 && d < 3; d++) {
        for (size_t i = 0; i < n; i++)
            b[i] = mass[i] * x[3 * i + d] / t;
        rc = swkdd_chol_solve_one(c, b, y, e);
        for (size_t i = 0; rc == 0 && i < n; i++)
            x[3 * i + d] = y[i];
    }
    swkdd_chol_free(c);
    return rc;
}

/* x' = (M + t L)^-1 M x for the three coordinates, in place. */
static int solve_coordinates(swkdd_mesh *m, const swkdd_csc *L, const double *mass, double t,
                             swkdd_error *e)
{
    size_t n = m->nv;
    cg_work w = {swkdd_alloc_array(3 * n, sizeof(double)), swkdd_alloc_array(3 * n, sizeof(double)),
                 swkdd_alloc_array(3 * n, sizeof(double)), swkdd_alloc_array(3 * n, sizeof(double)),
                 swkdd_alloc_array(n, sizeof(double)), swkdd_alloc_array(3 * n, sizeof(double))};
    int rc = w.r && w.z && w.p && w.q && w.diag && w.start
                 ? 0
                 : swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for fairing %zu vertices", n);
    for (size_t j = 0; rc == 0 && j < n; j++) {
        double lj = 0.0; /* the diagonal entry of column j, the last of its upper part */
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            if (L->rowind[p] == (int)j)
                lj = L->val[p];
        w.diag[j] = mass[j] + t * lj;
        if (!(w.diag[j] > 0.0))
            rc = swkdd_error_set(e, SWKDD_ERR_NUMERIC, "fairing: vertex %zu has no mass", j);
    }
    /* Solved about the mass-weighted centroid c, which (M + t L)(x' - c) = M (x - c) allows
     * (L 1 = 0): the residual's goal, relative to |M x|, must not depend on where the mesh
     * lies, or a shifted skull would be faired less closely than the same skull at 0. */
    double c[3] = {0.0, 0.0, 0.0}, total = 0.0;
    for (size_t i = 0; rc == 0 && i < n; i++) {
        total += mass[i];
        for (int d = 0; d < 3; d++)
            c[d] += mass[i] * m->xyz[3 * i + d];
    }
    int centred = rc == 0;
    for (size_t i = 0; centred && i < n; i++)
        for (int d = 0; d < 3; d++)
            m->xyz[3 * i + d] -= c[d] / total;
    for (size_t i = 0; centred && i < 3 * n; i++)
        w.start[i] = m->xyz[i];
    if (rc == 0 && (rc = cg_solve(L, mass, t, m->xyz, &w)) == 1) {
        for (size_t i = 0; i < 3 * n; i++)
            m->xyz[i] = w.start[i];
        rc = cholesky_solve(L, mass, t, m->xyz, w.r, e);
    }
    for (size_t i = 0; centred && i < n; i++)
        for (int d = 0; d < 3; d++)
            m->xyz[3 * i + d] += c[d] / total;
    free(w.r);
    free(w.z);
    free(w.p);
    free(w.q);
    free(w.diag);
    free(w.start);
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
