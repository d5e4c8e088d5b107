/*
 * test_core_oom.c — the descriptor pipeline out of memory: every answer is either the
 * right one, bit for bit, or a clear out-of-memory error; never a crash, a leak (ASan) or
 * a descriptor silently computed from less than it should have been.
 *
 * swkdd_describe_bytes runs with its 1st, 2nd, 3rd, ... allocation failing (our own
 * calls, alloc_faults.h; CHOLMOD, ARPACK and OpenBLAS allocate inside their shared
 * libraries and are not reached) until a run makes fewer allocations than the one that
 * was to fail. Two
 * inputs: a 2,562-vertex sphere over a 2,000-vertex budget, so the reader, welding,
 * cleaning, simplification, the sparse eigensolver (CHOLMOD + block Lanczos) and the
 * descriptor all run; a 162-vertex sphere, which takes the dense LAPACK path; and a
 * sphere with its top quarter cut away, whose border is capped (core/holes.c). Then
 * swkdd_mesh_read alone on every format and encoding: the mesh whole, or the error.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc_faults.h"
#include "check.h"
#include "descriptor_json.h"
#include "meshgen.h"
#include "swkdd.h"

/* Everything `describe --json` writes but the timings, with every double to 17 digits
 * (so that equal texts mean bit-identical values). */
static char *descriptor_text(const swkdd_descriptor *d)
{
    json_t *o = descriptor_to_json(d, NULL, NULL, 0);
    json_object_del(o, "timings_ms");
    char *t = o ? json_dumps(o, JSON_SORT_KEYS | JSON_REAL_PRECISION(17)) : NULL;
    json_decref(o);
    return t;
}

static int same_descriptor(const swkdd_descriptor *d, const char *ref)
{
    char *t = descriptor_text(d);
    int same = t && ref && !strcmp(t, ref);
    free(t);
    return same;
}

static void sweep(const char *what, swkdd_mesh *mesh, const swkdd_params *p)
{
    size_t size = 0;
    char *text = meshgen_obj_text(mesh, &size);
    CHECK(text != NULL, "%s: the OBJ text", what);
    if (!text)
        return;
    swkdd_error e = {0};
    swkdd_descriptor *ref = swkdd_describe_bytes(text, size, SWKDD_FORMAT_UNKNOWN, NULL, p, &e);
    CHECK(ref != NULL, "%s: the reference descriptor: %s", what, e.text);
    char *ref_text = ref ? descriptor_text(ref) : NULL;
    int failures = 0, right = 0;
    long n = 1;
    for (; ref && n < 1000000; n++) {
        alloc_faults_arm(n);
        swkdd_descriptor *d = swkdd_describe_bytes(text, size, SWKDD_FORMAT_UNKNOWN, NULL, p, &e);
        int reached = alloc_faults_reached(n);
        alloc_faults_arm(0);
        if (d) {
            right += same_descriptor(d, ref_text);
            CHECK(same_descriptor(d, ref_text), "%s: allocation %ld failed and the descriptor differs "
                                           "from the reference", what, n);
        } else {
            failures++;
            CHECK(e.code == SWKDD_ERR_NOMEM && strstr(e.text, "memory"),
                  "%s: allocation %ld: error %d \"%s\" is not a clear out-of-memory error", what,
                  n, (int)e.code, e.text);
        }
        swkdd_descriptor_free(d);
        if (!reached)
            break;
    }
    printf("%s: %ld allocations, %d runs refused, %d answered right\n", what, n - 1, failures,
           right);
    CHECK(failures > 10 && n < 1000000, "%s: the sweep ended with refusals (%d of %ld)", what,
          failures, n);
    swkdd_descriptor_free(ref);
    free(ref_text);
    free(text);
}

static int same_mesh(const swkdd_mesh *a, const swkdd_mesh *b)
{
    size_t nv = swkdd_mesh_vertex_count(a), nf = swkdd_mesh_face_count(a);
    return nv == swkdd_mesh_vertex_count(b) && nf == swkdd_mesh_face_count(b) &&
           !memcmp(swkdd_mesh_vertices(a), swkdd_mesh_vertices(b), 3 * nv * sizeof(double)) &&
           !memcmp(swkdd_mesh_faces(a), swkdd_mesh_faces(b), 3 * nf * sizeof(uint32_t));
}

/* Every reader, every encoding: the mesh read whole or an out-of-memory error. */
static void sweep_readers(void)
{
    static const struct {
        swkdd_format f;
        swkdd_encoding enc;
        const char *name;
    } forms[] = {{SWKDD_FORMAT_OBJ, SWKDD_ENCODING_ASCII, "obj"},
                 {SWKDD_FORMAT_PLY, SWKDD_ENCODING_ASCII, "ply ascii"},
                 {SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_LE, "ply binary le"},
                 {SWKDD_FORMAT_PLY, SWKDD_ENCODING_BINARY_BE, "ply binary be"},
                 {SWKDD_FORMAT_STL, SWKDD_ENCODING_ASCII, "stl ascii"},
                 {SWKDD_FORMAT_STL, SWKDD_ENCODING_BINARY_LE, "stl binary"},
                 {SWKDD_FORMAT_OFF, SWKDD_ENCODING_ASCII, "off"}};
    swkdd_mesh *src = meshgen_icosphere(3);
    for (size_t i = 0; src && i < sizeof forms / sizeof forms[0]; i++) {
        char *buf = NULL;
        size_t size = 0;
        swkdd_error e = {0};
        swkdd_mesh *ref = NULL;
        if (swkdd_mesh_write(src, forms[i].f, forms[i].enc, &buf, &size, &e) == 0)
            ref = swkdd_mesh_read(buf, size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
        CHECK(ref != NULL, "%s: the reference read: %s", forms[i].name, e.text);
        int failures = 0;
        long n = 1;
        for (; ref && n < 1000000; n++) {
            alloc_faults_arm(n);
            swkdd_mesh *m = swkdd_mesh_read(buf, size, SWKDD_FORMAT_UNKNOWN, NULL, &e);
            int reached = alloc_faults_reached(n);
            alloc_faults_arm(0);
            if (m)
                CHECK(same_mesh(m, ref), "%s: allocation %ld failed and the mesh differs",
                      forms[i].name, n);
            else
                CHECK(e.code == SWKDD_ERR_NOMEM && strstr(e.text, "memory"),
                      "%s: allocation %ld: error %d \"%s\" is not a clear out-of-memory error",
                      forms[i].name, n, (int)e.code, e.text);
            failures += !m;
            swkdd_mesh_free(m);
            if (!reached)
                break;
        }
        CHECK(failures > 0, "%s: the sweep refused some reads (%d of %ld)", forms[i].name,
              failures, n);
        swkdd_mesh_free(ref);
        free(buf);
    }
    swkdd_mesh_free(src);
}

int main(void)
{
    swkdd_params p;
    swkdd_params_init(&p);
    p.max_vertices = 2000;
    sweep("sparse path, 2,562 vertices over a 2,000 budget", meshgen_icosphere(4), &p);
    swkdd_params_init(&p);
    sweep("dense path, 162 vertices", meshgen_icosphere(2), &p);
    sweep("an open border capped (holes = capped): a sphere without its top quarter",
          meshgen_cut_sphere(3, 0.5), &p);
    sweep_readers();
    return check_report("test_core_oom");
}
