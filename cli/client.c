/*
 * client.c — libcurl requests for `swkdd enroll/search --server` (see client.h).
 *
 * The API key comes from the environment (SWKDD_API_KEY), not from an option, so that it
 * never shows in `ps` or in shell history; SWKDD_CA_CERT names a PEM file of the CA (or
 * the self-signed certificate) to trust for an https:// daemon.
 */
#include "client.h"

#include <curl/curl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"

typedef struct {
    char *buf;
    size_t len;
    int retry_after;
} sink;

static size_t on_body(char *p, size_t size, size_t n, void *ctx)
{
    sink *s = ctx;
    char *b = realloc(s->buf, s->len + size * n + 1);
    if (!b)
        return 0;
    memcpy(b + s->len, p, size * n);
    s->buf = b;
    s->len += size * n;
    b[s->len] = 0;
    return size * n;
}

static size_t on_header(char *p, size_t size, size_t n, void *ctx)
{
    sink *s = ctx;
    if (size * n > 12 && !strncasecmp(p, "Retry-After:", 12))
        s->retry_after = atoi(p + 12);
    return size * n;
}

void client_global_init(void)
{
    curl_global_init(CURL_GLOBAL_DEFAULT);
}

/* One request: POST with the body when content_type is set, else GET. */
static int request(const char *base, const char *path, const char *content_type,
                   const void *body, size_t size, client_response *out, swkdd_error *e)
{
    memset(out, 0, sizeof *out);
    CURL *c = curl_easy_init();
    if (!c)
        return app_error_set(e, SWKDD_ERR_NOMEM, "cannot create an HTTP handle");
    size_t blen = strlen(base);
    while (blen && base[blen - 1] == '/')
        blen--;
    char *url = malloc(blen + strlen(path) + 1), ct[160];
    if (!url) {
        curl_easy_cleanup(c);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    }
    memcpy(url, base, blen);
    strcpy(url + blen, path);
    snprintf(ct, sizeof ct, "Content-Type: %s", content_type ? content_type : "text/plain");
    struct curl_slist *h = content_type ? curl_slist_append(NULL, ct) : NULL;
    h = curl_slist_append(h, "Expect:");
    const char *key = getenv("SWKDD_API_KEY"), *ca = getenv("SWKDD_CA_CERT");
    char auth[160];
    if (key && *key && strlen(key) < 128) {
        snprintf(auth, sizeof auth, "Authorization: Bearer %s", key);
        h = curl_slist_append(h, auth);
        memset(auth, 0, sizeof auth); /* libcurl copied it */
    }
    if (ca && *ca)
        curl_easy_setopt(c, CURLOPT_CAINFO, ca);
    sink s = {0};
    curl_easy_setopt(c, CURLOPT_URL, url);
    if (content_type) {
        curl_easy_setopt(c, CURLOPT_POST, 1L);
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)size);
    }
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &s);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, &s);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT, 10L);
    CURLcode rc = curl_easy_perform(c);
    int result = 0;
    if (rc != CURLE_OK) {
        result = app_error_set(e, APP_ERR_UNAVAILABLE, "%s: %s", url, curl_easy_strerror(rc));
    } else {
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &out->status);
        out->body = s.buf ? json_loadb(s.buf, s.len, 0, NULL) : NULL;
        out->retry_after = s.retry_after;
    }
    free(s.buf);
    free(url);
    curl_slist_free_all(h);
    curl_easy_cleanup(c);
    return result;
}

int client_post(const char *base, const char *path, const char *content_type, const void *body,
                size_t size, client_response *out, swkdd_error *e)
{
    return request(base, path, content_type, body, size, out, e);
}

int client_get(const char *base, const char *path, client_response *out, swkdd_error *e)
{
    return request(base, path, NULL, NULL, 0, out, e);
}

void client_response_free(client_response *r)
{
    json_decref(r->body);
    memset(r, 0, sizeof *r);
}

char *client_escape(const char *value)
{
    char *t = curl_easy_escape(NULL, value, 0), *out = t ? strdup(t) : NULL;
    curl_free(t);
    return out;
}

void client_error_text(const client_response *r, char *out, size_t size)
{
    json_t *err = json_object_get(r->body, "error");
    const char *code = json_string_value(json_object_get(err, "code"));
    const char *msg = json_string_value(json_object_get(err, "message"));
    if (code && msg)
        snprintf(out, size, "%s (%s)", msg, code);
    else
        snprintf(out, size, "HTTP status %ld", r->status);
}
