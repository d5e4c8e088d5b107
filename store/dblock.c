/*
 * dblock.c — the database lock file (see dblock.h).
 */
#include "dblock.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <unistd.h>

#include "apperr.h"

int dblock_acquire(const char *db_path, swkdd_error *e)
{
    char path[4200];
    snprintf(path, sizeof path, "%s.lock", db_path);
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
        return app_error_set(e, APP_ERR_STORAGE, "cannot open %s: %s", path, strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) < 0) {
        int busy = errno == EWOULDBLOCK;
        close(fd);
        return app_error_set(e, busy ? APP_ERR_UNAVAILABLE : APP_ERR_STORAGE,
                             busy ? "database %s is in use by another swkdd process (a running "
                                    "daemon? use --server with it)"
                                  : "cannot lock database %s",
                             db_path);
    }
    return fd;
}

void dblock_release(int fd)
{
    if (fd >= 0)
        close(fd);
}
