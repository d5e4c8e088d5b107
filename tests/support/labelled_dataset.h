/*
 * labelled_dataset.h — a labelled collection (labelled_collection.h) as the estimator's
 * training data (model/model.h): every reading's vectors, the labels as given (or a
 * seeded shuffle of them, the chance control), the class names female/male.
 */
#ifndef SWKDD_LABELLED_DATASET_H
#define SWKDD_LABELLED_DATASET_H

#include "labelled_collection.h"
#include "model.h"

typedef struct {
    model_dataset data;
    int *label;
    double *x[MODEL_READING_COUNT];
} lc_dataset;

/* shuffle_seed 0: the true labels; otherwise a Fisher-Yates shuffle of them. */
static inline void lc_dataset_make(const lc_collection *c, uint64_t shuffle_seed, lc_dataset *out)
{
    memset(out, 0, sizeof *out);
    out->data.n = c->n;
    out->data.bins = swkdd_descriptor_bins(c->desc[0]);
    out->label = malloc((size_t)c->n * sizeof *out->label);
    memcpy(out->label, c->label, (size_t)c->n * sizeof *out->label);
    if (shuffle_seed) {
        perturb_rng rng = {shuffle_seed * 0x9E3779B97F4A7C15ULL + 1};
        for (int i = c->n - 1; i > 0; i--) {
            int j = (int)(perturb_uniform(&rng) * (i + 1)) % (i + 1), t = out->label[i];
            out->label[i] = out->label[j];
            out->label[j] = t;
        }
    }
    out->data.label = out->label;
    out->data.class_name[0] = "female";
    out->data.class_name[1] = "male";
    for (int r = 0; r < MODEL_READING_COUNT; r++) {
        int dim = model_reading_dim((model_reading)r, out->data.bins);
        out->x[r] = malloc((size_t)c->n * dim * sizeof(double));
        for (int i = 0; i < c->n; i++)
            model_reading_vector(c->desc[i], (model_reading)r, out->x[r] + (size_t)i * dim);
        out->data.x[r] = out->x[r];
    }
}

static inline void lc_dataset_free(lc_dataset *d)
{
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        free(d->x[r]);
    free(d->label);
    memset(d, 0, sizeof *d);
}

#endif
