/*
 * cmd_search.c — `swkdd search MESH (--server URL | --db PATH) [-k N]`: the ranked table.
 *
 * With --server the mesh goes to POST /v1/search. With --db the descriptor is computed
 * here and the database's records are ranked with the same index code the daemon uses
 * (reading is safe while a daemon runs: WAL readers do not block it).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "client.h"
#include "commands.h"
#include "options.h"
#include "registry.h"
#include "search.h"
#include "load.h"
#include "json_build.h"

static const char USAGE[] =
    "usage: swkdd search MESH (--server URL | --db PATH) [options]\n"
    "  --server URL      a running daemon, e.g. http://127.0.0.1:8080\n"
    "                    (API key from $SWKDD_API_KEY; $SWKDD_CA_CERT: CA file for https)\n"
    "  --db PATH         rank the records of a database directly\n"
    "  -k N, --k N       results (default 10)\n"
    "  --variant V       spectrum (default), swkdd, wkdd_cdf or wkdd_svd\n"
    "  --json            print the JSON answer instead of the table\n";

static const char *text_or_dash(const json_t *v)
{
    return json_is_string(v) ? json_string_value(v) : "-";
}

static void print_table(const json_t *results)
{
    printf("%4s  %-10s  %-8s  %-24s  %-7s  %s\n", "rank", "similarity", "distance", "id", "sex",
           "label");
    size_t i;
    json_t *r;
    json_array_foreach(results, i, r) {
        printf("%4lld  %-10.6f  %-8.5f  %-24s  %-7s  %s",
               (long long)json_integer_value(json_object_get(r, "rank")),
               json_number_value(json_object_get(r, "similarity")),
               json_number_value(json_object_get(r, "distance")),
               text_or_dash(json_object_get(r, "id")), text_or_dash(json_object_get(r, "sex")),
               text_or_dash(json_object_get(r, "label")));
        size_t j;
        json_t *w;
        json_array_foreach(json_object_get(r, "warnings"), j, w) /* the record's own */
            printf("  [%s]", text_or_dash(json_object_get(w, "code")));
        printf("\n");
    }
    if (!json_array_size(results))
        printf("(no enrolled skulls)\n");
}

/* The whole file, or NULL: cli_read_file (cli/load.c) without its error details. */
static char *read_all(const char *path, size_t *size)
{
    char *data = NULL;
    return cli_read_file(path, &data, size, NULL) == 0 ? data : NULL;
}

static int via_server(const char *server, const char *file, const char *bytes, size_t size,
                      int k, const char *variant, json_t **out)
{
    char path[256], msg[300];
    snprintf(path, sizeof path, "/v1/search?k=%d&variant=%s", k, variant);
    client_global_init();
    client_response r;
    swkdd_error e = {0};
    if (client_post(server, path, "application/octet-stream", bytes, size, &r, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return EXIT_FAIL;
    }
    int rc = EXIT_OK;
    if (r.status != 200) {
        client_error_text(&r, msg, sizeof msg);
        fprintf(stderr, "swkdd: %s: %s\n", file, msg);
        rc = r.status >= 400 && r.status < 500 && r.status != 404 ? EXIT_BADINPUT : EXIT_FAIL;
    } else {
        *out = json_incref(r.body);
        /* the query's own warnings, printed as every command prints a file's */
        cli_print_warning_list(file, json_object_get(json_object_get(r.body, "query"), "warnings"));
    }
    client_response_free(&r);
    return rc;
}

static int via_db(const char *db, const char *file, const char *bytes, size_t size, int k,
                  swkdd_variant v, json_t **out)
{
    swkdd_error e = {0};
    registry *g = registry_open(db, STORE_READONLY, NULL, &e); /* never writes, never checkpoints */
    if (!g || registry_load(g, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        registry_close(g);
        return EXIT_FAIL;
    }
    int rc = EXIT_OK;
    swkdd_descriptor *d = swkdd_describe_bytes(bytes, size, swkdd_format_from_name(file), NULL,
                                               registry_params(g), &e);
    double *q = malloc(INDEX_MAX_BINS * sizeof *q);
    if (!d) {
        fprintf(stderr, "swkdd: %s: %s\n", file, e.text);
        rc = EXIT_BADINPUT;
    } else if (!q) {
        rc = EXIT_FAIL;
    } else {
        index_filter f;
        index_filter_init(&f);
        swkdd_descriptor_comparable(d, v, q);
        json_t *found = search_ranked(g, v, k, 0, &f, q, &e);
        if (!found) {
            fprintf(stderr, "swkdd: %s\n", e.text);
            rc = EXIT_FAIL;
        }
        cli_print_warnings(file, d);
        /* the command line's JSON is the ranking alone: results, variant, k */
        if (found)
            *out = json_pack("{s:O, s:s, s:i}", "results", json_object_get(found, "results"),
                             "variant", swkdd_variant_name(v), "k", k);
        json_decref(found);
    }
    free(q);
    swkdd_descriptor_free(d);
    registry_close(g);
    return rc;
}

int cmd_search(int argc, char **argv)
{
    const char *server = NULL, *db = NULL, *variant = "spectrum";
    int k = 10, as_json = 0;
    cli_option opts[] = {{"server", OPT_STRING, &server, 0, 0}, {"db", OPT_STRING, &db, 0, 0},
                         {"k", OPT_INT, &k, 1, 100000}, {"variant", OPT_STRING, &variant, 0, 0},
                         {"json", OPT_FLAG, &as_json, 0, 1}, {0}};
    char **args = calloc((size_t)argc + 1, sizeof *args), **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!args || !pos) {
        free(args);
        free(pos);
        return EXIT_FAIL;
    }
    for (int i = 0; i < argc; i++) /* -k N is the documented short form */
        args[i] = !strcmp(argv[i], "-k") ? (char *)"--k" : argv[i];
    int npos = 0, rc = cli_parse(argc, args, opts, pos, &npos, USAGE);
    swkdd_variant v = SWKDD_VARIANT_DEFAULT;
    if (rc == 0 && (npos != 1 || !!server == !!db)) {
        fprintf(stderr, "swkdd search: give one MESH and exactly one of --server, --db\n%s", USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && swkdd_variant_from_name(variant, &v) < 0) {
        fprintf(stderr, "swkdd search: --variant '%s': spectrum, swkdd, wkdd_cdf or wkdd_svd\n", variant);
        rc = EXIT_USAGE;
    }
    size_t size = 0;
    char *bytes = rc == 0 ? read_all(pos[0], &size) : NULL;
    if (rc == 0 && !bytes) {
        fprintf(stderr, "swkdd: %s: cannot read the file\n", pos[0]);
        rc = EXIT_BADINPUT;
    }
    json_t *answer = NULL;
    if (rc == 0)
        rc = server ? via_server(server, pos[0], bytes, size, k, variant, &answer)
                    : via_db(db, pos[0], bytes, size, k, v, &answer);
    if (rc == 0 && answer) {
        if (as_json) {
            char *text = jb_dumps(answer, JSON_INDENT(2));
            puts(text ? text : "null");
            free(text);
        } else {
            print_table(json_object_get(answer, "results"));
        }
    }
    json_decref(answer);
    free(bytes);
    free(args);
    free(pos);
    return rc < 0 ? EXIT_OK : rc;
}
