/*
 * test_clean.c — swkdd_mesh_clean and the topology statistics (SPEC §2).
 *
 * Each pathology is built in code (tests/support/meshgen.h) with a known answer: degenerate and
 * duplicate faces, stray and non-finite vertices, components of known area, holes,
 * pinched boundaries and non-manifold edges and vertices.
 */
#include "check.h"
#include "internal.h"
#include "meshgen.h"
#include "topology.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int clean(swkdd_mesh *m, swkdd_components mode, swkdd_mesh_stats *s)
{
    swkdd_error err;
    memset(&err, 0, sizeof err);
    int rc = swkdd_mesh_clean(m, mode, s, &err);
    if (rc < 0)
        fprintf(stderr, "clean failed: %s\n", err.text);
    return rc;
}

/* Copies m's arrays into a buffer so tests can add faces and vertices. */
static void to_buf(const swkdd_mesh *m, meshgen_buf *b)
{
    memset(b, 0, sizeof *b);
    meshgen_append(b, m);
}

static void test_clean_sphere_untouched(void)
{
    swkdd_mesh *m = meshgen_icosphere(3);
    swkdd_mesh *orig = swkdd_mesh_copy(m);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean sphere");
    CHECK(s.vertices_in == 642 && s.faces_in == 1280, "in %zu %zu", s.vertices_in, s.faces_in);
    CHECK(s.vertices_read == 0, "vertices_read %zu", s.vertices_read);
    CHECK(s.faces_degenerate == 0 && s.faces_duplicate == 0 && s.vertices_unreferenced == 0,
          "dropped %zu %zu %zu", s.faces_degenerate, s.faces_duplicate,
          s.vertices_unreferenced);
    CHECK(s.components == 1 && s.components_kept == 1, "components %zu", s.components);
    CHECK(s.boundary_loops == 0 && s.nonmanifold_edges == 0 && s.nonmanifold_vertices == 0,
          "topology %zu %zu %zu", s.boundary_loops, s.nonmanifold_edges,
          s.nonmanifold_vertices);
    CHECK(fabs(s.kept_area_fraction - 1.0) < 1e-15, "fraction %g", s.kept_area_fraction);
    CHECK(fabs(s.area - swkdd_mesh_area(orig, NULL)) < 1e-12, "area %g", s.area);
    CHECK(s.area < 4 * M_PI && s.area > 0.99 * 4 * M_PI, "area %g", s.area);
    for (int k = 0; k < 3; k++)
        CHECK(s.bbox_min[k] > -1.0 - 1e-12 && s.bbox_min[k] < -0.95 && s.bbox_max[k] < 1.0 + 1e-12 &&
                  s.bbox_max[k] > 0.95,
              "bbox %d [%g, %g]", k, s.bbox_min[k], s.bbox_max[k]);
    CHECK(s.vertices == 642 && s.faces == 1280, "left %zu %zu", s.vertices, s.faces);
    CHECK(s.simplified == 0, "simplified flag");
    CHECK(swkdd_mesh_vertex_count(m) == 642 && swkdd_mesh_face_count(m) == 1280, "counts");
    CHECK(memcmp(swkdd_mesh_faces(m), swkdd_mesh_faces(orig), 1280 * 3 * sizeof(uint32_t)) == 0,
          "faces unchanged");
    CHECK(memcmp(swkdd_mesh_vertices(m), swkdd_mesh_vertices(orig), 642 * 3 * sizeof(double)) == 0,
          "vertices unchanged");
    swkdd_topology t;
    CHECK(swkdd_topology_compute(m, &t, NULL) == 0 && t.euler == 2 && t.edges == 1920,
          "euler %ld edges %zu", t.euler, t.edges);
    swkdd_mesh_free(m);
    swkdd_mesh_free(orig);
}

static void test_degenerate_faces(void)
{
    swkdd_mesh *g = meshgen_grid(4, 4); /* 25 vertices, 32 faces of area 1/32 */
    meshgen_buf b;
    to_buf(g, &b);
    meshgen_face(&b, 3, 3, 7);  /* repeated vertex */
    meshgen_face(&b, 5, 6, 6);  /* repeated vertex */
    meshgen_face(&b, 0, 1, 2);  /* collinear: exactly zero area */
    uint32_t p = meshgen_vertex(&b, 0.5, 0.5, 1e-8); /* tiny triangle above the grid */
    uint32_t q = meshgen_vertex(&b, 0.5 + 1e-8, 0.5, 1e-8);
    uint32_t r = meshgen_vertex(&b, 0.5, 0.5 + 1e-8, 1e-8); /* area 5e-17 < 1e-12/32 */
    meshgen_face(&b, p, q, r);
    uint32_t u = meshgen_vertex(&b, 0.5, 0.5, 1.0); /* small but legal: area 5e-13 */
    uint32_t v = meshgen_vertex(&b, 0.5 + 1e-6, 0.5, 1.0);
    uint32_t w = meshgen_vertex(&b, 0.5, 0.5 + 1e-6, 1.0);
    meshgen_face(&b, u, v, w);
    swkdd_mesh *m = meshgen_finish(&b);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_ALL, &s) == 0, "clean");
    CHECK(s.faces_in == 37, "faces_in %zu", s.faces_in);
    CHECK(s.faces_degenerate == 4, "degenerate %zu", s.faces_degenerate);
    CHECK(s.vertices_unreferenced == 3, "unreferenced %zu", s.vertices_unreferenced);
    CHECK(s.faces == 33 && s.components == 2, "faces %zu components %zu", s.faces,
          s.components);
    swkdd_mesh_free(m);
    swkdd_mesh_free(g);
}

static void test_duplicate_faces(void)
{
    swkdd_mesh *g = meshgen_grid(3, 3);
    meshgen_buf b;
    to_buf(g, &b);
    const uint32_t *t = swkdd_mesh_faces(g);
    meshgen_face(&b, t[4], t[5], t[3]);  /* face 1 rotated */
    meshgen_face(&b, t[3], t[5], t[4]);  /* face 1 reversed */
    meshgen_face(&b, t[9], t[10], t[11]); /* face 3 again */
    swkdd_mesh *m = meshgen_finish(&b);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean");
    CHECK(s.faces_duplicate == 3 && s.faces_degenerate == 0, "duplicate %zu degenerate %zu",
          s.faces_duplicate, s.faces_degenerate);
    CHECK(swkdd_mesh_face_count(m) == 18, "faces %zu", swkdd_mesh_face_count(m));
    CHECK(memcmp(swkdd_mesh_faces(m), t, 18 * 3 * sizeof *t) == 0, "the first copies kept");
    CHECK(s.boundary_loops == 1 && s.nonmanifold_edges == 0, "loops %zu nm %zu",
          s.boundary_loops, s.nonmanifold_edges);
    swkdd_mesh_free(m);
    swkdd_mesh_free(g);
}

/* Stray vertices before, between and after the used ones; order must be kept. */
static void test_unreferenced_vertices(void)
{
    swkdd_mesh *c = meshgen_cube();
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    const double *x = swkdd_mesh_vertices(c);
    const uint32_t *t = swkdd_mesh_faces(c);
    uint32_t map[8];
    meshgen_vertex(&b, 9, 9, 9);
    for (int i = 0; i < 8; i++) {
        map[i] = meshgen_vertex(&b, x[3 * i], x[3 * i + 1], x[3 * i + 2]);
        if (i == 3)
            meshgen_vertex(&b, NAN, 0, 0); /* non-finite but unused: silently dropped */
    }
    meshgen_vertex(&b, -9, INFINITY, 9);
    for (int f = 0; f < 12; f++)
        meshgen_face(&b, map[t[3 * f]], map[t[3 * f + 1]], map[t[3 * f + 2]]);
    swkdd_mesh *m = meshgen_finish(&b);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean");
    CHECK(s.vertices_in == 11 && s.vertices_unreferenced == 3, "in %zu dropped %zu",
          s.vertices_in, s.vertices_unreferenced);
    CHECK(swkdd_mesh_vertex_count(m) == 8, "vertices %zu", swkdd_mesh_vertex_count(m));
    CHECK(memcmp(swkdd_mesh_vertices(m), x, 24 * sizeof *x) == 0, "vertex order kept");
    CHECK(memcmp(swkdd_mesh_faces(m), t, 36 * sizeof *t) == 0, "faces renumbered");
    CHECK(fabs(s.area - 6.0) < 1e-12, "area %g", s.area);
    CHECK(s.bbox_min[0] == 0 && s.bbox_max[2] == 1, "bbox");
    swkdd_mesh_free(m);
    swkdd_mesh_free(c);
}

static void test_nonfinite_referenced(void)
{
    swkdd_mesh *m = meshgen_icosphere(1);
    double *x = (double *)swkdd_mesh_vertices(m);
    x[3 * 17 + 1] = NAN;
    swkdd_mesh *before = swkdd_mesh_copy(m);
    swkdd_mesh_stats s;
    swkdd_error err;
    memset(&err, 0, sizeof err);
    CHECK(swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &s, &err) < 0, "NaN must fail");
    CHECK(err.code == SWKDD_ERR_MESH, "code %d", err.code);
    CHECK(strstr(err.text, "vertex 17") != NULL, "text names the vertex: %s", err.text);
    CHECK(swkdd_mesh_face_count(m) == swkdd_mesh_face_count(before) &&
              memcmp(swkdd_mesh_faces(m), swkdd_mesh_faces(before),
                     3 * swkdd_mesh_face_count(m) * sizeof(uint32_t)) == 0,
          "mesh left as it was");
    x[3 * 17 + 1] = INFINITY;
    CHECK(swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &s, &err) < 0 && err.code == SWKDD_ERR_MESH,
          "inf must fail");
    swkdd_mesh_free(m);
    swkdd_mesh_free(before);
}

static void test_nothing_left(void)
{
    static const double v[4][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
    static const uint32_t f[3][3] = {{0, 1, 2}, {1, 2, 3}, {0, 0, 1}};
    swkdd_mesh *m = swkdd_mesh_new(&v[0][0], 4, &f[0][0], 3, NULL);
    swkdd_error err;
    memset(&err, 0, sizeof err);
    swkdd_mesh_stats s;
    CHECK(swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &s, &err) < 0, "collinear must fail");
    CHECK(err.code == SWKDD_ERR_MESH && strstr(err.text, "no faces left") != NULL, "text: %s",
          err.text);
    CHECK(swkdd_mesh_face_count(m) == 3, "unchanged on failure");
    swkdd_mesh_free(m);
    swkdd_mesh *e = swkdd_mesh_new(&v[0][0], 4, NULL, 0, NULL);
    CHECK(swkdd_mesh_clean(e, SWKDD_COMPONENTS_ALL, &s, &err) < 0 && err.code == SWKDD_ERR_MESH,
          "no faces must fail");
    CHECK(swkdd_mesh_clean(e, (swkdd_components)7, &s, &err) < 0 && err.code == SWKDD_ERR_USAGE,
          "bad mode");
    swkdd_mesh_free(e);
}

static void test_components(void)
{
    swkdd_mesh *small = meshgen_sphere(3, 1.0, 0, 0, 0);
    double a1 = swkdd_mesh_area(small, NULL);
    swkdd_mesh_free(small);
    swkdd_mesh *m = meshgen_disjoint_spheres(3, 1.0, 2.0);
    swkdd_mesh *all = swkdd_mesh_copy(m);
    double total = swkdd_mesh_area(m, NULL);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "largest");
    CHECK(s.components == 2 && s.components_kept == 1, "components %zu kept %zu",
          s.components, s.components_kept);
    CHECK(fabs(s.kept_area_fraction - 0.8) < 1e-9, "fraction %.12f (4/5)", s.kept_area_fraction);
    CHECK(fabs(s.area - (total - a1)) < 1e-9 * total, "area %g", s.area);
    CHECK(s.vertices == 642 && s.faces == 1280, "kept %zu %zu", s.vertices, s.faces);
    CHECK(s.bbox_min[0] > 1.0 && fabs(s.bbox_max[0] - 6.0) < 1e-12, "the big sphere kept: x [%g, %g]",
          s.bbox_min[0], s.bbox_max[0]);
    CHECK(clean(all, SWKDD_COMPONENTS_ALL, &s) == 0, "all");
    CHECK(s.components == 2 && s.components_kept == 2 && s.kept_area_fraction == 1.0,
          "all: %zu %zu %g", s.components, s.components_kept, s.kept_area_fraction);
    CHECK(s.vertices == 1284 && fabs(s.area - total) < 1e-9, "all kept %zu", s.vertices);
    swkdd_mesh_free(m);
    swkdd_mesh_free(all);

    /* Equal areas: the component with the smallest vertex index wins. */
    swkdd_mesh *tie = meshgen_disjoint_spheres(2, 1.0, 1.0);
    CHECK(clean(tie, SWKDD_COMPONENTS_LARGEST, &s) == 0 && fabs(s.bbox_min[0] + 1.0) < 1e-12,
          "tie keeps the first sphere: xmin %g", s.bbox_min[0]);
    CHECK(fabs(s.kept_area_fraction - 0.5) < 1e-12, "tie fraction %g", s.kept_area_fraction);
    swkdd_mesh_free(tie);
}

static void test_boundary_loops(void)
{
    swkdd_mesh_stats s;
    int holes[] = {0, 1, 3, 12};
    for (int i = 0; i < 4; i++) {
        swkdd_mesh *m = meshgen_with_holes(3, holes[i]);
        CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean holes");
        CHECK(s.boundary_loops == (size_t)holes[i], "%d holes: %zu loops", holes[i],
              s.boundary_loops);
        CHECK(s.nonmanifold_edges == 0 && s.nonmanifold_vertices == 0, "manifold");
        swkdd_topology t;
        CHECK(swkdd_topology_compute(m, &t, NULL) == 0 && t.euler == 2 - holes[i] &&
                  t.boundary_edges == 5 * (size_t)holes[i],
              "euler %ld boundary edges %zu", t.euler, t.boundary_edges);
        swkdd_mesh_free(m);
    }
    swkdd_mesh *g = meshgen_grid(7, 5);
    CHECK(clean(g, SWKDD_COMPONENTS_LARGEST, &s) == 0 && s.boundary_loops == 1,
          "grid loops %zu", s.boundary_loops);
    CHECK(fabs(s.area - 1.0) < 1e-12 && s.bbox_max[0] == 1.0 && s.bbox_max[1] == 1.0, "grid area");
    swkdd_mesh_free(g);
}

/* Two grids touching at one corner vertex: one component, two loops, one pinched vertex. */
static void test_pinched_boundary(void)
{
    swkdd_mesh *a = meshgen_grid(2, 2), *c = meshgen_grid(2, 2);
    meshgen_buf b;
    to_buf(a, &b);
    const double *x = swkdd_mesh_vertices(c);
    const uint32_t *t = swkdd_mesh_faces(c);
    uint32_t map[9];
    map[0] = 8; /* corner (0,0) of the second grid is corner (1,1) of the first */
    for (int i = 1; i < 9; i++)
        map[i] = meshgen_vertex(&b, x[3 * i] + 1, x[3 * i + 1] + 1, 0);
    for (int f = 0; f < 8; f++)
        meshgen_face(&b, map[t[3 * f]], map[t[3 * f + 1]], map[t[3 * f + 2]]);
    swkdd_mesh *m = meshgen_finish(&b);
    swkdd_mesh_stats s;
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean");
    CHECK(s.components == 1, "one component through the shared vertex: %zu", s.components);
    CHECK(s.boundary_loops == 2, "pinched loops %zu", s.boundary_loops);
    CHECK(s.nonmanifold_vertices == 1 && s.nonmanifold_edges == 0, "nm v %zu e %zu",
          s.nonmanifold_vertices, s.nonmanifold_edges);
    swkdd_mesh_free(m);
    swkdd_mesh_free(a);
    swkdd_mesh_free(c);

    swkdd_mesh *bow = meshgen_bowtie();
    CHECK(clean(bow, SWKDD_COMPONENTS_LARGEST, &s) == 0 && s.nonmanifold_vertices == 1 &&
              s.boundary_loops == 2 && s.components == 1,
          "bow-tie: nm v %zu loops %zu", s.nonmanifold_vertices, s.boundary_loops);
    swkdd_mesh_free(bow);
}

static void test_nonmanifold_edges(void)
{
    swkdd_mesh_stats s;
    swkdd_mesh *book = meshgen_three_on_edge();
    CHECK(clean(book, SWKDD_COMPONENTS_LARGEST, &s) == 0 && s.nonmanifold_edges == 1 &&
              s.nonmanifold_vertices == 0,
          "book: nm e %zu v %zu", s.nonmanifold_edges, s.nonmanifold_vertices);
    swkdd_mesh_free(book);

    /* A fin on two edges of a closed sphere: two edges with three faces. */
    swkdd_mesh *sp = meshgen_icosphere(2);
    meshgen_buf b;
    to_buf(sp, &b);
    const uint32_t *t = swkdd_mesh_faces(sp);
    uint32_t tip = meshgen_vertex(&b, 3, 0, 0), tip2 = meshgen_vertex(&b, 3, 1, 0);
    meshgen_face(&b, t[0], t[1], tip);
    meshgen_face(&b, t[30], t[31], tip2);
    swkdd_mesh *m = meshgen_finish(&b);
    CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0 && s.nonmanifold_edges == 2,
          "fins: nm e %zu", s.nonmanifold_edges);
    CHECK(s.boundary_loops == 2, "each fin has one open chain: %zu", s.boundary_loops);
    swkdd_mesh_free(m);
    swkdd_mesh_free(sp);
}

/* Same input, same output, bit for bit. */
static void test_determinism(void)
{
    swkdd_mesh *base = meshgen_disjoint_spheres(3, 1.0, 1.5);
    meshgen_jitter(base, 0.01, 42);
    meshgen_buf b;
    to_buf(base, &b);
    for (int i = 0; i < 40; i++) /* duplicates and degenerates to exercise every step */
        meshgen_face(&b, b.tri[3 * (size_t)(i * 31)], b.tri[3 * (size_t)(i * 31) + 2],
                     i % 3 ? b.tri[3 * (size_t)(i * 31) + 1] : b.tri[3 * (size_t)(i * 31)]);
    swkdd_mesh *m1 = meshgen_finish(&b), *m2 = swkdd_mesh_copy(m1);
    swkdd_mesh_stats s1, s2;
    CHECK(clean(m1, SWKDD_COMPONENTS_LARGEST, &s1) == 0 && clean(m2, SWKDD_COMPONENTS_LARGEST, &s2) == 0,
          "clean twice");
    CHECK(s1.faces_duplicate == 26 && s1.faces_degenerate == 14, "dup %zu deg %zu",
          s1.faces_duplicate, s1.faces_degenerate);
    CHECK(memcmp(&s1, &s2, sizeof s1) == 0, "same stats");
    CHECK(swkdd_mesh_vertex_count(m1) == swkdd_mesh_vertex_count(m2) &&
              memcmp(swkdd_mesh_vertices(m1), swkdd_mesh_vertices(m2),
                     3 * swkdd_mesh_vertex_count(m1) * sizeof(double)) == 0 &&
              memcmp(swkdd_mesh_faces(m1), swkdd_mesh_faces(m2),
                     3 * swkdd_mesh_face_count(m1) * sizeof(uint32_t)) == 0,
          "same mesh");
    /* Cleaning is idempotent. */
    swkdd_mesh_stats s3;
    CHECK(clean(m1, SWKDD_COMPONENTS_LARGEST, &s3) == 0 && s3.faces == s1.faces &&
              s3.faces_degenerate == 0 && s3.faces_duplicate == 0 &&
              s3.vertices_unreferenced == 0 && s3.components == 1,
          "idempotent");
    swkdd_mesh_free(m1);
    swkdd_mesh_free(m2);
    swkdd_mesh_free(base);
}

static swkdd_mesh *read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    size_t got = buf ? fread(buf, 1, (size_t)n, f) : 0;
    fclose(f);
    swkdd_error err;
    memset(&err, 0, sizeof err);
    swkdd_mesh *m = got == (size_t)n
                        ? swkdd_mesh_read(buf, got, SWKDD_FORMAT_UNKNOWN, NULL, &err)
                        : NULL;
    if (!m)
        fprintf(stderr, "%s: %s\n", path, err.text);
    free(buf);
    return m;
}

/* What data/skulls/ATTRIBUTION.md says about each file. */
static void check_documented(const char *name, const swkdd_mesh_stats *s)
{
    if (strcmp(name, "odedstein_skull.obj") == 0 || strcmp(name, "odedstein_skull_low.obj") == 0 ||
        strcmp(name, "openforge_skull_c.stl") == 0 || strcmp(name, "openforge_skull_d.stl") == 0 ||
        strcmp(name, "openforge_skull_f.stl") == 0)
        CHECK(s->boundary_loops == 0 && s->components == 1 && s->nonmanifold_edges == 0,
              "%s is closed and one piece: loops %zu components %zu", name, s->boundary_loops,
              s->components);
    if (strcmp(name, "odedstein_skull.obj") == 0)
        CHECK(s->vertices == 49999, "%s: %zu vertices", name, s->vertices);
    if (strcmp(name, "openforge_skull_a.stl") == 0)
        CHECK(s->components == 3 && s->nonmanifold_edges > 0, "%s: components %zu nm %zu",
              name, s->components, s->nonmanifold_edges);
    if (strcmp(name, "openforge_skull_b.stl") == 0)
        CHECK(s->components == 11 && s->vertices == 1075, "%s: components %zu kept %zu",
              name, s->components, s->vertices);
    if (strcmp(name, "myohub_skull.stl") == 0)
        CHECK(s->components == 33 && fabs(s->kept_area_fraction - 0.16) < 0.01,
              "%s: components %zu kept fraction %g", name, s->components, s->kept_area_fraction);
    if (strcmp(name, "ct_human_skull.ply") == 0)
        CHECK(s->components == 1 && s->boundary_loops == 118, "%s: components %zu loops %zu",
              name, s->components, s->boundary_loops);
    if (strcmp(name, "openforge_skull_e.stl") == 0)
        CHECK(s->components == 9 && s->boundary_loops > 0, "%s: components %zu loops %zu",
              name, s->components, s->boundary_loops);
}

/* The counts must add up and agree with the mesh that comes out. */
static void check_sane(const char *name, swkdd_mesh *m, const swkdd_mesh_stats *s,
                       swkdd_components mode)
{
    CHECK(s->vertices_read >= s->vertices_in && s->vertices_in >= s->vertices &&
              s->faces_in >= s->faces && s->vertices > 3 && s->faces > 3,
          "%s: counts %zu %zu %zu / %zu %zu", name, s->vertices_read, s->vertices_in,
          s->vertices, s->faces_in, s->faces);
    CHECK(s->vertices == swkdd_mesh_vertex_count(m) && s->faces == swkdd_mesh_face_count(m),
          "%s: stats match the mesh", name);
    size_t left = s->faces_in - s->faces_degenerate - s->faces_duplicate;
    CHECK(mode == SWKDD_COMPONENTS_ALL ? s->faces == left : s->faces <= left,
          "%s: faces %zu of %zu left", name, s->faces, left);
    CHECK(s->components >= 1 && s->components_kept == (mode == SWKDD_COMPONENTS_ALL ? s->components : 1),
          "%s: components %zu kept %zu", name, s->components, s->components_kept);
    /* The largest piece holds most of the area, except on a skull segmented into many
     * pieces (myohub_skull.stl: 33 pieces, the largest 16 %, checked in check_documented). */
    double least = strcmp(name, "myohub_skull.stl") == 0 ? 0.1 : 0.5;
    CHECK(s->kept_area_fraction > least && s->kept_area_fraction <= 1.0 &&
              (s->components > 1 || s->kept_area_fraction == 1.0),
          "%s: kept fraction %g", name, s->kept_area_fraction);
    double area = swkdd_mesh_area(m, NULL);
    CHECK(s->area > 0 && fabs(s->area - area) <= 1e-9 * area, "%s: area %g vs %g", name,
          s->area, area);
    const double *x = swkdd_mesh_vertices(m);
    size_t outside = 0;
    for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++)
        for (int k = 0; k < 3; k++)
            outside += x[3 * i + k] < s->bbox_min[k] || x[3 * i + k] > s->bbox_max[k];
    CHECK(outside == 0 && s->bbox_min[0] < s->bbox_max[0] && s->bbox_min[1] < s->bbox_max[1] &&
              s->bbox_min[2] < s->bbox_max[2],
          "%s: bounding box", name);
    swkdd_topology t;
    CHECK(swkdd_topology_compute(m, &t, NULL) == 0 && t.vertices == s->vertices &&
              t.boundary_loops == s->boundary_loops && t.boundary_loops <= t.boundary_edges &&
              (t.boundary_edges == 0) == (t.boundary_loops == 0),
          "%s: topology agrees", name);
    swkdd_mesh_stats again;
    CHECK(clean(m, SWKDD_COMPONENTS_ALL, &again) == 0 && again.faces == s->faces &&
              again.faces_degenerate + again.faces_duplicate + again.vertices_unreferenced == 0,
          "%s: cleaning again changes nothing", name);
}

/* Every sample skull: read, clean both ways, the statistics hold together. */
static void test_sample_skulls(void)
{
    DIR *dir = opendir(check_data_dir());
    if (!dir) {
        check_skip("test_clean.samples", "%s missing: the sample skulls are not cleaned",
                   check_data_dir());
        return;
    }
    int files = 0;
    struct dirent *de;
    while ((de = readdir(dir)) != NULL) {
        const char *dot = strrchr(de->d_name, '.');
        if (!dot || swkdd_format_from_name(dot) == SWKDD_FORMAT_UNKNOWN)
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", check_data_dir(), de->d_name);
        swkdd_mesh *m = read_file(path);
        CHECK(m != NULL, "read %s", path);
        if (!m)
            continue;
        files++;
        swkdd_mesh *all = swkdd_mesh_copy(m);
        swkdd_mesh_stats s;
        CHECK(clean(m, SWKDD_COMPONENTS_LARGEST, &s) == 0, "clean %s", path);
        check_sane(de->d_name, m, &s, SWKDD_COMPONENTS_LARGEST);
        check_documented(de->d_name, &s);
        CHECK(clean(all, SWKDD_COMPONENTS_ALL, &s) == 0, "clean all %s", path);
        check_sane(de->d_name, all, &s, SWKDD_COMPONENTS_ALL);
        swkdd_mesh_free(m);
        swkdd_mesh_free(all);
    }
    closedir(dir);
    CHECK(files >= 9, "%d sample meshes found", files);
}

int main(void)
{
    test_clean_sphere_untouched();
    test_degenerate_faces();
    test_duplicate_faces();
    test_unreferenced_vertices();
    test_nonfinite_referenced();
    test_nothing_left();
    test_components();
    test_boundary_loops();
    test_pinched_boundary();
    test_nonmanifold_edges();
    test_determinism();
    test_sample_skulls();
    return check_report("test_clean");
}
