/*
 * cmd_restore.c — `swkdd restore --db PATH --from FILE`: a backup back into service.
 *
 * The order is what makes it safe. The backup is looked at first (an SQLite file with
 * the skulls table, a schema this binary knows), then the database lock is taken so no
 * daemon or `enroll --db` can be using PATH, then the backup is copied next to PATH and
 * the copy verified, and only then renamed over PATH in one step. An existing database
 * is replaced only with --force and is kept (a hard link, so it costs no space until
 * deleted) as PATH.replaced-TIME, together with its WAL: a WAL left beside PATH would be
 * replayed into the restored file at the next open and corrupt it, so it is checkpointed
 * first and moved along with the old file.
 *
 * The restore audits itself in the copy, before the rename (audit_restore.c): the rename is
 * the one step that puts the backup in service, so the restored database never serves
 * without its restore row, and a restore that fails before the rename leaves no row
 * anywhere. The copy is migrated to this binary's schema for that row.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sqlite3.h>
#include <time.h>
#include <unistd.h>

#include "apperr.h"
#include "audit_restore.h"
#include "commands.h"
#include "dbcopy.h"
#include "dblock.h"
#include "options.h"

static const char USAGE[] =
    "usage: swkdd restore --db PATH --from FILE [--force]\n"
    "  --db PATH     the database to restore (stop the daemon using it first)\n"
    "  --from FILE   a backup written by swkdd backup\n"
    "  --force       replace an existing database; it is kept as PATH.replaced-TIME\n"
    "The restore appends a 'restore' row (by local:USER) to the restored database's audit\n"
    "log, naming the backup (path, size, SHA-256) and the audit heads of the backup and of\n"
    "the database it replaces; a backup of an older schema is migrated first.\n"
    "Exit codes: 0 done, 1 failure (PATH in use or exists without --force, ...),\n"
    "2 usage error, 3 FILE is missing, not a swkdd database, damaged, or too new.\n";

enum { NAME_MAX_LEN = 4200 };

static int parse(int argc, char **argv, const char **db, const char **from, int *force)
{
    cli_option opts[] = {{"db", OPT_STRING, db, 0, 0},
                         {"from", OPT_STRING, from, 0, 0},
                         {"force", OPT_FLAG, force, 0, 1},
                         {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!pos)
        return EXIT_FAIL;
    int npos = 0, rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc == 0 && npos) {
        fprintf(stderr, "swkdd restore: unexpected argument '%s'\n%s", pos[0], USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && (!*db || !*from)) {
        fprintf(stderr, "swkdd restore: give --db and --from\n%s", USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && dbcopy_same_file(*db, *from)) {
        fprintf(stderr, "swkdd restore: --from %s is the database itself\n", *from);
        rc = EXIT_USAGE;
    }
    free(pos);
    return rc;
}

/* A swkdd database of a schema this binary can serve (after its migrations). */
static int check_restorable(const char *file, const dbcopy_facts *f, swkdd_error *e)
{
    if (!f->is_swkdd)
        return app_error_set(e, SWKDD_ERR_FORMAT, "%s: not a swkdd database (no skulls table)", file);
    if (f->schema_version > dbcopy_latest_schema())
        return app_error_set(e, SWKDD_ERR_MISMATCH,
                             "%s: schema version %d is newer than this binary's %d: restore it "
                             "with the swkdd that wrote it", file, f->schema_version,
                             dbcopy_latest_schema());
    return 0;
}

/* Folds the old database's WAL into it, best effort (the WAL moves with it anyway). */
static void checkpoint_old(const char *db)
{
    sqlite3 *c = NULL;
    if (sqlite3_open_v2(db, &c, SQLITE_OPEN_READWRITE, NULL) == SQLITE_OK) {
        sqlite3_busy_timeout(c, 2000);
        sqlite3_exec(c, "PRAGMA wal_checkpoint(TRUNCATE)", NULL, NULL, NULL);
    }
    sqlite3_close(c);
}

/* Keeps the current database as kept (and its WAL as kept-wal) and clears PATH's
 * side files, leaving PATH itself in place for the atomic rename over it. */
static int retire_old(const char *db, const char *kept, swkdd_error *e)
{
    checkpoint_old(db);
    if (link(db, kept) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot keep it as %s: %s", db, kept,
                             strerror(errno));
    char wal[NAME_MAX_LEN + 8], kept_wal[NAME_MAX_LEN + 8];
    snprintf(wal, sizeof wal, "%s-wal", db);
    snprintf(kept_wal, sizeof kept_wal, "%s-wal", kept);
    if (dbcopy_exists(wal) && rename(wal, kept_wal) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot move it aside: %s", wal,
                             strerror(errno));
    dbcopy_remove_sidecars(db);
    return 0;
}

static void replaced_name(const char *db, char *out, size_t size)
{
    char stamp[32];
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
    snprintf(out, size, "%s.replaced-%s", db, stamp);
}

/* The verified copy gets its restore row: the audit heads of the backup (read from the
 * copy, which is the backup as of its moment) and of the database it replaces. The
 * backup is hashed before the copy and again here: the row's SHA-256 names the bytes
 * that were restored only if the file did not change in between. */
static int record_restore(const char *db, const char *from, const char *tmp,
                          const dbcopy_facts *f, const char *kept, const restore_facts *before,
                          swkdd_error *e)
{
    restore_facts rf = {.backup = from, .backup_schema = f->schema_version, .replaced = kept};
    if (audit_restore_hash(from, &rf, e) < 0)
        return -1;
    if (rf.backup_size != before->backup_size || strcmp(rf.backup_sha256, before->backup_sha256))
        return app_error_set(e, APP_ERR_STORAGE, "%s: changed while it was being restored "
                             "(%lld bytes, SHA-256 %.16s... before the copy; %lld bytes, "
                             "%.16s... after); nothing was replaced", from,
                             (long long)before->backup_size, before->backup_sha256,
                             (long long)rf.backup_size, rf.backup_sha256);
    rf.backup_has_audit = audit_restore_head(tmp, &rf.backup_head);
    if (kept)
        rf.replaced_has_audit = audit_restore_head(db, &rf.replaced_head);
    return audit_restore_record(tmp, &rf, e);
}

/* Copy, verify, audit and swap in, with the lock held. */
static int restore_locked(const char *db, const char *from, int force, dbcopy_facts *f,
                          char *kept, swkdd_error *e)
{
    char tmp[NAME_MAX_LEN + 16];
    snprintf(tmp, sizeof tmp, "%s.restore-tmp", db);
    int exists = dbcopy_exists(db);
    if (exists && !force)
        return app_error_set(e, APP_ERR_CONFLICT, "%s: already exists (--force replaces it, "
                                                  "keeping it as %s.replaced-TIME)", db, db);
    dbcopy_remove(tmp);
    restore_facts before = {0};
    if (audit_restore_hash(from, &before, e) < 0 || dbcopy_snapshot(from, tmp, NULL, NULL, e) < 0)
        return -1;
    if (exists)
        replaced_name(db, kept, NAME_MAX_LEN);
    if (dbcopy_verify(tmp, f, e) < 0 || check_restorable(from, f, e) < 0 ||
        record_restore(db, from, tmp, f, exists ? kept : NULL, &before, e) < 0 ||
        dbcopy_sync_file(tmp, e) < 0) {
        char text[SWKDD_ERROR_TEXT_LENGTH];
        snprintf(text, sizeof text, "%s", e->text);
        if (e->code == SWKDD_ERR_PARSE) /* name the backup, not the temporary copy */
            app_error_set(e, SWKDD_ERR_PARSE, "%s: fails verification (%s)", from, text);
        dbcopy_remove(tmp);
        kept[0] = 0;
        return -1;
    }
    if (exists) {
        if (retire_old(db, kept, e) < 0) {
            dbcopy_remove(tmp);
            return -1;
        }
    }
    if (rename(tmp, db) < 0) {
        app_error_set(e, APP_ERR_STORAGE, "%s: cannot rename %s into place: %s", db, tmp,
                      strerror(errno));
        dbcopy_remove(tmp);
        return -1;
    }
    return dbcopy_sync_dir_of(db, e);
}

int cmd_restore(int argc, char **argv)
{
    const char *db = NULL, *from = NULL;
    int force = 0;
    int rc = parse(argc, argv, &db, &from, &force);
    if (rc)
        return rc < 0 ? EXIT_OK : rc;
    swkdd_error e = {0};
    dbcopy_facts f;
    if (dbcopy_inspect(from, &f, &e) < 0 || check_restorable(from, &f, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return dbcopy_exit_code(&e);
    }
    int lock = dblock_acquire(db, &e);
    if (lock < 0) {
        fprintf(stderr, "swkdd: %s%s\n", e.text,
                e.code == APP_ERR_UNAVAILABLE ? "; stop the daemon before restoring" : "");
        return EXIT_FAIL;
    }
    char kept[NAME_MAX_LEN] = "";
    if (restore_locked(db, from, force, &f, kept, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        rc = dbcopy_exit_code(&e);
    } else {
        printf("restored %s to %s: schema version %d, %lld skulls\n", from, db, f.schema_version,
               (long long)f.skulls);
        if (kept[0])
            printf("the previous database is kept as %s\n", kept);
        if (f.schema_version < dbcopy_latest_schema())
            printf("migrated from schema version %d to %d\n", f.schema_version,
                   dbcopy_latest_schema());
        printf("the restore is recorded in its audit log\n");
    }
    dblock_release(lock);
    return rc;
}
