/*
 * paper_common.h — what the paper's experiments (bench/paper_*.c, `make paper`) share:
 * the mesh files of a directory in name order, reading one, resampling a mesh the way
 * the describe pipeline does (clean, quadric simplification to a vertex count, clean
 * again), the four readings in the report's order, and a pool of at most two worker
 * threads with the math libraries single-threaded, so that a run gives the same numbers
 * whatever the machine's core count. Header-only, as the other bench helpers.
 */
#ifndef SWKDD_PAPER_COMMON_H
#define SWKDD_PAPER_COMMON_H

#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load.h"
#include "swkdd.h"
#include "threads.h"

/* The readings in the order the report shows them: the default ranking first. */
static const swkdd_variant paper_readings[SWKDD_VARIANT_COUNT] = {
    SWKDD_VARIANT_SPECTRUM, SWKDD_VARIANT_SWKDD, SWKDD_VARIANT_CDF, SWKDD_VARIANT_SVD};

static inline int paper_compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The mesh file names of dir (by extension), sorted; *count of them, at most max. */
static inline char **paper_list_meshes(const char *dir, int max, int *count)
{
    DIR *d = opendir(dir);
    char **names = calloc((size_t)max, sizeof *names);
    int n = 0;
    for (struct dirent *e; d && names && (e = readdir(d)) && n < max;)
        if (swkdd_format_from_name(e->d_name) != SWKDD_FORMAT_UNKNOWN &&
            (names[n] = strdup(e->d_name)))
            n++;
    if (d)
        closedir(d);
    if (names)
        qsort(names, (size_t)n, sizeof *names, paper_compare_names);
    *count = n;
    return names;
}

static inline void paper_free_names(char **names, int count)
{
    for (int i = 0; names && i < count; i++)
        free(names[i]);
    free(names);
}

/* dir/name read as a mesh; NULL with the error filled. */
static inline swkdd_mesh *paper_read_mesh(const char *dir, const char *name, swkdd_error *err)
{
    char path[4096], *data = NULL;
    size_t size = 0;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    swkdd_mesh *m = NULL;
    if (cli_read_file(path, &data, &size, err) == 0)
        m = swkdd_mesh_read(data, size, swkdd_format_from_name(name), NULL, err);
    free(data);
    return m;
}

/* A copy of src cleaned as the pipeline cleans it (components mode), then, if it has more
 * than `vertices` vertices (0: no limit), simplified by the pipeline's own quadric
 * simplifier to that many and cleaned again: what swkdd_describe does under a vertex
 * budget, done here so that the budget can be set per mesh. */
static inline swkdd_mesh *paper_resampled(const swkdd_mesh *src, swkdd_components components,
                                          size_t vertices, swkdd_error *err)
{
    swkdd_mesh *m = swkdd_mesh_copy(src);
    swkdd_mesh_stats st;
    if (!m) {
        if (err)
            *err = (swkdd_error){SWKDD_ERR_NOMEM, 0, -1, "out of memory"};
        return NULL;
    }
    int rc = swkdd_mesh_clean(m, components, &st, err);
    if (rc == 0 && vertices && swkdd_mesh_vertex_count(m) > vertices)
        rc = swkdd_mesh_simplify_to_vertices(m, vertices, err) < 0 ||
                     swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, err) < 0
                 ? -1
                 : 0;
    if (rc < 0) {
        swkdd_mesh_free(m);
        return NULL;
    }
    return m;
}

/* The similarity of a and b under reading v, NAN if they cannot be compared. */
static inline double paper_similarity(const swkdd_descriptor *a, const swkdd_descriptor *b,
                                      swkdd_variant v)
{
    double s = NAN;
    if (!a || !b || swkdd_compare(a, b, v, NULL, &s, NULL) < 0)
        return NAN;
    return s;
}

/* ---- at most two workers over jobs 0..count-1 ------------------------------------ */

typedef struct {
    atomic_int next;
    int count;
    void (*fn)(void *ctx, int job);
    void *ctx;
} paper_pool;

static inline void *paper_pool_worker(void *arg)
{
    paper_pool *p = arg;
    compute_thread_init();
    for (int i; (i = atomic_fetch_add(&p->next, 1)) < p->count;)
        p->fn(p->ctx, i);
    return NULL;
}

/* Runs fn(ctx, job) for every job on `threads` (1 or 2) threads. Each job must write
 * only its own results, so the outcome does not depend on the order they run in. */
static inline void paper_run_jobs(int count, int threads, void (*fn)(void *, int), void *ctx)
{
    paper_pool p = {0, count, fn, ctx};
    pthread_t helper;
    int helped = threads > 1 && pthread_create(&helper, NULL, paper_pool_worker, &p) == 0;
    paper_pool_worker(&p);
    if (helped)
        pthread_join(helper, NULL);
}

/* Before any job, with argv as main had it: the math libraries single-threaded whatever
 * the worker count, so that the numbers do not depend on how many threads they would
 * start on this machine (may re-execute the program once, compute_threads_exec). */
static inline void paper_threads_setup(char **argv)
{
    compute_threads_exec(0, argv);
    compute_threads_configure();
}

#endif
