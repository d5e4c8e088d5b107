/*
 * test_readers_broken.c — the readers on hostile input. Each malformed case asserts the
 * error code, a message that names the problem and, where it applies, the line or byte
 * offset. Then the blind sweeps: every truncation of valid files (each prefix copied to
 * an exact-size buffer so that ASan sees any read past the end), seeded random bytes,
 * seeded byte mutations of valid files, huge header counts, very long lines and numbers,
 * and the read limits. A sweep only demands "a mesh or a clean error".
 */
#include "mesh_io_util.h"
#include "ply_builder.h"

#define OBJ4 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
#define PLY_HEAD(fmt, nv, nf)                                                                 \
    "ply\nformat " fmt " 1.0\nelement vertex " nv "\nproperty float x\nproperty float y\n"    \
    "property float z\nelement face " nf "\nproperty list uchar int vertex_indices\nend_header\n"
#define OFF4 "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n"

static uint64_t rng_state = 0x5eed;
static uint32_t rng(void)
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (uint32_t)(rng_state >> 33);
}

static int sweep_failures;

/* A blind sweep's check: a mesh, or a clean error. */
static void expect_clean(const void *data, size_t size, swkdd_format hint, const char *what)
{
    swkdd_error e;
    swkdd_mesh *m = io_read_exact(data, size, hint, NULL, &e);
    int ok = m ? m->nv > 0 && m->nf > 0 : io_error_is_clean(&e);
    if (!ok && sweep_failures++ < 10)
        CHECK(ok, "%s (%zu bytes, hint %s): code %s \"%s\"", what, size,
              swkdd_format_name(hint), swkdd_error_code_name(e.code), e.text);
    if (m) {
        for (size_t i = 0; i < 3 * m->nf; i++)
            if (m->tri[i] >= m->nv) {
                CHECK(0, "%s: face index out of range after reading", what);
                break;
            }
    }
    swkdd_mesh_free(m);
}

static void test_obj_errors(void)
{
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2 5\n", 0, SWKDD_ERR_PARSE,
                      "line 5: face index 5 out of range (file has 4 vertices)", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 0 1 2\n", 0, SWKDD_ERR_PARSE, "face index 0", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2 3\nf -5 1 2\n", 0, SWKDD_ERR_PARSE, "relative face index -5", 6);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2 99999999999\n", 0, SWKDD_ERR_PARSE, "out of range", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2 99999999999999999999999\n", 0, SWKDD_ERR_PARSE, "too large", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2\n", 0, SWKDD_ERR_PARSE, "face has 2 vertices", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 1\n", 0, SWKDD_ERR_PARSE, "face has 1 vertex", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f\n", 0, SWKDD_ERR_PARSE, "face has 0 vertices", 5);
    EXPECT_TEXT_ERROR("v 1 2\nf 1 1 1\n", 0, SWKDD_ERR_PARSE, "vertex has 2 coordinates", 1);
    EXPECT_TEXT_ERROR("v 0 0 0\nv 1 2 abc\n", 0, SWKDD_ERR_PARSE,
                      "bad vertex coordinate \"abc\"", 2);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 x 2\n", 0, SWKDD_ERR_PARSE, "bad face index \"x\"", 5);
    EXPECT_TEXT_ERROR(OBJ4 "f 1 2a 3\n", 0, SWKDD_ERR_PARSE, "bad face index", 5);
    EXPECT_TEXT_ERROR(OBJ4, 0, SWKDD_ERR_MESH, "no faces", 0);
    /* The offset points at the bad corner. */
    EXPECT_READ_ERROR(OBJ4 "f 1 2 7\n", strlen(OBJ4 "f 1 2 7\n"), 0, SWKDD_ERR_PARSE,
                      "out of range", 5, (long long)strlen(OBJ4 "f 1 2 "));
    /* NaN and Inf parse; only cleaning can tell whether they are referenced. */
    swkdd_error e;
    swkdd_mesh *m = io_read_text("v nan 0 0\nv inf 1 0\nv 0 0 -inf\nf 1 2 3\n", 0, &e);
    CHECK(m && m->nv == 3, "non-finite coordinates parse: %s", m ? "" : e.text);
    swkdd_mesh_free(m);
}

static void test_ply_errors(void)
{
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "4294967295", "1") "0 0 0\n", 0, SWKDD_ERR_PARSE,
                      "line 3: PLY header: vertex element count 4294967295 but the body has 6 bytes", 3);
    EXPECT_TEXT_ERROR(PLY_HEAD("binary_little_endian", "4000000000", "0") "\1\2\3\4", 0,
                      SWKDD_ERR_PARSE, "vertex element count 4000000000", 0);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "4000000000") "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 0,
                      SWKDD_ERR_PARSE, "face element count 4000000000", 0);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "-3", "1"), 0, SWKDD_ERR_PARSE,
                      "negative vertex element count", 3);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "99999999999999999999999", "1"), 0, SWKDD_ERR_PARSE,
                      "too large", 3);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", 0,
                      SWKDD_ERR_PARSE, "end_header", 5);
    EXPECT_TEXT_ERROR("ply\nformat foo 1.0\nend_header\n", 0, SWKDD_ERR_PARSE, "unknown format", 2);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nproperty float x\nend_header\n", 0, SWKDD_ERR_PARSE,
                      "property before any element", 3);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement face 0\nend_header\n", 0, SWKDD_ERR_PARSE,
                      "no vertex element", 0);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                      "property float y\nend_header\n", 0, SWKDD_ERR_PARSE, "x, y or z", 0);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                      "property float y\nproperty float z\nelement face 0\nproperty int a\n"
                      "end_header\n", 0, SWKDD_ERR_PARSE, "vertex_indices", 0);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement face 0\nproperty list float int "
                      "vertex_indices\nend_header\n", 0, SWKDD_ERR_PARSE, "integer type", 4);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement vertex 0\nproperty float128 x\n", 0,
                      SWKDD_ERR_PARSE, "unknown property type", 4);
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nmystery line\n", 0, SWKDD_ERR_PARSE,
                      "unknown line", 3);
    EXPECT_TEXT_ERROR("ply\nend_header\n", 0, SWKDD_ERR_PARSE, "no format line", 0);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", 0,
                      SWKDD_ERR_PARSE, "face index 3 out of range (file has 3 vertices)", 13);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n3 0 1 5000000000\n", 0,
                      SWKDD_ERR_PARSE, "face index 5000000000 out of range", 13);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n"
                      "3 0 1 99999999999999999999999\n", 0, SWKDD_ERR_PARSE, "out of range", 13);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n", 0,
                      SWKDD_ERR_PARSE, "bad face index \"2.5\"", 13);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n2 0 1    \n", 0,
                      SWKDD_ERR_PARSE, "face 1 has 2 vertices", 13);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 0\n0 1 0\n3 0 1\n\n\n\n", 0,
                      SWKDD_ERR_PARSE, "ends inside face record 1 of 1", 0);
    EXPECT_TEXT_ERROR(PLY_HEAD("ascii", "3", "1") "0 0 0\n1 0 zz\n0 1 0\n3 0 1 2\n", 0,
                      SWKDD_ERR_PARSE, "bad vertex coordinate \"zz\"", 11);

    /* Binary: index range, negative index, short list, a 4e9-item list. */
    for (int enc = PB_LE; enc <= PB_BE; enc++) {
        static const struct { int count; int index[3]; const char *part; } faces[] = {
            {3, {0, 1, 3}, "face index 3 out of range"},
            {3, {0, -1, 2}, "face index -1 out of range"},
            {2, {0, 1, 0}, "has 2 vertices"},
            {-1, {0, 0, 0}, "list of 4000000000 items"},
        };
        for (int c = 0; c < 4; c++) {
            pbuf b = {NULL, 0, 0, enc};
            pb_printf(&b, "ply\nformat %s 1.0\nelement vertex 3\nproperty float x\n"
                          "property float y\nproperty float z\nelement face 1\n"
                          "property list uint int vertex_indices\nend_header\n",
                      pb_format_name(enc));
            size_t body = b.size;
            for (int k = 0; k < 9; k++)
                pb_value(&b, "float", k == 3 || k == 7);
            pb_value(&b, "uint", faces[c].count < 0 ? 4000000000.0 : faces[c].count);
            for (int k = 0; k < 3; k++)
                pb_value(&b, "int", faces[c].index[k]);
            long long offset = faces[c].count == 3 && c == 0 ? (long long)(body + 36 + 4 + 8)
                                                             : -1;
            EXPECT_READ_ERROR(b.data, b.size, 0, SWKDD_ERR_PARSE, faces[c].part, 0, offset);
            free(b.data);
        }
    }
}

static void test_stl_errors(void)
{
    pbuf b = {NULL, 0, 0, PB_LE};
    char header[80] = "solid pretend";
    pb_put(&b, header, 80);
    pb_value(&b, "uint", 1000000000);
    for (int i = 0; i < 12 * 50; i++)
        pb_put(&b, "", 1);
    EXPECT_READ_ERROR(b.data, b.size, 0, SWKDD_ERR_PARSE,
                      "byte 80: binary STL claims 1000000000 triangles but the file holds 12",
                      0, 80);
    b.size = 80;
    pb_value(&b, "uint", 4294967295.0);
    EXPECT_READ_ERROR(b.data, b.size, SWKDD_FORMAT_STL, SWKDD_ERR_PARSE,
                      "claims 4294967295 triangles but the file holds 0", 0, 80);
    EXPECT_READ_ERROR(b.data, 60, SWKDD_FORMAT_STL, SWKDD_ERR_FORMAT, "unknown mesh format", 0, -1);
    free(b.data);

    const char *facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                        "vertex 0 1 0\nendloop\nendfacet\n";
    char text[1024];
    snprintf(text, sizeof text, "solid s\n%s", facet);
    EXPECT_TEXT_ERROR(text, 0, SWKDD_ERR_PARSE, "endsolid", 0);
    EXPECT_TEXT_ERROR("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      "endloop\nendfacet\nendsolid\n", 0, SWKDD_ERR_PARSE,
                      "facet has 2 vertices", 2);
    EXPECT_TEXT_ERROR("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 x\n",
                      0, SWKDD_ERR_PARSE, "bad vertex coordinate \"x\"", 5);
    EXPECT_TEXT_ERROR("solid s\nfacet normal 0 0 1\nvertex 0 0 0\n", 0, SWKDD_ERR_PARSE,
                      "expected \"outer\" but found \"vertex\"", 3);
    EXPECT_TEXT_ERROR("solid s\nfacet normal 0 0\nouter loop\n", 0, SWKDD_ERR_PARSE,
                      "bad normal coordinate \"outer\"", 3);
    EXPECT_TEXT_ERROR("solid s\nendsolid s\njunk\n", 0, SWKDD_ERR_PARSE,
                      "expected \"solid\" but found \"junk\"", 3);
    EXPECT_TEXT_ERROR("solid s\nendsolid s\n", 0, SWKDD_ERR_MESH, "no faces", 0);
}

static void test_off_errors(void)
{
    EXPECT_TEXT_ERROR("OFF\n4000000000 1 0\n0 0 0\n", 0, SWKDD_ERR_PARSE,
                      "OFF header: vertex count 4000000000 but the body has", 2);
    EXPECT_TEXT_ERROR("OFF\n3 2000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 0, SWKDD_ERR_PARSE,
                      "face count 2000000000", 2);
    EXPECT_TEXT_ERROR("OFF\n-1 2 0\n", 0, SWKDD_ERR_PARSE, "negative vertex count", 2);
    EXPECT_TEXT_ERROR("OFF\nx 2 0\n", 0, SWKDD_ERR_PARSE, "bad vertex count \"x\"", 2);
    EXPECT_TEXT_ERROR(OFF4 "3 0 1 4\n", 0, SWKDD_ERR_PARSE,
                      "face index 4 out of range (file has 4 vertices)", 7);
    EXPECT_TEXT_ERROR(OFF4 "3 0 1 5000000000\n", 0, SWKDD_ERR_PARSE,
                      "face index 5000000000 out of range", 7);
    EXPECT_TEXT_ERROR(OFF4 "3 0 -1 2\n", 0, SWKDD_ERR_PARSE, "face index -1 out of range", 7);
    EXPECT_TEXT_ERROR(OFF4 "2 0 1\n", 0, SWKDD_ERR_PARSE, "face 0 has 2 vertices", 7);
    EXPECT_TEXT_ERROR(OFF4 "4 0 1 2\n", 0, SWKDD_ERR_PARSE, "face 0 has 3 of its 4 indices", 7);
    EXPECT_TEXT_ERROR("OFF\n2 1 0\n0 0 0\n1 0\n3 0 1 1\n", 0, SWKDD_ERR_PARSE,
                      "vertex 1 has 2 coordinates", 4);
    EXPECT_TEXT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n\n\n\n\n\n\n\n\n\n\n", 0, SWKDD_ERR_PARSE,
                      "the file ends after 2 of 3 vertices", 0);
    EXPECT_TEXT_ERROR("4OFF\n1 0 0\n0 0 0 1\n", 0, SWKDD_ERR_PARSE, "not supported", 1);
    EXPECT_TEXT_ERROR("OFF BINARY\n1 0 0\n", 0, SWKDD_ERR_PARSE, "binary OFF", 1);
}

static void test_generic_errors(void)
{
    EXPECT_READ_ERROR("", 0, 0, SWKDD_ERR_FORMAT, "empty", 0, -1);
    EXPECT_READ_ERROR("", 0, SWKDD_FORMAT_OBJ, SWKDD_ERR_FORMAT, "empty", 0, -1);
    EXPECT_TEXT_ERROR("hello world\n", 0, SWKDD_ERR_FORMAT, "unknown mesh format", 0);
    EXPECT_TEXT_ERROR("<html><body>404</body></html>", SWKDD_FORMAT_PLY, SWKDD_ERR_FORMAT,
                      "ply hint does not fit", 0);
    swkdd_error e;
    CHECK(swkdd_mesh_read(NULL, 10, 0, NULL, &e) == NULL && e.code == SWKDD_ERR_USAGE,
          "NULL data is a usage error");
}

static void test_limits(void)
{
    swkdd_read_limits lim;
    swkdd_read_limits_init(&lim);
    CHECK(lim.max_vertices == 20000000 && lim.max_faces == 40000000, "default limits");
    lim.max_vertices = 3;
    swkdd_error e;
    const char *obj = OBJ4 "f 1 2 3\n";
    swkdd_mesh *m = io_read_exact(obj, strlen(obj), 0, &lim, &e);
    CHECK(!m && e.code == SWKDD_ERR_LIMIT && strstr(e.text, "limit"), "vertex limit: %s", e.text);
    const char *ply = PLY_HEAD("ascii", "4", "1") "0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n";
    m = io_read_exact(ply, strlen(ply), 0, &lim, &e);
    CHECK(!m && e.code == SWKDD_ERR_LIMIT, "PLY vertex limit before reading: %s", e.text);
    swkdd_read_limits_init(&lim);
    lim.max_faces = 1;
    obj = OBJ4 "f 1 2 3 4\n";
    m = io_read_exact(obj, strlen(obj), 0, &lim, &e);
    CHECK(!m && e.code == SWKDD_ERR_LIMIT && strstr(e.text, "triangles"),
          "a quad is two triangles: face limit: %s", e.text);
    lim.max_faces = 2;
    m = io_read_exact(obj, strlen(obj), 0, &lim, &e);
    CHECK(m && m->nf == 2, "exactly at the face limit: %s", m ? "" : e.text);
    swkdd_mesh_free(m);
}

static void test_long_input(void)
{
    /* A 4 MB comment line, a vertex line with 1e6 blanks, a 100k-corner polygon. */
    size_t n = 4u << 20, corners = 100000;
    char *text = malloc(n + 1000000 + 32 * corners + 4096);
    size_t len = 0;
    text[len++] = '#';
    memset(text + len, 'x', n);
    len += n;
    len += (size_t)sprintf(text + len, "\nv 0 0 0");
    memset(text + len, ' ', 1000000);
    len += 1000000;
    len += (size_t)sprintf(text + len, "\n");
    for (size_t i = 1; i < corners; i++)
        len += (size_t)sprintf(text + len, "v %zu %zu 0\n", i, i * i % 7);
    len += (size_t)sprintf(text + len, "f");
    for (size_t i = 1; i <= corners; i++)
        len += (size_t)sprintf(text + len, " %zu", i);
    swkdd_error e;
    swkdd_mesh *m = io_read_exact(text, len, 0, NULL, &e);
    CHECK(m && m->nf == corners - 2, "long lines: %s", m ? "" : e.text);
    swkdd_mesh_free(m);

    /* Numbers of 10,000 digits are refused by length, not truncated. */
    len = (size_t)sprintf(text, "v 1");
    memset(text + len, '0', 10000);
    len += 10000;
    len += (size_t)sprintf(text + len, " 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n");
    EXPECT_READ_ERROR(text, len, 0, SWKDD_ERR_PARSE, "a number of 10001 characters", 1, 2);
    len = (size_t)sprintf(text, "v 0.");
    memset(text + len, '5', 300);
    len += 300;
    len += (size_t)sprintf(text + len, " 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n");
    m = io_read_exact(text, len, 0, NULL, &e);
    CHECK(m && m->xyz[0] == 0.5555555555555556, "a 302-digit number is parsed correctly");
    swkdd_mesh_free(m);
    free(text);
}

/* ---- sweeps ---------------------------------------------------------------------- */

static void sweep_truncations(const char *data, size_t size, const char *what, size_t step)
{
    for (size_t n = 0; n <= size; n += n < 200 || size - n < 200 ? 1 : step)
        for (swkdd_format h = SWKDD_FORMAT_UNKNOWN; h <= SWKDD_FORMAT_OFF; h++)
            expect_clean(data, n, h, what);
}

static void sweep_mutations(const char *data, size_t size, const char *what, int rounds)
{
    char *copy = malloc(size);
    for (int r = 0; r < rounds; r++) {
        memcpy(copy, data, size);
        int flips = 1 + (int)(rng() % 4);
        for (int f = 0; f < flips; f++) {
            static const char interesting[] = {'\0', '\n', ' ', '-', '9', '/', '#', '\xff', 'e'};
            char c = rng() % 2 ? (char)rng() : interesting[rng() % sizeof interesting];
            copy[rng() % size] = c;
        }
        expect_clean(copy, size, SWKDD_FORMAT_UNKNOWN, what);
    }
    free(copy);
}

static void test_sweeps_small(void)
{
    static const char *texts[] = {
        OBJ4 "vt 0 0\nf 1/1 2/1 3/1 4/1\nf -1 -2 -3\n",
        PLY_HEAD("ascii", "4", "2") "0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 3 2\n3 0 1 2\n",
        "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        "vertex 0 1 0\nendloop\nendfacet\nendsolid s\n",
        OFF4 "4 0 1 3 2\n",
        "COFF\n3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2 5 5 5\n",
    };
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        sweep_truncations(texts[i], strlen(texts[i]), texts[i], 1);
        sweep_mutations(texts[i], strlen(texts[i]), texts[i], 3000);
    }
    for (int enc = PB_LE; enc <= PB_BE; enc++) {
        pbuf b = {NULL, 0, 0, enc};
        pb_printf(&b, "ply\nformat %s 1.0\nelement vertex 4\nproperty double y\n"
                      "property float x\nproperty uchar r\nproperty float z\nelement edge 1\n"
                      "property list uchar int v\nelement face 2\nproperty list uint short "
                      "vertex_indices\nproperty float q\nend_header\n", pb_format_name(enc));
        for (int v = 0; v < 4; v++) {
            pb_value(&b, "double", v & 1);
            pb_value(&b, "float", v >> 1);
            pb_value(&b, "uchar", 9);
            pb_value(&b, "float", 0);
        }
        pb_value(&b, "uchar", 2);
        pb_value(&b, "int", 0);
        pb_value(&b, "int", 1);
        for (int f = 0; f < 2; f++) {
            pb_value(&b, "uint", 3);
            for (int k = 0; k < 3; k++)
                pb_value(&b, "short", f + k);
            pb_value(&b, "float", 1);
        }
        expect_clean(b.data, b.size, 0, "binary PLY sweep base");
        sweep_truncations(b.data, b.size, "binary PLY", 1);
        sweep_mutations(b.data, b.size, "binary PLY", 3000);
        free(b.data);
    }
}

static void test_sweeps_skulls(void)
{
    static const char *names[] = {"odedstein_skull_low.obj", "openforge_skull_b.stl"};
    for (int i = 0; i < 2; i++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", check_data_dir(), names[i]);
        size_t size;
        char *data = io_slurp(path, &size);
        CHECK(data != NULL, "cannot read %s", path);
        if (!data)
            continue;
        sweep_truncations(data, size, names[i], size / 60 + 1);
        free(data);
    }
}

static void test_sweeps_random(void)
{
    static const char *prefixes[] = {"", "ply\n", "ply\nformat binary_little_endian 1.0\n",
                                     "solid ", "OFF\n", "v ", "f ", "# c\nv 1 2 3\nf "};
    char *buf = malloc(8192);
    for (int round = 0; round < 1600; round++) {
        const char *prefix = prefixes[round % 8];
        size_t p = strlen(prefix), n = p + rng() % 4096;
        memcpy(buf, prefix, p);
        int texty = round % 3 == 0;
        for (size_t i = p; i < n; i++) {
            static const char alphabet[] = "0123456789 .-e\n/#vfnaif";
            buf[i] = texty ? alphabet[rng() % (sizeof alphabet - 1)] : (char)rng();
        }
        expect_clean(buf, n, (swkdd_format)(round % 5), "random bytes");
    }
    free(buf);
}

int main(void)
{
    test_obj_errors();
    test_ply_errors();
    test_stl_errors();
    test_off_errors();
    test_generic_errors();
    test_limits();
    test_long_input();
    test_sweeps_small();
    test_sweeps_skulls();
    test_sweeps_random();
    CHECK(sweep_failures == 0, "%d sweep inputs gave no mesh and no clean error", sweep_failures);
    return check_report("test_readers_broken");
}
