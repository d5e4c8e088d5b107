/*
 * simplify_internal.h — the state of one simplification, shared by core/simplify.c (the
 * collapse loop) and core/simplify_check.c (whether a collapse keeps the surface valid).
 *
 * Every vertex keeps a singly linked list of its corners (corner 3 f + i), so merging
 * two vertices is a splice; faces are marked dead rather than removed, and lists drop
 * dead corners when they are next pruned.
 */
#ifndef SWKDD_SIMPLIFY_INTERNAL_H
#define SWKDD_SIMPLIFY_INTERNAL_H

#include "collapse_heap.h"
#include "internal.h"
#include "quadric.h"

#define SIMPLIFY_NONE UINT32_MAX
/* Vertices with more faces than this are frozen: every collapse next to such a hub would
 * cost a walk of all its faces, and a hostile fan of a million triangles would take
 * hours. Real meshes have valences near 6. */
#define SIMPLIFY_MAX_VALENCE 256

enum { SIMPLIFY_ALIVE = 1, SIMPLIFY_BOUNDARY = 2, SIMPLIFY_FROZEN = 4 };

typedef struct {
    uint32_t *v;
    size_t cap;
} simplify_ring;

typedef struct {
    swkdd_mesh *m;
    swkdd_quadric *q;
    uint32_t *head, *next;      /* corner lists: head[v], next[corner] */
    uint32_t *version, *mark;   /* mark: scratch stamps for neighbour sets */
    uint32_t stamp;
    unsigned char *flag, *dead; /* per vertex, per face */
    swkdd_collapse *best;       /* per vertex: its cheapest edge (a = NONE: none) */
    simplify_ring ring, around; /* scratch: the neighbours of one vertex */
    uint32_t *pool;             /* multiple choice: faces to draw from */
    size_t pool_n;
    uint64_t random;            /* multiple choice: generator state */
    swkdd_collapse_heap heap;
    double cost_scale;          /* brings typical costs near 1, well inside float range */
    size_t faces_alive, vertices_alive;
} swkdd_simplifier;

#define FOR_CORNERS(s, v, c) \
    for (uint32_t c = (s)->head[v]; c != SIMPLIFY_NONE; c = (s)->next[c])

/* A fresh stamp for s->mark; before the counter could wrap, the marks are cleared so no
 * old mark can pass for a new one. At least one more ++s->stamp is safe after it. */
static inline uint32_t simplify_stamp(swkdd_simplifier *s)
{
    if (s->stamp >= UINT32_MAX - 4) {
        for (size_t v = 0; v < s->m->nv; v++)
            s->mark[v] = 0;
        s->stamp = 0;
    }
    return ++s->stamp;
}

static inline const double *simplify_pos(const swkdd_simplifier *s, uint32_t v)
{
    return s->m->xyz + 3 * (size_t)v;
}

static inline int simplify_face_has(const swkdd_simplifier *s, uint32_t f, uint32_t v)
{
    const uint32_t *t = s->m->tri + 3 * (size_t)f;
    return t[0] == v || t[1] == v || t[2] == v;
}

/* Asks for what swkdd_simplify_evaluate reads of v (its quadric spans two cache lines),
 * so that the misses of several candidate edges overlap instead of queueing. A macro:
 * GCC takes a function that only prefetches for one without effects and drops its
 * calls before inlining them. */
#define SIMPLIFY_PREFETCH(s, v)                                                \
    do {                                                                       \
        const char *pf_q = (const char *)&(s)->q[v];                           \
        __builtin_prefetch(pf_q);                                              \
        __builtin_prefetch(pf_q + sizeof(swkdd_quadric) - 1);                  \
        __builtin_prefetch((s)->m->xyz + 3 * (size_t)(v));                     \
        __builtin_prefetch(&(s)->version[v]);                                  \
    } while (0)

/* Asks for the first corner of v's list (it reads head[v], which is best asked for
 * earlier): a walk of the list starts there, and a vertex's faces mostly lie near each
 * other in memory. A macro for the same reason as SIMPLIFY_PREFETCH. */
#define SIMPLIFY_PREFETCH_CORNERS(s, v)                                        \
    do {                                                                       \
        uint32_t pf_c = (s)->head[v];                                          \
        if (pf_c != SIMPLIFY_NONE) {                                           \
            __builtin_prefetch(&(s)->next[pf_c]);                              \
            __builtin_prefetch(&(s)->m->tri[pf_c - pf_c % 3]);                 \
            __builtin_prefetch(&(s)->dead[pf_c / 3]);                          \
        }                                                                      \
    } while (0)

/* The corner's two other vertices, in the face's order. */
static inline void simplify_others(const swkdd_simplifier *s, uint32_t c, uint32_t *x,
                                   uint32_t *y)
{
    const uint32_t *t = s->m->tri + (c - c % 3);
    *x = t[(c % 3 + 1) % 3];
    *y = t[(c % 3 + 2) % 3];
}

/* Cost of collapsing edge (a, b) and (into p) where the merged vertex goes: the summed
 * quadrics at their minimiser if well conditioned and near the edge, else at the best
 * point of the edge. The same from either end, bit for bit. */
void swkdd_simplify_evaluate(const swkdd_simplifier *s, uint32_t a, uint32_t b,
                             swkdd_collapse *c, double p[3]);

/* Merges b into a at p: faces on the edge die, b's corners join a's list, quadrics add.
 * opp: the vertices opposite the edge, as swkdd_simplify_collapse_allowed found them. */
void swkdd_simplify_merge(swkdd_simplifier *s, uint32_t a, uint32_t b, const double p[3],
                          const uint32_t opp[2]);

/* Renumbers the live vertices and faces densely, in their order, carrying quadrics and
 * flags along and rebuilding the corner lists, so that the arrays a phase walks stay
 * dense (cache). Resets versions and best edges: no queue may be pending. */
void swkdd_simplify_compact(swkdd_simplifier *s);

/* Greedy collapses (simplify_greedy.c) until at most target_faces faces or
 * target_vertices vertices are left, or none is allowed. -1 on OOM. */
int swkdd_simplify_greedy(swkdd_simplifier *s, size_t target_faces, size_t target_vertices);

/* Multiple-choice collapses (simplify_mc.c) down to stop_faces faces or stop_vertices
 * vertices; does nothing on meshes already that small. -1 on OOM. */
int swkdd_simplify_multiple_choice(swkdd_simplifier *s, size_t stop_faces,
                                   size_t stop_vertices);

/* Live faces around a that contain `with`; up to two opposite vertices go to opp. */
int swkdd_simplify_shared_faces(const swkdd_simplifier *s, uint32_t a, uint32_t with,
                                uint32_t opp[2]);

/* Whether collapsing edge (c->a, c->b) to position p keeps the surface a valid one:
 * link condition, no normal turned by ~90 degrees or more, no degenerate or much worse
 * triangle. If so, opp holds the vertices opposite the edge (NONE for a missing one),
 * which the merge needs: the walk that found them is not repeated there. */
int swkdd_simplify_collapse_allowed(swkdd_simplifier *s, const swkdd_collapse *c,
                                    const double p[3], uint32_t opp[2]);

#endif
