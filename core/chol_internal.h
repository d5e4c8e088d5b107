/*
 * chol_internal.h — the factorisation object shared by cholesky.c (factorising),
 * chol_split.c (planning the two-thread solve) and chol_solve.c (block solves).
 */
#ifndef SWKDD_CHOL_INTERNAL_H
#define SWKDD_CHOL_INTERNAL_H

#include "spectral.h"

#include <cholmod.h>

/* The elimination tree of the supernodal factor cut in two: independent subtrees dealt
 * to two bins of about equal work, and the "top" (every ancestor of them) done by one
 * thread. Supernodes are in postorder, so a subtree is a contiguous range. */
typedef struct {
    int ok;            /* 0: not worth it (small or unbalanced tree) */
    int nranges[2];    /* subtree ranges per bin */
    int *ranges;       /* [first, end) pairs: bin 0's, then bin 1's, each ascending */
    int ntop, *top;    /* top supernodes, ascending */
    int *top_row;      /* factor row -> its slot among the top rows, or -1 */
    int ntop_rows;
    double balance;    /* the larger bin's share of the bins' work */
    double top_share;  /* the top's share of all work */
} swkdd_chol_split;

struct swkdd_chol {
    cholmod_common common;
    cholmod_factor *factor;
    cholmod_dense *y, *e; /* cholmod_solve2 workspace */
    int *iperm;           /* vertex -> position in the factor's order */
    int n;
    swkdd_chol_split split;
    int mode; /* SWKDD_CHOL_AUTO, ... (see swkdd_chol_set_mode) */
};

/* Plans the split of f's tree (f supernodal LL'); -1 on OOM, else 0 (split.ok says
 * whether to use it). */
int swkdd_chol_split_plan(const cholmod_factor *f, swkdd_chol_split *split);
void swkdd_chol_split_free(swkdd_chol_split *split);

#endif
