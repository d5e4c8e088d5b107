/*
 * options.h — a small, strict long-option parser for the subcommands.
 *
 * `--name value` and `--name=value`; unknown options, missing or malformed values and
 * out-of-range numbers are usage errors (exit 2) with a message naming the option.
 */
#ifndef SWKDD_OPTIONS_H
#define SWKDD_OPTIONS_H

#include <stddef.h>

#include "swkdd.h"

typedef enum { OPT_FLAG, OPT_INT, OPT_SIZE, OPT_DOUBLE, OPT_STRING } opt_kind;

typedef struct {
    const char *name; /* without the leading "--" */
    opt_kind kind;
    void *target;     /* int* (FLAG, INT), size_t*, double*, const char** */
    double min, max;  /* range for numbers */
} cli_option;

/* Parses argv[1..]; positional arguments are collected in order into `positional`
 * (room for argc entries). Returns 0, or EXIT_USAGE after printing the problem, or -1
 * when --help was asked (usage printed, caller exits 0). */
int cli_parse(int argc, char **argv, const cli_option *opts, char **positional, int *npos,
              const char *usage);

/* The descriptor parameter options every computing subcommand shares. */
typedef struct {
    swkdd_params params;
    const char *components;
    const char *laplacian;
    const char *cdf_range;
    const char *spectrum_mass;
    const char *holes;
    const char *fairing;
} cli_param_options;

/* Appends the shared parameter options to `opts` at index *n (room for 12 more and the
 * terminator). */
void cli_param_options_add(cli_param_options *po, cli_option *opts, int *n);
/* Resolves the string options into params; EXIT_USAGE on a bad value. */
int cli_param_options_finish(cli_param_options *po);

#define CLI_PARAM_USAGE                                                                     \
    "  --k N              eigenpairs (default 100)\n"                                       \
    "  --samples M        sample points (default 1000)\n"                                   \
    "  --bins I           descriptor length (default 64)\n"                                 \
    "  --energies E       WKS energies (default 100)\n"                                     \
    "  --wks-variance V   WKS variance factor (default 6)\n"                                \
    "  --components glued|largest|all   pieces: glued where they touch (default),\n"   \
    "                     the largest only, or all apart\n"  \
    "  --laplacian cotan|intrinsic   the operator (default: cotan)\n"                       \
    "  --cdf-range zero|min   wkdd_cdf thresholds start at distance 0 (default) or at\n"   \
    "                     the closest pair of samples (SPEC 7 literally)\n"             \
    "  --max-vertices N   simplify meshes above N vertices first (0 = never)\n"           \
    "  --spectrum-mass mixed|lumped   the spectrum's eigenvalues under the mixed mass\n"  \
    "                     (default) or the lumped one as solved (docs/method.md)\n"  \
    "  --holes capped|open   close the open borders before the spectrum (default) or\n" \
    "                     leave them open (docs/method.md \"Capped holes\")\n" \
    "  --fairing implicit|none   fair the surface before the spectrum (default) or\n"  \
    "                     take its vertices as they are (docs/method.md \"Fairing\")\n"

#endif
