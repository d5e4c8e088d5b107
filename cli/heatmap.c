/*
 * heatmap.c — the similarity matrix as a picture: cells coloured on a perceptual scale
 * (dark = least similar, yellow = most), row labels on the left, column labels written
 * vertically on top, the value in each cell when cells are large enough, and a colour
 * bar with its range. Text uses the project's own 5x7 font (font5x7.h).
 */
#include "heatmap.h"

#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "font5x7.h"

typedef struct {
    int w, h;
    unsigned char *rgb;
} image;

static const glyph5x7 *glyph_for(char c)
{
    if (c >= 'a' && c <= 'z')
        c = (char)(c - 'a' + 'A');
    const glyph5x7 *unknown = NULL;
    for (size_t i = 0; i < sizeof font5x7 / sizeof font5x7[0]; i++) {
        if (font5x7[i].ch == c)
            return &font5x7[i];
        if (font5x7[i].ch == '?')
            unknown = &font5x7[i];
    }
    return unknown;
}

static void put(image *im, int x, int y, const unsigned char c[3])
{
    if (x < 0 || y < 0 || x >= im->w || y >= im->h)
        return;
    memcpy(im->rgb + 3 * ((size_t)y * im->w + x), c, 3);
}

/* Text at (x, y), scale s; vertical text runs bottom to top. */
static void draw_text(image *im, int x, int y, const char *text, int s, int vertical,
                      const unsigned char c[3])
{
    for (int i = 0; text[i]; i++) {
        const glyph5x7 *g = glyph_for(text[i]);
        for (int r = 0; r < 7; r++)
            for (int q = 0; q < 5; q++)
                if (g->rows[r][q] == '#')
                    for (int a = 0; a < s; a++)
                        for (int b = 0; b < s; b++) {
                            int px = (q * s + a), py = (r * s + b), adv = i * 6 * s;
                            if (vertical)
                                put(im, x + py, y - adv - px, c);
                            else
                                put(im, x + adv + px, y + py, c);
                        }
    }
}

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

static void fill(image *im, int x0, int y0, int w, int h, const unsigned char c[3])
{
    for (int y = y0; y < y0 + h; y++)
        for (int x = x0; x < x0 + w; x++)
            put(im, x, y, c);
}

static int save_png(const char *path, const image *im)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return -1;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        fclose(f);
        return -1;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)im->w, (png_uint_32)im->h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < im->h; y++)
        png_write_row(png, im->rgb + 3 * (size_t)y * im->w);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return fclose(f) == 0 ? 0 : -1;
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
    image im = {margin + label_px + grid + 3 * margin + bar_w + 80,
                margin + label_px + grid + 2 * margin, NULL};
    im.rgb = malloc((size_t)im.w * im.h * 3);
    if (!im.rgb)
        return -1;
    memset(im.rgb, 255, (size_t)im.w * im.h * 3);
    int gx = margin + label_px, gy = margin + label_px;
    char text[64];
    for (int i = 0; i < n; i++) {
        snprintf(text, sizeof text, "%.40s", labels[i]);
        draw_text(&im, margin, gy + i * cell + (cell - 14) / 2, text, 2, 0, black);
        draw_text(&im, gx + i * cell + (cell - 14) / 2, gy - 8, text, 2, 1, black);
        for (int j = 0; j < n; j++) {
            unsigned char c[3];
            double t = (s[(size_t)i * n + j] - lo) / (hi - lo);
            colour(t, c);
            fill(&im, gx + j * cell, gy + i * cell, cell - 1, cell - 1, c);
            if (cell >= 48) {
                snprintf(text, sizeof text, "%.2f", s[(size_t)i * n + j]);
                draw_text(&im, gx + j * cell + 10, gy + i * cell + 20, text, 1, 0,
                          t > 0.6 ? black : white);
            }
        }
    }
    int bx = gx + grid + 2 * margin;
    for (int y = 0; y < grid; y++) {
        unsigned char c[3];
        colour(1.0 - (double)y / (grid > 1 ? grid - 1 : 1), c);
        fill(&im, bx, gy + y, bar_w, 1, c);
    }
    snprintf(text, sizeof text, "%.3f", hi);
    draw_text(&im, bx + bar_w + 4, gy, text, 2, 0, black);
    snprintf(text, sizeof text, "%.3f", lo);
    draw_text(&im, bx + bar_w + 4, gy + grid - 14, text, 2, 0, black);
    int rc = save_png(path, &im);
    free(im.rgb);
    return rc;
}
