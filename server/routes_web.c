/*
 * routes_web.c — the lab intranet page: GET / (web/index.html) and its assets under
 * /web/NAME and /web/vendor/three/NAME, compiled into the binary (embed.h), so that the
 * Docker image and an air-gapped install carry the page with the daemon and nothing is
 * fetched from elsewhere.
 *
 * Caching: the URLs carry no version, so every asset is sent with
 * `Cache-Control: no-cache` and a strong ETag (the first 32 hex digits of its SHA-256,
 * computed once): a browser revalidates and gets 304 for what it has, so a new binary's
 * page is never mixed with an old script. The security headers (CSP and friends) are set
 * on every answer of the daemon by http.c. These routes are open: the page holds no
 * data; everything it shows comes from /v1 with the user's key.
 */
#include "routes.h"

#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "apperr.h"
#include "embed.h"
#include "sha256.h"

EMBED(web_index_html, "web/index.html");
EMBED(web_app_css, "web/app.css");
EMBED(web_estimate_css, "web/estimate.css");
EMBED(web_app_js, "web/app.js");
EMBED(web_api_js, "web/api.js");
EMBED(web_dom_js, "web/dom.js");
EMBED(web_search_js, "web/search.js");
EMBED(web_viewer_js, "web/viewer.js");
EMBED(web_matrix_js, "web/matrix.js");
EMBED(web_browse_js, "web/browse.js");
EMBED(web_enrol_js, "web/enrol.js");
EMBED(web_estimate_js, "web/estimate.js");
EMBED(web_models_js, "web/models.js");
EMBED(web_three_js, "web/vendor/three/three.module.js");
EMBED(web_orbit_js, "web/vendor/three/OrbitControls.js");
EMBED(web_ply_js, "web/vendor/three/PLYLoader.js");
EMBED(web_three_license, "web/vendor/three/LICENSE");

#define JS "text/javascript; charset=utf-8"

typedef struct {
    const char *path; /* as requested */
    const char *type;
    const char *start, *end;
    char etag[36];    /* "\"" + 32 hex digits + "\"" */
} web_asset;

static web_asset ASSETS[] = {
    {"/", "text/html; charset=utf-8", web_index_html, web_index_html_end, ""},
    {"/web/app.css", "text/css; charset=utf-8", web_app_css, web_app_css_end, ""},
    {"/web/estimate.css", "text/css; charset=utf-8", web_estimate_css, web_estimate_css_end, ""},
    {"/web/app.js", JS, web_app_js, web_app_js_end, ""},
    {"/web/api.js", JS, web_api_js, web_api_js_end, ""},
    {"/web/dom.js", JS, web_dom_js, web_dom_js_end, ""},
    {"/web/search.js", JS, web_search_js, web_search_js_end, ""},
    {"/web/viewer.js", JS, web_viewer_js, web_viewer_js_end, ""},
    {"/web/matrix.js", JS, web_matrix_js, web_matrix_js_end, ""},
    {"/web/browse.js", JS, web_browse_js, web_browse_js_end, ""},
    {"/web/enrol.js", JS, web_enrol_js, web_enrol_js_end, ""},
    {"/web/estimate.js", JS, web_estimate_js, web_estimate_js_end, ""},
    {"/web/models.js", JS, web_models_js, web_models_js_end, ""},
    {"/web/vendor/three/three.module.js", JS, web_three_js, web_three_js_end, ""},
    {"/web/vendor/three/OrbitControls.js", JS, web_orbit_js, web_orbit_js_end, ""},
    {"/web/vendor/three/PLYLoader.js", JS, web_ply_js, web_ply_js_end, ""},
    {"/web/vendor/three/LICENSE", "text/plain; charset=utf-8", web_three_license,
     web_three_license_end, ""},
};
#define NASSETS (sizeof ASSETS / sizeof ASSETS[0])

static pthread_once_t etags_once = PTHREAD_ONCE_INIT;

static void etags_compute(void)
{
    for (size_t i = 0; i < NASSETS; i++) {
        char hex[65];
        sha256_hex(ASSETS[i].start, (size_t)(ASSETS[i].end - ASSETS[i].start), hex);
        snprintf(ASSETS[i].etag, sizeof ASSETS[i].etag, "\"%.32s\"", hex);
    }
}

/* Whether an If-None-Match list names this ETag (or is "*"). */
static int etag_matches(const char *header, const char *etag)
{
    if (!header)
        return 0;
    if (!strcmp(header, "*"))
        return 1;
    size_t n = strlen(etag);
    for (const char *p = strstr(header, etag); p; p = strstr(p + 1, etag))
        if ((p == header || p[-1] == ' ' || p[-1] == ',' || p[-1] == '/') &&
            (p[n] == 0 || p[n] == ',' || p[n] == ' '))
            return 1;
    return 0;
}

http_result route_web(void *ctx, http_request *r)
{
    (void)ctx;
    pthread_once(&etags_once, etags_compute);
    const char *path = http_path(r);
    for (size_t i = 0; i < NASSETS; i++) {
        const web_asset *a = &ASSETS[i];
        if (strcmp(path, a->path))
            continue;
        http_add_header(r, "ETag", a->etag);
        http_add_header(r, "Cache-Control", "no-cache");
        if (etag_matches(http_header(r, "If-None-Match"), a->etag))
            http_text(r, 304, NULL, "", 0);
        else
            http_text(r, 200, a->type, a->start, (size_t)(a->end - a->start));
        return HTTP_DONE;
    }
    http_fail(r, APP_ERR_NOT_FOUND, "no such file of the page", NULL);
    return HTTP_DONE;
}
