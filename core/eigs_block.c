/*
 * eigs_block.c — the fast sparse eigensolver: block shift-invert Lanczos with full
 * reorthogonalisation and thick restarts, on multi-right-hand-side Cholesky solves.
 *
 * Why not only ARPACK: single-vector Lanczos spends its time in memory-bound single
 * solves (~4 ms each on a 50k-vertex skull) and BLAS-2 reorthogonalisation; a block of b
 * right-hand sides reads the factor once (chol_solve.c) and every dense step is BLAS-3.
 * ARPACK stays as the reference path (eigs_sparse.c); tests check the two agree, and
 * bench/bench_eigs --arpack compares their speed.
 *
 * The operator is T = (L - sigma M)^-1 M, self-adjoint in the M inner product <u, v> =
 * u' M v, with eigenvalues theta = 1 / (lambda - sigma) (the largest theta is the
 * smallest lambda) and the eigenvectors phi themselves. The basis is M-orthonormal, so
 * Ritz vectors come out M-orthonormal with no change of variables: working with
 * x = M^(1/2) phi instead would need phi = x / sqrt(m_i) at the end, which blows up the
 * rounding at vertices of near-zero mass (needle-only vertices of real skulls) into
 * residuals of 1e5 and more.
 *
 * Krylov decomposition kept throughout: T Q_m = Q_m H + Q_next E, with Q_m the m columns
 * T has been applied to, H = <Q_m, T Q_m> (taken from the orthogonalisation
 * coefficients), Q_next the next block and E its b x m coupling. A Ritz pair
 * (theta, Q_m y) has residual M-norm ||E y||; it has converged when ||E y|| <= tol theta.
 *
 * The constant vector is an exact eigenvector (L 1 = 0 by construction), so it is
 * deflated: every block is kept M-orthogonal to it and it is prepended as the first
 * eigenpair. Its theta = 1 / |sigma| would otherwise dominate the spectrum of T. Further
 * zero modes (several components) are found like any others.
 *
 * The new blocks are M-orthonormalised in eigs_block_orth.c.
 *
 * Deterministic: fixed pseudo-random start block, fixed block sizes and thread split.
 */
#include "krylov.h"

#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Basis memory is capped (n x max_basis doubles); beyond it the solver restarts. */
#define BASIS_BYTES_MAX ((size_t)768 << 20)

void swkdd_eigs_block_defaults(swkdd_eigs_block_opts *o, int n, int k)
{
    o->block = 8; /* measured fastest (bench_eigs --block): fewer solves and a smaller basis */
    o->max_basis = 4 * k + 64;
    size_t cap = BASIS_BYTES_MAX / sizeof(double) / (size_t)(n > 0 ? n : 1);
    if ((size_t)o->max_basis > cap)
        o->max_basis = (int)cap;
    o->keep = 0; /* 0: halfway between the wanted pairs and max_basis */
    o->tol = SWKDD_BLOCK_TOL;
    o->max_restarts = 50;
    o->stats = NULL;
}



/* Applies T to the next block (columns m..m+b) and orthonormalises the result into
 * columns m+b..m+2b: H gains row and column block m, E becomes the new coupling. */
static int krylov_extend(krylov *kr, int m, uint64_t *seed, swkdd_error *error)
{
    int n = kr->n, b = kr->b, ldh = kr->ldh, ldc = m + b;
    double *next = kr->q + (size_t)m * n, *w = next + (size_t)b * n, r[b * b];
    memcpy(w, next, (size_t)n * b * sizeof *w);
    double t0 = swkdd_now_ms();
    if (swkdd_chol_solve_block(kr->chol, b, w, n, kr->mass, NULL, kr->work, error) < 0)
        return -1;
    kr->solves += b;
    double t1 = swkdd_now_ms();
    /* The pass over the whole basis may be skipped on every other block (see
     * eigs_block_orth.c): the loss of orthogonality it leaves is estimated far below the
     * sqrt(eps) Lanczos needs, the next block restores full orthogonality, and skipping
     * halves the memory traffic that dominates. */
    if (swkdd_krylov_orthonormalise(kr, m + b, kr->local_start, 1, w, kr->coef, r, seed) < 0)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the eigensolver");
    kr->st.solve_ms += t1 - t0;
    kr->st.orth_ms += swkdd_now_ms() - t1;
    kr->local_start = m; /* the next block couples to this one and itself */
    const double *cf = kr->coef; /* cf(i, j) = q_i' T q_(m+j), i < m + b */
    for (int j = 0; j < b; j++) {
        for (int i = 0; i < m; i++) {
            double v = cf[i + (size_t)j * ldc];
            kr->h[i + (size_t)(m + j) * ldh] = v;
            kr->h[(m + j) + (size_t)i * ldh] = v;
        }
        for (int i = 0; i < b; i++) /* the diagonal block, symmetrised */
            kr->h[(m + i) + (size_t)(m + j) * ldh] =
                0.5 * (cf[(m + i) + (size_t)j * ldc] + cf[(m + j) + (size_t)i * ldc]);
    }
    memset(kr->e, 0, (size_t)b * ldh * sizeof *kr->e);
    for (int j = 0; j < b; j++)
        memcpy(kr->e + (size_t)(m + j) * b, r + (size_t)j * b, (size_t)b * sizeof *r);
    return 0;
}

/* Rayleigh-Ritz on the m applied columns for the nvec largest Ritz values. H = Q T Q' by
 * Householder tridiagonalisation (dsytrd; the only m^3 part), then MRRR on the wanted
 * index range of T (dstemr; dsyevr would take the slow bisection path for a range). The
 * residual estimates need only E y_i = (E Q) z_i, so the Ritz vectors y = Q z are formed
 * (ritz_vectors) only once they are used: at convergence or before a restart.
 * theta descending in theta[0..nvec), residual estimates in res. */
static int rayleigh_ritz(krylov *kr, int m, int nvec, double *theta, double *res)
{
    int b = kr->b;
    double *a = kr->rr_a, *z = kr->rr_z, *tau = kr->rr_tau, *w = kr->rr_w;
    double *d = kr->rr_d, *e = kr->rr_e, *eq = kr->rr_eq, *ey = kr->rr_ey;
    lapack_int found = 0, tryrac = 1;
    for (int j = 0; j < m; j++)
        memcpy(a + (size_t)j * m, kr->h + (size_t)j * kr->ldh, (size_t)m * sizeof *a);
    if (LAPACKE_dsytrd(LAPACK_COL_MAJOR, 'U', m, a, m, d, e, tau) != 0 ||
        LAPACKE_dstemr(LAPACK_COL_MAJOR, 'V', 'I', m, d, e, 0.0, 0.0, m - nvec + 1, m, &found, w,
                       z, m, nvec, kr->rr_support, &tryrac) != 0 ||
        found != nvec)
        return -1;
    /* (E Q)' = Q' E': apply Q' to the b columns of E'. */
    for (int j = 0; j < m; j++)
        for (int i = 0; i < b; i++)
            eq[j + (size_t)i * m] = kr->e[i + (size_t)j * b];
    if (LAPACKE_dormtr(LAPACK_COL_MAJOR, 'L', 'U', 'T', m, b, a, m, tau, eq, m) != 0)
        return -1;
    cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, b, nvec, m, 1.0, eq, m, z, m, 0.0, ey,
                b);
    for (int i = 0; i < nvec; i++) { /* ascending -> descending */
        theta[i] = w[nvec - 1 - i];
        res[i] = cblas_dnrm2(b, ey + (size_t)(nvec - 1 - i) * b, 1);
    }
    kr->rr_m = m;
    kr->rr_nvec = nvec;
    return 0;
}

/* The Ritz vectors y (m x nvec, column i for theta[i]) of the last rayleigh_ritz. */
static int ritz_vectors(krylov *kr, double *y)
{
    int m = kr->rr_m, nvec = kr->rr_nvec;
    if (LAPACKE_dormtr(LAPACK_COL_MAJOR, 'L', 'U', 'N', m, nvec, kr->rr_a, m, kr->rr_tau,
                       kr->rr_z, m) != 0)
        return -1;
    for (int i = 0; i < nvec; i++)
        memcpy(y + (size_t)i * m, kr->rr_z + (size_t)(nvec - 1 - i) * m, (size_t)m * sizeof *y);
    return 0;
}

/* Thick restart: the first p Ritz vectors become the basis, the next block follows
 * them, H becomes diag(theta_1..p) and E its coupling E y_1..p (full: the next block
 * couples to all of them, hence local_start = 0). */
static void thick_restart(krylov *kr, int m, int p, const double *theta, const double *y,
                          double *tmp)
{
    int n = kr->n, b = kr->b, ldh = kr->ldh;
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, p, m, 1.0, kr->q, n, y, m, 0.0,
                tmp, n);
    memcpy(kr->q, tmp, (size_t)n * p * sizeof *tmp);
    memmove(kr->q + (size_t)p * n, kr->q + (size_t)m * n, (size_t)n * b * sizeof *kr->q);
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, b, p, m, 1.0, kr->e, b, y, m, 0.0,
                tmp, b);
    memset(kr->e, 0, (size_t)b * ldh * sizeof *kr->e);
    memcpy(kr->e, tmp, (size_t)b * p * sizeof *tmp);
    memset(kr->h, 0, (size_t)ldh * ldh * sizeof *kr->h);
    for (int i = 0; i < p; i++)
        kr->h[i + (size_t)i * ldh] = theta[i];
    kr->local_start = 0;
}

/* Largest relative residual estimate over the wanted Ritz pairs. */
static double worst_residual(const double *theta, const double *res, int want)
{
    double worst = 0.0;
    for (int i = 0; i < want; i++) {
        double r = res[i] / theta[i];
        if (!(r <= worst))
            worst = r;
    }
    return worst;
}

/* Columns to add before the next Rayleigh-Ritz step. The residual falls faster and faster
 * as the basis grows (superlinear convergence), so the rate seen so far overestimates the
 * distance, early on by far: aim one block short of the estimate and never jump more than
 * MAX_JUMP blocks. A check costs a few ms (rayleigh_ritz); overshooting costs whole
 * blocks. */
#define MAX_JUMP 4
#define FIRST_CHECK 3 /* x the wanted pairs: basis size of the first check */
static int next_check(double worst, double prev_worst, int grown, double tol, int b)
{
    if (!(prev_worst > worst) || !(worst > tol) || grown <= 0)
        return b;
    double per_column = log(prev_worst / worst) / grown;
    double blocks = log(worst / tol) / per_column / b - 1.0;
    return (blocks >= MAX_JUMP ? MAX_JUMP : blocks >= 1.0 ? (int)blocks : 1) * b;
}

static void krylov_free(krylov *kr)
{
    free(kr->q);
    free(kr->h);
    free(kr->e);
    free(kr->coef);
    free(kr->scratch);
    free(kr->work);
    free(kr->one);
    free(kr->mw);
    free(kr->rr_a);
    free(kr->rr_z);
    free(kr->rr_tau);
    free(kr->rr_w);
    free(kr->rr_d);
    free(kr->rr_e);
    free(kr->rr_eq);
    free(kr->rr_ey);
    free(kr->rr_support);
}

static int krylov_alloc(krylov *kr)
{
    size_t n = (size_t)kr->n, cols = (size_t)kr->ldh;
    kr->q = swkdd_alloc_big(n * cols, sizeof *kr->q);
    kr->h = swkdd_calloc_array(cols * cols, sizeof *kr->h);
    kr->e = swkdd_calloc_array((size_t)kr->b * cols, sizeof *kr->e);
    kr->coef = swkdd_alloc_array(cols * kr->b, sizeof *kr->coef);
    kr->scratch = swkdd_alloc_array(cols * kr->b, sizeof *kr->scratch);
    kr->work = swkdd_chol_work_alloc(kr->n, kr->b);
    kr->one = swkdd_alloc_array(n, sizeof *kr->one);
    kr->mw = swkdd_alloc_array(n * kr->b, sizeof *kr->mw);
    kr->rr_a = swkdd_alloc_array(cols * cols, sizeof *kr->rr_a);
    kr->rr_z = swkdd_alloc_array(cols * cols, sizeof *kr->rr_z);
    kr->rr_tau = swkdd_alloc_array(cols, sizeof *kr->rr_tau);
    kr->rr_w = swkdd_alloc_array(cols, sizeof *kr->rr_w);
    kr->rr_d = swkdd_alloc_array(cols, sizeof *kr->rr_d);
    kr->rr_e = swkdd_alloc_array(cols, sizeof *kr->rr_e);
    kr->rr_eq = swkdd_alloc_array(cols * kr->b, sizeof *kr->rr_eq);
    kr->rr_ey = swkdd_alloc_array(cols * kr->b, sizeof *kr->rr_ey);
    kr->rr_support = swkdd_alloc_array(2 * cols, sizeof *kr->rr_support);
    return kr->q && kr->h && kr->e && kr->coef && kr->scratch &&
                   kr->work && kr->one && kr->mw && kr->rr_a && kr->rr_z && kr->rr_tau &&
                   kr->rr_w && kr->rr_d && kr->rr_e && kr->rr_eq && kr->rr_ey && kr->rr_support
               ? 0
               : -1;
}

/* The start: the deflated unit vector, then a pseudo-random orthonormal block. */
static int krylov_start(krylov *kr, uint64_t *seed)
{
    int n = kr->n;
    double total = 0.0, r[kr->b * kr->b];
    for (int i = 0; i < n; i++)
        total += kr->mass[i];
    for (int i = 0; i < n; i++)
        kr->one[i] = 1.0 / sqrt(total);
    for (size_t i = 0; i < (size_t)n * kr->b; i++)
        kr->q[i] = swkdd_krylov_random(seed);
    kr->local_start = 0;
    return swkdd_krylov_orthonormalise(kr, 0, 0, 0, kr->q, NULL, r, seed);
}

/* Eigenpair j (ascending lambda) from Ritz pair j-1, behind the constant mode. */
static void write_pairs(const krylov *kr, int m, int k, double sigma, const double *theta,
                        const double *y, double *evals, double *evecs)
{
    int n = kr->n;
    evals[0] = 0.0;
    memcpy(evecs, kr->one, (size_t)n * sizeof *evecs);
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, k - 1, m, 1.0, kr->q, n, y, m,
                0.0, evecs + n, n);
    for (int j = 1; j < k; j++)
        evals[j] = sigma + 1.0 / theta[j - 1];
}

/* Block size, basis and restart sizes that fit n; -1 if n is too small for k. */
static int plan(krylov *kr, const swkdd_eigs_block_opts *o, int n, int want, int *keep)
{
    int b = o->block > 0 ? o->block : 16;
    int mmax = o->max_basis;
    while (b > 1 && (mmax > n - 1 - b || mmax < want + 2 * b)) {
        if (mmax > n - 1 - b)
            mmax = n - 1 - b;
        if (mmax < want + 2 * b)
            b /= 2;
    }
    if (mmax > n - 1 - b)
        mmax = n - 1 - b;
    if (b < 1 || mmax < want + b)
        return -1;
    *keep = o->keep > 0 ? o->keep : (want + mmax) / 2;
    if (*keep < want)
        *keep = want;
    if (*keep > mmax - b)
        *keep = mmax - b;
    kr->b = b;
    kr->mmax = mmax;
    kr->ldh = mmax + b;
    return *keep >= want ? 0 : -1;
}

/* Grows the basis, checking convergence on a schedule, restarting when it is full.
 * Returns the basis size m with the converged Ritz pairs in theta/y, or -1. */
static int iterate(krylov *kr, int want, int keep, const swkdd_eigs_block_opts *o,
                   double *theta, double *y, double *res, double *tmp, int *restarts,
                   swkdd_error *error)
{
    uint64_t seed = 0x9E3779B97F4A7C15ull;
    if (krylov_start(kr, &seed) < 0)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the eigensolver");
    /* No wanted set converges before the basis is ~3x its size (4x with the default
     * tolerance on every skull tried), so the first Rayleigh-Ritz waits for that. */
    int m = 0, check_at = FIRST_CHECK * want > want + kr->b ? FIRST_CHECK * want : want + kr->b;
    int last_m = 0;
    double last_worst = 0.0;
    for (;;) {
        if (m + kr->b > kr->mmax) {
            if (*restarts == o->max_restarts)
                return swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                                       "eigensolver did not converge in %d restarts", *restarts);
            double t = swkdd_now_ms();
            thick_restart(kr, m, keep, theta, y, tmp);
            kr->st.restart_ms += swkdd_now_ms() - t;
            m = keep;
            (*restarts)++;
            check_at = m + kr->b;
            last_worst = 0.0;
        }
        if (krylov_extend(kr, m, &seed, error) < 0)
            return -1;
        m += kr->b;
        if (m < check_at && m + kr->b <= kr->mmax)
            continue;
        double t = swkdd_now_ms();
        int restart_next = m + kr->b > kr->mmax;
        if (rayleigh_ritz(kr, m, restart_next ? keep : want, theta, res) < 0)
            return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Rayleigh-Ritz step failed");
        kr->theta_max = fmax(kr->theta_max, theta[0]);
        double worst = worst_residual(theta, res, want);
        if ((worst <= o->tol || restart_next) && ritz_vectors(kr, y) < 0)
            return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Rayleigh-Ritz step failed");
        kr->st.rr_ms += swkdd_now_ms() - t;
        if (worst <= o->tol)
            return m;
        check_at = m + next_check(worst, last_worst, m - last_m, o->tol, kr->b);
        last_worst = worst;
        last_m = m;
    }
}

int swkdd_eigs_block_run(const swkdd_csc *L, const double *mass, int k,
                         const swkdd_eigs_block_opts *opts, double *evals, double *evecs,
                         swkdd_eigs_info *info, swkdd_error *error)
{
    int n = L->n, want = k - 1, keep = 0;
    if (k < 1 || n < k + 2)
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "%d vertices: k = %d eigenpairs need at least %d", n, k, k + 2);
    krylov kr = {0};
    kr.n = n;
    if (plan(&kr, opts, n, want, &keep) < 0)
        return swkdd_error_set(error, SWKDD_ERR_USAGE,
                               "block eigensolver: %d vertices are too few for k = %d (use "
                               "the dense solver)",
                               n, k);
    double sigma = swkdd_eigs_shift(mass, n);
    double *theta = swkdd_alloc_array((size_t)kr.ldh, sizeof *theta);
    double *res = swkdd_alloc_array((size_t)kr.ldh, sizeof *res);
    double *y = swkdd_alloc_array((size_t)kr.ldh * kr.ldh, sizeof *y);
    double *tmp = swkdd_alloc_big((size_t)n * keep, sizeof *tmp);
    int rc = -1, restarts = 0;
    if (!theta || !res || !y || !tmp || krylov_alloc(&kr) < 0) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the eigensolver (n = %d)", n);
        goto done;
    }
    kr.mass = mass;
    double t0 = swkdd_now_ms();
    kr.chol = swkdd_chol_factor(L, mass, &sigma, error);
    if (!kr.chol)
        goto done;
    kr.st.factor_ms = swkdd_now_ms() - t0;
    int m = iterate(&kr, want, keep, opts, theta, y, res, tmp, &restarts, error);
    if (m < 0)
        goto done;
    double t1 = swkdd_now_ms();
    write_pairs(&kr, m, k, sigma, theta, y, evals, evecs);
    if (swkdd_eigs_polish(L, mass, k, evals, evecs) < 0) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory (eigenvector polish)");
        goto done;
    }
    swkdd_eigs_fix_signs(n, k, evecs);
    kr.st.vectors_ms = swkdd_now_ms() - t1;
    kr.st.basis = m;
    if (opts->stats)
        *opts->stats = kr.st;
    if (info) {
        info->solves = kr.solves;
        info->iterations = restarts;
        info->method = "block-lanczos";
        if (swkdd_eigs_residual(L, mass, k, evals, evecs, &info->max_residual) < 0) {
            swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory (eigenpair residuals)");
            goto done;
        }
    }
    rc = 0;
done:
    swkdd_chol_free((swkdd_chol *)kr.chol);
    krylov_free(&kr);
    free(theta);
    free(res);
    free(y);
    free(tmp);
    return rc;
}

int swkdd_eigs_block(const swkdd_csc *L, const double *mass, int k, double *evals,
                     double *evecs, swkdd_eigs_info *info, swkdd_error *error)
{
    swkdd_eigs_block_opts opts;
    swkdd_eigs_block_defaults(&opts, L->n, k);
    return swkdd_eigs_block_run(L, mass, k, &opts, evals, evecs, info, error);
}
