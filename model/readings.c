/*
 * readings.c — the vectors a classifier can be trained on: each ranking's comparable
 * vector (the one distances are taken on, swkdd_descriptor_comparable) and the four
 * concatenated, spectrum first.
 */
#include <stdlib.h>
#include <string.h>

#include "model.h"

static const char *const names[MODEL_READING_COUNT] = {"spectrum", "swkdd", "wkdd_cdf",
                                                       "wkdd_svd", "concat"};
static const swkdd_variant variants[4] = {SWKDD_VARIANT_SPECTRUM, SWKDD_VARIANT_SWKDD,
                                          SWKDD_VARIANT_CDF, SWKDD_VARIANT_SVD};

const char *model_reading_name(model_reading r)
{
    return (unsigned)r < MODEL_READING_COUNT ? names[r] : "unknown";
}

int model_reading_from_name(const char *name, model_reading *out)
{
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        if (name && !strcmp(name, names[r])) {
            *out = (model_reading)r;
            return 0;
        }
    return -1;
}

int model_reading_dim(model_reading r, int bins)
{
    return r == MODEL_READING_CONCAT ? 4 * bins : bins;
}

void model_reading_from_comparable(const double *const comparable[SWKDD_VARIANT_COUNT],
                                   model_reading r, int bins, double *out)
{
    if (r != MODEL_READING_CONCAT) {
        memcpy(out, comparable[variants[r]], (size_t)bins * sizeof *out);
        return;
    }
    for (int i = 0; i < 4; i++)
        memcpy(out + (size_t)i * bins, comparable[variants[i]], (size_t)bins * sizeof *out);
}

void model_reading_vector(const swkdd_descriptor *d, model_reading r, double *out)
{
    int bins = swkdd_descriptor_bins(d);
    double *buf = malloc((size_t)SWKDD_VARIANT_COUNT * bins * sizeof *buf);
    if (!buf)
        return;
    const double *comp[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        swkdd_descriptor_comparable(d, (swkdd_variant)v, buf + (size_t)v * bins);
        comp[v] = buf + (size_t)v * bins;
    }
    model_reading_from_comparable(comp, r, bins, out);
    free(buf);
}
