/*
 * encode_block.c - the coding of one macro-block (paper Section III.A:
 * DCT, quantization, zigzag run-length and Huffman coding; Section VI:
 * the overlapping macro-blocks), for every pass of the encoder.
 *
 * Per 8^3 block of the macro-block, in raster order:
 *   - the voxels: read in place from the slab when the block's 8 x and 8 y
 *     are real consecutive voxels (interior blocks), else gathered with the
 *     volume's edge repeated;
 *   - the exact integer sum (the DC, eq. 15) and sum of squares;
 *   - blocks whose AC energy is below a bound (encode.c) have every AC
 *     coefficient zero: no transform (constant air in CT: 29% of the
 *     pelvis' blocks);
 *   - otherwise dctvol__fdct_quant: the same coefficients as dctvol__fdct
 *     and the division f / step would give, bit for bit, with a mask of
 *     the non-zero ones;
 *   - symbols: a zigzag-order mask of the non-zero coefficients is scanned
 *     for runs, instead of all 511 positions;
 *   - pass 3: the block reconstructed with the decoder's IDCT (dctvol__idct)
 *     for the macro-block's [min, max] and the error statistics, over the
 *     voxels the macro-block owns (eq. 14, a box per block); a block of a
 *     DC alone takes the last such block's constant when its DC is the
 *     same (the IDCT of a DC is checked to be a constant before reuse).
 *
 * The transform and the quantization are in fdct.c (dctvol__fdct_quant).
 * Precision: nothing is traded; every path writes the bytes of the 1.0
 * encoder (tests/test_golden.c, tests/compare_encoders.sh).
 *
 * Kernels: portable C, and AVX2 (GNU C on x86-64, chosen at run time with
 * __builtin_cpu_supports, DCTVOL_NO_SIMD removes it) for the sums and the
 * error statistics; they are integer work, exact, so both give the same
 * bits.
 */
#include <string.h>

#include "internal.h"
#include "encode.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(DCTVOL_NO_SIMD)
#include <immintrin.h>
#define DCTVOL__ENC_AVX2 1
#define AVX2 __attribute__((target("avx2")))
#endif

int dctvol__enc_simd(void)
{
#ifdef DCTVOL__ENC_AVX2
    if (!__builtin_cpu_supports("avx2"))
        return 0;
    return __builtin_cpu_supports("avx512f") ? 2 : 1;
#else
    return 0;
#endif
}

/* ---- small helpers ----------------------------------------------------------------- */

static inline unsigned ctz64(uint64_t v)
{
#if defined(__GNUC__)
    return (unsigned)__builtin_ctzll(v);
#else
    /* de Bruijn: index of the lowest set bit (v != 0) */
    static const unsigned char tab[64] = {
        0,  1,  2,  53, 3,  7,  54, 27, 4,  38, 41, 8,  34, 55, 48, 28, 62, 5,  39, 46, 44, 42,
        22, 9,  24, 35, 59, 56, 49, 18, 29, 11, 63, 52, 6,  26, 37, 40, 33, 47, 61, 45, 43, 21,
        23, 58, 17, 10, 51, 25, 36, 32, 60, 20, 57, 16, 50, 31, 19, 15, 30, 14, 13, 12};
    return tab[((v & (0 - v)) * 0x022FDD63CC95386Dull) >> 58];
#endif
}

static int32_t round_half_away(double t)
{
    return (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
}

/* dctvol__dequant without a branch on the sign: the same values. */
static inline int64_t dequant(int32_t q, uint32_t step)
{
    int64_t neg = -(int64_t)((uint32_t)q >> 31); /* 0 or -1 */
    int64_t a = (((int64_t)q ^ neg) - neg) * (int64_t)step;
    a = (a + DCTVOL_QSTEP_ONE / 2) / DCTVOL_QSTEP_ONE;
    return (a ^ neg) - neg;
}

/* Quantized DC from the exact block sum: f000 = sum / sqrt(512) (eq. 15). */
static int32_t quant_dc(const dctvol__enc *e, int64_t sum)
{
    return round_half_away((double)sum * 0.044194173824159216 / e->qeff[0]);
}

/* ---- a macro-block ---------------------------------------------------------------------- */

typedef struct mbctx {
    uint32_t size[3], origin[3];
    uint32_t xi[DCTVOL_MB], yi[DCTVOL_MB]; /* clamped global x, y */
    uint8_t direct[2][4];  /* block b's 8 x (0) or y (1) are real consecutive voxels */
    uint8_t olo[3][4], ohi[3][4]; /* owned local range of block b along each axis: [lo, hi) */
    int32_t pred;          /* DC predictor */
    int32_t memo_q, memo_v; /* the last DC-only block's dequantized DC and constant IDCT */
    int memo;
} mbctx;

static void mb_setup(const dctvol__enc *e, mbctx *m, uint32_t px, uint32_t py, uint32_t pz)
{
    uint32_t p[3], a, b, k;
    p[0] = px;
    p[1] = py;
    p[2] = pz;
    for (a = 0; a < 3; a++) {
        uint32_t lo, hi;
        m->size[a] = dctvol_part_size(e->dims[a], p[a], e->ov);
        m->origin[a] = dctvol_part_origin(p[a], e->ov);
        dctvol_part_owned(e->dims[a], p[a], e->ov, &lo, &hi);
        for (b = 0; b < 4; b++) {
            /* owned global [lo, hi] in local block coordinates */
            int64_t s = (int64_t)m->origin[a] + 8 * b;
            int64_t l = (int64_t)lo - s, h = (int64_t)hi - s + 1;
            l = l < 0 ? 0 : l > 8 ? 8 : l;
            h = h < l ? l : h > 8 ? 8 : h;
            m->olo[a][b] = (uint8_t)l;
            m->ohi[a][b] = (uint8_t)h;
            if (a < 2)
                m->direct[a][b] = (uint8_t)((uint64_t)m->origin[a] + 8 * b + 7 < e->dims[a]);
        }
    }
    for (k = 0; k < DCTVOL_MB; k++) {
        uint32_t gx = m->origin[0] + k, gy = m->origin[1] + k;
        m->xi[k] = gx < e->dims[0] ? gx : e->dims[0] - 1;
        m->yi[k] = gy < e->dims[1] ? gy : e->dims[1] - 1;
    }
    m->pred = 0;
    m->memo = 0;
    m->memo_q = m->memo_v = 0;
}

/* Where the block's voxels are: in the slab, or gathered into tmp. */
static const int16_t *block_src(const dctvol__enc *e, const int16_t *slab, const mbctx *m, unsigned bx, unsigned by,
                                unsigned bz, int16_t tmp[512], size_t *ys, size_t *zs)
{
    const size_t X = e->dims[0], Y = e->dims[1];
    unsigned x, y, z;
    if (m->direct[0][bx] && m->direct[1][by]) {
        *ys = X;
        *zs = X * Y;
        return slab + ((size_t)(8 * bz) * Y + m->yi[8 * by]) * X + m->xi[8 * bx];
    }
    for (z = 0; z < 8; z++)
        for (y = 0; y < 8; y++) {
            const int16_t *row = slab + ((size_t)(8 * bz + z) * Y + m->yi[8 * by + y]) * X;
            for (x = 0; x < 8; x++)
                tmp[(z * 8 + y) * 8 + x] = row[m->xi[8 * bx + x]];
        }
    *ys = 8;
    *zs = 64;
    return tmp;
}

/* ---- kernels: sums, reconstruction statistics ------------------------------------------ */

static void moments_c(const int16_t *p, size_t ys, size_t zs, int64_t *sum, int64_t *sumsq)
{
    int64_t s = 0, s2 = 0;
    unsigned x, y, z;
    for (z = 0; z < 8; z++)
        for (y = 0; y < 8; y++) {
            const int16_t *r = p + z * zs + y * ys;
            for (x = 0; x < 8; x++) {
                s += r[x];
                s2 += (int64_t)r[x] * r[x];
            }
        }
    *sum = s;
    if (sumsq)
        *sumsq = s2;
}

/* Reconstruction statistics of one block: range of out[512] and, over the
 * owned box, sum of (orig - out)^2 and max |orig - out|. */
typedef struct rstat {
    int32_t lo, hi;
    uint64_t err;
    uint32_t maxerr;
} rstat;

static void recon_c(const int16_t *p, size_t ys, size_t zs, const int16_t out[512], const uint8_t box[6],
                    rstat *st)
{
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    uint64_t err = 0;
    uint32_t mx = 0;
    unsigned i, x, y, z;
    for (i = 0; i < 512; i++) {
        lo = out[i] < lo ? out[i] : lo;
        hi = out[i] > hi ? out[i] : hi;
    }
    for (z = box[4]; z < box[5]; z++)
        for (y = box[2]; y < box[3]; y++) {
            const int16_t *r = p + z * zs + y * ys, *o = out + (z * 8 + y) * 8;
            for (x = box[0]; x < box[1]; x++) {
                int32_t d = r[x] - o[x];
                uint32_t ad = (uint32_t)(d < 0 ? -d : d);
                err += (uint64_t)ad * ad;
                mx = ad > mx ? ad : mx;
            }
        }
    st->lo = lo;
    st->hi = hi;
    st->err = err;
    st->maxerr = mx;
}

#ifdef DCTVOL__ENC_AVX2
/* Two rows (y, y + 1) of plane pl in one vector. */
#define ROWS2(pl, y) \
    _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128((const __m128i *)(const void *)((pl) + (y) * ys))), \
                            _mm_loadu_si128((const __m128i *)(const void *)((pl) + ((y) + 1) * ys)), 1)

/* sum and, if sumsq is not NULL, sum of squares. The squares' pair sums
 * (madd) are at most 2^25 below 2^13 in magnitude (bits <= 13), so 32 of
 * them fit a 32-bit lane; else they go to 64-bit lanes each time. */
static AVX2 void moments_avx2(const int16_t *p, size_t ys, size_t zs, int64_t *sum, int64_t *sumsq, unsigned bits)
{
    const __m256i one = _mm256_set1_epi16(1);
    __m256i s = _mm256_setzero_si256(), s2 = _mm256_setzero_si256(), s4 = _mm256_setzero_si256();
    int32_t t[8];
    int64_t u[4];
    unsigned z, k;
    for (z = 0; z < 8; z++) {
        const int16_t *pl = p + z * zs;
        __m256i a = ROWS2(pl, 0), b = ROWS2(pl, 2), c = ROWS2(pl, 4), d = ROWS2(pl, 6);
        s = _mm256_add_epi32(s, _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(a, one), _mm256_madd_epi16(b, one)),
                                                 _mm256_add_epi32(_mm256_madd_epi16(c, one), _mm256_madd_epi16(d, one))));
        if (!sumsq)
            continue;
        if (bits <= 13) {
            s2 = _mm256_add_epi32(s2, _mm256_add_epi32(_mm256_add_epi32(_mm256_madd_epi16(a, a), _mm256_madd_epi16(b, b)),
                                                       _mm256_add_epi32(_mm256_madd_epi16(c, c), _mm256_madd_epi16(d, d))));
        } else { /* each pair sum <= 2^31: unsigned */
            __m256i q0 = _mm256_madd_epi16(a, a), q1 = _mm256_madd_epi16(b, b);
            __m256i q2 = _mm256_madd_epi16(c, c), q3 = _mm256_madd_epi16(d, d);
            __m256i lo = _mm256_set1_epi64x(0xffffffff);
            s4 = _mm256_add_epi64(s4, _mm256_add_epi64(_mm256_and_si256(q0, lo), _mm256_srli_epi64(q0, 32)));
            s4 = _mm256_add_epi64(s4, _mm256_add_epi64(_mm256_and_si256(q1, lo), _mm256_srli_epi64(q1, 32)));
            s4 = _mm256_add_epi64(s4, _mm256_add_epi64(_mm256_and_si256(q2, lo), _mm256_srli_epi64(q2, 32)));
            s4 = _mm256_add_epi64(s4, _mm256_add_epi64(_mm256_and_si256(q3, lo), _mm256_srli_epi64(q3, 32)));
        }
    }
    _mm256_storeu_si256((__m256i *)(void *)t, s);
    *sum = (int64_t)t[0] + t[1] + t[2] + t[3] + t[4] + t[5] + t[6] + t[7];
    if (sumsq) {
        uint64_t q = 0;
        /* s2: unsigned 32-bit lanes (< 2^30 each); s4: 64-bit lanes */
        s4 = _mm256_add_epi64(s4, _mm256_add_epi64(_mm256_and_si256(s2, _mm256_set1_epi64x(0xffffffff)),
                                                   _mm256_srli_epi64(s2, 32)));
        _mm256_storeu_si256((__m256i *)(void *)u, s4);
        for (k = 0; k < 4; k++)
            q += (uint64_t)u[k];
        *sumsq = (int64_t)q;
    }
}

/* lanes [lo, hi) of 8 int16 set */
static AVX2 __m128i lane_mask16(unsigned lo, unsigned hi)
{
    const __m128i idx = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);
    __m128i a = _mm_cmpgt_epi16(_mm_set1_epi16((int16_t)lo), idx);  /* idx < lo */
    __m128i b = _mm_cmpgt_epi16(_mm_set1_epi16((int16_t)hi), idx);  /* idx < hi */
    return _mm_andnot_si128(a, b);
}

static AVX2 void recon_avx2(const int16_t *p, size_t ys, size_t zs, const int16_t out[512], const uint8_t box[6],
                            unsigned bits, rstat *st)
{
    __m256i mn = _mm256_set1_epi16(INT16_MAX), mx = _mm256_set1_epi16(INT16_MIN);
    __m256i acc = _mm256_setzero_si256();
    __m128i me16 = _mm_setzero_si128(), mask;
    __m256i me32 = _mm256_setzero_si256();
    int16_t b1[16], b2[16];
    uint16_t e16[8];
    uint32_t e32[8];
    uint64_t l[4];
    unsigned i, y, z;
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    uint32_t emax = 0;
    for (i = 0; i < 512; i += 16) {
        __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(out + i));
        mn = _mm256_min_epi16(mn, a);
        mx = _mm256_max_epi16(mx, a);
    }
    _mm256_storeu_si256((__m256i *)(void *)b1, mn);
    _mm256_storeu_si256((__m256i *)(void *)b2, mx);
    for (i = 0; i < 16; i++) {
        lo = b1[i] < lo ? b1[i] : lo;
        hi = b2[i] > hi ? b2[i] : hi;
    }
    mask = lane_mask16(box[0], box[1]);
    if (bits <= 15) {
        /* |d| < 2^15: int16 differences, pairs of squares < 2^31 */
        for (z = box[4]; z < box[5]; z++)
            for (y = box[2]; y < box[3]; y++) {
                __m128i r = _mm_loadu_si128((const __m128i *)(const void *)(p + z * zs + y * ys));
                __m128i o = _mm_loadu_si128((const __m128i *)(const void *)(out + (z * 8 + y) * 8));
                __m128i d = _mm_and_si128(_mm_sub_epi16(r, o), mask);
                acc = _mm256_add_epi64(acc, _mm256_cvtepu32_epi64(_mm_madd_epi16(d, d)));
                me16 = _mm_max_epu16(me16, _mm_abs_epi16(d));
            }
        _mm_storeu_si128((__m128i *)(void *)e16, me16);
        for (i = 0; i < 8; i++)
            emax = e16[i] > emax ? e16[i] : emax;
    } else {
        const __m256i m32 = _mm256_cvtepi16_epi32(mask);
        for (z = box[4]; z < box[5]; z++)
            for (y = box[2]; y < box[3]; y++) {
                __m256i r = _mm256_cvtepi16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(p + z * zs + y * ys)));
                __m256i o = _mm256_cvtepi16_epi32(_mm_loadu_si128((const __m128i *)(const void *)(out + (z * 8 + y) * 8)));
                __m256i d = _mm256_abs_epi32(_mm256_and_si256(_mm256_sub_epi32(r, o), m32));
                acc = _mm256_add_epi64(acc, _mm256_mul_epu32(d, d));
                acc = _mm256_add_epi64(acc, _mm256_mul_epu32(_mm256_srli_epi64(d, 32), _mm256_srli_epi64(d, 32)));
                me32 = _mm256_max_epu32(me32, d);
            }
        _mm256_storeu_si256((__m256i *)(void *)e32, me32);
        for (i = 0; i < 8; i++)
            emax = e32[i] > emax ? e32[i] : emax;
    }
    _mm256_storeu_si256((__m256i *)(void *)l, acc);
    st->lo = lo;
    st->hi = hi;
    st->err = l[0] + l[1] + l[2] + l[3];
    st->maxerr = emax;
}
#endif

static void moments(const int16_t *p, size_t ys, size_t zs, int64_t *sum, int64_t *sumsq, unsigned bits, int simd)
{
#ifdef DCTVOL__ENC_AVX2
    if (simd) {
        moments_avx2(p, ys, zs, sum, sumsq, bits);
        return;
    }
#endif
    (void)simd;
    (void)bits;
    moments_c(p, ys, zs, sum, sumsq);
}

static void recon(const int16_t *p, size_t ys, size_t zs, const int16_t out[512], const uint8_t box[6],
                  unsigned bits, rstat *st, int simd)
{
#ifdef DCTVOL__ENC_AVX2
    if (simd) {
        recon_avx2(p, ys, zs, out, box, bits, st);
        return;
    }
#endif
    (void)simd;
    (void)bits;
    recon_c(p, ys, zs, out, box, st);
}

/* ---- symbols ------------------------------------------------------------------------------- */

/*
 * The non-zero AC coefficients in zigzag order: value qz[p] and amplitude
 * size sz[p] at zigzag position p, and the mask zm[8] of the positions
 * (the other entries of qz are not written; sz is zero there: all of it
 * is cleared after each block that set some).
 */
typedef struct zzblock {
    int32_t qz[512];
    uint8_t sz[512];
    uint64_t zm[8];
} zzblock;

#ifdef DCTVOL__ENC_AVX2
/* The mask of the non-zero bytes of sz[512], and sz cleared. */
static AVX2 void zmask_avx2(uint8_t *sz, uint64_t zm[8])
{
    const __m256i zero = _mm256_setzero_si256();
    unsigned w;
    for (w = 0; w < 8; w++) {
        __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(sz + 64 * w));
        __m256i c = _mm256_loadu_si256((const __m256i *)(const void *)(sz + 64 * w + 32));
        uint32_t lo = ~(uint32_t)_mm256_movemask_epi8(_mm256_cmpeq_epi8(a, zero));
        uint32_t hi = ~(uint32_t)_mm256_movemask_epi8(_mm256_cmpeq_epi8(c, zero));
        zm[w] = (uint64_t)lo | ((uint64_t)hi << 32);
    }
}
#endif

/* The non-zero q (bits nz, natural order) into z, with the mask of their
 * zigzag positions. */
static void zigzag(const dctvol__enc *e, const uint64_t nz[8], const int32_t q[512], zzblock *z, int simd)
{
    unsigned w;
    for (w = 0; w < 8; w++) {
        uint64_t b = nz[w];
        while (b) {
            unsigned n = 64 * w + ctz64(b), p = e->zzpos[n];
            z->qz[p] = q[n];
            z->sz[p] = (uint8_t)dctvol__size_of(q[n]);
            b &= b - 1;
        }
    }
#ifdef DCTVOL__ENC_AVX2
    if (simd) {
        zmask_avx2(z->sz, z->zm);
        return;
    }
#endif
    (void)simd;
    for (w = 0; w < 8; w++) {
        uint64_t m = 0;
        unsigned i;
        for (i = 0; i < 64; i++)
            m |= (uint64_t)(z->sz[64 * w + i] != 0) << i;
        z->zm[w] = m;
    }
}

/* Make sz all zero again. */
static void zigzag_clear(zzblock *z)
{
    memset(z->sz, 0, sizeof z->sz);
}

/* Pass 1: count the AC symbols of one block. */
static void count_ac(dctvol__enc_part *part, const zzblock *z)
{
    unsigned w, prev = 0, maxs = part->max_ac_size;
    for (w = 0; w < 8; w++) {
        uint64_t b = z->zm[w];
        while (b) {
            unsigned p = 64 * w + ctz64(b), run = p - prev - 1, size = z->sz[p];
            while (run >= 16) {
                part->acfreq[0x1E0]++;
                run -= 16;
            }
            part->acfreq[(run << 5) | size]++;
            maxs = size > maxs ? size : maxs;
            prev = p;
            b &= b - 1;
        }
    }
    part->max_ac_size = maxs;
    if (prev < 511)
        part->acfreq[0]++; /* EOB */
}

/* Pass 3: the same symbols, coded: the code and the amplitude bits in one
 * write when they fit 32 bits. */
static void put_ac(const dctvol__enc *e, dctvol__bitwriter *w, const zzblock *z, uint32_t *max_size)
{
    unsigned k, prev = 0, maxs = *max_size;
    for (k = 0; k < 8; k++) {
        uint64_t b = z->zm[k];
        while (b) {
            unsigned p = 64 * k + ctz64(b), run = p - prev - 1, size = z->sz[p], sym, len;
            uint32_t amp = dctvol__amp_bits(z->qz[p], size);
            while (run >= 16) {
                dctvol__bw_put(w, e->accode[0x1E0], e->aclen[0x1E0]);
                run -= 16;
            }
            sym = (run << 5) | size;
            len = e->aclen[sym];
            if (len + size <= 32)
                dctvol__bw_put(w, ((uint32_t)e->accode[sym] << size) | amp, len + size);
            else {
                dctvol__bw_put(w, e->accode[sym], len);
                dctvol__bw_put(w, amp, size);
            }
            maxs = size > maxs ? size : maxs;
            prev = p;
            b &= b - 1;
        }
    }
    *max_size = maxs;
    if (prev < 511)
        dctvol__bw_put(w, e->accode[0], e->aclen[0]);
}

/* ---- one block ------------------------------------------------------------------------------- */

typedef struct mbrun {
    dctvol__bitwriter dcw, acw;
    uint64_t dcbits;
    zzblock zz;
} mbrun;

/* Dequantize, check as the decoder will, reconstruct, measure (pass 3). */
static int reconstruct(const dctvol__enc *e, mbctx *m, const int16_t *p, size_t ys, size_t zs, int32_t dcq,
                       const int32_t q[512], const uint64_t nz[8], int any_ac, int constant, const uint8_t box[6],
                       dctvol__enc_mb *mb)
{
    int32_t coef[512];
    int16_t out[512];
    int64_t lim = dctvol__coef_max(e->bits), f, ss;
    rstat st;
    unsigned w;
    f = dequant(dcq, e->nstep[0]);
    if (f > lim || f < -lim)
        return DCTVOL_E_COEF;
    ss = f * f;
    if (!any_ac && m->memo && m->memo_q == (int32_t)f) {
        /* a DC-only block with the DC of the last one: the same constant */
        unsigned i;
        if (ss > ((int64_t)1 << (2 * e->bits + 10)))
            return DCTVOL_E_COEF;
        for (i = 0; i < 512; i++)
            out[i] = (int16_t)m->memo_v;
    } else {
        memset(coef, 0, sizeof coef);
        coef[0] = (int32_t)f;
        for (w = 0; w < 8 && any_ac; w++) {
            uint64_t b = nz[w];
            while (b) {
                unsigned n = 64 * w + ctz64(b);
                int64_t g = dequant(q[n], e->nstep[n]);
                if (g > lim || g < -lim)
                    return DCTVOL_E_COEF;
                coef[n] = (int32_t)g;
                ss += g * g;
                b &= b - 1;
            }
        }
        if (ss > ((int64_t)1 << (2 * e->bits + 10)))
            return DCTVOL_E_COEF;
        dctvol__idct(coef, out, e->bits);
        if (!any_ac) {
            unsigned i;
            for (i = 1; i < 512 && out[i] == out[0]; i++)
                ;
            m->memo = i == 512; /* the IDCT of a DC alone is a constant */
            m->memo_q = (int32_t)f;
            m->memo_v = out[0];
        }
    }
    if (constant && !any_ac && m->memo) {
        /* a constant block reconstructed as a constant: no loop */
        int32_t d = p[0] - m->memo_v;
        uint32_t ad = (uint32_t)(d < 0 ? -d : d);
        uint64_t cnt = (uint64_t)(box[1] - box[0]) * (box[3] - box[2]) * (box[5] - box[4]);
        st.lo = st.hi = m->memo_v;
        st.err = cnt * ad * ad;
        st.maxerr = cnt ? ad : 0;
    } else {
        recon(p, ys, zs, out, box, e->bits, &st, e->simd);
    }
    if (st.lo + e->shift < mb->vmin)
        mb->vmin = st.lo + e->shift;
    if (st.hi + e->shift > mb->vmax)
        mb->vmax = st.hi + e->shift;
    dctvol__u128_add(&mb->err_sq, st.err);
    if (st.maxerr > mb->max_err)
        mb->max_err = st.maxerr;
    return 0;
}

/*
 * The dead zone of dctvol_enc_tuning: |q| = round(|f| / step) goes down by
 * one where |f| < step (|q| - 1/2 + dz), i.e. q = sign(f) floor(|f| / step +
 * 1/2 - dz). Only non-zero q can change; the DC is never touched. The
 * bound is one product of exact operands (|q| - 1/2 + k/256 is exact), so
 * every IEEE-754 host makes the same choice.
 */
static void dead_zone(const dctvol__enc *e, const double *f, int32_t *q, uint64_t nz[8])
{
    unsigned w;
    for (w = 0; w < 8; w++) {
        uint64_t b = nz[w];
        while (b) {
            unsigned n = 64 * w + ctz64(b);
            int32_t a = q[n] < 0 ? -q[n] : q[n];
            double af = f[n] < 0 ? -f[n] : f[n];
            if (n > 0 && af < e->qeff[n] * ((double)a - 0.5 + e->dz)) {
                a--;
                q[n] = q[n] < 0 ? -a : a;
                if (a == 0)
                    nz[w] &= ~((uint64_t)1 << (n & 63));
            }
            b &= b - 1;
        }
    }
}

static int code_block(const dctvol__enc *e, int pass, const int16_t *slab, mbctx *m, mbrun *run,
                      dctvol__enc_part *part, dctvol__enc_mb *mb, unsigned bx, unsigned by, unsigned bz)
{
    int16_t tmp[512];
    double f[512];
    int32_t q[512];
    uint64_t nz[8];
    zzblock *z = &run->zz;
    int64_t sum, sumsq;
    size_t ys, zs;
    const int16_t *p = block_src(e, slab, m, bx, by, bz, tmp, &ys, &zs);
    int32_t dcq, d;
    unsigned size, w;
    int any_ac = 0, constant;

    if (pass == 2) {
        moments(p, ys, zs, &sum, NULL, e->bits, e->simd);
        dcq = quant_dc(e, sum);
        size = dctvol__size_of(dcq - m->pred);
        m->pred = dcq;
        run->dcbits += e->dclen[size] + size;
        return 0;
    }
    moments(p, ys, zs, &sum, &sumsq, e->bits, e->simd);
    dcq = quant_dc(e, sum);
    {
        int64_t e512 = 512 * sumsq - sum * sum; /* exact: |sum| <= 2^24, sumsq <= 2^39 */
        constant = e512 == 0;
        if ((double)e512 < e->skip_e512) {
            memset(nz, 0, sizeof nz);
            memset(z->zm, 0, sizeof z->zm);
        } else {
            dctvol__fdct_quant(e, p, ys, zs, f, q, nz, e->simd);
            if (e->dz > 0)
                dead_zone(e, f, q, nz);
            for (w = 0; w < 8; w++)
                any_ac |= nz[w] != 0;
            if (any_ac)
                zigzag(e, nz, q, z, e->simd);
            else
                memset(z->zm, 0, sizeof z->zm);
        }
    }
    d = dcq - m->pred;
    size = dctvol__size_of(d);
    m->pred = dcq;
    if (pass == 1) {
        part->dcfreq[size]++;
        if (size > part->max_dc_size)
            part->max_dc_size = size;
        count_ac(part, z);
        if (any_ac)
            zigzag_clear(z);
        return 0;
    }
    if (size > mb->max_dc_size)
        mb->max_dc_size = size;
    dctvol__bw_put(&run->dcw, e->dccode[size], e->dclen[size]);
    dctvol__bw_put(&run->dcw, dctvol__amp_bits(d, size), size);
    put_ac(e, &run->acw, z, &mb->max_ac_size);
    if (any_ac)
        zigzag_clear(z);
    if (!any_ac)
        mb->zero_ac_blocks++;
    mb->blocks++;
    {
        uint8_t box[6];
        box[0] = m->olo[0][bx];
        box[1] = m->ohi[0][bx];
        box[2] = m->olo[1][by];
        box[3] = m->ohi[1][by];
        box[4] = m->olo[2][bz];
        box[5] = m->ohi[2][bz];
        return reconstruct(e, m, p, ys, zs, dcq, q, nz, any_ac, constant, box, mb);
    }
}

int dctvol__enc_code_mb(const dctvol__enc *e, int pass, const int16_t *slab, uint32_t px, uint32_t py, uint32_t pz,
                        dctvol__enc_part *part, dctvol__enc_mb *mb)
{
    mbctx m;
    mbrun run;
    unsigned bx, by, bz;
    int r;
    mb_setup(e, &m, px, py, pz);
    run.dcbits = 0;
    memset(&run.dcw, 0, sizeof run.dcw);
    memset(&run.acw, 0, sizeof run.acw);
    memset(run.zz.sz, 0, sizeof run.zz.sz);
    if (pass == 3) {
        dctvol__bw_init(&run.dcw, mb->dc, DCTVOL__DC_SEG_MAX);
        dctvol__bw_init(&run.acw, mb->ac, DCTVOL__AC_SEG_MAX);
        mb->vmin = INT32_MAX;
        mb->vmax = INT32_MIN;
        mb->blocks = mb->zero_ac_blocks = 0;
        mb->max_dc_size = mb->max_ac_size = mb->max_err = 0;
        mb->err_sq.lo = mb->err_sq.hi = 0;
    }
    for (bz = 0; bz < m.size[2] / 8; bz++)
        for (by = 0; by < m.size[1] / 8; by++)
            for (bx = 0; bx < m.size[0] / 8; bx++) {
                r = code_block(e, pass, slab, &m, &run, part, mb, bx, by, bz);
                if (r)
                    return r;
            }
    if (pass == 2) {
        part->dc_bytes += (run.dcbits + 7) / 8;
    } else if (pass == 3) {
        dctvol__bw_align(&run.dcw);
        dctvol__bw_align(&run.acw);
        if (run.dcw.overflow || run.acw.overflow)
            return DCTVOL_E_NOSPACE; /* cannot happen: the buffers hold the worst case */
        mb->dc_len = (size_t)(run.dcw.p - mb->dc);
        mb->ac_len = (size_t)(run.acw.p - mb->ac);
    }
    return 0;
}
