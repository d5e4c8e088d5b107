/*
 * registry.c — writes that keep the store and the index in step (see registry.h).
 *
 * The index is updated after COMMIT and before the writer lock is released: a search
 * may briefly miss a record that was just committed, but never sees one that was rolled
 * back, and two writes to the same id reach the index in the order they were committed.
 * What the index update allocates is done before COMMIT (skull_index_prepare), so a
 * write that fails for want of memory is rolled back whole instead of being committed
 * and then reported as failed.
 */
#include "registry_internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "apperr.h"
#include "descriptor_json.h"

int registry_write_format(store_conn *w, const swkdd_params *p, const swkdd_params *want,
                          swkdd_error *e)
{
    char *text = params_text(p, SWKDD_FORMAT_VERSION);
    char *wanted = want ? params_text(want, SWKDD_FORMAT_VERSION) : NULL;
    int rc = !text || (want && !wanted) ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory")
                                        : store_record_versions_set(w, SWKDD_FORMAT_VERSION, e);
    if (rc == 0)
        rc = store_record_params_spell_out(w, e);
    if (rc == 0)
        rc = store_meta_set(w, "params", text, e);
    if (rc == 0)
        rc = wanted ? store_meta_set(w, REGISTRY_REDESCRIBE_KEY, wanted, e)
                    : store_exec(w, "DELETE FROM meta WHERE key = '" REGISTRY_REDESCRIBE_KEY "'", e);
    free(text);
    free(wanted);
    return rc;
}

int registry_set_format(registry *g, store_conn *w, const swkdd_params *p,
                        const swkdd_params *want, swkdd_error *e)
{
    int rc = store_begin(w, e);
    if (rc == 0 && (rc = registry_write_format(w, p, want, e)) == 0)
        rc = store_commit(w, e);
    if (rc < 0) {
        store_rollback(w);
        return -1;
    }
    g->params = *p;
    g->version = SWKDD_FORMAT_VERSION;
    return 0;
}

/* Format 1 -> 2: every record gains its spectrum and says format 2 (store_upgrade.c), and
 * the database's parameters then say format 2, in one transaction: a crash leaves format
 * 1 whole. Format 2 -> 3 follows at once. */
static int upgrade_from_format_1(registry *g, store_conn *w, swkdd_error *e)
{
    if (store_begin(w, e) < 0)
        return -1;
    int64_t rows = store_spectrum_backfill(w, g->params.bins, e);
    if (rows >= 0 && store_record_versions_set(w, 2, e) < 0)
        rows = -1;
    char *text = rows < 0 ? NULL : params_text(&g->params, 2);
    int rc = rows < 0 ? -1
             : !text  ? app_error_set(e, SWKDD_ERR_NOMEM, "out of memory")
                      : store_meta_set(w, "params", text, e);
    free(text);
    if (rc == 0 && store_commit(w, e) == 0) {
        fprintf(stderr, "swkdd: upgraded the database from descriptor format 1 to 2: "
                        "%lld records gained the spectrum ranking\n", (long long)rows);
        g->version = 2;
        return 0;
    }
    store_rollback(w);
    return -1;
}

/* Format 2 -> 3 changed the defaults holes (open -> capped) and spectrum_mass (lumped ->
 * mixed), 3 -> 4 fairing (none -> implicit), and 4 -> 5 no parameter but the gluing of
 * pieces (loose ones are dropped, core/glue.c). A database always takes its build's
 * defaults when it is created (no path makes one with others), so an older database's
 * values of the three are its format's defaults (or what the format-1 upgrade wrote), never
 * a choice: it moves to the new ones, and since format 5's glue every record of an older
 * format is described again (registry_upgrade), even where the parameters stay. */
static int from_older_format(registry *g, int readonly, swkdd_error *e)
{
    swkdd_params defaults;
    swkdd_params_init(&defaults);
    g->target = g->params;
    g->target.holes = defaults.holes;
    g->target.spectrum_mass = defaults.spectrum_mass;
    g->target.fairing = defaults.fairing;
    if (readonly)
        return app_error_set(e, SWKDD_ERR_MISMATCH,
                             "the database holds descriptor format %d and this build reads "
                             "format %d: open it once for writing (swkdd serve, or swkdd "
                             "enroll --db), which moves it over", g->version,
                             SWKDD_FORMAT_VERSION);
    g->pending = 1;
    return 0;
}

/* A format-3 database may still wait for a re-description that could not be done when
 * it was upgraded (records without an original; registry_upgrade says which). Read-only
 * openers use it as it is: it is consistent on its own parameters. */
static int pending_redescription(registry *g, store_conn *w, int readonly, swkdd_error *e)
{
    char *text = NULL;
    int rc = readonly ? 0 : store_meta_get(w, REGISTRY_REDESCRIBE_KEY, &text, e);
    if (rc == 1) {
        json_t *j = json_loads(text, 0, NULL);
        int version = 0;
        rc = j ? params_from_json_obj(j, &g->target, &version, e)
               : app_error_set(e, APP_ERR_STORAGE, "the stored re-description target is not "
                                                   "JSON");
        json_decref(j);
        g->pending = rc == 0;
    }
    free(text);
    return rc < 0 ? -1 : 0;
}

static int establish_params(registry *g, const swkdd_params *want, int readonly, swkdd_error *e)
{
    store_conn *w = store_writer_lock(g->st);
    char *text = NULL;
    int rc = store_meta_get(w, "params", &text, e);
    if (rc == 1) {
        json_t *j = json_loads(text, 0, NULL);
        rc = j ? params_from_json_obj(j, &g->params, &g->version, e)
               : app_error_set(e, APP_ERR_STORAGE, "stored parameters are not JSON");
        json_decref(j);
        if (rc == 0 && g->version == 1)
            rc = upgrade_from_format_1(g, w, e);
        if (rc == 0 && g->version >= 2 && g->version < SWKDD_FORMAT_VERSION)
            rc = from_older_format(g, readonly, e);
        else if (rc == 0 && g->version == SWKDD_FORMAT_VERSION)
            rc = pending_redescription(g, w, readonly, e);
        if (rc == 0 && g->version != SWKDD_FORMAT_VERSION && !g->pending)
            rc = app_error_set(e, SWKDD_ERR_MISMATCH,
                               "the database holds descriptor format version %d, this build "
                               "computes version %d", g->version, SWKDD_FORMAT_VERSION);
    } else if (rc == 0) {
        if (want)
            g->params = *want;
        else
            swkdd_params_init(&g->params);
        g->version = SWKDD_FORMAT_VERSION;
        free(text);
        text = params_text(&g->params, g->version);
        rc = swkdd_params_check(&g->params, e);
        if (rc == 0)
            rc = text ? store_meta_set(w, "params", text, e)
                      : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    }
    free(text);
    store_writer_unlock(g->st);
    return rc < 0 ? -1 : 0;
}

/* The compact index's exact rows: the records' stored vectors, on a reader of the
 * pool for each index call. */
static void *source_open(void *ctx, swkdd_error *e) { return store_reader(ctx, e); }
static void source_close(void *ctx, void *reader) { store_release(ctx, reader); }
static int source_fetch(void *reader, int64_t pk, swkdd_variant v, int bins, double *raw,
                        swkdd_error *e)
{
    return store_skull_vector(reader, pk, v, bins, raw, e);
}

registry *registry_open(const char *path, int flags, const swkdd_params *params,
                        swkdd_error *e)
{
    registry *g = calloc(1, sizeof *g);
    if (!g) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    if (!(g->st = store_open(path, flags, e)) ||
        establish_params(g, params, (flags & STORE_READONLY) != 0, e) < 0 ||
        !(g->ix = skull_index_new_compact(
              g->params.bins, &(index_source){source_open, source_fetch, source_close, g->st},
              e))) {
        registry_close(g);
        return NULL;
    }
    return g;
}

void registry_close(registry *g)
{
    if (!g)
        return;
    skull_index_free(g->ix);
    store_close(g->st);
    free(g);
}

store *registry_store(registry *g) { return g->st; }
skull_index *registry_index(registry *g) { return g->ix; }
const swkdd_params *registry_params(const registry *g) { return &g->params; }

unsigned long registry_changes(registry *g) { return atomic_load(&g->changes); }

/* One loader thread: a pk range into batches of the index. */
typedef struct {
    registry *g;
    int64_t lo, hi, rows;
    index_batch *batch;
    swkdd_error e;
} loader;

static int load_row(void *ctx, int64_t pk, const char *id, const skull_meta *meta,
                    size_t vertices, const void *v[SWKDD_VARIANT_COUNT], int bins,
                    swkdd_error *e)
{
    loader *l = ctx;
    if (bins != l->g->params.bins)
        return app_error_set(e, APP_ERR_STORAGE, "record %s has %d bins, the database %d", id,
                             bins, l->g->params.bins);
    return index_batch_add_le(l->batch, pk, id, meta, vertices, v, e);
}

static void *load_range(void *arg)
{
    loader *l = arg;
    store_conn *r = store_reader(l->g->st, &l->e);
    l->rows = -1;
    if (r && (l->batch = index_batch_new(l->g->ix, 4096, &l->e))) {
        l->rows = store_skull_scan_range(r, l->lo, l->hi, load_row, l, &l->e);
        if (l->rows >= 0 && index_batch_commit(l->batch, &l->e) < 0)
            l->rows = -1;
    }
    index_batch_free(l->batch);
    store_release(l->g->st, r);
    return NULL;
}

int64_t registry_load(registry *g, swkdd_error *e)
{
    enum { MAX_LOADERS = 8 };
    if (g->pending)
        return app_error_set(e, APP_ERR_STORAGE, "the database waits for its records to be "
                                                 "described again (registry_upgrade)");
    store_conn *r = store_reader(g->st, e);
    if (!r)
        return -1;
    int64_t top = 0;
    int rc = store_skull_max_pk(r, &top, e) == 0 && skull_index_reserve(g->ix, (size_t)top, e) == 0;
    store_release(g->st, r);
    if (!rc)
        return -1;
    /* one loader per core for large databases; ranges of pk, which is dense */
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    int n = top < 20000 ? 1 : (int)(ncpu < 1 ? 1 : ncpu > MAX_LOADERS ? MAX_LOADERS : ncpu);
    loader l[MAX_LOADERS];
    pthread_t t[MAX_LOADERS];
    int started[MAX_LOADERS] = {0};
    for (int i = 0; i < n; i++) {
        memset(&l[i], 0, sizeof l[i]);
        l[i].g = g;
        l[i].lo = i == 0 ? INT64_MIN : top * i / n + 1;
        l[i].hi = i == n - 1 ? INT64_MAX : top * (i + 1) / n + 1;
        started[i] = n > 1 && pthread_create(&t[i], NULL, load_range, &l[i]) == 0;
        if (!started[i])
            load_range(&l[i]);
    }
    int64_t total = 0;
    for (int i = 0; i < n; i++) {
        if (started[i])
            pthread_join(t[i], NULL);
        if (l[i].rows < 0 && total >= 0) {
            if (e)
                *e = l[i].e;
            total = -1;
        } else if (total >= 0) {
            total += l[i].rows;
        }
    }
    return total;
}

int registry_read(registry *g, int (*fn)(store_conn *c, void *ctx, swkdd_error *e), void *ctx,
                  swkdd_error *e)
{
    store_conn *r = store_reader(g->st, e);
    if (!r)
        return -1;
    int rc = fn(r, ctx, e);
    store_release(g->st, r);
    return rc;
}

int registry_check_descriptor(const registry *g, const swkdd_descriptor *d, swkdd_error *e)
{
    if (swkdd_descriptor_version(d) != g->version)
        return app_error_set(e, SWKDD_ERR_MISMATCH,
                             "descriptor format version %d, the database holds version %d",
                             swkdd_descriptor_version(d), g->version);
    if (swkdd_descriptor_bins(d) != g->params.bins)
        return app_error_set(e, SWKDD_ERR_MISMATCH, "descriptor has %d bins, the database %d",
                             swkdd_descriptor_bins(d), g->params.bins);
    swkdd_error why = {0}; /* the core's rule for comparable descriptors */
    if (swkdd_params_comparable(swkdd_descriptor_params(d), &g->params, &why) < 0)
        return app_error_set(e, SWKDD_ERR_MISMATCH, "descriptor against this database: %s",
                             why.text);
    return 0;
}

int registry_enrol(registry *g, const skull_new *r, registry_hook hook, void *hook_ctx,
                   char existing[SKULL_ID_SIZE], swkdd_error *e)
{
    const swkdd_descriptor *d = r->descriptor;
    index_prepared ip;
    if (registry_check_descriptor(g, d, e) < 0 ||
        skull_index_prepare(g->ix, r->id, &r->meta, swkdd_descriptor_bins(d), &ip, e) < 0)
        return -1;
    store_conn *w = store_writer_lock(g->st);
    int64_t pk = 0;
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = store_skull_insert(w, r, &pk, existing, e);
    if (rc == 0 && hook)
        rc = hook(w, hook_ctx, r->id, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0) {
        store_rollback(w);
        skull_index_drop(g->ix, &ip);
    } else {
        skull_index_publish_descriptor(g->ix, &ip, pk, r->id, d);
        atomic_fetch_add(&g->changes, 1);
    }
    store_writer_unlock(g->st);
    return rc;
}

int registry_patch(registry *g, const char *id, const skull_meta *patch, skull_record *out,
                   registry_hook hook, void *hook_ctx, swkdd_error *e)
{
    skull_record rec;
    memset(&rec, 0, sizeof rec);
    index_prepared ip;
    meta_init(&ip.meta);
    ip.holds_row = 0;
    store_conn *w = store_writer_lock(g->st);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = store_skull_patch(w, id, patch, &rec, e);
    if (rc == 1 && skull_index_prepare_meta(&rec.meta, &ip, e) < 0)
        rc = -1;
    if (rc == 1 && hook && hook(w, hook_ctx, id, e) < 0)
        rc = -1;
    if (rc == 1 && store_commit(w, e) < 0)
        rc = -1;
    if (rc != 1) {
        store_rollback(w);
        skull_index_drop(g->ix, &ip);
    } else {
        skull_index_publish_meta(g->ix, &ip, id);
        atomic_fetch_add(&g->changes, 1);
    }
    store_writer_unlock(g->st);
    if (rc == 1 && out)
        *out = rec;
    else
        record_free(&rec);
    return rc;
}

int registry_delete(registry *g, const char *id, registry_hook hook, void *hook_ctx,
                    swkdd_error *e)
{
    store_conn *w = store_writer_lock(g->st);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = store_skull_delete(w, id, e);
    if (rc == 1 && hook && hook(w, hook_ctx, id, e) < 0)
        rc = -1;
    if (rc == 1 && store_commit(w, e) < 0)
        rc = -1;
    if (rc != 1) {
        store_rollback(w);
    } else {
        skull_index_remove(g->ix, id);
        atomic_fetch_add(&g->changes, 1);
    }
    store_writer_unlock(g->st);
    return rc;
}

typedef struct {
    const char *sha;
    char *id;
    int by_descriptor;
} find_ctx;

static int find(store_conn *c, void *ctx, swkdd_error *e)
{
    find_ctx *f = ctx;
    return f->by_descriptor ? store_skull_by_descriptor_sha(c, f->sha, f->id, e)
                            : store_skull_by_mesh_sha(c, f->sha, f->id, e);
}

int registry_find_mesh(registry *g, const char *sha, char id[SKULL_ID_SIZE], swkdd_error *e)
{
    find_ctx f = {sha, id, 0};
    return registry_read(g, find, &f, e);
}

int registry_find_descriptor(registry *g, const swkdd_descriptor *d, char id[SKULL_ID_SIZE],
                             swkdd_error *e)
{
    char sha[65];
    descriptor_sha256(d, sha);
    find_ctx f = {sha, id, 1};
    return registry_read(g, find, &f, e);
}
