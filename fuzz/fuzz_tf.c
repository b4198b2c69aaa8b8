/*
 * fuzz_tf.c - the transfer-function text parser of dctvol-render
 * (examples/tool_tf.c: tool_tf_parse, tool_tf_parse_range).
 *
 * Input: the text, any bytes. Parsed over [0, 1] and over the value ranges
 * of a few types and bit depths, with error buffers of several sizes
 * (and none). Checks the contract of examples/tool.h: an error message is
 * a terminated string that fits its buffer and names a line, *tf is left
 * alone on failure, and a text the parser accepts never makes
 * dctvol_render_init fail with DCTVOL_E_TF (it checks everything the
 * renderer checks) and renders (both paths, a 5^3 raw volume holding the
 * whole value range, 4x4 pixels).
 */
#include "fuzz_common.h"
#include "dctvol_render.h"
#include "tool.h"

#define TEXT_MAX 65536

static dctvol_renderer rend;

#define VOX 5 /* edge of the test volume */

/* dctvol_render_init accepts what the parser accepted, and both paths
 * render a small raw volume (every value of the type's range present) with it. */
static void renders(const dctvol_transfer *tf, unsigned type, unsigned bits)
{
    static uint8_t bytes[VOX * VOX * VOX * 2];
    static uint16_t acc[4 * 4 * 4];
    static uint8_t rgba[4 * 4 * 4];
    static const unsigned paths[2] = {DCTVOL_PATH_FLOAT, DCTVOL_PATH_FIXED};
    dctvol_raw_volume v;
    dctvol_render_opts o;
    dctvol_info info;
    dctvol_camera cam;
    dctvol_tile t;
    fuzz_mem fm;
    unsigned i, p;
    int err;

    memset(&v, 0, sizeof v);
    v.type = type;
    v.bits = bits;
    v.dims[0] = v.dims[1] = v.dims[2] = VOX;
    fuzz_source(&v.src, &fm, bytes, (size_t)VOX * VOX * VOX * fuzz_type_bytes(type), 1);
    FUZZ_CHECK(dctvol_raw_info(&v, &info) == 0);
    for (i = 0; i < VOX * VOX * VOX; i++) {
        /* a scrambled ramp from vmin to vmax, little-endian */
        int64_t x = info.vmin + ((int64_t)info.vmax - info.vmin) * (int64_t)((i * 37u) % 125u) / 124;
        uint16_t u = (uint16_t)(x < 0 ? x + 65536 : x);
        if (type == DCTVOL_U8) {
            bytes[i] = (uint8_t)x;
        } else {
            bytes[2 * i] = (uint8_t)u;
            bytes[2 * i + 1] = (uint8_t)(u >> 8);
        }
    }
    memset(&cam, 0, sizeof cam);
    cam.width = cam.height = 4;
    cam.azimuth = 30;
    cam.elevation = 20;
    memset(&o, 0, sizeof o);
    for (p = 0; p < 2; p++) {
        o.path = paths[p];
        err = dctvol_render_init(&rend, &info, &cam, tf, &o);
        if (err != 0)
            fprintf(stderr, "fuzz_tf: accepted text, dctvol_render_init: %s\n", dctvol_strerror(err));
        FUZZ_CHECK(err == 0);
        t.x0 = t.y0 = 0;
        t.width = t.height = 4;
        t.stride = 0;
        t.rgba = acc;
        FUZZ_CHECK(dctvol_tile_clear(&t) == 0);
        FUZZ_CHECK(dctvol_render_raw(&rend, &v, &t) == 0);
        FUZZ_CHECK(dctvol_render_finish(&rend, &t, rgba, 16) == 0);
    }
}

static void parse(const char *text, size_t len, const double *range, unsigned type, unsigned bits,
                  size_t errlen)
{
    static char err[512];
    dctvol_transfer tf, before;
    int r;
    size_t n;

    memset(&tf, 0x6b, sizeof tf);
    before = tf;
    memset(err, 'x', sizeof err);
    if (range)
        r = tool_tf_parse_range(text, len, range[0], range[1], &tf, errlen ? err : NULL, errlen);
    else
        r = tool_tf_parse(text, len, &tf, errlen ? err : NULL, errlen);
    FUZZ_CHECK(r == 0 || r == -1);
    if (errlen) {
        const char *nul = (const char *)memchr(err, '\0', errlen);
        FUZZ_CHECK(nul != NULL);                /* terminated inside the buffer */
        n = (size_t)(nul - err);
        FUZZ_CHECK((unsigned char)err[errlen] == 'x'); /* and nothing written past it */
        if (r != 0 && errlen >= 8)
            FUZZ_CHECK(strncmp(err, "line ", 5) == 0 || strncmp(err, "invalid", 7) == 0);
        if (r == 0)
            FUZZ_CHECK(n == 0);
    }
    if (r != 0) {
        FUZZ_CHECK(memcmp(&tf, &before, sizeof tf) == 0);
        return;
    }
    FUZZ_CHECK(tf.nalpha >= 1 && tf.nalpha <= DCTVOL_TF_MAX);
    FUZZ_CHECK(tf.ncolor >= 1 && tf.ncolor <= DCTVOL_TF_MAX);
    renders(&tf, type, bits);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const double r8[2] = {0, 255}, r12[2] = {0, 4095}, ri16[2] = {-32768, 32767};
    static const double r1[2] = {-1, 0};
    static const double bad[2] = {1, 1};
    const char *text = (const char *)(const void *)data;
    if (size > TEXT_MAX)
        return 0;
    parse(text, size, NULL, DCTVOL_U8, 8, 256);
    parse(text, size, r8, DCTVOL_U8, 8, 0);
    parse(text, size, r12, DCTVOL_U16, 12, 1 + size % 40);
    parse(text, size, ri16, DCTVOL_I16, 16, 1);
    parse(text, size, r1, DCTVOL_I16, 1, 100);
    {
        dctvol_transfer tf;
        char e[64];
        FUZZ_CHECK(tool_tf_parse_range(text, size, bad[0], bad[1], &tf, e, sizeof e) == -1);
        FUZZ_CHECK(tool_tf_parse(text, size, NULL, e, sizeof e) == -1);
    }
    return 0;
}
