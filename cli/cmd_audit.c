/*
 * cmd_audit.c — `swkdd audit --db PATH [filters]`: the audit log from the shell.
 *
 * Reads the database read-only (works while the daemon runs), with the same filters as
 * GET /v1/audit; prints a table, or JSON lines' worth of rows as one JSON document.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "audit.h"
#include "commands.h"
#include "options.h"
#include "json_build.h"

static const char USAGE[] =
    "usage: swkdd audit [--db PATH] [filters] [--json]\n"
    "  --db PATH        the daemon's database (default ./var/swkdd.db), read-only\n"
    "  --since TIME     rows at or after TIME (ISO 8601 UTC, e.g. 2024-05-01 or\n"
    "                   2024-05-01T12:00:00Z)\n"
    "  --until TIME     rows before TIME\n"
    "  --key NAME       rows of this API key (\"anonymous\", \"local:USER\" for the CLI)\n"
    "  --action A       enrol, patch, delete, search, compare, export, job_create,\n"
    "                   job_cancel, key_create, key_revoke, restore, redescribe\n"
    "  --target ID      rows about this skull / job id (or key:NAME)\n"
    "  --after N        rows with an id above N (paging)\n"
    "  --limit N        at most N rows (default: all)\n"
    "  --json           {\"audit\": [...]} instead of a table\n";

typedef struct {
    audit_filter f;
    int limit, json;
} audit_args;

static void print_row(const json_t *r)
{
    char *targets = jb_dumps(json_object_get(r, "targets"), JSON_COMPACT);
    const char *cn = json_string_value(json_object_get(r, "case_number"));
    printf("%6lld  %-24s  %-16s  %-15s  %-10s  %3d  %-9s  %s",
           (long long)json_integer_value(json_object_get(r, "id")),
           json_string_value(json_object_get(r, "time")),
           json_string_value(json_object_get(r, "key")),
           json_string_value(json_object_get(r, "client")),
           json_string_value(json_object_get(r, "action")),
           (int)json_integer_value(json_object_get(r, "status")), cn ? cn : "-",
           targets ? targets : "[]");
    const char *q = json_string_value(json_object_get(r, "query_sha256"));
    if (q) {
        char *top = jb_dumps(json_object_get(r, "top_ids"), JSON_COMPACT);
        printf("  query %.16s… top %s", q, top ? top : "[]");
        free(top);
    }
    printf("\n");
    free(targets);
}

/* Pages through the matching rows into out (JSON) or stdout (table). */
static int run(store_conn *c, audit_args *a, json_t *out, swkdd_error *e)
{
    int printed = 0;
    for (;;) {
        int want = a->limit ? a->limit - printed : 1000;
        a->f.limit = want > 1000 ? 1000 : want;
        if (a->f.limit <= 0)
            return 0;
        int64_t next;
        json_t *rows = audit_query(c, &a->f, &next, e);
        if (!rows)
            return -1;
        size_t i;
        json_t *r;
        json_array_foreach(rows, i, r) {
            if (out)
                json_array_append(out, r);
            else
                print_row(r);
        }
        printed += (int)json_array_size(rows);
        json_decref(rows);
        if (!next)
            return 0;
        a->f.after = next;
    }
}

int cmd_audit(int argc, char **argv)
{
    const char *db = "./var/swkdd.db";
    audit_args a;
    memset(&a, 0, sizeof a);
    size_t after = 0;
    cli_option opts[] = {{"db", OPT_STRING, &db, 0, 0},
                         {"since", OPT_STRING, &a.f.since, 0, 0},
                         {"until", OPT_STRING, &a.f.until, 0, 0},
                         {"key", OPT_STRING, &a.f.key, 0, 0},
                         {"action", OPT_STRING, &a.f.action, 0, 0},
                         {"target", OPT_STRING, &a.f.target, 0, 0},
                         {"after", OPT_SIZE, &after, 0, 9e18},
                         {"limit", OPT_INT, &a.limit, 1, 1e9},
                         {"json", OPT_FLAG, &a.json, 0, 1},
                         {0}};
    char *pos[24];
    int npos = 0;
    if (argc > 24) {
        fprintf(stderr, "swkdd audit: too many arguments\n%s", USAGE);
        return EXIT_USAGE;
    }
    int rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc)
        return rc < 0 ? EXIT_OK : rc;
    if (npos) {
        fprintf(stderr, "swkdd audit: unexpected argument '%s'\n%s", pos[0], USAGE);
        return EXIT_USAGE;
    }
    if (a.f.action && !audit_action_valid(a.f.action)) {
        fprintf(stderr, "swkdd audit: --action '%s' is not an audited action\n%s", a.f.action, USAGE);
        return EXIT_USAGE;
    }
    a.f.after = (int64_t)after;
    swkdd_error e = {0};
    store *st = store_open(db, STORE_READONLY, &e);
    store_conn *c = st ? store_reader(st, &e) : NULL;
    json_t *out = a.json ? json_array() : NULL;
    if (c && !a.json)
        printf("%6s  %-24s  %-16s  %-15s  %-10s  %3s  %-9s  %s\n", "ID", "TIME", "KEY", "CLIENT",
               "ACTION", "ST", "CASE", "TARGETS");
    rc = c ? run(c, &a, out, &e) : -1;
    if (rc == 0 && out) {
        json_t *doc = json_pack("{s:O}", "audit", out);
        char *text = jb_dumps(doc, JSON_INDENT(2));
        printf("%s\n", text ? text : "{}");
        free(text);
        json_decref(doc);
    }
    json_decref(out);
    if (st) {
        store_release(st, c);
        store_close(st);
    }
    if (rc < 0) {
        fprintf(stderr, "swkdd audit: %s\n", e.text);
        return EXIT_FAIL;
    }
    return EXIT_OK;
}
