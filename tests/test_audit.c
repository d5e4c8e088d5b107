/*
 * test_audit.c — the chain of custody through the real daemon: an audit row with the
 * right fields for every enrol, patch, delete, search, compare, export, bulk job
 * (create, each entry, cancel) and key change, refused attempts included; a deleted
 * skull keeps its trail; GET /v1/audit filters and pages; `swkdd audit` agrees; the
 * rows cannot be changed through the API nor with UPDATE/DELETE on the file. Behind
 * --trusted-proxy the row names the address the proxy forwarded and the proxy, from any
 * other peer X-Forwarded-For is ignored, and hostile values of it fall back to the peer.
 * What an action rested on that carried warnings (a coarse enrolment, query or compared
 * side) is in its row's detail as codes.
 */
#include <sqlite3.h>

#include "archive_builder.h"
#include "auth_helpers.h"
#include "check.h"
#include "meshgen.h"
#include "raw_client.h"
#include "sha256.h"

static daemon_t D;
static char K_ADMIN[128], K_WRITER[128], K_READER[128];

static char *slurp(const char *name, size_t *n)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), name);
    return read_file(path, n);
}

/* The audit rows for a query string (as admin); NULL on failure. */
static json_t *audit(const char *query)
{
    char path[600];
    snprintf(path, sizeof path, "/v1/audit%s", query);
    json_t *j = get_json_as(&D, K_ADMIN, path);
    json_t *rows = json_incref(json_object_get(j, "audit"));
    json_decref(j);
    return rows;
}

static const char *str(const json_t *o, const char *k)
{
    return json_string_value(json_object_get(o, k)) ?: "";
}

static int has_target(const json_t *row, const char *id)
{
    size_t i;
    json_t *t;
    json_array_foreach(json_object_get(row, "targets"), i, t)
        if (!strcmp(json_string_value(t) ?: "", id))
            return 1;
    return 0;
}

/* The newest row of this action about this target (borrowed from *rows). */
static json_t *last_row(json_t **rows, const char *action, const char *target)
{
    char q[300];
    snprintf(q, sizeof q, "?action=%s&target=%s&limit=1000", action, target);
    json_decref(*rows);
    *rows = audit(q);
    size_t n = json_array_size(*rows);
    return n ? json_array_get(*rows, n - 1) : NULL;
}

/* The rows of reads and refused attempts are written by the daemon's audit thread just
 * after the answer: wait (up to 20 s, for sanitizer builds) for the newest row of this
 * action and target to have this status. */
static json_t *await_row(json_t **rows, const char *action, const char *target, int status)
{
    json_t *row = NULL;
    for (int i = 0; i < 400; i++) {
        row = last_row(rows, action, target);
        if (row && json_integer_value(json_object_get(row, "status")) == status)
            return row;
        harness_sleep_ms(50);
    }
    return row;
}

/* POST body as key, with up to two extra header lines (NULL for none); the answer in r. */
static void post_as(const char *key, const char *path, const char *content_type,
                    const void *body, size_t n, const char *extra1, const char *extra2,
                    http_resp *r)
{
    struct curl_slist *h = NULL;
    char auth[200], type[200];
    snprintf(auth, sizeof auth, "Authorization: Bearer %s", key);
    snprintf(type, sizeof type, "Content-Type: %s", content_type);
    CURL *c = harness_handle(&D, "POST", path, r, &h);
    h = curl_slist_append(h, auth);
    h = curl_slist_append(h, type);
    if (extra1)
        h = curl_slist_append(h, extra1);
    if (extra2)
        h = curl_slist_append(h, extra2);
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
    curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)n);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
}

static char *enrol(const char *key, const char *file, const char *case_header, long *status)
{
    size_t n;
    char *mesh = slurp(file, &n);
    http_resp r;
    char path[300];
    snprintf(path, sizeof path, "/v1/skulls?label=%s", file);
    post_as(key, path, "application/octet-stream", mesh, n, case_header, NULL, &r);
    free(mesh);
    json_t *j = resp_json(&r);
    char *id = json_string_value(json_object_get(j, "id")) ? strdup(str(j, "id")) : NULL;
    *status = r.status;
    json_decref(j);
    http_resp_free(&r);
    return id;
}

static void file_sha(const char *file, char sha[65])
{
    size_t n;
    char *b = slurp(file, &n);
    sha256_hex(b, n, sha);
    free(b);
}

static char A[64], B[64];
static long status_of_get(const char *key, const char *path);

static void test_skull_actions(void)
{
    long st;
    char *a = enrol(K_WRITER, "openforge_skull_b.stl", "X-Case-Number: CASE-42", &st);
    char *b = enrol(K_WRITER, "openforge_skull_d.stl", NULL, &st);
    CHECK(a && b, "two enrolments (%ld)", st);
    snprintf(A, sizeof A, "%s", a ? a : "none");
    snprintf(B, sizeof B, "%s", b ? b : "none");
    free(a);
    free(b);
    char sha_a[65], sha_d[65];
    file_sha("openforge_skull_b.stl", sha_a);
    file_sha("openforge_skull_d.stl", sha_d);
    json_t *rows = NULL, *row = last_row(&rows, "enrol", A);
    CHECK(row && !strcmp(str(row, "key"), "writer") && !strcmp(str(row, "client"), "127.0.0.1") &&
              json_integer_value(json_object_get(row, "status")) == 201 &&
              !strcmp(str(row, "case_number"), "CASE-42") && !strcmp(str(row, "mesh_sha256"), sha_a) &&
              str(row, "time")[0] && !strncmp(str(row, "request_id"), "rq", 2),
          "the enrol row: %s", row ? json_dumps(row, JSON_COMPACT) : "none");
    free(enrol(K_WRITER, "openforge_skull_b.stl", NULL, &st));
    row = await_row(&rows, "enrol", A, 409);
    CHECK(st == 409 && row && json_integer_value(json_object_get(row, "status")) == 409,
          "the duplicate attempt is audited with its 409 (%ld)", st);

    char path[200], body[300];
    snprintf(path, sizeof path, "/v1/skulls/%s", A);
    http_resp r;
    http_as(&D, K_WRITER, "PATCH", path, "application/json", "{\"notes\": \"seen\"}", 17, &r);
    http_resp_free(&r);
    row = last_row(&rows, "patch", A);
    CHECK(row && json_integer_value(json_object_get(row, "status")) == 200 &&
              !strcmp(str(row, "key"), "writer"), "the patch row");

    size_t n;
    char *mesh = slurp("openforge_skull_b.stl", &n);
    http_as(&D, K_READER, "POST", "/v1/search?k=2", "application/octet-stream", mesh, n, &r);
    free(mesh);
    http_resp_free(&r);
    for (int i = 0; i < 400; i++) { /* written just after the answer: wait for it */
        json_decref(rows);
        rows = audit("?action=search&key=reader");
        row = json_array_get(rows, json_array_size(rows) - 1);
        if (row)
            break;
        harness_sleep_ms(50);
    }
    json_t *top = json_object_get(row, "top_ids");
    CHECK(row && !strcmp(str(row, "query_sha256"), sha_a) && json_array_size(top) == 2 &&
              !strcmp(json_string_value(json_array_get(top, 0)) ?: "", A),
          "the search row: query SHA-256 and the ids returned, best first: %s",
          row ? json_dumps(row, JSON_COMPACT) : "none");

    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 1}", A);
    char body_sha[65];
    sha256_hex(body, strlen(body), body_sha);
    http_as(&D, K_READER, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    http_resp_free(&r);
    row = await_row(&rows, "search", A, 200);
    top = json_object_get(row, "top_ids");
    CHECK(row && !strcmp(str(row, "query_sha256"), body_sha) && json_array_size(top) == 1 &&
              !strcmp(json_string_value(json_array_get(top, 0)) ?: "", B),
          "a search by id names the id and the JSON body's SHA-256");

    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\"}", A, B);
    http_as(&D, K_READER, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    http_resp_free(&r);
    row = await_row(&rows, "compare", A, 200);
    CHECK(row && has_target(row, B) && json_integer_value(json_object_get(row, "status")) == 200,
          "the compare row names both ids");

    snprintf(path, sizeof path, "/v1/skulls/%s/mesh", A);
    http_as(&D, K_READER, "GET", path, NULL, NULL, 0, &r);
    http_resp_free(&r);
    row = await_row(&rows, "export", A, 200);
    CHECK(row && !strcmp(str(row, "mesh_sha256"), sha_a) &&
              json_integer_value(json_object_get(row, "status")) == 200,
          "the export row keeps the SHA-256 of the bytes that left");

    snprintf(path, sizeof path, "/v1/skulls/%s", A);
    http_as(&D, K_READER, "DELETE", path, NULL, NULL, 0, &r);
    http_resp_free(&r);
    row = await_row(&rows, "delete", A, 403);
    CHECK(row && json_integer_value(json_object_get(row, "status")) == 403 &&
              !strcmp(str(row, "key"), "reader"), "a refused delete is audited (403)");
    http_as(&D, K_ADMIN, "DELETE", path, NULL, NULL, 0, &r);
    CHECK(r.status == 204, "the admin deletes %s: %ld", A, r.status);
    http_resp_free(&r);
    row = last_row(&rows, "delete", A);
    CHECK(row && json_integer_value(json_object_get(row, "status")) == 204 &&
              !strcmp(str(row, "key"), "admin"), "the delete row");
    CHECK(http_as(&D, K_READER, "GET", path, NULL, NULL, 0, &r) == 404, "the record is gone");
    http_resp_free(&r);

    json_decref(rows);
    snprintf(path, sizeof path, "?target=%s&limit=1000", A);
    rows = audit(path);
    const char *want[] = {"enrol", "patch", "search", "compare", "export", "delete"};
    for (size_t w = 0; w < sizeof want / sizeof want[0]; w++) {
        int found = 0;
        size_t i;
        json_array_foreach(rows, i, row)
            found += !strcmp(str(row, "action"), want[w]) && has_target(row, A);
        CHECK(found >= 1, "the deleted skull's trail keeps its %s rows", want[w]);
    }
    json_decref(rows);
}

/* A bulk job of one mesh, created as the writer (with an X-Forwarded-For header when
 * xff is given), run to its end; its id in job. */
/* A one-entry job of these bytes, run to the end. */
static void run_job_of(const char *mesh, size_t n, const char *xff, char job[64])
{
    arc_entry en[] = {{"skull.stl", mesh, n, 0}};
    size_t size;
    char *arc = arc_build(en, 1, 0, &size);
    http_resp r;
    char fwd[200];
    snprintf(fwd, sizeof fwd, "X-Forwarded-For: %s", xff ? xff : "");
    post_as(K_WRITER, "/v1/jobs", "application/gzip", arc, size, "X-Case-Number: CASE-JOB",
            xff ? fwd : NULL, &r);
    json_t *j = resp_json(&r);
    snprintf(job, 64, "%s", str(j, "id"));
    CHECK(r.status == 202 && job[0], "job created: %ld", r.status);
    json_decref(j);
    http_resp_free(&r);
    free(arc);
    char path[200];
    snprintf(path, sizeof path, "/v1/jobs/%s", job);
    int done = 0;
    for (int i = 0; i < 2400 && !done; i++) { /* up to 120 s (sanitizers) */
        json_t *s = get_json_as(&D, K_WRITER, path);
        done = !strcmp(str(s, "status"), "done");
        json_decref(s);
        if (!done)
            harness_sleep_ms(50);
    }
    CHECK(done, "the job %s finished", job);
}

static void run_job(const char *file, const char *xff, char job[64])
{
    size_t n;
    char *mesh = slurp(file, &n);
    run_job_of(mesh, n, xff, job);
    free(mesh);
}

static void test_jobs(void)
{
    char job[64], path[200];
    http_resp r;
    run_job("openforge_skull_c.stl", NULL, job);
    snprintf(path, sizeof path, "/v1/jobs/%s", job);
    json_t *rows = NULL, *row = last_row(&rows, "job_create", job);
    CHECK(row && !strcmp(str(row, "key"), "writer") && !strcmp(str(row, "case_number"), "CASE-JOB") &&
              json_integer_value(json_object_get(row, "status")) == 202, "the job_create row");
    row = last_row(&rows, "enrol", job);
    char sha_c[65];
    file_sha("openforge_skull_c.stl", sha_c);
    CHECK(row && !strcmp(str(row, "key"), "writer") && !strcmp(str(row, "case_number"), "CASE-JOB") &&
              json_array_size(json_object_get(row, "targets")) == 2 &&
              !strcmp(str(row, "mesh_sha256"), sha_c),
          "the job's enrolment is audited as the job creator's, with skull and job ids: %s",
          row ? json_dumps(row, JSON_COMPACT) : "none");
    http_as(&D, K_WRITER, "DELETE", path, NULL, NULL, 0, &r);
    http_resp_free(&r);
    row = last_row(&rows, "job_cancel", job);
    CHECK(row && !strcmp(str(row, "key"), "writer"), "the job_cancel row");
    json_decref(rows);
}

/* The newest row of an action whose query_sha256 is sha (the queue writes reads a few
 * milliseconds late, so it is awaited). Owned by the caller. */
static json_t *await_query_row(const char *action, const char *sha)
{
    char q[200];
    snprintf(q, sizeof q, "?action=%s&limit=1000", action);
    for (int i = 0; i < 400; i++) {
        json_t *rows = audit(q), *found = NULL;
        size_t k;
        json_t *row;
        json_array_foreach(rows, k, row)
            if (!strcmp(str(row, "query_sha256"), sha))
                found = row;
        json_incref(found);
        json_decref(rows);
        if (found)
            return found;
        harness_sleep_ms(50);
    }
    return NULL;
}

/* 1 if the row's detail.warnings.<what> is exactly ["coarse_mesh"]. */
static int warned_coarse(const json_t *row, const char *what)
{
    const json_t *codes = json_object_get(json_object_get(json_object_get(row, "detail"),
                                                          "warnings"), what);
    return json_array_size(codes) == 1 &&
           !strcmp(json_string_value(json_array_get(codes, 0)) ?: "", "coarse_mesh");
}

static void test_warning_rows(void)
{
    size_t n;
    char *coarse = meshgen_sphere_obj(2, 77, &n), sha[65];
    sha256_hex(coarse, n, sha);
    http_resp r;
    post_as(K_WRITER, "/v1/skulls?label=coarse", "model/obj", coarse, n, NULL, NULL, &r);
    json_t *j = resp_json(&r);
    char id[64];
    snprintf(id, sizeof id, "%s", str(j, "id"));
    CHECK(r.status == 201 && id[0], "coarse enrolment: %ld", r.status);
    json_decref(j);
    http_resp_free(&r);
    json_t *rows = NULL, *row = last_row(&rows, "enrol", id);
    CHECK(row && warned_coarse(row, "record"), "the coarse enrolment's row: detail.warnings.record");
    row = last_row(&rows, "enrol", A);
    CHECK(row && !json_object_get(json_object_get(row, "detail"), "warnings"),
          "a fine enrolment's row has no warnings");

    post_as(K_READER, "/v1/search?k=1", "model/obj", coarse, n, NULL, NULL, &r);
    CHECK(r.status == 200, "search with the coarse mesh: %ld", r.status);
    http_resp_free(&r);
    json_t *q = await_query_row("search", sha);
    CHECK(q && warned_coarse(q, "query"), "the search row: detail.warnings.query");
    json_decref(q);

    const char *form_type = "multipart/form-data; boundary=XyZ";
    char *body = malloc(n + 600);
    int len = snprintf(body, 600, "--XyZ\r\nContent-Disposition: form-data; name=\"a\"; "
                                  "filename=\"q.obj\"\r\n\r\n");
    memcpy(body + len, coarse, n);
    len += (int)n;
    len += snprintf(body + len, 600, "\r\n--XyZ\r\nContent-Disposition: form-data; "
                                     "name=\"b\"\r\n\r\n%s\r\n--XyZ--\r\n", B);
    post_as(K_READER, "/v1/compare", form_type, body, (size_t)len, NULL, NULL, &r);
    CHECK(r.status == 200, "compare the coarse mesh with a fine record: %ld %.200s", r.status,
          r.body ? r.body : "");
    http_resp_free(&r);
    free(body);
    q = await_query_row("compare", sha);
    CHECK(q && warned_coarse(q, "a") &&
              !json_object_get(json_object_get(json_object_get(q, "detail"), "warnings"), "b"),
          "the compare row: the coarse side a, not the fine side b");
    json_decref(q);

    char job[64];
    char *coarse2 = meshgen_sphere_obj(2, 78, &n);
    run_job_of(coarse2, n, NULL, job);
    row = await_row(&rows, "enrol", job, 201);
    CHECK(row && warned_coarse(row, "record"), "a job entry's enrolment row: detail.warnings.record");
    json_decref(rows);
    free(coarse2);
    free(coarse);
}

static void test_keys_and_filters(void)
{
    json_t *rows = NULL, *row = last_row(&rows, "key_create", "key:reader");
    CHECK(row && !strncmp(str(row, "key"), "local:", 6) && !strcmp(str(row, "client"), "local"),
          "keys made on the file are audited as local:USER");
    const char *body = "{\"name\": \"made-by-api\", \"role\": \"writer\"}";
    http_resp r;
    http_as(&D, K_ADMIN, "POST", "/v1/keys", "application/json", body, strlen(body), &r);
    http_resp_free(&r);
    http_as(&D, K_ADMIN, "DELETE", "/v1/keys/made-by-api", NULL, NULL, 0, &r);
    http_resp_free(&r);
    row = last_row(&rows, "key_create", "key:made-by-api");
    CHECK(row && !strcmp(str(row, "key"), "admin"), "key_create through the API");
    row = last_row(&rows, "key_revoke", "key:made-by-api");
    CHECK(row && !strcmp(str(row, "key"), "admin"), "key_revoke through the API");

    json_decref(rows);
    rows = audit("?limit=1000");
    size_t total = json_array_size(rows), i;
    CHECK(total >= 15, "%zu rows in all", total);
    json_t *mid = json_array_get(rows, total / 2);
    char since[200], q[300];
    snprintf(since, sizeof since, "%s", str(mid, "time"));
    snprintf(q, sizeof q, "?since=%s&limit=1000", since);
    json_t *after = audit(q);
    int ok = json_array_size(after) > 0;
    json_array_foreach(after, i, row)
        ok = ok && strcmp(str(row, "time"), since) >= 0;
    snprintf(q, sizeof q, "?until=%s&limit=1000", since);
    json_t *before = audit(q);
    json_array_foreach(before, i, row)
        ok = ok && strcmp(str(row, "time"), since) < 0;
    CHECK(ok && json_array_size(after) + json_array_size(before) == total,
          "since and until split the log (%zu + %zu of %zu)", json_array_size(after),
          json_array_size(before), total);
    json_decref(after);
    json_decref(before);
    json_t *mine = audit("?key=reader&limit=1000");
    ok = json_array_size(mine) > 0;
    json_array_foreach(mine, i, row)
        ok = ok && !strcmp(str(row, "key"), "reader");
    CHECK(ok, "the key filter");
    json_decref(mine);
    /* paging: limit 3 pages in order, no overlap, all rows */
    size_t seen = 0;
    long long last = 0;
    char cursor[40] = "0";
    ok = 1;
    for (int page = 0; page < 1000; page++) {
        snprintf(q, sizeof q, "/v1/audit?limit=3&cursor=%s", cursor);
        json_t *j = get_json_as(&D, K_ADMIN, q);
        json_array_foreach(json_object_get(j, "audit"), i, row) {
            long long id = json_integer_value(json_object_get(row, "id"));
            ok = ok && id > last;
            last = id;
            seen++;
        }
        const char *next = json_string_value(json_object_get(j, "next_cursor"));
        snprintf(cursor, sizeof cursor, "%s", next ? next : "");
        json_decref(j);
        if (!next)
            break;
    }
    CHECK(ok && seen == total, "paging by 3: %zu of %zu rows, in order", seen, total);
    CHECK(status_of_get(K_ADMIN, "/v1/audit?action=frobnicate") == 400, "an unknown action is a 400");
    CHECK(status_of_get(K_ADMIN, "/v1/audit?limit=0") == 400, "limit=0 is a 400");
    CHECK(status_of_get(K_ADMIN, "/v1/audit?colour=red") == 400, "an unknown filter is a 400");
    CHECK(status_of_get(K_WRITER, "/v1/audit") == 403, "a writer may not read the audit log");

    char cmd[1200], *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' audit --db '%s' --target '%s' --json", D.bin, D.db, A);
    int rc = run_capture(cmd, &out);
    json_t *cli = out ? json_loads(out, 0, NULL) : NULL;
    snprintf(q, sizeof q, "?target=%s&limit=1000", A);
    json_t *api = audit(q);
    CHECK(rc == 0 && json_array_size(json_object_get(cli, "audit")) == json_array_size(api) &&
              json_array_size(api) > 0,
          "swkdd audit --target agrees with the API (%zu rows): %.200s", json_array_size(api),
          out ? out : "");
    json_decref(cli);
    json_decref(api);
    free(out);
    snprintf(cmd, sizeof cmd, "'%s' audit --db '%s' --action delete", D.bin, D.db);
    rc = run_capture(cmd, &out);
    CHECK(rc == 0 && out && strstr(out, A) && strstr(out, "admin"), "swkdd audit prints a table");
    free(out);
    json_decref(rows);
}

static void test_append_only(void)
{
    http_resp r;
    CHECK(http_as(&D, K_ADMIN, "DELETE", "/v1/audit", NULL, NULL, 0, &r) == 405, "no DELETE /v1/audit");
    http_resp_free(&r);
    CHECK(http_as(&D, K_ADMIN, "PATCH", "/v1/audit", "application/json", "{}", 2, &r) == 405,
          "no PATCH /v1/audit");
    http_resp_free(&r);
    sqlite3 *db = NULL;
    CHECK(sqlite3_open(D.db, &db) == SQLITE_OK, "open the database file");
    sqlite3_busy_timeout(db, 10000);
    const char *count = "SELECT (SELECT count(*) FROM audit) * 100000 + (SELECT count(*) FROM audit_targets)";
    sqlite3_stmt *st;
    long long before = -1, after = -2;
    if (sqlite3_prepare_v2(db, count, -1, &st, NULL) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
        before = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    const char *attacks[] = {"UPDATE audit SET key_name = 'nobody'", "DELETE FROM audit",
                             "UPDATE audit SET status = 200 WHERE status = 403",
                             "DELETE FROM audit_targets", "UPDATE audit_targets SET target = 'x'",
                             "DELETE FROM api_keys", "UPDATE api_keys SET role = 'admin'"};
    for (size_t i = 0; i < sizeof attacks / sizeof attacks[0]; i++) {
        char *msg = NULL;
        int rc = sqlite3_exec(db, attacks[i], NULL, NULL, &msg);
        CHECK(rc == SQLITE_CONSTRAINT && msg && (strstr(msg, "append-only") || strstr(msg, "api key")),
              "%s is refused: %d %s", attacks[i], rc, msg ? msg : "");
        sqlite3_free(msg);
    }
    if (sqlite3_prepare_v2(db, count, -1, &st, NULL) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
        after = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    CHECK(before > 0 && before == after, "the audit tables are unchanged (%lld, %lld)", before, after);
    sqlite3_close(db);
}

/* --audit-sync: a read's row is in the table before its answer arrives. */
static void test_audit_sync(void)
{
    CHECK(daemon_stop(&D) == 0, "clean stop (the queued rows are written)");
    const char *args[] = {"--quiet", "--audit-sync", NULL};
    D.port = 0;
    CHECK(daemon_start(&D, args) == 0, "restart with --audit-sync");
    char body[200], q[200];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 1}", B);
    snprintf(q, sizeof q, "?action=search&target=%s", B);
    json_t *before = audit(q);
    http_resp r;
    http_as(&D, K_READER, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    http_resp_free(&r);
    json_t *after = audit(q);
    CHECK(json_array_size(after) == json_array_size(before) + 1,
          "the row is there as soon as the answer (%zu, %zu)", json_array_size(before),
          json_array_size(after));
    json_decref(before);
    json_decref(after);
}

/* An export of B from source_ip (NULL = 127.0.0.1) carrying X-Forwarded-For xff over a
 * raw socket; its audit row (new reference, NULL when none), found by its X-Request-Id
 * (the daemon runs with --audit-sync, so the row is in before the answer). */
static json_t *export_via(const char *source_ip, const char *xff)
{
    size_t cap = strlen(xff) + 1024;
    char *req = malloc(cap), resp[4096], rid[32] = "";
    int n = snprintf(req, cap, "GET /v1/skulls/%s/mesh HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer %s\r\n"
                     "X-Forwarded-For: %s\r\nConnection: close\r\n\r\n", B, K_READER, xff);
    int fd = raw_connect(D.port, source_ip);
    if (fd >= 0) {
        raw_send(fd, req, (size_t)n);
        shutdown(fd, SHUT_WR);
        raw_closed(fd, 10000, resp, sizeof resp);
        close(fd);
        const char *h = strcasestr(resp, "X-Request-Id: ");
        if (h)
            sscanf(h + 14, "%31[^\r\n]", rid);
    }
    free(req);
    char q[200];
    snprintf(q, sizeof q, "?action=export&target=%s&limit=1000", B);
    json_t *rows = audit(q), *row = NULL, *r;
    size_t i;
    json_array_foreach(rows, i, r)
        if (rid[0] && !strcmp(str(r, "request_id"), rid)) { /* one row: ids carry a boot tag */
            json_decref(row);
            row = json_incref(r);
        }
    json_decref(rows);
    return row;
}

/* The row's client, and its detail's proxy and forwarded_for ("" when absent). */
static int forwarded_as(const char *source_ip, const char *xff, const char *client, const char *proxy,
                        const char *refused)
{
    json_t *row = export_via(source_ip, xff);
    json_t *detail = json_object_get(row, "detail");
    int ok = row && !strcmp(str(row, "client"), client) && !strcmp(str(detail, "proxy"), proxy) &&
             !strcmp(str(detail, "forwarded_for"), refused) && (json_is_object(detail) || (!*proxy && !*refused));
    if (!ok) {
        char *t = row ? json_dumps(row, JSON_COMPACT) : NULL;
        fprintf(stderr, "X-Forwarded-For %.60s from %s: %s\n", xff, source_ip ? source_ip : "127.0.0.1",
                t ? t : "no row");
        free(t);
    }
    json_decref(row);
    return ok;
}

static void test_trusted_proxy(void)
{
    char *out = NULL, cmd[1200];
    snprintf(cmd, sizeof cmd, "%s serve --db %s --trusted-proxy 127.0.0.1,not-an-ip", D.bin, D.db);
    int rc = run_capture(cmd, &out);
    CHECK(rc == 2 && out && strstr(out, "not-an-ip"), "a bad --trusted-proxy is a usage error naming it: %d %s",
          rc, out ? out : "");
    free(out);
    snprintf(cmd, sizeof cmd, "%s serve --db %s --trusted-proxy 10.0.0.0/33", D.bin, D.db);
    CHECK(run_capture(cmd, NULL) == 2, "a prefix longer than the address is refused");

    CHECK(daemon_stop(&D) == 0, "stop before --trusted-proxy");
    const char *args[] = {"--quiet", "--audit-sync", "--trusted-proxy", "::1",
                          "--trusted-proxy=127.0.0.1", NULL};
    D.port = 0;
    CHECK(daemon_start(&D, args) == 0, "restart with --trusted-proxy ::1 --trusted-proxy=127.0.0.1");
    CHECK(forwarded_as(NULL, "203.0.113.7", "203.0.113.7", "127.0.0.1", ""),
          "through the trusted proxy, the forwarded address is audited, with the proxy");
    CHECK(forwarded_as(NULL, "spoofed, 198.51.100.4 ,127.0.0.1", "198.51.100.4", "127.0.0.1", ""),
          "the rightmost untrusted hop, not what the client wrote to its left");
    CHECK(forwarded_as(NULL, "2001:db8::7", "2001:db8::7", "127.0.0.1", ""), "an IPv6 client");
    CHECK(forwarded_as("127.0.0.2", "203.0.113.7", "127.0.0.2", "", ""),
          "from a peer that is not a trusted proxy the header is ignored");
    char *lng = malloc(5001), *hops = malloc(40 * 9 + 1);
    memset(lng, 'a', 5000);
    lng[5000] = 0;
    hops[0] = 0;
    for (int i = 0; i < 40; i++)
        strcat(hops, i ? ",1.2.3.4" : "1.2.3.4");
    const char *malformed[] = {"garbage", "203.0.113.7:443", "[2001:db8::1]", "203.0.113.7,,", "999.1.1.1",
                               "203.0.113.7, <script>"};
    for (size_t i = 0; i < sizeof malformed / sizeof malformed[0]; i++)
        CHECK(forwarded_as(NULL, malformed[i], "127.0.0.1", "", "malformed"),
              "a malformed X-Forwarded-For (%s) leaves the proxy as the client", malformed[i]);
    CHECK(forwarded_as(NULL, lng, "127.0.0.1", "", "too long"), "an overlong one is not used nor recorded");
    CHECK(forwarded_as(NULL, hops, "127.0.0.1", "", "too many hops"), "nor one of 40 hops");
    free(lng);
    free(hops);
    char job[64];
    run_job("openforge_skull_e.stl", "203.0.113.8", job);
    json_t *rows = NULL, *row = last_row(&rows, "enrol", job);
    char *dump = row ? json_dumps(row, JSON_COMPACT) : NULL;
    CHECK(row && !strcmp(str(row, "client"), "203.0.113.8") &&
              !strcmp(str(json_object_get(row, "detail"), "proxy"), "127.0.0.1"),
          "a job created through the proxy: its enrolments carry the client and the proxy: %s",
          dump ? dump : "none");
    free(dump);
    json_decref(rows);

    CHECK(daemon_stop(&D) == 0, "stop after --trusted-proxy");
    const char *plain[] = {"--quiet", "--audit-sync", NULL};
    D.port = 0;
    CHECK(daemon_start(&D, plain) == 0, "restart without --trusted-proxy");
    CHECK(forwarded_as(NULL, "203.0.113.7", "127.0.0.1", "", ""),
          "without --trusted-proxy the header is ignored and the peer is audited");
}

static long status_of_get(const char *key, const char *path)
{
    http_resp r;
    long s = http_as(&D, key, "GET", path, NULL, NULL, 0, &r);
    http_resp_free(&r);
    return s;
}

/* By now the daemon has been restarted three times (--audit-sync, --trusted-proxy and
 * back), each time counting requests from 0 again: every request id in the log must still
 * name one request, "rq" + six characters of the daemon's boot tag + "-" + hex. */
static void test_request_ids_unique(void)
{
    json_t *rows = audit("");
    size_t i, n = 0, dup = 0, bad = 0;
    json_t *seen = json_object(), *r;
    json_array_foreach(rows, i, r) {
        const char *id = str(r, "request_id");
        if (!id[0])
            continue; /* command-line rows have none */
        n++;
        char boot[7], seq[20], extra;
        if (strlen(id) > 30 || sscanf(id, "rq%6[0-9a-z]-%19[0-9a-f]%c", boot, seq, &extra) != 2 ||
            strlen(boot) != 6)
            bad++;
        if (json_object_get(seen, id))
            dup++;
        json_object_set_new(seen, id, json_true());
    }
    CHECK(n > 20 && bad == 0, "%zu request ids, %zu not of the form rqBOOT-SEQ", n, bad);
    CHECK(dup == 0, "request ids unique across 4 daemon starts (%zu repeated)", dup);
    json_decref(seen);
    json_decref(rows);
}

int main(void)
{
    if (daemon_init(&D, "audit") < 0) {
        fprintf(stderr, "cannot make a temporary directory\n");
        return 1;
    }
    CHECK(key_create(&D, D.db, "admin", "admin", K_ADMIN) == 0, "keys create admin");
    CHECK(key_create(&D, D.db, "writer", "writer", K_WRITER) == 0, "keys create writer");
    CHECK(key_create(&D, D.db, "reader", "reader", K_READER) == 0, "keys create reader");
    D.secure = 1;
    const char *args[] = {"--quiet", NULL};
    if (daemon_start(&D, args) != 0) {
        CHECK(0, "daemon starts (%s)", D.bin);
        daemon_dump_log(&D);
        daemon_cleanup(&D);
        return check_report("test_audit");
    }
    test_skull_actions();
    test_jobs();
    test_warning_rows();
    test_keys_and_filters();
    test_append_only();
    test_audit_sync();
    test_trusted_proxy();
    test_request_ids_unique();
    CHECK(daemon_stop(&D) == 0, "clean stop");
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    return check_report("test_audit");
}
