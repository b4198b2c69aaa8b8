/*
 * m4_render.c - the float-free configuration on a Cortex-M4 (docs/EMBEDDED.md):
 * decode a small .dcv file held in flash (m4_volume.h, generated at build
 * time) and render it with the fixed path into static buffers, one 64 x 8
 * tile at a time, then print an FNV-1a hash of the 8-bit RGBA image.
 *
 * Built with -DDCTVOL_NO_FLOAT and -mfloat-abi=soft, it links no
 * floating-point routine (mk/embedded.mk checks the symbols); the float
 * constants below are only stored, never computed with. The same source
 * builds on the host against the ordinary library (fixed path), and the two
 * hashes must be equal: the fixed path gives the same bits everywhere.
 *
 * On the target (M4_TARGET) the program owns the reset vector, prints with
 * ARM semihosting and exits through it: run it under QEMU
 * (qemu-system-arm -M mps2-an386 -semihosting -kernel m4_render.elf) or a
 * debugger; on a board without one, bkpt stops the core.
 */
#include <stdint.h>
#include <string.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "m4_volume.h"

#define IMG_W 64
#define IMG_H 64
#define TILE_H 8

static dctvol_decoder dec;
static dctvol_renderer ren;
static uint16_t acc[IMG_W * TILE_H * 4];
static uint8_t rgba[IMG_W * TILE_H * 4];

static int mem_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    (void)ctx;
    if (off > sizeof m4_volume || len > sizeof m4_volume - off)
        return DCTVOL_E_EOF;
    memcpy(dst, m4_volume + off, len);
    return 0;
}

#ifdef M4_TARGET
static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void put(const char *s)
{
    (void)semihost(0x04, s); /* SYS_WRITE0 */
}
#else
#include <stdio.h>
static void put(const char *s)
{
    fputs(s, stdout);
}
#endif

static void put_hex(uint64_t v)
{
    char b[17];
    int i;
    for (i = 15; i >= 0; i--, v >>= 4)
        b[i] = "0123456789abcdef"[v & 15u];
    b[16] = 0;
    put(b);
}

static void put_err(const char *what, int err)
{
    put(what);
    put(": ");
    put(dctvol_strerror(err));
    put("\n");
}

static int run(void)
{
    dctvol_source src = {NULL, mem_read, sizeof m4_volume};
    dctvol_info info;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts opts;
    dctvol_tile tile;
    uint64_t h = 14695981039346656037u; /* FNV-1a 64 */
    uint32_t y0, covered = 0;
    size_t i;
    int err;

    if ((err = dctvol_decoder_open(&dec, &src, NULL)) != 0 || (err = dctvol_decoder_info(&dec, &info)) != 0) {
        put_err("open", err);
        return 1;
    }
    memset(&cam, 0, sizeof cam);
    cam.azimuth = 30.0f;
    cam.elevation = 25.0f;
    cam.width = IMG_W;
    cam.height = IMG_H;
    memset(&tf, 0, sizeof tf);
    tf.mode = DCTVOL_MODE_COMPOSITE;
    tf.nalpha = 3;
    tf.alpha[0].value = 0.0f;
    tf.alpha[1].value = 600.0f;
    tf.alpha[2].value = 4095.0f;
    tf.alpha[2].alpha = 0.5f;
    tf.ncolor = 2;
    tf.color[0].rgb[0] = 0.2f;
    tf.color[0].rgb[1] = 0.3f;
    tf.color[0].rgb[2] = 1.0f;
    tf.color[1].value = 4095.0f;
    tf.color[1].rgb[0] = 1.0f;
    tf.color[1].rgb[1] = 0.9f;
    tf.color[1].rgb[2] = 0.6f;
    tf.gradient_weight = 1;
    tf.shading = 1;
    tf.ambient = 0.3f;
    tf.diffuse = 0.7f;
    tf.specular = 0.3f;
    tf.shininess = 12.0f;
    memset(&opts, 0, sizeof opts);
#if DCTVOL_NO_FLOAT
    /* the float path is compiled out: asking for it is an argument error */
    opts.path = DCTVOL_PATH_FLOAT;
    if ((err = dctvol_render_init(&ren, &info, &cam, &tf, &opts)) != DCTVOL_E_ARG) {
        put_err("render_init of the float path did not fail with DCTVOL_E_ARG", err);
        return 1;
    }
#endif
    opts.path = DCTVOL_PATH_FIXED;
    if ((err = dctvol_render_init(&ren, &info, &cam, &tf, &opts)) != 0) {
        put_err("render_init", err);
        return 1;
    }
    for (y0 = 0; y0 < IMG_H; y0 += TILE_H) {
        tile.x0 = 0;
        tile.y0 = y0;
        tile.width = IMG_W;
        tile.height = TILE_H;
        tile.stride = 0;
        tile.rgba = acc;
        if ((err = dctvol_tile_clear(&tile)) != 0 || (err = dctvol_render(&ren, &dec, &tile)) != 0 ||
            (err = dctvol_render_finish(&ren, &tile, rgba, IMG_W * 4)) != 0) {
            put_err("render", err);
            return 1;
        }
        for (i = 0; i < sizeof rgba; i++) {
            h ^= rgba[i];
            h *= 1099511628211u;
            covered += i % 4 == 3 && rgba[i] != 0;
        }
    }
    put("m4_render: 64x64 fixed-path image, FNV-1a 64 of RGBA8 = ");
    put_hex(h);
    put(", pixels covered (hex) ");
    put_hex(covered);
    put("\n");
    return 0;
}

#ifdef M4_TARGET
/* Reset: copy .data, clear .bss, run, exit through semihosting. */
extern uint32_t m4_sidata[], m4_sdata[], m4_edata[], m4_sbss[], m4_ebss[], m4_estack[];
void m4_reset(void);
void m4_fault(void);

void m4_reset(void)
{
    /* word counts from the linker's symbols (distinct objects to C) */
    const size_t nd = ((uintptr_t)m4_edata - (uintptr_t)m4_sdata) / 4, nb = ((uintptr_t)m4_ebss - (uintptr_t)m4_sbss) / 4;
    size_t i;
    int rc;
    for (i = 0; i < nd; i++)
        m4_sdata[i] = m4_sidata[i];
    for (i = 0; i < nb; i++)
        m4_sbss[i] = 0;
    rc = run();
    (void)semihost(0x18, (const void *)(uintptr_t)(rc ? 0x20024u : 0x20026u)); /* SYS_EXIT */
    for (;;)
        ;
}

void m4_fault(void)
{
    put("m4_render: fault\n");
    (void)semihost(0x18, (const void *)(uintptr_t)0x20024u);
    for (;;)
        ;
}

typedef void (*m4_vector)(void);
__attribute__((section(".vectors"), used)) const m4_vector m4_vectors[16] = {
    (m4_vector)(uintptr_t)m4_estack, m4_reset, m4_fault, m4_fault, m4_fault, m4_fault, m4_fault, 0, 0, 0, 0,
    m4_fault, m4_fault, 0, m4_fault, m4_fault};
#else
int main(void)
{
    return run();
}
#endif
