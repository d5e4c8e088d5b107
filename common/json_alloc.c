/*
 * json_alloc.c — jansson's allocator for this program: malloc that counts, per thread, the
 * allocations that failed (see json_build.h, jb_dumps).
 *
 * Why: jansson 2.14's json_dumps can carry on after a failed allocation and return a text
 * with an object key missing. With this allocator installed, jb_dumps sees whether any
 * allocation failed while it wrote, which costs one thread-local read before and after;
 * without it, jb_dumps has to parse the text back (about a sixth of the daemon's search
 * throughput, bench_search). Installed once, first thing, by cli/main.c (and by the tests
 * through alloc_faults.h). The count is the only state: a thread-local counter.
 */
#include "json_build.h"

#include <stdlib.h>

static _Thread_local unsigned long failures;

static void *counting_malloc(size_t n)
{
    void *p = malloc(n);
    if (!p)
        failures++;
    return p;
}

void json_alloc_install(void) { json_set_alloc_funcs(counting_malloc, free); }

int json_alloc_installed(void)
{
    json_malloc_t m = NULL;
    json_free_t f = NULL;
    json_get_alloc_funcs(&m, &f);
    return m == counting_malloc;
}

unsigned long json_alloc_failures(void) { return failures; }
