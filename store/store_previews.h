/*
 * store_previews.h — the skull_previews cache (schema/005_previews.sql): what the
 * intranet page is shown of an enrolled record, a simplified copy of its mesh (binary
 * PLY) and a thumbnail (PNG), kept once made.
 *
 * The pair is built from the original by server/preview.c; this is only its storage.
 */
#ifndef SWKDD_STORE_PREVIEWS_H
#define SWKDD_STORE_PREVIEWS_H

#include <stddef.h>

#include "store.h"

#define PREVIEW_DEFAULT_FACES 30000 /* an enrolled record's cached preview */

typedef struct {
    char *ply;          /* binary little-endian PLY (malloc'ed) */
    size_t ply_size;
    unsigned char *png; /* THUMBNAIL_SIZE² PNG (malloc'ed); NULL when not asked for */
    size_t png_size;
    size_t vertices, faces;        /* of the preview */
    size_t source_vertices, source_faces; /* of the mesh as read */
} preview;

/* get: 1 found (the blob asked for, malloc'ed), 0 not cached. */
enum { PREVIEW_PLY = 0, PREVIEW_PNG = 1 };
int store_preview_get(store_conn *c, const char *id, int which, void **bytes, size_t *size,
                      swkdd_error *e);
/* Stores the pair for the record id (inside a transaction; nothing when the record is
 * gone or the pair is there already). */
int store_preview_put(store_conn *c, const char *id, const preview *p, swkdd_error *e);

#endif
