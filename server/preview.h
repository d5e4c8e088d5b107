/*
 * preview.h — what the intranet page is shown of a mesh: a simplified copy (binary PLY,
 * at most a few tens of thousands of faces, for three.js) and a thumbnail (PNG, a
 * software z-buffer render of that copy), never the original, which may be 256 MB.
 *
 * preview.c builds both from mesh bytes with core's cleaning and swkdd_mesh_simplify;
 * thumbnail.c renders; store/store_previews.c keeps an enrolled record's pair in the
 * skull_previews table (schema/005_previews.sql), made once, on the first request.
 */
#ifndef SWKDD_PREVIEW_H
#define SWKDD_PREVIEW_H

#include <stddef.h>

#include "store_previews.h"
#include "swkdd.h"

#define PREVIEW_MIN_FACES 100
#define PREVIEW_MAX_FACES 60000
#define THUMBNAIL_SIZE 160          /* pixels, square */

/* Reads, cleans (every component kept: the page shows the whole scan) and simplifies the
 * mesh to at most max_faces triangles; with_png also renders the thumbnail. */
int preview_build(const void *data, size_t size, swkdd_format hint,
                  const swkdd_read_limits *limits, size_t max_faces, int with_png,
                  preview *out, swkdd_error *e);
void preview_free(preview *p);

/* thumbnail.c: renders the mesh into a size×size PNG (flat-shaded, lit from the viewer,
 * seen along its bounding box's shortest axis); *png malloc'ed. */
int thumbnail_png(const swkdd_mesh *mesh, int size, unsigned char **png, size_t *png_size,
                  swkdd_error *e);

#endif
