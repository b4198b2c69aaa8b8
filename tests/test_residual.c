/*
 * test_residual.c - the residual layer (format 1.2, docs/FORMAT.md section
 * 14): lossless and error-bounded files, issue 15.
 *
 * Checked against the original volume itself (the analytic answer: every
 * voxel within E, E = 0 every voxel equal), at the extremes: every type and
 * depth, 16-bit full-range noise and checkerboards of the two extreme
 * values (the largest residuals there are), a constant volume, odd sizes,
 * the coarsest and finest lossy scales, E = 0, 1, 3, 100 and the largest
 * E (65535, where the lossy layer alone is kept); and against the second
 * decoder of tests/ref/ (written from the text): the same voxels. Damage:
 * a flipped residual byte is a checksum error, a byte after the end
 * DCTVOL_E_TRAILING, a 1.2 file cannot get a second layer.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_thread.h"
#include "util.h"

#include "ref/ref_decode.c"

static unsigned long cases, voxels_checked;

static int ref_code_of(const uint8_t *f, size_t size)
{
    ref_volume rv;
    int r = ref_decode(f, size, &rv, NULL, 0);
    if (!r)
        ref_volume_free(&rv);
    return r;
}

/* Encode t at scale s, append the layer at E, decode exactly with the library and the
 * reference, check the bound; returns bits per voxel of the whole file. */
static double one(const tvol *t, double s, uint32_t E, const char *what)
{
    uint8_t *f = NULL;
    size_t size, i, n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    uint64_t added = 0;
    int32_t *v = NULL;
    dctvol_info in;
    ref_volume rv;
    char why[200];
    int64_t worst = 0;
    int r;
    assert_int_equal(t_encode(t, s, &f, &size, NULL), 0);
    r = t_residual(t, E, &f, &size, &added);
    if (r)
        fail_msg("%s: append: %s", what, dctvol_strerror(r));
    r = t_decode_exact(f, size, &v, &in);
    if (r)
        fail_msg("%s: exact decode: %s", what, dctvol_strerror(r));
    assert_int_equal(in.format_minor, 2);
    assert_int_equal(in.format_major, t->major ? t->major : 1);
    for (i = 0; i < n; i++) {
        int64_t d = (int64_t)v[i] - t->v[i];
        d = d < 0 ? -d : d;
        worst = d > worst ? d : worst;
    }
    if (worst > (int64_t)E)
        fail_msg("%s: E = %u, a voxel off by %lld", what, E, (long long)worst);
    r = ref_decode(f, size, &rv, why, sizeof why);
    if (r)
        fail_msg("%s: the reference rejects it: rule %d: %s", what, r, why);
    for (i = 0; i < n; i++)
        if (rv.vox[i] != v[i])
            fail_msg("%s: voxel %lu: library %ld, reference %ld", what, (unsigned long)i, (long)v[i],
                     (long)rv.vox[i]);
    ref_volume_free(&rv);
    cases++;
    voxels_checked += n;
    free(v);
    free(f);
    return 8.0 * (double)size / (double)n;
}

static void test_bound_extremes(void **state)
{
    static const struct {
        unsigned type, bits;
    } td[] = {{DCTVOL_U8, 8}, {DCTVOL_U8, 1}, {DCTVOL_U16, 12}, {DCTVOL_U16, 16}, {DCTVOL_I16, 16}, {DCTVOL_I16, 9}};
    static const enum vol_kind kinds[] = {VOL_NOISE, VOL_CHECKER, VOL_PHANTOM, VOL_CONST, VOL_IMPULSE, VOL_SMOOTH};
    static const uint32_t E[] = {0, 1, 3, 100, 65535};
    static const double scales[] = {1.0 / 64, 1, 1024};
    unsigned t, k, n = 0;
    (void)state;
    for (t = 0; t < sizeof td / sizeof td[0]; t++)
        for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++, n++) {
            tvol v;
            char what[160];
            const uint32_t e = E[n % 5];
            const double s = scales[n % 3];
            tvol_make(&v, kinds[k], n % 2 ? 37 : 61, n % 3 ? 33 : 9, n % 2 ? 30 : 35, td[t].type, td[t].bits,
                      kinds[k] == VOL_CONST ? ((int64_t)1 << (td[t].bits - 1)) - 1 : 0);
            snprintf(what, sizeof what, "type %u bits %u kind %u s %g E %u", td[t].type, td[t].bits,
                     (unsigned)kinds[k], s, e);
            one(&v, s, e, what);
            if (e != 0) {
                snprintf(what, sizeof what, "type %u bits %u kind %u s %g E 0", td[t].type, td[t].bits,
                         (unsigned)kinds[k], s);
                one(&v, s, 0, what); /* and lossless, every case */
            }
            /* format 2 (2.2 files): every other case at its E and lossless */
            if (n % 2 == 0) {
                v.major = 2;
                snprintf(what, sizeof what, "format 2 type %u bits %u kind %u s %g E %u", td[t].type, td[t].bits,
                         (unsigned)kinds[k], s, e);
                one(&v, s, e, what);
                snprintf(what, sizeof what, "format 2 type %u bits %u kind %u s %g E 0", td[t].type, td[t].bits,
                         (unsigned)kinds[k], s);
                one(&v, s, 0, what);
            }
            tvol_free(&v);
        }
    printf("%lu files, %lu voxels: every voxel within E of the original (E = 0: equal), the reference decoder "
           "agreeing\n",
           cases, voxels_checked);
}

/* 16-bit full range: noise over all of [-32768, 32767] and a checkerboard of the two
 * extremes, coarse lossy layer (the largest residuals), lossless and E = 1. */
static void test_full_range(void **state)
{
    tvol v;
    size_t i, n;
    uint64_t rng = 0x5eed;
    unsigned pass;
    (void)state;
    for (pass = 0; pass < 2; pass++) {
        tvol_make(&v, VOL_CONST, 45, 40, 34, DCTVOL_I16, 16, 0);
        n = (size_t)45 * 40 * 34;
        for (i = 0; i < n; i++) {
            if (pass == 0)
                v.v[i] = (int32_t)(t_rand(&rng) % 65536) - 32768;
            else
                v.v[i] = ((i % 45) + (i / 45 % 40) + (i / 1800)) % 2 ? 32767 : -32768;
        }
        one(&v, 1024, 0, pass ? "i16 extreme checkerboard, s 1024, lossless" : "i16 full-range noise, s 1024, lossless");
        one(&v, 1024, 1, pass ? "i16 extreme checkerboard, s 1024, E 1" : "i16 full-range noise, s 1024, E 1");
        one(&v, 1.0 / 64, 0, "s 1/64, lossless");
        v.major = 2;
        one(&v, 1024, 0, pass ? "format 2, i16 extreme checkerboard, s 1024, lossless"
                              : "format 2, i16 full-range noise, s 1024, lossless");
        one(&v, 1024, 1, pass ? "format 2, i16 extreme checkerboard, s 1024, E 1"
                              : "format 2, i16 full-range noise, s 1024, E 1");
        tvol_free(&v);
    }
}

/* Bits against E on noise (every voxel needs its bits): more error allowed, fewer bits, by
 * about log2(2E + 1) per voxel (a test that the quantization of the residual is used), and
 * E = 65535 adds about nothing to the lossy layer. (On a noiseless piecewise-constant phantom
 * lossless can cost less than E = 1: the value prediction is exact on its flat parts, and a
 * quantization error, once made, spreads to the predictions after it.) */
static void test_rate_follows_bound(void **state)
{
    tvol v;
    double b0, b1, b7, bmax;
    (void)state;
    tvol_make(&v, VOL_NOISE, 64, 64, 40, DCTVOL_U16, 12, 0);
    b0 = one(&v, 1, 0, "noise E 0");
    b1 = one(&v, 1, 1, "noise E 1");
    b7 = one(&v, 1, 7, "noise E 7");
    bmax = one(&v, 1, 65535, "noise E 65535");
    printf("noise 64x64x40 u16/12, lossy s = 1: %.3f bpv lossless, %.3f at E 1, %.3f at E 7, %.3f at E 65535\n",
           b0, b1, b7, bmax);
    assert_true(b0 > b1 + 1.2 && b1 > b7 + 1.8 && b7 > bmax);
    tvol_free(&v);
}

static void test_damage(void **state)
{
    tvol v;
    uint8_t *f = NULL, *g;
    size_t size;
    int32_t *out = NULL;
    dctvol_info in;
    dctvol_residual res;
    dctvol_decoder *dec = malloc(sizeof *dec);
    dctvol_source src;
    dctvol_mem_reader m;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 40, 40, 40, DCTVOL_U8, 8, 0);
    assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
    assert_int_equal(t_residual(&v, 0, &f, &size, NULL), 0);
    /* a second layer is refused */
    assert_int_equal(t_residual(&v, 0, &f, &size, NULL), DCTVOL_E_ARG);
    g = malloc(size + 1);
    /* a byte after the end */
    memcpy(g, f, size);
    g[size] = 0;
    dctvol_source_memory(&src, &m, g, size + 1);
    assert_int_equal(dctvol_decoder_open(dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_residual(dec, &res), DCTVOL_E_TRAILING);
    assert_int_equal(ref_code_of(g, size + 1), REF_E_TRAILING);
    /* a later minor (1.3) keeps the section and may add parts after it: read, the rest ignored */
    memcpy(g, f, size);
    g[10] = 3;
    {
        uint32_t c = dctvol_crc32(0, g, 252);
        g[252] = (uint8_t)c, g[253] = (uint8_t)(c >> 8), g[254] = (uint8_t)(c >> 16), g[255] = (uint8_t)(c >> 24);
    }
    g[size] = 0x55;
    dctvol_source_memory(&src, &m, g, size + 1);
    assert_int_equal(dctvol_decoder_open(dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_residual(dec, &res), 0);
    assert_int_equal(res.present, 1);
    assert_int_equal(ref_code_of(g, size + 1), 0);
    /* a flipped byte in the last residual segment: its checksum */
    memcpy(g, f, size);
    g[size - 3] ^= 0x10;
    assert_int_equal(t_decode_exact(g, size, &out, &in), DCTVOL_E_CRC);
    assert_int_equal(ref_code_of(g, size), REF_E_CRC);
    /* the lossy layer still decodes (an older reader's view) */
    assert_int_equal(t_decode_all(g, size, &out, &in), 0);
    free(out);
    free(g);
    free(f);
    free(dec);
    tvol_free(&v);
}

/* ---- every check of the section and of a segment, and the appender's errors ---- */

static uint32_t rd32(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }
static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* open g (size n) and read its residual header: the code */
static int res_open(dctvol_decoder *dec, const uint8_t *g, size_t n, dctvol_residual *res)
{
    static dctvol_source src;
    static dctvol_mem_reader m;
    int r;
    dctvol_source_memory(&src, &m, g, n);
    if ((r = dctvol_decoder_open(dec, &src, NULL)) != 0)
        return r;
    return dctvol_decoder_residual(dec, res);
}

static void test_section_checks(void **state)
{
    static dctvol_decoder dec;
    static uint8_t buf[DCTVOL_MB_VOXELS];
    tvol v;
    uint8_t *f = NULL, *g;
    size_t size;
    uint64_t roff, fsize;
    dctvol_residual res;
    unsigned k;
    (void)state;
    tvol_make(&v, VOL_NOISE, 40, 36, 34, DCTVOL_U8, 8, 0);
    assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
    assert_int_equal(t_residual(&v, 2, &f, &size, NULL), 0);
    g = malloc(size);
    fsize = (uint64_t)rd32(f + 192) | (uint64_t)rd32(f + 196) << 32;
    roff = fsize + 160;
    assert_int_equal(res_open(&dec, f, size, &res), 0);
    assert_int_equal(res.present, 1);
    assert_int_equal(res.max_error, 2);
    assert_int_equal(res.offset, roff);
    /* the header's fields, one at a time, CRC fixed (and once not) */
    {
        static const struct {
            unsigned off, width;
            uint32_t value;
        } hs[] = {{0, 1, 'X'}, {4, 1, 33}, {6, 1, 2}, {7, 1, 1}, {8, 4, 65536}, {12, 4, 1}, {24, 4, 1},
                  {16, 4, 1}, {16, 4, 0xffffffffu}};
        for (k = 0; k < sizeof hs / sizeof hs[0] + 1; k++) {
            memcpy(g, f, size);
            if (k < sizeof hs / sizeof hs[0]) {
                if (hs[k].width == 1)
                    g[roff + hs[k].off] = (uint8_t)hs[k].value;
                else
                    wr32(g + roff + hs[k].off, hs[k].value);
                wr32(g + roff + 28, dctvol_crc32(0, g + roff, 28));
            } else {
                g[roff + 9] ^= 1; /* E changed, CRC not */
            }
            assert_int_equal(res_open(&dec, g, size, &res), DCTVOL_E_RESIDUAL);
            assert_int_equal(res.present, 0);
        }
    }
    /* a file cut inside the section; the geometry block's size field broken */
    assert_int_equal(res_open(&dec, f, size - 1, &res), DCTVOL_E_EOF);
    memcpy(g, f, size);
    g[fsize + 4] = 100; /* below 160 */
    assert_int_equal(res_open(&dec, g, size, &res), DCTVOL_E_GEOMETRY);
    /* index entries: CRC, reserved, sizes, offsets; then a segment's bytes */
    for (k = 0; k < 6; k++) {
        uint8_t *e;
        int r;
        memcpy(g, f, size);
        assert_int_equal(res_open(&dec, g, size, &res), 0);
        e = g + res.index_offset + 24;
        if (k == 0)
            e[3] ^= 1; /* the entry CRC no longer matches */
        else if (k == 1)
            wr32(e + 16, 1); /* reserved */
        else if (k == 2)
            wr32(e + 8, 4); /* below 5 */
        else if (k == 3)
            wr32(e + 8, 30u * 32768u + 17u); /* above the bound */
        else if (k == 4)
            wr32(e, (uint32_t)res.index_offset); /* outside the data */
        else
            g[rd32(e) + rd32(e + 8) / 2] ^= 0x20; /* the segment's bytes: its CRC */
        if (k != 0)
            wr32(e + 20, dctvol_crc32(0, e, 20));
        r = dctvol_decode_mb_exact(&dec, &res, 1, buf, sizeof buf);
        assert_int_equal(r, k == 0 ? DCTVOL_E_INDEX_CRC : k < 4 ? DCTVOL_E_INDEX : k == 4 ? DCTVOL_E_RANGE : DCTVOL_E_CRC);
        assert_int_equal(dctvol_decoder_error_mb(&dec), 1);
        /* the decoder stays usable */
        assert_int_equal(dctvol_decode_mb_exact(&dec, &res, 0, buf, sizeof buf), 0);
    }
    /* a segment whose CRC is right but whose coding is not: a byte changed and its CRC fixed */
    {
        unsigned seen = 0, n;
        for (n = 0; n < 40; n++) {
            uint8_t *e;
            int r;
            memcpy(g, f, size);
            assert_int_equal(res_open(&dec, g, size, &res), 0);
            e = g + res.index_offset + 24 * (n % 4);
            g[rd32(e) + 5 + n * 7 % (rd32(e + 8) - 6)] ^= (uint8_t)(1u << (n % 8));
            wr32(e + 12, dctvol_crc32(0, g + rd32(e), rd32(e + 8)));
            wr32(e + 20, dctvol_crc32(0, e, 20));
            r = dctvol_decode_mb_exact(&dec, &res, n % 4, buf, sizeof buf);
            assert_true(r == 0 || r == DCTVOL_E_SEGMENT || r == DCTVOL_E_SYNTAX);
            seen += r != 0;
            if (n % 4 == 0 || r != 0) /* alike in the reference (which reads every macro-block) */
                assert_int_equal(ref_code_of(g, size) != 0, r != 0);
        }
        assert_true(seen > 0);
    }
    /* a failing source while the segment streams */
    {
        t_source ts;
        dctvol_source src;
        unsigned fail, errs = 0;
        for (fail = 1; fail < 12; fail++) {
            int r;
            t_source_init(&ts, &src, f, size);
            assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
            assert_int_equal(dctvol_decoder_residual(&dec, &res), 0);
            ts.fail_at = ts.calls + fail;
            r = dctvol_decode_mb_exact(&dec, &res, 0, buf, sizeof buf);
            assert_true(r == 0 || r == DCTVOL_E_IO);
            errs += r == DCTVOL_E_IO;
        }
        assert_true(errs > 0);
    }
    /* a 1.1 file gets a layer too (its geometry block kept); res->present 0 decodes the lossy layer */
    {
        dctvol_geometry geo;
        uint8_t *h = NULL;
        size_t hs;
        int32_t *out = NULL;
        dctvol_info in;
        dctvol_geometry_default(&geo);
        geo.space = DCTVOL_SPACE_RAS;
        assert_int_equal(t_encode_geom(&v, 1, &geo, 1, &h, &hs), 0);
        assert_int_equal(t_residual(&v, 0, &h, &hs, NULL), 0);
        assert_int_equal(t_decode_exact(h, hs, &out, &in), 0);
        assert_memory_equal(out, v.v, (size_t)40 * 36 * 34 * sizeof(int32_t));
        free(out);
        assert_int_equal(res_open(&dec, h, hs, &res), 0);
        assert_int_equal(dctvol_decoder_geometry(&dec, &geo), 0);
        assert_int_equal(geo.space, DCTVOL_SPACE_RAS);
        memset(&res, 0, sizeof res);
        assert_int_equal(dctvol_decode_mb_exact(&dec, &res, 0, buf, sizeof buf), 0);
        free(h);
    }
    assert_int_equal(dctvol_decode_mb_exact(&dec, NULL, 0, buf, sizeof buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decoder_residual(&dec, NULL), DCTVOL_E_ARG);
    free(g);
    free(f);
    tvol_free(&v);
}

/* the appender's errors: arguments, allocator, a voxel past the depth, callbacks */
static int fail_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    (void)ctx, (void)z, (void)nz, (void)dst;
    return DCTVOL_E_IO;
}
static int big_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const tvol *t = (const tvol *)ctx;
    memset(dst, 0xff, (size_t)t->dims[0] * t->dims[1] * nz * 2); /* 65535: past 12 bits */
    (void)z;
    return 0;
}
static int fail_write(void *ctx, uint64_t off, const void *p, size_t n)
{
    (void)ctx, (void)off, (void)p, (void)n;
    return DCTVOL_E_IO;
}
static int cancel(void *ctx, double fraction)
{
    (void)ctx, (void)fraction;
    return 1;
}
/* a memory writer that fails from its fail_at-th call on (counted from 1) */
typedef struct count_writer {
    dctvol_mem_writer w;
    unsigned calls, fail_at;
} count_writer;
static int count_write(void *ctx, uint64_t off, const void *p, size_t n)
{
    count_writer *c = (count_writer *)ctx;
    if (++c->calls >= c->fail_at)
        return DCTVOL_E_IO;
    return dctvol_mem_write(&c->w, off, p, n);
}
static void *no_mem(void *ctx, size_t n)
{
    (void)ctx, (void)n;
    return NULL;
}

static void test_append_errors(void **state)
{
    static const struct {
        const char *what;
        int want;
    } cs[] = {{"max_error past 65535", DCTVOL_E_ARG}, {"no memory", DCTVOL_E_NOMEM},
              {"no allocator", DCTVOL_E_ARG},     {"the slice reader fails", DCTVOL_E_IO},
              {"a voxel past the depth", DCTVOL_E_VOXEL}, {"the writer fails", DCTVOL_E_IO},
              {"canceled", DCTVOL_E_CANCELED},    {"no file", DCTVOL_E_ARG},
              {"a file that has a layer", DCTVOL_E_ARG}, {"the writer fails at its 9th call", DCTVOL_E_IO}};
    static const unsigned ths[3] = {0, 2, 3}; /* 0: dctvol_residual_append, else the threaded one */
    tvol v;
    uint8_t *f = NULL, *out, *first = NULL;
    size_t size, cap;
    unsigned k, ti;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 70, 40, 20, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
    cap = size + (4u << 20);
    out = malloc(cap);
    first = malloc(cap);
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++)
        for (ti = 0; ti < 3; ti++) {
            dctvol_encoder_io io;
            count_writer cw;
            dctvol_source src;
            dctvol_mem_reader m;
            int r;
            memcpy(out, f, size);
            memset(out + size, 0, cap - size);
            memset(&io, 0, sizeof io);
            memset(&cw, 0, sizeof cw);
            cw.w.data = out;
            cw.w.capacity = cap;
            cw.w.size = size;
            cw.fail_at = k == 9 ? 9 : ~0u;
            io.in_ctx = &v;
            io.read_slices = k == 3 ? fail_slices : k == 4 ? big_slices : t_slices;
            io.out_ctx = &cw;
            io.write = k == 5 ? fail_write : count_write;
            io.progress = k == 6 ? cancel : NULL;
            t_malloc_allocator(&io.alloc);
            if (k == 1)
                io.alloc.alloc = no_mem;
            else if (k == 2)
                io.alloc.alloc = NULL;
            {
                const dctvol_source *sp = k == 7 ? NULL : &src;
                const uint32_t e = k == 0 ? 65536 : 0;
                uint8_t *g = NULL;
                if (k == 8) {
                    size_t s2 = size;
                    g = malloc(size);
                    memcpy(g, f, size);
                    assert_int_equal(t_residual(&v, 0, &g, &s2, NULL), 0);
                    dctvol_source_memory(&src, &m, g, s2);
                } else {
                    dctvol_source_memory(&src, &m, out, size);
                }
                r = ths[ti] ? dctvol_residual_append_mt(sp, e, &io, ths[ti], NULL)
                            : dctvol_residual_append(sp, e, &io, NULL);
                free(g);
            }
            if (r != cs[k].want)
                fail_msg("%s, %u threads: %s, not %s", cs[k].what, ths[ti], dctvol_strerror(r),
                         dctvol_strerror(cs[k].want));
            /* the writes before a failing one: the same bytes whatever the thread count */
            if (k == 9) {
                assert_true(cw.calls >= 9);
                if (ti == 0)
                    memcpy(first, out, cap);
                else
                    assert_memory_equal(first, out, cap);
            }
        }
    free(first);
    free(out);
    free(f);
    tvol_free(&v);
}

/* dctvol_residual_append_mt: the bytes of dctvol_residual_append for 1..4 threads */
static void test_append_mt(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        unsigned type, bits;
        uint32_t e;
        unsigned major;
    } cs[] = {{VOL_PHANTOM, {70, 65, 61}, DCTVOL_U16, 12, 0, 1}, {VOL_NOISE, {37, 29, 33}, DCTVOL_U8, 8, 3, 1},
              {VOL_SMOOTH, {61, 9, 64}, DCTVOL_I16, 16, 100, 1}, {VOL_CHECKER, {33, 33, 1}, DCTVOL_U16, 16, 0, 1},
              {VOL_PHANTOM, {70, 65, 61}, DCTVOL_U16, 12, 0, 2}, {VOL_NOISE, {37, 29, 33}, DCTVOL_U8, 8, 3, 2}};
    unsigned k, t;
    (void)state;
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
        tvol v;
        uint8_t *f = NULL, *ref;
        size_t size, rsize;
        uint64_t radded, added;
        tvol_make(&v, cs[k].kind, cs[k].d[0], cs[k].d[1], cs[k].d[2], cs[k].type, cs[k].bits, 7);
        v.major = cs[k].major;
        assert_int_equal(t_encode(&v, 2, &f, &size, NULL), 0);
        ref = malloc(size);
        memcpy(ref, f, size);
        rsize = size;
        assert_int_equal(t_residual(&v, cs[k].e, &ref, &rsize, &radded), 0);
        for (t = 1; t <= 4; t++) {
            uint8_t *g = malloc(size);
            size_t gs = size;
            memcpy(g, f, size);
            assert_int_equal(t_residual_mt(&v, cs[k].e, t, &g, &gs, &added), 0);
            assert_true(gs == rsize && added == radded);
            assert_memory_equal(g, ref, rsize);
            free(g);
        }
        free(ref);
        free(f);
        tvol_free(&v);
    }
}

/* dctvol_pool_decode with the residual layer: the same voxels as one decoder */
typedef struct pool_ctx {
    int32_t *v;
    const dctvol_info *in;
} pool_ctx;

static int pool_put(void *ctx, uint32_t mb, const dctvol_mb_info *mi, const void *vox)
{
    const pool_ctx *pc = (const pool_ctx *)ctx;
    uint32_t x, y, z;
    (void)mb;
    for (z = mi->own_lo[2]; z <= mi->own_hi[2]; z++)
        for (y = mi->own_lo[1]; y <= mi->own_hi[1]; y++)
            for (x = mi->own_lo[0]; x <= mi->own_hi[0]; x++)
                pc->v[((size_t)z * pc->in->dims[1] + y) * pc->in->dims[0] + x] =
                    t_mb_voxel(vox, pc->in->type, x - mi->origin[0], y - mi->origin[1], z - mi->origin[2]);
    return 0;
}

static void test_pool(void **state)
{
    static dctvol_decoder dec;
    tvol v;
    uint8_t *f = NULL;
    size_t size, n;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info in;
    dctvol_residual res;
    dctvol_pool *pool = NULL;
    pool_ctx pc;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 70, 40, 35, DCTVOL_I16, 14, 0);
    assert_int_equal(t_encode(&v, 2, &f, &size, NULL), 0);
    assert_int_equal(t_residual(&v, 0, &f, &size, NULL), 0);
    dctvol_source_memory(&src, &m, f, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&dec, &in), 0);
    assert_int_equal(dctvol_decoder_residual(&dec, &res), 0);
    assert_int_equal(dctvol_pool_new(&pool, &src, NULL, 3, NULL), 0);
    assert_int_equal(dctvol_pool_set_residual(pool, &res), 0);
    n = (size_t)70 * 40 * 35;
    pc.v = malloc(n * sizeof *pc.v);
    pc.in = &in;
    assert_int_equal(dctvol_pool_decode(pool, 0, in.mb_total, pool_put, &pc), 0);
    assert_memory_equal(pc.v, v.v, n * sizeof *pc.v); /* lossless: the volume itself */
    assert_int_equal(dctvol_pool_set_residual(pool, NULL), 0);
    assert_int_equal(dctvol_pool_decode(pool, 0, in.mb_total, pool_put, &pc), 0);
    assert_true(memcmp(pc.v, v.v, n * sizeof *pc.v) != 0); /* the lossy layer */
    dctvol_pool_free(pool);
    free(pc.v);
    free(f);
    tvol_free(&v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bound_extremes),
        cmocka_unit_test(test_full_range),
        cmocka_unit_test(test_rate_follows_bound),
        cmocka_unit_test(test_damage),
        cmocka_unit_test(test_section_checks),
        cmocka_unit_test(test_append_errors),
        cmocka_unit_test(test_append_mt),
        cmocka_unit_test(test_pool),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
