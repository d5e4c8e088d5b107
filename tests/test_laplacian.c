/*
 * test_laplacian.c — the Laplace–Beltrami operators (SPEC §3): cotan and intrinsic
 * Delaunay on the tufted cover, and the sparse assembly under them.
 *
 * References: an independent per-edge cotangent computation with atan2 angles (not the
 * code's dot/cross formulas), exact identities (L 1 = 0, sum of masses = area, PSD), and
 * the two operators against each other (equal on a Delaunay manifold mesh).
 */
#include "check.h"
#include "internal.h"
#include "meshgen.h"
#include "spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Dense copy of the symmetric CSC (n small). */
static double *dense(const swkdd_csc *L)
{
    int n = L->n;
    double *a = calloc((size_t)n * n, sizeof *a);
    for (int j = 0; j < n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++) {
            a[L->rowind[p] + (size_t)j * n] = L->val[p];
            a[j + (size_t)L->rowind[p] * n] = L->val[p];
        }
    return a;
}

/* Structure: sorted strictly-increasing rows, upper triangle, diagonal last. */
static int csc_valid(const swkdd_csc *L)
{
    for (int j = 0; j < L->n; j++) {
        int a = L->colptr[j], b = L->colptr[j + 1];
        if (b <= a || L->rowind[b - 1] != j)
            return 0;
        for (int p = a; p < b; p++)
            if (L->rowind[p] > j || (p > a && L->rowind[p] <= L->rowind[p - 1]))
                return 0;
    }
    return 1;
}

static double max_row_sum(const swkdd_csc *L)
{
    int n = L->n;
    double *one = calloc((size_t)n, sizeof *one), *y = calloc((size_t)n, sizeof *y), worst = 0;
    for (int i = 0; i < n; i++)
        one[i] = 1.0;
    swkdd_csc_symv(L, one, y);
    for (int i = 0; i < n; i++)
        worst = fmax(worst, fabs(y[i]));
    free(one);
    free(y);
    return worst;
}

static double max_abs_entry(const swkdd_csc *L)
{
    double m = 0;
    for (int p = 0; p < L->colptr[L->n]; p++)
        m = fmax(m, fabs(L->val[p]));
    return m;
}

/* Largest positive off-diagonal entry, i.e. the most negative edge weight. */
static double max_offdiag(const swkdd_csc *L)
{
    double m = -INFINITY;
    for (int j = 0; j < L->n; j++)
        for (int p = L->colptr[j]; p < L->colptr[j + 1]; p++)
            if (L->rowind[p] != j)
                m = fmax(m, L->val[p]);
    return m;
}

static int all_finite(const swkdd_csc *L, const double *mass)
{
    for (int p = 0; p < L->colptr[L->n]; p++)
        if (!isfinite(L->val[p]))
            return 0;
    for (int i = 0; i < L->n; i++)
        if (!isfinite(mass[i]) || !(mass[i] > 0))
            return 0;
    return 1;
}

/* Reference: L_ij = -sum over faces at edge ij of cot(angle opposite) / 2, with the angle
 * from atan2(|u x v|, u . v). */
static double *reference_cotan(const swkdd_mesh *m)
{
    int n = (int)swkdd_mesh_vertex_count(m);
    const double *x = swkdd_mesh_vertices(m);
    const uint32_t *t = swkdd_mesh_faces(m);
    double *a = calloc((size_t)n * n, sizeof *a);
    for (size_t f = 0; f < swkdd_mesh_face_count(m); f++)
        for (int c = 0; c < 3; c++) {
            int o = (int)t[3 * f + c], i = (int)t[3 * f + (c + 1) % 3], j = (int)t[3 * f + (c + 2) % 3];
            double u[3], v[3];
            for (int d = 0; d < 3; d++) {
                u[d] = x[3 * i + d] - x[3 * o + d];
                v[d] = x[3 * j + d] - x[3 * o + d];
            }
            double cr[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                            u[0] * v[1] - u[1] * v[0]};
            double angle = atan2(sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]),
                                 u[0] * v[0] + u[1] * v[1] + u[2] * v[2]);
            double w = 0.5 / tan(angle);
            a[i + (size_t)j * n] -= w;
            a[j + (size_t)i * n] -= w;
            a[i + (size_t)i * n] += w;
            a[j + (size_t)j * n] += w;
        }
    return a;
}

static void build(const swkdd_mesh *m, swkdd_laplacian kind, swkdd_csc *L, double **mass)
{
    swkdd_error e;
    *mass = malloc(swkdd_mesh_vertex_count(m) * sizeof **mass);
    int rc = swkdd_laplacian_build(m, kind, L, *mass, &e);
    CHECK(rc == 0, "build %s: %s", swkdd_laplacian_name(kind), rc ? e.text : "");
}

static void test_cotan_matches_reference(void)
{
    /* Jittered so that the angles are generic (reference: atan2 formula, tol 1e-12). */
    swkdd_mesh *m = meshgen_icosphere(2);
    meshgen_jitter(m, 0.05, 7);
    swkdd_csc L;
    double *mass;
    build(m, SWKDD_LAPLACIAN_COTAN, &L, &mass);
    CHECK(csc_valid(&L), "CSC structure (sorted rows, upper, diagonal last)");
    int n = L.n;
    double *a = dense(&L), *r = reference_cotan(m), err = 0, scale = 0;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        err = fmax(err, fabs(a[i] - r[i]));
        scale = fmax(scale, fabs(r[i]));
    }
    CHECK(err <= 1e-12 * scale, "cotan vs atan2 reference: max diff %.3g (scale %.3g)", err, scale);
    double area = swkdd_mesh_area(m, NULL), msum = 0;
    for (int i = 0; i < n; i++)
        msum += mass[i];
    CHECK(fabs(msum - area) <= 1e-12 * area, "sum of masses %.15g = area %.15g", msum, area);
    CHECK(max_row_sum(&L) <= 1e-12 * max_abs_entry(&L), "L 1 = 0: %.3g", max_row_sum(&L));
    /* PSD: x' L x >= 0 for pseudo-random x (tolerance: rounding of the entries). */
    uint64_t s = 3;
    double *xv = malloc((size_t)n * sizeof *xv), *y = malloc((size_t)n * sizeof *y);
    double worst = 0;
    for (int trial = 0; trial < 20; trial++) {
        for (int i = 0; i < n; i++)
            xv[i] = 2 * meshgen_random(&s) - 1;
        swkdd_csc_symv(&L, xv, y);
        double q = 0, xx = 0;
        for (int i = 0; i < n; i++) {
            q += xv[i] * y[i];
            xx += xv[i] * xv[i];
        }
        worst = fmin(worst, q / xx);
    }
    CHECK(worst >= -1e-12, "x'Lx >= 0: min Rayleigh quotient %.3g", worst);
    free(xv);
    free(y);
    free(a);
    free(r);
    free(mass);
    swkdd_csc_free(&L);
    swkdd_mesh_free(m);
}

static void test_single_triangle_boundary(void)
{
    /* Right isoceles triangle: boundary edges take their one cotangent. cot 90 = 0 for the
     * hypotenuse's opposite corner, cot 45 = 1 for the legs: L_01 = L_02 = -1/2, L_12 = 0. */
    static const double v[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const uint32_t f[] = {0, 1, 2};
    swkdd_mesh *m = swkdd_mesh_new(v, 3, f, 1, NULL);
    for (int kind = 0; kind < 2; kind++) {
        swkdd_csc L;
        double *mass;
        build(m, (swkdd_laplacian)kind, &L, &mass);
        double *a = dense(&L);
        CHECK(fabs(a[0 + 1 * 3] + 0.5) < 1e-15 && fabs(a[0 + 2 * 3] + 0.5) < 1e-15 &&
                  fabs(a[1 + 2 * 3]) < 1e-15,
              "%s single triangle: L01 %.17g L02 %.17g L12 %.17g", swkdd_laplacian_name(kind),
              a[3], a[6], a[7]);
        CHECK(fabs(mass[0] - 1.0 / 6) < 1e-15 && fabs(mass[2] - 1.0 / 6) < 1e-15,
              "%s masses = area/3 = 1/6: %.17g", swkdd_laplacian_name(kind), mass[0]);
        free(a);
        free(mass);
        swkdd_csc_free(&L);
    }
    swkdd_mesh_free(m);
}

/* Compare two operators entry by entry: max |a - b| relative to max |a|. */
static double operator_diff(const swkdd_csc *A, const double *ma, const swkdd_csc *B,
                            const double *mb)
{
    int n = A->n;
    double *a = dense(A), *b = dense(B), d = 0, s = 0;
    for (size_t i = 0; i < (size_t)n * n; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        s = fmax(s, fabs(a[i]));
    }
    for (int i = 0; i < n; i++)
        d = fmax(d, fabs(ma[i] - mb[i]) / ma[i] * s);
    free(a);
    free(b);
    return d / s;
}

static void test_intrinsic_equals_cotan_on_delaunay(void)
{
    /* An icosphere is Delaunay (near-equilateral) and the grid is cocircular (weights 0 on
     * diagonals, not flipped below SWKDD_FLIP_TOL): no flips, same operator to 1e-13. */
    swkdd_mesh *ms[2] = {meshgen_icosphere(3), meshgen_grid(6, 5)};
    for (int t = 0; t < 2; t++) {
        swkdd_csc A, B;
        double *ma, *mb;
        build(ms[t], SWKDD_LAPLACIAN_COTAN, &A, &ma);
        mb = malloc(swkdd_mesh_vertex_count(ms[t]) * sizeof *mb);
        swkdd_intrinsic_info info;
        swkdd_error e;
        CHECK(swkdd_laplacian_intrinsic(ms[t], &B, mb, &info, &e) == 0, "intrinsic: %s", e.text);
        CHECK(info.flips == 0, "mesh %d: %zu flips on a Delaunay mesh", t, info.flips);
        double d = operator_diff(&A, ma, &B, mb);
        CHECK(d <= 1e-13, "mesh %d: intrinsic vs cotan relative diff %.3g", t, d);
        free(ma);
        free(mb);
        swkdd_csc_free(&A);
        swkdd_csc_free(&B);
        swkdd_mesh_free(ms[t]);
    }
}

/* A 6 x 6 grid whose row 3 is pushed almost onto row 4 (needles and very obtuse
 * triangles, so cotan weights go negative), a collinear (zero-area) sliver in a cell, and
 * a fin: a third triangle on an interior edge (non-manifold). */
static swkdd_mesh *needle_mesh(void)
{
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    int nx = 6;
    for (int j = 0; j <= nx; j++)
        for (int i = 0; i <= nx; i++) {
            double y = (double)j / nx, x = (double)i / nx;
            if (j == 3 && i > 0 && i < nx)
                y += 0.97 / nx + 0.01 * (i % 2) / nx; /* nearly on row 4 */
            meshgen_vertex(&b, x, y, 0.0);
        }
    for (int j = 0; j < nx; j++)
        for (int i = 0; i < nx; i++) {
            uint32_t v00 = (uint32_t)(j * (nx + 1) + i), v10 = v00 + 1;
            uint32_t v01 = v00 + (uint32_t)(nx + 1), v11 = v01 + 1;
            meshgen_face(&b, v00, v10, v11);
            meshgen_face(&b, v00, v11, v01);
        }
    /* Fin on the interior edge (v(2,1), v(3,2)) = the diagonal of cell (2, 1). */
    uint32_t p = 1 * (nx + 1) + 2, q = 2 * (nx + 1) + 3;
    uint32_t top = meshgen_vertex(&b, 0.45, 0.25, 0.3);
    meshgen_face(&b, p, q, top);
    /* A flat sliver: a vertex exactly on the edge (v(0,0), v(1,0)) glued as a triangle. */
    uint32_t mid = meshgen_vertex(&b, 0.5 / nx, 0.0, 0.0);
    meshgen_face(&b, 0, mid, 1);
    return meshgen_finish(&b);
}

static void test_needles_and_fins(void)
{
    swkdd_mesh *m = needle_mesh();
    swkdd_csc A, B;
    double *ma, *mb;
    build(m, SWKDD_LAPLACIAN_COTAN, &A, &ma);
    mb = malloc(swkdd_mesh_vertex_count(m) * sizeof *mb);
    swkdd_intrinsic_info info;
    swkdd_error e;
    CHECK(swkdd_laplacian_intrinsic(m, &B, mb, &info, &e) == 0, "intrinsic: %s", e.text);
    CHECK(all_finite(&A, ma), "cotan finite, masses positive on needles");
    CHECK(all_finite(&B, mb), "intrinsic finite, masses positive on needles");
    double neg_cotan = max_offdiag(&A), neg_intr = max_offdiag(&B);
    CHECK(neg_cotan > 1.0, "cotan has negative weights here (largest L_ij = %.3g)", neg_cotan);
    CHECK(neg_intr <= 1e-9, "intrinsic Delaunay: no negative weights (largest L_ij = %.3g)",
          neg_intr);
    CHECK(info.flips > 0 && !info.flip_cap_reached, "%zu flips, cap reached %d", info.flips,
          info.flip_cap_reached);
    CHECK(max_row_sum(&B) <= 1e-12 * max_abs_entry(&B), "intrinsic L 1 = 0: %.3g",
          max_row_sum(&B));
    double sa = 0, sb = 0;
    for (int i = 0; i < A.n; i++) {
        sa += ma[i];
        sb += mb[i];
    }
    CHECK(fabs(sa - sb) <= 1e-12 * sa, "flips keep the area: %.15g vs %.15g", sa, sb);
    free(ma);
    free(mb);
    swkdd_csc_free(&A);
    swkdd_csc_free(&B);
    swkdd_mesh_free(m);
}

static void test_three_faces_on_edge(void)
{
    /* Book of three pages on edge (0,1): cotan L_01 = -sum of the three cotangents / 2
     * (reference: atan2), and the tufted cover reproduces it before flipping. */
    swkdd_mesh *m = meshgen_three_on_edge();
    swkdd_csc A, B;
    double *ma, *mb;
    build(m, SWKDD_LAPLACIAN_COTAN, &A, &ma);
    build(m, SWKDD_LAPLACIAN_INTRINSIC, &B, &mb);
    double *a = dense(&A), *r = reference_cotan(m);
    CHECK(fabs(a[0 + 1 * 5] - r[0 + 1 * 5]) <= 1e-14, "L_01 %.17g vs reference %.17g",
          a[5], r[5]);
    CHECK(all_finite(&B, mb) && max_offdiag(&B) <= 1e-9, "intrinsic book: finite, no negative weights");
    double sa = 0, sb = 0;
    for (int i = 0; i < 5; i++) {
        sa += ma[i];
        sb += mb[i];
    }
    CHECK(fabs(sa - sb) <= 1e-14, "book area %.15g vs %.15g", sa, sb);
    free(a);
    free(r);
    free(ma);
    free(mb);
    swkdd_csc_free(&A);
    swkdd_csc_free(&B);
    swkdd_mesh_free(m);
}

static void test_cover_structure(void)
{
    /* Every slot's twin is a different slot whose twin is it, running the other way. */
    swkdd_mesh *ms[3] = {meshgen_three_on_edge(), meshgen_with_holes(2, 3), needle_mesh()};
    for (int t = 0; t < 3; t++) {
        swkdd_cover c;
        swkdd_error e;
        CHECK(swkdd_cover_build(ms[t], &c, NULL, &e) == 0, "cover %d", t);
        int bad = 0;
        for (int r = 0; r < 2; r++) {
            for (int s = 0; s < 3 * c.faces; s++) {
                int u = c.twin[s], sn = s - s % 3 + (s % 3 + 1) % 3, un = u - u % 3 + (u % 3 + 1) % 3;
                bad += u == s || c.twin[u] != s || c.vert[s] != c.vert[un] ||
                       c.vert[u] != c.vert[sn] || c.edge[s] != c.edge[u];
            }
            if (r == 0)
                swkdd_cover_delaunay(&c, 1000000, &e);
        }
        CHECK(bad == 0, "mesh %d: %d inconsistent slots before/after flipping", t, bad);
        for (int ed = 0; ed < c.edges; ed++)
            bad += swkdd_cover_edge_weight(&c, ed) < -SWKDD_FLIP_TOL;
        CHECK(bad == 0, "mesh %d: %d non-Delaunay edges left", t, bad);
        swkdd_cover_free(&c);
        swkdd_mesh_free(ms[t]);
    }
}

static void test_one_sheet_equals_two(void)
{
    /* A closed oriented manifold gets a one-sheet cover; adding a far-away lone triangle
     * (boundary edges) forces the two-sheet cover. The operator on the sphere's vertices
     * must not change (tolerance 1e-10: cocircular ties may flip either way). Strong
     * jitter so that many edges flip. */
    swkdd_mesh *m = meshgen_icosphere(3);
    meshgen_jitter(m, 0.12, 21);
    meshgen_buf b;
    memset(&b, 0, sizeof b);
    meshgen_append(&b, m);
    uint32_t a0 = meshgen_vertex(&b, 5, 0, 0), a1 = meshgen_vertex(&b, 6, 0, 0),
             a2 = meshgen_vertex(&b, 5, 1, 0);
    meshgen_face(&b, a0, a1, a2);
    swkdd_mesh *m2 = meshgen_finish(&b);
    swkdd_cover c1, c2;
    swkdd_error e;
    CHECK(swkdd_cover_build(m, &c1, NULL, &e) == 0 && c1.sheets == 1, "closed sphere: one sheet");
    CHECK(swkdd_cover_build(m2, &c2, NULL, &e) == 0 && c2.sheets == 2, "with boundary: two sheets");
    swkdd_cover_free(&c1);
    swkdd_cover_free(&c2);
    swkdd_csc A, B;
    double *ma = malloc(swkdd_mesh_vertex_count(m) * sizeof *ma);
    double *mb = malloc(swkdd_mesh_vertex_count(m2) * sizeof *mb);
    swkdd_intrinsic_info ia, ib;
    CHECK(swkdd_laplacian_intrinsic(m, &A, ma, &ia, &e) == 0, "one sheet");
    CHECK(swkdd_laplacian_intrinsic(m2, &B, mb, &ib, &e) == 0, "two sheets");
    CHECK(ia.flips > 20 && ib.flips >= 2 * ia.flips - 4, "flips: %zu one sheet, %zu two sheets",
          ia.flips, ib.flips);
    int n = A.n, n2 = B.n;
    double *da = dense(&A), *db = dense(&B), d = 0, sc = 0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            d = fmax(d, fabs(da[i + (size_t)j * n] - db[i + (size_t)j * n2]));
            sc = fmax(sc, fabs(da[i + (size_t)j * n]));
        }
    for (int i = 0; i < n; i++)
        d = fmax(d, fabs(ma[i] - mb[i]) / ma[i] * sc);
    CHECK(d <= 1e-10 * sc, "one-sheet vs two-sheet operator: %.3g relative", d / sc);
    free(da);
    free(db);
    free(ma);
    free(mb);
    swkdd_csc_free(&A);
    swkdd_csc_free(&B);
    swkdd_mesh_free(m);
    swkdd_mesh_free(m2);
}

static void test_triplets_and_errors(void)
{
    /* Duplicates are summed; diagonal = -row sum. */
    int row[] = {0, 0, 1, 0}, col[] = {1, 1, 2, 2};
    double val[] = {-1.0, -2.0, -4.0, -0.5};
    swkdd_csc L;
    swkdd_error e;
    CHECK(swkdd_csc_from_offdiag(3, 4, row, col, val, &L, &e) == 0, "triplets");
    double *a = dense(&L);
    CHECK(a[1 * 3 + 0] == -3.0 && a[2 * 3 + 0] == -0.5 && a[2 * 3 + 1] == -4.0,
          "summed duplicates");
    CHECK(a[0] == 3.5 && a[4] == 7.0 && a[8] == 4.5, "diagonal %g %g %g", a[0], a[4], a[8]);
    free(a);
    swkdd_csc_free(&L);
    int bad_row[] = {2};
    int bad_col[] = {1};
    CHECK(swkdd_csc_from_offdiag(3, 1, bad_row, bad_col, val, &L, &e) < 0 &&
              e.code == SWKDD_ERR_USAGE,
          "lower-triangle triplet refused");
    /* Non-finite coordinates and empty meshes are errors, not NaN operators. */
    static const double v[] = {0, 0, 0, 1, 0, 0, 0, NAN, 0};
    static const uint32_t f[] = {0, 1, 2};
    swkdd_mesh *m = swkdd_mesh_new(v, 3, f, 1, NULL);
    double mass[3];
    CHECK(swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, &e) < 0 &&
              e.code == SWKDD_ERR_MESH,
          "NaN vertex refused: %s", e.text);
    CHECK(swkdd_laplacian_build(m, SWKDD_LAPLACIAN_INTRINSIC, &L, mass, &e) < 0, "NaN intrinsic");
    swkdd_mesh_free(m);
    m = swkdd_mesh_new(v, 3, f, 0, NULL);
    CHECK(swkdd_laplacian_build(m, SWKDD_LAPLACIAN_COTAN, &L, mass, &e) < 0 &&
              e.code == SWKDD_ERR_MESH,
          "no faces refused");
    swkdd_mesh_free(m);
}

int main(void)
{
    test_cotan_matches_reference();
    test_single_triangle_boundary();
    test_intrinsic_equals_cotan_on_delaunay();
    test_needles_and_fins();
    test_three_faces_on_edge();
    test_cover_structure();
    test_one_sheet_equals_two();
    test_triplets_and_errors();
    return check_report("test_laplacian");
}
