/*
 * cholesky.c — one sparse Cholesky factorisation of K = L - sigma M (CHOLMOD, supernodal,
 * its default AMD/METIS ordering choice) and fast solves with it.
 *
 * The eigensolvers apply K^-1 hundreds of times, so the solve is the hot loop. CHOLMOD's
 * own solve keeps the right-hand sides column-major and gathers each supernode's rows
 * across all of them, which on a 50k-vertex mesh costs ~1.7 ms per right-hand side
 * whatever the block size. Here the factor is read once per block and the right-hand sides
 * are kept row-major (one vertex = one contiguous run of b values), so every factor entry
 * drives a vectorisable b-wide multiply-add; the columns are split between two threads.
 * Single right-hand sides (the ARPACK reference path) go through cholmod_solve2.
 *
 * The cholmod_common lives in the swkdd_chol object: nothing is global, and two threads
 * may factor and solve different matrices at once.
 */
#include "spectral.h"

#include <cblas.h>
#include <cholmod.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define CHUNK 8             /* right-hand sides per vector chunk (one AVX-512 register) */
#define DENSE_MIN_COLS 128   /* supernodes at least this wide go to BLAS */
#ifndef THREAD_MIN_WORK
#define THREAD_MIN_WORK 2e6
#endif
/* factor entries x right-hand sides below which one thread */

struct swkdd_chol {
    cholmod_common common;
    cholmod_factor *factor;
    cholmod_dense *y, *e; /* cholmod_solve2 workspace */
    int *iperm;           /* vertex -> position in the factor's order */
    int n;
};

/* K = L - sigma M as a CHOLMOD upper-triangle (stype = 1) matrix. */
static cholmod_sparse *shifted_matrix(const swkdd_csc *L, const double *mass, double sigma,
                                      cholmod_common *cc)
{
    int n = L->n, nnz = L->colptr[n];
    cholmod_sparse *A = cholmod_allocate_sparse((size_t)n, (size_t)n, (size_t)nnz, 1, 1, 1,
                                                CHOLMOD_REAL, cc);
    if (!A)
        return NULL;
    int *ap = A->p, *ai = A->i;
    double *ax = A->x;
    memcpy(ap, L->colptr, ((size_t)n + 1) * sizeof *ap);
    memcpy(ai, L->rowind, (size_t)nnz * sizeof *ai);
    for (int j = 0; j < n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            ax[p] = L->val[p] - (L->rowind[p] == j ? sigma * mass[j] : 0.0);
    return A;
}

void swkdd_chol_free(swkdd_chol *c)
{
    if (!c)
        return;
    cholmod_free_factor(&c->factor, &c->common);
    cholmod_free_dense(&c->y, &c->common);
    cholmod_free_dense(&c->e, &c->common);
    cholmod_finish(&c->common);
    free(c->iperm);
    free(c);
}

static void factor_error(const swkdd_chol *c, int status, double sigma, swkdd_error *error)
{
    if (status == CHOLMOD_OUT_OF_MEMORY || status == CHOLMOD_TOO_LARGE)
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the Cholesky factorisation");
    else if (status == CHOLMOD_NOT_POSDEF)
        swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                        "L - sigma M is not positive definite even at sigma = %.3g (column %d): "
                        "the Laplacian is broken",
                        sigma, c->factor ? (int)c->factor->minor : -1);
    else
        swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Cholesky factorisation failed (%d)", status);
}

/* Numeric factorisation of L - sigma M on the existing analysis. L is positive
 * semidefinite, so K is positive definite for any sigma < 0 in exact arithmetic; a mesh
 * full of clamped needles can leave rounding-level negative directions larger than
 * |sigma| m_i, and then a 100x larger shift is tried (twice at most). Any sigma < 0 gives
 * the same eigenpairs; a larger |sigma| only slows convergence a little. */
static int factorize_shifted(swkdd_chol *c, const swkdd_csc *L, const double *mass,
                             double *sigma)
{
    for (int attempt = 0; attempt < 3; attempt++, *sigma *= 100.0) {
        cholmod_sparse *A = shifted_matrix(L, mass, *sigma, &c->common);
        if (!A)
            return c->common.status;
        if (!c->factor)
            c->factor = cholmod_analyze(A, &c->common);
        if (c->factor)
            cholmod_factorize(A, c->factor, &c->common);
        int status = c->factor ? c->common.status : CHOLMOD_OUT_OF_MEMORY;
        cholmod_free_sparse(&A, &c->common);
        if (status != CHOLMOD_NOT_POSDEF)
            return status;
    }
    *sigma /= 100.0; /* the last one tried */
    return CHOLMOD_NOT_POSDEF;
}

swkdd_chol *swkdd_chol_factor(const swkdd_csc *L, const double *mass, double *sigma,
                              swkdd_error *error)
{
    swkdd_chol *c = calloc(1, sizeof *c);
    if (!c) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the factorisation");
        return NULL;
    }
    cholmod_start(&c->common);
    c->common.print = 0;
    c->common.error_handler = NULL;
    c->common.supernodal = CHOLMOD_SUPERNODAL; /* the row-major solve needs supernodes */
    c->n = L->n;
    int status = factorize_shifted(c, L, mass, sigma);
    if (status != CHOLMOD_OK || !c->factor->is_super || !c->factor->is_ll) {
        factor_error(c, status, *sigma, error);
        swkdd_chol_free(c);
        return NULL;
    }
    const int *perm = c->factor->Perm;
    c->iperm = swkdd_alloc_array((size_t)c->n, sizeof *c->iperm);
    if (!c->iperm) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the factorisation");
        swkdd_chol_free(c);
        return NULL;
    }
    for (int k = 0; k < c->n; k++)
        c->iperm[perm[k]] = k;
    return c;
}

double swkdd_chol_factor_entries(const swkdd_chol *c) { return c->common.lnz; }

int swkdd_chol_solve_one(swkdd_chol *c, const double *b, double *x, swkdd_error *error)
{
    cholmod_dense B = {0}, X = {0}, *px = &X;
    B.nrow = B.nzmax = B.d = (size_t)c->n;
    B.ncol = 1;
    B.x = (void *)b;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    X = B;
    X.x = x;
    if (!cholmod_solve2(CHOLMOD_A, c->factor, &B, NULL, &px, NULL, &c->y, &c->e, &c->common))
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Cholesky solve failed (%d)",
                               c->common.status);
    return 0;
}

/* ---- Row-major block solve -------------------------------------------------------- */

/* Eight right-hand sides of one vertex: one AVX-512 register, two AVX2 or four SSE2
 * registers. The kernels are compiled for each of those (target_clones, chosen once at
 * load time), so the library still runs on any x86-64. */
typedef double v8d __attribute__((vector_size(8 * sizeof(double))));

/* Not under sanitizers: their runtime starts after ifunc resolvers run. */
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define SWKDD_NO_CLONES
#endif
#endif
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && !defined(SWKDD_NO_CLONES)
#define SWKDD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SWKDD_CLONES
#endif

typedef struct {
    const cholmod_factor *f;
    v8d *y;          /* n x ld8 chunks, row-major, in the factor's (permuted) order */
    int ld8;         /* chunks per row */
    int q0, q1;      /* this thread's chunk range */
    double *tmp;     /* maxesize x 8 (q1 - q0) doubles for the BLAS supernodes */
} block_job;

/* The kernels below handle NQ chunks (8 NQ right-hand sides) per pass, NQ = 1, 2 or 4 a
 * compile-time constant: the accumulators are named scalars of vector type (compilers keep
 * those in registers, unlike arrays) and give NQ independent add chains. */
#define ACC_ZERO v8d a0 = {0}, a1 = {0}, a2 = {0}, a3 = {0}
#define ACC_ADD(NQ, l, p)                                                               \
    do {                                                                                \
        a0 += (l) * (p)[0];                                                             \
        if (NQ > 1)                                                                     \
            a1 += (l) * (p)[1];                                                         \
        if (NQ > 2) {                                                                   \
            a2 += (l) * (p)[2];                                                         \
            a3 += (l) * (p)[3];                                                         \
        }                                                                               \
    } while (0)
/* p[t] = (p[t] - a_t) * d, or p[t] -= a_t when d is 0 (no division). */
#define ACC_STORE(NQ, p, d)                                                             \
    do {                                                                                \
        if ((d) != 0.0) {                                                               \
            (p)[0] = ((p)[0] - a0) * (d);                                               \
            if (NQ > 1)                                                                 \
                (p)[1] = ((p)[1] - a1) * (d);                                           \
            if (NQ > 2) {                                                               \
                (p)[2] = ((p)[2] - a2) * (d);                                           \
                (p)[3] = ((p)[3] - a3) * (d);                                           \
            }                                                                           \
        } else {                                                                        \
            (p)[0] -= a0;                                                               \
            if (NQ > 1)                                                                 \
                (p)[1] -= a1;                                                           \
            if (NQ > 2) {                                                               \
                (p)[2] -= a2;                                                           \
                (p)[3] -= a3;                                                           \
            }                                                                           \
        }                                                                               \
    } while (0)

/* Forward solve on supernode s, rows inside it one by one: y_r -= sum_j L(r, j) y_(col j),
 * and a diagonal row is then divided by L(r, r) (the columns before it are final). */
#define DEFINE_FORWARD(NAME, NQ)                                                        \
    SWKDD_CLONES static void NAME(const cholmod_factor *f, size_t s, v8d *y, int ld8)   \
    {                                                                                   \
        const int *super = f->super, *pi = f->pi, *px = f->px;                          \
        const int *rows = (const int *)f->s + pi[s];                                    \
        const double *lsn = (const double *)f->x + px[s];                               \
        int nscol = super[s + 1] - super[s], nsrow = pi[s + 1] - pi[s];                 \
        for (int i = 0; i < nsrow; i++) {                                               \
            int jmax = i < nscol ? i : nscol;                                           \
            ACC_ZERO;                                                                   \
            int j = 0;                                                                  \
            if (NQ == 1) /* two chains, or the add latency bounds the loop */           \
                for (; j + 1 < jmax; j += 2) {                                          \
                    a0 += lsn[i + (size_t)j * nsrow] * y[(size_t)rows[j] * ld8];        \
                    a1 += lsn[i + (size_t)(j + 1) * nsrow] * y[(size_t)rows[j + 1] * ld8]; \
                }                                                                       \
            for (; j < jmax; j++)                                                       \
                ACC_ADD(NQ, lsn[i + (size_t)j * nsrow], y + (size_t)rows[j] * ld8);     \
            if (NQ == 1)                                                                \
                a0 += a1;                                                               \
            double d = i < nscol ? 1.0 / lsn[i + (size_t)i * nsrow] : 0.0;              \
            ACC_STORE(NQ, y + (size_t)rows[i] * ld8, d);                                \
        }                                                                               \
    }

/* Backward solve on supernode s: y_j = (y_j - sum_(i>j) L(i, j) y_(row i)) / L(j, j),
 * columns from the last. */
#define DEFINE_BACKWARD(NAME, NQ)                                                       \
    SWKDD_CLONES static void NAME(const cholmod_factor *f, size_t s, v8d *y, int ld8)   \
    {                                                                                   \
        const int *super = f->super, *pi = f->pi, *px = f->px;                          \
        const int *rows = (const int *)f->s + pi[s];                                    \
        const double *lsn = (const double *)f->x + px[s];                               \
        int nscol = super[s + 1] - super[s], nsrow = pi[s + 1] - pi[s];                 \
        for (int j = nscol - 1; j >= 0; j--) {                                          \
            const double *lj = lsn + (size_t)j * nsrow;                                 \
            ACC_ZERO;                                                                   \
            int i = j + 1;                                                              \
            if (NQ == 1)                                                                \
                for (; i + 1 < nsrow; i += 2) {                                         \
                    a0 += lj[i] * y[(size_t)rows[i] * ld8];                             \
                    a1 += lj[i + 1] * y[(size_t)rows[i + 1] * ld8];                     \
                }                                                                       \
            for (; i < nsrow; i++)                                                      \
                ACC_ADD(NQ, lj[i], y + (size_t)rows[i] * ld8);                          \
            if (NQ == 1)                                                                \
                a0 += a1;                                                               \
            ACC_STORE(NQ, y + (size_t)rows[j] * ld8, 1.0 / lj[j]);                      \
        }                                                                               \
    }

/* Big supernodes (a dense nscol-wide trapezoid) go to BLAS: their own rows k1..k2 are
 * contiguous in the row-major block, i.e. a column-major (8 NQ) x nscol matrix with
 * leading dimension 8 ld8, and the rows below are gathered/scattered through tmp. */
static void forward_dense(const cholmod_factor *f, size_t s, double *y, int ld, int b,
                          double *tmp)
{
    const int *super = f->super, *pi = f->pi, *px = f->px, *rows = (const int *)f->s + pi[s];
    const double *lsn = (const double *)f->x + px[s];
    int k1 = super[s], nscol = super[s + 1] - k1, nsrow = pi[s + 1] - pi[s];
    int nrect = nsrow - nscol;
    double *yd = y + (size_t)k1 * ld;
    cblas_dtrsm(CblasColMajor, CblasRight, CblasLower, CblasTrans, CblasNonUnit, b, nscol,
                1.0, lsn, nsrow, yd, ld);
    if (nrect == 0)
        return;
    cblas_dgemm(CblasColMajor, CblasNoTrans, CblasTrans, b, nrect, nscol, 1.0, yd, ld,
                lsn + nscol, nsrow, 0.0, tmp, b);
    for (int i = 0; i < nrect; i++) {
        double *yr = y + (size_t)rows[nscol + i] * ld;
        const double *t = tmp + (size_t)i * b;
        for (int q = 0; q < b; q++)
            yr[q] -= t[q];
    }
}

static void backward_dense(const cholmod_factor *f, size_t s, double *y, int ld, int b,
                           double *tmp)
{
    const int *super = f->super, *pi = f->pi, *px = f->px, *rows = (const int *)f->s + pi[s];
    const double *lsn = (const double *)f->x + px[s];
    int k1 = super[s], nscol = super[s + 1] - k1, nsrow = pi[s + 1] - pi[s];
    int nrect = nsrow - nscol;
    double *yd = y + (size_t)k1 * ld;
    if (nrect > 0) {
        for (int i = 0; i < nrect; i++)
            memcpy(tmp + (size_t)i * b, y + (size_t)rows[nscol + i] * ld, (size_t)b * sizeof *tmp);
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, b, nscol, nrect, -1.0, tmp, b,
                    lsn + nscol, nsrow, 1.0, yd, ld);
    }
    cblas_dtrsm(CblasColMajor, CblasRight, CblasLower, CblasNoTrans, CblasNonUnit, b, nscol,
                1.0, lsn, nsrow, yd, ld);
}

DEFINE_FORWARD(forward1, 1)
DEFINE_FORWARD(forward2, 2)
DEFINE_FORWARD(forward4, 4)
DEFINE_BACKWARD(backward1, 1)
DEFINE_BACKWARD(backward2, 2)
DEFINE_BACKWARD(backward4, 4)

typedef void supernode_kernel(const cholmod_factor *f, size_t s, v8d *y, int ld8);

/* One supernode on the job's chunks: BLAS if it is wide, else 4, 2, 1 chunks at a time. */
static void supernode(const block_job *job, size_t s, int fwd)
{
    static supernode_kernel *const kernels[2][3] = {{backward4, backward2, backward1},
                                                    {forward4, forward2, forward1}};
    const int *super = job->f->super;
    if (super[s + 1] - super[s] >= DENSE_MIN_COLS) {
        double *y = (double *)(job->y + job->q0);
        int ld = job->ld8 * CHUNK, b = (job->q1 - job->q0) * CHUNK;
        (fwd ? forward_dense : backward_dense)(job->f, s, y, ld, b, job->tmp);
        return;
    }
    int q = job->q0;
    for (; q + 4 <= job->q1; q += 4)
        kernels[fwd][0](job->f, s, job->y + q, job->ld8);
    for (; q + 2 <= job->q1; q += 2)
        kernels[fwd][1](job->f, s, job->y + q, job->ld8);
    for (; q < job->q1; q++)
        kernels[fwd][2](job->f, s, job->y + q, job->ld8);
}

static void solve_chunks(const block_job *job)
{
    for (size_t s = 0; s < job->f->nsuper; s++)
        supernode(job, s, 1);
    for (size_t s = job->f->nsuper; s-- > 0;)
        supernode(job, s, 0);
}

static void *solve_job(void *arg)
{
    solve_chunks(arg);
    return NULL;
}

/* Solves in place on the row-major block, on two threads when it pays. */
static int solve_rows(const swkdd_chol *c, v8d *y, int ld8)
{
    block_job jobs[2] = {{c->factor, y, ld8, 0, ld8, NULL}, {c->factor, y, ld8, 0, 0, NULL}};
    size_t tmp_size = (c->factor->maxesize + 1) * (size_t)ld8 * CHUNK;
    double *tmp = swkdd_alloc_array(tmp_size, sizeof *tmp);
    if (!tmp)
        return -1;
    jobs[0].tmp = tmp;
    pthread_t helper;
    int threaded = 0;
    if (ld8 >= 2 && c->common.lnz * ld8 * CHUNK >= THREAD_MIN_WORK) {
        jobs[0].q1 = jobs[1].q0 = ld8 / 2;
        jobs[1].q1 = ld8;
        jobs[1].tmp = tmp + (c->factor->maxesize + 1) * (size_t)(ld8 / 2) * CHUNK;
        threaded = pthread_create(&helper, NULL, solve_job, &jobs[1]) == 0;
        if (!threaded)
            jobs[0].q1 = ld8; /* no thread: do it all here */
    }
    solve_chunks(&jobs[0]);
    if (threaded)
        pthread_join(helper, NULL);
    free(tmp);
    return 0;
}

double *swkdd_chol_work_alloc(int n, int b)
{
    size_t ld = (size_t)(b + CHUNK - 1) / CHUNK * CHUNK;
    if (n < 0 || (size_t)n > (size_t)-1 / ld)
        return NULL;
    return swkdd_alloc_big((size_t)n * ld, sizeof(double)); /* 64-byte aligned rows */
}

int swkdd_chol_solve_block(const swkdd_chol *c, int b, double *x, int ldx,
                           const double *scale_in, const double *scale_out, double *work,
                           swkdd_error *error)
{
    if (b <= 0 || ldx < c->n || ((uintptr_t)work % sizeof(v8d)) != 0)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "bad block solve arguments");
    int n = c->n, ld8 = (b + CHUNK - 1) / CHUNK, ld = ld8 * CHUNK;
    /* Transpose into rows in the factor's order, where the elimination tree makes a
     * supernode's rows close together. Walk the vertices in order, so every column of x
     * streams and every row of work is written whole. */
    for (int r = 0; r < n; r++) {
        double s = scale_in ? scale_in[r] : 1.0, *w = work + (size_t)c->iperm[r] * ld;
        for (int q = 0; q < b; q++)
            w[q] = s * x[r + (size_t)q * ldx];
        for (int q = b; q < ld; q++)
            w[q] = 0.0;
    }
    if (solve_rows(c, (v8d *)work, ld8) < 0)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the solve");
    for (int r = 0; r < n; r++) {
        double s = scale_out ? scale_out[r] : 1.0;
        const double *w = work + (size_t)c->iperm[r] * ld;
        for (int q = 0; q < b; q++)
            x[r + (size_t)q * ldx] = s * w[q];
    }
    return 0;
}
