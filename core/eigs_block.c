/*
 * eigs_block.c — the fast sparse eigensolver: block shift-invert Lanczos with full
 * reorthogonalisation and thick restarts, on multi-right-hand-side Cholesky solves.
 *
 * Why not only ARPACK: single-vector Lanczos spends its time in memory-bound single
 * solves (~4 ms each on a 50k-vertex skull) and BLAS-2 reorthogonalisation; a block of b
 * right-hand sides reads the factor once (cholesky.c) and every dense step is BLAS-3.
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
 * Deterministic: fixed pseudo-random start block, fixed block sizes and thread split.
 */
#include "spectral.h"

#include <cblas.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GLOBAL_EVERY 2     /* at least every second block gets the global pass */
#define SKIP_LOSS_MAX 1e-12 /* estimated orthogonality loss below which it may be skipped */

/* Basis memory is capped (n x max_basis doubles); beyond it the solver restarts. */
#define BASIS_BYTES_MAX ((size_t)768 << 20)

void swkdd_eigs_block_defaults(swkdd_eigs_block_opts *o, int n, int k)
{
    o->block = 16; /* fewest solves per converged pair that still fills two threads */
    o->max_basis = 4 * k + 64;
    size_t cap = BASIS_BYTES_MAX / sizeof(double) / (size_t)(n > 0 ? n : 1);
    if ((size_t)o->max_basis > cap)
        o->max_basis = (int)cap;
    o->keep = 0; /* 0: halfway between the wanted pairs and max_basis */
    o->tol = SWKDD_BLOCK_TOL;
    o->max_restarts = 50;
    o->stats = NULL;
}

typedef struct {
    int n, b, mmax, ldh;
    const swkdd_chol *chol;
    const double *mass;
    double *mw;        /* n x b: M w, the left factor of every inner product */
    double *q;         /* n x (mmax + b) basis, column-major */
    double *h;         /* ldh x ldh projected matrix, ldh = mmax + b */
    double *e;         /* b x ldh coupling of the next block */
    double *coef;      /* ldh x b orthogonalisation coefficients */
    double *scratch;   /* ldh x b */
    double *work;      /* block solve workspace */
    double *one;       /* the deflated constant mode, M-normalised */
    int local_start;   /* first column the next block couples to (see krylov_extend) */
    int since_global;  /* blocks since the last global orthogonalisation pass */
    double theta_max;  /* largest theta seen (||T q|| and Ritz values) */
    int solves;
    /* Rayleigh-Ritz workspace (ldh-sized): the reduced H, its reflectors, T's vectors */
    double *rr_a, *rr_z, *rr_tau, *rr_w, *rr_d, *rr_e, *rr_eq, *rr_ey;
    lapack_int *rr_support;
    int rr_m, rr_nvec;
    swkdd_eigs_block_stats st;
} krylov;

/* Deterministic xorshift64* in [-1, 1). */
static double rand_sym(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return (double)((x * 0x2545F4914F6CDD1Dull) >> 11) / 4503599627370496.0 - 1.0;
}

/* mw = M w for nb columns. */
static double *mass_times(const krylov *kr, const double *w, int nb)
{
    size_t n = (size_t)kr->n;
    for (int j = 0; j < nb; j++)
        for (size_t i = 0; i < n; i++)
            kr->mw[i + j * n] = kr->mass[i] * w[i + j * n];
    return kr->mw;
}

/* w (n x nb) -= V <V, w> for the m columns V, adding <V, w> to coef (ld ldc) if given. */
static void project(const krylov *kr, const double *v, int m, double *w, int nb, double *coef,
                    int ldc)
{
    int n = kr->n;
    double *c = kr->scratch;
    if (m == 0)
        return;
    const double *mw = mass_times(kr, w, nb);
    cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, m, nb, n, 1.0, v, n, mw, n, 0.0, c, m);
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, nb, m, -1.0, v, n, c, m, 1.0, w,
                n);
    if (coef)
        for (int j = 0; j < nb; j++)
            for (int i = 0; i < m; i++)
                coef[i + (size_t)j * ldc] += c[i + (size_t)j * m];
}

/* Column M-norms (plain sums: the columns are O(1), no overflow to guard). */
static void column_norms(const krylov *kr, const double *w, int nb, double *norms)
{
    const double *m = kr->mass;
    for (int j = 0; j < nb; j++) {
        const double *v = w + (size_t)j * kr->n;
        double s0 = 0.0, s1 = 0.0;
        int i = 0;
        for (; i + 1 < kr->n; i += 2) {
            s0 += m[i] * v[i] * v[i];
            s1 += m[i + 1] * v[i + 1] * v[i + 1];
        }
        if (i < kr->n)
            s0 += m[i] * v[i] * v[i];
        norms[j] = sqrt(s0 + s1);
    }
}

/* Makes w (n x nb) orthogonal to the constant mode and the first m basis columns; the
 * coefficients q_i' w go to coef (ld m). Columns [local, m) hold the large coefficients
 * (in Lanczos, T q_j only couples to q_(j-1) and q_j): two passes there, then one pass
 * over all m, repeated only if it still cancelled much (Kahan-Parlett "twice is enough").
 * With may_skip, the pass over all m is skipped when the loss it would repair is
 * estimated below SKIP_LOSS_MAX. Returns 1 if the global pass ran, 0 if skipped. */
static int orthogonalise(const krylov *kr, int m, int local, int may_skip, double *w, int nb,
                         double *coef)
{
    double before[nb], after[nb];
    for (int pass = 0; pass < 2; pass++) {
        project(kr, kr->one, 1, w, nb, NULL, 0);
        project(kr, kr->q + (size_t)local * kr->n, m - local, w, nb, coef ? coef + local : NULL, m);
    }
    if (local == 0)
        return 1;
    if (may_skip) {
        /* Rounding in T q_j and in the local passes leaves components ~eps theta_max
         * along the old basis; normalising by the new block's norm (~beta) scales them
         * to eps theta_max / beta. Skip the global pass only if that stays tiny. */
        column_norms(kr, w, nb, after);
        double beta = INFINITY;
        for (int j = 0; j < nb; j++)
            beta = fmin(beta, after[j]);
        if (DBL_EPSILON * kr->theta_max / beta < SKIP_LOSS_MAX)
            return 0;
    }
    for (int pass = 0; pass < 3; pass++) {
        column_norms(kr, w, nb, before);
        project(kr, kr->q, m, w, nb, coef, m);
        column_norms(kr, w, nb, after);
        int cancelled = 0;
        for (int j = 0; j < nb; j++)
            cancelled |= !(after[j] > 0.7 * before[j]);
        if (!cancelled)
            break;
    }
    return 1;
}

/* M-orthonormalisation of w by Gram-Schmidt, column after column, each twice: the
 * robust fallback of block_qr (R into r). */
static void gram_schmidt_qr(const krylov *kr, double *w, double *r)
{
    int n = kr->n, b = kr->b;
    memset(r, 0, (size_t)b * b * sizeof *r);
    for (int j = 0; j < b; j++) {
        double *wj = w + (size_t)j * n, norm;
        for (int pass = 0; pass < 2; pass++)
            project(kr, w, j, wj, 1, r + (size_t)j * b, b);
        column_norms(kr, wj, 1, &norm);
        r[j + (size_t)j * b] = norm;
        cblas_dscal(n, norm > 0.0 ? 1.0 / norm : 0.0, wj, 1);
    }
}

/* QR of w in the M inner product (w = Q R, Q' M Q = I) by Cholesky QR applied twice: two
 * BLAS-3 sweeps over w (LAPACK's Householder QR of thin blocks is BLAS-2 and dominated).
 * It is accurate while cond(w) stays well below 1/sqrt(eps); beyond 1e6 (judged from the
 * first factor) or if the Gram matrix is not numerically positive definite, Gram-Schmidt
 * takes over. */
static int block_qr(const krylov *kr, double *w, double *r)
{
    int n = kr->n, b = kr->b;
    double g[b * b], acc[b * b];
    for (int i = 0; i < b * b; i++)
        acc[i] = (i % (b + 1)) == 0; /* identity */
    for (int pass = 0; pass < 2; pass++) {
        const double *mw = mass_times(kr, w, b);
        cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, b, b, n, 1.0, w, n, mw, n, 0.0, g, b);
        int bad = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', b, g, b) != 0;
        double lo = INFINITY, hi = 0.0;
        for (int i = 0; !bad && i < b; i++) {
            lo = fmin(lo, fabs(g[i + (size_t)i * b]));
            hi = fmax(hi, fabs(g[i + (size_t)i * b]));
        }
        if (bad || (pass == 0 && !(lo > 1e-6 * hi))) {
            if (pass == 1)
                return -1; /* cannot happen after a good first pass */
            gram_schmidt_qr(kr, w, r); /* w is untouched so far */
            return 0;
        }
        for (int j = 0; j < b; j++) /* the strict lower part holds the Gram matrix */
            for (int i = j + 1; i < b; i++)
                g[i + (size_t)j * b] = 0.0;
        cblas_dtrsm(CblasColMajor, CblasRight, CblasUpper, CblasNoTrans, CblasNonUnit, n, b, 1.0,
                    g, b, w, n);
        cblas_dtrmm(CblasColMajor, CblasLeft, CblasUpper, CblasNoTrans, CblasNonUnit, b, b, 1.0,
                    g, b, acc, b); /* acc = R_pass acc */
    }
    memcpy(r, acc, sizeof acc);
    return 0;
}

/* Orthonormalises block w against the first m basis columns and within itself (R into
 * r, b x b). Columns that vanish (an invariant subspace was found) are replaced by fresh
 * pseudo-random directions with zero coupling. */
static int orthonormalise(krylov *kr, int m, int local, int may_skip, double *w, double *coef,
                          double *r, uint64_t *seed)
{
    int n = kr->n, b = kr->b;
    double norms[b], after[b];
    int replaced[b];
    column_norms(kr, w, b, norms);
    if (coef)
        memset(coef, 0, (size_t)m * b * sizeof *coef);
    if (coef) /* w = T q (not the start block): ||T q|| <= theta_max */
        for (int j = 0; j < b; j++)
            kr->theta_max = fmax(kr->theta_max, norms[j]);
    int full = orthogonalise(kr, m, local, may_skip, w, b, coef);
    kr->since_global = full ? 0 : kr->since_global + 1;
    kr->st.global_skipped += !full;
    column_norms(kr, w, b, after);
    for (int j = 0; j < b; j++) {
        double *wj = w + (size_t)j * n;
        replaced[j] = !(after[j] > 1e-10 * norms[j]);
        if (replaced[j]) {
            for (int i = 0; i < n; i++)
                wj[i] = rand_sym(seed);
            orthogonalise(kr, m, 0, 1, wj, 1, NULL);
        }
    }
    if (block_qr(kr, w, r) < 0)
        return -1;
    for (int j = 0; j < b; j++)
        if (replaced[j])
            for (int i = 0; i < b; i++)
                r[i + (size_t)j * b] = 0.0;
    return 0;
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
    /* The global pass may be skipped on every other block (see orthogonalise): the loss
     * of orthogonality it leaves is estimated below SKIP_LOSS_MAX, far below the sqrt(eps)
     * that Lanczos needs, the next block restores full orthogonality, and skipping
     * halves the memory traffic that dominates. Skipped blocks keep their tiny
     * components, which perturb Ritz values by as little. */
    int may_skip = kr->since_global + 1 < GLOBAL_EVERY;
    if (orthonormalise(kr, m + b, kr->local_start, may_skip, w, kr->coef, r, seed) < 0)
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
        kr->q[i] = rand_sym(seed);
    kr->local_start = 0;
    return orthonormalise(kr, 0, 0, 1, kr->q, NULL, r, seed);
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
    swkdd_eigs_fix_signs(n, k, evecs);
    kr.st.vectors_ms = swkdd_now_ms() - t1;
    kr.st.basis = m;
    if (opts->stats)
        *opts->stats = kr.st;
    if (info) {
        info->solves = kr.solves;
        info->iterations = restarts;
        info->method = "block-lanczos";
        info->max_residual = swkdd_eigs_residual(L, mass, k, evals, evecs);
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
