/*
 * jobs.h — bulk enrolment jobs: archives of meshes enrolled in the background.
 *
 * A job is created from an uploaded archive (tar, tar.gz, zip) whose entries and
 * optional manifest are checked up front (jobs_create.c); the archive and one row per
 * entry are stored in SQLite in one transaction. A runner thread (jobs.c) then feeds
 * the pending entries to the compute pool's background lane, one job at a time, oldest
 * first. Each entry's outcome is written in the same transaction as the skull it
 * enrols, so after a crash or restart the job resumes with exactly the entries that are
 * still pending, and reports exactly what was done.
 *
 * A job that cannot go on for lack of space is paused, not failed: the runner retries it
 * every few seconds, and the API reports it as "paused" with the reason over the stored
 * status "running" (jobs_pause.c) until one of its entries is recorded again.
 */
#ifndef SWKDD_JOBS_H
#define SWKDD_JOBS_H

#include "server.h"

/* Starts the runner; jobs left queued or running by a previous process resume. */
job_runner *jobs_start(server *s, swkdd_error *e);
/* Stops after the entries in flight; unfinished jobs stay "running" and resume at the
 * next start. NULL is accepted. */
void jobs_stop(job_runner *j);
int jobs_active(job_runner *j);

/* Checks the archive and creates the job; id receives its id. defaults: metadata for
 * every entry (a manifest row overrides it). hook (may be NULL) runs inside the
 * creating transaction with the new job's id (the audit row). */
int jobs_create(job_runner *j, const void *archive, size_t size, const char *name,
                const skull_meta *defaults, registry_hook hook, void *hook_ctx,
                char id[SKULL_ID_SIZE], swkdd_error *e);
/* The job as the API shows it (APP_ERR_NOT_FOUND when there is none). */
json_t *jobs_status(job_runner *j, const char *id, int all_entries, swkdd_error *e);
json_t *jobs_list(job_runner *j, int limit, swkdd_error *e);
/* Cancels a queued or running job (pending entries are not enrolled); hook (may be
 * NULL) runs inside its transaction when the job exists. */
int jobs_cancel(job_runner *j, const char *id, registry_hook hook, void *hook_ctx,
                swkdd_error *e);

/* ---- shared by jobs.c and jobs_create.c ---- */
server *jobs_server(job_runner *j);
void jobs_wake(job_runner *j);
/* A cancel of the job being run now stops its submission loop. */
void jobs_halt_current(job_runner *j, int64_t pk);
/* Progress of the job being run now: 1 when pk is the current job. */
int jobs_progress(job_runner *j, int64_t pk, double *rate_per_s);

/* ---- paused jobs, by job id (jobs_pause.c) ---- */
typedef struct {
    char reason[16];       /* "disk_full"; "storage_error" for any other failed write */
    char detail[200];      /* for a person */
    char since[TIME_SIZE]; /* when it stopped progressing */
} job_pause;
typedef struct job_pauses job_pauses;
job_pauses *job_pauses_new(void);
void job_pauses_free(job_pauses *p);
/* Pauses id (again); a job already paused keeps its `since`. */
/* 1 when the job was not paused before (the caller logs the pause once). */
int job_pauses_set(job_pauses *p, const char *id, const char *reason, const char *detail);
void job_pauses_clear(job_pauses *p, const char *id);
/* 1 when id is paused, *out (may be NULL) receiving why. NULL p: none is. */
int job_pauses_get(job_pauses *p, const char *id, job_pause *out);
int job_pauses_count(job_pauses *p);
/* The runner's table; NULL for NULL. */
job_pauses *jobs_pauses(job_runner *j);

#endif
