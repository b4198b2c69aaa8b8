# ==== cross builds under qemu-user (issue 5, item 5) =====================
# The unit tests and the tools built for other hosts and run under qemu-user;
# docs/PORTABILITY.md tells the whole story.
#   make cross-test CROSS=aarch64    build-aarch64/: lib, tests, tools; run them under qemu
#   make cross-test CROSS=s390x      the same for big-endian s390x in build-s390x/
#   make -j2 cross-test-all          both (one arch per job)
#   make cross-sysroot CROSS=...     only fetch the target's cmocka, zlib, libpng
# Debian 12 packages (host): qemu-user gcc-aarch64-linux-gnu gcc-s390x-linux-gnu
# libc6-dev-arm64-cross libc6-dev-s390x-cross, and the foreign architectures known to
# apt (dpkg --add-architecture arm64; dpkg --add-architecture s390x; apt-get update).
# The target's libcmocka0, libcmocka-dev, zlib1g, zlib1g-dev, libpng16-16 and
# libpng-dev are fetched with apt-get download and unpacked (dpkg-deb -x) into
# build-ARCH/sysroot/, not installed: multiarch -dev packages must have the very
# version of the host's, which Debian's archives do not always offer.
# The tools are built without HTTP input (HTTP=0, mk/http.mk: no target libcurl).
# Knobs: CROSS_FAULT_STRIDE / CROSS_MUTATE_STRIDE sample test_faults / test_mutate
# (DCTVOL_FAULT_STRIDE, DCTVOL_MUTATE_STRIDE); CROSS_QUICK=1 (default) sets
# DCTVOL_TEST_QUICK=1, which skips the slowest tests (five double-reference tests
# of test_render, test_idct's IEEE 1180 run, test_faults' encoder loops; CROSS_QUICK=0
# runs them); CROSS_TOOLS_SH=0 leaves out tests/test_tools.sh under qemu;
# CROSS_HOST_BUILD is the host build whose tools give the reference bytes of the
# tool round trip (default $(BUILD)).
.PHONY: cross-test cross-test-all cross-sysroot cross-build

CROSS               ?= aarch64
CROSS_ARCHES        := aarch64 s390x
CROSS_TRIPLE_aarch64 := aarch64-linux-gnu
CROSS_TRIPLE_s390x  := s390x-linux-gnu
CROSS_DEB_aarch64   := arm64
CROSS_DEB_s390x     := s390x
CROSS_PKGS          := libcmocka0 libcmocka-dev zlib1g zlib1g-dev libpng16-16 libpng-dev
CROSS_FAULT_STRIDE  ?= 40
CROSS_MUTATE_STRIDE ?= 16
CROSS_QUICK         ?= 1
CROSS_TOOLS_SH      ?= 1
CROSS_SLOW          := test_render test_faults test_badinput test_codec test_threads test_thread_encode
CROSS_TESTS         := $(filter $(CROSS_SLOW),$(TEST_SRC:tests/%.c=%)) \
                       $(filter-out $(CROSS_SLOW),$(TEST_SRC:tests/%.c=%))
CROSS_HOST_BUILD    ?= $(BUILD)
CROSS_DIMS          := 45x38x33

cross_triple  = $(CROSS_TRIPLE_$(1))
cross_build   = build-$(1)
cross_sysroot = $(CURDIR)/build-$(1)/sysroot
cross_libdir  = $(call cross_sysroot,$(1))/usr/lib/$(CROSS_TRIPLE_$(1))
cross_libdir2 = $(call cross_sysroot,$(1))/lib/$(CROSS_TRIPLE_$(1))
cross_qemu    = QEMU_LD_PREFIX=/usr/$(CROSS_TRIPLE_$(1)) qemu-$(1)

cross-test: cross-test-$(CROSS) ## unit tests and tools for CROSS (aarch64, s390x) under qemu-user

cross-test-all: $(CROSS_ARCHES:%=cross-test-%) ## cross-test for aarch64 and s390x (-j2: one each)

cross-sysroot: cross-sysroot-$(CROSS)

cross-build: cross-build-$(CROSS)

define CROSS_ARCH_RULES
.PHONY: cross-sysroot-$(1) cross-build-$(1) cross-test-$(1) cross-tools-$(1) cross-tools-sh-$(1) $(CROSS_TESTS:%=cross-run-$(1)-%)

cross-sysroot-$(1): $(call cross_build,$(1))/sysroot/.stamp

# apt-get download writes into the current directory; as root it warns that
# _apt cannot write there (harmless).
$(call cross_build,$(1))/sysroot/.stamp:
	@echo "  FETCH   $(CROSS_PKGS:%=%:$(CROSS_DEB_$(1)))"
	$(Q)rm -rf $(call cross_build,$(1))/debs $(call cross_build,$(1))/sysroot
	$(Q)mkdir -p $(call cross_build,$(1))/debs $(call cross_build,$(1))/sysroot
	$(Q)cd $(call cross_build,$(1))/debs && apt-get download -q $(CROSS_PKGS:%=%:$(CROSS_DEB_$(1))) \
	  >download.log 2>&1 || { cat download.log; \
	  echo "cross: apt-get download failed: is the architecture known to apt?" \
	       "(dpkg --add-architecture $(CROSS_DEB_$(1)) && apt-get update)"; exit 1; }
	$(Q)for d in $(call cross_build,$(1))/debs/*.deb; do dpkg-deb -x $$$$d $(call cross_build,$(1))/sysroot || exit 1; done
	$(Q)touch $$@

cross-build-$(1): $(call cross_build,$(1))/sysroot/.stamp
	+$(Q)$(MAKE) --no-print-directory BUILD=$(call cross_build,$(1)) CC=$(call cross_triple,$(1))-gcc HTTP=0 \
	  CFLAGS="-I$(call cross_sysroot,$(1))/usr/include $(CFLAGS)" \
	  LDFLAGS="-L$(call cross_libdir,$(1)) -L$(call cross_libdir2,$(1)) \
	  -Wl,--disable-new-dtags,-rpath,$(call cross_libdir,$(1)):$(call cross_libdir2,$(1)) $(LDFLAGS)" \
	  $(TEST_SRC:tests/%.c=$(call cross_build,$(1))/tests/%) tools

# Every unit test under qemu, one job and one log each (the slow ones first,
# so that make -j packs them well); a failure is recorded, cross-test-ARCH
# reports it after all have run.
cross-test-$(1): $(CROSS_TESTS:%=cross-run-$(1)-%) cross-tools-$(1) $(if $(filter 1,$(CROSS_TOOLS_SH)),cross-tools-sh-$(1))
	$(Q)b=$(call cross_build,$(1)); fail=0; for t in $(CROSS_TESTS); do \
	  if [ "$$$$(cat $$$$b/cross-logs/$$$$t.res)" != ok ]; then echo "  $(1) FAILED $$$$t (log: $$$$b/cross-logs/$$$$t.log)"; fail=1; fi; \
	done; \
	if [ $$$$fail -ne 0 ]; then echo "cross-test $(1): FAILED"; exit 1; fi; \
	echo "cross-test $(1): $(words $(CROSS_TESTS)) unit tests and the tool round trip passed under qemu-$(1)" \
	  "($(if $(filter 1,$(CROSS_QUICK)),DCTVOL_TEST_QUICK=1 )DCTVOL_FAULT_STRIDE=$(CROSS_FAULT_STRIDE)" \
	  "DCTVOL_MUTATE_STRIDE=$(CROSS_MUTATE_STRIDE))"

$(CROSS_TESTS:%=cross-run-$(1)-%): cross-run-$(1)-%: cross-build-$(1)
	$(Q)b=$(call cross_build,$(1)); mkdir -p $$$$b/cross-logs; s=$$$$(date +%s.%N); \
	if DCTVOL_TEST_QUICK=$(CROSS_QUICK) DCTVOL_FAULT_STRIDE=$(CROSS_FAULT_STRIDE) \
	   DCTVOL_MUTATE_STRIDE=$(CROSS_MUTATE_STRIDE) $(call cross_qemu,$(1)) $$$$b/tests/$$* \
	   >$$$$b/cross-logs/$$*.log 2>&1; then r=ok; else r=FAILED; fi; \
	e=$$$$(date +%s.%N); echo $$$$r >$$$$b/cross-logs/$$*.res; \
	printf '  %-7s %-6s %-22s %6.1f s  %s\n' "$(1)" "$$$$r" "$$*" "$$$$(awk "BEGIN { print $$$$e - $$$$s }")" \
	  "$$$$(grep -E 'PASSED|FAILED|SKIPPED' $$$$b/cross-logs/$$*.log | tail -n 2 | tr -s ' \n' ' ')"; \
	if [ $$$$r != ok ]; then tail -n 30 $$$$b/cross-logs/$$*.log; fi

# Tools under qemu against the host's tools: the same raw phantom, .dcv, decoded
# raw volume and rendered PNGs (fixed path, tiles, MIP), byte for byte. In the
# arguments of run, @ stands for the output directory (host/ or target/).
cross-tools-$(1): cross-build-$(1) $(TOOL_BIN:$(BUILD)/%=$(CROSS_HOST_BUILD)/%)
	$(Q)set -e; b=$(call cross_build,$(1)); h=$(CROSS_HOST_BUILD); d=$$$$b/cross-tools; rm -rf $$$$d; \
	mkdir -p $$$$d/host $$$$d/target; \
	run() { o=$$$$1; t=$$$$2; shift 2; \
	  $$$$h/dctvol-$$$$t $$$$(echo "$$$$*" | sed "s|@|$$$$d/host|g") >>$$$$d/host.log 2>&1 || \
	    { cat $$$$d/host.log; echo "cross-tools $(1): host dctvol-$$$$t failed"; exit 1; }; \
	  $(call cross_qemu,$(1)) $$$$b/dctvol-$$$$t $$$$(echo "$$$$*" | sed "s|@|$$$$d/target|g") >>$$$$d/target.log 2>&1 || \
	    { cat $$$$d/target.log; echo "cross-tools $(1): dctvol-$$$$t under qemu failed"; exit 1; }; \
	  cmp $$$$d/host/$$$$o $$$$d/target/$$$$o || { echo "cross-tools $(1): $$$$o differs from the host's"; exit 1; }; }; \
	run p.raw phantom-raw @/p.raw --dims $(CROSS_DIMS); \
	run p.dcv compress @/p.raw @/p.dcv --dims $(CROSS_DIMS) --type u16 --bits 12 --scale 1; \
	run d.raw decompress @/p.dcv @/d.raw; \
	run f.png render @/p.dcv @/f.png --preset phantom --view 30,20 --size 64x48 --fixed; \
	run t.png render @/p.dcv @/t.png --preset ct-bone-skin --view 200,-40 --size 64x48 --fixed --tile 20x16; \
	run m.png render @/p.dcv @/m.png --preset mip --view 10,70 --size 50x40 --fixed; \
	run o.png render @/p.raw @/o.png --dims $(CROSS_DIMS) --type u16 --bits 12 --preset phantom \
	  --view 30,20 --size 64x48 --fixed; \
	$(call cross_qemu,$(1)) $$$$b/dctvol-compare-raw $$$$d/target/p.raw $$$$d/host/d.raw --dims $(CROSS_DIMS) \
	  --type u16 --bits 12 >>$$$$d/target.log 2>&1 || { cat $$$$d/target.log; exit 1; }; \
	$(call cross_qemu,$(1)) $$$$b/dctvol-info $$$$d/host/p.dcv --check >>$$$$d/target.log 2>&1 || \
	  { cat $$$$d/target.log; exit 1; }; \
	echo "  $(1) ok     tools: phantom-raw, compress, decompress, 4 fixed-path renders byte-identical to the host's"

# tests/test_tools.sh with every tool behind a wrapper that runs it under qemu.
cross-tools-sh-$(1): cross-build-$(1)
	$(Q)b=$(call cross_build,$(1)); w=$$$$b/qemu-bin; rm -rf $$$$w; mkdir -p $$$$w $$$$b/cross-logs; \
	for t in $(TOOL_BIN:$(BUILD)/%=%); do \
	  printf '#!/bin/sh\nQEMU_LD_PREFIX=/usr/$(call cross_triple,$(1)) exec qemu-$(1) %s "$$$$@"\n' \
	    "$(CURDIR)/$$$$b/$$$$t" >$$$$w/$$$$t; chmod +x $$$$w/$$$$t; done; \
	s=$$$$(date +%s.%N); \
	if BIN=$$$$w bash tests/test_tools.sh >$$$$b/cross-logs/test_tools.sh.log 2>&1; then r=ok; else r=FAILED; fi; \
	e=$$$$(date +%s.%N); \
	printf '  %-7s %-6s %-22s %6.1f s  %s\n' "$(1)" "$$$$r" "tests/test_tools.sh" "$$$$(awk "BEGIN { print $$$$e - $$$$s }")" \
	  "$$$$(tail -n 1 $$$$b/cross-logs/test_tools.sh.log)"; \
	if [ $$$$r != ok ]; then grep -A5 '^FAIL' $$$$b/cross-logs/test_tools.sh.log | head -n 40; exit 1; fi
endef
$(foreach a,$(CROSS_ARCHES),$(eval $(call CROSS_ARCH_RULES,$(a))))
# ==== cross builds ==================================================== end ====
