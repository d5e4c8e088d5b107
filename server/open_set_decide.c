/*
 * open_set_decide.c — the open-set decision rule (open_set.h): a verification score and a
 * checked calibration in, match / possible / no_match with the rates of the threshold
 * that decided it out. Pure: nothing is read but the arguments.
 */
#include "open_set.h"

#include <stddef.h>

open_set_point open_set_operating_point(const open_set_calibration *c, double max_fpir)
{
    open_set_point p = {0};
    /* fpir never falls as the threshold rises (open_set_parse checked it): the last row
     * within max_fpir is the largest threshold that keeps it */
    for (int i = 0; i < c->rows && c->row[i].fpir <= max_fpir; i++) {
        p.found = 1;
        p.at = c->row[i];
    }
    return p;
}

open_set_decision open_set_decide(const open_set_calibration *c, double score)
{
    open_set_decision d = {OPEN_SET_UNDECIDED, {0, 0, 0}, NULL};
    open_set_point match = open_set_operating_point(c, OPEN_SET_MATCH_FPIR);
    open_set_point possible = open_set_operating_point(c, OPEN_SET_POSSIBLE_FPIR);
    if (!c->rows) {
        d.reason = "the open-set calibration holds no threshold (no measured searches): "
                   "no decision is made";
    } else if (!possible.found) {
        /* fpir <= 0.1 % implies fpir <= 1 %: without a possible level there is no match level */
        d.reason = "no threshold of the open-set calibration keeps FPIR within 1 %: no "
                   "decision is made";
    } else if (!(score >= 0)) {
        d.reason = "the alignment gave nothing to score: no decision is made";
    } else if (match.found && score <= match.at.threshold) {
        d.level = OPEN_SET_MATCH;
        d.rates = match.at;
    } else {
        d.level = score <= possible.at.threshold ? OPEN_SET_POSSIBLE : OPEN_SET_NO_MATCH;
        d.rates = possible.at;
    }
    return d;
}

const char *open_set_level_name(open_set_level level)
{
    switch (level) {
    case OPEN_SET_MATCH:
        return "match";
    case OPEN_SET_POSSIBLE:
        return "possible";
    case OPEN_SET_NO_MATCH:
        return "no_match";
    default:
        return NULL;
    }
}
