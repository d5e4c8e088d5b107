/*
 * enroll_jobs.h — `swkdd enroll --descriptors DIR --server URL`: meshes and the
 * descriptors made for them sent to the daemon as bulk jobs (server/jobs_pairs.h), so the
 * daemon checks each batch and describes its own random sample of it again.
 *
 * Each batch is one tar archive (meshes as meshes/<n>/<name>, their descriptors as
 * descriptors/<sha256>.json, the metadata as manifest.json) of at most BATCH_BYTES of
 * meshes; each is created (POST /v1/jobs) and followed (GET /v1/jobs/{id}) until it
 * ends, and every entry's outcome is reported under its local file name.
 */
#ifndef SWKDD_ENROLL_JOBS_H
#define SWKDD_ENROLL_JOBS_H

#include "progress.h"
#include "record.h"

typedef struct {
    const char *path;
    const skull_meta *meta;
} enroll_job_file;

typedef struct {
    int ok, duplicate, rejected, failed;
} enroll_job_counts;

/* Sends the files in batches; the counts are added to *counts. -1 when the daemon could
 * not be reached or refused a batch (the error says why); files already reported stay so. */
int enroll_jobs_run(const char *server, const char *dir, const enroll_job_file *files, int n,
                    progress *prog, enroll_job_counts *counts, swkdd_error *e);

#endif
