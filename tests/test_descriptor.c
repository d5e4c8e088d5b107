/*
 * test_descriptor.c — the stages after the eigensolver, each against an independent
 * reference: WKS weights (they sum to 1 by construction, SPEC §5), farthest-point
 * sampling and its measure (SPEC §6), and the wkdd vectors against a brute-force
 * computation (naive distances, LAPACK dsyev instead of dsyevd, direct CDF counting;
 * tolerance 1e-10 absolute on values of order 1). Also the similarity rules (SPEC §8) and
 * the JSON codec's round trip and strictness.
 */
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "descriptor_stages.h"

static unsigned long long rng_state = 88172645463325252ULL;
static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static void test_wks_weights(void)
{
    double ev[99], w[99];
    for (int i = 0; i < 99; i++)
        ev[i] = 12.0 * (i + 1) * (1.0 + 0.01 * uniform());
    CHECK(swkdd_wks_weights(ev, 99, 100, 6.0, w, NULL) == 0, "weights computed");
    double sum = 0.0;
    int positive = 1;
    for (int i = 0; i < 99; i++) {
        sum += w[i];
        positive &= w[i] > 0.0;
    }
    CHECK(fabs(sum - 1.0) < 1e-12, "weights sum to 1 (got %.15f)", sum);
    CHECK(positive, "every weight positive");
    swkdd_error err;
    CHECK(swkdd_wks_weights(ev, 1, 100, 6.0, w, &err) < 0 && err.code == SWKDD_ERR_MESH,
          "one eigenvalue is an error");
    double flat[3] = {5, 5, 5};
    CHECK(swkdd_wks_weights(flat, 3, 100, 6.0, w, &err) < 0, "no energy band is an error");
    double zero_modes[5] = {-1e-12, 3e-13, 10.0, 20.0, 30.0};
    CHECK(swkdd_first_nonzero_mode(zero_modes, 5) == 2, "two zero modes detected");
}

static void test_sampling(void)
{
    enum { N = 500 };
    double xyz[3 * N], mass[N], mu[N];
    int samples[N];
    for (int i = 0; i < N; i++) {
        for (int d = 0; d < 3; d++)
            xyz[3 * i + d] = uniform();
        mass[i] = 0.5 + uniform();
    }
    int m = swkdd_sample_farthest(xyz, mass, N, 100, samples, mu, NULL);
    CHECK(m == 100, "100 samples (got %d)", m);
    double total = 0.0;
    int distinct = 1;
    for (int a = 0; a < m; a++) {
        total += mu[a];
        for (int b = 0; b < a; b++)
            distinct &= samples[a] != samples[b];
    }
    CHECK(fabs(total - 1.0) < 1e-12, "measure sums to 1 (%.15f)", total);
    CHECK(distinct, "samples are distinct");
    /* the first sample is the vertex farthest from the mass-weighted centroid */
    double c[3] = {0, 0, 0}, mt = 0.0;
    for (int i = 0; i < N; i++) {
        for (int d = 0; d < 3; d++)
            c[d] += mass[i] * xyz[3 * i + d];
        mt += mass[i];
    }
    int far = 0;
    double far_d = -1;
    for (int i = 0; i < N; i++) {
        double dd = 0;
        for (int d = 0; d < 3; d++)
            dd += pow(xyz[3 * i + d] - c[d] / mt, 2);
        if (dd > far_d) {
            far_d = dd;
            far = i;
        }
    }
    CHECK(samples[0] == far, "first sample %d is the farthest from the centroid (%d)",
          samples[0], far);
    /* the second is the vertex farthest from the first */
    int second = 0;
    double sd = -1;
    for (int i = 0; i < N; i++) {
        double dd = 0;
        for (int d = 0; d < 3; d++)
            dd += pow(xyz[3 * i + d] - xyz[3 * far + d], 2);
        if (dd > sd) {
            sd = dd;
            second = i;
        }
    }
    CHECK(samples[1] == second, "second sample is the farthest from the first");
    /* fewer vertices than requested: every vertex, measure = normalised mass */
    int all = swkdd_sample_farthest(xyz, mass, 50, 100, samples, mu, NULL);
    CHECK(all == 50, "all 50 vertices sampled");
    double m50 = 0.0;
    for (int i = 0; i < 50; i++)
        m50 += mass[i];
    int ok = 1;
    for (int a = 0; a < all; a++)
        ok &= fabs(mu[a] - mass[samples[a]] / m50) < 1e-15;
    CHECK(ok, "measure of single-vertex cells is the normalised mass");
}

/* Brute force SPEC §7 on a small embedding; with from_zero the CDF's thresholds start
 * where distance 0 lands instead of at the closest pair. */
static void reference_wkdd(const double *psi, int m, int kd, const double *mu, int bins,
                           int from_zero, double *sw, double *cdf, double *svd)
{
    double *D = calloc((size_t)m * m, sizeof *D);
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++) {
            double s = 0;
            for (int i = 0; i < kd; i++)
                s += pow(psi[a * kd + i] - psi[b * kd + i], 2);
            D[a * m + b] = sqrt(s);
        }
    double mean = 0, var = 0;
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++)
            mean += mu[a] * mu[b] * D[a * m + b];
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++)
            var += mu[a] * mu[b] * pow(D[a * m + b] - mean, 2);
    for (int i = 0; i < m * m; i++)
        D[i] = (D[i] - mean) / sqrt(var);
    double lo = INFINITY, hi = -INFINITY, pairs = 0;
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++)
            if (a != b) {
                lo = fmin(lo, D[a * m + b]);
                hi = fmax(hi, D[a * m + b]);
                pairs += mu[a] * mu[b];
            }
    if (from_zero)
        lo = -mean / sqrt(var);
    for (int j = 0; j < bins; j++) {
        double t = lo + (j + 1) * (hi - lo) / bins, below = 0;
        for (int a = 0; a < m; a++)
            for (int b = 0; b < m; b++)
                if (a != b && D[a * m + b] <= t)
                    below += mu[a] * mu[b];
        cdf[j] = below / pairs;
    }
    double *K = calloc((size_t)m * m, sizeof *K), *ev = calloc((size_t)m, sizeof *ev);
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++)
            K[a * m + b] = sqrt(mu[a]) * D[a * m + b] * sqrt(mu[b]);
    LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'L', m, K, m, ev);
    for (int j = 0; j < bins; j++) { /* the j-th largest magnitude, by selection */
        int best = -1;
        for (int i = 0; i < m; i++)
            if (!isnan(ev[i]) && (best < 0 || fabs(ev[i]) > fabs(ev[best])))
                best = i;
        svd[j] = exp(fabs(ev[best]));
        ev[best] = NAN;
    }
    for (int j = 0; j < bins; j++)
        sw[j] = svd[j] * cdf[j];
    swkdd_zscore(sw, bins);
    free(D);
    free(K);
    free(ev);
}

static void check_wkdd_against_reference(swkdd_cdf_range range)
{
    enum { M = 120, KD = 7, BINS = 16 };
    const char *name = swkdd_cdf_range_name(range);
    double psi[M * KD], mu[M], total = 0;
    for (int i = 0; i < M * KD; i++)
        psi[i] = uniform() - 0.5;
    for (int a = 0; a < M; a++)
        total += (mu[a] = 0.2 + uniform());
    for (int a = 0; a < M; a++)
        mu[a] /= total;
    double sw[BINS], cdf[BINS], svd[BINS], rsw[BINS], rcdf[BINS], rsvd[BINS];
    CHECK(swkdd_wkdd_vectors(psi, M, KD, mu, BINS, range, sw, cdf, svd, NULL) == 0,
          "wkdd computed (cdf_range %s)", name);
    reference_wkdd(psi, M, KD, mu, BINS, range == SWKDD_CDF_RANGE_ZERO, rsw, rcdf, rsvd);
    double e_sw = 0, e_cdf = 0, e_svd = 0, sq = 0;
    for (int j = 0; j < BINS; j++) {
        e_sw = fmax(e_sw, fabs(sw[j] - rsw[j]));
        e_cdf = fmax(e_cdf, fabs(cdf[j] - rcdf[j]));
        e_svd = fmax(e_svd, fabs(svd[j] - rsvd[j]));
        sq += log(svd[j]) * log(svd[j]);
    }
    CHECK(e_cdf < 1e-10, "cdf matches brute force, cdf_range %s (max err %g)", name, e_cdf);
    CHECK(e_svd < 1e-10, "svd matches dsyev (max err %g)", e_svd);
    CHECK(e_sw < 1e-9, "swkdd matches, cdf_range %s (max err %g)", name, e_sw);
    CHECK(cdf[BINS - 1] == 1.0, "cdf ends at 1");
    CHECK(sq <= 1.0 + 1e-12, "sum of squared singular values <= 1 (%g)", sq);
    int monotone = 1;
    for (int j = 1; j < BINS; j++)
        monotone &= cdf[j] >= cdf[j - 1] && svd[j] <= svd[j - 1];
    CHECK(monotone, "cdf non-decreasing, svd non-increasing");
    if (range == SWKDD_CDF_RANGE_MIN)
        CHECK(cdf[0] > 0.0, "SPEC's range: the closest pair falls in the first bin");
}

static void test_wkdd_against_reference(void)
{
    check_wkdd_against_reference(SWKDD_CDF_RANGE_MIN);
    check_wkdd_against_reference(SWKDD_CDF_RANGE_ZERO);
}

static swkdd_descriptor *fake_descriptor(const swkdd_params *p, double shift)
{
    double ev[100], sw[64], cdf[64], svd[64], spectrum[64];
    for (int i = 0; i < p->k; i++)
        ev[i] = i ? 10.0 * i : 0.0;
    swkdd_spectrum_vector(ev, p->k, p->bins, spectrum, NULL);
    for (int j = 0; j < p->bins; j++) {
        cdf[j] = (j + 1.0) / p->bins;
        svd[j] = exp(0.9 * exp(-0.1 * j - shift));
        sw[j] = svd[j] * cdf[j];
    }
    swkdd_zscore(sw, p->bins);
    return swkdd_descriptor_from_parts(p, SWKDD_FORMAT_VERSION, ev, p->k, sw, cdf, svd,
                                       spectrum, p->bins, NULL, NULL);
}

static void test_similarity_rules(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *a = fake_descriptor(&p, 0.0), *b = fake_descriptor(&p, 0.3);
    CHECK(a && b, "descriptors built from parts");
    double d, s, d2, s2;
    CHECK(swkdd_compare(a, a, SWKDD_VARIANT_SWKDD, &d, &s, NULL) == 0 && d == 0 && s == 1,
          "self-similarity is exactly 1");
    CHECK(swkdd_compare(a, b, SWKDD_VARIANT_CDF, &d, &s, NULL) == 0 && d < 1e-12,
          "equal CDFs give distance 0 on the cdf variant");
    CHECK(swkdd_compare(a, b, SWKDD_VARIANT_SVD, &d, &s, NULL) == 0 && d > 0 && s < 1,
          "different SVDs give a distance");
    swkdd_compare(b, a, SWKDD_VARIANT_SVD, &d2, &s2, NULL);
    CHECK(d == d2, "distance is symmetric");
    CHECK(fabs(s - exp(-d)) < 1e-15, "similarity is exp(-d)");
    swkdd_params q = p;
    q.samples = 500;
    swkdd_descriptor *c = fake_descriptor(&q, 0.0);
    swkdd_error err;
    CHECK(swkdd_compare(a, c, SWKDD_VARIANT_SWKDD, &d, &s, &err) < 0 &&
              err.code == SWKDD_ERR_MISMATCH && strstr(err.text, "samples"),
          "different parameters refuse to compare: %s", err.text);
    CHECK(swkdd_descriptor_from_parts(&p, SWKDD_FORMAT_VERSION + 1, NULL, p.k, NULL, NULL, NULL,
                                      NULL, p.bins, NULL, &err) == NULL &&
              err.code == SWKDD_ERR_MISMATCH,
          "another format version is refused");
    swkdd_descriptor_free(a);
    swkdd_descriptor_free(b);
    swkdd_descriptor_free(c);
}

/* Re-parses JSON text after replacing the first `from` with `to`; 1 if accepted. */
static int accepts_edited(const char *text, const char *from, const char *to)
{
    const char *at = strstr(text, from);
    if (!at)
        return -1;
    size_t n = strlen(text) + strlen(to) + 1;
    char *edited = malloc(n);
    snprintf(edited, n, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    json_t *o = json_loads(edited, 0, NULL);
    swkdd_descriptor *d = o ? descriptor_from_json(o, NULL) : NULL;
    int ok = d != NULL;
    swkdd_descriptor_free(d);
    json_decref(o);
    free(edited);
    return ok;
}


/* The descriptor JSON `text` relabelled as format `version`, and (*mesh) its mesh stats
 * object, added when absent, for a test to edit. */
static json_t *older_format(const char *text, int version, json_t **mesh)
{
    json_t *j = json_loads(text, 0, NULL);
    json_object_set_new(json_object_get(j, "params"), "version", json_integer(version));
    *mesh = json_object_get(j, "mesh");
    if (!json_is_object(*mesh))
        json_object_set_new(j, "mesh", *mesh = json_object());
    return j;
}

static void test_json_codec(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *a = fake_descriptor(&p, 0.1);
    json_t *o = descriptor_to_json(a, "x.obj", "obj", 1.0);
    char *text = json_dumps(o, JSON_REAL_PRECISION(17));
    swkdd_error err;
    swkdd_descriptor *b = descriptor_from_json(o, &err);
    CHECK(b != NULL, "round trip parses");
    int same = b != NULL;
    for (int v = 0; b && v < SWKDD_VARIANT_COUNT; v++)
        same &= !memcmp(swkdd_descriptor_vector(a, v), swkdd_descriptor_vector(b, v),
                        64 * sizeof(double));
    CHECK(same, "round trip is bit-identical");
    json_t *again = json_loads(text, 0, NULL);
    swkdd_descriptor *c = descriptor_from_json(again, NULL);
    CHECK(c && !memcmp(swkdd_descriptor_vector(a, 0), swkdd_descriptor_vector(c, 0),
                       64 * sizeof(double)),
          "17-digit text round trip is bit-identical");
    CHECK(accepts_edited(text, "\"version\": 7", "\"version\": 8") == 0, "version 8 rejected");
    CHECK(accepts_edited(text, "\"version\": 7", "\"version\": 1") == 0, "version 1 rejected");
    for (int v = 2; v < SWKDD_FORMAT_VERSION; v++) { /* format 7 reads the spectrum otherwise */
        json_t *mesh, *old = older_format(text, v, &mesh);
        swkdd_descriptor *mixed = descriptor_from_json(old, &err);
        CHECK(!mixed && err.code == SWKDD_ERR_MISMATCH && strstr(err.text, "mixed") &&
                  strstr(err.text, "describe the mesh again"),
              "a format-%d descriptor with the mixed spectrum refused: %s", v, err.text);
        swkdd_descriptor_free(mixed);
        json_decref(old);
    }
    /* With the lumped mass the spectrum is a function of the eigenvalues: an older
     * descriptor reads with its spectrum computed again, whatever it held. */
    swkdd_params lp = p;
    lp.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    swkdd_descriptor *lumped = fake_descriptor(&lp, 0.1);
    json_t *lo = descriptor_to_json(lumped, "x.obj", "obj", 1.0);
    free(text);
    text = json_dumps(lo, JSON_REAL_PRECISION(17));
    json_array_set_new(json_object_get(lo, "spectrum"), 5, json_real(123.0));
    char *disagrees = json_dumps(lo, JSON_REAL_PRECISION(17));
    CHECK(accepts_edited(disagrees, "\"version\": 7", "\"version\": 7") == 0,
          "a format-7 lumped spectrum that disagrees with its eigenvalues refused");
    CHECK(accepts_edited(text, "\"version\": 7", "\"version\": 2") == 1,
          "version 2 read (formats 3 and 4 changed only defaults)");
    CHECK(accepts_edited(text, "\"version\": 7", "\"version\": 3") == 1, "version 3 read");
    CHECK(accepts_edited(text, "\"version\": 7", "\"version\": 4") == 1,
          "version 4 of a closed mesh in one piece read (format 5 changed only the glue)");
    {
        json_t *mesh, *v6 = older_format(disagrees, 6, &mesh);
        swkdd_descriptor *six = descriptor_from_json(v6, &err);
        double want[64];
        int k = 0;
        const double *ev = swkdd_descriptor_eigenvalues(lumped, &k);
        swkdd_spectrum_vector(ev, k, 64, want, NULL);
        CHECK(six && swkdd_descriptor_version(six) == SWKDD_FORMAT_VERSION &&
                  !memcmp(swkdd_descriptor_vector(six, SWKDD_VARIANT_SPECTRUM), want,
                          sizeof want) &&
                  swkdd_descriptor_vector(six, SWKDD_VARIANT_SPECTRUM)[5] != 123.0,
              "version 6 lumped read with its spectrum computed again: %s",
              six ? "" : err.text);
        swkdd_descriptor_free(six);
        json_decref(v6);
        free(disagrees);
    }
    {   /* format 5 of a mesh with open borders: format 6 caps them otherwise */
        json_t *mesh, *v5 = older_format(text, 5, &mesh);
        json_object_set_new(mesh, "boundary_loops", json_integer(3));
        swkdd_descriptor *open = descriptor_from_json(v5, &err);
        CHECK(!open && err.code == SWKDD_ERR_MISMATCH && strstr(err.text, "3 open borders") &&
                  strstr(err.text, "describe the mesh again"),
              "a format-5 descriptor of a mesh with 3 open borders, capped, refused: %s",
              err.text);
        json_object_del(mesh, "boundary_loops");
        swkdd_descriptor *unknown = descriptor_from_json(v5, &err);
        CHECK(!unknown && err.code == SWKDD_ERR_MISMATCH && strstr(err.text, "boundary_loops"),
              "and one that does not say: %s", err.text);
        json_object_set_new(mesh, "boundary_loops", json_integer(3));
        json_object_set_new(json_object_get(v5, "params"), "holes", json_string("open"));
        swkdd_descriptor *left = descriptor_from_json(v5, &err);
        CHECK(left && swkdd_descriptor_version(left) == SWKDD_FORMAT_VERSION,
              "read when its holes were left open: %s", left ? "" : err.text);
        swkdd_descriptor_free(open);
        swkdd_descriptor_free(unknown);
        swkdd_descriptor_free(left);
        json_decref(v5);
    }
    {   /* format 4 of a mesh glued from pieces: format 5 may describe it otherwise */
        json_t *mesh, *v4 = older_format(text, 4, &mesh);
        json_object_set_new(mesh, "components", json_integer(5));
        json_object_set_new(mesh, "components_kept", json_integer(3));
        swkdd_descriptor *glued = descriptor_from_json(v4, &err);
        CHECK(!glued && err.code == SWKDD_ERR_MISMATCH &&
                  strstr(err.text, "3 pieces") && strstr(err.text, "describe the mesh again"),
              "a format-4 descriptor glued from 3 pieces refused: %s", err.text);
        json_object_set_new(mesh, "components_kept", json_integer(1));
        swkdd_descriptor *one = descriptor_from_json(v4, &err);
        CHECK(one && swkdd_descriptor_version(one) == SWKDD_FORMAT_VERSION,
              "and read when one piece was kept: %s", one ? "" : err.text);
        swkdd_descriptor_free(glued);
        swkdd_descriptor_free(one);
        json_decref(v4);
    }
    {   /* a format-2 file without `holes`: read as format 3 with format 2's default, open */
        json_t *v2 = json_loads(text, 0, NULL);
        json_t *pj = json_object_get(v2, "params");
        json_object_set_new(pj, "version", json_integer(2));
        json_object_del(pj, "holes");
        swkdd_descriptor *old = descriptor_from_json(v2, &err);
        CHECK(old && swkdd_descriptor_version(old) == SWKDD_FORMAT_VERSION &&
                  swkdd_descriptor_params(old)->holes == SWKDD_HOLES_OPEN,
              "a format-2 descriptor without holes reads as format 3, holes open");
        swkdd_descriptor_free(old);
        json_decref(v2);
    }
    CHECK(accepts_edited(text, "\"bins\": 64", "\"bins\": 63") == 0, "length mismatch rejected");
    CHECK(accepts_edited(text, "\"laplacian\": \"cotan\"", "\"laplacian\": \"x\"") == 0,
          "unknown laplacian rejected");
    CHECK(accepts_edited(text, "\"wkdd_cdf\": [", "\"wkdd_cdf\": [\"a\", ") == 0,
          "non-number rejected");
    {   /* a CDF that ends above 1, its length and order kept: only the bound is broken */
        json_t *o2 = json_loads(text, 0, NULL), *cdf = json_object_get(o2, "wkdd_cdf");
        int set = json_array_set_new(cdf, json_array_size(cdf) - 1, json_real(1.5)) == 0;
        swkdd_error ce = {0};
        swkdd_descriptor *above = set ? descriptor_from_json(o2, &ce) : NULL;
        CHECK(set && !above && strstr(ce.text, "wkdd_cdf["), "cdf above 1 rejected: %s",
              above ? "accepted" : ce.text);
        swkdd_descriptor_free(above);
        json_decref(o2);
    }
    CHECK(accepts_edited(text, "\"swkdd\": [", "\"swkdd\": [5.0, ") == 0,
          "swkdd that is not z-scored (or the wrong length) rejected");
    CHECK(accepts_edited(text, "\"file\"", "\"unknown_extra\": 1, \"file\"") == 1,
          "unknown fields are ignored");
    CHECK(accepts_edited(text, "\"cdf_range\": \"zero\"", "\"cdf_range\": \"max\"") == 0,
          "unknown cdf_range rejected");
    CHECK(accepts_edited(text, "\"cdf_range\": \"zero\"", "\"cdf_range\": 0") == 0,
          "non-string cdf_range rejected");
    /* A file written before cdf_range existed was computed with SPEC's reading (min): it
     * is read as such, and so cannot be compared with a default (zero) descriptor. */
    json_t *legacy = json_deep_copy(o);
    json_object_del(json_object_get(legacy, "params"), "cdf_range");
    swkdd_descriptor *old = descriptor_from_json(legacy, &err);
    CHECK(old && swkdd_descriptor_params(old)->cdf_range == SWKDD_CDF_RANGE_MIN,
          "a file without cdf_range reads as min");
    double dd, ss;
    CHECK(old && swkdd_compare(old, a, SWKDD_VARIANT_SWKDD, &dd, &ss, &err) < 0 &&
              strstr(err.text, "cdf_range"),
          "min against zero is refused, naming cdf_range: %s", err.text);
    swkdd_descriptor_free(old);
    json_decref(legacy);
    json_t *no_params = json_deep_copy(o);
    json_object_del(no_params, "params");
    CHECK(descriptor_from_json(no_params, &err) == NULL && strstr(err.text, "params"),
          "missing params named: %s", err.text);
    json_decref(no_params);
    swkdd_descriptor_free(a);
    swkdd_descriptor_free(b);
    swkdd_descriptor_free(c);
    swkdd_descriptor_free(lumped);
    json_decref(o);
    json_decref(lo);
    json_decref(again);
    free(text);
}

/* The spectrum reads one mode per entry (format 7, core/spectrum.c): entry j is the z-scored
 * log of the j-th non-zero eigenvalue, for the first bins of them; modes above are not
 * read; with fewer modes than bins every mode is read, by interpolation. Reference: the
 * definition computed here directly; tolerance 1e-12 (the same sums in another order). */
static void test_spectrum_reading(void)
{
    double ev[103], out[64], want[64];
    for (int i = 0; i < 103; i++) /* three zero modes (three pieces), then a rough Weyl law */
        ev[i] = i < 3 ? 0.0 : 4.0 * M_PI * (i - 2) * (1.0 + 0.2 * sin(0.7 * i));
    for (int i = 4; i < 103; i++) /* ascending */
        ev[i] = ev[i] > ev[i - 1] ? ev[i] : ev[i - 1] * 1.01;
    for (int j = 0; j < 64; j++)
        want[j] = log(ev[3 + j]);
    swkdd_zscore(want, 64);
    double worst = 0.0;
    CHECK(swkdd_spectrum_vector(ev, 103, 64, out, NULL) == 0, "a spectrum of 100 modes");
    for (int j = 0; j < 64; j++)
        worst = fmax(worst, fabs(out[j] - SWKDD_SPECTRUM_SCALE * want[j]));
    CHECK(worst < 1e-12, "entry j is the z-scored log of non-zero mode j (worst %.3g)", worst);
    double moved[103], again[64];
    memcpy(moved, ev, sizeof ev);
    moved[90] = 0.5 * (moved[89] + moved[90]); /* a mode above the 64th moves */
    swkdd_spectrum_vector(moved, 103, 64, again, NULL);
    CHECK(!memcmp(out, again, sizeof out), "modes above the 64th are not read");
    /* 20 modes into 64 entries: the first and last entries are the first and last modes,
     * and moving any one mode moves the vector */
    double few[21];
    for (int i = 0; i < 21; i++)
        few[i] = i ? 4.0 * M_PI * i * (1.0 + 0.05 * cos(i)) : 0.0; /* ascending */
    int every = swkdd_spectrum_vector(few, 21, 64, out, NULL) == 0;
    for (int i = 1; i <= 20; i++) {
        double keep = few[i];
        few[i] = i < 20 ? 0.5 * (few[i] + few[i + 1]) : few[i] * 1.1;
        every &= swkdd_spectrum_vector(few, 21, 64, again, NULL) == 0 &&
                 memcmp(out, again, sizeof out) != 0;
        few[i] = keep;
    }
    CHECK(every, "with 20 modes for 64 entries every mode is read");
    CHECK(out[0] < out[1] && out[62] < out[63], "and the vector rises from the first to the last");
}

int main(void)
{
    test_wks_weights();
    test_sampling();
    test_wkdd_against_reference();
    test_similarity_rules();
    test_json_codec();
    test_spectrum_reading();
    return check_report("test_descriptor");
}
