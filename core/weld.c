/*
 * weld.c — merges vertices with bit-identical coordinates (swkdd_mesh_weld).
 *
 * STL stores every triangle's corners separately and texturing tools split OBJ vertices
 * along UV seams; both make false boundaries that would change the spectrum, so every
 * reader welds. Only exact equality merges (no tolerance: that is a modelling decision,
 * not a reading one); +0.0 and -0.0 count as equal because they are the same point.
 * An open-addressing hash table over the coordinate bits keeps it O(n): 2M vertices take
 * a few tens of milliseconds. The first occurrence keeps its place, so welding an
 * already welded mesh changes nothing.
 */
#include "internal.h"

#include <stdlib.h>
#include <string.h>

#define EMPTY_SLOT UINT32_MAX

static uint64_t coordinate_bits(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b == UINT64_C(0x8000000000000000) ? 0 : b; /* -0.0 is +0.0 */
}

static uint64_t mix64(uint64_t h)
{
    h ^= h >> 33;
    h *= UINT64_C(0xff51afd7ed558ccd);
    h ^= h >> 33;
    h *= UINT64_C(0xc4ceb9fe1a85ec53);
    h ^= h >> 33;
    return h;
}

static uint64_t hash_point(const uint64_t k[3])
{
    return mix64(k[0] ^ mix64(k[1] ^ mix64(k[2] + UINT64_C(0x9e3779b97f4a7c15))));
}

static int same_point(const double *p, const uint64_t k[3])
{
    return coordinate_bits(p[0]) == k[0] && coordinate_bits(p[1]) == k[1] &&
           coordinate_bits(p[2]) == k[2];
}

int swkdd_mesh_weld(swkdd_mesh *mesh, swkdd_error *error)
{
    size_t n = mesh->nv;
    if (n < 2)
        return 0;
    size_t capacity = 16;
    while (capacity < 2 * n)
        capacity <<= 1;
    uint32_t *slots = swkdd_alloc_array(capacity, sizeof *slots);
    uint32_t *remap = swkdd_alloc_array(n, sizeof *remap);
    if (!slots || !remap) {
        free(slots);
        free(remap);
        return swkdd_error_set(error, SWKDD_ERR_NOMEM, "out of memory welding %zu vertices", n);
    }
    memset(slots, 0xff, capacity * sizeof *slots);
    double *xyz = mesh->xyz;
    size_t kept = 0;
    for (size_t i = 0; i < n; i++) {
        const double *p = xyz + 3 * i;
        uint64_t k[3] = {coordinate_bits(p[0]), coordinate_bits(p[1]), coordinate_bits(p[2])};
        size_t h = (size_t)hash_point(k) & (capacity - 1);
        while (slots[h] != EMPTY_SLOT && !same_point(xyz + 3 * (size_t)slots[h], k))
            h = (h + 1) & (capacity - 1);
        if (slots[h] == EMPTY_SLOT) {
            /* kept <= i, so compacting in place never overwrites an unread vertex */
            memmove(xyz + 3 * kept, p, 3 * sizeof *p);
            slots[h] = (uint32_t)kept;
            remap[i] = (uint32_t)kept++;
        } else {
            remap[i] = slots[h];
        }
    }
    free(slots);
    for (size_t j = 0; j < 3 * mesh->nf; j++)
        mesh->tri[j] = remap[mesh->tri[j]];
    free(remap);
    if (kept < n) {
        double *shrunk = realloc(xyz, 3 * kept * sizeof *xyz);
        if (shrunk)
            mesh->xyz = shrunk;
        mesh->nv = kept;
    }
    return 0;
}
