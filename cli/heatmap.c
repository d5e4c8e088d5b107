/*
 * heatmap.c — the similarity matrix as a picture: cells coloured on a perceptual scale
 * (dark = least similar, yellow = most), row labels on the left, column labels written
 * vertically on top, the value in each cell when cells are large enough, and a colour
 * bar with its range. Drawn with raster.h.
 */
#include "heatmap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "raster.h"

/* A viridis-like ramp through five anchor colours, t in [0, 1]. */
static void colour(double t, unsigned char out[3])
{
    static const double anchors[5][3] = {
        {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double f = t * 4.0;
    int i = f >= 4.0 ? 3 : (int)f;
    double u = f - i;
    for (int c = 0; c < 3; c++)
        out[c] = (unsigned char)lround(anchors[i][c] * (1 - u) + anchors[i + 1][c] * u);
}

int heatmap_write_png(const char *path, const char *const *labels, const double *s, int n)
{
    const unsigned char white[3] = {255, 255, 255}, black[3] = {0, 0, 0};
    int longest = 1;
    for (int i = 0; i < n; i++)
        if ((int)strlen(labels[i]) > longest)
            longest = (int)strlen(labels[i]);
    if (longest > 40)
        longest = 40;
    int cell = n <= 12 ? 48 : n <= 40 ? 20 : 8, margin = 10, label_px = longest * 12 + 10;
    int grid = n * cell, bar_w = 20;
    double lo = 1.0, hi = 0.0;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        lo = fmin(lo, s[i]);
        hi = fmax(hi, s[i]);
    }
    if (hi - lo < 1e-12)
        lo = hi - 1e-12;
    raster im;
    if (raster_new(&im, margin + label_px + grid + 3 * margin + bar_w + 80,
                   margin + label_px + grid + 2 * margin) < 0)
        return -1;
    int gx = margin + label_px, gy = margin + label_px;
    char text[64];
    for (int i = 0; i < n; i++) {
        snprintf(text, sizeof text, "%.40s", labels[i]);
        raster_text(&im, margin, gy + i * cell + (cell - 14) / 2, text, 2, 0, black);
        raster_text(&im, gx + i * cell + (cell - 14) / 2, gy - 8, text, 2, 1, black);
        for (int j = 0; j < n; j++) {
            unsigned char c[3];
            double t = (s[(size_t)i * n + j] - lo) / (hi - lo);
            colour(t, c);
            raster_fill(&im, gx + j * cell, gy + i * cell, cell - 1, cell - 1, c);
            if (cell >= 48) {
                snprintf(text, sizeof text, "%.2f", s[(size_t)i * n + j]);
                raster_text(&im, gx + j * cell + 10, gy + i * cell + 20, text, 1, 0,
                          t > 0.6 ? black : white);
            }
        }
    }
    int bx = gx + grid + 2 * margin;
    for (int y = 0; y < grid; y++) {
        unsigned char c[3];
        colour(1.0 - (double)y / (grid > 1 ? grid - 1 : 1), c);
        raster_fill(&im, bx, gy + y, bar_w, 1, c);
    }
    snprintf(text, sizeof text, "%.3f", hi);
    raster_text(&im, bx + bar_w + 4, gy, text, 2, 0, black);
    snprintf(text, sizeof text, "%.3f", lo);
    raster_text(&im, bx + bar_w + 4, gy + grid - 14, text, 2, 0, black);
    int rc = raster_write_png(&im, path);
    raster_free(&im);
    return rc;
}
