/*
 * test_server_screen_pool.c — which records the daemon's wider search screens (store/screen.h
 * screen_pool, server/screen_search.c) when the collection holds more than SCREEN_MAX: the
 * default ranking's first SCREEN_MAX taken in turn with its partner's (wkdd_svd), so a
 * record the spectrum ranks below SCREEN_MAX is still screened when wkdd_svd ranks it high.
 *
 * On the real daemon (loopback port, a real SQLite file): openforge c enrolled with its
 * mesh, then SCREEN_MAX decoys enrolled from descriptors alone, each the query's own
 * descriptor (half of c) with its spectrum moved by a hair and its wkdd_svd made far, so
 * that every decoy ranks above c by the spectrum and below it by wkdd_svd (checked first,
 * on the descriptors, so the test cannot pass by a setup that tests nothing). Half of c
 * searched with verify=2 screens SCREEN_MAX records, c among them, and comes back with c
 * shortlisted, verified first, its row at its rank in the spectrum's order
 * (descriptor_rank SCREEN_MAX + 1). With min_similarity above c's similarity the partner
 * may not bring it in: c is neither screened nor a row.
 */
#include <math.h>
#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "enrol_file.h"
#include "perturb_partial.h"
#include "screen.h"
#include "server_harness.h"
#include "shortlist.h"
#include "swkdd.h"

/* A decoy's descriptor JSON: the query's, spectrum entry i % bins moved by 1e-6 (i + 1),
 * wkdd_cdf scaled by 1 - 1e-9 (i + 1) (a distinct record, as near as makes no difference:
 * the descriptor's hash reads the three stored vectors) and wkdd_svd one singular value
 * (e, then 1: a spread no skull has); the decoy parsed back in *out. */
static char *decoy_json(const swkdd_descriptor *query, int i, swkdd_descriptor **out)
{
    json_t *j = descriptor_to_json(query, "decoy.ply", "ply", 0);
    json_t *spectrum = json_object_get(j, "spectrum"), *svd = json_object_get(j, "wkdd_svd");
    json_t *cdf = json_object_get(j, "wkdd_cdf");
    size_t bins = json_array_size(spectrum), at = (size_t)i % bins;
    json_array_set_new(spectrum, at,
                       json_real(json_number_value(json_array_get(spectrum, at)) + 1e-6 * (i + 1)));
    for (size_t k = 0; k < json_array_size(cdf); k++)
        json_array_set_new(cdf, k, json_real(json_number_value(json_array_get(cdf, k)) *
                                             (1 - 1e-9 * (i + 1))));
    for (size_t k = 0; k < json_array_size(svd); k++)
        json_array_set_new(svd, k, json_real(k ? 1.0 : exp(1.0)));
    char *text = json_dumps(j, 0);
    *out = descriptor_from_json(j, NULL);
    json_decref(j);
    return text;
}

static double distance(const swkdd_descriptor *a, const swkdd_descriptor *b, swkdd_variant v)
{
    double d = NAN, s;
    return swkdd_compare(a, b, v, &d, &s, NULL) == 0 ? d : NAN;
}

/* Enrols SCREEN_MAX decoys; 1 when every one is enrolled and ranks as the test needs. */
static int enrol_decoys(daemon_t *d, const swkdd_descriptor *query, const swkdd_descriptor *c)
{
    double c_spectrum = distance(query, c, SWKDD_VARIANT_DEFAULT);
    double c_svd = distance(query, c, SHORTLIST_PARTNER);
    int enrolled = 0, placed = 0;
    for (int i = 0; i < SCREEN_MAX; i++) {
        swkdd_descriptor *decoy = NULL;
        char *text = decoy_json(query, i, &decoy);
        placed += decoy && distance(query, decoy, SWKDD_VARIANT_DEFAULT) < c_spectrum &&
                  distance(query, decoy, SHORTLIST_PARTNER) > c_svd;
        http_resp r;
        http_do(d, "POST", "/v1/skulls?label=decoy", "application/json", text,
                text ? strlen(text) : 0, &r);
        enrolled += r.status == 201;
        if (r.status != 201 && enrolled == i)
            printf("  decoy %d: %ld %.300s\n", i, r.status, r.body ? r.body : "");
        http_resp_free(&r);
        free(text);
        swkdd_descriptor_free(decoy);
    }
    CHECK(enrolled == SCREEN_MAX, "%d of %d decoys enrolled from descriptors", enrolled,
          SCREEN_MAX);
    CHECK(placed == SCREEN_MAX,
          "%d of %d decoys nearer than c by the spectrum (c: %.4f) and farther by wkdd_svd "
          "(c: %.4f)", placed, SCREEN_MAX, c_spectrum, c_svd);
    return enrolled == SCREEN_MAX && placed == SCREEN_MAX;
}

/* POST /v1/search?k=2&verify=2&rank_by=verified[&min_similarity=m] with the mesh as PLY. */
static json_t *search(daemon_t *d, const swkdd_mesh *m, double min_similarity)
{
    char *buf = NULL, url[200];
    size_t size = 0;
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &buf, &size, NULL) == 0,
          "half of c written as PLY");
    int n = snprintf(url, sizeof url, "/v1/search?k=2&verify=2&rank_by=verified");
    if (min_similarity > 0)
        snprintf(url + n, sizeof url - (size_t)n, "&min_similarity=%.6f", min_similarity);
    http_resp r;
    http_do(d, "POST", url, "application/octet-stream", buf, size, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && j, "search %s: %ld %.300s", url, r.status, r.body ? r.body : "");
    http_resp_free(&r);
    free(buf);
    return j;
}

static const json_t *row_of(const json_t *results, const char *id)
{
    size_t i;
    json_t *row;
    json_array_foreach(results, i, row)
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", id))
            return row;
    return NULL;
}

static int listed(const json_t *list, const char *id)
{
    size_t i;
    json_t *v;
    json_array_foreach(list, i, v)
        if (!strcmp(json_string_value(v) ?: "", id))
            return 1;
    return 0;
}

/* Half of c: screened from the partner's list, shortlisted, first once verified; then
 * with min_similarity above c's similarity, left out. */
static void check_pool(daemon_t *d, const swkdd_mesh *half, const char *c)
{
    json_t *j = search(d, half, 0);
    const json_t *results = json_object_get(j, "results"), *row = row_of(results, c);
    CHECK(json_integer_value(json_object_get(j, "screened")) == SCREEN_MAX,
          "half of c: %d screened (%lld)", SCREEN_MAX,
          (long long)json_integer_value(json_object_get(j, "screened")));
    CHECK(listed(json_object_get(j, "shortlist"), c),
          "half of c: c shortlisted though %d records rank above it by the spectrum",
          SCREEN_MAX);
    CHECK(!strcmp(json_string_value(json_object_get(json_array_get(results, 0), "id")) ?: "", c),
          "half of c: c first once verified");
    CHECK(row && json_integer_value(json_object_get(row, "descriptor_rank")) == SCREEN_MAX + 1,
          "half of c: c's row at its spectrum rank %d (descriptor_rank %lld)", SCREEN_MAX + 1,
          (long long)json_integer_value(json_object_get(row, "descriptor_rank")));
    double sim = json_number_value(json_object_get(row, "similarity"));
    json_decref(j);

    j = search(d, half, sim + (1.0 - sim) / 2);
    results = json_object_get(j, "results");
    CHECK(j && !listed(json_object_get(j, "shortlist"), c) && !row_of(results, c) &&
              json_integer_value(json_object_get(j, "screened")) == SCREEN_MAX,
          "min_similarity above c's (%.4f): c neither screened in nor a row, %d screened", sim,
          SCREEN_MAX);
    json_decref(j);
}

int main(void)
{
    daemon_t d;
    if (daemon_init(&d, "screen_pool") < 0)
        return 1;
    const char *args[] = {"--queue", "32", "--quiet", NULL};
    CHECK(daemon_start(&d, args) == 0, "daemon starts (%s)", d.bin);
    if (!d.pid) {
        daemon_dump_log(&d);
        daemon_cleanup(&d);
        return check_report("test_server_screen_pool");
    }
    char path[600];
    snprintf(path, sizeof path, "%s/openforge_skull_c.stl", check_data_dir());
    size_t size = 0;
    char *bytes = read_file(path, &size);
    swkdd_mesh *whole = bytes ? swkdd_mesh_read(bytes, size, SWKDD_FORMAT_STL, NULL, NULL) : NULL;
    swkdd_mesh *half = whole ? perturb_half_fragment(whole, 1) : NULL;
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *dq = half ? swkdd_describe(half, &p, NULL) : NULL;
    swkdd_descriptor *dc = whole ? swkdd_describe(whole, &p, NULL) : NULL;
    CHECK(dq && dc, "half of c and c described");
    char *c = dq && dc ? enrol_data_file(&d, "openforge_skull_c.stl", "c") : NULL;
    if (c && enrol_decoys(&d, dq, dc))
        check_pool(&d, half, c);
    CHECK(daemon_stop(&d) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&d);
    free(c);
    swkdd_descriptor_free(dq);
    swkdd_descriptor_free(dc);
    swkdd_mesh_free(half);
    swkdd_mesh_free(whole);
    free(bytes);
    daemon_cleanup(&d);
    return check_report("test_server_screen_pool");
}
