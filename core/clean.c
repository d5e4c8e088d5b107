/*
 * clean.c — swkdd_mesh_clean: the preprocessing of SPEC §2.
 *
 * Scanned and segmented skulls come with faces that repeat a vertex, slivers of zero area,
 * faces listed twice, stray vertices and loose fragments (floating bone chips, scanner
 * noise). The spectral step needs one clean surface, and the lab needs to know what was
 * thrown away, so this file drops those in a fixed order, keeps the largest component (or
 * all) and fills the statistics. Everything is linear (counting sorts, union-find), and
 * the mesh is only replaced at the very end: on failure it is left as it was.
 */
#include "topology.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Faces whose area is below this fraction of the mean are treated as degenerate. */
#define DEGENERATE_AREA_FRACTION 1e-12
/* Component areas closer than this (relative) are equal for the choice of the largest. */
#define AREA_TIE_TOLERANCE 1e-9

static int vertex_is_finite(const double *p)
{
    return isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
}

/* A referenced vertex with a non-finite coordinate makes the mesh unusable. */
static int check_finite(const swkdd_mesh *m, swkdd_error *error)
{
    for (size_t i = 0; i < 3 * m->nf; i++) {
        const double *p = m->xyz + 3 * (size_t)m->tri[i];
        if (!vertex_is_finite(p))
            return swkdd_error_set(error, SWKDD_ERR_MESH,
                                   "vertex %u (counting from 0) has a non-finite coordinate "
                                   "(%g, %g, %g) and is used by face %zu",
                                   m->tri[i], p[0], p[1], p[2], i / 3);
    }
    return 0;
}

/* Clears keep[f] for faces that repeat a vertex or whose area is below the threshold. */
static size_t drop_degenerate(const swkdd_mesh *m, const double *area, unsigned char *keep)
{
    double sum = 0.0;
    size_t n = 0, dropped = 0;
    for (size_t f = 0; f < m->nf; f++) {
        const uint32_t *t = m->tri + 3 * f;
        keep[f] = t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
        if (keep[f]) {
            sum += area[f];
            n++;
        } else {
            dropped++;
        }
    }
    double threshold = n ? DEGENERATE_AREA_FRACTION * (sum / (double)n) : 0.0;
    for (size_t f = 0; f < m->nf; f++)
        if (keep[f] && (area[f] == 0.0 || area[f] < threshold)) {
            keep[f] = 0;
            dropped++;
        }
    return dropped;
}

/* Stable counting sort of face ids by key[3 f + slot]. */
static void sort_faces(const uint32_t *in, size_t n, const uint32_t *key, int slot,
                       size_t nv, uint32_t *count, uint32_t *out)
{
    memset(count, 0, (nv + 1) * sizeof *count);
    for (size_t k = 0; k < n; k++)
        count[key[3 * (size_t)in[k] + (size_t)slot] + 1]++;
    for (size_t v = 0; v < nv; v++)
        count[v + 1] += count[v];
    for (size_t k = 0; k < n; k++)
        out[count[key[3 * (size_t)in[k] + (size_t)slot]]++] = in[k];
}

/* Clears keep[f] for kept faces with the same vertex set as an earlier kept face. Radix
 * sort of the sorted vertex triples; within equal triples the face order is kept, so the
 * first one survives. Returns the number dropped or (size_t)-1 on OOM. */
static size_t drop_duplicates(const swkdd_mesh *m, unsigned char *keep)
{
    uint32_t *key = swkdd_alloc_array(3 * m->nf, sizeof *key);
    uint32_t *a = swkdd_alloc_array(m->nf, sizeof *a), *b = swkdd_alloc_array(m->nf, sizeof *b);
    uint32_t *count = swkdd_alloc_array(m->nv + 1, sizeof *count);
    if (!key || !a || !b || !count) {
        free(key);
        free(a);
        free(b);
        free(count);
        return (size_t)-1;
    }
    size_t n = 0;
    for (size_t f = 0; f < m->nf; f++) {
        if (!keep[f])
            continue;
        uint32_t x = m->tri[3 * f], y = m->tri[3 * f + 1], z = m->tri[3 * f + 2], t;
        if (x > y) t = x, x = y, y = t;
        if (y > z) t = y, y = z, z = t;
        if (x > y) t = x, x = y, y = t;
        key[3 * f] = x;
        key[3 * f + 1] = y;
        key[3 * f + 2] = z;
        a[n++] = (uint32_t)f;
    }
    sort_faces(a, n, key, 2, m->nv, count, b);
    sort_faces(b, n, key, 1, m->nv, count, a);
    sort_faces(a, n, key, 0, m->nv, count, b);
    size_t dropped = 0;
    for (size_t k = 1; k < n; k++) {
        const uint32_t *p = key + 3 * (size_t)b[k - 1], *q = key + 3 * (size_t)b[k];
        if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) {
            keep[b[k]] = 0;
            dropped++;
        }
    }
    free(key);
    free(a);
    free(b);
    free(count);
    return dropped;
}

/* Builds in `out` the kept faces of m and the vertices they use (in their old order).
 * *unused receives the number of vertices left out. */
static int compact(const swkdd_mesh *m, const unsigned char *keep, swkdd_mesh *out,
                   size_t *unused, swkdd_error *error)
{
    memset(out, 0, sizeof *out);
    uint32_t *remap = swkdd_alloc_array(m->nv ? m->nv : 1, sizeof *remap);
    size_t nf = 0;
    for (size_t f = 0; f < m->nf; f++)
        nf += keep[f] != 0;
    out->tri = swkdd_alloc_array(3 * nf + 1, sizeof *out->tri);
    if (!remap || !out->tri)
        goto nomem;
    for (size_t v = 0; v < m->nv; v++)
        remap[v] = UINT32_MAX;
    for (size_t f = 0; f < m->nf; f++)
        if (keep[f])
            for (int j = 0; j < 3; j++)
                remap[m->tri[3 * f + (size_t)j]] = 0;
    size_t nv = 0;
    for (size_t v = 0; v < m->nv; v++)
        if (remap[v] == 0)
            remap[v] = (uint32_t)nv++;
    out->xyz = swkdd_alloc_array(3 * nv + 1, sizeof *out->xyz);
    if (!out->xyz)
        goto nomem;
    for (size_t v = 0; v < m->nv; v++)
        if (remap[v] != UINT32_MAX)
            memcpy(out->xyz + 3 * (size_t)remap[v], m->xyz + 3 * v, 3 * sizeof *out->xyz);
    for (size_t f = 0, k = 0; f < m->nf; f++)
        if (keep[f]) {
            for (int j = 0; j < 3; j++)
                out->tri[3 * k + (size_t)j] = remap[m->tri[3 * f + (size_t)j]];
            k++;
        }
    out->nv = nv;
    out->nf = nf;
    out->format = m->format;
    out->vertices_read = m->vertices_read;
    *unused = m->nv - nv;
    free(remap);
    return 0;
nomem:
    free(remap);
    free(out->tri);
    free(out->xyz);
    memset(out, 0, sizeof *out);
    return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory while cleaning");
}

/* Keeps the component of largest area (ties: the one with the smallest vertex index;
 * components are numbered in that order). Replaces *m by the result. */
static int keep_largest_component(swkdd_mesh *m, const uint32_t *label, size_t ncomp,
                                  const double *face_area, double *kept_area,
                                  swkdd_error *error)
{
    double *comp_area = swkdd_calloc_array(ncomp, sizeof *comp_area);
    unsigned char *keep = swkdd_alloc_array(m->nf, 1);
    if (!comp_area || !keep) {
        free(comp_area);
        free(keep);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory while cleaning");
    }
    for (size_t f = 0; f < m->nf; f++)
        comp_area[label[m->tri[3 * f]]] += face_area[f];
    /* Areas within rounding of each other count as a tie, so that a moved copy of the
     * same mesh keeps the same component. */
    size_t best = 0;
    for (size_t c = 1; c < ncomp; c++)
        if (comp_area[c] > comp_area[best] * (1.0 + AREA_TIE_TOLERANCE))
            best = c;
    for (size_t f = 0; f < m->nf; f++)
        keep[f] = label[m->tri[3 * f]] == best;
    *kept_area = comp_area[best];
    swkdd_mesh out;
    size_t unused;
    int rc = compact(m, keep, &out, &unused, error);
    free(comp_area);
    free(keep);
    if (rc < 0)
        return -1;
    free(m->xyz);
    free(m->tri);
    *m = out;
    return 0;
}

/* Area, bounding box and topology of the kept surface. */
static int fill_surface_stats(const swkdd_mesh *m, swkdd_mesh_stats *s, swkdd_error *error)
{
    for (int k = 0; k < 3; k++) {
        s->bbox_min[k] = m->nv ? m->xyz[k] : 0.0;
        s->bbox_max[k] = m->nv ? m->xyz[k] : 0.0;
    }
    for (size_t v = 0; v < m->nv; v++)
        for (int k = 0; k < 3; k++) {
            double x = m->xyz[3 * v + (size_t)k];
            if (x < s->bbox_min[k])
                s->bbox_min[k] = x;
            if (x > s->bbox_max[k])
                s->bbox_max[k] = x;
        }
    swkdd_topology t;
    if (swkdd_topology_compute(m, &t, error) < 0)
        return -1;
    s->boundary_loops = t.boundary_loops;
    s->boundary_length = t.boundary_length;
    s->nonmanifold_edges = t.nonmanifold_edges;
    s->nonmanifold_vertices = t.nonmanifold_vertices;
    s->vertices = m->nv;
    s->faces = m->nf;
    return 0;
}

/* Drops degenerate and duplicate faces and unused vertices of m into *out. */
static int drop_bad_faces(const swkdd_mesh *m, swkdd_mesh *out, swkdd_mesh_stats *s,
                          swkdd_error *error)
{
    double *area = swkdd_alloc_array(m->nf + 1, sizeof *area);
    unsigned char *keep = swkdd_alloc_array(m->nf + 1, 1);
    int rc = -1;
    if (!area || !keep) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory while cleaning");
        goto out;
    }
    swkdd_mesh_area(m, area);
    s->faces_degenerate = drop_degenerate(m, area, keep);
    s->faces_duplicate = drop_duplicates(m, keep);
    if (s->faces_duplicate == (size_t)-1) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory while cleaning");
        goto out;
    }
    rc = compact(m, keep, out, &s->vertices_unreferenced, error);
out:
    free(area);
    free(keep);
    return rc;
}

/* Components of c, then (mode LARGEST) only the largest one, and the area figures. */
static int select_components(swkdd_mesh *c, swkdd_components mode, swkdd_mesh_stats *s,
                             swkdd_error *error)
{
    double *area = swkdd_alloc_array(c->nf, sizeof *area);
    uint32_t *label = swkdd_alloc_array(c->nv, sizeof *label);
    int rc = -1;
    if (!area || !label) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory while cleaning");
        goto out;
    }
    double total = swkdd_mesh_area(c, area), kept = total;
    if (swkdd_mesh_components(c, label, &s->components, error) < 0)
        goto out;
    s->components_kept = s->components;
    if (mode == SWKDD_COMPONENTS_LARGEST && s->components > 1) {
        if (keep_largest_component(c, label, s->components, area, &kept, error) < 0)
            goto out;
        s->components_kept = 1;
    }
    s->area = kept;
    s->kept_area_fraction = total > 0.0 ? kept / total : 0.0;
    if (s->kept_area_fraction > 1.0)
        s->kept_area_fraction = 1.0;
    rc = 0;
out:
    free(area);
    free(label);
    return rc;
}

int swkdd_mesh_clean(swkdd_mesh *mesh, swkdd_components mode, swkdd_mesh_stats *stats,
                     swkdd_error *error)
{
    if (!mesh)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "no mesh to clean");
    if ((unsigned)mode > SWKDD_COMPONENTS_GLUED)
        return swkdd_error_set(error, SWKDD_ERR_USAGE, "unknown components mode %d",
                               (int)mode);
    swkdd_mesh_stats local, *s = stats ? stats : &local;
    memset(s, 0, sizeof *s);
    s->vertices_read = mesh->vertices_read;
    s->vertices_in = mesh->nv;
    s->faces_in = mesh->nf;
    if (check_finite(mesh, error) < 0)
        return -1;
    swkdd_mesh c;
    if (drop_bad_faces(mesh, &c, s, error) < 0)
        return -1;
    if (c.nf == 0) {
        free(c.xyz);
        free(c.tri);
        return swkdd_error_set(error, SWKDD_ERR_MESH,
                               "no faces left after cleaning (%zu faces in: %zu degenerate, "
                               "%zu duplicate)",
                               s->faces_in, s->faces_degenerate, s->faces_duplicate);
    }
    if (select_components(&c, mode, s, error) < 0 || fill_surface_stats(&c, s, error) < 0) {
        free(c.xyz);
        free(c.tri);
        return -1;
    }
    free(mesh->xyz);
    free(mesh->tri);
    mesh->xyz = c.xyz;
    mesh->tri = c.tri;
    mesh->nv = c.nv;
    mesh->nf = c.nf;
    return 0;
}
