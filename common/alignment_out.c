/*
 * alignment_out.c — an alignment as JSON and as a vertex-coloured PLY (see
 * alignment_out.h).
 */
#include "alignment_out.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_build.h"

static const unsigned char colour_stops[5][3] = {
    {0, 0, 255}, {0, 255, 255}, {0, 255, 0}, {255, 255, 0}, {255, 0, 0}};

static void deviation_colour(double d, double max, unsigned char out[3])
{
    double t = max > 0.0 ? d / max : 1.0;
    t = t < 0.0 || t != t ? 0.0 : t > 1.0 ? 1.0 : t;
    double f = t * 4.0;
    int i = f >= 4.0 ? 3 : (int)f;
    double u = f - i;
    for (int c = 0; c < 3; c++)
        out[c] = (unsigned char)lround(colour_stops[i][c] * (1 - u) + colour_stops[i + 1][c] * u);
}

static json_t *real_array(const double *x, int n)
{
    json_t *a = json_array();
    int bad = !a;
    for (int i = 0; i < n && !bad; i++)
        jb_append(a, json_real(x[i]), &bad);
    return jb_done(a, bad);
}

static json_t *transform_json(const swkdd_align_figures *f)
{
    json_t *matrix = json_array(), *rotation = json_array();
    int bad = !matrix || !rotation;
    for (int r = 0; r < 3 && !bad; r++) {
        double row[4] = {f->transform[3 * r], f->transform[3 * r + 1], f->transform[3 * r + 2],
                         f->transform[9 + r]};
        jb_append(matrix, real_array(row, 4), &bad);
        jb_append(rotation, real_array(f->rotation + 3 * r, 3), &bad);
    }
    json_t *o = json_object();
    jb_set(o, "matrix", matrix, &bad);
    jb_set(o, "rotation", rotation, &bad);
    jb_set(o, "scale", json_real(f->scale), &bad);
    jb_set(o, "translation", real_array(f->translation, 3), &bad);
    return jb_done(o, bad);
}

static json_t *four_figures(double rms, double trimmed, double median, double p90)
{
    json_t *o = json_object();
    int bad = !o;
    jb_set(o, "rms", json_real(rms), &bad);
    jb_set(o, "rms_trimmed", json_real(trimmed), &bad);
    jb_set(o, "median", json_real(median), &bad);
    jb_set(o, "p90", json_real(p90), &bad);
    return jb_done(o, bad);
}

static json_t *colour_scale_json(const swkdd_align_figures *f)
{
    json_t *o = json_object(), *colours = json_array();
    int bad = !o || !colours;
    for (int i = 0; i < 5 && !bad; i++) {
        char hex[8];
        snprintf(hex, sizeof hex, "#%02x%02x%02x", colour_stops[i][0], colour_stops[i][1],
                 colour_stops[i][2]);
        jb_append(colours, json_string(hex), &bad);
    }
    jb_set(o, "min", json_real(0.0), &bad);
    jb_set(o, "max", json_real(ALIGNMENT_COLOUR_MAX_RELATIVE * f->fixed_radius), &bad);
    jb_set(o, "max_relative", json_real(ALIGNMENT_COLOUR_MAX_RELATIVE), &bad);
    jb_set(o, "colours", colours, &bad);
    return jb_done(o, bad);
}

static json_t *deviations_json(const swkdd_alignment *a)
{
    size_t n = 0;
    const double *d = swkdd_alignment_deviations(a, &n);
    json_t *values = json_array(), *o = json_object();
    int bad = !values || !o;
    for (size_t i = 0; i < n && !bad; i++)
        jb_append(values, json_real(d[i]), &bad);
    jb_set(o, "mesh", json_string("moving"), &bad);
    jb_set(o, "count", json_integer((json_int_t)n), &bad);
    jb_set(o, "values", values, &bad);
    return jb_done(o, bad);
}

json_t *alignment_to_json(const swkdd_alignment *a, int with_deviations)
{
    const swkdd_align_figures *f = swkdd_alignment_figures(a);
    json_t *o = json_object();
    int bad = !o;
    jb_set(o, "transform", transform_json(f), &bad);
    jb_set(o, "fixed_radius", json_real(f->fixed_radius), &bad);
    jb_set(o, "tolerance", json_real(f->tolerance), &bad);
    jb_set(o, "distances", four_figures(f->rms, f->rms_trimmed, f->median, f->p90), &bad);
    jb_set(o, "relative", four_figures(f->rms_rel, f->rms_trimmed_rel, f->median_rel,
                                       f->p90_rel), &bad);
    jb_set(o, "overlap", json_real(f->overlap), &bad);
    jb_set(o, "trim_fraction", json_real(f->trim_fraction), &bad);
    jb_set(o, "vertices", json_integer((json_int_t)f->vertices), &bad);
    jb_set(o, "start", json_integer(f->start), &bad);
    jb_set(o, "iterations", json_integer(f->iterations), &bad);
    jb_set(o, "colour_scale", colour_scale_json(f), &bad);
    if (with_deviations)
        jb_set(o, "deviations", deviations_json(a), &bad);
    return jb_done(o, bad);
}

/* Little-endian bytes whatever the host's order. */
static void put_u64_le(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static void put_double_le(unsigned char *p, double x)
{
    uint64_t v;
    memcpy(&v, &x, sizeof v);
    put_u64_le(p, v);
}

static void put_u32_le(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

int alignment_ply(const swkdd_mesh *moving, const swkdd_alignment *a, char **out, size_t *size)
{
    const swkdd_align_figures *f = swkdd_alignment_figures(a);
    size_t nv = swkdd_mesh_vertex_count(moving), nf = swkdd_mesh_face_count(moving);
    const double *xyz = swkdd_mesh_vertices(moving), *dev = swkdd_alignment_deviations(a, NULL);
    const uint32_t *tri = swkdd_mesh_faces(moving);
    double max = ALIGNMENT_COLOUR_MAX_RELATIVE * f->fixed_radius;
    char header[1024];
    int hl = snprintf(header, sizeof header,
                      "ply\nformat binary_little_endian 1.0\n"
                      "comment swkdd align: the moving mesh in the fixed mesh's frame\n"
                      "comment colour = distance to the fixed surface: 0 blue, %.6g cyan, "
                      "%.6g green, %.6g yellow, %.6g and above red (fixed mesh units; "
                      "%.6g = %g %% of its RMS radius %.6g)\n"
                      "element vertex %zu\nproperty double x\nproperty double y\n"
                      "property double z\nproperty uchar red\nproperty uchar green\n"
                      "property uchar blue\nelement face %zu\n"
                      "property list uchar int vertex_indices\nend_header\n",
                      max / 4, max / 2, 3 * max / 4, max, max,
                      100 * ALIGNMENT_COLOUR_MAX_RELATIVE, f->fixed_radius, nv, nf);
    size_t total = (size_t)hl + nv * 27 + nf * 13;
    unsigned char *buf = malloc(total), *p;
    if (!buf || hl < 0 || (size_t)hl >= sizeof header) {
        free(buf);
        return -1;
    }
    memcpy(buf, header, (size_t)hl);
    p = buf + hl;
    for (size_t i = 0; i < nv; i++, p += 27) {
        for (int r = 0; r < 3; r++)
            put_double_le(p + 8 * r, f->transform[3 * r] * xyz[3 * i] +
                                         f->transform[3 * r + 1] * xyz[3 * i + 1] +
                                         f->transform[3 * r + 2] * xyz[3 * i + 2] +
                                         f->transform[9 + r]);
        deviation_colour(dev[i], max, p + 24);
    }
    for (size_t k = 0; k < nf; k++, p += 13) {
        p[0] = 3;
        for (int c = 0; c < 3; c++)
            put_u32_le(p + 1 + 4 * c, tri[3 * k + c]);
    }
    *out = (char *)buf;
    *size = total;
    return 0;
}
