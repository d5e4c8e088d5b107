/*
 * test_align.c — core/align.c on real skulls: a known rotation + scale + translation
 * recovered to 1e-6 from an exact copy; fragments cut behind a plane (half a skull, and
 * three quarters in an arbitrary pose; half a skull in an arbitrary pose that only the
 * partial search finds) found inside their whole skull with the overlap
 * and distances right in both units; a mirror image not
 * aligned as identical; clear errors for unusable meshes and parameters; the same answer
 * twice and from two threads at once on one target.
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "align_internal.h"
#include "check.h"
#include "mesh_io_util.h"

static swkdd_mesh *read_skull(const char *name) { return io_read_skull(name); }

/* x -> s R x + t with R the rotation by `angle` about `axis`, as an affine[12]. */
static void similarity_affine(const double axis[3], double angle, double s, const double t[3],
                              double affine[12])
{
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n, c = cos(angle), si = sin(angle);
    double R[9] = {c + x * x * (1 - c),     x * y * (1 - c) - z * si, x * z * (1 - c) + y * si,
                   y * x * (1 - c) + z * si, c + y * y * (1 - c),     y * z * (1 - c) - x * si,
                   z * x * (1 - c) - y * si, z * y * (1 - c) + x * si, c + z * z * (1 - c)};
    for (int i = 0; i < 9; i++)
        affine[i] = s * R[i];
    memcpy(affine + 9, t, 3 * sizeof *t);
}

/* Largest distance between T(moving vertex i) and fixed vertex i, over the radius. */
static double max_vertex_error(const swkdd_mesh *moving, const swkdd_mesh *fixed,
                               const swkdd_align_figures *f)
{
    const double *a = swkdd_mesh_vertices(moving), *b = swkdd_mesh_vertices(fixed);
    double worst = 0.0;
    for (size_t i = 0; i < swkdd_mesh_vertex_count(fixed); i++)
        for (int r = 0; r < 3; r++) {
            double v = f->transform[3 * r] * a[3 * i] + f->transform[3 * r + 1] * a[3 * i + 1] +
                       f->transform[3 * r + 2] * a[3 * i + 2] + f->transform[9 + r];
            worst = fmax(worst, fabs(v - b[3 * i + r]));
        }
    return worst / f->fixed_radius;
}

static void check_known_transform(const char *name, const double axis[3], double angle,
                                  double s, const double t[3])
{
    swkdd_mesh *fixed = read_skull(name);
    if (!fixed)
        return;
    swkdd_mesh *moving = swkdd_mesh_copy(fixed);
    double g[12];
    similarity_affine(axis, angle, s, t, g);
    swkdd_mesh_transform(moving, g);
    swkdd_error err;
    swkdd_alignment *a = swkdd_align_meshes(moving, fixed, NULL, &err);
    CHECK(a != NULL, "%s: %s", name, err.text);
    if (a) {
        const swkdd_align_figures *f = swkdd_alignment_figures(a);
        double e = max_vertex_error(moving, fixed, f);
        CHECK(e < 1e-6, "%s: vertices off by %g of the radius after the recovered transform",
              name, e);
        CHECK(fabs(f->scale * s - 1.0) < 1e-6, "%s: scale %.12g, expected %.12g", name,
              f->scale, 1.0 / s);
        /* the rotation found must be the inverse of the one applied: R_found R_g = I */
        double worst = 0.0;
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) {
                double v = 0.0;
                for (int k = 0; k < 3; k++)
                    v += f->rotation[3 * r + k] * g[3 * k + c] / s;
                worst = fmax(worst, fabs(v - (r == c)));
            }
        CHECK(worst < 1e-6, "%s: rotation off by %g", name, worst);
        CHECK(f->rms_rel < 1e-6 && f->p90_rel < 1e-6, "%s: rms %g p90 %g of the radius", name,
              f->rms_rel, f->p90_rel);
        CHECK(f->overlap == 1.0, "%s: overlap %g of an exact copy", name, f->overlap);
        CHECK(f->vertices == swkdd_mesh_vertex_count(moving), "%s: %zu deviations", name,
              f->vertices);
    }
    swkdd_alignment_free(a);
    swkdd_mesh_free(moving);
    swkdd_mesh_free(fixed);
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The faces whose three vertices lie at or beyond the plane through the q-quantile of
 * the vertices' heights along dir; vertices renumbered. */
static swkdd_mesh *cut_behind_plane(const swkdd_mesh *m, const double dir[3], double q)
{
    size_t nv = swkdd_mesh_vertex_count(m), nf = swkdd_mesh_face_count(m);
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *tri = swkdd_mesh_faces(m);
    double *h = malloc(nv * sizeof *h), *sorted = malloc(nv * sizeof *sorted);
    for (size_t i = 0; i < nv; i++)
        sorted[i] = h[i] = x[3 * i] * dir[0] + x[3 * i + 1] * dir[1] + x[3 * i + 2] * dir[2];
    qsort(sorted, nv, sizeof *sorted, by_value);
    double cut = sorted[(size_t)(q * (double)(nv - 1))];
    uint32_t *map = malloc(nv * sizeof *map), *ft = malloc(3 * nf * sizeof *ft);
    double *vx = malloc(3 * nv * sizeof *vx);
    size_t kv = 0, kf = 0;
    for (size_t i = 0; i < nv; i++)
        map[i] = UINT32_MAX;
    for (size_t f = 0; f < nf; f++) {
        const uint32_t *t = tri + 3 * f;
        if (h[t[0]] < cut || h[t[1]] < cut || h[t[2]] < cut)
            continue;
        for (int k = 0; k < 3; k++) {
            if (map[t[k]] == UINT32_MAX) {
                map[t[k]] = (uint32_t)kv;
                memcpy(vx + 3 * kv++, x + 3 * (size_t)t[k], 3 * sizeof *vx);
            }
            ft[3 * kf + k] = map[t[k]];
        }
        kf++;
    }
    swkdd_error err;
    swkdd_mesh *out = swkdd_mesh_new(vx, kv, ft, kf, &err);
    free(h);
    free(sorted);
    free(map);
    free(ft);
    free(vx);
    return out;
}

/* The part of odedstein_skull at or beyond the q-quantile plane along dir, under a known
 * rotation by `angle`, scale 0.8 and translation, aligned onto the whole skull (with the
 * partial search when `partial`). */
static void check_fragment(double q, const double dir[3], double angle, int partial)
{
    swkdd_mesh *whole = read_skull("odedstein_skull.obj");
    if (!whole)
        return;
    swkdd_mesh *frag = cut_behind_plane(whole, dir, q);
    CHECK(frag != NULL, "no fragment");
    if (!frag) {
        swkdd_mesh_free(whole);
        return;
    }
    double share = (double)swkdd_mesh_vertex_count(frag) / (double)swkdd_mesh_vertex_count(whole);
    CHECK(fabs(share - (1 - q)) < 0.1, "the fragment holds %.2f of the vertices", share);
    double g[12], t[3] = {40.0, -12.0, 7.5}, axis[3] = {-0.4, 0.2, 1.0};
    similarity_affine(axis, angle, 0.8, t, g);
    swkdd_mesh_transform(frag, g);
    swkdd_error err;
    swkdd_align_target *target = swkdd_align_target_new(whole, &err);
    CHECK(target != NULL, "target: %s", err.text);
    swkdd_align_params p;
    swkdd_align_params_init(&p);
    p.partial = partial;
    swkdd_alignment *a = target ? swkdd_align(frag, target, &p, &err) : NULL;
    CHECK(a != NULL, "fragment: %s", err.text);
    if (a) {
        const swkdd_align_figures *f = swkdd_alignment_figures(a);
        CHECK(f->overlap > 0.99, "fragment overlap %.4f: its vertices are all on the whole",
              f->overlap);
        CHECK(f->median_rel < 1e-4 && f->p90_rel < 1e-3, "fragment median %g p90 %g", f->median_rel,
              f->p90_rel);
        CHECK(fabs(f->scale * 0.8 - 1.0) < 1e-4, "fragment scale %.8g", f->scale);
        CHECK(f->fixed_radius == swkdd_align_target_radius(target), "radius %g vs %g",
              f->fixed_radius, swkdd_align_target_radius(target));
        CHECK(fabs(f->median - f->median_rel * f->fixed_radius) <= 1e-12 * f->fixed_radius &&
                  fabs(f->p90 - f->p90_rel * f->fixed_radius) <= 1e-12 * f->fixed_radius &&
                  fabs(f->rms - f->rms_rel * f->fixed_radius) <= 1e-12 * f->fixed_radius,
              "figures in the two units disagree");
        CHECK(fabs(f->tolerance - 0.02 * f->fixed_radius) < 1e-12 * f->fixed_radius,
              "tolerance %g", f->tolerance);
    }
    swkdd_alignment_free(a);
    swkdd_align_target_free(target);
    swkdd_mesh_free(frag);
    swkdd_mesh_free(whole);
}

static void check_mirror(void)
{
    swkdd_mesh *fixed = read_skull("odedstein_skull_low.obj");
    if (!fixed)
        return;
    swkdd_mesh *copy = swkdd_mesh_copy(fixed), *mirror = swkdd_mesh_copy(fixed);
    const double flip[12] = {-1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    swkdd_mesh_transform(mirror, flip);
    swkdd_error err;
    swkdd_alignment *a = swkdd_align_meshes(copy, fixed, NULL, &err);
    swkdd_alignment *b = swkdd_align_meshes(mirror, fixed, NULL, &err);
    CHECK(a && b, "mirror: %s", err.text);
    if (a && b) {
        const swkdd_align_figures *fa = swkdd_alignment_figures(a), *fb = swkdd_alignment_figures(b);
        const double *R = fb->rotation;
        double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
        CHECK(fabs(det - 1.0) < 1e-9, "mirror: rotation has det %g", det);
        CHECK(fb->rms_rel > 0.002 && fb->rms_rel > 1000 * fa->rms_rel,
              "mirror rms %g of the radius against the copy's %g", fb->rms_rel, fa->rms_rel);
        printf("  mirror image: rms %.3f %%, median %.3f %% of the radius (the copy: %.1e, %.1e)\n",
               100 * fb->rms_rel, 100 * fb->median_rel, 100 * fa->rms_rel, 100 * fa->median_rel);
        CHECK(fb->median_rel > 1e-4 && fb->median_rel > 1000 * fa->median_rel,
              "mirror median %g against the copy's %g", fb->median_rel, fa->median_rel);
    }
    swkdd_alignment_free(a);
    swkdd_alignment_free(b);
    swkdd_mesh_free(copy);
    swkdd_mesh_free(mirror);
    swkdd_mesh_free(fixed);
}

static void check_error(swkdd_alignment *a, const swkdd_error *e, swkdd_error_code code,
                        const char *part)
{
    CHECK(a == NULL, "expected a failure naming '%s'", part);
    CHECK(e->code == code, "code %s for '%s' (%s)", swkdd_error_code_name(e->code), part, e->text);
    CHECK(strstr(e->text, part) != NULL, "message '%s' does not say '%s'", e->text, part);
    swkdd_alignment_free(a);
}

static void check_bad_input(void)
{
    swkdd_mesh *good = read_skull("odedstein_skull_low.obj");
    if (!good)
        return;
    swkdd_error e;
    swkdd_mesh *empty = swkdd_mesh_new(NULL, 0, NULL, 0, &e);
    check_error(swkdd_align_meshes(empty, good, NULL, &e), &e, SWKDD_ERR_MESH,
                "moving mesh has 0 vertices");
    check_error(swkdd_align_meshes(good, empty, NULL, &e), &e, SWKDD_ERR_MESH,
                "fixed mesh has 0 vertices");
    const double three[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint32_t tri[3] = {0, 1, 2};
    swkdd_mesh *small = swkdd_mesh_new(three, 3, tri, 1, &e);
    check_error(swkdd_align_meshes(small, good, NULL, &e), &e, SWKDD_ERR_MESH,
                "at least 4");
    swkdd_mesh *nan = swkdd_mesh_copy(good);
    double *x = (double *)swkdd_mesh_vertices(nan);
    x[3 * 17 + 1] = NAN;
    check_error(swkdd_align_meshes(nan, good, NULL, &e), &e, SWKDD_ERR_MESH,
                "vertex 17 has a non-finite coordinate");
    check_error(swkdd_align_meshes(good, nan, NULL, &e), &e, SWKDD_ERR_MESH,
                "fixed mesh: vertex 17");
    const double same[12] = {1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3};
    const uint32_t tri4[3] = {0, 1, 2};
    swkdd_mesh *point = swkdd_mesh_new(same, 4, tri4, 1, &e);
    check_error(swkdd_align_meshes(point, good, NULL, &e), &e, SWKDD_ERR_MESH, "one point");
    swkdd_mesh *cloud = swkdd_mesh_new(swkdd_mesh_vertices(good), swkdd_mesh_vertex_count(good),
                                       NULL, 0, &e);
    check_error(swkdd_align_meshes(good, cloud, NULL, &e), &e, SWKDD_ERR_MESH, "no triangles");
    check_error(swkdd_align(good, NULL, NULL, &e), &e, SWKDD_ERR_USAGE, "target missing");
    swkdd_align_params p;
    swkdd_align_params_init(&p);
    p.tolerance = 0.0;
    check_error(swkdd_align_meshes(good, good, &p, &e), &e, SWKDD_ERR_USAGE, "tolerance");
    swkdd_align_params_init(&p);
    p.min_overlap = NAN;
    check_error(swkdd_align_meshes(good, good, &p, &e), &e, SWKDD_ERR_USAGE, "min_overlap");
    swkdd_align_params_init(&p);
    p.partial = 2;
    check_error(swkdd_align_meshes(good, good, &p, &e), &e, SWKDD_ERR_USAGE, "partial 2");
    CHECK(swkdd_align_target_new(empty, &e) == NULL && e.code == SWKDD_ERR_MESH,
          "empty target: %s", e.text);
    swkdd_mesh_free(empty);
    swkdd_mesh_free(small);
    swkdd_mesh_free(nan);
    swkdd_mesh_free(point);
    swkdd_mesh_free(cloud);
    swkdd_mesh_free(good);
}

typedef struct {
    const swkdd_align_target *t;
    const swkdd_mesh *m;
    swkdd_alignment *a;
} job;

static void *align_job(void *arg)
{
    job *j = arg;
    swkdd_error e;
    j->a = swkdd_align(j->m, j->t, NULL, &e);
    return NULL;
}

static int same_alignment(const swkdd_alignment *a, const swkdd_alignment *b)
{
    size_t na, nb;
    const double *da = swkdd_alignment_deviations(a, &na), *db = swkdd_alignment_deviations(b, &nb);
    return na == nb && !memcmp(da, db, na * sizeof *da) &&
           !memcmp(swkdd_alignment_figures(a), swkdd_alignment_figures(b),
                   sizeof(swkdd_align_figures));
}

static void check_deterministic_and_threads(void)
{
    swkdd_mesh *fixed = read_skull("openforge_skull_c.stl"), *moving = read_skull("openforge_skull_e.stl");
    if (!fixed || !moving) {
        swkdd_mesh_free(fixed);
        swkdd_mesh_free(moving);
        return;
    }
    swkdd_error e;
    swkdd_align_target *t = swkdd_align_target_new(fixed, &e);
    job jobs[3] = {{t, moving, NULL}, {t, moving, NULL}, {t, moving, NULL}};
    align_job(&jobs[0]);
    pthread_t th[2];
    for (int i = 0; i < 2; i++)
        pthread_create(&th[i], NULL, align_job, &jobs[i + 1]);
    for (int i = 0; i < 2; i++)
        pthread_join(th[i], NULL);
    CHECK(jobs[0].a && jobs[1].a && jobs[2].a, "threaded alignments failed");
    if (jobs[0].a && jobs[1].a && jobs[2].a) {
        CHECK(same_alignment(jobs[0].a, jobs[1].a) && same_alignment(jobs[0].a, jobs[2].a),
              "two threads on one target gave another answer than one alone");
        const swkdd_align_figures *f = swkdd_alignment_figures(jobs[0].a);
        /* c and e are one skull model (bench/identities.tsv) */
        CHECK(f->median_rel < 0.02 && f->p90_rel < 0.05, "c/e median %g p90 %g", f->median_rel,
              f->p90_rel);
    }
    for (int i = 0; i < 3; i++)
        swkdd_alignment_free(jobs[i].a);
    swkdd_align_target_free(t);
    swkdd_mesh_free(fixed);
    swkdd_mesh_free(moving);
}

static void check_point_triangle(void)
{
    const double a[3] = {0, 0, 0}, b[3] = {2, 0, 0}, c[3] = {0, 2, 0};
    double q[3];
    const double above[3] = {0.5, 0.5, 3};
    CHECK(fabs(align_point_triangle(above, a, b, c, q) - 9.0) < 1e-15 && q[0] == 0.5 &&
              q[1] == 0.5 && q[2] == 0.0,
          "inside: %g %g %g", q[0], q[1], q[2]);
    const double corner[3] = {-1, -1, 0};
    CHECK(fabs(align_point_triangle(corner, a, b, c, q) - 2.0) < 1e-15, "corner");
    const double edge[3] = {2, 2, 0}; /* nearest the hypotenuse's midpoint (1, 1, 0) */
    CHECK(fabs(align_point_triangle(edge, a, b, c, q) - 2.0) < 1e-15 && fabs(q[0] - 1) < 1e-15,
          "edge: %g %g %g", q[0], q[1], q[2]);
}

int main(void)
{
    check_point_triangle();
    const double t1[3] = {10.0, -20.0, 5.0}, axis1[3] = {1.0, 2.0, 3.0};
    check_known_transform("odedstein_skull_low.obj", axis1, 1.1, 1.7, t1);
    const double t2[3] = {-0.3, 0.8, 2.0}, axis2[3] = {0.0, -1.0, 0.4};
    check_known_transform("openforge_skull_c.stl", axis2, 2.9, 0.45, t2);
    /* half a skull in nearly its own pose; three quarters in an arbitrary one */
    const double dir1[3] = {0.3, 1.0, -0.2}, dir2[3] = {-0.7, 0.1, 0.6};
    check_fragment(0.5, dir1, 0.1, 0);
    check_fragment(0.25, dir2, 2.0, 0);
    /* half a skull in an arbitrary pose, by the partial search */
    const double dir3[3] = {0.6, 0.7, -0.3}; /* the default search misses it */
    check_fragment(0.5, dir3, 2.2, 1);
    check_mirror();
    check_bad_input();
    check_deterministic_and_threads();
    return check_report("test_align");
}
