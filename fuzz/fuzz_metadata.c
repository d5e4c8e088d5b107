/*
 * fuzz_metadata.c — libFuzzer target: the metadata JSON of skull records (the body of
 * PATCH /v1/skulls/{id}, a form's "metadata" part, a descriptor's "metadata" field) and
 * the JSON limits scan in front of it.
 *
 * The input is parsed with json_load_limited under small limits (depth 6, strings of
 * 300 bytes) and under the defaults. Properties, beyond no crash / report / leak / hang:
 *   - the scan is sound: what it lets through and jansson parses has no deeper nesting
 *     and no longer string than the limits;
 *   - meta_from_json fails with a reason, or gives metadata whose JSON form reads back
 *     to the same metadata (so a PATCH answer can be sent back as a PATCH);
 *   - applying it as a patch over a full record keeps every field it does not set.
 * Also "key=value" inputs go through meta_set_text (query parameters, CSV cells).
 */
#include "fuzz_assert.h"

#include <string.h>

#include "json_limits.h"
#include "record.h"

/* Depth (top level = 1) and longest string (keys too) of a parsed value. */
static void fd_measure(const json_t *v, int depth, int *max_depth, size_t *max_string)
{
    if (depth > *max_depth && (json_is_object(v) || json_is_array(v)))
        *max_depth = depth;
    if (json_is_string(v) && json_string_length(v) > *max_string)
        *max_string = json_string_length(v);
    const char *k;
    json_t *x;
    size_t i;
    if (json_is_object(v))
        json_object_foreach((json_t *)v, k, x) {
            if (strlen(k) > *max_string)
                *max_string = strlen(k);
            fd_measure(x, depth + 1, max_depth, max_string);
        }
    if (json_is_array(v))
        json_array_foreach(v, i, x)
            fd_measure(x, depth + 1, max_depth, max_string);
}

static void fd_check_meta(const json_t *obj)
{
    skull_meta m;
    swkdd_error e = {0};
    if (meta_from_json(obj, &m, &e) < 0) {
        FUZZ_ASSERT(e.code != SWKDD_OK && e.text[0], "metadata refused without a reason");
        return;
    }
    json_t *o = json_object();
    int bad = 0;
    meta_to_json(&m, o, 0, &bad);
    skull_meta back;
    int rc = meta_from_json(o, &back, &e);
    FUZZ_ASSERT(rc == 0, "metadata does not read back: %s", e.text);
    if (rc == 0) {
        json_t *o2 = json_object();
        meta_to_json(&back, o2, 0, &bad);
        FUZZ_ASSERT(json_equal(o, o2) && back.set == m.set, "metadata changed in a round trip");
        json_decref(o2);
        meta_free(&back);
    }
    /* as a patch over a record with every field set */
    skull_meta base;
    meta_init(&base);
    const char *full = "{\"label\":\"L\",\"case_number\":\"C\",\"sex\":\"f\",\"age\":40,"
                       "\"population\":\"P\",\"notes\":\"N\",\"tags\":[\"t\"]}";
    json_t *fj = json_loads(full, 0, NULL);
    meta_from_json(fj, &base, &e);
    json_decref(fj);
    if (meta_apply(&base, &m, &e) == 0) {
        FUZZ_ASSERT(base.set == META_ALL, "a patch unset fields");
        if (!(m.set & META_LABEL))
            FUZZ_ASSERT(base.label && !strcmp(base.label, "L"), "a patch changed the label");
        if (!(m.set & META_TAGS))
            FUZZ_ASSERT(meta_has_tag(&base, "t"), "a patch changed the tags");
    }
    meta_free(&base);
    json_decref(o);
    meta_free(&m);
}

static void fd_key_value(const char *data, size_t size)
{
    const char *eq = memchr(data, '=', size);
    if (!eq || memchr(data, 0, size))
        return;
    char *key = strndup(data, (size_t)(eq - data));
    char *value = strndup(eq + 1, size - (size_t)(eq - data) - 1);
    skull_meta m;
    meta_init(&m);
    swkdd_error e = {0};
    int rc = meta_set_text(&m, key, value, &e);
    FUZZ_ASSERT(rc >= -1 && rc <= 1, "meta_set_text returned %d", rc);
    if (rc < 0)
        FUZZ_ASSERT(e.code != SWKDD_OK && e.text[0], "a refused value without a reason");
    meta_free(&m);
    free(key);
    free(value);
}

int fuzz_metadata(const uint8_t *data, size_t size)
{
    const char *text = (const char *)data;
    json_limits small = {6, 300};
    swkdd_error e = {0};
    json_t *j = json_load_limited(text, size, &small, "the body", SWKDD_ERR_PARSE, &e);
    if (j) {
        int depth = 0;
        size_t longest = 0;
        fd_measure(j, 1, &depth, &longest);
        FUZZ_ASSERT(depth <= small.max_depth, "depth %d passed the scan", depth);
        FUZZ_ASSERT(longest <= small.max_string, "a string of %zu bytes passed the scan", longest);
        json_decref(j);
    } else {
        FUZZ_ASSERT(e.text[0], "a refused body without a reason");
    }
    j = json_load_limited(text, size, NULL, "the body", SWKDD_ERR_PARSE, &e);
    if (j)
        fd_check_meta(j);
    json_decref(j);
    fd_key_value(text, size);
    return 0;
}

#ifndef FUZZ_REPLAY
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_metadata(data, size);
}
#endif
