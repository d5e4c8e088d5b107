/*
 * eigs_sparse.c — the reference sparse eigensolver: ARPACK's implicitly restarted
 * Lanczos (dsaupd/dseupd) in shift-invert mode 3, OP = (L - sigma M)^-1 M, B = M, with one
 * CHOLMOD factorisation (cholesky.c) and one cholmod_solve per iteration.
 *
 * Thread safety. ARPACK is not reentrant: dsaupd, dsaup2, dsaitr, dgetv0, dsapps and
 * dseupd keep their state between reverse-communication calls in Fortran SAVE variables
 * (local statics: `nm libarpack.a` lists e.g. dsaupd.o's ishift, mxiter, mode, nev0, np
 * and dsaitr.o's j, rnorm1, step3 in .bss), and the timing/debug COMMON blocks are
 * process globals. arpack-ng 3.8.0 (Debian 12) still works this way; its maintainers treat
 * thread safety as an open request (opencollab/arpack-ng#162) and SciPy serialises its
 * ARPACK calls with a lock for the same reason (scipy/scipy#5848). Two threads inside
 * dsaupd at once would corrupt each other, so every ARPACK call sequence below runs under
 * one process-wide mutex — the only static in core/, and the reason the fast default path
 * (eigs_block.c) does not use ARPACK. Processes do not share it: a server may fork.
 *
 * Determinism: the start vector is fixed (ones plus a fixed pseudo-random perturbation),
 * so ARPACK's own random generator (dlarnv, also SAVE-seeded) is never used.
 */
#include "spectral.h"

#include <arpack/arpack.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

static pthread_mutex_t arpack_lock = PTHREAD_MUTEX_INITIALIZER;

#define ARPACK_TOL 1e-12 /* reference quality: ||OP x - theta x|| <= tol |theta| */
#define ARPACK_MAX_ITER 1000

typedef struct {
    int n, nev, ncv, lworkl;
    a_int iparam[11], ipntr[11]; /* shared by dsaupd and dseupd */
    double *resid, *v, *workd, *workl, *d, *tmp;
    int *select;
} arpack_work;

static void arpack_free(arpack_work *w)
{
    free(w->resid);
    free(w->v);
    free(w->workd);
    free(w->workl);
    free(w->d);
    free(w->tmp);
    free(w->select);
}

static int arpack_alloc(arpack_work *w, int n, int k)
{
    memset(w, 0, sizeof *w);
    w->n = n;
    w->nev = k;
    /* ncv: ARPACK needs nev < ncv <= n; 2k + 1 is the usual sweet spot for shift-invert. */
    w->ncv = 2 * k + 1 < k + 20 ? k + 20 : 2 * k + 1;
    if (w->ncv > n)
        w->ncv = n;
    w->lworkl = w->ncv * (w->ncv + 8);
    w->resid = swkdd_alloc_array((size_t)n, sizeof *w->resid);
    w->v = swkdd_alloc_array((size_t)n * w->ncv, sizeof *w->v);
    w->workd = swkdd_alloc_array(3 * (size_t)n, sizeof *w->workd);
    w->workl = swkdd_alloc_array((size_t)w->lworkl, sizeof *w->workl);
    w->d = swkdd_alloc_array((size_t)w->ncv, sizeof *w->d);
    w->tmp = swkdd_alloc_array((size_t)n, sizeof *w->tmp);
    w->select = swkdd_calloc_array((size_t)w->ncv, sizeof *w->select);
    return w->resid && w->v && w->workd && w->workl && w->d && w->tmp && w->select ? 0 : -1;
}

/* Ones plus a small fixed pseudo-random part: not orthogonal to any eigenvector. */
static void start_vector(double *r, int n)
{
    uint64_t s = 0x2545F4914F6CDD1Dull;
    for (int i = 0; i < n; i++) {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        r[i] = 1.0 + 0.5 * ((double)((s * 0x2545F4914F6CDD1Dull) >> 11) / 9007199254740992.0 - 0.5);
    }
}

static const char *arpack_message(int info)
{
    switch (info) {
    case 1: return "maximum number of iterations reached";
    case 3: return "no shifts could be applied (increase ncv)";
    case -9999: return "could not build an Arnoldi factorisation";
    default: return "error";
    }
}

/* The reverse-communication loop; caller holds arpack_lock. */
static int run_arpack(arpack_work *w, swkdd_chol *chol, const double *mass, int *solves,
                      swkdd_error *error)
{
    int n = w->n, ido = 0, info = 1; /* info = 1: resid holds our start vector */
    w->iparam[0] = 1;                /* exact shifts */
    w->iparam[2] = ARPACK_MAX_ITER;
    w->iparam[6] = 3; /* shift-invert */
    start_vector(w->resid, n);
    for (;;) {
        dsaupd_c(&ido, "G", n, "LM", w->nev, ARPACK_TOL, w->resid, w->ncv, w->v, n, w->iparam,
                 w->ipntr, w->workd, w->workl, w->lworkl, &info);
        double *x = w->workd + w->ipntr[0] - 1, *y = w->workd + w->ipntr[1] - 1;
        if (ido == -1 || ido == 1) {
            const double *bx = w->workd + w->ipntr[2] - 1;
            if (ido == -1) { /* B x is not provided on the first calls */
                for (int i = 0; i < n; i++)
                    w->tmp[i] = mass[i] * x[i];
                bx = w->tmp;
            }
            if (swkdd_chol_solve_one(chol, bx, y, error) < 0)
                return -1;
            (*solves)++;
        } else if (ido == 2) {
            for (int i = 0; i < n; i++)
                y[i] = mass[i] * x[i];
        } else {
            break;
        }
    }
    if (info != 0)
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "ARPACK dsaupd: %s (info %d)",
                               arpack_message(info), info);
    if (w->iparam[4] < w->nev)
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                               "ARPACK converged %d of %d eigenpairs", (int)w->iparam[4],
                               w->nev);
    return 0;
}

/* dseupd: the Ritz values (back-transformed to lambda) and M-orthonormal vectors, sorted
 * ascending into evals/evecs. Caller holds arpack_lock. */
static int extract(arpack_work *w, double sigma, double *evals, double *evecs,
                   swkdd_error *error)
{
    int n = w->n, info = 0;
    double *z = swkdd_alloc_array((size_t)n * w->nev, sizeof *z);
    int *order = swkdd_alloc_array((size_t)w->nev, sizeof *order);
    if (!z || !order) {
        free(z);
        free(order);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for ARPACK vectors");
    }
    dseupd_c(1, "A", w->select, w->d, z, n, sigma, "G", n, "LM", w->nev, ARPACK_TOL, w->resid,
             w->ncv, w->v, n, w->iparam, w->ipntr, w->workd, w->workl, w->lworkl, &info);
    if (info != 0) {
        free(z);
        free(order);
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "ARPACK dseupd failed (info %d)", info);
    }
    for (int i = 0; i < w->nev; i++) /* insertion sort: nev is small */
        order[i] = i;
    for (int i = 1; i < w->nev; i++)
        for (int j = i; j > 0 && w->d[order[j]] < w->d[order[j - 1]]; j--) {
            int t = order[j];
            order[j] = order[j - 1];
            order[j - 1] = t;
        }
    for (int i = 0; i < w->nev; i++) {
        evals[i] = w->d[order[i]];
        memcpy(evecs + (size_t)i * n, z + (size_t)order[i] * n, (size_t)n * sizeof *evecs);
    }
    free(z);
    free(order);
    return 0;
}

int swkdd_eigs_sparse(const swkdd_csc *L, const double *mass, int k, double *evals,
                      double *evecs, swkdd_eigs_info *info, swkdd_error *error)
{
    int n = L->n;
    if (k < 1 || n < k + 2)
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "%d vertices: k = %d eigenpairs need at least %d", n, k, k + 2);
    double sigma = swkdd_eigs_shift(mass, n);
    arpack_work w;
    if (arpack_alloc(&w, n, k) < 0) {
        arpack_free(&w);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for ARPACK (n = %d)", n);
    }
    swkdd_chol *chol = swkdd_chol_factor(L, mass, &sigma, error);
    int rc = -1, solves = 0;
    if (chol) {
        pthread_mutex_lock(&arpack_lock);
        rc = run_arpack(&w, chol, mass, &solves, error);
        if (rc == 0)
            rc = extract(&w, sigma, evals, evecs, error);
        pthread_mutex_unlock(&arpack_lock);
    }
    if (rc == 0) {
        swkdd_eigs_fix_signs(n, k, evecs);
        if (info) {
            info->solves = solves;
            info->iterations = w.iparam[2];
            info->method = "arpack-shift-invert";
            if (swkdd_eigs_residual(L, mass, k, evals, evecs, &info->max_residual) < 0)
                rc = swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory (eigenpair residuals)");
        }
    }
    swkdd_chol_free(chol);
    arpack_free(&w);
    return rc;
}
