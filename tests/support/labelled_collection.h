/*
 * labelled_collection.h — a synthetic labelled collection for the sex estimator's tests
 * and bench_roc: individuals made from the repo's human skulls (data/skulls) by smooth
 * random deformations, in two classes that differ by a known regional shape difference.
 *
 * Each base skull is cleaned (largest component) and simplified to LC_VERTICES vertices
 * with swkdd_mesh_simplify_to_vertices so that describing a few hundred individuals is
 * quick. An individual is its base skull with
 *   - an anisotropic scaling along the base's principal axes (each factor 1 +- 5 %),
 *   - LC_BUMPS random smooth radial bumps (Gaussian, width 0.3 RMS radius, amplitude up
 *     to +-3 % of the RMS radius) at random surface points: the individual variation;
 *   - for class 1 ("male") three more bumps outward at fixed places of the principal
 *     frame, standing for the brow ridge (the front-top end of the first axis) and the
 *     two mastoid processes (back, below, either side), of amplitude `strength` times the
 *     RMS radius: the class difference. Class 0 ("female") has none.
 * The two strengths used: LC_STRONG and LC_WEAK. Everything is seeded (xorshift, as in
 * perturb.h): the same seed gives the same meshes bit for bit. Header-only so that tests
 * and bench share one copy.
 */
#ifndef SWKDD_LABELLED_COLLECTION_H
#define SWKDD_LABELLED_COLLECTION_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "perturb.h"
#include "swkdd.h"

#define LC_VERTICES 1500
#define LC_BUMPS 4
#define LC_STRONG 0.15
#define LC_WEAK 0.06
#define LC_PER_CLASS 40 /* the tests' individuals of each class */
#define LC_MAX_BASES 8

/* The human skulls of data/skulls that are one closed surface (ATTRIBUTION.md). */
static const char *const lc_base_files[] = {"odedstein_skull_low.obj", "openforge_skull_c.stl",
                                            "openforge_skull_d.stl", "openforge_skull_f.stl"};
#define LC_BASE_COUNT ((int)(sizeof lc_base_files / sizeof lc_base_files[0]))

typedef struct {
    swkdd_mesh *mesh;
    double mean[3], axes[3][3], half[3]; /* principal frame and half extents along it */
    double rms;                          /* RMS distance of the vertices from the mean */
} lc_base;

typedef struct {
    int n;
    int *label;               /* 0 or 1 */
    int *base;                /* which base skull */
    swkdd_descriptor **desc;  /* n descriptors */
} lc_collection;

static inline char *lc_slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *data = len > 0 ? malloc((size_t)len) : NULL;
    if (data && fread(data, 1, (size_t)len, f) != (size_t)len) {
        free(data);
        data = NULL;
    }
    fclose(f);
    *size = (size_t)len;
    return data;
}

static inline void lc_frame(lc_base *b)
{
    size_t nf = swkdd_mesh_face_count(b->mesh), nv = swkdd_mesh_vertex_count(b->mesh);
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent);
    double total = perturb_face_geometry(b->mesh, area, cent);
    perturb_principal_frame(area, cent, nf, total, b->axes, b->mean);
    free(area);
    free(cent);
    const double *x = swkdd_mesh_vertices(b->mesh);
    double ss = 0;
    for (int k = 0; k < 3; k++)
        b->half[k] = 0;
    for (size_t i = 0; i < nv; i++) {
        double d[3] = {x[3 * i] - b->mean[0], x[3 * i + 1] - b->mean[1], x[3 * i + 2] - b->mean[2]};
        ss += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        for (int k = 0; k < 3; k++) {
            double c = fabs(d[0] * b->axes[k][0] + d[1] * b->axes[k][1] + d[2] * b->axes[k][2]);
            b->half[k] = c > b->half[k] ? c : b->half[k];
        }
    }
    b->rms = sqrt(ss / (double)nv);
}

/* Loads the base skulls from dir; returns how many (0 on failure, with a message). */
static inline int lc_bases_load(const char *dir, lc_base *bases)
{
    int count = 0;
    for (int i = 0; i < LC_BASE_COUNT; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, lc_base_files[i]);
        size_t size = 0;
        char *data = lc_slurp(path, &size);
        swkdd_error err = {0};
        swkdd_mesh *m = data ? swkdd_mesh_read(data, size, SWKDD_FORMAT_UNKNOWN, NULL, &err) : NULL;
        free(data);
        if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, NULL, &err) ||
            swkdd_mesh_simplify_to_vertices(m, LC_VERTICES, &err)) {
            fprintf(stderr, "labelled collection: %s: %s\n", path, m ? err.text : "cannot read");
            swkdd_mesh_free(m);
            for (int j = 0; j < count; j++)
                swkdd_mesh_free(bases[j].mesh);
            return 0;
        }
        bases[count].mesh = m;
        lc_frame(&bases[count]);
        count++;
    }
    return count;
}

/* The descriptor parameters of the collection: fewer eigenpairs and sample points than
 * the defaults, so that a few hundred individuals are described in well under a minute. */
static inline void lc_params(swkdd_params *p)
{
    swkdd_params_init(p);
    p->k = 50;
    p->samples = 300;
}

static inline void lc_bases_free(lc_base *bases, int count)
{
    for (int i = 0; i < count; i++)
        swkdd_mesh_free(bases[i].mesh);
}

/* Adds a radial Gaussian bump centred at c (width w, amplitude a) to x[nv]. */
static inline void lc_bump(double *x, size_t nv, const double mean[3], const double c[3], double w,
                           double a)
{
    for (size_t i = 0; i < nv; i++) {
        double *p = x + 3 * i, r[3], d2 = 0, len = 0;
        for (int k = 0; k < 3; k++) {
            d2 += (p[k] - c[k]) * (p[k] - c[k]);
            r[k] = p[k] - mean[k];
            len += r[k] * r[k];
        }
        len = sqrt(len);
        if (len <= 0)
            continue;
        double g = a * exp(-d2 / (2 * w * w));
        for (int k = 0; k < 3; k++)
            p[k] += g * r[k] / len;
    }
}

/* The point of the principal frame at (u0, u1, u2) half extents. */
static inline void lc_frame_point(const lc_base *b, double u0, double u1, double u2, double out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = b->mean[k] + u0 * b->half[0] * b->axes[0][k] + u1 * b->half[1] * b->axes[1][k] +
                 u2 * b->half[2] * b->axes[2][k];
}

/* The individual of class `label` (0/1) made from base b with the given seed. */
static inline swkdd_mesh *lc_individual(const lc_base *b, int label, double strength,
                                        uint64_t seed)
{
    size_t nv = swkdd_mesh_vertex_count(b->mesh);
    double *x = malloc(3 * nv * sizeof *x);
    memcpy(x, swkdd_mesh_vertices(b->mesh), 3 * nv * sizeof *x);
    perturb_rng rng = {seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL};
    double factor[3];
    for (int k = 0; k < 3; k++)
        factor[k] = 1.0 + 0.05 * (2 * perturb_uniform(&rng) - 1);
    for (size_t i = 0; i < nv; i++) {
        double d[3], c[3];
        for (int k = 0; k < 3; k++)
            d[k] = x[3 * i + k] - b->mean[k];
        for (int k = 0; k < 3; k++)
            c[k] = factor[k] * (d[0] * b->axes[k][0] + d[1] * b->axes[k][1] + d[2] * b->axes[k][2]);
        for (int k = 0; k < 3; k++)
            x[3 * i + k] = b->mean[k] + c[0] * b->axes[0][k] + c[1] * b->axes[1][k] +
                           c[2] * b->axes[2][k];
    }
    for (int j = 0; j < LC_BUMPS; j++) {
        size_t v = (size_t)(perturb_uniform(&rng) * (double)nv) % nv;
        double c[3] = {x[3 * v], x[3 * v + 1], x[3 * v + 2]};
        lc_bump(x, nv, b->mean, c, 0.3 * b->rms, 0.03 * b->rms * (2 * perturb_uniform(&rng) - 1));
    }
    if (label == 1) {
        double brow[3], left[3], right[3];
        lc_frame_point(b, 0.85, 0.0, 0.5, brow);
        lc_frame_point(b, -0.45, 0.8, -0.5, left);
        lc_frame_point(b, -0.45, -0.8, -0.5, right);
        lc_bump(x, nv, b->mean, brow, 0.25 * b->rms, strength * b->rms);
        lc_bump(x, nv, b->mean, left, 0.2 * b->rms, strength * b->rms);
        lc_bump(x, nv, b->mean, right, 0.2 * b->rms, strength * b->rms);
    }
    swkdd_error err = {0};
    swkdd_mesh *m = swkdd_mesh_new(x, nv, swkdd_mesh_faces(b->mesh), swkdd_mesh_face_count(b->mesh),
                                   &err);
    free(x);
    return m;
}

/* Describes n_per_class individuals of each class, alternating classes and cycling the
 * bases (so each base gives both classes alike); 0 on success. */
static inline int lc_build(const lc_base *bases, int nbases, int n_per_class, double strength,
                           uint64_t seed, const swkdd_params *params, lc_collection *out)
{
    int n = 2 * n_per_class;
    out->n = n;
    out->label = calloc((size_t)n, sizeof *out->label);
    out->base = calloc((size_t)n, sizeof *out->base);
    out->desc = calloc((size_t)n, sizeof *out->desc);
    for (int i = 0; i < n; i++) {
        out->label[i] = i % 2;
        out->base[i] = (i / 2) % nbases;
        swkdd_mesh *m = lc_individual(&bases[out->base[i]], out->label[i], strength,
                                      seed * 100003u + (uint64_t)i);
        swkdd_error err = {0};
        out->desc[i] = m ? swkdd_describe(m, params, &err) : NULL;
        swkdd_mesh_free(m);
        if (!out->desc[i]) {
            fprintf(stderr, "labelled collection: individual %d: %s\n", i, err.text);
            return -1;
        }
    }
    return 0;
}

static inline void lc_free(lc_collection *c)
{
    for (int i = 0; c->desc && i < c->n; i++)
        swkdd_descriptor_free(c->desc[i]);
    free(c->desc);
    free(c->label);
    free(c->base);
    memset(c, 0, sizeof *c);
}

#endif
