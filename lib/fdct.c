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
 * converts them and calls dctvol__fdct; the AVX2 code (GNU C on x86-64,
 * chosen at run time, DCTVOL_NO_SIMD removes it) evaluates every
 * coefficient with the same operations in the same order, four lanes a
 * vector, and no FMA (intrinsics for the multiply and the add apart; gcc
 * and clang do not contract intrinsics either under -ffp-contract=off):
 *   - along x, 8 rows of a plane at once: an 8x8 int16 transpose puts x in
 *     separate registers, one row a lane (8 int32 lanes); the first stages
 *     (s_n, d_n, s0+s3, ...) are sums of integers, exact in int32 as they
 *     are in double, converted to double before the first multiply;
 *   - 4x4 transposes of the results make the lanes the x frequencies, the
 *     pass along y runs at once on the 8 rows of the plane in registers;
 *   - along z, 8 planes, x frequencies in the lanes.
 * Per block about 1,500 vector operations instead of about 12,000 scalar
 * ones (bench: 902 ns -> see docs/ACCURACY.md).
 *
 * The constants are cos(m pi / 16) / 2 and 1/sqrt(8), to 21 significant
 * digits (more than double holds; the compiler rounds them correctly).
 */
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
/* FDCT8 on four lanes, the same operations as the scalar macro. */
#define V4 __m256d
#define VADD _mm256_add_pd
#define VSUB _mm256_sub_pd
#define VMUL _mm256_mul_pd
#define VC(c) _mm256_set1_pd(c)

static AVX2 inline void fdct8_odd(V4 d0, V4 d1, V4 d2, V4 d3, V4 *X1, V4 *X3, V4 *X5, V4 *X7)
{
    *X1 = VADD(VADD(VADD(VMUL(VC(H1), d0), VMUL(VC(H3), d1)), VMUL(VC(H5), d2)), VMUL(VC(H7), d3));
    *X3 = VSUB(VSUB(VSUB(VMUL(VC(H3), d0), VMUL(VC(H7), d1)), VMUL(VC(H1), d2)), VMUL(VC(H5), d3));
    *X5 = VADD(VADD(VSUB(VMUL(VC(H5), d0), VMUL(VC(H1), d1)), VMUL(VC(H7), d2)), VMUL(VC(H3), d3));
    *X7 = VSUB(VADD(VSUB(VMUL(VC(H7), d0), VMUL(VC(H5), d1)), VMUL(VC(H3), d2)), VMUL(VC(H1), d3));
}

static AVX2 inline void fdct8_v(const V4 x[8], V4 X[8])
{
    V4 s0 = VADD(x[0], x[7]), s1 = VADD(x[1], x[6]), s2 = VADD(x[2], x[5]), s3 = VADD(x[3], x[4]);
    V4 d0 = VSUB(x[0], x[7]), d1 = VSUB(x[1], x[6]), d2 = VSUB(x[2], x[5]), d3 = VSUB(x[3], x[4]);
    V4 p = VADD(s0, s3), q = VADD(s1, s2), m = VSUB(s0, s3), n = VSUB(s1, s2);
    X[0] = VMUL(VC(H4), VADD(p, q));
    X[4] = VMUL(VC(H4), VSUB(p, q));
    X[2] = VADD(VMUL(VC(H2), m), VMUL(VC(H6), n));
    X[6] = VSUB(VMUL(VC(H6), m), VMUL(VC(H2), n));
    fdct8_odd(d0, d1, d2, d3, &X[1], &X[3], &X[5], &X[7]);
}

/* (a b c d) rows -> columns */
static AVX2 inline void tr4(V4 a, V4 b, V4 c, V4 d, V4 *o0, V4 *o1, V4 *o2, V4 *o3)
{
    V4 t0 = _mm256_unpacklo_pd(a, b), t1 = _mm256_unpackhi_pd(a, b);
    V4 t2 = _mm256_unpacklo_pd(c, d), t3 = _mm256_unpackhi_pd(c, d);
    *o0 = _mm256_permute2f128_pd(t0, t2, 0x20);
    *o1 = _mm256_permute2f128_pd(t1, t3, 0x20);
    *o2 = _mm256_permute2f128_pd(t0, t2, 0x31);
    *o3 = _mm256_permute2f128_pd(t1, t3, 0x31);
}

static AVX2 inline V4 lo4(__m256i v)
{
    return _mm256_cvtepi32_pd(_mm256_castsi256_si128(v));
}

static AVX2 inline V4 hi4(__m256i v)
{
    return _mm256_cvtepi32_pd(_mm256_extracti128_si256(v, 1));
}

static AVX2 void fdct16_avx2(const int16_t *src, size_t ys, size_t zs, double out[512])
{
    double t2[512];
    unsigned z, y, v, h, u;
    for (z = 0; z < 8; z++) {
        const int16_t *pl = src + z * zs;
        __m128i r[8], t[8], c[8];
        __m256i C[8], s0, s1, s2, s3, d0, d1, d2, d3, e0, e4, m, n;
        V4 X[8][2], R[8][2], Y[8];
        for (y = 0; y < 8; y++)
            r[y] = _mm_loadu_si128((const __m128i *)(const void *)(pl + y * ys));
        /* 8x8 int16 transpose: c[x] holds x of rows y = 0..7 */
        for (y = 0; y < 8; y += 2) {
            t[y] = _mm_unpacklo_epi16(r[y], r[y + 1]);
            t[y + 1] = _mm_unpackhi_epi16(r[y], r[y + 1]);
        }
        {
            __m128i u0 = _mm_unpacklo_epi32(t[0], t[2]), u1 = _mm_unpackhi_epi32(t[0], t[2]);
            __m128i u2 = _mm_unpacklo_epi32(t[1], t[3]), u3 = _mm_unpackhi_epi32(t[1], t[3]);
            __m128i u4 = _mm_unpacklo_epi32(t[4], t[6]), u5 = _mm_unpackhi_epi32(t[4], t[6]);
            __m128i u6 = _mm_unpacklo_epi32(t[5], t[7]), u7 = _mm_unpackhi_epi32(t[5], t[7]);
            c[0] = _mm_unpacklo_epi64(u0, u4);
            c[1] = _mm_unpackhi_epi64(u0, u4);
            c[2] = _mm_unpacklo_epi64(u1, u5);
            c[3] = _mm_unpackhi_epi64(u1, u5);
            c[4] = _mm_unpacklo_epi64(u2, u6);
            c[5] = _mm_unpackhi_epi64(u2, u6);
            c[6] = _mm_unpacklo_epi64(u3, u7);
            c[7] = _mm_unpackhi_epi64(u3, u7);
        }
        for (u = 0; u < 8; u++)
            C[u] = _mm256_cvtepi16_epi32(c[u]);
        /* along x: the integer stages, exact */
        s0 = _mm256_add_epi32(C[0], C[7]);
        s1 = _mm256_add_epi32(C[1], C[6]);
        s2 = _mm256_add_epi32(C[2], C[5]);
        s3 = _mm256_add_epi32(C[3], C[4]);
        d0 = _mm256_sub_epi32(C[0], C[7]);
        d1 = _mm256_sub_epi32(C[1], C[6]);
        d2 = _mm256_sub_epi32(C[2], C[5]);
        d3 = _mm256_sub_epi32(C[3], C[4]);
        e0 = _mm256_add_epi32(s0, s3); /* p */
        e4 = _mm256_add_epi32(s1, s2); /* q */
        m = _mm256_sub_epi32(s0, s3);
        n = _mm256_sub_epi32(s1, s2);
        s0 = _mm256_add_epi32(e0, e4); /* p + q */
        s1 = _mm256_sub_epi32(e0, e4); /* p - q */
        for (h = 0; h < 2; h++) {
            V4 P = h ? hi4(s0) : lo4(s0), Q = h ? hi4(s1) : lo4(s1);
            V4 M = h ? hi4(m) : lo4(m), N = h ? hi4(n) : lo4(n);
            V4 D0 = h ? hi4(d0) : lo4(d0), D1 = h ? hi4(d1) : lo4(d1);
            V4 D2 = h ? hi4(d2) : lo4(d2), D3 = h ? hi4(d3) : lo4(d3);
            X[0][h] = VMUL(VC(H4), P);
            X[4][h] = VMUL(VC(H4), Q);
            X[2][h] = VADD(VMUL(VC(H2), M), VMUL(VC(H6), N));
            X[6][h] = VSUB(VMUL(VC(H6), M), VMUL(VC(H2), N));
            fdct8_odd(D0, D1, D2, D3, &X[1][h], &X[3][h], &X[5][h], &X[7][h]);
        }
        /* X[u][h] lanes y = 4h..4h+3 -> R[y][uh] lanes u = 4uh..4uh+3 */
        for (h = 0; h < 2; h++)
            for (u = 0; u < 2; u++)
                tr4(X[4 * u][h], X[4 * u + 1][h], X[4 * u + 2][h], X[4 * u + 3][h], &R[4 * h][u], &R[4 * h + 1][u],
                    &R[4 * h + 2][u], &R[4 * h + 3][u]);
        /* along y */
        for (u = 0; u < 2; u++) {
            V4 x8[8];
            for (y = 0; y < 8; y++)
                x8[y] = R[y][u];
            fdct8_v(x8, Y);
            for (v = 0; v < 8; v++)
                _mm256_storeu_pd(t2 + (z * 8 + v) * 8 + 4 * u, Y[v]);
        }
    }
    /* along z */
    for (v = 0; v < 8; v++)
        for (u = 0; u < 2; u++) {
            V4 x8[8], W[8];
            for (z = 0; z < 8; z++)
                x8[z] = _mm256_loadu_pd(t2 + (z * 8 + v) * 8 + 4 * u);
            fdct8_v(x8, W);
            for (z = 0; z < 8; z++)
                _mm256_storeu_pd(out + (z * 8 + v) * 8 + 4 * u, W[z]);
        }
}
#endif

void dctvol__fdct16(const int16_t *p, size_t ys, size_t zs, double out[512], int simd)
{
    int32_t blk[512];
    unsigned x, y, z;
#ifdef DCTVOL__FDCT_AVX2
    if (simd) {
        fdct16_avx2(p, ys, zs, out);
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
