/*
 * pool.h — the bounded worker pool that runs descriptor computations.
 *
 * Two lanes: interactive tasks (API requests) are refused when the queue is full, so a
 * burst of uploads gets 503 + Retry-After instead of unbounded memory; background tasks
 * (bulk-job entries) wait for room instead and are capped at one per worker in flight,
 * so they keep every core busy but an interactive request never waits behind a whole
 * archive. Workers always take an interactive task first.
 */
#ifndef SWKDD_POOL_H
#define SWKDD_POOL_H

#include <stdatomic.h>

#include "swkdd.h"

typedef void (*pool_fn)(void *arg);
typedef struct compute_pool compute_pool;

compute_pool *pool_new(int workers, int queue_capacity, swkdd_error *e);
/* Runs every queued task, joins the workers, frees. */
void pool_free(compute_pool *p);

/* Queues an interactive task; APP_ERR_BUSY when the queue is full, APP_ERR_UNAVAILABLE
 * when stopping. On failure the task is not run and the caller still owns arg. */
int pool_submit(compute_pool *p, pool_fn fn, void *arg, swkdd_error *e);
/* Queues a background task, waiting while `workers` of them are queued or running.
 * -1 (task not queued) when the pool is stopping or *cancel becomes non-zero. */
int pool_submit_background(compute_pool *p, pool_fn fn, void *arg, const atomic_int *cancel);
/* Wakes background submitters so they re-check their cancel flag. */
void pool_wake_background(compute_pool *p);

int pool_workers(const compute_pool *p);
int pool_queued(compute_pool *p);  /* waiting, both lanes */
int pool_running(compute_pool *p);
/* Seconds a refused client should wait: queue length times the recent task time. */
int pool_retry_after(compute_pool *p);

#endif
