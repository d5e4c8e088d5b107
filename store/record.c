/*
 * record.c — validation and JSON form of skull metadata and records (see record.h).
 *
 * Every way metadata enters the service (query parameters, multipart form, JSON,
 * manifests) ends in meta_set_text or meta_from_json, so the rules are in one place:
 * known keys only, UTF-8 text of bounded length, sex from a closed set, age a number of
 * years, tags a short list of short strings.
 */
#include "record.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "apperr.h"
#include "descriptor_json.h"
#include "json_build.h"

#define TAG_MAX 200

void meta_init(skull_meta *m)
{
    memset(m, 0, sizeof *m);
}

void meta_free(skull_meta *m)
{
    free(m->label);
    free(m->case_number);
    free(m->sex);
    free(m->population);
    free(m->notes);
    json_decref(m->tags);
    meta_init(m);
}

static int dup_field(char **dst, const char *src, swkdd_error *e)
{
    free(*dst);
    *dst = NULL;
    if (src && !(*dst = strdup(src)))
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    return 0;
}

int meta_apply(skull_meta *base, const skull_meta *p, swkdd_error *e)
{
    if (((p->set & META_LABEL) && dup_field(&base->label, p->label, e) < 0) ||
        ((p->set & META_CASE_NUMBER) && dup_field(&base->case_number, p->case_number, e) < 0) ||
        ((p->set & META_SEX) && dup_field(&base->sex, p->sex, e) < 0) ||
        ((p->set & META_POPULATION) && dup_field(&base->population, p->population, e) < 0) ||
        ((p->set & META_NOTES) && dup_field(&base->notes, p->notes, e) < 0))
        return -1;
    if (p->set & META_AGE) {
        base->age = p->age;
        base->has_age = p->has_age;
    }
    if (p->set & META_TAGS) {
        json_decref(base->tags);
        base->tags = p->tags ? json_deep_copy(p->tags) : NULL;
        if (p->tags && !base->tags)
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    }
    base->set |= p->set;
    return 0;
}

int meta_copy(skull_meta *dst, const skull_meta *src, swkdd_error *e)
{
    meta_init(dst);
    if (meta_apply(dst, src, e) < 0) {
        meta_free(dst);
        return -1;
    }
    dst->set = src->set;
    return 0;
}

/* Strict UTF-8 (RFC 3629, as jansson checks it: no overlong forms, no surrogates,
 * nothing above U+10FFFF), or json_string() would refuse the text later. */
/* Well-formed UTF-8 without NUL or other C0 controls except tab and newlines. */
static int text_ok(const char *s, size_t max, const char *key, swkdd_error *e)
{
    size_t n = strlen(s), at = 0;
    if (n > max)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: %zu bytes, at most %zu allowed",
                             key, n, max);
    int rc = text_check(s, n, &at);
    if (rc == -1)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: not valid UTF-8 at byte %zu", key, at);
    if (rc == -2)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: control character 0x%02x at byte %zu",
                             key, (unsigned char)s[at], at);
    return 0;
}

static int set_sex(skull_meta *m, const char *v, swkdd_error *e)
{
    static const char *names[][2] = {{"female", "f"}, {"male", "m"}, {"unknown", "u"}};
    for (int i = 0; i < 3; i++)
        if (!strcasecmp(v, names[i][0]) || !strcasecmp(v, names[i][1]))
            return dup_field(&m->sex, names[i][0], e);
    return app_error_set(e, APP_ERR_BAD_REQUEST,
                         "sex: \"%.40s\" is not one of female, male, unknown", v);
}

static int set_age(skull_meta *m, double age, swkdd_error *e)
{
    if (!isfinite(age) || age < 0 || age > 150)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "age: %g is not a number of years in [0, 150]",
                             age);
    m->age = age;
    m->has_age = 1;
    return 0;
}

/* Appends one tag (trimmed, de-duplicated). */
static int add_tag(skull_meta *m, const char *tag, size_t len, swkdd_error *e)
{
    while (len && isspace((unsigned char)*tag))
        tag++, len--;
    while (len && isspace((unsigned char)tag[len - 1]))
        len--;
    if (!len)
        return 0;
    if (len > TAG_MAX)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "tags: a tag of %zu bytes, at most %d",
                             len, TAG_MAX);
    char *t = strndup(tag, len);
    if (!t)
        return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
    int rc = text_ok(t, TAG_MAX, "tags", e);
    if (rc == 0 && !meta_has_tag(m, t)) {
        if (json_array_size(m->tags) >= META_TAGS_MAX)
            rc = app_error_set(e, APP_ERR_BAD_REQUEST, "tags: more than %d tags", META_TAGS_MAX);
        else if (json_array_append_new(m->tags, json_string(t)) < 0)
            rc = app_error_set(e, SWKDD_ERR_NOMEM, "out of memory (tags)");
    }
    free(t);
    return rc;
}

static char **text_slot(skull_meta *m, const char *key, unsigned *bit, size_t *max)
{
    *max = META_TEXT_MAX;
    if (!strcmp(key, "label")) { *bit = META_LABEL; return &m->label; }
    if (!strcmp(key, "case_number")) { *bit = META_CASE_NUMBER; return &m->case_number; }
    if (!strcmp(key, "population")) { *bit = META_POPULATION; return &m->population; }
    if (!strcmp(key, "notes")) { *bit = META_NOTES; *max = META_NOTES_MAX; return &m->notes; }
    return NULL;
}

int meta_set_text(skull_meta *m, const char *key, const char *v, swkdd_error *e)
{
    unsigned bit = 0;
    size_t max;
    char **slot = text_slot(m, key, &bit, &max);
    if (slot) {
        if (text_ok(v, max, key, e) < 0 || dup_field(slot, *v ? v : NULL, e) < 0)
            return -1;
    } else if (!strcmp(key, "sex")) {
        bit = META_SEX;
        if (*v ? set_sex(m, v, e) < 0 : dup_field(&m->sex, NULL, e) < 0)
            return -1;
    } else if (!strcmp(key, "age")) {
        bit = META_AGE;
        m->has_age = 0;
        if (*v) {
            char *end;
            double a = strtod(v, &end);
            if (end == v || *end)
                return app_error_set(e, APP_ERR_BAD_REQUEST, "age: \"%.40s\" is not a number", v);
            if (set_age(m, a, e) < 0)
                return -1;
        }
    } else if (!strcmp(key, "tags")) {
        bit = META_TAGS;
        json_decref(m->tags);
        if (!(m->tags = json_array()))
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        for (const char *p = v; *p;) {
            size_t len = strcspn(p, ",;");
            if (add_tag(m, p, len, e) < 0)
                return -1;
            p += len + (p[len] != 0);
        }
    } else {
        return 0;
    }
    m->set |= bit;
    return 1;
}

static int json_field(skull_meta *m, const char *key, json_t *v, swkdd_error *e)
{
    unsigned bit = 0;
    size_t max;
    char **slot = text_slot(m, key, &bit, &max);
    if (json_is_null(v)) {
        if (!slot && strcmp(key, "sex") && strcmp(key, "age") && strcmp(key, "tags"))
            return app_error_set(e, APP_ERR_BAD_REQUEST, "metadata: unknown field \"%.60s\"", key);
        return meta_set_text(m, key, "", e) < 0 ? -1 : 0;
    }
    if (!strcmp(key, "age")) {
        if (!json_is_number(v))
            return app_error_set(e, APP_ERR_BAD_REQUEST, "age: must be a number");
        m->set |= META_AGE;
        return set_age(m, json_number_value(v), e);
    }
    if (!strcmp(key, "tags")) {
        if (!json_is_array(v))
            return app_error_set(e, APP_ERR_BAD_REQUEST, "tags: must be an array of strings");
        json_decref(m->tags);
        if (!(m->tags = json_array()))
            return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory");
        m->set |= META_TAGS;
        size_t i;
        json_t *t;
        json_array_foreach(v, i, t) {
            if (!json_is_string(t))
                return app_error_set(e, APP_ERR_BAD_REQUEST, "tags[%zu]: must be a string", i);
            if (strlen(json_string_value(t)) != json_string_length(t))
                return app_error_set(e, APP_ERR_BAD_REQUEST, "tags[%zu]: contains NUL", i);
            if (add_tag(m, json_string_value(t), json_string_length(t), e) < 0)
                return -1;
        }
        return 0;
    }
    if (!slot && strcmp(key, "sex"))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "metadata: unknown field \"%.60s\"", key);
    if (!json_is_string(v))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: must be a string", key);
    if (strlen(json_string_value(v)) != json_string_length(v))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: contains NUL", key);
    return meta_set_text(m, key, json_string_value(v), e) < 0 ? -1 : 0;
}

int meta_from_json(const json_t *obj, skull_meta *out, swkdd_error *e)
{
    meta_init(out);
    if (!json_is_object(obj))
        return app_error_set(e, APP_ERR_BAD_REQUEST, "metadata: must be a JSON object");
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        if (json_field(out, key, v, e) < 0) {
            meta_free(out);
            return -1;
        }
    }
    return 0;
}

int meta_has_tag(const skull_meta *m, const char *tag)
{
    size_t i;
    json_t *t;
    json_array_foreach(m->tags, i, t)
        if (!strcmp(json_string_value(t), tag))
            return 1;
    return 0;
}

char *meta_tags_text(const skull_meta *m)
{
    if (!m->tags || !json_array_size(m->tags))
        return strdup("[]");
    return jb_dumps(m->tags, JSON_COMPACT);
}

static json_t *text_or_null(const char *s)
{
    return s ? json_string(s) : json_null();
}

void meta_to_json(const skull_meta *m, json_t *o, int all, int *bad)
{
    if (all || (m->set & META_LABEL)) jb_set(o, "label", text_or_null(m->label), bad);
    if (all || (m->set & META_CASE_NUMBER))
        jb_set(o, "case_number", text_or_null(m->case_number), bad);
    if (all || (m->set & META_SEX)) jb_set(o, "sex", text_or_null(m->sex), bad);
    if (all || (m->set & META_AGE))
        jb_set(o, "age", m->has_age ? json_real(m->age) : json_null(), bad);
    if (all || (m->set & META_POPULATION))
        jb_set(o, "population", text_or_null(m->population), bad);
    if (all || (m->set & META_NOTES)) jb_set(o, "notes", text_or_null(m->notes), bad);
    if (all || (m->set & META_TAGS))
        jb_set(o, "tags", m->tags ? json_deep_copy(m->tags) : json_array(), bad);
}

void record_free(skull_record *r)
{
    meta_free(&r->meta);
    free(r->source);
    free(r->descriptor_origin);
    free(r->mesh_sha256);
    free(r->mesh_name);
    free(r->mesh_format);
    json_decref(r->stats);
    json_decref(r->params);
    json_decref(r->timings);
    swkdd_descriptor_free(r->descriptor);
    memset(r, 0, sizeof *r);
}

/* The describe --json object, with the stored stats and timings; NULL when out of memory. */
static json_t *descriptor_json(const skull_record *r)
{
    json_t *d = descriptor_to_json(r->descriptor, r->mesh_name, r->mesh_format, 0.0);
    int bad = 0;
    if (d && r->stats)
        jb_set_copy(d, "mesh", r->stats, &bad);
    if (d && r->timings)
        jb_set_copy(d, "timings_ms", r->timings, &bad);
    else if (d)
        json_object_del(d, "timings_ms");
    return jb_done(d, bad);
}

/* The sample count of a record's parameters (0, unknown, when they lack it). */
static int params_samples(const json_t *params)
{
    const json_t *m = json_object_get(params, "samples");
    return json_is_integer(m) && json_integer_value(m) > 0 && json_integer_value(m) <= INT32_MAX
               ? (int)json_integer_value(m) : 0;
}

json_t *warnings_of_row(const json_t *stats, const json_t *params)
{
    return warnings_of_stats(stats, params_samples(params));
}

json_t *record_warnings(const skull_record *r)
{
    return warnings_of_row(r->stats, r->params);
}

unsigned record_warning_bits(const skull_record *r)
{
    return warning_bits_of_stats(r->stats, params_samples(r->params));
}

json_t *record_to_json(const skull_record *r, int with_descriptor)
{
    json_t *o = json_object();
    int bad = 0;
    jb_set(o, "id", json_string(r->id), &bad);
    meta_to_json(&r->meta, o, 1, &bad);
    jb_set(o, "created_at", json_string(r->created_at), &bad);
    jb_set(o, "updated_at", json_string(r->updated_at), &bad);
    jb_set(o, "source", text_or_null(r->source), &bad);
    jb_set(o, "mesh",
                        json_pack("{s:o, s:o, s:o, s:o, s:b, s:O*}",
                                  "sha256", text_or_null(r->mesh_sha256),
                                  "name", text_or_null(r->mesh_name),
                                  "format", text_or_null(r->mesh_format),
                                  "size", r->mesh_sha256 ? json_integer(r->mesh_size) : json_null(),
                                  "has_original", r->has_original,
                                  "stats", r->stats), &bad);
    jb_set(o, "warnings", record_warnings(r), &bad);
    jb_set(o, "descriptor_version", json_integer(r->version), &bad);
    jb_set(o, "descriptor_origin", text_or_null(r->descriptor_origin), &bad);
    if (r->params)
        jb_set_copy(o, "params", r->params, &bad);
    if (r->timings)
        jb_set_copy(o, "timings_ms", r->timings, &bad);
    if (with_descriptor && r->descriptor)
        jb_set(o, "descriptor", descriptor_json(r), &bad);
    return jb_done(o, bad);
}
