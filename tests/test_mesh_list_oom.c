/*
 * test_mesh_list_oom.c — the mesh file list of enroll and describe --out (cli/mesh_list.c)
 * under allocation failures: each try with its 1st, 2nd, 3rd, ... allocation failing either
 * lists every file of the tree, in order, or fails with an out-of-memory error; never a
 * shorter list reported as whole, never a crash (a failed strdup once went into qsort,
 * a failed realloc once cut the list short in silence). Also: a link back up the tree
 * is not followed. Real folders and files in a scratch folder.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "alloc_faults.h"
#include "apperr.h"
#include "check.h"
#include "mesh_list.h"

static char dir[] = "/tmp/swkdd-test-mesh-list-XXXXXX";

static void touch(const char *rel)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    FILE *f = fopen(path, "w");
    if (f)
        fclose(f);
}

/* 3 folders, 70 mesh files (more than the list's first 64 slots), other files, a loop. */
static int make_tree(char expected[][64], int *n)
{
    char path[512];
    static const char *const subs[] = {"a", "a/deep", "b"};
    for (int i = 0; i < 3; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, subs[i]);
        if (mkdir(path, 0755) < 0)
            return -1;
    }
    snprintf(path, sizeof path, "%s/a/deep/up", dir);
    if (symlink("../..", path) < 0)
        return -1;
    touch("notes.txt");
    touch("b/readme.md");
    *n = 0;
    for (int i = 0; i < 70; i++) {
        char rel[64];
        snprintf(rel, sizeof rel, "%s/skull_%02d.%s", subs[i % 3], i, i % 2 ? "obj" : "PLY");
        touch(rel);
        snprintf(expected[(*n)++], 64, "%s", rel);
    }
    return 0;
}

static int cmp_rel(const void *a, const void *b) { return strcmp(a, b); }

static int same_list(const mesh_list *l, char expected[][64], int n)
{
    if (l->n != n)
        return 0;
    size_t skip = strlen(dir) + 1;
    for (int i = 0; i < n; i++)
        if (strncmp(l->paths[i], dir, skip - 1) || strcmp(l->paths[i] + skip, expected[i]))
            return 0;
    return 1;
}

int main(void)
{
    static char expected[80][64];
    int n = 0;
    if (!mkdtemp(dir) || make_tree(expected, &n) < 0) {
        perror("scratch tree");
        return 1;
    }
    qsort(expected, (size_t)n, sizeof expected[0], cmp_rel);
    mesh_list l = {0};
    swkdd_error e = {0};
    CHECK(mesh_list_add_arg(&l, dir, &e) == 0, "%s", e.text);
    mesh_list_sort_unique(&l);
    CHECK(same_list(&l, expected, n), "%d files listed, %d expected (the loop not followed)", l.n, n);
    mesh_list_free(&l);
    int whole = 0, failed = 0, wrong = 0;
    long at = 1;
    for (;; at++) {
        alloc_faults_arm(at);
        memset(&e, 0, sizeof e);
        int rc = mesh_list_add_arg(&l, dir, &e);
        int reached = alloc_faults_reached(at);
        alloc_faults_arm(0);
        if (rc == 0) {
            mesh_list_sort_unique(&l);
            whole += same_list(&l, expected, n);
            wrong += !same_list(&l, expected, n);
        } else {
            failed++;
            wrong += e.code != SWKDD_ERR_NOMEM;
        }
        mesh_list_free(&l);
        if (!reached)
            break;
    }
    CHECK(wrong == 0, "%d tries gave a short list or another error", wrong);
    CHECK(failed == at - 1, "every failed allocation failed the listing (%d of %ld)", failed, at - 1);
    CHECK(whole >= 1, "the try past the last allocation lists everything");
    printf("swept %ld allocations\n", at - 1);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return check_report("test_mesh_list_oom");
}
