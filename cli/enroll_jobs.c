/*
 * enroll_jobs.c — meshes with their descriptors to the daemon as bulk jobs (see
 * enroll_jobs.h).
 */
#include "enroll_jobs.h"

#include <archive.h>
#include <archive_entry.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "client.h"
#include "enroll_pairs.h"
#include "json_build.h"
#include "load.h"
#include "sha256.h"

#define BATCH_BYTES ((size_t)192 << 20) /* under the daemon's default 256 MB upload limit */

typedef struct {
    char *buf;
    size_t len, cap;
} out_buf;

static la_ssize_t to_memory(struct archive *a, void *ctx, const void *p, size_t n)
{
    (void)a;
    out_buf *o = ctx;
    if (o->len + n > o->cap) {
        size_t cap = (o->cap ? 2 * o->cap : (size_t)1 << 20) + n;
        char *b = realloc(o->buf, cap);
        if (!b)
            return -1;
        o->buf = b;
        o->cap = cap;
    }
    memcpy(o->buf + o->len, p, n);
    o->len += n;
    return (la_ssize_t)n;
}

static int add_entry(struct archive *a, const char *name, const void *bytes, size_t size)
{
    struct archive_entry *en = archive_entry_new();
    if (!en)
        return -1;
    archive_entry_set_pathname(en, name);
    archive_entry_set_perm(en, 0644);
    archive_entry_set_filetype(en, AE_IFREG);
    archive_entry_set_size(en, (la_int64_t)size);
    int rc = archive_write_header(a, en) == ARCHIVE_OK &&
                     (!size || archive_write_data(a, bytes, size) == (la_ssize_t)size)
                 ? 0 : -1;
    archive_entry_free(en);
    return rc;
}

typedef struct {
    const char *server, *dir;
    const enroll_job_file *files;
    int first, count;   /* the batch: files[first .. first + count) */
    char (*names)[96];  /* each file's entry name, "" when it was not sent */
    progress *prog;
    enroll_job_counts *counts;
} batch;

/* One file into the archive with its descriptor, or reported rejected (0) here. */
static int add_pair(batch *b, struct archive *a, json_t *manifest, int i, size_t *bytes_out)
{
    const enroll_job_file *f = &b->files[i];
    char *mesh = NULL, *desc = NULL, sha[65], dname[96], path[4096];
    size_t size = 0, dsize = 0;
    swkdd_error why = {0};
    b->names[i][0] = 0;
    if (cli_read_file(f->path, &mesh, &size, &why) < 0) {
        b->counts->rejected++;
        progress_file(b->prog, "rejected %s: %s", f->path, why.text);
        return 0;
    }
    sha256_hex(mesh, size, sha);
    enroll_pairs_path(b->dir, sha, path, sizeof path);
    if (cli_read_file(path, &desc, &dsize, &why) < 0) {
        b->counts->rejected++;
        progress_file(b->prog, "rejected %s: no descriptor %s for it", f->path, path);
        free(mesh);
        return 0;
    }
    const char *base = strrchr(f->path, '/');
    snprintf(b->names[i], sizeof b->names[i], "meshes/%d/%.60s", i, base ? base + 1 : f->path);
    snprintf(dname, sizeof dname, "descriptors/%s.json", sha);
    json_t *row = json_pack("{s:s}", "file", b->names[i]);
    int bad = !row;
    meta_to_json(f->meta, row, 0, &bad);
    int rc = bad || json_array_append_new(manifest, row) ? -1 : 0;
    if (bad && row)
        json_decref(row);
    if (rc == 0)
        rc = add_entry(a, b->names[i], mesh, size) < 0 || add_entry(a, dname, desc, dsize) < 0 ? -1 : 0;
    *bytes_out += size;
    free(mesh);
    free(desc);
    return rc;
}

/* The batch's archive; *sent = how many files went into it. NULL when out of memory. */
static char *build_archive(batch *b, size_t *len, int *sent)
{
    out_buf o = {0};
    struct archive *a = archive_write_new();
    json_t *manifest = json_array();
    size_t bytes = 0;
    int rc = a && manifest ? 0 : -1;
    if (rc == 0 && (archive_write_set_format_pax_restricted(a) != ARCHIVE_OK ||
                    archive_write_open(a, &o, NULL, to_memory, NULL) != ARCHIVE_OK))
        rc = -1;
    *sent = 0;
    for (int i = b->first; rc == 0 && i < b->first + b->count; i++) {
        rc = add_pair(b, a, manifest, i, &bytes);
        *sent += rc == 0 && b->names[i][0];
    }
    char *text = rc == 0 ? jb_dumps(manifest, JSON_COMPACT) : NULL;
    if (rc == 0 && (!text || add_entry(a, "manifest.json", text, strlen(text)) < 0))
        rc = -1;
    if (a && (archive_write_close(a) != ARCHIVE_OK))
        rc = -1;
    archive_write_free(a);
    free(text);
    json_decref(manifest);
    if (rc < 0) {
        free(o.buf);
        return NULL;
    }
    *len = o.len;
    return o.buf;
}

static int local_index(const batch *b, const char *name)
{
    for (int i = b->first; name && i < b->first + b->count; i++)
        if (!strcmp(b->names[i], name))
            return i;
    return -1;
}

/* Each entry's outcome under its local file name. */
static void report_entries(batch *b, const json_t *job)
{
    size_t k;
    json_t *en;
    json_array_foreach(json_object_get(job, "entries"), k, en) {
        int i = local_index(b, json_string_value(json_object_get(en, "file")));
        const char *st = json_string_value(json_object_get(en, "status")) ?: "?";
        const char *id = json_string_value(json_object_get(en, "id")) ?: "?";
        const char *msg = json_string_value(json_object_get(json_object_get(en, "error"), "message"));
        const char *path = i >= 0 ? b->files[i].path : "?";
        if (!strcmp(st, "done")) {
            b->counts->ok++;
            progress_file(b->prog, "enrolled %s as %s (descriptor imported)", path, id);
        } else if (!strcmp(st, "duplicate")) {
            b->counts->duplicate++;
            progress_file(b->prog, "duplicate %s: already enrolled as %s", path, id);
        } else {
            b->counts->rejected++;
            progress_file(b->prog, "rejected %s: %s", path, msg ? msg : st);
        }
    }
}

/* Follows the job until it ends; its final state (new reference), or NULL. */
static json_t *follow(const char *server, const char *id, swkdd_error *e)
{
    char path[128];
    snprintf(path, sizeof path, "/v1/jobs/%s?entries=all", id);
    for (;;) {
        client_response r;
        if (client_get(server, path, &r, e) < 0)
            return NULL;
        const char *st = json_string_value(json_object_get(r.body, "status"));
        if (r.status != 200 || !st) {
            char msg[200];
            client_error_text(&r, msg, sizeof msg);
            client_response_free(&r);
            app_error_set(e, APP_ERR_UNAVAILABLE, "job %s: %s", id, msg);
            return NULL;
        }
        if (!strcmp(st, "done") || !strcmp(st, "failed") || !strcmp(st, "cancelled")) {
            json_t *job = json_incref(r.body);
            client_response_free(&r);
            return job;
        }
        client_response_free(&r);
        sleep(1);
    }
}

static int send_batch(batch *b, swkdd_error *e)
{
    size_t len = 0;
    int sent = 0;
    char *tar = build_archive(b, &len, &sent);
    if (!tar)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory building a batch");
    if (!sent) {
        free(tar);
        return 0;
    }
    client_response r;
    int rc = client_post(b->server, "/v1/jobs?name=descriptors.tar", "application/x-tar", tar,
                         len, &r, e);
    free(tar);
    if (rc < 0)
        return -1;
    const char *id = json_string_value(json_object_get(r.body, "id"));
    char jid[64] = "";
    if (r.status == 202 && id)
        snprintf(jid, sizeof jid, "%s", id);
    else {
        char msg[200];
        client_error_text(&r, msg, sizeof msg);
        app_error_set(e, APP_ERR_UNAVAILABLE, "the daemon refused a batch: %s", msg);
    }
    client_response_free(&r);
    if (!jid[0])
        return -1;
    fprintf(stderr, "swkdd: job %s: %d meshes with their descriptors\n", jid, sent);
    json_t *job = follow(b->server, jid, e);
    if (!job)
        return -1;
    report_entries(b, job);
    json_decref(job);
    return 0;
}

int enroll_jobs_run(const char *server, const char *dir, const enroll_job_file *files, int n,
                    progress *prog, enroll_job_counts *counts, swkdd_error *e)
{
    char (*names)[96] = calloc(n ? (size_t)n : 1, sizeof *names);
    if (!names)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    int rc = 0;
    for (int first = 0; rc == 0 && first < n;) {
        size_t bytes = 0;
        int count = 0;
        while (first + count < n && (count == 0 || bytes < BATCH_BYTES) && count < 5000) {
            FILE *f = fopen(files[first + count].path, "rb");
            if (f && fseek(f, 0, SEEK_END) == 0) {
                long s = ftell(f);
                bytes += s > 0 ? (size_t)s : 0;
            }
            if (f)
                fclose(f);
            count++;
        }
        batch b = {server, dir, files, first, count, names, prog, counts};
        rc = send_batch(&b, e);
        first += count;
    }
    free(names);
    return rc;
}
