/*
 * mesh.c — the mesh object: construction, copy, accessors, affine transform, area.
 *
 * Readers (read_*.c) and the cleaning/simplification stages work on struct swkdd_mesh
 * directly; this file is the only one that allocates and frees it.
 */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void swkdd_read_limits_init(swkdd_read_limits *limits)
{
    limits->max_vertices = 20000000;
    limits->max_faces = 40000000;
}

swkdd_mesh *swkdd_mesh_adopt(double *xyz, size_t nv, uint32_t *tri, size_t nf)
{
    swkdd_mesh *m = calloc(1, sizeof *m);
    if (!m) {
        free(xyz);
        free(tri);
        return NULL;
    }
    m->xyz = xyz;
    m->tri = tri;
    m->nv = nv;
    m->nf = nf;
    m->format = SWKDD_FORMAT_UNKNOWN;
    return m;
}

swkdd_mesh *swkdd_mesh_new(const double *xyz, size_t nv, const uint32_t *tri, size_t nf,
                           swkdd_error *error)
{
    if ((nv && !xyz) || (nf && !tri)) {
        swkdd_error_set(error, SWKDD_ERR_USAGE, "mesh arrays missing");
        return NULL;
    }
    if (nv > UINT32_MAX) {
        swkdd_error_set(error, SWKDD_ERR_LIMIT, "%zu vertices is more than 2^32", nv);
        return NULL;
    }
    for (size_t i = 0; i < 3 * nf; i++) {
        if (tri[i] >= nv) {
            swkdd_error_set(error, SWKDD_ERR_MESH,
                            "face %zu refers to vertex %u but there are %zu vertices",
                            i / 3, tri[i], nv);
            return NULL;
        }
    }
    double *x = swkdd_alloc_array(3 * nv, sizeof *x);
    uint32_t *t = swkdd_alloc_array(3 * nf, sizeof *t);
    if (!x || !t) {
        free(x);
        free(t);
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory for a %zu-vertex mesh", nv);
        return NULL;
    }
    if (nv)
        memcpy(x, xyz, 3 * nv * sizeof *x);
    if (nf)
        memcpy(t, tri, 3 * nf * sizeof *t);
    swkdd_mesh *m = swkdd_mesh_adopt(x, nv, t, nf);
    if (!m)
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory");
    return m;
}

swkdd_mesh *swkdd_mesh_copy(const swkdd_mesh *mesh)
{
    swkdd_mesh *m = swkdd_mesh_new(mesh->xyz, mesh->nv, mesh->tri, mesh->nf, NULL);
    if (m) {
        m->format = mesh->format;
        m->vertices_read = mesh->vertices_read;
    }
    return m;
}

void swkdd_mesh_free(swkdd_mesh *mesh)
{
    if (!mesh)
        return;
    free(mesh->xyz);
    free(mesh->tri);
    free(mesh);
}

size_t swkdd_mesh_vertex_count(const swkdd_mesh *mesh) { return mesh->nv; }
size_t swkdd_mesh_face_count(const swkdd_mesh *mesh) { return mesh->nf; }
const double *swkdd_mesh_vertices(const swkdd_mesh *mesh) { return mesh->xyz; }
const uint32_t *swkdd_mesh_faces(const swkdd_mesh *mesh) { return mesh->tri; }
swkdd_format swkdd_mesh_source_format(const swkdd_mesh *mesh) { return mesh->format; }
size_t swkdd_mesh_vertices_read(const swkdd_mesh *mesh) { return mesh->vertices_read; }

void swkdd_mesh_transform(swkdd_mesh *mesh, const double a[12])
{
    for (size_t i = 0; i < mesh->nv; i++) {
        double *p = mesh->xyz + 3 * i;
        double x = p[0], y = p[1], z = p[2];
        p[0] = a[0] * x + a[1] * y + a[2] * z + a[9];
        p[1] = a[3] * x + a[4] * y + a[5] * z + a[10];
        p[2] = a[6] * x + a[7] * y + a[8] * z + a[11];
    }
}

double swkdd_mesh_area(const swkdd_mesh *mesh, double *face_area)
{
    double total = 0.0;
    for (size_t f = 0; f < mesh->nf; f++) {
        const double *a = mesh->xyz + 3 * (size_t)mesh->tri[3 * f];
        const double *b = mesh->xyz + 3 * (size_t)mesh->tri[3 * f + 1];
        const double *c = mesh->xyz + 3 * (size_t)mesh->tri[3 * f + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                       u[0] * v[1] - u[1] * v[0]};
        double area = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (face_area)
            face_area[f] = area;
        total += area;
    }
    return total;
}
