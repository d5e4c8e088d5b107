/*
 * cmd_backup.c — `swkdd backup --db PATH --out FILE`: an online backup of a database.
 *
 * Works while the daemon runs: the copy is a snapshot taken with SQLite's online backup
 * API in steps, with pauses so the daemon's I/O gets through (dbcopy.c). The copy is
 * written to FILE.tmp, checked (integrity and foreign keys), synced, and only then
 * renamed to FILE, so FILE is always either the previous backup or a complete new one,
 * never half written. Nothing is ever written to the database being backed up.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "commands.h"
#include "dbcopy.h"
#include "options.h"
#include "record.h"

int dbcopy_exit_code(const swkdd_error *e)
{
    return e->code == APP_ERR_NOT_FOUND || e->code == SWKDD_ERR_FORMAT ||
                   e->code == SWKDD_ERR_PARSE || e->code == SWKDD_ERR_MISMATCH
               ? EXIT_BADINPUT
               : EXIT_FAIL;
}

static const char USAGE[] =
    "usage: swkdd backup --db PATH --out FILE [options]\n"
    "  --db PATH         the database to back up (a running daemon may be using it)\n"
    "  --out FILE        the backup to write: FILE.tmp first, renamed to FILE once complete\n"
    "                    and verified\n"
    "  --force           replace FILE if it exists\n"
    "  --step-pages N    database pages copied per step (default 1024)\n"
    "  --sleep-ms N      pause between steps, milliseconds (default 10)\n"
    "  --quiet           no summary line\n"
    "Exit codes: 0 done, 1 failure (FILE cannot be written, ...), 2 usage error,\n"
    "3 the database is missing, not a swkdd database, or damaged.\n";

static void show_progress(void *ctx, int copied, int total)
{
    (void)ctx;
    fprintf(stderr, "\rbackup: %3d%% (%d of %d pages)", total ? (int)(100.0 * copied / total) : 100,
            copied, total);
}

typedef struct {
    const char *db, *out;
    int force, quiet, step_pages, sleep_ms;
} backup_args;

static int parse(int argc, char **argv, backup_args *a)
{
    cli_option opts[] = {{"db", OPT_STRING, &a->db, 0, 0},
                         {"out", OPT_STRING, &a->out, 0, 0},
                         {"force", OPT_FLAG, &a->force, 0, 1},
                         {"step-pages", OPT_INT, &a->step_pages, 1, 1 << 20},
                         {"sleep-ms", OPT_INT, &a->sleep_ms, 0, 60000},
                         {"quiet", OPT_FLAG, &a->quiet, 0, 1},
                         {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!pos)
        return EXIT_FAIL;
    int npos = 0, rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc == 0 && npos) {
        fprintf(stderr, "swkdd backup: unexpected argument '%s'\n%s", pos[0], USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && (!a->db || !a->out)) {
        fprintf(stderr, "swkdd backup: give --db and --out\n%s", USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && dbcopy_same_file(a->db, a->out)) {
        fprintf(stderr, "swkdd backup: --out %s is the database itself\n", a->out);
        rc = EXIT_USAGE;
    }
    free(pos);
    return rc;
}

/* Checks the source before copying: clear errors for the common mistakes at once. */
static int check_source(const char *db, swkdd_error *e)
{
    dbcopy_facts f;
    if (dbcopy_inspect(db, &f, e) < 0)
        return -1;
    if (!f.is_swkdd)
        return app_error_set(e, SWKDD_ERR_FORMAT, "%s: not a swkdd database (no skulls table)", db);
    if (f.schema_version > dbcopy_latest_schema())
        fprintf(stderr, "swkdd backup: note: %s has schema version %d, newer than this binary's %d; "
                        "the copy is complete, but only a swkdd that knows version %d can restore it\n",
                db, f.schema_version, dbcopy_latest_schema(), f.schema_version);
    return 0;
}

/* FILE.tmp into place: synced first, so a crash leaves the old FILE or the new one. */
static int publish(const char *tmp, const char *out, int force, swkdd_error *e)
{
    if (dbcopy_sync_file(tmp, e) < 0)
        return -1;
    if (force) /* an old backup's stale -wal must not pair with the new file */
        dbcopy_remove_sidecars(out);
    if (rename(tmp, out) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "%s: cannot rename %s into place: %s", out,
                             tmp, strerror(errno));
    return dbcopy_sync_dir_of(out, e);
}

int cmd_backup(int argc, char **argv)
{
    backup_args a = {NULL, NULL, 0, 0, 1024, 10};
    int rc = parse(argc, argv, &a);
    if (rc)
        return rc < 0 ? EXIT_OK : rc;
    swkdd_error e = {0};
    if (dbcopy_exists(a.out) && !a.force) {
        fprintf(stderr, "swkdd: %s: already exists (--force replaces it)\n", a.out);
        return EXIT_FAIL;
    }
    if (check_source(a.db, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return dbcopy_exit_code(&e);
    }
    size_t n = strlen(a.out) + 5;
    char *tmp = malloc(n);
    if (!tmp)
        return EXIT_FAIL;
    snprintf(tmp, n, "%s.tmp", a.out);
    dbcopy_remove(tmp); /* left by a backup that crashed */
    int tty = isatty(STDERR_FILENO), steps = 0;
    dbcopy_options o = {a.step_pages, a.sleep_ms, tty ? show_progress : NULL, NULL};
    double t0 = wall_ms(), t1 = 0;
    dbcopy_facts f;
    rc = dbcopy_snapshot(a.db, tmp, &o, &steps, &e);
    t1 = wall_ms();
    if (tty)
        fputc('\n', stderr);
    if (rc < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        rc = dbcopy_exit_code(&e);
    } else if (dbcopy_verify(tmp, &f, &e) < 0) {
        fprintf(stderr, "swkdd: %s: its copy fails verification, so the database itself is "
                        "damaged (%s); %s was not written\n", a.db, e.text, a.out);
        rc = dbcopy_exit_code(&e);
    } else if (publish(tmp, a.out, a.force, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        rc = EXIT_FAIL;
    } else if (!a.quiet) {
        printf("backed up %s to %s: schema version %d, %lld skulls, %lld pages of %lld bytes "
               "(%.1f MB); copied in %d steps in %.2f s, verified in %.2f s\n",
               a.db, a.out, f.schema_version, (long long)f.skulls, (long long)f.pages,
               (long long)f.page_size, (double)(f.pages * f.page_size) / 1e6, steps,
               (t1 - t0) / 1e3, (wall_ms() - t1) / 1e3);
    }
    if (rc)
        dbcopy_remove(tmp);
    free(tmp);
    return rc;
}
