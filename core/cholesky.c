/*
 * cholesky.c — one sparse Cholesky factorisation of K = L - sigma M (CHOLMOD, supernodal,
 * its default AMD/METIS ordering choice), single right-hand-side solves with it (the
 * ARPACK reference path, through cholmod_solve2) and the bookkeeping the fast block
 * solve (chol_solve.c) needs: the inverse permutation and the split of the elimination
 * tree between two threads (chol_split.c).
 *
 * The cholmod_common lives in the swkdd_chol object: nothing is global, and two threads
 * may factor and solve different matrices at once.
 */
#include "chol_internal.h"

#include <stdlib.h>
#include <string.h>

/* K = L - sigma M as a CHOLMOD upper-triangle (stype = 1) matrix. */
static cholmod_sparse *shifted_matrix(const swkdd_csc *L, const double *mass, double sigma,
                                      cholmod_common *cc)
{
    int n = L->n, nnz = L->colptr[n];
    cholmod_sparse *A = cholmod_allocate_sparse((size_t)n, (size_t)n, (size_t)nnz, 1, 1, 1,
                                                CHOLMOD_REAL, cc);
    if (!A)
        return NULL;
    int *ap = A->p, *ai = A->i;
    double *ax = A->x;
    memcpy(ap, L->colptr, ((size_t)n + 1) * sizeof *ap);
    memcpy(ai, L->rowind, (size_t)nnz * sizeof *ai);
    for (int j = 0; j < n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            ax[p] = L->val[p] - (L->rowind[p] == j ? sigma * mass[j] : 0.0);
    return A;
}

void swkdd_chol_free(swkdd_chol *c)
{
    if (!c)
        return;
    cholmod_free_factor(&c->factor, &c->common);
    cholmod_free_dense(&c->y, &c->common);
    cholmod_free_dense(&c->e, &c->common);
    cholmod_finish(&c->common);
    free(c->iperm);
    swkdd_chol_split_free(&c->split);
    free(c);
}

static void factor_error(const swkdd_chol *c, int status, double sigma, swkdd_error *error)
{
    if (status == CHOLMOD_OUT_OF_MEMORY || status == CHOLMOD_TOO_LARGE)
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory in the Cholesky factorisation");
    else if (status == CHOLMOD_NOT_POSDEF)
        swkdd_error_set(error, SWKDD_ERR_NUMERIC,
                        "L - sigma M is not positive definite even at sigma = %.3g (column %d): "
                        "the Laplacian is broken",
                        sigma, c->factor ? (int)c->factor->minor : -1);
    else
        swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Cholesky factorisation failed (%d)", status);
}

/* Numeric factorisation of L - sigma M on the existing analysis. L is positive
 * semidefinite, so K is positive definite for any sigma < 0 in exact arithmetic; a mesh
 * full of clamped needles can leave rounding-level negative directions larger than
 * |sigma| m_i, and then a 100x larger shift is tried (twice at most). Any sigma < 0 gives
 * the same eigenpairs; a larger |sigma| only slows convergence a little. */
static int factorize_shifted(swkdd_chol *c, const swkdd_csc *L, const double *mass,
                             double *sigma)
{
    for (int attempt = 0; attempt < 3; attempt++, *sigma *= 100.0) {
        cholmod_sparse *A = shifted_matrix(L, mass, *sigma, &c->common);
        if (!A)
            return c->common.status;
        if (!c->factor)
            c->factor = cholmod_analyze(A, &c->common);
        if (c->factor)
            cholmod_factorize(A, c->factor, &c->common);
        int status = c->factor ? c->common.status : CHOLMOD_OUT_OF_MEMORY;
        cholmod_free_sparse(&A, &c->common);
        if (status != CHOLMOD_NOT_POSDEF)
            return status;
    }
    *sigma /= 100.0; /* the last one tried */
    return CHOLMOD_NOT_POSDEF;
}

swkdd_chol *swkdd_chol_factor(const swkdd_csc *L, const double *mass, double *sigma,
                              swkdd_error *error)
{
    swkdd_chol *c = calloc(1, sizeof *c);
    if (!c) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the factorisation");
        return NULL;
    }
    cholmod_start(&c->common);
    c->common.print = 0;
    c->common.error_handler = NULL;
    c->common.supernodal = CHOLMOD_SUPERNODAL; /* the row-major solve needs supernodes */
    c->n = L->n;
    int status = factorize_shifted(c, L, mass, sigma);
    if (status != CHOLMOD_OK || !c->factor->is_super || !c->factor->is_ll) {
        factor_error(c, status, *sigma, error);
        swkdd_chol_free(c);
        return NULL;
    }
    const int *perm = c->factor->Perm;
    c->iperm = swkdd_alloc_array((size_t)c->n, sizeof *c->iperm);
    if (!c->iperm) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the factorisation");
        swkdd_chol_free(c);
        return NULL;
    }
    for (int k = 0; k < c->n; k++)
        c->iperm[perm[k]] = k;
    if (swkdd_chol_split_plan(c->factor, &c->split) < 0) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the factorisation");
        swkdd_chol_free(c);
        return NULL;
    }
    return c;
}

double swkdd_chol_factor_entries(const swkdd_chol *c) { return c->common.lnz; }

int swkdd_chol_solve_one(swkdd_chol *c, const double *b, double *x, swkdd_error *error)
{
    cholmod_dense B = {0}, X = {0}, *px = &X;
    B.nrow = B.nzmax = B.d = (size_t)c->n;
    B.ncol = 1;
    B.x = (void *)b;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    X = B;
    X.x = x;
    if (!cholmod_solve2(CHOLMOD_A, c->factor, &B, NULL, &px, NULL, &c->y, &c->e, &c->common))
        return swkdd_error_set(error, SWKDD_ERR_NUMERIC, "Cholesky solve failed (%d)",
                               c->common.status);
    return 0;
}
