/*
 * http_linger.c — the lingering close of connections answered before their body was
 * read (see http_internal.h): one thread polls the lingering sockets, reads and drops
 * what arrives, and closes each once the client has closed, gone quiet, or had its time.
 *
 * Why not drain through libmicrohttpd: once a response is queued before the upload is
 * complete, libmicrohttpd sends it and closes the connection without reading further,
 * and a body of hundreds of megabytes should not be read by an HTTP thread anyway.
 */
#include "http_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include "ids_time.h"

typedef struct {
    int fd;
    double start_ms, last_ms;
} lingering;

struct http_linger {
    pthread_mutex_t mu;
    int wake[2]; /* a pipe: a new socket or the stop */
    lingering s[HTTP_LINGER_MAX];
    int n, stop;
    pthread_t thread;
};

void http_linger_add(http_linger *l, int fd)
{
    int d = l ? dup(fd) : -1;
    if (d < 0)
        return;
    shutdown(d, SHUT_WR); /* the response is out: the client reads it, then EOF */
    fcntl(d, F_SETFL, fcntl(d, F_GETFL) | O_NONBLOCK);
    pthread_mutex_lock(&l->mu);
    if (l->n < HTTP_LINGER_MAX && !l->stop) {
        double now = wall_ms();
        l->s[l->n++] = (lingering){d, now, now};
        d = -1;
    }
    pthread_mutex_unlock(&l->mu);
    if (d >= 0) /* full: closed as before */
        close(d);
    else if (write(l->wake[1], "", 1) < 0) {
        /* the pipe is full: the thread is awake anyway */
    }
}

/* Reads what is waiting on one socket; whether it is finished (closed, quiet, late). */
static int linger_done(lingering *g, int ready, double now)
{
    if (ready) {
        char buf[16384];
        for (int i = 0; i < 64; i++) { /* at most 1 MB a turn: the others get their turn */
            ssize_t k = recv(g->fd, buf, sizeof buf, 0);
            if (k == 0 || (k < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
                return 1;
            if (k < 0)
                break;
            g->last_ms = now;
        }
    }
    return now - g->last_ms > HTTP_LINGER_IDLE_MS || now - g->start_ms > HTTP_LINGER_TOTAL_MS;
}

static void *linger_thread(void *arg)
{
    http_linger *l = arg;
    struct pollfd p[HTTP_LINGER_MAX + 1];
    for (;;) {
        pthread_mutex_lock(&l->mu);
        int n = l->n, stop = l->stop;
        for (int i = 0; i < n; i++)
            p[i + 1] = (struct pollfd){l->s[i].fd, POLLIN, 0};
        pthread_mutex_unlock(&l->mu);
        if (stop)
            return NULL;
        p[0] = (struct pollfd){l->wake[0], POLLIN, 0};
        if (poll(p, (nfds_t)n + 1, 200) < 0 && errno != EINTR)
            return NULL;
        char drain[64];
        if (p[0].revents && read(l->wake[0], drain, sizeof drain) < 0) {
            /* nothing to do: the pipe is non-blocking */
        }
        double now = wall_ms();
        pthread_mutex_lock(&l->mu);
        /* the first n are the ones polled (new ones were appended after them); going
         * down, the one moved into a freed place has had its turn or is new */
        for (int i = n - 1; i >= 0; i--)
            if (linger_done(&l->s[i], p[i + 1].revents != 0, now)) {
                close(l->s[i].fd);
                l->s[i] = l->s[--l->n];
            }
        pthread_mutex_unlock(&l->mu);
    }
}

http_linger *http_linger_start(void)
{
    http_linger *l = calloc(1, sizeof *l);
    if (!l)
        return NULL;
    if (pipe(l->wake) < 0) {
        free(l);
        return NULL;
    }
    fcntl(l->wake[0], F_SETFL, O_NONBLOCK);
    fcntl(l->wake[1], F_SETFL, O_NONBLOCK);
    pthread_mutex_init(&l->mu, NULL);
    if (pthread_create(&l->thread, NULL, linger_thread, l) != 0) {
        close(l->wake[0]);
        close(l->wake[1]);
        pthread_mutex_destroy(&l->mu);
        free(l);
        return NULL;
    }
    return l;
}

void http_linger_stop(http_linger *l)
{
    if (!l)
        return;
    pthread_mutex_lock(&l->mu);
    l->stop = 1;
    pthread_mutex_unlock(&l->mu);
    if (write(l->wake[1], "", 1) < 0) {
        /* full: the thread is awake */
    }
    pthread_join(l->thread, NULL);
    for (int i = 0; i < l->n; i++)
        close(l->s[i].fd);
    close(l->wake[0]);
    close(l->wake[1]);
    pthread_mutex_destroy(&l->mu);
    free(l);
}
