/*
 * paper_morph.c — `make paper`, morphing (the paper's Tables 1–2 and Fig. 5, §4.1): for
 * each skull and seed, R1 is the skull resampled to at most --vertices vertices (default
 * 10,000, under the default budget so that the pipeline keeps every morph's connectivity)
 * and R2 a smooth deformation of R1 with the same connectivity; the morphs are
 * M_a = (1 - a) R1 + a R2 at a = 0.2, 0.4, 0.6, 0.8, and the 6 x 6 similarity matrix of
 * R1, the four morphs and R2 is printed under every reading.
 *
 * The deformation: phi, a sum of six Gaussian bumps, each centred on a seeded vertex with
 * a seeded width (0.25 to 0.5 of the RMS radius), sign and weight, scaled to max |phi| = 1;
 * R2 moves every vertex of R1 along the ray from the centroid to exp(A phi) times its
 * distance (A = 0.1: a bump swells or flattens the skull by up to 10 %). A radial stretch
 * moves both faces of a thin wall alike, so the surface does not fold where a normal
 * field would, and never pushes a vertex through the centroid.
 * The amplitude A is found by bisection so that the SWKDD similarity S(R1, R2) is within
 * --tolerance (default 0.01) of --target (default 0.82, the paper's male S(R1, R2));
 * --size-on READING aims at another reading's S(R1, R2) instead (the report's control:
 * R2 sized on the spectrum, a far smaller deformation).
 *
 * Prints TSV: a header, then one row per skull, seed, reading and matrix cell: skull,
 * seed, vertices of R1, amplitude A (the log stretch at phi's peak), target, tolerance,
 * the reached S(R1, R2) (of the reading sized on), whether it is within the tolerance
 * (on_target; 0 when S jumps across the target, find_amplitude), S at the final bracket's
 * two ends, the describes the bisection took, reading, row and column (0..5), their a (0 = R1, 1 = R2),
 * the similarity and the reading R2 was sized on. Deterministic: seeded, no timings.
 *
 * Usage: paper_morph DATA_DIR [--skulls A,B,...] [--seeds N] [--vertices N]
 *        [--target S] [--tolerance T] [--size-on READING] [--threads 1|2] [--trace]
 * --trace prints every amplitude the bisection tries, and its S(R1, R2), on stderr.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper_common.h"
#include "perturb.h"

enum { MORPHS = 6, BUMPS = 6, MAX_CONFIGS = 256, MAX_SKULLS = 32, BISECTIONS = 24 };
/* The bracket's first amplitude, and the one past which it stops doubling (exp(4): 55
 * times the radius; the last doubling may go up to twice that). */
static const double FIRST_AMPLITUDE = 0.1, MAX_AMPLITUDE = 4.0;
static const double morph_a[MORPHS] = {0.0, 0.2, 0.4, 0.6, 0.8, 1.0};
static const char default_skulls[] =
    "odedstein_skull.obj,ct_human_skull.ply,strixman_skull.obj,openforge_skull_a.stl";

typedef struct {
    const char *dir;
    char *skulls; /* comma-separated, owned */
    int seeds, threads, trace;
    swkdd_variant sized_on; /* the reading whose S(R1, R2) the bisection aims at */
    size_t vertices;
    double target, tolerance;
} options;

typedef struct {
    const char *name;
    const swkdd_mesh *raw;
    int seed;
    size_t vertices;
    double amplitude, reached;
    double s_lo, s_hi; /* S at the final bracket's ends */
    int describes, on_target;
    swkdd_descriptor *d[MORPHS];
} config;

typedef struct {
    config c[MAX_CONFIGS];
    int n, failed;
    const options *o;
    swkdd_params params;
} run;

/* The seeded bump sum phi at every vertex, scaled to max |phi| = 1, and the centroid. */
static double *bump_field(const swkdd_mesh *m, int seed, double centroid[3])
{
    size_t nv = swkdd_mesh_vertex_count(m);
    const double *x = swkdd_mesh_vertices(m);
    double *phi = calloc(nv, sizeof *phi), *c = centroid, rms = 0, peak = 0;
    if (!phi)
        return NULL;
    c[0] = c[1] = c[2] = 0;
    for (size_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++)
            c[k] += x[3 * i + k] / (double)nv;
    for (size_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++)
            rms += (x[3 * i + k] - c[k]) * (x[3 * i + k] - c[k]) / (double)nv;
    rms = sqrt(rms);
    perturb_rng rng = {0x9e3779b97f4a7c15ull ^ ((uint64_t)seed * 2654435761u + 17)};
    for (int b = 0; b < BUMPS; b++) {
        size_t at = (size_t)(perturb_uniform(&rng) * (double)nv) % nv;
        double width = (0.25 + 0.25 * perturb_uniform(&rng)) * rms;
        double weight = (perturb_uniform(&rng) < 0.5 ? -1.0 : 1.0) *
                        (0.5 + 0.5 * perturb_uniform(&rng));
        for (size_t i = 0; i < nv; i++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++)
                d2 += (x[3 * i + k] - x[3 * at + k]) * (x[3 * i + k] - x[3 * at + k]);
            phi[i] += weight * exp(-d2 / (2 * width * width));
        }
    }
    for (size_t i = 0; i < nv; i++)
        peak = fabs(phi[i]) > peak ? fabs(phi[i]) : peak;
    for (size_t i = 0; peak > 0 && i < nv; i++)
        phi[i] /= peak;
    return phi;
}

/* (1 - a) R1 + a R2 on R1's faces, where R2 moves each vertex of R1 along the ray from the
 * centroid c to exp(amplitude phi) times its distance: R2 = c + (R1 - c) exp(A phi). */
static swkdd_mesh *morph(const swkdd_mesh *r1, const double *phi, const double c[3],
                         double amplitude, double a, swkdd_error *err)
{
    size_t nv = swkdd_mesh_vertex_count(r1);
    const double *x = swkdd_mesh_vertices(r1);
    double *y = malloc(3 * nv * sizeof *y);
    if (!y)
        return NULL;
    for (size_t i = 0; i < nv; i++) {
        double stretch = exp(amplitude * phi[i]);
        for (int k = 0; k < 3; k++) {
            double r2 = c[k] + (x[3 * i + k] - c[k]) * stretch;
            y[3 * i + k] = (1.0 - a) * x[3 * i + k] + a * r2;
        }
    }
    swkdd_mesh *m = swkdd_mesh_new(y, nv, swkdd_mesh_faces(r1), swkdd_mesh_face_count(r1), err);
    free(y);
    return m;
}

/* The similarity of R2 at this amplitude to R1 (d[0]) under the reading R2 is sized on;
 * NAN on failure. */
static double similarity_at(run *r, config *c, const swkdd_mesh *r1, const double *phi,
                            const double centroid[3], double amplitude)
{
    swkdd_error err = {0};
    swkdd_mesh *m = morph(r1, phi, centroid, amplitude, 1.0, &err);
    swkdd_descriptor *d = m ? swkdd_describe(m, &r->params, &err) : NULL;
    c->describes++;
    double s = paper_similarity(c->d[0], d, r->o->sized_on);
    if (r->o->trace)
        fprintf(stderr, "paper_morph: %s seed %d: A = %.6f, S(R1, R2) = %.6f\n", c->name,
                c->seed, amplitude, s);
    if (!d)
        fprintf(stderr, "paper_morph: %s seed %d at A = %g: %s\n", c->name, c->seed, amplitude,
                err.text);
    swkdd_descriptor_free(d);
    swkdd_mesh_free(m);
    return s;
}

/* Bisection on the amplitude until S(R1, R2) is within the tolerance of the target; the
 * bracket first doubles from FIRST_AMPLITUDE until S falls below the target. S is not
 * continuous in A everywhere (wkdd_cdf's thresholds span the largest distance between
 * sample points, which can jump when farthest-point sampling picks another point): when
 * the bracket closes on a jump across the target, the end nearer the target is kept and
 * on_target is 0. -1 on a failed describe. */
static int find_amplitude(run *r, config *c, const swkdd_mesh *r1, const double *phi,
                          const double centroid[3])
{
    const options *o = r->o;
    double lo = 0.0, s_lo = 1.0, hi = FIRST_AMPLITUDE;
    double s_hi = similarity_at(r, c, r1, phi, centroid, hi);
    while (isfinite(s_hi) && s_hi > o->target + o->tolerance && hi < MAX_AMPLITUDE)
        lo = hi, s_lo = s_hi, hi *= 2.0, s_hi = similarity_at(r, c, r1, phi, centroid, hi);
    double mid = hi, s = s_hi;
    for (int i = 0; i < BISECTIONS && isfinite(s) && fabs(s - o->target) > o->tolerance &&
                    s_hi <= o->target && hi - lo > 1e-4 * hi;
         i++) {
        mid = 0.5 * (lo + hi);
        s = similarity_at(r, c, r1, phi, centroid, mid);
        if (s > o->target)
            lo = mid, s_lo = s;
        else
            hi = mid, s_hi = s;
    }
    if (!isfinite(s))
        return -1;
    c->on_target = fabs(s - o->target) <= o->tolerance;
    c->s_lo = s_lo;
    c->s_hi = s_hi;
    if (!c->on_target) {
        int low = fabs(s_lo - o->target) < fabs(s_hi - o->target);
        mid = low ? lo : hi;
        s = low ? s_lo : s_hi;
        fprintf(stderr, "paper_morph: %s seed %d: S(R1, R2) jumps from %.4f at A = %.6f to "
                "%.4f at A = %.6f, across the target %g; kept A = %.6f\n", c->name, c->seed,
                s_lo, lo, s_hi, hi, o->target, mid);
    }
    c->amplitude = mid;
    c->reached = s;
    return 0;
}

static void morph_job(void *ctx, int job)
{
    run *r = ctx;
    config *c = &r->c[job];
    swkdd_error err = {0};
    swkdd_mesh *r1 = paper_resampled(c->raw, r->params.components, r->o->vertices, &err);
    double centroid[3];
    double *phi = r1 ? bump_field(r1, c->seed, centroid) : NULL;
    int rc = phi && (c->d[0] = swkdd_describe(r1, &r->params, &err)) ? 0 : -1;
    if (r1)
        c->vertices = swkdd_mesh_vertex_count(r1);
    if (rc == 0)
        rc = find_amplitude(r, c, r1, phi, centroid);
    for (int k = 1; rc == 0 && k < MORPHS; k++) {
        swkdd_mesh *m = morph(r1, phi, centroid, c->amplitude, morph_a[k], &err);
        c->d[k] = m ? swkdd_describe(m, &r->params, &err) : NULL;
        rc = c->d[k] ? 0 : -1;
        swkdd_mesh_free(m);
    }
    if (rc < 0) {
        if (err.text[0])
            fprintf(stderr, "paper_morph: %s seed %d: %s\n", c->name, c->seed, err.text);
        r->failed = 1;
    }
    free(phi);
    swkdd_mesh_free(r1);
}

static void print_tsv(const run *r)
{
    printf("skull\tseed\tvertices\tamplitude\ttarget\ttolerance\treached\ton_target\ts_lo\t"
           "s_hi\tdescribes\treading\trow\tcol\ta_row\ta_col\tsimilarity\tsized_on\n");
    for (int n = 0; n < r->n; n++) {
        const config *c = &r->c[n];
        for (int v = 0; v < SWKDD_VARIANT_COUNT; v++)
            for (int i = 0; i < MORPHS; i++)
                for (int j = 0; j < MORPHS; j++)
                    printf("%s\t%d\t%zu\t%.6f\t%g\t%g\t%.6f\t%d\t%.6f\t%.6f\t%d\t%s\t%d\t%d\t"
                           "%.1f\t%.1f\t%.6f\t%s\n", c->name, c->seed, c->vertices, c->amplitude,
                           r->o->target, r->o->tolerance, c->reached, c->on_target, c->s_lo,
                           c->s_hi, c->describes,
                           swkdd_variant_name(paper_readings[v]), i, j, morph_a[i], morph_a[j],
                           paper_similarity(c->d[i], c->d[j], paper_readings[v]),
                           swkdd_variant_name(r->o->sized_on));
    }
}

/* Reads the listed skulls into raw[] and makes one config per skull and seed. */
static int load(run *r, swkdd_mesh **raw, int *nraw)
{
    const options *o = r->o;
    for (char *save = NULL, *name = strtok_r(o->skulls, ",", &save); name;
         name = strtok_r(NULL, ",", &save)) {
        swkdd_error err = {0};
        if (*nraw == MAX_SKULLS || !(raw[*nraw] = paper_read_mesh(o->dir, name, &err))) {
            fprintf(stderr, "paper_morph: %s/%s: %s\n", o->dir, name,
                    *nraw == MAX_SKULLS ? "too many skulls" : err.text);
            return -1;
        }
        for (int s = 1; s <= o->seeds && r->n < MAX_CONFIGS; s++)
            r->c[r->n++] = (config){.name = name, .raw = raw[*nraw], .seed = s};
        (*nraw)++;
    }
    return r->n ? 0 : -1;
}

static int parse_options(int argc, char **argv, options *o)
{
    *o = (options){.seeds = 3, .threads = 2, .vertices = 10000, .target = 0.82,
                   .tolerance = 0.01, .sized_on = SWKDD_VARIANT_SWKDD};
    if (argc < 2 || argv[1][0] == '-')
        return -1;
    o->dir = argv[1];
    const char *skulls = default_skulls;
    for (int i = 2; i < argc; i += 2) {
        if (!strcmp(argv[i], "--trace")) {
            o->trace = 1, i--;
            continue;
        }
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        char *end = NULL;
        double x = v ? strtod(v, &end) : NAN;
        int number = v && end && end != v && *end == '\0' && isfinite(x);
        if (v && !strcmp(a, "--skulls") && *v)
            skulls = v;
        else if (number && x >= 1 && x <= 50 && x == floor(x) && !strcmp(a, "--seeds"))
            o->seeds = (int)x;
        else if (number && x >= 200 && x == floor(x) && !strcmp(a, "--vertices"))
            o->vertices = (size_t)x;
        else if (number && x > 0 && x < 1 && !strcmp(a, "--target"))
            o->target = x;
        else if (number && x > 0 && x < 0.5 && !strcmp(a, "--tolerance"))
            o->tolerance = x;
        else if (number && (x == 1 || x == 2) && !strcmp(a, "--threads"))
            o->threads = (int)x;
        else if (v && !strcmp(a, "--size-on") && swkdd_variant_from_name(v, &o->sized_on) == 0)
            ;
        else {
            fprintf(stderr, "paper_morph: %s%s%s: not understood\n", a, v ? " " : "",
                    v ? v : "");
            return -1;
        }
    }
    return (o->skulls = strdup(skulls)) ? 0 : -1;
}

int main(int argc, char **argv)
{
    static run r;
    static swkdd_mesh *raw[MAX_SKULLS];
    options o;
    int nraw = 0;
    if (parse_options(argc, argv, &o) < 0) {
        fputs("usage: paper_morph DATA_DIR [--skulls A,B,...] [--seeds N] [--vertices N] "
              "[--target S] [--tolerance T] [--size-on READING] [--threads 1|2] [--trace]\n",
              stderr);
        return 2;
    }
    paper_threads_setup(argv);
    swkdd_params_init(&r.params);
    r.o = &o;
    int rc = load(&r, raw, &nraw) < 0 ? 1 : 0;
    if (rc == 0)
        paper_run_jobs(r.n, o.threads, morph_job, &r);
    if (rc == 0 && !r.failed)
        print_tsv(&r);
    for (int n = 0; n < r.n; n++)
        for (int k = 0; k < MORPHS; k++)
            swkdd_descriptor_free(r.c[n].d[k]);
    for (int k = 0; k < nraw; k++)
        swkdd_mesh_free(raw[k]);
    free(o.skulls);
    return rc || r.failed ? 1 : 0;
}
