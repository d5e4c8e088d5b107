/*
 * search.h — the one ranked search: a query vector against the index, the rows as the
 * API gives them, for POST /v1/search (server/routes_search.c) and `swkdd search --db`
 * (cli/cmd_search.c).
 */
#ifndef SWKDD_SEARCH_H
#define SWKDD_SEARCH_H

#include <jansson.h>

#include "registry.h"
#include "swkdd.h"

/* The k nearest records to query (the variant's comparable vector, swkdd.h) that pass
 * filter and, when min_similarity > 0, are at least that similar, as {"results": [rows,
 * nearest first], "variant", "k", "enrolled", "evaluated", "scan_ms"}: all the rows or,
 * out of memory, NULL with e filled, never a shortened ranking. */
json_t *search_ranked(registry *reg, swkdd_variant variant, int k, double min_similarity,
                      const index_filter *filter, const double *query, swkdd_error *e);
/* One result row: rank, id, similarity, distance, its percentile among the `enrolled`
 * skulls, the calibration of its similarity (calibration.h), the metadata but notes, and
 * the record's warnings (from the vertex count the index keeps and the database's
 * parameters p). */
/* The shortlist that a verified search aligns (verify=n, at most VERIFY_MAX):
 * ranked by the default variant, its top n interleaved with the top n of
 * SHORTLIST_PARTNER (store/shortlist.h; partner is the query's comparable vector under
 * it), candidates below min_similarity by the variant left out; ranked by any other
 * variant (or partner NULL), its own top n. Adds "shortlist" (the ids, in the rule's
 * order) to res, search_ranked's answer with the same options, and appends to its
 * "results" the rows of shortlisted candidates below its k, at their rank in the
 * variant's order. 0, or -1 with e set (res then may hold part of it: drop it). */
#define VERIFY_MAX 20 /* verify=N: at most this many alignments per search */
int search_shortlist(registry *reg, json_t *res, swkdd_variant variant, int n,
                     double min_similarity, const index_filter *filter, const double *query,
                     const double *partner, swkdd_error *e);
json_t *index_hit_json(const index_hit *h, int rank, size_t enrolled, swkdd_variant v,
                       const swkdd_params *p);
/* Whether a search answer's rows (its "results" array) hold the record `id`. */
int search_results_hold(const json_t *results, const char *id);

#endif
