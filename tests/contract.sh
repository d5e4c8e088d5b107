# contract.sh — the checks the command-line contract scripts (tests/*.test.sh) share,
# sourced from the repo root after the script has made its scratch directory $T.
# ok / bad count a pass or a failure (bad prints it); expect_exit CODE WHAT CMD... runs
# CMD with stdout in $T/out and stderr in $T/err and checks its exit code; expect_grep
# PATTERN FILE WHAT checks that FILE holds PATTERN. The script prints its own
# "N passed, N failed" line from $pass and $fail.
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
expect_exit() { # CODE DESCRIPTION CMD...
    want=$1; what=$2; shift 2
    "$@" >"$T/out" 2>"$T/err"; got=$?
    if [ "$got" -eq "$want" ]; then ok; else bad "$what: exit $got, want $want: $(head -c 400 "$T/err")"; fi
}
expect_grep() { # PATTERN FILE DESCRIPTION
    if grep -q -- "$1" "$2"; then ok; else bad "$3: '$1' not in $(head -c 400 "$2")"; fi
}
