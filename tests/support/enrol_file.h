/*
 * enrol_file.h — enrolling one file of data/skulls into a running test daemon
 * (server_harness.h), checked: with its mesh and a label, or as its descriptor alone. Each
 * returns the record's id, or NULL after a failed check.
 */
#ifndef SWKDD_TEST_ENROL_FILE_H
#define SWKDD_TEST_ENROL_FILE_H

#include "check.h"
#include "descriptor_json.h"
#include "server_harness.h"
#include "swkdd.h"

static inline char *enrol_data_file(daemon_t *d, const char *file, const char *label)
{
    char path[600], url[300];
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), file);
    size_t size = 0;
    char *bytes = read_file(path, &size);
    CHECK(bytes != NULL, "read %s", path);
    snprintf(url, sizeof url, "/v1/skulls?label=%s", label);
    http_resp r;
    http_do(d, "POST", url, "application/octet-stream", bytes, bytes ? size : 0, &r);
    json_t *j = resp_json(&r);
    const char *id = json_string_value(json_object_get(j, "id"));
    char *out = id ? strdup(id) : NULL;
    CHECK(r.status == 201 && out, "enrol %s: %ld %.200s", file, r.status, r.body ? r.body : "");
    json_decref(j);
    http_resp_free(&r);
    free(bytes);
    return out;
}

/* A record from the descriptor JSON of a data file alone: no original is stored. */
static inline char *enrol_descriptor_only(daemon_t *d, const char *file)
{
    char path[600];
    snprintf(path, sizeof path, "%s/%s", check_data_dir(), file);
    size_t size = 0;
    char *bytes = read_file(path, &size);
    swkdd_error e = {0};
    swkdd_params p;
    swkdd_params_init(&p);
    swkdd_descriptor *desc = bytes ? swkdd_describe_bytes(bytes, size, swkdd_format_from_name(file),
                                                          NULL, &p, &e)
                                   : NULL;
    json_t *j = desc ? descriptor_to_json(desc, file, "stl", 0) : NULL;
    char *text = j ? json_dumps(j, 0) : NULL;
    http_resp r;
    http_do(d, "POST", "/v1/skulls?label=descriptor_only", "application/json", text,
            text ? strlen(text) : 0, &r);
    json_t *answer = resp_json(&r);
    const char *id = json_string_value(json_object_get(answer, "id"));
    char *out = id ? strdup(id) : NULL;
    CHECK(r.status == 201 && out, "enrol a descriptor: %ld %.200s", r.status, r.body ? r.body : "");
    json_decref(answer);
    http_resp_free(&r);
    free(text);
    json_decref(j);
    swkdd_descriptor_free(desc);
    free(bytes);
    return out;
}

#endif
