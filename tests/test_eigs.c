/*
 * test_eigs.c — the eigensolvers (SPEC §4): block Lanczos (default), ARPACK (reference)
 * and dense LAPACK (oracle).
 *
 * References and tolerances are stated at each check: the analytic spectra of the unit
 * sphere (lambda * area = 4 pi l (l + 1), multiplicity 2l + 1) and of the unit square with
 * Neumann boundary (pi^2 (a^2 + b^2)), with errors that must shrink under refinement, and
 * dense dsygvd as the oracle for the sparse solvers.
 */
#include "check.h"
#include "chol_internal.h"
#include "internal.h"
#include "mesh_io_util.h"
#include "meshgen.h"
#include "spectral.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int n, k;
    swkdd_csc L;
    double *mass, *evals, *evecs;
    swkdd_eigs_info info;
} problem;

typedef int solver(const swkdd_csc *, const double *, int, double *, double *,
                   swkdd_eigs_info *, swkdd_error *);

static void scale_to_unit_area(swkdd_mesh *m)
{
    double s = 1.0 / sqrt(swkdd_mesh_area(m, NULL));
    double a[12] = {s, 0, 0, 0, s, 0, 0, 0, s, 0, 0, 0};
    swkdd_mesh_transform(m, a);
}

/* Builds the operator of m (scaled to area 1) and solves with f; returns 0 or -1. */
static int setup(problem *p, swkdd_mesh *m, swkdd_laplacian kind, int k, solver *f)
{
    swkdd_error e;
    scale_to_unit_area(m);
    memset(p, 0, sizeof *p);
    p->n = (int)swkdd_mesh_vertex_count(m);
    p->k = k;
    p->mass = malloc((size_t)p->n * sizeof *p->mass);
    p->evals = malloc((size_t)k * sizeof *p->evals);
    p->evecs = malloc((size_t)p->n * k * sizeof *p->evecs);
    if (swkdd_laplacian_build(m, kind, &p->L, p->mass, &e) < 0) {
        CHECK(0, "laplacian: %s", e.text);
        return -1;
    }
    if (f(&p->L, p->mass, k, p->evals, p->evecs, &p->info, &e) < 0) {
        CHECK(0, "eigensolver: %s", e.text);
        return -1;
    }
    return 0;
}

static void release(problem *p)
{
    swkdd_csc_free(&p->L);
    free(p->mass);
    free(p->evals);
    free(p->evecs);
}

static double m_dot(const problem *p, const double *a, const double *b)
{
    double s = 0;
    for (int i = 0; i < p->n; i++)
        s += a[i] * p->mass[i] * b[i];
    return s;
}

/* max |Phi' M Phi - I|. */
static double orthonormality(const problem *p)
{
    double worst = 0;
    for (int i = 0; i < p->k; i++)
        for (int j = 0; j <= i; j++) {
            double d = m_dot(p, p->evecs + (size_t)i * p->n, p->evecs + (size_t)j * p->n);
            worst = fmax(worst, fabs(d - (i == j)));
        }
    return worst;
}

/* Generic checks every solver's output must pass. */
static void check_contract(const problem *p, const char *what)
{
    int ascending = 1, signs = 1;
    for (int i = 1; i < p->k; i++)
        ascending &= p->evals[i] >= p->evals[i - 1];
    for (int i = 0; i < p->k; i++) {
        const double *v = p->evecs + (size_t)i * p->n;
        int at = 0;
        for (int j = 1; j < p->n; j++)
            if (fabs(v[j]) > fabs(v[at]))
                at = j;
        signs &= v[at] > 0;
    }
    CHECK(ascending, "%s: eigenvalues ascending", what);
    CHECK(signs, "%s: largest |entry| of every vector is positive", what);
    CHECK(fabs(p->evals[0]) < 1e-8, "%s: lambda_1 = %.3g ~ 0 (constant mode)", what, p->evals[0]);
    double orth = orthonormality(p);
    CHECK(orth < 1e-8, "%s: max |Phi'M Phi - I| = %.3g (tol 1e-8)", what, orth);
    /* Residual in the M^-1 norm relative to max(1, lambda); 1e-3 allows the block
     * solver's default tolerance on fine meshes, garbage would be ~1. */
    CHECK(p->info.max_residual < 1e-3, "%s (%s): max residual %.3g (tol 1e-3)", what,
          p->info.method, p->info.max_residual);
}

/* Sphere: eigenvalue cluster l (indices l^2 .. l^2 + 2l) against 4 pi l (l + 1); returns
 * the worst relative error of the cluster means for l = 1..lmax, checks multiplicities. */
static double sphere_error(const problem *p, int lmax, double spread, const char *what)
{
    double worst = 0;
    for (int l = 1; l <= lmax; l++) {
        double exact = 4 * M_PI * l * (l + 1), lo = INFINITY, hi = -INFINITY, mean = 0;
        for (int i = l * l; i < (l + 1) * (l + 1); i++) {
            lo = fmin(lo, p->evals[i]);
            hi = fmax(hi, p->evals[i]);
            mean += p->evals[i] / (2 * l + 1);
        }
        worst = fmax(worst, fabs(mean - exact) / exact);
        /* Multiplicity 2l+1: the cluster is tight and well apart from its neighbours. */
        double next = (l + 1) * (l + 1) < p->k ? p->evals[(l + 1) * (l + 1)] : INFINITY;
        double prev = p->evals[l * l - 1];
        CHECK((hi - lo) / exact < spread && next > 1.2 * hi && prev < 0.8 * lo,
              "%s: l = %d cluster of %d [%.5g, %.5g], neighbours %.5g / %.5g", what, l, 2 * l + 1,
              lo, hi, prev, next);
    }
    return worst;
}

static void test_sphere_spectrum(void)
{
    /* Refinement 3 (642 vertices) and 4 (2562), through swkdd_eigs (block path), k = 25 =
     * l 0..4. Stated tolerances: cluster means within 5% / 1.5%, and the error must fall
     * by at least 3x per refinement (P1 elements converge O(h^2): ~4x). */
    problem p3, p4;
    swkdd_mesh *m3 = meshgen_icosphere(3), *m4 = meshgen_icosphere(4);
    if (setup(&p3, m3, SWKDD_LAPLACIAN_COTAN, 25, swkdd_eigs) == 0 &&
        setup(&p4, m4, SWKDD_LAPLACIAN_COTAN, 25, swkdd_eigs) == 0) {
        check_contract(&p3, "sphere r3");
        check_contract(&p4, "sphere r4");
        /* Icosahedral symmetry splits the l = 3, 4 clusters slightly: spread < 1%. */
        double e3 = sphere_error(&p3, 4, 0.01, "sphere r3");
        double e4 = sphere_error(&p4, 4, 0.01, "sphere r4");
        CHECK(e3 < 0.05, "sphere r3 (%s): worst relative error %.4f (tol 0.05)", p3.info.method, e3);
        CHECK(e4 < 0.015, "sphere r4 (%s): worst relative error %.4f (tol 0.015)", p4.info.method, e4);
        CHECK(e4 < e3 / 3, "sphere error shrinks with refinement: %.4g -> %.4g", e3, e4);
    }
    release(&p3);
    release(&p4);
    swkdd_mesh_free(m3);
    swkdd_mesh_free(m4);
}

/* Neumann square: sorted pi^2 (a^2 + b^2), a, b >= 0. */
static void square_exact(double *out, int k)
{
    int count = 0;
    for (int s = 0; count < k; s++)
        for (int a = 0; a * a <= s && count < k; a++) {
            int b2 = s - a * a, b = (int)lround(sqrt((double)b2));
            if (b * b == b2)
                out[count++] = M_PI * M_PI * s;
        }
}

static double square_error(const problem *p, const double *exact, int k)
{
    double worst = 0;
    for (int i = 1; i < k; i++)
        worst = fmax(worst, fabs(p->evals[i] - exact[i]) / exact[i]);
    return worst;
}

static void test_square_spectrum(void)
{
    /* 20 x 20 cells (dense) and 40 x 40 (block), first 15 eigenvalues (up to
     * a^2 + b^2 = 13, multiplicities 1, 2, 1, 2, 2, 1, 2, 2, 2 included). Tolerances:
     * 2.5% and 0.7%, error shrinking at least 3x. */
    int k = 15;
    double exact[15];
    square_exact(exact, k);
    CHECK(fabs(exact[1] - M_PI * M_PI) < 1e-12 && fabs(exact[2] - M_PI * M_PI) < 1e-12 &&
              fabs(exact[3] - 2 * M_PI * M_PI) < 1e-12,
          "analytic square spectrum table");
    problem a, b;
    swkdd_mesh *ma = meshgen_grid(20, 20), *mb = meshgen_grid(40, 40);
    if (setup(&a, ma, SWKDD_LAPLACIAN_COTAN, k, swkdd_eigs) == 0 &&
        setup(&b, mb, SWKDD_LAPLACIAN_COTAN, k, swkdd_eigs) == 0) {
        check_contract(&a, "square 20");
        check_contract(&b, "square 40");
        double ea = square_error(&a, exact, k), eb = square_error(&b, exact, k);
        CHECK(ea < 0.025, "square 20 (%s): worst relative error %.4f (tol 0.025)", a.info.method, ea);
        CHECK(eb < 0.007, "square 40 (%s): worst relative error %.4f (tol 0.007)", b.info.method, eb);
        CHECK(eb < ea / 3, "square error shrinks with refinement: %.4g -> %.4g", ea, eb);
    }
    release(&a);
    release(&b);
    swkdd_mesh_free(ma);
    swkdd_mesh_free(mb);
}

/* Eigenvalues agree to rel_tol (absolute for lambda ~ 0) and every vector of a lies in
 * the span of b's vectors of (nearly) the same eigenvalue: sum of squared M-cosines
 * >= 1 - vec_tol. */
static void check_agree(const problem *a, const problem *b, double rel_tol, double vec_tol,
                        const char *what)
{
    double worst_val = 0, worst_vec = 0;
    for (int i = 0; i < a->k; i++) {
        double scale = fmax(fabs(b->evals[i]), 1.0);
        worst_val = fmax(worst_val, fabs(a->evals[i] - b->evals[i]) / scale);
        double captured = 0;
        for (int j = 0; j < b->k; j++)
            if (fabs(b->evals[j] - a->evals[i]) <= 1e-6 * scale + 1e-9) {
                double c = m_dot(a, a->evecs + (size_t)i * a->n, b->evecs + (size_t)j * b->n);
                captured += c * c;
            }
        worst_vec = fmax(worst_vec, 1 - captured);
    }
    CHECK(worst_val <= rel_tol, "%s: eigenvalues differ by %.3g relative (tol %.1g)", what,
          worst_val, rel_tol);
    CHECK(worst_vec <= vec_tol, "%s: eigenvector subspaces differ by %.3g (tol %.1g)", what,
          worst_vec, vec_tol);
}

static int block_tight(const swkdd_csc *L, const double *mass, int k, double *evals,
                       double *evecs, swkdd_eigs_info *info, swkdd_error *error)
{
    swkdd_eigs_block_opts o;
    swkdd_eigs_block_defaults(&o, L->n, k);
    o.tol = 1e-10;
    return swkdd_eigs_block_run(L, mass, k, &o, evals, evecs, info, error);
}

static swkdd_mesh *jittered_sphere(int subdivisions)
{
    swkdd_mesh *m = meshgen_icosphere(subdivisions);
    meshgen_jitter(m, 0.02, 11); /* breaks the icosahedral symmetry: distinct eigenvalues */
    return m;
}

static void test_solvers_agree(void)
{
    /* 642-vertex jittered sphere, k = 25 (l 0..4: a clear gap after the last one).
     * Reference: dense dsygvd. ARPACK (tol 1e-12) and the block solver at tol 1e-10 must
     * match it to 1e-8 in eigenvalues and 1e-8 in subspaces; at its default tolerance the
     * block solver must still give eigenvalues to 1e-8. */
    problem d, s, bt, bd;
    swkdd_mesh *m[4];
    for (int i = 0; i < 4; i++)
        m[i] = jittered_sphere(3);
    if (setup(&d, m[0], SWKDD_LAPLACIAN_COTAN, 25, swkdd_eigs_dense) == 0 &&
        setup(&s, m[1], SWKDD_LAPLACIAN_COTAN, 25, swkdd_eigs_sparse) == 0 &&
        setup(&bt, m[2], SWKDD_LAPLACIAN_COTAN, 25, block_tight) == 0 &&
        setup(&bd, m[3], SWKDD_LAPLACIAN_COTAN, 25, swkdd_eigs_block) == 0) {
        check_contract(&d, "dense");
        check_contract(&s, "arpack");
        check_contract(&bt, "block tol 1e-10");
        check_contract(&bd, "block default");
        check_agree(&s, &d, 1e-8, 1e-8, "arpack vs dense");
        check_agree(&bt, &d, 1e-8, 1e-8, "block(1e-10) vs dense");
        check_agree(&bd, &d, 1e-8, 1e-4, "block(default) vs dense");
    }
    release(&d);
    release(&s);
    release(&bt);
    release(&bd);
    for (int i = 0; i < 4; i++)
        swkdd_mesh_free(m[i]);
}

static void test_block_vs_arpack_k100(void)
{
    /* The production case: k = 100 on a 2562-vertex jittered sphere; block (default
     * tolerance) against ARPACK (tol 1e-12). Eigenvalues to 1e-8; the default tolerance
     * leaves individual vectors of close pairs less sharp, so subspaces to 1e-3. */
    problem s, b;
    swkdd_mesh *m1 = jittered_sphere(4), *m2 = jittered_sphere(4);
    if (setup(&s, m1, SWKDD_LAPLACIAN_COTAN, 100, swkdd_eigs_sparse) == 0 &&
        setup(&b, m2, SWKDD_LAPLACIAN_COTAN, 100, swkdd_eigs_block) == 0) {
        check_contract(&s, "arpack k100");
        check_contract(&b, "block k100");
        check_agree(&b, &s, 1e-8, 1e-3, "block vs arpack, k = 100");
    }
    release(&s);
    release(&b);
    swkdd_mesh_free(m1);
    swkdd_mesh_free(m2);
}

static void test_determinism(void)
{
    /* Same input, same bits: block and ARPACK, twice each. */
    solver *f[2] = {swkdd_eigs_block, swkdd_eigs_sparse};
    for (int s = 0; s < 2; s++) {
        problem a, b;
        swkdd_mesh *m1 = jittered_sphere(3), *m2 = jittered_sphere(3);
        if (setup(&a, m1, SWKDD_LAPLACIAN_INTRINSIC, 30, f[s]) == 0 &&
            setup(&b, m2, SWKDD_LAPLACIAN_INTRINSIC, 30, f[s]) == 0)
            CHECK(!memcmp(a.evals, b.evals, 30 * sizeof *a.evals) &&
                      !memcmp(a.evecs, b.evecs, (size_t)a.n * 30 * sizeof *a.evecs),
                  "%s: two runs bit-identical", a.info.method);
        release(&a);
        release(&b);
        swkdd_mesh_free(m1);
        swkdd_mesh_free(m2);
    }
}

static void test_determinism_threaded(void)
{
    /* A mesh big enough for the two-thread solve (tree split) and threaded BLAS: the
     * block solver must still give the same bits twice. */
    problem a, b;
    swkdd_mesh *m1 = meshgen_icosphere(5), *m2 = meshgen_icosphere(5);
    meshgen_jitter(m1, 0.002, 4);
    meshgen_jitter(m2, 0.002, 4);
    if (setup(&a, m1, SWKDD_LAPLACIAN_INTRINSIC, 20, swkdd_eigs_block) == 0 &&
        setup(&b, m2, SWKDD_LAPLACIAN_INTRINSIC, 20, swkdd_eigs_block) == 0)
        CHECK(!memcmp(a.evals, b.evals, 20 * sizeof *a.evals) &&
                  !memcmp(a.evecs, b.evecs, (size_t)a.n * 20 * sizeof *a.evecs),
              "block solver on %d vertices: two runs bit-identical", a.n);
    release(&a);
    release(&b);
    swkdd_mesh_free(m1);
    swkdd_mesh_free(m2);
}

static void test_too_few_vertices(void)
{
    /* 12 vertices: k = 11 needs 13. Every solver refuses with SWKDD_ERR_MESH. */
    solver *f[4] = {swkdd_eigs, swkdd_eigs_dense, swkdd_eigs_sparse, swkdd_eigs_block};
    swkdd_mesh *m = meshgen_icosphere(0);
    swkdd_csc L;
    double mass[12], evals[11], evecs[12 * 11];
    swkdd_error e;
    CHECK(swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, &e) == 0, "icosahedron");
    for (int s = 0; s < 4; s++) {
        e.code = SWKDD_OK;
        int rc = f[s](&L, mass, 11, evals, evecs, NULL, &e);
        CHECK(rc < 0 && e.code == SWKDD_ERR_MESH, "solver %d: n = 12 < k + 2 = 13 refused (%s)",
              s, e.text);
    }
    /* k = 10 fits: the dense path answers, l = 0..2 clusters (1 + 3 + 5) visible. */
    CHECK(swkdd_eigs(&L, mass, 10, evals, evecs, NULL, &e) == 0, "k = 10 on 12 vertices");
    swkdd_csc_free(&L);
    swkdd_mesh_free(m);
}

static void test_two_components(void)
{
    /* Two disjoint spheres: two zero modes. The block solver deflates the constant and
     * must find the second; dense is the reference (1e-8, absolute for the zeros). */
    problem d, b;
    swkdd_mesh *m1 = meshgen_disjoint_spheres(3, 1.0, 0.7), *m2 = meshgen_disjoint_spheres(3, 1.0, 0.7);
    meshgen_jitter(m1, 0.01, 5);
    meshgen_jitter(m2, 0.01, 5);
    if (setup(&d, m1, SWKDD_LAPLACIAN_COTAN, 20, swkdd_eigs_dense) == 0 &&
        setup(&b, m2, SWKDD_LAPLACIAN_COTAN, 20, block_tight) == 0) {
        CHECK(fabs(b.evals[1]) < 1e-8 && b.evals[2] > 1.0, "second zero mode found: %.3g, %.3g",
              b.evals[1], b.evals[2]);
        check_agree(&b, &d, 1e-8, 1e-6, "two components: block vs dense");
    }
    release(&d);
    release(&b);
    swkdd_mesh_free(m1);
    swkdd_mesh_free(m2);
}

typedef struct {
    solver *f;
    problem p;
    swkdd_mesh *m;
    int rc;
} job;

static void *run_job(void *arg)
{
    job *j = arg;
    j->rc = setup(&j->p, j->m, SWKDD_LAPLACIAN_COTAN, 25, j->f);
    return NULL;
}

static void test_threads(void)
{
    /* Two threads at once in ARPACK (serialised by its mutex) and in the block solver:
     * results bit-identical to a serial run. Without the mutex ARPACK's SAVE'd state
     * makes this fail about one round in three, hence four rounds. */
    solver *f[2] = {swkdd_eigs_sparse, swkdd_eigs_block};
    for (int round = 0; round < 8; round++) {
        int s = round % 2;
        job jobs[3];
        pthread_t t[2];
        for (int i = 0; i < 3; i++) {
            jobs[i].f = f[s];
            jobs[i].m = jittered_sphere(3);
        }
        run_job(&jobs[2]);
        for (int i = 0; i < 2; i++)
            pthread_create(&t[i], NULL, run_job, &jobs[i]);
        for (int i = 0; i < 2; i++)
            pthread_join(t[i], NULL);
        for (int i = 0; i < 2; i++)
            CHECK(jobs[i].rc == 0 && jobs[2].rc == 0 &&
                      !memcmp(jobs[i].p.evals, jobs[2].p.evals, 25 * sizeof(double)) &&
                      !memcmp(jobs[i].p.evecs, jobs[2].p.evecs, 642 * 25 * sizeof(double)),
                  "solver %d, thread %d: same result as serial", s, i);
        for (int i = 0; i < 3; i++) {
            release(&jobs[i].p);
            swkdd_mesh_free(jobs[i].m);
        }
    }
}

static void test_intrinsic_sphere(void)
{
    /* The intrinsic operator through the default solver: the contract holds and the sphere
     * spectrum is as good as cotan's (jitter makes some faces non-Delaunay). */
    problem p;
    swkdd_mesh *m = jittered_sphere(3);
    if (setup(&p, m, SWKDD_LAPLACIAN_INTRINSIC, 25, swkdd_eigs) == 0) {
        check_contract(&p, "intrinsic sphere");
        double e = sphere_error(&p, 4, 0.03, "intrinsic sphere"); /* jitter splits: 3% */
        CHECK(e < 0.05, "intrinsic jittered sphere: worst relative error %.4f (tol 0.05)", e);
    }
    release(&p);
    swkdd_mesh_free(m);
}

/* max |a - b| / max |b| over n x b values. */
static double rel_diff(const double *a, const double *b, size_t count)
{
    double d = 0, s = 0;
    for (size_t i = 0; i < count; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        s = fmax(s, fabs(b[i]));
    }
    return d / s;
}

static void test_block_solve_paths(void)
{
    /* The row-major block solve against CHOLMOD's own solve, column by column, on a mesh
     * big enough for the two-thread tree split, in every threading mode and for block
     * widths that use the 4-, 2- and 1-chunk kernels (tolerance 1e-12 relative: the tree
     * split adds partial sums in another order). The tree split must also be
     * bit-reproducible. */
    swkdd_mesh *m = meshgen_icosphere(5);
    meshgen_jitter(m, 0.002, 9);
    problem p;
    memset(&p, 0, sizeof p);
    scale_to_unit_area(m);
    int n = (int)swkdd_mesh_vertex_count(m);
    p.mass = malloc((size_t)n * sizeof *p.mass);
    swkdd_error e;
    double sigma = swkdd_eigs_shift(p.mass, n);
    CHECK(swkdd_laplacian_build(m, SWKDD_LAPLACIAN_INTRINSIC, &p.L, p.mass, &e) == 0, "laplacian");
    sigma = swkdd_eigs_shift(p.mass, n);
    swkdd_chol *c = swkdd_chol_factor(&p.L, p.mass, &sigma, &e);
    CHECK(c != NULL, "factor: %s", e.text);
    CHECK(c && c->split.ok && c->split.balance < 0.6 && c->split.top_share < 0.3,
          "tree split planned: balance %.2f, top %.2f", c ? c->split.balance : 0.0,
          c ? c->split.top_share : 0.0);
    int widths[3] = {40, 16, 5};
    for (int w = 0; c && w < 3; w++) {
        int b = widths[w];
        double *x0 = malloc((size_t)n * b * sizeof *x0), *ref = malloc((size_t)n * b * sizeof *ref);
        double *x = malloc((size_t)n * b * sizeof *x), *x2 = malloc((size_t)n * b * sizeof *x2);
        double *work = swkdd_chol_work_alloc(n, b);
        uint64_t s = 17;
        for (size_t i = 0; i < (size_t)n * b; i++)
            x0[i] = 2 * meshgen_random(&s) - 1;
        for (int q = 0; q < b; q++) /* reference: K^-1 M x by CHOLMOD, one column each */
        {
            double *mx = malloc((size_t)n * sizeof *mx);
            for (int i = 0; i < n; i++)
                mx[i] = p.mass[i] * x0[(size_t)q * n + i];
            swkdd_chol_solve_one(c, mx, ref + (size_t)q * n, &e);
            free(mx);
        }
        int modes[4] = {SWKDD_CHOL_AUTO, SWKDD_CHOL_ONE, SWKDD_CHOL_COLUMNS, SWKDD_CHOL_TREE};
        for (int md = 0; md < 4; md++) {
            swkdd_chol_set_mode(c, modes[md]);
            memcpy(x, x0, (size_t)n * b * sizeof *x);
            CHECK(swkdd_chol_solve_block(c, b, x, n, p.mass, NULL, work, &e) == 0, "solve");
            double d = rel_diff(x, ref, (size_t)n * b);
            CHECK(d < 1e-12, "block solve b = %d mode %d vs cholmod_solve: %.3g", b, modes[md], d);
        }
        swkdd_chol_set_mode(c, SWKDD_CHOL_TREE);
        memcpy(x, x0, (size_t)n * b * sizeof *x);
        memcpy(x2, x0, (size_t)n * b * sizeof *x2);
        swkdd_chol_solve_block(c, b, x, n, p.mass, NULL, work, &e);
        swkdd_chol_solve_block(c, b, x2, n, p.mass, NULL, work, &e);
        CHECK(!memcmp(x, x2, (size_t)n * b * sizeof *x), "tree split b = %d bit-reproducible", b);
        free(x0);
        free(ref);
        free(x);
        free(x2);
        free(work);
    }
    swkdd_chol_free(c);
    release(&p);
    swkdd_mesh_free(m);
}

static void test_residual_detects_garbage(void)
{
    /* The residual check (swkdd_eigs_residual) on the dense oracle's pairs is tiny; with
     * the eigenvalues shifted by 1%, or a vector replaced by a mix of two, it is large.
     * Stated: exact < 1e-10, garbage > 1e-3 (= SWKDD_RESIDUAL_MAX, swkdd_eigs's limit). */
    problem d;
    swkdd_mesh *m = jittered_sphere(2);
    if (setup(&d, m, SWKDD_LAPLACIAN_COTAN, 20, swkdd_eigs_dense) == 0) {
        double exact = 1, shifted = 0, mixed = 0;
        CHECK(swkdd_eigs_residual(&d.L, d.mass, 20, d.evals, d.evecs, &exact) == 0, "residual");
        CHECK(exact < 1e-10, "exact pairs: residual %.3g", exact);
        double ev[20];
        for (int i = 0; i < 20; i++)
            ev[i] = d.evals[i] * 1.01;
        CHECK(swkdd_eigs_residual(&d.L, d.mass, 20, ev, d.evecs, &shifted) == 0, "residual");
        CHECK(shifted > SWKDD_RESIDUAL_MAX, "eigenvalues off by 1%%: residual %.3g", shifted);
        double *v = d.evecs + 5 * (size_t)d.n, *w = d.evecs + 12 * (size_t)d.n;
        for (int i = 0; i < d.n; i++)
            v[i] = (v[i] + w[i]) / sqrt(2.0);
        CHECK(swkdd_eigs_residual(&d.L, d.mass, 20, d.evals, d.evecs, &mixed) == 0, "residual");
        CHECK(mixed > SWKDD_RESIDUAL_MAX, "mixed vector: residual %.3g", mixed);
    }
    release(&d);
    swkdd_mesh_free(m);
}

static void test_needle_vertices(void)
{
    /* Skull a decimated to 6.5 % (~960 vertices) has vertices of mass 1e-9..1e-14 of the
     * mean. Their values are polished from their rows (eigs_polish.c), and the block
     * solver alone, without the dispatcher's ARPACK fallback, must meet the residual
     * bound (SWKDD_RESIDUAL_MAX) for both operators; eigenvalues agree with ARPACK to
     * 1e-8 and the contract holds. */
    swkdd_error e = {0};
    swkdd_mesh *m = io_read_skull("openforge_skull_a.stl");
    if (!m)
        return;
    swkdd_mesh_stats st;
    if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, &e) < 0 ||
        swkdd_mesh_simplify(m, (size_t)(0.065 * swkdd_mesh_face_count(m)), &e) < 0 ||
        swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &st, &e) < 0) {
        CHECK(0, "skull a decimates: %s", e.text);
        swkdd_mesh_free(m);
        return;
    }
    for (int kind = 0; kind < 2; kind++) {
        problem b, a;
        swkdd_mesh *m1 = swkdd_mesh_copy(m), *m2 = swkdd_mesh_copy(m);
        if (setup(&b, m1, (swkdd_laplacian)kind, 100, swkdd_eigs_block) == 0 &&
            setup(&a, m2, (swkdd_laplacian)kind, 100, swkdd_eigs_sparse) == 0) {
            double total = 0, lightest = INFINITY;
            for (int i = 0; i < b.n; i++) {
                total += b.mass[i];
                lightest = fmin(lightest, b.mass[i]);
            }
            CHECK(lightest < 1e-6 * total / b.n, "%s: lightest vertex %.2g of the mean",
                  swkdd_laplacian_name(kind), lightest / (total / b.n));
            check_contract(&b, swkdd_laplacian_name(kind));
            CHECK(b.info.max_residual <= SWKDD_RESIDUAL_MAX, "%s: block residual %.3g",
                  swkdd_laplacian_name(kind), b.info.max_residual);
            double worst = 0;
            for (int i = 1; i < 100; i++)
                worst = fmax(worst, fabs(b.evals[i] - a.evals[i]) / a.evals[i]);
            CHECK(worst < 1e-8, "%s: block vs arpack eigenvalues %.3g", swkdd_laplacian_name(kind),
                  worst);
        }
        release(&b);
        release(&a);
        swkdd_mesh_free(m1);
        swkdd_mesh_free(m2);
    }
    swkdd_mesh_free(m);
}

static void test_factor_shift_retry(void)
{
    /* A path-graph Laplacian made slightly indefinite at one vertex (like rounding in a
     * needle-ridden mesh): the first shift fails, a 100x larger one succeeds and is
     * reported; a clearly indefinite matrix is a NUMERIC error. */
    enum { N = 50 };
    int row[N - 1], col[N - 1];
    double val[N - 1], mass[N];
    for (int i = 0; i + 1 < N; i++) {
        row[i] = i;
        col[i] = i + 1;
        val[i] = -1.0;
    }
    for (int i = 0; i < N; i++)
        mass[i] = 1.0 / N;
    swkdd_csc L;
    swkdd_error e;
    CHECK(swkdd_csc_from_offdiag(N, N - 1, row, col, val, &L, &e) == 0, "path Laplacian");
    double sigma0 = swkdd_eigs_shift(mass, N), sigma = sigma0;
    L.val[L.colptr[1] - 1] += 2.0 * sigma0; /* vertex 0 lowered by 2 |sigma|: 1'K1 < 0 */
    swkdd_chol *c = swkdd_chol_factor(&L, mass, &sigma, &e);
    CHECK(c && fabs(sigma - 100 * sigma0) < 1e-15, "retry with sigma %.3g (first %.3g)", sigma,
          sigma0);
    swkdd_chol_free(c);
    L.val[L.colptr[1] - 1] -= 10.0; /* hopeless */
    sigma = sigma0;
    c = swkdd_chol_factor(&L, mass, &sigma, &e);
    CHECK(!c && e.code == SWKDD_ERR_NUMERIC, "indefinite matrix refused: %s", e.text);
    swkdd_csc_free(&L);
}

int main(void)
{
    test_sphere_spectrum();
    test_square_spectrum();
    test_solvers_agree();
    test_block_vs_arpack_k100();
    test_determinism();
    test_determinism_threaded();
    test_too_few_vertices();
    test_two_components();
    test_threads();
    test_intrinsic_sphere();
    test_factor_shift_retry();
    test_residual_detects_garbage();
    test_block_solve_paths();
    test_needle_vertices();
    return check_report("test_eigs");
}
