#!/bin/sh
# run.sh BUILD_DIR — runs every test program and test script, adds up their
# "N passed, N failed[, N skipped]" lines, lists the parts they skipped (their
# "skip: NAME: reason" lines, tests/support/check.h) and prints the total
# "N passed, N failed, N skipped" as the last line.
# Exit status is non-zero if any test failed or any program crashed; with CI=true also if
# a part was skipped that tests/expected-skips.txt does not expect in this build, or one
# it expects here ran (its line is stale).
B=${1:-build}
total_pass=0; total_fail=0; crashed=0
log=$(mktemp); skips=$(mktemp); trap 'rm -f "$log" "$skips"' EXIT
export SWKDD_BIN="$B/swkdd"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for t in "$B"/tests/test_* tests/*.test.sh; do
    [ -e "$t" ] || continue
    case "$t" in *.d|*.o) continue;; esac
    echo "== $t"
    if "$t" >"$log" 2>&1; then rc=0; else rc=$?; fi
    cat "$log"
    sed -n 's/^skip: //p' "$log" >>"$skips"
    line=$(grep -E '^[^ ]*:? ?[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    p=$(echo "$line" | sed -nE 's/^(.*[^0-9])?([0-9]+) passed, ([0-9]+) failed.*/\2/p')
    f=$(echo "$line" | sed -nE 's/^(.*[^0-9])?([0-9]+) passed, ([0-9]+) failed.*/\3/p')
    if [ -z "$line" ] || [ "$rc" -ne 0 ] && [ "${f:-0}" -eq 0 ]; then
        echo "!! $t exited with status $rc without reporting a failure"
        crashed=$((crashed + 1)); f=$(( ${f:-0} + 1 ))
    fi
    total_pass=$((total_pass + ${p:-0})); total_fail=$((total_fail + ${f:-0}))
done
total_skip=$(wc -l <"$skips" | tr -d ' ')

# The skips against the list of those expected in this build (plain or san, or any).
[ "${SAN:-0}" = 1 ] && build=san || build=plain
expected=$(sed -e 's/#.*//' tests/expected-skips.txt 2>/dev/null |
    awk -v b="$build" 'NF >= 2 && ($2 == b || $2 == "any") { print $1 }')
surprises=0
for name in $(sed 's/: .*//' "$skips" | sort -u); do
    echo "$expected" | grep -qxF "$name" && continue
    echo "!! unexpected skip (not in tests/expected-skips.txt for the $build build): $name"
    surprises=$((surprises + 1))
done
for name in $expected; do
    grep -q "^$name: " "$skips" && continue
    echo "!! expected skip did not happen (the part ran; tests/expected-skips.txt is stale): $name"
    surprises=$((surprises + 1))
done
if [ "${CI:-}" = true ]; then
    total_fail=$((total_fail + surprises))
fi

echo
if [ "$total_skip" -gt 0 ]; then
    echo "skipped:"
    sed 's/^/  /' "$skips"
fi
echo "$total_pass passed, $total_fail failed, $total_skip skipped"
[ "$total_fail" -eq 0 ] && [ "$crashed" -eq 0 ]
