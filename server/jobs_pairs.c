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

/* The sample over the entries' names, seeded by the job's id. */
static int draw(job_pairs *p, const job_entry_row *rows, int nrows, const char *job_id,
                double rate, swkdd_error *e)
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
    enrol_import_sample(seed, rate, keys, nrows, p->picked);
    p->nrows = nrows;
    free(keys);
    return 0;
}

int job_pairs_load(const void *archive, size_t size, const archive_limits *limits,
                   const job_entry_row *rows, int nrows, const char *job_id, double rate,
                   job_pairs **out, swkdd_error *e)
{
    *out = NULL;
    job_pairs *p = calloc(1, sizeof *p);
    if (!p)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (the job's descriptors)");
    if (archive_walk(archive, size, limits, collect, p, NULL, e) < 0 ||
        (p->n && draw(p, rows, nrows, job_id, rate, e) < 0)) {
        job_pairs_free(p);
        return -1;
    }
    if (!p->n) {
        job_pairs_free(p);
        return 0;
    }
    qsort(p->pairs, (size_t)p->n, sizeof *p->pairs, cmp_pairs);
    *out = p;
    return 0;
}

int job_pairs_take(const job_pairs *p, const registry *reg, int seq, const void *bytes,
                   size_t size, const char *sha, swkdd_format hint,
                   const swkdd_read_limits *limits, swkdd_descriptor **d, const char **origin,
                   swkdd_error *e)
{
    *d = NULL;
    pair key;
    snprintf(key.sha, sizeof key.sha, "%s", sha);
    const pair *found = p ? bsearch(&key, p->pairs, (size_t)p->n, sizeof *p->pairs, cmp_pairs)
                          : NULL;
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
