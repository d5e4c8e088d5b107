/*
 * descriptor_json.h — the JSON form of a descriptor, as `swkdd describe --json` writes it.
 *
 * Shared by the command line and the daemon: the daemon accepts exactly this object on
 * POST /v1/skulls and returns it inside skull records.
 *
 *   { "file", "format", "mesh": {...stats...}, "params": {k, energies, wks_variance,
 *     samples, bins, laplacian, version}, "warnings": [{code, message}],
 *     "eigenvalues": [k], "swkdd": [I],
 *     "wkdd_cdf": [I], "wkdd_svd": [I], "spectrum": [I] (recomputed from the eigenvalues
 *     when read; one given must agree), "timings_ms": {read, laplacian, eigs,
 *     descriptor, total} }
 */
#ifndef SWKDD_DESCRIPTOR_JSON_H
#define SWKDD_DESCRIPTOR_JSON_H

#include <jansson.h>

#include "swkdd.h"

/* file and format may be NULL (then omitted). read_ms is the caller's file read time,
 * added to the parse/clean/simplify time in timings_ms.read. New reference. */
json_t *descriptor_to_json(const swkdd_descriptor *d, const char *file, const char *format,
                           double read_ms);
/* The descriptor's warnings (swkdd.h, "Warnings") as [{"code", "message"}], [] when
 * none. Derived, never read back. New reference. */
json_t *warnings_to_json(const swkdd_mesh_stats *stats, const swkdd_params *params);
/* warnings_to_json for a descriptor's own stats and parameters. */
json_t *descriptor_warnings_json(const swkdd_descriptor *d);
/* The same for a descriptor known by its stats as mesh_stats_to_json wrote them (a
 * stored record's; fields it lacks are unknown and raise nothing) and its sample count. */
json_t *warnings_of_stats(const json_t *mesh_stats, int samples);
/* The same warnings as swkdd_warnings bits (what the wider search is decided on). */
unsigned warning_bits_of_stats(const json_t *mesh_stats, int samples);
/* The same for a descriptor known only by the vertices its spectral step used and its
 * sample count (0 = unknown, which raises nothing): what job entries and index rows keep. */
json_t *warnings_of_counts(size_t vertices, int samples);
/* Appends d's warnings to list, each with "file" added when file is not NULL. */
int warnings_append(json_t *list, const char *file, const swkdd_descriptor *d); /* -1: out of memory */
/* Every stage's timings as {"parse", "clean", ..., "total"} milliseconds: what a record
 * stores. New reference. */
json_t *timings_json(const swkdd_timings *t);
/* The "params" object (with the format version): also the form in which the database
 * keeps its parameters and every record's. New reference. */
json_t *params_to_json(const swkdd_params *p, int version);
/* Only the stats as the "mesh" object. New reference. */
json_t *mesh_stats_to_json(const swkdd_mesh_stats *s);
/* Parses the object back; checks version, parameters and vector lengths, and rejects
 * non-finite numbers. Unknown fields are ignored. NULL with the error filled. */
swkdd_descriptor *descriptor_from_json(const json_t *obj, swkdd_error *error);

#endif
