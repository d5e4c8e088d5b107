#!/bin/bash
# alternate_starts.sh DB ROUNDS BINARY... — start-up of two or more builds on one database,
# alternately (the machine's speed drifts; docs/benchmarks.md): for each round and each
# binary, `swkdd serve` on DB, timed from spawn to the first /readyz = 200, then its VmRSS,
# then SIGTERM. DB is e.g. the large.db that `BENCH_KEEP=1 build/bench/bench_search` keeps.
set -eu
db=$1 rounds=$2
shift 2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for round in $(seq 1 "$rounds"); do
  for bin in "$@"; do
    rm -f "$dir/port"
    t0=$(date +%s.%N)
    "$bin" serve --listen 127.0.0.1:0 --db "$db" --port-file "$dir/port" --quiet \
      --allow-anonymous >/dev/null 2>>"$dir/daemon.log" &
    pid=$!
    until [ -s "$dir/port" ] &&
      [ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$(cat "$dir/port")/readyz")" = 200 ]; do
      kill -0 "$pid" 2>/dev/null || { echo "$bin did not start:"; cat "$dir/daemon.log"; exit 1; }
      sleep 0.005
    done
    t1=$(date +%s.%N)
    rss=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
    printf '%d  %-40s %6.2f s  RSS %d MB\n' "$round" "$bin" "$(echo "$t1 - $t0" | bc)" $((rss / 1024))
    kill "$pid"
    wait "$pid" 2>/dev/null || true
  done
done
