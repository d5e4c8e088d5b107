/*
 * dblock.h — one process at a time per database: an flock(2) on "<db>.lock".
 *
 * The daemon keeps its index in memory, so a second writer (another daemon, or
 * `swkdd enroll --db` while the daemon runs) would make the index stale. The lock is
 * advisory and released by the kernel when the process dies, so a kill -9 never leaves
 * a stale lock behind.
 */
#ifndef SWKDD_DBLOCK_H
#define SWKDD_DBLOCK_H

#include "swkdd.h"

/* A held lock's file descriptor, or -1 with the error (APP_ERR_UNAVAILABLE when another
 * process holds it). */
int dblock_acquire(const char *db_path, swkdd_error *e);
void dblock_release(int fd);

#endif
