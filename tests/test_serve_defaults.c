/*
 * test_serve_defaults.c — `swkdd serve --help` states the defaults the daemon starts with:
 * every "(default N)" of an option is the value server_config_init gives it, so that the
 * help cannot drift from the code when a default changes. The open-set calibration's
 * default is the table built in (server_config_init leaves the file name empty), which
 * the help names by its path in the repository.
 */
#include <stdio.h>
#include <stdlib.h>
#include <ctype.h>
#include <string.h>

#include "check.h"
#include "open_set.h"
#include "server.h"

typedef struct {
    const char *option;
    double want;
    int seen;
} stated_default;

/* Each "(default N" in the text, given to the option whose entry it is in (the last line
 * that starts with "  --"). */
static void read_help(FILE *help, stated_default *d, int n, int *others)
{
    char line[512], option[64] = "";
    while (fgets(line, sizeof line, help)) {
        if (!strncmp(line, "  --", 4))
            sscanf(line + 4, "%63[a-z-]", option);
        const char *at = strstr(line, "(default ");
        double v;
        if (!at || !strcmp(option, "listen") || !isdigit((unsigned char)at[9]) ||
            sscanf(at + 9, "%lf", &v) != 1)
            continue; /* --listen's HOST:PORT is checked on its own */
        int found = 0;
        for (int i = 0; i < n; i++)
            if (!strcmp(d[i].option, option)) {
                CHECK(v == d[i].want, "--%s: the help says default %g, the daemon uses %g",
                      option, v, d[i].want);
                d[i].seen++;
                found = 1;
            }
        *others += !found;
        if (!found)
            fprintf(stderr, "--%s states a numeric default this test does not know\n", option);
    }
}

/* "--open-set-calibration FILE ... (default: the table built in, bench/open_set.tsv)",
 * over the option's line and the one after it. */
static void check_open_set_default(const char *cmd, const server_config *c)
{
    FILE *help = popen(cmd, "r");
    char line[512], entry[1024] = "";
    while (help && fgets(line, sizeof line, help) && !strstr(line, "--open-set-calibration"))
        ;
    if (help && strstr(line, "--open-set-calibration")) {
        snprintf(entry, sizeof entry, "%s", line);
        if (fgets(line, sizeof line, help))
            strncat(entry, line, sizeof entry - strlen(entry) - 1);
    }
    if (help)
        pclose(help);
    CHECK(c->open_set_file[0] == 0, "the daemon's default open-set calibration is the built-in one");
    CHECK(strstr(entry, "(default: the table built in, " OPEN_SET_EMBEDDED_PATH ")") != NULL,
          "--open-set-calibration: the help says %.300s", entry);
}

int main(void)
{
    server_config c;
    server_config_init(&c);
    stated_default d[] = {
        {"queue", (double)(c.queue / c.workers), 0}, /* "4 x workers" */
        {"max-upload-mb", (double)(c.max_upload >> 20), 0},
        {"max-vertices-read", c.limits.max_vertices, 0},
        {"max-faces-read", c.limits.max_faces, 0},
        {"archive-max-entries", c.archive_max_entries, 0},
        {"archive-max-mb", (double)(c.archive_max_bytes >> 20), 0},
        {"connection-limit", c.connection_limit, 0},
        {"connection-timeout", c.connection_timeout_s, 0},
        {"per-ip-connection-limit", c.per_ip_connection_limit, 0},
        {"request-timeout", c.request_timeout_s, 0},
        {"min-upload-rate-kb", (double)(c.min_upload_rate >> 10), 0},
        {"header-timeout", c.header_timeout_s, 0},
        {"body-budget-mb", (double)(c.body_budget >> 20), 0},
        {"json-max-kb", (double)(c.max_json_body >> 10), 0},
        {"max-header-kb", (double)(c.max_header_bytes >> 10), 0},
        {"max-headers", c.max_headers, 0},
        {"json-max-depth", c.json.max_depth, 0},
        {"json-max-string-kb", (double)(c.json.max_string >> 10), 0},
        {"max-k", c.max_k, 0},
        {"verify-sample", c.verify_sample, 0},
        {"estimate-min-per-class", c.estimate_min_per_class, 0},
    };
    int n = (int)(sizeof d / sizeof d[0]), others = 0;
    const char *bin = getenv("SWKDD_BIN") && *getenv("SWKDD_BIN") ? getenv("SWKDD_BIN")
                                                                   : "build/swkdd";
    char cmd[1024], listen[300];
    snprintf(cmd, sizeof cmd, "'%s' serve --help 2>&1", bin);
    FILE *help = popen(cmd, "r");
    CHECK(help != NULL, "run %s", cmd);
    if (help) {
        char first[512] = "";
        read_help(help, d, n, &others);
        pclose(help);
        help = popen(cmd, "r"); /* the listen address, HOST:PORT */
        while (help && fgets(first, sizeof first, help) && !strstr(first, "--listen"))
            ;
        if (help)
            pclose(help);
        snprintf(listen, sizeof listen, "(default %s:%d;", c.host, c.port);
        CHECK(strstr(first, listen) != NULL, "--listen: the help says %.200s, the daemon uses %s",
              first, listen);
        check_open_set_default(cmd, &c);
    }
    for (int i = 0; i < n; i++)
        CHECK(d[i].seen == 1, "--%s: its default is stated %d times in the help", d[i].option,
              d[i].seen);
    CHECK(others == 0, "%d numeric defaults in the help that this test does not check", others);
    return check_report("test_serve_defaults");
}
