/*
 * rescan_copies.h — the bench's re-scanned copies (the `rescan` perturbation of
 * bench_accuracy): the meshes bench/rescan.py writes (screened Poisson reconstructions of
 * noisy samples of each skull), found through the index.tsv of its output directory.
 * Header-only, for bench_accuracy alone.
 */
#ifndef SWKDD_RESCAN_COPIES_H
#define SWKDD_RESCAN_COPIES_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "load.h"
#include "swkdd.h"

enum { RESCAN_SEEDS = 2 }; /* bench/rescan.py's default --seeds */

/* The path of `source`'s re-scan number `seed` (1-based) in dir's index.tsv, in path
 * (size bytes); -1 when the index or the row is missing. */
static inline int rescan_path(const char *dir, const char *source, int seed, char *path,
                              size_t size)
{
    char index[4096], line[2048];
    snprintf(index, sizeof index, "%s/index.tsv", dir);
    FILE *f = fopen(index, "r");
    int found = -1;
    while (f && found < 0 && fgets(line, sizeof line, f)) {
        char *file = strtok(line, "\t\n"), *s = strtok(NULL, "\t\n"), *p = strtok(NULL, "\t\n");
        if (file && s && p && !strcmp(file, source) && atoi(s) == seed &&
            snprintf(path, size, "%s/%s", dir, p) < (int)size)
            found = 0;
    }
    if (f)
        fclose(f);
    return found;
}

/* The re-scan read back; NULL (with a message in e) when it is missing or unreadable. */
static inline swkdd_mesh *rescan_copy(const char *dir, const char *source, int seed,
                                      swkdd_error *e)
{
    char path[4096], *data = NULL;
    size_t size = 0;
    if (rescan_path(dir, source, seed, path, sizeof path) < 0) {
        snprintf(e->text, sizeof e->text, "%s/index.tsv: no re-scan %d of %s (run bench/rescan.py)",
                 dir, seed, source);
        return NULL;
    }
    swkdd_mesh *m = NULL;
    if (cli_read_file(path, &data, &size, e) == 0)
        m = swkdd_mesh_read(data, size, SWKDD_FORMAT_PLY, NULL, e);
    free(data);
    return m;
}

#endif
