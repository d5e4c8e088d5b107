/*
 * test_estimate.c — the estimator room (model/) on the synthetic labelled collection
 * (tests/support/labelled_collection.h): the nested cross-validated AUC of the strong
 * class difference is at least 0.95, of the weak one between chance and the strong; with
 * shuffled labels the AUC's interval holds 0.5; a class below the minimum is refused with
 * the counts named; a sphere, unlike every skull, is flagged atypical while new
 * individuals are not; the same seed gives the same model bit for bit; a classifier read
 * back from its JSON answers exactly as the one trained.
 */
#include <math.h>
#include <string.h>

#include "check.h"
#include "labelled_dataset.h"
#include "meshgen.h"

static model_training train_or_die(const model_dataset *d, const model_options *o)
{
    model_training t;
    char err[256] = "";
    int rc = model_train(d, o, &t, err, sizeof err);
    CHECK(rc == MODEL_OK, "training failed: %s", err);
    if (rc != MODEL_OK)
        exit(check_report("estimate"));
    return t;
}

static void print_training(const char *what, const model_training *t)
{
    for (int r = 0; r < MODEL_READING_COUNT; r++)
        if (t->reading[r].evaluated)
            printf("%s %-9s AUC %.3f [%.3f, %.3f]\n", what, model_reading_name((model_reading)r),
                   t->reading[r].auc, t->reading[r].auc_lo, t->reading[r].auc_hi);
    printf("%s selected  AUC %.3f [%.3f, %.3f], final reading %s\n", what, t->selected.auc,
           t->selected.auc_lo, t->selected.auc_hi, model_reading_name(t->chosen));
}

static void test_strong_and_chance(const lc_collection *strong, model_training *kept)
{
    lc_dataset d;
    lc_dataset_make(strong, 0, &d);
    model_options o;
    model_options_init(&o);
    model_training t = train_or_die(&d.data, &o);
    print_training("strong", &t);
    CHECK(t.selected.auc >= 0.95, "strong AUC %.3f", t.selected.auc);
    CHECK(t.selected.auc_lo <= t.selected.auc && t.selected.auc <= t.selected.auc_hi,
          "interval [%g, %g] around %g", t.selected.auc_lo, t.selected.auc_hi, t.selected.auc);
    CHECK(t.count[0] == LC_PER_CLASS && t.count[1] == LC_PER_CLASS, "counts %d %d", t.count[0],
          t.count[1]);
    int total = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++)
            total += t.selected.confusion[a][b];
    CHECK(total == strong->n, "confusion matrix holds %d of %d", total, strong->n);
    const model_roc_point *last = &t.selected.roc[t.selected.npoints - 1];
    CHECK(t.selected.roc[0].fpr == 0 && t.selected.roc[0].tpr == 0 && last->fpr == 1 &&
              last->tpr == 1, "ROC from (0,0) to (1,1)");
    lc_dataset s;
    lc_dataset_make(strong, 12345, &s);
    model_training ts = train_or_die(&s.data, &o);
    print_training("shuffled", &ts);
    CHECK(ts.selected.auc_lo <= 0.5 && 0.5 <= ts.selected.auc_hi, "shuffled AUC %.3f [%.3f, %.3f]",
          ts.selected.auc, ts.selected.auc_lo, ts.selected.auc_hi);
    model_training_free(&ts);
    lc_dataset_free(&s);
    lc_dataset_free(&d);
    *kept = t;
}

static void test_weak(const lc_collection *weak, double strong_auc)
{
    lc_dataset d;
    lc_dataset_make(weak, 0, &d);
    model_options o;
    model_options_init(&o);
    model_training t = train_or_die(&d.data, &o);
    print_training("weak", &t);
    CHECK(t.selected.auc > 0.5 && t.selected.auc < strong_auc, "weak AUC %.3f (strong %.3f)",
          t.selected.auc, strong_auc);
    CHECK(t.selected.auc_lo > 0.5, "weak AUC interval [%.3f, %.3f] above chance",
          t.selected.auc_lo, t.selected.auc_hi);
    model_training_free(&t);
    lc_dataset_free(&d);
}

static void test_refusal(const lc_collection *strong)
{
    lc_dataset d;
    lc_dataset_make(strong, 0, &d);
    int keep = 0, males = 0; /* every female and only 19 males */
    for (int i = 0; i < d.data.n; i++)
        if (!d.label[i] || males++ < 19)
            keep++;
    d.data.n = keep; /* the males past 19 are at the end? no: compact them */
    int w = 0;
    males = 0;
    for (int i = 0; i < strong->n; i++) {
        if (d.label[i] && males++ >= 19)
            continue;
        for (int r = 0; r < MODEL_READING_COUNT; r++) {
            int dim = model_reading_dim((model_reading)r, d.data.bins);
            memmove(d.x[r] + (size_t)w * dim, d.x[r] + (size_t)i * dim, (size_t)dim * sizeof(double));
        }
        d.label[w++] = d.label[i];
    }
    model_options o;
    model_options_init(&o);
    model_training t;
    char err[256] = "";
    int rc = model_train(&d.data, &o, &t, err, sizeof err);
    CHECK(rc == MODEL_ERR_TOO_FEW, "19 males: status %d", rc);
    CHECK(strstr(err, "40 female") && strstr(err, "19 male") && strstr(err, "20"),
          "message names the counts: %s", err);
    d.label[0] = 2;
    rc = model_train(&d.data, &o, &t, err, sizeof err);
    CHECK(rc == MODEL_ERR_USAGE, "a label of 2: status %d", rc);
    lc_dataset_free(&d);
}

static void test_typicality(const model_classifier *m, const lc_base *bases, int nbases)
{
    swkdd_params p;
    lc_params(&p);
    swkdd_error err = {0};
    swkdd_mesh *sphere = meshgen_icosphere(4);
    swkdd_descriptor *ds = swkdd_describe(sphere, &p, &err);
    CHECK(ds != NULL, "sphere: %s", err.text);
    double x[4096];
    model_estimate e;
    if (ds) {
        model_reading_vector(ds, m->reading, x);
        model_classify(m, x, -1, &e);
        CHECK(e.atypical && e.percentile == 100.0, "sphere: atypical %d, percentile %.1f, distance %g"
              " (limit %g)", e.atypical, e.percentile, e.distance, m->atypical_distance);
    }
    int right = 0, typical = 0;
    for (int i = 0; i < 8; i++) { /* new individuals, seeds the collection never used */
        swkdd_mesh *mesh = lc_individual(&bases[i % nbases], i % 2, LC_STRONG, 900001u + i);
        swkdd_descriptor *d = swkdd_describe(mesh, &p, &err);
        if (d) {
            model_reading_vector(d, m->reading, x);
            model_classify(m, x, -1, &e);
            right += e.cls == i % 2;
            typical += !e.atypical;
            CHECK(e.probability >= 0.5 && e.probability <= 1.0, "probability %g", e.probability);
        }
        swkdd_descriptor_free(d);
        swkdd_mesh_free(mesh);
    }
    CHECK(right >= 7, "new individuals classified right: %d of 8", right);
    CHECK(typical >= 7, "new individuals typical: %d of 8", typical);
    swkdd_descriptor_free(ds);
    swkdd_mesh_free(sphere);
}

static void test_determinism_and_json(const lc_collection *strong, const model_classifier *m)
{
    lc_dataset d;
    lc_dataset_make(strong, 0, &d);
    model_options o;
    model_options_init(&o);
    o.readings = 1u << MODEL_READING_SPECTRUM | 1u << MODEL_READING_SVD;
    model_training a = train_or_die(&d.data, &o), b = train_or_die(&d.data, &o);
    char *ja = model_classifier_to_json(a.final), *jb = model_classifier_to_json(b.final);
    char *sa = model_training_summary_json(&a), *sb = model_training_summary_json(&b);
    CHECK(ja && jb && !strcmp(ja, jb), "same seed, same model JSON");
    CHECK(sa && sb && !strcmp(sa, sb), "same seed, same evaluation JSON");
    CHECK(memcmp(&a.selected.auc, &b.selected.auc, sizeof(double)) == 0, "AUC bit for bit");
    free(ja), free(jb), free(sa), free(sb);
    model_training_free(&a);
    model_training_free(&b);
    char *text = model_classifier_to_json(m), err[256] = "";
    model_classifier *back = model_classifier_from_json(text, err, sizeof err);
    CHECK(back != NULL, "model JSON read back: %s", err);
    for (int i = 0; back && i < strong->n; i += 7) {
        int dim = model_reading_dim(m->reading, d.data.bins);
        model_estimate e1, e2;
        model_classify(m, d.x[m->reading] + (size_t)i * dim, i, &e1);
        model_classify(back, d.x[m->reading] + (size_t)i * dim, i, &e2);
        CHECK(!memcmp(&e1, &e2, sizeof e1), "record %d: the read-back model answers the same", i);
    }
    char *again = back ? model_classifier_to_json(back) : NULL;
    CHECK(again && !strcmp(again, text), "JSON round trip is exact");
    CHECK(!model_classifier_from_json("{\"reading\":\"spectrum\"}", err, sizeof err) && *err,
          "broken model JSON refused");
    free(again);
    free(text);
    model_classifier_free(back);
    lc_dataset_free(&d);
}

int main(void)
{
    lc_base bases[LC_MAX_BASES];
    int nbases = lc_bases_load(check_data_dir(), bases);
    CHECK(nbases == LC_BASE_COUNT, "base skulls loaded: %d", nbases);
    if (!nbases)
        return check_report("estimate");
    swkdd_params p;
    lc_params(&p);
    lc_collection strong, weak;
    CHECK(lc_build(bases, nbases, LC_PER_CLASS, LC_STRONG, 1, &p, &strong) == 0, "strong built");
    CHECK(lc_build(bases, nbases, LC_PER_CLASS, LC_WEAK, 1, &p, &weak) == 0, "weak built");
    model_training t;
    test_strong_and_chance(&strong, &t);
    test_weak(&weak, t.selected.auc);
    test_refusal(&strong);
    test_typicality(t.final, bases, nbases);
    test_determinism_and_json(&strong, t.final);
    model_training_free(&t);
    lc_free(&strong);
    lc_free(&weak);
    lc_bases_free(bases, nbases);
    return check_report("estimate");
}
