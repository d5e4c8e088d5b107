/*
 * test_bench_metrics.c — the retrieval scores of `make bench-accuracy`
 * (bench/retrieval_metrics.h) on hand-made rankings whose nearest neighbour, first and
 * second tier, average precision and ROC AUC are worked out by hand below.
 */
#include <math.h>

#include "../bench/retrieval_metrics.h"
#include "check.h"

static int near(double a, double b)
{
    return fabs(a - b) < 1e-12;
}

static void check_ranked(const unsigned char *g, size_t n, double nn, double ft, double st,
                         double ap, const char *what)
{
    retrieval_scores s = {-1, -1, -1, -1};
    CHECK(retrieval_score_ranked(g, n, &s) == 0, "%s: scored", what);
    CHECK(near(s.nn, nn), "%s: NN %g, expected %g", what, s.nn, nn);
    CHECK(near(s.ft, ft), "%s: FT %g, expected %g", what, s.ft, ft);
    CHECK(near(s.st, st), "%s: ST %g, expected %g", what, s.st, st);
    CHECK(near(s.ap, ap), "%s: AP %g, expected %g", what, s.ap, ap);
}

static void test_ranked(void)
{
    /* 2 relevant at ranks 1 and 3: FT counts the top 2 (one), ST the top 4 (both);
     * AP = (1/1 + 2/3) / 2 */
    const unsigned char a[] = {1, 0, 1, 0, 0};
    check_ranked(a, 5, 1, 0.5, 1, (1.0 + 2.0 / 3.0) / 2, "relevant at 1 and 3");
    /* 1 relevant, last of 4: FT top 1, ST top 2 both miss; AP = 1/4 */
    const unsigned char b[] = {0, 0, 0, 1};
    check_ranked(b, 4, 0, 0, 0, 0.25, "relevant last");
    /* 3 relevant at ranks 2, 3, 7: FT (top 3) 2/3, ST (top 6) 2/3 */
    const unsigned char c[] = {0, 1, 1, 0, 0, 0, 1};
    check_ranked(c, 7, 0, 2.0 / 3.0, 2.0 / 3.0, (1.0 / 2 + 2.0 / 3 + 3.0 / 7) / 3,
                 "relevant at 2, 3, 7");
    /* all relevant first: everything perfect */
    const unsigned char d[] = {1, 1, 1, 0, 0, 0};
    check_ranked(d, 6, 1, 1, 1, 1, "perfect");
    /* the second tier needs the relevant within 2C: one at rank 2 of C = 1 */
    const unsigned char e[] = {0, 1, 0};
    check_ranked(e, 3, 0, 0, 1, 0.5, "relevant second");
    retrieval_scores s = {7, 7, 7, 7};
    const unsigned char none[] = {0, 0, 0};
    CHECK(retrieval_score_ranked(none, 3, &s) == -1 && s.nn == 7,
          "no relevant candidate: undefined, scores untouched");
}

static void test_from_similarities(void)
{
    /* candidate 1 is best; 0 (genuine) and 2 (impostor) tie: the impostor ranks first */
    const double sim[] = {0.5, 0.9, 0.5};
    const unsigned char g[] = {1, 0, 0};
    size_t order[3], rank[3];
    retrieval_rank(sim, g, 3, order, rank);
    CHECK(order[0] == 1 && order[1] == 2 && order[2] == 0, "order %zu %zu %zu", order[0],
          order[1], order[2]);
    CHECK(rank[0] == 2 && rank[1] == 0 && rank[2] == 1, "ranks %zu %zu %zu", rank[0], rank[1],
          rank[2]);
    retrieval_scores s;
    CHECK(retrieval_score(sim, g, 3, &s) == 0 && near(s.nn, 0) && near(s.ap, 1.0 / 3),
          "tie broken against the query: NN %g AP %g", s.nn, s.ap);
    const double sim2[] = {0.2, 0.7, 0.9, 0.1};
    const unsigned char g2[] = {0, 1, 1, 0};
    CHECK(retrieval_score(sim2, g2, 4, &s) == 0 && near(s.nn, 1) && near(s.ft, 1) &&
              near(s.ap, 1), "unsorted input ranked: NN %g FT %g AP %g", s.nn, s.ft, s.ap);
    const double sim3[] = {0.2, 0.7, 0.9, 0.1};
    const unsigned char g3[] = {1, 0, 0, 1};
    CHECK(retrieval_score(sim3, g3, 4, &s) == 0 && near(s.ft, 0) && near(s.st, 1) &&
              near(s.ap, (1.0 / 3 + 2.0 / 4) / 2),
          "relevant at ranks 3, 4 of C = 2: FT %g ST %g AP %g", s.ft, s.st, s.ap);
}

static double auc_of(const double *g, size_t ng, const double *im, size_t ni)
{
    retrieval_list a = {0}, b = {0};
    for (size_t i = 0; i < ng; i++)
        retrieval_list_add(&a, g[i]);
    for (size_t i = 0; i < ni; i++)
        retrieval_list_add(&b, im[i]);
    double auc = retrieval_auc(&a, &b);
    retrieval_list_free(&a);
    retrieval_list_free(&b);
    return auc;
}

static void test_auc(void)
{
    const double g[] = {0.9, 0.8}, im[] = {0.95, 0.1, 0.8};
    /* 0.9 beats 0.1 and 0.8 (2); 0.8 beats 0.1 and ties 0.8 (1.5): 3.5 of 6 pairs */
    double auc = auc_of(g, 2, im, 3);
    CHECK(near(auc, 3.5 / 6), "AUC %g, expected %g", auc, 3.5 / 6);
    const double hi[] = {0.7, 0.9, 0.8}, lo[] = {0.1, 0.5, 0.3, 0.6};
    CHECK(near(auc_of(hi, 3, lo, 4), 1), "separated: AUC 1");
    CHECK(near(auc_of(lo, 4, hi, 3), 0), "reversed: AUC 0");
    const double same[] = {0.5, 0.5};
    CHECK(near(auc_of(same, 2, same, 2), 0.5), "all tied: AUC 0.5");
    CHECK(auc_of(g, 2, im, 0) == -1 && auc_of(g, 0, im, 3) == -1, "an empty side: -1");
    /* many values, so the list grows past its first allocation: genuine i + 0.5 against
     * impostors 0..599: genuine i beats i + 1 of them */
    retrieval_list a = {0}, b = {0};
    for (int i = 0; i < 300; i++)
        retrieval_list_add(&a, i + 0.5);
    for (int i = 599; i >= 0; i--)
        retrieval_list_add(&b, i);
    double expected = 0;
    for (int i = 0; i < 300; i++)
        expected += i + 1;
    expected /= 300.0 * 600.0;
    auc = retrieval_auc(&a, &b);
    CHECK(near(auc, expected), "grown lists: AUC %g, expected %g", auc, expected);
    retrieval_list_free(&a);
    retrieval_list_free(&b);
}

int main(void)
{
    test_ranked();
    test_from_similarities();
    test_auc();
    return check_report("test_bench_metrics");
}
