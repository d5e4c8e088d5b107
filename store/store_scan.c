/*
 * store_scan.c — the start-up read of every record's vectors and filter metadata.
 *
 * The daemon's start-up time with a million records is this function, so it reads the
 * two tables in pk order side by side (two sequential b-tree walks, no per-row lookups)
 * inside one read transaction (a consistent snapshot), and hands out pointers into
 * SQLite's row buffers instead of copies (the consumer copies once, to where the
 * vectors finally live).
 */
#include "store.h"

#include <sqlite3.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

enum { SLOT_VECTOR = 23, /* to 26, one per variant */ SLOT_SCAN_VEC = 30, SLOT_SCAN_META = 31 };

/* Tags are "[]" for most records; only parse the others. *bad when tags were there but
 * could not be had: an index row without them would drop out of tag-filtered searches. */
static json_t *tags_of(sqlite3_stmt *st, int col, int *bad)
{
    const char *t = (const char *)sqlite3_column_text(st, col);
    json_t *tags = t && strcmp(t, "[]") ? json_loads(t, 0, NULL) : NULL;
    *bad = t && strcmp(t, "[]") && !tags;
    return tags;
}

static int emit(sqlite3_stmt *meta, sqlite3_stmt *vec, store_scan_fn fn, void *ctx,
                swkdd_error *e)
{
    int bins = sqlite3_column_int(vec, 1);
    const void *v[SWKDD_VARIANT_COUNT];
    for (int i = 0; i < SWKDD_VARIANT_COUNT; i++) {
        v[i] = sqlite3_column_blob(vec, 2 + i);
        if (bins < 1 || sqlite3_column_bytes(vec, 2 + i) != 8 * bins)
            return app_error_set(e, APP_ERR_STORAGE, "record pk %lld: vector length",
                                 (long long)sqlite3_column_int64(vec, 0));
    }
    skull_meta m;
    meta_init(&m);
    m.set = META_ALL;
    m.label = (char *)sqlite3_column_text(meta, 2);
    m.case_number = (char *)sqlite3_column_text(meta, 3);
    m.sex = (char *)sqlite3_column_text(meta, 4);
    m.has_age = sqlite3_column_type(meta, 5) != SQLITE_NULL;
    m.age = sqlite3_column_double(meta, 5);
    m.population = (char *)sqlite3_column_text(meta, 6);
    int bad;
    m.tags = tags_of(meta, 7, &bad);
    if (bad)
        return app_error_set(e, SWKDD_ERR_NOMEM, "record pk %lld: its tags could not be read "
                             "(out of memory, or a damaged row)",
                             (long long)sqlite3_column_int64(meta, 0));
    sqlite3_int64 vertices = sqlite3_column_int64(meta, 8); /* NULL reads as 0 */
    int rc = fn(ctx, sqlite3_column_int64(meta, 0), (const char *)sqlite3_column_text(meta, 1),
                &m, vertices > 0 ? (size_t)vertices : 0, v, bins, e);
    json_decref(m.tags);
    return rc ? -1 : 0;
}

int store_skull_vector(store_conn *c, int64_t pk, swkdd_variant v, int bins, double *raw,
                       swkdd_error *e)
{
    /* the columns in the variants' order (swkdd.h) */
    static const char *const sql[SWKDD_VARIANT_COUNT] = {
        "SELECT bins, swkdd FROM skull_vectors WHERE skull = ?",
        "SELECT bins, wkdd_cdf FROM skull_vectors WHERE skull = ?",
        "SELECT bins, wkdd_svd FROM skull_vectors WHERE skull = ?",
        "SELECT bins, spectrum FROM skull_vectors WHERE skull = ?"};
    if ((int)v < 0 || v >= SWKDD_VARIANT_COUNT)
        return app_error_set(e, SWKDD_ERR_USAGE, "vector: variant %d", (int)v);
    sqlite3_stmt *st = store_stmt(c, SLOT_VECTOR + (int)v, sql[v], e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    int rc = sqlite3_step(st), found = rc == SQLITE_ROW;
    if (found && (sqlite3_column_int(st, 0) != bins || sqlite3_column_bytes(st, 1) != 8 * bins))
        rc = app_error_set(e, APP_ERR_STORAGE, "record pk %lld: %s vector of %d bins, not %d",
                           (long long)pk, swkdd_variant_name(v), sqlite3_column_int(st, 0), bins);
    else if (found)
        doubles_from_le(sqlite3_column_blob(st, 1), (size_t)bins, raw);
    else if (rc != SQLITE_DONE)
        rc = store_sqlite_error(c, "vector", e);
    sqlite3_reset(st); /* ends the read: the next one sees what was committed since */
    return rc < 0 ? -1 : found;
}

int64_t store_skull_scan(store_conn *c, store_scan_fn fn, void *ctx, swkdd_error *e)
{
    return store_skull_scan_range(c, INT64_MIN, INT64_MAX, fn, ctx, e);
}

int64_t store_skull_scan_range(store_conn *c, int64_t lo, int64_t hi, store_scan_fn fn,
                               void *ctx, swkdd_error *e)
{
    sqlite3_stmt *meta = store_stmt(c, SLOT_SCAN_META,
                                    "SELECT pk, id, label, case_number, sex, age, population, "
                                    "tags, json_extract(mesh_stats, '$.vertices') FROM skulls "
                                    "WHERE pk >= ?1 AND pk < ?2 ORDER BY pk", e);
    if (!meta)
        return -1;
    sqlite3_stmt *vec = store_stmt(c, SLOT_SCAN_VEC,
                                   "SELECT skull, bins, swkdd, wkdd_cdf, wkdd_svd, spectrum FROM skull_vectors "
                                   "WHERE skull >= ?1 AND skull < ?2 ORDER BY skull", e);
    if (!vec || store_exec(c, "BEGIN", e) < 0)
        return -1;
    sqlite3_bind_int64(meta, 1, lo);
    sqlite3_bind_int64(meta, 2, hi);
    sqlite3_bind_int64(vec, 1, lo);
    sqlite3_bind_int64(vec, 2, hi);
    int64_t rows = 0;
    int rm = sqlite3_step(meta), rv = sqlite3_step(vec);
    while (rm == SQLITE_ROW && rv == SQLITE_ROW) {
        int64_t pm = sqlite3_column_int64(meta, 0), pv = sqlite3_column_int64(vec, 0);
        if (pm != pv) { /* cannot happen with the foreign keys and transactions; skip */
            if (pm < pv)
                rm = sqlite3_step(meta);
            else
                rv = sqlite3_step(vec);
            continue;
        }
        if (emit(meta, vec, fn, ctx, e) < 0) {
            rows = -1;
            break;
        }
        rows++;
        rm = sqlite3_step(meta);
        rv = sqlite3_step(vec);
    }
    if (rows >= 0 && ((rm != SQLITE_ROW && rm != SQLITE_DONE) ||
                      (rv != SQLITE_ROW && rv != SQLITE_DONE)))
        rows = store_sqlite_error(c, "scan", e);
    sqlite3_reset(meta);
    sqlite3_reset(vec);
    store_exec(c, "COMMIT", NULL);
    return rows;
}
