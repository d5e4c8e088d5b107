/*
 * test_faults.c — kill -9 at random (seeded) moments while the daemon enrols meshes and
 * descriptors, edits and deletes records and runs bulk jobs, FAULT_ROUNDS times (default
 * 12; `make soak` runs 40). After every crash, on the file as the crash left it:
 * integrity and the other consistency checks of db_verify.h; every acknowledged
 * enrolment present and bit for bit what was sent; every acknowledged patch and delete
 * applied; every unacknowledged enrolment either complete or absent; each bulk job's
 * entries telling exactly what was done (every entry marked done has its record, and
 * there are exactly as many job records as done entries). At the end a restarted daemon
 * finishes every job, with nothing enrolled twice and nothing lost.
 *
 * test_server_crash.c kills at three fixed moments; this one varies the moment and the
 * mix, so between them the fixed cases stay reproducible and the random ones widen.
 */
#include <pthread.h>

#include "archive_builder.h"
#include "check.h"
#include "db_verify.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "server_harness.h"
#include "synth_descriptor.h"

enum { UPLOADS = 3, DESCRIPTORS = 3, EDITS = 2, JOB_ENTRIES = 8, MAX_REQ = 16, MAX_RECS = 4096,
       MAX_JOBS = 64 };
enum { KIND_MESH, KIND_DESC };
enum { LIVE, DELETED, UNSURE };

typedef struct {
    char id[SKULL_ID_SIZE];
    int kind, state, patched; /* patched: 1 label "fault N", -1 unknown */
    uint64_t seed;
    int label_round;
} frec;

static daemon_t D;
static frec recs[MAX_RECS];
static int nrecs;
static uint64_t unacked[MAX_RECS][2]; /* kind, seed of enrolments without an answer */
static int nunacked;
static char jobs[MAX_JOBS][64];
static int njobs;

static char *descriptor_body(uint64_t seed, size_t *size)
{
    swkdd_descriptor *d = synth_descriptor_of(seed);
    json_t *o = descriptor_to_json(d, NULL, NULL, 0);
    swkdd_descriptor_free(d);
    char *text = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    *size = strlen(text);
    return text;
}

/* A fresh bulk-job archive of JOB_ENTRIES distinct spheres. */
static char *job_archive(int job, size_t *size)
{
    arc_entry en[JOB_ENTRIES];
    char *b[JOB_ENTRIES], names[JOB_ENTRIES][32];
    size_t s[JOB_ENTRIES];
    for (int i = 0; i < JOB_ENTRIES; i++) {
        b[i] = meshgen_sphere_obj(4, 5000000 + 100 * (uint64_t)job + (uint64_t)i, &s[i]);
        snprintf(names[i], sizeof names[i], "job%d/e%02d.obj", job, i);
        en[i] = (arc_entry){names[i], b[i], s[i], 0};
    }
    char *a = arc_build(en, JOB_ENTRIES, 0, size);
    for (int i = 0; i < JOB_ENTRIES; i++)
        free(b[i]);
    return a;
}

/* ---- one round's requests ---- */
typedef struct {
    http_req_spec req[MAX_REQ];
    http_resp resp[MAX_REQ];
    char *body[MAX_REQ], path[MAX_REQ][96];
    int n, what[MAX_REQ], rec[MAX_REQ]; /* what: 0 upload, 1 descriptor, 2 patch, 3 delete, 4 job */
    uint64_t seed[MAX_REQ];
} round_batch;

static void *send_batch(void *arg)
{
    round_batch *b = arg;
    http_many(&D, b->req, b->resp, b->n);
    return NULL;
}

static int pick_live(uint64_t *rng, const int *taken, int ntaken)
{
    for (int tries = 0; tries < 50 && nrecs; tries++) {
        int i = (int)(synth_uniform(rng) * nrecs) % nrecs, dup = 0;
        for (int k = 0; k < ntaken; k++)
            dup |= taken[k] == i;
        if (recs[i].state == LIVE && !dup)
            return i;
    }
    return -1;
}

static void add(round_batch *b, int what, uint64_t seed, int rec, const char *method,
                const char *ctype, char *body, size_t len)
{
    int i = b->n++;
    b->what[i] = what;
    b->seed[i] = seed;
    b->rec[i] = rec;
    b->body[i] = body;
    if (what == 2 || what == 3)
        snprintf(b->path[i], sizeof b->path[i], "/v1/skulls/%s", recs[rec].id);
    else
        snprintf(b->path[i], sizeof b->path[i], what == 4 ? "/v1/jobs" : "/v1/skulls");
    b->req[i] = (http_req_spec){method, b->path[i], ctype, body, len};
}

static void build_round(round_batch *b, int round, uint64_t *rng, int with_job)
{
    memset(b, 0, sizeof *b);
    size_t len;
    for (int i = 0; i < UPLOADS; i++) {
        uint64_t seed = 1000 * (uint64_t)round + (uint64_t)i + 1;
        char *body = meshgen_sphere_obj(3, seed, &len);
        add(b, 0, seed, -1, "POST", "model/obj", body, len);
    }
    for (int i = 0; i < DESCRIPTORS; i++) {
        uint64_t seed = ((uint64_t)round << 32) + (uint64_t)i * 7919 + 12345;
        char *body = descriptor_body(seed, &len); /* before len is read */
        add(b, 1, seed, -1, "POST", "application/json", body, len);
    }
    int taken[2 * EDITS], ntaken = 0;
    for (int i = 0; i < 2 * EDITS; i++) {
        int r = pick_live(rng, taken, ntaken);
        if (r < 0)
            break;
        taken[ntaken++] = r;
        if (i < EDITS) {
            char *body = malloc(64);
            snprintf(body, 64, "{\"label\":\"fault %d\"}", round);
            add(b, 2, 0, r, "PATCH", "application/json", body, strlen(body));
        } else {
            add(b, 3, 0, r, "DELETE", NULL, NULL, 0);
        }
    }
    if (with_job && njobs < MAX_JOBS) {
        char *a = job_archive(round, &len);
        add(b, 4, (uint64_t)round, -1, "POST", "application/gzip", a, len);
    }
}

/* Applies what the answers acknowledged to the bookkeeping. */
static void record_answers(round_batch *b, int round)
{
    for (int i = 0; i < b->n; i++) {
        http_resp *r = &b->resp[i];
        int w = b->what[i];
        json_t *j = resp_json(r);
        const char *id = json_string_value(json_object_get(j, "id"));
        if ((w == 0 || w == 1) && r->status == 201 && id && nrecs < MAX_RECS) {
            recs[nrecs] = (frec){.kind = w == 0 ? KIND_MESH : KIND_DESC, .seed = b->seed[i]};
            snprintf(recs[nrecs++].id, SKULL_ID_SIZE, "%s", id);
        } else if ((w == 0 || w == 1) && nunacked < MAX_RECS) {
            CHECK(r->status == 0 || r->status == 503, "round %d: enrolment answered %ld: %.200s",
                  round, r->status, r->body ? r->body : "");
            unacked[nunacked][0] = (uint64_t)w;
            unacked[nunacked++][1] = b->seed[i];
        } else if (w == 2) {
            recs[b->rec[i]].patched = r->status == 200 ? 1 : -1;
            recs[b->rec[i]].label_round = round;
        } else if (w == 3) {
            recs[b->rec[i]].state = r->status == 204 ? DELETED : UNSURE;
        } else if (w == 4 && r->status == 202 && id) {
            snprintf(jobs[njobs++], sizeof jobs[0], "%s", id);
        }
        json_decref(j);
        http_resp_free(r);
        free(b->body[i]);
    }
}

/* ---- the checks on the file ---- */
static int id_by_descriptor(sqlite3 *db, uint64_t seed, char id[SKULL_ID_SIZE])
{
    swkdd_descriptor *d = synth_descriptor_of(seed);
    char sha[65];
    descriptor_sha256(d, sha);
    swkdd_descriptor_free(d);
    sqlite3_stmt *st;
    int found = 0;
    if (sqlite3_prepare_v2(db, "SELECT id FROM skulls WHERE descriptor_sha256 = ?", -1, &st, NULL) == SQLITE_OK) {
        sqlite3_bind_text(st, 1, sha, -1, SQLITE_STATIC);
        while (sqlite3_step(st) == SQLITE_ROW)
            snprintf(id, SKULL_ID_SIZE, "%s", (const char *)sqlite3_column_text(st, 0)), found++;
        sqlite3_finalize(st);
    }
    return found;
}

static int label_is(sqlite3 *db, const char *id, const char *want)
{
    sqlite3_stmt *st;
    int same = 0;
    if (sqlite3_prepare_v2(db, "SELECT label FROM skulls WHERE id = ?", -1, &st, NULL) == SQLITE_OK) {
        sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
        same = sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0) &&
               !strcmp((const char *)sqlite3_column_text(st, 0), want);
        sqlite3_finalize(st);
    }
    return same;
}

/* 1 when the record of this enrolment holds exactly what was sent. */
static int intact(sqlite3 *db, int kind, uint64_t seed, const char *id)
{
    if (kind == KIND_DESC) {
        swkdd_descriptor *d = synth_descriptor_of(seed);
        int same = dbv_same_descriptor(db, id, d) == 1;
        swkdd_descriptor_free(d);
        return same;
    }
    size_t n;
    char *bytes = meshgen_sphere_obj(3, seed, &n);
    int same = dbv_same_original(db, id, bytes, n) == 1;
    free(bytes);
    return same;
}

static void check_acknowledged(sqlite3 *db, const char *what)
{
    int missing = 0, altered = 0, undeleted = 0, unpatched = 0, live = 0;
    for (int i = 0; i < nrecs; i++) {
        frec *r = &recs[i];
        int has = dbv_has(db, r->id);
        if (r->state == DELETED) {
            undeleted += has != 0;
            continue;
        }
        if (r->state == UNSURE) {
            altered += has == 1 && !intact(db, r->kind, r->seed, r->id);
            continue;
        }
        live++;
        if (has != 1) {
            missing++;
            continue;
        }
        altered += !intact(db, r->kind, r->seed, r->id);
        char label[32];
        snprintf(label, sizeof label, "fault %d", r->label_round);
        unpatched += r->patched == 1 && !label_is(db, r->id, label);
    }
    CHECK(missing == 0, "%s: %d of %d acknowledged live records missing", what, missing, live);
    CHECK(altered == 0, "%s: %d stored records differ from what was sent", what, altered);
    CHECK(undeleted == 0, "%s: %d acknowledged deletes undone", what, undeleted);
    CHECK(unpatched == 0, "%s: %d acknowledged patches lost", what, unpatched);
}

/* Unacknowledged enrolments: complete (intact, once) or absent. */
static void check_unacknowledged(sqlite3 *db, const char *what)
{
    int bad = 0, present = 0;
    for (int i = 0; i < nunacked; i++) {
        char id[SKULL_ID_SIZE] = "", sha[65];
        int n;
        if (unacked[i][0] == KIND_DESC) {
            n = id_by_descriptor(db, unacked[i][1], id);
        } else {
            size_t len;
            char *bytes = meshgen_sphere_obj(3, unacked[i][1], &len);
            sha256_hex(bytes, len, sha);
            free(bytes);
            n = dbv_id_by_sha(db, sha, id);
        }
        present += n > 0;
        bad += n > 1 || (n == 1 && !intact(db, (int)unacked[i][0], unacked[i][1], id));
    }
    CHECK(bad == 0, "%s: %d unacknowledged enrolments half there or twice", what, bad);
    (void)present;
}

/* Every job tells exactly what it did: done entries = job records, totals add up. */
static void check_jobs(sqlite3 *db, const char *what, int *unfinished)
{
    long long done = dbv_scalar(db, "SELECT count(*) FROM job_entries WHERE status = 'done'");
    long long recs_by_job = dbv_scalar(db, "SELECT count(*) FROM skulls WHERE source = 'job'");
    long long deleted_job_recs = dbv_scalar(
        db, "SELECT count(*) FROM job_entries e WHERE e.status = 'done' AND NOT EXISTS "
            "(SELECT 1 FROM skulls s WHERE s.id = e.skull_id)");
    CHECK(done == recs_by_job && deleted_job_recs == 0,
          "%s: %lld entries marked done, %lld records enrolled by jobs", what, done, recs_by_job);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM jobs j WHERE total != (SELECT count(*) FROM "
                         "job_entries e WHERE e.job = j.pk)") == 0,
          "%s: every job has all its entries", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM jobs j WHERE status = 'done' AND EXISTS (SELECT 1 "
                         "FROM job_entries e WHERE e.job = j.pk AND e.status = 'pending')") == 0,
          "%s: no finished job has pending entries", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM jobs j WHERE status IN ('queued', 'running') AND "
                         "NOT EXISTS (SELECT 1 FROM job_archives a WHERE a.job = j.pk)") == 0,
          "%s: every unfinished job still has its archive", what);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM job_entries WHERE status IN ('duplicate', 'failed')") == 0,
          "%s: no job entry enrolled twice or failed", what);
    if (unfinished)
        *unfinished = (int)dbv_scalar(db, "SELECT count(*) FROM jobs WHERE status IN ('queued', 'running')");
}

static void check_file(const char *what, int *unfinished)
{
    sqlite3 *db = dbv_open(D.db);
    if (!db)
        return;
    dbv_check_all(db, what);
    check_acknowledged(db, what);
    check_unacknowledged(db, what);
    check_jobs(db, what, unfinished);
    sqlite3_close(db);
}

/* The restarted daemon finishes every job; 1 when all are done. */
static int wait_jobs(void)
{
    for (int i = 0; i < 6000; i++) { /* up to 300 s (sanitizer builds are slow) */
        sqlite3 *db = dbv_open(D.db);
        long long left = db ? dbv_scalar(db, "SELECT count(*) FROM jobs WHERE status IN ('queued', 'running')") : -1;
        sqlite3_close(db);
        if (left == 0)
            return 1;
        harness_sleep_ms(50);
    }
    return 0;
}

int main(void)
{
    const char *env = getenv("FAULT_ROUNDS"), *seed_env = getenv("FAULT_SEED");
    int rounds = env && atoi(env) > 0 ? atoi(env) : 12;
    uint64_t seed = seed_env && *seed_env ? strtoull(seed_env, NULL, 0) : 424242;
    uint64_t rng = seed | 1;
    if (daemon_init(&D, "faults") < 0)
        return 1;
    const char *args[] = {"--quiet", "--workers", "2", "--queue", "16", NULL};
    int kills_in_job = 0;
    for (int round = 0; round < rounds; round++) {
        char what[64];
        snprintf(what, sizeof what, "round %d", round);
        CHECK(daemon_start(&D, args) == 0, "%s: the daemon starts after the crash", what);
        if (!D.pid)
            break;
        round_batch b;
        build_round(&b, round, &rng, round % 3 == 0 || synth_uniform(&rng) < 0.25);
        int delay = (int)(synth_uniform(&rng) * 2500.0);
        pthread_t t;
        pthread_create(&t, NULL, send_batch, &b);
        harness_sleep_ms(delay);
        sqlite3 *peek = dbv_open(D.db); /* was a job running when we pulled the plug? */
        kills_in_job += peek && dbv_scalar(peek, "SELECT count(*) FROM jobs WHERE status = 'running'") > 0;
        sqlite3_close(peek);
        daemon_kill9(&D);
        pthread_join(t, NULL);
        record_answers(&b, round);
        check_file(what, NULL);
    }
    CHECK(daemon_start(&D, args) == 0, "the daemon starts after the last crash");
    int unfinished = -1;
    if (D.pid) {
        CHECK(wait_jobs(), "every bulk job finishes after the crashes");
        for (int i = 0; i < njobs; i++) {
            char path[96];
            http_resp r;
            snprintf(path, sizeof path, "/v1/jobs/%.60s", jobs[i]);
            http_do(&D, "GET", path, NULL, NULL, 0, &r);
            json_t *j = resp_json(&r);
            CHECK(r.status == 200 && json_integer_value(json_object_get(j, "done")) == JOB_ENTRIES &&
                      json_integer_value(json_object_get(j, "duplicates")) == 0,
                  "job %s: all %d entries done once: %.300s", jobs[i], JOB_ENTRIES, r.body ? r.body : "");
            json_decref(j);
            http_resp_free(&r);
        }
        CHECK(daemon_stop(&D) == 0, "graceful stop after the crashes");
        check_file("after the last restart", &unfinished);
        CHECK(unfinished == 0, "no job left unfinished: %d", unfinished);
    }
    int live = 0;
    for (int i = 0; i < nrecs; i++)
        live += recs[i].state == LIVE;
    printf("  seed %llu, %d kills (%d with a bulk job unfinished): %d enrolments acknowledged (%d live), "
           "%d unanswered, %d jobs acknowledged\n", (unsigned long long)seed, rounds, kills_in_job,
           nrecs, live, nunacked, njobs);
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    return check_report("test_faults");
}
