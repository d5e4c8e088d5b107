/*
 * routes_compare.c — POST /v1/compare: two skulls, similarity for every variant.
 *
 * Each side is an enrolled id (JSON {"a": id, "b": id}, or a form field) or a mesh (a
 * form file part named "a" / "b", computed on the pool). Enrolled ids use the index's
 * comparable vectors, so the numbers are exactly those a search reports.
 */
#include "routes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "audit.h"
#include "calibration.h"
#include "descriptor_json.h"
#include "internal.h"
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
} compare_task;

static void task_free(compare_task *t)
{
    upload_free(&t->u);
    json_decref(t->s[0].about);
    json_decref(t->s[1].about);
    free(t);
}

/* Fills the comparable vectors of an id side; 0 when the id is unknown. */
static int side_from_id(server *s, side *d)
{
    for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
        if (!id_valid(d->id) || !skull_index_vector(registry_index(s->reg), d->id, v, d->vec[v]))
            return 0;
    d->about = json_pack("{s:s, s:o}", "id", d->id, "warnings",
                         index_record_warnings(s, d->id));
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

static void answer(server *s, http_request *r, side sides[2])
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
    http_json(r, 200, json_pack("{s:O, s:O, s:o, s:f}", "a", sides[0].about, "b",
                                sides[1].about, "variants", variants, "took_ms",
                                http_elapsed_ms(r)));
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
    if (ok)
        answer(t->srv, t->req, t->s);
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
        json_object_foreach(t->u.json, key, v)
            if (strcmp(key, "a") && strcmp(key, "b"))
                return swkdd_error_set(e, APP_ERR_BAD_REQUEST, "unknown field \"%.60s\"", key);
    } else if (t->u.nparts != 2) {
        return swkdd_error_set(e, APP_ERR_BAD_REQUEST, "the compare form takes two parts, a and b");
    }
    int meshes = 0;
    for (int i = 0; i < 2; i++) {
        side *d = &t->s[i];
        if (t->u.kind == UPLOAD_JSON) {
            const char *id = json_string_value(json_object_get(t->u.json, names[i]));
            if (!id)
                return swkdd_error_set(e, APP_ERR_BAD_REQUEST, "\"%s\" must be a skull id", names[i]);
            snprintf(d->id, sizeof d->id, "%s", strlen(id) < sizeof d->id ? id : "");
        } else {
            const multipart_part *p = multipart_find(t->u.parts, t->u.nparts, names[i]);
            if (!p)
                return swkdd_error_set(e, APP_ERR_BAD_REQUEST, "the form has no part \"%s\"", names[i]);
            if (p->has_filename) {
                d->mesh = p;
                meshes++;
                continue;
            }
            snprintf(d->id, sizeof d->id, "%.*s", (int)(p->size < sizeof d->id ? p->size : 0), p->data);
        }
        if (!side_from_id(s, d)) {
            http_fail(r, 404, "not_found", i ? "no skull with id b" : "no skull with id a", NULL);
            return 0;
        }
    }
    return meshes ? 2 : 1;
}

http_result route_compare(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    compare_task *t = calloc(1, sizeof *t);
    if (!t) {
        swkdd_error_set(&e, SWKDD_ERR_NOMEM, "out of memory");
        http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    t->srv = s;
    t->req = r;
    int rc = -1;
    if (query_check(r, NULL, NULL, &e) < 0 ||
        upload_read(r, ACCEPT_MULTIPART | ACCEPT_JSON, NULL, &t->u, &e) < 0 ||
        (rc = read_sides(s, r, t, &e)) < 0)
        http_error(r, &e, NULL);
    else if (rc == 1)
        answer(s, r, t->s);
    else if (rc == 2 && defer_compute(s, r, compare_run, t) == 0)
        return HTTP_DEFERRED;
    task_free(t);
    return HTTP_DONE;
}
