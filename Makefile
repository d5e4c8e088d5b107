# swkdd — top-level build. `make run` and `make test` are the two commands of the README.
#
# Layout (README "Layout"): six rooms, each a static library, each compiled with the
# include paths of only the rooms it may use, so that the arrows point one way:
#
#   cli/ -> server/ -> store/ -> model/ -> common/ -> core/   (cli/ may also use store/,
#                                                 model/, common/, core/ directly; and so on)
#
# core/ -> libswkdd.a (the descriptor library), common/ -> libswkdd_common.a, model/ ->
# libswkdd_model.a (the estimator: LIBSVM training and cross-validation), store/ ->
# libswkdd_store.a, server/ -> libswkdd_server.a, cli/ -> libswkdd_cli.a + cli/main.c =
# the one binary `swkdd`. tests/test_*.c -> one test program each, fuzz/fuzz_*.c ->
# libFuzzer targets (scripts/fuzz.sh), bench/*.c -> benchmark programs; these three may
# use every room (tests/support/ holds their shared header-only helpers).
# tests/boundaries.test.sh checks the arrows and the exports of libswkdd.a and libswkdd.so.
# mk/library.mk makes the shared library and `make install`. B selects the build
# directory so that the sanitizer build (build-san) lives beside the normal one.

B        ?= build
SAN      ?= 0
CC       ?= cc
OPT      ?= -O2
CFLAGS   += -std=c11 $(OPT) -g -Wall -Wextra -Werror -MMD -MP

# Libraries: through pkg-config where Debian ships a .pc file. Not for CHOLMOD (bookworm
# has no cholmod.pc), LIBSVM (no libsvm.pc) nor FLANN (its flann.pc requires hdf5 and openmpi, for FLANN's C++
# HDF5 I/O, which swkdd does not use: they would become needed libraries of the binary).
# pkg_memo runs pkg-config once, the first time a recipe needs the flags, so that `make run`
# on a fresh machine asks only after `deps` installed the packages.
PKGS_CORE  := arpack lapacke lapack openblas
PKGS_APP   := libmicrohttpd jansson sqlite3 libarchive libpng zlib libcurl nettle
NOPC_CORE  := -lflann -lcholmod
NOPC_APP   := -lsvm
NOPC_SYS   := -lm -lpthread
pkg_memo    = $(eval $(1) := $$(shell pkg-config $(2)))$($(1))
PC_CFLAGS   = $(call pkg_memo,PC_CFLAGS,--cflags $(PKGS_APP) $(PKGS_CORE))
PC_LIBS_CORE = $(call pkg_memo,PC_LIBS_CORE,--libs $(PKGS_CORE))
PC_LIBS_APP  = $(call pkg_memo,PC_LIBS_APP,--libs $(PKGS_APP))
CPPFLAGS += -I/usr/include/suitesparse $(PC_CFLAGS) -D_GNU_SOURCE
LDLIBS_CORE = $(NOPC_CORE) $(PC_LIBS_CORE) $(NOPC_SYS)
LDLIBS_APP  = $(NOPC_APP) $(PC_LIBS_APP)
LDLIBS   = $(LDLIBS_APP) $(LDLIBS_CORE)

ifeq ($(SAN),1)
CFLAGS  += -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
LDFLAGS += -fsanitize=address,undefined
endif

# The rooms, lowest first, and the include path of each: its own folder and those below.
ROOMS        := core common model store server cli
INC_core     := -Icore
INC_common   := -Icommon $(INC_core)
INC_model    := -Imodel $(INC_common)
INC_store    := -Istore $(INC_model)
INC_server   := -Iserver $(INC_store)
INC_cli      := -Icli $(INC_server)
INC_ALL      := $(INC_cli) -Itests/support

CORE_SRC   := $(wildcard core/*.c)
TEST_SRC   := $(wildcard tests/test_*.c)
BENCH_SRC  := $(wildcard bench/*.c)
FUZZ_SRC   := $(wildcard fuzz/fuzz_*.c)

room_obj    = $(patsubst %.c,$(B)/%.o,$(filter-out cli/main.c,$(wildcard $(1)/*.c)))
CORE_OBJ   := $(call room_obj,core)
TEST_BIN   := $(TEST_SRC:tests/%.c=$(B)/tests/%)
BENCH_BIN  := $(BENCH_SRC:bench/%.c=$(B)/bench/%)

# Link order: a library before the ones it uses.
APP_LIBS   := $(B)/libswkdd_cli.a $(B)/libswkdd_server.a $(B)/libswkdd_store.a $(B)/libswkdd_model.a $(B)/libswkdd_common.a
ALL_LIBS   := $(APP_LIBS) $(B)/libswkdd.a

.PHONY: all deps run test test-run test-sanitize bench bench-scipy bench-accuracy calibrate soak fuzz clean browser-deps

all: $(B)/swkdd $(B)/libswkdd.so $(TEST_BIN) $(BENCH_BIN)

deps:
	@scripts/deps.sh

$(foreach r,$(ROOMS),$(eval $(B)/$(r)/%.o: ROOM_INC = $(INC_$(r))))
$(B)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ROOM_INC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

# store/migrations.c embeds schema/*.sql with .incbin: rebuild it when one changes.
$(B)/store/migrations.o: $(wildcard schema/*.sql)
$(B)/server/routes_meta.o: docs/openapi.json
$(B)/server/calibration.o: bench/calibration.tsv
$(B)/server/open_set.o: bench/open_set.tsv
# server/routes_web.c embeds the intranet page (web/) and a gzip copy of each of its files,
# made here (-n: no name or time stamp, so the bytes depend on the file alone) under
# $(B)/web/, where the assembler's include path finds them: rebuild it when a file changes.
WEB_GZ := $(patsubst %,$(B)/%.gz,$(wildcard web/*.html web/*.css web/*.js web/vendor/three/*.js))
$(B)/web/%.gz: web/%
	@mkdir -p $(dir $@)
	gzip -9nc $< > $@.tmp && mv $@.tmp $@
$(B)/server/routes_web.o: $(wildcard web/*.html web/*.css web/*.js web/vendor/three/*) $(WEB_GZ)
$(B)/server/routes_web.o: CFLAGS += -Wa,-I$(B)

$(B)/libswkdd.a: $(CORE_OBJ)
	@rm -f $@
	ar rcs $@ $^

include mk/library.mk

# The rooms' objects are named only through this pattern, so make would take them for
# intermediates and delete them after linking, and every `make` would rebuild the house.
.SECONDARY:
.SECONDEXPANSION:
$(B)/libswkdd_%.a: $$(call room_obj,$$*)
	@rm -f $@
	ar rcs $@ $^

$(B)/swkdd: $(B)/cli/main.o $(ALL_LIBS)
	$(CC) $(LDFLAGS) $(filter %.o %.a,$^) $(LDLIBS) -o $@

# Only $< is compiled: a test may #include another .c (test_fuzz_regress the fuzz targets).
$(B)/tests/%: tests/%.c $(ALL_LIBS)
	@mkdir -p $(dir $@)
	$(CC) $(INC_ALL) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) $< $(filter %.a,$^) $(LDLIBS) -o $@

# The OOM tests make our own allocations fail one by one (tests/support/alloc_faults.h).
OOM_WRAP = -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=strdup,--wrap=strndup
$(B)/tests/test_registry_oom $(B)/tests/test_core_oom $(B)/tests/test_mesh_list_oom: LDFLAGS += $(OOM_WRAP)

# bench_accuracy's open-set half (bench/open_set/: the padded gallery, the open-set scores,
# the DET figure, bench/open_set.tsv) is compiled into it.
$(B)/bench/bench_accuracy: $(wildcard bench/open_set/*.c)
$(B)/bench/%: bench/%.c $(ALL_LIBS)
	@mkdir -p $(dir $@)
	$(CC) $(INC_ALL) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) $(filter %.c,$^) $(filter %.a,$^) $(LDLIBS) -o $@

run: deps $(B)/swkdd
	scripts/run.sh $(B)/swkdd

# Every test, then the whole suite again under ASan + UBSan.
test: deps
	$(MAKE) test-run
	$(MAKE) test-sanitize

test-run: all browser-deps
	tests/run.sh $(B)

# The browser tests' npm packages (playwright-core only; it drives Debian's chromium and
# never downloads a browser), exactly as tests/browser/package-lock.json pins them.
browser-deps: tests/browser/node_modules/.package-lock.json
tests/browser/node_modules/.package-lock.json: tests/browser/package-lock.json
	cd tests/browser && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error

test-sanitize:
	$(MAKE) B=build-san SAN=1 OPT=-O1 test-run

bench: deps all
	$(B)/bench/bench_speed data/skulls
	$(B)/bench/bench_search $(B)/swkdd
	$(B)/bench/bench_million --cache $(B)/bench-million $(B)/swkdd
	$(B)/bench/bench_align data/skulls
	$(B)/bench/bench_enrol_pairs $(B)/swkdd data/skulls

# The describe time of the 50k skull against SciPy's eigen step alone on the same operator
# (bench/eigs_scipy.py; Debian's python3-scipy), side by side.
bench-scipy: $(B)/swkdd $(B)/bench/write_operator
	scripts/deps.sh python3-scipy
	/usr/bin/python3 bench/eigs_scipy.py --bin $(B) --full

# The re-scans (bench/rescan.py: screened Poisson reconstructions, Debian's python3-open3d,
# installed here only; cached in $(B)/rescan) are the `rescan` perturbation.
bench-accuracy: deps all
	scripts/deps.sh python3-open3d
	/usr/bin/python3 bench/rescan.py data/skulls $(B)/rescan
	$(B)/bench/bench_accuracy data/skulls --rescan $(B)/rescan

# The calibration table the daemon embeds (server/calibration.h), from the benchmark's
# genuine and impostor pairs (the real skulls only: --distractors 0); rebuilds the binary
# with it.
calibrate: deps all
	$(B)/bench/bench_accuracy data/skulls --quick --distractors 0 --dump $(B)/bench-pairs.tsv
	bench/calibrate.sh $(B)/bench-pairs.tsv > bench/calibration.tsv
	$(MAKE) all

.PHONY: calibrate-open-set
# The open-set calibration the daemon embeds (bench/open_set.tsv: thresholds with the FPIR
# and FNIR of the verified score, from the quick bench's mated and non-mated searches with
# the padded gallery and the re-scans) and the DET figure of docs/benchmarks.md; rebuilds
# the binary with it. With the wider search, as the daemon answers: what it screens decides
# which partial fits the non-mated searches of open-border queries meet, so thresholds made
# without it do not hold their rates (docs/benchmarks.md "The wider search from both
# rankings, calibrated with it"). About 80 minutes on 2 cores.
calibrate-open-set: deps all
	scripts/deps.sh python3-open3d
	/usr/bin/python3 bench/rescan.py data/skulls $(B)/rescan
	$(B)/bench/bench_accuracy data/skulls --quick --rescan $(B)/rescan \
	    --open-set bench/open_set.tsv --det docs/det.png
	$(MAKE) all

# The load test (tests/support/soak.h) for SOAK_SECONDS (default 120), then the kill -9 fault test
# with more rounds (FAULT_ROUNDS) than `make test` runs.
SOAK_SECONDS ?= 120
FAULT_ROUNDS ?= 40
soak: deps all
	SWKDD_BIN=$(B)/swkdd $(B)/bench/soak $(SOAK_SECONDS)
	SWKDD_BIN=$(B)/swkdd FAULT_ROUNDS=$(FAULT_ROUNDS) $(B)/tests/test_faults

fuzz: deps
	scripts/fuzz.sh $(FUZZ_SECONDS)

# The paper's experiments on the repo's skulls (docs/paper.md): PAPER/REPORT.md and its PNG
# figures (the raw tables in $(B)/paper-work); the ROC section needs $(B)/bench/bench_roc.
PAPER ?= paper
.PHONY: paper
paper: deps all
	bench/paper.sh $(B) data/skulls $(PAPER)

# docker/Dockerfile built with podman and run for real (as root; its bases made with
# mmdebstrap); `make test` runs it too, as tests/image.test.sh.
.PHONY: image-test
image-test:
	scripts/image-test.sh

clean:
	rm -rf build build-san build-fuzz

-include $(shell find $(B) -name '*.d' 2>/dev/null)
