/*
 * index_search.c — exact k-nearest search over the index (see index.h).
 *
 * One pass over the rows, a tile of INDEX_TILE rows at a time, under the read lock:
 *   1. lower bounds for the tile: L1 distance of the query's block sums to each row's
 *      (|sum a - sum b| <= sum |a - b| for each block), a few vector instructions per
 *      block over a matrix small enough to stay in cache;
 *   2. the full distance only of rows whose bound does not exceed the current k-th best
 *      (plus a rounding margin for the float bounds, derived below), kept in a heap.
 * The answer is the one of scoring every row in full, only cheaper: a row is skipped
 * only when its true distance provably exceeds the k-th best. Ties are broken by id.
 */
#include "index_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

/* Sum of |a_j - b_j| in double: the exact distance (times bins). Compiled for AVX2
 * where the CPU has it; four accumulators keep four independent chains. */
__attribute__((target_clones("avx2", "default")))
static double l1(const double *restrict a, const double *restrict b, int n)
{
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
        s0 += fabs(a[j] - b[j]);
        s1 += fabs(a[j + 1] - b[j + 1]);
        s2 += fabs(a[j + 2] - b[j + 2]);
        s3 += fabs(a[j + 3] - b[j + 3]);
    }
    for (; j < n; j++)
        s0 += fabs(a[j] - b[j]);
    return (s0 + s1) + (s2 + s3);
}

/* Lower bounds of one tile: lb[r] = sum_b |tile[b][r] - q[b]|; returns the smallest, so
 * that a tile with no candidate costs no per-row work at all. */
__attribute__((target_clones("avx2", "default")))
static float tile_bounds(const float *restrict tile, int blocks, const float *restrict q,
                         float *restrict lb)
{
    for (int r = 0; r < INDEX_TILE; r++)
        lb[r] = 0.0f;
    for (int b = 0; b < blocks; b++) {
        const float *col = tile + (size_t)b * INDEX_TILE;
        float qb = q[b];
        for (int r = 0; r < INDEX_TILE; r++)
            lb[r] += fabsf(col[r] - qb);
    }
    float m = lb[0];
    for (int r = 1; r < INDEX_TILE; r++)
        m = lb[r] < m ? lb[r] : m;
    return m;
}

static int filter_match(const skull_index *ix, size_t r, const index_filter *f)
{
    const skull_meta *m = &ix->meta[r];
    if (f->exclude_id && !strcmp(ix->ids[r], f->exclude_id))
        return 0;
    if (f->sex && (!m->sex || strcmp(m->sex, f->sex)))
        return 0;
    if (f->population && (!m->population || strcmp(m->population, f->population)))
        return 0;
    if (f->case_number && (!m->case_number || strcmp(m->case_number, f->case_number)))
        return 0;
    if (f->label_prefix &&
        (!m->label || strncmp(m->label, f->label_prefix, strlen(f->label_prefix))))
        return 0;
    if (f->tag && !meta_has_tag(m, f->tag))
        return 0;
    if (!isnan(f->age_min) && (!m->has_age || m->age < f->age_min))
        return 0;
    if (!isnan(f->age_max) && (!m->has_age || m->age > f->age_max))
        return 0;
    return 1;
}

static int has_filter(const index_filter *f)
{
    return f && (f->exclude_id || f->sex || f->population || f->case_number ||
                 f->label_prefix || f->tag || !isnan(f->age_min) || !isnan(f->age_max));
}

/* ---- a max-heap of (distance, row): the top is the worst of the best k ---- */
typedef struct {
    double d;
    size_t row;
} entry;

typedef struct {
    entry *e;
    int n, k;
    const skull_index *ix;
} heap;

/* a is worse than b: larger distance, or equal distance and larger id. */
static int worse(const heap *h, entry a, entry b)
{
    if (a.d != b.d)
        return a.d > b.d;
    return strcmp(h->ix->ids[a.row], h->ix->ids[b.row]) > 0;
}

static void sift_down(heap *h, int i)
{
    for (;;) {
        int l = 2 * i + 1, r = l + 1, m = i;
        if (l < h->n && worse(h, h->e[l], h->e[m])) m = l;
        if (r < h->n && worse(h, h->e[r], h->e[m])) m = r;
        if (m == i)
            return;
        entry t = h->e[i]; h->e[i] = h->e[m]; h->e[m] = t;
        i = m;
    }
}

static void heap_offer(heap *h, entry x)
{
    if (h->n < h->k) {
        int i = h->n++;
        h->e[i] = x;
        while (i && worse(h, h->e[i], h->e[(i - 1) / 2])) {
            entry t = h->e[i]; h->e[i] = h->e[(i - 1) / 2]; h->e[(i - 1) / 2] = t;
            i = (i - 1) / 2;
        }
    } else if (worse(h, h->e[0], x)) {
        h->e[0] = x;
        sift_down(h, 0);
    }
}

static int cmp_entries(const void *a, const void *b, void *ctx)
{
    const heap *h = ctx;
    const entry *x = a, *y = b;
    return worse(h, *x, *y) ? 1 : worse(h, *y, *x) ? -1 : 0;
}

/* The bound above which a row cannot enter the result. The float bound differs from
 * the exact bound of the double block sums by at most a few float roundings of the
 * magnitudes involved: each of the 2*blocks stored/query sums is off by at most
 * |s| 2^-24, and the blocks additions and subtractions add at most (blocks + 1) 2^-24
 * of the running sum, which is at most margin_base = sum|query sums| + max_row sum|row
 * sums|. 4 (blocks + 2) 2^-24 margin_base covers both with a factor of two to spare;
 * the relative 1e-12 covers the double rounding of the exact distances. */
static double cutoff(const heap *h, double max_sum, double margin)
{
    double t = h->n == h->k && h->e[0].d < max_sum ? h->e[0].d : max_sum;
    return t + margin + 1e-12 * (1.0 + t);
}

int skull_index_search(skull_index *ix, swkdd_variant v, const double *query, int k,
                       double max_distance, const index_filter *f, index_hit *hits,
                       int *count, index_search_stats *stats, swkdd_error *e)
{
    *count = 0;
    if ((int)v < 0 || v >= SWKDD_VARIANT_COUNT || k < 1)
        return app_error_set(e, SWKDD_ERR_USAGE, "search: variant %d, k %d", (int)v, k);
    entry *mem = malloc((size_t)k * sizeof *mem);
    if (!mem)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (search)");
    index_search_stats st = {0};
    double max_sum = isnan(max_distance) ? INFINITY : max_distance * ix->bins;
    float qb[INDEX_MAX_BINS / INDEX_BLOCK + 1], lb[INDEX_TILE];
    double qsum = 0.0;
    for (int b = 0; b < ix->blocks; b++) {
        double s = 0.0;
        for (int j = b * INDEX_BLOCK; j < ix->bins && j < (b + 1) * INDEX_BLOCK; j++)
            s += query[j];
        qb[b] = (float)s;
        qsum += fabs(s);
    }
    int filtered = has_filter(f);
    heap best = {mem, 0, k, ix};

    pthread_rwlock_rdlock(&ix->lock);
    const double *vec = ix->vec[v];
    double margin = 4.0 * (ix->blocks + 2) * 0x1p-24 * (qsum + ix->blk_abs_max[v]);
    double t = cutoff(&best, max_sum, margin);
    st.rows = ix->rows;
    for (size_t base = 0; base < ix->rows; base += INDEX_TILE) {
        float least = tile_bounds(ix->blk[v] + base * (size_t)ix->blocks, ix->blocks, qb, lb);
        if (!(least <= t)) /* (the unused tail of the last tile only lowers least) */
            continue;
        size_t end = ix->rows - base < INDEX_TILE ? ix->rows - base : INDEX_TILE;
        for (size_t i = 0; i < end; i++) {
            if (!(lb[i] <= t))
                continue;
            size_t r = base + i;
            if (filtered && !filter_match(ix, r, f))
                continue;
            double d = l1(vec + r * (size_t)ix->bins, query, ix->bins);
            st.evaluated++;
            if (d <= max_sum) {
                heap_offer(&best, (entry){d, r});
                t = cutoff(&best, max_sum, margin);
            }
        }
    }
    qsort_r(best.e, (size_t)best.n, sizeof *best.e, cmp_entries, &best);
    int n = 0;
    for (; n < best.n; n++) {
        size_t r = best.e[n].row;
        snprintf(hits[n].id, SKULL_ID_SIZE, "%s", ix->ids[r]);
        hits[n].distance = best.e[n].d / ix->bins;
        hits[n].similarity = exp(-hits[n].distance);
        hits[n].vertices = ix->vertices[r];
        if (meta_copy(&hits[n].meta, &ix->meta[r], e) < 0)
            break;
    }
    int complete = n == best.n;
    pthread_rwlock_unlock(&ix->lock);
    free(mem);
    if (stats)
        *stats = st;
    if (!complete) {
        index_hits_free(hits, n);
        return -1;
    }
    *count = n;
    return 0;
}

int skull_index_hit(skull_index *ix, swkdd_variant v, const double *query, const char *id,
                    const index_filter *f, index_hit *hit, size_t *rank, swkdd_error *e)
{
    if ((int)v < 0 || v >= SWKDD_VARIANT_COUNT)
        return app_error_set(e, SWKDD_ERR_USAGE, "hit: variant %d", (int)v);
    pthread_rwlock_rdlock(&ix->lock);
    const double *vec = ix->vec[v];
    size_t row = 0, nearer = 0;
    int found = index_find_row(ix, id, &row) && (!has_filter(f) || filter_match(ix, row, f));
    double d = found ? l1(vec + row * (size_t)ix->bins, query, ix->bins) : 0.0;
    for (size_t r = 0; found && r < ix->rows; r++) {
        if (r == row || (has_filter(f) && !filter_match(ix, r, f)))
            continue;
        double x = l1(vec + r * (size_t)ix->bins, query, ix->bins);
        nearer += x < d || (x == d && strcmp(ix->ids[r], ix->ids[row]) < 0);
    }
    int ok = 1;
    if (found) {
        snprintf(hit->id, SKULL_ID_SIZE, "%s", ix->ids[row]);
        hit->distance = d / ix->bins;
        hit->similarity = exp(-hit->distance);
        hit->vertices = ix->vertices[row];
        ok = meta_copy(&hit->meta, &ix->meta[row], e) == 0;
        *rank = nearer + 1;
    }
    pthread_rwlock_unlock(&ix->lock);
    return !ok ? -1 : found;
}

void index_hits_free(index_hit *hits, int count)
{
    for (int i = 0; i < count; i++)
        meta_free(&hits[i].meta);
}
