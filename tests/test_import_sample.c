/*
 * test_import_sample.c — which imported descriptors are described again
 * (server/enrol_import.h, enrol_import_sample): the seeded draw, and the rule that at least
 * one entry is checked whenever any entry has a descriptor, wherever the entries without
 * one (a mesh the cluster failed to describe, one already enrolled) fall in the draw.
 */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "enrol_import.h"

enum { N = 40 };

typedef struct {
    const unsigned char *has; /* which entries have a descriptor */
    int asked, calls;         /* entries asked about, probes made */
    int fail;                 /* the probe fails (a batch that cannot be read) */
} fake_batch;

static int probe(void *ctx, const unsigned char *want, unsigned char *has, swkdd_error *e)
{
    fake_batch *b = ctx;
    b->calls++;
    if (b->fail) {
        snprintf(e->text, sizeof e->text, "the batch cannot be read");
        return -1;
    }
    for (int i = 0; i < N; i++)
        if (want[i]) {
            has[i] = b->has[i];
            b->asked++;
        }
    return 0;
}

static const char *const *names(void)
{
    static char text[N][32];
    static const char *keys[N];
    for (int i = 0; i < N; i++) {
        snprintf(text[i], sizeof text[i], "batch/skull-%02d.ply", i);
        keys[i] = text[i];
    }
    return keys;
}

static int count_of(const unsigned char *picked)
{
    int n = 0;
    for (int i = 0; i < N; i++)
        n += picked[i];
    return n;
}

/* One entry of 40 has a descriptor (the others failed on the cluster): it is the one
 * checked under every seed, at the default share, where it is rarely drawn by its hash. */
static void test_lone_pair(void)
{
    unsigned char has[N] = {0}, picked[N];
    int always = 1, asked_most = 0;
    for (int pair = 0; pair < N; pair += 13) {
        memset(has, 0, sizeof has);
        has[pair] = 1;
        for (uint64_t seed = 0; seed < 200; seed++) {
            fake_batch b = {has, 0, 0, 0};
            swkdd_error e = {0};
            int n = enrol_import_sample(seed, ENROL_IMPORT_SAMPLE, names(), N, probe, &b,
                                        picked, &e);
            always &= n == 1 && picked[pair] && count_of(picked) == 1;
            asked_most = b.asked > asked_most ? b.asked : asked_most;
        }
    }
    CHECK(always, "the one pair among 40 is checked under every seed");
    CHECK(asked_most <= N, "no entry asked about twice (%d asked at most)", asked_most);
}

/* Every entry has one: the draw is the seeded hash, at least one, and the probe asked
 * about the drawn entries and (when none was drawn) one more, not the whole batch. */
static void test_all_pairs(void)
{
    unsigned char has[N], picked[N], again[N];
    memset(has, 1, sizeof has);
    int total = 0, never_empty = 1, cheap = 1, repeatable = 1;
    for (uint64_t seed = 0; seed < 500; seed++) {
        fake_batch b = {has, 0, 0, 0}, c = {has, 0, 0, 0};
        swkdd_error e = {0};
        int n = enrol_import_sample(seed, 0.1, names(), N, probe, &b, picked, &e);
        enrol_import_sample(seed, 0.1, names(), N, probe, &c, again, &e);
        repeatable &= !memcmp(picked, again, sizeof picked);
        never_empty &= n >= 1 && n == count_of(picked);
        cheap &= b.asked <= n + 1;
        total += n;
    }
    CHECK(repeatable, "the same seed draws the same entries");
    CHECK(never_empty, "at least one is drawn, and the count is the entries picked");
    CHECK(cheap, "the probe is asked about the drawn entries and at most one more");
    /* 10 % of 40 = 4 a batch; over 500 batches, 2,000 ± 42 (one s.d.), plus the fallbacks */
    CHECK(total > 1800 && total < 2300, "a 10 %% share draws about 4 of 40 (%d over 500 seeds)",
          total);
    fake_batch b = {has, 0, 0, 0};
    swkdd_error e = {0};
    CHECK(enrol_import_sample(7, 1.0, names(), N, probe, &b, picked, &e) == N,
          "a share of 1 draws every entry");
    CHECK(enrol_import_sample(7, 0.0, names(), N, probe, &b, picked, &e) == 0 && !count_of(picked),
          "a share of 0 draws none");
}

/* Drawn entries without a descriptor are not counted as checked. */
static void test_drawn_without(void)
{
    unsigned char has[N] = {0}, picked[N];
    for (int i = 0; i < N; i += 2)
        has[i] = 1;
    int honest = 1;
    for (uint64_t seed = 0; seed < 200; seed++) {
        fake_batch b = {has, 0, 0, 0};
        swkdd_error e = {0};
        int n = enrol_import_sample(seed, 0.25, names(), N, probe, &b, picked, &e);
        for (int i = 0; i < N; i++)
            honest &= !picked[i] || has[i];
        honest &= n >= 1 && n == count_of(picked);
    }
    CHECK(honest, "only entries with a descriptor are picked, and at least one");
}

static void test_none_and_errors(void)
{
    unsigned char has[N] = {0}, picked[N];
    fake_batch b = {has, 0, 0, 0};
    swkdd_error e = {0};
    CHECK(enrol_import_sample(3, ENROL_IMPORT_SAMPLE, names(), N, probe, &b, picked, &e) == 0 &&
              !count_of(picked) && b.asked <= N,
          "a batch without descriptors has none to check (%d asked)", b.asked);
    fake_batch broken = {has, 0, 0, 1};
    CHECK(enrol_import_sample(3, 1.0, names(), N, probe, &broken, picked, &e) == -1 &&
              strstr(e.text, "cannot be read") && !count_of(picked),
          "the probe's error is returned and nothing is picked: %s", e.text);
    CHECK(enrol_import_sample(3, 0.5, names(), 0, probe, &b, picked, &e) == 0,
          "an empty batch draws none");
    unsigned char one[N];
    CHECK(enrol_import_sample(3, ENROL_IMPORT_SAMPLE, names(), N, NULL, NULL, one, &e) == 1 &&
              count_of(one) == 1,
          "without a probe every entry counts as having one: one is drawn");
}

int main(void)
{
    test_lone_pair();
    test_all_pairs();
    test_drawn_without();
    test_none_and_errors();
    return check_report("test_import_sample");
}
