/*
 * apperr.h — error codes of the daemon's own layers, beside the core's swkdd_error_code.
 *
 * The core's codes say what is wrong with a mesh or a descriptor; the service also needs
 * "not found", "conflict", "busy" and "storage failed". They travel in the same
 * swkdd_error (so every function keeps the project's one error convention) with values
 * far above the core's; apperr.c maps both sets to names and HTTP statuses.
 */
#ifndef SWKDD_APPERR_H
#define SWKDD_APPERR_H

#include "swkdd.h"

/* Codes of the service's own layers, far above the core's swkdd_error_code values: the
 * two sets share the code field of one swkdd_error, read as an int. */
#define APP_ERR_NOT_FOUND   64  /* no such skull / job */
#define APP_ERR_CONFLICT    65  /* duplicate upload */
#define APP_ERR_BUSY        66  /* compute queue full */
#define APP_ERR_STORAGE     67  /* SQLite failed */
#define APP_ERR_TOO_LARGE   68  /* request body over the limit */
#define APP_ERR_MEDIA_TYPE  69  /* unsupported Content-Type */
#define APP_ERR_BAD_REQUEST 70  /* malformed request (query, JSON, form) */
#define APP_ERR_UNAVAILABLE 71  /* shutting down / not ready */
#define APP_ERR_DISK_FULL   72  /* SQLITE_FULL */
#define APP_ERR_NO_ORIGINAL 73  /* the record was enrolled from a descriptor: no mesh stored */
#define APP_ERR_NO_MESH     74  /* the same, where a mesh is needed to compute on */
#define APP_ERR_ARCHIVE     75  /* a bulk-job archive libarchive cannot read */
#define APP_ERR_UNAUTHORIZED 76 /* no key, or an unknown or revoked one */
#define APP_ERR_FORBIDDEN   77  /* the key's role may not do this */
#define APP_ERR_METHOD      78  /* the path does not take this method */
#define APP_ERR_HEADERS_TOO_LARGE 79 /* header fields over the limits */
#define APP_ERR_INTERNAL    80  /* a handler set no response: our bug */
#define APP_ERR_NO_MODEL    90  /* too few labelled records for an estimator model */
#define APP_ERR_UNKNOWN_ATTRIBUTE 91 /* an attribute no model can be trained for */

/* Fills the public swkdd_error (swkdd.h) with a core or app code, the text line and byte
 * offset of a parse error, and a message, as the core does for its own errors; returns
 * -1 so that `return app_error_at(...)` fails. */
int app_error_at(swkdd_error *error, int code, long line, long long offset, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
/* The same without a place in a text. */
#define app_error_set(error, code, ...) app_error_at((error), (code), 0, -1, __VA_ARGS__)

/* A stable name for core and app codes alike ("not_found", "parse", ...). */
const char *app_error_code_name(int code);
/* The HTTP status for an error code; SWKDD_OK (a failure that set no code) is a 500. */
int app_error_http_status(int code);

#endif
