#!/bin/sh
# describe_out.test.sh — `swkdd describe --out DIR` and `swkdd enroll --descriptors DIR`
# as a contract, without a cluster (tests/slurm.test.sh runs them on one): the shard split
# (--shard and the Slurm array variables), one <sha256>.json per mesh, finished ones skipped,
# the failure list, --params-from-db; the checks before a descriptor is taken (missing, of
# another mesh, other parameters naming the parameter, a forgery at 100 %); and the mesh
# file list enroll and describe share: a symbolic link looping back up a folder is not
# followed, an empty manifest is an error that says so; what describe sets for itself
# before describing (one thread for the maths libraries, huge pages).
# Runs from the repo root; SWKDD_BIN names the binary (tests/run.sh sets it).
BIN=${SWKDD_BIN:-build/swkdd}
DATA=${SWKDD_DATA:-data/skulls}
T=$(mktemp -d)
pid=""
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
. tests/contract.sh
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

M="$T/m"
mkdir -p "$M/sub"
cp "$DATA/openforge_skull_a.stl" "$DATA/openforge_skull_b.stl" "$M/"
cp "$DATA/openforge_skull_c.stl" "$M/sub/"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' >"$M/zz_broken.obj"

# ---- shards ----
expect_exit 2 "--shard 4/4" "$BIN" describe --out "$T/o" --shard 4/4 "$M"
expect_grep "0 <= I < N" "$T/err" "--shard out of range names the rule"
expect_exit 2 "--shard x" "$BIN" describe --out "$T/o" --shard x "$M"
expect_exit 2 "--shard without --out" "$BIN" describe --shard 0/2 "$M/openforge_skull_a.stl"
SLURM_ARRAY_TASK_ID=9 SLURM_ARRAY_TASK_COUNT=2 SLURM_ARRAY_TASK_MIN=0 \
    expect_exit 2 "an array index outside the array" "$BIN" describe --out "$T/o" "$M"
expect_grep "is not one of 2 tasks" "$T/err" "the array mismatch is named"
mkdir -p "$T/o"
# An array that starts at 5: task 6 is shard 1 of 2; together they cover all 4 meshes.
SLURM_ARRAY_TASK_ID=6 SLURM_ARRAY_TASK_COUNT=2 SLURM_ARRAY_TASK_MIN=5 \
    expect_exit 3 "shard 1 of 2 from the array variables (the broken mesh is in it)" \
    "$BIN" describe --out "$T/o" "$M"
expect_grep "shard 1 of 2: 2 of 4 meshes" "$T/err" "SLURM_ARRAY_TASK_MIN honoured"
grep '^described ' "$T/out" >"$T/s1"
expect_exit 0 "shard 0 of 2" "$BIN" describe --out "$T/o" --shard 0/2 "$M"
grep '^described ' "$T/out" >"$T/s0"
[ "$(cat "$T/s0" "$T/s1" | wc -l)" -eq 3 ] && ok || bad "3 good meshes over both shards"
[ "$(ls "$T/o" | grep -c '^[0-9a-f]\{64\}\.json$')" -eq 3 ] && ok || bad "3 descriptor files"
sha=$(sha256sum "$M/openforge_skull_a.stl" | cut -d' ' -f1)
expect_grep "\"mesh_sha256\": \"$sha\"" "$T/o/$sha.json" "the file is named by and names its mesh's SHA-256"
expect_grep "\"file\": \"$M/openforge_skull_a.stl\"" "$T/o/$sha.json" "the file names its source"
expect_grep "^$M/zz_broken.obj	parse	line 3: face index 9" "$T/o/failures-1.tsv" "the failure list row"
[ "$(wc -l <"$T/o/failures-0.tsv")" -eq 1 ] && ok || bad "shard 0's failure list is its header alone"
[ -z "$(ls -A "$T/o" | grep '\.tmp$')" ] && ok || bad "no temporary files"
# Run again: all skipped; a damaged output is redone.
expect_exit 0 "shard 0 again" "$BIN" describe --out "$T/o" --shard 0/2 "$M"
[ "$(grep -c '^skipped ' "$T/out")" -eq 2 ] && ! grep -q '^described ' "$T/out" && ok ||
    bad "a finished shard skips everything: $(cat "$T/out")"
head -c 100 "$T/o/$sha.json" >"$T/cut" && mv "$T/cut" "$T/o/$sha.json"
expect_exit 0 "shard 0 after a cut file" "$BIN" describe --out "$T/o" --shard 0/2 "$M"
expect_grep "^described $M/openforge_skull_a.stl" "$T/out" "a cut output is described again"
# Other parameters: nothing counts as finished.
expect_exit 0 "shard 0 with --k 50" "$BIN" describe --out "$T/o" --shard 0/2 --k 50 "$M"
[ "$(grep -c '^described ' "$T/out")" -eq 2 ] && ok || bad "other parameters redo the shard"
expect_exit 0 "shard 0 back to the defaults" "$BIN" describe --out "$T/o" --shard 0/2 "$M"

# ---- enrolling them ----
expect_exit 3 "enroll --descriptors: one broken mesh without a descriptor" \
    "$BIN" enroll --descriptors "$T/o" --db "$T/a.db" "$M"
expect_grep "rejected $M/zz_broken.obj: no descriptor $T/o/.*json for it" "$T/out" "a missing descriptor is named"
expect_grep "^swkdd: 3 enrolled" "$T/err" "the three pairs are enrolled"
# 2 % of 4 is none, so one is checked; the draw hashes the paths under the random $T, and a
# second is drawn in about 1 run of 500, so the count is read, not assumed.
n=$(sed -n 's/^swkdd: \([0-9]*\) of 4 descriptors will be checked.*/\1/p' "$T/err")
[ "${n:-0}" -ge 1 ] && ok || bad "at least one of 4 is checked, not '$n': $(head -c 400 "$T/err")"
[ "$(grep -c 'descriptor imported and checked' "$T/out")" = "$n" ] && ok ||
    bad "the lines say $n checked: $(head -c 400 "$T/out")"
[ "$(sqlite3 "$T/a.db" "SELECT count(*) FROM skulls WHERE descriptor_origin LIKE 'imported_%'")" -eq 3 ] &&
    ok || bad "the records say imported"
# Seed 0 hashes the broken mesh lowest of the four as given from $T: the one checked is
# still a pair, not the mesh without a descriptor. Enrolled again, all are duplicates and
# none is announced as checked.
abs_bin=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")
expect_exit 3 "enroll --descriptors --verify-seed 0 with the broken mesh" sh -c 'cd "$1" &&
    exec "$2" enroll --descriptors o --db z.db --verify-seed 0 m' sh "$T" "$abs_bin"
expect_grep "^swkdd: 1 of 4 descriptors will be checked" "$T/err" "one of the four is checked"
[ "$(grep -c 'descriptor imported and checked' "$T/out")" = 1 ] && ok ||
    bad "the one checked is a pair: $(head -c 600 "$T/out")"
expect_exit 3 "the same enrolment again" sh -c 'cd "$1" &&
    exec "$2" enroll --descriptors o --db z.db --verify-seed 0 m' sh "$T" "$abs_bin"
expect_grep "^swkdd: 0 of 4 descriptors will be checked" "$T/err" "duplicates are not announced as checked"
# Half of them sampled, one worker (and one more for the sampled ones): every pair
# enrolled once, as many checked as announced, the rest imported unchecked. The draw hashes
# the paths as given, so they are given relative to $T (whose name is random) to make it
# the same every run.
expect_exit 0 "enroll --descriptors --verify-sample 0.5 --jobs 1" sh -c 'cd "$1" && exec "$2" \
    enroll --descriptors o --db h.db --verify-sample 0.5 --verify-seed 3 --jobs 1 \
    m/openforge_skull_a.stl m/openforge_skull_b.stl m/sub/openforge_skull_c.stl' sh "$T" "$abs_bin"
n=$(sed -n 's/^swkdd: \([0-9]*\) of 3 descriptors will be checked.*/\1/p' "$T/err")
[ "$n" = 1 ] || [ "$n" = 2 ] && ok || bad "a sample of half of 3 is 1 or 2, not '$n'"
[ "$(grep -c 'descriptor imported and checked' "$T/out")" = "$n" ] && ok ||
    bad "the lines say $n checked: $(head -c 400 "$T/out")"
[ "$(sqlite3 "$T/h.db" "SELECT count(*) FROM skulls WHERE descriptor_origin = 'imported_checked'")" = "$n" ] &&
    ok || bad "the records say $n checked"
[ "$(sqlite3 "$T/h.db" "SELECT count(DISTINCT mesh_sha256) || '/' || count(*) FROM skulls")" = 3/3 ] &&
    ok || bad "each pair enrolled once"
expect_exit 0 "describe --params-from-db" "$BIN" describe --out "$T/o2" --params-from-db "$T/a.db" "$M/sub"
expect_exit 2 "--params-from-db with a parameter" "$BIN" describe --out "$T/o2" --params-from-db "$T/a.db" --k 50 "$M/sub"
# A descriptor of other parameters, named by the parameter.
mkdir -p "$T/o50" && "$BIN" describe --out "$T/o50" --samples 500 "$M/sub" >/dev/null 2>&1
expect_exit 3 "enroll a descriptor of other parameters" "$BIN" enroll --descriptors "$T/o50" --db "$T/b.db"
expect_grep "rejected .*samples" "$T/out" "the differing parameter is named"
# Another mesh's descriptor under this mesh's name.
mkdir -p "$T/swap"
shb=$(sha256sum "$M/openforge_skull_b.stl" | cut -d' ' -f1)
cp "$T/o/$shb.json" "$T/swap/$sha.json"
expect_exit 3 "enroll another mesh's descriptor" "$BIN" enroll --descriptors "$T/swap" --db "$T/c.db" "$M/openforge_skull_a.stl"
expect_grep "the descriptor is of the mesh with SHA-256 $shb" "$T/out" "the wrong pairing is named"
# A forgery: an eigenvalue changed, caught at 100 %.
mkdir -p "$T/forged" && cp "$T/o"/*.json "$T/forged/"
awk '{ k = index($0, "\"eigenvalues\": ["); s = k + 16; rest = substr($0, s);
       c1 = index(rest, ", "); tail = substr(rest, c1 + 2); c2 = index(tail, ",");
       printf "%s%s, %.17g%s\n", substr($0, 1, s - 1), substr(rest, 1, c1 - 1),
              substr(tail, 1, c2 - 1) * 1.01, substr(tail, c2) }' \
    "$T/o/$sha.json" >"$T/forged/$sha.json"
cmp -s "$T/o/$sha.json" "$T/forged/$sha.json" && bad "the forgery changed nothing" || ok
expect_exit 3 "enroll a forgery at 100 %" "$BIN" enroll --descriptors "$T/forged" --db "$T/d.db" --verify-sample 1
expect_grep "rejected $M/openforge_skull_a.stl: its descriptor (sampled) differs .*largest difference at eigenvalues\[1\]" \
    "$T/out" "the forgery is named with its largest difference"
expect_exit 2 "--verify-sample with --server" "$BIN" enroll --descriptors "$T/o" --server http://127.0.0.1:1 --verify-sample 1

# ---- to a daemon, as bulk jobs it checks itself (serve --verify-sample 1: all) ----
"$BIN" serve --listen 127.0.0.1:0 --db "$T/served.db" --port-file "$T/port" --quiet \
    --allow-anonymous --verify-sample 1 2>"$T/daemon.log" &
pid=$!
i=0; while [ ! -s "$T/port" ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
URL="http://127.0.0.1:$(cat "$T/port" 2>/dev/null)"
i=0; until curl -sf "$URL/readyz" >/dev/null 2>&1 || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
expect_exit 3 "enroll --descriptors --server with a forgery" "$BIN" enroll --descriptors "$T/forged" --server "$URL"
expect_grep "rejected $M/openforge_skull_a.stl: its descriptor (sampled) differs .*eigenvalues\[1\]" \
    "$T/out" "the daemon rejects the forgery, naming its largest difference"
expect_grep "^swkdd: 2 enrolled, 0 duplicates, 1 rejected" "$T/err" "the daemon takes the other two"
id=$(sed -n 's/^.*enrolled .* as \(sk_[A-Za-z0-9]*\) .*/\1/p' "$T/out" | head -n 1)
expect_exit 0 "GET the record" curl -sf "$URL/v1/skulls/$id"
expect_grep '"descriptor_origin": *"imported_checked"' "$T/out" "the record says imported and checked"
kill "$pid"; wait "$pid" 2>/dev/null; pid=""

# ---- the file list ----
mkdir -p "$T/loop/sub"
ln -s .. "$T/loop/sub/up"
cp "$DATA/openforge_skull_a.stl" "$T/loop/sub/a.stl"
expect_exit 0 "enroll a folder with a link back up" timeout 120 "$BIN" enroll --db "$T/e.db" "$T/loop"
expect_grep "^swkdd: 1 enrolled (0 with warnings), 0 duplicates" "$T/err" "the linked folder is not followed"
: >"$T/empty.csv"
expect_exit 3 "enroll with an empty manifest" "$BIN" enroll --manifest "$T/empty.csv" --db "$T/f.db" "$M/sub"
expect_grep "^swkdd: $T/empty.csv: the manifest is empty" "$T/err" "the empty manifest is named"
expect_exit 3 "describe --out with an empty manifest" "$BIN" describe --out "$T/o" --manifest "$T/empty.csv"
expect_grep "the manifest is empty" "$T/err" "describe names it too"
printf 'file,label\nsub/openforge_skull_c.stl,c\n' >"$M/manifest.csv"
expect_exit 0 "describe --out --manifest (paths from the manifest's folder)" \
    "$BIN" describe --out "$T/o3" --manifest "$M/manifest.csv"
expect_grep "^described $M/sub/openforge_skull_c.stl" "$T/out" "the manifest's row is found"

# ---- what describe sets for itself before describing (server/threads.h) ----
# It re-executes once with OMP_THREAD_LIMIT=1 and 2 MB pages for malloc's large blocks; a
# FIFO holds it at the mesh's reading, after that, so that its environment can be read.
mkfifo "$T/held.obj"
env_of() { # GLIBC_TUNABLES to start it with ("" for none) -> its environment in $T/env
    (unset OMP_THREAD_LIMIT GLIBC_TUNABLES; [ -z "$1" ] || export GLIBC_TUNABLES="$1"
     exec "$BIN" describe --json "$T/held.obj") >/dev/null 2>&1 &
    hp=$!; i=0; : >"$T/env"
    until grep -q '^OMP_THREAD_LIMIT=' "$T/env" || [ $i -ge 400 ]; do
        sleep 0.05; tr '\0' '\n' <"/proc/$hp/environ" >"$T/env" 2>/dev/null; i=$((i + 1))
    done
    kill "$hp" 2>/dev/null; wait "$hp" 2>/dev/null
}
env_of ""
expect_grep '^OMP_THREAD_LIMIT=1$' "$T/env" "describe limits OpenMP to one thread"
expect_grep '^GLIBC_TUNABLES=glibc.malloc.hugetlb=1$' "$T/env" "describe asks for huge pages"
env_of "glibc.malloc.hugetlb=0"
expect_grep '^GLIBC_TUNABLES=glibc.malloc.hugetlb=0$' "$T/env" "the user's own choice of pages wins"

echo "describe_out.test.sh: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
