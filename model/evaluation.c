/*
 * evaluation.c — the nested cross-validation that gives the honest out-of-fold
 * probabilities: stratified, seeded outer folds; inside each outer training fold and for
 * each reading, C and gamma are chosen by the inner CV (folds.c), Platt's sigmoid is fitted
 * on that inner CV's decision values, the machine is refitted on the whole training fold
 * and the outer test fold is scored. The reading is chosen inside the outer loop too: the
 * one with the best inner-CV AUC on that training fold; its test-fold probabilities make
 * the "selected" evaluation, the AUC of the whole procedure that the final model follows.
 */
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

typedef struct {
    const model_dataset *data;
    const model_options *opt;
    const int *fold;
    double *oof[MODEL_READING_COUNT];
    double *selected;
    int *votes;
} outer_ctx;

/* One reading on one outer fold: the test rows' probabilities into oof; inner AUC out. */
static int reading_on_fold(const outer_ctx *c, model_reading r, const int *train, int mt,
                           const int *test, int mtest, uint64_t seed, double *inner_auc)
{
    int dim = model_reading_dim(r, c->data->bins);
    const double *x = c->data->x[r];
    double C, gamma, a, b;
    double *dec = malloc((size_t)mt * sizeof *dec);
    int *lab = malloc((size_t)mt * sizeof *lab);
    int rc = dec && lab ? MODEL_OK : MODEL_ERR_NOMEM;
    if (rc == MODEL_OK)
        rc = model_inner_search(x, dim, c->data->label, train, mt, c->opt->inner_folds, seed, &C,
                                &gamma, inner_auc, dec);
    model_svm s = {0};
    if (rc == MODEL_OK) {
        for (int i = 0; i < mt; i++)
            lab[i] = c->data->label[train[i]];
        model_platt_fit(dec, lab, mt, &a, &b);
        rc = model_svm_fit(x, dim, c->data->label, train, mt, C, gamma, &s);
    }
    for (int i = 0; i < mtest && rc == MODEL_OK; i++)
        c->oof[r][test[i]] = model_platt_prob(a, b, model_svm_decision(&s, x + (size_t)test[i] * dim));
    model_svm_clear(&s);
    free(dec);
    free(lab);
    return rc;
}

static int outer_fold(const outer_ctx *c, int f, int *train, int *test)
{
    int n = c->data->n, mt = 0, mtest = 0;
    for (int i = 0; i < n; i++) {
        if (c->fold[i] == f)
            test[mtest++] = i;
        else
            train[mt++] = i;
    }
    uint64_t seed = c->opt->seed + 1000u * (uint64_t)(f + 1);
    int best = -1;
    double best_auc = -1;
    for (int r = 0; r < MODEL_READING_COUNT; r++) {
        if (!c->data->x[r] || !(c->opt->readings & (1u << r)))
            continue;
        double inner;
        int rc = reading_on_fold(c, (model_reading)r, train, mt, test, mtest, seed, &inner);
        if (rc != MODEL_OK)
            return rc;
        if (inner > best_auc) {
            best_auc = inner;
            best = r;
        }
    }
    c->votes[best]++;
    for (int i = 0; i < mtest; i++)
        c->selected[test[i]] = c->oof[best][test[i]];
    return MODEL_OK;
}

/* AUC, interval, ROC and confusion matrix of the out-of-fold probabilities in e->oof. */
int model_summarise(model_evaluation *e, const int *label, int n, const model_options *opt,
                    uint64_t seed)
{
    e->evaluated = 1;
    e->auc = model_auc(e->oof, label, n);
    model_auc_interval(e->oof, label, n, opt->bootstrap, seed, &e->auc_lo, &e->auc_hi);
    e->roc = model_roc(e->oof, label, n, &e->npoints);
    memset(e->confusion, 0, sizeof e->confusion);
    for (int i = 0; i < n; i++)
        e->confusion[label[i] ? 1 : 0][e->oof[i] >= 0.5 ? 1 : 0]++;
    return e->roc ? MODEL_OK : MODEL_ERR_NOMEM;
}

int model_nested_cv(const model_dataset *data, const model_options *opt, model_training *t)
{
    int n = data->n;
    int *fold = malloc((size_t)n * sizeof *fold), *train = malloc((size_t)n * sizeof *train),
        *test = malloc((size_t)n * sizeof *test);
    int rc = fold && train && test ? MODEL_OK : MODEL_ERR_NOMEM;
    outer_ctx c = {data, opt, fold, {0}, NULL, t->fold_reading_votes};
    t->selected.oof = calloc((size_t)n, sizeof(double));
    c.selected = t->selected.oof;
    if (!c.selected)
        rc = MODEL_ERR_NOMEM;
    for (int r = 0; r < MODEL_READING_COUNT && rc == MODEL_OK; r++) {
        if (!data->x[r] || !(opt->readings & (1u << r)))
            continue;
        c.oof[r] = t->reading[r].oof = calloc((size_t)n, sizeof(double));
        if (!c.oof[r])
            rc = MODEL_ERR_NOMEM;
    }
    if (rc == MODEL_OK) {
        model_rng rng;
        model_rng_seed(&rng, opt->seed);
        model_stratified_folds(data->label, n, opt->outer_folds, &rng, fold);
    }
    for (int f = 0; f < opt->outer_folds && rc == MODEL_OK; f++)
        rc = outer_fold(&c, f, train, test);
    for (int r = 0; r < MODEL_READING_COUNT && rc == MODEL_OK; r++)
        if (c.oof[r])
            rc = model_summarise(&t->reading[r], data->label, n, opt, opt->seed + 31u * (r + 1));
    if (rc == MODEL_OK)
        rc = model_summarise(&t->selected, data->label, n, opt, opt->seed + 997u);
    free(fold);
    free(train);
    free(test);
    return rc;
}
