/*
 * test_codec.c - encoder and decoder round trips against an independent
 * double-precision reference codec, exactness on constant volumes, the
 * alphabet at the extremes of 16-bit data, random access and the bytes it
 * reads, transform-domain statistics, DC preview, workspace and callbacks.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "util.h"

/* ---- the reference: same partition, double DCT/IDCT, same steps -------- */

static int32_t clampi(int64_t v, int32_t lo, int32_t hi)
{
    return (int32_t)(v < lo ? lo : v > hi ? hi : v);
}

/* Reference reconstruction of every voxel from its owning macro-block:
 * double FDCT, quantization with the file's steps (eq. 8, halves away from
 * zero), dequantization rounded to integers as the format says, double IDCT,
 * rounding and clamping. Written from docs/FORMAT.md, not from lib/: the
 * partition of section 3 by the file's major (1: 29-voxel stride, 2: 32). */
static int32_t *reference_decode(const tvol *t, const dctvol_info *in)
{
    const uint32_t ov = in->format_major == 2 ? 0 : 3, stride = 32 - ov;
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    int32_t *out = (int32_t *)malloc(n * sizeof(int32_t));
    uint32_t L[3], nm[3], p[3];
    int32_t shift, vmin, vmax;
    unsigned a;
    for (a = 0; a < 3; a++) {
        L[a] = t->dims[a];
        nm[a] = L[a] <= 32 ? 1 : (L[a] - ov + stride - 1) / stride;
    }
    if (t->type == DCTVOL_I16) {
        shift = 0;
        vmin = -(1 << (t->bits - 1));
        vmax = (1 << (t->bits - 1)) - 1;
    } else {
        shift = 1 << (t->bits - 1);
        vmin = 0;
        vmax = (1 << t->bits) - 1;
    }
    for (p[2] = 0; p[2] < nm[2]; p[2]++)
        for (p[1] = 0; p[1] < nm[1]; p[1]++)
            for (p[0] = 0; p[0] < nm[0]; p[0]++) {
                uint32_t org[3], size[3], lo[3], hi[3], b[3];
                for (a = 0; a < 3; a++) {
                    uint32_t left;
                    org[a] = stride * p[a];
                    left = L[a] - org[a];
                    size[a] = left >= 32 ? 32 : (left + 7) / 8 * 8;
                    lo[a] = p[a] == 0 || !ov ? org[a] : org[a] + 1;
                    hi[a] = p[a] + 1 == nm[a] ? L[a] - 1 : org[a] + stride - (ov ? 0 : 1);
                }
                for (b[2] = 0; b[2] < size[2]; b[2] += 8)
                    for (b[1] = 0; b[1] < size[1]; b[1] += 8)
                        for (b[0] = 0; b[0] < size[0]; b[0] += 8) {
                            double x[512], f[512], r[512];
                            unsigned i, j, k;
                            for (k = 0; k < 8; k++)
                                for (j = 0; j < 8; j++)
                                    for (i = 0; i < 8; i++) {
                                        uint32_t gx = org[0] + b[0] + i, gy = org[1] + b[1] + j,
                                                 gz = org[2] + b[2] + k;
                                        gx = gx < L[0] ? gx : L[0] - 1;
                                        gy = gy < L[1] ? gy : L[1] - 1;
                                        gz = gz < L[2] ? gz : L[2] - 1;
                                        x[(k * 8 + j) * 8 + i] =
                                            t->v[((size_t)gz * L[1] + gy) * L[0] + gx] - shift;
                                    }
                            dctvol_fdct_double(x, f);
                            for (i = 0; i < 512; i++) {
                                unsigned c = i % 8 + i / 8 % 8 + i / 64;
                                double step = in->qstep[c] / 256.0, q, deq;
                                q = f[i] / step;
                                q = q < 0 ? ceil(q - 0.5) : floor(q + 0.5);
                                deq = fabs(q) * in->qstep[c];
                                deq = floor((deq + 128) / 256);
                                f[i] = q < 0 ? -deq : deq;
                            }
                            dctvol_idct_double(f, r);
                            for (k = 0; k < 8; k++)
                                for (j = 0; j < 8; j++)
                                    for (i = 0; i < 8; i++) {
                                        uint32_t gx = org[0] + b[0] + i, gy = org[1] + b[1] + j,
                                                 gz = org[2] + b[2] + k;
                                        double v = r[(k * 8 + j) * 8 + i];
                                        if (gx < lo[0] || gx > hi[0] || gy < lo[1] || gy > hi[1] ||
                                            gz < lo[2] || gz > hi[2])
                                            continue;
                                        out[((size_t)gz * L[1] + gy) * L[0] + gx] =
                                            clampi((int64_t)floor(v + 0.5), vmin - shift, vmax - shift) +
                                            shift;
                                    }
                        }
            }
    return out;
}

typedef struct cmp_result {
    uint32_t max_diff_ref;   /* decoded vs reference */
    size_t over1;            /* voxels differing from the reference by more than 1 */
    uint32_t max_err;        /* decoded vs original */
    double sum_sq, err_sq;
} cmp_result;

static void compare(const tvol *t, const int32_t *dec, const int32_t *ref, cmp_result *c)
{
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    memset(c, 0, sizeof *c);
    for (i = 0; i < n; i++) {
        int64_t d = (int64_t)dec[i] - ref[i], e = (int64_t)t->v[i] - dec[i];
        uint32_t ad = (uint32_t)(d < 0 ? -d : d), ae = (uint32_t)(e < 0 ? -e : e);
        if (ad > c->max_diff_ref)
            c->max_diff_ref = ad;
        if (ad > 1)
            c->over1++;
        if (ae > c->max_err)
            c->max_err = ae;
        c->sum_sq += (double)t->v[i] * t->v[i];
        c->err_sq += (double)e * e;
    }
}

/* Encode, decode, compare with the reference and with the encoder's stats. */
static void roundtrip(const tvol *t, double s, double min_snr)
{
    uint8_t *file;
    size_t size, n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    dctvol_enc_stats st;
    dctvol_info info;
    int32_t *dec, *ref;
    cmp_result c;
    int r = t_encode(t, s, &file, &size, &st);
    assert_int_equal(r, 0);
    assert_int_equal(st.file_size, size);
    r = t_decode_all(file, size, &dec, &info);
    assert_int_equal(r, 0);
    assert_int_equal(info.format_major, t->major ? t->major : 1);
    ref = reference_decode(t, &info);
    compare(t, dec, ref, &c);
    if (c.over1 > n / 10000 || c.max_diff_ref > 3)
        fprintf(stderr, "  %ux%ux%u type %u bits %u s %g: max |dec-ref| %u, %zu voxels > 1\n", t->dims[0],
                t->dims[1], t->dims[2], t->type, t->bits, s, c.max_diff_ref, c.over1);
    /* the fixed-point IDCT is within 1 of the double one; a coefficient
     * exactly at a rounding tie may go either way in rare voxels */
    assert_true(c.over1 <= n / 10000);
    /* the encoder measured what we measure */
    assert_int_equal(st.voxels, n);
    assert_int_equal(st.max_err, c.max_err);
    assert_true(fabs(st.err_sq - c.err_sq) <= 1e-9 * (1 + c.err_sq));
    assert_true(fabs(st.sum_sq - c.sum_sq) <= 1e-9 * (1 + c.sum_sq));
    if (c.err_sq > 0)
        assert_true(10 * log10(c.sum_sq / c.err_sq) >= min_snr);
    free(ref);
    free(dec);
    free(file);
}

static const uint32_t sizes[][3] = {
    {1, 1, 1}, {3, 3, 3}, {8, 1, 1}, {7, 9, 11}, {33, 65, 30}, {29, 29, 29}, {30, 30, 30},
    {32, 32, 32}, {61, 33, 62},
};

static void test_roundtrip_types_sizes(void **state)
{
    static const struct {
        unsigned type, bits;
    } types[] = {{DCTVOL_U8, 8}, {DCTVOL_U16, 12}, {DCTVOL_U16, 16}, {DCTVOL_I16, 16}, {DCTVOL_I16, 12}};
    size_t i, k;
    unsigned major;
    (void)state;
    for (major = 1; major <= 2; major++)
        for (k = 0; k < sizeof types / sizeof types[0]; k++)
            for (i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
                tvol t;
                tvol_make(&t, VOL_SMOOTH, sizes[i][0], sizes[i][1], sizes[i][2], types[k].type, types[k].bits, 0);
                t.major = major;
                roundtrip(&t, 1.0, 10.0);
                tvol_free(&t);
            }
}

static void test_roundtrip_kinds_scales(void **state)
{
    static const enum vol_kind kinds[] = {VOL_RAMP, VOL_CHECKER, VOL_IMPULSE, VOL_NOISE, VOL_PHANTOM, VOL_SMOOTH};
    static const double scales[] = {1.0 / 64, 0.5, 1, 2, 4, 8};
    size_t i, k;
    (void)state;
    for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++)
        for (i = 0; i < sizeof scales / sizeof scales[0]; i++) {
            tvol t;
            tvol_make(&t, kinds[k], 37, 35, 33, DCTVOL_U16, 12, 3);
            roundtrip(&t, scales[i], -100.0);
            t.major = 2;
            roundtrip(&t, scales[i], -100.0);
            tvol_free(&t);
        }
}

/* The phantom at s = 1 has the quality the paper reports for 12-bit CT. */
static void test_phantom_quality(void **state)
{
    tvol t;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 64, 64, 64, DCTVOL_U16, 12, 0);
    roundtrip(&t, 1.0, 25.0);
    tvol_free(&t);
}

/* A constant volume comes back exact while the DC step 16 s is small
 * enough: s <= 1.35 (test_constant_every_value; docs/ACCURACY.md). */
static void test_constant_exact(void **state)
{
    static const double scales[] = {1.0 / 64, 0.25, 1.0, 1.35};
    static const struct {
        unsigned type, bits;
        int32_t v;
    } cases[] = {{DCTVOL_U8, 8, 0},       {DCTVOL_U8, 8, 255},      {DCTVOL_U8, 8, 77},
                 {DCTVOL_U16, 16, 65535}, {DCTVOL_U16, 16, 0},      {DCTVOL_U16, 12, 4095},
                 {DCTVOL_I16, 16, -32768}, {DCTVOL_I16, 16, 32767}, {DCTVOL_U8, 1, 1}};
    size_t i, k, j;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++)
        for (i = 0; i < sizeof scales / sizeof scales[0]; i++)
            for (j = 0; j < sizeof sizes / sizeof sizes[0]; j += 2) {
                tvol t;
                uint8_t *file;
                size_t size, n, q;
                dctvol_info info;
                int32_t *dec;
                double s = scales[i];
                tvol_make(&t, VOL_CONST, sizes[j][0], sizes[j][1], sizes[j][2], cases[k].type, cases[k].bits,
                          cases[k].v);
                /* the bound is on the absolute DC step 16 s 2^(qbits - 12):
                 * sizes 0, 4, 8 with Table I's absolute steps, sizes 2, 6 with
                 * steps for the bits used and s scaled to the same step */
                if (j % 4 == 0)
                    t.qbits = 12;
                else
                    s = ldexp(s, 12 - (int)t.bits);
                if (s < DCTVOL_SCALE_MIN || s > DCTVOL_SCALE_MAX)
                    s = scales[i], t.qbits = 12;
                assert_int_equal(t_encode(&t, s, &file, &size, NULL), 0);
                assert_int_equal(t_decode_all(file, size, &dec, &info), 0);
                n = (size_t)t.dims[0] * t.dims[1] * t.dims[2];
                for (q = 0; q < n; q++)
                    assert_int_equal(dec[q], cases[k].v);
                free(dec);
                free(file);
                tvol_free(&t);
            }
}

/*
 * Constant blocks, every value of a type: one 32^3 macro-block of 64 blocks
 * of 8^3, block b constant at value lo + (base + b) * stride. Returns how
 * many values came back changed at scale s with Table I's absolute steps
 * (qbits 12); *worst is one of them.
 */
static unsigned constant_blocks_off(unsigned type, unsigned bits, double s, int32_t stride, int32_t *worst)
{
    const int32_t lo = type == DCTVOL_I16 ? -(1 << (bits - 1)) : 0;
    const int64_t nvals = ((int64_t)1 << bits) / stride;
    unsigned off = 0;
    int64_t base;
    for (base = 0; base < nvals; base += 64) {
        tvol t;
        uint8_t *file;
        size_t size, x, y, z, u;
        dctvol_info info;
        int32_t *dec;
        tvol_make(&t, VOL_CONST, 32, 32, 32, type, bits, lo);
        t.qbits = 12;
        for (z = 0; z < 32; z++)
            for (y = 0; y < 32; y++)
                for (x = 0; x < 32; x++) {
                    int64_t b = base + (int64_t)((z / 8 * 4 + y / 8) * 4 + x / 8);
                    t.v[(z * 32 + y) * 32 + x] = (int32_t)(lo + (b < nvals ? b : nvals - 1) * stride);
                }
        assert_int_equal(t_encode(&t, s, &file, &size, NULL), 0);
        assert_int_equal(t_decode_all(file, size, &dec, &info), 0);
        for (x = 0; x < 64; x++) {
            /* one voxel per block, then the whole block */
            const size_t i0 = ((x / 16 * 8) * 32 + (x / 4 % 4) * 8) * 32 + (x % 4) * 8;
            int bad = 0;
            for (z = 0; z < 8 && !bad; z++)
                for (y = 0; y < 8 && !bad; y++)
                    for (u = 0; u < 8; u++)
                        if (dec[i0 + (z * 32 + y) * 32 + u] != t.v[i0 + (z * 32 + y) * 32 + u]) {
                            bad = 1;
                            break;
                        }
            if (bad) {
                off++;
                *worst = t.v[i0];
            }
        }
        free(dec);
        free(file);
        tvol_free(&t);
    }
    return off;
}

/* Every value of 8-, 12- and 16-bit data comes back exact from a constant
 * block for s 2^(qbits - 12) <= 1.35 (docs/ACCURACY.md); 1.40, inside the
 * naive bound s < 1.41, changes some 12-bit values. */
static void test_constant_every_value(void **state)
{
    static const struct {
        unsigned type, bits;
    } cases[] = {{DCTVOL_U8, 8}, {DCTVOL_U16, 12}, {DCTVOL_U16, 16}, {DCTVOL_I16, 16}, {DCTVOL_I16, 12}};
    size_t k;
    int32_t w = 0;
    unsigned n;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        n = constant_blocks_off(cases[k].type, cases[k].bits, 1.35, 1, &w);
        if (n)
            print_message("type %u, %u bits, s = 1.35: %u values changed (e.g. %d)\n", cases[k].type, cases[k].bits,
                          n, w);
        assert_int_equal(n, 0);
    }
    /* where each depth first changes (docs/ACCURACY.md quotes these lines) */
    assert_int_equal(constant_blocks_off(DCTVOL_U16, 16, 1.3525, 1, &w), 0);
    n = constant_blocks_off(DCTVOL_U16, 16, 1.355, 1, &w);
    print_message("16-bit constant blocks at s = 1.355: %u of 65536 values changed\n", n);
    assert_true(n > 0);
    n = constant_blocks_off(DCTVOL_U16, 12, 1.3625, 1, &w);
    print_message("12-bit constant blocks at s = 1.3625: %u of 4096 values changed\n", n);
    assert_true(n > 0);
    n = constant_blocks_off(DCTVOL_U8, 8, 1.3825, 1, &w);
    print_message("8-bit constant blocks at s = 1.3825: %u of 256 values changed\n", n);
    assert_true(n > 0);
    n = constant_blocks_off(DCTVOL_U16, 12, 1.40, 1, &w);
    print_message("12-bit constant blocks at s = 1.40: %u of 4096 values changed (e.g. %d)\n", n, w);
    assert_true(n > 0);
}

/* Worst cases for the alphabet: full-range 16-bit extremes side by side. */
static void test_extreme_alphabet(void **state)
{
    static const struct {
        unsigned type;
        int64_t cell;
    } cases[] = {{DCTVOL_U16, 1}, {DCTVOL_U16, 8}, {DCTVOL_I16, 1}, {DCTVOL_I16, 8}, {DCTVOL_U16, 3}};
    size_t k;
    unsigned max_dc = 0, max_ac = 0;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        static const double scales[] = {1.0 / 64, 1.0};
        size_t i;
        for (i = 0; i < 2; i++) {
            tvol t;
            uint8_t *file;
            size_t size;
            dctvol_enc_stats st;
            tvol_make(&t, VOL_CHECKER, 40, 36, 34, cases[k].type, 16, cases[k].cell);
            t.qbits = 12; /* the finest steps 16-bit data may have: the largest symbols */
            assert_int_equal(t_encode(&t, scales[i], &file, &size, &st), 0);
            if (st.max_dc_size > max_dc)
                max_dc = st.max_dc_size;
            if (st.max_ac_size > max_ac)
                max_ac = st.max_ac_size;
            free(file);
            roundtrip(&t, scales[i], -100.0);
            tvol_free(&t);
        }
    }
    fprintf(stderr, "  largest sizes: DC difference %u bits, AC %u bits\n", max_dc, max_ac);
    assert_true(max_dc >= 20); /* JPEG's 4-bit size field would not do */
    assert_true(max_ac >= 16);
    assert_true(max_dc <= DCTVOL_MAX_SIZE && max_ac <= DCTVOL_MAX_SIZE);
}

/* ---- random access ----------------------------------------------------------- */

static void random_access(unsigned major)
{
    static dctvol_decoder dec;
    tvol t;
    uint8_t *file, *bufs;
    size_t size;
    dctvol_source src;
    t_source ts;
    dctvol_info info;
    uint32_t mb, *order, k;
    uint64_t rs = 99;
    tvol_make(&t, VOL_PHANTOM, 70, 40, 67, DCTVOL_U16, 12, 0);
    t.major = major;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    t_source_init(&ts, &src, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    dctvol_decoder_info(&dec, &info);
    assert_int_equal(info.mb_total, 3 * 2 * 3);
    bufs = (uint8_t *)malloc((size_t)info.mb_total * DCTVOL_MB_VOXELS * 2);
    memset(bufs, 0, (size_t)info.mb_total * DCTVOL_MB_VOXELS * 2);
    for (mb = 0; mb < info.mb_total; mb++)
        assert_int_equal(dctvol_decode_mb(&dec, mb, bufs + (size_t)mb * DCTVOL_MB_VOXELS * 2, DCTVOL_MB_VOXELS * 2),
                         0);
    order = (uint32_t *)malloc(info.mb_total * sizeof *order);
    for (k = 0; k < info.mb_total; k++)
        order[k] = k;
    for (k = info.mb_total - 1; k > 0; k--) {
        uint32_t j = (uint32_t)(t_rand(&rs) % (k + 1)), tmp = order[k];
        order[k] = order[j];
        order[j] = tmp;
    }
    for (k = 0; k < info.mb_total; k++) {
        static uint16_t one[DCTVOL_MB_VOXELS];
        dctvol_mb_info mi;
        uint64_t got = 0;
        unsigned c;
        mb = order[k];
        memset(one, 0, sizeof one);
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        ts.nlog = 0;
        ts.bytes = 0;
        assert_int_equal(dctvol_decode_mb(&dec, mb, one, sizeof one), 0);
        assert_memory_equal(one, bufs + (size_t)mb * DCTVOL_MB_VOXELS * 2, sizeof one);
        /* what was read: its index entry, its DC segment, its AC segment */
        assert_true(ts.nlog >= 3);
        assert_int_equal(ts.log_off[0], info.index_offset + (uint64_t)mb * 48);
        assert_int_equal(ts.log_len[0], 48);
        assert_int_equal(ts.log_off[1], mi.dc_offset);
        assert_int_equal(ts.log_len[1], mi.dc_size);
        for (c = 2; c < ts.nlog; c++) {
            assert_int_equal(ts.log_off[c], mi.ac_offset + got);
            got += ts.log_len[c];
        }
        assert_int_equal(got, mi.ac_size);
        assert_int_equal(ts.bytes, 48 + mi.dc_size + mi.ac_size);
    }
    free(order);
    free(bufs);
    free(file);
    tvol_free(&t);
}

static void test_random_access(void **state)
{
    (void)state;
    random_access(1);
    random_access(2); /* 3 x 2 x 3 as well: 70, 40, 67 on a 32 stride */
}

/* The decoded volume as bytes (dctvol_decoded_read): equal to the whole
 * decode (each voxel from its owner, t_decode_all / t_decode_exact) as
 * little-endian bytes, at random offsets and lengths (odd ones splitting
 * 16-bit voxels), with one slot, two, and plenty; both formats, the lossy
 * and the exact layer; errors. */
static void decoded_case(const tvol *t, int exact, uint32_t slots, uint64_t *rs)
{
    static dctvol_decoder dec;
    dctvol_decoded d;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_residual res;
    dctvol_info in;
    uint8_t *file, *want, *got, *mem;
    void *raw;
    size_t size, n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    const size_t bpv = t->type == DCTVOL_U8 ? 1 : 2;
    int32_t *v;
    unsigned k;
    assert_int_equal(t_encode(t, 2.0, &file, &size, NULL), 0);
    if (exact)
        assert_int_equal(t_residual(t, exact == 2 ? 3 : 0, &file, &size, NULL), 0);
    assert_int_equal(exact ? t_decode_exact(file, size, &v, &in) : t_decode_all(file, size, &v, &in), 0);
    want = (uint8_t *)malloc(n * bpv);
    got = (uint8_t *)malloc(n * bpv + 1);
    t_le_bytes(v, n, t->type, want);
    dctvol_source_memory(&src, &m, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_residual(&dec, &res), 0);
    assert_int_equal(res.present, exact != 0);
    raw = malloc((size_t)slots * DCTVOL_DECODED_SLOT + 16);
    mem = (uint8_t *)(((uintptr_t)raw + 15u) & ~(uintptr_t)15u);
    assert_int_equal(dctvol_decoded_init(&d, &dec, exact ? &res : NULL, mem, (size_t)slots * DCTVOL_DECODED_SLOT), 0);
    /* all of it in one read, then row by row, then at random */
    memset(got, 0xa5, n * bpv);
    assert_int_equal(dctvol_decoded_read(&d, 0, got, n * bpv), 0);
    assert_memory_equal(got, want, n * bpv);
    memset(got, 0xa5, n * bpv);
    for (i = 0; i < n / t->dims[0]; i++)
        assert_int_equal(dctvol_decoded_read(&d, i * t->dims[0] * bpv, got + i * t->dims[0] * bpv, t->dims[0] * bpv), 0);
    assert_memory_equal(got, want, n * bpv);
    for (k = 0; k < 200; k++) {
        const uint64_t off = t_rand(rs) % (n * bpv), len = t_rand(rs) % (n * bpv - off + 1) % 700;
        got[len] = 0x5a;
        assert_int_equal(dctvol_decoded_read(&d, off, got, (size_t)len), 0);
        assert_memory_equal(got, want + off, (size_t)len);
        assert_int_equal(got[len], 0x5a); /* nothing written past len */
    }
    assert_true(d.misses >= in.mb_total);
    /* past the end */
    assert_int_equal(dctvol_decoded_read(&d, n * bpv, got, 0), 0);
    assert_int_equal(dctvol_decoded_read(&d, n * bpv - 1, got, 2), DCTVOL_E_EOF);
    assert_int_equal(dctvol_decoded_read(&d, UINT64_MAX, got, 1), DCTVOL_E_EOF);
    assert_int_equal(dctvol_decoded_read(NULL, 0, got, 1), DCTVOL_E_ARG);
    free(raw);
    free(got);
    free(want);
    free(v);
    free(file);
}

static void test_decoded_source(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        unsigned type, bits, major;
        int exact;
    } cs[] = {{VOL_PHANTOM, {70, 40, 67}, DCTVOL_U16, 12, 2, 0}, {VOL_NOISE, {33, 9, 35}, DCTVOL_U8, 8, 2, 1},
              {VOL_SMOOTH, {61, 33, 30}, DCTVOL_I16, 16, 1, 0}, {VOL_CHECKER, {40, 65, 3}, DCTVOL_U16, 16, 2, 2},
              {VOL_PHANTOM, {64, 64, 64}, DCTVOL_U8, 8, 1, 1}, {VOL_RAMP, {1, 1, 1}, DCTVOL_I16, 12, 2, 0}};
    static const uint32_t slots[] = {1, 2, 40};
    uint64_t rs = 4242;
    unsigned k, j;
    (void)state;
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++)
        for (j = 0; j < 3; j++) {
            tvol t;
            tvol_make(&t, cs[k].kind, cs[k].d[0], cs[k].d[1], cs[k].d[2], cs[k].type, cs[k].bits, 5);
            t.major = cs[k].major;
            decoded_case(&t, cs[k].exact, slots[j], &rs);
            tvol_free(&t);
        }
    {
        /* bad set-up; a damaged macro-block fails its reads and no other */
        static dctvol_decoder dec, closed;
        static uint8_t mem[2 * DCTVOL_DECODED_SLOT + 16];
        uint8_t *al = (uint8_t *)(((uintptr_t)mem + 15u) & ~(uintptr_t)15u), *file, buf[64];
        dctvol_decoded d;
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_mb_info mi;
        size_t size;
        tvol t;
        tvol_make(&t, VOL_PHANTOM, 64, 40, 8, DCTVOL_U8, 8, 0);
        t.major = 2;
        assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
        dctvol_source_memory(&src, &m, file, size);
        assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
        assert_int_equal(dctvol_decoded_init(&d, &dec, NULL, al + 1, DCTVOL_DECODED_SLOT), DCTVOL_E_ARG);
        assert_int_equal(dctvol_decoded_init(&d, &dec, NULL, al, DCTVOL_DECODED_SLOT - 1), DCTVOL_E_NOMEM);
        assert_int_equal(dctvol_decoded_init(&d, &closed, NULL, al, DCTVOL_DECODED_SLOT), DCTVOL_E_STATE);
        assert_int_equal(dctvol_decoded_init(NULL, &dec, NULL, al, DCTVOL_DECODED_SLOT), DCTVOL_E_ARG);
        {
            /* the renderers' slots: 4 x the widest grid axis + 8, capped */
            dctvol_info in;
            assert_int_equal(dctvol_decoder_info(&dec, &in), 0);
            assert_int_equal(dctvol_decoded_slots(&in), 4 * 2 + 8); /* 64 x 40 x 8: 2 x 2 x 1 */
            in.mb_count[2] = 253;
            assert_int_equal(dctvol_decoded_slots(&in), 4 * 253 + 8);
            in.mb_count[1] = 254;
            assert_int_equal(dctvol_decoded_slots(&in), DCTVOL_DECODED_SLOTS_MAX);
            in.mb_count[0] = UINT32_MAX;
            assert_int_equal(dctvol_decoded_slots(&in), DCTVOL_DECODED_SLOTS_MAX);
            assert_int_equal(dctvol_decoded_slots(NULL), 0);
        }
        assert_int_equal(dctvol_mb_info_get(&dec, 1, &mi), 0); /* x 32..63 of the first row */
        file[mi.ac_offset] ^= 0x40;
        assert_int_equal(dctvol_decoded_init(&d, &dec, NULL, al, 2 * DCTVOL_DECODED_SLOT), 0);
        assert_int_equal(dctvol_decoded_read(&d, 0, buf, 32), 0);
        assert_int_equal(dctvol_decoded_read(&d, 32, buf, 32), DCTVOL_E_CRC);
        assert_int_equal(dctvol_decoded_read(&d, 32, buf, 32), DCTVOL_E_CRC); /* again, not a stale slot */
        assert_int_equal(dctvol_decoded_read(&d, 64 * 39, buf, 32), 0);
        free(file);
        tvol_free(&t);
    }
}

/* ---- statistics in the transform domain ---------------------------------------- */

static void test_block_stats(void **state)
{
    static dctvol_decoder dec;
    static const enum vol_kind kinds[] = {VOL_PHANTOM, VOL_NOISE, VOL_CHECKER, VOL_SMOOTH};
    size_t kk;
    (void)state;
    for (kk = 0; kk < sizeof kinds / sizeof kinds[0]; kk++) {
        tvol t;
        uint8_t *file;
        size_t size;
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_info info;
        uint32_t mb;
        unsigned dc_only = 0, total = 0;
        double max_mean_err = 0, max_sd_err = 0;
        tvol_make(&t, kinds[kk], 45, 38, 36, kk == 2 ? DCTVOL_I16 : DCTVOL_U16, kk == 2 ? 16 : 12, 4);
        assert_int_equal(t_encode(&t, kk == 3 ? 4.0 : 1.0, &file, &size, NULL), 0);
        dctvol_source_memory(&src, &m, file, size);
        assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
        dctvol_decoder_info(&dec, &info);
        for (mb = 0; mb < info.mb_total; mb++) {
            static uint16_t buf[DCTVOL_MB_VOXELS];
            dctvol_block_stats st[64];
            dctvol_mb_info mi;
            unsigned b = 0, bx, by, bz;
            assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
            assert_int_equal(dctvol_mb_block_stats(&dec, mb, st, 64), 0);
            assert_int_equal(dctvol_decode_mb(&dec, mb, buf, sizeof buf), 0);
            for (bz = 0; bz < mi.size[2] / 8; bz++)
                for (by = 0; by < mi.size[1] / 8; by++)
                    for (bx = 0; bx < mi.size[0] / 8; bx++, b++) {
                        double sum = 0, sum2 = 0, mean, sd;
                        int32_t lo = INT32_MAX, hi = INT32_MIN;
                        unsigned x, y, z;
                        for (z = 0; z < 8; z++)
                            for (y = 0; y < 8; y++)
                                for (x = 0; x < 8; x++) {
                                    int32_t v = t_mb_voxel(buf, info.type, 8 * bx + x, 8 * by + y, 8 * bz + z);
                                    sum += v;
                                    sum2 += (double)v * v;
                                    lo = v < lo ? v : lo;
                                    hi = v > hi ? v : hi;
                                }
                        mean = sum / 512;
                        sd = sqrt(fmax(0, sum2 / 512 - mean * mean));
                        /* rigorous range */
                        assert_true(st[b].lo <= lo);
                        assert_true(st[b].hi >= hi);
                        assert_true(lo >= mi.vmin && hi <= mi.vmax);
                        /* mean and sd of the decoded voxels: rounding moves
                         * them by at most about a level; clamping (ringing
                         * past the value range) by more, so such blocks are
                         * left out */
                        if (lo > info.vmin && hi < info.vmax && fabs(st[b].mean_q8 / 256.0 - mean) > max_mean_err)
                            max_mean_err = fabs(st[b].mean_q8 / 256.0 - mean);
                        if (lo > info.vmin && hi < info.vmax && fabs(st[b].sd_q8 / 256.0 - sd) > max_sd_err)
                            max_sd_err = fabs(st[b].sd_q8 / 256.0 - sd);
                        if (st[b].last_nz == 0) {
                            dc_only++;
                            assert_int_equal(lo, hi);
                            assert_true(st[b].hi - st[b].lo <= 4);
                            assert_int_equal(st[b].sd_q8, 0);
                        }
                        total++;
                    }
        }
        fprintf(stderr, "  kind %u: %u/%u DC-only blocks, max |mean err| %.3f, max |sd err| %.3f\n",
                (unsigned)kinds[kk], dc_only, total, max_mean_err, max_sd_err);
        if (kinds[kk] != VOL_CHECKER) {
            assert_true(max_mean_err <= 1.0);
            assert_true(max_sd_err <= 1.0);
        }
        free(file);
        tvol_free(&t);
    }
}

static void dc_preview(unsigned major)
{
    static dctvol_decoder dec;
    static uint16_t buf[DCTVOL_MB_VOXELS];
    tvol t;
    uint8_t *file;
    size_t size;
    dctvol_source src;
    t_source ts;
    dctvol_info info;
    int32_t *pv;
    uint32_t pd[3], u, v, w;
    tvol_make(&t, VOL_PHANTOM, 75, 41, 62, DCTVOL_U16, 12, 0);
    t.major = major;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    t_source_init(&ts, &src, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    dctvol_decoder_info(&dec, &info);
    pd[0] = (info.dims[0] + 7) / 8;
    pd[1] = (info.dims[1] + 7) / 8;
    pd[2] = (info.dims[2] + 7) / 8;
    pv = (int32_t *)malloc((size_t)pd[0] * pd[1] * pd[2] * sizeof *pv);
    ts.bytes = 0;
    assert_int_equal(dctvol_decode_dc_preview(&dec, pv, (size_t)pd[0] * pd[1] * pd[2]), 0);
    /* it read the index and the DC section, nothing of the AC sections */
    assert_true(ts.bytes <= info.mb_total * 48u + info.dc_size);
    assert_int_equal(dctvol_decode_dc_preview(&dec, pv, 1), DCTVOL_E_ARG);
    for (w = 0; w < pd[2]; w++)
        for (v = 0; v < pd[1]; v++)
            for (u = 0; u < pd[0]; u++) {
                uint32_t g[3], mbp[3], r[3], a, x, y, z;
                double sum = 0;
                int clamped = 0;
                g[0] = 8 * u + 4 < info.dims[0] ? 8 * u + 4 : info.dims[0] - 1;
                g[1] = 8 * v + 4 < info.dims[1] ? 8 * v + 4 : info.dims[1] - 1;
                g[2] = 8 * w + 4 < info.dims[2] ? 8 * w + 4 : info.dims[2] - 1;
                for (a = 0; a < 3; a++)
                    dctvol_part_owner(info.dims[a], g[a], dctvol_info_overlap(&info), &mbp[a], &r[a]);
                assert_int_equal(dctvol_decode_mb(&dec, dctvol_mb_index(&dec, mbp[0], mbp[1], mbp[2]), buf, sizeof buf),
                                 0);
                for (z = 0; z < 8; z++)
                    for (y = 0; y < 8; y++)
                        for (x = 0; x < 8; x++) {
                            uint16_t vv = buf[((r[2] / 8 * 8 + z) * 32 + r[1] / 8 * 8 + y) * 32 + r[0] / 8 * 8 + x];
                            sum += vv;
                            clamped |= vv == info.vmin || vv == info.vmax;
                        }
                if (!clamped) /* see test_block_stats */
                    assert_true(fabs(pv[((size_t)w * pd[1] + v) * pd[0] + u] - sum / 512) <= 1.0);
            }
    free(pv);
    free(file);
    tvol_free(&t);
}

static void test_dc_preview(void **state)
{
    (void)state;
    dc_preview(1);
    dc_preview(2);
}

/* ---- encoder interface ----------------------------------------------------------- */

typedef struct prog {
    double last;
    unsigned calls;
    unsigned cancel_at;
} prog;

static int on_progress(void *ctx, double f)
{
    prog *p = (prog *)ctx;
    assert_true(f >= p->last - 1e-12 && f <= 1.0 + 1e-12);
    p->last = f;
    p->calls++;
    return p->cancel_at && p->calls >= p->cancel_at;
}

static void test_workspace_progress(void **state)
{
    tvol t;
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_writer w;
    dctvol_mem_volume mv;
    uint8_t *file, *ws;
    size_t size, need, need_tall;
    uint16_t *vox;
    size_t n, i;
    prog pr;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 50, 47, 61, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, 2.0, &file, &size, NULL), 0);
    n = (size_t)50 * 47 * 61;
    vox = (uint16_t *)malloc(n * 2);
    for (i = 0; i < n; i++)
        vox[i] = (uint16_t)t.v[i];
    memset(&p, 0, sizeof p);
    p.dims[0] = 50;
    p.dims[1] = 47;
    p.dims[2] = 61;
    p.type = DCTVOL_U16;
    p.bits = 12;
    p.scale = 2.0;
    need = dctvol_encoder_workspace_size(&p);
    p.dims[2] = 6100;
    need_tall = dctvol_encoder_workspace_size(&p);
    p.dims[2] = 61;
    assert_true(need > 0);
    assert_int_equal(need, need_tall); /* memory does not grow with Z */
    ws = (uint8_t *)malloc(need);
    mv.voxels = vox;
    memcpy(mv.dims, p.dims, sizeof mv.dims);
    mv.type = DCTVOL_U16;
    w.capacity = size + 100;
    w.data = (uint8_t *)malloc(w.capacity);
    w.size = 0;
    memset(&io, 0, sizeof io);
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.workspace = ws;
    io.workspace_size = need;
    memset(&pr, 0, sizeof pr);
    io.progress = on_progress;
    io.progress_ctx = &pr;
    assert_int_equal(dctvol_encode(&p, &io, NULL), 0);
    assert_int_equal(w.size, size);
    assert_memory_equal(w.data, file, size); /* same bytes as with the allocator */
    assert_true(pr.calls >= 3);
    assert_true(fabs(pr.last - 1.0) < 1e-9);
    /* too small a workspace, too small an output, cancel */
    io.workspace_size = need - 1;
    assert_int_equal(dctvol_encode(&p, &io, NULL), DCTVOL_E_NOMEM);
    io.workspace_size = need;
    w.capacity = size / 2;
    pr.last = 0;
    assert_int_equal(dctvol_encode(&p, &io, NULL), DCTVOL_E_NOSPACE);
    w.capacity = size + 100;
    memset(&pr, 0, sizeof pr);
    pr.cancel_at = 2;
    assert_int_equal(dctvol_encode(&p, &io, NULL), DCTVOL_E_CANCELED);
    /* measure only: same statistics, nothing written */
    {
        dctvol_enc_stats a, b;
        io.progress = NULL;
        assert_int_equal(dctvol_encode(&p, &io, &a), 0);
        io.write = NULL;
        assert_int_equal(dctvol_encode(&p, &io, &b), 0);
        assert_int_equal(a.file_size, b.file_size);
        assert_true(a.err_sq == b.err_sq && a.max_err == b.max_err);
    }
    free(w.data);
    free(ws);
    free(vox);
    free(file);
    tvol_free(&t);
}

static void test_params_rejected(void **state)
{
    tvol t;
    uint8_t *file;
    size_t size;
    (void)state;
    tvol_make(&t, VOL_RAMP, 10, 10, 10, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, DCTVOL_SCALE_MIN / 2, &file, &size, NULL), DCTVOL_E_SCALE);
    assert_int_equal(t_encode(&t, DCTVOL_SCALE_MAX * 2, &file, &size, NULL), DCTVOL_E_SCALE);
    t.v[5] = 4096; /* past 12 bits */
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_VOXEL);
    tvol_free(&t);
    tvol_make(&t, VOL_RAMP, 10, 10, 10, DCTVOL_I16, 12, 0);
    t.v[7] = -2049;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_VOXEL);
    t.dims[0] = 0;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_DIMS);
    t.dims[0] = DCTVOL_MAX_DIM + 1;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_DIMS);
    t.dims[0] = 10;
    t.bits = 17;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_ARG);
    t.bits = 12;
    t.v[7] = 0;
    t.qbits = 17;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_SCALE);
    t.qbits = 7; /* more than 4 below the bits used */
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), DCTVOL_E_SCALE);
    t.qbits = 8;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    free(file);
    tvol_free(&t);
}

/* Steps follow the bit depth (qbits = 0): 8-bit data and the same data
 * times 16 as 12-bit data quantize to the same coefficients, so the coded
 * sections have the same sizes and the stored steps differ by 16 exactly;
 * with qbits = 12 the 8-bit file keeps Table I's absolute steps. */
static void test_steps_follow_depth(void **state)
{
    static const unsigned types[] = {DCTVOL_U8, DCTVOL_I16};
    unsigned k;
    (void)state;
    for (k = 0; k < 2; k++) {
        tvol a, b;
        uint8_t *fa, *fb, *fc;
        size_t sa, sb, sc, i;
        dctvol_enc_stats ta, tb, tc;
        dctvol_info ia, ib, ic;
        int32_t *da, *db, *dc;
        unsigned c;
        tvol_make(&a, VOL_PHANTOM, 45, 37, 33, types[k], 8, 0);
        tvol_make(&b, VOL_PHANTOM, 45, 37, 33, types[k] == DCTVOL_U8 ? DCTVOL_U16 : DCTVOL_I16, 12, 0);
        for (i = 0; i < (size_t)45 * 37 * 33; i++)
            b.v[i] = a.v[i] * 16;
        assert_int_equal(t_encode(&a, 1.0, &fa, &sa, &ta), 0);
        assert_int_equal(t_encode(&b, 1.0, &fb, &sb, &tb), 0);
        a.qbits = 12;
        assert_int_equal(t_encode(&a, 1.0, &fc, &sc, &tc), 0);
        assert_int_equal(ta.dc_bytes, tb.dc_bytes);
        assert_int_equal(ta.ac_bytes, tb.ac_bytes);
        assert_int_equal(ta.zero_ac_blocks, tb.zero_ac_blocks);
        assert_true(tc.ac_bytes < ta.ac_bytes / 2);
        assert_int_equal(t_decode_all(fa, sa, &da, &ia), 0);
        assert_int_equal(t_decode_all(fb, sb, &db, &ib), 0);
        assert_int_equal(t_decode_all(fc, sc, &dc, &ic), 0);
        for (c = 0; c < DCTVOL_QPLANES; c++) {
            assert_int_equal((uint64_t)ia.qstep[c] * 16, ib.qstep[c]); /* Table I / 16 is exact in 1/256 */
            assert_int_equal(ic.qstep[c], ib.qstep[c]);
            assert_int_equal(ib.qstep[c], dctvol_qtable[c] * DCTVOL_QSTEP_ONE);
        }
        free(da);
        free(db);
        free(dc);
        free(fa);
        free(fb);
        free(fc);
        tvol_free(&a);
        tvol_free(&b);
    }
}

static void test_determinism_and_info(void **state)
{
    static dctvol_decoder dec;
    tvol t;
    uint8_t *a, *b;
    size_t sa, sb;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    unsigned c;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 40, 30, 20, DCTVOL_U8, 8, 0);
    assert_int_equal(t_encode(&t, 0.5, &a, &sa, NULL), 0);
    assert_int_equal(t_encode(&t, 0.5, &b, &sb, NULL), 0);
    assert_int_equal(sa, sb);
    assert_memory_equal(a, b, sa);
    dctvol_source_memory(&src, &m, a, sa);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&dec, &info), 0);
    assert_int_equal(info.dims[0], 40);
    assert_int_equal(info.dims[2], 20);
    assert_int_equal(info.type, DCTVOL_U8);
    assert_int_equal(info.bits, 8);
    assert_int_equal(info.level_shift, 128);
    assert_true(info.scale == 0.5);
    assert_true(info.spacing[0] == 1.0f && info.spacing[2] == 1.0f);
    for (c = 0; c < DCTVOL_QPLANES; c++) /* s 2^(8 - 12) Table I in 1/256 */
        assert_int_equal(info.qstep[c], dctvol_qtable[c] * 8u);
    assert_int_equal(info.file_size, sa);
    free(a);
    free(b);
    tvol_free(&t);
}

/* The fast IDCT: close to the accurate one, and no claim on block ranges. */
static void test_fast_idct(void **state)
{
    static dctvol_decoder dec;
    static uint16_t a[DCTVOL_MB_VOXELS], b[DCTVOL_MB_VOXELS];
    tvol t;
    uint8_t *file;
    size_t size, i;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_block_stats st[64];
    uint32_t mb;
    int maxd = 0;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 64, 64, 40, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    dctvol_source_memory(&src, &m, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    dctvol_decoder_info(&dec, &info);
    assert_int_equal(dctvol_decoder_set_idct(&dec, 7), DCTVOL_E_ARG);
    for (mb = 0; mb < info.mb_total; mb++) {
        assert_int_equal(dctvol_decoder_set_idct(&dec, DCTVOL_IDCT_ACCURATE), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, a, sizeof a), 0);
        assert_int_equal(dctvol_decoder_set_idct(&dec, DCTVOL_IDCT_FAST), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, b, sizeof b), 0);
        for (i = 0; i < DCTVOL_MB_VOXELS; i++) {
            int d = abs((int)a[i] - (int)b[i]);
            maxd = d > maxd ? d : maxd;
        }
        assert_int_equal(dctvol_mb_block_stats(&dec, mb, st, 64), 0);
        assert_int_equal(st[0].lo, info.vmin);
        assert_int_equal(st[0].hi, info.vmax);
    }
    fprintf(stderr, "  fast vs accurate IDCT on the 12-bit phantom: max |difference| %d\n", maxd);
    assert_true(maxd <= 4);
    free(file);
    tvol_free(&t);
}

/* Per-block decisions: IDCT, mean fill, untouched. */
static unsigned decide_by_index(void *ctx, unsigned b, const dctvol_block_stats *st)
{
    dctvol_block_stats *seen = (dctvol_block_stats *)ctx;
    seen[b] = *st;
    return b % 3;
}

static void test_decode_mb_ex(void **state)
{
    static dctvol_decoder dec;
    static uint16_t full[DCTVOL_MB_VOXELS], ex[DCTVOL_MB_VOXELS];
    dctvol_block_stats seen[64], ref[64];
    tvol t;
    uint8_t *file;
    size_t size;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    uint32_t mb;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 70, 40, 35, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    dctvol_source_memory(&src, &m, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    dctvol_decoder_info(&dec, &info);
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        unsigned b = 0, bx, by, bz, x, y, z;
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, full, sizeof full), 0);
        assert_int_equal(dctvol_mb_block_stats(&dec, mb, ref, 64), 0);
        memset(ex, 0xA5, sizeof ex);
        assert_int_equal(dctvol_decode_mb_ex(&dec, mb, ex, sizeof ex, decide_by_index, seen), 0);
        for (bz = 0; bz < mi.size[2] / 8; bz++)
            for (by = 0; by < mi.size[1] / 8; by++)
                for (bx = 0; bx < mi.size[0] / 8; bx++, b++) {
                    long mean = lround(ref[b].mean_q8 / 256.0);
                    assert_memory_equal(&seen[b], &ref[b], sizeof ref[b]);
                    mean = mean < info.vmin ? info.vmin : mean > info.vmax ? info.vmax : mean;
                    for (z = 0; z < 8; z++)
                        for (y = 0; y < 8; y++)
                            for (x = 0; x < 8; x++) {
                                size_t i = ((size_t)(8 * bz + z) * 32 + 8 * by + y) * 32 + 8 * bx + x;
                                if (b % 3 == DCTVOL_BLOCK_IDCT)
                                    assert_int_equal(ex[i], full[i]);
                                else if (b % 3 == DCTVOL_BLOCK_MEAN)
                                    assert_int_equal(ex[i], mean);
                                else
                                    assert_int_equal(ex[i], 0xA5A5);
                            }
                }
    }
    free(file);
    tvol_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_types_sizes), cmocka_unit_test(test_roundtrip_kinds_scales),
        cmocka_unit_test(test_phantom_quality),       cmocka_unit_test(test_constant_exact), cmocka_unit_test(test_constant_every_value),
        cmocka_unit_test(test_extreme_alphabet),      cmocka_unit_test(test_random_access),
        cmocka_unit_test(test_decoded_source),
        cmocka_unit_test(test_block_stats),           cmocka_unit_test(test_dc_preview),
        cmocka_unit_test(test_workspace_progress),    cmocka_unit_test(test_params_rejected),
        cmocka_unit_test(test_determinism_and_info), cmocka_unit_test(test_fast_idct),
        cmocka_unit_test(test_decode_mb_ex),          cmocka_unit_test(test_steps_follow_depth),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
