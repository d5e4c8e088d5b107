/*
 * fuzz_manifest.c — libFuzzer target: the bulk-job manifest parsers (manifest.csv and
 * manifest.json) on arbitrary bytes; every input is parsed both ways.
 *
 * Properties, beyond no crash / sanitizer report / leak / hang:
 *   - a failure has an error code and a non-empty message;
 *   - a parsed manifest's rows have distinct file names, each found again by
 *     manifest_find (exact path first), and metadata that survives a JSON round trip
 *     through meta_to_json / meta_from_json unchanged.
 */
#include "fuzz_assert.h"

#include <string.h>

#include "manifest.h"

static void fm_check_rows(manifest *m)
{
    for (int i = 0; i < m->count; i++) {
        manifest_row *r = &m->rows[i];
        FUZZ_ASSERT(r->file != NULL, "row %d without a file", i);
        if (!r->file)
            continue;
        FUZZ_ASSERT(manifest_find(m, r->file) == r, "row %d (%.80s) not found by its name", i,
                    r->file);
        json_t *o = json_object();
        int bad = 0;
        meta_to_json(&r->meta, o, 0, &bad);
        skull_meta back;
        swkdd_error e = {0};
        int rc = meta_from_json(o, &back, &e);
        FUZZ_ASSERT(rc == 0, "row %d: its metadata does not read back: %s", i, e.text);
        if (rc == 0) {
            json_t *o2 = json_object();
            meta_to_json(&back, o2, 0, &bad);
            FUZZ_ASSERT(json_equal(o, o2), "row %d: metadata changed in a round trip", i);
            json_decref(o2);
            meta_free(&back);
        }
        json_decref(o);
    }
}

static void fm_parse(const char *text, size_t size, int json)
{
    manifest m;
    swkdd_error e = {0};
    json_limits lim;
    json_limits_init(&lim);
    int rc = json ? manifest_parse_json(text, size, &lim, &m, &e)
                  : manifest_parse_csv(text, size, &m, &e);
    if (rc < 0) {
        FUZZ_ASSERT(e.code != SWKDD_OK && e.text[0], "a failure without a reason");
        FUZZ_ASSERT(m.count == 0 && m.rows == NULL, "a failed parse left rows behind");
        return;
    }
    fm_check_rows(&m);
    manifest_find(&m, "skulls/a.stl");
    manifest_free(&m);
}

int fuzz_manifest(const uint8_t *data, size_t size)
{
    fm_parse((const char *)data, size, 0);
    fm_parse((const char *)data, size, 1);
    return 0;
}

#ifndef FUZZ_REPLAY
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_manifest(data, size);
}
#endif
