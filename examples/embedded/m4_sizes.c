/*
 * m4_sizes.c - the sizes of the caller-placed states on the target, without
 * running anything: each object below is as large as the type it is named
 * for, and `arm-none-eabi-nm -S` reads its size from the object file
 * (mk/embedded.mk, `make cross-size`). Compiled, never linked.
 */
#include "dctvol.h"
#include "dctvol_render.h"

extern const unsigned char m4_sizeof_decoder[sizeof(dctvol_decoder)];
extern const unsigned char m4_sizeof_renderer[sizeof(dctvol_renderer)];
const unsigned char m4_sizeof_decoder[sizeof(dctvol_decoder)] = {0};
const unsigned char m4_sizeof_renderer[sizeof(dctvol_renderer)] = {0};
