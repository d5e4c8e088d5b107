/*
 * bench_enrol_pairs.c — the pre-described enrolment part of `make bench`: how fast
 * `swkdd enroll --descriptors DIR --db PATH` takes meshes whose descriptors were made
 * elsewhere, against what reading and hashing the same bytes costs alone.
 *
 * The collection: N copies of one repository skull (by default ct_human_skull.ply, a human
 * CT skull, 2.49 MB of binary PLY, 49,570 vertices; --mesh FILE for another), each made
 * unique by one comment of its own, so every copy has its own SHA-256 and the same
 * geometry: a PLY gets the header line `comment copy N` after its `format` line (a binary
 * PLY takes nothing after its data), an OBJ the line `# copy N` appended. The copies are
 * named with the base's extension. The descriptor is computed once and written for each
 * copy with its mesh's SHA-256 (what `describe --out` writes). Then, each into a fresh
 * database (the first round's removed before the second): enrolment with --verify-sample 0
 * (every descriptor imported unchecked: reading, SHA-256, the checks, SQLite), and with the
 * default 2 % described again. Beside them: SHA-256 alone over the base's bytes in memory,
 * and reading + hashing the files.
 * Prints records/s and MB/s of each, by wall time and by CPU time (on a machine shared
 * with other work the CPU figures are the steadier ones), and each round's summary line.
 *
 * usage: bench_enrol_pairs [SWKDD_BINARY] [DATA_DIR] [--count N] [--mesh FILE]
 *                          (default 10,000 copies of DATA_DIR/ct_human_skull.ply)
 * Disk: the copies and one database hold the mesh bytes twice, about 2 x N x (size + 10 KB)
 * (10,000 copies of the 2.49 MB skull: about 50 GB) in a scratch folder under /tmp, removed
 * at the end. The rule: N is lowered, with a note, to what fits in 85 % of the free space
 * when the program starts. BENCH_KEEP=1 keeps the folder (and its enrol-*.log).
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

/* The share of the free disk the copies and one database may take. */
#define DISK_SHARE 0.85
/* Per copy beyond its bytes: its descriptor JSON (about 9 KB) and its database rows. */
#define PER_COPY_EXTRA 10000.0

/* The base mesh and how each copy differs from it: `comment copy N` inserted at byte
 * `at` (a PLY's header), or `# copy N` appended (an OBJ: at == size). */
typedef struct {
    const char *path, *ext;
    char *bytes;
    size_t size, at;
    int ply;
} base_mesh;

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

/* Where a PLY's copies take their comment: after the `format` line, inside the header.
 * 0 when the header has no `format` line before `end_header`. */
static size_t ply_comment_place(const char *b, size_t size)
{
    size_t limit = size < 65536 ? size : 65536;
    if (limit < 4 || memcmp(b, "ply", 3))
        return 0;
    const char *end = memmem(b, limit, "end_header", 10);
    const char *format = memmem(b, limit, "\nformat ", 8);
    if (!end || !format || format > end)
        return 0;
    const char *eol = memchr(format + 1, '\n', (size_t)(end - format - 1));
    return eol ? (size_t)(eol + 1 - b) : 0;
}

/* The base mesh read, and where its copies differ; -1 with a message when it cannot
 * take a comment of its own. */
static int base_load(base_mesh *m, const char *path)
{
    m->path = path;
    m->ext = strrchr(path, '.');
    if (!m->ext || (strcmp(m->ext, ".ply") && strcmp(m->ext, ".obj"))) {
        fprintf(stderr, "bench_enrol_pairs: %s: copies are made of .ply and .obj meshes only\n",
                path);
        return -1;
    }
    if (cli_read_file(path, &m->bytes, &m->size, NULL) < 0) {
        fprintf(stderr, "bench_enrol_pairs: %s: cannot read the mesh\n", path);
        return -1;
    }
    m->ply = !strcmp(m->ext, ".ply");
    m->at = m->ply ? ply_comment_place(m->bytes, m->size) : m->size;
    if (!m->at) {
        fprintf(stderr, "bench_enrol_pairs: %s: no PLY header with a format line\n", path);
        return -1;
    }
    return 0;
}

/* Copy i of the base into buf (room for size + 64 bytes, the base's bytes before `at`
 * already there); its length. */
static size_t copy_bytes(const base_mesh *m, char *buf, int i)
{
    char mark[48];
    int n = snprintf(mark, sizeof mark, m->ply ? "comment copy %d\n" : "\n# copy %d\n", i);
    memcpy(buf + m->at, mark, (size_t)n);
    memcpy(buf + m->at + n, m->bytes + m->at, m->size - m->at);
    return m->size + (size_t)n;
}

static void copy_path(char *path, size_t cap, const char *dir, const base_mesh *m, int i)
{
    snprintf(path, cap, "%s/meshes/copy_%05d%s", dir, i, m->ext);
}

/* The copies and their descriptors, from the base mesh's descriptor JSON. */
static int make_copies(const char *dir, const base_mesh *m, json_t *desc, int n)
{
    char path[4096], sha[65];
    char *buf = malloc(m->size + 64);
    if (!buf)
        return -1;
    memcpy(buf, m->bytes, m->at);
    for (int i = 0; i < n; i++) {
        size_t len = copy_bytes(m, buf, i);
        copy_path(path, sizeof path, dir, m, i);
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
static double sha_in_memory(const base_mesh *m, int n, double *cpu_mbs)
{
    char sha[65];
    int reps = n < 200 ? n : 200;
    double t = now_s(), c = cpu_self();
    for (int i = 0; i < reps; i++)
        sha256_hex(m->bytes, m->size, sha);
    *cpu_mbs = (double)m->size * reps / 1e6 / (cpu_self() - c);
    return (double)m->size * reps / 1e6 / (now_s() - t);
}

/* Reading every copy and hashing it: the floor of any enrolment (MB/s). */
static double read_and_hash(const char *dir, const base_mesh *m, int n, double *bytes_out,
                            double *cpu_mbs)
{
    char path[4096], sha[65];
    double bytes = 0, t = now_s(), c = cpu_self();
    for (int i = 0; i < n; i++) {
        char *data = NULL;
        size_t size = 0;
        copy_path(path, sizeof path, dir, m, i);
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

/* How many copies fit: the copies and one database in DISK_SHARE of the free space. */
static int fits(const char *dir, size_t size, int want)
{
    struct statvfs v;
    if (statvfs(dir, &v) < 0)
        return want;
    double free_bytes = (double)v.f_bavail * (double)v.f_frsize;
    double per_copy = 2.0 * ((double)size + PER_COPY_EXTRA);
    int n = (int)(DISK_SHARE * free_bytes / per_copy);
    if (n < want)
        printf("note: %d copies would need %.1f GB; %.0f %% of the %.1f GB free is %.1f GB, "
               "so %d copies\n", want, want * per_copy / 1e9, 100 * DISK_SHARE,
               free_bytes / 1e9, DISK_SHARE * free_bytes / 1e9, n);
    return n < want ? n : want;
}

/* The log's summary line ("swkdd: N enrolled ..."), or "" when it has none. */
static void log_summary(const char *log, char *line, size_t cap)
{
    char *data = NULL, *last = NULL;
    size_t size = 0;
    line[0] = 0;
    if (cli_read_file(log, &data, &size, NULL) < 0)
        return;
    for (char *p = data; (p = strstr(p, "swkdd: ")); p++)
        if (p[7] >= '0' && p[7] <= '9')
            last = p;
    if (last)
        snprintf(line, cap, "%.*s", (int)strcspn(last, "\r\n"), last);
    free(data);
}

/* One enrolment into a fresh database: the round before's database is removed first, so
 * the disk holds the copies and one database. */
static int enrol_round(const char *bin, const char *dir, const char *sample, int n,
                       double bytes)
{
    char cmd[8192], log[4200], summary[512];
    snprintf(log, sizeof log, "%s/enrol-%s.log", dir, sample);
    snprintf(cmd, sizeof cmd, "rm -f '%s'/db.sqlite*; OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "
             "'%s' enroll --descriptors '%s/out' --db '%s/db.sqlite' --verify-sample %s "
             ">'%s' 2>&1", dir, bin, dir, dir, sample, log);
    double t = now_s(), c = cpu_children();
    int rc = run(cmd);
    double s = now_s() - t, cpu = cpu_children() - c;
    log_summary(log, summary, sizeof summary);
    printf("enroll --descriptors --verify-sample %-4s %6d records  %7.1f s  %8.1f records/s  "
           "%7.1f MB/s  (CPU %.1f s: %.1f MB per CPU-s)%s\n    %s\n", sample, n, s, n / s,
           bytes / 1e6 / s, cpu, bytes / 1e6 / cpu, rc ? "  (FAILED, see the log)" : "",
           summary[0] ? summary : "(no summary line in the log)");
    fflush(stdout);
    return rc;
}

/* The base's descriptor, described once into DIR/base; NULL when describing fails. */
static json_t *describe_base(const char *bin, const char *dir, const base_mesh *m)
{
    char cmd[8192], path[4200], sha[65];
    snprintf(cmd, sizeof cmd, "mkdir -p '%s/meshes' '%s/out' '%s/base' && OMP_NUM_THREADS=1 "
             "OPENBLAS_NUM_THREADS=1 '%s' describe --out '%s/base' '%s' >/dev/null 2>&1", dir,
             dir, dir, bin, dir, m->path);
    sha256_hex(m->bytes, m->size, sha);
    snprintf(path, sizeof path, "%s/base/%s.json", dir, sha);
    return run(cmd) == 0 ? json_load_file(path, 0, NULL) : NULL;
}

static void remove_scratch(const char *dir)
{
    char cmd[4200];
    if (getenv("BENCH_KEEP")) {
        printf("kept %s\n", dir);
        return;
    }
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    run(cmd);
}

static void measure(const char *bin, const char *dir, const base_mesh *m, int count)
{
    double bytes = 0, cpu_mbs = 0;
    double mem = sha_in_memory(m, count, &cpu_mbs);
    printf("SHA-256 in memory                                            %7.1f MB/s  "
           "(%.1f MB per CPU-s)\n", mem, cpu_mbs);
    double rh = read_and_hash(dir, m, count, &bytes, &cpu_mbs);
    printf("read + SHA-256 of the files         %6d files               %7.1f MB/s  "
           "(%.1f files/s; %.1f MB per CPU-s)\n", count, rh, rh * 1e6 / (bytes / count), cpu_mbs);
    fflush(stdout);
    enrol_round(bin, dir, "0", count, bytes);
    enrol_round(bin, dir, "0.02", count, bytes);
}

int main(int argc, char **argv)
{
    const char *bin = getenv("SWKDD_BIN") ? getenv("SWKDD_BIN") : "build/swkdd";
    const char *data = "data/skulls", *mesh = NULL;
    int count = 10000, npos = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--count") && i + 1 < argc)
            count = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--mesh") && i + 1 < argc)
            mesh = argv[++i];
        else if (npos++ == 0)
            bin = argv[i];
        else
            data = argv[i];
    }
    char base_path[4096], dir[] = "/tmp/swkdd-bench-pairs-XXXXXX";
    snprintf(base_path, sizeof base_path, "%s/ct_human_skull.ply", data);
    base_mesh m = {0};
    if (count < 1 || base_load(&m, mesh ? mesh : base_path) < 0 || !mkdtemp(dir)) {
        fprintf(stderr, "usage: bench_enrol_pairs [SWKDD_BINARY] [DATA_DIR] [--count N] "
                "[--mesh FILE]\n");
        return 2;
    }
    count = fits(dir, m.size, count);
    json_t *desc = count > 0 ? describe_base(bin, dir, &m) : NULL;
    double t = now_s();
    if (!desc || make_copies(dir, &m, desc, count) < 0) {
        fprintf(stderr, "bench_enrol_pairs: could not make the collection in %s\n", dir);
        json_decref(desc);
        remove_scratch(dir);
        return 1;
    }
    printf("pre-described enrolment: %d copies of %s (%.2f MB each), made in %.1f s\n", count,
           m.path, m.size / 1e6, now_s() - t);
    fflush(stdout);
    measure(bin, dir, &m, count);
    json_decref(desc);
    free(m.bytes);
    remove_scratch(dir);
    return 0;
}
