/*
 * test_perturb_partial.c — the partial copies of tests/support/perturb_partial.h that the
 * accuracy benchmark's half skulls and extents rely on do what their names say, on a
 * geodesic sphere and a real skull: half a skull keeps half the area and is moved (same
 * area, other place), repeatable, two seeds cut differently; one end removed keeps the rest of the
 * area; the outer surface of a sphere is all of it, and of a skull most of it.
 */
#include <math.h>

#include "check.h"
#include "mesh_io_util.h"
#include "perturb_partial.h"

static double area_of(const swkdd_mesh *m)
{
    swkdd_mesh_stats st = {0};
    swkdd_mesh *c = m ? swkdd_mesh_copy(m) : NULL;
    if (!c || swkdd_mesh_clean(c, SWKDD_COMPONENTS_ALL, &st, NULL) < 0)
        st.area = -1;
    swkdd_mesh_free(c);
    return st.area;
}

static double first_x(const swkdd_mesh *m)
{
    return m && swkdd_mesh_vertex_count(m) ? swkdd_mesh_vertices(m)[0] : NAN;
}

static void test_half(const swkdd_mesh *m, const char *what, int symmetric)
{
    double whole = area_of(m);
    for (uint64_t seed = 1; seed <= 3; seed++) {
        swkdd_mesh *h = perturb_half_fragment(m, seed), *cut = perturb_plane_cut(m, 0.5, seed);
        double a = area_of(h);
        CHECK(fabs(a / whole - 0.5) < 0.01, "%s: half seed %d keeps %.4f", what, (int)seed,
              a / whole);
        CHECK(cut && h && fabs(area_of(cut) - a) < 1e-6 * whole && first_x(cut) != first_x(h),
              "%s: half seed %d is the plane cut, moved", what, (int)seed);
        swkdd_mesh *again = perturb_half_fragment(m, seed);
        CHECK(again && first_x(again) == first_x(h), "%s: half seed %d is repeatable", what,
              (int)seed);
        swkdd_mesh_free(h);
        swkdd_mesh_free(cut);
        swkdd_mesh_free(again);
    }
    if (!symmetric) { /* a sphere's halves all have the same faces, counted */
        swkdd_mesh *a = perturb_half_fragment(m, 1), *b = perturb_half_fragment(m, 2);
        CHECK(a && b && swkdd_mesh_face_count(a) != swkdd_mesh_face_count(b),
              "%s: two seeds cut along different planes", what);
        swkdd_mesh_free(a);
        swkdd_mesh_free(b);
    }
}

static void test_extents(const swkdd_mesh *m, const char *what, double outer_least)
{
    double whole = area_of(m);
    swkdd_mesh *end = perturb_extent_end(m, 0.25), *outer = perturb_extent_outer(m, 0.10);
    double e = area_of(end) / whole, o = area_of(outer) / whole;
    CHECK(fabs(e - 0.75) < 0.01, "%s: one end removed keeps %.4f of the area", what, e);
    CHECK(o >= outer_least && o <= 1.0 + 1e-12, "%s: the outer surface keeps %.4f (>= %.2f)",
          what, o, outer_least);
    printf("  %s: end-less %.3f, outer %.3f of the area\n", what, e, o);
    swkdd_mesh_free(end);
    swkdd_mesh_free(outer);
}

int main(void)
{
    swkdd_mesh *sphere = perturb_geodesic_sphere(20);
    swkdd_mesh *skull = io_read_skull("openforge_skull_c.stl");
    CHECK(sphere && skull, "the sphere and openforge_skull_c load");
    if (sphere && skull) {
        test_half(sphere, "sphere", 1);
        test_half(skull, "skull c", 0);
        test_extents(sphere, "sphere", 1.0); /* a sphere has no inside to remove */
        test_extents(skull, "skull c", 0.5);
    }
    swkdd_mesh_free(sphere);
    swkdd_mesh_free(skull);
    return check_report("test_perturb_partial");
}
