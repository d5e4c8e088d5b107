/*
 * params.c — descriptor parameters: defaults, validation and the names of enums.
 *
 * The defaults are SPEC §4–7's. The laplacian, cdf_range, max_vertices, spectrum_mass,
 * holes and fairing defaults were chosen by `make bench-accuracy` and `make bench`; docs/benchmarks.md records the
 * figures behind them.
 */
#include "internal.h"

#include <math.h>
#include <string.h>
#include <strings.h>

/* Chosen from measurement, see docs/benchmarks.md. */
#define DEFAULT_MAX_VERTICES 20000

void swkdd_params_init(swkdd_params *p)
{
    p->k = 100;
    p->energies = 100;
    p->wks_variance = 6.0;
    p->samples = 1000;
    p->bins = 64;
    p->laplacian = SWKDD_LAPLACIAN_COTAN;
    p->cdf_range = SWKDD_CDF_RANGE_ZERO;
    p->components = SWKDD_COMPONENTS_GLUED;
    p->max_vertices = DEFAULT_MAX_VERTICES;
    p->spectrum_mass = SWKDD_SPECTRUM_MASS_MIXED;
    p->holes = SWKDD_HOLES_CAPPED;
    p->fairing = SWKDD_FAIRING_IMPLICIT;
}

int swkdd_params_check(const swkdd_params *p, swkdd_error *e)
{
    if (!p)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "no parameters");
    if (p->k < 3 || p->k > 2000)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "k = %d: must be in [3, 2000]", p->k);
    if (p->energies < 2 || p->energies > 100000)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "energies = %d: must be in [2, 100000]",
                               p->energies);
    if (!(p->wks_variance > 0.0) || !(p->wks_variance <= 1000.0))
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "wks_variance = %g: must be in (0, 1000]",
                               p->wks_variance);
    if (p->bins < 2 || p->bins > 4096)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "bins = %d: must be in [2, 4096]", p->bins);
    if (p->samples < p->bins || p->samples > 20000)
        return swkdd_error_set(e, SWKDD_ERR_USAGE,
                               "samples = %d: must be in [bins = %d, 20000]", p->samples,
                               p->bins);
    if (p->laplacian != SWKDD_LAPLACIAN_COTAN && p->laplacian != SWKDD_LAPLACIAN_INTRINSIC)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown laplacian %d", (int)p->laplacian);
    if (p->cdf_range != SWKDD_CDF_RANGE_ZERO && p->cdf_range != SWKDD_CDF_RANGE_MIN)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown cdf_range %d", (int)p->cdf_range);
    if ((unsigned)p->components > SWKDD_COMPONENTS_GLUED)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown components mode %d",
                               (int)p->components);
    if (p->spectrum_mass != SWKDD_SPECTRUM_MASS_MIXED &&
        p->spectrum_mass != SWKDD_SPECTRUM_MASS_LUMPED)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown spectrum_mass %d",
                               (int)p->spectrum_mass);
    if (p->holes != SWKDD_HOLES_OPEN && p->holes != SWKDD_HOLES_CAPPED)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown holes mode %d", (int)p->holes);
    if (p->fairing != SWKDD_FAIRING_NONE && p->fairing != SWKDD_FAIRING_IMPLICIT)
        return swkdd_error_set(e, SWKDD_ERR_USAGE, "unknown fairing %d", (int)p->fairing);
    if (p->max_vertices && p->max_vertices < (size_t)p->k + 2)
        return swkdd_error_set(e, SWKDD_ERR_USAGE,
                               "max_vertices = %zu: must be 0 (no budget) or at least k + 2",
                               p->max_vertices);
    return 0;
}

/* The enums' names, indexed by value: one lookup serves them all. */
static const char *const laplacian_names[] = {"cotan", "intrinsic"};
static const char *const cdf_range_names[] = {"zero", "min"};
static const char *const components_names[] = {"largest", "all", "glued"};
static const char *const spectrum_mass_names[] = {"mixed", "lumped"};
static const char *const holes_names[] = {"open", "capped"};
static const char *const fairing_names[] = {"none", "implicit"};
static const char *const variant_names[SWKDD_VARIANT_COUNT] = {"swkdd", "wkdd_cdf",
                                                               "wkdd_svd", "spectrum"};
#define COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))

static int index_of_name(const char *const names[], int count, const char *name)
{
    for (int i = 0; name && i < count; i++)
        if (!strcasecmp(name, names[i]))
            return i;
    return -1;
}

const char *swkdd_laplacian_name(swkdd_laplacian l)
{
    return l == SWKDD_LAPLACIAN_INTRINSIC ? "intrinsic" : "cotan";
}

int swkdd_laplacian_from_name(const char *name, swkdd_laplacian *out)
{
    int i = index_of_name(laplacian_names, COUNT(laplacian_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_laplacian)i;
    return 0;
}

const char *swkdd_components_name(swkdd_components c)
{
    return (unsigned)c < (unsigned)COUNT(components_names) ? components_names[c] : "unknown";
}

int swkdd_components_from_name(const char *name, swkdd_components *out)
{
    int i = index_of_name(components_names, COUNT(components_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_components)i;
    return 0;
}

const char *swkdd_spectrum_mass_name(swkdd_spectrum_mass m)
{
    return (unsigned)m < (unsigned)COUNT(spectrum_mass_names) ? spectrum_mass_names[m]
                                                               : "unknown";
}

int swkdd_spectrum_mass_from_name(const char *name, swkdd_spectrum_mass *out)
{
    int i = index_of_name(spectrum_mass_names, COUNT(spectrum_mass_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_spectrum_mass)i;
    return 0;
}

const char *swkdd_cdf_range_name(swkdd_cdf_range r)
{
    return r == SWKDD_CDF_RANGE_MIN ? "min" : "zero";
}

int swkdd_cdf_range_from_name(const char *name, swkdd_cdf_range *out)
{
    int i = index_of_name(cdf_range_names, COUNT(cdf_range_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_cdf_range)i;
    return 0;
}

const char *swkdd_variant_name(swkdd_variant v)
{
    return (unsigned)v < SWKDD_VARIANT_COUNT ? variant_names[v] : "unknown";
}

int swkdd_variant_is_comparable(swkdd_variant v)
{
    return v == SWKDD_VARIANT_SWKDD || v == SWKDD_VARIANT_SPECTRUM;
}

int swkdd_variant_from_name(const char *name, swkdd_variant *out)
{
    int i = index_of_name(variant_names, SWKDD_VARIANT_COUNT, name);
    if (i < 0)
        return -1;
    *out = (swkdd_variant)i;
    return 0;
}

const char *swkdd_holes_name(swkdd_holes h)
{
    return (unsigned)h < (unsigned)COUNT(holes_names) ? holes_names[h] : "unknown";
}

int swkdd_holes_from_name(const char *name, swkdd_holes *out)
{
    int i = index_of_name(holes_names, COUNT(holes_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_holes)i;
    return 0;
}

const char *swkdd_fairing_name(swkdd_fairing f)
{
    return (unsigned)f < (unsigned)COUNT(fairing_names) ? fairing_names[f] : "unknown";
}

int swkdd_fairing_from_name(const char *name, swkdd_fairing *out)
{
    int i = index_of_name(fairing_names, COUNT(fairing_names), name);
    if (i < 0)
        return -1;
    *out = (swkdd_fairing)i;
    return 0;
}
