/*
 * render_fixed.c - the integer path: classification, shading and ray
 * segments of one macro-block with integer arithmetic only (no float, no
 * division per sample), for processors without a floating-point unit
 * (docs/RENDER.md sections 3-4). Its set-up (render_view.c,
 * render_classify.c, dctvol__fixed_tables here) is integer-only too
 * (render_fixmath.c), so the same file, camera and transfer function give
 * the same image bits on every host.
 *
 * Number formats and precision:
 *  - maps: Q40 lines per segment (render_classify.c), read out in Q16;
 *  - gradient: e = dv * round(2^14 s_min / s) (times 2 one-sided), i.e. the
 *    world gradient times 2^15 s_min, exact integers (|e| < 2^31);
 *    |e| and 1/|e| from one integer reciprocal square root (table of 48
 *    seeds, two Newton steps: relative error about 3e-7); the normal in Q16;
 *  - opacity correction 1 - (1 - a)^step and the specular power as
 *    2^(s log2 x), with log2 and 2^x read from 257-entry tables with linear
 *    interpolation (errors 2.7e-6 and 1.8e-6 relative);
 *  - voxels stored as 16-bit opacity and 8-bit colour, as in the float path;
 *  - samples: Q16 fractions of the Q32 positions, 8 corner weights that sum
 *    to exactly 2^16, opacity and colour sums in 32 bits, compositing in Q24
 *    (uint64 products) within a macro-block.
 * On x86-64 with AVX2 (chosen at run time) the row form of classification
 * and the sums of a sample are AVX2 code; they compute the same integers as
 * the portable C (row_scalar, the sample loop's C sums), which
 * -DDCTVOL_NO_SIMD builds alone: the same image bits either way.
 * The image agrees with a double-precision reference to about 60 dB PSNR
 * (docs/RENDER.md section 7).
 */
#include <string.h>

#include "render_internal.h"

static inline unsigned clz32(uint32_t x)
{
#if defined(__GNUC__) || defined(__clang__)
    return (unsigned)__builtin_clz(x);
#else
    unsigned n = 0;
    while (!(x & 0x80000000u)) {
        x <<= 1;
        n++;
    }
    return n;
#endif
}

static inline unsigned clz64(uint64_t x)
{
#if defined(__GNUC__) || defined(__clang__)
    return (unsigned)__builtin_clzll(x);
#else
    return (x >> 32) ? clz32((uint32_t)(x >> 32)) : 32 + clz32((uint32_t)x);
#endif
}

void dctvol__fixed_tables(dctvol_renderer *r)
{
    const dctvol__xf half = dctvol__xf_q(1, 1);
    unsigned i;
    for (i = 0; i <= 256; i++) {
        /* log2(1 + i/256) in Q24 and 2^(i/256) in Q30, rounded */
        dctvol__xf l = dctvol__xf_log2(dctvol__xf_q(256 + i, 8)), e = dctvol__xf_exp2(dctvol__xf_q(i, 8));
        r->log2t[i] = (uint32_t)dctvol__xf_floor(dctvol__xf_add(dctvol__xf_ldexp(l, 24), half));
        r->exp2t[i] = (uint32_t)dctvol__xf_floor(dctvol__xf_add(dctvol__xf_ldexp(e, 30), half));
    }
    for (i = 0; i < 48; i++) {
        /* 2^30 / sqrt((i + 16.5) / 64) = 2^30 / sqrt((2i + 33) / 128), rounded */
        dctvol__xf q = dctvol__xf_div(dctvol__xf_q(1, -30), dctvol__xf_sqrt(dctvol__xf_q(2 * i + 33, 7)));
        r->rsq[i] = (uint32_t)dctvol__xf_floor(dctvol__xf_add(q, half));
    }
}

/* log2(x / 2^16) in Q24 (<= 0) for x in 1..65536. */
static inline int32_t ilog2q(const dctvol_renderer *r, uint32_t x)
{
    unsigned n = 31u - clz32(x);
    uint32_t m = x << (31u - n), idx = (m >> 23) & 255u, frac = m & 0x7fffffu;
    uint32_t l = r->log2t[idx] + (uint32_t)(((uint64_t)(r->log2t[idx + 1] - r->log2t[idx]) * frac) >> 23);
    return ((int32_t)n - 16) * (1 << 24) + (int32_t)l;
}

/* 2^(-nt / 2^24) in Q30 for nt >= 0. */
static inline uint32_t iexp2q(const dctvol_renderer *r, uint64_t nt)
{
    uint32_t sh, f, idx, frac, e;
    if (nt >= ((uint64_t)31 << 24))
        return 0;
    sh = (uint32_t)((nt + 0xffffffu) >> 24);
    f = (sh << 24) - (uint32_t)nt;
    idx = f >> 16;
    frac = f & 0xffffu;
    e = r->exp2t[idx] + (uint32_t)(((uint64_t)(r->exp2t[idx + 1] - r->exp2t[idx]) * frac) >> 16);
    return e >> sh;
}

/* x^s for x in Q16 (0..65536), s = shininess in Q16; Q16 result. */
static inline uint32_t ipow16(const dctvol_renderer *r, uint32_t x)
{
    uint64_t nt;
    if (r->spec_lut) {
        uint32_t i = x >> 6, f = x & 63u;
        if (i >= DCTVOL__SPEC_N) {
            i = DCTVOL__SPEC_N - 1;
            f = 64;
        }
        return r->spec.i[i] + (((r->spec.i[i + 1] - r->spec.i[i]) * f + 32) >> 6);
    }
    if (r->i_shin16 == 0)
        return 65536;
    if (x == 0)
        return 0;
    if (x >= 65536)
        return 65536;
    nt = ((uint64_t)(-(int64_t)ilog2q(r, x)) * (uint32_t)r->i_shin16) >> 16;
    return (iexp2q(r, nt) + (1u << 13)) >> 14;
}

/* 1 / sqrt(m) = y 2^-30 2^(sh/2 - 32) for m > 0; returns y (Q30), sets sh. */
static inline uint64_t irsqrt(const dctvol_renderer *r, uint64_t m, unsigned *sh_out)
{
    unsigned sh = clz64(m) & ~1u, it;
    uint64_t mn = m << sh, xq = mn >> 33, y = r->rsq[(mn >> 58) - 16];
    for (it = 0; it < 2; it++) {
        uint64_t y2 = (y * y) >> 30, xy2 = (y2 * xq) >> 31;
        y = (y * ((3ull << 30) - xy2)) >> 31;
    }
    *sh_out = sh;
    return y;
}

/* x / 2^16 towards zero */
static inline int64_t sdiv16(int64_t x)
{
    return x >= 0 ? x >> 16 : -((-x) >> 16);
}

/* Colour channel c (1..3) in Q16 at u in segment j: between points in
 * [0, 1], so only rounding (far below 2^23 in Q40) can leave the range. */
static inline uint32_t col16(const dctvol__map *m, unsigned j, unsigned c, int32_t u)
{
    int64_t y = m->iy[j][c] + (int64_t)(u - m->start[j]) * m->is[j][c] + (1 << 23);
    return (uint32_t)((uint64_t)(y > 0 ? y : 0) >> 24);
}

/* Map value in Q16 (0..65536) of channel c at u in segment j. */
static inline uint32_t map16(const dctvol__map *m, unsigned j, unsigned c, int32_t u)
{
    int64_t y = m->iy[j][c] + (int64_t)(u - m->start[j]) * m->is[j][c];
    if (y <= 0)
        return 0;
    if (y >= ((int64_t)1 << 40))
        return 65536;
    return (uint32_t)((y + (1 << 23)) >> 24);
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(DCTVOL_NO_SIMD)
#define DCTVOL__FX_AVX2 1
#endif

/*
 * Classification of one row of 32 voxels in integers (classify_row, AVX2
 * only), in loops of fixed length 32 over local arrays without branches:
 * C loops that compilers vectorize, and AVX2 intrinsics in 8 lanes of 32
 * bits where the compilers' code is poor (products of 32-bit operands that
 * they widen to 64-bit lanes and multiply as 64 x 64 bits). The maps and
 * the specular power beyond the table are read per voxel. Every lane
 * computes the formulas of row_scalar below exactly (the same integers;
 * roundings are rewritten as the identity (v + 2^(s-1)) >> s =
 * ((v >> (s-1)) + 1) >> 1, since compilers do not vectorize a shift of a
 * constant, and where a product's bounds allow, in 32-bit lanes, as the
 * comments at each say); lanes outside the row's voxels or transparent
 * ones compute something defined and are dropped. Compiled for AVX2 on
 * x86-64 with GNU C and chosen at run time, as lib/idct.c does; the
 * portable twin is row_scalar for every row.
 */
#if defined(__GNUC__) || defined(__clang__)
#define FX_INLINE static inline __attribute__((always_inline))
#else
#define FX_INLINE static inline
#endif

/* The constants of a classification, copied once (byte stores may alias
 * the renderer's fields). */
typedef struct fx_consts {
    int gw, shade, grad, ts, lut;
    uint32_t ex16;
    uint64_t efull, wrecip;
    int64_t amb, kd, ks;
    unsigned nl;
    int32_t x0, x1;
    int32_t L[DCTVOL_MAX_LIGHTS][3], Hv[DCTVOL_MAX_LIGHTS][3];
    int32_t wx[DCTVOL_MB];  /* x weight of the gradient: 0 outside x0..x1 */
    int32_t xp[DCTVOL_MB], xm[DCTVOL_MB]; /* index steps to the x neighbours (0 outside x0..x1) */
    int32_t x1_fix;         /* 1: x1 is the volume's high face (one-sided there) */
    int s32;                /* 1: |ambient + diffuse sum| < 2^30 in Q16 for every voxel, |ks| nl < 2^30 */
    int gw32;               /* 1: efull < 2^32 and wrecip < 2^32 */
} fx_consts;

#ifdef DCTVOL__FX_AVX2
#include <immintrin.h>

/* clz of a 32-bit x > 0 (31 for x = 0) as selects, which vectorize */
FX_INLINE unsigned vclz32(uint32_t x)
{
    unsigned n = 0, s;
    s = (x >> 16) == 0 ? 16u : 0u;
    n += s;
    x <<= s;
    s = (x >> 24) == 0 ? 8u : 0u;
    n += s;
    x <<= s;
    s = (x >> 28) == 0 ? 4u : 0u;
    n += s;
    x <<= s;
    s = (x >> 30) == 0 ? 2u : 0u;
    n += s;
    x <<= s;
    s = (x >> 31) == 0 ? 1u : 0u;
    return n + s;
}

/*
 * AVX2 helpers on 8 lanes of 32 bits: the products of the row form whose
 * operands fit in 32 bits, as the even and odd lanes' 64-bit products
 * (_mm256_mul_epu32 / _mm256_mul_epi32) cut back to 32-bit lanes. Each is
 * the same integer as the C expression it replaces, (uint32_t)((uint64_t)a
 * * b >> s) for a result below 2^32 (the bounds are at the call sites).
 */
#define FX_AVX2 static inline __attribute__((always_inline, target("avx2")))

/* (uint32_t)(((uint64_t)a * b) >> s), 0 <= s <= 32, per lane */
FX_AVX2 __m256i fx_mulshr(__m256i a, __m256i b, int s)
{
    const __m256i pe = _mm256_mul_epu32(a, b);
    const __m256i po = _mm256_mul_epu32(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(b, 32));
    return _mm256_blend_epi32(_mm256_srl_epi64(pe, _mm_cvtsi32_si128(s)), _mm256_sll_epi64(po, _mm_cvtsi32_si128(32 - s)),
                              0xaa);
}

/* (uint32_t)(((uint64_t)a * b) >> c), 0 <= c <= 63 per lane */
FX_AVX2 __m256i fx_mulshrv(__m256i a, __m256i b, __m256i c)
{
    const __m256i lo = _mm256_set1_epi64x(0xffffffff);
    const __m256i pe = _mm256_mul_epu32(a, b);
    const __m256i po = _mm256_mul_epu32(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(b, 32));
    const __m256i re = _mm256_srlv_epi64(pe, _mm256_and_si256(c, lo));
    const __m256i ro = _mm256_slli_epi64(_mm256_srlv_epi64(po, _mm256_srli_epi64(c, 32)), 32);
    return _mm256_blend_epi32(re, ro, 0xaa);
}

/* d = n0 L0 + n1 L1 + n2 L2 (64 bits; |n| <= 2^16 + 1, |L| <= 2^16), |d| if ts,
 * then d > 0 ? (d + 2^15) >> 16 : 0 (below 2^18), per lane */
FX_AVX2 __m256i fx_dot16(__m256i n0, __m256i n1, __m256i n2, int32_t L0, int32_t L1, int32_t L2, int ts)
{
    const __m256i l0 = _mm256_set1_epi32(L0), l1 = _mm256_set1_epi32(L1), l2 = _mm256_set1_epi32(L2);
    const __m256i zero = _mm256_setzero_si256(), half = _mm256_set1_epi64x(32768);
    __m256i de = _mm256_add_epi64(_mm256_add_epi64(_mm256_mul_epi32(n0, l0), _mm256_mul_epi32(n1, l1)),
                                  _mm256_mul_epi32(n2, l2));
    __m256i dd = _mm256_add_epi64(_mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(n0, 32), l0),
                                                   _mm256_mul_epi32(_mm256_srli_epi64(n1, 32), l1)),
                                  _mm256_mul_epi32(_mm256_srli_epi64(n2, 32), l2));
    if (ts) {
        const __m256i se = _mm256_cmpgt_epi64(zero, de), so = _mm256_cmpgt_epi64(zero, dd);
        de = _mm256_sub_epi64(_mm256_xor_si256(de, se), se);
        dd = _mm256_sub_epi64(_mm256_xor_si256(dd, so), so);
    }
    de = _mm256_and_si256(_mm256_srli_epi64(_mm256_add_epi64(de, half), 16), _mm256_cmpgt_epi64(de, zero));
    dd = _mm256_and_si256(_mm256_srli_epi64(_mm256_add_epi64(dd, half), 16), _mm256_cmpgt_epi64(dd, zero));
    return _mm256_blend_epi32(de, _mm256_slli_epi64(dd, 32), 0xaa);
}

#define FX_LD(p) _mm256_loadu_si256((const __m256i *)(const void *)(p))
#define FX_ST(p, v) _mm256_storeu_si256((__m256i *)(void *)(p), (v))

/*
 * The row form (AVX2 only): the same integers as row_scalar (the portable
 * twin), lane by lane; the loops the compiler vectorizes well are C, the
 * products of 32-bit operands are the helpers above.
 */
__attribute__((target("avx2"))) static void classify_row(const dctvol_renderer *r, const fx_consts *k,
                                                         const uint16_t *row, const uint16_t *ryp, const uint16_t *rym,
                                                         const uint16_t *rzp, const uint16_t *rzm, int32_t wy,
                                                         int32_t wz, const uint8_t nz[DCTVOL_MB], uint16_t *alpha,
                                                         uint8_t (*rgb)[3], uint32_t *mask)
{
    const dctvol__map *am = &r->map;
    const unsigned bshift = am->bshift;
    const int32_t x0 = k->x0, x1 = k->x1;
    uint32_t g[DCTVOL_MB], col[3][DCTVOL_MB], a16[DCTVOL_MB], any = 0, bits = 0;
    int32_t e0[DCTVOL_MB], e1[DCTVOL_MB], e2[DCTVOL_MB], t[DCTVOL_MB + 2];
    uint64_t m2[DCTVOL_MB];
    uint32_t sh[DCTVOL_MB], xq[DCTVOL_MB], mz[DCTVOL_MB]; /* mz: all ones where m2 != 0 */
    uint32_t ry[DCTVOL_MB]; /* 1/sqrt < 2^31 in Q30: the products below are 32 x 32 -> 64 bits */
    int32_t x;
    unsigned c, l;

    /* the maps: opacity g (Q16), colour (Q16); the segment per voxel, then,
     * when every candidate voxel is in one segment (the common case), its
     * lines for the whole row in vector loops, else voxel by voxel */
    {
        unsigned seg[DCTVOL_MB], j0 = DCTVOL__MAPSEG;
        int uniform = 1;
        for (x = 0; x < DCTVOL_MB; x++)
            seg[x] = DCTVOL__MAPSEG; /* none */
        for (x = x0; x <= x1; x++) {
            const int32_t u = row[x];
            unsigned j;
            if (!nz[x])
                continue;
            j = am->bucket[u >> bshift];
            while (u >= am->start[j + 1])
                j++;
            if (am->zero[j])
                continue;
            seg[x] = j;
            uniform &= j0 == DCTVOL__MAPSEG || j == j0;
            j0 = j;
        }
        if (j0 == DCTVOL__MAPSEG) {
            *mask = 0;
            return;
        }
        if (uniform) {
            const int64_t st = am->start[j0];
            const int64_t y0 = am->iy[j0][0], s0 = am->is[j0][0], y1 = am->iy[j0][1], s1 = am->is[j0][1],
                          y2 = am->iy[j0][2], s2 = am->is[j0][2], y3 = am->iy[j0][3], s3 = am->is[j0][3];
            uint32_t in[DCTVOL_MB];
            for (x = 0; x < DCTVOL_MB; x++)
                in[x] = seg[x] == j0;
            for (x = 0; x < DCTVOL_MB; x++) {
                /* map16 and col16 of lib/render_fixed.c's helpers, per lane */
                const int64_t d = (int64_t)row[x] - st;
                const int64_t a = y0 + d * s0, c1 = y1 + d * s1 + (1 << 23), c2 = y2 + d * s2 + (1 << 23),
                              c3 = y3 + d * s3 + (1 << 23);
                const uint32_t gv = a <= 0 ? 0u : a >= ((int64_t)1 << 40) ? 65536u : (uint32_t)((a + (1 << 23)) >> 24);
                g[x] = in[x] ? gv : 0u;
                col[0][x] = (uint32_t)((uint64_t)(c1 > 0 ? c1 : 0) >> 24);
                col[1][x] = (uint32_t)((uint64_t)(c2 > 0 ? c2 : 0) >> 24);
                col[2][x] = (uint32_t)((uint64_t)(c3 > 0 ? c3 : 0) >> 24);
            }
        } else {
            for (x = 0; x < DCTVOL_MB; x++)
                g[x] = col[0][x] = col[1][x] = col[2][x] = 0;
            for (x = x0; x <= x1; x++) {
                const int32_t u = row[x];
                const unsigned j = seg[x];
                if (j == DCTVOL__MAPSEG)
                    continue;
                g[x] = map16(am, j, 0, u);
                if (g[x] == 0)
                    continue;
                col[0][x] = col16(am, j, 1, u);
                col[1][x] = col16(am, j, 2, u);
                col[2][x] = col16(am, j, 3, u);
            }
        }
        for (x = 0; x < DCTVOL_MB; x++)
            any |= g[x];
    }
    if (!any) {
        *mask = 0;
        return;
    }
    /* gradient e = dv * weight (central; one-sided at the faces, where the
     * neighbour index repeats the voxel: t pads the row with its ends, and
     * the high face is fixed below, since the padding voxel past it is not
     * the repeated voxel after lossy coding) */
    if (!k->grad)
        for (x = 0; x < DCTVOL_MB; x++) {
            e0[x] = e1[x] = e2[x] = 0;
            m2[x] = 0;
            ry[x] = sh[x] = xq[x] = mz[x] = 0;
        }
    else {
        for (x = 0; x < DCTVOL_MB; x++)
            t[x + 1] = row[x];
        t[0] = row[0];
        t[DCTVOL_MB + 1] = row[DCTVOL_MB - 1];
        for (x = 0; x < DCTVOL_MB; x++) {
            e0[x] = (t[x + 2] - t[x]) * k->wx[x];
            e1[x] = ((int32_t)ryp[x] - (int32_t)rym[x]) * wy;
            e2[x] = ((int32_t)rzp[x] - (int32_t)rzm[x]) * wz;
        }
        if (k->x1_fix)
            e0[x1] = ((int32_t)row[x1] - (int32_t)row[x1 - 1]) * k->wx[x1];
        for (x = 0; x < DCTVOL_MB; x++)
            m2[x] = (uint64_t)((int64_t)e0[x] * e0[x]) + (uint64_t)((int64_t)e1[x] * e1[x]) +
                    (uint64_t)((int64_t)e2[x] * e2[x]);
        /* irsqrt(m2): the seed from the table, then two Newton steps */
        {
            /* xq < 2^31; y < 2^31 (from below: y (3 - x y^2) / 2 <= 1 / sqrt(x), x >= 1/4), so
             * y^2 >> 30 < 2^32, and x y^2 stays near 2^30: 3 2^30 - xy2 does not wrap */
            uint32_t idx[DCTVOL_MB], y[DCTVOL_MB];
            uint64_t s64[DCTVOL_MB];
            for (x = 0; x < DCTVOL_MB; x++) /* one instruction a lane beats selects in vectors */
                s64[x] = clz64(m2[x] | (m2[x] == 0)) & ~1u;
            for (x = 0; x < DCTVOL_MB; x++) {
                const uint64_t mn = (m2[x] | (m2[x] == 0)) << s64[x];
                xq[x] = (uint32_t)(mn >> 33);
                idx[x] = (uint32_t)(mn >> 58) - 16u;
                mz[x] = m2[x] ? 0xffffffffu : 0u;
                sh[x] = m2[x] ? (uint32_t)s64[x] : 0u;
            }
            for (x = 0; x < DCTVOL_MB; x++)
                y[x] = r->rsq[idx[x]];
            for (x = 0; x < DCTVOL_MB; x += 8) {
                const __m256i c3 = _mm256_set1_epi32(-(1 << 30)) /* the bits of 3 2^30 */, q = FX_LD(xq + x);
                __m256i yv = FX_LD(y + x);
                int it;
                for (it = 0; it < 2; it++) {
                    const __m256i y2 = fx_mulshr(yv, yv, 30), xy2 = fx_mulshr(y2, q, 31);
                    yv = fx_mulshr(yv, _mm256_sub_epi32(c3, xy2), 31);
                }
                FX_ST(ry + x, _mm256_and_si256(yv, FX_LD(mz + x)));
            }
        }
    }
    if (k->gw) {
        /* g *= min(1, |e| / efull): sqrt(m2) = sqrt(x) 2^(32 - sh/2), sqrt(x) = x y in Q30,
         * where x 2^31 = xq = (m2 << sh) >> 33 (0 where m2 = 0, with ry) */
        const uint64_t efull = k->efull, wrecip = k->wrecip;
        if (k->gw32) {
            /* efull < 2^32, wrecip < 2^32: sq < 2^31; mag = sq << (2 - h) (h <= 2) may pass
             * 2^32, then it is >= efull (big); else mag fits in 32 bits; mag * wrecip
             * and g w (g <= 2^16, w < 2^16) are 32 x 32-bit products */
            const __m256i ef = _mm256_set1_epi32((int)(uint32_t)efull), wr = _mm256_set1_epi32((int)(uint32_t)wrecip);
            const __m256i one = _mm256_set1_epi32(1), two = _mm256_set1_epi32(2), three = _mm256_set1_epi32(3);
            const __m256i c16 = _mm256_set1_epi32(65536), c15 = _mm256_set1_epi32(65535), rh = _mm256_set1_epi32(32768);
            const __m256i lim = _mm256_set1_epi32(1 << 30);
            for (x = 0; x < DCTVOL_MB; x += 8) {
                const __m256i sq = fx_mulshr(FX_LD(xq + x), FX_LD(ry + x), 31);
                const __m256i h = _mm256_srli_epi32(FX_LD(sh + x), 1), nz2 = FX_LD(mz + x);
                const __m256i low = _mm256_cmpgt_epi32(three, h); /* h <= 2 */
                const __m256i up = _mm256_sllv_epi32(sq, _mm256_sub_epi32(two, _mm256_min_epu32(h, two)));
                const __m256i dn = _mm256_srli_epi32(
                    _mm256_add_epi32(_mm256_srlv_epi32(sq, _mm256_sub_epi32(_mm256_max_epu32(h, three), three)), one),
                    1);
                /* up >= 2^32: sq >= 2^(30 + h) = 2^30 << h */
                const __m256i low01 = _mm256_cmpgt_epi32(two, h); /* h <= 1: the shift may overflow */
                const __m256i ovf =
                    _mm256_and_si256(low01, _mm256_cmpeq_epi32(_mm256_max_epu32(sq, _mm256_sllv_epi32(lim, h)), sq));
                const __m256i mag = _mm256_and_si256(_mm256_blendv_epi8(dn, up, low), nz2);
                const __m256i ge = _mm256_or_si256(_mm256_and_si256(ovf, nz2),
                                                   _mm256_cmpeq_epi32(_mm256_max_epu32(mag, ef), mag));
                const __m256i w = _mm256_blendv_epi8(fx_mulshr(mag, wr, 32), c16, ge);
                const __m256i gv = FX_LD(g + x);
                const __m256i gm = _mm256_srli_epi32(_mm256_add_epi32(_mm256_mullo_epi32(gv, w), rh), 16);
                FX_ST(g + x, _mm256_blendv_epi8(gv, gm, _mm256_cmpeq_epi32(_mm256_min_epu32(w, c15), w)));
            }
        } else
            for (x = 0; x < DCTVOL_MB; x++) {
                const uint64_t sq = ((uint64_t)xq[x] * ry[x]) >> 31;
                const unsigned h = sh[x] >> 1;
                /* (sq + 2^(h-3)) >> (h-2) = ((sq >> (h-3)) + 1) >> 1: no shift of a constant,
                 * which compilers do not vectorize */
                const uint64_t up = sq << (h <= 2 ? 2 - h : 0);
                const uint64_t dn = ((sq >> (h >= 3 ? h - 3 : 0)) + 1) >> 1;
                const uint64_t mag = m2[x] == 0 ? 0 : h <= 2 ? up : dn;
                const uint64_t w = mag >= efull ? 65536 : (mag * wrecip) >> 32;
                g[x] = w < 65536 ? (g[x] * (uint32_t)w + 32768u) >> 16 : g[x];
            }
    }
    /* opacity correction 1 - (1 - g)^step = 1 - 2^(step log2(1 - g)) */
    if (k->ex16 == 65536) {
        for (x = 0; x < DCTVOL_MB; x++)
            a16[x] = g[x] >= 65536 ? 65535u : (g[x] * 65535u + 32768u) >> 16;
    } else {
        /* 32-bit lanes where the products allow (the same integers as ilog2q and iexp2q):
         * v <= 2^16 has n + 1 bits, so the fraction m & (2^23 - 1) of m = v 2^(31-n) is
         * vl 2^(31-n), vl the n - 8 bits of v below the table index (none for n <= 8):
         * (dl (vl 2^(31-n))) >> 23 = (dl vl) >> (n - 8), dl vl < 2^17 2^8 */
        uint32_t li[DCTVOL_MB], vl[DCTVOL_MB], vs[DCTVOL_MB], lt0[DCTVOL_MB], lt1[DCTVOL_MB], ei[DCTVOL_MB];
        uint32_t ef[DCTVOL_MB], es[DCTVOL_MB], et0[DCTVOL_MB], et1[DCTVOL_MB], big[DCTVOL_MB], nlg[DCTVOL_MB];
        int32_t ln[DCTVOL_MB];
        const uint32_t ex16 = k->ex16;
        for (x = 0; x < DCTVOL_MB; x++) {
            /* ilog2q(65536 - g) for g < 65536 */
            const uint32_t v = g[x] >= 65536 ? 1u : 65536u - g[x], n = 31u - vclz32(v), m = v << (31u - n);
            const uint32_t s8 = n >= 8 ? n - 8 : 0u;
            ln[x] = (int32_t)n - 16;
            li[x] = (m >> 23) & 255u;
            vs[x] = s8;
            vl[x] = v & ((1u << s8) - 1u);
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            lt0[x] = r->log2t[li[x]];
            lt1[x] = r->log2t[li[x] + 1];
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            const uint32_t lv = lt0[x] + (((lt1[x] - lt0[x]) * vl[x]) >> vs[x]);
            /* -lg = -(ln 2^24 + lv) in 0..2^28 */
            nlg[x] = (uint32_t)(-(ln[x] * (1 << 24) + (int32_t)lv));
        }
        for (x = 0; x < DCTVOL_MB; x += 8) {
            /* nt = (nlg ex16) >> 16, a 32 x 32 -> 64-bit product; nt >= 31 2^24 is
             * (nlg ex16) >> 32 >= 31 2^8, and else nt < 2^29 */
            const __m256i nv = FX_LD(nlg + x), e16 = _mm256_set1_epi32((int)ex16);
            const __m256i bg = _mm256_cmpgt_epi32(fx_mulshr(nv, e16, 32), _mm256_set1_epi32(31 * 256 - 1));
            /* iexp2q(nt) */
            const __m256i ntc = _mm256_andnot_si256(bg, fx_mulshr(nv, e16, 16));
            const __m256i sv = _mm256_srli_epi32(_mm256_add_epi32(ntc, _mm256_set1_epi32(0xffffff)), 24);
            const __m256i f = _mm256_sub_epi32(_mm256_slli_epi32(sv, 24), ntc);
            FX_ST(big + x, bg);
            FX_ST(es + x, sv);
            FX_ST(ei + x, _mm256_srli_epi32(f, 16));
            FX_ST(ef + x, _mm256_and_si256(f, _mm256_set1_epi32(0xffff)));
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            et0[x] = r->exp2t[ei[x]];
            et1[x] = r->exp2t[ei[x] + 1];
        }
        for (x = 0; x < DCTVOL_MB; x += 8) {
            /* et1 - et0 < 2^22, ef < 2^16 */
            const __m256i t0 = FX_LD(et0 + x);
            FX_ST(et0 + x, _mm256_add_epi32(t0, fx_mulshr(_mm256_sub_epi32(FX_LD(et1 + x), t0), FX_LD(ef + x), 16)));
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            const uint32_t e = et0[x];
            /* a30 in 0..2^30; (a30 65535 + 2^29) >> 30 in 32 bits: with a30 = q 2^14 + rr,
             * it is q + ((rr 2^16 + 2^29 + 2^30 - a30) >> 30) - 1, the sum below 2^32 */
            const uint32_t a30 = (1u << 30) - (big[x] ? 0u : e >> es[x]);
            const uint32_t t2 = ((a30 & 0x3fffu) << 16) + (1u << 29) + ((1u << 30) - a30);
            a16[x] = g[x] >= 65536 ? 65535u : (a30 >> 14) + (t2 >> 30) - 1u;
        }
    }
    for (x = 0; x < DCTVOL_MB; x++) {
        a16[x] = g[x] == 0 ? 0u : a16[x];
        bits |= (uint32_t)(a16[x] != 0) << x;
    }
    bits &= (x1 == 31 ? 0xffffffffu : (1u << (x1 + 1)) - 1u) & ~((1u << x0) - 1u);
    for (x = x0; x <= x1; x++)
        alpha[x] = (uint16_t)((bits >> x) & 1u ? a16[x] : 0u);
    *mask = bits;
    if (!bits)
        return;
    if (k->shade) {
        int32_t n0[DCTVOL_MB], n1[DCTVOL_MB], n2[DCTVOL_MB];
        uint32_t diff[DCTVOL_MB], spec[DCTVOL_MB], hq[DCTVOL_MAX_LIGHTS][DCTVOL_MB];
        /* n = -e / |e| in Q16: (((|e| ry) >> (45 - sh/2)) + 1) >> 1 <= 2^16 + 1 with |e| < 2^31,
         * ry < 2^31 (0 where |e| = 0: nothing from the lights there) */
        for (x = 0; x < DCTVOL_MB; x += 8) {
            const __m256i one = _mm256_set1_epi32(1), zero = _mm256_setzero_si256(), yv = FX_LD(ry + x);
            const __m256i s1 = _mm256_sub_epi32(_mm256_set1_epi32(45), _mm256_srli_epi32(FX_LD(sh + x), 1));
            const __m256i f0 = FX_LD(e0 + x), f1 = FX_LD(e1 + x), f2 = FX_LD(e2 + x);
            const __m256i v0 = _mm256_srli_epi32(_mm256_add_epi32(fx_mulshrv(_mm256_abs_epi32(f0), yv, s1), one), 1);
            const __m256i v1 = _mm256_srli_epi32(_mm256_add_epi32(fx_mulshrv(_mm256_abs_epi32(f1), yv, s1), one), 1);
            const __m256i v2 = _mm256_srli_epi32(_mm256_add_epi32(fx_mulshrv(_mm256_abs_epi32(f2), yv, s1), one), 1);
            /* -v where e > 0, else v */
            FX_ST(n0 + x, _mm256_sign_epi32(v0, _mm256_sub_epi32(zero, f0)));
            FX_ST(n1 + x, _mm256_sign_epi32(v1, _mm256_sub_epi32(zero, f1)));
            FX_ST(n2 + x, _mm256_sign_epi32(v2, _mm256_sub_epi32(zero, f2)));
            FX_ST(diff + x, zero);
            FX_ST(spec + x, zero);
        }
        /* n.l and n.h in 64 bits (|n| <= 2^16 + 1, |l| <= 2^16), |.| if two-sided; a light
         * adds (n.l + 2^15) >> 16 < 65540 to diff */
        for (l = 0; l < k->nl; l++) {
            const int32_t L0 = k->L[l][0], L1 = k->L[l][1], L2 = k->L[l][2];
            const int32_t H0 = k->Hv[l][0], H1 = k->Hv[l][1], H2 = k->Hv[l][2];
            for (x = 0; x < DCTVOL_MB; x += 8) {
                const __m256i a0 = FX_LD(n0 + x), a1 = FX_LD(n1 + x), a2 = FX_LD(n2 + x);
                FX_ST(diff + x, _mm256_add_epi32(FX_LD(diff + x), fx_dot16(a0, a1, a2, L0, L1, L2, k->ts)));
                FX_ST(hq[l] + x, fx_dot16(a0, a1, a2, H0, H1, H2, k->ts));
            }
        }
        /* x^shininess: the table, or log and exp per voxel beyond it (<= 2^16 a light) */
        for (l = 0; l < k->nl; l++) {
            if (k->lut) {
                uint32_t ti[DCTVOL_MB], tf[DCTVOL_MB], s0[DCTVOL_MB], s1[DCTVOL_MB];
                for (x = 0; x < DCTVOL_MB; x++) {
                    const uint32_t i = hq[l][x] >> 6;
                    ti[x] = i >= DCTVOL__SPEC_N ? DCTVOL__SPEC_N - 1 : i;
                    tf[x] = i >= DCTVOL__SPEC_N ? 64u : hq[l][x] & 63u;
                }
                for (x = 0; x < DCTVOL_MB; x++) {
                    s0[x] = r->spec.i[ti[x]];
                    s1[x] = r->spec.i[ti[x] + 1];
                }
                for (x = 0; x < DCTVOL_MB; x++)
                    spec[x] += s0[x] + (((s1[x] - s0[x]) * tf[x] + 32) >> 6);
            } else {
                for (x = x0; x <= x1; x++)
                    if ((bits >> x) & 1u)
                        spec[x] += ipow16(r, hq[l][x]);
            }
        }
        if (k->s32) {
            /* |k| < 2^30 and |ks| nl < 2^30 (classify_all): with diff, spec, col >= 0,
             * sdiv16(kd diff) = sign(kd) ((|kd| diff) >> 16), likewise ks spec and col k,
             * all below 2^30 */
            const __m256i amb = _mm256_set1_epi32((int32_t)k->amb), zero = _mm256_setzero_si256();
            const __m256i akd = _mm256_set1_epi32((int32_t)(k->kd < 0 ? -k->kd : k->kd));
            const __m256i aks = _mm256_set1_epi32((int32_t)(k->ks < 0 ? -k->ks : k->ks));
            const __m256i c16 = _mm256_set1_epi32(65536);
            const int nkd = k->kd < 0, nks = k->ks < 0;
            for (x = 0; x < DCTVOL_MB; x += 8) {
                const __m256i nzm = FX_LD(mz + x);
                __m256i t1 = fx_mulshr(FX_LD(diff + x), akd, 16), sp = fx_mulshr(FX_LD(spec + x), aks, 16), kv, ka;
                t1 = nkd ? _mm256_sub_epi32(zero, t1) : t1;
                sp = nks ? _mm256_sub_epi32(zero, sp) : sp;
                kv = _mm256_blendv_epi8(amb, _mm256_add_epi32(amb, t1), nzm);
                sp = _mm256_and_si256(sp, nzm);
                ka = _mm256_abs_epi32(kv);
                for (c = 0; c < 3; c++) {
                    const __m256i p = _mm256_sign_epi32(fx_mulshr(FX_LD(col[c] + x), ka, 16), kv);
                    FX_ST(col[c] + x, _mm256_min_epi32(_mm256_max_epi32(_mm256_add_epi32(p, sp), zero), c16));
                }
            }
        } else
            for (x = 0; x < DCTVOL_MB; x++) {
                const int64_t kx = m2[x] ? k->amb + sdiv16(k->kd * (int64_t)diff[x]) : k->amb;
                const int64_t sp = m2[x] ? sdiv16(k->ks * (int64_t)spec[x]) : 0;
                for (c = 0; c < 3; c++) {
                    int64_t v = sdiv16((int64_t)col[c][x] * kx) + sp;
                    v = v > 0 ? v : 0;
                    col[c][x] = (uint32_t)(v < 65536 ? v : 65536);
                }
            }
    }
    for (x = x0; x <= x1; x++)
        if ((bits >> x) & 1u) {
            uint8_t *o = rgb[x];
            o[0] = (uint8_t)((col[0][x] * 255u + 32768u) >> 16);
            o[1] = (uint8_t)((col[1][x] * 255u + 32768u) >> 16);
            o[2] = (uint8_t)((col[2][x] * 255u + 32768u) >> 16);
        }
}

#endif /* DCTVOL__FX_AVX2 */

/*
 * The voxel-by-voxel form of a row, skipping transparent voxels early: the
 * portable twin, and with AVX2 the form for rows with few candidates.
 */
static void row_scalar(const dctvol_renderer *r, const fx_consts *kc, const uint16_t *vox, int32_t base, int32_t yp,
                       int32_t ym, int32_t zp, int32_t zm, int32_t wy, int32_t wz, const uint8_t nz[DCTVOL_MB],
                       uint16_t *alpha, uint8_t (*rgb)[3], uint32_t *mask)
{
    const dctvol__map *am = &r->map;
    const int gw = kc->gw, shade = kc->shade, grad = kc->grad, ts = kc->ts;
    const uint32_t ex16 = kc->ex16;
    const uint64_t efull = kc->efull, wrecip = kc->wrecip;
    const int64_t amb = kc->amb, kd = kc->kd, ks = kc->ks;
    const unsigned nl = kc->nl, bshift = am->bshift;
    const int32_t x0 = kc->x0, x1 = kc->x1;
    const int32_t *xp = kc->xp, *xm = kc->xm, *wx = kc->wx;
    uint32_t bits = 0;
    int32_t x;
    unsigned l, c;
    for (x = x0; x <= x1; x++) {
        const int32_t i = base + x;
        int32_t u, e0 = 0, e1 = 0, e2 = 0;
        unsigned j, sh = 0;
        uint32_t g, a16, col[3];
        uint64_t m2 = 0, ry = 0;
        if (!nz[x])
            continue;
        u = vox[i];
        j = am->bucket[u >> bshift];
        while (u >= am->start[j + 1])
            j++;
        if (am->zero[j])
            continue;
        g = map16(am, j, 0, u);
        if (g == 0)
            continue;
        if (grad) {
            e0 = ((int32_t)vox[i + xp[x]] - (int32_t)vox[i - xm[x]]) * wx[x];
            e1 = ((int32_t)vox[i + yp] - (int32_t)vox[i - ym]) * wy;
            e2 = ((int32_t)vox[i + zp] - (int32_t)vox[i - zm]) * wz;
            m2 = (uint64_t)((int64_t)e0 * e0) + (uint64_t)((int64_t)e1 * e1) + (uint64_t)((int64_t)e2 * e2);
            if (m2)
                ry = irsqrt(r, m2, &sh);
        }
        if (gw) {
            uint64_t mag = 0, w;
            if (m2) {
                /* sqrt(m2) = sqrt(x) 2^(32 - sh/2), sqrt(x) = x y in Q30 */
                uint64_t sq = (((m2 << sh) >> 33) * ry) >> 31;
                unsigned h = sh >> 1;
                mag = h <= 2 ? sq << (2 - h) : (sq + ((uint64_t)1 << (h - 3))) >> (h - 2);
            }
            w = mag >= efull ? 65536 : (mag * wrecip) >> 32;
            if (w < 65536)
                g = (uint32_t)((g * w + 32768) >> 16);
            if (g == 0)
                continue;
        }
        if (g >= 65536) {
            a16 = 65535;
        } else if (ex16 == 65536) {
            a16 = (g * 65535u + 32768u) >> 16;
        } else {
            uint64_t nt = ((uint64_t)(-(int64_t)ilog2q(r, 65536u - g)) * ex16) >> 16;
            uint64_t a30 = (1u << 30) - iexp2q(r, nt);
            a16 = (uint32_t)((a30 * 65535u + (1u << 29)) >> 30);
        }
        if (a16 == 0)
            continue;
        alpha[i] = (uint16_t)a16;
        bits |= 1u << x;
        col[0] = col16(am, j, 1, u);
        col[1] = col16(am, j, 2, u);
        col[2] = col16(am, j, 3, u);
        if (shade) {
            int64_t k = amb, spec = 0, v;
            if (m2) {
                /* n = -e / |e| in Q16 */
                const unsigned s = 46u - (sh >> 1);
                const uint64_t half = (uint64_t)1 << (s - 1);
                int64_t n0 = (int64_t)(((uint64_t)(e0 < 0 ? -e0 : e0) * ry + half) >> s);
                int64_t n1 = (int64_t)(((uint64_t)(e1 < 0 ? -e1 : e1) * ry + half) >> s);
                int64_t n2 = (int64_t)(((uint64_t)(e2 < 0 ? -e2 : e2) * ry + half) >> s);
                int64_t diff = 0;
                n0 = e0 > 0 ? -n0 : n0;
                n1 = e1 > 0 ? -n1 : n1;
                n2 = e2 > 0 ? -n2 : n2;
                for (l = 0; l < nl; l++) {
                    int64_t d = n0 * kc->L[l][0] + n1 * kc->L[l][1] + n2 * kc->L[l][2];
                    int64_t h = n0 * kc->Hv[l][0] + n1 * kc->Hv[l][1] + n2 * kc->Hv[l][2];
                    if (ts) { /* two-sided: |n.l|, |n.h| */
                        d = d < 0 ? -d : d;
                        h = h < 0 ? -h : h;
                    }
                    if (d > 0)
                        diff += (d + 32768) >> 16;
                    spec += ipow16(r, h > 0 ? (uint32_t)((h + 32768) >> 16) : 0u);
                }
                k += sdiv16(kd * diff);
                spec = sdiv16(ks * spec);
            }
            for (c = 0; c < 3; c++) {
                v = sdiv16((int64_t)col[c] * k) + spec;
                v = v > 0 ? v : 0;
                col[c] = (uint32_t)(v < 65536 ? v : 65536);
            }
        }
        {
            uint8_t *o = rgb[i];
            o[0] = (uint8_t)((col[0] * 255u + 32768u) >> 16);
            o[1] = (uint8_t)((col[1] * 255u + 32768u) >> 16);
            o[2] = (uint8_t)((col[2] * 255u + 32768u) >> 16);
        }
    }
    *mask = bits;
}

/* All rows of the macro-block's voxels: with vec, rows of more than
 * ROW_SPARSE candidate voxels in the row form, the others voxel by voxel
 * (measured on the shared volumes: the row form costs about as much as 8
 * to 12 voxels of the other). */
#define ROW_SPARSE 10
FX_INLINE void classify_all(dctvol_renderer *r, int vec)
{
    const uint16_t *vox = r->w.v.vox;
    uint16_t *alpha = r->w.c.alpha;
    uint8_t(*rgb)[3] = r->w.c.rgb;
    fx_consts k;
    int32_t x, y, z;
    unsigned l, c;

#ifndef DCTVOL__FX_AVX2
    (void)vec;
#endif
    k.gw = (int)r->gw;
    k.shade = (int)r->shade;
    k.grad = k.gw || k.shade;
    k.ts = (int)r->two_sided;
    k.lut = r->spec_lut;
    k.ex16 = (uint32_t)r->i_ex16;
    k.efull = r->i_efull;
    k.wrecip = r->i_wrecip;
    k.amb = r->i_amb;
    k.kd = r->i_kd;
    k.ks = r->i_ks;
    k.nl = r->nlights;
    k.x0 = r->v0[0];
    k.x1 = r->v1[0];
    for (l = 0; l < DCTVOL_MAX_LIGHTS; l++)
        for (c = 0; c < 3; c++) {
            k.L[l][c] = l < k.nl ? r->i_light[l][c] : 0;
            k.Hv[l][c] = l < k.nl ? r->i_half[l][c] : 0;
        }
    for (x = 0; x < DCTVOL_MB; x++)
        k.wx[x] = x < k.x0 || x > k.x1 ? 0 : r->gd[0][x] == 2 ? r->i_grad[0] : r->gd[0][x] == 1 ? 2 * r->i_grad[0] : 0;
    for (x = 0; x < DCTVOL_MB; x++) {
        const int in = x >= k.x0 && x <= k.x1;
        k.xp[x] = in ? r->gp[0][x] : 0;
        k.xm[x] = in ? r->gm[0][x] : 0;
    }
    k.x1_fix = r->gd[0][k.x1] == 1 && k.x1 > k.x0;
    /* |k| <= |amb| + |kd| nl 65540 / 2^16 + 1: a light adds (|n.l| + 2^15) / 2^16 < 65540;
     * the specular sum is at most nl 2^16 */
    k.s32 = (uint64_t)(k.amb < 0 ? -k.amb : k.amb) + ((uint64_t)(k.kd < 0 ? -k.kd : k.kd) * k.nl * 65540 >> 16) + 1 <
                ((uint64_t)1 << 30) &&
            (uint64_t)(k.ks < 0 ? -k.ks : k.ks) * k.nl < ((uint64_t)1 << 30);
    k.gw32 = k.efull < ((uint64_t)1 << 32) && k.wrecip < ((uint64_t)1 << 32);
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        const int32_t zp = r->gp[2][z], zm = r->gm[2][z];
        const int32_t wz = r->gd[2][z] == 2 ? r->i_grad[2] : r->gd[2][z] == 1 ? 2 * r->i_grad[2] : 0;
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            const int32_t base = (z * DCTVOL_MB + y) * DCTVOL_MB, yp = r->gp[1][y], ym = r->gm[1][y];
            const int32_t wy = r->gd[1][y] == 2 ? r->i_grad[1] : r->gd[1][y] == 1 ? 2 * r->i_grad[1] : 0;
            const uint16_t *row = vox + base;
            const uint32_t need = r->mask[z * DCTVOL_MB + y]; /* dctvol__live_rows */
            uint8_t nz[DCTVOL_MB];
            memset(alpha + base + k.x0, 0, (size_t)(k.x1 - k.x0 + 1) * sizeof *alpha);
            r->mask[z * DCTVOL_MB + y] = 0;
            if (!need || !dctvol__row_flags(r, row, nz))
                continue;
#ifdef DCTVOL__FX_AVX2
            if (vec) {
                unsigned n = 0;
                for (x = 0; x < DCTVOL_MB; x++)
                    n += nz[x];
                if (n > ROW_SPARSE) {
                    classify_row(r, &k, row, row + yp, row - ym, row + zp, row - zm, wy, wz, nz, alpha + base,
                                 rgb + base, &r->mask[z * DCTVOL_MB + y]);
                    continue;
                }
            }
#endif
            row_scalar(r, &k, vox, base, yp, ym, zp, zm, wy, wz, nz, alpha, rgb, &r->mask[z * DCTVOL_MB + y]);
        }
    }
}

#ifdef DCTVOL__FX_AVX2
__attribute__((target("avx2"))) static void classify_avx2(dctvol_renderer *r)
{
    classify_all(r, 1);
}
#endif

/* The portable twin: every row voxel by voxel. */
static void classify_scalar(dctvol_renderer *r)
{
    classify_all(r, 0);
}

/*
 * The portable twin: the same numbers voxel by voxel, skipping transparent
 * voxels early (what a processor without wide vectors wants). As in the
 * row form, constants are copied to locals first (byte stores may alias
 * them).
 */
/*
 * Opacity and shaded colour of the voxels the macro-block's cells use, in
 * integers: the row form with AVX2, else the voxel-by-voxel form; the same
 * bits (tests/test_golden.c on every host; make test-nosimd on x86-64).
 */
void dctvol__classify_fixed(dctvol_renderer *r)
{
#ifdef DCTVOL__FX_AVX2
    if (__builtin_cpu_supports("avx2")) {
        classify_avx2(r);
        return;
    }
#endif
    classify_scalar(r);
}

/* Accumulation buffer (x / 65535) to Q24 and back. */
static inline uint32_t in24(uint16_t b)
{
    return (uint32_t)(((uint64_t)b * 16777472u + 32768u) >> 16);
}

static inline uint16_t out16(uint32_t x)
{
    uint64_t v = ((uint64_t)x * 65535u + (1u << 23)) >> 24;
    return (uint16_t)(v > 65535 ? 65535 : v);
}

/* Corner weights of a cell from Q16 fractions; they sum to 2^16 exactly.
 * Order: x fastest, then y, then z. */
static inline void weights16(uint32_t fx, uint32_t fy, uint32_t fz, uint32_t w[8])
{
    uint32_t w11 = (uint32_t)(((uint64_t)fy * fz + 32768u) >> 16);
    uint32_t w10 = fy - w11, w01 = fz - w11, w00 = 65536u - fy - fz + w11, h;
    h = (uint32_t)(((uint64_t)w00 * fx + 32768u) >> 16);
    w[0] = w00 - h;
    w[1] = h;
    h = (uint32_t)(((uint64_t)w10 * fx + 32768u) >> 16);
    w[2] = w10 - h;
    w[3] = h;
    h = (uint32_t)(((uint64_t)w01 * fx + 32768u) >> 16);
    w[4] = w01 - h;
    w[5] = h;
    h = (uint32_t)(((uint64_t)w11 * fx + 32768u) >> 16);
    w[6] = w11 - h;
    w[7] = h;
}

/* 2^48 / (65535 * 255), rounded: colour sums to Q24 */
#define RGB_TO_Q24 16843266u

#ifdef DCTVOL__FX_AVX2
/*
 * The opacity and colour sums of one sample with AVX2: the same integers
 * as the sample loop's C (weights16, then the eight corners), lane k the
 * corner k. The corners' 16-bit opacities and 3-byte colours are read as
 * 32-bit words (gathers); the bytes past the last voxel's are still inside
 * the renderer (rgb follows alpha, and the voxel union is longer than both).
 * Products and sums wrap modulo 2^32 as in C (they do not overflow).
 */
__attribute__((target("avx2"))) static inline void fx_sums(const uint16_t *alpha, const uint8_t (*rgb)[3],
                                                            const int32_t off[8], int32_t i, uint32_t fx, uint32_t fy, uint32_t fz,
                                                            uint32_t s[4])
{
    const uint32_t w11 = (uint32_t)(((uint64_t)fy * fz + 32768u) >> 16);
    const uint32_t w10 = fy - w11, w01 = fz - w11, w00 = 65536u - fy - fz + w11;
    /* the yz weights in the low halves of 64-bit lanes, h = (w fx + 2^15) >> 16 in 64 bits */
    const __m256i wyz = _mm256_cvtepu32_epi64(_mm_setr_epi32((int)w00, (int)w10, (int)w01, (int)w11));
    const __m256i hv = _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epu32(wyz, _mm256_set1_epi32((int)fx)),
                                                          _mm256_set1_epi64x(32768)),
                                         16);
    const __m256i hd = _mm256_shuffle_epi32(hv, 0xa0); /* h in both halves */
    const __m256i wt = _mm256_blend_epi32(_mm256_sub_epi32(wyz, hd), hd, 0xaa);
    const __m256i idx = _mm256_add_epi32(_mm256_set1_epi32(i), FX_LD(off));
    const __m256i m8 = _mm256_set1_epi32(255);
    const __m256i av = _mm256_and_si256(_mm256_i32gather_epi32((const int *)(const void *)alpha, idx, 2),
                                        _mm256_set1_epi32(0xffff));
    const __m256i cv = _mm256_i32gather_epi32((const int *)(const void *)rgb,
                                              _mm256_add_epi32(idx, _mm256_add_epi32(idx, idx)), 1);
    const __m256i a = _mm256_srli_epi32(_mm256_add_epi32(_mm256_mullo_epi32(wt, av), _mm256_set1_epi32(128)), 8);
    const __m256i pr = _mm256_mullo_epi32(a, _mm256_and_si256(cv, m8));
    const __m256i pg = _mm256_mullo_epi32(a, _mm256_and_si256(_mm256_srli_epi32(cv, 8), m8));
    const __m256i pb = _mm256_mullo_epi32(a, _mm256_and_si256(_mm256_srli_epi32(cv, 16), m8));
    const __m256i h3 = _mm256_hadd_epi32(_mm256_hadd_epi32(a, pr), _mm256_hadd_epi32(pg, pb));
    _mm_storeu_si128((__m128i *)(void *)s, _mm_add_epi32(_mm256_castsi256_si128(h3), _mm256_extracti128_si256(h3, 1)));
}
#endif

/* Front-to-back compositing of the segments of every ray of rc: the walk
 * (render_ray.h) stops at each sample in a cell that is not transparent;
 * with vec, the sums of a sample by fx_sums. */
FX_INLINE void segments_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc, int vec)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *alpha = r->w.c.alpha;
    const uint8_t(*rgb)[3] = (const uint8_t(*)[3])r->w.c.rgb;
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    const uint32_t term16 = r->term16, term24 = r->term24;
    const int32_t off[8] = {0, dx, dy, dx + dy, dz, dx + dz, dy + dz, dx + dy + dz}; /* the corners, as weights16 */
    dctvol__walker g;
    uint64_t ns = 0;
    int32_t px, py;

#ifndef DCTVOL__FX_AVX2
    (void)vec;
    (void)off;
#endif
    dctvol__walker_init(r, &g);
    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            dctvol__walk w;
            uint32_t acc, cr, cg, cb;
            if (pix[3] >= term16 || !dctvol__walk_begin(r, &g, &ray, &w) || !dctvol__walk_next(r, &g, &w))
                continue;
            cr = in24(pix[0]);
            cg = in24(pix[1]);
            cb = in24(pix[2]);
            acc = in24(pix[3]);
            do {
                uint32_t A, R, G, B;
                uint64_t T, A24;
#ifdef DCTVOL__FX_AVX2
                if (vec) {
                    uint32_t sums[4];
                    fx_sums(alpha, rgb, off, w.i, dctvol__frac(w.lx, w.cx, g.sh, 16), dctvol__frac(w.ly, w.cy, g.sh, 16),
                            dctvol__frac(w.lz, w.cz, g.sh, 16), sums);
                    A = sums[0];
                    R = sums[1];
                    G = sums[2];
                    B = sums[3];
                } else
#endif
                {
                    /* the 8 corners, written out (sums of exact integers: any order) */
                    const int32_t i = w.i, j1 = i + dx, j2 = i + dy, j3 = i + dx + dy, j4 = i + dz, j5 = i + dx + dz,
                                  j6 = i + dy + dz, j7 = i + dx + dy + dz;
                    uint32_t wt[8];
                    weights16(dctvol__frac(w.lx, w.cx, g.sh, 16), dctvol__frac(w.ly, w.cy, g.sh, 16),
                              dctvol__frac(w.lz, w.cz, g.sh, 16), wt);
                    {
                        const uint32_t a0 = (wt[0] * alpha[i] + 128u) >> 8, a1 = (wt[1] * alpha[j1] + 128u) >> 8,
                                       a2 = (wt[2] * alpha[j2] + 128u) >> 8, a3 = (wt[3] * alpha[j3] + 128u) >> 8,
                                       a4 = (wt[4] * alpha[j4] + 128u) >> 8, a5 = (wt[5] * alpha[j5] + 128u) >> 8,
                                       a6 = (wt[6] * alpha[j6] + 128u) >> 8, a7 = (wt[7] * alpha[j7] + 128u) >> 8;
#define DCTVOL__SUM(c)                                                                                      \
    (((a0 * rgb[i][c] + a1 * rgb[j1][c]) + (a2 * rgb[j2][c] + a3 * rgb[j3][c])) +                              \
     ((a4 * rgb[j4][c] + a5 * rgb[j5][c]) + (a6 * rgb[j6][c] + a7 * rgb[j7][c])))
                        A = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7)); /* Q8 * (65535 = 1) */
                        R = DCTVOL__SUM(0);
                        G = DCTVOL__SUM(1);
                        B = DCTVOL__SUM(2);
#undef DCTVOL__SUM
                    }
                }
                /* acc <= 2^24 stays true: A24 is clamped to 1 (the rounding of
                 * the eight corner terms may add a few units) */
                T = (1u << 24) - acc;
                A24 = ((uint64_t)A * 65537u + 32768u) >> 16;
                A24 = A24 > (1u << 24) ? (1u << 24) : A24;
                cr += (uint32_t)((T * (((uint64_t)R * RGB_TO_Q24 + (1u << 31)) >> 32) + (1u << 23)) >> 24);
                cg += (uint32_t)((T * (((uint64_t)G * RGB_TO_Q24 + (1u << 31)) >> 32) + (1u << 23)) >> 24);
                cb += (uint32_t)((T * (((uint64_t)B * RGB_TO_Q24 + (1u << 31)) >> 32) + (1u << 23)) >> 24);
                acc += (uint32_t)((T * A24 + (1u << 23)) >> 24);
                ns++;
                dctvol__walk_step(&g, &w, 1);
            } while (acc < term24 && dctvol__walk_next(r, &g, &w));
            pix[0] = out16(cr);
            pix[1] = out16(cg);
            pix[2] = out16(cb);
            pix[3] = out16(acc);
        }
    }
    r->stats.samples += ns;
}

#ifdef DCTVOL__FX_AVX2
__attribute__((target("avx2"))) static void segments_avx2(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    segments_fixed(r, t, rc, 1);
}
#endif

/* The sample loop: the sums with AVX2, else the portable C; the same bits. */
void dctvol__segments_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
#ifdef DCTVOL__FX_AVX2
    if (__builtin_cpu_supports("avx2")) {
        segments_avx2(r, t, rc);
        return;
    }
#endif
    segments_fixed(r, t, rc, 0);
}

/* MIP: the 16-bit value shown for a sample value v (value - vmin, Q16);
 * monotone in v. */
static inline uint32_t mip16(const dctvol_renderer *r, uint32_t v)
{
    int64_t d = (int64_t)v - r->mip_i0;
    uint32_t m;
    if (d <= 0)
        return 0;
    if (d >= r->mip_d1)
        return 65535;
    m = (uint32_t)((d * r->mip_iscale + ((int64_t)1 << 39)) >> 40);
    return m > 65535 ? 65535 : m;
}

uint32_t dctvol__mip_map_fixed(const dctvol_renderer *r, int32_t u)
{
    return mip16(r, (uint32_t)u << 16);
}

/* Maximum intensity projection of the segments of rc (r->bmax holds the
 * bricks' shown values, dctvol__mb_classify). Samples in a 4^3
 * brick whose largest voxel cannot raise the pixel are skipped. */
void dctvol__mip_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *vox = r->w.v.vox;
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    dctvol__walker g;
    uint64_t ns = 0;
    int32_t px, py;

    dctvol__walker_init(r, &g);
    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            dctvol__walk w;
            uint32_t best = 0, cur = pix[0];
            int any = 0;
            if (!dctvol__walk_begin(r, &g, &ray, &w))
                continue;
            while (dctvol__walk_next_mip(r, &g, &w, cur)) {
                const int32_t i = w.i;
                uint32_t wt[8], v;
                weights16(dctvol__frac(w.lx, w.cx, g.sh, 16), dctvol__frac(w.ly, w.cy, g.sh, 16), dctvol__frac(w.lz, w.cz, g.sh, 16),
                          wt);
                /* value in Q16: the weights sum to 2^16, voxels are below 2^16 */
                v = wt[0] * vox[i] + wt[1] * vox[i + dx] + wt[2] * vox[i + dy] + wt[3] * vox[i + dy + dx] +
                    wt[4] * vox[i + dz] + wt[5] * vox[i + dz + dx] + wt[6] * vox[i + dz + dy] +
                    wt[7] * vox[i + dz + dy + dx];
                if (v > best || !any) {
                    uint32_t m16;
                    best = v;
                    any = 1;
                    m16 = mip16(r, v);
                    cur = m16 > cur ? m16 : cur;
                }
                dctvol__walk_step(&g, &w, 1);
            }
            ns += (uint64_t)(w.k1 - w.k0 + 1);
            if (cur > pix[0])
                pix[0] = pix[1] = pix[2] = (uint16_t)cur;
            pix[3] = 65535;
        }
    }
    r->stats.samples += ns;
}
