/*
 * threads.h — who parallelises descriptor computations: our worker pool, not the math
 * libraries underneath.
 *
 * OpenBLAS (pthread build) and libgomp (pulled in by CHOLMOD) each start a thread per
 * core for every call. With several of our workers computing at once that oversubscribes
 * the cores several times over and their spinning threads burn the CPU we need: measured
 * on two cores, seven skulls took 6 CPU-seconds with one worker and 11 with two, against
 * 3 in both cases with the libraries single-threaded. One worker fares no better: the
 * block eigensolver's products are 8 columns wide, too thin for BLAS threads to pay, and a
 * describe of the 50k skull took 1.23 s and 2.2 CPU-s with the libraries' threads against
 * 1.02 s and 1.1 CPU-s without, idle; 1.7-6.0 s against 0.8-1.2 s with the machine
 * loaded. So the libraries always run single-threaded; the parallelism is ours (the
 * worker pool, and the eigensolver's own helper threads).
 */
#ifndef SWKDD_THREADS_H
#define SWKDD_THREADS_H

/* Once, before any computation and any worker thread. */
void compute_threads_configure(void);
/* Settings only the environment at start-up can make, so this sets them and re-executes
 * the program with argv (the whole command line, argv[0] first); it returns only if
 * nothing needs setting or the re-execution fails.
 * - OMP_THREAD_LIMIT=1 unless set. CHOLMOD asks libgomp for 4
 *   threads with an explicit num_threads clause, which omp_set_num_threads cannot lower;
 *   only OMP_THREAD_LIMIT, read when libgomp loads, can. It matters beyond speed: libgomp
 *   creates those threads at a worker's first factorisation and exits the whole process
 *   when it cannot ("Thread creation failed"), so under memory pressure one request took
 *   the daemon down.
 * - With huge_pages, 2 MB pages for malloc's large blocks (GLIBC_TUNABLES gains
 *   glibc.malloc.hugetlb=1 unless it names that tunable): a describe touches about 130 MB
 *   of fresh memory, and with 4 KB pages its faults are a quarter of its CPU time. For
 *   the commands that describe and exit (describe, enroll --db), not for the daemon: a
 *   huge page the kernel has to compact memory for stalls the fault (core/spectral_alloc.c),
 *   which a process running for months would meet again and again. */
void compute_threads_exec(int huge_pages, char **argv);
/* At the start of every worker thread (OpenMP's thread count is per thread). */
void compute_thread_init(void);

#endif
