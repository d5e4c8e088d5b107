/*
 * test_verification_score.c — store/verification_score.c: the query's roughness is small
 * on a clean surface and follows the noise added to it; the verified score of a skull
 * aligned with itself is near zero, of a noisy copy lower than of another skull, and an
 * alignment with nothing to score gives -1.
 */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "mesh_io_util.h"
#include "perturb.h"
#include "verification_score.h"

static void roughness_follows_noise(void)
{
    swkdd_mesh *sphere = perturb_geodesic_sphere(40);
    double edge = perturb_mean_edge(sphere), clean = verification_roughness(sphere);
    CHECK(clean > 0 && clean < 0.05 * edge, "clean sphere: roughness %.3g of edge %.3g", clean, edge);
    /* perturb_noise: RMS displacement f x edge, so sigma per axis f edge / sqrt(3); the
     * one-ring mean adds its own noise: about 0.7 sigma expected for the median */
    for (int k = 1; k <= 2; k++) {
        double f = 0.5 * k, sigma = f * edge / sqrt(3.0);
        swkdd_mesh *noisy = perturb_noise(sphere, f, (uint64_t)k);
        double r = verification_roughness(noisy);
        CHECK(r > 0.5 * sigma && r < 1.2 * sigma, "noise %.1f edge: roughness %.3g, sigma %.3g", f, r, sigma);
        swkdd_mesh_free(noisy);
    }
    swkdd_mesh *empty = swkdd_mesh_new((const double[]){0, 0, 0, 1, 0, 0, 0, 1, 0}, 3, NULL, 0, NULL);
    CHECK(!empty || verification_roughness(empty) == 0, "a mesh without faces: 0");
    swkdd_mesh_free(empty);
    swkdd_mesh_free(sphere);
}

static double score_of(const swkdd_mesh *q, const swkdd_mesh *c)
{
    swkdd_alignment *al = swkdd_align_meshes(q, c, NULL, NULL);
    double s = al ? verification_score(al, q, c) : -2;
    swkdd_alignment_free(al);
    return s;
}

static void scores_on_skulls(void)
{
    swkdd_mesh *a = io_read_skull("odedstein_skull_low.obj"), *b = io_read_skull("myohub_skull.stl");
    if (!a || !b) {
        check_skip("verification_score skulls", "data/skulls not readable");
        swkdd_mesh_free(a), swkdd_mesh_free(b);
        return;
    }
    swkdd_mesh *noisy = perturb_noise(a, 1.0, 3);
    double self = score_of(a, a), copy = score_of(noisy, a), other = score_of(b, a);
    CHECK(self >= 0 && self < 1e-3, "a skull with itself: %.3g", self);
    CHECK(copy >= 0 && copy < other, "noisy copy %.4f below another skull %.4f", copy, other);
    CHECK(verification_score(NULL, a, a) == -1.0, "no alignment: -1");
    CHECK(verification_score_name()[0] != 0, "the score has a name");
    swkdd_mesh_free(noisy), swkdd_mesh_free(a), swkdd_mesh_free(b);
}

int main(void)
{
    roughness_follows_noise();
    scores_on_skulls();
    return check_report("verification_score");
}
