/*
 * test_spectrum_mass.c — the spectrum's mixed-mass eigenvalues (core/spectrum.c,
 * swkdd_mixed_mass_eigenvalues) against analytic spectra, and what they buy the ranking.
 *
 * References, in eigenvalues of the area-1 surface:
 *  - the sphere: 4 pi l (l + 1), multiplicity 2l + 1;
 *  - the unit square with Neumann boundary: pi^2 (a^2 + b^2), a, b = 0, 1, 2, ...
 * The lumped-mass eigenvalues (SPEC §3, as solved) and the mixed-mass Rayleigh quotients
 * are both checked against them; the claim under test is that the mixed ones are much
 * closer (the O(lambda^2 h^2) errors of the lumped and consistent masses have opposite
 * signs, Marfurt 1984) and converge under refinement, and that therefore a coarse and a
 * fine mesh of one shape give closer spectrum vectors. Tolerances are stated per check.
 */
#include "check.h"
#include "descriptor_stages.h"
#include "meshgen.h"
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int k;
    double *lumped, *mixed; /* k each, ascending */
} spectra;

static void scale_to_unit_area(swkdd_mesh *m)
{
    double s = 1.0 / sqrt(swkdd_mesh_area(m, NULL));
    double a[12] = {s, 0, 0, 0, s, 0, 0, 0, s, 0, 0, 0};
    swkdd_mesh_transform(m, a);
}

/* Both spectra of m (scaled to area 1 here) with the cotan Laplacian; 0 or -1. */
static int solve(swkdd_mesh *m, int k, spectra *out)
{
    swkdd_error e;
    scale_to_unit_area(m);
    int n = (int)swkdd_mesh_vertex_count(m);
    swkdd_csc L = {0};
    double *mass = malloc((size_t)n * sizeof *mass);
    double *evecs = malloc((size_t)n * k * sizeof *evecs);
    out->k = k;
    out->lumped = malloc((size_t)k * sizeof(double));
    out->mixed = malloc((size_t)k * sizeof(double));
    int rc = -1;
    if (swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, &e) < 0 ||
        swkdd_eigs(&L, mass, k, out->lumped, evecs, NULL, &e) < 0 ||
        swkdd_mixed_mass_eigenvalues(m, mass, out->lumped, evecs, k, out->mixed, &e) < 0)
        CHECK(0, "solve: %s", e.text);
    else
        rc = 0;
    swkdd_csc_free(&L);
    free(mass);
    free(evecs);
    return rc;
}

static void release(spectra *s)
{
    free(s->lumped);
    free(s->mixed);
}

/* Worst relative error of the sphere's cluster means for l = 1..lmax. */
static double sphere_error(const double *ev, int lmax)
{
    double worst = 0;
    for (int l = 1; l <= lmax; l++) {
        double exact = 4 * M_PI * l * (l + 1), mean = 0;
        for (int i = l * l; i < (l + 1) * (l + 1); i++)
            mean += ev[i] / (2 * l + 1);
        worst = fmax(worst, fabs(mean - exact) / exact);
    }
    return worst;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Worst relative error of the first k - 1 non-zero Neumann eigenvalues of the square. */
static double square_error(const double *ev, int k)
{
    double exact[400];
    int n = 0;
    for (int a = 0; a < 20; a++)
        for (int b = 0; b < 20; b++)
            exact[n++] = M_PI * M_PI * (a * a + b * b);
    qsort(exact, (size_t)n, sizeof *exact, cmp_double);
    double worst = 0;
    for (int i = 1; i < k; i++)
        worst = fmax(worst, fabs(ev[i] - exact[i]) / exact[i]);
    return worst;
}

static void test_sphere(void)
{
    /* k = 36: l = 0..5. Refinement 3 (642 vertices) and 4 (2562). Measured when this was
     * written: lumped 4.38 % / 1.11 %, mixed 0.25 % / 0.048 % (worst cluster mean, l <= 5).
     * Tolerances leave room for another solver's rounding, not for a different error order. */
    swkdd_mesh *m3 = meshgen_icosphere(3), *m4 = meshgen_icosphere(4);
    spectra s3, s4;
    if (solve(m3, 36, &s3) == 0 && solve(m4, 36, &s4) == 0) {
        double l3 = sphere_error(s3.lumped, 5), x3 = sphere_error(s3.mixed, 5);
        double l4 = sphere_error(s4.lumped, 5), x4 = sphere_error(s4.mixed, 5);
        CHECK(x3 < l3 / 4 && x4 < l4 / 4,
              "sphere: mixed error %.4f / %.4f is under a quarter of lumped %.4f / %.4f", x3, x4,
              l3, l4);
        CHECK(x3 < 0.01 && x4 < 0.0025, "sphere: mixed within 1 %% / 0.25 %% (%.4f / %.4f)", x3,
              x4);
        CHECK(x4 < x3 / 2.5, "sphere: mixed error shrinks with refinement (%.4g -> %.4g)", x3,
              x4);
        int ascending = 1;
        for (int i = 1; i < 36; i++)
            ascending &= s4.mixed[i] >= s4.mixed[i - 1];
        CHECK(ascending && fabs(s4.mixed[0]) < 1e-8, "sphere: mixed ascending, zero mode kept");
        release(&s3);
        release(&s4);
    }
    swkdd_mesh_free(m3);
    swkdd_mesh_free(m4);
}

static void test_square(void)
{
    /* An open surface with a boundary (Neumann), k = 30, on 20 x 20 and 40 x 40 grids of
     * right triangles (where cotan is the 5-point stencil, the lumped mass's best case).
     * Measured: lumped 5.23 % / 1.33 %, mixed 2.93 % / 0.77 %; both O(h^2). */
    swkdd_mesh *a = meshgen_grid(20, 20), *b = meshgen_grid(40, 40);
    spectra sa, sb;
    if (solve(a, 30, &sa) == 0 && solve(b, 30, &sb) == 0) {
        double la = square_error(sa.lumped, 30), xa = square_error(sa.mixed, 30);
        double lb = square_error(sb.lumped, 30), xb = square_error(sb.mixed, 30);
        CHECK(xa < 0.7 * la && xb < 0.7 * lb,
              "square: mixed error %.4f / %.4f is under 0.7 of lumped %.4f / %.4f", xa, xb, la,
              lb);
        CHECK(xb < xa / 2.5, "square: mixed error shrinks with refinement (%.4g -> %.4g)", xa,
              xb);
        release(&sa);
        release(&sb);
    }
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
}

/* What the ranking sees: a sphere of 642 vertices and one of 10,242 give spectrum vectors
 * that are closer with the mixed mass than with the lumped one, through swkdd_describe
 * (measured: distance 0.055 mixed, 0.317 lumped; a different skull is some 0.6 away). */
static void test_resolution_through_pipeline(void)
{
    swkdd_mesh *coarse = meshgen_icosphere(3), *fine = meshgen_icosphere(5);
    double d[2] = {0, 0};
    for (int mass = 0; mass < 2; mass++) {
        swkdd_params p;
        swkdd_params_init(&p);
        p.spectrum_mass = mass ? SWKDD_SPECTRUM_MASS_LUMPED : SWKDD_SPECTRUM_MASS_MIXED;
        p.samples = 500;
        swkdd_error e;
        swkdd_descriptor *a = swkdd_describe(coarse, &p, &e), *b = swkdd_describe(fine, &p, &e);
        CHECK(a && b && swkdd_compare(a, b, SWKDD_VARIANT_SPECTRUM, &d[mass], NULL, &e) == 0,
              "%s: described and compared", swkdd_spectrum_mass_name(p.spectrum_mass));
        if (a && b) {
            CHECK(swkdd_compare(a, b, SWKDD_VARIANT_SWKDD, NULL, NULL, &e) == 0,
                  "same mass: comparable");
        }
        swkdd_descriptor_free(a);
        swkdd_descriptor_free(b);
    }
    CHECK(d[0] < d[1] / 2, "642 vs 10,242 vertices: spectrum distance %.4f mixed, %.4f lumped",
          d[0], d[1]);
    swkdd_mesh_free(coarse);
    swkdd_mesh_free(fine);
}

/* Descriptors of the two masses refuse to compare, naming the parameter; the lumped one's
 * spectrum is exactly the one its eigenvalues give, so it can be rebuilt without it. */
static void test_parameter(void)
{
    swkdd_mesh *m = meshgen_icosphere(3);
    swkdd_params p;
    swkdd_params_init(&p);
    CHECK(p.spectrum_mass == SWKDD_SPECTRUM_MASS_MIXED, "the default is mixed");
    p.samples = 500;
    swkdd_error e;
    swkdd_descriptor *mixed = swkdd_describe(m, &p, &e);
    p.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    swkdd_descriptor *lumped = swkdd_describe(m, &p, &e);
    CHECK(mixed && lumped && swkdd_compare(mixed, lumped, SWKDD_VARIANT_SPECTRUM, NULL, NULL, &e) < 0 &&
              e.code == SWKDD_ERR_MISMATCH && strstr(e.text, "spectrum_mass"),
          "mixed vs lumped refused: %s", e.text);
    if (mixed && lumped) {
        int k = 0;
        const double *ev = swkdd_descriptor_eigenvalues(lumped, &k);
        double want[64];
        CHECK(swkdd_spectrum_vector(ev, k, 64, want, NULL) == 0 &&
                  !memcmp(want, swkdd_descriptor_vector(lumped, SWKDD_VARIANT_SPECTRUM),
                          sizeof want),
              "lumped: the spectrum is the eigenvalues', bit for bit");
        CHECK(memcmp(swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SWKDD),
                     swkdd_descriptor_vector(lumped, SWKDD_VARIANT_SWKDD), 64 * sizeof(double)) == 0,
              "SWKDD does not depend on the mass of the spectrum");
        const double *sw = swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SWKDD);
        const double *cdf = swkdd_descriptor_vector(mixed, SWKDD_VARIANT_CDF);
        const double *svd = swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SVD);
        const swkdd_params *mp = swkdd_descriptor_params(mixed);
        swkdd_descriptor *none = swkdd_descriptor_from_parts(mp, SWKDD_FORMAT_VERSION, ev, k, sw,
                                                             cdf, svd, NULL, 64, NULL, &e);
        CHECK(!none && strstr(e.text, "spectrum is missing"),
              "mixed without its spectrum is refused: %s", e.text);
        double bad[64];
        memcpy(bad, swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SPECTRUM), sizeof bad);
        bad[3] += 5.0;
        none = swkdd_descriptor_from_parts(mp, SWKDD_FORMAT_VERSION, ev, k, sw, cdf, svd, bad, 64,
                                           NULL, &e);
        CHECK(!none && strstr(e.text, "standard deviation"),
              "a spectrum that is not z-scored is refused: %s", e.text);
        swkdd_descriptor *back = swkdd_descriptor_from_parts(
            mp, SWKDD_FORMAT_VERSION, ev, k, sw, cdf, svd,
            swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SPECTRUM), 64, NULL, &e);
        double dist = 1;
        CHECK(back && swkdd_compare(back, mixed, SWKDD_VARIANT_SPECTRUM, &dist, NULL, &e) == 0 &&
                  dist == 0,
              "mixed rebuilt from its parts is the same descriptor: %s", e.text);
        /* The modes the spectrum read: the quotients while the descriptor holds them */
        int km = -1, kl = -1, kb = -1;
        const double *qm = swkdd_descriptor_spectrum_modes(mixed, &km);
        double from_modes[64];
        CHECK(qm && km == k && swkdd_spectrum_vector(qm, km, 64, from_modes, NULL) == 0 &&
                  !memcmp(from_modes, swkdd_descriptor_vector(mixed, SWKDD_VARIANT_SPECTRUM),
                          sizeof from_modes) &&
                  memcmp(qm, ev, (size_t)k * sizeof *qm) != 0,
              "mixed: the spectrum is its modes', bit for bit, and they are not the eigenvalues");
        CHECK(swkdd_descriptor_spectrum_modes(lumped, &kl) == ev && kl == k,
              "lumped: its modes are the eigenvalues");
        CHECK(back && swkdd_descriptor_spectrum_modes(back, &kb) == NULL && kb == 0,
              "rebuilt from parts, a mixed descriptor has no modes (they are not stored)");
        swkdd_descriptor_free(back);
        bad[3] -= 5.0;
        bad[0] += 1e-3;
        p.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
        none = swkdd_descriptor_from_parts(&p, SWKDD_FORMAT_VERSION, ev, k, sw, cdf, svd, bad, 64,
                                           NULL, &e);
        CHECK(!none && strstr(e.text, "the eigenvalues give"),
              "lumped with a spectrum that disagrees with its eigenvalues is refused: %s", e.text);
    }
    swkdd_descriptor_free(mixed);
    swkdd_descriptor_free(lumped);
    swkdd_mesh_free(m);
}

int main(void)
{
    test_sphere();
    test_square();
    test_resolution_through_pipeline();
    test_parameter();
    return check_report("test_spectrum_mass");
}
