/*
 * test_server_preview.c — what the intranet page is shown of a skull, through the real
 * daemon over loopback: a record's preview (a simplified binary PLY of the same surface,
 * within the face budget), its thumbnail (a PNG that shows something), both made once and
 * kept in skull_previews until the record is deleted; the query preview (POST /v1/preview)
 * with its face budget and errors; descriptor-only and unknown records; GET /v1/whoami;
 * and the page itself with its security headers, ETag revalidation and its gzip copies.
 */
#include <math.h>
#include <png.h>
#include <sqlite3.h>
#include <zlib.h>

#include "check.h"
#include "server_harness.h"
#include "swkdd.h"

static daemon_t D;

static json_t *enrol_file(const char *path, const char *label)
{
    size_t n;
    char *bytes = read_file(path, &n), url[256];
    snprintf(url, sizeof url, "/v1/skulls?label=%s", label);
    http_resp r;
    http_do(&D, "POST", url, "application/octet-stream", bytes, n, &r);
    json_t *j = r.status == 201 ? resp_json(&r) : NULL;
    CHECK(j != NULL, "enrol %s: %ld %.200s", path, r.status, r.body ? r.body : "");
    http_resp_free(&r);
    free(bytes);
    return j;
}

static long preview_rows(void)
{
    sqlite3 *db = NULL;
    sqlite3_stmt *st = NULL;
    long n = -1;
    if (sqlite3_open_v2(D.db, &db, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK &&
        sqlite3_prepare_v2(db, "SELECT count(*) FROM skull_previews", -1, &st, NULL) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
        n = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    sqlite3_close(db);
    return n;
}

/* The share of the thumbnail's pixels that are not the background (its top-left). */
static double thumbnail_coverage(const http_resp *r, int *w, int *h)
{
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_memory(&im, r->body, r->len))
        return -1;
    im.format = PNG_FORMAT_RGB;
    unsigned char *px = malloc(PNG_IMAGE_SIZE(im));
    if (!px || !png_image_finish_read(&im, NULL, px, 0, NULL)) {
        free(px);
        return -1;
    }
    *w = (int)im.width;
    *h = (int)im.height;
    size_t n = (size_t)im.width * im.height, other = 0;
    for (size_t i = 0; i < n; i++)
        other += abs(px[3 * i] - px[0]) + abs(px[3 * i + 1] - px[1]) + abs(px[3 * i + 2] - px[2]) > 30;
    free(px);
    return (double)other / (double)n;
}

static void test_record_preview(void)
{
    json_t *rec = enrol_file("data/skulls/odedstein_skull.obj", "oded");
    const char *id = json_string_value(json_object_get(rec, "id"));
    char url[160];
    snprintf(url, sizeof url, "/v1/skulls/%s/preview", id ? id : "x");
    CHECK(preview_rows() == 0, "nothing is made at enrolment");
    http_resp a, b;
    http_do(&D, "GET", url, NULL, NULL, 0, &a);
    CHECK(a.status == 200 && !strcmp(a.content_type, "model/ply"), "preview: %ld %s", a.status, a.content_type);
    swkdd_error e = {0};
    swkdd_mesh *m = a.status == 200 ? swkdd_mesh_read(a.body, a.len, SWKDD_FORMAT_UNKNOWN, NULL, &e) : NULL;
    CHECK(m != NULL, "the preview is a mesh: %s", e.text);
    if (m) {
        size_t faces = swkdd_mesh_face_count(m);
        CHECK(faces <= 30000 && faces > 20000, "within the face budget of 30,000: %zu", faces);
        const json_t *st = json_object_get(json_object_get(rec, "mesh"), "stats");
        const double *xyz = swkdd_mesh_vertices(m);
        double lo = 1e300, hi = -1e300;
        for (size_t i = 0; i < swkdd_mesh_vertex_count(m); i++) {
            lo = xyz[3 * i] < lo ? xyz[3 * i] : lo;
            hi = xyz[3 * i] > hi ? xyz[3 * i] : hi;
        }
        const json_t *box = json_object_get(st, "bbox");
        double want_lo = json_number_value(json_array_get(json_object_get(box, "min"), 0)),
               want_hi = json_number_value(json_array_get(json_object_get(box, "max"), 0));
        CHECK(fabs(lo - want_lo) < 0.02 * (want_hi - want_lo) && fabs(hi - want_hi) < 0.02 * (want_hi - want_lo),
              "the same surface: x in [%g, %g], the record's [%g, %g]", lo, hi, want_lo, want_hi);
        swkdd_mesh_free(m);
    }
    CHECK(preview_rows() == 1, "kept after the first request: %ld rows", preview_rows());
    http_do(&D, "GET", url, NULL, NULL, 0, &b);
    CHECK(b.status == 200 && b.len == a.len && a.body && b.body && !memcmp(a.body, b.body, a.len),
          "the second request gives the kept bytes");
    http_resp_free(&a);
    http_resp_free(&b);
    snprintf(url, sizeof url, "/v1/skulls/%s/thumbnail", id ? id : "x");
    http_do(&D, "GET", url, NULL, NULL, 0, &a);
    int w = 0, h = 0;
    double cover = a.status == 200 ? thumbnail_coverage(&a, &w, &h) : -1;
    CHECK(a.status == 200 && !strcmp(a.content_type, "image/png"), "thumbnail: %ld %s", a.status, a.content_type);
    CHECK(w == 160 && h == 160 && cover > 0.15 && cover < 0.95, "a 160x160 picture of something: %dx%d, %.2f covered", w, h, cover);
    CHECK(preview_rows() == 1, "made with the preview, not again");
    http_resp_free(&a);
    snprintf(url, sizeof url, "/v1/skulls/%s", id ? id : "x");
    CHECK(http_do(&D, "DELETE", url, NULL, NULL, 0, &a) == 204, "delete");
    http_resp_free(&a);
    CHECK(preview_rows() == 0, "the record's preview goes with it");
    snprintf(url, sizeof url, "/v1/skulls/%s/preview", id ? id : "x");
    CHECK(http_do(&D, "GET", url, NULL, NULL, 0, &a) == 404, "a deleted record has no preview");
    http_resp_free(&a);
    json_decref(rec);
}

static void test_no_preview(void)
{
    char cmd[600], path[400];
    snprintf(path, sizeof path, "%s/b.json", D.dir);
    snprintf(cmd, sizeof cmd, "%s describe data/skulls/openforge_skull_b.stl --json > '%s'", D.bin, path);
    CHECK(system(cmd) == 0, "describe --json");
    size_t n;
    char *json = read_file(path, &n), code[64];
    http_resp r;
    http_do(&D, "POST", "/v1/skulls", "application/json", json, n, &r);
    json_t *rec = resp_json(&r);
    const char *id = json_string_value(json_object_get(rec, "id"));
    CHECK(r.status == 201 && id, "enrol a descriptor: %ld", r.status);
    http_resp_free(&r);
    char url[160];
    for (int t = 0; t < 2; t++) {
        snprintf(url, sizeof url, "/v1/skulls/%s/%s", id ? id : "x", t ? "thumbnail" : "preview");
        http_do(&D, "GET", url, NULL, NULL, 0, &r);
        CHECK(r.status == 404 && !strcmp(resp_error_code(&r, code, sizeof code), "no_original"),
              "%s of a descriptor-only record: %ld %s", url, r.status, code);
        http_resp_free(&r);
    }
    http_do(&D, "GET", "/v1/skulls/sk_nosuchrecord/thumbnail", NULL, NULL, 0, &r);
    CHECK(r.status == 404 && !strcmp(resp_error_code(&r, code, sizeof code), "not_found"), "unknown id: %ld", r.status);
    http_resp_free(&r);
    json_decref(rec);
    free(json);
}

static void test_query_preview(void)
{
    size_t n;
    char *obj = read_file("data/skulls/odedstein_skull_low.obj", &n), code[64];
    http_resp r;
    http_do(&D, "POST", "/v1/preview?max_faces=500", "application/octet-stream", obj, n, &r);
    swkdd_error e = {0};
    swkdd_mesh *m = r.status == 200 ? swkdd_mesh_read(r.body, r.len, SWKDD_FORMAT_UNKNOWN, NULL, &e) : NULL;
    CHECK(m && swkdd_mesh_face_count(m) <= 500 && swkdd_mesh_face_count(m) > 250,
          "max_faces=500: %ld, %zu faces", r.status, m ? swkdd_mesh_face_count(m) : 0);
    swkdd_mesh_free(m);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/preview", "application/octet-stream", obj, n, &r);
    m = r.status == 200 ? swkdd_mesh_read(r.body, r.len, SWKDD_FORMAT_UNKNOWN, NULL, &e) : NULL;
    CHECK(m && swkdd_mesh_face_count(m) == 10312, "a mesh under the budget is sent whole: %zu faces",
          m ? swkdd_mesh_face_count(m) : 0);
    swkdd_mesh_free(m);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/preview?max_faces=5", "application/octet-stream", obj, n, &r);
    CHECK(r.status == 400 && r.body && strstr(r.body, "max_faces"), "max_faces=5 is refused, named: %ld", r.status);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/preview?colour=red", "application/octet-stream", obj, n, &r);
    CHECK(r.status == 400 && r.body && strstr(r.body, "colour"), "unknown parameter named: %ld", r.status);
    http_resp_free(&r);
    http_do(&D, "POST", "/v1/preview", "application/octet-stream", "hello, not a mesh", 17, &r);
    CHECK(r.status == 415 && !strcmp(resp_error_code(&r, code, sizeof code), "unknown_format"),
          "bytes that are no mesh: %ld %s", r.status, code);
    http_resp_free(&r);
    CHECK(preview_rows() == 0, "a query preview stores nothing");
    free(obj);
}

typedef struct {
    char all[4096];
    size_t n;
} header_dump;

static size_t dump_header(char *p, size_t size, size_t n, void *ctx)
{
    header_dump *d = ctx;
    size_t len = size * n;
    if (d->n + len < sizeof d->all) {
        memcpy(d->all + d->n, p, len);
        d->n += len;
        d->all[d->n] = 0;
    }
    return len;
}

/* GET path with an optional If-None-Match; the status and every header line in h. */
static long get_headers(const char *path, const char *etag, header_dump *h)
{
    http_resp r;
    struct curl_slist *hl = NULL;
    CURL *c = harness_handle(&D, "GET", path, &r, &hl);
    char line[200];
    if (etag) {
        snprintf(line, sizeof line, "If-None-Match: %s", etag);
        hl = curl_slist_append(hl, line);
    }
    memset(h, 0, sizeof *h);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, dump_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, h);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r.status);
    curl_easy_cleanup(c);
    curl_slist_free_all(hl);
    long status = r.status;
    http_resp_free(&r);
    return status;
}

static void test_page(void)
{
    header_dump h;
    CHECK(get_headers("/", NULL, &h) == 200, "GET / answers");
    CHECK(strstr(h.all, "Content-Type: text/html; charset=utf-8") != NULL, "as HTML");
    CHECK(strstr(h.all, "Content-Security-Policy: default-src 'self'; script-src 'self';") &&
              !strstr(h.all, "unsafe-"), "a strict CSP");
    CHECK(strstr(h.all, "X-Content-Type-Options: nosniff") && strstr(h.all, "X-Frame-Options: DENY") &&
              strstr(h.all, "Referrer-Policy: no-referrer"), "nosniff, frame denial, referrer policy");
    const char *tag = strstr(h.all, "ETag: ");
    char etag[64] = "";
    if (tag)
        sscanf(tag + 6, "%63s", etag);
    CHECK(etag[0] == '"' && strstr(h.all, "Cache-Control: no-cache"), "ETag and revalidation");
    CHECK(get_headers("/", etag, &h) == 304, "If-None-Match with it gives 304");
    CHECK(get_headers("/", "\"other\"", &h) == 200, "another ETag gives the page");
    CHECK(get_headers("/web/vendor/three/three.module.js", NULL, &h) == 200 &&
              strstr(h.all, "Content-Type: text/javascript"), "three.js is served as JavaScript");
    CHECK(get_headers("/web/app.css", NULL, &h) == 200 && strstr(h.all, "Content-Type: text/css"), "CSS");
    CHECK(get_headers("/web/nothing.js", NULL, &h) == 404, "an unknown file is 404");
    CHECK(get_headers("/v1/skulls", NULL, &h) == 200 && strstr(h.all, "Content-Security-Policy: ") &&
              strstr(h.all, "X-Content-Type-Options: nosniff"), "API answers carry the headers too");
    json_t *who = http_get_json(&D, "/v1/whoami");
    CHECK(who && !strcmp(json_string_value(json_object_get(who, "name")), "anonymous") &&
              json_is_true(json_object_get(who, "anonymous")) &&
              json_is_true(json_object_get(json_object_get(who, "may"), "delete")),
          "whoami without a key under --allow-anonymous");
    json_decref(who);
}

/* GET path with one more request header (or none); the status, the header lines in h and
 * the body in body (freed by the caller). */
static long get_with(const char *path, const char *header, header_dump *h, http_resp *body)
{
    struct curl_slist *hl = NULL;
    CURL *c = harness_handle(&D, "GET", path, body, &hl);
    if (header)
        hl = curl_slist_append(hl, header);
    memset(h, 0, sizeof *h);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, dump_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, h);
    if (curl_easy_perform(c) == CURLE_OK)
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &body->status);
    curl_easy_cleanup(c);
    curl_slist_free_all(hl);
    return body->status;
}

/* The value of header name in h ("" when absent). */
static const char *header_value(const header_dump *h, const char *name, char *out, size_t size)
{
    out[0] = 0;
    for (const char *line = h->all; line && *line; line = strchr(line, '\n'), line = line ? line + 1 : NULL) {
        size_t k = strlen(name);
        if (!strncasecmp(line, name, k) && line[k] == ':') {
            const char *v = line + k + 1 + strspn(line + k + 1, " ");
            size_t n = strcspn(v, "\r\n");
            snprintf(out, size, "%.*s", (int)n, v);
            break;
        }
    }
    return out;
}

/* gunzip: 1 when gz inflates to exactly want[0..n). */
static int gunzips_to(const char *gz, size_t gzn, const char *want, size_t n)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK)
        return 0;
    char *out = malloc(n + 1);
    z.next_in = (unsigned char *)gz;
    z.avail_in = (unsigned)gzn;
    z.next_out = (unsigned char *)out;
    z.avail_out = (unsigned)(n + 1);
    int rc = inflate(&z, Z_FINISH);
    int ok = out && rc == Z_STREAM_END && z.total_out == n && !memcmp(out, want, n);
    inflateEnd(&z);
    free(out);
    return ok;
}

/* Every asset of the page is also sent gzip-compressed to a client that accepts it, with
 * Content-Encoding and Vary, and an ETag of its own; a client that does not accept gzip
 * gets the bytes as they are. */
static void test_page_gzip(void)
{
    static const char *const paths[] = {"/", "/web/app.js", "/web/app.css",
                                        "/web/vendor/three/three.module.js"};
    for (int i = 0; i < 4; i++) {
        header_dump h;
        http_resp plain, gz, again;
        char enc[64], vary[64], etag_plain[64], etag_gz[64], line[128];
        get_with(paths[i], NULL, &h, &plain);
        CHECK(plain.status == 200 && !*header_value(&h, "Content-Encoding", enc, sizeof enc) &&
                  strstr(header_value(&h, "Vary", vary, sizeof vary), "Accept-Encoding"),
              "%s without Accept-Encoding: %ld, plain, Vary: %s", paths[i], plain.status, vary);
        header_value(&h, "ETag", etag_plain, sizeof etag_plain);
        get_with(paths[i], "Accept-Encoding: gzip, deflate, br", &h, &gz);
        header_value(&h, "ETag", etag_gz, sizeof etag_gz);
        CHECK(gz.status == 200 && !strcmp(header_value(&h, "Content-Encoding", enc, sizeof enc), "gzip") &&
                  strstr(header_value(&h, "Vary", vary, sizeof vary), "Accept-Encoding"),
              "%s with Accept-Encoding: gzip: %ld, Content-Encoding \"%s\"", paths[i], gz.status, enc);
        CHECK(gz.len < plain.len && gunzips_to(gz.body, gz.len, plain.body, plain.len),
              "%s: the gzip body (%zu bytes) is the file (%zu bytes) compressed", paths[i], gz.len, plain.len);
        CHECK(etag_gz[0] == '"' && etag_plain[0] == '"' && strcmp(etag_gz, etag_plain),
              "%s: each encoding its own ETag (%s, %s)", paths[i], etag_plain, etag_gz);
        snprintf(line, sizeof line, "If-None-Match: %s", etag_gz);
        struct curl_slist *hl = NULL;
        CURL *c = harness_handle(&D, "GET", paths[i], &again, &hl);
        hl = curl_slist_append(hl, line);
        hl = curl_slist_append(hl, "Accept-Encoding: gzip");
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, hl);
        if (curl_easy_perform(c) == CURLE_OK)
            curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &again.status);
        curl_easy_cleanup(c);
        curl_slist_free_all(hl);
        CHECK(again.status == 304, "%s: the gzip ETag revalidates the gzip copy: %ld", paths[i], again.status);
        http_resp_free(&again);
        get_with(paths[i], line, &h, &again);
        CHECK(again.status == 200 && again.len == plain.len,
              "%s: the gzip ETag does not stand for the plain bytes: %ld", paths[i], again.status);
        http_resp_free(&again);
        get_with(paths[i], "Accept-Encoding: gzip;q=0, identity", &h, &again);
        CHECK(again.status == 200 && again.len == plain.len && !*header_value(&h, "Content-Encoding", enc, sizeof enc),
              "%s: gzip;q=0 is refused gzip", paths[i]);
        http_resp_free(&again);
        http_resp_free(&plain);
        http_resp_free(&gz);
    }
}

int main(void)
{
    if (daemon_init(&D, "preview") < 0 || daemon_start(&D, NULL) < 0) {
        fprintf(stderr, "could not start the daemon\n");
        daemon_dump_log(&D);
        CHECK(0, "daemon start");
        return check_report("test_server_preview");
    }
    test_page();
    test_page_gzip();
    test_record_preview();
    test_no_preview();
    test_query_preview();
    if (check_failed)
        daemon_dump_log(&D);
    daemon_stop(&D);
    daemon_cleanup(&D);
    return check_report("test_server_preview");
}
