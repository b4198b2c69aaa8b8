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
 * Classification of one row of 32 voxels in integers, in loops of fixed
 * length 32 over local arrays without branches, which compilers vectorize
 * (the maps and the specular power beyond the table are read per voxel).
 * Every lane computes the formulas of classify_scalar below exactly (the
 * same integers; two roundings are rewritten as the identity
 * (v + 2^(s-1)) >> s = ((v >> (s-1)) + 1) >> 1, since compilers do not
 * vectorize a shift of a constant); lanes outside the row's voxels or
 * transparent ones compute something defined and are dropped. Compiled for
 * AVX2 on x86-64 with GNU C and chosen at run time, as lib/idct.c does.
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
    int k32;                /* 1: |ambient + diffuse sum| < 2^31 in Q16 for every voxel */
    int gw32;               /* 1: efull <= 2^32 and wrecip < 2^32 */
} fx_consts;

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

FX_INLINE void classify_row(const dctvol_renderer *r, const fx_consts *k, const uint16_t *row, const uint16_t *ryp,
                            const uint16_t *rym, const uint16_t *rzp, const uint16_t *rzm, int32_t wy, int32_t wz,
                            const uint8_t nz[DCTVOL_MB], uint16_t *alpha, uint8_t (*rgb)[3], uint32_t *mask)
{
    const dctvol__map *am = &r->map;
    const unsigned bshift = am->bshift;
    const int32_t x0 = k->x0, x1 = k->x1;
    uint32_t g[DCTVOL_MB], col[3][DCTVOL_MB], a16[DCTVOL_MB], any = 0, bits = 0;
    int32_t e0[DCTVOL_MB], e1[DCTVOL_MB], e2[DCTVOL_MB], t[DCTVOL_MB + 2];
    uint64_t m2[DCTVOL_MB], sh[DCTVOL_MB];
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
            m2[x] = ry[x] = sh[x] = 0;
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
            uint32_t idx[DCTVOL_MB], xq[DCTVOL_MB], y[DCTVOL_MB];
            unsigned it;
            for (x = 0; x < DCTVOL_MB; x++) /* one instruction a lane beats selects in vectors */
                sh[x] = clz64(m2[x] | (m2[x] == 0)) & ~1u;
            for (x = 0; x < DCTVOL_MB; x++) {
                const uint64_t mn = (m2[x] | (m2[x] == 0)) << sh[x];
                xq[x] = (uint32_t)(mn >> 33);
                idx[x] = (uint32_t)(mn >> 58) - 16u;
            }
            for (x = 0; x < DCTVOL_MB; x++)
                y[x] = r->rsq[idx[x]];
            for (it = 0; it < 2; it++)
                for (x = 0; x < DCTVOL_MB; x++) {
                    const uint32_t y2 = (uint32_t)(((uint64_t)y[x] * y[x]) >> 30),
                                   xy2 = (uint32_t)(((uint64_t)y2 * xq[x]) >> 31);
                    y[x] = (uint32_t)(((uint64_t)y[x] * ((3u << 30) - xy2)) >> 31);
                }
            for (x = 0; x < DCTVOL_MB; x++) {
                ry[x] = m2[x] ? y[x] : 0;
                sh[x] = m2[x] ? sh[x] : 0;
            }
        }
    }
    if (k->gw) {
        /* g *= min(1, |e| / efull): sqrt(m2) = sqrt(x) 2^(32 - sh/2), sqrt(x) = x y in Q30 */
        uint64_t gg[DCTVOL_MB];
        const uint64_t efull = k->efull, wrecip = k->wrecip;
        for (x = 0; x < DCTVOL_MB; x++) {
            const uint64_t sq = ((uint64_t)(uint32_t)((m2[x] << sh[x]) >> 33) * ry[x]) >> 31;
            const uint64_t h = sh[x] >> 1;
            /* (sq + 2^(h-3)) >> (h-2) = ((sq >> (h-3)) + 1) >> 1: no shift of a constant,
             * which compilers do not vectorize */
            const uint64_t up = sq << (h <= 2 ? 2 - h : 0);
            const uint64_t dn = ((sq >> (h >= 3 ? h - 3 : 0)) + 1) >> 1;
            const uint64_t mag = m2[x] == 0 ? 0 : h <= 2 ? up : dn;
            gg[x] = mag;
        }
        if (k->gw32) {
            /* efull <= 2^32 and wrecip < 2^32: where mag < efull, mag < 2^32 too, so
             * mag * wrecip is a 32 x 32 -> 64-bit product (the same integer) */
            const uint32_t wr32 = (uint32_t)wrecip;
            for (x = 0; x < DCTVOL_MB; x++) {
                const uint32_t lo = (uint32_t)gg[x];
                const uint32_t w = gg[x] >= efull ? 65536u : (uint32_t)(((uint64_t)lo * wr32) >> 32);
                /* g <= 2^16, w < 2^16: g w + 2^15 < 2^32 */
                g[x] = w < 65536u ? (g[x] * w + 32768u) >> 16 : g[x];
            }
        } else
            for (x = 0; x < DCTVOL_MB; x++) {
                const uint64_t w = gg[x] >= efull ? 65536 : (gg[x] * wrecip) >> 32;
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
        for (x = 0; x < DCTVOL_MB; x++) {
            /* nt < 2^28 2^23: a 32 x 32 -> 64-bit product */
            const uint64_t nt = ((uint64_t)nlg[x] * ex16) >> 16;
            /* iexp2q(nt) */
            const uint32_t ntc = nt >= ((uint64_t)31 << 24) ? 0u : (uint32_t)nt;
            const uint32_t s = (ntc + 0xffffffu) >> 24, f = (s << 24) - ntc;
            big[x] = nt >= ((uint64_t)31 << 24);
            es[x] = s;
            ei[x] = f >> 16;
            ef[x] = f & 0xffffu;
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            et0[x] = r->exp2t[ei[x]];
            et1[x] = r->exp2t[ei[x] + 1];
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            const uint32_t e = et0[x] + (uint32_t)(((uint64_t)(et1[x] - et0[x]) * ef[x]) >> 16);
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
        int64_t kk[DCTVOL_MB], spec[DCTVOL_MB];
        int64_t f0[DCTVOL_MB], f1[DCTVOL_MB], f2[DCTVOL_MB], q0[DCTVOL_MB], q1[DCTVOL_MB], q2[DCTVOL_MB];
        int32_t n0[DCTVOL_MB], n1[DCTVOL_MB], n2[DCTVOL_MB];
        uint32_t hq[DCTVOL_MAX_LIGHTS][DCTVOL_MB];
        int64_t diff[DCTVOL_MB];
        /* n = -e / |e| in Q16 (nothing from the lights where |e| = 0) */
        for (x = 0; x < DCTVOL_MB; x++) {
            f0[x] = e0[x];
            f1[x] = e1[x];
            f2[x] = e2[x];
        }
        for (x = 0; x < DCTVOL_MB; x++) {
            /* (v + 2^(s-1)) >> s = ((v >> (s-1)) + 1) >> 1 */
            const uint64_t s1 = 45u - (sh[x] >> 1);
            const uint32_t a0 = (uint32_t)(f0[x] < 0 ? -f0[x] : f0[x]), a1 = (uint32_t)(f1[x] < 0 ? -f1[x] : f1[x]),
                           a2 = (uint32_t)(f2[x] < 0 ? -f2[x] : f2[x]); /* |e| < 2^31 */
            const int64_t v0 = (int64_t)(((((uint64_t)a0 * ry[x]) >> s1) + 1) >> 1),
                          v1 = (int64_t)(((((uint64_t)a1 * ry[x]) >> s1) + 1) >> 1),
                          v2 = (int64_t)(((((uint64_t)a2 * ry[x]) >> s1) + 1) >> 1);
            q0[x] = f0[x] > 0 ? -v0 : v0;
            q1[x] = f1[x] > 0 ? -v1 : v1;
            q2[x] = f2[x] > 0 ? -v2 : v2;
            diff[x] = 0;
        }
        /* |n| <= 2^16 + 1: 32-bit lanes for the products with the lights */
        for (x = 0; x < DCTVOL_MB; x++) {
            n0[x] = (int32_t)q0[x];
            n1[x] = (int32_t)q1[x];
            n2[x] = (int32_t)q2[x];
        }
        for (l = 0; l < k->nl; l++) {
            const int32_t L0 = k->L[l][0], L1 = k->L[l][1], L2 = k->L[l][2];
            const int32_t H0 = k->Hv[l][0], H1 = k->Hv[l][1], H2 = k->Hv[l][2];
            const int ts = k->ts;
            for (x = 0; x < DCTVOL_MB; x++) {
                int64_t d = (int64_t)n0[x] * L0 + (int64_t)n1[x] * L1 + (int64_t)n2[x] * L2;
                int64_t h = (int64_t)n0[x] * H0 + (int64_t)n1[x] * H1 + (int64_t)n2[x] * H2;
                d = ts && d < 0 ? -d : d; /* two-sided: |n.l|, |n.h| */
                h = ts && h < 0 ? -h : h;
                diff[x] += d > 0 ? (d + 32768) >> 16 : 0;
                hq[l][x] = h > 0 ? (uint32_t)((h + 32768) >> 16) : 0u;
            }
        }
        /* x^shininess: the table, or log and exp per voxel beyond it */
        for (x = 0; x < DCTVOL_MB; x++)
            spec[x] = 0;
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
        for (x = 0; x < DCTVOL_MB; x++) {
            const int64_t kx = k->amb + sdiv16(k->kd * diff[x]);
            kk[x] = m2[x] ? kx : k->amb;
            spec[x] = m2[x] ? sdiv16(k->ks * spec[x]) : 0;
        }
        if (k->k32) {
            /* the frame's |k| < 2^31: 32-bit lanes for k (widening products) */
            int32_t k32[DCTVOL_MB], cs[3][DCTVOL_MB];
            for (x = 0; x < DCTVOL_MB; x++)
                k32[x] = (int32_t)kk[x];
            for (c = 0; c < 3; c++)
                for (x = 0; x < DCTVOL_MB; x++)
                    cs[c][x] = (int32_t)col[c][x];
            for (c = 0; c < 3; c++)
                for (x = 0; x < DCTVOL_MB; x++) {
                    int64_t v = sdiv16((int64_t)cs[c][x] * k32[x]) + spec[x];
                    v = v > 0 ? v : 0;
                    col[c][x] = (uint32_t)(v < 65536 ? v : 65536);
                }
        } else {
            for (c = 0; c < 3; c++)
                for (x = 0; x < DCTVOL_MB; x++) {
                    int64_t v = sdiv16((int64_t)col[c][x] * kk[x]) + spec[x];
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
    /* |k| <= |amb| + |kd| nl 65540 / 2^16 + 1: a light adds (|n.l| + 2^15) / 2^16 < 65540 */
    k.k32 = (uint64_t)(k.amb < 0 ? -k.amb : k.amb) + ((uint64_t)(k.kd < 0 ? -k.kd : k.kd) * k.nl * 65540 >> 16) + 1 <
            ((uint64_t)1 << 31);
    k.gw32 = k.efull <= ((uint64_t)1 << 32) && k.wrecip < ((uint64_t)1 << 32);
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        const int32_t zp = r->gp[2][z], zm = r->gm[2][z];
        const int32_t wz = r->gd[2][z] == 2 ? r->i_grad[2] : r->gd[2][z] == 1 ? 2 * r->i_grad[2] : 0;
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            const int32_t base = (z * DCTVOL_MB + y) * DCTVOL_MB, yp = r->gp[1][y], ym = r->gm[1][y];
            const int32_t wy = r->gd[1][y] == 2 ? r->i_grad[1] : r->gd[1][y] == 1 ? 2 * r->i_grad[1] : 0;
            const uint16_t *row = vox + base;
            uint8_t nz[DCTVOL_MB];
            memset(alpha + base + k.x0, 0, (size_t)(k.x1 - k.x0 + 1) * sizeof *alpha);
            r->mask[z * DCTVOL_MB + y] = 0;
            if (!dctvol__row_flags(r, row, nz))
                continue;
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

/* Front-to-back compositing of the segments of every ray of rc: the walk
 * (render_ray.h) stops at each sample in a cell that is not transparent. */
void dctvol__segments_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *alpha = r->w.c.alpha;
    const uint8_t(*rgb)[3] = (const uint8_t(*)[3])r->w.c.rgb;
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    const uint32_t term16 = r->term16, term24 = r->term24;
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
            uint32_t acc, cr, cg, cb;
            if (pix[3] >= term16 || !dctvol__walk_begin(r, &g, &ray, &w) || !dctvol__walk_next(r, &g, &w))
                continue;
            cr = in24(pix[0]);
            cg = in24(pix[1]);
            cb = in24(pix[2]);
            acc = in24(pix[3]);
            do {
                uint32_t wt[8], A, R, G, B;
                uint64_t T, A24;
                weights16(dctvol__frac(w.lx, w.cx, 16), dctvol__frac(w.ly, w.cy, 16), dctvol__frac(w.lz, w.cz, 16),
                          wt);
                {
                    /* the 8 corners, written out (sums of exact integers: any order) */
                    const int32_t i = w.i, j1 = i + dx, j2 = i + dy, j3 = i + dx + dy, j4 = i + dz, j5 = i + dx + dz,
                                  j6 = i + dy + dz, j7 = i + dx + dy + dz;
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
                weights16(dctvol__frac(w.lx, w.cx, 16), dctvol__frac(w.ly, w.cy, 16), dctvol__frac(w.lz, w.cz, 16),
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
