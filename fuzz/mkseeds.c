/*
 * mkseeds.c - write the seed corpora of the fuzz harnesses (make fuzz):
 *
 *     mkseeds OUTDIR
 *
 * OUTDIR/fuzz_open/, fuzz_preview/: small valid .dcv files made with the
 *   library's encoder: every voxel type (u8, u16, i16), several bit depths,
 *   odd sizes from 1x1x1 to 40x40x40 (several macro-blocks, the partial last
 *   macro-blocks of 8, 16 and 24), constant, noisy, smooth and phantom
 *   content, scales from 1/64 to 64;
 * OUTDIR/fuzz_decode/: those within fuzz_decode's caps (65536 voxels of
 *   macro-blocks) behind fuzz_decode.c's 8 control bytes (several settings);
 * OUTDIR/fuzz_render/: fuzz_render.c's 97 control bytes (transfer function,
 *   camera, options; several settings) and a .dcv within fuzz_render's caps
 *   (8 macro-blocks, 65536 voxels of them, e.g. 33x33x33);
 * OUTDIR/fuzz_nrrd/: NRRD files (raw and gzip, attached and detached, both
 *   byte orders, line and byte skips, spacings and space directions);
 * OUTDIR/fuzz_tf/: transfer-function texts: the presets of dctvol-render
 *   and a few more written for the syntax.
 *
 * Everything is deterministic (a fixed PRNG), so that the corpora are the
 * same on every machine.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#include "dctvol.h"
#include "tool.h"

#define DCV_MAX_SEED 65536 /* seeds larger than this are not written */

static const char *outdir;
static unsigned long written;

static void die(const char *what)
{
    fprintf(stderr, "mkseeds: %s: %s\n", what, strerror(errno));
    exit(1);
}

static void make_dir(const char *sub)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", outdir, sub);
    if (mkdir(p, 0777) != 0 && errno != EEXIST)
        die(p);
}

/* Write prefix (may be NULL) followed by data to OUTDIR/sub/name. */
static void put(const char *sub, const char *name, const void *prefix, size_t plen, const void *data,
                size_t len)
{
    char p[1024];
    FILE *f;
    snprintf(p, sizeof p, "%s/%s/%s", outdir, sub, name);
    f = fopen(p, "wb");
    if (f == NULL || (plen && fwrite(prefix, 1, plen, f) != plen) || (len && fwrite(data, 1, len, f) != len) ||
        fclose(f) != 0)
        die(p);
    written++;
}

static uint64_t rng = 0x2545F4914F6CDD1Dull;

static uint32_t rnd(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return (uint32_t)((rng * 0x2545F4914F6CDD1Dull) >> 32);
}

/* ---- .dcv seeds ------------------------------------------------------------------ */

enum content { C_CONST, C_NOISE, C_SMOOTH, C_PHANTOM, C_CHECKER, C_RAMP };

typedef struct seed {
    const char *name;
    uint32_t x, y, z;
    unsigned type, bits;
    enum content content;
    double scale;
} seed;

static const seed seeds[] = {
    {"u8-1x1x1-const", 1, 1, 1, DCTVOL_U8, 8, C_CONST, 1},
    {"u16-1x1x1-b12-const", 1, 1, 1, DCTVOL_U16, 12, C_CONST, 1},
    {"i16-1x1x1-noise", 1, 1, 1, DCTVOL_I16, 16, C_NOISE, 1},
    {"u8-7x5x3-noise", 7, 5, 3, DCTVOL_U8, 8, C_NOISE, 1},
    {"i16-7x5x3-b16-noise-s0.5", 7, 5, 3, DCTVOL_I16, 16, C_NOISE, 0.5},
    {"u16-7x5x3-b9-smooth-s64", 7, 5, 3, DCTVOL_U16, 9, C_SMOOTH, 64},
    {"u16-33x17x9-b12-smooth", 33, 17, 9, DCTVOL_U16, 12, C_SMOOTH, 1},
    {"i16-33x17x9-b10-noise-s4", 33, 17, 9, DCTVOL_I16, 10, C_NOISE, 4},
    {"u8-33x17x9-b3-checker", 33, 17, 9, DCTVOL_U8, 3, C_CHECKER, 1},
    {"u8-40x40x40-phantom", 40, 40, 40, DCTVOL_U8, 8, C_PHANTOM, 1},
    {"u16-40x40x40-b12-phantom-s2", 40, 40, 40, DCTVOL_U16, 12, C_PHANTOM, 2},
    {"i16-40x40x40-b16-smooth-s8", 40, 40, 40, DCTVOL_I16, 16, C_SMOOTH, 8},
    {"u8-16x16x16-b1-checker", 16, 16, 16, DCTVOL_U8, 1, C_CHECKER, 1},
    {"u16-9x9x9-b16-noise-s1_64", 9, 9, 9, DCTVOL_U16, 16, C_NOISE, 1.0 / 64},
    {"i16-32x32x32-b12-const", 32, 32, 32, DCTVOL_I16, 12, C_CONST, 1},
    {"u8-8x8x64-b4-ramp-s8", 8, 8, 64, DCTVOL_U8, 4, C_RAMP, 8},
    {"u16-61x1x1-b8-noise", 61, 1, 1, DCTVOL_U16, 8, C_NOISE, 1},
    {"u8-3x3x33-phantom", 3, 3, 33, DCTVOL_U8, 8, C_PHANTOM, 1},
    {"u16-24x24x24-b16-ramp-s1_16", 24, 24, 24, DCTVOL_U16, 16, C_RAMP, 1.0 / 16},
    {"i16-17x9x5-b2-noise", 17, 9, 5, DCTVOL_I16, 2, C_NOISE, 1},
    {"u8-33x33x33-phantom", 33, 33, 33, DCTVOL_U8, 8, C_PHANTOM, 1},
    {"u16-33x33x20-b12-phantom-s0.25", 33, 33, 20, DCTVOL_U16, 12, C_PHANTOM, 0.25},
    {"i16-36x10x33-b14-smooth", 36, 10, 33, DCTVOL_I16, 14, C_SMOOTH, 1},
};

static void fill(const seed *s, void *vox)
{
    int32_t lo = s->type == DCTVOL_I16 ? -(1 << (s->bits - 1)) : 0;
    int32_t hi = s->type == DCTVOL_I16 ? (1 << (s->bits - 1)) - 1 : (1 << s->bits) - 1;
    size_t n = (size_t)s->x * s->y * s->z, i;
    uint32_t x, y, z;
    if (s->content == C_PHANTOM) {
        dctvol_phantom ph;
        ph.dims[0] = s->x;
        ph.dims[1] = s->y;
        ph.dims[2] = s->z;
        ph.type = s->type;
        ph.bits = s->bits;
        if (dctvol_phantom_read_slices(&ph, 0, s->z, vox) != 0) {
            fprintf(stderr, "mkseeds: phantom failed\n");
            exit(1);
        }
        return;
    }
    for (z = 0, i = 0; z < s->z; z++)
        for (y = 0; y < s->y; y++)
            for (x = 0; x < s->x; x++, i++) {
                int64_t v;
                switch (s->content) {
                case C_CONST:
                    v = lo + (hi - lo) / 3;
                    break;
                case C_NOISE:
                    v = lo + (int64_t)(rnd() % (uint32_t)(hi - lo + 1));
                    break;
                case C_CHECKER:
                    v = ((x / 3 + y / 3 + z / 3) & 1) ? hi : lo;
                    break;
                case C_RAMP:
                    v = lo + (int64_t)(hi - lo) * (x + 2 * y + 3 * z) / (s->x + 2 * s->y + 3 * s->z);
                    break;
                default: {
                    double f = sin(x * 0.21) * cos(y * 0.17) + sin(z * 0.13 + x * 0.05);
                    v = (int64_t)(lo + (hi - lo) * (0.5 + 0.24 * f));
                    break;
                }
                }
                v = v < lo ? lo : v > hi ? hi : v;
                if (s->type == DCTVOL_U8)
                    ((uint8_t *)vox)[i] = (uint8_t)v;
                else if (s->type == DCTVOL_U16)
                    ((uint16_t *)vox)[i] = (uint16_t)v;
                else
                    ((int16_t *)vox)[i] = (int16_t)v;
            }
    (void)n;
}

static void *seed_alloc(void *ctx, size_t n)
{
    (void)ctx;
    return malloc(n);
}

static void seed_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

#define NO_RESIDUAL UINT32_MAX

/* The format major the seeds are written in (dctvol_encode_format). */
static unsigned g_major = DCTVOL_FORMAT_MAJOR;

/* Encode s into *out (malloc'd), with a geometry block when g is given
 * (format 1.1) and the residual layer at max_error E unless E is
 * NO_RESIDUAL (format 1.2), quantized as tune says (NULL: the paper's);
 * returns its size. */
static size_t encode_t(const seed *s, const dctvol_geometry *g, uint32_t E, const dctvol_enc_tuning *tune,
                       uint8_t **out)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_volume mv;
    dctvol_mem_writer mw;
    size_t n = (size_t)s->x * s->y * s->z, ws;
    uint64_t bound;
    void *vox = malloc(n * 2 + 16), *work;
    int err;

    memset(&p, 0, sizeof p);
    p.dims[0] = s->x;
    p.dims[1] = s->y;
    p.dims[2] = s->z;
    p.type = s->type;
    p.bits = s->bits;
    p.scale = s->scale;
    p.spacing[0] = 1.0f;
    p.spacing[1] = 1.25f;
    p.spacing[2] = 2.0f;
    ws = dctvol_encoder_workspace_size(&p);
    bound = dctvol_compress_bound(&p) + DCTVOL_GEOMETRY_BYTES;
    if (E != NO_RESIDUAL)
        bound += 30 * (uint64_t)n + 65536; /* the layer's worst case (FORMAT.md section 14) */
    if (vox == NULL || ws == 0 || bound == DCTVOL_GEOMETRY_BYTES) {
        fprintf(stderr, "mkseeds: %s: bad parameters\n", s->name);
        exit(1);
    }
    work = malloc(ws);
    mw.data = (uint8_t *)malloc((size_t)bound);
    mw.capacity = (size_t)bound;
    mw.size = 0;
    if (work == NULL || mw.data == NULL) {
        fprintf(stderr, "mkseeds: out of memory\n");
        exit(1);
    }
    fill(s, vox);
    mv.voxels = vox;
    mv.dims[0] = s->x;
    mv.dims[1] = s->y;
    mv.dims[2] = s->z;
    mv.type = s->type;
    memset(&io, 0, sizeof io);
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.out_ctx = &mw;
    io.write = dctvol_mem_write;
    io.workspace = work;
    io.workspace_size = ws;
    err = dctvol_encode_format(&p, tune, g_major, g, &io, NULL);
    if (err == 0 && E != NO_RESIDUAL) {
        dctvol_source src;
        dctvol_mem_reader mr;
        io.alloc.alloc = seed_alloc;
        io.alloc.free = seed_free;
        dctvol_source_memory(&src, &mr, mw.data, mw.size);
        err = dctvol_residual_append(&src, E, &io, NULL);
    }
    if (err != 0) {
        fprintf(stderr, "mkseeds: %s: %s\n", s->name, dctvol_strerror(err));
        exit(1);
    }
    free(work);
    free(vox);
    *out = mw.data;
    return mw.size;
}

static size_t encode_e(const seed *s, const dctvol_geometry *g, uint32_t E, uint8_t **out)
{
    return encode_t(s, g, E, NULL, out);
}

static size_t encode(const seed *s, const dctvol_geometry *g, uint8_t **out)
{
    return encode_e(s, g, NO_RESIDUAL, out);
}

static uint32_t mb_total(const seed *s)
{
    return dctvol_mb_count(s->x) * dctvol_mb_count(s->y) * dctvol_mb_count(s->z);
}

/* Voxels of all its macro-blocks (fuzz_common.h: FUZZ_RENDER_MAX_WORK). */
static uint64_t mb_work(const seed *s)
{
    const uint32_t d[3] = {s->x, s->y, s->z};
    uint64_t w = 1;
    unsigned a;
    for (a = 0; a < 3; a++) {
        uint32_t m = dctvol_mb_count(d[a]);
        w *= (uint64_t)32 * (m - 1) + dctvol_mb_size(d[a], m - 1);
    }
    return w;
}

/* fuzz_decode.c's control bytes. */
static const uint8_t decode_ctl[][8] = {
    {0x00, 0, 0, 0, 0, 0, 0, 0},                          /* all IDCT, accurate */
    {0x02, 0, 0x1b, 0xe4, 0x6c, 0x93, 0xff, 0x55},        /* mixed decisions, fast ex */
    {0x0d, 0, 0xaa, 0xaa, 0xaa, 0xaa, 0xaa, 0xaa},        /* size not told, reverse, fast plain */
    {0xf0, 5, 0x55, 0x55, 0x55, 0x55, 0x55, 0x55},        /* 6th read fails (I/O) */
    {0xf3, 200, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff},      /* a late read ends early */
};

/* fuzz_render.c's control bytes: see the table at the top of fuzz_render.c. */
#define TF_BYTES 97

static void render_prefix(uint8_t *b, unsigned variant)
{
    static const uint8_t alpha[8][2] = {{191, 0}, {100, 204}, {255, 204}, {255, 0},
                                        {40, 10}, {40, 250}, {40, 0}, {40, 128}};
    static const uint8_t color[8][4] = {{127, 255, 128, 50}, {255, 255, 200, 150}, {200, 80, 160, 255},
                                        {30, 255, 255, 255}, {30, 0, 0, 0}, {30, 10, 200, 30},
                                        {30, 128, 128, 128}, {30, 255, 0, 0}};
    unsigned j;
    memset(b, 0, TF_BYTES);
    b[0] = 2 | 4 | 128; /* gradient, shading, tiles */
    b[36] = 16;         /* also MIP */
    b[1] = 31;          /* 32 x 24 */
    b[2] = 23;
    b[3] = 0x05;        /* 2 x 2 tiles */
    b[4] = 3;           /* 4 alpha points */
    b[5] = 2;           /* 3 colour points */
    b[6] = 21;          /* azimuth 30 */
    b[7] = 14;          /* elevation 10 */
    b[9] = 80;          /* zoom 1.25 */
    b[14] = 10;         /* DC approximation n 20 */
    b[15] = 16;         /* sd 2 */
    b[16] = 1;          /* one light, towards the viewer */
    b[19] = 127;
    b[29] = 19;         /* ambient 0.3 */
    b[30] = 45;         /* diffuse 0.7 */
    b[31] = 13;         /* specular 0.2 */
    b[32] = 32;         /* shininess 16 */
    for (j = 0; j < 8; j++) {
        memcpy(b + 44 + 2 * j, alpha[j], 2);
        memcpy(b + 60 + 4 * j, color[j], 4);
    }
    switch (variant) {
    case 0:
        break;
    case 1: /* MIP first, a window, fixed path one macro-block at a time, fast IDCT */
        b[0] = 1;
        b[34] = 20;
        b[35] = 230;
        b[36] = 1 | 2;
        b[6] = 100;
        b[7] = 200;
        break;
    case 2: /* DC approximation, no shading, axis-aligned camera matrix, padded tiles */
        b[0] = 2 | 8 | 32 | 128;
        b[3] = 0x1f;
        b[36] = 8 | 16;
        b[37] = 13;
        b[33] = 40;
        break;
    case 3: /* no skipping, two lights, odd image, also the raw path */
        b[0] = 4 | 16;
        b[1] = 46;
        b[2] = 6;
        b[16] = 2;
        b[20] = 90;
        b[21] = 200;
        b[22] = 60;
        b[36] = 4;
        b[38] = 1;
        b[40] = 9;
        b[41] = 7;
        b[42] = 5;
        b[43] = 3;
        break;
    case 4: /* level 2, float path one macro-block at a time */
        b[3] = 0x05 | (2 << 5);
        break;
    case 5: /* auto level with bias +1.5, per-macro-block levels in the frame by macro-block */
        b[3] = 0x05 | (5 << 5);
        b[36] = 1 | 16;
        break;
    default: /* INVALID mode: a NaN opacity */
        b[0] = 64 | 4;
        b[92] = 1;
        b[93] = 0x00;
        b[94] = 0x00;
        b[95] = 0xc0;
        b[96] = 0x7f;
        break;
    }
}

static void dcv_seeds(void)
{
    size_t k;
    for (k = 0; k < sizeof seeds / sizeof seeds[0]; k++) {
        const seed *s = &seeds[k];
        uint8_t *file, prefix[TF_BYTES];
        char name[128];
        size_t size = encode(s, NULL, &file), v;
        if (size > DCV_MAX_SEED) {
            fprintf(stderr, "mkseeds: %s: %lu bytes, not used as a seed\n", s->name, (unsigned long)size);
            free(file);
            continue;
        }
        snprintf(name, sizeof name, "%s.dcv", s->name);
        put("fuzz_open", name, NULL, 0, file, size);
        put("fuzz_preview", name, NULL, 0, file, size);
        for (v = 0; mb_work(s) <= 65536 && v < sizeof decode_ctl / sizeof decode_ctl[0]; v++) {
            if (v > 0 && k % 3 != v % 3)
                continue;
            snprintf(name, sizeof name, "%s-ctl%lu", s->name, (unsigned long)v);
            put("fuzz_decode", name, decode_ctl[v], 8, file, size);
        }
        if (mb_total(s) <= 27 && mb_work(s) <= 65536) { /* fuzz_refdec's caps (fuzz_decode's) */
            snprintf(name, sizeof name, "%s.dcv", s->name);
            put("fuzz_refdec", name, NULL, 0, file, size);
            if (k % 2 == 0) { /* and with the residual layer: lossless, or within 2 */
                uint8_t *rf;
                size_t rs = encode_e(s, NULL, k % 4 == 0 ? 0 : 2, &rf);
                snprintf(name, sizeof name, "%s-e%u.dcv", s->name, k % 4 == 0 ? 0u : 2u);
                if (rs <= DCV_MAX_SEED)
                    put("fuzz_refdec", name, NULL, 0, rf, rs);
                free(rf);
            }
            if (k % 4 == 2) { /* the mse profile: flat steps, dead zone (ordinary 1.0 files) */
                static const dctvol_enc_tuning mse = {DCTVOL_STEPS_FLAT, DCTVOL_DEAD_ZONE_MSE};
                uint8_t *mf;
                size_t ms = encode_t(s, NULL, NO_RESIDUAL, &mse, &mf);
                snprintf(name, sizeof name, "%s-mse.dcv", s->name);
                if (ms <= DCV_MAX_SEED) {
                    put("fuzz_refdec", name, NULL, 0, mf, ms);
                    put("fuzz_decode", name, decode_ctl[0], 8, mf, ms);
                }
                free(mf);
            }
        }
        if (mb_total(s) <= 8 && mb_work(s) <= 65536) { /* fuzz_render's caps */
            for (v = 0; v < 7; v++) {
                /* variants 1-3 and the levels 4, 5 on some files, the INVALID one (6) on all */
                if (v > 0 && v < 4 && k % 4 != v % 4)
                    continue;
                if ((v == 4 || v == 5) && k % 2 != v % 2)
                    continue;
                render_prefix(prefix, (unsigned)v);
                snprintf(name, sizeof name, "%s-tf%lu", s->name, (unsigned long)v);
                put("fuzz_render", name, prefix, sizeof prefix, file, size);
            }
        }
        free(file);
        if (k % 4 == 1) {
            /* format 1.1: the same volume with a geometry block */
            dctvol_geometry g;
            dctvol_geometry_default(&g);
            g.space = DCTVOL_SPACE_LPS;
            g.origin[0] = -120.5;
            g.origin[2] = 33.25;
            g.direction[1][1] = -1;
            g.intercept = -1024;
            memcpy(g.unit, "HU", 3);
            size = encode(s, &g, &file);
            snprintf(name, sizeof name, "%s-geom.dcv", s->name);
            if (size <= DCV_MAX_SEED)
                put("fuzz_open", name, NULL, 0, file, size);
            free(file);
        }
    }
    /* format 2 (every voxel coded once): a third of the volumes, lossy and with
     * the residual layer, for every decoding harness and the renderer's refusal */
    for (k = 0; k < sizeof seeds / sizeof seeds[0]; k += 3) {
        const seed *s = &seeds[k];
        uint8_t *file;
        char name[128];
        size_t size;
        g_major = 2;
        size = encode(s, NULL, &file);
        if (size <= DCV_MAX_SEED) {
            snprintf(name, sizeof name, "%s-f2.dcv", s->name);
            put("fuzz_open", name, NULL, 0, file, size);
            put("fuzz_preview", name, NULL, 0, file, size);
            if (mb_work(s) <= 65536) {
                snprintf(name, sizeof name, "%s-f2-ctl%lu", s->name, (unsigned long)(k % 2));
                put("fuzz_decode", name, decode_ctl[k % 2], 8, file, size);
            }
            if (mb_total(s) <= 27 && mb_work(s) <= 65536) {
                snprintf(name, sizeof name, "%s-f2.dcv", s->name);
                put("fuzz_refdec", name, NULL, 0, file, size);
            }
            if (mb_total(s) <= 8 && mb_work(s) <= 65536) {
                uint8_t prefix[TF_BYTES];
                render_prefix(prefix, 0);
                snprintf(name, sizeof name, "%s-f2-tf0", s->name);
                put("fuzz_render", name, prefix, sizeof prefix, file, size);
            }
        }
        free(file);
        if (mb_total(s) <= 27 && mb_work(s) <= 65536) {
            size = encode_e(s, NULL, k % 2 ? 2 : 0, &file);
            snprintf(name, sizeof name, "%s-f2-e%u.dcv", s->name, k % 2 ? 2u : 0u);
            if (size <= DCV_MAX_SEED)
                put("fuzz_refdec", name, NULL, 0, file, size);
            free(file);
        }
        g_major = DCTVOL_FORMAT_MAJOR;
    }
    /* short things: nothing, a truncated header */
    put("fuzz_open", "empty", NULL, 0, NULL, 0);
    put("fuzz_preview", "empty", NULL, 0, NULL, 0);
}

/* ---- NRRD seeds ---------------------------------------------------------------------- */

/* gzip of data into out (capacity cap); returns the size. */
static size_t gzip(const uint8_t *data, size_t len, uint8_t *out, size_t cap)
{
    z_stream zs;
    size_t n;
    memset(&zs, 0, sizeof zs);
    if (deflateInit2(&zs, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
        fprintf(stderr, "mkseeds: deflateInit2 failed\n");
        exit(1);
    }
    zs.next_in = (Bytef *)(uintptr_t)data;
    zs.avail_in = (uInt)len;
    zs.next_out = out;
    zs.avail_out = (uInt)cap;
    if (deflate(&zs, Z_FINISH) != Z_STREAM_END) {
        fprintf(stderr, "mkseeds: deflate failed\n");
        exit(1);
    }
    n = cap - zs.avail_out;
    deflateEnd(&zs);
    return n;
}

static void nrrd_one(const char *name, const char *header, const uint8_t *data, size_t len)
{
    put("fuzz_nrrd", name, header, strlen(header), data, len);
}

static void nrrd_seeds(void)
{
    static uint8_t vox[2 * 6 * 5 * 4], gz[1024];
    size_t i, n;
    for (i = 0; i < sizeof vox; i++)
        vox[i] = (uint8_t)(rnd() >> 7);
    nrrd_one("u8-raw.nrrd",
             "NRRD0004\n# a comment\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n"
             "spacings: 1 1.5 2\n\n",
             vox, 6 * 5 * 4);
    nrrd_one("u16-raw-be.nrrd",
             "NRRD0005\ntype: unsigned short\ndimension: 3\nsizes: 6 5 4\nendian: big\nencoding: raw\n"
             "space: left-posterior-superior\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,1.25)\n"
             "kinds: domain domain domain\nmodality:=CT\n\n",
             vox, sizeof vox);
    nrrd_one("i16-raw-le-crlf.nrrd",
             "NRRD0001\r\ntype: int16\r\ndimension: 3\r\nsizes: 3 5 8\r\nendian: little\r\n"
             "encoding: raw\r\nspacings: nan 1 1\r\n\r\n",
             vox, sizeof vox);
    n = gzip(vox, 6 * 5 * 4 * 2, gz, sizeof gz);
    nrrd_one("u16-gzip.nrrd",
             "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 6 5 4\nendian: little\nencoding: gzip\n\n", gz, n);
    n = gzip(vox, sizeof vox, gz, sizeof gz);
    nrrd_one("i16-gz-byteskip.nrrd",
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 5 5 4\nendian: big\nencoding: gz\nbyte skip: 40\n\n",
             gz, n);
    nrrd_one("u8-byteskip-end.nrrd",
             "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nbyte skip: -1\n\n", vox,
             sizeof vox);
    nrrd_one("u8-lineskip.nrrd",
             "NRRD0004\ntype: uint8_t\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nline skip: 2\n\n"
             "first line\nsecond line\n",
             vox, 8);
    /* detached: the header names itself as its data file */
    nrrd_one("detached-self.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 2 2\nencoding: raw\ndata file: in.nrrd\n"
             "byte skip: -1\n",
             NULL, 0);
    nrrd_one("detached-lineskip.nrrd",
             "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndatafile: in.nrrd\n"
             "lineskip: 3\nbyteskip: 0\n",
             NULL, 0);
    /* the sandbox's entries (fuzz_nrrd.c): data that is read, and what must be refused */
    nrrd_one("detached-box-raw.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 16 16 16\nencoding: raw\ndata file: d.raw\n", NULL, 0);
    nrrd_one("detached-box-gz.nrrd",
             "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 16 16 8\nencoding: gzip\ndata file: d.gz\n", NULL, 0);
    nrrd_one("detached-box-sub.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\ndata file: sub/e.raw\nline skip: 1\n",
             NULL, 0);
    nrrd_one("detached-fifo.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 1\nencoding: raw\ndata file: fifo\nline skip: 1\n", NULL, 0);
    nrrd_one("detached-link-out.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 1\nencoding: raw\ndata file: out\nbyte skip: -1\n", NULL,
             0);
    nrrd_one("detached-zero.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 1\nencoding: gzip\ndata file: zero\n", NULL, 0);
    nrrd_one("detached-up.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 1\nencoding: raw\ndata file: ../secret\n", NULL, 0);
    nrrd_one("detached-missing.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\ndata file: missing.raw\n",
             NULL, 0);
    nrrd_one("bad-dimension.nrrd", "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n", NULL,
             0);
    nrrd_one("magic-only.nrrd", "NRRD0004\n", NULL, 0);
    put("fuzz_nrrd", "empty", NULL, 0, NULL, 0);
    /* the other readers (fuzz_nrrd names an input by its magic) */
    nrrd_one("u16-lps.mha",
             "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
             "TransformMatrix = 1 0 0 0 -1 0 0 0 1\nOffset = -10 20 30.5\nElementSpacing = 0.5 0.5 1.25\n"
             "DimSize = 6 5 4\nElementType = MET_USHORT\nElementDataFile = LOCAL\n",
             vox, sizeof vox);
    {
        /* NIfTI-1, 6x5x4 uint16, sform, rescale; NIfTI-2 the same with a qform; gzip of the first */
        static uint8_t h1[352 + sizeof vox], h2[544 + sizeof vox], z1[2048];
        const float pix[8] = {1, 0.8f, 0.9f, 2.5f, 0, 0, 0, 0};
        const float srow[12] = {-0.8f, 0, 0, 100, 0, 0.9f, 0, -50, 0, 0, 2.5f, 20};
        const int16_t dim1[8] = {3, 6, 5, 4, 1, 1, 1, 1};
        const int64_t dim2[8] = {3, 6, 5, 4, 1, 1, 1, 1};
        const double pix2[8] = {-1, 0.8, 0.9, 2.5, 0, 0, 0, 0}, q2[6] = {0, 0, 0.70710678, 1, 2, 3};
        const int32_t i348 = 348, i540 = 540, qcode = 1;
        const int16_t dt = 512, bp = 16, one = 1;
        const float vo = 352, slope = 1, inter = -1024;
        const int64_t vo2 = 544;
        memset(h1, 0, sizeof h1);
        memcpy(h1, &i348, 4); /* the seeds are made on little-endian hosts */
        memcpy(h1 + 40, dim1, sizeof dim1);
        memcpy(h1 + 70, &dt, 2);
        memcpy(h1 + 72, &bp, 2);
        memcpy(h1 + 76, pix, sizeof pix);
        memcpy(h1 + 108, &vo, 4);
        memcpy(h1 + 112, &slope, 4);
        memcpy(h1 + 116, &inter, 4);
        memcpy(h1 + 254, &one, 2);
        memcpy(h1 + 280, srow, sizeof srow);
        memcpy(h1 + 344, "n+1", 4);
        memcpy(h1 + 352, vox, sizeof vox);
        put("fuzz_nrrd", "u16-sform.nii", NULL, 0, h1, sizeof h1);
        n = gzip(h1, sizeof h1, z1, sizeof z1);
        put("fuzz_nrrd", "u16-sform.nii.gz", NULL, 0, z1, n);
        memset(h2, 0, sizeof h2);
        memcpy(h2, &i540, 4);
        memcpy(h2 + 4, "n+2\0\r\n\032\n", 8);
        memcpy(h2 + 12, &dt, 2);
        memcpy(h2 + 14, &bp, 2);
        memcpy(h2 + 16, dim2, sizeof dim2);
        memcpy(h2 + 104, pix2, sizeof pix2);
        memcpy(h2 + 168, &vo2, 8);
        memcpy(h2 + 344, &qcode, 4);
        memcpy(h2 + 352, q2, sizeof q2);
        memcpy(h2 + 544, vox, sizeof vox);
        put("fuzz_nrrd", "u16-qform.nii2", NULL, 0, h2, sizeof h2);
    }
}

/* ---- transfer-function seeds ------------------------------------------------------------ */

static void tf_seeds(void)
{
    static const char *const extra[][2] = {
        {"value-units.tf",
         "# value units, explicit defaults\nmode composite\nunits value\nalpha 100 0\nalpha 200 0.5\n"
         "alpha 3000 1\ncolor 100 1 0 0\ncolour 2000 0 1 0.5\ngradient on 250\nshading off\n"},
        {"lights.tf",
         "units fraction\nalpha 0.2 0\nalpha 0.4 1\nlight 0 0 1\nlight 1 1 1\nlight -1 0.5 2\n"
         "light 0 -1 0\nambient 0.1\ndiffuse 1.5\nspecular 0.5\nshininess 128\n"},
        {"mip-window.tf", "mode mip\nunits fraction\nmip-window 0.1 0.9\ncolor 0 1 1 1\n"},
        {"crlf-comments.tf", "alpha 0 0\t# start\r\nalpha 1e3 .5 # end\r\n\r\n  # only a comment\r\n"},
        {"gradient-off.tf", "units fraction\nalpha -0.5 0\nalpha 1.5 1\ngradient off\n"},
        {"bad-order.tf", "alpha 2 0\nalpha 1 1\n"},
        {"bad-keyword.tf", "alpha 0 1\nopacity 1\n"},
        {"empty.tf", ""},
    };
    unsigned k;
    const char *name, *text;
    char file[128];
    for (k = 0; tool_tf_preset_at(k, &name, NULL, &text) == 0; k++) {
        snprintf(file, sizeof file, "preset-%s.tf", name);
        put("fuzz_tf", file, NULL, 0, text, strlen(text));
    }
    for (k = 0; k < sizeof extra / sizeof extra[0]; k++)
        put("fuzz_tf", extra[k][0], NULL, 0, extra[k][1], strlen(extra[k][1]));
}

int main(int argc, char **argv)
{
    static const char *const subs[] = {"fuzz_open", "fuzz_decode", "fuzz_preview", "fuzz_render",
                                       "fuzz_nrrd", "fuzz_tf", "fuzz_refdec"};
    size_t k;
    if (argc != 2) {
        fprintf(stderr, "usage: mkseeds OUTDIR\n");
        return 2;
    }
    outdir = argv[1];
    if (mkdir(outdir, 0777) != 0 && errno != EEXIST)
        die(outdir);
    for (k = 0; k < sizeof subs / sizeof subs[0]; k++)
        make_dir(subs[k]);
    dcv_seeds();
    nrrd_seeds();
    tf_seeds();
    printf("mkseeds: %lu seed files in %s/{fuzz_open,fuzz_decode,fuzz_preview,fuzz_render,fuzz_nrrd,fuzz_tf,fuzz_refdec}\n",
           written, outdir);
    return 0;
}
