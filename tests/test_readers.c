/*
 * test_readers.c — the mesh readers on valid input: every format's variants written by
 * hand here (polygons, negative indices, f a/b/c, PLY with odd property orders and extra
 * elements in all three encodings, binary STL whose header says "solid", OFF flavours),
 * format detection and names, the real skulls in data/skulls against the counts in their
 * ATTRIBUTION.md, and every saved regression input under tests/corpus/regress/ (each must
 * give a mesh or a clean error). Welding and the number parser: test_weld_numbers.c.
 */
#include "mesh_io_util.h"
#include "ply_builder.h"
#include "read_internal.h"

#include <dirent.h>
#include <math.h>

static int same_doubles(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

static int same_tris(const swkdd_mesh *m, const uint32_t *want, size_t nf)
{
    return m->nf == nf && memcmp(m->tri, want, 3 * nf * sizeof *want) == 0;
}

static const double unit_square[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

/* ---- OBJ ------------------------------------------------------------------------- */

static void test_obj_basic(void)
{
    swkdd_error e;
    swkdd_mesh *m = io_read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
                                 SWKDD_FORMAT_UNKNOWN, &e);
    CHECK(m != NULL, "quad OBJ: %s", e.text);
    if (!m)
        return;
    uint32_t want[] = {0, 1, 2, 0, 2, 3};
    CHECK(m->nv == 4 && same_doubles(m->xyz, unit_square, 12), "quad vertices");
    CHECK(same_tris(m, want, 2), "quad fan-triangulated into (1 2 3) (1 3 4)");
    CHECK(m->format == SWKDD_FORMAT_OBJ && m->vertices_read == 4, "format and records");
    swkdd_mesh_free(m);
}

static void test_obj_statements(void)
{
    const char *text =
        "# a comment\r\n"
        "mtllib skull.mtl\r\n"
        "o skull\r\n"
        "\r\n"
        "g part1\r\n"
        "v 0 0 0 1.0\r\n"            /* w column */
        "v\t1 0 0 0.5 0.5 0.5\r\n"   /* vertex colour */
        "v 1 1 0\r\n"
        "   v 0 1 0   \r\n"
        "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvn 0 0 1\r\n"
        "usemtl bone\r\n"
        "s off\r\n"
        "f 1/1/1 2/2/1 3/3/1\r\n"
        "f 1//1 3//1 4//1\r\n"
        "l 1 2\r\np 3\r\n"
        "f -4/1 -2/3 -1/2";          /* no final newline; relative indices */
    swkdd_error e;
    swkdd_mesh *m = io_read_text(text, SWKDD_FORMAT_UNKNOWN, &e);
    CHECK(m != NULL, "OBJ with every statement: %s", e.text);
    if (!m)
        return;
    uint32_t want[] = {0, 1, 2, 0, 2, 3, 0, 2, 3};
    CHECK(m->nv == 4 && same_doubles(m->xyz, unit_square, 12), "vertices, extra columns ignored");
    CHECK(same_tris(m, want, 3), "f a/b/c, f a//c, negative indices");
    swkdd_mesh_free(m);
}

static void test_obj_negative_and_forward(void)
{
    swkdd_error e;
    /* Relative indices count from the vertices read so far. */
    swkdd_mesh *m = io_read_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf -4 -2 -1\n",
                                 SWKDD_FORMAT_OBJ, &e);
    CHECK(m != NULL, "relative indices: %s", e.text);
    if (m) {
        uint32_t want[] = {0, 1, 2, 0, 2, 3};
        CHECK(same_tris(m, want, 2), "relative indices resolved at their line");
        swkdd_mesh_free(m);
    }
    /* A positive index may point at a vertex defined later in the file. */
    m = io_read_text("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 1 1 0\n", SWKDD_FORMAT_OBJ, &e);
    CHECK(m != NULL && m->nf == 1, "forward reference: %s", m ? "" : e.text);
    swkdd_mesh_free(m);
}

static void test_obj_seam_weld(void)
{
    /* Two triangles split along a UV seam: the shared edge's vertices are repeated. */
    const char *text = "v 0 0 0\nv 1 0 0\nv 1 1 0\n"
                       "v 0 0 0\nv 1 1 0\nv 0 1 0\n"
                       "vt 0 0\nf 1/1 2/1 3/1\nf 4/1 5/1 6/1\n";
    swkdd_error e;
    swkdd_mesh *m = io_read_text(text, SWKDD_FORMAT_UNKNOWN, &e);
    CHECK(m != NULL, "seam OBJ: %s", e.text);
    if (!m)
        return;
    uint32_t want[] = {0, 1, 2, 0, 2, 3};
    CHECK(m->nv == 4 && m->vertices_read == 6, "seam welded: %zu of %zu", m->nv,
          m->vertices_read);
    CHECK(same_tris(m, want, 2) && same_doubles(m->xyz, unit_square, 12), "seam renumbered");
    swkdd_mesh_free(m);
}

static void test_obj_numbers(void)
{
    swkdd_error e;
    swkdd_mesh *m = io_read_text("v 1e3 -.5 +2.\nv 1.5E-3 0x1p-2 -0\nv nan inf -Infinity\n"
                                 "f 1 2 3\n", SWKDD_FORMAT_OBJ, &e);
    CHECK(m != NULL, "number forms: %s", e.text);
    if (!m)
        return;
    const double *x = m->xyz;
    CHECK(x[0] == 1000 && x[1] == -0.5 && x[2] == 2 && x[3] == 1.5e-3 && x[4] == 0.25,
          "decimal and hex forms");
    CHECK(x[5] == 0 && signbit(x[5]), "-0 kept as -0.0");
    CHECK(isnan(x[6]) && isinf(x[7]) && x[7] > 0 && isinf(x[8]) && x[8] < 0,
          "nan and inf are parsed (cleaning decides about them)");
    swkdd_mesh_free(m);
}

/* ---- PLY ------------------------------------------------------------------------- */

static const double ply_xyz[4][3] = {{0.5, -2, 1.25}, {3, 0, -1}, {-0.75, 4, 2}, {1, 1, 1}};

/* A PLY file with every oddity at once: elements before and after, vertex properties in a
 * strange order with extra ones (and optionally a list among them), face properties
 * around the index list, vertex_index instead of vertex_indices. */
static pbuf odd_ply(int encoding, int vertex_list, int crlf)
{
    pbuf b = {NULL, 0, 0, encoding};
    const char *nl = crlf ? "\r\n" : "\n";
    pb_printf(&b, "ply%sformat %s 1.0%scomment test file%sobj_info nothing%s", nl,
              pb_format_name(encoding), nl, nl, nl);
    pb_printf(&b, "element edge 2%sproperty int vertex1%sproperty int vertex2%s", nl, nl, nl);
    pb_printf(&b, "element vertex 4%sproperty float z%sproperty uchar red%s"
                  "property double x%s", nl, nl, nl, nl);
    if (vertex_list)
        pb_printf(&b, "property list uchar float uv%s", nl);
    pb_printf(&b, "property short nx%sproperty float y%s", nl, nl);
    pb_printf(&b, "element face 2%sproperty int flags%sproperty list ushort int vertex_index%s"
                  "property list uchar float texcoord%s", nl, nl, nl, nl);
    pb_printf(&b, "element material 1%sproperty list int uchar name%s"
                  "property float shininess%send_header%s", nl, nl, nl, nl);
    for (int i = 0; i < 2; i++) {
        pb_value(&b, "int", i);
        pb_value(&b, "int", i + 1);
        pb_end_record(&b);
    }
    for (int i = 0; i < 4; i++) {
        pb_value(&b, "float", ply_xyz[i][2]);
        pb_value(&b, "uchar", 200);
        pb_value(&b, "double", ply_xyz[i][0]);
        if (vertex_list) {
            pb_value(&b, "uchar", i % 3);
            for (int k = 0; k < i % 3; k++)
                pb_value(&b, "float", 0.25 * k);
        }
        pb_value(&b, "short", -1);
        pb_value(&b, "float", ply_xyz[i][1]);
        pb_end_record(&b);
    }
    const int faces[2][5] = {{4, 0, 1, 2, 3}, {3, 3, 2, 0, 0}};
    for (int f = 0; f < 2; f++) {
        pb_value(&b, "int", 7);
        for (int k = 0; k <= faces[f][0]; k++)
            pb_value(&b, k ? "int" : "ushort", faces[f][k]);
        pb_value(&b, "uchar", 2);
        pb_value(&b, "float", 0.5);
        pb_value(&b, "float", 0.5);
        pb_end_record(&b);
    }
    pb_value(&b, "int", 3);
    for (int k = 0; k < 3; k++)
        pb_value(&b, "uchar", 'a' + k);
    pb_value(&b, "float", 12);
    pb_end_record(&b);
    return b;
}

static void test_ply_odd_layouts(void)
{
    static const uint32_t want[] = {0, 1, 2, 0, 2, 3, 3, 2, 0};
    for (int enc = 0; enc < 3; enc++)
        for (int vertex_list = 0; vertex_list < 2; vertex_list++)
            for (int crlf = 0; crlf < 2; crlf++) {
                pbuf b = odd_ply(enc, vertex_list, crlf);
                swkdd_error e;
                swkdd_mesh *m = io_read_exact(b.data, b.size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
                CHECK(m != NULL, "odd PLY %s list=%d crlf=%d: %s", pb_format_name(enc),
                      vertex_list, crlf, e.text);
                if (m) {
                    CHECK(m->format == SWKDD_FORMAT_PLY, "detected as PLY");
                    CHECK(m->nv == 4 && same_doubles(m->xyz, &ply_xyz[0][0], 12),
                          "odd PLY %s list=%d: x, y, z found among the other properties",
                          pb_format_name(enc), vertex_list);
                    CHECK(same_tris(m, want, 3), "odd PLY %s: faces", pb_format_name(enc));
                }
                swkdd_mesh_free(m);
                free(b.data);
            }
}

static const char *const scalar_types[] = {"char",   "uchar", "short",   "ushort",
                                           "int",    "uint",  "float",   "double",
                                           "int8",   "uint8", "int16",   "uint16",
                                           "int32",  "uint32", "float32", "float64"};
#define N_SCALAR_TYPES (sizeof scalar_types / sizeof scalar_types[0])

static pbuf typed_ply(int enc, const char *coord, const char *count, const char *index)
{
    pbuf b = {NULL, 0, 0, enc};
    pb_printf(&b, "ply\nformat %s 1.0\nelement vertex 4\nproperty %s x\nproperty %s y\n"
                  "property %s z\nelement face 1\nproperty list %s %s vertex_indices\n"
                  "end_header\n", pb_format_name(enc), coord, coord, coord, count, index);
    for (int i = 0; i < 4; i++) {
        for (int k = 0; k < 3; k++)
            pb_value(&b, coord, unit_square[3 * i + k]);
        pb_end_record(&b);
    }
    pb_value(&b, count, 4);
    for (int k = 0; k < 4; k++)
        pb_value(&b, index, k);
    pb_end_record(&b);
    return b;
}

static void test_ply_types(void)
{
    static const uint32_t want[] = {0, 1, 2, 0, 2, 3};
    int failures = 0;
    for (int enc = 0; enc < 3; enc++)
        for (size_t c = 0; c < N_SCALAR_TYPES; c++)
            for (size_t i = 0; i < N_SCALAR_TYPES * N_SCALAR_TYPES; i++) {
                const char *count = scalar_types[i / N_SCALAR_TYPES];
                const char *index = scalar_types[i % N_SCALAR_TYPES];
                if (pb_is_real(count) || pb_is_real(index))
                    continue;
                pbuf b = typed_ply(enc, scalar_types[c], count, index);
                swkdd_error e;
                swkdd_mesh *m = io_read_exact(b.data, b.size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
                int ok = m && m->nv == 4 && same_doubles(m->xyz, unit_square, 12) &&
                         same_tris(m, want, 2);
                if (!ok && failures++ < 5)
                    CHECK(ok, "PLY %s coords %s, list %s %s: %s", pb_format_name(enc),
                          scalar_types[c], count, index, m ? "wrong mesh" : e.text);
                swkdd_mesh_free(m);
                free(b.data);
            }
    CHECK(failures == 0, "%d PLY type combinations failed", failures);
}

static void test_ply_no_final_newline(void)
{
    /* 5 body bytes for 3 values: below "2 bytes a value" but valid, so the count check
     * must not refuse it; the read fails later, and only for having no faces. */
    EXPECT_TEXT_ERROR("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n0 0 0", 0,
                      SWKDD_ERR_MESH, "no faces", 0);
}

static void test_ply_face_first(void)
{
    const char *text = "ply\nformat ascii 1.0\nelement face 1\n"
                       "property list uchar int vertex_indices\nelement vertex 3\n"
                       "property float x\nproperty float y\nproperty float z\nend_header\n"
                       "3 2 1 0\n0 0 0\n1 0 0\n0 1 0\n";
    swkdd_error e;
    swkdd_mesh *m = io_read_text(text, SWKDD_FORMAT_UNKNOWN, &e);
    CHECK(m && m->nv == 3 && m->nf == 1 && m->tri[0] == 2, "faces before vertices: %s",
          m ? "" : e.text);
    swkdd_mesh_free(m);
}

/* ---- STL ------------------------------------------------------------------------- */

static void test_stl_ascii(void)
{
    const char *text = "solid test part\n"
                       "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n"
                       "      vertex 1 0 0\n      vertex 1 1 0\n    endloop\n  endfacet\n"
                       "  FACET NORMAL 0 0 1\r\n    OUTER LOOP\r\n      VERTEX 0 0 0\r\n"
                       "      VERTEX 1 1 0\r\n      VERTEX 0 1 0\r\n    ENDLOOP\r\n  ENDFACET\r\n"
                       "endsolid test part\n"
                       "solid second\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\n"
                       "vertex 0 1 0\nvertex 0 0 5\nendloop\nendfacet\nendsolid";
    swkdd_error e;
    swkdd_mesh *m = io_read_text(text, SWKDD_FORMAT_UNKNOWN, &e);
    CHECK(m != NULL, "ascii STL: %s", e.text);
    if (!m)
        return;
    uint32_t want[] = {0, 1, 2, 0, 2, 3, 0, 3, 4};
    CHECK(m->format == SWKDD_FORMAT_STL && m->vertices_read == 9, "9 corner records");
    CHECK(m->nv == 5 && same_doubles(m->xyz, unit_square, 12), "corners welded to %zu", m->nv);
    CHECK(same_tris(m, want, 3), "two solids, case-insensitive keywords");
    swkdd_mesh_free(m);
}

static void put_f32(pbuf *b, float f) { pb_value(b, "float", f); }

static pbuf binary_stl(const char *header, uint32_t claimed, int triangles, size_t trailing)
{
    pbuf b = {NULL, 0, 0, PB_LE};
    char h[80];
    memset(h, 0, sizeof h);
    memcpy(h, header, strlen(header));
    pb_put(&b, h, 80);
    pb_value(&b, "uint", claimed);
    const int corners[2][3] = {{0, 1, 2}, {0, 2, 3}};
    for (int t = 0; t < triangles; t++) {
        for (int k = 0; k < 3; k++)
            put_f32(&b, k == 2 ? 1.0f : 0.0f);
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++)
                put_f32(&b, (float)unit_square[3 * corners[t % 2][c] + k]);
        pb_put(&b, "\0\0", 2);
    }
    for (size_t i = 0; i < trailing; i++)
        pb_put(&b, "\0", 1);
    return b;
}

static void test_stl_binary(void)
{
    static const char *headers[] = {"solid looks like ascii but is binary", "Exported from X",
                                    "solid"};
    uint32_t want[] = {0, 1, 2, 0, 2, 3};
    for (int h = 0; h < 3; h++)
        for (size_t trailing = 0; trailing < 2; trailing++) {
            pbuf b = binary_stl(headers[h], 2, 2, trailing * 7);
            swkdd_error e;
            CHECK(swkdd_detect_format(b.data, b.size) == SWKDD_FORMAT_STL, "binary STL detected");
            swkdd_mesh *m = io_read_exact(b.data, b.size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
            CHECK(m != NULL, "binary STL \"%s\" + %zu bytes: %s", headers[h], trailing * 7, e.text);
            if (m) {
                CHECK(m->nv == 4 && m->vertices_read == 6 && same_tris(m, want, 2),
                      "binary STL welded");
                CHECK(same_doubles(m->xyz, unit_square, 12), "binary STL coordinates");
            }
            swkdd_mesh_free(m);
            free(b.data);
        }
}

/* ---- OFF ------------------------------------------------------------------------- */

static void test_off_variants(void)
{
    static const char *files[] = {
        "OFF\n# a comment\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n3 0 2 3\n",
        "OFF 4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n3 0 2 3 0 255 0\n",
        "COFF\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 1 1 1 1\n0 1 0 9 9 9 9\n"
        "4 0 1 2 3\n3 0 2 3\n",
        "NOFF\r\n4 2 6\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n1 1 0 0 0 1\r\n0 1 0 0 0 1\r\n"
        "4 0 1 2 3\r\n\r\n# trailing comment\r\n3 0 2 3\r\n",
        "# leading comment\n\nSTCOFF\n4 2 0 # counts\n0 0 0 0 0 1 1 1 1\n1 0 0 1 0 1 1 1 1\n"
        "1 1 0 1 1 1 1 1 1\n0 1 0 0 1 1 1 1 1\n4 0 1 2 3\n3 0 2 3",
    };
    uint32_t want[] = {0, 1, 2, 0, 2, 3, 0, 2, 3};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        swkdd_error e;
        swkdd_mesh *m = io_read_text(files[i], SWKDD_FORMAT_UNKNOWN, &e);
        CHECK(m != NULL, "OFF variant %zu: %s", i, e.text);
        if (!m)
            continue;
        CHECK(m->format == SWKDD_FORMAT_OFF, "OFF variant %zu detected", i);
        CHECK(m->nv == 4 && same_doubles(m->xyz, unit_square, 12), "OFF %zu vertices", i);
        CHECK(same_tris(m, want, 3), "OFF %zu faces", i);
        swkdd_mesh_free(m);
    }
    /* Without the keyword line only the hint says it is OFF. */
    const char *bare = "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    CHECK(swkdd_detect_format(bare, strlen(bare)) == SWKDD_FORMAT_UNKNOWN, "bare OFF ambiguous");
    swkdd_error e;
    swkdd_mesh *m = io_read_text(bare, SWKDD_FORMAT_OFF, &e);
    CHECK(m && m->nf == 1, "bare OFF with the hint: %s", m ? "" : e.text);
    swkdd_mesh_free(m);
    EXPECT_TEXT_ERROR(bare, SWKDD_FORMAT_UNKNOWN, SWKDD_ERR_FORMAT, "unknown mesh format", 0);
}

/* ---- detection, names ------------------------------------------------------------ */

static void test_detection_and_names(void)
{
    CHECK(swkdd_format_from_name("ply") == SWKDD_FORMAT_PLY, "ply");
    CHECK(swkdd_format_from_name(".PLY") == SWKDD_FORMAT_PLY, ".PLY");
    CHECK(swkdd_format_from_name("x.ply") == SWKDD_FORMAT_PLY, "x.ply");
    CHECK(swkdd_format_from_name("dir/skull.Stl") == SWKDD_FORMAT_STL, "dir/skull.Stl");
    CHECK(swkdd_format_from_name("a.obj") == SWKDD_FORMAT_OBJ, "a.obj");
    CHECK(swkdd_format_from_name("OFF") == SWKDD_FORMAT_OFF, "OFF");
    CHECK(swkdd_format_from_name("dir.off/file") == SWKDD_FORMAT_UNKNOWN, "dot in a directory");
    CHECK(swkdd_format_from_name("skull.ply.gz") == SWKDD_FORMAT_UNKNOWN, "gz");
    CHECK(swkdd_format_from_name("") == SWKDD_FORMAT_UNKNOWN, "empty name");
    CHECK(swkdd_format_from_name(NULL) == SWKDD_FORMAT_UNKNOWN, "NULL name");
    for (swkdd_format f = SWKDD_FORMAT_OBJ; f <= SWKDD_FORMAT_OFF; f++)
        CHECK(swkdd_format_from_name(swkdd_format_name(f)) == f, "name round trip %d", f);
    CHECK(strcmp(swkdd_format_name(SWKDD_FORMAT_UNKNOWN), "unknown") == 0, "unknown name");

    static const struct { const char *text; swkdd_format want; } cases[] = {
        {"ply\nformat ascii 1.0\n", SWKDD_FORMAT_PLY},
        {"ply\r\nformat ascii 1.0\r\n", SWKDD_FORMAT_PLY},
        {"\xEF\xBB\xBFply\n", SWKDD_FORMAT_PLY},
        {"solid x\nfacet normal 0 0 0\n", SWKDD_FORMAT_STL},
        {"  solid\n\n  endsolid\n", SWKDD_FORMAT_STL},
        {"OFF\n", SWKDD_FORMAT_OFF},
        {"# c\nCOFF\n", SWKDD_FORMAT_OFF},
        {"4OFF\n", SWKDD_FORMAT_OFF}, /* detected, then refused by the reader */
        {"# header\n\nv 1 2 3\n", SWKDD_FORMAT_OBJ},
        {"mtllib a.mtl\nv 1 2 3\n", SWKDD_FORMAT_OBJ},
        {"f 1 2 3\n", SWKDD_FORMAT_OBJ},
        {"solid name\nv 1 2 3\n", SWKDD_FORMAT_UNKNOWN},
        {"hello world\n", SWKDD_FORMAT_UNKNOWN},
        {"plyx\n", SWKDD_FORMAT_UNKNOWN},
        {"", SWKDD_FORMAT_UNKNOWN},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        CHECK(swkdd_detect_format(cases[i].text, strlen(cases[i].text)) == cases[i].want,
              "detect \"%s\" as %s", cases[i].text, swkdd_format_name(cases[i].want));
    /* Content wins over a wrong hint. */
    swkdd_error e;
    swkdd_mesh *m = io_read_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", SWKDD_FORMAT_PLY, &e);
    CHECK(m && m->format == SWKDD_FORMAT_OBJ, "content beats a wrong hint");
    swkdd_mesh_free(m);
}

/* ---- the real skulls and the regression corpus ---------------------------------- */

static void test_skulls(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/ATTRIBUTION.md", check_data_dir());
    size_t size;
    char *doc = io_slurp(path, &size);
    CHECK(doc != NULL, "cannot read %s", path);
    if (!doc)
        return;
    doc = realloc(doc, size + 1);
    doc[size] = '\0';
    int files = 0;
    for (char *line = strtok(doc, "\n"); line; line = strtok(NULL, "\n")) {
        char name[128], count[32];
        if (sscanf(line, "| %127[^ |] | %31[0-9,] |", name, count) != 2)
            continue;
        size_t want = 0;
        for (char *c = count; *c; c++)
            if (*c != ',')
                want = 10 * want + (size_t)(*c - '0');
        snprintf(path, sizeof path, "%s/%s", check_data_dir(), name);
        size_t n;
        char *data = io_slurp(path, &n);
        CHECK(data != NULL, "cannot read %s", path);
        if (!data)
            continue;
        swkdd_error e;
        swkdd_mesh *m = swkdd_mesh_read(data, n, SWKDD_FORMAT_UNKNOWN, NULL, &e);
        CHECK(m != NULL, "%s: %s", name, e.text);
        if (m) {
            CHECK(m->nv == want, "%s: %zu vertices after weld, ATTRIBUTION.md says %zu", name,
                  m->nv, want);
            CHECK(m->format == swkdd_format_from_name(name), "%s detected as %s", name,
                  swkdd_format_name(m->format));
            if (m->format == SWKDD_FORMAT_STL)
                CHECK(m->vertices_read == 3 * m->nf, "%s: 3 records per STL triangle", name);
            size_t bad = 0;
            for (size_t i = 0; i < 3 * m->nf; i++)
                bad += m->tri[i] >= m->nv;
            CHECK(bad == 0, "%s: %zu face indices out of range", name, bad);
        }
        swkdd_mesh_free(m);
        free(data);
        files++;
    }
    CHECK(files >= 9, "only %d skulls listed in ATTRIBUTION.md", files);
    free(doc);
}

static void test_corpus_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return; /* a corpus directory is optional */
    struct dirent *ent;
    while ((ent = readdir(d))) {
        if (ent->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, ent->d_name);
        size_t n;
        char *data = io_slurp(path, &n);
        if (!data)
            continue;
        swkdd_format hint = swkdd_format_from_name(ent->d_name);
        for (swkdd_format h = SWKDD_FORMAT_UNKNOWN; h <= SWKDD_FORMAT_OFF; h++) {
            swkdd_error e;
            swkdd_mesh *m = io_read_exact(data, n, h == SWKDD_FORMAT_UNKNOWN ? hint : h, NULL, &e);
            CHECK(m != NULL || io_error_is_clean(&e), "%s: unclean error %d \"%s\"", path,
                  e.code, e.text);
            swkdd_mesh_free(m);
        }
        free(data);
    }
    closedir(d);
}

int main(void)
{
    test_obj_basic();
    test_obj_statements();
    test_obj_negative_and_forward();
    test_obj_seam_weld();
    test_obj_numbers();
    test_ply_odd_layouts();
    test_ply_types();
    test_ply_face_first();
    test_ply_no_final_newline();
    test_stl_ascii();
    test_stl_binary();
    test_off_variants();
    test_detection_and_names();
    test_skulls();
    test_corpus_dir("tests/corpus/regress");
    test_corpus_dir("tests/corpus/broken");
    return check_report("test_readers");
}
