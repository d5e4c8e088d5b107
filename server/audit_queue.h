/*
 * audit_queue.h — the audit rows of reads and refused attempts, written in batches by a
 * thread of their own.
 *
 * Why: a search costs a fraction of a millisecond, and its own audit transaction costs
 * about as much again on the single writer connection, with a checkpoint stall of tens
 * of milliseconds every few hundred rows; done on the HTTP threads that halved the
 * daemon's search throughput and put the stalls into every client's latency. Queued, the
 * rows of concurrent requests share one transaction (a group commit) and the HTTP
 * threads never wait for the disk. The price: rows of reads answered in the last
 * milliseconds before a kill -9 can be lost (a clean stop writes every row; changes are
 * never queued — their rows commit with the change). `swkdd serve --audit-sync` writes
 * each read's row before answering instead.
 */
#ifndef SWKDD_AUDIT_QUEUE_H
#define SWKDD_AUDIT_QUEUE_H

#include "audit.h"
#include "log.h"

typedef struct audit_queue audit_queue;

audit_queue *audit_queue_start(store *st, logger *log, swkdd_error *e);
/* Copies the entry into the queue; waits while the queue is full (back-pressure, never
 * a silently dropped row). */
void audit_queue_push(audit_queue *q, const audit_entry *a);
/* Writes every row still queued and stops the thread; NULL is accepted. */
void audit_queue_stop(audit_queue *q);
/* A row that could not be written goes whole to the log at error level. */
void audit_log_unwritten(logger *log, const audit_entry *a, const char *why);

#endif
