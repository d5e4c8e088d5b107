/*
 * jobs_create.c — creating, reporting and cancelling bulk jobs (see jobs.h).
 *
 * Creation checks the whole archive before anything is stored: that it is an archive,
 * that no entry name is unsafe, that the entry count and the uncompressed size stay
 * within the limits (read, not trusted from headers), that the manifest parses and names
 * only files that exist. A rejected archive leaves nothing behind.
 *
 * A report shows the runner's pause (jobs_pause.c) over the stored status: a job waiting
 * for disk space is "paused", with why and since when, and no rate or ETA.
 */
#include "jobs.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "jobarchive.h"
#include "json_build.h"
#include "manifest.h"
#include "sha256.h"
#include "store_jobs.h"

typedef struct {
    job_entry_new *entries;
    char **names;
    int n, cap;
    char *manifest_text;
    size_t manifest_size;
    archive_item_kind manifest_kind;
} scan_ctx;

static void scan_free(scan_ctx *c)
{
    for (int i = 0; i < c->n; i++) {
        free(c->names[i]);
        json_decref(c->entries[i].metadata);
    }
    free(c->names);
    free(c->entries);
    free(c->manifest_text);
}

static int scan_entry(void *ctx, archive_item *it, swkdd_error *e)
{
    scan_ctx *c = ctx;
    char *bytes = NULL;
    size_t size = 0;
    if (it->kind == ITEM_IGNORED)
        return 0;
    if (it->kind != ITEM_MESH) {
        if (c->manifest_text)
            return app_error_set(e, SWKDD_ERR_PARSE, "the archive has two manifests");
        if (archive_item_read(it, &c->manifest_text, &c->manifest_size, e) < 0)
            return -1;
        c->manifest_kind = it->kind;
        return 0;
    }
    if (c->n == c->cap) {
        int cap = c->cap ? 2 * c->cap : 64;
        job_entry_new *en = realloc(c->entries, (size_t)cap * sizeof *en);
        char **nm = en ? realloc(c->names, (size_t)cap * sizeof *nm) : NULL;
        if (en)
            c->entries = en;
        if (nm)
            c->names = nm;
        if (!en || !nm)
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        c->cap = cap;
    }
    job_entry_new *en = &c->entries[c->n];
    memset(en, 0, sizeof *en);
    if (!(c->names[c->n] = strdup(it->name)))
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    en->seq = it->seq;
    en->name = c->names[c->n];
    en->status = "pending";
    c->n++;
    /* read it all: the uncompressed size is measured, not believed */
    if (archive_item_read(it, &bytes, &size, e) < 0) {
        if (e->code != SWKDD_ERR_LIMIT)
            return -1;
        en->status = "failed";
        en->error_code = "mesh_too_large";
        en->error_message = "the file is larger than the upload limit";
        size = it->size > 0 ? (size_t)it->size : 0;
    }
    en->size = (long long)size;
    free(bytes);
    return 0;
}

/* Each entry's metadata: defaults, then its manifest row, label defaulting to the
 * file's base name. */
static int entry_metadata(scan_ctx *c, manifest *m, const skull_meta *defaults, swkdd_error *e)
{
    for (int i = 0; i < c->n; i++) {
        skull_meta meta;
        if (meta_copy(&meta, defaults, e) < 0)
            return -1;
        manifest_row *row = m ? manifest_find(m, c->entries[i].name) : NULL;
        if (row && row->used) { /* one row, two entries: which skull is it? */
            meta_free(&meta);
            return app_error_set(e, SWKDD_ERR_PARSE, "the manifest row \"%.100s\" matches both "
                                 "\"%.100s\" and \"%.100s\" by base name; name each by its "
                                 "path in the archive", row->file,
                                 c->entries[row->used - 1].name, c->entries[i].name);
        }
        if (row) {
            row->used = i + 1;
            if (meta_apply(&meta, &row->meta, e) < 0) {
                meta_free(&meta);
                return -1;
            }
        }
        if (!(meta.set & META_LABEL)) {
            const char *base = strrchr(c->entries[i].name, '/');
            char label[256];
            snprintf(label, sizeof label, "%s", base ? base + 1 : c->entries[i].name);
            char *dot = strrchr(label, '.');
            if (dot && dot != label)
                *dot = 0;
            meta_set_text(&meta, "label", label, e);
        }
        int bad = 0;
        c->entries[i].metadata = json_object();
        meta_to_json(&meta, c->entries[i].metadata, 0, &bad);
        meta_free(&meta);
        if (!(c->entries[i].metadata = jb_done(c->entries[i].metadata, bad)))
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the entries' metadata)");
    }
    for (int i = 0; m && i < m->count; i++)
        if (!m->rows[i].used)
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "the manifest names \"%.100s\", which is not a mesh in the archive",
                                 m->rows[i].file);
    return 0;
}

static int insert_job(server *s, job_row *job, scan_ctx *c, const void *archive, size_t size,
                      registry_hook hook, void *hook_ctx, swkdd_error *e)
{
    store *st = registry_store(s->reg);
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = store_job_insert(w, job, c->entries, c->n, archive, size, e);
    if (rc == 0 && hook)
        rc = hook(w, hook_ctx, job->id, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    return rc;
}

int jobs_create(job_runner *j, const void *archive, size_t size, const char *name,
                const skull_meta *defaults, registry_hook hook, void *hook_ctx,
                char id[SKULL_ID_SIZE], swkdd_error *e)
{
    server *s = jobs_server(j);
    scan_ctx c;
    memset(&c, 0, sizeof c);
    job_row job;
    memset(&job, 0, sizeof job);
    archive_limits lim = {s->cfg.archive_max_entries, s->cfg.archive_max_bytes, s->cfg.max_upload};
    manifest m = {0};
    int have_manifest = 0, rc = archive_walk(archive, size, &lim, scan_entry, &c, job.archive_format, e);
    if (rc == 0 && c.manifest_text) {
        rc = c.manifest_kind == ITEM_MANIFEST_CSV
                 ? manifest_parse_csv(c.manifest_text, c.manifest_size, &m, e)
                 : manifest_parse_json(c.manifest_text, c.manifest_size, &s->cfg.json, &m, e);
        have_manifest = rc == 0;
    }
    if (rc == 0 && c.n == 0)
        rc = app_error_set(e, SWKDD_ERR_PARSE, "the archive holds no meshes (.obj, .ply, .stl, .off)");
    if (rc == 0)
        rc = entry_metadata(&c, have_manifest ? &m : NULL, defaults, e);
    if (rc == 0) {
        make_id("job_", job.id, sizeof job.id);
        snprintf(job.status, sizeof job.status, "queued");
        job.archive_name = (char *)name;
        job.archive_size = (int64_t)size;
        sha256_hex(archive, size, job.archive_sha256);
        job.manifest = have_manifest ? (char *)(c.manifest_kind == ITEM_MANIFEST_CSV ? "manifest.csv"
                                                                                   : "manifest.json")
                                     : NULL;
        job.total = c.n;
        now_iso8601(job.created_at);
        rc = insert_job(s, &job, &c, archive, size, hook, hook_ctx, e);
    }
    if (rc == 0) {
        snprintf(id, SKULL_ID_SIZE, "%s", job.id);
        log_event(s->log, LOG_INFO, "job created",
                  json_pack("{s:s, s:i, s:s}", "job", job.id, "total", job.total, "format",
                            job.archive_format));
        jobs_wake(j);
    }
    if (have_manifest)
        manifest_free(&m);
    scan_free(&c);
    return rc;
}

typedef struct {
    const char *id;
    int all;
    job_row job;
    int counts[JOB_NSTATES];
    json_t *entries;
    json_t *warnings; /* done entries with warnings, the first 100 */
    int warned;       /* how many in all */
} status_ctx;

static int read_status(store_conn *c, void *ctx, swkdd_error *e)
{
    status_ctx *s = ctx;
    int found = store_job_get(c, s->id, 0, &s->job, e);
    if (found <= 0)
        return found;
    if (store_job_counts(c, s->job.pk, s->counts, e) < 0 ||
        !(s->entries = store_job_entries_json(c, s->job.pk, !s->all, s->all ? 1000000 : 100, e)) ||
        !(s->warnings = store_job_warnings_json(c, s->job.pk, 100, &s->warned, e))) {
        json_decref(s->entries);
        s->entries = NULL;
        job_row_free(&s->job);
        return -1;
    }
    return 1;
}

static json_t *opt_text(const char *s)
{
    return s && *s ? json_string(s) : json_null();
}

/* Sets "status" (in place: the key keeps its position) and the paused_* fields of a
 * job's report; 1 when it is paused. */
static int pause_fields(job_runner *j, json_t *o, const char *id, const char *stored, int *bad)
{
    job_pause p;
    int active = !strcmp(stored, "queued") || !strcmp(stored, "running");
    int paused = active && job_pauses_get(jobs_pauses(j), id, &p);
    jb_set(o, "status", json_string(paused ? "paused" : stored), bad);
    jb_set(o, "paused_reason", paused ? json_string(p.reason) : json_null(), bad);
    jb_set(o, "paused_detail", paused ? json_string(p.detail) : json_null(), bad);
    jb_set(o, "paused_at", paused ? json_string(p.since) : json_null(), bad);
    return paused;
}

json_t *jobs_status(job_runner *j, const char *id, int all, swkdd_error *e)
{
    status_ctx s = {id, all, {0}, {0}, NULL, NULL, 0};
    int found = registry_read(jobs_server(j)->reg, read_status, &s, e);
    if (found <= 0) {
        if (!found)
            app_error_set(e, APP_ERR_NOT_FOUND, "no job with this id");
        return NULL;
    }
    double rate = 0;
    int running = jobs_progress(j, s.job.pk, &rate);
    int pending = s.counts[JOB_PENDING];
    json_t *o = json_pack("{s:s, s:s, s:i, s:i, s:i, s:i, s:i, s:i, s:i}", "id", s.job.id, "status",
                          s.job.status, "total", s.job.total, "done", s.counts[JOB_DONE],
                          "duplicates", s.counts[JOB_DUPLICATE], "failed", s.counts[JOB_FAILED],
                          "cancelled", s.counts[JOB_CANCELLED], "pending", pending, "processed",
                          s.job.total - pending - s.counts[JOB_CANCELLED]);
    int bad = 0;
    running = !pause_fields(j, o, s.job.id, s.job.status, &bad) && running; /* no ETA paused */
    jb_set(o, "rate_per_s", running && rate > 0 ? json_real(rate) : json_null(), &bad);
    jb_set(o, "eta_s", running && rate > 0 ? json_real(pending / rate) : json_null(), &bad);
    jb_set(o, "created_at", json_string(s.job.created_at), &bad);
    jb_set(o, "started_at", opt_text(s.job.started_at), &bad);
    jb_set(o, "finished_at", opt_text(s.job.finished_at), &bad);
    jb_set(o, "archive", json_pack("{s:o, s:s, s:I, s:s}", "name", opt_text(s.job.archive_name),
                                                "format", s.job.archive_format, "size",
                                                (json_int_t)s.job.archive_size, "sha256",
                                                s.job.archive_sha256), &bad);
    jb_set(o, "manifest", opt_text(s.job.manifest), &bad);
    jb_set(o, "error", opt_text(s.job.error), &bad);
    jb_set(o, all ? "entries" : "errors", s.entries, &bad);
    jb_set(o, "warned", json_integer(s.warned), &bad);
    jb_set(o, "warnings", s.warnings, &bad);
    job_row_free(&s.job);
    if (!(o = jb_done(o, bad)))
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (job report)");
    return o;
}

json_t *jobs_list(job_runner *j, int limit, swkdd_error *e)
{
    json_t *list = registry_job_list(jobs_server(j)->reg, limit, e);
    if (!list)
        return NULL;
    size_t i;
    json_t *row;
    int bad = 0;
    json_array_foreach(list, i, row) {
        const char *id = json_string_value(json_object_get(row, "id"));
        const char *status = json_string_value(json_object_get(row, "status"));
        char stored[16]; /* a copy: setting "status" frees the old string */
        snprintf(stored, sizeof stored, "%s", status ? status : "");
        pause_fields(j, row, id ? id : "", stored, &bad);
    }
    if (!(list = jb_done(list, bad)))
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (job list)");
    return list;
}

int jobs_cancel(job_runner *j, const char *id, registry_hook hook, void *hook_ctx,
                swkdd_error *e)
{
    store *st = registry_store(jobs_server(j)->reg);
    store_conn *w = store_writer_lock(st);
    job_row job;
    int rc = store_begin(w, e);
    int found = rc == 0 ? store_job_get(w, id, 0, &job, e) : -1;
    if (found == 0)
        rc = app_error_set(e, APP_ERR_NOT_FOUND, "no job with this id");
    else if (found < 0)
        rc = -1;
    if (found == 1) {
        if (!strcmp(job.status, "queued") || !strcmp(job.status, "running")) {
            if (store_job_cancel_pending(w, job.pk, e) < 0 ||
                store_job_set_status(w, job.pk, "cancelled", NULL, e) < 0)
                rc = -1;
            else
                jobs_halt_current(j, job.pk);
        }
        if (rc == 0 && hook && hook(w, hook_ctx, job.id, e) < 0)
            rc = -1;
        job_row_free(&job);
    }
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    if (rc == 0) /* a cancelled job waits for nothing */
        job_pauses_clear(jobs_pauses(j), id);
    return rc;
}
