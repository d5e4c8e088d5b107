/*
 * routes_audit.c — GET /v1/audit and the key management routes (POST/GET /v1/keys,
 * DELETE /v1/keys/{name}), all for admin keys.
 *
 * The audit log is read-only through the API: there is no route that changes or removes
 * a row, and the schema's triggers refuse it underneath. A key created here is in the
 * 201 answer only (never in the log: request lines carry the path, not the body).
 */
#include "routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "auth.h"

static http_result fail(http_request *r, const swkdd_error *e)
{
    http_error(r, e, NULL);
    return HTTP_DONE;
}

typedef struct {
    audit_filter f;
    int64_t next;
    json_t *rows;
} audit_ctx;

static int int_param(http_request *r, const char *key, long long lo, long long hi,
                     long long *out, swkdd_error *e)
{
    const char *v = http_query(r, key);
    if (!v)
        return 0;
    char *end;
    long long x = strtoll(v, &end, 10);
    if (end == v || *end || x < lo || x > hi)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s=%.40s: not an integer in [%lld, %lld]",
                             key, v, lo, hi);
    *out = x;
    return 0;
}

http_result route_audit_list(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    static const char *const allowed[] = {"since", "until", "key", "action", "target",
                                          "cursor", "limit", NULL};
    audit_ctx a;
    memset(&a, 0, sizeof a);
    long long limit = 100, cursor = 0;
    if (query_check(r, allowed, NULL, &e) < 0 ||
        int_param(r, "limit", 1, 1000, &limit, &e) < 0 ||
        int_param(r, "cursor", 0, INT64_MAX, &cursor, &e) < 0)
        return fail(r, &e);
    a.f.since = http_query(r, "since");
    a.f.until = http_query(r, "until");
    a.f.key = http_query(r, "key");
    a.f.action = http_query(r, "action");
    a.f.target = http_query(r, "target");
    a.f.after = cursor;
    a.f.limit = (int)limit;
    if (a.f.action && !audit_action_valid(a.f.action)) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "action=%.40s is not an audited action", a.f.action);
        return fail(r, &e);
    }
    if (!(a.rows = registry_audit_query(s->reg, &a.f, &a.next, &e)))
        return fail(r, &e);
    char next[32];
    snprintf(next, sizeof next, "%lld", (long long)a.next);
    http_json(r, 200, json_pack("{s:o, s:o}", "audit", a.rows, "next_cursor",
                                a.next ? json_string(next) : json_null()));
    return HTTP_DONE;
}

static json_t *key_json(const api_key_info *k)
{
    return json_pack("{s:s, s:s, s:s, s:o}", "name", k->name, "role", api_role_name(k->role),
                     "created_at", k->created_at, "revoked_at",
                     k->revoked_at[0] ? json_string(k->revoked_at) : json_null());
}

http_result route_keys_create(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    upload u;
    if (query_check(r, NULL, NULL, &e) < 0 || upload_read(r, ACCEPT_JSON, NULL, &u, &e) < 0)
        return fail(r, &e);
    const char *key_name, *role_name = NULL;
    json_t *v;
    json_object_foreach(u.json, key_name, v)
        if (strcmp(key_name, "name") && strcmp(key_name, "role")) {
            app_error_set(&e, APP_ERR_BAD_REQUEST, "unknown field \"%.60s\"", key_name);
            upload_free(&u);
            return fail(r, &e);
        }
    const char *name = json_string_value(json_object_get(u.json, "name"));
    role_name = json_string_value(json_object_get(u.json, "role"));
    int role = api_role_from_name(role_name);
    if (!name || !role) {
        app_error_set(&e, APP_ERR_BAD_REQUEST, "give {\"name\": NAME, \"role\": \"reader\", "
                      "\"writer\" or \"admin\"}");
        upload_free(&u);
        return fail(r, &e);
    }
    request_audit ra;
    request_audit_init(&ra, r, "key_create", 201, NULL);
    char key[API_KEY_SIZE];
    api_key_info info;
    int rc = apikey_create_audited(registry_store(s->reg), &ra.a, name, role, key, &info, &e);
    upload_free(&u);
    if (rc < 0) {
        if (e.code == APP_ERR_CONFLICT)
            http_fail(r, APP_ERR_CONFLICT, e.text, NULL);
        else
            http_error(r, &e, NULL);
        return HTTP_DONE;
    }
    request_audit_written(r);
    json_t *o = key_json(&info);
    json_object_set_new(o, "key", json_string(key));
    memset(key, 0, sizeof key);
    http_log_field(r, "created_key", json_string(info.name));
    http_json(r, 201, o);
    return HTTP_DONE;
}

typedef struct {
    api_key_info *keys;
    int n;
} list_ctx;

http_result route_keys_list(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    list_ctx l = {NULL, 0};
    if (query_check(r, NULL, NULL, &e) < 0 || registry_list_keys(s->reg, &l.keys, &l.n, &e) < 0)
        return fail(r, &e);
    json_t *arr = json_array();
    for (int i = 0; i < l.n; i++)
        json_array_append_new(arr, key_json(&l.keys[i]));
    free(l.keys);
    http_json(r, 200, json_pack("{s:o}", "keys", arr));
    return HTTP_DONE;
}

http_result route_keys_revoke(void *ctx, http_request *r)
{
    server *s = ctx;
    swkdd_error e = {0};
    const char *name = http_param(r);
    if (query_check(r, NULL, NULL, &e) < 0)
        return fail(r, &e);
    request_audit ra;
    request_audit_init(&ra, r, "key_revoke", 200, NULL);
    api_key_info info;
    int rc = apikey_name_check(name, NULL) == 0
                 ? apikey_revoke_audited(registry_store(s->reg), &ra.a, name, &info, &e)
                 : 0;
    if (rc < 0)
        return fail(r, &e);
    if (rc == 0) {
        http_fail(r, APP_ERR_NOT_FOUND, "no key with this name", NULL);
        return HTTP_DONE;
    }
    if (rc == 1)
        request_audit_written(r);
    http_log_field(r, "revoked_key", json_string(info.name));
    http_json(r, 200, key_json(&info));
    return HTTP_DONE;
}
