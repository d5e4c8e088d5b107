/*
 * roc.c — the ROC curve of out-of-fold scores, its AUC (the Mann-Whitney statistic, ties
 * one half) and the AUC's interval: percentile 95 % of a stratified bootstrap (each
 * resample draws as many of each class as there are, with replacement), seeded.
 */
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

double model_auc(const double *score, const int *label, int n)
{
    double wins = 0;
    long pos = 0, neg = 0;
    for (int i = 0; i < n; i++) {
        if (!label[i])
            continue;
        pos++;
        for (int j = 0; j < n; j++) {
            if (label[j])
                continue;
            wins += score[i] > score[j] ? 1.0 : score[i] == score[j] ? 0.5 : 0.0;
        }
    }
    for (int j = 0; j < n; j++)
        neg += !label[j];
    return pos && neg ? wins / ((double)pos * (double)neg) : 0.5;
}

/* Indices by descending score, ties in index order (insertion: n is a few hundred). */
static void order_desc(const double *score, int n, int *order)
{
    for (int i = 0; i < n; i++) {
        int j = i;
        while (j > 0 && score[order[j - 1]] < score[i]) {
            order[j] = order[j - 1];
            j--;
        }
        order[j] = i;
    }
}

model_roc_point *model_roc(const double *score, const int *label, int n, int *npoints)
{
    int *order = calloc((size_t)(n > 0 ? n : 1), sizeof *order);
    model_roc_point *pts = malloc((size_t)(n + 2) * sizeof *pts);
    if (!order || !pts) {
        free(order);
        free(pts);
        *npoints = 0;
        return NULL;
    }
    order_desc(score, n, order);
    int pos = 0, neg = 0, tp = 0, fp = 0, m = 0;
    for (int i = 0; i < n; i++)
        label[i] ? pos++ : neg++;
    pts[m++] = (model_roc_point){0, 0, n ? score[order[0]] + 1.0 : 1.0};
    for (int i = 0; i < n; i++) {
        label[order[i]] ? tp++ : fp++;
        if (i + 1 < n && score[order[i + 1]] == score[order[i]])
            continue; /* one point per distinct threshold */
        pts[m++] = (model_roc_point){neg ? (double)fp / neg : 0, pos ? (double)tp / pos : 0,
                                     score[order[i]]};
    }
    free(order);
    *npoints = m;
    return pts;
}

void model_auc_interval(const double *score, const int *label, int n, int resamples,
                        uint64_t seed, double *lo, double *hi)
{
    int *pos = malloc((size_t)(n > 0 ? n : 1) * sizeof *pos);
    int *neg = malloc((size_t)(n > 0 ? n : 1) * sizeof *neg);
    double *s = malloc((size_t)(n > 0 ? n : 1) * sizeof *s);
    int *l = malloc((size_t)(n > 0 ? n : 1) * sizeof *l);
    double *aucs = malloc((size_t)(resamples > 0 ? resamples : 1) * sizeof *aucs);
    *lo = *hi = model_auc(score, label, n);
    if (!pos || !neg || !s || !l || !aucs || resamples < 1)
        goto done;
    int np = 0, nn = 0;
    for (int i = 0; i < n; i++)
        label[i] ? (pos[np++] = i) : (neg[nn++] = i);
    model_rng rng;
    model_rng_seed(&rng, seed);
    for (int r = 0; r < resamples; r++) {
        for (int i = 0; i < np; i++)
            s[i] = score[pos[model_rng_below(&rng, np)]], l[i] = 1;
        for (int i = 0; i < nn; i++)
            s[np + i] = score[neg[model_rng_below(&rng, nn)]], l[np + i] = 0;
        aucs[r] = model_auc(s, l, n);
    }
    /* ascending sort of the resampled AUCs, then the 2.5th and 97.5th percentiles */
    for (int i = 1; i < resamples; i++) {
        double v = aucs[i];
        int j = i;
        while (j > 0 && aucs[j - 1] > v) {
            aucs[j] = aucs[j - 1];
            j--;
        }
        aucs[j] = v;
    }
    double qlo = 0.025 * (resamples - 1), qhi = 0.975 * (resamples - 1);
    int ilo = (int)qlo, ihi = (int)qhi;
    *lo = aucs[ilo] + (qlo - ilo) * (ilo + 1 < resamples ? aucs[ilo + 1] - aucs[ilo] : 0);
    *hi = aucs[ihi] + (qhi - ihi) * (ihi + 1 < resamples ? aucs[ihi + 1] - aucs[ihi] : 0);
done:
    free(pos);
    free(neg);
    free(s);
    free(l);
    free(aucs);
}
