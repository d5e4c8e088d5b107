/*
 * detect.c — which mesh format a byte string is, from its content, and format names.
 *
 * The order of the tests matters and is the documented one (SPEC §1):
 *   1. "ply" on the first line: PLY.
 *   2. The binary STL size rule, 84 + 50 * count == size: binary STL, even when the
 *      80-byte header starts with "solid" (many exporters write that).
 *   3. "solid" followed by "facet" or "endsolid" in text: ASCII STL.
 *   4. An OFF keyword ([ST][C][N]OFF) as the first token: OFF.
 *   5. Text whose first statement is an OBJ keyword (v, f, vn, g, #-comments first): OBJ.
 *   6. A binary file with a text-like 80-byte header but the wrong size: binary STL, so
 *      that the reader can say how the triangle count and the size disagree.
 * Only when all of these fail does the caller's hint count, and then only if the bytes
 * could be that format (text for OBJ and headerless OFF, binary or "solid" for STL).
 */
#include "read_internal.h"

#include <string.h>

static const char *skip_bom(const char *p, const char *end)
{
    if (end - p >= 3 && (unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB &&
        (unsigned char)p[2] == 0xBF)
        return p + 3;
    return p;
}

static int is_ply(const char *p, const char *end)
{
    return end - p >= 4 && memcmp(p, "ply", 3) == 0 && (p[3] == '\n' || p[3] == '\r');
}

static uint32_t le32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static int binary_stl_size_matches(const unsigned char *data, size_t size)
{
    if (size < 84)
        return 0;
    uint64_t count = le32(data + 80);
    return (uint64_t)84 + 50 * count == (uint64_t)size;
}

static int is_ascii_stl(const char *data, size_t size)
{
    rd_text t;
    rd_text_init(&t, data, size);
    t.p = skip_bom(t.p, t.end);
    rd_skip_space(&t, 0);
    if (!rd_token_is(&t, "solid") || !rd_looks_like_text((const unsigned char *)t.p,
                                                          (size_t)(t.end - t.p), 1024))
        return 0;
    rd_next_line(&t); /* the rest of the line is the solid's name */
    rd_skip_space(&t, 0);
    return t.p == t.end || rd_token_is(&t, "facet") || rd_token_is(&t, "endsolid");
}

static int is_off(const char *data, size_t size)
{
    rd_text t;
    rd_text_init(&t, data, size);
    t.p = skip_bom(t.p, t.end);
    rd_skip_space(&t, '#');
    return swkdd_off_keyword(t.p, rd_token_length(&t)) != 0;
}

static int is_obj_keyword(const char *p, size_t n)
{
    static const char *const keywords[] = {
        "v", "vt", "vn", "vp", "f", "fo", "g", "o", "s", "usemtl", "mtllib", "l", "p",
        "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole",
        "scrv", "sp", "end", "con", "mg", "bevel", "c_interp", "d_interp", "lod", "maplib",
        "usemap", "shadow_obj", "trace_obj", "ctech", "stech", "call", "csh", NULL};
    for (int i = 0; keywords[i]; i++)
        if (strlen(keywords[i]) == n && memcmp(keywords[i], p, n) == 0)
            return 1;
    return 0;
}

static int is_obj(const char *data, size_t size)
{
    if (!rd_looks_like_text((const unsigned char *)data, size, 4096))
        return 0;
    rd_text t;
    rd_text_init(&t, data, size); /* comment lines are skipped with memchr: cheap */
    t.p = skip_bom(t.p, t.end);
    rd_skip_space(&t, '#');
    size_t n = rd_token_length(&t);
    return n > 0 && is_obj_keyword(t.p, n);
}

/* A broken binary STL: binary content whose 80-byte header is text and NUL padding. */
static int is_binary_stl_like(const unsigned char *data, size_t size)
{
    if (size < 84 || rd_looks_like_text(data, size, 4096))
        return 0;
    size_t texty = 0;
    for (size_t i = 0; i < 80; i++)
        if (data[i] == 0 || (data[i] >= 0x20 && data[i] < 0x7f) || data[i] == '\n' ||
            data[i] == '\r' || data[i] == '\t')
            texty++;
    return texty >= 72;
}

static swkdd_format detect_by_content(const char *data, size_t size)
{
    const unsigned char *bytes = (const unsigned char *)data;
    const char *start = skip_bom(data, data + size);
    if (is_ply(start, data + size))
        return SWKDD_FORMAT_PLY;
    if (binary_stl_size_matches(bytes, size) || is_ascii_stl(data, size))
        return SWKDD_FORMAT_STL;
    if (is_off(data, size))
        return SWKDD_FORMAT_OFF;
    if (is_obj(data, size))
        return SWKDD_FORMAT_OBJ;
    if (is_binary_stl_like(bytes, size))
        return SWKDD_FORMAT_STL;
    return SWKDD_FORMAT_UNKNOWN;
}

swkdd_format swkdd_detect_format_hint(const void *data, size_t size, swkdd_format hint)
{
    if (!data || size == 0)
        return SWKDD_FORMAT_UNKNOWN;
    swkdd_format f = detect_by_content(data, size);
    if (f != SWKDD_FORMAT_UNKNOWN)
        return f;
    int text = rd_looks_like_text(data, size, 4096);
    switch (hint) {
    case SWKDD_FORMAT_OBJ:
    case SWKDD_FORMAT_OFF: /* OFF's keyword line is optional */
        return text ? hint : SWKDD_FORMAT_UNKNOWN;
    case SWKDD_FORMAT_STL:
        return !text && size >= 84 ? hint : SWKDD_FORMAT_UNKNOWN;
    default:
        return SWKDD_FORMAT_UNKNOWN;
    }
}

swkdd_format swkdd_detect_format(const void *data, size_t size)
{
    return swkdd_detect_format_hint(data, size, SWKDD_FORMAT_UNKNOWN);
}

const char *swkdd_format_name(swkdd_format format)
{
    switch (format) {
    case SWKDD_FORMAT_OBJ: return "obj";
    case SWKDD_FORMAT_PLY: return "ply";
    case SWKDD_FORMAT_STL: return "stl";
    case SWKDD_FORMAT_OFF: return "off";
    case SWKDD_FORMAT_UNKNOWN: break;
    }
    return "unknown";
}

swkdd_format swkdd_format_from_name(const char *name)
{
    if (!name)
        return SWKDD_FORMAT_UNKNOWN;
    const char *dot = strrchr(name, '.');
    const char *ext = dot ? dot + 1 : name;
    if (strchr(ext, '/'))
        return SWKDD_FORMAT_UNKNOWN; /* "dir.d/file": the dot was not an extension */
    char lower[8];
    size_t n = strlen(ext);
    if (n >= sizeof lower)
        return SWKDD_FORMAT_UNKNOWN;
    for (size_t i = 0; i <= n; i++)
        lower[i] = (char)(ext[i] >= 'A' && ext[i] <= 'Z' ? ext[i] - 'A' + 'a' : ext[i]);
    for (swkdd_format f = SWKDD_FORMAT_OBJ; f <= SWKDD_FORMAT_OFF; f++)
        if (strcmp(lower, swkdd_format_name(f)) == 0)
            return f;
    return SWKDD_FORMAT_UNKNOWN;
}
