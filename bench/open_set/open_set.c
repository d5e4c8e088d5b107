/*
 * open_set.c — scoring the mated and non-mated searches (see open_set.h): the candidate
 * verification scores, FNIR at a threshold set on the non-mated searches' FPIR, Wilson
 * intervals, the tables, the DET figure and the calibration file.
 *
 * NIST 1:N (FRVT / IREX identification): a mated search is a miss at threshold T unless
 * its mate is the first candidate and scores within T (FNIR, "at rank 1"); a non-mated
 * search is a false positive when its first candidate scores within T (FPIR). Scores here
 * are distance-like (accept s <= T); the descriptor's similarity enters as 1 - similarity.
 */
#include "open_set.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sys/stat.h>

#include "raster.h"
#include "verification_score.h"

/* ---- the scores ---------------------------------------------------------------------- */

/* Score -1 is the descriptor (the default ranking's best similarity); 0 the daemon's
 * verification_score; the others the candidates measured against it. */
enum { DESCRIPTOR = -1, PRODUCTION = 0 };
static const char *const candidate_names[] = {
    "(the daemon's score)", "median_rel", "overlap_gap", "median_per_overlap",
    "median_denoised", "median_denoised_per_overlap", "rms_trimmed_rel", "p90_rel",
    "median_per_extent", "median_denoised_excess"};
/* What each candidate is (docs/method.md "Open-set decisions"): overlap_gap = 1 - overlap;
 * median_denoised = sqrt(max(0, median_rel^2 - r^2)), r the query's roughness
 * (verification_roughness) in the candidate's relative units; *_per_overlap divide by
 * max(overlap, 0.01); median_per_extent divides by the share of the candidate's area the
 * scaled query could cover, clamped to [0.05, 1]; median_denoised_excess takes off only
 * the roughness beyond 0.15 mean edge (a clean but coarse mesh's own curvature), as noise. */
enum { SCORES = sizeof candidate_names / sizeof candidate_names[0] };

/* The query's roughness in the candidate's relative units (the alignment's scale takes it
 * into the candidate's units, its radius makes it relative). */
static double roughness_rel(const open_set_search *s, const open_set_pair *p)
{
    return p->f.fixed_radius > 0 ? s->roughness * p->f.scale / p->f.fixed_radius : 0;
}

static double candidate_score(const open_set_search *s, const open_set_pair *p, int k)
{
    const swkdd_align_figures *f = &p->f;
    double overlap = f->overlap > 0.01 ? f->overlap : 0.01, r = roughness_rel(s, p);
    double less = sqrt(fmax(0, f->median_rel * f->median_rel - r * r));
    double extent = p->area > 0 ? f->scale * f->scale * s->area / p->area : 1;
    double edge = p->f.fixed_radius > 0 ? s->mean_edge * f->scale / f->fixed_radius : 0;
    double excess = fmax(0, r - 0.15 * edge);
    switch (k) {
    case 0: return p->score >= 0 ? p->score : NAN;
    case 1: return f->median_rel;
    case 2: return 1 - f->overlap;
    case 3: return f->median_rel / overlap;
    case 4: return less;
    case 5: return less / overlap;
    case 6: return f->rms_trimmed_rel;
    case 7: return f->p90_rel;
    case 8: return f->median_rel / fmin(1, fmax(0.05, extent));
    default: return sqrt(fmax(0, f->median_rel * f->median_rel - excess * excess));
    }
}

/* The pair a search is decided on under verification score k: the best-scoring valid
 * alignment, -1 when there is none. Ties go against the search (an impostor first, as
 * retrieval_metrics.h breaks them). */
static int decisive_pair(const open_set_search *s, int k, double *value)
{
    int at = -1;
    *value = INFINITY;
    for (int i = 0; i < s->npairs; i++) {
        const open_set_pair *p = &s->pairs[i];
        double v = p->valid ? candidate_score(s, p, k) : NAN;
        if (isnan(v) || v > *value || (at >= 0 && v == *value && p->genuine))
            continue;
        *value = v, at = i;
    }
    return at;
}

/* The search's value under score k: non-mated, its best score; mated, the first
 * candidate's score when that is a mate, else +inf (a miss at every threshold). */
static double search_value(const open_set_search *s, int k)
{
    if (s->failed)
        return INFINITY;
    if (k == DESCRIPTOR)
        return s->mated && !s->top_genuine ? INFINITY : 1 - s->top_sim;
    double best;
    int at = decisive_pair(s, k, &best);
    return s->mated && (at < 0 || !s->pairs[at].genuine) ? INFINITY : best;
}

/* ---- rates ------------------------------------------------------------------------- */

typedef struct {
    double *mated, *nonmated; /* values, the non-mated ascending */
    int nm, nn;
} value_sets;

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The values of the searches in `fold` (-1: all) and `group` (-1: all) under score k. */
static int collect(const open_set_search *s, int n, int k, int fold, int group, value_sets *v)
{
    v->mated = malloc((size_t)(n ? n : 1) * sizeof(double));
    v->nonmated = malloc((size_t)(n ? n : 1) * sizeof(double));
    v->nm = v->nn = 0;
    if (!v->mated || !v->nonmated)
        return -1;
    for (int i = 0; i < n; i++) {
        if ((fold >= 0 && s[i].fold != fold) || (group >= 0 && s[i].group != group))
            continue;
        double x = search_value(&s[i], k);
        if (s[i].mated)
            v->mated[v->nm++] = x;
        else
            v->nonmated[v->nn++] = x;
    }
    qsort(v->nonmated, (size_t)v->nn, sizeof(double), compare_doubles);
    return 0;
}

static void value_sets_free(value_sets *v)
{
    free(v->mated);
    free(v->nonmated);
}

static int count_within(const double *x, int n, double t)
{
    int c = 0;
    for (int i = 0; i < n; i++)
        c += x[i] <= t;
    return c;
}

/* The largest threshold at which at most floor(fpir * M) non-mated searches pass: just
 * below the next non-mated value. */
static double threshold_for(const value_sets *v, double fpir)
{
    int allowed = (int)floor(fpir * v->nn + 1e-9);
    if (allowed >= v->nn)
        return DBL_MAX;
    return nextafter(v->nonmated[allowed], -INFINITY);
}

typedef struct {
    int misses, mated, passes, nonmated;
} rates;

static rates rates_at(const value_sets *v, double t)
{
    return (rates){v->nm - count_within(v->mated, v->nm, t), v->nm,
                   count_within(v->nonmated, v->nn, t), v->nn};
}

/* The Wilson score interval (95 %) of k successes in n. */
static void wilson(int k, int n, double *lo, double *hi)
{
    const double z = 1.959964;
    if (n <= 0) {
        *lo = 0, *hi = 1;
        return;
    }
    double p = (double)k / n, d = 1 + z * z / n, c = (p + z * z / (2.0 * n)) / d;
    double h = z * sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / d;
    *lo = fmax(0, c - h), *hi = fmin(1, c + h);
}

static void print_rate(int k, int n)
{
    double lo, hi;
    wilson(k, n, &lo, &hi);
    char cell[64];
    snprintf(cell, sizeof cell, "%5.1f%% (%.1f-%.1f) %d/%d", n ? 100.0 * k / n : 0, 100 * lo,
             100 * hi, k, n);
    printf(" %-28s", cell);
}

/* ---- the tables ----------------------------------------------------------------------- */

static const char *score_label(int k)
{
    return k == DESCRIPTOR ? "descriptor (1 - similarity)" : candidate_names[k];
}

/* FNIR at FPIR 1 % and 0.1 % of score k over fold/group, thresholds from the same set. */
static void print_operating_points(const open_set_search *s, int n, int k, int fold)
{
    value_sets v;
    if (collect(s, n, k, fold, -1, &v) < 0)
        return;
    printf("  %-34.34s", score_label(k));
    for (int p = 0; p < 2; p++) {
        double t = threshold_for(&v, p ? 0.001 : 0.01);
        rates r = rates_at(&v, t);
        print_rate(r.misses, r.mated);
        printf(" %4d/%-5d", r.passes, r.nonmated);
    }
    printf("\n");
    value_sets_free(&v);
}

/* The candidates on fold 0 (where one is chosen: the lowest FNIR at 0.1 %, then at 1 %)
 * and fold 1 (where it is reported); returns the one chosen. */
static int compare_candidates(const open_set_search *s, int n)
{
    int chosen = 1;
    double best = INFINITY;
    for (int fold = 0; fold < 2; fold++) {
        printf("\nopen set, candidate verification scores, fold %d (%s): FNIR at FPIR 1 %% "
               "(Wilson 95 %%, misses/mated) and the non-mated passing, then at 0.1 %%\n",
               fold, fold ? "reported on" : "chosen on: skulls of even index and their "
               "distractors");
        for (int k = DESCRIPTOR; k < SCORES; k++) {
            print_operating_points(s, n, k, fold);
            if (fold || k < 1)
                continue;
            value_sets v;
            if (collect(s, n, k, 0, -1, &v) < 0)
                continue;
            rates a = rates_at(&v, threshold_for(&v, 0.001)), b = rates_at(&v, threshold_for(&v, 0.01));
            double key = a.misses + 1e-3 * b.misses;
            if (key < best)
                best = key, chosen = k;
            value_sets_free(&v);
        }
    }
    printf("  chosen on fold 0: %s; the daemon's score is %s\n", candidate_names[chosen],
           verification_score_name());
    return chosen;
}

/* Per group, at the thresholds set on all non-mated searches together (as NIST sets one
 * threshold for every population): FNIR of the descriptor and of the daemon's score. */
static void print_groups(const open_set_search *s, int n, const char *const *names, int ngroups)
{
    double t[2][2];
    for (int k = 0; k < 2; k++) {
        value_sets v;
        if (collect(s, n, k ? PRODUCTION : DESCRIPTOR, -1, -1, &v) < 0)
            return;
        t[k][0] = threshold_for(&v, 0.01), t[k][1] = threshold_for(&v, 0.001);
        value_sets_free(&v);
    }
    printf("\nopen set per group, thresholds set on all non-mated searches: FNIR (Wilson 95 %%, "
           "misses/mated) at FPIR 1 %% and 0.1 %%; non-mated passing the verified 1 %% threshold\n");
    printf("  %-24s %-28s %-28s %-28s %-28s %s\n", "group", "descriptor @1%", "descriptor @0.1%",
           "verified @1%", "verified @0.1%", "non-mated passing (verified @1%)");
    for (int g = -1; g < ngroups; g++) {
        value_sets v[2];
        if (collect(s, n, DESCRIPTOR, -1, g, &v[0]) < 0 || collect(s, n, PRODUCTION, -1, g, &v[1]) < 0)
            return;
        if (v[0].nm + v[0].nn) {
            printf("  %-24.24s", g < 0 ? "all" : names[g]);
            for (int k = 0; k < 2; k++)
                for (int p = 0; p < 2; p++) {
                    rates r = rates_at(&v[k], t[k][p]);
                    if (r.mated)
                        print_rate(r.misses, r.mated);
                    else
                        printf(" %-28s", "-");
                }
            rates r = rates_at(&v[1], t[1][0]);
            printf(" %d/%d\n", r.passes, r.nonmated);
        }
        value_sets_free(&v[0]);
        value_sets_free(&v[1]);
    }
}

/* The non-mated searches the daemon's score accepts at FPIR 1 %: which file was taken
 * for whom, and how close they were, so that a false accept can be looked at. */
static void print_false_accepts(const open_set_search *s, int n)
{
    value_sets v;
    if (collect(s, n, PRODUCTION, -1, -1, &v) < 0)
        return;
    double t = threshold_for(&v, 0.01);
    value_sets_free(&v);
    printf("\nnon-mated searches passing the verified 1 %% threshold (%.6g): query -> the "
           "candidate accepted, its score, median and p90 (%% of the radius)\n", t);
    for (int i = 0; i < n; i++) {
        double value;
        int at = s[i].mated || s[i].failed ? -1 : decisive_pair(&s[i], PRODUCTION, &value);
        if (at < 0 || value > t)
            continue;
        const open_set_pair *p = &s[i].pairs[at];
        printf("  %-40s -> %-40s %.5f  median %5.2f %%  p90 %5.2f %%\n", s[i].query,
               p->candidate ? p->candidate : "?", value, 100 * p->f.median_rel, 100 * p->f.p90_rel);
    }
}

/* ---- the DET figure --------------------------------------------------------------------- */

enum { DET_W = 560, DET_H = 440, DET_LEFT = 80, DET_TOP = 50, DET_LEGEND = 90 };
static const double DET_FPIR_MIN = 1e-4, DET_FNIR_MIN = 1e-3;
static const unsigned char det_palette[3][3] = {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}};

static int det_x(double fpir)
{
    double u = (log10(fmax(fpir, DET_FPIR_MIN)) - log10(DET_FPIR_MIN)) / -log10(DET_FPIR_MIN);
    return DET_LEFT + (int)lround(u * DET_W);
}

static int det_y(double fnir)
{
    double u = (log10(fmax(fnir, DET_FNIR_MIN)) - log10(DET_FNIR_MIN)) / -log10(DET_FNIR_MIN);
    return DET_TOP + DET_H - (int)lround(u * DET_H);
}

static void det_axes(raster *c)
{
    const unsigned char black[3] = {0, 0, 0}, faint[3] = {225, 225, 225};
    for (int e = 0; e <= 4; e++) {
        char lab[16];
        int x = det_x(pow(10, -e));
        raster_line(c, x, DET_TOP, x, DET_TOP + DET_H, 1, faint);
        snprintf(lab, sizeof lab, "%g", pow(10, -e));
        raster_text(c, x - 12, DET_TOP + DET_H + 8, lab, 1, 0, black);
    }
    for (int e = 0; e <= 3; e++) {
        char lab[16];
        int y = det_y(pow(10, -e));
        raster_line(c, DET_LEFT, y, DET_LEFT + DET_W, y, 1, faint);
        snprintf(lab, sizeof lab, "%g", pow(10, -e));
        raster_text(c, DET_LEFT - 40, y - 3, lab, 1, 0, black);
    }
    int x1 = det_x(0.01), x01 = det_x(0.001);
    const unsigned char grey[3] = {150, 150, 150};
    raster_line(c, x1, DET_TOP, x1, DET_TOP + DET_H, 1, grey);
    raster_line(c, x01, DET_TOP, x01, DET_TOP + DET_H, 1, grey);
    raster_line(c, DET_LEFT, DET_TOP + DET_H, DET_LEFT + DET_W, DET_TOP + DET_H, 1, black);
    raster_line(c, DET_LEFT, DET_TOP, DET_LEFT, DET_TOP + DET_H, 1, black);
    raster_line(c, DET_LEFT + DET_W, DET_TOP, DET_LEFT + DET_W, DET_TOP + DET_H, 1, black);
    raster_line(c, DET_LEFT, DET_TOP, DET_LEFT + DET_W, DET_TOP, 1, black);
    raster_text(c, DET_LEFT + DET_W / 2 - 170, DET_TOP + DET_H + 24,
                "FPIR (NON-MATED SEARCHES PASSING)", 2, 0, black);
    raster_text(c, DET_LEFT - 60, DET_TOP + DET_H / 2 + 80, "FNIR AT RANK 1", 2, 1, black);
    raster_text(c, DET_LEFT, DET_TOP - 30, "DET: OPEN-SET SEARCH, BENCH_ACCURACY", 2, 0, black);
}

/* One curve: for every threshold at a non-mated value (and beyond the last), FNIR
 * against FPIR, as a staircase. */
static void det_curve(raster *c, const value_sets *v, const unsigned char col[3])
{
    int px = -1, py = -1;
    for (int i = -1; i < v->nn; i++) {
        double t = i < 0 ? nextafter(v->nn ? v->nonmated[0] : 0, -INFINITY) : v->nonmated[i];
        if (i >= 0 && !isfinite(t))
            break;
        rates r = rates_at(v, t);
        int x = det_x(v->nn ? (double)r.passes / v->nn : 0),
            y = det_y(v->nm ? (double)r.misses / v->nm : 0);
        if (px >= 0) {
            raster_line(c, px, py, x, py, 3, col);
            raster_line(c, x, py, x, y, 3, col);
        }
        px = x, py = y;
    }
}

static int write_det(const open_set_search *s, int n, int chosen, const char *path)
{
    raster c;
    if (raster_new(&c, DET_LEFT + DET_W + 40, DET_TOP + DET_H + 50 + DET_LEGEND) < 0)
        return -1;
    det_axes(&c);
    const int ks[3] = {DESCRIPTOR, 1, chosen};
    for (int i = 0; i < 3; i++) {
        value_sets v;
        if (collect(s, n, ks[i], -1, -1, &v) < 0)
            break;
        det_curve(&c, &v, det_palette[i]);
        value_sets_free(&v);
        int ly = DET_TOP + DET_H + 50 + 20 * i;
        const unsigned char black[3] = {0, 0, 0};
        for (int a = 0; a < 4; a++)
            raster_line(&c, DET_LEFT, ly + 3 + a, DET_LEFT + 24, ly + 3 + a, 1, det_palette[i]);
        char lab[96];
        snprintf(lab, sizeof lab, "%s%s", i == 0 ? "DESCRIPTOR: SPECTRUM SIMILARITY"
                                         : i == 1 ? "VERIFIED: MEDIAN_REL (BEFORE)"
                                                  : "VERIFIED: ", i == 2 ? candidate_names[chosen] : "");
        raster_text(&c, DET_LEFT + 32, ly, lab, 2, 0, black);
    }
    int rc = raster_write_png(&c, path);
    raster_free(&c);
    return rc;
}

/* ---- the calibration file --------------------------------------------------------------- */

static double round6(double x)
{
    return round(x * 1e6) / 1e6;
}

/* Thresholds: every non-mated value (each a step of FPIR) and a geometric grid from the
 * smallest finite value to the largest, all rounded to the 6 decimals written, once each. */
static int write_tsv(const open_set_search *s, int n, int k, const char *path, int verify)
{
    value_sets v;
    if (collect(s, n, k, -1, -1, &v) < 0)
        return -1;
    enum { GRID = 400 };
    double *t = malloc((size_t)(v.nn + v.nm + GRID + 2) * sizeof *t), lo = INFINITY, hi = 0;
    int nt = 0;
    for (int i = 0; i < v.nn; i++)
        if (isfinite(v.nonmated[i]))
            t[nt++] = round6(v.nonmated[i]), lo = fmin(lo, v.nonmated[i]), hi = fmax(hi, v.nonmated[i]);
    for (int i = 0; i < v.nm; i++)
        if (isfinite(v.mated[i]))
            lo = fmin(lo, v.mated[i]), hi = fmax(hi, v.mated[i]);
    lo = fmax(lo, 1e-6);
    for (int g = 0; g <= GRID && hi > lo; g++)
        t[nt++] = round6(lo * pow(hi / lo, (double)g / GRID));
    qsort(t, (size_t)nt, sizeof *t, compare_doubles);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "bench_accuracy: %s: cannot write the calibration\n", path);
        free(t), value_sets_free(&v);
        return -1;
    }
    char day[16];
    time_t now = time(NULL);
    strftime(day, sizeof day, "%Y-%m-%d", gmtime(&now));
    fprintf(f, "# bench/open_set.tsv \xe2\x80\x94 written by make calibrate-open-set from make "
               "bench-accuracy's mated and\n# non-mated verified searches (%s); do not edit by "
               "hand.\n", day);
    fprintf(f, "# score\t%s\n# verify\t%d\n# searches\tmated\t%d\tnonmated\t%d\n"
               "# threshold\tfpir\tfnir\n", k ? candidate_names[k] : verification_score_name(), verify,
               v.nm, v.nn);
    double last = -1;
    for (int i = 0; i < nt; i++) {
        if (t[i] <= last || t[i] < 0)
            continue;
        rates r = rates_at(&v, t[i]);
        fprintf(f, "%.6f\t%.6f\t%.6f\n", t[i], v.nn ? (double)r.passes / v.nn : 0,
                v.nm ? (double)r.misses / v.nm : 0);
        last = t[i];
    }
    free(t);
    value_sets_free(&v);
    return fclose(f) == 0 ? 0 : -1;
}

int open_set_report(const open_set_search *s, int n, const char *const *group_names,
                    int ngroups, const open_set_outputs *out)
{
    int mated = 0;
    for (int i = 0; i < n; i++)
        mated += s[i].mated;
    printf("\nopen set: %d mated and %d non-mated searches (every query again with every file "
           "of its identity removed, and every distractor without itself); intervals: Wilson "
           "95 %%, the threshold taken as given\n", mated, n - mated);
    printf("  %-34s %-28s %-10s %-28s %s\n", "score (all searches)", "FNIR @ FPIR 1%",
           "passing", "FNIR @ FPIR 0.1%", "passing");
    print_operating_points(s, n, DESCRIPTOR, -1);
    print_operating_points(s, n, PRODUCTION, -1);
    int chosen = compare_candidates(s, n);
    print_groups(s, n, group_names, ngroups);
    print_false_accepts(s, n);
    int rc = 0;
    if (out->det && write_det(s, n, chosen, out->det) < 0) {
        fprintf(stderr, "bench_accuracy: %s: cannot write the DET figure\n", out->det);
        rc = -1;
    }
    if (out->tsv && write_tsv(s, n, PRODUCTION, out->tsv, out->verify) < 0)
        rc = -1;
    /* The same file for every candidate (build/open_set/NAME.tsv): what make
     * calibrate-open-set writes once that candidate is the daemon's score. */
    for (int k = 1; out->tsv && k < SCORES; k++) {
        char path[256];
        mkdir("build/open_set", 0777);
        snprintf(path, sizeof path, "build/open_set/%s.tsv", candidate_names[k]);
        if (write_tsv(s, n, k, path, out->verify) < 0)
            rc = -1;
    }
    return rc;
}
