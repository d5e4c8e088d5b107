/*
 * index.h — the in-memory search index: every enrolled skull's comparable vectors.
 *
 * One contiguous row-major matrix per variant (rows x bins doubles, z-scored as
 * swkdd_descriptor_comparable does), the ids, and the metadata the filters look at.
 * Loaded from the store at start-up and kept in step with every write (the registry
 * updates it inside its write lock). Readers (searches) share a read lock; writers
 * prefer over readers so a stream of searches cannot starve an enrolment.
 *
 * Search is exact: every row is considered. To stay fast it first scans a small
 * matrix of block sums (8 bins per block, as floats): by the triangle inequality the L1
 * distance of the block sums is a lower bound of the full distance, so a row whose bound
 * exceeds the current k-th best (by more than the float rounding) cannot be in the
 * result and its full vector is never read.
 */
#ifndef SWKDD_INDEX_H
#define SWKDD_INDEX_H

#include <stddef.h>
#include <stdint.h>

#include "record.h"
#include "swkdd.h"

#define INDEX_MAX_BINS 4096 /* longest vector an index holds (descriptor_json's limit) */

typedef struct skull_index skull_index;

/* Where a compact index reads a row's exact vector: the raw vector of variant v (bins
 * doubles, as put was given them) of the record pk, e.g. from the database. open gives a
 * reader for one call of the index (NULL with *e set when it cannot), taken before the
 * index's lock is; fetch: 1 read, 0 no such record, -1 error; close ends the reader. */
typedef struct {
    void *(*open)(void *ctx, swkdd_error *e);
    int (*fetch)(void *reader, int64_t pk, swkdd_variant v, int bins, double *raw,
                 swkdd_error *e);
    void (*close)(void *ctx, void *reader);
    void *ctx;
} index_source;

/* An index holding the comparable vectors as doubles (2 KB a row for 64 bins). */
skull_index *skull_index_new(int bins, swkdd_error *e);
/* An index holding them rounded to float (half the memory), which reads the exact rows
 * from src only for the few rows whose float distance, widened by its proven rounding
 * bound, could reach an answer: every answer is bit for bit skull_index_new's
 * (index_compact.c derives the bound). src must outlive the index. */
skull_index *skull_index_new_compact(int bins, const index_source *src, swkdd_error *e);
void skull_index_free(skull_index *ix);
int skull_index_bins(const skull_index *ix);
size_t skull_index_count(skull_index *ix);
/* Room for n rows, so that loading a large database does not reallocate. */
int skull_index_reserve(skull_index *ix, size_t n, swkdd_error *e);

/* Adds or replaces a row from the raw descriptor vectors (bins each). vertices: how many
 * the spectral step used (the stats' `vertices`, 0 when unknown), kept so that results
 * can carry their record's warnings without a database read. */
int skull_index_put(skull_index *ix, int64_t pk, const char *id, const skull_meta *meta,
                    size_t vertices, const double *raw[SWKDD_VARIANT_COUNT], swkdd_error *e);

/* A put or a metadata change in two steps, so that a write committed to the store always
 * reaches the index: prepare before COMMIT does everything that allocates (the metadata
 * copy, room for one more row) and may fail, and then nothing need be committed; publish
 * after COMMIT cannot fail. Every prepared write is published or dropped exactly once. */
typedef struct {
    skull_meta meta;
    int holds_row; /* a reserved row, released by publish or drop */
} index_prepared;
/* bins: the length of the vectors to be published (checked against the index's). */
int skull_index_prepare(skull_index *ix, const char *id, const skull_meta *meta, int bins,
                        index_prepared *p, swkdd_error *e);
/* Like prepare, for skull_index_publish_meta: the copy only, no row. */
int skull_index_prepare_meta(const skull_meta *meta, index_prepared *p, swkdd_error *e);
void skull_index_publish(skull_index *ix, index_prepared *p, int64_t pk, const char *id,
                         size_t vertices, const double *raw[SWKDD_VARIANT_COUNT]);
void skull_index_publish_descriptor(skull_index *ix, index_prepared *p, int64_t pk,
                                    const char *id, const swkdd_descriptor *d);
/* 1 updated, 0 no such id (the copy is freed either way). */
int skull_index_publish_meta(skull_index *ix, index_prepared *p, const char *id);
void skull_index_drop(skull_index *ix, index_prepared *p);

/* Bulk loading: rows are prepared (z-scored, block sums) without the lock, by as many
 * threads as there are batches, and appended under the lock in one go. The ids must
 * not be in the index yet. */
typedef struct index_batch index_batch;
index_batch *index_batch_new(skull_index *ix, int capacity, swkdd_error *e);
int index_batch_add(index_batch *b, int64_t pk, const char *id, const skull_meta *meta,
                    size_t vertices, const double *raw[SWKDD_VARIANT_COUNT], swkdd_error *e);
/* The same from little-endian bytes (the store's scan). */
int index_batch_add_le(index_batch *b, int64_t pk, const char *id, const skull_meta *meta,
                       size_t vertices, const void *le[SWKDD_VARIANT_COUNT], swkdd_error *e);
/* Appends the prepared rows (and empties the batch). */
int index_batch_commit(index_batch *b, swkdd_error *e);
int index_batch_full(const index_batch *b);
void index_batch_free(index_batch *b);

/* 1 updated / removed, 0 no such id. */
int skull_index_set_meta(skull_index *ix, const char *id, const skull_meta *meta,
                         swkdd_error *e);
int skull_index_remove(skull_index *ix, const char *id);
/* Copies the row's comparable vector of variant v: 1 found, 0 no such id, -1 error (a
 * compact index could not read it from its source). */
int skull_index_vector(skull_index *ix, const char *id, swkdd_variant v, double *out,
                       swkdd_error *e);
/* The row's vertex count as given to put (0 unknown): 1 found, 0 no such id. */
int skull_index_vertices(skull_index *ix, const char *id, size_t *out);

/* What a result must match; NULL / NaN fields match everything. */
typedef struct {
    const char *sex, *tag, *label_prefix, *population, *case_number;
    double age_min, age_max;
    const char *exclude_id; /* e.g. the query record itself */
} index_filter;
void index_filter_init(index_filter *f);

typedef struct {
    char id[SKULL_ID_SIZE];
    double distance;   /* mean |a - b| over the comparable vectors */
    double similarity; /* exp(-distance) */
    skull_meta meta;   /* a copy; free with index_hits_free */
    size_t vertices;   /* as given to put, for the result's warnings */
} index_hit;

typedef struct {
    size_t rows;      /* rows in the index */
    size_t evaluated; /* rows whose full distance was computed (a compact index: in float) */
    size_t exact;     /* rows whose exact vector a compact index read (0 for the other) */
} index_search_stats;

/* The k nearest rows to the comparable query vector, best first, ties by id; only rows
 * with distance <= max_distance (INFINITY for all). hits has room for k. */
int skull_index_search(skull_index *ix, swkdd_variant v, const double *query, int k,
                       double max_distance, const index_filter *f, index_hit *hits,
                       int *count, index_search_stats *stats, swkdd_error *e);
void index_hits_free(index_hit *hits, int count);
/* One row as skull_index_search would give it (distance to the comparable query under v,
 * similarity, metadata, vertices) and its place in that search's order among the rows f
 * lets through: *rank = 1 + the rows nearer (ties by id). For the verification shortlist,
 * whose candidates from another ranking may lie below a search's k (store/shortlist.h).
 * Scores every row (a few ms for 100,000; about 35 ms for 10^6): 1 found and passing f,
 * 0 not, -1 error. rank NULL: the row alone, its one distance computed, no scan. */
int skull_index_hit(skull_index *ix, swkdd_variant v, const double *query, const char *id,
                    const index_filter *f, index_hit *hit, size_t *rank, swkdd_error *e);

/* The comparable form of a raw vector, exactly as swkdd_descriptor_comparable makes
 * it (SWKDD as is, the other variants z-scored), bit for bit. */
void index_comparable(swkdd_variant v, const double *raw, int bins, double *out);
/* The index z-scores with the core's one definition (swkdd.h). */
static inline void index_zscore(double *x, int n) { swkdd_zscore(x, n); }
/* Two vectors at once for the bulk load: swkdd_zscore's arithmetic, operation for
 * operation (so bit-identical; -std=c11 keeps GCC from contracting into FMAs), with the
 * two sums interleaved, which is what makes it faster. */
void index_zscore2(double *x, double *y, int n);

#endif
