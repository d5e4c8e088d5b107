/*
 * collapse_heap.h — the priority queue of edge collapses for core/simplify.c.
 *
 * Simplifying a million-face skull pushes and pops some ten million entries, most of
 * them outdated (lazy invalidation), and the time goes into cache misses while sifting.
 * So the entries are 16 bytes and the heap is 4-ary with the array offset such that the
 * four children of a node fill exactly one 64-byte cache line: one miss per level.
 * Order: cost, then vertex a, then vertex b (deterministic). Header only.
 */
#ifndef SWKDD_COLLAPSE_HEAP_H
#define SWKDD_COLLAPSE_HEAP_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    float cost;       /* scaled error: only its order matters */
    uint32_t a, b;    /* a < b; a is the vertex that stays */
    uint16_t va, vb;  /* low bits of the vertex versions when the entry was made */
} swkdd_collapse;

typedef struct {
    void *mem;
    swkdd_collapse *h; /* mem + 3 entries: children of i at 4i+1..4i+4, one cache line */
    size_t n, cap;
} swkdd_collapse_heap;

#define COLLAPSE_PARENT(i) (((i) - 1) / 4)
#define COLLAPSE_CHILD(i) (4 * (i) + 1)

/* Without branches: the order of heap entries is data, so branches on it mispredict.
 * Costs are never NaN (see swkdd_simplify_evaluate), so this is a total order. */
static inline int collapse_less(const swkdd_collapse *x, const swkdd_collapse *y)
{
    int by_a = (x->a < y->a) | ((x->a == y->a) & (x->b < y->b));
    return (x->cost < y->cost) | ((x->cost == y->cost) & by_a);
}

/* Room for cap entries; 0 or -1 on OOM (the old contents are kept). */
static inline int collapse_heap_reserve(swkdd_collapse_heap *q, size_t cap)
{
    if (cap <= q->cap)
        return 0;
    if (cap > (SIZE_MAX - 64) / sizeof(swkdd_collapse) - 4)
        return -1;
    size_t bytes = ((cap + 4) * sizeof(swkdd_collapse) + 63) / 64 * 64;
    void *mem = aligned_alloc(64, bytes);
    if (!mem)
        return -1;
    swkdd_collapse *h = (swkdd_collapse *)mem + 3;
    if (q->n)
        memcpy(h, q->h, q->n * sizeof *h);
    free(q->mem);
    q->mem = mem;
    q->h = h;
    q->cap = cap;
    return 0;
}

static inline void collapse_heap_free(swkdd_collapse_heap *q)
{
    free(q->mem);
    memset(q, 0, sizeof *q);
}

/* The first of the smallest children of i. With all four present it is a tournament
 * (ties keep the earlier index, as the scan does) whose selects compile to cmov, and
 * the grandchildren's lines are fetched meanwhile: the next level is one of them. */
static inline size_t collapse_smallest_child(const swkdd_collapse *h, size_t n, size_t i)
{
    size_t c = COLLAPSE_CHILD(i);
    if (c + 4 <= n) {
        for (size_t k = 0; k < 4; k++)
            __builtin_prefetch(&h[COLLAPSE_CHILD(c + k)]);
        size_t x = c + (size_t)collapse_less(&h[c + 1], &h[c]);
        size_t y = c + 2 + (size_t)collapse_less(&h[c + 3], &h[c + 2]);
        return collapse_less(&h[y], &h[x]) ? y : x;
    }
    size_t best = c;
    for (size_t k = c + 1; k < n; k++)
        if (collapse_less(&h[k], &h[best]))
            best = k;
    return best;
}

static inline void collapse_sift_down(swkdd_collapse *h, size_t n, size_t i)
{
    swkdd_collapse x = h[i];
    while (COLLAPSE_CHILD(i) < n) {
        size_t c = collapse_smallest_child(h, n, i);
        if (!collapse_less(&h[c], &x))
            break;
        h[i] = h[c];
        i = c;
    }
    h[i] = x;
}

static inline void collapse_sift_up(swkdd_collapse *h, size_t i, swkdd_collapse x)
{
    while (i > 0 && collapse_less(&x, &h[COLLAPSE_PARENT(i)])) {
        h[i] = h[COLLAPSE_PARENT(i)];
        i = COLLAPSE_PARENT(i);
    }
    h[i] = x;
}

/* Restores the heap order of h[0..n) in linear time. */
static inline void collapse_heapify(swkdd_collapse_heap *q)
{
    for (size_t i = q->n / 4 + 1; i-- > 0;)
        collapse_sift_down(q->h, q->n, i);
}

static inline int collapse_heap_push(swkdd_collapse_heap *q, const swkdd_collapse *x)
{
    if (q->n == q->cap && collapse_heap_reserve(q, q->cap ? 2 * q->cap : 1024) < 0)
        return -1;
    collapse_sift_up(q->h, q->n++, *x);
    return 0;
}

/* Floyd's pop: the hole at the root sinks to a leaf along the smaller children and the
 * last entry climbs back from there (it usually belongs near the bottom anyway). */
static inline swkdd_collapse collapse_heap_pop(swkdd_collapse_heap *q)
{
    swkdd_collapse *h = q->h, top = h[0];
    size_t n = --q->n, i = 0;
    if (n == 0)
        return top;
    while (COLLAPSE_CHILD(i) < n) {
        size_t c = collapse_smallest_child(h, n, i);
        h[i] = h[c];
        i = c;
    }
    collapse_sift_up(h, i, h[n]);
    return top;
}

#endif
