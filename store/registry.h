/*
 * registry.h — the skull records as one consistent whole: store + search index.
 *
 * Every write goes through here: under the store's writer lock it runs the transaction
 * and then updates the index, so the index always reflects committed rows in commit
 * order. The registry also owns the database's descriptor parameters (kept in the meta
 * table on first use), so every record of a database is comparable with every other.
 * Used by the daemon and by `swkdd enroll/search --db`.
 */
#ifndef SWKDD_REGISTRY_H
#define SWKDD_REGISTRY_H

#include "apikeys.h"
#include "audit.h"
#include "index.h"
#include "record.h"
#include "store.h"
#include "store_jobs.h"
#include "store_previews.h"

typedef struct registry registry;

/* Opens the database. params: the parameters for a new database (NULL = defaults); an
 * existing database keeps its own. The index is empty until registry_load. */
registry *registry_open(const char *path, int store_flags, const swkdd_params *params,
                        swkdd_error *e);
void registry_close(registry *g);
/* Loads every record into the index; returns the count. Refused while a re-description
 * is pending (registry_upgrade first). */
int64_t registry_load(registry *g, swkdd_error *e);

/* ---- moving a database to a new descriptor format (registry_upgrade.c) ----
 * A database of an older format whose defaults changed (format 2 -> 3) needs every record
 * described again from its original. registry_open notices (and, read-only, refuses);
 * registry_upgrade does it: it describes each record into a staging table (resumable: a
 * stopped upgrade goes on where it was), then moves them all in, with the new parameters
 * and an audit row, in one transaction. Until then the live records are untouched. When
 * a record cannot be described again (enrolled from a descriptor alone, or its original
 * no longer reads) nothing moves: the database stays on its parameters, consistent, the
 * result names the records, and the next registry_upgrade tries again. */
typedef struct {
    int threads;                     /* describing in parallel (>= 1) */
    const swkdd_read_limits *limits; /* for reading the originals; NULL = defaults */
    const char *who;                 /* the audit row's key_name */
    void (*progress)(void *ctx, int64_t done, int64_t total); /* may be NULL */
    void *progress_ctx;
} registry_upgrade_opts;

typedef struct {
    int64_t records;      /* the database's records */
    int64_t redescribed;  /* moved onto new descriptors (all of them, or 0) */
    int64_t blocked;      /* records that could not be described again */
    char from[160], to[160]; /* the formats, old and new ("format 4: holes=capped ...") */
    char message[1024];   /* what happened, naming up to 8 blocking records */
} registry_upgrade_result;

/* 1 when registry_upgrade has work to do. */
int registry_upgrade_pending(const registry *g);
/* Does the pending re-description (nothing when none): 0 done or blocked (see result),
 * -1 on a storage failure (nothing moved; the staged rows stay for the next attempt). */
int registry_upgrade(registry *g, const registry_upgrade_opts *o, registry_upgrade_result *out,
                     swkdd_error *e);

store *registry_store(registry *g);
skull_index *registry_index(registry *g);
const swkdd_params *registry_params(const registry *g);
/* How many record writes (enrolments, patches, deletions, re-descriptions) have committed
 * since the registry was opened: a reader that saw the same number saw the same records,
 * so a watcher can skip reading them again. */
unsigned long registry_changes(registry *g);

/* Whether a descriptor can join this database (format version and parameters). */
int registry_check_descriptor(const registry *g, const swkdd_descriptor *d, swkdd_error *e);

/* Called inside the write's transaction, after the change and before COMMIT (to mark a
 * bulk-job entry done, to write the audit row); a failure rolls the change back. */
typedef int (*registry_hook)(store_conn *c, void *ctx, const char *id, swkdd_error *e);

/* Stores a new record (descriptor checked against the database's parameters) and adds it
 * to the index. A duplicate mesh fails with APP_ERR_CONFLICT and its id in existing. */
int registry_enrol(registry *g, const skull_new *r, registry_hook hook, void *hook_ctx,
                   char existing[SKULL_ID_SIZE], swkdd_error *e);
/* 1 done, 0 no such id; the hook (may be NULL) runs only when the record exists. */
int registry_patch(registry *g, const char *id, const skull_meta *patch, skull_record *out,
                   registry_hook hook, void *hook_ctx, swkdd_error *e);
int registry_delete(registry *g, const char *id, registry_hook hook, void *hook_ctx,
                    swkdd_error *e);
/* A mesh-SHA-256 or descriptor-hash lookup (1 found). */
int registry_find_mesh(registry *g, const char *sha, char id[SKULL_ID_SIZE], swkdd_error *e);
int registry_find_descriptor(registry *g, const swkdd_descriptor *d, char id[SKULL_ID_SIZE],
                             swkdd_error *e);
/* Runs a function with a reader connection: for reads of several statements that must
 * see one state (a job with its entries); one read is one of the typed reads below. */
int registry_read(registry *g, int (*fn)(store_conn *c, void *ctx, swkdd_error *e), void *ctx,
                  swkdd_error *e);

/* ---- typed reads (registry_reads.c), each on a reader connection of its own ---- */
/* 1 found (out filled; free with record_free), 0 no such id. */
int registry_get_record(registry *g, const char *id, unsigned flags, skull_record *out,
                        swkdd_error *e);
/* A record's stored warnings alone (store_skull_warnings): 1 found, 0 no such id. */
int registry_get_warnings(registry *g, const char *id, json_t **out, swkdd_error *e);
/* A record with its original: 1 found (rec filled, *bytes malloc'ed, NULL when it was
 * enrolled from a descriptor), 0 no such id (rec not filled). */
int registry_get_original(registry *g, const char *id, skull_record *rec, void **bytes,
                          size_t *size, swkdd_error *e);
/* A page of records (store_skull_list) and how many pass the filter in all. */
int registry_list(registry *g, const skull_filter *f, int64_t after, int limit,
                  skull_record **out, int *count, int64_t *next, int64_t *total, swkdd_error *e);
/* A cached preview blob (store_preview_get): 1 found, 0 not cached. */
int registry_get_preview(registry *g, const char *id, int which, void **bytes, size_t *size,
                         swkdd_error *e);
int registry_verify_key(registry *g, const char *key, api_key_info *out, swkdd_error *e);
int registry_count_keys(registry *g, int64_t *n, swkdd_error *e);
int registry_list_keys(registry *g, api_key_info **out, int *n, swkdd_error *e);
json_t *registry_audit_query(registry *g, const audit_filter *f, int64_t *next, swkdd_error *e);
/* The newest jobs (store_job_list_json) and the pks of the unfinished ones, oldest first
 * (store_job_active). */
json_t *registry_job_list(registry *g, int limit, swkdd_error *e);
int registry_active_jobs(registry *g, int64_t **pks, int *n, swkdd_error *e);

#endif
