/*
 * topology.h — edge table and combinatorial statistics of a triangle mesh (core-internal).
 *
 * Cleaning reports components, boundary loops and non-manifold elements; simplification
 * needs boundary edges and must leave non-manifold places alone. Both get them from here.
 * Everything is linear-time (counting sorts, union-find), deterministic and allocation-
 * checked; nothing here modifies the mesh.
 */
#ifndef SWKDD_TOPOLOGY_H
#define SWKDD_TOPOLOGY_H

#include "internal.h"

/* Half-edge h = 3 f + i is side i of face f, from corner i to corner (i + 1) % 3. Edges
 * are the distinct unordered vertex pairs, numbered in (lo, hi) order. Sides whose two
 * corners are the same vertex belong to no edge (he_edge = UINT32_MAX). */
typedef struct {
    size_t ne;
    uint32_t *edge_v;     /* 2 ne: lo < hi */
    uint32_t *edge_start; /* ne + 1: half-edges of edge e are he[edge_start[e] .. [e+1]) */
    uint32_t *he;         /* grouped by edge, ascending within an edge */
    uint32_t *he_edge;    /* 3 nf: the edge of half-edge h */
} swkdd_edges;

int swkdd_edges_build(const swkdd_mesh *mesh, swkdd_edges *edges, swkdd_error *error);
void swkdd_edges_free(swkdd_edges *edges);

static inline uint32_t swkdd_edge_faces(const swkdd_edges *e, size_t edge)
{
    return e->edge_start[edge + 1] - e->edge_start[edge];
}

/* Vertex endpoints of half-edge h in the face's orientation. */
static inline uint32_t swkdd_he_from(const swkdd_mesh *m, uint32_t h) { return m->tri[h]; }
static inline uint32_t swkdd_he_to(const swkdd_mesh *m, uint32_t h)
{
    return m->tri[h - h % 3 + (h % 3 + 1) % 3];
}

/* Connected components through shared vertices. label[v] (nv entries) gets the component
 * of v, numbered in order of each component's smallest vertex index; vertices used by no
 * face get UINT32_MAX. *count receives the number of components. */
int swkdd_mesh_components(const swkdd_mesh *mesh, uint32_t *label, size_t *count,
                          swkdd_error *error);

/* Fans per vertex (nv entries): the number of groups its incident faces fall into when
 * faces sharing an edge at the vertex are joined (0 for unused vertices, 1 for a
 * manifold vertex, > 1 for a bow-tie or pinched vertex). */
int swkdd_vertex_fans(const swkdd_mesh *mesh, const swkdd_edges *edges, uint32_t *fans,
                      swkdd_error *error);

/* The boundary edge that follows boundary edge `edge` at its end x: the one reached by
 * turning about x from the edge's face through edges of two faces (so at a pinched
 * vertex, the one in the same fan); UINT32_MAX where the fan ends at a non-manifold edge. */
uint32_t swkdd_border_after(const swkdd_mesh *mesh, const swkdd_edges *edges, uint32_t edge,
                            uint32_t x);

/* Loops of boundary edges (edges with exactly one face), walked around each vertex's fan
 * so that loops pinched at a vertex are counted apart. */
int swkdd_boundary_loops(const swkdd_mesh *mesh, const swkdd_edges *edges, size_t *loops,
                         swkdd_error *error);

typedef struct {
    size_t vertices;      /* referenced vertices */
    size_t edges;
    size_t faces;
    size_t boundary_edges;
    size_t boundary_loops;
    double boundary_length;      /* total length of the boundary edges, mesh units */
    size_t nonmanifold_edges;    /* more than two faces */
    size_t nonmanifold_vertices; /* more than one fan */
    size_t components;
    long euler;                  /* vertices - edges + faces */
} swkdd_topology;

/* All of the above at once. */
int swkdd_topology_compute(const swkdd_mesh *mesh, swkdd_topology *topology,
                           swkdd_error *error);

#endif
