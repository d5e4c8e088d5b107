#!/bin/sh
# server_cli.test.sh — `swkdd enroll` and `swkdd search` against a real daemon (--server)
# and a database file (--db): results, the manifest, duplicates, the database lock that
# keeps --db away from a running daemon's database, exit codes (0, 2 usage, 3 bad input).
# Runs from the repo root; SWKDD_BIN names the binary (tests/run.sh sets it).
BIN=${SWKDD_BIN:-build/swkdd}
DATA=${SWKDD_DATA:-data/skulls}
T=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
. tests/contract.sh

mkdir -p "$T/meshes/sub"
cp "$DATA/openforge_skull_b.stl" "$DATA/openforge_skull_c.stl" "$T/meshes/"
cp "$DATA/openforge_skull_d.stl" "$T/meshes/sub/"
printf 'not a mesh\n' >"$T/meshes/notes.txt"
printf 'file,label,sex,tags\nopenforge_skull_d.stl,Skull D,female,museum;adult\n' >"$T/manifest.csv"


# A coarse mesh (572 vertices, under the 1000 sample points): a bumpy latitude-longitude
# sphere, so that enrolment must report the coarse_mesh warning.
awk 'BEGIN { nu = 30; nv = 20; pi = atan2(0, -1); print "v 0 0 1.05"
    for (j = 1; j < nv; j++) for (i = 0; i < nu; i++) {
        th = pi * j / nv; ph = 2 * pi * i / nu; r = 1 + 0.05 * sin(3 * th) * cos(4 * ph)
        printf "v %.6f %.6f %.6f\n", r * sin(th) * cos(ph), r * sin(th) * sin(ph), r * cos(th) }
    print "v 0 0 -0.95"; last = 2 + (nv - 1) * nu
    for (i = 0; i < nu; i++) printf "f 1 %d %d\n", 2 + i, 2 + (i + 1) % nu
    for (j = 0; j < nv - 2; j++) for (i = 0; i < nu; i++) {
        a = 2 + j * nu + i; b = 2 + j * nu + (i + 1) % nu; c = a + nu; d = b + nu
        printf "f %d %d %d\nf %d %d %d\n", a, c, b, b, c, d }
    for (i = 0; i < nu; i++) { a = 2 + (nv - 2) * nu + i; b = 2 + (nv - 2) * nu + (i + 1) % nu
        printf "f %d %d %d\n", a, last, b } }' >"$T/coarse.obj"

# --db: enrol a directory, search it
expect_exit 0 "enroll --db a directory" "$BIN" enroll "$T/meshes" --db "$T/cli.db" --manifest "$T/manifest.csv"
expect_grep "\[3/3\]" "$T/out" "plain progress lines when not on a terminal"
expect_grep "3 enrolled" "$T/err" "summary"
expect_exit 0 "enroll --db a coarse mesh" "$BIN" enroll "$T/coarse.obj" --db "$T/cli.db"
expect_grep "enrolled $T/coarse.obj as sk_[A-Za-z0-9]*, warning: coarse_mesh: 572 vertices used" "$T/out" "the coarse mesh's line carries its warning (--db)"
expect_grep "1 enrolled (1 with warnings)" "$T/err" "the summary counts it"
expect_exit 0 "search --db with a coarse query" "$BIN" search "$T/coarse.obj" --db "$T/cli.db" -k 1
expect_grep "^   1  1.000000 .*coarse  \[coarse_mesh\]$" "$T/out" "the coarse record's row is marked"
expect_grep "^swkdd: $T/coarse.obj: warning: coarse_mesh: 572 vertices used" "$T/err" "the coarse query warns (--db)"
expect_exit 0 "enroll --db again: duplicates are not an error" "$BIN" enroll "$T/meshes/openforge_skull_b.stl" --db "$T/cli.db"
expect_grep "duplicate" "$T/out" "a duplicate is reported"
expect_exit 0 "search --db" "$BIN" search "$T/meshes/sub/openforge_skull_d.stl" --db "$T/cli.db" -k 2
expect_grep "^   1  1.000000 .*female *Skull D" "$T/out" "the file itself at rank 1 with manifest metadata"
[ "$(grep -c '^ *[0-9]  ' "$T/out")" -eq 2 ] && ok || bad "-k 2 gives two rows: $(cat "$T/out")"

# --server against a daemon on a free port, on the same database
"$BIN" serve --listen 127.0.0.1:0 --db "$T/cli.db" --port-file "$T/port" --quiet --allow-anonymous 2>"$T/daemon.log" &
pid=$!
i=0; while [ ! -s "$T/port" ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
URL="http://127.0.0.1:$(cat "$T/port" 2>/dev/null)"
i=0; until curl -sf "$URL/readyz" >/dev/null 2>&1 || [ $i -ge 600 ]; do sleep 0.1; i=$((i + 1)); done
expect_exit 1 "enroll --db while the daemon holds the database" "$BIN" enroll "$T/meshes/openforge_skull_b.stl" --db "$T/cli.db"
expect_grep "in use by another swkdd process" "$T/err" "the lock is explained"
cp "$DATA/odedstein_skull_low.obj" "$T/low.obj"
expect_exit 0 "enroll --server" "$BIN" enroll "$T/low.obj" "$T/meshes/openforge_skull_c.stl" --server "$URL"
expect_grep "enrolled $T/low.obj as sk_" "$T/out" "new file enrolled"
expect_grep "duplicate $T/meshes/openforge_skull_c.stl" "$T/out" "known file is a duplicate"
if grep "enrolled $T/low.obj" "$T/out" | grep -q warning; then bad "a fine file is reported with a warning"; else ok; fi
expect_grep "1 enrolled (0 with warnings)" "$T/err" "summary without warnings"
sed 's/^v 0 0 1.05$/v 0 0 1.06/' "$T/coarse.obj" >"$T/coarse2.obj"
expect_exit 0 "enroll --server a coarse mesh" "$BIN" enroll "$T/coarse2.obj" --server "$URL"
expect_grep "enrolled $T/coarse2.obj as sk_[A-Za-z0-9]*, warning: coarse_mesh: 572 vertices used" "$T/out" "the coarse mesh's line carries its warning (--server)"
expect_exit 0 "search --server with a coarse query" "$BIN" search "$T/coarse2.obj" --server "$URL" -k 1
expect_grep "^   1  1.000000 .*  \[coarse_mesh\]$" "$T/out" "the coarse record's row is marked (--server)"
expect_grep "^swkdd: $T/coarse2.obj: warning: coarse_mesh: 572 vertices used" "$T/err" "the coarse query warns (--server)"
expect_exit 0 "search --server" "$BIN" search "$T/low.obj" --server "$URL" -k 3
expect_grep "^   1  1.000000 .*low" "$T/out" "rank 1 over HTTP"
expect_exit 0 "search --server --json" "$BIN" search "$T/low.obj" --server "$URL" --json
expect_grep '"results"' "$T/out" "JSON answer"
expect_exit 0 "search --db while the daemon runs (readers do not block)" "$BIN" search "$T/low.obj" --db "$T/cli.db" -k 1
expect_grep "low" "$T/out" "sees the record the daemon enrolled"
printf 'garbage' >"$T/bad.stl"
expect_exit 3 "enroll --server a broken file" "$BIN" enroll "$T/bad.stl" --server "$URL"
expect_grep "rejected $T/bad.stl" "$T/out" "rejection names the file"
expect_exit 3 "search --server a broken file" "$BIN" search "$T/bad.stl" --server "$URL"
expect_grep "^swkdd: $T/bad.stl:" "$T/err" "error names the file"
kill -TERM "$pid"; wait "$pid"; rc=$?; pid=
[ "$rc" -eq 0 ] && ok || bad "daemon exit status $rc after SIGTERM"
expect_exit 1 "search --server with no daemon" "$BIN" search "$T/low.obj" --server "$URL"

# usage errors
expect_exit 2 "enroll without a target" "$BIN" enroll "$T/low.obj"
expect_exit 2 "enroll with both targets" "$BIN" enroll "$T/low.obj" --db "$T/x.db" --server "$URL"
expect_exit 2 "search without a mesh" "$BIN" search --db "$T/cli.db"
expect_exit 2 "search with a bad variant" "$BIN" search "$T/low.obj" --db "$T/cli.db" --variant nope
expect_exit 3 "enroll a missing file" "$BIN" enroll "$T/none.stl" --db "$T/x.db"
expect_exit 2 "serve with a bad --listen" "$BIN" serve --listen nowhere
expect_exit 2 "serve with an unknown option" "$BIN" serve --frobnicate

echo "server_cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
