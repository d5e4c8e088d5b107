/*
 * test_server_api.c — every route of the real daemon over real HTTP, success and error
 * cases, and hostile requests; the daemon must keep serving throughout.
 *
 * Meshes are small jittered icospheres (tests/support/meshgen.h), so descriptors take
 * milliseconds; the sample skulls are exercised by test_server_search.
 */
#include <math.h>

#include "check.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "server_harness.h"
#include "sha256.h"

static daemon_t D;

/* A distinct small mesh for each seed, as OBJ text (malloc'ed). */
static char *sphere_stl(uint64_t seed, size_t *size)
{
    swkdd_mesh *m = meshgen_icosphere(2);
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

/* Checks status and (if given) the error code, and frees the response. */
#define EXPECT(resp, want_status, want_code, what)                                          \
    do {                                                                                    \
        CHECK((resp).status == (want_status) &&                                             \
                  (!(want_code) || !strcmp(code_of(&(resp)), (want_code) ? (want_code) : "")), \
              "%s: status %ld (want %d), body %.300s", what, (resp).status, want_status,    \
              (resp).body ? (resp).body : "");                                              \
        http_resp_free(&(resp));                                                            \
    } while (0)

static char *id_from(const http_resp *r)
{
    json_t *j = resp_json(r);
    const char *id = json_string_value(json_object_get(j, "id"));
    char *out = id ? strdup(id) : NULL;
    json_decref(j);
    return out;
}

static void test_meta_routes(void)
{
    http_resp r;
    CHECK(http_do(&D, "GET", "/healthz", NULL, NULL, 0, &r) == 200, "healthz");
    http_resp_free(&r);
    http_do(&D, "GET", "/readyz", NULL, NULL, 0, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && !strcmp(json_string_value(json_object_get(j, "status")), "ready"), "readyz");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/openapi.json", NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && json_is_string(json_object_get(j, "openapi")) &&
              json_is_object(json_object_get(json_object_get(j, "paths"), "/v1/search")),
          "openapi document served and describes /v1/search");
    json_decref(j);
    http_resp_free(&r);
}

/* The library's own similarity, by variant v, of the meshes enrol_raw sends for two seeds
 * (default parameters, as the daemon's database has them); NAN when one fails. */
static double library_similarity(uint64_t seed_a, uint64_t seed_b, swkdd_variant v)
{
    swkdd_descriptor *d[2] = {NULL, NULL};
    swkdd_params p;
    swkdd_params_init(&p);
    for (int i = 0; i < 2; i++) {
        size_t n;
        char *obj = meshgen_sphere_obj(2, i ? seed_b : seed_a, &n);
        d[i] = swkdd_describe_bytes(obj, n, SWKDD_FORMAT_UNKNOWN, NULL, &p, NULL);
        free(obj);
    }
    double s = NAN, dist;
    if (d[0] && d[1] && swkdd_compare(d[0], d[1], v, &dist, &s, NULL) < 0)
        s = NAN;
    swkdd_descriptor_free(d[0]);
    swkdd_descriptor_free(d[1]);
    return s;
}

static char *enrol_raw(uint64_t seed, const char *query, long want)
{
    size_t n;
    char *obj = meshgen_sphere_obj(2, seed, &n), path[300];
    snprintf(path, sizeof path, "/v1/skulls%s", query);
    http_resp r;
    http_do(&D, "POST", path, "application/octet-stream", obj, n, &r);
    CHECK(r.status == want, "enrol raw seed %llu: %ld %.300s", (unsigned long long)seed, r.status,
          r.body ? r.body : "");
    char *id = r.status == 201 ? id_from(&r) : NULL;
    if (r.status == 201)
        CHECK(!strncmp(r.location, "/v1/skulls/sk_", 14), "Location header %s", r.location);
    http_resp_free(&r);
    free(obj);
    return id;
}

static void test_enrol_and_read(char **ids)
{
    http_resp r;
    size_t n;
    ids[0] = enrol_raw(1, "?label=alpha&sex=F&age=31&tags=museum,adult&case_number=C-1&name=a.obj", 201);
    ids[1] = enrol_raw(2, "?label=beta&sex=male&format=obj", 201);
    /* multipart with a metadata part, binary STL */
    char *stl = sphere_stl(3, &n);
    const char *meta = "{\"label\":\"gamma\",\"population\":\"P1\",\"tags\":[\"museum\"]}";
    form_part parts[] = {{"mesh", "gamma.stl", "model/stl", stl, n},
                         {"metadata", NULL, "application/json", meta, strlen(meta)}};
    http_form(&D, "/v1/skulls", parts, 2, &r);
    CHECK(r.status == 201, "multipart enrol: %ld %.300s", r.status, r.body ? r.body : "");
    ids[2] = id_from(&r);
    json_t *j = resp_json(&r);
    CHECK(!strcmp(json_string_value(json_object_get(j, "label")) ?: "", "gamma") &&
              json_integer_value(json_object_get(json_object_get(json_object_get(j, "mesh"), "stats"), "vertices")) > 100 &&
              json_is_object(json_object_get(j, "timings_ms")),
          "record has label, mesh stats and timings");
    json_decref(j);
    http_resp_free(&r);

    /* duplicate bytes -> 409 with the existing id, raw and multipart alike */
    size_t on;
    char *obj = meshgen_sphere_obj(2, 1, &on);
    http_do(&D, "POST", "/v1/skulls?label=again", "model/obj", obj, on, &r);
    j = resp_json(&r);
    CHECK(r.status == 409 && ids[0] &&
              !strcmp(json_string_value(json_object_get(json_object_get(json_object_get(j, "error"), "detail"), "id")) ?: "", ids[0]),
          "duplicate raw -> 409 with the existing id: %.200s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    form_part dup[] = {{"mesh", "again.stl", NULL, stl, n}};
    http_form(&D, "/v1/skulls", dup, 1, &r);
    EXPECT(r, 409, "duplicate", "duplicate multipart");
    free(obj);

    /* get: the record with its descriptor, which parses as describe --json */
    char path[200];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    j = resp_json(&r);
    swkdd_error e = {0};
    swkdd_descriptor *d = descriptor_from_json(json_object_get(j, "descriptor"), &e);
    CHECK(r.status == 200 && d, "get with descriptor: %s", e.text);
    CHECK(!strcmp(json_string_value(json_object_get(j, "sex")) ?: "", "female") &&
              json_real_value(json_object_get(j, "age")) == 31 &&
              json_array_size(json_object_get(j, "tags")) == 2,
          "metadata from query parameters stored");
    CHECK(!strcmp(json_string_value(json_object_get(j, "descriptor_origin")) ?: "", "computed"),
          "an uploaded mesh's descriptor is computed here");
    swkdd_descriptor_free(d);
    json_decref(j);
    http_resp_free(&r);

    /* the original bytes come back exactly */
    snprintf(path, sizeof path, "/v1/skulls/%s/mesh", ids[2]);
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    char sha[65];
    sha256_hex(stl, n, sha);
    CHECK(r.status == 200 && r.len == n && !memcmp(r.body, stl, n) && !strcmp(r.sha, sha),
          "mesh download byte-identical (%zu of %zu bytes)", r.len, n);
    http_resp_free(&r);
    free(stl);

    /* list: filters and paging */
    http_do(&D, "GET", "/v1/skulls?tag=museum", NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "total")) == 2, "tag filter: %.200s", r.body);
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/skulls?limit=2", NULL, NULL, 0, &r);
    j = resp_json(&r);
    const char *cursor = json_string_value(json_object_get(j, "next_cursor"));
    CHECK(r.status == 200 && json_array_size(json_object_get(j, "skulls")) == 2 && cursor, "page 1");
    snprintf(path, sizeof path, "/v1/skulls?limit=2&cursor=%s", cursor ? cursor : "0");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && json_array_size(json_object_get(j, "skulls")) == 1 &&
              json_is_null(json_object_get(j, "next_cursor")), "page 2");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/skulls?label_prefix=be&sex=male", NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(json_integer_value(json_object_get(j, "total")) == 1, "label prefix + sex");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/skulls?limit=0", NULL, NULL, 0, &r);
    EXPECT(r, 400, "bad_request", "limit 0");
    http_do(&D, "GET", "/v1/skulls?colour=red", NULL, NULL, 0, &r);
    EXPECT(r, 400, "bad_request", "unknown list parameter");
    http_do(&D, "GET", "/v1/skulls/sk_nonexistent", NULL, NULL, 0, &r);
    EXPECT(r, 404, "not_found", "unknown id");
    http_do(&D, "GET", "/v1/skulls/sk_nonexistent/mesh", NULL, NULL, 0, &r);
    EXPECT(r, 404, "not_found", "unknown id mesh");
    http_do(&D, "GET", "/v1/skulls/..%2f..%2fetc/mesh", NULL, NULL, 0, &r);
    EXPECT(r, 404, NULL, "path trick in an id");
}

static void test_descriptor_enrol(void)
{
    size_t n;
    char *obj = meshgen_sphere_obj(2, 40, &n);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_error e = {0};
    swkdd_descriptor *d = swkdd_describe_bytes(obj, n, SWKDD_FORMAT_OBJ, NULL, &p, &e);
    CHECK(d != NULL, "describe: %s", e.text);
    if (!d) {
        free(obj);
        return;
    }
    json_t *j = descriptor_to_json(d, "field.obj", "obj", 0);
    json_object_set_new(j, "metadata", json_pack("{s:s}", "label", "from the field"));
    char *text = json_dumps(j, JSON_COMPACT);
    http_resp r;
    http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    json_t *rec = resp_json(&r);
    CHECK(r.status == 201 && json_is_false(json_object_get(json_object_get(rec, "mesh"), "has_original")) &&
              !strcmp(json_string_value(json_object_get(rec, "source")) ?: "", "descriptor"),
          "descriptor enrol: %ld %.300s", r.status, r.body ? r.body : "");
    char path[200];
    snprintf(path, sizeof path, "/v1/skulls/%s", json_string_value(json_object_get(rec, "id")) ?: "x");
    http_resp got;
    http_do(&D, "GET", path, NULL, NULL, 0, &got);
    json_t *shown = resp_json(&got);
    CHECK(got.status == 200 && !strcmp(json_string_value(json_object_get(shown, "descriptor_origin")) ?: "",
                                       "imported_unchecked"),
          "a descriptor-only record shows its descriptor as imported unchecked: %.300s", got.body);
    json_decref(shown);
    http_resp_free(&got);
    snprintf(path, sizeof path, "/v1/skulls/%s/mesh", json_string_value(json_object_get(rec, "id")) ?: "x");
    json_decref(rec);
    http_resp_free(&r);
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    EXPECT(r, 404, "no_original", "no original for a descriptor-only record");
    http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    EXPECT(r, 409, "duplicate", "same descriptor twice");
    free(text);
    /* a different version, wrong parameters, unknown fields, broken JSON */
    json_object_set_new(json_object_get(j, "params"), "version", json_integer(99));
    text = json_dumps(j, JSON_COMPACT);
    http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    EXPECT(r, 422, "descriptor_mismatch", "descriptor format version 99");
    free(text);
    json_object_set_new(json_object_get(j, "params"), "version", json_integer(SWKDD_FORMAT_VERSION));
    json_object_set_new(json_object_get(j, "params"), "samples", json_integer(500));
    text = json_dumps(j, JSON_COMPACT);
    http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    EXPECT(r, 422, "descriptor_mismatch", "descriptor with other parameters");
    free(text);
    json_object_set_new(j, "colour", json_string("red"));
    text = json_dumps(j, JSON_COMPACT);
    http_do(&D, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    EXPECT(r, 400, "bad_request", "unknown field in a descriptor");
    free(text);
    const char *broken = "{\"params\": {\"k\": 100,";
    http_do(&D, "POST", "/v1/skulls", "application/json", broken, strlen(broken), &r);
    EXPECT(r, 400, "bad_request", "broken JSON");
    http_do(&D, "POST", "/v1/skulls", "application/json", "[1,2]", 5, &r);
    EXPECT(r, 400, "bad_request", "JSON that is not an object");
    json_decref(j);
    swkdd_descriptor_free(d);
    free(obj);
}

static void test_search_and_compare(char **ids)
{
    http_resp r;
    size_t n;
    char *obj = meshgen_sphere_obj(2, 2, &n), body[512];
    /* the mesh of ids[1], as a raw body: itself at rank 1, similarity 1 */
    http_do(&D, "POST", "/v1/search?k=2", "application/octet-stream", obj, n, &r);
    json_t *j = resp_json(&r);
    json_t *first = json_array_get(json_object_get(j, "results"), 0);
    CHECK(r.status == 200 && ids[1] && !strcmp(json_string_value(json_object_get(first, "id")) ?: "", ids[1]) &&
              fabs(json_number_value(json_object_get(first, "similarity")) - 1.0) < 1e-12 &&
              json_integer_value(json_object_get(first, "rank")) == 1 &&
              json_array_size(json_object_get(j, "results")) == 2 &&
              json_is_object(json_object_get(json_object_get(j, "query"), "mesh")) &&
              json_is_number(json_object_get(j, "took_ms")),
          "search by raw mesh: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    form_part parts[] = {{"mesh", "q.obj", NULL, obj, n}};
    http_form(&D, "/v1/search?variant=wkdd_cdf&k=1", parts, 1, &r);
    j = resp_json(&r);
    first = json_array_get(json_object_get(j, "results"), 0);
    CHECK(r.status == 200 && !strcmp(json_string_value(json_object_get(first, "id")) ?: "", ids[1] ?: "-") &&
              !strcmp(json_string_value(json_object_get(j, "variant")) ?: "", "wkdd_cdf"),
          "search by multipart mesh, variant wkdd_cdf");
    json_decref(j);
    http_resp_free(&r);
    /* by id: the record itself is excluded; filters as JSON fields */
    snprintf(body, sizeof body, "{\"id\":\"%s\",\"k\":5,\"tag\":\"museum\"}", ids[1] ? ids[1] : "");
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    size_t hits = json_array_size(json_object_get(j, "results"));
    int self = 0;
    for (size_t i = 0; i < hits; i++)
        self |= !strcmp(json_string_value(json_object_get(json_array_get(json_object_get(j, "results"), i), "id")) ?: "", ids[1] ?: "");
    CHECK(r.status == 200 && hits == 2 && !self, "search by id with tag filter: %zu hits %.300s", hits, r.body);
    json_decref(j);
    http_resp_free(&r);
    snprintf(body, sizeof body, "{\"id\":\"%s\",\"min_similarity\":0.999999}", ids[1] ? ids[1] : "");
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    CHECK(r.status == 200 && json_array_size(json_object_get(j, "results")) == 0, "min_similarity cuts");
    json_decref(j);
    http_resp_free(&r);
    /* errors */
    http_do(&D, "POST", "/v1/search", "application/json", "{\"id\":\"sk_none\"}", 16, &r);
    EXPECT(r, 404, "not_found", "search by unknown id");
    snprintf(body, sizeof body, "{\"id\":\"%s\",\"colour\":1}", ids[0] ? ids[0] : "");
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    EXPECT(r, 400, "bad_request", "search: unknown JSON field");
    snprintf(body, sizeof body, "{\"id\":\"%s\",\"k\":0}", ids[0] ? ids[0] : "");
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    EXPECT(r, 400, "bad_request", "k = 0");
    http_do(&D, "POST", "/v1/search?k=100000000", "application/octet-stream", obj, n, &r);
    EXPECT(r, 400, "bad_request", "absurd k");
    http_do(&D, "POST", "/v1/search?variant=nope", "application/octet-stream", obj, n, &r);
    EXPECT(r, 400, "bad_request", "unknown variant");
    http_do(&D, "POST", "/v1/search?sort=asc", "application/octet-stream", obj, n, &r);
    EXPECT(r, 400, "bad_request", "unknown query parameter");
    http_do(&D, "POST", "/v1/search", "application/json", "{}", 2, &r);
    EXPECT(r, 400, "bad_request", "neither id nor descriptor");

    /* compare: ids, mesh and id */
    snprintf(body, sizeof body, "{\"a\":\"%s\",\"b\":\"%s\"}", ids[0] ?: "", ids[1] ?: "");
    http_do(&D, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    json_t *v = json_object_get(j, "variants");
    CHECK(r.status == 200 && json_object_size(v) == SWKDD_VARIANT_COUNT, "compare two ids: %.300s",
          r.body ? r.body : "");
    for (int i = 0; i < SWKDD_VARIANT_COUNT; i++) { /* the records of seeds 1 and 2 */
        const char *name = swkdd_variant_name((swkdd_variant)i);
        json_t *sv = json_object_get(json_object_get(v, name), "similarity");
        double want = library_similarity(1, 2, (swkdd_variant)i);
        CHECK(json_is_number(sv) && fabs(json_number_value(sv) - want) < 1e-9 && want < 1,
              "compare two ids, %s: %.12g, the library gives %.12g", name,
              json_number_value(sv), want);
    }
    json_decref(j);
    http_resp_free(&r);
    form_part cmp[] = {{"a", "a.obj", NULL, obj, n}, {"b", NULL, NULL, ids[1] ?: "", strlen(ids[1] ?: "")}};
    http_form(&D, "/v1/compare", cmp, 2, &r);
    j = resp_json(&r);
    double s2 = json_number_value(json_object_get(json_object_get(json_object_get(j, "variants"), "swkdd"), "similarity"));
    CHECK(r.status == 200 && fabs(s2 - 1.0) < 1e-12, "compare a mesh with its own record: %g", s2);
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/compare", "application/json", "{\"a\":\"sk_x\",\"b\":\"sk_y\"}", 23, &r);
    EXPECT(r, 404, "not_found", "compare unknown ids");
    http_form(&D, "/v1/compare", cmp, 1, &r);
    EXPECT(r, 400, "bad_request", "compare with one part");
    free(obj);
}

static void test_patch_delete(char **ids)
{
    http_resp r;
    char path[200];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[1] ? ids[1] : "x");
    const char *patch = "{\"label\":\"beta-2\",\"age\":null,\"tags\":[\"re-examined\"]}";
    http_do(&D, "PATCH", path, "application/json", patch, strlen(patch), &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && !strcmp(json_string_value(json_object_get(j, "label")) ?: "", "beta-2") &&
              !strcmp(json_string_value(json_object_get(j, "sex")) ?: "", "male"),
          "patch changes given fields only: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "GET", "/v1/skulls?tag=re-examined", NULL, NULL, 0, &r);
    j = resp_json(&r);
    CHECK(json_integer_value(json_object_get(j, "total")) == 1, "patched tags are searchable");
    json_decref(j);
    http_resp_free(&r);
    http_do(&D, "PATCH", path, "application/json", "{\"mesh\":\"x\"}", 12, &r);
    EXPECT(r, 400, "bad_request", "patch of a non-metadata field");
    http_do(&D, "PATCH", path, "text/plain", "label=x", 7, &r);
    EXPECT(r, 415, "unsupported_media_type", "patch with a wrong content type");
    http_do(&D, "PATCH", path, "application/json", "{\"sex\":\"yes\"}", 13, &r);
    EXPECT(r, 400, "bad_request", "patch with a bad sex");
    http_do(&D, "PATCH", "/v1/skulls/sk_none", "application/json", "{}", 2, &r);
    EXPECT(r, 404, "not_found", "patch unknown id");
    http_do(&D, "DELETE", path, NULL, NULL, 0, &r);
    CHECK(r.status == 204, "delete: %ld", r.status);
    http_resp_free(&r);
    http_do(&D, "DELETE", path, NULL, NULL, 0, &r);
    EXPECT(r, 404, "not_found", "delete twice");
    http_do(&D, "GET", path, NULL, NULL, 0, &r);
    EXPECT(r, 404, "not_found", "get after delete");
    char body[200];
    snprintf(body, sizeof body, "{\"id\":\"%s\"}", ids[0] ? ids[0] : "");
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    int gone = r.status == 200;
    for (size_t i = 0; i < json_array_size(json_object_get(j, "results")); i++)
        gone &= strcmp(json_string_value(json_object_get(json_array_get(json_object_get(j, "results"), i), "id")) ?: "", ids[1] ?: "") != 0;
    CHECK(gone, "a deleted record is no longer a search result");
    json_decref(j);
    http_resp_free(&r);
}

static void test_hostile(void)
{
    http_resp r;
    http_do(&D, "GET", "/v2/nothing", NULL, NULL, 0, &r);
    EXPECT(r, 404, "not_found", "unknown route");
    http_do(&D, "PUT", "/v1/skulls", "application/octet-stream", "x", 1, &r);
    CHECK(r.status == 405 && strstr(r.allow, "POST") && strstr(r.allow, "GET"), "405 with Allow: %s", r.allow);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/skulls", "text/html", "<html>", 6, &r);
    EXPECT(r, 415, "unsupported_media_type", "wrong content type");
    const char junk[] = "\x89PNG\r\n\x1a\n not a mesh at all, just bytes \x01\x02\x03";
    http_do(&D, "POST", "/v1/skulls", "application/octet-stream", junk, sizeof junk, &r);
    CHECK(r.status == 415 || r.status == 422, "junk bytes: %ld %.200s", r.status, r.body ? r.body : "");
    http_resp_free(&r);
    const char *bad_obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    http_do(&D, "POST", "/v1/skulls?format=obj", "model/obj", bad_obj, strlen(bad_obj), &r);
    CHECK(r.status == 422 && strlen(code_of(&r)) > 0, "malformed OBJ -> 422: %.300s", r.body ? r.body : "");
    http_resp_free(&r);
    size_t n;
    char *stl = sphere_stl(77, &n);
    http_do(&D, "POST", "/v1/skulls", "application/octet-stream", stl, n / 2, &r);
    CHECK(r.status == 422 || r.status == 415, "truncated binary STL: %ld %.200s", r.status, r.body ? r.body : "");
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/skulls?format=xyz", "application/octet-stream", stl, n, &r);
    EXPECT(r, 400, "bad_request", "unknown format name");
    http_do(&D, "POST", "/v1/skulls?favourite=1", "application/octet-stream", stl, n, &r);
    EXPECT(r, 400, "bad_request", "unknown query parameter on enrol");
    http_do(&D, "POST", "/v1/skulls?sex=robot", "application/octet-stream", stl, n, &r);
    EXPECT(r, 400, "bad_request", "bad metadata value");
    /* a multipart body cut short, a form without its mesh part, an unknown part */
    const char *cut = "--XyZ\r\nContent-Disposition: form-data; name=\"mesh\"; filename=\"a.stl\"\r\n\r\nsolid";
    http_do(&D, "POST", "/v1/skulls", "multipart/form-data; boundary=XyZ", cut, strlen(cut), &r);
    EXPECT(r, 400, "bad_request", "truncated multipart");
    form_part only_meta[] = {{"metadata", NULL, NULL, "{}", 2}};
    http_form(&D, "/v1/skulls", only_meta, 1, &r);
    EXPECT(r, 400, "bad_request", "form without a mesh part");
    form_part extra[] = {{"mesh", "m.stl", NULL, stl, n}, {"evil", NULL, NULL, "1", 1}};
    http_form(&D, "/v1/skulls", extra, 2, &r);
    EXPECT(r, 400, "bad_request", "form with an unknown part");
    form_part badmeta[] = {{"mesh", "m.stl", NULL, stl, n}, {"metadata", NULL, NULL, "{\"label\":", 9}};
    http_form(&D, "/v1/skulls", badmeta, 2, &r);
    EXPECT(r, 400, "bad_request", "form with broken metadata JSON");
    /* oversized: the limit is 1 MB in this daemon */
    size_t big = (size_t)3 << 20;
    char *blob = calloc(1, big);
    http_do(&D, "POST", "/v1/skulls", "application/octet-stream", blob, big, &r);
    EXPECT(r, 413, "too_large", "oversized body");
    free(blob);
    free(stl);
    /* SQL metacharacters are data, never SQL */
    http_do(&D, "GET", "/v1/skulls?label_prefix=%27%3B%20DROP%20TABLE%20skulls%3B--", NULL, NULL, 0, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && json_integer_value(json_object_get(j, "total")) == 0, "SQL metacharacters");
    json_decref(j);
    http_resp_free(&r);
    CHECK(http_get_status(&D, "/healthz") == 200, "still serving after the hostile requests");
}

/* An empty file is one error wherever a file is taken: the same status, code and message
 * for a raw body and a form's file part, in enrolment, search, preview, compare and jobs. */
static void expect_empty(http_resp *r, const char *what)
{
    json_t *j = resp_json(r);
    const char *msg = json_string_value(json_object_get(json_object_get(j, "error"), "message"));
    CHECK(r->status == 400 && !strcmp(code_of(r), "bad_request") && msg &&
              !strcmp(msg, "the uploaded file is empty (0 bytes)"),
          "%s: status %ld, body %.300s", what, r->status, r->body ? r->body : "");
    json_decref(j);
    http_resp_free(r);
}

static void test_empty_file(const char *id)
{
    http_resp r;
    static const char *const raw[] = {"/v1/skulls", "/v1/search", "/v1/preview"};
    for (int i = 0; i < 3; i++) {
        http_do(&D, "POST", raw[i], "application/octet-stream", "", 0, &r);
        expect_empty(&r, raw[i]);
        form_part mesh[] = {{"mesh", "empty.stl", NULL, "", 0}};
        http_form(&D, raw[i], mesh, 1, &r);
        expect_empty(&r, raw[i]);
    }
    form_part pair[] = {{"a", "empty.obj", NULL, "", 0}, {"b", NULL, NULL, id, strlen(id)}};
    http_form(&D, "/v1/compare", pair, 2, &r);
    expect_empty(&r, "compare, an empty file as a");
    http_do(&D, "POST", "/v1/jobs", "application/gzip", "", 0, &r);
    expect_empty(&r, "jobs, raw");
    form_part archive[] = {{"archive", "empty.tar.gz", NULL, "", 0}};
    http_form(&D, "/v1/jobs", archive, 1, &r);
    expect_empty(&r, "jobs, form");
}

/* A one-worker, one-slot daemon refuses the third concurrent upload with 503. */
static void test_queue_full(void)
{
    daemon_t q;
    if (daemon_init(&q, "queue") < 0)
        return;
    const char *args[] = {"--workers", "1", "--queue", "1", "--quiet", NULL};
    CHECK(daemon_start(&q, args) == 0, "start the one-worker daemon");
    if (!q.pid) {
        daemon_dump_log(&q);
        daemon_cleanup(&q);
        return;
    }
    enum { N = 6 };
    char *bodies[N];
    size_t sizes[N];
    http_req_spec req[N];
    http_resp resp[N];
    for (int i = 0; i < N; i++) { /* 2562-vertex spheres: ~1 s each */
        swkdd_mesh *m = meshgen_icosphere(4);
        meshgen_jitter(m, 0.01, 100 + (uint64_t)i);
        swkdd_mesh_write(m, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &bodies[i], &sizes[i], NULL);
        swkdd_mesh_free(m);
        req[i] = (http_req_spec){"POST", "/v1/skulls", "model/obj", bodies[i], sizes[i]};
    }
    http_many(&q, req, resp, N);
    int created = 0, busy = 0, retry = 1;
    for (int i = 0; i < N; i++) {
        if (resp[i].status == 201)
            created++;
        if (resp[i].status == 503) {
            busy++;
            retry &= atoi(resp[i].retry_after) >= 1 && !strcmp(code_of(&resp[i]), "busy");
        }
        http_resp_free(&resp[i]);
        free(bodies[i]);
    }
    CHECK(created >= 1 && busy >= 1 && created + busy == N && retry,
          "queue full: %d created, %d refused with 503 + Retry-After", created, busy);
    CHECK(http_get_status(&q, "/healthz") == 200, "serving after back-pressure");
    CHECK(daemon_stop(&q) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&q);
    daemon_cleanup(&q);
}

int main(void)
{
    if (daemon_init(&D, "api") < 0)
        return 1;
    const char *args[] = {"--max-upload-mb", "1", "--workers", "2", NULL};
    CHECK(daemon_start(&D, args) == 0, "daemon starts (%s)", D.bin);
    if (D.pid) {
        char *ids[3] = {0};
        test_meta_routes();
        test_enrol_and_read(ids);
        test_descriptor_enrol();
        test_search_and_compare(ids);
        test_empty_file(ids[0] ? ids[0] : "sk_none");
        test_patch_delete(ids);
        test_hostile();
        http_resp r;
        http_do(&D, "GET", "/metrics", NULL, NULL, 0, &r);
        CHECK(r.status == 200 && r.body && strstr(r.body, "swkdd_http_requests_total{route=\"skulls_create\",status=\"201\"}") &&
                  strstr(r.body, "swkdd_descriptor_compute_seconds_bucket") && strstr(r.body, "swkdd_enrolled_skulls 3") &&
                  strstr(r.body, "swkdd_compute_queue_depth"),
              "metrics: counters, compute histogram, gauges");
        http_resp_free(&r);
        CHECK(daemon_stop(&D) == 0, "SIGTERM: clean exit");
        for (int i = 0; i < 3; i++)
            free(ids[i]);
    }
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    test_queue_full();
    return check_report("test_server_api");
}
