/*
 * distractors.c — the padded gallery's synthetic skulls and their descriptor cache (see
 * distractors.h).
 */
#include "distractors.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sys/stat.h>

#include "perturb.h"
#include "threads.h"

/* Bumped whenever the distractors made for a seed change: old cache files are then unused. */
enum { DEFORMATION_VERSION = 4, MAX_LEVEL = 4, BUMPS = 24 };
static const char CACHE_MAGIC[8] = "SWKDDST3";
/* The smallest distances between two different skulls of data/skulls after alignment
 * (docs/method.md "Identity by geometry"): every distractor is at least this far from the
 * skull it deforms, at the median and at the 90th percentile. */
static const double BETWEEN_PERSON_MEDIAN_MIN = 0.0284, BETWEEN_PERSON_P90_MIN = 0.075;

static void centre_and_radius(const double *x, size_t nv, double c[3], double *radius)
{
    c[0] = c[1] = c[2] = 0;
    for (size_t i = 0; i < nv; i++)
        for (int d = 0; d < 3; d++)
            c[d] += x[3 * i + d] / (double)nv;
    double ss = 0;
    for (size_t i = 0; i < nv; i++)
        for (int d = 0; d < 3; d++)
            ss += (x[3 * i + d] - c[d]) * (x[3 * i + d] - c[d]);
    *radius = sqrt(ss / (double)(nv ? nv : 1));
}

/* The bumps' RMS displacement, as a share of the RMS radius, is drawn from [LO, HI]; their
 * widths from [0.3, 0.6] of the radius. Chosen so that, before any enlargement, the
 * distractors' median and p90 distances to their source fall where the shared skulls'
 * between-person ones do (median 2.8-6.2 %, p90 7.5-21 % of the radius; a sample of 48
 * gave median 2.0 / 3.3 / 6.2 % and p90 7.1 / 10.3 / 18.5 % at the 10th / 50th / 90th
 * percentiles). */
static const double DISTRACTOR_RMS_LO = 0.13, DISTRACTOR_RMS_HI = 0.26;
static const double BUMP_WIDTH_LO = 0.3, BUMP_WIDTH_HI = 0.6;

typedef struct {
    double centre[3], width, amplitude;
} bump;

/* The bumps' displacement of every vertex (dx, 3 per vertex), along the direction from c,
 * with their mean push taken out (a uniform push is only a change of size, which the
 * alignment's scale undoes). */
static void bump_field(const double *x, size_t nv, const double c[3], const bump *b, int nb,
                       double *dx)
{
    double mean = 0;
    for (size_t i = 0; i < nv; i++) {
        const double *p = x + 3 * i;
        double push = 0;
        for (int k = 0; k < nb; k++) {
            double d2 = 0;
            for (int d = 0; d < 3; d++)
                d2 += (p[d] - b[k].centre[d]) * (p[d] - b[k].centre[d]);
            push += b[k].amplitude * exp(-d2 / (2 * b[k].width * b[k].width));
        }
        dx[3 * i] = push;
        mean += push / (double)nv;
    }
    for (size_t i = 0; i < nv; i++) {
        const double *p = x + 3 * i;
        double r[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
        double len = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), push = dx[3 * i] - mean;
        for (int d = 0; d < 3; d++)
            dx[3 * i + d] = len > 0 ? push * r[d] / len : 0;
    }
}

swkdd_mesh *distractor_mesh(const swkdd_mesh *source, uint64_t seed, int level)
{
    size_t nv = swkdd_mesh_vertex_count(source), nf = swkdd_mesh_face_count(source);
    const double *x = swkdd_mesh_vertices(source);
    double *y = malloc(3 * nv * sizeof *y), *dx = malloc(3 * nv * sizeof *dx), c[3], radius;
    if (!y || !dx || !nv)
        return free(y), free(dx), NULL;
    centre_and_radius(x, nv, c, &radius);
    perturb_rng r = {seed * 6364136223846793005ULL + 1442695040888963407ULL};
    /* The size of this skull's difference: the bumps' RMS displacement, drawn per
     * distractor so that the median distance after alignment falls where the shared
     * skulls' between-person medians do, 2.8 to 6.2 % of the radius
     * (bench/identities_pairs.tsv; the bench prints the distractors' own). */
    double size = radius * (DISTRACTOR_RMS_LO + (DISTRACTOR_RMS_HI - DISTRACTOR_RMS_LO) *
                                                    perturb_uniform(&r));
    bump b[BUMPS];
    for (int k = 0; k < BUMPS; k++) {
        size_t at = (size_t)(perturb_uniform(&r) * (double)nv) % nv;
        memcpy(b[k].centre, x + 3 * at, sizeof b[k].centre);
        b[k].width =
            radius * (BUMP_WIDTH_LO + (BUMP_WIDTH_HI - BUMP_WIDTH_LO) * perturb_uniform(&r));
        b[k].amplitude = perturb_gauss(&r);
    }
    double axis[3] = {perturb_gauss(&r), perturb_gauss(&r), perturb_gauss(&r)};
    double norm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    for (int d = 0; d < 3; d++)
        axis[d] = norm > 0 ? axis[d] / norm : (d == 0);
    /* A proportion of its own, 2-6 % longer or shorter along the axis, apart from the bumps'
     * size (the field's units are the mesh's, the stretch's none). */
    double stretch = (perturb_uniform(&r) < 0.5 ? -1 : 1) * (0.02 + 0.04 * perturb_uniform(&r));
    bump_field(x, nv, c, b, BUMPS, dx);
    double ss = 0;
    for (size_t i = 0; i < 3 * nv; i++)
        ss += dx[i] * dx[i];
    double gain = ss > 0 ? pow(1.5, level) * size / sqrt(ss / (double)nv) : 0;
    for (size_t i = 0; i < nv; i++) {
        double along = 0;
        for (int d = 0; d < 3; d++)
            along += (x[3 * i + d] - c[d]) * axis[d];
        for (int d = 0; d < 3; d++)
            y[3 * i + d] = x[3 * i + d] + gain * dx[3 * i + d] + stretch * along * axis[d];
    }
    free(dx);
    swkdd_mesh *m = swkdd_mesh_new(y, nv, swkdd_mesh_faces(source), nf, NULL);
    free(y);
    return m;
}

/* ---- the descriptor cache ------------------------------------------------------------ */

static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 1099511628211ULL;
    return h;
}

int distractor_cache_path(const char *dir, const swkdd_mesh *source, uint64_t seed,
                          const swkdd_params *p, char *out, size_t size)
{
    uint64_t h = 14695981039346656037ULL;
    h = fnv1a(h, swkdd_mesh_vertices(source), 3 * swkdd_mesh_vertex_count(source) * sizeof(double));
    h = fnv1a(h, swkdd_mesh_faces(source), 3 * swkdd_mesh_face_count(source) * sizeof(uint32_t));
    char params[256];
    snprintf(params, sizeof params, "%d %d %.17g %d %d %d %d %d %zu %d %d %d",
             p->k, p->energies, p->wks_variance, p->samples, p->bins, (int)p->laplacian,
             (int)p->cdf_range, (int)p->components, p->max_vertices, (int)p->spectrum_mass,
             (int)p->holes, (int)p->fairing);
    uint64_t hp = fnv1a(14695981039346656037ULL, params, strlen(params));
    int n = snprintf(out, size, "%s/%016llx-s%llu-d%d-f%d-%016llx.bin", dir,
                     (unsigned long long)h, (unsigned long long)seed, DEFORMATION_VERSION,
                     SWKDD_FORMAT_VERSION, (unsigned long long)hp);
    return n > 0 && (size_t)n < size ? 0 : -1;
}

swkdd_descriptor *distractor_cache_read(const char *path, const swkdd_params *params, int *level,
                                        int *draw)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char magic[8];
    int k = 0, bins = 0;
    swkdd_mesh_stats st;
    double *v = NULL;
    swkdd_descriptor *d = NULL;
    if (fread(magic, 1, 8, f) == 8 && !memcmp(magic, CACHE_MAGIC, 8) &&
        fread(level, sizeof *level, 1, f) == 1 && *level >= 0 && *level <= MAX_LEVEL &&
        fread(draw, sizeof *draw, 1, f) == 1 && *draw >= 0 && *draw <= DISTRACTOR_DRAWS &&
        fread(&k, sizeof k, 1, f) == 1 && fread(&bins, sizeof bins, 1, f) == 1 &&
        k > 0 && k < 100000 && bins > 0 && bins < 100000 &&
        fread(&st, sizeof st, 1, f) == 1 &&
        (v = malloc((size_t)(k + 4 * bins) * sizeof *v)) &&
        fread(v, sizeof *v, (size_t)(k + 4 * bins), f) == (size_t)(k + 4 * bins)) {
        const double *w = v + k;
        d = swkdd_descriptor_from_parts(params, SWKDD_FORMAT_VERSION, v, k, w, w + bins,
                                        w + 2 * bins, w + 3 * bins, bins, &st, NULL);
    }
    free(v);
    fclose(f);
    return d;
}

int distractor_cache_write(const char *path, const swkdd_descriptor *d, int level, int draw)
{
    char tmp[4200];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp)
        return -1;
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return -1;
    int k = 0, bins = swkdd_descriptor_bins(d);
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    int ok = fwrite(CACHE_MAGIC, 1, 8, f) == 8 && fwrite(&level, sizeof level, 1, f) == 1 &&
             fwrite(&draw, sizeof draw, 1, f) == 1 &&
             fwrite(&k, sizeof k, 1, f) == 1 &&
             fwrite(&bins, sizeof bins, 1, f) == 1 &&
             fwrite(swkdd_descriptor_stats(d), sizeof(swkdd_mesh_stats), 1, f) == 1 &&
             fwrite(ev, sizeof *ev, (size_t)k, f) == (size_t)k;
    for (int v = 0; v < 4 && ok; v++) /* swkdd, wkdd_cdf, wkdd_svd, spectrum */
        ok = fwrite(swkdd_descriptor_vector(d, (swkdd_variant)v), sizeof(double), (size_t)bins,
                    f) == (size_t)bins;
    ok &= fclose(f) == 0;
    if (ok && rename(tmp, path) == 0)
        return 0;
    remove(tmp);
    return -1;
}

/* ---- making the padded gallery ------------------------------------------------------- */

swkdd_mesh *distractor_base(const swkdd_mesh *source)
{
    swkdd_mesh *m = swkdd_mesh_copy(source);
    if (m && swkdd_mesh_vertex_count(m) > DISTRACTOR_MAX_VERTICES &&
        (swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, NULL, NULL) < 0 ||
         swkdd_mesh_simplify_to_vertices(m, DISTRACTOR_MAX_VERTICES, NULL) < 0)) {
        swkdd_mesh_free(m);
        return NULL;
    }
    return m;
}

typedef struct {
    swkdd_mesh **bases;
    swkdd_align_target **targets;
    const swkdd_mesh *const *sources;
    int nsources, n;
    const swkdd_params *params;
    const char *dir;
    distractor *out;
    atomic_int next, failed;
} prepare_job;

uint64_t distractor_draw_seed(uint64_t seed, int draw)
{
    return draw ? seed ^ ((uint64_t)draw * 0x9E3779B97F4A7C15ULL) : seed;
}

/* Whether m, aligned onto its source, is as far from it as two different people are. */
static int far_enough(const swkdd_mesh *m, const swkdd_align_target *t)
{
    swkdd_alignment *al = swkdd_align(m, t, NULL, NULL);
    const swkdd_align_figures *f = al ? swkdd_alignment_figures(al) : NULL;
    int far = !f || (f->median_rel >= BETWEEN_PERSON_MEDIAN_MIN &&
                     f->p90_rel >= BETWEEN_PERSON_P90_MIN);
    swkdd_alignment_free(al);
    return far;
}

/* The distractor of seed: per draw, the first level (each 1.5 times the last) at which it is
 * as far from its source as two different people; a draw that never gets there is refused
 * and the next seed drawn. After DISTRACTOR_DRAWS refusals the last is kept (*draw ==
 * DISTRACTOR_DRAWS: the bench counts it). */
static swkdd_mesh *sized_distractor(const swkdd_mesh *base, const swkdd_align_target *t,
                                    uint64_t seed, int *level, int *draw)
{
    for (*draw = 0;; ++*draw)
        for (*level = 0; *level <= MAX_LEVEL; ++*level) {
            swkdd_mesh *m = distractor_mesh(base, distractor_draw_seed(seed, *draw), *level);
            int last = *draw == DISTRACTOR_DRAWS && *level == MAX_LEVEL;
            if (!m || !t || far_enough(m, t) || last)
                return m;
            swkdd_mesh_free(m);
        }
}

static void prepare_one(prepare_job *job, int j)
{
    distractor *d = &job->out[j];
    char path[4096];
    d->source = j % job->nsources;
    d->seed = (uint64_t)DISTRACTOR_SEED0 + (uint64_t)j;
    int keyed = distractor_cache_path(job->dir, job->sources[d->source], d->seed, job->params,
                                      path, sizeof path) == 0;
    if (keyed && (d->desc = distractor_cache_read(path, job->params, &d->level, &d->draw))) {
        d->mesh = distractor_mesh(job->bases[d->source], distractor_draw_seed(d->seed, d->draw),
                                  d->level);
        d->cached = 1;
        return;
    }
    d->mesh = sized_distractor(job->bases[d->source], job->targets[d->source], d->seed, &d->level,
                               &d->draw);
    swkdd_error err = {0};
    d->desc = d->mesh ? swkdd_describe(d->mesh, job->params, &err) : NULL;
    if (!d->desc) {
        fprintf(stderr, "bench_accuracy: distractor %d: %s\n", j, d->mesh ? err.text : "out of memory");
        atomic_store(&job->failed, 1);
    } else if (!keyed || distractor_cache_write(path, d->desc, d->level, d->draw) < 0)
        fprintf(stderr, "bench_accuracy: %s: cannot write the distractor cache\n", path);
}

static void *prepare_worker(void *arg)
{
    prepare_job *job = arg;
    compute_thread_init();
    for (int j; (j = atomic_fetch_add(&job->next, 1)) < job->n;) {
        prepare_one(job, j);
        if ((j + 1) % 100 == 0)
            fprintf(stderr, "bench_accuracy: distractors %d/%d\n", j + 1, job->n);
    }
    return NULL;
}

int distractors_prepare(const swkdd_mesh *const *sources, int nsources, int n,
                        const swkdd_params *params, const char *cache_dir, int threads,
                        distractor *out)
{
    if (mkdir(cache_dir, 0777) < 0 && errno != EEXIST) {
        fprintf(stderr, "bench_accuracy: %s: cannot make the distractor cache\n", cache_dir);
        return -1;
    }
    swkdd_mesh **bases = calloc((size_t)nsources, sizeof *bases);
    swkdd_align_target **targets = calloc((size_t)nsources, sizeof *targets);
    int ok = bases && targets;
    for (int i = 0; ok && i < nsources; i++)
        ok = (bases[i] = distractor_base(sources[i])) && (targets[i] = swkdd_align_target_new(bases[i], NULL));
    prepare_job job = {bases, targets, sources, nsources, n, params, cache_dir, out, 0, 0};
    memset(out, 0, (size_t)n * sizeof *out);
    if (ok) {
        pthread_t helper;
        int helped = threads > 1 && pthread_create(&helper, NULL, prepare_worker, &job) == 0;
        prepare_worker(&job);
        if (helped)
            pthread_join(helper, NULL);
    }
    for (int i = 0; bases && targets && i < nsources; i++)
        swkdd_mesh_free(bases[i]), swkdd_align_target_free(targets[i]);
    free(bases);
    free(targets);
    return ok && !atomic_load(&job.failed) ? 0 : -1;
}

void distractors_free(distractor *d, int n)
{
    for (int j = 0; d && j < n; j++)
        swkdd_mesh_free(d[j].mesh), swkdd_descriptor_free(d[j].desc);
}
