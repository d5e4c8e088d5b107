/*
 * test_holes.c — capping open borders before the spectrum (core/holes.c, holes = capped).
 *
 * On the unit icosphere (4 subdivisions, 2,562 vertices, mean edge 0.076) with the cap
 * above a plane cut away:
 * - the capped mesh is closed (no border loop), edge-manifold, consistently oriented (each
 *   directed edge once, its reverse once) and of Euler characteristic 2, and its cap's
 *   edges are of the mesh's resolution (none over 3 mean rim edges: the cone holes.c lays
 *   out keeps them under 2.5, and the fill stretches it by at most the square root of the
 *   ratio of their areas, 1.14 for the largest cut here);
 * - the fill (cap_fill.c) bulges the cap outward, towards the sphere it was cut from (its
 *   apex a tenth of the way from the plane to the pole at least; 0.13 of it measured with
 *   80 % of the sphere gone, 0.45 for a hemisphere, 0.8 for a small cap): with a quarter
 *   of the area gone (above z = 0.5) its apex rises from the cone's 0.5 to over
 *   0.75 (0.815 measured; the sphere's pole is at 1), and no cap vertex leaves the unit
 *   ball by more than 1e-3 (a thin plate does not overshoot a convex hole here); the fill
 *   of a scaled and shifted copy is the scaled and shifted fill, to 1e-9 of its coordinates'
 *   size (its energy is quadratic in the coordinates and translation-free);
 * - a flat square's border is capped in its plane (the fill continues the plane past the
 *   border, so it adds more than the square's area, where the cone added exactly it), and
 *   a cap as large as the mesh is coarsened to about half the mesh's vertex count;
 * - a sphere with six small holes gets six caps; a bow-tie (two triangles pinched at a
 *   vertex) gets one per triangle; a loop through a non-manifold edge (three triangles on
 *   one edge) and a loop the glue's bridges join (a seam) are left open; the bench's
 *   fragment of the clayscan skull (seed 2), whose cut border is pinched at a vertex, is
 *   capped whole, where format 5 left its border open;
 * - through the pipeline, a sphere with a quarter of its area cut away is described closer
 *   to the whole sphere by the spectrum with capped borders than with open ones (0.38
 *   against 1.78; the test asks for less than 0.3 times, which format 5's flat cone, 0.93,
 *   did not meet), and a closed mesh's descriptor does not change;
 * - the parameter: capped by default, named, checked, and compared (a capped and an open
 *   descriptor refuse to compare, naming holes); a descriptor JSON or stored parameters
 *   without it read as open, what everything before it computed.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "mesh_io_util.h"
#include "meshgen.h"
#include "perturb.h"
#include "param_json.h"
#include "topology.h"

static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* 1 if every directed edge of the mesh occurs once and its reverse once. */
static int closed_and_oriented(const swkdd_mesh *m)
{
    size_t n = 3 * m->nf;
    uint64_t *he = malloc(n * sizeof *he);
    for (size_t f = 0; f < m->nf; f++)
        for (int i = 0; i < 3; i++)
            he[3 * f + i] = (uint64_t)m->tri[3 * f + i] << 32 | m->tri[3 * f + (i + 1) % 3];
    qsort(he, n, sizeof *he, compare_u64);
    int ok = 1;
    for (size_t i = 0; i < n && ok; i++) {
        uint64_t rev = (he[i] & 0xffffffffu) << 32 | he[i] >> 32;
        ok = (i + 1 == n || he[i + 1] != he[i]) && bsearch(&rev, he, n, sizeof *he, compare_u64);
    }
    free(he);
    return ok;
}

static double longest_edge_from(const swkdd_mesh *m, size_t first_face)
{
    double longest = 0;
    for (size_t f = first_face; f < m->nf; f++)
        for (int i = 0; i < 3; i++) {
            const double *a = m->xyz + 3 * (size_t)m->tri[3 * f + i];
            const double *b = m->xyz + 3 * (size_t)m->tri[3 * f + (i + 1) % 3];
            longest = fmax(longest, swkdd_dist3(a, b));
        }
    return longest;
}

static void test_cap_cut_sphere(void)
{
    const double cuts[] = {0.0, 0.5, 0.9, -0.6};
    for (int i = 0; i < 4; i++) {
        swkdd_mesh *m = meshgen_cut_sphere(4, cuts[i]);
        swkdd_error e;
        swkdd_topology before, after;
        swkdd_topology_compute(m, &before, &e);
        double mean_rim = before.boundary_length / (double)before.boundary_edges;
        size_t nf0 = m->nf, capped = 0;
        CHECK(swkdd_mesh_cap_holes(m, NULL, &capped, &e) == 0 && capped == 1,
              "z > %.1f cut: one loop capped (%zu)", cuts[i], capped);
        swkdd_topology_compute(m, &after, &e);
        CHECK(before.boundary_loops == 1 && after.boundary_loops == 0 &&
                  after.nonmanifold_edges == 0 && after.euler == 2 && closed_and_oriented(m),
              "z > %.1f: closed, manifold, oriented, Euler 2 (loops %zu, euler %ld)", cuts[i],
              after.boundary_loops, after.euler);
        double longest = longest_edge_from(m, nf0);
        CHECK(longest < 3.0 * mean_rim, "z > %.1f: longest cap edge %.4f, mean rim edge %.4f",
              cuts[i], longest, mean_rim);
        swkdd_mesh_free(m);
    }
}

/* A flat unit square: its border and the surface about it are planar, so the cap lies in
 * its plane (z exactly 0: the fill of a coordinate that is 0 on every fixed vertex is 0)
 * and closes it into a flat pillow; the fill runs on past the border as the plane does
 * before it turns back, so it adds more than the square's area. A cap as large as
 * the mesh would take as many vertices as the mesh at the rim's spacing (about 1.15
 * cells^2); it is coarsened to about half the mesh's count instead. */
static void test_cap_square(int cells)
{
    swkdd_mesh *m = meshgen_grid(cells, cells);
    double area0 = swkdd_mesh_area(m, NULL);
    size_t nv0 = m->nv;
    size_t capped = 0;
    swkdd_error e;
    swkdd_topology t;
    CHECK(swkdd_mesh_cap_holes(m, NULL, &capped, &e) == 0 && capped == 1 &&
              swkdd_topology_compute(m, &t, &e) == 0 && t.boundary_loops == 0 && t.euler == 2 &&
              closed_and_oriented(m),
          "the %dx%d square's border capped: closed, oriented, Euler 2", cells, cells);
    double added = swkdd_mesh_area(m, NULL) - area0, zmax = 0;
    for (size_t v = 0; v < m->nv; v++)
        zmax = fmax(zmax, fabs(m->xyz[3 * v + 2]));
    CHECK(added > area0 && zmax == 0.0,
          "the cap is flat (|z| <= %g) and adds more than the square's area: %.6f of %.6f",
          zmax, added, area0);
    size_t cap_vertices = m->nv - nv0, spacing_would = (size_t)(1.15 * cells * cells);
    CHECK(cap_vertices <= nv0 / 2 + nv0 / 20 && cap_vertices > nv0 / 4,
          "%d cells: %zu cap vertices, at most about half the mesh's %zu (the rim's spacing "
          "would take about %zu)", cells, cap_vertices, nv0, spacing_would);
    swkdd_mesh_free(m);
}

/* The largest cap vertex's distance from the origin and the highest cap vertex's z. */
static void cap_extent(const swkdd_mesh *m, size_t first, double *rmax, double *zmax)
{
    *rmax = 0.0, *zmax = -INFINITY;
    for (size_t v = first; v < m->nv; v++) {
        const double *p = m->xyz + 3 * v;
        *rmax = fmax(*rmax, sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
        *zmax = fmax(*zmax, p[2]);
    }
}

static void test_fill_cut_sphere(void)
{
    const double cuts[] = {0.0, 0.5, 0.9, -0.6};
    for (int i = 0; i < 4; i++) {
        swkdd_mesh *m = meshgen_cut_sphere(4, cuts[i]);
        swkdd_error e;
        size_t nv0 = m->nv, capped = 0;
        double rmax = 9, zmax = -9;
        CHECK(swkdd_mesh_cap_holes(m, NULL, &capped, &e) == 0 && capped == 1, "capped: %s",
              e.text);
        cap_extent(m, nv0, &rmax, &zmax);
        CHECK(rmax < 1.0 + 1e-3 && zmax > cuts[i] + 0.1 * (1.0 - cuts[i]),
              "z > %.1f: the fill bulges towards the sphere (apex %.4f, the pole 1) and stays "
              "inside it (largest radius %.4f)", cuts[i], zmax, rmax);
        if (cuts[i] == 0.5)
            CHECK(zmax > 0.75, "a quarter cut away: the apex rises from the cone's 0.5 to %.4f",
                  zmax);
        swkdd_mesh_free(m);
    }
    /* scaled by 1000 and shifted: the fill follows */
    swkdd_mesh *a = meshgen_cut_sphere(3, 0.3), *b = meshgen_cut_sphere(3, 0.3);
    const double affine[12] = {1000, 0, 0, 0, 1000, 0, 0, 0, 1000, 5e4, -3e4, 7e3};
    swkdd_mesh_transform(b, affine);
    swkdd_error e;
    size_t ca = 0, cb = 0;
    double worst = 0.0;
    CHECK(swkdd_mesh_cap_holes(a, NULL, &ca, &e) == 0 &&
              swkdd_mesh_cap_holes(b, NULL, &cb, &e) == 0 && ca == 1 && cb == 1 &&
              a->nv == b->nv,
          "both capped alike");
    for (size_t v = 0; a->nv == b->nv && v < a->nv; v++)
        for (int d = 0; d < 3; d++)
            worst = fmax(worst, fabs(b->xyz[3 * v + d] -
                                     (1000 * a->xyz[3 * v + d] + affine[9 + d])));
    CHECK(worst < 1e-9 * 5e4, "scaled and shifted: the fill follows to %.3g (coordinates up to "
                              "5e4)", worst);
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
}

/* The bench's fragment of the clayscan skull (a quarter behind a plane gone, seed 2): its
 * cut border runs through a vertex where two fans meet. Format 5 left that loop, the whole
 * cut, open; it is capped now, and nothing of the border is left. */
static void test_pinched_fragment(void)
{
    swkdd_mesh *skull = io_read_skull("clayscan_skull.obj");
    swkdd_mesh *m = skull ? perturb_plane_cut(skull, 0.25, 2) : NULL;
    swkdd_error e;
    swkdd_mesh_stats st;
    swkdd_topology before, after;
    size_t capped = 0;
    CHECK(m && swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, &e) == 0 &&
              swkdd_topology_compute(m, &before, &e) == 0,
          "the fragment: %s", m ? e.text : "no mesh");
    CHECK(m && before.boundary_loops >= 1 && before.nonmanifold_vertices >= 1 &&
              before.nonmanifold_edges == 0,
          "its border is pinched: %zu loops, %zu pinched vertices", before.boundary_loops,
          before.nonmanifold_vertices);
    CHECK(m && swkdd_mesh_cap_holes(m, NULL, &capped, &e) == 0 && capped == before.boundary_loops &&
              swkdd_topology_compute(m, &after, &e) == 0 && after.boundary_edges == 0,
          "every loop capped (%zu of %zu), no border edge left (%zu)", capped,
          before.boundary_loops, m ? after.boundary_edges : 0);
    swkdd_mesh_free(m);
    swkdd_mesh_free(skull);
}

static void test_left_open(void)
{
    swkdd_error e;
    size_t capped = 0;
    swkdd_mesh *holes = meshgen_with_holes(3, 6);
    CHECK(swkdd_mesh_cap_holes(holes, NULL, &capped, &e) == 0 && capped == 6 &&
              closed_and_oriented(holes),
          "six small holes: six caps, closed (%zu)", capped);
    swkdd_mesh_free(holes);

    swkdd_mesh *bowtie = meshgen_bowtie();
    size_t nv = bowtie->nv, nf = bowtie->nf;
    CHECK(swkdd_mesh_cap_holes(bowtie, NULL, &capped, &e) == 0 && capped == 2 &&
              bowtie->nv > nv && bowtie->nf > nf + 2 && closed_and_oriented(bowtie),
          "a bow-tie's two loops, pinched at a vertex: each triangle capped, closed (%zu)",
          capped);
    swkdd_mesh_free(bowtie);

    /* three triangles on one edge: every loop reaches the non-manifold edge */
    static const double bv[5][3] = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0},
                                    {0.5, 0, 1}};
    static const uint32_t bf[3][3] = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    swkdd_mesh *book = swkdd_mesh_new(&bv[0][0], 5, &bf[0][0], 3, NULL);
    CHECK(book && swkdd_mesh_cap_holes(book, NULL, &capped, &e) == 0 && capped == 0 &&
              book->nv == 5 && book->nf == 3,
          "loops through a non-manifold edge: left open (%zu)", capped);
    swkdd_mesh_free(book);

    /* a seam: every rim vertex bridged to another piece (here, for the test, to itself) */
    swkdd_mesh *m = meshgen_cut_sphere(3, 0.0);
    swkdd_edges ed;
    swkdd_edges_build(m, &ed, NULL);
    uint32_t *pairs = malloc(2 * ed.ne * sizeof *pairs);
    long count = 0;
    for (size_t edge = 0; edge < ed.ne; edge++)
        if (swkdd_edge_faces(&ed, edge) == 1) {
            pairs[2 * count] = pairs[2 * count + 1] = ed.edge_v[2 * edge];
            count++;
        }
    swkdd_edges_free(&ed);
    swkdd_bridges seams = {pairs, NULL, count};
    nf = m->nf;
    CHECK(swkdd_mesh_cap_holes(m, &seams, &capped, &e) == 0 && capped == 0 && m->nf == nf,
          "a loop the glue bridges to another piece is a seam: left open (%zu)", capped);
    free(pairs);
    swkdd_mesh_free(m);
}

/* Spectrum distance of a sphere with its cap above z = 0.5 cut away (a quarter of the
 * area) to the whole sphere, with the borders open and capped. */
static void test_spectrum_of_a_cut(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    CHECK(p.holes == SWKDD_HOLES_CAPPED, "capped is the default");
    p.samples = 500;
    swkdd_mesh *whole = meshgen_icosphere(4), *cut = meshgen_cut_sphere(4, 0.5);
    swkdd_error e;
    swkdd_descriptor *w = swkdd_describe(whole, &p, &e), *capped = swkdd_describe(cut, &p, &e);
    p.holes = SWKDD_HOLES_OPEN;
    swkdd_descriptor *wo = swkdd_describe(whole, &p, &e), *open = swkdd_describe(cut, &p, &e);
    double d_capped = 9, d_open = 9, d_whole = 9;
    CHECK(w && capped && wo && open &&
              swkdd_compare(capped, w, SWKDD_VARIANT_SPECTRUM, &d_capped, NULL, &e) == 0 &&
              swkdd_compare(open, wo, SWKDD_VARIANT_SPECTRUM, &d_open, NULL, &e) == 0,
          "described and compared: %s", e.text);
    CHECK(d_capped < 0.3 * d_open, "a quarter cut away: spectrum distance %.4f capped, %.4f open",
          d_capped, d_open);
    const double *a = swkdd_descriptor_vector(w, SWKDD_VARIANT_SPECTRUM);
    const double *b = swkdd_descriptor_vector(wo, SWKDD_VARIANT_SPECTRUM);
    d_whole = w && wo ? swkdd_vector_distance(a, b, p.bins) : 9;
    CHECK(d_whole == 0.0, "a closed mesh has nothing to cap: the same spectrum (%g)", d_whole);
    CHECK(w && wo && swkdd_compare(w, wo, SWKDD_VARIANT_SPECTRUM, NULL, NULL, &e) < 0 &&
              e.code == SWKDD_ERR_MISMATCH && strstr(e.text, "holes"),
          "capped vs open refused, naming holes: %s", e.text);
    swkdd_descriptor_free(w);
    swkdd_descriptor_free(wo);
    swkdd_descriptor_free(capped);
    swkdd_descriptor_free(open);
    swkdd_mesh_free(whole);
    swkdd_mesh_free(cut);
}

static void test_parameter(void)
{
    swkdd_holes h = SWKDD_HOLES_OPEN;
    CHECK(!strcmp(swkdd_holes_name(SWKDD_HOLES_CAPPED), "capped") &&
              !strcmp(swkdd_holes_name(SWKDD_HOLES_OPEN), "open") &&
              !strcmp(swkdd_holes_name((swkdd_holes)7), "unknown") &&
              swkdd_holes_from_name("capped", &h) == 0 && h == SWKDD_HOLES_CAPPED &&
              swkdd_holes_from_name("closed", &h) < 0,
          "names");
    swkdd_params p;
    swkdd_params_init(&p);
    p.holes = (swkdd_holes)7;
    swkdd_error e;
    CHECK(swkdd_params_check(&p, &e) < 0 && strstr(e.text, "holes"), "7 refused: %s", e.text);

    param_json_check("holes", "capped", "closed", 0, "open");
}

int main(void)
{
    test_cap_cut_sphere();
    test_cap_square(20);
    test_cap_square(80);
    test_fill_cut_sphere();
    test_left_open();
    test_pinched_fragment();
    test_spectrum_of_a_cut();
    test_parameter();
    return check_report("test_holes");
}
