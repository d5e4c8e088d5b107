/*
 * routes_options.c — search options (k, variant, min_similarity, metadata filters) from
 * query parameters or JSON fields, and a stored record's warnings (see routes.h);
 * the search itself is search.c.
 */
#include "routes.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "descriptor_json.h"

const char *const SEARCH_QUERY_KEYS[] = {"k", "variant", "min_similarity", "sex", "tag",
                                         "label_prefix", "population", "case_number",
                                         "age_min", "age_max", "verify", "rank_by", NULL};

void search_options_init(search_options *o)
{
    memset(o, 0, sizeof *o);
    o->k = 10;
    o->variant = SWKDD_VARIANT_DEFAULT;
    index_filter_init(&o->filter);
}

static int set_text(char *dst, size_t size, const char **slot, const char *key, const char *v,
                    swkdd_error *e)
{
    if (strlen(v) >= size)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: longer than %zu bytes", key, size - 1);
    snprintf(dst, size, "%s", v);
    *slot = *v ? dst : NULL;
    return 1;
}

static int number(const char *key, const char *v, double lo, double hi, double *out,
                  swkdd_error *e)
{
    char *end;
    /* decimal only: strtod would also take hex ("0x10"), "inf" and leading spaces */
    double x = v[strspn(v, "+-.0123456789eE")] ? NAN : strtod(v, &end);
    if (isnan(x) || end == v || *end || !isfinite(x) || x < lo || x > hi)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s=%.40s: not a number in [%g, %g]", key,
                             v, lo, hi);
    *out = x;
    return 1;
}

int search_option_text(search_options *o, const char *key, const char *v, int max_k,
                       swkdd_error *e)
{
    double x;
    if (!strcmp(key, "k")) {
        if (number(key, v, 1, max_k, &x, e) < 0 || x != floor(x))
            return app_error_set(e, APP_ERR_BAD_REQUEST, "k=%.40s: not an integer in [1, %d]",
                                 v, max_k);
        o->k = (int)x;
        return 1;
    }
    if (!strcmp(key, "variant")) {
        if (swkdd_variant_from_name(v, &o->variant) < 0)
            return app_error_set(e, APP_ERR_BAD_REQUEST,
                                 "variant=%.40s: not one of spectrum, swkdd, wkdd_cdf, wkdd_svd", v);
        return 1;
    }
    if (!strcmp(key, "min_similarity"))
        return number(key, v, 0, 1, &o->min_similarity, e);
    if (!strcmp(key, "verify")) {
        if (number(key, v, 0, VERIFY_MAX, &x, e) < 0 || x != floor(x))
            return app_error_set(e, APP_ERR_BAD_REQUEST,
                                 "verify=%.40s: not an integer in [0, %d]", v, VERIFY_MAX);
        o->verify = (int)x;
        return 1;
    }
    if (!strcmp(key, "rank_by")) {
        if (strcmp(v, "similarity") && strcmp(v, "verified"))
            return app_error_set(e, APP_ERR_BAD_REQUEST,
                                 "rank_by=%.40s: not one of similarity, verified", v);
        o->rank_verified = !strcmp(v, "verified");
        return 1;
    }
    if (!strcmp(key, "age_min"))
        return number(key, v, 0, 150, &o->filter.age_min, e);
    if (!strcmp(key, "age_max"))
        return number(key, v, 0, 150, &o->filter.age_max, e);
    if (!strcmp(key, "sex")) {
        skull_meta m;
        meta_init(&m);
        int rc = meta_set_text(&m, "sex", v, e);
        if (rc > 0)
            rc = set_text(o->sex, sizeof o->sex, &o->filter.sex, key, m.sex ? m.sex : "", e);
        meta_free(&m);
        return rc;
    }
    if (!strcmp(key, "tag"))
        return set_text(o->tag, sizeof o->tag, &o->filter.tag, key, v, e);
    if (!strcmp(key, "label_prefix"))
        return set_text(o->label_prefix, sizeof o->label_prefix, &o->filter.label_prefix, key, v, e);
    if (!strcmp(key, "population"))
        return set_text(o->population, sizeof o->population, &o->filter.population, key, v, e);
    if (!strcmp(key, "case_number"))
        return set_text(o->case_number, sizeof o->case_number, &o->filter.case_number, key, v, e);
    return 0;
}

int search_option_json(search_options *o, const char *key, const json_t *v, int max_k,
                       swkdd_error *e)
{
    int known = 0;
    for (const char *const *k = SEARCH_QUERY_KEYS; *k && !known; k++)
        known = !strcmp(*k, key);
    if (!known)
        return 0;
    char text[300];
    if (json_is_string(v))
        snprintf(text, sizeof text, "%s", json_string_value(v));
    else if (json_is_integer(v))
        snprintf(text, sizeof text, "%lld", (long long)json_integer_value(v));
    else if (json_is_real(v))
        snprintf(text, sizeof text, "%.17g", json_real_value(v));
    else
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: must be a string or a number", key);
    if (json_is_string(v) && strlen(json_string_value(v)) >= sizeof text)
        return app_error_set(e, APP_ERR_BAD_REQUEST, "%s: too long", key);
    return search_option_text(o, key, text, max_k, e);
}

json_t *stored_record_warnings(server *s, const char *id, swkdd_error *e)
{
    json_t *w = NULL;
    int found = registry_get_warnings(s->reg, id, &w, e);
    return found < 0 ? NULL : found ? w : json_array();
}
