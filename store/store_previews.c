/*
 * store_previews.c — the skull_previews cache (schema/005_previews.sql): an enrolled
 * record's preview PLY and thumbnail PNG, read by id and written once.
 *
 * Statements are prepared per call rather than in the connection's slot cache: these are
 * a few requests per record in its lifetime, not a hot path.
 */
#include "store_previews.h"

#include <sqlite3.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

int store_preview_get(store_conn *c, const char *id, int which, void **bytes, size_t *size,
                      swkdd_error *e)
{
    const char *sql = which == PREVIEW_PNG
                          ? "SELECT p.png FROM skull_previews p JOIN skulls s ON s.pk = p.skull "
                            "WHERE s.id = ?"
                          : "SELECT p.ply FROM skull_previews p JOIN skulls s ON s.pk = p.skull "
                            "WHERE s.id = ?";
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "read preview", e);
    sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), found = 0;
    *bytes = NULL;
    *size = 0;
    if (rc == SQLITE_ROW) {
        size_t n = (size_t)sqlite3_column_bytes(st, 0);
        const void *blob = sqlite3_column_blob(st, 0);
        if (n && blob && (*bytes = malloc(n))) {
            memcpy(*bytes, blob, n);
            *size = n;
            found = 1;
        } else {
            found = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory reading a preview");
        }
    } else if (rc != SQLITE_DONE) {
        found = store_sqlite_error(c, "read preview", e);
    }
    sqlite3_finalize(st);
    return found;
}

int store_preview_put(store_conn *c, const char *id, const preview *p, swkdd_error *e)
{
    static const char sql[] =
        "INSERT OR IGNORE INTO skull_previews (skull, max_faces, vertices, faces, ply, png, "
        "created_at) SELECT pk, ?, ?, ?, ?, ?, ? FROM skulls WHERE id = ?";
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "store preview", e);
    char now[TIME_SIZE];
    now_iso8601(now);
    sqlite3_bind_int64(st, 1, PREVIEW_DEFAULT_FACES);
    sqlite3_bind_int64(st, 2, (sqlite3_int64)p->vertices);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)p->faces);
    sqlite3_bind_blob64(st, 4, p->ply, p->ply_size, SQLITE_STATIC);
    sqlite3_bind_blob64(st, 5, p->png, p->png_size, SQLITE_STATIC);
    sqlite3_bind_text(st, 6, now, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 7, id, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(c, "store preview", e);
    sqlite3_finalize(st);
    return rc;
}
