/*
 * apperr.c — names and HTTP statuses of error codes (see apperr.h).
 *
 * One table decides how every failure looks to a client, so that a malformed upload is
 * never a 500 and a storage failure is never blamed on the client.
 */
#include "apperr.h"

#include <stdarg.h>
#include <stdio.h>

int app_error_at(swkdd_error *error, int code, long line, long long offset, const char *fmt, ...)
{
    if (error) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(error->text, sizeof error->text, fmt, ap);
        va_end(ap);
        error->code = code;
        error->line = line;
        error->offset = offset;
    }
    return -1;
}

const char *app_error_code_name(int code)
{
    switch (code) {
    case APP_ERR_NOT_FOUND: return "not_found";
    case APP_ERR_CONFLICT: return "duplicate";
    case APP_ERR_BUSY: return "busy";
    case APP_ERR_STORAGE: return "storage";
    case APP_ERR_TOO_LARGE: return "too_large";
    case APP_ERR_MEDIA_TYPE: return "unsupported_media_type";
    case APP_ERR_BAD_REQUEST: return "bad_request";
    case APP_ERR_UNAVAILABLE: return "unavailable";
    case APP_ERR_DISK_FULL: return "disk_full";
    case APP_ERR_NO_ORIGINAL: return "no_original";
    case APP_ERR_NO_MESH: return "no_mesh";
    case APP_ERR_ARCHIVE: return "archive_rejected";
    case APP_ERR_UNAUTHORIZED: return "unauthorized";
    case APP_ERR_FORBIDDEN: return "forbidden";
    case APP_ERR_METHOD: return "method_not_allowed";
    case APP_ERR_HEADERS_TOO_LARGE: return "headers_too_large";
    case APP_ERR_INTERNAL: return "internal";
    case SWKDD_OK: return "internal"; /* a failure that set no error: our bug, never "ok" */
    case APP_ERR_NO_MODEL: return "no_model";
    case APP_ERR_UNKNOWN_ATTRIBUTE: return "unknown_attribute";
    case SWKDD_ERR_FORMAT: return "unknown_format";
    case SWKDD_ERR_PARSE: return "parse";
    case SWKDD_ERR_MESH: return "mesh_rejected";
    case SWKDD_ERR_LIMIT: return "mesh_too_large";
    case SWKDD_ERR_NUMERIC: return "descriptor_failed";
    case SWKDD_ERR_MISMATCH: return "descriptor_mismatch";
    case SWKDD_ERR_USAGE: return "bad_request";
    case SWKDD_ERR_NOMEM: return "out_of_memory";
    default: return code >= 0 && code < 64 ? swkdd_error_code_name(code) : "unknown";
    }
}

int app_error_http_status(int code)
{
    switch (code) { /* SWKDD_OK too is a 500: only a failure is given a status here */
    case SWKDD_ERR_USAGE: return 400;
    case APP_ERR_BAD_REQUEST: return 400;
    case APP_ERR_UNAUTHORIZED: return 401;
    case APP_ERR_FORBIDDEN: return 403;
    case APP_ERR_NOT_FOUND: return 404;
    case APP_ERR_NO_ORIGINAL: return 404;
    case APP_ERR_METHOD: return 405;
    case APP_ERR_CONFLICT: return 409;
    case APP_ERR_NO_MODEL: return 409;
    case APP_ERR_UNKNOWN_ATTRIBUTE: return 422;
    case APP_ERR_TOO_LARGE: return 413;
    case SWKDD_ERR_LIMIT: return 413;
    case APP_ERR_MEDIA_TYPE: return 415;
    case SWKDD_ERR_FORMAT: return 415;
    case SWKDD_ERR_PARSE: return 422;
    case SWKDD_ERR_MESH: return 422;
    case SWKDD_ERR_NUMERIC: return 422;
    case SWKDD_ERR_MISMATCH: return 422;
    case APP_ERR_NO_MESH: return 422;
    case APP_ERR_ARCHIVE: return 422;
    case APP_ERR_HEADERS_TOO_LARGE: return 431;
    case APP_ERR_BUSY: return 503;
    case APP_ERR_UNAVAILABLE: return 503;
    case SWKDD_ERR_NOMEM: return 503;
    case APP_ERR_DISK_FULL: return 507;
    default: return 500;
    }
}
