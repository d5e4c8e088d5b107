/*
 * index_compact.c — the rows of a compact index (index.h): comparable vectors rounded to
 * float in memory, the exact doubles read from the index's source, and the bound that
 * makes the float rows decide which exact rows are read.
 *
 * Why it is exact. Let x be a row's exact comparable vector, f its floats (f_j = x_j
 * rounded to nearest), q the query and g its floats, n the bins, u = 2^-24. Rounding to
 * float errs by at most |x_j| u (|q_j| u), or 2^-150 for a subnormal; so, with the real
 * sums D = sum |x_j - q_j|, F = sum |f_j - g_j|, Q = sum |q_j|:
 *     |D - F| <= u (sum |x_j| + Q) + n 2^-149,   sum |x_j| <= (1 + 2u) (F + 2 Q) + ...
 * (the triangle inequality: no second sum per row). In the float sum df of the n terms,
 * in eight chains and a pairwise finish, each term meets one subtraction and at most
 * m = n/8 + 4 roundings, so df is within m u F of F (and n m 2^-149 for subnormals); the
 * double sums d (the search's l1 of x, whose value every answer carries) and qabs (of Q)
 * are within n 2^-53 <= 2^-41 (n <= 4096) of theirs. Together, to first order,
 *     |d - df| <= u ((m + 1) df + 2 qabs) + n 2^-139,
 * which E = 2u ((m + 2) df + 2 qabs) + n 2^-130 covers with a factor of two to spare
 * (also for the rounding of df - E and df + E): for 64 bins, E = u (28 df + 4 qabs). So
 * lo = df - E <= d <= df + E = hi for every row, and a search needs the exact x only of
 * rows whose lo can reach its k-th best hi (index_search.c): the rows it answers with
 * and any within E of them, a few millionths of the distance.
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

/* df = sum |f_j - g_j| in float, g the query rounded to float: eight chains (one AVX2
 * register where the CPU has it), which is what keeps the per-row cost below the double
 * distance's; the bound above holds for any order of the additions. */
__attribute__((target_clones("avx2", "default")))
static float l1_float(const float *restrict f, const float *restrict g, int n)
{
    float s[8] = {0};
    int j = 0;
    for (; j + 8 <= n; j += 8)
        for (int k = 0; k < 8; k++)
            s[k] += fabsf(f[j + k] - g[j + k]);
    for (; j < n; j++)
        s[0] += fabsf(f[j] - g[j]);
    return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

double index_float_bounds(const skull_index *ix, int v, size_t r, const float *gquery,
                          double qabs, double *lo, double *hi)
{
    double df = l1_float(ix->vecf[v] + r * (size_t)ix->bins, gquery, ix->bins);
    double err = 0x1p-23 * ((double)(ix->bins / 8 + 6) * df + 2.0 * qabs) + ix->bins * 0x1p-130;
    *lo = df - err;
    *hi = df + err;
    if (!(*lo <= *hi) || isinf(err)) { /* a NaN, or a value beyond float's range */
        *lo = -INFINITY;
        *hi = INFINITY;
    }
    return df;
}

double index_float_query(const skull_index *ix, const double *query, float *gquery)
{
    double qabs = 0.0;
    for (int j = 0; j < ix->bins; j++) {
        gquery[j] = (float)query[j];
        qabs += fabs(query[j]);
    }
    return qabs;
}

int index_exact_row(const skull_index *ix, void *reader, int v, size_t r, double *out,
                    swkdd_error *e)
{
    int rc = ix->src.fetch(reader, ix->pk[r], (swkdd_variant)v, ix->bins, out, e);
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

static char no_reader; /* what a non-compact index's calls carry */

void *index_reader_open(const skull_index *ix, swkdd_error *e)
{
    return index_is_compact(ix) ? ix->src.open(ix->src.ctx, e) : &no_reader;
}

void index_reader_close(const skull_index *ix, void *reader)
{
    if (reader && reader != &no_reader)
        ix->src.close(ix->src.ctx, reader);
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
