/*
 * roc_plot.c — the ROC figure of `swkdd roc --png` and bench_roc: per panel a square plot
 * (false positive rate across, true positive rate up, ticks at 0.2), the chance diagonal
 * in grey, one coloured polyline per reading and a legend "NAME AUC (LO-HI)". Drawn with
 * raster.h, whose 5x7 font has upper case, digits and - _ . : / ( ) + %.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "raster.h"
#include "roc_plot.h"

#define PLOT 420   /* the square's side in pixels */
#define MARGIN 60
#define LEGEND 150 /* room below the square for the legend */


static const unsigned char palette[6][3] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},
                                            {148, 103, 189}, {255, 127, 14}, {23, 190, 207}};

static void axes(raster *c, int ox, int oy, const char *title)
{
    const unsigned char black[3] = {0, 0, 0}, grey[3] = {170, 170, 170}, faint[3] = {230, 230, 230};
    for (int t = 1; t < 5; t++) {
        int d = t * PLOT / 5;
        raster_line(c, ox + d, oy, ox + d, oy - PLOT, 1, faint);
        raster_line(c, ox, oy - d, ox + PLOT, oy - d, 1, faint);
    }
    raster_line(c, ox, oy, ox + PLOT, oy - PLOT, 1, grey);
    raster_line(c, ox, oy, ox + PLOT, oy, 1, black);
    raster_line(c, ox, oy, ox, oy - PLOT, 1, black);
    raster_line(c, ox + PLOT, oy, ox + PLOT, oy - PLOT, 1, black);
    raster_line(c, ox, oy - PLOT, ox + PLOT, oy - PLOT, 1, black);
    for (int t = 0; t <= 5; t++) {
        char lab[8];
        snprintf(lab, sizeof lab, "%.1f", t / 5.0);
        raster_text(c, ox + t * PLOT / 5 - 9, oy + 8, lab, 1, 0, black);
        raster_text(c, ox - 26, oy - t * PLOT / 5 - 3, lab, 1, 0, black);
    }
    raster_text(c, ox + PLOT / 2 - 114, oy + 22, "FALSE POSITIVE RATE", 2, 0, black);
    raster_text(c, ox, oy - PLOT - 26, title, 2, 0, black);
    raster_text(c, ox - 56, oy - PLOT / 2 - 7, "TPR", 2, 0, black);
}

static void panel(raster *c, int ox, int oy, const roc_panel *p)
{
    const unsigned char black[3] = {0, 0, 0};
    axes(c, ox, oy, p->title);
    for (int k = 0; k < p->ncurves; k++) {
        const roc_curve *cv = &p->curves[k];
        const unsigned char *col = palette[k % 6];
        for (int i = 1; i < cv->npoints; i++)
            raster_line(c, ox + (int)lround(cv->fpr[i - 1] * PLOT), oy - (int)lround(cv->tpr[i - 1] * PLOT),
                 ox + (int)lround(cv->fpr[i] * PLOT), oy - (int)lround(cv->tpr[i] * PLOT), 3, col);
        int ly = oy + 48 + 18 * k;
        for (int a = 0; a < 4; a++)
            raster_line(c, ox, ly + 3 + a, ox + 24, ly + 3 + a, 1, col);
        char lab[96];
        snprintf(lab, sizeof lab, "%s AUC %.3f (%.3f-%.3f)", cv->name, cv->auc, cv->auc_lo, cv->auc_hi);
        raster_text(c, ox + 32, ly, lab, 2, 0, black);
    }
}

int roc_plot_png(const char *path, const roc_panel *panels, int npanels)
{
    raster c;
    if (raster_new(&c, npanels * (PLOT + 2 * MARGIN + 40) + MARGIN, PLOT + 2 * MARGIN + LEGEND) < 0)
        return -1;
    for (int i = 0; i < npanels; i++)
        panel(&c, MARGIN + 20 + i * (PLOT + 2 * MARGIN + 40), MARGIN + PLOT, &panels[i]);
    int rc = raster_write_png(&c, path);
    raster_free(&c);
    return rc;
}
