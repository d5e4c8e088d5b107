/*
 * jobs_pause.c — which jobs are paused, why and since when (see jobs.h).
 *
 * A pause is a runtime condition of this process (the runner retries the job every few
 * seconds, and a restarted daemon retries it anyway), so it is kept in memory beside
 * the runner instead of in the jobs table: writing "paused" to a database that has just
 * refused a write for lack of space would fail for the same reason. The API shows it
 * over the stored status. The table has its own lock because entries in flight on the
 * compute pool pause and resume jobs while the HTTP threads read it.
 */
#include "jobs.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    char id[SKULL_ID_SIZE];
    job_pause p;
} pause_row;

struct job_pauses {
    pthread_mutex_t lock;
    pause_row *rows;
    int n, cap;
};

job_pauses *job_pauses_new(void)
{
    job_pauses *p = calloc(1, sizeof *p);
    if (p)
        pthread_mutex_init(&p->lock, NULL);
    return p;
}

void job_pauses_free(job_pauses *p)
{
    if (!p)
        return;
    pthread_mutex_destroy(&p->lock);
    free(p->rows);
    free(p);
}

static pause_row *find(job_pauses *p, const char *id)
{
    for (int i = 0; i < p->n; i++)
        if (!strcmp(p->rows[i].id, id))
            return &p->rows[i];
    return NULL;
}

static pause_row *add(job_pauses *p, const char *id)
{
    if (p->n == p->cap) {
        int cap = p->cap ? 2 * p->cap : 8;
        pause_row *r = realloc(p->rows, (size_t)cap * sizeof *r);
        if (!r)
            return NULL;
        p->rows = r;
        p->cap = cap;
    }
    pause_row *r = &p->rows[p->n++];
    memset(r, 0, sizeof *r);
    snprintf(r->id, sizeof r->id, "%s", id);
    now_iso8601(r->p.since);
    return r;
}

/* A job already paused keeps its first `since`: every retry on a still-full disk pauses
 * it again, and the technician wants to know how long nothing has moved. */
int job_pauses_set(job_pauses *p, const char *id, const char *reason, const char *detail)
{
    if (!p || !id || !*id)
        return 0;
    pthread_mutex_lock(&p->lock);
    pause_row *r = find(p, id);
    int fresh = !r;
    if (!r)
        r = add(p, id); /* out of memory: the job is still retried, only not shown paused */
    if (r) {
        snprintf(r->p.reason, sizeof r->p.reason, "%s", reason);
        snprintf(r->p.detail, sizeof r->p.detail, "%s", detail);
    }
    pthread_mutex_unlock(&p->lock);
    return fresh;
}

void job_pauses_clear(job_pauses *p, const char *id)
{
    if (!p || !id)
        return;
    pthread_mutex_lock(&p->lock);
    pause_row *r = find(p, id);
    if (r)
        *r = p->rows[--p->n];
    pthread_mutex_unlock(&p->lock);
}

int job_pauses_get(job_pauses *p, const char *id, job_pause *out)
{
    if (!p || !id)
        return 0;
    pthread_mutex_lock(&p->lock);
    pause_row *r = find(p, id);
    if (r && out)
        *out = r->p;
    pthread_mutex_unlock(&p->lock);
    return r != NULL;
}

int job_pauses_count(job_pauses *p)
{
    if (!p)
        return 0;
    pthread_mutex_lock(&p->lock);
    int n = p->n;
    pthread_mutex_unlock(&p->lock);
    return n;
}
