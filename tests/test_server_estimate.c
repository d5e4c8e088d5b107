/*
 * test_server_estimate.c — the estimator through the real daemon: POST /v1/estimate,
 * GET /v1/models/sex, POST /v1/models/sex/train, on a real SQLite file, with the
 * synthetic labelled collection enrolled as descriptors (a database made with the
 * collection's parameters).
 *
 * Below the minimum per class the estimate is refused with 409 naming the counts; one
 * more labelled record and a model appears in the background (version 1), whose
 * cross-validated AUC, reading, C and gamma equal the library's trained on the same
 * vectors with the same seed, and whose estimates (class, probability, typicality) equal
 * the library's bit for bit; a sphere is flagged atypical; enrolling labelled records
 * trains version 2 and an on-demand request version 3; the audit log holds the training
 * and estimate rows naming the model version.
 */
#include <math.h>
#include <string.h>
#include <sys/wait.h>

#include "check.h"
#include "descriptor_json.h"
#include "labelled_dataset.h"
#include "meshgen.h"
#include "registry.h"
#include "server_harness.h"

#define PER_CLASS 20

static char *descriptor_text(const swkdd_descriptor *d, const char *sex)
{
    json_t *j = descriptor_to_json(d, NULL, NULL, 0);
    if (sex)
        json_object_set_new(j, "metadata", json_pack("{s:s}", "sex", sex));
    char *text = json_dumps(j, JSON_COMPACT);
    json_decref(j);
    return text;
}

static void enrol(daemon_t *d, const swkdd_descriptor *desc, int label, char id[64])
{
    char *text = descriptor_text(desc, label ? "male" : "female");
    http_resp r;
    http_do(d, "POST", "/v1/skulls", "application/json", text, strlen(text), &r);
    json_t *o = resp_json(&r);
    CHECK(r.status == 201, "enrol: %ld %s", r.status, r.body ? r.body : "");
    snprintf(id, 64, "%s", o ? json_string_value(json_object_get(o, "id")) : "");
    json_decref(o);
    http_resp_free(&r);
    free(text);
}

/* GET /v1/models/sex until its version is at least `version` (or 60 s pass). */
/* The sex model once its version is at least `version` and, with records > 0, once it was
 * trained on that many records: the trainer wakes on every labelled enrolment, so two
 * enrolments in a row may give a version on the first alone before the one on both. */
static json_t *wait_model_on(daemon_t *d, int version, size_t records)
{
    double until = harness_now_ms() + 120000;
    while (harness_now_ms() < until) {
        json_t *m = http_get_json(d, "/v1/models/sex");
        if (m && json_integer_value(json_object_get(m, "version")) >= version &&
            (!records || json_array_size(json_object_get(m, "records")) == records))
            return m;
        json_decref(m);
        harness_sleep_ms(200);
    }
    return NULL;
}

static json_t *wait_model(daemon_t *d, int version)
{
    return wait_model_on(d, version, 0);
}

static json_t *estimate(daemon_t *d, const char *body, long *status)
{
    http_resp r;
    *status = http_do(d, "POST", "/v1/estimate", "application/json", body, strlen(body), &r);
    json_t *o = resp_json(&r);
    http_resp_free(&r);
    return o;
}

/* The daemon's estimate of a descriptor equals the library's on the same model. */
static void same_estimate(daemon_t *d, const swkdd_descriptor *q, const model_classifier *lib,
                          int want_atypical)
{
    char *text = descriptor_text(q, NULL);
    char *body = malloc(strlen(text) + 32);
    sprintf(body, "{\"descriptor\":%s}", text);
    long status;
    json_t *o = estimate(d, body, &status);
    CHECK(status == 200, "estimate: %ld", status);
    double x[4096];
    model_reading_vector(q, lib->reading, x);
    model_estimate e;
    model_classify(lib, x, -1, &e);
    const char *cls = json_string_value(json_object_get(o, "class"));
    double p = json_real_value(json_object_get(o, "probability"));
    json_t *typ = json_object_get(o, "typicality");
    CHECK(cls && !strcmp(cls, lib->class_name[e.cls]), "class %s, library %s", cls ? cls : "?",
          lib->class_name[e.cls]);
    CHECK(p == e.probability, "probability %.17g, library %.17g", p, e.probability);
    CHECK(json_real_value(json_object_get(typ, "percentile")) == e.percentile &&
              json_real_value(json_object_get(typ, "distance")) == e.distance,
          "typicality as the library's");
    CHECK(json_is_true(json_object_get(typ, "atypical")) == want_atypical && e.atypical == want_atypical,
          "atypical %d wanted", want_atypical);
    if (want_atypical)
        CHECK(strstr(json_string_value(json_object_get(o, "message")) ?: "", "atypical"),
              "an atypical answer says so");
    CHECK(json_integer_value(json_object_get(json_object_get(o, "model"), "version")) >= 1,
          "the answer names the model version");
    json_decref(o);
    free(body);
    free(text);
}

static void check_refusals(daemon_t *d, const char *id)
{
    char body[128];
    snprintf(body, sizeof body, "{\"id\":\"%s\"}", id);
    long status = 0;
    json_t *o = NULL;
    const char *msg = NULL;
    double until = harness_now_ms() + 60000; /* until the trainer has counted them all */
    do {
        json_decref(o);
        harness_sleep_ms(100);
        o = estimate(d, body, &status);
        msg = json_string_value(json_object_get(json_object_get(o, "error"), "message"));
    } while (!(msg && strstr(msg, "19 male")) && harness_now_ms() < until);
    CHECK(status == 409 && msg && strstr(msg, "20 female") && strstr(msg, "19 male") &&
              strstr(msg, "at least 20"), "below the minimum: %ld %s", status, msg ? msg : "");
    json_decref(o);
    o = estimate(d, "{\"id\":\"x\",\"attribute\":\"eye_colour\"}", &status);
    CHECK(status == 422, "unknown attribute: %ld", status);
    json_decref(o);
    o = estimate(d, "{\"idd\":1}", &status);
    CHECK(status == 400, "bad body: %ld", status);
    json_decref(o);
    CHECK(http_get_status(d, "/v1/models/eye_colour") == 422, "GET unknown attribute");
    CHECK(http_get_status(d, "/v1/models/sex") == 404, "no model yet");
}

static model_training library_model(const lc_collection *c, int n)
{
    lc_collection part = *c;
    part.n = n;
    lc_dataset ds;
    lc_dataset_make(&part, 0, &ds);
    model_options o;
    model_options_init(&o);
    model_training t;
    char err[256] = "";
    CHECK(model_train(&ds.data, &o, &t, err, sizeof err) == MODEL_OK, "library: %s", err);
    lc_dataset_free(&ds);
    return t;
}

static void check_model_json(json_t *m, const model_training *t)
{
    CHECK(json_real_value(json_object_get(m, "auc")) == t->selected.auc, "AUC %.17g, library %.17g",
          json_real_value(json_object_get(m, "auc")), t->selected.auc);
    json_t *iv = json_object_get(m, "auc_interval");
    CHECK(json_real_value(json_array_get(iv, 0)) == t->selected.auc_lo &&
              json_real_value(json_array_get(iv, 1)) == t->selected.auc_hi, "interval as the library's");
    CHECK(!strcmp(json_string_value(json_object_get(m, "reading")) ?: "", model_reading_name(t->chosen)),
          "reading %s", json_string_value(json_object_get(m, "reading")));
    CHECK(json_real_value(json_object_get(m, "C")) == t->final->C &&
              json_real_value(json_object_get(m, "gamma")) == t->final->gamma, "C and gamma");
    json_t *ev = json_object_get(m, "evaluation");
    CHECK(json_array_size(json_object_get(ev, "readings")) == MODEL_READING_COUNT, "every reading evaluated");
    CHECK(json_array_size(json_object_get(json_object_get(ev, "selected"), "roc")) >= 2, "ROC points");
    CHECK(json_array_size(json_object_get(m, "records")) == 2 * PER_CLASS, "records listed");
    CHECK(json_integer_value(json_object_get(json_object_get(m, "counts"), "female")) == PER_CLASS,
          "counts per class");
}

/* Runs the swkdd binary with args; its stdout parsed as JSON when json_out, exit code. */
static int run_cli(daemon_t *d, const char *args, json_t **json_out)
{
    char cmd[1400], out[400];
    snprintf(out, sizeof out, "%s/cli.out", d->dir);
    snprintf(cmd, sizeof cmd, "%s %s > %s 2>> %s/cli.err", d->bin, args, out, d->dir);
    int rc = system(cmd);
    if (json_out)
        *json_out = json_load_file(out, 0, NULL);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static int png_file(const char *path)
{
    unsigned char head[8] = {0};
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(head, 1, 8, f) : 0;
    if (f)
        fclose(f);
    return n == 8 && !memcmp(head, "\x89PNG\r\n\x1a\n", 8);
}

/* swkdd estimate and swkdd roc, first through the daemon; db_too: then on the file. */
static void check_cli(daemon_t *d, const lc_base *bases, json_t **server_answer, int db_side)
{
    char mesh[400], png[400], args[1200];
    snprintf(mesh, sizeof mesh, "%s/query.obj", d->dir);
    snprintf(png, sizeof png, "%s/roc-%d.png", d->dir, db_side);
    if (!db_side) {
        size_t size = 0;
        char *obj = meshgen_obj_text(lc_individual(&bases[1], 1, LC_STRONG, 424242), &size);
        FILE *f = fopen(mesh, "wb");
        if (f && obj)
            fwrite(obj, 1, size, f);
        if (f)
            fclose(f);
        free(obj);
        snprintf(args, sizeof args, "estimate %s --server http://127.0.0.1:%d --json", mesh, d->port);
    } else {
        snprintf(args, sizeof args, "estimate %s --db %s --json", mesh, d->db);
    }
    json_t *o = NULL;
    CHECK(run_cli(d, args, &o) == 0 && o, "swkdd %s", args);
    const char *cls = json_string_value(json_object_get(o, "class"));
    CHECK(cls && !strcmp(cls, "male"), "estimate of a new male individual: %s", cls ? cls : "?");
    if (db_side && *server_answer)
        CHECK(fabs(json_real_value(json_object_get(o, "probability")) -
                   json_real_value(json_object_get(*server_answer, "probability"))) < 1e-6,
              "estimate --db answers as the daemon did (to the mesh's description, which "
              "threads may round differently): %.17g, %.17g",
              json_real_value(json_object_get(o, "probability")),
              json_real_value(json_object_get(*server_answer, "probability")));
    if (!db_side)
        *server_answer = json_incref(o);
    json_decref(o);
    if (!db_side)
        snprintf(args, sizeof args, "roc --server http://127.0.0.1:%d --png %s", d->port, png);
    else
        snprintf(args, sizeof args, "roc --db %s --png %s", d->db, png);
    CHECK(run_cli(d, args, NULL) == 0 && png_file(png), "swkdd %s", args);
    snprintf(args, sizeof args, "estimate %s --db %s --attribute eye_colour", mesh, d->db);
    CHECK(run_cli(d, args, NULL) == 2, "estimate: unknown attribute is a usage error");
}

static void check_audit(daemon_t *d)
{
    json_t *a = http_get_json(d, "/v1/audit?action=model_train");
    json_t *rows = json_object_get(a, "audit");
    size_t i, stored = 0;
    json_t *row;
    json_array_foreach(rows, i, row)
        stored += json_integer_value(json_object_get(json_object_get(row, "detail"), "version")) > 0;
    CHECK(stored >= 3, "model_train audit rows with a version: %zu (%s)", stored, a ? "" : "no answer");
    json_decref(a);
    a = http_get_json(d, "/v1/audit?action=estimate");
    rows = json_object_get(a, "audit");
    size_t named = 0;
    json_array_foreach(rows, i, row)
        named += json_integer_value(json_object_get(json_object_get(row, "detail"), "model_version")) > 0;
    CHECK(named >= 3, "estimate audit rows naming the model version: %zu", named);
    json_decref(a);
}

int main(void)
{
    lc_base bases[LC_MAX_BASES];
    int nbases = lc_bases_load(check_data_dir(), bases);
    swkdd_params p;
    lc_params(&p);
    lc_collection c = {0};
    int built = nbases && lc_build(bases, nbases, PER_CLASS + 2, LC_STRONG, 7, &p, &c) == 0;
    CHECK(built, "collection");
    if (!built)
        return check_report("server_estimate");
    daemon_t d;
    daemon_init(&d, "estimate");
    swkdd_error e = {0};
    registry *g = registry_open(d.db, STORE_CREATE, &p, &e); /* the collection's parameters */
    CHECK(g != NULL, "database: %s", e.text);
    registry_close(g);
    CHECK(daemon_start(&d, NULL) == 0, "daemon started");
    char ids[2 * PER_CLASS + 4][64];
    for (int i = 0; i < 2 * PER_CLASS - 1; i++) /* 20 female, 19 male */
        enrol(&d, c.desc[i], c.label[i], ids[i]);
    check_refusals(&d, ids[0]);
    enrol(&d, c.desc[2 * PER_CLASS - 1], c.label[2 * PER_CLASS - 1], ids[2 * PER_CLASS - 1]);
    json_t *m1 = wait_model(&d, 1);
    CHECK(m1 != NULL, "a model after the 20th male");
    model_training t = library_model(&c, 2 * PER_CLASS);
    if (m1)
        check_model_json(m1, &t);
    json_decref(m1);
    same_estimate(&d, c.desc[2 * PER_CLASS], t.final, 0);
    same_estimate(&d, c.desc[2 * PER_CLASS + 1], t.final, 0);
    swkdd_mesh *sphere = meshgen_icosphere(4);
    swkdd_descriptor *ds = swkdd_describe(sphere, &p, &e);
    if (ds)
        same_estimate(&d, ds, t.final, 1);
    char body[128];
    long status;
    snprintf(body, sizeof body, "{\"id\":\"%s\"}", ids[3]);
    json_decref(estimate(&d, body, &status));
    CHECK(status == 200, "estimate of an enrolled id: %ld", status);
    enrol(&d, c.desc[2 * PER_CLASS], c.label[2 * PER_CLASS], ids[2 * PER_CLASS]);
    enrol(&d, c.desc[2 * PER_CLASS + 1], c.label[2 * PER_CLASS + 1], ids[2 * PER_CLASS + 1]);
    json_t *m2 = wait_model_on(&d, 2, 2 * PER_CLASS + 2);
    int v2 = (int)json_integer_value(json_object_get(m2, "version"));
    CHECK(m2 != NULL, "retrained on the enrolled records: a version >= 2 on all %d", 2 * PER_CLASS + 2);
    json_decref(m2);
    http_resp r;
    http_do(&d, "POST", "/v1/models/sex/train", NULL, NULL, 0, &r);
    CHECK(r.status == 202, "train on demand: %ld", r.status);
    http_resp_free(&r);
    json_t *m3 = wait_model(&d, v2 + 1);
    CHECK(m3 != NULL, "version %d after the request", v2 + 1);
    json_decref(m3);
    check_audit(&d);
    json_t *server_answer = NULL;
    check_cli(&d, bases, &server_answer, 0);
    if (check_failed)
        daemon_dump_log(&d);
    CHECK(daemon_stop(&d) == 0, "clean stop");
    check_cli(&d, bases, &server_answer, 1);
    json_decref(server_answer);
    daemon_cleanup(&d);
    model_training_free(&t);
    swkdd_descriptor_free(ds);
    swkdd_mesh_free(sphere);
    lc_free(&c);
    lc_bases_free(bases, nbases);
    return check_report("server_estimate");
}
