/*
 * test_faults.c - fault injection into every callback of the library.
 *
 * Decoder and renderer: a source whose read fails at its k-th call, for
 * every k from 1 to the number of calls a successful run of the operation
 * makes, plus one (that run must succeed and give the reference output).
 * The failing call returns, by mode:
 *   - DCTVOL_E_IO once, or DCTVOL_E_IO from the k-th call on (sticky);
 *   - half the bytes and DCTVOL_E_EOF (the contract's short read);
 *   - half the bytes and a positive count, read(2) style: outside the
 *     contract ("0 only when all len bytes were delivered"), so the library
 *     must take it as an I/O error, DCTVOL_E_IO, and never use the bytes;
 *   - a negative code the library does not know, which it passes through;
 * with garbage in the rest of the destination. The operations: open, the
 * index entry, the decode and the block statistics of every macro-block,
 * the DC preview, dctvol_render in all four combinations of the fixed and
 * float paths and composite and MIP, and dctvol_render_raw (the original
 * path) over a raw source (one read per row, about 1,300 a frame: there
 * every k up to 16, the last three and every 11th between; every mode in
 * one configuration, I/O errors in the others). Each fault must give
 * exactly the mode's code,
 * dctvol_decoder_error_mb() must name the macro-block whose index entry or
 * segment the failing read was for (UINT32_MAX in open), no read may follow
 * the failed one, and the decoder must stay usable: the same operation
 * without faults afterwards gives the reference output again (after a
 * failed open, every call gives DCTVOL_E_STATE). The decoder and renderer
 * never allocate (make check-heap proves it), so there is nothing to leak.
 *
 * Encoder: a write callback and a slice reader failing at their k-th call
 * (modes as above; a short write returns DCTVOL_E_NOSPACE, the memory
 * writer's code), with the encoder's allocator and with a caller workspace,
 * and without an output (measure only); the progress callback cancelling at
 * its k-th call (DCTVOL_E_CANCELED); the allocator failing and a workspace
 * one byte too small (DCTVOL_E_NOMEM). The encoder must stop calling a
 * callback once it failed. The allocator is a counting one: after every
 * failure all allocations must have been freed, exactly once each. After
 * every failure an encode without faults must give the reference file
 * byte for byte.
 *
 * Files: u8, u16/12 and i16/12 phantoms of 40x33x20 (4 macro-blocks),
 * 20x12x70 (3 macro-blocks along z, 3 slabs for the encoder) and 1x1x1,
 * and 16-bit noise whose AC segment takes several read calls.
 * Prints "faults: N injected, N passed".
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "util.h"

#define IMG_W 40
#define IMG_H 36
#define NCFG 4                /* bit 0: fixed path, bit 1: MIP */
#define FOREIGN_CODE (-1000)  /* an error code the library does not define */
#define MBBYTES ((size_t)DCTVOL_MB_VOXELS * 2)

static dctvol_decoder dec;
static dctvol_renderer rend;

/* Soft checks: a failed one is printed (the first few) and spoils the run. */
static unsigned g_bad;
static unsigned g_injected, g_passed, g_clean;

#define CHECK(ok, cond, ...)                   \
    do {                                       \
        if (!(cond)) {                         \
            (ok) = 0;                          \
            if (g_bad++ < 25)                  \
                print_message(__VA_ARGS__);    \
        }                                      \
    } while (0)

static double secs(clock_t t0)
{
    return (double)(clock() - t0) / CLOCKS_PER_SEC;
}

static void tally(int ok)
{
    g_injected++;
    if (ok)
        g_passed++;
}

/* ---- fault modes ----------------------------------------------------------- */

enum { M_IO, M_STICKY, M_SHORT_EOF, M_COUNT, M_FOREIGN, M_NMODES };

static const char *const mode_name[M_NMODES] = {"I/O error", "sticky I/O error", "short read + EOF",
                                                "short read returning a count", "foreign code"};

static int mode_expect(int mode)
{
    switch (mode) {
    case M_SHORT_EOF:
        return DCTVOL_E_EOF;
    case M_FOREIGN:
        return FOREIGN_CODE;
    default:
        return DCTVOL_E_IO;
    }
}

/* Does call number 'call' fail? */
static int fails(unsigned call, unsigned fail_at, int mode)
{
    return fail_at && (call == fail_at || (mode == M_STICKY && call > fail_at));
}

/* The failing call's return value. */
static int fault_value(int mode, size_t len)
{
    switch (mode) {
    case M_SHORT_EOF:
        return DCTVOL_E_EOF;
    case M_COUNT:
        return (int)((len + 1) / 2); /* >= 1: "this many bytes", read(2) style */
    case M_FOREIGN:
        return FOREIGN_CODE;
    default:
        return DCTVOL_E_IO;
    }
}

/* ---- a failing positional source ------------------------------------------ */

typedef struct fsrc {
    const uint8_t *data;
    size_t size;
    unsigned calls, fail_at, fired;
    int mode;
    uint64_t fail_off; /* offset of the first failing call */
} fsrc;

static int fsrc_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    fsrc *s = (fsrc *)ctx;
    s->calls++;
    if (fails(s->calls, s->fail_at, s->mode)) {
        size_t part = len / 2;
        if (!s->fired)
            s->fail_off = off;
        s->fired++;
        memset(dst, 0xA5, len);
        if (off > s->size)
            part = 0;
        else if (part > s->size - off)
            part = (size_t)(s->size - off);
        if ((s->mode == M_SHORT_EOF || s->mode == M_COUNT) && part)
            memcpy(dst, s->data + off, part);
        return fault_value(s->mode, len);
    }
    if (off > s->size || len > s->size - off)
        return DCTVOL_E_EOF;
    memcpy(dst, s->data + off, len);
    return 0;
}

static void fsrc_init(fsrc *s, const uint8_t *data, size_t size)
{
    memset(s, 0, sizeof *s);
    s->data = data;
    s->size = size;
}

static void fsrc_arm(fsrc *s, unsigned fail_at, int mode)
{
    s->calls = 0;
    s->fail_at = fail_at;
    s->mode = mode;
    s->fired = 0;
    s->fail_off = 0;
}

/* ---- the files ------------------------------------------------------------- */

typedef struct fixture {
    char name[48];
    tvol t;
    double scale;
    uint8_t *file, *raw;
    size_t size, raw_size;
    dctvol_info info;
    uint8_t *ref_mb;               /* mb_total x MBBYTES, decoded over a 0x5A fill */
    dctvol_mb_info *ref_mi;
    dctvol_block_stats *ref_st;    /* mb_total x 64 */
    int32_t *ref_prev;
    size_t prev_n;
    uint16_t *ref_img[NCFG], *ref_raw[NCFG];
} fixture;

static fixture fx_all[10];
static unsigned fx_count;

static void fill_raw(fixture *f)
{
    size_t n = (size_t)f->t.dims[0] * f->t.dims[1] * f->t.dims[2], i;
    unsigned bpv = f->t.type == DCTVOL_U8 ? 1 : 2;
    f->raw_size = n * bpv;
    f->raw = (uint8_t *)malloc(f->raw_size);
    for (i = 0; i < n; i++) {
        uint32_t v = (uint32_t)f->t.v[i];
        if (bpv == 1) {
            f->raw[i] = (uint8_t)v;
        } else {
            f->raw[2 * i] = (uint8_t)v;
            f->raw[2 * i + 1] = (uint8_t)(v >> 8);
        }
    }
}

static void make_camera(dctvol_camera *cam)
{
    memset(cam, 0, sizeof *cam);
    cam->azimuth = 30;
    cam->elevation = 20;
    cam->width = IMG_W;
    cam->height = IMG_H;
    cam->zoom = 1.2f;
}

static void make_tf(const dctvol_info *in, unsigned cfg, dctvol_transfer *tf)
{
    float lo = (float)in->vmin, range = (float)(in->vmax - in->vmin);
    memset(tf, 0, sizeof *tf);
    if (cfg & 2) {
        tf->mode = DCTVOL_MODE_MIP;
        tf->nalpha = 1;
        tf->alpha[0].value = lo;
        tf->alpha[0].alpha = 1;
        tf->ncolor = 1;
        tf->color[0].value = lo;
        tf->color[0].rgb[0] = tf->color[0].rgb[1] = tf->color[0].rgb[2] = 1;
        return;
    }
    tf->mode = DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 3;
    tf->alpha[0].value = lo + 0.15f * range;
    tf->alpha[0].alpha = 0;
    tf->alpha[1].value = lo + 0.5f * range;
    tf->alpha[1].alpha = 0.6f;
    tf->alpha[2].value = lo + range;
    tf->alpha[2].alpha = 0.9f;
    tf->ncolor = 2;
    tf->color[0].value = lo;
    tf->color[0].rgb[0] = 1;
    tf->color[0].rgb[1] = 0.5f;
    tf->color[0].rgb[2] = 0.2f;
    tf->color[1].value = lo + range;
    tf->color[1].rgb[0] = tf->color[1].rgb[1] = tf->color[1].rgb[2] = 1;
    tf->shading = 1;
    tf->ambient = 0.3f;
    tf->diffuse = 0.7f;
    tf->specular = 0.2f;
    tf->shininess = 16;
}

/* ---- operations ----------------------------------------------------------- */

enum { OP_OPEN, OP_MBINFO, OP_DECODE, OP_STATS, OP_PREVIEW, OP_RENDER, OP_RAW, OP_N };
static const char *const op_name[OP_N] = {"open", "mb_info", "decode_mb", "block_stats", "dc_preview", "render",
                                          "render_raw"};

static uint8_t mbbuf[MBBYTES];
static dctvol_block_stats stbuf[DCTVOL_MB_BLOCKS];
static uint16_t tilebuf[IMG_W * IMG_H * 4];
static int32_t *prevbuf;
static size_t prevbuf_n;

static int open_on(fsrc *s, const fixture *f)
{
    dctvol_source src;
    src.ctx = s;
    src.read = fsrc_read;
    src.size = f->size;
    return dctvol_decoder_open(&dec, &src, NULL);
}

static int render_with(const fixture *f, fsrc *s, unsigned cfg, int raw)
{
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts opts;
    dctvol_tile tile;
    dctvol_info info;
    dctvol_raw_volume rv;
    int r;
    make_camera(&cam);
    make_tf(&f->info, cfg, &tf);
    memset(&opts, 0, sizeof opts);
    opts.path = (cfg & 1) ? DCTVOL_PATH_FIXED : DCTVOL_PATH_FLOAT;
    memset(&tile, 0, sizeof tile);
    tile.width = IMG_W;
    tile.height = IMG_H;
    tile.rgba = tilebuf;
    if (raw) {
        memset(&rv, 0, sizeof rv);
        rv.src.ctx = s;
        rv.src.read = fsrc_read;
        rv.src.size = f->raw_size;
        memcpy(rv.dims, f->t.dims, sizeof rv.dims);
        rv.type = f->t.type;
        rv.bits = f->t.bits;
        if ((r = dctvol_raw_info(&rv, &info)) != 0)
            return r;
    } else {
        info = f->info;
    }
    if ((r = dctvol_render_init(&rend, &info, &cam, &tf, &opts)) != 0)
        return r;
    if ((r = dctvol_tile_clear(&tile)) != 0)
        return r;
    return raw ? dctvol_render_raw(&rend, &rv, &tile) : dctvol_render(&rend, &dec, &tile);
}

/* Run op on the open decoder (or open it); *same: the output is the reference. */
static int do_op(const fixture *f, fsrc *s, int op, uint32_t arg, int *same)
{
    int r;
    *same = 0;
    switch (op) {
    case OP_OPEN: {
        dctvol_info in;
        r = open_on(s, f);
        if (!r && dctvol_decoder_info(&dec, &in) == 0)
            *same = in.mb_total == f->info.mb_total && in.file_size == f->info.file_size &&
                    in.type == f->info.type && in.bits == f->info.bits &&
                    memcmp(in.dims, f->info.dims, sizeof in.dims) == 0 &&
                    memcmp(in.qstep, f->info.qstep, sizeof in.qstep) == 0;
        return r;
    }
    case OP_MBINFO: {
        dctvol_mb_info mi;
        memset(&mi, 0x5A, sizeof mi);
        r = dctvol_mb_info_get(&dec, arg, &mi);
        *same = !r && memcmp(&mi, &f->ref_mi[arg], sizeof mi) == 0;
        return r;
    }
    case OP_DECODE:
        memset(mbbuf, 0x5A, sizeof mbbuf);
        r = dctvol_decode_mb(&dec, arg, mbbuf, sizeof mbbuf);
        *same = !r && memcmp(mbbuf, f->ref_mb + (size_t)arg * MBBYTES, MBBYTES) == 0;
        return r;
    case OP_STATS:
        memset(stbuf, 0x5A, sizeof stbuf);
        r = dctvol_mb_block_stats(&dec, arg, stbuf, DCTVOL_MB_BLOCKS);
        *same = !r && memcmp(stbuf, f->ref_st + (size_t)arg * DCTVOL_MB_BLOCKS, sizeof stbuf) == 0;
        return r;
    case OP_PREVIEW:
        memset(prevbuf, 0x5A, f->prev_n * sizeof *prevbuf);
        r = dctvol_decode_dc_preview(&dec, prevbuf, f->prev_n);
        *same = !r && memcmp(prevbuf, f->ref_prev, f->prev_n * sizeof *prevbuf) == 0;
        return r;
    case OP_RENDER:
    case OP_RAW:
        r = render_with(f, s, arg, op == OP_RAW);
        *same = !r && memcmp(tilebuf, op == OP_RAW ? f->ref_raw[arg] : f->ref_img[arg], sizeof tilebuf) == 0;
        return r;
    default:
        return DCTVOL_E_ARG;
    }
}

/* The macro-block whose index entry or segment holds file offset off. */
static uint32_t owner_of(const fixture *f, uint64_t off)
{
    uint32_t mb;
    if (off < f->info.index_offset)
        return UINT32_MAX;
    if (off < f->info.dc_offset)
        return (uint32_t)((off - f->info.index_offset) / 48);
    for (mb = 0; mb < f->info.mb_total; mb++) {
        const dctvol_mb_info *m = &f->ref_mi[mb];
        if ((off >= m->dc_offset && off < m->dc_offset + m->dc_size) ||
            (off >= m->ac_offset && off < m->ac_offset + m->ac_size))
            return mb;
    }
    return UINT32_MAX - 1;
}

static void build_fixture(fixture *f, enum vol_kind kind, double scale, unsigned type, unsigned bits, uint32_t X,
                          uint32_t Y, uint32_t Z)
{
    fsrc s;
    uint32_t mb;
    unsigned cfg;
    int same;
    memset(f, 0, sizeof *f);
    snprintf(f->name, sizeof f->name, "%s %s/%u %ux%ux%u", kind == VOL_NOISE ? "noise" : "phantom",
             type == DCTVOL_U8 ? "u8" : type == DCTVOL_U16 ? "u16" : "i16", bits, X, Y, Z);
    tvol_make(&f->t, kind, X, Y, Z, type, bits, 0);
    f->scale = scale;
    assert_int_equal(t_encode(&f->t, scale, &f->file, &f->size, NULL), 0);
    fill_raw(f);
    fsrc_init(&s, f->file, f->size);
    assert_int_equal(open_on(&s, f), 0);
    assert_int_equal(dctvol_decoder_info(&dec, &f->info), 0);
    f->ref_mb = (uint8_t *)malloc((size_t)f->info.mb_total * MBBYTES);
    f->ref_mi = (dctvol_mb_info *)malloc(f->info.mb_total * sizeof *f->ref_mi);
    f->ref_st = (dctvol_block_stats *)malloc((size_t)f->info.mb_total * DCTVOL_MB_BLOCKS * sizeof *f->ref_st);
    for (mb = 0; mb < f->info.mb_total; mb++) {
        memset(&f->ref_mi[mb], 0x5A, sizeof f->ref_mi[mb]);
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &f->ref_mi[mb]), 0);
        memset(f->ref_mb + (size_t)mb * MBBYTES, 0x5A, MBBYTES);
        assert_int_equal(dctvol_decode_mb(&dec, mb, f->ref_mb + (size_t)mb * MBBYTES, MBBYTES), 0);
        memset(f->ref_st + (size_t)mb * DCTVOL_MB_BLOCKS, 0x5A, DCTVOL_MB_BLOCKS * sizeof *f->ref_st);
        assert_int_equal(dctvol_mb_block_stats(&dec, mb, f->ref_st + (size_t)mb * DCTVOL_MB_BLOCKS, DCTVOL_MB_BLOCKS),
                         0);
    }
    f->prev_n = (size_t)((X + 7) / 8) * ((Y + 7) / 8) * ((Z + 7) / 8);
    f->ref_prev = (int32_t *)malloc(f->prev_n * sizeof *f->ref_prev);
    memset(f->ref_prev, 0x5A, f->prev_n * sizeof *f->ref_prev);
    assert_int_equal(dctvol_decode_dc_preview(&dec, f->ref_prev, f->prev_n), 0);
    if (f->prev_n > prevbuf_n) {
        free(prevbuf);
        prevbuf_n = f->prev_n;
        prevbuf = (int32_t *)malloc(prevbuf_n * sizeof *prevbuf);
    }
    for (cfg = 0; cfg < NCFG; cfg++) {
        fsrc rs;
        f->ref_img[cfg] = (uint16_t *)malloc(sizeof tilebuf);
        f->ref_raw[cfg] = (uint16_t *)malloc(sizeof tilebuf);
        assert_int_equal(render_with(f, &s, cfg, 0), 0);
        memcpy(f->ref_img[cfg], tilebuf, sizeof tilebuf);
        fsrc_init(&rs, f->raw, f->raw_size);
        assert_int_equal(render_with(f, &rs, cfg, 1), 0);
        memcpy(f->ref_raw[cfg], tilebuf, sizeof tilebuf);
    }
    /* the references are reproducible */
    assert_int_equal(do_op(f, &s, OP_RENDER, 1, &same), 0);
    assert_true(same);
}

static int setup(void **state)
{
    static const unsigned types[3][2] = {{DCTVOL_U8, 8}, {DCTVOL_U16, 12}, {DCTVOL_I16, 12}};
    static const uint32_t shapes[3][3] = {{40, 33, 20}, {20, 12, 70}, {1, 1, 1}};
    unsigned t, sh;
    (void)state;
    for (t = 0; t < 3; t++)
        for (sh = 0; sh < 3; sh++)
            build_fixture(&fx_all[fx_count++], VOL_PHANTOM, 1.0, types[t][0], types[t][1], shapes[sh][0],
                          shapes[sh][1], shapes[sh][2]);
    /* noise at the finest scale: AC segments of several DCTVOL_IO_BUF chunks,
     * so that reads fail in the middle of a segment, inside a block */
    build_fixture(&fx_all[fx_count++], VOL_NOISE, DCTVOL_SCALE_MIN, DCTVOL_U16, 16, 32, 32, 24);
    assert_true(fx_all[fx_count - 1].ref_mi[0].ac_size > 2 * DCTVOL_IO_BUF);
    return 0;
}

static int teardown(void **state)
{
    unsigned k, c;
    (void)state;
    for (k = 0; k < fx_count; k++) {
        fixture *f = &fx_all[k];
        tvol_free(&f->t);
        free(f->file);
        free(f->raw);
        free(f->ref_mb);
        free(f->ref_mi);
        free(f->ref_st);
        free(f->ref_prev);
        for (c = 0; c < NCFG; c++) {
            free(f->ref_img[c]);
            free(f->ref_raw[c]);
        }
    }
    free(prevbuf);
    prevbuf = NULL;
    print_message("faults: %u injected, %u passed (and %u runs at k = calls + 1, all succeeding)\n",
                  g_injected, g_passed, g_clean);
    return 0;
}

/* ---- decoder and renderer faults -------------------------------------------- */

/* DCTVOL_TEST_QUICK=1 skips the encoder's fault loops, the slowest (cross
 * builds under qemu-user, mk/cross.mk: the decoder's and renderer's run). */
static void skip_if_quick(void)
{
    const char *e = getenv("DCTVOL_TEST_QUICK");
    if (e && e[0] == '1')
        skip();
}

/* DCTVOL_FAULT_STRIDE=n (default 1: every k) samples every fault loop for
 * slow builds (valgrind): k up to 16, the last three and every n-th. */
static unsigned env_stride(void)
{
    static unsigned v;
    if (v == 0) {
        const char *e = getenv("DCTVOL_FAULT_STRIDE");
        long n = e ? strtol(e, NULL, 10) : 1;
        v = n >= 1 && n <= 1000000 ? (unsigned)n : 1;
    }
    return v;
}

static int skip_k(unsigned k, unsigned n, unsigned stride)
{
    return stride > 1 && k > 16 && k + 3 <= n && k % stride != 0;
}

/*
 * Every k = 1 .. N + 1 of every mode for one operation; modes is a bit set.
 * With stride > 1, k past 16 and before N - 2 only every stride-th. Returns
 * N, the read calls of a successful run.
 */
static unsigned fault_op(const fixture *f, int op, uint32_t arg, unsigned modes, unsigned stride)
{
    const int raw = op == OP_RAW;
    fsrc s;
    unsigned n, k;
    int mode, r, same;

    fsrc_init(&s, raw ? f->raw : f->file, raw ? f->raw_size : f->size);
    if (op != OP_OPEN && !raw)
        assert_int_equal(open_on(&s, f), 0);
    fsrc_arm(&s, 0, M_IO);
    r = do_op(f, &s, op, arg, &same);
    if (r || !same)
        fail_msg("%s: %s(%u) without faults: %s, output %s", f->name, op_name[op], arg, dctvol_strerror(r),
                 same ? "ok" : "differs");
    n = s.calls;
    for (mode = 0; mode < M_NMODES; mode++) {
        if (!((modes >> mode) & 1u))
            continue;
        for (k = 1; k <= n + 1; k++) {
            int ok = 1, want = k <= n ? mode_expect(mode) : 0;
            if (skip_k(k, n, stride * env_stride()))
                continue;
            if (op != OP_OPEN && !raw) {
                fsrc_arm(&s, 0, M_IO);
                assert_int_equal(open_on(&s, f), 0);
            }
            fsrc_arm(&s, k, mode);
            r = do_op(f, &s, op, arg, &same);
            if (k > n) {
                CHECK(ok, r == 0 && same && !s.fired, "%s: %s(%u), %s at call %u of %u: %s, output %s\n", f->name,
                      op_name[op], arg, mode_name[mode], k, n, dctvol_strerror(r), same ? "ok" : "differs");
                g_clean++;
                if (!ok)
                    g_injected++; /* shows up as a failure in the counts */
                continue;
            }
            CHECK(ok, r == want, "%s: %s(%u), %s at call %u of %u: got %d (%s), want %d (%s)\n", f->name,
                  op_name[op], arg, mode_name[mode], k, n, r, dctvol_strerror(r), want, dctvol_strerror(want));
            CHECK(ok, s.fired >= 1 && (mode == M_STICKY || s.calls == k),
                  "%s: %s(%u), %s at call %u: %u calls after it\n", f->name, op_name[op], arg, mode_name[mode], k,
                  s.calls - k);
            if (!raw) {
                uint32_t want_mb = op == OP_OPEN ? UINT32_MAX : owner_of(f, s.fail_off);
                CHECK(ok, dctvol_decoder_error_mb(&dec) == want_mb,
                      "%s: %s(%u), %s at call %u (offset %llu): error_mb %u, want %u\n", f->name, op_name[op], arg,
                      mode_name[mode], k, (unsigned long long)s.fail_off, (unsigned)dctvol_decoder_error_mb(&dec),
                      (unsigned)want_mb);
            }
            /* still usable: the same operation again, without faults */
            fsrc_arm(&s, 0, M_IO);
            if (op == OP_OPEN) {
                dctvol_info in;
                dctvol_mb_info mi;
                CHECK(ok, dctvol_decoder_info(&dec, &in) == DCTVOL_E_STATE &&
                              dctvol_mb_info_get(&dec, 0, &mi) == DCTVOL_E_STATE &&
                              dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf) == DCTVOL_E_STATE &&
                              dctvol_decode_dc_preview(&dec, prevbuf, f->prev_n) == DCTVOL_E_STATE &&
                              s.calls == 0,
                      "%s: open failed at call %u, %s: the decoder is not in the error state\n", f->name, k,
                      mode_name[mode]);
                r = do_op(f, &s, op, arg, &same);
            } else if (!raw || k % 8 == 1) {
                r = do_op(f, &s, op, arg, &same);
            } else {
                /* the raw path keeps no state between frames (init resets
                 * the renderer): every 8th frame again is enough */
                r = 0;
                same = 1;
            }
            CHECK(ok, r == 0 && same, "%s: %s(%u) after a %s at call %u: %s, output %s\n", f->name, op_name[op],
                  arg, mode_name[mode], k, dctvol_strerror(r), same ? "ok" : "differs");
            tally(ok);
        }
    }
    return n;
}

#define ALL_MODES ((1u << M_NMODES) - 1)

static void test_decoder_faults(void **state)
{
    unsigned k, before = g_injected;
    clock_t t0 = clock();
    uint32_t mb;
    (void)state;
    for (k = 0; k < fx_count; k++) {
        const fixture *f = &fx_all[k];
        fault_op(f, OP_OPEN, 0, ALL_MODES, 1);
        for (mb = 0; mb < f->info.mb_total; mb++) {
            fault_op(f, OP_MBINFO, mb, ALL_MODES, 1);
            fault_op(f, OP_DECODE, mb, ALL_MODES, 1);
            fault_op(f, OP_STATS, mb, ALL_MODES, 1);
        }
        fault_op(f, OP_PREVIEW, 0, ALL_MODES, 1);
    }
    print_message("decoder: %u faults (%.1f s)\n", g_injected - before, secs(t0));
    assert_int_equal(g_bad, 0);
}

static void test_render_faults(void **state)
{
    unsigned k, cfg, before = g_injected, calls[NCFG] = {0, 0, 0, 0};
    clock_t t0 = clock();
    (void)state;
    for (k = 0; k < fx_count; k++)
        for (cfg = 0; cfg < NCFG; cfg++)
            calls[cfg] += fault_op(&fx_all[k], OP_RENDER, cfg, ALL_MODES, 1);
    print_message("render (float, fixed, float MIP, fixed MIP): %u faults; reads per frame, all files: %u %u %u %u "
                  "(%.1f s)\n",
                  g_injected - before, calls[0], calls[1], calls[2], calls[3], secs(t0));
    assert_int_equal(g_bad, 0);
}

/* The raw path reads one row per call, up to 1,300 calls a frame here: every
 * mode in the float composite configuration, an I/O error in the others;
 * each k up to 16 and the last three, every 11th in between. */
static void test_render_raw_faults(void **state)
{
    unsigned k, cfg, before = g_injected, calls = 0;
    clock_t t0 = clock();
    (void)state;
    for (k = 0; k < fx_count; k++)
        for (cfg = 0; cfg < NCFG; cfg++)
            calls += fault_op(&fx_all[k], OP_RAW, cfg, cfg == 0 ? ALL_MODES : 1u << M_IO, 11);
    print_message("render_raw: %u faults (%u reads in the successful frames; %.1f s)\n", g_injected - before, calls,
                  secs(t0));
    assert_int_equal(g_bad, 0);
}

/* ---- encoder faults ----------------------------------------------------------- */

#define MAX_LIVE 16

/* An allocator that counts, checks every free and can fail. */
typedef struct calloc_ctx {
    unsigned calls, fail_at, frees, bad_frees;
    void *live[MAX_LIVE];
    unsigned nlive;
} calloc_ctx;

static void *c_alloc(void *ctx, size_t n)
{
    calloc_ctx *a = (calloc_ctx *)ctx;
    void *p;
    a->calls++;
    if (a->fail_at && a->calls == a->fail_at)
        return NULL;
    if (a->nlive >= MAX_LIVE)
        return NULL;
    p = malloc(n ? n : 1);
    if (p) {
        memset(p, 0xC3, n); /* not zeroed: the encoder must not rely on it */
        a->live[a->nlive++] = p;
    }
    return p;
}

static void c_free(void *ctx, void *p)
{
    calloc_ctx *a = (calloc_ctx *)ctx;
    unsigned k;
    a->frees++;
    if (!p)
        return;
    for (k = 0; k < a->nlive; k++)
        if (a->live[k] == p) {
            a->live[k] = a->live[--a->nlive];
            free(p);
            return;
        }
    a->bad_frees++; /* not ours, or freed twice: leave it alone */
}

/* A failing write callback over a memory writer. */
typedef struct fwriter {
    dctvol_mem_writer m;
    unsigned calls, fail_at, fired;
    int mode;
} fwriter;

static int fw_write(void *ctx, uint64_t off, const void *src, size_t len)
{
    fwriter *w = (fwriter *)ctx;
    w->calls++;
    if (fails(w->calls, w->fail_at, w->mode)) {
        w->fired++;
        if (w->mode == M_COUNT || w->mode == M_SHORT_EOF)
            (void)dctvol_mem_write(&w->m, off, src, len / 2);
        /* M_SHORT_EOF stands for "no space left": DCTVOL_E_NOSPACE */
        return w->mode == M_SHORT_EOF ? DCTVOL_E_NOSPACE : fault_value(w->mode, len);
    }
    return dctvol_mem_write(&w->m, off, src, len);
}

/* A failing slice reader over a volume in memory. */
typedef struct fslices {
    dctvol_mem_volume v;
    unsigned calls, fail_at, fired;
    int mode;
} fslices;

static int fs_read(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    fslices *s = (fslices *)ctx;
    s->calls++;
    if (fails(s->calls, s->fail_at, s->mode)) {
        size_t slice = (size_t)s->v.dims[0] * s->v.dims[1] * (s->v.type == DCTVOL_U8 ? 1u : 2u);
        s->fired++;
        memset(dst, 0xA5, slice * nz);
        if (s->mode == M_SHORT_EOF || s->mode == M_COUNT)
            (void)dctvol_mem_read_slices(&s->v, z, nz / 2, dst);
        return fault_value(s->mode, nz);
    }
    return dctvol_mem_read_slices(&s->v, z, nz, dst);
}

/* A progress callback that cancels at its k-th call. */
typedef struct fprog {
    unsigned calls, fail_at;
    double last;
    int backwards;
} fprog;

static int fp_progress(void *ctx, double frac)
{
    fprog *p = (fprog *)ctx;
    p->calls++;
    if (frac < p->last || !(frac >= 0 && frac <= 1))
        p->backwards = 1;
    p->last = frac;
    return p->fail_at && p->calls == p->fail_at;
}

enum { E_WRITE, E_SLICES, E_SLICES_MEASURE, E_PROGRESS, E_WORKSPACE, E_N };
static const char *const ecat_name[E_N] = {"write", "read_slices", "read_slices (measure only)", "progress",
                                           "write (caller workspace)"};

typedef struct encjob {
    calloc_ctx a;
    fwriter w;
    fslices s;
    fprog p;
    void *vox;
    void *ws;
    size_t ws_size;
} encjob;

/* One encode of f with faults armed in j; returns its result. */
static int enc_run(const fixture *f, encjob *j, int cat, dctvol_enc_stats *st)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    memset(&p, 0, sizeof p);
    memset(&io, 0, sizeof io);
    memcpy(p.dims, f->t.dims, sizeof p.dims);
    p.type = f->t.type;
    p.bits = f->t.bits;
    p.scale = f->scale;
    j->s.v.voxels = j->vox;
    memcpy(j->s.v.dims, f->t.dims, sizeof j->s.v.dims);
    j->s.v.type = f->t.type;
    j->s.calls = j->w.calls = j->p.calls = 0;
    j->s.fired = j->w.fired = 0;
    j->p.last = 0;
    j->p.backwards = 0;
    j->w.m.size = 0;
    io.in_ctx = &j->s;
    io.read_slices = fs_read;
    io.out_ctx = &j->w;
    io.write = cat == E_SLICES_MEASURE ? NULL : fw_write;
    io.progress_ctx = &j->p;
    io.progress = fp_progress;
    if (cat == E_WORKSPACE) {
        io.workspace = j->ws;
        io.workspace_size = j->ws_size;
    } else {
        io.alloc.ctx = &j->a;
        io.alloc.alloc = c_alloc;
        io.alloc.free = c_free;
    }
    return dctvol_encode(&p, &io, st);
}

/* Host-order voxels of the storage type, for dctvol_mem_read_slices. */
static void *host_voxels(const tvol *t)
{
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    void *v = malloc(n * 2);
    for (i = 0; i < n; i++) {
        if (t->type == DCTVOL_U8)
            ((uint8_t *)v)[i] = (uint8_t)t->v[i];
        else if (t->type == DCTVOL_U16)
            ((uint16_t *)v)[i] = (uint16_t)t->v[i];
        else
            ((int16_t *)v)[i] = (int16_t)t->v[i];
    }
    return v;
}

static void arm_enc(encjob *j, int cat, unsigned k, int mode)
{
    j->a.fail_at = 0;
    j->w.fail_at = j->s.fail_at = j->p.fail_at = 0;
    j->w.mode = j->s.mode = mode;
    if (cat == E_WRITE || cat == E_WORKSPACE)
        j->w.fail_at = k;
    else if (cat == E_SLICES || cat == E_SLICES_MEASURE)
        j->s.fail_at = k;
    else
        j->p.fail_at = k;
}

static unsigned enc_calls(const encjob *j, int cat)
{
    return cat == E_WRITE || cat == E_WORKSPACE ? j->w.calls
           : cat == E_PROGRESS                  ? j->p.calls
                                                : j->s.calls;
}

static int enc_expect(int cat, int mode)
{
    if (cat == E_PROGRESS)
        return DCTVOL_E_CANCELED;
    if ((cat == E_WRITE || cat == E_WORKSPACE) && mode == M_SHORT_EOF)
        return DCTVOL_E_NOSPACE;
    return mode_expect(mode);
}

/* The output of a successful run is the reference file. */
static int enc_same(const fixture *f, const encjob *j, int cat)
{
    if (cat == E_SLICES_MEASURE)
        return j->w.m.size == 0;
    return j->w.m.size == f->size && memcmp(j->w.m.data, f->file, f->size) == 0;
}

static void test_encoder_faults(void **state)
{
    unsigned fk, before = g_injected, per_cat[E_N] = {0, 0, 0, 0, 0};
    clock_t t0 = clock();
    (void)state;
    skip_if_quick();
    for (fk = 0; fk < fx_count; fk++) {
        const fixture *f = &fx_all[fk];
        encjob j;
        dctvol_enc_params p;
        dctvol_enc_stats ref_st, st;
        int cat;
        memset(&j, 0, sizeof j);
        memset(&p, 0, sizeof p);
        memcpy(p.dims, f->t.dims, sizeof p.dims);
        p.type = f->t.type;
        p.bits = f->t.bits;
        j.vox = host_voxels(&f->t);
        j.ws_size = dctvol_encoder_workspace_size(&p);
        assert_true(j.ws_size > 0);
        j.ws = malloc(j.ws_size);
        j.w.m.capacity = f->size + 4096;
        j.w.m.data = (uint8_t *)malloc(j.w.m.capacity);

        /* the allocator failing: nothing read, nothing written */
        arm_enc(&j, E_WRITE, 0, M_IO);
        j.a.fail_at = 1;
        {
            int ok = 1, r = enc_run(f, &j, E_WRITE, NULL);
            CHECK(ok, r == DCTVOL_E_NOMEM && j.a.nlive == 0 && j.w.calls == 0 && j.s.calls == 0,
                  "%s: failing allocator: %s, %u reads, %u writes\n", f->name, dctvol_strerror(r), j.s.calls,
                  j.w.calls);
            tally(ok);
        }
        /* a workspace one byte too small */
        {
            int ok = 1, r;
            j.ws_size--;
            arm_enc(&j, E_WORKSPACE, 0, M_IO);
            r = enc_run(f, &j, E_WORKSPACE, NULL);
            j.ws_size++;
            CHECK(ok, r == DCTVOL_E_NOMEM && j.w.calls == 0 && j.s.calls == 0,
                  "%s: workspace too small: %s\n", f->name, dctvol_strerror(r));
            tally(ok);
        }
        arm_enc(&j, E_WRITE, 0, M_IO);
        j.a.calls = j.a.frees = 0;
        assert_int_equal(enc_run(f, &j, E_WRITE, &ref_st), 0);
        assert_true(enc_same(f, &j, E_WRITE));
        assert_int_equal(j.a.nlive, 0);
        assert_int_equal(j.a.calls, 1);
        assert_int_equal(j.a.frees, 1);

        for (cat = 0; cat < E_N; cat++) {
            unsigned n, k, a_calls0;
            int mode, r;
            arm_enc(&j, cat, 0, M_IO);
            j.a.calls = j.a.frees = 0;
            r = enc_run(f, &j, cat, &st);
            assert_int_equal(r, 0);
            assert_true(enc_same(f, &j, cat));
            assert_false(j.p.backwards);
            n = enc_calls(&j, cat);
            a_calls0 = j.a.calls;
            assert_true(n > 0);
            for (mode = 0; mode < M_NMODES; mode++) {
                if (cat == E_PROGRESS && mode > 0)
                    break; /* one way to cancel */
                for (k = 1; k <= n + 1; k++) {
                    int ok = 1, want = k <= n ? enc_expect(cat, mode) : 0;
                    if (skip_k(k, n, env_stride()))
                        continue;
                    arm_enc(&j, cat, k, mode);
                    j.a.calls = j.a.frees = j.a.bad_frees = 0;
                    r = enc_run(f, &j, cat, &st);
                    CHECK(ok, j.a.nlive == 0 && j.a.bad_frees == 0 && j.a.frees == a_calls0 && j.a.calls == a_calls0,
                          "%s: encoder, %s %s at call %u: %u allocations live, %u bad frees, %u allocs %u frees\n",
                          f->name, ecat_name[cat], mode_name[mode], k, j.a.nlive, j.a.bad_frees, j.a.calls,
                          j.a.frees);
                    if (k > n) {
                        CHECK(ok, r == 0 && enc_same(f, &j, cat), "%s: encoder, %s %s at call %u of %u: %s\n",
                              f->name, ecat_name[cat], mode_name[mode], k, n, dctvol_strerror(r));
                        g_clean++;
                        if (!ok)
                            g_injected++;
                        continue;
                    }
                    CHECK(ok, r == want, "%s: encoder, %s %s at call %u of %u: got %d (%s), want %d (%s)\n", f->name,
                          ecat_name[cat], mode_name[mode], k, n, r, dctvol_strerror(r), want, dctvol_strerror(want));
                    CHECK(ok, mode == M_STICKY || enc_calls(&j, cat) == k,
                          "%s: encoder, %s %s at call %u: %u more calls after the failure\n", f->name, ecat_name[cat],
                          mode_name[mode], k, enc_calls(&j, cat) - k);
                    /* and again without faults: the same file */
                    arm_enc(&j, cat, 0, M_IO);
                    r = enc_run(f, &j, cat, &st);
                    CHECK(ok, r == 0 && enc_same(f, &j, cat) && j.a.nlive == 0,
                          "%s: encoder after a %s %s at call %u: %s\n", f->name, ecat_name[cat], mode_name[mode], k,
                          dctvol_strerror(r));
                    per_cat[cat]++;
                    tally(ok);
                }
            }
        }
        (void)ref_st;
        free(j.vox);
        free(j.ws);
        free(j.w.m.data);
    }
    print_message("encoder: %u faults (write %u, read_slices %u, measure-only read_slices %u, progress %u, "
                  "write with a caller workspace %u, allocator 2 per file; %.1f s)\n",
                  g_injected - before, per_cat[E_WRITE], per_cat[E_SLICES], per_cat[E_SLICES_MEASURE],
                  per_cat[E_PROGRESS], per_cat[E_WORKSPACE], secs(t0));
    assert_int_equal(g_bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decoder_faults),
        cmocka_unit_test(test_render_faults),
        cmocka_unit_test(test_render_raw_faults),
        cmocka_unit_test(test_encoder_faults),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
