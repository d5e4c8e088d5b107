/*
 * cmd_describe.c — `swkdd describe MESH`: the descriptor of one mesh, as a summary or
 * as the JSON object that the daemon and `compare` read back; with --out, one shard of a
 * collection described into a folder (cli/describe_batch.c).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "descriptor_json.h"
#include "load.h"
#include "options.h"
#include "json_build.h"
#include "describe_batch.h"
#include "mesh_list.h"
#include "registry.h"
#include "threads.h"

static const char usage[] =
    "usage: swkdd describe MESH [options]\n"
    "       swkdd describe --out DIR [--manifest M] [FILES|DIRS...] [--shard I/N] [options]\n"
    "The SWKDD descriptor of a mesh (OBJ, PLY, STL, OFF; '-' reads standard input).\n"
    "  --json             print one JSON object (what 'compare' and the daemon read)\n"
    "  --no-timings       leave timings_ms out (byte-identical output for one input)\n"
    "  --out DIR          describe many meshes into DIR/<mesh sha256>.json (atomic; those\n"
    "                     already there are skipped); failures in DIR/failures-<I>.tsv\n"
    "  --manifest M       the meshes named by the \"file\" column of a manifest (csv/json)\n"
    "  --shard I/N        only shard I (0-based) of N of the sorted list (default: from\n"
    "                     $SLURM_ARRAY_TASK_ID/_COUNT/_MIN, else all)\n"
    "  --jobs N           meshes described at once (default $SLURM_CPUS_PER_TASK, else 1)\n"
    "  --params-from-db PATH  the parameters of that database (instead of the options)\n"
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

/* --params-from-db: the parameters a database keeps (registry.h). */
static int params_from_db(const char *db, swkdd_params *out)
{
    swkdd_error e = {0};
    registry *g = registry_open(db, STORE_READONLY, NULL, &e);
    if (!g) {
        fprintf(stderr, "swkdd: %s: %s\n", db, e.text);
        return EXIT_BADINPUT;
    }
    *out = *registry_params(g);
    registry_close(g);
    return 0;
}

static int default_jobs(void)
{
    const char *c = getenv("SLURM_CPUS_PER_TASK");
    int n = c ? atoi(c) : 0;
    return n >= 1 && n <= 64 ? n : 1;
}

static int describe_many(const cli_param_options *po, const char *out, const char *manifest,
                         const char *shard, const char *db, int jobs, char **files, int nfiles)
{
    describe_batch_opts o = {.out_dir = out, .jobs = jobs ? jobs : default_jobs(),
                             .params = po->params};
    swkdd_params defaults;
    swkdd_params_init(&defaults);
    swkdd_error e = {0};
    char *a = db ? params_text(&defaults, SWKDD_FORMAT_VERSION) : NULL;
    char *b = db ? params_text(&po->params, SWKDD_FORMAT_VERSION) : NULL;
    int changed = db && (!a || !b || strcmp(a, b));
    free(a);
    free(b);
    if (changed) {
        fprintf(stderr, "swkdd: --params-from-db takes every parameter from %s; give no "
                "parameter options with it\n", db);
        return EXIT_USAGE;
    }
    int rc = db ? params_from_db(db, &o.params) : 0;
    if (rc == 0 && describe_batch_shard(shard, &o.shard, &o.shards, &e) < 0) {
        fprintf(stderr, "swkdd: %s\n", e.text);
        return EXIT_USAGE;
    }
    mesh_list all = {0};
    if (rc == 0 && manifest && mesh_list_add_manifest(&all, manifest, &e) < 0)
        rc = e.code == SWKDD_ERR_NOMEM ? EXIT_FAIL : EXIT_BADINPUT;
    for (int i = 0; rc == 0 && i < nfiles; i++)
        if (mesh_list_add_arg(&all, files[i], &e) < 0)
            rc = e.code == SWKDD_ERR_NOMEM ? EXIT_FAIL : EXIT_BADINPUT;
    if (rc)
        fprintf(stderr, "swkdd: %s\n", e.text);
    if (rc == 0 && !all.n) {
        fprintf(stderr, "swkdd: describe --out: no mesh files (.obj .ply .stl .off) given\n");
        rc = EXIT_BADINPUT;
    }
    if (rc == 0) {
        mesh_list_sort_unique(&all);
        rc = describe_batch_run(&o, &all);
    }
    mesh_list_free(&all);
    return rc;
}

int cmd_describe(int argc, char **argv)
{
    int json = 0, no_timings = 0, npos = 0, jobs = 0;
    const char *out = NULL, *manifest = NULL, *shard = NULL, *db = NULL;
    cli_param_options po;
    cli_option opts[24] = {{"json", OPT_FLAG, &json, 0, 0},
                           {"no-timings", OPT_FLAG, &no_timings, 0, 0},
                           {"out", OPT_STRING, &out, 0, 0},
                           {"manifest", OPT_STRING, &manifest, 0, 0},
                           {"shard", OPT_STRING, &shard, 0, 0},
                           {"params-from-db", OPT_STRING, &db, 0, 0},
                           {"jobs", OPT_INT, &jobs, 1, 64}};
    int n = 7;
    cli_param_options_add(&po, opts, &n);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int rc = pos ? cli_parse(argc, argv, opts, pos, &npos, usage) : EXIT_FAIL;
    if (rc == 0 && !out && (npos != 1 || manifest || shard || db || jobs)) {
        fprintf(stderr, "swkdd: describe takes one mesh file (--manifest, --shard, --jobs and "
                "--params-from-db go with --out)\n%s", usage);
        rc = EXIT_USAGE;
    }
    if (rc == 0)
        rc = cli_param_options_finish(&po);
    if (rc == 0) /* describing, then exiting: as enroll --db does (threads.h) */
        compute_threads_exec(1, argv - 1);
    if (rc == 0 && out) {
        rc = describe_many(&po, out, manifest, shard, db, jobs, pos, npos);
        free(pos);
        return rc;
    }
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
