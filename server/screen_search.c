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

static int by_index(const void *a, const void *b)
{
    return *(const int *)a - *(const int *)b;
}

/* The shortlist of the kept hits, and their rows appended in the ranking's order. */
static int set_shortlist(server *s, json_t *res, const search_options *o, const index_hit *hits,
                         const int *best, int kept, size_t enrolled)
{
    json_t *list = json_array(), *results = json_object_get(res, "results");
    int bad = !list || !results, order[VERIFY_MAX];
    for (int k = 0; k < kept; k++)
        jb_append(list, json_string(hits[best[k]].id), &bad), order[k] = best[k];
    qsort(order, (size_t)kept, sizeof *order, by_index);
    for (int k = 0; k < kept && !bad; k++)
        if (!search_results_hold(results, hits[order[k]].id))
            jb_append(results, index_hit_json(&hits[order[k]], order[k] + 1, enrolled, o->variant,
                                              registry_params(s->reg)), &bad);
    jb_set(res, "shortlist", list, &bad);
    return bad ? -1 : 0;
}

int search_screen(server *s, json_t *res, const search_options *o, const double *query,
                  const swkdd_mesh *mesh, swkdd_error *e)
{
    double t0 = wall_ms(), maxd = o->min_similarity > 0 ? -log(o->min_similarity) : NAN;
    index_hit *hits = calloc(SCREEN_MAX, sizeof *hits);
    double *score = calloc(SCREEN_MAX, sizeof *score);
    int nh = 0, best[VERIFY_MAX], rc = -1;
    index_search_stats st;
    swkdd_mesh *coarse = NULL;
    if (!hits || !score)
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)");
    else if (skull_index_search(registry_index(s->reg), o->variant, query, SCREEN_MAX, maxd,
                                &o->filter, hits, &nh, &st, e) == 0 &&
             (coarse = screen_query(mesh, e))) {
        for (int i = 0; i < nh; i++)
            score[i] = screen_record(s, hits[i].id, coarse);
        int n = o->verify < 1 ? 1 : o->verify > VERIFY_MAX ? VERIFY_MAX : o->verify;
        int kept = screen_best(score, nh, n, best);
        int bad = set_shortlist(s, res, o, hits, best, kept, st.rows) < 0;
        jb_set(res, "screened", json_integer(nh), &bad);
        jb_set(res, "screen_ms", json_real(wall_ms() - t0), &bad);
        rc = bad ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (wider search)") : 0;
    }
    swkdd_mesh_free(coarse);
    if (hits)
        index_hits_free(hits, nh);
    free(hits);
    free(score);
    return rc;
}
