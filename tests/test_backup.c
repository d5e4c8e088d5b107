/*
 * test_backup.c — `swkdd backup` and `swkdd restore` with a real daemon and real files.
 *
 * The backup is taken while a thread enrols records through the daemon as fast as it
 * can, in small steps so that many enrolments land between them. The copy must pass
 * PRAGMA integrity_check, hold every record acknowledged before the backup started,
 * and be a snapshot: the enrolled records it holds are a prefix of the acknowledged
 * ones, each with its descriptor and, where there is one, its original bytes. Then a
 * backup after kill -9 (the WAL is part of the database), the restore round trip
 * (a daemon serves the restored file), restore refusing a database in use or one that
 * exists without --force, a forced restore over a database with a WAL full of changes
 * (the stale WAL must not be replayed into the restored file), and the error cases.
 * Every restore must leave its audit row in the restored database (the backup's SHA-256
 * and audit head, the replaced database's head), with the audit log still append-only;
 * a backup of schema 002 is migrated by the restore, keeping its audit rows.
 */
#include <pthread.h>
#include <sqlite3.h>
#include <stdarg.h>
#include <stdatomic.h>

#include "check.h"
#include "db_verify.h"
#include "descriptor_json.h"
#include "migrations.h"
#include "registry.h"
#include "server_harness.h"
#include "sha256.h"
#include "store.h"
#include "synth_descriptor.h"

#define PREFILL 1200       /* records written straight into the database */
#define ORIGINAL_SIZE 6000 /* bytes of each prefilled record's "original upload" */
#define MAX_ACKED 100000

static daemon_t D;
static char first_prefill_id[SKULL_ID_SIZE];

/* ---- helpers ------------------------------------------------------------------- */

static void original_bytes(int i, unsigned char *buf)
{
    uint64_t s = 0x9e3779b97f4a7c15ULL * (uint64_t)(i + 1);
    for (int j = 0; j < ORIGINAL_SIZE; j++)
        buf[j] = (unsigned char)(synth_uniform(&s) * 256);
}

/* Runs $SWKDD_BIN with args; stdout/stderr to DIR/out, DIR/err. The exit status, or -1
 * when it was killed or ran past the timeout. */
static int run(const char *const *args)
{
    const char *argv[32] = {D.bin};
    int n = 1;
    for (; *args && n < 31; args++)
        argv[n++] = *args;
    argv[n] = NULL;
    char out[400], err[400];
    snprintf(out, sizeof out, "%s/out", D.dir);
    snprintf(err, sizeof err, "%s/err", D.dir);
    pid_t pid = fork();
    if (pid == 0) {
        int fo = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0644), fe = open(err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fo, 1);
        dup2(fe, 2);
        execv(D.bin, (char *const *)argv);
        _exit(127);
    }
    int status = 0;
    for (int i = 0; i < 6000; i++) { /* 10 minutes: a sanitizer build is slow */
        if (waitpid(pid, &status, WNOHANG) == pid)
            return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        harness_sleep_ms(100);
    }
    kill(pid, SIGKILL);
    waitpid(pid, NULL, 0);
    return -1;
}

/* The text of DIR/out or DIR/err ("" if none); static buffer per stream. */
static const char *output(const char *which)
{
    static char text[2][4096];
    char path[400];
    snprintf(path, sizeof path, "%s/%s", D.dir, which);
    int k = !strcmp(which, "err");
    size_t n = 0;
    char *b = read_file(path, &n);
    snprintf(text[k], sizeof text[k], "%.*s", (int)n, b ? b : "");
    free(b);
    return text[k];
}

static void path_in_dir(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", D.dir, name);
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static int integrity_ok(const char *db)
{
    sqlite3 *c;
    int ok = 0;
    if (sqlite3_open_v2(db, &c, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK) {
        sqlite3_stmt *st;
        if (sqlite3_prepare_v2(c, "PRAGMA integrity_check", -1, &st, NULL) == SQLITE_OK &&
            sqlite3_step(st) == SQLITE_ROW)
            ok = !strcmp((const char *)sqlite3_column_text(st, 0), "ok") && sqlite3_step(st) == SQLITE_DONE;
        sqlite3_finalize(st);
    }
    sqlite3_close(c);
    return ok;
}

static int has_id(const char *db, const char *id)
{
    char sql[200];
    snprintf(sql, sizeof sql, "SELECT count(*) FROM skulls WHERE id = '%s'", id);
    return dbv_file_scalar(db, sql) == 1;
}

static void copy_file(const char *from, const char *to)
{
    size_t n;
    char *b = read_file(from, &n);
    FILE *f = fopen(to, "wb");
    if (b && f)
        fwrite(b, 1, n, f);
    if (f)
        fclose(f);
    free(b);
}

/* One integer from a query built with sqlite3_mprintf (%Q quotes the text). */
static long long queryf(const char *db, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *sql = sqlite3_vmprintf(fmt, ap);
    va_end(ap);
    long long v = sql ? dbv_file_scalar(db, sql) : -1;
    sqlite3_free(sql);
    return v;
}

/* The error message of sql run on db opened read-write; "" when it succeeded. */
static const char *exec_error(const char *db, const char *sql)
{
    static char msg[256];
    sqlite3 *c;
    char *m = NULL;
    msg[0] = 0;
    if (sqlite3_open_v2(db, &c, SQLITE_OPEN_READWRITE, NULL) == SQLITE_OK &&
        sqlite3_exec(c, sql, NULL, NULL, &m) != SQLITE_OK)
        snprintf(msg, sizeof msg, "%s", m ? m : "?");
    sqlite3_free(m);
    sqlite3_close(c);
    return msg;
}

static void file_sha256(const char *path, char hex[65], long long *size)
{
    size_t n = 0;
    char *b = read_file(path, &n);
    sha256_hex(b ? b : "", b ? n : 0, hex);
    *size = b ? (long long)n : -1;
    free(b);
}

/* The restore row is db's last audit row, names the backup by SHA-256 and size, gives
 * the backup's audit head (and the replaced database's, kept or NULL), and the audit
 * tables still refuse UPDATE and DELETE. */
static void check_restore_row(const char *db, const char *backup, const char *kept)
{
    char sha[65];
    long long size;
    file_sha256(backup, sha, &size);
    long long last = dbv_file_scalar(backup, "SELECT coalesce(max(id), 0) FROM audit");
    long long rows = dbv_file_scalar(backup, "SELECT count(*) FROM audit");
    const char *row = "(SELECT detail FROM audit WHERE id = (SELECT max(id) FROM audit) "
                      "AND action = 'restore' AND key_name LIKE 'local:%%' AND client = 'local')";
    CHECK(queryf(db, "SELECT json_extract(%s, '$.backup.sha256') = %Q", row, sha) == 1,
          "the restore row names the backup's SHA-256 %.16s…", sha);
    CHECK(queryf(db, "SELECT json_extract(%s, '$.backup.size')", row) == size,
          "the restore row gives the backup's size %lld", size);
    CHECK(queryf(db, "SELECT json_extract(%s, '$.backup.audit.audit_last_id')", row) == last &&
              queryf(db, "SELECT json_extract(%s, '$.backup.audit.audit_rows')", row) == rows,
          "the restore row gives the backup's audit head: %lld rows, last id %lld", rows, last);
    CHECK(dbv_file_scalar(db, "SELECT max(id) FROM audit") == last + 1 &&
              dbv_file_scalar(db, "SELECT count(*) FROM audit") == rows + 1,
          "the restored log is the backup's, then the restore row");
    if (kept) {
        CHECK(queryf(db, "SELECT json_extract(%s, '$.replaced.kept_as') = %Q", row, kept) == 1 &&
                  queryf(db, "SELECT json_extract(%s, '$.replaced.audit.audit_last_id')", row) ==
                      dbv_file_scalar(kept, "SELECT max(id) FROM audit"),
              "the restore row gives the replaced database's audit head and where it is kept");
    } else {
        CHECK(queryf(db, "SELECT json_type(%s, '$.replaced') = 'null'", row) == 1,
              "a restore into a new path replaced nothing");
    }
    const char *sqls[] = {"UPDATE audit SET client = 'x'", "DELETE FROM audit WHERE action = 'restore'",
                          "UPDATE audit_targets SET target = 'x'", "DELETE FROM audit_targets"};
    for (int i = 0; i < 4; i++)
        CHECK(strstr(exec_error(db, sqls[i]), "append-only"), "after a restore, %s is refused: %s",
              sqls[i], exec_error(db, sqls[i]));
    CHECK(dbv_file_scalar(db, "SELECT count(*) FROM pragma_foreign_key_check") == 0, "no dangling audit target");
}

/* ---- the database before the daemon starts -------------------------------------- */

static int prefill(void)
{
    swkdd_error e = {0};
    registry *g = registry_open(D.db, STORE_CREATE, NULL, &e);
    if (!g) {
        fprintf(stderr, "prefill: %s\n", e.text);
        return -1;
    }
    store *st = registry_store(g);
    store_conn *w = store_writer_lock(st);
    uint64_t seed = 7;
    unsigned char *bytes = malloc(ORIGINAL_SIZE);
    json_t *stats = json_object();
    int rc = bytes ? store_begin(w, &e) : -1;
    for (int i = 0; rc == 0 && i < PREFILL; i++) {
        swkdd_descriptor *d = synth_descriptor(&seed);
        skull_new r;
        memset(&r, 0, sizeof r);
        make_id("sk_", r.id, sizeof r.id);
        r.source = "upload";
        meta_init(&r.meta);
        char label[32];
        snprintf(label, sizeof label, "prefill-%05d", i);
        r.meta.label = label;
        original_bytes(i, bytes);
        r.mesh_bytes = bytes;
        r.mesh_size = ORIGINAL_SIZE;
        sha256_hex(bytes, ORIGINAL_SIZE, r.mesh_sha256);
        r.mesh_format = "stl";
        r.stats = stats;
        r.descriptor = d;
        now_iso8601(r.created_at);
        rc = store_skull_insert(w, &r, NULL, NULL, &e);
        if (i == 0)
            memcpy(first_prefill_id, r.id, SKULL_ID_SIZE);
        swkdd_descriptor_free(d);
    }
    rc = rc == 0 ? store_commit(w, &e) : rc;
    store_writer_unlock(st);
    registry_close(g);
    json_decref(stats);
    free(bytes);
    if (rc < 0)
        fprintf(stderr, "prefill: %s\n", e.text);
    return rc;
}

/* ---- the enrolling thread --------------------------------------------------------- */

static struct {
    pthread_mutex_t lock;
    char (*ids)[SKULL_ID_SIZE]; /* in acknowledgement order */
    int acked, failed;
    atomic_int stop;
    char failure[300];
} W = {.lock = PTHREAD_MUTEX_INITIALIZER};

static int acked_count(void)
{
    pthread_mutex_lock(&W.lock);
    int n = W.acked;
    pthread_mutex_unlock(&W.lock);
    return n;
}

/* Enrols one synthetic descriptor; 1 with its id when the daemon acknowledged it. */
static int enrol_descriptor(daemon_t *d, uint64_t *seed, char id[SKULL_ID_SIZE], char *why, size_t size)
{
    swkdd_descriptor *desc = synth_descriptor(seed);
    json_t *j = descriptor_to_json(desc, NULL, NULL, 0);
    char *text = json_dumps(j, JSON_COMPACT);
    http_resp r;
    http_do(d, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    json_t *rec = resp_json(&r);
    const char *got = json_string_value(json_object_get(rec, "id"));
    int ok = r.status == 201 && got;
    if (ok)
        snprintf(id, SKULL_ID_SIZE, "%s", got);
    else
        snprintf(why, size, "%ld %.200s", r.status, r.body ? r.body : "(no answer)");
    json_decref(rec);
    http_resp_free(&r);
    free(text);
    json_decref(j);
    swkdd_descriptor_free(desc);
    return ok;
}

static void *enroller(void *arg)
{
    (void)arg;
    uint64_t seed = 1000003;
    while (!atomic_load(&W.stop)) {
        char id[SKULL_ID_SIZE], why[300];
        int ok = enrol_descriptor(&D, &seed, id, why, sizeof why);
        pthread_mutex_lock(&W.lock);
        if (ok && W.acked < MAX_ACKED)
            memcpy(W.ids[W.acked++], id, SKULL_ID_SIZE);
        else if (!ok && W.failed++ == 0)
            snprintf(W.failure, sizeof W.failure, "%s", why);
        pthread_mutex_unlock(&W.lock);
    }
    return NULL;
}

/* ---- the tests ------------------------------------------------------------------ */

/* Records with their vectors, eigenvalues and intact originals. */
static void check_records_whole(const char *db, const char *what)
{
    CHECK(dbv_file_scalar(db, "SELECT count(*) FROM skulls WHERE pk NOT IN (SELECT skull FROM skull_vectors)") == 0 &&
              dbv_file_scalar(db, "SELECT count(*) FROM skulls WHERE pk NOT IN (SELECT skull FROM skull_spectra)") == 0,
          "%s: every record has its descriptor", what);
    CHECK(dbv_file_scalar(db, "SELECT count(*) FROM skulls WHERE has_original = 1 AND pk NOT IN "
                    "(SELECT skull FROM skull_meshes)") == 0,
          "%s: every original is there", what);
    sqlite3 *c;
    int bad = 0, seen = 0;
    if (sqlite3_open_v2(db, &c, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK) {
        sqlite3_stmt *st;
        const char *sql = "SELECT s.mesh_sha256, m.bytes FROM skulls s JOIN skull_meshes m ON m.skull = s.pk";
        if (sqlite3_prepare_v2(c, sql, -1, &st, NULL) == SQLITE_OK)
            while (sqlite3_step(st) == SQLITE_ROW) {
                char hex[65];
                sha256_hex(sqlite3_column_blob(st, 1), (size_t)sqlite3_column_bytes(st, 1), hex);
                bad += strcmp(hex, (const char *)sqlite3_column_text(st, 0)) != 0;
                seen++;
            }
        sqlite3_finalize(st);
    }
    sqlite3_close(c);
    CHECK(seen == PREFILL && bad == 0, "%s: %d originals, %d with a wrong SHA-256", what, seen, bad);
}

static void test_backup_while_enrolling(const char *copy)
{
    pthread_t t;
    W.ids = calloc(MAX_ACKED, SKULL_ID_SIZE);
    pthread_create(&t, NULL, enroller, NULL);
    for (int i = 0; i < 1200 && acked_count() < 5 && !W.failed; i++)
        harness_sleep_ms(50);
    int before = acked_count();
    int rc = run((const char *[]){"backup", "--db", D.db, "--out", copy, "--step-pages", "8",
                                  "--sleep-ms", "2", NULL});
    int after = acked_count();
    atomic_store(&W.stop, 1);
    pthread_join(t, NULL);
    CHECK(rc == 0, "backup during enrolment: exit %d: %s", rc, output("err"));
    CHECK(W.failed == 0, "the daemon kept enrolling during the backup: %d failed, first: %s",
          W.failed, W.failure);
    CHECK(before >= 5, "enrolments acknowledged before the backup: %d", before);
    char tmp[420];
    snprintf(tmp, sizeof tmp, "%s.tmp", copy);
    CHECK(!file_exists(tmp), "no %s left behind", tmp);
    int steps = 0;
    const char *o = output("out");
    const char *s = strstr(o, " steps");
    while (s && s > o && s[-1] >= '0' && s[-1] <= '9')
        s--;
    if (s)
        steps = atoi(s);
    CHECK(steps > 10, "the copy went in steps (%d): %s", steps, o);
    printf("backup: %d steps; %d enrolments acknowledged during the copy\n", steps, after - before);

    CHECK(integrity_ok(copy), "the copy passes integrity_check");
    int count;
    const migration *m = migrations_list(&count);
    CHECK(dbv_file_scalar(copy, "PRAGMA user_version") == m[count - 1].version, "schema version of the copy");
    CHECK(dbv_file_scalar(copy, "SELECT count(*) FROM skulls WHERE label LIKE 'prefill-%'") == PREFILL,
          "every prefilled record is in the copy");
    int prefix = 0, holes = 0;
    for (int i = 0; i < W.acked; i++) {
        if (!has_id(copy, W.ids[i]))
            continue;
        if (prefix != i) /* an earlier acknowledged record is missing */
            holes++;
        prefix = i + 1;
    }
    CHECK(prefix >= before, "every record acknowledged before the backup is in it: %d of %d", prefix, before);
    CHECK(holes == 0, "the copy is a snapshot: its enrolled records are a prefix of the acknowledged ones");
    CHECK(dbv_file_scalar(copy, "SELECT count(*) FROM skulls") == PREFILL + prefix,
          "no record in the copy that was not acknowledged");
    check_records_whole(copy, "backup");
    CHECK(http_get_status(&D, "/readyz") == 200, "the daemon still answers");
}

static void test_backup_after_kill9(const char *copy)
{
    char id[SKULL_ID_SIZE] = "", why[300] = "";
    uint64_t seed = 555;
    CHECK(enrol_descriptor(&D, &seed, id, why, sizeof why), "enrol before kill -9: %s", why);
    daemon_kill9(&D);
    int rc = run((const char *[]){"backup", "--db", D.db, "--out", copy, NULL});
    CHECK(rc == 0, "backup of a database whose daemon was killed: %d %s", rc, output("err"));
    CHECK(integrity_ok(copy) && has_id(copy, id), "the copy has the last acknowledged record %s", id);
}

static void test_restore(const char *backup)
{
    char db[300];
    path_in_dir(db, sizeof db, "restored/swkdd.db");
    char dir[400];
    path_in_dir(dir, sizeof dir, "restored");
    mkdir(dir, 0755);
    int rc = run((const char *[]){"restore", "--db", db, "--from", backup, NULL});
    CHECK(rc == 0, "restore into a new path: %d %s", rc, output("err"));
    check_restore_row(db, backup, NULL);
    char side[420];
    snprintf(side, sizeof side, "%s-wal", backup);
    CHECK(!file_exists(side), "the backup stays one file: reading it left no %s", side);
    long long count = dbv_file_scalar(backup, "SELECT count(*) FROM skulls");
    CHECK(integrity_ok(db) && dbv_file_scalar(db, "SELECT count(*) FROM skulls") == count,
          "the restored database holds the backup's %lld records", count);

    daemon_t R = D;
    R.pid = 0;
    R.port = 0;
    snprintf(R.db, sizeof R.db, "%s", db);
    snprintf(R.portfile, sizeof R.portfile, "%s/port2", D.dir);
    CHECK(daemon_start(&R, (const char *[]){"--quiet", NULL}) == 0, "a daemon serves the restored database");
    char path[200];
    snprintf(path, sizeof path, "/v1/skulls/%s/mesh", first_prefill_id);
    http_resp r;
    http_do(&R, "GET", path, NULL, NULL, 0, &r);
    unsigned char want[ORIGINAL_SIZE];
    original_bytes(0, want);
    CHECK(r.status == 200 && r.len == ORIGINAL_SIZE && !memcmp(r.body, want, ORIGINAL_SIZE),
          "the original bytes come back from the restored database: %ld, %zu bytes", r.status, r.len);
    http_resp_free(&r);
    snprintf(path, sizeof path, "/v1/skulls/%s", W.ids[0]);
    CHECK(http_get_status(&R, path) == 200, "an enrolled record is served");

    rc = run((const char *[]){"restore", "--db", db, "--from", backup, "--force", NULL});
    CHECK(rc == 1 && strstr(output("err"), "in use"), "restore refuses a database in use: %d %s", rc, output("err"));

    /* A change that sits in the WAL when the daemon dies. */
    char extra[SKULL_ID_SIZE] = "", why[300] = "";
    uint64_t seed = 777;
    CHECK(enrol_descriptor(&R, &seed, extra, why, sizeof why), "enrol into the restored database: %s", why);
    daemon_kill9(&R);
    char wal[420];
    snprintf(wal, sizeof wal, "%s-wal", db);
    CHECK(file_exists(wal), "the killed daemon left a WAL");

    rc = run((const char *[]){"restore", "--db", db, "--from", backup, NULL});
    CHECK(rc == 1 && strstr(output("err"), "--force"), "restore refuses to replace without --force: %d %s", rc,
          output("err"));
    CHECK(has_id(db, extra), "the database is untouched after the refusal");

    rc = run((const char *[]){"restore", "--db", db, "--from", backup, "--force", NULL});
    CHECK(rc == 0 && strstr(output("out"), "kept as"), "forced restore: %d %s %s", rc, output("out"), output("err"));
    CHECK(integrity_ok(db) && !has_id(db, extra) && dbv_file_scalar(db, "SELECT count(*) FROM skulls") == count,
          "the forced restore holds the backup, not the old WAL's changes");
    const char *k = strstr(output("out"), "kept as ");
    char kept[420] = "";
    if (k)
        sscanf(k + 8, "%419s", kept);
    CHECK(kept[0] && integrity_ok(kept) && has_id(kept, extra),
          "the replaced database is kept whole, with the change from its WAL: %s", kept);
    check_restore_row(db, backup, kept);
    CHECK(dbv_file_scalar(kept, "SELECT count(*) FROM audit WHERE action = 'restore'") == 1 &&
              dbv_file_scalar(kept, "SELECT count(*) FROM audit WHERE action = 'enrol'") >
                  dbv_file_scalar(db, "SELECT count(*) FROM audit WHERE action = 'enrol'"),
          "the kept database has the first restore's row and the enrolment rolled back");
    R.port = 0;
    if (daemon_start(&R, (const char *[]){"--quiet", NULL}) == 0) {
        snprintf(path, sizeof path, "/v1/skulls/%s", extra);
        CHECK(http_get_status(&R, path) == 404, "the daemon on the restored database does not know %s", extra);
        daemon_stop(&R);
    } else {
        CHECK(0, "the daemon starts on the force-restored database");
    }
}

/* A backup of schema 002 (before the restore action existed): the restore migrates it,
 * keeping its audit rows and targets, and appends its row. */
static void test_restore_old_schema(void)
{
    char old[400], db[400];
    path_in_dir(old, sizeof old, "schema2.db");
    path_in_dir(db, sizeof db, "restored/schema2.db");
    int count;
    const migration *m = migrations_list(&count);
    sqlite3 *c;
    int ok = sqlite3_open(old, &c) == SQLITE_OK && sqlite3_exec(c, m[0].sql, NULL, NULL, NULL) == SQLITE_OK &&
             sqlite3_exec(c, m[1].sql, NULL, NULL, NULL) == SQLITE_OK &&
             sqlite3_exec(c, "PRAGMA user_version = 2;"
                             "INSERT INTO audit (time, key_name, client, action, targets, status) VALUES "
                             "('2025-01-01T00:00:00.000Z', 'lab', '10.0.0.9', 'delete', '[\"sk_old\"]', 204);"
                             "INSERT INTO audit_targets VALUES ('sk_old', 1);", NULL, NULL, NULL) == SQLITE_OK;
    sqlite3_close(c);
    CHECK(ok, "a schema 002 database with one audit row");
    int rc = run((const char *[]){"restore", "--db", db, "--from", old, NULL});
    CHECK(rc == 0 && strstr(output("out"), "migrated from schema version 2"), "restore of schema 002: %d %s %s",
          rc, output("out"), output("err"));
    CHECK(dbv_file_scalar(db, "PRAGMA user_version") == m[count - 1].version, "the restored copy is migrated");
    CHECK(dbv_file_scalar(db, "SELECT count(*) FROM audit WHERE id = 1 AND action = 'delete' AND client = '10.0.0.9'") == 1 &&
              dbv_file_scalar(db, "SELECT count(*) FROM audit_targets WHERE target = 'sk_old' AND audit = 1") == 1,
          "the migration keeps the old audit row and its target");
    check_restore_row(db, old, NULL);
}

static void test_errors(const char *good)
{
    char missing[400], text[400], out[400], plain[400], newer[400], bad[400], target[400], notdir[400];
    path_in_dir(missing, sizeof missing, "missing.db");
    path_in_dir(text, sizeof text, "text.db");
    path_in_dir(out, sizeof out, "e.db");
    path_in_dir(plain, sizeof plain, "plain.db");
    path_in_dir(newer, sizeof newer, "newer.db");
    path_in_dir(bad, sizeof bad, "bad.db");
    path_in_dir(target, sizeof target, "target.db");
    path_in_dir(notdir, sizeof notdir, "text.db/x.db");
    FILE *f = fopen(text, "w");
    if (f) {
        fputs("this is not a database\n", f);
        fclose(f);
    }
    char outtmp[420];
    snprintf(outtmp, sizeof outtmp, "%s.tmp", out);

    int rc = run((const char *[]){"backup", "--db", missing, "--out", out, NULL});
    CHECK(rc == 3 && strstr(output("err"), "no such file") && !file_exists(out), "backup of a missing database: %d %s", rc, output("err"));
    rc = run((const char *[]){"backup", "--db", text, "--out", out, NULL});
    CHECK(rc == 3 && strstr(output("err"), "not an SQLite database") && !file_exists(out) && !file_exists(outtmp),
          "backup of a text file: %d %s", rc, output("err"));
    sqlite3 *c;
    if (sqlite3_open(plain, &c) == SQLITE_OK)
        sqlite3_exec(c, "CREATE TABLE t (x); INSERT INTO t VALUES (1);", NULL, NULL, NULL);
    sqlite3_close(c);
    rc = run((const char *[]){"backup", "--db", plain, "--out", out, NULL});
    CHECK(rc == 3 && strstr(output("err"), "not a swkdd database"), "backup of another SQLite database: %d %s", rc, output("err"));
    rc = run((const char *[]){"backup", "--db", good, "--out", notdir, NULL});
    CHECK(rc == 1 && strstr(output("err"), "cannot create"), "backup to an unwritable place: %d %s", rc, output("err"));
    rc = run((const char *[]){"backup", "--db", good, "--out", good, NULL});
    CHECK(rc == 2, "backup onto the database itself: %d %s", rc, output("err"));
    rc = run((const char *[]){"backup", "--db", good, "--out", text, NULL});
    CHECK(rc == 1 && strstr(output("err"), "already exists"), "backup over an existing file: %d %s", rc, output("err"));
    size_t n = 0;
    char *kept = read_file(text, &n);
    CHECK(kept && n == 23 && !memcmp(kept, "this is not a database\n", n), "the existing file is untouched");
    free(kept);
    rc = run((const char *[]){"backup", "--db", good, "--out", out, "--force", "--quiet", NULL});
    CHECK(rc == 0 && integrity_ok(out) && !output("out")[0], "backup with --force --quiet: %d %s", rc, output("err"));
    CHECK(run((const char *[]){"backup", "--db", good, NULL}) == 2, "backup without --out");
    CHECK(run((const char *[]){"backup", "--db", good, "--out", out, "--frobnicate", NULL}) == 2, "unknown option");
    CHECK(run((const char *[]){"backup", "--help", NULL}) == 0 && strstr(output("out"), "--step-pages"), "backup --help");
    CHECK(run((const char *[]){"restore", "--help", NULL}) == 0 && strstr(output("out"), "--force"), "restore --help");
    CHECK(run((const char *[]){"restore", "--db", target, NULL}) == 2, "restore without --from");

    /* a schema newer than this binary: backed up (with a note), not restored */
    copy_file(good, newer);
    if (sqlite3_open(newer, &c) == SQLITE_OK)
        sqlite3_exec(c, "PRAGMA user_version = 99", NULL, NULL, NULL);
    sqlite3_close(c);
    rc = run((const char *[]){"backup", "--db", newer, "--out", out, "--force", NULL});
    CHECK(rc == 0 && strstr(output("err"), "newer"), "backup of a newer schema works and says so: %d %s", rc, output("err"));
    rc = run((const char *[]){"restore", "--db", target, "--from", newer, NULL});
    CHECK(rc == 3 && strstr(output("err"), "newer") && !file_exists(target), "restore of a newer schema: %d %s", rc, output("err"));

    rc = run((const char *[]){"restore", "--db", target, "--from", missing, NULL});
    CHECK(rc == 3 && !file_exists(target), "restore from a missing file: %d %s", rc, output("err"));
    rc = run((const char *[]){"restore", "--db", target, "--from", text, NULL});
    CHECK(rc == 3 && strstr(output("err"), "not an SQLite database"), "restore from a text file: %d %s", rc, output("err"));
    rc = run((const char *[]){"restore", "--db", target, "--from", plain, NULL});
    CHECK(rc == 3 && strstr(output("err"), "not a swkdd database"), "restore from another SQLite database: %d %s", rc, output("err"));

    /* a damaged backup: a page in the middle overwritten */
    copy_file(good, bad);
    long long pages = dbv_file_scalar(bad, "PRAGMA page_count"), size = dbv_file_scalar(bad, "PRAGMA page_size");
    f = fopen(bad, "r+b");
    if (f && pages > 4) {
        unsigned char junk[65536];
        memset(junk, 0xa5, sizeof junk);
        fseek(f, (long)(pages / 2 * size), SEEK_SET);
        fwrite(junk, 1, (size_t)size, f);
    }
    if (f)
        fclose(f);
    rc = run((const char *[]){"restore", "--db", target, "--from", bad, NULL});
    CHECK(rc == 3 && strstr(output("err"), bad) && !file_exists(target), "restore from a damaged backup: %d %s", rc, output("err"));
    char rtmp[420];
    snprintf(rtmp, sizeof rtmp, "%s.restore-tmp", target);
    CHECK(!file_exists(rtmp), "no temporary copy left behind");
    rc = run((const char *[]){"backup", "--db", bad, "--out", out, "--force", NULL});
    CHECK(rc == 3 && (strstr(output("err"), "damaged") || strstr(output("err"), "corrupt")),
          "backup of a damaged database: %d %s", rc, output("err"));
    CHECK(integrity_ok(out), "the previous backup survives a failed one");
}

int main(void)
{
    if (daemon_init(&D, "backup") < 0 || prefill() < 0) {
        CHECK(0, "setup");
        return check_report("test_backup");
    }
    if (daemon_start(&D, (const char *[]){"--quiet", NULL}) < 0) {
        CHECK(0, "the daemon starts");
        daemon_dump_log(&D);
        daemon_cleanup(&D);
        return check_report("test_backup");
    }
    char copy[400], copy2[400];
    path_in_dir(copy, sizeof copy, "backup.db");
    path_in_dir(copy2, sizeof copy2, "backup2.db");
    test_backup_while_enrolling(copy);
    test_backup_after_kill9(copy2);
    test_restore(copy);
    test_restore_old_schema();
    test_errors(copy);
    if (check_failed)
        daemon_dump_log(&D);
    free(W.ids);
    daemon_cleanup(&D);
    return check_report("test_backup");
}
