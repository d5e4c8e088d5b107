/*
 * bench_align.c — `make bench`, alignment part: a 20k-vertex query (odedstein_skull.obj
 * simplified to 20,000 vertices) aligned onto 10 candidates of the data directory, as
 * POST /v1/search with verify=10 does: each candidate's tree built once, the query
 * aligned onto it. Prints each alignment's time and figures, the total, the time per
 * alignment and the peak RSS of the process. The target is <= 1.0 s in all.
 * The CPU time of the process is printed beside the wall time: on a machine shared with
 * other work the wall time is the CPU time plus the waiting.
 * Usage: bench_align DATA_DIR
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "internal.h"
#include "load.h"

static const char *candidates[10] = {
    "chimp_cranium.ply",     "clayscan_skull.obj",    "ct_human_skull.ply",
    "howler_cranium.ply",    "myohub_skull.stl",      "odedstein_skull_low.obj",
    "openforge_skull_a.stl", "openforge_skull_c.stl", "openforge_skull_d.stl",
    "strixman_skull.obj"};

static swkdd_mesh *read_mesh(const char *dir, const char *name)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    char *data = NULL;
    size_t size = 0;
    swkdd_error err;
    swkdd_mesh *m = NULL;
    if (cli_read_file(path, &data, &size, &err) == 0)
        m = swkdd_mesh_read(data, size, swkdd_format_from_name(name), NULL, &err);
    free(data);
    if (!m)
        fprintf(stderr, "bench_align: %s: %s\n", path, err.text);
    return m;
}

static swkdd_mesh *make_query(const char *dir)
{
    swkdd_mesh *q = read_mesh(dir, "odedstein_skull.obj");
    swkdd_mesh_stats st;
    swkdd_error err;
    if (q && (swkdd_mesh_clean(q, SWKDD_COMPONENTS_ALL, &st, &err) < 0 ||
              swkdd_mesh_simplify_to_vertices(q, 20000, &err) < 0)) {
        fprintf(stderr, "bench_align: query: %s\n", err.text);
        swkdd_mesh_free(q);
        return NULL;
    }
    return q;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_align DATA_DIR\n");
        return 2;
    }
    swkdd_mesh *query = make_query(argv[1]), *fixed[10] = {0};
    for (int i = 0; i < 10 && query; i++)
        if (!(fixed[i] = read_mesh(argv[1], candidates[i])))
            return 1;
    if (!query)
        return 1;
    swkdd_align_params p;
    swkdd_align_params_init(&p);
    printf("\nalignment: a %zu-vertex query onto 10 candidates (tree built once each)\n",
           swkdd_mesh_vertex_count(query));
    printf("%-26s %8s %8s %8s %9s %9s %8s\n", "candidate", "vertices", "tree_ms", "align_ms",
           "median_%", "p90_%", "overlap");
    double total = 0.0, tree_total = 0.0, align_total = 0.0, cpu0 = cpu_ms();
    for (int i = 0; i < 10; i++) {
        swkdd_error err;
        double t0 = swkdd_now_ms();
        swkdd_align_target *t = swkdd_align_target_new(fixed[i], &err);
        double t1 = swkdd_now_ms();
        swkdd_alignment *a = t ? swkdd_align(query, t, &p, &err) : NULL;
        double t2 = swkdd_now_ms();
        if (!a) {
            fprintf(stderr, "bench_align: %s: %s\n", candidates[i], err.text);
            return 1;
        }
        const swkdd_align_figures *f = swkdd_alignment_figures(a);
        printf("%-26s %8zu %8.1f %8.1f %9.3f %9.3f %8.3f\n", candidates[i],
               swkdd_mesh_vertex_count(fixed[i]), t1 - t0, t2 - t1, 100 * f->median_rel,
               100 * f->p90_rel, f->overlap);
        tree_total += t1 - t0;
        align_total += t2 - t1;
        total += t2 - t0;
        swkdd_alignment_free(a);
        swkdd_align_target_free(t);
        swkdd_mesh_free(fixed[i]);
    }
    double cpu = cpu_ms() - cpu0;
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("total %.1f ms wall for 10 alignments (trees %.1f ms, alignments %.1f ms); "
           "%.1f ms per alignment; CPU %.1f ms in all, %.1f ms per alignment; peak RSS %.1f MB "
           "(target: total <= 1000 ms)\n",
           total, tree_total, align_total, total / 10, cpu, cpu / 10, ru.ru_maxrss / 1024.0);
    swkdd_mesh_free(query);
    return 0;
}
