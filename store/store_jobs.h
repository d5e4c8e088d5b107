/*
 * store_jobs.h — the jobs, job_entries and job_archives tables (schema 001).
 *
 * Part of the store (same connections and transactions, see store.h); kept in its own
 * header because only the bulk-job code uses it.
 */
#ifndef SWKDD_STORE_JOBS_H
#define SWKDD_STORE_JOBS_H

#include "store.h"

typedef struct {
    int64_t pk;
    char id[SKULL_ID_SIZE];
    char status[16];
    char *archive_name, *manifest, *error;
    char archive_format[32], archive_sha256[65];
    int64_t archive_size;
    int total;
    char created_at[TIME_SIZE], started_at[TIME_SIZE], finished_at[TIME_SIZE]; /* "" = not yet */
} job_row;

void job_row_free(job_row *j);

/* One entry as created: pending, or already failed (e.g. too large) with the error. */
typedef struct {
    int seq;
    const char *name;
    long long size;
    json_t *metadata;       /* borrowed; NULL = none */
    const char *status;     /* "pending" or "failed" */
    const char *error_code, *error_message;
} job_entry_new;

/* Inserts the job (j->pk filled), its entries and the archive; inside a transaction. */
int store_job_insert(store_conn *c, job_row *j, const job_entry_new *entries, int n,
                     const void *archive, size_t size, swkdd_error *e);
/* By id (pk 0) or by pk (id NULL): 1 found, 0 not. */
int store_job_get(store_conn *c, const char *id, int64_t pk, job_row *out, swkdd_error *e);

enum { JOB_PENDING, JOB_DONE, JOB_DUPLICATE, JOB_FAILED, JOB_CANCELLED, JOB_NSTATES };
extern const char *const JOB_ENTRY_STATES[JOB_NSTATES];
int store_job_counts(store_conn *c, int64_t pk, int counts[JOB_NSTATES], swkdd_error *e);
/* Entries as JSON [{seq, file, status, id, error: {code, message}, compute_ms, warnings}]
 * in archive order (warnings: those of the record a done entry enrolled); only the
 * failed ones when only_failed. */
json_t *store_job_entries_json(store_conn *c, int64_t pk, int only_failed, int limit,
                               swkdd_error *e);
/* The done entries whose record carries warnings (swkdd.h "Warnings"), the first `limit`
 * as [{seq, file, id, warnings}]; *count gets how many there are in all. */
json_t *store_job_warnings_json(store_conn *c, int64_t pk, int limit, int *count,
                                swkdd_error *e);
/* Jobs newest first, as summaries. */
json_t *store_job_list_json(store_conn *c, int limit, swkdd_error *e);

/* Status changes (set started_at / finished_at as they apply); returns 1 when the row
 * changed. Only a queued or running job changes (a job cancelled meanwhile stays
 * cancelled; setting "cancelled" again only stamps finished_at). */
int store_job_set_status(store_conn *c, int64_t pk, const char *status, const char *error,
                         swkdd_error *e);
int store_job_entry_finish(store_conn *c, int64_t pk, int seq, const char *status,
                           const char *skull_id, const char *code, const char *message,
                           double compute_ms, swkdd_error *e);
/* Pending entries become cancelled; returns how many. */
int store_job_cancel_pending(store_conn *c, int64_t pk, swkdd_error *e);

/* Jobs still to run (queued or running), oldest first; *pks malloc'ed. */
int store_job_active(store_conn *c, int64_t **pks, int *n, swkdd_error *e);

typedef struct {
    int seq;
    char status[16];
    char *name;
    json_t *metadata;
} job_entry_row;
int store_job_entries(store_conn *c, int64_t pk, job_entry_row **rows, int *n, swkdd_error *e);
void job_entries_free(job_entry_row *rows, int n);

int store_job_archive(store_conn *c, int64_t pk, void **bytes, size_t *size, swkdd_error *e);
int store_job_drop_archive(store_conn *c, int64_t pk, swkdd_error *e);

#endif
