/*
 * record.h — a skull record as the service sees it: metadata, evidence file, descriptor.
 *
 * Shared by the store (rows), the index (what filters look at), the routes (JSON) and the
 * command line. Metadata is validated here, once, whether it comes from query
 * parameters, a multipart "metadata" part, a JSON body or a bulk-job manifest.
 */
#ifndef SWKDD_RECORD_H
#define SWKDD_RECORD_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "ids_time.h"
#include "swkdd.h"
#include "text_check.h"

#define SKULL_ID_SIZE OPAQUE_ID_SIZE
#define META_TEXT_MAX 4096 /* longest label / case number / population / tag, in bytes */
#define META_NOTES_MAX 65536
#define META_TAGS_MAX 64

/* Which metadata fields a skull_meta carries (a patch sets only some). */
enum {
    META_LABEL = 1 << 0,
    META_CASE_NUMBER = 1 << 1,
    META_SEX = 1 << 2,
    META_AGE = 1 << 3,
    META_POPULATION = 1 << 4,
    META_NOTES = 1 << 5,
    META_TAGS = 1 << 6,
    META_ALL = (1 << 7) - 1
};

/* Descriptive metadata. A field whose bit is in `set` but whose pointer is NULL (or,
 * for age, has_age == 0) is cleared by a patch. tags is a JSON array of strings. */
typedef struct {
    unsigned set;
    char *label, *case_number, *sex, *population, *notes;
    double age;
    int has_age;
    json_t *tags; /* owned; NULL = [] */
} skull_meta;

void meta_init(skull_meta *m);
void meta_free(skull_meta *m);
int meta_copy(skull_meta *dst, const skull_meta *src, swkdd_error *e);
/* Overlays the fields set in `patch` on `base` (for PATCH and manifest defaults). */
int meta_apply(skull_meta *base, const skull_meta *patch, swkdd_error *e);

/* Parses a JSON object of metadata. Unknown keys are an error (a typo must not silently
 * drop evidence metadata); `null` clears a field. */
int meta_from_json(const json_t *obj, skull_meta *out, swkdd_error *e);
/* One query parameter / form field / CSV column; returns 1 if `key` is a metadata key,
 * 0 if not (the caller decides whether that is an error), -1 on a bad value. tags is
 * comma- or semicolon-separated here. */
int meta_set_text(skull_meta *m, const char *key, const char *value, swkdd_error *e);
/* Adds the set fields to obj (absent ones as null when all_fields). */
void meta_to_json(const skull_meta *m, json_t *obj, int all_fields, int *bad); /* json_build.h */
/* The tags as compact JSON text ("[]" when none); malloc'ed. */
char *meta_tags_text(const skull_meta *m);
int meta_has_tag(const skull_meta *m, const char *tag);

/* A new record to store. mesh_bytes NULL = enrolled from a descriptor (no original). */
typedef struct {
    char id[SKULL_ID_SIZE];
    const char *source;       /* "upload", "descriptor", "job", "cli" */
    skull_meta meta;
    const void *mesh_bytes;
    size_t mesh_size;
    char mesh_sha256[65];     /* "" when no original */
    const char *mesh_name;    /* original file name, may be NULL */
    const char *mesh_format;  /* "obj", ... may be NULL */
    json_t *stats;            /* mesh stats object (borrowed; required: NULL fails the insert) */
    json_t *timings;          /* may be NULL (borrowed) */
    const swkdd_descriptor *descriptor;
    const char *descriptor_origin; /* "computed" (NULL), "imported_checked",
                                      "imported_unchecked" (schema/009) */
    char created_at[TIME_SIZE];
} skull_new;

/* A stored record. descriptor is filled only when asked for. */
typedef struct {
    int64_t pk;
    char id[SKULL_ID_SIZE];
    skull_meta meta;
    char created_at[TIME_SIZE], updated_at[TIME_SIZE];
    char *source, *mesh_sha256, *mesh_name, *mesh_format;
    char *descriptor_origin; /* how the descriptor was made (skull_new) */
    int64_t mesh_size;
    int has_original;
    json_t *stats, *params, *timings;
    int version;
    char descriptor_sha256[65];
    swkdd_descriptor *descriptor;
} skull_record;

void record_free(skull_record *r);
/* The API form of a record; with the full descriptor (the `swkdd describe --json`
 * object) when with_descriptor and r->descriptor is set. New reference. */
json_t *record_to_json(const skull_record *r, int with_descriptor);
/* The record's warnings (its "warnings"), derived as the command line derives them
 * (swkdd.h "Warnings"): from the stored stats (what the spectral step used, the open
 * border) and the record's own parameters. New reference. */
json_t *record_warnings(const skull_record *r);
/* The same from a row's stored stats and parameters alone (either may be NULL). */
json_t *warnings_of_row(const json_t *stats, const json_t *params);
/* The same as swkdd_warnings bits. */
unsigned record_warning_bits(const skull_record *r);

/* Parameters as stored in the database: descriptor_json.h's params_to_json, read back. */
int params_from_json_obj(const json_t *o, swkdd_params *p, int *version, swkdd_error *e);
/* The same object as compact JSON text with sorted keys: the form of the database's own
 * parameters (meta) and of a re-description's target and staged rows, so that equal
 * parameters give equal text. malloc'ed; NULL when out of memory. */
char *params_text(const swkdd_params *p, int version);

/* Vectors as little-endian IEEE doubles (the BLOB form); sizes in doubles. */
void doubles_to_le(const double *x, size_t n, unsigned char *out);
void doubles_from_le(const unsigned char *in, size_t n, double *x);
/* A descriptor as its stored BLOBs in one malloc'ed buffer: the SWKDD_VARIANT_COUNT vectors
 * (*bins doubles each, in swkdd_variant order), then the *k eigenvalues, all little-endian.
 * NULL when out of memory. What skull_vectors, skull_spectra and the re-description's
 * staging rows hold. */
unsigned char *descriptor_blobs(const swkdd_descriptor *d, int *bins, int *k);
/* SHA-256 over the little-endian bytes of the three vectors: the identity of a
 * descriptor-only record. */
void descriptor_sha256(const swkdd_descriptor *d, char hex[65]);

#endif
