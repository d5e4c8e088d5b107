/*
 * dbcopy.c — snapshot copies of a database file and their checks (see dbcopy.h).
 *
 * Why plain sqlite3 connections and not store_open: a backup must never migrate,
 * create or checkpoint the database it copies, and restore must look at a file before
 * anything treats it as a swkdd database. Every message starts with the file it is
 * about, because the commands print it as "swkdd: FILE: ...".
 */
#include "dbcopy.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <sqlite3.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "apperr.h"
#include "migrations.h"

#define BUSY_TIMEOUT_MS 10000
#define BUSY_RETRIES 1000 /* consecutive SQLITE_BUSY steps before giving up */

/* The error of a failed SQLite call, classified for the exit status. */
static int sqlite_fail(sqlite3 *db, int rc, const char *path, const char *what, swkdd_error *e)
{
    const char *msg = db && sqlite3_errcode(db) == rc ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    switch (rc & 0xff) {
    case SQLITE_NOTADB:
        return app_error_set(e, SWKDD_ERR_FORMAT, "%s: not an SQLite database", path);
    case SQLITE_CORRUPT:
        return app_error_set(e, SWKDD_ERR_PARSE, "%s: the database is corrupt (%s)", path, msg);
    case SQLITE_FULL:
        return app_error_set(e, APP_ERR_DISK_FULL, "%s: %s: disk full", path, what);
    default:
        return app_error_set(e, APP_ERR_STORAGE, "%s: %s: %s", path, what, msg);
    }
}

int dbcopy_exists(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}

int dbcopy_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

void dbcopy_remove_sidecars(const char *path)
{
    static const char *const suffixes[] = {"-wal", "-shm", "-journal"};
    char side[PATH_MAX + 16];
    for (size_t i = 0; i < sizeof suffixes / sizeof suffixes[0]; i++) {
        snprintf(side, sizeof side, "%s%s", path, suffixes[i]);
        unlink(side);
    }
}

void dbcopy_remove(const char *path)
{
    unlink(path);
    dbcopy_remove_sidecars(path);
}

int dbcopy_latest_schema(void)
{
    int count;
    const migration *m = migrations_list(&count);
    return m[count - 1].version;
}

/* Opens an existing database file; read-only unless writable. */
static int open_existing(const char *path, int writable, sqlite3 **db, swkdd_error *e)
{
    struct stat st;
    *db = NULL;
    if (stat(path, &st) < 0)
        return errno == ENOENT ? app_error_set(e, APP_ERR_NOT_FOUND, "%s: no such file", path)
                               : app_error_set(e, APP_ERR_STORAGE, "%s: %s", path, strerror(errno));
    if (!S_ISREG(st.st_mode))
        return app_error_set(e, SWKDD_ERR_FORMAT, "%s: not a regular file", path);
    int flags = (writable ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) | SQLITE_OPEN_EXRESCODE;
    int rc = sqlite3_open_v2(path, db, flags, NULL);
    if (rc != SQLITE_OK) {
        sqlite_fail(*db, rc, path, "cannot open", e);
        sqlite3_close(*db);
        *db = NULL;
        return -1;
    }
    sqlite3_busy_timeout(*db, BUSY_TIMEOUT_MS);
    return 0;
}

static int exec_sql(sqlite3 *db, const char *sql, const char *path, swkdd_error *e)
{
    int rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
    return rc == SQLITE_OK ? 0 : sqlite_fail(db, rc, path, sql, e);
}

/* The first column of the first row of sql as an integer (0 when no row). */
static int query_int64(sqlite3 *db, const char *sql, int64_t *out, const char *path,
                       swkdd_error *e)
{
    sqlite3_stmt *st;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc != SQLITE_OK)
        return sqlite_fail(db, rc, path, "reading", e);
    rc = sqlite3_step(st);
    *out = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : sqlite_fail(db, rc, path, "reading", e);
}

static int read_facts(sqlite3 *db, const char *path, dbcopy_facts *f, swkdd_error *e)
{
    int64_t version, tables;
    memset(f, 0, sizeof *f);
    if (query_int64(db, "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND name = 'skulls'",
                    &tables, path, e) < 0 ||
        query_int64(db, "PRAGMA user_version", &version, path, e) < 0 ||
        query_int64(db, "PRAGMA page_count", &f->pages, path, e) < 0 ||
        query_int64(db, "PRAGMA page_size", &f->page_size, path, e) < 0)
        return -1;
    f->schema_version = (int)version;
    f->is_swkdd = tables > 0;
    return f->is_swkdd ? query_int64(db, "SELECT count(*) FROM skulls", &f->skulls, path, e) : 0;
}

int dbcopy_inspect(const char *path, dbcopy_facts *facts, swkdd_error *e)
{
    sqlite3 *db;
    if (open_existing(path, 0, &db, e) < 0)
        return -1;
    int rc = read_facts(db, path, facts, e);
    sqlite3_close(db);
    return rc;
}

static void report_progress(const dbcopy_options *o, sqlite3_backup *b)
{
    if (o && o->progress) {
        int total = sqlite3_backup_pagecount(b);
        o->progress(o->ctx, total - sqlite3_backup_remaining(b), total);
    }
}

/* The stepped copy from an open snapshot of in into out. */
static int copy_pages(sqlite3 *in, sqlite3 *out, const char *src, const char *dst,
                      const dbcopy_options *o, int *steps, swkdd_error *e)
{
    sqlite3_backup *b = sqlite3_backup_init(out, "main", in, "main");
    if (!b)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot start the copy: %s", dst,
                             sqlite3_errmsg(out));
    int per_step = o && o->pages_per_step > 0 ? o->pages_per_step : -1;
    int pause = o && o->sleep_ms > 0 ? o->sleep_ms : 0, busy = 0, n = 0, rc;
    for (;;) {
        rc = sqlite3_backup_step(b, per_step);
        n++;
        if (rc == SQLITE_DONE)
            break;
        if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) {
            if (++busy > BUSY_RETRIES)
                break;
            sqlite3_sleep(pause > 10 ? pause : 10);
            continue;
        }
        if (rc != SQLITE_OK)
            break;
        busy = 0;
        report_progress(o, b);
        if (pause)
            sqlite3_sleep(pause);
    }
    report_progress(o, b);
    int frc = sqlite3_backup_finish(b);
    if (steps)
        *steps = n;
    if (rc != SQLITE_DONE) {
        int side_src = (rc & 0xff) == SQLITE_NOTADB || (rc & 0xff) == SQLITE_CORRUPT;
        return sqlite_fail(NULL, rc, side_src ? src : dst, "copying the database", e);
    }
    return frc == SQLITE_OK ? 0 : sqlite_fail(out, frc, dst, "finishing the copy", e);
}

int dbcopy_snapshot(const char *src, const char *dst, const dbcopy_options *o, int *steps,
                    swkdd_error *e)
{
    if (dbcopy_exists(dst))
        return app_error_set(e, APP_ERR_STORAGE, "%s: already exists", dst);
    sqlite3 *in, *out = NULL;
    int64_t ignored;
    if (open_existing(src, 0, &in, e) < 0)
        return -1;
    /* The snapshot: one read transaction, opened by its first read, held to the end. */
    int rc = exec_sql(in, "BEGIN", src, e);
    if (rc == 0)
        rc = query_int64(in, "SELECT count(*) FROM sqlite_schema", &ignored, src, e);
    if (rc == 0) {
        int orc = sqlite3_open_v2(dst, &out, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                                 SQLITE_OPEN_EXRESCODE, NULL);
        if (orc != SQLITE_OK)
            rc = app_error_set(e, APP_ERR_STORAGE, "%s: cannot create: %s", dst,
                               out ? sqlite3_errmsg(out) : sqlite3_errstr(orc));
    }
    if (rc == 0)
        rc = copy_pages(in, out, src, dst, o, steps, e);
    /* The copy arrives in WAL mode (page 1 says so). A rollback-journal file is one
     * self-contained file that read-only openers leave alone (in WAL mode they would
     * create -wal/-shm beside a backup); the daemon switches it back when it opens it. */
    if (rc == 0)
        rc = exec_sql(out, "PRAGMA journal_mode=DELETE", dst, e);
    sqlite3_exec(in, "COMMIT", NULL, NULL, NULL); /* ends the read transaction */
    sqlite3_close(in);
    if (out && sqlite3_close(out) != SQLITE_OK && rc == 0)
        rc = app_error_set(e, APP_ERR_STORAGE, "%s: cannot close the copy", dst);
    if (rc < 0 && out)
        dbcopy_remove(dst);
    return rc;
}

/* The first row of a check that should answer nothing (or just "ok"). */
static int run_check(sqlite3 *db, const char *sql, int ok_is_clean, const char *path,
                     const char *what, swkdd_error *e)
{
    sqlite3_stmt *st;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc != SQLITE_OK)
        return sqlite_fail(db, rc, path, what, e);
    char first[160] = "";
    int rows = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (rows++ == 0) {
            int cols = sqlite3_column_count(st);
            for (int i = 0; i < cols; i++) {
                const unsigned char *t = sqlite3_column_text(st, i);
                size_t len = strlen(first);
                snprintf(first + len, sizeof first - len, "%s%s", i ? " " : "",
                         t ? (const char *)t : "NULL");
            }
        }
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return sqlite_fail(db, rc, path, what, e);
    int clean = rows == 0 || (ok_is_clean && rows == 1 && !strcmp(first, "ok"));
    if (clean)
        return 0;
    return app_error_set(e, SWKDD_ERR_PARSE, "%s: %s failed: %s%s", path, what, first,
                         rows > 1 ? " (and more)" : "");
}

int dbcopy_verify(const char *path, dbcopy_facts *facts, swkdd_error *e)
{
    sqlite3 *db;
    if (open_existing(path, 1, &db, e) < 0)
        return -1;
    int rc = run_check(db, "PRAGMA integrity_check(20)", 1, path, "integrity check", e);
    if (rc == 0)
        rc = run_check(db, "PRAGMA foreign_key_check", 0, path, "foreign key check", e);
    if (rc == 0)
        rc = read_facts(db, path, facts, e);
    if (sqlite3_close(db) != SQLITE_OK && rc == 0)
        rc = app_error_set(e, APP_ERR_STORAGE, "%s: cannot close", path);
    return rc;
}

int dbcopy_sync_file(const char *path, swkdd_error *e)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0 || fsync(fd) < 0) {
        int err = errno;
        if (fd >= 0)
            close(fd);
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot sync: %s", path, strerror(err));
    }
    close(fd);
    return 0;
}

int dbcopy_sync_dir_of(const char *path, swkdd_error *e)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == dir)
        dir[1] = 0;
    else
        *slash = 0;
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0 || fsync(fd) < 0) {
        int err = errno;
        if (fd >= 0)
            close(fd);
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot sync the directory: %s", dir,
                             strerror(err));
    }
    close(fd);
    return 0;
}
