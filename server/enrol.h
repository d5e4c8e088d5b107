/*
 * enrol.h — the one way a mesh becomes a record: SHA-256 -> duplicate check -> describe
 * -> record -> index -> audit, for POST /v1/skulls (server/routes_skulls.c), the bulk-job
 * runner (server/jobs.c) and `swkdd enroll --db` (cli/cmd_enroll.c).
 *
 * What differs between them is passed in: the record's source, the read limits, the
 * metadata, and a hook that writes, in the record's own transaction, what the caller
 * owes beside it (the request's audit row, the job entry marked done with the job's
 * audit row, the local user's audit row). Everything stored is decided here once: the
 * format is the one the core read the bytes as, the timings are every stage's.
 */
#ifndef SWKDD_ENROL_H
#define SWKDD_ENROL_H

#include <jansson.h>

#include "registry.h"
#include "swkdd.h"

/* What the hook is told about the record being written. */
typedef struct {
    const char *sha;        /* the mesh's SHA-256, hex */
    const json_t *warnings; /* the descriptor's warnings, [{code, message}] */
    double compute_ms;      /* how long describing took */
    const char *origin;     /* how the descriptor was made: "computed", "imported_checked",
                               "imported_unchecked" (record.h) */
} enrol_facts;

/* Runs inside the record's transaction after it is written; a failure rolls it back. */
typedef int (*enrol_hook)(store_conn *c, void *ctx, const char *id, const enrol_facts *facts,
                          swkdd_error *e);

typedef struct {
    const char *source;              /* "upload", "job", "cli" */
    const void *bytes;
    size_t size;
    const char *name;                /* the original file name, or NULL */
    swkdd_format hint;               /* the format when the content does not say */
    const swkdd_read_limits *limits; /* NULL: the core's defaults */
    const skull_meta *meta;          /* borrowed */
    const char *sha;                 /* the bytes' SHA-256 when the caller has it, else NULL */
    enrol_hook hook;                 /* may be NULL */
    void *hook_ctx;
    /* A descriptor computed elsewhere for these bytes (borrowed; NULL = describe here),
     * already checked by the caller (enrol_import.h), and what the record says of it. */
    const swkdd_descriptor *descriptor;
    const char *descriptor_origin;   /* "imported_checked" or "imported_unchecked" */
} enrol_request;

typedef enum {
    ENROL_STORED,    /* a new record: id */
    ENROL_DUPLICATE, /* these bytes are already record id */
    ENROL_REJECTED,  /* the mesh could not be described: error */
    ENROL_FAILED     /* it could not be stored: error (APP_ERR_DISK_FULL, ...) */
} enrol_outcome;

typedef struct {
    enrol_outcome outcome;
    char id[SKULL_ID_SIZE];
    char sha[65];
    int described;     /* whether describing ran (ok or not), for the metrics */
    double started_ms; /* wall_ms() when describing started */
    double compute_ms; /* how long it took */
    json_t *timings;   /* STORED: the timings stored with the record (owned) */
    json_t *warnings;  /* STORED: the descriptor's warnings (owned) */
    swkdd_error error; /* REJECTED, FAILED: why */
} enrol_result;

/* Enrols one mesh; the outcome says what happened (nothing is returned as an error). */
void enrol_mesh(registry *reg, const enrol_request *rq, enrol_result *out);
void enrol_result_free(enrol_result *r);

#endif
