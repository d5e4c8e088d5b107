/*
 * estimator.c — the trainer thread and the current models (estimator.h).
 *
 * Per attribute the thread keeps the signature of the labelled records it last counted;
 * when the signature changes it reads them (vectors included), counts the classes and,
 * if a model can exist and the stored model was trained on another set, trains. A forced
 * check (POST /v1/models/ATTR/train) trains even on the same set: a new version, the same
 * numbers (training is seeded). The stored row, its audit row ('model_train') and the
 * version are written in one transaction; only then is the new model swapped in.
 */
#include "estimator.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "apperr.h"
#include "audit.h"
#include "ids_time.h"
#include "index.h"
#include "json_build.h"
#include "log.h"
#include "server.h"

static const char *const ATTRIBUTES[ESTIMATOR_ATTRIBUTES] = {"sex", "population"};

struct estimator {
    server *srv;
    int min_per_class;
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop, started;
    unsigned wake, force;
    estimator_model *current[ESTIMATOR_ATTRIBUTES];
    estimator_state state[ESTIMATOR_ATTRIBUTES];
    char seen[ESTIMATOR_ATTRIBUTES][65]; /* signature last counted ("" = never) */
    /* registry_changes at the last full check: reading every labelled record's signature
     * costs a scan of the records table, so it is done only when a write committed since */
    unsigned long changes_checked;
    int checked;
};

static int attribute_index(const char *a)
{
    for (int i = 0; a && i < ESTIMATOR_ATTRIBUTES; i++)
        if (!strcmp(a, ATTRIBUTES[i]))
            return i;
    return -1;
}

static void model_unref(estimator_model *m)
{
    if (!m || --m->refs > 0)
        return;
    model_row_free(&m->row);
    model_classifier_free(m->classifier);
    json_decref(m->evaluation);
    json_decref(m->counts);
    json_decref(m->records);
    free(m);
}

estimator_model *estimator_current(estimator *est, const char *attribute)
{
    int i = attribute_index(attribute);
    if (!est || i < 0)
        return NULL;
    pthread_mutex_lock(&est->mu);
    estimator_model *m = est->current[i];
    if (m)
        m->refs++;
    pthread_mutex_unlock(&est->mu);
    return m;
}

void estimator_release(estimator *est, estimator_model *m)
{
    if (!m)
        return;
    pthread_mutex_lock(&est->mu);
    model_unref(m);
    pthread_mutex_unlock(&est->mu);
}

void estimator_state_get(estimator *est, const char *attribute, estimator_state *out)
{
    int i = attribute_index(attribute);
    memset(out, 0, sizeof *out);
    if (!est || i < 0)
        return;
    pthread_mutex_lock(&est->mu);
    *out = est->state[i];
    pthread_mutex_unlock(&est->mu);
}

int estimator_min_per_class(const estimator *est)
{
    return est->min_per_class;
}

void estimator_wake(estimator *est, const char *attribute)
{
    if (!est)
        return;
    int i = attribute_index(attribute);
    pthread_mutex_lock(&est->mu);
    est->wake |= i < 0 ? (1u << ESTIMATOR_ATTRIBUTES) - 1 : 1u << i;
    if (i >= 0)
        est->force |= 1u << i;
    pthread_cond_signal(&est->cv);
    pthread_mutex_unlock(&est->mu);
}

/* A stored row as a model the routes can use; takes the row. NULL when it is unusable. */
static estimator_model *model_from_row(model_row *row, swkdd_error *e)
{
    estimator_model *m = calloc(1, sizeof *m);
    char err[256] = "";
    if (!m) {
        model_row_free(row);
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (model)");
        return NULL;
    }
    m->refs = 1;
    m->row = *row;
    memset(row, 0, sizeof *row);
    m->classifier = model_classifier_from_json(m->row.classifier, err, sizeof err);
    m->evaluation = json_loads(m->row.evaluation, 0, NULL);
    m->counts = json_loads(m->row.counts, 0, NULL);
    m->records = json_loads(m->row.records, 0, NULL);
    if (!m->classifier || !m->evaluation || !m->counts || !json_is_array(m->records) ||
        (int)json_array_size(m->records) != m->classifier->nref) {
        app_error_set(e, APP_ERR_STORAGE, "model %s version %lld cannot be read: %s",
                      m->row.attribute, (long long)m->row.version, err[0] ? err : "bad columns");
        model_unref(m);
        return NULL;
    }
    return m;
}

static void swap_in(estimator *est, int i, estimator_model *m)
{
    pthread_mutex_lock(&est->mu);
    estimator_model *old = est->current[i];
    est->current[i] = m;
    model_unref(old);
    pthread_mutex_unlock(&est->mu);
}

/* The classes of the labelled set: names sorted, labels 0/1; the state's counts. */
static void count_classes(estimator *est, int i, const labelled_set *ls, int *label)
{
    estimator_state st = {0};
    st.checked = 1;
    char names[8][64];
    int counts[8] = {0}, n = 0;
    if (!strcmp(ATTRIBUTES[i], "sex")) { /* its two classes are known even when absent */
        snprintf(names[0], sizeof names[0], "female");
        snprintf(names[1], sizeof names[1], "male");
        n = 2;
    }
    for (int r = 0; r < ls->n; r++) {
        int k = 0;
        while (k < n && strcmp(names[k], ls->value[r]))
            k++;
        if (k == n && n < 8)
            snprintf(names[n++], sizeof names[0], "%s", ls->value[r]);
        if (k < 8)
            counts[k]++;
    }
    for (int a = 0; a < n; a++) /* sort by name: female before male */
        for (int b = a + 1; b < n; b++)
            if (strcmp(names[b], names[a]) < 0) {
                char t[64];
                int c = counts[a];
                memcpy(t, names[a], 64), memcpy(names[a], names[b], 64), memcpy(names[b], t, 64);
                counts[a] = counts[b], counts[b] = c;
            }
    st.nclasses = n;
    for (int c = 0; c < 2 && c < n; c++) {
        memcpy(st.names[c], names[c], sizeof st.names[c]);
        st.names[c][sizeof st.names[c] - 1] = 0;
        st.counts[c] = counts[c];
    }
    for (int r = 0; r < ls->n && label; r++)
        label[r] = n >= 2 && !strcmp(ls->value[r], names[1]);
    if (n != 2)
        snprintf(st.message, sizeof st.message,
                 "%s has %d labelled class%s among the enrolled records; the estimator takes "
                 "exactly two", ATTRIBUTES[i], n, n == 1 ? "" : "es");
    else if (counts[0] < est->min_per_class || counts[1] < est->min_per_class)
        snprintf(st.message, sizeof st.message,
                 "too few labelled records for %s: %d %s and %d %s, at least %d of each are "
                 "needed", ATTRIBUTES[i], counts[0], names[0], counts[1], names[1],
                 est->min_per_class);
    pthread_mutex_lock(&est->mu);
    st.training = est->state[i].training;
    memcpy(st.train_error, est->state[i].train_error, sizeof st.train_error);
    est->state[i] = st;
    pthread_mutex_unlock(&est->mu);
}

/* Every reading's vectors of the labelled set, from its raw vectors as the index makes
 * them comparable (bit for bit as swkdd_descriptor_comparable). */
static int build_vectors(const labelled_set *ls, double *x[MODEL_READING_COUNT])
{
    int bins = ls->bins;
    double *comp = malloc((size_t)SWKDD_VARIANT_COUNT * bins * sizeof *comp);
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        x[r] = malloc((size_t)ls->n * model_reading_dim((model_reading)r, bins) * sizeof(double));
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        if (!x[r])
            comp = (free(comp), NULL);
    if (!comp)
        return -1;
    for (int i = 0; i < ls->n; i++) {
        const double *cv[SWKDD_VARIANT_COUNT];
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++) {
            index_comparable((swkdd_variant)v, ls->vec[v] + (size_t)i * bins, bins,
                             comp + (size_t)v * bins);
            cv[v] = comp + (size_t)v * bins;
        }
        for (int r = 0; r < MODEL_READING_COUNT; r++) {
            int dim = model_reading_dim((model_reading)r, bins);
            model_reading_from_comparable(cv, (model_reading)r, bins, x[r] + (size_t)i * dim);
        }
    }
    free(comp);
    return 0;
}

/* The row of a training: every column as text. 0 or -1 (out of memory). */
static int row_of(const model_training *t, const labelled_set *ls, const char *attribute,
                  const char *signature, model_row *row)
{
    const model_classifier *m = t->final;
    memset(row, 0, sizeof *row);
    snprintf(row->attribute, sizeof row->attribute, "%s", attribute);
    row->reading = strdup(model_reading_name(m->reading));
    row->c = m->C, row->gamma = m->gamma;
    row->auc = t->selected.auc, row->auc_lo = t->selected.auc_lo, row->auc_hi = t->selected.auc_hi;
    row->classifier = model_classifier_to_json(m);
    row->evaluation = model_training_summary_json(t);
    json_t *counts = json_pack("{s:i, s:i}", m->class_name[0], m->count[0], m->class_name[1],
                               m->count[1]);
    json_t *records = json_array();
    int bad = !records;
    for (int i = 0; i < ls->n && records; i++)
        jb_append(records, json_pack("[ss]", ls->id[i], ls->updated_at[i]), &bad);
    records = jb_done(records, bad);
    row->counts = jb_dumps(counts, JSON_COMPACT);
    row->records = jb_dumps(records, JSON_COMPACT);
    json_decref(counts);
    json_decref(records);
    row->signature = strdup(signature);
    now_iso8601(row->trained_at);
    row->seed = (int64_t)t->options.seed;
    return row->reading && row->classifier && row->evaluation && row->counts && row->records &&
                   row->signature ? 0 : -1;
}

/* Inserts the row and its audit row in one transaction. */
static int store_row(estimator *est, model_row *row, const char *trigger, swkdd_error *e)
{
    store *st = registry_store(est->srv->reg);
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = models_insert(w, row, e);
    json_t *detail = rc == 0 ? json_pack("{s:s, s:I, s:s, s:o, s:f, s:[ff], s:s}", "attribute",
                                         row->attribute, "version", (json_int_t)row->version,
                                         "reading", row->reading, "counts",
                                         json_loads(row->counts, 0, NULL), "auc", row->auc,
                                         "auc_interval", row->auc_lo, row->auc_hi, "trigger", trigger)
                             : NULL;
    char target[64];
    snprintf(target, sizeof target, "model:%s:%lld", row->attribute, (long long)row->version);
    audit_entry a = {.key_name = "estimator", .client = "local", .action = "model_train",
                     .status = 200, .targets = {target}, .ntargets = 1, .detail = detail};
    if (rc == 0 && !detail)
        rc = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (audit detail)");
    if (rc == 0)
        rc = audit_write(w, &a, NULL, e);
    if (rc == 0)
        rc = store_commit(w, e);
    else
        store_rollback(w);
    store_writer_unlock(st);
    json_decref(detail);
    return rc;
}

static void set_training(estimator *est, int i, int on, const char *error)
{
    pthread_mutex_lock(&est->mu);
    est->state[i].training = on;
    if (!on)
        snprintf(est->state[i].train_error, sizeof est->state[i].train_error, "%s",
                 error ? error : "");
    pthread_mutex_unlock(&est->mu);
}

/* Trains on the labelled set and stores the model; the state says why when it cannot. */
static void train(estimator *est, int i, const labelled_set *ls, const int *label,
                  const char *signature, const char *trigger)
{
    estimator_state st;
    estimator_state_get(est, ATTRIBUTES[i], &st);
    double *x[MODEL_READING_COUNT] = {0};
    model_dataset d = {ls->n, ls->bins, label, {0}, {st.names[0], st.names[1]}};
    model_options o;
    model_options_init(&o);
    o.min_per_class = est->min_per_class;
    model_training t = {0};
    char err[256] = "";
    swkdd_error e = {0};
    set_training(est, i, 1, NULL);
    double t0 = wall_ms();
    int rc = build_vectors(ls, x);
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        d.x[r] = x[r];
    if (rc == 0 && model_train(&d, &o, &t, err, sizeof err) != MODEL_OK)
        rc = -1;
    model_row row = {0};
    if (rc == 0 && row_of(&t, ls, ATTRIBUTES[i], signature, &row) < 0)
        rc = (snprintf(err, sizeof err, "out of memory (model row)"), -1);
    if (rc == 0 && store_row(est, &row, trigger, &e) < 0)
        rc = (snprintf(err, sizeof err, "%s", e.text), -1);
    estimator_model *m = rc == 0 ? model_from_row(&row, &e) : NULL;
    if (rc == 0 && !m)
        snprintf(err, sizeof err, "%s", e.text);
    if (m) {
        log_event(est->srv->log, LOG_INFO, "model trained",
                  json_pack("{s:s, s:I, s:s, s:f, s:f}", "attribute", ATTRIBUTES[i], "version",
                            (json_int_t)m->row.version, "reading", m->row.reading, "auc",
                            m->row.auc, "ms", wall_ms() - t0));
        swap_in(est, i, m);
    } else {
        log_event(est->srv->log, LOG_WARN, "model not trained",
                  json_pack("{s:s, s:s}", "attribute", ATTRIBUTES[i], "message", err));
    }
    set_training(est, i, 0, m ? NULL : err);
    model_row_free(&row);
    model_training_free(&t);
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        free(x[r]);
}

/* Loads the stored latest model when it is not the current one. */
static void load_latest(estimator *est, int i, store_conn *c, model_row *latest, int found)
{
    estimator_model *cur = estimator_current(est, ATTRIBUTES[i]);
    int stale = found && (!cur || cur->row.version != latest->version);
    estimator_release(est, cur);
    if (!stale)
        return;
    swkdd_error e = {0};
    model_row copy = {0};
    if (models_latest(c, ATTRIBUTES[i], &copy, &e) == 1) {
        estimator_model *m = model_from_row(&copy, &e);
        if (m)
            swap_in(est, i, m);
        else
            log_event(est->srv->log, LOG_ERROR, "stored model unusable",
                      json_pack("{s:s, s:s}", "attribute", ATTRIBUTES[i], "message", e.text));
    }
}

static void check_attribute(estimator *est, int i, int force)
{
    store *st = registry_store(est->srv->reg);
    swkdd_error e = {0};
    store_conn *c = store_reader(st, &e);
    if (!c)
        return;
    char sig[65] = "";
    model_row latest = {0};
    int found = models_labelled_signature(c, ATTRIBUTES[i], sig, &e) == 0
                    ? models_latest(c, ATTRIBUTES[i], &latest, &e) : -1;
    if (found >= 0)
        load_latest(est, i, c, &latest, found);
    int changed = found >= 0 && strcmp(sig, est->seen[i]) != 0;
    int untrained = found == 0 || (found == 1 && strcmp(latest.signature, sig) != 0);
    labelled_set ls = {0};
    int *label = NULL;
    if ((changed || force) && models_labelled(c, ATTRIBUTES[i], &ls, &e) == 0) {
        label = calloc((size_t)(ls.n ? ls.n : 1), sizeof *label);
        if (label) {
            count_classes(est, i, &ls, label);
            snprintf(est->seen[i], sizeof est->seen[i], "%s", sig);
        }
    }
    store_release(st, c);
    estimator_state now;
    estimator_state_get(est, ATTRIBUTES[i], &now);
    if (label && !now.message[0] && (untrained || force))
        train(est, i, &ls, label, sig, force ? "request" : "change");
    free(label);
    labelled_set_free(&ls);
    model_row_free(&latest);
}

static void *trainer_main(void *arg)
{
    estimator *est = arg;
    pthread_mutex_lock(&est->mu);
    while (!est->stop) {
        unsigned force = est->force;
        est->wake = 0;
        est->force = 0;
        pthread_mutex_unlock(&est->mu);
        unsigned long changes = registry_changes(est->srv->reg);
        int all = !est->checked || changes != est->changes_checked;
        for (int i = 0; i < ESTIMATOR_ATTRIBUTES; i++)
            if (all || ((force >> i) & 1))
                check_attribute(est, i, (force >> i) & 1);
        if (all) {
            est->checked = 1;
            est->changes_checked = changes;
        }
        pthread_mutex_lock(&est->mu);
        if (est->stop || est->wake)
            continue;
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_sec += ESTIMATOR_POLL_MS / 1000;
        until.tv_nsec += (ESTIMATOR_POLL_MS % 1000) * 1000000L;
        if (until.tv_nsec >= 1000000000L)
            until.tv_sec++, until.tv_nsec -= 1000000000L;
        pthread_cond_timedwait(&est->cv, &est->mu, &until);
    }
    pthread_mutex_unlock(&est->mu);
    return NULL;
}

estimator *estimator_start(server *s, int min_per_class, swkdd_error *e)
{
    estimator *est = calloc(1, sizeof *est);
    if (!est) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (estimator)");
        return NULL;
    }
    est->srv = s;
    est->min_per_class = min_per_class;
    pthread_mutex_init(&est->mu, NULL);
    pthread_cond_init(&est->cv, NULL);
    if (pthread_create(&est->thread, NULL, trainer_main, est) != 0) {
        pthread_mutex_destroy(&est->mu);
        pthread_cond_destroy(&est->cv);
        free(est);
        app_error_set(e, APP_ERR_INTERNAL, "cannot start the model trainer thread");
        return NULL;
    }
    return est;
}

/* Waits for a training in progress to finish (it is stored whole or not at all). */
void estimator_stop(estimator *est)
{
    if (!est)
        return;
    pthread_mutex_lock(&est->mu);
    est->stop = 1;
    pthread_cond_signal(&est->cv);
    pthread_mutex_unlock(&est->mu);
    pthread_join(est->thread, NULL);
    for (int i = 0; i < ESTIMATOR_ATTRIBUTES; i++)
        model_unref(est->current[i]);
    pthread_mutex_destroy(&est->mu);
    pthread_cond_destroy(&est->cv);
    free(est);
}
