/*
 * store_upgrade.c — bringing a database of an older descriptor format up to this one.
 *
 * Format 1 -> 2 added the spectrum variant (schema/004_spectrum.sql). It is a function of
 * the eigenvalues every record already stores, so the upgrade computes it for every row,
 * including records enrolled from a descriptor alone (no original to re-describe), and
 * the result is bit for bit what a fresh enrolment of the same descriptor stores; then
 * every record says format 2 (schema/006_record_versions.sql mends the databases that a
 * first format-2 binary upgraded without that step).
 */
#include "store.h"

#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "json_build.h"

static int fill_row(store_conn *c, sqlite3_stmt *put, sqlite3_int64 pk, const void *blob, int bytes,
                    int bins, swkdd_error *e)
{
    int k = bytes / 8;
    double *ev = malloc(((size_t)k + (size_t)bins) * sizeof *ev);
    unsigned char *le = malloc(8 * (size_t)bins);
    int rc = -1;
    if (!ev || !le) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    } else {
        doubles_from_le(blob, (size_t)k, ev);
        swkdd_error why;
        if (swkdd_spectrum_vector(ev, k, bins, ev + k, &why) < 0) {
            app_error_set(e, APP_ERR_STORAGE, "record pk %lld: its eigenvalues give no "
                          "spectrum: %s", (long long)pk, why.text);
        } else {
            doubles_to_le(ev + k, (size_t)bins, le);
            sqlite3_bind_blob(put, 1, le, 8 * bins, SQLITE_STATIC);
            sqlite3_bind_int64(put, 2, pk);
            rc = sqlite3_step(put) == SQLITE_DONE ? 0 : store_sqlite_error(c, "write a spectrum", e);
            sqlite3_reset(put);
        }
    }
    free(ev);
    free(le);
    return rc;
}

int64_t store_spectrum_backfill(store_conn *c, int bins, swkdd_error *e)
{
    sqlite3 *db = store_sqlite_db(c);
    sqlite3_stmt *get = NULL, *put = NULL;
    int64_t rows = -1;
    if (sqlite3_prepare_v2(db, "SELECT v.skull, s.eigenvalues FROM skull_vectors v JOIN "
                               "skull_spectra s ON s.skull = v.skull WHERE v.spectrum IS NULL",
                           -1, &get, NULL) != SQLITE_OK ||
        sqlite3_prepare_v2(db, "UPDATE skull_vectors SET spectrum = ? WHERE skull = ?", -1, &put,
                           NULL) != SQLITE_OK) {
        store_sqlite_error(c, "prepare the spectrum upgrade", e);
        goto done;
    }
    int64_t n = 0;
    int step;
    while ((step = sqlite3_step(get)) == SQLITE_ROW) {
        if (fill_row(c, put, sqlite3_column_int64(get, 0), sqlite3_column_blob(get, 1),
                     sqlite3_column_bytes(get, 1), bins, e) < 0)
            goto done;
        n++;
    }
    if (step != SQLITE_DONE) {
        store_sqlite_error(c, "read the eigenvalues", e);
        goto done;
    }
    rows = n;
done:
    sqlite3_finalize(get);
    sqlite3_finalize(put);
    return rows;
}

int store_record_versions_set(store_conn *c, int version, swkdd_error *e)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "UPDATE skulls SET descriptor_version = ?1, "
                           "params = json_set(params, '$.version', ?1) "
                           "WHERE descriptor_version <> ?1",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "prepare the records' version upgrade", e);
    sqlite3_bind_int(st, 1, version);
    int rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "set the records' "
                                                                         "version", e);
    sqlite3_finalize(st);
    return rc;
}

/* Runs one statement with the texts ?1 and ?2 bound where not NULL; 0 or -1. */
static int exec_bound(store_conn *c, const char *sql, const char *t1, const char *t2,
                      const char *what, swkdd_error *e)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, what, e);
    if (t1)
        sqlite3_bind_text(st, 1, t1, -1, SQLITE_STATIC);
    if (t2)
        sqlite3_bind_text(st, 2, t2, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, what, e);
    sqlite3_finalize(st);
    return rc;
}

int store_record_params_spell_out(store_conn *c, swkdd_error *e)
{
    return exec_bound(c,
                      "UPDATE skulls SET params = json_set(params, '$.holes', "
                      "coalesce(json_extract(params, '$.holes'), ?1), '$.spectrum_mass', "
                      "coalesce(json_extract(params, '$.spectrum_mass'), ?2)) WHERE "
                      "json_extract(params, '$.holes') IS NULL OR "
                      "json_extract(params, '$.spectrum_mass') IS NULL",
                      swkdd_holes_name(SWKDD_HOLES_OPEN),
                      swkdd_spectrum_mass_name(SWKDD_SPECTRUM_MASS_LUMPED),
                      "spell out the records' parameters", e) < 0 ||
                   exec_bound(c,
                      "UPDATE skulls SET params = json_set(params, '$.fairing', ?1) WHERE "
                      "json_extract(params, '$.fairing') IS NULL",
                      swkdd_fairing_name(SWKDD_FAIRING_NONE), NULL,
                      "spell out the records' parameters", e) < 0
               ? -1
               : 0;
}

void redescribe_todo_free(redescribe_todo *t, int64_t n)
{
    for (int64_t i = 0; t && i < n; i++)
        free(t[i].mesh_format);
    free(t);
}

static int count_records(store_conn *c, int64_t *records, swkdd_error *e)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), "SELECT count(*) FROM skulls", -1, &st, NULL) !=
        SQLITE_OK)
        return store_sqlite_error(c, "count the records", e);
    int rc = sqlite3_step(st) == SQLITE_ROW ? 0 : store_sqlite_error(c, "count the records", e);
    *records = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return rc;
}

int store_redescribe_todo(store_conn *c, const char *target, redescribe_todo **out, int64_t *n,
                          int64_t *records, swkdd_error *e)
{
    *out = NULL;
    *n = 0;
    if (exec_bound(c, "DELETE FROM redescribe_staging WHERE params <> ?1", target, NULL,
                   "drop stale staged descriptors", e) < 0 ||
        count_records(c, records, e) < 0)
        return -1;
    redescribe_todo *t = calloc((size_t)*records + 1, sizeof *t);
    sqlite3_stmt *st = NULL;
    if (!t)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT pk, id, has_original, mesh_format FROM skulls WHERE pk "
                           "NOT IN (SELECT skull FROM redescribe_staging) ORDER BY pk",
                           -1, &st, NULL) != SQLITE_OK) {
        sqlite3_finalize(st);
        free(t);
        return store_sqlite_error(c, "list the records to describe", e);
    }
    int64_t i = 0;
    int step = SQLITE_DONE, rc = 0;
    while (rc == 0 && i < *records && (step = sqlite3_step(st)) == SQLITE_ROW) {
        t[i].pk = sqlite3_column_int64(st, 0);
        snprintf(t[i].id, sizeof t[i].id, "%s", (const char *)sqlite3_column_text(st, 1));
        t[i].has_original = sqlite3_column_int(st, 2);
        const unsigned char *fmt = sqlite3_column_text(st, 3);
        if (fmt && !(t[i].mesh_format = strdup((const char *)fmt)))
            rc = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        i++;
    }
    if (rc == 0 && i < *records && step != SQLITE_DONE)
        rc = store_sqlite_error(c, "list the records to describe", e);
    sqlite3_finalize(st);
    if (rc < 0) {
        redescribe_todo_free(t, i);
        return -1;
    }
    *out = t;
    *n = i;
    return 0;
}

int store_redescribe_stage(store_conn *c, int64_t pk, const swkdd_descriptor *d,
                           const json_t *stats, const json_t *timings, swkdd_error *e)
{
    int bins, k;
    unsigned char *blobs = descriptor_blobs(d, &bins, &k);
    char *p = params_text(swkdd_descriptor_params(d), swkdd_descriptor_version(d));
    char *s = stats ? jb_dumps(stats, JSON_COMPACT) : NULL;
    char *t = timings ? jb_dumps(timings, JSON_COMPACT) : NULL;
    char dsha[65];
    descriptor_sha256(d, dsha);
    sqlite3_stmt *st = NULL;
    int rc = -1;
    if (!blobs || !p || !s || (timings && !t)) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    } else if (sqlite3_prepare_v2(store_sqlite_db(c),
                                  "INSERT OR REPLACE INTO redescribe_staging (skull, mesh_stats, "
                                  "params, descriptor_version, descriptor_sha256, timings, bins, "
                                  "swkdd, wkdd_cdf, wkdd_svd, spectrum, eigenvalues) VALUES "
                                  "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                  -1, &st, NULL) != SQLITE_OK) {
        store_sqlite_error(c, "prepare a staged descriptor", e);
    } else {
        sqlite3_bind_int64(st, 1, pk);
        sqlite3_bind_text(st, 2, s, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 3, p, -1, SQLITE_STATIC);
        sqlite3_bind_int(st, 4, swkdd_descriptor_version(d));
        sqlite3_bind_text(st, 5, dsha, -1, SQLITE_STATIC);
        if (t)
            sqlite3_bind_text(st, 6, t, -1, SQLITE_STATIC);
        sqlite3_bind_int(st, 7, bins);
        for (int v = 0; v <= SWKDD_VARIANT_COUNT; v++) /* the vectors, then the eigenvalues */
            sqlite3_bind_blob(st, 8 + v, blobs + 8 * (size_t)bins * (size_t)v,
                              v < SWKDD_VARIANT_COUNT ? 8 * bins : 8 * k, SQLITE_STATIC);
        rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "stage a descriptor", e);
    }
    sqlite3_finalize(st);
    free(blobs);
    free(p);
    free(s);
    free(t);
    return rc;
}

int64_t store_redescribe_move(store_conn *c, swkdd_error *e)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT id FROM skulls WHERE pk NOT IN "
                           "(SELECT skull FROM redescribe_staging) LIMIT 1",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "check the staged descriptors", e);
    int step = sqlite3_step(st);
    if (step == SQLITE_ROW)
        app_error_set(e, APP_ERR_STORAGE, "record %s has no new descriptor staged",
                      (const char *)sqlite3_column_text(st, 0));
    else if (step != SQLITE_DONE)
        store_sqlite_error(c, "check the staged descriptors", e);
    sqlite3_finalize(st);
    if (step != SQLITE_DONE)
        return -1;
    int64_t moved = 0;
    if (count_records(c, &moved, e) < 0 ||
        exec_bound(c, "UPDATE skulls SET mesh_stats = r.mesh_stats, params = r.params, "
                      "descriptor_version = r.descriptor_version, descriptor_sha256 = "
                      "r.descriptor_sha256, timings = r.timings FROM redescribe_staging r "
                      "WHERE skulls.pk = r.skull", NULL, NULL, "move the staged records", e) < 0 ||
        exec_bound(c, "UPDATE skull_vectors SET bins = r.bins, swkdd = r.swkdd, wkdd_cdf = "
                      "r.wkdd_cdf, wkdd_svd = r.wkdd_svd, spectrum = r.spectrum FROM "
                      "redescribe_staging r WHERE skull_vectors.skull = r.skull", NULL, NULL,
                   "move the staged vectors", e) < 0 ||
        exec_bound(c, "UPDATE skull_spectra SET eigenvalues = r.eigenvalues FROM "
                      "redescribe_staging r WHERE skull_spectra.skull = r.skull", NULL, NULL,
                   "move the staged eigenvalues", e) < 0 ||
        exec_bound(c, "DELETE FROM redescribe_staging", NULL, NULL, "empty the staging table",
                   e) < 0)
        return -1;
    return moved;
}
