/*
 * bench_roc.c — the paper's Fig. 10 on public skulls: the sex estimator's nested
 * cross-validated ROC on the synthetic labelled collection (tests/support/
 * labelled_collection.h), at the strong and the weak class difference, one curve per
 * reading.
 *
 *   build/bench/bench_roc DATA_DIR OUTDIR [--per-class N] [--seed S]
 *
 * writes OUTDIR/roc.png (a panel per strength), OUTDIR/roc_points.tsv (strength reading
 * fpr tpr) and OUTDIR/roc_summary.tsv (strength reading auc auc_lo auc_hi n_female n_male
 * chosen_C chosen_gamma; the reading "selected" is the whole procedure that chooses the
 * reading inside each outer fold, the one the final model follows). Each reading's AUC is
 * out-of-fold, with C and gamma chosen inside each training fold; its interval is the
 * stratified bootstrap's 95 %; chosen_C and chosen_gamma are those an inner CV on all the
 * records picks (the final fit's). Deterministic: the same arguments give the same files.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "labelled_dataset.h"
#include "roc_plot.h"

typedef struct {
    const char *name;
    double strength;
    model_training t;
    roc_curve curves[MODEL_READING_COUNT];
    double *fpr[MODEL_READING_COUNT], *tpr[MODEL_READING_COUNT];
} strength_run;

static int run_strength(const lc_base *bases, int nbases, int per_class, uint64_t seed,
                        strength_run *s)
{
    swkdd_params p;
    lc_params(&p);
    lc_collection c;
    if (lc_build(bases, nbases, per_class, s->strength, seed, &p, &c))
        return -1;
    lc_dataset d;
    lc_dataset_make(&c, 0, &d);
    model_options o;
    model_options_init(&o);
    o.seed = seed;
    char err[256] = "";
    int rc = model_train(&d.data, &o, &s->t, err, sizeof err);
    if (rc != MODEL_OK)
        fprintf(stderr, "bench_roc: %s: %s\n", s->name, err);
    lc_dataset_free(&d);
    lc_free(&c);
    return rc == MODEL_OK ? 0 : -1;
}

static void write_rows(FILE *pts, FILE *sum, strength_run *s)
{
    for (int r = 0; r <= MODEL_READING_COUNT; r++) {
        const model_evaluation *e = r < MODEL_READING_COUNT ? &s->t.reading[r] : &s->t.selected;
        const char *name = r < MODEL_READING_COUNT ? model_reading_name((model_reading)r) : "selected";
        fprintf(sum, "%s\t%s\t%.4f\t%.4f\t%.4f\t%d\t%d\t%.6g\t%.6g\n", s->name, name, e->auc,
                e->auc_lo, e->auc_hi, s->t.count[0], s->t.count[1], e->C, e->gamma);
        if (r == MODEL_READING_COUNT)
            break;
        s->fpr[r] = malloc((size_t)e->npoints * sizeof(double));
        s->tpr[r] = malloc((size_t)e->npoints * sizeof(double));
        for (int i = 0; i < e->npoints; i++) {
            fprintf(pts, "%s\t%s\t%.6f\t%.6f\n", s->name, name, e->roc[i].fpr, e->roc[i].tpr);
            s->fpr[r][i] = e->roc[i].fpr;
            s->tpr[r][i] = e->roc[i].tpr;
        }
        s->curves[r] = (roc_curve){name, s->fpr[r], s->tpr[r], e->npoints, e->auc, e->auc_lo, e->auc_hi};
    }
}

static FILE *open_out(const char *dir, const char *name, char *path, size_t size)
{
    snprintf(path, size, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f)
        fprintf(stderr, "bench_roc: cannot write %s: %s\n", path, strerror(errno));
    return f;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: bench_roc DATA_DIR OUTDIR [--per-class N] [--seed S]\n");
        return 2;
    }
    int per_class = 60;
    uint64_t seed = 1;
    for (int i = 3; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--per-class"))
            per_class = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--seed"))
            seed = strtoull(argv[i + 1], NULL, 10);
        else {
            fprintf(stderr, "bench_roc: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    if (mkdir(argv[2], 0777) && errno != EEXIST) {
        fprintf(stderr, "bench_roc: cannot create %s: %s\n", argv[2], strerror(errno));
        return 1;
    }
    lc_base bases[LC_MAX_BASES];
    int nbases = lc_bases_load(argv[1], bases);
    if (!nbases)
        return 1;
    strength_run runs[2] = {{"strong", LC_STRONG, {0}, {{0}}, {0}, {0}},
                            {"weak", LC_WEAK, {0}, {{0}}, {0}, {0}}};
    char path[4096];
    FILE *pts = open_out(argv[2], "roc_points.tsv", path, sizeof path);
    FILE *sum = pts ? open_out(argv[2], "roc_summary.tsv", path, sizeof path) : NULL;
    int rc = pts && sum ? 0 : 1;
    if (!rc) {
        fprintf(pts, "strength\treading\tfpr\ttpr\n");
        fprintf(sum, "strength\treading\tauc\tauc_lo\tauc_hi\tn_female\tn_male\tchosen_C\tchosen_gamma\n");
    }
    for (int k = 0; k < 2 && !rc; k++) {
        rc = run_strength(bases, nbases, per_class, seed, &runs[k]) ? 1 : 0;
        if (!rc)
            write_rows(pts, sum, &runs[k]);
    }
    if (pts && fclose(pts))
        rc = 1;
    if (sum && fclose(sum))
        rc = 1;
    if (!rc) {
        roc_panel panels[2] = {{"STRONG DIFFERENCE", runs[0].curves, MODEL_READING_COUNT},
                               {"WEAK DIFFERENCE", runs[1].curves, MODEL_READING_COUNT}};
        snprintf(path, sizeof path, "%s/roc.png", argv[2]);
        if (roc_plot_png(path, panels, 2)) {
            fprintf(stderr, "bench_roc: cannot write %s\n", path);
            rc = 1;
        }
    }
    for (int k = 0; k < 2; k++) {
        for (int r = 0; r < MODEL_READING_COUNT; r++)
            free(runs[k].fpr[r]), free(runs[k].tpr[r]);
        model_training_free(&runs[k].t);
    }
    lc_bases_free(bases, nbases);
    if (!rc)
        printf("bench_roc: wrote %s/roc.png, roc_points.tsv, roc_summary.tsv\n", argv[2]);
    return rc;
}
