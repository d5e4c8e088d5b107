/*
 * routes.h — what the route files share: reading uploads (raw mesh, multipart form,
 * JSON) with strict query parameters, search options, compute hand-off, JSON helpers.
 */
#ifndef SWKDD_ROUTES_H
#define SWKDD_ROUTES_H

#include <jansson.h>

#include "index.h"
#include "multipart.h"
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

/* Runs the search and builds the response object (results + stats). */
json_t *search_run(server *s, const search_options *o, const double *query, swkdd_error *e);
/* One result row as the API gives it: rank, id, similarity, distance, the metadata but
 * notes, and the warnings of the record (from the vertex count the index keeps and the
 * database's parameters p). Shared with `swkdd search --db`. */
/* One result row: rank, id, similarity, distance, its percentile among the `enrolled`
 * skulls, the calibration of its similarity (calibration.h), metadata, warnings. */
json_t *index_hit_json(const index_hit *h, int rank, size_t enrolled, swkdd_variant v,
                       const swkdd_params *p);
/* An enrolled record's warnings from what the index keeps ([] when the id is gone). */
json_t *index_record_warnings(server *s, const char *id);

/* Hands a task to the compute pool; on a full queue answers 503 with Retry-After and
 * returns -1 (the caller frees its task). */
int defer_compute(server *s, http_request *r, pool_fn fn, void *task);

/* Descriptor timings as {"parse", "clean", ...} milliseconds. */
json_t *timings_json(const swkdd_timings *t);
/* An id from the path or a body, checked for shape (404 material when bad). */
int id_valid(const char *id);

#endif
