/*
 * preview.c — a mesh's preview for the intranet page (see preview.h): read, clean,
 * simplify with core's quadric collapse, write binary PLY, render the thumbnail.
 *
 * Every component is kept (the descriptor uses the largest, but an examiner looking at a
 * scan wants to see all of it, fragments included). A mesh already under the face
 * budget is not simplified, so a small query is shown exactly as it was sent.
 */
#include "preview.h"

#include <stdlib.h>
#include <string.h>

void preview_free(preview *p)
{
    free(p->ply);
    free(p->png);
    memset(p, 0, sizeof *p);
}

int preview_build(const void *data, size_t size, swkdd_format hint,
                  const swkdd_read_limits *limits, size_t max_faces, int with_png,
                  preview *out, swkdd_error *e)
{
    memset(out, 0, sizeof *out);
    swkdd_mesh *m = swkdd_mesh_read(data, size, hint, limits, e);
    if (!m)
        return -1;
    out->source_vertices = swkdd_mesh_vertex_count(m);
    out->source_faces = swkdd_mesh_face_count(m);
    swkdd_mesh_stats stats;
    int rc = swkdd_mesh_clean(m, SWKDD_COMPONENTS_ALL, &stats, e);
    if (rc == 0 && swkdd_mesh_face_count(m) > max_faces)
        rc = swkdd_mesh_simplify(m, max_faces, e);
    if (rc == 0)
        rc = swkdd_mesh_write(m, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, &out->ply,
                              &out->ply_size, e);
    if (rc == 0 && with_png)
        rc = thumbnail_png(m, THUMBNAIL_SIZE, &out->png, &out->png_size, e);
    out->vertices = swkdd_mesh_vertex_count(m);
    out->faces = swkdd_mesh_face_count(m);
    swkdd_mesh_free(m);
    if (rc < 0)
        preview_free(out);
    return rc;
}
