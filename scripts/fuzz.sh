#!/bin/sh
# fuzz.sh [SECONDS] — builds every fuzz/fuzz_*.c libFuzzer target with ASan + UBSan
# into build-fuzz/, runs each for SECONDS (default 30) on a seed corpus, and fails if
# any target crashes, leaks, hangs or trips a sanitizer; prints each target's figures
# (executions, coverage, corpus, memory).
#   - the mesh readers (fuzz_read_<format>): against the core sources; seeds in
#     fuzz/seeds/<format>/, the saved regressions in tests/corpus/regress/ and the first
#     kilobytes of the sample skulls. Crashing inputs go to tests/corpus/regress/
#     (test_readers replays them).
#   - the daemon's targets (fuzz_descriptor_json, fuzz_http_request, fuzz_manifest,
#     fuzz_metadata, fuzz_multipart): against the core, common, store, server and cli
#     sources; seeds in
#     fuzz/seeds/<name>/ and tests/corpus/regress-http/<target>/. Crashing inputs go to
#     tests/corpus/regress-http/<target>/ (test_fuzz_regress replays them).
# Crashing inputs are left in build-fuzz/artifacts/.
set -eu
SECONDS_EACH=${1:-30}
[ -n "$SECONDS_EACH" ] || SECONDS_EACH=30
B=build-fuzz
CC=${FUZZ_CC:-clang}
CFLAGS="-std=c11 -g -O1 -fno-omit-frame-pointer -D_GNU_SOURCE -Icore -Icommon -Istore -Iserver -Icli -Itests/support -I/usr/include/suitesparse"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined"
LIBS="-lflann -lcholmod -larpack -llapacke -llapack -lopenblas -lm -lpthread"
APP_LIBS="-lmicrohttpd -ljansson -lsqlite3 -larchive -lpng -lz -lcurl"

command -v "$CC" >/dev/null 2>&1 || { echo "fuzz: $CC not found (scripts/deps.sh installs clang)"; exit 1; }
mkdir -p "$B/core" "$B/app" "$B/artifacts" "$B/corpus"

# The library once, instrumented for coverage but without libFuzzer's main; as an
# archive, so that a target links only the objects it uses (the readers need no BLAS).
objs=""
for src in core/*.c; do
    obj="$B/core/$(basename "$src" .c).o"
    if [ ! -e "$obj" ] || [ "$src" -nt "$obj" ] || [ -n "$(find core -name '*.h' -newer "$obj")" ]; then
        $CC $CFLAGS $SAN -fsanitize=fuzzer-no-link -c "$src" -o "$obj"
    fi
    objs="$objs $obj"
done
rm -f "$B/libswkdd_fuzz.a"
ar rcs "$B/libswkdd_fuzz.a" $objs

# The rooms above core (common/, store/, server/, cli/ but the CLI's main), for the
# daemon's targets.
objs=""
for src in common/*.c store/*.c server/*.c cli/*.c; do
    [ "$src" = cli/main.c ] && continue
    obj="$B/app/$(echo "$src" | tr / _ | sed 's/\.c$/.o/')"
    if [ ! -e "$obj" ] || [ "$src" -nt "$obj" ] ||
       [ -n "$(find core common store server cli -name '*.h' -newer "$obj")" ]; then
        $CC $CFLAGS $SAN -fsanitize=fuzzer-no-link -c "$src" -o "$obj"
    fi
    objs="$objs $obj"
done
rm -f "$B/libswkdd_app_fuzz.a"
ar rcs "$B/libswkdd_app_fuzz.a" $objs

seed_dir() { # seed_dir FORMAT -> a fresh working corpus with every seed for FORMAT
    dir="$B/corpus/$1"
    mkdir -p "$dir"
    [ -d "fuzz/seeds/$1" ] && cp -f fuzz/seeds/"$1"/* "$dir"/ 2>/dev/null || true
    if [ -d tests/corpus/regress ]; then
        for f in tests/corpus/regress/*; do [ -f "$f" ] && cp -f "$f" "$dir"/; done
    fi
    for f in data/skulls/*."$1"; do
        [ -f "$f" ] && head -c 4096 "$f" >"$dir/head-$(basename "$f")"
    done
    echo "$dir"
}

app_seed_dir() { # app_seed_dir TARGET SEEDS -> the corpus of a daemon target
    dir="$B/corpus/$1"
    mkdir -p "$dir"
    [ -d "fuzz/seeds/$2" ] && cp -f fuzz/seeds/"$2"/* "$dir"/ 2>/dev/null || true
    if [ -d "tests/corpus/regress-http/$1" ]; then
        for f in tests/corpus/regress-http/"$1"/*; do [ -f "$f" ] && cp -f "$f" "$dir"/; done
    fi
    echo "$dir"
}

failed=""
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for target in fuzz/fuzz_*.c; do
    name=$(basename "$target" .c)
    case "$name" in ${FUZZ_ONLY:-*}) ;; *) continue ;; esac # FUZZ_ONLY='fuzz_http*' for one
    bin="$B/$name"
    case "$name" in
    fuzz_read_*)
        $CC $CFLAGS $SAN -fsanitize=fuzzer "$target" "$B/libswkdd_fuzz.a" $LIBS -o "$bin"
        corpus=$(seed_dir "${name#fuzz_read_}") ;;
    *)
        $CC $CFLAGS $SAN -fsanitize=fuzzer "$target" "$B/libswkdd_app_fuzz.a" "$B/libswkdd_fuzz.a" \
            $APP_LIBS $LIBS -o "$bin"
        corpus=$(app_seed_dir "$name" "${name#fuzz_}") ;;
    esac
    echo "== $name: ${SECONDS_EACH}s on $(ls "$corpus" | wc -l) seeds"
    if ! "$bin" -max_total_time="$SECONDS_EACH" -max_len=65536 -timeout=20 -rss_limit_mb=2048 \
            -print_final_stats=1 -artifact_prefix="$B/artifacts/$name-" "$corpus" \
            >"$B/$name.log" 2>&1; then
        failed="$failed $name"
        tail -n 40 "$B/$name.log"
    else
        grep -E '^(stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb|#[0-9]+[[:space:]]+DONE)' \
            "$B/$name.log" || true
    fi
done

if [ -n "$failed" ]; then
    echo "fuzz: FAILED:$failed (inputs in $B/artifacts/)"
    exit 1
fi
echo "fuzz: all targets ran ${SECONDS_EACH}s without a crash"
