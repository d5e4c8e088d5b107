/*
 * check.h — the tiny assertion harness every test program uses.
 *
 * CHECK counts and reports; a test program ends with `return check_report("name")`, which
 * prints "name: N passed, N failed" (the line tests/run.sh adds up) and the exit code.
 */
#ifndef SWKDD_CHECK_H
#define SWKDD_CHECK_H

#include <stdio.h>
#include <stdlib.h>

static int check_passed, check_failed;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (cond) {                                                             \
            check_passed++;                                                     \
        } else {                                                                \
            check_failed++;                                                     \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);     \
            fprintf(stderr, __VA_ARGS__);                                       \
            fputc('\n', stderr);                                                \
        }                                                                       \
    } while (0)

static inline int check_report(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed ? 1 : 0;
}

/* The repo's sample data; tests run from the repo root. */
static inline const char *check_data_dir(void)
{
    const char *d = getenv("SWKDD_DATA");
    return d && *d ? d : "data/skulls";
}

#endif
