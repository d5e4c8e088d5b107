/*
 * test_synth_real.c — the million-record benchmark's generator (tests/support/synth_real.h):
 * its records are well-formed descriptors the store accepts, reproducible from their seed,
 * and after tuning their pairs are as similar as the pairs of the set they were made from,
 * variant by variant, on draws the tuning did not see. The "real" set here is a dozen
 * tests/support/synth_descriptor.h descriptors (the benchmark uses the repository's skulls).
 */
#include <math.h>
#include <string.h>

#include "check.h"
#include "synth_real.h"

#define BASE 12

static void check_well_formed(const synth_parts *x, const char *what)
{
    const double *cdf = x->vec[SWKDD_VARIANT_CDF], *svd = x->vec[SWKDD_VARIANT_SVD];
    const double *sp = x->vec[SWKDD_VARIANT_SPECTRUM];
    int ok = cdf[x->bins - 1] == 1.0;
    for (int j = 0; j < x->bins; j++)
        ok = ok && cdf[j] >= 0.0 && cdf[j] <= 1.0 && (!j || cdf[j] >= cdf[j - 1]) &&
             svd[j] >= 1.0 && (!j || svd[j] <= svd[j - 1]) && (!j || sp[j] >= sp[j - 1]);
    for (int i = 1; i < x->k; i++)
        ok = ok && x->ev[i] >= x->ev[i - 1];
    CHECK(ok, "%s: CDF non-decreasing in [0, 1] ending at 1, wkdd_svd non-increasing from "
              "at least 1, spectrum and eigenvalues ascending", what);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *d = synth_real_descriptor(x, &p);
    CHECK(d != NULL, "%s: a descriptor the parts check accepts", what);
    swkdd_descriptor_free(d);
}

int main(void)
{
    static synth_parts base[BASE];
    for (int i = 0; i < BASE; i++) {
        swkdd_descriptor *d = synth_descriptor_of((uint64_t)i);
        CHECK(d && synth_parts_of(d, &base[i]) == 0, "base %d", i);
        swkdd_descriptor_free(d);
    }
    synth_scales s;
    synth_real_tune(base, BASE, 7, &s);
    static const swkdd_variant tuned[3] = {SWKDD_VARIANT_CDF, SWKDD_VARIANT_SVD,
                                           SWKDD_VARIANT_SPECTRUM};
    for (int i = 0; i < 3; i++) {
        swkdd_variant v = tuned[i];
        double want = synth_median_pair(base, BASE, v);
        double got = synth_real_median(base, BASE, &s, 9, v); /* not the tuning's seed */
        CHECK(fabs(got - want) < 0.03, "%s: median pair %.3f, the set's %.3f (amplitude %.3f)",
              swkdd_variant_name(v), got, want, s.amp[v]);
        CHECK(s.amp[v] > 0.0 && s.amp[v] < 4.0, "%s: amplitude %.3f inside the searched range",
              swkdd_variant_name(v), s.amp[v]);
    }
    uint64_t seed = 2 * 42 + 1, again = seed;
    int bad = 0;
    for (int i = 0; i < 500; i++) {
        synth_parts x, y;
        memset(&x, 0, sizeof x);
        memset(&y, 0, sizeof y);
        synth_real_make(base, BASE, &s, &seed, &x);
        synth_real_make(base, BASE, &s, &again, &y);
        bad += memcmp(&x, &y, sizeof x) != 0;
        if (i % 50 == 0)
            check_well_formed(&x, "record");
    }
    CHECK(bad == 0, "the same seed makes the same records (%d differ)", bad);
    synth_parts a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    uint64_t s1 = 3, s2 = 5;
    synth_real_make(base, BASE, &s, &s1, &a);
    synth_real_make(base, BASE, &s, &s2, &b);
    CHECK(memcmp(a.vec, b.vec, sizeof a.vec) != 0, "other seeds, other records");
    return check_report("test_synth_real");
}
