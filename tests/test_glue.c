/*
 * test_glue.c — pieces glued into one surface (core/glue.c, components = glued).
 *
 * A geodesic sphere cut along a great circle into two hemispheres whose seam vertices
 * are duplicated (two components touching with zero gap, as a segmentation splits a
 * bone) must be described like the whole sphere: one zero mode, and eigenvalues within
 * 0.5 % of the unsplit sphere's (the seam's coincident vertices are bridged at the cap
 * weight, which makes them one vertex to within ~0.05 % on this mesh; the reference is
 * the unsplit mesh's own cotan spectrum). A far piece (moved 10 radii away) is dropped, and a
 * mesh in one piece is left exactly as it was. Loose debris around a real skull is dropped
 * (test_debris).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "internal.h"
#include "mesh_io_util.h"
#include "perturb.h"

/* The sphere with every face of z-centroid > 0 given its own copies of its vertices: two
 * pieces meeting along the equator's zigzag. offset moves the upper piece up. */
static swkdd_mesh *split_sphere(const swkdd_mesh *s, double offset)
{
    size_t nv = swkdd_mesh_vertex_count(s), nf = swkdd_mesh_face_count(s);
    const double *x = swkdd_mesh_vertices(s);
    const uint32_t *f = swkdd_mesh_faces(s);
    double *xyz = malloc(6 * nv * sizeof *xyz);
    uint32_t *tri = malloc(3 * nf * sizeof *tri);
    memcpy(xyz, x, 3 * nv * sizeof *xyz);
    for (size_t v = 0; v < nv; v++) {
        xyz[3 * (nv + v)] = x[3 * v];
        xyz[3 * (nv + v) + 1] = x[3 * v + 1];
        xyz[3 * (nv + v) + 2] = x[3 * v + 2] + offset;
    }
    for (size_t t = 0; t < nf; t++) {
        double z = (x[3 * f[3 * t] + 2] + x[3 * f[3 * t + 1] + 2] + x[3 * f[3 * t + 2] + 2]) / 3;
        for (int c = 0; c < 3; c++)
            tri[3 * t + c] = f[3 * t + c] + (z > 0 ? (uint32_t)nv : 0);
    }
    swkdd_mesh *m = swkdd_mesh_new(xyz, 2 * nv, tri, nf, NULL);
    free(xyz);
    free(tri);
    return m;
}

static swkdd_descriptor *describe_k(const swkdd_mesh *m, swkdd_components mode, int k)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.k = k;
    p.components = mode;
    swkdd_error e = {0};
    swkdd_descriptor *d = swkdd_describe(m, &p, &e);
    CHECK(d != NULL, "describe: %s", e.text);
    return d;
}

static swkdd_descriptor *describe(const swkdd_mesh *m, swkdd_components mode)
{
    return describe_k(m, mode, 20);
}

/* Pieces whose edge lengths are not finite (a coordinate not finite, or differences that
 * overflow) have no gap to glue across: a mesh error, not an out-of-memory one. */
static void test_gap_not_finite(const swkdd_mesh *sphere)
{
    const double bad[] = {NAN, 1e307};
    for (int i = 0; i < 2; i++) {
        swkdd_mesh *m = split_sphere(sphere, 0.0);
        for (size_t v = 0; m && v < 3 * m->nv; v++)
            m->xyz[v] = isnan(bad[i]) ? bad[i] : m->xyz[v] * bad[i];
        swkdd_bridges b;
        swkdd_mesh_stats st;
        memset(&st, 0, sizeof st);
        swkdd_error e = {0};
        long rc = m ? swkdd_mesh_glue(m, 20, &b, &st, &e) : 0;
        CHECK(rc < 0 && e.code == SWKDD_ERR_MESH && strstr(e.text, "median edge"),
              "coordinates times %g: glue gave %ld, code %d \"%s\"", bad[i], rc, e.code, e.text);
        if (rc >= 0)
            swkdd_bridges_free(&b);
        swkdd_mesh_free(m);
    }
}

/* Debris around a real skull: 30 chips (tetrahedra of 2 % of the clayscan skull's
 * diagonal) scattered within 5 % of its surface, as a CT segmentation leaves bone chips
 * and noise; 15 of them touch it. Those held by a bridge or two are loose (glue.c,
 * mark_loose): kept, each would add a mode of its own to the spectrum (k = 100, the
 * default: the loose modes lie high). Format 4 glued them and scored 0.698 against the
 * clean skull, an impostor's score; format 5 keeps 2 well-held chips and scores 0.966. */
static void test_debris(void)
{
    swkdd_error e;
    swkdd_mesh *clean = io_read_skull("clayscan_skull.obj");
    if (!clean)
        return;
    swkdd_mesh *dirty = perturb_debris(clean, 30, 0.02, 1);
    swkdd_descriptor *a = describe_k(clean, SWKDD_COMPONENTS_GLUED, 100);
    swkdd_descriptor *b = dirty ? describe_k(dirty, SWKDD_COMPONENTS_GLUED, 100) : NULL;
    double sim = 0.0, dist;
    CHECK(a && b && swkdd_compare(a, b, SWKDD_VARIANT_DEFAULT, &dist, &sim, &e) == 0 &&
              sim > 0.9,
          "30 chips of debris: the spectrum stays the clean skull's (similarity %.3f)", sim);
    const swkdd_mesh_stats *st = b ? swkdd_descriptor_stats(b) : NULL;
    CHECK(st && st->components == 31 && st->components_kept <= 4,
          "the loose chips are dropped: %zu of %zu pieces kept (format 4: 15)",
          st ? st->components_kept : 0, st ? st->components : 0);
    swkdd_descriptor_free(a);
    swkdd_descriptor_free(b);
    swkdd_mesh_free(dirty);
    swkdd_mesh_free(clean);
}

int main(void)
{
    test_debris();
    swkdd_mesh *sphere = perturb_geodesic_sphere(20); /* 4,002 vertices */
    test_gap_not_finite(sphere);
    swkdd_mesh *split = split_sphere(sphere, 0.0), *far = split_sphere(sphere, 10.0);
    swkdd_descriptor *whole = describe(sphere, SWKDD_COMPONENTS_GLUED);
    swkdd_descriptor *glued = describe(split, SWKDD_COMPONENTS_GLUED);
    swkdd_descriptor *apart = describe(split, SWKDD_COMPONENTS_ALL);
    swkdd_descriptor *dropped = describe(far, SWKDD_COMPONENTS_GLUED);
    if (whole && glued && apart && dropped) {
        int k;
        const double *a = swkdd_descriptor_eigenvalues(whole, &k);
        const double *g = swkdd_descriptor_eigenvalues(glued, &k);
        const double *s = swkdd_descriptor_eigenvalues(apart, &k);
        const swkdd_mesh_stats *st = swkdd_descriptor_stats(glued);
        CHECK(st->components == 2 && st->components_kept == 2 && st->kept_area_fraction == 1.0,
              "both halves kept: %zu of %zu, %g", st->components_kept, st->components,
              st->kept_area_fraction);
        CHECK(fabs(g[0]) < 1e-6 && g[1] > 1.0, "one zero mode when glued (%g, %g)", g[0], g[1]);
        CHECK(fabs(s[1]) < 1e-6, "two zero modes when the halves stay apart (%g)", s[1]);
        double worst = 0.0;
        for (int i = 1; i < k; i++)
            worst = fmax(worst, fabs(g[i] - a[i]) / a[i]);
        CHECK(worst < 0.005, "glued eigenvalues within 0.5 %% of the whole sphere's (worst %.5f)",
              worst);
        const swkdd_mesh_stats *fs = swkdd_descriptor_stats(dropped);
        CHECK(fs->components == 2 && fs->components_kept == 1 &&
                  fabs(fs->kept_area_fraction - 0.5) < 0.05,
              "a far piece is dropped: kept %zu, fraction %g", fs->components_kept,
              fs->kept_area_fraction);
        double sim = 0.0, dist;
        swkdd_error e = {0};
        CHECK(swkdd_compare(whole, glued, SWKDD_VARIANT_DEFAULT, &dist, &sim, &e) == 0 &&
                  sim > 0.9,
              "the glued halves rank like the whole sphere (similarity %.4f)", sim);
        const swkdd_mesh_stats *ws = swkdd_descriptor_stats(whole);
        CHECK(ws->components == 1 && ws->components_kept == 1, "one piece stays one piece");
    }
    swkdd_descriptor_free(whole);
    swkdd_descriptor_free(glued);
    swkdd_descriptor_free(apart);
    swkdd_descriptor_free(dropped);
    swkdd_mesh_free(sphere);
    swkdd_mesh_free(split);
    swkdd_mesh_free(far);
    return check_report("test_glue");
}
