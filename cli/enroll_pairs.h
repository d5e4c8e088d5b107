/*
 * enroll_pairs.h — `swkdd enroll --descriptors DIR`: meshes enrolled with the descriptors
 * `swkdd describe --out DIR` made for them (on a cluster), without describing them again
 * except for the random sample of server/enrol_import.h.
 *
 * The descriptor of a mesh is DIR/<its SHA-256>.json. With no files named, the meshes
 * are those the descriptors name ("file"), in the order of their SHA-256.
 */
#ifndef SWKDD_ENROLL_PAIRS_H
#define SWKDD_ENROLL_PAIRS_H

#include "mesh_list.h"
#include "registry.h"

/* DIR/<sha>.json, the descriptor file of the mesh whose SHA-256 is sha, into out. */
void enroll_pairs_path(const char *dir, const char *sha, char *out, size_t size);

/* The meshes DIR's descriptors were made from. -1 with the error. */
int enroll_pairs_list(const char *dir, mesh_list *out, swkdd_error *e);

typedef struct {
    swkdd_descriptor *descriptor; /* owned: free with swkdd_descriptor_free */
    const char *origin;           /* "imported_checked" or "imported_unchecked" */
} enroll_pair;

/* The checked descriptor of one mesh (bytes with SHA-256 sha): read from DIR, checked
 * (enrol_import_read) and, when verify, described again and compared. -1 with the error
 * naming the descriptor file and what is wrong. */
int enroll_pairs_load(const registry *reg, const char *dir, const char *path, const void *bytes,
                      size_t size, const char *sha, int verify, double tolerance,
                      enroll_pair *out, swkdd_error *e);

#endif
