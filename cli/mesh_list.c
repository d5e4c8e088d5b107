/*
 * mesh_list.c — collecting mesh file paths (see mesh_list.h).
 */
#include "mesh_list.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "apperr.h"
#include "load.h"
#include "manifest.h"

int mesh_list_is_mesh_name(const char *name)
{
    const char *dot = strrchr(name, '.');
    return dot && (!strcasecmp(dot, ".obj") || !strcasecmp(dot, ".ply") ||
                   !strcasecmp(dot, ".stl") || !strcasecmp(dot, ".off"));
}

static int out_of_memory(swkdd_error *e)
{
    return app_error_set(e, SWKDD_ERR_NOMEM, "out of memory listing the mesh files");
}

int mesh_list_add(mesh_list *l, const char *path, swkdd_error *e)
{
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 64;
        char **p = realloc(l->paths, (size_t)cap * sizeof *p);
        if (!p)
            return out_of_memory(e);
        l->paths = p;
        l->cap = cap;
    }
    char *copy = strdup(path);
    if (!copy)
        return out_of_memory(e);
    l->paths[l->n++] = copy;
    return 0;
}

static int cmp_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void free_names(char **names, int n)
{
    for (int i = 0; i < n; i++)
        free(names[i]);
    free(names);
}

/* The entry names of a folder (no dot files), sorted; -1 with the error. */
static int read_names(const char *dir, char ***out, int *count, swkdd_error *e)
{
    DIR *d = opendir(dir);
    if (!d)
        return app_error_set(e, SWKDD_ERR_USAGE, "%s: cannot read the directory: %s", dir,
                             strerror(errno));
    char **names = NULL;
    int n = 0, cap = 0, rc = 0;
    struct dirent *de;
    while (rc == 0 && (de = readdir(d))) {
        if (de->d_name[0] == '.')
            continue;
        if (n == cap) {
            int grown = cap ? 2 * cap : 32;
            char **p = realloc(names, (size_t)grown * sizeof *p);
            if (!p) {
                rc = out_of_memory(e);
                break;
            }
            names = p;
            cap = grown;
        }
        if (!(names[n] = strdup(de->d_name)))
            rc = out_of_memory(e);
        else
            n++;
    }
    closedir(d);
    if (rc < 0) {
        free_names(names, n);
        return -1;
    }
    if (n)
        qsort(names, (size_t)n, sizeof *names, cmp_names);
    *out = names;
    *count = n;
    return 0;
}

static int add_dir(mesh_list *l, const char *dir, swkdd_error *e)
{
    char **names = NULL;
    int n = 0, rc = read_names(dir, &names, &n, e);
    for (int i = 0; rc == 0 && i < n; i++) {
        char path[4096];
        struct stat st;
        if (snprintf(path, sizeof path, "%s/%s", dir, names[i]) >= (int)sizeof path) {
            rc = app_error_set(e, SWKDD_ERR_USAGE, "%s/%s: path too long", dir, names[i]);
            break;
        }
        if (lstat(path, &st) < 0)
            continue; /* gone since the listing */
        if (S_ISDIR(st.st_mode))
            rc = add_dir(l, path, e);
        else if (mesh_list_is_mesh_name(names[i]) && (S_ISREG(st.st_mode) || S_ISLNK(st.st_mode)))
            rc = mesh_list_add(l, path, e);
        /* a link to a folder (S_ISLNK without a mesh name) is not followed */
    }
    free_names(names, n);
    return rc;
}

int mesh_list_add_arg(mesh_list *l, const char *arg, swkdd_error *e)
{
    struct stat st;
    if (stat(arg, &st) < 0)
        return app_error_set(e, SWKDD_ERR_USAGE, "%s: no such file or directory", arg);
    return S_ISDIR(st.st_mode) ? add_dir(l, arg, e) : mesh_list_add(l, arg, e);
}

/* A manifest row's file relative to the manifest's folder (absolute ones as they are). */
static int add_row_file(mesh_list *l, const char *manifest_file, const char *file,
                        swkdd_error *e)
{
    const char *slash = strrchr(manifest_file, '/');
    if (file[0] == '/' || !slash)
        return mesh_list_add(l, file, e);
    char path[4096];
    if (snprintf(path, sizeof path, "%.*s/%s", (int)(slash - manifest_file), manifest_file,
                 file) >= (int)sizeof path)
        return app_error_set(e, SWKDD_ERR_USAGE, "%s: path too long", file);
    return mesh_list_add(l, path, e);
}

int mesh_list_add_manifest(mesh_list *l, const char *manifest_file, swkdd_error *e)
{
    char *text = NULL;
    size_t size = 0;
    swkdd_error why = {0};
    if (cli_read_file(manifest_file, &text, &size, &why) < 0)
        return app_error_set(e, why.code, "%s: cannot read the manifest: %s", manifest_file,
                             why.text);
    if (!size) {
        free(text);
        return app_error_set(e, SWKDD_ERR_PARSE, "%s: the manifest is empty (a header row "
                             "naming a \"file\" column, then one row per file)", manifest_file);
    }
    manifest m;
    const char *dot = strrchr(manifest_file, '.');
    int rc = dot && !strcasecmp(dot, ".json") ? manifest_parse_json(text, size, NULL, &m, &why)
                                              : manifest_parse_csv(text, size, &m, &why);
    free(text);
    if (rc < 0)
        return app_error_set(e, SWKDD_ERR_PARSE, "%s: %s", manifest_file, why.text);
    for (int i = 0; rc == 0 && i < m.count; i++)
        rc = add_row_file(l, manifest_file, m.rows[i].file, e);
    manifest_free(&m);
    return rc;
}

void mesh_list_sort_unique(mesh_list *l)
{
    if (l->n < 2)
        return;
    qsort(l->paths, (size_t)l->n, sizeof *l->paths, cmp_names);
    int kept = 1;
    for (int i = 1; i < l->n; i++) {
        if (!strcmp(l->paths[i], l->paths[kept - 1]))
            free(l->paths[i]);
        else
            l->paths[kept++] = l->paths[i];
    }
    l->n = kept;
}

void mesh_list_free(mesh_list *l)
{
    for (int i = 0; i < l->n; i++)
        free(l->paths[i]);
    free(l->paths);
    l->paths = NULL;
    l->n = l->cap = 0;
}
