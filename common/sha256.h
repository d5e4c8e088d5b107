/*
 * sha256.h — SHA-256 (FIPS 180-4) of byte buffers: the evidence hash of every mesh, the
 * identity of uploads and backups, and the seeds drawn from job ids.
 *
 * The digest is Nettle's (Debian's libnettle, already a library of the binary through
 * libarchive): it uses the CPU's SHA extensions where there are any, 1.56 GB per CPU-second
 * on this project's VM against 0.26 for the portable code it replaced (bench_enrol_pairs),
 * and it allocates nothing and cannot fail, so neither can these functions.
 * tests/test_storage.c checks them against the FIPS test vectors.
 */
#ifndef SWKDD_SHA256_H
#define SWKDD_SHA256_H

#include <stddef.h>
#include <stdint.h>

#include <nettle/sha2.h>

/* A digest in progress (Nettle's context, by value: no allocation). */
typedef struct {
    struct sha256_ctx impl;
} sha256_state;

void sha256_begin(sha256_state *s);
void sha256_add(sha256_state *s, const void *data, size_t size);
/* The digest of everything added; s must be begun again before reuse. */
void sha256_end(sha256_state *s, unsigned char digest[32]);

/* The digest of one buffer as 64 lower-case hex digits and a NUL. */
void sha256_hex(const void *data, size_t size, char hex[65]);

#endif
