/*
 * krylov.h — the state of the block Lanczos eigensolver, shared by eigs_block.c (the
 * iteration: extension, Rayleigh-Ritz, restarts, convergence) and eigs_block_orth.c (the
 * M-orthonormalisation of new blocks).
 */
#ifndef SWKDD_KRYLOV_H
#define SWKDD_KRYLOV_H

#include "spectral.h"

#include <lapacke.h>

typedef struct {
    int n, b, mmax, ldh;
    const swkdd_chol *chol;
    const double *mass;
    double *mw;        /* n x b: M w, the left factor of every inner product */
    double *q;         /* n x (mmax + b) basis, column-major */
    double *h;         /* ldh x ldh projected matrix, ldh = mmax + b */
    double *e;         /* b x ldh coupling of the next block */
    double *coef;      /* ldh x b orthogonalisation coefficients */
    double *scratch;   /* ldh x b */
    double *work;      /* block solve workspace */
    double *one;       /* the deflated constant mode, M-normalised */
    int local_start;   /* first column the next block couples to (see krylov_extend) */
    int since_global;  /* blocks since the last global orthogonalisation pass */
    double theta_max;  /* largest theta seen (||T q|| and Ritz values) */
    int solves;
    /* Rayleigh-Ritz workspace (ldh-sized): the reduced H, its reflectors, T's vectors */
    double *rr_a, *rr_z, *rr_tau, *rr_w, *rr_d, *rr_e, *rr_eq, *rr_ey;
    lapack_int *rr_support;
    int rr_m, rr_nvec;
    swkdd_eigs_block_stats st;
} krylov;

/* Deterministic xorshift64* in [-1, 1). */
double swkdd_krylov_random(uint64_t *state);

/* Makes block w (n x b) M-orthonormal to the deflated constant mode, to the first m basis
 * columns and within itself: w = Q R with R (b x b) into r, the coefficients <q_i, w>
 * into coef (m x b; NULL: not wanted). Columns [local, m) carry the large coefficients;
 * with may_skip the pass over all m may be skipped when that is estimated harmless.
 * Columns that vanish (an invariant subspace was found) are replaced by fresh
 * pseudo-random directions with zero coupling. Returns 0, or -1 if the QR failed. */
int swkdd_krylov_orthonormalise(krylov *kr, int m, int local, int may_skip, double *w,
                                double *coef, double *r, uint64_t *seed);

#endif
