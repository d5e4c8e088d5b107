#!/bin/sh
# run_script.test.sh — `make run` from a fresh clone (scripts/run.sh in an empty
# directory): an admin key is made and printed once, it opens the API, the API is closed
# without it, and a second start makes no new key. Runs from the repo root; SWKDD_BIN
# names the binary (tests/run.sh sets it).
REPO=$(pwd)
BIN=${SWKDD_BIN:-build/swkdd}
case "$BIN" in /*) ;; *) BIN="$REPO/$BIN" ;; esac
T=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

start() { # OUTFILE: run.sh in $T on a free port; sets pid and URL
    rm -f "$T/port"
    (cd "$T" && exec sh "$REPO/scripts/run.sh" "$BIN" --listen 127.0.0.1:0 --port-file port --quiet) \
        >"$1" 2>"$T/daemon.log" &
    pid=$!
    i=0; while [ ! -s "$T/port" ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i + 1)); done
    URL="http://127.0.0.1:$(cat "$T/port" 2>/dev/null)"
    i=0; until curl -sf "$URL/readyz" >/dev/null 2>&1 || [ $i -ge 1200 ]; do sleep 0.1; i=$((i + 1)); done
}
stop() {
    kill -TERM "$pid"; wait "$pid"; rc=$?; pid=
    [ "$rc" -eq 0 ] && ok || bad "daemon exit status $rc after SIGTERM: $(tail -n 5 "$T/daemon.log")"
}
code() { curl -s -o /dev/null -w '%{http_code}' "$@"; }

start "$T/first.out"
key=$(sed -n 's/^ *export SWKDD_API_KEY=//p' "$T/first.out")
case "$key" in swk_*) ok ;; *) bad "no key printed on a fresh ./var: $(cat "$T/first.out")" ;; esac
[ -f "$T/var/swkdd.db" ] && ok || bad "no ./var/swkdd.db"
[ "$(code "$URL/v1/skulls")" = 401 ] && ok || bad "the API is open without a key"
[ "$(code -H "Authorization: Bearer $key" "$URL/v1/skulls")" = 200 ] && ok || bad "the printed key does not open the API"
[ "$(code -H "Authorization: Bearer $key" "$URL/v1/audit")" = 200 ] && ok || bad "the printed key is not admin"
grep -q "${key#swk_}" "$T/daemon.log" && bad "the key is in the daemon's log" || ok
stop

start "$T/second.out"
grep -q "SWKDD_API_KEY=" "$T/second.out" && bad "a second start made another key" || ok
[ "$(code -H "Authorization: Bearer $key" "$URL/v1/skulls")" = 200 ] && ok || bad "the key survives a restart"
stop

echo "run_script: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
