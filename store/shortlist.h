/*
 * shortlist.h — which candidates a verified search aligns (POST /v1/search verify=N): the
 * rule, in one place, so that the daemon (server/search.c) and the benchmark
 * (bench/bench_accuracy.c) measure the same thing.
 *
 * The rule interleaves two rankings whose failures differ: the default, the spectrum
 * (eigenvalues: integrals over the whole surface), and wkdd_svd (the spread of the
 * wave-kernel distances between samples). A skull with a quarter gone behind a plane
 * moves the spectrum enough to push its skull out of the spectrum's top 10 (3 of 32 on
 * `make bench-accuracy`), where wkdd_svd still has it, and the other way round; taking
 * the two rankings in turn keeps the spectrum's first half of the shortlist and adds
 * wkdd_svd's best. Measured in docs/benchmarks.md "The verification shortlist" (fragments verified
 * 29 -> 31 of 32, recall@10 516 -> 519 of 520, no perturbation worse).
 */
#ifndef SWKDD_SHORTLIST_H
#define SWKDD_SHORTLIST_H

#include "swkdd.h"

/* The ranking interleaved with the default one (SWKDD_VARIANT_DEFAULT). */
#define SHORTLIST_PARTNER SWKDD_VARIANT_SVD

/* The shortlist of at most n ids from two rankings, best first: a[0], b[0], a[1], b[1],
 * ..., each id taken once (a later repeat is skipped, not counted), until n are taken or
 * both lists are used up. out (room for n) points into a and b; returns the count. With
 * lists of at least n ids the answer is the one of interleaving the whole rankings. */
int shortlist_interleave(const char *const *a, int na, const char *const *b, int nb, int n,
                         const char **out);

#endif
