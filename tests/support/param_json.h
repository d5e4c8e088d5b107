/*
 * param_json.h — how a descriptor's JSON carries one of its named parameters (holes,
 * fairing, ...), checked the same way for each: the JSON names the value, reads back with
 * it, refuses an unknown value naming `params.KEY`, and a file without the key (written
 * before the parameter existed, at an older format if one is given) reads back as the
 * value older builds computed, at this build's format (with the lumped spectrum, the one an
 * older format's file can carry into format 7). The values are compared by their
 * names, as the JSON writes them (params_to_json), so one helper serves every parameter.
 */
#ifndef SWKDD_PARAM_JSON_H
#define SWKDD_PARAM_JSON_H

#include <string.h>

#include "check.h"
#include "descriptor_json.h"
#include "meshgen.h"

/* The value of params.key in d's JSON, copied into out (size n); "" when there is none. */
static inline const char *param_json_value(const swkdd_descriptor *d, const char *key, char *out,
                                           size_t n)
{
    json_t *j = d ? descriptor_to_json(d, "s.obj", "obj", 0) : NULL;
    const char *v = json_string_value(json_object_get(json_object_get(j, "params"), key));
    snprintf(out, n, "%s", v ? v : "");
    json_decref(j);
    return out;
}

/* An icosphere described with the defaults (samples 500) says key = want; a file saying
 * key = bad is refused; one without key (and, old_version > 0, saying that format)
 * reads as key = absent_as. */
static inline void param_json_check(const char *key, const char *want, const char *bad,
                                    int old_version, const char *absent_as)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.samples = 500;
    if (old_version > 0) /* an older format's mixed spectrum does not read (format 7) */
        p.spectrum_mass = SWKDD_SPECTRUM_MASS_LUMPED;
    swkdd_error e = {0};
    swkdd_mesh *m = meshgen_icosphere(3);
    swkdd_descriptor *d = swkdd_describe(m, &p, &e);
    char got[64], where[80];
    snprintf(where, sizeof where, "params.%s", key);
    CHECK(!strcmp(param_json_value(d, key, got, sizeof got), want), "the JSON names %s: %s",
          key, got);
    json_t *j = d ? descriptor_to_json(d, "s.obj", "obj", 0) : NULL;
    json_t *params = json_object_get(j, "params");
    swkdd_descriptor *back = j ? descriptor_from_json(j, &e) : NULL;
    CHECK(back && !strcmp(param_json_value(back, key, got, sizeof got), want),
          "and reads it back: %s", got);
    swkdd_descriptor_free(back);
    json_object_set_new(params, key, json_string(bad));
    back = descriptor_from_json(j, &e);
    CHECK(!back && strstr(e.text, where), "an unknown %s refused: %s", key, e.text);
    json_object_del(params, key);
    if (old_version > 0)
        json_object_set_new(params, "version", json_integer(old_version));
    back = descriptor_from_json(j, &e);
    CHECK(back && !strcmp(param_json_value(back, key, got, sizeof got), absent_as) &&
              swkdd_descriptor_version(back) == SWKDD_FORMAT_VERSION,
          "a file without %s (format %d) reads as %s, this format: %s (%s)", key,
          old_version > 0 ? old_version : SWKDD_FORMAT_VERSION, absent_as, got, e.text);
    swkdd_descriptor_free(back);
    json_decref(j);
    swkdd_descriptor_free(d);
    swkdd_mesh_free(m);
}

#endif
