/*
 * test_server_crash.c — kill -9 in the middle of enrolments and of a bulk job, three
 * times at different moments; after each crash the database must pass PRAGMA
 * integrity_check, no record may lack its descriptor or (when it has one) its original,
 * stored bytes must match their SHA-256, every enrolment that was acknowledged (201)
 * must be there, and the restarted daemon must finish the job.
 */
#include <pthread.h>
#include <sqlite3.h>

#include "archive_builder.h"
#include "check.h"
#include "db_verify.h"
#include "meshgen.h"
#include "server_harness.h"
#include "sha256.h"
#include "swkdd.h"

enum { UPLOADS = 6, JOB_ENTRIES = 10, ROUNDS = 3 };

static daemon_t D;

typedef struct {
    http_req_spec req[UPLOADS];
    http_resp resp[UPLOADS];
} batch;

static void *send_batch(void *arg)
{
    batch *b = arg;
    http_many(&D, b->req, b->resp, UPLOADS);
    return NULL;
}

/* The consistency checks on the database file as the crash left it. */
static void check_db(int round, char acked[][64], int nacked)
{
    sqlite3 *db;
    if (sqlite3_open_v2(D.db, &db, SQLITE_OPEN_READWRITE, NULL) != SQLITE_OK) {
        CHECK(0, "round %d: open the database: %s", round, sqlite3_errmsg(db));
        return;
    }
    sqlite3_stmt *st;
    const char *ic = "?";
    if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        ic = (const char *)sqlite3_column_text(st, 0);
    CHECK(!strcmp(ic, "ok"), "round %d: integrity_check: %s", round, ic);
    sqlite3_finalize(st);
    CHECK(dbv_scalar(db, "PRAGMA foreign_key_check") == -1, "round %d: foreign keys consistent", round);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_vectors v ON v.skull = s.pk "
                     "WHERE v.skull IS NULL") == 0, "round %d: no record lacks its descriptor", round);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_spectra v ON v.skull = s.pk "
                     "WHERE v.skull IS NULL") == 0, "round %d: no record lacks its eigenvalues", round);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM skulls s LEFT JOIN skull_meshes m ON m.skull = s.pk "
                     "WHERE s.has_original = 1 AND m.skull IS NULL") == 0,
          "round %d: no record lacks its original", round);
    CHECK(dbv_scalar(db, "SELECT count(*) FROM job_entries e LEFT JOIN skulls s ON s.id = e.skull_id "
                     "WHERE e.status = 'done' AND s.pk IS NULL") == 0,
          "round %d: every entry marked done has its record", round);
    int bad = 0, n = 0;
    if (sqlite3_prepare_v2(db, "SELECT s.mesh_sha256, m.bytes FROM skulls s JOIN skull_meshes m "
                               "ON m.skull = s.pk", -1, &st, NULL) == SQLITE_OK)
        while (sqlite3_step(st) == SQLITE_ROW) {
            char hex[65];
            sha256_hex(sqlite3_column_blob(st, 1), (size_t)sqlite3_column_bytes(st, 1), hex);
            bad += strcmp(hex, (const char *)sqlite3_column_text(st, 0)) != 0;
            n++;
        }
    sqlite3_finalize(st);
    CHECK(bad == 0, "round %d: %d of %d stored originals match their SHA-256", round, n - bad, n);
    int missing = 0;
    for (int i = 0; i < nacked; i++) {
        char sql[200];
        snprintf(sql, sizeof sql, "SELECT count(*) FROM skulls WHERE id = '%s'", acked[i]);
        missing += dbv_scalar(db, sql) != 1;
    }
    CHECK(missing == 0, "round %d: %d of %d acknowledged enrolments lost", round, missing, nacked);
    sqlite3_close(db);
}

int main(void)
{
    if (daemon_init(&D, "crash") < 0)
        return 1;
    const char *args[] = {"--quiet", "--queue", "16", NULL};
    char *bodies[ROUNDS][UPLOADS];
    size_t sizes[ROUNDS][UPLOADS];
    char acked[ROUNDS * UPLOADS][64];
    int nacked = 0;
    char job_id[64] = "";
    static const int delay_ms[ROUNDS] = {300, 1100, 2600};
    for (int round = 0; round < ROUNDS; round++) {
        CHECK(daemon_start(&D, args) == 0, "round %d: start", round);
        if (!D.pid)
            break;
        if (round == 0) { /* a bulk job that the crashes interrupt */
            arc_entry en[JOB_ENTRIES];
            char *jb[JOB_ENTRIES], names[JOB_ENTRIES][24];
            size_t js[JOB_ENTRIES];
            for (int i = 0; i < JOB_ENTRIES; i++) {
                jb[i] = meshgen_sphere_obj(4, 900 + (uint64_t)i, &js[i]);
                snprintf(names[i], sizeof names[i], "j%02d.obj", i);
                en[i] = (arc_entry){names[i], jb[i], js[i], 0};
            }
            size_t asize;
            char *a = arc_build(en, JOB_ENTRIES, 0, &asize);
            http_resp r;
            http_do(&D, "POST", "/v1/jobs", "application/gzip", a, asize, &r);
            json_t *j = resp_json(&r);
            snprintf(job_id, sizeof job_id, "%s", json_string_value(json_object_get(j, "id")) ?: "");
            CHECK(r.status == 202, "job accepted: %ld", r.status);
            json_decref(j);
            http_resp_free(&r);
            free(a);
            for (int i = 0; i < JOB_ENTRIES; i++)
                free(jb[i]);
        }
        batch b;
        memset(&b, 0, sizeof b);
        for (int i = 0; i < UPLOADS; i++) {
            bodies[round][i] =
                meshgen_sphere_obj(4, 100 * (uint64_t)round + (uint64_t)i, &sizes[round][i]);
            b.req[i] = (http_req_spec){"POST", "/v1/skulls", "model/obj", bodies[round][i], sizes[round][i]};
        }
        pthread_t t;
        pthread_create(&t, NULL, send_batch, &b);
        harness_sleep_ms(delay_ms[round]);
        daemon_kill9(&D);
        pthread_join(t, NULL);
        for (int i = 0; i < UPLOADS; i++) {
            if (b.resp[i].status == 201) {
                json_t *j = resp_json(&b.resp[i]);
                snprintf(acked[nacked++], 64, "%s", json_string_value(json_object_get(j, "id")) ?: "?");
                json_decref(j);
            }
            http_resp_free(&b.resp[i]);
        }
        check_db(round, acked, nacked);
    }
    /* the restarted daemon serves everything that was stored and finishes the job */
    CHECK(daemon_start(&D, args) == 0, "final start");
    if (D.pid && *job_id) {
        char path[128];
        snprintf(path, sizeof path, "/v1/jobs/%s", job_id);
        json_t *s = NULL;
        for (int i = 0; i < 2400; i++) {
            http_resp r;
            http_do(&D, "GET", path, NULL, NULL, 0, &r);
            json_decref(s);
            s = resp_json(&r);
            http_resp_free(&r);
            if (!strcmp(json_string_value(json_object_get(s, "status")) ?: "", "done"))
                break;
            harness_sleep_ms(50);
        }
        int done = (int)json_integer_value(json_object_get(s, "done"));
        int dup = (int)json_integer_value(json_object_get(s, "duplicates"));
        CHECK(!strcmp(json_string_value(json_object_get(s, "status")) ?: "", "done") &&
                  done == JOB_ENTRIES && dup == 0,
              "the job resumed after the crashes and finished: done %d, duplicates %d", done, dup);
        json_decref(s);
        http_resp r;
        http_do(&D, "GET", "/v1/skulls?limit=1", NULL, NULL, 0, &r);
        json_t *j = resp_json(&r);
        CHECK(json_integer_value(json_object_get(j, "total")) >= JOB_ENTRIES + nacked,
              "records served after the crashes: %lld", (long long)json_integer_value(json_object_get(j, "total")));
        json_decref(j);
        http_resp_free(&r);
        CHECK(daemon_stop(&D) == 0, "graceful stop");
        check_db(ROUNDS, acked, nacked);
    }
    printf("  %d enrolments acknowledged before the crashes\n", nacked);
    if (check_failed)
        daemon_dump_log(&D);
    for (int round = 0; round < ROUNDS; round++)
        for (int i = 0; i < UPLOADS; i++)
            free(bodies[round][i]);
    daemon_cleanup(&D);
    return check_report("test_server_crash");
}
