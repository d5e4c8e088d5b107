/*
 * routes.h — what the route files share: reading uploads (raw mesh, multipart form,
 * JSON) with strict query parameters, search options, compute hand-off, JSON helpers.
 */
#ifndef SWKDD_ROUTES_H
#define SWKDD_ROUTES_H

#include <jansson.h>

#include "index.h"
#include "multipart.h"
#include "search.h"
#include "server.h"

/* What a request body turned out to be. */
typedef enum { UPLOAD_NONE = 0, UPLOAD_MESH, UPLOAD_MULTIPART, UPLOAD_JSON } upload_kind;

typedef struct {
    upload_kind kind;
    const char *data; /* the mesh bytes (into the request body) */
    size_t size;
    swkdd_format hint;
    char name[MULTIPART_NAME_MAX];
    json_t *json;     /* UPLOAD_JSON: the parsed body (owned) */
    multipart_part parts[MULTIPART_MAX_PARTS];
    int nparts;
} upload;

enum { ACCEPT_MESH = 1, ACCEPT_MULTIPART = 2, ACCEPT_JSON = 4 };

/* Classifies and parses the body by Content-Type. The mesh of a multipart body is its
 * part named `mesh_part` (NULL: the caller looks at the parts itself). */
int upload_read(http_request *r, unsigned accept, const char *mesh_part, upload *u,
                swkdd_error *e);
void upload_free(upload *u);
/* The one error for an empty file, whichever route and body form brought it: 400
 * bad_request "the uploaded file is empty (0 bytes)". Returns -1. */
int upload_empty(swkdd_error *e);
/* The format hint of a file name / Content-Type / ?format= value. */
swkdd_format format_hint(const char *name, const char *content_type);

/* Fails with 400 naming the first query parameter that is neither in `allowed` (NULL
 * terminated) nor a metadata key (when meta != NULL, which then receives them). */
int query_check(http_request *r, const char *const *allowed, skull_meta *meta, swkdd_error *e);

/* Search options from query parameters and, for JSON bodies, fields of the body. */
typedef struct {
    int k;
    swkdd_variant variant;
    double min_similarity; /* 0 = none */
    int verify;            /* align the top `verify` results to the query (0 = none) */
    int rank_verified;     /* rank_by=verified: those reordered by their alignment */
    index_filter filter;
    char sex[16], tag[256], label_prefix[256], population[256], case_number[256];
} search_options;

void search_options_init(search_options *o);
/* One option by name from text (query) or JSON; 1 used, 0 not an option key, -1 bad. */
int search_option_text(search_options *o, const char *key, const char *value, int max_k,
                       swkdd_error *e);
int search_option_json(search_options *o, const char *key, const json_t *value, int max_k,
                       swkdd_error *e);
extern const char *const SEARCH_QUERY_KEYS[];

/* An enrolled record's warnings as stored (what its upload said: open_border and the rest),
 * for a query or a side given by id: a read of its row's statistics, since the index keeps
 * only what coarse_mesh needs. [] when the id is gone; NULL and e set when the read fails. */
json_t *stored_record_warnings(server *s, const char *id, swkdd_error *e);

/* ---- verification by alignment (routes_align.c) ---- */
typedef enum { DEVIATIONS_ARRAY = 0, DEVIATIONS_NONE, DEVIATIONS_PLY } align_deviations;
/* align=true|false|1|0 and deviations=array|none|ply; 1, or -1 with a 400 naming key. */
int align_flag_text(const char *key, const char *v, int *out, swkdd_error *e);
int align_deviations_text(const char *v, align_deviations *out, swkdd_error *e);
/* An enrolled record's original as a mesh: 1 (*out set), 0 no such id, 2 the record has
 * no original (enrolled from a descriptor), -1 error (it could not be read or parsed). */
int enrolled_mesh(server *s, const char *id, swkdd_mesh **out, swkdd_error *e);
/* The same with the record itself in rec (its stats, its warnings: record.h) when found;
 * free rec with record_free whatever the outcome. */
int enrolled_original(server *s, const char *id, skull_record *rec, swkdd_mesh **out,
                      swkdd_error *e);
/* Why a record's alignment cannot be made: it has no mesh (APP_ERR_NO_MESH), it is gone
 * (APP_ERR_NOT_FOUND); -1. */
int align_no_mesh_error(swkdd_error *e, const char *id);
int align_gone_error(swkdd_error *e, const char *id);
/* The {"error": code, "message"} object that stands in for an alignment. */
json_t *align_failed_json(const swkdd_error *e);
/* Adds "verification" (the query aligned onto each record's original; or an error object
 * such as no_mesh) to the results that res's "shortlist" names (search_shortlist, which
 * made them all rows), "descriptor_rank" (the row's rank before any reordering) to every
 * result, "verified" (how many rows were aligned or tried) and "rank_by" to res; with
 * by_verified reorders the rows (verified ones first, by median distance; then the rest
 * of the shortlist, then the others, in descriptor order) and renumbers "rank". With
 * partial (a query with an open border) the alignments search from more starts
 * (swkdd_align_params.partial). On the compute pool only. */
int verify_results(server *s, json_t *res, const swkdd_mesh *query, int by_verified,
                   int partial, swkdd_error *e);

/* Hands a task to the compute pool; on a full queue answers 503 with Retry-After and
 * returns -1 (the caller frees its task). */
int defer_compute(server *s, http_request *r, pool_fn fn, void *task);
/* An id from the path or a body, checked for shape (404 material when bad). */
int id_valid(const char *id);

#endif
