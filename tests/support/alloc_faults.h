/*
 * alloc_faults.h — make one allocation fail on purpose, for the out-of-memory sweeps
 * (test_core_oom, test_registry_oom).
 *
 * The test binary is linked with -Wl,--wrap for malloc, calloc, realloc, strdup and
 * strndup (Makefile: OOM_WRAP), so every such call in our own code (the test, core/,
 * cli/, server/) goes through the wrappers below; the shared libraries (SQLite, CHOLMOD,
 * OpenBLAS, libc itself) keep their own allocator. jansson's allocations are routed here
 * by alloc_faults_route_jansson(), through the program's own jansson allocator
 * (common/json_alloc.c, which counts failures for jb_dumps), or with
 * alloc_faults_route_jansson_plain() straight, as in a program that never installed it. After alloc_faults_arm(n) the n-th allocation fails;
 * counts are atomic because the eigensolver allocates in a helper thread.
 */
#ifndef SWKDD_ALLOC_FAULTS_H
#define SWKDD_ALLOC_FAULTS_H

#include <execinfo.h>
#include <jansson.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>

#include "json_build.h"

static long alloc_fault_at, alloc_fault_seen; /* fail the fault_at-th; 0 = none */

/* ALLOC_FAULTS_TRACE=1 prints where each injected failure happened (to find which
 * caller swallowed one). */
static int alloc_fault_now(void)
{
    long at = __atomic_load_n(&alloc_fault_at, __ATOMIC_RELAXED);
    int fail = at > 0 && __atomic_add_fetch(&alloc_fault_seen, 1, __ATOMIC_RELAXED) == at;
    static int trace = -1;
    if (fail && trace < 0)
        trace = getenv("ALLOC_FAULTS_TRACE") != NULL;
    if (fail && trace) {
        void *frames[12];
        int n = backtrace(frames, 12);
        fprintf(stderr, "alloc_faults: allocation %ld fails at\n", at);
        backtrace_symbols_fd(frames, n, 2);
    }
    return fail;
}

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t n);
char *__real_strdup(const char *s);
char *__real_strndup(const char *s, size_t n);
void *__wrap_malloc(size_t n) { return alloc_fault_now() ? NULL : __real_malloc(n); }
void *__wrap_calloc(size_t n, size_t size)
{
    return alloc_fault_now() ? NULL : __real_calloc(n, size);
}
void *__wrap_realloc(void *p, size_t n) { return alloc_fault_now() ? NULL : __real_realloc(p, n); }
char *__wrap_strdup(const char *s) { return alloc_fault_now() ? NULL : __real_strdup(s); }
char *__wrap_strndup(const char *s, size_t n)
{
    return alloc_fault_now() ? NULL : __real_strndup(s, n);
}

static void *alloc_faults_json_malloc(size_t n) { return alloc_fault_now() ? NULL : __real_malloc(n); }
static inline void alloc_faults_route_jansson(void) { json_alloc_install(); }
static inline void alloc_faults_route_jansson_plain(void)
{
    json_set_alloc_funcs(alloc_faults_json_malloc, free);
}

/* From now on the n-th allocation fails (n = 0: none does). */
static inline void alloc_faults_arm(long n)
{
    __atomic_store_n(&alloc_fault_seen, 0, __ATOMIC_RELAXED);
    __atomic_store_n(&alloc_fault_at, n, __ATOMIC_RELAXED);
}

/* Whether the run since arming made at least n allocations, i.e. reached the one set to
 * fail: a sweep over n = 1, 2, ... is complete at the first n that was not reached. */
static inline int alloc_faults_reached(long n)
{
    return __atomic_load_n(&alloc_fault_seen, __ATOMIC_RELAXED) >= n;
}

#endif
