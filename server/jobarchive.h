/*
 * jobarchive.h — reading bulk-job archives (tar, tar.gz, zip) from memory with libarchive.
 *
 * Every entry is classified the same way each time the archive is read (at upload and
 * again when the job runs or resumes): a mesh (by extension: .obj .ply .stl .off),
 * the manifest (manifest.csv / manifest.json at the top level), or ignored (other
 * files, directories, macOS resource forks). Mesh entries are numbered in archive order;
 * that number is the job entry's seq. Names are checked before anything else: absolute
 * paths, "..", backslashes, control characters or invalid UTF-8 reject the archive,
 * since such names are what path-traversal attacks are made of.
 */
#ifndef SWKDD_JOBARCHIVE_H
#define SWKDD_JOBARCHIVE_H

#include <stddef.h>

#include "swkdd.h"

typedef enum { ITEM_MESH, ITEM_MANIFEST_CSV, ITEM_MANIFEST_JSON, ITEM_IGNORED } archive_item_kind;

typedef struct {
    archive_item_kind kind;
    const char *name; /* normalised: no leading "./" */
    int seq;          /* mesh entries: 0, 1, 2, ... in archive order; -1 otherwise */
    long long size;   /* declared size, -1 when the archive does not say */
    void *reader;     /* for archive_item_read */
} archive_item;

typedef struct {
    size_t max_entries;   /* mesh entries */
    size_t max_total;     /* uncompressed bytes read, all entries */
    size_t max_entry;     /* uncompressed bytes of one entry */
} archive_limits;

/* Called for each entry; return 0 to go on, 1 to stop early, -1 to fail (error set). */
typedef int (*archive_fn)(void *ctx, archive_item *item, swkdd_error *e);

/* Walks the archive. *format receives "tar", "tar.gz", "zip" ... (may be NULL).
 * Errors: SWKDD_ERR_FORMAT (not an archive), APP_ERR_TOO_LARGE (limits),
 * SWKDD_ERR_PARSE (corrupt, or an unsafe entry name). */
int archive_walk(const void *data, size_t size, const archive_limits *limits, archive_fn fn,
                 void *ctx, char format[32], swkdd_error *e);
/* The current entry's bytes (malloc'ed, NUL-terminated for text). Counts against the
 * limits: an entry longer than max_entry fails with SWKDD_ERR_LIMIT (the entry is
 * unusable, the archive may go on), the archive's total with APP_ERR_TOO_LARGE. */
int archive_item_read(archive_item *item, char **bytes, size_t *size, swkdd_error *e);

/* Whether an entry name is safe (see above); on failure the reason is in e. */
int archive_name_safe(const char *name, swkdd_error *e);

#endif
