/*
 * paper_resample.c — `make paper`, resampling (the paper's Table 3, §4.3): every skull of
 * DATA_DIR with at least --min-vertices vertices (default 20,000) resampled by the
 * pipeline's quadric simplifier to the paper's vertex fractions 1, 0.44, 0.23, 0.12 and
 * 0.05 (its 38,223 -> 16,998, 8,621, 4,713, 1,924), each described with the default
 * parameters but for the vertex budget, and the 5 x 5 similarity matrix of the five
 * under every reading.
 *
 * The budget is off (max_vertices = 0) because the default budget (20,000) simplifies
 * every larger mesh to 20,000 vertices before its spectrum: on a 50,000-vertex skull the
 * fractions 1 and 0.44 would both reach the spectrum at 20,000 and the experiment would
 * measure the simplifier twice instead of the resolution.
 *
 * Prints TSV: a header, then one row per skull, reading and matrix cell: skull, the
 * cleaned skull's vertices, reading, row and column (0..4), their fractions, the vertices
 * each resampled mesh has, and the similarity. Deterministic (no randomness; the math
 * libraries run single-threaded).
 *
 * Usage: paper_resample DATA_DIR [--min-vertices N] [--only NAME] [--source-vertices N]
 *        [--threads 1|2]
 * --only keeps the skulls whose file name contains NAME; --source-vertices first resamples
 * each skull to at most N vertices (a small, quick run for tests/paper.test.sh).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper_common.h"

enum { FRACTIONS = 5, MAX_SKULLS = 64 };
static const double fractions[FRACTIONS] = {1.0, 0.44, 0.23, 0.12, 0.05};

typedef struct {
    const char *dir, *only;
    size_t min_vertices, source_vertices;
    int threads;
} options;

typedef struct {
    char *name;
    swkdd_mesh *source;   /* cleaned (and reduced to --source-vertices) */
    size_t vertices[FRACTIONS];
    swkdd_descriptor *d[FRACTIONS];
} skull;

typedef struct {
    skull s[MAX_SKULLS];
    int n, failed;
    swkdd_params params;
} run;

static void describe_job(void *ctx, int job)
{
    run *r = ctx;
    skull *s = &r->s[job / FRACTIONS];
    int f = job % FRACTIONS;
    size_t nv = swkdd_mesh_vertex_count(s->source);
    size_t want = f == 0 ? 0 : (size_t)llround(fractions[f] * (double)nv);
    swkdd_error err = {0};
    swkdd_mesh *m = paper_resampled(s->source, SWKDD_COMPONENTS_ALL, want, &err);
    if (m) {
        s->vertices[f] = swkdd_mesh_vertex_count(m);
        s->d[f] = swkdd_describe(m, &r->params, &err);
    }
    if (s->d[f] && swkdd_descriptor_stats(s->d[f])->simplified) {
        snprintf(err.text, sizeof err.text, "the pipeline simplified it again");
        swkdd_descriptor_free(s->d[f]);
        s->d[f] = NULL;
    }
    if (!s->d[f]) {
        fprintf(stderr, "paper_resample: %s at %.2f: %s\n", s->name, fractions[f], err.text);
        r->failed = 1;
    }
    swkdd_mesh_free(m);
}

/* Reads the skulls that qualify; -1 on a file that does not read. */
static int load(run *r, const options *o)
{
    int count = 0;
    char **names = paper_list_meshes(o->dir, MAX_SKULLS, &count);
    int rc = names ? 0 : -1;
    for (int i = 0; rc == 0 && i < count; i++) {
        if (o->only && !strstr(names[i], o->only))
            continue;
        swkdd_error err = {0};
        swkdd_mesh *raw = paper_read_mesh(o->dir, names[i], &err);
        swkdd_mesh *m = raw ? paper_resampled(raw, r->params.components, o->source_vertices,
                                              &err)
                            : NULL;
        swkdd_mesh_free(raw);
        if (!m) {
            fprintf(stderr, "paper_resample: %s/%s: %s\n", o->dir, names[i], err.text);
            rc = -1;
        } else if (swkdd_mesh_vertex_count(m) < o->min_vertices) {
            swkdd_mesh_free(m);
        } else {
            r->s[r->n].name = strdup(names[i]);
            r->s[r->n++].source = m;
        }
    }
    paper_free_names(names, count);
    if (rc == 0 && r->n == 0) {
        fprintf(stderr, "paper_resample: no skull in %s has %zu vertices or more\n", o->dir,
                o->min_vertices);
        rc = -1;
    }
    return rc;
}

static void print_tsv(const run *r)
{
    printf("skull\tvertices\treading\trow\tcol\tfraction_row\tfraction_col\tvertices_row\t"
           "vertices_col\tsimilarity\n");
    for (int k = 0; k < r->n; k++) {
        const skull *s = &r->s[k];
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            for (int i = 0; i < FRACTIONS; i++)
                for (int j = 0; j < FRACTIONS; j++)
                    printf("%s\t%zu\t%s\t%d\t%d\t%.2f\t%.2f\t%zu\t%zu\t%.6f\n", s->name,
                           swkdd_mesh_vertex_count(s->source),
                           swkdd_variant_name(paper_readings[v]), i, j, fractions[i],
                           fractions[j], s->vertices[i], s->vertices[j],
                           paper_similarity(s->d[i], s->d[j], paper_readings[v]));
    }
}

static int parse_options(int argc, char **argv, options *o)
{
    *o = (options){.min_vertices = 20000, .threads = 2};
    if (argc < 2 || argv[1][0] == '-')
        return -1;
    o->dir = argv[1];
    for (int i = 2; i < argc; i += 2) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        char *end = NULL;
        long n = v ? strtol(v, &end, 10) : -1;
        int number = v && end && *end == '\0' && n >= 0;
        if (v && !strcmp(a, "--only"))
            o->only = v;
        else if (number && !strcmp(a, "--min-vertices"))
            o->min_vertices = (size_t)n;
        else if (number && n > 0 && !strcmp(a, "--source-vertices"))
            o->source_vertices = (size_t)n;
        else if (number && (n == 1 || n == 2) && !strcmp(a, "--threads"))
            o->threads = (int)n;
        else {
            fprintf(stderr, "paper_resample: %s%s%s: not understood\n", a, v ? " " : "",
                    v ? v : "");
            return -1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    static run r;
    options o;
    if (parse_options(argc, argv, &o) < 0) {
        fputs("usage: paper_resample DATA_DIR [--min-vertices N] [--only NAME] "
              "[--source-vertices N] [--threads 1|2]\n", stderr);
        return 2;
    }
    paper_threads_setup(argv);
    swkdd_params_init(&r.params);
    r.params.max_vertices = 0; /* the resampling is what differs, not the budget */
    int rc = load(&r, &o) < 0 ? 1 : 0;
    if (rc == 0)
        paper_run_jobs(r.n * FRACTIONS, o.threads, describe_job, &r);
    if (rc == 0 && !r.failed)
        print_tsv(&r);
    for (int k = 0; k < r.n; k++) {
        for (int f = 0; f < FRACTIONS; f++)
            swkdd_descriptor_free(r.s[k].d[f]);
        swkdd_mesh_free(r.s[k].source);
        free(r.s[k].name);
    }
    return rc || r.failed ? 1 : 0;
}
