/*
 * fuzz_render.c - render a .dcv straight from memory with the renderer of
 * include/dctvol_render.h: both paths (fixed point and float), composite and
 * MIP, a transfer function, camera and options built from the first TF_BYTES
 * bytes of the input (so that invalid ones are exercised too), the DC
 * approximation, a tile smaller than the image, and optionally the "raw
 * original" path over the same bytes.
 *
 * Input: TF_BYTES control bytes, then the .dcv, rendered with its CRCs
 * recomputed (fuzz_fix_crcs; when that changed it, the input as it is is
 * only opened and its first macro-block decoded). Frames: the fixed and
 * the float path in the mode of bit 0 of b[0], one of them with tiles, and
 * with bit 4 of b[36] both paths in the other mode, without tiles (tiles
 * and the other mode only for files of one or two macro-blocks). At most
 * FUZZ_RENDER_MAX_MB macro-blocks of FUZZ_RENDER_MAX_WORK voxels in all.
 * Control bytes (b[i]):
 *   0   flags: 1 MIP first, 2 gradient weighting, 4 shading, 8 DC
 *       approximation, 16 no_skip, 32 camera matrix, 64 INVALID mode (raw
 *       counts and one field set to raw float bits), 128 tiles
 *   1,2 image width, height: 1 + b % 48
 *   3   tiles: bit 0 two columns, bit 1 one pixel narrower, bit 2 two rows,
 *       bit 3 one pixel lower (at most 3 x 3 tiles), bit 4 tiles in the float
 *       frame (else in the fixed one; the other frames are one tile);
 *       bits 5-7 the level of detail: 0-3 that level, 4 DCTVOL_LOD_AUTO, 5
 *       auto with bias +1.5 and the frame through dctvol_render_mb rendered
 *       at level (mb % 4) by dctvol_render_mb_level, 6 auto with bias -1,
 *       7 an invalid lod (7: DCTVOL_E_ARG)
 *   4,5 alpha / colour point counts: 1 + b % 32 (INVALID: b)
 *   6-8 azimuth, elevation, roll; 9 zoom; 10 step; 11,12 pan
 *   13  termination; 14 DC approximation n; 15 its sd
 *   16  lights: b % 5 (INVALID: b); 17-28 their directions, signed
 *   29-32 ambient, diffuse, specular, shininess; 33 gradient_full
 *   34,35 MIP window (equal: the value range)
 *   36  flags: 1 fixed path through dctvol_render_mb (else the float
 *       path), 2 fast IDCT, 4 also render the bytes as a raw volume,
 *       8 tile stride padded, 16 also the other mode (two more frames),
 *       32 two-sided lighting, 64/128 jitter: (b >> 6) % 3 (default, on, off)
 *   37  camera matrix: one of the 48 signed permutations
 *   38-43 raw volume: type, bits, dims (1 + b % 33 each), byte offset
 *   44-59 8 alpha points: value step, opacity
 *   60-91 8 colour points: value step, r, g, b (points 8..31 repeat them);
 *       value steps are (step + 1) / 1024 of the value range, one float ulp
 *       for a step of 0
 *   92  INVALID: which field; 93-96 its raw float bits
 * In valid mode the transfer function obeys docs/RENDER.md section 3, so
 * dctvol_render_init must not answer DCTVOL_E_TF. The counters of a frame
 * rendered without error must add up (docs/RENDER.md section 6).
 */
#include <math.h>

#include "fuzz_common.h"
#include "dctvol_render.h"

#define TF_BYTES 97
#define IMG_MAX 48
#define PAD_MAX 3

static dctvol_decoder dec;
static dctvol_renderer rend;
/* format 2: the decoded volume's slots (dctvol_render_decoded), 16-aligned */
static uint64_t f2mem[(4 * DCTVOL_DECODED_SLOT + 16) / 8];
static uint8_t fixed[FUZZ_MAX_INPUT];
static uint16_t acc[IMG_MAX * (IMG_MAX + PAD_MAX) * 4];
static uint8_t img[IMG_MAX * IMG_MAX * 4];

typedef struct setup {
    const uint8_t *b;
    int invalid;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts opts;
    uint32_t tw, th;      /* tile */
    size_t pad;           /* tile stride - tile width */
} setup;

static float raw_float(const uint8_t *p)
{
    uint32_t u = fuzz_rd32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static void make_camera(setup *s)
{
    static const unsigned perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    const uint8_t *b = s->b;
    dctvol_camera *c = &s->cam;
    memset(c, 0, sizeof *c);
    c->width = 1u + b[1] % IMG_MAX;
    c->height = 1u + b[2] % IMG_MAX;
    c->azimuth = (float)(b[6] * (360.0 / 256));
    c->elevation = (float)((int8_t)b[7] * (90.0 / 128));
    c->roll = (float)(b[8] * (360.0 / 256));
    c->zoom = b[9] ? (float)(b[9] / 64.0) : 0.0f;
    c->step = b[10] ? (float)(b[10] / 32.0) : 0.0f;
    c->pan[0] = (float)((int8_t)b[11] / 2.0);
    c->pan[1] = (float)((int8_t)b[12] / 2.0);
    if (b[0] & 32) {
        unsigned p = b[37] % 48, row;
        c->use_matrix = 1;
        for (row = 0; row < 3; row++)
            c->matrix[3 * row + perm[p / 8][row]] = ((p >> row) & 1) ? -1.0f : 1.0f;
    }
    s->tw = c->width;
    s->th = c->height;
    if (b[0] & 128) {
        /* each tile re-reads every macro-block it meets: keep them few */
        s->tw = (b[3] & 1) ? (c->width + 1) / 2 : c->width;
        s->th = (b[3] & 4) ? (c->height + 1) / 2 : c->height;
        if ((b[3] & 2) && s->tw > 1)
            s->tw--;
        if ((b[3] & 8) && s->th > 1)
            s->th--;
    }
    s->pad = (b[36] & 8) ? PAD_MAX : 0;
}

static void make_tf(setup *s, const dctvol_info *h)
{
    const uint8_t *b = s->b;
    dctvol_transfer *tf = &s->tf;
    const double vmin = h->vmin, range = (double)h->vmax - h->vmin;
    unsigned j, k, cum;
    memset(tf, 0, sizeof *tf);
    tf->mode = (b[0] & 1) ? DCTVOL_MODE_MIP : DCTVOL_MODE_COMPOSITE;
    tf->nalpha = s->invalid ? b[4] : 1u + b[4] % DCTVOL_TF_MAX;
    tf->ncolor = s->invalid ? b[5] : 1u + b[5] % DCTVOL_TF_MAX;
    /* values increase by range (step + 1) / 1024, or for a step of 0 by one
     * float ulp: the narrowest segment a transfer function may have */
    for (j = 0, cum = 0; j < DCTVOL_TF_MAX; j++) {
        const uint8_t *p = b + 44 + 2 * (j % 8);
        cum += 1u + p[0];
        tf->alpha[j].value = j > 0 && p[0] == 0 ? nextafterf(tf->alpha[j - 1].value, HUGE_VALF)
                                                : (float)(vmin + range * ((double)cum - 64) / 1024);
        tf->alpha[j].alpha = (float)(p[1] / 255.0);
    }
    for (j = 0, cum = 0; j < DCTVOL_TF_MAX; j++) {
        const uint8_t *p = b + 60 + 4 * (j % 8);
        cum += 1u + p[0];
        tf->color[j].value = j > 0 && p[0] == 0 ? nextafterf(tf->color[j - 1].value, HUGE_VALF)
                                                : (float)(vmin + range * ((double)cum - 64) / 1024);
        for (k = 0; k < 3; k++)
            tf->color[j].rgb[k] = (float)(p[1 + k] / 255.0);
    }
    tf->gradient_weight = (b[0] & 2) != 0;
    tf->gradient_full = b[33] ? (float)(b[33] / 255.0 * range / 4) : 0.0f;
    tf->shading = (b[0] & 4) != 0;
    tf->two_sided = (b[36] & 32) != 0;
    tf->ambient = (float)(b[29] / 64.0);
    tf->diffuse = (float)(b[30] / 64.0);
    tf->specular = (float)(b[31] / 64.0);
    tf->shininess = (float)(b[32] / 2.0);
    tf->nlights = s->invalid ? b[16] : b[16] % (DCTVOL_MAX_LIGHTS + 1u);
    for (j = 0; j < DCTVOL_MAX_LIGHTS; j++) {
        for (k = 0; k < 3; k++)
            tf->light[j][k] = (float)((int8_t)b[17 + 3 * j + k] / 127.0);
        if (!s->invalid && tf->light[j][0] == 0 && tf->light[j][1] == 0 && tf->light[j][2] == 0)
            tf->light[j][2] = 1;
    }
    if (b[34] != b[35]) {
        unsigned lo = b[34] < b[35] ? b[34] : b[35], hi = b[34] < b[35] ? b[35] : b[34];
        tf->mip_window[0] = (float)(vmin + range * lo / 255.0);
        tf->mip_window[1] = (float)(vmin + range * hi / 255.0);
    }
}

static void make_opts(setup *s)
{
    const uint8_t *b = s->b;
    dctvol_render_opts *o = &s->opts;
    memset(o, 0, sizeof *o);
    o->termination = b[13] ? (float)(b[13] / 200.0) : 0.0f;
    o->dc_approx = (b[0] & 8) != 0;
    o->dc_n = b[14] * 2u;
    o->dc_sd = (float)(b[15] / 8.0);
    o->no_skip = (b[0] & 16) != 0;
    o->jitter = (unsigned)(b[36] >> 6) % 3u;
    switch (b[3] >> 5) {
    case 4: o->lod = DCTVOL_LOD_AUTO; break;
    case 5: o->lod = DCTVOL_LOD_AUTO; o->lod_bias = 1.5f; break;
    case 6: o->lod = DCTVOL_LOD_AUTO; o->lod_bias = -1.0f; break;
    default: o->lod = (unsigned)(b[3] >> 5); break; /* 0..3, or 7: invalid */
    }
}

/* INVALID mode: one field gets raw float bits (NaN, infinities, negatives...). */
static void corrupt(setup *s)
{
    const uint8_t *b = s->b;
    float f = raw_float(b + 93);
    dctvol_transfer *tf = &s->tf;
    unsigned la = tf->nalpha >= 1 && tf->nalpha <= DCTVOL_TF_MAX ? tf->nalpha - 1 : 0;
    unsigned lc = tf->ncolor >= 1 && tf->ncolor <= DCTVOL_TF_MAX ? tf->ncolor - 1 : 0;
    switch (b[92] % 20) {
    case 0: tf->alpha[0].value = f; break;
    case 1: tf->alpha[la].alpha = f; break;
    case 2: tf->color[0].rgb[1] = f; break;
    case 3: tf->color[lc].value = f; break;
    case 4: tf->gradient_full = f; break;
    case 5: tf->ambient = f; break;
    case 6: tf->diffuse = f; break;
    case 7: tf->specular = f; break;
    case 8: tf->shininess = f; break;
    case 9: tf->mip_window[0] = f; break;
    case 10: tf->mip_window[1] = f; break;
    case 11: tf->light[0][2] = f; break;
    case 12: tf->mode = fuzz_rd32(b + 93); break;
    case 13: s->cam.zoom = f; break;
    case 14: s->cam.step = f; break;
    case 15: s->cam.pan[0] = f; break;
    case 16: s->opts.termination = f; break;
    case 17: s->opts.dc_sd = f; break;
    case 18: s->cam.matrix[b[37] % 9] = f; break;
    default: s->opts.path = fuzz_rd32(b + 93); break;
    }
}

/* One frame over every tile (tiles 0: one tile, the image); raw NULL
 * renders the decoder's file, else the raw volume. */
static void frame(setup *s, const dctvol_info *h, unsigned path, unsigned mode, int tiles,
                  const dctvol_raw_volume *raw)
{
    const uint32_t W = s->cam.width, H = s->cam.height;
    const uint32_t tw = tiles ? s->tw : W, th = tiles ? s->th : H;
    const int by_mb = raw == NULL && path == ((s->b[36] & 1) ? DCTVOL_PATH_FIXED : DCTVOL_PATH_FLOAT);
    dctvol_transfer tf = s->tf;
    dctvol_render_opts o = s->opts;
    dctvol_render_stats st;
    uint32_t x0, y0, ntiles = 0;
    int err;
    /* a format 2 file: rendered from a dctvol_decoded over the decoder,
     * set up with its raw volume's info (format 1's grid) */
    const int f2 = raw == NULL && dctvol_info_overlap(h) == 0;
    dctvol_decoded dd;
    dctvol_raw_volume dv;
    dctvol_info rh;
    if (f2) {
        uint8_t *m16 = (uint8_t *)f2mem + (16 - (uintptr_t)f2mem % 16) % 16;
        FUZZ_CHECK(dctvol_decoded_init(&dd, &dec, NULL, m16, 4 * DCTVOL_DECODED_SLOT) == 0);
        FUZZ_CHECK(dctvol_decoded_raw(&dd, &dv) == 0);
        FUZZ_CHECK(dctvol_raw_info(&dv, &rh) == 0);
        FUZZ_CHECK(dctvol_render_init(&rend, h, &s->cam, &s->tf, &s->opts) != 0); /* never the file's info */
        h = &rh;
    }

    if (!(s->invalid && s->b[92] % 20 == 12))
        tf.mode = mode;
    if (!(s->invalid && s->b[92] % 20 == 19))
        o.path = path;
    err = dctvol_render_init(&rend, h, &s->cam, &tf, &o);
    fuzz_check_error(err);
    FUZZ_CHECK(err == 0 || err == DCTVOL_E_ARG || err == DCTVOL_E_TF);
    if (!s->invalid)
        FUZZ_CHECK(err != DCTVOL_E_TF);
    if (err)
        return;
    FUZZ_CHECK(dctvol_render_order_at(&rend, h->mb_total) == UINT32_MAX);
    FUZZ_CHECK(dctvol_render_lod(&rend) < DCTVOL_LOD_LEVELS && (o.lod == DCTVOL_LOD_AUTO || dctvol_render_lod(&rend) == o.lod));
    for (y0 = 0; y0 < H; y0 += th)
        for (x0 = 0; x0 < W; x0 += tw) {
            dctvol_tile t;
            t.x0 = x0;
            t.y0 = y0;
            t.width = W - x0 < tw ? W - x0 : tw;
            t.height = H - y0 < th ? H - y0 : th;
            t.stride = s->pad ? t.width + s->pad : 0;
            t.rgba = acc;
            FUZZ_CHECK(dctvol_tile_clear(&t) == 0);
            if (raw) {
                err = dctvol_render_raw(&rend, raw, &t);
            } else if (f2) {
                err = dctvol_render_decoded(&rend, &dd, &t);
            } else if (by_mb) {
                uint8_t seen[FUZZ_RENDER_MAX_MB] = {0};
                uint32_t k;
                for (k = 0, err = 0; k < h->mb_total && !err; k++) {
                    uint32_t mb = dctvol_render_order_at(&rend, k);
                    FUZZ_CHECK(mb < h->mb_total && !seen[mb]);
                    seen[mb] = 1;
                    if ((s->b[3] >> 5) == 5)
                        err = dctvol_render_mb_level(&rend, &dec, mb, mb % 4u, &t);
                    else
                        err = dctvol_render_mb(&rend, &dec, mb, &t);
                }
            } else {
                err = dctvol_render(&rend, &dec, &t);
            }
            fuzz_check_error(err);
            if (err)
                return;
            FUZZ_CHECK(dctvol_render_finish(&rend, &t, img + ((size_t)y0 * W + x0) * 4, (size_t)W * 4) == 0);
            ntiles++;
        }
    FUZZ_CHECK(dctvol_render_get_stats(&rend, &st) == 0);
    FUZZ_CHECK(st.mb_total == h->mb_total);
    FUZZ_CHECK((uint64_t)st.mb_rendered + st.mb_skipped + st.mb_culled == (uint64_t)ntiles * h->mb_total);
    /* the work budget (docs/RENDER.md section 1, "Work"): at most
     * 16 (max dims - 1) / step + 5 samples a pixel, whatever the spacing */
    {
        const double step = s->cam.step > 0 ? (double)s->cam.step : 0.5;
        const uint32_t dmax = h->dims[0] > h->dims[1] ? (h->dims[0] > h->dims[2] ? h->dims[0] : h->dims[2])
                                                      : (h->dims[1] > h->dims[2] ? h->dims[1] : h->dims[2]);
        const double per_ray = 16.0 * (dmax - 1) / step + 5;
        FUZZ_CHECK((double)st.samples <= (double)W * H * per_ray);
    }
}

static void raw_frame(setup *s, const uint8_t *data, size_t size)
{
    const uint8_t *b = s->b;
    dctvol_raw_volume v;
    dctvol_info h;
    fuzz_mem fm;
    unsigned a;
    memset(&v, 0, sizeof v);
    fuzz_source(&v.src, &fm, data, size, 1);
    v.offset = b[43];
    v.type = 1u + b[38] % 3u;
    v.bits = b[39] % 17u;
    for (a = 0; a < 3; a++)
        v.dims[a] = 1u + b[40 + a] % 33u; /* 33^3 decodes 40^3 voxels: FUZZ_RENDER_MAX_WORK */
    if (dctvol_raw_info(&v, &h) != 0)
        return;
    make_tf(s, &h);
    if (s->invalid)
        corrupt(s);
    frame(s, &h, (b[36] & 1) ? DCTVOL_PATH_FIXED : DCTVOL_PATH_FLOAT, DCTVOL_MODE_COMPOSITE, 1, &v);
}

static void one_file(setup *s, const uint8_t *data, size_t size)
{
    dctvol_source src;
    fuzz_mem fm;
    dctvol_info h;
    unsigned first = (s->b[0] & 1) ? DCTVOL_MODE_MIP : DCTVOL_MODE_COMPOSITE;
    int small;

    fuzz_source(&src, &fm, data, size, 1);
    if (dctvol_decoder_open(&dec, &src, NULL) != 0)
        return;
    FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
    if (h.mb_total > FUZZ_RENDER_MAX_MB)
        return;
    FUZZ_CHECK(dctvol_decoder_set_idct(&dec, (s->b[36] & 2) ? DCTVOL_IDCT_FAST : DCTVOL_IDCT_ACCURATE) == 0);
    make_camera(s);
    make_tf(s, &h);
    make_opts(s);
    if (s->invalid)
        corrupt(s);
    /* Tiles in one frame only (every tile renders the macro-blocks it meets
     * again), and the extra frames, only for one or two macro-blocks: with
     * up to 8 the two plain frames cost enough. */
    small = h.mb_total <= 2;
    frame(s, &h, DCTVOL_PATH_FIXED, first, small && !(s->b[3] & 16), NULL);
    frame(s, &h, DCTVOL_PATH_FLOAT, first, small && (s->b[3] & 16), NULL);
    if (small && (s->b[36] & 16)) {
        frame(s, &h, DCTVOL_PATH_FIXED, first ^ 1u, 0, NULL);
        frame(s, &h, DCTVOL_PATH_FLOAT, first ^ 1u, 0, NULL);
    }
}

/* The input as it is, when fuzz_fix_crcs changed it: open it and decode
 * its first macro-block (the checksum errors; rendering fails alike). */
static void open_only(const uint8_t *data, size_t size)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    fuzz_mem fm;
    int err;
    fuzz_source(&src, &fm, data, size, 1);
    if (dctvol_decoder_open(&dec, &src, NULL) != 0)
        return;
    err = dctvol_decode_mb(&dec, 0, buf, sizeof buf);
    fuzz_check_error(err);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    setup s;
    const uint8_t *dcv = data + TF_BYTES;
    size_t n;
    if (size < TF_BYTES || size > FUZZ_MAX_INPUT)
        return 0;
    n = size - TF_BYTES;
    memset(&s, 0, sizeof s);
    s.b = data;
    s.invalid = (data[0] & 64) != 0;
    if (!fuzz_too_big(dcv, n, FUZZ_RENDER_MAX_MB, FUZZ_RENDER_MAX_WORK)) {
        if (fuzz_fix_crcs(dcv, n, fixed, sizeof fixed)) {
            open_only(dcv, n);
            one_file(&s, fixed, n);
        } else {
            one_file(&s, dcv, n);
        }
    }
    if (data[36] & 4) {
        make_camera(&s);
        make_opts(&s);
        raw_frame(&s, dcv, n);
    }
    return 0;
}
