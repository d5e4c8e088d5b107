/*
 * descriptor_json.c — the JSON form of a descriptor (see descriptor_json.h).
 *
 * Writing is straightforward; reading is strict, because the daemon enrols descriptors
 * computed elsewhere without recomputing them: wrong lengths, non-numbers, a different
 * format version, or vectors that cannot come from the method (a CDF that decreases,
 * singular values outside [0, 1], an SWKDD that is not z-scored) are all rejected.
 */
#include "descriptor_json.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "json_build.h"

static json_t *array_of(const double *x, int n)
{
    json_t *a = json_array();
    int bad = 0;
    for (int i = 0; a && i < n; i++)
        jb_append(a, json_real(x[i]), &bad);
    return jb_done(a, bad);
}

json_t *mesh_stats_to_json(const swkdd_mesh_stats *s)
{
    return json_pack("{s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:f, s:I, s:f,"
                     " s:f, s:{s:[f,f,f], s:[f,f,f]}, s:b, s:I}",
                     "vertices_read", (json_int_t)s->vertices_read,
                     "vertices_in", (json_int_t)s->vertices_in,
                     "vertices", (json_int_t)s->vertices,
                     "faces_in", (json_int_t)s->faces_in,
                     "faces", (json_int_t)s->faces,
                     "faces_degenerate", (json_int_t)s->faces_degenerate,
                     "faces_duplicate", (json_int_t)s->faces_duplicate,
                     "vertices_unreferenced", (json_int_t)s->vertices_unreferenced,
                     "components", (json_int_t)s->components,
                     "components_kept", (json_int_t)s->components_kept,
                     "boundary_loops", (json_int_t)s->boundary_loops,
                     "boundary_length", s->boundary_length,
                     "nonmanifold_edges", (json_int_t)s->nonmanifold_edges,
                     "kept_area_fraction", s->kept_area_fraction,
                     "area", s->area,
                     "bbox", "min", s->bbox_min[0], s->bbox_min[1], s->bbox_min[2],
                     "max", s->bbox_max[0], s->bbox_max[1], s->bbox_max[2],
                     "simplified", s->simplified,
                     "vertices_before_simplify", (json_int_t)s->vertices_before_simplify);
}

json_t *warnings_to_json(const swkdd_mesh_stats *stats, const swkdd_params *params)
{
    json_t *a = json_array();
    int bad = 0;
    unsigned w = swkdd_warnings(stats, params);
    for (unsigned bit = 1; a && bit && bit <= w; bit <<= 1) {
        if (!(w & bit))
            continue;
        char text[SWKDD_WARNING_TEXT_LENGTH];
        swkdd_warning_message((swkdd_warning)bit, stats, params, text, sizeof text);
        jb_append(a, json_pack("{s:s, s:s}", "code", swkdd_warning_name((swkdd_warning)bit),
                               "message", text), &bad);
    }
    return jb_done(a, bad);
}

json_t *descriptor_warnings_json(const swkdd_descriptor *d)
{
    return warnings_to_json(swkdd_descriptor_stats(d), swkdd_descriptor_params(d));
}

json_t *warnings_of_counts(size_t vertices, int samples)
{
    swkdd_mesh_stats stats;
    memset(&stats, 0, sizeof stats);
    stats.vertices = vertices;
    swkdd_params p;
    swkdd_params_init(&p);
    p.samples = samples;
    return warnings_to_json(&stats, &p);
}

int warnings_append(json_t *list, const char *file, const swkdd_descriptor *d)
{
    json_t *mine = descriptor_warnings_json(d);
    int bad = !mine;
    size_t i;
    json_t *w;
    json_array_foreach(mine, i, w) {
        if (file)
            jb_set(w, "file", json_string(file), &bad);
        jb_append(list, json_incref(w), &bad);
    }
    json_decref(mine);
    return bad ? -1 : 0;
}

json_t *params_to_json(const swkdd_params *p, int version)
{
    return json_pack("{s:i, s:i, s:i, s:f, s:i, s:i, s:s, s:s, s:s, s:I, s:s, s:s, s:s}",
                     "version",
                     version, "k", p->k, "energies", p->energies, "wks_variance",
                     p->wks_variance, "samples", p->samples, "bins", p->bins,
                     "laplacian", swkdd_laplacian_name(p->laplacian),
                     "cdf_range", swkdd_cdf_range_name(p->cdf_range),
                     "components", swkdd_components_name(p->components),
                     "max_vertices", (json_int_t)p->max_vertices,
                     "spectrum_mass", swkdd_spectrum_mass_name(p->spectrum_mass),
                     "holes", swkdd_holes_name(p->holes),
                     "fairing", swkdd_fairing_name(p->fairing));
}

json_t *timings_json(const swkdd_timings *t)
{
    return json_pack("{s:f, s:f, s:f, s:f, s:f, s:f, s:f}", "parse", t->parse_ms, "clean",
                     t->clean_ms, "simplify", t->simplify_ms, "laplacian", t->laplacian_ms,
                     "eigs", t->eigs_ms, "descriptor", t->descriptor_ms, "total", t->total_ms);
}

json_t *descriptor_to_json(const swkdd_descriptor *d, const char *file, const char *format,
                           double read_ms)
{
    const swkdd_timings *t = swkdd_descriptor_timings(d);
    int k = 0, bins = swkdd_descriptor_bins(d);
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    json_t *o = json_object();
    int bad = 0;
    if (file)
        jb_set(o, "file", json_string(file), &bad);
    if (format)
        jb_set(o, "format", json_string(format), &bad);
    jb_set(o, "mesh", mesh_stats_to_json(swkdd_descriptor_stats(d)), &bad);
    jb_set(o, "params", params_to_json(swkdd_descriptor_params(d), swkdd_descriptor_version(d)),
           &bad);
    jb_set(o, "warnings", descriptor_warnings_json(d), &bad);
    jb_set(o, "eigenvalues", array_of(ev, k), &bad);
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        jb_set(o, swkdd_variant_name((swkdd_variant)v),
               array_of(swkdd_descriptor_vector(d, (swkdd_variant)v), bins), &bad);
    double read = read_ms + t->parse_ms + t->clean_ms + t->simplify_ms;
    jb_set(o, "timings_ms",
           json_pack("{s:f, s:f, s:f, s:f, s:f}", "read", read, "laplacian", t->laplacian_ms,
                     "eigs", t->eigs_ms, "descriptor", t->descriptor_ms,
                     "total", t->total_ms + read_ms),
           &bad);
    return jb_done(o, bad);
}

/* ---- reading ---------------------------------------------------------------------- */

static int get_int(const json_t *o, const char *key, int lo, int hi, int *out, swkdd_error *e)
{
    const json_t *v = json_object_get(o, key);
    if (!json_is_integer(v))
        return app_error_set(e, SWKDD_ERR_PARSE, "params.%s: missing or not an integer", key);
    json_int_t x = json_integer_value(v);
    if (x < lo || x > hi)
        return app_error_set(e, SWKDD_ERR_PARSE, "params.%s = %lld: out of range [%d, %d]",
                             key, (long long)x, lo, hi);
    *out = (int)x;
    return 0;
}

static int parse_params(const json_t *o, swkdd_params *p, int *version, swkdd_error *e)
{
    if (!json_is_object(o))
        return app_error_set(e, SWKDD_ERR_PARSE, "params: missing or not an object");
    swkdd_params_init(p);
    if (get_int(o, "version", 0, 1000000, version, e) < 0 || get_int(o, "k", 3, 2000, &p->k, e) < 0 ||
        get_int(o, "energies", 2, 100000, &p->energies, e) < 0 ||
        get_int(o, "samples", 2, 20000, &p->samples, e) < 0 ||
        get_int(o, "bins", 2, 4096, &p->bins, e) < 0)
        return -1;
    const json_t *v = json_object_get(o, "wks_variance");
    if (!json_is_number(v))
        return app_error_set(e, SWKDD_ERR_PARSE, "params.wks_variance: missing or not a number");
    p->wks_variance = json_number_value(v);
    const char *lap = json_string_value(json_object_get(o, "laplacian"));
    if (!lap || swkdd_laplacian_from_name(lap, &p->laplacian) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE,
                             "params.laplacian: missing or not \"cotan\"/\"intrinsic\"");
    /* Absent in files written before the option existed, which all used SPEC's reading. */
    const json_t *range = json_object_get(o, "cdf_range");
    p->cdf_range = SWKDD_CDF_RANGE_MIN;
    if (range && swkdd_cdf_range_from_name(json_string_value(range), &p->cdf_range) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE, "params.cdf_range: not \"zero\"/\"min\"");
    const char *comp = json_string_value(json_object_get(o, "components"));
    if (comp && swkdd_components_from_name(comp, &p->components) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE,
                             "params.components: not \"largest\"/\"all\"/\"glued\"");
    const json_t *mv = json_object_get(o, "max_vertices");
    if (json_is_integer(mv) && json_integer_value(mv) >= 0)
        p->max_vertices = (size_t)json_integer_value(mv);
    /* Absent in files written before the mixed mass existed: their spectra are lumped. */
    const json_t *mass = json_object_get(o, "spectrum_mass");
    p->spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    if (mass && swkdd_spectrum_mass_from_name(json_string_value(mass), &p->spectrum_mass) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE,
                             "params.spectrum_mass: not \"mixed\"/\"lumped\"");
    /* Absent in files written before capped holes existed: their borders were open. */
    const json_t *holes = json_object_get(o, "holes");
    p->holes = SWKDD_HOLES_OPEN;
    if (holes && swkdd_holes_from_name(json_string_value(holes), &p->holes) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE, "params.holes: not \"capped\"/\"open\"");
    /* Absent in files written before fairing existed: their vertices were not faired. */
    const json_t *fairing = json_object_get(o, "fairing");
    p->fairing = SWKDD_FAIRING_NONE;
    if (fairing && swkdd_fairing_from_name(json_string_value(fairing), &p->fairing) < 0)
        return app_error_set(e, SWKDD_ERR_PARSE, "params.fairing: not \"implicit\"/\"none\"");
    return 0;
}

/* Copies a JSON array of exactly n numbers. */
static int get_vector(const json_t *o, const char *key, int n, double *out, swkdd_error *e)
{
    const json_t *a = json_object_get(o, key);
    if (!json_is_array(a))
        return app_error_set(e, SWKDD_ERR_PARSE, "%s: missing or not an array", key);
    if (json_array_size(a) != (size_t)n)
        return app_error_set(e, SWKDD_ERR_PARSE, "%s: %zu entries, parameters say %d", key,
                             json_array_size(a), n);
    for (int i = 0; i < n; i++) {
        const json_t *x = json_array_get(a, (size_t)i);
        if (!json_is_number(x))
            return app_error_set(e, SWKDD_ERR_PARSE, "%s[%d]: not a number", key, i);
        out[i] = json_number_value(x);
        if (!isfinite(out[i]))
            return app_error_set(e, SWKDD_ERR_PARSE, "%s[%d]: not finite", key, i);
    }
    return 0;
}

/* Properties every genuine descriptor has (SPEC §7), with slack for 17-digit round trips. */
static int check_plausible(const double *sw, const double *cdf, const double *svd, int n,
                           swkdd_error *e)
{
    const double tol = 1e-9;
    double mean = 0.0, var = 0.0;
    for (int j = 0; j < n; j++) {
        if (cdf[j] < -tol || cdf[j] > 1.0 + tol || (j && cdf[j] < cdf[j - 1] - tol))
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "wkdd_cdf[%d] = %g: not a non-decreasing CDF in [0, 1]", j,
                                 cdf[j]);
        if (svd[j] < 1.0 - tol || svd[j] > exp(1.0) + tol || (j && svd[j] > svd[j - 1] + tol))
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "wkdd_svd[%d] = %g: not a non-increasing exp(singular value)"
                                 " in [1, e]", j, svd[j]);
        mean += sw[j];
    }
    mean /= n;
    for (int j = 0; j < n; j++)
        var += (sw[j] - mean) * (sw[j] - mean);
    var /= n;
    if (fabs(mean) > 1e-6 || (var > 0.0 && fabs(var - 1.0) > 1e-6))
        return app_error_set(e, SWKDD_ERR_PARSE,
                             "swkdd: mean %g, variance %g; a descriptor is z-scored", mean, var);
    return 0;
}

static size_t stat_size(const json_t *mesh, const char *key)
{
    const json_t *v = json_object_get(mesh, key);
    return json_is_integer(v) && json_integer_value(v) > 0 ? (size_t)json_integer_value(v) : 0;
}

/* The keys mesh_stats_to_json writes: any other is a typo or a forgery, refused like an
 * unknown top-level field instead of dropped. */
static int check_stats_keys(const json_t *mesh, swkdd_error *e)
{
    static const char *const keys[] = {
        "vertices_read", "vertices_in", "vertices", "faces_in", "faces", "faces_degenerate",
        "faces_duplicate", "vertices_unreferenced", "components", "components_kept",
        "boundary_loops", "boundary_length", "nonmanifold_edges", "kept_area_fraction", "area",
        "bbox",
        "simplified", "vertices_before_simplify", NULL};
    const char *key;
    const json_t *v;
    if (mesh && !json_is_object(mesh))
        return app_error_set(e, SWKDD_ERR_PARSE, "mesh: not an object");
    json_object_foreach((json_t *)mesh, key, v) {
        int known = 0;
        for (int i = 0; keys[i] && !known; i++)
            known = !strcmp(keys[i], key);
        if (!known)
            return app_error_set(e, SWKDD_ERR_PARSE, "mesh: unknown field \"%.60s\"", key);
    }
    return 0;
}

/* Laplacian eigenvalues are >= 0 and come in ascending order (tolerance for the round
 * trip and for the numerically zero first one). */
static int check_eigenvalues(const double *ev, int k, swkdd_error *e)
{
    double tol = 1e-9 * (k ? fmax(1.0, fabs(ev[k - 1])) : 1.0);
    for (int i = 0; i < k; i++) {
        if (ev[i] < -tol)
            return app_error_set(e, SWKDD_ERR_PARSE, "eigenvalues[%d] = %g: negative", i, ev[i]);
        if (i && ev[i] < ev[i - 1] - tol)
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "eigenvalues[%d] = %g: below eigenvalues[%d] = %g (they ascend)",
                                 i, ev[i], i - 1, ev[i - 1]);
    }
    return 0;
}

static void parse_stats(const json_t *mesh, swkdd_mesh_stats *s)
{
    memset(s, 0, sizeof *s);
    if (!json_is_object(mesh))
        return;
    s->vertices_read = stat_size(mesh, "vertices_read");
    s->vertices_in = stat_size(mesh, "vertices_in");
    s->vertices = stat_size(mesh, "vertices");
    s->faces_in = stat_size(mesh, "faces_in");
    s->faces = stat_size(mesh, "faces");
    s->faces_degenerate = stat_size(mesh, "faces_degenerate");
    s->faces_duplicate = stat_size(mesh, "faces_duplicate");
    s->vertices_unreferenced = stat_size(mesh, "vertices_unreferenced");
    s->components = stat_size(mesh, "components");
    s->components_kept = stat_size(mesh, "components_kept");
    s->boundary_loops = stat_size(mesh, "boundary_loops");
    s->nonmanifold_edges = stat_size(mesh, "nonmanifold_edges");
    s->vertices_before_simplify = stat_size(mesh, "vertices_before_simplify");
    s->kept_area_fraction = json_number_value(json_object_get(mesh, "kept_area_fraction"));
    s->area = json_number_value(json_object_get(mesh, "area"));
    /* Absent in stats written before the open_border warning: 0, "not known", raises none. */
    s->boundary_length = json_number_value(json_object_get(mesh, "boundary_length"));
    s->simplified = json_is_true(json_object_get(mesh, "simplified"));
    const json_t *bbox = json_object_get(mesh, "bbox");
    for (int d = 0; d < 3; d++) {
        s->bbox_min[d] = json_number_value(json_array_get(json_object_get(bbox, "min"), d));
        s->bbox_max[d] = json_number_value(json_array_get(json_object_get(bbox, "max"), d));
    }
}

/* The stats and parameters that a stored record's warnings are derived from. */
static void stats_and_params(const json_t *mesh_stats, int samples, swkdd_mesh_stats *stats,
                             swkdd_params *p)
{
    parse_stats(mesh_stats, stats);
    swkdd_params_init(p);
    p->samples = samples;
}

json_t *warnings_of_stats(const json_t *mesh_stats, int samples)
{
    swkdd_mesh_stats stats;
    swkdd_params p;
    stats_and_params(mesh_stats, samples, &stats, &p);
    return warnings_to_json(&stats, &p);
}

unsigned warning_bits_of_stats(const json_t *mesh_stats, int samples)
{
    swkdd_mesh_stats stats;
    swkdd_params p;
    stats_and_params(mesh_stats, samples, &stats, &p);
    return swkdd_warnings(&stats, &p);
}

swkdd_descriptor *descriptor_from_json(const json_t *obj, swkdd_error *e)
{
    if (!json_is_object(obj)) {
        app_error_set(e, SWKDD_ERR_PARSE, "a descriptor is a JSON object");
        return NULL;
    }
    swkdd_params p;
    int version = 0;
    if (parse_params(json_object_get(obj, "params"), &p, &version, e) < 0)
        return NULL;
    /* Formats 3 and 4 only changed defaults (swkdd.h): a format-2 or -3 descriptor is read
     * with the parameters it states, absent ones as its format's defaults (parse_params).
     * Format 5 only stopped gluing loose pieces: an older descriptor of a mesh of which one
     * piece was kept is what format 5 computes; of several, it may not be. Format 6 only
     * changed the caps: an older descriptor of a mesh without open borders, or with its
     * holes left open, is what format 6 computes. Format 7 reads the spectrum otherwise:
     * a lumped one is computed again from the eigenvalues (below), a mixed one cannot be
     * (it needs the eigenvectors). */
    int older = version >= 2 && version < SWKDD_FORMAT_VERSION;
    if (older && p.spectrum_mass == SWKDD_SPECTRUM_MASS_MIXED) {
        app_error_set(e, SWKDD_ERR_MISMATCH,
                      "descriptor format version %d with spectrum_mass = mixed; format %d "
                      "reads the spectrum one mode per entry, which needs the mesh's "
                      "eigenvectors, so describe the mesh again",
                      version, SWKDD_FORMAT_VERSION);
        return NULL;
    }
    if (older) {
        swkdd_mesh_stats kept;
        parse_stats(json_object_get(obj, "mesh"), &kept);
        if (version <= 4 && p.components == SWKDD_COMPONENTS_GLUED && kept.components_kept > 1) {
            app_error_set(e, SWKDD_ERR_MISMATCH,
                          "descriptor format version %d of a mesh glued from %zu pieces; "
                          "format %d no longer glues loose pieces, so describe the mesh "
                          "again", version, kept.components_kept, SWKDD_FORMAT_VERSION);
            return NULL;
        }
        const json_t *loops = json_object_get(json_object_get(obj, "mesh"), "boundary_loops");
        if (p.holes == SWKDD_HOLES_CAPPED &&
            !(json_is_integer(loops) && json_integer_value(loops) == 0)) {
            if (json_is_integer(loops))
                app_error_set(e, SWKDD_ERR_MISMATCH,
                              "descriptor format version %d of a mesh with %zu open borders; "
                              "format %d caps them otherwise, so describe the mesh again",
                              version, kept.boundary_loops, SWKDD_FORMAT_VERSION);
            else
                app_error_set(e, SWKDD_ERR_MISMATCH,
                              "descriptor format version %d that does not say whether its "
                              "mesh had open borders (mesh.boundary_loops); format %d caps "
                              "them otherwise, so describe the mesh again",
                              version, SWKDD_FORMAT_VERSION);
            return NULL;
        }
        version = SWKDD_FORMAT_VERSION;
    }
    if (version != SWKDD_FORMAT_VERSION) {
        app_error_set(e, SWKDD_ERR_MISMATCH,
                      "descriptor format version %d; this build reads version %d", version,
                      SWKDD_FORMAT_VERSION);
        return NULL;
    }
    swkdd_descriptor *d = NULL;
    double *buf = malloc(((size_t)p.k + 4 * (size_t)p.bins) * sizeof *buf);
    if (!buf) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    double *ev = buf, *sw = buf + p.k, *cdf = sw + p.bins, *svd = cdf + p.bins;
    /* The spectrum: a part with the mixed mass; with the lumped one it is recomputed from
     * the eigenvalues and a given one must agree (swkdd_descriptor_from_parts), unless it
     * is an older format's, which is read otherwise and so left out. */
    double *spectrum = json_object_get(obj, "spectrum") && !older ? svd + p.bins : NULL;
    if (get_vector(obj, "eigenvalues", p.k, ev, e) == 0 && check_eigenvalues(ev, p.k, e) == 0 &&
        check_stats_keys(json_object_get(obj, "mesh"), e) == 0 &&
        get_vector(obj, "swkdd", p.bins, sw, e) == 0 &&
        get_vector(obj, "wkdd_cdf", p.bins, cdf, e) == 0 &&
        get_vector(obj, "wkdd_svd", p.bins, svd, e) == 0 &&
        (!spectrum || get_vector(obj, "spectrum", p.bins, spectrum, e) == 0) &&
        check_plausible(sw, cdf, svd, p.bins, e) == 0) {
        swkdd_mesh_stats stats;
        parse_stats(json_object_get(obj, "mesh"), &stats);
        d = swkdd_descriptor_from_parts(&p, version, ev, p.k, sw, cdf, svd, spectrum, p.bins,
                                        &stats, e);
    }
    free(buf);
    return d;
}
