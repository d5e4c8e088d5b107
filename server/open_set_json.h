/*
 * open_set_json.h — the open-set decision as the search answer gives it (docs/api.md
 * "Open-set decisions"): the fields of each verified row and the answer's `open_set`
 * object, built from a calibration (open_set.h) with common/json_build.h's
 * whole-or-nothing builders.
 */
#ifndef SWKDD_OPEN_SET_JSON_H
#define SWKDD_OPEN_SET_JSON_H

#include <jansson.h>

#include "open_set.h"

/* What an answer without verify says instead of a decision. */
#define OPEN_SET_NOT_VERIFIED_REASON                                                       \
    "no verification requested: a ranking alone cannot say a skull is absent; add verify=N"

/* Adds score, decision, decision_fpir, decision_fnir, decision_threshold (and
 * decision_reason when no decision is made) to a verified row's `verification` object;
 * an object that stands for a failed alignment ({"error", ...}) gets decision null and
 * the reason. Sets *bad when anything is lost. */
void open_set_row_fields(const open_set_calibration *c, double score, json_t *verification,
                         int *bad);

/* The answer's `open_set` object for a search that verified `verify` candidates: the
 * score's name, the calibration's verify N, searches, both operating points (null when
 * absent), its sha256, and a note when the rates hold only approximately or no decision
 * can be made. NULL when out of memory. */
json_t *open_set_answer_json(const open_set_calibration *c, int verify);

/* `"decision": null` and `decision_reason` on an answer made without verification. */
void open_set_mark_unverified(json_t *answer, int *bad);

#endif
