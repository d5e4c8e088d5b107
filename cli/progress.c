/*
 * progress.c — the enrolment progress display (see progress.h).
 *
 * The bar goes to stderr and is redrawn in place with \r; per-file lines go to stdout,
 * so `swkdd enroll ... > log.txt` still shows the bar and keeps a clean log.
 */
#include "progress.h"

#include <stdarg.h>
#include <stdio.h>
#include <unistd.h>

#include "ids_time.h"

#define BAR_WIDTH 30

void progress_init(progress *p, int total)
{
    p->total = total;
    p->finished = 0;
    p->tty = isatty(STDERR_FILENO);
    p->t0 = wall_ms();
    pthread_mutex_init(&p->lock, NULL);
}

static void clock_text(double secs, char *out, size_t size)
{
    long s = (long)(secs + 0.5);
    if (s >= 3600)
        snprintf(out, size, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        snprintf(out, size, "%ld:%02ld", s / 60, s % 60);
}

static void draw(progress *p)
{
    double secs = (wall_ms() - p->t0) / 1000.0, rate = secs > 0 ? p->finished / secs : 0;
    int fill = p->total ? BAR_WIDTH * p->finished / p->total : BAR_WIDTH;
    char bar[BAR_WIDTH + 1], eta[32] = "--:--";
    for (int i = 0; i < BAR_WIDTH; i++)
        bar[i] = i < fill ? '=' : i == fill ? '>' : ' ';
    bar[BAR_WIDTH] = 0;
    if (rate > 0 && p->finished < p->total)
        clock_text((p->total - p->finished) / rate, eta, sizeof eta);
    else if (p->finished == p->total)
        clock_text(secs, eta, sizeof eta);
    fprintf(stderr, "\r[%s] %d/%d  %.2f files/s  %s %s\033[K", bar, p->finished, p->total, rate,
            p->finished == p->total ? "took" : "ETA", eta);
    fflush(stderr);
}

void progress_file(progress *p, const char *fmt, ...)
{
    pthread_mutex_lock(&p->lock);
    p->finished++;
    if (p->tty)
        fputs("\r\033[K", stderr);
    fprintf(stdout, "[%d/%d] ", p->finished, p->total);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stdout, fmt, ap);
    va_end(ap);
    fputc('\n', stdout);
    fflush(stdout);
    if (p->tty)
        draw(p);
    pthread_mutex_unlock(&p->lock);
}

void progress_done(progress *p)
{
    if (p->tty) {
        pthread_mutex_lock(&p->lock);
        draw(p);
        fputc('\n', stderr);
        pthread_mutex_unlock(&p->lock);
    }
    pthread_mutex_destroy(&p->lock);
}
