/*
 * progress.h — progress of `swkdd enroll`: a bar with count, rate and ETA on a
 * terminal, plain lines when the output is a file or a pipe (logs, CI).
 */
#ifndef SWKDD_PROGRESS_H
#define SWKDD_PROGRESS_H

#include <pthread.h>

typedef struct {
    int total, finished, tty;
    double t0;
    pthread_mutex_t lock;
} progress;

void progress_init(progress *p, int total);
/* A line about one file (above the bar on a terminal); counts it as finished. */
void progress_file(progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void progress_done(progress *p);

#endif
