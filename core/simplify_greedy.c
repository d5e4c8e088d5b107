/*
 * simplify_greedy.c — the exact greedy order of Garland & Heckbert: cheapest edge first.
 *
 * The queue is a heap holding, for each vertex, its cheapest edge, with the version
 * counters of both ends (lazy invalidation: an entry whose vertex has changed since is
 * skipped when it comes up). One entry per vertex rather than per edge makes the heap a
 * third as large and most collapses push only a few entries; the order is still
 * cheapest edge first, because the cheapest edge is the cheapest of its endpoints. When
 * a vertex's cheapest edge is refused, its next one (in the same order) takes its place;
 * a vertex with none left waits until a neighbour's collapse changes its surroundings.
 * Ties go by vertex index, so the result is deterministic.
 */
#include "simplify_internal.h"

#include <stdlib.h>
#include <string.h>

#define NONE SIMPLIFY_NONE

static int is_current(const swkdd_simplifier *s, const swkdd_collapse *c)
{
    unsigned char fa = s->flag[c->a], fb = s->flag[c->b];
    return (fa & SIMPLIFY_ALIVE) && (fb & SIMPLIFY_ALIVE) && !((fa | fb) & SIMPLIFY_FROZEN) &&
           (uint16_t)s->version[c->a] == c->va && (uint16_t)s->version[c->b] == c->vb;
}

/* Collects the distinct collapsible neighbours of v into the growable list r; returns
 * how many, or (size_t)-1 on OOM. */
static size_t ring_of(swkdd_simplifier *s, uint32_t v, simplify_ring *r)
{
    uint32_t stamp = simplify_stamp(s);
    size_t n = 0;
    FOR_CORNERS(s, v, c) {
        if (s->dead[c / 3])
            continue;
        uint32_t xy[2];
        simplify_others(s, c, &xy[0], &xy[1]);
        for (int j = 0; j < 2; j++) {
            uint32_t w = xy[j];
            if (s->mark[w] == stamp || (s->flag[w] & SIMPLIFY_FROZEN))
                continue;
            s->mark[w] = stamp;
            if (n == r->cap) {
                size_t cap = 2 * r->cap + 16;
                uint32_t *grown = swkdd_alloc_array(cap, sizeof *grown);
                if (!grown)
                    return (size_t)-1;
                if (n)
                    memcpy(grown, r->v, n * sizeof *grown);
                free(r->v);
                r->v = grown;
                r->cap = cap;
            }
            SIMPLIFY_PREFETCH(s, w); /* its edge to v is evaluated next */
            r->v[n++] = w;
        }
    }
    return n;
}

static int has_edges(const swkdd_simplifier *s, uint32_t v)
{
    return (s->flag[v] & SIMPLIFY_ALIVE) && !(s->flag[v] & SIMPLIFY_FROZEN);
}

static void keep_cheaper(swkdd_collapse *best, const swkdd_collapse *c)
{
    if (best->a == NONE || collapse_less(c, best))
        *best = *c;
}

/* Sets best[v] to v's cheapest edge ordered after `after` (NULL: any) and queues it;
 * best[v].a = NONE when there is none. known (or NULL) is one of v's edges evaluated
 * just before, in the same state: it is not evaluated again. */
static int refresh_best(swkdd_simplifier *s, uint32_t v, const swkdd_collapse *after,
                        const swkdd_collapse *known)
{
    swkdd_collapse *best = &s->best[v];
    best->a = NONE;
    if (s->flag[v] & SIMPLIFY_FROZEN) /* frozen by a merge that made it a hub */
        return 0;
    size_t n = ring_of(s, v, &s->ring);
    if (n == (size_t)-1)
        return -1;
    uint32_t known_w = !known ? NONE : known->a == v ? known->b : known->a;
    for (size_t k = 0; k < n; k++) {
        swkdd_collapse c;
        double p[3];
        if (s->ring.v[k] == known_w)
            c = *known;
        else
            swkdd_simplify_evaluate(s, v, s->ring.v[k], &c, p);
        if (after && !collapse_less(after, &c))
            continue;
        keep_cheaper(best, &c);
    }
    return best->a == NONE ? 0 : collapse_heap_push(&s->heap, best);
}

static uint32_t best_partner(const swkdd_simplifier *s, uint32_t v)
{
    const swkdd_collapse *b = &s->best[v];
    return b->a == NONE ? NONE : b->a == v ? b->b : b->a;
}

/* After a and b merged into a: a's best edge is new, and so is that of every neighbour
 * whose best edge went to a or b; the others only need to hear about their edge to a. */
static int update_around(swkdd_simplifier *s, uint32_t a, uint32_t b)
{
    size_t n = ring_of(s, a, &s->around);
    if (n == (size_t)-1)
        return -1;
    int hub = (s->flag[a] & SIMPLIFY_FROZEN) != 0; /* the merge made a a hub: no edges */
    swkdd_collapse *best_a = &s->best[a];
    best_a->a = NONE;
    for (size_t k = 0; k < n; k++) { /* read for each below, and heads for refreshes */
        __builtin_prefetch(&s->best[s->around.v[k]]);
        __builtin_prefetch(&s->head[s->around.v[k]]);
    }
    for (size_t k = 0; k < n; k++) {
        uint32_t w = s->around.v[k], partner = best_partner(s, w);
        swkdd_collapse c;
        double p[3];
        if (!hub) {
            swkdd_simplify_evaluate(s, a, w, &c, p);
            keep_cheaper(best_a, &c);
        }
        if (partner == NONE || partner == a || partner == b) {
            if (refresh_best(s, w, NULL, hub ? NULL : &c) < 0)
                return -1;
        } else if (!hub && collapse_less(&c, &s->best[w])) {
            s->best[w] = c;
            if (collapse_heap_push(&s->heap, &c) < 0)
                return -1;
        }
    }
    return best_a->a == NONE ? 0 : collapse_heap_push(&s->heap, best_a);
}

/* A refused collapse: the ends whose best edge it was move on to their next one. */
static int refused(swkdd_simplifier *s, const swkdd_collapse *c)
{
    uint32_t ends[2] = {c->a, c->b};
    for (int j = 0; j < 2; j++) {
        const swkdd_collapse *b = &s->best[ends[j]];
        if (b->a == c->a && b->b == c->b && b->va == c->va && b->vb == c->vb &&
            refresh_best(s, ends[j], c, NULL) < 0)
            return -1;
    }
    return 0;
}

/* Every vertex's cheapest edge, into the heap, in vertex order. Each edge is evaluated
 * once, from its lower end, for both ends (the cost is the same from either, bit for
 * bit, and a minimum does not depend on the order it is taken in). */
static int start_queue(swkdd_simplifier *s)
{
    s->heap.n = 0;
    if (collapse_heap_reserve(&s->heap, s->vertices_alive + 1) < 0)
        return -1;
    for (uint32_t v = 0; v < s->m->nv; v++)
        s->best[v].a = NONE;
    for (uint32_t v = 0; v < s->m->nv; v++) {
        if (!has_edges(s, v))
            continue;
        size_t n = ring_of(s, v, &s->ring);
        if (n == (size_t)-1)
            return -1;
        for (size_t k = 0; k < n; k++) {
            uint32_t w = s->ring.v[k];
            if (w < v && has_edges(s, w))
                continue; /* done from w */
            swkdd_collapse c;
            double p[3];
            swkdd_simplify_evaluate(s, v, w, &c, p);
            keep_cheaper(&s->best[v], &c);
            if (has_edges(s, w))
                keep_cheaper(&s->best[w], &c);
        }
    }
    for (uint32_t v = 0; v < s->m->nv; v++)
        if (s->best[v].a != NONE && collapse_heap_push(&s->heap, &s->best[v]) < 0)
            return -1;
    return 0;
}

int swkdd_simplify_greedy(swkdd_simplifier *s, size_t target_faces, size_t target_vertices)
{
    if (s->faces_alive <= target_faces || s->vertices_alive <= target_vertices)
        return 0;
    if (start_queue(s) < 0)
        return -1;
    int rc = 0;
    while (rc == 0 && s->faces_alive > target_faces && s->vertices_alive > target_vertices &&
           s->heap.n > 0) {
        swkdd_collapse c = collapse_heap_pop(&s->heap);
        if (s->heap.n > 0) { /* the next entry's check, while this one is handled */
            __builtin_prefetch(&s->flag[s->heap.h[0].a]);
            __builtin_prefetch(&s->flag[s->heap.h[0].b]);
            __builtin_prefetch(&s->version[s->heap.h[0].a]);
            __builtin_prefetch(&s->version[s->heap.h[0].b]);
        }
        if (!is_current(s, &c))
            continue;
        double p[3];
        uint32_t opp[2];
        SIMPLIFY_PREFETCH_CORNERS(s, c.a); /* for the check, while the cost is computed */
        SIMPLIFY_PREFETCH_CORNERS(s, c.b);
        swkdd_simplify_evaluate(s, c.a, c.b, &c, p); /* same vertices, versions: same cost */
        if (!swkdd_simplify_collapse_allowed(s, &c, p, opp)) {
            rc = refused(s, &c);
        } else {
            swkdd_simplify_merge(s, c.a, c.b, p, opp);
            rc = update_around(s, c.a, c.b);
        }
    }
    return rc;
}
