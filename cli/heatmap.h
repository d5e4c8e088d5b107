/*
 * heatmap.h — draws a labelled similarity heat map as a PNG (libpng).
 */
#ifndef SWKDD_HEATMAP_H
#define SWKDD_HEATMAP_H

/* s is n x n row-major in [0, 1]; labels[i] names row and column i. 0 or -1. */
int heatmap_write_png(const char *path, const char *const *labels, const double *s, int n);

#endif
