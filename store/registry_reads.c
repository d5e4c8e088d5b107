/*
 * registry_reads.c — the typed reads of the registry (see registry.h): one store call on
 * a reader connection taken from the pool and given back, so that no caller writes a
 * context struct and a callback for one read.
 */
#include "registry.h"


/* The connection back to the pool; rc passed through. */
static int released(registry *g, store_conn *c, int rc)
{
    if (c)
        store_release(registry_store(g), c);
    return rc;
}

int registry_get_record(registry *g, const char *id, unsigned flags, skull_record *out,
                        swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? store_skull_get(c, id, flags, out, e) : -1);
}

int registry_get_warnings(registry *g, const char *id, json_t **out, swkdd_error *e)
{
    *out = NULL;
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? store_skull_warnings(c, id, out, e) : -1);
}

int registry_get_original(registry *g, const char *id, skull_record *rec, void **bytes,
                          size_t *size, swkdd_error *e)
{
    *bytes = NULL;
    *size = 0;
    store_conn *c = store_reader(registry_store(g), e);
    int found = c ? store_skull_get(c, id, 0, rec, e) : -1;
    if (found > 0 && (found = store_skull_mesh(c, id, bytes, size, e)) <= 0)
        record_free(rec); /* gone in between, or unreadable */
    return released(g, c, found);
}

int registry_list(registry *g, const skull_filter *f, int64_t after, int limit,
                  skull_record **out, int *count, int64_t *next, int64_t *total, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    int rc = c ? store_skull_count(c, f, total, e) : -1;
    if (rc >= 0)
        rc = store_skull_list(c, f, after, limit, out, count, next, e);
    return released(g, c, rc);
}

int registry_get_preview(registry *g, const char *id, int which, void **bytes, size_t *size,
                         swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? store_preview_get(c, id, which, bytes, size, e) : -1);
}

int registry_verify_key(registry *g, const char *key, api_key_info *out, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? apikey_verify(c, key, out, e) : -1);
}

int registry_count_keys(registry *g, int64_t *n, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? apikey_count_valid(c, n, e) : -1);
}

int registry_list_keys(registry *g, api_key_info **out, int *n, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? apikey_list(c, out, n, e) : -1);
}

/* For the reads that answer JSON (NULL on error). */
static json_t *released_json(registry *g, store_conn *c, json_t *rows)
{
    released(g, c, 0);
    return rows;
}

json_t *registry_audit_query(registry *g, const audit_filter *f, int64_t *next, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released_json(g, c, c ? audit_query(c, f, next, e) : NULL);
}

json_t *registry_job_list(registry *g, int limit, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released_json(g, c, c ? store_job_list_json(c, limit, e) : NULL);
}

int registry_active_jobs(registry *g, int64_t **pks, int *n, swkdd_error *e)
{
    store_conn *c = store_reader(registry_store(g), e);
    return released(g, c, c ? store_job_active(c, pks, n, e) : -1);
}
