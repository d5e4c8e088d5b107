/*
 * stored_form.c — the stored form of parameters and vectors (see record.h).
 *
 * Small pieces with one rule each: parameters are stored as the "params" object of the
 * descriptor JSON, vectors as little-endian IEEE doubles whatever the host.
 */
#include "record.h"

#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "sha256.h"
#include "json_build.h"

int params_from_json_obj(const json_t *o, swkdd_params *p, int *version, swkdd_error *e)
{
    json_int_t k, energies, samples, bins, max_vertices, v;
    double variance;
    const char *lap, *comp, *range = NULL, *mass = NULL, *holes = NULL, *fairing = NULL;
    json_error_t je;
    swkdd_params_init(p);
    if (json_unpack_ex((json_t *)o, &je, 0,
                       "{s:I, s:I, s:I, s:F, s:I, s:I, s:s, s?s, s:s, s:I, s?s, s?s, s?s}",
                       "version", &v,
                       "k", &k, "energies", &energies, "wks_variance", &variance, "samples",
                       &samples, "bins", &bins, "laplacian", &lap, "cdf_range", &range,
                       "components", &comp, "max_vertices", &max_vertices, "spectrum_mass",
                       &mass, "holes", &holes, "fairing", &fairing) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: %s", je.text);
    p->k = (int)k;
    p->energies = (int)energies;
    p->wks_variance = variance;
    p->samples = (int)samples;
    p->bins = (int)bins;
    if (swkdd_components_from_name(comp, &p->components) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: components \"%s\"", comp);
    p->max_vertices = (size_t)max_vertices;
    *version = (int)v;
    if (swkdd_laplacian_from_name(lap, &p->laplacian) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: laplacian \"%s\"", lap);
    /* Databases created before cdf_range existed hold SPEC's reading. */
    p->cdf_range = SWKDD_CDF_RANGE_MIN;
    if (range && swkdd_cdf_range_from_name(range, &p->cdf_range) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: cdf_range \"%s\"", range);
    /* Databases created before the mixed mass existed hold lumped spectra. */
    p->spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    if (mass && swkdd_spectrum_mass_from_name(mass, &p->spectrum_mass) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: spectrum_mass \"%s\"",
                             mass);
    /* Databases created before capped holes existed describe with open borders. */
    p->holes = SWKDD_HOLES_OPEN;
    if (holes && swkdd_holes_from_name(holes, &p->holes) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: holes \"%s\"", holes);
    /* Databases created before fairing existed describe the vertices as they are. */
    p->fairing = SWKDD_FAIRING_NONE;
    if (fairing && swkdd_fairing_from_name(fairing, &p->fairing) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "stored parameters: fairing \"%s\"",
                             fairing);
    return swkdd_params_check(p, e);
}

char *params_text(const swkdd_params *p, int version)
{
    json_t *j = params_to_json(p, version);
    char *text = j ? jb_dumps(j, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
    json_decref(j);
    return text;
}

void doubles_to_le(const double *x, size_t n, unsigned char *out)
{
    for (size_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, &x[i], 8);
        for (int b = 0; b < 8; b++)
            out[8 * i + (size_t)b] = (unsigned char)(u >> (8 * b));
    }
}

void doubles_from_le(const unsigned char *in, size_t n, double *x)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    memcpy(x, in, n * 8);
#else
    for (size_t i = 0; i < n; i++) {
        uint64_t u = 0;
        for (int b = 0; b < 8; b++)
            u |= (uint64_t)in[8 * i + (size_t)b] << (8 * b);
        memcpy(&x[i], &u, 8);
    }
#endif
}

unsigned char *descriptor_blobs(const swkdd_descriptor *d, int *bins, int *k)
{
    *bins = swkdd_descriptor_bins(d);
    const double *ev = swkdd_descriptor_eigenvalues(d, k);
    size_t vectors = SWKDD_VARIANT_COUNT * (size_t)*bins;
    unsigned char *buf = malloc(8 * (vectors + (size_t)*k));
    if (!buf)
        return NULL;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        doubles_to_le(swkdd_descriptor_vector(d, (swkdd_variant)v), (size_t)*bins,
                      buf + 8 * (size_t)*bins * (size_t)v);
    doubles_to_le(ev, (size_t)*k, buf + 8 * vectors);
    return buf;
}

void descriptor_sha256(const swkdd_descriptor *d, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    int bins = swkdd_descriptor_bins(d);
    unsigned char buf[8 * 64], digest[32];
    sha256_state c;
    sha256_begin(&c);
    /* The three stored vectors (SPEC §7), as format 1 hashed them: the spectrum is a
     * function of the eigenvalues, and records enrolled before it keep their hash. */
    for (int v = 0; v < SWKDD_VARIANT_SPECTRUM; v++) {
        const double *x = swkdd_descriptor_vector(d, (swkdd_variant)v);
        for (int j = 0; j < bins; j += 64) {
            size_t n = (size_t)(bins - j < 64 ? bins - j : 64);
            doubles_to_le(x + j, n, buf);
            sha256_add(&c, buf, 8 * n);
        }
    }
    sha256_end(&c, digest);
    for (int i = 0; i < 32; i++) {
        hex[2 * i] = digits[digest[i] >> 4];
        hex[2 * i + 1] = digits[digest[i] & 15];
    }
    hex[64] = 0;
}
