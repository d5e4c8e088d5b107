/*
 * test_server_screen.c — the wider search of open-border queries on the real daemon
 * (loopback port, a real SQLite file; server/screen_search.c, store/screen.c): half of
 * an enrolled skull in another pose, searched with verify=2, is screened against every
 * enrolled record (`screened` = their count), its shortlist is the screen's best two, each
 * a row of the answer, and its own skull (c, or e, the same skull) comes first once
 * verified; the whole skull,
 * without an open border, gets the two rankings' shortlist (`screened` 0, no screen_ms).
 * The same half enrolled as a record and searched by its id with verify=2 gets the wider
 * search too, its stored original the query: every other record screened, never itself,
 * c or e first; a whole skull's id is not screened; an open-border record enrolled from
 * its descriptor alone has no mesh to screen with (422 no_mesh).
 */
#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "enrol_file.h"
#include "perturb_partial.h"
#include "server_harness.h"
#include "swkdd.h"

/* Whether list holds the string s, or an object whose "code" is s (a warning). */
static int has_string(const json_t *list, const char *s)
{
    size_t i;
    json_t *v;
    json_array_foreach(list, i, v)
        if (!strcmp(json_string_value(json_is_object(v) ? json_object_get(v, "code") : v) ?: "", s))
            return 1;
    return 0;
}

static int row_of(const json_t *results, const char *id)
{
    size_t i;
    json_t *row;
    json_array_foreach(results, i, row)
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", id))
            return (int)i;
    return -1;
}

/* POST /v1/search?k=2&verify=2&rank_by=verified with the mesh as binary PLY. */
static json_t *search(daemon_t *d, const swkdd_mesh *m, const char *what)
{
    char *buf = NULL;
    size_t size = 0;
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &buf, &size, NULL) == 0,
          "%s: written as PLY", what);
    http_resp r;
    http_do(d, "POST", "/v1/search?k=2&verify=2&rank_by=verified", "application/octet-stream",
            buf, size, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 && j, "%s: search %ld %.300s", what, r.status, r.body ? r.body : "");
    http_resp_free(&r);
    free(buf);
    return j;
}

/* The checks every screened answer passes: `screened` records screened (with screen_ms),
 * the screen's best 2 shortlisted, verified and rows of the answer, and the query's skull
 * (c or e) first once verified. `what` names the search in the messages. */
static void check_screened(const json_t *j, const char *what, int screened, const char *c,
                           const char *e)
{
    const json_t *list = json_object_get(j, "shortlist"), *results = json_object_get(j, "results");
    CHECK(json_integer_value(json_object_get(j, "screened")) == screened &&
              json_is_number(json_object_get(j, "screen_ms")),
          "%s: %d records screened (screened %lld)", what, screened,
          (long long)json_integer_value(json_object_get(j, "screened")));
    CHECK(json_array_size(list) == 2 && json_integer_value(json_object_get(j, "verified")) == 2,
          "%s: the screen's best 2 shortlisted and verified", what);
    for (size_t i = 0; i < json_array_size(list); i++)
        CHECK(row_of(results, json_string_value(json_array_get(list, i))) >= 0,
              "%s: shortlisted %zu is a row of the answer", what, i);
    const char *first = json_string_value(json_object_get(json_array_get(results, 0), "id")) ?: "";
    CHECK(!strcmp(first, c) || !strcmp(first, e), "%s: its skull (c or e) first, verified", what);
    printf("  %s: %lld screened in %.0f ms\n", what,
           (long long)json_integer_value(json_object_get(j, "screened")),
           json_number_value(json_object_get(j, "screen_ms")));
}

static void check_open(daemon_t *d, const swkdd_mesh *whole, const char *c, const char *e,
                       int enrolled)
{
    swkdd_mesh *half = perturb_half_fragment(whole, 1);
    json_t *j = half ? search(d, half, "half of c") : NULL;
    CHECK(has_string(json_object_get(json_object_get(j, "query"), "warnings"), "open_border"),
          "half of c is flagged open_border");
    check_screened(j, "half of c (every enrolled record)", enrolled, c, e);
    json_decref(j);
    swkdd_mesh_free(half);
}

static void check_closed(daemon_t *d, const swkdd_mesh *whole)
{
    json_t *j = search(d, whole, "whole c");
    CHECK(j && !has_string(json_object_get(json_object_get(j, "query"), "warnings"), "open_border"),
          "the whole skull has no open border");
    CHECK(json_integer_value(json_object_get(j, "screened")) == 0 &&
              json_object_get(j, "screened") && !json_object_get(j, "screen_ms"),
          "the whole skull: nothing screened, the two rankings' shortlist");
    CHECK(json_array_size(json_object_get(j, "shortlist")) == 2 &&
              json_integer_value(json_object_get(j, "verified")) == 2,
          "the whole skull: 2 shortlisted and verified");
    json_decref(j);
}

/* POST /v1/search with {"id", "k": 2, "verify": 2}; the answer (status in *status). */
static json_t *search_id(daemon_t *d, const char *id, long *status)
{
    char body[200];
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 2, \"verify\": 2}", id);
    http_resp r;
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r);
    *status = r.status;
    http_resp_free(&r);
    return j;
}

/* POST /v1/skulls of body (a PLY mesh, or a descriptor's JSON); the id, or NULL. */
static char *enrol(daemon_t *d, const char *type, const char *body, size_t size, const char *what)
{
    http_resp r;
    http_do(d, "POST", "/v1/skulls?label=half_c", type, body, size, &r);
    json_t *j = resp_json(&r);
    const char *id = json_string_value(json_object_get(j, "id"));
    char *out = id ? strdup(id) : NULL;
    CHECK(r.status == 201 && out && has_string(json_object_get(j, "warnings"), "open_border"),
          "%s enrolled, flagged open_border: %ld %.300s", what, r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    return out;
}

/* The warnings an enrolled fragment's id carries where no mesh is aligned: a search
 * without verify and a compare name its stored open_border, as its upload did (the index
 * alone knows only the vertex count). */
static void check_stored_warnings(daemon_t *d, const char *id, const char *c)
{
    char body[200];
    http_resp r;
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"k\": 2}", id ? id : "");
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r);
    CHECK(id && r.status == 200 &&
              has_string(json_object_get(json_object_get(j, "query"), "warnings"), "open_border") &&
              !json_object_get(j, "screened"),
          "by id without verify: the query flagged open_border, nothing screened: %ld %.300s",
          r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\"}", id ? id : "", c);
    http_do(d, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    CHECK(r.status == 200 &&
              has_string(json_object_get(json_object_get(j, "a"), "warnings"), "open_border") &&
              !has_string(json_object_get(json_object_get(j, "b"), "warnings"), "open_border"),
          "compare by id: side a (the half) flagged open_border, side b (c) not: %ld %.300s",
          r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
}

/* The half of c enrolled as a record, searched by its id. */
static void check_open_by_id(daemon_t *d, const swkdd_mesh *whole, const char *c, const char *e,
                             int others)
{
    swkdd_mesh *half = perturb_half_fragment(whole, 1);
    char *buf = NULL;
    size_t size = 0;
    CHECK(half && swkdd_mesh_write(half, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &buf, &size,
                                   NULL) == 0, "half of c: written as PLY");
    char *id = buf ? enrol(d, "application/octet-stream", buf, size, "half of c") : NULL;
    long status = 0;
    json_t *j = id ? search_id(d, id, &status) : NULL;
    const json_t *list = json_object_get(j, "shortlist"), *results = json_object_get(j, "results");
    CHECK(status == 200 && has_string(json_object_get(json_object_get(j, "query"), "warnings"),
                                      "open_border"),
          "by id: the half's record is the query, flagged open_border (%ld)", status);
    check_screened(j, "half of c by id (the other records, not its own)", others, c, e);
    CHECK(id && row_of(results, id) < 0 && !has_string(list, id),
          "by id: the query's own record is neither a row nor shortlisted");
    json_decref(j);
    check_stored_warnings(d, id, c);
    free(id);
    free(buf);
    swkdd_mesh_free(half);
}

/* A whole skull by id: no open border, nothing screened. */
static void check_closed_by_id(daemon_t *d, const char *c)
{
    long status = 0;
    json_t *j = search_id(d, c, &status);
    CHECK(status == 200 && json_object_get(j, "screened") &&
              json_integer_value(json_object_get(j, "screened")) == 0 &&
              !json_object_get(j, "screen_ms") &&
              json_integer_value(json_object_get(j, "verified")) == 2,
          "a whole skull by id: nothing screened, 2 verified (%ld)", status);
    json_decref(j);
}

/* Another half of c enrolled from its descriptor alone: verify has no mesh to align. */
static void check_descriptor_only_by_id(daemon_t *d, const swkdd_mesh *whole)
{
    swkdd_mesh *half = perturb_half_fragment(whole, 3);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *desc = half ? swkdd_describe(half, &p, NULL) : NULL;
    json_t *dj = desc ? descriptor_to_json(desc, "half_c.ply", "ply", 0) : NULL;
    char *text = dj ? json_dumps(dj, 0) : NULL;
    char *id = text ? enrol(d, "application/json", text, strlen(text), "a half's descriptor")
                    : NULL;
    char body[200], code[64] = "";
    snprintf(body, sizeof body, "{\"id\": \"%s\", \"verify\": 2}", id ? id : "");
    http_resp r;
    http_do(d, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    CHECK(id && r.status == 422 && !strcmp(resp_error_code(&r, code, sizeof code), "no_mesh"),
          "an open-border record without a mesh, by id with verify: %ld %s", r.status, code);
    http_resp_free(&r);
    free(id);
    free(text);
    json_decref(dj);
    swkdd_descriptor_free(desc);
    swkdd_mesh_free(half);
}

int main(void)
{
    daemon_t d;
    if (daemon_init(&d, "screen") < 0)
        return 1;
    const char *args[] = {"--queue", "32", "--quiet", NULL};
    CHECK(daemon_start(&d, args) == 0, "daemon starts (%s)", d.bin);
    if (!d.pid) {
        daemon_dump_log(&d);
        daemon_cleanup(&d);
        return check_report("test_server_screen");
    }
    static const char *const files[] = {"openforge_skull_c.stl", "openforge_skull_e.stl",
                                        "openforge_skull_d.stl", "openforge_skull_b.stl",
                                        "odedstein_skull_low.obj"};
    char *ids[5];
    int ok = 1;
    for (int i = 0; i < 5; i++)
        ok &= (ids[i] = enrol_data_file(&d, files[i], files[i] + 10)) != NULL;
    char path[600];
    snprintf(path, sizeof path, "%s/openforge_skull_c.stl", check_data_dir());
    size_t size = 0;
    char *bytes = read_file(path, &size);
    swkdd_mesh *whole = bytes ? swkdd_mesh_read(bytes, size, SWKDD_FORMAT_STL, NULL, NULL) : NULL;
    CHECK(whole != NULL, "read %s", path);
    if (ok && whole) {
        check_open(&d, whole, ids[0], ids[1], 5);
        check_closed(&d, whole);
        check_open_by_id(&d, whole, ids[0], ids[1], 5);
        check_closed_by_id(&d, ids[0]);
        check_descriptor_only_by_id(&d, whole);
    }
    CHECK(daemon_stop(&d) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&d);
    swkdd_mesh_free(whole);
    free(bytes);
    for (int i = 0; i < 5; i++)
        free(ids[i]);
    daemon_cleanup(&d);
    return check_report("test_server_screen");
}
