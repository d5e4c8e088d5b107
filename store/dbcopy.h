/*
 * dbcopy.h — consistent copies of a live database file, and their verification.
 *
 * What `swkdd backup` and `swkdd restore` share. The copy uses SQLite's online backup
 * API in steps (so a running daemon keeps serving) while holding one read transaction
 * on the source for the whole copy: in WAL mode that pins a snapshot without blocking
 * the daemon's writer, so the copy is the database as of one instant and is never
 * restarted by the daemon's writes (a plain stepped backup restarts from page one after
 * every write made through another connection, and under steady enrolment might never
 * finish). The price is that the daemon's WAL cannot be checkpointed past the snapshot
 * until the copy ends, so it grows by whatever is written meanwhile.
 *
 * Error codes tell the commands which exit status to use: APP_ERR_NOT_FOUND,
 * SWKDD_ERR_FORMAT (not an SQLite database / not a swkdd database), SWKDD_ERR_PARSE
 * (integrity check failed) and SWKDD_ERR_MISMATCH (schema version) are bad input;
 * APP_ERR_STORAGE (cannot write, I/O) and the rest are failures.
 */
#ifndef SWKDD_DBCOPY_H
#define SWKDD_DBCOPY_H

#include <stdint.h>

#include "swkdd.h"

typedef struct {
    int pages_per_step; /* pages copied per step; <= 0 copies everything in one step */
    int sleep_ms;       /* pause between steps (lets the daemon's I/O through) */
    /* Called after every step with pages copied and total; may be NULL. */
    void (*progress)(void *ctx, int copied, int total);
    void *ctx;
} dbcopy_options;

/* What a database file holds, as far as backup and restore care. */
typedef struct {
    int schema_version; /* PRAGMA user_version */
    int is_swkdd;       /* has the skulls table */
    int64_t skulls;     /* records (when is_swkdd) */
    int64_t pages, page_size;
} dbcopy_facts;

/* A quick look at a database without a full check: it exists, is an SQLite database,
 * and its facts (schema version, record count). Opens it read-only. */
int dbcopy_inspect(const char *path, dbcopy_facts *facts, swkdd_error *e);

/* Copies the database at src as of one instant into a new file dst (which must not
 * exist; its directory must), in rollback-journal mode: one self-contained file. steps
 * counts the backup steps taken (may be NULL). On failure dst is removed. Never writes
 * to src. */
int dbcopy_snapshot(const char *src, const char *dst, const dbcopy_options *o, int *steps,
                    swkdd_error *e);

/* PRAGMA integrity_check and foreign_key_check on path, then its facts. Fails with
 * SWKDD_ERR_PARSE naming the first problem. */
int dbcopy_verify(const char *path, dbcopy_facts *facts, swkdd_error *e);

/* The newest schema version this binary knows (the last migration). */
int dbcopy_latest_schema(void);

/* fsync the file, and the directory holding path (so a rename in it is durable). */
int dbcopy_sync_file(const char *path, swkdd_error *e);
int dbcopy_sync_dir_of(const char *path, swkdd_error *e);

/* Removes path and its -wal, -shm and -journal files, ignoring the missing ones. */
void dbcopy_remove(const char *path);
/* Removes only the -wal, -shm and -journal files of path. */
void dbcopy_remove_sidecars(const char *path);

/* 1 when path exists (any type), 0 when not. */
int dbcopy_exists(const char *path);
/* 1 when a and b name the same existing file. */
int dbcopy_same_file(const char *a, const char *b);

#endif
