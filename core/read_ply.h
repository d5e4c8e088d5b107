/*
 * read_ply.h — the parsed PLY header that read_ply.c (header) hands to read_ply_body.c
 * (the element walkers). Private to those two files.
 */
#ifndef SWKDD_READ_PLY_H
#define SWKDD_READ_PLY_H

#include "read_internal.h"

#define PLY_MAX_ELEMENTS 32
#define PLY_MAX_PROPERTIES 128

typedef enum {
    PLY_NONE = 0, PLY_INT8, PLY_UINT8, PLY_INT16, PLY_UINT16, PLY_INT32, PLY_UINT32,
    PLY_INT64, PLY_UINT64, PLY_FLOAT32, PLY_FLOAT64
} ply_type;

/* Bytes of a value in binary PLY. */
static inline size_t ply_type_size(ply_type t)
{
    static const unsigned char size[] = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
    return size[t];
}

static inline int ply_is_integer_type(ply_type t) { return t >= PLY_INT8 && t <= PLY_UINT64; }

typedef struct {
    const char *name;
    size_t name_length;
    ply_type type;       /* the scalar, or the items of a list */
    ply_type count_type; /* PLY_NONE for a scalar */
} ply_property;

typedef struct {
    const char *name;
    size_t name_length;
    unsigned long long count;
    long line; /* of its header line, for messages */
    ply_property props[PLY_MAX_PROPERTIES];
    int nprops;
    size_t fixed_size; /* binary bytes of a record, 0 when it has lists */
    size_t min_bytes;  /* least bytes a record can take in the file's encoding */
} ply_element;

enum { PLY_ASCII, PLY_LITTLE, PLY_BIG };

typedef struct {
    int encoding; /* -1 until the format line */
    ply_element elements[PLY_MAX_ELEMENTS];
    int nelements;
    int vertex, face;    /* element indices, -1 if absent */
    int x, y, z, indices; /* property indices in those elements */
} ply_header;

/* Walks the body (t just past end_header) in file order, filling m. */
int swkdd_ply_read_body(rd_text *t, const ply_header *h, rd_mesh *m, swkdd_error *error);

#endif
