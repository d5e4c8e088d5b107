/*
 * apperr.c — names and HTTP statuses of error codes (see apperr.h).
 *
 * One table decides how every failure looks to a client, so that a malformed upload is
 * never a 500 and a storage failure is never blamed on the client.
 */
#include "apperr.h"

const char *app_error_code_name(swkdd_error_code code)
{
    switch ((int)code) {
    case (int)APP_ERR_NOT_FOUND: return "not_found";
    case (int)APP_ERR_CONFLICT: return "duplicate";
    case (int)APP_ERR_BUSY: return "busy";
    case (int)APP_ERR_STORAGE: return "storage";
    case (int)APP_ERR_TOO_LARGE: return "too_large";
    case (int)APP_ERR_MEDIA_TYPE: return "unsupported_media_type";
    case (int)APP_ERR_BAD_REQUEST: return "bad_request";
    case (int)APP_ERR_UNAVAILABLE: return "unavailable";
    case (int)APP_ERR_DISK_FULL: return "disk_full";
    case SWKDD_ERR_FORMAT: return "unknown_format";
    case SWKDD_ERR_PARSE: return "parse";
    case SWKDD_ERR_MESH: return "mesh_rejected";
    case SWKDD_ERR_LIMIT: return "mesh_too_large";
    case SWKDD_ERR_NUMERIC: return "descriptor_failed";
    case SWKDD_ERR_MISMATCH: return "descriptor_mismatch";
    case SWKDD_ERR_USAGE: return "bad_request";
    case SWKDD_ERR_NOMEM: return "out_of_memory";
    default: return swkdd_error_code_name(code);
    }
}

int app_error_http_status(swkdd_error_code code)
{
    switch ((int)code) {
    case SWKDD_OK: return 200;
    case SWKDD_ERR_USAGE: return 400;
    case (int)APP_ERR_BAD_REQUEST: return 400;
    case (int)APP_ERR_NOT_FOUND: return 404;
    case (int)APP_ERR_CONFLICT: return 409;
    case (int)APP_ERR_TOO_LARGE: return 413;
    case SWKDD_ERR_LIMIT: return 413;
    case (int)APP_ERR_MEDIA_TYPE: return 415;
    case SWKDD_ERR_FORMAT: return 415;
    case SWKDD_ERR_PARSE: return 422;
    case SWKDD_ERR_MESH: return 422;
    case SWKDD_ERR_NUMERIC: return 422;
    case SWKDD_ERR_MISMATCH: return 422;
    case (int)APP_ERR_BUSY: return 503;
    case (int)APP_ERR_UNAVAILABLE: return 503;
    case SWKDD_ERR_NOMEM: return 503;
    case (int)APP_ERR_DISK_FULL: return 507;
    default: return 500;
    }
}
