/*
 * test_server_warnings.c — the daemon tells a caller when a descriptor deserves less
 * trust (swkdd.h "Warnings"): on the record at enrolment and on every read of it, on a
 * search's query and on a comparison's mesh side; and never for a mesh fine enough.
 *
 * A coarse mesh is a jittered icosphere of 162 vertices (under the 1000 sample points);
 * a fine one has 2562. A hemisphere of the fine sphere is a "fragment": its open border
 * (2 pi against sqrt(2 pi) of area) raises open_border. Both run through the real daemon over loopback HTTP, one at a time
 * and as a bulk job, whose report counts and lists the enrolled entries with warnings.
 */
#include "archive_builder.h"
#include "check.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "server_harness.h"

static daemon_t D;
static char coarse_id[64], fine_id[64]; /* the two records test_records enrols */

enum { COARSE = 2, FINE = 4 }; /* icosphere subdivisions: 162 and 2562 vertices */

/* 1 if `warnings` is exactly one coarse_mesh entry whose message names `vertices`. */
static int is_coarse_warning(const json_t *warnings, int vertices)
{
    const json_t *w = json_array_get(warnings, 0);
    const char *code = json_string_value(json_object_get(w, "code"));
    const char *msg = json_string_value(json_object_get(w, "message"));
    char want[64];
    snprintf(want, sizeof want, "%d vertices used", vertices);
    return json_array_size(warnings) == 1 && code && !strcmp(code, "coarse_mesh") && msg &&
           strstr(msg, want) && strstr(msg, "1000 sample points");
}

static int is_empty_list(const json_t *warnings)
{
    return json_is_array(warnings) && json_array_size(warnings) == 0;
}

/* Enrols the sphere and returns the created record (NULL on failure). */
static json_t *enrol(int subdivisions, uint64_t seed)
{
    size_t n;
    char *obj = meshgen_sphere_obj(subdivisions, seed, &n);
    http_resp r;
    http_do(&D, "POST", "/v1/skulls", "model/obj", obj, n, &r);
    CHECK(r.status == 201, "enrol icosphere(%d): %ld %.300s", subdivisions, r.status,
          r.body ? r.body : "");
    json_t *rec = r.status == 201 ? resp_json(&r) : NULL;
    http_resp_free(&r);
    free(obj);
    return rec;
}

static json_t *get_record(const json_t *rec)
{
    char path[200];
    snprintf(path, sizeof path, "/v1/skulls/%s",
             json_string_value(json_object_get(rec, "id")) ?: "none");
    json_t *j = http_get_json(&D, path);
    CHECK(j != NULL, "GET %s", path);
    return j;
}

static void test_records(void)
{
    json_t *coarse = enrol(COARSE, 1), *fine = enrol(FINE, 2);
    snprintf(coarse_id, sizeof coarse_id, "%s", json_string_value(json_object_get(coarse, "id")) ?: "");
    snprintf(fine_id, sizeof fine_id, "%s", json_string_value(json_object_get(fine, "id")) ?: "");
    CHECK(is_coarse_warning(json_object_get(coarse, "warnings"), 162),
          "coarse enrolment carries coarse_mesh");
    CHECK(is_empty_list(json_object_get(fine, "warnings")),
          "fine enrolment: warnings is an empty list");
    json_t *again = get_record(coarse), *fine_again = get_record(fine);
    CHECK(is_coarse_warning(json_object_get(again, "warnings"), 162),
          "GET of the coarse record: the same warning");
    CHECK(is_empty_list(json_object_get(fine_again, "warnings")), "GET of the fine record: none");
    http_resp r;
    http_do(&D, "GET", "/v1/skulls?limit=10", NULL, NULL, 0, &r);
    json_t *list = resp_json(&r);
    size_t flagged = 0, i;
    json_t *item;
    json_array_foreach(json_object_get(list, "skulls"), i, item)
        flagged += is_coarse_warning(json_object_get(item, "warnings"), 162);
    CHECK(r.status == 200 && flagged == 1, "the list flags exactly the coarse record (%zu)",
          flagged);
    json_decref(list);
    http_resp_free(&r);
    json_decref(coarse);
    json_decref(fine);
    json_decref(again);
    json_decref(fine_again);
}

/* POST /v1/search with a raw mesh; the response's query object. */
static json_t *search_query(int subdivisions, uint64_t seed)
{
    size_t n;
    char *obj = meshgen_sphere_obj(subdivisions, seed, &n);
    http_resp r;
    http_do(&D, "POST", "/v1/search?k=1", "application/octet-stream", obj, n, &r);
    json_t *j = resp_json(&r);
    json_t *q = json_incref(json_object_get(j, "query"));
    CHECK(r.status == 200 && q, "search icosphere(%d): %ld %.200s", subdivisions, r.status,
          r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(obj);
    return q;
}

/* Searches with a fine mesh: the result rows carry their records' warnings (from the
 * index, so this also holds after a restart has rebuilt it from the database). */
static void check_result_rows(const char *when)
{
    size_t n;
    char *obj = meshgen_sphere_obj(FINE, 30, &n);
    http_resp r;
    http_do(&D, "POST", "/v1/search?k=50", "application/octet-stream", obj, n, &r);
    json_t *j = resp_json(&r);
    int coarse_ok = 0, fine_ok = 0, rows = 0;
    size_t i;
    json_t *row;
    json_array_foreach(json_object_get(j, "results"), i, row) {
        const char *id = json_string_value(json_object_get(row, "id")) ?: "";
        json_t *w = json_object_get(row, "warnings");
        coarse_ok += !strcmp(id, coarse_id) && is_coarse_warning(w, 162);
        fine_ok += !strcmp(id, fine_id) && is_empty_list(w);
        rows += json_is_array(w);
    }
    CHECK(r.status == 200 && coarse_ok == 1 && fine_ok == 1 &&
              rows == (int)json_array_size(json_object_get(j, "results")),
          "%s: every result row has warnings, the coarse record's is coarse_mesh", when);
    json_decref(j);
    http_resp_free(&r);
    free(obj);
    char body[160];
    snprintf(body, sizeof body, "{\"id\": \"%s\"}", coarse_id);
    http_do(&D, "POST", "/v1/search", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    CHECK(r.status == 200 &&
              is_coarse_warning(json_object_get(json_object_get(j, "query"), "warnings"), 162),
          "%s: a search by the coarse record's id flags the query", when);
    json_decref(j);
    http_resp_free(&r);
    snprintf(body, sizeof body, "{\"a\": \"%s\", \"b\": \"%s\"}", coarse_id, fine_id);
    http_do(&D, "POST", "/v1/compare", "application/json", body, strlen(body), &r);
    j = resp_json(&r);
    CHECK(r.status == 200 &&
              is_coarse_warning(json_object_get(json_object_get(j, "a"), "warnings"), 162) &&
              is_empty_list(json_object_get(json_object_get(j, "b"), "warnings")),
          "%s: comparing two ids, each side carries its record's warnings", when);
    json_decref(j);
    http_resp_free(&r);
}

static void test_search_and_compare(void)
{
    check_result_rows("live index");
    json_t *q = search_query(COARSE, 7);
    CHECK(is_coarse_warning(json_object_get(q, "warnings"), 162), "coarse query is flagged");
    json_decref(q);
    q = search_query(FINE, 8);
    CHECK(is_empty_list(json_object_get(q, "warnings")), "fine query: no warning");
    json_decref(q);

    /* a descriptor query computed elsewhere: flagged from its own stats */
    size_t n;
    char *obj = meshgen_sphere_obj(COARSE, 9, &n);
    swkdd_descriptor *d = swkdd_describe_bytes(obj, n, SWKDD_FORMAT_OBJ, NULL, NULL, NULL);
    json_t *body = json_pack("{s:o}", "descriptor", descriptor_to_json(d, "q.obj", "obj", 0));
    char *text = json_dumps(body, JSON_COMPACT);
    http_resp r;
    http_do(&D, "POST", "/v1/search", "application/json", text, strlen(text), &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 &&
              is_coarse_warning(json_object_get(json_object_get(j, "query"), "warnings"), 162),
          "descriptor query is flagged: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);

    /* compare: the mesh side says so; the other side is a fine mesh */
    size_t fn;
    char *fine = meshgen_sphere_obj(FINE, 10, &fn);
    form_part parts[] = {{"a", "a.obj", NULL, obj, n}, {"b", "b.obj", NULL, fine, fn}};
    http_form(&D, "/v1/compare", parts, 2, &r);
    j = resp_json(&r);
    CHECK(r.status == 200 &&
              is_coarse_warning(json_object_get(json_object_get(j, "a"), "warnings"), 162) &&
              is_empty_list(json_object_get(json_object_get(j, "b"), "warnings")),
          "compare: a flagged, b not: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(fine);
    free(text);
    json_decref(body);
    swkdd_descriptor_free(d);
    free(obj);
}

/* A hemisphere: open_border on its enrolment, on every read of the record and on a search
 * it is the query of, with a message that says to verify by alignment; never coarse_mesh
 * (its 1000-odd vertices are about the sample count, so it uses samples = 500). */
static int has_open_border(const json_t *warnings)
{
    size_t i;
    const json_t *w;
    json_array_foreach(warnings, i, w) {
        const char *code = json_string_value(json_object_get(w, "code"));
        const char *msg = json_string_value(json_object_get(w, "message"));
        if (code && !strcmp(code, "open_border"))
            return json_array_size(warnings) == 1 && msg && strstr(msg, "times the square root") &&
                   strstr(msg, "verify by alignment");
    }
    return 0;
}

static void test_open_border(void)
{
    size_t n;
    char *obj = meshgen_obj_text(meshgen_cut_sphere(FINE, 0.0), &n);
    http_resp r;
    http_do(&D, "POST", "/v1/skulls", "model/obj", obj, n, &r);
    json_t *rec = resp_json(&r);
    CHECK(r.status == 201 && has_open_border(json_object_get(rec, "warnings")),
          "a hemisphere's enrolment carries open_border: %ld %.400s", r.status,
          r.body ? r.body : "");
    http_resp_free(&r);
    json_t *again = rec ? get_record(rec) : NULL;
    CHECK(has_open_border(json_object_get(again, "warnings")), "GET of it: the same warning");
    http_do(&D, "POST", "/v1/search?k=3", "application/octet-stream", obj, n, &r);
    json_t *j = resp_json(&r);
    CHECK(r.status == 200 &&
              has_open_border(json_object_get(json_object_get(j, "query"), "warnings")),
          "a hemisphere as the query of a search is flagged: %.300s", r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    json_decref(again);
    json_decref(rec);
    free(obj);
}

static json_t *job_report(const char *id, int all)
{
    char path[200];
    snprintf(path, sizeof path, "/v1/jobs/%s%s", id, all ? "?entries=all" : "");
    return http_get_json(&D, path);
}

static void test_bulk_job(void)
{
    size_t n0, n1, n2;
    char *fine = meshgen_sphere_obj(FINE, 20, &n0), *coarse = meshgen_sphere_obj(COARSE, 21, &n1);
    char *coarse2 = meshgen_sphere_obj(COARSE, 22, &n2);
    arc_entry en[] = {{"a/fine.obj", fine, n0, 0}, {"a/coarse.obj", coarse, n1, 0},
                      {"b/coarse2.obj", coarse2, n2, 0}, {"broken.obj", "v 1 2", 5, 0}};
    size_t size;
    char *tgz = arc_build(en, 4, 0, &size);
    http_resp r;
    http_do(&D, "POST", "/v1/jobs", "application/gzip", tgz, size, &r);
    json_t *j = resp_json(&r);
    char id[64] = "";
    snprintf(id, sizeof id, "%s", json_string_value(json_object_get(j, "id")) ?: "");
    CHECK(r.status == 202 && *id, "job created: %ld %.200s", r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    json_t *rep = NULL;
    for (int i = 0; *id && i < 600; i++) { /* up to a minute */
        json_decref(rep);
        rep = job_report(id, 0);
        const char *st = json_string_value(json_object_get(rep, "status"));
        if (st && (!strcmp(st, "done") || !strcmp(st, "failed") || !strcmp(st, "cancelled")))
            break;
        harness_sleep_ms(100);
    }
    json_t *w = json_object_get(rep, "warnings");
    const json_t *first = json_array_get(w, 0), *second = json_array_get(w, 1);
    CHECK(json_integer_value(json_object_get(rep, "done")) == 3 &&
              json_integer_value(json_object_get(rep, "failed")) == 1 &&
              json_integer_value(json_object_get(rep, "warned")) == 2 && json_array_size(w) == 2,
          "job report: 3 done, 1 failed, 2 warned");
    CHECK(!strcmp(json_string_value(json_object_get(first, "file")) ?: "", "a/coarse.obj") &&
              !strcmp(json_string_value(json_object_get(second, "file")) ?: "", "b/coarse2.obj") &&
              json_is_string(json_object_get(first, "id")) &&
              is_coarse_warning(json_object_get(first, "warnings"), 162) &&
              is_coarse_warning(json_object_get(second, "warnings"), 162),
          "the warned entries are the two coarse meshes, in archive order, with their ids");
    json_decref(rep);
    rep = *id ? job_report(id, 1) : NULL;
    int fine_ok = 0, coarse_ok = 0, broken_ok = 0;
    size_t i;
    json_t *e;
    json_array_foreach(json_object_get(rep, "entries"), i, e) {
        const char *file = json_string_value(json_object_get(e, "file")) ?: "";
        json_t *ew = json_object_get(e, "warnings");
        fine_ok += !strcmp(file, "a/fine.obj") && is_empty_list(ew);
        coarse_ok += !strcmp(file, "a/coarse.obj") && is_coarse_warning(ew, 162);
        broken_ok += !strcmp(file, "broken.obj") && ew == NULL;
    }
    CHECK(fine_ok == 1 && coarse_ok == 1 && broken_ok == 1,
          "?entries=all: warnings per enrolled entry, none on a failed one (%d %d %d)", fine_ok,
          coarse_ok, broken_ok);
    json_decref(rep);
    free(tgz);
    free(fine);
    free(coarse);
    free(coarse2);
}

int main(void)
{
    if (daemon_init(&D, "warnings") < 0)
        return 1;
    const char *args[] = {"--workers", "2", NULL};
    CHECK(daemon_start(&D, args) == 0, "daemon starts (%s)", D.bin);
    if (D.pid) {
        test_records();
        test_search_and_compare();
        test_open_border();
        test_bulk_job();
        CHECK(daemon_stop(&D) == 0, "SIGTERM: clean exit");
        CHECK(daemon_start(&D, args) == 0, "daemon restarts on the same database");
        if (D.pid) {
            check_result_rows("after a restart");
            CHECK(daemon_stop(&D) == 0, "SIGTERM: clean exit");
        }
    }
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    return check_report("test_server_warnings");
}
