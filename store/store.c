/*
 * store.c — opening the database, migrations, connections, transactions, settings.
 *
 * Why one writer and a reader pool: SQLite allows one writer at a time anyway, and WAL
 * lets readers proceed while it writes, so readers never wait for an enrolment. Each
 * connection keeps its prepared statements (store_stmt) because the hot paths (record
 * fetches for the API) would otherwise spend their time in the SQL compiler.
 */
#include "store.h"

#include <pthread.h>
#include <sqlite3.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "migrations.h"

#define READERS_MAX 16
#define BUSY_TIMEOUT_MS 10000

struct store_conn {
    sqlite3 *db;
    sqlite3_stmt *stmts[STORE_STMT_SLOTS];
};

struct store {
    char *path;
    int flags;
    int schema_version;
    pthread_mutex_t write_lock;
    store_conn *writer;
    pthread_mutex_t pool_lock;
    pthread_cond_t pool_free;
    store_conn *readers[READERS_MAX]; /* idle readers */
    int idle, opened;
};

int store_sqlite_error(store_conn *c, const char *what, swkdd_error *e)
{
    int rc = sqlite3_extended_errcode(c->db);
    swkdd_error_code code = (rc & 0xff) == SQLITE_FULL ? APP_ERR_DISK_FULL : APP_ERR_STORAGE;
    return app_error_set(e, code, "database: %s: %s", what, sqlite3_errmsg(c->db));
}

sqlite3 *store_sqlite_db(store_conn *c) { return c->db; }

static const char *column_text(sqlite3_stmt *st, int i, int *bad)
{
    const char *t = (const char *)sqlite3_column_text(st, i);
    *bad |= !t && sqlite3_column_type(st, i) != SQLITE_NULL;
    return t;
}

char *store_column_dup(sqlite3_stmt *st, int i, int *bad)
{
    const char *t = column_text(st, i, bad);
    char *s = t ? strdup(t) : NULL;
    *bad |= t && !s;
    return s;
}

json_t *store_column_json(sqlite3_stmt *st, int i, int *bad)
{
    const char *t = column_text(st, i, bad);
    json_t *j = t ? json_loads(t, 0, NULL) : NULL;
    *bad |= t && !j;
    return j;
}

sqlite3_stmt *store_stmt(store_conn *c, int slot, const char *sql, swkdd_error *e)
{
    sqlite3_stmt *st = c->stmts[slot];
    if (st) {
        sqlite3_reset(st);
        sqlite3_clear_bindings(st);
        return st;
    }
    if (sqlite3_prepare_v3(c->db, sql, -1, SQLITE_PREPARE_PERSISTENT, &st, NULL) != SQLITE_OK) {
        store_sqlite_error(c, "prepare", e);
        return NULL;
    }
    return c->stmts[slot] = st;
}

int store_exec(store_conn *c, const char *sql, swkdd_error *e)
{
    char *msg = NULL;
    if (sqlite3_exec(c->db, sql, NULL, NULL, &msg) == SQLITE_OK)
        return 0;
    int rc = sqlite3_extended_errcode(c->db);
    app_error_set(e, (rc & 0xff) == SQLITE_FULL ? APP_ERR_DISK_FULL : APP_ERR_STORAGE,
                  "database: %s", msg ? msg : sqlite3_errstr(rc));
    sqlite3_free(msg);
    return -1;
}

static void conn_close(store_conn *c)
{
    if (!c)
        return;
    for (int i = 0; i < STORE_STMT_SLOTS; i++)
        sqlite3_finalize(c->stmts[i]);
    sqlite3_close(c->db);
    free(c);
}

static store_conn *conn_open(const char *path, int flags, int writer, swkdd_error *e)
{
    store_conn *c = calloc(1, sizeof *c);
    if (!c) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    int oflags = SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE;
    oflags |= (flags & STORE_READONLY) ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
    if (writer && (flags & STORE_CREATE))
        oflags |= SQLITE_OPEN_CREATE;
    if (sqlite3_open_v2(path, &c->db, oflags, NULL) != SQLITE_OK) {
        app_error_set(e, APP_ERR_STORAGE, "database %s: %s", path,
                      c->db ? sqlite3_errmsg(c->db) : "cannot open");
        conn_close(c);
        return NULL;
    }
    sqlite3_busy_timeout(c->db, BUSY_TIMEOUT_MS);
    /* FULL: an acknowledged enrolment survives power loss too, and costs one fsync per
     * record, nothing next to the descriptor computation. 8 KB pages (only settable on a
     * new file) hold five vector rows where 4 KB pages hold one. */
    const char *pragmas = writer && !(flags & STORE_READONLY)
                              ? "PRAGMA page_size=8192; PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;"
                                "PRAGMA foreign_keys=ON; PRAGMA temp_store=MEMORY;"
                              : "PRAGMA foreign_keys=ON; PRAGMA temp_store=MEMORY;"
                                "PRAGMA mmap_size=268435456;";
    if (store_exec(c, pragmas, e) < 0) {
        conn_close(c);
        return NULL;
    }
    return c;
}

static int read_user_version(store_conn *c, int *version, swkdd_error *e)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(c->db, "PRAGMA user_version", -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "user_version", e);
    int rc = sqlite3_step(st);
    *version = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : store_sqlite_error(c, "user_version", e);
}

/* Each pending migration and its user_version bump in one transaction: a crash leaves
 * the database at the previous version, never half-migrated. */
static int migrate(store *s, swkdd_error *e)
{
    int count, version;
    const migration *m = migrations_list(&count);
    if (read_user_version(s->writer, &version, e) < 0)
        return -1;
    int latest = m[count - 1].version;
    if (version > latest)
        return app_error_set(e, APP_ERR_STORAGE,
                             "database %s has schema version %d, newer than this binary's "
                             "%d: upgrade swkdd", s->path, version, latest);
    if (version < latest && (s->flags & STORE_READONLY))
        return app_error_set(e, APP_ERR_STORAGE,
                             "database %s has schema version %d, needs %d: open it read-write"
                             " once to migrate", s->path, version, latest);
    for (int i = 0; i < count; i++) {
        if (m[i].version <= version)
            continue;
        char bump[64];
        snprintf(bump, sizeof bump, "PRAGMA user_version = %d;", m[i].version);
        if (store_exec(s->writer, "BEGIN IMMEDIATE", e) < 0)
            return -1;
        if (store_exec(s->writer, m[i].sql, e) < 0 || store_exec(s->writer, bump, e) < 0) {
            char text[SWKDD_ERROR_TEXT_LENGTH];
            snprintf(text, sizeof text, "%s", e ? e->text : "");
            store_rollback(s->writer);
            return app_error_set(e, APP_ERR_STORAGE, "migration %s: %s", m[i].name, text);
        }
        if (store_exec(s->writer, "COMMIT", e) < 0) {
            store_rollback(s->writer);
            return -1;
        }
        version = m[i].version;
    }
    s->schema_version = version;
    return 0;
}

store *store_open(const char *path, int flags, swkdd_error *e)
{
    store *s = calloc(1, sizeof *s);
    if (!s || !(s->path = strdup(path))) {
        free(s);
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    s->flags = flags;
    pthread_mutex_init(&s->write_lock, NULL);
    pthread_mutex_init(&s->pool_lock, NULL);
    pthread_cond_init(&s->pool_free, NULL);
    if (!(s->writer = conn_open(path, flags, 1, e)) || migrate(s, e) < 0) {
        store_close(s);
        return NULL;
    }
    return s;
}

int store_checkpoint(store *s, swkdd_error *e)
{
    if (s->flags & STORE_READONLY)
        return 0;
    store_conn *w = store_writer_lock(s);
    int rc = store_exec(w, "PRAGMA wal_checkpoint(TRUNCATE)", e);
    store_writer_unlock(s);
    return rc;
}

void store_close(store *s)
{
    if (!s)
        return;
    for (int i = 0; i < s->idle; i++)
        conn_close(s->readers[i]);
    if (s->writer && !(s->flags & STORE_READONLY) && s->schema_version)
        store_exec(s->writer, "PRAGMA wal_checkpoint(TRUNCATE)", NULL);
    conn_close(s->writer);
    pthread_mutex_destroy(&s->write_lock);
    pthread_mutex_destroy(&s->pool_lock);
    pthread_cond_destroy(&s->pool_free);
    free(s->path);
    free(s);
}

int store_schema_version(store *s) { return s->schema_version; }
const char *store_path(const store *s) { return s->path; }

store_conn *store_reader(store *s, swkdd_error *e)
{
    pthread_mutex_lock(&s->pool_lock);
    while (!s->idle && s->opened >= READERS_MAX)
        pthread_cond_wait(&s->pool_free, &s->pool_lock);
    if (s->idle) {
        store_conn *c = s->readers[--s->idle];
        pthread_mutex_unlock(&s->pool_lock);
        return c;
    }
    s->opened++;
    pthread_mutex_unlock(&s->pool_lock);
    store_conn *c = conn_open(s->path, s->flags, 0, e);
    if (!c) {
        pthread_mutex_lock(&s->pool_lock);
        s->opened--;
        pthread_cond_signal(&s->pool_free);
        pthread_mutex_unlock(&s->pool_lock);
    }
    return c;
}

void store_release(store *s, store_conn *c)
{
    if (!c)
        return;
    if (!sqlite3_get_autocommit(c->db))
        store_rollback(c); /* never hand on an open read transaction */
    pthread_mutex_lock(&s->pool_lock);
    s->readers[s->idle++] = c;
    pthread_cond_signal(&s->pool_free);
    pthread_mutex_unlock(&s->pool_lock);
}

store_conn *store_writer_lock(store *s)
{
    pthread_mutex_lock(&s->write_lock);
    return s->writer;
}

void store_writer_unlock(store *s)
{
    pthread_mutex_unlock(&s->write_lock);
}

int store_begin(store_conn *c, swkdd_error *e) { return store_exec(c, "BEGIN IMMEDIATE", e); }
int store_commit(store_conn *c, swkdd_error *e) { return store_exec(c, "COMMIT", e); }

void store_rollback(store_conn *c)
{
    if (!sqlite3_get_autocommit(c->db))
        sqlite3_exec(c->db, "ROLLBACK", NULL, NULL, NULL);
}

int store_integrity_check(store_conn *c, int *ok, swkdd_error *e)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(c->db, "PRAGMA integrity_check", -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "integrity_check", e);
    int rc = sqlite3_step(st);
    *ok = rc == SQLITE_ROW && !strcmp((const char *)sqlite3_column_text(st, 0), "ok");
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : store_sqlite_error(c, "integrity_check", e);
}

enum { SLOT_META_GET = 0, SLOT_META_SET = 1 };

int store_meta_get(store_conn *c, const char *key, char **value, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_META_GET, "SELECT value FROM meta WHERE key = ?", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_DONE)
        return 0;
    if (rc != SQLITE_ROW)
        return store_sqlite_error(c, "meta", e);
    *value = strdup((const char *)sqlite3_column_text(st, 0));
    sqlite3_reset(st);
    return *value ? 1 : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
}

int store_meta_set(store_conn *c, const char *key, const char *value, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(c, SLOT_META_SET,
                                  "INSERT INTO meta (key, value) VALUES (?, ?) "
                                  "ON CONFLICT (key) DO UPDATE SET value = excluded.value", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, value, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "meta", e);
}
