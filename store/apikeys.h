/*
 * apikeys.h — API keys: creation, verification, revocation (the api_keys table, schema 002).
 *
 * A key is "swk_" + 51 base64url characters from 38 bytes of getrandom(): the first 8
 * characters (6 bytes) are a public lookup prefix, the other 32 bytes (256 bits) are
 * the secret. Only SHA-256(salt || key) is stored, with a per-key 16-byte salt; the key
 * itself is shown once, at creation. Every function works on a store connection, so the
 * daemon and the command line share them; verification reads the table on every call,
 * so a revocation by another process takes effect at the next request.
 */
#ifndef SWKDD_APIKEYS_H
#define SWKDD_APIKEYS_H

#include <stdint.h>

#include "audit.h"
#include "record.h"
#include "store.h"

/* Ordered: a role may do everything the ones below it may. */
typedef enum { ROLE_OPEN = 0, ROLE_READER = 1, ROLE_WRITER = 2, ROLE_ADMIN = 3 } api_role;

const char *api_role_name(int role); /* "reader", ...; "open" for ROLE_OPEN */
int api_role_from_name(const char *name); /* ROLE_OPEN (0) when it is no role */

#define API_KEY_SIZE 64       /* "swk_" + 51 characters + NUL, with room */
#define API_KEY_NAME_MAX 48

typedef struct {
    char name[API_KEY_NAME_MAX + 1];
    int role;
    char created_at[TIME_SIZE];
    char revoked_at[TIME_SIZE]; /* "" while valid */
} api_key_info;

/* 1..48 characters of [A-Za-z0-9._@-], starting with a letter or digit. */
int apikey_name_check(const char *name, swkdd_error *e);

/* Stores a new key (inside a transaction on the writer connection); key receives the
 * secret to show once. A name in use (even revoked: names are never reused) fails with
 * APP_ERR_CONFLICT. */
int apikey_create(store_conn *w, const char *name, int role, char key[API_KEY_SIZE],
                  api_key_info *out, swkdd_error *e);
/* Stores a key made elsewhere (a secret file): 0 stored, 1 this very key is stored under
 * name already with this role (nothing to do); a name in use otherwise, a revoked name,
 * or a string that is not a key of swkdd's shape fail. Inside a transaction. */
int apikey_store(store_conn *w, const char *name, int role, const char *key, api_key_info *out,
                 swkdd_error *e);
/* 1 revoked now, 2 it was revoked already, 0 no such key; out filled when found. */
int apikey_revoke(store_conn *w, const char *name, api_key_info *out, swkdd_error *e);
/* 1 when key is a valid, unrevoked key (out filled), 0 when unknown, malformed or
 * revoked. The hash comparison takes the same time wherever the bytes differ. */
int apikey_verify(store_conn *c, const char *key, api_key_info *out, swkdd_error *e);
/* Every key, oldest first; *out malloc'ed. */
int apikey_list(store_conn *c, api_key_info **out, int *n, swkdd_error *e);
int apikey_count_valid(store_conn *c, int64_t *n, swkdd_error *e);

/* apikey_create / apikey_revoke with their audit row (a: who; action, status and target
 * are filled in) in one transaction of their own (apikeys_admin.c). */
int apikey_create_audited(store *st, audit_entry *a, const char *name, int role,
                          char key[API_KEY_SIZE], api_key_info *info, swkdd_error *e);
/* apikey_store with its audit row (only when it stores: 0; 1 = was stored already). */
int apikey_store_audited(store *st, audit_entry *a, const char *name, int role, const char *key,
                         api_key_info *info, swkdd_error *e);
int apikey_revoke_audited(store *st, audit_entry *a, const char *name,
                          api_key_info *info, swkdd_error *e);

#endif
