/*
 * cmd_align.c — `swkdd align A B`: superimposes mesh A onto mesh B (rotation, uniform
 * scale, translation; core/align.c) and reports the transform and the surface distances
 * of A's vertices to B, in B's units and as a share of B's RMS radius; --ply writes A in
 * B's frame coloured by those distances.
 */
#include <stdio.h>
#include <stdlib.h>

#include "alignment_out.h"
#include "commands.h"
#include "load.h"
#include "options.h"
#include "json_build.h"

static const char usage[] =
    "usage: swkdd align A B [options]\n"
    "Aligns mesh A (moving) onto mesh B (fixed): rotation (never a mirror image), uniform\n"
    "scale and translation, by trimmed ICP from 375 starts, which copes with a fragment\n"
    "against a whole skull. Prints the transform, the RMS, trimmed RMS, median and 90th\n"
    "percentile of A's vertex distances to B's surface (in B's units and in % of B's RMS\n"
    "radius) and the overlap (share of A's vertices within the tolerance of B).\n"
    "  --json             print it all as JSON (with --deviations, every vertex's distance)\n"
    "  --deviations       with --json: add the distance of every vertex of A\n"
    "  --ply OUT          write A in B's frame as PLY, vertices coloured by distance\n"
    "                     (blue 0 to red at 5 % of B's RMS radius and above)\n"
    "  --rigid            no scale: rotation and translation only\n"
    "  --tolerance F      overlap tolerance as a share of B's RMS radius (default 0.02)\n"
    "  --min-overlap F    smallest share of A that trimmed ICP may keep (default 0.3)\n";

static swkdd_mesh *load_mesh(const char *path, swkdd_error *e)
{
    char *data = NULL;
    size_t size = 0;
    if (cli_read_file(path, &data, &size, e) < 0)
        return NULL;
    swkdd_mesh *m = swkdd_mesh_read(data, size, swkdd_format_from_name(path), NULL, e);
    free(data);
    return m;
}

static void print_text(const char *a, const char *b, const swkdd_align_figures *f)
{
    printf("%s onto %s: x_B = s R x_A + t\n", a, b);
    printf("scale        %.9g\n", f->scale);
    for (int r = 0; r < 3; r++)
        printf("%s %12.9f %12.9f %12.9f\n", r ? "            " : "rotation    ",
               f->rotation[3 * r], f->rotation[3 * r + 1], f->rotation[3 * r + 2]);
    printf("translation  %.9g %.9g %.9g\n", f->translation[0], f->translation[1],
           f->translation[2]);
    printf("distances of A's %zu vertices to B's surface (B's RMS radius %.6g):\n",
           f->vertices, f->fixed_radius);
    printf("  rms          %.6g (%.3f %%)\n", f->rms, 100 * f->rms_rel);
    printf("  rms trimmed  %.6g (%.3f %%) over %.1f %% of the vertices\n", f->rms_trimmed,
           100 * f->rms_trimmed_rel, 100 * f->trim_fraction);
    printf("  median       %.6g (%.3f %%)\n", f->median, 100 * f->median_rel);
    printf("  p90          %.6g (%.3f %%)\n", f->p90, 100 * f->p90_rel);
    printf("overlap        %.4f (within %.6g = %.3g %% of B's RMS radius)\n", f->overlap,
           f->tolerance, 100 * f->tolerance / f->fixed_radius);
    printf("colour scale   0 (blue) to %.6g (red, %g %% of B's RMS radius)\n",
           ALIGNMENT_COLOUR_MAX_RELATIVE * f->fixed_radius, 100 * ALIGNMENT_COLOUR_MAX_RELATIVE);
}

static int write_ply(const char *path, const swkdd_mesh *moving, const swkdd_alignment *a)
{
    char *buf = NULL;
    size_t size = 0;
    if (alignment_ply(moving, a, &buf, &size) < 0) {
        fprintf(stderr, "swkdd: out of memory\n");
        return EXIT_FAIL;
    }
    FILE *f = fopen(path, "wb");
    int ok = f && fwrite(buf, 1, size, f) == size;
    ok = (f && fclose(f) == 0) && ok;
    free(buf);
    if (!ok) {
        fprintf(stderr, "swkdd: %s: cannot write the PLY\n", path);
        return EXIT_FAIL;
    }
    return EXIT_OK;
}

static int print_json(const char *a, const char *b, const swkdd_alignment *al, int with_dev)
{
    json_t *o = alignment_to_json(al, with_dev);
    if (o && (json_object_set_new(o, "a", json_string(a)) < 0 ||
              json_object_set_new(o, "b", json_string(b)) < 0)) {
        json_decref(o);
        o = NULL;
    }
    char *text = o ? jb_dumps(o, JSON_REAL_PRECISION(17)) : NULL;
    json_decref(o);
    if (!text) {
        fprintf(stderr, "swkdd: out of memory\n");
        return EXIT_FAIL;
    }
    printf("%s\n", text);
    free(text);
    return EXIT_OK;
}

int cmd_align(int argc, char **argv)
{
    int json = 0, deviations = 0, rigid = 0, npos = 0;
    const char *ply = NULL;
    swkdd_align_params ap;
    swkdd_align_params_init(&ap);
    cli_option opts[] = {{"json", OPT_FLAG, &json, 0, 0},
                         {"deviations", OPT_FLAG, &deviations, 0, 0},
                         {"ply", OPT_STRING, &ply, 0, 0},
                         {"rigid", OPT_FLAG, &rigid, 0, 0},
                         {"tolerance", OPT_DOUBLE, &ap.tolerance, 1e-6, 1},
                         {"min-overlap", OPT_DOUBLE, &ap.min_overlap, 0.05, 1},
                         {0}};
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int rc = pos ? cli_parse(argc, argv, opts, pos, &npos, usage) : EXIT_FAIL;
    if (rc == 0 && npos != 2) {
        fprintf(stderr, "swkdd: align takes two mesh files\n%s", usage);
        rc = EXIT_USAGE;
    }
    if (rc == 0 && deviations && !json) {
        fprintf(stderr, "swkdd: --deviations needs --json\n%s", usage);
        rc = EXIT_USAGE;
    }
    if (rc) {
        free(pos);
        return rc < 0 ? EXIT_OK : rc;
    }
    ap.allow_scale = !rigid;
    swkdd_error err;
    swkdd_mesh *m[2] = {NULL, NULL};
    for (int i = 0; i < 2 && rc == 0; i++)
        if (!(m[i] = load_mesh(pos[i], &err))) {
            cli_print_error(pos[i], &err);
            rc = cli_exit_code(&err);
        }
    swkdd_alignment *al = NULL;
    if (rc == 0 && !(al = swkdd_align_meshes(m[0], m[1], &ap, &err))) {
        fprintf(stderr, "swkdd: %s onto %s: %s\n", pos[0], pos[1], err.text);
        rc = cli_exit_code(&err);
    }
    if (rc == 0 && ply)
        rc = write_ply(ply, m[0], al);
    if (rc == 0 && json)
        rc = print_json(pos[0], pos[1], al, deviations);
    else if (rc == 0)
        print_text(pos[0], pos[1], swkdd_alignment_figures(al));
    swkdd_alignment_free(al);
    swkdd_mesh_free(m[0]);
    swkdd_mesh_free(m[1]);
    free(pos);
    return rc;
}
