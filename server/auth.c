/*
 * auth.c — who is calling and what they may do (see auth.h).
 *
 * Every key is checked against SQLite on every request, with no cache: one indexed
 * lookup on a pooled reader connection and one SHA-256 cost microseconds (measured in
 * the report of tests/test_auth.c's bench mode), and it makes revocation immediate even
 * when `swkdd keys revoke` runs in another process. A key is never copied into a log
 * line or an error; only its name is logged, once it is known.
 */
#include "auth.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"

static int unauthorized(http_request *r, const char *message, int invalid)
{
    http_add_header(r, "WWW-Authenticate", invalid ? "Bearer realm=\"swkdd\", error=\"invalid_token\""
                                                   : "Bearer realm=\"swkdd\"");
    http_fail(r, APP_ERR_UNAUTHORIZED, message, NULL);
    return 1;
}

static int forbidden(http_request *r, const api_key_info *k, int role)
{
    char msg[160];
    snprintf(msg, sizeof msg, "this needs the %s role; key \"%s\" has the %s role",
             api_role_name(role), k->name, api_role_name(k->role));
    http_fail(r, APP_ERR_FORBIDDEN, msg,
              json_pack("{s:s, s:s}", "required_role", api_role_name(role), "role",
                        api_role_name(k->role)));
    return 1;
}

typedef struct {
    const char *key;
    api_key_info info;
} verify_ctx;

/* The token of "Bearer TOKEN" (scheme case-insensitive); 0 when malformed. */
static int bearer_token(const char *h, char key[API_KEY_SIZE])
{
    if (strncasecmp(h, "Bearer", 6) || (h[6] != ' ' && h[6] != '\t'))
        return 0;
    h += 6;
    while (*h == ' ' || *h == '\t')
        h++;
    size_t n = strcspn(h, " \t");
    const char *rest = h + n;
    while (*rest == ' ' || *rest == '\t')
        rest++;
    if (n == 0 || n >= API_KEY_SIZE || *rest)
        return 0;
    memcpy(key, h, n);
    key[n] = 0;
    return 1;
}

int auth_authorize(void *srv, http_request *r, int role)
{
    server *s = srv;
    const char *route = http_route_name(r);
    if (s->cfg.metrics_public && route && !strcmp(route, "metrics"))
        return 0;
    const char *h = http_header(r, "Authorization");
    if (!h || !*h) {
        if (s->cfg.allow_anonymous) {
            http_set_principal(r, "anonymous", ROLE_ADMIN);
            return 0;
        }
        return unauthorized(r, "this needs an API key: send \"Authorization: Bearer KEY\" "
                               "(keys come from `swkdd keys create`)", 0);
    }
    verify_ctx v;
    memset(&v, 0, sizeof v);
    char key[API_KEY_SIZE];
    if (!bearer_token(h, key))
        return unauthorized(r, "the Authorization header must be \"Bearer KEY\"", 1);
    v.key = key;
    swkdd_error e = {0};
    int ok = registry_verify_key(s->reg, v.key, &v.info, &e);
    memset(key, 0, sizeof key);
    if (ok < 0) {
        http_error(r, &e, NULL);
        return 1;
    }
    if (!ok)
        return unauthorized(r, "unknown or revoked API key", 1);
    http_set_principal(r, v.info.name, v.info.role);
    http_log_field(r, "key", json_string(v.info.name));
    return v.info.role < role ? forbidden(r, &v.info, role) : 0;
}

static int loopback_address(const struct sockaddr *sa)
{
    if (sa->sa_family == AF_INET) {
        const struct sockaddr_in *in = (const void *)sa;
        return (ntohl(in->sin_addr.s_addr) >> 24) == 127;
    }
    if (sa->sa_family == AF_INET6) {
        const struct in6_addr *a = &((const struct sockaddr_in6 *)(const void *)sa)->sin6_addr;
        if (IN6_IS_ADDR_LOOPBACK(a))
            return 1;
        return IN6_IS_ADDR_V4MAPPED(a) && a->s6_addr[12] == 127;
    }
    return 0;
}

int auth_host_is_loopback(const char *host)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE;
    if (getaddrinfo(host && *host ? host : NULL, "0", &hints, &res) != 0 || !res)
        return 0;
    int all = 1;
    for (struct addrinfo *p = res; p; p = p->ai_next)
        all = all && loopback_address(p->ai_addr);
    freeaddrinfo(res);
    return all;
}

int auth_startup_check(server *s, swkdd_error *e)
{
    int64_t keys = 0;
    if (registry_count_keys(s->reg, &keys, e) < 0)
        return -1;
    int loopback = auth_host_is_loopback(s->cfg.host);
    if (!loopback && s->cfg.allow_anonymous)
        return app_error_set(e, SWKDD_ERR_USAGE,
                             "refusing --allow-anonymous on %s, which is not a loopback address: "
                             "anyone on the network could read and change the records. Create "
                             "keys with `swkdd keys create --name NAME --role ROLE --db %s` and "
                             "drop --allow-anonymous", s->cfg.host, s->cfg.db);
    if (!loopback && keys == 0)
        return app_error_set(e, SWKDD_ERR_USAGE,
                             "refusing to listen on %s without API keys: %s holds no valid key, "
                             "so nobody could use the daemon. Create one with `swkdd keys create "
                             "--name NAME --role admin --db %s`", s->cfg.host, s->cfg.db, s->cfg.db);
    if (keys == 0 && !s->cfg.allow_anonymous)
        log_event(s->log, LOG_WARN, "no API keys: every /v1 request will get 401 until one is "
                  "created with `swkdd keys create` (or start with --allow-anonymous on loopback)",
                  NULL);
    if (!loopback && !s->cfg.tls_cert[0])
        log_event(s->log, LOG_WARN, "listening off loopback without TLS: API keys and records "
                  "cross the network in clear text (use --tls-cert and --tls-key, or a TLS "
                  "reverse proxy)", json_pack("{s:s}", "host", s->cfg.host));
    return 0;
}
