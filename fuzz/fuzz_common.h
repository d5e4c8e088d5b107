/*
 * fuzz_common.h — the body shared by the fuzz_read_*.c libFuzzer targets, which differ
 * only in the format hint (FUZZ_HINT) they pass to swkdd_mesh_read.
 *
 * Properties checked on every input, beyond "no crash, no sanitizer report, no leak":
 *   - a failure has an error code and a NUL-terminated, non-empty message;
 *   - a mesh has faces whose indices are below its vertex count;
 *   - a mesh written as binary PLY reads back bit-identical (doubles are stored raw),
 *     and written in the hinted format reads back without error.
 */
#ifndef SWKDD_FUZZ_COMMON_H
#define SWKDD_FUZZ_COMMON_H

#include "swkdd.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fuzz_check_round_trip(const swkdd_mesh *mesh, swkdd_format format,
                                  swkdd_encoding encoding, int exact)
{
    char *out = NULL;
    size_t out_size = 0;
    swkdd_error error;
    if (swkdd_mesh_write(mesh, format, encoding, &out, &out_size, &error) < 0)
        abort();
    swkdd_mesh *back = swkdd_mesh_read(out, out_size, SWKDD_FORMAT_UNKNOWN, NULL, &error);
    if (!back)
        abort(); /* what we write, we must read */
    if (exact) {
        size_t nv = swkdd_mesh_vertex_count(mesh), nf = swkdd_mesh_face_count(mesh);
        if (swkdd_mesh_vertex_count(back) != nv || swkdd_mesh_face_count(back) != nf ||
            memcmp(swkdd_mesh_vertices(back), swkdd_mesh_vertices(mesh), 3 * nv * sizeof(double)) ||
            memcmp(swkdd_mesh_faces(back), swkdd_mesh_faces(mesh), 3 * nf * sizeof(uint32_t)))
            abort();
    }
    swkdd_mesh_free(back);
    free(out);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    swkdd_read_limits limits;
    swkdd_read_limits_init(&limits);
    limits.max_vertices = 1000000; /* keep the fuzzer's memory in bounds */
    limits.max_faces = 2000000;
    swkdd_error error;
    swkdd_mesh *mesh = swkdd_mesh_read(data, size, FUZZ_HINT, &limits, &error);
    if (!mesh) {
        if (error.code == SWKDD_OK || error.text[0] == '\0' ||
            memchr(error.text, '\0', sizeof error.text) == NULL)
            abort(); /* a failure must say why */
        return 0;
    }
    size_t nv = swkdd_mesh_vertex_count(mesh), nf = swkdd_mesh_face_count(mesh);
    const uint32_t *tri = swkdd_mesh_faces(mesh);
    if (nv == 0 || nf == 0)
        abort();
    for (size_t i = 0; i < 3 * nf; i++)
        if (tri[i] >= nv)
            abort();
    fuzz_check_round_trip(mesh, SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, 1);
    fuzz_check_round_trip(mesh, FUZZ_HINT, SWKDD_ENCODING_ASCII, 0);
    swkdd_mesh_free(mesh);
    return 0;
}

#endif
