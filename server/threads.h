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
/* CHOLMOD asks libgomp for 4 threads with an explicit num_threads clause, which
 * omp_set_num_threads cannot lower; only OMP_THREAD_LIMIT, read when libgomp loads, can.
 * It matters beyond speed: libgomp creates those threads at a worker's first
 * factorisation and exits the whole process when it cannot ("Thread creation failed"),
 * so under memory pressure one request took the daemon down. With more than one worker
 * and no OMP_THREAD_LIMIT set, this sets it to 1 and re-executes the program with argv
 * (the whole command line, argv[0] first); it returns only if that is not needed or
 * fails. */
void compute_threads_exec_limited(int workers, char **argv);
/* At the start of every worker thread (OpenMP's thread count is per thread). */
void compute_thread_init(void);

#endif
