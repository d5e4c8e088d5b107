/*
 * pool.c — worker threads over two FIFO lanes (see pool.h).
 *
 * Plain mutex + condition variables: tasks take hundreds of milliseconds, so the queue
 * is never contended enough for anything cleverer to matter. The recent task time is an
 * exponential moving average, used only for the Retry-After hint.
 */
#include "pool.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>

#include "apperr.h"
#include "ids_time.h"
#include "threads.h"

typedef struct task {
    pool_fn fn;
    void *arg;
    int background;
    struct task *next;
} task;

typedef struct {
    task *head, *tail;
    int n;
} lane;

struct compute_pool {
    pthread_mutex_t lock;
    pthread_cond_t work, room;
    lane fg, bg;
    int capacity, workers, running, bg_inflight, stopping;
    double ewma_ms;
    pthread_t *threads;
    int started;
};

static void push(lane *l, task *t)
{
    t->next = NULL;
    if (l->tail)
        l->tail->next = t;
    else
        l->head = t;
    l->tail = t;
    l->n++;
}

static task *pop(lane *l)
{
    task *t = l->head;
    if (t) {
        l->head = t->next;
        if (!l->head)
            l->tail = NULL;
        l->n--;
    }
    return t;
}

static void *worker(void *arg)
{
    compute_pool *p = arg;
    compute_thread_init();
    pthread_mutex_lock(&p->lock);
    for (;;) {
        while (!p->fg.n && !p->bg.n && !p->stopping)
            pthread_cond_wait(&p->work, &p->lock);
        task *t = pop(&p->fg);
        if (!t)
            t = pop(&p->bg);
        if (!t) /* stopping and nothing left */
            break;
        p->running++;
        pthread_mutex_unlock(&p->lock);
        double t0 = wall_ms();
        t->fn(t->arg);
        double ms = wall_ms() - t0;
        pthread_mutex_lock(&p->lock);
        p->running--;
        p->ewma_ms = p->ewma_ms > 0 ? 0.8 * p->ewma_ms + 0.2 * ms : ms;
        if (t->background)
            p->bg_inflight--;
        pthread_cond_broadcast(&p->room);
        free(t);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

compute_pool *pool_new(int workers, int capacity, swkdd_error *e)
{
    compute_pool *p = calloc(1, sizeof *p);
    if (!p || workers < 1 || capacity < 1 || !(p->threads = calloc((size_t)workers, sizeof *p->threads))) {
        free(p);
        app_error_set(e, SWKDD_ERR_USAGE, "pool: %d workers, queue %d", workers, capacity);
        return NULL;
    }
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->work, NULL);
    pthread_cond_init(&p->room, NULL);
    p->workers = workers;
    p->capacity = capacity;
    compute_threads_configure();
    for (; p->started < workers; p->started++)
        if (pthread_create(&p->threads[p->started], NULL, worker, p)) {
            app_error_set(e, SWKDD_ERR_NOMEM, "pool: cannot start worker thread");
            pool_free(p);
            return NULL;
        }
    return p;
}

void pool_free(compute_pool *p)
{
    if (!p)
        return;
    pthread_mutex_lock(&p->lock);
    p->stopping = 1;
    pthread_cond_broadcast(&p->work);
    pthread_cond_broadcast(&p->room);
    pthread_mutex_unlock(&p->lock);
    for (int i = 0; i < p->started; i++)
        pthread_join(p->threads[i], NULL);
    pthread_mutex_destroy(&p->lock);
    pthread_cond_destroy(&p->work);
    pthread_cond_destroy(&p->room);
    free(p->threads);
    free(p);
}

int pool_submit(compute_pool *p, pool_fn fn, void *arg, swkdd_error *e)
{
    task *t = malloc(sizeof *t);
    if (!t)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    *t = (task){fn, arg, 0, NULL};
    pthread_mutex_lock(&p->lock);
    int rc = 0;
    if (p->stopping)
        rc = app_error_set(e, APP_ERR_UNAVAILABLE, "the server is shutting down");
    else if (p->fg.n >= p->capacity)
        rc = app_error_set(e, APP_ERR_BUSY,
                           "the descriptor queue is full (%d waiting, %d workers busy)",
                           p->fg.n, p->running);
    else {
        push(&p->fg, t);
        pthread_cond_signal(&p->work);
    }
    pthread_mutex_unlock(&p->lock);
    if (rc < 0)
        free(t);
    return rc;
}

int pool_submit_background(compute_pool *p, pool_fn fn, void *arg, const atomic_int *cancel)
{
    task *t = malloc(sizeof *t);
    if (!t)
        return -1;
    *t = (task){fn, arg, 1, NULL};
    pthread_mutex_lock(&p->lock);
    while (!p->stopping && !(cancel && atomic_load(cancel)) && p->bg_inflight >= p->workers)
        pthread_cond_wait(&p->room, &p->lock);
    int ok = !p->stopping && !(cancel && atomic_load(cancel));
    if (ok) {
        p->bg_inflight++;
        push(&p->bg, t);
        pthread_cond_signal(&p->work);
    }
    pthread_mutex_unlock(&p->lock);
    if (!ok)
        free(t);
    return ok ? 0 : -1;
}

void pool_wake_background(compute_pool *p)
{
    pthread_mutex_lock(&p->lock);
    pthread_cond_broadcast(&p->room);
    pthread_mutex_unlock(&p->lock);
}

int pool_workers(const compute_pool *p) { return p->workers; }

int pool_queued(compute_pool *p)
{
    pthread_mutex_lock(&p->lock);
    int n = p->fg.n + p->bg.n;
    pthread_mutex_unlock(&p->lock);
    return n;
}

int pool_running(compute_pool *p)
{
    pthread_mutex_lock(&p->lock);
    int n = p->running;
    pthread_mutex_unlock(&p->lock);
    return n;
}

int pool_retry_after(compute_pool *p)
{
    pthread_mutex_lock(&p->lock);
    double s = (p->fg.n + 1) * (p->ewma_ms > 0 ? p->ewma_ms : 1000.0) / 1000.0 / p->workers;
    pthread_mutex_unlock(&p->lock);
    int r = (int)ceil(s);
    return r < 1 ? 1 : r > 120 ? 120 : r;
}
