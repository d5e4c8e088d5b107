/*
 * calibration.h — what a similarity means against the benchmark (docs/benchmarks.md
 * "Similarities that mean something").
 *
 * bench/calibration.tsv is written by `make calibrate` from `make bench-accuracy`'s
 * genuine and impostor pairs (a query against a gallery skull of the same identity, as
 * judged by geometry, or of another) and compiled into the binary. For a similarity s of
 * a variant it gives the share of impostor pairs that scored at least s (the false match
 * rate an examiner accepts by calling s a match) and the share of genuine pairs that did
 * (the true match rate), interpolated linearly between the table's grid points.
 */
#ifndef SWKDD_CALIBRATION_H
#define SWKDD_CALIBRATION_H

#include <jansson.h>

#include "swkdd.h"

/* 0 and the two rates when the table has the variant, -1 when it has not. */
int calibration_rates(swkdd_variant v, double similarity, double *impostor_rate,
                      double *genuine_rate);
/* {"impostor_rate", "genuine_rate", "pairs"} or JSON null when the table has no row. */
json_t *calibration_json(swkdd_variant v, double similarity);

#endif
