/*
 * routes_align.c — verification by alignment for POST /v1/compare (align=true) and
 * POST /v1/search (verify=N, rank_by=verified): the options, an enrolled record's
 * original read back as a mesh, and the `alignment` / `verification` objects
 * (core/align.c through common/alignment_out.c) with each verified row's open-set
 * decision (open_set_json.h). Runs on the compute pool only.
 */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alignment_out.h"
#include "apperr.h"
#include "json_build.h"
#include "open_set_json.h"
#include "verification_score.h"

int align_flag_text(const char *key, const char *v, int *out, swkdd_error *e)
{
    if (!strcmp(v, "true") || !strcmp(v, "1"))
        *out = 1;
    else if (!strcmp(v, "false") || !strcmp(v, "0"))
        *out = 0;
    else
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s=%.40s: not true or false", key, v);
    return 1;
}

int align_deviations_text(const char *v, align_deviations *out, swkdd_error *e)
{
    if (!strcmp(v, "array"))
        *out = DEVIATIONS_ARRAY;
    else if (!strcmp(v, "none"))
        *out = DEVIATIONS_NONE;
    else if (!strcmp(v, "ply"))
        *out = DEVIATIONS_PLY;
    else
        return app_error_set(e, APP_ERR_BAD_REQUEST,
                             "deviations=%.40s: not one of array, none, ply", v);
    return 1;
}

int enrolled_original(server *s, const char *id, skull_record *rec, swkdd_mesh **out,
                      swkdd_error *e)
{
    *out = NULL;
    memset(rec, 0, sizeof *rec);
    if (!id_valid(id))
        return 0;
    void *bytes;
    size_t size;
    int found = registry_get_original(s->reg, id, rec, &bytes, &size, e);
    if (found <= 0)
        return found;
    if (bytes)
        *out = swkdd_mesh_read(bytes, size, swkdd_format_from_name(rec->mesh_format),
                               &s->cfg.limits, e);
    free(bytes);
    return !bytes ? 2 : *out ? 1 : -1;
}

int enrolled_mesh(server *s, const char *id, swkdd_mesh **out, swkdd_error *e)
{
    skull_record rec;
    int found = enrolled_original(s, id, &rec, out, e);
    record_free(&rec);
    return found;
}

int align_no_mesh_error(swkdd_error *e, const char *id)
{
    return app_error_set(e, APP_ERR_NO_MESH,
                         "%s was enrolled from a descriptor alone: no mesh is stored to align", id);
}

int align_gone_error(swkdd_error *e, const char *id)
{
    return app_error_set(e, APP_ERR_NOT_FOUND, "%s is no longer enrolled", id);
}

json_t *align_failed_json(const swkdd_error *e)
{
    return json_pack("{s:s, s:s}", "error", app_error_code_name(e->code), "message", e->text);
}

/* The verification of one result: the query aligned onto the record's original. */
static json_t *verify_one(server *s, const char *id, const swkdd_mesh *query, int partial,
                          double *score)
{
    swkdd_error e = {0};
    swkdd_mesh *m = NULL;
    *score = -1.0;
    int found = enrolled_mesh(s, id, &m, &e);
    if (found == 0)
        align_gone_error(&e, id);
    else if (found == 2)
        align_no_mesh_error(&e, id);
    if (found != 1)
        return align_failed_json(&e);
    swkdd_align_params p;
    swkdd_align_params_init(&p);
    p.partial = partial;
    swkdd_alignment *a = swkdd_align_meshes(query, m, &p, &e);
    if (a)
        *score = verification_score(a, query, m);
    swkdd_mesh_free(m);
    if (!a)
        return align_failed_json(&e);
    json_t *o = alignment_to_json(a, 0);
    swkdd_alignment_free(a);
    return o;
}

typedef struct {
    json_t *row;
    double score; /* < 0: not verified */
    int listed;   /* one of the shortlist's (verified, or its alignment failed) */
    int rank;     /* in the descriptor's order */
} verified_row;

/* Verified rows first by their median distance, then the rest of the shortlist (whose
 * alignment could not be made), then the others, each in the descriptor's order. */
static int by_verification(const void *a, const void *b)
{
    const verified_row *x = a, *y = b;
    int xs = x->score >= 0, ys = y->score >= 0;
    if (xs != ys)
        return ys - xs;
    if (xs && x->score != y->score)
        return x->score < y->score ? -1 : 1;
    if (x->listed != y->listed)
        return y->listed - x->listed;
    return x->rank - y->rank;
}

static int shortlisted(const json_t *list, const char *id)
{
    size_t i;
    json_t *v;
    json_array_foreach(list, i, v)
        if (!strcmp(json_string_value(v) ?: "", id))
            return 1;
    return 0;
}

int verify_results(server *s, json_t *res, const swkdd_mesh *query, int by_verified,
                   int partial, swkdd_error *e)
{
    json_t *results = json_object_get(res, "results"), *list = json_object_get(res, "shortlist");
    size_t n = json_array_size(results), filled = 0;
    verified_row *rows = calloc(n ? n : 1, sizeof *rows);
    int bad = !rows, verified = 0;
    for (; filled < n && !bad; filled++) {
        json_t *row = json_array_get(results, filled);
        const char *id = json_string_value(json_object_get(row, "id"));
        int rank = (int)json_integer_value(json_object_get(row, "rank"));
        rows[filled] = (verified_row){json_incref(row), -1.0, id && shortlisted(list, id), rank};
        jb_set(row, "descriptor_rank", json_integer(rank), &bad);
        if (rows[filled].listed) {
            json_t *v = verify_one(s, id, query, partial, &rows[filled].score);
            if (v)
                open_set_row_fields(&s->open_set, rows[filled].score, v, &bad);
            jb_set(row, "verification", v, &bad);
            verified++;
        }
    }
    if (by_verified && !bad) {
        qsort(rows, n, sizeof *rows, by_verification);
        for (size_t i = 0; i < n && !bad; i++) {
            bad |= json_array_set(results, i, rows[i].row) < 0;
            jb_set(rows[i].row, "rank", json_integer((json_int_t)i + 1), &bad);
        }
    }
    for (size_t i = 0; rows && i < filled; i++)
        json_decref(rows[i].row);
    free(rows);
    jb_set(res, "verified", json_integer(verified), &bad);
    jb_set(res, "rank_by", json_string(by_verified ? "verified" : "similarity"), &bad);
    jb_set(res, "open_set", open_set_answer_json(&s->open_set, verified), &bad);
    if (bad)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (verification)");
    return 0;
}
