/*
 * commands.h — the subcommands of the one `swkdd` binary.
 *
 * Each takes the arguments after its name (argv[0] is the subcommand name) and returns
 * the process exit code: 0 success, 1 other failure, 2 usage error, 3 bad input (with a
 * message on stderr that starts "swkdd: FILE:").
 */
#ifndef SWKDD_COMMANDS_H
#define SWKDD_COMMANDS_H

#include "swkdd.h"

enum { EXIT_OK = 0, EXIT_FAIL = 1, EXIT_USAGE = 2, EXIT_BADINPUT = 3 };

int cmd_describe(int argc, char **argv); /* cli/cmd_describe.c */
int cmd_compare(int argc, char **argv);  /* cli/cmd_compare.c */
int cmd_matrix(int argc, char **argv);   /* cli/cmd_matrix.c */
int cmd_align(int argc, char **argv);    /* cli/cmd_align.c */
int cmd_serve(int argc, char **argv);    /* cli/cmd_serve.c */
int cmd_enroll(int argc, char **argv);   /* cli/cmd_enroll.c */
int cmd_search(int argc, char **argv);   /* cli/cmd_search.c */
int cmd_backup(int argc, char **argv);   /* cli/cmd_backup.c */
int cmd_restore(int argc, char **argv);  /* cli/cmd_restore.c */
int cmd_keys(int argc, char **argv);     /* cli/cmd_keys.c */
int cmd_audit(int argc, char **argv);    /* cli/cmd_audit.c */
int cmd_estimate(int argc, char **argv); /* cli/cmd_estimate.c */
int cmd_roc(int argc, char **argv);      /* cli/cmd_roc.c */

/* The exit status for an error of store/dbcopy.h (backup, restore): 3 bad input, 1
 * failure (cli/cmd_backup.c). */
int dbcopy_exit_code(const swkdd_error *e);

#endif
