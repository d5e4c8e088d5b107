/*
 * open_set.h — the open-set half of bench_accuracy: mated and non-mated verified searches
 * scored NIST 1:N style (FNIR at rank 1 against FPIR), the candidate verification scores
 * compared on two folds, the DET curve as a PNG and the calibration file the daemon embeds
 * (bench/open_set.tsv, docs/benchmarks.md "Open-set decisions").
 *
 * A search is one query against the gallery: mated when files of the query's identity are
 * in it, non-mated when every file of the identity was removed. Each keeps what is needed
 * to score it afterwards under any score: the default ranking's best similarity and whether
 * that candidate is a mate, and the figures of every alignment of its verified shortlist.
 */
#ifndef SWKDD_BENCH_OPEN_SET_H
#define SWKDD_BENCH_OPEN_SET_H

#include "swkdd.h"

enum { OPEN_SET_PAIRS_MAX = 20 };

typedef struct {
    swkdd_align_figures f;
    double score;      /* verification_score's (the daemon's), -1: nothing to score */
    double area;       /* the candidate's surface area (its units) */
    int genuine;       /* the candidate is of the query's identity */
    int valid;         /* the alignment succeeded */
    const char *candidate; /* the gallery file's name */
} open_set_pair;

typedef struct {
    const char *query; /* the query's name (the gallery file it was made from) */
    int mated;         /* 1: mates in the gallery; 0: the identity removed */
    int group;         /* row of the per-group table (a perturbation, leave-one-out, ...) */
    int fold;          /* 0: the fold a score is chosen on; 1: the fold it is reported on */
    int failed;        /* the query could not be described: no candidate at all */
    double roughness;  /* verification_roughness of the query, its units */
    double mean_edge;  /* the query's mean edge length, its units */
    double area;       /* the query's surface area, its units */
    double top_sim;    /* the default ranking's best similarity */
    int top_genuine;
    int npairs;
    open_set_pair pairs[OPEN_SET_PAIRS_MAX];
} open_set_search;

typedef struct {
    const char *tsv;   /* the calibration file to write, or NULL */
    const char *det;   /* the DET PNG to write, or NULL */
    int verify;        /* the shortlist's length, for the file's header */
} open_set_outputs;

/* Prints the open-set tables for the n searches (group_names[g] names group g; ngroups
 * groups) and writes the outputs; 0, or -1 when a file cannot be written. */
int open_set_report(const open_set_search *s, int n, const char *const *group_names,
                    int ngroups, const open_set_outputs *out);

#endif
