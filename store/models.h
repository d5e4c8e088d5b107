/*
 * models.h — the estimator's models table (schema 010) and the labelled records a model
 * is trained on: one row per trained model of an attribute, versions counting up.
 */
#ifndef SWKDD_MODELS_H
#define SWKDD_MODELS_H

#include <jansson.h>
#include <stdint.h>

#include "store.h"

/* The attributes a model can be trained for (skulls columns): "sex", "population". */
int models_attribute_valid(const char *attribute);

typedef struct {
    int n, bins;
    char (*id)[SKULL_ID_SIZE];
    char (*updated_at)[TIME_SIZE];
    char **value;                      /* the attribute's value, per record */
    double *vec[SWKDD_VARIANT_COUNT];  /* n * bins raw vectors per variant */
} labelled_set;

/* The records whose attribute is set (for sex: female or male, not unknown), in pk order,
 * with their raw vectors. 0 or -1. */
/* The records a model of the attribute is trained on: every labelled one, up to
 * MODELS_MAX_PER_CLASS of each class (beyond that the first by id, which being random is a
 * sample that stays the same for the same records): the nested cross-validation of an SVM
 * costs more than the square of its records, and a million labelled records would keep
 * the trainer busy for days. */
#define MODELS_MAX_PER_CLASS 500
int models_labelled(store_conn *c, const char *attribute, labelled_set *out, swkdd_error *e);
void labelled_set_free(labelled_set *s);
/* The SHA-256 of the ids, versions and values of those records (the set a model is
 * trained on): cheap, no vectors read. */
int models_labelled_signature(store_conn *c, const char *attribute, char out[65], swkdd_error *e);

typedef struct {
    char attribute[32];
    int64_t version;
    char *reading;
    double c, gamma, auc, auc_lo, auc_hi;
    char *classifier, *evaluation, *counts, *records, *signature;
    char trained_at[TIME_SIZE];
    int64_t seed;
} model_row;

/* Inserts the row with the next version of its attribute (set in row->version); inside
 * the caller's transaction on the writer. */
int models_insert(store_conn *w, model_row *row, swkdd_error *e);
/* The latest model of the attribute: 1 found (out filled, free with model_row_free), 0. */
int models_latest(store_conn *c, const char *attribute, model_row *out, swkdd_error *e);
void model_row_free(model_row *r);

#endif
