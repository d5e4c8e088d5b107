/*
 * test_redescribe.c — moving a database of an older descriptor format to this build's
 * (store/registry_upgrade.c): every record described again from its original, all or
 * nothing. Most tests start from format 2 (other parameters); test_format_4 from format 4
 * and test_descriptors_only from formats 5 and 6, whose parameters are today's (format 5
 * changed the glue only, format 6 the caps, format 7 the spectrum's reading).
 *
 * The databases are format 2's as its last builds left them: parameters holes absent (format 2's
 * default, open) and spectrum_mass lumped, format 2 everywhere, records enrolled from cut
 * spheres (so capping changes their vectors) and, where a test wants one, a record enrolled
 * from a descriptor alone. The reference for "described again" is a fresh
 * swkdd_describe_bytes of the same original with the new parameters: equal to the bit.
 * The last test runs the real daemon on such a database.
 */
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "check.h"
#include "db_verify.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "record.h"
#include "registry.h"
#include "server_harness.h"
#include "sha256.h"
#include "store.h"

static char dir[] = "/tmp/swkdd-test-redescribe-XXXXXX";

static swkdd_params old_params(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.holes = SWKDD_HOLES_OPEN;
    p.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    p.fairing = SWKDD_FAIRING_NONE; /* format 2 and 3 had no fairing */
    return p;
}

/* A sphere cut open at height z, jittered by seed: a distinct mesh with one border. */
static char *cut_obj(int i, size_t *size)
{
    swkdd_mesh *m = meshgen_cut_sphere(3, 0.2 + 0.15 * i);
    meshgen_jitter(m, 0.005, 100 + (uint64_t)i);
    return meshgen_obj_text(m, size);
}

static long long db_count(const char *file, const char *sql)
{
    sqlite3 *db = dbv_open(file);
    long long n = db ? dbv_scalar(db, sql) : -1;
    sqlite3_close(db);
    return n;
}

/* db_verify.h's whole-database checks; the record count. */
static long long db_consistent(const char *file, const char *what)
{
    sqlite3 *db = dbv_open(file);
    long long n = db ? dbv_check_all(db, what) : -1;
    sqlite3_close(db);
    return n;
}

static char *db_text(const char *file, const char *sql)
{
    sqlite3 *db;
    sqlite3_stmt *st;
    char *out = NULL;
    if (sqlite3_open(file, &db) == SQLITE_OK &&
        sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
            out = strdup((const char *)sqlite3_column_text(st, 0));
        sqlite3_finalize(st);
    }
    sqlite3_close(db);
    return out;
}

static int db_exec(const char *file, const char *sql)
{
    sqlite3 *db;
    int rc = sqlite3_open(file, &db) == SQLITE_OK ? sqlite3_exec(db, sql, NULL, NULL, NULL) : -1;
    sqlite3_close(db);
    return rc;
}

/* Enrols mesh i under p, with its original or (with_mesh 0) from the descriptor alone. */
static void enrol(registry *g, int i, int with_mesh, const swkdd_params *p, char id[SKULL_ID_SIZE])
{
    size_t size = 0;
    char *bytes = cut_obj(i, &size);
    swkdd_error e = {0};
    swkdd_descriptor *d = bytes ? swkdd_describe_bytes(bytes, size, SWKDD_FORMAT_OBJ, NULL, p, &e)
                                : NULL;
    skull_new r;
    memset(&r, 0, sizeof r);
    make_id("sk_", r.id, sizeof r.id);
    r.source = with_mesh ? "upload" : "descriptor";
    meta_init(&r.meta);
    if (with_mesh) {
        r.mesh_bytes = bytes;
        r.mesh_size = size;
        sha256_hex(bytes, size, r.mesh_sha256);
        r.mesh_format = "obj";
        r.mesh_name = "cut.obj";
    }
    r.stats = d ? mesh_stats_to_json(swkdd_descriptor_stats(d)) : NULL;
    r.descriptor = d;
    now_iso8601(r.created_at);
    char existing[SKULL_ID_SIZE];
    CHECK(d && registry_enrol(g, &r, NULL, NULL, existing, &e) == 0, "enrol %d: %s", i, e.text);
    snprintf(id, SKULL_ID_SIZE, "%s", r.id);
    json_decref(r.stats);
    swkdd_descriptor_free(d);
    free(bytes);
}

/* FILE as the last format-2 builds left it: `meshes` records from meshes 0.., then `bare` from
 * descriptors alone (meshes after those); ids in order. */
static void make_format_2(const char *file, int meshes, int bare, char ids[][SKULL_ID_SIZE])
{
    swkdd_params p = old_params();
    swkdd_error e = {0};
    registry *g = registry_open(file, STORE_CREATE, &p, &e);
    CHECK(g != NULL, "create %s: %s", file, e.text);
    for (int i = 0; g && i < meshes + bare; i++)
        enrol(g, i, i < meshes, &p, ids[i]);
    registry_close(g);
    CHECK(db_exec(file, "UPDATE meta SET value = json_remove(json_set(value, '$.version', 2), "
                        "'$.holes') WHERE key = 'params'; UPDATE skulls SET "
                        "descriptor_version = 2, params = json_remove(json_set(params, "
                        "'$.version', 2), '$.holes')") == SQLITE_OK,
          "made %s format 2", file);
}

/* Record id's stored descriptor equals a fresh description of mesh i under the defaults. */
static int matches_fresh(registry *g, const char *file, const char *id, int i)
{
    size_t size = 0;
    char *bytes = cut_obj(i, &size);
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_error e = {0};
    swkdd_descriptor *want = swkdd_describe_bytes(bytes, size, SWKDD_FORMAT_OBJ, NULL, &p, &e);
    free(bytes);
    skull_record r;
    int same = want && registry_get_record(g, id, STORE_WITH_DESCRIPTOR, &r, &e) == 1;
    if (same) {
        int bins = swkdd_descriptor_bins(want), k1, k2;
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            same &= !memcmp(swkdd_descriptor_vector(want, (swkdd_variant)v),
                            swkdd_descriptor_vector(r.descriptor, (swkdd_variant)v),
                            (size_t)bins * sizeof(double));
        const double *a = swkdd_descriptor_eigenvalues(want, &k1);
        const double *b = swkdd_descriptor_eigenvalues(r.descriptor, &k2);
        same &= k1 == k2 && !memcmp(a, b, (size_t)k1 * sizeof *a);
        same &= swkdd_descriptor_version(r.descriptor) == SWKDD_FORMAT_VERSION;
        char sql[200], sha[65];
        descriptor_sha256(want, sha);
        snprintf(sql, sizeof sql, "SELECT descriptor_sha256 = '%s' FROM skulls WHERE id = '%s'",
                 sha, id);
        same &= db_count(file, sql) == 1;
        record_free(&r);
    }
    swkdd_descriptor_free(want);
    return same;
}

static int upgrade(registry *g, registry_upgrade_result *res, swkdd_error *e)
{
    registry_upgrade_opts o = {.threads = 2, .who = "local:test"};
    return registry_upgrade(g, &o, res, e);
}

/* A record from a descriptor alone blocks the move and is named; once it is gone, the next
 * opening moves every record, bit for bit what a fresh enrolment would store. */
static void test_blocked_then_moved(void)
{
    char file[300], ids[3][SKULL_ID_SIZE];
    snprintf(file, sizeof file, "%s/blocked.db", dir);
    make_format_2(file, 2, 1, ids);
    swkdd_error e = {0};
    registry *g = registry_open(file, STORE_READONLY, NULL, &e);
    CHECK(!g && strstr(e.text, "format 2") && strstr(e.text, "for writing"),
          "read-only, a format-2 database is refused with what to do: %s", e.text);
    g = registry_open(file, 0, NULL, &e);
    CHECK(g && registry_upgrade_pending(g), "opened for writing, it waits for the move: %s",
          e.text);
    CHECK(g && registry_load(g, &e) < 0 && strstr(e.text, "described again"),
          "loading before the move is refused: %s", e.text);
    registry_upgrade_result res;
    CHECK(g && upgrade(g, &res, &e) == 0, "upgrade: %s", e.text);
    CHECK(res.blocked == 1 && res.redescribed == 0 && res.records == 3 &&
              strstr(res.message, ids[2]) && strstr(res.message, "holes=open") &&
              strstr(res.message, "holes=capped") && strstr(res.message, "fairing=none") &&
              strstr(res.message, "fairing=implicit") && !strstr(res.message, ids[0]),
          "blocked by the descriptor-only record, named: %s", res.message);
    CHECK(g && registry_params(g)->holes == SWKDD_HOLES_OPEN &&
              registry_params(g)->spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED,
          "the database stays on its parameters");
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7 AND "
                         "json_extract(params, '$.version') = 7") == 3 &&
              db_count(file, "SELECT json_extract(value, '$.version') FROM meta WHERE key = "
                             "'params'") == 7 &&
              db_count(file, "SELECT count(*) FROM meta WHERE key = 'redescribe_to'") == 1 &&
              db_count(file, "SELECT count(*) FROM redescribe_staging") == 0,
          "it says format 7 on them, and still wants the move");
    CHECK(db_consistent(file, "blocked") == 3, "the database is whole");
    CHECK(g && registry_load(g, &e) == 3, "all three records load: %s", e.text);
    registry_close(g);
    g = registry_open(file, STORE_READONLY, NULL, &e);
    CHECK(g && !registry_upgrade_pending(g), "read-only, it opens as it is: %s", e.text);
    registry_close(g);

    g = registry_open(file, 0, NULL, &e);
    CHECK(g && registry_upgrade_pending(g) && upgrade(g, &res, &e) == 0 && res.blocked == 1,
          "the next opening tries again, still blocked: %s", res.message);
    CHECK(g && registry_delete(g, ids[2], NULL, NULL, &e) == 1, "delete the blocker: %s", e.text);
    registry_close(g);
    g = registry_open(file, 0, NULL, &e);
    CHECK(g && upgrade(g, &res, &e) == 0 && res.blocked == 0 && res.redescribed == 2,
          "then both records are described again: %s (%s)", res.message, e.text);
    CHECK(g && registry_params(g)->holes == SWKDD_HOLES_CAPPED &&
              registry_params(g)->spectrum_mass == SWKDD_SPECTRUM_MASS_MIXED,
          "the database now has format 7's defaults");
    CHECK(g && matches_fresh(g, file, ids[0], 0) && matches_fresh(g, file, ids[1], 1),
          "each record is what a fresh description of its original gives, to the bit");
    CHECK(db_count(file, "SELECT count(*) FROM meta WHERE key = 'redescribe_to'") == 0 &&
              db_count(file, "SELECT count(*) FROM redescribe_staging") == 0 &&
              db_count(file, "SELECT count(*) FROM skulls WHERE json_extract(params, '$.holes') "
                             "= 'capped' AND descriptor_version = 7") == 2,
          "nothing is left waiting");
    CHECK(db_count(file, "SELECT count(*) FROM audit WHERE action = 'redescribe' AND key_name = "
                         "'local:test' AND json_extract(detail, '$.records') = 2 AND "
                         "json_extract(detail, '$.from_format') = 7 AND "
                         "json_extract(detail, '$.to_params.holes') = 'capped' AND "
                         "json_extract(detail, '$.from_params.holes') = 'open'") == 1,
          "one audit row says what moved");
    CHECK(db_consistent(file, "moved") == 2, "the database is whole (hashes match the vectors)");
    CHECK(g && registry_load(g, &e) == 2, "the records load: %s", e.text);
    registry_close(g);
    g = registry_open(file, 0, NULL, &e);
    CHECK(g && !registry_upgrade_pending(g), "reopened, nothing is pending: %s", e.text);
    registry_close(g);
}

/* FILE as a format-4 or format-5 build left it (version 4 or 5): that format with today's
 * parameters, records from meshes 0.. (with their originals where i < meshes, from the
 * descriptor alone after), ids in order, then `extra` SQL (a stale vector, edited stats)
 * run on it. */
static void make_format(const char *file, int version, int meshes, int records,
                        char ids[][SKULL_ID_SIZE], const char *extra)
{
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_error e = {0};
    registry *g = registry_open(file, STORE_CREATE, &p, &e);
    CHECK(g != NULL, "create %s: %s", file, e.text);
    for (int i = 0; g && i < records; i++)
        enrol(g, i, i < meshes, &p, ids[i]);
    registry_close(g);
    char sql[300];
    snprintf(sql, sizeof sql,
             "UPDATE meta SET value = json_set(value, '$.version', %d) WHERE key = 'params'; "
             "UPDATE skulls SET descriptor_version = %d, params = json_set(params, '$.version', "
             "%d)", version, version, version);
    CHECK(db_exec(file, sql) == SQLITE_OK && db_exec(file, extra) == SQLITE_OK,
          "made %s format %d", file, version);
}

/* A database as a format-4 build left it, with today's parameters: formats 5 to 7
 * changed the glue, the caps and the spectrum's reading and no parameter, and every record
 * is described again. Record 0's stored
 * vectors are made stale (mesh 1's spectrum) so that the move shows. */
static void test_format_4(void)
{
    char file[300], ids[2][SKULL_ID_SIZE];
    snprintf(file, sizeof file, "%s/format4.db", dir);
    swkdd_error e = {0};
    make_format(file, 4, 2, 2, ids, /* record 0 (pk 1) stale: record 1's spectrum */
                  "UPDATE skull_vectors SET spectrum = (SELECT spectrum FROM skull_vectors "
                  "WHERE skull = 2) WHERE skull = 1");
    CHECK(db_count(file, "SELECT count(*) FROM skull_vectors a JOIN skull_vectors b ON "
                         "a.skull = 1 AND b.skull = 2 WHERE a.spectrum = b.spectrum") == 1,
          "a record is stale: both hold one spectrum");
    registry *g = registry_open(file, 0, NULL, &e);
    CHECK(g && registry_upgrade_pending(g),
          "a format-4 database waits for the move though its parameters are today's: %s",
          e.text);
    registry_upgrade_result res;
    CHECK(g && upgrade(g, &res, &e) == 0 && res.redescribed == 2 && res.blocked == 0 &&
              strstr(res.message, "format 4") && strstr(res.message, "format 7"),
          "both records described again: %s (%s)", res.message, e.text);
    CHECK(g && matches_fresh(g, file, ids[0], 0) && matches_fresh(g, file, ids[1], 1),
          "each record is a fresh format-7 description of its original, the stale one too");
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7") == 2 &&
              db_count(file, "SELECT count(*) FROM meta WHERE key = 'redescribe_to'") == 0,
          "every record says format 7, nothing waits");
    CHECK(db_consistent(file, "format 4 moved") == 2, "the database is whole");
    registry_close(g);
}

/* A database of `version` with records from descriptors alone: format 7 read every
 * spectrum otherwise, and a mixed spectrum needs the mesh, so each of them blocks the
 * move, named, until it is deleted, even one that formats 5 and 6 kept (closed, in one
 * piece: `extra` says so in its stats). records: 0 with its original, then
 * descriptor-only ones. */
static void descriptors_only(const char *name, int version, int records, const char *extra)
{
    char file[300], ids[4][SKULL_ID_SIZE];
    snprintf(file, sizeof file, "%s/%s.db", dir, name);
    swkdd_error e = {0};
    make_format(file, version, 1, records, ids, extra);
    registry *g = registry_open(file, 0, NULL, &e);
    registry_upgrade_result res;
    CHECK(g && upgrade(g, &res, &e) == 0 && res.blocked == records - 1 &&
              res.redescribed == 0 && !strstr(res.message, ids[0]),
          "format %d: the %d descriptor-only records block, the one with its original does "
          "not: %s (%s)", version, records - 1, res.message, e.text);
    int named = 1;
    for (int i = 1; i < records; i++)
        named &= strstr(res.message, ids[i]) != NULL;
    CHECK(named, "format %d: each blocker is named: %s", version, res.message);
    for (int i = 1; g && i < records; i++)
        CHECK(registry_delete(g, ids[i], NULL, NULL, &e) == 1, "delete it: %s", e.text);
    registry_close(g);
    g = registry_open(file, 0, NULL, &e);
    CHECK(g && upgrade(g, &res, &e) == 0 && res.blocked == 0 && res.redescribed == 1,
          "format %d: then the move completes: %s (%s)", version, res.message, e.text);
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7 AND "
                         "json_extract(params, '$.version') = 7") == 1,
          "format %d: the record says format 7", version);
    CHECK(g && matches_fresh(g, file, ids[0], 0), "the record with its original described again");
    CHECK(g && registry_load(g, &e) == 1, "it loads: %s", e.text);
    CHECK(db_consistent(file, name) == 1, "the database is whole");
    registry_close(g);
}

/* From formats 5 and 6: a closed mesh in one piece, which those formats kept, now blocks
 * like any other descriptor-only record. */
static void test_descriptors_only(void)
{
    const char *closed = "UPDATE skulls SET mesh_stats = json_set(mesh_stats, "
                         "'$.boundary_loops', 0, '$.components', 1, '$.components_kept', 1) "
                         "WHERE pk = 2";
    descriptors_only("format5d", 5, 3, closed);
    descriptors_only("format6d", 6, 2, closed);
}

/* An original that no longer describes blocks the move by name, and the live records
 * are untouched. */
static void test_unreadable_original(void)
{
    char file[300], ids[2][SKULL_ID_SIZE];
    snprintf(file, sizeof file, "%s/broken.db", dir);
    make_format_2(file, 2, 0, ids);
    const char *vectors = "SELECT group_concat(hex(swkdd) || hex(spectrum) || hex(eigenvalues), "
                          "',') FROM skull_vectors JOIN skull_spectra USING (skull)";
    char *before = db_text(file, vectors);
    CHECK(db_exec(file, "UPDATE skull_meshes SET bytes = CAST('v 0 0 0' AS BLOB) WHERE skull = "
                        "(SELECT max(skull) FROM skull_meshes)") == SQLITE_OK,
          "second original broken");
    swkdd_error e = {0};
    registry *g = registry_open(file, 0, NULL, &e);
    registry_upgrade_result res;
    CHECK(g && upgrade(g, &res, &e) == 0 && res.blocked == 1 && strstr(res.message, ids[1]) &&
              strstr(res.message, "cannot be described"),
          "the broken original blocks the move by name: %s (%s)", res.message, e.text);
    char *after = db_text(file, vectors);
    CHECK(before && after && !strcmp(before, after), "the live vectors are untouched");
    CHECK(g && registry_params(g)->holes == SWKDD_HOLES_OPEN && registry_load(g, &e) == 2,
          "the database stays on its parameters and loads: %s", e.text);
    free(before);
    free(after);
    registry_close(g);
}

typedef struct {
    int calls;
    int64_t first_done, total;
} progress_seen;

static void seen(void *ctx, int64_t done, int64_t total)
{
    progress_seen *p = ctx;
    if (!p->calls++)
        p->first_done = done;
    p->total = total;
}

/* A stopped move goes on where it was: a row staged for the target is kept, one staged
 * for other parameters is made again. */
static void test_resume(void)
{
    char file[300], ids[3][SKULL_ID_SIZE];
    snprintf(file, sizeof file, "%s/resume.db", dir);
    make_format_2(file, 3, 0, ids);
    swkdd_error e = {0};
    registry *g = registry_open(file, 0, NULL, &e);
    swkdd_params now, old = old_params();
    swkdd_params_init(&now);
    size_t size;
    char *m0 = cut_obj(0, &size);
    swkdd_descriptor *fresh = swkdd_describe_bytes(m0, size, SWKDD_FORMAT_OBJ, NULL, &now, &e);
    free(m0);
    char *m1 = cut_obj(1, &size);
    swkdd_descriptor *stale = swkdd_describe_bytes(m1, size, SWKDD_FORMAT_OBJ, NULL, &old, &e);
    free(m1);
    json_t *stats = json_object();
    store_conn *w = g ? store_writer_lock(registry_store(g)) : NULL;
    CHECK(w && fresh && stale && store_redescribe_stage(w, 1, fresh, stats, NULL, &e) == 0 &&
              store_redescribe_stage(w, 2, stale, stats, NULL, &e) == 0,
          "staged one row for the target and one for other parameters: %s", e.text);
    if (w)
        store_writer_unlock(registry_store(g));
    progress_seen p = {0};
    registry_upgrade_opts o = {.threads = 1, .progress = seen, .progress_ctx = &p};
    registry_upgrade_result res;
    CHECK(g && registry_upgrade(g, &o, &res, &e) == 0 && res.redescribed == 3,
          "the move completes: %s (%s)", res.message, e.text);
    CHECK(p.calls == 2 && p.first_done == 2 && p.total == 3,
          "only the two records without a valid staged row were described (%d calls, first at "
          "%lld of %lld)", p.calls, (long long)p.first_done, (long long)p.total);
    CHECK(g && matches_fresh(g, file, ids[1], 1) && matches_fresh(g, file, ids[2], 2),
          "the stale row was made again");
    CHECK(db_count(file, "SELECT count(*) FROM audit WHERE action = 'redescribe' AND key_name = "
                         "'swkdd' AND json_extract(detail, '$.from_format') = 2") == 1,
          "the audit row names format 2 and the default actor");
    json_decref(stats);
    swkdd_descriptor_free(fresh);
    swkdd_descriptor_free(stale);
    registry_close(g);
}

/* The daemon's log holds both texts; then it stops cleanly and leaves a whole database of
 * two records. */
static void stop_checked(daemon_t *d, const char *said, const char *also)
{
    size_t size = 0;
    char *log = read_file(d->log, &size);
    CHECK(log && strstr(log, said) && strstr(log, also), "the log says %s, %s", said, also);
    free(log);
    if (check_failed)
        daemon_dump_log(d);
    CHECK(daemon_stop(d) == 0, "stops cleanly");
    CHECK(db_consistent(d->db, "after the daemon") == 2, "the database it left is whole");
    daemon_cleanup(d);
}

/* The real daemon on a format-2 database: it moves it before it says ready, and the
 * records it serves are format 3 with capped holes. */
static void test_daemon(void)
{
    daemon_t d;
    CHECK(daemon_init(&d, "redescribe") == 0, "daemon dir");
    char ids[2][SKULL_ID_SIZE];
    make_format_2(d.db, 2, 0, ids);
    CHECK(daemon_start(&d, NULL) == 0, "the daemon starts on a format-2 database");
    char path[128];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    json_t *rec = http_get_json(&d, path);
    json_t *params = json_object_get(rec, "params");
    CHECK(params && !strcmp(json_string_value(json_object_get(params, "holes")) ?: "", "capped") &&
              json_integer_value(json_object_get(params, "version")) == SWKDD_FORMAT_VERSION,
          "the record it serves is format 3 with capped holes");
    json_decref(rec);
    json_t *audit = http_get_json(&d, "/v1/audit?action=redescribe");
    json_t *row = json_array_get(json_object_get(audit, "audit"), 0);
    CHECK(json_array_size(json_object_get(audit, "audit")) == 1 &&
              json_integer_value(json_object_get(json_object_get(row, "detail"), "records")) == 2,
          "GET /v1/audit shows the move");
    json_decref(audit);
    stop_checked(&d, "\"upgraded\"", "described 2 records again");
}

/* The real daemon on a format-2 database it cannot move: it serves the old reading and says
 * why on every probe, in the log and in the metrics. */
static void test_daemon_blocked(void)
{
    daemon_t d;
    CHECK(daemon_init(&d, "redescribe-blocked") == 0, "daemon dir");
    char ids[2][SKULL_ID_SIZE];
    make_format_2(d.db, 1, 1, ids);
    CHECK(daemon_start(&d, NULL) == 0, "the daemon starts on a format-2 database it cannot move");
    json_t *ready = http_get_json(&d, "/readyz");
    json_t *blocked = json_object_get(ready, "upgrade_blocked");
    const char *msg = json_string_value(json_object_get(blocked, "message"));
    CHECK(json_integer_value(json_object_get(blocked, "records")) == 1 && msg &&
              strstr(msg, ids[1]) && json_integer_value(json_object_get(ready, "enrolled")) == 2,
          "/readyz is ready, serves both records, and names the one that blocks");
    json_decref(ready);
    http_resp m;
    CHECK(http_do(&d, "GET", "/metrics", NULL, NULL, 0, &m) == 200 && m.body &&
              strstr(m.body, "swkdd_upgrade_blocked_records 1"),
          "the metric counts it");
    http_resp_free(&m);
    char path[128];
    snprintf(path, sizeof path, "/v1/skulls/%s", ids[0]);
    json_t *rec = http_get_json(&d, path);
    json_t *params = json_object_get(rec, "params");
    CHECK(params && !strcmp(json_string_value(json_object_get(params, "holes")) ?: "", "open") &&
              !strcmp(json_string_value(json_object_get(params, "spectrum_mass")) ?: "", "lumped") &&
              json_integer_value(json_object_get(params, "version")) == SWKDD_FORMAT_VERSION,
          "the record keeps its reading, now spelt out (open, lumped), and says format 3");
    json_decref(rec);
    stop_checked(&d, "\"upgrade_blocked\"", "\"warn\"");
}

int main(void)
{
    if (!mkdtemp(dir))
        return 1;
    test_blocked_then_moved();
    test_format_4();
    test_descriptors_only();
    test_unreadable_original();
    test_resume();
    test_daemon();
    test_daemon_blocked();
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report("test_redescribe");
}
