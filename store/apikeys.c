/*
 * apikeys.c — API keys in the api_keys table (see apikeys.h).
 *
 * Why a plain salted SHA-256 and not a slow password hash: a key is 256 random bits, not
 * a password a person chose, so there is no dictionary to slow down; brute force of a
 * 256-bit secret is out of reach at any hash speed, and a fast hash keeps the per-request
 * check in microseconds. The salt makes equal keys (there are none in practice) and
 * precomputed tables useless. The prefix stored in clear is random
 * too and carries none of the secret's 256 bits.
 */
#include "apikeys.h"

#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>

#include "apperr.h"
#include "sha256.h"

#define KEY_TAG "swk_"
#define KEY_BYTES 38    /* 6 prefix + 32 secret */
#define KEY_CHARS 51    /* base64url of 38 bytes, no padding */
#define PREFIX_CHARS 8  /* the first 6 bytes */
#define SALT_BYTES 16

/* Statement slots of store_stmt (2..7 are free in the store's numbering). */
enum { SLOT_KEY_VERIFY = 2, SLOT_KEY_INSERT = 3, SLOT_KEY_REVOKE = 4, SLOT_KEY_COUNT = 5 };

static const char *const ROLE_NAMES[] = {"open", "reader", "writer", "admin"};

const char *api_role_name(int role)
{
    return role >= ROLE_OPEN && role <= ROLE_ADMIN ? ROLE_NAMES[role] : "?";
}

int api_role_from_name(const char *name)
{
    for (int r = ROLE_READER; r <= ROLE_ADMIN; r++)
        if (name && !strcmp(name, ROLE_NAMES[r]))
            return r;
    return ROLE_OPEN;
}

int apikey_name_check(const char *name, swkdd_error *e)
{
    size_t n = name ? strlen(name) : 0;
    int ok = n >= 1 && n <= API_KEY_NAME_MAX;
    for (size_t i = 0; ok && i < n; i++) {
        char c = name[i];
        int alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
        ok = alnum || (i > 0 && (c == '.' || c == '_' || c == '@' || c == '-'));
    }
    return ok ? 0 : app_error_set(e, APP_ERR_BAD_REQUEST,
                                  "key name \"%.60s\": 1 to %d characters of letters, digits "
                                  "and . _ @ - (starting with a letter or digit)",
                                  name ? name : "", API_KEY_NAME_MAX);
}

static void random_bytes(unsigned char *p, size_t n)
{
    size_t got = 0;
    while (got < n) {
        ssize_t k = getrandom(p + got, n - got, 0);
        if (k > 0)
            got += (size_t)k;
    }
}

static void base64url(const unsigned char *in, size_t n, char *out)
{
    static const char A[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
    size_t o = 0;
    uint32_t acc = 0;
    int bits = 0;
    for (size_t i = 0; i < n; i++) {
        acc = (acc << 8) | in[i];
        bits += 8;
        while (bits >= 6) {
            bits -= 6;
            out[o++] = A[(acc >> bits) & 63];
        }
    }
    if (bits)
        out[o++] = A[(acc << (6 - bits)) & 63];
    out[o] = 0;
}

static void hex(const unsigned char *in, size_t n, char *out)
{
    static const char H[] = "0123456789abcdef";
    for (size_t i = 0; i < n; i++) {
        out[2 * i] = H[in[i] >> 4];
        out[2 * i + 1] = H[in[i] & 15];
    }
    out[2 * n] = 0;
}

static int unhex(const char *in, unsigned char *out, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        unsigned v = 0;
        for (int k = 0; k < 2; k++) {
            char c = in[2 * i + k];
            int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
            if (d < 0)
                return -1;
            v = v * 16 + (unsigned)d;
        }
        out[i] = (unsigned char)v;
    }
    return 0;
}

/* SHA-256(salt || key) as hex. */
static void key_hash(const unsigned char salt[SALT_BYTES], const char *key, char out[65])
{
    sha256_state c;
    unsigned char d[32];
    sha256_begin(&c);
    sha256_add(&c, salt, SALT_BYTES);
    sha256_add(&c, key, strlen(key));
    sha256_end(&c, d);
    hex(d, sizeof d, out);
}

/* Compares every byte whatever the first difference, so the time says nothing. */
static int equal_constant_time(const char *a, const char *b, size_t n)
{
    volatile unsigned char diff = 0;
    for (size_t i = 0; i < n; i++)
        diff |= (unsigned char)(a[i] ^ b[i]);
    return diff == 0;
}

/* "swk_" + 51 base64url characters. */
static int key_shape_ok(const char *key)
{
    if (strncmp(key, KEY_TAG, 4) || strlen(key) != 4 + KEY_CHARS)
        return 0;
    for (const char *p = key + 4; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') ||
              *p == '-' || *p == '_'))
            return 0;
    return 1;
}

static void copy_text(char *out, size_t size, const unsigned char *t)
{
    snprintf(out, size, "%s", t ? (const char *)t : "");
}

static int check_name_role(const char *name, int role, swkdd_error *e)
{
    if (apikey_name_check(name, e) < 0)
        return -1;
    if (role < ROLE_READER || role > ROLE_ADMIN)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "the role must be reader, writer or admin");
    return 0;
}

static int name_taken(store_conn *w, const char *name, swkdd_error *e)
{
    sqlite3_stmt *q = store_stmt(w, SLOT_KEY_COUNT, "SELECT count(*) FROM api_keys WHERE name = ?", e);
    if (!q)
        return -1;
    sqlite3_bind_text(q, 1, name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(q);
    int64_t taken = rc == SQLITE_ROW ? sqlite3_column_int64(q, 0) : 0;
    sqlite3_reset(q);
    if (rc != SQLITE_ROW)
        return store_sqlite_error(w, "api key", e);
    return taken ? app_error_set(e, APP_ERR_CONFLICT, "a key named \"%s\" exists or existed (names "
                                 "are never reused, so the audit log stays unambiguous)", name)
                 : 0;
}

/* Stores key under name with a fresh salt: 0, or 1 when its prefix is taken. */
static int insert_key(store_conn *w, const char *name, int role, const char *key,
                      const api_key_info *info, swkdd_error *e)
{
    sqlite3_stmt *st = store_stmt(w, SLOT_KEY_INSERT,
                                  "INSERT INTO api_keys (name, role, prefix, salt, hash, created_at) "
                                  "VALUES (?, ?, ?, ?, ?, ?)", e);
    if (!st)
        return -1;
    unsigned char salt[SALT_BYTES];
    char prefix[PREFIX_CHARS + 1], salt_hex[2 * SALT_BYTES + 1], hash[65];
    random_bytes(salt, sizeof salt);
    memcpy(prefix, key + 4, PREFIX_CHARS);
    prefix[PREFIX_CHARS] = 0;
    hex(salt, sizeof salt, salt_hex);
    key_hash(salt, key, hash);
    sqlite3_bind_text(st, 1, name, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, api_role_name(role), -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 3, prefix, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 4, salt_hex, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 5, hash, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 6, info->created_at, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    if (rc == SQLITE_DONE)
        return 0;
    if ((rc & 0xff) == SQLITE_CONSTRAINT)
        return name_taken(w, name, e) < 0 ? -1 : 1; /* the name, else the prefix */
    return store_sqlite_error(w, "api key", e);
}

static void info_init(api_key_info *out, const char *name, int role)
{
    memset(out, 0, sizeof *out);
    snprintf(out->name, sizeof out->name, "%s", name);
    out->role = role;
    now_iso8601(out->created_at);
}

int apikey_create(store_conn *w, const char *name, int role, char key[API_KEY_SIZE],
                  api_key_info *out, swkdd_error *e)
{
    if (check_name_role(name, role, e) < 0)
        return -1;
    info_init(out, name, role);
    for (int attempt = 0; attempt < 4; attempt++) { /* a prefix collision: draw again */
        unsigned char raw[KEY_BYTES];
        random_bytes(raw, sizeof raw);
        memcpy(key, KEY_TAG, 4);
        base64url(raw, sizeof raw, key + 4);
        memset(raw, 0, sizeof raw);
        int rc = insert_key(w, name, role, key, out, e);
        if (rc <= 0) {
            if (rc < 0)
                memset(key, 0, API_KEY_SIZE);
            return rc;
        }
    }
    memset(key, 0, API_KEY_SIZE);
    return app_error_set(e, APP_ERR_STORAGE, "could not draw a unique key prefix");
}

typedef struct {
    int found, role, revoked, matches;
} stored_key;

/* What the table holds under name, and whether key is that key. */
static int compare_stored(store_conn *w, const char *name, const char *key, stored_key *k,
                          swkdd_error *e)
{
    memset(k, 0, sizeof *k);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_sqlite_db(w),
                           "SELECT role, salt, hash, revoked_at IS NOT NULL FROM api_keys "
                           "WHERE name = ?", -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(w, "api key", e);
    sqlite3_bind_text(st, 1, name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        unsigned char salt[SALT_BYTES];
        const char *salt_hex = (const char *)sqlite3_column_text(st, 1);
        const char *stored = (const char *)sqlite3_column_text(st, 2);
        char hash[65];
        k->found = 1;
        k->role = api_role_from_name((const char *)sqlite3_column_text(st, 0));
        k->revoked = sqlite3_column_int(st, 3);
        if (salt_hex && stored && strlen(stored) == 64 && strlen(salt_hex) == 2 * SALT_BYTES &&
            unhex(salt_hex, salt, SALT_BYTES) == 0) {
            key_hash(salt, key, hash);
            k->matches = equal_constant_time(hash, stored, 64);
        }
    }
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : store_sqlite_error(w, "api key", e);
}

int apikey_store(store_conn *w, const char *name, int role, const char *key, api_key_info *out,
                 swkdd_error *e)
{
    if (check_name_role(name, role, e) < 0)
        return -1;
    if (!key || !key_shape_ok(key))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "not a key of swkdd's shape: \"swk_\" and "
                             "51 base64url characters (256 random bits and more)");
    stored_key k;
    if (compare_stored(w, name, key, &k, e) < 0)
        return -1;
    if (k.found && k.matches && k.role == role && !k.revoked)
        return 1;
    if (k.found)
        return app_error_set(e, APP_ERR_CONFLICT, "a key named \"%s\" exists or existed%s (names "
                             "are never reused)", name, k.revoked ? " and was revoked"
                             : k.matches ? " with another role" : " and is another key");
    info_init(out, name, role);
    int rc = insert_key(w, name, role, key, out, e);
    return rc == 1 ? app_error_set(e, APP_ERR_CONFLICT, "another key begins like this one: make "
                                   "a new one") : rc;
}

static int key_by_name(store_conn *c, const char *name, api_key_info *out, swkdd_error *e)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT name, role, created_at, revoked_at FROM api_keys WHERE name = ?",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "api key", e);
    sqlite3_bind_text(st, 1, name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        memset(out, 0, sizeof *out);
        copy_text(out->name, sizeof out->name, sqlite3_column_text(st, 0));
        out->role = api_role_from_name((const char *)sqlite3_column_text(st, 1));
        copy_text(out->created_at, sizeof out->created_at, sqlite3_column_text(st, 2));
        copy_text(out->revoked_at, sizeof out->revoked_at, sqlite3_column_text(st, 3));
    }
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "api key", e);
}

int apikey_revoke(store_conn *w, const char *name, api_key_info *out, swkdd_error *e)
{
    int found = key_by_name(w, name, out, e);
    if (found <= 0)
        return found;
    if (out->revoked_at[0])
        return 2;
    sqlite3_stmt *st = store_stmt(w, SLOT_KEY_REVOKE,
                                  "UPDATE api_keys SET revoked_at = ? WHERE name = ? AND revoked_at IS NULL", e);
    if (!st)
        return -1;
    now_iso8601(out->revoked_at);
    sqlite3_bind_text(st, 1, out->revoked_at, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE ? 1 : store_sqlite_error(w, "api key", e);
}

int apikey_verify(store_conn *c, const char *key, api_key_info *out, swkdd_error *e)
{
    if (!key || !key_shape_ok(key))
        return 0;
    sqlite3_stmt *st = store_stmt(c, SLOT_KEY_VERIFY,
                                  "SELECT name, role, salt, hash, created_at FROM api_keys "
                                  "WHERE prefix = ? AND revoked_at IS NULL", e);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, key + 4, PREFIX_CHARS, SQLITE_STATIC);
    int rc = sqlite3_step(st), ok = 0;
    if (rc == SQLITE_ROW) {
        unsigned char salt[SALT_BYTES];
        const char *salt_hex = (const char *)sqlite3_column_text(st, 2);
        const char *stored = (const char *)sqlite3_column_text(st, 3);
        char hash[65];
        if (salt_hex && stored && strlen(stored) == 64 && strlen(salt_hex) == 2 * SALT_BYTES &&
            unhex(salt_hex, salt, SALT_BYTES) == 0) {
            key_hash(salt, key, hash);
            ok = equal_constant_time(hash, stored, 64);
        }
        if (ok) {
            memset(out, 0, sizeof *out);
            copy_text(out->name, sizeof out->name, sqlite3_column_text(st, 0));
            out->role = api_role_from_name((const char *)sqlite3_column_text(st, 1));
            copy_text(out->created_at, sizeof out->created_at, sqlite3_column_text(st, 4));
        }
    }
    sqlite3_reset(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return store_sqlite_error(c, "api key", e);
    return ok;
}

int apikey_list(store_conn *c, api_key_info **out, int *n, swkdd_error *e)
{
    *out = NULL;
    *n = 0;
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT name, role, created_at, revoked_at FROM api_keys ORDER BY id",
                           -1, &st, NULL) != SQLITE_OK)
        return store_sqlite_error(c, "api keys", e);
    int rc, cap = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 16;
            api_key_info *p = realloc(*out, (size_t)cap * sizeof *p);
            if (!p) {
                sqlite3_finalize(st);
                return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
            }
            *out = p;
        }
        api_key_info *k = &(*out)[(*n)++];
        memset(k, 0, sizeof *k);
        copy_text(k->name, sizeof k->name, sqlite3_column_text(st, 0));
        k->role = api_role_from_name((const char *)sqlite3_column_text(st, 1));
        copy_text(k->created_at, sizeof k->created_at, sqlite3_column_text(st, 2));
        copy_text(k->revoked_at, sizeof k->revoked_at, sqlite3_column_text(st, 3));
    }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : store_sqlite_error(c, "api keys", e);
}

int apikey_count_valid(store_conn *c, int64_t *n, swkdd_error *e)
{
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(store_sqlite_db(c),
                           "SELECT count(*) FROM api_keys WHERE revoked_at IS NULL", -1, &st,
                           NULL) != SQLITE_OK)
        return store_sqlite_error(c, "api keys", e);
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : store_sqlite_error(c, "api keys", e);
}
