/*
 * fuzz_multipart.c — libFuzzer target: the Content-Type parser and the
 * multipart/form-data parser. The first line of the input is the Content-Type header
 * value, the rest the body.
 *
 * Properties, beyond no crash / sanitizer report / leak / hang:
 *   - content_type_parse gives a lower-case type containing '/';
 *   - a failure has an error code and a non-empty message;
 *   - parts lie inside the body, in order and without overlap, at most
 *     MULTIPART_MAX_PARTS of them, each with a name; multipart_find finds the first
 *     part of each name.
 */
#include "fuzz_assert.h"

#include <ctype.h>
#include <string.h>

#include "multipart.h"

int fuzz_multipart(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data, *end = text + size;
    const char *nl = memchr(text, '\n', size);
    size_t hlen = nl ? (size_t)(nl - text) : size;
    char header[512];
    if (hlen >= sizeof header || memchr(text, 0, hlen))
        return 0;
    memcpy(header, text, hlen);
    header[hlen] = 0;
    const char *body = nl ? nl + 1 : end;
    size_t body_size = (size_t)(end - body);
    char type[128], boundary[128];
    if (content_type_parse(header, type, sizeof type, boundary, sizeof boundary) < 0)
        return 0;
    FUZZ_ASSERT(strchr(type, '/') != NULL, "type without '/': %s", type);
    for (const char *c = type; *c; c++)
        FUZZ_ASSERT(!isupper((unsigned char)*c), "type not lower-cased: %s", type);
    multipart_part parts[MULTIPART_MAX_PARTS];
    int n = -1;
    swkdd_error e = {0};
    if (multipart_parse(body, body_size, boundary, parts, &n, &e) < 0) {
        FUZZ_ASSERT(e.code != SWKDD_OK && e.text[0], "a failure without a reason");
        return 0;
    }
    FUZZ_ASSERT(n >= 1 && n <= MULTIPART_MAX_PARTS, "%d parts", n);
    const char *prev_end = body;
    for (int i = 0; i < n; i++) {
        const multipart_part *p = &parts[i];
        FUZZ_ASSERT(p->data >= prev_end && p->data + p->size <= end,
                    "part %d lies outside the body or overlaps the previous one", i);
        FUZZ_ASSERT(p->name[0] && memchr(p->name, 0, sizeof p->name), "part %d: name", i);
        FUZZ_ASSERT(memchr(p->filename, 0, sizeof p->filename), "part %d: filename", i);
        const multipart_part *f = multipart_find(parts, n, p->name);
        FUZZ_ASSERT(f && f <= p && !strcmp(f->name, p->name), "part %d not found by name", i);
        prev_end = p->data + p->size;
    }
    return 0;
}

#ifndef FUZZ_REPLAY
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_multipart(data, size);
}
#endif
