/*
 * registry_internal.h — the registry's state, shared by registry.c (opening, writes,
 * loading) and registry_upgrade.c (the re-description of a database to a new format).
 * Not for use outside store/registry*.c.
 */
#ifndef SWKDD_REGISTRY_INTERNAL_H
#define SWKDD_REGISTRY_INTERNAL_H

#include <stdatomic.h>

#include "registry.h"

struct registry {
    store *st;
    atomic_ulong changes; /* committed record writes since opening (registry_changes) */
    skull_index *ix;
    swkdd_params params; /* what every record of the database was described with */
    int version;         /* their descriptor format version */
    int pending;         /* 1: registry_upgrade must run before registry_load */
    swkdd_params target; /* what the pending re-description describes with */
};

/* The meta key of a re-description the database still waits for (its target parameters,
 * as params_to_json writes them): set while one runs or when one could not be done. */
#define REGISTRY_REDESCRIBE_KEY "redescribe_to"

/* Inside the caller's transaction on the writer (held): the records say the current format
 * version and state every parameter (store_record_params_spell_out), the database's parameters become p at it, and the re-description key is set to
 * want's text (want not NULL) or removed. */
int registry_write_format(store_conn *w, const swkdd_params *p, const swkdd_params *want,
                          swkdd_error *e);
/* The same in a transaction of its own; on success g says p at the current version. */
int registry_set_format(registry *g, store_conn *w, const swkdd_params *p,
                        const swkdd_params *want, swkdd_error *e);

#endif
