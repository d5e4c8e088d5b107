/*
 * cmd_enroll.c — `swkdd enroll FILES|DIRS... (--server URL | --db PATH) [--manifest F]`.
 *
 * With --server each file is uploaded to a running daemon (a few at a time, so that
 * its workers stay busy; 503 answers are retried after their Retry-After). With --db
 * the descriptors are computed here, on all cores, and stored directly; the database
 * must not be in use by a daemon (its in-memory index would miss the new records), which
 * the lock file enforces. Directories are searched recursively for .obj .ply .stl .off.
 */
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/resource.h>
#include <unistd.h>

#include "apperr.h"
#include "audit.h"
#include "client.h"
#include "commands.h"
#include "dblock.h"
#include "enrol.h"
#include "manifest.h"
#include "mesh_list.h"
#include "enroll_jobs.h"
#include "enroll_pairs.h"
#include "enrol_import.h"
#include "sha256.h"
#include "options.h"
#include "progress.h"
#include "registry.h"
#include "threads.h"
#include "load.h"

#define RETRIES 30
#define REDESCRIBE_NICENESS 10

static const char USAGE[] =
    "usage: swkdd enroll FILES|DIRS... (--server URL | --db PATH) [options]\n"
    "  --server URL      a running daemon, e.g. http://127.0.0.1:8080\n"
    "                    (API key from $SWKDD_API_KEY; $SWKDD_CA_CERT: CA file for https)\n"
    "  --db PATH         enrol straight into a database (no daemon may be using it)\n"
    "  --manifest F      metadata per file: manifest.csv or manifest.json (see docs/api.md)\n"
    "  --jobs N          files in flight (default: 4 with --server, CPU count with --db;\n"
    "                    with --descriptors and --db, N more for the sampled ones)\n"
    "  --descriptors DIR take each mesh's descriptor from DIR/<mesh sha256>.json (made by\n"
    "                    swkdd describe --out DIR) instead of describing it; no FILES:\n"
    "                    the meshes those descriptors name; with --server sent as bulk\n"
    "                    jobs, the daemon drawing its own sample (serve --verify-sample)\n"
    "  --verify-sample R --db: share of them described again and compared (default\n"
    "                    0.02, at least one; 1 = all)\n"
    "  --verify-seed N   --db: the sample's seed (default: random, printed)\n";

typedef struct {
    char *path;
    skull_meta meta;
    unsigned char verify; /* --descriptors: in the sample described again */
} item;

/* The files in the order workers take them: with --descriptors and a sample, the sampled
 * ones (described again, about a CPU-second each) have their own cursor and workers, so
 * that the imports (work for the disk and SHA-256) never wait behind them; see run(). */
typedef struct {
    int *at; /* indexes into items */
    int n;
    atomic_int next;
} queue;

typedef struct {
    item *items;
    int n;
    queue others, redescribes;
    const char *server;
    const char *descriptors; /* --descriptors DIR, or NULL */
    uint64_t verify_seed;
    double verify_sample;
    registry *reg;
    progress prog;
    atomic_int ok, duplicate, rejected, failed;
    atomic_int warned; /* enrolled, with warnings (swkdd.h "Warnings") */
} enroll;

/* The items of the listed files, each with empty metadata (the list's paths move in). */
static int take_items(enroll *en, mesh_list *l)
{
    en->items = calloc(l->n ? (size_t)l->n : 1, sizeof *en->items);
    if (!en->items) {
        fprintf(stderr, "swkdd: out of memory listing the mesh files\n");
        return EXIT_FAIL;
    }
    for (int i = 0; i < l->n; i++) {
        en->items[i].path = l->paths[i];
        meta_init(&en->items[i].meta);
    }
    en->n = l->n;
    l->n = 0;
    return 0;
}

static int apply_manifest(enroll *en, const char *file)
{
    size_t size = 0;
    char *text = NULL;
    swkdd_error e = {0};
    if (cli_read_file(file, &text, &size, &e) < 0) {
        fprintf(stderr, "swkdd: %s: cannot read the manifest: %s\n", file, e.text);
        return EXIT_BADINPUT;
    }
    if (!size) {
        free(text);
        fprintf(stderr, "swkdd: %s: the manifest is empty (a header row naming a \"file\" "
                "column, then one row per file)\n", file);
        return EXIT_BADINPUT;
    }
    manifest m;
    const char *dot = strrchr(file, '.');
    int rc = dot && !strcasecmp(dot, ".json") ? manifest_parse_json(text, size, NULL, &m, &e)
                                              : manifest_parse_csv(text, size, &m, &e);
    free(text);
    if (rc < 0) {
        fprintf(stderr, "swkdd: %s: %s\n", file, e.text);
        return EXIT_BADINPUT;
    }
    for (int i = 0; i < en->n; i++) {
        manifest_row *row = manifest_find(&m, en->items[i].path);
        if (row && row->used) { /* one row, two files: which skull is it? */
            fprintf(stderr, "swkdd: %s: the row \"%s\" matches both %s and %s by base name; "
                    "name each by its path\n", file, row->file, en->items[row->used - 1].path,
                    en->items[i].path);
            manifest_free(&m);
            return EXIT_BADINPUT;
        }
        if (row && meta_apply(&en->items[i].meta, &row->meta, &e) == 0)
            row->used = i + 1;
    }
    for (int i = 0; i < m.count; i++)
        if (!m.rows[i].used)
            fprintf(stderr, "swkdd: %s: warning: \"%s\" matches none of the files\n", file, m.rows[i].file);
    manifest_free(&m);
    return 0;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Label from the file name when none was given. */
static void default_label(item *it)
{
    if (it->meta.set & META_LABEL)
        return;
    char label[256];
    snprintf(label, sizeof label, "%s", base_name(it->path));
    char *dot = strrchr(label, '.');
    if (dot && dot != label)
        *dot = 0;
    meta_set_text(&it->meta, "label", label, NULL);
}

/* The whole file, or NULL: cli_read_file (cli/load.c) without its error details. */
static char *read_all(const char *path, size_t *size)
{
    char *data = NULL;
    return cli_read_file(path, &data, size, NULL) == 0 ? data : NULL;
}

static void append_param(char *q, size_t size, const char *key, const char *value)
{
    char *v = client_escape(value);
    size_t len = strlen(q);
    if (v)
        snprintf(q + len, size - len, "&%s=%s", key, v);
    free(v);
}

/* The metadata as query parameters after "?name=...". */
static void meta_query(const item *it, char *q, size_t size)
{
    const skull_meta *m = &it->meta;
    char *v = client_escape(base_name(it->path));
    snprintf(q, size, "/v1/skulls?name=%s", v ? v : "");
    free(v);
    if (m->label) append_param(q, size, "label", m->label);
    if (m->case_number) append_param(q, size, "case_number", m->case_number);
    if (m->sex) append_param(q, size, "sex", m->sex);
    if (m->population) append_param(q, size, "population", m->population);
    if (m->notes) append_param(q, size, "notes", m->notes);
    if (m->has_age) {
        char age[32];
        snprintf(age, sizeof age, "%g", m->age);
        append_param(q, size, "age", age);
    }
    if (m->tags && json_array_size(m->tags)) {
        char tags[4096] = "";
        size_t i;
        json_t *t;
        json_array_foreach(m->tags, i, t)
            snprintf(tags + strlen(tags), sizeof tags - strlen(tags), "%s%s", i ? "," : "",
                     json_string_value(t));
        append_param(q, size, "tags", tags);
    }
}

/* One enrolled file: its line names the record and, when the descriptor carries
 * warnings, the first of them, so a collection's coarse meshes stand out in the log. */
static void report_enrolled(enroll *en, const item *it, const char *id, const json_t *warnings)
{
    atomic_fetch_add(&en->ok, 1);
    const json_t *w = json_array_get(warnings, 0);
    const char *how = !en->descriptors ? "" : it->verify ? " (descriptor imported and checked)"
                                                         : " (descriptor imported unchecked)";
    if (!w) {
        progress_file(&en->prog, "enrolled %s as %s%s", it->path, id ? id : "?", how);
        return;
    }
    atomic_fetch_add(&en->warned, 1);
    progress_file(&en->prog, "enrolled %s as %s%s, warning: %s: %s", it->path, id ? id : "?", how,
                  json_string_value(json_object_get(w, "code")) ?: "?",
                  json_string_value(json_object_get(w, "message")) ?: "");
}

static void via_server(enroll *en, item *it, const char *bytes, size_t size)
{
    enum { QUERY_MAX = 200000 }; /* the metadata's longest query (notes up to 64 KiB, escaped) */
    char *path = malloc(QUERY_MAX), msg[300];
    if (!path) {
        atomic_fetch_add(&en->failed, 1);
        progress_file(&en->prog, "failed %s: out of memory", it->path);
        return;
    }
    meta_query(it, path, QUERY_MAX);
    swkdd_error e = {0};
    for (int attempt = 0;; attempt++) {
        client_response r;
        if (client_post(en->server, path, "application/octet-stream", bytes, size, &r, &e) < 0) {
            atomic_fetch_add(&en->failed, 1);
            progress_file(&en->prog, "failed %s: %s", it->path, e.text);
            break;
        }
        if (r.status == 503 && attempt < RETRIES) {
            sleep((unsigned)(r.retry_after > 0 ? r.retry_after : 1));
            client_response_free(&r);
            continue;
        }
        const char *id = json_string_value(json_object_get(r.body, "id"));
        if (r.status == 201) {
            report_enrolled(en, it, id, json_object_get(r.body, "warnings"));
        } else if (r.status == 409) {
            atomic_fetch_add(&en->duplicate, 1);
            id = json_string_value(json_object_get(json_object_get(json_object_get(r.body, "error"), "detail"), "id"));
            progress_file(&en->prog, "duplicate %s: already enrolled as %s", it->path, id ? id : "?");
        } else {
            client_error_text(&r, msg, sizeof msg);
            atomic_fetch_add(r.status >= 400 && r.status < 500 ? &en->rejected : &en->failed, 1);
            progress_file(&en->prog, "rejected %s: %s", it->path, msg);
        }
        client_response_free(&r);
        break;
    }
    free(path);
}

/* Enrolments on the file are audited too, as local:USER. */
typedef struct {
    const item *it;
    const enroll *en;
    json_t *warned, *detail;
} local_audit;

/* The audit row's detail: how the descriptor was made and, for an imported one, the
 * sample it was or was not drawn in (the seed repeats the draw). */
static json_t *origin_detail(const enroll *en, const char *origin)
{
    char seed[24];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)en->verify_seed);
    return en->descriptors ? json_pack("{s:s, s:f, s:s}", "descriptor", origin,
                                       "verify_sample", en->verify_sample, "verify_seed", seed)
                           : json_pack("{s:s}", "descriptor", origin);
}

static int local_audit_hook(store_conn *c, void *ctx, const char *id, const enrol_facts *f,
                            swkdd_error *e)
{
    local_audit *l = ctx;
    char who[64];
    audit_local_name(who);
    json_decref(l->warned);
    l->warned = NULL;
    audit_add_warnings(&l->warned, "record", f->warnings);
    json_decref(l->detail);
    if (!(l->detail = origin_detail(l->en, f->origin)))
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the audit row)");
    audit_entry a = {.key_name = who, .client = "local", .action = "enrol",
                     .case_number = l->it->meta.case_number, .status = 201,
                     .mesh_sha256 = f->sha, .warnings = l->warned, .detail = l->detail};
    return audit_hook(c, &a, id, e);
}

/* --descriptors: the mesh's checked descriptor into pair, or the entry rejected (1). */
static int load_pair(enroll *en, item *it, const char *bytes, size_t size, char sha[65],
                     enroll_pair *pair)
{
    sha256_hex(bytes, size, sha);
    char id[SKULL_ID_SIZE];
    swkdd_error e = {0};
    if (registry_find_mesh(en->reg, sha, id, &e) == 1)
        return 0; /* enrol_mesh reports the duplicate; nothing to check */
    if (enroll_pairs_load(en->reg, en->descriptors, it->path, bytes, size, sha, it->verify,
                          ENROL_IMPORT_TOLERANCE, pair, &e) == 0)
        return 0;
    atomic_fetch_add(&en->rejected, 1);
    progress_file(&en->prog, "rejected %s: %s", it->path, e.text);
    return 1;
}

static void via_db(enroll *en, item *it, const char *bytes, size_t size)
{
    local_audit audit = {it, en, NULL, NULL};
    char sha[65];
    enroll_pair pair = {NULL, NULL};
    if (en->descriptors && load_pair(en, it, bytes, size, sha, &pair))
        return;
    enrol_request rq = {"cli", bytes, size, base_name(it->path), swkdd_format_from_name(it->path),
                        NULL, &it->meta, en->descriptors ? sha : NULL, local_audit_hook, &audit,
                        pair.descriptor, pair.origin};
    enrol_result res;
    enrol_mesh(en->reg, &rq, &res);
    swkdd_descriptor_free(pair.descriptor);
    if (res.outcome == ENROL_STORED) {
        report_enrolled(en, it, res.id, res.warnings);
    } else if (res.outcome == ENROL_DUPLICATE) {
        atomic_fetch_add(&en->duplicate, 1);
        progress_file(&en->prog, "duplicate %s: already enrolled as %s", it->path, res.id);
    } else if (res.outcome == ENROL_REJECTED) {
        atomic_fetch_add(&en->rejected, 1);
        progress_file(&en->prog, "rejected %s: %s", it->path, res.error.text);
    } else {
        atomic_fetch_add(&en->failed, 1);
        progress_file(&en->prog, "failed %s: %s", it->path, res.error.text);
    }
    json_decref(audit.warned);
    json_decref(audit.detail);
    enrol_result_free(&res);
}

/* The next file: a re-describer takes the sampled ones, then helps with the others; the
 * other workers take only the others, so that no more than jobs describes run at once. */
static item *next_item(enroll *en, int redescriber)
{
    if (redescriber) {
        int i = atomic_fetch_add(&en->redescribes.next, 1);
        if (i < en->redescribes.n)
            return &en->items[en->redescribes.at[i]];
    }
    int i = atomic_fetch_add(&en->others.next, 1);
    return i < en->others.n ? &en->items[en->others.at[i]] : NULL;
}

static void work(enroll *en, int redescriber)
{
    compute_thread_init();
    item *it;
    while ((it = next_item(en, redescriber))) {
        size_t size;
        char *bytes = read_all(it->path, &size);
        if (!bytes) {
            atomic_fetch_add(&en->rejected, 1);
            progress_file(&en->prog, "rejected %s: cannot read the file", it->path);
            continue;
        }
        if (en->server)
            via_server(en, it, bytes, size);
        else
            via_db(en, it, bytes, size);
        free(bytes);
    }
}

static void *enroller(void *arg)
{
    work(arg, 0);
    return NULL;
}

/* Below the other workers' priority (Linux's nice is per thread): the imports need the CPU
 * in short bursts between reads and writes and would otherwise queue behind the
 * re-describes; these take what the imports leave. */
static void *redescriber(void *arg)
{
    setpriority(PRIO_PROCESS, (id_t)gettid(), REDESCRIBE_NICENESS);
    work(arg, 1);
    return NULL;
}

/* Splits the items into the two queues: the sampled ones to be described again, the rest. */
static int make_queues(enroll *en)
{
    int *at = calloc(en->n ? (size_t)en->n : 1, sizeof *at);
    if (!at)
        return -1;
    int sampled = 0;
    for (int i = 0; i < en->n; i++)
        sampled += en->items[i].verify;
    int v = 0, rest = sampled;
    for (int i = 0; i < en->n; i++)
        at[en->items[i].verify ? v++ : rest++] = i;
    en->redescribes = (queue){.at = at, .n = sampled};
    en->others = (queue){.at = at + sampled, .n = en->n - sampled};
    return 0;
}

/* jobs workers take the files; with sampled descriptors, as many more describe the sampled
 * ones again first, at a lower priority. 10,000 pairs of 2.49 MB with the default 2 %, on
 * two cores, from a cold page cache: 180 s with one set of workers for both, 161 s so,
 * against 115 s unsampled; the CPU they need (250 s) is the floor on two cores. */
static int run(enroll *en, int jobs)
{
    pthread_t t[128];
    int started = 0;
    if (make_queues(en) < 0) {
        fprintf(stderr, "swkdd: out of memory listing the mesh files\n");
        return EXIT_FAIL;
    }
    int redescribers = en->redescribes.n ? jobs : 0;
    progress_init(&en->prog, en->n);
    for (; started < jobs + redescribers && started < 128; started++)
        if (pthread_create(&t[started], NULL, started < jobs ? enroller : redescriber, en))
            break;
    if (!started)
        work(en, 1);
    for (int i = 0; i < started; i++)
        pthread_join(t[i], NULL);
    progress_done(&en->prog);
    free(en->redescribes.at);
    fprintf(stderr, "swkdd: %d enrolled (%d with warnings), %d duplicates, %d rejected, %d failed\n",
            atomic_load(&en->ok), atomic_load(&en->warned), atomic_load(&en->duplicate),
            atomic_load(&en->rejected), atomic_load(&en->failed));
    return atomic_load(&en->failed) ? EXIT_FAIL : atomic_load(&en->rejected) ? EXIT_BADINPUT : EXIT_OK;
}

static void upgrade_progress(void *ctx, int64_t done, int64_t total)
{
    (void)ctx;
    fprintf(stderr, "\rswkdd: described %lld of %lld records again", (long long)done,
            (long long)total);
}

/* A database of an older descriptor format is described again from its originals before
 * anything joins it (registry.h), as the daemon does; a record that blocks it leaves the
 * database on its reading, and the enrolment then goes on in that reading. */
static int upgrade_database(registry *g, const char *db, int threads, swkdd_error *e)
{
    if (!registry_upgrade_pending(g))
        return 0;
    char who[64];
    audit_local_name(who);
    fprintf(stderr, "swkdd: %s: moving the database to descriptor format %d\n", db,
            SWKDD_FORMAT_VERSION);
    registry_upgrade_opts o = {.threads = threads, .who = who, .progress = upgrade_progress};
    registry_upgrade_result res;
    if (registry_upgrade(g, &o, &res, e) < 0)
        return -1;
    fprintf(stderr, "%sswkdd: %s: %s%s\n", res.redescribed ? "\n" : "", db,
            res.blocked ? "warning: " : "", res.message);
    return 0;
}

/* --descriptors with --server: the pairs as bulk jobs (cli/enroll_jobs.h). */
static int run_jobs(enroll *en)
{
    enroll_job_file *files = calloc((size_t)en->n, sizeof *files);
    if (!files) {
        fprintf(stderr, "swkdd: out of memory\n");
        return EXIT_FAIL;
    }
    for (int i = 0; i < en->n; i++)
        files[i] = (enroll_job_file){en->items[i].path, &en->items[i].meta};
    enroll_job_counts c = {0, 0, 0, 0};
    swkdd_error e = {0};
    progress_init(&en->prog, en->n);
    int rc = enroll_jobs_run(en->server, en->descriptors, files, en->n, &en->prog, &c, &e);
    progress_done(&en->prog);
    free(files);
    if (rc < 0)
        fprintf(stderr, "swkdd: %s\n", e.text);
    fprintf(stderr, "swkdd: %d enrolled, %d duplicates, %d rejected, %d failed\n", c.ok,
            c.duplicate, c.rejected, c.failed + (rc < 0));
    return rc < 0 ? EXIT_FAIL : c.rejected ? EXIT_BADINPUT : EXIT_OK;
}

/* The files named (or, with --descriptors and none named, those its descriptors name). */
static int collect_items(enroll *en, char **pos, int npos)
{
    mesh_list files = {0};
    swkdd_error e = {0};
    int rc = 0;
    for (int i = 0; rc == 0 && i < npos; i++)
        if (mesh_list_add_arg(&files, pos[i], &e) < 0)
            rc = -1;
    if (rc == 0 && !npos && en->descriptors && enroll_pairs_list(en->descriptors, &files, &e) < 0)
        rc = -1;
    if (rc < 0)
        fprintf(stderr, "swkdd: %s\n", e.text);
    rc = rc < 0 ? (e.code == SWKDD_ERR_NOMEM ? EXIT_FAIL : EXIT_BADINPUT) : take_items(en, &files);
    mesh_list_free(&files);
    if (rc == 0 && !en->n) {
        fprintf(stderr, "swkdd enroll: no mesh files (.obj .ply .stl .off) found\n");
        rc = EXIT_BADINPUT;
    }
    return rc;
}

/* enrol_import_probe over the files: a file has something to check when its bytes'
 * SHA-256 names a descriptor file in the folder and no record of the database has them
 * (enrol_mesh would report it a duplicate without taking the descriptor). */
static int probe_files(void *ctx, const unsigned char *want, unsigned char *has, swkdd_error *e)
{
    (void)e;
    enroll *en = ctx;
    for (int i = 0; i < en->n; i++) {
        if (!want[i])
            continue;
        size_t size = 0;
        char *bytes = read_all(en->items[i].path, &size), sha[65], file[4200], id[SKULL_ID_SIZE];
        has[i] = 0;
        if (!bytes)
            continue; /* the file's own error is reported when it is enrolled */
        sha256_hex(bytes, size, sha);
        free(bytes);
        swkdd_error lookup = {0};
        enroll_pairs_path(en->descriptors, sha, file, sizeof file);
        has[i] = access(file, R_OK) == 0 && registry_find_mesh(en->reg, sha, id, &lookup) == 0;
    }
    return 0;
}

static int read_seed(enroll *en, const char *seed_text)
{
    char *end = NULL;
    en->verify_seed = seed_text ? strtoull(seed_text, &end, 10) : enrol_import_seed();
    if (seed_text && (!*seed_text || *end)) {
        fprintf(stderr, "swkdd enroll: --verify-seed %s: not a whole number\n", seed_text);
        return EXIT_USAGE;
    }
    return 0;
}

/* --descriptors: which files are described again (enrol_import.h), said on stderr. */
static int draw_sample(enroll *en)
{
    const char **keys = calloc((size_t)en->n, sizeof *keys);
    unsigned char *picked = calloc((size_t)en->n, 1);
    int count = -1;
    swkdd_error e = {0};
    if (!keys || !picked)
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory (the sample)");
    else {
        for (int i = 0; i < en->n; i++)
            keys[i] = en->items[i].path;
        count = enrol_import_sample(en->verify_seed, en->verify_sample, keys, en->n,
                                    probe_files, en, picked, &e);
    }
    for (int i = 0; count >= 0 && i < en->n; i++)
        en->items[i].verify = picked[i];
    free(keys);
    free(picked);
    if (count < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return EXIT_FAIL;
    }
    fprintf(stderr, "swkdd: %d of %d descriptors will be checked by describing their meshes "
            "again (--verify-sample %g --verify-seed %llu)\n", count, en->n, en->verify_sample,
            (unsigned long long)en->verify_seed);
    return 0;
}

static int open_database(enroll *en, const char *db, int threads, int *lock)
{
    swkdd_error e = {0};
    if ((*lock = dblock_acquire(db, &e)) < 0 ||
        !(en->reg = registry_open(db, STORE_CREATE, NULL, &e)) ||
        upgrade_database(en->reg, db, threads, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return EXIT_FAIL;
    }
    return 0;
}

int cmd_enroll(int argc, char **argv)
{
    const char *server = NULL, *db = NULL, *manifest_file = NULL, *seed = NULL;
    enroll en;
    memset(&en, 0, sizeof en);
    en.verify_sample = ENROL_IMPORT_SAMPLE;
    int jobs = 0;
    cli_option opts[] = {{"server", OPT_STRING, &server, 0, 0}, {"db", OPT_STRING, &db, 0, 0},
                         {"manifest", OPT_STRING, &manifest_file, 0, 0},
                         {"jobs", OPT_INT, &jobs, 1, 64},
                         {"descriptors", OPT_STRING, &en.descriptors, 0, 0},
                         {"verify-sample", OPT_DOUBLE, &en.verify_sample, 0, 1},
                         {"verify-seed", OPT_STRING, &seed, 0, 0}, {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int npos = 0, rc = pos ? cli_parse(argc, argv, opts, pos, &npos, USAGE) : EXIT_FAIL;
    if (rc == 0 && ((!npos && !en.descriptors) || !!server == !!db)) {
        fprintf(stderr, "swkdd enroll: give files or directories and exactly one of --server, --db\n%s", USAGE);
        rc = EXIT_USAGE;
    }
    if (rc == 0 && server && (seed || en.verify_sample != ENROL_IMPORT_SAMPLE)) {
        fprintf(stderr, "swkdd enroll: with --server the daemon draws the sample (serve "
                "--verify-sample); --verify-sample and --verify-seed go with --db\n");
        rc = EXIT_USAGE;
    }
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    int threads = jobs ? jobs : server ? 4 : (int)(ncpu > 0 ? ncpu : 2);
    if (rc == 0 && db) /* computing here, then exiting (threads.h) */
        compute_threads_exec(1, argv - 1);
    en.server = server;
    if (rc == 0)
        rc = collect_items(&en, pos, npos);
    if (rc == 0 && manifest_file)
        rc = apply_manifest(&en, manifest_file);
    if (rc == 0 && en.descriptors && db)
        rc = read_seed(&en, seed);
    for (int i = 0; i < en.n; i++)
        default_label(&en.items[i]);
    int lock = -1;
    if (rc == 0 && db)
        rc = open_database(&en, db, threads, &lock);
    if (rc == 0 && en.descriptors && db)
        rc = draw_sample(&en);
    if (rc == 0) {
        client_global_init();
        rc = server && en.descriptors ? run_jobs(&en) : run(&en, threads);
    }
    registry_close(en.reg);
    dblock_release(lock);
    for (int i = 0; i < en.n; i++) {
        free(en.items[i].path);
        meta_free(&en.items[i].meta);
    }
    free(en.items);
    free(pos);
    return rc < 0 ? EXIT_OK : rc;
}
