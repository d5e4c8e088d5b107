/*
 * test_index_compact.c — the compact index (float rows, exact rows read from its source)
 * answers every call bit for bit as the index of doubles does.
 *
 * The same rows go into both: random plausible descriptors (tests/support/
 * synth_descriptor.h), exact duplicates (ties), rows one unit in the last place away from
 * another (within the float rounding, so that only the exact re-scoring can order them),
 * and rows with values beyond float's range (the bounds then say nothing). The source is
 * a table of the raw vectors by pk, as the database is for the daemon. Searches (every
 * variant, several k, filters, a maximum distance), hits with their ranks and the exact
 * vectors must be equal to the last bit; removals, replacements and a bulk load too. A
 * record that the source says has changed (as between a write's commit and its publication
 * to the index) is waited for, and a source that never agrees is an error, not an answer.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "index.h"
#include "record.h"
#include "synth_descriptor.h"

#define N 4000
#define BINS 64

typedef struct {
    char id[SKULL_ID_SIZE];
    double raw[SWKDD_VARIANT_COUNT][BINS];
    const char *sex;
} row;

static row rows[N]; /* pk = index + 1 */

/* The source: rows[] by pk. stale_pk answers "no such record" stale_left more times, as
 * the database does between a delete's commit and the index's removal. */
typedef struct {
    long fetches;
    int64_t stale_pk;
    int stale_left;
} table;

static table source_table;
static int reader_token;

static void *table_open(void *ctx, swkdd_error *e)
{
    (void)ctx, (void)e;
    return &reader_token;
}

static void table_close(void *ctx, void *reader) { (void)ctx, (void)reader; }

static int table_fetch(void *reader, int64_t pk, swkdd_variant v, int bins, double *raw,
                       swkdd_error *e)
{
    (void)reader, (void)e;
    table *t = &source_table;
    t->fetches++;
    if (pk == t->stale_pk && t->stale_left != 0) {
        t->stale_left -= t->stale_left > 0;
        return 0;
    }
    if (pk < 1 || pk > N || bins != BINS)
        return 0;
    memcpy(raw, rows[pk - 1].raw[v], sizeof rows[pk - 1].raw[v]);
    return 1;
}

static const index_source SOURCE = {table_open, table_fetch, table_close, &source_table};

static void put(skull_index *ix, int i)
{
    skull_meta m;
    meta_init(&m);
    swkdd_error e = {0};
    meta_set_text(&m, "sex", rows[i].sex, &e);
    const double *raw[SWKDD_VARIANT_COUNT] = {rows[i].raw[0], rows[i].raw[1], rows[i].raw[2],
                                              rows[i].raw[3]};
    CHECK(skull_index_put(ix, i + 1, rows[i].id, &m, 100, raw, &e) == 0, "put: %s", e.text);
    meta_free(&m);
}

static int same_hits(const index_hit *a, const index_hit *b, int n)
{
    for (int i = 0; i < n; i++)
        if (strcmp(a[i].id, b[i].id) || memcmp(&a[i].distance, &b[i].distance, sizeof(double)) ||
            memcmp(&a[i].similarity, &b[i].similarity, sizeof(double)))
            return 0;
    return 1;
}

/* One search on both indexes: the same hits to the last bit. */
static void compare(skull_index *dx, skull_index *cx, int v, const double *q, int k,
                    const char *sex, double maxd, const char *what)
{
    index_hit *a = calloc((size_t)k, sizeof *a), *b = calloc((size_t)k, sizeof *b);
    int na = -1, nb = -2;
    index_filter f;
    index_filter_init(&f);
    f.sex = sex;
    index_search_stats sa, sb;
    swkdd_error e = {0};
    int ra = skull_index_search(dx, v, q, k, maxd, &f, a, &na, &sa, &e);
    int rb = skull_index_search(cx, v, q, k, maxd, &f, b, &nb, &sb, &e);
    CHECK(ra == 0 && rb == 0 && na == nb && same_hits(a, b, na),
          "%s: variant %d k %d: %d and %d hits, or not bit for bit (%s)", what, v, k, na, nb,
          e.text);
    CHECK(sa.exact == 0 && sb.exact >= (size_t)nb && (k > 100 || sb.exact <= (size_t)nb + 40),
          "%s: variant %d k %d: the compact index read %zu exact rows for %d hits", what, v, k,
          sb.exact, nb);
    index_hits_free(a, na > 0 ? na : 0);
    index_hits_free(b, nb > 0 ? nb : 0);
    free(a);
    free(b);
}

static void compare_hit(skull_index *dx, skull_index *cx, int v, const double *q, int target)
{
    index_filter f;
    index_filter_init(&f);
    index_hit a, b;
    size_t rank_a = 0, rank_b = 1;
    swkdd_error e = {0};
    int ra = skull_index_hit(dx, v, q, rows[target].id, &f, &a, &rank_a, &e);
    int rb = skull_index_hit(cx, v, q, rows[target].id, &f, &b, &rank_b, &e);
    CHECK(ra == 1 && rb == 1 && rank_a == rank_b && same_hits(&a, &b, 1),
          "hit: variant %d row %d: rc %d / %d, rank %zu / %zu (%s)", v, target, ra, rb, rank_a,
          rank_b, e.text);
    if (ra == 1)
        index_hits_free(&a, 1);
    if (rb == 1)
        index_hits_free(&b, 1);
    /* without a rank: the same row from both, distances bit for bit, no scan */
    ra = skull_index_hit(dx, v, q, rows[target].id, &f, &a, NULL, &e);
    rb = skull_index_hit(cx, v, q, rows[target].id, &f, &b, NULL, &e);
    CHECK(ra == 1 && rb == 1 && same_hits(&a, &b, 1), "hit without a rank: variant %d row %d: "
          "rc %d / %d (%s)", v, target, ra, rb, e.text);
    if (ra == 1)
        index_hits_free(&a, 1);
    if (rb == 1)
        index_hits_free(&b, 1);
}

/* Every variant, k and filter, for queries that are rows, near-ties and fresh vectors. */
static void compare_all(skull_index *dx, skull_index *cx, const char *what)
{
    static const int ks[] = {1, 10, 50, 1000};
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        for (int qi = 0; qi < N; qi += 397) {
            double q[BINS];
            index_comparable(v, rows[qi].raw[v], BINS, q);
            for (size_t k = 0; k < sizeof ks / sizeof *ks; k++)
                compare(dx, cx, v, q, ks[k], NULL, INFINITY, what);
            compare(dx, cx, v, q, 20, "female", INFINITY, what);
            compare(dx, cx, v, q, 100, NULL, 0.2, what);
            compare_hit(dx, cx, v, q, (qi * 13 + 5) % N);
            compare_hit(dx, cx, v, q, qi + 1 < N ? qi + 1 : 0); /* a near-tie or a duplicate */
        }
}

static void make_rows(void)
{
    uint64_t seed = 4242;
    double ev[100];
    for (int i = 0; i < N; i++) {
        snprintf(rows[i].id, SKULL_ID_SIZE, "sk_%06d", (i * 7919) % N);
        rows[i].sex = i % 3 == 0 ? "female" : "male";
        if (i % 10 == 1) { /* an exact duplicate of the row before: ties */
            memcpy(rows[i].raw, rows[i - 1].raw, sizeof rows[i].raw);
        } else if (i % 10 == 2) { /* one unit in the last place off, in a few bins */
            memcpy(rows[i].raw, rows[i - 2].raw, sizeof rows[i].raw);
            for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
                for (int j = i % 7; j < BINS; j += 9)
                    rows[i].raw[v][j] = nextafter(rows[i].raw[v][j], INFINITY);
        } else {
            double *raw[SWKDD_VARIANT_COUNT];
            for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
                raw[v] = rows[i].raw[v];
            synth_vectors4(&seed, 100, BINS, ev, raw);
        }
        if (i % 500 == 7) /* beyond float's range: the float row bounds nothing (the
                             * spectrum only, which is not z-scored) */
            rows[i].raw[SWKDD_VARIANT_SPECTRUM][3] = 1e300;
    }
}

/* A record the source reports changed is waited for until it agrees again. */
static void test_changed_record(skull_index *dx, skull_index *cx)
{
    double q[BINS];
    index_comparable(0, rows[20].raw[0], BINS, q);
    source_table.stale_pk = 21; /* row 20 is its own best match */
    source_table.stale_left = 5;
    compare(dx, cx, 0, q, 10, NULL, INFINITY, "a record changing meanwhile");
    CHECK(source_table.stale_left == 0, "the changed record was read again until it agreed");
    double x[BINS], want[BINS];
    source_table.stale_left = 3;
    swkdd_error e = {0};
    CHECK(skull_index_vector(cx, rows[20].id, 0, x, &e) == 1 &&
              skull_index_vector(dx, rows[20].id, 0, want, &e) == 1 && !memcmp(x, want, sizeof x),
          "vector of a record changing meanwhile: %s", e.text);
    source_table.stale_left = -1; /* never agrees again */
    index_hit hits[10];
    int n = 0;
    index_filter f;
    index_filter_init(&f);
    e = (swkdd_error){0};
    int rc = skull_index_search(cx, 0, q, 10, INFINITY, &f, hits, &n, NULL, &e);
    CHECK(rc == -1 && n == 0 && e.code != 0 && strstr(e.text, "differ"),
          "a source that never agrees is an error (rc %d, %d hits, \"%s\")", rc, n, e.text);
    source_table.stale_left = 0;
}

int main(void)
{
    make_rows();
    swkdd_error e = {0};
    skull_index *dx = skull_index_new(BINS, &e), *cx = skull_index_new_compact(BINS, &SOURCE, &e);
    CHECK(dx && cx, "new: %s", e.text);
    if (!dx || !cx)
        return check_report("test_index_compact");
    for (int i = 0; i < N; i++) {
        put(dx, i);
        put(cx, i);
    }
    compare_all(dx, cx, "plain");
    double x[BINS], want[BINS];
    int same = 1;
    for (int i = 0; i < N; i += 7)
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            same &= skull_index_vector(cx, rows[i].id, v, x, &e) == 1 &&
                    skull_index_vector(dx, rows[i].id, v, want, &e) == 1 &&
                    !memcmp(x, want, sizeof x);
    CHECK(same, "the exact vectors, bit for bit");
    CHECK(skull_index_vector(cx, "sk_none", 0, x, &e) == 0, "vector of an unknown id");
    test_changed_record(dx, cx);

    /* removals move the last row into the hole; replacements change rows in place */
    for (int i = 0; i < N; i += 5) {
        CHECK(skull_index_remove(dx, rows[i].id) == 1 && skull_index_remove(cx, rows[i].id) == 1,
              "remove %s", rows[i].id);
    }
    uint64_t seed = 77;
    double ev[100];
    for (int i = 3; i < N; i += 41) {
        double *raw[SWKDD_VARIANT_COUNT];
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            raw[v] = rows[i].raw[v];
        synth_vectors4(&seed, 100, BINS, ev, raw);
        put(dx, i);
        put(cx, i);
    }
    for (int i = 0; i < N; i += 5) { /* back, for the hits' targets */
        put(dx, i);
        put(cx, i);
    }
    compare_all(dx, cx, "after removals and replacements");

    /* the start-up's bulk load */
    skull_index *bx = skull_index_new_compact(BINS, &SOURCE, &e);
    index_batch *b = bx ? index_batch_new(bx, 300, &e) : NULL;
    for (int i = 0; b && i < N; i++) {
        skull_meta m;
        meta_init(&m);
        meta_set_text(&m, "sex", rows[i].sex, &e);
        const double *raw[SWKDD_VARIANT_COUNT] = {rows[i].raw[0], rows[i].raw[1],
                                                  rows[i].raw[2], rows[i].raw[3]};
        CHECK(index_batch_add(b, i + 1, rows[i].id, &m, 100, raw, &e) == 0, "batch add: %s",
              e.text);
        meta_free(&m);
    }
    CHECK(b && index_batch_commit(b, &e) == 0 && skull_index_count(bx) == N, "batch load");
    index_batch_free(b);
    if (bx)
        compare_all(dx, bx, "bulk load");
    skull_index_free(bx);
    skull_index_free(cx);
    skull_index_free(dx);
    return check_report("test_index_compact");
}
