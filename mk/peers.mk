# ==== the peers in the repository (issue 11, item 4; docs/ACCURACY.md "Peers") ====
#   make bench-peers          VTK's vtkFixedPointVolumeRayCastMapper, VolPack's
#                             shear-warp and dctvol-render on the same volumes, views
#                             and transfer functions: time to first image, time per
#                             frame, peak RSS, PSNR against a double-precision
#                             reference (pre- and post-classified), alignment proof
#   make bench-codec-peers    dctvol's codec against ZFP (fixed accuracy, fixed rate):
#                             bits/voxel vs SNR, max error, encode/decode Mvoxels/s;
#                             SZ3 points from ../shared/REFERENCE-NUMBERS.md beside
# Both read DATA (../shared/data); PEERS_QUICK=1 runs each on a small phantom made
# with dctvol-phantom-raw instead (no shared data; the CI smoke test). Neither is part
# of `make test`. Debian 12 packages: python3-vtk9 xvfb (VTK), libvolpack1-dev
# (VolPack), libzfp-dev (ZFP); a missing one skips the target with a one-line message.
# Knobs: PEERS_DIR (work files, default $(BUILD)/peers), PEERS_REPS (interleaved
# repetitions, default 3), PEERS_FRAMES (turntable frames, default 8), PEERS_REF_THREADS
# (threads of the reference renders, default 2; not timed), PEERS_PYTHON (the Python
# with Debian's VTK, default /usr/bin/python3), REFNUM (the reference numbers file).
# Code: bench/peers/ (ref_render.c, vp_render.c, vtk_render.py, imgstat.c,
# runstat.c, codec_peers.c, bench_peers.sh).
PEERS_DIR         ?= $(BUILD)/peers
PEERS_QUICK       ?= 0
PEERS_REPS        ?=
PEERS_FRAMES      ?=
PEERS_REF_THREADS ?= 2
PEERS_PYTHON      ?= /usr/bin/python3
REFNUM            ?= $(dir $(abspath $(DATA)))REFERENCE-NUMBERS.md

PEERS_HDR  := bench/peers/peers_common.h $(HDRS) examples/tool.h
PEERS_TOOL := examples/tool_util.c examples/tool_tf.c examples/tool_render_png.c
PEERS_CC    = $(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib -Iexamples -Itests -Ibench/peers $(CFLAGS)

.PHONY: bench-peers bench-codec-peers peers-tools

$(BUILD)/peers-bin/ref_render: bench/peers/ref_render.c $(PEERS_HDR) $(PEERS_TOOL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(PEERS_CC) $< $(PEERS_TOOL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm -pthread -o $@

$(BUILD)/peers-bin/imgstat: bench/peers/imgstat.c $(PEERS_HDR) $(PEERS_TOOL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(PEERS_CC) $< $(PEERS_TOOL) $(LIB_A) $(LDFLAGS) $(PNG_LIBS) -lm -o $@

$(BUILD)/peers-bin/runstat: bench/peers/runstat.c
	@mkdir -p $(dir $@)
	$(Q)$(PEERS_CC) $< -o $@

# VolPack and ZFP programs are built only when their headers are there.
$(BUILD)/peers-bin/vp_render: bench/peers/vp_render.c $(PEERS_HDR) $(PEERS_TOOL) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(PEERS_CC) $< $(PEERS_TOOL) $(LIB_A) $(LDFLAGS) -lvolpack $(PNG_LIBS) -lm -o $@

$(BUILD)/peers-bin/codec_peers: bench/peers/codec_peers.c $(BENCH_HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(PEERS_CC) $< $(LIB_A) $(LDFLAGS) -lzfp -lm -o $@

peers-tools: tools $(BUILD)/peers-bin/ref_render $(BUILD)/peers-bin/imgstat $(BUILD)/peers-bin/runstat

bench-peers: peers-tools ## VTK, VolPack and dctvol-render: time, memory, PSNR vs a double reference (DATA; PEERS_QUICK=1)
	@if [ ! -f /usr/include/volpack.h ]; then \
	  echo "bench-peers: VolPack not found (apt-get install libvolpack1-dev): skipped"; exit 0; fi; \
	$(MAKE) -s --no-print-directory $(BUILD)/peers-bin/vp_render && \
	BIN=$(BUILD) PB=$(BUILD)/peers-bin DATA='$(DATA)' PEERS_DIR='$(PEERS_DIR)' PEERS_QUICK='$(PEERS_QUICK)' \
	PEERS_REPS='$(PEERS_REPS)' PEERS_FRAMES='$(PEERS_FRAMES)' PEERS_REF_THREADS='$(PEERS_REF_THREADS)' \
	PEERS_PYTHON='$(PEERS_PYTHON)' bash bench/peers/bench_peers.sh

bench-codec-peers: tools ## dctvol's codec vs ZFP: bpv/SNR curves, max error, Mvoxels/s; SZ3 points (DATA; PEERS_QUICK=1)
	@if [ ! -f /usr/include/zfp.h ]; then \
	  echo "bench-codec-peers: ZFP not found (apt-get install libzfp-dev): skipped"; exit 0; fi; \
	$(MAKE) -s --no-print-directory $(BUILD)/peers-bin/codec_peers && \
	BIN=$(BUILD) PB=$(BUILD)/peers-bin DATA='$(DATA)' PEERS_DIR='$(PEERS_DIR)' PEERS_QUICK='$(PEERS_QUICK)' \
	PEERS_REPS='$(PEERS_REPS)' REFNUM='$(REFNUM)' bash bench/peers/bench_codec_peers.sh

# make bench-bound-peers: the residual layer (lossless, --max-error) against JPEG-LS
# (libcharls-dev, slice by slice, lossless and near-lossless), zstd -19, xz -9 and
# SZ3's points of REFERENCE-NUMBERS.md (bench/peers/bench_bound_peers.sh; DATA;
# BOUND_QUICK=1 the CT head only). Without libcharls-dev the JPEG-LS column says so.
BOUND_DIR   ?= $(BUILD)/bound-peers
BOUND_QUICK ?= 0
$(BUILD)/peers-bin/jpegls_peer: bench/peers/jpegls_peer.c
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(CFLAGS) $< $(LDFLAGS) -lcharls -lm -o $@
.PHONY: bench-bound-peers
bench-bound-peers: tools ## the residual layer vs JPEG-LS, zstd, xz (lossless) and SZ3's points (--max-error) (DATA)
	@if [ -f /usr/include/charls/charls.h ]; then $(MAKE) -s --no-print-directory $(BUILD)/peers-bin/jpegls_peer; \
	  else echo "bench-bound-peers: CharLS not found (apt-get install libcharls-dev): no JPEG-LS column"; fi; \
	BIN=$(BUILD) PB=$(BUILD)/peers-bin DATA='$(DATA)' REFNUM='$(REFNUM)' BOUND_DIR='$(BOUND_DIR)' BOUND_QUICK='$(BOUND_QUICK)' \
	bash bench/peers/bench_bound_peers.sh
# make bench-profiles: the quantization profiles (--profile paper, mse) against SZ3's
# points of REFERENCE-NUMBERS.md, and the decoder's speed on both (bench/peers/bench_profiles.sh;
# DATA; PROF_REPS turns, default 5; PROF_QUICK=1 the CT head only, no timing).
PROF_DIR   ?= $(BUILD)/profiles
PROF_QUICK ?= 0
PROF_REPS  ?= 5
.PHONY: bench-profiles
bench-profiles: tools ## quantization profiles paper/mse vs SZ3's points, and decode speed (DATA)
	@BIN=$(BUILD) DATA='$(DATA)' REFNUM='$(REFNUM)' PROF_DIR='$(PROF_DIR)' PROF_QUICK='$(PROF_QUICK)' PROF_REPS='$(PROF_REPS)' \
	bash bench/peers/bench_profiles.sh
# make bench-levers: the planned format changes of issue 15 (a smaller index entry,
# context-adaptive AC coding, no overlap) modelled on today's mse files against SZ3's points
# (bench/levers/levers.sh, ac_model.c; DATA). Estimates for a plan, not files.
LEV_DIR ?= $(BUILD)/levers
$(BUILD)/levers-bin/ac_model: bench/levers/ac_model.c $(HDRS) $(LIB_A)
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $(SAN) -Iinclude -Ilib $(CFLAGS) $< $(LIB_A) $(LDFLAGS) -lm -pthread -o $@
.PHONY: bench-levers
bench-levers: tools $(BUILD)/levers-bin/ac_model ## issue 15's planned format changes modelled against SZ3's points (DATA)
	@BIN=$(BUILD) DATA='$(DATA)' REFNUM='$(REFNUM)' LEV_DIR='$(LEV_DIR)' ACM=$(BUILD)/levers-bin/ac_model bash bench/levers/levers.sh
# ==== the peers ============================================================= end ====
