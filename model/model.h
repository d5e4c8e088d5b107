/*
 * model.h — the estimator's room: trains a two-class classifier (sex, or any categorical
 * field with two classes) on descriptor vectors and labels, evaluates it honestly by
 * nested, stratified, seeded cross-validation, and answers estimates with a probability
 * and the query's typicality. Pure computation: no SQLite, no HTTP (docs/estimation.md).
 *
 * The classifier is LIBSVM's C-SVC with an RBF kernel on per-feature standardised
 * vectors of one reading; probabilities by Platt scaling fitted here (model/platt.c) on
 * cross-validated decision values with this room's own seeded generator, so that training
 * never touches the C library's rand() and runs on any thread.
 */
#ifndef SWKDD_MODEL_H
#define SWKDD_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "swkdd.h"

/* The vectors a classifier may be trained on: the four rankings' comparable vectors
 * (swkdd_descriptor_comparable) and their concatenation. */
typedef enum {
    MODEL_READING_SPECTRUM = 0,
    MODEL_READING_SWKDD = 1,
    MODEL_READING_CDF = 2,
    MODEL_READING_SVD = 3,
    MODEL_READING_CONCAT = 4
} model_reading;
#define MODEL_READING_COUNT 5

const char *model_reading_name(model_reading r); /* "spectrum", ..., "concat" */
int model_reading_from_name(const char *name, model_reading *out);
int model_reading_dim(model_reading r, int bins);
/* Writes the reading's raw vector (model_reading_dim values) of d to out. */
void model_reading_vector(const swkdd_descriptor *d, model_reading r, double *out);
/* The same from the four comparable vectors (indexed by swkdd_variant), bins each. */
void model_reading_from_comparable(const double *const comparable[SWKDD_VARIANT_COUNT],
                                   model_reading r, int bins, double *out);

typedef enum {
    MODEL_OK = 0,
    MODEL_ERR_USAGE,     /* bad options or data */
    MODEL_ERR_CLASSES,   /* not exactly two classes */
    MODEL_ERR_TOO_FEW,   /* a class below the minimum per class */
    MODEL_ERR_NOMEM,
    MODEL_ERR_NUMERIC    /* LIBSVM refused the problem */
} model_status;

typedef struct {
    int outer_folds;            /* default 5 */
    int inner_folds;            /* default 4 */
    int bootstrap;              /* AUC interval resamples, default 2000 */
    uint64_t seed;              /* default 1 */
    int min_per_class;          /* default 20 */
    int knn;                    /* typicality neighbours, default 5 */
    double atypical_percentile; /* default 99 */
    unsigned readings;          /* bit set of readings to evaluate, default all */
} model_options;

void model_options_init(model_options *o);

/* Training data: n labelled records (label 0 or 1), and for each reading either NULL
 * (not evaluated) or n * model_reading_dim(r, bins) raw values, row-major. */
typedef struct {
    int n, bins;
    const int *label;
    const double *x[MODEL_READING_COUNT];
    const char *class_name[2]; /* e.g. "female", "male" */
} model_dataset;

typedef struct {
    double fpr, tpr, threshold;
} model_roc_point;

/* The out-of-fold result of one reading (or of the whole procedure that picks one). */
typedef struct {
    int evaluated;
    double auc, auc_lo, auc_hi; /* AUC and its 95 % stratified bootstrap interval */
    int npoints;
    model_roc_point *roc;
    double *oof;                /* n out-of-fold probabilities of class 1 */
    int confusion[2][2];        /* [true class][predicted class] at posterior 0.5 */
    double C, gamma;            /* chosen by inner CV on all records (the final fit's) */
    double inner_auc;           /* that inner CV's AUC on all records */
} model_evaluation;

/* A trained classifier, self-contained: standardisation, support vectors, Platt's
 * sigmoid and the labelled reference vectors for typicality. */
typedef struct {
    model_reading reading;
    int dim, bins;
    double *mean, *sd;          /* standardisation, dim each */
    double C, gamma, rho;
    int nsv;
    double *sv, *coef;          /* nsv * dim standardised support vectors, nsv coefficients */
    double platt_a, platt_b;    /* P(class 1 | f) = 1 / (1 + exp(a f + b)) */
    int nref, knn;
    double *ref;                /* nref * dim standardised labelled vectors */
    double *ref_knn;            /* each one's leave-one-out mean k-NN distance, ascending */
    double atypical_percentile, atypical_distance;
    char class_name[2][64];
    int count[2];
} model_classifier;

typedef struct {
    int n, count[2];
    model_evaluation reading[MODEL_READING_COUNT];
    model_evaluation selected;     /* the reading chosen inside each outer fold */
    int fold_reading_votes[MODEL_READING_COUNT]; /* outer folds that chose each reading */
    model_reading chosen;          /* chosen by inner CV on all records: the final model's */
    model_classifier *final;
    model_options options;
} model_training;

/* Trains and evaluates. On failure returns the status and writes a message naming the
 * problem (e.g. the counts per class) to err; out is then empty. */
model_status model_train(const model_dataset *data, const model_options *opt,
                         model_training *out, char *err, size_t err_size);
void model_training_free(model_training *t);

typedef struct {
    int cls;               /* the class estimated */
    double probability;    /* of that class */
    double p_class1;
    double distance;       /* mean distance to the k nearest labelled vectors */
    double percentile;     /* of that distance among the labelled skulls' own (LOO) */
    int atypical;          /* distance above the atypical percentile's */
} model_estimate;

/* Estimates the class of one raw reading vector (model_reading_dim values). exclude: the
 * index of a labelled reference to leave out of the typicality (the query itself), or -1. */
void model_classify(const model_classifier *m, const double *x, int exclude,
                    model_estimate *out);

/* The classifier as JSON text (malloc'ed; NULL on allocation failure) and back. */
char *model_classifier_to_json(const model_classifier *m);
model_classifier *model_classifier_from_json(const char *text, char *err, size_t err_size);
void model_classifier_free(model_classifier *m);

/* The evaluation as JSON text: per reading ROC points, AUC and interval, confusion
 * matrix, chosen C and gamma; the selected procedure's; the chosen reading. */
char *model_training_summary_json(const model_training *t);

#endif
