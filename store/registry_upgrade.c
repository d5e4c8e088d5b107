/*
 * registry_upgrade.c — describing every record of a database again when a new descriptor
 * format changed the defaults (see registry.h, "moving a database").
 *
 * Format 3 made holes = capped and spectrum_mass = mixed the defaults, format 4 fairing =
 * implicit, format 5 dropped loose pieces from the glue, format 6 reshaped the caps,
 * format 7 read the spectrum one mode per entry. A
 * record's vectors depend on all of them, and the eigenvalues a record stores are not
 * enough to recompute them (the capped, faired or unglued mesh has other eigenpairs), so
 * each record is described again
 * from the original the database keeps, with the database's parameters and the new
 * values.
 *
 * Why all or nothing: a database is one reading, every record comparable with every other
 * (registry.h). A half-moved one would rank some skulls by one reading and the rest by
 * another. So the new descriptors wait in a staging table (schema 007) until every record
 * has one, and move in one transaction with the new parameters and the audit row. A record
 * that cannot be described again keeps the whole database where it is and is named.
 *
 * Why staged rows are committed one by one: describing a collection takes about a second
 * per skull on this machine; a daemon stopped after an hour should not start again from
 * nothing. Rows made for another target are dropped (store_redescribe_todo).
 */
#include "registry_internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"

enum { NAMED_BLOCKERS = 8 };

int registry_upgrade_pending(const registry *g) { return g->pending; }

/* The formats and the parameters that formats changed, of a (format version) and b (this
 * build's), as "format N: name=value ..." in from and to. */
static void describe_change(const swkdd_params *a, int version, const swkdd_params *b,
                            registry_upgrade_result *out)
{
    snprintf(out->from, sizeof out->from, "format %d: holes=%s spectrum_mass=%s fairing=%s",
             version, swkdd_holes_name(a->holes), swkdd_spectrum_mass_name(a->spectrum_mass),
             swkdd_fairing_name(a->fairing));
    snprintf(out->to, sizeof out->to, "format %d: holes=%s spectrum_mass=%s fairing=%s",
             SWKDD_FORMAT_VERSION, swkdd_holes_name(b->holes),
             swkdd_spectrum_mass_name(b->spectrum_mass), swkdd_fairing_name(b->fairing));
}

/* The work shared by the describing threads. */
typedef struct {
    registry *g;
    const registry_upgrade_opts *o;
    redescribe_todo *todo;
    int64_t n, next, done, already, records;
    pthread_mutex_t mu;
    int stop;
    /* the first record that could not be described (a mesh error: it blocks), or the first
     * storage failure (fatal) */
    int64_t failed;
    int fatal;
    swkdd_error e;
} batch;

/* Describes one record from its original and stages it; 1 staged, 0 its mesh did not
 * describe (e filled, the record blocks the upgrade), -1 a storage or memory failure. */
static int redescribe_one(const batch *b, const redescribe_todo *t, swkdd_error *e)
{
    registry *g = b->g;
    const registry_upgrade_opts *o = b->o;
    store_conn *r = store_reader(g->st, e);
    void *bytes = NULL;
    size_t size = 0;
    int got = r ? store_skull_mesh(r, t->id, &bytes, &size, e) : -1;
    if (r)
        store_release(g->st, r);
    if (got <= 0) {
        free(bytes);
        return got < 0 ? -1
                       : app_error_set(e, APP_ERR_STORAGE, "record %s has no original", t->id);
    }
    swkdd_format hint = swkdd_format_from_name(t->mesh_format ? t->mesh_format : "");
    swkdd_descriptor *d = swkdd_describe_bytes(bytes, size, hint, o->limits, &g->target, e);
    free(bytes);
    if (!d)
        return e->code == SWKDD_ERR_NOMEM ? -1 : 0;
    json_t *stats = mesh_stats_to_json(swkdd_descriptor_stats(d));
    json_t *timings = timings_json(swkdd_descriptor_timings(d));
    store_conn *w = store_writer_lock(g->st);
    int rc = stats && timings ? store_redescribe_stage(w, t->pk, d, stats, timings, e)
                              : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    store_writer_unlock(g->st);
    json_decref(stats);
    json_decref(timings);
    swkdd_descriptor_free(d);
    return rc < 0 ? -1 : 1;
}

static void *describe_worker(void *arg)
{
    batch *b = arg;
    for (;;) {
        pthread_mutex_lock(&b->mu);
        int64_t i = b->stop ? b->n : b->next++;
        pthread_mutex_unlock(&b->mu);
        if (i >= b->n)
            return NULL;
        swkdd_error e = {0};
        int rc = redescribe_one(b, &b->todo[i], &e);
        pthread_mutex_lock(&b->mu);
        if (rc <= 0 && !b->stop) {
            b->stop = 1;
            b->fatal = rc < 0;
            b->failed = i;
            b->e = e;
        }
        int64_t done = rc > 0 ? ++b->done : b->done;
        pthread_mutex_unlock(&b->mu);
        if (rc > 0 && b->o->progress)
            b->o->progress(b->o->progress_ctx, b->already + done, b->records);
    }
}

/* Describes and stages every listed record; 0 all staged, 1 one blocks (b->e), -1 fatal. */
static int describe_all(batch *b)
{
    enum { MAX_THREADS = 16 };
    pthread_t th[MAX_THREADS];
    int want = b->o->threads < 1 ? 1 : b->o->threads > MAX_THREADS ? MAX_THREADS : b->o->threads;
    int started = 0;
    pthread_mutex_init(&b->mu, NULL);
    for (; started < want && started < b->n; started++)
        if (pthread_create(&th[started], NULL, describe_worker, b) != 0)
            break;
    if (started == 0 && b->n > 0)
        describe_worker(b); /* no thread could start: describe on this one */
    for (int i = 0; i < started; i++)
        pthread_join(th[i], NULL);
    pthread_mutex_destroy(&b->mu);
    return !b->stop ? 0 : b->fatal ? -1 : 1;
}

/* Nothing moves: the database stays on its parameters (saying format 3 if it said 2) and
 * keeps wanting the target, so the next registry_upgrade tries again. */
static int stay(registry *g, swkdd_error *e)
{
    g->pending = 0;
    if (g->version == SWKDD_FORMAT_VERSION)
        return 0;
    store_conn *w = store_writer_lock(g->st);
    int rc = registry_set_format(g, w, &g->params, &g->target, e);
    store_writer_unlock(g->st);
    return rc;
}

/* The records enrolled from a descriptor alone, named in the message; their count. Each
 * blocks the move. Formats 5 and 6 let records of one piece without open borders keep
 * theirs; format 7 changed every spectrum, and the default (mixed) one needs the mesh's
 * eigenvectors, which no record holds. A lumped spectrum could be recomputed from the
 * stored eigenvalues, but only a database that chose the lumped mass has one, and it
 * blocks too rather than have a path of its own (a descriptor file of it still reads,
 * descriptor_json.c). */
static int64_t name_descriptor_only(const redescribe_todo *t, int64_t n,
                                    registry_upgrade_result *out)
{
    int64_t blocked = 0;
    char names[NAMED_BLOCKERS * (SKULL_ID_SIZE + 2) + 8] = "";
    for (int64_t i = 0; i < n; i++) {
        if (t[i].has_original)
            continue;
        if (blocked < NAMED_BLOCKERS) {
            strcat(names, blocked ? ", " : "");
            strcat(names, t[i].id);
        } else if (blocked == NAMED_BLOCKERS) {
            strcat(names, ", ...");
        }
        blocked++;
    }
    if (blocked)
        snprintf(out->message, sizeof out->message,
                 "the database stays on %s: %lld of its %lld records were enrolled from a "
                 "descriptor alone and have no original to describe again (%s). Enrol them "
                 "again from their meshes, or delete them, and restart to move the database "
                 "to %s.",
                 out->from, (long long)blocked, (long long)out->records, names, out->to);
    return blocked;
}

/* The move: staged rows into the records, the new parameters, the audit row; one
 * transaction. */
static int finish(registry *g, const registry_upgrade_opts *o, registry_upgrade_result *out,
                  swkdd_error *e)
{
    json_t *from = params_to_json(&g->params, g->version);
    json_t *to = params_to_json(&g->target, SWKDD_FORMAT_VERSION);
    json_t *detail = json_pack("{s:i, s:i, s:O, s:O, s:I}", "from_format", g->version,
                               "to_format", SWKDD_FORMAT_VERSION, "from_params", from,
                               "to_params", to, "records", (json_int_t)out->records);
    audit_entry a = {.key_name = o->who ? o->who : "swkdd", .client = "local",
                     .action = "redescribe", .status = 200, .detail = detail};
    store_conn *w = store_writer_lock(g->st);
    int64_t moved = -1;
    int rc = detail ? store_begin(w, e) : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    if (rc == 0 && (moved = store_redescribe_move(w, e)) < 0)
        rc = -1;
    if (rc == 0)
        rc = audit_write(w, &a, NULL, e);
    if (rc == 0)
        rc = registry_write_format(w, &g->target, NULL, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(g->st);
    json_decref(from);
    json_decref(to);
    json_decref(detail);
    if (rc < 0)
        return -1;
    out->redescribed = moved;
    atomic_fetch_add(&g->changes, 1);
    g->params = g->target;
    g->version = SWKDD_FORMAT_VERSION;
    g->pending = 0;
    snprintf(out->message, sizeof out->message,
             "described %lld records again from their originals: descriptor %s (was %s)",
             (long long)moved, out->to, out->from);
    return 0;
}

int registry_upgrade(registry *g, const registry_upgrade_opts *o, registry_upgrade_result *out,
                     swkdd_error *e)
{
    memset(out, 0, sizeof *out);
    if (!g->pending)
        return 0;
    describe_change(&g->params, g->version, &g->target, out);
    char *target = params_text(&g->target, SWKDD_FORMAT_VERSION);
    if (!target)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    batch b = {.g = g, .o = o};
    store_conn *w = store_writer_lock(g->st);
    int rc = store_redescribe_todo(w, target, &b.todo, &b.n, &out->records, e);
    store_writer_unlock(g->st);
    if (rc < 0) {
        free(target);
        return -1;
    }
    b.records = out->records;
    b.already = out->records - b.n;
    if ((out->blocked = name_descriptor_only(b.todo, b.n, out)) > 0) {
        rc = stay(g, e);
    } else if ((rc = describe_all(&b)) == 1) {
        out->blocked = 1;
        snprintf(out->message, sizeof out->message,
                 "the database stays on %s: record %s's original cannot be described with %s "
                 "(%s). Delete the record, or enrol it again from a mesh that reads, and "
                 "restart to move the database over.",
                 out->from, b.todo[b.failed].id, out->to, b.e.text);
        rc = stay(g, e);
    } else if (rc < 0) {
        *e = b.e;
    } else {
        rc = finish(g, o, out, e);
    }
    redescribe_todo_free(b.todo, b.n);
    free(target);
    return rc < 0 ? -1 : 0;
}
