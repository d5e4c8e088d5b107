/*
 * search.c — the ranked search over the index (see search.h).
 */
#include "search.h"

#include <math.h>
#include <stdlib.h>

#include "apperr.h"
#include "calibration.h"
#include "descriptor_json.h"
#include "json_build.h"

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
    return json_pack("{s:o, s:s, s:i, s:I, s:I, s:f}", "results", results, "variant",
                     swkdd_variant_name(variant), "k", k, "enrolled", (json_int_t)st.rows,
                     "evaluated", (json_int_t)st.evaluated, "scan_ms", scan_ms);
}
