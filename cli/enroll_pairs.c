/*
 * enroll_pairs.c — meshes with the descriptors made for them elsewhere (see
 * enroll_pairs.h).
 */
#include "enroll_pairs.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apperr.h"
#include "enrol_import.h"

/* "<64 hex digits>.json": a descriptor's name; the dot files are temporary ones. */
static int is_descriptor_name(const char *name)
{
    size_t n = strlen(name);
    if (n != 69 || strcmp(name + 64, ".json"))
        return 0;
    for (int i = 0; i < 64; i++)
        if (!strchr("0123456789abcdef", name[i]))
            return 0;
    return 1;
}

int enroll_pairs_list(const char *dir, mesh_list *out, swkdd_error *e)
{
    DIR *d = opendir(dir);
    if (!d)
        return app_error_set(e, SWKDD_ERR_USAGE, "%s: cannot read the directory: %s", dir,
                             strerror(errno));
    mesh_list names = {0};
    struct dirent *de;
    int rc = 0;
    while (rc == 0 && (de = readdir(d)))
        if (is_descriptor_name(de->d_name))
            rc = mesh_list_add(&names, de->d_name, e);
    closedir(d);
    mesh_list_sort_unique(&names);
    for (int i = 0; rc == 0 && i < names.n; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, names.paths[i]);
        json_error_t je;
        json_t *o = json_load_file(path, 0, &je);
        const char *file = json_string_value(json_object_get(o, "file"));
        if (!file)
            rc = app_error_set(e, SWKDD_ERR_PARSE, "%s: %s", path,
                               o ? "names no mesh (\"file\" is missing)" : je.text);
        else
            rc = mesh_list_add(out, file, e);
        json_decref(o);
    }
    mesh_list_free(&names);
    return rc;
}

void enroll_pairs_path(const char *dir, const char *sha, char *out, size_t size)
{
    snprintf(out, size, "%s/%s.json", dir, sha);
}

int enroll_pairs_load(const registry *reg, const char *dir, const char *path, const void *bytes,
                      size_t size, const char *sha, int verify, double tolerance,
                      enroll_pair *out, swkdd_error *e)
{
    char file[4096];
    enroll_pairs_path(dir, sha, file, sizeof file);
    json_error_t je;
    json_t *o = json_load_file(file, 0, &je);
    if (!o) {
        FILE *exists = fopen(file, "rb");
        if (exists)
            fclose(exists);
        return exists ? app_error_set(e, SWKDD_ERR_PARSE, "%s: not JSON: %s", file, je.text)
                      : app_error_set(e, SWKDD_ERR_USAGE, "no descriptor %s for it (describe "
                                      "it with swkdd describe --out %s)", file, dir);
    }
    swkdd_error why = {0};
    swkdd_descriptor *d = enrol_import_read(reg, o, sha, &why);
    json_decref(o);
    if (!d)
        return app_error_set(e, why.code, "%s: %s", file, why.text);
    if (verify && enrol_import_verify(reg, bytes, size, swkdd_format_from_name(path), NULL, d,
                                      tolerance, &why) < 0) {
        swkdd_descriptor_free(d);
        return app_error_set(e, why.code, "its descriptor (sampled) %s", why.text);
    }
    out->descriptor = d;
    out->origin = verify ? "imported_checked" : "imported_unchecked";
    return 0;
}
