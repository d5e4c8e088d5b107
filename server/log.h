/*
 * log.h — structured one-line JSON logs on stderr.
 *
 * Every line is one JSON object with "ts" (UTC ISO 8601), "level" and "msg" plus the
 * event's fields, written with a single locked write so lines from different threads
 * never interleave. Operators feed these to their log collector as they are.
 */
#ifndef SWKDD_LOG_H
#define SWKDD_LOG_H

#include <jansson.h>

typedef enum { LOG_DEBUG = 0, LOG_INFO, LOG_WARN, LOG_ERROR } log_level;

typedef struct logger logger;

logger *logger_new(log_level min_level, int log_requests);
void logger_free(logger *l);
int logger_requests(const logger *l); /* whether per-request lines are wanted */
int log_level_from_name(const char *name, log_level *out);

/* Writes {"ts", "level", "msg", ...fields}; fields (an object or NULL) is stolen. */
void log_event(logger *l, log_level level, const char *msg, json_t *fields);

#endif
