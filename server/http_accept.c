/*
 * http_accept.c — the daemon's own listening socket and accept thread (see
 * http_internal.h): every connection waiting in the kernel's queue is accepted at once
 * and handed to libmicrohttpd with MHD_add_connection.
 *
 * Why not libmicrohttpd's own accept: with poll() threads it accepts one connection per
 * turn of a thread, so under a flood of connections (that the attacker closes again)
 * the kernel's queue grew faster than it was emptied, and a well-behaved client's new
 * connection waited behind hundreds of dead ones for more than 5 s (make soak). Here
 * the queue is drained until it is empty each time the socket is readable, as nginx's
 * multi_accept does; the connection limits are then applied by the guard, as before.
 */
#include "http_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

struct http_acceptor {
    struct MHD_Daemon *d;
    int fd, wake[2];
    pthread_t thread;
    int running;
};

int http_listen_socket(const struct sockaddr_storage *ss, int v6)
{
    int fd = socket(v6 ? AF_INET6 : AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    int one = 1;
    if (fd < 0)
        return -1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd, (const struct sockaddr *)ss,
             v6 ? sizeof(struct sockaddr_in6) : sizeof(struct sockaddr_in)) < 0 ||
        listen(fd, 4096) < 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* Accepts until the queue is empty (or 1024 in a row, to look at the stop pipe). */
static void accept_all(http_acceptor *a)
{
    for (int i = 0; i < 1024; i++) {
        struct sockaddr_storage peer;
        socklen_t len = sizeof peer;
        int c = accept4(a->fd, (struct sockaddr *)&peer, &len, SOCK_CLOEXEC | SOCK_NONBLOCK);
        if (c < 0) {
            if (errno == EMFILE || errno == ENFILE) /* out of descriptors: let some close */
                usleep(10000);
            return;
        }
        MHD_add_connection(a->d, c, (struct sockaddr *)&peer, len); /* closes c on failure */
    }
}

static void *accept_thread(void *arg)
{
    http_acceptor *a = arg;
    for (;;) {
        struct pollfd p[2] = {{a->fd, POLLIN, 0}, {a->wake[0], POLLIN, 0}};
        if (poll(p, 2, 1000) < 0 && errno != EINTR)
            return NULL;
        if (p[1].revents)
            return NULL;
        if (p[0].revents)
            accept_all(a);
    }
}

http_acceptor *http_acceptor_start(struct MHD_Daemon *d, int listen_fd)
{
    http_acceptor *a = calloc(1, sizeof *a);
    if (!a)
        return NULL;
    a->d = d;
    a->fd = listen_fd;
    if (pipe(a->wake) < 0) {
        free(a);
        return NULL;
    }
    if (pthread_create(&a->thread, NULL, accept_thread, a) != 0) {
        close(a->wake[0]);
        close(a->wake[1]);
        free(a);
        return NULL;
    }
    a->running = 1;
    return a;
}

void http_acceptor_stop(http_acceptor *a)
{
    if (!a)
        return;
    if (a->running) {
        if (write(a->wake[1], "", 1) < 0) {
            /* the pipe is empty and open: cannot fail but for a signal */
        }
        pthread_join(a->thread, NULL);
    }
    close(a->wake[0]);
    close(a->wake[1]);
    close(a->fd);
    free(a);
}
