/*
 * bench_eigs.c — the spectral stage alone, stage by stage: Laplacian (cotan and
 * intrinsic), Cholesky factorisation, block Lanczos (solves, orthogonalisation,
 * Rayleigh-Ritz, restarts, Ritz vectors), residual check; optionally ARPACK for
 * comparison and the accuracy the descriptor sees.
 *
 * Meshes: geodesic spheres of ~10k, ~41k and ~164k vertices and, if present,
 * data/skulls/odedstein_skull.obj (cleaned as the pipeline does), all scaled to area 1.
 * Times are the minimum over --reps runs (the machine is shared; the minimum is the least
 * disturbed run), in ms.
 *
 * Usage: bench_eigs [--reps N] [--k K] [--block B] [--tol T] [--max-basis M]
 *                   [--arpack] [--accuracy] [--quick] [mesh files...]
 *   --accuracy  also solves at tol 1e-11 and reports the eigenvalue difference, the
 *               WKS-weighted spectral projector difference and the SWKDD vector
 *               difference (the descriptor computed from either set of eigenpairs).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "descriptor_stages.h"
#include "load.h"
#include "meshgen.h"
#include "spectral.h"

typedef struct {
    int reps, k, block, max_basis, arpack, accuracy, quick;
    double tol;
} options;

typedef struct {
    double lap_cotan, lap_intr, factor, solve, orth, rr, restart, vectors, residual, eigs;
    double arpack;
    int solves, basis, restarts, arpack_solves, skipped;
    size_t flips;
    double max_residual;
} timing;

static void keep_min(double *slot, double v, int first)
{
    if (first || v < *slot)
        *slot = v;
}

static void scale_to_unit_area(swkdd_mesh *m)
{
    double s = 1.0 / sqrt(swkdd_mesh_area(m, NULL));
    double a[12] = {s, 0, 0, 0, s, 0, 0, 0, s, 0, 0, 0};
    swkdd_mesh_transform(m, a);
}

static void block_options(const options *o, int n, swkdd_eigs_block_opts *bo,
                          swkdd_eigs_block_stats *st)
{
    swkdd_eigs_block_defaults(bo, n, o->k);
    if (o->block)
        bo->block = o->block;
    if (o->max_basis)
        bo->max_basis = o->max_basis;
    if (o->tol > 0)
        bo->tol = o->tol;
    bo->stats = st;
}

/* One timed pass over the stages; returns 0 or -1. */
static int run_once(const swkdd_mesh *m, const options *o, timing *t, int first, double *evals,
                    double *evecs, swkdd_error *e)
{
    int n = (int)swkdd_mesh_vertex_count(m);
    double *mass = malloc((size_t)n * sizeof *mass);
    swkdd_csc L, Li;
    swkdd_intrinsic_info info;
    double t0 = swkdd_now_ms();
    if (swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, e) < 0)
        return -1;
    double t1 = swkdd_now_ms();
    if (swkdd_laplacian_intrinsic(m, &Li, mass, &info, e) < 0)
        return -1;
    double t2 = swkdd_now_ms();
    keep_min(&t->lap_cotan, t1 - t0, first);
    keep_min(&t->lap_intr, t2 - t1, first);
    t->flips = info.flips;
    swkdd_csc_free(&L);
    swkdd_eigs_block_opts bo;
    swkdd_eigs_block_stats st;
    swkdd_eigs_info ei;
    block_options(o, n, &bo, &st);
    double t3 = swkdd_now_ms();
    int rc = swkdd_eigs_block_run(&Li, mass, o->k, &bo, evals, evecs, &ei, e);
    double t4 = swkdd_now_ms();
    if (rc == 0) {
        double r0 = swkdd_now_ms();
        if (swkdd_eigs_residual(&Li, mass, o->k, evals, evecs, &t->max_residual) < 0)
            t->max_residual = NAN; /* out of memory: printed as nan */
        keep_min(&t->residual, swkdd_now_ms() - r0, first);
        keep_min(&t->eigs, t4 - t3 - (swkdd_now_ms() - r0), first); /* without the check */
        keep_min(&t->factor, st.factor_ms, first);
        keep_min(&t->solve, st.solve_ms, first);
        keep_min(&t->orth, st.orth_ms, first);
        keep_min(&t->rr, st.rr_ms, first);
        keep_min(&t->restart, st.restart_ms, first);
        keep_min(&t->vectors, st.vectors_ms, first);
        t->solves = ei.solves;
        t->basis = st.basis;
        t->skipped = st.global_skipped;
        t->restarts = ei.iterations;
    }
    if (rc == 0 && o->arpack && first) {
        double *ev = malloc((size_t)o->k * sizeof *ev), *vv = malloc((size_t)n * o->k * sizeof *vv);
        double a0 = swkdd_now_ms();
        rc = swkdd_eigs_sparse(&Li, mass, o->k, ev, vv, &ei, e);
        t->arpack = swkdd_now_ms() - a0;
        t->arpack_solves = ei.solves;
        free(ev);
        free(vv);
    }
    swkdd_csc_free(&Li);
    free(mass);
    return rc;
}

/* The SWKDD vector from eigenpairs, as the pipeline computes it (default parameters). */
static int descriptor_vector(const swkdd_mesh *m, const double *mass, const double *evals,
                             const double *evecs, int k, double *out)
{
    swkdd_params p;
    swkdd_params_init(&p);
    int n = (int)swkdd_mesh_vertex_count(m), first = swkdd_first_nonzero_mode(evals, k);
    int kept = k - first, ms = p.samples < n ? p.samples : n;
    double *w = malloc((size_t)k * sizeof *w), *mu = malloc((size_t)ms * sizeof *mu);
    int *samples = malloc((size_t)ms * sizeof *samples);
    double *psi = malloc((size_t)ms * kept * sizeof *psi), cdf[256], svd[256];
    swkdd_error e;
    int rc = swkdd_wks_weights(evals + first, kept, p.energies, p.wks_variance, w, &e);
    if (rc == 0)
        rc = swkdd_sample_farthest(swkdd_mesh_vertices(m), mass, n, ms, samples, mu, &e) < 0;
    if (rc == 0) {
        for (int a = 0; a < ms; a++)
            for (int i = 0; i < kept; i++)
                psi[(size_t)a * kept + i] = sqrt(w[i]) * evecs[(size_t)(first + i) * n + samples[a]];
        rc = swkdd_wkdd_vectors(psi, ms, kept, mu, p.bins, p.cdf_range, out, cdf, svd, &e);
    }
    free(w);
    free(mu);
    free(samples);
    free(psi);
    return rc;
}

/* Default tolerance against 1e-11: eigenvalues, weighted projector, SWKDD vector. */
static void accuracy(const swkdd_mesh *m, const options *o)
{
    int n = (int)swkdd_mesh_vertex_count(m), k = o->k;
    double *mass = malloc((size_t)n * sizeof *mass);
    double *ev[2], *vv[2];
    swkdd_csc L;
    swkdd_error e;
    if (swkdd_laplacian_build(m, SWKDD_LAPLACIAN_INTRINSIC, &L, mass, &e) < 0)
        return;
    for (int s = 0; s < 2; s++) {
        ev[s] = malloc((size_t)k * sizeof *ev[s]);
        vv[s] = malloc((size_t)n * k * sizeof *vv[s]);
        swkdd_eigs_block_opts bo;
        block_options(o, n, &bo, NULL);
        if (s == 1)
            bo.tol = 1e-11;
        if (swkdd_eigs_block_run(&L, mass, k, &bo, ev[s], vv[s], NULL, &e) < 0) {
            printf("  accuracy: %s\n", e.text);
            return;
        }
    }
    double dval = 0, sw = 0, cross = 0, *w = calloc((size_t)k, sizeof *w);
    for (int i = 1; i < k; i++)
        dval = fmax(dval, fabs(ev[0][i] - ev[1][i]) / ev[1][i]);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_wks_weights(ev[1] + 1, k - 1, p.energies, p.wks_variance, w + 1, &e);
    /* ||sum w_i (phi_i phi_i' - psi_i psi_i')||_F^2 in the M inner product. */
    for (int i = 1; i < k; i++) {
        sw += w[i] * w[i];
        for (int j = 1; j < k; j++) {
            double d = 0;
            for (int q = 0; q < n; q++)
                d += vv[0][(size_t)i * n + q] * mass[q] * vv[1][(size_t)j * n + q];
            cross += w[i] * w[j] * d * d;
        }
    }
    double dv[2][256], dmax = 0, dmean = 0;
    int ok = descriptor_vector(m, mass, ev[0], vv[0], k, dv[0]) == 0 &&
             descriptor_vector(m, mass, ev[1], vv[1], k, dv[1]) == 0;
    for (int j = 0; ok && j < p.bins; j++) {
        dmax = fmax(dmax, fabs(dv[0][j] - dv[1][j]));
        dmean += fabs(dv[0][j] - dv[1][j]) / p.bins;
    }
    printf("  accuracy vs tol 1e-11: eigenvalues %.2e rel, weighted projector %.2e rel, "
           "SWKDD max |diff| %.2e, similarity 1 - %.2e\n",
           dval, sqrt(fabs(2 * sw - 2 * cross) / sw), dmax, 1 - exp(-dmean));
    for (int s = 0; s < 2; s++) {
        free(ev[s]);
        free(vv[s]);
    }
    free(w);
    free(mass);
    swkdd_csc_free(&L);
}

static void bench_mesh(const char *name, const swkdd_mesh *m, const options *o)
{
    int n = (int)swkdd_mesh_vertex_count(m);
    double *evals = malloc((size_t)o->k * sizeof *evals);
    double *evecs = malloc((size_t)n * o->k * sizeof *evecs);
    timing t;
    memset(&t, 0, sizeof t);
    swkdd_error e;
    for (int r = 0; r < o->reps; r++)
        if (run_once(m, o, &t, r == 0, evals, evecs, &e) < 0) {
            printf("%-24s %7d  error: %s\n", name, n, e.text);
            free(evals);
            free(evecs);
            return;
        }
    printf("%-24s %7d %6.1f %6.1f %6zu | %6.1f %6.1f %6.1f %5.1f %5.1f %6.1f | %7.1f %6.1f | "
           "%4d %4d %2d %8.1e skip %d",
           name, n, t.lap_cotan, t.lap_intr, t.flips, t.factor, t.solve, t.orth, t.rr,
           t.restart, t.vectors, t.eigs, t.residual, t.solves, t.basis, t.restarts,
           t.max_residual, t.skipped);
    if (o->arpack)
        printf(" | arpack %7.1f ms, %d solves", t.arpack, t.arpack_solves);
    printf("\n");
    if (o->accuracy)
        accuracy(m, o);
    free(evals);
    free(evecs);
}

static swkdd_mesh *load_mesh(const char *path)
{
    char *data;
    size_t size;
    swkdd_error e;
    if (cli_read_file(path, &data, &size, &e) < 0)
        return NULL;
    swkdd_mesh *m = swkdd_mesh_read(data, size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
    free(data);
    swkdd_mesh_stats st;
    if (m && swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &st, &e) < 0) {
        swkdd_mesh_free(m);
        return NULL;
    }
    if (m)
        scale_to_unit_area(m);
    return m;
}

static int parse_options(int argc, char **argv, options *o, int *first_file)
{
    memset(o, 0, sizeof *o);
    o->reps = 3;
    o->k = 100;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--arpack"))
            o->arpack = 1;
        else if (!strcmp(a, "--accuracy"))
            o->accuracy = 1;
        else if (!strcmp(a, "--quick"))
            o->quick = 1;
        else if (v && !strcmp(a, "--reps") && ++i)
            o->reps = atoi(v);
        else if (v && !strcmp(a, "--k") && ++i)
            o->k = atoi(v);
        else if (v && !strcmp(a, "--block") && ++i)
            o->block = atoi(v);
        else if (v && !strcmp(a, "--max-basis") && ++i)
            o->max_basis = atoi(v);
        else if (v && !strcmp(a, "--tol") && ++i)
            o->tol = atof(v);
        else
            return -1;
    }
    *first_file = i;
    return o->reps > 0 && o->k > 0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    options o;
    int first_file;
    if (parse_options(argc, argv, &o, &first_file) < 0) {
        fprintf(stderr, "usage: bench_eigs [--reps N] [--k K] [--block B] [--tol T] "
                        "[--max-basis M] [--arpack] [--accuracy] [--quick] [meshes...]\n");
        return 2;
    }
    printf("k = %d; ms, minimum of %d runs; lapl = cotan / intrinsic (+flips), eigs = block "
           "Lanczos on the intrinsic operator\n",
           o.k, o.reps);
    printf("%-24s %7s %6s %6s %6s | %6s %6s %6s %5s %5s %6s | %7s %6s | %4s %4s %2s %8s\n",
           "mesh", "n", "cotan", "intr", "flips", "factor", "solve", "orth", "rr", "rst", "vec",
           "eigs", "check", "slv", "m", "rs", "resid");
    if (first_file < argc) {
        for (int i = first_file; i < argc; i++) {
            swkdd_mesh *m = load_mesh(argv[i]);
            if (m)
                bench_mesh(argv[i], m, &o);
            else
                printf("%s: cannot read\n", argv[i]);
            swkdd_mesh_free(m);
        }
        return 0;
    }
    int levels[3] = {5, 6, 7};
    for (int l = 0; l < (o.quick ? 2 : 3); l++) {
        swkdd_mesh *m = meshgen_icosphere(levels[l]);
        scale_to_unit_area(m);
        char name[32];
        snprintf(name, sizeof name, "icosphere(%d)", levels[l]);
        bench_mesh(name, m, &o);
        swkdd_mesh_free(m);
    }
    swkdd_mesh *skull = load_mesh("data/skulls/odedstein_skull.obj");
    if (skull)
        bench_mesh("odedstein_skull.obj", skull, &o);
    swkdd_mesh_free(skull);
    return 0;
}
