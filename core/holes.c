/*
 * holes.c — capping the open borders of a mesh before its spectrum is taken
 * (params.holes = capped; docs/method.md "Capped holes").
 *
 * A skull with a part cut away, a fragment, or pieces split off with open fracture faces
 * has long open borders, and the Laplacian's natural (Neumann) boundary condition makes
 * its spectrum that of another shape: the border itself carries a term of the eigenvalue
 * asymptotics (Weyl's second term, proportional to the border's length). Closing each
 * border with a cap of about the mesh's own resolution removes that term and leaves the
 * shape of what is there.
 *
 * Each boundary loop p_0 .. p_{n-1} (walked in the direction its faces give it, turning
 * about each vertex through the fan the loop arrives in: walk_loop) gets a cone towards c,
 * the arc-length centroid of the loop: R = round(rho / h) rings,
 * rho the loop's mean distance from c, h its mean edge length; ring k (t = k / R) holds
 * max(3, round(n (1 - t))) points spread by arc length along the loop and pulled towards c
 * by t, so the cap's triangles are about h wide everywhere (wider where that would take
 * more than half of what is left of a budget of the mesh's own vertex count: caps can at
 * most double a mesh, whatever its borders); consecutive rings are zipped
 * by arc-length parameter and the last ring is fanned to c. The cone only lays the cap's
 * vertices out: cap_fill.c then bends every cap into the thin-plate fill of its hole. The
 * cap's faces run against the loop, so a consistently oriented mesh stays so.
 *
 * A loop pinched at a vertex, where two fans of faces meet (a plane cut through a thin
 * wall leaves them, and a segmentation's fracture border has them), is capped like any
 * other: it passes that vertex once per fan. Format 5 left such a loop open, and a quarter
 * cut away then kept its whole open border. A loop whose walk reaches a non-manifold edge
 * (more than two faces) is left open: there the loop is not well defined. So are seams:
 * loops at least half of whose vertices the glue has bridged to another piece (a fracture
 * with its counterpart lying beside it, glue.c), which the bridges already close. Only
 * vertices and faces are added, after the mesh's own, which the caps do not move, so the
 * bridges' vertex numbers stay valid.
 */
#include "topology.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_RINGS = 4096 };

typedef struct {
    double *xyz;
    size_t nv, cap_v;
    uint32_t *tri;
    size_t nf, cap_f;
} grow_mesh;

/* array with room for one more item of `size` bytes (count used, *cap held; doubled when
 * full), or NULL with array untouched when it cannot grow. */
static void *reserve_one(void *array, size_t count, size_t *cap, size_t size)
{
    if (count < *cap)
        return array;
    size_t c = *cap * 2 + 64;
    void *a = realloc(array, c * size);
    if (a)
        *cap = c;
    return a;
}

static int grow_vertex(grow_mesh *g, const double p[3], uint32_t *id)
{
    double *x = reserve_one(g->xyz, g->nv, &g->cap_v, 3 * sizeof *x);
    if (!x)
        return -1;
    g->xyz = x;
    memcpy(x + 3 * g->nv, p, 3 * sizeof *p);
    *id = (uint32_t)g->nv++;
    return 0;
}

static int grow_face(grow_mesh *g, uint32_t a, uint32_t b, uint32_t c)
{
    uint32_t *t = reserve_one(g->tri, g->nf, &g->cap_f, 3 * sizeof *t);
    if (!t)
        return -1;
    g->tri = t;
    uint32_t *f = t + 3 * g->nf++;
    f[0] = a, f[1] = b, f[2] = c;
    return 0;
}

/* The point at arc-length parameter u in [0, 1) of the loop (s: cumulative lengths, s[n]
 * the total), found from *seg onwards (u only grows along a ring). */
static void loop_point(const double *xyz, const uint32_t *loop, size_t n, const double *s,
                       double u, size_t *seg, double out[3])
{
    double target = u * s[n];
    while (*seg + 1 < n && s[*seg + 1] <= target)
        (*seg)++;
    const double *a = xyz + 3 * (size_t)loop[*seg], *b = xyz + 3 * (size_t)loop[(*seg + 1) % n];
    double len = s[*seg + 1] - s[*seg], w = len > 0 ? (target - s[*seg]) / len : 0.0;
    for (int d = 0; d < 3; d++)
        out[d] = a[d] + w * (b[d] - a[d]);
}

/* Zips ring A (ids a, parameters ua, na points) to the inner ring B: na + nb triangles,
 * each step advancing the ring whose next point comes first by parameter. */
static int zip_rings(grow_mesh *g, const uint32_t *a, const double *ua, size_t na,
                     const uint32_t *b, const double *ub, size_t nb)
{
    size_t i = 0, j = 0;
    while (i < na || j < nb) {
        double next_a = i + 1 < na ? ua[i + 1] : 1.0, next_b = j + 1 < nb ? ub[j + 1] : 1.0;
        int rc;
        if (i < na && (j == nb || next_a <= next_b)) {
            rc = grow_face(g, a[(i + 1) % na], a[i], b[j % nb]);
            i++;
        } else {
            rc = grow_face(g, a[i % na], b[j], b[(j + 1) % nb]);
            j++;
        }
        if (rc < 0)
            return -1;
    }
    return 0;
}

/* Caps one loop (n >= 3 vertex ids in border order) with at most about `allow` new
 * vertices. work: 3 n + 1 doubles and 2 n ids. */
static int cap_loop(grow_mesh *g, const uint32_t *loop, size_t n, double allow, double *s,
                    double *ua, double *ub, uint32_t *ring_a, uint32_t *ring_b)
{
    double c[3] = {0, 0, 0};
    s[0] = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double *p = g->xyz + 3 * (size_t)loop[i], *q = g->xyz + 3 * (size_t)loop[(i + 1) % n];
        double len = swkdd_dist3(p, q);
        s[i + 1] = s[i] + len;
        for (int d = 0; d < 3; d++)
            c[d] += 0.5 * len * (p[d] + q[d]);
    }
    if (!(s[n] > 0.0))
        return 0;
    for (int d = 0; d < 3; d++)
        c[d] /= s[n];
    double rho = 0.0;
    for (size_t i = 0; i < n; i++)
        rho += swkdd_dist3(g->xyz + 3 * (size_t)loop[i], c) / (double)n;
    /* At the rim's spacing h the cap takes about n R / 2 = n rho / 2h vertices; a wider
     * spacing f h (f >= 1, fewer rings of fewer points) keeps it within allow. */
    double h = s[n] / (double)n, f = sqrt((double)n * rho / (2.0 * h * fmax(allow, 1.0)));
    f = f > 1.0 ? f : 1.0;
    double r = rho / (f * h);
    int rings = r < 1.0 ? 1 : r > MAX_RINGS ? MAX_RINGS : (int)lround(r);
    size_t na = n;
    for (size_t i = 0; i < n; i++) {
        ring_a[i] = loop[i];
        ua[i] = s[i] / s[n];
    }
    for (int k = 1; k < rings; k++) {
        double t = (double)k / rings;
        size_t nb = (size_t)lround((double)n / f * (1.0 - t)), seg = 0;
        nb = nb < 3 ? 3 : nb;
        for (size_t j = 0; j < nb; j++) {
            double p[3];
            ub[j] = (double)j / (double)nb;
            loop_point(g->xyz, loop, n, s, ub[j], &seg, p);
            for (int d = 0; d < 3; d++)
                p[d] += t * (c[d] - p[d]);
            if (grow_vertex(g, p, &ring_b[j]) < 0)
                return -1;
        }
        if (zip_rings(g, ring_a, ua, na, ring_b, ub, nb) < 0)
            return -1;
        memcpy(ring_a, ring_b, nb * sizeof *ring_a);
        memcpy(ua, ub, nb * sizeof *ua);
        na = nb;
    }
    uint32_t centre;
    if (grow_vertex(g, c, &centre) < 0)
        return -1;
    for (size_t i = 0; i < na; i++)
        if (grow_face(g, ring_a[(i + 1) % na], ring_a[i], centre) < 0)
            return -1;
    return 1;
}

/* The loop through border edge e0, in the direction of its half-edge: its vertex ids in
 * border order (at most `most`), turning about each vertex through the fan the loop
 * arrives in (swkdd_border_after). So a loop pinched at a vertex, where two fans meet as a
 * plane cut through a thin wall leaves them, is walked like any other and passes that
 * vertex once per fan. Marks its edges in seen. Its length, or 0 when the walk meets a
 * non-manifold edge (there the loop is not well defined), runs into another loop, or
 * closes with fewer than 3. */
static size_t walk_loop(const swkdd_mesh *m, const swkdd_edges *e, uint8_t *seen,
                        uint32_t e0, uint32_t *loop, size_t most)
{
    uint32_t h = e->he[e->edge_start[e0]], x = swkdd_he_to(m, h), edge = e0;
    size_t n = 0;
    seen[e0] = 1;
    loop[n++] = swkdd_he_from(m, h);
    for (;;) {
        uint32_t next = swkdd_border_after(m, e, edge, x);
        if (next == e0)
            return n >= 3 ? n : 0;
        if (next == UINT32_MAX || seen[next] || n == most)
            return 0;
        seen[next] = 1;
        loop[n++] = x;
        edge = next;
        x = e->edge_v[2 * edge] == x ? e->edge_v[2 * edge + 1] : e->edge_v[2 * edge];
    }
}

/* Every loop to cap, walked (walk_loop), the seams left out: loops that the glue's bridges
 * join to another piece at half their vertices or more. Loop i is ids[start[i] ..
 * start[i + 1]); ids has room for nb (the border edges), start for nb / 3 + 1 loops. Their
 * count, or -1 when out of memory. */
static long find_loops(const swkdd_mesh *m, const swkdd_edges *e, const swkdd_bridges *seams,
                       size_t nb, uint32_t *ids, size_t *start)
{
    uint8_t *seen = swkdd_calloc_array(e->ne ? e->ne : 1, 1);
    uint8_t *seam = swkdd_calloc_array(m->nv ? m->nv : 1, 1);
    long count = -1;
    if (seen && seam) {
        for (long b = 0; seams && b < seams->count; b++)
            seam[seams->pairs[2 * b]] = seam[seams->pairs[2 * b + 1]] = 1;
        count = 0;
        start[0] = 0;
        for (uint32_t edge = 0; edge < e->ne; edge++) {
            if (swkdd_edge_faces(e, edge) != 1 || seen[edge])
                continue;
            size_t first = start[count], n = walk_loop(m, e, seen, edge, ids + first, nb - first);
            size_t on_seam = 0;
            for (size_t i = 0; i < n; i++)
                on_seam += seam[ids[first + i]];
            if (n > 0 && 2 * on_seam < n)
                start[++count] = first + n;
        }
    }
    free(seen);
    free(seam);
    return count;
}

int swkdd_mesh_cap_holes(swkdd_mesh *m, const swkdd_bridges *seams, size_t *capped,
                         swkdd_error *error)
{
    swkdd_edges e;
    if (swkdd_edges_build(m, &e, error) < 0)
        return -1;
    size_t nv0 = m->nv, nb = 0; /* nb: border edges, the most the loops hold */
    for (size_t edge = 0; edge < e.ne; edge++)
        nb += swkdd_edge_faces(&e, edge) == 1;
    uint32_t *ids = swkdd_alloc_array(3 * (nb + 1), sizeof *ids);
    uint32_t *ring = ids ? ids + nb + 1 : NULL; /* the cap's rings, after the loops */
    size_t *start = swkdd_alloc_array(nb / 3 + 2, sizeof *start);
    double *work = swkdd_alloc_array(3 * (nb + 1), sizeof *work);
    long loops = ids && start && work ? find_loops(m, &e, seams, nb, ids, start) : -1;
    swkdd_edges_free(&e);
    grow_mesh g = {m->xyz, m->nv, m->nv, m->tri, m->nf, m->nf};
    size_t closed = 0;
    int rc = loops < 0 ? -1 : 0;
    for (long i = 0; rc == 0 && i < loops; i++) {
        size_t n = start[i + 1] - start[i];
        /* s: n + 1, ua and ub: n each; the rings' ids n each. A cap may take half of what
         * is left of a budget of the mesh's own vertex count. */
        double allow = 0.5 * ((double)nv0 - (double)(g.nv - nv0));
        int r = cap_loop(&g, ids + start[i], n, allow, work, work + n + 1, work + 2 * n + 1,
                         ring, ring + n);
        if (r < 0)
            rc = -1;
        closed += r > 0;
    }
    if (capped)
        *capped = closed;
    m->xyz = g.xyz, m->nv = g.nv, m->tri = g.tri, m->nf = g.nf;
    free(ids);
    free(start);
    free(work);
    if (rc < 0)
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory capping holes");
    return closed ? swkdd_mesh_fill_caps(m, nv0, error) : 0;
}
