/*
 * jobs.c — the bulk-job runner (see jobs.h).
 *
 * One thread walks the current job's archive and hands each pending mesh entry to the
 * compute pool's background lane (which lets at most one entry per worker be in flight,
 * so interactive requests are never stuck behind an archive). A task computes the
 * descriptor and enrols the skull with its entry marked done in the same transaction;
 * duplicates and failures are recorded with their reason. Cancel and shutdown both
 * stop the submission loop; the entries already in flight finish and are recorded.
 *
 * A full disk is not the entry's fault: an entry that cannot be stored (or whose outcome
 * cannot be recorded) for lack of space stays pending, the run stops submitting, and the
 * job is retried every JOB_RETRY_SECONDS until there is room, so freeing space is all an
 * operator has to do. The same holds when the job's end cannot be recorded. While it
 * waits the job is marked paused (jobs_pause.c) so that the API does not call it
 * running; the mark goes as soon as one of its entries is recorded again, or it ends.
 */
#include "jobs.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "apperr.h"
#include "audit.h"
#include "enrol.h"
#include "jobs_pairs.h"
#include "sha256.h"
#include "jobarchive.h"
#include "routes.h"
#include "store_jobs.h"

#define JOB_RETRY_SECONDS 5

struct job_runner {
    server *srv;
    pthread_t thread;
    int started;
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
    int stopping, wakeups, inflight;
    atomic_int halt; /* stop submitting: shutdown or cancel of the current job */
    atomic_int out_of_space; /* the current run met a full disk: pause the job */
    atomic_int active;
    job_pauses *pauses;
    int64_t current;
    char current_id[SKULL_ID_SIZE]; /* "" until the current job is loaded */
    int processed; /* entries finished in this run of the current job */
    double run_started_ms;
};

typedef struct {
    job_runner *j;
    int64_t pk;
    int seq;
    char *name, *bytes;
    size_t size;
    skull_meta meta;
    const job_pairs *pairs; /* the archive's descriptors, or NULL */
} entry_task;

static void mark_paused(job_runner *j, const char *id, swkdd_error_code code, const char *why)
{
    char detail[sizeof ((job_pause *)0)->detail];
    if (code == APP_ERR_DISK_FULL)
        snprintf(detail, sizeof detail, "the disk holding the database is full: pending entries "
                 "wait, and the job is retried every %d s until space is freed", JOB_RETRY_SECONDS);
    else
        snprintf(detail, sizeof detail, "the database could not record the job's progress "
                 "(%.100s); retried every %d s", why ? why : "storage error", JOB_RETRY_SECONDS);
    const char *reason = code == APP_ERR_DISK_FULL ? "disk_full" : "storage_error";
    /* once per pause, wherever it starts (the start of a run, an entry, the end): the
     * retries every few seconds are not news */
    if (job_pauses_set(j->pauses, id, reason, detail))
        log_event(j->srv->log, LOG_WARN, "job paused",
                  json_pack("{s:s, s:s, s:s, s:i}", "job", id, "reason", reason, "detail", detail,
                            "retry_s", JOB_RETRY_SECONDS));
}

/* Entries in flight always belong to the current job. */
static void current_id(job_runner *j, char id[SKULL_ID_SIZE])
{
    pthread_mutex_lock(&j->lock);
    memcpy(id, j->current_id, SKULL_ID_SIZE);
    pthread_mutex_unlock(&j->lock);
}

/* The disk is full: leave the entry pending and stop this run; the runner retries. */
static void pause_for_space(job_runner *j)
{
    char id[SKULL_ID_SIZE];
    current_id(j, id);
    mark_paused(j, id, APP_ERR_DISK_FULL, NULL);
    atomic_store(&j->out_of_space, 1);
    atomic_store(&j->halt, 1);
}

/* An entry's outcome is stored: the job is progressing (again). Not while this run is
 * halting for a full disk: an entry that was already in flight when another ran out of
 * space does not end the pause, and end_run would only mark (and log) it again. */
static void entry_recorded(job_runner *j)
{
    char id[SKULL_ID_SIZE];
    current_id(j, id);
    if (!atomic_load(&j->out_of_space))
        job_pauses_clear(j->pauses, id);
}

/* Records an entry's outcome in its own transaction; 0 when it is stored. */
static int finish_entry(job_runner *j, int64_t pk, int seq, const char *status, const char *id,
                         const swkdd_error *err, double ms)
{
    server *s = j->srv;
    swkdd_error e = {0};
    store *st = registry_store(s->reg);
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, &e);
    if (rc == 0)
        rc = store_job_entry_finish(w, pk, seq, status, id, err ? app_error_code_name(err->code) : NULL,
                                    err ? err->text : NULL, ms, &e);
    if (rc == 0)
        rc = store_commit(w, &e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    if (rc < 0 && e.code == APP_ERR_DISK_FULL)
        pause_for_space(j); /* still pending: it runs again when there is room */
    if (rc < 0)
        log_event(s->log, LOG_ERROR, "job entry not recorded",
                  json_pack("{s:I, s:i, s:s}", "job", (json_int_t)pk, "seq", seq, "detail", e.text));
    else
        entry_recorded(j);
    return rc;
}

typedef struct {
    int64_t pk;
    int seq;
} done_hook_ctx;

static int done_hook(store_conn *c, void *ctx, const char *id, const enrol_facts *f,
                     swkdd_error *e)
{
    done_hook_ctx *h = ctx;
    if (store_job_entry_finish(c, h->pk, h->seq, "done", id, NULL, NULL, f->compute_ms, e) < 0)
        return -1;
    /* attributed to the job's creator */
    return audit_write_job_entry(c, h->pk, id, f->sha, f->warnings, f->origin, e);
}

/* 1 when the entry's outcome is stored, 0 when it stays pending (a full disk). */
static int enrol_entry(entry_task *t)
{
    server *s = t->j->srv;
    done_hook_ctx h = {t->pk, t->seq};
    char sha[65];
    swkdd_descriptor *given = NULL;
    const char *origin = NULL;
    swkdd_format hint = format_hint(t->name, NULL);
    if (t->pairs) {
        swkdd_error why = {0};
        sha256_hex(t->bytes, t->size, sha);
        if (job_pairs_take(t->pairs, s->reg, t->seq, t->bytes, t->size, sha, hint,
                           &s->cfg.limits, &given, &origin, &why) < 0)
            return finish_entry(t->j, t->pk, t->seq, "failed", NULL, &why, -1) == 0;
    }
    enrol_request rq = {"job", t->bytes, t->size, t->name, hint, &s->cfg.limits, &t->meta,
                        t->pairs ? sha : NULL, done_hook, &h, given, origin};
    enrol_result res;
    enrol_mesh(s->reg, &rq, &res);
    swkdd_descriptor_free(given);
    double ms = res.described ? res.compute_ms : -1;
    if (res.described)
        metrics_compute(s->metrics, 1, res.compute_ms / 1000.0, res.outcome != ENROL_REJECTED);
    int recorded = 1;
    if (res.outcome == ENROL_STORED)
        entry_recorded(t->j);
    else if (res.outcome == ENROL_DUPLICATE)
        recorded = finish_entry(t->j, t->pk, t->seq, "duplicate", res.id, NULL, ms) == 0;
    else if (res.outcome == ENROL_FAILED && res.error.code == APP_ERR_DISK_FULL) {
        pause_for_space(t->j);
        recorded = 0;
    } else
        recorded = finish_entry(t->j, t->pk, t->seq, "failed", NULL, &res.error, ms) == 0;
    enrol_result_free(&res);
    return recorded;
}

static void entry_run(void *arg)
{
    entry_task *t = arg;
    job_runner *j = t->j;
    int recorded = enrol_entry(t);
    free(t->name);
    free(t->bytes);
    meta_free(&t->meta);
    free(t);
    pthread_mutex_lock(&j->lock);
    j->inflight--;
    j->processed += recorded; /* the rate counts progress, not entries bounced by a full disk */
    pthread_cond_broadcast(&j->done);
    pthread_mutex_unlock(&j->lock);
}

typedef struct {
    job_runner *j;
    int64_t pk;
    job_entry_row *rows;
    int nrows;
    const job_pairs *pairs;
} walk_ctx;

static int submit_entry(void *ctx, archive_item *it, swkdd_error *e)
{
    walk_ctx *w = ctx;
    if (atomic_load(&w->j->halt))
        return 1;
    if (it->kind != ITEM_MESH || it->seq >= w->nrows || strcmp(w->rows[it->seq].status, "pending"))
        return 0;
    entry_task *t = calloc(1, sizeof *t);
    if (!t)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    *t = (entry_task){w->j, w->pk, it->seq, strdup(it->name), NULL, 0, {0}, w->pairs};
    swkdd_error re = {0};
    meta_init(&t->meta);
    if (w->rows[it->seq].metadata)
        meta_from_json(w->rows[it->seq].metadata, &t->meta, &re);
    if (archive_item_read(it, &t->bytes, &t->size, &re) < 0) {
        finish_entry(w->j, w->pk, it->seq, "failed", NULL, &re, -1);
        free(t->name);
        meta_free(&t->meta);
        free(t);
        return re.code == APP_ERR_TOO_LARGE ? -1 : 0;
    }
    pthread_mutex_lock(&w->j->lock);
    w->j->inflight++;
    pthread_mutex_unlock(&w->j->lock);
    if (pool_submit_background(w->j->srv->pool, entry_run, t, &w->j->halt) < 0) {
        pthread_mutex_lock(&w->j->lock);
        w->j->inflight--;
        pthread_mutex_unlock(&w->j->lock);
        free(t->name);
        free(t->bytes);
        meta_free(&t->meta);
        free(t);
        return 1;
    }
    return 0;
}

typedef struct {
    int64_t pk;
    job_row *job;
    job_entry_row **rows;
    int *nrows;
    void **archive;
    size_t *size;
} load_ctx;

static int load_job(store_conn *c, void *ctx, swkdd_error *e)
{
    load_ctx *l = ctx;
    int found = store_job_get(c, NULL, l->pk, l->job, e);
    if (found <= 0)
        return found;
    if (store_job_entries(c, l->pk, l->rows, l->nrows, e) < 0 ||
        store_job_archive(c, l->pk, l->archive, l->size, e) < 0) {
        job_row_free(l->job);
        return -1;
    }
    return 1;
}

static int set_status(server *s, int64_t pk, const char *status, const char *error, int drop,
                      swkdd_error *e)
{
    store *st = registry_store(s->reg);
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0 && error)
        rc = store_job_cancel_pending(w, pk, e) < 0 ? -1 : 0;
    int changed = 0;
    if (rc == 0)
        rc = (changed = store_job_set_status(w, pk, status, error, e)) < 0 ? -1 : 0;
    if (rc == 0 && drop) /* the archive is only needed to resume */
        rc = store_job_drop_archive(w, pk, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    return rc < 0 ? -1 : changed;
}

static void set_current(job_runner *j, int64_t pk)
{
    pthread_mutex_lock(&j->lock);
    j->current = pk;
    j->current_id[0] = 0;
    j->processed = 0;
    j->run_started_ms = wall_ms();
    if (!pk)
        atomic_store(&j->halt, j->stopping);
    pthread_mutex_unlock(&j->lock);
}

static void set_current_id(job_runner *j, const char *id)
{
    pthread_mutex_lock(&j->lock);
    snprintf(j->current_id, sizeof j->current_id, "%s", id);
    pthread_mutex_unlock(&j->lock);
}

static void wait_inflight(job_runner *j)
{
    pthread_mutex_lock(&j->lock);
    while (j->inflight > 0)
        pthread_cond_wait(&j->done, &j->lock);
    pthread_mutex_unlock(&j->lock);
}

/* Records the end of a run that got through its archive (failed with error when it could
 * not be read); 1 when that could not be written and the job is paused instead. */
static int finish_job(job_runner *j, const job_row *job, const char *error)
{
    server *s = j->srv;
    swkdd_error e = {0};
    const char *status = error ? "failed" : "done";
    int changed = set_status(s, job->pk, status, error, 1, &e);
    if (changed == 0) /* cancelled meanwhile */
        changed = set_status(s, job->pk, status = "cancelled", NULL, 1, &e);
    if (changed < 0) { /* run it again later */
        mark_paused(j, job->id, e.code, e.text);
        return 1;
    }
    job_pauses_clear(j->pauses, job->id);
    log_event(s->log, LOG_INFO, "job finished", json_pack("{s:s, s:s}", "job", job->id, "status", status));
    return 0;
}

/* After a run that was not stopped by shutdown: 1 when the job is paused. */
static int end_run(job_runner *j, const job_row *job, const char *error)
{
    int paused = atomic_exchange(&j->out_of_space, 0);
    if (paused) /* again: an entry recorded meanwhile may have cleared the mark */
        mark_paused(j, job->id, APP_ERR_DISK_FULL, NULL);
    else
        paused = finish_job(j, job, error);
    return paused;
}

/* Marks the job running, 1 to go on; else the run ends here: 0 when it has finished or
 * was cancelled, -1 when even that could not be written (it is paused and retried). */
static int start_run(job_runner *j, const job_row *job, swkdd_error *e)
{
    int started = set_status(j->srv, job->pk, "running", NULL, 0, e);
    if (started < 0)
        mark_paused(j, job->id, e->code, e->text);
    else if (started == 0)
        job_pauses_clear(j->pauses, job->id);
    else
        set_current_id(j, job->id);
    return started;
}

/* Runs one job to its end (or until shutdown); 1 when it paused for lack of space. */
static int run_job(job_runner *j, int64_t pk)
{
    server *s = j->srv;
    swkdd_error e = {0};
    job_row job;
    job_entry_row *rows = NULL;
    int nrows = 0;
    void *archive = NULL;
    size_t size = 0;
    load_ctx l = {pk, &job, &rows, &nrows, &archive, &size};
    set_current(j, pk); /* from here on a cancel halts this run */
    int found = registry_read(s->reg, load_job, &l, &e);
    if (found > 0 && job_pauses_get(j->pauses, job.id, NULL))
        log_event(s->log, LOG_INFO, "retrying a paused job", json_pack("{s:s}", "job", job.id));
    int started = found > 0 ? start_run(j, &job, &e) : 0;
    if (started != 1) {
        if (found > 0)
            job_row_free(&job);
        job_entries_free(rows, nrows);
        free(archive);
        set_current(j, 0);
        return started < 0;
    }
    log_event(s->log, LOG_INFO, "job running", json_pack("{s:s, s:i}", "job", job.id, "total", job.total));
    archive_limits lim = {s->cfg.archive_max_entries, s->cfg.archive_max_bytes, s->cfg.max_upload};
    job_pairs *pairs = NULL;
    int rc = archive ? job_pairs_load(s->reg, archive, size, &lim, rows, nrows, job.id,
                                      s->cfg.verify_sample, &pairs, &e)
                     : app_error_set(&e, APP_ERR_STORAGE, "the job's archive is missing");
    walk_ctx w = {j, pk, rows, nrows, pairs};
    if (rc == 0)
        rc = archive_walk(archive, size, &lim, submit_entry, &w, NULL, &e);
    wait_inflight(j);
    job_pairs_free(pairs);
    pthread_mutex_lock(&j->lock);
    int stopping = j->stopping;
    pthread_mutex_unlock(&j->lock);
    int paused = !stopping && end_run(j, &job, rc < 0 ? e.text : NULL);
    set_current(j, 0);
    job_row_free(&job);
    job_entries_free(rows, nrows);
    free(archive);
    return paused;
}

static void *runner(void *arg)
{
    job_runner *j = arg;
    for (;;) {
        int64_t *pks = NULL;
        int n = 0;
        swkdd_error e = {0};
        if (registry_active_jobs(j->srv->reg, &pks, &n, &e) < 0)
            log_event(j->srv->log, LOG_ERROR, "jobs: cannot list", json_pack("{s:s}", "detail", e.text));
        atomic_store(&j->active, n);
        int retry = 0;
        for (int i = 0; i < n; i++) {
            pthread_mutex_lock(&j->lock);
            int stop = j->stopping;
            pthread_mutex_unlock(&j->lock);
            if (stop)
                break;
            retry |= run_job(j, pks[i]);
            atomic_store(&j->active, n - i - 1);
        }
        free(pks);
        pthread_mutex_lock(&j->lock);
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_sec += JOB_RETRY_SECONDS;
        while (!j->stopping && !j->wakeups)
            if (!retry)
                pthread_cond_wait(&j->wake, &j->lock);
            else if (pthread_cond_timedwait(&j->wake, &j->lock, &until) == ETIMEDOUT)
                break; /* a paused job: look again */
        j->wakeups = 0;
        int stop = j->stopping;
        pthread_mutex_unlock(&j->lock);
        if (stop)
            return NULL;
    }
}

job_runner *jobs_start(server *s, swkdd_error *e)
{
    job_runner *j = calloc(1, sizeof *j);
    if (!j) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    j->srv = s;
    if (!(j->pauses = job_pauses_new())) {
        free(j);
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    pthread_mutex_init(&j->lock, NULL);
    pthread_cond_init(&j->wake, NULL);
    pthread_cond_init(&j->done, NULL);
    if (pthread_create(&j->thread, NULL, runner, j)) {
        app_error_set(e, SWKDD_ERR_NOMEM, "cannot start the job runner");
        jobs_stop(j);
        return NULL;
    }
    j->started = 1;
    return j;
}

void jobs_stop(job_runner *j)
{
    if (!j)
        return;
    pthread_mutex_lock(&j->lock);
    j->stopping = 1;
    atomic_store(&j->halt, 1);
    pthread_cond_broadcast(&j->wake);
    pthread_mutex_unlock(&j->lock);
    pool_wake_background(j->srv->pool);
    if (j->started)
        pthread_join(j->thread, NULL);
    pthread_mutex_destroy(&j->lock);
    pthread_cond_destroy(&j->wake);
    pthread_cond_destroy(&j->done);
    job_pauses_free(j->pauses);
    free(j);
}

int jobs_active(job_runner *j) { return j ? atomic_load(&j->active) : 0; }

job_pauses *jobs_pauses(job_runner *j) { return j ? j->pauses : NULL; }

void jobs_wake(job_runner *j)
{
    pthread_mutex_lock(&j->lock);
    j->wakeups++;
    atomic_fetch_add(&j->active, 1);
    pthread_cond_broadcast(&j->wake);
    pthread_mutex_unlock(&j->lock);
}

int jobs_progress(job_runner *j, int64_t pk, double *rate)
{
    pthread_mutex_lock(&j->lock);
    int current = j->current == pk;
    double secs = (wall_ms() - j->run_started_ms) / 1000.0;
    *rate = current && j->processed > 0 && secs > 0 ? j->processed / secs : 0;
    pthread_mutex_unlock(&j->lock);
    return current;
}

server *jobs_server(job_runner *j) { return j->srv; }

void jobs_halt_current(job_runner *j, int64_t pk)
{
    pthread_mutex_lock(&j->lock);
    if (j->current == pk) {
        atomic_store(&j->halt, 1);
        pthread_mutex_unlock(&j->lock);
        pool_wake_background(j->srv->pool);
        return;
    }
    pthread_mutex_unlock(&j->lock);
}
