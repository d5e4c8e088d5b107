/*
 * chol_solve.c — solves with the supernodal Cholesky factor for blocks of right-hand sides
 * (the hot loop of the block eigensolver).
 *
 * CHOLMOD's own solve keeps the right-hand sides column-major and gathers each supernode's
 * rows across all of them, which on a 50k-vertex mesh costs ~1.7 ms per right-hand side
 * whatever the block size. Here the right-hand sides are row-major (one vertex = one
 * contiguous run of b values, 64-byte aligned), so every factor entry drives a b-wide
 * vector multiply-add, and the factor is read once per block. Two threads share the work
 * by subtrees of the elimination tree (chol_split.c), so each reads half of the factor;
 * if the tree does not split well, they share the right-hand sides instead.
 */
#include "chol_internal.h"

#include <cblas.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define CHUNK 8           /* right-hand sides per vector chunk (one AVX-512 register) */
#define DENSE_MIN_COLS 128 /* supernodes at least this wide go to BLAS */
#ifndef THREAD_MIN_WORK
#define THREAD_MIN_WORK 2e6 /* factor entries x right-hand sides below which one thread */
#endif

/* Eight right-hand sides of one vertex: one AVX-512 register, two AVX2 or four SSE2
 * registers. The kernels are compiled for each of those (target_clones, chosen once at
 * load time), so the library still runs on any x86-64. */
typedef double v8d __attribute__((vector_size(8 * sizeof(double))));

/* Not under sanitizers: their runtime starts after ifunc resolvers run. */
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) ||                    \
    __has_feature(thread_sanitizer)
#define SWKDD_NO_CLONES
#endif
#endif
#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) &&   \
    !defined(SWKDD_NO_CLONES)
#define SWKDD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SWKDD_CLONES
#endif

/* Where a forward update of a factor row goes: the right-hand sides, or (while two
 * threads work on separate subtrees) the thread's private copy of the top rows. */
typedef struct {
    v8d *y;              /* n x ld8 chunks, row-major, in the factor's (permuted) order */
    const int *top_row;  /* NULL, or row -> slot in priv (-1: not a top row) */
    v8d *priv;           /* ntop_rows x ld8 */
} row_target;

static inline v8d *target_row(const row_target *t, int r, int ld8)
{
    if (t->top_row && t->top_row[r] >= 0)
        return t->priv + (size_t)t->top_row[r] * ld8;
    return t->y + (size_t)r * ld8;
}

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
    SWKDD_CLONES static void NAME(const cholmod_factor *f, size_t s, const row_target *t, \
                                  int q, int ld8)                                       \
    {                                                                                   \
        v8d *y = t->y + q;                                                              \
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
            v8d *dst = i < nscol ? y + (size_t)rows[i] * ld8 : target_row(t, rows[i], ld8) + q; \
            ACC_STORE(NQ, dst, d);                                                      \
        }                                                                               \
    }

/* Backward solve on supernode s: y_j = (y_j - sum_(i>j) L(i, j) y_(row i)) / L(j, j),
 * columns from the last. */
#define DEFINE_BACKWARD(NAME, NQ)                                                       \
    SWKDD_CLONES static void NAME(const cholmod_factor *f, size_t s, const row_target *t, \
                                  int q, int ld8)                                       \
    {                                                                                   \
        v8d *y = t->y + q;                                                              \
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
static void forward_dense(const cholmod_factor *f, size_t s, const row_target *rt, int q,
                          int ld8, int b, double *tmp)
{
    int ld = ld8 * CHUNK;
    double *y = (double *)(rt->y + q);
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
        double *yr = (double *)(target_row(rt, rows[nscol + i], ld8) + q);
        const double *t = tmp + (size_t)i * b;
        for (int q = 0; q < b; q++)
            yr[q] -= t[q];
    }
}

static void backward_dense(const cholmod_factor *f, size_t s, const row_target *rt, int q,
                           int ld8, int b, double *tmp)
{
    int ld = ld8 * CHUNK;
    double *y = (double *)(rt->y + q);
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

typedef void supernode_kernel(const cholmod_factor *f, size_t s, const row_target *t, int q,
                              int ld8);

/* What one thread does: chunks [q0, q1) of the supernodes it is given. */
typedef struct {
    const swkdd_chol *c;
    row_target t;
    int ld8, q0, q1;
    double *tmp; /* (maxesize + 1) x 8 (q1 - q0) doubles for the BLAS supernodes */
    int bin;     /* the subtree bin (tree split), or -1: every supernode */
    int fwd;
} block_job;

/* One supernode on the job's chunks: BLAS if it is wide, else 4, 2, 1 chunks at a time. */
static void supernode(const block_job *job, size_t s)
{
    static supernode_kernel *const kernels[2][3] = {{backward4, backward2, backward1},
                                                    {forward4, forward2, forward1}};
    const cholmod_factor *f = job->c->factor;
    const int *super = f->super;
    if (super[s + 1] - super[s] >= DENSE_MIN_COLS) {
        int b = (job->q1 - job->q0) * CHUNK;
        (job->fwd ? forward_dense : backward_dense)(f, s, &job->t, job->q0, job->ld8, b, job->tmp);
        return;
    }
    int q = job->q0;
    for (; q + 4 <= job->q1; q += 4)
        kernels[job->fwd][0](f, s, &job->t, q, job->ld8);
    for (; q + 2 <= job->q1; q += 2)
        kernels[job->fwd][1](f, s, &job->t, q, job->ld8);
    for (; q < job->q1; q++)
        kernels[job->fwd][2](f, s, &job->t, q, job->ld8);
}

/* Forward: supernodes ascending (children first); backward: descending. */
static void sweep(const block_job *job, int from, int to)
{
    if (job->fwd)
        for (int s = from; s < to; s++)
            supernode(job, (size_t)s);
    else
        for (int s = to; s-- > from;)
            supernode(job, (size_t)s);
}

/* The job's share: its bin's subtrees (in tree order), or the whole tree. */
static void *run_job(void *arg)
{
    const block_job *job = arg;
    const swkdd_chol_split *sp = &job->c->split;
    if (job->bin < 0) {
        sweep(job, 0, (int)job->c->factor->nsuper);
        return NULL;
    }
    const int *r = sp->ranges + 2 * (job->bin ? sp->nranges[0] : 0);
    int nr = sp->nranges[job->bin];
    if (job->fwd)
        for (int i = 0; i < nr; i++)
            sweep(job, r[2 * i], r[2 * i + 1]);
    else
        for (int i = nr; i-- > 0;)
            sweep(job, r[2 * i], r[2 * i + 1]);
    return NULL;
}

static void top_sweep(block_job *job)
{
    const swkdd_chol_split *sp = &job->c->split;
    if (job->fwd)
        for (int i = 0; i < sp->ntop; i++)
            supernode(job, (size_t)sp->top[i]);
    else
        for (int i = sp->ntop; i-- > 0;)
            supernode(job, (size_t)sp->top[i]);
}

/* Runs job a here and job b on a helper thread (or here too if none can be had). */
static void run_pair(block_job *a, block_job *b)
{
    pthread_t helper;
    int threaded = pthread_create(&helper, NULL, run_job, b) == 0;
    run_job(a);
    if (threaded)
        pthread_join(helper, NULL);
    else
        run_job(b);
}

/* Tree split: the bins' subtrees on two threads, their forward updates of top rows into
 * private copies that are added afterwards; the top on one thread, before the backward
 * subtrees (which only read it). */
static void solve_split(const swkdd_chol *c, v8d *y, int ld8, double *tmp, v8d *priv)
{
    const swkdd_chol_split *sp = &c->split;
    size_t tmp_one = (c->factor->maxesize + 1) * (size_t)ld8 * CHUNK;
    size_t priv_one = (size_t)sp->ntop_rows * ld8;
    memset(priv, 0, 2 * priv_one * sizeof *priv);
    block_job jobs[2];
    for (int b = 0; b < 2; b++)
        jobs[b] = (block_job){c, {y, sp->top_row, priv + b * priv_one}, ld8, 0, ld8,
                              tmp + b * tmp_one, b, 1};
    run_pair(&jobs[0], &jobs[1]);
    for (int i = 0; i < sp->ntop; i++) { /* fold the private updates in */
        const int *super = c->factor->super;
        for (int r = super[sp->top[i]]; r < super[sp->top[i] + 1]; r++) {
            size_t slot = (size_t)sp->top_row[r] * ld8;
            for (int q = 0; q < ld8; q++)
                y[(size_t)r * ld8 + q] += priv[slot + q] + priv[priv_one + slot + q];
        }
    }
    block_job top = {c, {y, NULL, NULL}, ld8, 0, ld8, tmp, -1, 1};
    top_sweep(&top);
    top.fwd = 0;
    top_sweep(&top);
    for (int b = 0; b < 2; b++) {
        jobs[b].t = (row_target){y, NULL, NULL};
        jobs[b].fwd = 0;
    }
    run_pair(&jobs[0], &jobs[1]);
}

/* Solves in place on the row-major block: tree split if planned, else the right-hand
 * sides split between two threads, else one thread. */
static int solve_rows(const swkdd_chol *c, v8d *y, int ld8)
{
    size_t tmp_one = (c->factor->maxesize + 1) * (size_t)ld8 * CHUNK;
    int big = c->common.lnz * ld8 * CHUNK >= THREAD_MIN_WORK;
    if (c->mode != SWKDD_CHOL_AUTO)
        big = c->mode != SWKDD_CHOL_ONE;
    int split = big && c->split.ok && c->mode != SWKDD_CHOL_COLUMNS;
    size_t priv_size = split ? 2 * (size_t)c->split.ntop_rows * ld8 : 0;
    double *tmp = swkdd_alloc_array(2 * tmp_one, sizeof *tmp);
    v8d *priv = split ? swkdd_alloc_big(priv_size, sizeof *priv) : NULL;
    if (!tmp || (split && !priv)) {
        free(tmp);
        free(priv);
        return -1;
    }
    if (split) {
        solve_split(c, y, ld8, tmp, priv);
    } else {
        int half = big && ld8 >= 2 ? ld8 / 2 : ld8;
        block_job jobs[2] = {{c, {y, NULL, NULL}, ld8, 0, half, tmp, -1, 1},
                             {c, {y, NULL, NULL}, ld8, half, ld8, tmp + tmp_one, -1, 1}};
        for (int fwd = 1; fwd >= 0; fwd--) {
            jobs[0].fwd = jobs[1].fwd = fwd;
            if (half < ld8)
                run_pair(&jobs[0], &jobs[1]);
            else
                run_job(&jobs[0]);
        }
    }
    free(tmp);
    free(priv);
    return 0;
}

void swkdd_chol_set_mode(swkdd_chol *c, int mode) { c->mode = mode; }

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
