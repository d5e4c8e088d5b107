/*
 * apikeys_admin.c — key creation, storing and revocation together with their audit row,
 * in one transaction: shared by `swkdd keys` (on the file) and the daemon's /v1/keys
 * routes, so a key change is acknowledged only once its audit row is committed.
 */
#include "apikeys.h"

#include <stdio.h>
#include <string.h>

#include "audit.h"

enum { CREATE, STORE, REVOKE };

/* Returns what apikey_create / apikey_store / apikey_revoke return. */
static int change(store *st, audit_entry *a, int kind, const char *name, int role, char *key,
                  api_key_info *info, swkdd_error *e)
{
    char target[API_KEY_NAME_MAX + 8];
    snprintf(target, sizeof target, "key:%s", name ? name : "");
    a->action = kind == REVOKE ? "key_revoke" : "key_create";
    a->targets[0] = target;
    a->ntargets = 1;
    a->status = kind == REVOKE ? 200 : 201;
    store_conn *w = store_writer_lock(st);
    int rc = store_begin(w, e);
    if (rc == 0)
        rc = kind == CREATE ? apikey_create(w, name, role, key, info, e)
             : kind == STORE ? apikey_store(w, name, role, key, info, e)
                             : apikey_revoke(w, name, info, e);
    int done = kind == REVOKE ? rc == 1 : rc == 0;
    if (done && (audit_write(w, a, NULL, e) < 0 || store_commit(w, e) < 0)) {
        rc = -1;
        if (kind == CREATE)
            memset(key, 0, API_KEY_SIZE);
    }
    if (!done || rc < 0)
        store_rollback(w);
    store_writer_unlock(st);
    a->targets[0] = NULL;
    a->ntargets = 0;
    return rc;
}

int apikey_create_audited(store *st, audit_entry *a, const char *name, int role,
                          char key[API_KEY_SIZE], api_key_info *info, swkdd_error *e)
{
    return change(st, a, CREATE, name, role, key, info, e);
}

int apikey_store_audited(store *st, audit_entry *a, const char *name, int role, const char *key,
                         api_key_info *info, swkdd_error *e)
{
    return change(st, a, STORE, name, role, (char *)key, info, e);
}

int apikey_revoke_audited(store *st, audit_entry *a, const char *name, api_key_info *info,
                          swkdd_error *e)
{
    return change(st, a, REVOKE, name, 0, NULL, info, e);
}
