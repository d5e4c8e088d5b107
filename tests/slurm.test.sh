#!/bin/sh
# slurm.test.sh — describing a collection as a Slurm array job, on a real one-node cluster
# this script starts (Debian's slurm-wlm and munge), and enrolling what it wrote.
#
# The cluster: munged on its own socket with a throw-away key, slurmctld and slurmd on
# localhost with a generated slurm.conf (proctrack/linuxproc, task/none, select/cons_tres,
# no accounting, state and spool in the scratch folder, SlurmUser root), all on ports of
# their own; everything is stopped and removed at exit. The work: 42 perturbed copies of
# a repository skull and 2 broken meshes in a manifest, described by
# scripts/slurm/describe.sbatch as a 4-task array; task 1 is cancelled (scancel) once it
# has written its first descriptor and requeued (scontrol requeue). Checked: every good
# mesh described exactly once over all runs (one "described" line per rename), the
# requeued run skipping what the first run finished, no temporary files left, the failure
# lists naming exactly the broken meshes; the database `enroll --descriptors` makes equals
# the one `enroll --db` makes from the meshes here (every vector bit for bit, the same
# rankings for a set of queries); a forged descriptor (two swkdd entries swapped, which
# keeps every format check happy) is caught when it is in the sample, always at 100 %.
# Every wait polls until a deadline. Runs from the repo root; SWKDD_BIN names the binary.
BIN=$(realpath "${SWKDD_BIN:-build/swkdd}")
DATA=${SWKDD_DATA:-data/skulls}
SRC="$DATA/odedstein_skull_low.obj"
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
check() { # WHAT CONDITION...
    what=$1; shift
    if "$@"; then ok; else bad "$what"; fi
}
report() { echo "slurm.test.sh: $pass passed, $fail failed"; }

if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
    [ "$(id -u)" -eq 0 ] && scripts/deps.sh >&2
fi
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
    bad "slurm-wlm and munge are not installed (scripts/deps.sh installs them)"
    report; exit 1
fi
if [ "$(id -u)" -ne 0 ]; then
    bad "the one-node cluster runs its daemons as root (SlurmUser=root): run as root"
    report; exit 1
fi

T=$(mktemp -d /tmp/swkdd-slurm.XXXXXX)
chmod 711 "$T"
stop_cluster() {
    for p in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid"; do
        [ -s "$p" ] && kill "$(cat "$p")" 2>/dev/null
    done
    for p in "$T/slurmd.pid" "$T/slurmctld.pid" "$T/munge/munged.pid"; do
        i=0
        while [ -s "$p" ] && kill -0 "$(cat "$p" 2>/dev/null)" 2>/dev/null && [ $i -lt 100 ]; do
            sleep 0.1; i=$((i + 1))
        done
    done
    rm -rf "$T"
}
trap stop_cluster EXIT
trap 'exit 1' INT TERM

# wait_for SECONDS WHAT CMD...: polls CMD every 0.2 s until it succeeds or time is up.
wait_for() {
    limit=$(( $(date +%s) + $1 )); what=$2; shift 2
    until "$@"; do
        if [ "$(date +%s)" -ge "$limit" ]; then bad "timed out waiting for $what"; return 1; fi
        sleep 0.2
    done
}

# ---- the cluster -------------------------------------------------------------------
start_munge() {
    mkdir -m 711 "$T/munge"
    dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$T/munge/munge.key"
    munged --force --socket="$T/munge/socket" --key-file="$T/munge/munge.key" \
        --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
        --seed-file="$T/munge/munged.seed"
}

# A free TCP port from a range of its own (not listening according to /proc/net/tcp*).
free_port() {
    p=$1
    while grep -qi ":$(printf '%04X' "$p") " /proc/net/tcp /proc/net/tcp6 2>/dev/null; do
        p=$((p + 1))
    done
    echo "$p"
}

write_conf() {
    cpus=$(nproc)
    mem=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
    ctld_port=$(free_port $((21000 + $$ % 4000)))
    slurmd_port=$(free_port $((ctld_port + 1)))
    mkdir -p "$T/state" "$T/spool"
    : >"$T/plugstack.conf"
    cat >"$T/slurm.conf" <<EOF
ClusterName=swkddtest
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/socket
CredType=cred/munge
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
PlugStackConfig=$T/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=${mem:-2048} State=UNKNOWN
PartitionName=swkdd Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

node_idle() { sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; }

start_munge || { bad "munged did not start"; report; exit 1; }
wait_for 20 "munged's socket" test -S "$T/munge/socket" || { report; exit 1; }
write_conf
export SLURM_CONF="$T/slurm.conf"
slurmctld -f "$SLURM_CONF" && slurmd -f "$SLURM_CONF" -N localhost ||
    { bad "slurmctld/slurmd did not start: $(tail -n 5 "$T"/slurm*.log)"; report; exit 1; }
t0=$(date +%s)
if ! wait_for 60 "the node to be idle" node_idle; then
    tail -n 20 "$T/slurmctld.log" "$T/slurmd.log" >&2; report; exit 1
fi
ok
echo "slurm.test.sh: cluster up in $(( $(date +%s) - t0 )) s" >&2

# ---- the collection: 42 perturbed copies and 2 broken meshes in a manifest -----------
M="$T/meshes"
mkdir -p "$M" "$T/out" "$T/logs"
printf 'file,label\n' >"$M/manifest.csv"
i=1
while [ $i -le 42 ]; do
    name=$(printf 'skull_%02d.obj' $i)
    awk -v s=$i '/^v /{ printf "v %.7f %.7f %.7f\n", $2 * (1 + 0.004 * sin(NR * 0.37 + s)),
                        $3 * (1 + 0.004 * sin(NR * 0.53 + 2 * s)),
                        $4 * (1 + 0.004 * sin(NR * 0.71 + 3 * s)); next } { print }' \
        "$SRC" >"$M/$name"
    printf '%s,%s\n' "$name" "${name%.obj}" >>"$M/manifest.csv"
    i=$((i + 1))
done
printf 'not a mesh at all\n' >"$M/broken_text.obj"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' >"$M/broken_faces.obj"
printf 'broken_text.obj,broken_text\nbroken_faces.obj,broken_faces\n' >>"$M/manifest.csv"

# ---- the array: 4 tasks, task 1 cancelled mid-way and requeued -----------------------
job=$(SWKDD="$BIN" sbatch --parsable --array=0-3 --output="$T/logs/%A_%a.out" \
      scripts/slurm/describe.sbatch "$M/manifest.csv" "$T/out" 2>"$T/sbatch.err")
check "sbatch accepted the array ($(cat "$T/sbatch.err"))" test -n "$job"
job=${job%%;*}
task_log="$T/logs/${job}_1.out"
has_described() { grep -q '^described ' "$task_log" 2>/dev/null; }
wait_for 120 "task 1's first descriptor" has_described
scancel "${job}_1"
task_state() { scontrol show job "${job}_1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
is_cancelled() { [ "$(task_state)" = CANCELLED ]; }
wait_for 60 "task 1 to be cancelled" is_cancelled
first_run=$(grep -c '^described ' "$task_log")
check "task 1 was cancelled mid-way ($first_run of its 10 good meshes written)" test "$first_run" -lt 10
check "scontrol requeue takes the cancelled task" scontrol requeue "${job}_1"
# A requeued job waits before it is eligible again; let it start now.
scontrol update jobid="${job}_1" StartTime=now >/dev/null 2>&1
array_done() { [ -z "$(squeue -h -j "$job" -o '%i' 2>/dev/null)" ]; }
wait_for 300 "the array to finish" array_done
check "task 1 ran twice" test "$(grep -c '^swkdd-describe: task 1 ' "$task_log")" -eq 2
echo "slurm.test.sh: array done $(( $(date +%s) - t0 )) s after start" >&2

# ---- what the array wrote ----------------------------------------------------------
cat "$T"/logs/*.out >"$T/all.log"
described=$(grep -c '^described ' "$T/all.log")
unique=$(grep '^described ' "$T/all.log" | awk '{ print $NF }' | sort -u | wc -l)
check "every good mesh described exactly once ($described writes, $unique files)" \
    test "$described" -eq 42 -a "$unique" -eq 42
check "42 descriptors in the folder" test "$(ls "$T/out" | grep -c '^[0-9a-f]\{64\}\.json$')" -eq 42
check "the requeued run skipped what the first run wrote" \
    test "$(grep -c '^skipped ' "$task_log")" -eq "$first_run"
check "no temporary files left" test -z "$(ls -A "$T/out" | grep -v '^[0-9a-f]\{64\}\.json$' | grep -v '^failures-[0-3]\.tsv$')"
check "one failure list per task" test "$(ls "$T/out" | grep -c '^failures-[0-3]\.tsv$')" -eq 4
cat "$T"/out/failures-*.tsv | grep -v '^file	' | cut -f1 | sort >"$T/failed"
printf '%s\n' "$M/broken_faces.obj" "$M/broken_text.obj" >"$T/planted"
check "the failure lists name exactly the planted broken meshes: $(tr '\n' ' ' <"$T/failed")" \
    cmp -s "$T/failed" "$T/planted"
check "a failure row has an error code and a message" \
    grep -q "broken_faces.obj	[a-z_]*	..*" "$T"/out/failures-*.tsv

# ---- enrolment, against the database made here ------------------------------------
"$BIN" enroll --descriptors "$T/out" --manifest "$M/manifest.csv" --db "$T/cluster.db" \
    --jobs 2 >"$T/enrol.log" 2>&1
check "enroll --descriptors stores all 42 ($(tail -n 1 "$T/enrol.log"))" \
    grep -q '^swkdd: 42 enrolled' "$T/enrol.log"
check "the default sample checked at least one" \
    grep -q 'descriptor imported and checked' "$T/enrol.log"
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$BIN" enroll --db "$T/local.db" --jobs 2 \
    --manifest "$M/manifest.csv" $(ls "$M"/skull_*.obj) >"$T/local.log" 2>&1
check "enroll --db stores all 42 ($(tail -n 1 "$T/local.log"))" \
    grep -q '^swkdd: 42 enrolled' "$T/local.log"
vectors() {
    sqlite3 "$1" "SELECT s.mesh_sha256, s.label, hex(v.swkdd), hex(v.wkdd_cdf), hex(v.wkdd_svd),
                  hex(v.spectrum), hex(p.eigenvalues) FROM skulls s
                  JOIN skull_vectors v ON v.skull = s.pk JOIN skull_spectra p ON p.skull = s.pk
                  ORDER BY s.mesh_sha256"
}
vectors "$T/cluster.db" >"$T/cluster.vec"
vectors "$T/local.db" >"$T/local.vec"
check "42 records in each" test "$(wc -l <"$T/cluster.vec")" -eq 42 -a "$(wc -l <"$T/local.vec")" -eq 42
check "the same records, every vector bit for bit" cmp -s "$T/cluster.vec" "$T/local.vec"
origins=$(sqlite3 "$T/cluster.db" "SELECT count(*) FROM skulls WHERE descriptor_origin IN
          ('imported_checked', 'imported_unchecked')")
check "the records say their descriptors were imported ($origins)" test "$origins" -eq 42
audited=$(sqlite3 "$T/cluster.db" "SELECT count(*) FROM audit WHERE action = 'enrol' AND
          json_extract(detail, '\$.descriptor') LIKE 'imported_%'")
check "the audit says so for each ($audited)" test "$audited" -eq 42
for q in 03 17 29 41; do
    "$BIN" search --db "$T/cluster.db" -k 10 "$M/skull_$q.obj" 2>/dev/null |
        awk '{ print $1, $2, $3, $NF }' >"$T/rank.cluster"
    "$BIN" search --db "$T/local.db" -k 10 "$M/skull_$q.obj" 2>/dev/null |
        awk '{ print $1, $2, $3, $NF }' >"$T/rank.local"
    check "query skull_$q: 10 results" test "$(wc -l <"$T/rank.local")" -eq 11
    check "query skull_$q: the same ranking" cmp -s "$T/rank.cluster" "$T/rank.local"
done

# ---- a forged descriptor ------------------------------------------------------------
F="$T/forged"
mkdir -p "$F"
for f in $(ls "$T"/out/*.json | head -n 6); do cp "$f" "$F/"; done
victim=$(ls "$F"/*.json | head -n 1)
victim_mesh=$(sed -n 's/.*"file": *"\([^"]*\)".*/\1/p' "$victim" | head -n 1)
# Swap the first and last swkdd entries: still z-scored, the right length and finite, so
# every format check passes; only describing the mesh again shows it.
awk '{ k = index($0, "\"swkdd\": ["); s = k + 10; rest = substr($0, s); e = index(rest, "]");
       n = split(substr(rest, 1, e - 1), p, ", "); t = p[1]; p[1] = p[n]; p[n] = t; out = p[1];
       for (i = 2; i <= n; i++) out = out ", " p[i];
       print substr($0, 1, s - 1) out substr(rest, e) }' "$victim" >"$T/victim.json" &&
    mv "$T/victim.json" "$victim"
check "the forgery changed the descriptor" test -n "$(cmp "$victim" "$T/out/$(basename "$victim")" 2>&1)"
"$BIN" enroll --descriptors "$F" --db "$T/forged100.db" --verify-sample 1 >"$T/f100.log" 2>&1
check "at 100 % the forgery is rejected, naming the mesh and the largest difference" \
    grep -q "^.*rejected $victim_mesh: its descriptor (sampled) differs .*largest difference at swkdd\[" "$T/f100.log"
check "at 100 % the other 5 are enrolled" grep -q '^swkdd: 5 enrolled' "$T/f100.log"
# At the default 2 % one of the 6 is sampled: try seeds until the forgery has been in the
# sample once and outside it once (each seed picks it with probability 1/6).
caught=0; missed=0; seed=0; odd=0
while [ $seed -lt 60 ] && { [ $caught -eq 0 ] || [ $missed -eq 0 ]; }; do
    seed=$((seed + 1))
    rm -f "$T/forged_seed.db"
    "$BIN" enroll --descriptors "$F" --db "$T/forged_seed.db" --verify-seed $seed >"$T/fs.log" 2>&1
    grep -q "^swkdd: [1-6] of 6 descriptors will be checked" "$T/fs.log" || odd=$((odd + 1))
    if grep -q "rejected $victim_mesh: its descriptor (sampled) differs" "$T/fs.log"; then
        caught=$((caught + 1))
    elif grep -q "enrolled $victim_mesh as .* (descriptor imported unchecked)" "$T/fs.log"; then
        missed=$((missed + 1))
    else
        odd=$((odd + 1))
    fi
done
check "at 2 % every seed samples at least one, and the forgery is rejected exactly when sampled" \
    test $odd -eq 0
check "over $seed seeds the forgery was in the sample ($caught) and outside it ($missed)" \
    test $caught -gt 0 -a $missed -gt 0
"$BIN" enroll --descriptors "$F" --db "$T/forged_one.db" $(sed -n 's/.*"file": *"\([^"]*\)".*/\1/p' "$victim" | head -n 1) >"$T/f1.log" 2>&1
check "a batch of the forgery alone is always sampled, so caught" \
    grep -q "rejected $victim_mesh: its descriptor (sampled) differs" "$T/f1.log"

echo "slurm.test.sh: $(( $(date +%s) - t0 )) s after the cluster was up" >&2
report
[ "$fail" -eq 0 ]
