#!/bin/sh
# image-test.sh — builds docker/Dockerfile with podman and runs the image for real
# (`make image-test`).
#
# No container registry is needed: the two bases the Dockerfile names (debian:bookworm and
# debian:bookworm-slim) are made from Debian's own packages with
# `mmdebstrap --variant=minbase bookworm` (the machine's apt sources) and `podman import`,
# unless podman already holds them. The Dockerfile itself is built as it is, as
# `docker build` would build it where a registry is reachable. Then, as
# docs/operations.md "The Docker image" says to run it:
#   1. an admin key with `swkdd keys create` in a one-off container on a fresh volume, and a
#      reader key from a secret file with swkdd-keys-from-secrets (docker/compose.yaml's
#      `keys` service);
#   2. the daemon with the image's own CMD, its port published on loopback; /healthz polled
#      until it answers, and the image's HEALTHCHECK run by podman;
#   3. two skulls enrolled with the admin key, one searched with the reader key: rank 1 is
#      its own record; an unknown key is refused;
#   4. `podman stop -t 75` (SIGTERM; the daemon drains and exits 0), then the container and
#      the volume removed. The images stay, so the next run builds from podman's layer
#      cache (SWKDD_IMAGE_FRESH=1 removes them first: a cold build).
# Prints the build times and the image's size, and a final "N passed, N failed".
#
# podman runs with runc (`--runtime runc`) and docker/podman-containers.conf
# (CONTAINERS_CONF): crun, podman's preferred runtime, refuses this kind of VM's cgroup
# setup, and the open-files limit podman sets by default is above the VM's hard limit. `--format docker`: an OCI image (podman's
# default) has no HEALTHCHECK, and podman would drop the Dockerfile's. Needs root. Installs podman, runc and
# mmdebstrap when they are missing, as scripts/deps.sh installs build dependencies.
# `make test` runs it once, through tests/image.test.sh (docs/operations.md "The Docker image").
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT" || exit 2
IMAGE=${SWKDD_IMAGE:-swkdd:image-test}
RUN_ID=swkdd-image-test-$$
T=$(mktemp -d)
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
check() { # DESCRIPTION CMD... : passes when CMD succeeds
    what=$1; shift
    if "$@"; then ok; else bad "$what"; fi
}
finish() {
    echo "image-test: $pass passed, $fail failed"
    [ "$fail" -eq 0 ]
    exit
}

# ---- the tools ---------------------------------------------------------------------------
if [ "$(id -u)" -ne 0 ]; then
    echo "image-test: podman builds and runs the image as root here; run as root" >&2
    exit 2
fi
# netavark and aardvark-dns: the containers' network (the build stage runs apt-get);
# containernetworking-plugins, slirp4netns, uidmap, fuse-overlayfs: the rest of what
# podman recommends and this test was proven with.
PKGS="podman runc mmdebstrap netavark aardvark-dns containernetworking-plugins slirp4netns
uidmap fuse-overlayfs"
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
    echo "image-test: installing$missing"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends $missing >"$T/apt.log" 2>&1 ||
        { cat "$T/apt.log" >&2; echo "image-test: could not install$missing" >&2; exit 2; }
fi
export CONTAINERS_CONF="$ROOT/docker/podman-containers.conf"
pm() { podman --runtime runc "$@"; }

cleanup() {
    pm rm -f "$RUN_ID" >/dev/null 2>&1
    pm rm -f "$RUN_ID-keys" >/dev/null 2>&1
    pm volume rm -f "$RUN_ID" >/dev/null 2>&1
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

if [ "${SWKDD_IMAGE_FRESH:-0}" = 1 ]; then
    echo "image-test: SWKDD_IMAGE_FRESH=1: removing $IMAGE, the bases and the build cache"
    pm rmi -f "$IMAGE" debian:bookworm debian:bookworm-slim >/dev/null 2>&1
    pm image prune -a -f >/dev/null 2>&1
    pm system prune -f >/dev/null 2>&1
fi

# ---- the bases ---------------------------------------------------------------------------
start=$(date +%s)
if pm image exists debian:bookworm && pm image exists debian:bookworm-slim; then
    echo "image-test: bases debian:bookworm and debian:bookworm-slim present"
    base_s=0
else
    echo "image-test: making the base with mmdebstrap --variant=minbase bookworm"
    if ! mmdebstrap --variant=minbase bookworm "$T/rootfs.tar" >"$T/mmdebstrap.log" 2>&1; then
        bad "mmdebstrap: $(tail -n 10 "$T/mmdebstrap.log")"
        finish
    fi
    if pm import "$T/rootfs.tar" debian:bookworm >"$T/import.log" 2>&1 &&
        pm tag debian:bookworm debian:bookworm-slim; then ok; else
        bad "podman import: $(tail -n 5 "$T/import.log")"
        finish
    fi
    rm -f "$T/rootfs.tar"
    base_s=$(($(date +%s) - start))
fi
check "podman resolves the Dockerfile's FROM debian:bookworm" pm image exists debian:bookworm

# ---- the build ---------------------------------------------------------------------------
start=$(date +%s)
echo "image-test: podman build --format docker -f docker/Dockerfile -t $IMAGE ."
if ! pm build --format docker -f docker/Dockerfile -t "$IMAGE" . >"$T/build.log" 2>&1; then
    bad "podman build: $(tail -n 30 "$T/build.log")"
    finish
fi
ok
build_s=$(($(date +%s) - start))
cached=$(grep -c -- '--> Using cache' "$T/build.log")
size=$(pm image inspect --format '{{.Size}}' "$IMAGE")
echo "image-test: base $base_s s, build $build_s s ($cached steps from the cache), image $((size / 1000000)) MB"
check "the image runs as the swkdd user" test "$(pm image inspect --format '{{.Config.User}}' "$IMAGE")" = swkdd

# ---- keys --------------------------------------------------------------------------------
DB=/var/lib/swkdd/swkdd.db
pm volume create "$RUN_ID" >/dev/null || { bad "podman volume create"; finish; }
admin=$(pm run --rm -v "$RUN_ID:/var/lib/swkdd" "$IMAGE" keys create --name lab-admin \
    --role admin --db "$DB" 2>"$T/keys.err")
check "keys create in the image prints a key: $(cat "$T/keys.err")" \
    sh -c "printf '%s\n' '$admin' | grep -qx 'swk_[A-Za-z0-9_-]\{51\}'"
mkdir -p "$T/secrets"
reader="swk_$(head -c 38 /dev/urandom | base64 -w0 | tr '+/' '-_' | cut -c1-51)"
echo "$reader" >"$T/secrets/key.reader.search"
chmod 0444 "$T/secrets/key.reader.search"
chmod 0755 "$T" "$T/secrets"
if pm run --rm --name "$RUN_ID-keys" -v "$RUN_ID:/var/lib/swkdd" -v "$T/secrets:/run/secrets:ro" \
    --entrypoint swkdd-keys-from-secrets "$IMAGE" "$DB" /run/secrets >"$T/kfs.out" 2>&1 &&
    grep -q "1 keys stored" "$T/kfs.out"; then ok; else
    bad "swkdd-keys-from-secrets in the image: $(cat "$T/kfs.out")"; fi

# ---- the daemon --------------------------------------------------------------------------
if ! pm run -d --name "$RUN_ID" -v "$RUN_ID:/var/lib/swkdd" -p 127.0.0.1::8080 "$IMAGE" \
    >"$T/run.out" 2>&1; then
    bad "podman run: $(cat "$T/run.out")"
    finish
fi
port=$(pm port "$RUN_ID" 8080/tcp | sed -n 's/.*:\([0-9][0-9]*\)$/\1/p' | head -n 1)
URL="http://127.0.0.1:$port"
i=0
until curl -sf -o /dev/null "$URL/healthz" 2>/dev/null || [ $i -ge 600 ]; do
    [ "$(pm inspect --format '{{.State.Running}}' "$RUN_ID")" = true ] || break
    sleep 0.2; i=$((i + 1))
done
check "GET $URL/healthz from the host: $(pm logs "$RUN_ID" 2>&1 | tail -n 3)" curl -sf -o /dev/null "$URL/healthz"
check "the image's HEALTHCHECK passes (podman healthcheck run)" pm healthcheck run "$RUN_ID"

auth() { echo "Authorization: Bearer $1"; }
enrol() { # FILE LABEL: the new record's id
    curl -s -H "$(auth "$admin")" -H 'Content-Type: application/octet-stream' \
        --data-binary "@data/skulls/$1" "$URL/v1/skulls?label=$2&name=$1" |
        grep -o '"id": *"sk_[^"]*"' | head -n 1 | sed 's/.*"\(sk_[^"]*\)"/\1/'
}
id_b=$(enrol openforge_skull_b.stl skull-b)
id_c=$(enrol openforge_skull_c.stl skull-c)
check "two skulls enrolled ($id_b, $id_c)" test -n "$id_b" -a -n "$id_c" -a "$id_b" != "$id_c"
curl -s -H "$(auth "$reader")" -H 'Content-Type: application/octet-stream' \
    --data-binary @data/skulls/openforge_skull_c.stl "$URL/v1/search?k=2" >"$T/search.json"
first=$(grep -o '"rank": *1, *"id": *"sk_[^"]*"' "$T/search.json" | sed 's/.*"\(sk_[^"]*\)"/\1/')
check "search with the reader key: rank 1 is skull c ($id_c): $(head -c 300 "$T/search.json")" \
    test -n "$id_c" -a "$first" = "$id_c"
code=$(curl -s -o /dev/null -w '%{http_code}' -H "$(auth swk_unknown)" "$URL/v1/skulls")
check "an unknown key gets 401 (got $code)" test "$code" = 401
code=$(curl -s -o /dev/null -w '%{http_code}' -H "$(auth "$reader")" -H 'Content-Type: application/octet-stream' \
    --data-binary @data/skulls/openforge_skull_b.stl "$URL/v1/skulls")
check "the reader key may not enrol (got $code)" test "$code" = 403

# ---- stop and remove ---------------------------------------------------------------------
pm stop -t 75 "$RUN_ID" >/dev/null 2>&1
rc=$(pm inspect --format '{{.State.ExitCode}}' "$RUN_ID")
check "podman stop: the daemon exits 0 on SIGTERM (exit $rc): $(pm logs "$RUN_ID" 2>&1 | tail -n 2)" test "$rc" = 0
if pm rm "$RUN_ID" >/dev/null 2>&1 && pm volume rm "$RUN_ID" >/dev/null 2>&1; then ok; else
    bad "podman rm / volume rm"; fi
check "the container is gone" sh -c "! podman --runtime runc container exists '$RUN_ID'"
finish
