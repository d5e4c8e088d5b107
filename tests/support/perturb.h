/*
 * perturb.h — the perturbations that the accuracy benchmark and the pipeline tests apply
 * to real skulls: rigid motion with uniform scale, vertex noise, small border holes, flat
 * 1->4 subdivision, one cropped region, anisotropic edge splits, a fragment behind a plane,
 * a piece split off (kept as its own component or absent), resampling to a vertex count,
 * a re-triangulation, loose debris around the skull, and a geodesic sphere of any
 * resolution. Header-only so tests and benches share one copy.
 * All randomness comes from a seeded xorshift generator: runs are repeatable.
 */
#ifndef SWKDD_PERTURB_H
#define SWKDD_PERTURB_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "swkdd.h"

typedef struct {
    uint64_t s;
} perturb_rng;

static inline double perturb_uniform(perturb_rng *r)
{
    r->s ^= r->s << 13;
    r->s ^= r->s >> 7;
    r->s ^= r->s << 17;
    return (double)(r->s >> 11) / 9007199254740992.0;
}

static inline double perturb_gauss(perturb_rng *r)
{
    double u = perturb_uniform(r), v = perturb_uniform(r);
    return sqrt(-2.0 * log(u > 1e-300 ? u : 1e-300)) * cos(2.0 * M_PI * v);
}

/* Rotation about a random axis by a random angle, scale `scale`, a translation. */
static inline void perturb_rigid(swkdd_mesh *m, double scale, uint64_t seed)
{
    perturb_rng r = {seed * 2654435761u + 1};
    double ax[3] = {perturb_gauss(&r), perturb_gauss(&r), perturb_gauss(&r)};
    double len = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int i = 0; i < 3; i++)
        ax[i] /= len;
    double th = 0.3 + 2.5 * perturb_uniform(&r), c = cos(th), s = sin(th), t = 1 - c;
    double x = ax[0], y = ax[1], z = ax[2];
    double a[12] = {
        scale * (t * x * x + c),     scale * (t * x * y - s * z), scale * (t * x * z + s * y),
        scale * (t * x * y + s * z), scale * (t * y * y + c),     scale * (t * y * z - s * x),
        scale * (t * x * z - s * y), scale * (t * y * z + s * x), scale * (t * z * z + c),
        100.0 * perturb_gauss(&r),   -50.0 * perturb_gauss(&r),   25.0 * perturb_gauss(&r)};
    swkdd_mesh_transform(m, a);
}

static inline double perturb_mean_edge(const swkdd_mesh *m)
{
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    size_t nf = swkdd_mesh_face_count(m);
    double sum = 0.0;
    for (size_t i = 0; i < nf; i++)
        for (int e = 0; e < 3; e++) {
            const double *p = x + 3 * (size_t)f[3 * i + e], *q = x + 3 * (size_t)f[3 * i + (e + 1) % 3];
            sum += sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]));
        }
    return nf ? sum / (3.0 * nf) : 0.0;
}

/* Gaussian noise with RMS displacement `fraction` x the mean edge length. */
static inline swkdd_mesh *perturb_noise(const swkdd_mesh *m, double fraction, uint64_t seed)
{
    perturb_rng r = {seed * 40503u + 7};
    size_t nv = swkdd_mesh_vertex_count(m);
    double sigma = fraction * perturb_mean_edge(m) / sqrt(3.0);
    double *x = malloc(3 * nv * sizeof *x);
    memcpy(x, swkdd_mesh_vertices(m), 3 * nv * sizeof *x);
    for (size_t i = 0; i < 3 * nv; i++)
        x[i] += sigma * perturb_gauss(&r);
    swkdd_mesh *out = swkdd_mesh_new(x, nv, swkdd_mesh_faces(m), swkdd_mesh_face_count(m), NULL);
    free(x);
    return out;
}

/* Removes `holes` patches of about `faces_per_hole` faces each: the faces nearest (by
 * centroid) to randomly chosen face centroids. Leaves open borders, as on a damaged skull. */
static inline swkdd_mesh *perturb_holes(const swkdd_mesh *m, int holes, int faces_per_hole,
                                        uint64_t seed)
{
    perturb_rng r = {seed * 69069u + 3};
    size_t nf = swkdd_mesh_face_count(m);
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    double *cent = malloc(3 * nf * sizeof *cent), *dist = malloc(nf * sizeof *dist);
    char *gone = calloc(nf, 1);
    for (size_t i = 0; i < nf; i++)
        for (int d = 0; d < 3; d++)
            cent[3 * i + d] = (x[3 * (size_t)f[3 * i] + d] + x[3 * (size_t)f[3 * i + 1] + d] +
                               x[3 * (size_t)f[3 * i + 2] + d]) / 3.0;
    for (int h = 0; h < holes; h++) {
        size_t c = (size_t)(perturb_uniform(&r) * nf) % nf;
        for (size_t i = 0; i < nf; i++) {
            double d2 = 0;
            for (int d = 0; d < 3; d++)
                d2 += (cent[3 * i + d] - cent[3 * c + d]) * (cent[3 * i + d] - cent[3 * c + d]);
            dist[i] = d2;
        }
        for (int k = 0; k < faces_per_hole; k++) { /* selection of the nearest faces */
            size_t best = (size_t)-1;
            for (size_t i = 0; i < nf; i++)
                if (!gone[i] && (best == (size_t)-1 || dist[i] < dist[best]))
                    best = i;
            if (best == (size_t)-1)
                break;
            gone[best] = 1;
        }
    }
    uint32_t *kept = malloc(3 * nf * sizeof *kept);
    size_t nk = 0;
    for (size_t i = 0; i < nf; i++)
        if (!gone[i]) {
            memcpy(kept + 3 * nk, f + 3 * i, 3 * sizeof *kept);
            nk++;
        }
    swkdd_mesh *out = swkdd_mesh_new(x, swkdd_mesh_vertex_count(m), kept, nk, NULL);
    free(cent);
    free(dist);
    free(gone);
    free(kept);
    return out;
}

/* One directed corner edge of a face, keyed by its sorted vertex pair so that the two
 * faces sharing an edge meet at one key. */
typedef struct {
    uint64_t key;
    size_t corner; /* 3 * face + edge */
} perturb_edge;

static inline int perturb_edge_cmp(const void *a, const void *b)
{
    uint64_t x = ((const perturb_edge *)a)->key, y = ((const perturb_edge *)b)->key;
    return (x > y) - (x < y);
}

/* Flat midpoint split of the edges within acos(min_cos) of `axis` (every edge when axis
 * is NULL), the same surface. Midpoints are shared per vertex pair, so a watertight source
 * stays watertight; each face cuts off its corners between two split edges and fans the
 * rest from a midpoint, which never makes a zero-area triangle and keeps orientation. */
static inline swkdd_mesh *perturb_split(const swkdd_mesh *m, const double *axis, double min_cos)
{
    size_t nv = swkdd_mesh_vertex_count(m), nf = swkdd_mesh_face_count(m), ne = 0, nt = 0;
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    perturb_edge *e = malloc(3 * nf * sizeof *e);
    uint32_t *mid = malloc(3 * nf * sizeof *mid), *t = malloc(12 * nf * sizeof *t);
    double *y = malloc(3 * (nv + 3 * nf) * sizeof *y);
    memcpy(y, x, 3 * nv * sizeof *y);
    for (size_t c = 0; c < 3 * nf; c++) {
        uint64_t a = f[c], b = f[c - c % 3 + (c + 1) % 3];
        e[c] = (perturb_edge){a < b ? a << 32 | b : b << 32 | a, c};
    }
    qsort(e, 3 * nf, sizeof *e, perturb_edge_cmp);
    for (size_t i = 0; i < 3 * nf; i++) {
        const double *a = x + 3 * (e[i].key >> 32), *b = x + 3 * (e[i].key & 0xffffffffu);
        double dot = 0, len2 = 0;
        for (int d = 0; d < 3 && axis; d++)
            dot += (b[d] - a[d]) * axis[d], len2 += (b[d] - a[d]) * (b[d] - a[d]);
        if (axis && dot * dot < min_cos * min_cos * len2) {
            mid[e[i].corner] = UINT32_MAX;
            continue;
        }
        if (i == 0 || e[i].key != e[i - 1].key) {
            for (int d = 0; d < 3; d++)
                y[3 * (nv + ne) + d] = 0.5 * (a[d] + b[d]);
            ne++;
        }
        mid[e[i].corner] = (uint32_t)(nv + ne - 1);
    }
    for (size_t i = 0; i < nf; i++) {
        const uint32_t *v = f + 3 * i, *h = mid + 3 * i;
        uint32_t poly[6];
        int n = 0, first = -1;
        for (int c = 0; c < 3; c++) {
            int prev = (c + 2) % 3;
            if (h[c] != UINT32_MAX && h[prev] != UINT32_MAX) { /* cut off the corner */
                uint32_t q[3] = {h[prev], v[c], h[c]};
                memcpy(t + 3 * nt++, q, sizeof q);
            } else
                poly[n++] = v[c];
            if (h[c] != UINT32_MAX) {
                first = first < 0 ? n : first;
                poly[n++] = h[c];
            }
        }
        int s0 = first < 0 ? 0 : first;
        for (int k = 1; k + 1 < n; k++) {
            uint32_t q[3] = {poly[s0], poly[(s0 + k) % n], poly[(s0 + k + 1) % n]};
            memcpy(t + 3 * nt++, q, sizeof q);
        }
    }
    swkdd_mesh *out = swkdd_mesh_new(y, nv + ne, t, nt, NULL);
    free(e);
    free(mid);
    free(t);
    free(y);
    return out;
}

/* Every triangle into four: the same surface at 4x the faces. */
static inline swkdd_mesh *perturb_subdivide(const swkdd_mesh *m)
{
    return perturb_split(m, NULL, 0);
}

/* Removes every face whose centroid lies in a Euclidean ball around a random vertex,
 * the radius bisected until about `fraction` of the area is gone: one missing region, as
 * on a damaged or partly scanned skull (perturb_holes makes several small ones). */
static inline swkdd_mesh *perturb_crop(const swkdd_mesh *m, double fraction, uint64_t seed)
{
    perturb_rng r = {seed * 1103515245u + 11};
    size_t nf = swkdd_mesh_face_count(m);
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    double *area = malloc(nf * sizeof *area), *dist = malloc(nf * sizeof *dist);
    /* a corner of a random face: an unreferenced vertex could lie off the surface */
    const double *o = x + 3 * (size_t)f[3 * ((size_t)(perturb_uniform(&r) * nf) % nf)];
    double total = 0, hi = 0, lo = 0;
    for (size_t i = 0; i < nf; i++) {
        const double *a = x + 3 * (size_t)f[3 * i], *b = x + 3 * (size_t)f[3 * i + 1],
                     *c = x + 3 * (size_t)f[3 * i + 2];
        double u[3], w[3], d2 = 0;
        for (int d = 0; d < 3; d++) {
            u[d] = b[d] - a[d], w[d] = c[d] - a[d];
            double g = (a[d] + b[d] + c[d]) / 3.0 - o[d];
            d2 += g * g;
        }
        double n0 = u[1] * w[2] - u[2] * w[1], n1 = u[2] * w[0] - u[0] * w[2],
               n2 = u[0] * w[1] - u[1] * w[0];
        area[i] = 0.5 * sqrt(n0 * n0 + n1 * n1 + n2 * n2);
        dist[i] = sqrt(d2);
        total += area[i];
        hi = dist[i] > hi ? dist[i] : hi;
    }
    for (int it = 0; it < 60; it++) {
        double rad = 0.5 * (lo + hi), gone = 0;
        for (size_t i = 0; i < nf; i++)
            gone += dist[i] < rad ? area[i] : 0;
        if (gone < fraction * total)
            lo = rad;
        else
            hi = rad;
    }
    uint32_t *kept = malloc(3 * nf * sizeof *kept);
    size_t nk = 0;
    for (size_t i = 0; i < nf; i++)
        if (dist[i] >= hi)
            memcpy(kept + 3 * nk++, f + 3 * i, 3 * sizeof *kept);
    swkdd_mesh *out = swkdd_mesh_new(x, swkdd_mesh_vertex_count(m), kept, nk, NULL);
    free(area);
    free(dist);
    free(kept);
    return out;
}

/* Triangles elongated across a random axis, as some scanners' and slicers' meshes have:
 * `passes` rounds of splitting the edges within 45 degrees of the axis. The surface does
 * not move; only the triangulation does. */
static inline swkdd_mesh *perturb_anisotropic(const swkdd_mesh *m, int passes, uint64_t seed)
{
    perturb_rng r = {seed * 22695477u + 5};
    double ax[3] = {perturb_gauss(&r), perturb_gauss(&r), perturb_gauss(&r)};
    double len = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int d = 0; d < 3; d++)
        ax[d] /= len;
    swkdd_mesh *out = swkdd_mesh_copy(m);
    for (int k = 0; k < passes && out; k++) {
        swkdd_mesh *next = perturb_split(out, ax, sqrt(0.5));
        swkdd_mesh_free(out);
        out = next;
    }
    return out;
}

/* Area and centroid of every face (area[nf], cent[3 nf]); returns the total area. */
static inline double perturb_face_geometry(const swkdd_mesh *m, double *area, double *cent)
{
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    double total = 0;
    for (size_t i = 0; i < swkdd_mesh_face_count(m); i++) {
        const double *a = x + 3 * (size_t)f[3 * i], *b = x + 3 * (size_t)f[3 * i + 1],
                     *c = x + 3 * (size_t)f[3 * i + 2];
        double u[3], w[3];
        for (int d = 0; d < 3; d++) {
            u[d] = b[d] - a[d], w[d] = c[d] - a[d];
            cent[3 * i + d] = (a[d] + b[d] + c[d]) / 3.0;
        }
        double n0 = u[1] * w[2] - u[2] * w[1], n1 = u[2] * w[0] - u[0] * w[2],
               n2 = u[0] * w[1] - u[1] * w[0];
        area[i] = 0.5 * sqrt(n0 * n0 + n1 * n1 + n2 * n2);
        total += area[i];
    }
    return total;
}

/* The threshold t such that the faces with score > t hold about `fraction` of the area
 * (bisection); marks them in `region` (nf bytes). */
static inline void perturb_top_area(const double *score, const double *area, size_t nf,
                                    double total, double fraction, unsigned char *region)
{
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < nf; i++) {
        lo = score[i] < lo ? score[i] : lo;
        hi = score[i] > hi ? score[i] : hi;
    }
    for (int it = 0; it < 60; it++) { /* invariant: above hi too little, above lo enough */
        double t = 0.5 * (lo + hi), above = 0;
        for (size_t i = 0; i < nf; i++)
            above += score[i] > t ? area[i] : 0;
        if (above < fraction * total)
            hi = t;
        else
            lo = t;
    }
    for (size_t i = 0; i < nf; i++)
        region[i] = score[i] > lo;
}

/* The mesh without the faces marked in `drop` (every vertex kept: cleaning drops the
 * unreferenced ones). */
static inline swkdd_mesh *perturb_without(const swkdd_mesh *m, const unsigned char *drop)
{
    size_t nf = swkdd_mesh_face_count(m), nk = 0;
    const uint32_t *f = swkdd_mesh_faces(m);
    uint32_t *kept = malloc(3 * nf * sizeof *kept);
    for (size_t i = 0; kept && i < nf; i++)
        if (!drop[i])
            memcpy(kept + 3 * nk++, f + 3 * i, 3 * sizeof *kept);
    swkdd_mesh *out = kept ? swkdd_mesh_new(swkdd_mesh_vertices(m), swkdd_mesh_vertex_count(m),
                                            kept, nk, NULL) : NULL;
    free(kept);
    return out;
}

/* Debris, as a CT segmentation leaves it: `chips` small closed tetrahedra (edge `size` x
 * the bounding box's diagonal D), each near a random vertex (offset uniformly within
 * 5 % of D along each axis), so that some touch the skull and some float apart. */
static inline swkdd_mesh *perturb_debris(const swkdd_mesh *m, int chips, double size,
                                         uint64_t seed)
{
    size_t nv = swkdd_mesh_vertex_count(m), nf = swkdd_mesh_face_count(m);
    const double *x = swkdd_mesh_vertices(m);
    double *xyz = malloc(3 * (nv + 4 * (size_t)chips) * sizeof *xyz), lo[3], hi[3];
    uint32_t *tri = malloc(3 * (nf + 4 * (size_t)chips) * sizeof *tri);
    if (!xyz || !tri || nv == 0) {
        free(xyz);
        free(tri);
        return NULL;
    }
    memcpy(xyz, x, 3 * nv * sizeof *xyz);
    memcpy(tri, swkdd_mesh_faces(m), 3 * nf * sizeof *tri);
    for (int d = 0; d < 3; d++)
        lo[d] = hi[d] = x[d];
    for (size_t i = 0; i < nv; i++)
        for (int d = 0; d < 3; d++) {
            lo[d] = fmin(lo[d], x[3 * i + d]);
            hi[d] = fmax(hi[d], x[3 * i + d]);
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2])), e = size * diag;
    static const double corner[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1.0 / 3, -1.0 / 3, -1.0 / 3}};
    static const uint32_t face[4][3] = {{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {2, 3, 0}};
    perturb_rng r = {seed * 2654435761u + 7};
    size_t v = nv, f = nf;
    for (int c = 0; c < chips; c++) {
        size_t at = (size_t)(perturb_uniform(&r) * (double)nv) % nv;
        double centre[3];
        for (int d = 0; d < 3; d++)
            centre[d] = x[3 * at + d] + (2.0 * perturb_uniform(&r) - 1.0) * 0.05 * diag;
        for (int k = 0; k < 4; k++)
            for (int d = 0; d < 3; d++)
                xyz[3 * (v + (size_t)k) + d] = centre[d] + e * corner[k][d];
        for (int k = 0; k < 4; k++, f++)
            for (int d = 0; d < 3; d++)
                tri[3 * f + (size_t)d] = (uint32_t)v + face[k][d];
        v += 4;
    }
    swkdd_mesh *out = swkdd_mesh_new(xyz, v, tri, f, NULL);
    free(xyz);
    free(tri);
    return out;
}

/* Everything in front of a plane with normal n removed, the plane placed so that about
 * `fraction` of the area is gone. */
static inline swkdd_mesh *perturb_plane_cut_along(const swkdd_mesh *m, const double n[3],
                                                  double fraction)
{
    size_t nf = swkdd_mesh_face_count(m);
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent);
    double *height = malloc(nf * sizeof *height);
    unsigned char *gone = malloc(nf ? nf : 1);
    swkdd_mesh *out = NULL;
    if (area && cent && height && gone) {
        double total = perturb_face_geometry(m, area, cent);
        for (size_t i = 0; i < nf; i++)
            height[i] = n[0] * cent[3 * i] + n[1] * cent[3 * i + 1] + n[2] * cent[3 * i + 2];
        perturb_top_area(height, area, nf, total, fraction, gone);
        out = perturb_without(m, gone);
    }
    free(area);
    free(cent);
    free(height);
    free(gone);
    return out;
}

/* A fragment: everything behind a random plane removed, the plane placed so that about
 * `fraction` of the area is gone (a skull found incomplete, one side broken away). */
static inline swkdd_mesh *perturb_plane_cut(const swkdd_mesh *m, double fraction,
                                            uint64_t seed)
{
    perturb_rng r = {seed * 134775813u + 13};
    double n[3] = {perturb_gauss(&r), perturb_gauss(&r), perturb_gauss(&r)};
    return perturb_plane_cut_along(m, n, fraction);
}

/* The principal axes of the surface (area-weighted face centroids; power iteration, each
 * axis after the first with the ones before projected out), largest spread first, each
 * signed so that its largest component is positive: deterministic. */
static inline void perturb_principal_frame(const double *area, const double *cent, size_t nf,
                                           double total, double axes[3][3], double mean[3])
{
    double cov[3][3] = {{0}};
    for (int d = 0; d < 3; d++) {
        mean[d] = 0;
        for (size_t i = 0; i < nf; i++)
            mean[d] += area[i] * cent[3 * i + d] / total;
    }
    for (size_t i = 0; i < nf; i++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                cov[a][b] += area[i] * (cent[3 * i + a] - mean[a]) * (cent[3 * i + b] - mean[b]);
    for (int k = 0; k < 3; k++) {
        double v[3] = {1, 0.7, 0.4};
        for (int it = 0; it < 200; it++) {
            for (int j = 0; j < k; j++) {
                double dot = v[0] * axes[j][0] + v[1] * axes[j][1] + v[2] * axes[j][2];
                for (int a = 0; a < 3; a++)
                    v[a] -= dot * axes[j][a];
            }
            double w[3], len = 0;
            for (int a = 0; a < 3; a++) {
                w[a] = cov[a][0] * v[0] + cov[a][1] * v[1] + cov[a][2] * v[2];
                len += w[a] * w[a];
            }
            len = sqrt(len);
            for (int a = 0; a < 3 && len > 0; a++)
                v[a] = w[a] / len;
        }
        int big = 0;
        for (int a = 1; a < 3; a++)
            big = fabs(v[a]) > fabs(v[big]) ? a : big;
        for (int a = 0; a < 3; a++)
            axes[k][a] = v[big] < 0 ? -v[a] : v[a];
    }
}

/* The first of those axes. */
static inline void perturb_principal_axis(const double *area, const double *cent, size_t nf,
                                          double total, double axis[3], double mean[3])
{
    double axes[3][3];
    perturb_principal_frame(area, cent, nf, total, axes, mean);
    for (int a = 0; a < 3; a++)
        axis[a] = axes[0][a];
}

/* A piece split off: the `fraction` of the area at the low end of the first principal
 * axis becomes a separate component (its own copies of the vertices), moved away along
 * the axis by `gap` x the surface's extent along it; with keep = 0 the piece is absent.
 * Models a mandible, teeth or a broken-off part scanned or segmented as its own piece,
 * or missing. */
static inline swkdd_mesh *perturb_split_off(const swkdd_mesh *m, double fraction, double gap,
                                            int keep)
{
    size_t nf = swkdd_mesh_face_count(m), nv = swkdd_mesh_vertex_count(m);
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent);
    double *low = malloc(nf * sizeof *low), *y = malloc(6 * nv * sizeof *y);
    uint32_t *t = malloc(3 * nf * sizeof *t), *copy = malloc(nv * sizeof *copy);
    unsigned char *piece = malloc(nf ? nf : 1);
    swkdd_mesh *out = NULL;
    if (area && cent && low && y && t && copy && piece) {
        double total = perturb_face_geometry(m, area, cent), axis[3], mean[3], lo = 0, hi = 0;
        perturb_principal_axis(area, cent, nf, total, axis, mean);
        for (size_t i = 0; i < nf; i++) {
            low[i] = -(axis[0] * (cent[3 * i] - mean[0]) + axis[1] * (cent[3 * i + 1] - mean[1]) +
                       axis[2] * (cent[3 * i + 2] - mean[2]));
            lo = low[i] < lo ? low[i] : lo;
            hi = low[i] > hi ? low[i] : hi;
        }
        perturb_top_area(low, area, nf, total, fraction, piece);
        if (!keep)
            out = perturb_without(m, piece);
        else {
            size_t ny = nv;
            memcpy(y, x, 3 * nv * sizeof *y);
            memset(copy, 0xff, nv * sizeof *copy);
            for (size_t i = 0; i < nf; i++)
                for (int c = 0; c < 3; c++) {
                    uint32_t v = f[3 * i + c];
                    t[3 * i + c] = v;
                    if (!piece[i])
                        continue;
                    if (copy[v] == UINT32_MAX) { /* the piece's own copy of the vertex */
                        for (int d = 0; d < 3; d++)
                            y[3 * ny + d] = x[3 * (size_t)v + d] - gap * (hi - lo) * axis[d];
                        copy[v] = (uint32_t)ny++;
                    }
                    t[3 * i + c] = copy[v];
                }
            out = swkdd_mesh_new(y, ny, t, nf, NULL);
        }
    }
    free(area);
    free(cent);
    free(low);
    free(y);
    free(t);
    free(copy);
    free(piece);
    return out;
}

/* The surface resampled to at most `vertices` vertices by quadric simplification of
 * every component: the same skull exported at another resolution. */
static inline swkdd_mesh *perturb_resample(const swkdd_mesh *m, size_t vertices)
{
    swkdd_mesh *out = swkdd_mesh_copy(m);
    swkdd_mesh_stats st;
    if (!out || swkdd_mesh_clean(out, SWKDD_COMPONENTS_ALL, &st, NULL) < 0 ||
        swkdd_mesh_simplify_to_vertices(out, vertices, NULL) < 0) {
        swkdd_mesh_free(out);
        return NULL;
    }
    return out;
}

/* A re-triangulation at the same resolution: flat 1->4 subdivision, then quadric
 * simplification back to the vertex count of the cleaned source (not an isotropic
 * remesher: the vertices move within the surface only as far as the collapses take them). */
static inline swkdd_mesh *perturb_retriangulate(const swkdd_mesh *m)
{
    swkdd_mesh *src = swkdd_mesh_copy(m), *out = NULL;
    swkdd_mesh_stats st;
    if (src && swkdd_mesh_clean(src, SWKDD_COMPONENTS_ALL, &st, NULL) == 0) {
        out = perturb_split(src, NULL, 0);
        if (out && (swkdd_mesh_clean(out, SWKDD_COMPONENTS_ALL, &st, NULL) < 0 ||
                    swkdd_mesh_simplify_to_vertices(out, swkdd_mesh_vertex_count(src), NULL) < 0)) {
            swkdd_mesh_free(out);
            out = NULL;
        }
    }
    swkdd_mesh_free(src);
    return out;
}

/* Geodesic sphere of frequency n: each icosahedron face split into n^2 triangles and
 * projected to the unit sphere; 10 n^2 + 2 vertices (n = 71 gives 50,412). */
static inline swkdd_mesh *perturb_geodesic_sphere(int n)
{
    static const double ico[12][3] = {{-1, 1.618033988749895, 0}, {1, 1.618033988749895, 0},
        {-1, -1.618033988749895, 0}, {1, -1.618033988749895, 0}, {0, -1, 1.618033988749895},
        {0, 1, 1.618033988749895}, {0, -1, -1.618033988749895}, {0, 1, -1.618033988749895},
        {1.618033988749895, 0, -1}, {1.618033988749895, 0, 1}, {-1.618033988749895, 0, -1},
        {-1.618033988749895, 0, 1}};
    static const int faces[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
        {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2},
        {3, 2, 6}, {3, 6, 8}, {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7},
        {9, 8, 1}};
    size_t per = (size_t)(n + 1) * (n + 2) / 2;
    double *x = malloc(20 * per * 3 * sizeof *x);
    uint32_t *t = malloc(20 * (size_t)n * n * 3 * sizeof *t);
    size_t nt = 0;
    for (int fi = 0; fi < 20; fi++) {
        size_t base = (size_t)fi * per;
        for (int i = 0; i <= n; i++)
            for (int j = 0; j <= n - i; j++) {
                /* corners summed in index order: a point on an edge shared by two faces
                 * gets bit-identical coordinates from both, so the weld joins them */
                int id[3] = {faces[fi][0], faces[fi][1], faces[fi][2]};
                double w[3] = {n - i - j, i, j};
                for (int a = 0; a < 3; a++)
                    for (int b = a + 1; b < 3; b++)
                        if (id[b] < id[a]) {
                            int ti = id[a]; id[a] = id[b]; id[b] = ti;
                            double tw = w[a]; w[a] = w[b]; w[b] = tw;
                        }
                double p[3], len = 0;
                for (int d = 0; d < 3; d++) {
                    p[d] = (w[0] * ico[id[0]][d] + w[1] * ico[id[1]][d] + w[2] * ico[id[2]][d]) / n;
                    len += p[d] * p[d];
                }
                size_t v = base + (size_t)i * (2 * n + 3 - i) / 2 + j;
                for (int d = 0; d < 3; d++)
                    x[3 * v + d] = p[d] / sqrt(len);
            }
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n - i; j++) {
                uint32_t a = (uint32_t)(base + (size_t)i * (2 * n + 3 - i) / 2 + j);
                uint32_t b = (uint32_t)(base + (size_t)(i + 1) * (2 * n + 2 - i) / 2 + j);
                uint32_t c = a + 1;
                t[3 * nt] = a, t[3 * nt + 1] = b, t[3 * nt + 2] = c, nt++;
                if (j < n - i - 1) {
                    uint32_t d = b + 1;
                    t[3 * nt] = c, t[3 * nt + 1] = b, t[3 * nt + 2] = d, nt++;
                }
            }
    }
    /* weld the faces' shared edge points through a binary PLY round trip */
    swkdd_mesh *raw = swkdd_mesh_new(x, 20 * per, t, nt, NULL);
    free(x);
    free(t);
    char *buf = NULL;
    size_t size = 0;
    swkdd_mesh *out = NULL;
    if (raw && swkdd_mesh_write(raw, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &buf, &size,
                                NULL) == 0)
        out = swkdd_mesh_read(buf, size, SWKDD_FORMAT_PLY, NULL, NULL);
    free(buf);
    swkdd_mesh_free(raw);
    return out;
}

#endif
