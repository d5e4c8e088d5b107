/*
 * bench_enrol_pairs.c — the pre-described enrolment part of `make bench`: how fast
 * `swkdd enroll --descriptors DIR --db PATH` takes meshes whose descriptors were made
 * elsewhere, against what reading and hashing the same bytes costs alone.
 *
 * The collection: N copies of one repository skull (odedstein_skull.obj, 3.4 MB), each
 * with one comment line of its own appended, so every copy has its own SHA-256 and the
 * same geometry; the descriptor is computed once and written for each copy with its
 * mesh's SHA-256 (what `describe --out` writes). Then, each into a fresh database:
 * enrolment with --verify-sample 0 (every descriptor imported unchecked: reading, SHA-256,
 * the checks, SQLite), and with the default 2 % described again. Beside them: SHA-256 alone
 * over the copies' bytes in memory, and reading + hashing the files.
 * Prints records/s and MB/s of each, by wall time and by CPU time (on a machine shared
 * with other work the CPU figures are the steadier ones).
 *
 * usage: bench_enrol_pairs [SWKDD_BINARY] [DATA_DIR] [--count N]   (default 10,000)
 * The copies and the database take about 2 x N x 3.4 MB of disk in a scratch folder under
 * $TMPDIR (removed at the end); N is lowered, with a note, to what fits in half the free
 * space. BENCH_KEEP=1 keeps the folder.
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "descriptor_json.h"
#include "json_build.h"
#include "load.h"
#include "sha256.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* CPU seconds of this process, and of its finished children. */
static double cpu_self(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double cpu_children(void)
{
    struct rusage u;
    getrusage(RUSAGE_CHILDREN, &u);
    return (double)u.ru_utime.tv_sec + 1e-6 * (double)u.ru_utime.tv_usec +
           (double)u.ru_stime.tv_sec + 1e-6 * (double)u.ru_stime.tv_usec;
}

static int run(const char *cmd)
{
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* The copies and their descriptors, from the base mesh's descriptor JSON. */
static int make_copies(const char *dir, const char *base, size_t size, json_t *desc, int n)
{
    char path[4096], sha[65];
    size_t cap = size + 64;
    char *buf = malloc(cap);
    if (!buf)
        return -1;
    memcpy(buf, base, size);
    for (int i = 0; i < n; i++) {
        size_t len = size + (size_t)snprintf(buf + size, cap - size, "\n# copy %d\n", i);
        snprintf(path, sizeof path, "%s/meshes/copy_%05d.obj", dir, i);
        FILE *f = fopen(path, "wb");
        if (!f || fwrite(buf, 1, len, f) != len || fclose(f) != 0) {
            fprintf(stderr, "bench_enrol_pairs: %s: cannot write\n", path);
            free(buf);
            return -1;
        }
        sha256_hex(buf, len, sha);
        json_object_set_new(desc, "mesh_sha256", json_string(sha));
        json_object_set_new(desc, "mesh_size", json_integer((json_int_t)len));
        json_object_set_new(desc, "file", json_string(path));
        snprintf(path, sizeof path, "%s/out/%s.json", dir, sha);
        if (json_dump_file(desc, path, JSON_REAL_PRECISION(17)) < 0) {
            fprintf(stderr, "bench_enrol_pairs: %s: cannot write\n", path);
            free(buf);
            return -1;
        }
    }
    free(buf);
    return 0;
}

/* SHA-256 alone: the same bytes hashed in memory (MB/s of wall time, *cpu_mbs of CPU). */
static double sha_in_memory(const char *base, size_t size, int n, double *cpu_mbs)
{
    char sha[65];
    int reps = n < 200 ? n : 200;
    double t = now_s(), c = cpu_self();
    for (int i = 0; i < reps; i++)
        sha256_hex(base, size, sha);
    *cpu_mbs = (double)size * reps / 1e6 / (cpu_self() - c);
    return (double)size * reps / 1e6 / (now_s() - t);
}

/* Reading every copy and hashing it: the floor of any enrolment (MB/s). */
static double read_and_hash(const char *dir, int n, double *bytes_out, double *cpu_mbs)
{
    char path[4096], sha[65];
    double bytes = 0, t = now_s(), c = cpu_self();
    for (int i = 0; i < n; i++) {
        char *data = NULL;
        size_t size = 0;
        snprintf(path, sizeof path, "%s/meshes/copy_%05d.obj", dir, i);
        if (cli_read_file(path, &data, &size, NULL) == 0) {
            sha256_hex(data, size, sha);
            bytes += (double)size;
        }
        free(data);
    }
    *bytes_out = bytes;
    *cpu_mbs = bytes / 1e6 / (cpu_self() - c);
    return bytes / 1e6 / (now_s() - t);
}

static int fits(const char *dir, size_t size, int want)
{
    struct statvfs v;
    if (statvfs(dir, &v) < 0)
        return want;
    double free_bytes = (double)v.f_bavail * (double)v.f_frsize;
    int n = (int)(free_bytes / 2 / (2.0 * (double)size + 20000));
    if (n < want)
        printf("note: %d copies would need %.1f GB; %.1f GB free, so %d copies\n", want,
               2.0 * want * (double)size / 1e9, free_bytes / 1e9, n);
    return n < want ? n : want;
}

static void enrol_round(const char *bin, const char *dir, const char *sample, int n,
                        double bytes)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "rm -f '%s'/db.sqlite*; OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "
             "'%s' enroll --descriptors '%s/out' --db '%s/db.sqlite' --verify-sample %s "
             ">'%s/enrol.log' 2>&1", dir, bin, dir, dir, sample, dir);
    double t = now_s(), c = cpu_children();
    int rc = run(cmd);
    double s = now_s() - t, cpu = cpu_children() - c;
    printf("enroll --descriptors --verify-sample %-4s %6d records  %7.1f s  %8.1f records/s  "
           "%7.1f MB/s  (CPU %.1f s: %.1f MB per CPU-s)%s\n", sample, n, s, n / s,
           bytes / 1e6 / s, cpu, bytes / 1e6 / cpu, rc ? "  (FAILED, see log)" : "");
}

int main(int argc, char **argv)
{
    const char *bin = getenv("SWKDD_BIN") ? getenv("SWKDD_BIN") : "build/swkdd";
    const char *data = "data/skulls";
    int count = 10000, npos = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--count") && i + 1 < argc)
            count = atoi(argv[++i]);
        else if (npos++ == 0)
            bin = argv[i];
        else
            data = argv[i];
    }
    char base_path[4096], dir[] = "/tmp/swkdd-bench-pairs-XXXXXX", cmd[8192], path[4096];
    snprintf(base_path, sizeof base_path, "%s/odedstein_skull.obj", data);
    char *base = NULL;
    size_t size = 0;
    if (count < 1 || cli_read_file(base_path, &base, &size, NULL) < 0 || !mkdtemp(dir)) {
        fprintf(stderr, "usage: bench_enrol_pairs [SWKDD_BINARY] [DATA_DIR] [--count N]\n");
        return 2;
    }
    count = fits(dir, size, count);
    snprintf(cmd, sizeof cmd, "mkdir -p '%s/meshes' '%s/out' '%s/base' && OMP_NUM_THREADS=1 "
             "OPENBLAS_NUM_THREADS=1 '%s' describe --out '%s/base' '%s' >/dev/null 2>&1", dir,
             dir, dir, bin, dir, base_path);
    char sha[65];
    sha256_hex(base, size, sha);
    snprintf(path, sizeof path, "%s/base/%s.json", dir, sha);
    json_t *desc = run(cmd) == 0 ? json_load_file(path, 0, NULL) : NULL;
    double t = now_s();
    if (!desc || make_copies(dir, base, size, desc, count) < 0) {
        fprintf(stderr, "bench_enrol_pairs: could not make the collection in %s\n", dir);
        return 1;
    }
    printf("pre-described enrolment: %d copies of %s (%.2f MB each), made in %.1f s\n", count,
           base_path, size / 1e6, now_s() - t);
    double bytes = 0, cpu_mbs = 0;
    double mem = sha_in_memory(base, size, count, &cpu_mbs);
    printf("SHA-256 in memory                                            %7.1f MB/s  "
           "(%.1f MB per CPU-s)\n", mem, cpu_mbs);
    double rh = read_and_hash(dir, count, &bytes, &cpu_mbs);
    printf("read + SHA-256 of the files         %6d files               %7.1f MB/s  "
           "(%.1f files/s; %.1f MB per CPU-s)\n", count, rh, rh * 1e6 / (bytes / count), cpu_mbs);
    enrol_round(bin, dir, "0", count, bytes);
    enrol_round(bin, dir, "0.02", count, bytes);
    json_decref(desc);
    free(base);
    if (!getenv("BENCH_KEEP")) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        run(cmd);
    } else {
        printf("kept %s\n", dir);
    }
    return 0;
}
