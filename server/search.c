/*
 * search.c — the ranked search over the index, and the shortlist that a verified search
 * aligns (see search.h; the rule itself is store/shortlist.c, shared with the bench).
 */
#include "search.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "calibration.h"
#include "descriptor_json.h"
#include "json_build.h"
#include "shortlist.h"

json_t *index_hit_json(const index_hit *h, int rank, size_t enrolled, swkdd_variant v,
                       const swkdd_params *p)
{
    json_t *o = json_pack("{s:i, s:s, s:f, s:f}", "rank", rank, "id", h->id, "similarity",
                          h->similarity, "distance", h->distance);
    int bad = 0;
    /* The share of the enrolled skulls that rank below this one, in percent. */
    double below = enrolled > 0 ? 100.0 * (double)(enrolled - (size_t)rank) / (double)enrolled
                                : 0.0;
    jb_set(o, "percentile", json_real(below < 0 ? 0 : below), &bad);
    jb_set(o, "calibration", calibration_json(v, h->similarity), &bad);
    meta_to_json(&h->meta, o, 1, &bad);
    json_object_del(o, "notes"); /* free text stays out of result lists */
    jb_set(o, "warnings", warnings_of_counts(h->vertices, p->samples), &bad);
    return jb_done(o, bad);
}

json_t *search_ranked(registry *reg, swkdd_variant variant, int k, double min_similarity,
                     const index_filter *filter, const double *query, swkdd_error *e)
{
    index_hit *hits = calloc((size_t)k, sizeof *hits);
    if (!hits) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    int n = 0;
    index_search_stats st;
    double maxd = min_similarity > 0 ? -log(min_similarity) : NAN;
    double t0 = wall_ms();
    if (skull_index_search(registry_index(reg), variant, query, k, maxd, filter,
                           hits, &n, &st, e) < 0) {
        free(hits);
        return NULL;
    }
    double scan_ms = wall_ms() - t0;
    json_t *results = json_array();
    int bad = 0; /* a ranking with a row missing would mislead: all of it or an error */
    for (int i = 0; i < n; i++)
        jb_append(results,
                  index_hit_json(&hits[i], i + 1, st.rows, variant, registry_params(reg)),
                  &bad);
    index_hits_free(hits, n);
    free(hits);
    if (!(results = jb_done(results, bad))) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (search results)");
        return NULL;
    }
    json_t *answer = json_pack("{s:o, s:s, s:i, s:I, s:I, s:f}", "results", results, "variant",
                               swkdd_variant_name(variant), "k", k, "enrolled",
                               (json_int_t)st.rows, "evaluated", (json_int_t)st.evaluated,
                               "scan_ms", scan_ms);
    if (!answer)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (search answer)");
    return answer;
}

/* ---- the verification shortlist ---------------------------------------------------- */

/* A candidate of the shortlist: its row as the ranking's search gives it, and its rank. */
typedef struct {
    index_hit hit;
    size_t rank;
} candidate;

int search_results_hold(const json_t *results, const char *id)
{
    size_t i;
    json_t *row;
    json_array_foreach(results, i, row)
        if (!strcmp(json_string_value(json_object_get(row, "id")) ?: "", id))
            return 1;
    return 0;
}

/* The index of id among c[0..n), or -1. */
static int among(const candidate *c, int n, const char *id)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(c[i].hit.id, id))
            return i;
    return -1;
}

/* The partner ranking's top n as the list b (*nb ids, its order) that the rule
 * interleaves, less those below min_similarity by the variant's own ranking: the partner
 * only chooses which rows to align, never which similarity a row shows. An id among the
 * variant's own top (own, nown) points at that candidate; any other gets its row of the
 * variant's ranking (distance and rank there) in out (*count). */
static int partner_candidates(skull_index *ix, swkdd_variant variant, int n, double min_similarity,
                              const index_filter *filter, const double *query,
                              const double *partner, const candidate *own, int nown,
                              candidate *out, int *count, const char **b, int *nb, swkdd_error *e)
{
    index_hit hits[VERIFY_MAX];
    int nh = 0;
    *count = *nb = 0;
    if (skull_index_search(ix, SHORTLIST_PARTNER, partner, n, NAN, filter, hits, &nh, NULL, e) < 0)
        return -1;
    int rc = 0;
    for (int i = 0; i < nh && rc >= 0; i++) {
        int j = among(own, nown, hits[i].id);
        if (j >= 0) { /* a repeat, kept in its place: the interleave skips it if taken */
            b[(*nb)++] = own[j].hit.id;
            continue;
        }
        candidate *c = &out[*count];
        rc = skull_index_hit(ix, variant, query, hits[i].id, filter, &c->hit, &c->rank, e);
        if (rc == 1 && !(c->hit.similarity >= min_similarity)) {
            index_hits_free(&c->hit, 1);
            rc = 0;
        }
        if (rc == 1)
            b[(*nb)++] = out[(*count)++].hit.id;
    }
    index_hits_free(hits, nh);
    return rc < 0 ? -1 : 0;
}

static int by_rank(const void *a, const void *b)
{
    const candidate *x = a, *y = b;
    return x->rank < y->rank ? -1 : x->rank > y->rank;
}

/* Appends to results the rows of the shortlisted candidates it lacks (below its k), in
 * the ranking's order, so that every aligned candidate is a row of the answer. */
static int append_missing(json_t *results, const char *const *ids, int n, candidate *c, int nc,
                          size_t enrolled, swkdd_variant v, const swkdd_params *p)
{
    candidate *add[2 * VERIFY_MAX];
    int na = 0, bad = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < nc; j++)
            if (ids[i] == c[j].hit.id && !search_results_hold(results, ids[i]))
                add[na++] = &c[j];
    candidate sorted[2 * VERIFY_MAX];
    for (int i = 0; i < na; i++)
        sorted[i] = *add[i];
    qsort(sorted, (size_t)na, sizeof *sorted, by_rank);
    for (int i = 0; i < na; i++)
        jb_append(results, index_hit_json(&sorted[i].hit, (int)sorted[i].rank, enrolled, v, p),
                  &bad);
    return bad ? -1 : 0;
}

int search_shortlist(registry *reg, json_t *res, swkdd_variant variant, int n,
                     double min_similarity, const index_filter *filter, const double *query,
                     const double *partner, swkdd_error *e)
{
    skull_index *ix = registry_index(reg);
    candidate c[2 * VERIFY_MAX];
    index_hit own[VERIFY_MAX];
    int no = 0, np = 0, nb = 0;
    n = n < 1 ? 1 : n > VERIFY_MAX ? VERIFY_MAX : n;
    double maxd = min_similarity > 0 ? -log(min_similarity) : NAN;
    if (skull_index_search(ix, variant, query, n, maxd, filter, own, &no, NULL, e) < 0)
        return -1;
    for (int i = 0; i < no; i++)
        c[i] = (candidate){own[i], (size_t)i + 1}; /* the copies of the metadata move */
    const char *a[VERIFY_MAX], *b[VERIFY_MAX], *ids[VERIFY_MAX];
    for (int i = 0; i < no; i++)
        a[i] = c[i].hit.id;
    /* the rule of store/shortlist.h for the default ranking; any other keeps its top n */
    if (variant == SWKDD_VARIANT_DEFAULT && partner &&
        partner_candidates(ix, variant, n, min_similarity, filter, query, partner, c, no, c + no,
                           &np, b, &nb, e) < 0) {
        for (int i = 0; i < no + np; i++)
            index_hits_free(&c[i].hit, 1);
        return -1;
    }
    int count = shortlist_interleave(a, no, b, nb, n, ids);
    json_t *list = json_array();
    int bad = append_missing(json_object_get(res, "results"), ids, count, c, no + np,
                             (size_t)json_integer_value(json_object_get(res, "enrolled")),
                             variant, registry_params(reg)) < 0;
    for (int i = 0; i < count; i++)
        jb_append(list, json_string(ids[i]), &bad);
    jb_set(res, "shortlist", list, &bad);
    for (int i = 0; i < no + np; i++)
        index_hits_free(&c[i].hit, 1);
    return bad ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (shortlist)") : 0;
}
