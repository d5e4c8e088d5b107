#!/bin/sh
# install.test.sh — `make install` and a program built against the installed library.
#
# 1. `make install PREFIX=$T/prefix`: the binary, libswkdd.a, libswkdd.so.MAJOR.MINOR.PATCH
#    with its soname (readelf) and links, swkdd.h and swkdd.pc, all at their places, the
#    release taken from core/swkdd.h's SWKDD_VERSION_* lines;
# 2. tests/install/skull_vector.c compiled with `pkg-config --cflags --libs swkdd`
#    (PKG_CONFIG_PATH=$T/prefix/lib/pkgconfig) against the shared library, run with
#    LD_LIBRARY_PATH, and against the static one with `pkg-config --static`: both print
#    the installed release and a skull's spectrum equal to the swkdd binary's;
# 3. `make install DESTDIR=$T/stage PREFIX=/usr/local`: the staged swkdd.pc names
#    /usr/local, the program builds from the staging root (PKG_CONFIG_SYSROOT_DIR), and
#    `make uninstall` with the same variables leaves nothing behind.
# The library installed is the one of the normal build beside $SWKDD_BIN; in the sanitizer
# pass (SAN=1) it is build/'s, which `make test` has built before (a program linked to an
# instrumented shared library would need the sanitizer runtime loaded first).
BIN=${SWKDD_BIN:-build/swkdd}
B=$(dirname "$BIN")
if [ "${SAN:-0}" = 1 ]; then
    B=build
    BIN=build/swkdd
    echo "install: the sanitizer pass installs the normal build ($B)"
fi
MESH=${SWKDD_DATA:-data/skulls}/openforge_skull_b.stl
ROOT=$(pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
check() { # DESCRIPTION CMD... : passes when CMD succeeds
    what=$1; shift
    if "$@"; then ok; else bad "$what"; fi
}
# make as a user would run it: not with the variables of a `make test` that runs us
run_make() {
    env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL -u SAN -u OPT -u B \
        make -C "$ROOT" --no-print-directory B="$B" "$@"
}
version_part() { awk -v n="SWKDD_VERSION_$1" '$2 == n { print $3 }' core/swkdd.h; }
MAJOR=$(version_part MAJOR)
VERSION=$MAJOR.$(version_part MINOR).$(version_part PATCH)
check "core/swkdd.h states the release ($VERSION)" sh -c "echo '$VERSION' | grep -qx '[0-9]*\.[0-9]*\.[0-9]*'"

# ---- 1. the files ----------------------------------------------------------------------
P=$T/prefix
if ! run_make install PREFIX="$P" >"$T/install.log" 2>&1; then
    bad "make install PREFIX=$P: $(tail -n 15 "$T/install.log")"
    echo "install: $pass passed, $fail failed"
    exit 1
fi
ok
for f in bin/swkdd lib/libswkdd.a "lib/libswkdd.so.$VERSION" include/swkdd.h lib/pkgconfig/swkdd.pc; do
    check "installed $f" test -f "$P/$f" -a ! -L "$P/$f"
done
check "bin/swkdd is executable" test -x "$P/bin/swkdd"
check "lib/libswkdd.so.$MAJOR -> libswkdd.so.$VERSION" test "$(readlink "$P/lib/libswkdd.so.$MAJOR")" = "libswkdd.so.$VERSION"
check "lib/libswkdd.so -> libswkdd.so.$MAJOR" test "$(readlink "$P/lib/libswkdd.so")" = "libswkdd.so.$MAJOR"
check "the installed header is core/swkdd.h" cmp -s core/swkdd.h "$P/include/swkdd.h"
soname=$(readelf -d "$P/lib/libswkdd.so.$VERSION" 2>/dev/null | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
check "the shared library's soname is libswkdd.so.$MAJOR (readelf: '$soname')" test "$soname" = "libswkdd.so.$MAJOR"
"$P/bin/swkdd" --version >"$T/version.out" 2>&1
check "the installed swkdd names the release: $(cat "$T/version.out")" grep -qx "libswkdd $VERSION" "$T/version.out"

# ---- 2. a program built with pkg-config --------------------------------------------------
export PKG_CONFIG_PATH="$P/lib/pkgconfig"
check "pkg-config --modversion swkdd is $VERSION" test "$(pkg-config --modversion swkdd 2>&1)" = "$VERSION"
check "pkg-config --validate swkdd" pkg-config --validate swkdd
"$BIN" describe --json "$MESH" >"$T/cli.json" 2>"$T/cli.err" || bad "$BIN describe $MESH: $(cat "$T/cli.err")"
# the binary's spectrum, one %.17g value per line, as the program prints it
sed -n 's/.*"spectrum": \[\([^]]*\)\].*/\1/p' "$T/cli.json" | tr -d ' ' | tr ',' '\n' >"$T/cli.spectrum"
bins=$(grep -c . "$T/cli.spectrum")
format=$(sed -n 's/^swkdd descriptor format \([0-9]*\)$/\1/p' "$T/version.out")
printf 'libswkdd %s (header %s)\nformat %s\nspectrum %s\n' "$VERSION" "$VERSION" "$format" "$bins" >"$T/expected"
cat "$T/cli.spectrum" >>"$T/expected"
check "the binary gives a spectrum to compare with ($bins values)" test "$bins" -gt 1

# run_program NAME [ENV=VALUE...]: runs $T/NAME on the mesh, compares with the binary's,
# the maths libraries single-threaded as the binary runs them (core/swkdd.h: the last bits)
run_program() {
    name=$1; shift
    if env OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 "$@" "$T/$name" "$MESH" >"$T/$name.out" 2>"$T/$name.err" &&
        cmp -s "$T/expected" "$T/$name.out"; then
        ok
    else
        bad "$name $MESH ($*): $(head -c 300 "$T/$name.err") $(diff "$T/expected" "$T/$name.out" | head -n 6)"
    fi
}
# shellcheck disable=SC2046 # pkg-config's flags are split on purpose
if cc -std=c11 -Wall -Wextra -Werror tests/install/skull_vector.c -o "$T/shared" \
    $(pkg-config --cflags --libs swkdd) 2>"$T/cc.err"; then ok; else
    bad "cc \$(pkg-config --cflags --libs swkdd): $(head -c 600 "$T/cc.err")"; fi
if [ -x "$T/shared" ]; then
    check "the program needs libswkdd.so.$MAJOR" sh -c "readelf -d '$T/shared' | grep -q 'NEEDED.*\[libswkdd.so.$MAJOR\]'"
    run_program shared LD_LIBRARY_PATH="$P/lib"
    LD_LIBRARY_PATH="$P/lib" ldd "$T/shared" >"$T/ldd.out" 2>&1
    check "it loads the installed library: $(grep libswkdd "$T/ldd.out")" grep -q "libswkdd.so.$MAJOR => $P/lib/libswkdd.so.$MAJOR" "$T/ldd.out"
fi
# Static: libswkdd.a by name (beside libswkdd.so the linker would take the shared one),
# with every library Libs.private and Requires.private name.
static_libs=$(pkg-config --static --libs swkdd | sed 's/-lswkdd\b/-l:libswkdd.a/')
# shellcheck disable=SC2046,SC2086
if cc -std=c11 -Wall -Wextra -Werror tests/install/skull_vector.c -o "$T/static" \
    $(pkg-config --cflags swkdd) $static_libs 2>"$T/cc.err"; then ok; else
    bad "cc with pkg-config --static --libs swkdd ($static_libs): $(head -c 600 "$T/cc.err")"; fi
if [ -x "$T/static" ]; then
    if readelf -d "$T/static" | grep -q 'NEEDED.*libswkdd'; then bad "the static program needs no libswkdd.so"; else ok; fi
    run_program static
fi
# Without Libs.private the static link must fail: the check above proves they are needed.
if cc -std=c11 tests/install/skull_vector.c -o "$T/short" -L"$P/lib" -l:libswkdd.a 2>/dev/null; then
    bad "a static link without the private libraries succeeds (they would be untested)"; else ok; fi
unset PKG_CONFIG_PATH

# ---- 3. DESTDIR staging, and uninstall ----------------------------------------------------
S=$T/stage
if run_make install DESTDIR="$S" PREFIX=/usr/local >"$T/stage.log" 2>&1; then ok; else
    bad "make install DESTDIR=$S PREFIX=/usr/local: $(tail -n 15 "$T/stage.log")"; fi
check "staged under DESTDIR/usr/local" test -f "$S/usr/local/lib/libswkdd.so.$VERSION" -a -f "$S/usr/local/include/swkdd.h"
check "nothing staged outside DESTDIR/usr/local" test "$(ls -A "$S")" = usr -a "$(ls -A "$S/usr")" = local
check "the staged swkdd.pc names /usr/local" grep -qx "prefix=/usr/local" "$S/usr/local/lib/pkgconfig/swkdd.pc"
# shellcheck disable=SC2046
if cc -std=c11 tests/install/skull_vector.c -o "$T/staged" $(PKG_CONFIG_SYSROOT_DIR="$S" \
    PKG_CONFIG_PATH="$S/usr/local/lib/pkgconfig" pkg-config --cflags --libs swkdd) 2>"$T/cc.err"; then
    run_program staged LD_LIBRARY_PATH="$S/usr/local/lib"
else
    bad "cc against the staging root: $(head -c 600 "$T/cc.err")"
fi
if run_make uninstall DESTDIR="$S" PREFIX=/usr/local >"$T/uninstall.log" 2>&1; then ok; else
    bad "make uninstall: $(tail -n 5 "$T/uninstall.log")"; fi
left=$(find "$S" ! -type d)
check "make uninstall removes every installed file${left:+: left $left}" test -z "$left"

echo "install: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
