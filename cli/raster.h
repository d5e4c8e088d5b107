/*
 * raster.h — an RGB picture in memory for the command line's figures (the heat map of
 * `swkdd matrix --png`, the ROC of `swkdd roc --png`): pixels, filled boxes, lines, text in
 * the project's 5x7 font (font5x7.h) and writing the picture as a PNG with libpng.
 */
#ifndef SWKDD_RASTER_H
#define SWKDD_RASTER_H

typedef struct {
    int w, h;
    unsigned char *rgb; /* w * h * 3 bytes, rows top to bottom */
} raster;

/* A white picture of w x h (0), or -1 when out of memory; free with raster_free. */
int raster_new(raster *r, int w, int h);
void raster_free(raster *r);
/* Drawing clips to the picture. */
void raster_put(raster *r, int x, int y, const unsigned char c[3]);
void raster_fill(raster *r, int x0, int y0, int w, int h, const unsigned char c[3]);
/* A line of the given width (Bresenham with a square pen). */
void raster_line(raster *r, int x0, int y0, int x1, int y1, int width, const unsigned char c[3]);
/* Text with its top left at (x, y), each font pixel scale x scale; vertical text runs
 * bottom to top from (x, y). Lower case is drawn as upper case, unknown characters as '?'. */
void raster_text(raster *r, int x, int y, const char *text, int scale, int vertical,
                 const unsigned char c[3]);
/* 0, or -1 when the file cannot be written. */
int raster_write_png(const raster *r, const char *path);

#endif
