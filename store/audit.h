/*
 * audit.h — the chain of custody: append-only audit rows (the audit tables, schemas 002
 * and 003).
 *
 * Changes write their row inside their own transaction (audit_write, or audit_hook as a
 * registry_hook), so an acknowledged change is always audited and a rolled-back one never
 * is. Reads (search, compare, export) and refused attempts write theirs in a transaction
 * of their own just before the answer goes out (audit_append). Used by the daemon and by
 * the command line (`swkdd keys`, `swkdd enroll --db`, `swkdd audit`, `swkdd restore`).
 */
#ifndef SWKDD_AUDIT_H
#define SWKDD_AUDIT_H

#include <jansson.h>
#include <stdint.h>

#include "store.h"

#define AUDIT_TARGETS_MAX 4

typedef struct {
    const char *key_name;   /* the API key's name, "anonymous" or "local:USER" */
    const char *client;     /* the client's address; "local" for the command line */
    const char *request_id; /* NULL outside the daemon */
    const char *action;     /* enrol, patch, delete, search, compare, export, job_create,
                               job_cancel, key_create, key_revoke, restore,
                               redescribe */
    const char *case_number; /* the case/reference number given, NULL = none */
    int status;             /* the HTTP status of the answer */
    const char *targets[AUDIT_TARGETS_MAX];
    int ntargets;
    const char *query_sha256; /* searches */
    const json_t *top_ids;    /* searches: the ids returned, best first (borrowed) */
    const char *mesh_sha256;  /* enrolments, exports: the evidence hash */
    const json_t *detail;     /* a JSON object for the detail column, or NULL (borrowed) */
    const char *proxy;        /* the trusted proxy the request came through, when client
                                 is the address it forwarded: detail "proxy" */
    const char *forwarded;    /* why a trusted proxy's X-Forwarded-For was not used (client
                                 is then the proxy): detail "forwarded_for" */
    const json_t *warnings;   /* what the action rested on that carried warnings, as
                                 {"record"|"query"|"a"|"b": [codes]}: detail "warnings"
                                 (borrowed; NULL = none) */
} audit_entry;

/* Writes the row inside the caller's transaction on the writer connection; first_target
 * (may be NULL) goes before the entry's targets (the id the change just created). */
int audit_write(store_conn *w, const audit_entry *a, const char *first_target, swkdd_error *e);
/* Adds `what`: [the codes of warnings] to *obj (created when needed) if warnings, a
 * [{"code", ...}] list, is not empty: the audit keeps codes, the messages are derived.
 * warnings NULL means the list could not be made; then, or when out of memory here, *obj
 * becomes json_false(), which fails the row's write instead of leaving the gap unseen. */
void audit_add_warnings(json_t **obj, const char *what, const json_t *warnings);
/* audit_write as a registry_hook: ctx is the audit_entry, id the record's id. */
int audit_hook(store_conn *w, void *entry, const char *id, swkdd_error *e);
/* The enrolment of a bulk-job entry, attributed to whoever created the job (from the
 * job_create row); inside the entry's transaction. An imported descriptor's origin
 * ("imported_checked", "imported_unchecked") goes into detail "descriptor"; "computed" or
 * NULL adds nothing. */
int audit_write_job_entry(store_conn *w, int64_t job_pk, const char *skull_id,
                          const char *mesh_sha256, const json_t *warnings,
                          const char *descriptor_origin, swkdd_error *e);
/* The row in a transaction of its own. Reads take synchronous=NORMAL for it: in WAL mode
 * a committed row survives a crash of the process, and the next change's fsync makes it
 * survive power loss too, without an fsync on every search. */
int audit_append(store *st, const audit_entry *a, swkdd_error *e);

typedef struct {
    const char *since, *until; /* ISO 8601 UTC text: since <= time < until */
    const char *key, *action, *target;
    int64_t after;             /* rows with id > after (paging) */
    int limit;                 /* 1..1000 */
} audit_filter;

/* Rows oldest first, as JSON objects; *next is the id to pass as `after` for the next
 * page, 0 when there is none. New reference, NULL on error. */
json_t *audit_query(store_conn *c, const audit_filter *f, int64_t *next, swkdd_error *e);
/* "local:USER" (the effective user) for changes made on the database file directly. */
void audit_local_name(char out[64]);
/* The action names (NULL-terminated) and a check. */
extern const char *const AUDIT_ACTIONS[];
int audit_action_valid(const char *action);

#endif
