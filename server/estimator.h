/*
 * estimator.h — the daemon's trained models (sex, population) and their trainer.
 *
 * One trainer thread checks every ESTIMATOR_POLL_MS, or at once when woken (an on-demand
 * request, a change of a labelled record), whether the labelled records of an attribute
 * differ from those its current model was trained on (a signature of ids, versions and
 * values); if so and each class has the minimum, it trains a new model (model/), stores
 * it with the next version and its audit row, then swaps it in. Answers keep using the
 * previous model until then; training runs on its own thread, never on the compute pool
 * or an HTTP thread, so searches are never held up by it.
 */
#ifndef SWKDD_ESTIMATOR_H
#define SWKDD_ESTIMATOR_H

#include <jansson.h>
#include <stdint.h>

#include "model.h"
#include "models.h"

#define ESTIMATOR_POLL_MS 2000
#define ESTIMATOR_ATTRIBUTES 2 /* sex, population */

struct server;
typedef struct estimator estimator;

/* A model as the routes read it: immutable, reference counted. */
typedef struct {
    int refs;
    model_row row;
    model_classifier *classifier;
    json_t *evaluation, *counts, *records; /* parsed row columns */
} estimator_model;

estimator *estimator_start(struct server *s, int min_per_class, swkdd_error *e);
void estimator_stop(estimator *est);
/* Asks for a check of the attribute now (NULL: all). */
void estimator_wake(estimator *est, const char *attribute);

/* The current model (a reference; release it), or NULL. */
estimator_model *estimator_current(estimator *est, const char *attribute);
void estimator_release(estimator *est, estimator_model *m);

typedef struct {
    int checked;          /* the labelled records were counted at least once */
    int training;         /* a model is being trained now */
    int nclasses;
    char names[2][64];
    int counts[2];        /* of the first two classes (sorted by name) */
    char message[256];    /* why no model can exist, "" when one can */
    char train_error[256]; /* why the last training failed ("" when it did not); the
                              previous model, if any, keeps answering */
} estimator_state;
void estimator_state_get(estimator *est, const char *attribute, estimator_state *out);
int estimator_min_per_class(const estimator *est);

#endif
