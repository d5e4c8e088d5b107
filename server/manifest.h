/*
 * manifest.h — the metadata of a bulk job's files: manifest.csv or manifest.json.
 *
 * CSV: a header row naming the columns, one of them "file"; the others are metadata
 * keys (label, case_number, sex, age, population, notes, tags with ";" or ","
 * between tags). RFC 4180 quoting; a UTF-8 byte-order mark is skipped.
 * JSON: an array of objects with "file" and metadata fields, or an object mapping
 * file names to metadata objects. Unknown columns or fields are errors that name them.
 */
#ifndef SWKDD_MANIFEST_H
#define SWKDD_MANIFEST_H

#include "json_limits.h"
#include "record.h"

typedef struct {
    char *file;
    skull_meta meta;
    int used; /* matched to an archive entry: its index + 1 (a row labels one entry) */
} manifest_row;

typedef struct {
    manifest_row *rows;
    int count;
} manifest;

int manifest_parse_csv(const char *text, size_t size, manifest *m, swkdd_error *e);
/* limits NULL = the defaults of json_limits.h */
int manifest_parse_json(const char *text, size_t size, const json_limits *limits, manifest *m,
                        swkdd_error *e);
void manifest_free(manifest *m);
/* The row for an archive entry: the exact path, else a unique base-name match. */
manifest_row *manifest_find(manifest *m, const char *entry_name);

#endif
