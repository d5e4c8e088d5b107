/*
 * verification_score.h — the one number a verified search ranks and decides on, in one
 * place, so that the daemon (server/routes_align.c) and the benchmark
 * (bench/bench_accuracy.c) score an alignment the same way and the open-set calibration
 * the benchmark writes (bench/open_set.tsv) applies to the daemon's answers.
 *
 * The score is distance-like: 0 for a perfect fit, larger for a worse one; a pair is
 * accepted at a threshold T when score <= T. Which figures it combines is chosen by
 * measurement (docs/method.md "Open-set decisions").
 */
#ifndef SWKDD_VERIFICATION_SCORE_H
#define SWKDD_VERIFICATION_SCORE_H

#include "swkdd.h"

/* The score of `alignment`, which brought `query` onto `candidate` (swkdd_align's order).
 * The meshes are the ones aligned; a score may read either (its resolution, its extent).
 * Returns a finite value >= 0, or -1 when the alignment gives nothing to score. */
double verification_score(const swkdd_alignment *alignment, const swkdd_mesh *query,
                          const swkdd_mesh *candidate);

/* The score's name, written into the calibration file; a calibration made for another
 * score is refused. */
const char *verification_score_name(void);

/* The query's own roughness: the median, over the vertices, of the distance from each
 * vertex to the mean of its neighbours along its normal, in the mesh's units. Noise on a
 * scan raises it by about its own standard deviation; a clean surface keeps it far below
 * its mean edge. 0 for a mesh without faces. */
double verification_roughness(const swkdd_mesh *mesh);

#endif
