/*
 * server_harness.h — start the real `swkdd serve` ($SWKDD_BIN) on a free loopback port
 * with a database in a temporary directory, and talk HTTP to it with libcurl.
 *
 * Shared by the daemon's test programs (tests/test_server_*.c). The daemon's stderr
 * (its JSON log) goes to DIR/daemon.log, which daemon_dump_log prints when a check
 * fails, so a failure in CI shows what the daemon said.
 *
 * Access control: by default the daemon starts with --allow-anonymous (loopback), so the
 * tests that are not about keys need none. A test about keys sets d->secure before
 * daemon_start (no --allow-anonymous) and d->key to the bearer key every request sends.
 * HTTPS: d->cainfo names the PEM file to trust; requests then go to https://.
 */
#ifndef SWKDD_SERVER_HARNESS_H
#define SWKDD_SERVER_HARNESS_H

#include <curl/curl.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    pid_t pid;
    int port;
    char dir[256], db[320], log[320], portfile[320];
    const char *bin;
    int secure;    /* start without --allow-anonymous */
    char key[128]; /* sent as "Authorization: Bearer KEY" when set */
    char cainfo[320]; /* https:// with this CA file when set */
} daemon_t;

static inline void harness_sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static inline double harness_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* A fresh temporary directory and database path; the daemon is not started. */
static inline int daemon_init(daemon_t *d, const char *name)
{
    memset(d, 0, sizeof *d);
    d->bin = getenv("SWKDD_BIN") && *getenv("SWKDD_BIN") ? getenv("SWKDD_BIN") : "build/swkdd";
    snprintf(d->dir, sizeof d->dir, "/tmp/swkdd-%s-XXXXXX", name);
    if (!mkdtemp(d->dir))
        return -1;
    snprintf(d->db, sizeof d->db, "%s/swkdd.db", d->dir);
    snprintf(d->log, sizeof d->log, "%s/daemon.log", d->dir);
    snprintf(d->portfile, sizeof d->portfile, "%s/port", d->dir);
    curl_global_init(CURL_GLOBAL_DEFAULT);
    return 0;
}

static inline long http_get_status(daemon_t *d, const char *path);

/* Starts the daemon (on d->port, 0 = any) with extra arguments (NULL-terminated) and
 * waits until /readyz says ready. 0 on success. */
static inline int daemon_start(daemon_t *d, const char *const *extra)
{
    char listen[64];
    snprintf(listen, sizeof listen, "127.0.0.1:%d", d->port);
    const char *argv[64] = {d->bin, "serve", "--listen", listen, "--db", d->db,
                            "--port-file", d->portfile};
    int n = 8;
    if (!d->secure)
        argv[n++] = "--allow-anonymous";
    for (; extra && *extra && n < 62; extra++)
        argv[n++] = *extra;
    argv[n] = NULL;
    unlink(d->portfile);
    pid_t parent = getpid(), pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        /* a test that aborts (a sanitizer report, a crash) takes its daemon with it */
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(127);
        int fd = open(d->log, O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0)
            dup2(fd, 2);
        int null = open("/dev/null", O_WRONLY);
        if (null >= 0)
            dup2(null, 1);
        execv(d->bin, (char *const *)argv);
        _exit(127);
    }
    d->pid = pid;
    for (int i = 0; i < 2400; i++) { /* up to 120 s (sanitizer builds are slow) */
        int status;
        if (waitpid(pid, &status, WNOHANG) == pid) {
            d->pid = 0;
            return -1;
        }
        FILE *f = d->port ? NULL : fopen(d->portfile, "r");
        if (f) {
            if (fscanf(f, "%d", &d->port) != 1)
                d->port = 0;
            fclose(f);
        }
        if (d->port && http_get_status(d, "/readyz") == 200)
            return 0;
        harness_sleep_ms(50);
    }
    return -1;
}

/* SIGTERM and wait; the exit status (or -1 when killed by a signal / not running). */
static inline int daemon_stop(daemon_t *d)
{
    if (!d->pid)
        return -1;
    kill(d->pid, SIGTERM);
    int status = 0;
    waitpid(d->pid, &status, 0);
    d->pid = 0;
    if (!WIFEXITED(status))
        fprintf(stderr, "harness: the daemon was killed by signal %d\n", WTERMSIG(status));
    else if (WEXITSTATUS(status))
        fprintf(stderr, "harness: the daemon exited with status %d\n", WEXITSTATUS(status));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static inline void daemon_kill9(daemon_t *d)
{
    if (!d->pid)
        return;
    kill(d->pid, SIGKILL);
    waitpid(d->pid, NULL, 0);
    d->pid = 0;
}

static inline void daemon_dump_log(const daemon_t *d)
{
    char cmd[400];
    snprintf(cmd, sizeof cmd, "tail -n 30 '%s' >&2", d->log);
    if (system(cmd) != 0)
        fprintf(stderr, "(no daemon log)\n");
}

static inline void daemon_cleanup(daemon_t *d)
{
    if (d->pid)
        daemon_kill9(d);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", d->dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", d->dir);
    curl_global_cleanup();
}

/* ---- HTTP ---- */
typedef struct {
    long status;
    char *body;
    size_t len;
    char content_type[128], retry_after[32], location[256], allow[128], sha[80];
    char www_authenticate[128];
} http_resp;

static inline size_t harness_write(char *p, size_t size, size_t n, void *ctx)
{
    http_resp *r = ctx;
    char *b = realloc(r->body, r->len + size * n + 1);
    if (!b)
        return 0;
    memcpy(b + r->len, p, size * n);
    r->body = b;
    r->len += size * n;
    b[r->len] = 0;
    return size * n;
}

static inline void harness_copy_header(const char *line, size_t n, const char *name, char *out,
                                       size_t size)
{
    size_t k = strlen(name);
    if (n > k + 1 && !strncasecmp(line, name, k) && line[k] == ':') {
        const char *v = line + k + 1;
        while (*v == ' ')
            v++;
        size_t len = n - (size_t)(v - line);
        while (len && (v[len - 1] == '\r' || v[len - 1] == '\n'))
            len--;
        snprintf(out, size, "%.*s", (int)len, v);
    }
}

static inline size_t harness_header(char *p, size_t size, size_t n, void *ctx)
{
    http_resp *r = ctx;
    size_t len = size * n;
    harness_copy_header(p, len, "Content-Type", r->content_type, sizeof r->content_type);
    harness_copy_header(p, len, "Retry-After", r->retry_after, sizeof r->retry_after);
    harness_copy_header(p, len, "Location", r->location, sizeof r->location);
    harness_copy_header(p, len, "Allow", r->allow, sizeof r->allow);
    harness_copy_header(p, len, "X-Content-SHA256", r->sha, sizeof r->sha);
    harness_copy_header(p, len, "WWW-Authenticate", r->www_authenticate, sizeof r->www_authenticate);
    return len;
}

static inline void http_resp_free(http_resp *r)
{
    free(r->body);
    memset(r, 0, sizeof *r);
}

/* One part of a multipart form: a file part when filename is set. */
typedef struct {
    const char *name, *filename, *content_type;
    const void *data;
    size_t size;
} form_part;

static inline CURL *harness_handle(daemon_t *d, const char *method, const char *path,
                                   http_resp *r, struct curl_slist **headers)
{
    CURL *c = curl_easy_init();
    char url[1200];
    snprintf(url, sizeof url, "%s://127.0.0.1:%d%s", d->cainfo[0] ? "https" : "http", d->port, path);
    memset(r, 0, sizeof *r);
    if (d->cainfo[0])
        curl_easy_setopt(c, CURLOPT_CAINFO, d->cainfo);
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, harness_write);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, r);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, harness_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, r);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 300L);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    *headers = curl_slist_append(*headers, "Expect:");
    if (d->key[0]) {
        char auth[160];
        snprintf(auth, sizeof auth, "Authorization: Bearer %s", d->key);
        *headers = curl_slist_append(*headers, auth);
    }
    return c;
}

/* A request with an optional body (content_type NULL = no Content-Type header). */
static inline long http_do(daemon_t *d, const char *method, const char *path,
                           const char *content_type, const void *body, size_t len, http_resp *r)
{
    struct curl_slist *h = NULL;
    CURL *c = harness_handle(d, method, path, r, &h);
    char ct[160];
    if (content_type) {
        snprintf(ct, sizeof ct, "Content-Type: %s", content_type);
        h = curl_slist_append(h, ct);
    } else if (body) {
        h = curl_slist_append(h, "Content-Type:");
    }
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)len);
    }
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
    curl_easy_cleanup(c);
    curl_slist_free_all(h);
    return r->status;
}

static inline long http_form(daemon_t *d, const char *path, const form_part *parts, int n,
                             http_resp *r)
{
    struct curl_slist *h = NULL;
    CURL *c = harness_handle(d, "POST", path, r, &h);
    curl_mime *mime = curl_mime_init(c);
    for (int i = 0; i < n; i++) {
        curl_mimepart *p = curl_mime_addpart(mime);
        curl_mime_name(p, parts[i].name);
        curl_mime_data(p, parts[i].data, parts[i].size);
        if (parts[i].filename)
            curl_mime_filename(p, parts[i].filename);
        if (parts[i].content_type)
            curl_mime_type(p, parts[i].content_type);
    }
    curl_easy_setopt(c, CURLOPT_MIMEPOST, mime);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r->status);
    curl_easy_cleanup(c);
    curl_mime_free(mime);
    curl_slist_free_all(h);
    return r->status;
}

static inline long http_get_status(daemon_t *d, const char *path)
{
    http_resp r;
    long s = http_do(d, "GET", path, NULL, NULL, 0, &r);
    http_resp_free(&r);
    return s;
}

/* The body as JSON (NULL if it is not). */
static inline json_t *resp_json(const http_resp *r)
{
    return r->body ? json_loadb(r->body, r->len, 0, NULL) : NULL;
}

/* GET path: the body as JSON when the status is 200, else NULL. */
static inline json_t *http_get_json(daemon_t *d, const char *path)
{
    http_resp r;
    http_do(d, "GET", path, NULL, NULL, 0, &r);
    json_t *j = r.status == 200 ? resp_json(&r) : NULL;
    http_resp_free(&r);
    return j;
}

/* The "error.code" of an error body, "" if none. */
static inline const char *resp_error_code(const http_resp *r, char *buf, size_t size)
{
    json_t *j = resp_json(r);
    const char *c = json_string_value(json_object_get(json_object_get(j, "error"), "code"));
    snprintf(buf, size, "%s", c ? c : "");
    json_decref(j);
    return buf;
}

/* ---- files ---- */
static inline char *read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc(n > 0 ? (size_t)n : 1);
    if (buf && n > 0 && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    *size = buf ? (size_t)n : 0;
    return buf;
}

/* ---- several requests at once (curl multi) ---- */
typedef struct {
    const char *method, *path, *content_type;
    const void *body;
    size_t len;
} http_req_spec;

static inline void http_many(daemon_t *d, const http_req_spec *req, http_resp *resp, int n)
{
    CURLM *m = curl_multi_init();
    CURL *h[64];
    struct curl_slist *hd[64];
    char ct[64][160];
    for (int i = 0; i < n && i < 64; i++) {
        hd[i] = NULL;
        h[i] = harness_handle(d, req[i].method, req[i].path, &resp[i], &hd[i]);
        snprintf(ct[i], sizeof ct[i], "Content-Type: %s",
                 req[i].content_type ? req[i].content_type : "application/octet-stream");
        hd[i] = curl_slist_append(hd[i], ct[i]);
        if (req[i].body) {
            curl_easy_setopt(h[i], CURLOPT_POSTFIELDS, req[i].body);
            curl_easy_setopt(h[i], CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)req[i].len);
        }
        curl_easy_setopt(h[i], CURLOPT_HTTPHEADER, hd[i]);
        curl_multi_add_handle(m, h[i]);
    }
    int running = 1;
    while (running) {
        curl_multi_perform(m, &running);
        if (running)
            curl_multi_poll(m, NULL, 0, 100, NULL);
    }
    for (int i = 0; i < n && i < 64; i++) {
        curl_easy_getinfo(h[i], CURLINFO_RESPONSE_CODE, &resp[i].status);
        curl_multi_remove_handle(m, h[i]);
        curl_easy_cleanup(h[i]);
        curl_slist_free_all(hd[i]);
    }
    curl_multi_cleanup(m);
}

#endif
