/*
 * test_server_align.c — verification by alignment on the real daemon (loopback port, a
 * real SQLite file): POST /v1/compare align=true between enrolled ids and with an
 * uploaded mesh, the vertex-coloured PLY, a record enrolled from a descriptor alone
 * (no_mesh), POST /v1/search verify=3 with rank_by=verified by mesh and by id, the
 * verification shortlist (the spectrum's top interleaved with wkdd_svd's, store/shortlist.h:
 * a candidate below the spectrum's k is aligned and answered as a row), and 400s naming the
 * parameter for bad and hostile values of align, deviations, verify and rank_by.
 */
#include <math.h>

#include "check.h"
#include "descriptor_json.h"
#include "enrol_file.h"
#include "server_harness.h"
#include "swkdd.h"

static double relative(const json_t *alignment, const char *key)
{
    return json_number_value(json_object_get(json_object_get(alignment, "relative"), key));
}

static void check_compare(daemon_t *d, const char *c, const char *e, const char *dd,
                          const char *desc_only)
{
    char body[256];
    http_resp r;
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\"}", e, c);
    http_do(d, "POST", "/v1/compare?align=true", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r), *al = json_object_get(j, "alignment");
    CHECK(r.status == 200 && al, "compare align=true: %ld %.300s", r.status, r.body ? r.body : "");
    json_t *dev = json_object_get(al, "deviations");
    CHECK(relative(al, "median") < 0.02 && relative(al, "p90") < 0.05,
          "e onto c are one skull: median %g p90 %g", relative(al, "median"), relative(al, "p90"));
    CHECK(!strcmp(json_string_value(json_object_get(dev, "mesh")) ?: "", "moving") &&
              !strcmp(json_string_value(json_object_get(al, "moving")) ?: "", "a"),
          "the deviations index a's vertices");
    CHECK(json_integer_value(json_object_get(dev, "count")) == 8291 &&
              json_array_size(json_object_get(dev, "values")) == 8291,
          "one deviation per vertex of e: %lld", (long long)json_integer_value(json_object_get(dev, "count")));
    double radius = json_number_value(json_object_get(al, "fixed_radius"));
    double median = json_number_value(json_object_get(json_object_get(al, "distances"), "median"));
    CHECK(radius > 0 && fabs(median - relative(al, "median") * radius) < 1e-9 * radius,
          "figures in both units agree: %g vs %g * %g", median, relative(al, "median"), radius);
    CHECK(json_array_size(json_object_get(json_object_get(al, "transform"), "matrix")) == 3,
          "a 3x4 transform");
    CHECK(json_object_get(json_object_get(j, "variants"), "swkdd") != NULL,
          "the descriptor's similarities are still there");
    json_decref(j);
    http_resp_free(&r);

    /* the same as a JSON field, without the deviations; d is another skull */
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\", \"align\": true, "
             "\"deviations\": \"none\"}", dd, c);
    http_do(d, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    al = json_object_get(j, "alignment");
    CHECK(r.status == 200 && al && !json_object_get(al, "deviations"),
          "align as a field, deviations=none: %ld", r.status);
    CHECK(relative(al, "median") > 0.02, "d onto c are two skulls: median %g", relative(al, "median"));
    json_decref(j);
    http_resp_free(&r);

    /* without align: no alignment */
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\"}", e, c);
    http_do(d, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && !json_object_get(j, "alignment"), "no alignment unless asked");
    json_decref(j);
    http_resp_free(&r);

    /* a record enrolled from a descriptor alone */
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\", \"align\": true}", e, desc_only);
    http_do(d, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    al = json_object_get(j, "alignment");
    CHECK(r.status == 200 && !strcmp(json_string_value(json_object_get(al, "error")) ?: "", "no_mesh") &&
              strstr(json_string_value(json_object_get(al, "message")) ?: "", desc_only),
          "a descriptor-only side says no_mesh naming it: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
}

static void check_ply_download(daemon_t *d, const char *c)
{
    char path[600];
    snprintf(path, sizeof path, "%s/openforge_skull_e.stl", check_data_dir());
    size_t size = 0;
    char *bytes = read_file(path, &size);
    form_part parts[2] = {{"a", "e.stl", "model/stl", bytes, size}, {"b", NULL, NULL, c, strlen(c)}};
    http_resp r;
    http_form(d, "/v1/compare?align=true&deviations=ply", parts, 2, &r);
    CHECK(r.status == 200 && !strcmp(r.content_type, "model/ply"), "the PLY: %ld %s", r.status,
          r.content_type);
    CHECK(r.body && r.len > 100 && !strncmp(r.body, "ply\n", 4) &&
              strstr(r.body, "element vertex 8291\n") &&
              strstr(r.body, "property uchar red\n"),
          "a vertex-coloured PLY of the uploaded mesh");
    http_resp_free(&r);
    free(bytes);
}

/* Results 0..n-1 verified, the reordered ones ascending by the verification score
 * (store/verification_score.c: p90_rel, the answer's relative.p90), verified first. */
static void check_verified_order(const json_t *results, int n, const char *what)
{
    double last = -1.0;
    int seen_unverified = 0;
    for (int i = 0; i < n; i++) {
        const json_t *row = json_array_get(results, (size_t)i), *v = json_object_get(row, "verification");
        CHECK(v != NULL, "%s: result %d has its verification", what, i + 1);
        CHECK(json_integer_value(json_object_get(row, "rank")) == i + 1, "%s: ranks renumbered", what);
        CHECK(json_integer_value(json_object_get(row, "descriptor_rank")) >= 1,
              "%s: the descriptor's rank is kept", what);
        if (json_object_get(v, "error")) {
            seen_unverified = 1;
            continue;
        }
        double m = relative(v, "p90");
        CHECK(!seen_unverified && m >= last, "%s: verified results first, by p90 (%g after %g)",
              what, m, last);
        last = m;
    }
}

static void check_search(daemon_t *d, const char *c, const char *e, const char *desc_only)
{
    char path[600];
    snprintf(path, sizeof path, "%s/openforge_skull_e.stl", check_data_dir());
    size_t size = 0;
    char *bytes = read_file(path, &size);
    http_resp r;
    http_do(d, "POST", "/v1/search?k=5&verify=3&rank_by=verified", "model/stl", bytes, size, &r);
    json_t *j = resp_json(&r), *results = json_object_get(j, "results");
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "verified")) == 3 &&
              !strcmp(json_string_value(json_object_get(j, "rank_by")) ?: "", "verified"),
          "search verify=3 rank_by=verified: %ld %.300s", r.status, r.body ? r.body : "");
    check_verified_order(results, 3, "mesh search");
    int c_at = 0, e_at = 0, no_mesh = 0;
    for (size_t i = 0; i < json_array_size(results); i++) {
        const json_t *row = json_array_get(results, i), *v = json_object_get(row, "verification");
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", c))
            c_at = (int)i + 1;
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", e))
            e_at = (int)i + 1;
        if (!strcmp(json_string_value(json_object_get(v, "error")) ?: "", "no_mesh")) {
            no_mesh++;
            CHECK(strstr(json_string_value(json_object_get(v, "message")) ?: "", desc_only) != NULL,
                  "no_mesh names the record");
        }
        CHECK(i < 3 || !v, "only the top 3 are verified");
    }
    const json_t *first = json_object_get(json_array_get(results, 0), "verification");
    /* e's own record is the query itself: distance 0; c is the same skull, next */
    CHECK(e_at == 1 && relative(first, "median") < 1e-9 && json_number_value(json_object_get(first, "overlap")) == 1.0,
          "the enrolled copy of the query comes first, at distance 0 (at %d)", e_at);
    if (c_at >= 1 && c_at <= 3)
        CHECK(c_at == 2 && relative(json_object_get(json_array_get(results, 1), "verification"), "median") < 0.02,
              "c, one skull with the query e, comes next once verified (at %d)", c_at);
    printf("  e: c at rank %d after verification, %d no_mesh among the top 3\n", c_at, no_mesh);
    json_decref(j);
    http_resp_free(&r);

    /* every record verified: c, the same skull as e, moves up to just after e's own copy
     * wherever the descriptor put it */
    http_do(d, "POST", "/v1/search?k=5&verify=5&rank_by=verified", "model/stl", bytes, size, &r);
    j = resp_json(&r);
    results = json_object_get(j, "results");
    check_verified_order(results, (int)json_array_size(results), "verify=5");
    const json_t *second = json_array_get(results, 1);
    CHECK(!strcmp(json_string_value(json_object_get(second, "id")) ?: "", c),
          "verified, c is second after e's own copy (descriptor rank %lld)",
          (long long)json_integer_value(json_object_get(second, "descriptor_rank")));
    json_t *last = json_object_get(json_array_get(results, json_array_size(results) - 1), "verification");
    CHECK(!strcmp(json_string_value(json_object_get(last, "error")) ?: "", "no_mesh"),
          "the descriptor-only record comes last, unverified");
    json_decref(j);
    http_resp_free(&r);

    /* by id: the record's original is the query */
    char body[256];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 5, \"verify\": 3, \"rank_by\": \"verified\"}", c);
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    results = json_object_get(j, "results");
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "verified")) == 3,
          "search by id with verify: %ld %.300s", r.status, r.body ? r.body : "");
    check_verified_order(results, 3, "id search");
    json_decref(j);
    http_resp_free(&r);

    /* the default order stays the descriptor's */
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 5, \"verify\": 3}", c);
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    results = json_object_get(j, "results");
    int ordered = r.status == 200;
    for (size_t i = 0; i < json_array_size(results); i++)
        ordered &= json_integer_value(json_object_get(json_array_get(results, i), "descriptor_rank")) ==
                   (json_int_t)i + 1;
    CHECK(ordered && !strcmp(json_string_value(json_object_get(j, "rank_by")) ?: "", "similarity"),
          "verify without rank_by keeps the descriptor's order");
    json_decref(j);
    http_resp_free(&r);

    /* a descriptor-only query has no mesh */
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"verify\": 2}", desc_only);
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    char code[64];
    CHECK(r.status == 422 && !strcmp(resp_error_code(&r, code, sizeof code), "no_mesh"),
          "verify on a descriptor-only query: %ld %s", r.status, code);
    http_resp_free(&r);
    free(bytes);
}

/* A 400 whose message names `name`. */
static void expect_400(daemon_t *d, const char *path, const char *type, const char *body,
                       const char *name)
{
    http_resp r;
    http_do(d, "POST", path, type, body, body ? strlen(body) : 0, &r);
    json_t *j = resp_json(&r);
    const char *msg = json_string_value(json_object_get(json_object_get(j, "error"), "message"));
    CHECK(r.status == 400 && msg && strstr(msg, name), "%s: %ld %s (want a 400 naming %s)", path,
          r.status, msg ? msg : (r.body ? r.body : ""), name);
    json_decref(j);
    http_resp_free(&r);
}

/* The ids of a search by id under a variant, best first (the record itself excluded). */
static int ranking_of(daemon_t *d, const char *id, const char *variant, char out[][64], int max)
{
    char body[256];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": %d, \"variant\": \"%s\"}", id, max,
             variant);
    http_resp r;
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r), *results = json_object_get(j, "results");
    int n = 0;
    for (; n < max && n < (int)json_array_size(results); n++)
        snprintf(out[n], 64, "%s",
                 json_string_value(json_object_get(json_array_get(results, (size_t)n), "id")) ?: "");
    json_decref(j);
    http_resp_free(&r);
    return n;
}

/* verify=2 with k=2 on a query whose best by wkdd_svd is not in the spectrum's top 2: the
 * shortlist is the spectrum's first and wkdd_svd's first, so that one is aligned and
 * answered as a third row at its spectrum rank; the spectrum's second is a row, unaligned.
 * Before the shortlist, verify=2 aligned the spectrum's top 2. */
static void check_shortlist(daemon_t *d, char *const *ids, int count)
{
    char spec[8][64], svd[8][64];
    const char *query = NULL;
    for (int i = 0; i < count && !query; i++) {
        int ns = ranking_of(d, ids[i], "spectrum", spec, 8), nv = ranking_of(d, ids[i], "wkdd_svd", svd, 8);
        if (ns >= 3 && nv >= 1 && strcmp(svd[0], spec[0]) && strcmp(svd[0], spec[1]))
            query = ids[i];
    }
    CHECK(query != NULL, "a query whose wkdd_svd nearest is outside the spectrum's top 2 (c, e, d, low, f)");
    if (!query)
        return;
    char body[256];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 2, \"verify\": 2}", query);
    http_resp r;
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r), *results = json_object_get(j, "results"), *list = json_object_get(j, "shortlist");
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "verified")) == 2 &&
              json_array_size(list) == 2 &&
              !strcmp(json_string_value(json_array_get(list, 0)) ?: "", spec[0]) &&
              !strcmp(json_string_value(json_array_get(list, 1)) ?: "", svd[0]),
          "shortlist: the spectrum's first, then wkdd_svd's: %ld %.400s", r.status, r.body ? r.body : "");
    const json_t *third = json_array_get(results, 2);
    json_int_t at = json_integer_value(json_object_get(third, "rank"));
    CHECK(json_array_size(results) == 3 && json_object_get(json_array_get(results, 0), "verification") &&
              !json_object_get(json_array_get(results, 1), "verification") &&
              !strcmp(json_string_value(json_object_get(third, "id")) ?: "", svd[0]) &&
              json_object_get(third, "verification") && at >= 3 &&
              json_integer_value(json_object_get(third, "descriptor_rank")) == at &&
              !strcmp(json_string_value(json_object_get(json_array_get(results, 1), "id")) ?: "", spec[1]),
          "wkdd_svd's pick is a third row at its spectrum rank (%lld), verified; the spectrum's "
          "second is not", (long long)at);
    json_decref(j);
    http_resp_free(&r);
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 2, \"verify\": 2, \"rank_by\": \"verified\"}",
             query);
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    results = json_object_get(j, "results");
    CHECK(r.status == 200 && json_array_size(results) == 3, "rank_by=verified: %ld", r.status);
    check_verified_order(results, 2, "shortlist");
    CHECK(!json_object_get(json_array_get(results, 2), "verification"),
          "rank_by=verified: the unaligned row comes last");
    json_decref(j);
    http_resp_free(&r);
}

static void check_bad_values(daemon_t *d, const char *c)
{
    char ids[200], big[5000];
    snprintf(ids, sizeof ids, "{\"a\": \"%s\", \"b\": \"%s\"}", c, c);
    const char *compare_bad[][2] = {
        {"/v1/compare?align=maybe", "align"},       {"/v1/compare?align=", "align"},
        {"/v1/compare?align=TRUE", "align"},        {"/v1/compare?align=2", "align"},
        {"/v1/compare?deviations=ply", "deviations"},
        {"/v1/compare?align=true&deviations=colours", "deviations"},
        {"/v1/compare?align=true&deviation=ply", "deviation"},
    };
    for (size_t i = 0; i < sizeof compare_bad / sizeof compare_bad[0]; i++)
        expect_400(d, compare_bad[i][0], "application/json", ids, compare_bad[i][1]);
    snprintf(big, sizeof big, "{\"a\": \"%s\", \"b\": \"%s\", \"align\": \"yes\"}", c, c);
    expect_400(d, "/v1/compare", "application/json", big, "align");
    snprintf(big, sizeof big, "{\"a\": \"%s\", \"b\": \"%s\", \"align\": true, \"deviations\": 3}", c, c);
    expect_400(d, "/v1/compare", "application/json", big, "deviations");

    char q[200];
    snprintf(q, sizeof q, "{\"id\": \"%s\"}", c);
    const char *search_bad[][2] = {
        {"/v1/search?verify=21", "verify"},   {"/v1/search?verify=-1", "verify"},
        {"/v1/search?verify=1.5", "verify"},  {"/v1/search?verify=abc", "verify"},
        {"/v1/search?verify=0x3", "verify"},  {"/v1/search?verify=", "verify"},
        {"/v1/search?verify=inf", "verify"},  {"/v1/search?verify=1e400", "verify"},
        {"/v1/search?verify=99999999999999999999", "verify"},
        {"/v1/search?rank_by=best", "rank_by"}, {"/v1/search?rank_by=", "rank_by"},
        {"/v1/search?rank_by=verified", "rank_by"},
        {"/v1/search?verify=0&rank_by=verified", "rank_by"},
    };
    for (size_t i = 0; i < sizeof search_bad / sizeof search_bad[0]; i++)
        expect_400(d, search_bad[i][0], "application/json", q, search_bad[i][1]);
    /* hostile: a very long value, a value that is an object, a descriptor with verify */
    memset(big, '7', 4000);
    big[4000] = 0;
    char path[5100];
    snprintf(path, sizeof path, "/v1/search?verify=%.4000s", big);
    expect_400(d, path, "application/json", q, "verify");
    snprintf(big, sizeof big, "{\"id\": \"%s\", \"verify\": {\"n\": 3}}", c);
    expect_400(d, "/v1/search", "application/json", big, "verify");
    snprintf(big, sizeof big, "{\"id\": \"%s\", \"rank_by\": [\"verified\"]}", c);
    expect_400(d, "/v1/search", "application/json", big, "rank_by");
    snprintf(big, sizeof big, "{\"id\": \"%s\", \"verify\": true}", c);
    expect_400(d, "/v1/search", "application/json", big, "verify");
    expect_400(d, "/v1/search?verify=2", "application/json",
               "{\"descriptor\": {\"swkdd\": []}}", "verify");
}

int main(void)
{
    daemon_t d;
    if (daemon_init(&d, "align") < 0)
        return 1;
    const char *args[] = {"--queue", "32", "--quiet", NULL};
    CHECK(daemon_start(&d, args) == 0, "daemon starts (%s)", d.bin);
    if (!d.pid) {
        daemon_dump_log(&d);
        daemon_cleanup(&d);
        return check_report("test_server_align");
    }
    char *c = enrol_data_file(&d, "openforge_skull_c.stl", "c");
    char *e = enrol_data_file(&d, "openforge_skull_e.stl", "e");
    char *dd = enrol_data_file(&d, "openforge_skull_d.stl", "d");
    char *low = enrol_data_file(&d, "odedstein_skull_low.obj", "low"), *f = NULL;
    char *desc_only = enrol_descriptor_only(&d, "openforge_skull_b.stl");
    if (c && e && dd && low && desc_only) {
        check_compare(&d, c, e, dd, desc_only);
        check_ply_download(&d, c);
        check_search(&d, c, e, desc_only);
        /* with f too, wkdd_svd's nearest for one of them is outside the spectrum's top 2 */
        f = enrol_data_file(&d, "openforge_skull_f.stl", "f");
        char *ids[] = {c, e, dd, low, f};
        check_shortlist(&d, ids, f ? 5 : 4);
        check_bad_values(&d, c);
    }
    CHECK(daemon_stop(&d) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&d);
    free(c);
    free(e);
    free(dd);
    free(low);
    free(f);
    free(desc_only);
    daemon_cleanup(&d);
    return check_report("test_server_align");
}
