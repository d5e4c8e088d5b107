/*
 * http_proxy.c — the client's address behind a trusted reverse proxy (see http.h).
 *
 * X-Forwarded-For is believed only from a TCP peer on the --trusted-proxy list: from
 * anyone else it is a claim the client chose, and the audit log must not record that.
 * Each proxy appends the address it received the request from, so the list is read from
 * the right; the client is the rightmost entry that is not itself a trusted proxy (what
 * lies to its left was written by the client and is not looked at). All fields of that
 * name count, in order, as one comma list (RFC 9110 5.3). A value longer than
 * XFF_MAX_BYTES, with more than XFF_MAX_HOPS entries, or with an entry on the way that
 * is not a bare IPv4 or IPv6 literal is not used at all: the client is then the proxy
 * and the reason is kept (a fixed word), so nothing of the header's text is recorded.
 * IPv4-mapped IPv6 addresses (a dual-stack listener's view of IPv4 peers) compare as
 * IPv4.
 */
#include "http_internal.h"

#include <arpa/inet.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define XFF_MAX_BYTES 1024
#define XFF_MAX_HOPS 16

/* An address literal of n bytes into family and 16 bytes; -1 when it is none. */
static int parse_addr(const char *s, size_t n, int *family, unsigned char out[16])
{
    char buf[INET6_ADDRSTRLEN + 1];
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, s, n);
    buf[n] = 0;
    memset(out, 0, 16);
    if (inet_pton(AF_INET, buf, out) == 1) {
        *family = AF_INET;
        return 0;
    }
    if (inet_pton(AF_INET6, buf, out) != 1)
        return -1;
    *family = AF_INET6;
    if (IN6_IS_ADDR_V4MAPPED((struct in6_addr *)(void *)out)) {
        memmove(out, out + 12, 4);
        memset(out + 4, 0, 12);
        *family = AF_INET;
    }
    return 0;
}

static int in_net(const http_trusted_net *net, int family, const unsigned char *a)
{
    if (net->family != family)
        return 0;
    int full = net->bits / 8, rest = net->bits % 8;
    if (memcmp(net->addr, a, (size_t)full))
        return 0;
    unsigned char mask = (unsigned char)(0xff << (8 - rest));
    return !rest || (net->addr[full] & mask) == (a[full] & mask);
}

static int trusted(const http_trusted *t, int family, const unsigned char *a)
{
    for (int i = 0; i < t->n; i++)
        if (in_net(&t->net[i], family, a))
            return 1;
    return 0;
}

/* One "ADDR" or "ADDR/BITS" (n bytes, blanks around it allowed) onto the list. */
static int add_net(http_trusted *t, const char *s, size_t n)
{
    while (n && (*s == ' ' || *s == '\t')) {
        s++;
        n--;
    }
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t'))
        n--;
    const char *slash = memchr(s, '/', n);
    size_t alen = slash ? (size_t)(slash - s) : n;
    http_trusted_net net;
    if (t->n == HTTP_TRUSTED_MAX || parse_addr(s, alen, &net.family, net.addr) < 0)
        return -1;
    int max = net.family == AF_INET ? 32 : 128;
    net.bits = max;
    if (slash) {
        size_t blen = n - alen - 1;
        char digits[4];
        if (blen == 0 || blen >= sizeof digits || strspn(slash + 1, "0123456789") < blen)
            return -1;
        memcpy(digits, slash + 1, blen);
        digits[blen] = 0;
        net.bits = atoi(digits);
        if (net.bits > max)
            return -1;
    }
    t->net[t->n++] = net;
    return 0;
}

int http_trusted_parse(http_trusted *t, const char *list, char *bad, size_t size)
{
    const char *p = list;
    for (;;) {
        p += strspn(p, " \t");
        size_t n = strcspn(p, ",");
        if (add_net(t, p, n) < 0) {
            snprintf(bad, size, "'%.*s' is not an IPv4 or IPv6 address or ADDR/BITS",
                     (int)(n < 64 ? n : 64), p);
            return -1;
        }
        if (!p[n])
            return 0;
        p += n + 1;
    }
}

/* The X-Forwarded-For fields joined by commas; 0 none, -1 longer than size - 1. */
static int forwarded_value(const http_request *r, char *buf, size_t size)
{
    size_t len = 0;
    int found = 0;
    for (int i = 0; i < r->nheaders_in; i++) {
        if (strcasecmp(r->hk[i], "X-Forwarded-For"))
            continue;
        size_t n = strlen(r->hv[i]);
        if (len + n + (found ? 1 : 0) >= size)
            return -1;
        if (found)
            buf[len++] = ',';
        memcpy(buf + len, r->hv[i], n);
        len += n;
        found = 1;
    }
    buf[len] = 0;
    return found;
}

/* The client's entry, walking from the right; NULL with *why set when the list is refused. */
static int pick_client(const http_trusted *t, char *list, int *family, unsigned char a[16],
                       const char **why)
{
    int hops = 1;
    for (const char *p = list; *p; p++)
        hops += *p == ',';
    if (hops > XFF_MAX_HOPS) {
        *why = "too many hops";
        return -1;
    }
    char *end = list + strlen(list);
    for (;;) {
        char *start = end;
        while (start > list && start[-1] != ',')
            start--;
        char *s = start, *e = end;
        while (s < e && (*s == ' ' || *s == '\t'))
            s++;
        while (e > s && (e[-1] == ' ' || e[-1] == '\t'))
            e--;
        if (parse_addr(s, (size_t)(e - s), family, a) < 0) {
            *why = "malformed";
            return -1;
        }
        if (!trusted(t, *family, a) || start == list)
            return 0; /* the first untrusted hop, or the leftmost when all are proxies */
        end = start - 1;
    }
}

static int peer_addr(const struct sockaddr *sa, int *family, unsigned char a[16])
{
    char text[INET6_ADDRSTRLEN];
    if (sa->sa_family == AF_INET)
        inet_ntop(AF_INET, &((const struct sockaddr_in *)(const void *)sa)->sin_addr, text, sizeof text);
    else if (sa->sa_family == AF_INET6)
        inet_ntop(AF_INET6, &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr, text,
                  sizeof text);
    else
        return -1;
    return parse_addr(text, strlen(text), family, a);
}

void http_forwarded(http_server *hs, http_request *r, const struct sockaddr *peer)
{
    const http_trusted *t = hs->opt.trusted_proxies;
    int family;
    unsigned char a[16];
    if (!t || !t->n || peer_addr(peer, &family, a) < 0 || !trusted(t, family, a))
        return;
    char list[XFF_MAX_BYTES + 1];
    int found = forwarded_value(r, list, sizeof list);
    if (found == 0)
        return;
    if (found < 0) {
        r->forwarded_refused = "too long";
        return;
    }
    if (pick_client(t, list, &family, a, &r->forwarded_refused) < 0)
        return;
    snprintf(r->proxy, sizeof r->proxy, "%s", r->client);
    inet_ntop(family, a, r->client, sizeof r->client);
}

const char *http_proxy(const http_request *r) { return r->proxy[0] ? r->proxy : NULL; }
const char *http_forwarded_refused(const http_request *r) { return r->forwarded_refused; }
