#!/bin/sh
# cli.test.sh — the command line as a contract: exit codes (0 ok, 2 usage, 3 bad input),
# error messages that start "swkdd: FILE:", describe --json on every sample skull with the
# documented keys, byte-identical output for the same input, compare and matrix outputs.
# Runs from the repo root; SWKDD_BIN names the binary (tests/run.sh sets it).
BIN=${SWKDD_BIN:-build/swkdd}
DATA=${SWKDD_DATA:-data/skulls}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. tests/contract.sh

expect_exit 0 "top-level --help" "$BIN" --help
expect_exit 2 "no command" "$BIN"
expect_exit 2 "unknown command" "$BIN" frobnicate
for c in describe compare matrix serve enroll search; do
    expect_exit 0 "$c --help" "$BIN" "$c" --help
    expect_grep "usage: swkdd $c" "$T/out" "$c --help prints its usage"
done
expect_exit 2 "describe without a file" "$BIN" describe
expect_exit 2 "describe with an unknown option" "$BIN" describe --bogus "$DATA/openforge_skull_b.stl"
expect_exit 2 "describe --k not a number" "$BIN" describe --k ten "$DATA/openforge_skull_b.stl"
expect_exit 2 "describe --k out of range" "$BIN" describe --k 1 "$DATA/openforge_skull_b.stl"
expect_exit 2 "describe --components wrong" "$BIN" describe --components some "$DATA/openforge_skull_b.stl"
expect_exit 3 "describe a missing file" "$BIN" describe "$T/missing.obj"
expect_grep "^swkdd: $T/missing.obj:" "$T/err" "missing file message names the file"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' >"$T/bad.obj"
expect_exit 3 "describe a broken OBJ" "$BIN" describe "$T/bad.obj"
expect_grep "^swkdd: $T/bad.obj:.*line 3" "$T/err" "broken OBJ message names file and line"
head -c 3000 /dev/urandom >"$T/noise.bin"
expect_exit 3 "describe binary garbage" "$BIN" describe "$T/noise.bin"
expect_grep "^swkdd: $T/noise.bin:" "$T/err" "garbage message names the file"

for f in "$DATA"/*.obj "$DATA"/*.stl; do
    b=$(basename "$f")
    expect_exit 0 "describe --json $b" "$BIN" describe --json "$f"
    cp "$T/out" "$T/$b.json"
    for key in '"file"' '"format"' '"vertices_in"' '"vertices"' '"faces"' '"components"' \
               '"boundary_loops"' '"nonmanifold_edges"' '"kept_area_fraction"' '"simplified"' \
               '"k": 100' '"energies": 100' '"wks_variance"' '"samples": 1000' '"bins": 64' \
               '"version": 7' '"eigenvalues"' '"swkdd"' '"wkdd_cdf"' '"wkdd_svd"' '"spectrum"' \
               '"timings_ms"' '"read"' '"laplacian"' '"eigs"' '"descriptor"' '"total"'; do
        expect_grep "$key" "$T/$b.json" "$b JSON has $key"
    done
done

# A skull in 33 pieces is described whole by default (glued), by its largest piece on request.
expect_grep '"components_kept": 33' "$T/myohub_skull.stl.json" "myohub: the 33 touching pieces are glued"
expect_grep '"components": "glued"' "$T/myohub_skull.stl.json" "the component mode is recorded"
expect_exit 0 "describe --components largest" "$BIN" describe --json --components largest "$DATA/myohub_skull.stl"
expect_grep '"components_kept": 1,' "$T/out" "largest keeps one piece"

f="$DATA/openforge_skull_e.stl"
"$BIN" describe --json --no-timings "$f" >"$T/run1.json"
"$BIN" describe --json --no-timings "$f" >"$T/run2.json"
if cmp -s "$T/run1.json" "$T/run2.json" && [ -s "$T/run1.json" ]; then ok; else bad "describe twice is not byte-identical"; fi
if grep -q timings_ms "$T/run1.json"; then bad "--no-timings still prints timings"; else ok; fi
expect_exit 0 "describe summary" "$BIN" describe "$f"
expect_grep "^swkdd " "$T/out" "summary prints the vector"

expect_exit 0 "compare mesh with its own JSON" "$BIN" compare "$f" "$T/openforge_skull_e.stl.json"
expect_grep "^1.000000$" "$T/out" "a mesh and its own descriptor have similarity 1"
expect_exit 0 "compare --json" "$BIN" compare --json "$T/openforge_skull_c.stl.json" "$T/openforge_skull_d.stl.json"
for key in '"similarity"' '"distance"' '"variants"' '"swkdd"' '"wkdd_cdf"' '"wkdd_svd"' '"spectrum"'; do
    expect_grep "$key" "$T/out" "compare --json has $key"
done
expect_exit 2 "compare with one file" "$BIN" compare "$f"
expect_exit 2 "compare --variant wrong" "$BIN" compare --variant nope "$f" "$f"
"$BIN" describe --json --k 50 "$DATA/openforge_skull_b.stl" >"$T/k50.json"
expect_exit 3 "compare descriptors with different k" "$BIN" compare "$T/k50.json" "$T/openforge_skull_b.stl.json"
expect_grep "k differs" "$T/err" "the mismatch is named"
expect_exit 2 "describe --cdf-range wrong" "$BIN" describe --cdf-range max "$DATA/openforge_skull_b.stl"
"$BIN" describe --json --cdf-range min "$DATA/openforge_skull_b.stl" >"$T/min.json"
expect_grep '"cdf_range": "min"' "$T/min.json" "describe --json records cdf_range"
expect_exit 3 "compare descriptors with different cdf_range" "$BIN" compare "$T/min.json" "$T/openforge_skull_b.stl.json"
expect_grep "cdf_range differs" "$T/err" "the cdf_range mismatch is named"
expect_exit 0 "compare a mesh with a min descriptor under --cdf-range min" "$BIN" compare --cdf-range min "$T/min.json" "$DATA/openforge_skull_b.stl"
expect_grep "^1.000000$" "$T/out" "the same reading on both sides gives 1"
sed 's/"version": 7/"version": 8/' "$T/openforge_skull_b.stl.json" >"$T/v7.json"
expect_exit 3 "compare a descriptor of another version" "$BIN" compare "$T/v7.json" "$T/openforge_skull_b.stl.json"
expect_grep "version 8" "$T/err" "the version is named"
printf '{"params": ' >"$T/trunc.json"
expect_exit 3 "compare truncated JSON" "$BIN" compare "$T/trunc.json" "$f"
expect_grep "^swkdd: $T/trunc.json:" "$T/err" "truncated JSON message names the file"

J="$T/openforge_skull_c.stl.json $T/openforge_skull_d.stl.json $T/openforge_skull_b.stl.json"
expect_exit 0 "matrix --tsv" "$BIN" matrix --tsv $J
if [ "$(wc -l <"$T/out")" -eq 4 ]; then ok; else bad "matrix --tsv prints a header and 3 rows"; fi
expect_exit 0 "matrix --json" "$BIN" matrix --json $J
expect_grep '"similarity": \[\[1' "$T/out" "matrix JSON starts with self-similarity 1"
expect_exit 0 "matrix --png" "$BIN" matrix --png "$T/m.png" $J
if [ "$(head -c 4 "$T/m.png" | od -An -c | tr -d ' ')" = "211PNG" ]; then ok; else bad "matrix --png writes a PNG"; fi
expect_exit 2 "matrix --json --tsv" "$BIN" matrix --json --tsv $J

# Warnings (swkdd.h): a descriptor from fewer vertices than samples says so, on stderr
# and in every JSON output, and still succeeds; a fine mesh says nothing.
c="$DATA/openforge_skull_c.stl"
expect_exit 0 "describe a coarse copy" "$BIN" describe --json --no-timings --max-vertices 800 "$c"
cp "$T/out" "$T/coarse.json"
expect_grep '"warnings": \[{"code": "coarse_mesh", "message": "800 vertices used, fewer than the 1000 sample points' "$T/coarse.json" "coarse JSON carries the warning"
expect_grep "^swkdd: $c: warning: coarse_mesh: 800 vertices used" "$T/err" "coarse describe warns on stderr"
expect_grep '"warnings": \[\]' "$T/openforge_skull_c.stl.json" "a fine skull's JSON has an empty warnings list"
expect_exit 0 "describe a fine skull" "$BIN" describe "$c"
if grep -q warning "$T/err"; then bad "a fine skull warns: $(head -c 200 "$T/err")"; else ok; fi
expect_exit 0 "compare --json with a coarse side" "$BIN" compare --json "$T/coarse.json" "$T/openforge_skull_c.stl.json"
expect_grep '"warnings": \[{"code": "coarse_mesh", "message": "800 vertices used.*"file": "'"$T"'/coarse.json"}\]' "$T/out" "compare --json names the coarse file"
expect_grep "^swkdd: $T/coarse.json: warning: coarse_mesh" "$T/err" "a coarse descriptor read back warns too"
expect_exit 0 "matrix --json with a coarse file" "$BIN" matrix --json "$T/coarse.json" "$T/openforge_skull_d.stl.json"
expect_grep '"warnings": \[{"code": "coarse_mesh".*"file": "'"$T"'/coarse.json"}\]' "$T/out" "matrix --json lists the coarse file's warning"

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
