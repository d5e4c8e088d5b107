/*
 * open_set_json.c — the open-set decision in the search answer (see open_set_json.h):
 * each verified row's decision with the rates of its threshold, and the answer's
 * `open_set` object saying which calibration decided and how far its rates hold.
 */
#include "open_set_json.h"

#include "json_build.h"

static json_t *rate_or_null(int decided, double v)
{
    return decided ? json_real(v) : json_null();
}

void open_set_row_fields(const open_set_calibration *c, double score, json_t *verification,
                         int *bad)
{
    const char *failed = json_string_value(json_object_get(verification, "error"));
    open_set_decision d = open_set_decide(c, failed ? -1.0 : score);
    int decided = d.level != OPEN_SET_UNDECIDED;
    if (!failed && score >= 0)
        jb_set(verification, "score", json_real(score), bad);
    const char *level = open_set_level_name(d.level);
    jb_set(verification, "decision", level ? json_string(level) : json_null(), bad);
    jb_set(verification, "decision_fpir", rate_or_null(decided, d.rates.fpir), bad);
    jb_set(verification, "decision_fnir", rate_or_null(decided, d.rates.fnir), bad);
    jb_set(verification, "decision_threshold", rate_or_null(decided, d.rates.threshold), bad);
    if (failed)
        jb_set(verification, "decision_reason",
               json_sprintf("the alignment could not be made (%s): no decision is made", failed),
               bad);
    else if (!decided)
        jb_set(verification, "decision_reason", json_string(d.reason), bad);
}

static json_t *point_json(const open_set_calibration *c, double max_fpir)
{
    open_set_point p = open_set_operating_point(c, max_fpir);
    if (!p.found)
        return json_null();
    return json_pack("{s:f, s:f, s:f, s:f}", "max_fpir", max_fpir, "threshold", p.at.threshold,
                     "fpir", p.at.fpir, "fnir", p.at.fnir);
}

/* Why the rates are not the whole story for this answer, or NULL. */
static json_t *note(const open_set_calibration *c, int verify)
{
    open_set_decision any = open_set_decide(c, 0.0);
    if (any.level == OPEN_SET_UNDECIDED)
        return json_string(any.reason);
    if (verify != c->verify)
        return json_sprintf("the calibration was measured with verify=%d; this search verified "
                            "%d candidates, so its rates hold only approximately",
                            c->verify, verify);
    return NULL;
}

json_t *open_set_answer_json(const open_set_calibration *c, int verify)
{
    int bad = 0;
    json_t *o = json_object();
    jb_set(o, "score", json_string(c->score), &bad);
    jb_set(o, "calibration", json_string(c->embedded ? "built in" : "file"), &bad);
    jb_set(o, "sha256", json_string(c->sha256), &bad);
    jb_set(o, "calibrated_verify", json_integer(c->verify), &bad);
    jb_set(o, "verify", json_integer(verify), &bad);
    jb_set(o, "searches", json_pack("{s:I, s:I}", "mated", (json_int_t)c->mated, "nonmated",
                                    (json_int_t)c->nonmated), &bad);
    jb_set(o, "match", point_json(c, OPEN_SET_MATCH_FPIR), &bad);
    jb_set(o, "possible", point_json(c, OPEN_SET_POSSIBLE_FPIR), &bad);
    json_t *n = note(c, verify);
    jb_set(o, "note", n ? n : json_null(), &bad);
    return jb_done(o, bad);
}

void open_set_mark_unverified(json_t *answer, int *bad)
{
    jb_set(answer, "decision", json_null(), bad);
    jb_set(answer, "decision_reason", json_string(OPEN_SET_NOT_VERIFIED_REASON), bad);
}
