/*
 * jobs_pairs.c — descriptors carried in a bulk job's archive (see jobs_pairs.h).
 */
#include "jobs_pairs.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "enrol_import.h"
#include "sha256.h"

typedef struct {
    char sha[65];
    json_t *obj;
} pair;

struct job_pairs {
    pair *pairs;
    int n, cap;
    unsigned char *picked; /* by entry seq */
    int nrows;
};

void job_pairs_free(job_pairs *p)
{
    if (!p)
        return;
    for (int i = 0; i < p->n; i++)
        json_decref(p->pairs[i].obj);
    free(p->pairs);
    free(p->picked);
    free(p);
}

/* The SHA-256 an entry name <64 hex>.json names, or NULL. */
static const char *descriptor_sha(const char *name, char sha[65])
{
    const char *base = strrchr(name, '/');
    base = base ? base + 1 : name;
    if (strlen(base) != 69 || strcmp(base + 64, ".json"))
        return NULL;
    for (int i = 0; i < 64; i++)
        if (!strchr("0123456789abcdef", base[i]))
            return NULL;
    memcpy(sha, base, 64);
    sha[64] = 0;
    return sha;
}

static int collect(void *ctx, archive_item *it, swkdd_error *e)
{
    job_pairs *p = ctx;
    char sha[65];
    if (it->kind != ITEM_IGNORED || !descriptor_sha(it->name, sha))
        return 0;
    char *text = NULL;
    size_t size = 0;
    if (archive_item_read(it, &text, &size, e) < 0)
        return -1;
    json_error_t je;
    json_t *o = json_loadb(text, size, 0, &je);
    free(text);
    if (!o)
        return app_error_set(e, SWKDD_ERR_PARSE, "%.100s: not JSON: %s", it->name, je.text);
    if (p->n == p->cap) {
        int cap = p->cap ? 2 * p->cap : 64;
        pair *grown = realloc(p->pairs, (size_t)cap * sizeof *grown);
        if (!grown) {
            json_decref(o);
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's descriptors)");
        }
        p->pairs = grown;
        p->cap = cap;
    }
    memcpy(p->pairs[p->n].sha, sha, sizeof sha);
    p->pairs[p->n++].obj = o;
    return 0;
}

static int cmp_pairs(const void *a, const void *b)
{
    return strcmp(((const pair *)a)->sha, ((const pair *)b)->sha);
}

static const pair *find_pair(const job_pairs *p, const char *sha)
{
    pair key;
    snprintf(key.sha, sizeof key.sha, "%s", sha);
    return p->n ? bsearch(&key, p->pairs, (size_t)p->n, sizeof *p->pairs, cmp_pairs) : NULL;
}

/* enrol_import_probe over the archive: which of the wanted entries' meshes have a
 * descriptor in it and are not enrolled yet (enrol_mesh would take neither mesh nor
 * descriptor), found by reading and hashing those meshes alone. */
typedef struct {
    registry *reg;
    const void *archive;
    size_t size;
    const archive_limits *limits;
    const job_pairs *p;
    const unsigned char *want;
    unsigned char *has;
    int nrows, left;
} probe_walk;

static int probe_entry(void *ctx, archive_item *it, swkdd_error *e)
{
    (void)e;
    probe_walk *w = ctx;
    if (it->kind != ITEM_MESH || it->seq < 0 || it->seq >= w->nrows || !w->want[it->seq])
        return 0;
    char *bytes = NULL, sha[65];
    size_t size = 0;
    swkdd_error unread = {0}; /* the entry fails with it when it runs */
    if (archive_item_read(it, &bytes, &size, &unread) == 0) {
        sha256_hex(bytes, size, sha);
        char id[SKULL_ID_SIZE];
        swkdd_error lookup = {0};
        w->has[it->seq] = find_pair(w->p, sha) && registry_find_mesh(w->reg, sha, id, &lookup) == 0;
    }
    free(bytes);
    return --w->left > 0 ? 0 : 1;
}

static int probe_rows(void *ctx, const unsigned char *want, unsigned char *has, swkdd_error *e)
{
    probe_walk *w = ctx;
    w->want = want;
    w->has = has;
    w->left = 0;
    for (int i = 0; i < w->nrows; i++) {
        w->left += want[i];
        if (want[i])
            has[i] = 0;
    }
    return w->left ? archive_walk(w->archive, w->size, w->limits, probe_entry, w, NULL, e) : 0;
}

/* The sample over the entries' names, seeded by the job's id. */
static int draw(job_pairs *p, probe_walk *probe, const job_entry_row *rows, int nrows,
                const char *job_id, double rate, swkdd_error *e)
{
    unsigned char digest[32];
    sha256_state c;
    sha256_begin(&c);
    sha256_add(&c, job_id, strlen(job_id));
    sha256_end(&c, digest);
    uint64_t seed = 0;
    for (int i = 0; i < 8; i++)
        seed = seed << 8 | digest[i];
    const char **keys = calloc(nrows ? (size_t)nrows : 1, sizeof *keys);
    p->picked = calloc(nrows ? (size_t)nrows : 1, 1);
    if (!keys || !p->picked) {
        free(keys);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's sample)");
    }
    for (int i = 0; i < nrows; i++)
        keys[i] = rows[i].name;
    p->nrows = nrows;
    int rc = enrol_import_sample(seed, rate, keys, nrows, probe_rows, probe, p->picked, e);
    free(keys);
    return rc < 0 ? -1 : 0;
}

int job_pairs_load(registry *reg, const void *archive, size_t size, const archive_limits *limits,
                   const job_entry_row *rows, int nrows, const char *job_id, double rate,
                   job_pairs **out, swkdd_error *e)
{
    *out = NULL;
    job_pairs *p = calloc(1, sizeof *p);
    if (!p)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's descriptors)");
    if (archive_walk(archive, size, limits, collect, p, NULL, e) < 0) {
        job_pairs_free(p);
        return -1;
    }
    if (!p->n) {
        job_pairs_free(p);
        return 0;
    }
    qsort(p->pairs, (size_t)p->n, sizeof *p->pairs, cmp_pairs);
    probe_walk probe = {reg, archive, size, limits, p, NULL, NULL, nrows, 0};
    if (draw(p, &probe, rows, nrows, job_id, rate, e) < 0) {
        job_pairs_free(p);
        return -1;
    }
    *out = p;
    return 0;
}

int job_pairs_take(const job_pairs *p, const registry *reg, int seq, const void *bytes,
                   size_t size, const char *sha, swkdd_format hint,
                   const swkdd_read_limits *limits, swkdd_descriptor **d, const char **origin,
                   swkdd_error *e)
{
    *d = NULL;
    const pair *found = p ? find_pair(p, sha) : NULL;
    if (!found)
        return 0;
    swkdd_error why = {0};
    swkdd_descriptor *given = enrol_import_read(reg, found->obj, sha, &why);
    int verify = seq >= 0 && seq < p->nrows && p->picked[seq];
    if (given && verify && enrol_import_verify(reg, bytes, size, hint, limits, given,
                                               ENROL_IMPORT_TOLERANCE, &why) < 0) {
        swkdd_descriptor_free(given);
        return app_error_set(e, why.code, "its descriptor (sampled) %s", why.text);
    }
    if (!given)
        return app_error_set(e, why.code, "its descriptor: %s", why.text);
    *d = given;
    *origin = verify ? "imported_checked" : "imported_unchecked";
    return 0;
}
