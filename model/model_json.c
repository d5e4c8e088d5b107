/*
 * model_json.c — the classifier as JSON (what the models table stores and reads back:
 * standardisation, support vectors, coefficients, Platt's sigmoid, the typicality
 * references) and the training's evaluation as JSON (ROC points, AUCs with intervals,
 * confusion matrices, chosen parameters). Reals are written with 17 significant digits,
 * so a classifier read back answers bit for bit as the one written.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_build.h"
#include "model_internal.h"

static json_t *reals(const double *v, size_t n)
{
    json_t *a = json_array();
    int bad = 0;
    for (size_t i = 0; i < n && a; i++)
        jb_append(a, json_real(v[i]), &bad);
    return jb_done(a, bad);
}

char *model_classifier_to_json(const model_classifier *m)
{
    json_t *o = json_object();
    int bad = !o;
    jb_set(o, "reading", json_string(model_reading_name(m->reading)), &bad);
    jb_set(o, "dim", json_integer(m->dim), &bad);
    jb_set(o, "bins", json_integer(m->bins), &bad);
    jb_set(o, "classes", json_pack("[ss]", m->class_name[0], m->class_name[1]), &bad);
    jb_set(o, "counts", json_pack("[ii]", m->count[0], m->count[1]), &bad);
    jb_set(o, "C", json_real(m->C), &bad);
    jb_set(o, "gamma", json_real(m->gamma), &bad);
    jb_set(o, "rho", json_real(m->rho), &bad);
    jb_set(o, "platt", json_pack("[ff]", m->platt_a, m->platt_b), &bad);
    jb_set(o, "mean", reals(m->mean, (size_t)m->dim), &bad);
    jb_set(o, "sd", reals(m->sd, (size_t)m->dim), &bad);
    jb_set(o, "nsv", json_integer(m->nsv), &bad);
    jb_set(o, "sv", reals(m->sv, (size_t)m->nsv * m->dim), &bad);
    jb_set(o, "coef", reals(m->coef, (size_t)m->nsv), &bad);
    jb_set(o, "knn", json_integer(m->knn), &bad);
    jb_set(o, "nref", json_integer(m->nref), &bad);
    jb_set(o, "ref", reals(m->ref, (size_t)m->nref * m->dim), &bad);
    jb_set(o, "atypical_percentile", json_real(m->atypical_percentile), &bad);
    json_t *done = jb_done(o, bad);
    char *text = jb_dumps(done, JSON_COMPACT);
    json_decref(done);
    return text;
}

/* n reals of array key into a fresh allocation; -1 when absent, short or not numbers. */
static int read_reals(json_t *o, const char *key, size_t n, double **out)
{
    json_t *a = json_object_get(o, key);
    if (!json_is_array(a) || json_array_size(a) != n)
        return -1;
    *out = malloc((n ? n : 1) * sizeof **out);
    if (!*out)
        return -1;
    for (size_t i = 0; i < n; i++) {
        json_t *v = json_array_get(a, i);
        if (!json_is_number(v))
            return -1;
        (*out)[i] = json_number_value(v);
    }
    return 0;
}

static int read_header(json_t *o, model_classifier *m)
{
    const char *reading = NULL, *c0 = NULL, *c1 = NULL;
    int dim = 0, bins = 0, nsv = -1, knn = 0, nref = -1, n0 = 0, n1 = 0;
    if (json_unpack(o, "{s:s, s:i, s:i, s:[ss], s:[ii], s:F, s:F, s:F, s:[FF], s:i, s:i, s:i, s:F}",
                    "reading", &reading, "dim", &dim, "bins", &bins, "classes", &c0, &c1,
                    "counts", &n0, &n1, "C", &m->C, "gamma", &m->gamma, "rho", &m->rho, "platt",
                    &m->platt_a, &m->platt_b, "nsv", &nsv, "knn", &knn, "nref", &nref,
                    "atypical_percentile", &m->atypical_percentile))
        return -1;
    if (model_reading_from_name(reading, &m->reading) || dim < 1 || dim > 4096 ||
        dim != model_reading_dim(m->reading, bins) || nsv < 1 || knn < 1 || knn > 64 || nref < 2)
        return -1;
    m->dim = dim, m->bins = bins, m->nsv = nsv, m->knn = knn, m->nref = nref;
    m->count[0] = n0, m->count[1] = n1;
    snprintf(m->class_name[0], sizeof m->class_name[0], "%s", c0);
    snprintf(m->class_name[1], sizeof m->class_name[1], "%s", c1);
    return 0;
}

model_classifier *model_classifier_from_json(const char *text, char *err, size_t err_size)
{
    json_error_t jerr;
    json_t *o = json_loads(text ? text : "", 0, &jerr);
    model_classifier *m = calloc(1, sizeof *m);
    int ok = o && m && !read_header(o, m) && !read_reals(o, "mean", (size_t)m->dim, &m->mean) &&
             !read_reals(o, "sd", (size_t)m->dim, &m->sd) &&
             !read_reals(o, "sv", (size_t)m->nsv * m->dim, &m->sv) &&
             !read_reals(o, "coef", (size_t)m->nsv, &m->coef) &&
             !read_reals(o, "ref", (size_t)m->nref * m->dim, &m->ref);
    json_decref(o);
    if (ok && model_fill_typicality(m) == MODEL_OK)
        return m; /* the LOO distances are recomputed: the same arithmetic as at training */
    snprintf(err, err_size, "stored model is not valid model JSON");
    model_classifier_free(m);
    return NULL;
}

static json_t *evaluation_json(const model_evaluation *e, const char *reading)
{
    json_t *o = json_object(), *roc = json_array();
    int bad = !o || !roc;
    for (int i = 0; i < e->npoints && roc; i++)
        jb_append(roc, json_pack("[fff]", e->roc[i].fpr, e->roc[i].tpr, e->roc[i].threshold), &bad);
    jb_set(o, "reading", json_string(reading), &bad);
    jb_set(o, "auc", json_real(e->auc), &bad);
    jb_set(o, "auc_interval", json_pack("[ff]", e->auc_lo, e->auc_hi), &bad);
    jb_set(o, "roc", roc, &bad);
    jb_set(o, "confusion", json_pack("[[ii][ii]]", e->confusion[0][0], e->confusion[0][1],
                                     e->confusion[1][0], e->confusion[1][1]), &bad);
    jb_set(o, "C", json_real(e->C), &bad);
    jb_set(o, "gamma", json_real(e->gamma), &bad);
    return jb_done(o, bad);
}

char *model_training_summary_json(const model_training *t)
{
    json_t *o = json_object(), *per = json_array(), *votes = json_object();
    int bad = !o || !per || !votes;
    for (int r = 0; r < MODEL_READING_COUNT; r++) {
        if (!t->reading[r].evaluated)
            continue;
        jb_append(per, evaluation_json(&t->reading[r], model_reading_name((model_reading)r)), &bad);
        jb_set(votes, model_reading_name((model_reading)r), json_integer(t->fold_reading_votes[r]), &bad);
    }
    jb_set(o, "readings", per, &bad);
    jb_set(o, "selected", evaluation_json(&t->selected, model_reading_name(t->chosen)), &bad);
    jb_set(o, "outer_fold_choices", votes, &bad);
    jb_set(o, "outer_folds", json_integer(t->options.outer_folds), &bad);
    jb_set(o, "inner_folds", json_integer(t->options.inner_folds), &bad);
    jb_set(o, "bootstrap", json_integer(t->options.bootstrap), &bad);
    jb_set(o, "threshold", json_real(0.5), &bad);
    json_t *done = jb_done(o, bad);
    char *text = jb_dumps(done, JSON_COMPACT);
    json_decref(done);
    return text;
}
