/*
 * check.h — the tiny assertion harness every test program uses.
 *
 * CHECK counts and reports; a test program ends with `return check_report("name")`, which
 * prints "name: N passed, N failed, N skipped" (the line tests/run.sh adds up) and the exit
 * code. A part that cannot run here calls check_skip, which prints "skip: NAME: reason":
 * tests/run.sh lists those, and in CI fails on one that tests/expected-skips.txt does not
 * expect.
 */
#ifndef SWKDD_CHECK_H
#define SWKDD_CHECK_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

static int check_passed, check_failed, check_skipped;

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

/* what: a stable name for the part skipped ("test_hostile.half_open"), as
 * tests/expected-skips.txt names it; the reason follows. */
static inline void check_skip(const char *what, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static inline void check_skip(const char *what, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    printf("skip: %s: ", what);
    vprintf(fmt, ap);
    putchar('\n');
    va_end(ap);
    fflush(stdout);
    check_skipped++;
}

static inline int check_report(const char *name)
{
    printf("%s: %d passed, %d failed, %d skipped\n", name, check_passed, check_failed,
           check_skipped);
    return check_failed ? 1 : 0;
}

/* The repo's sample data; tests run from the repo root. */
static inline const char *check_data_dir(void)
{
    const char *d = getenv("SWKDD_DATA");
    return d && *d ? d : "data/skulls";
}

#endif
