/*
 * test_server_search.c — the daemon's purpose, end to end: enrol the repository's sample
 * skulls, then search with a simplified copy of each (quadric decimation to half the
 * faces, written in another format) and find the source at rank 1.
 */
#include <math.h>

#include "check.h"
#include "server_harness.h"
#include "swkdd.h"

#define MAX_SKULLS 16

static const char *const SKULLS[] = {
    "odedstein_skull.obj",   "odedstein_skull_low.obj", "openforge_skull_a.stl",
    "openforge_skull_b.stl", "openforge_skull_c.stl",   "openforge_skull_d.stl",
    "openforge_skull_e.stl", "openforge_skull_f.stl",   "openforge_skull_g.stl",
};
#define NSKULLS (int)(sizeof SKULLS / sizeof SKULLS[0])

/* The other file of the same skull in SKULLS (bench/identities.tsv, set by alignment): the
 * two odedstein files are one skull at 50k and 5k vertices, openforge c and e one model;
 * -1 for the rest. A half-resolution copy of the 5k file may find the 50k one first. */
static int same_skull(int i)
{
    static const int partner[] = {1, 0, -1, -1, 6, -1, 4, -1, -1};
    return partner[i];
}

/* The half-resolution copy as binary PLY (malloc'ed), NULL on failure. */
static char *simplified(const char *bytes, size_t size, size_t *out_size)
{
    swkdd_error e = {0};
    swkdd_mesh *m = swkdd_mesh_read(bytes, size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
    char *out = NULL;
    if (m && swkdd_mesh_simplify(m, swkdd_mesh_face_count(m) / 2, &e) == 0)
        swkdd_mesh_write(m, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &out, out_size, &e);
    if (!out)
        fprintf(stderr, "simplify: %s\n", e.text);
    swkdd_mesh_free(m);
    return out;
}

int main(void)
{
    daemon_t d;
    if (daemon_init(&d, "search") < 0)
        return 1;
    const char *args[] = {"--queue", "32", "--quiet", NULL};
    CHECK(daemon_start(&d, args) == 0, "daemon starts (%s)", d.bin);
    if (!d.pid) {
        daemon_dump_log(&d);
        daemon_cleanup(&d);
        return check_report("test_server_search");
    }
    char *bytes[NSKULLS], *paths[NSKULLS], *ids[NSKULLS];
    size_t sizes[NSKULLS];
    http_req_spec req[NSKULLS];
    http_resp resp[NSKULLS];
    for (int i = 0; i < NSKULLS; i++) {
        char file[512];
        snprintf(file, sizeof file, "%s/%s", check_data_dir(), SKULLS[i]);
        bytes[i] = read_file(file, &sizes[i]);
        CHECK(bytes[i] != NULL, "read %s", file);
        paths[i] = malloc(300);
        snprintf(paths[i], 300, "/v1/skulls?label=%s&name=%s", SKULLS[i], SKULLS[i]);
        req[i] = (http_req_spec){"POST", paths[i], "application/octet-stream", bytes[i],
                                 bytes[i] ? sizes[i] : 0};
    }
    http_many(&d, req, resp, NSKULLS); /* concurrently: both workers busy */
    for (int i = 0; i < NSKULLS; i++) {
        json_t *j = resp_json(&resp[i]);
        const char *id = json_string_value(json_object_get(j, "id"));
        ids[i] = id ? strdup(id) : NULL;
        CHECK(resp[i].status == 201 && id, "enrol %s: %ld %.200s", SKULLS[i], resp[i].status,
              resp[i].body ? resp[i].body : "");
        json_decref(j);
        http_resp_free(&resp[i]);
    }
    /* search with each simplified copy */
    char *copies[NSKULLS];
    for (int i = 0; i < NSKULLS; i++) {
        copies[i] = bytes[i] ? simplified(bytes[i], sizes[i], &sizes[i]) : NULL;
        CHECK(copies[i] != NULL, "simplify %s", SKULLS[i]);
        snprintf(paths[i], 300, "/v1/search?k=3&name=copy.ply");
        req[i] = (http_req_spec){"POST", paths[i], "model/ply", copies[i], copies[i] ? sizes[i] : 0};
    }
    http_many(&d, req, resp, NSKULLS);
    for (int i = 0; i < NSKULLS; i++) {
        json_t *j = resp_json(&resp[i]);
        json_t *results = json_object_get(j, "results"), *first = json_array_get(results, 0);
        const char *top = json_string_value(json_object_get(first, "id"));
        double s1 = json_number_value(json_object_get(first, "similarity"));
        double s2 = json_number_value(json_object_get(json_array_get(results, 1), "similarity"));
        int partner = same_skull(i);
        CHECK(resp[i].status == 200 && top && ids[i] &&
                  (!strcmp(top, ids[i]) || (partner >= 0 && ids[partner] && !strcmp(top, ids[partner]))),
              "%s: the source, or the other file of its skull, at rank 1 (got %s, similarity "
              "%.4f; status %ld)", SKULLS[i], top ? top : "-", s1, resp[i].status);
        CHECK(json_array_size(results) == 3 && s1 >= s2, "%s: results best first", SKULLS[i]);
        CHECK(!strcmp(json_string_value(json_object_get(j, "variant")) ?: "", "spectrum"),
              "%s: the default ranking is the spectrum", SKULLS[i]);
        /* percentile: the share of the enrolled ranked below, rank r of N -> 100 (N - r) / N */
        double n = (double)json_integer_value(json_object_get(j, "enrolled"));
        for (size_t r = 0; r < json_array_size(results); r++) {
            json_t *row = json_array_get(results, r);
            double pc = json_number_value(json_object_get(row, "percentile"));
            CHECK(n == NSKULLS && fabs(pc - 100.0 * (n - (double)(r + 1)) / n) < 1e-9,
                  "%s: rank %zu percentile %g of %g enrolled", SKULLS[i], r + 1, pc, n);
            json_t *cal = json_object_get(row, "calibration");
            double fmr = json_number_value(json_object_get(cal, "impostor_rate"));
            double tmr = json_number_value(json_object_get(cal, "genuine_rate"));
            CHECK(json_is_object(cal) && fmr >= 0 && fmr <= 1 && tmr >= 0 && tmr <= 1,
                  "%s: rank %zu is calibrated (impostor %g, genuine %g)", SKULLS[i], r + 1, fmr,
                  tmr);
            if (r == 0)
                CHECK(fmr <= 0.05, "%s: the source's similarity %.4f is one few impostors reach "
                      "(impostor rate %g)", SKULLS[i], s1, fmr);
        }
        printf("  %-26s rank-1 similarity %.4f, runner-up %.4f\n", SKULLS[i], s1, s2);
        json_decref(j);
        http_resp_free(&resp[i]);
    }
    CHECK(daemon_stop(&d) == 0, "graceful stop");
    if (check_failed)
        daemon_dump_log(&d);
    for (int i = 0; i < NSKULLS; i++) {
        free(bytes[i]);
        free(copies[i]);
        free(paths[i]);
        free(ids[i]);
    }
    daemon_cleanup(&d);
    return check_report("test_server_search");
}
