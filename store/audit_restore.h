/*
 * audit_restore.h — the audit row of `swkdd restore`, written into the restored copy.
 *
 * A restore rolls the audit log back to the backup's moment, so the row that says so
 * must be in the database that is put in place, not in the one replaced: it is written
 * into the verified copy before the rename that puts the copy in place, so a restored
 * database is never in service without it.
 */
#ifndef SWKDD_AUDIT_RESTORE_H
#define SWKDD_AUDIT_RESTORE_H

#include <stdint.h>

#include "swkdd.h"

/* The audit log's extent: rows and the last id (append sequence); both 0 when empty. */
typedef struct {
    int64_t rows, last;
} audit_head;

typedef struct {
    const char *backup;      /* the backup file, as given */
    int64_t backup_size;     /* bytes */
    char backup_sha256[65];  /* of the file's bytes */
    int backup_schema;       /* its PRAGMA user_version */
    int backup_has_audit;    /* 0: older than schema 002, no audit log */
    audit_head backup_head;
    const char *replaced;    /* where the replaced database is kept, NULL = none replaced */
    int replaced_has_audit;  /* 0: no audit log, or it could not be read */
    audit_head replaced_head;
} restore_facts;

/* Size and SHA-256 of a file, read through once. */
int audit_restore_hash(const char *path, restore_facts *f, swkdd_error *e);
/* The audit head of a database file, opened read-only; 1 when it has an audit log, 0 when
 * not (or when it cannot be read: the replaced database may be damaged). */
int audit_restore_head(const char *db, audit_head *h);
/* Migrates copy (a verified restore copy, not yet in place) to this binary's schema and
 * appends the restore row to it, attributed to local:USER, then checkpoints it back into
 * one file. */
int audit_restore_record(const char *copy, const restore_facts *f, swkdd_error *e);

#endif
