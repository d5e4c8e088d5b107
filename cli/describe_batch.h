/*
 * describe_batch.h — `swkdd describe --out DIR`: one shard of a collection described into
 * a folder, one descriptor JSON per mesh, as a Slurm array task runs it.
 *
 * The list (files, folders, a manifest) is sorted by path and dealt round-robin: shard I
 * of N takes the meshes at positions I, I + N, I + 2N, ... so every task of an array
 * computes the same split without talking to the others. Each mesh's output is
 * DIR/<mesh SHA-256>.json (descriptor_json.h's object with "mesh_sha256" and "source"),
 * written to a temporary file of the shard's own in DIR, flushed to disk and renamed, so
 * a reader sees a whole file or none. A mesh whose output exists, parses, names its SHA-256
 * and has this run's parameters is skipped: a requeued task redoes only what it had not
 * finished. A mesh that cannot be described is a row in DIR/failures-<I>.tsv (file, error
 * code, message), written the same way at the end; the task goes on.
 */
#ifndef SWKDD_DESCRIBE_BATCH_H
#define SWKDD_DESCRIBE_BATCH_H

#include "mesh_list.h"
#include "swkdd.h"

typedef struct {
    const char *out_dir;
    int shard, shards;   /* 0 <= shard < shards */
    int jobs;            /* meshes described at once (>= 1) */
    swkdd_params params; /* the descriptor's parameters */
} describe_batch_opts;

/* Shard from "I/N", else from $SLURM_ARRAY_TASK_ID - $SLURM_ARRAY_TASK_MIN (divided by
 * $SLURM_ARRAY_TASK_STEP) of $SLURM_ARRAY_TASK_COUNT, else 0 of 1. -1 with the problem. */
int describe_batch_shard(const char *spec, int *shard, int *shards, swkdd_error *e);

/* Describes the shard's meshes of the (sorted, unique) list. The exit status: 0 all
 * described or skipped, 3 some could not be described (listed), 1 the output could not
 * be written. */
int describe_batch_run(const describe_batch_opts *o, const mesh_list *all);

#endif
