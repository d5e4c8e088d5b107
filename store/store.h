/*
 * store.h — the SQLite database of skull records, descriptors, originals and jobs.
 *
 * One database file in WAL mode with foreign keys on. A store owns one writer
 * connection (callers serialise writes with store_writer_lock, which the registry holds
 * across a transaction and the matching index update) and a pool of reader connections
 * for concurrent reads. Every multi-row change runs inside store_begin/store_commit.
 * Functions return 0 (or a count / 1 for "found") on success and -1 with the error set.
 */
#ifndef SWKDD_STORE_H
#define SWKDD_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "record.h"
#include "swkdd.h"

typedef struct store store;
typedef struct store_conn store_conn;

enum { STORE_CREATE = 1, STORE_READONLY = 2 };

/* Opens (creating it with STORE_CREATE) and migrates the database to the schema this
 * binary embeds. Refuses a database whose schema is newer than the binary. */
store *store_open(const char *path, int flags, swkdd_error *e);
/* Checkpoints the WAL into the database file and closes every connection. */
void store_close(store *s);
int store_checkpoint(store *s, swkdd_error *e);
int store_schema_version(store *s);
const char *store_path(const store *s);

/* A reader connection from the pool (blocks while all are busy); give it back. */
store_conn *store_reader(store *s, swkdd_error *e);
void store_release(store *s, store_conn *c);
/* The writer connection, exclusively until unlock. */
store_conn *store_writer_lock(store *s);
void store_writer_unlock(store *s);

int store_begin(store_conn *c, swkdd_error *e); /* BEGIN IMMEDIATE */
int store_commit(store_conn *c, swkdd_error *e);
void store_rollback(store_conn *c);
/* Runs SQL text without results (tests, maintenance). */
int store_exec(store_conn *c, const char *sql, swkdd_error *e);
/* PRAGMA integrity_check; *ok = 1 when the answer is "ok". */
int store_integrity_check(store_conn *c, int *ok, swkdd_error *e);

/* Database-wide settings; get returns 1 found (value malloc'ed), 0 absent. */
int store_meta_get(store_conn *c, const char *key, char **value, swkdd_error *e);
int store_meta_set(store_conn *c, const char *key, const char *value, swkdd_error *e);

/* ---- skulls (store_skulls.c) ------------------------------------------------------ */

/* Inserts the record, its vectors and (if any) its original bytes; inside a transaction.
 * *pk receives the new row's key. A mesh SHA-256 already present fails with
 * APP_ERR_CONFLICT and its id in existing. */
int store_skull_insert(store_conn *c, const skull_new *r, int64_t *pk,
                       char existing[SKULL_ID_SIZE], swkdd_error *e);
/* 1 and the id when a record has this mesh SHA-256 / descriptor hash, 0 when none. */
int store_skull_by_mesh_sha(store_conn *c, const char *sha, char id[SKULL_ID_SIZE],
                            swkdd_error *e);
int store_skull_by_descriptor_sha(store_conn *c, const char *sha, char id[SKULL_ID_SIZE],
                                  swkdd_error *e);

enum { STORE_WITH_DESCRIPTOR = 1 };
/* 1 found (out filled; free with record_free), 0 no such id. */
/* The warnings a record's row says (its mesh statistics and sample count, swkdd.h
 * "Warnings"), read without the rest of the row: 1 found (*out a new array), 0 no such id. */
int store_skull_warnings(store_conn *c, const char *id, json_t **out, swkdd_error *e);
int store_skull_get(store_conn *c, const char *id, unsigned flags, skull_record *out,
                    swkdd_error *e);
/* The original bytes (malloc'ed): 1 found, 0 no such id; *size = 0 and *bytes NULL when
 * the record has no original. */
int store_skull_mesh(store_conn *c, const char *id, void **bytes, size_t *size,
                     swkdd_error *e);

typedef struct {
    const char *sex;          /* exact, NULL = any */
    const char *tag;          /* records carrying this tag */
    const char *label_prefix; /* label starts with (case-sensitive) */
    const char *population;
    const char *case_number;
} skull_filter;

/* Records after pk `after` (0 = from the start) in enrolment order, at most limit;
 * *next is the pk to continue from, 0 at the end. out is malloc'ed (free each with
 * record_free, then free()). */
int store_skull_list(store_conn *c, const skull_filter *f, int64_t after, int limit,
                     skull_record **out, int *count, int64_t *next, swkdd_error *e);
int store_skull_count(store_conn *c, const skull_filter *f, int64_t *count, swkdd_error *e);
/* The largest pk (0 when empty): an upper bound of the record count, in O(log n). */
int store_skull_max_pk(store_conn *c, int64_t *pk, swkdd_error *e);

/* Applies the fields set in patch; 1 updated (out, if not NULL, gets the new record),
 * 0 no such id. Inside a transaction. */
int store_skull_patch(store_conn *c, const char *id, const skull_meta *patch,
                      skull_record *out, swkdd_error *e);
/* 1 deleted (with vectors and original), 0 no such id. Inside a transaction. */
int store_skull_delete(store_conn *c, const char *id, swkdd_error *e);

/* Every record's index data in pk order: the four raw vectors (bins little-endian
 * doubles each, straight from SQLite's row buffer, so not necessarily aligned: copy them
 * with doubles_from_le), the metadata the search filters use, and the vertex count its
 * stats give (0 when they give none; the results' warnings). Returns the number of rows
 * or -1; a non-zero return of fn stops the scan with that error. */
typedef int (*store_scan_fn)(void *ctx, int64_t pk, const char *id, const skull_meta *meta,
                             size_t vertices, const void *le_vectors[SWKDD_VARIANT_COUNT],
                             int bins, swkdd_error *e);
int64_t store_skull_scan(store_conn *c, store_scan_fn fn, void *ctx, swkdd_error *e);
/* The same for the records with lo <= pk < hi (parallel loading). */
int64_t store_skull_scan_range(store_conn *c, int64_t lo, int64_t hi, store_scan_fn fn,
                               void *ctx, swkdd_error *e);
/* One record's raw vector of variant v (bins doubles) by pk, for the compact index's
 * exact rows: 1 read, 0 no such record, -1 error (also when it has another length). */
int store_skull_vector(store_conn *c, int64_t pk, swkdd_variant v, int bins, double *raw,
                       swkdd_error *e);

/* The upgrade from descriptor format 1: fills skull_vectors.spectrum, wherever it is
 * NULL, from the record's eigenvalues (swkdd_spectrum_vector). Inside the caller's
 * transaction; returns the number of rows filled or -1 (a row whose eigenvalues cannot
 * give a spectrum fails the upgrade, naming the record). */
int64_t store_spectrum_backfill(store_conn *c, int bins, swkdd_error *e);
/* The same upgrade's second half: every record says `version` (skulls.descriptor_version
 * and params.version), which reading its descriptor back checks. Inside the caller's
 * transaction; 0 or -1. */
int store_record_versions_set(store_conn *c, int version, swkdd_error *e);

/* Every record's params state holes, spectrum_mass and fairing, writing the values a record
 * without them holds (open, lumped: format 2's defaults; none: format 3's) where absent, so that a record read
 * back says its reading whatever the defaults are now. Inside the caller's transaction. */
int store_record_params_spell_out(store_conn *c, swkdd_error *e);

/* ---- a re-description (format 2 -> 3, schema 007; store_upgrade.c) -----------------
 * Every record is described again from its original into redescribe_staging, one row per
 * record in a statement of its own, then all rows move into the live tables in the
 * caller's transaction. `target` is the new parameters as every staged row's params
 * column holds them (params_to_json, compact). */
typedef struct {
    int64_t pk;
    char id[SKULL_ID_SIZE];
    int has_original;
    char *mesh_format; /* NULL when none */
} redescribe_todo;
/* Drops the staged rows made for other parameters than target, then lists the records
 * without a staged row (pk order) in *out (free with redescribe_todo_free), *n of them,
 * and *records, how many the database holds. 0 or -1. */
int store_redescribe_todo(store_conn *c, const char *target, redescribe_todo **out, int64_t *n,
                          int64_t *records, swkdd_error *e);
void redescribe_todo_free(redescribe_todo *t, int64_t n);
/* Stages record pk's new descriptor, its mesh stats (mesh_stats_to_json) and timings. */
int store_redescribe_stage(store_conn *c, int64_t pk, const swkdd_descriptor *d,
                           const json_t *stats, const json_t *timings, swkdd_error *e);
/* Inside the caller's transaction: moves every staged row into its record (descriptor
 * columns, vectors, eigenvalues) and empties the staging table. Fails, naming one, if a
 * record has no staged row. Returns the number of records moved or -1. */
int64_t store_redescribe_move(store_conn *c, swkdd_error *e);

/* ---- internals shared by the store_*.c files ------------------------------------- */
typedef struct sqlite3_stmt sqlite3_stmt;
/* A cached prepared statement of the connection (reset, bindings cleared). */
sqlite3_stmt *store_stmt(store_conn *c, int slot, const char *sql, swkdd_error *e);
int store_sqlite_error(store_conn *c, const char *what, swkdd_error *e);
enum { STORE_STMT_SLOTS = 48 };
/* The connection's handle, for statements built at run time (the audit filters). */
typedef struct sqlite3 sqlite3;
sqlite3 *store_sqlite_db(store_conn *c);
/* Column i of a row as a malloc'ed copy / parsed JSON, NULL for SQL NULL. *bad is set
 * when a value was there but could not be had (out of memory, or JSON this store did not
 * write): a row is never read with a field silently missing (a patch writes every
 * field back, a job entry runs with its manifest fields). */
char *store_column_dup(sqlite3_stmt *st, int i, int *bad);
json_t *store_column_json(sqlite3_stmt *st, int i, int *bad);

#endif
