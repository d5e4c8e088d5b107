/*
 * json_build.h — building JSON that is whole or nothing.
 *
 * jansson's json_object_set_new and json_array_append_new fail quietly when the value is
 * NULL (a constructor that ran out of memory) or the insertion itself runs out of memory:
 * the object is simply left without the field. For this service that is a silently
 * degraded answer (a record without its warnings, an audit row without its detail), so
 * every builder of an answer or of stored JSON sets and appends through these, which
 * remember the failure, and returns jb_done()'s result: NULL when anything was lost (the
 * daemon then answers 503 out_of_memory), the whole value otherwise.
 *
 * Writing JSON out has the same hole: jansson 2.14 (Debian bookworm) ignores the failure
 * of an allocation while it writes an object's key and carries on, so json_dumps can
 * return a text with a key missing, e.g. {"bins":64,":"zero",...} (found by
 * tests/test_registry_oom.c, whose sweep fails each allocation in turn). Every text that is
 * stored or sent is therefore written with jb_dumps (json_alloc.c lets it check cheaply).
 */
#ifndef SWKDD_JSON_BUILD_H
#define SWKDD_JSON_BUILD_H

#include <jansson.h>
#include <stdlib.h>

/* Steals v, as json_object_set_new does (also when o is NULL). */
static inline void jb_set(json_t *o, const char *key, json_t *v, int *bad)
{
    if (!v || json_object_set_new(o, key, v) < 0)
        *bad = 1;
}

/* Adds a reference to v. */
static inline void jb_set_copy(json_t *o, const char *key, json_t *v, int *bad)
{
    if (!v || json_object_set(o, key, v) < 0)
        *bad = 1;
}

static inline void jb_append(json_t *a, json_t *v, int *bad)
{
    if (!v || json_array_append_new(a, v) < 0)
        *bad = 1;
}

/* v, or NULL (and v released) when anything went missing while it was built. */
static inline json_t *jb_done(json_t *v, int bad)
{
    if (bad || !v) {
        json_decref(v);
        return NULL;
    }
    return v;
}

/* jansson's allocator that counts failed allocations (json_alloc.c): installed once at
 * start-up, before threads; json_alloc_failures is the calling thread's count. */
void json_alloc_install(void);
int json_alloc_installed(void);
unsigned long json_alloc_failures(void);

/* json_dumps that never returns a damaged text, NULL instead, as for any failed
 * allocation. With json_alloc.c's allocator installed: NULL when an allocation failed
 * while it wrote. Without it: the text is parsed back and must give v again (json_equal),
 * exact for reals, which jansson writes with 17 significant digits unless flags ask for
 * fewer (callers of this do not). */
static inline char *jb_dumps(const json_t *v, size_t flags)
{
    if (!v)
        return NULL;
    if (json_alloc_installed()) {
        unsigned long before = json_alloc_failures();
        char *text = json_dumps(v, flags);
        if (text && json_alloc_failures() != before) {
            free(text);
            return NULL;
        }
        return text;
    }
    char *text = json_dumps(v, flags);
    json_t *back = text ? json_loads(text, JSON_DECODE_ANY | JSON_ALLOW_NUL, NULL) : NULL;
    int same = back && json_equal(v, back);
    json_decref(back);
    if (!same) {
        free(text);
        return NULL;
    }
    return text;
}

#endif
