/*
 * sha256.h — SHA-256 (FIPS 180-4) of a byte buffer, for the evidence hash of uploads.
 *
 * Our own small implementation so that the daemon needs no crypto library for it; tests
 * check it against the FIPS test vectors.
 */
#ifndef SWKDD_SHA256_H
#define SWKDD_SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint32_t state[8];
    uint64_t length;     /* bytes hashed so far */
    unsigned char buffer[64];
    size_t fill;         /* bytes waiting in buffer */
} sha256_ctx;

void sha256_init(sha256_ctx *c);
void sha256_update(sha256_ctx *c, const void *data, size_t size);
void sha256_final(sha256_ctx *c, unsigned char digest[32]);

/* The digest of one buffer as 64 lower-case hex digits and a NUL. */
void sha256_hex(const void *data, size_t size, char hex[65]);

#endif
