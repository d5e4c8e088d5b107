/*
 * test_server_open_set.c — the open-set decision in the real daemon's search answers
 * (loopback port, a real SQLite file), with calibration tables written here and given by
 * `serve --open-set-calibration`: a copy of an enrolled skull decided a match and the
 * other skulls no_match with the rates of the file's thresholds, a record without a mesh
 * given no decision and why, the answer's open_set object (score, the calibration's
 * verify N and a note when the search verified another number, the searches, both
 * operating points, the table's sha256), answers without verify saying that no decision
 * was made, a header-only table deciding nothing, and the daemon refusing to start on a
 * malformed table, on a table made for another score and on a missing file.
 */
#include "check.h"
#include "descriptor_json.h"
#include "enrol_file.h"
#include "server_harness.h"
#include "sha256.h"
#include "swkdd.h"
#include "verification_score.h"

/* T_match = 0.03 (fpir 0.000977 <= 0.1 %), T_possible = 0.06 (fpir 0.009766 <= 1 %).
 * openforge_skull_e onto c, one skull, scores about 0.015; onto d and f, two other skulls,
 * 0.075 and more (the 90th percentile of the distances as a share of the RMS radius:
 * docs/method.md "Identity by geometry"). */
#define CAL_ROWS                                                                           \
    "0.010000\t0.000000\t0.300000\n"                                                       \
    "0.030000\t0.000977\t0.050000\n"                                                       \
    "0.045000\t0.003906\t0.020000\n"                                                       \
    "0.060000\t0.009766\t0.015625\n"                                                       \
    "0.200000\t0.200000\t0.000000\n"
#define CAL_VERIFY 4

typedef struct {
    daemon_t d;
    char cal[400], sha[65];
    char *c, *dd, *f, *desc_only;
} env;

static void write_table(env *t, const char *name, const char *score, const char *rows)
{
    char text[2048];
    snprintf(text, sizeof text,
             "# written by tests/test_server_open_set.c\n# score\t%s\n# verify\t%d\n"
             "# searches\tmated\t64\tnonmated\t1024\n# threshold\tfpir\tfnir\n%s",
             score, CAL_VERIFY, rows);
    snprintf(t->cal, sizeof t->cal, "%s/%s", t->d.dir, name);
    FILE *f = fopen(t->cal, "w");
    CHECK(f && fputs(text, f) >= 0 && fclose(f) == 0, "write %s", t->cal);
    sha256_hex(text, strlen(text), t->sha);
}

/* POST /v1/search with openforge_skull_e as the query mesh; the answer (or NULL). */
static json_t *search_e(daemon_t *d, const char *params)
{
    char path[600], url[300];
    snprintf(path, sizeof path, "%s/openforge_skull_e.stl", check_data_dir());
    size_t size = 0;
    char *bytes = read_file(path, &size);
    snprintf(url, sizeof url, "/v1/search?%s", params);
    http_resp r;
    http_do(d, "POST", url, "model/stl", bytes, bytes ? size : 0, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && j, "search %s: %ld %.300s", params, r.status, r.body ? r.body : "");
    long status = r.status;
    http_resp_free(&r);
    free(bytes);
    return status == 200 ? j : (json_decref(j), NULL);
}

static json_t *search_json(daemon_t *d, const char *body)
{
    http_resp r;
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && j, "search %s: %ld %.300s", body, r.status, r.body ? r.body : "");
    long status = r.status;
    http_resp_free(&r);
    return status == 200 ? j : (json_decref(j), NULL);
}

static json_t *row_of(const json_t *res, const char *id)
{
    size_t i;
    json_t *row;
    json_array_foreach(json_object_get(res, "results"), i, row)
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", id))
            return row;
    return NULL;
}

static double num(const json_t *o, const char *key)
{
    const json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : -99.0;
}

static const char *str(const json_t *o, const char *key)
{
    return json_string_value(json_object_get(o, key)) ?: "";
}

static void expect_decision(const json_t *res, const char *id, const char *level, double t,
                            double fpir, double fnir, const char *what)
{
    const json_t *v = json_object_get(row_of(res, id), "verification");
    CHECK(v && !strcmp(str(v, "decision"), level), "%s: decision %s, want %s (score %g)", what,
          str(v, "decision"), level, num(v, "score"));
    CHECK(num(v, "decision_threshold") == t && num(v, "decision_fpir") == fpir &&
              num(v, "decision_fnir") == fnir,
          "%s: the rates of threshold %g: fpir %g fnir %g, want %g, %g, %g", what,
          num(v, "decision_threshold"), num(v, "decision_fpir"), num(v, "decision_fnir"), t, fpir,
          fnir);
    CHECK(num(v, "score") >= 0 && !json_object_get(v, "decision_reason"),
          "%s: the score it was decided on, and no reason for a made decision", what);
}

static void check_open_set_object(const env *t, const json_t *o, int verify)
{
    const json_t *s = json_object_get(o, "searches"), *m = json_object_get(o, "match"),
                 *p = json_object_get(o, "possible");
    CHECK(!strcmp(str(o, "score"), verification_score_name()) &&
              !strcmp(str(o, "calibration"), "file") && !strcmp(str(o, "sha256"), t->sha),
          "open_set names the score, the file and its sha256: %s %s %s", str(o, "score"),
          str(o, "calibration"), str(o, "sha256"));
    CHECK(num(o, "calibrated_verify") == CAL_VERIFY && num(o, "verify") == verify,
          "open_set: calibrated_verify %g, verify %g (want %d, %d)", num(o, "calibrated_verify"),
          num(o, "verify"), CAL_VERIFY, verify);
    CHECK(num(s, "mated") == 64 && num(s, "nonmated") == 1024, "open_set.searches as the file's");
    CHECK(num(m, "threshold") == 0.03 && num(m, "fpir") == 0.000977 && num(m, "fnir") == 0.05 &&
              num(m, "max_fpir") == 0.001,
          "open_set.match is the file's row at 0.03");
    CHECK(num(p, "threshold") == 0.06 && num(p, "fpir") == 0.009766 &&
              num(p, "fnir") == 0.015625 && num(p, "max_fpir") == 0.01,
          "open_set.possible is the file's row at 0.06");
    const json_t *note = json_object_get(o, "note");
    if (verify == CAL_VERIFY)
        CHECK(json_is_null(note), "no note when the search verified as many as the calibration");
    else
        CHECK(strstr(json_string_value(note) ?: "", "verify=4") &&
                  strstr(json_string_value(note) ?: "", "approximately"),
              "verify=%d says the rates hold approximately: %s", verify,
              json_string_value(note) ?: "(none)");
}

static void check_verified(env *t)
{
    json_t *res = search_e(&t->d, "k=4&verify=4");
    if (!res)
        return;
    CHECK(num(res, "verified") == 4, "all four records verified: %g", num(res, "verified"));
    expect_decision(res, t->c, "match", 0.03, 0.000977, 0.05, "e onto c (one skull)");
    expect_decision(res, t->dd, "no_match", 0.06, 0.009766, 0.015625, "e onto d (another)");
    expect_decision(res, t->f, "no_match", 0.06, 0.009766, 0.015625, "e onto f (another)");
    const json_t *v = json_object_get(row_of(res, t->desc_only), "verification");
    CHECK(!strcmp(str(v, "error"), "no_mesh") && json_is_null(json_object_get(v, "decision")) &&
              json_is_null(json_object_get(v, "decision_fpir")) &&
              strstr(str(v, "decision_reason"), "no_mesh"),
          "a row whose alignment could not be made has no decision and says why: %s",
          str(v, "decision_reason"));
    check_open_set_object(t, json_object_get(res, "open_set"), 4);
    CHECK(!json_object_get(res, "decision") && !json_object_get(res, "decision_reason"),
          "a verified answer decides per row, not at its top");
    json_decref(res);

    /* fewer verified than the calibration's N: said in the answer */
    res = search_e(&t->d, "k=4&verify=2&rank_by=verified");
    if (res) {
        check_open_set_object(t, json_object_get(res, "open_set"), 2);
        const json_t *first = json_array_get(json_object_get(res, "results"), 0);
        CHECK(!strcmp(str(first, "id"), t->c) &&
                  !strcmp(str(json_object_get(first, "verification"), "decision"), "match"),
              "ranked by verification, c comes first as a match");
    }
    json_decref(res);

    /* by id: c's own original is not enrolled twice, so nothing else is a match */
    char body[256];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 3, \"verify\": 2}", t->c);
    res = search_json(&t->d, body);
    size_t i;
    json_t *row;
    int decided = 0;
    json_array_foreach(res ? json_object_get(res, "results") : NULL, i, row) {
        const json_t *v2 = json_object_get(row, "verification");
        if (!v2 || json_object_get(v2, "error"))
            continue;
        decided++;
        CHECK(!strcmp(str(v2, "decision"), "no_match"), "c's original onto %s: %s", str(row, "label"),
              str(v2, "decision"));
    }
    CHECK(decided >= 1, "the id search decided %d rows", decided);
    json_decref(res);
}

static void expect_unverified(json_t *res, const char *what)
{
    if (!res)
        return;
    CHECK(json_is_null(json_object_get(res, "decision")) &&
              !strcmp(str(res, "decision_reason"),
                      "no verification requested: a ranking alone cannot say a skull is "
                      "absent; add verify=N"),
          "%s: decision null and the reason: %s", what, str(res, "decision_reason"));
    CHECK(!json_object_get(res, "open_set") &&
              !json_object_get(json_array_get(json_object_get(res, "results"), 0), "verification"),
          "%s: no open_set object, no verification", what);
    json_decref(res);
}

static void check_unverified(env *t)
{
    expect_unverified(search_e(&t->d, "k=3"), "a mesh search");
    char body[256];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 3}", t->c);
    expect_unverified(search_json(&t->d, body), "an id search");
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 3, \"verify\": 0}", t->dd);
    expect_unverified(search_json(&t->d, body), "an id search with verify=0");
}

/* A header-only table: every verified row says there is no threshold to decide by. */
static void check_header_only(env *t)
{
    CHECK(daemon_stop(&t->d) == 0, "the calibrated daemon stops cleanly");
    write_table(t, "empty.tsv", verification_score_name(), "");
    const char *args[] = {"--quiet", "--open-set-calibration", t->cal, NULL};
    t->d.port = 0;
    CHECK(daemon_start(&t->d, args) == 0, "the daemon starts on a header-only table");
    json_t *res = t->d.pid ? search_e(&t->d, "k=4&verify=4") : NULL;
    size_t i;
    json_t *row;
    int rows = 0;
    json_array_foreach(res ? json_object_get(res, "results") : NULL, i, row) {
        const json_t *v = json_object_get(row, "verification");
        if (!v || json_object_get(v, "error"))
            continue;
        rows++;
        CHECK(json_is_null(json_object_get(v, "decision")) &&
                  json_is_null(json_object_get(v, "decision_threshold")) &&
                  strstr(str(v, "decision_reason"), "holds no threshold"),
              "a header-only table decides nothing: %s", str(v, "decision_reason"));
    }
    CHECK(rows == 3, "three verified rows undecided: %d", rows);
    const json_t *o = json_object_get(res, "open_set");
    CHECK(o && json_is_null(json_object_get(o, "match")) &&
              json_is_null(json_object_get(o, "possible")) &&
              strstr(str(o, "note"), "holds no threshold") && !strcmp(str(o, "sha256"), t->sha),
          "open_set says why: %s", str(o, "note"));
    json_decref(res);
    CHECK(daemon_stop(&t->d) == 0, "the header-only daemon stops cleanly");
}

/* Each bad table keeps the daemon from starting, and its log names the problem. */
static void check_refusals(env *t)
{
    char other[80];
    snprintf(other, sizeof other, "not_%s", verification_score_name());
    const struct {
        const char *name, *score, *rows, *want;
    } bad[] = {
        {"falling.tsv", verification_score_name(), "0.02\t0\t0.1\n0.01\t0.001\t0.05\n",
         "line 7: thresholds must rise strictly"},
        {"rates.tsv", verification_score_name(), "0.01\t0\t1.2\n", "line 6: fpir and fnir are rates"},
        {"other.tsv", other, "0.01\t0\t0.1\n", other},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_table(t, bad[i].name, bad[i].score, bad[i].rows);
        const char *args[] = {"--quiet", "--open-set-calibration", t->cal, NULL};
        t->d.port = 0;
        CHECK(daemon_start(&t->d, args) < 0, "%s: the daemon refuses to start", bad[i].name);
        daemon_kill9(&t->d);
        size_t size = 0;
        char *log = read_file(t->d.log, &size);
        CHECK(log && strstr(log, bad[i].want) && strstr(log, bad[i].name),
              "%s: the start-up error names \"%s\"", bad[i].name, bad[i].want);
        free(log);
    }
    const char *args[] = {"--quiet", "--open-set-calibration", "/nonexistent/open_set.tsv", NULL};
    CHECK(daemon_start(&t->d, args) < 0, "a missing calibration file refuses the start");
    daemon_kill9(&t->d);
    size_t size = 0;
    char *log = read_file(t->d.log, &size);
    CHECK(log && strstr(log, "cannot read the open-set calibration /nonexistent/open_set.tsv"),
          "and names the file");
    free(log);
}

int main(void)
{
    env t = {0};
    if (daemon_init(&t.d, "open-set") < 0)
        return 1;
    write_table(&t, "open_set.tsv", verification_score_name(), CAL_ROWS);
    const char *args[] = {"--queue", "32", "--quiet", "--open-set-calibration", t.cal, NULL};
    CHECK(daemon_start(&t.d, args) == 0, "daemon starts with --open-set-calibration (%s)", t.d.bin);
    if (t.d.pid) {
        t.c = enrol_data_file(&t.d, "openforge_skull_c.stl", "c");
        t.dd = enrol_data_file(&t.d, "openforge_skull_d.stl", "d");
        t.f = enrol_data_file(&t.d, "openforge_skull_f.stl", "f");
        /* a record with no original to align */
        t.desc_only = enrol_descriptor_only(&t.d, "openforge_skull_b.stl");
    }
    if (t.c && t.dd && t.f && t.desc_only) {
        check_verified(&t);
        check_unverified(&t);
        check_header_only(&t);
        check_refusals(&t);
    }
    if (t.d.pid)
        CHECK(daemon_stop(&t.d) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&t.d);
    free(t.c);
    free(t.dd);
    free(t.f);
    free(t.desc_only);
    daemon_cleanup(&t.d);
    return check_report("test_server_open_set");
}
