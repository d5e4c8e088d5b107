/*
 * bench_million.c — `make bench`, one node at a million records: the real daemon
 * (`swkdd serve`) on a real SQLite database of 10^6 records.
 *
 * The records are synthetic descriptors spread like the real skulls' (tests/support/
 * synth_real.h: mixes of two real skulls' descriptors plus a smooth perturbation, its
 * amplitude tuned so that the median pair similarity of every variant matches the real
 * skulls' pairs). The real skulls are described once and kept under the cache folder, and
 * so is the database: it is rebuilt only when its key (record count, seed, format,
 * perturbation and the real descriptors' fingerprint) changes. The build inserts through
 * the store's own API (store_skull_insert), 100,000 records a transaction.
 *
 * Measured for each binary given, in alternating rounds (an older build beside the new
 * one, for a side-by-side reading on a shared machine): start-up (spawn to /readyz = 200),
 * RSS once ready and after the load (VmRSS, VmHWM of /proc/PID/status), search latency
 * p50/p99 by descriptor (fresh synthetic queries) and by id (the server's took_ms and the
 * client's round trip), requests per second of 8 concurrent keep-alive clients searching
 * by id, and the enrolment rate of descriptors (POST /v1/skulls, one client), whose records
 * are deleted again so the database stays what its key says. Memory is read after each of
 * these steps, and every round's answers (ids, ranks, similarities, distances) must be
 * those of the first binary's first round to the last bit: a build that changes the index
 * shows here that it answers as the one before.
 *
 * usage: bench_million [--records N] [--rounds R] [--cache DIR] [--data DIR]
 *                      SWKDD_BINARY [OLDER_BINARY ...]
 * (defaults: 1,000,000 records, 3 rounds, build/bench-million, data/skulls)
 */
#include <dirent.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stddef.h>
#include <sys/stat.h>

#include "descriptor_json.h"
#include "load.h"
#include "registry.h"
#include "store.h"
#include "synth_real.h"
#include "million_daemon.h"

#define MAX_REAL 64
#define MAX_BINS 8
#define QUERIES 300
#define ID_SAMPLE 2000
#define ENROLS 200
#define THROUGHPUT_SECONDS 5.0
#define DB_SEED 42
#define GENERATOR 1 /* bump when synth_real.h makes different records */

typedef struct {
    int records, rounds;
    const char *cache, *data;
    const char *bins[MAX_BINS];
    int nbins;
} options;

static int is_mesh(const char *name)
{
    const char *dot = strrchr(name, '.');
    return dot && (!strcmp(dot, ".obj") || !strcmp(dot, ".ply") || !strcmp(dot, ".stl") ||
                   !strcmp(dot, ".off"));
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The descriptor of data/NAME, from cache/real/NAME.json when an earlier run made it. */
static swkdd_descriptor *real_descriptor(const char *data, const char *cache, const char *name)
{
    char mesh[1024], json[1024];
    snprintf(mesh, sizeof mesh, "%s/%s", data, name);
    snprintf(json, sizeof json, "%s/real-f%d/%s.json", cache, SWKDD_FORMAT_VERSION, name);
    swkdd_error e = {0};
    json_t *j = json_load_file(json, 0, NULL);
    swkdd_descriptor *d = j ? descriptor_from_json(j, &e) : NULL;
    json_decref(j);
    if (d)
        return d;
    swkdd_params p;
    swkdd_params_init(&p);
    double read_ms = 0;
    const char *format = NULL;
    d = cli_load_descriptor(mesh, &p, &read_ms, &format, &e);
    if (!d) {
        fprintf(stderr, "bench_million: %s: %s\n", mesh, e.text);
        return NULL;
    }
    j = descriptor_to_json(d, name, NULL, 0);
    if (!j || json_dump_file(j, json, JSON_COMPACT | JSON_REAL_PRECISION(17)) < 0)
        fprintf(stderr, "bench_million: could not cache %s\n", json);
    json_decref(j);
    return d;
}

/* The parts of every mesh in the data folder, in name order; the count, -1 on error. */
static int load_real(const options *o, synth_parts *real)
{
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/real-f%d", o->cache, SWKDD_FORMAT_VERSION);
    mkdir(o->cache, 0755);
    mkdir(dir, 0755);
    DIR *dp = opendir(o->data);
    if (!dp)
        return -1;
    char *names[MAX_REAL];
    int n = 0;
    for (struct dirent *de; n < MAX_REAL && (de = readdir(dp));)
        if (is_mesh(de->d_name))
            names[n++] = strdup(de->d_name);
    closedir(dp);
    qsort(names, (size_t)n, sizeof *names, cmp_name);
    int ok = n > 1;
    for (int i = 0; i < n; i++) {
        swkdd_descriptor *d = ok ? real_descriptor(o->data, o->cache, names[i]) : NULL;
        ok = d && synth_parts_of(d, &real[i]) == 0;
        swkdd_descriptor_free(d);
        free(names[i]);
    }
    return ok ? n : -1;
}

static uint64_t fnv1a(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 1099511628211ULL;
    return h;
}

/* Inserts n synthetic records through the store's API, 100,000 per transaction. */
static int fill_db(const char *path, int n, const synth_parts *real, int nreal,
                   const synth_scales *s)
{
    swkdd_error e = {0};
    registry *g = registry_open(path, STORE_CREATE, NULL, &e);
    if (!g) {
        fprintf(stderr, "bench_million: %s\n", e.text);
        return -1;
    }
    swkdd_params p;
    swkdd_params_init(&p);
    store *st = registry_store(g);
    store_conn *w = store_writer_lock(st);
    swkdd_mesh_stats ms = {.vertices_read = 49999, .vertices_in = 49999, .faces_in = 99994,
                           .components = 1, .components_kept = 1, .kept_area_fraction = 1.0,
                           .area = 1234.5678, .vertices = 20000, .faces = 39996,
                           .simplified = 1, .vertices_before_simplify = 49999};
    json_t *stats = mesh_stats_to_json(&ms);
    static const char *sexes[] = {"female", "male", "unknown"};
    uint64_t seed = 2 * DB_SEED + 1;
    int rc = store_begin(w, &e);
    for (int i = 0; rc == 0 && i < n; i++) {
        synth_parts x;
        synth_real_make(real, nreal, s, &seed, &x);
        swkdd_descriptor *d = synth_real_descriptor(&x, &p);
        skull_new r;
        memset(&r, 0, sizeof r);
        make_id("sk_", r.id, sizeof r.id);
        r.source = "descriptor";
        meta_init(&r.meta);
        char label[32];
        snprintf(label, sizeof label, "synthetic-%07d", i);
        r.meta.label = label;
        r.meta.sex = (char *)sexes[i % 3];
        r.stats = stats;
        r.descriptor = d;
        now_iso8601(r.created_at);
        rc = d ? store_skull_insert(w, &r, NULL, NULL, &e) : -1;
        swkdd_descriptor_free(d);
        if (rc == 0 && i % 100000 == 99999) /* a bounded WAL: commit and checkpoint */
            rc = store_commit(w, &e) || store_exec(w, "PRAGMA wal_checkpoint(TRUNCATE)", &e) ||
                 store_begin(w, &e) ? -1 : 0;
    }
    if (rc == 0)
        rc = store_commit(w, &e);
    store_writer_unlock(st);
    json_decref(stats);
    registry_close(g);
    if (rc < 0)
        fprintf(stderr, "bench_million: building %s: %s\n", path, e.text[0] ? e.text : "?");
    return rc;
}

/* The database of the options, built unless the cache holds one with the same key. */
static int database(const options *o, const synth_parts *real, int nreal,
                    const synth_scales *s, char *path, size_t size)
{
    uint64_t h = fnv1a(1469598103934665603ULL, real, (size_t)nreal * sizeof *real);
    char key[512], old[512] = "", keyfile[1100];
    snprintf(key, sizeof key, "records=%d seed=%d generator=%d format=%d amp=%.17g,%.17g,%.17g "
             "real=%d:%016llx\n", o->records, DB_SEED, GENERATOR, SWKDD_FORMAT_VERSION,
             s->amp[SWKDD_VARIANT_CDF], s->amp[SWKDD_VARIANT_SVD], s->amp[SWKDD_VARIANT_SPECTRUM],
             nreal, (unsigned long long)h);
    if ((size_t)snprintf(path, size, "%s/records-%d.db", o->cache, o->records) >= size ||
        (size_t)snprintf(keyfile, sizeof keyfile, "%s.key", path) >= sizeof keyfile) {
        fprintf(stderr, "bench_million: the cache path %s is too long\n", o->cache);
        return -1;
    }
    FILE *f = fopen(keyfile, "r");
    if (f) {
        if (!fgets(old, sizeof old, f))
            old[0] = 0;
        fclose(f);
    }
    struct stat sb;
    if (!strcmp(old, key) && stat(path, &sb) == 0) {
        printf("  database: %s (cached, %.2f GB)\n", path, sb.st_size / 1e9);
        return 0;
    }
    unlink(keyfile);
    char side[1100];
    for (const char *suffix = ""; suffix; suffix = !*suffix ? "-wal" : !strcmp(suffix, "-wal") ? "-shm" : NULL) {
        if ((size_t)snprintf(side, sizeof side, "%s%s", path, suffix) < sizeof side)
            unlink(side);
    }
    double t0 = now_ms();
    if (fill_db(path, o->records, real, nreal, s) < 0)
        return -1;
    double secs = (now_ms() - t0) / 1000;
    stat(path, &sb);
    printf("  database: %s built in %.1f s (%.0f records/s, %.2f GB)\n", path, secs,
           o->records / secs, sb.st_size / 1e9);
    f = fopen(keyfile, "w");
    if (!f || fputs(key, f) < 0 || fclose(f) != 0)
        return -1;
    return 0;
}

/* The median pair similarity of the real skulls and of synthetic records, per variant. */
static void print_spread(const synth_parts *real, int nreal, const synth_scales *s)
{
    printf("  spread: median similarity of pairs, %d real skulls against %d synthetic records\n",
           nreal, SYNTH_REAL_TUNE_RECORDS);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        printf("    %-9s real %.3f  synthetic %.3f  (perturbation %.4f)\n",
               swkdd_variant_name((swkdd_variant)v),
               synth_median_pair(real, nreal, (swkdd_variant)v),
               synth_real_median(real, nreal, s, 9, (swkdd_variant)v), s->amp[v]);
}

/* n JSON bodies of fresh synthetic descriptors (seeds the database did not use): search
 * queries ({"descriptor": ..., "k": 10}) or enrolments (the descriptor object itself). */
static char **descriptor_bodies(const synth_parts *real, int nreal, const synth_scales *s,
                                uint64_t seed, int n, int search)
{
    char **b = calloc((size_t)n, sizeof *b);
    swkdd_params p;
    swkdd_params_init(&p);
    uint64_t st = 2 * seed + 1;
    for (int i = 0; b && i < n; i++) {
        synth_parts x;
        synth_real_make(real, nreal, s, &st, &x);
        swkdd_descriptor *d = synth_real_descriptor(&x, &p);
        json_t *j = d ? descriptor_to_json(d, NULL, NULL, 0) : NULL;
        if (j && search)
            j = json_pack("{s:o, s:i}", "descriptor", j, "k", 10);
        b[i] = j ? json_dumps(j, JSON_COMPACT | JSON_REAL_PRECISION(17)) : NULL;
        json_decref(j);
        swkdd_descriptor_free(d);
        if (!b[i]) {
            fprintf(stderr, "bench_million: could not make query %d\n", i);
            exit(1);
        }
    }
    return b;
}

/* Search bodies by id for a spread sample of the database's records. */
static char **id_bodies(const char *db, int n)
{
    sqlite3 *h = NULL;
    sqlite3_stmt *st = NULL;
    char **b = calloc((size_t)n, sizeof *b);
    int got = 0;
    if (b && sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK &&
        sqlite3_prepare_v2(h, "SELECT id FROM skulls WHERE pk % max(1, (SELECT count(*) FROM "
                              "skulls) / ?1) = 0 ORDER BY pk LIMIT ?1", -1, &st, NULL) == SQLITE_OK) {
        sqlite3_bind_int(st, 1, n);
        while (got < n && sqlite3_step(st) == SQLITE_ROW) {
            char body[128];
            snprintf(body, sizeof body, "{\"id\":\"%s\",\"k\":10}", sqlite3_column_text(st, 0));
            b[got++] = strdup(body);
        }
    }
    sqlite3_finalize(st);
    sqlite3_close(h);
    if (got < n) {
        fprintf(stderr, "bench_million: %d ids read from %s, %d wanted\n", got, db, n);
        exit(1);
    }
    return b;
}

/* The moments the daemon's memory is read: once ready, then after each load. */
enum { AT_READY, AT_DESC, AT_ID, AT_CLIENTS, AT_ENROL, AT_COUNT };
static const char *const at_name[AT_COUNT] = {"ready", "desc", "id", "8 clients", "enrol"};

typedef struct {
    double start_ms, start_cpu, rss_ready, rss_after, hwm, anon;
    double desc_p50, desc_p99, desc_rtt50, id_p50, id_p99, id_rtt50, rps, enrol;
    double rss_at[AT_COUNT], anon_at[AT_COUNT]; /* VmRSS and RssAnon, MB */
    uint64_t prints[2 * QUERIES]; /* md_fingerprint of the descriptor, then the id queries */
    int errors;
} round_result;

/* One round of one binary: start, measure, stop. -1 when the daemon did not start. */
static int measure(const char *bin, const char *db, char **qdesc, char **qid, char **enrols,
                   round_result *r)
{
    md_daemon d;
    char dir[] = "/tmp/swkdd-million-XXXXXX";
    if (!mkdtemp(dir))
        return -1;
    snprintf(d.dir, sizeof d.dir, "%s", dir);
    memset(r, 0, sizeof *r);
    r->start_ms = md_start(bin, db, &d);
    if (r->start_ms < 0) {
        fprintf(stderr, "bench_million: %s did not start (see %s/daemon.log)\n", bin, dir);
        return -1;
    }
    r->start_cpu = md_cpu_seconds(&d);
    md_rss(&d, &r->rss_ready, &r->hwm, &r->anon);
    double hwm;
    r->rss_at[AT_READY] = r->rss_ready;
    r->anon_at[AT_READY] = r->anon;
    static double took[QUERIES], rtt[QUERIES];
    r->errors += md_latency(d.port, qdesc, QUERIES, QUERIES, took, rtt, r->prints);
    md_rss(&d, &r->rss_at[AT_DESC], &hwm, &r->anon_at[AT_DESC]);
    r->desc_p50 = quantile(took, QUERIES, 0.5);
    r->desc_p99 = quantile(took, QUERIES, 0.99);
    r->desc_rtt50 = quantile(rtt, QUERIES, 0.5);
    r->errors += md_latency(d.port, qid, ID_SAMPLE, QUERIES, took, rtt, r->prints + QUERIES);
    md_rss(&d, &r->rss_at[AT_ID], &hwm, &r->anon_at[AT_ID]);
    r->id_p50 = quantile(took, QUERIES, 0.5);
    r->id_p99 = quantile(took, QUERIES, 0.99);
    r->id_rtt50 = quantile(rtt, QUERIES, 0.5);
    int err = 0;
    r->rps = md_throughput(d.port, qid, ID_SAMPLE, THROUGHPUT_SECONDS, &err);
    r->errors += err;
    md_rss(&d, &r->rss_at[AT_CLIENTS], &hwm, &r->anon_at[AT_CLIENTS]);
    r->enrol = md_enrol(d.port, enrols, ENROLS, &err);
    r->errors += err;
    md_rss(&d, &r->rss_after, &r->hwm, &r->anon_at[AT_ENROL]);
    r->rss_at[AT_ENROL] = r->rss_after;
    md_stop(&d);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "bench_million: could not remove %s\n", dir);
    return 0;
}

static void print_round(const char *bin, int round, const round_result *r)
{
    printf("  %-20s round %d: start %5.2f s (CPU %5.2f s)  RSS %4.0f/%4.0f MB (anon %4.0f, HWM %4.0f)"
           "  desc %6.2f/%6.2f ms  id %6.2f/%6.2f ms  %5.0f req/s  enrol %5.1f/s  errors %d\n",
           bin, round + 1, r->start_ms / 1000, r->start_cpu, r->rss_ready, r->rss_after, r->anon,
           r->hwm, r->desc_p50,
           r->desc_p99, r->id_p50, r->id_p99, r->rps, r->enrol, r->errors);
    printf("  %-20s   VmRSS / RssAnon MB after each step:", "");
    for (int a = 0; a < AT_COUNT; a++)
        printf(" %s %.0f/%.0f", at_name[a], r->rss_at[a], r->anon_at[a]);
    printf("\n");
    fflush(stdout);
}

/* The median over the rounds of one field of round_result. */
static double median_of(const round_result *r, int n, size_t offset)
{
    double v[64];
    for (int i = 0; i < n && i < 64; i++)
        v[i] = *(const double *)((const char *)&r[i] + offset);
    return quantile(v, n < 64 ? n : 64, 0.5);
}

static void print_summary(const options *o, const char *bin, const round_result *r, int n)
{
#define MED(f) median_of(r, n, offsetof(round_result, f))
    printf("\n  %s, %d records, median of %d rounds          measured      goal\n", bin,
           o->records, n);
    printf("    start-up (spawn to /readyz)                 %8.2f s     <= 10 s\n", MED(start_ms) / 1000);
    printf("      its CPU time (user + system)              %8.2f s\n", MED(start_cpu));
    printf("    RSS ready / after the load                  %5.0f / %4.0f MB  <= 2000 MB\n",
           MED(rss_ready), MED(rss_after));
    printf("      of it anonymous (not mapped file pages)   %8.0f MB\n", MED(anon));
    printf("    search by descriptor, server p50 / p99      %6.2f / %6.2f ms  p50 <= 10 ms\n",
           MED(desc_p50), MED(desc_p99));
    printf("      client round trip p50                     %8.2f ms\n", MED(desc_rtt50));
    printf("    search by id, server p50 / p99              %6.2f / %6.2f ms  p50 <= 10 ms\n",
           MED(id_p50), MED(id_p99));
    printf("      client round trip p50                     %8.2f ms\n", MED(id_rtt50));
    printf("    requests/s, %d concurrent clients (by id)    %8.0f /s\n", MD_CLIENTS, MED(rps));
    printf("    enrolment of descriptors, one client        %8.1f /s\n", MED(enrol));
#undef MED
}

/* Every round's answers against the first binary's first round: the same ids, ranks,
 * similarities and distances to the last bit for each of the 2 x QUERIES queries (the
 * queries are the same in every round). The number of rounds that differ. */
static int compare_answers(const options *o, round_result res[][64], int rounds)
{
    int differing = 0;
    printf("\n  answers (ids, ranks, similarities, distances to the last bit) against %s round 1:\n",
           o->bins[0]);
    for (int b = 0; b < o->nbins; b++)
        for (int i = 0; i < rounds; i++) {
            int same = 0, empty = 0;
            for (int q = 0; q < 2 * QUERIES; q++) {
                same += res[b][i].prints[q] == res[0][0].prints[q];
                empty += res[b][i].prints[q] == 0;
            }
            printf("    %-20s round %d: %d of %d identical%s\n", o->bins[b], i + 1, same,
                   2 * QUERIES, empty ? " (some answers without results)" : "");
            differing += same != 2 * QUERIES || empty;
        }
    return differing;
}

/* Alternating rounds over the binaries; a summary per binary. */
static int run_rounds(const options *o, const char *db, const synth_parts *real, int nreal,
                      const synth_scales *s)
{
    char **qdesc = descriptor_bodies(real, nreal, s, 1000003, QUERIES, 1);
    char **enrols = descriptor_bodies(real, nreal, s, 2000003, ENROLS, 0);
    char **qid = id_bodies(db, ID_SAMPLE);
    static round_result res[MAX_BINS][64];
    int rounds = o->rounds < 64 ? o->rounds : 64, errors = 0;
    printf("  rounds (p50/p99 are the server's took_ms; RSS ready/after the load):\n");
    for (int i = 0; i < rounds; i++)
        for (int b = 0; b < o->nbins; b++) {
            if (measure(o->bins[b], db, qdesc, qid, enrols, &res[b][i]) < 0)
                return 1;
            errors += res[b][i].errors;
            print_round(o->bins[b], i, &res[b][i]);
        }
    for (int b = 0; b < o->nbins; b++)
        print_summary(o, o->bins[b], res[b], rounds);
    errors += compare_answers(o, res, rounds);
    printf("  errors: %d (machine: %ld cores; shared machines make these figures noisy)\n",
           errors, sysconf(_SC_NPROCESSORS_ONLN));
    return errors ? 1 : 0;
}

int main(int argc, char **argv)
{
    options o = {1000000, 3, "build/bench-million", "data/skulls", {0}, 0};
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--records") && i + 1 < argc)
            o.records = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--rounds") && i + 1 < argc)
            o.rounds = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--cache") && i + 1 < argc)
            o.cache = argv[++i];
        else if (!strcmp(argv[i], "--data") && i + 1 < argc)
            o.data = argv[++i];
        else if (o.nbins < MAX_BINS && argv[i][0] != '-')
            o.bins[o.nbins++] = argv[i];
        else {
            fprintf(stderr, "usage: bench_million [--records N] [--rounds R] [--cache DIR] "
                            "[--data DIR] SWKDD_BINARY [OLDER_BINARY ...]\n");
            return 2;
        }
    }
    if (!o.nbins || o.records < ID_SAMPLE || o.rounds < 1) {
        fprintf(stderr, "bench_million: give a binary, at least %d records and a round\n",
                ID_SAMPLE);
        return 2;
    }
    static synth_parts real[MAX_REAL];
    int nreal = load_real(&o, real);
    if (nreal < 0) {
        fprintf(stderr, "bench_million: could not describe the skulls of %s\n", o.data);
        return 1;
    }
    synth_scales s;
    synth_real_tune(real, nreal, 7, &s);
    print_spread(real, nreal, &s);
    char db[1100];
    if (database(&o, real, nreal, &s, db, sizeof db) < 0)
        return 1;
    curl_global_init(CURL_GLOBAL_DEFAULT);
    int rc = run_rounds(&o, db, real, nreal, &s);
    curl_global_cleanup();
    return rc;
}
