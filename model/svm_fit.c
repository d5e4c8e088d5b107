/*
 * svm_fit.c — one RBF C-SVC fit through LIBSVM (svm_train), standardisation included,
 * and the decision function of the fitted machine.
 *
 * LIBSVM is called without its probability option, so svm_train draws no random numbers
 * (its probability training and svm_cross_validation call rand(), global state): the fit
 * is deterministic and safe on any thread. LIBSVM's progress printing goes through one
 * global function pointer, set once (pthread_once) to a function that prints nothing.
 * The support vectors and coefficients are copied out and LIBSVM's model freed: the
 * decision value is computed here, so a classifier read back from JSON answers exactly as
 * the one just trained.
 */
#include <libsvm/svm.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "model_internal.h"

static void quiet(const char *text)
{
    (void)text;
}

static pthread_once_t quiet_once = PTHREAD_ONCE_INIT;
static void install_quiet(void)
{
    svm_set_print_string_function(quiet);
}

void model_standardise(const double *x, int dim, const double *mean, const double *sd, double *z)
{
    for (int j = 0; j < dim; j++)
        z[j] = (x[j] - mean[j]) / sd[j];
}

static void fit_standardisation(const double *x, int dim, const int *idx, int m, double *mean,
                                double *sd)
{
    for (int j = 0; j < dim; j++) {
        double s = 0, ss = 0;
        for (int i = 0; i < m; i++)
            s += x[(size_t)idx[i] * dim + j];
        s /= m;
        for (int i = 0; i < m; i++) {
            double d = x[(size_t)idx[i] * dim + j] - s;
            ss += d * d;
        }
        mean[j] = s;
        sd[j] = sqrt(ss / m) > 1e-12 ? sqrt(ss / m) : 1.0;
    }
}

void model_svm_clear(model_svm *s)
{
    free(s->mean);
    free(s->sd);
    free(s->sv);
    free(s->coef);
    memset(s, 0, sizeof *s);
}

/* The LIBSVM problem: dense nodes (index 1..dim, then -1) of the standardised rows. */
static int build_problem(const double *x, int dim, const int *label, const int *idx, int m,
                         const model_svm *s, struct svm_problem *p, struct svm_node **nodes)
{
    p->l = m;
    p->y = malloc((size_t)m * sizeof *p->y);
    p->x = malloc((size_t)m * sizeof *p->x);
    *nodes = malloc((size_t)m * (dim + 1) * sizeof **nodes);
    double *z = malloc((size_t)dim * sizeof *z);
    if (!p->y || !p->x || !*nodes || !z) {
        free(z);
        return MODEL_ERR_NOMEM;
    }
    for (int i = 0; i < m; i++) {
        struct svm_node *row = *nodes + (size_t)i * (dim + 1);
        model_standardise(x + (size_t)idx[i] * dim, dim, s->mean, s->sd, z);
        for (int j = 0; j < dim; j++)
            row[j] = (struct svm_node){j + 1, z[j]};
        row[dim] = (struct svm_node){-1, 0};
        p->x[i] = row;
        p->y[i] = label[idx[i]] ? 1.0 : -1.0;
    }
    free(z);
    return MODEL_OK;
}

/* Copies the support vectors out of LIBSVM's model, oriented so that f > 0 is class 1. */
static int copy_machine(const struct svm_model *mdl, int dim, model_svm *s)
{
    double sign = mdl->label[0] == 1 ? 1.0 : -1.0;
    s->nsv = mdl->l;
    s->sv = malloc((size_t)s->nsv * dim * sizeof *s->sv);
    s->coef = malloc((size_t)s->nsv * sizeof *s->coef);
    if (!s->sv || !s->coef)
        return MODEL_ERR_NOMEM;
    for (int i = 0; i < s->nsv; i++) {
        double *row = s->sv + (size_t)i * dim;
        memset(row, 0, (size_t)dim * sizeof *row);
        for (const struct svm_node *n = mdl->SV[i]; n->index != -1; n++)
            if (n->index >= 1 && n->index <= dim)
                row[n->index - 1] = n->value;
        s->coef[i] = sign * mdl->sv_coef[0][i];
    }
    s->rho = sign * mdl->rho[0];
    return MODEL_OK;
}

static void set_parameter(struct svm_parameter *par, double C, double gamma)
{
    memset(par, 0, sizeof *par);
    par->svm_type = C_SVC;
    par->kernel_type = RBF;
    par->gamma = gamma;
    par->C = C;
    par->cache_size = 16;
    par->eps = 1e-3;
    par->shrinking = 1;
    par->probability = 0;
}

int model_svm_fit(const double *x, int dim, const int *label, const int *idx, int m, double C,
                  double gamma, model_svm *out)
{
    pthread_once(&quiet_once, install_quiet);
    memset(out, 0, sizeof *out);
    out->dim = dim;
    out->C = C;
    out->gamma = gamma;
    out->mean = malloc((size_t)dim * sizeof *out->mean);
    out->sd = malloc((size_t)dim * sizeof *out->sd);
    if (!out->mean || !out->sd) {
        model_svm_clear(out);
        return MODEL_ERR_NOMEM;
    }
    fit_standardisation(x, dim, idx, m, out->mean, out->sd);
    struct svm_problem prob = {0};
    struct svm_node *nodes = NULL;
    struct svm_parameter par;
    set_parameter(&par, C, gamma);
    int rc = build_problem(x, dim, label, idx, m, out, &prob, &nodes);
    if (rc == MODEL_OK && svm_check_parameter(&prob, &par))
        rc = MODEL_ERR_NUMERIC;
    struct svm_model *mdl = rc == MODEL_OK ? svm_train(&prob, &par) : NULL;
    if (rc == MODEL_OK && (!mdl || svm_get_nr_class(mdl) != 2))
        rc = MODEL_ERR_NUMERIC;
    if (rc == MODEL_OK)
        rc = copy_machine(mdl, dim, out);
    svm_free_and_destroy_model(&mdl);
    free(prob.y);
    free(prob.x);
    free(nodes);
    if (rc != MODEL_OK)
        model_svm_clear(out);
    return rc;
}

double model_svm_decision_std(const model_svm *s, const double *z)
{
    double f = 0;
    for (int i = 0; i < s->nsv; i++) {
        const double *v = s->sv + (size_t)i * s->dim;
        double d2 = 0;
        for (int j = 0; j < s->dim; j++)
            d2 += (z[j] - v[j]) * (z[j] - v[j]);
        f += s->coef[i] * exp(-s->gamma * d2);
    }
    return f - s->rho;
}

double model_svm_decision(const model_svm *s, const double *x)
{
    double *z = malloc((size_t)s->dim * sizeof *z);
    if (!z)
        return 0.0;
    model_standardise(x, s->dim, s->mean, s->sd, z);
    double f = model_svm_decision_std(s, z);
    free(z);
    return f;
}
