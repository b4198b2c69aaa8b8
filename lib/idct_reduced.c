/*
 * idct_reduced.c - reduced-size inverse 3D DCT: the n^3 lowest-frequency
 * coefficients of an 8x8x8 block (n = 4, 2 or 1) to the block at 1/(8/n)
 * of its resolution, for level-of-detail decoding (issue 14).
 *
 * What: out(x,y,z) = round(sum_{i,j,k<n} B[i][x] B[j][y] B[k][z] c(i,j,k)),
 * x, y, z < n, saturated to [-2^(bits-1), 2^(bits-1) - 1] as dctvol__idct,
 * with B = sqrt(n/8) A_n and A_n the orthonormal n-point DCT-II matrix
 * (A_n[0][x] = sqrt(1/n), A_n[i][x] = sqrt(2/n) cos((2x+1) i pi / (2n))).
 * The sqrt(n/8) per axis makes B[0][x] = 1/sqrt(8) for every n, the 8-point
 * DC weight: a constant block decodes to the same constant at every size,
 * and each output is the value the band-limited block takes at the centre
 * of its (8/n)^3 cell (the n-point transform of the first n harmonics). The
 * same construction as libjpeg's scaled decoding (jidctred.c, 2D, 1/2 to
 * 1/8); Yeo and Liu's DC approximation (Section IV) is n = 1, and it is the
 * 1^3 case here exactly: round(c(0,0,0) / (16 sqrt 2)).
 *
 * How: separably along x, y, z, each pass an exact integer n x n matrix
 * (constants round(2^27 B), below) followed by one round-to-nearest descale
 * (floor((v + 2^(s-1)) / 2^s)): pass 1 keeps 10 fraction bits (s = 17),
 * pass 2 too (s = 27), pass 3 descales to voxels (s = 37). int64
 * throughout; integer only (it would build for the FPU-less Cortex-M4).
 *
 * Overflow: B has orthonormal rows times sqrt(n/8) <= 1/sqrt 2, so every
 * partial transform of a line has L2 norm at most the block's, N =
 * 2^(bits+5) <= 2^21 under dctvol__idct's precondition (sum(c^2) <=
 * 2^(2 bits + 10)), times its scale: pass-1 sums <= 2^21 2^27 = 2^48,
 * pass-2 inputs <= 2^31 (2^21 at scale 2^10), sums <= 2^58, pass-3 the
 * same, all far below 2^63.
 *
 * Precision: the constants' rounding (half a unit in 2^27, relative
 * 2^-28.5 of the largest) times the norm N gives at most 2^-7.5 voxel at
 * 16 bits; each intermediate descale adds at most 2^-11 of a unit per
 * term; so the output is the exact value rounded, but within 0.01 of a
 * half, where the two may round apart by 1. tests/test_idct_reduced.c
 * measures it against the same operation in double (its table, per depth
 * and size, is printed by the test).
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

/* round(2^27 B[i][x]) for n = 4, 2, 1, as W[x n + i]:
 *   47453133 = 2^27 x 0.353553390593 (1/sqrt 8, the DC weight)
 *   62000506 = 2^27 x 0.461939766256 (cos(pi/8) / 2)
 *   25681450 = 2^27 x 0.191341716183 (cos(3 pi/8) / 2) */
#define RD 47453133
#define R1 62000506
#define R3 25681450
static const int64_t W4[16] = {
    RD, R1,  RD,  R3,  /* x = 0 */
    RD, R3,  -RD, -R1, /* x = 1 */
    RD, -R3, -RD, R1,  /* x = 2 */
    RD, -R1, RD,  -R3, /* x = 3 */
};
static const int64_t W2[4] = {RD, RD, RD, -RD};
static const int64_t W1[1] = {RD};

void dctvol__idct_reduced(const int32_t coef[512], int16_t *out, unsigned size, unsigned bits)
{
    const unsigned n = size == 4 ? 4 : size == 2 ? 2 : 1; /* any other size: 1 */
    const int64_t *W = n == 4 ? W4 : n == 2 ? W2 : W1;
    const int64_t hi = ((int64_t)1 << (bits - 1)) - 1, lo = -hi - 1;
    int64_t t1[64], t2[64];
    unsigned x, y, z, i;

    /* pass 1, along x: t1[k][j][x] at scale 2^10 */
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                int64_t s = 0;
                for (i = 0; i < n; i++)
                    s += W[x * n + i] * coef[(z * 8 + y) * 8 + i];
                t1[(z * n + y) * n + x] = rnd(s, 17);
            }
    /* pass 2, along y: t2[k][y][x] at scale 2^10 */
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                int64_t s = 0;
                for (i = 0; i < n; i++)
                    s += W[y * n + i] * t1[(z * n + i) * n + x];
                t2[(z * n + y) * n + x] = rnd(s, 27);
            }
    /* pass 3, along z: voxels, saturated */
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                int64_t s = 0, v;
                for (i = 0; i < n; i++)
                    s += W[z * n + i] * t2[(i * n + y) * n + x];
                v = rnd(s, 37);
                out[(z * n + y) * n + x] = (int16_t)(v < lo ? lo : v > hi ? hi : v);
            }
}
