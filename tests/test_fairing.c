/*
 * test_fairing.c — implicit fairing before the spectrum (core/fairing.c, fairing = implicit).
 *
 * On icospheres scaled to area 1 (radius 0.282):
 * - one fairing step keeps the mass-weighted centroid (M of the mesh before the step) to
 *   1e-12, since 1'L = 0: the flow moves no mass (4 subdivisions, 2,562 vertices);
 * - a sphere only shrinks under the mean-curvature flow: scaled back to area 1, every vertex
 *   stays within 1e-3 of the exact sphere's radius (measured 1.7e-4);
 * - vertex noise of 0.5 mean edge (5 subdivisions, 10,242 vertices): the spread of the radii
 *   falls to under a half (2.8e-3 -> 1.05e-3; on 2,562 vertices, 25 per mode read, the
 *   filter cannot part noise from shape as well: 5.7e-3 -> 3.8e-3);
 * - a turned and shifted (by 11 radii) noisy sphere is faired into the turned and shifted
 *   faired sphere, to 1e-12: the solve's steps and its stopping point do not depend on the
 *   mesh's orientation or place;
 * - through the pipeline, that sphere with noise of 1.0 mean edge is described closer to
 *   the clean sphere by the spectrum with fairing than without (0.125 against 0.494; the
 *   test asks for under half), and fairing leaves the clean sphere's own spectrum where it
 *   is (under 0.06, a tenth of what separates different skulls; measured 0.0000: a sphere
 *   only shrinks);
 * - slivers: an icosphere with a third of its faces split by a vertex 1e-6 or 1e-9 (in
 *   barycentric terms) from an edge is faired and still the sphere (within 1e-3); the
 *   clayscan skull split so is described (CG does not converge on it, the Cholesky
 *   fallback solves it; before the fallback the describe failed) and its spectrum is 0.866
 *   like the clean skull's (the test asks over 0.8);
 * - the parameter: implicit by default, named, checked, compared (a faired and an unfaired
 *   descriptor refuse to compare, naming fairing); a descriptor JSON or stored parameters
 *   without it read as none, what everything before it computed.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "mesh_io_util.h"
#include "internal.h"
#include "meshgen.h"
#include "param_json.h"
#include "perturb.h"

static void scale_to_area_1(swkdd_mesh *m)
{
    double s = 1.0 / sqrt(swkdd_mesh_area(m, NULL));
    for (size_t i = 0; i < 3 * m->nv; i++)
        m->xyz[i] *= s;
}

/* The mass-weighted centroid with the mesh's lumped mass; 0 or -1. */
static int centroid(const swkdd_mesh *m, double c[3])
{
    swkdd_csc L = {0};
    double *mass = malloc(m->nv * sizeof *mass), total = 0;
    swkdd_error e;
    int rc = swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, &e);
    for (int d = 0; d < 3; d++)
        c[d] = 0;
    for (size_t i = 0; rc == 0 && i < m->nv; i++) {
        total += mass[i];
        for (int d = 0; d < 3; d++)
            c[d] += mass[i] * m->xyz[3 * i + d];
    }
    for (int d = 0; d < 3; d++)
        c[d] /= total;
    swkdd_csc_free(&L);
    free(mass);
    return rc;
}

/* The mean and the standard deviation of the vertices' distances from the origin. */
static void radii(const swkdd_mesh *m, double *mean, double *spread)
{
    double s = 0, s2 = 0;
    for (size_t i = 0; i < m->nv; i++) {
        const double *x = m->xyz + 3 * i;
        double r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        s += r;
        s2 += r * r;
    }
    *mean = s / (double)m->nv;
    *spread = sqrt(fmax(0.0, s2 / (double)m->nv - *mean * *mean));
}

static void test_sphere(void)
{
    swkdd_mesh *m = meshgen_icosphere(4);
    scale_to_area_1(m);
    double before[3], after[3], r0, spread0, r1, spread1;
    CHECK(centroid(m, before) == 0, "centroid");
    radii(m, &r0, &spread0);
    swkdd_error e;
    CHECK(swkdd_mesh_fair(m, SWKDD_LAPLACIAN_COTAN, 100, m->nf, &e) == 0, "faired: %s", e.text);
    CHECK(centroid(m, after) == 0, "centroid after");
    double moved = 0;
    for (int d = 0; d < 3; d++)
        moved = fmax(moved, fabs(before[d] - after[d]));
    CHECK(moved < 1e-12, "the mass-weighted centroid stays (moved %.3g)", moved);
    radii(m, &r1, &spread1);
    CHECK(r1 < r0, "the sphere shrinks (radius %.6f -> %.6f)", r0, r1);
    scale_to_area_1(m);
    double worst = 0, r = 1.0 / sqrt(4.0 * M_PI);
    for (size_t i = 0; i < m->nv; i++) {
        const double *x = m->xyz + 3 * i;
        worst = fmax(worst, fabs(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) - r));
    }
    CHECK(worst < 1e-3, "and back at area 1 it is the sphere: worst radial error %.2e (radius "
                        "%.4f)", worst, r);
    swkdd_mesh_free(m);
}

static void test_noise(void)
{
    swkdd_mesh *clean = meshgen_icosphere(5);
    swkdd_mesh *m = perturb_noise(clean, 0.5, 1);
    scale_to_area_1(m);
    double r0, spread0, r1, spread1;
    radii(m, &r0, &spread0);
    swkdd_error e;
    CHECK(swkdd_mesh_fair(m, SWKDD_LAPLACIAN_COTAN, 100, m->nf, &e) == 0, "faired: %s", e.text);
    scale_to_area_1(m);
    radii(m, &r1, &spread1);
    CHECK(spread1 < spread0 / 2, "noise of 0.5 mean edge: the radii spread %.2e before, %.2e "
                                 "after", spread0, spread1);
    swkdd_mesh_free(m);
    swkdd_mesh_free(clean);
}

/* m with every third face split in three by a vertex eps (in barycentric terms) from its
 * first edge: two slivers and a half each, the surface itself unchanged. */
static swkdd_mesh *with_slivers(const swkdd_mesh *m, double eps)
{
    meshgen_buf b = {0};
    for (size_t i = 0; i < m->nv; i++)
        meshgen_vertex(&b, m->xyz[3 * i], m->xyz[3 * i + 1], m->xyz[3 * i + 2]);
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        if (f % 3) {
            meshgen_face(&b, t[0], t[1], t[2]);
            continue;
        }
        double w[3] = {0.5 - eps, 0.5 - eps, 2.0 * eps}, x[3] = {0, 0, 0};
        for (int c = 0; c < 3; c++)
            for (int d = 0; d < 3; d++)
                x[d] += w[c] * m->xyz[3 * t[c] + d];
        uint32_t n = meshgen_vertex(&b, x[0], x[1], x[2]);
        meshgen_face(&b, t[0], t[1], n);
        meshgen_face(&b, t[1], t[2], n);
        meshgen_face(&b, t[2], t[0], n);
    }
    return meshgen_finish(&b);
}

/* Slivers (marching cubes and STL exports leave them by the thousand) make M + t L so ill
 * conditioned that the diagonally preconditioned CG does not converge: before the Cholesky
 * fallback, such a mesh could not be described at all. Faired, it is still the sphere. */
static void test_slivers(void)
{
    swkdd_mesh *sphere = meshgen_icosphere(4);
    for (int i = 0; i < 2; i++) {
        double eps = i ? 1e-9 : 1e-6;
        swkdd_mesh *m = with_slivers(sphere, eps);
        scale_to_area_1(m);
        swkdd_error e;
        CHECK(swkdd_mesh_fair(m, SWKDD_LAPLACIAN_COTAN, 100, m->nf, &e) == 0,
              "%zu faces, a third split by a vertex %.0e from an edge: faired (%s)", m->nf,
              eps, e.text);
        scale_to_area_1(m);
        double worst = 0, r = 1.0 / sqrt(4.0 * M_PI);
        for (size_t v = 0; v < m->nv; v++) {
            const double *x = m->xyz + 3 * v;
            worst = fmax(worst, fabs(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) - r));
        }
        CHECK(worst < 1e-3, "and still the sphere: worst radial error %.2e", worst);
        swkdd_mesh_free(m);
    }
    swkdd_mesh_free(sphere);
}

/* A real skull (clayscan, 3,814 vertices, under the budget: described as it is) with a
 * third of its faces split by a vertex 1e-6 from an edge. The diagonally preconditioned CG
 * does not converge on it, even in 2,000 iterations (what the fairing allowed before its
 * Cholesky fallback, when such a skull could not be described at all: "conjugate gradients
 * did not converge"). Described, its spectrum is as near the clean skull's as a
 * re-triangulation's (0.866 measured; the bench's re-triangulated clayscan scores 0.91, its
 * anisotropic split 0.76). */
static void test_sliver_skull(void)
{
    swkdd_error e;
    swkdd_mesh *clean = io_read_skull("clayscan_skull.obj");
    if (!clean)
        return;
    swkdd_mesh *slivers = with_slivers(clean, 1e-6);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *a = swkdd_describe(clean, &p, &e);
    CHECK(a != NULL, "the clean skull described: %s", e.text);
    swkdd_descriptor *b = swkdd_describe(slivers, &p, &e);
    CHECK(b != NULL, "the skull with %zu slivers described: %s", 2 * (clean->nf + 2) / 3, e.text);
    double sim = 0;
    CHECK(a && b && swkdd_compare(a, b, SWKDD_VARIANT_SPECTRUM, NULL, &sim, &e) == 0 &&
              sim > 0.8,
          "and its spectrum near the clean one's: similarity %.3f", sim);
    swkdd_descriptor_free(a);
    swkdd_descriptor_free(b);
    swkdd_mesh_free(slivers);
    swkdd_mesh_free(clean);
}

/* Fairing a turned and shifted mesh gives the turned and shifted faired mesh. */
static void test_equivariance(void)
{
    swkdd_mesh *clean = meshgen_icosphere(4);
    swkdd_mesh *a = perturb_noise(clean, 0.5, 3), *b = perturb_noise(clean, 0.5, 3);
    scale_to_area_1(a);
    scale_to_area_1(b);
    const double c = cos(0.7), s = sin(0.7), shift[3] = {5.0, -3.0, 11.0};
    for (size_t i = 0; i < b->nv; i++) { /* b = R a + shift, R a turn about (1, 1, 0) / sqrt 2 */
        double *x = b->xyz + 3 * i, u = x[0], v = x[1], w = x[2], k = (u + v) / 2;
        x[0] = k + (u - k) * c + w * s / sqrt(2.0) + shift[0];
        x[1] = k + (v - k) * c - w * s / sqrt(2.0) + shift[1];
        x[2] = w * c - (u - v) * s / sqrt(2.0) + shift[2];
    }
    swkdd_error e;
    CHECK(swkdd_mesh_fair(a, SWKDD_LAPLACIAN_COTAN, 100, a->nf, &e) == 0 &&
              swkdd_mesh_fair(b, SWKDD_LAPLACIAN_COTAN, 100, b->nf, &e) == 0,
          "faired: %s", e.text);
    double worst = 0;
    for (size_t i = 0; i < a->nv; i++) {
        const double *x = a->xyz + 3 * i, *y = b->xyz + 3 * i;
        double u = x[0], v = x[1], w = x[2], k = (u + v) / 2;
        double r[3] = {k + (u - k) * c + w * s / sqrt(2.0) + shift[0],
                       k + (v - k) * c - w * s / sqrt(2.0) + shift[1],
                       w * c - (u - v) * s / sqrt(2.0) + shift[2]};
        for (int d = 0; d < 3; d++)
            worst = fmax(worst, fabs(r[d] - y[d]));
    }
    CHECK(worst < 1e-12, "turned and shifted by 11 radii: the same faired mesh to %.2e", worst);
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
    swkdd_mesh_free(clean);
}

static double spectrum_distance(const swkdd_descriptor *a, const swkdd_descriptor *b)
{
    double d = 9;
    swkdd_error e;
    return a && b && swkdd_compare(a, b, SWKDD_VARIANT_SPECTRUM, &d, NULL, &e) == 0 ? d : 9;
}

static void test_spectrum_of_noise(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    CHECK(p.fairing == SWKDD_FAIRING_IMPLICIT, "implicit is the default");
    p.samples = 500;
    swkdd_mesh *clean = meshgen_icosphere(5), *noisy = perturb_noise(clean, 1.0, 2);
    swkdd_error e;
    swkdd_descriptor *cf = swkdd_describe(clean, &p, &e), *nf = swkdd_describe(noisy, &p, &e);
    p.fairing = SWKDD_FAIRING_NONE;
    swkdd_descriptor *c0 = swkdd_describe(clean, &p, &e), *n0 = swkdd_describe(noisy, &p, &e);
    double faired = spectrum_distance(nf, cf), unfaired = spectrum_distance(n0, c0);
    CHECK(faired < 0.5 * unfaired, "noise of 1.0 mean edge: spectrum distance to the clean "
                                   "sphere %.4f faired, %.4f not", faired, unfaired);
    double own = cf && c0 ? swkdd_vector_distance(swkdd_descriptor_vector(cf, SWKDD_VARIANT_SPECTRUM),
                                                  swkdd_descriptor_vector(c0, SWKDD_VARIANT_SPECTRUM),
                                                  p.bins)
                          : 9;
    CHECK(own < 0.06, "the clean sphere's own spectrum moves %.4f", own);
    CHECK(cf && c0 && swkdd_compare(cf, c0, SWKDD_VARIANT_SPECTRUM, NULL, NULL, &e) < 0 &&
              e.code == SWKDD_ERR_MISMATCH && strstr(e.text, "fairing"),
          "faired vs not refused, naming fairing: %s", e.text);
    swkdd_descriptor_free(cf);
    swkdd_descriptor_free(nf);
    swkdd_descriptor_free(c0);
    swkdd_descriptor_free(n0);
    swkdd_mesh_free(clean);
    swkdd_mesh_free(noisy);
}

static void test_parameter(void)
{
    swkdd_fairing f = SWKDD_FAIRING_NONE;
    CHECK(!strcmp(swkdd_fairing_name(SWKDD_FAIRING_IMPLICIT), "implicit") &&
              !strcmp(swkdd_fairing_name(SWKDD_FAIRING_NONE), "none") &&
              !strcmp(swkdd_fairing_name((swkdd_fairing)7), "unknown") &&
              swkdd_fairing_from_name("implicit", &f) == 0 && f == SWKDD_FAIRING_IMPLICIT &&
              swkdd_fairing_from_name("taubin", &f) < 0,
          "names");
    swkdd_params p;
    swkdd_params_init(&p);
    p.fairing = (swkdd_fairing)7;
    swkdd_error e;
    CHECK(swkdd_params_check(&p, &e) < 0 && strstr(e.text, "fairing"), "7 refused: %s", e.text);

    param_json_check("fairing", "implicit", "taubin", 3, "none");
}

int main(void)
{
    test_sphere();
    test_noise();
    test_equivariance();
    test_slivers();
    test_sliver_skull();
    test_spectrum_of_noise();
    test_parameter();
    return check_report("test_fairing");
}
