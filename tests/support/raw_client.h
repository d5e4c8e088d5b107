/*
 * raw_client.h — a misbehaving HTTP client for test_hostile: plain loopback sockets (with
 * a chosen source address), sending bytes as they are, and watching many connections at
 * once for the server's answer or its closing them. Header only.
 */
#ifndef SWKDD_RAW_CLIENT_H
#define SWKDD_RAW_CLIENT_H

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server_harness.h"

static inline int raw_connect(int port, const char *source_ip)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    if (source_ip) {
        struct sockaddr_in src = {.sin_family = AF_INET};
        inet_pton(AF_INET, source_ip, &src.sin_addr);
        if (bind(fd, (struct sockaddr *)&src, sizeof src) < 0) {
            close(fd);
            return -1;
        }
    }
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (connect(fd, (struct sockaddr *)&a, sizeof a) < 0) {
        close(fd);
        return -1;
    }
    return fd;
}

static inline int raw_send(int fd, const void *p, size_t n)
{
    const char *c = p;
    while (n) {
        ssize_t k = send(fd, c, n, MSG_NOSIGNAL);
        if (k <= 0)
            return -1;
        c += k;
        n -= (size_t)k;
    }
    return 0;
}

/* Whether the server has closed fd (EOF or reset) within wait_ms; any response bytes
 * that came first are read into buf (NUL-terminated) when given. */
static inline int raw_closed(int fd, int wait_ms, char *buf, size_t cap)
{
    size_t len = 0;
    double end = harness_now_ms() + wait_ms;
    for (;;) {
        int left = (int)(end - harness_now_ms());
        struct pollfd p = {fd, POLLIN, 0};
        if (left <= 0 || poll(&p, 1, left) <= 0)
            return 0;
        char tmp[4096];
        ssize_t k = recv(fd, tmp, sizeof tmp, 0);
        if (k <= 0)
            return 1;
        if (buf && len + 1 < cap) {
            size_t take = (size_t)k < cap - 1 - len ? (size_t)k : cap - 1 - len;
            memcpy(buf + len, tmp, take);
            len += take;
            buf[len] = 0;
        }
    }
}

/* One request over a fresh connection (it should say "Connection: close"); the status
 * of the answer, 0 when the server closed without one. body receives the response. */
static inline int raw_request(int port, const void *req, size_t n, char *resp, size_t cap)
{
    int fd = raw_connect(port, NULL);
    if (fd < 0)
        return -1;
    resp[0] = 0;
    raw_send(fd, req, n); /* may fail half-way when the server answers early */
    shutdown(fd, SHUT_WR);
    raw_closed(fd, 10000, resp, cap);
    close(fd);
    int status = 0;
    if (sscanf(resp, "HTTP/1.%*d %d", &status) != 1)
        status = 0;
    return status;
}

/* How many of the sockets the server closes within wait_ms (all watched at once, so
 * that the count is taken well inside the request timeout). */
static inline int count_closed(const int *fds, int n, int wait_ms)
{
    int closed[64] = {0}, count = 0;
    double end = harness_now_ms() + wait_ms;
    while (harness_now_ms() < end && count < n) {
        struct pollfd p[64];
        int m = 0, map[64];
        for (int i = 0; i < n && i < 64; i++)
            if (fds[i] >= 0 && !closed[i]) {
                p[m] = (struct pollfd){fds[i], POLLIN, 0};
                map[m++] = i;
            }
        if (!m || poll(p, (nfds_t)m, 20) < 0)
            break;
        for (int k = 0; k < m; k++) {
            char tmp[256];
            if (p[k].revents && recv(fds[map[k]], tmp, sizeof tmp, MSG_DONTWAIT) <= 0) {
                closed[map[k]] = 1;
                count++;
            }
        }
    }
    return count;
}

/* How many of the sockets have an HTTP 200 answer within wait_ms (read at once). */
static inline int count_answered(const int *fds, int n, int wait_ms)
{
    int done[64] = {0}, count = 0;
    double end = harness_now_ms() + wait_ms;
    while (harness_now_ms() < end) {
        struct pollfd p[64];
        int m = 0, map[64];
        for (int i = 0; i < n && i < 64; i++)
            if (fds[i] >= 0 && !done[i]) {
                p[m] = (struct pollfd){fds[i], POLLIN, 0};
                map[m++] = i;
            }
        if (!m || poll(p, (nfds_t)m, 20) < 0)
            break;
        for (int k = 0; k < m; k++) {
            char tmp[512];
            ssize_t got;
            if (!p[k].revents)
                continue;
            done[map[k]] = 1;
            got = recv(fds[map[k]], tmp, sizeof tmp - 1, MSG_DONTWAIT);
            count += got >= 12 && !strncmp(tmp, "HTTP/1.1 200", 12);
        }
    }
    return count;
}

#endif
