/*
 * threads.c — single-threaded math libraries under a multi-threaded pool (threads.h).
 *
 * The library calls are weak references: they exist when OpenBLAS / libgomp are the
 * libraries linked (Debian's defaults here) and are skipped otherwise, so the binary
 * does not depend on which BLAS is installed.
 */
#include "threads.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <unistd.h>

extern void openblas_set_num_threads(int n) __attribute__((weak));
extern void omp_set_num_threads(int n) __attribute__((weak));

static atomic_int single = 0; /* configuration, set once at start-up */

void compute_threads_configure(int workers)
{
    atomic_store(&single, workers > 1);
    if (workers > 1 && openblas_set_num_threads)
        openblas_set_num_threads(1);
    compute_thread_init();
}

void compute_thread_init(void)
{
    if (atomic_load(&single) && omp_set_num_threads)
        omp_set_num_threads(1);
}

void compute_threads_exec_limited(int workers, char **argv)
{
    if (workers < 2 || getenv("OMP_THREAD_LIMIT"))
        return;
    if (setenv("OMP_THREAD_LIMIT", "1", 1) == 0)
        execv("/proc/self/exe", argv);
    unsetenv("OMP_THREAD_LIMIT"); /* not re-executed: this process's libgomp never saw it */
}
