/*
 * test_hostile.c — a hostile client against the real daemon on a loopback port: cut-off
 * uploads, slowloris (headers and body a byte at a time), oversized and countless
 * headers, non-UTF-8 text, archive path tricks and bombs, absurd k, limits and cursors,
 * SQL metacharacters in every filter, field and id, and a connection flood. Each attack
 * must get its 4xx (never a 5xx) or be dropped, write nothing (row counts of the
 * database, read directly with SQLite, do not move), and leave the daemon answering
 * /healthz and a real search. Raw sockets where curl cannot misbehave enough; every
 * loop is bounded in count and time; only loopback addresses.
 *
 * The daemon runs with small limits so that each is reached cheaply (see main).
 */
#include <sqlite3.h>

#include "archive_builder.h"
#include "check.h"
#include "meshgen.h"
#include "raw_client.h"
#include "server_harness.h"
#include "synth_descriptor.h"
#include "descriptor_json.h"

#define TIMEOUT_S 2 /* --request-timeout of the daemon under test */

static daemon_t D;
static char *ids[2];

/* ---- the database, read directly ---- */

typedef struct {
    long long skulls, meshes, jobs, entries;
} db_counts;

static db_counts counts(void)
{
    db_counts c = {-1, -1, -1, -1};
    sqlite3 *db;
    char uri[400];
    snprintf(uri, sizeof uri, "file:%s?mode=ro", D.db);
    if (sqlite3_open_v2(uri, &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, NULL) == SQLITE_OK) {
        sqlite3_stmt *st;
        sqlite3_busy_timeout(db, 5000);
        if (sqlite3_prepare_v2(db, "SELECT (SELECT count(*) FROM skulls), (SELECT count(*) FROM "
                               "skull_meshes), (SELECT count(*) FROM jobs), (SELECT count(*) "
                               "FROM job_entries)", -1, &st, NULL) == SQLITE_OK) {
            if (sqlite3_step(st) == SQLITE_ROW) {
                c.skulls = sqlite3_column_int64(st, 0);
                c.meshes = sqlite3_column_int64(st, 1);
                c.jobs = sqlite3_column_int64(st, 2);
                c.entries = sqlite3_column_int64(st, 3);
            }
            sqlite3_finalize(st);
        }
    }
    sqlite3_close(db);
    return c;
}

static db_counts BASE; /* the counts every attack must leave as they are */

static void nothing_written(const char *what)
{
    db_counts c = counts();
    CHECK(c.skulls == BASE.skulls && c.meshes == BASE.meshes && c.jobs == BASE.jobs &&
              c.entries == BASE.entries,
          "%s wrote: skulls %lld/%lld, meshes %lld/%lld, jobs %lld/%lld, entries %lld/%lld", what,
          c.skulls, BASE.skulls, c.meshes, BASE.meshes, c.jobs, BASE.jobs, c.entries, BASE.entries);
}

/* /healthz and a real search (the other enrolled sphere is the best match). */
static void alive(const char *after)
{
    CHECK(http_get_status(&D, "/healthz") == 200, "healthz after %s", after);
    char body[160];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 1}", ids[0]);
    http_resp r;
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r);
    const char *top = json_string_value(json_object_get(json_array_get(json_object_get(j, "results"), 0), "id"));
    CHECK(r.status == 200 && top && !strcmp(top, ids[1]), "search after %s: %ld %.200s", after,
          r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
}

/* ---- expectations ---- */

static const char *code_of(const http_resp *r, char *buf, size_t n)
{
    return resp_error_code(r, buf, n);
}

/* A 4xx with this code (NULL = any) and, when limit is set, detail.limit == limit. */
static void expect_4xx(http_resp *r, int status, const char *code, const char *limit,
                       const char *what)
{
    char c[64];
    json_t *j = resp_json(r);
    const char *lim = json_string_value(json_object_get(json_object_get(json_object_get(j, "error"), "detail"), "limit"));
    CHECK((status ? r->status == status : r->status >= 400 && r->status < 500) &&
              (!code || !strcmp(code_of(r, c, sizeof c), code)) &&
              (!limit || (lim && !strcmp(lim, limit))),
          "%s: %ld (want %d %s %s) %.300s", what, r->status, status, code ? code : "",
          limit ? limit : "", r->body ? r->body : "");
    json_decref(j);
    http_resp_free(r);
}

/* ---- the attacks ---- */

static void test_truncated(void)
{
    size_t n;
    char *obj = meshgen_sphere_obj(2, 901, &n);
    char head[512];
    const char *kinds[] = {"/v1/skulls", "/v1/search", "/v1/jobs"};
    const char *types[] = {"model/obj", "model/obj", "application/x-tar"};
    for (int i = 0; i < 3; i++) { /* Content-Length beyond the body, then close */
        int fd = raw_connect(D.port, NULL);
        snprintf(head, sizeof head, "POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\n"
                 "Content-Length: %zu\r\n\r\n", kinds[i], types[i], n + 50000);
        CHECK(fd >= 0 && raw_send(fd, head, strlen(head)) == 0 && raw_send(fd, obj, n / 2) == 0,
              "send a truncated upload to %s", kinds[i]);
        close(fd);
    }
    harness_sleep_ms(300);
    nothing_written("truncated uploads");
    /* the same, but the client stays: the guard drops it */
    int fd = raw_connect(D.port, NULL);
    snprintf(head, sizeof head, "POST /v1/skulls HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
             "Content-Length: %zu\r\n\r\n", n + 50000);
    raw_send(fd, head, strlen(head));
    raw_send(fd, obj, n / 2);
    CHECK(raw_closed(fd, 4000 * TIMEOUT_S, NULL, 0), "a stalled upload is dropped");
    close(fd);
    free(obj);
    nothing_written("a stalled upload");
    alive("truncated uploads");
}

/* Sends text a byte every interval_ms until the server closes; whether it closed
 * before the end (the text takes far longer than the request timeout). */
static int drip(int fd, const char *text, int interval_ms)
{
    for (size_t i = 0; text[i]; i++) {
        if (raw_send(fd, text + i, 1) < 0 || raw_closed(fd, interval_ms, NULL, 0))
            return 1;
    }
    return 0;
}

static void test_slowloris(void)
{
    /* 60 bytes at 4 per second: 15 s, against a 2 s timeout */
    const char *headers = "GET /v1/skulls HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: aaaaaaaaaaaa\r\n\r\n";
    int fd = raw_connect(D.port, NULL);
    double t0 = harness_now_ms();
    CHECK(fd >= 0 && drip(fd, headers, 250), "headers at 4 bytes/s are dropped");
    double took = harness_now_ms() - t0;
    CHECK(took < 1000.0 * (3 * TIMEOUT_S + 2), "dropped after %.1f s (timeout %d s)", took / 1000, TIMEOUT_S);
    close(fd);
    /* a body a byte at a time: 200 bytes would take 50 s */
    char body[256];
    memset(body, 'v', 200);
    body[200] = 0;
    fd = raw_connect(D.port, NULL);
    const char *head = "POST /v1/skulls HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 200\r\n\r\n";
    CHECK(fd >= 0 && raw_send(fd, head, strlen(head)) == 0 && drip(fd, body, 250),
          "a body at 4 bytes/s is dropped");
    close(fd);
    /* ten at once, while the daemon keeps serving */
    int many[10];
    for (int i = 0; i < 10; i++)
        many[i] = raw_connect(D.port, NULL);
    for (int b = 0; b < 6; b++) {
        for (int i = 0; i < 10; i++)
            if (many[i] >= 0)
                raw_send(many[i], headers + b, 1);
        harness_sleep_ms(100);
    }
    alive("ten slow clients connected");
    int dropped = 0;
    for (int i = 0; i < 10; i++) {
        dropped += many[i] >= 0 && raw_closed(many[i], 4000 * TIMEOUT_S, NULL, 0);
        if (many[i] >= 0)
            close(many[i]);
    }
    CHECK(dropped == 10, "%d of 10 slow clients dropped", dropped);
    nothing_written("slowloris");
    alive("slowloris");
}

static void test_headers(void)
{
    size_t cap = 300000;
    char *req = malloc(cap), *resp = malloc(65536);
    /* 6 KB of one header: over our 4 KB limit, answered by us */
    int n = snprintf(req, cap, "GET /v1/skulls HTTP/1.1\r\nHost: x\r\nConnection: close\r\nX-Big: %06000d\r\n\r\n", 0);
    int st = raw_request(D.port, req, (size_t)n, resp, 65536);
    CHECK(st == 431 && strstr(resp, "\"max-header-kb\"") && strstr(resp, "\"value\":4"),
          "6 KB header: 431 naming max-header-kb: %.300s", resp);
    /* 200 KB: beyond what a connection may hold, answered by libmicrohttpd */
    n = snprintf(req, cap, "GET /v1/skulls HTTP/1.1\r\nHost: x\r\nX-Big: ");
    memset(req + n, 'b', 200000);
    n += 200000;
    n += snprintf(req + n, cap - (size_t)n, "\r\n\r\n");
    st = raw_request(D.port, req, (size_t)n, resp, 65536);
    CHECK(st == 431 || st == 413 || st == 400 || st == 0, "200 KB header: %d", st);
    /* 60 header fields (limit 40), and 3,000 */
    int counts_[2] = {60, 3000};
    for (int k = 0; k < 2; k++) {
        n = snprintf(req, cap, "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n");
        for (int i = 0; i < counts_[k]; i++)
            n += snprintf(req + n, cap - (size_t)n, "X-%d: v\r\n", i);
        n += snprintf(req + n, cap - (size_t)n, "\r\n");
        st = raw_request(D.port, req, (size_t)n, resp, 65536);
        CHECK(st == 431 && (k || strstr(resp, "\"max-headers\"")), "%d header fields: %d %.200s",
              counts_[k], st, resp);
    }
    /* a 100 KB URL */
    n = snprintf(req, cap, "GET /v1/skulls?label_prefix=");
    memset(req + n, 'u', 100000);
    n += 100000;
    n += snprintf(req + n, cap - (size_t)n, " HTTP/1.1\r\nHost: x\r\n\r\n");
    st = raw_request(D.port, req, (size_t)n, resp, 65536);
    CHECK((st >= 400 && st < 500) || st == 0, "100 KB URL: %d", st);
    free(req);
    free(resp);
    nothing_written("oversized headers");
    alive("oversized headers");
}

static void test_not_utf8(void)
{
    http_resp r;
    size_t n;
    char *obj = meshgen_sphere_obj(2, 902, &n);
    const char *paths[] = {"/v1/skulls?label=%FF%FE", "/v1/skulls?name=%C3%28.obj",
                           "/v1/skulls?notes=a%07b", "/v1/skulls?label=a%00b",
                           "/v1/skulls?case_number=%ED%A0%80"};
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++) {
        http_do(&D, "POST", paths[i], "model/obj", obj, n, &r);
        expect_4xx(&r, 400, "bad_request", NULL, paths[i]);
    }
    http_do(&D, "GET", "/v1/skulls?label_prefix=%FF", NULL, NULL, 0, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "non-UTF-8 filter");
    http_do(&D, "GET", "/v1/skulls?population=x%00y", NULL, NULL, 0, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "NUL in a filter");
    form_part bad_name[] = {{"mesh", "\xff\xfe.obj", "model/obj", obj, n}};
    http_form(&D, "/v1/skulls", bad_name, 1, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "non-UTF-8 file name in a form");
    form_part bad_meta[] = {{"mesh", "a.obj", "model/obj", obj, n},
                            {"metadata", NULL, NULL, "{\"label\": \"\xc3\x28\"}", 15}};
    http_form(&D, "/v1/skulls", bad_meta, 2, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "non-UTF-8 metadata part");
    const char *patches[] = {"{\"label\": \"\xff\"}", "{\"notes\": \"a\\u0000b\"}",
                             "{\"label\": \"bell\\u0007\"}", "{\"tags\": [\"\xc0\xaf\"]}"};
    char path[96];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    for (size_t i = 0; i < sizeof patches / sizeof patches[0]; i++) {
        http_do(&D, "PATCH", path, "application/json", patches[i], strlen(patches[i]), &r);
        expect_4xx(&r, 400, "bad_request", NULL, patches[i]);
    }
    free(obj);
    nothing_written("non-UTF-8 text");
    alive("non-UTF-8 text");
}

static void post_archive(const arc_entry *en, int count, int zip, int status, const char *code,
                         const char *limit, const char *what)
{
    size_t size;
    char *a = arc_build(en, count, zip, &size);
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", zip ? "application/zip" : "application/gzip", a, size, &r);
    expect_4xx(&r, status, code, limit, what);
    free(a);
}

static void test_archives(void)
{
    size_t n;
    char *obj = meshgen_sphere_obj(2, 903, &n);
    arc_entry ok = {"ok.obj", obj, n, 0};
    arc_entry up[] = {ok, {"../up.obj", obj, n, 0}};
    post_archive(up, 2, 0, 422, "archive_rejected", NULL, "../ in a tar.gz");
    post_archive(up, 2, 1, 422, "archive_rejected", NULL, "../ in a zip");
    arc_entry abs_[] = {{"/etc/abs.obj", obj, n, 0}};
    post_archive(abs_, 1, 0, 422, "archive_rejected", NULL, "absolute path");
    arc_entry link[] = {ok, {"link.obj", "/etc/passwd", 0, 1}};
    post_archive(link, 2, 0, 422, "archive_rejected", NULL, "symbolic link");
    arc_entry three[] = {ok, {"b.obj", obj, n, 0}, {"c.obj", obj, n, 0}};
    post_archive(three, 3, 0, 413, "too_large", "archive-max-entries", "more meshes than allowed");
    size_t big = (size_t)700 << 10; /* two of these: 1.4 MB uncompressed, limit 1 MB */
    char *zeros = calloc(1, big);
    arc_entry bomb[] = {{"z1.obj", zeros, big, 0}, {"z2.obj", zeros, big, 0}};
    post_archive(bomb, 2, 0, 413, "too_large", "archive-max-mb", "decompression bomb");
    post_archive(bomb, 2, 1, 413, "too_large", "archive-max-mb", "zip over --archive-max-mb");
    free(zeros);
    /* one entry over the upload limit (1 MB) and the archive limit (2 MB) of a second
     * daemon: the archive limit is what it breaks, 413, not a job with a failed entry */
    daemon_t D2;
    const char *args2[] = {"--max-upload-mb", "1", "--archive-max-mb", "2", "--quiet", NULL};
    char *zeros3 = calloc(1, (size_t)3 << 20);
    if (daemon_init(&D2, "hostile2") == 0 && daemon_start(&D2, args2) == 0) {
        arc_entry one[] = {{"big.obj", zeros3, (size_t)3 << 20, 0}};
        size_t zsize;
        char *z = arc_build(one, 1, 1, &zsize);
        http_resp zr;
        http_do(&D2, "POST", "/v1/jobs", "application/zip", z, zsize, &zr);
        expect_4xx(&zr, 413, "too_large", "archive-max-mb", "a zip entry over --archive-max-mb");
        free(z);
        daemon_stop(&D2);
    } else {
        CHECK(0, "a second daemon starts");
    }
    daemon_cleanup(&D2);
    free(zeros3);
    /* a link to a folder outside, then a file "through" it: links reject the archive */
    arc_entry dirlink[] = {{"d", "/etc", 0, 1}, {"d/evil.obj", obj, n, 0}};
    post_archive(dirlink, 2, 0, 422, "archive_rejected", NULL, "symlink to a folder, then d/evil.obj");
    /* one manifest row, two entries with that base name: which skull is AMBIG? */
    const char *csv = "file,label\nx.obj,AMBIG\n";
    arc_entry ambiguous[] = {{"manifest.csv", csv, strlen(csv), 0}, {"a/x.obj", obj, n, 0},
                             {"b/x.obj", obj, n, 0}};
    size_t asize;
    char *a = arc_build(ambiguous, 3, 0, &asize);
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", "application/gzip", a, asize, &r);
    CHECK(r.status == 422 && r.body && strstr(r.body, "a/x.obj") && strstr(r.body, "b/x.obj"),
          "one manifest row for a/x.obj and b/x.obj: 422 naming both: %ld %.300s", r.status,
          r.body ? r.body : "");
    http_resp_free(&r);
    free(a);
    free(obj);
    nothing_written("hostile archives");
    alive("hostile archives");
}

static void test_limits(void)
{
    http_resp r;
    size_t n;
    char *big = meshgen_sphere_obj(4, 904, &n); /* 2562 vertices, limit 1000 */
    http_do(&D, "POST", "/v1/skulls", "model/obj", big, n, &r);
    expect_4xx(&r, 413, "mesh_too_large", "max-vertices-read", "mesh over the vertex limit");
    free(big);
    size_t huge = (size_t)3 << 20;
    char *blob = calloc(1, huge);
    http_do(&D, "POST", "/v1/skulls", "application/octet-stream", blob, huge, &r);
    expect_4xx(&r, 413, "too_large", "max-upload-mb", "body over the upload limit");
    free(blob);
    char path[96], deep[64];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    snprintf(deep, sizeof deep, "{\"tags\": %s}", "[[[[[[[[[[\"x\"]]]]]]]]]]");
    http_do(&D, "PATCH", path, "application/json", deep, strlen(deep), &r);
    expect_4xx(&r, 400, "bad_request", "json-max-depth", "JSON nested too deep");
    char *longs = malloc(4096);
    int k = snprintf(longs, 4096, "{\"notes\": \"");
    memset(longs + k, 'n', 2000);
    snprintf(longs + k + 2000, 4096 - (size_t)k - 2000, "\"}");
    http_do(&D, "PATCH", path, "application/json", longs, strlen(longs), &r);
    expect_4xx(&r, 400, "bad_request", "json-max-string-kb", "JSON string too long");
    free(longs);
    nothing_written("limits");
    alive("limits");
}

static void test_absurd_numbers(void)
{
    http_resp r;
    char body[200], path[200];
    const char *ks[] = {"0", "-1", "1e9", "abc", "1.5", "", "0x10", "nan", "inf", "51",
                        "99999999999999999999"};
    for (size_t i = 0; i < sizeof ks / sizeof ks[0]; i++) {
        snprintf(path, sizeof path, "/v1/search?k=%s", ks[i]);
        snprintf(body, sizeof body, "{\"id\": \"%s\"}", ids[0]);
        http_do(&D, "POST", path, "application/json", body, strlen(body), &r);
        expect_4xx(&r, 400, "bad_request", NULL, path);
    }
    const char *kj[] = {"0", "-1", "1e9", "\"abc\"", "[1]", "{}", "null", "true", "1.5"};
    for (size_t i = 0; i < sizeof kj / sizeof kj[0]; i++) {
        snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": %s}", ids[0], kj[i]);
        http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
        expect_4xx(&r, 400, "bad_request", NULL, body);
    }
    const char *opts[] = {"min_similarity=2", "min_similarity=-0.1", "variant=evil",
                          "age_min=-5", "age_max=1e9"};
    for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++) {
        snprintf(path, sizeof path, "/v1/search?%s", opts[i]);
        snprintf(body, sizeof body, "{\"id\": \"%s\"}", ids[0]);
        http_do(&D, "POST", path, "application/json", body, strlen(body), &r);
        expect_4xx(&r, 400, "bad_request", NULL, path);
    }
    const char *pages[] = {"limit=-1", "limit=0", "limit=1001", "limit=99999999999999999999",
                           "limit=abc", "limit=", "cursor=-1", "cursor=abc", "cursor=1e3",
                           "cursor=99999999999999999999999"};
    for (size_t i = 0; i < sizeof pages / sizeof pages[0]; i++) {
        snprintf(path, sizeof path, "/v1/skulls?%s", pages[i]);
        http_do(&D, "GET", path, NULL, NULL, 0, &r);
        expect_4xx(&r, 400, "bad_request", NULL, path);
    }
    http_do(&D, "GET", "/v1/jobs?limit=-5", NULL, NULL, 0, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "jobs limit=-5");
    http_do(&D, "GET", "/v1/jobs?limit=99999999999", NULL, NULL, 0, &r);
    expect_4xx(&r, 400, "bad_request", NULL, "jobs limit=99999999999");
    nothing_written("absurd numbers");
    alive("absurd numbers");
}

/* A query-string form of s (every byte percent-encoded). */
static void pct(const char *s, char *out, size_t size)
{
    size_t n = 0;
    for (; *s && n + 4 < size; s++)
        n += (size_t)snprintf(out + n, size - n, "%%%02X", (unsigned char)*s);
    out[n] = 0;
}

static void test_sql(void)
{
    const char *payloads[] = {"'; DROP TABLE skulls; --", "%", "_", "' OR '1'='1",
                              "\\", "\"", "*/ --", "%_%"};
    const char *filters[] = {"label_prefix", "tag", "population", "case_number"};
    http_resp r;
    char enc[200], path[640], body[600];
    for (size_t p = 0; p < sizeof payloads / sizeof payloads[0]; p++) {
        pct(payloads[p], enc, sizeof enc);
        for (size_t f = 0; f < 4; f++) { /* literal data: matches nothing */
            snprintf(path, sizeof path, "/v1/skulls?%s=%s", filters[f], enc);
            http_do(&D, "GET", path, NULL, NULL, 0, &r);
            json_t *j = resp_json(&r);
            CHECK(r.status == 200 && json_integer_value(json_object_get(j, "total")) == 0,
                  "%s: %ld %.200s", path, r.status, r.body ? r.body : "");
            json_decref(j);
            http_resp_free(&r);
            snprintf(path, sizeof path, "/v1/search?%s=%s", filters[f], enc);
            snprintf(body, sizeof body, "{\"id\": \"%s\"}", ids[0]);
            http_do(&D, "POST", path, "application/json", body, strlen(body), &r);
            j = resp_json(&r);
            CHECK(r.status == 200 && json_array_size(json_object_get(j, "results")) == 0,
                  "search %s: %ld %.200s", path, r.status, r.body ? r.body : "");
            json_decref(j);
            http_resp_free(&r);
        }
        const char *methods[] = {"GET", "DELETE", "PATCH"};
        for (int m = 0; m < 3; m++) { /* as an id */
            snprintf(path, sizeof path, "/v1/skulls/%s", enc);
            http_do(&D, methods[m], path, m == 2 ? "application/json" : NULL, m == 2 ? "{}" : NULL,
                    m == 2 ? 2 : 0, &r);
            expect_4xx(&r, 404, NULL, NULL, path);
        }
        snprintf(path, sizeof path, "/v1/jobs/%s", enc);
        http_do(&D, "DELETE", path, NULL, NULL, 0, &r);
        expect_4xx(&r, 404, NULL, NULL, path);
        json_t *cmp = json_pack("{s:s, s:s}", "a", payloads[p], "b", ids[1]);
        char *cs = json_dumps(cmp, JSON_COMPACT);
        http_do(&D, "POST", "/v1/compare", "application/json", cs, strlen(cs), &r);
        expect_4xx(&r, 0, NULL, NULL, cs);
        free(cs);
        json_decref(cmp);
        /* as a label: stored and given back literally, found by a literal prefix */
        json_t *patch = json_pack("{s:s, s:[s]}", "label", payloads[p], "tags", payloads[p]);
        char *ps = json_dumps(patch, JSON_COMPACT);
        snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
        http_do(&D, "PATCH", path, "application/json", ps, strlen(ps), &r);
        json_t *j = resp_json(&r);
        const char *label = json_string_value(json_object_get(j, "label"));
        CHECK(r.status == 200 && label && !strcmp(label, payloads[p]), "PATCH label %s: %ld %.200s",
              payloads[p], r.status, r.body ? r.body : "");
        json_decref(j);
        http_resp_free(&r);
        free(ps);
        json_decref(patch);
        snprintf(path, sizeof path, "/v1/skulls?label_prefix=%s&tag=%s", enc, enc);
        http_do(&D, "GET", path, NULL, NULL, 0, &r);
        j = resp_json(&r);
        CHECK(r.status == 200 && json_integer_value(json_object_get(j, "total")) == 1,
              "literal prefix %s finds the one record: %.200s", payloads[p], r.body ? r.body : "");
        json_decref(j);
        http_resp_free(&r);
        http_do(&D, "PATCH", path, "application/json", "{}", 2, &r); /* a list path: 405 */
        expect_4xx(&r, 405, NULL, NULL, "PATCH on the list");
    }
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    const char *restore = "{\"label\": null, \"tags\": null}";
    http_do(&D, "PATCH", path, "application/json", restore, strlen(restore), &r);
    CHECK(r.status == 200, "restore the label");
    http_resp_free(&r);
    nothing_written("SQL metacharacters");
    alive("SQL metacharacters");
}

/* More connections than the daemon takes. libmicrohttpd closes a connection over the
 * per-address limit at once; over the global limit it stops accepting, so the excess
 * waits in the kernel's listen queue. Either way no more than the limit are served at
 * a time, the daemon lives, and every idle connection is dropped by the request
 * timeout (the queued ones once they are accepted). */
static void test_flood(void)
{
    enum { N = 30 }; /* per address; the daemon allows 20 per address, 40 in all */
    int a[N], b[N], open_a = 0, open_b = 0;
    for (int i = 0; i < N; i++)
        open_a += (a[i] = raw_connect(D.port, NULL)) >= 0;
    int refused_a = count_closed(a, N, 150);
    CHECK(open_a == N && refused_a >= N - 20, "per-address limit: %d of %d refused", refused_a, N);
    for (int i = 0; i < N; i++)
        open_b += (b[i] = raw_connect(D.port, "127.0.0.2")) >= 0;
    if (open_b == 0) {
        printf("test_hostile: 127.0.0.2 is not usable here; the global limit is not tested\n");
    } else {
        const char *req = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
        for (int i = 0; i < N; i++)
            if (b[i] >= 0)
                raw_send(b[i], req, strlen(req));
        int served_b = count_answered(b, N, 500);
        CHECK(served_b >= 1 && (N - refused_a) + served_b <= 40,
              "global limit: %d idle + %d served from another address (limit 40)", N - refused_a,
              served_b);
    }
    int dropped = 0, open_all = open_a + open_b;
    for (int i = 0; i < N; i++) { /* queued ones wait for a slot, then the timeout */
        dropped += a[i] >= 0 && raw_closed(a[i], 6000 * TIMEOUT_S, NULL, 0);
        dropped += b[i] >= 0 && raw_closed(b[i], 6000 * TIMEOUT_S, NULL, 0);
        if (a[i] >= 0)
            close(a[i]);
        if (b[i] >= 0)
            close(b[i]);
    }
    CHECK(dropped == open_all, "every flood connection is closed by the daemon in the end (%d of %d)",
          dropped, open_all);
    harness_sleep_ms(200);
    nothing_written("connection flood");
    alive("connection flood");
}

/* The daemon's sockets on its port in CLOSE-WAIT (the peer closed, the daemon has not
 * noticed), from /proc/net/tcp. */
static int close_wait_count(void)
{
    FILE *f = fopen("/proc/net/tcp", "r");
    char line[512];
    int n = 0;
    unsigned lport, state;
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, " %*d: %*x:%x %*x:%*x %x", &lport, &state) == 2 &&
            lport == (unsigned)D.port && state == 0x08)
            n++;
    fclose(f);
    return n;
}

/* ms until /healthz from src answers (a raw request), -1 when not within wait_ms. */
static double healthz_ms(const char *src, int wait_ms)
{
    const char *req = "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
    char buf[512];
    double t0 = harness_now_ms();
    int fd = raw_connect(D.port, src);
    if (fd < 0 || raw_send(fd, req, strlen(req)) < 0) {
        if (fd >= 0)
            close(fd);
        return -1;
    }
    buf[0] = 0;
    raw_closed(fd, wait_ms, buf, sizeof buf);
    close(fd);
    return strncmp(buf, "HTTP/1.1 200", 12) ? -1 : harness_now_ms() - t0;
}

/* Defect: half-open connections from many addresses, at the connection limit, then all
 * closed by the client: the daemon must notice at once (no CLOSE-WAIT left), and a
 * client on another address is served meanwhile and after. */
static void test_half_open(void)
{
    enum { ADDRS = 4, PER = 20 }; /* 80 against a limit of 40, 20 per address */
    int fd[ADDRS * PER], open_ = 0;
    const char *partial = "POST /v1/skulls HTTP/1.1\r\nHost: x\r\n";
    char src[32];
    for (int i = 0; i < ADDRS * PER; i++) {
        snprintf(src, sizeof src, "127.0.0.%d", 2 + i % ADDRS);
        fd[i] = raw_connect(D.port, src);
        if (fd[i] >= 0 && raw_send(fd[i], partial, strlen(partial)) == 0)
            open_++;
    }
    if (open_ == 0) {
        check_skip("test_hostile.half_open", "127.0.0.x source addresses not usable here");
        return;
    }
    harness_sleep_ms(300);
    double during = healthz_ms("127.0.0.9", 1000);
    CHECK(during >= 0, "a client on another address is served while %d half-open connections "
          "hold the limit (%.0f ms)", open_, during);
    for (int i = 0; i < ADDRS * PER; i++)
        if (fd[i] >= 0)
            close(fd[i]);
    int waiting = close_wait_count();
    for (double end = harness_now_ms() + 5000; waiting != 0 && harness_now_ms() < end;) {
        harness_sleep_ms(20);
        waiting = close_wait_count();
    }
    double after = healthz_ms(NULL, 5000);
    CHECK(waiting == 0, "the closed peers are noticed: %d sockets still in CLOSE-WAIT after 5 s",
          waiting);
    CHECK(after >= 0, "healthz right after the flood closed: %.0f ms", after);
    alive("half-open connections");
}

/* Defect: the bodies in flight had no budget (--body-budget-mb 2 here): two uploads that
 * announce 900 KB each hold it, the third gets 503 + Retry-After before sending a byte of
 * its body, naming the limit; once they go, uploads are taken again. Each state is polled
 * for until a deadline: the daemon takes the bodies in its own time, and it drops the two
 * that hold the budget after the request timeout (2 s), so every attempt starts its own
 * pair and gives the daemon a moment to take them before the third. */
static int over_budget_attempt(const char *head, int settle_ms, char *buf, size_t cap)
{
    int a = raw_connect(D.port, "127.0.0.5"), b = raw_connect(D.port, "127.0.0.6");
    int started = a >= 0 && b >= 0 && raw_send(a, head, strlen(head)) == 0 &&
                  raw_send(b, head, strlen(head)) == 0;
    buf[0] = 0;
    if (started) {
        harness_sleep_ms(settle_ms);
        int c = raw_connect(D.port, "127.0.0.7"); /* its body never comes */
        if (c >= 0 && raw_send(c, head, strlen(head)) == 0)
            raw_closed(c, 500, buf, cap);
        if (c >= 0)
            close(c);
    }
    if (a >= 0)
        close(a);
    if (b >= 0)
        close(b);
    return started;
}

static int is_budget_refusal(const char *buf)
{
    return !strncmp(buf, "HTTP/1.1 503", 12) && strstr(buf, "Retry-After: 2") &&
           strstr(buf, "\"body-budget-mb\"");
}

static void test_body_budget(void)
{
    char head[256], buf[2048];
    snprintf(head, sizeof head, "POST /v1/skulls HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
             "Content-Length: 900000\r\n\r\nv 0 0 0\n");
    int started = 1, attempts = 0;
    buf[0] = 0;
    for (double end = harness_now_ms() + 20000; /* a loaded machine takes its time */
         started && !is_budget_refusal(buf) && harness_now_ms() < end; attempts++)
        started = over_budget_attempt(head, 50 + 50 * (attempts % 8), buf, sizeof buf);
    CHECK(started, "two uploads started");
    CHECK(is_budget_refusal(buf),
          "a third upload over the body budget: 503 with Retry-After (%d attempts): %.300s",
          attempts, buf);
    http_resp r;
    size_t n;
    char *obj = meshgen_sphere_obj(4, 905, &n); /* over the vertex limit: 413 once read */
    http_do(&D, "POST", "/v1/skulls", "model/obj", obj, n, &r);
    for (double end = harness_now_ms() + 20000; r.status == 503 && harness_now_ms() < end;) {
        http_resp_free(&r);
        harness_sleep_ms(20);
        http_do(&D, "POST", "/v1/skulls", "model/obj", obj, n, &r);
    }
    expect_4xx(&r, 413, "mesh_too_large", NULL, "an upload once the budget is free again");
    free(obj);
    nothing_written("body budget");
}

/* Defect: JSON bodies had only the upload limit (JSON costs ~20x its size parsed): a JSON
 * body over --json-max-kb (16 here) is a 413 naming it, by Content-Length or chunked. */
static void test_json_limit(void)
{
    size_t big = 20 << 10;
    char *body = malloc(big + 1);
    body[0] = '[';
    for (size_t i = 1; i + 2 < big; i += 2)
        memcpy(body + i, "1,", 2);
    memcpy(body + big - 2, "1]", 2);
    body[big] = 0;
    http_resp r;
    http_do(&D, "POST", "/v1/search", "application/json", body, big, &r);
    expect_4xx(&r, 413, "too_large", "json-max-kb", "a 20 KB JSON search body");
    http_do(&D, "POST", "/v1/compare", "application/json; charset=utf-8", body, big, &r);
    expect_4xx(&r, 413, "too_large", "json-max-kb", "a 20 KB JSON compare body");
    char head[256], resp[4096];
    int k = snprintf(head, sizeof head, "POST /v1/search HTTP/1.1\r\nHost: x\r\nContent-Type: "
                     "application/json\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
                     "%zx\r\n", big);
    size_t total = (size_t)k + big + 7;
    char *req = malloc(total + 1);
    memcpy(req, head, (size_t)k);
    memcpy(req + k, body, big);
    memcpy(req + k + big, "\r\n0\r\n\r\n", 7);
    CHECK(raw_request(D.port, req, total, resp, sizeof resp) == 413 &&
              strstr(resp, "\"json-max-kb\""), "a chunked 20 KB JSON body: %.300s", resp);
    free(req);
    free(body);
    nothing_written("JSON limit");
}

/* Defect 7: a %00 in the path cut it short; a repeated parameter took the last value;
 * 1,500 parameters (3 KB) got no answer; a 431 was counted as route "healthz". */
static void test_request_line(void)
{
    char req[600], resp[4096];
    const char *paths[] = {"/v1/skulls/%s%%00garbage/../x", "/v1/audit%%00xyz"};
    for (int i = 0; i < 2; i++) {
        char path[200];
        snprintf(path, sizeof path, paths[i], ids[0]);
        int n = snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", path);
        int st = raw_request(D.port, req, (size_t)n, resp, sizeof resp);
        CHECK(st == 400 && strstr(resp, "NUL"), "%s: 400 naming the NUL: %d %.200s", path, st, resp);
    }
    http_resp r;
    http_do(&D, "GET", "/v1/skulls?limit=1&limit=2", NULL, NULL, 0, &r);
    CHECK(r.status == 400 && r.body && strstr(r.body, "limit\\\" is given more than once"),
          "a repeated query parameter: %ld %.200s", r.status, r.body ? r.body : "");
    http_resp_free(&r);
    size_t cap = 20000;
    char *big = malloc(cap);
    int n = snprintf(big, cap, "GET /v1/skulls?");
    for (int i = 0; i < 1500 && (size_t)n + 12 < cap; i++) /* 3 KB, within --max-header-kb */
        n += snprintf(big + n, cap - (size_t)n, "%sq", i ? "&" : "");
    n += snprintf(big + n, cap - (size_t)n, " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    int st = raw_request(D.port, big, (size_t)n, resp, sizeof resp);
    CHECK(st == 400 && strstr(resp, "too many query parameters"),
          "1,500 query parameters: an answer, 400: %d %.200s", st, resp);
    free(big);
    char *req2 = malloc(6000);
    n = snprintf(req2, 6000, "GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\nX-Big: %05000d\r\n\r\n", 0);
    st = raw_request(D.port, req2, (size_t)n, resp, sizeof resp);
    free(req2);
    http_do(&D, "GET", "/metrics", NULL, NULL, 0, &r);
    CHECK(st == 431 && r.body && !strstr(r.body, "route=\"healthz\",status=\"431\"") &&
              strstr(r.body, "route=\"unmatched\",status=\"431\""),
          "a 431 is counted as unmatched, not healthz (%d)", st);
    http_resp_free(&r);
}

/* Defect 7: a descriptor enrolled as JSON was stored with negative or descending
 * eigenvalues, a "format" of any text, and unknown keys inside "mesh" dropped: now a
 * 400 (the format) or 422 (the descriptor does not parse, as for a decreasing CDF). */
static void test_descriptor_json(void)
{
    struct {
        const char *what, *expect;
    } cases[] = {{"negative eigenvalue", "negative"}, {"descending eigenvalues", "ascend"},
                 {"format ../../etc/passwd", "format"}, {"unknown key in mesh", "unknown field"}};
    for (int c = 0; c < 4; c++) {
        swkdd_descriptor *d = synth_descriptor_of(77);
        json_t *o = descriptor_to_json(d, "x.obj", "obj", 0);
        swkdd_descriptor_free(d);
        json_t *ev = json_object_get(o, "eigenvalues");
        if (c == 0)
            json_array_set_new(ev, 1, json_real(-5.0));
        if (c == 1) {
            double a = json_real_value(json_array_get(ev, 2));
            json_array_set_new(ev, 2, json_real(json_real_value(json_array_get(ev, 3)) + 1.0));
            json_array_set_new(ev, 3, json_real(a));
        }
        if (c == 2)
            json_object_set_new(o, "format", json_string("../../etc/passwd"));
        if (c == 3)
            json_object_set_new(json_object_get(o, "mesh"), "evil", json_integer(1));
        char *text = json_dumps(o, JSON_COMPACT);
        json_decref(o);
        http_resp r;
        http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
        CHECK((r.status == 400 || r.status == 422) && r.body && strstr(r.body, cases[c].expect),
              "descriptor JSON with a %s: 400/422 naming it: %ld %.300s", cases[c].what, r.status,
              r.body ? r.body : "");
        http_resp_free(&r);
        free(text);
    }
    nothing_written("bad descriptor JSON");
}

static int enrol_two(void)
{
    for (int i = 0; i < 2; i++) {
        size_t n;
        char *obj = meshgen_sphere_obj(2, 800 + (uint64_t)i, &n);
        http_resp r;
        http_do(&D, "POST", "/v1/skulls?label=base", "model/obj", obj, n, &r);
        json_t *j = resp_json(&r);
        const char *id = json_string_value(json_object_get(j, "id"));
        ids[i] = id ? strdup(id) : NULL;
        CHECK(r.status == 201 && ids[i], "enrol sphere %d: %ld %.200s", i, r.status, r.body ? r.body : "");
        json_decref(j);
        http_resp_free(&r);
        free(obj);
    }
    return ids[0] && ids[1] ? 0 : -1;
}

/* One answer on a kept-alive connection: reads until its headers and Content-Length bytes
 * of body are in (or wait_ms pass); 1 when complete. */
static int read_answer(int fd, char *buf, size_t cap, int wait_ms)
{
    size_t len = 0;
    double end = harness_now_ms() + wait_ms;
    buf[0] = 0;
    for (;;) {
        const char *eoh = strstr(buf, "\r\n\r\n"), *cl = strcasestr(buf, "Content-Length:");
        if (eoh && cl && len >= (size_t)(eoh + 4 - buf) + strtoul(cl + 15, NULL, 10))
            return 1;
        int left = (int)(end - harness_now_ms());
        struct pollfd p = {fd, POLLIN, 0};
        if (left <= 0 || poll(&p, 1, left) <= 0 || len + 1 >= cap)
            return 0;
        ssize_t k = recv(fd, buf + len, cap - 1 - len, 0);
        if (k <= 0)
            return 0;
        len += (size_t)k;
        buf[len] = 0;
    }
}

/* Every answer says how long a kept-alive connection may stay idle: one second less than
 * the header timeout (2 s here). A client that waits that long and sends its next request
 * is served on the same connection; one that stays idle past the header timeout is
 * dropped. */
static void test_keep_alive_hint(void)
{
    const char *req = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
    char buf[8192];
    int fd = raw_connect(D.port, NULL);
    CHECK(fd >= 0 && raw_send(fd, req, strlen(req)) == 0 && read_answer(fd, buf, sizeof buf, 5000) &&
              strstr(buf, "HTTP/1.1 200") && strstr(buf, "\r\nKeep-Alive: timeout=1\r\n"),
          "the answer carries Keep-Alive: timeout=1: %.400s", buf);
    usleep(1000 * 1000);
    CHECK(raw_send(fd, req, strlen(req)) == 0 && read_answer(fd, buf, sizeof buf, 5000) &&
              strstr(buf, "HTTP/1.1 200"),
          "after the hinted second of idleness the same connection is served: %.200s", buf);
    CHECK(raw_closed(fd, 4000 * TIMEOUT_S, NULL, 0),
          "idle past the header timeout, the connection is dropped");
    close(fd);
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    if (daemon_init(&D, "hostile") < 0)
        return 1;
    const char *args[] = {"--max-upload-mb", "1", "--max-vertices-read", "1000",
                          "--archive-max-entries", "2", "--archive-max-mb", "1",
                          "--connection-limit", "40", "--per-ip-connection-limit", "20",
                          "--request-timeout", "2", "--max-header-kb", "4", "--max-headers", "40",
                          "--json-max-depth", "8", "--json-max-string-kb", "1", "--workers", "1",
                          "--max-k", "50", "--header-timeout", "2", "--body-budget-mb", "2",
                          "--json-max-kb", "16", "--quiet", NULL};
    CHECK(daemon_start(&D, args) == 0, "daemon starts (%s)", D.bin);
    if (D.pid && enrol_two() == 0) {
        BASE = counts();
        CHECK(BASE.skulls == 2 && BASE.meshes == 2, "two records in the database (%lld)", BASE.skulls);
        test_truncated();
        test_slowloris();
        test_headers();
        test_not_utf8();
        test_archives();
        test_limits();
        test_absurd_numbers();
        test_sql();
        test_flood();
        test_half_open();
        test_body_budget();
        test_json_limit();
        test_request_line();
        test_keep_alive_hint();
        test_descriptor_json();
        CHECK(daemon_stop(&D) == 0, "SIGTERM after the attacks: clean exit");
    }
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    free(ids[0]);
    free(ids[1]);
    return check_report("test_hostile");
}
