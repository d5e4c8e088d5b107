/*
 * jobarchive.c — libarchive over an in-memory upload (see jobarchive.h).
 *
 * The uncompressed byte count is enforced while reading, not taken from headers, so a
 * zip bomb stops at the limit instead of filling memory. Only the tar and zip formats
 * and the gzip filter are enabled: the smallest surface that covers what labs send.
 */
#include "jobarchive.h"

#include <archive.h>
#include <archive_entry.h>
#include <stdlib.h>
#include <string.h>
#include <stdio.h>
#include <strings.h>

#include "apperr.h"

#define NAME_MAX_BYTES 1024

typedef struct {
    struct archive *a;
    const archive_limits *limits;
    size_t total;
} walk_state;

int archive_name_safe(const char *name, swkdd_error *e)
{
    size_t n = strlen(name);
    if (!n || n > NAME_MAX_BYTES)
        return app_error_set(e, SWKDD_ERR_PARSE, "archive entry with an empty or overlong name");
    if (name[0] == '/' || (n >= 2 && name[1] == ':'))
        return app_error_set(e, SWKDD_ERR_PARSE, "archive entry \"%.100s\": absolute path", name);
    const unsigned char *p = (const unsigned char *)name;
    for (size_t i = 0; i < n;) {
        unsigned c = p[i];
        if (c < 0x20 || c == 0x7f || c == '\\')
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "archive entry \"%.100s\": control character or backslash", name);
        int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        for (int k = 1; len && k < len; k++)
            if (i + (size_t)k >= n || (p[i + k] & 0xC0) != 0x80)
                len = 0;
        if (!len)
            return app_error_set(e, SWKDD_ERR_PARSE, "archive entry name is not valid UTF-8");
        i += (size_t)len;
    }
    for (const char *s = name; *s;) { /* no "." or ".." component */
        size_t len = strcspn(s, "/");
        if ((len == 1 && s[0] == '.') || (len == 2 && s[0] == '.' && s[1] == '.'))
            return app_error_set(e, SWKDD_ERR_PARSE,
                                 "archive entry \"%.100s\": a \".\" or \"..\" path component", name);
        s += len;
        while (*s == '/')
            s++;
    }
    return 0;
}

static archive_item_kind classify(const char *name)
{
    const char *base = strrchr(name, '/');
    base = base ? base + 1 : name;
    if (!strncmp(name, "__MACOSX/", 9) || !strncmp(base, "._", 2) || !*base)
        return ITEM_IGNORED;
    if (base == name) { /* top level */
        if (!strcmp(name, "manifest.csv"))
            return ITEM_MANIFEST_CSV;
        if (!strcmp(name, "manifest.json"))
            return ITEM_MANIFEST_JSON;
    }
    const char *dot = strrchr(base, '.');
    static const char *ext[] = {".obj", ".ply", ".stl", ".off"};
    for (int i = 0; dot && i < 4; i++)
        if (!strcasecmp(dot, ext[i]))
            return ITEM_MESH;
    return ITEM_IGNORED;
}

/* Reads the rest of the current entry without keeping it, counting it in the total (up
 * to just past the total limit). */
static void skip_rest(walk_state *w)
{
    char buf[65536];
    la_ssize_t n;
    while (w->total <= w->limits->max_total && (n = archive_read_data(w->a, buf, sizeof buf)) > 0)
        w->total += (size_t)n;
}

int archive_item_read(archive_item *item, char **bytes, size_t *size, swkdd_error *e)
{
    walk_state *w = item->reader;
    size_t cap = item->size > 0 && (size_t)item->size <= w->limits->max_entry
                     ? (size_t)item->size + 1 : 65536, len = 0;
    char *buf = malloc(cap);
    if (!buf)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    for (;;) {
        if (len + 65536 + 1 > cap) {
            size_t ncap = cap * 2 < len + 65536 + 1 ? len + 65536 + 1 : cap * 2;
            char *p = realloc(buf, ncap);
            if (!p) {
                free(buf);
                return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
            }
            buf = p;
            cap = ncap;
        }
        la_ssize_t n = archive_read_data(w->a, buf + len, 65536);
        if (n < 0) {
            free(buf);
            return app_error_set(e, SWKDD_ERR_PARSE, "archive entry %.100s: %s", item->name,
                                 archive_error_string(w->a));
        }
        if (n == 0)
            break;
        len += (size_t)n;
        w->total += (size_t)n;
        if (len > w->limits->max_entry && w->total <= w->limits->max_total)
            skip_rest(w); /* an entry over the upload limit may also break the total */
        if (len > w->limits->max_entry || w->total > w->limits->max_total) {
            free(buf);
            if (w->total > w->limits->max_total)
                return app_error_set(e, APP_ERR_TOO_LARGE,
                                     "the archive expands beyond the uncompressed limit of %zu "
                                     "bytes at %.100s (--archive-max-mb %zu)",
                                     w->limits->max_total, item->name, w->limits->max_total >> 20);
            return app_error_set(e, SWKDD_ERR_LIMIT, "%.100s is larger than the upload limit "
                                 "(--max-upload-mb %zu)", item->name, w->limits->max_entry >> 20);
        }
    }
    buf[len] = 0;
    *bytes = buf;
    *size = len;
    return 0;
}

static void format_name(struct archive *a, char out[32])
{
    int f = archive_format(a) & ARCHIVE_FORMAT_BASE_MASK;
    const char *base = f == ARCHIVE_FORMAT_ZIP ? "zip" : f == ARCHIVE_FORMAT_TAR ? "tar" : "archive";
    int gz = archive_filter_count(a) > 1 && archive_filter_code(a, 0) == ARCHIVE_FILTER_GZIP;
    snprintf(out, 32, "%s%s", base, gz ? ".gz" : "");
}

static int walk_entries(walk_state *w, archive_fn fn, void *ctx, char format[32], swkdd_error *e)
{
    struct archive_entry *entry;
    int seq = 0, first = 1, rc;
    while ((rc = archive_read_next_header(w->a, &entry)) == ARCHIVE_OK || rc == ARCHIVE_WARN) {
        if (first && format)
            format_name(w->a, format);
        first = 0;
        const char *raw = archive_entry_pathname_utf8(entry);
        if (!raw)
            raw = archive_entry_pathname(entry);
        if (!raw)
            return app_error_set(e, SWKDD_ERR_PARSE, "archive entry without a name");
        while (raw[0] == '.' && raw[1] == '/') /* "tar c ." writes ./a/b */
            raw += 2;
        if (!*raw && archive_entry_filetype(entry) == AE_IFDIR)
            continue; /* the "./" directory itself */
        if (archive_name_safe(raw, e) < 0)
            return -1;
        if (archive_entry_filetype(entry) == AE_IFDIR)
            continue;
        archive_item it = {classify(raw), raw, -1, -1, w};
        /* a link is refused whatever its name: "d -> /elsewhere" then "d/x.obj" would
         * name a file through it */
        if (archive_entry_filetype(entry) == AE_IFLNK || archive_entry_hardlink(entry))
            return app_error_set(e, SWKDD_ERR_PARSE, "archive entry \"%.100s\" is a link", raw);
        if (archive_entry_filetype(entry) != AE_IFREG) {
            if (it.kind != ITEM_IGNORED)
                return app_error_set(e, SWKDD_ERR_PARSE,
                                     "archive entry \"%.100s\" is a link or special file", raw);
            continue;
        }
        if (archive_entry_size_is_set(entry))
            it.size = archive_entry_size(entry);
        if (it.kind == ITEM_MESH && (size_t)(it.seq = seq++) >= w->limits->max_entries)
            return app_error_set(e, APP_ERR_TOO_LARGE, "the archive has more than %zu meshes "
                                 "(--archive-max-entries %zu)", w->limits->max_entries,
                                 w->limits->max_entries);
        int r = fn(ctx, &it, e);
        if (r)
            return r < 0 ? -1 : 0;
    }
    if (rc != ARCHIVE_EOF)
        return app_error_set(e, first ? SWKDD_ERR_FORMAT : SWKDD_ERR_PARSE,
                             first ? "the upload is not a tar, tar.gz or zip archive (%s)"
                                   : "the archive is corrupt: %s",
                             archive_error_string(w->a) ? archive_error_string(w->a) : "?");
    if (first && format)
        snprintf(format, 32, "empty");
    return 0;
}

int archive_walk(const void *data, size_t size, const archive_limits *limits, archive_fn fn,
                 void *ctx, char format[32], swkdd_error *e)
{
    walk_state w = {archive_read_new(), limits, 0};
    if (!w.a)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    if (format)
        snprintf(format, 32, "unknown");
    archive_read_support_filter_gzip(w.a);
    archive_read_support_format_tar(w.a);
    archive_read_support_format_zip(w.a);
    int rc;
    if (archive_read_open_memory(w.a, data, size) != ARCHIVE_OK)
        rc = app_error_set(e, SWKDD_ERR_FORMAT, "the upload is not a tar, tar.gz or zip archive");
    else
        rc = walk_entries(&w, fn, ctx, format, e);
    archive_read_free(w.a);
    return rc;
}
