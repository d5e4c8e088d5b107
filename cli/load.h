/*
 * load.h — getting descriptors into the command line: a file is either a mesh (computed
 * now) or the JSON that `swkdd describe --json` wrote (read back, not recomputed).
 */
#ifndef SWKDD_LOAD_H
#define SWKDD_LOAD_H

#include <jansson.h>
#include <stddef.h>

#include "swkdd.h"

/* Reads a whole file ("-" is standard input) into a malloc'ed buffer with a NUL after
 * the last byte. */
int cli_read_file(const char *path, char **data, size_t *size, swkdd_error *error);

/* 1 if the bytes look like a JSON object (first non-blank byte is '{'). */
int cli_looks_like_json(const char *data, size_t size);

/* The descriptor of a mesh or descriptor-JSON file. read_ms: the file read time;
 * format: "obj", ..., or "json" (static string). */
swkdd_descriptor *cli_load_descriptor(const char *path, const swkdd_params *params,
                                      double *read_ms, const char **format,
                                      swkdd_error *error);

/* "swkdd: FILE: warning: CODE: text" on stderr for each warning of d (swkdd.h,
 * "Warnings"); cli_load_descriptor already does this for what it loads. */
void cli_print_warnings(const char *path, const swkdd_descriptor *d);
/* The same for a [{"code", "message"}] list, e.g. from the daemon's answer. */
void cli_print_warning_list(const char *path, const json_t *list);
/* "swkdd: FILE: text (line L, byte B)" on stderr. */
void cli_print_error(const char *path, const swkdd_error *error);
/* The exit code an error maps to: 3 bad input, 2 usage, 1 otherwise. */
int cli_exit_code(const swkdd_error *error);

#endif
