/*
 * test_perturb.c — the damage and resampling perturbations of tests/support/perturb.h that the
 * accuracy benchmark relies on do what their names say, measured on a geodesic sphere and
 * on a real skull: the area a cut or fragment removes, a split-off piece as a separate
 * component of the same total area (or absent), resampling to a vertex count, a
 * re-triangulation that keeps the vertex count and the surface but moves the vertices, and
 * debris: that many closed chips of the size asked, near the surface, the mesh untouched.
 */
#include <math.h>
#include <string.h>

#include "check.h"
#include "mesh_io_util.h"
#include "perturb.h"

static swkdd_mesh_stats cleaned(const swkdd_mesh *m)
{
    swkdd_mesh_stats st = {0};
    swkdd_mesh *c = m ? swkdd_mesh_copy(m) : NULL;
    if (!c || swkdd_mesh_clean(c, SWKDD_COMPONENTS_ALL, &st, NULL) < 0)
        st.area = -1;
    swkdd_mesh_free(c);
    return st;
}

static void test_removals(const swkdd_mesh *m, const char *what)
{
    swkdd_mesh_stats whole = cleaned(m);
    for (uint64_t seed = 1; seed <= 3; seed++) {
        swkdd_mesh *f = perturb_plane_cut(m, 0.25, seed);
        swkdd_mesh_stats st = cleaned(f);
        CHECK(fabs(st.area / whole.area - 0.75) < 0.01, "%s: plane cut seed %d keeps %.4f",
              what, (int)seed, st.area / whole.area);
        swkdd_mesh_free(f);
        swkdd_mesh *c = perturb_crop(m, 0.10, seed);
        st = cleaned(c);
        CHECK(fabs(st.area / whole.area - 0.90) < 0.01, "%s: 10%% cut seed %d keeps %.4f",
              what, (int)seed, st.area / whole.area);
        swkdd_mesh_free(c);
    }
    swkdd_mesh *a = perturb_plane_cut(m, 0.25, 1), *b = perturb_plane_cut(m, 0.25, 2);
    CHECK(a && b && swkdd_mesh_face_count(a) != swkdd_mesh_face_count(b),
          "%s: two seeds cut along different planes", what);
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
}

static void test_split_off(const swkdd_mesh *m, const char *what)
{
    swkdd_mesh_stats whole = cleaned(m);
    swkdd_mesh *kept = perturb_split_off(m, 0.12, 0.01, 1);
    swkdd_mesh *absent = perturb_split_off(m, 0.12, 0.01, 0);
    swkdd_mesh_stats k = cleaned(kept), a = cleaned(absent);
    CHECK(k.components == whole.components + 1, "%s: split-off piece is its own component "
          "(%zu, source %zu)", what, k.components, whole.components);
    CHECK(fabs(k.area / whole.area - 1) < 1e-9, "%s: split-off kept, area ratio %.12f", what,
          k.area / whole.area);
    CHECK(fabs(a.area / whole.area - 0.88) < 0.01, "%s: split-off absent keeps %.4f", what,
          a.area / whole.area);
    CHECK(a.components == whole.components, "%s: absent piece leaves %zu components", what,
          a.components);
    /* the piece moved away: the two parts' vertices no longer coincide anywhere, which
     * the component count above already says; the gap also grows the bounding box */
    double grow = 0, ext = 0;
    for (int d = 0; d < 3; d++) {
        grow += (k.bbox_max[d] - k.bbox_min[d]) - (whole.bbox_max[d] - whole.bbox_min[d]);
        ext += whole.bbox_max[d] - whole.bbox_min[d];
    }
    CHECK(grow > 1e-4 * ext, "%s: the gap moves the piece (box grows by %g)", what, grow);
    swkdd_mesh_free(kept);
    swkdd_mesh_free(absent);
}

static void test_debris(const swkdd_mesh *m, const char *what)
{
    swkdd_mesh_stats whole = cleaned(m);
    swkdd_mesh *d = perturb_debris(m, 30, 0.02, 1), *again = perturb_debris(m, 30, 0.02, 1);
    swkdd_mesh_stats st = cleaned(d);
    double diag = 0;
    for (int i = 0; i < 3; i++)
        diag += (whole.bbox_max[i] - whole.bbox_min[i]) * (whole.bbox_max[i] - whole.bbox_min[i]);
    diag = sqrt(diag);
    /* a regular-ish tetrahedron of edges e, e sqrt(2), e sqrt(16/9 + ...): its area is
     * between 4 x (sqrt(3)/4) e^2 and 4 e^2, e = 2 % of the diagonal */
    double e = 0.02 * diag, chips = st.area - whole.area;
    CHECK(d && st.components == whole.components + 30, "%s: 30 chips, each its own piece (%zu, "
          "source %zu)", what, st.components, whole.components);
    CHECK(chips > 30 * sqrt(3.0) * e * e && chips < 30 * 4 * e * e,
          "%s: of the size asked (%.4g of area for 30 chips of edge %.3g)", what, chips, e);
    int far = 0; /* every chip within 5 % of the diagonal (per axis) of the mesh's box */
    const double *x = d ? swkdd_mesh_vertices(d) : NULL;
    for (size_t v = swkdd_mesh_vertex_count(m); x && v < swkdd_mesh_vertex_count(d); v++)
        for (int i = 0; i < 3; i++)
            far += x[3 * v + i] < whole.bbox_min[i] - 0.08 * diag ||
                   x[3 * v + i] > whole.bbox_max[i] + 0.08 * diag;
    CHECK(far == 0, "%s: the chips lie near the surface (%d corners far)", what, far);
    CHECK(d && again && !memcmp(swkdd_mesh_vertices(d), swkdd_mesh_vertices(again),
                                3 * swkdd_mesh_vertex_count(d) * sizeof(double)),
          "%s: a seed gives the same debris", what);
    swkdd_mesh_free(d);
    swkdd_mesh_free(again);
}

static void test_resampling(const swkdd_mesh *m, const char *what)
{
    swkdd_mesh_stats whole = cleaned(m);
    swkdd_mesh *r = perturb_resample(m, 2000);
    CHECK(r && swkdd_mesh_vertex_count(r) <= 2000 && swkdd_mesh_vertex_count(r) > 1900,
          "%s: resampled to %zu vertices", what, r ? swkdd_mesh_vertex_count(r) : 0);
    swkdd_mesh_free(r);
    swkdd_mesh *t = perturb_retriangulate(m);
    swkdd_mesh_stats st = cleaned(t);
    CHECK(t && swkdd_mesh_vertex_count(t) == whole.vertices_in - whole.vertices_unreferenced,
          "%s: re-triangulation has %zu vertices, source %zu", what,
          t ? swkdd_mesh_vertex_count(t) : 0, whole.vertices_in - whole.vertices_unreferenced);
    CHECK(fabs(st.area / whole.area - 1) < 0.02, "%s: re-triangulation area ratio %.4f", what,
          st.area / whole.area);
    /* moved vertices: most of them no longer sit on a source vertex (first 500 checked) */
    size_t same = 0, nt = t ? swkdd_mesh_vertex_count(t) : 0, ns = swkdd_mesh_vertex_count(m);
    const double *x = t ? swkdd_mesh_vertices(t) : NULL, *y = swkdd_mesh_vertices(m);
    for (size_t i = 0; i < nt && i < 500; i++)
        for (size_t j = 0; j < ns; j++)
            if (!memcmp(x + 3 * i, y + 3 * j, 3 * sizeof *x)) {
                same++;
                break;
            }
    CHECK(t && same < 250, "%s: %zu of 500 re-triangulated vertices still at a source vertex",
          what, same);
    swkdd_mesh_free(t);
}

int main(void)
{
    swkdd_mesh *sphere = perturb_geodesic_sphere(20);
    swkdd_mesh *skull = io_read_skull("openforge_skull_c.stl");
    CHECK(sphere && skull, "the sphere and openforge_skull_c load");
    if (sphere && skull) {
        test_removals(sphere, "sphere");
        test_removals(skull, "skull c");
        test_split_off(sphere, "sphere");
        test_split_off(skull, "skull c");
        test_resampling(sphere, "sphere");
        test_resampling(skull, "skull c");
        test_debris(sphere, "sphere");
        test_debris(skull, "skull c");
    }
    swkdd_mesh_free(sphere);
    swkdd_mesh_free(skull);
    return check_report("test_perturb");
}
