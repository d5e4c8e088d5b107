#!/bin/sh
# describe.sbatch — describes a collection on a Slurm cluster: one array task per shard,
# each running `swkdd describe --manifest M --out DIR` on its share of the manifest's
# meshes (the sorted list dealt round-robin by the array index). Submit it as it is:
#
#   sbatch --array=0-(N-1) scripts/slurm/describe.sbatch MANIFEST OUTDIR [describe options]
#
# with N shards of at most ~500 meshes each, MANIFEST and OUTDIR on a file system every
# node sees, and swkdd on the nodes' PATH (or SWKDD=/path/to/swkdd in the environment,
# which sbatch passes on). Each mesh becomes OUTDIR/<mesh sha256>.json, written atomically;
# a task's failures are OUTDIR/failures-<index>.tsv; its log is swkdd-describe-<job>_<index>.out
# (appended to, so a requeued task's second run follows its first). A task that is killed
# or requeued (scontrol requeue) redoes only the meshes it had not finished. Then, on the
# machine that holds the database: swkdd enroll --descriptors OUTDIR --db PATH
# (docs/operations.md "Past one machine").
#
# The limits come from the costs measured on the repository's largest skull (rat_skull.ply,
# 6.5 MB, 130,082 vertices simplified to 20,192): 1.8 CPU-seconds and 134 MB peak RSS per
# mesh with one thread. One CPU per task: meshes are independent, so the array is the
# parallelism, and single-threaded maths is the cheapest per mesh (server/threads.h).
# --mem 1G leaves room for meshes up to a few million vertices (reading is what grows).
# --time 2 h covers 500 meshes at 10 s each, 5x the measured cost, for slow shared disks
# and older CPUs; raise it with the shard size.
#SBATCH --job-name=swkdd-describe
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=swkdd-describe-%A_%a.out
set -eu
if [ $# -lt 2 ]; then
    echo "usage: sbatch --array=0-(N-1) describe.sbatch MANIFEST OUTDIR [describe options]" >&2
    exit 2
fi
manifest=$1
out=$2
shift 2
cpus=${SLURM_CPUS_PER_TASK:-1}
# The maths libraries' threads within the task's CPUs (OpenBLAS and the OpenMP of CHOLMOD);
# swkdd describe runs them single-threaded itself, and asks glibc for transparent huge pages
# for malloc's large blocks (server/threads.h; docs/operations.md "Past one machine").
export OMP_NUM_THREADS="$cpus" OPENBLAS_NUM_THREADS="$cpus"
mkdir -p "$out"
echo "swkdd-describe: task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?}" \
     "on $(hostname), run ${SLURM_RESTART_COUNT:-0}"
# With several CPUs per task, that many meshes at once (each single-threaded).
exec "${SWKDD:-swkdd}" describe --manifest "$manifest" --out "$out" --jobs "$cpus" "$@"
