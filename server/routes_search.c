/*
 * routes_search.c — POST /v1/search (POST /v1/compare is routes_compare.c).
 *
 * The query skull is a mesh (raw or the "mesh" form part; its descriptor is computed on
 * the pool, so the request is deferred), an enrolled id, or a descriptor object; the
 * ranking itself is the search service's (search.h: the index's exact scan). Options come from query parameters and, for
 * JSON bodies, from fields of the body (the body wins). With verify=N the shortlist of N
 * (search.h, search_shortlist) is then aligned to the query's mesh on the pool
 * (routes_align.c).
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
        /* an open border: the wider search's shortlist instead of the two rankings' */
        int wide = t->opt.verify > 0 && screen_wanted(swkdd_descriptor_warnings(d));
        json_t *res = wide ? search_ranked(s->reg, t->opt.variant, t->opt.k, t->opt.min_similarity,
                                           &t->opt.filter, q, &e)
                           : ranked(s, &t->opt, q, partner, &e);
        swkdd_mesh *m = NULL;
        if (res && t->opt.verify > 0 &&
            (!(m = swkdd_mesh_read(t->u.data, t->u.size, t->u.hint, &s->cfg.limits, &e)) ||
             (wide && search_screen(s, res, &t->opt, q, m, &e) < 0))) {
            json_decref(res);
            res = NULL;
        }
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

/* A search by id with verify=N: the ranking is done; the alignments run on the pool with
 * the record's original as the query mesh. */
typedef struct {
    server *srv;
    http_request *req;
    int verify, rank_verified;
    json_t *res, *query;
    char id[SKULL_ID_SIZE];
} verify_task;

static void verify_id_run(void *arg)
{
    verify_task *t = arg;
    swkdd_error e = {0};
    swkdd_mesh *m = NULL;
    int found = enrolled_mesh(t->srv, t->id, &m, &e);
    if (found == 1) {
        finish(t->req, verify_search(t->srv, t->verify, t->rank_verified, t->res, m, 0, &e), t->query,
               &e);
    } else {
        json_decref(t->res);
        json_decref(t->query);
        if (found == 2)
            http_fail(t->req, APP_ERR_NO_MESH,
                      "the query record was enrolled from a descriptor alone: no mesh is "
                      "stored to align (verify needs one)", NULL);
        else if (found == 0)
            http_fail(t->req, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
        else
            http_error(t->req, &e, NULL);
    }
    swkdd_mesh_free(m);
    http_request *r = t->req;
    free(t);
    http_complete(r);
}

static http_result defer_verify(server *s, http_request *r, const search_task *st, json_t *res,
                                json_t *query, const char *id)
{
    swkdd_error e = {0};
    verify_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        json_decref(res);
        json_decref(query);
        return fail(r, &e);
    }
    *t = (verify_task){s, r, st->opt.verify, st->opt.rank_verified, res, query, ""};
    snprintf(t->id, sizeof t->id, "%s", id);
    if (defer_compute(s, r, verify_id_run, t) == 0)
        return HTTP_DEFERRED;
    json_decref(res);
    json_decref(query);
    free(t);
    return HTTP_DONE;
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
        const char *sid = json_string_value(id);
        if (!sid) {
            app_error_set(&e, APP_ERR_BAD_REQUEST, "\"id\" must be a string");
            return fail(r, &e);
        }
        int found = id_valid(sid) ? skull_index_vector(registry_index(s->reg), sid,
                                                       t->opt.variant, q, &e)
                                  : 0;
        if (found < 0)
            return fail(r, &e);
        if (!found) {
            http_fail(r, APP_ERR_NOT_FOUND, "no skull with this id", NULL);
            return HTTP_DONE;
        }
        t->opt.filter.exclude_id = sid; /* the record itself is not a result */
        http_audit_set(r, "targets", json_pack("[s]", sid));
        query = json_pack("{s:s, s:o}", "id", sid, "warnings",
                          query_warnings(r, index_record_warnings(s, sid)));
        if (t->opt.verify > 0) {
            double partner[INDEX_MAX_BINS];
            json_t *res = skull_index_vector(registry_index(s->reg), sid, SHORTLIST_PARTNER,
                                             partner, &e) == 1
                              ? ranked(s, &t->opt, q, partner, &e)
                              : NULL;
            if (!res && !e.code)
                app_error_set(&e, APP_ERR_NOT_FOUND, "no skull with this id");
            if (!res) {
                json_decref(query);
                return fail(r, &e);
            }
            return defer_verify(s, r, t, res, query, sid);
        }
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
    else if (t->u.kind == UPLOAD_JSON)
        res = search_json(s, r, t);
    else if (t->u.kind == UPLOAD_MULTIPART && t->u.nparts != 1)
        http_fail(r, APP_ERR_BAD_REQUEST, "the search form takes one part, \"mesh\"", NULL);
    else if (defer_compute(s, r, search_mesh_run, t) == 0)
        return HTTP_DEFERRED;
    upload_free(&t->u);
    free(t);
    return res;
}
