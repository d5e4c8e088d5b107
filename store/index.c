/*
 * index.c — rows of the search index: adding, replacing, removing, metadata (index.h).
 *
 * Rows are dense: removing a row moves the last row into its place, so the scan never
 * meets holes and the matrices stay contiguous. The id hash maps ids to rows; it uses
 * linear probing with backward-shift deletion (no tombstones to accumulate).
 */
#include "index_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

/* Not under clang's sanitizers or libFuzzer: their runtime starts after the ifunc
 * resolvers of target_clones run (and clang 14 then fails to link the clones). */
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) ||                    \
    __has_feature(thread_sanitizer)
#define INDEX_NO_CLONES
#endif
#endif
#if defined(__x86_64__) && !defined(INDEX_NO_CLONES)
#define INDEX_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define INDEX_CLONES
#endif

static uint64_t hash_id(const char *s)
{
    uint64_t h = 1469598103934665603ULL; /* FNV-1a */
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ULL;
    return h;
}

/* A slot is 0 (empty) or (low 32 bits of the id's hash) << 32 | (row + 1): the stored
 * hash bits give the home slot (the table never exceeds 2^32 slots) and rule out most
 * string comparisons without touching the id. */
static uint64_t slot_make(size_t row, uint64_t h) { return (h & 0xffffffffu) << 32 | (row + 1); }
static size_t slot_row(uint64_t s) { return (size_t)(uint32_t)s - 1; }
static size_t slot_home(uint64_t s, size_t mask) { return (size_t)(s >> 32) & mask; }

/* The slot holding id, or the empty slot where it would go. */
static size_t find_slot(const skull_index *ix, const char *id)
{
    uint64_t h = hash_id(id);
    size_t mask = ix->nslots - 1, i = (size_t)h & mask;
    uint32_t fp = (uint32_t)h;
    while (ix->slots[i] && ((uint32_t)(ix->slots[i] >> 32) != fp ||
                            strcmp(ix->ids[slot_row(ix->slots[i])], id)))
        i = (i + 1) & mask;
    return i;
}

/* Places an entry known to be absent. */
static void slot_put_new(uint64_t *slots, size_t mask, uint64_t s)
{
    size_t i = slot_home(s, mask);
    while (slots[i])
        i = (i + 1) & mask;
    slots[i] = s;
}

static int rehash(skull_index *ix, size_t nslots, swkdd_error *e)
{
    uint64_t *old = ix->slots, *fresh = calloc(nslots, sizeof *fresh);
    if (!fresh)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (index hash)");
    for (size_t i = 0; old && i < ix->nslots; i++)
        if (old[i])
            slot_put_new(fresh, nslots - 1, old[i]);
    ix->slots = fresh;
    ix->nslots = nslots;
    free(old);
    return 0;
}

static void slot_delete(skull_index *ix, size_t i)
{
    size_t mask = ix->nslots - 1;
    ix->slots[i] = 0;
    for (size_t j = (i + 1) & mask; ix->slots[j]; j = (j + 1) & mask) {
        size_t home = slot_home(ix->slots[j], mask);
        /* move j back to i if its home is not in (i, j] (cyclically) */
        if ((j > i && (home <= i || home > j)) || (j < i && (home <= i && home > j))) {
            ix->slots[i] = ix->slots[j];
            ix->slots[j] = 0;
            i = j;
        }
    }
}

skull_index *skull_index_new_compact(int bins, const index_source *src, swkdd_error *e)
{
    skull_index *ix = skull_index_new(bins, e);
    if (ix)
        ix->src = *src;
    return ix;
}

skull_index *skull_index_new(int bins, swkdd_error *e)
{
    if (bins < 1 || bins > INDEX_MAX_BINS) {
        app_error_set(e, SWKDD_ERR_USAGE, "index: %d bins (1 to %d)", bins, INDEX_MAX_BINS);
        return NULL;
    }
    skull_index *ix = calloc(1, sizeof *ix);
    if (!ix) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (index)");
        return NULL;
    }
    pthread_rwlockattr_t attr;
    pthread_rwlockattr_init(&attr);
    pthread_rwlockattr_setkind_np(&attr, PTHREAD_RWLOCK_PREFER_WRITER_NONRECURSIVE_NP);
    pthread_rwlock_init(&ix->lock, &attr);
    pthread_rwlockattr_destroy(&attr);
    ix->bins = bins;
    ix->blocks = (bins + INDEX_BLOCK - 1) / INDEX_BLOCK;
    if (rehash(ix, 1024, e) < 0) {
        skull_index_free(ix);
        return NULL;
    }
    return ix;
}

void skull_index_free(skull_index *ix)
{
    if (!ix)
        return;
    for (size_t r = 0; r < ix->rows; r++)
        meta_free(&ix->meta[r]);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        free(ix->vec[v]);
        free(ix->vecf[v]);
        free(ix->blk[v]);
    }
    free(ix->pk);
    free(ix->ids);
    free(ix->meta);
    free(ix->vertices);
    free(ix->slots);
    pthread_rwlock_destroy(&ix->lock);
    free(ix);
}

int skull_index_bins(const skull_index *ix) { return ix->bins; }

size_t skull_index_count(skull_index *ix)
{
    pthread_rwlock_rdlock(&ix->lock);
    size_t n = ix->rows;
    pthread_rwlock_unlock(&ix->lock);
    return n;
}

int index_grow(skull_index *ix, size_t cap, swkdd_error *e)
{
    if (cap <= ix->cap)
        return 0;
    cap = (cap + INDEX_TILE - 1) / INDEX_TILE * INDEX_TILE; /* whole tiles */
    if (cap > UINT32_MAX - 1)
        return app_error_set(e, SWKDD_ERR_LIMIT, "index: more than 2^32 rows");
#define REGROW(ptr, width)                                                              \
    do {                                                                                \
        void *p = realloc(ptr, cap * (width) * sizeof *(ptr));                          \
        if (!p)                                                                         \
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (index, %zu rows)", cap); \
        ptr = p;                                                                        \
    } while (0)
    REGROW(ix->pk, 1);
    REGROW(ix->ids, 1);
    REGROW(ix->meta, 1);
    REGROW(ix->vertices, 1);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        if (index_is_compact(ix))
            REGROW(ix->vecf[v], (size_t)ix->bins);
        else
            REGROW(ix->vec[v], (size_t)ix->bins);
        REGROW(ix->blk[v], (size_t)ix->blocks); /* defined tile by tile: index_tile_start */
    }
#undef REGROW
    ix->cap = cap;
    size_t want = 1024;
    while (want < 2 * cap)
        want *= 2;
    return want > ix->nslots ? rehash(ix, want, e) : 0;
}

void index_tile_start(skull_index *ix, size_t r)
{
    if (r % INDEX_TILE)
        return;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        memset(ix->blk[v] + r * (size_t)ix->blocks, 0,
               INDEX_TILE * (size_t)ix->blocks * sizeof(float));
}

int index_room_for(skull_index *ix, size_t rows, swkdd_error *e)
{
    return rows > ix->cap ? index_grow(ix, rows > 2 * ix->cap ? rows : 2 * ix->cap, e) : 0;
}

int skull_index_reserve(skull_index *ix, size_t n, swkdd_error *e)
{
    pthread_rwlock_wrlock(&ix->lock);
    int rc = index_grow(ix, n, e);
    pthread_rwlock_unlock(&ix->lock);
    return rc;
}

void index_hash_insert(skull_index *ix, size_t r)
{
    slot_put_new(ix->slots, ix->nslots - 1, slot_make(r, hash_id(ix->ids[r])));
}

/* Two vectors at once: the same operations in the same order for each, interleaved so
 * that the two sequential sums overlap in the pipeline (a sum is latency-bound). */
INDEX_CLONES
void index_zscore2(double *x, double *y, int n)
{
    if (n <= 0)
        return;
    double mx = 0.0, my = 0.0;
    for (int i = 0; i < n; i++) {
        mx += x[i];
        my += y[i];
    }
    mx /= n;
    my /= n;
    double vx = 0.0, vy = 0.0;
    for (int i = 0; i < n; i++) {
        vx += (x[i] - mx) * (x[i] - mx);
        vy += (y[i] - my) * (y[i] - my);
    }
    double sx = sqrt(vx / n), sy = sqrt(vy / n);
    for (int i = 0; i < n; i++) {
        x[i] = sx > 0.0 ? (x[i] - mx) / sx : 0.0;
        y[i] = sy > 0.0 ? (y[i] - my) / sy : 0.0;
    }
}

void index_comparable(swkdd_variant v, const double *raw, int bins, double *out)
{
    memcpy(out, raw, (size_t)bins * sizeof *out);
    if (!swkdd_variant_is_comparable(v)) /* as swkdd_descriptor_comparable */
        swkdd_zscore(out, bins);
}

static void fill_row(skull_index *ix, size_t r, const double *raw[SWKDD_VARIANT_COUNT])
{
    double x[INDEX_MAX_BINS];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        double total = 0.0;
        index_comparable((swkdd_variant)v, raw[v], ix->bins, x);
        index_store_row(ix, r, v, x);
        for (int k = 0; k < ix->blocks; k++) {
            double s = 0.0;
            for (int j = k * INDEX_BLOCK; j < ix->bins && j < (k + 1) * INDEX_BLOCK; j++)
                s += x[j];
            ix->blk[v][index_blk_at(r, ix->blocks, k)] = (float)s;
            total += fabs(s);
        }
        if (total > ix->blk_abs_max[v] || isnan(total))
            ix->blk_abs_max[v] = isnan(total) ? INFINITY : total;
    }
}

uint32_t index_vertex_count(size_t vertices)
{
    return vertices > UINT32_MAX ? UINT32_MAX : (uint32_t)vertices;
}

int skull_index_prepare(skull_index *ix, const char *id, const skull_meta *meta, int bins,
                        index_prepared *p, swkdd_error *e)
{
    p->holds_row = 0;
    meta_init(&p->meta);
    if (strlen(id) >= SKULL_ID_SIZE)
        return app_error_set(e, SWKDD_ERR_USAGE, "index: id too long");
    if (bins != ix->bins)
        return app_error_set(e, SWKDD_ERR_MISMATCH, "descriptor has %d bins, the index %d",
                             bins, ix->bins);
    if (meta_copy(&p->meta, meta, e) < 0)
        return -1;
    pthread_rwlock_wrlock(&ix->lock);
    int rc = index_room_for(ix, ix->rows + ix->reserved + 1, e);
    if (rc == 0) {
        ix->reserved++;
        p->holds_row = 1;
    }
    pthread_rwlock_unlock(&ix->lock);
    if (rc < 0)
        meta_free(&p->meta);
    return rc;
}

int skull_index_prepare_meta(const skull_meta *meta, index_prepared *p, swkdd_error *e)
{
    p->holds_row = 0;
    return meta_copy(&p->meta, meta, e);
}

/* With the write lock held. */
static void release_row(skull_index *ix, index_prepared *p)
{
    if (p->holds_row)
        ix->reserved--;
    p->holds_row = 0;
}

void skull_index_publish(skull_index *ix, index_prepared *p, int64_t pk, const char *id,
                         size_t vertices, const double *raw[SWKDD_VARIANT_COUNT])
{
    pthread_rwlock_wrlock(&ix->lock);
    release_row(ix, p); /* before taking a row: the reserved one is this write's */
    size_t slot = find_slot(ix, id), r;
    if (ix->slots[slot]) {
        r = slot_row(ix->slots[slot]);
        meta_free(&ix->meta[r]);
    } else { /* rows < cap and the hash has room: index_grow keeps nslots >= 2 cap */
        r = ix->rows++;
        index_tile_start(ix, r);
        snprintf(ix->ids[r], SKULL_ID_SIZE, "%s", id);
        ix->slots[slot] = slot_make(r, hash_id(id));
    }
    ix->pk[r] = pk;
    ix->meta[r] = p->meta; /* moved */
    meta_init(&p->meta);
    ix->vertices[r] = index_vertex_count(vertices);
    fill_row(ix, r, raw);
    pthread_rwlock_unlock(&ix->lock);
}

void skull_index_publish_descriptor(skull_index *ix, index_prepared *p, int64_t pk,
                                    const char *id, const swkdd_descriptor *d)
{
    const double *raw[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        raw[v] = swkdd_descriptor_vector(d, (swkdd_variant)v);
    skull_index_publish(ix, p, pk, id, swkdd_descriptor_stats(d)->vertices, raw);
}

int skull_index_publish_meta(skull_index *ix, index_prepared *p, const char *id)
{
    pthread_rwlock_wrlock(&ix->lock);
    release_row(ix, p);
    size_t slot = find_slot(ix, id);
    int found = ix->slots[slot] != 0;
    if (found) {
        size_t r = slot_row(ix->slots[slot]);
        meta_free(&ix->meta[r]);
        ix->meta[r] = p->meta; /* moved */
        meta_init(&p->meta);
    }
    pthread_rwlock_unlock(&ix->lock);
    meta_free(&p->meta);
    return found;
}

void skull_index_drop(skull_index *ix, index_prepared *p)
{
    if (p->holds_row) {
        pthread_rwlock_wrlock(&ix->lock);
        release_row(ix, p);
        pthread_rwlock_unlock(&ix->lock);
    }
    meta_free(&p->meta);
}

int skull_index_put(skull_index *ix, int64_t pk, const char *id, const skull_meta *meta,
                    size_t vertices, const double *raw[SWKDD_VARIANT_COUNT], swkdd_error *e)
{
    index_prepared p;
    if (skull_index_prepare(ix, id, meta, ix->bins, &p, e) < 0)
        return -1;
    skull_index_publish(ix, &p, pk, id, vertices, raw);
    return 0;
}

int skull_index_set_meta(skull_index *ix, const char *id, const skull_meta *meta,
                         swkdd_error *e)
{
    index_prepared p;
    if (skull_index_prepare_meta(meta, &p, e) < 0)
        return -1;
    return skull_index_publish_meta(ix, &p, id);
}

int skull_index_remove(skull_index *ix, const char *id)
{
    pthread_rwlock_wrlock(&ix->lock);
    size_t slot = find_slot(ix, id);
    if (!ix->slots[slot]) {
        pthread_rwlock_unlock(&ix->lock);
        return 0;
    }
    size_t r = slot_row(ix->slots[slot]), last = ix->rows - 1;
    slot_delete(ix, slot);
    meta_free(&ix->meta[r]);
    if (r != last) { /* move the last row into the hole */
        ix->pk[r] = ix->pk[last];
        memcpy(ix->ids[r], ix->ids[last], SKULL_ID_SIZE);
        ix->meta[r] = ix->meta[last];
        ix->vertices[r] = ix->vertices[last];
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
            if (index_is_compact(ix))
                memcpy(ix->vecf[v] + r * (size_t)ix->bins, ix->vecf[v] + last * (size_t)ix->bins,
                       (size_t)ix->bins * sizeof(float));
            else
                memcpy(ix->vec[v] + r * (size_t)ix->bins, ix->vec[v] + last * (size_t)ix->bins,
                       (size_t)ix->bins * sizeof(double));
            for (int k = 0; k < ix->blocks; k++)
                ix->blk[v][index_blk_at(r, ix->blocks, k)] =
                    ix->blk[v][index_blk_at(last, ix->blocks, k)];
        }
        ix->slots[find_slot(ix, ix->ids[r])] = slot_make(r, hash_id(ix->ids[r]));
    }
    ix->rows--;
    pthread_rwlock_unlock(&ix->lock);
    return 1;
}

int index_find_row(const skull_index *ix, const char *id, size_t *row)
{
    size_t slot = find_slot(ix, id);
    if (!ix->slots[slot])
        return 0;
    *row = slot_row(ix->slots[slot]);
    return 1;
}

/* skull_index_vector of a compact index: the exact row from the source, waiting for a
 * record that changes meanwhile to reach the index (index_compact.c). */
static int compact_vector(skull_index *ix, const char *id, swkdd_variant v, double *out,
                          swkdd_error *e)
{
    void *reader = index_reader_open(ix, e);
    if (!reader)
        return -1;
    int rc;
    for (int attempt = 0;; attempt++) {
        size_t row;
        pthread_rwlock_rdlock(&ix->lock);
        int found = index_find_row(ix, id, &row);
        rc = found ? index_exact_row(ix, reader, (int)v, row, out, e) : 0;
        pthread_rwlock_unlock(&ix->lock);
        if (!found || rc != 0)
            break;
        if (index_retry_wait(attempt, e) < 0) {
            rc = -1;
            break;
        }
    }
    index_reader_close(ix, reader);
    return rc;
}

static int compact_vector(skull_index *ix, const char *id, swkdd_variant v, double *out,
                          swkdd_error *e);

int skull_index_vector(skull_index *ix, const char *id, swkdd_variant v, double *out,
                       swkdd_error *e)
{
    if (index_is_compact(ix))
        return compact_vector(ix, id, v, out, e);
    pthread_rwlock_rdlock(&ix->lock);
    size_t slot = find_slot(ix, id);
    int found = ix->slots[slot] != 0;
    if (found)
        memcpy(out, ix->vec[v] + slot_row(ix->slots[slot]) * (size_t)ix->bins,
               (size_t)ix->bins * sizeof *out);
    pthread_rwlock_unlock(&ix->lock);
    return found;
}

int skull_index_vertices(skull_index *ix, const char *id, size_t *out)
{
    pthread_rwlock_rdlock(&ix->lock);
    size_t slot = find_slot(ix, id);
    int found = ix->slots[slot] != 0;
    if (found)
        *out = ix->vertices[slot_row(ix->slots[slot])];
    pthread_rwlock_unlock(&ix->lock);
    return found;
}

void index_filter_init(index_filter *f)
{
    memset(f, 0, sizeof *f);
    f->age_min = NAN;
    f->age_max = NAN;
}
