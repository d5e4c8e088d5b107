/*
 * enrol_import.c — descriptors computed elsewhere, checked before they are taken (see
 * enrol_import.h).
 */
#include "enrol_import.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "sha256.h"

swkdd_descriptor *enrol_import_read(const registry *reg, const json_t *obj, const char *sha,
                                    swkdd_error *e)
{
    const char *named = json_string_value(json_object_get(obj, "mesh_sha256"));
    if (!named) {
        app_error_set(e, SWKDD_ERR_PARSE, "the descriptor names no mesh (\"mesh_sha256\" is "
                      "missing); write it with swkdd describe --out");
        return NULL;
    }
    if (strcmp(named, sha)) {
        app_error_set(e, SWKDD_ERR_MISMATCH, "the descriptor is of the mesh with SHA-256 "
                      "%.64s, not of this one (%s)", named, sha);
        return NULL;
    }
    swkdd_descriptor *d = descriptor_from_json(obj, e);
    if (d && registry_check_descriptor(reg, d, e) < 0) {
        swkdd_descriptor_free(d);
        return NULL;
    }
    return d;
}

/* The first 8 bytes of SHA-256("seed:key") as a number: uniform, and fixed by the seed. */
static uint64_t sample_hash(uint64_t seed, const char *key)
{
    char text[4200];
    unsigned char digest[32];
    int len = snprintf(text, sizeof text, "%llu:%.4096s", (unsigned long long)seed, key);
    sha256_state c;
    sha256_begin(&c);
    sha256_add(&c, text, (size_t)len);
    sha256_end(&c, digest);
    uint64_t h = 0;
    for (int i = 0; i < 8; i++)
        h = h << 8 | digest[i];
    return h;
}

int enrol_import_sample(uint64_t seed, double rate, const char *const *keys, int n,
                        unsigned char *picked)
{
    int count = 0, lowest = -1;
    uint64_t lowest_h = UINT64_MAX;
    for (int i = 0; i < n; i++) {
        uint64_t h = sample_hash(seed, keys[i]);
        picked[i] = rate >= 1.0 || (rate > 0.0 && (double)h < rate * 18446744073709551616.0);
        count += picked[i];
        if (lowest < 0 || h < lowest_h) {
            lowest = i;
            lowest_h = h;
        }
    }
    if (!count && lowest >= 0 && rate > 0.0) {
        picked[lowest] = 1;
        count = 1;
    }
    return count;
}

uint64_t enrol_import_seed(void)
{
    uint64_t s = 0;
    if (getrandom(&s, sizeof s, 0) == (ssize_t)sizeof s)
        return s;
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (uint64_t)t.tv_sec * 1000000007u ^ (uint64_t)t.tv_nsec;
}

typedef struct {
    double diff, given, mine;
    char where[48];
} largest_diff;

static void compare_entries(const char *name, const double *a, const double *b, int n,
                            double tolerance, largest_diff *worst, int *beyond)
{
    for (int i = 0; i < n; i++) {
        double diff = fabs(a[i] - b[i]);
        double scale = fmax(1.0, fmax(fabs(a[i]), fabs(b[i])));
        if (!(diff <= tolerance * scale))
            *beyond = 1;
        if (!worst->where[0] || !(diff <= worst->diff)) { /* NaN counts as the largest */
            worst->diff = diff;
            worst->given = a[i];
            worst->mine = b[i];
            snprintf(worst->where, sizeof worst->where, "%s[%d]", name, i);
        }
    }
}

int enrol_import_verify(const registry *reg, const void *bytes, size_t size, swkdd_format hint,
                        const swkdd_read_limits *limits, const swkdd_descriptor *given,
                        double tolerance, swkdd_error *e)
{
    swkdd_descriptor *mine = swkdd_describe_bytes(bytes, size, hint, limits,
                                                  registry_params(reg), e);
    if (!mine)
        return -1;
    largest_diff worst = {0, 0, 0, ""};
    int beyond = 0, bins = swkdd_descriptor_bins(given), k1 = 0, k2 = 0;
    if (swkdd_descriptor_bins(mine) != bins)
        beyond = 1;
    for (int v = 0; !beyond && v < SWKDD_VARIANT_COUNT; v++)
        compare_entries(swkdd_variant_name((swkdd_variant)v),
                        swkdd_descriptor_vector(given, (swkdd_variant)v),
                        swkdd_descriptor_vector(mine, (swkdd_variant)v), bins, tolerance,
                        &worst, &beyond);
    const double *ev1 = swkdd_descriptor_eigenvalues(given, &k1);
    const double *ev2 = swkdd_descriptor_eigenvalues(mine, &k2);
    if (k1 != k2)
        beyond = 1;
    else
        compare_entries("eigenvalues", ev1, ev2, k1, tolerance, &worst, &beyond);
    swkdd_descriptor_free(mine);
    if (!beyond)
        return 0;
    if (!worst.where[0])
        return app_error_set(e, SWKDD_ERR_MISMATCH, "the descriptor's lengths differ from "
                             "the one described here (%d bins, %d eigenvalues)", bins, k1);
    return app_error_set(e, SWKDD_ERR_MISMATCH,
                         "differs from its mesh described again: largest difference at %s, "
                         "%.10g given, %.10g here (%.2g; tolerance %g relative)", worst.where,
                         worst.given, worst.mine, worst.diff, tolerance);
}
