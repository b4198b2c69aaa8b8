/*
 * test_refdec.c - the library against a second decoder written from
 * docs/FORMAT.md alone (tests/ref/ref_decode.c, issue 15: "a format a second
 * decoder can reproduce").
 *
 * 1. The normative integer IDCT (FORMAT.md section 6, as the reference
 *    computes it: three plain matrix products with the printed tables)
 *    against dctvol__idct (the flow graph, its sparse shortcuts and SIMD
 *    paths): bit for bit on IEEE 1180-style blocks, sparse blocks and blocks
 *    at the coefficient bounds, every depth 1..16.
 * 2. Whole files: volumes of every kind, type, depth and odd size, at low to
 *    high scales, 1.0 and 1.1 files, written by the library and decoded by
 *    both: every voxel the same, and the reference's whole-file checks
 *    (segment layout, [vmin, vmax] exactly the decoded range, nothing after
 *    the last part) pass on every file the library writes.
 * 3. The rules FORMAT.md now states, on files built by hand here (a one-block
 *    file with a table holding ZRL) and on mutated library files: both
 *    decoders accept what is valid and reject what is not, with matching
 *    classes (DCTVOL_E_SYNTAX for padding bits and a ZRL with no value after
 *    it, DCTVOL_E_TRAILING for a byte after the end, table-size bounds); and
 *    what a one-macro-block decoder cannot see (shared segments, a stale
 *    [vmin, vmax]) the library accepts and the reference rejects, as the
 *    text says.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include <cmocka.h>

#include "internal.h"
#include "util.h"

#include "ref/ref_decode.c"

static uint32_t rd32le(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }
static uint64_t rd64le(const uint8_t *p) { return rd32le(p) | (uint64_t)rd32le(p + 4) << 32; }
static void wr32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}
static void wr64le(uint8_t *p, uint64_t v)
{
    wr32le(p, (uint32_t)v);
    wr32le(p + 4, (uint32_t)(v >> 32));
}

/* ---- 1. the transform ---------------------------------------------------- */

static double C8(unsigned i, unsigned x) { return (i ? 0.5 : sqrt(0.125)) * cos((2.0 * x + 1) * i * 3.14159265358979323846 / 16); }

/* one block both ways; returns the number of differing outputs */
static unsigned idct_both(const int32_t F[512], unsigned bits)
{
    int16_t a[512];
    int32_t b[512];
    unsigned i, d = 0;
    dctvol__idct(F, a, bits);
    ref_idct(F, b, bits);
    for (i = 0; i < 512; i++)
        d += a[i] != b[i];
    return d;
}

static void test_idct_normative(void **state)
{
    static int32_t F[512];
    static double t1[512], t2[512];
    uint64_t rng = 0x1180;
    unsigned bits, n, blocks = 0, diff = 0;
    (void)state;
    for (bits = 1; bits <= 16; bits++) {
        const int64_t cmax = (int64_t)1 << (bits + 5);
        const unsigned reps = (bits == 8 || bits == 12 || bits == 16) ? 300 : 40;
        for (n = 0; n < reps; n++) {
            unsigned i, x, y, z, u, kind = n % 5;
            memset(F, 0, sizeof F);
            if (kind == 0 || kind == 1) {
                /* IEEE 1180 style: voxels uniform in [-L, H] (kind 1: [-5, 5]), forward DCT in double */
                const int64_t L = kind ? 5 : (int64_t)1 << (bits - 1);
                for (i = 0; i < 512; i++)
                    t1[i] = (double)((int64_t)(t_rand(&rng) % (uint64_t)(2 * L)) - L);
                for (z = 0; z < 8; z++)
                    for (y = 0; y < 8; y++)
                        for (u = 0; u < 8; u++) {
                            double s = 0;
                            for (x = 0; x < 8; x++)
                                s += C8(u, x) * t1[(z * 8 + y) * 8 + x];
                            t2[(z * 8 + y) * 8 + u] = s;
                        }
                for (z = 0; z < 8; z++)
                    for (u = 0; u < 8; u++)
                        for (x = 0; x < 8; x++) {
                            double s = 0;
                            for (y = 0; y < 8; y++)
                                s += C8(u, y) * t2[(z * 8 + y) * 8 + x];
                            t1[(z * 8 + u) * 8 + x] = s;
                        }
                for (u = 0; u < 8; u++)
                    for (y = 0; y < 8; y++)
                        for (x = 0; x < 8; x++) {
                            double s = 0;
                            for (z = 0; z < 8; z++)
                                s += C8(u, z) * t1[(z * 8 + y) * 8 + x];
                            F[(u * 8 + y) * 8 + x] = (int32_t)floor(s + 0.5);
                        }
            } else if (kind == 2) {
                /* sparse: a few coefficients anywhere, at up to the bound */
                unsigned m = 1 + (unsigned)(t_rand(&rng) % 6);
                for (i = 0; i < m; i++)
                    F[t_rand(&rng) % 512] = (int32_t)((int64_t)(t_rand(&rng) % (uint64_t)(cmax / 3 + 1)) - cmax / 6);
            } else if (kind == 3) {
                /* one coefficient at the bound, either sign */
                F[t_rand(&rng) % 512] = (int32_t)((n & 8) ? -cmax : cmax);
            } else {
                /* every coefficient at +-floor(2^(bits + 1/2)): sum F^2 at the bound */
                const int32_t c = (int32_t)floor(sqrt(2.0) * (double)((int64_t)1 << bits));
                for (i = 0; i < 512; i++)
                    F[i] = (t_rand(&rng) & 1) ? c : -c;
            }
            diff += idct_both(F, bits);
            blocks++;
        }
    }
    printf("normative IDCT: %u blocks at depths 1..16, %u outputs differ between the reference and "
           "the library\n",
           blocks, diff);
    assert_int_equal(diff, 0);
}

/* The reference's transform is an inverse DCT in its own right: within one
 * of the double-precision IDCT on every output (so that the bit-exact
 * comparison above is against a transform checked independently). */
static void test_idct_reference_accuracy(void **state)
{
    static int32_t F[512], v[512];
    static double t[512];
    uint64_t rng = 99;
    unsigned n, i, x, y, z, peak = 0, off = 0;
    (void)state;
    for (n = 0; n < 200; n++) {
        const unsigned bits = n % 2 ? 16 : 12;
        const int64_t lim = (int64_t)1 << (bits - 3);
        memset(F, 0, sizeof F);
        for (i = 0; i < 64; i++) /* the low-frequency corner, random */
            F[((i / 16) * 8 + (i / 4) % 4) * 8 + i % 4] = (int32_t)((int64_t)(t_rand(&rng) % (uint64_t)(2 * lim)) - lim);
        ref_idct(F, v, bits);
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++)
                for (x = 0; x < 8; x++) {
                    double s = 0, hi = (double)((int64_t)1 << (bits - 1)) - 1, lo = -hi - 1;
                    unsigned a, b, c;
                    for (c = 0; c < 4; c++)
                        for (b = 0; b < 4; b++)
                            for (a = 0; a < 4; a++)
                                s += C8(a, x) * C8(b, y) * C8(c, z) * F[(c * 8 + b) * 8 + a];
                    s = s < lo ? lo : s > hi ? hi : s;
                    t[0] = fabs(v[(z * 8 + y) * 8 + x] - s);
                    peak = t[0] > 1.0 ? 2 : t[0] > 0.5 + 1e-9 ? (peak < 1 ? 1 : peak) : peak;
                    off += t[0] > 0.5 + 1e-9;
                }
    }
    printf("reference IDCT against double: %u of %u outputs off by more than 1/2, none by more than 1\n", off,
           200 * 512);
    assert_true(peak <= 1);
    assert_true(off < 200 * 512 / 1000);
}

/* ---- 2. whole files -------------------------------------------------------- */

static unsigned long files_done, voxels_done;

static void both_agree(const uint8_t *f, size_t size, const char *what)
{
    ref_volume rv;
    char why[200];
    int32_t *lv = NULL;
    dctvol_info in;
    size_t i, nv;
    int r = ref_decode(f, size, &rv, why, sizeof why);
    if (r)
        fail_msg("%s: the reference rejects a file the library wrote: rule %d: %s", what, r, why);
    assert_int_equal(t_decode_all(f, size, &lv, &in), 0);
    assert_int_equal(rv.dims[0], in.dims[0]);
    assert_int_equal(rv.dims[1], in.dims[1]);
    assert_int_equal(rv.dims[2], in.dims[2]);
    nv = (size_t)in.dims[0] * in.dims[1] * in.dims[2];
    for (i = 0; i < nv; i++)
        if (lv[i] != rv.vox[i])
            fail_msg("%s: voxel %lu: library %ld, reference %ld", what, (unsigned long)i, (long)lv[i],
                     (long)rv.vox[i]);
    files_done++;
    voxels_done += nv;
    free(lv);
    ref_volume_free(&rv);
}

static void test_files_agree(void **state)
{
    static const struct {
        unsigned type, bits;
    } td[] = {{DCTVOL_U8, 8}, {DCTVOL_U8, 1}, {DCTVOL_U8, 5}, {DCTVOL_U16, 12}, {DCTVOL_U16, 16},
              {DCTVOL_U16, 9}, {DCTVOL_I16, 16}, {DCTVOL_I16, 12}, {DCTVOL_I16, 2}};
    static const enum vol_kind kinds[] = {VOL_PHANTOM, VOL_NOISE, VOL_CHECKER, VOL_SMOOTH, VOL_IMPULSE, VOL_RAMP,
                                          VOL_CONST};
    static const uint32_t dims[][3] = {{61, 33, 35}, {7, 9, 5}, {33, 1, 64}, {90, 31, 3}};
    static const double scales[] = {1.0 / 64, 0.5, 1, 8, 1024};
    unsigned t, k, d, s, n = 0;
    (void)state;
    for (t = 0; t < sizeof td / sizeof td[0]; t++)
        for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++, n++) {
            tvol v;
            uint8_t *f;
            size_t size;
            char what[120];
            d = n % 4;
            s = n % 5;
            tvol_make(&v, kinds[k], dims[d][0], dims[d][1], dims[d][2], td[t].type, td[t].bits,
                      kinds[k] == VOL_CONST ? ((int64_t)1 << (td[t].bits - 1)) - 1 : 0);
            if (n % 3 == 0)
                v.qbits = 12 < td[t].bits + 4 ? 12 : td[t].bits + 4 > 16 ? 16 : td[t].bits + 4;
            assert_int_equal(t_encode(&v, scales[s], &f, &size, NULL), 0);
            snprintf(what, sizeof what, "type %u bits %u kind %u %ux%ux%u s %g", td[t].type, td[t].bits,
                     (unsigned)kinds[k], dims[d][0], dims[d][1], dims[d][2], scales[s]);
            both_agree(f, size, what);
            free(f);
            /* format 2, every voxel coded once: each case on the 32 stride too */
            v.major = 2;
            assert_int_equal(t_encode(&v, scales[s], &f, &size, NULL), 0);
            assert_int_equal(f[8], 2);
            snprintf(what, sizeof what, "format 2 type %u bits %u kind %u %ux%ux%u s %g", td[t].type, td[t].bits,
                     (unsigned)kinds[k], dims[d][0], dims[d][1], dims[d][2], scales[s]);
            both_agree(f, size, what);
            free(f);
            v.major = n % 2 ? 2 : 1; /* the 1.1 / 2.1 case below */
            if (n % 7 == 0) {
                /* a 1.1 file: the same data with a geometry block after it */
                dctvol_geometry g;
                dctvol_geometry_default(&g);
                g.space = DCTVOL_SPACE_LPS;
                g.slope = 1;
                g.intercept = -1024;
                assert_int_equal(t_encode_geom(&v, scales[s], &g, 1, &f, &size), 0);
                both_agree(f, size, v.major == 2 ? "2.1 file" : "1.1 file");
                free(f);
            }
            tvol_free(&v);
        }
    printf("%lu files written by the library, %lu voxels: the reference decodes each one to the same "
           "bits and finds every rule kept\n",
           files_done, voxels_done);
}

/* ---- 3. the rules, on hand-made and mutated files --------------------------- */

/* Library decode of a whole file: 0 or the first error (open, geometry, a macro-block). */
static int lib_decode(const uint8_t *f, size_t size)
{
    static dctvol_decoder dec;
    static uint8_t buf[DCTVOL_MB_VOXELS * 2];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info in;
    dctvol_geometry g;
    uint32_t mb;
    int r;
    dctvol_source_memory(&src, &m, f, size);
    if ((r = dctvol_decoder_open(&dec, &src, NULL)) != 0)
        return r;
    dctvol_decoder_info(&dec, &in);
    if ((r = dctvol_decoder_geometry(&dec, &g)) != 0)
        return r;
    for (mb = 0; mb < in.mb_total; mb++)
        if ((r = dctvol_decode_mb(&dec, mb, buf, sizeof buf)) != 0)
            return r;
    return 0;
}

static int ref_code(const uint8_t *f, size_t size)
{
    ref_volume rv;
    int r = ref_decode(f, size, &rv, NULL, 0);
    if (!r)
        ref_volume_free(&rv);
    return r;
}

/*
 * A file of one 8^3 block of u8 data (steps 1, level shift 128) whose DC
 * difference is 0 (DC table: size 0 alone, code '0') and whose AC segment
 * is the given bits ('0'/'1' characters); AC table: length-2 codes 00 EOB,
 * 01 (0,1), 10 (14,1), 11 ZRL. [vmin, vmax] is set to what the library
 * decodes (0..255 if it fails), so the reference judges the coding alone.
 */
static size_t one_block(uint8_t *f, const char *acbits)
{
    static const uint16_t acs[4] = {0x000, 0x001, 0x1c1, 0x1e0};
    const uint32_t H = 256 + 34 + 40 + 4;
    uint8_t *e;
    size_t nb = strlen(acbits), acn = (nb + 7) / 8, i, size;
    uint64_t dco, aco;
    memset(f, 0, 1024);
    memcpy(f, "\x89" "DCV\r\n\x1a\n", 8);
    f[8] = 1;
    wr32le(f + 12, H);
    wr32le(f + 16, 8), wr32le(f + 20, 8), wr32le(f + 24, 8);
    f[28] = 1, f[29] = 8, f[30] = 8, f[31] = 32, f[32] = 3;
    for (i = 0; i < 3; i++)
        wr32le(f + 36 + 4 * i, 0x3f800000u); /* 1.0f */
    wr64le(f + 48, 0x3ff0000000000000ull);   /* 1.0 */
    for (i = 0; i < 22; i++)
        wr32le(f + 56 + 4 * i, 256);
    wr32le(f + 144, 128);
    wr32le(f + 148, 1);
    dco = H + 48, aco = dco + 1;
    wr64le(f + 152, H), wr64le(f + 160, dco), wr64le(f + 168, 1), wr64le(f + 176, aco), wr64le(f + 184, acn);
    wr64le(f + 192, aco + acn);
    wr32le(f + 200, 34), wr32le(f + 204, 40);
    wr32le(f + 252, dctvol_crc32(0, f, 252));
    f[256] = 1;      /* DC: one code of length 1 */
    f[256 + 32] = 0; /* symbol 0 */
    f[256 + 34 + 2] = 4; /* AC: four codes of length 2 */
    for (i = 0; i < 4; i++)
        f[256 + 34 + 32 + 2 * i] = (uint8_t)acs[i], f[256 + 34 + 33 + 2 * i] = (uint8_t)(acs[i] >> 8);
    wr32le(f + 256 + 74, dctvol_crc32(0, f + 256, 74));
    e = f + H;
    f[dco] = 0x00; /* DC: '0' and seven zero bits */
    for (i = 0; i < nb; i++)
        if (acbits[i] == '1')
            f[aco + i / 8] |= (uint8_t)(0x80u >> (i % 8));
    size = (size_t)(aco + acn);
    wr64le(e, dco), wr64le(e + 8, aco), wr32le(e + 16, 1), wr32le(e + 20, (uint32_t)acn);
    wr32le(e + 24, dctvol_crc32(0, f + dco, 1)), wr32le(e + 28, dctvol_crc32(0, f + aco, acn));
    wr32le(e + 32, 0), wr32le(e + 36, 255);
    wr32le(e + 44, dctvol_crc32(0, e, 44));
    {
        /* the decoded range, from the library (which does not check it) */
        static dctvol_decoder dec;
        static uint8_t buf[DCTVOL_MB_VOXELS];
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_source_memory(&src, &m, f, size);
        if (dctvol_decoder_open(&dec, &src, NULL) == 0 && dctvol_decode_mb(&dec, 0, buf, sizeof buf) == 0) {
            int lo = 255, hi = 0;
            unsigned x, y, z;
            for (z = 0; z < 8; z++)
                for (y = 0; y < 8; y++)
                    for (x = 0; x < 8; x++) {
                        int v = buf[(z * 32 + y) * 32 + x];
                        lo = v < lo ? v : lo;
                        hi = v > hi ? v : hi;
                    }
            wr32le(e + 32, (uint32_t)lo), wr32le(e + 36, (uint32_t)hi);
            wr32le(e + 44, dctvol_crc32(0, e, 44));
        }
    }
    return size;
}

static void check_rule(const char *acbits, int want_lib, int want_ref, const char *what)
{
    uint8_t f[1024];
    size_t size = one_block(f, acbits);
    int l = lib_decode(f, size), r = ref_code(f, size);
    if (l != want_lib || r != want_ref)
        fail_msg("%s: library %d (%s), reference %d; wanted %d, %d", what, l, dctvol_strerror(l), r, want_lib,
                 want_ref);
}

static void test_rules_hand_made(void **state)
{
    char bits[128];
    unsigned i;
    uint8_t f[1024];
    size_t size;
    (void)state;
    /* valid: EOB alone; a value; ZRL then a value */
    check_rule("00", 0, 0, "EOB");
    check_rule("01100", 0, 0, "(0,1) +1, EOB");
    check_rule("1101100", 0, 0, "ZRL, (0,1) +1, EOB");
    /* padding bits must be zero */
    check_rule("01100001", DCTVOL_E_SYNTAX, REF_E_SYNTAX, "a padding bit set");
    check_rule("0110000000000000", DCTVOL_E_SEGMENT, REF_E_CODE, "a whole byte after the data");
    /* a ZRL with no value after it: before EOB, or up to the end of the block */
    check_rule("1100", DCTVOL_E_SYNTAX, REF_E_SYNTAX, "ZRL, EOB");
    check_rule("0110111100", DCTVOL_E_SYNTAX, REF_E_SYNTAX, "(0,1), ZRL, ZRL, EOB");
    strcpy(bits, "101"); /* (14,1) +1: the value at position 15 */
    for (i = 0; i < 31; i++)
        strcat(bits, "11"); /* 31 ZRLs: position 16 + 496 = 512 exactly */
    check_rule(bits, DCTVOL_E_SYNTAX, REF_E_SYNTAX, "ZRLs that reach the end of the block");
    strcpy(bits, "");
    for (i = 0; i < 32; i++)
        strcat(bits, "11"); /* 32 ZRLs from position 1: past the end */
    check_rule(bits, DCTVOL_E_OVERRUN, REF_E_CODE, "ZRLs past the end of the block");
    /* a byte after the end of a 1.0 file */
    size = one_block(f, "01100");
    f[size] = 0;
    assert_int_equal(lib_decode(f, size + 1), DCTVOL_E_TRAILING);
    assert_int_equal(ref_code(f, size + 1), REF_E_TRAILING);
    assert_int_equal(lib_decode(f, size), 0);
    /* table sizes: 82 and 804 bytes are the largest valid tables (FORMAT.md section 5) */
    size = one_block(f, "01100");
    wr32le(f + 200, 84);
    wr32le(f + 252, dctvol_crc32(0, f, 252));
    assert_int_equal(lib_decode(f, size), DCTVOL_E_HUFF_TABLE);
    assert_int_equal(ref_code(f, size), REF_E_TABLE);
    size = one_block(f, "01100");
    wr32le(f + 204, 806);
    wr32le(f + 252, dctvol_crc32(0, f, 252));
    assert_int_equal(lib_decode(f, size), DCTVOL_E_HUFF_TABLE);
    assert_int_equal(ref_code(f, size), REF_E_TABLE);
}

/* Each major has its overlap (FORMAT.md sections 2, 3): a format 2 file that
 * says overlap 3, a format 1 file that says 0, majors 0 and 3, rejected alike. */
static void test_rules_major(void **state)
{
    static const struct {
        unsigned major, set_major, overlap;
        int lib, ref;
    } cs[] = {{2, 2, 3, DCTVOL_E_HEADER, REF_E_HEADER}, {1, 1, 0, DCTVOL_E_HEADER, REF_E_HEADER},
              {2, 1, 0, DCTVOL_E_HEADER, REF_E_HEADER}, {1, 2, 3, DCTVOL_E_HEADER, REF_E_HEADER},
              {2, 3, 0, DCTVOL_E_VERSION, REF_E_MAGIC}, {1, 0, 3, DCTVOL_E_VERSION, REF_E_MAGIC},
              {2, 2, 0, 0, 0}, {1, 1, 3, 0, 0}};
    unsigned k;
    (void)state;
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
        tvol v;
        uint8_t *f;
        size_t size;
        tvol_make(&v, VOL_PHANTOM, 40, 33, 35, DCTVOL_U8, 8, 0);
        v.major = cs[k].major;
        assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
        f[8] = (uint8_t)cs[k].set_major;
        f[32] = (uint8_t)cs[k].overlap;
        wr32le(f + 252, dctvol_crc32(0, f, 252));
        if (lib_decode(f, size) != cs[k].lib || ref_code(f, size) != cs[k].ref)
            fail_msg("file of major %u as major %u overlap %u: library %d, reference %d; wanted %d, %d",
                     cs[k].major, cs[k].set_major, cs[k].overlap, lib_decode(f, size), ref_code(f, size),
                     cs[k].lib, cs[k].ref);
        free(f);
        tvol_free(&v);
    }
}

static void test_rules_mutated(void **state)
{
    tvol v;
    uint8_t *f, *g;
    size_t size;
    uint32_t H, mb, syntax = 0, agree = 0, nmb;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 70, 40, 33, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
    H = rd32le(f + 12);
    nmb = rd32le(f + 148);
    g = malloc(size + 1);
    /* the lowest bit of each macro-block's last DC byte set (CRCs fixed):
     * a padding bit where the segment has padding, else a changed code */
    for (mb = 0; mb < nmb; mb++) {
        uint8_t *e;
        uint64_t off;
        uint32_t sz;
        int l, r;
        memcpy(g, f, size);
        e = g + H + 48 * mb;
        off = rd64le(e), sz = rd32le(e + 16);
        g[off + sz - 1] ^= 1;
        wr32le(e + 24, dctvol_crc32(0, g + off, sz));
        t_fix_entry_crc(g, mb);
        l = lib_decode(g, size);
        r = ref_code(g, size);
        syntax += l == DCTVOL_E_SYNTAX;
        /* both reject, and name padding alike */
        agree += l != 0 && r != 0 && ((l == DCTVOL_E_SYNTAX) == (r == REF_E_SYNTAX));
        if (!(l != 0 && r != 0 && ((l == DCTVOL_E_SYNTAX) == (r == REF_E_SYNTAX))) && r != REF_E_RANGE)
            fail_msg("macro-block %u: a flipped last DC bit: library %d, reference %d", mb, l, r);
    }
    printf("last DC bit flipped in each of %u macro-blocks: %u padding errors, %u agreeing rejections\n", nmb,
           syntax, agree);
    assert_true(syntax > 0);
    /* a byte after the end */
    memcpy(g, f, size);
    g[size] = 0;
    assert_int_equal(lib_decode(g, size + 1), DCTVOL_E_TRAILING);
    assert_int_equal(ref_code(g, size + 1), REF_E_TRAILING);
    /* what a one-macro-block decoder cannot see: macro-block 1 sharing macro-block 0's
     * DC segment, and a [vmin, vmax] one wider than the decoded range */
    memcpy(g, f, size);
    {
        uint8_t *e0 = g + H, *e1 = g + H + 48;
        memcpy(e1, e0, 8);
        memcpy(e1 + 16, e0 + 16, 4);
        memcpy(e1 + 24, e0 + 24, 4);
        t_fix_entry_crc(g, 1);
    }
    assert_int_equal(lib_decode(g, size), 0);
    assert_int_equal(ref_code(g, size), REF_E_INDEX);
    memcpy(g, f, size);
    for (mb = 0; mb < nmb; mb++) {
        uint8_t *e = g + H + 48 * mb;
        if (rd32le(e + 32) > 0 || rd32le(e + 36) < 4095) {
            if (rd32le(e + 32) > 0)
                wr32le(e + 32, rd32le(e + 32) - 1); /* vmin one lower */
            else
                wr32le(e + 36, rd32le(e + 36) + 1); /* vmax one higher */
            t_fix_entry_crc(g, mb);
            break;
        }
    }
    assert_true(mb < nmb);
    assert_int_equal(lib_decode(g, size), 0);
    assert_int_equal(ref_code(g, size), REF_E_RANGE);
    free(g);
    free(f);
    tvol_free(&v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_idct_normative),
        cmocka_unit_test(test_idct_reference_accuracy),
        cmocka_unit_test(test_files_agree),
        cmocka_unit_test(test_rules_hand_made),
        cmocka_unit_test(test_rules_major),
        cmocka_unit_test(test_rules_mutated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
