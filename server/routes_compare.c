/*
 * routes_compare.c — POST /v1/compare: two skulls, similarity for every variant.
 *
 * Each side is an enrolled id (JSON {"a": id, "b": id}, or a form field) or a mesh (a
 * form file part named "a" / "b", computed on the pool). Enrolled ids use the index's
 * comparable vectors, so the numbers are exactly those a search reports. With align=true
 * (a query parameter or a JSON field) a is also superimposed onto b on the pool (an id's
 * original read back from the database) and the answer carries `alignment`, or with
 * deviations=ply is the vertex-coloured PLY of a in b's frame (routes_align.c).
 */
#include "routes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alignment_out.h"
#include "apperr.h"
#include "audit.h"
#include "calibration.h"
#include "descriptor_json.h"
#include "json_build.h"
#include "sha256.h"

typedef struct {
    char id[SKULL_ID_SIZE];
    const multipart_part *mesh; /* NULL for an id */
    double vec[SWKDD_VARIANT_COUNT][INDEX_MAX_BINS];
    json_t *about;
} side;

typedef struct {
    server *srv;
    http_request *req;
    upload u;
    side s[2];
    int align;
    align_deviations deviations;
} compare_task;

static void task_free(compare_task *t)
{
    upload_free(&t->u);
    json_decref(t->s[0].about);
    json_decref(t->s[1].about);
    free(t);
}

/* Fills the comparable vectors of an id side; 0 when the id is unknown, -1 error. */
static int side_from_id(server *s, side *d, swkdd_error *e)
{
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        int rc = id_valid(d->id) ? skull_index_vector(registry_index(s->reg), d->id, v, d->vec[v], e)
                                 : 0;
        if (rc <= 0)
            return rc;
    }
    json_t *stored = stored_record_warnings(s, d->id, e);
    if (!stored)
        return -1;
    if (!(d->about = json_pack("{s:s, s:o}", "id", d->id, "warnings", stored)))
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    return 1;
}

static int side_from_mesh(server *s, side *d, swkdd_error *e)
{
    double start = wall_ms();
    swkdd_descriptor *desc = swkdd_describe_bytes(d->mesh->data, d->mesh->size,
                                                  format_hint(d->mesh->filename, d->mesh->content_type),
                                                  &s->cfg.limits, registry_params(s->reg), e);
    metrics_compute(s->metrics, 0, (wall_ms() - start) / 1000.0, desc != NULL);
    if (!desc)
        return -1;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        swkdd_descriptor_comparable(desc, v, d->vec[v]);
    d->about = json_pack("{s:s, s:o, s:o, s:o}", "file", d->mesh->filename, "mesh",
                         mesh_stats_to_json(swkdd_descriptor_stats(desc)), "warnings",
                         descriptor_warnings_json(desc),
                         "timings_ms", timings_json(swkdd_descriptor_timings(desc)));
    swkdd_descriptor_free(desc);
    return 0;
}

/* The audit facts of a comparison: the ids compared; a mesh side's SHA-256 as the
 * query's (the first mesh's when both are meshes); the sides' warnings as codes. -1 when
 * an id could not be listed (out of memory): the row would not say what was compared. */
static int audit_sides(http_request *r, const side sides[2])
{
    json_t *ids = json_array(), *warned = NULL;
    int sha_set = 0, bad = 0;
    for (int i = 0; i < 2; i++)
        audit_add_warnings(&warned, i ? "b" : "a", json_object_get(sides[i].about, "warnings"));
    if (warned)
        http_audit_set(r, "warnings", warned);
    for (int i = 0; i < 2; i++)
        if (!sides[i].mesh) {
            jb_append(ids, json_string(sides[i].id), &bad);
        } else if (!sha_set++) {
            char sha[65];
            sha256_hex(sides[i].mesh->data, sides[i].mesh->size, sha);
            http_audit_set(r, "query_sha256", json_string(sha));
        }
    if ((ids = jb_done(ids, bad)))
        http_audit_set(r, "targets", ids);
    return ids ? 0 : -1;
}

static void answer(server *s, http_request *r, side sides[2], json_t *alignment)
{
    if (audit_sides(r, sides) < 0) {
        http_json(r, 200, NULL); /* 503 out_of_memory: nothing shown, so nothing to audit */
        return;
    }
    int bins = registry_params(s->reg)->bins;
    json_t *variants = json_object();
    int bad = 0;
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
        double d = swkdd_vector_distance(sides[0].vec[v], sides[1].vec[v], bins);
        jb_set(variants, swkdd_variant_name(v),
               json_pack("{s:f, s:f, s:o}", "distance", d, "similarity", exp(-d),
                         "calibration", calibration_json(v, exp(-d))),
               &bad);
    }
    variants = jb_done(variants, bad); /* NULL fails the pack: 503 out_of_memory */
    json_t *o = json_pack("{s:O, s:O, s:o, s:f}", "a", sides[0].about, "b", sides[1].about,
                          "variants", variants, "took_ms", http_elapsed_ms(r));
    if (alignment)
        jb_set(o, "alignment", alignment, &bad);
    http_json(r, 200, jb_done(o, bad));
}

/* A side's mesh for the alignment: the uploaded part parsed again, or the record's
 * original. NULL with why filled. */
static swkdd_mesh *side_mesh(server *s, const side *d, swkdd_error *why)
{
    swkdd_mesh *m = NULL;
    if (d->mesh)
        return swkdd_mesh_read(d->mesh->data, d->mesh->size,
                               format_hint(d->mesh->filename, d->mesh->content_type),
                               &s->cfg.limits, why);
    int found = enrolled_mesh(s, d->id, &m, why);
    if (found == 2)
        align_no_mesh_error(why, d->id);
    else if (found == 0)
        align_gone_error(why, d->id);
    return m;
}

/* a onto b; the PLY answer when deviations=ply asked for it (1: answered). */
static int align_sides(compare_task *t, json_t **out)
{
    swkdd_error why = {0};
    swkdd_mesh *a = side_mesh(t->srv, &t->s[0], &why);
    swkdd_mesh *b = a ? side_mesh(t->srv, &t->s[1], &why) : NULL;
    swkdd_alignment *al = NULL;
    if (b)
        al = swkdd_align_meshes(a, b, NULL, &why);
    int answered = 0;
    if (al && t->deviations == DEVIATIONS_PLY) {
        char *ply = NULL;
        size_t size = 0;
        json_t *fig = alignment_to_json(al, 0);
        char *header = fig ? jb_dumps(fig, JSON_COMPACT) : NULL;
        if (header && alignment_ply(a, al, &ply, &size) == 0) {
            http_add_header(t->req, "Content-Disposition", "attachment; filename=\"alignment.ply\"");
            http_add_header(t->req, "X-Swkdd-Alignment", header);
            http_bytes(t->req, 200, "model/ply", ply, size);
        } else {
            http_json(t->req, 200, NULL); /* 503 out_of_memory */
        }
        free(header);
        json_decref(fig);
        answered = 1;
    } else if (al) {
        *out = alignment_to_json(al, t->deviations == DEVIATIONS_ARRAY);
        int bad = !*out;
        jb_set(*out, "moving", json_string("a"), &bad);
        jb_set(*out, "fixed", json_string("b"), &bad);
        if (bad) {
            json_decref(*out);
            *out = NULL;
            http_json(t->req, 200, NULL);
            answered = 1;
        }
    } else if (t->deviations == DEVIATIONS_PLY) {
        /* 422 whatever kept the alignment from being made: the request was well formed */
        http_fail_status(t->req, 422, why.code ? why.code : APP_ERR_NO_MESH,
                         why.code ? why.text : "no alignment", NULL);
        answered = 1;
    } else {
        *out = align_failed_json(&why);
    }
    swkdd_alignment_free(al);
    swkdd_mesh_free(a);
    swkdd_mesh_free(b);
    return answered;
}

static void compare_run(void *arg)
{
    compare_task *t = arg;
    swkdd_error e = {0};
    int ok = 1;
    for (int i = 0; i < 2 && ok; i++)
        if (t->s[i].mesh && side_from_mesh(t->srv, &t->s[i], &e) < 0) {
            char text[SWKDD_ERROR_TEXT_LENGTH];
            snprintf(text, sizeof text, "%s", e.text);
            snprintf(e.text, sizeof e.text, "mesh %c: %.200s", 'a' + i, text);
            http_error(t->req, &e, NULL);
            audit_sides(t->req, t->s);
            ok = 0;
        }
    json_t *alignment = NULL;
    if (ok && t->align) {
        if (audit_sides(t->req, t->s) < 0) {
            http_json(t->req, 200, NULL);
            ok = 0;
        } else if (align_sides(t, &alignment)) {
            ok = 0;
        }
    }
    if (ok)
        answer(t->srv, t->req, t->s, alignment);
    http_request *r = t->req;
    task_free(t);
    http_complete(r);
}

/* Reads the two sides from JSON or the form; 1 ready, 0 answered (error), 2 deferred
 * work needed. */
static int read_sides(server *s, http_request *r, compare_task *t, swkdd_error *e)
{
    static const char *names[2] = {"a", "b"};
    if (t->u.kind == UPLOAD_JSON) {
        const char *key;
        json_t *v;
        json_object_foreach(t->u.json, key, v) {
            if (!strcmp(key, "align") && !json_is_boolean(v))
                return app_error_set(e, APP_ERR_BAD_REQUEST, "\"align\" must be true or false");
            if (!strcmp(key, "align"))
                t->align = json_is_true(v);
            else if (!strcmp(key, "deviations") && !json_is_string(v))
                return app_error_set(e, APP_ERR_BAD_REQUEST,
                                     "\"deviations\" must be array, none or ply");
            else if (!strcmp(key, "deviations") &&
                     align_deviations_text(json_string_value(v), &t->deviations, e) < 0)
                return -1;
            else if (strcmp(key, "a") && strcmp(key, "b") && strcmp(key, "deviations"))
                return app_error_set(e, APP_ERR_BAD_REQUEST, "unknown field \"%.60s\"", key);
        }
    } else if (t->u.nparts != 2) {
        return app_error_set(e, APP_ERR_BAD_REQUEST, "the compare form takes two parts, a and b");
    }
    int meshes = 0;
    for (int i = 0; i < 2; i++) {
        side *d = &t->s[i];
        if (t->u.kind == UPLOAD_JSON) {
            const char *id = json_string_value(json_object_get(t->u.json, names[i]));
            if (!id)
                return app_error_set(e, APP_ERR_BAD_REQUEST, "\"%s\" must be a skull id", names[i]);
            snprintf(d->id, sizeof d->id, "%s", strlen(id) < sizeof d->id ? id : "");
        } else {
            const multipart_part *p = multipart_find(t->u.parts, t->u.nparts, names[i]);
            if (!p)
                return app_error_set(e, APP_ERR_BAD_REQUEST, "the form has no part \"%s\"", names[i]);
            if (p->has_filename) {
                if (!p->size)
                    return upload_empty(e);
                d->mesh = p;
                meshes++;
                continue;
            }
            snprintf(d->id, sizeof d->id, "%.*s", (int)(p->size < sizeof d->id ? p->size : 0), p->data);
        }
        int found = side_from_id(s, d, e);
        if (found < 0)
            return -1;
        if (!found) {
            http_fail(r, APP_ERR_NOT_FOUND, i ? "no skull with id b" : "no skull with id a", NULL);
            return 0;
        }
    }
    if (t->deviations != DEVIATIONS_ARRAY && !t->align)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "deviations needs align=true");
    return meshes || t->align ? 2 : 1;
}

/* align and deviations from the query; the JSON body may set them again. */
static int compare_query(http_request *r, compare_task *t, swkdd_error *e)
{
    static const char *const allowed[] = {"align", "deviations", NULL};
    if (query_check(r, allowed, NULL, e) < 0)
        return -1;
    for (int i = 0; i < http_query_count(r); i++) {
        const char *k = http_query_key(r, i), *v = http_query_value(r, i);
        if (!strcmp(k, "align") && align_flag_text(k, v, &t->align, e) < 0)
            return -1;
        if (!strcmp(k, "deviations") && align_deviations_text(v, &t->deviations, e) < 0)
            return -1;
    }
    return 0;
}

http_result route_compare(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    compare_task *t = calloc(1, sizeof *t);
    if (!t) {
        app_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    t->srv = s;
    t->req = r;
    int rc = -1;
    if (compare_query(r, t, &e) < 0 ||
        upload_read(r, ACCEPT_MULTIPART | ACCEPT_JSON, NULL, &t->u, &e) < 0 ||
        (rc = read_sides(s, r, t, &e)) < 0)
        http_error(r, &e, NULL);
    else if (rc == 1)
        answer(s, r, t->s, NULL);
    else if (rc == 2 && defer_compute(s, r, compare_run, t) == 0)
        return HTTP_DEFERRED;
    task_free(t);
    return HTTP_DONE;
}
