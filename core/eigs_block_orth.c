/*
 * eigs_block_orth.c — M-orthonormalising each new block of the block Lanczos basis
 * (eigs_block.c): classical Gram-Schmidt against the basis, then a QR of the block.
 *
 * All inner products are <u, v> = u' M v with the diagonal lumped mass (see eigs_block.c
 * for why the basis lives in that inner product). The passes over the whole basis are the
 * dominant memory traffic of the solver, so they are kept to what the numerics need:
 * two passes against the two blocks that carry large coefficients, one pass over the
 * rest, skipped on every other block when its effect is estimated negligible.
 */
#include "krylov.h"

#include <cblas.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GLOBAL_EVERY 2     /* at least every second block gets the global pass */
#define SKIP_LOSS_MAX 1e-12 /* estimated orthogonality loss below which it may be skipped */

/* Deterministic xorshift64* in [-1, 1). */
double swkdd_krylov_random(uint64_t *s)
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
/* project() against the m columns v and the deflated constant mode together: one pass
 * over w for M w serves both, and the constant's coefficient is just a column sum. */
static void project_with_one(const krylov *kr, const double *v, int m, double *w, int nb,
                             double *coef, int ldc)
{
    size_t n = (size_t)kr->n;
    double *c = kr->scratch, one = kr->one[0], sums[nb];
    for (int j = 0; j < nb; j++) {
        const double *wj = w + j * n;
        double *mwj = kr->mw + j * n, s0 = 0.0, s1 = 0.0;
        size_t i = 0;
        for (; i + 1 < n; i += 2) {
            mwj[i] = kr->mass[i] * wj[i];
            mwj[i + 1] = kr->mass[i + 1] * wj[i + 1];
            s0 += mwj[i];
            s1 += mwj[i + 1];
        }
        if (i < n) {
            mwj[i] = kr->mass[i] * wj[i];
            s0 += mwj[i];
        }
        sums[j] = (s0 + s1) * one * one; /* <one, w> one, per entry */
    }
    if (m > 0) {
        cblas_dgemm(CblasColMajor, CblasTrans, CblasNoTrans, m, nb, (int)n, 1.0, v, (int)n,
                    kr->mw, (int)n, 0.0, c, m);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, (int)n, nb, m, -1.0, v, (int)n, c,
                    m, 1.0, w, (int)n);
        if (coef)
            for (int j = 0; j < nb; j++)
                for (int i = 0; i < m; i++)
                    coef[i + (size_t)j * ldc] += c[i + (size_t)j * m];
    }
    for (int j = 0; j < nb; j++) {
        double *wj = w + j * n;
        for (size_t i = 0; i < n; i++)
            wj[i] -= sums[j];
    }
}

static int orthogonalise(const krylov *kr, int m, int local, int may_skip, double *w, int nb,
                         double *coef)
{
    double before[nb], after[nb];
    for (int pass = 0; pass < 2; pass++)
        project_with_one(kr, kr->q + (size_t)local * kr->n, m - local, w, nb,
                         coef ? coef + local : NULL, m);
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
        project_with_one(kr, kr->q, m, w, nb, coef, m);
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

int swkdd_krylov_orthonormalise(krylov *kr, int m, int local, int may_skip, double *w,
                                double *coef, double *r, uint64_t *seed)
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
    may_skip = may_skip && kr->since_global + 1 < GLOBAL_EVERY;
    int full = orthogonalise(kr, m, local, may_skip, w, b, coef);
    kr->since_global = full ? 0 : kr->since_global + 1;
    kr->st.global_skipped += !full;
    column_norms(kr, w, b, after);
    for (int j = 0; j < b; j++) {
        double *wj = w + (size_t)j * n;
        replaced[j] = !(after[j] > 1e-10 * norms[j]);
        if (replaced[j]) {
            for (int i = 0; i < n; i++)
                wj[i] = swkdd_krylov_random(seed);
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
