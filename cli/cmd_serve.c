/*
 * cmd_serve.c — `swkdd serve`: the similarity search daemon's start-up and shutdown.
 *
 * Order matters. Signals are blocked before any thread exists, so only the main thread
 * (in sigwait) ever sees SIGTERM/SIGINT. HTTP starts before the index is loaded so that
 * /healthz answers and /readyz says "loading" during a long start; the /v1 routes answer
 * 503 until the index is in. Shutdown: stop accepting (new requests on open connections
 * get 503), wait for every request in progress, let the bulk-job runner finish the
 * entries in flight, stop HTTP, stop the pool, checkpoint the WAL and close.
 */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "apperr.h"
#include "audit_queue.h"
#include "auth.h"
#include "commands.h"
#include "dblock.h"
#include "estimator.h"
#include "enrol_import.h"
#include "jobs.h"
#include "limit_detail.h"
#include "options.h"
#include "server.h"
#include "threads.h"
#include "verification_score.h"

#define DRAIN_SECONDS 60

/* The usage text; usage() fills in the defaults from server_config_init, the one place
 * that states them. */
static const char USAGE_FORMAT[] =
    "usage: swkdd serve [options]\n"
    "  --listen HOST:PORT      address to listen on (default %s:%d; port 0 = any)\n"
    "  --db PATH               SQLite database (default %s, created if missing)\n"
    "  --workers N             descriptor worker threads (default: CPU count)\n"
    "  --queue N               requests waiting for a worker before 503 (default 4 x workers)\n"
    "  --http-threads N        HTTP threads (default: CPU count, at least 2)\n"
    "  --max-upload-mb N       largest request body (default %zu)\n"
    "  --max-vertices-read N   largest mesh accepted, vertex records (default %zu)\n"
    "  --max-faces-read N      largest mesh accepted, triangles (default %zu)\n"
    "  --archive-max-entries N bulk job archive entries (default %zu)\n"
    "  --archive-max-mb N      bulk job archive, uncompressed total (default %zu)\n"
    "  --verify-sample R       share of a job's imported descriptors (<sha256>.json entries\n"
    "                          beside their meshes) described again, at least one\n"
    "                          (default %g)\n"
    "  --connection-limit N    simultaneous connections (default %u)\n"
    "  --connection-timeout S  idle connection timeout in seconds (default %u)\n"
    "  --per-ip-connection-limit N  simultaneous connections from one address (default %u, 0 = none)\n"
    "  --request-timeout S     headers within S seconds, the body (and the response) within S\n"
    "                          plus its size at --min-upload-rate-kb, or the connection is\n"
    "                          dropped (default %u)\n"
    "  --min-upload-rate-kb N  slowest accepted body or response, KB per second (default %zu)\n"
    "  --header-timeout S      the request line and header fields within S seconds of the\n"
    "                          connection's start or the previous answer (default %u)\n"
    "  --body-budget-mb N      request bodies held at once, all connections together; an\n"
    "                          upload beyond it gets 503 with Retry-After (default %zu)\n"
    "  --json-max-kb N         largest application/json request body (default %zu)\n"
    "  --max-header-kb N       request line + header fields (default %zu)\n"
    "  --max-headers N         header fields per request (default %u)\n"
    "  --json-max-depth N      nesting of any JSON body (default %d)\n"
    "  --json-max-string-kb N  longest string in any JSON body (default %zu)\n"
    "  --max-k N               largest k a search may ask for (default %d)\n"
    "  --port-file PATH        write the bound port there once listening\n"
    "  --log-level L           debug, info, warn, error (default info)\n"
    "  --quiet                 no per-request log lines\n"
    "  --allow-anonymous       /v1 routes without an API key (loopback only)\n"
    "  --metrics-public        /metrics without an API key\n"
    "  --estimate-min-per-class N  labelled records of each class a sex (or population)\n"
    "                          model needs (default %d)\n"
    "  --open-set-calibration FILE  the thresholds of the open-set decision on verified\n"
    "                          searches (default: the table built in, %s)\n"
    "  --audit-sync            write a read's audit row before answering it (default:\n"
    "                          batched just after; changes are always audited in their\n"
    "                          own transaction)\n"
    "  --tls-cert FILE         serve HTTPS with this PEM certificate (chain) ...\n"
    "  --tls-key FILE          ... and this PEM private key\n"
    "  --tls-priorities S      GnuTLS priority string (default: TLS 1.2 and 1.3 only, AEAD\n"
    "                          ciphers with ECDHE key exchange)\n"
    "  --trusted-proxy ADDR    a reverse proxy (IPv4/IPv6 address or ADDR/BITS; repeatable\n"
    "                          or a comma list): for requests from it the client is the\n"
    "                          rightmost X-Forwarded-For entry that is not a trusted proxy,\n"
    "                          audited with the proxy; the header is ignored from any other\n"
    "                          peer, and a malformed one (not bare addresses, over 1 KB or 16\n"
    "                          hops) leaves the proxy as the client. Connection limits still\n"
    "                          count the TCP peer\n"
    "Access: every /v1 route needs \"Authorization: Bearer KEY\" (swkdd keys create) unless\n"
    "--allow-anonymous, which only a loopback --listen accepts; off loopback the database must\n"
    "hold a key. /healthz and /readyz are always open.\n";


static const char *usage(void)
{
    /* filled once, at start-up, before any thread; room for the longest host and path */
    static char text[sizeof USAGE_FORMAT + sizeof ((server_config *)0)->host + PATH_MAX + 480];
    if (!text[0]) {
        server_config d;
        server_config_init(&d);
        snprintf(text, sizeof text, USAGE_FORMAT, d.host, d.port, d.db, d.max_upload >> 20,
                 d.limits.max_vertices, d.limits.max_faces, d.archive_max_entries,
                 d.archive_max_bytes >> 20, d.verify_sample, d.connection_limit, d.connection_timeout_s,
                 d.per_ip_connection_limit, d.request_timeout_s, d.min_upload_rate >> 10,
                 d.header_timeout_s, d.body_budget >> 20, d.max_json_body >> 10,
                 d.max_header_bytes >> 10, d.max_headers, d.json.max_depth,
                 d.json.max_string >> 10, d.max_k, d.estimate_min_per_class,
                 OPEN_SET_EMBEDDED_PATH);
    }
    return text;
}

void server_config_init(server_config *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->host, sizeof c->host, "127.0.0.1");
    c->port = 8080;
    snprintf(c->db, sizeof c->db, "./var/swkdd.db");
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    c->workers = n > 0 ? (int)n : 2;
    c->queue = 4 * c->workers;
    c->http_threads = c->workers < 2 ? 2 : c->workers;
    c->max_upload = (size_t)256 << 20;
    c->connection_limit = 1024;
    c->connection_timeout_s = 60;
    c->max_k = 1000;
    c->estimate_min_per_class = 20;
    c->log_requests = 1;
    c->level = LOG_INFO;
    c->archive_max_entries = 10000;
    c->archive_max_bytes = (size_t)4096 << 20;
    c->verify_sample = ENROL_IMPORT_SAMPLE;
    swkdd_read_limits_init(&c->limits);
    json_limits_init(&c->json);
    c->max_header_bytes = (size_t)16 << 10;
    c->max_headers = 100;
    c->per_ip_connection_limit = 64;
    c->request_timeout_s = 60;
    c->min_upload_rate = (size_t)64 << 10;
    c->header_timeout_s = 5;
    c->body_budget = (size_t)1024 << 20;
    c->max_json_body = (size_t)256 << 10;
    snprintf(c->tls_priorities, sizeof c->tls_priorities, "%s", HTTP_DEFAULT_TLS_PRIORITIES);
}

/* "host:port", "[v6]:port" or ":port". */
static int parse_listen(const char *s, server_config *c)
{
    const char *colon = strrchr(s, ':');
    if (!colon)
        return -1;
    char *end;
    long port = strtol(colon + 1, &end, 10);
    if (end == colon + 1 || *end || port < 0 || port > 65535)
        return -1;
    size_t n = (size_t)(colon - s);
    if (n >= 2 && s[0] == '[' && s[n - 1] == ']') {
        s++;
        n -= 2;
    }
    if (n >= sizeof c->host)
        return -1;
    if (n)
        snprintf(c->host, sizeof c->host, "%.*s", (int)n, s);
    c->port = (int)port;
    return 0;
}

static const cli_option *option_named(const cli_option *opts, const char *name, size_t len)
{
    for (const cli_option *o = opts; o->name; o++)
        if (strlen(o->name) == len && !strncmp(o->name, name, len))
            return o;
    return NULL;
}

/* Every --trusted-proxy value, after cli_parse accepted argv (it keeps only the last of a
 * repeated option): the values of the other options are skipped as cli_parse takes them. */
static int trusted_proxies(int argc, char **argv, const cli_option *opts, server_config *c)
{
    for (int i = 1; i < argc && strcmp(argv[i], "--"); i++) {
        if (strncmp(argv[i], "--", 2))
            continue;
        const char *name = argv[i] + 2, *eq = strchr(name, '=');
        const cli_option *o = option_named(opts, name, eq ? (size_t)(eq - name) : strlen(name));
        if (!o || o->kind == OPT_FLAG)
            continue;
        const char *value = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : "");
        char bad[128];
        if (!strcmp(o->name, "trusted-proxy") &&
            http_trusted_parse(&c->trusted_proxies, value, bad, sizeof bad) < 0) {
            fprintf(stderr, "swkdd serve: --trusted-proxy '%.200s': %s\n%s", value,
                    c->trusted_proxies.n == HTTP_TRUSTED_MAX ? "more than 32 proxies" : bad, usage());
            return EXIT_USAGE;
        }
    }
    return 0;
}

/* The options that name files or hold strings, copied into the configuration's buffers,
 * each checked for its length. */
static int apply_paths(server_config *c, const char *tls_cert, const char *tls_key,
                       const char *tls_priorities, const char *db, const char *open_set,
                       const char *port_file)
{
    if (!tls_cert != !tls_key) {
        fprintf(stderr, "swkdd serve: HTTPS needs both --tls-cert and --tls-key\n%s", usage());
        return EXIT_USAGE;
    }
    if (tls_cert) {
        snprintf(c->tls_cert, sizeof c->tls_cert, "%s", tls_cert);
        snprintf(c->tls_key, sizeof c->tls_key, "%s", tls_key);
    }
    if (tls_priorities && strlen(tls_priorities) >= sizeof c->tls_priorities) {
        fprintf(stderr, "swkdd serve: --tls-priorities is longer than %zu bytes\n%s",
                sizeof c->tls_priorities - 1, usage());
        return EXIT_USAGE;
    }
    if (tls_priorities)
        snprintf(c->tls_priorities, sizeof c->tls_priorities, "%s", tls_priorities);
    if (db)
        snprintf(c->db, sizeof c->db, "%s", db);
    if (open_set && (!*open_set || strlen(open_set) >= sizeof c->open_set_file)) {
        fprintf(stderr, "swkdd serve: --open-set-calibration needs a file name (under %zu "
                        "bytes)\n%s", sizeof c->open_set_file, usage());
        return EXIT_USAGE;
    }
    if (open_set)
        snprintf(c->open_set_file, sizeof c->open_set_file, "%s", open_set);
    if (port_file)
        snprintf(c->port_file, sizeof c->port_file, "%s", port_file);
    return 0;
}

static int parse_args(int argc, char **argv, server_config *c)
{
    const char *listen = NULL, *db = NULL, *port_file = NULL, *level = NULL;
    const char *tls_cert = NULL, *tls_key = NULL, *proxy = NULL, *tls_priorities = NULL;
    const char *open_set = NULL;
    int quiet = 0, queue = 0, threads = 0;
    size_t upload_mb = c->max_upload >> 20, archive_mb = c->archive_max_bytes >> 20;
    size_t header_kb = c->max_header_bytes >> 10;
    size_t rate_kb = c->min_upload_rate >> 10, json_string_kb = c->json.max_string >> 10;
    int per_ip = (int)c->per_ip_connection_limit, request_timeout = (int)c->request_timeout_s;
    int max_headers = (int)c->max_headers, header_timeout = (int)c->header_timeout_s;
    size_t budget_mb = c->body_budget >> 20, json_kb = c->max_json_body >> 10;
    cli_option opts[] = {
        {"listen", OPT_STRING, &listen, 0, 0},
        {"db", OPT_STRING, &db, 0, 0},
        {"workers", OPT_INT, &c->workers, 1, 256},
        {"queue", OPT_INT, &queue, 1, 100000},
        {"http-threads", OPT_INT, &threads, 1, 256},
        {"max-upload-mb", OPT_SIZE, &upload_mb, 1, 4096},
        {"max-vertices-read", OPT_SIZE, &c->limits.max_vertices, 3, 1e9},
        {"max-faces-read", OPT_SIZE, &c->limits.max_faces, 1, 2e9},
        {"archive-max-entries", OPT_SIZE, &c->archive_max_entries, 1, 1e7},
        {"archive-max-mb", OPT_SIZE, &archive_mb, 1, 1e6},
        {"verify-sample", OPT_DOUBLE, &c->verify_sample, 0, 1},
        {"connection-limit", OPT_INT, &c->connection_limit, 1, 100000},
        {"connection-timeout", OPT_INT, &c->connection_timeout_s, 1, 86400},
        {"per-ip-connection-limit", OPT_INT, &per_ip, 0, 100000},
        {"request-timeout", OPT_INT, &request_timeout, 1, 86400},
        {"min-upload-rate-kb", OPT_SIZE, &rate_kb, 1, 1e6},
        {"header-timeout", OPT_INT, &header_timeout, 1, 3600},
        {"body-budget-mb", OPT_SIZE, &budget_mb, 1, 1e6},
        {"json-max-kb", OPT_SIZE, &json_kb, 1, 1e6},
        {"tls-priorities", OPT_STRING, &tls_priorities, 0, 0},
        {"max-header-kb", OPT_SIZE, &header_kb, 1, 1024},
        {"max-headers", OPT_INT, &max_headers, 1, 10000},
        {"json-max-depth", OPT_INT, &c->json.max_depth, 1, 1000},
        {"json-max-string-kb", OPT_SIZE, &json_string_kb, 1, 1e6},
        {"max-k", OPT_INT, &c->max_k, 1, 1000000},
        {"port-file", OPT_STRING, &port_file, 0, 0},
        {"log-level", OPT_STRING, &level, 0, 0},
        {"quiet", OPT_FLAG, &quiet, 0, 1},
        {"allow-anonymous", OPT_FLAG, &c->allow_anonymous, 0, 1},
        {"metrics-public", OPT_FLAG, &c->metrics_public, 0, 1},
        {"audit-sync", OPT_FLAG, &c->audit_sync, 0, 1},
        {"estimate-min-per-class", OPT_INT, &c->estimate_min_per_class, 2, 1000000},
        {"tls-cert", OPT_STRING, &tls_cert, 0, 0},
        {"tls-key", OPT_STRING, &tls_key, 0, 0},
        {"trusted-proxy", OPT_STRING, &proxy, 0, 0},
        {"open-set-calibration", OPT_STRING, &open_set, 0, 0},
        {0},
    };
    char *pos[64];
    int npos = 0;
    if (argc > 64) {
        fprintf(stderr, "swkdd serve: too many arguments\n%s", usage());
        return EXIT_USAGE;
    }
    int rc = cli_parse(argc, argv, opts, pos, &npos, usage());
    if (rc)
        return rc;
    if (npos) {
        fprintf(stderr, "swkdd serve: unexpected argument '%s'\n%s", pos[0], usage());
        return EXIT_USAGE;
    }
    if (proxy && (rc = trusted_proxies(argc, argv, opts, c)))
        return rc;
    if (listen && parse_listen(listen, c) < 0) {
        fprintf(stderr, "swkdd serve: --listen '%s' is not HOST:PORT\n%s", listen, usage());
        return EXIT_USAGE;
    }
    if (level && log_level_from_name(level, &c->level) < 0) {
        fprintf(stderr, "swkdd serve: --log-level '%s': debug, info, warn or error\n%s", level, usage());
        return EXIT_USAGE;
    }
    if ((rc = apply_paths(c, tls_cert, tls_key, tls_priorities, db, open_set, port_file)))
        return rc;
    c->queue = queue ? queue : 4 * c->workers;
    if (threads)
        c->http_threads = threads;
    c->max_upload = upload_mb << 20;
    c->archive_max_bytes = archive_mb << 20;
    c->max_header_bytes = header_kb << 10;
    c->min_upload_rate = rate_kb << 10;
    c->json.max_string = json_string_kb << 10;
    c->per_ip_connection_limit = (unsigned)per_ip;
    c->request_timeout_s = (unsigned)request_timeout;
    c->max_headers = (unsigned)max_headers;
    c->header_timeout_s = (unsigned)header_timeout;
    c->body_budget = budget_mb << 20;
    c->max_json_body = json_kb << 10;
    c->log_requests = !quiet;
    return 0;
}

static int is_ready(void *ctx)
{
    server *s = ctx;
    return atomic_load(&s->ready) && !atomic_load(&s->stopping);
}

static int write_port_file(const char *path, int port)
{
    char tmp[PATH_MAX + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return -1;
    fprintf(f, "%d\n", port);
    if (fclose(f) != 0)
        return -1;
    return rename(tmp, path); /* readers never see a half-written file */
}

static void fatal(server *s, const char *what, const swkdd_error *e)
{
    log_event(s->log, LOG_ERROR, what, json_pack("{s:s, s:s}", "error",
                                                 app_error_code_name(e->code), "detail", e->text));
    fprintf(stderr, "swkdd serve: %s: %s\n", what, e->text);
}

static json_t *error_detail(void *ctx, const swkdd_error *e)
{
    return limit_detail(&((server *)ctx)->cfg, e);
}

/* The whole of a PEM file, NUL-terminated (malloc'ed). */
static char *read_pem(const char *path, const char *what, swkdd_error *e)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t n = 0;
    if (f) {
        buf = malloc(1 << 20);
        n = buf ? fread(buf, 1, (1 << 20) - 1, f) : 0;
        fclose(f);
    }
    if (!buf || !n) {
        free(buf);
        app_error_set(e, SWKDD_ERR_USAGE, "cannot read the TLS %s %s: %s", what, path,
                      f ? "empty or too large" : strerror(errno));
        return NULL;
    }
    buf[n] = 0;
    return buf;
}

static void free_pem(char *p)
{
    if (p)
        memset(p, 0, strlen(p)); /* the private key does not linger in freed memory */
    free(p);
}

static void upgrade_progress(void *ctx, int64_t done, int64_t total)
{
    server *s = ctx;
    atomic_store(&s->redescribe_total, total);
    long long before = atomic_exchange(&s->redescribed, done);
    if (total > 0 && before * 10 / total != done * 10 / total) /* every tenth */
        log_event(s->log, LOG_INFO, "redescribing",
                  json_pack("{s:I, s:I}", "described", (json_int_t)done, "records",
                            (json_int_t)total));
}

/* A database of an older descriptor format is described again from its originals before
 * it is loaded (registry.h); /readyz says "upgrading" meanwhile. A record that blocks it
 * leaves the database on its reading, which is logged as a warning at every start. */
static int upgrade(server *s, swkdd_error *e)
{
    char who[64];
    audit_local_name(who);
    registry_upgrade_opts o = {.threads = s->cfg.workers, .limits = &s->cfg.limits,
                               .who = who, .progress = upgrade_progress, .progress_ctx = s};
    registry_upgrade_result res;
    atomic_store(&s->redescribe_total, 1); /* "upgrading" before the count is known */
    log_event(s->log, LOG_INFO, "upgrading", json_pack("{s:i}", "to_format", SWKDD_FORMAT_VERSION));
    int rc = registry_upgrade(s->reg, &o, &res, e);
    atomic_store(&s->redescribe_total, 0);
    if (rc < 0)
        return -1;
    s->redescribe_blocked = res.blocked;
    if (res.blocked)
        snprintf(s->redescribe_message, sizeof s->redescribe_message, "%s", res.message);
    log_event(s->log, res.blocked ? LOG_WARN : LOG_INFO, res.blocked ? "upgrade_blocked" : "upgraded",
              json_pack("{s:s, s:I, s:I, s:I}", "message", res.message, "records",
                        (json_int_t)res.records, "redescribed", (json_int_t)res.redescribed,
                        "blocked", (json_int_t)res.blocked));
    return 0;
}

/* The open-set calibration, checked whole before anything listens: a file that is not
 * what the decision needs refuses the start, naming its line. */
static int load_open_set(server *s, swkdd_error *e)
{
    if (open_set_load(s->cfg.open_set_file, verification_score_name(), &s->open_set, e) < 0)
        return -1;
    open_set_point match = open_set_operating_point(&s->open_set, OPEN_SET_MATCH_FPIR);
    open_set_point possible = open_set_operating_point(&s->open_set, OPEN_SET_POSSIBLE_FPIR);
    log_event(s->log, possible.found ? LOG_INFO : LOG_WARN, "open_set_calibration",
              json_pack("{s:s, s:s, s:s, s:i, s:i, s:I, s:I, s:b, s:b}", "source",
                        s->open_set.source, "sha256", s->open_set.sha256, "score",
                        s->open_set.score, "verify", s->open_set.verify, "rows",
                        s->open_set.rows, "mated", (json_int_t)s->open_set.mated, "nonmated",
                        (json_int_t)s->open_set.nonmated, "match_level", match.found,
                        "possible_level", possible.found));
    return 0;
}

static int start(server *s, swkdd_error *e)
{
    if (s->cfg.tls_cert[0] &&
        (!(s->tls_cert_pem = read_pem(s->cfg.tls_cert, "certificate", e)) ||
         !(s->tls_key_pem = read_pem(s->cfg.tls_key, "key", e))))
        return -1;
    if (!s->cfg.audit_sync && !(s->audit = audit_queue_start(registry_store(s->reg), s->log, e)))
        return -1;
    int nroutes;
    const http_route *routes = server_routes(&nroutes);
    if (!(s->metrics = metrics_new(nroutes + 1)) ||
        !(s->pool = pool_new(s->cfg.workers, s->cfg.queue, e)))
        return e->code ? -1 : app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    http_options o = {.host = s->cfg.host, .port = s->cfg.port, .threads = s->cfg.http_threads,
                      .max_body = s->cfg.max_upload, .connection_limit = s->cfg.connection_limit,
                      .connection_timeout_s = s->cfg.connection_timeout_s, .routes = routes,
                      .nroutes = nroutes, .ctx = s, .is_ready = is_ready, .metrics = s->metrics,
                      .log = s->log, .max_header_bytes = s->cfg.max_header_bytes,
                      .max_headers = s->cfg.max_headers,
                      .per_ip_connection_limit = s->cfg.per_ip_connection_limit,
                      .request_timeout_s = s->cfg.request_timeout_s,
                      .min_upload_rate = s->cfg.min_upload_rate, .error_detail = error_detail,
                      .header_timeout_s = s->cfg.header_timeout_s,
                      .body_budget = s->cfg.body_budget, .max_json_body = s->cfg.max_json_body,
                      .tls_priorities = s->cfg.tls_priorities,
                      .authorize = auth_authorize, .answering = auth_answering,
                      .tls_cert_pem = s->tls_cert_pem, .tls_key_pem = s->tls_key_pem,
                      .trusted_proxies = &s->cfg.trusted_proxies};
    if (!(s->http = http_start(&o, e)))
        return -1;
    if (s->cfg.port_file[0] && write_port_file(s->cfg.port_file, http_port(s->http)) < 0)
        return app_error_set(e, APP_ERR_STORAGE, "cannot write %s: %s", s->cfg.port_file,
                             strerror(errno));
    log_event(s->log, LOG_INFO, "listening",
              json_pack("{s:s, s:i, s:s, s:i, s:i, s:b, s:b}", "host", s->cfg.host, "port",
                        http_port(s->http), "db", s->cfg.db, "workers", s->cfg.workers,
                        "http_threads", s->cfg.http_threads, "tls", s->tls_cert_pem != NULL,
                        "anonymous", s->cfg.allow_anonymous));
    if (registry_upgrade_pending(s->reg) && upgrade(s, e) < 0)
        return -1;
    double t0 = wall_ms();
    int64_t n = registry_load(s->reg, e);
    if (n < 0)
        return -1;
    /* the job runner before "ready": a /v1/jobs request must find it */
    if (!(s->jobs = jobs_start(s, e)) && e->code)
        return -1;
    if (!(s->est = estimator_start(s, s->cfg.estimate_min_per_class, e)))
        return -1;
    atomic_store(&s->ready, 1);
    log_event(s->log, LOG_INFO, "ready",
              json_pack("{s:I, s:f, s:f}", "enrolled", (json_int_t)n, "load_ms", wall_ms() - t0,
                        "startup_ms", wall_ms() - s->started_ms));
    return 0;
}

/* Waits for requests in progress; 0 when all finished in time. */
static int drain(server *s)
{
    for (int i = 0; i < DRAIN_SECONDS * 20 && http_inflight(s->http) > 0; i++)
        nanosleep(&(struct timespec){0, 50000000}, NULL);
    return http_inflight(s->http) > 0 ? -1 : 0;
}

static int stop(server *s, int sig)
{
    atomic_store(&s->stopping, 1);
    log_event(s->log, LOG_INFO, "stopping", json_pack("{s:s}", "signal", strsignal(sig)));
    http_quiesce(s->http);
    int drained = drain(s); /* before the runner goes: a job upload in flight uses it */
    jobs_stop(s->jobs);
    s->jobs = NULL;
    estimator_stop(s->est); /* a training in progress is finished and stored first */
    s->est = NULL;
    if (drained < 0) {
        log_event(s->log, LOG_ERROR, "requests still running after the drain timeout; exiting "
                  "without a checkpoint (the WAL is replayed at the next start)", NULL);
        return EXIT_FAIL;
    }
    http_stop(s->http);
    s->http = NULL;
    audit_queue_stop(s->audit); /* after the last request: writes every queued row */
    s->audit = NULL;
    pool_free(s->pool);
    s->pool = NULL;
    return EXIT_OK;
}

int cmd_serve(int argc, char **argv)
{
    server s;
    memset(&s, 0, sizeof s);
    server_config_init(&s.cfg);
    int rc = parse_args(argc, argv, &s.cfg);
    if (rc)
        return rc < 0 ? EXIT_OK : rc;
    compute_threads_exec(0, argv - 1); /* argv - 1: main's argv[0] */
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL); /* before any thread exists */
    signal(SIGPIPE, SIG_IGN);
    s.started_ms = wall_ms();
    s.log = logger_new(s.cfg.level, s.cfg.log_requests);
    swkdd_error e = {0};
    int lock = dblock_acquire(s.cfg.db, &e);
    if (lock < 0) {
        fatal(&s, "cannot start", &e);
        logger_free(s.log);
        return EXIT_FAIL;
    }
    rc = EXIT_FAIL;
    if (load_open_set(&s, &e) < 0 || !(s.reg = registry_open(s.cfg.db, STORE_CREATE, NULL, &e)) ||
        auth_startup_check(&s, &e) < 0 || start(&s, &e) < 0) {
        fatal(&s, "cannot start", &e);
        atomic_store(&s.stopping, 1);
        if (s.http) {
            http_quiesce(s.http);
            drain(&s);
        }
        jobs_stop(s.jobs);
        estimator_stop(s.est);
        http_stop(s.http);
        audit_queue_stop(s.audit);
        pool_free(s.pool);
    } else {
        int sig = 0;
        while (sigwait(&sigs, &sig) != 0)
            ;
        rc = stop(&s, sig);
        if (rc != EXIT_OK) {
            dblock_release(lock);
            _exit(rc);
        }
    }
    registry_close(s.reg); /* checkpoints the WAL */
    log_event(s.log, LOG_INFO, "stopped", NULL);
    metrics_free(s.metrics);
    logger_free(s.log);
    free_pem(s.tls_cert_pem);
    free_pem(s.tls_key_pem);
    open_set_free(&s.open_set);
    dblock_release(lock);
    return rc;
}
