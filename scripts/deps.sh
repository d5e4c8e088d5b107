#!/bin/sh
# deps.sh — installs the Debian packages swkdd needs, only those that are missing.
# Called by `make run`, `make test` and friends; a no-op when everything is present.
set -eu
# openssl: tests/test_auth.c makes a self-signed certificate for its HTTPS round trip.
# libflann-dev: exact nearest neighbours for the alignment (core/align.c) and the pieces.
# libsvm-dev: the sex estimator's classifier (model/), LIBSVM's C-SVC as the paper used it.
# chromium, nodejs: tests/browser.test.sh drives Debian's chromium with playwright-core (npm).
# slurm-wlm, munge: tests/slurm.test.sh starts a one-node Slurm cluster (slurmctld + slurmd
# on localhost, munged with a throw-away key) to run describe --out as a real array job.
PKGS="gcc make pkg-config libarpack2-dev libsuitesparse-dev libopenblas-dev liblapacke-dev
libmicrohttpd-dev libjansson-dev libsqlite3-dev sqlite3 libarchive-dev libpng-dev zlib1g-dev
libcurl4-openssl-dev curl libsvm-dev clang libclang-rt-14-dev openssl libflann-dev chromium nodejs
slurm-wlm munge"
# Further packages a target of its own needs, named on the command line:
# `make bench-scipy` asks for python3-scipy (bench/eigs_scipy.py times SciPy's eigsh on the
# operator the pipeline solves, the reference the describing speed is read against).
PKGS="$PKGS $*"
missing=""
# python3 (standard library only): bench/paper_report.py writes `make paper`'s report.
PKGS="$PKGS python3"
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
# npm: part of some nodejs builds; Debian's own nodejs has it as a separate package
command -v npm >/dev/null 2>&1 || missing="$missing npm"
[ -z "$missing" ] && exit 0
echo "deps: installing$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
