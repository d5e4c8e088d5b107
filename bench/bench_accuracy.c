/*
 * bench_accuracy.c — `make bench-accuracy`: the identification benchmark.
 *
 * Every skull in the data directory is enrolled as-is (the gallery). Each is then
 * perturbed — quadric decimation to 50/25/12.5/6.5 % of its faces, rigid motion with
 * scale, Gaussian vertex noise of 0.1 mean edge length (RMS), five small holes, and
 * re-encoding in every format — and each perturbed copy is searched against the
 * gallery. Reported per perturbation: similarity to its source (mean, min) and how often
 * the source ranks first. openforge_skull_c and _d are one identity (near-duplicates), and
 * so are odedstein_skull and odedstein_skull_low (one skull at two resolutions).
 * Usage: bench_accuracy DATA_DIR [--laplacian L] [--cdf-range zero|min] [--max-vertices N]
 *        [--variant V] [--samples M] [--k K] [--verbose] [--quick]
 * --quick leaves out the re-encodings (the slowest part, and the least informative once
 * the readers are known to be exact) and the resolution sweep.
 *
 * The extra perturbations are not among the targets and count in neither the
 * overall top-1, the decimation line nor the separation above them: they are what real
 * labs will also do to a skull, measured so that we learn how robust the descriptor is.
 * Flat 1->4 subdivision (same surface, 4x the faces: resolution independence upwards, and
 * the vertex budget's simplification for the big skulls), a crop of one region of about
 * 3 % of the area (a damaged or partial skull), noise of 0.3 mean edge length (a poor
 * scanner) and anisotropic splits (two rounds of splitting the edges within 45 degrees
 * of a random axis: the same surface, triangles elongated across that axis). They get
 * their own table, top-1 counts and separation, and run under --quick too.
 *
 * The resolution sweep simplifies each skull's largest component to fixed vertex counts
 * and reports the similarity to the source against the vertices used, split at the
 * sample count m: below it every vertex is a sample, which is when a descriptor carries
 * the coarse_mesh warning (docs/method.md "Warnings").
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load.h"
#include "perturb.h"
#include "swkdd.h"

enum { MAX_SKULLS = 64, PERTURBATIONS = 14, FIRST_ENCODING = 7, EXTRAS = 4 };

/* Indices from PERTURBATIONS on: the extra perturbations, see make_perturbed. */
static const char *const extra_names[EXTRAS] = {"subdivide 1->4", "crop 3% area",
                                                "noise 0.3 edge", "anisotropic split"};

typedef struct {
    const char *name;
    swkdd_format format;
    swkdd_encoding encoding;
    double decimate; /* fraction of faces kept, 0 = no decimation */
} perturbation;

static const perturbation perturbations[PERTURBATIONS] = {
    {"decimate 50%", 0, 0, 0.5},
    {"decimate 25%", 0, 0, 0.25},
    {"decimate 12.5%", 0, 0, 0.125},
    {"decimate 6.5%", 0, 0, 0.065},
    {"rigid+scale", 0, 0, 0},
    {"noise 0.1 edge", 0, 0, 0},
    {"5 small holes", 0, 0, 0},
    {"as obj", SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, 0},
    {"as ply ascii", SWKDD_FORMAT_PLY, SWKDD_ENCODING_ASCII, 0},
    {"as ply binary le", SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, 0},
    {"as ply binary be", SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_BE, 0},
    {"as stl ascii", SWKDD_FORMAT_STL, SWKDD_ENCODING_ASCII, 0},
    {"as stl binary", SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_LE, 0},
    {"as off", SWKDD_FORMAT_OFF, SWKDD_ENCODING_ASCII, 0},
};

typedef struct {
    char *name;
    swkdd_mesh *mesh;
    swkdd_descriptor *desc;
    int identity;
} skull;

/* One physical skull, one identity: openforge c and d are near-duplicates (the issue
 * says to treat them as one), and odedstein_skull and _low are the same skull at 50k and
 * 5k vertices (data/skulls/ATTRIBUTION.md). Every other file is its own. */
static int identity_of(const char *name, int index)
{
    if (strstr(name, "openforge_skull_c") || strstr(name, "openforge_skull_d"))
        return 1000;
    if (strstr(name, "odedstein_skull"))
        return 1001;
    return index;
}

static const char *perturbation_name(int p)
{
    return p < PERTURBATIONS ? perturbations[p].name : extra_names[p - PERTURBATIONS];
}

static swkdd_mesh *make_perturbed(const swkdd_mesh *src, int p, int seed)
{
    switch (p - PERTURBATIONS) {
    case 0:
        return perturb_subdivide(src);
    case 1:
        return perturb_crop(src, 0.03, (uint64_t)seed);
    case 2: /* the same seed as noise 0.1: the same displacements, three times larger */
        return perturb_noise(src, 0.3, (uint64_t)seed);
    case 3:
        return perturb_anisotropic(src, 2, (uint64_t)seed);
    }
    const perturbation *pt = &perturbations[p];
    if (pt->decimate > 0) {
        swkdd_mesh *m = swkdd_mesh_copy(src);
        swkdd_mesh_stats st;
        if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, NULL) < 0 ||
            swkdd_mesh_simplify(m, (size_t)(pt->decimate * swkdd_mesh_face_count(m)), NULL) < 0) {
            swkdd_mesh_free(m);
            return NULL;
        }
        return m;
    }
    if (p == 4) {
        swkdd_mesh *m = swkdd_mesh_copy(src);
        perturb_rigid(m, 1.7, (uint64_t)seed);
        return m;
    }
    if (p == 5)
        return perturb_noise(src, 0.1, (uint64_t)seed);
    if (p == 6) {
        int per = (int)(swkdd_mesh_face_count(src) / 1000);
        return perturb_holes(src, 5, per < 10 ? 10 : per, (uint64_t)seed);
    }
    char *buf = NULL;
    size_t size = 0;
    swkdd_mesh *m = NULL;
    if (swkdd_mesh_write(src, pt->format, pt->encoding, &buf, &size, NULL) == 0)
        m = swkdd_mesh_read(buf, size, SWKDD_FORMAT_UNKNOWN, NULL, NULL);
    free(buf);
    return m;
}

/* Similarities of queries to their own identity (genuine) and to every other identity
 * (impostor). Their ROC AUC, P(genuine > impostor), measures separation independently of
 * the similarity scale: squashing all similarities towards 1 cannot raise it. */
typedef struct {
    double *v;
    size_t n, cap;
} score_list;

static void score_add(score_list *l, double x)
{
    if (l->n == l->cap) {
        l->cap = l->cap ? 2 * l->cap : 256;
        l->v = realloc(l->v, l->cap * sizeof *l->v);
    }
    l->v[l->n++] = x;
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* AUC by sorting both lists and merging (ties count one half). */
static double roc_auc(score_list *g, score_list *im)
{
    if (!g->n || !im->n)
        return 0;
    qsort(g->v, g->n, sizeof(double), compare_double);
    qsort(im->v, im->n, sizeof(double), compare_double);
    double wins = 0;
    size_t lo = 0, hi = 0;
    for (size_t i = 0; i < g->n; i++) {
        while (lo < im->n && im->v[lo] < g->v[i])
            lo++;
        if (hi < lo)
            hi = lo;
        while (hi < im->n && im->v[hi] <= g->v[i])
            hi++;
        wins += (double)lo + 0.5 * (double)(hi - lo);
    }
    return wins / ((double)g->n * (double)im->n);
}

static void score_query(const swkdd_descriptor *q, skull *g, int n, int identity,
                        swkdd_variant v, score_list *genuine, score_list *impostor)
{
    for (int i = 0; i < n; i++) {
        double s = 0;
        if (swkdd_compare(q, g[i].desc, v, NULL, &s, NULL) == 0)
            score_add(g[i].identity == identity ? genuine : impostor, s);
    }
}

/* Rank-1 identity of a query: the gallery skull with the highest similarity. */
static int best_match(const swkdd_descriptor *q, skull *g, int n, swkdd_variant v,
                      double *best_similarity)
{
    int best = -1;
    double best_s = -1.0;
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        if (swkdd_compare(q, g[i].desc, v, NULL, &s, NULL) == 0 && s > best_s) {
            best_s = s;
            best = i;
        }
    }
    *best_similarity = best_s;
    return best;
}

/* One perturbation applied to every gallery skull, each copy searched: one table line
 * and, with verbose, one line per skull. */
typedef struct {
    double sum;
    int top1, count;
} row;

static row run_row(skull *g, int n, const swkdd_params *p, swkdd_variant v, int pi,
                   int verbose, score_list *genuine, score_list *impostor)
{
    row r = {0, 0, 0};
    double lo = 1;
    for (int i = 0; i < n; i++) {
        swkdd_error err;
        swkdd_mesh *m = make_perturbed(g[i].mesh, pi, i + 1);
        swkdd_descriptor *d = m ? swkdd_describe(m, p, &err) : NULL;
        double s = 0, best_s = 0;
        int hit = 0, b = -1;
        if (d) {
            swkdd_compare(d, g[i].desc, v, NULL, &s, NULL);
            b = best_match(d, g, n, v, &best_s);
            score_query(d, g, n, g[i].identity, v, genuine, impostor);
            hit = b >= 0 && g[b].identity == g[i].identity;
        }
        if (verbose && hit)
            printf("    %-26s %-18s %.4f rank 1\n", g[i].name, perturbation_name(pi), s);
        else if (verbose)
            printf("    %-26s %-18s %.4f MISSED: %s %.4f%s\n", g[i].name,
                   perturbation_name(pi), s, b >= 0 ? g[b].name : "-", best_s,
                   d ? "" : " (describe failed)");
        r.sum += s;
        lo = s < lo ? s : lo;
        r.top1 += hit;
        r.count++;
        swkdd_descriptor_free(d);
        swkdd_mesh_free(m);
    }
    printf("%-18s %8.4f %8.4f %5d/%d\n", perturbation_name(pi), r.count ? r.sum / r.count : 0,
           lo, r.top1, r.count);
    fflush(stdout);
    return r;
}

/* The extra perturbations' table, with its own totals so the targets above stay the
 * issue's. */
static void run_extras(skull *g, int n, const swkdd_params *p, swkdd_variant v, int verbose)
{
    score_list genuine = {0}, impostor = {0};
    int top1 = 0, total = 0;
    printf("\nextra perturbations (not in the issue's targets, not counted above):\n");
    printf("%-18s %8s %8s %8s\n", "perturbation", "sim_mean", "sim_min", "top1");
    for (int e = 0; e < EXTRAS; e++) {
        row r = run_row(g, n, p, v, PERTURBATIONS + e, verbose, &genuine, &impostor);
        top1 += r.top1;
        total += r.count;
    }
    printf("extra top-1: %d/%d = %.1f%%\n", top1, total, total ? 100.0 * top1 / total : 0);
    printf("extra separation: ROC AUC %.4f (%zu genuine, %zu impostor pairs)\n",
           roc_auc(&genuine, &impostor), genuine.n, impostor.n);
    free(genuine.v);
    free(impostor.v);
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int load_gallery(const char *dirpath, const swkdd_params *p, skull *g)
{
    DIR *dir = opendir(dirpath);
    char *names[MAX_SKULLS];
    int n = 0;
    for (struct dirent *e; dir && (e = readdir(dir)) && n < MAX_SKULLS;)
        if (swkdd_format_from_name(e->d_name) != SWKDD_FORMAT_UNKNOWN)
            names[n++] = strdup(e->d_name);
    if (dir)
        closedir(dir);
    qsort(names, (size_t)n, sizeof *names, compare_names);
    int kept = 0;
    for (int i = 0; i < n; i++) {
        char path[4096], *data = NULL;
        size_t size = 0;
        swkdd_error err;
        snprintf(path, sizeof path, "%s/%s", dirpath, names[i]);
        swkdd_mesh *m = NULL;
        if (cli_read_file(path, &data, &size, &err) == 0)
            m = swkdd_mesh_read(data, size, swkdd_format_from_name(names[i]), NULL, &err);
        free(data);
        swkdd_descriptor *d = m ? swkdd_describe(m, p, &err) : NULL;
        if (!d) {
            fprintf(stderr, "bench_accuracy: %s: %s\n", names[i], err.text);
            swkdd_mesh_free(m);
            free(names[i]);
            continue;
        }
        g[kept] = (skull){names[i], m, d, identity_of(names[i], i)};
        kept++;
    }
    return kept;
}

static void print_gallery_spread(skull *g, int n, swkdd_variant v)
{
    double lo = 1, hi = 0, sum = 0;
    int pairs = 0;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            if (g[i].identity == g[j].identity)
                continue;
            double s = 0;
            swkdd_compare(g[i].desc, g[j].desc, v, NULL, &s, NULL);
            lo = s < lo ? s : lo;
            hi = s > hi ? s : hi;
            sum += s;
            pairs++;
        }
    printf("different skulls: %d pairs, similarity mean %.3f, min %.3f, max %.3f\n\n", pairs,
           pairs ? sum / pairs : 0, lo, hi);
}


/* Similarity to the source of copies simplified to fixed vertex counts, split at m. */
enum { SWEEP_COUNTS = 11 };
static const size_t sweep_counts[SWEEP_COUNTS] = {300,  500,  750,  1000, 1500, 2000,
                                                  3000, 4000, 6000, 8000, 12000};

typedef struct {
    double sum, lo;
    int n, below;
} sweep_cell;

static void sweep_add(sweep_cell *c, double s)
{
    if (!c->n || s < c->lo)
        c->lo = s;
    c->sum += s;
    c->n++;
    c->below += s < 0.95;
}

static void sweep_print(const char *label, const sweep_cell *c)
{
    if (c->n)
        printf("%-26s %8.4f %8.4f %5d/%d\n", label, c->sum / c->n, c->lo, c->below, c->n);
}

static void resolution_sweep(skull *g, int n, const swkdd_params *p, swkdd_variant v)
{
    sweep_cell cells[SWEEP_COUNTS] = {{0}}, coarse = {0}, fine = {0};
    for (int i = 0; i < n; i++) {
        swkdd_mesh *src = swkdd_mesh_copy(g[i].mesh);
        swkdd_mesh_stats st;
        if (!src || swkdd_mesh_clean(src, SWKDD_COMPONENTS_LARGEST, &st, NULL) < 0) {
            swkdd_mesh_free(src);
            continue;
        }
        for (int c = 0; c < SWEEP_COUNTS; c++) {
            if (sweep_counts[c] >= 0.9 * swkdd_mesh_vertex_count(src))
                break;
            swkdd_mesh *m = swkdd_mesh_copy(src);
            swkdd_descriptor *d = NULL;
            if (m && swkdd_mesh_simplify_to_vertices(m, sweep_counts[c], NULL) == 0)
                d = swkdd_describe(m, p, NULL);
            double s = 0;
            if (d && swkdd_compare(d, g[i].desc, v, NULL, &s, NULL) == 0) {
                sweep_add(&cells[c], s);
                sweep_add(swkdd_descriptor_warnings(d) ? &coarse : &fine, s);
            }
            swkdd_descriptor_free(d);
            swkdd_mesh_free(m);
        }
        swkdd_mesh_free(src);
    }
    printf("\nresolution sweep (largest component simplified to N vertices):\n");
    printf("%-26s %8s %8s %s\n", "vertices", "sim_mean", "sim_min", "below 0.95");
    for (int c = 0; c < SWEEP_COUNTS; c++) {
        char label[32];
        snprintf(label, sizeof label, "%zu", sweep_counts[c]);
        sweep_print(label, &cells[c]);
    }
    char label[64];
    snprintf(label, sizeof label, "under %d (coarse_mesh)", p->samples);
    sweep_print(label, &coarse);
    snprintf(label, sizeof label, "%d or more", p->samples);
    sweep_print(label, &fine);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bench_accuracy DATA_DIR [--laplacian L] [--cdf-range R] [--max-vertices N] "
                        "[--variant V] [--samples M] [--k K] [--verbose]\n");
        return 2;
    }
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_variant v = SWKDD_VARIANT_SWKDD;
    int verbose = 0, quick = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--laplacian") && i + 1 < argc)
            swkdd_laplacian_from_name(argv[++i], &p.laplacian);
        else if (!strcmp(argv[i], "--cdf-range") && i + 1 < argc)
            swkdd_cdf_range_from_name(argv[++i], &p.cdf_range);
        else if (!strcmp(argv[i], "--max-vertices") && i + 1 < argc)
            p.max_vertices = (size_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--samples") && i + 1 < argc)
            p.samples = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--k") && i + 1 < argc)
            p.k = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--variant") && i + 1 < argc)
            swkdd_variant_from_name(argv[++i], &v);
        else if (!strcmp(argv[i], "--verbose"))
            verbose = 1;
        else if (!strcmp(argv[i], "--quick"))
            quick = 1;
    }
    printf("params: k=%d samples=%d bins=%d laplacian=%s cdf_range=%s max_vertices=%zu "
           "variant=%s\n", p.k, p.samples, p.bins, swkdd_laplacian_name(p.laplacian),
           swkdd_cdf_range_name(p.cdf_range), p.max_vertices,
           swkdd_variant_name(v));
    skull g[MAX_SKULLS];
    int n = load_gallery(argv[1], &p, g);
    printf("gallery: %d skulls\n", n);
    print_gallery_spread(g, n, v);
    printf("%-18s %8s %8s %8s\n", "perturbation", "sim_mean", "sim_min", "top1");
    int total_top1 = 0, total = 0, decimation_ok = 1;
    score_list genuine = {0}, impostor = {0};
    for (int pi = 0; pi < (quick ? FIRST_ENCODING : PERTURBATIONS); pi++) {
        row r = run_row(g, n, &p, v, pi, verbose, &genuine, &impostor);
        if (perturbations[pi].decimate > 0 && r.count && r.sum / r.count < 0.95)
            decimation_ok = 0;
        total_top1 += r.top1;
        total += r.count;
    }
    double rate = total ? 100.0 * total_top1 / total : 0;
    printf("\noverall top-1: %d/%d = %.1f%% (target >= 95%%): %s\n", total_top1, total, rate,
           rate >= 95.0 ? "met" : "MISSED");
    printf("mean similarity >= 0.95 at every decimation level: %s\n",
           decimation_ok ? "met" : "MISSED");
    printf("separation: ROC AUC of genuine vs impostor similarities %.4f (%zu genuine, %zu "
           "impostor pairs)\n", roc_auc(&genuine, &impostor), genuine.n, impostor.n);
    free(genuine.v);
    free(impostor.v);
    run_extras(g, n, &p, v, verbose);
    if (!quick)
        resolution_sweep(g, n, &p, v);
    for (int i = 0; i < n; i++) {
        swkdd_descriptor_free(g[i].desc);
        swkdd_mesh_free(g[i].mesh);
        free(g[i].name);
    }
    return 0;
}
