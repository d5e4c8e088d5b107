/*
 * pipeline.c — swkdd_describe: mesh in, descriptor out, each stage timed.
 *
 * clean -> simplify to the vertex budget -> glue the pieces -> cap the open borders
 * (holes = capped) -> scale to area 1 -> fair the surface (fairing = implicit) and scale it
 * to area 1 again ->
 * Laplacian (with the glue's bridges) -> eigenpairs -> WKS weights -> samples and
 * measure -> wkdd vectors, and the spectrum from the eigenpairs. The caller's mesh is never
 * modified; all work happens on a copy.
 */
#include "descriptor_stages.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Cleaning, the vertex budget, (components = glued) the gluing of the pieces and (holes =
 * capped) the caps on their open borders; fills the stats (of the mesh before its caps,
 * but for the vertex and face counts the spectral step uses) and the two timings, and
 * hands back the bridges between the glued pieces. */
static int prepare_mesh(swkdd_mesh *m, const swkdd_params *p, swkdd_mesh_stats *st,
                        swkdd_timings *t, swkdd_bridges *glue, size_t *first_cap_face,
                        swkdd_error *e)
{
    double t0 = swkdd_now_ms();
    if (swkdd_mesh_clean(m, p->components, st, e) < 0)
        return -1;
    double t1 = swkdd_now_ms();
    t->clean_ms = t1 - t0;
    st->vertices_before_simplify = m->nv;
    if (p->max_vertices && m->nv > p->max_vertices) {
        if (swkdd_mesh_simplify_to_vertices(m, p->max_vertices, e) < 0)
            return -1;
        swkdd_mesh_stats after;
        if (swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &after, e) < 0)
            return -1;
        st->simplified = 1;
    }
    if (p->components == SWKDD_COMPONENTS_GLUED &&
        swkdd_mesh_glue(m, p->k, glue, st, e) < 0)
        return -1;
    *first_cap_face = m->nf; /* the caps' faces come after the mesh's own */
    if (p->holes == SWKDD_HOLES_CAPPED && swkdd_mesh_cap_holes(m, glue, NULL, e) < 0)
        return -1;
    t->simplify_ms = swkdd_now_ms() - t1;
    st->vertices = m->nv;
    st->faces = m->nf;
    return 0;
}

static void scale_to_unit_area(swkdd_mesh *m)
{
    double area = swkdd_mesh_area(m, NULL);
    double s = area > 0.0 ? 1.0 / sqrt(area) : 1.0;
    for (size_t i = 0; i < 3 * m->nv; i++)
        m->xyz[i] *= s;
}

/* The spectrum variant from the eigenpairs: the eigenvalues as solved (lumped) or their
 * mixed-mass Rayleigh quotients (spectrum.c). */
static int spectrum_of(const swkdd_mesh *m, const double *mass, const double *evecs,
                       swkdd_descriptor *d, swkdd_error *e)
{
    const swkdd_params *p = &d->params;
    double *out = d->vec[SWKDD_VARIANT_SPECTRUM];
    if (p->spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED)
        return swkdd_spectrum_vector(d->eigenvalues, p->k, p->bins, out, e);
    double *mixed = swkdd_alloc_array((size_t)p->k, sizeof *mixed);
    if (!mixed)
        return swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    int rc = swkdd_mixed_mass_eigenvalues(m, mass, d->eigenvalues, evecs, p->k, mixed, e);
    if (rc == 0)
        rc = swkdd_spectrum_vector(mixed, p->k, p->bins, out, e);
    free(d->mixed_modes);
    d->mixed_modes = mixed; /* kept for swkdd_descriptor_spectrum_modes */
    return rc;
}

/* Eigenpairs through the descriptor vectors, on a cleaned area-1 mesh whose glued pieces
 * are joined by `glue`'s bridges. */
static int spectral_descriptor(const swkdd_mesh *m, const swkdd_bridges *glue,
                               swkdd_descriptor *d, swkdd_error *e)
{
    const swkdd_params *p = &d->params;
    int n = (int)m->nv, k = p->k;
    if (m->nv < (size_t)k + 2)
        return swkdd_error_set(e, SWKDD_ERR_MESH,
                               "%zu usable vertices: k = %d eigenpairs need at least %d", m->nv,
                               k, k + 2);
    int rc = -1;
    swkdd_csc L = {0};
    double *mass = swkdd_alloc_array((size_t)n, sizeof *mass);
    double *evecs = swkdd_alloc_array((size_t)n * k, sizeof *evecs);
    double *w = swkdd_alloc_array((size_t)k, sizeof *w);
    int *samples = swkdd_alloc_array((size_t)p->samples, sizeof *samples);
    double *mu = swkdd_alloc_array((size_t)p->samples, sizeof *mu);
    double *psi = swkdd_alloc_array((size_t)p->samples * k, sizeof *psi);
    if (!mass || !evecs || !w || !samples || !mu || !psi) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory for %d vertices", n);
        goto done;
    }
    double t0 = swkdd_now_ms();
    if (swkdd_laplacian_build(m, p->laplacian, &L, mass, e) < 0 ||
        (glue->count > 0 && swkdd_laplacian_add_bridges(&L, glue, e) < 0))
        goto done;
    double t1 = swkdd_now_ms();
    if (swkdd_eigs(&L, mass, k, d->eigenvalues, evecs, NULL, e) < 0)
        goto done;
    double t2 = swkdd_now_ms();
    int first = swkdd_first_nonzero_mode(d->eigenvalues, k), kept = k - first;
    if (swkdd_wks_weights(d->eigenvalues + first, kept, p->energies, p->wks_variance, w, e) < 0)
        goto done;
    int ms = swkdd_sample_farthest(m->xyz, mass, n, p->samples, samples, mu, e);
    if (ms < 0)
        goto done;
    if (ms < p->bins) {
        swkdd_error_set(e, SWKDD_ERR_MESH, "%d sample points: bins = %d needs as many", ms,
                        p->bins);
        goto done;
    }
    for (int a = 0; a < ms; a++)
        for (int i = 0; i < kept; i++)
            psi[(size_t)a * kept + i] =
                sqrt(w[i]) * evecs[(size_t)(first + i) * n + samples[a]];
    if (swkdd_wkdd_vectors(psi, ms, kept, mu, p->bins, p->cdf_range, d->vec[SWKDD_VARIANT_SWKDD],
                           d->vec[SWKDD_VARIANT_CDF], d->vec[SWKDD_VARIANT_SVD], e) < 0 ||
        spectrum_of(m, mass, evecs, d, e) < 0)
        goto done;
    d->timings.laplacian_ms = t1 - t0;
    d->timings.eigs_ms = t2 - t1;
    d->timings.descriptor_ms = swkdd_now_ms() - t2;
    rc = 0;
done:
    swkdd_csc_free(&L);
    free(mass);
    free(evecs);
    free(w);
    free(samples);
    free(mu);
    free(psi);
    return rc;
}

int swkdd_spectral_mesh(swkdd_mesh *m, const swkdd_params *p, swkdd_mesh_stats *st,
                        swkdd_timings *t, swkdd_bridges *glue, swkdd_error *e)
{
    size_t first_cap_face = 0;
    if (prepare_mesh(m, p, st, t, glue, &first_cap_face, e) < 0)
        return -1;
    scale_to_unit_area(m);
    if (p->fairing == SWKDD_FAIRING_IMPLICIT) {
        double t0 = swkdd_now_ms();
        if (swkdd_mesh_fair(m, p->laplacian, p->k, first_cap_face, e) < 0)
            return -1;
        scale_to_unit_area(m);
        t->simplify_ms += swkdd_now_ms() - t0; /* the mesh's preparation */
    }
    return 0;
}

int swkdd_spectral_operator(const swkdd_mesh *mesh, const swkdd_params *p, swkdd_csc *L,
                            double **mass, swkdd_error *e)
{
    swkdd_mesh_stats st;
    swkdd_timings t;
    memset(&st, 0, sizeof st);
    memset(&t, 0, sizeof t);
    swkdd_bridges glue = {NULL, NULL, 0};
    swkdd_mesh *m = swkdd_mesh_copy(mesh);
    int rc = m ? swkdd_spectral_mesh(m, p, &st, &t, &glue, e)
               : swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    *mass = rc == 0 ? swkdd_alloc_array(m->nv, sizeof **mass) : NULL;
    if (rc == 0 && !*mass)
        rc = swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    if (rc == 0 && (swkdd_laplacian_build(m, p->laplacian, L, *mass, e) < 0 ||
                    (glue.count > 0 && swkdd_laplacian_add_bridges(L, &glue, e) < 0)))
        rc = -1;
    if (rc < 0) {
        free(*mass);
        *mass = NULL;
        swkdd_csc_free(L);
    }
    swkdd_bridges_free(&glue);
    swkdd_mesh_free(m);
    return rc;
}

swkdd_descriptor *swkdd_describe(const swkdd_mesh *mesh, const swkdd_params *params,
                                 swkdd_error *e)
{
    double start = swkdd_now_ms();
    swkdd_error_clear(e);
    if (!mesh) {
        swkdd_error_set(e, SWKDD_ERR_USAGE, "no mesh");
        return NULL;
    }
    swkdd_params defaults;
    if (!params) {
        swkdd_params_init(&defaults);
        params = &defaults;
    }
    if (swkdd_params_check(params, e) < 0)
        return NULL;
    swkdd_descriptor *d = swkdd_descriptor_alloc(params, params->k, params->bins);
    swkdd_mesh *m = swkdd_mesh_copy(mesh);
    swkdd_bridges glue = {NULL, NULL, 0};
    if (!d || !m) {
        swkdd_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        goto fail;
    }
    if (swkdd_spectral_mesh(m, params, &d->stats, &d->timings, &glue, e) < 0 ||
        spectral_descriptor(m, &glue, d, e) < 0)
        goto fail;
    swkdd_bridges_free(&glue);
    swkdd_mesh_free(m);
    d->timings.total_ms = swkdd_now_ms() - start;
    return d;
fail:
    swkdd_bridges_free(&glue);
    swkdd_mesh_free(m);
    swkdd_descriptor_free(d);
    return NULL;
}

swkdd_descriptor *swkdd_describe_bytes(const void *data, size_t size, swkdd_format hint,
                                       const swkdd_read_limits *limits,
                                       const swkdd_params *params, swkdd_error *e)
{
    double start = swkdd_now_ms();
    swkdd_mesh *m = swkdd_mesh_read(data, size, hint, limits, e);
    if (!m)
        return NULL;
    double parsed = swkdd_now_ms();
    swkdd_descriptor *d = swkdd_describe(m, params, e);
    if (d) {
        d->timings.parse_ms = parsed - start;
        d->timings.total_ms += parsed - start;
        d->source_format = swkdd_mesh_source_format(m);
    }
    swkdd_mesh_free(m);
    return d;
}
