/*
 * bench_mesh.c — speed of cleaning and simplification on large meshes.
 *
 * The sample skulls are small (at most 50k vertices); CT segmentations reach 2 million.
 * This builds large synthetic surfaces (icospheres, and a latitude-longitude sphere whose
 * scan-line vertex order resembles a marching-cubes mesh) and times swkdd_mesh_clean and
 * swkdd_mesh_simplify on them, plus the skulls of DATA_DIR if given.
 * Usage: bench_mesh [DATA_DIR]
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "meshgen.h"

/* Latitude-longitude sphere with bumps, nu x nu/2 vertices in rows. */
static swkdd_mesh *latlong_sphere(int nu)
{
    int nv = nu / 2;
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    for (int j = 1; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
            double r = 1 + 0.05 * sin(5 * th) * cos(7 * ph);
            meshgen_vertex(&b, r * sin(th) * cos(ph), r * sin(th) * sin(ph), r * cos(th));
        }
    uint32_t north = meshgen_vertex(&b, 0, 0, 1), south = meshgen_vertex(&b, 0, 0, -1);
    for (int i = 0; i < nu; i++)
        meshgen_face(&b, north, (uint32_t)i, (uint32_t)((i + 1) % nu));
    for (int j = 0; j < nv - 2; j++)
        for (int i = 0; i < nu; i++) {
            uint32_t a = (uint32_t)(j * nu + i), c = (uint32_t)(j * nu + (i + 1) % nu);
            meshgen_face(&b, a, a + (uint32_t)nu, c + (uint32_t)nu);
            meshgen_face(&b, a, c + (uint32_t)nu, c);
        }
    for (int i = 0; i < nu; i++)
        meshgen_face(&b, south, (uint32_t)((nv - 2) * nu + (i + 1) % nu),
                     (uint32_t)((nv - 2) * nu + i));
    return meshgen_finish(&b);
}

static void run(const char *name, swkdd_mesh *m, size_t target_faces, size_t max_vertices)
{
    swkdd_mesh_stats st;
    swkdd_error err;
    size_t nv = swkdd_mesh_vertex_count(m), nf = swkdd_mesh_face_count(m);
    double t0 = swkdd_now_ms();
    if (swkdd_mesh_clean(m, SWKDD_COMPONENTS_LARGEST, &st, &err) < 0) {
        printf("%-28s clean failed: %s\n", name, err.text);
        return;
    }
    double t1 = swkdd_now_ms();
    int rc = max_vertices ? swkdd_mesh_simplify_to_vertices(m, max_vertices, &err)
                          : swkdd_mesh_simplify(m, target_faces, &err);
    double t2 = swkdd_now_ms();
    printf("%-28s %9zu V %9zu F  clean %8.1f ms   simplify -> %7zu V %7zu F %9.1f ms%s\n",
           name, nv, nf, t1 - t0, swkdd_mesh_vertex_count(m), swkdd_mesh_face_count(m),
           t2 - t1, rc < 0 ? "  FAILED" : "");
}

static swkdd_mesh *read_path(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    size_t got = buf ? fread(buf, 1, (size_t)n, f) : 0;
    fclose(f);
    swkdd_mesh *m = got == (size_t)n ? swkdd_mesh_read(buf, got, SWKDD_FORMAT_UNKNOWN, NULL, NULL)
                                     : NULL;
    free(buf);
    return m;
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        DIR *d = opendir(argv[1]);
        struct dirent *de;
        while (d && (de = readdir(d)) != NULL) {
            const char *dot = strrchr(de->d_name, '.');
            if (!dot || swkdd_format_from_name(dot) == SWKDD_FORMAT_UNKNOWN)
                continue;
            char path[1024];
            snprintf(path, sizeof path, "%s/%s", argv[1], de->d_name);
            swkdd_mesh *m = read_path(path);
            if (m)
                run(de->d_name, m, swkdd_mesh_face_count(m) / 4, 0);
            swkdd_mesh_free(m);
        }
        if (d)
            closedir(d);
    }
    swkdd_mesh *m = meshgen_icosphere(8);
    run("icosphere 8 -> 100k faces", m, 100000, 0);
    swkdd_mesh_free(m);
    m = meshgen_icosphere(9);
    run("icosphere 9 -> 30k vertices", m, 0, 30000);
    swkdd_mesh_free(m);
    m = latlong_sphere(2000);
    run("lat-long 2M -> 30k vertices", m, 0, 30000);
    swkdd_mesh_free(m);
    return 0;
}
