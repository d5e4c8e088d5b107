/*
 * platt.c — Platt's sigmoid P(class 1 | f) = 1 / (1 + exp(a f + b)) fitted to decision
 * values by Newton's method with backtracking, with Platt's smoothed targets, as Lin, Lin
 * and Weng (2007, "A note on Platt's probabilistic outputs for support vector machines")
 * give it and LIBSVM's sigmoid_train does. Fitted here, on decision values that the inner
 * cross-validation already computed, so that LIBSVM's own probability training (which
 * draws its folds with rand()) is never called.
 */
#include <math.h>

#include "model_internal.h"

/* The negative log-likelihood of (a, b) against the targets t. */
static double objective(const double *dec, const double *t, int n, double a, double b)
{
    double f = 0;
    for (int i = 0; i < n; i++) {
        double z = dec[i] * a + b;
        f += z >= 0 ? t[i] * z + log1p(exp(-z)) : (t[i] - 1) * z + log1p(exp(z));
    }
    return f;
}

/* One Newton direction (da, db) at (a, b); returns 1 when the gradient is already ~0. */
static int newton_direction(const double *dec, const double *t, int n, double a, double b,
                            double *da, double *db, double *gd)
{
    double h11 = 1e-12, h22 = 1e-12, h21 = 0, g1 = 0, g2 = 0;
    for (int i = 0; i < n; i++) {
        double z = dec[i] * a + b, p, q;
        if (z >= 0) {
            p = exp(-z) / (1.0 + exp(-z));
            q = 1.0 / (1.0 + exp(-z));
        } else {
            p = 1.0 / (1.0 + exp(z));
            q = exp(z) / (1.0 + exp(z));
        }
        double d2 = p * q, d1 = t[i] - p;
        h11 += dec[i] * dec[i] * d2;
        h22 += d2;
        h21 += dec[i] * d2;
        g1 += dec[i] * d1;
        g2 += d1;
    }
    if (fabs(g1) < 1e-5 && fabs(g2) < 1e-5)
        return 1;
    double det = h11 * h22 - h21 * h21;
    *da = -(h22 * g1 - h21 * g2) / det;
    *db = -(-h21 * g1 + h11 * g2) / det;
    *gd = g1 * *da + g2 * *db;
    return 0;
}

void model_platt_fit(const double *dec, const int *label, int n, double *a, double *b)
{
    double prior1 = 0, prior0 = 0;
    for (int i = 0; i < n; i++)
        label[i] ? prior1++ : prior0++;
    double hi = (prior1 + 1.0) / (prior1 + 2.0), lo = 1.0 / (prior0 + 2.0);
    double t[n > 0 ? n : 1];
    for (int i = 0; i < n; i++)
        t[i] = label[i] ? hi : lo;
    double A = 0.0, B = log((prior0 + 1.0) / (prior1 + 1.0));
    double fval = objective(dec, t, n, A, B);
    for (int it = 0; it < 100; it++) {
        double dA, dB, gd, step = 1.0;
        if (newton_direction(dec, t, n, A, B, &dA, &dB, &gd))
            break;
        while (step >= 1e-10) {
            double nA = A + step * dA, nB = B + step * dB, nf = objective(dec, t, n, nA, nB);
            if (nf < fval + 1e-4 * step * gd) {
                A = nA, B = nB, fval = nf;
                break;
            }
            step /= 2;
        }
        if (step < 1e-10)
            break;
    }
    *a = A;
    *b = B;
}

double model_platt_prob(double a, double b, double dec)
{
    double z = dec * a + b;
    return z >= 0 ? exp(-z) / (1.0 + exp(-z)) : 1.0 / (1.0 + exp(z));
}
