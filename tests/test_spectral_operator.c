/*
 * test_spectral_operator.c — swkdd_spectral_operator (pipeline.c), what
 * bench/write_operator hands to SciPy, is the very problem swkdd_describe solves: its
 * eigenvalues, by the same solver, are the descriptor's bit for bit, on a closed surface
 * and on an open surface (capped first) beside a second piece (glued).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "descriptor_stages.h"
#include "meshgen.h"

static void check_same_problem(const swkdd_mesh *m, size_t pieces, size_t loops, const char *what)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.k = 20;
    p.samples = 200;
    p.bins = 32;
    p.energies = 20;
    swkdd_error e = {0};
    swkdd_descriptor *d = swkdd_describe(m, &p, &e);
    CHECK(d != NULL, "%s: described (%s)", what, e.text);
    swkdd_csc L = {0};
    double *mass = NULL;
    int rc = swkdd_spectral_operator(m, &p, &L, &mass, &e);
    CHECK(rc == 0, "%s: operator (%s)", what, e.text);
    if (!d || rc < 0) {
        swkdd_descriptor_free(d);
        return;
    }
    const swkdd_mesh_stats *st = swkdd_descriptor_stats(d);
    CHECK(st->components == pieces && st->boundary_loops == loops,
          "%s: %zu pieces and %zu open borders, expected %zu and %zu", what, st->components,
          st->boundary_loops, pieces, loops);
    CHECK((size_t)L.n == swkdd_descriptor_stats(d)->vertices, "%s: %d rows for %zu vertices",
          what, L.n, swkdd_descriptor_stats(d)->vertices);
    double *ev = malloc((size_t)p.k * sizeof *ev), *vecs = malloc((size_t)p.k * L.n * sizeof *vecs);
    rc = swkdd_eigs(&L, mass, p.k, ev, vecs, NULL, &e);
    CHECK(rc == 0, "%s: solved (%s)", what, e.text);
    int k = 0;
    const double *want = swkdd_descriptor_eigenvalues(d, &k);
    CHECK(rc == 0 && k == p.k && !memcmp(ev, want, (size_t)k * sizeof *ev),
          "%s: the operator's eigenvalues are the descriptor's, bit for bit (first non-zero "
          "%.17g against %.17g)", what, ev[1], want[1]);
    double total = 0.0;
    for (int i = 0; i < L.n; i++)
        total += mass[i];
    CHECK(fabs(total - 1.0) < 1e-9, "%s: area 1 (mass %.17g)", what, total);
    free(ev);
    free(vecs);
    free(mass);
    swkdd_csc_free(&L);
    swkdd_descriptor_free(d);
}

int main(void)
{
    swkdd_mesh *sphere = meshgen_sphere(3, 1.0, 0.0, 0.0, 0.0);
    check_same_problem(sphere, 1, 0, "sphere");
    /* a sphere with a hole (capped first) and a small closed sphere beside it (two pieces,
     * glued) */
    meshgen_buf b;
    meshgen_icosphere_buf(&b, 3);
    size_t kept = 0;
    for (size_t f = 0; f < b.nf; f++) {
        const uint32_t *t = b.tri + 3 * f;
        double z = (b.xyz[3 * t[0] + 2] + b.xyz[3 * t[1] + 2] + b.xyz[3 * t[2] + 2]) / 3.0;
        if (z < 0.8)
            memmove(b.tri + 3 * kept++, t, 3 * sizeof *t);
    }
    b.nf = kept;
    swkdd_mesh *small = meshgen_sphere(2, 0.4, 1.3, 0.0, 0.0);
    meshgen_append(&b, small);
    swkdd_mesh *two = meshgen_finish(&b);
    check_same_problem(two, 2, 1, "open sphere and a small one");
    swkdd_mesh_free(small);
    swkdd_mesh_free(sphere);
    swkdd_mesh_free(two);
    return check_report("test_spectral_operator");
}
