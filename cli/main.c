/*
 * main.c — the `swkdd` binary: dispatches to a subcommand.
 */
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "threads.h"
#include "swkdd.h"
#include "json_build.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
    {"describe", cmd_describe, "the SWKDD descriptor of a mesh, or of a collection (--out)"},
    {"compare", cmd_compare, "the similarity of two skulls"},
    {"matrix", cmd_matrix, "the similarity matrix of many skulls (table, TSV, JSON, PNG)"},
    {"align", cmd_align, "superimpose two skulls and measure their surface distances"},
    {"serve", cmd_serve, "run the similarity search daemon"},
    {"enroll", cmd_enroll, "enrol meshes into a daemon or a database"},
    {"search", cmd_search, "rank the enrolled skulls by similarity to a mesh"},
    {"estimate", cmd_estimate, "estimate the sex of a skull from the labelled records"},
    {"roc", cmd_roc, "the sex model's cross-validated ROC curves (PNG)"},
    {"backup", cmd_backup, "a consistent copy of a database, while the daemon runs"},
    {"restore", cmd_restore, "put a backup back in place of a database"},
    {"keys", cmd_keys, "create, list and revoke API keys"},
    {"audit", cmd_audit, "show the audit log (who did what, when)"},
};

static void print_usage(FILE *out)
{
    fprintf(out, "usage: swkdd COMMAND [options]   (swkdd COMMAND --help for details)\n\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\nExit codes: 0 success, 1 failure, 2 usage error, 3 bad input.\n");
}

int main(int argc, char **argv)
{
    json_alloc_install(); /* before any thread and any JSON: jb_dumps's check (json_build.h) */
    compute_threads_configure(); /* the math libraries single-threaded (threads.h) */
    if (argc < 2) {
        print_usage(stderr);
        return EXIT_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        print_usage(stdout);
        return EXIT_OK;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("swkdd descriptor format %d\n", SWKDD_FORMAT_VERSION);
        printf("libswkdd %s\n", swkdd_version());
        return EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "swkdd: unknown command '%s'\n", argv[1]);
    print_usage(stderr);
    return EXIT_USAGE;
}
