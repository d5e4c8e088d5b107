/*
 * test_storage.c — the SQLite store on a real database file in a temporary directory.
 *
 * Covers: migrations (fresh, idempotent reopen, refusing a newer schema), WAL and foreign
 * keys, insert/get/list/patch/delete of records with their vectors and original bytes,
 * duplicate detection, rollback leaving nothing, the start-up scan, SHA-256 against the
 * FIPS 180-4 vectors and metadata validation.
 */
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "check.h"
#include "migrations.h"
#include "descriptor_json.h"
#include "record.h"
#include "registry.h"
#include "sha256.h"
#include "store.h"
#include "synth_descriptor.h"


/* The version the embedded migrations bring a database to: the last one's. */
static int latest_schema(void)
{
    int count = 0;
    const migration *m = migrations_list(&count);
    return count > 0 ? m[count - 1].version : -1;
}

static char dir[] = "/tmp/swkdd-test-storage-XXXXXX";
static char path[256];

static long long sql_count(const char *sql)
{
    sqlite3 *db;
    sqlite3_stmt *st;
    long long n = -1;
    if (sqlite3_open(path, &db) == SQLITE_OK &&
        sqlite3_prepare_v2(db, sql, -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) == SQLITE_ROW)
            n = sqlite3_column_int64(st, 0);
        sqlite3_finalize(st);
    }
    sqlite3_close(db);
    return n;
}

static void test_sha256(void)
{
    char hex[65];
    sha256_hex("abc", 3, hex);
    CHECK(!strcmp(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"), "%s", hex);
    sha256_hex("", 0, hex);
    CHECK(!strcmp(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"), "%s", hex);
    const char *m = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    sha256_hex(m, strlen(m), hex);
    CHECK(!strcmp(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"), "%s", hex);
    char *a = malloc(1000000);
    memset(a, 'a', 1000000);
    sha256_state c;
    unsigned char d[32];
    sha256_begin(&c);
    for (int i = 0; i < 1000000; i += 999) /* odd chunks exercise the buffer */
        sha256_add(&c, a + i, i + 999 > 1000000 ? (size_t)(1000000 - i) : 999);
    sha256_end(&c, d);
    CHECK(d[0] == 0xcd && d[1] == 0xc7 && d[31] == 0xd0, "million a: %02x%02x..%02x", d[0], d[1], d[31]);
    free(a);
}

static void test_meta(void)
{
    swkdd_error e = {0};
    skull_meta m;
    json_t *j = json_loads("{\"label\":\"A 1\",\"sex\":\"F\",\"age\":34.5,\"tags\":[\"x\",\"y\",\"x\"]}", 0, NULL);
    CHECK(meta_from_json(j, &m, &e) == 0, "%s", e.text);
    CHECK(m.sex && !strcmp(m.sex, "female"), "sex normalised");
    CHECK(m.has_age && m.age == 34.5, "age");
    CHECK(json_array_size(m.tags) == 2, "tags de-duplicated: %zu", json_array_size(m.tags));
    meta_free(&m);
    json_decref(j);
    j = json_loads("{\"lable\":\"typo\"}", 0, NULL);
    CHECK(meta_from_json(j, &m, &e) < 0 && e.code == APP_ERR_BAD_REQUEST, "unknown field rejected");
    CHECK(strstr(e.text, "lable") != NULL, "names the field: %s", e.text);
    json_decref(j);
    j = json_loads("{\"age\":200}", 0, NULL);
    CHECK(meta_from_json(j, &m, &e) < 0, "age out of range");
    json_decref(j);
    j = json_loads("{\"sex\":\"yes\"}", 0, NULL);
    CHECK(meta_from_json(j, &m, &e) < 0, "bad sex");
    json_decref(j);
    meta_init(&m);
    CHECK(meta_set_text(&m, "tags", "a, b;c", &e) == 1 && json_array_size(m.tags) == 3, "tag list");
    CHECK(meta_set_text(&m, "age", "12x", &e) < 0, "age text");
    CHECK(meta_set_text(&m, "label", "\xff\xfe", &e) < 0, "invalid UTF-8 rejected");
    CHECK(meta_set_text(&m, "colour", "red", &e) == 0, "unknown key reported as 0");
    meta_free(&m);
}

static void fill_new(skull_new *r, swkdd_descriptor *d, const char *bytes, const char *label,
                     const char *sex, const char *tags)
{
    memset(r, 0, sizeof *r);
    make_id("sk_", r->id, sizeof r->id);
    r->source = "upload";
    meta_init(&r->meta);
    swkdd_error e;
    if (label) meta_set_text(&r->meta, "label", label, &e);
    if (sex) meta_set_text(&r->meta, "sex", sex, &e);
    if (tags) meta_set_text(&r->meta, "tags", tags, &e);
    r->mesh_bytes = bytes;
    r->mesh_size = bytes ? strlen(bytes) : 0;
    if (bytes)
        sha256_hex(bytes, r->mesh_size, r->mesh_sha256);
    r->mesh_format = bytes ? "obj" : NULL;
    r->mesh_name = bytes ? "x.obj" : NULL;
    r->stats = json_pack("{s:i}", "vertices", 42);
    r->descriptor = d;
    now_iso8601(r->created_at);
}

static int insert(store *s, skull_new *r, char existing[SKULL_ID_SIZE], swkdd_error *e)
{
    store_conn *w = store_writer_lock(s);
    int rc = store_begin(w, e);
    if (rc == 0 && (rc = store_skull_insert(w, r, NULL, existing, e)) == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(s);
    return rc;
}

/* Counts the rows that come with their vectors and the stats' vertex count (42). */
static int scan_count(void *ctx, int64_t pk, const char *id, const skull_meta *m,
                      size_t vertices, const void *v[SWKDD_VARIANT_COUNT], int bins,
                      swkdd_error *e)
{
    (void)pk; (void)id; (void)m; (void)e;
    int *n = ctx;
    if (bins == 64 && v[0] && v[2] && vertices == 42)
        (*n)++;
    return 0;
}

static void test_store(void)
{
    swkdd_error e = {0};
    store *s = store_open(path, STORE_CREATE, &e);
    CHECK(s != NULL, "open: %s", e.text);
    if (!s)
        return;
    CHECK(store_schema_version(s) == latest_schema(), "version %d, latest migration %d",
          store_schema_version(s), latest_schema());
    CHECK(sql_count("SELECT count(*) FROM pragma_journal_mode WHERE journal_mode = 'wal'") == 1, "WAL");
    store_conn *w = store_writer_lock(s);
    CHECK(store_meta_set(w, "params", "{\"a\":1}", &e) == 0, "meta set");
    char *v = NULL;
    CHECK(store_meta_get(w, "params", &v, &e) == 1 && v && !strcmp(v, "{\"a\":1}"), "meta get");
    free(v);
    CHECK(store_meta_get(w, "nope", &v, &e) == 0, "meta absent");
    store_writer_unlock(s);

    uint64_t seed = 7;
    swkdd_descriptor *d1 = synth_descriptor(&seed), *d2 = synth_descriptor(&seed);
    swkdd_descriptor *d3 = synth_descriptor(&seed);
    CHECK(d1 && d2 && d3, "synthetic descriptors");
    skull_new a, b, c, dup;
    char existing[SKULL_ID_SIZE] = "";
    fill_new(&a, d1, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "case-A skull", "male", "adult,museum");
    fill_new(&b, d2, "solid x\nendsolid x\n", "case-B skull", "female", "museum");
    fill_new(&c, d3, NULL, "field laptop", NULL, NULL);
    c.source = "descriptor";
    CHECK(insert(s, &a, existing, &e) == 0, "insert a: %s", e.text);
    CHECK(insert(s, &b, existing, &e) == 0, "insert b: %s", e.text);
    CHECK(insert(s, &c, existing, &e) == 0, "insert c (no original): %s", e.text);
    fill_new(&dup, d2, a.mesh_bytes, "again", NULL, NULL);
    CHECK(insert(s, &dup, existing, &e) < 0 && e.code == APP_ERR_CONFLICT, "duplicate refused");
    CHECK(!strcmp(existing, a.id), "duplicate names the existing id %s", existing);
    CHECK(sql_count("SELECT count(*) FROM skulls") == 3, "three records after the duplicate");

    store_conn *r = store_reader(s, &e);
    skull_record got;
    CHECK(store_skull_get(r, a.id, STORE_WITH_DESCRIPTOR, &got, &e) == 1, "get a: %s", e.text);
    CHECK(got.meta.label && !strcmp(got.meta.label, "case-A skull"), "label");
    CHECK(got.has_original == 1 && got.mesh_size == (int64_t)a.mesh_size, "original flagged");
    CHECK(got.mesh_sha256 && !strcmp(got.mesh_sha256, a.mesh_sha256), "sha stored");
    CHECK(got.descriptor != NULL, "descriptor rebuilt");
    if (got.descriptor)
        for (int vv = 0; vv < 3; vv++)
            CHECK(!memcmp(swkdd_descriptor_vector(got.descriptor, vv), swkdd_descriptor_vector(d1, vv),
                          64 * sizeof(double)), "variant %d bit-identical", vv);
    json_t *js = record_to_json(&got, 1);
    CHECK(json_is_object(json_object_get(js, "descriptor")), "record JSON has descriptor");
    swkdd_descriptor *back = descriptor_from_json(json_object_get(js, "descriptor"), &e);
    CHECK(back != NULL, "record's descriptor parses as describe --json: %s", e.text);
    swkdd_descriptor_free(back);
    json_decref(js);
    json_t *narrow = NULL, *full = record_warnings(&got);
    CHECK(store_skull_warnings(r, a.id, &narrow, &e) == 1 && full && json_equal(narrow, full),
          "the row's warnings read alone are the record's: %s", e.text);
    json_decref(narrow);
    json_decref(full);
    CHECK(store_skull_warnings(r, "sk_missing", &narrow, &e) == 0 && !narrow,
          "no warnings for a missing id");
    record_free(&got);
    void *bytes;
    size_t size;
    CHECK(store_skull_mesh(r, a.id, &bytes, &size, &e) == 1 && size == a.mesh_size &&
          !memcmp(bytes, a.mesh_bytes, size), "original bytes back");
    free(bytes);
    CHECK(store_skull_mesh(r, c.id, &bytes, &size, &e) == 1 && !bytes && !size, "no original");
    CHECK(store_skull_get(r, "sk_missing", 0, &got, &e) == 0, "missing id");

    skull_record *rows;
    int n;
    int64_t next;
    skull_filter f = {0};
    CHECK(store_skull_list(r, &f, 0, 2, &rows, &n, &next, &e) == 0 && n == 2 && next, "page 1");
    for (int i = 0; i < n; i++) record_free(&rows[i]);
    free(rows);
    CHECK(store_skull_list(r, &f, next, 2, &rows, &n, &next, &e) == 0 && n == 1 && !next, "page 2");
    for (int i = 0; i < n; i++) record_free(&rows[i]);
    free(rows);
    f.tag = "museum";
    int64_t cnt;
    CHECK(store_skull_count(r, &f, &cnt, &e) == 0 && cnt == 2, "tag filter: %lld", (long long)cnt);
    f.sex = "female";
    CHECK(store_skull_count(r, &f, &cnt, &e) == 0 && cnt == 1, "tag+sex filter");
    skull_filter lp = {.label_prefix = "case-"};
    CHECK(store_skull_count(r, &lp, &cnt, &e) == 0 && cnt == 2, "label prefix");
    skull_filter lp2 = {.label_prefix = "%"};
    CHECK(store_skull_count(r, &lp2, &cnt, &e) == 0 && cnt == 0, "prefix is literal, not LIKE");
    int scanned = 0;
    CHECK(store_skull_scan(r, scan_count, &scanned, &e) == 3 && scanned == 3,
          "scan: every row with its vectors and its stats' vertex count");
    store_release(s, r);

    /* patch, rollback, delete */
    skull_meta patch;
    meta_init(&patch);
    meta_set_text(&patch, "age", "41", &e);
    meta_set_text(&patch, "label", "", &e);
    skull_record after;
    w = store_writer_lock(s);
    store_begin(w, &e);
    CHECK(store_skull_patch(w, a.id, &patch, &after, &e) == 1, "patch: %s", e.text);
    store_commit(w, &e);
    CHECK(after.meta.has_age && after.meta.age == 41 && !after.meta.label && after.meta.sex,
          "patched fields changed, others kept");
    record_free(&after);
    store_begin(w, &e);
    CHECK(store_skull_delete(w, b.id, &e) == 1, "delete in txn");
    store_rollback(w);
    CHECK(sql_count("SELECT count(*) FROM skulls") == 3, "rollback restores");
    store_begin(w, &e);
    CHECK(store_skull_delete(w, b.id, &e) == 1, "delete");
    CHECK(store_skull_delete(w, b.id, &e) == 0, "delete again: not found");
    store_commit(w, &e);
    int ok = 0;
    CHECK(store_integrity_check(w, &ok, &e) == 0 && ok, "integrity");
    store_writer_unlock(s);
    meta_free(&patch);
    CHECK(sql_count("SELECT count(*) FROM skull_vectors") == 2, "vectors cascade");
    CHECK(sql_count("SELECT count(*) FROM skull_spectra") == 2, "eigenvalues cascade");
    CHECK(sql_count("SELECT count(*) FROM skull_meshes") == 1, "mesh cascade");
    store_close(s);
    CHECK(access(path, F_OK) == 0, "db file exists");

    s = store_open(path, 0, &e);
    CHECK(s && store_schema_version(s) == latest_schema(), "reopen without create: %s", e.text);
    store_close(s);
    sqlite3 *db;
    sqlite3_open(path, &db);
    sqlite3_exec(db, "PRAGMA user_version = 99", NULL, NULL, NULL);
    sqlite3_close(db);
    s = store_open(path, 0, &e);
    CHECK(!s && strstr(e.text, "newer"), "newer schema refused: %s", e.text);
    store_close(s);
    char missing[300];
    snprintf(missing, sizeof missing, "%s/none.db", dir);
    CHECK(!store_open(missing, 0, &e), "missing db without create fails");
    meta_free(&a.meta); meta_free(&b.meta); meta_free(&c.meta); meta_free(&dup.meta);
    json_decref(a.stats); json_decref(b.stats); json_decref(c.stats); json_decref(dup.stats);
    swkdd_descriptor_free(d1); swkdd_descriptor_free(d2); swkdd_descriptor_free(d3);
}

/* A database created before cdf_range existed stores parameters without it; its
 * descriptors were computed with SPEC's reading, so it must open as cdf_range = min and
 * refuse default (zero) descriptors by name rather than mix the two readings; one made
 * before the mixed mass holds lumped spectra and refuses mixed descriptors the same way. */
/* d's eigenvalues and vectors under the parameters p (its spectrum too when
 * with_spectrum; the lumped mass recomputes it from the eigenvalues). */
static swkdd_descriptor *with_params(const swkdd_descriptor *d, const swkdd_params *p,
                                     int with_spectrum)
{
    int k = 0;
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    return swkdd_descriptor_from_parts(
        p, SWKDD_FORMAT_VERSION, ev, k, swkdd_descriptor_vector(d, SWKDD_VARIANT_SWKDD),
        swkdd_descriptor_vector(d, SWKDD_VARIANT_CDF), swkdd_descriptor_vector(d, SWKDD_VARIANT_SVD),
        with_spectrum ? swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM) : NULL, p->bins, NULL,
        NULL);
}

static void test_legacy_params(void)
{
    char legacy[300];
    snprintf(legacy, sizeof legacy, "%s/legacy.db", dir);
    swkdd_error e = {0};
    registry *g = registry_open(legacy, STORE_CREATE, NULL, &e);
    CHECK(g && registry_params(g)->cdf_range == SWKDD_CDF_RANGE_ZERO,
          "a new database takes the default cdf_range (zero): %s", e.text);
    registry_close(g);
    sqlite3 *db;
    sqlite3_open(legacy, &db);
    CHECK(sqlite3_exec(db,
                       "UPDATE meta SET value = json_remove(value, '$.cdf_range', "
                       "'$.spectrum_mass', '$.holes') WHERE key = 'params'",
                       NULL, NULL, NULL) == SQLITE_OK && sqlite3_changes(db) == 1,
          "stored parameters rewritten without cdf_range, spectrum_mass and holes");
    sqlite3_close(db);
    g = registry_open(legacy, 0, NULL, &e);
    CHECK(g && registry_params(g)->cdf_range == SWKDD_CDF_RANGE_MIN,
          "a database without cdf_range opens as min: %s", e.text);
    uint64_t seed = 11;
    swkdd_descriptor *zero = synth_descriptor(&seed);
    CHECK(g && zero && registry_check_descriptor(g, zero, &e) < 0 && strstr(e.text, "cdf_range"),
          "a zero descriptor is refused, naming cdf_range: %s", e.text);
    CHECK(g && registry_params(g)->spectrum_mass == SWKDD_SPECTRUM_MASS_LUMPED,
          "a database without spectrum_mass opens as lumped");
    CHECK(g && registry_params(g)->holes == SWKDD_HOLES_OPEN,
          "a database without holes opens as open");
    swkdd_params p = *swkdd_descriptor_params(zero);
    p.cdf_range = SWKDD_CDF_RANGE_MIN;
    p.holes = SWKDD_HOLES_OPEN;
    swkdd_descriptor *mixed = with_params(zero, &p, 1);
    CHECK(g && mixed && registry_check_descriptor(g, mixed, &e) < 0 &&
              strstr(e.text, "spectrum_mass"),
          "a min descriptor with the mixed mass is refused, naming spectrum_mass: %s", e.text);
    p.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    swkdd_descriptor *min = with_params(zero, &p, 0);
    CHECK(g && min && registry_check_descriptor(g, min, &e) == 0,
          "a min, lumped, open descriptor is accepted: %s", e.text);
    p.holes = SWKDD_HOLES_CAPPED;
    swkdd_descriptor *capped = with_params(zero, &p, 0);
    CHECK(g && capped && registry_check_descriptor(g, capped, &e) < 0 && strstr(e.text, "holes"),
          "a capped one is refused, naming holes: %s", e.text);
    swkdd_descriptor_free(capped);
    swkdd_descriptor_free(zero);
    swkdd_descriptor_free(mixed);
    swkdd_descriptor_free(min);
    registry_close(g);
}

static long long db_count(const char *file, const char *sql)
{
    char keep[256];
    snprintf(keep, sizeof keep, "%s", path);
    snprintf(path, sizeof path, "%s", file);
    long long n = sql_count(sql);
    snprintf(path, sizeof path, "%s", keep);
    return n;
}

static int db_exec(const char *file, const char *sql)
{
    sqlite3 *db;
    int rc = sqlite3_open(file, &db) == SQLITE_OK ? sqlite3_exec(db, sql, NULL, NULL, NULL) : -1;
    sqlite3_close(db);
    return rc;
}

/* The pending re-description of g is blocked by its `records` records enrolled from a
 * descriptor alone, and the message names them; 1 if so. */
static int upgrade_blocked(registry *g, int64_t records)
{
    registry_upgrade_opts o = {.threads = 1, .who = "local:test"};
    registry_upgrade_result res;
    swkdd_error e = {0};
    int ok = g && registry_upgrade_pending(g) && registry_upgrade(g, &o, &res, &e) == 0 &&
             res.blocked == records && res.redescribed == 0 &&
             strstr(res.message, "descriptor alone") && strstr(res.message, "format 7");
    if (!ok)
        fprintf(stderr, "upgrade: %s (%s)\n", g ? res.message : "no registry", e.text);
    return ok;
}

/* Every record's descriptor reads back whole (GET /v1/skulls/ID does this). */
static void check_descriptors_read_back(registry *g, const char *file, const char *when)
{
    sqlite3 *db;
    sqlite3_stmt *st;
    int rows = 0, read = 0;
    swkdd_error e = {0};
    if (g && sqlite3_open(file, &db) == SQLITE_OK &&
        sqlite3_prepare_v2(db, "SELECT id FROM skulls", -1, &st, NULL) == SQLITE_OK) {
        while (sqlite3_step(st) == SQLITE_ROW) {
            skull_record r;
            rows++;
            if (registry_get_record(g, (const char *)sqlite3_column_text(st, 0),
                                    STORE_WITH_DESCRIPTOR, &r, &e) == 1) {
                read += r.descriptor != NULL;
                record_free(&r);
            }
        }
        sqlite3_finalize(st);
        sqlite3_close(db);
    }
    CHECK(rows > 0 && read == rows, "%s: %d of %d descriptors read back (%s)", when, read, rows,
          e.text);
}

/* A new database FILE holding N records enrolled from synthetic descriptors (seeded by
 * SEED, labelled LABEL), closed again. */
static void make_descriptor_records(const char *file, int n, uint64_t seed, const char *label)
{
    swkdd_error e = {0};
    registry *g = registry_open(file, STORE_CREATE, NULL, &e);
    CHECK(g != NULL, "create %s: %s", file, e.text);
    for (int i = 0; g && i < n; i++) {
        swkdd_descriptor *d = synth_descriptor(&seed);
        skull_new r;
        fill_new(&r, d, NULL, label, NULL, NULL);
        r.source = "descriptor";
        char existing[SKULL_ID_SIZE];
        CHECK(insert(registry_store(g), &r, existing, &e) == 0, "insert: %s", e.text);
        meta_free(&r.meta);
        json_decref(r.stats);
        swkdd_descriptor_free(d);
    }
    registry_close(g);
}

/* A database that the first format-2 binaries upgraded: parameters and spectra of format 2, records
 * still saying 1. Migration 006 mends it, and every descriptor reads back. */
static void test_format2_records_saying_1(void)
{
    char file[300];
    snprintf(file, sizeof file, "%s/format2-records-1.db", dir);
    swkdd_error e = {0};
    make_descriptor_records(file, 2, 9, "f2");
    CHECK(db_exec(file, "UPDATE skulls SET descriptor_version = 1, params = json_set(params, "
                        "'$.version', 1); UPDATE meta SET value = json_set(value, '$.version', 2) "
                        "WHERE key = 'params'; PRAGMA user_version = 5") == SQLITE_OK,
          "made an upgraded format-2 database whose records say 1");
    CHECK(db_exec(file, "DROP TABLE redescribe_staging") == SQLITE_OK, "without schema 007");
    CHECK(db_exec(file, "ALTER TABLE skulls DROP COLUMN descriptor_origin") == SQLITE_OK,
          "without schema 009");
    registry *g = registry_open(file, 0, NULL, &e);
    CHECK(g != NULL, "opens: %s", e.text);
    /* 006 says 2; a database of an older format is described again (since format 5's glue,
     * even with its parameters unchanged), and these synthetic records have no originals:
     * the move is blocked and names them (test_redescribe.c has records that move), and
     * the database says format 7, waiting */
    CHECK(upgrade_blocked(g, 2), "the re-description waits for records with originals");
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7 AND "
                         "json_extract(params, '$.version') = 7") == 2,
          "migration 006 and the format-7 step set the records to format 7");
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_origin = "
                         "'imported_unchecked'") == 2,
          "migration 009 says the descriptor-only records' descriptors were imported unchecked");
    check_descriptors_read_back(g, file, "format-2 database with records saying 1");
    registry_close(g);
}

/* A database of descriptor format 1 (records without the spectrum, parameters and records
 * saying version 1, as 004_spectrum.sql leaves one) opens upgraded: every row gains exactly the
 * spectrum its eigenvalues give and the parameters say format 2; a row whose eigenvalues
 * cannot give one fails the upgrade by name and leaves the database at format 1. */
static void test_format_upgrade(void)
{
    char file[300];
    snprintf(file, sizeof file, "%s/upgrade.db", dir);
    swkdd_error e = {0};
    make_descriptor_records(file, 3, 5, "old");
    const char *to_v1 = "UPDATE skull_vectors SET spectrum = NULL; UPDATE meta SET value = "
                        "json_set(value, '$.version', 1) WHERE key = 'params'; UPDATE skulls "
                        "SET descriptor_version = 1, params = json_set(params, '$.version', 1)";
    CHECK(db_exec(file, to_v1) == SQLITE_OK, "made format 1");
    CHECK(db_exec(file, "UPDATE skull_spectra SET eigenvalues = zeroblob(800) WHERE skull = "
                        "(SELECT min(skull) FROM skull_spectra)") == SQLITE_OK,
          "one record's eigenvalues broken");
    registry *g = registry_open(file, 0, NULL, &e);
    CHECK(!g && strstr(e.text, "pk 1") && strstr(e.text, "spectrum"),
          "a broken row fails the upgrade by name: %s", e.text);
    registry_close(g);
    CHECK(db_count(file, "SELECT count(*) FROM skull_vectors WHERE spectrum IS NULL") == 3 &&
              db_count(file, "SELECT json_extract(value, '$.version') FROM meta WHERE key = "
                             "'params'") == 1,
          "the failed upgrade changed nothing");
    CHECK(db_exec(file, "PRAGMA foreign_keys = ON; DELETE FROM skulls WHERE pk = 1") == SQLITE_OK,
          "broken row removed");
    g = registry_open(file, 0, NULL, &e);
    CHECK(g != NULL, "format 1 opens upgraded: %s", e.text);
    CHECK(db_count(file, "SELECT count(*) FROM skull_vectors WHERE spectrum IS NULL") == 0 &&
              db_count(file, "SELECT json_extract(value, '$.version') FROM meta WHERE key = "
                             "'params'") == 2,
          "every row has its spectrum and the parameters say format 2 (then 7 waits for a "
          "re-description)");
    CHECK(upgrade_blocked(g, 2), "these synthetic records have no originals: blocked, named");
    CHECK(db_count(file, "SELECT json_extract(value, '$.version') FROM meta WHERE key = "
                         "'params'") == 7 &&
              db_count(file, "SELECT count(*) FROM meta WHERE key = 'redescribe_to'") == 1,
          "the parameters say format 7, and the database still wants the move");
    CHECK(g && registry_load(g, &e) == 2, "the upgraded records load: %s", e.text);
    CHECK(db_count(file, "SELECT count(*) FROM skulls WHERE descriptor_version = 7 AND "
                         "json_extract(params, '$.version') = 7") == 2,
          "every record says format 7");
    check_descriptors_read_back(g, file, "after the upgrade");
    sqlite3 *db;
    sqlite3_stmt *st;
    int same = 0, rows = 0;
    if (sqlite3_open(file, &db) == SQLITE_OK &&
        sqlite3_prepare_v2(db, "SELECT v.spectrum, s.eigenvalues FROM skull_vectors v JOIN "
                               "skull_spectra s ON s.skull = v.skull", -1, &st, NULL) == SQLITE_OK) {
        while (sqlite3_step(st) == SQLITE_ROW) {
            double ev[100], want[64], got[64];
            doubles_from_le(sqlite3_column_blob(st, 1), 100, ev);
            doubles_from_le(sqlite3_column_blob(st, 0), 64, got);
            rows++;
            same += swkdd_spectrum_vector(ev, 100, 64, want, NULL) == 0 &&
                    !memcmp(want, got, sizeof want);
        }
        sqlite3_finalize(st);
    }
    sqlite3_close(db);
    CHECK(rows == 2 && same == 2, "stored spectra are exactly the eigenvalues' (%d of %d)", same,
          rows);
    registry_close(g);
}

int main(void)
{
    if (!mkdtemp(dir))
        return 1;
    snprintf(path, sizeof path, "%s/swkdd.db", dir);
    test_sha256();
    test_meta();
    test_store();
    test_legacy_params();
    test_format_upgrade();
    test_format2_records_saying_1();
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report("test_storage");
}
