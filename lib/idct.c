/*
 * idct.c - integer inverse 3D DCT of one 8x8x8 block.
 *
 * What: out(x,y,z) = round(sum_{i,j,k} A[i][x] A[j][y] A[k][z] c(i,j,k)),
 * saturated to [-2^(bits-1), 2^(bits-1) - 1], the inverse of the
 * orthonormal DCT-II of Yeo and Liu, TVCG 1995, eq. 6-7 (A as in fdct.c),
 * in integer arithmetic only (no floating point: it builds for an FPU-less
 * Cortex-M4), for any bits in 1..16 and any coefficients that meet the
 * precondition sum(c^2) <= 2^(2 bits + 10), i.e. ||c||_2 <= N = 2^(bits+5).
 *
 * How: separably, along x (pass 1, one row of 8 contiguous coefficients at
 * a time), then y (pass 2), then z (pass 3); passes 2 and 3 take the 8
 * lines of a plane together with x innermost, so that gcc -O2 vectorizes
 * them where the type allows. Each 8-point line uses the flow graph of
 * C. Loeffler, A. Ligtenberg, G. Moschytz, "Practical fast 1-D DCT
 * algorithms with 11 multiplications", ICASSP 1989, in its IDCT direction
 * (12 multiplies with the DC weight, 32 adds; IDCT8 below): with
 * c_m = cos(m pi/16), it computes y_n = sqrt(8) x_n (x the orthonormal
 * IDCT of the 8 inputs X) as y_n = E_n + O_n, y_{7-n} = E_n - O_n,
 *   E:  (X0 +- X4), and the rotation of (X2, X6) by
 *       z = (X2+X6) sqrt2 c6,  p = z + X2 sqrt2 (c2-c6),  q = z - X6 sqrt2 (c2+c6);
 *   O:  O_n = own input * o + two pair sums * l + (X1+X3+X5+X7) sqrt2 c3,
 *       o1..o7 = sqrt2 (+-c1 + c3 +- c5 +- c7), l = sqrt2 (c7-c3),
 *       -sqrt2 (c1+c3), -sqrt2 (c3+c5), sqrt2 (c5-c3)
 * (derived from the rows of A; every constant's real value is beside it).
 * Constants are integers round(2^CB value). There is no rounding inside a
 * pass: each pass is an exact integer 8x8 matrix W followed by one
 * round-to-nearest descale, floor((v + 2^(s-1)) / 2^s).
 *
 * Scaling: three sqrt(8)-scaled passes would give 16 sqrt(2), not a power
 * of two, so pass 1 uses the constants divided by sqrt(2) (gain 2, the DC
 * weight becomes 1/sqrt(2)); passes 2 and 3 keep the LLM gain sqrt(8) (DC
 * weight exactly 2^CB); 2 * sqrt(8) * sqrt(8) = 16 = 2^4.
 *
 * Variants, by intermediate precision:
 *   default (dctvol__idct), every bits: int64, CB = 29; pass 1 keeps
 *     F1 = 9 fraction bits (s1 = 21), pass 2 F2 = 8 at scale sqrt(8) 2^F2
 *     (s2 = 30), pass 3 descales to voxels (s3 = 40).
 *   fast (dctvol__idct_fast): int32, which the compiler vectorizes in
 *     passes 2 and 3 (4 lanes with SSE2, 8 with AVX2): bits 1..8 CB = 13,
 *     F1 = 3, F2 = 1; bits 9..12 CB = 11, F1 = 1, F2 = -1; bits 13..16:
 *     int32 cannot hold a useful precision there, so it is the default.
 * Why int64 for the default even at 12 bits: the error from rounding the
 * constants is proportional to the block norm (up to N = 2^17 at 12 bits),
 * so a sub-voxel rigorous bound and the IEEE 1180 limits on 12-bit data
 * need about 20 constant bits on 18-bit magnitudes, beyond 32-bit products.
 *
 * Code paths (all give the same bits; see "Sparsity" for the proof idea):
 *   portable C: every pass scalar except what the compiler vectorizes
 *     (SSE2 has no 64-bit multiply, so the int64 passes stay scalar; a
 *     version on SSE2's two-lane _mm_mul_epu32 measured no faster);
 *   AVX2 (GNU C on x86-64, chosen at run time with __builtin_cpu_supports;
 *     DCTVOL_NO_SIMD removes it): the default's three passes four lines a
 *     vector on _mm256_mul_epu32 (unsigned 32x32->64). Each input x,
 *     |x| < 2^31, is carried as u = x + 2^31, each output computed as
 *     sum_k W[n][k] u_k - 2^31 sum_k W[n][k] + rounding + bias modulo
 *     2^64, with W the flow's effective weights (the sums of its constants
 *     that multiply input k on the way to output n) - the same integers as
 *     the flow. The bias (2^(31+s) for passes 1, 2; 2^62 for pass 3) makes
 *     every true sum lie in [0, 2^63) (the sums are below 2^61.4, the
 *     inputs below 2^30.5), so the modular result is exact and the logical
 *     shift floors; pass 1 transposes four rows in and out. The fast
 *     variant's int32 code is compiled a second time for AVX2.
 * The two work arrays are one array with a 256-byte gap: 4096 bytes apart,
 * the loads of one and the stores of the other alias in the L1 (4K
 * aliasing), which made the timings bimodal.
 *
 * Overflow (every exact intermediate, for every input meeting the
 * precondition). Every partial separable transform is orthonormal, so each
 * line entering a pass has L2 norm at most N times that pass's input scale
 * (1; 2^F1; sqrt(8) 2^F2), plus the previous roundings (at most sqrt(8)/2
 * per line in L2). Each node of IDCT8 is a fixed linear form w.X of the
 * line, so |node| <= ||w||_2 ||X||_2 (Cauchy-Schwarz); over all nodes of
 * the flow, in the order evaluated, max ||w||_2 = g = 3.6245 * 2^CB for the
 * sqrt(8)-scaled constants (the node (X3+X5) sqrt2 (c1+c3)) and
 * 2.5629 * 2^CB for pass 1's. Hence, with the descale rounding constant:
 *   default, bits 16 (N = 2^21): pass 1 <= 2^51.4, pass 2 <= 2^60.9,
 *     pass 3 <= 2^61.4, all < 2^63; smaller bits, smaller values;
 *   fast, bits 8 (N = 2^13):  2^27.4, 2^30.9, 2^30.4 < 2^31;
 *   fast, bits 12 (N = 2^17): 2^29.4, 2^30.9, 2^30.4 < 2^31.
 * The stored intermediates are at most 2^30.5 (default) in magnitude. The
 * tests drive the largest nodes (single coefficients, the node directions
 * above in each pass, sign patterns, random blocks, all at the bound)
 * under -fsanitize=undefined.
 *
 * Error of the default (DCTVOL__IDCT_ERR_Q8). Write Wp for pass p's matrix
 * divided by its gain and 2^CB, and eta_p for the largest L2 norm of a row
 * of Wp - A^T (computed from the integer constants): eta_1 = 1.091e-9,
 * eta_2 = eta_3 = 5.862e-10. Without the roundings the output is
 * (W3 (x) W2 (x) W1) c; its distance to the exact (A^T (x) A^T (x) A^T) c
 * is at most N (eta_1 + eta_2 (1 + eta_1) + eta_3 (1 + eta_1)(1 + eta_2))
 * = 0.0047 at N = 2^21. The pass-1 rounding (at most 2^-F1 / 2 in
 * orthonormal units per value) reaches an output through W3 (x) W2, whose
 * rows have L1 norm at most L^2 with L = 2.6418 (max row L1 norm of W2,
 * W3): 2.6418^2 2^-10 = 0.0068; the pass-2 rounding, 2^-F2 / (2 sqrt 8)
 * through W3: 0.0018; the final rounding 0.5. Total 0.5134 < 132/256 =
 * 0.5156. (The fast variant's bound, by the same sums, is 3.0 voxels at
 * bits 8 and 86 at bits 12 for blocks at the precondition bound; typical
 * errors are in docs/ACCURACY.md.)
 *
 * Sparsity: pass 1 runs only on rows with a non-zero AC coefficient
 * (rows with only a DC are a constant, zero rows zero; the AVX2 path takes
 * four rows at a time and skips groups of four zero rows); pass 2 runs
 * per plane with the kernel for the span (1, 2, 4 or 8 leading inputs) of
 * its non-zero rows (AVX2: zero, row 0 only, or all), zero planes are
 * cleared; pass 3 with the span of the non-zero planes (AVX2: one or
 * all); a block whose AC coefficients are all zero takes the three DC
 * weights on one value. The kernels drop only zero terms of the
 * same integer sums, and the descale points are the same, so every path
 * gives the bits of the full transform (tested against a copy built with
 * DCTVOL_IDCT_NO_SHORTCUTS, DCTVOL_NO_SIMD, DCTVOL_IDCT_PORTABLE_SHIFT).
 *
 * Portability: integer arithmetic only, no right shift of a negative value
 * where the implementation might not floor (fsr64 / fsr32), so the output
 * is the same on every host; DCTVOL_IDCT_PORTABLE_SHIFT forces the
 * portable form. No heap, no writable globals.
 */
#include "internal.h"

/* ---- integer helpers ----------------------------------------------------- */

/*
 * floor(v / 2^s) for every v. C leaves >> of a negative value to the
 * implementation; the test below is a constant expression the compiler
 * folds, so where >> is the arithmetic (floor) shift it is used as is, and
 * elsewhere the same value comes from shifts of non-negative values only:
 * for v < 0, floor(v / 2^s) = ~(~v >> s) with ~v = -v - 1 >= 0.
 */
#define DCTVOL__ASR_FLOORS (((int64_t)-5 >> 1) == -3 && ((int32_t)-5 >> 1) == -3)

static inline int64_t fsr64(int64_t v, unsigned s)
{
#ifndef DCTVOL_IDCT_PORTABLE_SHIFT
    if (DCTVOL__ASR_FLOORS)
        return v >> s;
#endif
    {
        int64_t m = -(int64_t)(v < 0);
        return ((v ^ m) >> s) ^ m;
    }
}

static inline int32_t fsr32(int32_t v, unsigned s)
{
#ifndef DCTVOL_IDCT_PORTABLE_SHIFT
    if (DCTVOL__ASR_FLOORS)
        return v >> s;
#endif
    {
        int32_t m = -(int32_t)(v < 0);
        return ((v ^ m) >> s) ^ m;
    }
}

/*
 * One 8-point IDCT (flow graph of Loeffler, Ligtenberg and Moschytz 1989):
 * y[n] = sum_k W[n][k] x[k] + rnd with the constants of set P (P##DC ...),
 * all in type T. Inputs are expressions of type T, outputs lvalues.
 *   even part: y = E[n] +- O[n],  E from x0, x4 (weight DC) and the rotation
 *              of (x2, x6) by 3 multiplies: z = (x2+x6) E1, p = z + x2 E2,
 *              q = z - x6 E3;
 *   odd part:  O[n] = own input * O* + two pair terms * L* + (x1+x3+x5+x7) K.
 * rnd is added once, to the two DC terms, so it reaches all 8 outputs.
 */
#define IDCT8(P, T, x0, x1, x2, x3, x4, x5, x6, x7, rnd, y0, y1, y2, y3, y4, y5, y6, y7)           \
    do {                                                                                           \
        T a0_ = ((x0) + (x4)) * P##DC + (rnd);                                                     \
        T a1_ = ((x0) - (x4)) * P##DC + (rnd);                                                     \
        T z_ = ((x2) + (x6)) * P##E1;                                                              \
        T p_ = z_ + (x2) * P##E2;                                                                  \
        T q_ = z_ - (x6) * P##E3;                                                                  \
        T e0_ = a0_ + p_, e3_ = a0_ - p_, e1_ = a1_ + q_, e2_ = a1_ - q_;                          \
        T t_ = ((x1) + (x3) + (x5) + (x7)) * P##K;                                                 \
        T p17_ = ((x1) + (x7)) * P##L1, p35_ = ((x3) + (x5)) * P##L2;                              \
        T p37_ = ((x3) + (x7)) * P##L3, p15_ = ((x1) + (x5)) * P##L4;                              \
        T o0_ = (x1) * P##O1 + p17_ + p15_ + t_;                                                   \
        T o1_ = (x3) * P##O3 + p35_ + p37_ + t_;                                                   \
        T o2_ = (x5) * P##O5 + p35_ + p15_ + t_;                                                   \
        T o3_ = (x7) * P##O7 + p17_ + p37_ + t_;                                                   \
        y0 = e0_ + o0_;                                                                            \
        y7 = e0_ - o0_;                                                                            \
        y1 = e1_ + o1_;                                                                            \
        y6 = e1_ - o1_;                                                                            \
        y2 = e2_ + o2_;                                                                            \
        y5 = e2_ - o2_;                                                                            \
        y3 = e3_ + o3_;                                                                            \
        y4 = e3_ - o3_;                                                                            \
    } while (0)

/* ---- constants of the default (int64, CB = 29) -------------------------------- */

#define CB 29 /* constant bits */
#define F1 9  /* fraction bits kept after pass 1 */
#define F2 8  /* after pass 2 (scale sqrt(8) 2^F2) */
#define S1 (CB + 1 - F1)
#define S2 (CB + F1 - F2)
#define S3 (CB + 3 + F2)

/* pass 1 (along x): constants of W = 2^29 * 2 * A^T, i.e. sqrt(2) c_m / sqrt(2) */
#define P1DC INT64_C(379625062)   /* 0.707106781187 = 1/sqrt(2), DC and x4 weight */
#define P1E1 INT64_C(205451603)   /* 0.382683432365 = c6 */
#define P1E2 INT64_C(290552444)   /* 0.541196100146 = c2 - c6 */
#define P1E3 INT64_C(701455651)   /* 1.306562964876 = c2 + c6 */
#define P1K INT64_C(446391849)    /* 0.831469612303 = c3 */
#define P1L1 INT64_C(-341653530)  /* -0.636379290286 = c7 - c3 */
#define P1L2 INT64_C(-972946937)  /* -1.812254892706 = -(c1 + c3) */
#define P1L3 INT64_C(-744661347)  /* -1.387039845322 = -(c3 + c5) */
#define P1L4 INT64_C(-148122351)  /* -0.275899379283 = c5 - c3 */
#define P1O1 INT64_C(569939120)   /* 1.061594337670 = c1 + c3 - c5 - c7 */
#define P1O3 INT64_C(1166478116)  /* 2.172734803709 = c1 + c3 + c5 - c7 */
#define P1O5 INT64_C(779415758)   /* 1.451774981702 = c1 + c3 - c5 + c7 */
#define P1O7 INT64_C(113367940)   /* 0.211164242903 = -c1 + c3 + c5 - c7 */

/* passes 2 and 3: W = 2^29 * sqrt(8) * A^T (the LLM scaling) */
#define P2DC INT64_C(536870912)   /* 1 = 2^29 */
#define P2E1 INT64_C(290552444)   /* 0.541196100146 = sqrt2 c6 */
#define P2E2 INT64_C(410903207)   /* 0.765366864730 = sqrt2 (c2 - c6) */
#define P2E3 INT64_C(992008094)   /* 1.847759065023 = sqrt2 (c2 + c6) */
#define P2K INT64_C(631293407)    /* 1.175875602419 = sqrt2 c3 */
#define P2L1 INT64_C(-483171056)  /* -0.899976223136 = sqrt2 (c7 - c3) */
#define P2L2 INT64_C(-1375954754) /* -2.562915447742 = -sqrt2 (c1 + c3) */
#define P2L3 INT64_C(-1053110176) /* -1.961570560806 = -sqrt2 (c3 + c5) */
#define P2L4 INT64_C(-209476638)  /* -0.390180644032 = sqrt2 (c5 - c3) */
#define P2O1 INT64_C(806015634)   /* 1.501321110071 = sqrt2 (c1 + c3 - c5 - c7) */
#define P2O3 INT64_C(1649649171)  /* 3.072711026846 = sqrt2 (c1 + c3 + c5 - c7) */
#define P2O5 INT64_C(1102260336)  /* 2.053119868637 = sqrt2 (c1 + c3 - c5 + c7) */
#define P2O7 INT64_C(160326478)   /* 0.298631336201 = sqrt2 (-c1 + c3 + c5 - c7) */

/* the rounding constant of a descale by s: 2^(s-1) */
#define R(T, s) ((T)1 << ((s) - 1))

/*
 * Input n of a line, or a literal 0 when n >= nz: the kernels are
 * instantiated for lines whose inputs nz..7 are known to be zero. They
 * compute the same integer sums (zero terms dropped), so every instance
 * gives the same bits as the full one.
 */
#define IN(T, p, st, n, nz) ((n) < (nz) ? (T)(p)[(n) * (st)] : (T)0)

/* pass 1 along x on one row of 8 coefficients */
#define DEF_ROW(name, A, T, P, FSR, S, nz)                                                            \
    static A void name(const int32_t *c, T *o)                                                       \
    {                                                                                              \
        T y0, y1, y2, y3, y4, y5, y6, y7;                                                          \
        IDCT8(P, T, IN(T, c, 1, 0, nz), IN(T, c, 1, 1, nz), IN(T, c, 1, 2, nz),                    \
              IN(T, c, 1, 3, nz), IN(T, c, 1, 4, nz), IN(T, c, 1, 5, nz),                          \
              IN(T, c, 1, 6, nz), IN(T, c, 1, 7, nz), R(T, S), y0, y1, y2, y3, y4, y5, y6,         \
              y7);                                                                                 \
        o[0] = FSR(y0, S);                                                                         \
        o[1] = FSR(y1, S);                                                                         \
        o[2] = FSR(y2, S);                                                                         \
        o[3] = FSR(y3, S);                                                                         \
        o[4] = FSR(y4, S);                                                                         \
        o[5] = FSR(y5, S);                                                                         \
        o[6] = FSR(y6, S);                                                                         \
        o[7] = FSR(y7, S);                                                                         \
    }

/* pass 2 along y on one z-plane (rows nz..7 zero); the loop over x vectorizes */
#define DEF_PASS2(name, A, T, P, FSR, S, nz)                                                          \
    static A void name(const T *restrict s, T *restrict d)                                           \
    {                                                                                              \
        unsigned x;                                                                                \
        for (x = 0; x < 8; x++) {                                                                  \
            const T *l = s + x;                                                                    \
            T y0, y1, y2, y3, y4, y5, y6, y7;                                                      \
            IDCT8(P, T, IN(T, l, 8, 0, nz), IN(T, l, 8, 1, nz), IN(T, l, 8, 2, nz),                \
                  IN(T, l, 8, 3, nz), IN(T, l, 8, 4, nz), IN(T, l, 8, 5, nz),                      \
                  IN(T, l, 8, 6, nz), IN(T, l, 8, 7, nz), R(T, S), y0, y1, y2, y3, y4, y5,         \
                  y6, y7);                                                                         \
            d[x] = FSR(y0, S);                                                                     \
            d[x + 8] = FSR(y1, S);                                                                 \
            d[x + 16] = FSR(y2, S);                                                                \
            d[x + 24] = FSR(y3, S);                                                                \
            d[x + 32] = FSR(y4, S);                                                                \
            d[x + 40] = FSR(y5, S);                                                                \
            d[x + 48] = FSR(y6, S);                                                                \
            d[x + 56] = FSR(y7, S);                                                                \
        }                                                                                          \
    }

/* pass 3 along z on one y-row of all planes (planes nz..7 zero), descale,
 * clamp to [lo, hi], store */
#define DEF_PASS3(name, A, T, P, FSR, CLAMP, S, nz)                                                   \
    static A void name(const T *restrict s, int32_t *restrict d)                         \
    {                                                                                              \
        unsigned x;                                                                                \
        for (x = 0; x < 8; x++) {                                                                  \
            const T *l = s + x;                                                                    \
            T y0, y1, y2, y3, y4, y5, y6, y7;                                                      \
            IDCT8(P, T, IN(T, l, 64, 0, nz), IN(T, l, 64, 1, nz), IN(T, l, 64, 2, nz),             \
                  IN(T, l, 64, 3, nz), IN(T, l, 64, 4, nz), IN(T, l, 64, 5, nz),                   \
                  IN(T, l, 64, 6, nz), IN(T, l, 64, 7, nz), R(T, S), y0, y1, y2, y3, y4,           \
                  y5, y6, y7);                                                                     \
            d[x] = (int32_t)FSR(y0, S);                                             \
            d[x + 64] = (int32_t)FSR(y1, S);                                        \
            d[x + 128] = (int32_t)FSR(y2, S);                                       \
            d[x + 192] = (int32_t)FSR(y3, S);                                       \
            d[x + 256] = (int32_t)FSR(y4, S);                                       \
            d[x + 320] = (int32_t)FSR(y5, S);                                       \
            d[x + 384] = (int32_t)FSR(y6, S);                                       \
            d[x + 448] = (int32_t)FSR(y7, S);                                       \
        }                                                                                          \
    }

/* Clamp to [lo, hi]: two independent selects, which compilers turn into
 * cmov or min/max (no branch on the data: saturation is unpredictable). */
static inline int64_t clamp64(int64_t v, int64_t lo, int64_t hi)
{
    v = v < lo ? lo : v;
    return v > hi ? hi : v;
}

static inline int32_t clamp32(int32_t v, int32_t lo, int32_t hi)
{
    v = v < lo ? lo : v;
    return v > hi ? hi : v;
}

/* Elements between the two work arrays (see dctvol__idct) */
#define WS_GAP 32

/* Number of leading inputs that may be non-zero given a mask of the
 * non-zero ones, rounded up to 0, 1, 2, 4, 8. */
static inline unsigned span(unsigned mask)
{
    return mask >= 16 ? 8 : mask >= 4 ? 4 : mask >= 2 ? 2 : mask;
}

/* DCTVOL_IDCT_NO_SHORTCUTS builds the unpruned transform (every row and
 * line through the full kernel); the tests compare it with this one. */
#ifdef DCTVOL_IDCT_NO_SHORTCUTS
#define PRUNE 0
#else
#define PRUNE 1
#endif
#define SPAN(m) (PRUNE ? span(m) : 8u)

/*
 * A whole IDCT: type T, constant sets P1 (pass 1) and P2 (passes 2, 3),
 * descale shifts S1, S2, S3, floor shift FSR. Pass 1 runs only on the
 * non-zero rows, with a kernel for the span of each row; pass 2 per plane
 * for the span of its non-zero rows; pass 3 for the span of the non-zero
 * planes. A DC-only block takes the chain of the three DC weights on one
 * value. All shortcuts compute the same integers as the full transform.
 */
#define DEF_IDCT(fn, A, T, P1, P2, FSR, CLAMP, S1, S2, S3)                                            \
    DEF_ROW(fn##_row8, A, T, P1, FSR, S1, 8)                                                          \
    DEF_PASS2(fn##_p2_8, A, T, P2, FSR, S2, 8)                                                        \
    DEF_PASS2(fn##_p2_4, A, T, P2, FSR, S2, 4)                                                        \
    DEF_PASS2(fn##_p2_2, A, T, P2, FSR, S2, 2)                                                        \
    DEF_PASS2(fn##_p2_1, A, T, P2, FSR, S2, 1)                                                        \
    DEF_PASS3(fn##_p3_8, A, T, P2, FSR, CLAMP, S3, 8)                                                 \
    DEF_PASS3(fn##_p3_4, A, T, P2, FSR, CLAMP, S3, 4)                                                 \
    DEF_PASS3(fn##_p3_2, A, T, P2, FSR, CLAMP, S3, 2)                                                 \
    DEF_PASS3(fn##_p3_1, A, T, P2, FSR, CLAMP, S3, 1)                                                 \
    /* pass 1 into w1; rows[k]: mask of the non-zero rows of plane k;                              \
     * returns the mask of the non-zero planes, or 256 when the block was                          \
     * DC only and out is already written */                                                       \
    static A unsigned fn##_p1(const int32_t *coef, T *w1, unsigned rows[8], int16_t *out, T lo, T hi) \
    {                                                                                              \
        unsigned planes = 0, r, k;                                                                 \
        uint32_t ac = (uint32_t)(coef[1] | coef[2] | coef[3] | coef[4] | coef[5] | coef[6] | coef[7]); \
        for (r = 8; r < 512; r++) /* 504 = 8 * 63: vectorizes without a tail */                    \
            ac |= (uint32_t)coef[r];                                                               \
        if (PRUNE && ac == 0) {                                                                    \
            /* DC only: the chain of the three DC weights on one value */                          \
            T v = FSR((T)coef[0] * P1##DC + R(T, S1), S1);                                         \
            int16_t o;                                                                             \
            v = FSR(v * P2##DC + R(T, S2), S2);                                                    \
            o = (int16_t)CLAMP(FSR(v * P2##DC + R(T, S3), S3), lo, hi);                            \
            for (r = 0; r < 512; r++)                                                              \
                out[r] = o;                                                                        \
            return 256;                                                                            \
        }                                                                                          \
        for (k = 0; k < 8; k++) {                                                                  \
            unsigned m = 0;                                                                        \
            for (r = 0; r < 8; r++) {                                                              \
                const int32_t *c = coef + 64 * k + 8 * r;                                          \
                T *o = w1 + 64 * k + 8 * r;                                                        \
                if (!PRUNE || (c[1] | c[2] | c[3] | c[4] | c[5] | c[6] | c[7])) {                          \
                    fn##_row8(c, o);                                                               \
                } else {                                                                           \
                    T v = FSR((T)c[0] * P1##DC + R(T, S1), S1);                                    \
                    o[0] = o[1] = o[2] = o[3] = o[4] = o[5] = o[6] = o[7] = v;                     \
                    if (!c[0])                                                                     \
                        continue;                                                                  \
                }                                                                                  \
                m |= 1u << r;                                                                      \
            }                                                                                      \
            rows[k] = m;                                                                           \
            planes |= (unsigned)(m != 0) << k;                                                     \
        }                                                                                          \
        return planes;                                                                             \
    }                                                                                              \
    /* passes 2 and 3, portable */                                                                 \
    static A void fn##_p23(const T *w1, T *w2, const unsigned rows[8], unsigned planes, int16_t *out, \
                           T lo, T hi)                                                             \
    {                                                                                              \
        int32_t t[512], l32 = (int32_t)lo, h32 = (int32_t)hi;                                      \
        unsigned r, k, y;                                                                          \
        for (k = 0; k < 8; k++) {                                                                  \
            const T *s = w1 + 64 * k;                                                              \
            T *d = w2 + 64 * k;                                                                    \
            switch (SPAN(rows[k])) {                                                               \
            case 0:                                                                                \
                for (r = 0; r < 64; r++)                                                           \
                    d[r] = 0;                                                                      \
                break;                                                                             \
            case 1: fn##_p2_1(s, d); break;                                                        \
            case 2: fn##_p2_2(s, d); break;                                                        \
            case 4: fn##_p2_4(s, d); break;                                                        \
            default: fn##_p2_8(s, d); break;                                                       \
            }                                                                                      \
        }                                                                                          \
        k = SPAN(planes);                                                                          \
        for (y = 0; y < 8; y++) {                                                                  \
            const T *s = w2 + 8 * y;                                                               \
            int32_t *d = t + 8 * y;                                                                \
            switch (k) {                                                                           \
            case 1: fn##_p3_1(s, d); break;                                                \
            case 2: fn##_p3_2(s, d); break;                                                \
            case 4: fn##_p3_4(s, d); break;                                                \
            default: fn##_p3_8(s, d); break;                                               \
            }                                                                                      \
        }                                                                                          \
        for (r = 0; r < 512; r++) /* clamp: a separate loop, vectorized, branch-free */            \
            out[r] = (int16_t)clamp32(t[r], l32, h32);                                             \
    }                                                                                              \
    static A void fn(const int32_t coef[512], int16_t out[512], unsigned bits)                       \
    {                                                                                              \
        T ws[512 + WS_GAP + 512]; /* w1, w2 not a multiple of 4 KiB apart */                       \
        T hi = (T)(((int32_t)1 << (bits - 1)) - 1), lo = -hi - 1;                                  \
        unsigned rows[8], planes = fn##_p1(coef, ws, rows, out, lo, hi);                           \
        if (planes != 256)                                                                         \
            fn##_p23(ws, ws + 512 + WS_GAP, rows, planes, out, lo, hi);                            \
    }

/* ---- the default: int64, CB = 29, F1 = 9, F2 = 8 (portable C) --------------- */

DEF_IDCT(idct64, , int64_t, P1, P2, fsr64, clamp64, S1, S2, S3)

/*
 * Passes 2 and 3 of the default with AVX2, four lines a vector, where the
 * compiler can build them (GNU C on x86-64) and the CPU has AVX2 (checked
 * at run time). There is no 64-bit vector multiply before AVX-512, only the
 * unsigned 32x32->64 _mm256_mul_epu32; so each pass input x, |x| < 2^31,
 * is carried as u = x + 2^31 in [0, 2^32), each output is computed as
 *     y_n = sum_k W[n][k] u_k - 2^31 sum_k W[n][k] + rounding,
 * with W[n][k] the flow's effective weights (the sums of its constants
 * that multiply input k on the way to output n), modulo 2^64; the true
 * value of every final sum plus its constants lies in [0, 2^63), so it is
 * exact, and the integers are those of the portable code: the same bits.
 */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(DCTVOL_NO_SIMD) && !defined(DCTVOL_IDCT_NO_SHORTCUTS)
#include <immintrin.h>
#define DCTVOL__IDCT_AVX2 1
#define AVX2 __attribute__((target("avx2")))

/* weights of outputs 0..3 (7-n: even ones equal, odd ones negated) */
#define W02 (P2E1 + P2E2)
#define W06 (P2E1)
#define W12 (P2E1)
#define W16 (P2E1 - P2E3)
#define W01 (P2O1 + P2L1 + P2L4 + P2K)
#define W03 (P2K)
#define W05 (P2L4 + P2K)
#define W07 (P2L1 + P2K)
#define W11 (P2K)
#define W13 (P2O3 + P2L2 + P2L3 + P2K)
#define W15 (P2L2 + P2K)
#define W17 (P2L3 + P2K)
#define W21 (P2L4 + P2K)
#define W23 (P2L2 + P2K)
#define W25 (P2O5 + P2L2 + P2L4 + P2K)
#define W27 (P2K)
#define W31 (P2L1 + P2K)
#define W33 (P2L3 + P2K)
#define W35 (P2K)
#define W37 (P2O7 + P2L1 + P2L3 + P2K)
#define OFS(w) ((uint64_t)0 - ((uint64_t)(w) << 31)) /* -2^31 w mod 2^64 */
#define U31 ((int64_t)1 << 31)

/* a broadcast 64-bit constant; through a volatile-free memory operand so
 * that gcc loads it (vpbroadcastq m64) instead of rebuilding it */
static AVX2 inline __m256i cst4(uint64_t v)
{
    return _mm256_set1_epi64x((int64_t)v);
}

static AVX2 inline __m256i macc4(__m256i acc, __m256i u, int64_t w)
{
    if (w >= 0)
        return _mm256_add_epi64(acc, _mm256_mul_epu32(u, cst4((uint64_t)w)));
    return _mm256_sub_epi64(acc, _mm256_mul_epu32(u, cst4((uint64_t)-w)));
}

/*
 * The 8-point transform of four lines (offset inputs u[8], y = W x + bias
 * modulo 2^64), emitting each output as soon as it is complete (EMIT(n,
 * v)), which keeps the live vectors within the 16 registers.
 */
#define IDCT8_AVX2_EMIT(u, bias, EMIT)                                                            \
    do {                                                                                           \
        __m256i a0_ = _mm256_add_epi64(_mm256_slli_epi64(_mm256_add_epi64(u[0], u[4]), CB),        \
                                       cst4((bias) - ((uint64_t)1 << (32 + CB))));                 \
        __m256i a1_ = _mm256_add_epi64(_mm256_slli_epi64(_mm256_sub_epi64(u[0], u[4]), CB),        \
                                       cst4(bias));                                                \
        __m256i p_ = macc4(macc4(cst4(OFS(W02 + W06)), u[2], W02), u[6], W06);                     \
        __m256i q_ = macc4(macc4(cst4(OFS(W12 + W16)), u[2], W12), u[6], W16);                     \
        __m256i o_, e_;                                                                            \
        o_ = macc4(macc4(macc4(macc4(cst4(OFS(W01 + W03 + W05 + W07)), u[1], W01), u[3], W03),     \
                         u[5], W05), u[7], W07);                                                   \
        e_ = _mm256_add_epi64(a0_, p_);                                                            \
        EMIT(0, _mm256_add_epi64(e_, o_));                                                         \
        EMIT(7, _mm256_sub_epi64(e_, o_));                                                         \
        o_ = macc4(macc4(macc4(macc4(cst4(OFS(W11 + W13 + W15 + W17)), u[1], W11), u[3], W13),     \
                         u[5], W15), u[7], W17);                                                   \
        e_ = _mm256_add_epi64(a1_, q_);                                                            \
        EMIT(1, _mm256_add_epi64(e_, o_));                                                         \
        EMIT(6, _mm256_sub_epi64(e_, o_));                                                         \
        o_ = macc4(macc4(macc4(macc4(cst4(OFS(W21 + W23 + W25 + W27)), u[1], W21), u[3], W23),     \
                         u[5], W25), u[7], W27);                                                   \
        e_ = _mm256_sub_epi64(a1_, q_);                                                            \
        EMIT(2, _mm256_add_epi64(e_, o_));                                                         \
        EMIT(5, _mm256_sub_epi64(e_, o_));                                                         \
        o_ = macc4(macc4(macc4(macc4(cst4(OFS(W31 + W33 + W35 + W37)), u[1], W31), u[3], W33),     \
                         u[5], W35), u[7], W37);                                                   \
        e_ = _mm256_sub_epi64(a0_, p_);                                                            \
        EMIT(3, _mm256_add_epi64(e_, o_));                                                         \
        EMIT(4, _mm256_sub_epi64(e_, o_));                                                         \
    } while (0)

/* pass 2 on a plane: signed input, offset output (x + 2^31) */
static AVX2 void pass2_avx2(const int64_t *restrict s, int64_t *restrict d)
{
    unsigned x, n;
    for (x = 0; x < 8; x += 4) {
        __m256i u[8];
        for (n = 0; n < 8; n++)
            u[n] = _mm256_add_epi64(_mm256_loadu_si256((const __m256i *)(s + x + 8 * n)), cst4(U31));
        /* + 2^31 2^S2: the shifted result is already in offset form */
#define EMIT2(n, v) _mm256_storeu_si256((__m256i *)(d + x + 8 * (n)), _mm256_srli_epi64((v), S2))
        IDCT8_AVX2_EMIT(u, (uint64_t)R(int64_t, S2) + ((uint64_t)1 << (31 + S2)), EMIT2);
#undef EMIT2
    }
}

/* pass 3 on the block: offset input; descale, clamp, store */
static AVX2 void pass3_avx2(const int64_t *restrict s, int16_t *restrict out, int64_t lo, int64_t hi)
{
    const __m128i vlo = _mm_set1_epi16((int16_t)lo), vhi = _mm_set1_epi16((int16_t)hi);
    /* + 2^62 makes the sum non-negative; the shifted result is v + 2^(62-S3) */
    const __m128i unb = _mm_set1_epi32((int32_t)1 << (62 - S3));
    const __m256i lowdw = _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6);
    unsigned x, y, n;
    for (y = 0; y < 8; y++) {
        for (x = 0; x < 8; x += 4) {
            __m256i u[8];
            for (n = 0; n < 8; n++)
                u[n] = _mm256_loadu_si256((const __m256i *)(s + 8 * y + x + 64 * n));
#define EMIT3(n, v)                                                                                \
    do {                                                                                           \
        __m256i t_ = _mm256_permutevar8x32_epi32(_mm256_srli_epi64((v), S3), lowdw);               \
        __m128i w_ = _mm_sub_epi32(_mm256_castsi256_si128(t_), unb);                               \
        w_ = _mm_packs_epi32(w_, w_);                                                              \
        w_ = _mm_min_epi16(_mm_max_epi16(w_, vlo), vhi);                                           \
        _mm_storel_epi64((__m128i *)(out + 64 * (n) + 8 * y + x), w_);                             \
    } while (0)
            IDCT8_AVX2_EMIT(u, (uint64_t)R(int64_t, S3) + ((uint64_t)1 << 62), EMIT3);
#undef EMIT3
        }
    }
}

/* the same kernel with pass 1's weights (gain 2: the DC weight is
 * 2^CB / sqrt(2), a multiply) */
#define V02 (P1E1 + P1E2)
#define V06 (P1E1)
#define V12 (P1E1)
#define V16 (P1E1 - P1E3)
#define V01 (P1O1 + P1L1 + P1L4 + P1K)
#define V03 (P1K)
#define V05 (P1L4 + P1K)
#define V07 (P1L1 + P1K)
#define V11 (P1K)
#define V13 (P1O3 + P1L2 + P1L3 + P1K)
#define V15 (P1L2 + P1K)
#define V17 (P1L3 + P1K)
#define V21 (P1L4 + P1K)
#define V23 (P1L2 + P1K)
#define V25 (P1O5 + P1L2 + P1L4 + P1K)
#define V27 (P1K)
#define V31 (P1L1 + P1K)
#define V33 (P1L3 + P1K)
#define V35 (P1K)
#define V37 (P1O7 + P1L1 + P1L3 + P1K)

static AVX2 inline void idct8p1_avx2(const __m256i u[8], __m256i y[8], uint64_t bias)
{
    __m256i m0 = _mm256_mul_epu32(u[0], _mm256_set1_epi64x(P1DC));
    __m256i m4 = _mm256_mul_epu32(u[4], _mm256_set1_epi64x(P1DC));
    __m256i a0 = _mm256_add_epi64(_mm256_add_epi64(m0, m4), cst4(bias + OFS(2 * P1DC)));
    __m256i a1 = _mm256_add_epi64(_mm256_sub_epi64(m0, m4), cst4(bias));
    __m256i p = macc4(macc4(cst4(OFS(V02 + V06)), u[2], V02), u[6], V06);
    __m256i q = macc4(macc4(cst4(OFS(V12 + V16)), u[2], V12), u[6], V16);
    __m256i o0 = cst4(OFS(V01 + V03 + V05 + V07));
    __m256i o1 = cst4(OFS(V11 + V13 + V15 + V17));
    __m256i o2 = cst4(OFS(V21 + V23 + V25 + V27));
    __m256i o3 = cst4(OFS(V31 + V33 + V35 + V37));
    __m256i e0, e1, e2, e3;

    o0 = macc4(macc4(macc4(macc4(o0, u[1], V01), u[3], V03), u[5], V05), u[7], V07);
    o1 = macc4(macc4(macc4(macc4(o1, u[1], V11), u[3], V13), u[5], V15), u[7], V17);
    o2 = macc4(macc4(macc4(macc4(o2, u[1], V21), u[3], V23), u[5], V25), u[7], V27);
    o3 = macc4(macc4(macc4(macc4(o3, u[1], V31), u[3], V33), u[5], V35), u[7], V37);
    e0 = _mm256_add_epi64(a0, p);
    e3 = _mm256_sub_epi64(a0, p);
    e1 = _mm256_add_epi64(a1, q);
    e2 = _mm256_sub_epi64(a1, q);
    y[0] = _mm256_add_epi64(e0, o0);
    y[7] = _mm256_sub_epi64(e0, o0);
    y[1] = _mm256_add_epi64(e1, o1);
    y[6] = _mm256_sub_epi64(e1, o1);
    y[2] = _mm256_add_epi64(e2, o2);
    y[5] = _mm256_sub_epi64(e2, o2);
    y[3] = _mm256_add_epi64(e3, o3);
    y[4] = _mm256_sub_epi64(e3, o3);
}

/* 4x4 transpose of int64: rows a..d in, columns out */
static AVX2 inline void tr4x4(__m256i a, __m256i b, __m256i c, __m256i d, __m256i o[4])
{
    __m256i ab0 = _mm256_unpacklo_epi64(a, b), ab1 = _mm256_unpackhi_epi64(a, b);
    __m256i cd0 = _mm256_unpacklo_epi64(c, d), cd1 = _mm256_unpackhi_epi64(c, d);
    o[0] = _mm256_permute2x128_si256(ab0, cd0, 0x20);
    o[1] = _mm256_permute2x128_si256(ab1, cd1, 0x20);
    o[2] = _mm256_permute2x128_si256(ab0, cd0, 0x31);
    o[3] = _mm256_permute2x128_si256(ab1, cd1, 0x31);
}

/*
 * Pass 1 with AVX2, four rows (same plane, y = 0..3 or 4..7) a vector:
 * transposed in, the kernel, transposed out; groups of four zero rows are
 * only cleared. Same contract as idct64_p1.
 */
static AVX2 unsigned idct64_p1_avx2(const int32_t *coef, int64_t *w1, unsigned rows[8], int16_t *out,
                                    int64_t lo, int64_t hi)
{
    const __m256i flip = _mm256_set1_epi32(INT32_MIN); /* x ^ 2^31 = x + 2^31 as uint32 */
    uint64_t nz = 0;
    unsigned planes = 0, r, k, g;
    uint32_t any = (uint32_t)(coef[1] | coef[2] | coef[3] | coef[4] | coef[5] | coef[6] | coef[7]);
    for (r = 8; r < 512; r++)
        any |= (uint32_t)coef[r];
    if (any == 0) {
        int64_t v = fsr64((int64_t)coef[0] * P1DC + R(int64_t, S1), S1);
        int16_t o;
        v = fsr64(v * P2DC + R(int64_t, S2), S2);
        o = (int16_t)clamp64(fsr64(v * P2DC + R(int64_t, S3), S3), lo, hi);
        for (r = 0; r < 512; r++)
            out[r] = o;
        return 256;
    }
    for (r = 0; r < 64; r++) {
        __m256i v = _mm256_loadu_si256((const __m256i *)(coef + 8 * r));
        nz |= (uint64_t)!_mm256_testz_si256(v, v) << r;
    }
    for (g = 0; g < 16; g++) {
        const int32_t *c = coef + 32 * g;
        int64_t *o = w1 + 32 * g;
        __m256i t0, t1, t2, t3, v[4], u[8], y[8], tr[4];
        if (((nz >> (4 * g)) & 15) == 0) {
            for (r = 0; r < 32; r++)
                o[r] = 0;
            continue;
        }
        t0 = _mm256_xor_si256(_mm256_loadu_si256((const __m256i *)c), flip);
        t1 = _mm256_xor_si256(_mm256_loadu_si256((const __m256i *)(c + 8)), flip);
        t2 = _mm256_xor_si256(_mm256_loadu_si256((const __m256i *)(c + 16)), flip);
        t3 = _mm256_xor_si256(_mm256_loadu_si256((const __m256i *)(c + 24)), flip);
        v[0] = _mm256_unpacklo_epi32(t0, t1); /* r0 r1 of inputs 0,1 | 4,5 */
        v[1] = _mm256_unpackhi_epi32(t0, t1); /* 2,3 | 6,7 */
        v[2] = _mm256_unpacklo_epi32(t2, t3);
        v[3] = _mm256_unpackhi_epi32(t2, t3);
        t0 = _mm256_unpacklo_epi64(v[0], v[2]); /* input 0 | 4, rows 0..3 */
        t1 = _mm256_unpackhi_epi64(v[0], v[2]); /* 1 | 5 */
        t2 = _mm256_unpacklo_epi64(v[1], v[3]); /* 2 | 6 */
        t3 = _mm256_unpackhi_epi64(v[1], v[3]); /* 3 | 7 */
        u[0] = _mm256_cvtepu32_epi64(_mm256_castsi256_si128(t0));
        u[4] = _mm256_cvtepu32_epi64(_mm256_extracti128_si256(t0, 1));
        u[1] = _mm256_cvtepu32_epi64(_mm256_castsi256_si128(t1));
        u[5] = _mm256_cvtepu32_epi64(_mm256_extracti128_si256(t1, 1));
        u[2] = _mm256_cvtepu32_epi64(_mm256_castsi256_si128(t2));
        u[6] = _mm256_cvtepu32_epi64(_mm256_extracti128_si256(t2, 1));
        u[3] = _mm256_cvtepu32_epi64(_mm256_castsi256_si128(t3));
        u[7] = _mm256_cvtepu32_epi64(_mm256_extracti128_si256(t3, 1));
        /* + 2^31 2^S1: shifted, the result is x + 2^31; then signed again */
        idct8p1_avx2(u, y, (uint64_t)R(int64_t, S1) + ((uint64_t)1 << (31 + S1)));
        for (r = 0; r < 8; r++)
            y[r] = _mm256_sub_epi64(_mm256_srli_epi64(y[r], S1), cst4(U31));
        tr4x4(y[0], y[1], y[2], y[3], tr);
        for (r = 0; r < 4; r++)
            _mm256_storeu_si256((__m256i *)(o + 8 * r), tr[r]);
        tr4x4(y[4], y[5], y[6], y[7], tr);
        for (r = 0; r < 4; r++)
            _mm256_storeu_si256((__m256i *)(o + 8 * r + 4), tr[r]);
    }
    for (k = 0; k < 8; k++) {
        rows[k] = (unsigned)(nz >> (8 * k)) & 255u;
        planes |= (unsigned)(rows[k] != 0) << k;
    }
    return planes;
}

static AVX2 void idct64_p23_avx2(const int64_t *w1, int64_t *w2, const unsigned rows[8],
                                 unsigned planes, int16_t *out, int64_t lo, int64_t hi)
{
    unsigned r, k, y;
    for (k = 0; k < 8; k++) {
        const int64_t *s = w1 + 64 * k;
        int64_t *d = w2 + 64 * k;
        if (rows[k] == 0) {
            for (r = 0; r < 64; r++)
                d[r] = U31;
        } else if (rows[k] == 1) {
            for (r = 0; r < 8; r++) {
                int64_t v = fsr64(s[r] * P2DC + R(int64_t, S2), S2) + U31;
                for (y = 0; y < 8; y++)
                    d[r + 8 * y] = v;
            }
        } else {
            pass2_avx2(s, d);
        }
    }
    if (planes == 1) {
        for (r = 0; r < 64; r++) {
            int16_t v = (int16_t)clamp64(fsr64((w2[r] - U31) * P2DC + R(int64_t, S3), S3), lo, hi);
            for (k = 0; k < 8; k++)
                out[r + 64 * k] = v;
        }
    } else {
        pass3_avx2(w2, out, lo, hi);
    }
}
#endif

/* ---- the fast variant: int32 ------------------------------------------------ */

/* bits 1..8: 13 constant bits, 3 fraction bits after pass 1, 1 after pass 2 */
#define A1DC  5793 /* 0.707106781187 = DC and x4 weight */
#define A1E1  3135 /* 0.382683432365 = c6 */
#define A1E2  4433 /* 0.541196100146 = (c2 - c6) */
#define A1E3  10703 /* 1.306562964876 = (c2 + c6) */
#define A1K   6811 /* 0.831469612303 = c3 */
#define A1L1  -5213 /* -0.636379290286 = (c7 - c3) */
#define A1L2  -14846 /* -1.812254892706 = -(c1 + c3) */
#define A1L3  -11363 /* -1.387039845322 = -(c3 + c5) */
#define A1L4  -2260 /* -0.275899379283 = (c5 - c3) */
#define A1O1  8697 /* 1.061594337670 = (c1 + c3 - c5 - c7) */
#define A1O3  17799 /* 2.172734803709 = (c1 + c3 + c5 - c7) */
#define A1O5  11893 /* 1.451774981702 = (c1 + c3 - c5 + c7) */
#define A1O7  1730 /* 0.211164242903 = (-c1 + c3 + c5 - c7) */
#define A2DC  8192 /* 1.000000000000 = DC and x4 weight */
#define A2E1  4433 /* 0.541196100146 = sqrt2 c6 */
#define A2E2  6270 /* 0.765366864730 = sqrt2 (c2 - c6) */
#define A2E3  15137 /* 1.847759065023 = sqrt2 (c2 + c6) */
#define A2K   9633 /* 1.175875602419 = sqrt2 c3 */
#define A2L1  -7373 /* -0.899976223136 = sqrt2 (c7 - c3) */
#define A2L2  -20995 /* -2.562915447742 = -sqrt2 (c1 + c3) */
#define A2L3  -16069 /* -1.961570560806 = -sqrt2 (c3 + c5) */
#define A2L4  -3196 /* -0.390180644032 = sqrt2 (c5 - c3) */
#define A2O1  12299 /* 1.501321110071 = sqrt2 (c1 + c3 - c5 - c7) */
#define A2O3  25172 /* 3.072711026846 = sqrt2 (c1 + c3 + c5 - c7) */
#define A2O5  16819 /* 2.053119868637 = sqrt2 (c1 + c3 - c5 + c7) */
#define A2O7  2446 /* 0.298631336201 = sqrt2 (-c1 + c3 + c5 - c7) */
#define AS1 (13 + 1 - 3)
#define AS2 (13 + 3 - 1)
#define AS3 (13 + 3 + 1)
DEF_IDCT(idct32a, , int32_t, A1, A2, fsr32, clamp32, AS1, AS2, AS3)
#ifdef DCTVOL__IDCT_AVX2
DEF_IDCT(idct32a_avx2, AVX2, int32_t, A1, A2, fsr32, clamp32, AS1, AS2, AS3)
#endif

/* bits 9..12: 11 constant bits, 1 fraction bit after pass 1, -1 after pass 2 */
#define B1DC  1448 /* 0.707106781187 = DC and x4 weight */
#define B1E1  784 /* 0.382683432365 = c6 */
#define B1E2  1108 /* 0.541196100146 = (c2 - c6) */
#define B1E3  2676 /* 1.306562964876 = (c2 + c6) */
#define B1K   1703 /* 0.831469612303 = c3 */
#define B1L1  -1303 /* -0.636379290286 = (c7 - c3) */
#define B1L2  -3711 /* -1.812254892706 = -(c1 + c3) */
#define B1L3  -2841 /* -1.387039845322 = -(c3 + c5) */
#define B1L4  -565 /* -0.275899379283 = (c5 - c3) */
#define B1O1  2174 /* 1.061594337670 = (c1 + c3 - c5 - c7) */
#define B1O3  4450 /* 2.172734803709 = (c1 + c3 + c5 - c7) */
#define B1O5  2973 /* 1.451774981702 = (c1 + c3 - c5 + c7) */
#define B1O7  432 /* 0.211164242903 = (-c1 + c3 + c5 - c7) */
#define B2DC  2048 /* 1.000000000000 = DC and x4 weight */
#define B2E1  1108 /* 0.541196100146 = sqrt2 c6 */
#define B2E2  1567 /* 0.765366864730 = sqrt2 (c2 - c6) */
#define B2E3  3784 /* 1.847759065023 = sqrt2 (c2 + c6) */
#define B2K   2408 /* 1.175875602419 = sqrt2 c3 */
#define B2L1  -1843 /* -0.899976223136 = sqrt2 (c7 - c3) */
#define B2L2  -5249 /* -2.562915447742 = -sqrt2 (c1 + c3) */
#define B2L3  -4017 /* -1.961570560806 = -sqrt2 (c3 + c5) */
#define B2L4  -799 /* -0.390180644032 = sqrt2 (c5 - c3) */
#define B2O1  3075 /* 1.501321110071 = sqrt2 (c1 + c3 - c5 - c7) */
#define B2O3  6293 /* 3.072711026846 = sqrt2 (c1 + c3 + c5 - c7) */
#define B2O5  4205 /* 2.053119868637 = sqrt2 (c1 + c3 - c5 + c7) */
#define B2O7  612 /* 0.298631336201 = sqrt2 (-c1 + c3 + c5 - c7) */
#define BS1 (11 + 1 - 1)
#define BS2 (11 + 1 + 1)
#define BS3 (11 + 3 - 1)
DEF_IDCT(idct32b, , int32_t, B1, B2, fsr32, clamp32, BS1, BS2, BS3)
#ifdef DCTVOL__IDCT_AVX2
DEF_IDCT(idct32b_avx2, AVX2, int32_t, B1, B2, fsr32, clamp32, BS1, BS2, BS3)
#endif

/* ---- entry points --------------------------------------------------------------- */

void dctvol__idct(const int32_t coef[512], int16_t out[512], unsigned bits)
{
#ifdef DCTVOL__IDCT_AVX2
    if (__builtin_cpu_supports("avx2")) {
        /* w1 and w2 in one array, 4 KiB + 256 bytes apart: a multiple of
         * 4 KiB apart, loads and stores of the two alias in the L1 */
        int64_t ws[512 + WS_GAP + 512], hi = ((int64_t)1 << (bits - 1)) - 1;
        unsigned rows[8], planes = idct64_p1_avx2(coef, ws, rows, out, -hi - 1, hi);
        if (planes != 256)
            idct64_p23_avx2(ws, ws + 512 + WS_GAP, rows, planes, out, -hi - 1, hi);
        return;
    }
#endif
    idct64(coef, out, bits);
}

void dctvol__idct_fast(const int32_t coef[512], int16_t out[512], unsigned bits)
{
#ifdef DCTVOL__IDCT_AVX2
    if (bits <= 12 && __builtin_cpu_supports("avx2")) {
        /* the same C code, vectorized 8 lanes wide by the compiler */
        if (bits <= 8)
            idct32a_avx2(coef, out, bits);
        else
            idct32b_avx2(coef, out, bits);
        return;
    }
#endif
    if (bits <= 8)
        idct32a(coef, out, bits);
    else if (bits <= 12)
        idct32b(coef, out, bits);
    else
        dctvol__idct(coef, out, bits);
}

/*
 * The precondition sum(coef^2) <= 2^(2 bits + 10). A coefficient above
 * 2^(bits+5) in magnitude fails it alone; below that every square is at
 * most 2^42 and 512 of them sum to less than 2^51, so uint64 cannot wrap.
 */
static int check(const int32_t coef[512], unsigned bits)
{
    uint64_t lim = (uint64_t)1 << (bits + 5), e = 0, bad = 0;
    unsigned n;

    for (n = 0; n < 512; n++) {
        int64_t c = coef[n];
        uint64_t a = (uint64_t)(c < 0 ? -c : c);
        bad |= a > lim;
        a = a > lim ? lim : a;
        e += a * a;
    }
    return (bad || e > ((uint64_t)1 << (2 * bits + 10))) ? DCTVOL_E_COEF : 0;
}

int dctvol_idct_fixed(const int32_t coef[512], int16_t out[512], unsigned bits)
{
    int err;

    if (!coef || !out || bits < 1 || bits > 16)
        return DCTVOL_E_ARG;
    err = check(coef, bits);
    if (err)
        return err;
    dctvol__idct(coef, out, bits);
    return 0;
}

int dctvol_idct_fast(const int32_t coef[512], int16_t out[512], unsigned bits)
{
    int err;

    if (!coef || !out || bits < 1 || bits > 16)
        return DCTVOL_E_ARG;
    err = check(coef, bits);
    if (err)
        return err;
    dctvol__idct_fast(coef, out, bits);
    return 0;
}
