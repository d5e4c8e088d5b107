/*
 * cmd_matrix.c — `swkdd matrix FILES...`: the similarity matrix of many skulls as an
 * aligned table, TSV or JSON, and optionally a labelled heat map PNG (paper Figs. 7–8).
 */
#include <jansson.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "descriptor_json.h"
#include "heatmap.h"
#include "load.h"
#include "options.h"
#include "json_build.h"

static const char usage[] =
    "usage: swkdd matrix FILE... [options]\n"
    "The similarity matrix of skulls given as meshes or 'describe --json' files.\n"
    "  --json | --tsv     output format (default: an aligned table)\n"
    "  --png OUT.png      also draw a heat map with labelled rows and columns\n"
    "  --variant NAME     spectrum (default), swkdd, wkdd_cdf or wkdd_svd\n"
    CLI_PARAM_USAGE;

/* The file name without directory and extension, for labels. */
static char *label_of(const char *path)
{
    char *copy = strdup(path), *base = copy ? basename(copy) : NULL;
    char *label = base ? strdup(base) : NULL;
    free(copy);
    char *dot = label ? strrchr(label, '.') : NULL;
    if (dot && dot != label)
        *dot = '\0';
    return label;
}

static void print_table(char **labels, const double *s, int n, int tsv)
{
    int w = 6;
    for (int i = 0; i < n; i++)
        if ((int)strlen(labels[i]) > w)
            w = (int)strlen(labels[i]);
    int cw = w > 10 ? 10 : w; /* column width: long names are cut in the header */
    if (tsv) {
        for (int j = 0; j < n; j++)
            printf("\t%s", labels[j]);
    } else {
        printf("%-*s", w, "");
        for (int j = 0; j < n; j++)
            printf("  %*.*s", cw, cw, labels[j]);
    }
    printf("\n");
    for (int i = 0; i < n; i++) {
        if (tsv)
            printf("%s", labels[i]);
        else
            printf("%-*s", w, labels[i]);
        for (int j = 0; j < n; j++) {
            if (tsv)
                printf("\t%.6f", s[(size_t)i * n + j]);
            else
                printf("  %*.4f", cw, s[(size_t)i * n + j]);
        }
        printf("\n");
    }
}

static void print_json(char **paths, const double *s, int n, const char *variant,
                       json_t *warnings)
{
    json_t *files = json_array(), *rows = json_array();
    for (int i = 0; i < n; i++) {
        json_array_append_new(files, json_string(paths[i]));
        json_t *row = json_array();
        for (int j = 0; j < n; j++)
            json_array_append_new(row, json_real(s[(size_t)i * n + j]));
        json_array_append_new(rows, row);
    }
    json_t *o = json_pack("{s:s, s:o, s:o, s:O}", "variant", variant, "files", files,
                          "similarity", rows, "warnings", warnings);
    char *text = jb_dumps(o, JSON_REAL_PRECISION(17));
    printf("%s\n", text);
    free(text);
    json_decref(o);
}

/* Fills the n x n similarity matrix and appends the inputs' warnings; 0 or an exit
 * code. */
static int similarity_matrix(char **paths, int n, const cli_param_options *po,
                             swkdd_variant variant, double *s, json_t *warnings)
{
    swkdd_descriptor **d = calloc((size_t)n, sizeof *d);
    swkdd_error err;
    int rc = d ? 0 : EXIT_FAIL;
    for (int i = 0; i < n && rc == 0; i++) {
        d[i] = cli_load_descriptor(paths[i], &po->params, NULL, NULL, &err);
        if (!d[i]) {
            cli_print_error(paths[i], &err);
            rc = cli_exit_code(&err);
        } else if (warnings_append(warnings, paths[i], d[i]) < 0) {
            fprintf(stderr, "swkdd: out of memory\n");
            rc = EXIT_FAIL;
        }
    }
    for (int i = 0; i < n && rc == 0; i++) {
        for (int j = i; j < n && rc == 0; j++) {
            double sim = 1.0;
            if (swkdd_compare(d[i], d[j], variant, NULL, &sim, &err) < 0) {
                fprintf(stderr, "swkdd: %s vs %s: %s\n", paths[i], paths[j], err.text);
                rc = cli_exit_code(&err);
            }
            s[(size_t)i * n + j] = s[(size_t)j * n + i] = sim;
        }
    }
    for (int i = 0; d && i < n; i++)
        swkdd_descriptor_free(d[i]);
    free(d);
    return rc;
}

int cmd_matrix(int argc, char **argv)
{
    int json = 0, tsv = 0, npos = 0;
    const char *png = NULL, *variant_name = "spectrum";
    cli_param_options po;
    cli_option opts[20] = {{"json", OPT_FLAG, &json, 0, 0},
                           {"tsv", OPT_FLAG, &tsv, 0, 0},
                           {"png", OPT_STRING, &png, 0, 0},
                           {"variant", OPT_STRING, &variant_name, 0, 0}};
    int n = 4;
    cli_param_options_add(&po, opts, &n);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int rc = pos ? cli_parse(argc, argv, opts, pos, &npos, usage) : EXIT_FAIL;
    swkdd_variant variant = SWKDD_VARIANT_DEFAULT;
    if (rc == 0 && npos < 1) {
        fprintf(stderr, "swkdd: matrix needs at least one file\n%s", usage);
        rc = EXIT_USAGE;
    } else if (rc == 0 && json && tsv) {
        fprintf(stderr, "swkdd: --json and --tsv exclude each other\n%s", usage);
        rc = EXIT_USAGE;
    } else if (rc == 0 && swkdd_variant_from_name(variant_name, &variant) < 0) {
        fprintf(stderr, "swkdd: --variant: '%s' is not spectrum, swkdd, wkdd_cdf or wkdd_svd\n",
                variant_name);
        rc = EXIT_USAGE;
    }
    if (rc == 0)
        rc = cli_param_options_finish(&po);
    double *s = rc == 0 ? calloc((size_t)npos * npos, sizeof *s) : NULL;
    char **labels = rc == 0 ? calloc((size_t)npos, sizeof *labels) : NULL;
    if (rc == 0 && (!s || !labels))
        rc = EXIT_FAIL;
    json_t *warnings = json_array();
    if (rc == 0 && !warnings)
        rc = EXIT_FAIL;
    if (rc == 0)
        rc = similarity_matrix(pos, npos, &po, variant, s, warnings);
    for (int i = 0; rc == 0 && i < npos; i++)
        labels[i] = label_of(pos[i]);
    if (rc == 0) {
        if (json)
            print_json(pos, s, npos, swkdd_variant_name(variant), warnings);
        else
            print_table(labels, s, npos, tsv);
        if (png && heatmap_write_png(png, (const char *const *)labels, s, npos) < 0) {
            fprintf(stderr, "swkdd: %s: cannot write the heat map\n", png);
            rc = EXIT_FAIL;
        }
    }
    for (int i = 0; labels && i < npos; i++)
        free(labels[i]);
    free(labels);
    json_decref(warnings);
    free(s);
    free(pos);
    return rc < 0 ? EXIT_OK : rc;
}
