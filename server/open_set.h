/*
 * open_set.h — the open-set calibration (bench/open_set.tsv, docs/api.md "Open-set
 * decisions") and the decision rule a verified search row is judged by.
 *
 * The calibration is a table of thresholds on the verification score
 * (store/verification_score.h) with the FPIR and FNIR that the benchmark's mated and
 * non-mated verified searches gave at each. open_set.c reads it (the copy compiled into
 * the daemon, or a file given with `serve --open-set-calibration`) and checks it whole;
 * open_set_decide.c turns a score into match / possible / no_match. Both are pure: no
 * globals, no I/O beyond the file named, so the rule is tested without a daemon.
 */
#ifndef SWKDD_OPEN_SET_H
#define SWKDD_OPEN_SET_H

#include "swkdd.h"

/* The table compiled into the daemon (path relative to the repository root). */
#define OPEN_SET_EMBEDDED_PATH "bench/open_set.tsv"

/* The two operating points: the loosest threshold whose FPIR stays within each. */
#define OPEN_SET_MATCH_FPIR 0.001
#define OPEN_SET_POSSIBLE_FPIR 0.01

typedef struct {
    double threshold, fpir, fnir;
} open_set_row;

typedef struct {
    char score[64];   /* "# score" line: the score's name */
    int verify;       /* "# verify" line: the N of the searches measured */
    long mated, nonmated; /* "# searches" line */
    char source[256]; /* where it was read from, for errors and the log */
    int embedded;     /* the copy compiled in (not a file given at start-up) */
    char sha256[65];  /* of the table's bytes: which table decided, for the answer */
    int rows;
    open_set_row *row; /* thresholds strictly ascending */
} open_set_calibration;

/* Parses the table in text[0..size) (source names it in errors). Every line is checked:
 * the three header lines (# score, # verify, # searches) must be there, each data row is
 * three tab-separated finite numbers with the threshold >= 0 and strictly above the
 * previous one, fpir non-decreasing, fnir non-increasing, both in [0, 1]; the score name
 * must equal `score_name` (verification_score_name()). On error sets e (SWKDD_ERR_PARSE,
 * naming the source and the line, or both scores' names), leaves *c empty and returns -1.
 * Free with open_set_free. */
int open_set_parse(const char *text, size_t size, const char *source, const char *score_name,
                   open_set_calibration *c, swkdd_error *e);
/* The same for a file (path), or for the compiled-in table when path is NULL or "". */
int open_set_load(const char *path, const char *score_name, open_set_calibration *c,
                  swkdd_error *e);
void open_set_free(open_set_calibration *c);

typedef enum {
    OPEN_SET_UNDECIDED = 0, /* no decision: why is in `reason` */
    OPEN_SET_MATCH,
    OPEN_SET_POSSIBLE,
    OPEN_SET_NO_MATCH
} open_set_level;

/* An operating point: the largest threshold whose fpir <= max_fpir; found = 0 when no
 * row qualifies (that level is absent: nothing can reach it). */
typedef struct {
    int found;
    open_set_row at;
} open_set_point;

open_set_point open_set_operating_point(const open_set_calibration *c, double max_fpir);

typedef struct {
    open_set_level level;
    open_set_row rates;  /* of the threshold passed (match, possible) or the loosest
                            one failed (no_match); unset when undecided */
    const char *reason;  /* undecided: why (a static string) */
} open_set_decision;

/* The rule (docs/api.md): score <= T_match -> match (T_match's rates); else score <=
 * T_possible -> possible; else no_match (T_possible's rates). A score < 0 (nothing to
 * score) and a calibration without a threshold at FPIR 1 % give no decision. */
open_set_decision open_set_decide(const open_set_calibration *c, double score);

/* "match", "possible", "no_match"; NULL when undecided. */
const char *open_set_level_name(open_set_level level);

#endif
