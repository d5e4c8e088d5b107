/*
 * options.c — the subcommands' option parser (see options.h).
 */
#include "options.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"

static const cli_option *find_option(const cli_option *opts, const char *name, size_t len)
{
    for (; opts->name; opts++)
        if (strlen(opts->name) == len && !strncmp(opts->name, name, len))
            return opts;
    return NULL;
}

static int usage_error(const char *usage, const char *fmt, const char *what)
{
    fprintf(stderr, "swkdd: ");
    fprintf(stderr, fmt, what);
    fprintf(stderr, "\n%s", usage);
    return EXIT_USAGE;
}

static int set_value(const cli_option *o, const char *value, const char *usage)
{
    char *end = NULL;
    errno = 0;
    if (o->kind == OPT_STRING) {
        *(const char **)o->target = value;
        return 0;
    }
    double x = strtod(value, &end);
    if (errno || end == value || *end || !isfinite(x) || x < o->min || x > o->max) {
        fprintf(stderr, "swkdd: --%s: '%s' is not a number in [%g, %g]\n%s", o->name, value,
                o->min, o->max, usage);
        return EXIT_USAGE;
    }
    if (o->kind != OPT_DOUBLE && x != floor(x)) {
        fprintf(stderr, "swkdd: --%s: '%s' is not a whole number\n%s", o->name, value, usage);
        return EXIT_USAGE;
    }
    if (o->kind == OPT_INT)
        *(int *)o->target = (int)x;
    else if (o->kind == OPT_SIZE)
        *(size_t *)o->target = (size_t)x;
    else
        *(double *)o->target = x;
    return 0;
}

int cli_parse(int argc, char **argv, const cli_option *opts, char **positional, int *npos,
              const char *usage)
{
    *npos = 0;
    int only_positional = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (only_positional || a[0] != '-' || !strcmp(a, "-")) {
            positional[(*npos)++] = argv[i];
            continue;
        }
        if (!strcmp(a, "--")) {
            only_positional = 1;
            continue;
        }
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(usage, stdout);
            return -1;
        }
        if (a[1] != '-')
            return usage_error(usage, "unknown option '%s'", a);
        const char *name = a + 2, *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        const cli_option *o = find_option(opts, name, len);
        if (!o)
            return usage_error(usage, "unknown option '%s'", a);
        if (o->kind == OPT_FLAG) {
            if (eq)
                return usage_error(usage, "option '%s' takes no value", a);
            *(int *)o->target = 1;
            continue;
        }
        const char *value = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
        if (!value)
            return usage_error(usage, "option '%s' needs a value", a);
        int rc = set_value(o, value, usage);
        if (rc)
            return rc;
    }
    return 0;
}

void cli_param_options_add(cli_param_options *po, cli_option *opts, int *n)
{
    swkdd_params_init(&po->params);
    po->components = NULL;
    po->laplacian = NULL;
    po->cdf_range = NULL;
    po->spectrum_mass = NULL;
    po->holes = NULL;
    po->fairing = NULL;
    swkdd_params *p = &po->params;
    cli_option add[] = {
        {"k", OPT_INT, &p->k, 3, 2000},
        {"samples", OPT_INT, &p->samples, 2, 20000},
        {"bins", OPT_INT, &p->bins, 2, 4096},
        {"energies", OPT_INT, &p->energies, 2, 100000},
        {"wks-variance", OPT_DOUBLE, &p->wks_variance, 1e-6, 1000},
        {"components", OPT_STRING, &po->components, 0, 0},
        {"laplacian", OPT_STRING, &po->laplacian, 0, 0},
        {"cdf-range", OPT_STRING, &po->cdf_range, 0, 0},
        {"max-vertices", OPT_SIZE, &p->max_vertices, 0, 1e9},
        {"spectrum-mass", OPT_STRING, &po->spectrum_mass, 0, 0},
        {"holes", OPT_STRING, &po->holes, 0, 0},
        {"fairing", OPT_STRING, &po->fairing, 0, 0},
    };
    for (size_t i = 0; i < sizeof add / sizeof add[0]; i++)
        opts[(*n)++] = add[i];
    opts[*n] = (cli_option){0};
}

int cli_param_options_finish(cli_param_options *po)
{
    if (po->components &&
        swkdd_components_from_name(po->components, &po->params.components) < 0) {
        fprintf(stderr, "swkdd: --components: '%s' is not 'glued', 'largest' or 'all'\n",
                po->components);
        return EXIT_USAGE;
    }
    if (po->laplacian && swkdd_laplacian_from_name(po->laplacian, &po->params.laplacian) < 0) {
        fprintf(stderr, "swkdd: --laplacian: '%s' is not 'cotan' or 'intrinsic'\n",
                po->laplacian);
        return EXIT_USAGE;
    }
    if (po->cdf_range && swkdd_cdf_range_from_name(po->cdf_range, &po->params.cdf_range) < 0) {
        fprintf(stderr, "swkdd: --cdf-range: '%s' is not 'zero' or 'min'\n", po->cdf_range);
        return EXIT_USAGE;
    }
    if (po->spectrum_mass &&
        swkdd_spectrum_mass_from_name(po->spectrum_mass, &po->params.spectrum_mass) < 0) {
        fprintf(stderr, "swkdd: --spectrum-mass: '%s' is not 'mixed' or 'lumped'\n",
                po->spectrum_mass);
        return EXIT_USAGE;
    }
    if (po->holes && swkdd_holes_from_name(po->holes, &po->params.holes) < 0) {
        fprintf(stderr, "swkdd: --holes: '%s' is not 'capped' or 'open'\n", po->holes);
        return EXIT_USAGE;
    }
    if (po->fairing && swkdd_fairing_from_name(po->fairing, &po->params.fairing) < 0) {
        fprintf(stderr, "swkdd: --fairing: '%s' is not 'implicit' or 'none'\n", po->fairing);
        return EXIT_USAGE;
    }
    swkdd_error err;
    if (swkdd_params_check(&po->params, &err) < 0) {
        fprintf(stderr, "swkdd: %s\n", err.text);
        return EXIT_USAGE;
    }
    return 0;
}
