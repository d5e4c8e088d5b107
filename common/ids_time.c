/*
 * ids_time.c — opaque ids, UTC timestamps and the monotonic clock (see ids_time.h).
 *
 * Ids are random (no information leaks from them, no coordination is needed between
 * processes); times are UTC ISO 8601.
 */
#include "ids_time.h"

#include <stdio.h>
#include <sys/random.h>
#include <sys/types.h>
#include <time.h>

void make_id(const char *prefix, char *out, size_t size)
{
    static const char digits[] = "0123456789abcdefghjkmnpqrstvwxyz"; /* Crockford */
    unsigned char rnd[20];
    size_t got = 0;
    while (got < sizeof rnd) {
        ssize_t n = getrandom(rnd + got, sizeof rnd - got, 0);
        if (n > 0)
            got += (size_t)n;
    }
    size_t p = (size_t)snprintf(out, size, "%s", prefix);
    for (size_t i = 0; i < sizeof rnd && p + 1 < size; i++)
        out[p++] = digits[rnd[i] & 31];
    out[p < size ? p : size - 1] = 0;
}

void now_iso8601(char out[TIME_SIZE])
{
    struct timespec ts;
    struct tm tm;
    clock_gettime(CLOCK_REALTIME, &ts);
    gmtime_r(&ts.tv_sec, &tm);
    char date[24];
    strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
    snprintf(out, TIME_SIZE, "%.20s.%03dZ", date, (int)(ts.tv_nsec / 1000000) % 1000);
}

double wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}
