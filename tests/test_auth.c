/*
 * test_auth.c — access control of the real daemon over real HTTP: the 401/403 matrix of
 * every route for no key, a wrong key and each role; revocation (by `swkdd keys revoke`
 * on the file and by the API) seen without a restart; open probes; /metrics closed
 * unless --metrics-public; --allow-anonymous; the start-up refusals off loopback; keys
 * never in the daemon's log; the CLI client's $SWKDD_API_KEY; HTTPS with a self-signed
 * certificate made by openssl. The audit log has its own test (test_audit.c).
 */
#include "auth_helpers.h"
#include "check.h"
#include "raw_client.h"

static daemon_t D;
static char K_ADMIN[128], K_WRITER[128], K_READER[128], K_TEMP[128];
static const char BOGUS[] = "swk_AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA";

enum { OPEN, READER, WRITER, ADMIN };

typedef struct {
    const char *method, *path, *ctype, *body;
    int role;
} route_case;

static const route_case ROUTES[] = {
    {"GET", "/metrics", NULL, NULL, READER},
    {"GET", "/v1/openapi.json", NULL, NULL, READER},
    {"POST", "/v1/skulls", "application/json", "{}", WRITER},
    {"GET", "/v1/skulls", NULL, NULL, READER},
    {"GET", "/v1/skulls/sk_none", NULL, NULL, READER},
    {"PATCH", "/v1/skulls/sk_none", "application/json", "{\"notes\": \"x\"}", WRITER},
    {"DELETE", "/v1/skulls/sk_none", NULL, NULL, ADMIN},
    {"GET", "/v1/skulls/sk_none/mesh", NULL, NULL, READER},
    {"POST", "/v1/search", "application/json", "{\"id\": \"sk_none\"}", READER},
    {"POST", "/v1/compare", "application/json", "{\"a\": \"sk_none\", \"b\": \"sk_none\"}", READER},
    {"POST", "/v1/jobs", "application/gzip", "not gzip", WRITER},
    {"GET", "/v1/jobs", NULL, NULL, WRITER},
    {"GET", "/v1/jobs/job_none", NULL, NULL, WRITER},
    {"DELETE", "/v1/jobs/job_none", NULL, NULL, WRITER},
    {"GET", "/v1/audit", NULL, NULL, ADMIN},
    {"POST", "/v1/keys", "application/json", "{}", ADMIN},
    {"GET", "/v1/keys", NULL, NULL, ADMIN},
    {"DELETE", "/v1/keys/nobody", NULL, NULL, ADMIN},
    {"GET", "/v1/whoami", NULL, NULL, READER},
    {"GET", "/v1/skulls/sk_none/preview", NULL, NULL, READER},
    {"GET", "/v1/skulls/sk_none/thumbnail", NULL, NULL, READER},
    {"POST", "/v1/preview", "application/octet-stream", "not a mesh", READER},
    {"POST", "/v1/estimate", "application/json", "{\"id\": \"sk_none\"}", READER},
    {"GET", "/v1/models/sex", NULL, NULL, READER},
    {"POST", "/v1/models/sex/train", NULL, NULL, WRITER},
};

static const char *code_of(const http_resp *r)
{
    static char buf[64];
    return resp_error_code(r, buf, sizeof buf);
}

static void test_matrix(void)
{
    const char *keys[] = {"", BOGUS, K_READER, K_WRITER, K_ADMIN};
    const int roles[] = {-1, -1, READER, WRITER, ADMIN};
    for (size_t i = 0; i < sizeof ROUTES / sizeof ROUTES[0]; i++) {
        const route_case *c = &ROUTES[i];
        for (int k = 0; k < 5; k++) {
            http_resp r;
            http_as(&D, keys[k], c->method, c->path, c->ctype, c->body,
                    c->body ? strlen(c->body) : 0, &r);
            if (roles[k] < 0) {
                CHECK(r.status == 401 && !strcmp(code_of(&r), "unauthorized") &&
                          !strncmp(r.www_authenticate, "Bearer", 6),
                      "%s %s with %s: %ld [%s] %.200s", c->method, c->path,
                      k ? "a wrong key" : "no key", r.status, r.www_authenticate, r.body ? r.body : "");
                if (k == 1)
                    CHECK(strstr(r.www_authenticate, "invalid_token") != NULL,
                          "a wrong key is an invalid_token: [%s]", r.www_authenticate);
            } else if (roles[k] < c->role) {
                CHECK(r.status == 403 && !strcmp(code_of(&r), "forbidden"),
                      "%s %s as role %d: %ld %.200s", c->method, c->path, roles[k], r.status,
                      r.body ? r.body : "");
            } else {
                CHECK(r.status != 401 && r.status != 403 && r.status > 0 && r.status < 500,
                      "%s %s as role %d is allowed: %ld %.200s", c->method, c->path, roles[k],
                      r.status, r.body ? r.body : "");
            }
            http_resp_free(&r);
        }
    }
    /* malformed Authorization headers */
    const char *bad[] = {"Basic dXNlcjpwYXNz", "Bearer", "Bearer  ", "Bearer a b", "swk_x"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        struct curl_slist *h = NULL;
        http_resp r;
        CURL *c = harness_handle(&D, "GET", "/v1/skulls", &r, &h);
        char line[160];
        snprintf(line, sizeof line, "Authorization: %s", bad[i]);
        h = curl_slist_append(h, line);
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, h);
        if (curl_easy_perform(c) == CURLE_OK)
            curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r.status);
        curl_easy_cleanup(c);
        curl_slist_free_all(h);
        CHECK(r.status == 401, "Authorization: %s -> %ld", bad[i], r.status);
        http_resp_free(&r);
    }
    CHECK(http_get_status(&D, "/healthz") == 200, "/healthz is open");
    CHECK(http_get_status(&D, "/") == 200, "the intranet page is open (it holds no data)");
    CHECK(http_get_status(&D, "/readyz") == 200, "/readyz is open");
}

static long status_as(const char *key, const char *method, const char *path, const char *body)
{
    http_resp r;
    long s = http_as(&D, key, method, path, body ? "application/json" : NULL, body,
                     body ? strlen(body) : 0, &r);
    http_resp_free(&r);
    return s;
}

static void test_revocation(void)
{
    CHECK(status_as(K_TEMP, "GET", "/v1/skulls", NULL) == 200, "the temp key works");
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "'%s' keys revoke --name temp --db '%s'", D.bin, D.db);
    CHECK(run_capture(cmd, NULL) == 0, "keys revoke while the daemon runs");
    CHECK(status_as(K_TEMP, "GET", "/v1/skulls", NULL) == 401,
          "the revoked key is refused at once, without a restart");
    /* through the API: an admin makes a key, it works, the admin revokes it */
    http_resp r;
    const char *body = "{\"name\": \"api-made\", \"role\": \"reader\"}";
    http_as(&D, K_ADMIN, "POST", "/v1/keys", "application/json", body, strlen(body), &r);
    json_t *j = resp_json(&r);
    const char *key = json_string_value(json_object_get(j, "key"));
    CHECK(r.status == 201 && key && !strncmp(key, "swk_", 4), "POST /v1/keys: %ld %.200s", r.status,
          r.body ? r.body : "");
    char made[128] = "";
    snprintf(made, sizeof made, "%s", key ? key : "");
    json_decref(j);
    http_resp_free(&r);
    CHECK(status_as(made, "POST", "/v1/search", "{\"id\": \"sk_none\"}") == 404,
          "the new reader key searches (404: no such id)");
    CHECK(status_as(made, "PATCH", "/v1/skulls/sk_none", "{}") == 403, "a reader may not patch");
    CHECK(status_as(K_ADMIN, "POST", "/v1/keys", body) == 409, "a key name is never reused");
    CHECK(status_as(K_ADMIN, "DELETE", "/v1/keys/api-made", NULL) == 200, "DELETE /v1/keys/NAME");
    CHECK(status_as(made, "GET", "/v1/skulls", NULL) == 401, "revoked through the API");
    json_t *list = get_json_as(&D, K_ADMIN, "/v1/keys");
    size_t i;
    json_t *k;
    int listed = 0, secret_shown = 0;
    json_array_foreach(json_object_get(list, "keys"), i, k) {
        listed += !strcmp(json_string_value(json_object_get(k, "name")) ?: "", "api-made") &&
                  json_is_string(json_object_get(k, "revoked_at"));
        secret_shown += json_object_get(k, "key") != NULL;
    }
    CHECK(listed == 1 && !secret_shown, "GET /v1/keys lists the revoked key, never a secret");
    json_decref(list);
    char *out = NULL;
    snprintf(cmd, sizeof cmd, "'%s' keys list --db '%s'", D.bin, D.db);
    CHECK(run_capture(cmd, &out) == 0 && out && strstr(out, "temp") && !strstr(out, "swk_"),
          "keys list shows names, never keys: %.300s", out ? out : "");
    free(out);
    /* keys never reach the log, though every one of them was used */
    const char *all[] = {K_ADMIN, K_WRITER, K_READER, K_TEMP, made};
    for (int n = 0; n < 5; n++)
        CHECK(!file_contains(D.log, all[n] + 4), "key %d is not in the daemon's log", n);
    CHECK(file_contains(D.log, "\"key\":\"writer\""), "the log names the key that was used");
}

/* A key made elsewhere (a secret file), stored with keys create --key-file. */
static void test_key_file(void)
{
    char path[400], cmd[1400], *out = NULL, key[128] = "";
    snprintf(path, sizeof path, "%s/key.writer.intake", D.dir);
    snprintf(cmd, sizeof cmd, "printf 'swk_%%s\\n' \"$(head -c 38 /dev/urandom | base64 -w0 | "
             "tr '+/' '-_' | cut -c1-51)\" > '%s'", path);
    CHECK(run_capture(cmd, NULL) == 0, "write a key file");
    FILE *f = fopen(path, "r");
    if (f) {
        if (!fgets(key, sizeof key, f))
            key[0] = 0;
        fclose(f);
    }
    key[strcspn(key, "\n")] = 0;
    snprintf(cmd, sizeof cmd, "'%s' keys create --name intake --role writer --db '%s' --key-file '%s'",
             D.bin, D.db, path);
    CHECK(run_capture(cmd, &out) == 0 && out && !strstr(out, key + 4),
          "keys create --key-file stores it without printing it: %.200s", out ? out : "");
    free(out);
    CHECK(run_capture(cmd, &out) == 0 && out && strstr(out, "already"),
          "storing the same key again is a no-op: %.200s", out ? out : "");
    free(out);
    CHECK(status_as(key, "PATCH", "/v1/skulls/sk_none", "{}") == 404,
          "the stored key works, as a writer, without a restart");
    CHECK(status_as(key, "DELETE", "/v1/skulls/sk_none", NULL) == 403, "and only as a writer");
    snprintf(cmd, sizeof cmd, "'%s' keys create --name intake --role admin --db '%s' --key-file '%s'",
             D.bin, D.db, path);
    CHECK(run_capture(cmd, NULL) == 2, "the same name with another role is refused");
}

static void test_cli_client(void)
{
    char cmd[1400], *out = NULL;
    snprintf(cmd, sizeof cmd, "SWKDD_API_KEY= '%s' search '%s/openforge_skull_b.stl' --server "
             "http://127.0.0.1:%d", D.bin, check_data_dir(), D.port);
    CHECK(run_capture(cmd, &out) != 0 && out && strstr(out, "unauthorized"),
          "search --server without a key: %.200s", out ? out : "");
    free(out);
    snprintf(cmd, sizeof cmd, "SWKDD_API_KEY='%s' '%s' search '%s/openforge_skull_b.stl' --server "
             "http://127.0.0.1:%d -k 1", K_READER, D.bin, check_data_dir(), D.port);
    CHECK(run_capture(cmd, &out) == 0, "search --server with $SWKDD_API_KEY: %.300s", out ? out : "");
    free(out);
}

/* The latency a key check adds, for the report (no assertion: timing is for benches). */
static void measure(const char *key, const char *what)
{
    double t0 = harness_now_ms();
    int n = 200, ok = 0;
    for (int i = 0; i < n; i++)
        ok += status_as(key, "GET", "/v1/skulls?limit=1", NULL) == 200;
    printf("  %s: %.3f ms per GET /v1/skulls?limit=1 (%d of %d ok)\n", what,
           (harness_now_ms() - t0) / n, ok, n);
}

static int restart(const char *const *extra)
{
    CHECK(daemon_stop(&D) == 0, "the daemon stops cleanly");
    D.port = 0;
    return daemon_start(&D, extra);
}

static void test_modes(void)
{
    measure(K_READER, "with a key");
    const char *pub[] = {"--metrics-public", NULL};
    CHECK(http_get_status(&D, "/metrics") == 401, "/metrics needs a key by default");
    CHECK(restart(pub) == 0, "restart with --metrics-public");
    CHECK(http_get_status(&D, "/metrics") == 200, "--metrics-public opens /metrics");
    CHECK(http_get_status(&D, "/v1/skulls") == 401, "... and nothing else");
    D.secure = 0; /* the harness adds --allow-anonymous */
    CHECK(restart(NULL) == 0, "restart with --allow-anonymous");
    CHECK(status_as("", "GET", "/v1/skulls", NULL) == 200, "anonymous reads on loopback");
    CHECK(status_as("", "DELETE", "/v1/skulls/sk_none", NULL) == 404, "anonymous is admin");
    CHECK(status_as(BOGUS, "GET", "/v1/skulls", NULL) == 401, "a wrong key is still refused");
    CHECK(status_as(K_READER, "DELETE", "/v1/skulls/sk_none", NULL) == 403,
          "a key given is checked even with --allow-anonymous");
    measure("", "anonymous");
    D.secure = 1;
    CHECK(daemon_stop(&D) == 0, "the daemon stops cleanly");
}

/* `swkdd serve` with these arguments must refuse to start, saying `why`. */
static void refuses(const char *db, const char *args, const char *why)
{
    char cmd[1400], *out = NULL;
    snprintf(cmd, sizeof cmd, "timeout 60 '%s' serve --db '%s' %s", D.bin, db, args);
    int rc = run_capture(cmd, &out);
    CHECK(rc != 0 && rc != 124 && out && strstr(out, why), "serve %s: exit %d: %.300s", args, rc,
          out ? out : "");
    free(out);
}

static void test_startup_rules(void)
{
    char empty[400];
    snprintf(empty, sizeof empty, "%s/empty.db", D.dir);
    refuses(empty, "--listen 0.0.0.0:0", "without API keys");
    refuses(D.db, "--listen 0.0.0.0:0 --allow-anonymous", "--allow-anonymous");
    refuses(D.db, "--tls-cert /nonexistent.pem", "both --tls-cert and --tls-key");
    refuses(D.db, "--listen 127.0.0.1:0 --tls-cert /nonexistent.pem --tls-key /nonexistent.pem",
            "cannot read");
    const char *wide[] = {"--listen", "0.0.0.0:0", NULL};
    D.port = 0;
    CHECK(daemon_start(&D, wide) == 0, "off loopback with keys, the daemon starts");
    CHECK(status_as(K_READER, "GET", "/v1/skulls", NULL) == 200, "and serves keys");
    CHECK(file_contains(D.log, "without TLS"), "and warns about clear text");
    CHECK(daemon_stop(&D) == 0, "the daemon stops cleanly");
}

/* Defect: a 401 to an upload was sometimes sent before the body was read and the
 * connection closed with the client's data unread, so the client saw a reset instead
 * of the answer. A client that writes the whole 750 kB body first (as Python's
 * http.client does) and only then reads must read the JSON 401, every time. */
static void test_early_refusal(void)
{
    size_t n;
    char path[600], *body;
    snprintf(path, sizeof path, "%s/openforge_skull_c.stl", check_data_dir());
    if (!(body = read_file(path, &n))) {
        CHECK(0, "read %s", path);
        return;
    }
    int read_ok = 0;
    for (int i = 0; i < 20; i++) {
        char head[256], resp[4096];
        int k = snprintf(head, sizeof head, "POST /v1/skulls HTTP/1.1\r\nHost: x\r\n"
                         "Content-Type: model/stl\r\nContent-Length: %zu\r\n\r\n", n);
        int fd = raw_connect(D.port, NULL);
        int sent = fd >= 0 && raw_send(fd, head, (size_t)k) == 0 && raw_send(fd, body, n) == 0;
        resp[0] = 0;
        if (fd >= 0)
            raw_closed(fd, 5000, resp, sizeof resp);
        if (fd >= 0)
            close(fd);
        const char *json = strstr(resp, "\r\n\r\n");
        json_t *j = json ? json_loads(json + 4, 0, NULL) : NULL;
        const char *code = json_string_value(json_object_get(json_object_get(j, "error"), "code"));
        read_ok += sent && !strncmp(resp, "HTTP/1.1 401", 12) && code && !strcmp(code, "unauthorized");
        json_decref(j);
    }
    CHECK(read_ok == 20, "a 750 kB upload without a key, sent whole before reading: the JSON "
          "401 read %d times of 20", read_ok);
    free(body);
}

/* openssl s_client with one protocol version; 1 when a cipher was negotiated. */
static int tls_handshake(int port, const char *version, const char *cipher)
{
    char cmd[400], *out = NULL;
    snprintf(cmd, sizeof cmd, "echo | timeout 10 openssl s_client -connect 127.0.0.1:%d %s "
             "-cipher '%s' 2>&1", port, version, cipher);
    run_capture(cmd, &out);
    int ok = out && strstr(out, "Cipher is ") && !strstr(out, "Cipher is (NONE)");
    free(out);
    return ok;
}

/* Defect: TLS 1.0 and 1.1 were accepted, and CBC ciphers with SHA-1. */
static void test_tls_versions(void)
{
    CHECK(!tls_handshake(D.port, "-tls1", "ALL:@SECLEVEL=0"), "TLS 1.0 is refused");
    CHECK(!tls_handshake(D.port, "-tls1_1", "ALL:@SECLEVEL=0"), "TLS 1.1 is refused");
    CHECK(!tls_handshake(D.port, "-tls1_2", "ECDHE-ECDSA-AES256-SHA:@SECLEVEL=0"),
          "TLS 1.2 with a CBC/SHA-1 cipher is refused");
    CHECK(tls_handshake(D.port, "-tls1_2", "ALL"), "TLS 1.2 is accepted");
    CHECK(tls_handshake(D.port, "-tls1_3", "ALL"), "TLS 1.3 is accepted");
}

static void test_tls(void)
{
    char cert[300], key[300], cmd[1400], *out = NULL;
    snprintf(cert, sizeof cert, "%s/cert.pem", D.dir);
    snprintf(key, sizeof key, "%s/key.pem", D.dir);
    snprintf(cmd, sizeof cmd, "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 "
             "-nodes -keyout '%s' -out '%s' -days 2 -subj /CN=localhost -addext "
             "subjectAltName=IP:127.0.0.1,DNS:localhost", key, cert);
    int rc = run_capture(cmd, &out);
    CHECK(rc == 0, "openssl makes a self-signed certificate: %.300s", out ? out : "");
    free(out);
    if (rc)
        return;
    const char *tls[] = {"--tls-cert", cert, "--tls-key", key, NULL};
    snprintf(D.cainfo, sizeof D.cainfo, "%s", cert);
    D.port = 0;
    CHECK(daemon_start(&D, tls) == 0, "the daemon starts with HTTPS");
    CHECK(status_as(K_READER, "GET", "/v1/skulls", NULL) == 200, "HTTPS round trip with a key");
    CHECK(status_as("", "GET", "/v1/skulls", NULL) == 401, "HTTPS without a key: 401");
    test_tls_versions();
    D.cainfo[0] = 0;
    CHECK(status_as(K_READER, "GET", "/v1/skulls", NULL) == 0, "plain HTTP to the HTTPS port fails");
    snprintf(D.cainfo, sizeof D.cainfo, "%s", cert);
    snprintf(cmd, sizeof cmd, "SWKDD_CA_CERT='%s' SWKDD_API_KEY='%s' '%s' search "
             "'%s/openforge_skull_b.stl' --server https://127.0.0.1:%d -k 1", cert, K_READER,
             D.bin, check_data_dir(), D.port);
    CHECK(run_capture(cmd, &out) == 0, "the CLI client over HTTPS: %.300s", out ? out : "");
    free(out);
    CHECK(daemon_stop(&D) == 0, "the HTTPS daemon stops cleanly");
    D.cainfo[0] = 0;
    refuses(D.db, "--listen 127.0.0.1:0 --tls-cert /etc/hostname --tls-key /etc/hostname", "HTTPS");
    snprintf(cmd, sizeof cmd, "--listen 127.0.0.1:0 --tls-cert '%s' --tls-key '%s' "
             "--tls-priorities 'NORMAL:+NO-SUCH-THING'", cert, key);
    refuses(D.db, cmd, "--tls-priorities"); /* the string is used, and a bad one is named */
}

int main(void)
{
    if (daemon_init(&D, "auth") < 0) {
        fprintf(stderr, "cannot make a temporary directory\n");
        return 1;
    }
    CHECK(key_create(&D, D.db, "admin", "admin", K_ADMIN) == 0, "keys create admin");
    CHECK(key_create(&D, D.db, "writer", "writer", K_WRITER) == 0, "keys create writer");
    CHECK(key_create(&D, D.db, "reader", "reader", K_READER) == 0, "keys create reader");
    CHECK(key_create(&D, D.db, "temp", "reader", K_TEMP) == 0, "keys create temp");
    D.secure = 1;
    const char *args[] = {NULL};
    if (daemon_start(&D, args) != 0) {
        CHECK(0, "daemon starts (%s)", D.bin);
        daemon_dump_log(&D);
        daemon_cleanup(&D);
        return check_report("test_auth");
    }
    test_matrix();
    test_early_refusal();
    test_revocation();
    test_key_file();
    test_cli_client();
    test_modes();
    test_startup_rules();
    test_tls();
    if (check_failed)
        daemon_dump_log(&D);
    daemon_cleanup(&D);
    return check_report("test_auth");
}
