/*
 * classifier.c — the final classifier: fitted on every labelled record in the chosen
 * reading with C and gamma from an inner CV on them all and Platt's sigmoid on that CV's
 * decision values; with the labelled vectors kept (standardised) for typicality, each
 * one's leave-one-out mean distance to its k nearest, and the distance at the atypical
 * percentile. Estimates: the class, its probability and the query's typicality.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

void model_classifier_free(model_classifier *m)
{
    if (!m)
        return;
    free(m->mean);
    free(m->sd);
    free(m->sv);
    free(m->coef);
    free(m->ref);
    free(m->ref_knn);
    free(m);
}

double model_knn_distance(const double *ref, int nref, int dim, const double *z, int k,
                          int exclude)
{
    double best[64];
    int have = 0;
    k = k < 1 ? 1 : k > 64 ? 64 : k;
    for (int i = 0; i < nref; i++) {
        if (i == exclude)
            continue;
        const double *v = ref + (size_t)i * dim;
        double d2 = 0;
        for (int j = 0; j < dim; j++)
            d2 += (z[j] - v[j]) * (z[j] - v[j]);
        double d = sqrt(d2 / dim);
        int pos = have < k ? have++ : k;
        if (pos == k && d >= best[k - 1])
            continue;
        if (pos == k)
            pos = k - 1;
        while (pos > 0 && best[pos - 1] > d) {
            best[pos] = best[pos - 1];
            pos--;
        }
        best[pos] = d;
    }
    double s = 0;
    for (int i = 0; i < have; i++)
        s += best[i];
    return have ? s / have : 0.0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Linear-interpolation percentile p (0..100) of the ascending v[n]. */
static double percentile_of(const double *v, int n, double p)
{
    double q = p / 100.0 * (n - 1);
    int i = (int)q;
    return i + 1 < n ? v[i] + (q - i) * (v[i + 1] - v[i]) : v[n - 1];
}

int model_fill_typicality(model_classifier *m)
{
    m->ref_knn = malloc((size_t)m->nref * sizeof *m->ref_knn);
    if (!m->ref_knn)
        return MODEL_ERR_NOMEM;
    for (int i = 0; i < m->nref; i++)
        m->ref_knn[i] = model_knn_distance(m->ref, m->nref, m->dim, m->ref + (size_t)i * m->dim,
                                           m->knn, i);
    qsort(m->ref_knn, (size_t)m->nref, sizeof *m->ref_knn, cmp_double);
    m->atypical_distance = percentile_of(m->ref_knn, m->nref, m->atypical_percentile);
    return MODEL_OK;
}

/* Moves the fitted machine into the classifier and keeps the standardised references. */
static int adopt(model_classifier *m, model_svm *s, const model_dataset *data, model_reading r)
{
    m->reading = r;
    m->dim = s->dim;
    m->bins = data->bins;
    m->mean = s->mean, m->sd = s->sd, m->sv = s->sv, m->coef = s->coef;
    m->nsv = s->nsv, m->rho = s->rho, m->C = s->C, m->gamma = s->gamma;
    memset(s, 0, sizeof *s);
    m->nref = data->n;
    m->ref = malloc((size_t)data->n * m->dim * sizeof *m->ref);
    if (!m->ref)
        return MODEL_ERR_NOMEM;
    for (int i = 0; i < data->n; i++) {
        model_standardise(data->x[r] + (size_t)i * m->dim, m->dim, m->mean, m->sd,
                          m->ref + (size_t)i * m->dim);
        m->count[data->label[i] ? 1 : 0]++;
    }
    for (int c = 0; c < 2; c++)
        snprintf(m->class_name[c], sizeof m->class_name[c], "%s",
                 data->class_name[c] ? data->class_name[c] : (c ? "1" : "0"));
    return model_fill_typicality(m);
}

int model_fit_final(const model_dataset *data, const model_options *opt, model_reading r,
                    model_classifier **out, double *C, double *gamma, double *inner_auc)
{
    int n = data->n, dim = model_reading_dim(r, data->bins);
    int *all = malloc((size_t)n * sizeof *all);
    double *dec = malloc((size_t)n * sizeof *dec);
    model_classifier *m = calloc(1, sizeof *m);
    int rc = all && dec && m ? MODEL_OK : MODEL_ERR_NOMEM;
    for (int i = 0; i < n && all; i++)
        all[i] = i;
    if (rc == MODEL_OK)
        rc = model_inner_search(data->x[r], dim, data->label, all, n, opt->inner_folds,
                                opt->seed + 7777u, C, gamma, inner_auc, dec);
    model_svm s = {0};
    if (rc == MODEL_OK) {
        m->knn = opt->knn;
        m->atypical_percentile = opt->atypical_percentile;
        model_platt_fit(dec, data->label, n, &m->platt_a, &m->platt_b);
        rc = model_svm_fit(data->x[r], dim, data->label, all, n, *C, *gamma, &s);
    }
    if (rc == MODEL_OK)
        rc = adopt(m, &s, data, r);
    model_svm_clear(&s);
    free(all);
    free(dec);
    if (rc != MODEL_OK) {
        model_classifier_free(m);
        m = NULL;
    }
    *out = m;
    return rc;
}

void model_classify(const model_classifier *m, const double *x, int exclude, model_estimate *out)
{
    memset(out, 0, sizeof *out);
    double *z = malloc((size_t)m->dim * sizeof *z);
    if (!z)
        return;
    model_standardise(x, m->dim, m->mean, m->sd, z);
    model_svm s = {m->dim, m->nsv, m->mean, m->sd, m->sv, m->coef, m->rho, m->gamma, m->C};
    out->p_class1 = model_platt_prob(m->platt_a, m->platt_b, model_svm_decision_std(&s, z));
    out->cls = out->p_class1 >= 0.5 ? 1 : 0;
    out->probability = out->cls ? out->p_class1 : 1.0 - out->p_class1;
    out->distance = model_knn_distance(m->ref, m->nref, m->dim, z, m->knn, exclude);
    int below = 0;
    for (int i = 0; i < m->nref; i++)
        below += m->ref_knn[i] < out->distance;
    out->percentile = m->nref ? 100.0 * below / m->nref : 0;
    out->atypical = out->distance > m->atypical_distance;
    free(z);
}
