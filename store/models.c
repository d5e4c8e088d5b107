/*
 * models.c — the models table (schema 010) and the labelled records of an attribute.
 *
 * The attribute names a skulls column, so it is checked against a fixed list before it
 * goes into SQL text (columns cannot be bound). A record of sex "unknown" carries no
 * label. Everything else is bound.
 */
#include "models.h"

#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "record.h"
#include "sha256.h"

static const char *const ATTRIBUTES[] = {"sex", "population", NULL};

int models_attribute_valid(const char *attribute)
{
    for (const char *const *a = ATTRIBUTES; attribute && *a; a++)
        if (!strcmp(*a, attribute))
            return 1;
    return 0;
}

static int labelled_sql(const char *attribute, const char *columns, char *sql, size_t size,
                        swkdd_error *e)
{
    if (!models_attribute_valid(attribute))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "unknown attribute \"%.40s\"", attribute);
    if (!*columns) {
        snprintf(sql, size,
                 "SELECT s.id, s.updated_at, s.%s FROM skulls s WHERE s.%s IS NOT NULL AND "
                 "s.%s <> '' AND s.%s <> 'unknown' ORDER BY s.pk",
                 attribute, attribute, attribute, attribute);
        return 0;
    }
    /* At most MODELS_MAX_PER_CLASS records of each class: the first by id, and ids are
     * random, so a deterministic random sample of the same records every time. The
     * numbering sorts every labelled record, so it sees only the short columns and the
     * vectors are joined to the chosen few: with the vectors inside, SQLite's in-memory
     * sort held 2 KB a record (temp_store=MEMORY), and the daemon of a million records
     * kept some 700 MB more after training than before it. */
    snprintf(sql, size,
             "SELECT f.id, f.updated_at, f.%s%s FROM (SELECT s.id, s.updated_at, s.%s, s.pk AS "
             "pk_, row_number() OVER (PARTITION BY s.%s ORDER BY s.id) AS nth_ FROM skulls s "
             "JOIN skull_vectors w ON w.skull = s.pk WHERE s.%s IS NOT NULL AND s.%s <> '' AND "
             "s.%s <> 'unknown') f JOIN skull_vectors v ON v.skull = f.pk_ WHERE f.nth_ <= %d "
             "ORDER BY f.pk_",
             attribute, columns, attribute, attribute, attribute, attribute, attribute,
             MODELS_MAX_PER_CLASS);
    return 0;
}

void labelled_set_free(labelled_set *s)
{
    for (int i = 0; s->value && i < s->n; i++)
        free(s->value[i]);
    free(s->value);
    free(s->id);
    free(s->updated_at);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        free(s->vec[v]);
    memset(s, 0, sizeof *s);
}

/* Room for one more record; 0 or -1. */
static int labelled_grow(labelled_set *s, int *cap, int bins)
{
    if (s->n < *cap)
        return 0;
    int nc = *cap ? 2 * *cap : 64;
    void *a = realloc(s->id, (size_t)nc * sizeof *s->id);
    if (a)
        s->id = a;
    void *b = a ? realloc(s->updated_at, (size_t)nc * sizeof *s->updated_at) : NULL;
    if (b)
        s->updated_at = b;
    void *c = b ? realloc(s->value, (size_t)nc * sizeof *s->value) : NULL;
    if (c)
        s->value = c;
    int ok = c != NULL;
    for (int v = 0; v < SWKDD_VARIANT_COUNT && ok; v++) {
        void *d = realloc(s->vec[v], (size_t)nc * bins * sizeof(double));
        if (d)
            s->vec[v] = d;
        ok = d != NULL;
    }
    if (!ok)
        return -1;
    *cap = nc;
    return 0;
}

/* Column order of the vectors in the query: the variants' order (swkdd.h). */
static const char *const VECTOR_COLUMNS =
    ", v.bins, v.swkdd, v.wkdd_cdf, v.wkdd_svd, v.spectrum";

static int labelled_row(sqlite3_stmt *st, labelled_set *out, int *cap, swkdd_error *e)
{
    int bins = sqlite3_column_int(st, 3);
    if (out->bins == 0)
        out->bins = bins;
    if (bins != out->bins || bins <= 0)
        return app_error_set(e, APP_ERR_INTERNAL, "records with different bins (%d, %d)", bins,
                             out->bins);
    if (labelled_grow(out, cap, bins) < 0)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (labelled records)");
    int i = out->n;
    snprintf(out->id[i], SKULL_ID_SIZE, "%s", (const char *)sqlite3_column_text(st, 0));
    snprintf(out->updated_at[i], TIME_SIZE, "%s", (const char *)sqlite3_column_text(st, 1));
    out->value[i] = strdup((const char *)sqlite3_column_text(st, 2));
    if (!out->value[i])
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (labelled records)");
    out->n++;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        const void *blob = sqlite3_column_blob(st, 4 + v);
        if (!blob || sqlite3_column_bytes(st, 4 + v) != 8 * bins)
            return app_error_set(e, APP_ERR_INTERNAL, "record %s has no %s vector", out->id[i],
                                 swkdd_variant_name(v));
        doubles_from_le(blob, (size_t)bins, out->vec[v] + (size_t)i * bins);
    }
    return 0;
}

int models_labelled(store_conn *c, const char *attribute, labelled_set *out, swkdd_error *e)
{
    memset(out, 0, sizeof *out);
    char sql[1024];
    if (labelled_sql(attribute, VECTOR_COLUMNS, sql, sizeof sql, e) < 0)
        return -1;
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "labelled records", e);
    int rc, cap = 0, bad = 0;
    while (!bad && (rc = sqlite3_step(st)) == SQLITE_ROW)
        bad = labelled_row(st, out, &cap, e) < 0;
    if (!bad && rc != SQLITE_DONE)
        bad = store_sqlite_error(c, "labelled records", e) < 0;
    sqlite3_finalize(st);
    if (bad)
        labelled_set_free(out);
    return bad ? -1 : 0;
}

int models_labelled_signature(store_conn *c, const char *attribute, char out[65], swkdd_error *e)
{
    char sql[1024];
    if (labelled_sql(attribute, "", sql, sizeof sql, e) < 0)
        return -1;
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "labelled records", e);
    sha256_state h;
    sha256_begin(&h);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        for (int i = 0; i < 3; i++) {
            const unsigned char *t = sqlite3_column_text(st, i);
            sha256_add(&h, t, strlen((const char *)t) + 1);
        }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return store_sqlite_error(c, "labelled records", e);
    unsigned char digest[32];
    sha256_end(&h, digest);
    for (int i = 0; i < 32; i++)
        snprintf(out + 2 * i, 3, "%02x", digest[i]);
    return 0;
}

int models_insert(store_conn *w, model_row *row, swkdd_error *e)
{
    sqlite3 *db = store_sqlite_db(w);
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(db, "SELECT coalesce(max(version), 0) + 1 FROM models WHERE attribute = ?",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(w, "models version", e);
    sqlite3_bind_text(st, 1, row->attribute, -1, SQLITE_STATIC);
    row->version = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    if (row->version < 1)
        return store_sqlite_error(w, "models version", e);
    if (sqlite3_prepare_v2(db,
                           "INSERT INTO models (attribute, version, reading, c, gamma, classifier,"
                           " evaluation, auc, auc_lo, auc_hi, counts, records, signature, "
                           "trained_at, seed) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(w, "models insert", e);
    sqlite3_bind_text(st, 1, row->attribute, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, row->version);
    sqlite3_bind_text(st, 3, row->reading, -1, SQLITE_STATIC);
    sqlite3_bind_double(st, 4, row->c);
    sqlite3_bind_double(st, 5, row->gamma);
    sqlite3_bind_text(st, 6, row->classifier, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 7, row->evaluation, -1, SQLITE_STATIC);
    sqlite3_bind_double(st, 8, row->auc);
    sqlite3_bind_double(st, 9, row->auc_lo);
    sqlite3_bind_double(st, 10, row->auc_hi);
    sqlite3_bind_text(st, 11, row->counts, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 12, row->records, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 13, row->signature, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 14, row->trained_at, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 15, row->seed);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(w, "models insert", e);
}

void model_row_free(model_row *r)
{
    free(r->reading);
    free(r->classifier);
    free(r->evaluation);
    free(r->counts);
    free(r->records);
    free(r->signature);
    memset(r, 0, sizeof *r);
}

int models_latest(store_conn *c, const char *attribute, model_row *out, swkdd_error *e)
{
    memset(out, 0, sizeof *out);
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT version, reading, c, gamma, classifier, evaluation, auc, auc_lo,"
                           " auc_hi, counts, records, signature, trained_at, seed FROM models "
                           "WHERE attribute = ? ORDER BY version DESC LIMIT 1",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "models", e);
    sqlite3_bind_text(st, 1, attribute, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), bad = 0;
    if (rc == SQLITE_ROW) {
        snprintf(out->attribute, sizeof out->attribute, "%s", attribute);
        out->version = sqlite3_column_int64(st, 0);
        out->reading = store_column_dup(st, 1, &bad);
        out->c = sqlite3_column_double(st, 2);
        out->gamma = sqlite3_column_double(st, 3);
        out->classifier = store_column_dup(st, 4, &bad);
        out->evaluation = store_column_dup(st, 5, &bad);
        out->auc = sqlite3_column_double(st, 6);
        out->auc_lo = sqlite3_column_double(st, 7);
        out->auc_hi = sqlite3_column_double(st, 8);
        out->counts = store_column_dup(st, 9, &bad);
        out->records = store_column_dup(st, 10, &bad);
        out->signature = store_column_dup(st, 11, &bad);
        snprintf(out->trained_at, TIME_SIZE, "%s", (const char *)sqlite3_column_text(st, 12));
        out->seed = sqlite3_column_int64(st, 13);
    }
    sqlite3_finalize(st);
    if (bad) {
        model_row_free(out);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (model row)");
    }
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return store_sqlite_error(c, "models", e);
    return rc == SQLITE_ROW;
}
