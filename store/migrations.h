/*
 * migrations.h — the schema migrations compiled into the binary.
 *
 * schema/NNN_name.sql are embedded at build time (store/migrations.c), so the daemon
 * works from any directory and can never run with a schema that does not match it.
 */
#ifndef SWKDD_MIGRATIONS_H
#define SWKDD_MIGRATIONS_H

typedef struct {
    int version;      /* the PRAGMA user_version the migration brings the database to */
    const char *name; /* its file name under schema/ */
    const char *sql;  /* NUL-terminated text */
} migration;

/* The migrations in order; *count receives their number. */
const migration *migrations_list(int *count);

#endif
