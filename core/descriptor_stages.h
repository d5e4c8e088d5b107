/*
 * descriptor_stages.h — the stages between eigenpairs and the descriptor's vectors (SPEC
 * §5–7, and the spectrum), shared by pipeline.c and the tests that check each stage.
 */
#ifndef SWKDD_DESCRIPTOR_STAGES_H
#define SWKDD_DESCRIPTOR_STAGES_H

#include "internal.h"

struct swkdd_descriptor {
    swkdd_params params;
    int version;
    swkdd_mesh_stats stats;
    swkdd_timings timings;
    int k;
    double *eigenvalues;              /* k, ascending, including the zero mode(s) */
    /* k, with spectrum_mass = mixed: the mixed-mass quotients the spectrum read; NULL when
     * rebuilt from parts (they are not stored) and with the lumped mass (the eigenvalues) */
    double *mixed_modes;
    int bins;
    double *vec[SWKDD_VARIANT_COUNT]; /* bins each */
    swkdd_format source_format;       /* of the bytes described; UNKNOWN otherwise */
};

/* Allocates an empty descriptor with room for k eigenvalues and bins-long vectors. */
swkdd_descriptor *swkdd_descriptor_alloc(const swkdd_params *params, int k, int bins);

/* Index of the first non-zero eigenvalue: eigenvalues below ZERO_MODE_RATIO * lambda_max
 * (in absolute value) are the constant modes of the components. */
#define SWKDD_ZERO_MODE_RATIO 1e-7
int swkdd_first_nonzero_mode(const double *evals, int k);

/* SPEC §5: w_i for the kept eigenvalues evals[0..kept-1] (all > 0), written to w. */
int swkdd_wks_weights(const double *evals, int kept, int energies, double variance,
                      double *w, swkdd_error *error);

/* SPEC §6: farthest-point samples. xyz (3n), mass (n). Writes m indices to samples and
 * the normalised cell measure to mu (m). m = min(requested, n) is returned. */
int swkdd_sample_farthest(const double *xyz, const double *mass, int n, int requested,
                          int *samples, double *mu, swkdd_error *error);

/* SPEC §7: from the m x K embedding psi (row-major, row a = psi(x_a)) and measure mu,
 * the three vectors of length bins; range says where the CDF's thresholds start. */
int swkdd_wkdd_vectors(const double *psi, int m, int kdim, const double *mu, int bins,
                       swkdd_cdf_range range, double *swkdd, double *cdf, double *svd,
                       swkdd_error *error);

/* The spectrum's mixed-mass eigenvalues (spectrum.c): for each of the k M-orthonormal
 * eigenvectors (evecs, k columns of n = m->nv) of the lumped problem with mass `mass`,
 * its Rayleigh quotient under (M_lumped + M_consistent) / 2 on the triangles of m (the
 * area-1 mesh the operator was built on), ascending, into out (k). */
int swkdd_mixed_mass_eigenvalues(const swkdd_mesh *m, const double *mass, const double *evals,
                                 const double *evecs, int k, double *out, swkdd_error *error);

/* The mesh the spectral step works on (pipeline.c): m (modified in place) cleaned,
 * simplified to the budget, glued (the bridges into glue), capped, scaled to area 1 and
 * faired, as swkdd_describe prepares it; st and t as the descriptor's stats and timings. */
int swkdd_spectral_mesh(swkdd_mesh *m, const swkdd_params *p, swkdd_mesh_stats *st,
                        swkdd_timings *t, swkdd_bridges *glue, swkdd_error *error);
/* The operator swkdd_describe solves for a mesh: stiffness L (upper CSC, with the glue's
 * bridges) and lumped mass (n entries, malloc'ed) of swkdd_spectral_mesh's mesh; for
 * comparing eigensolvers on exactly that problem (bench/write_operator.c). */
int swkdd_spectral_operator(const swkdd_mesh *mesh, const swkdd_params *p, swkdd_csc *L,
                            double **mass, swkdd_error *error);

#endif
