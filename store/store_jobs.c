/*
 * store_jobs.c — SQL for bulk jobs (see store_jobs.h).
 */
#include "store_jobs.h"

#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "json_build.h"

enum {
    SLOT_JOB_INSERT = 32, SLOT_ENTRY_INSERT, SLOT_ARCHIVE_INSERT, SLOT_JOB_GET, SLOT_COUNTS,
    SLOT_ENTRIES_JSON, SLOT_LIST, SLOT_STATUS, SLOT_FINISH, SLOT_CANCEL, SLOT_ACTIVE,
    SLOT_ENTRIES, SLOT_ARCHIVE, SLOT_DROP, SLOT_WARNINGS
};

const char *const JOB_ENTRY_STATES[JOB_NSTATES] = {"pending", "done", "duplicate", "failed",
                                                   "cancelled"};

#define JOB_COLUMNS                                                                         \
    "pk, id, status, archive_name, archive_format, archive_size, archive_sha256, manifest, " \
    "total, created_at, coalesce(started_at, ''), coalesce(finished_at, ''), error"

void job_row_free(job_row *j)
{
    free(j->archive_name);
    free(j->manifest);
    free(j->error);
    memset(j, 0, sizeof *j);
}

static void bind_opt(sqlite3_stmt *st, int i, const char *s)
{
    if (s)
        sqlite3_bind_text(st, i, s, -1, SQLITE_STATIC);
    else
        sqlite3_bind_null(st, i);
}

static int step_done(store_conn *c, sqlite3_stmt *st, const char *what, swkdd_error *e)
{
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, what, e);
}

static int insert_entries(store_conn *c, int64_t pk, const job_entry_new *en, int n, swkdd_error *e)
{
    for (int i = 0; i < n; i++) {
        sqlite3_stmt *st = store_stmt(c, SLOT_ENTRY_INSERT,
                                      "INSERT INTO job_entries (job, seq, name, size, metadata, "
                                      "status, error_code, error_message) VALUES (?,?,?,?,?,?,?,?)", e);
        if (!st)
            return -1;
        char *meta = en[i].metadata ? jb_dumps(en[i].metadata, JSON_COMPACT) : NULL;
        if (en[i].metadata && !meta) /* never an entry silently without its manifest fields */
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (job entry %d)", en[i].seq);
        sqlite3_bind_int64(st, 1, pk);
        sqlite3_bind_int(st, 2, en[i].seq);
        sqlite3_bind_text(st, 3, en[i].name, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 4, en[i].size);
        bind_opt(st, 5, meta);
        sqlite3_bind_text(st, 6, en[i].status, -1, SQLITE_STATIC);
        bind_opt(st, 7, en[i].error_code);
        bind_opt(st, 8, en[i].error_message);
        int rc = step_done(c, st, "insert job entry", e);
        free(meta);
        if (rc < 0)
            return -1;
    }
    return 0;
}

int store_job_insert(store_conn *c, job_row *j, const job_entry_new *entries, int n,
                     const void *archive, size_t size, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_JOB_INSERT,
                                  "INSERT INTO jobs (id, status, archive_name, archive_format, "
                                  "archive_size, archive_sha256, manifest, total, created_at) "
                                  "VALUES (?,?,?,?,?,?,?,?,?)", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, j->id, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, j->status, -1, SQLITE_STATIC);
    bind_opt(st, 3, j->archive_name);
    sqlite3_bind_text(st, 4, j->archive_format, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 5, j->archive_size);
    sqlite3_bind_text(st, 6, j->archive_sha256, -1, SQLITE_STATIC);
    bind_opt(st, 7, j->manifest);
    sqlite3_bind_int(st, 8, j->total);
    sqlite3_bind_text(st, 9, j->created_at, -1, SQLITE_STATIC);
    if (step_done(c, st, "insert job", e) < 0)
        return -1;
    j->pk = sqlite3_last_insert_rowid(sqlite3_db_handle(st));
    if (insert_entries(c, j->pk, entries, n, e) < 0)
        return -1;
    if (!(st = store_stmt(c, SLOT_ARCHIVE_INSERT,
                          "INSERT INTO job_archives (job, bytes) VALUES (?, ?)", e)))
        return -1;
    sqlite3_bind_int64(st, 1, j->pk);
    sqlite3_bind_blob64(st, 2, size ? archive : "", size, SQLITE_STATIC);
    return step_done(c, st, "insert archive", e);
}

static void text_col(sqlite3_stmt *st, int i, char *out, size_t size)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    snprintf(out, size, "%s", t ? (const char *)t : "");
}

int store_job_get(store_conn *c, const char *id, int64_t pk, job_row *j, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_JOB_GET,
                                  "SELECT " JOB_COLUMNS " FROM jobs WHERE id = ?1 OR pk = ?2", e);
    if (!st)
        return -1;
    bind_opt(st, 1, id);
    sqlite3_bind_int64(st, 2, id ? -1 : pk);
    int rc = sqlite3_step(st), bad = 0;
    if (rc == SQLITE_ROW) {
        memset(j, 0, sizeof *j);
        j->pk = sqlite3_column_int64(st, 0);
        text_col(st, 1, j->id, sizeof j->id);
        text_col(st, 2, j->status, sizeof j->status);
        j->archive_name = store_column_dup(st, 3, &bad);
        text_col(st, 4, j->archive_format, sizeof j->archive_format);
        j->archive_size = sqlite3_column_int64(st, 5);
        text_col(st, 6, j->archive_sha256, sizeof j->archive_sha256);
        j->manifest = store_column_dup(st, 7, &bad);
        j->total = sqlite3_column_int(st, 8);
        text_col(st, 9, j->created_at, sizeof j->created_at);
        text_col(st, 10, j->started_at, sizeof j->started_at);
        text_col(st, 11, j->finished_at, sizeof j->finished_at);
        j->error = store_column_dup(st, 12, &bad);
    }
    sqlite3_reset(st);
    if (rc == SQLITE_ROW && bad) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (reading job %s)", j->id);
        job_row_free(j);
        return -1;
    }
    if (rc == SQLITE_ROW)
        return 1;
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "get job", e);
}

int store_job_counts(store_conn *c, int64_t pk, int counts[JOB_NSTATES], swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_COUNTS,
                                  "SELECT status, count(*) FROM job_entries WHERE job = ? "
                                  "GROUP BY status", e);
    if (!st)
        return -1;
    memset(counts, 0, JOB_NSTATES * sizeof *counts);
    sqlite3_bind_int64(st, 1, pk);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *s = (const char *)sqlite3_column_text(st, 0);
        for (int i = 0; i < JOB_NSTATES; i++)
            if (!strcmp(s, JOB_ENTRY_STATES[i]))
                counts[i] = sqlite3_column_int(st, 1);
    }
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "job counts", e);
}

static json_t *text_or_null(sqlite3_stmt *st, int i)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    return t ? json_string((const char *)t) : json_null();
}

/* The warnings of the record an entry enrolled (columns i, i + 1: its stats' vertices and
 * its parameters' samples, NULL when the record is gone), derived as everywhere else. */
static json_t *entry_warnings(sqlite3_stmt *st, int i)
{
    sqlite3_int64 vertices = sqlite3_column_int64(st, i); /* NULL reads as 0 */
    return warnings_of_counts(vertices > 0 ? (size_t)vertices : 0, sqlite3_column_int(st, i + 1));
}

#define ENTRY_RECORD_JOIN                                                                   \
    "json_extract(s.mesh_stats, '$.vertices'), json_extract(s.params, '$.samples') "        \
    "FROM job_entries e LEFT JOIN skulls s ON e.status = 'done' AND s.id = e.skull_id "

/* A list built from a finished statement: the list, or NULL with the error (the
 * database's, or out of memory when the list lost an element). */
static json_t *built(store_conn *c, json_t *list, int rc, const char *what, swkdd_error *e)
{
    if (rc != SQLITE_DONE) {
        json_decref(list);
        store_sqlite_error(c, what, e);
        return NULL;
    }
    if (!list)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (%s)", what);
    return list;
}

json_t *store_job_entries_json(store_conn *c, int64_t pk, int only_failed, int limit,
                               swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_ENTRIES_JSON,
                                  "SELECT e.seq, e.name, e.status, e.skull_id, e.error_code, "
                                  "e.error_message, e.compute_ms, " ENTRY_RECORD_JOIN
                                  "WHERE e.job = ?1 AND (?2 = 0 OR e.status = 'failed') "
                                  "ORDER BY e.seq LIMIT ?3", e);
    if (!st)
        return NULL;
    sqlite3_bind_int64(st, 1, pk);
    sqlite3_bind_int(st, 2, only_failed);
    sqlite3_bind_int(st, 3, limit);
    json_t *a = json_array();
    int rc, bad = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *status = (const char *)sqlite3_column_text(st, 2);
        json_t *o = json_pack("{s:i, s:s, s:s, s:o}", "seq", sqlite3_column_int(st, 0), "file",
                              (const char *)sqlite3_column_text(st, 1), "status", status,
                              "id", text_or_null(st, 3));
        if (sqlite3_column_type(st, 4) != SQLITE_NULL)
            jb_set(o, "error", json_pack("{s:o, s:o}", "code", text_or_null(st, 4), "message",
                                         text_or_null(st, 5)), &bad);
        if (sqlite3_column_type(st, 6) != SQLITE_NULL)
            jb_set(o, "compute_ms", json_real(sqlite3_column_double(st, 6)), &bad);
        if (status && !strcmp(status, "done"))
            jb_set(o, "warnings", entry_warnings(st, 7), &bad);
        jb_append(a, o, &bad);
    }
    sqlite3_reset(st);
    return built(c, jb_done(a, bad), rc, "job entries", e);
}

json_t *store_job_warnings_json(store_conn *c, int64_t pk, int limit, int *count,
                                swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_WARNINGS,
                                  "SELECT e.seq, e.name, e.skull_id, " ENTRY_RECORD_JOIN
                                  "WHERE e.job = ?1 AND e.status = 'done' ORDER BY e.seq", e);
    if (!st)
        return NULL;
    sqlite3_bind_int64(st, 1, pk);
    json_t *a = json_array();
    int rc, bad = 0;
    *count = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        json_t *w = entry_warnings(st, 3);
        bad |= !w; /* not "no warnings": unknown */
        if (json_array_size(w) && (*count)++ < limit)
            jb_append(a, json_pack("{s:i, s:s, s:o, s:o}", "seq", sqlite3_column_int(st, 0),
                                   "file", (const char *)sqlite3_column_text(st, 1), "id",
                                   text_or_null(st, 2), "warnings", w), &bad);
        else
            json_decref(w);
    }
    sqlite3_reset(st);
    return built(c, jb_done(a, bad), rc, "job warnings", e);
}

json_t *store_job_list_json(store_conn *c, int limit, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_LIST,
                                  "SELECT id, status, total, created_at, finished_at, archive_name "
                                  "FROM jobs ORDER BY pk DESC LIMIT ?", e);
    if (!st)
        return NULL;
    sqlite3_bind_int(st, 1, limit);
    json_t *a = json_array();
    int rc, bad = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW)
        jb_append(a, json_pack("{s:s, s:s, s:i, s:s, s:o, s:o}", "id",
                                           (const char *)sqlite3_column_text(st, 0), "status",
                                           (const char *)sqlite3_column_text(st, 1), "total",
                                           sqlite3_column_int(st, 2), "created_at",
                                           (const char *)sqlite3_column_text(st, 3), "finished_at",
                                           text_or_null(st, 4), "archive_name", text_or_null(st, 5)),
                  &bad);
    sqlite3_reset(st);
    return built(c, jb_done(a, bad), rc, "list jobs", e);
}

int store_job_set_status(store_conn *c, int64_t pk, const char *status, const char *error,
                         swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(
        c, SLOT_STATUS,
        "UPDATE jobs SET status = ?2, error = coalesce(?3, error), "
        "started_at = CASE WHEN ?2 = 'running' THEN coalesce(started_at, ?4) ELSE started_at END, "
        "finished_at = CASE WHEN ?2 IN ('done', 'cancelled', 'failed') THEN ?4 ELSE NULL END "
        "WHERE pk = ?1 AND (status IN ('queued', 'running') OR (?2 = 'cancelled' AND status = 'cancelled'))",
        e);
    if (!st)
        return -1;
    char now[TIME_SIZE];
    now_iso8601(now);
    sqlite3_bind_int64(st, 1, pk);
    sqlite3_bind_text(st, 2, status, -1, SQLITE_STATIC);
    bind_opt(st, 3, error);
    sqlite3_bind_text(st, 4, now, -1, SQLITE_STATIC);
    if (step_done(c, st, "job status", e) < 0)
        return -1;
    return sqlite3_changes(sqlite3_db_handle(st));
}

int store_job_entry_finish(store_conn *c, int64_t pk, int seq, const char *status,
                           const char *skull_id, const char *code, const char *message,
                           double compute_ms, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_FINISH,
                                  "UPDATE job_entries SET status = ?3, skull_id = ?4, error_code = ?5, "
                                  "error_message = ?6, compute_ms = ?7, finished_at = ?8 "
                                  "WHERE job = ?1 AND seq = ?2", e);
    if (!st)
        return -1;
    char now[TIME_SIZE];
    now_iso8601(now);
    sqlite3_bind_int64(st, 1, pk);
    sqlite3_bind_int(st, 2, seq);
    sqlite3_bind_text(st, 3, status, -1, SQLITE_STATIC);
    bind_opt(st, 4, skull_id);
    bind_opt(st, 5, code);
    bind_opt(st, 6, message);
    if (compute_ms >= 0)
        sqlite3_bind_double(st, 7, compute_ms);
    sqlite3_bind_text(st, 8, now, -1, SQLITE_STATIC);
    return step_done(c, st, "job entry", e);
}

int store_job_cancel_pending(store_conn *c, int64_t pk, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_CANCEL,
                                  "UPDATE job_entries SET status = 'cancelled' WHERE job = ? AND "
                                  "status = 'pending'", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    if (step_done(c, st, "cancel job", e) < 0)
        return -1;
    return sqlite3_changes(sqlite3_db_handle(st));
}

int store_job_active(store_conn *c, int64_t **pks, int *n, swkdd_error *e)
{
    *pks = NULL;
    *n = 0;
    sqlite3_stmt *st = store_stmt(c, SLOT_ACTIVE,
                                  "SELECT pk FROM jobs WHERE status IN ('queued', 'running') ORDER BY pk", e);
    if (!st)
        return -1;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        int64_t *p = realloc(*pks, (size_t)(*n + 1) * sizeof *p);
        if (!p)
            break;
        *pks = p;
        p[(*n)++] = sqlite3_column_int64(st, 0);
    }
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "active jobs", e);
}

void job_entries_free(job_entry_row *rows, int n)
{
    for (int i = 0; i < n; i++) {
        free(rows[i].name);
        json_decref(rows[i].metadata);
    }
    free(rows);
}

int store_job_entries(store_conn *c, int64_t pk, job_entry_row **rows, int *n, swkdd_error *e)
{
    *rows = NULL;
    *n = 0;
    sqlite3_stmt *st = store_stmt(c, SLOT_ENTRIES,
                                  "SELECT seq, status, name, metadata FROM job_entries WHERE job = ? "
                                  "ORDER BY seq", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    int rc, cap = 0, bad = 0;
    while (!bad && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            job_entry_row *r = realloc(*rows, (size_t)cap * sizeof *r);
            if (!r) {
                bad = 1;
                break;
            }
            *rows = r;
        }
        job_entry_row *r = &(*rows)[(*n)++];
        r->seq = sqlite3_column_int(st, 0);
        text_col(st, 1, r->status, sizeof r->status);
        r->name = store_column_dup(st, 2, &bad);
        r->metadata = store_column_json(st, 3, &bad); /* never an entry without its manifest fields */
    }
    sqlite3_reset(st);
    if (bad || rc != SQLITE_DONE) {
        job_entries_free(*rows, *n);
        *rows = NULL;
        *n = 0;
        return bad ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (reading job entries)")
                   : store_sqlite_error(c, "job entries", e);
    }
    return 0;
}

int store_job_archive(store_conn *c, int64_t pk, void **bytes, size_t *size, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_ARCHIVE, "SELECT bytes FROM job_archives WHERE job = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    int rc = sqlite3_step(st), result = 0;
    if (rc == SQLITE_ROW) {
        *size = (size_t)sqlite3_column_bytes(st, 0);
        *bytes = malloc(*size ? *size : 1);
        if (*bytes) {
            if (*size)
                memcpy(*bytes, sqlite3_column_blob(st, 0), *size);
            result = 1;
        } else {
            result = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (archive)");
        }
    } else if (rc != SQLITE_DONE) {
        result = store_sqlite_error(c, "job archive", e);
    }
    sqlite3_reset(st);
    return result;
}

int store_job_drop_archive(store_conn *c, int64_t pk, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_DROP, "DELETE FROM job_archives WHERE job = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, pk);
    return step_done(c, st, "drop archive", e);
}
