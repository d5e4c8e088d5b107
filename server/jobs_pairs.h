/*
 * jobs_pairs.h — a bulk job's meshes with the descriptors made for them elsewhere.
 *
 * An archive may carry, beside its meshes, `swkdd describe --out` files: entries named
 * <64 hex digits>.json anywhere in it (e.g. descriptors/<sha>.json). A mesh whose SHA-256
 * has one is enrolled with it instead of being described, after the checks of
 * enrol_import.h; the job's seeded random sample (the seed from the job's id, the share
 * from serve --verify-sample, at least one of the meshes that have a descriptor) is
 * described again and must agree. The descriptors are read when the job (re)starts,
 * before its entries are submitted, and stay in memory, read-only, until its entries are
 * done.
 */
#ifndef SWKDD_JOBS_PAIRS_H
#define SWKDD_JOBS_PAIRS_H

#include "jobarchive.h"
#include "registry.h"
#include "store_jobs.h"

typedef struct job_pairs job_pairs;

/* Reads the archive's descriptor entries and draws the sample over the entries' names
 * (reading and hashing the drawn meshes to learn which have a descriptor and are not in
 * reg yet).
 * *out stays NULL when the archive has none. -1 with the error (a descriptor entry that
 * is not JSON, out of memory): the job cannot run as it was sent. */
int job_pairs_load(registry *reg, const void *archive, size_t size, const archive_limits *limits,
                   const job_entry_row *rows, int nrows, const char *job_id, double rate,
                   job_pairs **out, swkdd_error *e);
void job_pairs_free(job_pairs *p);

/* The descriptor of entry seq (bytes with SHA-256 sha), checked: 0 with *d NULL when the
 * archive has none for it (describe it), 0 with *d (owned by the caller) and *origin, or
 * -1 with the error when it may not be taken. */
int job_pairs_take(const job_pairs *p, const registry *reg, int seq, const void *bytes,
                   size_t size, const char *sha, swkdd_format hint,
                   const swkdd_read_limits *limits, swkdd_descriptor **d, const char **origin,
                   swkdd_error *e);

#endif
