/*
 * raster.c — the command line's pictures (raster.h): drawing and PNG output.
 */
#include "raster.h"

#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "font5x7.h"

int raster_new(raster *r, int w, int h)
{
    r->w = w;
    r->h = h;
    r->rgb = malloc((size_t)w * h * 3);
    if (!r->rgb)
        return -1;
    memset(r->rgb, 255, (size_t)w * h * 3);
    return 0;
}

void raster_free(raster *r)
{
    free(r->rgb);
    r->rgb = NULL;
}

void raster_put(raster *r, int x, int y, const unsigned char c[3])
{
    if (x >= 0 && y >= 0 && x < r->w && y < r->h)
        memcpy(r->rgb + 3 * ((size_t)y * r->w + x), c, 3);
}

void raster_fill(raster *r, int x0, int y0, int w, int h, const unsigned char c[3])
{
    for (int y = y0; y < y0 + h; y++)
        for (int x = x0; x < x0 + w; x++)
            raster_put(r, x, y, c);
}

void raster_line(raster *r, int x0, int y0, int x1, int y1, int width, const unsigned char c[3])
{
    int dx = abs(x1 - x0), dy = -abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    for (;;) {
        for (int a = -(width / 2); a <= width / 2; a++)
            for (int b = -(width / 2); b <= width / 2; b++)
                raster_put(r, x0 + a, y0 + b, c);
        if (x0 == x1 && y0 == y1)
            break;
        int e2 = 2 * err;
        if (e2 >= dy)
            err += dy, x0 += sx;
        if (e2 <= dx)
            err += dx, y0 += sy;
    }
}

static const glyph5x7 *glyph_for(char ch)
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

void raster_text(raster *r, int x, int y, const char *text, int scale, int vertical,
                 const unsigned char c[3])
{
    for (int i = 0; text[i]; i++) {
        const glyph5x7 *g = glyph_for(text[i]);
        for (int row = 0; row < 7; row++)
            for (int q = 0; q < 5; q++)
                if (g->rows[row][q] == '#')
                    for (int a = 0; a < scale; a++)
                        for (int b = 0; b < scale; b++) {
                            int px = q * scale + a, py = row * scale + b, adv = i * 6 * scale;
                            if (vertical)
                                raster_put(r, x + py, y - adv - px, c);
                            else
                                raster_put(r, x + adv + px, y + py, c);
                        }
    }
}

int raster_write_png(const raster *r, const char *path)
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
    png_set_IHDR(png, info, (png_uint_32)r->w, (png_uint_32)r->h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < r->h; y++)
        png_write_row(png, r->rgb + 3 * (size_t)y * r->w);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return fclose(f) == 0 ? 0 : -1;
}
