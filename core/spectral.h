/*
 * spectral.h — what the Laplacian and eigensolver files of core/ share with each other
 * and with their tests, beyond the entry points declared in internal.h.
 *
 * Kept apart from internal.h so that the spectral stage can grow its helpers without
 * touching the header every stage edits.
 */
#ifndef SWKDD_SPECTRAL_H
#define SWKDD_SPECTRAL_H

#include "internal.h"

/* ---- Sparse assembly (laplacian.c) ---------------------------------------------- */

/* Builds the n x n symmetric CSC (upper triangle, diagonal present in every column) from
 * `count` strictly-upper off-diagonal triplets (row[t] < col[t], duplicates summed) and
 * sets the diagonal so that every row sums to zero (L 1 = 0 up to rounding). On failure
 * *out is left empty. */
int swkdd_csc_from_offdiag(int n, size_t count, const int *row, const int *col,
                           const double *val, swkdd_csc *out, swkdd_error *error);

/* Floors masses at `floor_rel` times their mean so that M is positive definite even when
 * a vertex touches only degenerate triangles; returns how many were raised. */
#define SWKDD_MASS_FLOOR_REL 1e-12
size_t swkdd_mass_floor(double *mass, int n);

/* ---- Triangle geometry shared by both operators (laplacian_cotan.c) -------------- */

/* Corner cotangents are computed as dot / max(2 area, SWKDD_COT_EPS * lmax^2), where
 * lmax is the triangle's longest edge: the same denominator for all three corners, so a
 * clamped triangle contributes a positive multiple of its true (positive semidefinite)
 * element matrix and |cot| <= 1 / SWKDD_COT_EPS. Angles below ~1e-6 rad are degenerate. */
#define SWKDD_COT_EPS 1e-6

/* Corner cotangents of a triangle from its side lengths alone: cot[0] at the corner
 * facing side a, cot[1] facing b, cot[2] facing c, as (b^2 + c^2 - a^2) / (4 area) with
 * the same floor as above; returns the area (Kahan's stable Heron; 0 if rounding breaks
 * the triangle inequality). */
double swkdd_triangle_cots(double a, double b, double c, double cot[3]);

/* ---- The intrinsic tufted cover (intrinsic_mesh.c) -------------------------------- */

/* A closed Delta-complex with edge lengths: faces are 3 consecutive halfedge slots
 * (slot s = 3 f + c, next(s) = 3 f + (c + 1) % 3); slot s runs from vert[s] to
 * vert[next(s)]. Vertices are the mesh's own indices: the cover never needs vertex
 * rings, only edges, so non-manifold vertices are no obstacle. */
typedef struct {
    int sheets;        /* 2, or 1 for a closed oriented manifold (see swkdd_cover_build) */
    int faces;         /* sheets x the faces used */
    int edges;         /* 3/2 x faces */
    uint32_t *vert;    /* 3 * faces */
    int *twin;         /* 3 * faces */
    int *edge;         /* 3 * faces: edge id of the slot */
    int *edge_slot;    /* edges: one slot of the edge */
    double *len;       /* edges */
} swkdd_cover;

/* Face f (without a repeated vertex) becomes two cover faces, f+ as given and f- reversed;
 * around each mesh edge with faces f_1..f_j (ascending index) the side of f_a running
 * lo -> hi is glued to the side of f_(a+1 mod j) running hi -> lo. A boundary edge glues a
 * face to its own copy, a manifold edge gives two sheets, a j-face edge a 2j-sided cycle.
 * When every edge is manifold and consistently oriented the two sheets are disjoint
 * mirror images that flip identically, so only the + sheet is built (sheets = 1): same
 * operator, half the work. */
int swkdd_cover_build(const swkdd_mesh *mesh, swkdd_cover *cover, size_t *faces_skipped,
                      swkdd_error *error);
void swkdd_cover_free(swkdd_cover *cover);

/* Flips edges whose cotan weight cot alpha + cot beta is below -SWKDD_FLIP_TOL until none
 * is (intrinsic Delaunay), or until max_flips. Returns the number of flips, or -1 on OOM. */
#define SWKDD_FLIP_TOL 1e-10
long swkdd_cover_delaunay(swkdd_cover *cover, long max_flips, swkdd_error *error);

/* The cotan weight of one cover edge (both sides), for tests. */
double swkdd_cover_edge_weight(const swkdd_cover *cover, int edge);

/* ---- The two operators ------------------------------------------------------------ */

int swkdd_laplacian_cotan(const swkdd_mesh *mesh, swkdd_csc *L, double *mass,
                          swkdd_error *error);

typedef struct {
    size_t edges;          /* edges of the tufted cover (3 x faces used) */
    size_t flips;          /* intrinsic edge flips performed */
    int flip_cap_reached;  /* 1 if flipping stopped at the safety cap */
    size_t faces_skipped;  /* faces with a repeated vertex, ignored */
} swkdd_intrinsic_info;

/* info may be NULL. */
int swkdd_laplacian_intrinsic(const swkdd_mesh *mesh, swkdd_csc *L, double *mass,
                              swkdd_intrinsic_info *info, swkdd_error *error);

/* ---- Large working arrays (spectral_alloc.c) --------------------------------------- */

/* n * size bytes, 64-byte aligned; NULL on overflow or OOM. Free with free(). */
void *swkdd_alloc_big(size_t n, size_t size);

/* ---- Cholesky of L - sigma M (cholesky.c) ------------------------------------------ */

typedef struct swkdd_chol swkdd_chol;

/* Analyses and factors K = L - sigma M (supernodal LL'). If rounding makes K indefinite
 * the shift is enlarged (*sigma is updated: use it for the eigenvalues); NUMERIC error
 * if that does not help either. */
swkdd_chol *swkdd_chol_factor(const swkdd_csc *L, const double *mass, double *sigma,
                              swkdd_error *error);
void swkdd_chol_free(swkdd_chol *c);
double swkdd_chol_factor_entries(const swkdd_chol *c);

/* x = K^-1 b for one right-hand side, through cholmod_solve2 (workspace kept in c). */
int swkdd_chol_solve_one(swkdd_chol *c, const double *b, double *x, swkdd_error *error);

/* X = S_out K^-1 S_in X for b column-major right-hand sides (leading dimension ldx >= n),
 * S = diag(scale) (NULL: identity). work comes from swkdd_chol_work_alloc(n, >= b) (free
 * it with free). Reads the factor only: concurrent calls on one factor are safe with
 * separate work. */
int swkdd_chol_solve_block(const swkdd_chol *c, int b, double *x, int ldx,
                           const double *scale_in, const double *scale_out, double *work,
                           swkdd_error *error);
double *swkdd_chol_work_alloc(int n, int b);

/* How swkdd_chol_solve_block spreads over threads: AUTO picks the tree split when it is
 * planned and the block is big enough, else the right-hand sides split, else one thread.
 * The others force one way (for tests; TREE falls back to ONE if no split was planned). */
enum { SWKDD_CHOL_AUTO = 0, SWKDD_CHOL_ONE, SWKDD_CHOL_COLUMNS, SWKDD_CHOL_TREE };
void swkdd_chol_set_mode(swkdd_chol *c, int mode);

/* ---- Eigensolvers ------------------------------------------------------------------ */

/* Shift used by the sparse solvers: sigma = -SWKDD_SHIFT_REL * 4 pi / sum(mass). By
 * Weyl's law lambda_k ~ 4 pi k / area, so this is ~1e-3 of the first nonzero eigenvalue
 * of a round area-A surface: L - sigma M is positive definite (one Cholesky, no pivoting)
 * yet the spectrum we want is barely moved away from the shift. */
#define SWKDD_SHIFT_REL 1e-3
double swkdd_eigs_shift(const double *mass, int n);

/* Block shift-invert Lanczos with thick restarts on multi-right-hand-side Cholesky
 * solves (eigs_block.c, eigs_block_orth.c): the fast path, thread-safe (no ARPACK).
 *
 * Default convergence tolerance of the block solver: relative Ritz residual in the
 * shift-inverted problem. On real skulls 1e-5 gives eigenvalues to ~1e-10 relative and
 * the WKS-weighted spectral projector (what the descriptor sees) to ~1e-8 of a 1e-11
 * solve (bench/bench_eigs.c measures this). */
#define SWKDD_BLOCK_TOL 1e-5

typedef struct {
    int block;        /* right-hand sides per solve */
    int max_basis;    /* basis columns before a thick restart */
    int keep;         /* Ritz vectors kept at a restart (0: automatic) */
    double tol;       /* converged when ||T x - theta x|| <= tol theta */
    int max_restarts;
    struct swkdd_eigs_block_stats *stats; /* optional per-stage timings (bench), or NULL */
} swkdd_eigs_block_opts;
typedef struct swkdd_eigs_block_stats {
    double factor_ms, solve_ms, orth_ms, rr_ms, restart_ms, vectors_ms;
    int basis;           /* basis columns at convergence */
    int global_skipped;  /* blocks whose global orthogonalisation pass was skipped */
} swkdd_eigs_block_stats;
void swkdd_eigs_block_defaults(swkdd_eigs_block_opts *opts, int n, int k);
int swkdd_eigs_block_run(const swkdd_csc *L, const double *mass, int k,
                         const swkdd_eigs_block_opts *opts, double *evals, double *evecs,
                         swkdd_eigs_info *info, swkdd_error *error);
int swkdd_eigs_block(const swkdd_csc *L, const double *mass, int k, double *evals,
                     double *evecs, swkdd_eigs_info *info, swkdd_error *error);

/* Dense path limits: swkdd_eigs goes dense up to SWKDD_DENSE_MAX_N vertices (or 3k; the
 * crossover with the block solver measured at k = 100 is ~600); the dense solver refuses
 * more than SWKDD_DENSE_LIMIT_N (2 n^2 doubles of memory). */
#define SWKDD_DENSE_MAX_N 600
#define SWKDD_DENSE_LIMIT_N 8000
/* swkdd_eigs fails with SWKDD_ERR_NUMERIC above this max_residual (see
 * swkdd_eigs_residual): a wrong solve gives ~1. */
#define SWKDD_RESIDUAL_MAX 1e-3

/* Recomputes the eigenvector values at vertices lighter than SWKDD_POLISH_MASS_REL of
 * the mean mass from their rows of L phi = lambda M phi (eigs_polish.c). Returns how many
 * vertices were polished, or -1 on OOM (vectors untouched: the caller must fail, since
 * unpolished vectors are a different answer). */
#define SWKDD_POLISH_MASS_REL 1e-5
int swkdd_eigs_polish(const swkdd_csc *L, const double *mass, int k, const double *evals,
                      double *evecs);

/* Shared post-processing (eigs.c): flips each vector so that its entry of largest
 * magnitude (lowest index on ties) is positive. */
void swkdd_eigs_fix_signs(int n, int k, double *evecs);

/* max_i ||L phi_i - lambda_i M phi_i|| / || |L| |phi_i| + |lambda_i| M |phi_i| ||: the
 * residual relative to the size of the terms that cancel in it (a normwise form of the
 * Oettli-Prager backward error), in the M^-1 norm (sqrt(sum r_j^2 / m_j), the dual of
 * the M-norm) with masses floored at SWKDD_RESIDUAL_MASS_FLOOR of the mean. Plain
 * ||r|| / |lambda| is no good on real skulls: cotangents of needles reach 1e5, so an
 * eigenvector correct to 1e-8 in the M-norm (what the descriptor uses) still leaves
 * residuals of ~10 there. A correct pair scores ~1e-9..1e-6, garbage ~1. */
#define SWKDD_RESIDUAL_MASS_FLOOR 1e-3
/* 0 with *worst set, or -1 when out of memory (no guess: the bound decides the answer). */
int swkdd_eigs_residual(const swkdd_csc *L, const double *mass, int k, const double *evals,
                        const double *evecs, double *worst);

#endif
