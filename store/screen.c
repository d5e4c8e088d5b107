/*
 * screen.c — the wider search's coarse alignment and its choice (see screen.h).
 */
#include "screen.h"

#include "shortlist.h"
#include "verification_score.h"

int screen_wanted(unsigned warnings)
{
    return (warnings & SWKDD_WARNING_OPEN_BORDER) != 0;
}

int screen_pool(const char *const *a, int na, const char *const *b, int nb, const char **out)
{
    return shortlist_interleave(a, na, b, nb, SCREEN_MAX, out);
}

swkdd_mesh *screen_query(const swkdd_mesh *query, swkdd_error *e)
{
    swkdd_mesh *m = swkdd_mesh_copy(query);
    swkdd_mesh_stats st;
    if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, e) < 0 ||
        swkdd_mesh_simplify_to_vertices(m, SCREEN_VERTICES, e) < 0) {
        swkdd_mesh_free(m);
        return NULL;
    }
    return m;
}

double screen_score(const swkdd_mesh *coarse_query, const swkdd_align_target *target,
                    const swkdd_mesh *candidate)
{
    /* the verification's own alignment (its defaults) on the coarse copy: shorter
     * refinements (200 / 400 points, 10 iterations) found the right skull among the
     * screen's best 3 of 16 for 13 of 16 half skulls, these for 14, at twice the cost */
    swkdd_align_params p;
    swkdd_align_params_init(&p);
    p.partial = 1; /* a half skull's own skull is found from more starts (docs/method.md) */
    swkdd_alignment *a = swkdd_align(coarse_query, target, &p, NULL);
    double score = a ? verification_score(a, coarse_query, candidate) : -1.0;
    swkdd_alignment_free(a);
    return score;
}

/* Whether score a (index i) goes before score b (index j). */
static int better(double a, int i, double b, int j)
{
    if ((a >= 0) != (b >= 0))
        return a >= 0;
    if (a >= 0 && a != b)
        return a < b;
    return i < j;
}

int screen_best(const double *score, int n, int keep, int *out)
{
    int count = 0;
    for (int i = 0; i < n; i++) { /* insertion into the kept few: keep is at most 20 */
        int at = count;
        while (at > 0 && better(score[i], i, score[out[at - 1]], out[at - 1]))
            at--;
        if (at >= keep)
            continue;
        for (int k = (count < keep ? count : keep - 1); k > at; k--)
            out[k] = out[k - 1];
        out[at] = i;
        count += count < keep;
    }
    return count;
}
