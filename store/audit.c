/*
 * audit.c — writing and reading the audit log (see audit.h).
 *
 * A row's targets are kept twice: as a JSON array in the row (what is shown) and as one
 * audit_targets row each (what the target filter looks up through its primary key), so
 * "everything that happened to sk_…" costs an index range, not a scan of every search
 * ever made. Filters are bound parameters only; the SQL text is assembled from fixed
 * pieces.
 */
#include "audit.h"

#include <pwd.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "json_build.h"
#include "record.h"

/* Statement slots of store_stmt (see apikeys.c for 2..5). */
enum { SLOT_AUDIT_INSERT = 6, SLOT_AUDIT_TARGET = 7, SLOT_AUDIT_JOB = 22 };

const char *const AUDIT_ACTIONS[] = {"enrol", "patch", "delete", "search", "compare",
                                     "export", "job_create", "job_cancel", "key_create",
                                     "key_revoke", "restore", "redescribe", "model_train",
                                     "estimate", NULL};

int audit_action_valid(const char *action)
{
    for (const char *const *a = AUDIT_ACTIONS; action && *a; a++)
        if (!strcmp(*a, action))
            return 1;
    return 0;
}

void audit_local_name(char out[64])
{
    struct passwd pw, *res = NULL;
    char buf[1024];
    if (getpwuid_r(geteuid(), &pw, buf, sizeof buf, &res) == 0 && res)
        snprintf(out, 64, "local:%.50s", res->pw_name);
    else
        snprintf(out, 64, "local:uid%u", (unsigned)geteuid());
}

static void bind_text_or_null(sqlite3_stmt *st, int i, const char *s)
{
    if (s && *s)
        sqlite3_bind_text(st, i, s, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

static int add_target(store_conn *w, int64_t row, const char *target, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(w, SLOT_AUDIT_TARGET,
                                  "INSERT OR IGNORE INTO audit_targets (target, audit) VALUES (?, ?)", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, target, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, row);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(w, "audit", e);
}

/* The detail column's text (malloc'ed), NULL when the row has none; *failed on no memory. */
static char *detail_text(const audit_entry *a, int *failed)
{
    *failed = 0;
    if (!a->detail && !a->proxy && !a->forwarded && !a->warnings)
        return NULL;
    int bad = a->warnings && !json_is_object(a->warnings); /* audit_add_warnings lost them */
    json_t *d = a->detail ? json_deep_copy(a->detail) : json_object();
    if (a->proxy)
        jb_set(d, "proxy", json_string(a->proxy), &bad);
    if (a->forwarded)
        jb_set(d, "forwarded_for", json_string(a->forwarded), &bad);
    if (a->warnings)
        jb_set(d, "warnings", json_deep_copy(a->warnings), &bad);
    d = jb_done(d, bad);
    char *text = d ? jb_dumps(d, JSON_COMPACT) : NULL;
    json_decref(d);
    *failed = !text;
    return text;
}

int audit_write(store_conn *w, const audit_entry *a, const char *first_target, swkdd_error *e)
{
    const char *targets[AUDIT_TARGETS_MAX + 1];
    int n = 0;
    if (first_target && *first_target)
        targets[n++] = first_target;
    for (int i = 0; i < a->ntargets && i < AUDIT_TARGETS_MAX; i++)
        if (a->targets[i] && *a->targets[i])
            targets[n++] = a->targets[i];
    json_t *tj = json_array();
    int lost = 0; /* a target dropped for want of memory must fail the row, not vanish */
    for (int i = 0; i < n; i++)
        jb_append(tj, json_string(targets[i]), &lost);
    tj = jb_done(tj, lost);
    char *ttext = tj ? jb_dumps(tj, JSON_COMPACT) : NULL;
    char *top = a->top_ids ? jb_dumps(a->top_ids, JSON_COMPACT) : NULL;
    int no_detail;
    char *detail = detail_text(a, &no_detail);
    json_decref(tj);
    char now[TIME_SIZE];
    now_iso8601(now);
    sqlite3_stmt *st = store_stmt(w, SLOT_AUDIT_INSERT,
                                  "INSERT INTO audit (time, key_name, client, action, targets, "
                                  "case_number, status, query_sha256, top_ids, request_id, "
                                  "mesh_sha256, detail) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                                  e);
    int rc = -1;
    if (st && ttext && (top || !a->top_ids) && !no_detail) {
        sqlite3_bind_text(st, 1, now, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 2, a->key_name ? a->key_name : "?", -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 3, a->client ? a->client : "?", -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 4, a->action, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 5, ttext, -1, SQLITE_STATIC);
        bind_text_or_null(st, 6, a->case_number);
        sqlite3_bind_int(st, 7, a->status);
        bind_text_or_null(st, 8, a->query_sha256);
        bind_text_or_null(st, 9, top);
        bind_text_or_null(st, 10, a->request_id);
        bind_text_or_null(st, 11, a->mesh_sha256);
        bind_text_or_null(st, 12, detail);
        rc = sqlite3_step(st) == SQLITE_DONE ? 0 : store_sqlite_error(w, "audit", e);
        sqlite3_reset(st);
        int64_t row = sqlite3_last_insert_rowid(store_sqlite_db(w));
        for (int i = 0; rc == 0 && i < n; i++)
            rc = add_target(w, row, targets[i], e);
    } else if (st) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    }
    free(ttext);
    free(top);
    free(detail);
    return rc;
}

int audit_hook(store_conn *w, void *entry, const char *id, swkdd_error *e)
{
    return audit_write(w, entry, id, e);
}

void audit_add_warnings(json_t **obj, const char *what, const json_t *warnings)
{
    if (*obj == json_false() || (warnings && !json_array_size(warnings)))
        return; /* already lost, or nothing to add */
    int bad = !warnings; /* the list itself could not be made */
    json_t *codes = json_array();
    size_t i;
    const json_t *w;
    json_array_foreach(warnings, i, w)
        jb_append(codes, json_incref(json_object_get(w, "code")), &bad);
    if (!*obj)
        *obj = json_object();
    jb_set(*obj, what, codes, &bad);
    if (bad || !*obj) { /* a marker that fails the row (detail_text): never a silent gap */
        json_decref(*obj);
        *obj = json_false();
    }
}

int audit_write_job_entry(store_conn *w, int64_t job_pk, const char *skull_id,
                          const char *mesh_sha256, const json_t *warnings,
                          const char *descriptor_origin, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(
        w, SLOT_AUDIT_JOB,
        "SELECT j.id, a.key_name, a.client, a.case_number, a.detail FROM jobs j LEFT JOIN audit a "
        "ON a.id = "
        "(SELECT min(t.audit) FROM audit_targets t JOIN audit x ON x.id = t.audit "
        " WHERE t.target = j.id AND x.action = 'job_create') WHERE j.pk = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job_pk);
    if (sqlite3_step(st) != SQLITE_ROW) {
        sqlite3_reset(st);
        return app_error_set(e, APP_ERR_STORAGE, "audit: no job %lld", (long long)job_pk);
    }
    char job[SKULL_ID_SIZE], key[128], client[64], case_number[256];
    snprintf(job, sizeof job, "%s", (const char *)sqlite3_column_text(st, 0));
    const unsigned char *k = sqlite3_column_text(st, 1), *c = sqlite3_column_text(st, 2),
                        *cn = sqlite3_column_text(st, 3);
    snprintf(key, sizeof key, "%s", k ? (const char *)k : "unknown"); /* a job older than 002 */
    snprintf(client, sizeof client, "%s", c ? (const char *)c : "?");
    snprintf(case_number, sizeof case_number, "%s", cn ? (const char *)cn : "");
    /* the job's creator came through a proxy: its entries say so too */
    const char *dt = (const char *)sqlite3_column_text(st, 4);
    json_t *detail = dt ? json_loads(dt, 0, NULL) : NULL;
    sqlite3_reset(st);
    if (dt && !detail) /* the creator's detail (its proxy) must not vanish from the entries */
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's audit detail)");
    if (descriptor_origin && strcmp(descriptor_origin, "computed")) { /* an imported one */
        if (!detail)
            detail = json_object();
        if (!detail || json_object_set_new(detail, "descriptor", json_string(descriptor_origin))) {
            json_decref(detail);
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's audit detail)");
        }
    }
    audit_entry a = {.key_name = key, .client = client, .action = "enrol",
                     .case_number = case_number, .status = 201, .targets = {job}, .ntargets = 1,
                     .mesh_sha256 = mesh_sha256, .detail = detail};
    json_t *warned = NULL;
    audit_add_warnings(&warned, "record", warnings);
    a.warnings = warned;
    int rc = audit_write(w, &a, skull_id, e);
    json_decref(warned);
    json_decref(detail);
    return rc;
}

int audit_append(store *s, const audit_entry *a, swkdd_error *e)
{
    int read_only = !strcmp(a->action, "search") || !strcmp(a->action, "compare") ||
                    !strcmp(a->action, "export");
    store_conn *w = store_writer_lock(s);
    if (read_only)
        store_exec(w, "PRAGMA synchronous=NORMAL", NULL);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = audit_write(w, a, NULL, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    if (read_only)
        store_exec(w, "PRAGMA synchronous=FULL", NULL);
    store_writer_unlock(s);
    return rc;
}

static json_t *json_text_or_null(sqlite3_stmt *st, int i)
{
    const unsigned char *t = sqlite3_column_text(st, i);
    return t ? json_string((const char *)t) : json_null();
}

static json_t *row_json(sqlite3_stmt *st)
{
    const unsigned char *targets = sqlite3_column_text(st, 5), *top = sqlite3_column_text(st, 9),
                        *detail = sqlite3_column_text(st, 12);
    json_t *o = json_pack("{s:I, s:o, s:o, s:o, s:o, s:o, s:o, s:i, s:o, s:o}",
                          "id", (json_int_t)sqlite3_column_int64(st, 0),
                          "time", json_text_or_null(st, 1), "key", json_text_or_null(st, 2),
                          "client", json_text_or_null(st, 3), "action", json_text_or_null(st, 4),
                          "targets", targets ? json_loads((const char *)targets, 0, NULL) : json_array(),
                          "case_number", json_text_or_null(st, 6),
                          "status", sqlite3_column_int(st, 7),
                          "query_sha256", json_text_or_null(st, 8),
                          "request_id", json_text_or_null(st, 10));
    int bad = 0;
    jb_set(o, "top_ids", top ? json_loads((const char *)top, 0, NULL) : json_null(), &bad);
    jb_set(o, "mesh_sha256", json_text_or_null(st, 11), &bad);
    jb_set(o, "detail", detail ? json_loads((const char *)detail, 0, NULL) : json_null(), &bad);
    return jb_done(o, bad);
}

json_t *audit_query(store_conn *c, const audit_filter *f, int64_t *next, swkdd_error *e)
{
    char sql[1024];
    const char *binds[5];
    int nb = 0;
    size_t n = (size_t)snprintf(sql, sizeof sql,
                                "SELECT id, time, key_name, client, action, targets, case_number, "
                                "status, query_sha256, top_ids, request_id, mesh_sha256, detail "
                                "FROM audit "
                                "WHERE id > ?");
#define FILTER(value, clause)                                                   \
    if (value && *value) {                                                      \
        n += (size_t)snprintf(sql + n, sizeof sql - n, " AND " clause);         \
        binds[nb++] = value;                                                    \
    }
    FILTER(f->since, "time >= ?")
    FILTER(f->until, "time < ?")
    FILTER(f->key, "key_name = ?")
    FILTER(f->action, "action = ?")
    FILTER(f->target, "id IN (SELECT audit FROM audit_targets WHERE target = ?)")
#undef FILTER
    snprintf(sql + n, sizeof sql - n, " ORDER BY id LIMIT ?");
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_sqlite_db(c), sql, -1, &st, NULL) != SQLITE_OK) {
        store_sqlite_error(c, "audit", e);
        return NULL;
    }
    int limit = f->limit > 0 && f->limit <= 1000 ? f->limit : 100;
    sqlite3_bind_int64(st, 1, f->after);
    for (int i = 0; i < nb; i++)
        sqlite3_bind_text(st, i + 2, binds[i], -1, SQLITE_STATIC);
    sqlite3_bind_int(st, nb + 2, limit + 1); /* one more says whether a next page exists */
    json_t *rows = json_array();
    int rc, count = 0, bad = 0;
    int64_t last = 0;
    *next = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (count == limit) {
            *next = last;
            break;
        }
        last = sqlite3_column_int64(st, 0);
        jb_append(rows, row_json(st), &bad); /* a trail with a row missing would mislead */
        count++;
    }
    sqlite3_finalize(st);
    if (!(rows = jb_done(rows, bad)) && (rc == SQLITE_ROW || rc == SQLITE_DONE)) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (audit rows)");
        return NULL;
    }
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
        json_decref(rows);
        app_error_set(e, APP_ERR_STORAGE, "database: audit: %s", sqlite3_errstr(rc));
        return NULL;
    }
    return rows;
}
