#!/bin/sh
# suite_runner.test.sh — tests/run.sh itself, on a stand-in suite in a temporary directory
# (programs that pass, fail or skip a part): the totals "N passed, N failed, N skipped" are
# the last line, the skipped parts are listed by name with their reason, and with CI=true a
# skip that tests/expected-skips.txt does not expect for the build fails the run, as does an
# expected one that did not happen.
REPO=$(pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

mkdir -p "$T/b/tests" "$T/tests"
printf '#!/bin/sh\necho "a: 2 passed, 0 failed, 0 skipped"\n' >"$T/b/tests/test_a"
printf '#!/bin/sh\necho "skip: b.part: no widget here"\necho "b: 1 passed, 0 failed, 1 skipped"\n' \
    >"$T/b/tests/test_b"
printf '#!/bin/sh\necho "c: 4 passed, 0 failed"\n' >"$T/tests/c.test.sh"
chmod +x "$T/b/tests/test_a" "$T/b/tests/test_b" "$T/tests/c.test.sh"

run() { # EXPECTED-SKIPS-LINES, then env assignments (over a plain build outside CI, whatever
         # pass of the suite this is): runs the stand-in suite, sets out and rc
    printf '# comment\n%s\n' "$1" >"$T/tests/expected-skips.txt"; shift
    out=$(cd "$T" && env SAN=0 CI= "$@" sh "$REPO/tests/run.sh" "$T/b" 2>&1); rc=$?
}

run "b.part  plain  no widget on this machine" CI=true
[ "$(echo "$out" | tail -n 1)" = "7 passed, 0 failed, 1 skipped" ] && ok ||
    bad "the last line is not the totals with the skips: $(echo "$out" | tail -n 3)"
echo "$out" | grep -qx "  b.part: no widget here" && ok || bad "the skipped part is not listed: $out"
[ "$rc" -eq 0 ] && ok || bad "an expected skip failed the run ($rc): $out"

run "b.part  san  only in the sanitizer build" CI=true
[ "$rc" -ne 0 ] && ok || bad "CI=true: a skip not expected in the plain build passed"
echo "$out" | grep -q "unexpected skip.*b.part" && ok || bad "the unexpected skip is not named: $out"
[ "$(echo "$out" | tail -n 1)" = "7 passed, 1 failed, 1 skipped" ] && ok ||
    bad "an unexpected skip in CI is not counted as a failure: $(echo "$out" | tail -n 1)"

run "b.part  san  only in the sanitizer build" CI=true SAN=1
[ "$rc" -eq 0 ] && ok || bad "SAN=1: the skip expected in the sanitizer build failed the run: $out"

run "" CI=
[ "$rc" -eq 0 ] && ok || bad "outside CI an unexpected skip fails the run: $out"
echo "$out" | grep -q "unexpected skip.*b.part" && ok || bad "outside CI the unexpected skip is not named"

run "b.part  any  no widget
gone.part  plain  ran once" CI=true
[ "$rc" -ne 0 ] && echo "$out" | grep -q "did not happen.*gone.part" && ok ||
    bad "CI=true: an expected skip that did not happen passed: $out"

echo "suite_runner: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
