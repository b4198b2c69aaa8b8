/*
 * test_encode.c - the encoder's kernels (lib/fdct.c, lib/encode_block.c,
 * lib/encode.c) against independent references.
 *
 *  - dctvol__fdct16, portable, AVX2 and AVX-512 (those the CPU has): bit for bit
 *    dctvol__fdct (memcmp of the doubles), on random blocks of every
 *    range up to the full int16 one, extremes, constants, impulses, read
 *    in place with row and plane strides of a larger array; and within
 *    1e-9 of the block norm of the double matrix reference
 *    dctvol_fdct_double.
 *  - dctvol__quantize and dctvol__fdct_quant, every code path: exactly
 *    round(f / step) by division (computed here) for every coefficient,
 *    on transformed blocks at scales 1/64 to 1024 and 8, 12, 16 bits, and
 *    on coefficients made to lie on and within a few units in the last
 *    place of the rounding boundaries k + 1/2 (where the reciprocal alone
 *    would be wrong), and of 2^20 steps.
 *  - The all-zero-AC bound: random near-constant blocks whose AC energy is
 *    just below the encoder's bound quantize to all-zero AC.
 *  - Through dctvol_encode: the statistics' sum(x^2) equals the exact sum
 *    computed here, for every type (the conversion kernels); a voxel out
 *    of range anywhere (first, last, in a vector's lanes or the tail of a
 *    chunk) gives DCTVOL_E_VOXEL.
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
#include "internal.h"
#include "encode.h"
#include "util.h"

static uint64_t g_seed = 0x1234567887654321ull;

static int32_t rnd_range(int32_t lo, int32_t hi)
{
    return lo + (int32_t)(t_rand(&g_seed) % (uint64_t)(hi - lo + 1));
}

/* A block of int16 voxels of kind k at p with strides ys, zs. */
static void make_block(int16_t *p, size_t ys, size_t zs, unsigned k)
{
    unsigned x, y, z;
    int32_t r = k % 4 == 0 ? 32767 : k % 4 == 1 ? 2047 : k % 4 == 2 ? 127 : 3;
    int32_t c = rnd_range(-32768 + r, 32767 - r);
    for (z = 0; z < 8; z++)
        for (y = 0; y < 8; y++)
            for (x = 0; x < 8; x++) {
                int32_t v;
                switch ((k / 4) % 6) {
                case 0: /* uniform noise */
                    v = c + rnd_range(-r, r);
                    break;
                case 1: /* extremes */
                    v = (t_rand(&g_seed) & 1) ? 32767 : -32768;
                    break;
                case 2: /* checker of extremes */
                    v = ((x + y + z) & 1) ? 32767 : -32768;
                    break;
                case 3: /* constant */
                    v = c;
                    break;
                case 4: /* impulse */
                    v = (x == k % 8 && y == (k / 3) % 8 && z == (k / 7) % 8) ? c + r : c;
                    break;
                default: /* smooth ramp plus a little noise */
                    v = c + (int32_t)((x + 2 * y + 3 * z) * r / 42) + rnd_range(-1, 1);
                    break;
                }
                v = v < -32768 ? -32768 : v > 32767 ? 32767 : v;
                p[z * zs + y * ys + x] = (int16_t)v;
            }
}

static void test_fdct16(void **state)
{
    enum { YS = 37, ZS = 37 * 41 };
    static int16_t big[8 * ZS];
    unsigned k, simd, n, exact = 0;
    double maxrel = 0;
    (void)state;
    for (k = 0; k < 4000; k++) {
        int32_t blk[512];
        double ref[512], dbl[512], in[512], out[512], norm = 0;
        size_t ys = k & 1 ? YS : 8, zs = k & 1 ? ZS : 64;
        int16_t *p = big + (k & 1 ? 3 + (k % 5) : 0);
        unsigned x, y, z;
        make_block(p, ys, zs, k);
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++)
                for (x = 0; x < 8; x++) {
                    blk[(z * 8 + y) * 8 + x] = p[z * zs + y * ys + x];
                    in[(z * 8 + y) * 8 + x] = p[z * zs + y * ys + x];
                }
        dctvol__fdct(blk, ref);
        dctvol_fdct_double(in, dbl);
        for (n = 0; n < 512; n++)
            norm += in[n] * in[n];
        norm = sqrt(norm) + 1;
        for (n = 0; n < 512; n++) {
            double d = fabs(ref[n] - dbl[n]) / norm;
            maxrel = d > maxrel ? d : maxrel;
        }
        for (simd = 0; simd <= (unsigned)dctvol__enc_simd(); simd++) {
            dctvol__fdct16(p, ys, zs, out, (int)simd);
            if (memcmp(out, ref, sizeof ref) != 0)
                fail_msg("block %u (kind %u), %s: not the bits of dctvol__fdct", k, k % 24,
                         simd == 2 ? "AVX-512" : simd ? "AVX2" : "portable");
            exact++;
        }
    }
    print_message("fdct16: %u transforms bit-identical to dctvol__fdct (%s); dctvol__fdct within %.2g of the "
                  "block norm of dctvol_fdct_double\n",
                  exact,
                  dctvol__enc_simd() >= 2 ? "portable, AVX2, AVX-512"
                  : dctvol__enc_simd()    ? "portable and AVX2; no AVX-512 here"
                                          : "portable; no AVX2 here",
                  maxrel);
    assert_true(maxrel < 1e-9);
}

/* ---- quantization --------------------------------------------------------------------- */

static int32_t div_round(double f, double qeff)
{
    double t = f / qeff;
    return (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
}

static int dummy_read(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    (void)ctx;
    (void)z;
    (void)nz;
    (void)dst;
    return DCTVOL_E_IO;
}

static void init_enc(dctvol__enc *e, dctvol_encoder_io *io, unsigned type, unsigned bits, double s, unsigned qbits)
{
    dctvol_enc_params p;
    memset(&p, 0, sizeof p);
    memset(io, 0, sizeof *io);
    p.dims[0] = p.dims[1] = p.dims[2] = 8;
    p.type = type;
    p.bits = bits;
    p.scale = s;
    p.qbits = qbits;
    io->read_slices = dummy_read;
    assert_int_equal(dctvol__enc_init(e, &p, NULL, DCTVOL_FORMAT_MAJOR, io), 0);
}

/* q and nz against the division, for f. Returns the non-zero count. */
static unsigned check_quant(const dctvol__enc *e, const double f[512], const int32_t q[512], const uint64_t nz[8],
                            const char *what)
{
    unsigned n, cnt = 0;
    for (n = 1; n < 512; n++) {
        int32_t want = div_round(f[n], e->qeff[n]);
        int set = (int)((nz[n >> 6] >> (n & 63)) & 1u);
        if (set != (want != 0) || (set && q[n] != want))
            fail_msg("%s: coefficient %u = %.17g, step %.17g: got %s%d, want %d", what, n, f[n], e->qeff[n],
                     set ? "" : "(unset) ", set ? q[n] : 0, want);
        cnt += set;
    }
    if (nz[0] & 1u)
        fail_msg("%s: the DC's bit is set", what);
    return cnt;
}

static void test_quantize(void **state)
{
    static const double scales[] = {1.0 / 64, 0.37, 1.0, 8.0, 1024.0};
    static const unsigned bitsv[] = {8, 12, 16};
    unsigned si, bi, k, simd, nonzero = 0, runs = 0;
    (void)state;
    for (bi = 0; bi < 3; bi++)
        for (si = 0; si < 5; si++) {
            dctvol__enc e;
            dctvol_encoder_io io;
            unsigned type = bitsv[bi] == 8 ? DCTVOL_U8 : DCTVOL_I16;
            init_enc(&e, &io, type, bitsv[bi], scales[si], 0);
            for (k = 0; k < 300; k++) {
                int16_t blk[512];
                double f[512], g[512];
                int32_t q[512];
                uint64_t nz[8];
                unsigned n;
                int32_t hi = (1 << (bitsv[bi] - 1)) - 1;
                make_block(blk, 8, 64, k);
                for (n = 0; n < 512; n++) /* into the depth's range */
                    blk[n] = (int16_t)((int32_t)blk[n] * (hi + 1) / 32768);
                {
                    int32_t b32[512];
                    for (n = 0; n < 512; n++)
                        b32[n] = blk[n];
                    dctvol__fdct(b32, g);
                }
                for (simd = 0; simd <= (unsigned)dctvol__enc_simd(); simd++) {
                    char what[80];
                    snprintf(what, sizeof what, "%u bits, s = %g, block %u, %s fdct_quant", bitsv[bi], scales[si], k,
                             simd ? "AVX2" : "portable");
                    memset(q, 0x55, sizeof q);
                    dctvol__fdct_quant(&e, blk, 8, 64, f, q, nz, (int)simd);
                    assert_memory_equal(f, g, sizeof f);
                    nonzero += check_quant(&e, g, q, nz, what);
                    snprintf(what, sizeof what, "%u bits, s = %g, block %u, %s quantize", bitsv[bi], scales[si], k,
                             simd ? "AVX2" : "portable");
                    dctvol__quantize(&e, g, q, nz, (int)simd);
                    check_quant(&e, g, q, nz, what);
                    runs += 2;
                }
            }
        }
    print_message("quantize: %u blocks, %u non-zero coefficients, each the division's\n", runs, nonzero);
}

/* Coefficients on and a few ulps around k + 1/2 steps, and around 2^20. */
static void test_quantize_boundaries(void **state)
{
    static const double scales[] = {1.0 / 64, 0.3, 1.0, 3.7, 1024.0};
    unsigned si, simd, total = 0, round_up = 0;
    (void)state;
    for (si = 0; si < 5; si++) {
        dctvol__enc e;
        dctvol_encoder_io io;
        unsigned rep;
        init_enc(&e, &io, DCTVOL_U16, 16, scales[si], 12);
        for (rep = 0; rep < 40; rep++) {
            double f[512];
            int32_t q[512];
            uint64_t nz[8];
            unsigned n;
            f[0] = 0;
            for (n = 1; n < 512; n++) {
                double k = (double)(t_rand(&g_seed) % 2000) - 1000;
                double t;
                int ulps = (int)(t_rand(&g_seed) % 9) - 4, i;
                if (rep % 4 == 3)
                    k = (t_rand(&g_seed) & 1 ? 1 : -1) * (1048576.0 + (double)(t_rand(&g_seed) % 5) - 2);
                else if (rep % 4 == 2)
                    k = (double)(t_rand(&g_seed) % 3) - 1; /* around +-0.5 and +-1.5 */
                t = (k + (k < 0 ? -0.5 : 0.5)) * e.qeff[n];
                for (i = 0; i < (ulps < 0 ? -ulps : ulps); i++)
                    t = nextafter(t, ulps < 0 ? -HUGE_VAL : HUGE_VAL);
                f[n] = t;
                round_up += div_round(t, e.qeff[n]) != (int32_t)k;
            }
            for (simd = 0; simd <= (unsigned)dctvol__enc_simd(); simd++) {
                char what[64];
                snprintf(what, sizeof what, "boundaries, s = %g, %s", scales[si], simd ? "AVX2" : "portable");
                dctvol__quantize(&e, f, q, nz, (int)simd);
                check_quant(&e, f, q, nz, what);
                total += 511;
            }
        }
    }
    print_message("quantize: %u coefficients within 4 ulps of a rounding boundary (%u of them round away), each "
                  "the division's\n",
                  total, round_up);
    assert_true(round_up > 0);
}

/* Near-constant blocks below the energy bound quantize to all-zero AC. */
static void test_zero_bound(void **state)
{
    static const double scales[] = {1.0, 4.0, 8.0, 64.0};
    unsigned si, k, below = 0;
    (void)state;
    for (si = 0; si < 4; si++) {
        dctvol__enc e;
        dctvol_encoder_io io;
        init_enc(&e, &io, DCTVOL_U16, 12, scales[si], 0);
        assert_true(e.skip_e512 > 0);
        for (k = 0; k < 3000; k++) {
            int16_t blk[512];
            double f[512];
            int32_t q[512];
            uint64_t nz[8];
            int64_t s = 0, s2 = 0, e512;
            int32_t c = rnd_range(-2000, 2000), amp = 1 + (int32_t)(k % 40);
            unsigned n, hits = 1 + (unsigned)(t_rand(&g_seed) % 64), w;
            for (n = 0; n < 512; n++)
                blk[n] = (int16_t)c;
            for (n = 0; n < hits; n++)
                blk[t_rand(&g_seed) % 512] = (int16_t)(c + rnd_range(-amp, amp));
            for (n = 0; n < 512; n++) {
                s += blk[n];
                s2 += (int64_t)blk[n] * blk[n];
            }
            e512 = 512 * s2 - s * s;
            if ((double)e512 >= e.skip_e512)
                continue;
            below++;
            dctvol__fdct_quant(&e, blk, 8, 64, f, q, nz, 0);
            for (w = 0; w < 8; w++)
                if (nz[w])
                    fail_msg("s = %g, block %u: energy %g below the bound %g, yet AC coefficients quantize non-zero",
                             scales[si], k, (double)e512 / 512, e.skip_e512 / 512);
        }
    }
    print_message("zero bound: %u near-constant blocks below the bound, all AC zero\n", below);
    assert_true(below > 1000);
}

/* ---- through the encoder ---------------------------------------------------------------- */

static int enc_stats(const void *vox, const uint32_t dims[3], unsigned type, unsigned bits, dctvol_enc_stats *st)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_volume mv;
    void *ws;
    int r;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, dims, sizeof p.dims);
    p.type = type;
    p.bits = bits;
    mv.voxels = vox;
    memcpy(mv.dims, dims, sizeof mv.dims);
    mv.type = type;
    memset(&io, 0, sizeof io);
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.workspace_size = dctvol_encoder_workspace_size(&p);
    ws = malloc(io.workspace_size);
    io.workspace = ws;
    r = dctvol_encode(&p, &io, st);
    free(ws);
    return r;
}

static void test_encoder_sums_and_range(void **state)
{
    static const uint32_t shapes[][3] = {{37, 33, 35}, {5000, 1, 3}, {1, 1, 1}, {16, 16, 9}, {4099, 2, 1}};
    static const unsigned types[][2] = {{DCTVOL_U8, 8}, {DCTVOL_U8, 5}, {DCTVOL_U16, 16}, {DCTVOL_U16, 12},
                                        {DCTVOL_I16, 16}, {DCTVOL_I16, 12}};
    unsigned si, ti, bad_runs = 0;
    (void)state;
    for (si = 0; si < sizeof shapes / sizeof shapes[0]; si++)
        for (ti = 0; ti < sizeof types / sizeof types[0]; ti++) {
            const uint32_t *d = shapes[si];
            unsigned type = types[ti][0], bits = types[ti][1];
            size_t n = (size_t)d[0] * d[1] * d[2], i, vb = type == DCTVOL_U8 ? 1 : 2;
            uint8_t *vox = (uint8_t *)malloc(n * vb);
            int32_t lo = type == DCTVOL_I16 ? -(1 << (bits - 1)) : 0;
            int32_t hi = type == DCTVOL_I16 ? (1 << (bits - 1)) - 1 : (1 << bits) - 1;
            long double sum = 0;
            dctvol_enc_stats st;
            size_t where[6];
            unsigned w;
            assert_non_null(vox);
            for (i = 0; i < n; i++) {
                int32_t v = i % 7 == 0 ? hi : i % 11 == 0 ? lo : rnd_range(lo, hi);
                if (type == DCTVOL_U8)
                    vox[i] = (uint8_t)v;
                else if (type == DCTVOL_U16)
                    ((uint16_t *)(void *)vox)[i] = (uint16_t)v;
                else
                    ((int16_t *)(void *)vox)[i] = (int16_t)v;
                sum += (long double)v * v;
            }
            assert_int_equal(enc_stats(vox, d, type, bits, &st), 0);
            if ((long double)st.sum_sq != sum)
                fail_msg("%ux%ux%u type %u bits %u: sum_sq %.17g, want %.17Lg", d[0], d[1], d[2], type, bits,
                         st.sum_sq, sum);
            /* one voxel out of range, at several places */
            where[0] = 0;
            where[1] = n - 1;
            where[2] = n / 2;
            where[3] = n > 17 ? 17 : 0;
            where[4] = n > 4096 + 5 ? 4096 + 5 : n - 1;
            where[5] = n > 31 ? n - 31 : 0;
            for (w = 0; w < 6; w++) {
                size_t at = where[w];
                uint8_t save[2];
                int r;
                if (type != DCTVOL_I16 && bits == (type == DCTVOL_U8 ? 8u : 16u))
                    break; /* every value of the type is legal */
                memcpy(save, vox + at * vb, vb);
                if (type == DCTVOL_U8)
                    vox[at] = (uint8_t)(hi + 1);
                else if (type == DCTVOL_U16)
                    ((uint16_t *)(void *)vox)[at] = (uint16_t)(hi + 1);
                else if (bits < 16)
                    ((int16_t *)(void *)vox)[at] = (int16_t)(w & 1 ? hi + 1 : lo - 1);
                else {
                    memcpy(vox + at * vb, save, vb);
                    break;
                }
                r = enc_stats(vox, d, type, bits, &st);
                if (r != DCTVOL_E_VOXEL) {
                    print_message("%ux%ux%u type %u bits %u, bad voxel at %zu: %s\n", d[0], d[1], d[2], type, bits,
                                  at, dctvol_strerror(r));
                    bad_runs++;
                }
                memcpy(vox + at * vb, save, vb);
            }
            free(vox);
        }
    assert_int_equal(bad_runs, 0);
}

/* ---- quantization profiles (dctvol_encode_tuned) ------------------------------------------ */

static int32_t g_tcoef[DCTVOL_MB_BLOCKS][512];

static void keep_tcoef(void *ctx, unsigned b, const int32_t coef[512])
{
    (void)ctx;
    memcpy(g_tcoef[b], coef, sizeof g_tcoef[b]);
}

/* F of section 6 for a quantized value: sign(fq) floor((|fq| Q + 128) / 256). */
static int64_t spec_dequant(int64_t fq, uint32_t qstep)
{
    int64_t a = fq < 0 ? -fq : fq;
    a = (a * qstep + 128) / 256;
    return fq < 0 ? -a : a;
}

/*
 * A 32^3 volume (one macro-block, every 8^3 block real voxels) coded with
 * flat or Table I steps and dead zones 0, 51 and 127 (the largest): every
 * coefficient the decoder reads equals sign(f) floor(|f| / step + 1/2 - dz),
 * f from the double-precision DCT of the block (dctvol_fdct_double), the DC
 * rounded; a coefficient within 1e-7 steps of its rounding boundary may go
 * either way (the encoder's transform is not the double one) and is counted.
 * The header's steps are Table I's DC step on every plane for flat steps.
 * One thread and two give the same bytes; tunings out of range are refused.
 */
static void test_tuning(void **state)
{
    static const unsigned dzs[] = {0, DCTVOL_DEAD_ZONE_MSE, DCTVOL_DEAD_ZONE_MAX};
    static const unsigned types[][2] = {{DCTVOL_U8, 8}, {DCTVOL_U16, 12}, {DCTVOL_I16, 16}};
    static const double scales[] = {1.0 / 64, 1.0, 8.0};
    unsigned ti, si, di, st, kind;
    uint64_t checked = 0, near = 0, lowered = 0;
    (void)state;
    for (ti = 0; ti < 3; ti++)
        for (kind = 0; kind < 2; kind++)
            for (st = 0; st < 2; st++)
                for (si = 0; si < 3; si++)
                    for (di = 0; di < 3; di++) {
                        dctvol_enc_tuning tu;
                        tvol t;
                        uint8_t *f1, *f2;
                        size_t n1, n2;
                        dctvol_info info;
                        t_source ts;
                        dctvol_source src;
                        unsigned c, b;
                        double dz = dzs[di] / 256.0;
                        tvol_make(&t, kind ? VOL_SMOOTH : VOL_NOISE, 32, 32, 32, types[ti][0], types[ti][1],
                                  (int64_t)(ti * 7 + kind * 3 + si));
                        tu.steps = st ? DCTVOL_STEPS_FLAT : DCTVOL_STEPS_PAPER;
                        tu.dead_zone = dzs[di];
                        assert_int_equal(t_encode_tuned(&t, scales[si], &tu, NULL, 0, &f1, &n1), 0);
                        assert_int_equal(t_encode_tuned(&t, scales[si], &tu, NULL, 2, &f2, &n2), 0);
                        assert_true(n1 == n2 && memcmp(f1, f2, n1) == 0);
                        free(f2);
                        t_source_init(&ts, &src, f1, n1);
                        {
                            static dctvol_decoder dec;
                            assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
                            assert_int_equal(dctvol_decoder_info(&dec, &info), 0);
                            for (c = 0; c < DCTVOL_QPLANES; c++)
                                assert_int_equal(info.qstep[c], dctvol__qstep(st ? 0 : c, scales[si], types[ti][1]));
                            assert_int_equal(dctvol__decode_mb_coefs(&dec, 0, keep_tcoef, NULL), 0);
                        }
                        for (b = 0; b < 64; b++) {
                            double in[512], f[512];
                            unsigned x, y, z, n;
                            for (z = 0; z < 8; z++)
                                for (y = 0; y < 8; y++)
                                    for (x = 0; x < 8; x++) {
                                        size_t g = ((size_t)(8 * (b / 16) + z) * 32 + 8 * (b / 4 % 4) + y) * 32 +
                                                   8 * (b % 4) + x;
                                        in[(z * 8 + y) * 8 + x] = (double)t.v[g] - info.level_shift;
                                    }
                            dctvol_fdct_double(in, f);
                            for (n = 0; n < 512; n++) {
                                uint32_t q = info.qstep[st ? 0 : dctvol__plane_of[n]];
                                double u = fabs(f[n]) / (q / 256.0), k = n ? floor(u + 0.5 - dz) : floor(u + 0.5);
                                double frac = u + 0.5 - (n ? dz : 0) - k; /* distance above the boundary */
                                int64_t want = spec_dequant(f[n] < 0 ? -(int64_t)k : (int64_t)k, q);
                                checked++;
                                if (n && k < floor(u + 0.5))
                                    lowered++;
                                if (g_tcoef[b][n] == want)
                                    continue;
                                if (frac < 1e-7 || frac > 1 - 1e-7) {
                                    near++;
                                    continue;
                                }
                                fail_msg("type %u kind %u steps %u s %g dz %u block %u coef %u: f = %.9g step %u: "
                                         "got %d, want %lld",
                                         ti, kind, st, scales[si], dzs[di], b, n, f[n], q, g_tcoef[b][n],
                                         (long long)want);
                            }
                        }
                        free(f1);
                        tvol_free(&t);
                    }
    print_message("tuning: %llu coefficients as the double DCT and the dead-zone rule give (%llu of them lowered "
                  "by the dead zone, %llu within 1e-7 of a boundary)\n",
                  (unsigned long long)checked, (unsigned long long)lowered, (unsigned long long)near);
    assert_true(lowered > 0);
    assert_true(near * 100000 < checked);
    {
        dctvol_enc_tuning tu;
        tvol t;
        uint8_t *f1;
        size_t n1;
        tvol_make(&t, VOL_NOISE, 9, 9, 9, DCTVOL_U8, 8, 1);
        tu.steps = 2;
        tu.dead_zone = 0;
        assert_int_equal(t_encode_tuned(&t, 1, &tu, NULL, 0, &f1, &n1), DCTVOL_E_ARG);
        tu.steps = DCTVOL_STEPS_FLAT;
        tu.dead_zone = DCTVOL_DEAD_ZONE_MAX + 1;
        assert_int_equal(t_encode_tuned(&t, 1, &tu, NULL, 0, &f1, &n1), DCTVOL_E_ARG);
        assert_int_equal(t_encode_tuned(&t, 1, &tu, NULL, 2, &f1, &n1), DCTVOL_E_ARG);
        tvol_free(&t);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fdct16),
        cmocka_unit_test(test_quantize),
        cmocka_unit_test(test_quantize_boundaries),
        cmocka_unit_test(test_zero_bound),
        cmocka_unit_test(test_encoder_sums_and_range),
        cmocka_unit_test(test_tuning),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
