/*
 * store_upgrade.c — bringing a database of an older descriptor format up to this one.
 *
 * Format 1 -> 2 added the spectrum variant (schema/004_spectrum.sql). It is a function of
 * the eigenvalues every record already stores, so the upgrade computes it for every row,
 * including records enrolled from a descriptor alone (no original to re-describe), and
 * the result is bit for bit what a fresh enrolment of the same descriptor stores; then
 * every record says format 2 (schema/006_record_versions.sql mends the databases that a
 * session-5 binary upgraded without that step).
 */
#include "store.h"

#include <sqlite3.h>
#include <stdlib.h>

#include "apperr.h"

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
