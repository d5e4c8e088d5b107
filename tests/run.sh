#!/bin/sh
# run.sh BUILD_DIR — runs every test program and test script, adds up their
# "N passed, N failed" lines and prints the total as the last line.
# Exit status is non-zero if any test failed or any program crashed.
B=${1:-build}
total_pass=0; total_fail=0; crashed=0
log=$(mktemp); trap 'rm -f "$log"' EXIT
export SWKDD_BIN="$B/swkdd"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for t in "$B"/tests/test_* tests/*.test.sh; do
    [ -e "$t" ] || continue
    case "$t" in *.d|*.o) continue;; esac
    echo "== $t"
    if "$t" >"$log" 2>&1; then rc=0; else rc=$?; fi
    cat "$log"
    line=$(grep -E '^[^ ]*:? ?[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    p=$(echo "$line" | sed -nE 's/^(.*[^0-9])?([0-9]+) passed, ([0-9]+) failed.*/\2/p')
    f=$(echo "$line" | sed -nE 's/^(.*[^0-9])?([0-9]+) passed, ([0-9]+) failed.*/\3/p')
    if [ -z "$line" ] || [ "$rc" -ne 0 ] && [ "${f:-0}" -eq 0 ]; then
        echo "!! $t exited with status $rc without reporting a failure"
        crashed=$((crashed + 1)); f=$(( ${f:-0} + 1 ))
    fi
    total_pass=$((total_pass + ${p:-0})); total_fail=$((total_fail + ${f:-0}))
done
echo
echo "$total_pass passed, $total_fail failed"
[ "$total_fail" -eq 0 ] && [ "$crashed" -eq 0 ]
