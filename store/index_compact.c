/*
 * index_compact.c — the rows of a compact index (index.h): comparable vectors rounded to
 * float in memory, the exact doubles read from the index's source, and the bound that
 * makes the float rows decide which exact rows are read.
 *
 * Why it is exact. Let x be a row's exact comparable vector, f its floats (f_j = x_j
 * rounded to nearest), q the query, n the bins. Rounding to float errs by at most
 * |x_j| 2^-24, or 2^-150 for a subnormal, so the real sums D = sum |x_j - q_j| and
 * F = sum |f_j - q_j| differ by at most 2^-24 sum |x_j| + n 2^-150, and
 * sum |x_j| <= (1 + 2^-23) (sum |f_j| + n 2^-150) <= (1 + 2^-23) (F + Q + n 2^-150) with
 * Q = sum |q_j| (the triangle inequality: no second sum per row). The sums computed in
 * double, d (the search's l1 of x, whose value every answer carries), df (of f) and qabs
 * (of Q), are within n 2^-52 <= 2^-40 (n <= 4096) of their real values. Together:
 *     |d - df| <= 2^-23 (df + qabs) + 2^-38 df + n 2^-140,
 * which E = 2^-22 (2 df + qabs) + n 2^-139 covers with a factor of two to spare (also for
 * the rounding of df - E and df + E). So lo = df - E <= d <= df + E = hi for every row,
 * and a search needs the exact x only of rows whose lo can reach its k-th best hi
 * (index_search.c): the rows it answers with and any within E of them, about 1e-6 of
 * the distance.
 *
 * The store may hold a newer record than the index for a moment (a write is committed,
 * then published to the index): an exact row whose floats are not the index's is such a
 * moment, and the call tries again once the index has caught up.
 */
#include "index_internal.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "apperr.h"

#define RETRIES 2000 /* of RETRY_NS each: two seconds for a write to reach the index */
#define RETRY_NS 1000000L

void index_store_row(skull_index *ix, size_t r, int v, const double *comparable)
{
    size_t at = r * (size_t)ix->bins;
    if (!index_is_compact(ix)) {
        memcpy(ix->vec[v] + at, comparable, (size_t)ix->bins * sizeof *comparable);
        return;
    }
    for (int j = 0; j < ix->bins; j++)
        ix->vecf[v][at + (size_t)j] = (float)comparable[j];
}

/* df = sum |f_j - q_j| in double, four chains (AVX2 where the CPU has it); the bound
 * above holds for any order of the additions. */
__attribute__((target_clones("avx2", "default")))
static double l1_float(const float *restrict f, const double *restrict q, int n)
{
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
        s0 += fabs((double)f[j] - q[j]);
        s1 += fabs((double)f[j + 1] - q[j + 1]);
        s2 += fabs((double)f[j + 2] - q[j + 2]);
        s3 += fabs((double)f[j + 3] - q[j + 3]);
    }
    for (; j < n; j++)
        s0 += fabs((double)f[j] - q[j]);
    return (s0 + s1) + (s2 + s3);
}

double index_float_bounds(const skull_index *ix, int v, size_t r, const double *query,
                          double qabs, double *lo, double *hi)
{
    double df = l1_float(ix->vecf[v] + r * (size_t)ix->bins, query, ix->bins);
    double err = 0x1p-22 * (2.0 * df + qabs) + ix->bins * 0x1p-139;
    *lo = df - err;
    *hi = df + err;
    if (!(*lo <= *hi) || isinf(err)) { /* a NaN, or a value beyond float's range */
        *lo = -INFINITY;
        *hi = INFINITY;
    }
    return df;
}

int index_exact_row(const skull_index *ix, void *session, int v, size_t r, double *out,
                    swkdd_error *e)
{
    int rc = ix->src.fetch(session, ix->pk[r], (swkdd_variant)v, ix->bins, out, e);
    if (rc <= 0)
        return rc;
    if (!swkdd_variant_is_comparable((swkdd_variant)v)) /* as index_comparable */
        swkdd_zscore(out, ix->bins);
    const float *f = ix->vecf[v] + r * (size_t)ix->bins;
    for (int j = 0; j < ix->bins; j++) {
        float x = (float)out[j];
        if (memcmp(&x, &f[j], sizeof x)) /* bit for bit: NaNs too */
            return 0;
    }
    return 1;
}

static char no_session; /* what a non-compact index's calls carry */

void *index_session_open(const skull_index *ix, swkdd_error *e)
{
    return index_is_compact(ix) ? ix->src.open(ix->src.ctx, e) : &no_session;
}

void index_session_close(const skull_index *ix, void *session)
{
    if (session && session != &no_session)
        ix->src.close(ix->src.ctx, session);
}

int index_retry_wait(int attempt, swkdd_error *e)
{
    if (attempt >= RETRIES)
        return app_error_set(e, APP_ERR_STORAGE, "index: the store's record and the index's "
                             "row still differ after %d tries", attempt);
    struct timespec ts = {0, RETRY_NS};
    nanosleep(&ts, NULL);
    return 0;
}
