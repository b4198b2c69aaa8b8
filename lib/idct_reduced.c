/*
 * idct_reduced.c - reduced-size inverse 3D DCT: the n^3 lowest-frequency
 * coefficients of an 8x8x8 block (n = 4, 2 or 1) to the block at 1/(8/n)
 * of its resolution, and its general form, the block's first n harmonics
 * evaluated between voxels, for level-of-detail decoding (issue 14).
 *
 * What: with A8_i(t) = k_i cos((2t+1) i pi / 16) (k_0 = 1/sqrt 8, k_i =
 * 1/2; voxel x of the block is at t = x), dctvol__idct_at gives
 *   out(x,y,z) = round(sum_{i,j,k<n} A8_i(tx) A8_j(ty) A8_k(tz) c(i,j,k))
 * at half-integer positions t = m + 1/2 (m = 0..7, given per axis; m = 8
 * stands for t = -1/2, the centre of the even extension's symmetry, and
 * dctvol__fold_pos takes any other half-integer there), i.e.
 * the block low-passed to its first n harmonics per axis and sampled
 * between voxels, saturated to [-2^(bits-1), 2^(bits-1) - 1] as
 * dctvol__idct. dctvol__idct_reduced is the case of the cell centres, m =
 * (8/n) x + 4/n - 1 for x < n, where A8_i(m + 1/2) = sqrt(n/8) A_n[i][x]
 * with A_n the orthonormal n-point DCT-II: the n-point inverse transform
 * of the first n harmonics, scaled by sqrt(n/8) per axis so that a
 * constant block decodes to the same constant at every size. The same
 * construction as libjpeg's scaled decoding (jidctred.c, 2D, 1/2 to 1/8);
 * Yeo and Liu's DC approximation (Section IV) is n = 1 exactly:
 * round(c(0,0,0) / (16 sqrt 2)). Other positions serve reduced grids whose
 * cells are not aligned with the block's (a macro-block origin at an odd
 * multiple of 29 voxels; notes of issue 14).
 *
 * How: separably along x, y, z, each pass an exact integer matrix
 * (constants round(2^28 A8_i(m + 1/2)), the table W8 below) followed by
 * one round-to-nearest descale (floor((v + 2^(s-1)) / 2^s)): pass 1 keeps
 * 11 fraction bits (s = 17), pass 2 too (s = 28), pass 3 descales to
 * voxels (s = 39). int64 throughout; integer only (it would build for the
 * FPU-less Cortex-M4).
 *
 * Overflow: a row of W8 over i < n has L2 norm at most sqrt(15/8) = 1.37
 * (2^0.46) times 2^28, so each pass multiplies a line's norm by at most
 * 2^0.46; under dctvol__idct's precondition (sum(c^2) <= 2^(2 bits + 10),
 * N = 2^(bits+5) <= 2^21): pass-1 sums <= 2^49.5, pass-2 inputs <= 2^32.5
 * and sums <= 2^61, pass-3 inputs <= 2^33.5 and sums <= 2^62, all below
 * 2^63. At the cell centres of dctvol__idct_reduced the rows are
 * orthonormal times sqrt(n/8) and the sums stay below 2^60.
 *
 * Precision: the constants' rounding (half a unit in 2^28) times the norm
 * gives at most 2^-8 voxel at 16 bits; each intermediate descale adds at
 * most 2^-12 of a unit per term; so the output is the exact value rounded,
 * but within about 0.01 of a half, where the two may round apart by 1.
 * tests/test_idct_reduced.c measures it against the same operation in
 * double (the table it prints, per depth and size).
 */
#include "internal.h"

/* floor(v / 2^s), as lib/idct.c's fsr64 */
static int64_t fsr(int64_t v, unsigned s)
{
    int64_t m = -(int64_t)(v < 0);
    return ((v ^ m) >> s) ^ m;
}

static int64_t rnd(int64_t v, unsigned s)
{
    return fsr(v + ((int64_t)1 << (s - 1)), s);
}

/*
 * round(2^28 A8_i(m + 1/2)), A8_i(t) = k_i cos((2t + 1) i pi / 16) (k_0 =
 * 1/sqrt 8, k_i = 1/2), the 8-point basis between voxels m and m + 1; row m,
 * harmonic i; row 8 is t = -1/2 (cos(0) / 2 for every i > 0), the face
 * between the block and the one before it, where the cosine series is
 * even: a position outside the block is folded into rows 0..8 by
 * dctvol__fold_pos. Reduced size n takes m = (8/n) x + 4/n - 1 and i < n,
 * where A8_i(m + 1/2) = sqrt(n/8) A_n[i][x]. Values:
 *   RD =  94906266 = 2^28 x 0.353553390593 (1/sqrt 8 = cos(pi/4) / 2)
 *   R1 = 124001012 = 2^28 x 0.461939766256 (cos(pi/8) / 2)
 *   R3 =  51362901 = 2^28 x 0.191341716183 (cos(3 pi/8) / 2)
 *   RH = 134217728 = 2^28 x 0.5 (cos(0) / 2 and cos(pi) / 2)
 */
#define RD 94906266
#define R1 124001012
#define R3 51362901
#define RH 134217728
static const int64_t W8[72] = {
    RD, R1,  RD,  R3,  0,   -R3, -RD, -R1, /* t = 0.5 */
    RD, RD,  0,   -RD, -RH, -RD, 0,   RD,  /* t = 1.5 */
    RD, R3,  -RD, -R1, 0,   R1,  RD,  -R3, /* t = 2.5 */
    RD, 0,   -RH, 0,   RH,  0,   -RH, 0,   /* t = 3.5 */
    RD, -R3, -RD, R1,  0,   -R1, RD,  R3,  /* t = 4.5 */
    RD, -RD, 0,   RD,  -RH, RD,  0,   -RD, /* t = 5.5 */
    RD, -R1, RD,  -R3, 0,   R3,  -RD, R1,  /* t = 6.5 */
    RD, -RH, RH,  -RH, RH,  -RH, RH,  -RH, /* t = 7.5 */
    RD, RH,  RH,  RH,  RH,  RH,  RH,  RH,  /* t = -0.5 */
};

unsigned dctvol__fold_pos(int32_t u)
{
    /* u = 2t + 1; the basis is even in u and of period 32 */
    u = u < 0 ? -u : u;
    u %= 32;
    if (u > 16)
        u = 32 - u;
    return u == 0 ? 8u : (unsigned)(u / 2 - 1);
}

static unsigned pos(uint8_t m)
{
    return m > 8 ? 8u : m;
}

static unsigned cap8(unsigned v)
{
    if (v > 8)
        return 8;
    return v;
}

void dctvol__idct_at(const int32_t coef[512], unsigned n, const uint8_t m[3][8], const unsigned cnt[3], int16_t *out,
                     unsigned bits)
{
    const int64_t hi = ((int64_t)1 << (bits - 1)) - 1, lo = -hi - 1;
    const unsigned nx = cap8(cnt[0]), ny = cap8(cnt[1]), nz = cap8(cnt[2]);
    int64_t t1[512], t2[512];
    unsigned x, y, z, i;

    if (n > 8)
        n = 8;
    /* pass 1, along x: t1[k][j][x] at scale 2^11, for j, k < n */
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < nx; x++) {
                const int64_t *w = W8 + 8 * pos(m[0][x]);
                int64_t s = 0;
                for (i = 0; i < n; i++)
                    s += w[i] * coef[(z * 8 + y) * 8 + i];
                t1[(z * 8 + y) * 8 + x] = rnd(s, 17);
            }
    /* pass 2, along y: t2[k][y][x] at scale 2^11 */
    for (z = 0; z < n; z++)
        for (y = 0; y < ny; y++) {
            const int64_t *w = W8 + 8 * pos(m[1][y]);
            for (x = 0; x < nx; x++) {
                int64_t s = 0;
                for (i = 0; i < n; i++)
                    /* cppcheck-suppress uninitvar ; pass 1 wrote t1[(k 8 + j) 8 + x] for j, k < n, x < nx */
                    s += w[i] * t1[(z * 8 + i) * 8 + x];
                t2[(z * 8 + y) * 8 + x] = rnd(s, 28);
            }
        }
    /* pass 3, along z: voxels, saturated */
    for (z = 0; z < nz; z++) {
        const int64_t *w = W8 + 8 * pos(m[2][z]);
        for (y = 0; y < ny; y++)
            for (x = 0; x < nx; x++) {
                int64_t s = 0, v;
                for (i = 0; i < n; i++)
                    s += w[i] * t2[(i * 8 + y) * 8 + x];
                v = rnd(s, 39);
                out[(z * ny + y) * nx + x] = (int16_t)(v < lo ? lo : v > hi ? hi : v);
            }
    }
}

void dctvol__idct_reduced(const int32_t coef[512], int16_t *out, unsigned size, unsigned bits)
{
    const unsigned n = size == 4 ? 4 : size == 2 ? 2 : 1; /* any other size: 1 */
    const unsigned cnt[3] = {n, n, n};
    uint8_t m[3][8];
    unsigned a, x;
    for (a = 0; a < 3; a++)
        for (x = 0; x < n; x++)
            m[a][x] = (uint8_t)((8 / n) * x + 4 / n - 1); /* the centre of cell x */
    dctvol__idct_at(coef, n, (const uint8_t(*)[8])m, cnt, out, bits);
}
