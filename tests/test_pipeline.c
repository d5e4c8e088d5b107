/*
 * test_pipeline.c — the whole descriptor on the repo's real skulls (SPEC §9):
 * invariance to rigid motion and scale (similarity >= 0.999), resolution independence
 * (the same skull at 50k and 5k vertices is closer than any other skull), openforge c
 * and e found as one skull (closer than c and any other, d included), the vertex-
 * budget path (>= 0.995 to the unsimplified descriptor), small border holes (>= 0.98),
 * determinism (bit-identical), thread safety (two threads give the sequential result),
 * and the refusal of meshes too small for k eigenpairs.
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "load.h"
#include "meshgen.h"
#include "perturb.h"
#include "swkdd.h"

static swkdd_mesh *load(const char *name)
{
    char path[1024], *data = NULL;
    size_t size = 0;
    swkdd_error err;
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), name);
    if (cli_read_file(path, &data, &size, &err) < 0) {
        fprintf(stderr, "%s: %s\n", path, err.text);
        return NULL;
    }
    swkdd_mesh *m = swkdd_mesh_read(data, size, swkdd_format_from_name(name), NULL, &err);
    if (!m)
        fprintf(stderr, "%s: %s\n", path, err.text);
    free(data);
    return m;
}

static swkdd_descriptor *describe(const swkdd_mesh *m, size_t max_vertices)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.max_vertices = max_vertices;
    swkdd_error err;
    swkdd_descriptor *d = swkdd_describe(m, &p, &err);
    if (!d)
        fprintf(stderr, "describe: %s\n", err.text);
    return d;
}

static double similarity(const swkdd_descriptor *a, const swkdd_descriptor *b)
{
    double s = -1;
    if (!a || !b || swkdd_compare(a, b, SWKDD_VARIANT_SWKDD, NULL, &s, NULL) < 0)
        return -1;
    return s;
}

static void test_rigid_motion_and_scale(void)
{
    static const char *names[] = {"odedstein_skull_low.obj", "openforge_skull_b.stl",
                                  "openforge_skull_e.stl"};
    for (int i = 0; i < 3; i++) {
        swkdd_mesh *m = load(names[i]);
        if (!m) {
            CHECK(0, "%s loads", names[i]);
            continue;
        }
        swkdd_mesh *moved = swkdd_mesh_copy(m);
        perturb_rigid(moved, 3.5, (uint64_t)i + 11);
        swkdd_descriptor *a = describe(m, 0), *b = describe(moved, 0);
        double s = similarity(a, b);
        printf("test_pipeline: %s moved and scaled: similarity %.6f\n", names[i], s);
        CHECK(s >= 0.999, "%s: rigid motion + scale 3.5 similarity %.6f >= 0.999", names[i], s);
        swkdd_descriptor_free(a);
        swkdd_descriptor_free(b);
        swkdd_mesh_free(m);
        swkdd_mesh_free(moved);
    }
}

static const char *all_skulls[] = {
    "odedstein_skull.obj",   "odedstein_skull_low.obj", "openforge_skull_a.stl",
    "openforge_skull_b.stl", "openforge_skull_c.stl",   "openforge_skull_d.stl",
    "openforge_skull_e.stl", "openforge_skull_f.stl",   "openforge_skull_g.stl"};
enum { SKULLS = 9 };

static void test_resolution_pair_and_gallery(void)
{
    swkdd_descriptor *d[SKULLS] = {0};
    for (int i = 0; i < SKULLS; i++) {
        swkdd_mesh *m = load(all_skulls[i]);
        d[i] = m ? describe(m, SIZE_MAX / 2) : NULL; /* the default budget is tested below */
        CHECK(d[i] != NULL, "%s describes", all_skulls[i]);
        swkdd_mesh_free(m);
    }
    /* Measured 0.9511 (2026-12-24). The floor is half a step of bench/calibration.tsv
     * (0.01) below it, rounded down: numerical noise is far smaller (a rigid motion with
     * scale moves a similarity by under 1e-6, printed above), so a drop to the floor is a
     * change of method. It cannot be higher: different skulls reach 0.945 in about 3 % of
     * pairs (3.7 % at 0.94, 2.8 % at 0.95), so the ranking below, not this floor, is what
     * tells the pair apart. */
    double pair = similarity(d[0], d[1]);
    printf("test_pipeline: odedstein 50k vs 5k: similarity %.4f\n", pair);
    CHECK(pair >= 0.945, "odedstein 50k vs 5k similarity %.4f >= 0.945", pair);
    for (int j = 2; j < SKULLS; j++) {
        double s0 = similarity(d[0], d[j]), s1 = similarity(d[1], d[j]);
        CHECK(pair > s0 && pair > s1,
              "odedstein pair (%.4f) closer than odedstein vs %s (%.4f, %.4f)", pair,
              all_skulls[j], s0, s1);
    }
    /* openforge c and e are one skull model, d another (bench/identities.tsv, set by
     * alignment): SWKDD puts e first for c. Without fairing (format 3) it did not: c vs e
     * 0.50, c vs d 0.97. */
    double ce = similarity(d[4], d[6]);
    for (int j = 0; j < SKULLS; j++) {
        if (j == 4 || j == 6)
            continue;
        double sc = similarity(d[4], d[j]);
        CHECK(ce > sc, "one skull c~e (%.4f) closer than c vs %s (%.4f)", ce, all_skulls[j],
              sc);
    }
    for (int i = 0; i < SKULLS; i++)
        swkdd_descriptor_free(d[i]);
}

static void test_vertex_budget(void)
{
    swkdd_mesh *m = load("odedstein_skull.obj");
    if (!m) {
        CHECK(0, "odedstein_skull.obj loads");
        return;
    }
    swkdd_descriptor *full = describe(m, 0), *budget = describe(m, 10000);
    CHECK(full && !swkdd_descriptor_stats(full)->simplified, "no budget: not simplified");
    CHECK(budget && swkdd_descriptor_stats(budget)->simplified &&
              swkdd_descriptor_stats(budget)->vertices <= 10000 &&
              swkdd_descriptor_stats(budget)->vertices >= 9000,
          "budget 10000: simplified to %zu vertices",
          budget ? swkdd_descriptor_stats(budget)->vertices : 0);
    /* Measured 0.9980 at 10k and 0.9983 at the default budget (2026-12-24). The floors,
     * 0.995, are half a step of bench/calibration.tsv (0.01) below, far above numerical
     * noise (under 1e-6: the rigid motion above), where different skulls almost never are
     * (0.02 % of pairs reach 0.99, none 1.00). The old 0.95 and 0.97 let through a
     * simplification as poor as 2.8 % and 0.6 % of different-skull pairs score. */
    double s = similarity(full, budget);
    printf("test_pipeline: odedstein 50k vs simplified to 10k: similarity %.4f\n", s);
    CHECK(s >= 0.995, "simplified to 10k vertices: similarity %.4f >= 0.995", s);
    swkdd_params defaults;
    swkdd_params_init(&defaults);
    swkdd_descriptor *dflt = describe(m, defaults.max_vertices);
    double s2 = similarity(full, dflt);
    printf("test_pipeline: odedstein 50k vs simplified to the default budget: similarity %.4f\n",
           s2);
    CHECK(dflt && swkdd_descriptor_stats(dflt)->simplified,
          "the default budget (%zu) simplifies the 50k skull", defaults.max_vertices);
    CHECK(s2 >= 0.995, "simplified to the default budget (%zu): similarity %.4f >= 0.995",
          defaults.max_vertices, s2);
    swkdd_descriptor_free(full);
    swkdd_descriptor_free(budget);
    swkdd_descriptor_free(dflt);
    swkdd_mesh_free(m);
}

static void test_small_holes(void)
{
    swkdd_mesh *m = load("openforge_skull_c.stl");
    swkdd_mesh *holed = m ? perturb_holes(m, 5, 15, 5) : NULL;
    swkdd_descriptor *a = m ? describe(m, 0) : NULL, *b = holed ? describe(holed, 0) : NULL;
    CHECK(b && swkdd_descriptor_stats(b)->boundary_loops >= 3,
          "holes opened (%zu boundary loops)", b ? swkdd_descriptor_stats(b)->boundary_loops : 0);
    double s = similarity(a, b);
    CHECK(s >= 0.98, "five small border holes: similarity %.4f >= 0.98", s);
    swkdd_descriptor_free(a);
    swkdd_descriptor_free(b);
    swkdd_mesh_free(m);
    swkdd_mesh_free(holed);
}

typedef struct {
    const swkdd_mesh *mesh;
    swkdd_descriptor *out;
} job;

static void *describe_thread(void *arg)
{
    job *j = arg;
    j->out = describe(j->mesh, 0);
    return NULL;
}

static int same_descriptor(const swkdd_descriptor *a, const swkdd_descriptor *b)
{
    if (!a || !b)
        return 0;
    int k = 0;
    const double *ea = swkdd_descriptor_eigenvalues(a, &k), *eb = swkdd_descriptor_eigenvalues(b, NULL);
    int same = !memcmp(ea, eb, (size_t)k * sizeof *ea);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        same &= !memcmp(swkdd_descriptor_vector(a, v), swkdd_descriptor_vector(b, v),
                        (size_t)swkdd_descriptor_bins(a) * sizeof(double));
    return same;
}

static void test_determinism_and_threads(void)
{
    swkdd_mesh *m = load("openforge_skull_c.stl"), *n = load("openforge_skull_e.stl");
    if (!m || !n) {
        CHECK(0, "skulls load");
        return;
    }
    swkdd_descriptor *a1 = describe(m, 0), *a2 = describe(m, 0), *b1 = describe(n, 0);
    CHECK(same_descriptor(a1, a2), "the same mesh twice gives bit-identical descriptors");
    job jobs[2] = {{m, NULL}, {n, NULL}};
    pthread_t t[2];
    for (int i = 0; i < 2; i++)
        pthread_create(&t[i], NULL, describe_thread, &jobs[i]);
    for (int i = 0; i < 2; i++)
        pthread_join(t[i], NULL);
    CHECK(same_descriptor(a1, jobs[0].out) && same_descriptor(b1, jobs[1].out),
          "two threads at once give the sequential results");
    swkdd_descriptor_free(a1);
    swkdd_descriptor_free(a2);
    swkdd_descriptor_free(b1);
    swkdd_descriptor_free(jobs[0].out);
    swkdd_descriptor_free(jobs[1].out);
    swkdd_mesh_free(m);
    swkdd_mesh_free(n);
}

/* Regression: the block Lanczos solver's measured residual once missed its bound on this
 * mesh (skull a decimated to 6.5 %, ~960 vertices) and the whole describe failed; the
 * dispatcher now falls back to ARPACK. */
static void test_decimated_needles(void)
{
    swkdd_mesh *m = load("openforge_skull_a.stl");
    swkdd_mesh_stats st;
    swkdd_error err;
    if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, &err) < 0 ||
        swkdd_mesh_simplify(m, (size_t)(0.065 * swkdd_mesh_face_count(m)), &err) < 0) {
        CHECK(0, "skull a decimates");
        swkdd_mesh_free(m);
        return;
    }
    swkdd_descriptor *d = swkdd_describe(m, NULL, &err);
    CHECK(d != NULL, "skull a at 6.5 %% describes: %s", d ? "ok" : err.text);
    swkdd_descriptor_free(d);
    swkdd_mesh_free(m);
}

static void test_too_small(void)
{
    swkdd_mesh *m = meshgen_icosphere(1); /* 42 vertices < k + 2 = 102 */
    swkdd_error err;
    swkdd_descriptor *d = swkdd_describe(m, NULL, &err);
    CHECK(d == NULL && err.code == SWKDD_ERR_MESH && strstr(err.text, "k = 100"),
          "42-vertex mesh refused: %s", d ? "(accepted)" : err.text);
    swkdd_params p;
    swkdd_params_init(&p);
    p.k = 20;
    p.samples = 42;
    p.bins = 16;
    d = swkdd_describe(m, &p, &err);
    CHECK(d != NULL, "the same mesh with k = 20 works: %s", d ? "ok" : err.text);
    swkdd_descriptor_free(d);
    swkdd_params_init(&p);
    p.k = 1;
    CHECK(swkdd_describe(m, &p, &err) == NULL && err.code == SWKDD_ERR_USAGE, "k = 1 refused");
    swkdd_mesh_free(m);
}

/* swkdd.h "Warnings": coarse_mesh exactly when the spectral step used fewer vertices
 * than the sample count, derived again for a descriptor rebuilt from its parts. */
static void test_coarse_warning(void)
{
    swkdd_mesh_stats st;
    memset(&st, 0, sizeof st);
    swkdd_params p;
    swkdd_params_init(&p);
    st.vertices = (size_t)p.samples - 1;
    CHECK(swkdd_warnings(&st, &p) == SWKDD_WARNING_COARSE_MESH, "m - 1 vertices: coarse");
    st.vertices = (size_t)p.samples;
    CHECK(swkdd_warnings(&st, &p) == 0, "m vertices: no warning");
    st.vertices = 0;
    CHECK(swkdd_warnings(&st, &p) == 0 && swkdd_warnings(NULL, &p) == 0,
          "unknown vertex count: no warning");
    CHECK(!strcmp(swkdd_warning_name(SWKDD_WARNING_COARSE_MESH) ?: "", "coarse_mesh") &&
              swkdd_warning_name((swkdd_warning)0) == NULL &&
              swkdd_warning_name((swkdd_warning)(1u << 7)) == NULL,
          "warning names");

    swkdd_mesh *m = meshgen_icosphere(3); /* 642 vertices */
    swkdd_error err;
    swkdd_descriptor *d = swkdd_describe(m, NULL, &err);
    char text[SWKDD_WARNING_TEXT_LENGTH] = "";
    if (d)
        swkdd_warning_message(SWKDD_WARNING_COARSE_MESH, swkdd_descriptor_stats(d),
                              swkdd_descriptor_params(d), text, sizeof text);
    CHECK(d && swkdd_descriptor_warnings(d) == SWKDD_WARNING_COARSE_MESH &&
              strstr(text, "642 vertices used") && strstr(text, "1000 sample points"),
          "642-vertex sphere is coarse: %s", text);
    int k = 0;
    const double *ev = d ? swkdd_descriptor_eigenvalues(d, &k) : NULL;
    const swkdd_params *dp = d ? swkdd_descriptor_params(d) : &p;
    swkdd_descriptor *back = NULL, *bare = NULL;
    if (d) {
        back = swkdd_descriptor_from_parts(dp, SWKDD_FORMAT_VERSION, ev, k,
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SWKDD),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_CDF),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SVD),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM),
                                           dp->bins, swkdd_descriptor_stats(d), NULL);
        bare = swkdd_descriptor_from_parts(dp, SWKDD_FORMAT_VERSION, ev, k,
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SWKDD),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_CDF),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SVD),
                                           swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM),
                                           dp->bins, NULL, NULL);
    }
    CHECK(back && swkdd_descriptor_warnings(back) == SWKDD_WARNING_COARSE_MESH,
          "rebuilt from parts with its stats: still coarse");
    CHECK(bare && swkdd_descriptor_warnings(bare) == 0, "rebuilt without stats: no warning");
    swkdd_descriptor_free(back);
    swkdd_descriptor_free(bare);
    swkdd_descriptor_free(d);
    p.samples = 500;
    d = swkdd_describe(m, &p, &err);
    CHECK(d && swkdd_descriptor_warnings(d) == 0, "with m = 500 the same sphere is not coarse");
    swkdd_descriptor_free(d);
    swkdd_mesh_free(m);
}

/* open_border: raised when the open border is longer than sqrt(pi) sqrt(area), the rim of
 * a round hole of a quarter of the area. Unit sphere (area 4 pi): a cap cut at z = 0.9
 * (rim 2 pi sqrt(0.19) = 2.74 over sqrt(11.9) = 0.79) is not flagged; cut at z = 0 (a
 * hemisphere: rim 2 pi over sqrt(2 pi) = 2.51, more where the triangles make it jagged)
 * is. */
static void test_open_border_warning(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.samples = 500;
    struct { double z; unsigned want; const char *what; } cases[] = {
        {2.0, 0, "whole sphere"},
        {0.9, 0, "sphere with a small cap cut away"},
        {0.0, SWKDD_WARNING_OPEN_BORDER, "hemisphere"},
    };
    for (int i = 0; i < 3; i++) {
        swkdd_mesh *m = meshgen_cut_sphere(4, cases[i].z);
        swkdd_error e;
        swkdd_descriptor *d = m ? swkdd_describe(m, &p, &e) : NULL;
        const swkdd_mesh_stats *st = d ? swkdd_descriptor_stats(d) : NULL;
        double ratio = st && st->area > 0 ? st->boundary_length / sqrt(st->area) : -1;
        CHECK(d && swkdd_descriptor_warnings(d) == cases[i].want,
              "%s: border %.3f sqrt(area), warnings %u (want %u)", cases[i].what, ratio,
              d ? swkdd_descriptor_warnings(d) : 99u, cases[i].want);
        if (d && cases[i].want) {
            char text[SWKDD_WARNING_TEXT_LENGTH];
            swkdd_warning_message(SWKDD_WARNING_OPEN_BORDER, st, &p, text, sizeof text);
            char want[32];
            snprintf(want, sizeof want, "%.2f times", ratio);
            CHECK(ratio > 2.5 && ratio < 3.0 && strstr(text, want) &&
                      strstr(text, "verify by alignment") && strlen(text) + 1 < sizeof text,
                  "the message gives the ratio (a jagged rim: %.3f) and says to verify: %s",
                  ratio, text);
            CHECK(!strcmp(swkdd_warning_name(SWKDD_WARNING_OPEN_BORDER) ?: "", "open_border"),
                  "its name");
        }
        swkdd_descriptor_free(d);
        swkdd_mesh_free(m);
    }
    swkdd_mesh_stats st;
    memset(&st, 0, sizeof st);
    st.boundary_length = 10.0;
    CHECK(swkdd_warnings(&st, &p) == 0, "area unknown: no open_border");
}

int main(void)
{
    test_too_small();
    test_coarse_warning();
    test_open_border_warning();
    test_decimated_needles();
    test_rigid_motion_and_scale();
    test_determinism_and_threads();
    test_small_holes();
    test_vertex_budget();
    test_resolution_pair_and_gallery();
    return check_report("test_pipeline");
}
