/*
 * threads.h — who parallelises descriptor computations: our worker pool, not the math
 * libraries underneath.
 *
 * OpenBLAS (pthread build) and libgomp (pulled in by CHOLMOD) each start a thread per
 * core for every call. With several of our workers computing at once that oversubscribes
 * the cores several times over and their spinning threads burn the CPU we need: measured
 * on two cores, seven skulls took 6 CPU-seconds with one worker and 11 with two, against
 * 3 in both cases with the libraries single-threaded. So with more than one worker the
 * libraries run single-threaded; with one worker they keep their own threads.
 */
#ifndef SWKDD_THREADS_H
#define SWKDD_THREADS_H

/* Once, before the workers start. */
void compute_threads_configure(int workers);
/* At the start of every worker thread (OpenMP's thread count is per thread). */
void compute_thread_init(void);

#endif
