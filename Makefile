# dctvol - block 3D-DCT volume codec and renderer.
# make            library and tools into build/
# make test       unit tests (cmocka), one binary per module
# make bench      benchmarks on ../shared/data (not part of the tests)
# make demo       compress a built-in phantom and write a picture
# make help       this list
# V=1 shows the commands. CC, CFLAGS, LDFLAGS, SAN are honoured.

CC      ?= cc
OPT     ?= -O2
WARN    := -std=c99 -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes \
           -Wmissing-prototypes -Wcast-qual -Wundef
CFLAGS  ?=
SAN     ?=
ALLCFLAGS = $(WARN) $(OPT) $(SAN) -Iinclude -Ilib $(CFLAGS)
LDFLAGS ?=
BUILD   ?= build
DATA    ?= ../shared/data

ifeq ($(V),1)
Q :=
else
Q := @
endif

LIB_SRC   := $(sort $(wildcard lib/*.c))
LIB_OBJ   := $(LIB_SRC:lib/%.c=$(BUILD)/obj/lib/%.o)
LIB_A     := $(BUILD)/libdctvol.a
HDRS      := $(wildcard include/*.h lib/*.h)

TEST_SRC  := $(sort $(wildcard tests/test_*.c))
TEST_BIN  := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_UTIL := $(wildcard tests/util_*.c)

# Tools: examples/dctvol-NAME.c -> build/dctvol-NAME. Helpers shared by the
# tools live in examples/tool_*.c.
TOOL_SRC  := $(sort $(wildcard examples/dctvol-*.c))
TOOL_BIN  := $(TOOL_SRC:examples/%.c=$(BUILD)/%)
TOOL_UTIL := $(wildcard examples/tool_*.c) $(wildcard examples/readers/*.c)
PNG_LIBS  := $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng) -lz
# The parallel module (lib/thread*.c, include/dctvol_thread.h) runs on POSIX
# threads (-lpthread, not -pthread: that defines _REENTRANT, which changes
# glibc's feature macros in files compiled and linked in one command);
# -DDCTVOL_NO_THREADS in CFLAGS builds it serial (THREAD_LIBS= then).
THREAD_LIBS ?= -lpthread

.PHONY: all lib tools test bench eval bench-render eval-render eval-termination eval-jitter demo clean help check-heap check-threads

all: lib tools ## library and tools

lib: $(LIB_A) ## the static library build/libdctvol.a

tools: $(TOOL_BIN) ## the command-line tools build/dctvol-*

$(BUILD)/obj/lib/%.o: lib/%.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALLCFLAGS) -c $< -o $@

$(LIB_A): $(LIB_OBJ)
	@$(if $(Q),echo "  AR      $@")
	$(Q)rm -f $@ && ar rcs $@ $^

$(BUILD)/tests/%: tests/%.c $(TEST_UTIL) $(LIB_A) $(wildcard tests/*.h tests/ref/*.c tests/ref/*.h)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALLCFLAGS) -Itests $< $(TEST_UTIL) $(LIB_A) $(LDFLAGS) -lcmocka -lz -lm $(THREAD_LIBS) -o $@

$(BUILD)/dctvol-%: examples/dctvol-%.c $(TOOL_UTIL) $(LIB_A) $(wildcard examples/*.h examples/readers/*.h)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALLCFLAGS) $(TOOL_CFLAGS) -Iexamples $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) $(TOOL_LIBS) -lm $(THREAD_LIBS) -o $@

# The second decoder of docs/FORMAT.md (section 13) as a command: no library code.
$(BUILD)/tests/ref_decode: tests/ref/ref_decode.c tests/ref/ref_decode.h
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (reference decoder)")
	$(Q)$(CC) $(ALLCFLAGS) -DREF_DECODE_MAIN $< $(LDFLAGS) -lm -o $@

test: $(TEST_BIN) tools $(LIB_A) $(BUILD)/tests/ref_decode check-heap check-threads ## build and run every unit test
	@fail=0; for t in $(TEST_BIN); do \
	  echo "== $$t"; $$t || fail=1; \
	done; \
	echo "== tests/test_tools.sh"; BIN=$(BUILD) REF=$(BUILD)/tests/ref_decode bash tests/test_tools.sh || fail=1; \
	echo "== tests/test_render_tools.sh"; BIN=$(BUILD) bash tests/test_render_tools.sh || fail=1; \
	echo "== tests/test_tools_faults.sh"; BIN=$(BUILD) bash tests/test_tools_faults.sh || fail=1; \
	echo "== tests/test_stream.sh"; BIN=$(BUILD) bash tests/test_stream.sh || fail=1; \
	echo "== tests/test_dicom.sh"; BIN=$(BUILD) bash tests/test_dicom.sh || fail=1; \
	echo "== tests/test_hostile.sh"; BIN=$(BUILD) bash tests/test_hostile.sh || fail=1; \
	echo "== tests/readme_examples.sh"; BIN=$(BUILD) CC=$(CC) WARN="$(WARN)" SAN="$(SAN)" bash tests/readme_examples.sh || fail=1; \
	echo "== fuzz/regress replay"; $(MAKE) --no-print-directory fuzz-replay || fail=1; \
	echo "== test-nosimd"; $(MAKE) --no-print-directory test-nosimd || fail=1; \
	if [ $$fail -ne 0 ]; then echo "make test: FAILED"; exit 1; fi; \
	echo "make test: all test binaries passed"

# The portable twins of the run-time SIMD paths (lib/idct.c, lib/render_fixed.c)
# on this host: the library built with -DDCTVOL_NO_SIMD must give the golden
# hashes too (tests/test_golden.c), i.e. the same bits as the AVX2 code.
NOSIMD_OBJ := $(LIB_SRC:lib/%.c=$(BUILD)/nosimd/%.o)
$(BUILD)/nosimd/%.o: lib/%.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (no SIMD)")
	$(Q)$(CC) $(ALLCFLAGS) -DDCTVOL_NO_SIMD -c $< -o $@
$(BUILD)/nosimd/test_golden: tests/test_golden.c $(TEST_UTIL) $(NOSIMD_OBJ) $(wildcard tests/*.h)
	$(Q)$(CC) $(ALLCFLAGS) -Itests $< $(TEST_UTIL) $(NOSIMD_OBJ) $(LDFLAGS) -lcmocka -lz -lm $(THREAD_LIBS) -o $@
.PHONY: test-nosimd
test-nosimd: $(BUILD)/nosimd/test_golden ## the golden hashes with -DDCTVOL_NO_SIMD (the portable twins)
	$(Q)$(BUILD)/nosimd/test_golden

# The decoder's objects must not reference the heap (issue 2): they are
# listed in HEAP_FREE and checked with nm. The encoder, the stdio adapters
# and the optional parallel module (lib/thread*.c) may allocate.
HEAP_FREE := $(filter-out $(BUILD)/obj/lib/encode.o $(BUILD)/obj/lib/stdio.o $(BUILD)/obj/lib/huffbuild.o $(BUILD)/obj/lib/thread%.o,$(LIB_OBJ))
check-heap: $(LIB_OBJ) ## prove the decoder objects reference no malloc/free
	@bad=0; for o in $(HEAP_FREE); do \
	  if nm -u $$o | grep -Eq '\b(malloc|calloc|realloc|free|aligned_alloc|posix_memalign)\b'; then \
	    echo "heap reference in $$o:"; nm -u $$o | grep -E 'alloc|free'; bad=1; fi; \
	done; \
	if [ $$bad -ne 0 ]; then exit 1; fi; \
	echo "check-heap: $(words $(HEAP_FREE)) decoder objects reference no malloc/calloc/realloc/free"

# Only the parallel module may create threads or take locks: every other
# object of lib/ is checked with nm for pthread references.
THREAD_OBJ := $(filter $(BUILD)/obj/lib/thread%.o,$(LIB_OBJ))
check-threads: $(LIB_OBJ) ## prove that only lib/thread*.c reference POSIX threads
	@bad=0; for o in $(filter-out $(THREAD_OBJ),$(LIB_OBJ)); do \
	  if nm -u $$o | grep -q 'pthread_'; then echo "thread reference in $$o:"; nm -u $$o | grep pthread_; bad=1; fi; \
	done; \
	if [ $$bad -ne 0 ]; then exit 1; fi; \
	echo "check-threads: $(words $(filter-out $(THREAD_OBJ),$(LIB_OBJ))) objects of lib/ outside the parallel module reference no pthread_*"

BENCH_HDRS := $(wildcard tests/bench*.h)

$(BUILD)/bench: tests/bench.c $(BENCH_HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests $(CFLAGS) $< $(LIB_A) $(LDFLAGS) -lm $(THREAD_LIBS) -o $@

$(BUILD)/eval: tests/eval.c $(BENCH_HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests $(CFLAGS) $< $(LIB_A) $(LDFLAGS) -lm $(THREAD_LIBS) -o $@

# Render benchmarks use the tools' transfer-function presets (examples/tool_tf.c).
$(BUILD)/bench-render: tests/bench_render.c $(BENCH_HDRS) $(TOOL_UTIL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests -Iexamples $(CFLAGS) $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm $(THREAD_LIBS) -o $@

$(BUILD)/eval-render: tests/eval_render.c $(BENCH_HDRS) $(TOOL_UTIL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests -Iexamples $(CFLAGS) $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm $(THREAD_LIBS) -o $@

bench-render: $(BUILD)/bench-render ## render benchmarks: Tables VIII and X, paths (../shared/data)
	$(BUILD)/bench-render $(DATA)

eval-render: $(BUILD)/eval-render ## Fig. 13: PSNR of renders from compressed data, 64 views
	$(BUILD)/eval-render $(DATA)

$(BUILD)/eval-quality: tests/eval_quality.c $(BENCH_HDRS) $(TOOL_UTIL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests -Iexamples $(CFLAGS) $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm $(THREAD_LIBS) -o $@

eval-termination: $(BUILD)/eval-quality ## early ray termination 0.90..1 vs a fine-step reference (docs/ACCURACY.md)
	$(BUILD)/eval-quality termination $(DATA)

eval-jitter: $(BUILD)/eval-quality ## ray-start jitter on/off vs a fine-step reference (docs/ACCURACY.md)
	$(BUILD)/eval-quality jitter $(DATA)

bench: $(BUILD)/bench ## benchmarks (single thread) on ../shared/data
	$(BUILD)/bench $(DATA)

eval: $(BUILD)/eval ## Table VII / Table V figures on ../shared/data (Markdown)
	$(BUILD)/eval $(DATA)

demo: tools ## compress a built-in phantom, write build/demo-slice.png and render build/demo.png
	$(BUILD)/dctvol-phantom-raw $(BUILD)/demo.raw --dims 128x128x96
	$(BUILD)/dctvol-compress $(BUILD)/demo.raw $(BUILD)/demo.dcv --dims 128x128x96 --type u16 --bits 12 --scale 1
	$(BUILD)/dctvol-info $(BUILD)/demo.dcv --summary
	$(BUILD)/dctvol-slice $(BUILD)/demo.dcv $(BUILD)/demo-slice.png --axis z --index 48
	$(BUILD)/dctvol-render $(BUILD)/demo.dcv $(BUILD)/demo.png --preset phantom --view 30,20 --zoom 1.3 --size 512x512
	@echo "demo: wrote $(BUILD)/demo-slice.png and $(BUILD)/demo.png"

clean: ## remove build/
	rm -rf $(BUILD)

help: ## this list
	@grep -hE '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'

# ==== fuzzing (fuzz/, issue 4) ==================================== begin ====
# This section belongs with fuzz/ (README there); the rest of the Makefile is
# unaffected by it except for the replay line of `test`.
#   make fuzz                          libFuzzer harnesses + seed corpora in $(FUZZ_BUILD)/
#   make fuzz-run FUZZ_SECONDS=N       run each harness N s (default 60); make -j2 runs two
#   make fuzz-afl                      the same harnesses for AFL++ in $(AFL_BUILD)/
#   make fuzz-afl-run AFL_SECONDS=N    each under afl-fuzz -V N (default 60)
#   make fuzz-replay                   fuzz/regress/* through the normal build ($(BUILD)/fuzz/)
# Packages: clang and its libFuzzer runtime (Debian 12: clang, libclang-rt-14-dev),
# afl++ for the AFL targets, zlib1g-dev. FUZZ_CC and AFL_CC pick the compilers.
FUZZ_BUILD   ?= build-fuzz
FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 60
AFL_BUILD    ?= build-afl
AFL_CC       ?= afl-clang-fast
AFL_SECONDS  ?= 60
# fuzz-run reads the regression inputs too; FUZZ_REGRESS= leaves them out
# (to fuzz on while a crash recorded there is not fixed yet).
FUZZ_REGRESS ?= fuzz/regress

FUZZ_HARNESSES := open decode preview render nrrd tf refdec
FUZZ_NAMES   := $(FUZZ_HARNESSES:%=fuzz_%)
FUZZ_HDRS    := fuzz/fuzz_common.h examples/tool.h $(HDRS)
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_CFLAGS   = $(WARN) -g -O1 -Iinclude -Ilib -Iexamples -Ifuzz $(CFLAGS)
AFL_ENV      := AFL_QUIET=1 AFL_USE_ASAN=1 AFL_USE_UBSAN=1
# Per harness: sources linked besides the library, files compiled into the
# harness (fuzz_nrrd.c #includes examples/readers/*.c), libraries,
# dictionary and libFuzzer -max_len.
FUZZ_SRC_nrrd  := examples/tool_util.c
FUZZ_SRC_tf    := examples/tool_tf.c
FUZZ_DEP_nrrd  := $(wildcard examples/readers/*.c examples/readers/*.h)
FUZZ_LIBS_nrrd := -lz
FUZZ_DICT_nrrd := fuzz/nrrd.dict
FUZZ_DICT_tf   := fuzz/tf.dict
FUZZ_LEN_nrrd  := 16384
FUZZ_LEN_tf    := 8192
FUZZ_LEN_decode := 65544
FUZZ_LEN_render := 65633
# fuzz_refdec.c #includes the reference decoder of tests/ref/ (FORMAT.md section 13)
FUZZ_DEP_refdec := tests/ref/ref_decode.c tests/ref/ref_decode.h
# Arithmetic loops run per voxel or per sample: their comparisons are not
# traced (libFuzzer's trace-cmp there costs 2x the executions, and they
# hold no magic numbers to find).
FUZZ_NOCMP     := lib/crc32.c lib/idct.c lib/idct_reduced.c lib/render.c lib/render_classify.c lib/render_fixed.c \
                  lib/render_float.c
fuzz_dict = $(or $(FUZZ_DICT_$(1)),fuzz/dcv.dict)
fuzz_len  = $(or $(FUZZ_LEN_$(1)),65536)

FUZZ_LIB_OBJ := $(LIB_SRC:%.c=$(FUZZ_BUILD)/obj/%.o)
AFL_LIB_OBJ  := $(LIB_SRC:%.c=$(AFL_BUILD)/obj/%.o)
FUZZ_BIN     := $(FUZZ_NAMES:%=$(FUZZ_BUILD)/%)
AFL_BIN      := $(FUZZ_NAMES:%=$(AFL_BUILD)/%)
FUZZ_REPLAY_BIN := $(FUZZ_NAMES:%=$(BUILD)/fuzz/replay_%)
FUZZ_SEEDS   := $(FUZZ_BUILD)/corpus/.stamp

.PHONY: fuzz fuzz-seeds fuzz-run fuzz-afl fuzz-afl-run fuzz-replay
.PHONY: $(FUZZ_HARNESSES:%=fuzz-run-%) $(FUZZ_HARNESSES:%=fuzz-afl-run-%)

fuzz: $(FUZZ_BIN) $(FUZZ_SEEDS) ## libFuzzer harnesses and seed corpora (clang) in build-fuzz/

fuzz-seeds: $(FUZZ_SEEDS) ## seed corpora in build-fuzz/corpus/fuzz_*/ (fuzz/mkseeds.c)

fuzz-run: $(FUZZ_HARNESSES:%=fuzz-run-%) ## run every harness FUZZ_SECONDS (60) s; fails on a crash
	@echo "== fuzz-run: $(FUZZ_SECONDS) s each"; cat $(FUZZ_NAMES:%=$(FUZZ_BUILD)/logs/%.summary)

fuzz-afl: $(AFL_BIN) ## the harnesses for AFL++ (afl-clang-fast, ASan+UBSan) in build-afl/

fuzz-afl-run: $(FUZZ_HARNESSES:%=fuzz-afl-run-%) ## run every harness AFL_SECONDS (60) s under afl-fuzz; fails on a crash
	@echo "== fuzz-afl-run: $(AFL_SECONDS) s each"; cat $(FUZZ_NAMES:%=$(AFL_BUILD)/logs/%-afl.summary)

fuzz-replay: $(FUZZ_REPLAY_BIN) ## replay fuzz/regress/* with the normal build (part of make test)
	@fail=0; for h in $(FUZZ_NAMES); do \
	  $(BUILD)/fuzz/replay_$$h fuzz/regress/$$h || fail=1; \
	done; \
	if [ $$fail -ne 0 ]; then echo "fuzz-replay: FAILED"; exit 1; fi

$(FUZZ_BUILD)/obj/%.o: %.c $(FUZZ_HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  FUZZCC  $<")
	$(Q)$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link $(FUZZ_SAN) \
	  $(if $(filter $<,$(FUZZ_NOCMP)),-fno-sanitize-coverage=trace-cmp) -c $< -o $@

$(AFL_BUILD)/obj/%.o: %.c $(FUZZ_HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  AFLCC   $<")
	$(Q)$(AFL_ENV) $(AFL_CC) $(FUZZ_CFLAGS) -c $< -o $@

$(FUZZ_BUILD)/mkseeds: fuzz/mkseeds.c $(LIB_SRC) $(HDRS) examples/tool_tf.c examples/tool.h
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $@")
	$(Q)$(CC) $(WARN) -O2 -Iinclude -Ilib -Iexamples $(CFLAGS) fuzz/mkseeds.c $(LIB_SRC) examples/tool_tf.c \
	  $(LDFLAGS) -lz -lm -o $@

$(FUZZ_SEEDS): $(FUZZ_BUILD)/mkseeds
	$(Q)rm -rf $(FUZZ_BUILD)/corpus && $(FUZZ_BUILD)/mkseeds $(FUZZ_BUILD)/corpus && touch $@

# Rules of one harness: libFuzzer and AFL++ binaries, replay binary, runs.
define FUZZ_HARNESS_RULES
$(FUZZ_BUILD)/fuzz_$(1): fuzz/fuzz_$(1).c $(FUZZ_HDRS) $(FUZZ_DEP_$(1)) $(FUZZ_LIB_OBJ) $(FUZZ_SRC_$(1):%.c=$(FUZZ_BUILD)/obj/%.o)
	@mkdir -p $$(dir $$@)
	@$$(if $$(Q),echo "  FUZZLD  $$@")
	$$(Q)$$(FUZZ_CC) $$(FUZZ_CFLAGS) -fsanitize=fuzzer $$(FUZZ_SAN) $$< $(FUZZ_SRC_$(1):%.c=$(FUZZ_BUILD)/obj/%.o) \
	  $$(FUZZ_LIB_OBJ) $$(LDFLAGS) $(FUZZ_LIBS_$(1)) -lm -o $$@

$(AFL_BUILD)/fuzz_$(1): fuzz/fuzz_$(1).c $(FUZZ_HDRS) $(FUZZ_DEP_$(1)) $(AFL_LIB_OBJ) $(FUZZ_SRC_$(1):%.c=$(AFL_BUILD)/obj/%.o)
	@mkdir -p $$(dir $$@)
	@$$(if $$(Q),echo "  AFLLD   $$@")
	$$(Q)$$(AFL_ENV) $$(AFL_CC) $$(FUZZ_CFLAGS) -fsanitize=fuzzer $$< $(FUZZ_SRC_$(1):%.c=$(AFL_BUILD)/obj/%.o) \
	  $$(AFL_LIB_OBJ) $$(LDFLAGS) $(FUZZ_LIBS_$(1)) -lm -o $$@

$(BUILD)/fuzz/replay_fuzz_$(1): fuzz/replay.c fuzz/fuzz_$(1).c $(FUZZ_HDRS) $(FUZZ_DEP_$(1)) $(FUZZ_SRC_$(1)) $(LIB_A)
	@mkdir -p $$(dir $$@)
	@$$(if $$(Q),echo "  CC      $$@")
	$$(Q)$$(CC) $$(ALLCFLAGS) -Iexamples -Ifuzz fuzz/replay.c fuzz/fuzz_$(1).c $(FUZZ_SRC_$(1)) $$(LIB_A) \
	  $$(LDFLAGS) $(FUZZ_LIBS_$(1)) -lm -o $$@

fuzz-run-$(1): $(FUZZ_BUILD)/fuzz_$(1) $(FUZZ_SEEDS)
	$$(Q)sh fuzz/run.sh libfuzzer fuzz_$(1) $(FUZZ_BUILD)/fuzz_$(1) $$(FUZZ_SECONDS) $(call fuzz_dict,$(1)) \
	  $(call fuzz_len,$(1)) $(FUZZ_BUILD)/corpus/fuzz_$(1) $$(FUZZ_REGRESS)/fuzz_$(1) $(FUZZ_BUILD)/work/fuzz_$(1) \
	  $(FUZZ_BUILD)/artifacts/fuzz_$(1) $(FUZZ_BUILD)/logs

fuzz-afl-run-$(1): $(AFL_BUILD)/fuzz_$(1) $(FUZZ_SEEDS)
	$$(Q)sh fuzz/run.sh afl fuzz_$(1) $(AFL_BUILD)/fuzz_$(1) $$(AFL_SECONDS) $(call fuzz_dict,$(1)) \
	  $(FUZZ_BUILD)/corpus/fuzz_$(1) $(AFL_BUILD)/out/fuzz_$(1) $(AFL_BUILD)/logs
endef
$(foreach h,$(FUZZ_HARNESSES),$(eval $(call FUZZ_HARNESS_RULES,$(h))))
# ==== fuzzing ========================================================= end ====

# ==== analysis (issue 4, item 5) ================================== begin ====
# Static and dynamic analysis; every target fails on any finding.
#   make -j2 analyze    cppcheck + clang-tidy + gcc -fanalyzer over lib/ and examples/
#   make cppcheck       cppcheck (tests/cppcheck.cfg, tests/cppcheck-suppressions.txt)
#   make clang-tidy     clang-tidy with .clang-tidy, a job per file (stamps in $(BUILD)/analyze/)
#   make gcc-analyzer   gcc -fanalyzer -Werror, a job per file
#   make -j2 valgrind   every unit test (tests/test_*.c) and a chain of tool runs under
#                       memcheck, built in $(VG_BUILD)/ with -O1 -g
#   make tsan           tests/test_threads and tests/test_thread_* under ThreadSanitizer, in $(TSAN_BUILD)/
#                       (TSAN_CC=clang TSAN_BUILD=build-tsan-clang for clang's)
#   make coverage       gcov line and branch coverage of lib/ (tests/coverage.sh), in $(COV_BUILD)/
# Debian 12 packages: cppcheck clang-tidy valgrind; gcc's TSan runtime (libtsan2) comes
# with gcc; clang's is libclang-rt-14-dev (only recommended by clang: name it). ANALYZE_CC: gcc >= 12.
.PHONY: analyze cppcheck clang-tidy gcc-analyzer valgrind valgrind-build valgrind-tools tsan coverage

CPPCHECK      ?= cppcheck
CLANG_TIDY    ?= clang-tidy
ANALYZE_CC    ?= gcc
VALGRIND      ?= valgrind
VG_BUILD      ?= build-vg
TSAN_BUILD    ?= build-tsan
TSAN_CC       ?= $(CC)
COV_BUILD     ?= build-cov

ANALYZE_SRC   := $(LIB_SRC) $(TOOL_SRC) $(sort $(TOOL_UTIL))
ANALYZE_DIR   := $(BUILD)/analyze
ANALYZE_HDRS  := $(HDRS) $(wildcard examples/*.h examples/readers/*.h)
CPPCHECK_FLAGS := --enable=warning,style,performance,portability --std=c99 --platform=unix64 \
                  --error-exitcode=1 --inline-suppr --library=posix --library=tests/cppcheck.cfg \
                  --suppressions-list=tests/cppcheck-suppressions.txt -Iinclude -Ilib -Iexamples -q -j2
TIDY_FLAGS    := -std=c99 -Iinclude -Ilib -Iexamples
# On top of .clang-tidy for lib/ only: the library may call no thread-unsafe function.
TIDY_LIB_CHECKS := concurrency-mt-unsafe
FANALYZER_FLAGS := $(WARN) -O2 -fanalyzer -Werror -Iinclude -Ilib -Iexamples

analyze: cppcheck clang-tidy gcc-analyzer ## cppcheck, clang-tidy, gcc -fanalyzer over lib/ and examples/ (-j2)
	@echo "analyze: cppcheck, clang-tidy and gcc -fanalyzer report nothing"

cppcheck: ## cppcheck over lib/ and examples/
	@echo "  CPPCHECK lib examples"
	$(Q)$(CPPCHECK) $(CPPCHECK_FLAGS) lib examples

clang-tidy: $(ANALYZE_SRC:%.c=$(ANALYZE_DIR)/tidy/%.ok) ## clang-tidy (.clang-tidy) over lib/ and examples/

$(ANALYZE_DIR)/tidy/%.ok: %.c .clang-tidy $(ANALYZE_HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  TIDY    $<")
	$(Q)$(CLANG_TIDY) --quiet $(if $(filter lib/%,$<),--checks=$(TIDY_LIB_CHECKS)) $< -- $(TIDY_FLAGS) $(if $(filter examples/%,$<),$(TOOL_CFLAGS)) \
	  >$@.log 2>&1; rc=$$?; grep -v '^[0-9]* warnings* generated\.$$' $@.log || true; exit $$rc
	@touch $@

gcc-analyzer: $(ANALYZE_SRC:%.c=$(ANALYZE_DIR)/fanalyzer/%.o) ## gcc -fanalyzer -Werror over lib/ and examples/

$(ANALYZE_DIR)/fanalyzer/%.o: %.c $(ANALYZE_HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  ANALYZE $<")
	$(Q)$(ANALYZE_CC) $(FANALYZER_FLAGS) $(if $(filter examples/%,$<),$(TOOL_CFLAGS)) -c $< -o $@

# The threads test needs POSIX threads (in every build, not only here).
$(BUILD)/tests/test_threads $(BUILD)/tests/test_thread_encode: override LDFLAGS += -pthread

# valgrind: memcheck over every unit test, each in its own job (make -j2).
VG_FLAGS      ?= --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect \
                 --track-origins=yes -q
# VG_SKIP: unit tests to leave out (default none; test_faults alone takes ~15 min
# under memcheck on 2 cores, the rest together ~7 min with -j2).
VG_SKIP       ?=
VG_TESTS      := $(filter-out $(VG_SKIP),$(TEST_SRC:tests/%.c=%))
VG_RUNS       := $(VG_TESTS:%=valgrind-run-%)
VG_DIMS       := 40x36x30
.PHONY: $(VG_RUNS)

valgrind: $(VG_RUNS) valgrind-tools ## every unit test and a chain of tool runs under valgrind (-j2)
	@echo "valgrind: $(words $(VG_TESTS)) unit tests and the tool runs are clean"

valgrind-build:
	+$(Q)$(MAKE) -s --no-print-directory BUILD=$(VG_BUILD) OPT="-O1 -g" SAN= \
	  $(VG_TESTS:%=$(VG_BUILD)/tests/%) tools

$(VG_RUNS): valgrind-run-%: valgrind-build
	@echo "  VALGRIND $(VG_BUILD)/tests/$*"
	$(Q)if $(VALGRIND) $(VG_FLAGS) --log-file=$(VG_BUILD)/valgrind-$*.log $(VG_BUILD)/tests/$* \
	    >$(VG_BUILD)/valgrind-$*.out 2>&1 && ! [ -s $(VG_BUILD)/valgrind-$*.log ]; then \
	  echo "  ok      $*: $$(grep -E 'PASSED|passed' $(VG_BUILD)/valgrind-$*.out | tail -n 1)"; \
	else cat $(VG_BUILD)/valgrind-$*.out $(VG_BUILD)/valgrind-$*.log; echo "valgrind: $* FAILED"; exit 1; fi

# The tools: phantom -> compress -> info --check -> decompress -> compare, a slice, renders
# of the .dcv (float, fixed, tiled) and of the raw original, and a truncated file that
# must fail cleanly (exit 1, valgrind's own code 99 would mean an error).
valgrind-tools: valgrind-build
	@echo "  VALGRIND tools"
	$(Q)set -e; b=$(VG_BUILD); d=$(VG_BUILD)/valgrind-tools; rm -rf $$d; mkdir -p $$d; \
	vg() { $(VALGRIND) $(VG_FLAGS) "$$@" >>$$d/log 2>&1 || { cat $$d/log; echo "valgrind: $$* FAILED"; exit 1; }; }; \
	vg $$b/dctvol-phantom-raw $$d/p.raw --dims $(VG_DIMS); \
	vg $$b/dctvol-compress $$d/p.raw $$d/p.dcv --dims $(VG_DIMS) --type u16 --bits 12 --scale 1; \
	vg $$b/dctvol-info $$d/p.dcv --check; \
	vg $$b/dctvol-decompress $$d/p.dcv $$d/d.raw; \
	vg $$b/dctvol-compare-raw $$d/p.raw $$d/d.raw --dims $(VG_DIMS) --type u16; \
	vg $$b/dctvol-slice $$d/p.dcv $$d/s.png --axis y --index 17; \
	vg $$b/dctvol-render $$d/p.dcv $$d/r.png --preset phantom --view 30,20 --size 64x48 --stats; \
	vg $$b/dctvol-render $$d/p.dcv $$d/t.png --preset ct-bone-skin --view 200,-40 --size 64x48 --fixed --tile 20x16; \
	vg $$b/dctvol-render $$d/p.raw $$d/o.png --dims $(VG_DIMS) --type u16 --bits 12 --preset phantom \
	  --view 30,20 --size 64x48; \
	vg $$b/dctvol-compare $$d/r.png $$d/o.png; \
	head -c 3000 $$d/p.dcv >$$d/cut.dcv; rc=0; \
	$(VALGRIND) $(VG_FLAGS) --error-exitcode=99 $$b/dctvol-decompress $$d/cut.dcv $$d/cut.raw >>$$d/log 2>&1 || rc=$$?; \
	if [ $$rc -eq 0 ] || [ $$rc -eq 99 ]; then cat $$d/log; echo "valgrind: truncated file: exit $$rc"; exit 1; fi; \
	echo "  ok      tools: 11 runs clean, the truncated file fails with exit $$rc"

# TSAN_TESTS: the unit tests that run threads (the parallel module's and
# the thread-safety test of the cores, and test_residual: the threaded appender and pool).
TSAN_TESTS ?= $(filter test_threads test_thread_% test_residual,$(TEST_SRC:tests/%.c=%))
tsan: ## the threaded unit tests (TSAN_TESTS) under ThreadSanitizer (TSAN_CC, TSAN_BUILD)
	+$(Q)$(MAKE) -s --no-print-directory BUILD=$(TSAN_BUILD) CC=$(TSAN_CC) OPT="-O1 -g" SAN=-fsanitize=thread \
	  $(TSAN_TESTS:%=$(TSAN_BUILD)/tests/%)
	$(Q)for t in $(TSAN_TESTS); do \
	  echo "  TSAN    $(TSAN_BUILD)/tests/$$t ($(TSAN_CC))"; \
	  TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 $(TSAN_OPTIONS)" $(TSAN_BUILD)/tests/$$t || exit 1; \
	done

coverage: ## gcov line and branch coverage of lib/ from all the tests (tests/coverage.sh)
	+$(Q)MAKE="$(MAKE)" bash tests/coverage.sh $(COV_BUILD)
# ==== analysis ======================================================== end ====

# ==== sections kept in mk/*.mk (one file per subject) =====================
# mk/NAME.mk adds targets of one subject (HTTP source, cross builds, ...);
# each file says what it needs.
include $(sort $(wildcard mk/*.mk))
