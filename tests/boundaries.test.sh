#!/bin/sh
# boundaries.test.sh — the house's arrows (README "Layout") and the library's exports.
#
#   cli/ -> server/ -> store/ -> model/ -> common/ -> core/
#
# 1. Every #include "..." of a room's file (core/, common/, model/, store/, server/, cli/) is
#    resolved as the compiler would (the file's own folder, then the rooms below it); the
#    header found must lie in the file's room or one it may use, and outside core/ the only
#    core header allowed is the public core/swkdd.h. A header that exists only in a room the
#    file may not use (`#include "routes.h"` in store/, `#include "../core/internal.h"` in
#    server/) is a failure: the Makefile's per-room include paths stop the first at compile
#    time, this test stops both.
# 2. In the style of jansson's check-exports: libswkdd.a (core) defines no global symbol
#    that does not start with swkdd_, so that linking it never takes a name from its user;
#    and the shared library libswkdd.so exports exactly the functions swkdd.h declares
#    (mk/library.mk makes its version script from the header).
# Runs from the repo root; the libraries are those beside $SWKDD_BIN (build/ by default).
BIN=${SWKDD_BIN:-build/swkdd}
LIB=$(dirname "$BIN")/libswkdd.a
SO=$(dirname "$BIN")/libswkdd.so
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

# The rooms a room may use, itself first, in include-path order.
uses() {
    case $1 in
    core) echo core ;;
    common) echo common core ;;
    model) echo model common core ;;
    store) echo store model common core ;;
    server) echo server store model common core ;;
    cli) echo cli server store model common core ;;
    esac
}
ROOMS="core common model store server cli"

# resolve FILE NAME: the path the compiler takes for #include "NAME" in FILE (its folder
# first, then the include path of FILE's room); empty when none holds it.
resolve() {
    dir=$(dirname "$1")
    if [ -f "$dir/$2" ]; then
        realpath -m --relative-to=. "$dir/$2"
        return
    fi
    for r in $(uses "${1%%/*}"); do
        [ -f "$r/$2" ] && { echo "$r/$2"; return; }
    done
}

# check_file FILE: one ok or bad per quoted include.
check_file() {
    room=${1%%/*}
    allowed=" $(uses "$room") "
    for name in $(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$1"); do
        target=$(resolve "$1" "$name")
        if [ -z "$target" ]; then
            elsewhere=""
            for r in $ROOMS; do [ -f "$r/$name" ] && elsewhere="$elsewhere $r/$name"; done
            if [ -n "$elsewhere" ]; then
                bad "$1 includes \"$name\", which is only in$elsewhere: $room/ may use $allowed"
            else
                ok # not one of ours (a library header in quotes)
            fi
            continue
        fi
        troom=${target%%/*}
        case "$allowed" in
        *" $troom "*) ;;
        *) bad "$1 includes $target: $room/ may use only$allowed"; continue ;;
        esac
        if [ "$troom" = core ] && [ "$room" != core ] && [ "$target" != core/swkdd.h ]; then
            bad "$1 includes $target: outside core/ only core/swkdd.h is public"
            continue
        fi
        ok
    done
}

for room in $ROOMS; do
    for f in "$room"/*.c "$room"/*.h; do
        [ -f "$f" ] && check_file "$f"
    done
done

if [ ! -f "$LIB" ]; then
    bad "no $LIB to check the exports of (build it first)"
else
    # defined global symbols (T, D, B, R, ... in upper case); weak ones (W, V) count too
    foreign=$(nm -g --defined-only "$LIB" 2>/dev/null | awk 'NF == 3 { print $3 }' |
              grep -v '^swkdd_' | sort -u)
    if [ -n "$foreign" ]; then
        bad "$LIB exports names without the swkdd_ prefix: $(echo $foreign | head -c 400)"
    else
        ok
    fi
fi

if [ ! -f "$SO" ]; then
    bad "no $SO to check the exports of (build it first)"
else
    nm -D --defined-only "$SO" 2>/dev/null | awk 'NF == 3 { print $3 }' | sed 's/@.*//' |
        sort -u >"${TMPDIR:-/tmp}/boundaries.$$"
    foreign=$(grep -v '^swkdd_' "${TMPDIR:-/tmp}/boundaries.$$")
    if [ -n "$foreign" ]; then
        bad "$SO exports names without the swkdd_ prefix: $(echo $foreign | head -c 400)"
    else
        ok
    fi
    # every function of the public header is there (a name the version script dropped
    # would link against libswkdd.a and fail against the shared library), and no other:
    # the core's internal swkdd_ helpers are not part of the ABI
    declared=$(grep -o 'swkdd_[a-z0-9_]*(' core/swkdd.h | tr -d '(' | sort -u)
    missing=""; extra=""
    for f in $declared; do
        grep -qx "$f" "${TMPDIR:-/tmp}/boundaries.$$" || missing="$missing $f"
    done
    for f in $(grep '^swkdd_' "${TMPDIR:-/tmp}/boundaries.$$"); do
        echo "$declared" | grep -qx "$f" || extra="$extra $f"
    done
    if [ -z "$declared" ] || [ -n "$missing" ]; then
        bad "$SO lacks functions swkdd.h declares:${missing:- (none found in the header)}"
    else
        ok
    fi
    if [ -n "$extra" ]; then
        bad "$SO exports names swkdd.h does not declare: $(echo $extra | head -c 400)"
    else
        ok
    fi
    rm -f "${TMPDIR:-/tmp}/boundaries.$$"
fi

echo "boundaries: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
