# ==== README examples and ABI (issue 6, items 4 and 6) ====================
#   make readme-examples   the marked C blocks of README.md ("Using the library")
#                          compiled with $(WARN) -Werror by gcc, clang and g++ against
#                          $(BUILD)/libdctvol.a and run on a phantom (tests/readme_examples.sh)
#   make abi-m4            tests/test_abi.c's table as compile-time checks under
#                          arm-none-eabi-gcc (ILP32, Cortex-M4), default and NO_FLOAT
# Packages (Debian 12): gcc, clang, g++ (build-essential); gcc-arm-none-eabi for abi-m4.
.PHONY: readme-examples abi-m4

readme-examples: $(LIB_A) $(BUILD)/dctvol-phantom ## compile and run the C examples of README.md
	$(Q)BIN=$(BUILD) CC=$(CC) WARN="$(WARN)" bash tests/readme_examples.sh

ABI_M4_CC ?= arm-none-eabi-gcc
abi-m4: ## tests/test_abi.c's ILP32 column checked by the Cortex-M4 compiler (no run)
	$(Q)for nf in 0 1; do \
	  $(ABI_M4_CC) -mcpu=cortex-m4 -mthumb -mfloat-abi=soft $(WARN) -Werror -DDCTVOL_ABI_STATIC \
	    -DDCTVOL_NO_FLOAT=$$nf -Iinclude -fsyntax-only tests/test_abi.c || exit 1; \
	done; echo "abi-m4: the ILP32 table of tests/test_abi.c holds for $(ABI_M4_CC) (float and DCTVOL_NO_FLOAT)"
