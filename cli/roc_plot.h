/*
 * roc_plot.h — draws cross-validated ROC curves as a PNG (libpng): one panel per
 * collection or model, one curve per reading, the diagonal, axes, and each curve's AUC
 * with its interval in the legend.
 */
#ifndef SWKDD_ROC_PLOT_H
#define SWKDD_ROC_PLOT_H

typedef struct {
    const char *name;      /* the reading */
    const double *fpr, *tpr;
    int npoints;
    double auc, auc_lo, auc_hi;
} roc_curve;

typedef struct {
    const char *title;
    const roc_curve *curves;
    int ncurves;
} roc_panel;

/* 0, or -1 when the file cannot be written. */
int roc_plot_png(const char *path, const roc_panel *panels, int npanels);

#endif
