/*
 * store_skulls.c — skull rows: insert, fetch, list, patch, delete, and the index scan.
 *
 * A record is three rows (skulls, skull_vectors, skull_meshes) written by one call inside
 * the caller's transaction, so a crash leaves either all of them or none. Vectors are
 * stored as little-endian doubles; the start-up scan reads the narrow vectors table and
 * the metadata columns side by side in pk order, which is two sequential b-tree walks.
 */
#include "store.h"

#include <sqlite3.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "json_build.h"

enum {
    SLOT_INSERT = 8, SLOT_INSERT_VEC, SLOT_INSERT_MESH, SLOT_BY_SHA, SLOT_BY_DSHA, SLOT_GET,
    SLOT_GET_VEC, SLOT_MESH, SLOT_LIST, SLOT_COUNT, SLOT_UPDATE, SLOT_DELETE, SLOT_MAX_PK,
    SLOT_INSERT_SPECTRUM
};
enum { SLOT_GET_WARNINGS = 27 }; /* 22-26 are audit.c's and store_scan.c's */

#define RECORD_COLUMNS                                                                  \
    "pk, id, label, case_number, sex, age, population, notes, tags, created_at, "       \
    "updated_at, source, mesh_sha256, mesh_name, mesh_format, mesh_size, has_original, " \
    "mesh_stats, params, descriptor_version, descriptor_sha256, timings, descriptor_origin"

#define FILTER_SQL                                                                      \
    " (?2 IS NULL OR sex = ?2) AND (?4 IS NULL OR substr(label, 1, length(?4)) = ?4)"   \
    " AND (?5 IS NULL OR population = ?5) AND (?6 IS NULL OR case_number = ?6)"         \
    " AND (?3 IS NULL OR EXISTS (SELECT 1 FROM json_each(skulls.tags) WHERE value = ?3))"

static void bind_text_or_null(sqlite3_stmt *st, int i, const char *s)
{
    if (s)
        sqlite3_bind_text(st, i, s, -1, SQLITE_STATIC);
    else
        sqlite3_bind_null(st, i);
}

/* 0, or -1 when j could not be written out (out of memory): never a silent NULL. */
static int bind_json(sqlite3_stmt *st, int i, const json_t *j, char **keep)
{
    *keep = j ? jb_dumps(j, JSON_COMPACT) : NULL;
    bind_text_or_null(st, i, *keep);
    return j && !*keep ? -1 : 0;
}

static int insert_vectors(store_conn *c, int64_t pk, const swkdd_descriptor *d, swkdd_error *e)
{
    int bins, k;
    unsigned char *buf = descriptor_blobs(d, &bins, &k);
    if (!buf)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    sqlite3_stmt *st = store_stmt(c, SLOT_INSERT_VEC,
                                  "INSERT INTO skull_vectors (skull, bins, swkdd, wkdd_cdf, "
                                  "wkdd_svd, spectrum) VALUES (?, ?, ?, ?, ?, ?)", e);
    int rc = -1;
    if (st) {
        sqlite3_bind_int64(st, 1, pk);
        sqlite3_bind_int(st, 2, bins);
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            sqlite3_bind_blob(st, 3 + v, buf + 8 * (size_t)bins * (size_t)v, 8 * bins,
                              SQLITE_STATIC);
        rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "insert vectors", e);
        sqlite3_reset(st);
    }
    st = rc == 0 ? store_stmt(c, SLOT_INSERT_SPECTRUM,
                              "INSERT INTO skull_spectra (skull, eigenvalues) VALUES (?, ?)", e)
                 : NULL;
    if (st) {
        sqlite3_bind_int64(st, 1, pk);
        sqlite3_bind_blob(st, 2, buf + 8 * SWKDD_VARIANT_COUNT * (size_t)bins, 8 * k,
                          SQLITE_STATIC);
        rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "insert eigenvalues", e);
        sqlite3_reset(st);
    } else {
        rc = -1;
    }
    free(buf);
    return rc;
}

static int insert_mesh(store_conn *c, int64_t pk, const void *bytes, size_t size,
                       swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_INSERT_MESH,
                                  "INSERT INTO skull_meshes (skull, bytes) VALUES (?, ?)", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    sqlite3_bind_blob64(st, 2, size ? bytes : "", size, SQLITE_STATIC);
    int rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "insert mesh", e);
    sqlite3_reset(st);
    return rc;
}

/* The editable metadata, bound to ?2 ... ?8 in the one order the insert and the patch share
 * (label, case_number, sex, age, population, notes, tags); age stays NULL when not given. */
static void bind_meta(sqlite3_stmt *st, const skull_meta *m, const char *tags)
{
    bind_text_or_null(st, 2, m->label);
    bind_text_or_null(st, 3, m->case_number);
    bind_text_or_null(st, 4, m->sex);
    if (m->has_age)
        sqlite3_bind_double(st, 5, m->age);
    bind_text_or_null(st, 6, m->population);
    bind_text_or_null(st, 7, m->notes);
    bind_text_or_null(st, 8, tags);
}

int store_skull_insert(store_conn *c, const skull_new *r, int64_t *pk_out,
                       char existing[SKULL_ID_SIZE], swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(
        c, SLOT_INSERT,
        "INSERT INTO skulls (id, label, case_number, sex, age, population, notes, tags, "
        "created_at, updated_at, source, mesh_sha256, mesh_name, mesh_format, mesh_size, "
        "has_original, mesh_stats, params, descriptor_version, descriptor_sha256, timings, "
        "descriptor_origin) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, "
        "?17, ?18, ?19, ?20, ?21)", e);
    if (!st)
        return -1;
    const skull_meta *m = &r->meta;
    const swkdd_descriptor *d = r->descriptor;
    char *tags = meta_tags_text(m), *stats, *params_text, *timings, dsha[65];
    json_t *params = params_to_json(swkdd_descriptor_params(d), swkdd_descriptor_version(d));
    descriptor_sha256(d, dsha);
    int has_original = r->mesh_bytes != NULL;
    sqlite3_bind_text(st, 1, r->id, -1, SQLITE_STATIC);
    bind_meta(st, m, tags);
    sqlite3_bind_text(st, 9, r->created_at, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 10, r->source, -1, SQLITE_STATIC);
    bind_text_or_null(st, 11, r->mesh_sha256[0] ? r->mesh_sha256 : NULL);
    bind_text_or_null(st, 12, r->mesh_name);
    bind_text_or_null(st, 13, r->mesh_format);
    if (r->mesh_sha256[0])
        sqlite3_bind_int64(st, 14, (sqlite3_int64)r->mesh_size);
    sqlite3_bind_int(st, 15, has_original);
    int lost = !tags || !params || !r->stats; /* stats are NULL only when they could not be made */
    lost |= bind_json(st, 16, r->stats, &stats) < 0;
    lost |= bind_json(st, 17, params, &params_text) < 0;
    sqlite3_bind_int(st, 18, swkdd_descriptor_version(d));
    sqlite3_bind_text(st, 19, dsha, -1, SQLITE_STATIC);
    lost |= bind_json(st, 20, r->timings, &timings) < 0;
    sqlite3_bind_text(st, 21, r->descriptor_origin ? r->descriptor_origin : "computed", -1,
                      SQLITE_STATIC);
    /* a field that could not be written out fails the insert rather than going in empty */
    int rc = lost ? SQLITE_ABORT : sqlite3_step(st);
    int ext = sqlite3_extended_errcode(sqlite3_db_handle(st));
    int result = 0;
    if (lost) {
        result = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (writing record %s)", r->id);
    } else if (rc != SQLITE_DONE) {
        if (ext == SQLITE_CONSTRAINT_UNIQUE && r->mesh_sha256[0] &&
            store_skull_by_mesh_sha(c, r->mesh_sha256, existing, e) == 1)
            result = app_error_set(e, APP_ERR_CONFLICT, "this mesh is already enrolled as %s",
                                   existing);
        else
            result = store_sqlite_error(c, "insert skull", e);
    }
    sqlite3_reset(st);
    free(tags);
    free(stats);
    free(params_text);
    free(timings);
    json_decref(params);
    if (result < 0)
        return -1;
    int64_t pk = sqlite3_last_insert_rowid(sqlite3_db_handle(st));
    if (insert_vectors(c, pk, d, e) < 0)
        return -1;
    if (has_original && insert_mesh(c, pk, r->mesh_bytes, r->mesh_size, e) < 0)
        return -1;
    if (pk_out)
        *pk_out = pk;
    return 0;
}

static int id_by(store_conn *c, int slot, const char *sql, const char *sha,
                 char id[SKULL_ID_SIZE], swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, slot, sql, e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, sha, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        snprintf(id, SKULL_ID_SIZE, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_reset(st);
    if (rc == SQLITE_ROW)
        return 1;
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "lookup", e);
}

int store_skull_by_mesh_sha(store_conn *c, const char *sha, char id[SKULL_ID_SIZE],
                            swkdd_error *e)
{
    return id_by(c, SLOT_BY_SHA, "SELECT id FROM skulls WHERE mesh_sha256 = ?", sha, id, e);
}

int store_skull_by_descriptor_sha(store_conn *c, const char *sha, char id[SKULL_ID_SIZE],
                                  swkdd_error *e)
{
    return id_by(c, SLOT_BY_DSHA,
                 "SELECT id FROM skulls WHERE descriptor_sha256 = ? ORDER BY pk LIMIT 1", sha,
                 id, e);
}

/* One row of RECORD_COLUMNS into a record; -1 (and r freed) when a field could not be
 * read. */
static int read_record(sqlite3_stmt *st, skull_record *r, swkdd_error *e)
{
    int bad = 0;
    memset(r, 0, sizeof *r);
    r->pk = sqlite3_column_int64(st, 0);
    snprintf(r->id, sizeof r->id, "%s", (const char *)sqlite3_column_text(st, 1));
    skull_meta *m = &r->meta;
    m->set = META_ALL;
    m->label = store_column_dup(st, 2, &bad);
    m->case_number = store_column_dup(st, 3, &bad);
    m->sex = store_column_dup(st, 4, &bad);
    m->has_age = sqlite3_column_type(st, 5) != SQLITE_NULL;
    m->age = sqlite3_column_double(st, 5);
    m->population = store_column_dup(st, 6, &bad);
    m->notes = store_column_dup(st, 7, &bad);
    m->tags = store_column_json(st, 8, &bad);
    snprintf(r->created_at, sizeof r->created_at, "%s", (const char *)sqlite3_column_text(st, 9));
    snprintf(r->updated_at, sizeof r->updated_at, "%s", (const char *)sqlite3_column_text(st, 10));
    r->source = store_column_dup(st, 11, &bad);
    r->mesh_sha256 = store_column_dup(st, 12, &bad);
    r->mesh_name = store_column_dup(st, 13, &bad);
    r->mesh_format = store_column_dup(st, 14, &bad);
    r->mesh_size = sqlite3_column_int64(st, 15);
    r->has_original = sqlite3_column_int(st, 16);
    r->stats = store_column_json(st, 17, &bad);
    r->params = store_column_json(st, 18, &bad);
    r->version = sqlite3_column_int(st, 19);
    snprintf(r->descriptor_sha256, sizeof r->descriptor_sha256, "%s",
             (const char *)sqlite3_column_text(st, 20));
    r->timings = store_column_json(st, 21, &bad);
    r->descriptor_origin = store_column_dup(st, 22, &bad);
    if (!bad)
        return 0;
    app_error_set(e, SWKDD_ERR_NOMEM, "record %s could not be read whole (out of memory, or a "
                                      "damaged row)", r->id);
    record_free(r);
    return -1;
}

static int load_descriptor(store_conn *c, skull_record *r, swkdd_error *e)
{
    swkdd_params p;
    int version;
    if (params_from_json_obj(r->params, &p, &version, e) < 0)
        return -1;
    sqlite3_stmt *st = store_stmt(c, SLOT_GET_VEC,
                                  "SELECT v.bins, v.swkdd, v.wkdd_cdf, v.wkdd_svd, s.eigenvalues, "
                                  "v.spectrum "
                                  "FROM skull_vectors v JOIN skull_spectra s ON s.skull = v.skull "
                                  "WHERE v.skull = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, r->pk);
    if (sqlite3_step(st) != SQLITE_ROW) {
        sqlite3_reset(st);
        return app_error_set(e, APP_ERR_STORAGE, "record %s has no descriptor row", r->id);
    }
    int bins = sqlite3_column_int(st, 0);
    int k = sqlite3_column_bytes(st, 4) / 8;
    double *x = malloc(((size_t)bins * 4 + (size_t)k + 1) * sizeof *x);
    if (!x) {
        sqlite3_reset(st);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    }
    for (int v = 0; v < 3; v++)
        doubles_from_le(sqlite3_column_blob(st, 1 + v), (size_t)bins, x + (size_t)v * bins);
    doubles_from_le(sqlite3_column_blob(st, 4), (size_t)k, x + 3 * (size_t)bins);
    /* The stored spectrum: a part with the mixed mass (from_parts checks it); with the
     * lumped mass it is recomputed from the eigenvalues and checked against this. */
    double *spectrum = NULL;
    if (sqlite3_column_bytes(st, 5) == 8 * bins) {
        spectrum = x + 3 * (size_t)bins + (size_t)k;
        doubles_from_le(sqlite3_column_blob(st, 5), (size_t)bins, spectrum);
    }
    sqlite3_reset(st);
    r->descriptor = swkdd_descriptor_from_parts(&p, version, x + 3 * (size_t)bins, k, x,
                                                x + bins, x + 2 * (size_t)bins, spectrum, bins,
                                                NULL, e);
    free(x);
    return r->descriptor ? 0 : -1;
}

int store_skull_warnings(store_conn *c, const char *id, json_t **out, swkdd_error *e)
{
    *out = NULL;
    sqlite3_stmt *st = store_stmt(c, SLOT_GET_WARNINGS,
                                  "SELECT mesh_stats, params FROM skulls WHERE id = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), bad = 0;
    json_t *stats = rc == SQLITE_ROW ? store_column_json(st, 0, &bad) : NULL;
    json_t *params = rc == SQLITE_ROW ? store_column_json(st, 1, &bad) : NULL;
    sqlite3_reset(st);
    if (rc == SQLITE_DONE)
        return 0;
    if (rc == SQLITE_ROW && !bad)
        *out = warnings_of_row(stats, params);
    json_decref(stats);
    json_decref(params);
    if (rc != SQLITE_ROW)
        return store_sqlite_error(c, "get skull warnings", e);
    if (!*out)
        return app_error_set(e, SWKDD_ERR_NOMEM, "record %s: its warnings could not be read "
                             "(out of memory, or a damaged row)", id);
    return 1;
}

int store_skull_get(store_conn *c, const char *id, unsigned flags, skull_record *out,
                    swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_GET,
                                  "SELECT " RECORD_COLUMNS " FROM skulls WHERE id = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), read = rc == SQLITE_ROW ? read_record(st, out, e) : 0;
    sqlite3_reset(st);
    if (rc == SQLITE_DONE)
        return 0;
    if (rc != SQLITE_ROW)
        return store_sqlite_error(c, "get skull", e);
    if (read < 0)
        return -1;
    if ((flags & STORE_WITH_DESCRIPTOR) && load_descriptor(c, out, e) < 0) {
        record_free(out);
        return -1;
    }
    return 1;
}

int store_skull_mesh(store_conn *c, const char *id, void **bytes, size_t *size, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_MESH,
                                  "SELECT s.pk, m.bytes FROM skulls s LEFT JOIN skull_meshes m "
                                  "ON m.skull = s.pk WHERE s.id = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), result = 0;
    *bytes = NULL;
    *size = 0;
    if (rc == SQLITE_ROW) {
        result = 1;
        if (sqlite3_column_type(st, 1) != SQLITE_NULL) {
            *size = (size_t)sqlite3_column_bytes(st, 1);
            if (!(*bytes = malloc(*size ? *size : 1)))
                result = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
            else if (*size)
                memcpy(*bytes, sqlite3_column_blob(st, 1), *size);
        }
    } else if (rc != SQLITE_DONE) {
        result = store_sqlite_error(c, "get mesh", e);
    }
    sqlite3_reset(st);
    return result;
}

static void bind_filter(sqlite3_stmt *st, const skull_filter *f)
{
    bind_text_or_null(st, 2, f ? f->sex : NULL);
    bind_text_or_null(st, 3, f ? f->tag : NULL);
    bind_text_or_null(st, 4, f ? f->label_prefix : NULL);
    bind_text_or_null(st, 5, f ? f->population : NULL);
    bind_text_or_null(st, 6, f ? f->case_number : NULL);
}

int store_skull_list(store_conn *c, const skull_filter *f, int64_t after, int limit,
                     skull_record **out, int *count, int64_t *next, swkdd_error *e)
{
    *out = NULL;
    *count = 0;
    *next = 0;
    sqlite3_stmt *st = store_stmt(c, SLOT_LIST,
                                  "SELECT " RECORD_COLUMNS " FROM skulls WHERE pk > ?1 AND"
                                  FILTER_SQL " ORDER BY pk LIMIT ?7", e);
    if (!st)
        return -1;
    skull_record *rows = calloc((size_t)limit + 1, sizeof *rows);
    if (!rows)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    sqlite3_bind_int64(st, 1, after);
    bind_filter(st, f);
    sqlite3_bind_int(st, 7, limit + 1); /* one more tells whether there is a next page */
    int n = 0, rc, read = 0;
    while (read == 0 && (rc = sqlite3_step(st)) == SQLITE_ROW && n <= limit)
        if ((read = read_record(st, &rows[n], e)) == 0)
            n++;
    sqlite3_reset(st);
    if (read < 0 || (rc != SQLITE_ROW && rc != SQLITE_DONE)) {
        for (int i = 0; i < n; i++)
            record_free(&rows[i]);
        free(rows);
        return read < 0 ? -1 : store_sqlite_error(c, "list skulls", e);
    }
    if (n > limit) {
        record_free(&rows[limit]);
        n = limit;
        *next = rows[limit - 1].pk;
    }
    *out = rows;
    *count = n;
    return 0;
}

int store_skull_count(store_conn *c, const skull_filter *f, int64_t *count, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_COUNT,
                                  "SELECT count(*) FROM skulls WHERE" FILTER_SQL,
                                  e);
    if (!st)
        return -1;
    bind_filter(st, f);
    int rc = sqlite3_step(st);
    *count = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_reset(st);
    return rc == SQLITE_ROW ? 0 : store_sqlite_error(c, "count skulls", e);
}

int store_skull_max_pk(store_conn *c, int64_t *pk, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_MAX_PK, "SELECT coalesce(max(pk), 0) FROM skulls", e);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *pk = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_reset(st);
    return rc == SQLITE_ROW ? 0 : store_sqlite_error(c, "max pk", e);
}

int store_skull_patch(store_conn *c, const char *id, const skull_meta *patch,
                      skull_record *out, swkdd_error *e)
{
    skull_record r;
    int found = store_skull_get(c, id, 0, &r, e);
    if (found <= 0)
        return found;
    if (meta_apply(&r.meta, patch, e) < 0) {
        record_free(&r);
        return -1;
    }
    now_iso8601(r.updated_at);
    sqlite3_stmt *st = store_stmt(c, SLOT_UPDATE,
                                  "UPDATE skulls SET label = ?2, case_number = ?3, sex = ?4, "
                                  "age = ?5, population = ?6, notes = ?7, tags = ?8, "
                                  "updated_at = ?9 WHERE id = ?1", e);
    int rc = -1;
    char *tags = meta_tags_text(&r.meta);
    if (st && !tags)
        rc = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (patching record %s)", id);
    else if (st) {
        sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
        bind_meta(st, &r.meta, tags);
        sqlite3_bind_text(st, 9, r.updated_at, -1, SQLITE_STATIC);
        rc = sqlite3_step(st) == SQLITE_DONE ? 1 : store_sqlite_error(c, "update skull", e);
        sqlite3_reset(st);
    }
    free(tags);
    if (rc == 1 && out)
        *out = r;
    else
        record_free(&r);
    return rc;
}

int store_skull_delete(store_conn *c, const char *id, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_DELETE, "DELETE FROM skulls WHERE id = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    if (rc != SQLITE_DONE)
        return store_sqlite_error(c, "delete skull", e);
    return sqlite3_changes(sqlite3_db_handle(st)) > 0;
}
