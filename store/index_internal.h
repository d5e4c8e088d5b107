/*
 * index_internal.h — the layout of the search index, shared by index.c (rows, ids,
 * updates) and index_search.c (the scan). Nothing else looks inside.
 */
#ifndef SWKDD_INDEX_INTERNAL_H
#define SWKDD_INDEX_INTERNAL_H

#include <pthread.h>

#include "index.h"

#define INDEX_BLOCK 8 /* bins per block of the lower-bound matrix */
#define INDEX_TILE 256 /* rows per tile of the lower-bound matrix */

/* The block sums are floats in tiles of INDEX_TILE rows, block-major inside a tile, so
 * that the bound of a whole tile is a few vector instructions per block and the matrix
 * (32 bytes a row for 64 bins) stays in the L2 cache for 100,000 rows. Growing appends
 * tiles; nothing moves. */
static inline size_t index_blk_at(size_t row, int blocks, int block)
{
    return (row / INDEX_TILE) * INDEX_TILE * (size_t)blocks + (size_t)block * INDEX_TILE +
           row % INDEX_TILE;
}

struct skull_index {
    pthread_rwlock_t lock;
    int bins, blocks;     /* bins per vector, ceil(bins / INDEX_BLOCK) */
    size_t rows, cap;
    size_t reserved;      /* rows promised to prepared puts (index.h) */
    int64_t *pk;
    char (*ids)[SKULL_ID_SIZE];
    skull_meta *meta;
    uint32_t *vertices;   /* what each row's descriptor was computed from (its warnings) */
    /* rows x bins, comparable: as doubles, or in a compact index (src.fetch set) as
     * floats, the doubles then read from src (index_compact.c) */
    double *vec[SWKDD_VARIANT_COUNT];
    float *vecf[SWKDD_VARIANT_COUNT];
    index_source src;
    float *blk[SWKDD_VARIANT_COUNT];  /* block sums of vec, tiled (index_blk_at) */
    double blk_abs_max[SWKDD_VARIANT_COUNT]; /* max over rows of sum |block sum| */
    /* id -> row, open addressing with linear probing (see index.c) */
    uint64_t *slots;
    size_t nslots;
};

/* For index_batch.c, with the write lock held: room for cap rows; the id of row r into
 * the hash (the id must be new). */
int index_grow(skull_index *ix, size_t cap, swkdd_error *e);
/* Room for `rows` rows, growing by at least doubling (so appends stay amortised O(1)). */
int index_room_for(skull_index *ix, size_t rows, swkdd_error *e);
void index_hash_insert(skull_index *ix, size_t r);
/* Row r is about to be appended: when it opens a tile, the tile's block sums are zeroed
 * first, since the bound kernel reads whole tiles (the rows past the last are then
 * defined). Done here rather than when growing, which doubles the room: zeroing all of
 * it touched 128 MB more at a million rows than the rows use. */
void index_tile_start(skull_index *ix, size_t r);
/* The row of id, with a lock held: 1 found, 0 not. */
int index_find_row(const skull_index *ix, const char *id, size_t *row);
/* A vertex count as a row stores it (saturated at UINT32_MAX). */
uint32_t index_vertex_count(size_t vertices);

/* ---- a compact index's rows (index_compact.c) ---- */
static inline int index_is_compact(const skull_index *ix) { return ix->src.fetch != NULL; }
/* Stores the comparable vector v (bins doubles) as row r holds it: as it is, or in a
 * compact index rounded to float. */
void index_store_row(skull_index *ix, size_t r, int v, const double *comparable);
/* Bounds of the exact distance sum (l1 of index_search.c) of compact row r to the query:
 * gquery is the query rounded to float, qabs = sum |query_j| (computed in double);
 * *lo <= l1(exact row, query) <= *hi; lo is -INFINITY and hi INFINITY when the float row
 * cannot bound it (a value beyond float's range, a NaN). Returns the float distance. */
double index_float_bounds(const skull_index *ix, int v, size_t r, const float *gquery,
                          double qabs, double *lo, double *hi);
/* gquery and qabs of index_float_bounds for a query of ix->bins doubles. */
double index_float_query(const skull_index *ix, const double *query, float *gquery);
/* Compact row r's exact comparable vector v from the reader: 1 read, 0 the store no
 * longer holds what the index does (the record changed since, and the index is about
 * to follow: try again after releasing the lock), -1 error. */
int index_exact_row(const skull_index *ix, void *reader, int v, size_t r, double *out,
                    swkdd_error *e);
/* The reader of one call: NULL and *e set when the source cannot give one; a
 * non-compact index gets a dummy that index_reader_close ignores. */
void *index_reader_open(const skull_index *ix, swkdd_error *e);
void index_reader_close(const skull_index *ix, void *reader);
/* Waits a little before a call tries again (index_exact_row said 0); 0 while it may,
 * -1 with *e set after too many tries. */
int index_retry_wait(int attempt, swkdd_error *e);

#endif
