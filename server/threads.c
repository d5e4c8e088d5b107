/*
 * threads.c — single-threaded math libraries under our own threads (threads.h).
 *
 * The library calls are weak references: they exist when OpenBLAS / libgomp are the
 * libraries linked (Debian's defaults here) and are skipped otherwise, so the binary
 * does not depend on which BLAS is installed.
 */
#include "threads.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern void openblas_set_num_threads(int n) __attribute__((weak));
extern void omp_set_num_threads(int n) __attribute__((weak));

void compute_threads_configure(void)
{
    if (openblas_set_num_threads)
        openblas_set_num_threads(1);
    compute_thread_init();
}

void compute_thread_init(void)
{
    if (omp_set_num_threads)
        omp_set_num_threads(1);
}

void compute_threads_exec(int huge_pages, char **argv)
{
    const char *tunables = getenv("GLIBC_TUNABLES");
    int limit = !getenv("OMP_THREAD_LIMIT");
    int pages = huge_pages && !(tunables && strstr(tunables, "glibc.malloc.hugetlb"));
    if (!limit && !pages)
        return;
    char *saved = tunables ? strdup(tunables) : NULL, joined[1024];
    int ok = !tunables || saved;
    if (ok && limit)
        ok = setenv("OMP_THREAD_LIMIT", "1", 1) == 0;
    if (ok && pages) {
        int n = snprintf(joined, sizeof joined, "%s%s%s", saved ? saved : "", saved ? ":" : "",
                         "glibc.malloc.hugetlb=1");
        ok = n > 0 && (size_t)n < sizeof joined && setenv("GLIBC_TUNABLES", joined, 1) == 0;
    }
    if (ok)
        execv("/proc/self/exe", argv);
    /* not re-executed: this process's libgomp and malloc never saw them */
    if (limit)
        unsetenv("OMP_THREAD_LIMIT");
    if (pages && saved)
        setenv("GLIBC_TUNABLES", saved, 1);
    else if (pages)
        unsetenv("GLIBC_TUNABLES");
    free(saved);
}
