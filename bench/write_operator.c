/*
 * write_operator.c — writes the eigenproblem swkdd_describe solves for a mesh, for
 * bench/eigs_scipy.py to solve it with SciPy (the side-by-side comparison of `make
 * bench-scipy`).
 *
 * The mesh is prepared exactly as the pipeline prepares it (swkdd_spectral_operator:
 * clean, simplify to the budget, glue, cap, area 1, fair; default parameters), and
 * OUT_DIR receives:
 *   L.mtx     the stiffness matrix, Matrix Market "coordinate real symmetric" (the upper
 *             triangle the solver factors, 1-based, 17 significant digits);
 *   mass.txt  the lumped mass, one value per line;
 *   problem.txt  n, k (eigenpairs wanted) and sigma (the shift the solver factors
 *             L - sigma M with, swkdd_eigs_shift) as "key value" lines.
 *
 * usage: write_operator [--max-vertices N] MESH OUT_DIR   (N as describe's; 0 = never simplify)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "descriptor_stages.h"
#include "load.h"
#include "spectral.h"

static int write_matrix(const char *path, const swkdd_csc *L)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    /* upper CSC = lower CSR: entry (row i, column j), i <= j, is written as (j, i) */
    fprintf(f, "%%%%MatrixMarket matrix coordinate real symmetric\n%d %d %d\n", L->n, L->n,
            L->colptr[L->n]);
    for (int j = 0; j < L->n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            fprintf(f, "%d %d %.17g\n", j + 1, L->rowind[p] + 1, L->val[p]);
    return fclose(f);
}

int main(int argc, char **argv)
{
    swkdd_params p;
    swkdd_params_init(&p);
    if (argc == 5 && !strcmp(argv[1], "--max-vertices")) {
        p.max_vertices = (size_t)strtoull(argv[2], NULL, 10);
        argv += 2;
        argc -= 2;
    }
    if (argc != 3) {
        fprintf(stderr, "usage: write_operator [--max-vertices N] MESH OUT_DIR\n");
        return 2;
    }
    char *data, path[4096];
    size_t size;
    swkdd_error e = {0};
    swkdd_mesh *m = cli_read_file(argv[1], &data, &size, &e) == 0
                        ? swkdd_mesh_read(data, size, SWKDD_FORMAT_UNKNOWN, NULL, &e) : NULL;
    swkdd_csc L = {0};
    double *mass = NULL;
    if (!m || swkdd_spectral_operator(m, &p, &L, &mass, &e) < 0) {
        fprintf(stderr, "write_operator: %s: %s\n", argv[1], e.text);
        return 1;
    }
    mkdir(argv[2], 0755);
    snprintf(path, sizeof path, "%s/L.mtx", argv[2]);
    int rc = write_matrix(path, &L);
    snprintf(path, sizeof path, "%s/mass.txt", argv[2]);
    FILE *f = fopen(path, "w");
    for (int i = 0; f && i < L.n; i++)
        fprintf(f, "%.17g\n", mass[i]);
    rc |= !f || fclose(f) != 0;
    snprintf(path, sizeof path, "%s/problem.txt", argv[2]);
    f = fopen(path, "w");
    if (f)
        fprintf(f, "n %d\nk %d\nsigma %.17g\n", L.n, p.k, swkdd_eigs_shift(mass, L.n));
    rc |= !f || fclose(f) != 0;
    if (rc)
        fprintf(stderr, "write_operator: could not write %s\n", argv[2]);
    free(data);
    free(mass);
    swkdd_csc_free(&L);
    swkdd_mesh_free(m);
    return rc ? 1 : 0;
}
