/*
 * folds.c — stratified fold assignment and the inner cross-validation's grid search.
 *
 * The folds: each class's members are shuffled with the seeded generator and dealt to the
 * folds in turn, so every fold holds its share of each class. The inner search: for each
 * (C, gamma) of the grid, every inner fold is fitted on the others and scored on itself;
 * the point whose pooled decision values give the highest AUC wins (the first in grid
 * order, smaller C then smaller gamma, on ties). Everything it sees are the rows it is
 * handed: called on an outer training fold, nothing of the outer test fold enters.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

void model_stratified_folds(const int *label, int n, int k, model_rng *rng, int *fold)
{
    int *members = malloc((size_t)(n > 0 ? n : 1) * sizeof *members);
    if (!members) {
        for (int i = 0; i < n; i++)
            fold[i] = i % k;
        return;
    }
    int next = 0;
    for (int c = 0; c < 2; c++) {
        int m = 0;
        for (int i = 0; i < n; i++)
            if ((label[i] != 0) == c)
                members[m++] = i;
        for (int i = m - 1; i > 0; i--) {
            int j = model_rng_below(rng, i + 1), t = members[i];
            members[i] = members[j];
            members[j] = t;
        }
        for (int i = 0; i < m; i++)
            fold[members[i]] = (next++) % k;
    }
    free(members);
}

double model_grid_c(int i)
{
    return ldexp(1.0, -3 + 2 * i);
}

double model_grid_gamma(int j, int dim)
{
    return ldexp(1.0, -4 + 2 * j) / dim;
}

/* Decision values dec[m] of rows idx[0..m) by `folds`-fold CV at (C, gamma). */
static int cv_decisions(const double *x, int dim, const int *label, const int *idx, int m,
                        const int *fold, int folds, double C, double gamma, double *dec)
{
    int *train = malloc((size_t)m * sizeof *train);
    if (!train)
        return MODEL_ERR_NOMEM;
    int rc = MODEL_OK;
    for (int f = 0; f < folds && rc == MODEL_OK; f++) {
        int mt = 0;
        for (int i = 0; i < m; i++)
            if (fold[i] != f)
                train[mt++] = idx[i];
        model_svm s;
        rc = model_svm_fit(x, dim, label, train, mt, C, gamma, &s);
        for (int i = 0; i < m && rc == MODEL_OK; i++)
            if (fold[i] == f)
                dec[i] = model_svm_decision(&s, x + (size_t)idx[i] * dim);
        model_svm_clear(&s);
    }
    free(train);
    return rc;
}

int model_inner_search(const double *x, int dim, const int *label, const int *idx, int m,
                       int folds, uint64_t seed, double *C, double *gamma, double *auc,
                       double *dec)
{
    int *sub = malloc((size_t)m * sizeof *sub), *fold = malloc((size_t)m * sizeof *fold);
    double *trial = malloc((size_t)m * sizeof *trial);
    int rc = sub && fold && trial ? MODEL_OK : MODEL_ERR_NOMEM;
    double best = -1;
    if (rc == MODEL_OK) {
        for (int i = 0; i < m; i++)
            sub[i] = label[idx[i]];
        model_rng rng;
        model_rng_seed(&rng, seed);
        model_stratified_folds(sub, m, folds, &rng, fold);
    }
    for (int i = 0; i < MODEL_GRID_C && rc == MODEL_OK; i++)
        for (int j = 0; j < MODEL_GRID_GAMMA && rc == MODEL_OK; j++) {
            double c = model_grid_c(i), g = model_grid_gamma(j, dim);
            rc = cv_decisions(x, dim, label, idx, m, fold, folds, c, g, trial);
            double a = rc == MODEL_OK ? model_auc(trial, sub, m) : 0;
            if (rc == MODEL_OK && a > best) {
                best = a;
                *C = c;
                *gamma = g;
                memcpy(dec, trial, (size_t)m * sizeof *dec);
            }
        }
    *auc = best;
    free(sub);
    free(fold);
    free(trial);
    return rc;
}
