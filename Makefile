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
TOOL_UTIL := $(wildcard examples/tool_*.c)
PNG_LIBS  := $(shell pkg-config --libs libpng 2>/dev/null || echo -lpng) -lz

.PHONY: all lib tools test bench eval bench-render eval-render demo clean help check-heap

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

$(BUILD)/tests/%: tests/%.c $(TEST_UTIL) $(LIB_A) $(wildcard tests/*.h)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALLCFLAGS) -Itests $< $(TEST_UTIL) $(LIB_A) $(LDFLAGS) -lcmocka -lz -lm -o $@

$(BUILD)/dctvol-%: examples/dctvol-%.c $(TOOL_UTIL) $(LIB_A) $(wildcard examples/*.h)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $<")
	$(Q)$(CC) $(ALLCFLAGS) -Iexamples $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm -o $@

test: $(TEST_BIN) tools check-heap ## build and run every unit test
	@fail=0; for t in $(TEST_BIN); do \
	  echo "== $$t"; $$t || fail=1; \
	done; \
	echo "== tests/test_tools.sh"; BIN=$(BUILD) bash tests/test_tools.sh || fail=1; \
	echo "== tests/test_render_tools.sh"; BIN=$(BUILD) bash tests/test_render_tools.sh || fail=1; \
	if [ $$fail -ne 0 ]; then echo "make test: FAILED"; exit 1; fi; \
	echo "make test: all test binaries passed"

# The decoder's objects must not reference the heap (issue 2): they are
# listed in HEAP_FREE and checked with nm.
HEAP_FREE := $(filter-out $(BUILD)/obj/lib/encode.o $(BUILD)/obj/lib/stdio.o $(BUILD)/obj/lib/huffbuild.o,$(LIB_OBJ))
check-heap: $(LIB_OBJ) ## prove the decoder objects reference no malloc/free
	@bad=0; for o in $(HEAP_FREE); do \
	  if nm -u $$o | grep -Eq '\b(malloc|calloc|realloc|free|aligned_alloc|posix_memalign)\b'; then \
	    echo "heap reference in $$o:"; nm -u $$o | grep -E 'alloc|free'; bad=1; fi; \
	done; \
	if [ $$bad -ne 0 ]; then exit 1; fi; \
	echo "check-heap: $(words $(HEAP_FREE)) decoder objects reference no malloc/calloc/realloc/free"

BENCH_HDRS := $(wildcard tests/bench*.h)

$(BUILD)/bench: tests/bench.c $(BENCH_HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests $(CFLAGS) $< $(LIB_A) $(LDFLAGS) -lm -o $@

$(BUILD)/eval: tests/eval.c $(BENCH_HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests $(CFLAGS) $< $(LIB_A) $(LDFLAGS) -lm -o $@

# Render benchmarks use the tools' transfer-function presets (examples/tool_tf.c).
$(BUILD)/bench-render: tests/bench_render.c $(BENCH_HDRS) $(TOOL_UTIL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests -Iexamples $(CFLAGS) $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm -o $@

$(BUILD)/eval-render: tests/eval_render.c $(BENCH_HDRS) $(TOOL_UTIL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Itests -Iexamples $(CFLAGS) $< $(TOOL_UTIL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm -o $@

bench-render: $(BUILD)/bench-render ## render benchmarks: Tables VIII and X, paths (../shared/data)
	$(BUILD)/bench-render $(DATA)

eval-render: $(BUILD)/eval-render ## Fig. 13: PSNR of renders from compressed data, 64 views
	$(BUILD)/eval-render $(DATA)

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
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'
