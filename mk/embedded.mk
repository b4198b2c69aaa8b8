# mk/embedded.mk - the float-free configuration on a Cortex-M4 (docs/EMBEDDED.md)
#   make cross-size   build lib/'s decoder + fixed renderer and examples/embedded
#                     for arm-none-eabi (-mfloat-abi=soft -DDCTVOL_NO_FLOAT), print
#                     sizes, fail if a floating-point routine is linked, if code
#                     >= 64 KiB or decoder + renderer state >= 256 KiB
#   make m4-qemu      run the image under qemu-system-arm (mps2-an386) and compare
#                     its image hash with the host's fixed-path render
# Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi (qemu-system-arm for m4-qemu).

M4_BUILD  ?= build-m4
M4_PREFIX ?= arm-none-eabi-
M4_CC     := $(M4_PREFIX)gcc
M4_ARCH   := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft
M4_CFLAGS := $(M4_ARCH) -Os -DDCTVOL_NO_FLOAT=1 -DDCTVOL_NO_LOD=1 -ffunction-sections -fdata-sections $(WARN) -Werror \
             -Iinclude -Ilib
M4_LDFLAGS := $(M4_ARCH) --specs=nano.specs --specs=nosys.specs -nostartfiles -Wl,--gc-sections \
              -T examples/embedded/m4.ld
# the decoder and the renderer (render_float.c compiles to nothing here)
M4_LIB_SRC := lib/crc32.c lib/decode.c lib/format.c lib/huffman.c lib/idct.c lib/idct_reduced.c lib/render.c \
              lib/render_classify.c lib/render_fixed.c lib/render_fixmath.c lib/render_float.c \
              lib/render_raw.c lib/render_view.c lib/cache.c lib/decoded.c lib/residual.c lib/geometry.c
M4_LIB_OBJ := $(M4_LIB_SRC:lib/%.c=$(M4_BUILD)/lib/%.o)
M4_DEMO    := $(M4_BUILD)/m4_render.elf
# the small 16-bit volume the demo carries (three macro-blocks a side at most)
M4_VOLUME_ARGS := --dims 40x36x34 --type u16 --bits 12 --scale 1 --quiet

.PHONY: cross-size m4-qemu

$(M4_BUILD)/lib/%.o: lib/%.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  M4CC    $<")
	$(Q)$(M4_CC) $(M4_CFLAGS) -c $< -o $@

$(M4_BUILD)/m4-bin2c: examples/embedded/bin2c.c
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(WARN) -O2 $< -o $@

$(M4_BUILD)/m4_volume.dcv: $(BUILD)/dctvol-phantom
	@mkdir -p $(dir $@)
	$(Q)$(BUILD)/dctvol-phantom $@ $(M4_VOLUME_ARGS)

$(M4_BUILD)/m4_volume.h: $(M4_BUILD)/m4_volume.dcv $(M4_BUILD)/m4-bin2c
	$(Q)$(M4_BUILD)/m4-bin2c $< m4_volume > $@

$(M4_BUILD)/m4_render.o: examples/embedded/m4_render.c $(M4_BUILD)/m4_volume.h $(HDRS)
	@$(if $(Q),echo "  M4CC    $<")
	$(Q)$(M4_CC) $(M4_CFLAGS) -DM4_TARGET -I$(M4_BUILD) -c $< -o $@

$(M4_BUILD)/m4_sizes.o: examples/embedded/m4_sizes.c $(HDRS)
	$(Q)$(M4_CC) $(M4_CFLAGS) -c $< -o $@

$(M4_DEMO): $(M4_BUILD)/m4_render.o $(M4_LIB_OBJ) examples/embedded/m4.ld
	@$(if $(Q),echo "  M4LD    $@")
	$(Q)$(M4_CC) $(M4_LDFLAGS) -Wl,-Map=$(M4_BUILD)/m4_render.map $(M4_BUILD)/m4_render.o $(M4_LIB_OBJ) -o $@

# the same program on the host, against the ordinary library (fixed path)
$(M4_BUILD)/m4-render-host: examples/embedded/m4_render.c $(M4_BUILD)/m4_volume.h $(LIB_A)
	$(Q)$(CC) $(ALLCFLAGS) -I$(M4_BUILD) $< $(LIB_A) $(LDFLAGS) -lm -o $@

cross-size: $(M4_DEMO) $(M4_BUILD)/m4_sizes.o $(M4_BUILD)/m4_volume.dcv ## Cortex-M4 float-free build: sizes and checks
	$(Q)sh examples/embedded/cross_size.sh $(M4_PREFIX) $(M4_DEMO) $(M4_BUILD)/m4_sizes.o \
	  $(M4_BUILD)/m4_volume.dcv $(M4_LIB_OBJ)

m4-qemu: $(M4_DEMO) $(M4_BUILD)/m4-render-host ## run the M4 image in qemu-system-arm, compare with the host
	$(Q)sh examples/embedded/m4_qemu.sh $(M4_DEMO) $(M4_BUILD)/m4-render-host

# The float-free configuration on the host: the same sources with
# -DDCTVOL_NO_FLOAT and $(CC), linked without libm; its image must equal the
# ordinary library's fixed-path image.
M4_NF_OBJ := $(M4_LIB_SRC:lib/%.c=$(M4_BUILD)/host-nofloat/%.o)

$(M4_BUILD)/host-nofloat/%.o: lib/%.c $(HDRS)
	@mkdir -p $(dir $@)
	@$(if $(Q),echo "  CC      $< (no float)")
	$(Q)$(CC) $(WARN) $(OPT) -DDCTVOL_NO_FLOAT=1 -Werror -Iinclude -Ilib -c $< -o $@

$(M4_BUILD)/m4-render-nofloat: examples/embedded/m4_render.c $(M4_BUILD)/m4_volume.h $(M4_NF_OBJ)
	$(Q)$(CC) $(WARN) $(OPT) -DDCTVOL_NO_FLOAT=1 -Werror -Iinclude -I$(M4_BUILD) $< $(M4_NF_OBJ) -o $@

.PHONY: nofloat-host
nofloat-host: $(M4_BUILD)/m4-render-nofloat $(M4_BUILD)/m4-render-host ## host build with -DDCTVOL_NO_FLOAT, same image as the fixed path
	$(Q)a=$$($(M4_BUILD)/m4-render-nofloat) && b=$$($(M4_BUILD)/m4-render-host) && echo "no float: $$a" && \
	  echo "default:  $$b" && [ "$$a" = "$$b" ] && echo "nofloat-host: the float-free build gives the same image"
