/*
 * bench_accuracy.c — `make bench-accuracy`: the identification benchmark.
 *
 * The gallery is every mesh file in DATA_DIR, described with the default parameters
 * (or the options below). Which files show the same physical skull comes from
 * bench/identities.tsv (set from geometry by rigid alignment, never from a descriptor);
 * a gallery file it does not list is an error.
 *
 * Queries:
 *  - leave-one-out: each gallery skull against all the others. Only files with a partner
 *    in the gallery (another file of their identity) have a defined nearest neighbour,
 *    tiers and AP; the others still give impostor similarities to the AUC.
 *  - perturbed copies of every gallery skull against the whole gallery: quadric
 *    decimation to 50/25/12.5/6.5 % of the faces, rigid motion with scale, vertex noise
 *    of 0.1, 0.6 and 1.0 mean edge (the last two as heavy as CT or scanner noise, since
 *    format 4), five small holes; damage: cuts of 1, 3 and 10 % of the area around a
 *    random point, a fragment with 25 % of the area missing behind a random plane, a piece
 *    of 12 % of the area at the low end of the first principal axis split off with a gap
 *    (kept as its own component, and absent); resampling of the meshes over 20k vertices
 *    to 20k, 10k, 5k and 2k; a re-triangulation (1->4 subdivision, quadric back to the
 *    vertex count: not an isotropic remesher). The full run adds flat 1->4 subdivision,
 *    anisotropic edge splits, noise of 0.3 mean edge and re-encoding in every format.
 *    Also half a skull (half the area gone behind a random plane, then a random pose;
 *    tests/support/perturb_partial.h) and, with --rescan DIR, the re-scans of
 *    bench/rescan.py (screened Poisson reconstructions; bench/rescan_copies.h).
 *    Random ones use 2 seeds in the full run, 1 with --quick; all are deterministic.
 *    A copy that cannot be described counts as a miss (and is named on stderr).
 *
 * Rankings: every variant the library offers (swkdd_compare for v < SWKDD_VARIANT_COUNT)
 * and one bench-only reference, the z-scored log eigenvalues without the zero mode
 * (ShapeDNA-style). Each mesh is described once; every ranking is read from the same
 * descriptors. Metrics (bench/retrieval_metrics.h, as SHREC reports them): nearest
 * neighbour, first tier, second tier, mAP with the relevant set = the gallery files of the
 * query's identity, and the ROC AUC of genuine against impostor similarities, overall and
 * per perturbation, every ranking side by side; then the named checks on openforge c, d, e.
 *
 * Usage: bench_accuracy DATA_DIR [--identities FILE] [--quick] [--only NAME]
 *        [--perturbation NAME] [--dump FILE] [--dump-vectors FILE] [--threads 1|2]
 *        [--laplacian L] [--cdf-range zero|min] [--max-vertices N] [--samples M] [--k K]
 *        [--holes capped|open] [--fairing implicit|none] [--verify N] [--views] [--verbose]
 * --only and --perturbation keep the queries whose file / perturbation name contains NAME
 * (the gallery stays whole). --dump writes one TSV row per (ranking, query, perturbation,
 * candidate): genuine 0/1, similarity, rank, seed, the query's warnings (bits) — the genuine
 * and impostor distributions.
 * --views adds a bench-only reference ranking for partial queries, "views (ref)": each
 * gallery skull also described as 28 partial views (below, "the views reference").
 * --verify N (1 to 20, default 10): how many candidates the verified ranking aligns, as
 * the daemon's verify=N: the shortlist of store/shortlist.h, the same function, or for a
 * query flagged open_border the wider search of store/screen.h (--no-screen: never).
 * The gallery also holds extents of three skulls cut at start-up (add_extents;
 * --no-extents leaves them out).
 *
 * Open set (bench/open_set/): every query is searched a second time with every gallery
 * file of its identity removed (a non-mated search; its shortlist is the same rule on the
 * reduced gallery, and only candidates new to it are aligned). --distractors N (default
 * 1000, 0 for none) pads the gallery with N synthetic skulls (bench/open_set/distractors.h,
 * descriptors cached under build/distractors), each also searched without itself. Printed:
 * FNIR at FPIR 1 % and 0.1 % (NIST 1:N) of the descriptor and of the verified score, the
 * candidate scores on two folds, per perturbation; the shortlist's recall for whole skulls
 * at the padded size and the CPU per verified search. --det FILE.png draws the DET curve;
 * --open-set FILE writes the calibration the daemon embeds (bench/open_set.tsv).
 */
#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "load.h"
#include "open_set/distractors.h"
#include "open_set/open_set.h"
#include "perturb.h"
#include "perturb_partial.h"
#include "rescan_copies.h"
#include "retrieval_metrics.h"
#include "screen.h"
#include "shortlist.h"
#include "swkdd.h"
#include "threads.h"
#include "verification_score.h"

enum { MAX_SKULLS = 64 + 4096, MAX_IDENTITIES = 64, MAX_DISTRACTORS = 4096, RANKINGS = SWKDD_VARIANT_COUNT + 3,
       REFERENCE = SWKDD_VARIANT_COUNT, VERIFIED = SWKDD_VARIANT_COUNT + 1,
       VIEWS = SWKDD_VARIANT_COUNT + 2, LOO = -1,
       VERIFY_DEFAULT = 10, VERIFY_MOST = 20 /* the daemon's VERIFY_MAX */ };

/* How many candidates the verified ranking aligns (--verify N, default 10), and that
 * ranking's names; set once by parse_options, before any thread starts. */
static int verify_top = VERIFY_DEFAULT;
/* How many rankings the tables show: VIEWS only with --views. */
static int rankings = RANKINGS - 1;
static char verified_name[32] = "verified top 10", verified_id[32] = "verified10";

/* The name in the tables, and in the dump (no spaces). VERIFIED is the daemon's
 * verify=N with rank_by=verified: the shortlist of N (store/shortlist.h) aligned to the query
 * (core/align.c) and reordered by store/verification_score.h's score (p90_rel), the rest as they were. */
static const char *ranking_name(int r)
{
    return r == REFERENCE  ? "logeig_z (ref)"
           : r == VIEWS    ? "views (ref)"
           : r == VERIFIED ? verified_name
                           : swkdd_variant_name((swkdd_variant)r);
}

static const char *ranking_id(int r)
{
    return r == REFERENCE  ? "logeig_z"
           : r == VIEWS    ? "views"
           : r == VERIFIED ? verified_id
                           : swkdd_variant_name((swkdd_variant)r);
}

typedef enum {
    P_DECIMATE, P_RIGID, P_NOISE, P_HOLES, P_CUT, P_FRAGMENT, P_SPLIT_KEPT, P_SPLIT_ABSENT,
    P_RESAMPLE, P_RETRIANGULATE, P_SUBDIVIDE, P_ANISOTROPIC, P_ENCODE, P_DEBRIS, P_HALF, P_RESCAN
} perturbation_kind;

typedef struct {
    const char *name;
    perturbation_kind kind;
    double amount; /* fraction kept / removed, scale, noise, holes or vertex count */
    int seeds;     /* in the full run; --quick uses one */
    int full_only; /* left out by --quick */
    swkdd_format format;
    swkdd_encoding encoding;
} perturbation;

static const perturbation perturbations[] = {
    {"decimate 50%", P_DECIMATE, 0.5, 1, 0, 0, 0},
    {"decimate 25%", P_DECIMATE, 0.25, 1, 0, 0, 0},
    {"decimate 12.5%", P_DECIMATE, 0.125, 1, 0, 0, 0},
    {"decimate 6.5%", P_DECIMATE, 0.065, 1, 0, 0, 0},
    {"rigid+scale", P_RIGID, 1.7, 2, 0, 0, 0},
    {"noise 0.1 edge", P_NOISE, 0.1, 2, 0, 0, 0},
    {"noise 0.6 edge", P_NOISE, 0.6, 2, 0, 0, 0},
    {"noise 1.0 edge", P_NOISE, 1.0, 2, 0, 0, 0},
    {"5 small holes", P_HOLES, 5, 2, 0, 0, 0},
    {"cut 1% area", P_CUT, 0.01, 2, 0, 0, 0},
    {"cut 3% area", P_CUT, 0.03, 2, 0, 0, 0},
    {"cut 10% area", P_CUT, 0.10, 2, 0, 0, 0},
    {"fragment -25% plane", P_FRAGMENT, 0.25, 2, 0, 0, 0},
    {"half -50% plane, posed", P_HALF, 0.5, 2, 0, 0, 0},
    {"split-off 12% kept", P_SPLIT_KEPT, 0.12, 1, 0, 0, 0},
    {"split-off 12% absent", P_SPLIT_ABSENT, 0.12, 1, 0, 0, 0},
    {"debris: 30 chips of 2%", P_DEBRIS, 30, 2, 0, 0, 0},
    {"rescan (screened Poisson)", P_RESCAN, 0, 2, 0, 0, 0},
    {"resample 20k", P_RESAMPLE, 20000, 1, 0, 0, 0},
    {"resample 10k", P_RESAMPLE, 10000, 1, 0, 0, 0},
    {"resample 5k", P_RESAMPLE, 5000, 1, 0, 0, 0},
    {"resample 2k", P_RESAMPLE, 2000, 1, 0, 0, 0},
    {"retriangulate", P_RETRIANGULATE, 0, 1, 0, 0, 0},
    {"subdivide 1->4", P_SUBDIVIDE, 0, 1, 1, 0, 0},
    {"anisotropic split", P_ANISOTROPIC, 2, 1, 1, 0, 0},
    {"noise 0.3 edge", P_NOISE, 0.3, 1, 1, 0, 0},
    {"as obj", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII},
    {"as ply ascii", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_PLY, SWKDD_ENCODING_ASCII},
    {"as ply binary le", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE},
    {"as ply binary be", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_BE},
    {"as stl ascii", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_STL, SWKDD_ENCODING_ASCII},
    {"as stl binary", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_LE},
    {"as off", P_ENCODE, 0, 1, 1, SWKDD_FORMAT_OFF, SWKDD_ENCODING_ASCII},
};
enum { PERTURBATIONS = sizeof perturbations / sizeof perturbations[0],
       RESAMPLE_ABOVE = 20000 /* only meshes over this many vertices are resampled */ };

/* A described mesh: its descriptor and the reference reading's vector. */
typedef struct {
    swkdd_descriptor *desc;
    double *logeig; /* z-scored log eigenvalues without the zero mode */
    int nlog;
} described;

typedef struct {
    char *name;
    swkdd_mesh *mesh;
    described d;
    int identity;
    swkdd_align_target *target; /* for the verified ranking */
    double *views; /* --views: VIEW_COUNT spectrum vectors of partial views, or NULL */
    double axes[3][3]; /* --views: the principal frame the views' planes are set in */
    int derived; /* an extent cut from a data file at start-up (add_extents) */
} skull;

typedef struct {
    int pert; /* index into perturbations, or LOO */
    int seed, source;
    int failed;
    int recall10;   /* the shortlist of verify_top (10) holds the identity's skull */
    unsigned warnings; /* the copy's descriptor's (swkdd_descriptor_warnings) */
    double seconds; /* perturbing and describing */
    int screened;   /* candidates the wider search screened (0: the shortlist alone) */
    double screen_seconds;
    double *sim; /* RANKINGS x gallery similarities (LOO: the source's own entry unused) */
    double area;    /* the query's surface area (its descriptor's stats) */
    double verify_cpu[2]; /* CPU seconds of the mated and of the non-mated verification */
    open_set_search open[2]; /* the mated search (mated = -1: no mate) and the non-mated */
} query;

typedef struct {
    const char *data_dir, *identities, *only, *only_perturbation, *dump, *dump_vectors;
    swkdd_params params;
    int quick, verbose, threads, views;
    int seed_base; /* --seeds-from: the random copies' seeds start this many sets later */
    int distractors; /* --distractors N: the padded gallery's synthetic skulls */
    const char *open_set_tsv, *det_png; /* --open-set FILE, --det FILE */
} options;

typedef struct {
    skull g[MAX_SKULLS];
    int n, real; /* gallery entries; the real skulls are the first `real`, then distractors */
    distractor *dist;
    query *dq; /* every distractor searched without itself (non-mated searches) */
    int ndq;
    pthread_mutex_t target_lock; /* distractors' alignment targets are built when needed */
    char *identity_names[MAX_IDENTITIES];
    int identities;
    query *q;
    int nq;
    const options *opt;
} bench;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ---- describing, and the reference reading ---------------------------------------- */

static int described_reading(described *out);

static int describe(const swkdd_mesh *m, const swkdd_params *p, described *out,
                    swkdd_error *err)
{
    *out = (described){0};
    out->desc = m ? swkdd_describe(m, p, err) : NULL;
    return out->desc ? described_reading(out) : -1;
}

/* The reference reading of out->desc. */
static int described_reading(described *out)
{
    int k = 0;
    const double *ev = swkdd_descriptor_eigenvalues(out->desc, &k);
    out->nlog = k - 1; /* eigenvalue 0 is the zero mode */
    out->logeig = malloc((size_t)(out->nlog > 0 ? out->nlog : 1) * sizeof(double));
    if (!out->logeig || out->nlog < 2)
        return -1;
    for (int i = 0; i < out->nlog; i++)
        out->logeig[i] = log(ev[i + 1] > 1e-12 ? ev[i + 1] : 1e-12);
    swkdd_zscore(out->logeig, out->nlog);
    return 0;
}

static void described_free(described *d)
{
    swkdd_descriptor_free(d->desc);
    free(d->logeig);
    *d = (described){0};
}

/* Similarity of a and b under ranking r: exp(-distance), as swkdd_compare gives it. */
static double similarity(const described *a, const described *b, int r)
{
    double s = NAN;
    if (r == REFERENCE)
        return a->nlog == b->nlog ? exp(-swkdd_vector_distance(a->logeig, b->logeig, a->nlog))
                                  : NAN;
    if (swkdd_compare(a->desc, b->desc, (swkdd_variant)r, NULL, &s, NULL) < 0)
        return NAN;
    return s;
}

/* ---- the perturbed copies ----------------------------------------------------------- */

/* --rescan DIR: bench/rescan.py's output; without it the rescan perturbation is left out. */
static const char *rescan_dir;

static int applies(const perturbation *pt, const skull *s)
{
    if (s->derived) /* the extents are gallery files and leave-one-out queries only */
        return 0;
    if (pt->kind == P_RESCAN)
        return rescan_dir != NULL;
    return pt->kind != P_RESAMPLE || swkdd_mesh_vertex_count(s->mesh) > RESAMPLE_ABOVE;
}

static swkdd_mesh *decimated(const swkdd_mesh *src, double kept)
{
    swkdd_mesh *m = swkdd_mesh_copy(src);
    swkdd_mesh_stats st;
    if (!m || swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &st, NULL) < 0 ||
        swkdd_mesh_simplify(m, (size_t)(kept * swkdd_mesh_face_count(m)), NULL) < 0) {
        swkdd_mesh_free(m);
        return NULL;
    }
    return m;
}

static swkdd_mesh *reencoded(const swkdd_mesh *src, const perturbation *pt)
{
    char *buf = NULL;
    size_t size = 0;
    swkdd_mesh *m = NULL;
    if (swkdd_mesh_write(src, pt->format, pt->encoding, &buf, &size, NULL) == 0)
        m = swkdd_mesh_read(buf, size, SWKDD_FORMAT_UNKNOWN, NULL, NULL);
    free(buf);
    return m;
}

static swkdd_mesh *make_perturbed(const swkdd_mesh *src, const perturbation *pt, uint64_t seed)
{
    swkdd_mesh *m;
    int per_hole;
    switch (pt->kind) {
    case P_DECIMATE:
        return decimated(src, pt->amount);
    case P_RIGID:
        if ((m = swkdd_mesh_copy(src)))
            perturb_rigid(m, pt->amount, seed);
        return m;
    case P_NOISE:
        return perturb_noise(src, pt->amount, seed);
    case P_HOLES:
        per_hole = (int)(swkdd_mesh_face_count(src) / 1000);
        return perturb_holes(src, (int)pt->amount, per_hole < 10 ? 10 : per_hole, seed);
    case P_CUT:
        return perturb_crop(src, pt->amount, seed);
    case P_FRAGMENT:
        return perturb_plane_cut(src, pt->amount, seed);
    case P_SPLIT_KEPT:
    case P_SPLIT_ABSENT: /* a gap of 1 % of the extent along the axis */
        return perturb_split_off(src, pt->amount, 0.01, pt->kind == P_SPLIT_KEPT);
    case P_RESAMPLE:
        return perturb_resample(src, (size_t)pt->amount);
    case P_RETRIANGULATE:
        return perturb_retriangulate(src);
    case P_SUBDIVIDE:
        return perturb_subdivide(src);
    case P_ANISOTROPIC:
        return perturb_anisotropic(src, (int)pt->amount, seed);
    case P_ENCODE:
        return reencoded(src, pt);
    case P_DEBRIS: /* tetrahedra of 2 % of the bounding box's diagonal */
        return perturb_debris(src, (int)pt->amount, 0.02, seed);
    case P_HALF:
        return perturb_half_fragment(src, seed);
    case P_RESCAN: /* read from bench/rescan.py's files (run_query) */
        return NULL;
    }
    return NULL;
}

/* ---- running jobs on at most two threads -------------------------------------------- */

typedef struct {
    atomic_int next, done;
    int count;
    void (*fn)(bench *b, int i);
    bench *b;
    const char *what;
} pool;

static void *pool_worker(void *arg)
{
    pool *p = arg;
    compute_thread_init();
    for (int i; (i = atomic_fetch_add(&p->next, 1)) < p->count;) {
        p->fn(p->b, i);
        int done = atomic_fetch_add(&p->done, 1) + 1;
        if (done % 25 == 0 || done == p->count)
            fprintf(stderr, "bench_accuracy: %s %d/%d\n", p->what, done, p->count);
    }
    return NULL;
}

static void run_parallel(bench *b, int count, void (*fn)(bench *, int), const char *what)
{
    pool p = {0, 0, count, fn, b, what};
    pthread_t helper;
    int helped = b->opt->threads > 1 && pthread_create(&helper, NULL, pool_worker, &p) == 0;
    pool_worker(&p);
    if (helped)
        pthread_join(helper, NULL);
}

/* The gallery in descending similarity under ranking r (ties by index), without the
 * query itself for a leave-one-out query and without every file of identity `removed`
 * (-1: none; a non-mated search); returns the count. */
static int ranked_by(const bench *b, const query *q, int r, int removed, int *order)
{
    const double *s = q->sim + r * b->n;
    int n = 0;
    for (int c = 0; c < b->n; c++)
        if (!(q->pert == LOO && c == q->source) && b->g[c].identity != removed)
            order[n++] = c;
    for (int a = 1; a < n; a++)
        for (int k = a; k > 0 && s[order[k]] > s[order[k - 1]]; k--) {
            int t = order[k];
            order[k] = order[k - 1];
            order[k - 1] = t;
        }
    return n;
}

/* The wider search (store/screen.h) for a query with an open border, as the daemon's:
 * the pool of screen_pool (the default ranking and its partner in turn, at most
 * SCREEN_MAX; gallery indices) screened by a coarse alignment, the verify_top best as the
 * shortlist; the time goes to the query's screen_seconds. --no-screen: the two rankings'
 * shortlist for every query. */
static int screen_on = 1;

static const swkdd_align_target *target_of(bench *b, int c);

static int screened_shortlist(bench *b, query *q, const swkdd_mesh *m, const int *pool, int n,
                              int record, int *out)
{
    double t0 = now_s(), score[SCREEN_MAX];
    int best[VERIFY_MOST];
    swkdd_mesh *coarse = screen_query(m, NULL);
    for (int k = 0; k < n; k++)
        score[k] = coarse && target_of(b, pool[k])
                       ? screen_score(coarse, target_of(b, pool[k]), b->g[pool[k]].mesh)
                       : -1.0;
    swkdd_mesh_free(coarse);
    int kept = screen_best(score, n, verify_top, best);
    for (int k = 0; k < kept; k++)
        out[k] = pool[best[k]];
    if (record) {
        q->screened = n;
        q->screen_seconds = now_s() - t0;
    }
    return kept;
}

/* The shortlist verify=verify_top aligns (store/shortlist.h, or the wider search for a
 * query with an open border) as gallery indices, over the gallery less identity `removed`
 * (the mated search, removed = -1, records the screen's count and time); *top = the
 * default ranking's first. Returns the count. */
static int shortlist_of(bench *b, query *q, const swkdd_mesh *m, int removed, int *out, int *top)
{
    int *by_def = malloc((size_t)b->n * sizeof(int)), *by_partner = malloc((size_t)b->n * sizeof(int));
    const char **a = malloc((size_t)b->n * sizeof *a), **p = malloc((size_t)b->n * sizeof *p);
    const char *shortlist[SCREEN_MAX];
    int listed = 0, pool[SCREEN_MAX];
    *top = -1;
    if (by_def && by_partner && a && p) {
        int n = ranked_by(b, q, SWKDD_VARIANT_DEFAULT, removed, by_def);
        ranked_by(b, q, SHORTLIST_PARTNER, removed, by_partner);
        for (int k = 0; k < n; k++)
            a[k] = b->g[by_def[k]].name, p[k] = b->g[by_partner[k]].name;
        *top = n ? by_def[0] : -1;
        int wide = screen_on && screen_wanted(q->warnings);
        listed = wide ? screen_pool(a, n, p, n, shortlist)
                      : shortlist_interleave(a, n, p, n, verify_top, shortlist);
        int *at = wide ? pool : out;
        for (int k = 0; k < listed; k++) /* the list points at the gallery's names */
            for (int c = 0; c < b->n; c++)
                if (b->g[c].name == shortlist[k])
                    at[k] = c;
        if (wide)
            listed = screened_shortlist(b, q, m, pool, listed, removed < 0, out);
    }
    free(by_def), free(by_partner), free(a), free(p);
    return listed;
}

/* Gallery entry c's alignment target; a distractor's is built at its first use. */
static const swkdd_align_target *target_of(bench *b, int c)
{
    if (c < b->real)
        return b->g[c].target;
    pthread_mutex_lock(&b->target_lock);
    if (!b->g[c].target)
        b->g[c].target = swkdd_align_target_new(b->g[c].mesh, NULL);
    pthread_mutex_unlock(&b->target_lock);
    return b->g[c].target;
}

/* One (query, candidate) alignment, kept so that the non-mated search aligns only the
 * candidates new to its shortlist. */
typedef struct {
    int c;
    open_set_pair pair;
} aligned;

static const open_set_pair *align_cached(bench *b, const query *q, const swkdd_mesh *m, int c,
                                         aligned *cache, int *ncache)
{
    for (int i = 0; i < *ncache; i++)
        if (cache[i].c == c)
            return &cache[i].pair;
    swkdd_align_params ap;
    swkdd_align_params_init(&ap);
    ap.partial = screen_on && screen_wanted(q->warnings); /* as the daemon verifies the
                                                            * wider search's shortlist */
    const swkdd_align_target *t = target_of(b, c);
    swkdd_alignment *al = t ? swkdd_align(m, t, &ap, NULL) : NULL;
    aligned *x = &cache[(*ncache)++];
    *x = (aligned){c, {.score = -1.0, .genuine = b->g[c].identity == b->g[q->source].identity,
                       .area = swkdd_descriptor_stats(b->g[c].d.desc)->area,
                       .candidate = b->g[c].name}};
    if (al) {
        x->pair.f = *swkdd_alignment_figures(al);
        x->pair.score = verification_score(al, m, b->g[c].mesh);
        x->pair.valid = 1;
    }
    swkdd_alignment_free(al);
    return &x->pair;
}

static double thread_cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The query mesh's own figures that the candidate scores read, the same for both searches. */
typedef struct {
    double roughness, mean_edge;
} query_figures;

/* Search k (0 mated, 1 non-mated: the query's identity removed) of q: its shortlist
 * aligned (through the cache), its open-set record filled. */
static void verify_search(bench *b, query *q, const swkdd_mesh *m, query_figures fig, int k,
                          aligned *cache, int *ncache)
{
    open_set_search *o = &q->open[k];
    int list[VERIFY_MOST], top;
    double t0 = thread_cpu_s();
    int listed = shortlist_of(b, q, m, k ? b->g[q->source].identity : -1, list, &top);
    o->failed = 0;
    o->top_sim = top >= 0 ? q->sim[SWKDD_VARIANT_DEFAULT * b->n + top] : 0;
    o->top_genuine = top >= 0 && b->g[top].identity == b->g[q->source].identity;
    o->roughness = fig.roughness;
    o->mean_edge = fig.mean_edge;
    o->area = q->area;
    o->npairs = 0;
    for (int i = 0; i < listed; i++) {
        const open_set_pair *p = align_cached(b, q, m, list[i], cache, ncache);
        o->pairs[o->npairs++] = *p;
        if (!k) {
            q->recall10 |= p->genuine;
            if (p->score >= 0)
                q->sim[VERIFIED * b->n + list[i]] = 1.0 + 1.0 / (1.0 + 100.0 * p->score);
        }
    }
    q->verify_cpu[k] = thread_cpu_s() - t0;
}

/* The verified ranking's scores: the shortlist of verify_top that the daemon's verify=N
 * aligns (store/shortlist.h: the default ranking interleaved with its partner) aligned to
 * the query and scored 1 + 1 / (1 + 100 score), in (1, 2], by store/verification_score.h's
 * score (the daemon's), above every unverified candidate, which keeps its similarity in
 * [0, 1]. An alignment that fails counts as unverified. Then the same query's non-mated
 * search (open_set.h): the shortlist the same rule gives without the query's identity. */
static void verify_query(bench *b, query *q, const swkdd_mesh *m)
{
    const double *def = q->sim + SWKDD_VARIANT_DEFAULT * b->n;
    double *ver = q->sim + VERIFIED * b->n;
    for (int c = 0; c < b->n; c++)
        ver[c] = def[c];
    aligned cache[2 * VERIFY_MOST];
    int ncache = 0;
    query_figures fig = {verification_roughness(m), perturb_mean_edge(m)};
    if (q->open[0].mated > 0)
        verify_search(b, q, m, fig, 0, cache, &ncache);
    verify_search(b, q, m, fig, 1, cache, &ncache);
}

/* The open-set records of q before it runs: which searches it makes, their group and fold;
 * failed until verified (a copy that cannot be described misses and passes nothing). */
static void open_set_setup(const bench *b, query *q, int group)
{
    int mates = 0;
    for (int c = 0; c < b->n; c++)
        mates += b->g[c].identity == b->g[q->source].identity && !(q->pert == LOO && c == q->source);
    int fold = (q->source < b->real ? q->source : b->dist[q->source - b->real].source) % 2;
    for (int k = 0; k < 2; k++)
        q->open[k] = (open_set_search){.query = b->g[q->source].name,
                                       .mated = k ? 0 : mates ? 1 : -1, .group = group,
                                       .fold = fold, .failed = 1};
}

/* ---- the views reference (--views) ------------------------------------------------ */

/* A bench-only reading measured for partial queries (docs/benchmarks.md "Partial views"): every
 * gallery skull is also described as VIEW_COUNT partial views, the part in front of a
 * plane removed (15 % and 30 % of the area) for normals along the three principal axes,
 * both ways, and the eight diagonals of the principal frame; a query whose open border is
 * long (length / sqrt(area) >= VIEW_GATE, dimensionless: a fragment, a missing piece,
 * a long cut) takes the nearest of the whole skull and its views by the spectrum; any
 * other query the whole skull alone. */
enum { VIEW_DIRECTIONS = 14, VIEW_COUNT = 2 * VIEW_DIRECTIONS };
static const double view_fractions[2] = {0.15, 0.30};
static const double VIEW_GATE = 0.5;

/* The principal frame of the skull's surface, once per skull; -1 when out of memory. */
static int principal_frame(const swkdd_mesh *m, double axes[3][3])
{
    size_t nf = swkdd_mesh_face_count(m);
    double *area = malloc(nf * sizeof *area), *cent = malloc(3 * nf * sizeof *cent), mean[3];
    if (area && cent)
        perturb_principal_frame(area, cent, nf, perturb_face_geometry(m, area, cent), axes,
                                mean);
    int rc = area && cent ? 0 : -1;
    free(area);
    free(cent);
    return rc;
}

/* The normal of view direction 0..13 in the frame: an axis either way, or a diagonal. */
static void view_normal(const double axes[3][3], int direction, double n[3])
{
    for (int a = 0; a < 3; a++)
        if (direction < 6)
            n[a] = (direction % 2 ? -1 : 1) * axes[direction / 2][a];
        else {
            int c = direction - 6;
            n[a] = ((c & 1) ? 1 : -1) * axes[0][a] + ((c & 2) ? 1 : -1) * axes[1][a] +
                   ((c & 4) ? 1 : -1) * axes[2][a];
        }
}

static void describe_view(bench *b, int job)
{
    skull *g = &b->g[job / VIEW_COUNT];
    int v = job % VIEW_COUNT;
    double n[3];
    view_normal(g->axes, v % VIEW_DIRECTIONS, n);
    swkdd_mesh *cut = perturb_plane_cut_along(g->mesh, n, view_fractions[v / VIEW_DIRECTIONS]);
    swkdd_error err = {0};
    swkdd_descriptor *d = cut ? swkdd_describe(cut, &b->opt->params, &err) : NULL;
    int bins = b->opt->params.bins;
    for (int j = 0; j < bins; j++) /* a view that cannot be described never wins */
        g->views[v * bins + j] = d ? swkdd_descriptor_vector(d, SWKDD_VARIANT_SPECTRUM)[j]
                                   : INFINITY;
    if (!d)
        fprintf(stderr, "bench_accuracy: %s, view %d: %s\n", g->name, v,
                cut ? err.text : "cut failed");
    swkdd_descriptor_free(d);
    swkdd_mesh_free(cut);
}

static int describe_views(bench *b)
{
    for (int i = 0; i < b->n; i++)
        if (!(b->g[i].views = malloc((size_t)VIEW_COUNT * b->opt->params.bins * sizeof(double))) ||
            principal_frame(b->g[i].mesh, b->g[i].axes) < 0)
            return -1;
    run_parallel(b, b->n * VIEW_COUNT, describe_view, "views");
    return 0;
}

static double views_similarity(const described *q, const skull *g)
{
    const swkdd_mesh_stats *st = swkdd_descriptor_stats(q->desc);
    int bins = swkdd_descriptor_bins(q->desc);
    const double *x = swkdd_descriptor_vector(q->desc, SWKDD_VARIANT_SPECTRUM);
    double d = swkdd_vector_distance(x, swkdd_descriptor_vector(g->d.desc, SWKDD_VARIANT_SPECTRUM),
                                     bins);
    if (st->area > 0 && st->boundary_length / sqrt(st->area) >= VIEW_GATE)
        for (int v = 0; v < VIEW_COUNT; v++) {
            double dv = swkdd_vector_distance(x, g->views + (size_t)v * bins, bins);
            d = dv < d ? dv : d;
        }
    return exp(-d);
}

/* --dump-vectors: one TSV row per described mesh and reading: gallery or query, the
 * source file, the perturbation, the seed, the reading (a variant's name, eigenvalues,
 * spectrum_modes: the values the spectrum read, swkdd_descriptor_spectrum_modes, or
 * stats: vertices, faces, boundary loops and length, area, components and kept, warnings)
 * and its values, for studying readings offline. Rows from the query threads, one lock. */
static pthread_mutex_t vectors_lock = PTHREAD_MUTEX_INITIALIZER;
static FILE *vectors_out;

static void dump_vectors(const char *role, const char *source, const char *pert, int seed,
                         const swkdd_descriptor *d)
{
    if (!vectors_out || !d)
        return;
    pthread_mutex_lock(&vectors_lock);
    int bins = swkdd_descriptor_bins(d), k;
    const double *ev = swkdd_descriptor_eigenvalues(d, &k);
    for (int v = 0; v <= SWKDD_VARIANT_COUNT; v++) {
        int n = v < SWKDD_VARIANT_COUNT ? bins : k;
        const double *x = v < SWKDD_VARIANT_COUNT ? swkdd_descriptor_vector(d, (swkdd_variant)v) : ev;
        fprintf(vectors_out, "%s\t%s\t%s\t%d\t%s", role, source, pert, seed,
                v < SWKDD_VARIANT_COUNT ? swkdd_variant_name((swkdd_variant)v) : "eigenvalues");
        for (int j = 0; j < n; j++)
            fprintf(vectors_out, "\t%.9g", x[j]);
        fputc('\n', vectors_out);
    }
    int km = 0;
    const double *modes = swkdd_descriptor_spectrum_modes(d, &km);
    fprintf(vectors_out, "%s\t%s\t%s\t%d\tspectrum_modes", role, source, pert, seed);
    for (int j = 0; j < km; j++)
        fprintf(vectors_out, "\t%.9g", modes[j]);
    fputc('\n', vectors_out);
    const swkdd_mesh_stats *st = swkdd_descriptor_stats(d);
    fprintf(vectors_out, "%s\t%s\t%s\t%d\tstats\t%zu\t%zu\t%zu\t%.9g\t%.9g\t%zu\t%zu\t%u\n",
            role, source, pert, seed, st->vertices, st->faces, st->boundary_loops,
            st->boundary_length, st->area, st->components, st->components_kept,
            swkdd_descriptor_warnings(d));
    pthread_mutex_unlock(&vectors_lock);
}

static void run_query(bench *b, int i)
{
    query *q = &b->q[i];
    const skull *src = &b->g[q->source];
    described d = {0};
    swkdd_error err = {0};
    double t0 = now_s();
    swkdd_mesh *m = NULL;
    open_set_setup(b, q, q->pert + 1);
    if (q->pert == LOO)
        d = src->d;
    else {
        m = perturbations[q->pert].kind == P_RESCAN
                ? rescan_copy(rescan_dir, src->name, 1 + (q->seed / 1000) % RESCAN_SEEDS, &err)
                : make_perturbed(src->mesh, &perturbations[q->pert], (uint64_t)q->seed);
        q->failed = describe(m, &b->opt->params, &d, &err) < 0;
        if (q->failed)
            fprintf(stderr, "bench_accuracy: %s, %s seed %d: %s\n", src->name,
                    perturbations[q->pert].name, q->seed,
                    m || err.text[0] ? err.text : "perturbation failed");
    }
    q->seconds = now_s() - t0;
    if (q->pert != LOO && !q->failed)
        dump_vectors("query", src->name, perturbations[q->pert].name, q->seed, d.desc);
    q->warnings = q->failed ? 0 : swkdd_descriptor_warnings(d.desc);
    q->area = q->failed ? 0 : swkdd_descriptor_stats(d.desc)->area;
    for (int r = 0; r < VERIFIED && !q->failed; r++)
        for (int c = 0; c < b->n; c++) {
            double s = similarity(&d, &b->g[c].d, r);
            q->sim[r * b->n + c] = s;
            q->failed |= isnan(s) && !(q->pert == LOO && c == q->source);
        }
    for (int c = 0; c < b->n && b->opt->views && !q->failed; c++)
        q->sim[VIEWS * b->n + c] = views_similarity(&d, &b->g[c]);
    if (!q->failed)
        verify_query(b, q, q->pert == LOO ? src->mesh : m);
    swkdd_mesh_free(m);
    if (q->pert != LOO)
        described_free(&d);
}

/* Distractor i searched against the padded gallery without itself: a non-mated search
 * (its identity has no other file), group DISTRACTOR_GROUP. */
enum { DISTRACTOR_GROUP = PERTURBATIONS + 1, GROUPS = PERTURBATIONS + 2 };

static void run_distractor_query(bench *b, int i)
{
    query *q = &b->dq[i];
    const skull *src = &b->g[q->source];
    open_set_setup(b, q, DISTRACTOR_GROUP);
    q->area = swkdd_descriptor_stats(src->d.desc)->area;
    for (int r = 0; r < VERIFIED; r++)
        for (int c = 0; c < b->n; c++)
            q->sim[r * b->n + c] = c == q->source ? 0 : similarity(&src->d, &b->g[c].d, r);
    verify_query(b, q, src->mesh);
}

/* The padded gallery: --distractors N synthetic skulls appended to the real ones, each
 * its own identity; descriptors from the cache under build/ when it has them. */
static int add_distractors(bench *b)
{
    int n = b->opt->distractors;
    if (n <= 0)
        return 0;
    /* deformations of the data files only: an extent is a part of one of them */
    const swkdd_mesh *sources[MAX_SKULLS];
    int of[MAX_SKULLS], nsources = 0;
    for (int i = 0; i < b->real; i++)
        if (!b->g[i].derived)
            of[nsources] = i, sources[nsources++] = b->g[i].mesh;
    double t0 = now_s();
    if (!(b->dist = calloc((size_t)n, sizeof *b->dist)) ||
        distractors_prepare(sources, nsources, n, &b->opt->params, "build/distractors",
                            b->opt->threads, b->dist) < 0)
        return -1;
    for (int j = 0; j < n; j++) /* from here on, the source's index in the gallery */
        b->dist[j].source = of[b->dist[j].source];
    int cached = 0, levels[8] = {0}, redrawn = 0, refused = 0, kept_close = 0;
    for (int j = 0; j < n; j++) {
        levels[b->dist[j].level & 7]++;
        redrawn += b->dist[j].draw > 0;
        refused += b->dist[j].draw;
        kept_close += b->dist[j].draw == DISTRACTOR_DRAWS;
        char name[48];
        snprintf(name, sizeof name, "distractor_%04d<%s", j, b->g[b->dist[j].source].name);
        skull *g = &b->g[b->n++];
        *g = (skull){strdup(name), b->dist[j].mesh, {b->dist[j].desc, NULL, 0},
                     b->identities + j, NULL, NULL, {{0}}, 0};
        b->dist[j].mesh = NULL, b->dist[j].desc = NULL; /* the gallery owns them now */
        cached += b->dist[j].cached;
        if (described_reading(&g->d) < 0)
            return -1;
    }
    printf("padded gallery: %d distractors (%d descriptors from the cache build/distractors, "
           "%.1f s); the field enlarged 0/1/2/3/4 times: %d/%d/%d/%d/%d; drawn again, as "
           "close to their source as one person: %d (%d draws refused; %d kept after %d "
           "refusals)\n", n, cached, now_s() - t0, levels[0], levels[1], levels[2], levels[3],
           levels[4], redrawn, refused, kept_close, DISTRACTOR_DRAWS);
    return 0;
}

/* The distractors' size: a few aligned onto the skull they deform (one per source), the
 * median and 90th percentile distances beside the shared skulls' between-person range. */
static void print_distractor_sizes(bench *b)
{
    int shown = b->n - b->real < b->real ? b->n - b->real : b->real;
    if (shown <= 0)
        return;
    printf("distractor sizes, aligned onto their source (between different skulls of "
           "data/skulls: median >= 2.84 %%, p90 >= 7.5 %% of the radius):\n");
    for (int j = 0; j < shown; j++) {
        const skull *d = &b->g[b->real + j], *src = &b->g[b->dist[j].source];
        swkdd_alignment *al = src->target ? swkdd_align(d->mesh, src->target, NULL, NULL) : NULL;
        const swkdd_align_figures *f = al ? swkdd_alignment_figures(al) : NULL;
        if (f)
            printf("  %-40s median %5.2f %%  p90 %5.2f %%  overlap %.2f\n", d->name,
                   100 * f->median_rel, 100 * f->p90_rel, f->overlap);
        swkdd_alignment_free(al);
    }
}

static void make_distractor_queries(bench *b)
{
    b->ndq = b->n - b->real;
    b->dq = calloc((size_t)(b->ndq ? b->ndq : 1), sizeof *b->dq);
    for (int j = 0; j < b->ndq; j++)
        b->dq[j] = (query){.pert = LOO, .source = b->real + j,
                           .sim = calloc((size_t)RANKINGS * b->n, sizeof(double))};
}

/* ---- the gallery and its identities ---------------------------------------------- */

static const char *stem(const char *name, char *buf, size_t size);

static int identity_index(bench *b, const char *name)
{
    for (int i = 0; i < b->identities; i++)
        if (!strcmp(b->identity_names[i], name))
            return i;
    if (b->identities == MAX_IDENTITIES)
        return -1;
    b->identity_names[b->identities] = strdup(name);
    return b->identities++;
}

/* Sets every gallery skull's identity from the file's first two columns; -1 on a file
 * the table does not list (identity is never guessed). */
static int read_identities(bench *b, const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "bench_accuracy: %s: cannot open the identity table\n", path);
        return -1;
    }
    for (int i = 0; i < b->n; i++)
        b->g[i].identity = -1;
    char line[1024];
    while (fgets(line, sizeof line, f)) {
        char *file = strtok(line, "\t\r\n"), *id = strtok(NULL, "\t\r\n");
        if (!file || file[0] == '#' || !id || !strcmp(file, "file"))
            continue;
        for (int i = 0; i < b->n; i++)
            if (!strcmp(b->g[i].name, file))
                b->g[i].identity = identity_index(b, id);
    }
    fclose(f);
    int missing = 0;
    for (int i = 0; i < b->n; i++)
        if (b->g[i].identity < 0) {
            fprintf(stderr, "bench_accuracy: %s: not in %s (add it with its identity)\n",
                    b->g[i].name, path);
            missing++;
        }
    return missing ? -1 : 0;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void describe_gallery_one(bench *b, int i)
{
    swkdd_error err = {0};
    if (describe(b->g[i].mesh, &b->opt->params, &b->g[i].d, &err) < 0)
        fprintf(stderr, "bench_accuracy: %s: %s\n", b->g[i].name, err.text);
    if (!(b->g[i].target = swkdd_align_target_new(b->g[i].mesh, &err)))
        fprintf(stderr, "bench_accuracy: %s: no alignment target: %s\n", b->g[i].name, err.text);
}

/* Reads every mesh file of the directory, sorted by name. */
static int load_gallery(bench *b, const char *dirpath)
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
    for (int i = 0; i < n; i++) {
        char path[4096], *data = NULL;
        size_t size = 0;
        swkdd_error err = {0};
        snprintf(path, sizeof path, "%s/%s", dirpath, names[i]);
        swkdd_mesh *m = NULL;
        if (cli_read_file(path, &data, &size, &err) == 0)
            m = swkdd_mesh_read(data, size, swkdd_format_from_name(names[i]), NULL, &err);
        free(data);
        if (!m) {
            fprintf(stderr, "bench_accuracy: %s: %s\n", names[i], err.text);
            return -1;
        }
        b->g[b->n++] = (skull){names[i], m, {0}, -1, NULL, NULL, {{0}}, 0};
    }
    if (!b->n)
        fprintf(stderr, "bench_accuracy: %s: no mesh files\n", dirpath);
    return b->n ? 0 : -1;
}

/* One skull published at other extents, as one identity with its source (the mAP counts
 * every file of an identity): each of these data files is also cut two ways into gallery
 * files of its own identity, "~end" (EXTENT_END of the area at one end of the long axis
 * removed behind a plane: the face, as a cranium-only file lacks it, or the occiput) and
 * "~outer" (the inner surface removed: perturb_partial.h). --no-extents leaves them out. */
static const char *const extent_sources[] = {"ct_human_skull", "odedstein_skull.",
                                             "openforge_skull_a"};
static const double EXTENT_END = 0.25, EXTENT_DEPTH = 0.10;
static int extents_on = 1;

static int add_extents(bench *b)
{
    int files = b->n;
    for (int i = 0; i < files && extents_on; i++)
        for (size_t s = 0; s < sizeof extent_sources / sizeof *extent_sources; s++)
            for (int k = 0; k < 2 && strstr(b->g[i].name, extent_sources[s]) == b->g[i].name; k++) {
                char name[256], base[200];
                swkdd_mesh *m = k ? perturb_extent_outer(b->g[i].mesh, EXTENT_DEPTH)
                                  : perturb_extent_end(b->g[i].mesh, EXTENT_END);
                snprintf(name, sizeof name, "%s~%s", stem(b->g[i].name, base, sizeof base),
                         k ? "outer" : "end");
                if (!m || b->n == MAX_SKULLS) {
                    swkdd_mesh_free(m);
                    fprintf(stderr, "bench_accuracy: %s: cannot add it\n", name);
                    return -1;
                }
                b->g[b->n++] = (skull){strdup(name), m, {0}, b->g[i].identity, NULL, NULL,
                                       {{0}}, 1};
            }
    return 0;
}

/* Describes the gallery; a skull that cannot be described makes the bench meaningless. */
static int describe_gallery(bench *b)
{
    run_parallel(b, b->n, describe_gallery_one, "gallery");
    for (int i = 0; i < b->n; i++)
        if (!b->g[i].d.desc || !b->g[i].d.logeig)
            return -1;
    return 0;
}

/* ---- the queries ------------------------------------------------------------------ */

static int seeds_of(const perturbation *pt, const options *o)
{
    return o->quick ? 1 : pt->seeds;
}

static int wanted(const perturbation *pt, const options *o)
{
    if (o->quick && pt->full_only)
        return 0;
    return !o->only_perturbation || strstr(pt->name, o->only_perturbation);
}

/* Seed of copy s of skull i: the skull's index + 1 for the first, as the bench always
 * used, then 1000 apart; --seeds-from B starts at set B (fresh random copies of the same
 * kinds, for a check on copies no reading was chosen on). */
static void add_query(bench *b, int pert, int seed, int source)
{
    query *q = &b->q[b->nq++];
    *q = (query){.pert = pert, .seed = seed, .source = source,
                 .sim = calloc((size_t)RANKINGS * b->n, sizeof(double))};
}

static void make_queries(bench *b)
{
    size_t cap = (size_t)b->n * (1 + 2 * PERTURBATIONS); /* b->n is at most MAX_SKULLS */
    b->q = calloc(cap, sizeof *b->q);
    for (int i = 0; i < b->real; i++)
        if (!b->opt->only || strstr(b->g[i].name, b->opt->only))
            add_query(b, LOO, 0, i);
    for (int p = 0; p < PERTURBATIONS; p++) {
        if (!wanted(&perturbations[p], b->opt))
            continue;
        for (int s = 0; s < seeds_of(&perturbations[p], b->opt); s++)
            for (int i = 0; i < b->real; i++)
                if ((!b->opt->only || strstr(b->g[i].name, b->opt->only)) &&
                    applies(&perturbations[p], &b->g[i]))
                    add_query(b, p, i + 1 + 1000 * (s + b->opt->seed_base), i);
    }
}

/* The candidates of a query under ranking r, their genuine flags and gallery indices:
 * the whole gallery, less the query itself when it is a leave-one-out query. */
static size_t candidates(const bench *b, const query *q, int r, double *sim,
                         unsigned char *genuine, int *index)
{
    size_t n = 0;
    for (int c = 0; c < b->n; c++) {
        if (q->pert == LOO && c == q->source)
            continue;
        sim[n] = q->sim[r * b->n + c];
        genuine[n] = b->g[c].identity == b->g[q->source].identity;
        index[n++] = c;
    }
    return n;
}

/* ---- scoring ---------------------------------------------------------------------- */

/* Sums of the per-query scores and the two AUC lists of one (ranking, perturbation). */
typedef struct {
    double nn, ft, st, ap;
    int defined, failed;
    retrieval_list genuine, impostor;
} tally;

static void tally_query(tally *t, const double *sim, const unsigned char *genuine, size_t n,
                        int failed)
{
    retrieval_scores s = {0, 0, 0, 0};
    int relevant = 0;
    for (size_t c = 0; c < n; c++)
        relevant |= genuine[c];
    if (!relevant)
        ; /* no partner: NN, tiers and AP undefined; impostors still count below */
    else if (failed) {
        t->defined++, t->failed++; /* a copy that cannot be described is a miss */
        return;
    } else if (retrieval_score(sim, genuine, n, &s) == 0) {
        t->nn += s.nn, t->ft += s.ft, t->st += s.st, t->ap += s.ap;
        t->defined++;
    }
    for (size_t c = 0; c < n && !failed; c++)
        retrieval_list_add(genuine[c] ? &t->genuine : &t->impostor, sim[c]);
}

static double tally_mean(const tally *t, double sum)
{
    return t->defined ? sum / t->defined : NAN;
}

/* tallies[r][slot]: slot 0 leave-one-out, 1 + p perturbation p, 1 + PERTURBATIONS all
 * perturbed copies together. */
enum { SLOTS = PERTURBATIONS + 2, ALL_PERTURBED = PERTURBATIONS + 1 };

static void score_all(const bench *b, tally t[RANKINGS][SLOTS])
{
    double *sim = malloc((size_t)b->n * sizeof *sim);
    unsigned char *genuine = malloc((size_t)b->n);
    int *index = malloc((size_t)b->n * sizeof *index);
    for (int r = 0; r < rankings; r++)
        for (int i = 0; i < b->nq; i++) {
            const query *q = &b->q[i];
            size_t n = candidates(b, q, r, sim, genuine, index);
            tally_query(&t[r][q->pert + 1], sim, genuine, n, q->failed);
            if (q->pert != LOO)
                tally_query(&t[r][ALL_PERTURBED], sim, genuine, n, q->failed);
        }
    free(sim);
    free(genuine);
    free(index);
}

/* ---- printing ---------------------------------------------------------------------- */

static void print_pct(double x)
{
    if (isnan(x))
        printf(" %7s", "-");
    else
        printf(" %6.1f%%", 100 * x);
}

static void print_num(double x)
{
    if (isnan(x) || x < 0)
        printf(" %7s", "-");
    else
        printf(" %7.3f", x);
}

static void print_summary(tally t[RANKINGS][SLOTS])
{
    printf("\nsummary: perturbed copies against the gallery (all perturbations) | "
           "leave-one-out on the gallery\n");
    printf("%-15s %7s %7s %7s %7s %7s %9s | %7s %7s %7s %5s\n", "ranking", "NN", "FT", "ST",
           "mAP", "AUC", "queries", "NN", "mAP", "AUC", "n");
    for (int r = 0; r < rankings; r++) {
        tally *a = &t[r][ALL_PERTURBED], *l = &t[r][0];
        printf("%-15s", ranking_name(r));
        print_pct(tally_mean(a, a->nn));
        print_pct(tally_mean(a, a->ft));
        print_pct(tally_mean(a, a->st));
        print_num(tally_mean(a, a->ap));
        print_num(retrieval_auc(&a->genuine, &a->impostor));
        printf(" %9d |", a->defined);
        print_pct(tally_mean(l, l->nn));
        print_num(tally_mean(l, l->ap));
        print_num(retrieval_auc(&l->genuine, &l->impostor));
        printf(" %5d\n", l->defined);
    }
}

static const char *slot_name(int slot)
{
    return slot == 0 ? "leave-one-out" : slot == ALL_PERTURBED ? "all perturbed"
                                                                : perturbations[slot - 1].name;
}

/* One line per perturbation that ran; `which` 0: NN and mAP, 1: FT and ST, 2: AUC. */
static void print_per_perturbation(tally t[RANKINGS][SLOTS], int which)
{
    static const char *const titles[] = {"nearest neighbour (top-1) and mAP",
                                         "first tier and second tier", "ROC AUC"};
    printf("\nper perturbation: %s\n%-22s %5s", titles[which], "perturbation", "n");
    for (int r = 0; r < rankings; r++)
        printf(" %15.15s", ranking_name(r));
    printf("\n");
    for (int slot = 0; slot < SLOTS; slot++) {
        if (!t[0][slot].defined && !t[0][slot].impostor.n)
            continue;
        printf("%-22s %5d", slot_name(slot), t[0][slot].defined);
        for (int r = 0; r < rankings; r++) {
            tally *x = &t[r][slot];
            if (which == 2) {
                printf("        ");
                print_num(retrieval_auc(&x->genuine, &x->impostor));
                continue;
            }
            print_pct(tally_mean(x, which ? x->ft : x->nn));
            print_num(tally_mean(x, which ? x->st : x->ap));
        }
        printf("\n");
    }
}

static int gallery_index(const bench *b, const char *name)
{
    for (int i = 0; i < b->n; i++)
        if (strstr(b->g[i].name, name) == b->g[i].name)
            return i;
    return -1;
}

static const query *loo_query(const bench *b, int source)
{
    for (int i = 0; i < b->nq; i++)
        if (b->q[i].pert == LOO && b->q[i].source == source)
            return &b->q[i];
    return NULL;
}

/* 1-based rank of gallery skull c in query q's ranking r (ties against the query). */
static size_t rank_of(const bench *b, const query *q, int r, int c)
{
    double sim[MAX_SKULLS];
    unsigned char genuine[MAX_SKULLS];
    int index[MAX_SKULLS];
    size_t order[MAX_SKULLS], rank[MAX_SKULLS];
    size_t n = candidates(b, q, r, sim, genuine, index);
    retrieval_rank(sim, genuine, n, order, rank);
    for (size_t k = 0; k < n; k++)
        if (index[k] == c)
            return rank[k] + 1;
    return 0;
}

static int nearest(const bench *b, const query *q, int r)
{
    for (int c = 0; c < b->n; c++)
        if (!(q->pert == LOO && c == q->source) && rank_of(b, q, r, c) == 1)
            return c;
    return -1;
}

/* A file name without its extension, for the narrow table cells. */
static const char *stem(const char *name, char *buf, size_t size)
{
    snprintf(buf, size, "%s", name);
    char *dot = strrchr(buf, '.');
    if (dot)
        *dot = 0;
    return buf;
}

/* Every gallery file with a partner: its nearest neighbour under each ranking. */
static void print_partner_table(const bench *b)
{
    printf("\nleave-one-out, the files with a partner: nearest neighbour (* = right)\n%-24s",
           "query");
    for (int r = 0; r < rankings; r++)
        printf(" %-27.27s", ranking_name(r));
    printf("\n");
    for (int i = 0; i < b->nq; i++) {
        const query *q = &b->q[i];
        int partner = 0;
        for (int c = 0; c < b->n; c++)
            partner |= c != q->source && b->g[c].identity == b->g[q->source].identity;
        if (q->pert != LOO || !partner)
            continue;
        char name[64];
        printf("%-24.24s", stem(b->g[q->source].name, name, sizeof name));
        for (int r = 0; r < rankings; r++) {
            int c = nearest(b, q, r);
            char cell[96], name[64];
            snprintf(cell, sizeof cell, "%s%s %.3f",
                     c < 0 ? "-" : stem(b->g[c].name, name, sizeof name),
                     c >= 0 && b->g[c].identity == b->g[q->source].identity ? "*" : "",
                     c < 0 ? 0 : q->sim[r * b->n + c]);
            printf(" %-27.27s", cell);
        }
        printf("\n");
    }
}

/* The named checks: c and e one skull (each the other's nearest), d never above e. */
static void print_named_checks(const bench *b)
{
    int c = gallery_index(b, "openforge_skull_c"), d = gallery_index(b, "openforge_skull_d"),
        e = gallery_index(b, "openforge_skull_e");
    const query *qc = c >= 0 ? loo_query(b, c) : NULL, *qe = e >= 0 ? loo_query(b, e) : NULL;
    if (!qc || !qe || d < 0) {
        printf("\nnamed checks: skipped (openforge_skull_c, _d, _e not all queried)\n");
        return;
    }
    printf("\nnamed checks (leave-one-out)\n%-24s", "check");
    for (int r = 0; r < rankings; r++)
        printf(" %15.15s", ranking_name(r));
    printf("\n%-24s", "c's nearest is e");
    for (int r = 0; r < rankings; r++)
        printf(" %15s", nearest(b, qc, r) == e ? "yes" : "NO");
    printf("\n%-24s", "e's nearest is c");
    for (int r = 0; r < rankings; r++)
        printf(" %15s", nearest(b, qe, r) == c ? "yes" : "NO");
    printf("\n%-24s", "for c, d above e");
    for (int r = 0; r < rankings; r++)
        printf(" %15s", rank_of(b, qc, r, d) < rank_of(b, qc, r, e) ? "YES (wrong)" : "no");
    printf("\n%-24s", "for c, rank of e / d");
    for (int r = 0; r < rankings; r++) {
        char cell[32];
        snprintf(cell, sizeof cell, "%zu / %zu", rank_of(b, qc, r, e), rank_of(b, qc, r, d));
        printf(" %15s", cell);
    }
    printf("\n");
}

static const char *query_pert_name(const query *q)
{
    return q->pert == LOO ? "leave-one-out" : perturbations[q->pert].name;
}

/* --verbose: every perturbed copy whose nearest neighbour is wrong, per ranking. */
static void print_misses(const bench *b)
{
    printf("\nmisses (nearest neighbour of another identity)\n");
    for (int r = 0; r < rankings; r++)
        for (int i = 0; i < b->nq; i++) {
            const query *q = &b->q[i];
            int c = q->failed ? -1 : nearest(b, q, r);
            if (q->pert == LOO || (c >= 0 && b->g[c].identity == b->g[q->source].identity))
                continue;
            printf("  %-15s %-24s %-21s seed %-5d -> ", ranking_name(r), b->g[q->source].name,
                   query_pert_name(q), q->seed);
            if (c < 0)
                printf("(the copy could not be described)\n");
            else
                printf("%s %.4f (source %.4f, rank %zu)\n", b->g[c].name, q->sim[r * b->n + c],
                       q->sim[r * b->n + q->source], rank_of(b, q, r, q->source));
        }
}

/* How often the shortlist of 10 that verify=10 aligns (store/shortlist.h) holds the right
 * skull: the verified ranking can find no more than this. Queries with a partner only. */
static void print_recall(const bench *b)
{
    printf("\nrecall@%d of the verification shortlist (%s interleaved with %s): the right "
           "skull among the %d that verify=%d aligns\n", verify_top,
           swkdd_variant_name(SWKDD_VARIANT_DEFAULT), swkdd_variant_name(SHORTLIST_PARTNER),
           verify_top, verify_top);
    int all = 0, all_hit = 0;
    for (int p = -1; p < PERTURBATIONS; p++) {
        int n = 0, hit = 0;
        for (int i = 0; i < b->nq; i++) {
            const query *q = &b->q[i];
            int partner = 0;
            for (int c = 0; c < b->n; c++)
                partner |= b->g[c].identity == b->g[q->source].identity &&
                           !(q->pert == LOO && c == q->source);
            if (q->pert != p || !partner)
                continue;
            n++;
            hit += !q->failed && q->recall10;
        }
        if (n)
            printf("  %-24s %4d / %-4d %6.1f%%\n", p == LOO ? "leave-one-out" : perturbations[p].name,
                   hit, n, 100.0 * hit / n);
        if (p != LOO)
            all += n, all_hit += hit;
    }
    if (all)
        printf("  %-24s %4d / %-4d %6.1f%%\n", "all perturbed", all_hit, all, 100.0 * all_hit / all);
}

/* The wider search's cost: how many queries it took, the candidates screened, and the
 * time per candidate (one thread's, the gallery's targets made beforehand). */
static void print_screen_cost(const bench *b)
{
    int queries = 0;
    long screened = 0;
    double seconds = 0;
    for (int i = 0; i < b->nq; i++)
        if (b->q[i].screened)
            queries++, screened += b->q[i].screened, seconds += b->q[i].screen_seconds;
    printf("\nwider search (open_border queries, store/screen.h): %d queries, %ld candidates "
           "screened, %.1f ms per candidate, %.0f ms per query%s\n", queries, screened,
           screened ? 1000 * seconds / screened : 0.0, queries ? 1000 * seconds / queries : 0.0,
           screen_on ? "" : " (--no-screen)");
}

/* How often each warning is raised on the copies of each perturbation: open_border should
 * mark the fragments and spare the whole skulls (core/warnings.c). */
static void print_warnings(const bench *b)
{
    printf("\nwarnings raised on the perturbed copies (of those described)\n");
    printf("  %-24s %12s %12s\n", "perturbation", "coarse_mesh", "open_border");
    for (int p = LOO; p < PERTURBATIONS; p++) {
        int n = 0, coarse = 0, open = 0;
        for (int i = 0; i < b->nq; i++) {
            const query *q = &b->q[i];
            if (q->pert != p || q->failed)
                continue;
            n++;
            coarse += !!(q->warnings & SWKDD_WARNING_COARSE_MESH);
            open += !!(q->warnings & SWKDD_WARNING_OPEN_BORDER);
        }
        if (n)
            printf("  %-24s %5d / %-4d %5d / %-4d\n",
                   p == LOO ? "gallery (leave-one-out)" : perturbations[p].name, coarse, n,
                   open, n);
    }
}

/* --verbose: where the time goes, per perturbation, and the slowest copy of each. */
static void print_times(const bench *b)
{
    printf("\ntime per perturbation (perturbing + describing, seconds of one thread)\n");
    for (int p = 0; p < PERTURBATIONS; p++) {
        double sum = 0;
        const query *slow = NULL;
        for (int i = 0; i < b->nq; i++)
            if (b->q[i].pert == p) {
                sum += b->q[i].seconds;
                slow = !slow || b->q[i].seconds > slow->seconds ? &b->q[i] : slow;
            }
        if (slow)
            printf("  %-22s %7.1f s, slowest %s %.1f s\n", perturbations[p].name, sum,
                   b->g[slow->source].name, slow->seconds);
    }
}

/* --dump: ranking, query, perturbation, candidate, genuine, similarity, rank, seed, and
 * the query's warnings (swkdd_warnings bits: which copies a warning-gated rule would
 * treat apart can be read off the dump). */
static int write_dump(const bench *b, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "bench_accuracy: %s: cannot write the dump\n", path);
        return -1;
    }
    fprintf(f, "ranking\tquery\tperturbation\tcandidate\tgenuine\tsimilarity\trank\tseed\t"
               "warnings\n");
    double sim[MAX_SKULLS];
    unsigned char genuine[MAX_SKULLS];
    int index[MAX_SKULLS];
    size_t order[MAX_SKULLS], rank[MAX_SKULLS];
    for (int r = 0; r < rankings; r++)
        for (int i = 0; i < b->nq; i++) {
            const query *q = &b->q[i];
            if (q->failed)
                continue;
            size_t n = candidates(b, q, r, sim, genuine, index);
            retrieval_rank(sim, genuine, n, order, rank);
            for (size_t k = 0; k < n; k++)
                fprintf(f, "%s\t%s\t%s\t%s\t%d\t%.8f\t%zu\t%d\t%u\n", ranking_id(r),
                        b->g[q->source].name, query_pert_name(q), b->g[index[k]].name,
                        genuine[k], sim[k], rank[k] + 1, q->seed, q->warnings);
        }
    return fclose(f) == 0 ? 0 : -1;
}

/* The shortlist's recall for whole-skull copies (every perturbation but cuts, fragments,
 * half skulls and absent pieces, and the leave-one-out queries with a partner) at this
 * gallery's size, and the CPU time per verified search. */
static void print_padded_recall(const bench *b)
{
    int n = 0, hit = 0, searches[2] = {0, 0};
    double cpu[2] = {0, 0};
    for (int i = 0; i < b->nq; i++) {
        const query *q = &b->q[i];
        perturbation_kind k = q->pert == LOO ? P_DECIMATE : perturbations[q->pert].kind;
        for (int s = 0; s < 2; s++)
            if (!q->open[s].failed && q->open[s].mated >= 0)
                searches[s]++, cpu[s] += q->verify_cpu[s];
        if (q->open[0].mated <= 0 || k == P_CUT || k == P_FRAGMENT || k == P_HALF ||
            k == P_SPLIT_ABSENT)
            continue;
        n++;
        hit += !q->failed && q->recall10;
    }
    double lo = 0, hi = 1;
    if (n) {
        double z = 1.959964, p = (double)hit / n, d = 1 + z * z / n;
        double c = (p + z * z / (2.0 * n)) / d, h = z * sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / d;
        lo = fmax(0, c - h), hi = fmin(1, c + h);
    }
    printf("\npadded gallery of %d (%d skulls + %d distractors): recall@%d of the verification "
           "shortlist for whole-skull copies %d / %d = %.1f %% (Wilson 95 %% %.1f-%.1f)\n",
           b->n, b->real, b->n - b->real, verify_top, hit, n, n ? 100.0 * hit / n : 0, 100 * lo,
           100 * hi);
    printf("  CPU per verified search (aligning the shortlist of %d, one thread): %.2f s mated "
           "(%d searches); %.2f s for the non-mated search after it (new candidates only)\n",
           verify_top, searches[0] ? cpu[0] / searches[0] : 0, searches[0],
           searches[1] ? cpu[1] / searches[1] : 0);
}

/* Every search of every query and distractor into one list for open_set.h. */
static int report_open_set(const bench *b)
{
    open_set_search *s = malloc((size_t)(2 * (b->nq + b->ndq) + 1) * sizeof *s);
    const char *names[GROUPS];
    if (!s)
        return -1;
    int n = 0;
    for (int i = 0; i < b->nq + b->ndq; i++) {
        const query *q = i < b->nq ? &b->q[i] : &b->dq[i - b->nq];
        for (int k = 0; k < 2; k++)
            if (q->open[k].mated >= 0)
                s[n++] = q->open[k];
    }
    for (int g = 0; g < GROUPS; g++)
        names[g] = g == 0 ? "leave-one-out" : g == DISTRACTOR_GROUP ? "distractors"
                                                                    : perturbations[g - 1].name;
    open_set_outputs out = {b->opt->open_set_tsv, b->opt->det_png, verify_top};
    int rc = open_set_report(s, n, names, GROUPS, &out);
    free(s);
    return rc;
}

/* ---- main ------------------------------------------------------------------------- */

static int parse_options(int argc, char **argv, options *o)
{
    *o = (options){.identities = "bench/identities.tsv", .threads = 2, .distractors = 1000};
    swkdd_params_init(&o->params);
    if (argc < 2 || argv[1][0] == '-')
        return -1;
    o->data_dir = argv[1];
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int ok = 1; /* 1: the option and its value, 2: a flag alone, 0: not understood */
        if (!strcmp(a, "--quick"))
            o->quick = 1, ok = 2;
        else if (!strcmp(a, "--verbose"))
            o->verbose = 1, ok = 2;
        else if (!strcmp(a, "--no-extents"))
            extents_on = 0, ok = 2;
        else if (!strcmp(a, "--no-screen"))
            screen_on = 0, ok = 2;
        else if (!strcmp(a, "--views"))
            o->views = 1, rankings = RANKINGS, ok = 2;
        else if (!v) {
            fprintf(stderr, "bench_accuracy: %s: not understood, or its value is missing\n", a);
            return -1;
        }
        else if (!strcmp(a, "--laplacian"))
            ok = swkdd_laplacian_from_name(v, &o->params.laplacian) == 0;
        else if (!strcmp(a, "--cdf-range"))
            ok = swkdd_cdf_range_from_name(v, &o->params.cdf_range) == 0;
        else if (!strcmp(a, "--max-vertices"))
            o->params.max_vertices = (size_t)atol(v);
        else if (!strcmp(a, "--samples"))
            o->params.samples = atoi(v);
        else if (!strcmp(a, "--k"))
            o->params.k = atoi(v);
        else if (!strcmp(a, "--holes"))
            ok = swkdd_holes_from_name(v, &o->params.holes) == 0;
        else if (!strcmp(a, "--fairing"))
            ok = swkdd_fairing_from_name(v, &o->params.fairing) == 0;
        else if (!strcmp(a, "--verify"))
            ok = (verify_top = atoi(v)) >= 1 && verify_top <= VERIFY_MOST;
        else if (!strcmp(a, "--threads"))
            ok = (o->threads = atoi(v)) == 1 || o->threads == 2;
        else if (!strcmp(a, "--seeds-from"))
            ok = (o->seed_base = atoi(v)) >= 0 && o->seed_base <= 1000;
        else if (!strcmp(a, "--rescan"))
            rescan_dir = v;
        else if (!strcmp(a, "--identities"))
            o->identities = v;
        else if (!strcmp(a, "--only"))
            o->only = v;
        else if (!strcmp(a, "--perturbation"))
            o->only_perturbation = v;
        else if (!strcmp(a, "--dump"))
            o->dump = v;
        else if (!strcmp(a, "--dump-vectors"))
            o->dump_vectors = v;
        else if (!strcmp(a, "--distractors"))
            ok = (o->distractors = atoi(v)) >= 0 && o->distractors <= MAX_DISTRACTORS;
        else if (!strcmp(a, "--open-set"))
            o->open_set_tsv = v;
        else if (!strcmp(a, "--det"))
            o->det_png = v;
        else
            ok = 0;
        if (!ok) {
            fprintf(stderr, "bench_accuracy: %s%s%s: not understood\n", a, v ? " " : "", v ? v : "");
            return -1;
        }
        i += ok == 1;
    }
    if (o->views && o->distractors) {
        fprintf(stderr, "bench_accuracy: --views describes views of real skulls only: "
                        "give --distractors 0 with it\n");
        return -1;
    }
    snprintf(verified_name, sizeof verified_name, "verified top %d", verify_top);
    snprintf(verified_id, sizeof verified_id, "verified%d", verify_top);
    swkdd_error err;
    if (swkdd_params_check(&o->params, &err) < 0) {
        fprintf(stderr, "bench_accuracy: %s\n", err.text);
        return -1;
    }
    return 0;
}

static void print_header(const bench *b, double gallery_s)
{
    const swkdd_params *p = &b->opt->params;
    printf("params: k=%d samples=%d bins=%d laplacian=%s cdf_range=%s max_vertices=%zu "
           "holes=%s fairing=%s\n", p->k, p->samples, p->bins,
           swkdd_laplacian_name(p->laplacian), swkdd_cdf_range_name(p->cdf_range),
           p->max_vertices, swkdd_holes_name(p->holes), swkdd_fairing_name(p->fairing));
    printf("gallery: %d skulls, %d identities (from %s), described in %.1f s\n", b->n,
           b->identities, b->opt->identities, gallery_s);
    for (int id = 0; id < b->identities; id++) {
        int files = 0;
        for (int i = 0; i < b->n; i++)
            files += b->g[i].identity == id;
        for (int i = 0; files > 1 && i < b->n; i++)
            if (b->g[i].identity == id)
                printf("  one skull, %s: %s\n", b->identity_names[id], b->g[i].name);
    }
    int loo = 0;
    for (int i = 0; i < b->nq; i++)
        loo += b->q[i].pert == LOO;
    printf("queries: %d perturbed copies (%s run: %s) and %d leave-one-out; leave-one-out "
           "queries without a partner count only on the AUC's impostor side\n",
           b->nq - loo, b->opt->quick ? "quick" : "full",
           b->opt->quick ? "one seed, no re-encodings" : "2 seeds where random, re-encodings",
           loo);
    if (!rescan_dir)
        printf("re-scans: none (no --rescan DIR; make bench-accuracy makes them)\n");
    if (b->opt->seed_base)
        printf("random copies from seed set %d on (--seeds-from): not the copies the defaults "
               "were chosen on\n", b->opt->seed_base);
}

static const char usage[] =
    "usage: bench_accuracy DATA_DIR [--identities FILE] [--quick] [--only NAME] "
    "[--perturbation NAME] [--dump FILE] [--dump-vectors FILE] [--threads 1|2] "
    "[--seeds-from B] [--laplacian L] [--cdf-range R] "
    "[--max-vertices N] [--samples M] [--k K] [--holes capped|open] "
    "[--fairing implicit|none] [--verify N] [--no-screen] [--no-extents] [--rescan DIR] "
    "[--views] [--verbose] [--distractors N] [--open-set FILE] [--det FILE.png]\n";

int main(int argc, char **argv)
{
    static options opt;
    static bench b;
    static tally t[RANKINGS][SLOTS];
    if (parse_options(argc, argv, &opt) < 0) {
        fputs(usage, stderr);
        return 2;
    }
    compute_threads_exec(0, argv); /* the math libraries single-threaded */
    compute_threads_configure();
    b.opt = &opt;
    double t0 = now_s();
    if (load_gallery(&b, opt.data_dir) < 0 || read_identities(&b, opt.identities) < 0 ||
        add_extents(&b) < 0 || describe_gallery(&b) < 0)
        return 1;
    b.real = b.n;
    pthread_mutex_init(&b.target_lock, NULL);
    if (add_distractors(&b) < 0)
        return 1;
    double t1 = now_s();
    if (opt.dump_vectors) {
        if (!(vectors_out = fopen(opt.dump_vectors, "w"))) {
            fprintf(stderr, "bench_accuracy: %s: cannot write\n", opt.dump_vectors);
            return 1;
        }
        for (int i = 0; i < b.n; i++)
            dump_vectors("gallery", b.g[i].name, "-", 0, b.g[i].d.desc);
    }
    if (opt.views && describe_views(&b) < 0)
        return 1;
    make_queries(&b);
    make_distractor_queries(&b);
    print_header(&b, t1 - t0);
    print_distractor_sizes(&b);
    fflush(stdout);
    run_parallel(&b, b.nq, run_query, "queries");
    run_parallel(&b, b.ndq, run_distractor_query, "distractor searches");
    score_all(&b, t);
    print_summary(t);
    for (int which = 0; which < 3; which++)
        if (which != 1 || opt.verbose)
            print_per_perturbation(t, which);
    print_recall(&b);
    print_screen_cost(&b);
    print_warnings(&b);
    print_partner_table(&b);
    print_named_checks(&b);
    print_padded_recall(&b);
    if (report_open_set(&b) < 0)
        return 1;
    if (opt.verbose)
        print_misses(&b), print_times(&b);
    int rc = opt.dump ? write_dump(&b, opt.dump) : 0;
    if (vectors_out && fclose(vectors_out) != 0)
        rc = -1;
    printf("\ntime: %.1f s (gallery %.1f s, %d queries %.1f s, %d thread%s; %.1f s of CPU)\n",
           now_s() - t0, t1 - t0, b.nq, now_s() - t1, opt.threads, opt.threads > 1 ? "s" : "",
           (double)clock() / CLOCKS_PER_SEC);
    for (int r = 0; r < rankings; r++)
        for (int s = 0; s < SLOTS; s++)
            retrieval_list_free(&t[r][s].genuine), retrieval_list_free(&t[r][s].impostor);
    for (int i = 0; i < b.nq; i++)
        free(b.q[i].sim);
    free(b.q);
    for (int i = 0; i < b.ndq; i++)
        free(b.dq[i].sim);
    free(b.dq);
    distractors_free(b.dist, b.n - b.real);
    free(b.dist);
    for (int i = 0; i < b.n; i++)
        described_free(&b.g[i].d), swkdd_mesh_free(b.g[i].mesh), free(b.g[i].name),
            swkdd_align_target_free(b.g[i].target), free(b.g[i].views);
    for (int i = 0; i < b.identities; i++)
        free(b.identity_names[i]);
    return rc ? 1 : 0;
}
