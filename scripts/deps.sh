#!/bin/sh
# deps.sh [--build] [PACKAGE...] — installs the Debian packages swkdd needs, only those that
# are missing. Called by `make run`, `make test` and friends; a no-op when everything is
# present. --build: only what compiling the binary needs (scripts/build-release.sh, and so
# the Docker image's build stage, which has no use for the test tools). Further PACKAGEs
# are those a target of its own needs: `make bench-scipy` names python3-scipy
# (bench/eigs_scipy.py times SciPy's eigsh on the operator the pipeline solves), `make
# bench-accuracy` python3-open3d (bench/rescan.py rebuilds each skull as another scanner's
# pipeline would, by Kazhdan's screened Poisson reconstruction, which Debian packages only
# there; neither is needed to build or to run `make test`).
set -eu
# libflann-dev: exact nearest neighbours for the alignment (core/align.c) and the pieces.
# libsvm-dev: the sex estimator's classifier (model/), LIBSVM's C-SVC as the paper used it.
# nettle-dev: SHA-256 of every mesh (common/sha256.c) with the CPU's SHA extensions, 6x the
# portable code it replaced; libarchive already links Nettle.
BUILD_PKGS="gcc make pkg-config libarpack2-dev libsuitesparse-dev libopenblas-dev
liblapacke-dev libmicrohttpd-dev libjansson-dev libsqlite3-dev libarchive-dev libpng-dev
zlib1g-dev libcurl4-openssl-dev libsvm-dev libflann-dev nettle-dev"
# sqlite3, curl: the tests' and the docs' command lines.
# clang, libclang-rt-14-dev: libFuzzer (`make fuzz`) and the leak checker.
# openssl: tests/test_auth.c makes a self-signed certificate for its HTTPS round trip.
# chromium, nodejs: tests/browser.test.sh drives Debian's chromium with playwright-core (npm).
# slurm-wlm, munge: tests/slurm.test.sh starts a one-node Slurm cluster (slurmctld + slurmd
# on localhost, munged with a throw-away key) to run describe --out as a real array job.
# python3 (standard library only): bench/paper_report.py writes `make paper`'s report.
TEST_PKGS="sqlite3 curl clang libclang-rt-14-dev openssl chromium nodejs slurm-wlm munge python3"
if [ "${1:-}" = "--build" ]; then
    shift
    PKGS="$BUILD_PKGS $*"
else
    PKGS="$BUILD_PKGS $TEST_PKGS $*"
fi
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
# npm: part of some nodejs builds; Debian's own nodejs has it as a separate package
case " $PKGS " in *" nodejs "*) command -v npm >/dev/null 2>&1 || missing="$missing npm";; esac
[ -z "$missing" ] && exit 0
echo "deps: installing$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
