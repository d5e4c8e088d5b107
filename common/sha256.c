/*
 * sha256.c — SHA-256 through Nettle (see sha256.h for why that library).
 */
#include "sha256.h"

void sha256_begin(sha256_state *s)
{
    sha256_init(&s->impl);
}

void sha256_add(sha256_state *s, const void *data, size_t size)
{
    sha256_update(&s->impl, size, data);
}

void sha256_end(sha256_state *s, unsigned char digest[32])
{
    sha256_digest(&s->impl, SHA256_DIGEST_SIZE, digest);
}

void sha256_hex(const void *data, size_t size, char hex[65])
{
    static const char digits[] = "0123456789abcdef";
    unsigned char d[SHA256_DIGEST_SIZE];
    sha256_state s;
    sha256_begin(&s);
    sha256_add(&s, data, size);
    sha256_end(&s, d);
    for (int i = 0; i < SHA256_DIGEST_SIZE; i++) {
        hex[2 * i] = digits[d[i] >> 4];
        hex[2 * i + 1] = digits[d[i] & 15];
    }
    hex[64] = 0;
}
