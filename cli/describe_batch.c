/*
 * describe_batch.c — one shard of a collection described into a folder (see
 * describe_batch.h).
 */
#include "describe_batch.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "apperr.h"
#include "commands.h"
#include "descriptor_json.h"
#include "ids_time.h"
#include "json_build.h"
#include "load.h"
#include "record.h"
#include "sha256.h"
#include "threads.h"

typedef struct {
    char *file, *code, *message;
} failure;

typedef struct {
    const describe_batch_opts *o;
    const mesh_list *all;
    char *params_text; /* this run's parameters, for recognising finished outputs */
    atomic_int next;   /* the next position of the list to look at */
    atomic_int described, skipped, write_errors;
    pthread_mutex_t lock; /* failures and the log lines */
    failure *failures;
    int nfailures, capfailures;
} batch;

static int parse_count(const char *s, long *out)
{
    char *end;
    errno = 0;
    long v = s && *s ? strtol(s, &end, 10) : -1;
    if (!s || !*s || errno || *end || v < 0 || v > 1000000000)
        return -1;
    *out = v;
    return 0;
}

int describe_batch_shard(const char *spec, int *shard, int *shards, swkdd_error *e)
{
    long i = 0, n = 1;
    if (spec) {
        const char *slash = strchr(spec, '/');
        char first[32];
        if (!slash || slash - spec >= (long)sizeof first)
            return app_error_set(e, SWKDD_ERR_USAGE, "--shard %s: give I/N, e.g. 0/8", spec);
        snprintf(first, sizeof first, "%.*s", (int)(slash - spec), spec);
        if (parse_count(first, &i) < 0 || parse_count(slash + 1, &n) < 0 || n < 1 || i >= n)
            return app_error_set(e, SWKDD_ERR_USAGE,
                                 "--shard %s: give I/N with 0 <= I < N, e.g. 0/8", spec);
    } else if (getenv("SLURM_ARRAY_TASK_ID")) {
        long id, min = 0, step = 1;
        const char *smin = getenv("SLURM_ARRAY_TASK_MIN"), *sstep = getenv("SLURM_ARRAY_TASK_STEP");
        if (parse_count(getenv("SLURM_ARRAY_TASK_ID"), &id) < 0 ||
            parse_count(getenv("SLURM_ARRAY_TASK_COUNT"), &n) < 0 || n < 1 ||
            (smin && parse_count(smin, &min) < 0) || (sstep && parse_count(sstep, &step) < 0) ||
            step < 1)
            return app_error_set(e, SWKDD_ERR_USAGE, "SLURM_ARRAY_TASK_ID/_COUNT/_MIN/_STEP: "
                                 "not the numbers of an array task");
        i = id - min;
        if (i < 0 || i % step || (i /= step) >= n)
            return app_error_set(e, SWKDD_ERR_USAGE,
                                 "array task %ld is not one of %ld tasks from %ld in steps of "
                                 "%ld; submit a range (sbatch --array=A-B[:S]) or give --shard",
                                 id, n, min, step);
    }
    *shard = (int)i;
    *shards = (int)n;
    return 0;
}

/* Writes text to dir/name through dir/tmp_name: written, fsync'ed, renamed, and the folder
 * fsync'ed, so that after a crash the name holds the whole text or is absent. */
static int write_atomic(const char *dir, const char *name, const char *tmp_name,
                        const char *text, size_t len, swkdd_error *e)
{
    char final[4096], tmp[4096];
    snprintf(final, sizeof final, "%s/%s", dir, name);
    snprintf(tmp, sizeof tmp, "%s/%s", dir, tmp_name);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot create: %s", tmp, strerror(errno));
    size_t done = 0;
    while (done < len) {
        ssize_t w = write(fd, text + done, len - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            break;
        done += (size_t)w;
    }
    int err = done < len ? errno : fsync(fd) < 0 ? errno : 0;
    if (close(fd) < 0 && !err)
        err = errno;
    if (!err && rename(tmp, final) < 0)
        err = errno;
    if (err) {
        unlink(tmp);
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot write: %s", final, strerror(err));
    }
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    return 0;
}

/* 1 when DIR/<sha>.json is a whole descriptor of that mesh with this run's parameters. */
static int output_done(batch *b, const char *path, const char *sha)
{
    json_t *o = json_load_file(path, 0, NULL);
    if (!o)
        return 0;
    swkdd_error ignored = {0};
    swkdd_descriptor *d = NULL;
    const char *named = json_string_value(json_object_get(o, "mesh_sha256"));
    if (named && !strcmp(named, sha))
        d = descriptor_from_json(o, &ignored);
    char *p = d ? params_text(swkdd_descriptor_params(d), swkdd_descriptor_version(d)) : NULL;
    int done = p && b->params_text && !strcmp(p, b->params_text);
    free(p);
    swkdd_descriptor_free(d);
    json_decref(o);
    return done;
}

/* One line through the lock, flushed: the log a test or a person counts. */
static void log_line(batch *b, const char *verb, const char *path, const char *detail)
{
    pthread_mutex_lock(&b->lock);
    printf("%s %s%s%s\n", verb, path, detail ? ": " : "", detail ? detail : "");
    fflush(stdout);
    pthread_mutex_unlock(&b->lock);
}

static void add_failure(batch *b, const char *file, const swkdd_error *e)
{
    log_line(b, "failed", file, e->text);
    pthread_mutex_lock(&b->lock);
    if (b->nfailures == b->capfailures) {
        int cap = b->capfailures ? 2 * b->capfailures : 16;
        failure *f = realloc(b->failures, (size_t)cap * sizeof *f);
        if (f) {
            b->failures = f;
            b->capfailures = cap;
        }
    }
    failure *f = b->nfailures < b->capfailures ? &b->failures[b->nfailures] : NULL;
    if (f && (f->file = strdup(file)) && (f->code = strdup(app_error_code_name(e->code))) &&
        (f->message = strdup(e->text)))
        b->nfailures++;
    else if (f) {
        free(f->file);
        free(f->code);
        atomic_fetch_add(&b->write_errors, 1); /* the list would miss it: say so by status */
    } else {
        atomic_fetch_add(&b->write_errors, 1);
    }
    pthread_mutex_unlock(&b->lock);
}

/* The descriptor file's text for a described mesh; NULL when out of memory. */
static char *descriptor_text(const swkdd_descriptor *d, const char *path, const char *sha,
                             size_t size, double read_ms)
{
    json_t *o = descriptor_to_json(d, path, swkdd_format_name(swkdd_descriptor_source_format(d)),
                                   read_ms);
    int bad = !o;
    jb_set(o, "mesh_sha256", json_string(sha), &bad);
    jb_set(o, "mesh_size", json_integer((json_int_t)size), &bad);
    o = jb_done(o, bad);
    char *text = o ? jb_dumps(o, JSON_REAL_PRECISION(17)) : NULL;
    json_decref(o);
    return text;
}

static void describe_one(batch *b, const char *path)
{
    char *bytes = NULL, sha[65], name[80], tmp_name[96], out[4096];
    size_t size = 0;
    swkdd_error e = {0};
    double t0 = wall_ms();
    if (cli_read_file(path, &bytes, &size, &e) < 0) {
        add_failure(b, path, &e);
        return;
    }
    double read_ms = wall_ms() - t0;
    sha256_hex(bytes, size, sha);
    snprintf(name, sizeof name, "%s.json", sha);
    snprintf(tmp_name, sizeof tmp_name, ".%s.json.%d.tmp", sha, b->o->shard);
    snprintf(out, sizeof out, "%s/%s", b->o->out_dir, name);
    if (output_done(b, out, sha)) {
        atomic_fetch_add(&b->skipped, 1);
        log_line(b, "skipped", path, out);
        free(bytes);
        return;
    }
    swkdd_descriptor *d = swkdd_describe_bytes(bytes, size, swkdd_format_from_name(path), NULL,
                                               &b->o->params, &e);
    free(bytes);
    if (!d) {
        add_failure(b, path, &e);
        return;
    }
    char *text = descriptor_text(d, path, sha, size, read_ms);
    swkdd_descriptor_free(d);
    if (!text) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory writing the descriptor");
        add_failure(b, path, &e);
    } else if (write_atomic(b->o->out_dir, name, tmp_name, text, strlen(text), &e) < 0) {
        atomic_fetch_add(&b->write_errors, 1);
        log_line(b, "failed", path, e.text);
    } else {
        atomic_fetch_add(&b->described, 1);
        log_line(b, "described", path, out);
    }
    free(text);
}

static void *worker(void *arg)
{
    batch *b = arg;
    compute_thread_init();
    for (;;) {
        int i = atomic_fetch_add(&b->next, 1);
        long pos = (long)i * b->o->shards + b->o->shard;
        if (pos >= b->all->n)
            return NULL;
        describe_one(b, b->all->paths[pos]);
    }
}

/* A TSV field: tabs and line breaks would split the row, so they become spaces. */
static void tsv_field(FILE *f, const char *s)
{
    for (; *s; s++)
        fputc(*s == '\t' || *s == '\n' || *s == '\r' ? ' ' : *s, f);
}

static int cmp_failures(const void *a, const void *b)
{
    return strcmp(((const failure *)a)->file, ((const failure *)b)->file);
}

/* DIR/failures-<I>.tsv: a header and one row per failure, sorted by file. */
static int write_failures(batch *b, swkdd_error *e)
{
    char *text = NULL, name[64], tmp_name[80];
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    if (!f)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory writing the failure list");
    if (b->nfailures)
        qsort(b->failures, (size_t)b->nfailures, sizeof *b->failures, cmp_failures);
    fputs("file\terror\tmessage\n", f);
    for (int i = 0; i < b->nfailures; i++) {
        tsv_field(f, b->failures[i].file);
        fputc('\t', f);
        tsv_field(f, b->failures[i].code);
        fputc('\t', f);
        tsv_field(f, b->failures[i].message);
        fputc('\n', f);
    }
    if (fclose(f) != 0 || !text) {
        free(text);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory writing the failure list");
    }
    snprintf(name, sizeof name, "failures-%d.tsv", b->o->shard);
    snprintf(tmp_name, sizeof tmp_name, ".failures-%d.tsv.tmp", b->o->shard);
    int rc = write_atomic(b->o->out_dir, name, tmp_name, text, len, e);
    free(text);
    return rc;
}

static void run_workers(batch *b)
{
    pthread_t t[64];
    int started = 0, jobs = b->o->jobs < 1 ? 1 : b->o->jobs > 64 ? 64 : b->o->jobs;
    for (; jobs > 1 && started < jobs; started++)
        if (pthread_create(&t[started], NULL, worker, b))
            break;
    if (!started)
        worker(b);
    for (int i = 0; i < started; i++)
        pthread_join(t[i], NULL);
}

int describe_batch_run(const describe_batch_opts *o, const mesh_list *all)
{
    batch b;
    memset(&b, 0, sizeof b);
    b.o = o;
    b.all = all;
    pthread_mutex_init(&b.lock, NULL);
    b.params_text = params_text(&o->params, SWKDD_FORMAT_VERSION);
    int mine = all->n > o->shard ? (all->n - o->shard + o->shards - 1) / o->shards : 0;
    fprintf(stderr, "swkdd: shard %d of %d: %d of %d meshes into %s\n", o->shard, o->shards,
            mine, all->n, o->out_dir);
    swkdd_error e = {0};
    int rc = EXIT_OK;
    if (mkdir(o->out_dir, 0755) < 0 && errno != EEXIST) {
        fprintf(stderr, "swkdd: %s: cannot make the folder: %s\n", o->out_dir, strerror(errno));
        rc = EXIT_FAIL;
    } else if (!b.params_text) {
        fprintf(stderr, "swkdd: out of memory\n");
        rc = EXIT_FAIL;
    } else {
        run_workers(&b);
        if (write_failures(&b, &e) < 0) {
            fprintf(stderr, "swkdd: %s\n", e.text);
            rc = EXIT_FAIL;
        }
    }
    fprintf(stderr, "swkdd: shard %d of %d: %d described, %d already done, %d failed%s\n",
            o->shard, o->shards, atomic_load(&b.described), atomic_load(&b.skipped),
            b.nfailures, atomic_load(&b.write_errors) ? ", outputs could not be written" : "");
    if (rc == EXIT_OK)
        rc = atomic_load(&b.write_errors) ? EXIT_FAIL : b.nfailures ? EXIT_BADINPUT : EXIT_OK;
    for (int i = 0; i < b.nfailures; i++) {
        free(b.failures[i].file);
        free(b.failures[i].code);
        free(b.failures[i].message);
    }
    free(b.failures);
    free(b.params_text);
    pthread_mutex_destroy(&b.lock);
    return rc;
}
