#!/bin/sh
# build-release.sh PREFIX — the release build, staged into PREFIX.
#
# This is the build stage of docker/Dockerfile, kept in a script so that `make test`
# runs the very same steps on this machine (tests/release_build.test.sh): no Docker
# engine is needed to know that the image builds and that its runtime stage has every
# library the binary loads.
#   1. build dependencies: scripts/deps.sh --build (installs only what is missing)
#   2. a clean out-of-tree build in a fresh directory: nothing from build/ is reused
#   3. staging: PREFIX/usr/local/bin/swkdd (debug info stripped, symbols kept for
#      backtraces), PREFIX/usr/local/bin/swkdd-keys-from-secrets, and
#      PREFIX/usr/local/share/swkdd/runtime-packages.txt (what the runtime stage installs)
#   4. the staged binary checked against that list (scripts/check-runtime-deps.sh)
# Environment: SWKDD_BUILD_DIR (build directory; default a temporary one, removed at the
# end), JOBS (parallel compile jobs, default 2).
set -eu
PREFIX=${1:-}
if [ -z "$PREFIX" ] || [ "$PREFIX" = "-h" ] || [ "$PREFIX" = "--help" ]; then
    echo "usage: scripts/build-release.sh PREFIX   (e.g. /out: gives /out/usr/local/bin/swkdd)" >&2
    [ -n "$PREFIX" ] && exit 0
    exit 2
fi
ROOT=$(cd "$(dirname "$0")/.." && pwd)
JOBS=${JOBS:-2}
if [ -n "${SWKDD_BUILD_DIR:-}" ]; then
    BUILD=$SWKDD_BUILD_DIR
    [ ! -e "$BUILD" ] || [ -z "$(ls -A "$BUILD")" ] ||
        { echo "build-release: $BUILD is not empty (the release build starts clean)" >&2; exit 2; }
else
    TMP=$(mktemp -d)
    BUILD=$TMP/build
    trap 'rm -rf "$TMP"' EXIT
fi
case $BUILD in /*) ;; *) BUILD=$(pwd)/$BUILD ;; esac
start=$(date +%s)

echo "build-release: dependencies"
"$ROOT/scripts/deps.sh" --build

echo "build-release: compiling in $BUILD"
make -C "$ROOT" --no-print-directory -j"$JOBS" B="$BUILD" SAN=0 OPT=-O2 "$BUILD/swkdd"

echo "build-release: staging into $PREFIX"
BIN=$PREFIX/usr/local/bin
SHARE=$PREFIX/usr/local/share/swkdd
install -d "$BIN" "$SHARE"
install -m 0755 "$BUILD/swkdd" "$BIN/swkdd"
strip --strip-debug "$BIN/swkdd"
install -m 0755 "$ROOT/docker/keys-from-secrets.sh" "$BIN/swkdd-keys-from-secrets"
install -m 0644 "$ROOT/docker/runtime-packages.txt" "$SHARE/runtime-packages.txt"

echo "build-release: runtime libraries"
if ! report=$("$ROOT/scripts/check-runtime-deps.sh" "$BIN/swkdd" "$SHARE/runtime-packages.txt" 2>&1); then
    echo "$report" >&2
    exit 1
fi
echo "$report" | tail -n 1
"$BIN/swkdd" --version
echo "build-release: done in $(($(date +%s) - start)) s: $BIN/swkdd ($(du -k "$BIN/swkdd" | cut -f1) KB)"
