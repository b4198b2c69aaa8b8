/*
 * test_idct_reduced.c - the reduced-size IDCT (lib/idct_reduced.c, issue 14)
 * against the same operation in double precision.
 *
 * The reference: out(x,y,z) = sum_{i,j,k<n} B[i][x] B[j][y] B[k][z] c(i,j,k)
 * with B = sqrt(n/8) A_n, A_n the orthonormal n-point DCT-II, from cos() in
 * double, rounded half up (the library's rule) and saturated. The blocks: IEEE 1180
 * style, random voxels uniform in [-L, H] for the ranges below, forward
 * transformed in double (dctvol_fdct_double) and rounded to integers, so
 * that they meet the precondition; plus sparse random blocks (a few large
 * low-frequency coefficients) and the extremes of each depth.
 *
 * dctvol__idct_at, the general form, at random half-integer positions
 * (t = -1/2 .. 15/2) and n = 1..8 harmonics against the same sums in
 * double; dctvol__fold_pos against cos() at every even u = 2t + 1 in
 * -64..64.
 *
 * Printed: per depth and size, peak |error|, the share of outputs off by 1,
 * and mean error. Asserted: peak <= 1 everywhere, off-by-one share below
 * 1e-3 (they come from exact values within 0.01 of a half), overall mean
 * error within IEEE 1180's 0.0015; a constant block gives dctvol__idct's constant
 * at every n; n = 1 is round(c000 / (16 sqrt 2)).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include <cmocka.h>

#include "internal.h"

static uint64_t rng_state;

static uint64_t rng(void)
{
    /* splitmix64 */
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static int32_t rng_range(int32_t lo, int32_t hi)
{
    return lo + (int32_t)(rng() % (uint64_t)((int64_t)hi - lo + 1));
}

static double ref_b(unsigned n, unsigned i, unsigned x)
{
    const double pi = 3.14159265358979323846;
    const double c = i == 0 ? sqrt(1.0 / n) : sqrt(2.0 / n);
    return sqrt(n / 8.0) * c * cos((2.0 * x + 1.0) * i * pi / (2.0 * n));
}

static void ref_reduced(const int32_t coef[512], double *out, unsigned n)
{
    double b[4][4];
    unsigned x, y, z, i, j, k;
    for (i = 0; i < n; i++)
        for (x = 0; x < n; x++)
            b[i][x] = ref_b(n, i, x);
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                double s = 0;
                for (k = 0; k < n; k++)
                    for (j = 0; j < n; j++)
                        for (i = 0; i < n; i++)
                            s += b[i][x] * b[j][y] * b[k][z] * coef[(k * 8 + j) * 8 + i];
                out[(z * n + y) * n + x] = s;
            }
}

/* Rounded half up, floor(v + 1/2), the library's rule (lib/idct.c: floor((v
 * + 2^(s-1)) / 2^s)): exact ties (half-integer positions make many) must
 * not count as errors. */
static int64_t round_sat(double v, unsigned bits)
{
    const double hi = ldexp(1.0, (int)bits - 1) - 1, lo = -hi - 1;
    double r = floor(v + 0.5);
    return (int64_t)(r < lo ? lo : r > hi ? hi : r);
}

static int legal(const int32_t c[512], unsigned bits)
{
    double e = 0;
    unsigned q;
    for (q = 0; q < 512; q++)
        e += (double)c[q] * c[q];
    return e <= ldexp(1.0, 2 * (int)bits + 10);
}

/* One random block of kind 0 (IEEE 1180 voxels in [-L, H]) or 1 (sparse). */
static void make_block(int32_t c[512], unsigned bits, int32_t L, int32_t H, int kind)
{
    double v[512], d[512];
    unsigned q;
    if (kind == 0) {
        for (q = 0; q < 512; q++)
            v[q] = rng_range(-L, H);
        dctvol_fdct_double(v, d);
        for (q = 0; q < 512; q++)
            c[q] = (int32_t)lrint(d[q]);
    } else {
        const int32_t amp = (int32_t)1 << (bits + 2);
        memset(c, 0, 512 * sizeof c[0]);
        for (q = 0; q < 6; q++)
            c[(rng() % 4 * 8 + rng() % 4) * 8 + rng() % 4] = rng_range(-amp, amp);
    }
    while (!legal(c, bits))
        for (q = 0; q < 512; q++)
            c[q] /= 2;
}

static void test_against_double(void **state)
{
    static const struct {
        unsigned bits;
        int32_t L, H;
    } ranges[] = {{8, 128, 127}, {8, 5, 5}, {12, 2048, 2047}, {12, 300, 300}, {16, 32768, 32767}, {16, 1, 1}};
    const unsigned trials = 1500;
    unsigned r, t, ni;
    (void)state;
    rng_state = 20261224;
    printf("reduced IDCT vs double (%u blocks per row: IEEE 1180 voxels in [-L, H], then as many sparse ones)\n",
           trials);
    printf("  bits  L..H           n  peak  off-by-1    mean error\n");
    for (r = 0; r < sizeof ranges / sizeof ranges[0]; r++)
        for (ni = 0; ni < 3; ni++) {
            const unsigned n = 4u >> ni, bits = ranges[r].bits, cnt = n * n * n;
            uint64_t off = 0, total = 0;
            int64_t peak = 0;
            double sum = 0;
            for (t = 0; t < 2 * trials; t++) {
                int32_t c[512];
                int16_t out[64];
                double ref[64];
                unsigned q;
                make_block(c, bits, ranges[r].L, ranges[r].H, t >= trials);
                dctvol__idct_reduced(c, out, n, bits);
                ref_reduced(c, ref, n);
                for (q = 0; q < cnt; q++) {
                    const int64_t e = out[q] - round_sat(ref[q], bits);
                    const int64_t a = e < 0 ? -e : e;
                    peak = a > peak ? a : peak;
                    off += a != 0;
                    sum += (double)e;
                    total++;
                }
            }
            printf("  %4u  -%ld..%-8ld  %u  %4lld  %.2e  %+.2e\n", bits, (long)ranges[r].L, (long)ranges[r].H, n,
                   (long long)peak, (double)off / (double)total, sum / (double)total);
            assert_true(peak <= 1);
            assert_true((double)off / (double)total < 1e-3);
            assert_true(fabs(sum / (double)total) <= 0.0015); /* IEEE 1180's overall mean error */
        }
}

static void test_constant_and_dc(void **state)
{
    unsigned bits, n;
    (void)state;
    for (bits = 1; bits <= 16; bits++) {
        const int32_t vmax = ((int32_t)1 << (bits - 1)) - 1, vmin = -vmax - 1;
        int32_t v;
        for (v = vmin; v <= vmax; v += bits > 10 ? 97 : 1) {
            int32_t c[512] = {0};
            int16_t full[512], red[64];
            unsigned q;
            /* the DC of a constant block v: 8 sqrt 8 v = 16 sqrt 2 v, rounded */
            c[0] = (int32_t)lrint(16.0 * sqrt(2.0) * v);
            if (!legal(c, bits))
                continue;
            dctvol__idct(c, full, bits);
            for (n = 1; n <= 4; n *= 2) {
                dctvol__idct_reduced(c, red, n, bits);
                for (q = 0; q < n * n * n; q++)
                    assert_int_equal(red[q], full[0]);
            }
            /* n = 1: round(c000 / (16 sqrt 2)), Yeo and Liu's DC approximation */
            dctvol__idct_reduced(c, red, 1, bits);
            assert_int_equal(red[0], (int16_t)round_sat(c[0] / (16.0 * sqrt(2.0)), bits));
        }
    }
}

/* The extremes: the largest legal DC of either sign, and a block of the
 * largest legal norm all in one low coefficient, saturate like dctvol__idct. */
static void test_extremes(void **state)
{
    unsigned bits, n, pos;
    (void)state;
    for (bits = 1; bits <= 16; bits++)
        for (pos = 0; pos < 3; pos++) {
            const unsigned where[3] = {0, 1, (1 * 8 + 1) * 8 + 1};
            int sign;
            for (sign = -1; sign <= 1; sign += 2) {
                int32_t c[512] = {0};
                c[where[pos]] = sign * ((int32_t)1 << (bits + 5));
                assert_true(legal(c, bits));
                for (n = 1; n <= 4; n *= 2) {
                    int16_t out[64];
                    double ref[64];
                    unsigned q;
                    if (pos > 0 && n == 1)
                        continue;
                    dctvol__idct_reduced(c, out, n, bits);
                    ref_reduced(c, ref, n);
                    for (q = 0; q < n * n * n; q++)
                        assert_true(llabs(out[q] - round_sat(ref[q], bits)) <= 1);
                }
            }
        }
}

/* dctvol__idct_at: any harmonics n = 1..8 at any half-integer positions,
 * against the first n harmonics of the 8-point basis in double. */
static void test_at_positions(void **state)
{
    static const unsigned depths[] = {8, 12, 16};
    const double pi = 3.14159265358979323846;
    unsigned d, t;
    (void)state;
    rng_state = 1224;
    for (d = 0; d < 3; d++) {
        const unsigned bits = depths[d];
        int64_t peak = 0;
        uint64_t off = 0, total = 0, clear = 0;
        double worst = 0;
        for (t = 0; t < 600; t++) {
            int32_t c[512];
            int16_t out[512];
            uint8_t m[3][8];
            unsigned cnt[3], a, q, x, y, z, i, j, k;
            const unsigned n = 1 + (unsigned)(rng() % 8);
            make_block(c, bits, (int32_t)1 << (bits - 1), ((int32_t)1 << (bits - 1)) - 1, (int)(t & 1));
            for (a = 0; a < 3; a++) {
                cnt[a] = 1 + (unsigned)(rng() % 8);
                for (q = 0; q < cnt[a]; q++)
                    m[a][q] = (uint8_t)(rng() % 9); /* 8: t = -1/2 */
            }
            dctvol__idct_at(c, n, (const uint8_t(*)[8])m, cnt, out, bits);
            for (z = 0; z < cnt[2]; z++)
                for (y = 0; y < cnt[1]; y++)
                    for (x = 0; x < cnt[0]; x++) {
                        const unsigned mm[3] = {m[0][x], m[1][y], m[2][z]};
                        double pos[3];
                        double b[3][8], sum = 0;
                        int64_t e;
                        for (a = 0; a < 3; a++) {
                            pos[a] = mm[a] == 8 ? -1.0 : mm[a]; /* t = pos + 1/2 */
                            for (i = 0; i < n; i++)
                                b[a][i] = (i == 0 ? sqrt(1.0 / 8) : 0.5) * cos((2.0 * (pos[a] + 0.5) + 1) * i * pi / 16);
                        }
                        for (k = 0; k < n; k++)
                            for (j = 0; j < n; j++)
                                for (i = 0; i < n; i++)
                                    sum += b[0][i] * b[1][j] * b[2][k] * c[(k * 8 + j) * 8 + i];
                        e = out[(z * cnt[1] + y) * cnt[0] + x] - round_sat(sum, bits);
                        e = e < 0 ? -e : e;
                        peak = e > peak ? e : peak;
                        off += e != 0;
                        /* a disagreement away from a tie (exact value
                         * more than 2^-7 from a half) is a defect */
                        clear += e != 0 && fabs(sum - floor(sum) - 0.5) > 1.0 / 128;
                        total++;
                        /* unsaturated: the output within 1/2 + 2^-7 of the exact value */
                        if (round_sat(sum, bits) == (int64_t)floor(sum + 0.5)) {
                            const double r = fabs(out[(z * cnt[1] + y) * cnt[0] + x] - sum);
                            worst = r > worst ? r : worst;
                        }
                    }
        }
        printf("idct_at vs double, %u bits: %llu outputs (n = 1..8, random half-integer positions), peak %lld, "
               "off by one %.2e (near-ties), largest |out - exact| %.4f\n",
               bits, (unsigned long long)total, (long long)peak, (double)off / (double)total, worst);
        assert_true(peak <= 1);
        assert_true(clear == 0);
        assert_true((double)off / (double)total < 4e-3);
        assert_true(worst <= 0.5 + 1.0 / 128);
    }
}

/* dctvol__fold_pos(u): the row whose basis equals the basis at u = 2t + 1,
 * checked against cos() for every harmonic. */
static void test_fold(void **state)
{
    const double pi = 3.14159265358979323846;
    int32_t u;
    unsigned i;
    (void)state;
    for (u = -64; u <= 64; u += 2) {
        const unsigned m = dctvol__fold_pos(u);
        const double um = m == 8 ? 0.0 : 2.0 * m + 2.0; /* the row's u */
        assert_true(m <= 8);
        for (i = 0; i < 8; i++)
            assert_true(fabs(cos((double)u * i * pi / 16) - cos(um * i * pi / 16)) < 1e-12);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fold),
        cmocka_unit_test(test_against_double),
        cmocka_unit_test(test_at_positions),
        cmocka_unit_test(test_constant_and_dc),
        cmocka_unit_test(test_extremes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
