/*
 * retrieval_metrics.h — the shape-retrieval scores that bench_accuracy reports, as the
 * SHREC tracks and the Princeton Shape Benchmark define them, for one query's ranking
 * of the gallery: nearest neighbour (is the top candidate relevant), first tier (the
 * fraction of the C relevant candidates found in the top C), second tier (the same in the
 * top 2C), average precision (the mean, over the relevant candidates, of the precision at
 * each one's rank; mAP is its mean over queries); and the ROC AUC of genuine against
 * impostor similarities pooled over queries. Header-only so that the bench and
 * tests/test_bench_metrics.c share one copy.
 *
 * Ties are broken against the query: among equal similarities the impostors rank first,
 * so a reading that calls everything alike cannot score by luck of order.
 */
#ifndef SWKDD_RETRIEVAL_METRICS_H
#define SWKDD_RETRIEVAL_METRICS_H

#include <stddef.h>
#include <stdlib.h>

typedef struct {
    double nn, ft, st, ap; /* each in [0, 1] */
} retrieval_scores;

typedef struct {
    const double *sim;
    const unsigned char *genuine;
} retrieval_order_ctx;

/* qsort has no context argument: the ranking being sorted is passed through this. */
static _Thread_local retrieval_order_ctx retrieval_ctx;

static inline int retrieval_order_cmp(const void *a, const void *b)
{
    size_t i = *(const size_t *)a, j = *(const size_t *)b;
    double si = retrieval_ctx.sim[i], sj = retrieval_ctx.sim[j];
    if (si != sj)
        return si > sj ? -1 : 1;
    if (retrieval_ctx.genuine[i] != retrieval_ctx.genuine[j])
        return retrieval_ctx.genuine[i] ? 1 : -1; /* impostor first on a tie */
    return (i > j) - (i < j);
}

/* order[r] = the candidate at rank r (0-based), best first; rank[c] = the rank of
 * candidate c (may be NULL). */
static inline void retrieval_rank(const double *sim, const unsigned char *genuine, size_t n,
                                  size_t *order, size_t *rank)
{
    for (size_t i = 0; i < n; i++)
        order[i] = i;
    retrieval_ctx = (retrieval_order_ctx){sim, genuine};
    qsort(order, n, sizeof *order, retrieval_order_cmp);
    for (size_t r = 0; rank && r < n; r++)
        rank[order[r]] = r;
}

/* The scores of one ranking, given as the genuine flags in rank order. Returns -1 (and
 * leaves *out alone) when no candidate is relevant: the scores are undefined then. */
static inline int retrieval_score_ranked(const unsigned char *genuine_in_order, size_t n,
                                         retrieval_scores *out)
{
    size_t relevant = 0;
    for (size_t r = 0; r < n; r++)
        relevant += genuine_in_order[r] != 0;
    if (!relevant)
        return -1;
    size_t found = 0, in_first = 0, in_second = 0;
    double precision_sum = 0;
    for (size_t r = 0; r < n; r++) {
        if (!genuine_in_order[r])
            continue;
        found++;
        precision_sum += (double)found / (double)(r + 1);
        in_first += r < relevant;
        in_second += r < 2 * relevant;
    }
    out->nn = genuine_in_order[0] ? 1.0 : 0.0;
    out->ft = (double)in_first / (double)relevant;
    out->st = (double)in_second / (double)relevant;
    out->ap = precision_sum / (double)relevant;
    return 0;
}

/* The same from similarities: ranks them (ties as above) and scores. */
static inline int retrieval_score(const double *sim, const unsigned char *genuine, size_t n,
                                  retrieval_scores *out)
{
    if (!n)
        return -1;
    size_t *order = malloc(n * sizeof *order);
    unsigned char *in_order = malloc(n);
    int rc = -1;
    if (order && in_order) {
        retrieval_rank(sim, genuine, n, order, NULL);
        for (size_t r = 0; r < n; r++)
            in_order[r] = genuine[order[r]];
        rc = retrieval_score_ranked(in_order, n, out);
    }
    free(order);
    free(in_order);
    return rc;
}

/* A growing list of similarities (the genuine or the impostor side of an AUC). */
typedef struct {
    double *v;
    size_t n, cap;
} retrieval_list;

static inline int retrieval_list_add(retrieval_list *l, double x)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 256;
        double *v = realloc(l->v, cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v, l->cap = cap;
    }
    l->v[l->n++] = x;
    return 0;
}

static inline void retrieval_list_free(retrieval_list *l)
{
    free(l->v);
    *l = (retrieval_list){0};
}

static inline int retrieval_double_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* ROC AUC = P(genuine > impostor) + P(tie) / 2, by sorting both lists (in place) and
 * merging. It measures separation whatever the similarity scale: squashing every
 * similarity towards 1 cannot raise it. -1 when either side is empty. */
static inline double retrieval_auc(retrieval_list *genuine, retrieval_list *impostor)
{
    if (!genuine->n || !impostor->n)
        return -1;
    qsort(genuine->v, genuine->n, sizeof(double), retrieval_double_cmp);
    qsort(impostor->v, impostor->n, sizeof(double), retrieval_double_cmp);
    double wins = 0;
    size_t below = 0, up_to = 0; /* impostors < and <= the current genuine score */
    for (size_t i = 0; i < genuine->n; i++) {
        while (below < impostor->n && impostor->v[below] < genuine->v[i])
            below++;
        if (up_to < below)
            up_to = below;
        while (up_to < impostor->n && impostor->v[up_to] <= genuine->v[i])
            up_to++;
        wins += (double)below + 0.5 * (double)(up_to - below);
    }
    return wins / ((double)genuine->n * (double)impostor->n);
}

#endif
