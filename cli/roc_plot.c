/*
 * roc_plot.c — the ROC figure of `swkdd roc --png` and bench_roc: per panel a square plot
 * (false positive rate across, true positive rate up, ticks at 0.2), the chance diagonal
 * in grey, one coloured polyline per reading and a legend "NAME AUC (LO-HI)". Text in the
 * project's 5x7 font (font5x7.h), which has upper case, digits and - _ . : / ( ) + %.
 */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "font5x7.h"
#include "roc_plot.h"

#define PLOT 420   /* the square's side in pixels */
#define MARGIN 60
#define LEGEND 150 /* room below the square for the legend */

typedef struct {
    int w, h;
    unsigned char *rgb;
} canvas;

static const unsigned char palette[6][3] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},
                                            {148, 103, 189}, {255, 127, 14}, {23, 190, 207}};

static void put(canvas *c, int x, int y, const unsigned char col[3])
{
    if (x >= 0 && y >= 0 && x < c->w && y < c->h)
        memcpy(c->rgb + 3 * ((size_t)y * c->w + x), col, 3);
}

static const glyph5x7 *glyph(char ch)
{
    if (ch >= 'a' && ch <= 'z')
        ch = (char)(ch - 'a' + 'A');
    const glyph5x7 *unknown = &font5x7[0];
    for (size_t i = 0; i < sizeof font5x7 / sizeof font5x7[0]; i++) {
        if (font5x7[i].ch == ch)
            return &font5x7[i];
        if (font5x7[i].ch == '?')
            unknown = &font5x7[i];
    }
    return unknown;
}

static void text(canvas *c, int x, int y, const char *s, int scale, const unsigned char col[3])
{
    for (int i = 0; s[i]; i++) {
        const glyph5x7 *g = glyph(s[i]);
        for (int r = 0; r < 7; r++)
            for (int q = 0; q < 5; q++)
                if (g->rows[r][q] == '#')
                    for (int a = 0; a < scale * scale; a++)
                        put(c, x + i * 6 * scale + q * scale + a % scale, y + r * scale + a / scale, col);
    }
}

/* A line of the given width (Bresenham with a square pen). */
static void line(canvas *c, int x0, int y0, int x1, int y1, int width, const unsigned char col[3])
{
    int dx = abs(x1 - x0), dy = -abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    for (;;) {
        for (int a = -(width / 2); a <= width / 2; a++)
            for (int b = -(width / 2); b <= width / 2; b++)
                put(c, x0 + a, y0 + b, col);
        if (x0 == x1 && y0 == y1)
            break;
        int e2 = 2 * err;
        if (e2 >= dy)
            err += dy, x0 += sx;
        if (e2 <= dx)
            err += dx, y0 += sy;
    }
}

static int save(const char *path, const canvas *c)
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
    png_set_IHDR(png, info, (png_uint_32)c->w, (png_uint_32)c->h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < c->h; y++)
        png_write_row(png, c->rgb + 3 * (size_t)y * c->w);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return fclose(f) == 0 ? 0 : -1;
}

static void axes(canvas *c, int ox, int oy, const char *title)
{
    const unsigned char black[3] = {0, 0, 0}, grey[3] = {170, 170, 170}, faint[3] = {230, 230, 230};
    for (int t = 1; t < 5; t++) {
        int d = t * PLOT / 5;
        line(c, ox + d, oy, ox + d, oy - PLOT, 1, faint);
        line(c, ox, oy - d, ox + PLOT, oy - d, 1, faint);
    }
    line(c, ox, oy, ox + PLOT, oy - PLOT, 1, grey);
    line(c, ox, oy, ox + PLOT, oy, 1, black);
    line(c, ox, oy, ox, oy - PLOT, 1, black);
    line(c, ox + PLOT, oy, ox + PLOT, oy - PLOT, 1, black);
    line(c, ox, oy - PLOT, ox + PLOT, oy - PLOT, 1, black);
    for (int t = 0; t <= 5; t++) {
        char lab[8];
        snprintf(lab, sizeof lab, "%.1f", t / 5.0);
        text(c, ox + t * PLOT / 5 - 9, oy + 8, lab, 1, black);
        text(c, ox - 26, oy - t * PLOT / 5 - 3, lab, 1, black);
    }
    text(c, ox + PLOT / 2 - 114, oy + 22, "FALSE POSITIVE RATE", 2, black);
    text(c, ox, oy - PLOT - 26, title, 2, black);
    text(c, ox - 56, oy - PLOT / 2 - 7, "TPR", 2, black);
}

static void panel(canvas *c, int ox, int oy, const roc_panel *p)
{
    const unsigned char black[3] = {0, 0, 0};
    axes(c, ox, oy, p->title);
    for (int k = 0; k < p->ncurves; k++) {
        const roc_curve *cv = &p->curves[k];
        const unsigned char *col = palette[k % 6];
        for (int i = 1; i < cv->npoints; i++)
            line(c, ox + (int)lround(cv->fpr[i - 1] * PLOT), oy - (int)lround(cv->tpr[i - 1] * PLOT),
                 ox + (int)lround(cv->fpr[i] * PLOT), oy - (int)lround(cv->tpr[i] * PLOT), 3, col);
        int ly = oy + 48 + 18 * k;
        for (int a = 0; a < 4; a++)
            line(c, ox, ly + 3 + a, ox + 24, ly + 3 + a, 1, col);
        char lab[96];
        snprintf(lab, sizeof lab, "%s AUC %.3f (%.3f-%.3f)", cv->name, cv->auc, cv->auc_lo, cv->auc_hi);
        text(c, ox + 32, ly, lab, 2, black);
    }
}

int roc_plot_png(const char *path, const roc_panel *panels, int npanels)
{
    canvas c = {npanels * (PLOT + 2 * MARGIN + 40) + MARGIN, PLOT + 2 * MARGIN + LEGEND, NULL};
    c.rgb = malloc((size_t)c.w * c.h * 3);
    if (!c.rgb)
        return -1;
    memset(c.rgb, 255, (size_t)c.w * c.h * 3);
    for (int i = 0; i < npanels; i++)
        panel(&c, MARGIN + 20 + i * (PLOT + 2 * MARGIN + 40), MARGIN + PLOT, &panels[i]);
    int rc = save(path, &c);
    free(c.rgb);
    return rc;
}
