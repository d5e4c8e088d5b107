/*
 * routes_search.c — POST /v1/search (POST /v1/compare is routes_compare.c).
 *
 * The query skull is a mesh (raw or the "mesh" form part; its descriptor is computed on
 * the pool, so the request is deferred), an enrolled id, or a descriptor object; the
 * ranking itself is the search service's (search.h: the index's exact scan). Options come
 * from query parameters and, for JSON bodies, from fields of the body (the body wins). With
 * verify=N the search runs on the pool with the query's mesh (an id's: its stored original)
 * and its shortlist of N (search.h, search_shortlist) is aligned to it (routes_align.c); a
 * query whose warnings include open_border (a mesh's, or an id's stored ones) gets the
 * wider search's shortlist instead (screen_search.h). A search by id never returns, nor
 * screens, the record itself.
 */
#include "routes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "audit.h"
#include "descriptor_json.h"
#include "json_build.h"
#include "open_set_json.h"
#include "screen.h"
#include "screen_search.h"
#include "sha256.h"
#include "shortlist.h"

typedef struct {
    server *srv;
    http_request *req;
    upload u;
    search_options opt;
    double queued_ms;
} search_task;

/* The search service (search.h) with a request's options and, with verify=N, the
 * shortlist that verification will align (search_shortlist: partner is the query's vector
 * under SHORTLIST_PARTNER). */
static json_t *ranked(server *s, const search_options *o, const double *q, const double *partner,
                      swkdd_error *e)
{
    json_t *res = search_ranked(s->reg, o->variant, o->k, o->min_similarity, &o->filter, q, e);
    if (res && o->verify > 0 &&
        search_shortlist(s->reg, res, o->variant, o->verify, o->min_similarity, &o->filter, q,
                         partner, e) < 0) {
        json_decref(res);
        return NULL;
    }
    return res;
}

static http_result fail(http_request *r, const swkdd_error *e)
{
    http_error(r, e, NULL);
    return HTTP_DONE;
}

/* The audit facts of a search: the ids returned, best first. */
static void audit_results(http_request *r, const json_t *res)
{
    json_t *ids = json_array(), *row;
    size_t i;
    int bad = 0;
    json_array_foreach(json_object_get(res, "results"), i, row)
        jb_append(ids, json_incref(json_object_get(row, "id")), &bad);
    http_audit_set(r, "top_ids", jb_done(ids, bad));
}

static void finish(http_request *r, json_t *res, json_t *query, const swkdd_error *e)
{
    if (res)
        audit_results(r, res);
    if (!res) {
        json_decref(query);
        http_error(r, e, NULL);
        return;
    }
    int bad = 0;
    if (!json_object_get(res, "open_set")) /* not verified: no decision, and why */
        open_set_mark_unverified(res, &bad);
    jb_set(res, "query", query, &bad);
    jb_set(res, "took_ms", json_real(http_elapsed_ms(r)), &bad);
    http_json(r, 200, jb_done(res, bad)); /* NULL: 503 out_of_memory */
}

/* The query's warnings (swkdd.h "Warnings"), returned for the answer and, as codes,
 * given to the audit row: a ranking made from a coarse query says so in the trail too. */
static json_t *query_warnings(http_request *r, json_t *list)
{
    json_t *audit = NULL;
    audit_add_warnings(&audit, "query", list);
    if (audit)
        http_audit_set(r, "warnings", audit);
    return list;
}

/* rank_by=verified reorders verified results: without verify it would mean nothing. */
static int check_verify_options(const search_options *o, swkdd_error *e)
{
    if (o->rank_verified && o->verify < 1)
        return app_error_set(e, APP_ERR_BAD_REQUEST,
                             "rank_by=verified needs verify=N (N from 1 to %d)", VERIFY_MAX);
    return 0;
}

/* The verification step of a search with verify=N on the query's mesh (the audit row's
 * top_ids are the answer's order, so a verified reordering is what the trail shows). res
 * is released (and the error set) on failure. */
static json_t *verify_search(server *s, int verify, int by_verified, json_t *res,
                             const swkdd_mesh *query, int partial, swkdd_error *e)
{
    if (!res || verify < 1)
        return res;
    int bad = 0; /* the wider search (screen_search.h) says how many it screened */
    if (!json_object_get(res, "screened"))
        jb_set(res, "screened", json_integer(0), &bad);
    if (bad || verify_results(s, res, query, by_verified, partial, e) < 0) {
        if (bad)
            app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (verification)");
        json_decref(res);
        return NULL;
    }
    return res;
}

/* The ranking of a search with verify=N and its shortlist; m is the query's mesh. A query
 * with an open border (wide) gets the wider search, its shortlist screened from the two
 * rankings' first candidates (screen_search.h); any other the two rankings' (ranked). */
static json_t *ranked_verified(server *s, const search_options *o, const double *q,
                               const double *partner, const swkdd_mesh *m, int wide,
                               swkdd_error *e)
{
    if (!wide)
        return ranked(s, o, q, partner, e);
    json_t *res = search_ranked(s->reg, o->variant, o->k, o->min_similarity, &o->filter, q, e);
    if (res && search_screen(s, res, o, q, partner, m, e) < 0) {
        json_decref(res);
        return NULL;
    }
    return res;
}

static void search_mesh_run(void *arg)
{
    search_task *t = arg;
    server *s = t->srv;
    swkdd_error e = {0};
    char sha[65];
    sha256_hex(t->u.data, t->u.size, sha);
    http_audit_set(t->req, "query_sha256", json_string(sha));
    double start = wall_ms();
    swkdd_descriptor *d = swkdd_describe_bytes(t->u.data, t->u.size, t->u.hint, &s->cfg.limits,
                                               registry_params(s->reg), &e);
    metrics_compute(s->metrics, 0, (wall_ms() - start) / 1000.0, d != NULL);
    if (!d) {
        http_error(t->req, &e, NULL);
    } else {
        double q[INDEX_MAX_BINS], partner[INDEX_MAX_BINS];
        swkdd_descriptor_comparable(d, t->opt.variant, q);
        swkdd_descriptor_comparable(d, SHORTLIST_PARTNER, partner);
        json_t *query = json_pack("{s:s, s:o, s:o, s:o, s:f}", "sha256", sha, "mesh",
                                  mesh_stats_to_json(swkdd_descriptor_stats(d)), "warnings",
                                  query_warnings(t->req, descriptor_warnings_json(d)), "timings_ms",
                                  timings_json(swkdd_descriptor_timings(d)), "queue_ms",
                                  start - t->queued_ms);
        int wide = t->opt.verify > 0 && screen_wanted(swkdd_descriptor_warnings(d));
        swkdd_mesh *m = t->opt.verify > 0
                            ? swkdd_mesh_read(t->u.data, t->u.size, t->u.hint, &s->cfg.limits, &e)
                            : NULL;
        json_t *res = t->opt.verify > 0 && !m
                          ? NULL
                          : ranked_verified(s, &t->opt, q, partner, m, wide, &e);
        finish(t->req, verify_search(s, t->opt.verify, t->opt.rank_verified, res, m, wide, &e), query,
               &e);
        swkdd_mesh_free(m);
        swkdd_descriptor_free(d);
    }
    http_request *r = t->req;
    upload_free(&t->u);
    free(t);
    http_complete(r);
}

/* A search by id with verify=N, on the pool: the record's original is the query mesh and
 * its stored warnings decide the wider search. st (owned) holds the request's options,
 * whose filter excludes the record itself. */
typedef struct {
    search_task *st;
    double q[INDEX_MAX_BINS], partner[INDEX_MAX_BINS];
} verify_task;

/* Why a by-id search with verify cannot be made (enrolled_original's found). */
static void verify_id_fail(http_request *r, int found, const swkdd_error *e)
{
    if (found == 2)
        http_fail(r, APP_ERR_NO_MESH,
                  "the query record was enrolled from a descriptor alone: no mesh is "
                  "stored to align (verify needs one)", NULL);
    else if (found == 0)
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
    else
        http_error(r, e, NULL);
}

static void verify_id_run(void *arg)
{
    verify_task *t = arg;
    search_task *st = t->st;
    const char *id = st->opt.filter.exclude_id;
    swkdd_error e = {0};
    skull_record rec;
    swkdd_mesh *m = NULL;
    int found = enrolled_original(st->srv, id, &rec, &m, &e);
    if (found == 1) {
        /* the record is read: its own warnings, the open border too (not the index's) */
        json_t *query = json_pack("{s:s, s:o}", "id", id, "warnings",
                                  query_warnings(st->req, record_warnings(&rec)));
        int wide = screen_wanted(record_warning_bits(&rec));
        json_t *res = ranked_verified(st->srv, &st->opt, t->q, t->partner, m, wide, &e);
        finish(st->req, verify_search(st->srv, st->opt.verify, st->opt.rank_verified, res, m, wide, &e),
               query, &e);
    } else {
        verify_id_fail(st->req, found, &e);
    }
    record_free(&rec);
    swkdd_mesh_free(m);
    http_request *r = st->req;
    upload_free(&st->u);
    free(st);
    free(t);
    http_complete(r);
}

/* Hands st to verify_id_run: HTTP_DEFERRED (st is then the pool's), or HTTP_DONE answered. */
static http_result defer_verify(server *s, http_request *r, search_task *st, const double *q,
                                const double *partner)
{
    verify_task *t = calloc(1, sizeof *t);
    if (!t) {
        swkdd_error e = {0};
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        return fail(r, &e);
    }
    t->st = st;
    memcpy(t->q, q, sizeof t->q);
    memcpy(t->partner, partner, sizeof t->partner);
    if (defer_compute(s, r, verify_id_run, t) == 0)
        return HTTP_DEFERRED;
    free(t);
    return HTTP_DONE;
}

/* {"id": ...}: q becomes the record's vector and the record is excluded from the results.
 * Without verify, *query is set for the caller to answer; with it the search goes on on
 * the pool (HTTP_DEFERRED). HTTP_DONE with *query NULL: answered (an error). */
static http_result search_by_id(server *s, http_request *r, search_task *t, const json_t *id,
                                double *q, json_t **query)
{
    swkdd_error e = {0};
    const char *sid = json_string_value(id);
    *query = NULL;
    if (!sid) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "\"id\" must be a string");
        return fail(r, &e);
    }
    int found = id_valid(sid) ? skull_index_vector(registry_index(s->reg), sid, t->opt.variant,
                                                   q, &e)
                              : 0;
    double partner[INDEX_MAX_BINS];
    if (found == 1 && t->opt.verify > 0)
        found = skull_index_vector(registry_index(s->reg), sid, SHORTLIST_PARTNER, partner, &e);
    if (found < 0)
        return fail(r, &e);
    if (!found) {
        http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        return HTTP_DONE;
    }
    t->opt.filter.exclude_id = sid; /* the record itself is not a result, nor screened */
    http_audit_set(r, "targets", json_pack("[s]", sid));
    if (t->opt.verify > 0)
        return defer_verify(s, r, t, q, partner);
    json_t *stored = stored_record_warnings(s, sid, &e);
    if (stored && !(*query = json_pack("{s:s, s:o}", "id", sid, "warnings",
                                       query_warnings(r, stored))))
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
    return *query ? HTTP_DONE : fail(r, &e);
}

/* {"id": ...} or {"descriptor": {...}} with options as fields. */
static http_result search_json(server *s, http_request *r, search_task *t)
{
    swkdd_error e = {0};
    const char *key;
    json_t *v, *o = t->u.json;
    size_t size;
    const char *body = http_body(r, &size);
    char sha[65];
    sha256_hex(body, size, sha); /* a JSON query's identity: the body as sent */
    http_audit_set(r, "query_sha256", json_string(sha));
    json_object_foreach(o, key, v) {
        if (!strcmp(key, "id") || !strcmp(key, "descriptor"))
            continue;
        int rc = search_option_json(&t->opt, key, v, s->cfg.max_k, &e);
        if (rc < 0)
            return fail(r, &e);
        if (rc == 0) {
            app_error_set(&e, APP_ERR_BAD_REQUEST, "unknown field \"%.60s\"", key);
            return fail(r, &e);
        }
    }
    const json_t *id = json_object_get(o, "id"), *desc = json_object_get(o, "descriptor");
    if (!!id == !!desc) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "give exactly one of \"id\" and \"descriptor\"");
        return fail(r, &e);
    }
    if (check_verify_options(&t->opt, &e) < 0)
        return fail(r, &e);
    if (desc && t->opt.verify > 0) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "verify: a descriptor query has no mesh to "
                      "align; search with the mesh or with an enrolled id instead");
        return fail(r, &e);
    }
    double q[INDEX_MAX_BINS];
    json_t *query;
    if (id) {
        http_result done = search_by_id(s, r, t, id, q, &query);
        if (done != HTTP_DONE || !query)
            return done;
    } else {
        swkdd_descriptor *d = descriptor_from_json(desc, &e);
        if (!d || registry_check_descriptor(s->reg, d, &e) < 0) {
            swkdd_descriptor_free(d);
            return fail(r, &e);
        }
        swkdd_descriptor_comparable(d, t->opt.variant, q);
        query = json_pack("{s:b, s:o}", "descriptor", 1, "warnings",
                          query_warnings(r, descriptor_warnings_json(d)));
        swkdd_descriptor_free(d);
    }
    finish(r, ranked(s, &t->opt, q, NULL, &e), query, &e);
    return HTTP_DONE;
}

http_result route_search(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    search_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        return fail(r, &e);
    }
    t->srv = s;
    t->req = r;
    t->queued_ms = wall_ms();
    search_options_init(&t->opt);
    http_result res = HTTP_DONE;
    int bad = 0;
    for (int i = 0; i < http_query_count(r) && !bad; i++) {
        const char *k = http_query_key(r, i);
        if (!strcmp(k, "format") || !strcmp(k, "name"))
            continue;
        int rc = search_option_text(&t->opt, k, http_query_value(r, i), s->cfg.max_k, &e);
        if (rc == 0)
            app_error_set(&e, APP_ERR_BAD_REQUEST, "unknown query parameter \"%.60s\"", k);
        bad = rc <= 0;
    }
    if (bad || upload_read(r, ACCEPT_MESH | ACCEPT_MULTIPART | ACCEPT_JSON, "mesh", &t->u, &e) < 0 ||
        (t->u.kind != UPLOAD_JSON && check_verify_options(&t->opt, &e) < 0))
        http_error(r, &e, NULL);
    else if (t->u.kind == UPLOAD_JSON) {
        if ((res = search_json(s, r, t)) == HTTP_DEFERRED)
            return res; /* a search by id with verify: t is verify_id_run's now */
    } else if (t->u.kind == UPLOAD_MULTIPART && t->u.nparts != 1)
        http_fail(r, APP_ERR_BAD_REQUEST, "the search form takes one part, \"mesh\"", NULL);
    else if (defer_compute(s, r, search_mesh_run, t) == 0)
        return HTTP_DEFERRED;
    upload_free(&t->u);
    free(t);
    return res;
}
