/*
 * db_verify.h — consistency checks on a daemon's SQLite file, read directly (not
 * through the API), for the load, fault and full-disk tests.
 *
 * What "consistent" means for a skull database: PRAGMA integrity_check and
 * foreign_key_check are clean; no record lacks its vectors or eigenvalues, or (when
 * has_original) its original; every stored original hashes to its mesh_sha256 and has
 * its mesh_size; every record's descriptor_sha256 is the hash of its vector blobs; every
 * bulk-job entry marked done names an existing record. The per-id checks say whether an
 * expected record is there (and its vectors are bit for bit what was sent) or gone.
 *
 * Include check.h first: every check is a CHECK, prefixed with the caller's `what`.
 */
#ifndef SWKDD_DB_VERIFY_H
#define SWKDD_DB_VERIFY_H

#include <sqlite3.h>
#include <stdio.h>
#include <string.h>

#include "record.h"
#include "sha256.h"
#include "swkdd.h"

/* A connection to the file as it is (read-write so that a hot WAL is replayed). */
static inline sqlite3 *dbv_open(const char *path)
{
    sqlite3 *db = NULL;
    if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE, NULL) != SQLITE_OK) {
        CHECK(0, "open %s: %s", path, db ? sqlite3_errmsg(db) : "?");
        sqlite3_close(db);
        return NULL;
    }
    sqlite3_busy_timeout(db, 10000);
    return db;
}

/* The first column of the first row as an integer; -1 when there is no row. */
static inline long long dbv_scalar(sqlite3 *db, const char *sql)
{
    sqlite3_stmt *st;
    long long v = -1;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) == SQLITE_ROW)
            v = sqlite3_column_int64(st, 0);
        sqlite3_finalize(st);
    }
    return v;
}

/* dbv_scalar on the file at path, opened read-only for this one query (a closed
 * database, or one another process holds); -1 when it cannot be opened or gives no row. */
static inline long long dbv_file_scalar(const char *path, const char *sql)
{
    sqlite3 *db = NULL;
    long long v = sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK
                      ? dbv_scalar(db, sql)
                      : -1;
    sqlite3_close(db);
    return v;
}

static inline void dbv_hex(const unsigned char d[32], char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = 0;
}

/* Rows whose stored hashes disagree with their bytes; *n receives the rows looked at. */
static inline int dbv_bad_hashes(sqlite3 *db, int originals, int *n)
{
    const char *sql = originals
        ? "SELECT s.mesh_sha256, s.mesh_size, m.bytes FROM skulls s JOIN skull_meshes m ON m.skull = s.pk"
        : "SELECT s.descriptor_sha256, v.swkdd, v.wkdd_cdf, v.wkdd_svd FROM skulls s "
          "JOIN skull_vectors v ON v.skull = s.pk";
    sqlite3_stmt *st;
    int bad = 0;
    *n = 0;
    if (sqlite3_prepare_v2(db, sql, -1, &st, NULL) != SQLITE_OK)
        return -1;
    while (sqlite3_step(st) == SQLITE_ROW) {
        sha256_state c;
        unsigned char digest[32];
        char hex[65];
        sha256_begin(&c);
        for (int col = originals ? 2 : 1; col < (originals ? 3 : 4); col++)
            sha256_add(&c, sqlite3_column_blob(st, col), (size_t)sqlite3_column_bytes(st, col));
        sha256_end(&c, digest);
        dbv_hex(digest, hex);
        const char *want = (const char *)sqlite3_column_text(st, 0);
        bad += !want || strcmp(hex, want) != 0 ||
               (originals && sqlite3_column_int64(st, 1) != sqlite3_column_bytes(st, 2));
        (*n)++;
    }
    sqlite3_finalize(st);
    return bad;
}

/* Every whole-database check; the number of skull rows, or -1 when it cannot be read. */
static inline long long dbv_check_all(sqlite3 *db, const char *what)
{
    sqlite3_stmt *st;
    char ic[200] = "?";
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        snprintf(ic, sizeof ic, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    CHECK(!strcmp(ic, "ok"), "%s: integrity_check: %s", what, ic);
    CHECK(dbv_scalar(db, "PRAGMA foreign_key_check") == -1, "%s: foreign keys consistent", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_vectors v ON v.skull = s.pk "
                         "WHERE v.skull IS NULL") == 0, "%s: no record lacks its descriptor", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_spectra v ON v.skull = s.pk "
                         "WHERE v.skull IS NULL") == 0, "%s: no record lacks its eigenvalues", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_meshes m ON m.skull = s.pk "
                         "WHERE s.has_original = 1 AND m.skull IS NULL") == 0,
          "%s: no record lacks its original", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM job_entries e LEFT JOIN skulls s ON s.id = e.skull_id "
                         "WHERE e.status = 'done' AND s.pk IS NULL") == 0,
          "%s: every job entry marked done has its record", what);
    int n = 0, bad = dbv_bad_hashes(db, 1, &n);
    CHECK(bad == 0, "%s: %d of %d stored originals disagree with their SHA-256 or size", what, bad, n);
    bad = dbv_bad_hashes(db, 0, &n);
    CHECK(bad == 0, "%s: %d of %d records' vectors disagree with their descriptor_sha256", what, bad, n);
    return dbv_scalar(db, "SELECT count(*) FROM skulls");
}

/* 1 when the record is there, 0 when not, -1 on error. */
static inline int dbv_has(sqlite3 *db, const char *id)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT 1 FROM skulls WHERE id = ?", -1, &st, NULL) != SQLITE_OK)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : -1;
}

/* 1 when the record's stored vectors and eigenvalues are exactly those of d. */
static inline int dbv_same_descriptor(sqlite3 *db, const char *id, const swkdd_descriptor *d)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT v.swkdd, v.wkdd_cdf, v.wkdd_svd, p.eigenvalues FROM skulls s "
                               "JOIN skull_vectors v ON v.skull = s.pk JOIN skull_spectra p "
                               "ON p.skull = s.pk WHERE s.id = ?", -1, &st, NULL) != SQLITE_OK)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int same = 0;
    if (sqlite3_step(st) == SQLITE_ROW) {
        int bins = swkdd_descriptor_bins(d), k = 0;
        const double *ev = swkdd_descriptor_eigenvalues(d, &k);
        unsigned char buf[8 * 4096];
        same = 1;
        for (int col = 0; col < 4 && same; col++) {
            size_t n = col < 3 ? (size_t)bins : (size_t)k;
            if (n > 4096 || (size_t)sqlite3_column_bytes(st, col) != 8 * n) {
                same = 0;
                break;
            }
            doubles_to_le(col < 3 ? swkdd_descriptor_vector(d, (swkdd_variant)col) : ev, n, buf);
            same = !memcmp(buf, sqlite3_column_blob(st, col), 8 * n);
        }
    }
    sqlite3_finalize(st);
    return same;
}

/* 1 when the record's stored original is exactly these bytes. */
static inline int dbv_same_original(sqlite3 *db, const char *id, const void *bytes, size_t size)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT m.bytes FROM skulls s JOIN skull_meshes m ON m.skull = s.pk "
                               "WHERE s.id = ?", -1, &st, NULL) != SQLITE_OK)
        return -1;
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int same = sqlite3_step(st) == SQLITE_ROW && (size_t)sqlite3_column_bytes(st, 0) == size &&
               !memcmp(sqlite3_column_blob(st, 0), bytes, size);
    sqlite3_finalize(st);
    return same;
}

/* The id of the record with this mesh SHA-256 (1), none (0). */
static inline int dbv_id_by_sha(sqlite3 *db, const char *sha, char id[SKULL_ID_SIZE])
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, "SELECT id FROM skulls WHERE mesh_sha256 = ?", -1, &st, NULL) != SQLITE_OK)
        return -1;
    sqlite3_bind_text(st, 1, sha, -1, SQLITE_STATIC);
    int found = sqlite3_step(st) == SQLITE_ROW;
    if (found)
        snprintf(id, SKULL_ID_SIZE, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    return found;
}

#endif
