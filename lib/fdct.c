/*
 * fdct.c - forward 3D DCT of one 8x8x8 block, and the double-precision
 * reference transforms.
 *
 * What: the orthonormal 3D DCT-II of Yeo and Liu, TVCG 1995, eq. 6-7,
 *
 *     f(i,j,k) = sum_{x,y,z} A[i][x] A[j][y] A[k][z] v(x,y,z),
 *     A[u][n]  = k(u) sqrt(2/8) cos((2n+1) u pi / 16),  k(0) = 1/sqrt(2),
 *
 * taken separably along x, then y, then z, and its inverse (the transpose,
 * since A is orthogonal). Layout of a block: element (x,y,z) or coefficient
 * (i,j,k), i the frequency along x, at index (z*8 + y)*8 + x.
 *
 * dctvol_fdct_double / dctvol_idct_double are the references: a plain
 * 8-tap dot product per output and axis (3 * 512 * 8 multiply-adds), with
 * the 64 entries of A as literals.
 *
 * dctvol__fdct is the encoder's transform (it runs about twice per block):
 * the same matrix, evaluated with the even/odd symmetry of the DCT basis
 * (s_n = x_n + x_{7-n}, d_n = x_n - x_{7-n}): per 8 points 8 + 4 + 12 adds
 * and 22 multiplies instead of 56 adds and 64 multiplies. The passes over y
 * and z run over x in the innermost loop, which gcc -O2 vectorizes (SSE2,
 * two doubles a lane); each lane performs exactly the scalar operations, so
 * the result does not depend on vectorization. It differs from the matrix
 * reference only by the order of the roundings, i.e. by a few units in the
 * last place relative to the block norm (about 1e-15).
 *
 * Determinism: only +, -, * on double, each rounded to IEEE-754 binary64
 * in a fixed order, so the same bits on every host where double is
 * binary64 evaluated without excess precision (FLT_EVAL_METHOD 0: x86-64,
 * AArch64, ...) and the compiler does not contract a*b+c into an FMA
 * (-std=c99 implies -ffp-contract=off for gcc and clang; no -ffast-math).
 *
 * dctvol__fdct16 is the same transform of int16 voxels read in place (rows
 * of 8 at a given y and z stride), with the same bits: the portable code
 * converts them and calls dctvol__fdct; the AVX2 and AVX-512F codes (GNU C
 * on x86-64, the best the CPU has chosen at run time, DCTVOL_NO_SIMD
 * removes both) evaluate every coefficient with the same operations in the
 * same order, four or eight lanes a vector, and no FMA (intrinsics for the
 * multiply and the add apart; the compilers do not fuse intrinsics into an
 * FMA under -ffp-contract=off, and the targets are avx2 and avx512f, not
 * fma). AVX2:
 *   - along x, 8 rows of a plane at once: an 8x8 int16 transpose puts x in
 *     separate registers, one row a lane (8 int32 lanes); the first stages
 *     (s_n, d_n, s0+s3, ...) are sums of integers, exact in int32 as they
 *     are in double, converted to double before the first multiply;
 *   - 4x4 transposes of the results make the lanes the x frequencies, the
 *     pass along y runs at once on the 8 rows of the plane in registers;
 *   - along z, 8 planes, x frequencies in the lanes.
 * AVX-512F: the same with a whole row in one vector (one 8x8 transpose after
 * the pass along x). docs/ACCURACY.md has the times a block (make bench).
 *
 * dctvol__quantize: q = round(f / qeff), halves away from zero, computed as
 * f * (1 / qeff): the product differs from the quotient by at most 3 units
 * in the last place, i.e. by under 2^-31 while |f / qeff| < 2^20, so the
 * result is the same unless f / qeff + 0.5 lies within 2^-24 of an
 * integer; then (and for |f / qeff| >= 2^20) the division is done. The
 * results are therefore those of the division, on every host. Coefficients
 * below qzero = qeff (0.5 - 2^-20) in magnitude are zero without a test.
 * The AVX2 code quantizes each vector of four coefficients as the z pass
 * makes it (dctvol__fdct_quant), the same way.
 *
 * The constants are cos(m pi / 16) / 2 and 1/sqrt(8), to 21 significant
 * digits (more than double holds; the compiler rounds them correctly).
 */
#include <string.h>

#include "internal.h"
#include "encode.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(DCTVOL_NO_SIMD)
#include <immintrin.h>
#define DCTVOL__FDCT_AVX2 1
#define AVX2 __attribute__((target("avx2")))
#endif

/* cos(m pi/16) / 2 for m = 1..7, and 1/sqrt(8) (= cos(4 pi/16) / 2). */
#define H1 0.490392640201615224563 /* cos( pi/16)/2 */
#define H2 0.461939766255643378064 /* cos(2pi/16)/2 */
#define H3 0.415734806151272618539 /* cos(3pi/16)/2 */
#define H4 0.353553390593273762200 /* cos(4pi/16)/2 = 1/sqrt(8) */
#define H5 0.277785116509801112371 /* cos(5pi/16)/2 */
#define H6 0.191341716182544885864 /* cos(6pi/16)/2 */
#define H7 0.097545161008064133924 /* cos(7pi/16)/2 */

/* A[u][n] = k(u) sqrt(2/8) cos((2n+1) u pi/16): row u is basis function u. */
static const double A[8][8] = {
    { H4,  H4,  H4,  H4,  H4,  H4,  H4,  H4 },
    { H1,  H3,  H5,  H7, -H7, -H5, -H3, -H1 },
    { H2,  H6, -H6, -H2, -H2, -H6,  H6,  H2 },
    { H3, -H7, -H1, -H5,  H5,  H1,  H7, -H3 },
    { H4, -H4, -H4,  H4,  H4, -H4, -H4,  H4 },
    { H5, -H1,  H7,  H3, -H3, -H7,  H1, -H5 },
    { H6, -H2,  H2, -H6, -H6,  H2, -H2,  H6 },
    { H7, -H5,  H3, -H1,  H1, -H3,  H5, -H7 },
};

/*
 * One axis of a separable transform: dst = M (along the axis of the given
 * stride) applied to src, for all 64 lines. inv = 0 uses A (forward), 1
 * uses its transpose (inverse).
 */
static void axis_matrix(const double *src, double *dst, unsigned stride, int inv)
{
    /* the other two axes: strides of the 64 lines */
    unsigned s1 = stride == 1 ? 8 : 1;
    unsigned s2 = stride == 64 ? 8 : 64;
    unsigned a, b, u, n;

    for (b = 0; b < 8; b++) {
        for (a = 0; a < 8; a++) {
            const double *l = src + a * s1 + b * s2;
            double *o = dst + a * s1 + b * s2;
            for (u = 0; u < 8; u++) {
                double acc = 0.0;
                for (n = 0; n < 8; n++)
                    acc += (inv ? A[n][u] : A[u][n]) * l[n * stride];
                o[u * stride] = acc;
            }
        }
    }
}

void dctvol_fdct_double(const double in[512], double out[512])
{
    double t1[512], t2[512];

    axis_matrix(in, t1, 1, 0);
    axis_matrix(t1, t2, 8, 0);
    axis_matrix(t2, out, 64, 0);
}

void dctvol_idct_double(const double in[512], double out[512])
{
    double t1[512], t2[512];

    axis_matrix(in, t1, 1, 1);
    axis_matrix(t1, t2, 8, 1);
    axis_matrix(t2, out, 64, 1);
}

/*
 * 8-point forward DCT of x0..x7 into the lvalues X0..X7 (all double), by
 * the even/odd split:
 *   X0 = H4 (s0+s1+s2+s3)        X4 = H4 (s0-s1-s2+s3)
 *   X2 = H2 (s0-s3) + H6 (s1-s2) X6 = H6 (s0-s3) - H2 (s1-s2)
 *   X1 = H1 d0 + H3 d1 + H5 d2 + H7 d3    X3 = H3 d0 - H7 d1 - H1 d2 - H5 d3
 *   X5 = H5 d0 - H1 d1 + H7 d2 + H3 d3    X7 = H7 d0 - H5 d1 + H3 d2 - H1 d3
 * (the rows of A above, grouped).
 */
#define FDCT8(x0, x1, x2, x3, x4, x5, x6, x7, X0, X1, X2, X3, X4, X5, X6, X7) \
    do {                                                                      \
        double s0_ = (x0) + (x7), s1_ = (x1) + (x6);                         \
        double s2_ = (x2) + (x5), s3_ = (x3) + (x4);                         \
        double d0_ = (x0) - (x7), d1_ = (x1) - (x6);                         \
        double d2_ = (x2) - (x5), d3_ = (x3) - (x4);                         \
        double p_ = s0_ + s3_, q_ = s1_ + s2_;                               \
        double m_ = s0_ - s3_, n_ = s1_ - s2_;                               \
        X0 = H4 * (p_ + q_);                                                 \
        X4 = H4 * (p_ - q_);                                                 \
        X2 = H2 * m_ + H6 * n_;                                              \
        X6 = H6 * m_ - H2 * n_;                                              \
        X1 = H1 * d0_ + H3 * d1_ + H5 * d2_ + H7 * d3_;                      \
        X3 = H3 * d0_ - H7 * d1_ - H1 * d2_ - H5 * d3_;                      \
        X5 = H5 * d0_ - H1 * d1_ + H7 * d2_ + H3 * d3_;                      \
        X7 = H7 * d0_ - H5 * d1_ + H3 * d2_ - H1 * d3_;                      \
    } while (0)

/* Lines along y (stride 8) or z (stride 64), 8 lines at once over x. */
static void fdct_axis(const double *restrict src, double *restrict dst, unsigned stride)
{
    unsigned other = stride == 8 ? 64 : 8; /* stride of the remaining axis */
    unsigned b, x;

    for (b = 0; b < 8; b++) {
        const double *s = src + b * other;
        double *d = dst + b * other;
        for (x = 0; x < 8; x++)
            FDCT8(s[x], s[x + stride], s[x + 2 * stride], s[x + 3 * stride],
                  s[x + 4 * stride], s[x + 5 * stride], s[x + 6 * stride], s[x + 7 * stride],
                  d[x], d[x + stride], d[x + 2 * stride], d[x + 3 * stride],
                  d[x + 4 * stride], d[x + 5 * stride], d[x + 6 * stride], d[x + 7 * stride]);
    }
}

void dctvol__fdct(const int32_t in[512], double out[512])
{
    double t1[512], t2[512];
    unsigned r;

    /* along x: one row of 8 contiguous voxels at a time */
    for (r = 0; r < 64; r++) {
        const int32_t *s = in + 8 * r;
        double *d = t1 + 8 * r;
        FDCT8((double)s[0], (double)s[1], (double)s[2], (double)s[3],
              (double)s[4], (double)s[5], (double)s[6], (double)s[7],
              d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]);
    }
    fdct_axis(t1, t2, 8);
    fdct_axis(t2, out, 64);
}

/* ---- int16 input: the encoder's entry point -------------------------------------- */

#ifdef DCTVOL__FDCT_AVX2
#define V4 __m256d
#define VADD _mm256_add_pd
#define VSUB _mm256_sub_pd
#define VMUL _mm256_mul_pd
#define VC(c) _mm256_set1_pd(c)

/* The odd outputs of FDCT8 from d0..d3, the same operations in the same
 * order as the scalar macro. */
#define FDCT8V_ODD(d0, d1, d2, d3, X1, X3, X5, X7)                                                  \
    do {                                                                                           \
        X1 = VADD(VADD(VADD(VMUL(VC(H1), d0), VMUL(VC(H3), d1)), VMUL(VC(H5), d2)), VMUL(VC(H7), d3)); \
        X3 = VSUB(VSUB(VSUB(VMUL(VC(H3), d0), VMUL(VC(H7), d1)), VMUL(VC(H1), d2)), VMUL(VC(H5), d3)); \
        X5 = VADD(VADD(VSUB(VMUL(VC(H5), d0), VMUL(VC(H1), d1)), VMUL(VC(H7), d2)), VMUL(VC(H3), d3)); \
        X7 = VSUB(VADD(VSUB(VMUL(VC(H7), d0), VMUL(VC(H5), d1)), VMUL(VC(H3), d2)), VMUL(VC(H1), d3)); \
    } while (0)

/* FDCT8 of four lanes: the scalar macro with vector operations. */
#define FDCT8V(x0, x1, x2, x3, x4, x5, x6, x7, X0, X1, X2, X3, X4, X5, X6, X7)                     \
    do {                                                                                           \
        V4 s0_ = VADD(x0, x7), s1_ = VADD(x1, x6), s2_ = VADD(x2, x5), s3_ = VADD(x3, x4);          \
        V4 d0_ = VSUB(x0, x7), d1_ = VSUB(x1, x6), d2_ = VSUB(x2, x5), d3_ = VSUB(x3, x4);          \
        V4 p_ = VADD(s0_, s3_), q_ = VADD(s1_, s2_), m_ = VSUB(s0_, s3_), n_ = VSUB(s1_, s2_);      \
        X0 = VMUL(VC(H4), VADD(p_, q_));                                                           \
        X4 = VMUL(VC(H4), VSUB(p_, q_));                                                           \
        X2 = VADD(VMUL(VC(H2), m_), VMUL(VC(H6), n_));                                             \
        X6 = VSUB(VMUL(VC(H6), m_), VMUL(VC(H2), n_));                                             \
        FDCT8V_ODD(d0_, d1_, d2_, d3_, X1, X3, X5, X7);                                            \
    } while (0)

/* (a b c d) as rows -> columns */
#define TR4(a, b, c, d, o0, o1, o2, o3)                                                            \
    do {                                                                                           \
        V4 t0_ = _mm256_unpacklo_pd(a, b), t1_ = _mm256_unpackhi_pd(a, b);                         \
        V4 t2_ = _mm256_unpacklo_pd(c, d), t3_ = _mm256_unpackhi_pd(c, d);                         \
        o0 = _mm256_permute2f128_pd(t0_, t2_, 0x20);                                               \
        o1 = _mm256_permute2f128_pd(t1_, t3_, 0x20);                                               \
        o2 = _mm256_permute2f128_pd(t0_, t2_, 0x31);                                               \
        o3 = _mm256_permute2f128_pd(t1_, t3_, 0x31);                                               \
    } while (0)

#define LO4(v) _mm256_cvtepi32_pd(_mm256_castsi256_si128(v))
#define HI4(v) _mm256_cvtepi32_pd(_mm256_extracti128_si256(v, 1))

/* Pass along x of one half (lanes y = 4h..4h+3) from the exact integer
 * stages, and the transposes: R.a (x frequencies 0..3) and R.b (4..7)
 * for the four rows. */
#define XHALF(CV, R0a, R1a, R2a, R3a, R0b, R1b, R2b, R3b)                                          \
    do {                                                                                           \
        V4 X0_ = VMUL(VC(H4), CV(pq)), X4_ = VMUL(VC(H4), CV(pmq));                                 \
        V4 M_ = CV(m), N_ = CV(n), X1_, X2_, X3_, X5_, X6_, X7_;                                   \
        X2_ = VADD(VMUL(VC(H2), M_), VMUL(VC(H6), N_));                                            \
        X6_ = VSUB(VMUL(VC(H6), M_), VMUL(VC(H2), N_));                                            \
        FDCT8V_ODD(CV(d0), CV(d1), CV(d2), CV(d3), X1_, X3_, X5_, X7_);                            \
        TR4(X0_, X1_, X2_, X3_, R0a, R1a, R2a, R3a);                                               \
        TR4(X4_, X5_, X6_, X7_, R0b, R1b, R2b, R3b);                                               \
    } while (0)

/*
 * Quantization of four coefficients W at natural index n (a multiple of
 * 4), as encode_block.c's quant1 on each lane: u = W / qeff through the
 * reciprocal, k = trunc(u +- 0.5), kept when u +- 0.5 is at least 2^-24
 * from an integer and below 2^20 (then it is what the division gives),
 * else the division. Stores k at q + n, returns the non-zero lanes' bits.
 */
static AVX2 inline unsigned quant4(const dctvol__enc *e, V4 W, int32_t *q, unsigned n)
{
    const V4 sign = _mm256_set1_pd(-0.0);
    V4 u = VMUL(W, _mm256_loadu_pd(e->qrecip + n));
    V4 v = VADD(u, _mm256_or_pd(_mm256_and_pd(u, sign), VC(0.5)));
    __m128i k = _mm256_cvttpd_epi32(v);
    /* |frac - 1/2| > 1/2 - 2^-24 means within 2^-24 of an integer */
    V4 fr = _mm256_andnot_pd(sign, VSUB(_mm256_andnot_pd(sign, VSUB(v, _mm256_cvtepi32_pd(k))), VC(0.5)));
    V4 bad = _mm256_or_pd(_mm256_cmp_pd(fr, VC(0.5 - 1.0 / 16777216), _CMP_GT_OQ),
                          _mm256_cmp_pd(_mm256_andnot_pd(sign, v), VC(1048576.0), _CMP_GE_OQ));
    unsigned b = (unsigned)_mm256_movemask_pd(bad);
    if (b) {
        double f[4];
        int32_t t[4];
        _mm256_storeu_pd(f, W);
        _mm_storeu_si128((__m128i *)(void *)t, k);
        while (b) {
            unsigned l = (unsigned)__builtin_ctz(b);
            double x = f[l] / e->qeff[n + l];
            t[l] = (int32_t)(x < 0 ? x - 0.5 : x + 0.5);
            b &= b - 1;
        }
        k = _mm_loadu_si128((const __m128i *)(const void *)t);
    }
    _mm_storeu_si128((__m128i *)(void *)(q + n), k);
    return ~(unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(k, _mm_setzero_si128()))) & 15u;
}

/* Output vector W of natural index n = 64 z + k: stored, and quantized
 * when a lane may be non-zero (|W| >= qzero). */
#define ZOUT(W, z)                                                                                 \
    do {                                                                                           \
        _mm256_storeu_pd(out + 64 * (z) + k, W);                                                   \
        if (e && _mm256_movemask_pd(_mm256_cmp_pd(_mm256_andnot_pd(sgn, W),                        \
                                                  _mm256_loadu_pd(e->qzero + 64 * (z) + k), _CMP_GE_OQ))) \
            nz[z] |= (uint64_t)quant4(e, W, q, 64 * (z) + k) << k;                                 \
    } while (0)

static AVX2 void fdct16_avx2(const int16_t *src, size_t ys, size_t zs, double *out, const dctvol__enc *e,
                             int32_t *q, uint64_t nz[8])
{
    double t2[512];
    unsigned z, v, u;
    for (z = 0; z < 8; z++) {
        const int16_t *pl = src + z * zs;
        double *o = t2 + z * 64;
        __m128i r0, r1, r2, r3, r4, r5, r6, r7, c0, c1, c2, c3, c4, c5, c6, c7;
        __m256i s0, s1, s2, s3, d0, d1, d2, d3, m, n, pq, pmq;
        V4 R0a, R1a, R2a, R3a, R4a, R5a, R6a, R7a, R0b, R1b, R2b, R3b, R4b, R5b, R6b, R7b;
        V4 Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7;
        r0 = _mm_loadu_si128((const __m128i *)(const void *)pl);
        r1 = _mm_loadu_si128((const __m128i *)(const void *)(pl + ys));
        r2 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 2 * ys));
        r3 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 3 * ys));
        r4 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 4 * ys));
        r5 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 5 * ys));
        r6 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 6 * ys));
        r7 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 7 * ys));
        /* 8x8 int16 transpose: c_x holds voxel x of rows y = 0..7 */
        {
            __m128i t0 = _mm_unpacklo_epi16(r0, r1), t1 = _mm_unpackhi_epi16(r0, r1);
            __m128i t2_ = _mm_unpacklo_epi16(r2, r3), t3 = _mm_unpackhi_epi16(r2, r3);
            __m128i t4 = _mm_unpacklo_epi16(r4, r5), t5 = _mm_unpackhi_epi16(r4, r5);
            __m128i t6 = _mm_unpacklo_epi16(r6, r7), t7 = _mm_unpackhi_epi16(r6, r7);
            __m128i u0 = _mm_unpacklo_epi32(t0, t2_), u1 = _mm_unpackhi_epi32(t0, t2_);
            __m128i u2 = _mm_unpacklo_epi32(t1, t3), u3 = _mm_unpackhi_epi32(t1, t3);
            __m128i u4 = _mm_unpacklo_epi32(t4, t6), u5 = _mm_unpackhi_epi32(t4, t6);
            __m128i u6 = _mm_unpacklo_epi32(t5, t7), u7 = _mm_unpackhi_epi32(t5, t7);
            c0 = _mm_unpacklo_epi64(u0, u4);
            c1 = _mm_unpackhi_epi64(u0, u4);
            c2 = _mm_unpacklo_epi64(u1, u5);
            c3 = _mm_unpackhi_epi64(u1, u5);
            c4 = _mm_unpacklo_epi64(u2, u6);
            c5 = _mm_unpackhi_epi64(u2, u6);
            c6 = _mm_unpacklo_epi64(u3, u7);
            c7 = _mm_unpackhi_epi64(u3, u7);
        }
        /* along x: the integer stages (exact, as in double), one row a lane */
        {
            __m256i C0 = _mm256_cvtepi16_epi32(c0), C1 = _mm256_cvtepi16_epi32(c1);
            __m256i C2 = _mm256_cvtepi16_epi32(c2), C3 = _mm256_cvtepi16_epi32(c3);
            __m256i C4 = _mm256_cvtepi16_epi32(c4), C5 = _mm256_cvtepi16_epi32(c5);
            __m256i C6 = _mm256_cvtepi16_epi32(c6), C7 = _mm256_cvtepi16_epi32(c7);
            s0 = _mm256_add_epi32(C0, C7);
            s1 = _mm256_add_epi32(C1, C6);
            s2 = _mm256_add_epi32(C2, C5);
            s3 = _mm256_add_epi32(C3, C4);
            d0 = _mm256_sub_epi32(C0, C7);
            d1 = _mm256_sub_epi32(C1, C6);
            d2 = _mm256_sub_epi32(C2, C5);
            d3 = _mm256_sub_epi32(C3, C4);
        }
        pq = _mm256_add_epi32(s0, s3);   /* p */
        pmq = _mm256_add_epi32(s1, s2);  /* q */
        m = _mm256_sub_epi32(s0, s3);
        n = _mm256_sub_epi32(s1, s2);
        s0 = _mm256_add_epi32(pq, pmq);  /* p + q */
        pmq = _mm256_sub_epi32(pq, pmq); /* p - q */
        pq = s0;
        XHALF(LO4, R0a, R1a, R2a, R3a, R0b, R1b, R2b, R3b);
        XHALF(HI4, R4a, R5a, R6a, R7a, R4b, R5b, R6b, R7b);
        /* along y, for x frequencies 0..3 and 4..7 */
        FDCT8V(R0a, R1a, R2a, R3a, R4a, R5a, R6a, R7a, Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7);
        _mm256_storeu_pd(o, Y0);
        _mm256_storeu_pd(o + 8, Y1);
        _mm256_storeu_pd(o + 16, Y2);
        _mm256_storeu_pd(o + 24, Y3);
        _mm256_storeu_pd(o + 32, Y4);
        _mm256_storeu_pd(o + 40, Y5);
        _mm256_storeu_pd(o + 48, Y6);
        _mm256_storeu_pd(o + 56, Y7);
        FDCT8V(R0b, R1b, R2b, R3b, R4b, R5b, R6b, R7b, Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7);
        _mm256_storeu_pd(o + 4, Y0);
        _mm256_storeu_pd(o + 12, Y1);
        _mm256_storeu_pd(o + 20, Y2);
        _mm256_storeu_pd(o + 28, Y3);
        _mm256_storeu_pd(o + 36, Y4);
        _mm256_storeu_pd(o + 44, Y5);
        _mm256_storeu_pd(o + 52, Y6);
        _mm256_storeu_pd(o + 60, Y7);
    }
    /* along z; natural index (z * 8 + v) * 8 + 4u is bit 8v + 4u of word z */
    {
        const V4 sgn = _mm256_set1_pd(-0.0);
        if (e)
            for (v = 0; v < 8; v++)
                nz[v] = 0;
        for (v = 0; v < 8; v++)
            for (u = 0; u < 8; u += 4) {
                const unsigned k = v * 8 + u;
                V4 W0, W1, W2, W3, W4, W5, W6, W7;
                FDCT8V(_mm256_loadu_pd(t2 + k), _mm256_loadu_pd(t2 + 64 + k), _mm256_loadu_pd(t2 + 128 + k),
                       _mm256_loadu_pd(t2 + 192 + k), _mm256_loadu_pd(t2 + 256 + k), _mm256_loadu_pd(t2 + 320 + k),
                       _mm256_loadu_pd(t2 + 384 + k), _mm256_loadu_pd(t2 + 448 + k), W0, W1, W2, W3, W4, W5, W6,
                       W7);
                ZOUT(W0, 0);
                ZOUT(W1, 1);
                ZOUT(W2, 2);
                ZOUT(W3, 3);
                ZOUT(W4, 4);
                ZOUT(W5, 5);
                ZOUT(W6, 6);
                ZOUT(W7, 7);
            }
        if (e)
            nz[0] &= ~(uint64_t)1; /* the DC is quantized from the exact sum */
    }
}
/* quant4 over an array of coefficients, as the z pass runs it. */
static AVX2 void quantize_avx2(const dctvol__enc *e, const double *f, int32_t *q, uint64_t nz[8])
{
    const V4 sgn = _mm256_set1_pd(-0.0);
    unsigned n;
    for (n = 0; n < 8; n++)
        nz[n] = 0;
    for (n = 0; n < 512; n += 4) {
        V4 W = _mm256_loadu_pd(f + n);
        if (_mm256_movemask_pd(_mm256_cmp_pd(_mm256_andnot_pd(sgn, W), _mm256_loadu_pd(e->qzero + n), _CMP_GE_OQ)))
            nz[n >> 6] |= (uint64_t)quant4(e, W, q, n) << (n & 63);
    }
    nz[0] &= ~(uint64_t)1;
}

/*
 * The same with AVX-512F, eight lanes: a whole row of x frequencies in one
 * vector, an 8x8 transpose after the pass along x, the y and z passes on
 * eight lanes. The same operations per lane as FDCT8.
 */
#define AVX512 __attribute__((target("avx2,avx512f")))
#define V8 __m512d
#define WADD _mm512_add_pd
#define WSUB _mm512_sub_pd
#define WMUL _mm512_mul_pd
#define WC(c) _mm512_set1_pd(c)

#define FDCT8W_ODD(d0, d1, d2, d3, X1, X3, X5, X7)                                                  \
    do {                                                                                           \
        X1 = WADD(WADD(WADD(WMUL(WC(H1), d0), WMUL(WC(H3), d1)), WMUL(WC(H5), d2)), WMUL(WC(H7), d3)); \
        X3 = WSUB(WSUB(WSUB(WMUL(WC(H3), d0), WMUL(WC(H7), d1)), WMUL(WC(H1), d2)), WMUL(WC(H5), d3)); \
        X5 = WADD(WADD(WSUB(WMUL(WC(H5), d0), WMUL(WC(H1), d1)), WMUL(WC(H7), d2)), WMUL(WC(H3), d3)); \
        X7 = WSUB(WADD(WSUB(WMUL(WC(H7), d0), WMUL(WC(H5), d1)), WMUL(WC(H3), d2)), WMUL(WC(H1), d3)); \
    } while (0)

#define FDCT8W(x0, x1, x2, x3, x4, x5, x6, x7, X0, X1, X2, X3, X4, X5, X6, X7)                     \
    do {                                                                                           \
        V8 s0_ = WADD(x0, x7), s1_ = WADD(x1, x6), s2_ = WADD(x2, x5), s3_ = WADD(x3, x4);          \
        V8 d0_ = WSUB(x0, x7), d1_ = WSUB(x1, x6), d2_ = WSUB(x2, x5), d3_ = WSUB(x3, x4);          \
        V8 p_ = WADD(s0_, s3_), q_ = WADD(s1_, s2_), m_ = WSUB(s0_, s3_), n_ = WSUB(s1_, s2_);      \
        X0 = WMUL(WC(H4), WADD(p_, q_));                                                           \
        X4 = WMUL(WC(H4), WSUB(p_, q_));                                                           \
        X2 = WADD(WMUL(WC(H2), m_), WMUL(WC(H6), n_));                                             \
        X6 = WSUB(WMUL(WC(H6), m_), WMUL(WC(H2), n_));                                             \
        FDCT8W_ODD(d0_, d1_, d2_, d3_, X1, X3, X5, X7);                                            \
    } while (0)

/* 8x8 transpose of doubles: rows a0..a7 in, columns out in place */
#define TR8(a0, a1, a2, a3, a4, a5, a6, a7)                                                        \
    do {                                                                                           \
        V8 t0_ = _mm512_unpacklo_pd(a0, a1), t1_ = _mm512_unpackhi_pd(a0, a1);                     \
        V8 t2_ = _mm512_unpacklo_pd(a2, a3), t3_ = _mm512_unpackhi_pd(a2, a3);                     \
        V8 t4_ = _mm512_unpacklo_pd(a4, a5), t5_ = _mm512_unpackhi_pd(a4, a5);                     \
        V8 t6_ = _mm512_unpacklo_pd(a6, a7), t7_ = _mm512_unpackhi_pd(a6, a7);                     \
        V8 s0_ = _mm512_shuffle_f64x2(t0_, t2_, 0x88), s1_ = _mm512_shuffle_f64x2(t0_, t2_, 0xDD);  \
        V8 s2_ = _mm512_shuffle_f64x2(t1_, t3_, 0x88), s3_ = _mm512_shuffle_f64x2(t1_, t3_, 0xDD);  \
        V8 s4_ = _mm512_shuffle_f64x2(t4_, t6_, 0x88), s5_ = _mm512_shuffle_f64x2(t4_, t6_, 0xDD);  \
        V8 s6_ = _mm512_shuffle_f64x2(t5_, t7_, 0x88), s7_ = _mm512_shuffle_f64x2(t5_, t7_, 0xDD);  \
        a0 = _mm512_shuffle_f64x2(s0_, s4_, 0x88);                                                 \
        a4 = _mm512_shuffle_f64x2(s0_, s4_, 0xDD);                                                 \
        a2 = _mm512_shuffle_f64x2(s1_, s5_, 0x88);                                                 \
        a6 = _mm512_shuffle_f64x2(s1_, s5_, 0xDD);                                                 \
        a1 = _mm512_shuffle_f64x2(s2_, s6_, 0x88);                                                 \
        a5 = _mm512_shuffle_f64x2(s2_, s6_, 0xDD);                                                 \
        a3 = _mm512_shuffle_f64x2(s3_, s7_, 0x88);                                                 \
        a7 = _mm512_shuffle_f64x2(s3_, s7_, 0xDD);                                                 \
    } while (0)

static AVX512 inline V8 abs8(V8 v)
{
    return _mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(v), _mm512_set1_epi64(INT64_MAX)));
}

/* quant4 on eight lanes */
static AVX512 inline unsigned quant8(const dctvol__enc *e, V8 W, int32_t *q, unsigned n)
{
    V8 u = WMUL(W, _mm512_loadu_pd(e->qrecip + n));
    __m512i us = _mm512_and_si512(_mm512_castpd_si512(u), _mm512_set1_epi64(INT64_MIN));
    V8 v = WADD(u, _mm512_castsi512_pd(_mm512_or_si512(us, _mm512_castpd_si512(WC(0.5)))));
    __m256i k = _mm512_cvttpd_epi32(v);
    V8 fr = abs8(WSUB(abs8(WSUB(v, _mm512_cvtepi32_pd(k))), WC(0.5)));
    unsigned b = (unsigned)(_mm512_cmp_pd_mask(fr, WC(0.5 - 1.0 / 16777216), _CMP_GT_OQ) |
                            _mm512_cmp_pd_mask(abs8(v), WC(1048576.0), _CMP_GE_OQ));
    if (b) {
        double f[8];
        int32_t t[8];
        _mm512_storeu_pd(f, W);
        _mm256_storeu_si256((__m256i *)(void *)t, k);
        while (b) {
            unsigned l = (unsigned)__builtin_ctz(b);
            double x = f[l] / e->qeff[n + l];
            t[l] = (int32_t)(x < 0 ? x - 0.5 : x + 0.5);
            b &= b - 1;
        }
        k = _mm256_loadu_si256((const __m256i *)(const void *)t);
    }
    _mm256_storeu_si256((__m256i *)(void *)(q + n), k);
    return ~(unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(k, _mm256_setzero_si256()))) & 255u;
}

#define ZOUT8(W, z)                                                                                \
    do {                                                                                           \
        _mm512_storeu_pd(out + 64 * (z) + 8 * v, W);                                               \
        if (e && _mm512_cmp_pd_mask(abs8(W), _mm512_loadu_pd(e->qzero + 64 * (z) + 8 * v), _CMP_GE_OQ)) \
            nz[z] |= (uint64_t)quant8(e, W, q, 64 * (z) + 8 * v) << (8 * v);                      \
    } while (0)

static AVX512 void fdct16_avx512(const int16_t *src, size_t ys, size_t zs, double *out, const dctvol__enc *e,
                                 int32_t *q, uint64_t nz[8])
{
    double t2[512];
    unsigned z, v;
    for (z = 0; z < 8; z++) {
        const int16_t *pl = src + z * zs;
        double *o = t2 + z * 64;
        __m128i r0, r1, r2, r3, r4, r5, r6, r7, c0, c1, c2, c3, c4, c5, c6, c7;
        __m256i s0, s1, s2, s3, d0, d1, d2, d3, m, n, pq, pmq;
        V8 X0, X1, X2, X3, X4, X5, X6, X7, Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7;
        r0 = _mm_loadu_si128((const __m128i *)(const void *)pl);
        r1 = _mm_loadu_si128((const __m128i *)(const void *)(pl + ys));
        r2 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 2 * ys));
        r3 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 3 * ys));
        r4 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 4 * ys));
        r5 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 5 * ys));
        r6 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 6 * ys));
        r7 = _mm_loadu_si128((const __m128i *)(const void *)(pl + 7 * ys));
        {
            __m128i t0 = _mm_unpacklo_epi16(r0, r1), t1 = _mm_unpackhi_epi16(r0, r1);
            __m128i t2_ = _mm_unpacklo_epi16(r2, r3), t3 = _mm_unpackhi_epi16(r2, r3);
            __m128i t4 = _mm_unpacklo_epi16(r4, r5), t5 = _mm_unpackhi_epi16(r4, r5);
            __m128i t6 = _mm_unpacklo_epi16(r6, r7), t7 = _mm_unpackhi_epi16(r6, r7);
            __m128i u0 = _mm_unpacklo_epi32(t0, t2_), u1 = _mm_unpackhi_epi32(t0, t2_);
            __m128i u2 = _mm_unpacklo_epi32(t1, t3), u3 = _mm_unpackhi_epi32(t1, t3);
            __m128i u4 = _mm_unpacklo_epi32(t4, t6), u5 = _mm_unpackhi_epi32(t4, t6);
            __m128i u6 = _mm_unpacklo_epi32(t5, t7), u7 = _mm_unpackhi_epi32(t5, t7);
            c0 = _mm_unpacklo_epi64(u0, u4);
            c1 = _mm_unpackhi_epi64(u0, u4);
            c2 = _mm_unpacklo_epi64(u1, u5);
            c3 = _mm_unpackhi_epi64(u1, u5);
            c4 = _mm_unpacklo_epi64(u2, u6);
            c5 = _mm_unpackhi_epi64(u2, u6);
            c6 = _mm_unpacklo_epi64(u3, u7);
            c7 = _mm_unpackhi_epi64(u3, u7);
        }
        {
            __m256i C0 = _mm256_cvtepi16_epi32(c0), C1 = _mm256_cvtepi16_epi32(c1);
            __m256i C2 = _mm256_cvtepi16_epi32(c2), C3 = _mm256_cvtepi16_epi32(c3);
            __m256i C4 = _mm256_cvtepi16_epi32(c4), C5 = _mm256_cvtepi16_epi32(c5);
            __m256i C6 = _mm256_cvtepi16_epi32(c6), C7 = _mm256_cvtepi16_epi32(c7);
            s0 = _mm256_add_epi32(C0, C7);
            s1 = _mm256_add_epi32(C1, C6);
            s2 = _mm256_add_epi32(C2, C5);
            s3 = _mm256_add_epi32(C3, C4);
            d0 = _mm256_sub_epi32(C0, C7);
            d1 = _mm256_sub_epi32(C1, C6);
            d2 = _mm256_sub_epi32(C2, C5);
            d3 = _mm256_sub_epi32(C3, C4);
        }
        pq = _mm256_add_epi32(s0, s3);
        pmq = _mm256_add_epi32(s1, s2);
        m = _mm256_sub_epi32(s0, s3);
        n = _mm256_sub_epi32(s1, s2);
        s0 = _mm256_add_epi32(pq, pmq);
        pmq = _mm256_sub_epi32(pq, pmq);
        pq = s0;
        {
            V8 M = _mm512_cvtepi32_pd(m), N = _mm512_cvtepi32_pd(n);
            X0 = WMUL(WC(H4), _mm512_cvtepi32_pd(pq));
            X4 = WMUL(WC(H4), _mm512_cvtepi32_pd(pmq));
            X2 = WADD(WMUL(WC(H2), M), WMUL(WC(H6), N));
            X6 = WSUB(WMUL(WC(H6), M), WMUL(WC(H2), N));
            FDCT8W_ODD(_mm512_cvtepi32_pd(d0), _mm512_cvtepi32_pd(d1), _mm512_cvtepi32_pd(d2),
                       _mm512_cvtepi32_pd(d3), X1, X3, X5, X7);
        }
        /* X_u lanes y -> rows y lanes u */
        TR8(X0, X1, X2, X3, X4, X5, X6, X7);
        FDCT8W(X0, X1, X2, X3, X4, X5, X6, X7, Y0, Y1, Y2, Y3, Y4, Y5, Y6, Y7);
        _mm512_storeu_pd(o, Y0);
        _mm512_storeu_pd(o + 8, Y1);
        _mm512_storeu_pd(o + 16, Y2);
        _mm512_storeu_pd(o + 24, Y3);
        _mm512_storeu_pd(o + 32, Y4);
        _mm512_storeu_pd(o + 40, Y5);
        _mm512_storeu_pd(o + 48, Y6);
        _mm512_storeu_pd(o + 56, Y7);
    }
    if (e)
        for (v = 0; v < 8; v++)
            nz[v] = 0;
    for (v = 0; v < 8; v++) {
        V8 W0, W1, W2, W3, W4, W5, W6, W7;
        FDCT8W(_mm512_loadu_pd(t2 + 8 * v), _mm512_loadu_pd(t2 + 64 + 8 * v), _mm512_loadu_pd(t2 + 128 + 8 * v),
               _mm512_loadu_pd(t2 + 192 + 8 * v), _mm512_loadu_pd(t2 + 256 + 8 * v), _mm512_loadu_pd(t2 + 320 + 8 * v),
               _mm512_loadu_pd(t2 + 384 + 8 * v), _mm512_loadu_pd(t2 + 448 + 8 * v), W0, W1, W2, W3, W4, W5, W6, W7);
        ZOUT8(W0, 0);
        ZOUT8(W1, 1);
        ZOUT8(W2, 2);
        ZOUT8(W3, 3);
        ZOUT8(W4, 4);
        ZOUT8(W5, 5);
        ZOUT8(W6, 6);
        ZOUT8(W7, 7);
    }
    if (e)
        nz[0] &= ~(uint64_t)1;
}

/* quant8 over an array, as the z pass runs it */
static AVX512 void quantize_avx512(const dctvol__enc *e, const double *f, int32_t *q, uint64_t nz[8])
{
    unsigned n;
    for (n = 0; n < 8; n++)
        nz[n] = 0;
    for (n = 0; n < 512; n += 8) {
        V8 W = _mm512_loadu_pd(f + n);
        if (_mm512_cmp_pd_mask(abs8(W), _mm512_loadu_pd(e->qzero + n), _CMP_GE_OQ))
            nz[n >> 6] |= (uint64_t)quant8(e, W, q, n) << (n & 63);
    }
    nz[0] &= ~(uint64_t)1;
}
#endif

/* ---- quantization (portable) ---------------------------------------------------- */

static int32_t round_half_away(double t)
{
    return (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
}

#define Q_EPS (1.0 / 16777216)   /* 2^-24: the margin to a rounding boundary */
#define Q_BIG 1048576.0          /* 2^20: above it, divide */

/* round(f / qeff) through the reciprocal, or the division near a boundary. */
static inline int32_t quant1(double f, double recip, double qeff)
{
    double u = f * recip, v = u < 0 ? u - 0.5 : u + 0.5, a = v < 0 ? -v : v;
    if (a < Q_BIG) {
        int32_t k = (int32_t)v;
        double fr = v - (double)k;
        fr = fr < 0 ? -fr : fr;
        if (fr >= Q_EPS && fr <= 1 - Q_EPS)
            return k;
    }
    return round_half_away(f / qeff);
}

void dctvol__quantize(const dctvol__enc *e, const double f[512], int32_t q[512], uint64_t nz[8], int simd)
{
    unsigned n;
#ifdef DCTVOL__FDCT_AVX2
    if (simd >= 2) {
        quantize_avx512(e, f, q, nz);
        return;
    }
    if (simd) {
        quantize_avx2(e, f, q, nz);
        return;
    }
#endif
    (void)simd;
    memset(nz, 0, 8 * sizeof nz[0]);
    for (n = 1; n < 512; n++) {
        double a = f[n] < 0 ? -f[n] : f[n];
        int32_t k;
        if (a < e->qzero[n])
            continue;
        k = quant1(f[n], e->qrecip[n], e->qeff[n]);
        if (k) {
            q[n] = k;
            nz[n >> 6] |= (uint64_t)1 << (n & 63);
        }
    }
}

void dctvol__fdct16(const int16_t *p, size_t ys, size_t zs, double out[512], int simd)
{
    int32_t blk[512];
    unsigned x, y, z;
#ifdef DCTVOL__FDCT_AVX2
    if (simd >= 2) {
        fdct16_avx512(p, ys, zs, out, NULL, NULL, NULL);
        return;
    }
    if (simd) {
        fdct16_avx2(p, ys, zs, out, NULL, NULL, NULL);
        return;
    }
#endif
    (void)simd;
    for (z = 0; z < 8; z++)
        for (y = 0; y < 8; y++)
            for (x = 0; x < 8; x++)
                blk[(z * 8 + y) * 8 + x] = p[z * zs + y * ys + x];
    dctvol__fdct(blk, out);
}

void dctvol__fdct_quant(const dctvol__enc *e, const int16_t *p, size_t ys, size_t zs, double f[512], int32_t q[512],
                        uint64_t nz[8], int simd)
{
#ifdef DCTVOL__FDCT_AVX2
    if (simd >= 2) {
        fdct16_avx512(p, ys, zs, f, e, q, nz);
        return;
    }
    if (simd) {
        fdct16_avx2(p, ys, zs, f, e, q, nz);
        return;
    }
#endif
    (void)simd;
    dctvol__fdct16(p, ys, zs, f, 0);
    dctvol__quantize(e, f, q, nz, 0);
}
