/*
 * archive_builder.h — build tar.gz / zip archives in memory for the bulk-job tests
 * (libarchive's writer), including entries a well-behaved tool would never write.
 */
#ifndef SWKDD_ARCHIVE_BUILDER_H
#define SWKDD_ARCHIVE_BUILDER_H

#include <archive.h>
#include <archive_entry.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    const void *data;
    size_t size;
    int symlink; /* a symbolic link to data (as text) instead of a file */
} arc_entry;

typedef struct {
    char *buf;
    size_t len, cap;
} arc_out;

static inline la_ssize_t arc_write(struct archive *a, void *ctx, const void *p, size_t n)
{
    (void)a;
    arc_out *o = ctx;
    if (o->len + n > o->cap) {
        size_t cap = (o->cap ? o->cap * 2 : 65536) + n;
        char *b = realloc(o->buf, cap);
        if (!b)
            return -1;
        o->buf = b;
        o->cap = cap;
    }
    memcpy(o->buf + o->len, p, n);
    o->len += n;
    return (la_ssize_t)n;
}

/* zip = 0: tar.gz (pax), 1: zip. Returns the malloc'ed archive or NULL. */
static inline char *arc_build(const arc_entry *en, int n, int zip, size_t *size)
{
    arc_out o = {0};
    struct archive *a = archive_write_new();
    if (zip) {
        archive_write_set_format_zip(a);
    } else {
        archive_write_set_format_pax_restricted(a);
        archive_write_add_filter_gzip(a);
    }
    archive_write_set_bytes_in_last_block(a, 1);
    archive_write_open(a, &o, NULL, arc_write, NULL);
    for (int i = 0; i < n; i++) {
        struct archive_entry *e = archive_entry_new();
        archive_entry_set_pathname(e, en[i].name);
        archive_entry_set_perm(e, 0644);
        if (en[i].symlink) {
            archive_entry_set_filetype(e, AE_IFLNK);
            archive_entry_set_symlink(e, (const char *)en[i].data);
            archive_entry_set_size(e, 0);
            archive_write_header(a, e);
        } else {
            archive_entry_set_filetype(e, AE_IFREG);
            archive_entry_set_size(e, (la_int64_t)en[i].size);
            archive_write_header(a, e);
            archive_write_data(a, en[i].data, en[i].size);
        }
        archive_entry_free(e);
    }
    archive_write_close(a);
    archive_write_free(a);
    *size = o.len;
    return o.buf;
}

#endif
