/*
 * audit_queue.c — batched audit rows (see audit_queue.h).
 *
 * One writer thread takes everything queued so far and writes it in one transaction
 * under the store's writer lock, with synchronous=NORMAL for it (in WAL mode committed
 * rows survive a crash of the process; the next change's fsync makes them survive power
 * loss). While it commits, new rows gather for the next batch, so the batch grows with
 * the load and the cost per row falls. A batch that fails is retried row by row, so one
 * bad row cannot take others with it; a row that still fails is logged whole.
 */
#include "audit_queue.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "apperr.h"

#define QUEUE_MAX 4096
#define GATHER_MS 2
#define GATHER_ROWS 64

typedef struct row {
    struct row *next;
    audit_entry a;
    char *text[16]; /* the copies a points into */
    int ntext;
    json_t *top, *detail, *warnings;
} row;

struct audit_queue {
    store *st;
    logger *log;
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t wake, space;
    row *head, **tail;
    int count, stopping;
};

static const char *keep(row *r, const char *s)
{
    if (!s || r->ntext == (int)(sizeof r->text / sizeof r->text[0]))
        return NULL;
    char *c = strdup(s);
    if (c)
        r->text[r->ntext++] = c;
    return c;
}

static void row_free(row *r)
{
    for (int i = 0; i < r->ntext; i++)
        free(r->text[i]);
    json_decref(r->top);
    json_decref(r->detail);
    json_decref(r->warnings);
    free(r);
}

static row *row_copy(const audit_entry *a)
{
    row *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    r->a.key_name = keep(r, a->key_name);
    r->a.client = keep(r, a->client);
    r->a.request_id = keep(r, a->request_id);
    r->a.action = keep(r, a->action);
    r->a.case_number = keep(r, a->case_number);
    r->a.status = a->status;
    for (int i = 0; i < a->ntargets && i < AUDIT_TARGETS_MAX; i++)
        r->a.targets[r->a.ntargets++] = keep(r, a->targets[i]);
    r->a.query_sha256 = keep(r, a->query_sha256);
    r->a.mesh_sha256 = keep(r, a->mesh_sha256);
    r->a.top_ids = r->top = a->top_ids ? json_deep_copy(a->top_ids) : NULL;
    r->a.detail = r->detail = a->detail ? json_deep_copy(a->detail) : NULL;
    r->a.warnings = r->warnings = a->warnings ? json_deep_copy(a->warnings) : NULL;
    r->a.proxy = keep(r, a->proxy);
    r->a.forwarded = keep(r, a->forwarded);
    if (!r->a.action) { /* out of memory: the row cannot even name its action */
        row_free(r);
        return NULL;
    }
    return r;
}

void audit_log_unwritten(logger *log, const audit_entry *a, const char *why)
{
    json_t *o = json_pack("{s:s?, s:s?, s:s?, s:s?, s:i, s:s?, s:s?, s:s?, s:s}", "key", a->key_name,
                          "client", a->client, "request_id", a->request_id, "action", a->action,
                          "status", a->status, "case_number", a->case_number, "query_sha256",
                          a->query_sha256, "mesh_sha256", a->mesh_sha256, "detail", why);
    json_t *targets = json_array();
    for (int i = 0; i < a->ntargets; i++)
        json_array_append_new(targets, json_string(a->targets[i]));
    json_object_set_new(o, "targets", targets);
    if (a->top_ids)
        json_object_set(o, "top_ids", (json_t *)a->top_ids);
    if (a->proxy)
        json_object_set_new(o, "proxy", json_string(a->proxy));
    if (a->forwarded)
        json_object_set_new(o, "forwarded_for", json_string(a->forwarded));
    if (a->warnings)
        json_object_set(o, "warnings", (json_t *)a->warnings);
    log_event(log, LOG_ERROR, "audit row not written; it is kept in this log line", o);
}

/* One transaction for rows from..until (exclusive). */
static int write_rows(audit_queue *q, row *from, row *until, swkdd_error *e)
{
    store_conn *w = store_writer_lock(q->st);
    store_exec(w, "PRAGMA synchronous=NORMAL", NULL);
    int rc = store_begin(w, e);
    for (row *r = from; rc == 0 && r != until; r = r->next)
        rc = audit_write(w, &r->a, NULL, e);
    if (rc == 0)
        rc = store_commit(w, e);
    if (rc < 0)
        store_rollback(w);
    store_exec(w, "PRAGMA synchronous=FULL", NULL);
    store_writer_unlock(q->st);
    return rc;
}

static void write_batch(audit_queue *q, row *batch)
{
    swkdd_error e = {0};
    if (write_rows(q, batch, NULL, &e) == 0)
        return;
    for (row *r = batch; r; r = r->next) {
        swkdd_error one = {0};
        if (write_rows(q, r, r->next, &one) < 0)
            audit_log_unwritten(q->log, &r->a, one.text);
    }
}

/* Lets a batch fill for up to GATHER_MS after its first row (under load a transaction
 * per row costs four times the CPU of a batch of 32). Called with the lock held. */
static void gather(audit_queue *q)
{
    struct timespec until;
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += GATHER_MS * 1000000L;
    if (until.tv_nsec >= 1000000000L) {
        until.tv_sec++;
        until.tv_nsec -= 1000000000L;
    }
    while (q->count < GATHER_ROWS && !q->stopping)
        if (pthread_cond_timedwait(&q->wake, &q->mu, &until) != 0)
            break;
}

static void *writer(void *arg)
{
    audit_queue *q = arg;
    /* Below the HTTP threads: its SQLite work (and the WAL checkpoints that fall to it)
     * must not take a core from a request; a burst waits in the queue instead. On Linux
     * the nice value is per thread. */
    if (setpriority(PRIO_PROCESS, (id_t)syscall(SYS_gettid), 10) != 0)
        log_event(q->log, LOG_DEBUG, "audit writer: cannot lower its priority", NULL);
    pthread_mutex_lock(&q->mu);
    for (;;) {
        while (!q->head && !q->stopping)
            pthread_cond_wait(&q->wake, &q->mu);
        if (!q->head)
            break; /* stopping, and everything is written */
        gather(q);
        row *batch = q->head;
        q->head = NULL;
        q->tail = &q->head;
        q->count = 0;
        pthread_cond_broadcast(&q->space);
        pthread_mutex_unlock(&q->mu);
        write_batch(q, batch);
        while (batch) {
            row *next = batch->next;
            row_free(batch);
            batch = next;
        }
        pthread_mutex_lock(&q->mu);
    }
    pthread_mutex_unlock(&q->mu);
    return NULL;
}

audit_queue *audit_queue_start(store *st, logger *log, swkdd_error *e)
{
    audit_queue *q = calloc(1, sizeof *q);
    if (!q) {
        app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    q->st = st;
    q->log = log;
    q->tail = &q->head;
    pthread_mutex_init(&q->mu, NULL);
    pthread_cond_init(&q->wake, NULL);
    pthread_cond_init(&q->space, NULL);
    if (pthread_create(&q->thread, NULL, writer, q) != 0) {
        pthread_mutex_destroy(&q->mu);
        pthread_cond_destroy(&q->wake);
        pthread_cond_destroy(&q->space);
        free(q);
        app_error_set(e, SWKDD_ERR_NOMEM, "cannot start the audit writer thread");
        return NULL;
    }
    return q;
}

void audit_queue_push(audit_queue *q, const audit_entry *a)
{
    row *r = row_copy(a);
    if (!r) {
        audit_log_unwritten(q->log, a, "out of memory");
        return;
    }
    pthread_mutex_lock(&q->mu);
    while (q->count >= QUEUE_MAX && !q->stopping)
        pthread_cond_wait(&q->space, &q->mu);
    *q->tail = r;
    q->tail = &r->next;
    q->count++;
    if (q->count == 1 || q->count == GATHER_ROWS) /* wake the writer only when it can act */
        pthread_cond_signal(&q->wake);
    pthread_mutex_unlock(&q->mu);
}

void audit_queue_stop(audit_queue *q)
{
    if (!q)
        return;
    pthread_mutex_lock(&q->mu);
    q->stopping = 1;
    pthread_cond_broadcast(&q->wake);
    pthread_cond_broadcast(&q->space);
    pthread_mutex_unlock(&q->mu);
    pthread_join(q->thread, NULL);
    pthread_mutex_destroy(&q->mu);
    pthread_cond_destroy(&q->wake);
    pthread_cond_destroy(&q->space);
    free(q);
}
