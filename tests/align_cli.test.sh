#!/bin/sh
# align_cli.test.sh — `swkdd align` as a contract: exit codes (0 ok, 2 usage, 3 bad input),
# messages that start "swkdd: FILE:", the --json keys, --deviations, the --ply file, the
# same answer twice, and the figures of one skull (openforge c and e) against another (d).
# Runs from the repo root; SWKDD_BIN names the binary (tests/run.sh sets it).
BIN=${SWKDD_BIN:-build/swkdd}
DATA=${SWKDD_DATA:-data/skulls}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
. tests/contract.sh
# relative.KEY of an align --json answer
relative() { sed -n 's/.*"relative": {[^}]*"'"$1"'": \([-0-9.e+]*\).*/\1/p' "$2"; }
below() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(x + 0 < y + 0) }'; }

C=$DATA/openforge_skull_c.stl; D=$DATA/openforge_skull_d.stl; E=$DATA/openforge_skull_e.stl
expect_exit 0 "align --help" "$BIN" align --help
expect_grep "usage: swkdd align" "$T/out" "align --help prints its usage"
"$BIN" --help >"$T/top" 2>&1
expect_grep "  align " "$T/top" "the top-level help lists align"
expect_exit 2 "align without files" "$BIN" align
expect_exit 2 "align with one file" "$BIN" align "$C"
expect_exit 2 "align with three files" "$BIN" align "$C" "$E" "$D"
expect_exit 2 "align with an unknown option" "$BIN" align --bogus "$C" "$E"
expect_exit 2 "align --tolerance out of range" "$BIN" align --tolerance 5 "$C" "$E"
expect_exit 2 "align --min-overlap not a number" "$BIN" align --min-overlap half "$C" "$E"
expect_exit 2 "align --deviations without --json" "$BIN" align --deviations "$C" "$E"
expect_exit 3 "align a missing file" "$BIN" align "$T/missing.obj" "$E"
expect_grep "^swkdd: $T/missing.obj:" "$T/err" "the missing file is named"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' >"$T/bad.obj"
expect_exit 3 "align a broken OBJ" "$BIN" align "$C" "$T/bad.obj"
expect_grep "^swkdd: $T/bad.obj:.*line 3" "$T/err" "the broken OBJ is named with its line"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$T/tiny.obj"
expect_exit 3 "align a 3-vertex mesh" "$BIN" align "$T/tiny.obj" "$E"
expect_grep "moving mesh has 3 vertices: alignment needs at least 4" "$T/err" "too few vertices is named"

expect_exit 0 "align c onto e" "$BIN" align "$C" "$E"
cp "$T/out" "$T/text1"
for line in "^scale " "^rotation " "^translation " "^  rms " "^  rms trimmed " "^  median " \
            "^  p90 " "^overlap " "^colour scale "; do
    expect_grep "$line" "$T/text1" "the text answer has '$line'"
done
expect_exit 0 "align c onto e again" "$BIN" align "$C" "$E"
if cmp -s "$T/out" "$T/text1"; then ok; else bad "align is not deterministic"; fi

expect_exit 0 "align --json c onto e" "$BIN" align --json "$C" "$E"
cp "$T/out" "$T/ce.json"
for key in '"transform"' '"matrix"' '"rotation"' '"scale"' '"translation"' '"fixed_radius"' \
           '"tolerance"' '"distances"' '"relative"' '"rms_trimmed"' '"median"' '"p90"' \
           '"overlap"' '"trim_fraction"' '"vertices": 7495' '"colour_scale"' '"a"' '"b"'; do
    expect_grep "$key" "$T/ce.json" "align --json has $key"
done
if grep -q '"deviations"' "$T/ce.json"; then bad "deviations without --deviations"; else ok; fi
m=$(relative median "$T/ce.json"); p=$(relative p90 "$T/ce.json")
if below "$m" 0.02 && below "$p" 0.05; then ok; else bad "c onto e: median $m p90 $p, one skull"; fi
expect_exit 0 "align --json d onto c" "$BIN" align --json "$D" "$C"
m=$(relative median "$T/out"); p=$(relative p90 "$T/out")
if below 0.02 "$m" && below 0.05 "$p"; then ok; else bad "d onto c: median $m p90 $p, another skull"; fi

expect_exit 0 "align --json --deviations" "$BIN" align --json --deviations "$C" "$E"
expect_grep '"deviations": {"mesh": "moving", "count": 7495, "values": \[' "$T/out" "every vertex of A has its deviation"
expect_exit 0 "align --ply" "$BIN" align --ply "$T/ce.ply" "$C" "$E"
if [ "$(head -n 1 "$T/ce.ply")" = "ply" ]; then ok; else bad "--ply wrote no PLY"; fi
expect_grep "element vertex 7495" "$T/ce.ply" "the PLY holds A's vertices"
expect_grep "property uchar red" "$T/ce.ply" "the PLY is vertex-coloured"
expect_grep "comment colour = distance to the fixed surface" "$T/ce.ply" "the PLY states its colour scale"
expect_exit 1 "align --ply into a missing directory" "$BIN" align --ply "$T/no/such/dir.ply" "$C" "$E"
expect_grep "^swkdd: $T/no/such/dir.ply: cannot write" "$T/err" "the unwritable PLY is named"
expect_exit 0 "align --rigid" "$BIN" align --rigid "$C" "$E"
expect_grep "^scale        1$" "$T/out" "--rigid keeps the scale at 1"

echo "align_cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
