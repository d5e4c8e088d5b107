/*
 * cmd_roc.c — `swkdd roc (--server URL | --db PATH) [--attribute sex] --png OUT.png`:
 * the attribute's current model's nested cross-validated ROC curves, one per reading
 * evaluated, AUCs with their bootstrap intervals in the legend (cli/roc_plot.c); the
 * summary is printed as a table.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client.h"
#include "commands.h"
#include "models.h"
#include "options.h"
#include "registry.h"
#include "roc_plot.h"

static const char USAGE[] =
    "usage: swkdd roc (--server URL | --db PATH) --png OUT.png [--attribute sex]\n"
    "  --server URL      a running daemon (GET /v1/models/ATTRIBUTE)\n"
    "  --db PATH         the latest model stored in a database\n";

/* The model's evaluation JSON and facts, from the daemon or the database. */
static json_t *fetch(const char *server, const char *db, const char *attribute)
{
    swkdd_error e = {0};
    if (server) {
        char path[96], msg[400];
        snprintf(path, sizeof path, "/v1/models/%.40s", attribute);
        client_global_init();
        client_response r;
        if (client_get(server, path, &r, &e) < 0) {
            fprintf(stderr, "swkdd: %s\n", e.text);
            return NULL;
        }
        json_t *o = r.status == 200 ? json_incref(r.body) : NULL;
        if (!o) {
            client_error_text(&r, msg, sizeof msg);
            fprintf(stderr, "swkdd: %s\n", msg);
        }
        client_response_free(&r);
        return o;
    }
    registry *g = registry_open(db, STORE_READONLY, NULL, &e);
    store_conn *c = g ? store_reader(registry_store(g), &e) : NULL;
    model_row row = {0};
    int found = c ? models_latest(c, attribute, &row, &e) : -1;
    if (c)
        store_release(registry_store(g), c);
    registry_close(g);
    json_t *o = found == 1 ? json_pack("{s:I, s:o}", "version", (json_int_t)row.version, "evaluation",
                                       json_loads(row.evaluation, 0, NULL)) : NULL;
    if (found < 0)
        fprintf(stderr, "swkdd: %s\n", e.text);
    else if (found == 0)
        fprintf(stderr, "swkdd: %s: no %s model stored yet\n", db, attribute);
    model_row_free(&row);
    return o;
}

/* One curve per evaluated reading; arrays owned by the caller (free fpr[i], tpr[i]). */
static int curves_of(const json_t *readings, roc_curve *cv, double **fpr, double **tpr)
{
    size_t i, j;
    json_t *r, *pt;
    int n = 0;
    json_array_foreach(readings, i, r) {
        if (n >= 8)
            break;
        const json_t *roc = json_object_get(r, "roc"), *iv = json_object_get(r, "auc_interval");
        size_t m = json_array_size(roc);
        fpr[n] = malloc((m ? m : 1) * sizeof(double));
        tpr[n] = malloc((m ? m : 1) * sizeof(double));
        if (!fpr[n] || !tpr[n])
            return -1;
        json_array_foreach(roc, j, pt) {
            fpr[n][j] = json_number_value(json_array_get(pt, 0));
            tpr[n][j] = json_number_value(json_array_get(pt, 1));
        }
        cv[n] = (roc_curve){json_string_value(json_object_get(r, "reading")), fpr[n], tpr[n], (int)m,
                            json_number_value(json_object_get(r, "auc")),
                            json_number_value(json_array_get(iv, 0)),
                            json_number_value(json_array_get(iv, 1))};
        printf("%-10s AUC %.3f  (95 %% interval %.3f-%.3f)\n", cv[n].name, cv[n].auc, cv[n].auc_lo,
               cv[n].auc_hi);
        n++;
    }
    return n;
}

int cmd_roc(int argc, char **argv)
{
    const char *server = NULL, *db = NULL, *attribute = "sex", *png = NULL;
    cli_option opts[] = {{"server", OPT_STRING, &server, 0, 0}, {"db", OPT_STRING, &db, 0, 0},
                         {"attribute", OPT_STRING, &attribute, 0, 0},
                         {"png", OPT_STRING, &png, 0, 0}, {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!pos)
        return EXIT_FAIL;
    int npos = 0, rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc == 0 && (npos != 0 || !!server == !!db || !png)) {
        fprintf(stderr, "swkdd roc: give --png OUT and exactly one of --server, --db\n%s", USAGE);
        rc = EXIT_USAGE;
    }
    json_t *o = rc == 0 ? fetch(server, db, attribute) : NULL;
    if (rc == 0 && !o)
        rc = EXIT_FAIL;
    roc_curve cv[8];
    double *fpr[8] = {0}, *tpr[8] = {0};
    int n = o ? curves_of(json_object_get(json_object_get(o, "evaluation"), "readings"), cv, fpr, tpr) : 0;
    if (rc == 0 && n <= 0) {
        fprintf(stderr, "swkdd: the model holds no ROC curves\n");
        rc = EXIT_FAIL;
    }
    char title[96];
    snprintf(title, sizeof title, "%.30s MODEL VERSION %lld", attribute,
             o ? (long long)json_integer_value(json_object_get(o, "version")) : 0LL);
    roc_panel panel = {title, cv, n};
    if (rc == 0 && roc_plot_png(png, &panel, 1) < 0) {
        fprintf(stderr, "swkdd: %s: cannot write the PNG\n", png);
        rc = EXIT_FAIL;
    }
    for (int i = 0; i < 8; i++)
        free(fpr[i]), free(tpr[i]);
    json_decref(o);
    free(pos);
    return rc < 0 ? EXIT_OK : rc;
}
