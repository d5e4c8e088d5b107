/*
 * enrol_file.h — enrolling one file of data/skulls into a running test daemon
 * (server_harness.h) with a label, checked: the record's id, or NULL after a failed check.
 */
#ifndef SWKDD_TEST_ENROL_FILE_H
#define SWKDD_TEST_ENROL_FILE_H

#include "check.h"
#include "server_harness.h"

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

#endif
