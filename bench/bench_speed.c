/*
 * bench_speed.c — `make bench`, descriptor part: the median wall time of each stage and
 * the peak RSS for every skull in the data directory and for geodesic spheres of about
 * 10k, 50k, 200k and 1M vertices, with the default parameters.
 *
 * Each mesh runs in its own child process, so the peak RSS (getrusage of the child) is
 * that mesh's alone. Times are medians over several runs; "read" is parsing the file
 * bytes (already in memory), the other columns are the pipeline's own stage timings.
 * A last section sweeps the vertex budget on odedstein_skull.obj: time, peak RSS and the
 * similarity to the descriptor computed without a budget, which is what the default
 * budget was chosen from.
 * Usage: bench_speed DATA_DIR [--max-vertices N] [--laplacian cotan|intrinsic] [--quick]
 *        [--sweep-only]
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "load.h"
#include "perturb.h"
#include "swkdd.h"

enum { STAGES = 7 };
static const char *stage_names[STAGES] = {"read", "clean", "simpl", "lapl", "eigs", "desc",
                                          "total"};

typedef struct {
    double ms[STAGES];
    size_t vertices_in, vertices_used;
    int ok;
    char error[SWKDD_ERROR_TEXT_LENGTH];
} bench_result;

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void run_mesh_bytes(const char *data, size_t size, const swkdd_params *p, int reps,
                           bench_result *out)
{
    double samples[STAGES][9];
    memset(out, 0, sizeof *out);
    for (int r = 0; r < reps; r++) {
        swkdd_error err;
        swkdd_descriptor *d = swkdd_describe_bytes(data, size, SWKDD_FORMAT_UNKNOWN, NULL, p, &err);
        if (!d) {
            snprintf(out->error, sizeof out->error, "%s", err.text);
            return;
        }
        const swkdd_timings *t = swkdd_descriptor_timings(d);
        double v[STAGES] = {t->parse_ms, t->clean_ms, t->simplify_ms, t->laplacian_ms,
                            t->eigs_ms, t->descriptor_ms, t->total_ms};
        for (int s = 0; s < STAGES; s++)
            samples[s][r] = v[s];
        out->vertices_in = swkdd_descriptor_stats(d)->vertices_in;
        out->vertices_used = swkdd_descriptor_stats(d)->vertices;
        swkdd_descriptor_free(d);
    }
    for (int s = 0; s < STAGES; s++) {
        qsort(samples[s], (size_t)reps, sizeof(double), compare_double);
        out->ms[s] = samples[s][reps / 2];
    }
    out->ok = 1;
}

/* Runs one case in a child; returns its peak RSS in MB via *rss_mb. */
static void run_isolated(const char *label, const char *path, int sphere_n,
                         const swkdd_params *p, int reps, double *total_ms, double *rss_mb)
{
    int fd[2];
    if (pipe(fd) < 0)
        return;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        bench_result res;
        memset(&res, 0, sizeof res);
        char *data = NULL;
        size_t size = 0;
        swkdd_error err;
        if (path) {
            if (cli_read_file(path, &data, &size, &err) < 0)
                snprintf(res.error, sizeof res.error, "%s", err.text);
        } else {
            swkdd_mesh *m = perturb_geodesic_sphere(sphere_n);
            if (!m || swkdd_mesh_write(m, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &data,
                                       &size, &err) < 0)
                snprintf(res.error, sizeof res.error, "sphere generation failed");
            swkdd_mesh_free(m);
        }
        if (data)
            run_mesh_bytes(data, size, p, reps, &res);
        free(data);
        ssize_t w = write(fd[1], &res, sizeof res);
        _exit(w == (ssize_t)sizeof res ? 0 : 1);
    }
    close(fd[1]);
    bench_result res;
    memset(&res, 0, sizeof res);
    ssize_t got = read(fd[0], &res, sizeof res);
    close(fd[0]);
    int status = 0;
    struct rusage ru;
    wait4(pid, &status, 0, &ru);
    *rss_mb = ru.ru_maxrss / 1024.0;
    *total_ms = res.ok ? res.ms[STAGES - 1] : -1;
    if (got != (ssize_t)sizeof res || !res.ok) {
        printf("%-28s FAILED: %s\n", label, got == (ssize_t)sizeof res ? res.error : "crashed");
        return;
    }
    printf("%-28s %9zu %9zu", label, res.vertices_in, res.vertices_used);
    for (int s = 0; s < STAGES; s++)
        printf(" %8.1f", res.ms[s]);
    printf(" %8.0f  x%d\n", *rss_mb, reps);
    fflush(stdout);
}

/* One budget of the sweep, in a child: prints time, RSS and similarity to `reference`
 * (the comparable SWKDD vector without a budget, `bins` long). The parent never calls
 * into BLAS: a child forked after OpenBLAS has started its threads can hang. */
static void budget_point(const char *path, const swkdd_params *base, size_t budget,
                         const double *reference)
{
    int fd[2];
    if (pipe(fd) < 0)
        return;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        double out[3] = {-1, -1, 0};
        char *data = NULL;
        size_t size = 0;
        swkdd_params p = *base;
        p.max_vertices = budget;
        if (cli_read_file(path, &data, &size, NULL) == 0) {
            double t[3];
            for (int r = 0; r < 3; r++) {
                swkdd_descriptor *d = swkdd_describe_bytes(data, size, SWKDD_FORMAT_UNKNOWN,
                                                           NULL, &p, NULL);
                if (!d)
                    break;
                t[r] = swkdd_descriptor_timings(d)->total_ms;
                out[2] = (double)swkdd_descriptor_stats(d)->vertices;
                if (r == 0 && reference) {
                    double v[4096];
                    swkdd_descriptor_comparable(d, SWKDD_VARIANT_SWKDD, v);
                    out[1] = exp(-swkdd_vector_distance(v, reference, p.bins));
                }
                swkdd_descriptor_free(d);
                if (r == 2) {
                    qsort(t, 3, sizeof *t, compare_double);
                    out[0] = t[1];
                }
            }
        }
        free(data);
        ssize_t w = write(fd[1], out, sizeof out);
        _exit(w == (ssize_t)sizeof out ? 0 : 1);
    }
    close(fd[1]);
    double out[3] = {-1, -1, 0};
    ssize_t got = read(fd[0], out, sizeof out);
    close(fd[0]);
    int status;
    struct rusage ru;
    wait4(pid, &status, 0, &ru);
    if (got != (ssize_t)sizeof out || out[0] < 0) {
        printf("  budget %-8zu FAILED\n", budget);
        return;
    }
    char label[32] = "none";
    if (budget)
        snprintf(label, sizeof label, "%zu", budget);
    printf("  budget %-8s %9.0f %9.1f %8.0f %10.4f\n", label, out[2], out[0],
           ru.ru_maxrss / 1024.0, out[1]);
}

/* The comparable SWKDD vector of a file without a budget, computed in a child. */
static int reference_vector(const char *path, const swkdd_params *base, double *out)
{
    int fd[2];
    if (pipe(fd) < 0)
        return -1;
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        char *data = NULL;
        size_t size = 0;
        swkdd_params p = *base;
        p.max_vertices = 0;
        swkdd_descriptor *d = NULL;
        if (cli_read_file(path, &data, &size, NULL) == 0)
            d = swkdd_describe_bytes(data, size, SWKDD_FORMAT_UNKNOWN, NULL, &p, NULL);
        if (d)
            swkdd_descriptor_comparable(d, SWKDD_VARIANT_SWKDD, out);
        size_t bytes = (size_t)base->bins * sizeof *out;
        ssize_t w = d ? write(fd[1], out, bytes) : -1;
        _exit(w == (ssize_t)bytes ? 0 : 1);
    }
    close(fd[1]);
    size_t bytes = (size_t)base->bins * sizeof *out;
    ssize_t got = read(fd[0], out, bytes);
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    return got == (ssize_t)bytes ? 0 : -1;
}

static void budget_sweep(const char *dir, const swkdd_params *base)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/odedstein_skull.obj", dir);
    double reference[4096];
    if (base->bins > 4096 || reference_vector(path, base, reference) < 0)
        return;
    printf("\nvertex budget sweep on odedstein_skull.obj (similarity to no budget)\n");
    printf("  %-15s %9s %9s %8s %10s\n", "", "vertices", "total_ms", "peakMB", "similarity");
    static const size_t budgets[] = {5000, 10000, 15000, 20000, 30000, 40000, 0};
    for (size_t i = 0; i < sizeof budgets / sizeof budgets[0]; i++) {
        budget_point(path, base, budgets[i], reference);
        fflush(stdout);
    }
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void print_machine(const swkdd_params *p)
{
    long mem_kb = 0;
    FILE *f = fopen("/proc/meminfo", "r");
    if (f) {
        if (fscanf(f, "MemTotal: %ld kB", &mem_kb) != 1)
            mem_kb = 0;
        fclose(f);
    }
    printf("machine: %ld cores, %.0f GB RAM\n", sysconf(_SC_NPROCESSORS_ONLN), mem_kb / 1048576.0);
    printf("params: k=%d samples=%d bins=%d energies=%d laplacian=%s max_vertices=%zu\n\n", p->k,
           p->samples, p->bins, p->energies, swkdd_laplacian_name(p->laplacian), p->max_vertices);
    printf("%-28s %9s %9s", "mesh", "verts_in", "verts_used");
    for (int s = 0; s < STAGES; s++)
        printf(" %8s", stage_names[s]);
    printf(" %8s\n", "peakMB");
    printf("%-28s %9s %9s %8s (median wall ms per stage)\n", "", "", "", "");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_speed DATA_DIR [--max-vertices N] [--laplacian L] [--quick]\n");
        return 2;
    }
    swkdd_params p;
    swkdd_params_init(&p);
    int quick = 0, sweep_only = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--max-vertices") && i + 1 < argc)
            p.max_vertices = (size_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--laplacian") && i + 1 < argc)
            swkdd_laplacian_from_name(argv[++i], &p.laplacian);
        else if (!strcmp(argv[i], "--quick"))
            quick = 1;
        else if (!strcmp(argv[i], "--sweep-only"))
            sweep_only = 1;
    }
    if (sweep_only) {
        budget_sweep(argv[1], &p);
        return 0;
    }
    print_machine(&p);
    DIR *dir = opendir(argv[1]);
    char *names[256];
    int nn = 0;
    for (struct dirent *e; dir && (e = readdir(dir)) && nn < 256;) {
        swkdd_format f = swkdd_format_from_name(e->d_name);
        if (f != SWKDD_FORMAT_UNKNOWN)
            names[nn++] = strdup(e->d_name);
    }
    if (dir)
        closedir(dir);
    qsort(names, (size_t)nn, sizeof *names, compare_names);
    double skull_ms = -1, skull_rss = 0, big_ms = -1, big_rss = 0, ms, rss;
    for (int i = 0; i < nn; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", argv[1], names[i]);
        run_isolated(names[i], path, 0, &p, quick ? 1 : 5, &ms, &rss);
        if (!strcmp(names[i], "odedstein_skull.obj"))
            skull_ms = ms, skull_rss = rss;
        free(names[i]);
    }
    static const int freq[4] = {32, 71, 141, 316};
    static const char *labels[4] = {"sphere 10k", "sphere 50k", "sphere 200k", "sphere 1M"};
    for (int i = 0; i < (quick ? 2 : 4); i++) {
        run_isolated(labels[i], NULL, freq[i], &p, i < 2 ? 5 : 3, &ms, &rss);
        if (i == 3)
            big_ms = ms, big_rss = rss;
    }
    budget_sweep(argv[1], &p);
    printf("\ntargets: odedstein_skull.obj %.0f ms (<= 1000), %.0f MB (<= 300): %s\n", skull_ms,
           skull_rss, skull_ms >= 0 && skull_ms <= 1000 && skull_rss <= 300 ? "met" : "MISSED");
    if (!quick)
        printf("         sphere 1M %.0f ms (<= 20000), %.0f MB (<= 2048): %s\n", big_ms, big_rss,
               big_ms >= 0 && big_ms <= 20000 && big_rss <= 2048 ? "met" : "MISSED");
    return 0;
}
