# ==== scaling measurements (docs/SCALING.md) =========================================
# `make scaling` compresses the CT-like phantom at SCALE_SIZES^3 straight into .dcv
# (one thread: --threads 1, the figures of docs/SCALING.md)
# files in SCALE_DIR (1024^3: 2 GiB raw that never exists; its .dcv is 100 MB, and
# SCALE_DIR needs about 130 MB) and renders each from the file: 1024x1024 one tile
# across (--tile 1024x64) and whole (one 8 MiB accumulation buffer), 4096x4096 with
# --tile 256x256 through the temporary band file (default) and with the band in
# memory (--no-spill). Each step runs SCALE_RUNS times (SCALE_RUNS_BIG for 1024^3)
# under /usr/bin/time (Debian package: time); every run is a line of
# SCALE_DIR/runs.txt (size step seconds peak_KB bytes_read render_ms file_bytes cpu_s;
# seconds elapsed, cpu_s user + system, the fairer figure on a shared machine) and
# SCALE_DIR/medians.txt has the median of each column and the number of runs.
# SCALE_URL=http://host/dir renders the same files from a server that holds them
# (a 1024x1024 one-tile-across step "http"). tests/plot_scaling.c draws
# SCALE_DIR/medians.txt as SCALE_PLOT, docs/scaling.png by default
# (`make scaling-plot`). The tools load libcurl only for a URL, so the default
# build gives the local memory figures (HTTP=0 gives the same). A quick check that it all
# works: make scaling SCALE_SIZES="32 64" SCALE_RUNS=1 (half a minute).
SCALE_DIR ?= /tmp/dctvol-scaling
SCALE_SIZES ?= 256 512 1024
SCALE_RUNS ?= 3
SCALE_RUNS_BIG ?= 1
SCALE_VIEW ?= --preset ct-bone-skin --view 30,20
SCALE_URL ?=
SCALE_PLOT ?= docs/scaling.png

.PHONY: scaling scaling-plot

scaling: tools ## time and peak memory of compress and render, CT phantom 256^3..1024^3 (SCALE_DIR)
	@set -e; d='$(SCALE_DIR)'; b='$(BUILD)'; mkdir -p "$$d"; : >"$$d/runs.txt"; \
	meas() { n=$$1; step=$$2; shift 2; \
	    /usr/bin/time -f '%e %M %U %S' -o "$$d/time.txt" "$$@" >"$$d/out.txt"; \
	    br=$$(sed -n 's/^bytes_read: //p' "$$d/out.txt"); ms=$$(sed -n 's/^time_ms: //p' "$$d/out.txt"); \
	    set -- $$(cat "$$d/time.txt"); cpu=$$(echo "$$3 $$4" | awk '{ printf "%.2f", $$1 + $$2 }'); \
	    echo "$$n $$step $$1 $$2 $${br:-0} $${ms:-0} $$(stat -c %s "$$d/ct$$n.dcv" 2>/dev/null || echo 0) $$cpu" \
	        | tee -a "$$d/runs.txt"; }; \
	for n in $(SCALE_SIZES); do \
	    runs=$(SCALE_RUNS); if [ $$n -ge 1024 ]; then runs=$(SCALE_RUNS_BIG); fi; \
	    for r in $$(seq $$runs); do \
	        meas $$n compress $$b/dctvol-phantom "$$d/ct$$n.dcv" --kind ct --dims $${n}x$${n}x$$n --threads 1 --quiet; done; \
	    for r in $$(seq $$runs); do \
	        meas $$n band1k $$b/dctvol-render "$$d/ct$$n.dcv" "$$d/r1k.png" $(SCALE_VIEW) --size 1024x1024 --tile 1024x64 --stats; \
	        meas $$n whole1k $$b/dctvol-render "$$d/ct$$n.dcv" "$$d/w1k.png" $(SCALE_VIEW) --size 1024x1024 --stats; \
	        meas $$n spill4k $$b/dctvol-render "$$d/ct$$n.dcv" "$$d/r4k.png" $(SCALE_VIEW) --size 4096x4096 --tile 256x256 --stats; \
	        meas $$n memory4k $$b/dctvol-render "$$d/ct$$n.dcv" "$$d/m4k.png" $(SCALE_VIEW) --size 4096x4096 --tile 256x256 --no-spill --stats; \
	        if [ -n '$(SCALE_URL)' ]; then \
	            meas $$n http $$b/dctvol-render '$(SCALE_URL)'/ct$$n.dcv "$$d/h1k.png" $(SCALE_VIEW) --size 1024x1024 --tile 1024x64 --stats; fi; \
	    done; \
	    cmp "$$d/r4k.png" "$$d/m4k.png"; \
	done; \
	awk 'function med(k, c,   i, j, t, a) { for (i = 1; i <= n[k]; i++) { a[i] = v[k, i, c]; \
	        for (j = i; j > 1 && a[j - 1] + 0 > a[j] + 0; j--) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t } } \
	        return a[int((n[k] + 1) / 2)] } \
	    { k = $$1 " " $$2; if (!(k in n)) ks[++m] = k; n[k]++; for (c = 3; c <= 8; c++) v[k, n[k], c] = $$c } \
	    END { for (i = 1; i <= m; i++) { k = ks[i]; print k, med(k, 3), med(k, 4), med(k, 5), med(k, 6), med(k, 7), med(k, 8), n[k] } }' \
	    "$$d/runs.txt" >"$$d/medians.txt"; \
	echo "medians (size step seconds peak_KB bytes_read render_ms file_bytes cpu_s runs):"; cat "$$d/medians.txt"

scaling-plot: $(BUILD)/plot_scaling ## SCALE_PLOT (docs/scaling.png) from SCALE_DIR/medians.txt
	$(BUILD)/plot_scaling '$(SCALE_DIR)/medians.txt' '$(SCALE_PLOT)'

$(BUILD)/plot_scaling: tests/plot_scaling.c tests/plot_draw.h
	@mkdir -p $(dir $@)
	$(CC) $(ALLCFLAGS) $(LDFLAGS) -o $@ $< -lpng -lz -lm

# `make bench-lod` (tests/bench_lod.sh): the level-of-detail trade, docs/ACCURACY.md
# "Level of detail" and docs/SCALING.md: time, bytes read and PSNR against the
# full-resolution picture per level and image size, for the CT head and pelvis of
# DATA and the CT phantom at LOD_BIG^3 (1024: 100 MB in LOD_DIR); `make lod-plot`
# draws LOD_PLOT from LOD_DIR/lod.txt (tests/plot_lod.c). Quick check:
# make bench-lod LOD_SIZES=256 LOD_RUNS=1 LOD_BIG=128
LOD_DIR ?= /tmp/dctvol-lod
LOD_SIZES ?= 256 512 1024 2048
LOD_RUNS ?= 3
LOD_BIG ?= 1024
LOD_PLOT ?= docs/lod.png

.PHONY: bench-lod lod-plot

bench-lod: tools ## level-of-detail trade: time, bytes, PSNR per level and image size (LOD_DIR, DATA)
	LOD_DIR='$(LOD_DIR)' LOD_DATA='$(DATA)' LOD_SIZES='$(LOD_SIZES)' LOD_RUNS='$(LOD_RUNS)' LOD_BIG='$(LOD_BIG)' \
	  LOD_RSS=1 bash tests/bench_lod.sh '$(BUILD)'

lod-plot: $(BUILD)/plot_lod ## LOD_PLOT (docs/lod.png) from LOD_DIR/lod.txt
	$(BUILD)/plot_lod '$(LOD_DIR)/lod.txt' '$(LOD_PLOT)'

$(BUILD)/plot_lod: tests/plot_lod.c tests/plot_draw.h
	@mkdir -p $(dir $@)
	$(CC) $(ALLCFLAGS) $(LDFLAGS) -o $@ $< -lpng -lz -lm
# ==== scaling measurements ================================================== end ====
