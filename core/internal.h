/*
 * internal.h — what the files of core/ share with each other and nobody else.
 *
 * It defines the mesh object, the sparse matrix handed from the Laplacian to the
 * eigensolver, and the error helpers. Nothing here is part of the public API, so it may
 * change freely; tests include it to reach the stages one by one.
 */
#ifndef SWKDD_INTERNAL_H
#define SWKDD_INTERNAL_H

#include "swkdd.h"

#include <math.h>
#include <stdarg.h>

struct swkdd_mesh {
    size_t nv, nf;
    double *xyz;          /* 3 * nv */
    uint32_t *tri;        /* 3 * nf */
    swkdd_format format;  /* source format, UNKNOWN for swkdd_mesh_new */
    size_t vertices_read; /* vertex records in the file before welding */
};

/* Takes ownership of xyz and tri (malloc'ed); returns NULL (and frees them) on OOM. */
swkdd_mesh *swkdd_mesh_adopt(double *xyz, size_t nv, uint32_t *tri, size_t nf);

/* Welds vertices with bit-identical coordinates (+0.0 and -0.0 are one), renumbering the
 * faces; the vertex order is first appearance. Returns 0 or -1 on OOM. */
int swkdd_mesh_weld(swkdd_mesh *mesh, swkdd_error *error);

/* Total surface area and per-face areas (area may be NULL). */
double swkdd_mesh_area(const swkdd_mesh *mesh, double *face_area);

/* Symmetric sparse matrix in compressed sparse column form, upper triangle with the
 * diagonal (CHOLMOD stype = 1), row indices sorted within each column. */
typedef struct {
    int n;
    int *colptr; /* n + 1 */
    int *rowind; /* colptr[n] */
    double *val; /* colptr[n] */
} swkdd_csc;

void swkdd_csc_free(swkdd_csc *a);
/* y = A x for the symmetric matrix stored as its upper triangle. */
void swkdd_csc_symv(const swkdd_csc *a, const double *x, double *y);

/* The Laplace–Beltrami pair of a cleaned mesh: stiffness L (positive semidefinite,
 * L = sum of cotangent weights, so L 1 = 0) and lumped mass M (diagonal, `mass`, n
 * entries). Units: with the mesh scaled to area 1, L is dimensionless and sum(mass) = 1.
 * The mesh is read as is; the caller scales it. */
int swkdd_laplacian_build(const swkdd_mesh *mesh, swkdd_laplacian kind, swkdd_csc *L,
                          double *mass, swkdd_error *error);

/* Implicit fairing of the area-1 surface (fairing.c, params.fairing = implicit): one
 * backward-Euler step of the mean-curvature flow, (M + t L) x' = M x with L of `kind` and
 * t = 1 / (32 pi k); the vertices of faces first_cap_face.. (the caps) and of open borders
 * stay. Moves vertices only; the caller scales the result back to area 1. */
int swkdd_mesh_fair(swkdd_mesh *mesh, swkdd_laplacian kind, int k, size_t first_cap_face,
                    swkdd_error *error);

/* Pieces glued into one surface (glue.c, components = glued): keeps the pieces in
 * contact with the largest (a vertex within SWKDD_GLUE_GAP median edge lengths of
 * another piece) but for loose ones (held so weakly that they would vibrate on their own
 * below SWKDD_GLUE_LOOSE times the k-th eigenvalue), drops the rest, updates components_kept, kept_area_fraction and area
 * in st, and fills the bridges (vertex pairs of the kept mesh and their stiffness,
 * malloc'ed, NULL when there are none). Returns the count or -1. */
typedef struct {
    uint32_t *pairs; /* 2 * count vertex indices, lo < hi */
    double *weight;  /* count stiffnesses */
    long count;
} swkdd_bridges;
#define SWKDD_GLUE_GAP 2.0
#define SWKDD_GLUE_MAX_WEIGHT 100.0
#define SWKDD_GLUE_LOOSE 2.0       /* loose: a mode under 2 x 4 pi k (glue.c, mark_loose) */
#define SWKDD_GLUE_LOOSE_AREA 0.01 /* and a piece under 1 % of the surface */
long swkdd_mesh_glue(swkdd_mesh *mesh, int k, swkdd_bridges *bridges, swkdd_mesh_stats *st,
                     swkdd_error *error);
void swkdd_bridges_free(swkdd_bridges *bridges);
/* Closes every boundary loop of the mesh (pinched ones too, not those through a
 * non-manifold edge) with a cap of about its own resolution, bent into the thin-plate
 * fill of its hole (holes.c, cap_fill.c), except the seams that seams' bridges (may be
 * NULL) join to another piece; *capped (when not NULL) receives the number of loops
 * closed. 0 or -1 (out of memory, a failed fill). */
int swkdd_mesh_cap_holes(swkdd_mesh *mesh, const swkdd_bridges *seams, size_t *capped,
                         swkdd_error *error);
/* Moves the vertices from first on (the caps) to the thin-plate fill of their holes, the
 * rest of the mesh held (cap_fill.c). 0, or -1 (out of memory, a failed factorisation). */
int swkdd_mesh_fill_caps(swkdd_mesh *mesh, size_t first, swkdd_error *error);
/* Adds each bridge as an edge of its stiffness to L (upper CSC with zero row sums, as
 * swkdd_laplacian_build makes it), keeping the row sums zero. */
int swkdd_laplacian_add_bridges(swkdd_csc *L, const swkdd_bridges *bridges,
                                swkdd_error *error);

/* Solver diagnostics. */
typedef struct {
    int solves;          /* linear solves with the factorisation */
    int iterations;      /* outer iterations/restarts */
    double max_residual; /* max_i ||L phi_i - lambda_i M phi_i|| relative to the terms'
                          * size (swkdd_eigs_residual in spectral.h) */
    const char *method;  /* "arpack-shift-invert", "dense-dsygvd", ... */
} swkdd_eigs_info;

/* The k smallest eigenpairs of L phi = lambda M phi, ascending, eigenvectors
 * M-orthonormal, stored column-major (vector i at evecs + i*n), sign fixed so that the
 * entry of largest magnitude is positive (determinism). info may be NULL. */
int swkdd_eigs_sparse(const swkdd_csc *L, const double *mass, int k, double *evals,
                      double *evecs, swkdd_eigs_info *info, swkdd_error *error);
int swkdd_eigs_dense(const swkdd_csc *L, const double *mass, int k, double *evals,
                     double *evecs, swkdd_eigs_info *info, swkdd_error *error);
/* Chooses dense for small n, sparse otherwise. */
int swkdd_eigs(const swkdd_csc *L, const double *mass, int k, double *evals, double *evecs,
               swkdd_eigs_info *info, swkdd_error *error);

/* Error helpers: all accept a NULL error. Return -1 so callers can `return set(...)`. */
int swkdd_error_set(swkdd_error *error, swkdd_error_code code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int swkdd_error_at(swkdd_error *error, swkdd_error_code code, long line, long long offset,
                   const char *fmt, ...) __attribute__((format(printf, 5, 6)));
void swkdd_error_clear(swkdd_error *error);

/* Euclidean distance of two points of 3 coordinates. */
static inline double swkdd_dist3(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Monotonic clock in milliseconds. */
double swkdd_now_ms(void);

/* Overflow-checked allocation: NULL if n*size overflows or malloc fails. */
void *swkdd_alloc_array(size_t n, size_t size);
void *swkdd_calloc_array(size_t n, size_t size);

#endif
