/*
 * ids_time.h — opaque ids, UTC timestamps and the monotonic clock: what records, jobs,
 * requests and logs are stamped with.
 */
#ifndef SWKDD_IDS_TIME_H
#define SWKDD_IDS_TIME_H

#include <stddef.h>

#define OPAQUE_ID_SIZE 32  /* "sk_" + 20 base32 digits + NUL, with room */
#define TIME_SIZE 32       /* "2024-05-01T12:00:00.123Z" */

/* Fresh opaque ids: prefix ("sk_", "job_", ...) + 20 Crockford base32 digits from
 * getrandom(), cut to size. */
void make_id(const char *prefix, char *out, size_t size);
/* The current UTC time as ISO 8601 with milliseconds. */
void now_iso8601(char out[TIME_SIZE]);
double wall_ms(void); /* monotonic milliseconds */

#endif
