/*
 * test_simplify.c — swkdd_mesh_simplify: quadric edge collapse keeps shape and topology.
 *
 * Spheres must stay spheres (radius, area, outward normals, Euler characteristic),
 * borders must stay where they were, non-manifold places must be left alone, the face
 * budget must be met, and the result must be the same on every run. The sample skull is
 * decimated to 25 % as the accuracy benchmark does.
 */
#include "check.h"
#include "internal.h"
#include "meshgen.h"
#include "topology.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    double rmin, rmax;   /* distance of the vertices from the origin */
    double qmin;         /* worst triangle quality (1 = equilateral) */
    size_t inward;       /* faces whose normal points towards the origin */
    size_t degenerate;   /* faces with (numerically) zero area */
} shape;

static shape shape_of(const swkdd_mesh *m)
{
    shape s = {1e300, 0, 1, 0, 0};
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *t = swkdd_mesh_faces(m);
    for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++) {
        double r = sqrt(x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]);
        s.rmin = r < s.rmin ? r : s.rmin;
        s.rmax = r > s.rmax ? r : s.rmax;
    }
    for (size_t f = 0; f < swkdd_mesh_face_count(m); f++) {
        const double *a = x + 3 * t[3 * f], *b = x + 3 * t[3 * f + 1], *c = x + 3 * t[3 * f + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double w[3] = {c[0] - b[0], c[1] - b[1], c[2] - b[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                       u[0] * v[1] - u[1] * v[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        double l2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2] + v[0] * v[0] + v[1] * v[1] +
                    v[2] * v[2] + w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        double q = 2 * sqrt(3.0) * len / l2;
        s.qmin = q < s.qmin ? q : s.qmin;
        s.degenerate += len < 1e-14 * l2;
        double cen[3] = {a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]};
        s.inward += n[0] * cen[0] + n[1] * cen[1] + n[2] * cen[2] <= 0;
    }
    return s;
}

static swkdd_topology topology_of(const swkdd_mesh *m)
{
    swkdd_topology t;
    memset(&t, 0, sizeof t);
    CHECK(swkdd_topology_compute(m, &t, NULL) == 0, "topology");
    return t;
}

static int simplify(swkdd_mesh *m, size_t target)
{
    swkdd_error err;
    memset(&err, 0, sizeof err);
    int rc = swkdd_mesh_simplify(m, target, &err);
    if (rc < 0)
        fprintf(stderr, "simplify failed: %s\n", err.text);
    return rc;
}

static void test_sphere_quarter(void)
{
    swkdd_mesh *m = meshgen_icosphere(4); /* 5120 faces */
    double area0 = swkdd_mesh_area(m, NULL);
    size_t target = swkdd_mesh_face_count(m) / 4;
    CHECK(simplify(m, target) == 0, "simplify");
    size_t nf = swkdd_mesh_face_count(m);
    CHECK(nf <= target && nf + 2 >= target, "faces %zu for target %zu", nf, target);
    shape s = shape_of(m);
    CHECK(s.rmin > 0.995 && s.rmax < 1.02, "radius in [%g, %g]", s.rmin, s.rmax);
    double area = swkdd_mesh_area(m, NULL);
    CHECK(fabs(area / area0 - 1) < 0.02, "area %g vs %g", area, area0);
    CHECK(s.inward == 0 && s.degenerate == 0, "flipped %zu degenerate %zu", s.inward,
          s.degenerate);
    CHECK(s.qmin > 0.2, "worst triangle quality %g", s.qmin);
    swkdd_topology t = topology_of(m);
    CHECK(t.euler == 2 && t.boundary_edges == 0 && t.nonmanifold_edges == 0 &&
              t.nonmanifold_vertices == 0 && t.components == 1,
          "euler %ld boundary %zu nm %zu/%zu comps %zu", t.euler, t.boundary_edges,
          t.nonmanifold_edges, t.nonmanifold_vertices, t.components);
    CHECK(t.vertices == swkdd_mesh_vertex_count(m), "no unused vertices left");
    swkdd_mesh_free(m);
}

/* Down to 6.5 % of a noisy sphere, as the accuracy benchmark's deepest level. */
static void test_noisy_sphere_deep(void)
{
    swkdd_mesh *m = meshgen_icosphere(5);
    meshgen_jitter(m, 0.003, 99);
    double area0 = swkdd_mesh_area(m, NULL);
    size_t target = (size_t)(0.065 * (double)swkdd_mesh_face_count(m));
    CHECK(simplify(m, target) == 0, "simplify");
    CHECK(swkdd_mesh_face_count(m) <= target, "faces %zu", swkdd_mesh_face_count(m));
    shape s = shape_of(m);
    CHECK(s.rmin > 0.98 && s.rmax < 1.02, "radius in [%g, %g]", s.rmin, s.rmax);
    CHECK(fabs(swkdd_mesh_area(m, NULL) / area0 - 1) < 0.02, "area");
    CHECK(s.inward == 0 && s.qmin > 0.1, "flipped %zu quality %g", s.inward, s.qmin);
    CHECK(topology_of(m).euler == 2, "euler");
    swkdd_mesh_free(m);
}

static void test_torus_genus(void)
{
    swkdd_mesh *m = meshgen_torus(80, 40, 2.0, 0.6);
    CHECK(simplify(m, 600) == 0, "simplify");
    swkdd_topology t = topology_of(m);
    CHECK(t.euler == 0 && t.boundary_edges == 0 && t.nonmanifold_edges == 0 &&
              swkdd_mesh_face_count(m) <= 600,
          "torus euler %ld faces %zu", t.euler, swkdd_mesh_face_count(m));
    /* Every vertex stays near the tube surface. */
    const double *x = swkdd_mesh_vertices(m);
    double worst = 0;
    for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++) {
        double rho = sqrt(x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1]) - 2.0;
        double d = fabs(sqrt(rho * rho + x[3 * i + 2] * x[3 * i + 2]) - 0.6);
        worst = d > worst ? d : worst;
    }
    CHECK(worst < 0.03, "distance from the tube %g", worst);
    swkdd_mesh_free(m);
}

/* Is p one of the n points of xyz (to rounding)? */
static int is_original(const double *p, const double *xyz, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (fabs(p[0] - xyz[3 * i]) < 1e-12 && fabs(p[1] - xyz[3 * i + 1]) < 1e-12 &&
            fabs(p[2] - xyz[3 * i + 2]) < 1e-12)
            return 1;
    return 0;
}

static int on(double x, double v) { return fabs(x - v) < 1e-12; }

static void test_grid_boundary_kept(void)
{
    swkdd_mesh *m = meshgen_grid(30, 30), *orig = swkdd_mesh_copy(m);
    CHECK(simplify(m, 450) == 0, "simplify");
    CHECK(swkdd_mesh_face_count(m) <= 450, "faces %zu", swkdd_mesh_face_count(m));
    swkdd_topology t = topology_of(m);
    CHECK(t.boundary_loops == 1 && t.euler == 1, "loops %zu euler %ld", t.boundary_loops,
          t.euler);
    CHECK(fabs(swkdd_mesh_area(m, NULL) - 1.0) < 1e-9, "area %.15g", swkdd_mesh_area(m, NULL));
    const double *x = swkdd_mesh_vertices(m);
    size_t moved = 0, off_plane = 0, corners = 0, off_border = 0;
    swkdd_edges e;
    CHECK(swkdd_edges_build(m, &e, NULL) == 0, "edges");
    for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++) {
        const double *p = x + 3 * i;
        moved += !is_original(p, swkdd_mesh_vertices(orig), swkdd_mesh_vertex_count(orig));
        off_plane += !on(p[2], 0);
        corners += (on(p[0], 0) || on(p[0], 1)) && (on(p[1], 0) || on(p[1], 1));
    }
    for (size_t k = 0; k < e.ne; k++) /* boundary edges run along the square's sides */
        if (swkdd_edge_faces(&e, k) == 1) {
            const double *p = x + 3 * e.edge_v[2 * k], *q = x + 3 * e.edge_v[2 * k + 1];
            off_border += !((on(p[0], 0) && on(q[0], 0)) || (on(p[0], 1) && on(q[0], 1)) ||
                            (on(p[1], 0) && on(q[1], 0)) || (on(p[1], 1) && on(q[1], 1)));
        }
    swkdd_edges_free(&e);
    CHECK(moved == 0, "%zu vertices left the original points", moved);
    CHECK(off_plane == 0 && corners == 4, "off plane %zu corners %zu", off_plane, corners);
    CHECK(off_border == 0, "%zu boundary edges cut a corner", off_border);
    shape s = shape_of(m);
    CHECK(s.degenerate == 0, "degenerate faces");
    const uint32_t *tri = swkdd_mesh_faces(m); /* all normals still +z */
    size_t down = 0;
    for (size_t f = 0; f < swkdd_mesh_face_count(m); f++) {
        const double *a = x + 3 * tri[3 * f], *b = x + 3 * tri[3 * f + 1], *c = x + 3 * tri[3 * f + 2];
        down += (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0;
    }
    CHECK(down == 0, "%zu faces flipped", down);
    swkdd_mesh_free(m);
    swkdd_mesh_free(orig);
}

/* Largest distance from the result's boundary vertices to the original boundary. */
static double boundary_drift(const swkdd_mesh *m, const swkdd_mesh *orig)
{
    swkdd_edges e, o;
    swkdd_edges_build(m, &e, NULL);
    swkdd_edges_build(orig, &o, NULL);
    double worst = 0;
    for (size_t k = 0; k < e.ne; k++) {
        if (swkdd_edge_faces(&e, k) != 1)
            continue;
        const double *p = m->xyz + 3 * e.edge_v[2 * k];
        double best = 1e300;
        for (size_t j = 0; j < o.ne; j++) {
            if (swkdd_edge_faces(&o, j) != 1)
                continue;
            const double *a = orig->xyz + 3 * o.edge_v[2 * j], *b = orig->xyz + 3 * o.edge_v[2 * j + 1];
            double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
            double tt = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            tt = tt < 0 ? 0 : tt > 1 ? 1 : tt;
            double r[3] = {w[0] - tt * d[0], w[1] - tt * d[1], w[2] - tt * d[2]};
            double dist = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            best = dist < best ? dist : best;
        }
        worst = best > worst ? best : worst;
    }
    swkdd_edges_free(&e);
    swkdd_edges_free(&o);
    return worst;
}

static void test_holes_kept(void)
{
    swkdd_mesh *m = meshgen_with_holes(4, 3), *orig = swkdd_mesh_copy(m);
    CHECK(simplify(m, swkdd_mesh_face_count(m) / 4) == 0, "simplify");
    swkdd_topology t = topology_of(m);
    CHECK(t.boundary_loops == 3 && t.euler == -1 && t.nonmanifold_vertices == 0,
          "loops %zu euler %ld", t.boundary_loops, t.euler);
    /* The quadrics of the faces lift the rim a little off the curved surface (as they
     * do inner vertices); it must not move by more than a tenth of an edge. */
    double drift = boundary_drift(m, orig);
    CHECK(drift < 0.1 * 0.0614, "boundary moved by %g (edges 0.0614)", drift);
    shape s = shape_of(m);
    CHECK(s.inward == 0 && s.rmin > 0.99 && s.rmax < 1.02, "shape");
    swkdd_mesh_free(m);
    swkdd_mesh_free(orig);

    /* Far past what the holes allow: they must still not close. */
    m = meshgen_with_holes(3, 12);
    CHECK(simplify(m, 0) == 0, "simplify to nothing");
    t = topology_of(m);
    CHECK(t.boundary_loops == 12 && t.euler == 2 - 12 && t.nonmanifold_edges == 0 &&
              t.nonmanifold_vertices == 0,
          "12 holes: loops %zu euler %ld nm %zu/%zu", t.boundary_loops, t.euler,
          t.nonmanifold_edges, t.nonmanifold_vertices);
    swkdd_mesh_free(m);
}

/* As far as it goes: a closed sphere ends as a valid closed surface (a tetrahedron at
 * the very least), never a collapsed one. */
static void test_to_the_end(void)
{
    swkdd_mesh *m = meshgen_icosphere(2);
    CHECK(simplify(m, 0) == 0, "simplify");
    swkdd_topology t = topology_of(m);
    CHECK(swkdd_mesh_face_count(m) >= 4 && t.euler == 2 && t.boundary_edges == 0 &&
              t.nonmanifold_edges == 0,
          "faces %zu euler %ld", swkdd_mesh_face_count(m), t.euler);
    CHECK(shape_of(m).inward == 0, "no inside-out faces");
    swkdd_mesh_free(m);

    /* A disc stays a disc, however far it is pushed. */
    swkdd_mesh *g = meshgen_grid(8, 8);
    CHECK(simplify(g, 0) == 0, "grid to the end");
    t = topology_of(g);
    CHECK(swkdd_mesh_face_count(g) >= 1 && t.boundary_loops == 1 && t.euler == 1 &&
              shape_of(g).degenerate == 0,
          "grid end: faces %zu loops %zu", swkdd_mesh_face_count(g), t.boundary_loops);
    swkdd_mesh_free(g);
}

static void test_vertex_budget(void)
{
    swkdd_mesh *m = meshgen_icosphere(4); /* 2562 vertices */
    swkdd_error err;
    CHECK(swkdd_mesh_simplify_to_vertices(m, 500, &err) == 0, "to 500 vertices");
    CHECK(swkdd_mesh_vertex_count(m) == 500, "vertices %zu", swkdd_mesh_vertex_count(m));
    CHECK(swkdd_mesh_face_count(m) == 2 * 500 - 4, "faces %zu (F = 2V - 4 on a sphere)",
          swkdd_mesh_face_count(m));
    size_t nf = swkdd_mesh_face_count(m);
    CHECK(swkdd_mesh_simplify(m, nf + 10, &err) == 0 && swkdd_mesh_face_count(m) == nf,
          "a target above the face count changes nothing");
    CHECK(swkdd_mesh_simplify_to_vertices(m, 600, &err) == 0 &&
              swkdd_mesh_vertex_count(m) == 500,
          "a budget above the vertex count changes nothing");
    swkdd_mesh_free(m);
}

/* Non-manifold edges and vertices are left as they are. */
static void test_nonmanifold_left_alone(void)
{
    swkdd_mesh *sp = meshgen_icosphere(3);
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    meshgen_append(&b, sp);
    const uint32_t *t = swkdd_mesh_faces(sp);
    uint32_t tip = meshgen_vertex(&b, 2, 0, 0);
    meshgen_face(&b, t[0], t[1], tip); /* a fin: edge (t0, t1) gets three faces */
    /* A second sphere, the first mirrored through vertex t0: they touch only there, so
     * t0 becomes a bow-tie vertex (two fans). */
    const double *x = swkdd_mesh_vertices(sp), *p = x + 3 * (size_t)t[0];
    uint32_t base = (uint32_t)b.nv;
    for (size_t i = 0; i < swkdd_mesh_vertex_count(sp); i++)
        meshgen_vertex(&b, 2 * p[0] - x[3 * i], 2 * p[1] - x[3 * i + 1], 2 * p[2] - x[3 * i + 2]);
    for (size_t f = 0; f < swkdd_mesh_face_count(sp); f++) {
        uint32_t v[3];
        for (int j = 0; j < 3; j++)
            v[j] = t[3 * f + j] == t[0] ? t[0] : base + t[3 * f + j];
        meshgen_face(&b, v[0], v[2], v[1]); /* mirrored: reverse to stay outward */
    }
    swkdd_mesh *m = meshgen_finish(&b);
    swkdd_topology before = topology_of(m);
    CHECK(simplify(m, swkdd_mesh_face_count(m) / 4) == 0, "simplify");
    swkdd_topology after = topology_of(m);
    CHECK(before.nonmanifold_edges == 1 && after.nonmanifold_edges == 1, "nm edges %zu -> %zu",
          before.nonmanifold_edges, after.nonmanifold_edges);
    CHECK(before.nonmanifold_vertices >= 1 &&
              after.nonmanifold_vertices == before.nonmanifold_vertices,
          "nm vertices %zu -> %zu", before.nonmanifold_vertices, after.nonmanifold_vertices);
    CHECK(after.euler == before.euler && after.components == before.components, "euler %ld -> %ld",
          before.euler, after.euler);
    CHECK(swkdd_mesh_face_count(m) < 900, "still simplified: %zu faces", swkdd_mesh_face_count(m));
    swkdd_mesh_free(m);
    swkdd_mesh_free(sp);
}

static void test_determinism_and_errors(void)
{
    swkdd_mesh *a = meshgen_icosphere(4);
    meshgen_jitter(a, 0.01, 5);
    swkdd_mesh *b = swkdd_mesh_copy(a);
    CHECK(simplify(a, 700) == 0 && simplify(b, 700) == 0, "simplify twice");
    CHECK(swkdd_mesh_vertex_count(a) == swkdd_mesh_vertex_count(b) &&
              swkdd_mesh_face_count(a) == swkdd_mesh_face_count(b) &&
              memcmp(swkdd_mesh_vertices(a), swkdd_mesh_vertices(b),
                     3 * swkdd_mesh_vertex_count(a) * sizeof(double)) == 0 &&
              memcmp(swkdd_mesh_faces(a), swkdd_mesh_faces(b),
                     3 * swkdd_mesh_face_count(a) * sizeof(uint32_t)) == 0,
          "bit-identical results");
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);

    swkdd_mesh *m = meshgen_icosphere(2);
    ((double *)swkdd_mesh_vertices(m))[3 * 5] = NAN;
    swkdd_error err;
    memset(&err, 0, sizeof err);
    CHECK(swkdd_mesh_simplify(m, 10, &err) < 0 && err.code == SWKDD_ERR_MESH, "NaN refused");
    CHECK(swkdd_mesh_face_count(m) == 320, "mesh untouched");
    swkdd_mesh_free(m);
    CHECK(swkdd_mesh_simplify(NULL, 10, &err) < 0 && err.code == SWKDD_ERR_USAGE, "NULL mesh");
}

/* A double cone of 20,000 triangles around each of two apices: hubs of that valence are
 * frozen, the rim still simplifies, and (the point) it finishes in moments rather than
 * walking 20,000 faces at every collapse next to an apex. */
static void test_hub_vertices(void)
{
    const int n = 20000;
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    for (int i = 0; i < n; i++)
        meshgen_vertex(&b, cos(2 * M_PI * i / n), sin(2 * M_PI * i / n), 0);
    uint32_t top = meshgen_vertex(&b, 0, 0, 1), bottom = meshgen_vertex(&b, 0, 0, -1);
    for (uint32_t i = 0; i < (uint32_t)n; i++) {
        uint32_t j = (i + 1) % (uint32_t)n;
        meshgen_face(&b, top, i, j);
        meshgen_face(&b, bottom, j, i);
    }
    swkdd_mesh *m = meshgen_finish(&b);
    CHECK(simplify(m, 1000) == 0, "simplify");
    swkdd_topology t = topology_of(m);
    CHECK(t.euler == 2 && t.boundary_edges == 0 && t.nonmanifold_edges == 0, "euler %ld",
          t.euler);
    CHECK(swkdd_mesh_face_count(m) < 2 * (size_t)n, "the rim simplified: %zu faces",
          swkdd_mesh_face_count(m));
    CHECK(shape_of(m).inward == 0, "no inside-out faces");
    swkdd_mesh_free(m);
}

/* Above 250,000 faces the first collapses are chosen by multiple choice: the result must
 * be as good and as deterministic as the greedy one. */
static void test_large_mesh_path(void)
{
    swkdd_mesh *a = meshgen_icosphere(7); /* 327,680 faces */
    meshgen_jitter(a, 0.0005, 11);
    swkdd_mesh *b = swkdd_mesh_copy(a);
    double area0 = swkdd_mesh_area(a, NULL);
    CHECK(simplify(a, 20000) == 0 && simplify(b, 20000) == 0, "simplify twice");
    CHECK(swkdd_mesh_face_count(a) <= 20000 && swkdd_mesh_face_count(a) >= 19998, "faces %zu",
          swkdd_mesh_face_count(a));
    shape s = shape_of(a);
    CHECK(s.rmin > 0.998 && s.rmax < 1.002, "radius in [%g, %g]", s.rmin, s.rmax);
    CHECK(fabs(swkdd_mesh_area(a, NULL) / area0 - 1) < 0.01, "area");
    CHECK(s.inward == 0 && s.degenerate == 0 && s.qmin > 0.1, "flipped %zu quality %g",
          s.inward, s.qmin);
    swkdd_topology t = topology_of(a);
    CHECK(t.euler == 2 && t.nonmanifold_edges == 0 && t.nonmanifold_vertices == 0, "euler %ld",
          t.euler);
    CHECK(swkdd_mesh_vertex_count(a) == swkdd_mesh_vertex_count(b) &&
              memcmp(swkdd_mesh_vertices(a), swkdd_mesh_vertices(b),
                     3 * swkdd_mesh_vertex_count(a) * sizeof(double)) == 0 &&
              memcmp(swkdd_mesh_faces(a), swkdd_mesh_faces(b),
                     3 * swkdd_mesh_face_count(a) * sizeof(uint32_t)) == 0,
          "bit-identical results");
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
}

/* Reads a file of the sample data; NULL (and a note) if it is not there. */
static swkdd_mesh *read_sample(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        check_skip("test_simplify.samples", "%s not found", path);
        return NULL;
    }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    size_t got = buf ? fread(buf, 1, (size_t)n, f) : 0;
    fclose(f);
    swkdd_error err;
    swkdd_mesh *m = got == (size_t)n ? swkdd_mesh_read(buf, got, SWKDD_FORMAT_UNKNOWN, NULL, &err)
                                     : NULL;
    free(buf);
    CHECK(m != NULL, "read %s", path);
    return m;
}

static void test_skull_quarter(void)
{
    swkdd_mesh *m = read_sample("odedstein_skull.obj");
    if (!m)
        return;
    swkdd_mesh_stats st;
    swkdd_error err;
    CHECK(swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &st, &err) == 0, "clean skull");
    swkdd_topology t0 = topology_of(m);
    double area0 = swkdd_mesh_area(m, NULL);
    size_t target = swkdd_mesh_face_count(m) / 4;
    CHECK(simplify(m, target) == 0, "simplify skull");
    size_t nf = swkdd_mesh_face_count(m);
    CHECK(nf <= target && nf + 2 >= target, "faces %zu target %zu", nf, target);
    double area = swkdd_mesh_area(m, NULL);
    CHECK(fabs(area / area0 - 1) < 0.01, "area %g -> %g", area0, area);
    swkdd_topology t = topology_of(m);
    CHECK(t0.boundary_edges == 0 && t.boundary_edges == 0, "closed stays closed");
    CHECK(t.euler == t0.euler && t.nonmanifold_edges == 0 && t.nonmanifold_vertices == 0,
          "euler %ld -> %ld", t0.euler, t.euler);
    CHECK(shape_of(m).degenerate == 0 && shape_of(m).qmin > 0.05, "quality %g",
          shape_of(m).qmin);
    swkdd_mesh_free(m);
}

int main(void)
{
    test_sphere_quarter();
    test_noisy_sphere_deep();
    test_torus_genus();
    test_grid_boundary_kept();
    test_holes_kept();
    test_to_the_end();
    test_vertex_budget();
    test_nonmanifold_left_alone();
    test_determinism_and_errors();
    test_large_mesh_path();
    test_hub_vertices();
    test_skull_quarter();
    return check_report("test_simplify");
}
