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
 *
 * Compression: the build also gzips each file (`gzip -9n`, so the bytes depend on the
 * file alone; the Makefile writes them under $(B)/web/ and points the assembler there),
 * and both copies are embedded. A client whose Accept-Encoding takes gzip gets the gzip
 * copy with `Content-Encoding: gzip`; any other the file as it is. Both answers say
 * `Vary: Accept-Encoding`, and each copy has its own ETag (of its own bytes), so that a
 * cache never revalidates one encoding with the other's tag. A file with no gzip copy
 * in GZIPPED is sent as it is.
 */
#include "routes.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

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

/* The gzip copies, made by the build (Makefile, "$(B)/web/%.gz"). */
EMBED(web_index_html_gz, "web/index.html.gz");
EMBED(web_app_css_gz, "web/app.css.gz");
EMBED(web_app_js_gz, "web/app.js.gz");
EMBED(web_api_js_gz, "web/api.js.gz");
EMBED(web_dom_js_gz, "web/dom.js.gz");
EMBED(web_search_js_gz, "web/search.js.gz");
EMBED(web_viewer_js_gz, "web/viewer.js.gz");
EMBED(web_matrix_js_gz, "web/matrix.js.gz");
EMBED(web_browse_js_gz, "web/browse.js.gz");
EMBED(web_enrol_js_gz, "web/enrol.js.gz");
EMBED(web_estimate_css_gz, "web/estimate.css.gz");
EMBED(web_estimate_js_gz, "web/estimate.js.gz");
EMBED(web_models_js_gz, "web/models.js.gz");
EMBED(web_three_js_gz, "web/vendor/three/three.module.js.gz");
EMBED(web_orbit_js_gz, "web/vendor/three/OrbitControls.js.gz");
EMBED(web_ply_js_gz, "web/vendor/three/PLYLoader.js.gz");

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

/* The gzip copy of the asset at the same path. */
static web_asset GZIPPED[] = {
    {"/", NULL, web_index_html_gz, web_index_html_gz_end, ""},
    {"/web/app.css", NULL, web_app_css_gz, web_app_css_gz_end, ""},
    {"/web/app.js", NULL, web_app_js_gz, web_app_js_gz_end, ""},
    {"/web/api.js", NULL, web_api_js_gz, web_api_js_gz_end, ""},
    {"/web/dom.js", NULL, web_dom_js_gz, web_dom_js_gz_end, ""},
    {"/web/search.js", NULL, web_search_js_gz, web_search_js_gz_end, ""},
    {"/web/viewer.js", NULL, web_viewer_js_gz, web_viewer_js_gz_end, ""},
    {"/web/matrix.js", NULL, web_matrix_js_gz, web_matrix_js_gz_end, ""},
    {"/web/browse.js", NULL, web_browse_js_gz, web_browse_js_gz_end, ""},
    {"/web/enrol.js", NULL, web_enrol_js_gz, web_enrol_js_gz_end, ""},
    {"/web/estimate.css", NULL, web_estimate_css_gz, web_estimate_css_gz_end, ""},
    {"/web/estimate.js", NULL, web_estimate_js_gz, web_estimate_js_gz_end, ""},
    {"/web/models.js", NULL, web_models_js_gz, web_models_js_gz_end, ""},
    {"/web/vendor/three/three.module.js", NULL, web_three_js_gz, web_three_js_gz_end, ""},
    {"/web/vendor/three/OrbitControls.js", NULL, web_orbit_js_gz, web_orbit_js_gz_end, ""},
    {"/web/vendor/three/PLYLoader.js", NULL, web_ply_js_gz, web_ply_js_gz_end, ""},
};
#define NGZIPPED (sizeof GZIPPED / sizeof GZIPPED[0])

static pthread_once_t etags_once = PTHREAD_ONCE_INIT;

static void etag_of(web_asset *a)
{
    char hex[65];
    sha256_hex(a->start, (size_t)(a->end - a->start), hex);
    snprintf(a->etag, sizeof a->etag, "\"%.32s\"", hex);
}

static void etags_compute(void)
{
    for (size_t i = 0; i < NASSETS; i++)
        etag_of(&ASSETS[i]);
    for (size_t i = 0; i < NGZIPPED; i++)
        etag_of(&GZIPPED[i]);
}

static const web_asset *gzipped(const char *path)
{
    for (size_t i = 0; i < NGZIPPED; i++)
        if (!strcmp(GZIPPED[i].path, path))
            return &GZIPPED[i];
    return NULL;
}

/* Whether an Accept-Encoding header takes gzip: "gzip", "x-gzip" or "*" listed without
 * q=0 (RFC 9110 12.5.3; an explicit "gzip;q=0" wins over "*"). */
static int accepts_gzip(const char *header)
{
    int star = 0, named = -1; /* -1: gzip not named */
    for (const char *p = header; p && *p;) {
        p += strspn(p, " \t,");
        size_t n = strcspn(p, " \t;,");
        const char *params = p + n, *end = p + strcspn(p, ",");
        double q = 1;
        const char *qp = strstr(params, "q=");
        if (qp && qp < end)
            q = strtod(qp + 2, NULL);
        if ((n == 4 && !strncasecmp(p, "gzip", 4)) || (n == 6 && !strncasecmp(p, "x-gzip", 6)))
            named = q > 0;
        else if (n == 1 && *p == '*')
            star = q > 0;
        p = end;
    }
    return named >= 0 ? named : star;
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
        const web_asset *gz = gzipped(path), *sent = a;
        if (gz && accepts_gzip(http_header(r, "Accept-Encoding")))
            sent = gz;
        http_add_header(r, "ETag", sent->etag);
        http_add_header(r, "Cache-Control", "no-cache");
        if (gz)
            http_add_header(r, "Vary", "Accept-Encoding");
        if (etag_matches(http_header(r, "If-None-Match"), sent->etag)) {
            http_text(r, 304, NULL, "", 0);
            return HTTP_DONE;
        }
        if (sent == gz)
            http_add_header(r, "Content-Encoding", "gzip");
        http_text(r, 200, a->type, sent->start, (size_t)(sent->end - sent->start));
        return HTTP_DONE;
    }
    http_fail(r, APP_ERR_NOT_FOUND, "no such file of the page", NULL);
    return HTTP_DONE;
}
