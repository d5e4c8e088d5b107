/*
 * log.c — the JSON log line writer (see log.h).
 *
 * The line is built in memory and written with one write(2) on stderr, which is atomic
 * for lines below PIPE_BUF on a pipe and, with the mutex, never interleaved otherwise.
 */
#include "log.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ids_time.h"
#include "json_build.h"

struct logger {
    log_level min;
    int requests;
    pthread_mutex_t lock;
};

logger *logger_new(log_level min_level, int log_requests)
{
    logger *l = calloc(1, sizeof *l);
    if (!l)
        return NULL;
    l->min = min_level;
    l->requests = log_requests;
    pthread_mutex_init(&l->lock, NULL);
    return l;
}

void logger_free(logger *l)
{
    if (!l)
        return;
    pthread_mutex_destroy(&l->lock);
    free(l);
}

int logger_requests(const logger *l) { return l && l->requests; }

int log_level_from_name(const char *name, log_level *out)
{
    static const char *names[] = {"debug", "info", "warn", "error"};
    for (int i = 0; i < 4; i++)
        if (!strcmp(name, names[i])) {
            *out = (log_level)i;
            return 0;
        }
    return -1;
}

void log_event(logger *l, log_level level, const char *msg, json_t *fields)
{
    static const char *names[] = {"debug", "info", "warn", "error"};
    if (l && level < l->min) {
        json_decref(fields);
        return;
    }
    char ts[TIME_SIZE];
    now_iso8601(ts);
    json_t *o = json_pack("{s:s, s:s, s:s}", "ts", ts, "level", names[level], "msg", msg);
    if (o && json_is_object(fields))
        json_object_update(o, fields);
    json_decref(fields);
    char *line = o ? jb_dumps(o, JSON_COMPACT | JSON_ENSURE_ASCII) : NULL;
    json_decref(o);
    if (!line)
        return;
    size_t n = strlen(line);
    line[n] = '\n'; /* jb_dumps (json_dumps) leaves room: n + 1 bytes, the NUL becomes the newline */
    if (l)
        pthread_mutex_lock(&l->lock);
    for (size_t off = 0; off < n + 1;) {
        ssize_t w = write(STDERR_FILENO, line + off, n + 1 - off);
        if (w <= 0)
            break;
        off += (size_t)w;
    }
    if (l)
        pthread_mutex_unlock(&l->lock);
    free(line);
}
