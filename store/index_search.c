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
 *
 * A compact index (float rows, index_compact.c) scores in two passes instead: the scan
 * computes each row's float distance, which bounds the exact one (lo <= d <= hi), keeps
 * the k smallest hi and the rows whose lo does not exceed the k-th of them; then it reads
 * the exact rows of those candidates and ranks them as above. Every row of the exact
 * answer is a candidate (its d is at most the k-th best d, which is at most the k-th
 * smallest hi), so the answer is the same to the last bit.
 */
#include "index_internal.h"

#include <math.h>
#include <stdint.h>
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

/* The row of f's exclude_id, found once per call (comparing ids row by row cost a fifth
 * of a search by id), or SIZE_MAX. With the lock held. */
static size_t excluded_row(const skull_index *ix, const index_filter *f)
{
    size_t row;
    return f && f->exclude_id && index_find_row(ix, f->exclude_id, &row) ? row : SIZE_MAX;
}

/* excluded: excluded_row(ix, f). */
static int filter_match(const skull_index *ix, size_t r, const index_filter *f, size_t excluded)
{
    const skull_meta *m = &ix->meta[r];
    if (r == excluded)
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
static double cutoff_at(double t, double margin) { return t + margin + 1e-12 * (1.0 + t); }

static double cutoff(const heap *h, double max_sum, double margin)
{
    return cutoff_at(h->n == h->k && h->e[0].d < max_sum ? h->e[0].d : max_sum, margin);
}

/* ---- a compact index's first pass: the bounds and the candidates ---- */
typedef struct {
    size_t row;
    double lo;
} candidate;

typedef struct {
    double *hi;        /* max-heap of the k smallest upper bounds of eligible rows */
    int nhi, k;
    double max_sum;
    candidate *c;      /* rows whose lower bound did not exceed limit() when seen */
    size_t n, cap;
} bounds;

/* Whatever the exact k-th best distance is, it is at most this. */
static double limit(const bounds *b)
{
    return b->nhi == b->k && b->hi[0] < b->max_sum ? b->hi[0] : b->max_sum;
}

/* A row with d <= hi <= max_sum for sure (so an eligible one). */
static void offer_hi(bounds *b, double hi)
{
    if (b->nhi < b->k) {
        int i = b->nhi++;
        for (; i && b->hi[(i - 1) / 2] < hi; i = (i - 1) / 2)
            b->hi[i] = b->hi[(i - 1) / 2];
        b->hi[i] = hi;
        return;
    }
    if (!(hi < b->hi[0]))
        return;
    int i = 0; /* sift the new top down */
    for (;;) {
        int l = 2 * i + 1, r = l + 1, m = l;
        if (l >= b->nhi)
            break;
        if (r < b->nhi && b->hi[r] > b->hi[l])
            m = r;
        if (!(b->hi[m] > hi))
            break;
        b->hi[i] = b->hi[m];
        i = m;
    }
    b->hi[i] = hi;
}

/* Keeps row as a candidate; when the list is full, first drops those the limit has
 * since excluded (it only falls). -1 out of memory. */
static int add_candidate(bounds *b, size_t row, double lo)
{
    if (b->n == b->cap) {
        size_t kept = 0;
        double t = limit(b);
        for (size_t i = 0; i < b->n; i++)
            if (b->c[i].lo <= t)
                b->c[kept++] = b->c[i];
        b->n = kept;
    }
    if (b->n >= b->cap / 2) { /* room to spare, so compaction stays amortised */
        size_t cap = b->cap ? 2 * b->cap : 256;
        candidate *c = realloc(b->c, cap * sizeof *c);
        if (!c)
            return -1;
        b->c = c;
        b->cap = cap;
    }
    b->c[b->n++] = (candidate){row, lo};
    return 0;
}

/* The first pass over a compact index, with its read lock held: 0, or -1 out of memory. */
static int scan_compact(const skull_index *ix, swkdd_variant v, const double *query,
                        const float *qb, double margin, const index_filter *f, bounds *b,
                        index_search_stats *st)
{
    float lb[INDEX_TILE];
    int filtered = has_filter(f);
    size_t excluded = excluded_row(ix, f);
    float gquery[INDEX_MAX_BINS];
    double qabs = index_float_query(ix, query, gquery);
    double t = cutoff_at(limit(b), margin);
    for (size_t base = 0; base < ix->rows; base += INDEX_TILE) {
        float least = tile_bounds(ix->blk[v] + base * (size_t)ix->blocks, ix->blocks, qb, lb);
        if (!(least <= t))
            continue;
        size_t end = ix->rows - base < INDEX_TILE ? ix->rows - base : INDEX_TILE;
        for (size_t i = 0; i < end; i++) {
            if (!(lb[i] <= t))
                continue;
            size_t r = base + i;
            if (filtered && !filter_match(ix, r, f, excluded))
                continue;
            double lo, hi;
            index_float_bounds(ix, (int)v, r, gquery, qabs, &lo, &hi);
            st->evaluated++;
            if (!(lo <= limit(b)))
                continue;
            if (add_candidate(b, r, lo) < 0)
                return -1;
            if (hi <= b->max_sum) {
                offer_hi(b, hi);
                t = cutoff_at(limit(b), margin);
            }
        }
    }
    return 0;
}

/* The second pass: the candidates' exact distances into best. 1 done, 0 a record changed
 * meanwhile (index_exact_row), -1 error. */
static int rescore(const skull_index *ix, void *reader, swkdd_variant v, const double *query,
                   const bounds *b, heap *best, index_search_stats *st, swkdd_error *e)
{
    double t = limit(b), x[INDEX_MAX_BINS];
    for (size_t i = 0; i < b->n; i++) {
        if (!(b->c[i].lo <= t))
            continue;
        int rc = index_exact_row(ix, reader, (int)v, b->c[i].row, x, e);
        if (rc <= 0)
            return rc;
        st->exact++;
        double d = l1(x, query, ix->bins);
        if (d <= b->max_sum)
            heap_offer(best, (entry){d, b->c[i].row});
    }
    return 1;
}

/* The scan of an index of doubles, with its read lock held: best gets the k nearest. */
static void scan_exact(const skull_index *ix, swkdd_variant v, const double *query,
                       const float *qb, double margin, double max_sum, const index_filter *f,
                       heap *best, index_search_stats *st)
{
    float lb[INDEX_TILE];
    const double *vec = ix->vec[v];
    int filtered = has_filter(f);
    size_t excluded = excluded_row(ix, f);
    double t = cutoff(best, max_sum, margin);
    for (size_t base = 0; base < ix->rows; base += INDEX_TILE) {
        float least = tile_bounds(ix->blk[v] + base * (size_t)ix->blocks, ix->blocks, qb, lb);
        if (!(least <= t)) /* (the unused tail of the last tile only lowers least) */
            continue;
        size_t end = ix->rows - base < INDEX_TILE ? ix->rows - base : INDEX_TILE;
        for (size_t i = 0; i < end; i++) {
            if (!(lb[i] <= t))
                continue;
            size_t r = base + i;
            if (filtered && !filter_match(ix, r, f, excluded))
                continue;
            double d = l1(vec + r * (size_t)ix->bins, query, ix->bins);
            st->evaluated++;
            if (d <= max_sum) {
                heap_offer(best, (entry){d, r});
                t = cutoff(best, max_sum, margin);
            }
        }
    }
}

/* best, sorted, into hits (with the lock held): the count, or -1 (hits freed). */
static int emit_hits(const skull_index *ix, heap *best, index_hit *hits, swkdd_error *e)
{
    qsort_r(best->e, (size_t)best->n, sizeof *best->e, cmp_entries, best);
    for (int n = 0; n < best->n; n++) {
        size_t r = best->e[n].row;
        snprintf(hits[n].id, SKULL_ID_SIZE, "%s", ix->ids[r]);
        hits[n].distance = best->e[n].d / ix->bins;
        hits[n].similarity = exp(-hits[n].distance);
        hits[n].vertices = ix->vertices[r];
        if (meta_copy(&hits[n].meta, &ix->meta[r], e) < 0) {
            index_hits_free(hits, n);
            return -1;
        }
    }
    return best->n;
}

/* One try of a search with the read lock held: the hit count, 0 with *retry set when a
 * record changed meanwhile (a compact index), -1 error. */
static int search_locked(skull_index *ix, void *reader, swkdd_variant v, const double *query,
                         const float *qb, double qsum, double max_sum, const index_filter *f,
                         heap *best, bounds *b, index_hit *hits, index_search_stats *st,
                         int *retry, swkdd_error *e)
{
    double margin = 4.0 * (ix->blocks + 2) * 0x1p-24 * (qsum + ix->blk_abs_max[v]);
    *st = (index_search_stats){.rows = ix->rows};
    best->n = 0;
    *retry = 0;
    if (!index_is_compact(ix)) {
        scan_exact(ix, v, query, qb, margin, max_sum, f, best, st);
        return emit_hits(ix, best, hits, e);
    }
    b->nhi = 0;
    b->n = 0;
    if (scan_compact(ix, v, query, qb, margin, f, b, st) < 0)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (search candidates)");
    int rc = rescore(ix, reader, v, query, b, best, st, e);
    if (rc <= 0) {
        *retry = rc == 0;
        return rc;
    }
    return emit_hits(ix, best, hits, e);
}

int skull_index_search(skull_index *ix, swkdd_variant v, const double *query, int k,
                       double max_distance, const index_filter *f, index_hit *hits,
                       int *count, index_search_stats *stats, swkdd_error *e)
{
    *count = 0;
    if ((int)v < 0 || v >= SWKDD_VARIANT_COUNT || k < 1)
        return app_error_set(e, SWKDD_ERR_USAGE, "search: variant %d, k %d", (int)v, k);
    entry *mem = malloc((size_t)k * sizeof *mem);
    double *hi = index_is_compact(ix) ? malloc((size_t)k * sizeof *hi) : NULL;
    void *reader = mem && (hi || !index_is_compact(ix)) ? index_reader_open(ix, e) : NULL;
    if (!reader) {
        free(mem);
        free(hi);
        return mem && (hi || !index_is_compact(ix))
                   ? -1
                   : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (search)");
    }
    index_search_stats st = {0};
    double max_sum = isnan(max_distance) ? INFINITY : max_distance * ix->bins;
    float qb[INDEX_MAX_BINS / INDEX_BLOCK + 1];
    double qsum = 0.0;
    for (int b = 0; b < ix->blocks; b++) {
        double s = 0.0;
        for (int j = b * INDEX_BLOCK; j < ix->bins && j < (b + 1) * INDEX_BLOCK; j++)
            s += query[j];
        qb[b] = (float)s;
        qsum += fabs(s);
    }
    heap best = {mem, 0, k, ix};
    bounds b = {hi, 0, k, max_sum, NULL, 0, 0};
    int n, retry;
    for (int attempt = 0;; attempt++) {
        pthread_rwlock_rdlock(&ix->lock);
        n = search_locked(ix, reader, v, query, qb, qsum, max_sum, f, &best, &b, hits, &st,
                          &retry, e);
        pthread_rwlock_unlock(&ix->lock);
        if (!retry)
            break;
        if (index_retry_wait(attempt, e) < 0) {
            n = -1;
            break;
        }
    }
    index_reader_close(ix, reader);
    free(b.c);
    free(hi);
    free(mem);
    if (stats)
        *stats = st;
    if (n < 0)
        return -1;
    *count = n;
    return 0;
}

/* Whether row r is nearer to the query than the row at distance d (ties by id), with
 * the lock held: 1, 0, or -1 error; *retry when a record changed meanwhile. In a compact
 * index the float bounds decide all rows but those within their rounding of d. */
static int nearer_than(const skull_index *ix, void *reader, swkdd_variant v,
                       const double *query, const float *gquery, double qabs, size_t r,
                       size_t row, double d, int *retry, swkdd_error *e)
{
    double x;
    if (!index_is_compact(ix)) {
        x = l1(ix->vec[v] + r * (size_t)ix->bins, query, ix->bins);
    } else {
        double lo, hi, exact[INDEX_MAX_BINS];
        index_float_bounds(ix, (int)v, r, gquery, qabs, &lo, &hi);
        if (hi < d)
            return 1;
        if (lo > d)
            return 0;
        int rc = index_exact_row(ix, reader, (int)v, r, exact, e);
        if (rc <= 0) {
            *retry = rc == 0;
            return -1;
        }
        x = l1(exact, query, ix->bins);
    }
    return x < d || (x == d && strcmp(ix->ids[r], ix->ids[row]) < 0);
}

/* skull_index_hit with the read lock held: 1 found, 0 not, -1 error (*retry: try again). */
static int hit_locked(skull_index *ix, void *reader, swkdd_variant v, const double *query,
                      const char *id, const index_filter *f, index_hit *hit, size_t *rank,
                      int *retry, swkdd_error *e)
{
    size_t row = 0, nearer = 0;
    *retry = 0;
    size_t excluded = excluded_row(ix, f);
    float gquery[INDEX_MAX_BINS];
    double qabs = index_is_compact(ix) ? index_float_query(ix, query, gquery) : 0.0;
    if (!index_find_row(ix, id, &row) || (has_filter(f) && !filter_match(ix, row, f, excluded)))
        return 0;
    double d, x[INDEX_MAX_BINS];
    if (!index_is_compact(ix)) {
        d = l1(ix->vec[v] + row * (size_t)ix->bins, query, ix->bins);
    } else {
        int rc = index_exact_row(ix, reader, (int)v, row, x, e);
        if (rc <= 0) {
            *retry = rc == 0;
            return -1;
        }
        d = l1(x, query, ix->bins);
    }
    for (size_t r = 0; rank && r < ix->rows; r++) {
        if (r == row || (has_filter(f) && !filter_match(ix, r, f, excluded)))
            continue;
        int closer = nearer_than(ix, reader, v, query, gquery, qabs, r, row, d, retry, e);
        if (closer < 0)
            return -1;
        nearer += (size_t)closer;
    }
    snprintf(hit->id, SKULL_ID_SIZE, "%s", ix->ids[row]);
    hit->distance = d / ix->bins;
    hit->similarity = exp(-hit->distance);
    hit->vertices = ix->vertices[row];
    if (meta_copy(&hit->meta, &ix->meta[row], e) < 0)
        return -1;
    if (rank)
        *rank = nearer + 1;
    return 1;
}

int skull_index_hit(skull_index *ix, swkdd_variant v, const double *query, const char *id,
                    const index_filter *f, index_hit *hit, size_t *rank, swkdd_error *e)
{
    if ((int)v < 0 || v >= SWKDD_VARIANT_COUNT)
        return app_error_set(e, SWKDD_ERR_USAGE, "hit: variant %d", (int)v);
    void *reader = index_reader_open(ix, e);
    if (!reader)
        return -1;
    int rc, retry;
    for (int attempt = 0;; attempt++) {
        pthread_rwlock_rdlock(&ix->lock);
        rc = hit_locked(ix, reader, v, query, id, f, hit, rank, &retry, e);
        pthread_rwlock_unlock(&ix->lock);
        if (!retry)
            break;
        if (index_retry_wait(attempt, e) < 0) {
            rc = -1;
            break;
        }
    }
    index_reader_close(ix, reader);
    return rc;
}

void index_hits_free(index_hit *hits, int count)
{
    for (int i = 0; i < count; i++)
        meta_free(&hits[i].meta);
}
