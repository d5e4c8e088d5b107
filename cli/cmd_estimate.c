/*
 * cmd_estimate.c — `swkdd estimate MESH (--server URL | --db PATH) [--attribute sex]`:
 * the class of a skull from the attribute's current model, with its probability, the
 * model's cross-validated AUC and interval, the counts it stands on and the query's
 * typicality (docs/estimation.md).
 *
 * With --server the mesh goes to POST /v1/estimate (and is audited there). With --db the
 * latest stored model is read from the database (read-only, as `search --db`: nothing is
 * written, so no audit row) and the mesh is described with the database's parameters.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client.h"
#include "commands.h"
#include "json_build.h"
#include "load.h"
#include "model.h"
#include "models.h"
#include "options.h"
#include "registry.h"

static const char USAGE[] =
    "usage: swkdd estimate MESH (--server URL | --db PATH) [options]\n"
    "  --server URL      a running daemon (API key from $SWKDD_API_KEY)\n"
    "  --db PATH         use the latest model stored in a database\n"
    "  --attribute A     sex (default) or population\n"
    "  --json            print the JSON answer\n";

static void print_answer(const json_t *o)
{
    const json_t *m = json_object_get(o, "model"), *t = json_object_get(o, "typicality");
    const json_t *iv = json_object_get(m, "auc_interval"), *counts = json_object_get(m, "counts");
    printf("%s: %s (probability %.3f)\n", json_string_value(json_object_get(o, "attribute")),
           json_string_value(json_object_get(o, "class")),
           json_number_value(json_object_get(o, "probability")));
    printf("model: version %lld, reading %s, cross-validated AUC %.3f (95 %% interval %.3f-%.3f), "
           "trained on", (long long)json_integer_value(json_object_get(m, "version")),
           json_string_value(json_object_get(m, "reading")),
           json_number_value(json_object_get(m, "auc")), json_number_value(json_array_get(iv, 0)),
           json_number_value(json_array_get(iv, 1)));
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)counts, k, v)
        printf(" %lld %s", (long long)json_integer_value(v), k);
    printf("\ntypicality: percentile %.1f of the labelled skulls' own spread%s\n",
           json_number_value(json_object_get(t, "percentile")),
           json_is_true(json_object_get(t, "atypical")) ? ": ATYPICAL" : "");
    if (json_string_value(json_object_get(o, "message")))
        printf("%s\n", json_string_value(json_object_get(o, "message")));
}

static int via_server(const char *server, const char *file, const char *bytes, size_t size,
                      const char *attribute, json_t **out)
{
    char path[128], msg[400];
    snprintf(path, sizeof path, "/v1/estimate?attribute=%.40s", attribute);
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
        rc = r.status == 422 || r.status == 400 ? EXIT_BADINPUT : EXIT_FAIL;
    } else {
        *out = json_incref(r.body);
    }
    client_response_free(&r);
    return rc;
}

/* The estimate of descriptor d by the stored model row as the daemon shapes it. */
static json_t *answer_of(const model_row *row, const model_classifier *c, const swkdd_descriptor *d)
{
    double *x = malloc((size_t)c->dim * sizeof *x);
    if (!x)
        return NULL;
    model_reading_vector(d, c->reading, x);
    model_estimate e;
    model_classify(c, x, -1, &e);
    free(x);
    json_t *o = json_pack("{s:s, s:s, s:f, s:{s:f, s:f, s:b, s:f}, s:{s:s, s:I, s:s, s:f, s:[ff], "
                          "s:o, s:s}}", "attribute", row->attribute, "class",
                          c->class_name[e.cls], "probability", e.probability, "typicality",
                          "distance", e.distance, "percentile", e.percentile, "atypical",
                          e.atypical, "atypical_percentile", c->atypical_percentile, "model",
                          "attribute", row->attribute, "version", (json_int_t)row->version,
                          "reading", row->reading, "auc", row->auc, "auc_interval", row->auc_lo,
                          row->auc_hi, "counts", json_loads(row->counts, 0, NULL), "trained_at",
                          row->trained_at);
    if (o && e.atypical)
        json_object_set_new(o, "message", json_string("atypical: this skull lies farther from the "
                                                      "labelled skulls than they lie from each "
                                                      "other; the probability does not apply"));
    return o;
}

static int via_db(const char *db, const char *file, const char *bytes, size_t size,
                  const char *attribute, json_t **out)
{
    swkdd_error e = {0};
    registry *g = registry_open(db, STORE_READONLY, NULL, &e);
    store_conn *c = g ? store_reader(registry_store(g), &e) : NULL;
    model_row row = {0};
    int found = c ? models_latest(c, attribute, &row, &e) : -1;
    if (c)
        store_release(registry_store(g), c);
    int rc = EXIT_FAIL;
    char err[256] = "";
    model_classifier *m = found == 1 ? model_classifier_from_json(row.classifier, err, sizeof err) : NULL;
    swkdd_descriptor *d = NULL;
    if (found < 0)
        fprintf(stderr, "swkdd: %s\n", e.text);
    else if (found == 0)
        fprintf(stderr, "swkdd: %s: no %s model stored yet (a daemon trains one once each class "
                "has enough labelled records)\n", db, attribute);
    else if (!m)
        fprintf(stderr, "swkdd: %s: %s\n", db, err);
    else if (!(d = swkdd_describe_bytes(bytes, size, swkdd_format_from_name(file), NULL,
                                        registry_params(g), &e)))
        fprintf(stderr, "swkdd: %s: %s\n", file, e.text), rc = EXIT_BADINPUT;
    else if ((*out = answer_of(&row, m, d)))
        rc = EXIT_OK;
    if (d)
        cli_print_warnings(file, d);
    swkdd_descriptor_free(d);
    model_classifier_free(m);
    model_row_free(&row);
    registry_close(g);
    return rc;
}

int cmd_estimate(int argc, char **argv)
{
    const char *server = NULL, *db = NULL, *attribute = "sex";
    int as_json = 0;
    cli_option opts[] = {{"server", OPT_STRING, &server, 0, 0}, {"db", OPT_STRING, &db, 0, 0},
                         {"attribute", OPT_STRING, &attribute, 0, 0},
                         {"json", OPT_FLAG, &as_json, 0, 1}, {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!pos)
        return EXIT_FAIL;
    int npos = 0, rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc == 0 && (npos != 1 || !!server == !!db)) {
        fprintf(stderr, "swkdd estimate: give one MESH and exactly one of --server, --db\n%s", USAGE);
        rc = EXIT_USAGE;
    } else if (rc == 0 && !models_attribute_valid(attribute)) {
        fprintf(stderr, "swkdd estimate: --attribute '%s': sex or population\n", attribute);
        rc = EXIT_USAGE;
    }
    char *bytes = NULL;
    size_t size = 0;
    if (rc == 0 && cli_read_file(pos[0], &bytes, &size, NULL) != 0) {
        fprintf(stderr, "swkdd: %s: cannot read the file\n", pos[0]);
        rc = EXIT_BADINPUT;
    }
    json_t *answer = NULL;
    if (rc == 0)
        rc = server ? via_server(server, pos[0], bytes, size, attribute, &answer)
                    : via_db(db, pos[0], bytes, size, attribute, &answer);
    if (rc == 0 && answer && as_json) {
        char *text = jb_dumps(answer, JSON_INDENT(2));
        puts(text ? text : "null");
        free(text);
    } else if (rc == 0 && answer) {
        print_answer(answer);
    }
    json_decref(answer);
    free(bytes);
    free(pos);
    return rc < 0 ? EXIT_OK : rc;
}
