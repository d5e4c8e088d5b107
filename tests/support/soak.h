/*
 * soak.h — the bounded load test of the daemon: concurrent loopback clients mixing
 * searches, enrolments, metadata edits and deletes for a fixed time, then checks that
 * nothing was lost or corrupted and that memory stayed flat. Shared by `make soak`
 * (bench/soak.c, 120 s) and the short form `make test` runs (tests/test_soak_short.c).
 *
 * Each client owns its records: it is the only one that patches or deletes them, so it
 * knows exactly what each one must look like at the end (label of its last acknowledged
 * PATCH, present or deleted). A record is regenerated from its seed for the final checks:
 * synthetic descriptors (tests/support/synth_descriptor.h) for speed, plus some small real meshes
 * (jittered icospheres and a sample skull with a distinct STL header) whose originals are
 * compared byte for byte. Each client keeps about `per_client` live records (it enrols
 * below, deletes above), so the database and the index stay the same size and a growing
 * RSS would be a leak, not data. Preloading happens before the clock starts.
 *
 * Include check.h and server_harness.h first. The workload lives in soak_client.h, the
 * end checks in soak_verify.h.
 */
#ifndef SWKDD_SOAK_H
#define SWKDD_SOAK_H

#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>

#include "descriptor_json.h"
#include "meshgen.h"
#include "record.h"
#include "sha256.h"
#include "synth_descriptor.h"

typedef struct {
    int seconds, clients, per_client;
    uint64_t seed;
    int check_rss;           /* 0 under ASan: its quarantine keeps freed memory resident */
    const char *skull_path;  /* a small sample skull (binary STL), NULL = none */
    int hostile;             /* a timed well-behaved probe; 2: with tests/support/hostile_mix.h's
                                attackers */
} soak_config;

enum { OP_SEARCH_DESC, OP_SEARCH_OWN, OP_SEARCH_ID, OP_GET, OP_LIST, OP_PATCH, OP_DELETE,
       OP_ENROL_DESC, OP_ENROL_MESH, OP_ENROL_BURST, OP_NTYPES };
static const char *const SOAK_OP_NAMES[OP_NTYPES] = {
    "search (descriptor)", "search (own descriptor)", "search (id)", "get", "list", "patch",
    "delete", "enrol (descriptor)", "enrol (mesh)", "enrol (mesh burst)"};

enum { KIND_DESC, KIND_SPHERE, KIND_SKULL };
enum { REC_LIVE, REC_DELETED, REC_UNSURE }; /* unsure: the answer to a change got lost */

typedef struct {
    char id[SKULL_ID_SIZE];
    uint64_t seed;
    int kind, state;
    int patches;    /* acknowledged PATCHes; -1 when one was not answered */
} soak_rec;

typedef struct {
    double *ms;
    size_t n, cap;
    long ok, busy, busy_no_retry, server_error, transport, unexpected;
} soak_op_stats;

struct soak;
typedef struct {
    struct soak *s;
    int index;
    CURL *curl;
    uint64_t rng;
    soak_rec *recs;
    size_t nrecs, caprecs;
    int live;
    long wrong;          /* answers that contradict what this client knows */
    long unsure_enrols;  /* enrolments whose answer got lost: may or may not exist */
    char first_problem[300];
    soak_op_stats op[OP_NTYPES];
} soak_client;

typedef struct {
    double t_ms;
    long rss_kb, anon_kb;
} soak_sample;

typedef struct soak {
    soak_config cfg;
    daemon_t *d;
    char *skull;
    size_t skull_size;
    pthread_barrier_t start, go; /* every client preloaded; the clock is set */
    double t0, deadline;
    atomic_int stop;
    soak_client *cl; /* cfg.clients threads, then the burst's records */
    soak_sample *samples;
    size_t nsamples, capsamples;
} soak;

/* splitmix64: independent streams from one seed. */
static inline uint64_t soak_mix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return (x ^ (x >> 31)) | 1;
}

static inline double soak_uniform(uint64_t *s) { return synth_uniform(s); }

/* ---- what a record is, regenerated from its seed --------------------------------- */

static inline swkdd_descriptor *soak_descriptor(uint64_t seed)
{
    uint64_t s = seed;
    return synth_descriptor(&s);
}

/* The original bytes of a mesh record (malloc'ed). */
static inline char *soak_mesh_bytes(const soak *s, int kind, uint64_t seed, size_t *size)
{
    if (kind == KIND_SKULL) {
        char *b = malloc(s->skull_size);
        if (!b)
            return NULL;
        memcpy(b, s->skull, s->skull_size);
        char header[80];
        memset(header, ' ', sizeof header);
        int n = snprintf(header, sizeof header, "swkdd soak %016llx", (unsigned long long)seed);
        header[n] = ' '; /* binary STL: the header is 80 arbitrary bytes (not "solid") */
        memcpy(b, header, 80);
        *size = s->skull_size;
        return b;
    }
    return meshgen_sphere_obj(3, seed, size);
}

/* The label a record must have after `patches` acknowledged PATCHes. */
static inline void soak_label(const soak_rec *r, char *out, size_t size)
{
    if (r->patches > 0)
        snprintf(out, size, "soak %016llx patch %d", (unsigned long long)r->seed, r->patches);
    else
        snprintf(out, size, "soak %016llx", (unsigned long long)r->seed);
}

/* ---- HTTP on the client's own (keep-alive) handle -------------------------------- */

static inline long soak_http(soak_client *c, const char *method, const char *path,
                             const char *ctype, const void *body, size_t len, http_resp *r)
{
    CURL *h = c->curl;
    daemon_t *d = c->s->d;
    char url[400], ct[160], auth[160];
    snprintf(url, sizeof url, "http://127.0.0.1:%d%s", d->port, path);
    memset(r, 0, sizeof *r);
    curl_easy_reset(h); /* keeps the connection */
    curl_easy_setopt(h, CURLOPT_URL, url);
    curl_easy_setopt(h, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, harness_write);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, r);
    curl_easy_setopt(h, CURLOPT_HEADERFUNCTION, harness_header);
    curl_easy_setopt(h, CURLOPT_HEADERDATA, r);
    curl_easy_setopt(h, CURLOPT_TIMEOUT, 120L);
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    struct curl_slist *hd = curl_slist_append(NULL, "Expect:");
    if (d->key[0]) {
        snprintf(auth, sizeof auth, "Authorization: Bearer %s", d->key);
        hd = curl_slist_append(hd, auth);
    }
    if (ctype) {
        snprintf(ct, sizeof ct, "Content-Type: %s", ctype);
        hd = curl_slist_append(hd, ct);
    }
    if (body) {
        curl_easy_setopt(h, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(h, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)len);
    }
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hd);
    if (curl_easy_perform(h) == CURLE_OK)
        curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &r->status);
    else
        r->status = 0;
    curl_slist_free_all(hd);
    return r->status;
}

__attribute__((format(printf, 2, 3))) static inline void soak_problem(soak_client *c,
                                                                       const char *fmt, ...)
{
    c->wrong++;
    if (c->first_problem[0])
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->first_problem, sizeof c->first_problem, fmt, ap);
    va_end(ap);
}

/* The body for a problem report (never NULL). */
static inline const char *soak_body(const http_resp *r) { return r && r->body ? r->body : ""; }

static inline void soak_time(soak_op_stats *o, double ms)
{
    if (o->n == o->cap) {
        size_t cap = o->cap ? 2 * o->cap : 1024;
        double *p = realloc(o->ms, cap * sizeof *p);
        if (!p)
            return;
        o->ms = p;
        o->cap = cap;
    }
    o->ms[o->n++] = ms;
}

/* Counts the answer by class; 1 when it is the success status wanted. */
static inline int soak_count(soak_client *c, int op, long want, const http_resp *r, double ms)
{
    soak_op_stats *o = &c->op[op];
    soak_time(o, ms);
    if (r->status == want) {
        o->ok++;
        return 1;
    }
    if (r->status == 503) {
        o->busy++;
        if (!r->retry_after[0]) {
            o->busy_no_retry++;
            soak_problem(c, "%s: 503 without Retry-After: %.200s", SOAK_OP_NAMES[op], soak_body(r));
        }
    } else if (r->status >= 500) {
        o->server_error++;
        soak_problem(c, "%s: server error %ld: %.200s", SOAK_OP_NAMES[op], r->status, soak_body(r));
    } else if (r->status == 0) {
        o->transport++;
        soak_problem(c, "%s: no answer (transport error)", SOAK_OP_NAMES[op]);
    } else {
        o->unexpected++;
        soak_problem(c, "%s: unexpected status %ld: %.200s", SOAK_OP_NAMES[op], r->status, soak_body(r));
    }
    return 0;
}

#include "soak_client.h"
#include "soak_verify.h"

#endif
