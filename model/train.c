/*
 * train.c — model_train: checks the labels (two classes, the minimum per class), runs the
 * nested CV over the readings asked for, then chooses the final model's reading by an
 * inner CV on all the records (the same rule the outer loop applied to each training
 * fold) and fits it.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

void model_options_init(model_options *o)
{
    o->outer_folds = 5;
    o->inner_folds = 4;
    o->bootstrap = 2000;
    o->seed = 1;
    o->min_per_class = 20;
    o->knn = 5;
    o->atypical_percentile = 99.0;
    o->readings = (1u << MODEL_READING_COUNT) - 1;
}

static void evaluation_free(model_evaluation *e)
{
    free(e->roc);
    free(e->oof);
    memset(e, 0, sizeof *e);
}

void model_training_free(model_training *t)
{
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        evaluation_free(&t->reading[r]);
    evaluation_free(&t->selected);
    model_classifier_free(t->final);
    memset(t, 0, sizeof *t);
}

static model_status check_input(const model_dataset *data, const model_options *opt, int count[2],
                                char *err, size_t err_size)
{
    if (opt->outer_folds < 2 || opt->inner_folds < 2 || opt->min_per_class < 2 || opt->knn < 1 ||
        opt->knn > 64 || opt->bootstrap < 0 || data->n < 0 || data->bins < 1) {
        snprintf(err, err_size, "bad options: folds >= 2, min per class >= 2, knn 1..64");
        return MODEL_ERR_USAGE;
    }
    int any = 0;
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        any |= data->x[r] && (opt->readings & (1u << r));
    if (!any) {
        snprintf(err, err_size, "no reading to train on");
        return MODEL_ERR_USAGE;
    }
    count[0] = count[1] = 0;
    for (int i = 0; i < data->n; i++) {
        if (data->label[i] != 0 && data->label[i] != 1) {
            snprintf(err, err_size, "label %d of record %d is not 0 or 1", data->label[i], i);
            return MODEL_ERR_USAGE;
        }
        count[data->label[i]]++;
    }
    int need = opt->min_per_class > opt->outer_folds * 2 ? opt->min_per_class : opt->outer_folds * 2;
    if (count[0] < need || count[1] < need) {
        snprintf(err, err_size,
                 "too few labelled records: %d %s and %d %s, at least %d of each are needed",
                 count[0], data->class_name[0] ? data->class_name[0] : "of class 0", count[1],
                 data->class_name[1] ? data->class_name[1] : "of class 1", need);
        return MODEL_ERR_TOO_FEW;
    }
    return MODEL_OK;
}

/* The reading of the best inner-CV AUC on all records; its fit becomes t->final. */
static int choose_final(const model_dataset *data, const model_options *opt, model_training *t)
{
    double best = -1;
    for (int r = 0; r < MODEL_READING_COUNT; r++) {
        if (!data->x[r] || !(opt->readings & (1u << r)))
            continue;
        model_classifier *m = NULL;
        model_evaluation *e = &t->reading[r];
        int rc = model_fit_final(data, opt, (model_reading)r, &m, &e->C, &e->gamma, &e->inner_auc);
        if (rc != MODEL_OK)
            return rc;
        if (e->inner_auc > best) {
            best = e->inner_auc;
            model_classifier_free(t->final);
            t->final = m;
            t->chosen = (model_reading)r;
        } else {
            model_classifier_free(m);
        }
    }
    t->selected.C = t->final->C;
    t->selected.gamma = t->final->gamma;
    t->selected.inner_auc = best;
    return MODEL_OK;
}

model_status model_train(const model_dataset *data, const model_options *opt,
                         model_training *out, char *err, size_t err_size)
{
    memset(out, 0, sizeof *out);
    model_options o;
    if (!opt) {
        model_options_init(&o);
        opt = &o;
    }
    model_status st = check_input(data, opt, out->count, err, err_size);
    if (st != MODEL_OK)
        return st;
    out->n = data->n;
    out->options = *opt;
    int rc = model_nested_cv(data, opt, out);
    if (rc == MODEL_OK)
        rc = choose_final(data, opt, out);
    if (rc != MODEL_OK) {
        snprintf(err, err_size, rc == MODEL_ERR_NOMEM ? "out of memory while training"
                                                      : "LIBSVM could not train on these vectors");
        model_training_free(out);
        return (model_status)rc;
    }
    return MODEL_OK;
}
