/*
 * eigs_polish.c — eigenvector values at near-massless vertices.
 *
 * A vertex whose incident triangles are all needles can have a lumped mass 1e-9 of the
 * mean (decimated and CT-segmented skulls have a few). Its value hardly enters the M-norm,
 * so an iterative solver converges without pinning it down: the block Lanczos residual
 * test, in the M-norm, cannot see it, and the dense solver loses it to the conditioning
 * of M. Yet the value is fixed by its row of the equation, L_ii phi_i + sum_j L_ij phi_j =
 * lambda m_i phi_i, and it matters if a sample point lands there. So the values at the
 * light vertices S are recomputed from those rows, the others held fixed: the small
 * system (L - lambda M)_SS phi_S = -L_S,rest phi_rest, positive definite (a principal
 * block of a positive semidefinite L, every cluster of S touching the rest), is solved by
 * conjugate gradients (light vertices come in strongly coupled pairs and clusters, which
 * stall Gauss-Seidel). Their mass is below SWKDD_POLISH_MASS_REL of the mean, so the
 * M-inner products move by less than 1e-5 / n per vertex changed: M-orthonormality holds.
 */
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    int count;
    int *slot;       /* n: vertex -> index in S, or -1 */
    int *vertex;     /* the light vertices, ascending */
    int *row_start;  /* count + 1: their rows in row_col/row_val (off-diagonals) */
    int *row_col;
    double *row_val;
    double *diag;    /* L_ii */
} light_rows;

static void light_free(light_rows *r)
{
    free(r->slot);
    free(r->vertex);
    free(r->row_start);
    free(r->row_col);
    free(r->row_val);
    free(r->diag);
}

/* The full rows of L (both triangles of the upper-stored CSC) at the light vertices. */
static int light_collect(const swkdd_csc *L, const double *mass, light_rows *r)
{
    int n = L->n;
    double total = 0.0;
    for (int i = 0; i < n; i++)
        total += mass[i];
    double limit = SWKDD_POLISH_MASS_REL * total / n;
    int *slot = malloc((size_t)n * sizeof *slot);
    if (!slot)
        return -1;
    memset(r, 0, sizeof *r);
    for (int i = 0; i < n; i++)
        slot[i] = mass[i] < limit ? r->count++ : -1;
    if (r->count == 0) {
        free(slot);
        return 0;
    }
    r->vertex = malloc((size_t)r->count * sizeof *r->vertex);
    r->row_start = calloc((size_t)r->count + 1, sizeof *r->row_start);
    r->diag = calloc((size_t)r->count, sizeof *r->diag);
    int ok = r->vertex && r->row_start && r->diag;
    for (int i = 0; ok && i < n; i++)
        if (slot[i] >= 0)
            r->vertex[slot[i]] = i;
    /* Count, then fill: entry (i, j), i < j, belongs to row i and to row j. */
    for (int j = 0; ok && j < n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++) {
            int i = L->rowind[p];
            if (i == j)
                continue;
            if (slot[i] >= 0)
                r->row_start[slot[i] + 1]++;
            if (slot[j] >= 0)
                r->row_start[slot[j] + 1]++;
        }
    for (int s = 0; ok && s < r->count; s++)
        r->row_start[s + 1] += r->row_start[s];
    int total_entries = ok ? r->row_start[r->count] : 0;
    r->row_col = malloc(((size_t)total_entries + 1) * sizeof *r->row_col);
    r->row_val = malloc(((size_t)total_entries + 1) * sizeof *r->row_val);
    int *fill = calloc((size_t)r->count + 1, sizeof *fill);
    ok = ok && r->row_col && r->row_val && fill;
    for (int j = 0; ok && j < n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++) {
            int i = L->rowind[p];
            if (i == j) {
                if (slot[i] >= 0)
                    r->diag[slot[i]] = L->val[p];
                continue;
            }
            if (slot[i] >= 0) {
                int at = r->row_start[slot[i]] + fill[slot[i]]++;
                r->row_col[at] = j;
                r->row_val[at] = L->val[p];
            }
            if (slot[j] >= 0) {
                int at = r->row_start[slot[j]] + fill[slot[j]]++;
                r->row_col[at] = i;
                r->row_val[at] = L->val[p];
            }
        }
    free(fill);
    r->slot = slot;
    if (!ok) {
        light_free(r);
        return -1;
    }
    return 0;
}

/* y = (L - lambda M)_SS x on the light vertices. */
static void light_apply(const light_rows *r, const double *mass, double lambda, const double *x,
                        double *y)
{
    for (int s = 0; s < r->count; s++) {
        double acc = (r->diag[s] - lambda * mass[r->vertex[s]]) * x[s];
        for (int p = r->row_start[s]; p < r->row_start[s + 1]; p++) {
            int t = r->slot[r->row_col[p]];
            if (t >= 0)
                acc += r->row_val[p] * x[t];
        }
        y[s] = acc;
    }
}

static double dot(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* Conjugate gradients for the correction d with (L - lambda M)_SS d = -res_S, where res
 * is the current residual ((L - lambda M) phi)_S; phi_S += d. Work: 4 |S| doubles. */
static void polish_vector(const light_rows *r, const double *mass, double lambda, double *phi,
                          double *work)
{
    int c = r->count;
    double *res = work, *d = work + c, *p = work + 2 * c, *ap = work + 3 * c;
    for (int s = 0; s < c; s++) { /* res = -((L - lambda M) phi)_S, full rows */
        int i = r->vertex[s];
        double acc = (r->diag[s] - lambda * mass[i]) * phi[i];
        for (int q = r->row_start[s]; q < r->row_start[s + 1]; q++)
            acc += r->row_val[q] * phi[r->row_col[q]];
        res[s] = -acc;
        d[s] = 0.0;
        p[s] = res[s];
    }
    double rr = dot(res, res, c), start = rr;
    for (int it = 0; it < 2 * c + 10 && rr > 1e-30 * start && rr > 0.0; it++) {
        light_apply(r, mass, lambda, p, ap);
        double pap = dot(p, ap, c);
        if (!(pap > 0.0))
            break; /* not positive definite here: keep what we have */
        double alpha = rr / pap, next = 0.0;
        for (int s = 0; s < c; s++) {
            d[s] += alpha * p[s];
            res[s] -= alpha * ap[s];
            next += res[s] * res[s];
        }
        for (int s = 0; s < c; s++)
            p[s] = res[s] + next / rr * p[s];
        rr = next;
    }
    if (!(rr <= start)) /* no improvement (or NaN): leave the vector as it was */
        return;
    for (int s = 0; s < c; s++)
        if (isfinite(d[s]))
            phi[r->vertex[s]] += d[s];
}

int swkdd_eigs_polish(const swkdd_csc *L, const double *mass, int k, const double *evals,
                      double *evecs)
{
    light_rows r;
    if (light_collect(L, mass, &r) < 0)
        return -1;
    if (r.count == 0)
        return 0;
    double *work = malloc(4 * (size_t)r.count * sizeof *work);
    if (!work) {
        light_free(&r);
        return -1;
    }
    for (int q = 0; q < k; q++)
        polish_vector(&r, mass, evals[q], evecs + (size_t)q * L->n, work);
    int count = r.count;
    free(work);
    light_free(&r);
    return count;
}
