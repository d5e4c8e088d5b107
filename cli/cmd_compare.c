/*
 * cmd_compare.c — `swkdd compare A B`: the similarity of two skulls, each given as a
 * mesh or as a descriptor JSON file.
 */
#include <stdio.h>
#include <stdlib.h>

#include "commands.h"
#include "descriptor_json.h"
#include "load.h"
#include "options.h"
#include "json_build.h"

static const char usage[] =
    "usage: swkdd compare A B [options]\n"
    "Similarity exp(-d) of two skulls; A and B are meshes or 'describe --json' files.\n"
    "  --json             print similarity, distance and every variant as JSON\n"
    "  --variant NAME     spectrum (default), swkdd, wkdd_cdf or wkdd_svd\n"
    CLI_PARAM_USAGE;

int cmd_compare(int argc, char **argv)
{
    int json = 0, npos = 0;
    const char *variant_name = "spectrum";
    cli_param_options po;
    cli_option opts[16] = {{"json", OPT_FLAG, &json, 0, 0},
                           {"variant", OPT_STRING, &variant_name, 0, 0}};
    int n = 2;
    cli_param_options_add(&po, opts, &n);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int rc = pos ? cli_parse(argc, argv, opts, pos, &npos, usage) : EXIT_FAIL;
    swkdd_variant variant = SWKDD_VARIANT_DEFAULT;
    if (rc == 0 && npos != 2) {
        fprintf(stderr, "swkdd: compare takes two files\n%s", usage);
        rc = EXIT_USAGE;
    }
    if (rc == 0 && swkdd_variant_from_name(variant_name, &variant) < 0) {
        fprintf(stderr, "swkdd: --variant: '%s' is not spectrum, swkdd, wkdd_cdf or wkdd_svd\n",
                variant_name);
        rc = EXIT_USAGE;
    }
    if (rc == 0)
        rc = cli_param_options_finish(&po);
    if (rc) {
        free(pos);
        return rc < 0 ? EXIT_OK : rc;
    }
    swkdd_descriptor *d[2] = {NULL, NULL};
    swkdd_error err;
    for (int i = 0; i < 2 && rc == 0; i++) {
        d[i] = cli_load_descriptor(pos[i], &po.params, NULL, NULL, &err);
        if (!d[i]) {
            cli_print_error(pos[i], &err);
            rc = cli_exit_code(&err);
        }
    }
    double dist[SWKDD_VARIANT_COUNT], sim[SWKDD_VARIANT_COUNT];
    for (int v = 0; v < SWKDD_VARIANT_COUNT && rc == 0; v++) {
        if (swkdd_compare(d[0], d[1], (swkdd_variant)v, &dist[v], &sim[v], &err) < 0) {
            fprintf(stderr, "swkdd: %s vs %s: %s\n", pos[0], pos[1], err.text);
            rc = cli_exit_code(&err);
        }
    }
    if (rc == 0 && json) {
        json_t *variants = json_object();
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            json_object_set_new(variants, swkdd_variant_name((swkdd_variant)v),
                                json_pack("{s:f, s:f}", "similarity", sim[v], "distance",
                                          dist[v]));
        json_t *warnings = json_array();
        int lost = !warnings;
        for (int i = 0; i < 2; i++)
            lost |= warnings_append(warnings, pos[i], d[i]) < 0;
        if (lost) {
            json_decref(warnings);
            json_decref(variants);
        }
        json_t *o = lost ? NULL : json_pack("{s:s, s:s, s:s, s:f, s:f, s:o, s:o}", "a", pos[0], "b", pos[1],
                              "variant", swkdd_variant_name(variant), "similarity",
                              sim[variant], "distance", dist[variant], "variants", variants,
                              "warnings", warnings);
        char *text = o ? jb_dumps(o, JSON_REAL_PRECISION(17)) : NULL;
        if (text) {
            printf("%s\n", text);
        } else {
            fprintf(stderr, "swkdd: out of memory\n");
            rc = EXIT_FAIL;
        }
        free(text);
        json_decref(o);
    } else if (rc == 0) {
        printf("%.6f\n", sim[variant]);
    }
    swkdd_descriptor_free(d[0]);
    swkdd_descriptor_free(d[1]);
    free(pos);
    return rc;
}
