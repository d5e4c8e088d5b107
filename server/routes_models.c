/*
 * routes_models.c — GET /v1/models/{attribute}: the attribute's current model as the
 * expert report needs it (version, reading, C and gamma, the nested cross-validated ROC
 * points and AUC with its bootstrap interval per reading and for the whole procedure,
 * the confusion matrix at posterior 0.5, counts per class, when, with which seed and on
 * which records at which versions it was trained), and the labelled records now;
 * POST /v1/models/{attribute}/train: a new version now, in the background (202).
 */
#include "routes.h"

#include <stdio.h>
#include <string.h>

#include "apperr.h"
#include "estimator.h"
#include "json_build.h"

json_t *estimate_model_json(const estimator_model *m);

static json_t *state_json(const estimator_state *st, int min_per_class)
{
    return json_pack("{s:{s:i, s:i}, s:i, s:b, s:s?, s:s?}", "counts", st->names[0],
                     st->counts[0], st->names[1], st->counts[1], "min_per_class", min_per_class,
                     "training", st->training, "message", st->message[0] ? st->message : NULL,
                     "training_error", st->train_error[0] ? st->train_error : NULL);
}

static int attribute_ok(http_request *r, const char *attribute)
{
    if (models_attribute_valid(attribute))
        return 1;
    char text[160];
    snprintf(text, sizeof text, "no model can be trained for \"%.40s\": the attributes are sex "
             "and population", attribute ? attribute : "");
    http_fail(r, APP_ERR_UNKNOWN_ATTRIBUTE, text, NULL);
    return 0;
}

http_result route_model_get(void *ctx, http_request *r)
{
    server *s = ctx;
    const char *attribute = http_param(r);
    if (!attribute_ok(r, attribute))
        return HTTP_DONE;
    estimator_state st;
    estimator_state_get(s->est, attribute, &st);
    estimator_model *m = estimator_current(s->est, attribute);
    if (!m) {
        char text[400];
        snprintf(text, sizeof text, "no %s model yet: %s", attribute,
                 st.message[0] ? st.message : st.train_error[0] ? st.train_error
                                                                 : "the first one is being trained");
        http_fail(r, APP_ERR_NOT_FOUND, text, state_json(&st, estimator_min_per_class(s->est)));
        return HTTP_DONE;
    }
    json_t *records = json_array();
    int bad = !records;
    size_t i;
    json_t *rec;
    json_array_foreach(m->records, i, rec)
        jb_append(records, json_pack("{s:O, s:O}", "id", json_array_get(rec, 0), "version",
                                     json_array_get(rec, 1)), &bad);
    json_t *o = estimate_model_json(m);
    bad |= !o;
    jb_set(o, "records", jb_done(records, 0), &bad);
    jb_set_copy(o, "evaluation", m->evaluation, &bad);
    jb_set(o, "labelled_now", state_json(&st, estimator_min_per_class(s->est)), &bad);
    estimator_release(s->est, m);
    http_json(r, 200, jb_done(o, bad));
    return HTTP_DONE;
}

http_result route_model_train(void *ctx, http_request *r)
{
    server *s = ctx;
    const char *attribute = http_param(r);
    if (!attribute_ok(r, attribute))
        return HTTP_DONE;
    estimator_model *m = estimator_current(s->est, attribute);
    json_int_t current = m ? (json_int_t)m->row.version : 0;
    estimator_release(s->est, m);
    estimator_wake(s->est, attribute);
    http_audit_set(r, "detail", json_pack("{s:s, s:I}", "attribute", attribute, "current_version",
                                          current));
    http_json(r, 202, json_pack("{s:s, s:b, s:I, s:s}", "attribute", attribute, "training", 1,
                                "current_version", current, "message",
                                "a new model is being trained; GET /v1/models/ATTRIBUTE shows it "
                                "once stored"));
    return HTTP_DONE;
}
