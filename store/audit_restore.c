/*
 * audit_restore.c — the audit row of a restore (see audit_restore.h).
 *
 * The row names the backup by path, size and SHA-256 (so it can be matched against the
 * file kept, or the checksum noted when it was made) and gives the audit head it
 * contained and, when a database was replaced, that database's head and where it is
 * kept: the rows between the two heads are the history the restore rolled back, and they
 * survive only in the kept file. The copy is opened through store_open because the row
 * needs the 003 schema (the 'restore' action and the detail column), so a backup of an
 * older schema is migrated here, before it is in place, rather than by the daemon later.
 */
#include "audit_restore.h"

#include <errno.h>
#include <jansson.h>
#include <limits.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "audit.h"
#include "dbcopy.h"
#include "sha256.h"
#include "store.h"

int audit_restore_hash(const char *path, restore_facts *f, swkdd_error *e)
{
    FILE *in = fopen(path, "rb");
    if (!in)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot read it: %s", path, strerror(errno));
    sha256_state c;
    sha256_begin(&c);
    unsigned char buf[1 << 16], digest[32];
    size_t n;
    int64_t size = 0;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) {
        sha256_add(&c, buf, n);
        size += (int64_t)n;
    }
    int bad = ferror(in);
    fclose(in);
    if (bad)
        return app_error_set(e, APP_ERR_STORAGE, "%s: read error", path);
    sha256_end(&c, digest);
    for (int i = 0; i < 32; i++)
        snprintf(f->backup_sha256 + 2 * i, 3, "%02x", digest[i]);
    f->backup_size = size;
    return 0;
}

int audit_restore_head(const char *db, audit_head *h)
{
    h->rows = h->last = 0;
    sqlite3 *c = NULL;
    sqlite3_stmt *st = NULL;
    int ok = sqlite3_open_v2(db, &c, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK &&
             sqlite3_prepare_v2(c, "SELECT count(*), coalesce(max(id), 0) FROM audit", -1, &st,
                                NULL) == SQLITE_OK &&
             sqlite3_step(st) == SQLITE_ROW;
    if (ok) {
        h->rows = sqlite3_column_int64(st, 0);
        h->last = sqlite3_column_int64(st, 1);
    }
    sqlite3_finalize(st);
    sqlite3_close(c);
    return ok;
}

static json_t *head_json(int has_audit, const audit_head *h)
{
    if (!has_audit)
        return json_null();
    return json_pack("{s:I, s:I}", "audit_rows", (json_int_t)h->rows, "audit_last_id",
                     (json_int_t)h->last);
}

/* An absolute name, so the row still says which file when read from elsewhere; the kept
 * file does not exist yet when the row is written, so it is named from the cwd. */
static const char *absolute(const char *path, char out[PATH_MAX + 1])
{
    char cwd[PATH_MAX];
    if (realpath(path, out))
        return out;
    if (path[0] != '/' && getcwd(cwd, sizeof cwd) &&
        snprintf(out, PATH_MAX + 1, "%s/%s", cwd, path) <= PATH_MAX)
        return out;
    return path;
}

static json_t *restore_detail(const restore_facts *f)
{
    char real[PATH_MAX + 1], kept[PATH_MAX + 1];
    const char *path = absolute(f->backup, real);
    json_t *backup = json_pack("{s:s, s:I, s:s, s:i, s:o}", "path", path, "size",
                               (json_int_t)f->backup_size, "sha256", f->backup_sha256,
                               "schema_version", f->backup_schema, "audit",
                               head_json(f->backup_has_audit, &f->backup_head));
    json_t *replaced = f->replaced
                           ? json_pack("{s:s, s:o}", "kept_as", absolute(f->replaced, kept), "audit",
                                       head_json(f->replaced_has_audit, &f->replaced_head))
                           : json_null();
    return json_pack("{s:o, s:o}", "backup", backup, "replaced", replaced);
}

/* The row, in a transaction of its own on the copy. */
static int append_row(store *st, const restore_facts *f, swkdd_error *e)
{
    json_t *detail = restore_detail(f);
    if (!detail)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    char who[64];
    audit_local_name(who);
    audit_entry a = {.key_name = who, .client = "local", .action = "restore", .status = 200,
                     .detail = detail};
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0 && (rc = audit_write(w, &a, NULL, e)) == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    json_decref(detail);
    return rc;
}

int audit_restore_record(const char *copy, const restore_facts *f, swkdd_error *e)
{
    store *st = store_open(copy, 0, e);
    if (!st)
        return -1;
    int rc = append_row(st, f, e);
    if (rc == 0)
        rc = store_checkpoint(st, e);
    store_close(st);
    /* Only the main file is renamed into place: a WAL left beside the copy would be the
     * row itself, lost. */
    char wal[PATH_MAX + 8];
    snprintf(wal, sizeof wal, "%s-wal", copy);
    if (rc == 0 && dbcopy_exists(wal))
        rc = app_error_set(e, APP_ERR_STORAGE, "%s: its WAL was not folded in", copy);
    return rc;
}
