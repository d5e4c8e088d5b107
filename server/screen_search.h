/*
 * screen_search.h — the daemon's wider search for a query with an open border
 * (POST /v1/search with verify=N on a mesh whose warnings include open_border, or by the
 * id of a record whose stored warnings do, its original the query mesh): the
 * default ranking's first SCREEN_MAX enrolled skulls screened by a coarse alignment
 * (store/screen.h), the N best as the shortlist that verification aligns.
 */
#ifndef SWKDD_SCREEN_SEARCH_H
#define SWKDD_SCREEN_SEARCH_H

#include <jansson.h>

#include "routes.h"

/* Replaces res's "shortlist" (search_shortlist's, or none) by the n best screened of the
 * first SCREEN_MAX records of the options' ranking of query (the variant's comparable
 * vector), and appends to "results" the rows it lacks at their rank; adds "screened" (how
 * many were aligned coarsely) and "screen_ms". A record without a stored mesh, or whose
 * alignment fails, is screened last. Runs on the compute pool. 0, or -1 with e set. */
int search_screen(server *s, json_t *res, const search_options *o, const double *query,
                  const swkdd_mesh *mesh, swkdd_error *e);

#endif
