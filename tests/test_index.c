/*
 * test_index.c — the in-memory search index against a brute-force reference.
 *
 * Random plausible descriptors (tests/support/synth_descriptor.h), some exactly duplicated so
 * that ties occur; for every variant, several k and filters, the index's answer must be
 * the brute-force ranking (swkdd_vector_distance over comparable vectors, ties by id).
 * Also: replace, remove (the moved last row stays findable), metadata updates; one row
 * as a hit with its rank (skull_index_hit) against the same reference, and without one;
 * and the verification shortlist's interleaving rule (store/shortlist.h).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "index.h"
#include "record.h"
#include "shortlist.h"
#include "synth_descriptor.h"

#define N 3000
#define BINS 64
/* Each row's vertex count, distinct so that a row moved by a removal is caught. */
#define VERTICES(i) ((size_t)(700 + 3 * (i)))

typedef struct {
    char id[SKULL_ID_SIZE];
    double raw[SWKDD_VARIANT_COUNT][BINS];
    int alive;
    const char *sex;
    int tagged;
} row;

static row rows[N];

typedef struct {
    double d;
    const char *id;
} ref;

static int cmp_ref(const void *a, const void *b)
{
    const ref *x = a, *y = b;
    if (x->d != y->d)
        return x->d < y->d ? -1 : 1;
    return strcmp(x->id, y->id);
}

/* Brute force: every live row passing the filter, sorted. */
static int brute(int v, const double *q, const char *sex, int tag_only, double maxd, ref *out)
{
    int n = 0;
    double c[BINS];
    for (int i = 0; i < N; i++) {
        if (!rows[i].alive || (sex && strcmp(rows[i].sex, sex)) || (tag_only && !rows[i].tagged))
            continue;
        index_comparable(v, rows[i].raw[v], BINS, c);
        double d = swkdd_vector_distance(c, q, BINS);
        if (d <= maxd)
            out[n++] = (ref){d, rows[i].id};
    }
    qsort(out, (size_t)n, sizeof *out, cmp_ref);
    return n;
}

static void compare(skull_index *ix, int v, int qi, int k, const char *sex, int tag_only,
                    double maxd, const char *what)
{
    static ref want[N];
    double q[BINS];
    index_comparable(v, rows[qi].raw[v], BINS, q);
    int nw = brute(v, q, sex, tag_only, maxd, want);
    index_hit *hits = calloc((size_t)k, sizeof *hits);
    int n = 0;
    index_filter f;
    index_filter_init(&f);
    f.sex = sex;
    f.tag = tag_only ? "museum" : NULL;
    index_search_stats st;
    swkdd_error e = {0};
    int rc = skull_index_search(ix, v, q, k, maxd, &f, hits, &n, &st, &e);
    int expect = nw < k ? nw : k, same = rc == 0 && n == expect;
    for (int i = 0; same && i < n; i++)
        same = !strcmp(hits[i].id, want[i].id) && fabs(hits[i].distance - want[i].d) < 1e-12 &&
               fabs(hits[i].similarity - exp(-want[i].d)) < 1e-12;
    CHECK(same, "%s: variant %d query %d k %d: %d hits, want %d (%s)", what, v, qi, k, n,
          expect, e.text);
    index_hits_free(hits, n);
    free(hits);
}

/* Row `target` as a hit for the query of row qi: its distance and its place in the
 * brute-force order (1 + the rows before it), with and without a filter. */
static void check_hit(skull_index *ix, int v, int qi, int target, const char *sex)
{
    static ref want[N];
    double q[BINS];
    index_comparable(v, rows[qi].raw[v], BINS, q);
    int nw = brute(v, q, sex, 0, INFINITY, want), at = 0;
    while (at < nw && strcmp(want[at].id, rows[target].id))
        at++;
    index_filter f;
    index_filter_init(&f);
    f.sex = sex;
    index_hit h;
    size_t rank = 0;
    swkdd_error e = {0};
    int rc = skull_index_hit(ix, v, q, rows[target].id, &f, &h, &rank, &e);
    if (at == nw) {
        CHECK(rc == 0, "hit: a row the filter (%s) leaves out is not found", sex ? sex : "none");
        return;
    }
    CHECK(rc == 1 && !strcmp(h.id, rows[target].id) && rank == (size_t)at + 1 &&
              fabs(h.distance - want[at].d) < 1e-12 && h.vertices == VERTICES(target),
          "hit: variant %d query %d row %d: rc %d rank %zu (want %d), distance %g (want %g)", v,
          qi, target, rc, rank, at + 1, rc == 1 ? h.distance : NAN, want[at].d);
    if (rc == 1)
        index_hits_free(&h, 1);
    index_hit alone; /* without a rank: the same row, its one distance, no scan */
    rc = skull_index_hit(ix, v, q, rows[target].id, &f, &alone, NULL, &e);
    CHECK(rc == 1 && !strcmp(alone.id, rows[target].id) &&
              fabs(alone.distance - want[at].d) < 1e-12 && alone.vertices == VERTICES(target),
          "hit without a rank: variant %d query %d row %d: rc %d", v, qi, target, rc);
    if (rc == 1)
        index_hits_free(&alone, 1);
}

/* The interleaving rule: a, b, a, b, ..., repeats skipped, n or the lists' end. */
static void test_shortlist_interleave(void)
{
    const char *a[] = {"p", "q", "r", "s"}, *b[] = {"q", "x", "p", "y"}, *out[8];
    int n = shortlist_interleave(a, 4, b, 4, 4, out);
    CHECK(n == 4 && !strcmp(out[0], "p") && !strcmp(out[1], "q") && !strcmp(out[2], "x") &&
              !strcmp(out[3], "r"),
          "interleave: p q x r (the repeat q taken once, at a's turn)");
    n = shortlist_interleave(a, 4, b, 4, 8, out);
    CHECK(n == 6 && !strcmp(out[4], "s") && !strcmp(out[5], "y"), "interleave: 6 distinct of 8");
    n = shortlist_interleave(a, 2, b, 0, 5, out);
    CHECK(n == 2 && !strcmp(out[1], "q"), "interleave: an empty partner leaves a's order");
    n = shortlist_interleave(a, 0, b, 3, 1, out);
    CHECK(n == 1 && !strcmp(out[0], "q"), "interleave: an empty first list leaves b's order");
}


/* Every live row reports its own vertex count, and every hit carries its row's. */
static void check_vertices(skull_index *ix, const char *what)
{
    int ok = 1;
    for (int i = 0; i < N; i++) {
        size_t got = 0;
        int found = skull_index_vertices(ix, rows[i].id, &got);
        ok &= found == rows[i].alive && (!found || got == VERTICES(i));
    }
    index_filter f;
    index_filter_init(&f);
    index_hit hits[20];
    int n = 0;
    double q[BINS];
    index_comparable(0, rows[1].raw[0], BINS, q);
    swkdd_error e;
    ok &= skull_index_search(ix, 0, q, 20, INFINITY, &f, hits, &n, NULL, &e) == 0 && n == 20;
    for (int h = 0; h < n; h++) {
        int i = 0;
        while (i < N && strcmp(rows[i].id, hits[h].id))
            i++;
        ok &= i < N && hits[h].vertices == VERTICES(i);
    }
    index_hits_free(hits, n);
    CHECK(ok, "%s: vertex counts follow their rows (lookups and hits)", what);
}

static void synth_row(uint64_t *seed, double *ev, int i)
{
    double *raw[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        raw[v] = rows[i].raw[v];
    synth_vectors4(seed, 100, BINS, ev, raw);
}

static void put(skull_index *ix, int i)
{
    skull_meta m;
    meta_init(&m);
    swkdd_error e;
    meta_set_text(&m, "sex", rows[i].sex, &e);
    if (rows[i].tagged)
        meta_set_text(&m, "tags", "museum,x", &e);
    const double *raw[SWKDD_VARIANT_COUNT] = {rows[i].raw[0], rows[i].raw[1], rows[i].raw[2],
                                              rows[i].raw[3]};
    CHECK(skull_index_put(ix, i + 1, rows[i].id, &m, VERTICES(i), raw, &e) == 0, "put: %s",
          e.text);
    meta_free(&m);
}

/* index_zscore must be swkdd_zscore bit for bit: stored rows and mesh queries (z-scored
 * by the core) meet in the same distance. */
static void test_zscore_identity(void)
{
    uint64_t seed = 99;
    int same = 1;
    for (int t = 0; t < 2000 && same; t++) {
        int n = 1 + t % 97;
        double a[97], b[97];
        for (int i = 0; i < n; i++)
            a[i] = b[i] = t % 13 == 0 ? 0.25 : (synth_uniform(&seed) - 0.5) * pow(10, t % 7 - 3);
        double c[97], d[97];
        for (int i = 0; i < n; i++)
            c[i] = d[i] = t % 17 == 0 ? -1.5 : synth_uniform(&seed) * 3;
        double a2[97], c2[97];
        memcpy(a2, a, sizeof a2);
        memcpy(c2, c, sizeof c2);
        swkdd_zscore(a, n);
        index_zscore(b, n);
        swkdd_zscore(c, n);
        index_zscore2(a2, c2, n);
        same = !memcmp(a, b, (size_t)n * sizeof *a) && !memcmp(a, a2, (size_t)n * sizeof *a) &&
               !memcmp(c, c2, (size_t)n * sizeof *c);
        (void)d;
    }
    CHECK(same, "index_zscore is bit-identical to swkdd_zscore");
}

int main(void)
{
    test_zscore_identity();
    test_shortlist_interleave();
    uint64_t seed = 12345;
    double ev[100];
    for (int i = 0; i < N; i++) {
        snprintf(rows[i].id, SKULL_ID_SIZE, "sk_%06d", (i * 7919) % N);
        if (i % 10 == 9) /* exact duplicates of the previous row: ties */
            memcpy(rows[i].raw, rows[i - 1].raw, sizeof rows[i].raw);
        else
            synth_row(&seed, ev, i);
        rows[i].alive = 1;
        rows[i].sex = i % 3 == 0 ? "female" : i % 3 == 1 ? "male" : "unknown";
        rows[i].tagged = i % 4 == 0;
    }
    swkdd_error e = {0};
    skull_index *ix = skull_index_new(BINS, &e);
    CHECK(ix != NULL, "new: %s", e.text);
    if (!ix)
        return check_report("test_index");
    for (int i = 0; i < N; i++)
        put(ix, i);
    CHECK(skull_index_count(ix) == N, "count %zu", skull_index_count(ix));
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        for (int qi = 0; qi < 40; qi += 3) {
            compare(ix, v, qi * 71 % N, 10, NULL, 0, INFINITY, "plain");
            compare(ix, v, qi * 71 % N, 1, NULL, 0, INFINITY, "k=1");
        }
    compare(ix, 0, 19, 25, NULL, 0, INFINITY, "ties in the top 25");
    compare(ix, 0, 5, 50, "female", 0, INFINITY, "sex filter");
    compare(ix, 1, 8, 20, NULL, 1, INFINITY, "tag filter");
    compare(ix, 2, 8, 20, "male", 1, INFINITY, "sex+tag filter");
    compare(ix, 0, 3, 100, NULL, 0, 0.05, "max distance");
    compare(ix, 0, 3, N + 10, NULL, 0, INFINITY, "k larger than the index");

    /* remove a third, replace some, query again */
    for (int i = 0; i < N; i += 3) {
        CHECK(skull_index_remove(ix, rows[i].id) == 1, "remove %s", rows[i].id);
        rows[i].alive = 0;
    }
    CHECK(skull_index_remove(ix, rows[0].id) == 0, "second remove finds nothing");
    for (int i = 1; i < N; i += 50) {
        if (!rows[i].alive)
            continue;
        synth_row(&seed, ev, i);
        put(ix, i);
    }
    CHECK(skull_index_count(ix) == N - (N + 2) / 3, "count after removals %zu", skull_index_count(ix));
    int findable = 1;
    double tmp[BINS];
    for (int i = 0; i < N; i++)
        findable &= skull_index_vector(ix, rows[i].id, 0, tmp, NULL) == rows[i].alive;
    CHECK(findable, "every live id findable, every removed id gone");
    for (int v = 0; v < 3; v++)
        for (int qi = 1; qi < 200; qi += 37)
            compare(ix, v, qi, 10, NULL, 0, INFINITY, "after updates");
    check_vertices(ix, "after removals");
    /* re-add removed rows (hash slots reused after backward-shift deletion) */
    for (int i = 0; i < N; i += 3) {
        rows[i].alive = 1;
        put(ix, i);
    }
    compare(ix, 0, 0, 30, NULL, 0, INFINITY, "after re-adding");
    check_vertices(ix, "after re-adding");
    skull_meta m;
    meta_init(&m);
    meta_set_text(&m, "sex", "female", &e);
    CHECK(skull_index_set_meta(ix, rows[1].id, &m, &e) == 1, "set meta");
    rows[1].sex = "female";
    CHECK(skull_index_set_meta(ix, "sk_none", &m, &e) == 0, "set meta on a missing id");
    meta_free(&m);
    compare(ix, 0, 1, 40, "female", 0, INFINITY, "after a metadata change");
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        for (int t = 2; t < N; t += 701) {
            check_hit(ix, v, 7, t, NULL);
            check_hit(ix, v, 7, t, "female");
        }
    check_hit(ix, 0, 19, 18, NULL); /* 19 duplicates 18: a tie, broken by id */
    check_hit(ix, 0, 19, 19, NULL);
    index_filter f;
    index_filter_init(&f);
    f.exclude_id = rows[4].id;
    index_hit hits[3];
    int n;
    double q[BINS];
    index_comparable(0, rows[4].raw[0], BINS, q);
    CHECK(skull_index_search(ix, 0, q, 3, INFINITY, &f, hits, &n, NULL, &e) == 0 && n == 3 &&
          strcmp(hits[0].id, rows[4].id), "exclude_id");
    index_hits_free(hits, n);
    index_filter_init(&f);
    CHECK(skull_index_search(ix, 0, q, 3, INFINITY, &f, hits, &n, NULL, &e) == 0 && n == 3 &&
          !strcmp(hits[0].id, rows[4].id) && hits[0].distance == 0, "self at rank 1, distance 0");
    index_hits_free(hits, n);
    /* bulk loading through batches (several commits) gives the same answers */
    skull_index *bx = skull_index_new(BINS, &e);
    index_batch *b = bx ? index_batch_new(bx, 100, &e) : NULL;
    for (int i = 0; b && i < N; i++) {
        skull_meta m;
        meta_init(&m);
        meta_set_text(&m, "sex", rows[i].sex, &e);
        if (rows[i].tagged)
            meta_set_text(&m, "tags", "museum,x", &e);
        const double *raw[SWKDD_VARIANT_COUNT] = {rows[i].raw[0], rows[i].raw[1], rows[i].raw[2],
                                              rows[i].raw[3]};
        CHECK(index_batch_add(b, i + 1, rows[i].id, &m, VERTICES(i), raw, &e) == 0,
              "batch add: %s", e.text);
        meta_free(&m);
    }
    CHECK(b && index_batch_commit(b, &e) == 0 && skull_index_count(bx) == N, "batch load of %d rows", N);
    if (bx)
        check_vertices(bx, "batch load");
    index_batch_free(b);
    for (int v = 0; bx && v < 3; v++)
        for (int qi = 0; qi < 300; qi += 29) {
            index_hit h1[10], h2[10];
            int n1 = 0, n2 = 0;
            index_filter f2;
            index_filter_init(&f2);
            index_comparable(v, rows[qi].raw[v], BINS, q);
            skull_index_search(ix, v, q, 10, INFINITY, &f2, h1, &n1, NULL, &e);
            skull_index_search(bx, v, q, 10, INFINITY, &f2, h2, &n2, NULL, &e);
            int same = n1 == n2 && n1 == 10;
            for (int i = 0; same && i < n1; i++)
                same = !strcmp(h1[i].id, h2[i].id) && h1[i].distance == h2[i].distance &&
                       !strcmp(h1[i].meta.sex ? h1[i].meta.sex : "", h2[i].meta.sex ? h2[i].meta.sex : "");
            CHECK(same, "batch-loaded index answers like the incrementally built one (v %d q %d)", v, qi);
            index_hits_free(h1, n1);
            index_hits_free(h2, n2);
        }
    skull_index_free(bx);
    skull_index_free(ix);
    return check_report("test_index");
}
