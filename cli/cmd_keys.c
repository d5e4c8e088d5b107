/*
 * cmd_keys.c — `swkdd keys create|list|revoke --db PATH`: API key management on the
 * database file.
 *
 * Works while the daemon runs (keys are not part of the in-memory index, so the
 * database lock that keeps `enroll --db` away is not needed): SQLite serialises the
 * write, and the daemon checks keys against the table on every request, so a revoked
 * key stops working at once. The new key goes to stdout alone on its line (so a script
 * can capture it) and is never stored or shown again; every change is audited as
 * "local:USER".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apikeys.h"
#include "apperr.h"
#include "audit.h"
#include "commands.h"
#include "options.h"
#include "json_build.h"

static const char USAGE[] =
    "usage: swkdd keys create --name NAME --role reader|writer|admin [--db PATH]\n"
    "                         [--key-file FILE]\n"
    "       swkdd keys list [--db PATH] [--json]\n"
    "       swkdd keys revoke --name NAME [--db PATH]\n"
    "  --db PATH     the daemon's database (default ./var/swkdd.db; created by create)\n"
    "  --name NAME   1-48 letters, digits, . _ @ -; names are never reused\n"
    "  --role ROLE   reader: search, compare, get, list, download meshes;\n"
    "                writer: also enrol, patch, bulk jobs; admin: also delete, audit, keys\n"
    "  --key-file F  store the key in F (its first line; made elsewhere, e.g. a secret\n"
    "                file) instead of making one; nothing is printed, and a key already\n"
    "                stored under NAME with this role is left as it is\n"
    "  --json        list as JSON\n"
    "create prints the new key once on stdout; only a salted hash is stored.\n";

typedef struct {
    const char *db, *name, *role, *key_file;
    int json;
} keys_args;

static int fail(const char *what, const swkdd_error *e)
{
    fprintf(stderr, "swkdd keys: %s: %s\n", what, e->text);
    return e->code == APP_ERR_BAD_REQUEST || e->code == APP_ERR_CONFLICT ? EXIT_USAGE : EXIT_FAIL;
}

static void local_actor(audit_entry *a, char who[64])
{
    audit_local_name(who);
    memset(a, 0, sizeof *a);
    a->key_name = who;
    a->client = "local";
}

/* The first line of the file, without its line end; 0 on success. */
static int read_key_file(const char *path, char key[API_KEY_SIZE])
{
    FILE *f = fopen(path, "r");
    char line[256];
    int ok = f && fgets(line, sizeof line, f) != NULL;
    if (f)
        fclose(f);
    if (!ok)
        return -1;
    size_t n = strcspn(line, "\r\n");
    while (n && (line[n - 1] == ' ' || line[n - 1] == '\t'))
        n--;
    line[n] = 0;
    if (n >= API_KEY_SIZE)
        n = 0; /* too long to be a key: refused as malformed */
    memcpy(key, line, n);
    key[n] = 0;
    memset(line, 0, sizeof line);
    return 0;
}

/* --key-file: store a key made elsewhere; idempotent. */
static int keys_store(store *st, const keys_args *a, int role)
{
    swkdd_error e = {0};
    char key[API_KEY_SIZE], who[64];
    if (read_key_file(a->key_file, key) < 0) {
        fprintf(stderr, "swkdd keys create: cannot read a key from %s\n", a->key_file);
        return EXIT_FAIL;
    }
    audit_entry au;
    local_actor(&au, who);
    api_key_info info;
    int rc = apikey_store_audited(st, &au, a->name, role, key, &info, &e);
    memset(key, 0, sizeof key);
    if (rc < 0)
        return fail("create", &e);
    fprintf(stderr, rc == 1 ? "key \"%s\" (%s) is stored already\n" : "stored key \"%s\" (%s) from %s\n",
            a->name, api_role_name(role), a->key_file);
    return EXIT_OK;
}

static int keys_create(store *st, const keys_args *a)
{
    swkdd_error e = {0};
    int role = api_role_from_name(a->role);
    if (!a->name || !role) {
        fprintf(stderr, "swkdd keys create: give --name and --role reader|writer|admin\n%s", USAGE);
        return EXIT_USAGE;
    }
    if (a->key_file)
        return keys_store(st, a, role);
    char key[API_KEY_SIZE];
    api_key_info info;
    char who[64];
    audit_entry au;
    local_actor(&au, who);
    if (apikey_create_audited(st, &au, a->name, role, key, &info, &e) < 0)
        return fail("create", &e);
    printf("%s\n", key);
    fflush(stdout);
    memset(key, 0, sizeof key);
    fprintf(stderr, "created key \"%s\" (%s). It is shown only this once: keep it now.\n",
            info.name, api_role_name(info.role));
    return EXIT_OK;
}

static int keys_revoke(store *st, const keys_args *a)
{
    swkdd_error e = {0};
    if (!a->name) {
        fprintf(stderr, "swkdd keys revoke: give --name\n%s", USAGE);
        return EXIT_USAGE;
    }
    api_key_info info;
    char who[64];
    audit_entry au;
    local_actor(&au, who);
    int rc = apikey_revoke_audited(st, &au, a->name, &info, &e);
    if (rc < 0)
        return fail("revoke", &e);
    if (rc == 0) {
        fprintf(stderr, "swkdd keys revoke: no key named \"%s\"\n", a->name);
        return EXIT_FAIL;
    }
    fprintf(stderr, rc == 1 ? "revoked key \"%s\" at %s\n" : "key \"%s\" was revoked already (%s)\n",
            info.name, info.revoked_at);
    return EXIT_OK;
}

static int list_rows(store_conn *c, void *ctx, swkdd_error *e)
{
    const keys_args *a = ctx;
    api_key_info *k;
    int n;
    if (apikey_list(c, &k, &n, e) < 0)
        return -1;
    if (a->json) {
        json_t *arr = json_array();
        for (int i = 0; i < n; i++)
            json_array_append_new(arr, json_pack("{s:s, s:s, s:s, s:o}", "name", k[i].name, "role",
                                                 api_role_name(k[i].role), "created_at",
                                                 k[i].created_at, "revoked_at",
                                                 k[i].revoked_at[0] ? json_string(k[i].revoked_at)
                                                                    : json_null()));
        json_t *doc = json_pack("{s:o}", "keys", arr);
        char *text = jb_dumps(doc, JSON_INDENT(2));
        printf("%s\n", text ? text : "{}");
        free(text);
        json_decref(doc);
    } else {
        printf("%-24s %-7s %-25s %s\n", "NAME", "ROLE", "CREATED", "REVOKED");
        for (int i = 0; i < n; i++)
            printf("%-24s %-7s %-25s %s\n", k[i].name, api_role_name(k[i].role), k[i].created_at,
                   k[i].revoked_at[0] ? k[i].revoked_at : "-");
    }
    free(k);
    return 0;
}

static int keys_list(store *st, keys_args *a)
{
    swkdd_error e = {0};
    store_conn *r = store_reader(st, &e);
    int rc = r ? list_rows(r, a, &e) : -1;
    store_release(st, r);
    return rc < 0 ? fail("list", &e) : EXIT_OK;
}

int cmd_keys(int argc, char **argv)
{
    keys_args a = {"./var/swkdd.db", NULL, NULL, NULL, 0};
    cli_option opts[] = {{"db", OPT_STRING, &a.db, 0, 0},
                         {"name", OPT_STRING, &a.name, 0, 0},
                         {"role", OPT_STRING, &a.role, 0, 0},
                         {"json", OPT_FLAG, &a.json, 0, 1},
                         {"key-file", OPT_STRING, &a.key_file, 0, 0},
                         {0}};
    char *pos[12];
    int npos = 0;
    if (argc > 10) {
        fprintf(stderr, "swkdd keys: too many arguments\n%s", USAGE);
        return EXIT_USAGE;
    }
    int rc = cli_parse(argc, argv, opts, pos, &npos, USAGE);
    if (rc)
        return rc < 0 ? EXIT_OK : rc;
    const char *verb = npos == 1 ? pos[0] : "";
    int create = !strcmp(verb, "create"), list = !strcmp(verb, "list"),
        revoke = !strcmp(verb, "revoke");
    if (!create && !list && !revoke) {
        fprintf(stderr, "swkdd keys: say create, list or revoke\n%s", USAGE);
        return EXIT_USAGE;
    }
    swkdd_error e = {0};
    store *st = store_open(a.db, create ? STORE_CREATE : 0, &e);
    if (!st)
        return fail(a.db, &e);
    rc = create ? keys_create(st, &a) : revoke ? keys_revoke(st, &a) : keys_list(st, &a);
    store_close(st);
    return rc;
}
