/*
 * fuzz_http_request.c — libFuzzer target: whole HTTP requests through the daemon's real
 * routing, limits and handlers, in-process (http_offline_handle), against a real SQLite
 * database in a temporary directory, with the compute pool and the bulk-job runner
 * running.
 *
 * The input is a request as it goes over the wire: "METHOD URL [VERSION]", header lines
 * "Name: value", an empty line, the body (LF or CRLF). "{ID}" in the URL or body stands
 * for a record that exists (it is enrolled again when an input deletes it), so the
 * routes with an id are reachable; "{ADMIN}" and "{READER}" anywhere stand for valid API
 * keys of those roles (made again when an input revokes them): access control is on, as
 * in production, so a request without a key meets the 401. Content-Length is set to the
 * body's size and Transfer-Encoding dropped, as libmicrohttpd would hand a complete
 * request to us.
 *
 * Properties, beyond no crash / sanitizer report / leak / hang:
 *   - the status is 2xx-4xx, or 503 / 507 (back-pressure, disk): never a 500 or
 *     another 5xx, whatever the input;
 *   - a JSON response parses, an error response has error.code and error.message, and
 *     every skull record in a response is whole (its mesh object and times are there);
 *   - 204 has an empty body.
 */
#include "fuzz_assert.h"

#include <ftw.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "../tests/support/meshgen.h"
#include "apperr.h"
#include "auth.h"
#include "internal.h"
#include "jobs.h"
#include "limit_detail.h"
#include "server.h"

#define FUZZ_MAX_HEADERS 300

typedef struct {
    server s;
    char dir[64], db[128];
    char id[SKULL_ID_SIZE]; /* what {ID} stands for */
    char admin[API_KEY_SIZE], reader[API_KEY_SIZE]; /* {ADMIN}, {READER} */
    char auth_admin[API_KEY_SIZE + 16];
    int keys_made;
    char *descriptor;       /* its describe --json object, to enrol it again */
    int up;
} fuzz_http_state;

static fuzz_http_state FH; /* libFuzzer's entry point takes no context */

static int fh_ready(void *ctx)
{
    return atomic_load(&((server *)ctx)->ready);
}

static json_t *fh_error_detail(void *ctx, const swkdd_error *e)
{
    return limit_detail(&((server *)ctx)->cfg, e);
}

static int fh_send(const char *method, const char *url, const char *ctype, const void *body,
                   size_t size, http_answer *a)
{
    char len[32];
    snprintf(len, sizeof len, "%zu", size);
    http_field h[3] = {{"Authorization", FH.auth_admin}, {"Content-Type", ctype},
                       {"Content-Length", len}};
    return http_offline_handle(FH.s.http, method, url, h, ctype ? 3 : 1, body, size, a);
}

/* The id of a 201 or 409 answer. */
static int fh_take_id(const http_answer *a)
{
    json_t *j = json_loads(a->body ? a->body : "", 0, NULL);
    const char *id = json_string_value(json_object_get(j, "id"));
    if (!id)
        id = json_string_value(json_object_get(json_object_get(json_object_get(j, "error"), "detail"), "id"));
    if (id)
        snprintf(FH.id, sizeof FH.id, "%s", id);
    json_decref(j);
    return id ? 0 : -1;
}

static int fh_key_valid(store_conn *c, void *ctx, swkdd_error *e)
{
    api_key_info info;
    return apikey_verify(c, ctx, &info, e);
}

/* One key of this role, made directly in the database (names are never reused). */
static int fh_make_key(int role, char key[API_KEY_SIZE])
{
    store *st = registry_store(FH.s.reg);
    store_conn *w = store_writer_lock(st);
    swkdd_error e = {0};
    char name[48];
    api_key_info info;
    snprintf(name, sizeof name, "fuzz-%s-%d", api_role_name(role), FH.keys_made++);
    int rc = store_begin(w, &e);
    if (rc == 0)
        rc = apikey_create(w, name, role, key, &info, &e);
    if (rc == 0)
        rc = store_commit(w, &e);
    if (rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    return rc;
}

/* Both keys valid again (an input may have revoked them through /v1/keys). */
static int fh_ensure_keys(void)
{
    swkdd_error e = {0};
    if (registry_read(FH.s.reg, fh_key_valid, FH.admin, &e) != 1 &&
        fh_make_key(ROLE_ADMIN, FH.admin) < 0)
        return -1;
    if (registry_read(FH.s.reg, fh_key_valid, FH.reader, &e) != 1 &&
        fh_make_key(ROLE_READER, FH.reader) < 0)
        return -1;
    snprintf(FH.auth_admin, sizeof FH.auth_admin, "Bearer %s", FH.admin);
    return 0;
}

/* A small sphere enrolled from its mesh; its descriptor kept for re-enrolment. */
static int fh_seed_record(void)
{
    swkdd_mesh *m = meshgen_icosphere(2);
    char *obj = NULL;
    size_t n = 0;
    swkdd_mesh_write(m, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &obj, &n, NULL);
    swkdd_mesh_free(m);
    http_answer a;
    int rc = fh_send("POST", "/v1/skulls?label=seed&tags=fuzz", "model/obj", obj, n, &a);
    free(obj);
    if (rc < 0 || (a.status != 201 && a.status != 409) || fh_take_id(&a) < 0) {
        fprintf(stderr, "fuzz_http_request: cannot enrol the seed record: %d %s\n", a.status,
                a.body ? a.body : "");
        http_answer_free(&a);
        return -1;
    }
    http_answer_free(&a);
    char url[96];
    snprintf(url, sizeof url, "/v1/skulls/%s", FH.id);
    if (fh_send("GET", url, NULL, NULL, 0, &a) < 0)
        return -1;
    json_t *j = json_loads(a.body, 0, NULL);
    FH.descriptor = json_dumps(json_object_get(j, "descriptor"), JSON_COMPACT);
    json_decref(j);
    http_answer_free(&a);
    return FH.descriptor ? 0 : -1;
}

/* After an input deleted the {ID} record: enrol its descriptor again. */
static void fh_restore_record(void)
{
    char url[96];
    http_answer a;
    snprintf(url, sizeof url, "/v1/skulls/%s", FH.id);
    if (fh_send("GET", url, NULL, NULL, 0, &a) < 0)
        return;
    int gone = a.status == 404;
    http_answer_free(&a);
    if (gone && fh_send("POST", "/v1/skulls", "application/json", FH.descriptor,
                        strlen(FH.descriptor), &a) == 0) {
        fh_take_id(&a);
        http_answer_free(&a);
    }
}

static int fh_rm(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    return remove(path);
}

static void fuzz_http_teardown(void)
{
    if (!FH.up)
        return;
    FH.up = 0;
    atomic_store(&FH.s.stopping, 1);
    jobs_stop(FH.s.jobs);
    pool_free(FH.s.pool);
    http_stop(FH.s.http);
    registry_close(FH.s.reg);
    metrics_free(FH.s.metrics);
    logger_free(FH.s.log);
    free(FH.descriptor);
    nftw(FH.dir, fh_rm, 8, FTW_DEPTH | FTW_PHYS);
}

/* The daemon, minus the socket: as cmd_serve starts it, with small limits. */
static int fuzz_http_setup(void)
{
    if (FH.up)
        return 0;
    server *s = &FH.s;
    memset(&FH, 0, sizeof FH);
    snprintf(FH.dir, sizeof FH.dir, "/tmp/swkdd-fuzz-http-XXXXXX");
    if (!mkdtemp(FH.dir))
        return -1;
    snprintf(FH.db, sizeof FH.db, "%s/swkdd.db", FH.dir);
    server_config_init(&s->cfg);
    snprintf(s->cfg.db, sizeof s->cfg.db, "%s", FH.db);
    s->cfg.workers = 1;
    s->cfg.queue = 4;
    s->cfg.max_upload = (size_t)48 << 10; /* below -max_len, so 413 is reachable */
    s->cfg.limits.max_vertices = 4000;    /* descriptors stay fast */
    s->cfg.limits.max_faces = 8000;
    s->cfg.archive_max_entries = 8;
    s->cfg.archive_max_bytes = (size_t)1 << 20;
    s->cfg.max_k = 50;
    s->cfg.allow_anonymous = 0; /* keys required, as in production */
    s->cfg.audit_sync = 1;      /* audit rows written in the request (no queue thread) */
    s->cfg.json.max_depth = 12;
    s->cfg.json.max_string = 4096;
    swkdd_error e = {0};
    int nroutes;
    const http_route *routes = server_routes(&nroutes);
    s->log = logger_new(LOG_ERROR, 0);
    s->metrics = metrics_new(nroutes + 1);
    s->pool = pool_new(1, s->cfg.queue, &e);
    s->reg = s->pool ? registry_open(FH.db, STORE_CREATE, NULL, &e) : NULL;
    http_options o = {.host = "offline", .threads = 1, .max_body = s->cfg.max_upload,
                      .routes = routes, .nroutes = nroutes, .ctx = s, .is_ready = fh_ready,
                      .metrics = s->metrics, .log = s->log, .max_header_bytes = 8192,
                      .max_headers = 64, .error_detail = fh_error_detail,
                      .authorize = auth_authorize, .answering = auth_answering};
    if (!s->log || !s->metrics || !s->reg || !(s->http = http_offline_start(&o, &e)) ||
        registry_load(s->reg, &e) < 0) {
        fprintf(stderr, "fuzz_http_request: setup failed: %s\n", e.text);
        return -1;
    }
    atomic_store(&s->ready, 1);
    s->jobs = jobs_start(s, &e);
    FH.up = 1;
    atexit(fuzz_http_teardown);
    return fh_ensure_keys() < 0 ? -1 : fh_seed_record();
}

/* ---- one input ---- */

/* Copies the next line (without CR/LF) into a fresh string; NULL at the end. */
static char *fh_line(const char **p, const char *end)
{
    if (*p >= end)
        return NULL;
    const char *nl = memchr(*p, '\n', (size_t)(end - *p));
    const char *stop = nl ? nl : end;
    size_t n = (size_t)(stop - *p);
    if (n && (*p)[n - 1] == '\r')
        n--;
    char *s = strndup(*p, n);
    *p = nl ? nl + 1 : end;
    return s;
}

/* A copy of text[0..n) with "{ID}", "{ADMIN}" and "{READER}" replaced. */
static char *fh_substitute(const char *text, size_t n, size_t *out_n)
{
    const char *token[3] = {"{ID}", "{ADMIN}", "{READER}"}, *value[3] = {FH.id, FH.admin, FH.reader};
    size_t cap = n + 1, len = 0;
    for (size_t i = 0; i < n; i++)
        if (text[i] == '{')
            cap += API_KEY_SIZE; /* room for any replacement */
    char *out = malloc(cap);
    if (!out)
        return NULL;
    for (size_t i = 0; i < n;) {
        int t = 3;
        if (text[i] == '{')
            for (t = 0; t < 3; t++)
                if (i + strlen(token[t]) <= n && !memcmp(text + i, token[t], strlen(token[t])))
                    break;
        if (t < 3) {
            memcpy(out + len, value[t], strlen(value[t]));
            len += strlen(value[t]);
            i += strlen(token[t]);
        } else {
            out[len++] = text[i++];
        }
    }
    out[len] = 0;
    *out_n = len;
    return out;
}

static void fh_check_answer(const http_answer *a, const char *method, const char *url)
{
    FUZZ_ASSERT(a->status >= 200 && a->status < 600, "status %d", a->status);
    FUZZ_ASSERT(a->status < 500 || a->status == 503 || a->status == 507,
                "%s %.200s answered %d: %.300s", method, url, a->status, a->body ? a->body : "");
    if (a->status == 204)
        FUZZ_ASSERT(a->size == 0, "204 with a body");
    if (strcmp(a->content_type, "application/json"))
        return;
    json_error_t je;
    json_t *j = json_loadb(a->body, a->size, 0, &je);
    FUZZ_ASSERT(j != NULL, "the JSON response does not parse: %s", je.text);
    /* a record is whole: text that cannot be JSON would make json_pack drop its parts */
    json_t *records = json_object_get(j, "skulls");
    if (j && a->status < 300 && !json_is_array(records) &&
        !strncmp(json_string_value(json_object_get(j, "id")) ?: "", "sk_", 3)) {
        records = json_array();
        json_array_append(records, j);
    } else {
        json_incref(records);
    }
    size_t i;
    json_t *rec;
    json_array_foreach(records, i, rec)
        FUZZ_ASSERT(json_is_object(json_object_get(rec, "mesh")) &&
                        json_is_string(json_object_get(rec, "created_at")),
                    "a record without its mesh or times: %.300s", a->body);
    json_decref(records);
    if (j && a->status >= 400) {
        json_t *err = json_object_get(j, "error");
        FUZZ_ASSERT(json_is_string(json_object_get(err, "code")) &&
                        json_is_string(json_object_get(err, "message")),
                    "error body without code/message: %.300s", a->body);
    }
    json_decref(j);
}

int fuzz_http_request(const uint8_t *data, size_t size)
{
    if (fuzz_http_setup() < 0)
        abort();
    const char *p = (const char *)data, *end = p + size;
    char *line = fh_line(&p, end);
    char *method = line ? strtok(line, " ") : NULL;
    char *target = method ? strtok(NULL, " ") : NULL;
    if (!method || !target || target[0] != '/' || strlen(method) > 15) {
        free(line);
        return 0; /* libmicrohttpd answers a broken request line itself */
    }
    char *lines[FUZZ_MAX_HEADERS];
    http_field h[FUZZ_MAX_HEADERS + 1];
    int nh = 0, nl = 0, bad = 0;
    char *hl;
    while (!bad && (hl = fh_line(&p, end)) != NULL) {
        if (!*hl) {
            free(hl);
            break;
        }
        char *colon = strchr(hl, ':');
        if (!colon || colon == hl || nl == FUZZ_MAX_HEADERS) {
            bad = 1; /* libmicrohttpd refuses a header line without a name */
            free(hl);
            break;
        }
        size_t subst_n;
        char *sub = fh_substitute(hl, strlen(hl), &subst_n);
        free(hl);
        if (!sub || !(colon = strchr(hl = sub, ':'))) {
            free(sub);
            bad = 1;
            break;
        }
        lines[nl++] = hl;
        *colon = 0;
        char *v = colon + 1;
        while (*v == ' ' || *v == '\t')
            v++;
        if (!strcasecmp(hl, "Content-Length") || !strcasecmp(hl, "Transfer-Encoding"))
            continue;
        h[nh++] = (http_field){hl, v};
    }
    size_t url_n, body_n = 0;
    char *url = bad ? NULL : fh_substitute(target, strlen(target), &url_n);
    char *body = url ? fh_substitute(p, (size_t)(end - p), &body_n) : NULL;
    char cl[32];
    snprintf(cl, sizeof cl, "%zu", body_n);
    if (body_n)
        h[nh++] = (http_field){"Content-Length", cl};
    http_answer a;
    if (body && http_offline_handle(FH.s.http, method, url, h, nh, body, body_n, &a) == 0) {
        if (getenv("FUZZ_TRACE")) /* what a corpus does: FUZZ_TRACE=1 */
            fprintf(stderr, "%d %s %.100s %.160s\n", a.status, method, url, a.body ? a.body : "");
        fh_check_answer(&a, method, url);
        http_answer_free(&a);
        if (!strcmp(method, "DELETE"))
            fh_restore_record();
        if (!strncmp(url, "/v1/keys", 8) && fh_ensure_keys() < 0)
            abort();
    }
    free(body);
    free(url);
    for (int i = 0; i < nl; i++)
        free(lines[i]);
    free(line);
    return 0;
}

#ifndef FUZZ_REPLAY
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_http_request(data, size);
}
#endif
