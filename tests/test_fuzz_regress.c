/*
 * test_fuzz_regress.c — replays the daemon fuzz targets' saved inputs through the very
 * entry points libFuzzer drives (the fuzz/fuzz_X.c files are compiled in with FUZZ_REPLAY, so
 * a broken property is counted instead of aborting):
 *   tests/corpus/regress-http/<target>/  inputs that once crashed or broke a property
 *                                        (kept forever, see its README);
 *   fuzz/seeds/<name>/                   the seed corpus (every route, every form).
 * Each file must pass every property of its target; a crash fails the test program. The
 * mesh readers' regressions (tests/corpus/regress/) are replayed by test_readers.
 */
#define FUZZ_REPLAY
#include "check.h"

#include <dirent.h>

#include "../fuzz/fuzz_descriptor_json.c"
#include "../fuzz/fuzz_http_request.c"
#include "../fuzz/fuzz_manifest.c"
#include "../fuzz/fuzz_metadata.c"
#include "../fuzz/fuzz_multipart.c"

typedef struct {
    const char *target, *seeds;
    int (*fn)(const uint8_t *data, size_t size);
} fuzz_target;

static const fuzz_target TARGETS[] = {
    {"fuzz_descriptor_json", "descriptor_json", fuzz_descriptor_json},
    {"fuzz_manifest", "manifest", fuzz_manifest},
    {"fuzz_metadata", "metadata", fuzz_metadata},
    {"fuzz_multipart", "multipart", fuzz_multipart},
    {"fuzz_http_request", "http_request", fuzz_http_request},
};

static char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            char *b = realloc(buf, cap *= 2);
            if (!b) {
                free(buf);
                buf = NULL;
            }
            buf = b;
        }
    }
    fclose(f);
    *size = n;
    return buf;
}

/* Replays every regular file of dir; the number replayed. */
static int replay_dir(const fuzz_target *t, const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        if (de->d_name[0] == '.' || !strcmp(de->d_name, "README"))
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        size_t size = 0;
        char *data = slurp(path, &size);
        CHECK(data != NULL, "read %s", path);
        if (!data)
            continue;
        int before = fuzz_failures;
        t->fn((const uint8_t *)data, size);
        CHECK(fuzz_failures == before, "%s: %s breaks a property (see above)", t->target, path);
        free(data);
        n++;
    }
    closedir(d);
    return n;
}

int main(void)
{
    int regressions = 0;
    for (size_t i = 0; i < sizeof TARGETS / sizeof TARGETS[0]; i++) {
        char dir[256];
        snprintf(dir, sizeof dir, "tests/corpus/regress-http/%s", TARGETS[i].target);
        int saved = replay_dir(&TARGETS[i], dir);
        snprintf(dir, sizeof dir, "fuzz/seeds/%s", TARGETS[i].seeds);
        int seeds = replay_dir(&TARGETS[i], dir);
        CHECK(seeds > 0, "%s: no seeds in %s (run from the repo root)", TARGETS[i].target, dir);
        printf("%s: %d saved inputs, %d seeds replayed\n", TARGETS[i].target, saved, seeds);
        regressions += saved;
    }
    CHECK(regressions > 0, "the regression corpus tests/corpus/regress-http is empty");
    fuzz_http_teardown();
    return check_report("test_fuzz_regress");
}
