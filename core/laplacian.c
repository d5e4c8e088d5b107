/*
 * laplacian.c — the Laplace–Beltrami entry point and the sparse matrix it hands on.
 *
 * swkdd_laplacian_build checks the mesh and dispatches to the cotangent operator on the
 * mesh as given (laplacian_cotan.c) or on the intrinsic Delaunay tufted cover
 * (laplacian_intrinsic.c). Both produce strictly-upper off-diagonal triplets; this file
 * turns them into the upper-triangle CSC (CHOLMOD stype = 1) with duplicates summed and
 * the diagonal set to minus the row sum, so L 1 = 0 holds by construction rather than by
 * luck of rounding. It also owns the CSC helpers (free, symmetric product).
 */
#include "spectral.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void swkdd_csc_free(swkdd_csc *a)
{
    if (!a)
        return;
    free(a->colptr);
    free(a->rowind);
    free(a->val);
    memset(a, 0, sizeof *a);
}

void swkdd_csc_symv(const swkdd_csc *a, const double *x, double *y)
{
    for (int i = 0; i < a->n; i++)
        y[i] = 0.0;
    for (int j = 0; j < a->n; j++) {
        double xj = x[j], acc = 0.0;
        for (int p = a->colptr[j]; p < a->colptr[j + 1]; p++) {
            int i = a->rowind[p];
            double v = a->val[p];
            acc += v * x[i];
            if (i != j)
                y[i] += v * xj; /* the mirrored lower-triangle entry */
        }
        y[j] += acc;
    }
}

/* Sorts one column's (row, value) pairs by row: columns hold a vertex's neighbours, so
 * they are short and insertion sort wins. */
static void sort_column(int *row, double *val, int len)
{
    for (int a = 1; a < len; a++) {
        int r = row[a];
        double v = val[a];
        int b = a - 1;
        while (b >= 0 && row[b] > r) {
            row[b + 1] = row[b];
            val[b + 1] = val[b];
            b--;
        }
        row[b + 1] = r;
        val[b + 1] = v;
    }
}

/* Sums duplicate rows of a sorted column in place; returns the new length. */
static int merge_column(int *row, double *val, int len)
{
    int out = 0;
    for (int a = 0; a < len; a++) {
        if (out > 0 && row[out - 1] == row[a])
            val[out - 1] += val[a];
        else {
            row[out] = row[a];
            val[out] = val[a];
            out++;
        }
    }
    return out;
}

static int csc_alloc(swkdd_csc *out, int n, size_t nnz)
{
    memset(out, 0, sizeof *out);
    out->n = n;
    out->colptr = swkdd_calloc_array((size_t)n + 1, sizeof *out->colptr);
    out->rowind = swkdd_alloc_array(nnz, sizeof *out->rowind);
    out->val = swkdd_alloc_array(nnz, sizeof *out->val);
    return out->colptr && out->rowind && out->val ? 0 : -1;
}

/* Diagonal = -(row sum of the off-diagonal entries), both triangles. Stored last in
 * each column (rows are sorted and the diagonal has the largest row index). */
static void set_zero_row_sum_diagonal(swkdd_csc *a, double *rowsum)
{
    memset(rowsum, 0, (size_t)a->n * sizeof *rowsum);
    for (int j = 0; j < a->n; j++)
        for (int p = a->colptr[j]; p < a->colptr[j + 1] - 1; p++) {
            rowsum[a->rowind[p]] += a->val[p];
            rowsum[j] += a->val[p];
        }
    for (int j = 0; j < a->n; j++)
        a->val[a->colptr[j + 1] - 1] = -rowsum[j];
}

int swkdd_csc_from_offdiag(int n, size_t count, const int *row, const int *col,
                           const double *val, swkdd_csc *out, swkdd_error *error)
{
    memset(out, 0, sizeof *out);
    if (n <= 0 || count > (size_t)INT_MAX - (size_t)n)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT, "sparse matrix too large (%zu entries)",
                               count);
    swkdd_csc a = {0};
    int *fill = swkdd_calloc_array((size_t)n + 1, sizeof *fill);
    double *rowsum = swkdd_alloc_array((size_t)n, sizeof *rowsum);
    if (!fill || !rowsum || csc_alloc(&a, n, count + (size_t)n) < 0) {
        free(fill);
        free(rowsum);
        swkdd_csc_free(&a);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the Laplacian");
    }
    for (size_t t = 0; t < count; t++) {
        if (col[t] < 0 || col[t] >= n || row[t] < 0 || row[t] >= col[t]) {
            free(fill);
            free(rowsum);
            swkdd_csc_free(&a);
            return swkdd_error_set(error, SWKDD_ERR_USAGE,
                                   "triplet %zu (%d, %d) is not strictly upper in %d x %d", t,
                                   row[t], col[t], n, n);
        }
        a.colptr[col[t] + 1]++;
    }
    for (int j = 0; j < n; j++)
        a.colptr[j + 1] += a.colptr[j] + 1; /* +1: room for the diagonal */
    for (int j = 0; j < n; j++)
        fill[j] = a.colptr[j];
    for (size_t t = 0; t < count; t++) {
        int p = fill[col[t]]++;
        a.rowind[p] = row[t];
        a.val[p] = val[t];
    }
    /* Sort, merge duplicates, append the diagonal and compact towards the front. */
    int w = 0;
    for (int j = 0; j < n; j++) {
        int start = a.colptr[j], len = fill[j] - start;
        sort_column(a.rowind + start, a.val + start, len);
        len = merge_column(a.rowind + start, a.val + start, len);
        a.colptr[j] = w;
        memmove(a.rowind + w, a.rowind + start, (size_t)len * sizeof *a.rowind);
        memmove(a.val + w, a.val + start, (size_t)len * sizeof *a.val);
        w += len;
        a.rowind[w] = j;
        a.val[w] = 0.0;
        w++;
    }
    a.colptr[n] = w;
    set_zero_row_sum_diagonal(&a, rowsum);
    free(fill);
    free(rowsum);
    *out = a;
    return 0;
}

size_t swkdd_mass_floor(double *mass, int n)
{
    double total = 0.0;
    for (int i = 0; i < n; i++)
        total += mass[i];
    double floor = SWKDD_MASS_FLOOR_REL * (total > 0.0 ? total / n : 1.0);
    size_t raised = 0;
    for (int i = 0; i < n; i++)
        if (!(mass[i] >= floor)) {
            mass[i] = floor;
            raised++;
        }
    return raised;
}

/* Referenced coordinates must be finite: a NaN would poison every cotangent nearby. */
static int check_mesh(const swkdd_mesh *mesh, swkdd_error *error)
{
    if (!mesh || mesh->nv == 0 || mesh->nf == 0)
        return swkdd_error_set(error, SWKDD_ERR_MESH, "the mesh has no triangles");
    if (mesh->nv > (size_t)INT_MAX / 8 || mesh->nf > (size_t)INT_MAX / 8)
        return swkdd_error_set(error, SWKDD_ERR_LIMIT,
                               "%zu vertices / %zu faces is too large for the Laplacian",
                               mesh->nv, mesh->nf);
    for (size_t t = 0; t < 3 * mesh->nf; t++) {
        size_t v = mesh->tri[t];
        if (v >= mesh->nv)
            return swkdd_error_set(error, SWKDD_ERR_MESH,
                                   "face %zu refers to vertex %zu of %zu", t / 3, v, mesh->nv);
        const double *p = mesh->xyz + 3 * v;
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
            return swkdd_error_set(error, SWKDD_ERR_MESH,
                                   "vertex %zu has a non-finite coordinate", v);
    }
    return 0;
}

int swkdd_laplacian_build(const swkdd_mesh *mesh, swkdd_laplacian kind, swkdd_csc *L,
                          double *mass, swkdd_error *error)
{
    memset(L, 0, sizeof *L);
    if (check_mesh(mesh, error) < 0)
        return -1;
    switch (kind) {
    case SWKDD_LAPLACIAN_COTAN:
        return swkdd_laplacian_cotan(mesh, L, mass, error);
    case SWKDD_LAPLACIAN_INTRINSIC:
        return swkdd_laplacian_intrinsic(mesh, L, mass, NULL, error);
    }
    return swkdd_error_set(error, SWKDD_ERR_USAGE, "unknown Laplacian kind %d", (int)kind);
}

int swkdd_laplacian_add_bridges(swkdd_csc *L, const swkdd_bridges *bridges,
                                swkdd_error *error)
{
    long count = bridges->count;
    const uint32_t *pairs = bridges->pairs;
    size_t offdiag = (size_t)L->colptr[L->n] - (size_t)L->n, total = offdiag + (size_t)count;
    int *row = swkdd_alloc_array(total, sizeof *row), *col = swkdd_alloc_array(total, sizeof *col);
    double *val = swkdd_alloc_array(total, sizeof *val);
    if (!row || !col || !val) {
        free(row);
        free(col);
        free(val);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for the glued Laplacian");
    }
    size_t t = 0;
    for (int j = 0; j < L->n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            if (L->rowind[p] != j) {
                row[t] = L->rowind[p];
                col[t] = j;
                val[t++] = L->val[p];
            }
    for (long b = 0; b < count; b++) { /* pairs are lo < hi: strictly upper */
        row[t] = (int)pairs[2 * b];
        col[t] = (int)pairs[2 * b + 1];
        val[t++] = -bridges->weight[b]; /* off-diagonals are minus the stiffness */
    }
    swkdd_csc glued;
    int rc = swkdd_csc_from_offdiag(L->n, t, row, col, val, &glued, error);
    free(row);
    free(col);
    free(val);
    if (rc == 0) {
        swkdd_csc_free(L);
        *L = glued;
    }
    return rc;
}
