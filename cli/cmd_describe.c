/*
 * cmd_describe.c — `swkdd describe MESH`: the descriptor of one mesh, as a summary or
 * as the JSON object that the daemon and `compare` read back.
 */
#include <stdio.h>
#include <stdlib.h>

#include "commands.h"
#include "descriptor_json.h"
#include "load.h"
#include "options.h"
#include "json_build.h"

static const char usage[] =
    "usage: swkdd describe MESH [options]\n"
    "The SWKDD descriptor of a mesh (OBJ, PLY, STL, OFF; '-' reads standard input).\n"
    "  --json             print one JSON object (what 'compare' and the daemon read)\n"
    "  --no-timings       leave timings_ms out (byte-identical output for one input)\n"
    CLI_PARAM_USAGE;

static void print_vector(const char *name, const double *x, int n)
{
    printf("%-12s", name);
    for (int i = 0; i < n; i++)
        printf(" %.4f", x[i]);
    printf("\n");
}

static void print_summary(const char *path, const char *format, const swkdd_descriptor *d,
                          double read_ms)
{
    const swkdd_mesh_stats *s = swkdd_descriptor_stats(d);
    const swkdd_timings *t = swkdd_descriptor_timings(d);
    const swkdd_params *p = swkdd_descriptor_params(d);
    printf("file         %s\nformat       %s\n", path, format);
    printf("vertices     %zu used (%zu read, %zu after welding)\n", s->vertices,
           s->vertices_read, s->vertices_in);
    printf("faces        %zu used (%zu read; dropped %zu degenerate, %zu duplicate)\n",
           s->faces, s->faces_in, s->faces_degenerate, s->faces_duplicate);
    printf("components   %zu (kept %zu: %.1f%% of the area)\n", s->components,
           s->components_kept, 100.0 * s->kept_area_fraction);
    printf("topology     %zu boundary loops, %zu non-manifold edges, %zu non-manifold vertices\n",
           s->boundary_loops, s->nonmanifold_edges, s->nonmanifold_vertices);
    if (s->simplified)
        printf("simplified   yes: %zu -> %zu vertices (budget %zu)\n",
               s->vertices_before_simplify, s->vertices, p->max_vertices);
    else
        printf("simplified   no\n");
    printf("params       k=%d energies=%d wks_variance=%g samples=%d bins=%d laplacian=%s "
           "cdf_range=%s\n",
           p->k, p->energies, p->wks_variance, p->samples, p->bins,
           swkdd_laplacian_name(p->laplacian), swkdd_cdf_range_name(p->cdf_range));
    print_vector("swkdd", swkdd_descriptor_vector(d, SWKDD_VARIANT_SWKDD), p->bins);
    double read = read_ms + t->parse_ms + t->clean_ms + t->simplify_ms;
    printf("time_ms      %.1f (read %.1f, laplacian %.1f, eigs %.1f, descriptor %.1f)\n",
           t->total_ms + read_ms, read, t->laplacian_ms, t->eigs_ms, t->descriptor_ms);
}

int cmd_describe(int argc, char **argv)
{
    int json = 0, no_timings = 0, npos = 0;
    cli_param_options po;
    cli_option opts[16] = {{"json", OPT_FLAG, &json, 0, 0},
                           {"no-timings", OPT_FLAG, &no_timings, 0, 0}};
    int n = 2;
    cli_param_options_add(&po, opts, &n);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int rc = pos ? cli_parse(argc, argv, opts, pos, &npos, usage) : EXIT_FAIL;
    if (rc == 0 && npos != 1) {
        fprintf(stderr, "swkdd: describe takes one mesh file\n%s", usage);
        rc = EXIT_USAGE;
    }
    if (rc == 0)
        rc = cli_param_options_finish(&po);
    if (rc) {
        free(pos);
        return rc < 0 ? EXIT_OK : rc;
    }
    const char *path = pos[0], *format = NULL;
    free(pos);
    swkdd_error err;
    double read_ms = 0.0;
    swkdd_descriptor *d = cli_load_descriptor(path, &po.params, &read_ms, &format, &err);
    if (!d) {
        cli_print_error(path, &err);
        return cli_exit_code(&err);
    }
    if (json) {
        json_t *o = descriptor_to_json(d, path, format, read_ms);
        if (no_timings)
            json_object_del(o, "timings_ms");
        char *text = o ? jb_dumps(o, JSON_REAL_PRECISION(17)) : NULL;
        if (text)
            printf("%s\n", text);
        else
            rc = EXIT_FAIL;
        free(text);
        json_decref(o);
    } else {
        print_summary(path, format, d, read_ms);
    }
    swkdd_descriptor_free(d);
    return rc;
}
