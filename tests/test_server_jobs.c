/*
 * test_server_jobs.c — bulk enrolment through the real daemon: a 24-entry tar.gz with a
 * manifest, a broken mesh and a duplicate; progress observed to advance; a daemon
 * restart in the middle (the job resumes, nothing is enrolled twice); cancel; and
 * archives that must be refused (path tricks, links, bombs, bad manifests) with nothing
 * written. Meshes with the descriptors `describe --out` made for them (<sha256>.json
 * entries): taken without describing, and with --verify-sample 1 a forged one (two
 * entries swapped, which every format check accepts) fails its entry, naming the
 * difference, while the others are stored as imported and checked.
 */
#include <math.h>

#include "archive_builder.h"
#include "check.h"
#include "descriptor_json.h"
#include "sha256.h"
#include "meshgen.h"
#include "server_harness.h"
#include "swkdd.h"

static daemon_t D;

static char *sphere(uint64_t seed, int subdiv, size_t *size)
{
    swkdd_mesh *m = meshgen_icosphere(subdiv);
    meshgen_jitter(m, 0.02, seed);
    char *out = NULL;
    swkdd_mesh_write(m, SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_LE, &out, size, NULL);
    swkdd_mesh_free(m);
    return out;
}

static const char *code_of(const http_resp *r)
{
    static char buf[64];
    return resp_error_code(r, buf, sizeof buf);
}

static long post_archive(const char *bytes, size_t n, const char *query, http_resp *r)
{
    char path[200];
    snprintf(path, sizeof path, "/v1/jobs%s", query ? query : "");
    return http_do(&D, "POST", path, "application/gzip", bytes, n, r);
}

static int job_count(void)
{
    http_resp r;
    http_do(&D, "GET", "/v1/jobs", NULL, NULL, 0, &r);
    json_t *j = resp_json(&r);
    int n = (int)json_array_size(json_object_get(j, "jobs"));
    json_decref(j);
    http_resp_free(&r);
    return n;
}

static void refused(const arc_entry *en, int n, int zip, long status, const char *code, const char *what)
{
    size_t size;
    char *a = arc_build(en, n, zip, &size);
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", zip ? "application/zip" : "application/gzip", a, size, &r);
    CHECK(r.status == status && !strcmp(code_of(&r), code), "%s: %ld %.250s", what, r.status,
          r.body ? r.body : "");
    http_resp_free(&r);
    free(a);
}

static void test_refused(void)
{
    size_t n;
    char *m = sphere(1, 2, &n);
    arc_entry ok = {"ok.stl", m, n, 0};
    arc_entry e1[] = {ok, {"../evil.stl", m, n, 0}};
    refused(e1, 2, 0, 422, "archive_rejected", "../ in an entry name");
    arc_entry e2[] = {{"/etc/evil.stl", m, n, 0}};
    refused(e2, 1, 0, 422, "archive_rejected", "absolute entry name");
    arc_entry e3[] = {{"a/../../b.stl", m, n, 0}};
    refused(e3, 1, 1, 422, "archive_rejected", ".. inside a zip entry name");
    arc_entry e4[] = {{"dir\\x.stl", m, n, 0}};
    refused(e4, 1, 0, 422, "archive_rejected", "backslash in an entry name");
    arc_entry e5[] = {ok, {"link.stl", "/etc/passwd", 0, 1}};
    refused(e5, 2, 0, 422, "archive_rejected", "symbolic link entry");
    arc_entry e6[] = {{"\xff\xfe.stl", m, n, 0}};
    refused(e6, 1, 0, 422, "archive_rejected", "non-UTF-8 entry name");
    const char *csv_bad = "file,colour\nok.stl,red\n", *csv_missing = "file,label\nnope.stl,x\n";
    arc_entry e7[] = {ok, {"manifest.csv", csv_bad, strlen(csv_bad), 0}};
    refused(e7, 2, 0, 422, "archive_rejected", "manifest with an unknown column");
    arc_entry e8[] = {ok, {"manifest.csv", csv_missing, strlen(csv_missing), 0}};
    refused(e8, 2, 0, 422, "archive_rejected", "manifest naming a missing file");
    arc_entry e9[] = {ok, {"manifest.json", "{\"ok.stl\": {", 12, 0}};
    refused(e9, 2, 1, 422, "archive_rejected", "broken manifest.json");
    arc_entry e10[] = {{"README.txt", "hello", 5, 0}};
    refused(e10, 1, 0, 422, "archive_rejected", "no meshes");
    size_t bomb = (size_t)20 << 20; /* 20 MB of zeros: ~20 KB compressed, limit 8 MB */
    char *zeros = calloc(1, bomb);
    arc_entry e11[] = {{"a.stl", zeros, bomb / 2, 0}, {"b.stl", zeros, bomb / 2, 0}};
    refused(e11, 2, 0, 413, "too_large", "decompression bomb");
    free(zeros);
    arc_entry many[31];
    char names[31][24];
    for (int i = 0; i < 31; i++) {
        snprintf(names[i], sizeof names[i], "m%02d.stl", i);
        many[i] = (arc_entry){names[i], m, n, 0};
    }
    refused(many, 31, 0, 413, "too_large", "more entries than --archive-max-entries");
    http_resp r;
    post_archive("\x1f\x8b this is not gzip", 19, NULL, &r);
    CHECK(r.status == 415, "not an archive: %ld %.200s", r.status, r.body ? r.body : "");
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/jobs", "text/html", "<p>", 3, &r);
    CHECK(r.status == 415, "wrong content type: %ld", r.status);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/jobs?priority=high", "application/gzip", "x", 1, &r);
    CHECK(r.status == 400, "unknown query parameter: %ld", r.status);
    http_resp_free(&r);
    CHECK(job_count() == 0, "no job was created by a refused archive");
    http_do(&D, "GET", "/v1/jobs/job_nothing", NULL, NULL, 0, &r);
    CHECK(r.status == 404, "unknown job: %ld", r.status);
    http_resp_free(&r);
    http_do(&D, "DELETE", "/v1/jobs/job_nothing", NULL, NULL, 0, &r);
    CHECK(r.status == 404, "cancel unknown job: %ld", r.status);
    http_resp_free(&r);
    CHECK(http_get_status(&D, "/healthz") == 200, "still serving");
    free(m);
}

static json_t *job_status(const char *id, int all)
{
    char path[200];
    snprintf(path, sizeof path, "/v1/jobs/%s%s", id, all ? "?entries=all" : "");
    return http_get_json(&D, path);
}

static int jint(const json_t *o, const char *k) { return (int)json_integer_value(json_object_get(o, k)); }

enum { SPHERES = 20, ENTRIES = SPHERES + 4 };

static void test_job_with_restart(void)
{
    arc_entry en[ENTRIES + 1];
    char *bufs[ENTRIES] = {0}, names[ENTRIES][32];
    size_t sizes[ENTRIES];
    for (int i = 0; i < SPHERES; i++) {
        bufs[i] = sphere(1000 + (uint64_t)i, 3, &sizes[i]);
        snprintf(names[i], sizeof names[i], "spheres/s%02d.stl", i);
        en[i] = (arc_entry){names[i], bufs[i], sizes[i], 0};
    }
    char file[512];
    snprintf(file, sizeof file, "%s/openforge_skull_b.stl", check_data_dir());
    bufs[SPHERES] = read_file(file, &sizes[SPHERES]);
    swkdd_mesh *b = swkdd_mesh_read(bufs[SPHERES], sizes[SPHERES], SWKDD_FORMAT_UNKNOWN, NULL, NULL);
    const double rot[12] = {0, -2, 0, 2, 0, 0, 0, 0, 2, 5, -3, 1}; /* rotate, scale, move */
    swkdd_mesh_transform(b, rot);
    swkdd_mesh_write(b, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &bufs[SPHERES + 1], &sizes[SPHERES + 1], NULL);
    swkdd_mesh_free(b);
    en[SPHERES] = (arc_entry){"skulls/b.stl", bufs[SPHERES], sizes[SPHERES], 0};
    en[SPHERES + 1] = (arc_entry){"skulls/b_moved.obj", bufs[SPHERES + 1], sizes[SPHERES + 1], 0};
    en[SPHERES + 2] = (arc_entry){"broken.stl", "solid x\nfacet normal 0 0 1\nouter loop\n", 38, 0};
    en[SPHERES + 3] = (arc_entry){"copy_of_s00.stl", bufs[0], sizes[0], 0};
    const char *manifest = "[{\"file\": \"skulls/b.stl\", \"label\": \"Skull B\", \"sex\": \"male\", \"case_number\": \"K-7\"},"
                           " {\"file\": \"b_moved.obj\", \"label\": \"Skull B moved\", \"tags\": [\"copy\"]}]";
    en[ENTRIES] = (arc_entry){"manifest.json", manifest, strlen(manifest), 0};
    size_t size;
    char *archive = arc_build(en, ENTRIES + 1, 0, &size);
    http_resp r;
    post_archive(archive, size, "?name=batch.tar.gz&population=test-pop", &r);
    json_t *j = resp_json(&r);
    const char *jid = json_string_value(json_object_get(j, "id"));
    char id[64] = "";
    if (jid)
        snprintf(id, sizeof id, "%s", jid);
    CHECK(r.status == 202 && *id && jint(j, "total") == ENTRIES && !strncmp(r.location, "/v1/jobs/", 9),
          "job accepted: %ld %.300s", r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(archive);
    if (!*id)
        return;

    /* watch it advance, restart the daemon in the middle */
    int last = -1, changes = 0, restarted = 0, saw_eta = 0, done = 0, before_restart = 0;
    double t0 = harness_now_ms();
    while (!done && harness_now_ms() - t0 < 240000) {
        json_t *s = job_status(id, 0);
        int processed = s ? jint(s, "processed") : last;
        CHECK(processed >= last, "progress never goes back (%d after %d)", processed, last);
        if (processed != last)
            changes++;
        last = processed;
        saw_eta |= s && json_is_number(json_object_get(s, "eta_s"));
        done = s && !strcmp(json_string_value(json_object_get(s, "status")) ?: "", "done");
        json_decref(s);
        if (!restarted && processed >= 3 && processed < ENTRIES - 3) {
            before_restart = processed;
            CHECK(daemon_stop(&D) == 0, "graceful stop in the middle of the job");
            const char *args[] = {"--archive-max-mb", "8", "--archive-max-entries", "30", "--quiet", NULL};
            CHECK(daemon_start(&D, args) == 0, "restart");
            restarted = 1;
            json_t *after = job_status(id, 0);
            CHECK(after && jint(after, "processed") >= before_restart,
                  "the restarted daemon reports the work done before (%d >= %d)",
                  after ? jint(after, "processed") : -1, before_restart);
            json_decref(after);
        }
        harness_sleep_ms(20);
    }
    CHECK(done, "the job finished");
    CHECK(restarted, "the daemon was restarted mid-job (progress %d)", before_restart);
    CHECK(changes >= 3, "progress observed to advance (%d distinct values)", changes);
    CHECK(saw_eta, "an ETA was reported while running");
    json_t *s = job_status(id, 1);
    CHECK(jint(s, "done") == ENTRIES - 2 && jint(s, "duplicates") == 1 && jint(s, "failed") == 1 &&
              jint(s, "pending") == 0,
          "final counts: done %d, duplicates %d, failed %d", jint(s, "done"), jint(s, "duplicates"),
          jint(s, "failed"));
    json_t *entries = json_object_get(s, "entries");
    int broken_reported = 0, dup_points_to_s00 = 0;
    const char *s00 = NULL;
    for (size_t i = 0; i < json_array_size(entries); i++) {
        json_t *e = json_array_get(entries, i);
        const char *f = json_string_value(json_object_get(e, "file"));
        if (f && !strcmp(f, "spheres/s00.stl"))
            s00 = json_string_value(json_object_get(e, "id"));
    }
    for (size_t i = 0; i < json_array_size(entries); i++) {
        json_t *e = json_array_get(entries, i);
        const char *f = json_string_value(json_object_get(e, "file")) ?: "";
        const char *st = json_string_value(json_object_get(e, "status")) ?: "";
        if (!strcmp(f, "broken.stl"))
            broken_reported = !strcmp(st, "failed") &&
                              json_string_value(json_object_get(json_object_get(e, "error"), "message"));
        if (!strcmp(f, "copy_of_s00.stl"))
            dup_points_to_s00 = !strcmp(st, "duplicate") && s00 &&
                                !strcmp(json_string_value(json_object_get(e, "id")) ?: "", s00);
    }
    CHECK(broken_reported, "the broken mesh is reported with its error");
    CHECK(dup_points_to_s00, "the duplicate entry names the record it duplicates");
    json_decref(s);

    /* nothing enrolled twice; manifest and default metadata applied */
    http_do(&D, "GET", "/v1/skulls?limit=1000", NULL, NULL, 0, &r);
    j = resp_json(&r);
    json_t *skulls = json_object_get(j, "skulls");
    int from_job = 0, manifest_ok = 0, defaults_ok = 1;
    for (size_t i = 0; i < json_array_size(skulls); i++) {
        json_t *k = json_array_get(skulls, i);
        if (strcmp(json_string_value(json_object_get(k, "source")) ?: "", "job"))
            continue;
        from_job++;
        defaults_ok &= !strcmp(json_string_value(json_object_get(k, "population")) ?: "", "test-pop");
        if (!strcmp(json_string_value(json_object_get(k, "label")) ?: "", "Skull B"))
            manifest_ok = !strcmp(json_string_value(json_object_get(k, "sex")) ?: "", "male") &&
                          !strcmp(json_string_value(json_object_get(k, "case_number")) ?: "", "K-7");
    }
    CHECK(from_job == ENTRIES - 2, "each good entry enrolled exactly once (%d records)", from_job);
    CHECK(manifest_ok, "manifest metadata applied");
    CHECK(defaults_ok, "query-parameter defaults applied to every entry");
    json_decref(j);
    http_resp_free(&r);
    for (int i = 0; i < ENTRIES; i++)
        free(bufs[i]);
}

static void test_cancel(void)
{
    enum { N = 12 };
    arc_entry en[N];
    char *bufs[N], names[N][24];
    size_t sizes[N];
    for (int i = 0; i < N; i++) {
        bufs[i] = sphere(5000 + (uint64_t)i, 3, &sizes[i]);
        snprintf(names[i], sizeof names[i], "c%02d.stl", i);
        en[i] = (arc_entry){names[i], bufs[i], sizes[i], 0};
    }
    size_t size;
    char *archive = arc_build(en, N, 1, &size);
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", "application/zip", archive, size, &r);
    json_t *j = resp_json(&r);
    char id[64] = "", path[128];
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(j, "id")) ?: "");
    CHECK(r.status == 202, "zip job accepted: %ld", r.status);
    json_decref(j);
    http_resp_free(&r);
    snprintf(path, sizeof path, "/v1/jobs/%s", id);
    http_do(&D, "DELETE", path, NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && !strcmp(json_string_value(json_object_get(j, "status")) ?: "", "cancelled"),
          "cancel: %ld %.200s", r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    harness_sleep_ms(1500);
    json_t *s = job_status(id, 0);
    CHECK(s && !strcmp(json_string_value(json_object_get(s, "status")) ?: "", "cancelled") &&
              jint(s, "pending") == 0 && jint(s, "cancelled") > 0 &&
              jint(s, "done") + jint(s, "cancelled") == N,
          "a cancelled job stays cancelled: done %d, cancelled %d", jint(s, "done"), jint(s, "cancelled"));
    json_decref(s);
    free(archive);
    for (int i = 0; i < N; i++)
        free(bufs[i]);
}

/* The job finished (or the deadline passed): its status with entries, or NULL. */
static json_t *wait_done(const char *id)
{
    json_t *s = NULL;
    double t0 = harness_now_ms();
    while (*id && harness_now_ms() - t0 < 120000) {
        json_decref(s);
        s = job_status(id, 1);
        if (s && !strcmp(json_string_value(json_object_get(s, "status")) ?: "", "done"))
            break;
        harness_sleep_ms(100);
    }
    return s;
}

/* describe --out's file for a mesh: the descriptor JSON with mesh_sha256; forged swaps the
 * first and last swkdd entries. */
static char *pair_json(const char *mesh, size_t n, int forged, char sha[65], size_t *len)
{
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_error e = {0};
    swkdd_descriptor *d = swkdd_describe_bytes(mesh, n, SWKDD_FORMAT_STL, NULL, &p, &e);
    CHECK(d != NULL, "describe: %s", e.text);
    if (!d)
        return NULL;
    sha256_hex(mesh, n, sha);
    json_t *o = descriptor_to_json(d, "x.stl", "stl", 0);
    swkdd_descriptor_free(d);
    json_object_set_new(o, "mesh_sha256", json_string(sha));
    json_t *sw = json_object_get(o, "swkdd");
    if (forged) {
        json_t *first = json_incref(json_array_get(sw, 0));
        size_t last = json_array_size(sw) - 1;
        json_array_set(sw, 0, json_array_get(sw, last));
        json_array_set_new(sw, last, first);
    }
    char *text = json_dumps(o, JSON_REAL_PRECISION(17));
    json_decref(o);
    *len = text ? strlen(text) : 0;
    return text;
}

static void test_job_pairs(void)
{
    enum { PAIRS = 3 };
    char *meshes[PAIRS], *descs[PAIRS], names[2 * PAIRS][256], sha[PAIRS][65];
    size_t msize[PAIRS], dsize[PAIRS];
    arc_entry en[2 * PAIRS];
    for (int i = 0; i < PAIRS; i++) {
        meshes[i] = sphere(5000 + (uint64_t)i, 2, &msize[i]);
        descs[i] = pair_json(meshes[i], msize[i], i == PAIRS - 1, sha[i], &dsize[i]);
        snprintf(names[i], sizeof names[i], "pairs/p%d.stl", i);
        snprintf(names[PAIRS + i], sizeof names[PAIRS + i], "descriptors/%s.json", sha[i]);
        en[i] = (arc_entry){names[i], meshes[i], msize[i], 0};
        en[PAIRS + i] = (arc_entry){names[PAIRS + i], descs[i] ? descs[i] : "", dsize[i], 0};
    }
    size_t size;
    char *archive = arc_build(en, 2 * PAIRS, 0, &size);
    http_resp r;
    post_archive(archive, size, "?name=pairs.tar.gz", &r);
    json_t *j = resp_json(&r);
    char id[64] = "";
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(j, "id")) ?: "");
    CHECK(r.status == 202 && jint(j, "total") == PAIRS, "pairs job accepted: %ld %.300s", r.status,
          r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(archive);
    json_t *s = wait_done(id);
    CHECK(s && jint(s, "done") == PAIRS - 1 && jint(s, "failed") == 1,
          "pairs: done %d, failed %d", s ? jint(s, "done") : -1, s ? jint(s, "failed") : -1);
    json_t *entries = json_object_get(s, "entries");
    int checked = 0, forgery_named = 0;
    for (size_t i = 0; i < json_array_size(entries); i++) {
        json_t *e = json_array_get(entries, i);
        const char *msg = json_string_value(json_object_get(json_object_get(e, "error"), "message"));
        const char *rid = json_string_value(json_object_get(e, "id"));
        if (msg && strstr(msg, "its descriptor (sampled) differs") && strstr(msg, "swkdd["))
            forgery_named = !strcmp(json_string_value(json_object_get(e, "file")) ?: "", names[PAIRS - 1]);
        if (rid) {
            char path[128];
            snprintf(path, sizeof path, "/v1/skulls/%s", rid);
            json_t *rec = http_get_json(&D, path);
            checked += !strcmp(json_string_value(json_object_get(rec, "descriptor_origin")) ?: "",
                               "imported_checked");
            json_decref(rec);
        }
    }
    CHECK(forgery_named, "the forged descriptor fails its entry, naming the largest difference");
    CHECK(checked == PAIRS - 1, "the others are stored as imported and checked (%d)", checked);
    json_decref(s);
    for (int i = 0; i < PAIRS; i++) {
        free(meshes[i]);
        free(descs[i]);
    }
}

/* The descriptor origin of the record the job made of entry file, into origin. */
static void entry_origin(json_t *status, const char *file, char origin[32])
{
    json_t *entries = json_object_get(status, "entries");
    snprintf(origin, 32, "no record");
    for (size_t i = 0; i < json_array_size(entries); i++) {
        json_t *entry = json_array_get(entries, i);
        const char *rid = json_string_value(json_object_get(entry, "id"));
        if (!rid || strcmp(json_string_value(json_object_get(entry, "file")) ?: "", file))
            continue;
        char path[128];
        snprintf(path, sizeof path, "/v1/skulls/%s", rid);
        json_t *rec = http_get_json(&D, path);
        snprintf(origin, 32, "%s",
                 json_string_value(json_object_get(rec, "descriptor_origin")) ?: "?");
        json_decref(rec);
    }
}

/* One new pair among meshes that have no descriptor (those the cluster failed on) and,
 * when enrolled_seed is set, the pair of a mesh already enrolled: at the default share
 * the sample, at least one, falls on the new pair whatever the job's id. */
static void test_lone_pair(uint64_t seed, uint64_t enrolled_seed)
{
    enum { BROKEN = 24 };
    char names[BROKEN + 4][160], sha[2][65], origin[32];
    size_t msize[2], dsize[2];
    char *mesh[2] = {sphere(seed, 2, &msize[0]),
                     enrolled_seed ? sphere(enrolled_seed, 2, &msize[1]) : NULL};
    char *desc[2] = {pair_json(mesh[0], msize[0], 0, sha[0], &dsize[0]),
                     mesh[1] ? pair_json(mesh[1], msize[1], 0, sha[1], &dsize[1]) : NULL};
    arc_entry en[BROKEN + 4];
    int n = 0;
    for (int i = 0; i < BROKEN; i++) {
        snprintf(names[n], sizeof names[n], "failed/f%02d.stl", i);
        en[n] = (arc_entry){names[n], "not a mesh", 10, 0};
        n++;
    }
    for (int k = 0; k < 2 && mesh[k]; k++) {
        snprintf(names[n], sizeof names[n], "pair/p%d.stl", k);
        en[n] = (arc_entry){names[n], mesh[k], msize[k], 0};
        snprintf(names[n + 1], sizeof names[n + 1], "descriptors/%s.json", sha[k]);
        en[n + 1] = (arc_entry){names[n + 1], desc[k] ? desc[k] : "", dsize[k], 0};
        n += 2;
    }
    size_t size;
    char *archive = arc_build(en, n, 0, &size);
    http_resp r;
    post_archive(archive, size, "?name=lone.tar.gz", &r);
    json_t *j = resp_json(&r);
    char id[64] = "";
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(j, "id")) ?: "");
    CHECK(r.status == 202, "lone pair job accepted: %ld %.300s", r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(archive);
    json_t *s = wait_done(id);
    CHECK(s && jint(s, "done") == 1 && jint(s, "duplicates") == !!enrolled_seed &&
              jint(s, "failed") == BROKEN,
          "lone pair: done %d, duplicate %d, failed %d", s ? jint(s, "done") : -1,
          s ? jint(s, "duplicates") : -1, s ? jint(s, "failed") : -1);
    entry_origin(s, "pair/p0.stl", origin);
    CHECK(!strcmp(origin, "imported_checked"),
          "the one new pair among %d meshes without a descriptor%s is the one checked (%s)",
          BROKEN, enrolled_seed ? " and one already enrolled" : "", origin);
    json_decref(s);
    for (int k = 0; k < 2; k++) {
        free(mesh[k]);
        free(desc[k]);
    }
}

int main(void)
{
    if (daemon_init(&D, "jobs") < 0)
        return 1;
    const char *args[] = {"--archive-max-mb", "8", "--archive-max-entries", "30", "--quiet", NULL};
    CHECK(daemon_start(&D, args) == 0, "daemon starts (%s)", D.bin);
    if (D.pid) {
        test_refused();
        test_job_with_restart();
        test_cancel();
        test_lone_pair(6100, 0);
        test_lone_pair(6101, 6100);
        CHECK(daemon_stop(&D) == 0, "graceful stop");
        const char *all[] = {"--archive-max-mb", "8", "--archive-max-entries", "30", "--quiet",
                             "--verify-sample", "1", NULL};
        CHECK(daemon_start(&D, all) == 0, "daemon starts with --verify-sample 1");
        test_job_pairs();
        CHECK(daemon_stop(&D) == 0, "graceful stop");
    }
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    return check_report("test_server_jobs");
}
