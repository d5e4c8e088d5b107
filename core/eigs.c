/*
 * eigs.c — choosing the eigensolver, and what every solver's output goes through: the
 * shift, the deterministic sign convention and the residual check.
 *
 * swkdd_eigs uses the dense oracle for small meshes (up to SWKDD_DENSE_MAX_N vertices, or
 * 3k, LAPACK on the full matrices is both simplest and faster) and the block shift-invert
 * Lanczos otherwise (eigs_block.c; ARPACK in eigs_sparse.c is the slower, serialised
 * reference). It then refuses results whose residual shows the solve went wrong, so a bad
 * factorisation becomes an error rather than a plausible-looking descriptor.
 */
#include "spectral.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

double swkdd_eigs_shift(const double *mass, int n)
{
    double total = 0.0;
    for (int i = 0; i < n; i++)
        total += mass[i];
    return -SWKDD_SHIFT_REL * 4.0 * M_PI / (total > 0.0 ? total : 1.0);
}

void swkdd_eigs_fix_signs(int n, int k, double *evecs)
{
    for (int j = 0; j < k; j++) {
        double *v = evecs + (size_t)j * n, best = 0.0;
        int at = 0;
        for (int i = 0; i < n; i++)
            if (fabs(v[i]) > best) {
                best = fabs(v[i]);
                at = i;
            }
        if (v[at] < 0.0)
            for (int i = 0; i < n; i++)
                v[i] = -v[i];
    }
}

#define RESIDUAL_CHUNK 8 /* eigenvectors per pass over L: more thrash the cache */

/* For RESIDUAL_CHUNK vectors at once: r = L phi - lambda M phi and the magnitude of the
 * terms that make it, s = |L| |phi| + |lambda| M |phi|, row-major (one vertex's values
 * contiguous), so each matrix entry drives short vectorisable loops: one pass over L per
 * chunk instead of one per vector. Returns the worst ||r|| / ||s|| (see
 * swkdd_eigs_residual). */
static double residual_chunk(const swkdd_csc *L, const double *mass, double mass_floor,
                             int nq, const double *evals, const double *evecs,
                             double *restrict x, double *restrict r, double *restrict s)
{
    int n = L->n;
    for (int i = 0; i < n; i++)
        for (int q = 0; q < nq; q++) {
            double v = evecs[(size_t)q * n + i], mv = evals[q] * mass[i] * v;
            x[(size_t)i * RESIDUAL_CHUNK + q] = v;
            r[(size_t)i * RESIDUAL_CHUNK + q] = -mv;
            s[(size_t)i * RESIDUAL_CHUNK + q] = fabs(mv);
        }
    for (int j = 0; j < n; j++) {
        const double *restrict xj = x + (size_t)j * RESIDUAL_CHUNK;
        double *restrict rj = r + (size_t)j * RESIDUAL_CHUNK;
        double *restrict sj = s + (size_t)j * RESIDUAL_CHUNK;
        int last = L->colptr[j + 1] - 1; /* the diagonal: last in its column */
        for (int p = L->colptr[j]; p < last; p++) {
            int i = L->rowind[p]; /* i < j */
            double v = L->val[p], av = fabs(v);
            const double *restrict xi = x + (size_t)i * RESIDUAL_CHUNK;
            double *restrict ri = r + (size_t)i * RESIDUAL_CHUNK;
            double *restrict si = s + (size_t)i * RESIDUAL_CHUNK;
            for (int q = 0; q < RESIDUAL_CHUNK; q++) {
                ri[q] += v * xj[q];
                rj[q] += v * xi[q];
                si[q] += av * fabs(xj[q]);
                sj[q] += av * fabs(xi[q]);
            }
        }
        double d = L->val[last];
        for (int q = 0; q < RESIDUAL_CHUNK; q++) {
            rj[q] += d * xj[q];
            sj[q] += fabs(d * xj[q]);
        }
    }
    double rsum[RESIDUAL_CHUNK] = {0}, ssum[RESIDUAL_CHUNK] = {0}, worst = 0.0;
    for (int i = 0; i < n; i++) {
        double w = 1.0 / fmax(mass[i], mass_floor);
        for (int q = 0; q < nq; q++) {
            double ri = r[(size_t)i * RESIDUAL_CHUNK + q], si = s[(size_t)i * RESIDUAL_CHUNK + q];
            rsum[q] += ri * ri * w;
            ssum[q] += si * si * w;
        }
    }
    for (int q = 0; q < nq; q++) {
        double rel = ssum[q] > 0.0 ? sqrt(rsum[q] / ssum[q]) : (rsum[q] > 0.0 ? INFINITY : 0.0);
        if (!(rel <= worst)) /* NaN propagates */
            worst = rel;
    }
    return worst;
}

typedef struct {
    const swkdd_csc *L;
    const double *mass, *evals, *evecs;
    double mass_floor;
    int k, first, step; /* chunks first, first + step, ... */
    double worst;
    int nomem;
} residual_job;

static void *residual_run(void *arg)
{
    residual_job *j = arg;
    int n = j->L->n;
    double *x = swkdd_calloc_array((size_t)n * RESIDUAL_CHUNK, sizeof *x);
    double *r = swkdd_calloc_array((size_t)n * RESIDUAL_CHUNK, sizeof *r);
    double *s = swkdd_calloc_array((size_t)n * RESIDUAL_CHUNK, sizeof *s);
    j->worst = 0.0;
    j->nomem = !(x && r && s);
    for (int q0 = j->first * RESIDUAL_CHUNK; x && r && s && q0 < j->k;
         q0 += j->step * RESIDUAL_CHUNK) {
        int nq = j->k - q0 < RESIDUAL_CHUNK ? j->k - q0 : RESIDUAL_CHUNK;
        double w = residual_chunk(j->L, j->mass, j->mass_floor, nq, j->evals + q0,
                                  j->evecs + (size_t)q0 * n, x, r, s);
        if (!(w <= j->worst))
            j->worst = w;
    }
    free(x);
    free(r);
    free(s);
    return NULL;
}

/* Memory-latency bound (scattered rows), so two threads nearly halve it. */
int swkdd_eigs_residual(const swkdd_csc *L, const double *mass, int k, const double *evals,
                        const double *evecs, double *worst_out)
{
    double total = 0.0;
    for (int i = 0; i < L->n; i++)
        total += mass[i];
    double floor = SWKDD_RESIDUAL_MASS_FLOOR * total / L->n;
    residual_job jobs[2] = {{L, mass, evals, evecs, floor, k, 0, 2, 0.0, 0},
                            {L, mass, evals, evecs, floor, k, 1, 2, 0.0, 0}};
    pthread_t helper;
    int threaded = (size_t)L->n * k >= 200000 && pthread_create(&helper, NULL, residual_run, &jobs[1]) == 0;
    if (!threaded)
        jobs[0].step = 1;
    residual_run(&jobs[0]);
    if (threaded)
        pthread_join(helper, NULL);
    double worst = jobs[0].worst;
    if (threaded && !(jobs[1].worst <= worst))
        worst = jobs[1].worst;
    *worst_out = worst;
    return jobs[0].nomem || (threaded && jobs[1].nomem) ? -1 : 0;
}

int swkdd_eigs(const swkdd_csc *L, const double *mass, int k, double *evals, double *evecs,
               swkdd_eigs_info *info, swkdd_error *error)
{
    int n = L->n;
    if (k < 1 || n < k + 2)
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "%d usable vertices: k = %d eigenpairs need at least %d", n, k,
                               k + 2);
    swkdd_eigs_info local;
    if (!info)
        info = &local;
    memset(info, 0, sizeof *info);
    int dense_max = SWKDD_DENSE_MAX_N > 3 * k ? SWKDD_DENSE_MAX_N : 3 * k;
    int rc;
    if (n <= dense_max && n <= SWKDD_DENSE_LIMIT_N) {
        rc = swkdd_eigs_dense(L, mass, k, evals, evecs, info, error);
    } else {
        rc = swkdd_eigs_block(L, mass, k, evals, evecs, info, error);
        if (rc < 0 && error && error->code == SWKDD_ERR_USAGE && n <= SWKDD_DENSE_LIMIT_N)
            rc = swkdd_eigs_dense(L, mass, k, evals, evecs, info, error); /* basis won't fit */
        /* The block solver's convergence test is an estimate; on rare meshes (heavily
         * decimated, needle-ridden) the measured residual misses the bound. ARPACK, the
         * slower reference, is tried before giving up: a missed bound must cost time,
         * not the answer. */
        else if (rc == 0 && !(info->max_residual <= SWKDD_RESIDUAL_MAX))
            rc = swkdd_eigs_sparse(L, mass, k, evals, evecs, info, error);
    }
    if (rc < 0)
        return rc;
    if (!(info->max_residual <= SWKDD_RESIDUAL_MAX))
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                               "eigensolver (%s) residual %.3g exceeds %.1g", info->method,
                               info->max_residual, SWKDD_RESIDUAL_MAX);
    return 0;
}
