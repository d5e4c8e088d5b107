/*
 * screen_search.c — the daemon's wider search of open-border queries (see
 * screen_search.h; the screening itself is store/screen.c, shared with the bench).
 */
#include "screen_search.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "json_build.h"
#include "screen.h"
#include "search.h"
#include "shortlist.h"

/* The screening score of one enrolled record; -1 when it has no mesh or fails. */
static double screen_record(server *s, const char *id, const swkdd_mesh *coarse)
{
    swkdd_error e = {0};
    swkdd_mesh *m = NULL;
    if (enrolled_mesh(s, id, &m, &e) != 1) {
        swkdd_mesh_free(m);
        return -1.0;
    }
    swkdd_align_target *t = swkdd_align_target_new(m, &e);
    double score = t ? screen_score(coarse, t, m) : -1.0;
    swkdd_align_target_free(t);
    swkdd_mesh_free(m);
    return score;
}

/* A candidate of the wider search: its row of the options' ranking and its rank there. */
typedef struct {
    index_hit hit;
    size_t rank;
} screen_candidate;

/* The index of id among c[0..n), or -1. */
static int candidate_of(const screen_candidate *c, int n, const char *id)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(c[i].hit.id, id))
            return i;
    return -1;
}

/* The partner ranking's first SCREEN_MAX as the list b (*nb ids, its order) for the
 * interleave, less those below min_similarity by the options' own ranking: an id among
 * c[0..*nc) points at it, any other gets its row of the options' ranking appended to c,
 * its rank there 0 (unknown: a scan of the index each, made for the kept few alone). */
static int partner_list(skull_index *ix, const search_options *o, const double *query,
                        const double *partner, screen_candidate *c, int *nc, const char **b,
                        int *nb, swkdd_error *e)
{
    index_hit *hits = calloc(SCREEN_MAX, sizeof *hits);
    int nh = 0, rc = 0;
    *nb = 0;
    if (!hits)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)");
    if (skull_index_search(ix, SHORTLIST_PARTNER, partner, SCREEN_MAX, NAN, &o->filter, hits,
                           &nh, NULL, e) < 0)
        rc = -1;
    for (int i = 0; i < nh && rc >= 0; i++) {
        int j = candidate_of(c, *nc, hits[i].id);
        if (j >= 0) { /* a repeat, kept in its place: the interleave skips it if taken */
            b[(*nb)++] = c[j].hit.id;
            continue;
        }
        screen_candidate *x = &c[*nc];
        x->rank = 0;
        rc = skull_index_hit(ix, o->variant, query, hits[i].id, &o->filter, &x->hit, NULL, e);
        if (rc == 1 && !(x->hit.similarity >= o->min_similarity)) {
            index_hits_free(&x->hit, 1);
            rc = 0;
        }
        if (rc == 1)
            b[(*nb)++] = c[(*nc)++].hit.id;
    }
    index_hits_free(hits, nh);
    free(hits);
    return rc < 0 ? -1 : 0;
}

/* The candidates the wider search screens (store/screen.h, screen_pool's rule): the
 * options' ranking's first SCREEN_MAX, for the default ranking taken in turn with its
 * partner's, in pool (*np of them, pointers into c, which holds *nc rows to free). */
static int screen_candidates(server *s, const search_options *o, const double *query,
                             const double *partner, screen_candidate *c, int *nc,
                             screen_candidate **pool, int *np, index_search_stats *st,
                             swkdd_error *e)
{
    skull_index *ix = registry_index(s->reg);
    double maxd = o->min_similarity > 0 ? -log(o->min_similarity) : NAN;
    index_hit *own = calloc(SCREEN_MAX, sizeof *own);
    const char **a = calloc(SCREEN_MAX, sizeof *a), **b = calloc(SCREEN_MAX, sizeof *b);
    const char **ids = calloc(SCREEN_MAX, sizeof *ids);
    int no = 0, nb = 0, rc = -1;
    *nc = *np = 0;
    if (!own || !a || !b || !ids)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)");
    else if (skull_index_search(ix, o->variant, query, SCREEN_MAX, maxd, &o->filter, own, &no,
                                st, e) == 0) {
        for (int i = 0; i < no; i++) /* the copies of the metadata move */
            c[i] = (screen_candidate){own[i], (size_t)i + 1}, a[i] = c[i].hit.id;
        *nc = no;
        rc = o->variant == SWKDD_VARIANT_DEFAULT && partner
                 ? partner_list(ix, o, query, partner, c, nc, b, &nb, e)
                 : 0;
    }
    int count = rc < 0 ? 0 : screen_pool(a, no, b, nb, ids);
    for (int k = 0; k < count; k++)
        for (int j = 0; j < *nc; j++)
            if (ids[k] == c[j].hit.id)
                pool[(*np)++] = &c[j];
    free(own), free(a), free(b), free(ids);
    return rc;
}

static int by_rank(const void *a, const void *b)
{
    const screen_candidate *x = *(screen_candidate *const *)a, *y = *(screen_candidate *const *)b;
    return x->rank < y->rank ? -1 : x->rank > y->rank;
}

/* The rank in the options' ranking of each kept candidate that only the partner brought
 * in; one removed meanwhile is dropped from best. Returns the kept count, or -1. */
static int resolve_ranks(server *s, const search_options *o, const double *query,
                         screen_candidate *const *pool, int *best, int kept, swkdd_error *e)
{
    int n = 0;
    for (int k = 0; k < kept; k++) {
        screen_candidate *x = pool[best[k]];
        int rc = 1;
        if (!x->rank) {
            index_hit again;
            rc = skull_index_hit(registry_index(s->reg), o->variant, query, x->hit.id,
                                 &o->filter, &again, &x->rank, e);
            if (rc < 0)
                return -1;
            if (rc == 1)
                index_hits_free(&again, 1);
        }
        if (rc == 1)
            best[n++] = best[k];
    }
    return n;
}

/* The shortlist of the kept candidates, and their rows appended in the ranking's order. */
static int set_shortlist(server *s, json_t *res, const search_options *o,
                         screen_candidate *const *pool, const int *best, int kept,
                         size_t enrolled)
{
    json_t *list = json_array(), *results = json_object_get(res, "results");
    int bad = !list || !results;
    screen_candidate *order[VERIFY_MAX];
    for (int k = 0; k < kept; k++)
        jb_append(list, json_string(pool[best[k]]->hit.id), &bad), order[k] = pool[best[k]];
    qsort(order, (size_t)kept, sizeof *order, by_rank);
    for (int k = 0; k < kept && !bad; k++)
        if (!search_results_hold(results, order[k]->hit.id))
            jb_append(results, index_hit_json(&order[k]->hit, (int)order[k]->rank, enrolled,
                                              o->variant, registry_params(s->reg)),
                      &bad);
    jb_set(res, "shortlist", list, &bad);
    return bad ? -1 : 0;
}

int search_screen(server *s, json_t *res, const search_options *o, const double *query,
                  const double *partner, const swkdd_mesh *mesh, swkdd_error *e)
{
    double t0 = wall_ms();
    screen_candidate *c = calloc(2 * SCREEN_MAX, sizeof *c);
    screen_candidate **pool = calloc(SCREEN_MAX, sizeof *pool);
    double *score = calloc(SCREEN_MAX, sizeof *score);
    int nc = 0, np = 0, best[VERIFY_MAX], rc = -1;
    index_search_stats st;
    swkdd_mesh *coarse = NULL;
    if (!c || !pool || !score)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)");
    else if (screen_candidates(s, o, query, partner, c, &nc, pool, &np, &st, e) == 0 &&
             (coarse = screen_query(mesh, e))) {
        for (int i = 0; i < np; i++)
            score[i] = screen_record(s, pool[i]->hit.id, coarse);
        int n = o->verify < 1 ? 1 : o->verify > VERIFY_MAX ? VERIFY_MAX : o->verify;
        int kept = resolve_ranks(s, o, query, pool, best, screen_best(score, np, n, best), e);
        int bad = kept >= 0 && set_shortlist(s, res, o, pool, best, kept, st.rows) < 0;
        jb_set(res, "screened", json_integer(np), &bad);
        jb_set(res, "screen_ms", json_real(wall_ms() - t0), &bad);
        rc = kept < 0 ? -1
             : bad    ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)")
                      : 0;
    }
    swkdd_mesh_free(coarse);
    for (int i = 0; c && i < nc; i++)
        index_hits_free(&c[i].hit, 1);
    free(c);
    free(pool);
    free(score);
    return rc;
}
