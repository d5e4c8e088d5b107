/*
 * auth_helpers.h — what the access-control and audit tests share: API keys made with the
 * real `swkdd keys create`, requests as a given key, shell commands with their output.
 */
#ifndef SWKDD_AUTH_HELPERS_H
#define SWKDD_AUTH_HELPERS_H

#include "server_harness.h"

/* `swkdd keys create` on db; the key (stdout's one line) into out. 0 on success. */
static inline int key_create(const daemon_t *d, const char *db, const char *name,
                             const char *role, char out[128])
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "'%s' keys create --name '%s' --role '%s' --db '%s' 2>/dev/null",
             d->bin, name, role, db);
    FILE *p = popen(cmd, "r");
    out[0] = 0;
    if (!p)
        return -1;
    if (!fgets(out, 128, p))
        out[0] = 0;
    int rc = pclose(p);
    out[strcspn(out, "\r\n")] = 0;
    return rc == 0 && !strncmp(out, "swk_", 4) ? 0 : -1;
}

/* A request sent with this key ("" = no Authorization header). */
static inline long http_as(daemon_t *d, const char *key, const char *method, const char *path,
                           const char *content_type, const void *body, size_t len, http_resp *r)
{
    char saved[sizeof d->key];
    memcpy(saved, d->key, sizeof saved);
    snprintf(d->key, sizeof d->key, "%s", key ? key : "");
    long s = http_do(d, method, path, content_type, body, len, r);
    memcpy(d->key, saved, sizeof saved);
    return s;
}

/* The JSON answer of a GET as this key (NULL unless 200). */
static inline json_t *get_json_as(daemon_t *d, const char *key, const char *path)
{
    http_resp r;
    json_t *j = http_as(d, key, "GET", path, NULL, NULL, 0, &r) == 200 ? resp_json(&r) : NULL;
    http_resp_free(&r);
    return j;
}

/* Runs a shell command; its exit status (-1 when it did not exit), stdout+stderr into
 * out (malloc'ed, may be NULL). */
static inline int run_capture(const char *cmd, char **out)
{
    char full[4200];
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    if (!p)
        return -1;
    size_t n = 0, cap = 4096;
    char *buf = malloc(cap);
    size_t k;
    while (buf && (k = fread(buf + n, 1, cap - n - 1, p)) > 0) {
        n += k;
        if (cap - n < 2) {
            char *b = realloc(buf, cap *= 2);
            if (!b)
                break;
            buf = b;
        }
    }
    if (buf)
        buf[n] = 0;
    int st = pclose(p);
    if (out)
        *out = buf;
    else
        free(buf);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Whether the file holds the text. */
static inline int file_contains(const char *path, const char *text)
{
    size_t n;
    char *b = read_file(path, &n);
    int found = 0;
    if (b) {
        char *z = realloc(b, n + 1);
        if (z) {
            b = z;
            b[n] = 0;
            found = strstr(b, text) != NULL;
        }
    }
    free(b);
    return found;
}

#endif
