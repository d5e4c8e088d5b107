/*
 * fuzz_descriptor_json.c — libFuzzer target: the descriptor JSON reader
 * (descriptor_from_json, common/descriptor_json.c). It parses what `swkdd describe --json`
 * wrote, and the daemon enrols and searches with it without recomputing anything, so it
 * is the gate that keeps implausible vectors out of a database.
 *
 * The input goes through jansson and then descriptor_from_json. Properties, beyond no
 * crash / report / leak / hang:
 *   - a refusal names its reason;
 *   - an accepted descriptor writes back (descriptor_to_json) to JSON that reads back to
 *     the same descriptor: parameters, eigenvalues and the three vectors bit for bit,
 *     the stats' vertex count, and so the same warnings;
 *   - it compares to itself with distance 0 for every variant.
 */
#include "fuzz_assert.h"

#include <string.h>

#include "descriptor_json.h"

static int fdj_same_vectors(const swkdd_descriptor *a, const swkdd_descriptor *b)
{
    int ka = 0, kb = 0;
    const double *ea = swkdd_descriptor_eigenvalues(a, &ka);
    const double *eb = swkdd_descriptor_eigenvalues(b, &kb);
    int bins = swkdd_descriptor_bins(a);
    if (ka != kb || bins != swkdd_descriptor_bins(b) || memcmp(ea, eb, (size_t)ka * sizeof *ea))
        return 0;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        if (memcmp(swkdd_descriptor_vector(a, (swkdd_variant)v),
                   swkdd_descriptor_vector(b, (swkdd_variant)v), (size_t)bins * sizeof(double)))
            return 0;
    return 1;
}

static void fdj_round_trip(const swkdd_descriptor *d)
{
    json_t *o = descriptor_to_json(d, "f.obj", "obj", 0);
    FUZZ_ASSERT(o != NULL, "an accepted descriptor does not write");
    if (!o)
        return;
    char *text = json_dumps(o, JSON_REAL_PRECISION(17));
    json_decref(o);
    json_t *j = text ? json_loads(text, 0, NULL) : NULL;
    free(text);
    swkdd_error e = {0};
    swkdd_descriptor *back = j ? descriptor_from_json(j, &e) : NULL;
    json_decref(j);
    FUZZ_ASSERT(back != NULL, "a written descriptor does not read back: %s", e.text);
    if (!back)
        return;
    FUZZ_ASSERT(fdj_same_vectors(d, back), "the vectors changed in a round trip");
    FUZZ_ASSERT(swkdd_check_comparable(d, back, &e) == 0, "the parameters changed: %s", e.text);
    FUZZ_ASSERT(swkdd_descriptor_stats(d)->vertices == swkdd_descriptor_stats(back)->vertices &&
                    swkdd_descriptor_warnings(d) == swkdd_descriptor_warnings(back),
                "the stats' vertex count or the warnings changed in a round trip");
    swkdd_descriptor_free(back);
}

int fuzz_descriptor_json(const uint8_t *data, size_t size)
{
    json_t *j = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, NULL);
    if (!j)
        return 0;
    swkdd_error e = {0};
    swkdd_descriptor *d = descriptor_from_json(j, &e);
    json_decref(j);
    if (!d) {
        FUZZ_ASSERT(e.code != SWKDD_OK && e.text[0], "a descriptor refused without a reason");
        return 0;
    }
    fdj_round_trip(d);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        double dist = -1.0;
        FUZZ_ASSERT(swkdd_compare(d, d, (swkdd_variant)v, &dist, NULL, &e) == 0 && dist == 0.0,
                    "variant %d: distance to itself %g", v, dist);
    }
    swkdd_descriptor_free(d);
    return 0;
}

#ifndef FUZZ_REPLAY
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_descriptor_json(data, size);
}
#endif
