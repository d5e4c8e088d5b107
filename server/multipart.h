/*
 * multipart.h — a strict multipart/form-data parser (RFC 7578) over a complete body,
 * and the Content-Type header parser it needs.
 *
 * The parts point into the body (no copies), so a 200 MB mesh upload is not duplicated
 * and binary file parts come back byte for byte. Anything malformed (no closing
 * delimiter, a part without a name, header lines without CRLF, too many parts) is an
 * error with a message, never a guess.
 */
#ifndef SWKDD_MULTIPART_H
#define SWKDD_MULTIPART_H

#include <stddef.h>

#include "swkdd.h"

#define MULTIPART_MAX_PARTS 16
#define MULTIPART_NAME_MAX 256

typedef struct {
    char name[MULTIPART_NAME_MAX];
    char filename[MULTIPART_NAME_MAX]; /* "" when the part is not a file */
    char content_type[128];            /* "" when not given */
    int has_filename;
    const char *data;
    size_t size;
} multipart_part;

/* Parses the whole body; *count parts into parts[MULTIPART_MAX_PARTS]. */
int multipart_parse(const char *body, size_t size, const char *boundary,
                    multipart_part *parts, int *count, swkdd_error *e);
/* The first part with this name, or NULL. */
const multipart_part *multipart_find(const multipart_part *parts, int count, const char *name);

/* Splits "type/subtype; a=b; boundary="x"" into the lower-cased media type and the
 * boundary parameter (may be NULL when not wanted). 0 or -1 when malformed. */
int content_type_parse(const char *header, char *type, size_t type_size, char *boundary,
                       size_t boundary_size);

#endif
