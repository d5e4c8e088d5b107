/*
 * simplify_mc.c — multiple-choice edge collapse (Wu & Kobbelt 2002) for large meshes.
 *
 * The exact greedy order costs some twenty cost evaluations and a handful of heap
 * operations per collapse, which for a 2-million-vertex CT skull brought to a 30,000
 * vertex budget is most of a minute. Multiple choice draws a few random edges, collapses
 * the cheapest one that is allowed, and keeps no queue at all; Wu & Kobbelt show that
 * with eight candidates the error is close to that of the greedy order. simplify.c runs
 * it only while the mesh is several times larger than the target, so the last steps,
 * which shape the result, are still taken in the exact order. The generator has a fixed
 * seed: the same mesh gives the same result.
 */
#include "simplify_internal.h"

#include <stdlib.h>

#define NONE SIMPLIFY_NONE
/* Candidates per step (Wu & Kobbelt use 6–8). */
#define CHOICES 8
/* Consecutive steps without an allowed collapse after which the phase gives up (the
 * greedy phase then carries on). */
#define GIVE_UP 64
#define SEED 0x9E3779B97F4A7C15ull

static uint64_t next_random(uint64_t *state) /* xorshift64* */
{
    uint64_t x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    return x * 0x2545F4914F6CDD1Dull;
}

/* Once half the faces in the pool are dead, the mesh is compacted (so that the live
 * vertices and faces stay dense in memory) and the pool is all faces again. */
static void refresh_pool(swkdd_simplifier *s)
{
    if (s->pool_n <= 2 * s->faces_alive)
        return;
    swkdd_simplify_compact(s);
    for (uint32_t f = 0; f < s->m->nf; f++)
        s->pool[f] = f;
    s->pool_n = s->m->nf;
}
typedef struct {
    swkdd_collapse c;
    double p[3];
} choice;

/* Draws up to CHOICES collapsible edges into edges (2 vertices each); returns how many.
 * The candidates are the edges of the live faces that follow a random pool position:
 * the pool keeps the face order, and in real meshes consecutive faces are neighbours,
 * so a step touches one region of memory rather than eight (random draws all over a
 * large mesh are cache misses). What their costs need is prefetched as they are drawn. */
static int draw_edges(swkdd_simplifier *s, uint32_t edges[2 * CHOICES])
{
    int n = 0;
    if (s->pool_n == 0)
        return 0;
    size_t i = (size_t)((next_random(&s->random) >> 16) % s->pool_n), seen = 0;
    for (int k = 0; k < CHOICES && seen < s->pool_n; k++) {
        while (seen < s->pool_n && s->dead[s->pool[i]]) {
            i = i + 1 < s->pool_n ? i + 1 : 0;
            seen++;
        }
        if (seen == s->pool_n)
            break;
        uint32_t f = s->pool[i];
        i = i + 1 < s->pool_n ? i + 1 : 0;
        seen++;
        int j = (int)((next_random(&s->random) >> 16) % 3);
        uint32_t a = s->m->tri[3 * f + (uint32_t)j];
        uint32_t b = s->m->tri[3 * f + (uint32_t)(j + 1) % 3];
        if ((s->flag[a] | s->flag[b]) & SIMPLIFY_FROZEN)
            continue;
        SIMPLIFY_PREFETCH(s, a);
        SIMPLIFY_PREFETCH(s, b);
        __builtin_prefetch(&s->head[a]); /* the check walks their corners */
        __builtin_prefetch(&s->head[b]);
        edges[2 * n] = a;
        edges[2 * n + 1] = b;
        n++;
    }
    return n;
}

/* The drawn edges with their costs, sorted cheapest first (stable); returns how many. */
static int draw_choices(swkdd_simplifier *s, choice *out)
{
    uint32_t edges[2 * CHOICES];
    int n = draw_edges(s, edges);
    for (int k = 0; k < n; k++) {
        choice x;
        SIMPLIFY_PREFETCH_CORNERS(s, edges[2 * k]); /* heads asked for when drawn */
        SIMPLIFY_PREFETCH_CORNERS(s, edges[2 * k + 1]);
        swkdd_simplify_evaluate(s, edges[2 * k], edges[2 * k + 1], &x.c, x.p);
        int m = k;
        for (; m > 0 && collapse_less(&x.c, &out[m - 1].c); m--)
            out[m] = out[m - 1];
        out[m] = x;
    }
    return n;
}

int swkdd_simplify_multiple_choice(swkdd_simplifier *s, size_t stop_faces,
                                   size_t stop_vertices)
{
    if (s->faces_alive <= stop_faces || s->vertices_alive <= stop_vertices)
        return 0;
    s->pool = swkdd_alloc_array(s->m->nf + 1, sizeof *s->pool);
    if (!s->pool)
        return -1;
    s->pool_n = 0;
    for (uint32_t f = 0; f < s->m->nf; f++)
        if (!s->dead[f])
            s->pool[s->pool_n++] = f;
    s->random = SEED;
    int idle = 0;
    while (s->faces_alive > stop_faces && s->vertices_alive > stop_vertices && idle < GIVE_UP) {
        choice c[CHOICES];
        int n = draw_choices(s, c), done = 0;
        for (int i = 0; i < n && !done; i++) {
            if (i > 0 && c[i].c.a == c[i - 1].c.a && c[i].c.b == c[i - 1].c.b)
                continue; /* the same edge drawn twice */
            uint32_t opp[2];
            if (swkdd_simplify_collapse_allowed(s, &c[i].c, c[i].p, opp)) {
                swkdd_simplify_merge(s, c[i].c.a, c[i].c.b, c[i].p, opp);
                done = 1;
            }
        }
        idle = done ? 0 : idle + 1;
        refresh_pool(s);
    }
    free(s->pool);
    s->pool = NULL;
    return 0;
}
