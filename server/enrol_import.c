/*
 * enrol_import.c — descriptors computed elsewhere, checked before they are taken (see
 * enrol_import.h).
 */
#include "enrol_import.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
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

typedef struct {
    uint64_t hash;
    int index;
} keyed;

static int cmp_keyed(const void *a, const void *b)
{
    const keyed *x = a, *y = b;
    if (x->hash != y->hash)
        return x->hash < y->hash ? -1 : 1;
    return (x->index > y->index) - (x->index < y->index);
}

static int below_rate(uint64_t hash, double rate)
{
    return rate >= 1.0 || (rate > 0.0 && (double)hash < rate * 18446744073709551616.0);
}

/* None drawn has a descriptor: the first in rising order of hash that has one, asking the
 * probe about 1, 2, 4, ... entries not yet asked at a time. 1 when found, 0 when none has
 * one, -1 with the probe's error. */
static int pick_fallback(const keyed *order, int n, const unsigned char *asked,
                         enrol_import_probe probe, void *ctx, unsigned char *want,
                         unsigned char *has, unsigned char *picked, swkdd_error *e)
{
    int at = 0;
    for (int round = 1; at < n; round = round < n ? 2 * round : n) {
        memset(want, 0, (size_t)n);
        int start = at, wanted = 0;
        for (; at < n && wanted < round; at++)
            if (!asked[order[at].index]) {
                want[order[at].index] = 1;
                wanted++;
            }
        if (!wanted)
            return 0;
        if (probe(ctx, want, has, e) < 0)
            return -1;
        for (int k = start; k < at; k++)
            if (want[order[k].index] && has[order[k].index]) {
                picked[order[k].index] = 1;
                return 1;
            }
    }
    return 0;
}

int enrol_import_sample(uint64_t seed, double rate, const char *const *keys, int n,
                        enrol_import_probe probe, void *ctx, unsigned char *picked,
                        swkdd_error *e)
{
    if (n <= 0)
        return 0;
    memset(picked, 0, (size_t)n);
    if (!(rate > 0.0))
        return 0;
    keyed *order = malloc((size_t)n * sizeof *order);
    unsigned char *drawn = calloc((size_t)n, 1), *want = calloc((size_t)n, 1),
                  *has = calloc((size_t)n, 1);
    int count = 0, ndrawn = 0;
    if (!order || !drawn || !want || !has)
        count = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the batch's sample)");
    for (int i = 0; count == 0 && i < n; i++) {
        order[i] = (keyed){sample_hash(seed, keys[i]), i};
        drawn[i] = (unsigned char)below_rate(order[i].hash, rate);
        ndrawn += drawn[i];
    }
    if (count == 0 && ndrawn && probe && probe(ctx, drawn, has, e) < 0)
        count = -1;
    for (int i = 0; count >= 0 && i < n; i++) {
        picked[i] = drawn[i] && (!probe || has[i]);
        count += picked[i];
    }
    if (count == 0) {
        qsort(order, (size_t)n, sizeof *order, cmp_keyed);
        if (probe)
            count = pick_fallback(order, n, drawn, probe, ctx, want, has, picked, e);
        else {
            picked[order[0].index] = 1;
            count = 1;
        }
    }
    if (count < 0)
        memset(picked, 0, (size_t)n);
    free(order);
    free(drawn);
    free(want);
    free(has);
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
