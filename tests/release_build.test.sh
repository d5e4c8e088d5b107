#!/bin/sh
# release_build.test.sh — the Docker image's build steps, proven without a Docker engine.
#
# Copies the Docker build context (the working tree minus .dockerignore), runs
# scripts/build-release.sh from it into a temporary prefix exactly as docker/Dockerfile's
# build stage does (a clean out-of-tree build; nothing from build/ is reused, no package
# reinstalled), then runs the staged binary (--version, describe, a short serve answering
# the Dockerfile's own HEALTHCHECK command; compose.yaml's HTTPS command line with a
# throw-away certificate), checks with ldd + dpkg that docker/runtime-packages.txt covers
# every library it loads (and that the check catches a missing one), that the Dockerfile
# and compose.yaml use these steps and flags the binary has, and
# docker/keys-from-secrets.sh with a stand-in for `swkdd keys`.
# Skipped in the sanitizer pass of `make test` (SAN=1): it builds its own release
# binary, so running it once is enough.
BIN=${SWKDD_BIN:-build/swkdd}
if [ "${SAN:-0}" = 1 ]; then
    echo "skip: release_build.san: not in the sanitizer build (it builds its own release binary)"
    echo "release_build: 0 passed, 0 failed, 1 skipped"
    exit 0
fi
T=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
check() { # DESCRIPTION CMD... : passes when CMD succeeds
    what=$1; shift
    if "$@"; then ok; else bad "$what"; fi
}

# ---- the build context, as `docker build .` would send it --------------------------
ignored() { # PATH: matches a .dockerignore pattern (plain names relative to the root)
    while read -r pat; do
        case $pat in '' | '#'*) continue ;; esac
        # shellcheck disable=SC2254 # the pattern is a glob on purpose
        case $1 in $pat | $pat/*) return 0 ;; esac
    done <.dockerignore
    return 1
}
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git ls-files --cached --others --exclude-standard
else
    find . -type f | sed 's|^\./||'
fi | while read -r f; do
    [ -f "$f" ] && ! ignored "$f" && echo "$f"
done >"$T/context.list"
mkdir -p "$T/context"
tar -cf - -T "$T/context.list" | tar -xf - -C "$T/context"
check "the context holds the sources" test -f "$T/context/Makefile" -a -f "$T/context/scripts/build-release.sh"
check "the context leaves out build/ and data/" test ! -e "$T/context/build" -a ! -e "$T/context/data"

# ---- the build stage ----------------------------------------------------------------
(cd "$T/context" && SWKDD_BUILD_DIR="$T/build" JOBS=2 scripts/build-release.sh "$T/prefix") \
    >"$T/build.log" 2>&1
rc=$?
if [ "$rc" -ne 0 ]; then # nothing else can be checked
    bad "build-release.sh exit $rc: $(tail -n 20 "$T/build.log")"
    echo "release_build: $pass passed, $fail failed"
    exit 1
fi
ok
if grep -q "deps: installing" "$T/build.log"; then bad "packages reinstalled although present"; else ok; fi
compiled=$(grep -c -- "-c .* -o $T/build/" "$T/build.log")
stale=$(grep -c -- "-o build/" "$T/build.log")
if [ "$compiled" -gt 40 ] && [ "$stale" -eq 0 ]; then ok; else
    bad "a clean out-of-tree build: $compiled objects compiled in $T/build, $stale into build/"; fi
S=$T/prefix/usr/local/bin/swkdd
check "the binary is staged" test -x "$S"
check "the key provisioning script is staged" test -x "$T/prefix/usr/local/bin/swkdd-keys-from-secrets"
check "the runtime package list is staged" cmp -s "$T/prefix/usr/local/share/swkdd/runtime-packages.txt" docker/runtime-packages.txt
if readelf -S "$S" 2>/dev/null | grep -q "\.debug_info"; then bad "debug info stripped"; else ok; fi

# ---- the staged binary runs ----------------------------------------------------------
"$S" --version >"$T/out" 2>&1
if grep -q "^swkdd descriptor format [0-9]" "$T/out"; then ok; else bad "--version: $(cat "$T/out")"; fi
MESH=${SWKDD_DATA:-data/skulls}/openforge_skull_b.stl
if "$S" describe --json "$MESH" >"$T/release.json" 2>"$T/err" && grep -q '"swkdd": \[' "$T/release.json"; then
    ok
else
    bad "describe $MESH: $(head -c 300 "$T/err")"
fi
if [ -x "$BIN" ]; then # the same program as the development build, to the last bit
    "$BIN" describe --json "$MESH" 2>/dev/null | sed 's/"timings_ms": {[^}]*}//' >"$T/dev.json"
    sed 's/"timings_ms": {[^}]*}//' "$T/release.json" >"$T/release.cmp"
    check "the release binary's descriptor equals $BIN's" cmp -s "$T/dev.json" "$T/release.cmp"
fi

# The Dockerfile's CMD, with a loopback port and a temporary database, and its HEALTHCHECK.
cmd=$(sed -n 's/^CMD \[\(.*\)\]$/\1/p' docker/Dockerfile | tr -d '",')
args=
for a in $cmd; do
    case $prev in --listen) a=127.0.0.1:0 ;; --db) a=$T/var/swkdd.db ;; esac
    args="$args $a"; prev=$a
done
mkdir -p "$T/var"
# As the image does, not as root: an unprivileged uid owning only the database directory.
RUNAS=
if [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null 2>&1; then
    chmod 755 "$T"
    chown 65534:65534 "$T/var"
    RUNAS="setpriv --reuid=65534 --regid=65534 --clear-groups"
    args="$args --port-file $T/var/port"
else
    args="$args --port-file $T/port"
    echo "release_build: note: not root, so the daemon runs as $(id -un) here"
fi
# shellcheck disable=SC2086 # word splitting of the argument lists on purpose
$RUNAS "$S" $args --quiet 2>"$T/daemon.log" &
pid=$!
port_file=$T/port
[ -n "$RUNAS" ] && port_file=$T/var/port
i=0; while [ ! -s "$port_file" ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
URL="http://127.0.0.1:$(cat "$port_file" 2>/dev/null)"
i=0; until curl -sf "$URL/readyz" >/dev/null 2>&1 || [ $i -ge 300 ]; do sleep 0.1; i=$((i + 1)); done
check "the Dockerfile's CMD serves${RUNAS:+ as uid 65534} (args:$args)" curl -sf -o /dev/null "$URL/readyz"
health=$(sed -n 's/^ *CMD \(curl .*\)$/\1/p' docker/Dockerfile)
if [ -n "$health" ] && SWKDD_HEALTH_URL="$URL/healthz" sh -c "$health"; then ok; else
    bad "the Dockerfile's HEALTHCHECK command ($health) against $URL/healthz"; fi
if [ -n "$health" ] && SWKDD_HEALTH_URL="http://127.0.0.1:1/healthz" sh -c "$health" 2>/dev/null; then
    bad "the HEALTHCHECK command fails when nothing answers"; else ok; fi
if [ -n "$RUNAS" ]; then
    check "the database belongs to the daemon's uid" test "$(stat -c %u "$T/var/swkdd.db")" = 65534
fi
kill -TERM "$pid"; wait "$pid"; rc=$?; pid=
check "graceful stop on SIGTERM (exit $rc): $(tail -n 3 "$T/daemon.log")" test "$rc" -eq 0

# compose.yaml's serve command (TLS from files), on loopback with a throw-away certificate,
# answering the HEALTHCHECK with compose's SWKDD_HEALTH_URL.
if command -v openssl >/dev/null 2>&1; then
    mkdir -p "$T/c"
    openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 \
        -subj /CN=localhost -keyout "$T/c/tls.key" -out "$T/c/tls.crt" >/dev/null 2>&1
    sed -n '/^    command:/,/^    [a-z]/p' docker/compose.yaml | sed -n 's/^ *- //p' >"$T/compose.cmd"
    cargs=
    while read -r a; do
        case $a in
        --listen=*) a=--listen=127.0.0.1:0 ;;
        --db=*) a=--db=$T/c/swkdd.db ;;
        --tls-cert=*) a=--tls-cert=$T/c/tls.crt ;;
        --tls-key=*) a=--tls-key=$T/c/tls.key ;;
        esac
        cargs="$cargs $a"
    done <"$T/compose.cmd"
    # shellcheck disable=SC2086 # word splitting of the argument list on purpose
    "$S" $cargs --port-file "$T/c/port" --quiet 2>"$T/c/daemon.log" &
    pid=$!
    i=0; while [ ! -s "$T/c/port" ] && [ $i -lt 300 ] && kill -0 "$pid" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    hurl=$(sed -n 's/^ *SWKDD_HEALTH_URL: *//p' docker/compose.yaml | sed "s/:[0-9][0-9]*\//:$(cat "$T/c/port" 2>/dev/null)\//")
    i=0; until curl -sfk "$hurl" >/dev/null 2>&1 || [ $i -ge 300 ] || ! kill -0 "$pid" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    if [ -n "$health" ] && SWKDD_HEALTH_URL="$hurl" sh -c "$health"; then ok; else
        bad "compose.yaml's command ($cargs) with its HEALTHCHECK URL $hurl: $(tail -n 3 "$T/c/daemon.log")"; fi
    if curl -sf -o /dev/null "http://127.0.0.1:$(cat "$T/c/port" 2>/dev/null)/healthz"; then
        bad "compose.yaml's daemon speaks plain HTTP"; else ok; fi
    kill -TERM "$pid"; wait "$pid"; rc=$?; pid=
    check "graceful stop of the TLS daemon (exit $rc)" test "$rc" -eq 0
else
    echo "release_build: note: no openssl here to make a certificate; compose.yaml's TLS command not run"
fi

# ---- the runtime stage's packages ----------------------------------------------------
if scripts/check-runtime-deps.sh "$S" docker/runtime-packages.txt >"$T/deps.out" 2>&1; then ok; else
    bad "runtime packages: $(grep -v '^ok' "$T/deps.out")"; fi
grep -v '^libsqlite3-0' docker/runtime-packages.txt >"$T/short.txt"
if scripts/check-runtime-deps.sh "$S" "$T/short.txt" >"$T/deps2.out" 2>&1; then
    bad "the check misses a library whose package is not listed"
else
    check "the check names what is missing" grep -q "MISSING: libsqlite3.so.0 .*libsqlite3-0" "$T/deps2.out"
fi

# ---- the Dockerfile and compose.yaml use what is tested here -------------------------
for want in "^FROM debian:bookworm AS build" "^RUN .*scripts/build-release.sh /out" \
    "^FROM debian:bookworm" "runtime-packages.txt" "^USER swkdd" "^VOLUME" "^HEALTHCHECK" "^EXPOSE 8080"; do
    check "docker/Dockerfile has '$want'" grep -q -- "$want" docker/Dockerfile
done
# Every serve flag compose.yaml passes exists.
"$S" serve --help >"$T/serve.help" 2>&1
sed -n 's/^ *- \(--[a-z-]*\).*/\1/p' docker/compose.yaml >"$T/compose.flags"
while read -r flag; do
    check "compose.yaml passes $flag, which swkdd serve knows" grep -q -- "$flag " "$T/serve.help"
done <"$T/compose.flags"
"$S" keys create --help >"$T/keys.help" 2>&1
check "swkdd keys create knows --key-file, which keys-from-secrets.sh uses" \
    grep -q -- "--key-file" "$T/keys.help"

# ---- keys-from-secrets.sh, with a stand-in for swkdd ----------------------------------
mkdir -p "$T/secrets" "$T/empty" "$T/badrole"
newkey() { # the recipe of docs/operations.md: "swk_" + 51 base64url characters
    printf 'swk_%s\n' "$(head -c 38 /dev/urandom | base64 -w0 | tr '+/' '-_' | cut -c1-51)"
}
k1=$(newkey); k2=$(newkey)
echo "$k1" >"$T/secrets/key.admin.lab-admin"
echo "$k2" >"$T/secrets/key.reader.search.desk-2"
newkey >"$T/badrole/key.root.x"
check "the key recipe gives swk_ and 51 base64url characters" \
    sh -c "echo '$k1' | grep -qx 'swk_[A-Za-z0-9_-]\{51\}'"
printf '#!/bin/sh\ncase "$*" in *--help*) echo "  --key-file FILE"; exit 0;; esac\necho "$*" >>"%s/calls"\n' \
    "$T" >"$T/fake-swkdd"
chmod +x "$T/fake-swkdd"
SWKDD="$T/fake-swkdd" sh docker/keys-from-secrets.sh /data/swkdd.db "$T/secrets" >"$T/out" 2>&1
check "keys-from-secrets: two keys" grep -q "2 keys stored" "$T/out"
check "keys-from-secrets: name and role from the file name" grep -qx \
    "keys create --name lab-admin --role admin --db /data/swkdd.db --key-file $T/secrets/key.admin.lab-admin" "$T/calls"
check "keys-from-secrets: dots in names" grep -q -- "--name search.desk-2 --role reader" "$T/calls"
if grep -q -e "$k1" -e "$k2" "$T/out" "$T/calls"; then bad "keys-from-secrets never prints a key"; else ok; fi
SWKDD="$T/fake-swkdd" sh docker/keys-from-secrets.sh /d.db "$T/badrole" >/dev/null 2>&1
check "keys-from-secrets: an unknown role is refused" test $? -eq 2
SWKDD="$T/fake-swkdd" sh docker/keys-from-secrets.sh /d.db "$T/empty" >/dev/null 2>&1
check "keys-from-secrets: no key files is an error" test $? -eq 1
SWKDD="$S" sh docker/keys-from-secrets.sh "$T/var/swkdd.db" "$T/secrets" >"$T/out" 2>&1
rc=$?
check "keys-from-secrets with the real swkdd (exit $rc): $(cat "$T/out")" test "$rc" -eq 0

echo "release_build: $(grep -o 'done in [0-9]* s' "$T/build.log")"
echo "release_build: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
