/*
 * read.c — swkdd_mesh_read: detect the format, run its reader under the limits, weld.
 *
 * The readers (read_obj.c, read_ply.c, read_stl.c, read_off.c) only turn bytes into
 * vertex records and triangles; this file owns what is common to all of them: choosing
 * the reader, the "no faces" check, recording the source format and record count, and
 * welding, so that every format comes out the same way.
 */
#include "read_internal.h"

#include <stdlib.h>

typedef int (*reader_fn)(const char *data, size_t size, rd_mesh *m, swkdd_error *error);

static reader_fn reader_for(swkdd_format format)
{
    switch (format) {
    case SWKDD_FORMAT_OBJ: return swkdd_read_obj;
    case SWKDD_FORMAT_PLY: return swkdd_read_ply;
    case SWKDD_FORMAT_STL: return swkdd_read_stl;
    case SWKDD_FORMAT_OFF: return swkdd_read_off;
    case SWKDD_FORMAT_UNKNOWN: break;
    }
    return NULL;
}

static void unknown_format_error(const unsigned char *data, size_t size, swkdd_format hint,
                                 swkdd_error *error)
{
    if (size == 0) {
        swkdd_error_at(error, SWKDD_ERR_FORMAT, 0, 0, "empty input: no mesh data");
        return;
    }
    /* Show the first bytes so that e.g. an HTML error page or a zip is recognisable. */
    char shown[17];
    size_t n = 0;
    for (; n < size && n < 16; n++)
        shown[n] = data[n] >= 0x20 && data[n] < 0x7f ? (char)data[n] : '.';
    shown[n] = '\0';
    swkdd_error_at(error, SWKDD_ERR_FORMAT, 0, 0,
                   "unknown mesh format%s%s%s: not PLY, STL, OFF or OBJ (starts with \"%s\")",
                   hint ? " (the " : "", hint ? swkdd_format_name(hint) : "",
                   hint ? " hint does not fit the content)" : "", shown);
}

/* Geometric growth can leave up to half of an array unused; give it back. */
static void shrink_to_fit(rd_mesh *m)
{
    if (m->cap_v > m->nv && m->nv) {
        double *p = realloc(m->xyz, 3 * m->nv * sizeof *p);
        if (p)
            m->xyz = p, m->cap_v = m->nv;
    }
    if (m->cap_f > m->nf) {
        uint32_t *p = realloc(m->tri, 3 * m->nf * sizeof *p);
        if (p)
            m->tri = p, m->cap_f = m->nf;
    }
}

swkdd_mesh *swkdd_mesh_read(const void *data, size_t size, swkdd_format hint,
                            const swkdd_read_limits *limits, swkdd_error *error)
{
    swkdd_error_clear(error);
    if (!data && size) {
        swkdd_error_set(error, SWKDD_ERR_USAGE, "mesh data is NULL");
        return NULL;
    }
    swkdd_read_limits defaults;
    if (!limits) {
        swkdd_read_limits_init(&defaults);
        limits = &defaults;
    }
    swkdd_format format = swkdd_detect_format_hint(data, size, hint);
    reader_fn reader = reader_for(format);
    if (!reader) {
        unknown_format_error(data, size, hint, error);
        return NULL;
    }
    rd_mesh m;
    rd_mesh_init(&m, limits);
    if (reader(data, size, &m, error) < 0) {
        rd_mesh_free(&m);
        return NULL;
    }
    if (m.nf == 0) {
        swkdd_error_at(error, SWKDD_ERR_MESH, 0, -1, "the %s file has no faces (%zu vertices)",
                       swkdd_format_name(format), m.nv);
        rd_mesh_free(&m);
        return NULL;
    }
    shrink_to_fit(&m);
    size_t records = m.nv;
    swkdd_mesh *mesh = swkdd_mesh_adopt(m.xyz, m.nv, m.tri, m.nf);
    if (!mesh) {
        swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory");
        return NULL;
    }
    mesh->format = format;
    mesh->vertices_read = records;
    if (swkdd_mesh_weld(mesh, error) < 0) {
        swkdd_mesh_free(mesh);
        return NULL;
    }
    return mesh;
}
