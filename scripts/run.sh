#!/bin/sh
# run.sh BINARY — `make run`: the daemon on 127.0.0.1:8080 with ./var/swkdd.db, in the
# foreground (Ctrl-C stops it gracefully). Extra arguments go to `swkdd serve`.
set -eu
BIN=${1:-build/swkdd}
[ $# -gt 0 ] && shift
mkdir -p var
exec "$BIN" serve --listen 127.0.0.1:8080 --db ./var/swkdd.db "$@"
