/*
 * test_level.c - decoding at a level of detail (dctvol_decode_mb_level,
 * issue 14 item 2) against a double-precision reference of the same
 * operation, and the properties the renderer and the tools rely on.
 *
 * The reference, per cell: the definition evaluated in double. The 8^3
 * block it names (the block of floor(centre), clamped to the macro-block's
 * blocks), its dequantized coefficients as the decoder has them
 * (dctvol__decode_mb_coefs, a hook for the tests), the sum of its first
 * 8/f harmonics per axis from cos() at the centre's position t in the
 * block (no folding: cos is even and periodic by itself, so this checks
 * the library's folding of positions beyond a block's faces too), plus the
 * level shift, clamped to the block's rigorous range (dctvol_block_stats)
 * and the index range; at level 3 the block means (c000 / sqrt 512)
 * interpolated trilinearly between the block centres at the cell centre,
 * clamped at the outermost centres. Asserted for every cell of every macro-block's
 * whole reach: |library - reference| <= 1/2 + 1/128 (the integer
 * transform's bound, lib/idct_reduced.c), and the same rounding except
 * within 2^-7 of a half (near-ties, which the exact halves of patterns
 * such as the checkerboard make); the share of equal cells is printed.
 *
 * Also: a constant volume is its decoded constant at every level; the cells owned
 * (dctvol_part_level_owned, both partitions) partition the level's grid,
 * every cell written once;
 * every value within its macro-block's [vmin, vmax]; level 3 reads the
 * index entry and the DC segment only (counted by the source) and is
 * indifferent to a damaged AC segment, which levels 1 and 2 report as
 * DCTVOL_E_CRC; arguments out of range are DCTVOL_E_ARG; the thumbnail
 * quality (PSNR against the f^3 box average of the full-resolution
 * decode, next to plain subsampling) is printed per level and volume.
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

#include "dctvol.h"
#include "internal.h"
#include "util.h"

static dctvol_decoder g_dec;

static void open_dec(const uint8_t *file, size_t size, t_source *ts, dctvol_info *info)
{
    dctvol_source src;
    t_source_init(ts, &src, file, size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, info), 0);
}

/* A8_i(t) of the 8-point orthonormal DCT basis at any real position t. */
static double basis(unsigned i, double t)
{
    const double pi = 3.14159265358979323846;
    return (i == 0 ? sqrt(1.0 / 8) : 0.5) * cos((2 * t + 1) * i * pi / 16);
}

typedef struct lstats {
    uint64_t cells, same, apart;
    double worst; /* largest |lib - ref| */
} lstats;

static int32_t g_coef[DCTVOL_MB_BLOCKS][512];

static void keep_coef(void *ctx, unsigned b, const int32_t coef[512])
{
    (void)ctx;
    memcpy(g_coef[b], coef, sizeof g_coef[b]);
}

/* Check every cell of macro-block mb's reach at one level (the whole box
 * the API allows: centres up to 2f voxels beyond the extent) against the
 * reference. */
static void check_mb(const dctvol_info *in, uint32_t mb, unsigned level, lstats *ls)
{
    static uint16_t cells[DCTVOL_MB_VOXELS];
    static dctvol_block_stats st[DCTVOL_MB_BLOCKS];
    const unsigned f = 1u << level, n = 8u >> level;
    dctvol_mb_info mi;
    uint32_t g0[3], cnt[3];
    unsigned a, x, y, z, nb[3];
    assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi), 0);
    assert_int_equal(dctvol__decode_mb_coefs(&g_dec, mb, keep_coef, NULL), 0);
    assert_int_equal(dctvol_mb_block_stats(&g_dec, mb, st, DCTVOL_MB_BLOCKS), 0);
    for (a = 0; a < 3; a++) {
        /* the cells whose centre is within 2f voxels of the extent [o, o + size - 1] */
        double lo = ceil((mi.origin[a] - 2.0 * f - (f - 1) / 2.0) / f),
               hi = floor((mi.origin[a] + mi.size[a] - 1.0 + 2.0 * f - (f - 1) / 2.0) / f);
        lo = lo < 0 ? 0 : lo;
        hi = hi - lo + 1 > DCTVOL_MB ? lo + DCTVOL_MB - 1 : hi;
        g0[a] = (uint32_t)lo;
        cnt[a] = (uint32_t)(hi - lo + 1);
        nb[a] = mi.size[a] / 8;
    }
    assert_int_equal(dctvol_decode_mb_level(&g_dec, mb, level, g0, cnt, cells, sizeof cells), 0);
    for (z = 0; z < cnt[2]; z++)
        for (y = 0; y < cnt[1]; y++)
            for (x = 0; x < cnt[0]; x++) {
                const uint32_t g[3] = {g0[0] + x, g0[1] + y, g0[2] + z};
                double t[3], sum = in->level_shift, err;
                unsigned b[3], i, j, k, bi;
                int32_t lo, hi, v;
                for (a = 0; a < 3; a++) {
                    const double c = f * (double)g[a] + (f - 1) / 2.0 - mi.origin[a];
                    const double fl = floor(c);
                    b[a] = fl < 0 ? 0u : fl / 8 >= nb[a] ? nb[a] - 1 : (unsigned)(fl / 8);
                    t[a] = c - 8.0 * b[a];
                }
                bi = (b[2] * nb[1] + b[1]) * nb[0] + b[0];
                if (level == 3) {
                    /* the block means (c000 / sqrt 512) interpolated
                     * trilinearly between the block centres */
                    double wt[3][2];
                    unsigned bl[3][2], cx, cy, cz;
                    for (a = 0; a < 3; a++) {
                        const double d = f * (double)g[a] + (f - 1) / 2.0 - mi.origin[a] - 3.5;
                        double fb = floor(d / 8);
                        if (d < 0 || fb >= nb[a] - 1) {
                            bl[a][0] = bl[a][1] = d < 0 ? 0 : nb[a] - 1;
                            wt[a][0] = 1;
                            wt[a][1] = 0;
                        } else {
                            bl[a][0] = (unsigned)fb;
                            bl[a][1] = (unsigned)fb + 1;
                            wt[a][1] = (d - 8 * fb) / 8;
                            wt[a][0] = 1 - wt[a][1];
                        }
                    }
                    for (cz = 0; cz < 2; cz++)
                        for (cy = 0; cy < 2; cy++)
                            for (cx = 0; cx < 2; cx++)
                                sum += wt[0][cx] * wt[1][cy] * wt[2][cz] *
                                       g_coef[(bl[2][cz] * nb[1] + bl[1][cy]) * nb[0] + bl[0][cx]][0] / sqrt(512.0);
                }
                for (k = 0; k < n && level < 3; k++)
                    for (j = 0; j < n; j++)
                        for (i = 0; i < n; i++)
                            sum += basis(i, t[0]) * basis(j, t[1]) * basis(k, t[2]) * g_coef[bi][(k * 8 + j) * 8 + i];
                lo = mi.vmin;
                hi = mi.vmax;
                if (n > 1) {
                    lo = st[bi].lo > lo ? st[bi].lo : lo;
                    hi = st[bi].hi < hi ? st[bi].hi : hi;
                }
                sum = sum < lo ? lo : sum > hi ? hi : sum;
                v = t_value(cells, in->type, ((size_t)z * cnt[1] + y) * cnt[0] + x);
                err = fabs(v - sum);
                ls->worst = err > ls->worst ? err : ls->worst;
                assert_true(v >= mi.vmin && v <= mi.vmax);
                ls->same += v == (int32_t)floor(sum + 0.5);
                /* rounding apart away from a tie (2^-7) is a defect */
                ls->apart += v != (int32_t)floor(sum + 0.5) && fabs(sum - floor(sum) - 0.5) > 1.0 / 128;
                ls->cells++;
            }
}

typedef struct vcase {
    const char *name;
    enum vol_kind kind;
    uint32_t x, y, z;
    unsigned type, bits;
    double s;
} vcase;

static const vcase g_cases[] = {
    {"smooth u8 61x47x35 s1", VOL_SMOOTH, 61, 47, 35, DCTVOL_U8, 8, 1.0},
    {"phantom u16b12 64x60x40 s1", VOL_PHANTOM, 64, 60, 40, DCTVOL_U16, 12, 1.0},
    {"noise i16b16 37x33x30 s4", VOL_NOISE, 37, 33, 30, DCTVOL_I16, 16, 4.0},
    {"checker u16b16 40x9x33 s0.5", VOL_CHECKER, 40, 9, 33, DCTVOL_U16, 16, 0.5},
    {"ramp u8b5 7x13x2 s1", VOL_RAMP, 7, 13, 2, DCTVOL_U8, 5, 1.0},
    {"impulse u8 1x1x1 s1", VOL_IMPULSE, 1, 1, 1, DCTVOL_U8, 8, 1.0},
};
#define NCASES (sizeof g_cases / sizeof g_cases[0])

static unsigned g_major = 1; /* the format the cases are written in */

static uint8_t *case_encode(const vcase *c, size_t *size)
{
    tvol t;
    uint8_t *file = NULL;
    tvol_make(&t, c->kind, c->x, c->y, c->z, c->type, c->bits, 0);
    t.major = g_major;
    assert_int_equal(t_encode(&t, c->s, &file, size, NULL), 0);
    tvol_free(&t);
    return file;
}

static void test_against_double(void **state)
{
    size_t k;
    (void)state;
    printf("level decode vs double reference (every cell of every macro-block's reach)\n");
    for (k = 0; k < 2 * NCASES; k++) {
        size_t size;
        uint8_t *file;
        t_source ts;
        dctvol_info in;
        unsigned level;
        g_major = k < NCASES ? 1 : 2;
        file = case_encode(&g_cases[k % NCASES], &size);
        open_dec(file, size, &ts, &in);
        for (level = 1; level <= 3; level++) {
            lstats ls = {0, 0, 0, 0};
            uint32_t mb;
            for (mb = 0; mb < in.mb_total; mb++)
                check_mb(&in, mb, level, &ls);
            printf("  %-28s f%u level %u: %7llu cells, rounds as the reference %.5f, largest |lib - ref| %.4f\n",
                   g_cases[k % NCASES].name, g_major, level, (unsigned long long)ls.cells, (double)ls.same / (double)ls.cells,
                   ls.worst);
            assert_true(ls.worst <= 0.5 + 1.0 / 128);
            assert_true(ls.apart == 0);
        }
        free(file);
    }
}

/* The level-l volume assembled from the owned cells of every macro-block;
 * every cell written exactly once. */
static int32_t *assemble(const dctvol_info *in, unsigned level, uint32_t d[3])
{
    static uint16_t cells[DCTVOL_MB_VOXELS];
    int32_t *vol;
    uint8_t *seen;
    size_t total, i;
    uint32_t mb, a;
    for (a = 0; a < 3; a++)
        d[a] = dctvol_level_dim(in->dims[a], level);
    total = (size_t)d[0] * d[1] * d[2];
    vol = (int32_t *)malloc(total * sizeof *vol);
    seen = (uint8_t *)calloc(total, 1);
    assert_non_null(vol);
    assert_non_null(seen);
    for (mb = 0; mb < in->mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t lo[3], n[3], x, y, z;
        assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi), 0);
        if (!t_level_box(in, &mi, level, lo, n))
            continue;
        assert_int_equal(dctvol_decode_mb_level(&g_dec, mb, level, lo, n, cells, sizeof cells), 0);
        for (z = 0; z < n[2]; z++)
            for (y = 0; y < n[1]; y++)
                for (x = 0; x < n[0]; x++) {
                    size_t o = ((size_t)(lo[2] + z) * d[1] + lo[1] + y) * d[0] + lo[0] + x;
                    assert_true(o < total);
                    assert_int_equal(seen[o], 0);
                    seen[o] = 1;
                    vol[o] = t_value(cells, in->type, ((size_t)z * n[1] + y) * n[0] + x);
                    assert_true(vol[o] >= mi.vmin && vol[o] <= mi.vmax);
                }
    }
    for (i = 0; i < total; i++)
        assert_int_equal(seen[i], 1);
    free(seen);
    return vol;
}

static double psnr(double se, size_t n, double range)
{
    return se == 0 ? INFINITY : 10 * log10(range * range / (se / (double)n));
}

static void test_partition_and_quality(void **state)
{
    size_t k;
    (void)state;
    printf("level volumes: PSNR against the f^3 box average of the full decode (dB), DCT level | subsampled\n");
    for (k = 0; k < 2 * NCASES; k++) {
        size_t size;
        uint8_t *file;
        g_major = k < NCASES ? 1 : 2;
        file = case_encode(&g_cases[k % NCASES], &size);
        t_source ts;
        dctvol_info in;
        int32_t *full;
        unsigned level;
        double range;
        assert_int_equal(t_decode_all(file, size, &full, &in), 0);
        open_dec(file, size, &ts, &in);
        range = (double)in.vmax - in.vmin;
        printf("  %-28s f%u", g_cases[k % NCASES].name, g_major);
        for (level = 1; level <= 3; level++) {
            const uint32_t f = 1u << level;
            uint32_t d[3], x, y, z;
            int32_t *lv = assemble(&in, level, d);
            double se = 0, se_sub = 0;
            for (z = 0; z < d[2]; z++)
                for (y = 0; y < d[1]; y++)
                    for (x = 0; x < d[0]; x++) {
                        double box = 0, sub;
                        uint32_t i, j, l, c[3], cnt = 0;
                        const uint32_t g[3] = {x, y, z};
                        for (l = 0; l < f; l++)
                            for (j = 0; j < f; j++)
                                for (i = 0; i < f; i++) {
                                    const uint32_t p[3] = {f * x + i, f * y + j, f * z + l};
                                    if (p[0] < in.dims[0] && p[1] < in.dims[1] && p[2] < in.dims[2]) {
                                        box += full[((size_t)p[2] * in.dims[1] + p[1]) * in.dims[0] + p[0]];
                                        cnt++;
                                    }
                                }
                        box /= cnt;
                        for (i = 0; i < 3; i++) {
                            c[i] = f * g[i] + f / 2 - 1;
                            c[i] = c[i] >= in.dims[i] ? in.dims[i] - 1 : c[i];
                        }
                        sub = full[((size_t)c[2] * in.dims[1] + c[1]) * in.dims[0] + c[0]];
                        se += (lv[((size_t)z * d[1] + y) * d[0] + x] - box) * (lv[((size_t)z * d[1] + y) * d[0] + x] - box);
                        se_sub += (sub - box) * (sub - box);
                    }
            printf("  L%u %6.1f | %6.1f", level, psnr(se, (size_t)d[0] * d[1] * d[2], range),
                   psnr(se_sub, (size_t)d[0] * d[1] * d[2], range));
            /* the low-pass is the better thumbnail where there is detail to alias */
            if (g_cases[k % NCASES].kind == VOL_NOISE || g_cases[k % NCASES].kind == VOL_CHECKER)
                assert_true(se < se_sub);
            free(lv);
        }
        printf("\n");
        free(full);
        free(file);
    }
}

/* A constant volume is the constant at every level, for several depths. */
static void test_constant(void **state)
{
    static const struct {
        unsigned type, bits;
        int64_t v;
    } cs[] = {{DCTVOL_U8, 8, 0}, {DCTVOL_U8, 8, 255}, {DCTVOL_U8, 1, 1}, {DCTVOL_U16, 16, 65535},
              {DCTVOL_U16, 12, 1234}, {DCTVOL_I16, 16, -32768}, {DCTVOL_I16, 16, 32767}, {DCTVOL_I16, 9, -77}};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
        tvol t;
        uint8_t *file;
        int32_t *full;
        size_t size, i;
        t_source ts;
        dctvol_info in;
        unsigned level;
        tvol_make(&t, VOL_CONST, 45, 31, 20, cs[k].type, cs[k].bits, cs[k].v);
        assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
        tvol_free(&t);
        /* the full decode is one constant (the quantized DC's, not always
         * the input's at 16 bits); so is every level */
        assert_int_equal(t_decode_all(file, size, &full, &in), 0);
        for (i = 0; i < (size_t)in.dims[0] * in.dims[1] * in.dims[2]; i++)
            assert_int_equal(full[i], full[0]);
        printf("constant %lld (type %u, %u bits): decoded %d at every voxel and every level\n", (long long)cs[k].v,
               cs[k].type, cs[k].bits, full[0]);
        open_dec(file, size, &ts, &in);
        for (level = 1; level <= 3; level++) {
            uint32_t d[3];
            int32_t *lv = assemble(&in, level, d);
            for (i = 0; i < (size_t)d[0] * d[1] * d[2]; i++)
                assert_int_equal(lv[i], full[0]);
            free(lv);
        }
        free(full);
        free(file);
    }
}

/* Level 3 reads the index entry and the DC segment only; a damaged AC
 * segment is invisible to it and DCTVOL_E_CRC for levels 1 and 2. */
static void test_reads_and_damage(void **state)
{
    static uint16_t cells[DCTVOL_MB_VOXELS];
    const vcase *c = &g_cases[1];
    size_t size;
    uint8_t *file = case_encode(c, &size);
    t_source ts;
    dctvol_info in;
    dctvol_mb_info mi;
    uint32_t lo[3], n[3];
    (void)state;
    open_dec(file, size, &ts, &in);
    assert_int_equal(dctvol_mb_info_get(&g_dec, 1, &mi), 0);
    assert_true(t_level_box(&in, &mi, 3, lo, n));
    ts.bytes = 0;
    ts.calls = 0;
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 3, lo, n, cells, sizeof cells), 0);
    assert_int_equal(ts.bytes, 48 + mi.dc_size);
    ts.bytes = 0;
    assert_true(t_level_box(&in, &mi, 1, lo, n));
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 1, lo, n, cells, sizeof cells), 0);
    assert_true(ts.bytes >= 48 + mi.dc_size + mi.ac_size);
    printf("macro-block 1 of %s: level 3 reads %u bytes, level 1 %llu\n", c->name, 48 + mi.dc_size,
           (unsigned long long)ts.bytes);
    /* damage the AC segment's last byte */
    file[mi.ac_offset + mi.ac_size - 1] ^= 0x5a;
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 1, lo, n, cells, sizeof cells), DCTVOL_E_CRC);
    assert_true(t_level_box(&in, &mi, 2, lo, n));
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 2, lo, n, cells, sizeof cells), DCTVOL_E_CRC);
    assert_int_equal(dctvol_decoder_error_mb(&g_dec), 1);
    assert_true(t_level_box(&in, &mi, 3, lo, n));
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 3, lo, n, cells, sizeof cells), 0);
    /* ... and a damaged DC segment is DCTVOL_E_CRC at level 3 */
    file[mi.dc_offset] ^= 0x21;
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 1, 3, lo, n, cells, sizeof cells), DCTVOL_E_CRC);
    free(file);
}

static void test_bad_args(void **state)
{
    static uint16_t cells[DCTVOL_MB_VOXELS];
    static dctvol_decoder closed;
    const vcase *c = &g_cases[0];
    size_t size;
    uint8_t *file = case_encode(c, &size);
    t_source ts;
    dctvol_info in;
    const uint32_t g0[3] = {0, 0, 0}, n[3] = {4, 4, 4};
    uint32_t lo, hi;
    (void)state;
    open_dec(file, size, &ts, &in);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, n, cells, sizeof cells), 0);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 0, g0, n, cells, sizeof cells), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 4, g0, n, cells, sizeof cells), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, NULL, n, cells, sizeof cells), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, NULL, cells, sizeof cells), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, n, NULL, sizeof cells), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, n, cells, 63), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, n, cells, 64), 0);
    assert_int_equal(dctvol_decode_mb_level(&g_dec, in.mb_total, 1, g0, n, cells, sizeof cells), DCTVOL_E_MB);
    {
        const uint32_t z[3] = {0, 4, 4}, big[3] = {33, 4, 4}, far[3] = {18, 0, 0}, farl3[3] = {6, 0, 0};
        assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, z, cells, sizeof cells), DCTVOL_E_ARG);
        assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, g0, big, cells, sizeof cells), DCTVOL_E_ARG);
        /* cells 18..21 of level 1 are centred at 36.5.., beyond macro-block
         * 0's reach (0..31, plus 4); cell 6 of level 3 at 51.5 (31 + 16) */
        assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 1, far, n, cells, sizeof cells), DCTVOL_E_ARG);
        assert_int_equal(dctvol_decode_mb_level(&g_dec, 0, 3, farl3, n, cells, sizeof cells), DCTVOL_E_ARG);
    }
    assert_int_equal(dctvol_decode_mb_level(&closed, 0, 1, g0, n, cells, sizeof cells), DCTVOL_E_STATE);
    assert_int_equal(dctvol_level_dim(61, 0), 61);
    assert_int_equal(dctvol_level_dim(61, 1), 31);
    assert_int_equal(dctvol_level_dim(61, 3), 8);
    assert_int_equal(dctvol_level_dim(61, 4), 0);
    assert_int_equal(dctvol_level_dim(UINT32_MAX, 1), 2147483648u);
    dctvol_level_owned(61, 0, 4, &lo, &hi);
    assert_true(lo > hi);
    free(file);
}

/* Ownership of the cells on many axis lengths: a partition, consistent
 * with eq. 14 on the cell's voxel. */
static void test_owned(void **state)
{
    uint32_t L;
    unsigned level;
    (void)state;
    unsigned ov;
    for (ov = 0; ov <= 3; ov += 3)
        for (L = 1; L <= 400; L++)
            for (level = 1; level <= 3; level++) {
                const uint32_t nmb = dctvol_part_count(L, ov), dim = dctvol_level_dim(L, level), f = 1u << level;
                uint32_t i, next = 0;
                for (i = 0; i < nmb; i++) {
                    uint32_t lo, hi, g, lo1, hi1;
                    dctvol_part_level_owned(L, i, ov, level, &lo, &hi);
                    if (ov) { /* the format 1 names say the same */
                        dctvol_level_owned(L, i, level, &lo1, &hi1);
                        assert_true(lo1 == lo && hi1 == hi);
                    }
                    if (lo > hi)
                        continue;
                    assert_int_equal(lo, next);
                    for (g = lo; g <= hi; g++) {
                        uint32_t v = f * g + f / 2 - 1, mb, r;
                        v = v >= L ? L - 1 : v;
                        dctvol_part_owner(L, v, ov, &mb, &r);
                        assert_int_equal(mb, i);
                    }
                    next = hi + 1;
                }
                assert_int_equal(next, dim);
            }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_owned),
        cmocka_unit_test(test_against_double),
        cmocka_unit_test(test_partition_and_quality),
        cmocka_unit_test(test_constant),
        cmocka_unit_test(test_reads_and_damage),
        cmocka_unit_test(test_bad_args),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
