/*
 * thumbnail.c — a small picture of a mesh for the page's result rows: an orthographic,
 * flat-shaded software z-buffer render, PNG-encoded in memory with libpng.
 *
 * The view looks along the bounding box's shortest axis (for a skull, the lateral view
 * of the forensic norma lateralis when it is scanned upright), with the longest of the
 * other two across, so the picture is the mesh's largest silhouette whatever its
 * orientation. Two-sided lighting from the viewer: a scan's normals may point either
 * way. Rendered at twice the size and averaged down (4 samples a pixel) for smooth edges.
 */
#include "preview.h"

#include <float.h>
#include <math.h>
#include <png.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"

#define SUPERSAMPLE 2

typedef struct {
    int n;            /* side in samples */
    float *depth;     /* nearer = larger */
    unsigned char *rgb;
    int axis[3];      /* screen x, screen y (up), depth: indices into a vertex */
    double centre[3], scale;
} raster;

static const unsigned char BACKGROUND[3] = {238, 240, 243};
static const double BONE[3] = {226, 214, 190};

/* Picks the axes and the scale that fit the bounding box into the picture. */
static void raster_frame(raster *r, const double *xyz, size_t nv)
{
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    for (size_t i = 0; i < nv; i++)
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], xyz[3 * i + c]);
            hi[c] = fmax(hi[c], xyz[3 * i + c]);
        }
    int shortest = 0;
    for (int c = 1; c < 3; c++)
        if (hi[c] - lo[c] < hi[shortest] - lo[shortest])
            shortest = c;
    int a = (shortest + 1) % 3, b = (shortest + 2) % 3;
    int across = hi[a] - lo[a] >= hi[b] - lo[b] ? a : b;
    r->axis[0] = across;
    r->axis[1] = across == a ? b : a;
    r->axis[2] = shortest;
    double extent = 0;
    for (int c = 0; c < 3; c++) {
        r->centre[c] = (lo[c] + hi[c]) / 2;
        if (c != shortest)
            extent = fmax(extent, hi[c] - lo[c]);
    }
    r->scale = extent > 0 ? 0.9 * r->n / extent : 1;
}

/* Screen position (x right, y down, in samples) and depth of vertex v. */
static void project(const raster *r, const double *p, double out[3])
{
    out[0] = r->n / 2.0 + (p[r->axis[0]] - r->centre[r->axis[0]]) * r->scale;
    out[1] = r->n / 2.0 - (p[r->axis[1]] - r->centre[r->axis[1]]) * r->scale;
    out[2] = p[r->axis[2]] - r->centre[r->axis[2]];
}

static double edge(const double *a, const double *b, double x, double y)
{
    return (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
}

static void fill_triangle(raster *r, const double q[3][3], const unsigned char colour[3])
{
    double area = edge(q[0], q[1], q[2][0], q[2][1]);
    if (fabs(area) < 1e-12)
        return;
    int x0 = (int)fmax(0, floor(fmin(q[0][0], fmin(q[1][0], q[2][0])))),
        x1 = (int)fmin(r->n - 1, ceil(fmax(q[0][0], fmax(q[1][0], q[2][0])))),
        y0 = (int)fmax(0, floor(fmin(q[0][1], fmin(q[1][1], q[2][1])))),
        y1 = (int)fmin(r->n - 1, ceil(fmax(q[0][1], fmax(q[1][1], q[2][1]))));
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            double px = x + 0.5, py = y + 0.5;
            double w0 = edge(q[1], q[2], px, py) / area, w1 = edge(q[2], q[0], px, py) / area,
                   w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0)
                continue;
            float z = (float)(w0 * q[0][2] + w1 * q[1][2] + w2 * q[2][2]);
            size_t at = (size_t)y * r->n + x;
            if (z <= r->depth[at])
                continue;
            r->depth[at] = z;
            memcpy(r->rgb + 3 * at, colour, 3);
        }
}

static void draw(raster *r, const swkdd_mesh *m)
{
    const double *xyz = swkdd_mesh_vertices(m);
    const uint32_t *tri = swkdd_mesh_faces(m);
    for (size_t f = 0; f < swkdd_mesh_face_count(m); f++) {
        double q[3][3], p[3][3];
        for (int k = 0; k < 3; k++) {
            memcpy(p[k], xyz + 3 * (size_t)tri[3 * f + k], sizeof p[k]);
            project(r, p[k], q[k]);
        }
        double u[3], v[3], n[3];
        for (int c = 0; c < 3; c++) {
            u[c] = p[1][c] - p[0][c];
            v[c] = p[2][c] - p[0][c];
        }
        n[0] = u[1] * v[2] - u[2] * v[1];
        n[1] = u[2] * v[0] - u[0] * v[2];
        n[2] = u[0] * v[1] - u[1] * v[0];
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        double light = len > 0 ? fabs(n[r->axis[2]]) / len : 0;
        double shade = 0.22 + 0.78 * pow(light, 0.8);
        unsigned char colour[3];
        for (int c = 0; c < 3; c++)
            colour[c] = (unsigned char)lround(BONE[c] * shade);
        fill_triangle(r, q, colour);
    }
}

typedef struct {
    unsigned char *data;
    size_t size, cap;
    int failed;
} png_buffer;

static void png_buffer_write(png_structp png, png_bytep bytes, png_size_t n)
{
    png_buffer *b = png_get_io_ptr(png);
    if (b->failed)
        return;
    if (b->size + n > b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 16384;
        while (cap < b->size + n)
            cap *= 2;
        unsigned char *p = realloc(b->data, cap);
        if (!p) {
            b->failed = 1;
            return;
        }
        b->data = p;
        b->cap = cap;
    }
    memcpy(b->data + b->size, bytes, n);
    b->size += n;
}

static void png_buffer_flush(png_structp png) { (void)png; }

/* rgb (size² pixels) as PNG into b; -1 on failure (b->data freed by the caller). */
static int encode_png(const unsigned char *rgb, int size, png_buffer *b)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_set_write_fn(png, b, png_buffer_write, png_buffer_flush);
    png_set_IHDR(png, info, (png_uint_32)size, (png_uint_32)size, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < size; y++)
        png_write_row(png, rgb + 3 * (size_t)y * size);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return b->failed ? -1 : 0;
}

/* Averages SUPERSAMPLE² samples into each pixel. */
static void downsample(const raster *r, unsigned char *out, int size)
{
    for (int y = 0; y < size; y++)
        for (int x = 0; x < size; x++)
            for (int c = 0; c < 3; c++) {
                int sum = 0;
                for (int dy = 0; dy < SUPERSAMPLE; dy++)
                    for (int dx = 0; dx < SUPERSAMPLE; dx++)
                        sum += r->rgb[3 * ((size_t)(y * SUPERSAMPLE + dy) * r->n +
                                           (size_t)(x * SUPERSAMPLE + dx)) + c];
                out[3 * ((size_t)y * size + x) + c] =
                    (unsigned char)(sum / (SUPERSAMPLE * SUPERSAMPLE));
            }
}

int thumbnail_png(const swkdd_mesh *mesh, int size, unsigned char **png, size_t *png_size,
                  swkdd_error *e)
{
    raster r = {.n = size * SUPERSAMPLE};
    size_t samples = (size_t)r.n * r.n;
    r.depth = malloc(samples * sizeof *r.depth);
    r.rgb = malloc(3 * samples);
    unsigned char *small = malloc(3 * (size_t)size * size);
    png_buffer b = {0};
    int rc = -1;
    if (r.depth && r.rgb && small) {
        for (size_t i = 0; i < samples; i++) {
            r.depth[i] = -FLT_MAX;
            memcpy(r.rgb + 3 * i, BACKGROUND, 3);
        }
        raster_frame(&r, swkdd_mesh_vertices(mesh), swkdd_mesh_vertex_count(mesh));
        draw(&r, mesh);
        downsample(&r, small, size);
        rc = encode_png(small, size, &b);
    }
    free(r.depth);
    free(r.rgb);
    free(small);
    if (rc < 0) {
        free(b.data);
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory rendering the thumbnail");
    }
    *png = b.data;
    *png_size = b.size;
    return 0;
}
