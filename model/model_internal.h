/*
 * model_internal.h — what the estimator room's files share and nobody outside uses: the
 * seeded generator, stratified folds, one standardised RBF C-SVC fit, Platt's sigmoid,
 * ROC and AUC with the bootstrap interval.
 */
#ifndef SWKDD_MODEL_INTERNAL_H
#define SWKDD_MODEL_INTERNAL_H

#include <stdint.h>

#include "model.h"

/* xorshift64*: the room's only randomness, seeded by the caller. */
typedef struct {
    uint64_t s;
} model_rng;

static inline void model_rng_seed(model_rng *r, uint64_t seed)
{
    r->s = seed * 0x9E3779B97F4A7C15ULL + 0xD1B54A32D192ED03ULL;
    if (!r->s)
        r->s = 1;
}

static inline uint64_t model_rng_next(model_rng *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 2685821657736338717ULL;
}

/* Uniform in [0, n). */
static inline int model_rng_below(model_rng *r, int n)
{
    return (int)((model_rng_next(r) >> 11) % (uint64_t)n);
}

/* fold[i] in [0, k) for each of the n items, each class dealt round-robin after a seeded
 * shuffle so that every fold holds its share of each class. */
void model_stratified_folds(const int *label, int n, int k, model_rng *rng, int *fold);

/* A fitted RBF C-SVC on vectors standardised with their training set's mean and sd;
 * the decision value is positive towards class 1. */
typedef struct {
    int dim, nsv;
    double *mean, *sd, *sv, *coef;
    double rho, gamma, C;
} model_svm;

/* Fits on the rows idx[0..m) of x (n x dim) with labels label[]; 0 or a model_status. */
int model_svm_fit(const double *x, int dim, const int *label, const int *idx, int m, double C,
                  double gamma, model_svm *out);
void model_svm_clear(model_svm *s);
/* The decision value of a raw (not yet standardised) vector. */
double model_svm_decision(const model_svm *s, const double *x);
/* The decision value of a vector already standardised. */
double model_svm_decision_std(const model_svm *s, const double *z);
void model_standardise(const double *x, int dim, const double *mean, const double *sd, double *z);

/* Platt's sigmoid on decision values (Lin, Lin and Weng's Newton method, as LIBSVM). */
void model_platt_fit(const double *dec, const int *label, int n, double *a, double *b);
double model_platt_prob(double a, double b, double dec);

/* AUC of scores for class 1 (ties count one half). */
double model_auc(const double *score, const int *label, int n);
/* ROC points from the highest threshold down, (0,0) first, (1,1) last; malloc'ed. */
model_roc_point *model_roc(const double *score, const int *label, int n, int *npoints);
/* Percentile 95 % interval of the AUC over `resamples` stratified bootstrap resamples. */
void model_auc_interval(const double *score, const int *label, int n, int resamples,
                        uint64_t seed, double *lo, double *hi);

/* The grid searched by the inner CV for a reading of dim features. */
#define MODEL_GRID_C 6     /* log2 C = -3, -1, 1, 3, 5, 7 */
#define MODEL_GRID_GAMMA 4 /* log2 (gamma dim) = -4, -2, 0, 2 */
double model_grid_c(int i);
double model_grid_gamma(int j, int dim);

/* Inner CV over the grid on the rows idx[0..m): the best (C, gamma) by pooled decision
 * value AUC (first in grid order on ties), that AUC, and each row's cross-validated
 * decision value at the best point (dec[m], for Platt's fit). */
int model_inner_search(const double *x, int dim, const int *label, const int *idx, int m,
                       int folds, uint64_t seed, double *C, double *gamma, double *auc,
                       double *dec);

/* Typicality: mean distance (RMS over features) from z to its k nearest among ref[nref],
 * leaving out index `exclude` (or -1). */
double model_knn_distance(const double *ref, int nref, int dim, const double *z, int k,
                          int exclude);

/* The nested CV (evaluation.c): fills t->reading[] and t->selected, t->fold_reading_votes. */
int model_nested_cv(const model_dataset *data, const model_options *opt, model_training *t);

/* The final classifier on every row of data in reading r (classifier.c). */
int model_fit_final(const model_dataset *data, const model_options *opt, model_reading r,
                    model_classifier **out, double *C, double *gamma, double *inner_auc);
/* The labelled references' LOO k-NN distances, ascending, and the atypical distance. */
int model_fill_typicality(model_classifier *m);
#endif
