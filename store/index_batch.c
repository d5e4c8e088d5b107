/*
 * index_batch.c — bulk loading of the search index (see index.h).
 *
 * Start-up with a million records is dominated by reading them; with the rows prepared
 * outside the index lock, the per-range loader threads (registry.c) overlap their
 * SQLite scans and their arithmetic, and only the final copy into the matrices and the
 * id hash is serialised.
 */
#include "index_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "apperr.h"

struct index_batch {
    skull_index *ix;
    int cap, n;
    int64_t *pk;
    char (*ids)[SKULL_ID_SIZE];
    skull_meta *meta;
    uint32_t *vertices;
    double *vec[SWKDD_VARIANT_COUNT];  /* cap x bins */
    double *sums[SWKDD_VARIANT_COUNT]; /* cap x blocks */
    double abs_max[SWKDD_VARIANT_COUNT];
};

void index_batch_free(index_batch *b)
{
    if (!b)
        return;
    for (int i = 0; i < b->n; i++)
        meta_free(&b->meta[i]);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        free(b->vec[v]);
        free(b->sums[v]);
    }
    free(b->pk);
    free(b->ids);
    free(b->meta);
    free(b->vertices);
    free(b);
}

index_batch *index_batch_new(skull_index *ix, int cap, swkdd_error *e)
{
    index_batch *b = calloc(1, sizeof *b);
    int ok = b != NULL;
    if (ok) {
        b->ix = ix;
        b->cap = cap;
        ok = (b->pk = malloc((size_t)cap * sizeof *b->pk)) && (b->ids = malloc((size_t)cap * sizeof *b->ids)) &&
             (b->meta = calloc((size_t)cap, sizeof *b->meta)) &&
             (b->vertices = malloc((size_t)cap * sizeof *b->vertices));
        for (int v = 0; ok && v < SWKDD_VARIANT_COUNT; v++)
            ok = (b->vec[v] = malloc((size_t)cap * (size_t)ix->bins * sizeof(double))) &&
                 (b->sums[v] = malloc((size_t)cap * (size_t)ix->blocks * sizeof(double)));
    }
    if (!ok) {
        index_batch_free(b);
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (index batch)");
        return NULL;
    }
    return b;
}

int index_batch_full(const index_batch *b) { return b->n == b->cap; }

/* Copies (from doubles or little-endian bytes) and prepares row i of the batch. */
static int add(index_batch *b, int64_t pk, const char *id, const skull_meta *meta,
               size_t vertices, const void *src[SWKDD_VARIANT_COUNT], int le, swkdd_error *e)
{
    skull_index *ix = b->ix;
    size_t idlen = strlen(id);
    if (idlen >= SKULL_ID_SIZE)
        return app_error_set(e, SWKDD_ERR_USAGE, "index: id too long");
    if (b->n == b->cap && index_batch_commit(b, e) < 0)
        return -1;
    int i = b->n;
    if (meta_copy(&b->meta[i], meta, e) < 0)
        return -1;
    b->pk[i] = pk;
    b->vertices[i] = index_vertex_count(vertices);
    memcpy(b->ids[i], id, idlen + 1);
    double *x[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        x[v] = b->vec[v] + (size_t)i * (size_t)ix->bins;
        if (le)
            doubles_from_le(src[v], (size_t)ix->bins, x[v]);
        else
            memcpy(x[v], src[v], (size_t)ix->bins * sizeof *x[v]);
    }
    /* as swkdd_descriptor_comparable: SWKDD and the spectrum as they are, the other two
     * z-scored */
    index_zscore2(x[SWKDD_VARIANT_CDF], x[SWKDD_VARIANT_SVD], ix->bins);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        double total = 0.0;
        for (int k = 0; k < ix->blocks; k++) {
            double s = 0.0;
            for (int j = k * INDEX_BLOCK; j < ix->bins && j < (k + 1) * INDEX_BLOCK; j++)
                s += x[v][j];
            b->sums[v][(size_t)i * (size_t)ix->blocks + (size_t)k] = s;
            total += fabs(s);
        }
        if (total > b->abs_max[v] || isnan(total))
            b->abs_max[v] = isnan(total) ? INFINITY : total;
    }
    b->n++;
    return 0;
}

int index_batch_add(index_batch *b, int64_t pk, const char *id, const skull_meta *meta,
                    size_t vertices, const double *raw[SWKDD_VARIANT_COUNT], swkdd_error *e)
{
    const void *src[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        src[v] = raw[v];
    return add(b, pk, id, meta, vertices, src, 0, e);
}

int index_batch_add_le(index_batch *b, int64_t pk, const char *id, const skull_meta *meta,
                       size_t vertices, const void *le[SWKDD_VARIANT_COUNT], swkdd_error *e)
{
    return add(b, pk, id, meta, vertices, le, 1, e);
}

/* Asks the kernel to back [p, p + size) with pages now, in one call, instead of one page
 * fault at a time at first touch. Only a hint: without MADV_POPULATE_WRITE (before Linux
 * 5.14) or where the kernel refuses, the pages come at first touch as before. */
static void populate(void *p, size_t size)
{
#ifdef MADV_POPULATE_WRITE
    uintptr_t page = (uintptr_t)sysconf(_SC_PAGESIZE), a = (uintptr_t)p;
    uintptr_t start = (a + page - 1) / page * page, end = (a + size) / page * page;
    if (end > start)
        (void)madvise((void *)start, end - start, MADV_POPULATE_WRITE);
#else
    (void)p, (void)size;
#endif
}

/* The pages of the vector rows the next commits will fill, brought in before the write
 * lock, by this loader in parallel with the others. Why: at start-up the first touch of
 * the index's vectors (2 GB for a million records) happened in the copy below, under the
 * write lock, one page fault at a time. On this project's VM (2 cores, idle) writing 2 GB
 * of fresh memory took 5.0 s fault by fault, and 0.33 s to populate plus 2.4 s to write
 * populated; start-up with a million records went from 8.9-10.6 s to 6.4-6.7 s, old and
 * new builds alternately (docs/benchmarks.md). Rows from the end of the index to two batches
 * past it: this batch's and one other loader's that may commit first (more loaders only
 * fault more pages the old way). The read lock keeps the arrays from moving. */
static void populate_next_rows(skull_index *ix, size_t n)
{
    pthread_rwlock_rdlock(&ix->lock);
    size_t from = ix->rows + ix->reserved, upto = from + 2 * n;
    upto = upto < ix->cap ? upto : ix->cap;
    for (int v = 0; from < upto && v < SWKDD_VARIANT_COUNT; v++) {
        if (index_is_compact(ix))
            populate(ix->vecf[v] + from * (size_t)ix->bins,
                     (upto - from) * (size_t)ix->bins * sizeof(float));
        else
            populate(ix->vec[v] + from * (size_t)ix->bins,
                     (upto - from) * (size_t)ix->bins * sizeof(double));
    }
    pthread_rwlock_unlock(&ix->lock);
}

int index_batch_commit(index_batch *b, swkdd_error *e)
{
    skull_index *ix = b->ix;
    if (!b->n)
        return 0;
    populate_next_rows(ix, (size_t)b->n);
    pthread_rwlock_wrlock(&ix->lock);
    /* prepared puts keep their rows */
    int rc = index_room_for(ix, ix->rows + ix->reserved + (size_t)b->n, e);
    for (int i = 0; rc == 0 && i < b->n; i++) {
        size_t r = ix->rows++;
        index_tile_start(ix, r);
        ix->pk[r] = b->pk[i];
        memcpy(ix->ids[r], b->ids[i], SKULL_ID_SIZE);
        ix->meta[r] = b->meta[i]; /* moved */
        ix->vertices[r] = b->vertices[i];
        meta_init(&b->meta[i]);
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
            index_store_row(ix, r, v, b->vec[v] + (size_t)i * (size_t)ix->bins);
            for (int k = 0; k < ix->blocks; k++)
                ix->blk[v][index_blk_at(r, ix->blocks, k)] =
                    (float)b->sums[v][(size_t)i * (size_t)ix->blocks + (size_t)k];
        }
        index_hash_insert(ix, r);
    }
    for (int v = 0; rc == 0 && v < SWKDD_VARIANT_COUNT; v++)
        if (b->abs_max[v] > ix->blk_abs_max[v])
            ix->blk_abs_max[v] = b->abs_max[v];
    pthread_rwlock_unlock(&ix->lock);
    for (int i = 0; i < b->n; i++)
        meta_free(&b->meta[i]);
    b->n = 0;
    return rc;
}
