/*
 * million_daemon.h — one measuring round of bench_million.c against a running daemon:
 * spawn to ready, RSS from /proc, sequential search latencies, the throughput of 8
 * keep-alive clients, the enrolment rate of descriptors (and their removal afterwards).
 */
#ifndef SWKDD_MILLION_DAEMON_H
#define SWKDD_MILLION_DAEMON_H

#include <curl/curl.h>
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define MD_CLIENTS 8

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

/* The q-quantile of v[0..n-1] (sorts v). */
static double quantile(double *v, int n, double q)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n ? v[(int)(q * (n - 1) + 0.5)] : NAN;
}

typedef struct {
    pid_t pid;
    int port;
    char dir[300];
} md_daemon;

typedef struct {
    char *buf;
    size_t len;
} md_body;

static size_t md_collect(char *p, size_t s, size_t n, void *ctx)
{
    md_body *b = ctx;
    char *q = realloc(b->buf, b->len + s * n + 1);
    if (!q)
        return 0;
    memcpy(q + b->len, p, s * n);
    b->buf = q;
    b->len += s * n;
    q[b->len] = 0;
    return s * n;
}

/* A kept-alive handle for METHOD http://127.0.0.1:port/path (JSON bodies). */
static CURL *md_handle(int port, const char *method, const char *path, struct curl_slist **h)
{
    char url[256];
    snprintf(url, sizeof url, "http://127.0.0.1:%d%s", port, path);
    CURL *c = curl_easy_init();
    *h = curl_slist_append(NULL, "Content-Type: application/json");
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, *h);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, md_collect);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_TCP_NODELAY, 1L);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 60L);
    return c;
}

/* One request on c; the status, the body into *out (malloc'ed, may be NULL), the round
 * trip into *rtt. */
static long md_request(CURL *c, const char *body, char **out, double *rtt)
{
    md_body b = {0};
    if (body)
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &b);
    double t0 = now_ms();
    long status = 0;
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
    if (rtt)
        *rtt = now_ms() - t0;
    if (out)
        *out = b.buf;
    else
        free(b.buf);
    return status;
}

static long md_get(int port, const char *path)
{
    struct curl_slist *h;
    CURL *c = md_handle(port, "GET", path, &h);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 5L);
    long status = md_request(c, NULL, NULL, NULL);
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return status;
}

/* Spawns `bin serve` on db; the milliseconds until /readyz answers 200, -1 if never. */
static double md_start(const char *bin, const char *db, md_daemon *d)
{
    char portfile[400], log[400];
    snprintf(portfile, sizeof portfile, "%s/port", d->dir);
    snprintf(log, sizeof log, "%s/daemon.log", d->dir);
    unlink(portfile);
    fflush(NULL); /* or the child would print what stdout still buffers */
    double t0 = now_ms();
    d->pid = fork();
    if (d->pid == 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen(log, "a", stderr))
            _exit(126);
        execl(bin, bin, "serve", "--listen", "127.0.0.1:0", "--db", db, "--port-file",
              portfile, "--quiet", "--allow-anonymous", (char *)NULL);
        _exit(127);
    }
    d->port = 0;
    while (now_ms() - t0 < 600000) {
        FILE *f = d->port ? NULL : fopen(portfile, "r");
        if (f) {
            if (fscanf(f, "%d", &d->port) != 1)
                d->port = 0;
            fclose(f);
        }
        if (d->port && md_get(d->port, "/readyz") == 200)
            return now_ms() - t0;
        if (waitpid(d->pid, NULL, WNOHANG) == d->pid)
            return -1;
        struct timespec ts = {0, 2000000};
        nanosleep(&ts, NULL);
    }
    return -1;
}

static void md_stop(md_daemon *d)
{
    kill(d->pid, SIGTERM);
    waitpid(d->pid, NULL, 0);
}

/* VmRSS, VmHWM and RssAnon (the process's own memory, without the mapped database pages
 * that VmRSS also counts) of the daemon in MB (10^6 bytes). */
static void md_rss(const md_daemon *d, double *rss, double *hwm, double *anon)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)d->pid);
    *rss = *hwm = *anon = NAN;
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f)) {
        long kb;
        if (sscanf(line, "VmRSS: %ld kB", &kb) == 1)
            *rss = kb * 1024 / 1e6;
        else if (sscanf(line, "VmHWM: %ld kB", &kb) == 1)
            *hwm = kb * 1024 / 1e6;
        else if (sscanf(line, "RssAnon: %ld kB", &kb) == 1)
            *anon = kb * 1024 / 1e6;
    }
    if (f)
        fclose(f);
}

/* The daemon's CPU time so far (user + system, all threads) in seconds: what start-up
 * costs whatever else the machine is doing. */
static double md_cpu_seconds(const md_daemon *d)
{
    char path[64], buf[2048];
    snprintf(path, sizeof path, "/proc/%d/stat", (int)d->pid);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[n] = 0;
    const char *p = strrchr(buf, ')'); /* the command name may hold spaces */
    unsigned long long ut = 0, st = 0;
    if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &ut, &st) != 2)
        return NAN;
    return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

/* The server's took_ms of an answer, NaN when absent. */
static double md_took(const char *answer)
{
    const char *p = answer ? strstr(answer, "\"took_ms\":") : NULL;
    return p ? atof(p + 10) : NAN;
}

/* What a search answered, as one number: FNV-1a over each result's id, rank, similarity
 * and distance, the reals at 17 significant digits (which tell every double apart), so
 * two builds' answers to the same query are equal to the last bit exactly when their
 * fingerprints are (barring a 64-bit collision). 0 for an answer without results. */
static uint64_t md_fingerprint(const char *answer)
{
    json_t *j = answer ? json_loads(answer, 0, NULL) : NULL, *row;
    json_t *results = json_object_get(j, "results");
    uint64_t h = 0;
    size_t i;
    if (json_is_array(results)) {
        h = 1469598103934665603ULL;
        json_array_foreach(results, i, row) {
            char text[256];
            int n = snprintf(text, sizeof text, "%s|%lld|%.17g|%.17g;",
                             json_string_value(json_object_get(row, "id")) ?: "",
                             (long long)json_integer_value(json_object_get(row, "rank")),
                             json_real_value(json_object_get(row, "similarity")),
                             json_real_value(json_object_get(row, "distance")));
            for (int k = 0; k < n && k < (int)sizeof text; k++)
                h = (h ^ (unsigned char)text[k]) * 1099511628211ULL;
        }
    }
    json_decref(j);
    return h;
}

/* n sequential searches cycling through bodies; took[] and rtt[] get n values each, and
 * prints[] (when not NULL) each answer's md_fingerprint. The number of failed requests. */
static int md_latency(int port, char **bodies, int nbodies, int n, double *took, double *rtt,
                      uint64_t *prints)
{
    struct curl_slist *h;
    CURL *c = md_handle(port, "POST", "/v1/search", &h);
    int errors = 0;
    for (int i = 0; i < 20; i++) /* warm-up: connection, first touches */
        md_request(c, bodies[i % nbodies], NULL, NULL);
    for (int i = 0; i < n; i++) {
        char *answer = NULL;
        errors += md_request(c, bodies[i % nbodies], &answer, &rtt[i]) != 200;
        took[i] = md_took(answer);
        if (prints)
            prints[i] = md_fingerprint(answer);
        free(answer);
    }
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return errors;
}

typedef struct {
    int port, nbodies, offset;
    char **bodies;
    double deadline;
    int requests, errors;
} md_client;

static void *md_client_run(void *arg)
{
    md_client *cl = arg;
    struct curl_slist *h;
    CURL *c = md_handle(cl->port, "POST", "/v1/search", &h);
    for (int i = cl->offset; now_ms() < cl->deadline; i++) {
        cl->errors += md_request(c, cl->bodies[i % cl->nbodies], NULL, NULL) != 200;
        cl->requests++;
    }
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return NULL;
}

/* Requests per second of MD_CLIENTS concurrent clients for `seconds`; *errors. */
static double md_throughput(int port, char **bodies, int nbodies, double seconds, int *errors)
{
    md_client cl[MD_CLIENTS];
    pthread_t t[MD_CLIENTS];
    double t0 = now_ms();
    for (int i = 0; i < MD_CLIENTS; i++) {
        cl[i] = (md_client){port, nbodies, i * nbodies / MD_CLIENTS, bodies,
                            t0 + seconds * 1000, 0, 0};
        pthread_create(&t[i], NULL, md_client_run, &cl[i]);
    }
    int total = 0;
    *errors = 0;
    for (int i = 0; i < MD_CLIENTS; i++) {
        pthread_join(t[i], NULL);
        total += cl[i].requests;
        *errors += cl[i].errors;
    }
    return total / ((now_ms() - t0) / 1000);
}

/* Enrols the n descriptor bodies one after the other (records per second), then deletes
 * them again; *errors counts the failures of either. */
static double md_enrol(int port, char **bodies, int n, int *errors)
{
    struct curl_slist *h;
    CURL *c = md_handle(port, "POST", "/v1/skulls", &h);
    char (*ids)[64] = calloc((size_t)n, sizeof *ids);
    *errors = 0;
    double t0 = now_ms();
    for (int i = 0; ids && i < n; i++) {
        char *answer = NULL;
        long status = md_request(c, bodies[i], &answer, NULL);
        const char *p = answer ? strstr(answer, "\"id\":\"") : NULL;
        if (status != 201 || !p || sscanf(p + 6, "%63[^\"]", ids[i]) != 1) {
            ids[i][0] = 0;
            (*errors)++;
        }
        free(answer);
    }
    double rate = n / ((now_ms() - t0) / 1000);
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    for (int i = 0; ids && i < n; i++) {
        if (!ids[i][0])
            continue;
        char path[128];
        snprintf(path, sizeof path, "/v1/skulls/%s", ids[i]);
        c = md_handle(port, "DELETE", path, &h);
        long status = md_request(c, NULL, NULL, NULL);
        *errors += status != 200 && status != 204;
        curl_easy_cleanup(c);
        curl_slist_free_all(h);
    }
    free(ids);
    return ids ? rate : NAN;
}

#endif
