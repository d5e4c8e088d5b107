/*
 * screen.h — the wider search of a query with an open border (half a skull, a fragment):
 * a coarse alignment of the query against many candidates, of which the best few go on to
 * the full verification (POST /v1/search verify=N, and bench/bench_accuracy.c's verified
 * ranking, so both measure the same thing).
 *
 * Why: no global reading sees half a skull. On `make bench-accuracy` the descriptor ranks a
 * half skull's own skull first 12.5 % (the spectrum) to 37.5 % (wkdd_svd) of the time, so
 * the shortlist of two rankings misses it as soon as the collection outgrows the
 * shortlist; an alignment finds it where it is aligned. The screen aligns a coarse copy
 * of the query (SCREEN_VERTICES vertices) onto each candidate, the full verification's
 * search over starts at a fraction of its cost (docs/method.md "The wider search").
 */
#ifndef SWKDD_SCREEN_H
#define SWKDD_SCREEN_H

#include "swkdd.h"

/* Most candidates one search screens (the time budget: SCREEN_MAX x the cost of one,
 * docs/api.md); a larger collection screens the default ranking's first SCREEN_MAX. */
#define SCREEN_MAX 200
/* The coarse query's vertex count. */
#define SCREEN_VERTICES 1500

/* The candidates the screen aligns, at most SCREEN_MAX, from the default ranking's first
 * (a, na) and its partner's (b, nb; store/shortlist.h), taken in turn as the shortlist
 * takes them: a half skull moves every global reading, but not the same way, and in the
 * padded gallery wkdd_svd ranks a half skull's own skull among its first 200 for 12 of
 * 16 where the spectrum does for 5 (docs/method.md "The wider search"). out (room for
 * SCREEN_MAX) points into a and b; returns the count. */
int screen_pool(const char *const *a, int na, const char *const *b, int nb, const char **out);

/* Whether a query with these warnings (swkdd_warnings bits) gets the wider search. */
int screen_wanted(unsigned warnings);

/* The coarse copy of the query that every candidate is screened with (cleaned, every
 * component kept, simplified to SCREEN_VERTICES); NULL with e set on failure. */
swkdd_mesh *screen_query(const swkdd_mesh *query, swkdd_error *e);

/* The screening score of one candidate: the coarse query aligned onto the candidate's
 * target with the short refinements, scored as the verification is (verification_score.h);
 * -1 when the alignment fails. `candidate` is the mesh the target was made from. */
double screen_score(const swkdd_mesh *coarse_query, const swkdd_align_target *target,
                    const swkdd_mesh *candidate);

/* The indices of the `keep` best scores of n (smallest first; a score < 0 never before a
 * scored one; ties, and unscored ones, in index order, which is the ranking's), in out
 * (room for keep); returns the count, at most n. */
int screen_best(const double *score, int n, int keep, int *out);

#endif
