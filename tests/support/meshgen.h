/*
 * meshgen.h — synthetic test meshes built in code, shared by every test program.
 *
 * Tests need meshes whose answers are known without reading a file: a unit sphere and a
 * unit square (analytic Laplace spectra), a cube, two spheres of different radius (component
 * selection), a sphere with holes (boundary loops), and small non-manifold cases. Every
 * generator returns a fresh swkdd_mesh (free it with swkdd_mesh_free) or NULL on OOM,
 * uses only the public API, and is deterministic. Orientation: outward / +z normals.
 *
 * Header only (static inline) so that any tests/test_*.c can include it.
 */
#ifndef SWKDD_MESHGEN_H
#define SWKDD_MESHGEN_H

#include "swkdd.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Growable arrays the generators fill before handing them to swkdd_mesh_new. */
typedef struct {
    double *xyz;
    size_t nv, cap_v;
    uint32_t *tri;
    size_t nf, cap_f;
} meshgen_buf;

static inline uint32_t meshgen_vertex(meshgen_buf *b, double x, double y, double z)
{
    if (b->nv == b->cap_v) {
        b->cap_v = b->cap_v ? 2 * b->cap_v : 64;
        b->xyz = realloc(b->xyz, 3 * b->cap_v * sizeof *b->xyz);
        if (!b->xyz)
            abort();
    }
    b->xyz[3 * b->nv] = x;
    b->xyz[3 * b->nv + 1] = y;
    b->xyz[3 * b->nv + 2] = z;
    return (uint32_t)b->nv++;
}

static inline void meshgen_face(meshgen_buf *b, uint32_t i, uint32_t j, uint32_t k)
{
    if (b->nf == b->cap_f) {
        b->cap_f = b->cap_f ? 2 * b->cap_f : 64;
        b->tri = realloc(b->tri, 3 * b->cap_f * sizeof *b->tri);
        if (!b->tri)
            abort();
    }
    b->tri[3 * b->nf] = i;
    b->tri[3 * b->nf + 1] = j;
    b->tri[3 * b->nf + 2] = k;
    b->nf++;
}

/* Builds the mesh and releases the buffers. */
static inline swkdd_mesh *meshgen_finish(meshgen_buf *b)
{
    swkdd_mesh *m = swkdd_mesh_new(b->xyz, b->nv, b->tri, b->nf, NULL);
    free(b->xyz);
    free(b->tri);
    memset(b, 0, sizeof *b);
    return m;
}

/* Appends the buffer of mesh m (vertices offset) to b. */
static inline void meshgen_append(meshgen_buf *b, const swkdd_mesh *m)
{
    uint32_t base = (uint32_t)b->nv;
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *t = swkdd_mesh_faces(m);
    for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++)
        meshgen_vertex(b, x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    for (size_t f = 0; f < swkdd_mesh_face_count(m); f++)
        meshgen_face(b, base + t[3 * f], base + t[3 * f + 1], base + t[3 * f + 2]);
}

/* Edge -> midpoint vertex map for subdivision (open addressing on the packed edge). */
typedef struct {
    uint64_t *key;
    uint32_t *val;
    size_t cap;
} meshgen_edgemap;

static inline uint32_t meshgen_midpoint(meshgen_edgemap *e, meshgen_buf *b, uint32_t i,
                                        uint32_t j)
{
    uint32_t lo = i < j ? i : j, hi = i < j ? j : i;
    uint64_t k = ((uint64_t)lo << 32 | hi) + 1; /* 0 marks an empty slot */
    size_t h = (size_t)((k * 0x9E3779B97F4A7C15ull) >> 20) & (e->cap - 1);
    while (e->key[h] && e->key[h] != k)
        h = (h + 1) & (e->cap - 1);
    if (e->key[h] == k)
        return e->val[h];
    const double *p = b->xyz + 3 * (size_t)lo, *q = b->xyz + 3 * (size_t)hi;
    double m[3] = {(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2};
    double r = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    e->key[h] = k;
    e->val[h] = meshgen_vertex(b, m[0] / r, m[1] / r, m[2] / r);
    return e->val[h];
}

/* Icosphere on the unit sphere into b: 10*4^s + 2 vertices, 20*4^s faces. The first 12
 * vertices are the icosahedron's (valence 5), the rest valence 6. */
static inline void meshgen_icosphere_buf(meshgen_buf *b, int subdivisions)
{
    const double t = (1.0 + sqrt(5.0)) / 2.0, s = 1.0 / sqrt(1.0 + t * t);
    /* Sign patterns of (±1, ±t, 0), (0, ±1, ±t), (±t, 0, ±1), scaled to radius 1. */
    static const double c[12][3] = {{-1, 1, 0}, {1, 1, 0},  {-1, -1, 0}, {1, -1, 0},
                                    {0, -1, 1}, {0, 1, 1},  {0, -1, -1}, {0, 1, -1},
                                    {1, 0, -1}, {1, 0, 1},  {-1, 0, -1}, {-1, 0, 1}};
    static const uint32_t f[20][3] = {
        {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    memset(b, 0, sizeof *b);
    for (int i = 0; i < 12; i++) {
        double x, y, z;
        if (c[i][2] == 0) { /* (±1, ±t, 0) */
            x = c[i][0];
            y = c[i][1] * t;
            z = 0;
        } else if (c[i][0] == 0) { /* (0, ±1, ±t) */
            x = 0;
            y = c[i][1];
            z = c[i][2] * t;
        } else { /* (±t, 0, ±1) */
            x = c[i][0] * t;
            y = 0;
            z = c[i][2];
        }
        meshgen_vertex(b, x * s, y * s, z * s);
    }
    for (int i = 0; i < 20; i++)
        meshgen_face(b, f[i][0], f[i][1], f[i][2]);
    for (int level = 0; level < subdivisions; level++) {
        size_t nf = b->nf;
        meshgen_edgemap e;
        e.cap = 64;
        while (e.cap < 4 * nf)
            e.cap *= 2;
        e.key = calloc(e.cap, sizeof *e.key);
        e.val = calloc(e.cap, sizeof *e.val);
        uint32_t *old = malloc(3 * nf * sizeof *old);
        if (!e.key || !e.val || !old)
            abort();
        memcpy(old, b->tri, 3 * nf * sizeof *old);
        b->nf = 0;
        for (size_t k = 0; k < nf; k++) {
            uint32_t a = old[3 * k], bb = old[3 * k + 1], cc = old[3 * k + 2];
            uint32_t ab = meshgen_midpoint(&e, b, a, bb);
            uint32_t bc = meshgen_midpoint(&e, b, bb, cc);
            uint32_t ca = meshgen_midpoint(&e, b, cc, a);
            meshgen_face(b, a, ab, ca);
            meshgen_face(b, bb, bc, ab);
            meshgen_face(b, cc, ca, bc);
            meshgen_face(b, ab, bc, ca);
        }
        free(old);
        free(e.key);
        free(e.val);
    }
}

/* Unit sphere (radius 1, centre 0), outward normals: 10*4^s + 2 vertices, 20*4^s faces. */
static inline swkdd_mesh *meshgen_icosphere(int subdivisions)
{
    meshgen_buf b;
    meshgen_icosphere_buf(&b, subdivisions);
    return meshgen_finish(&b);
}

/* Sphere of the given radius and centre. */
static inline swkdd_mesh *meshgen_sphere(int subdivisions, double radius, double cx,
                                         double cy, double cz)
{
    meshgen_buf b;
    meshgen_icosphere_buf(&b, subdivisions);
    for (size_t i = 0; i < b.nv; i++) {
        b.xyz[3 * i] = cx + radius * b.xyz[3 * i];
        b.xyz[3 * i + 1] = cy + radius * b.xyz[3 * i + 1];
        b.xyz[3 * i + 2] = cz + radius * b.xyz[3 * i + 2];
    }
    return meshgen_finish(&b);
}

/* Unit square [0,1]^2 in z = 0 with nx x ny cells, each split along the same diagonal:
 * (nx+1)(ny+1) vertices, vertex (i, j) = index j*(nx+1) + i at (i/nx, j/ny), 2 nx ny
 * faces, normals +z. */
static inline swkdd_mesh *meshgen_grid(int nx, int ny)
{
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    for (int j = 0; j <= ny; j++)
        for (int i = 0; i <= nx; i++)
            meshgen_vertex(&b, (double)i / nx, (double)j / ny, 0.0);
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            uint32_t v00 = (uint32_t)(j * (nx + 1) + i), v10 = v00 + 1;
            uint32_t v01 = v00 + (uint32_t)(nx + 1), v11 = v01 + 1;
            meshgen_face(&b, v00, v10, v11);
            meshgen_face(&b, v00, v11, v01);
        }
    return meshgen_finish(&b);
}

/* Axis-aligned cube [0,1]^3, 8 vertices, 12 faces, outward normals (area 6). */
static inline swkdd_mesh *meshgen_cube(void)
{
    static const double v[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    static const uint32_t f[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7},
                                      {0, 1, 5}, {0, 5, 4}, {1, 2, 6}, {1, 6, 5},
                                      {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    return swkdd_mesh_new(&v[0][0], 8, &f[0][0], 12, NULL);
}

/* Two disjoint spheres: radius r1 at the origin (vertices first), radius r2 at
 * x = r1 + r2 + 1. Areas ~ 4 pi r^2 each. */
static inline swkdd_mesh *meshgen_disjoint_spheres(int subdivisions, double r1, double r2)
{
    swkdd_mesh *a = meshgen_sphere(subdivisions, r1, 0, 0, 0);
    swkdd_mesh *c = meshgen_sphere(subdivisions, r2, r1 + r2 + 1.0, 0, 0);
    if (!a || !c) {
        swkdd_mesh_free(a);
        swkdd_mesh_free(c);
        return NULL;
    }
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    meshgen_append(&b, a);
    meshgen_append(&b, c);
    swkdd_mesh_free(a);
    swkdd_mesh_free(c);
    return meshgen_finish(&b);
}

/* Unit icosphere (subdivisions >= 2) with `holes` (0..12) open holes: the faces around
 * the first `holes` icosahedron corners are removed (pentagonal holes whose rims do not
 * touch) and the corner vertices dropped, so the mesh has no unreferenced vertex. */
static inline swkdd_mesh *meshgen_with_holes(int subdivisions, int holes)
{
    if (subdivisions < 2 || holes < 0 || holes > 12)
        return NULL;
    meshgen_buf b;
    meshgen_icosphere_buf(&b, subdivisions);
    size_t nf = 0;
    for (size_t f = 0; f < b.nf; f++) {
        uint32_t *t = b.tri + 3 * f;
        if (t[0] < (uint32_t)holes || t[1] < (uint32_t)holes || t[2] < (uint32_t)holes)
            continue;
        memmove(b.tri + 3 * nf, t, 3 * sizeof *t);
        nf++;
    }
    b.nf = nf;
    /* Renumber: the removed corners are vertices 0..holes-1. */
    memmove(b.xyz, b.xyz + 3 * (size_t)holes, 3 * (b.nv - (size_t)holes) * sizeof *b.xyz);
    b.nv -= (size_t)holes;
    for (size_t i = 0; i < 3 * b.nf; i++)
        b.tri[i] -= (uint32_t)holes;
    return meshgen_finish(&b);
}

/* Torus around the z axis: tube radius r at distance R, nu x nv quads split in two:
 * nu*nv vertices, 2*nu*nv faces, Euler characteristic 0, outward normals. */
static inline swkdd_mesh *meshgen_torus(int nu, int nv, double R, double r)
{
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++) {
            double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
            meshgen_vertex(&b, (R + r * cos(v)) * cos(u), (R + r * cos(v)) * sin(u),
                           r * sin(v));
        }
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++) {
            uint32_t a = (uint32_t)(i * nv + j), c = (uint32_t)(((i + 1) % nu) * nv + j);
            uint32_t a1 = (uint32_t)(i * nv + (j + 1) % nv);
            uint32_t c1 = (uint32_t)(((i + 1) % nu) * nv + (j + 1) % nv);
            meshgen_face(&b, a, c, c1);
            meshgen_face(&b, a, c1, a1);
        }
    return meshgen_finish(&b);
}

/* Non-manifold "book": three triangles sharing the edge (0,1), five vertices. */
static inline swkdd_mesh *meshgen_three_on_edge(void)
{
    static const double v[5][3] = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {-1, 1, 0}, {-1, -1, 0}};
    static const uint32_t f[3][3] = {{0, 2, 1}, {0, 1, 3}, {0, 1, 4}};
    return swkdd_mesh_new(&v[0][0], 5, &f[0][0], 3, NULL);
}

/* Bow-tie: two triangles that share only vertex 0 (one non-manifold vertex). */
static inline swkdd_mesh *meshgen_bowtie(void)
{
    static const double v[5][3] = {{0, 0, 0}, {1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {-1, 1, 0}};
    static const uint32_t f[2][3] = {{0, 2, 1}, {0, 4, 3}};
    return swkdd_mesh_new(&v[0][0], 5, &f[0][0], 2, NULL);
}

/* The unit icosphere without its vertices above z = z_cut (and their faces): a cap cut
 * away, an open border round it (z_cut 0: a hemisphere). */
static inline swkdd_mesh *meshgen_cut_sphere(int subdivisions, double z_cut)
{
    swkdd_mesh *m = meshgen_icosphere(subdivisions);
    size_t nv = swkdd_mesh_vertex_count(m), nf = swkdd_mesh_face_count(m), kept = 0;
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *f = swkdd_mesh_faces(m);
    uint32_t *tri = malloc(3 * nf * sizeof *tri);
    for (size_t t = 0; t < nf; t++) {
        int keep = 1;
        for (int c = 0; c < 3; c++)
            keep &= x[3 * f[3 * t + c] + 2] <= z_cut;
        if (keep)
            memcpy(tri + 3 * kept++, f + 3 * t, 3 * sizeof *tri);
    }
    swkdd_mesh *out = swkdd_mesh_new(x, nv, tri, kept, NULL);
    free(tri);
    swkdd_mesh_free(m);
    return out;
}

/* Deterministic pseudo-random numbers in [0, 1) for jitter (xorshift64*). */
static inline double meshgen_random(uint64_t *state)
{
    uint64_t x = *state ? *state : 0x2545F4914F6CDD1Dull;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    return (double)((x * 0x2545F4914F6CDD1Dull) >> 11) / 9007199254740992.0;
}

/* Moves every vertex by a uniform random offset in [-amount, amount]^3 (in place, via the
 * public vertex array, which the tests may write). */
static inline void meshgen_jitter(swkdd_mesh *m, double amount, uint64_t seed)
{
    double *x = (double *)swkdd_mesh_vertices(m);
    for (size_t i = 0; i < 3 * swkdd_mesh_vertex_count(m); i++)
        x[i] += amount * (2.0 * meshgen_random(&seed) - 1.0);
}

/* An icosphere of the given subdivisions, jittered by 0.02 with seed, as the bytes of an
 * ASCII OBJ (malloc'ed; its length in *size): a distinct valid mesh per seed for uploads. */
static inline char *meshgen_sphere_obj(int subdivisions, uint64_t seed, size_t *size)
{
    swkdd_mesh *m = meshgen_icosphere(subdivisions);
    meshgen_jitter(m, 0.02, seed);
    char *out = NULL;
    swkdd_mesh_write(m, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &out, size, NULL);
    swkdd_mesh_free(m);
    return out;
}

/* The mesh as OBJ text (malloc'ed), NULL on failure; frees m. */
static inline char *meshgen_obj_text(swkdd_mesh *m, size_t *size)
{
    char *buf = NULL;
    swkdd_error e;
    if (!m || swkdd_mesh_write(m, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &buf, size, &e) < 0)
        buf = NULL;
    swkdd_mesh_free(m);
    return buf;
}

#endif
