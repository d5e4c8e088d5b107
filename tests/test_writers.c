/*
 * test_writers.c — swkdd_mesh_write in every format and encoding, checked by reading the
 * output back: the format must be detected from the bytes alone, and the coordinates and
 * faces must come back bit-identical (after welding). STL holds float32, so there the
 * expectation is the float-rounded mesh, which is exact for the STL skulls (ASCII STL
 * keeps doubles, but like all STL only the referenced vertices in corner order). Covers
 * awkward doubles (-0.0, subnormals, DBL_MAX, 0.1, 1/3), non-finite values, every skull
 * in data/skulls, and the writer's usage errors.
 */
#include "mesh_io_util.h"

#include <dirent.h>
#include <float.h>
#include <math.h>

typedef struct {
    swkdd_format format;
    swkdd_encoding encoding;
    const char *name;
} target;

static const target targets[] = {
    {SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, "obj"},
    {SWKDD_FORMAT_PLY, SWKDD_ENCODING_ASCII, "ply ascii"},
    {SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, "ply binary_little_endian"},
    {SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_BE, "ply binary_big_endian"},
    {SWKDD_FORMAT_STL, SWKDD_ENCODING_ASCII, "stl ascii"},
    {SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_LE, "stl binary"},
    {SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_BE, "stl binary (BE ignored)"},
    {SWKDD_FORMAT_OFF, SWKDD_ENCODING_ASCII, "off"},
    {SWKDD_FORMAT_OBJ, SWKDD_ENCODING_BINARY_LE, "obj (encoding ignored)"},
};
#define N_TARGETS (sizeof targets / sizeof targets[0])

static swkdd_mesh *round_trip(const swkdd_mesh *m, const target *t, swkdd_error *e)
{
    char *out = NULL;
    size_t size = 0;
    if (swkdd_mesh_write(m, t->format, t->encoding, &out, &size, e) < 0)
        return NULL;
    CHECK(swkdd_detect_format(out, size) == t->format, "%s output detected as %s", t->name,
          swkdd_format_name(swkdd_detect_format(out, size)));
    if (t->format == SWKDD_FORMAT_STL && t->encoding != SWKDD_ENCODING_ASCII)
        CHECK(size == 84 + 50 * m->nf && memcmp(out, "solid", 5) != 0,
              "binary STL: size rule and a header that does not say solid");
    swkdd_mesh *back = io_read_exact(out, size, SWKDD_FORMAT_UNKNOWN, NULL, e);
    free(out);
    return back;
}

/* The mesh as STL must store it: float coordinates, welded again (floats may merge). */
static swkdd_mesh *as_float_mesh(const swkdd_mesh *m)
{
    swkdd_mesh *f = swkdd_mesh_copy(m);
    for (size_t i = 0; i < 3 * f->nv; i++)
        f->xyz[i] = (double)(float)f->xyz[i];
    swkdd_mesh_weld(f, NULL);
    return f;
}

/* Same vertex list and faces, bit for bit. */
static int identical(const swkdd_mesh *a, const swkdd_mesh *b)
{
    return a->nv == b->nv && a->nf == b->nf &&
           memcmp(a->xyz, b->xyz, 3 * a->nv * sizeof *a->xyz) == 0 &&
           memcmp(a->tri, b->tri, 3 * a->nf * sizeof *a->tri) == 0;
}

/* Same triangles corner by corner (STL loses unreferenced vertices and their order). */
static int same_corners(const swkdd_mesh *a, const swkdd_mesh *b)
{
    if (a->nf != b->nf)
        return 0;
    for (size_t i = 0; i < 3 * a->nf; i++)
        if (memcmp(a->xyz + 3 * (size_t)a->tri[i], b->xyz + 3 * (size_t)b->tri[i], 24) != 0)
            return 0;
    return 1;
}

static void check_round_trip(const swkdd_mesh *m, const char *what)
{
    for (size_t k = 0; k < N_TARGETS; k++) {
        const target *t = &targets[k];
        swkdd_error e;
        swkdd_mesh *back = round_trip(m, t, &e);
        CHECK(back != NULL, "%s through %s: %s", what, t->name, e.text);
        if (!back)
            continue;
        CHECK(back->format == t->format, "%s through %s: format", what, t->name);
        if (t->format == SWKDD_FORMAT_STL && t->encoding == SWKDD_ENCODING_ASCII) {
            CHECK(same_corners(m, back), "%s through %s: corners are bit-identical", what,
                  t->name);
        } else if (t->format == SWKDD_FORMAT_STL) {
            swkdd_mesh *f = as_float_mesh(m);
            CHECK(same_corners(f, back), "%s through %s: corners are the float-rounded input",
                  what, t->name);
            swkdd_mesh_free(f);
        } else {
            CHECK(identical(m, back), "%s through %s: bit-identical (%zu/%zu vertices, "
                  "%zu/%zu faces)", what, t->name, back->nv, m->nv, back->nf, m->nf);
        }
        swkdd_mesh_free(back);
    }
}

static void test_awkward_values(void)
{
    const double xyz[] = {-0.0, 5e-324, DBL_MAX,  0.1, 1.0 / 3, -DBL_MIN, 1e300, -1e-300,
                          123456789.123456789, 2.5, 0.0, -7, 1, 2, 3};
    const uint32_t tri[] = {0, 1, 2, 2, 3, 4, 4, 0, 1};
    swkdd_mesh *m = swkdd_mesh_new(xyz, 5, tri, 3, NULL);
    check_round_trip(m, "awkward doubles");
    /* -0.0 must come back as -0.0, not merely equal to zero. */
    char *out;
    size_t size;
    swkdd_mesh_write(m, SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, &out, &size, NULL);
    CHECK(strstr(out, "v -0 ") != NULL, "-0.0 written with its sign");
    CHECK(strstr(out, " 0.1 ") != NULL || strstr(out, " 0.1\n") != NULL,
          "0.1 written in its short form");
    free(out);
    swkdd_mesh_free(m);
}

static void test_non_finite(void)
{
    const double xyz[] = {NAN, 0, 0, INFINITY, 1, 0, 0, -INFINITY, 1};
    const uint32_t tri[] = {0, 1, 2};
    swkdd_mesh *m = swkdd_mesh_new(xyz, 3, tri, 1, NULL);
    for (size_t k = 0; k < N_TARGETS; k++) {
        swkdd_error e;
        swkdd_mesh *back = round_trip(m, &targets[k], &e);
        CHECK(back != NULL, "non-finite through %s: %s", targets[k].name, e.text);
        if (back) {
            const double *x = back->xyz + 3 * (size_t)back->tri[0];
            const double *y = back->xyz + 3 * (size_t)back->tri[1];
            const double *z = back->xyz + 3 * (size_t)back->tri[2];
            CHECK(isnan(x[0]) && isinf(y[0]) && y[0] > 0 && isinf(z[1]) && z[1] < 0,
                  "nan and inf survive %s", targets[k].name);
        }
        swkdd_mesh_free(back);
    }
    swkdd_mesh_free(m);
}

static void test_usage_errors(void)
{
    const double xyz[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint32_t tri[] = {0, 1, 2};
    swkdd_mesh *m = swkdd_mesh_new(xyz, 3, tri, 1, NULL);
    char *out = NULL;
    size_t size = 0;
    swkdd_error e;
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_UNKNOWN, 0, &out, &size, &e) < 0 &&
          e.code == SWKDD_ERR_USAGE, "unknown format refused");
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_PLY, (swkdd_encoding)7, &out, &size, &e) < 0 &&
          e.code == SWKDD_ERR_USAGE, "unknown encoding refused");
    CHECK(swkdd_mesh_write(NULL, SWKDD_FORMAT_PLY, 0, &out, &size, &e) < 0 &&
          e.code == SWKDD_ERR_USAGE, "NULL mesh refused");
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_PLY, 0, NULL, &size, &e) < 0, "NULL out refused");
    CHECK(swkdd_mesh_write(m, SWKDD_FORMAT_OFF, 0, &out, &size, &e) == 0 && out &&
          strlen(out) == size && strncmp(out, "OFF\n3 1 0\n", 10) == 0, "OFF header");
    free(out);
    swkdd_mesh_free(m);
}

static void test_skulls(void)
{
    DIR *d = opendir(check_data_dir());
    CHECK(d != NULL, "cannot open %s", check_data_dir());
    if (!d)
        return;
    struct dirent *ent;
    int skulls = 0;
    while ((ent = readdir(d))) {
        swkdd_format f = swkdd_format_from_name(ent->d_name);
        if (f == SWKDD_FORMAT_UNKNOWN)
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", check_data_dir(), ent->d_name);
        size_t n;
        char *data = io_slurp(path, &n);
        swkdd_error e;
        swkdd_mesh *m = data ? swkdd_mesh_read(data, n, f, NULL, &e) : NULL;
        CHECK(m != NULL, "%s: %s", path, data ? e.text : "unreadable");
        free(data);
        if (!m)
            continue;
        check_round_trip(m, ent->d_name);
        if (f == SWKDD_FORMAT_STL) { /* float input: STL round trips are exact too */
            swkdd_mesh *back = round_trip(m, &targets[5], &e);
            CHECK(back && identical(m, back), "%s through binary STL is identical",
                  ent->d_name);
            swkdd_mesh_free(back);
        }
        swkdd_mesh_free(m);
        skulls++;
    }
    closedir(d);
    CHECK(skulls >= 9, "only %d skulls in %s", skulls, check_data_dir());
}

int main(void)
{
    test_awkward_values();
    test_non_finite();
    test_usage_errors();
    test_skulls();
    return check_report("test_writers");
}
