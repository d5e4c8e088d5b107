/*
 * mesh_list.h — the mesh files a command works on: named files, folders searched
 * recursively for .obj .ply .stl .off, and a manifest's "file" column.
 *
 * Shared by `swkdd enroll` and `swkdd describe --out`. A folder's entries are taken in
 * byte order of their names, so the list is the same on every machine; a symbolic link
 * to a folder is not followed (a link back up the tree would never end), a symbolic
 * link to a file is. Every failure (a folder that cannot be read, out of memory) is an
 * error with its cause: the list is never silently shorter than the tree.
 */
#ifndef SWKDD_MESH_LIST_H
#define SWKDD_MESH_LIST_H

#include "swkdd.h"

typedef struct {
    char **paths;
    int n, cap;
} mesh_list;

/* 1 when the name ends in .obj .ply .stl or .off (any case). */
int mesh_list_is_mesh_name(const char *name);
/* Appends one path (copied). -1 when out of memory. */
int mesh_list_add(mesh_list *l, const char *path, swkdd_error *e);
/* A file is added as it is; a folder's mesh files recursively. -1 with the error. */
int mesh_list_add_arg(mesh_list *l, const char *arg, swkdd_error *e);
/* The "file" column of a manifest (manifest.csv or manifest.json by its extension);
 * relative paths are taken relative to the manifest's folder. -1 with the error. */
int mesh_list_add_manifest(mesh_list *l, const char *manifest_file, swkdd_error *e);
/* Sorts by byte order and drops repeated paths. */
void mesh_list_sort_unique(mesh_list *l);
void mesh_list_free(mesh_list *l);

#endif
