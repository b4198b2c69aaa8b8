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
 * The constants are cos(m pi / 16) / 2 and 1/sqrt(8), to 21 significant
 * digits (more than double holds; the compiler rounds them correctly).
 */
#include "internal.h"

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
