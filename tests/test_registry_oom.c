/*
 * test_registry_oom.c — a registry write that runs out of memory is either done whole
 * (stored, searchable and audited) or not at all (rolled back, and reported as failed).
 *
 * Each write is repeated with its 1st, 2nd, 3rd, ... allocation failing until a try makes
 * fewer allocations than the one set to fail. After every failed try the store, the
 * index and the audit log must be as before; after every successful one all three must
 * hold the change. The allocations are those our own code and jansson make
 * (alloc_faults.h); SQLite's are its own business. Writes covered: the first enrolment
 * (the index grows from nothing), an enrolment that fills a tile and grows the index's
 * arrays, a metadata patch, a bulk job's creation and its read-back as the runner reads
 * it, the start-up load (every record indexed with its tags, or an error), and the move of
 * a format upgrade (all records onto their new descriptors, or none). A real SQLite file; a
 * reopened registry must load exactly what was acknowledged. A read too: the ranked search
 * gives its whole answer or an error that is a 503 out_of_memory, never NULL without a code,
 * and an answer through the HTTP layer goes out with its audit facts whole or is a 503.
 */
#include <jansson.h>
#include <math.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "alloc_faults.h"
#include "apperr.h"
#include "audit.h"
#include "descriptor_json.h"
#include "http.h"
#include "log.h"
#include "check.h"
#include "db_verify.h"
#include "json_build.h"
#include "record.h"
#include "registry.h"
#include "search.h"
#include "sha256.h"
#include "store.h"
#include "store_jobs.h"
#include "synth_descriptor.h"

static char dir[] = "/tmp/swkdd-test-registry-oom-XXXXXX";
static size_t acknowledged; /* enrolments that returned success */
static char path[128];

static int stored(registry *g, const char *id, skull_record *out)
{
    store_conn *c = store_reader(registry_store(g), NULL);
    swkdd_error e = {0};
    int rc = c ? store_skull_get(c, id, 0, out, &e) : -1;
    store_release(registry_store(g), c);
    return rc;
}

static int stored_count(registry *g)
{
    store_conn *c = store_reader(registry_store(g), NULL);
    skull_filter f = {0};
    int64_t n = -1;
    swkdd_error e = {0};
    if (c)
        store_skull_count(c, &f, &n, &e);
    store_release(registry_store(g), c);
    return (int)n;
}

/* The audit rows of one action on one record (written inside the write's transaction). */
static int audit_rows(registry *g, const char *id, const char *action)
{
    store_conn *c = store_reader(registry_store(g), NULL);
    audit_filter f = {.target = id, .action = action, .limit = 1000};
    int64_t next = 0;
    swkdd_error e = {0};
    json_t *rows = c ? audit_query(c, &f, &next, &e) : NULL;
    store_release(registry_store(g), c);
    int n = rows ? (int)json_array_size(rows) : -1;
    for (int i = 0; i < n; i++) { /* each row whole: it names the record, and an
                                     * enrolment the warning it was given */
        json_t *row = json_array_get(rows, (size_t)i), *t = json_object_get(row, "targets");
        int named = 0;
        for (size_t k = 0; k < json_array_size(t); k++) {
            const char *v = json_string_value(json_array_get(t, k));
            named |= v && !strcmp(v, id);
        }
        json_t *w = json_object_get(json_object_get(json_object_get(row, "detail"), "warnings"),
                                    "record");
        const char *code = json_string_value(json_array_get(w, 0));
        if (!named || (!strcmp(action, "enrol") && !(code && !strcmp(code, "coarse_mesh"))))
            n = -2;
    }
    json_decref(rows);
    return n;
}

static int indexed(registry *g, const char *id)
{
    size_t v;
    return skull_index_vertices(registry_index(g), id, &v);
}

static void fill_new(skull_new *r, swkdd_descriptor *d, const char *bytes, const char *label)
{
    memset(r, 0, sizeof *r);
    make_id("sk_", r->id, sizeof r->id);
    r->source = "upload";
    meta_init(&r->meta);
    swkdd_error e;
    meta_set_text(&r->meta, "label", label, &e);
    meta_set_text(&r->meta, "tags", "oom, test", &e);
    r->mesh_bytes = bytes;
    r->mesh_size = strlen(bytes);
    sha256_hex(bytes, r->mesh_size, r->mesh_sha256);
    r->mesh_format = "obj";
    r->mesh_name = "x.obj";
    r->stats = json_pack("{s:i}", "vertices", 4242);
    r->descriptor = d;
    now_iso8601(r->created_at);
}

static void free_new(skull_new *r)
{
    meta_free(&r->meta);
    json_decref(r->stats);
}

/* Whether the stored record is whole: what fill_new gave it, field for field. */
static int stored_whole(registry *g, const char *id, const char *label)
{
    skull_record rec;
    memset(&rec, 0, sizeof rec);
    int whole = stored(g, id, &rec) == 1 && rec.meta.label && !strcmp(rec.meta.label, label) &&
                json_array_size(rec.meta.tags) == 2 && rec.stats &&
                json_integer_value(json_object_get(rec.stats, "vertices")) == 4242 &&
                rec.mesh_sha256 && strlen(rec.mesh_sha256) == 64;
    record_free(&rec);
    return whole;
}

/* Enrolments with their 1st, 2nd, ... allocation failing, a fresh record each try, until a
 * try makes fewer allocations than the one that was to fail. Returns the failed tries. */
static int enrol_under_faults(registry *g, uint64_t seed, const char *what, int *index_hit)
{
    int failures = 0;
    long n = 1;
    for (; n < 100000; n++) {
        swkdd_descriptor *d = synth_descriptor_of(seed * 100000 + (uint64_t)n);
        char bytes[64], label[64], existing[SKULL_ID_SIZE];
        snprintf(bytes, sizeof bytes, "# mesh %llu %ld\n", (unsigned long long)seed, n);
        snprintf(label, sizeof label, "%s, try %ld", what, n);
        skull_new r;
        fill_new(&r, d, bytes, label);
        int before = stored_count(g);
        size_t rows = skull_index_count(registry_index(g));
        swkdd_error e = {0};
        /* the record's warnings as codes for its audit row, as the daemon gives them (a
         * coarse_mesh warning, as for a 500-vertex mesh); test_audit_marker sweeps that */
        json_t *list = warnings_of_counts(500, 1000), *warned = NULL;
        audit_add_warnings(&warned, "record", list);
        audit_entry a = {.key_name = "oom-test", .client = "local", .action = "enrol",
                         .status = 201, .mesh_sha256 = r.mesh_sha256, .warnings = warned};
        alloc_faults_arm(n);
        int rc = registry_enrol(g, &r, audit_hook, &a, existing, &e);
        int reached = alloc_faults_reached(n);
        json_decref(list);
        json_decref(warned);
        alloc_faults_arm(0);
        skull_record rec;
        memset(&rec, 0, sizeof rec);
        int in_store = stored(g, r.id, &rec);
        record_free(&rec);
        if (rc == 0) {
            acknowledged++;
            CHECK(stored_whole(g, r.id, label) && indexed(g, r.id) == 1 &&
                      skull_index_count(registry_index(g)) == rows + 1 &&
                      audit_rows(g, r.id, "enrol") == 1,
                  "%s, allocation %ld: acknowledged but not whole (stored %d, indexed %d)", what,
                  n, in_store, indexed(g, r.id));
        } else {
            failures++;
            *index_hit |= strstr(e.text, "index") != NULL;
            CHECK(e.text[0] != 0, "%s: allocation %ld failed without a message", what, n);
            CHECK(in_store == 0 && stored_count(g) == before && audit_rows(g, r.id, "enrol") == 0,
                  "%s: allocation %ld failed (%s) yet the record or its audit row was committed",
                  what, n, e.text);
            CHECK(indexed(g, r.id) == 0 && skull_index_count(registry_index(g)) == rows,
                  "%s: allocation %ld failed yet the index changed", what, n);
        }
        free_new(&r);
        swkdd_descriptor_free(d);
        if (!reached)
            break;
    }
    CHECK(n > 1 && n < 100000, "%s: the sweep ended (%ld tries)", what, n);
    return failures;
}

/* Whether the index holds exactly this label for id (a search filtered by it). */
static int index_has_label(registry *g, const char *id, const char *label)
{
    skull_index *ix = registry_index(g);
    double q[4096];
    if (skull_index_vector(ix, id, SWKDD_VARIANT_SWKDD, q, NULL) != 1)
        return 0;
    index_filter f;
    index_filter_init(&f);
    f.label_prefix = label;
    f.exclude_id = NULL;
    index_hit hit[8];
    int count = 0;
    swkdd_error e = {0};
    int ok = 0;
    if (skull_index_search(ix, SWKDD_VARIANT_SWKDD, q, 8, INFINITY, &f, hit, &count, NULL, &e) == 0)
        for (int i = 0; i < count; i++)
            ok |= !strcmp(hit[i].id, id) && hit[i].meta.label && !strcmp(hit[i].meta.label, label);
    index_hits_free(hit, count);
    return ok;
}

static int stored_label(registry *g, const char *id, const char *label)
{
    skull_record rec;
    memset(&rec, 0, sizeof rec);
    int same = stored(g, id, &rec) == 1 && rec.meta.label && !strcmp(rec.meta.label, label) &&
               json_array_size(rec.meta.tags) == 2;
    record_free(&rec);
    return same;
}

/* Label patches with their 1st, 2nd, ... allocation failing, a new label each try. */
static void patch_under_faults(registry *g, const char *id, const char *label)
{
    char current[64], next[64];
    snprintf(current, sizeof current, "%s", label);
    int failures = 0;
    long n = 1;
    for (; n < 100000; n++) {
        skull_meta patch;
        meta_init(&patch);
        swkdd_error e = {0};
        snprintf(next, sizeof next, "patched, try %ld", n);
        meta_set_text(&patch, "label", next, &e);
        skull_record out;
        memset(&out, 0, sizeof out);
        int audited = audit_rows(g, id, "patch");
        audit_entry a = {.key_name = "oom-test", .client = "local", .action = "patch",
                         .status = 200};
        alloc_faults_arm(n);
        int rc = registry_patch(g, id, &patch, &out, audit_hook, &a, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        if (rc == 1) {
            record_free(&out);
            CHECK(stored_label(g, id, next) && index_has_label(g, id, next) &&
                      audit_rows(g, id, "patch") == audited + 1,
                  "allocation %ld: patch acknowledged but not stored whole or not in the index", n);
            snprintf(current, sizeof current, "%s", next);
        } else {
            failures++;
            CHECK(rc < 0 && e.text[0], "allocation %ld: patch failed without an error", n);
            CHECK(stored_label(g, id, current), "allocation %ld failed (%s) yet the stored record "
                                                "changed", n, e.text);
            CHECK(index_has_label(g, id, current), "allocation %ld failed yet the index changed", n);
            CHECK(audit_rows(g, id, "patch") == audited, "allocation %ld failed yet an audit row "
                                                         "was committed", n);
        }
        meta_free(&patch);
        if (!reached)
            break;
    }
    CHECK(failures > 0 && n < 100000, "the patch sweep failed %d tries of %ld", failures, n);
}

/* The start-up load with each allocation failing in turn: every record in the index with
 * its tags (a row without them would drop out of tag-filtered searches), or an error. */
static void load_under_faults(int count)
{
    int refused = 0;
    long n = 1;
    for (; n < 1000000; n++) {
        swkdd_error e = {0};
        registry *g = registry_open(path, 0, NULL, &e);
        if (!g)
            break;
        alloc_faults_arm(n);
        int64_t loaded = registry_load(g, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        if (loaded >= 0) {
            /* every record carries the tag "oom" (fill_new): all of them must be found by it */
            index_filter f;
            index_filter_init(&f);
            f.tag = "oom";
            static const double zero[4096];
            index_hit *hits = calloc((size_t)count, sizeof *hits);
            int found = -1;
            if (hits && skull_index_search(registry_index(g), SWKDD_VARIANT_SWKDD, zero, count,
                                           INFINITY, &f, hits, &found, NULL, &e) < 0)
                found = -1;
            if (hits && found > 0)
                index_hits_free(hits, found);
            free(hits);
            CHECK(loaded == count && found == count, "allocation %ld: the load answered %lld of "
                  "%d records, %d with their tags", n, (long long)loaded, count, found);
        } else {
            refused++;
            CHECK(e.text[0] != 0, "allocation %ld: a refused load without a message", n);
        }
        registry_close(g);
        if (!reached)
            break;
    }
    CHECK(refused > 0 && n < 1000000, "the load sweep refused %d of %ld tries", refused, n);
}

/* The ranked search (search.h, as POST /v1/search runs it) with its 1st, 2nd, ...
 * allocation failing: the whole answer, as without a fault, or NULL with an error whose
 * status is 503 out_of_memory; never NULL without an error, which the route would send
 * as a success status with an error body. */
static void search_under_faults(registry *g)
{
    double q[4096];
    swkdd_error e = {0};
    index_filter f;
    index_filter_init(&f);
    swkdd_descriptor *d = synth_descriptor_of(123);
    swkdd_descriptor_comparable(d, SWKDD_VARIANT_SWKDD, q);
    swkdd_descriptor_free(d);
    json_t *want = search_ranked(g, SWKDD_VARIANT_SWKDD, 5, 0.0, &f, q, &e);
    CHECK(json_array_size(json_object_get(want, "results")) == 5, "a search: %s", e.text);
    json_object_del(want, "scan_ms");
    long n = 1;
    int refused = 0;
    for (; want && n < 100000; n++) {
        swkdd_error fe = {0};
        alloc_faults_arm(n);
        json_t *got = search_ranked(g, SWKDD_VARIANT_SWKDD, 5, 0.0, &f, q, &fe);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        json_object_del(got, "scan_ms");
        if (got)
            CHECK(json_equal(got, want), "allocation %ld: an answer that is not the whole one", n);
        else
            CHECK(app_error_http_status(fe.code) == 503 && !strcmp(app_error_code_name(fe.code),
                                                                  "out_of_memory"),
                  "allocation %ld: no answer, error code %d (HTTP %d) \"%s\"", n, fe.code,
                  app_error_http_status(fe.code), fe.text);
        refused += got == NULL;
        json_decref(got);
        if (!reached)
            break;
    }
    CHECK(refused > 0 && n < 100000, "the search sweep refused %d of %ld tries", refused, n);
    json_decref(want);
}

/* A new index with each allocation failing in turn says it ran out of memory; a bad bin
 * count is the caller's error, and says which. */
static void test_index_new(void)
{
    long n = 1;
    for (; n < 1000; n++) {
        swkdd_error e = {0};
        alloc_faults_arm(n);
        skull_index *ix = skull_index_new(64, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        CHECK(ix || (e.code == SWKDD_ERR_NOMEM && strstr(e.text, "out of memory")),
              "allocation %ld: a new index failed with code %d \"%s\"", n, e.code, e.text);
        skull_index_free(ix);
        if (!reached)
            break;
    }
    CHECK(n > 1 && n < 1000, "the new-index sweep ended (%ld tries)", n);
    swkdd_error e = {0};
    CHECK(!skull_index_new(0, &e) && e.code == SWKDD_ERR_USAGE && strstr(e.text, "0 bins"),
          "0 bins: code %d \"%s\"", e.code, e.text);
}

/* A read's audit facts through the HTTP layer (http_offline_handle, the daemon's own
 * routing and answering): the answer goes out with its whole trail, or is a 503
 * out_of_memory; a 200 whose audit row would lack the ids it showed is the failure. */
static int audit_seen_status, audit_seen_whole;

static http_result read_with_audit(void *ctx, http_request *r)
{
    (void)ctx;
    http_audit_set(r, "top_ids", json_pack("[s, s]", "sk_first", "sk_second"));
    http_audit_set(r, "query_sha256", json_string("0123"));
    http_json(r, 200, json_pack("{s:[s, s]}", "results", "sk_first", "sk_second"));
    return HTTP_DONE;
}

static void audit_answering(void *ctx, http_request *r)
{
    (void)ctx;
    json_t *top = http_audit_get(r, "top_ids");
    audit_seen_status = http_status(r);
    audit_seen_whole = json_array_size(top) == 2 &&
                       json_string_value(http_audit_get(r, "query_sha256")) != NULL;
}

static void test_audit_facts(void)
{
    static const http_route routes[] = {{"POST", "/read", "read", read_with_audit, 0, 0}};
    logger *log = logger_new(LOG_ERROR, 0);
    http_options opt = {.routes = routes, .nroutes = 1, .log = log, .answering = audit_answering};
    swkdd_error e = {0};
    http_server *hs = http_offline_start(&opt, &e);
    CHECK(hs != NULL, "offline HTTP: %s", e.text);
    long n = 1;
    int refused = 0;
    for (; hs && n < 10000; n++) {
        http_answer a;
        audit_seen_status = -1;
        alloc_faults_arm(n);
        int rc = http_offline_handle(hs, "POST", "/read", NULL, 0, "", 0, &a);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        if (rc == 0 || audit_seen_status >= 0) {
            CHECK((audit_seen_status == 200 && audit_seen_whole) ||
                      (audit_seen_status == 503 && (rc < 0 || strstr(a.body, "out_of_memory"))),
                  "allocation %ld: answered %d with the audit facts %s", n, audit_seen_status,
                  audit_seen_whole ? "whole" : "incomplete");
            refused += audit_seen_status == 503;
        }
        http_answer_free(&a);
        if (!reached)
            break;
    }
    CHECK(refused > 0 && n < 10000, "the audit-facts sweep refused %d of %ld tries", refused, n);
    http_stop(hs);
    logger_free(log);
}

static void test_enrol_and_patch(void)
{
    swkdd_error e = {0};
    registry *g = registry_open(path, STORE_CREATE, NULL, &e);
    CHECK(g != NULL, "open: %s", e.text);
    if (!g)
        return;
    int index_hit = 0;
    int failures = enrol_under_faults(g, 1, "first enrolment", &index_hit);
    CHECK(failures > 0 && index_hit, "the first enrolment's sweep reached the index's growth "
                                      "(%d failed tries)", failures);
    /* fill the first tile of rows so that the next enrolment must grow every array */
    char last[SKULL_ID_SIZE] = "";
    while (skull_index_count(registry_index(g)) < 256) {
        uint64_t seed = 100 + skull_index_count(registry_index(g));
        swkdd_descriptor *d = synth_descriptor_of(seed);
        char bytes[64], existing[SKULL_ID_SIZE];
        snprintf(bytes, sizeof bytes, "# filler %llu\n", (unsigned long long)seed);
        skull_new r;
        fill_new(&r, d, bytes, "filler");
        int rc = registry_enrol(g, &r, NULL, NULL, existing, &e);
        CHECK(rc == 0, "filler enrolment: %s", e.text);
        acknowledged += rc == 0;
        snprintf(last, sizeof last, "%s", r.id);
        free_new(&r);
        swkdd_descriptor_free(d);
        if (rc)
            break;
    }
    index_hit = 0;
    failures = enrol_under_faults(g, 2, "enrolment 257", &index_hit);
    CHECK(failures > 0 && index_hit, "enrolment 257's sweep reached the index's growth "
                                      "(%d failed tries)", failures);
    patch_under_faults(g, last, "filler");
    int count = stored_count(g);
    registry_close(g);

    g = registry_open(path, 0, NULL, &e);
    int64_t loaded = g ? registry_load(g, &e) : -1;
    CHECK(loaded == count && count == (int)acknowledged, "a reopened registry loads what was "
          "acknowledged: %lld of %d (%zu acknowledged)", (long long)loaded, count, acknowledged);
    if (loaded > 0)
        search_under_faults(g);
    registry_close(g);
    load_under_faults(count);
}

/* The audit's warning codes built with each allocation failing in turn: the whole object,
 * or the marker (json_false) that fails the row; and a write given the marker is refused
 * whole. */
static void test_audit_marker(void)
{
    json_t *list = warnings_of_counts(500, 1000);
    int lost = 0;
    long n = 1;
    for (; n < 100000; n++) {
        json_t *warned = NULL;
        alloc_faults_arm(n);
        audit_add_warnings(&warned, "record", list);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        const char *code =
            json_string_value(json_array_get(json_object_get(warned, "record"), 0));
        lost += warned == json_false();
        CHECK(warned == json_false() || (code && !strcmp(code, "coarse_mesh")),
              "allocation %ld: the audit warnings are neither whole nor marked lost", n);
        json_decref(warned);
        if (!reached)
            break;
    }
    CHECK(lost > 0 && n < 100000, "the marker sweep lost %d of %ld", lost, n);
    json_decref(list);
    swkdd_error e = {0};
    registry *g = registry_open(path, 0, NULL, &e);
    if (!g)
        return;
    swkdd_descriptor *d = synth_descriptor_of(77);
    skull_new r;
    fill_new(&r, d, "# marked\n", "marked");
    audit_entry a = {.key_name = "oom-test", .client = "local", .action = "enrol",
                     .status = 201, .warnings = json_false()};
    char existing[SKULL_ID_SIZE];
    int before = stored_count(g);
    int rc = registry_enrol(g, &r, audit_hook, &a, existing, &e);
    CHECK(rc < 0 && e.code == SWKDD_ERR_NOMEM && stored_count(g) == before &&
              indexed(g, r.id) == 0,
          "an enrolment whose audit warnings were lost is refused whole (rc %d: %s)", rc, e.text);
    free_new(&r);
    swkdd_descriptor_free(d);
    registry_close(g);
}

/* The job with this id read back as the runner reads it: 1 whole (its manifest, and every
 * entry with the two metadata fields it was given), 0 read but not whole, -1 not there,
 * -2 the read failed (e says why). */
static int read_job(store *st, const char *id, const char *manifest, int entries,
                    swkdd_error *e)
{
    store_conn *r = store_reader(st, e);
    job_row got;
    job_entry_row *rows = NULL;
    int count = 0, found = r ? store_job_get(r, id, 0, &got, e) : -2, rc = found ? -2 : -1;
    if (found == 1 && store_job_entries(r, got.pk, &rows, &count, e) == 0) {
        rc = got.manifest && !strcmp(got.manifest, manifest) && count == entries;
        for (int i = 0; rc && i < count; i++)
            rc = rows[i].name && json_object_size(rows[i].metadata) == 2;
    }
    if (found == 1)
        job_row_free(&got);
    job_entries_free(rows, count);
    store_release(st, r);
    return rc;
}

enum { JOB_ENTRIES = 5 };

/* A job row and its entries as job creation inserts them, in one transaction; meta: the
 * entries' manifest fields (made by the caller, before any allocation is set to fail). */
static int insert_job(store *st, job_row *j, json_t *const meta[JOB_ENTRIES], swkdd_error *e)
{
    memset(j, 0, sizeof *j);
    make_id("job_", j->id, sizeof j->id);
    snprintf(j->status, sizeof j->status, "queued");
    j->archive_name = "skulls.zip";
    j->manifest = "id,label\n";
    snprintf(j->archive_format, sizeof j->archive_format, "zip");
    j->total = JOB_ENTRIES;
    now_iso8601(j->created_at);
    job_entry_new en[JOB_ENTRIES];
    for (int i = 0; i < JOB_ENTRIES; i++)
        en[i] = (job_entry_new){.seq = i, .name = "s.obj", .size = 10, .metadata = meta[i],
                                .status = "pending"};
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0 && (rc = store_job_insert(w, j, en, JOB_ENTRIES, "zip", 3, e)) == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    return rc;
}

/* Job creation and the runner's read-back, each with every allocation failing in turn:
 * each is whole or an error, never a job or an entry silently without its manifest
 * fields. */
static void test_jobs(void)
{
    swkdd_error e = {0};
    registry *g = registry_open(path, 0, NULL, &e);
    CHECK(g != NULL, "open: %s", e.text);
    if (!g)
        return;
    store *st = registry_store(g);
    json_t *meta[JOB_ENTRIES];
    for (int i = 0; i < JOB_ENTRIES; i++)
        meta[i] = json_pack("{s:s, s:s}", "label", "from the manifest", "case_number", "C-1");
    job_row j;
    int inserts_refused = 0;
    long n = 1;
    for (; n < 100000; n++) {
        alloc_faults_arm(n);
        int rc = insert_job(st, &j, meta, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        swkdd_error re = {0};
        int whole = read_job(st, j.id, j.manifest, JOB_ENTRIES, &re);
        if (rc == 0) {
            CHECK(whole == 1, "allocation %ld: a job insert succeeded but reads back %d", n, whole);
        } else {
            inserts_refused++;
            CHECK(whole == -1 && e.text[0], "allocation %ld: a refused job insert left a job (%d) "
                                            "or no message", n, whole);
        }
        if (!reached)
            break;
    }
    CHECK(inserts_refused > 0 && n < 100000, "the job insert sweep refused %d tries of %ld",
          inserts_refused, n);
    int rc = insert_job(st, &j, meta, &e);
    CHECK(rc == 0, "job insert: %s", e.text);
    for (int i = 0; i < JOB_ENTRIES; i++)
        json_decref(meta[i]);
    n = 1;
    int failures = 0;
    for (; rc == 0 && n < 100000; n++) {
        swkdd_error re = {0};
        alloc_faults_arm(n);
        int whole = read_job(st, j.id, j.manifest, JOB_ENTRIES, &re);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        failures += whole == -2;
        CHECK(whole == 1 || (whole == -2 && re.text[0]),
              "allocation %ld: a job read was neither whole nor a failure with a message (%d)",
              n, whole);
        if (!reached)
            break;
    }
    CHECK(failures > 0 && n < 100000, "the job read sweep failed %d tries of %ld", failures, n);
    registry_close(g);
}

/* jb_dumps under every allocation failure: NULL, or a text that gives the value back. Plain
 * json_dumps does not always (json_build.h), which is what this guards, with the program's
 * allocator installed (plain 0: the daemon's case) and without it (1: the read-back). */
static void dumps_under_faults(int plain)
{
    if (plain)
        alloc_faults_route_jansson_plain();
    swkdd_params p;
    swkdd_params_init(&p);
    json_t *v = params_to_json(&p, SWKDD_FORMAT_VERSION);
    int refused = 0, whole = 0;
    long n = 1;
    for (; v && n < 100000; n++) {
        alloc_faults_arm(n);
        char *text = jb_dumps(v, JSON_COMPACT | JSON_SORT_KEYS);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        json_t *back = text ? json_loads(text, 0, NULL) : NULL;
        refused += !text;
        whole += text && back && json_equal(v, back);
        CHECK(!text || (back && json_equal(v, back)), "allocation %ld: a damaged text: %s", n,
              text);
        json_decref(back);
        free(text);
        if (!reached)
            break;
    }
    CHECK(refused > 0 && whole > 0, "the dump sweep (plain %d) refused %d and wrote %d", plain,
          refused, whole);
    json_decref(v);
    alloc_faults_route_jansson();
}

static void test_dumps_under_faults(void)
{
    dumps_under_faults(0);
    dumps_under_faults(1);
}

/* d's vectors under parameters p (the spectrum recomputed when p is lumped). */
static swkdd_descriptor *under(const swkdd_descriptor *d, const swkdd_params *p)
{
    int k = 0;
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    int lumped = p->spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED;
    return swkdd_descriptor_from_parts(
        p, SWKDD_FORMAT_VERSION, ev, k, swkdd_descriptor_vector(d, SWKDD_VARIANT_SWKDD),
        swkdd_descriptor_vector(d, SWKDD_VARIANT_CDF), swkdd_descriptor_vector(d, SWKDD_VARIANT_SVD),
        lumped ? NULL : swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM), p->bins, NULL, NULL);
}

/* FILE: a format-2 database of `count` records (open holes, lumped mass) whose new
 * descriptors are all staged already, so that registry_upgrade only moves them. */
static void make_staged_format_2(const char *file, int count)
{
    swkdd_params old;
    swkdd_params_init(&old);
    old.holes = SWKDD_HOLES_OPEN;
    old.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    old.fairing = SWKDD_FAIRING_NONE;
    swkdd_error e = {0};
    registry *g = registry_open(file, STORE_CREATE, &old, &e);
    CHECK(g != NULL, "template: %s", e.text);
    json_t *stats = json_pack("{s:i}", "vertices", 4242);
    for (int i = 0; g && i < count; i++) {
        swkdd_descriptor *now = synth_descriptor_of(900 + (uint64_t)i), *d = under(now, &old);
        char bytes[64], existing[SKULL_ID_SIZE];
        snprintf(bytes, sizeof bytes, "v 0 0 %d\n", i);
        skull_new r;
        fill_new(&r, d, bytes, "upgrade");
        int64_t pk = 0;
        CHECK(registry_enrol(g, &r, NULL, NULL, existing, &e) == 0 &&
                  registry_find_mesh(g, r.mesh_sha256, existing, &e) == 1,
              "template record %d: %s", i, e.text);
        store_conn *w = store_writer_lock(registry_store(g));
        pk = i + 1;
        CHECK(store_redescribe_stage(w, pk, now, stats, NULL, &e) == 0, "staged %d: %s", i,
              e.text);
        store_writer_unlock(registry_store(g));
        free_new(&r);
        swkdd_descriptor_free(d);
        swkdd_descriptor_free(now);
    }
    json_decref(stats);
    registry_close(g);
    sqlite3 *db = NULL;
    CHECK(sqlite3_open(file, &db) == SQLITE_OK &&
              sqlite3_exec(db, "UPDATE meta SET value = json_remove(json_set(value, '$.version', "
                               "2), '$.holes') WHERE key = 'params'; UPDATE skulls SET "
                               "descriptor_version = 2, params = json_set(params, '$.version', 2)",
                           NULL, NULL, NULL) == SQLITE_OK,
          "template made format 2");
    sqlite3_close(db);
}


/* Copies a closed database file (its WAL folded in by registry_close) over another,
 * removing the other's WAL and shared-memory files, which would belong to the old one. */
static int copy_file(const char *from, const char *to)
{
    char side[260];
    snprintf(side, sizeof side, "%s-wal", to);
    unlink(side);
    snprintf(side, sizeof side, "%s-shm", to);
    unlink(side);
    FILE *in = fopen(from, "rb"), *out = in ? fopen(to, "wb") : NULL;
    char buf[65536];
    size_t n;
    int ok = in && out;
    while (ok && (n = fread(buf, 1, sizeof buf, in)) > 0)
        ok = fwrite(buf, 1, n, out) == n;
    if (in)
        fclose(in);
    if (out && fclose(out) != 0)
        ok = 0;
    return ok ? 0 : -1;
}

/* The move under every allocation failure: after a failed try the database is as it was
 * (format 2, its staged rows, no audit row) and a retry can move it; after a successful
 * one it is format 3 with capped holes, nothing staged and one audit row. */
static void test_upgrade_move(void)
{
    enum { RECORDS = 3 };
    char tmpl[200], file[200];
    snprintf(tmpl, sizeof tmpl, "%s/upgrade-template.db", dir);
    snprintf(file, sizeof file, "%s/upgrade.db", dir);
    make_staged_format_2(tmpl, RECORDS);
    int fresh = 1, failed = 0;
    long n = 1;
    for (; n < 1000000; n++) {
        if (fresh && copy_file(tmpl, file) < 0)
            break;
        swkdd_error e = {0};
        registry *g = registry_open(file, 0, NULL, &e);
        CHECK(g && registry_upgrade_pending(g), "allocation %ld: pending (%s)", n, e.text);
        if (!g)
            break;
        registry_upgrade_opts o = {.threads = 1, .who = "local:oom"};
        registry_upgrade_result res;
        alloc_faults_arm(n);
        int rc = registry_upgrade(g, &o, &res, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        registry_close(g);
        long long version = dbv_file_scalar(file, "SELECT json_extract(value, '$.version') FROM meta "
                                         "WHERE key = 'params'");
        long long staged = dbv_file_scalar(file, "SELECT count(*) FROM redescribe_staging");
        long long audited = dbv_file_scalar(file, "SELECT count(*) FROM audit WHERE action = 'redescribe'");
        long long capped = dbv_file_scalar(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7 "
                                        "AND json_extract(params, '$.holes') = 'capped'");
        if (rc < 0) {
            failed++;
            CHECK(e.text[0] && version == 2 && staged == RECORDS && audited == 0 && capped == 0,
                  "allocation %ld: a failed move left the database as it was (version %lld, "
                  "%lld staged, %lld audited, %lld capped: %s)", n, version, staged, audited,
                  capped, e.text);
        } else {
            CHECK(res.redescribed == RECORDS && version == SWKDD_FORMAT_VERSION && staged == 0 && audited == 1 &&
                      capped == RECORDS,
                  "allocation %ld: a move done is whole (%lld moved, version %lld, %lld staged, "
                  "%lld audited, %lld capped: %s)", n, (long long)res.redescribed, version, staged,
                  audited, capped, res.message);
        }
        fresh = rc == 0;
        if (!reached)
            break;
    }
    CHECK(failed > 0 && n < 1000000, "the move sweep failed %d of %ld tries", failed, n);
}

int main(void)
{
    alloc_faults_route_jansson();
    if (!mkdtemp(dir))
        return 1;
    snprintf(path, sizeof path, "%s/swkdd.db", dir);
    test_index_new();
    test_audit_facts();
    test_enrol_and_patch();
    test_jobs();
    test_audit_marker();
    test_dumps_under_faults();
    test_upgrade_move();
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report("test_registry_oom");
}
