/*
 * apperr.h — error codes of the daemon's own layers, beside the core's swkdd_error_code.
 *
 * The core's codes say what is wrong with a mesh or a descriptor; the service also needs
 * "not found", "conflict", "busy" and "storage failed". They travel in the same
 * swkdd_error (so every function keeps the project's one error convention) with values
 * far above the core's; http.c maps both sets to HTTP statuses.
 */
#ifndef SWKDD_APPERR_H
#define SWKDD_APPERR_H

#include "swkdd.h"

#define APP_ERR_NOT_FOUND ((swkdd_error_code)64)   /* no such skull / job */
#define APP_ERR_CONFLICT ((swkdd_error_code)65)    /* duplicate upload */
#define APP_ERR_BUSY ((swkdd_error_code)66)        /* compute queue full */
#define APP_ERR_STORAGE ((swkdd_error_code)67)     /* SQLite failed */
#define APP_ERR_TOO_LARGE ((swkdd_error_code)68)   /* request body over the limit */
#define APP_ERR_MEDIA_TYPE ((swkdd_error_code)69)  /* unsupported Content-Type */
#define APP_ERR_BAD_REQUEST ((swkdd_error_code)70) /* malformed request (query, JSON, form) */
#define APP_ERR_UNAVAILABLE ((swkdd_error_code)71) /* shutting down / not ready */
#define APP_ERR_DISK_FULL ((swkdd_error_code)72)   /* SQLITE_FULL */

/* A stable name for core and app codes alike ("not_found", "parse", ...). */
const char *app_error_code_name(swkdd_error_code code);
/* The HTTP status for an error code. */
int app_error_http_status(swkdd_error_code code);

#endif
