/*
 * jobs.h — bulk enrolment jobs: archives of meshes enrolled in the background.
 *
 * A job is created from an uploaded archive (tar, tar.gz, zip) whose entries and
 * optional manifest are checked up front; the archive and one row per entry are stored
 * in SQLite in one transaction, then a runner thread feeds the entries to the compute
 * pool's background lane. Each entry's outcome is written in the same transaction as
 * the skull it enrols, so after a crash or restart the job resumes with exactly the
 * entries that are still pending.
 */
#ifndef SWKDD_JOBS_H
#define SWKDD_JOBS_H

#include "server.h"

job_runner *jobs_start(server *s, swkdd_error *e);
/* Stops after the entries in flight; running jobs stay "running" and resume at the
 * next start. */
void jobs_stop(job_runner *j);
int jobs_active(job_runner *j);

#endif
