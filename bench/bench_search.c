/*
 * bench_search.c — the search-speed part of `make bench`.
 *
 * Enrols synthetic descriptors (tests/support/synth_descriptor.h: smooth curves of the shape of
 * real SWKDD vectors) directly into a database, starts the real daemon on a loopback
 * port and measures: the server-side median of search by id over 100,000 records (the
 * response's took_ms: request parsing, the exact scan, the JSON answer), requests per
 * second with 8 concurrent keep-alive clients, and the start-up time (spawn to /readyz
 * = 200) with 1,000,000 records, the median of three starts. Prints a table against the
 * targets (search <= 5 ms, >= 3,000 requests/s, start-up <= 5 s; docs/benchmarks.md).
 *
 * usage: bench_search [SWKDD_BINARY]   (default $SWKDD_BIN or build/swkdd)
 * BENCH_QUICK=1 skips the million-record start-up (it needs ~2 GB of disk and a minute
 * to build); BENCH_KEEP=1 keeps the databases for a closer look.
 */
#include <curl/curl.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "descriptor_json.h"
#include "registry.h"
#include "store.h"
#include "synth_descriptor.h"

#define SMALL 100000
#define LARGE 1000000
#define CLIENTS 8
#define LATENCY_QUERIES 2000
#define THROUGHPUT_SECONDS 5.0

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double quantile(double *v, int n, double q)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n ? v[(int)(q * (n - 1))] : NAN;
}

/* Fills a new database with n synthetic records; ids[] receives a sample of ids. */
static int build_db(const char *path, int n, char (*ids)[SKULL_ID_SIZE], int nids)
{
    swkdd_error e = {0};
    registry *g = registry_open(path, STORE_CREATE, NULL, &e); /* creates params */
    if (!g) {
        fprintf(stderr, "bench: %s\n", e.text);
        return -1;
    }
    store *st = registry_store(g);
    store_conn *w = store_writer_lock(st);
    uint64_t seed = 42;
    /* the stats a real 20,000-vertex enrolment stores: the start-up scan reads them */
    swkdd_mesh_stats ms = {.vertices_read = 120000, .vertices_in = 49999, .faces_in = 99994,
                           .components = 1, .components_kept = 1, .kept_area_fraction = 1.0,
                           .area = 1234.5678, .bbox_min = {-91.2, -101.7, -73.3},
                           .bbox_max = {88.4, 97.9, 79.1}, .vertices = 20000, .faces = 39996,
                           .simplified = 1, .vertices_before_simplify = 49999};
    json_t *stats = mesh_stats_to_json(&ms);
    int rc = store_begin(w, &e);
    static const char *sexes[] = {"female", "male", "unknown"};
    for (int i = 0; rc == 0 && i < n; i++) {
        swkdd_descriptor *d = synth_descriptor(&seed);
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
        rc = store_skull_insert(w, &r, NULL, NULL, &e);
        if (i < nids)
            memcpy(ids[i], r.id, SKULL_ID_SIZE);
        swkdd_descriptor_free(d);
        if (rc == 0 && i % 100000 == 99999) { /* keep the WAL from growing without bound */
            rc = store_commit(w, &e);
            if (rc == 0)
                rc = store_exec(w, "PRAGMA wal_checkpoint(TRUNCATE)", &e);
            if (rc == 0)
                rc = store_begin(w, &e);
        }
    }
    if (rc == 0)
        rc = store_commit(w, &e);
    store_writer_unlock(st);
    json_decref(stats);
    registry_close(g);
    if (rc < 0)
        fprintf(stderr, "bench: %s\n", e.text);
    return rc;
}

typedef struct {
    pid_t pid;
    int port;
    char portfile[300];
} daemon_proc;

static size_t sink(char *p, size_t s, size_t n, void *ctx)
{
    (void)p;
    (void)ctx;
    return s * n;
}

static long get_status(int port, const char *path)
{
    char url[128];
    snprintf(url, sizeof url, "http://127.0.0.1:%d%s", port, path);
    CURL *c = curl_easy_init();
    long status = 0;
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, sink);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 5L);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    curl_easy_cleanup(c);
    return status;
}

/* Spawns the daemon and returns the milliseconds until /readyz answers 200. */
static double start_daemon(const char *bin, const char *db, const char *dir, daemon_proc *d)
{
    snprintf(d->portfile, sizeof d->portfile, "%s/port", dir);
    unlink(d->portfile);
    double t0 = now_ms();
    d->pid = fork();
    if (d->pid == 0) {
        freopen("/dev/null", "w", stdout);
        char log[320];
        snprintf(log, sizeof log, "%s/daemon.log", dir);
        freopen(log, "a", stderr);
        execl(bin, bin, "serve", "--listen", "127.0.0.1:0", "--db", db, "--port-file", d->portfile,
              "--quiet", "--allow-anonymous", (char *)NULL);
        _exit(127);
    }
    d->port = 0;
    while (now_ms() - t0 < 300000) {
        if (!d->port) {
            FILE *f = fopen(d->portfile, "r");
            if (f) {
                if (fscanf(f, "%d", &d->port) != 1)
                    d->port = 0;
                fclose(f);
            }
        }
        if (d->port && get_status(d->port, "/readyz") == 200)
            return now_ms() - t0;
        if (waitpid(d->pid, NULL, WNOHANG) == d->pid)
            return -1;
        struct timespec ts = {0, 2000000};
        nanosleep(&ts, NULL);
    }
    return -1;
}

static double median3(const double v[3])
{
    double a = v[0], b = v[1], c = v[2];
    return a > b ? (b > c ? b : a > c ? c : a) : (a > c ? a : b > c ? c : b);
}

static void stop_daemon(daemon_proc *d)
{
    kill(d->pid, SIGTERM);
    waitpid(d->pid, NULL, 0);
}

typedef struct {
    int port;
    char (*ids)[SKULL_ID_SIZE];
    int nids;
    uint64_t seed;
    double deadline;
    int requests, errors;
    double *lat;
    int nlat, cap;
    double took_sum;
} client;

typedef struct {
    char *buf;
    size_t len;
} body;

static size_t collect(char *p, size_t s, size_t n, void *ctx)
{
    body *b = ctx;
    char *q = realloc(b->buf, b->len + s * n + 1);
    if (!q)
        return 0;
    memcpy(q + b->len, p, s * n);
    b->buf = q;
    b->len += s * n;
    q[b->len] = 0;
    return s * n;
}

/* One search by id on a kept-alive handle; *took receives the server's took_ms. */
static int search_once(CURL *c, client *cl, double *took, double *rtt)
{
    char json[96];
    int i = (int)(synth_uniform(&cl->seed) * cl->nids);
    snprintf(json, sizeof json, "{\"id\":\"%s\",\"k\":10}", cl->ids[i]);
    body b = {0};
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, json);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &b);
    double t0 = now_ms();
    long status = 0;
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    *rtt = now_ms() - t0;
    const char *p = b.buf ? strstr(b.buf, "\"took_ms\":") : NULL;
    *took = p ? atof(p + 10) : NAN;
    free(b.buf);
    return status == 200 ? 0 : -1;
}

static CURL *search_handle(int port, struct curl_slist **h)
{
    char url[96];
    snprintf(url, sizeof url, "http://127.0.0.1:%d/v1/search", port);
    CURL *c = curl_easy_init();
    *h = curl_slist_append(NULL, "Content-Type: application/json");
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, *h);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, collect);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_TCP_NODELAY, 1L);
    return c;
}

static void *client_run(void *arg)
{
    client *cl = arg;
    struct curl_slist *h;
    CURL *c = search_handle(cl->port, &h);
    while (now_ms() < cl->deadline) {
        double took, rtt;
        if (search_once(c, cl, &took, &rtt) < 0)
            cl->errors++;
        cl->requests++;
        if (cl->nlat < cl->cap)
            cl->lat[cl->nlat++] = rtt;
    }
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return NULL;
}

static volatile double brute_sink;

/* Brute force for reference: one full L1 scan of n x 64 doubles, no bound. */
static double brute_force_ms(int n)
{
    double *m = malloc((size_t)n * 64 * sizeof *m), q[64], best = INFINITY;
    uint64_t seed = 7;
    for (size_t i = 0; i < (size_t)n * 64; i++)
        m[i] = synth_uniform(&seed);
    for (int j = 0; j < 64; j++)
        q[j] = synth_uniform(&seed);
    double t0 = now_ms();
    for (int rep = 0; rep < 10; rep++)
        for (int r = 0; r < n; r++) {
            double s = 0;
            for (int j = 0; j < 64; j++)
                s += fabs(m[(size_t)r * 64 + (size_t)j] - q[j]);
            best = s < best ? s : best;
        }
    double ms = (now_ms() - t0) / 10;
    brute_sink = best;
    free(m);
    return ms;
}

int main(int argc, char **argv)
{
    const char *bin = argc > 1 && access(argv[1], X_OK) == 0 && !strstr(argv[1], "data")
                          ? argv[1] : getenv("SWKDD_BIN") ? getenv("SWKDD_BIN") : "build/swkdd";
    int quick = getenv("BENCH_QUICK") && *getenv("BENCH_QUICK") == '1';
    char dir[] = "/tmp/swkdd-bench-XXXXXX", db[300], db_large[300];
    if (!mkdtemp(dir))
        return 1;
    snprintf(db, sizeof db, "%s/small.db", dir);
    snprintf(db_large, sizeof db_large, "%s/large.db", dir);
    curl_global_init(CURL_GLOBAL_DEFAULT);
    static char ids[SMALL][SKULL_ID_SIZE];
    printf("search benchmark: %s, synthetic 64-bin descriptors, exact ranking, k = 10\n", bin);
    double t0 = now_ms();
    if (build_db(db, SMALL, ids, SMALL) < 0)
        return 1;
    printf("  built %d records in %.1f s\n", SMALL, (now_ms() - t0) / 1000);
    fflush(stdout);
    daemon_proc d;
    double start_small = start_daemon(bin, db, dir, &d);
    if (start_small < 0) {
        fprintf(stderr, "bench: the daemon did not start (see %s/daemon.log)\n", dir);
        return 1;
    }
    /* latency: one client, sequential */
    client one = {d.port, ids, SMALL, 1, 0, 0, 0, NULL, 0, 0, 0};
    struct curl_slist *h;
    CURL *c = search_handle(d.port, &h);
    double took[LATENCY_QUERIES], rtt[LATENCY_QUERIES];
    int errors = 0;
    for (int i = 0; i < 200; i++) { /* warm-up */
        double a, b;
        search_once(c, &one, &a, &b);
    }
    for (int i = 0; i < LATENCY_QUERIES; i++)
        errors += search_once(c, &one, &took[i], &rtt[i]) < 0;
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    double took_p50 = quantile(took, LATENCY_QUERIES, 0.5), took_p99 = quantile(took, LATENCY_QUERIES, 0.99);
    double rtt_p50 = quantile(rtt, LATENCY_QUERIES, 0.5);
    /* throughput: 8 clients */
    client cl[CLIENTS];
    pthread_t t[CLIENTS];
    double deadline = now_ms() + THROUGHPUT_SECONDS * 1000;
    for (int i = 0; i < CLIENTS; i++) {
        cl[i] = (client){d.port, ids, SMALL, 100 + (uint64_t)i, deadline, 0, 0, NULL, 0, 0, 0};
        cl[i].cap = 200000;
        cl[i].lat = malloc((size_t)cl[i].cap * sizeof(double));
        pthread_create(&t[i], NULL, client_run, &cl[i]);
    }
    double tstart = now_ms();
    int total = 0, terr = 0, nlat = 0;
    for (int i = 0; i < CLIENTS; i++) {
        pthread_join(t[i], NULL);
        total += cl[i].requests;
        terr += cl[i].errors;
    }
    double secs = (now_ms() - tstart) / 1000;
    double *all = malloc((size_t)total * sizeof *all);
    for (int i = 0; i < CLIENTS; i++) {
        memcpy(all + nlat, cl[i].lat, (size_t)cl[i].nlat * sizeof *all);
        nlat += cl[i].nlat;
        free(cl[i].lat);
    }
    double conc_p50 = quantile(all, nlat, 0.5), conc_p99 = quantile(all, nlat, 0.99);
    free(all);
    stop_daemon(&d);
    double brute = brute_force_ms(SMALL);

    double start_large = NAN, starts_large[3] = {NAN, NAN, NAN};
    int nstarts = 0;
    if (!quick) {
        t0 = now_ms();
        static char none[1][SKULL_ID_SIZE];
        if (build_db(db_large, LARGE, none, 0) == 0) {
            printf("  built %d records in %.1f s\n", LARGE, (now_ms() - t0) / 1000);
            fflush(stdout);
            sync(); /* measure a start from a database at rest, not one still being written back */
            /* The first start meets whatever the build left in the page cache; two more
             * restarts show what a routine restart costs. Median of the three. */
            for (int i = 0; i < 3; i++) {
                starts_large[i] = start_daemon(bin, db_large, dir, &d);
                if (starts_large[i] < 0)
                    break;
                stop_daemon(&d);
                nstarts = i + 1;
            }
            if (nstarts == 3)
                start_large = median3(starts_large);
        }
    }
    printf("\n  %-52s %14s %12s\n", "", "measured", "target");
    printf("  %-52s %11.3f ms %12s\n", "search by id, 100,000 enrolled: server median", took_p50, "<= 5 ms");
    printf("  %-52s %11.3f ms\n", "  server p99", took_p99);
    printf("  %-52s %11.3f ms\n", "  client round trip median (one client)", rtt_p50);
    printf("  %-52s %11.0f /s %12s\n", "requests/s, 8 concurrent loopback clients", total / secs, ">= 3000 /s");
    printf("  %-52s %11.3f ms\n", "  client latency median under load", conc_p50);
    printf("  %-52s %11.3f ms\n", "  client latency p99 under load", conc_p99);
    printf("  %-52s %11.0f ms\n", "start-up with 100,000 enrolled (spawn to ready)", start_small);
    if (quick)
        printf("  %-52s %14s %12s\n", "start-up with 1,000,000 enrolled", "(skipped)", "<= 5 s");
    else
    {
        printf("  %-52s %12.2f s %12s\n", "start-up with 1,000,000 enrolled (median of 3)",
               start_large / 1000, "<= 5 s");
        printf("    starts: %.2f s (first, after the build), %.2f s, %.2f s\n",
               starts_large[0] / 1000, starts_large[1] / 1000, starts_large[2] / 1000);
    }
    printf("  %-52s %11.3f ms\n", "for reference: one brute-force scan, no bound", brute);
    printf("  errors: %d (latency run), %d (throughput run)\n", errors, terr);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (getenv("BENCH_KEEP"))
        printf("  kept %s\n", dir);
    else if (system(cmd) != 0)
        fprintf(stderr, "bench: could not remove %s\n", dir);
    curl_global_cleanup();
    return errors || terr ? 1 : 0;
}
