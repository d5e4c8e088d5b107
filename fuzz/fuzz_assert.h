/*
 * fuzz_assert.h — the property checks of the daemon's fuzz targets (fuzz_descriptor_json,
 * fuzz_http_request, fuzz_manifest, fuzz_metadata, fuzz_multipart), in two modes:
 *   - as a libFuzzer target, a broken property aborts, so libFuzzer saves the input;
 *   - replayed by tests/test_fuzz_regress.c (FUZZ_REPLAY defined), it is counted in
 *     fuzz_failures and the test reports it, so one bad input does not hide the others.
 * Each target defines `int fuzz_<name>(const uint8_t *data, size_t size)`, and
 * LLVMFuzzerTestOneInput only when FUZZ_REPLAY is not defined.
 */
#ifndef SWKDD_FUZZ_ASSERT_H
#define SWKDD_FUZZ_ASSERT_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef FUZZ_REPLAY
static int fuzz_failures;
#define FUZZ_ASSERT(cond, ...)                                                              \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            fprintf(stderr, "property broken (%s:%d): ", __FILE__, __LINE__);               \
            fprintf(stderr, __VA_ARGS__);                                                   \
            fputc('\n', stderr);                                                            \
            fuzz_failures++;                                                                \
        }                                                                                   \
    } while (0)
#else
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
#define FUZZ_ASSERT(cond, ...)                                                              \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            fprintf(stderr, "property broken (%s:%d): ", __FILE__, __LINE__);               \
            fprintf(stderr, __VA_ARGS__);                                                   \
            fputc('\n', stderr);                                                            \
            abort();                                                                        \
        }                                                                                   \
    } while (0)
#endif

#endif
