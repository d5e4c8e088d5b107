/*
 * screen_search.h — the daemon's wider search for a query with an open border
 * (POST /v1/search with verify=N on a mesh whose warnings include open_border, or by the
 * id of a record whose stored warnings do, its original the query mesh): the
 * SCREEN_MAX enrolled skulls of store/screen.h's screen_pool (the default ranking's
 * first, taken in turn with its partner's) screened by a coarse alignment, the N best as
 * the shortlist that verification aligns.
 */
#ifndef SWKDD_SCREEN_SEARCH_H
#define SWKDD_SCREEN_SEARCH_H

#include <jansson.h>

#include "routes.h"

/* Replaces res's "shortlist" (search_shortlist's, or none) by the n best screened of the
 * pool: the first SCREEN_MAX records of the options' ranking of query (the variant's
 * comparable vector) and, for the default ranking, of the partner ranking of partner (its
 * comparable vector; NULL: none), taken in turn, those below min_similarity by the
 * options' ranking left out. Appends to "results" the rows it lacks at their rank in the
 * options' ranking; adds "screened" (how many were aligned coarsely) and "screen_ms". A
 * record without a stored mesh, or whose alignment fails, is screened last. Runs on the
 * compute pool. 0, or -1 with e set. */
int search_screen(server *s, json_t *res, const search_options *o, const double *query,
                  const double *partner, const swkdd_mesh *mesh, swkdd_error *e);

#endif
