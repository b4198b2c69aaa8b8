/*
 * test_idct.c - forward DCT and integer IDCTs (lib/fdct.c, lib/idct.c).
 *
 *  - a 3D version of IEEE 1180-1990: random 8^3 integer blocks in the
 *    ranges [-256,255], [-5,5], [-300,300] (bits 9), [-2048,2047] (bits 12),
 *    [-32768,32767] (bits 16), each also negated; forward DCT in double,
 *    coefficients rounded; the integer IDCT against the double IDCT, both
 *    rounded and clipped to the bit depth. The default IDCT must meet the
 *    1180 limits (peak 1, MSE 0.06 per position and 0.02 overall, mean error
 *    0.015 per position and 0.0015 overall); the fast one is reported;
 *    the same at every depth 1..16 on the depth's whole range, where the
 *    fast one is shown outside the limits (not 1180-conformant);
 *  - worst cases at the precondition bound sum(coef^2) = 2^(2 bits + 10)
 *    (single coefficients, patterns along the flow's largest nodes, sign
 *    patterns, random blocks scaled to the bound) against the double IDCT
 *    within DCTVOL__IDCT_ERR_Q8 (run under -fsanitize=undefined to catch
 *    any overflow);
 *  - the precondition check, DC-only blocks, all-zero blocks;
 *  - the shortcuts and SIMD paths: the library's IDCT against a copy of
 *    lib/idct.c built with DCTVOL_IDCT_NO_SHORTCUTS, DCTVOL_NO_SIMD and
 *    DCTVOL_IDCT_PORTABLE_SHIFT (every line through the full portable
 *    kernel, no >> of negative values) must give the same bits on random
 *    sparse and dense blocks; the hash printed must be the same in every
 *    build;
 *  - dctvol__fdct against dctvol_fdct_double, and idct(fdct(x)) == x.
 *
 * The 1180 figures are printed as a Markdown table (docs/ACCURACY.md).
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

/* DCTVOL_TEST_QUICK=1 skips the slowest tests (cross builds under qemu-user,
 * mk/cross.mk; test_golden shows there that the IDCT gives the host's bits). */
static void skip_if_quick(void)
{
    const char *e = getenv("DCTVOL_TEST_QUICK");
    if (e && e[0] == '1')
        skip();
}

/* The reference copy of the IDCT: no shortcuts, portable shifts, renamed. */
#define DCTVOL_IDCT_NO_SHORTCUTS
#ifndef DCTVOL_NO_SIMD
#define DCTVOL_NO_SIMD
#endif
#ifndef DCTVOL_IDCT_PORTABLE_SHIFT
#define DCTVOL_IDCT_PORTABLE_SHIFT
#endif
#define dctvol__idct ref_idct
#define dctvol__idct_fast ref_idct_fast
#define dctvol_idct_fixed ref_idct_fixed
#define dctvol_idct_fast ref_idct_fast_checked
void ref_idct(const int32_t coef[512], int16_t out[512], unsigned bits);
void ref_idct_fast(const int32_t coef[512], int16_t out[512], unsigned bits);
int ref_idct_fixed(const int32_t coef[512], int16_t out[512], unsigned bits);
int ref_idct_fast_checked(const int32_t coef[512], int16_t out[512], unsigned bits);
#include "idct.c"
#undef dctvol__idct
#undef dctvol__idct_fast
#undef dctvol_idct_fixed
#undef dctvol_idct_fast

/* ---- helpers --------------------------------------------------------------- */

/* xorshift64 (Marsaglia 2003), fixed seeds */
static uint64_t rng_state;

static void rng_seed(uint64_t s)
{
    rng_state = s ? s : 0x9E3779B97F4A7C15ull;
}

static uint64_t rng(void)
{
    uint64_t x = rng_state;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return rng_state = x;
}

/* uniform integer in [lo, hi] */
static int32_t rng_range(int32_t lo, int32_t hi)
{
    return lo + (int32_t)(rng() % (uint64_t)((int64_t)hi - lo + 1));
}

static double rng_unit(void)
{
    return (double)(rng() >> 11) * (1.0 / 9007199254740992.0);
}

static int32_t round_i(double v)
{
    return (int32_t)floor(v + 0.5);
}

static double clampd(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static uint64_t energy(const int32_t c[512])
{
    uint64_t e = 0;
    int n;
    for (n = 0; n < 512; n++)
        e += (uint64_t)((int64_t)c[n] * c[n]);
    return e;
}

static void exact_idct(const int32_t c[512], double out[512])
{
    double d[512];
    int n;
    for (n = 0; n < 512; n++)
        d[n] = c[n];
    dctvol_idct_double(d, out);
}

/* basis function (i,j,k) at voxel (x,y,z): A[i][x] A[j][y] A[k][z] */
static double basis1(int u, int n)
{
    return (u == 0 ? sqrt(0.125) : 0.5) * cos((2 * n + 1) * u * 3.14159265358979323846 / 16);
}

/*
 * Scale the real pattern p to integer coefficients with energy as close to
 * 2^(2 bits + 10) as rounding allows, without exceeding it.
 */
static void scale_to_bound(const double p[512], int32_t c[512], unsigned bits)
{
    double e = 0, s;
    uint64_t lim = (uint64_t)1 << (2 * bits + 10);
    int n;
    for (n = 0; n < 512; n++)
        e += p[n] * p[n];
    double step = 1e-9;
    s = sqrt((double)lim / e);
    for (;;) {
        for (n = 0; n < 512; n++)
            c[n] = round_i(p[n] * s);
        if (energy(c) <= lim)
            return;
        s *= 1 - step; /* rounding went over: back off, faster each time */
        step *= 2;
    }
}

static uint64_t hash16(uint64_t h, const int16_t *o, int n)
{
    int i;
    for (i = 0; i < n; i++)
        h = (h ^ (uint16_t)o[i]) * 0x100000001B3ull;
    return h;
}

/* ---- IEEE 1180-1990, in 3D --------------------------------------------------- */

typedef struct acc1180 {
    double peak, sum[512], sq[512];
    long nblocks;
} acc1180;

typedef struct fig1180 {
    double peak, pmse, omse, pme, ome;
} fig1180;

static fig1180 figures(const acc1180 *a)
{
    fig1180 f = { a->peak, 0, 0, 0, 0 };
    double s = 0, q = 0;
    int n;
    for (n = 0; n < 512; n++) {
        double me = a->sum[n] / a->nblocks, mse = a->sq[n] / a->nblocks;
        if (fabs(me) > f.pme)
            f.pme = fabs(me);
        if (mse > f.pmse)
            f.pmse = mse;
        s += a->sum[n];
        q += a->sq[n];
    }
    f.omse = q / (512.0 * a->nblocks);
    f.ome = fabs(s / (512.0 * a->nblocks));
    return f;
}

static void run1180(int32_t lo, int32_t hi, unsigned bits, int sign, uint64_t seed, long nblocks,
                    acc1180 *def, acc1180 *fast)
{
    double dlo = -(double)(1 << (bits - 1)), dhi = (double)((1 << (bits - 1)) - 1);
    long b;
    int n;

    memset(def, 0, sizeof *def);
    memset(fast, 0, sizeof *fast);
    rng_seed(seed);
    for (b = 0; b < nblocks; b++) {
        double v[512], f[512], r[512];
        int32_t c[512];
        int16_t o[512], of[512];
        for (n = 0; n < 512; n++)
            v[n] = sign * rng_range(lo, hi);
        dctvol_fdct_double(v, f);
        for (n = 0; n < 512; n++)
            c[n] = round_i(f[n]);
        exact_idct(c, r);
        assert_int_equal(dctvol_idct_fixed(c, o, bits), 0);
        assert_int_equal(dctvol_idct_fast(c, of, bits), 0);
        for (n = 0; n < 512; n++) {
            double ref = clampd(floor(r[n] + 0.5), dlo, dhi);
            double e = o[n] - ref, ef = of[n] - ref;
            if (fabs(e) > def->peak)
                def->peak = fabs(e);
            if (fabs(ef) > fast->peak)
                fast->peak = fabs(ef);
            def->sum[n] += e;
            def->sq[n] += e * e;
            fast->sum[n] += ef;
            fast->sq[n] += ef * ef;
        }
    }
    def->nblocks = fast->nblocks = nblocks;
}

static void test_ieee1180_3d(void **state)
{
    static const struct {
        int32_t lo, hi;
        unsigned bits;
    } ranges[] = {
        { -256, 255, 9 }, { -5, 5, 9 }, { -300, 300, 9 }, { -2048, 2047, 12 }, { -32768, 32767, 16 },
    };
    static acc1180 def, fast; /* 8 KiB each: not on the stack */
    unsigned r;
    int sign;
    (void)state;
    skip_if_quick();

    printf("| range | bits | sign | variant | peak | worst pos. MSE | overall MSE | "
           "worst pos. mean | overall mean |\n|---|---|---|---|---|---|---|---|---|\n");
    for (r = 0; r < sizeof ranges / sizeof ranges[0]; r++) {
        for (sign = 1; sign >= -1; sign -= 2) {
            fig1180 fd, ff;
            run1180(ranges[r].lo, ranges[r].hi, ranges[r].bits, sign, 1180u + 17u * r, 10000, &def,
                    &fast);
            fd = figures(&def);
            ff = figures(&fast);
            printf("| [%d, %d] | %u | %+d | default | %.0f | %.4f | %.5f | %.4f | %.5f |\n",
                   ranges[r].lo, ranges[r].hi, ranges[r].bits, sign, fd.peak, fd.pmse, fd.omse, fd.pme,
                   fd.ome);
            printf("| [%d, %d] | %u | %+d | fast | %.0f | %.4f | %.5f | %.4f | %.5f |\n",
                   ranges[r].lo, ranges[r].hi, ranges[r].bits, sign, ff.peak, ff.pmse, ff.omse, ff.pme,
                   ff.ome);
            assert_true(fd.peak <= 1);
            assert_true(fd.pmse <= 0.06);
            assert_true(fd.omse <= 0.02);
            assert_true(fd.pme <= 0.015);
            assert_true(fd.ome <= 0.0015);
            /* the fast variant: only what it meets on every range */
            assert_true(ff.peak <= 3);
        }
    }
    fflush(stdout);
}

static int meets1180(const fig1180 *f)
{
    return f->peak <= 1 && f->pmse <= 0.06 && f->omse <= 0.02 && f->pme <= 0.015 && f->ome <= 0.0015;
}

/* The same test at every depth on the depth's whole range: the default
 * meets the 1180 limits at each; the fast variant's figures are printed
 * (docs/ACCURACY.md: where it differs from the default, bits 1..12, it is
 * not 1180-conformant). */
static void test_ieee1180_depths(void **state)
{
    static acc1180 def, fast;
    unsigned bits, nfail = 0;
    int sign;
    (void)state;
    skip_if_quick();
    printf("| bits | range | sign | default: peak, worst pos. MSE, overall MSE, worst pos. mean, overall mean | "
           "fast: the same | fast meets 1180 |\n|---|---|---|---|---|---|\n");
    for (bits = 1; bits <= 16; bits++)
        for (sign = 1; sign >= -1; sign -= 2) {
            const int32_t lo = -(1 << (bits - 1)), hi = (1 << (bits - 1)) - 1;
            fig1180 fd, ff;
            run1180(lo, hi, bits, sign, 2026u + 31u * bits, 10000, &def, &fast);
            fd = figures(&def);
            ff = figures(&fast);
            printf("| %u | [%d, %d] | %+d | %.0f, %.4f, %.5f, %.4f, %.5f | %.0f, %.4f, %.5f, %.4f, %.5f | %s |\n", bits,
                   lo, hi, sign, fd.peak, fd.pmse, fd.omse, fd.pme, fd.ome, ff.peak, ff.pmse, ff.omse, ff.pme, ff.ome,
                   meets1180(&ff) ? "yes" : "no");
            assert_true(meets1180(&fd));
            nfail += !meets1180(&ff);
        }
    fflush(stdout);
    assert_true(nfail > 0); /* what docs/ACCURACY.md and dctvol.h say of the fast variant */
}

static void test_zero_block(void **state)
{
    int32_t c[512] = { 0 };
    int16_t o[512];
    unsigned bits;
    int n;
    (void)state;
    for (bits = 1; bits <= 16; bits++) {
        memset(o, 0x55, sizeof o);
        assert_int_equal(dctvol_idct_fixed(c, o, bits), 0);
        for (n = 0; n < 512; n++)
            assert_int_equal(o[n], 0);
        memset(o, 0x55, sizeof o);
        assert_int_equal(dctvol_idct_fast(c, o, bits), 0);
        for (n = 0; n < 512; n++)
            assert_int_equal(o[n], 0);
    }
}

/* ---- worst cases at the precondition bound ---------------------------------- */

static double worst_seen; /* largest |out - exact| over unsaturated outputs, voxels */

/* out must lie within ERR of the exact value, both clamped to the range */
static void check_bound(const int32_t c[512], unsigned bits)
{
    double r[512], err = DCTVOL__IDCT_ERR_Q8 / 256.0;
    double lo = -(double)(1 << (bits - 1)), hi = (double)((1 << (bits - 1)) - 1);
    int16_t o[512], of[512];
    int n;

    assert_true(energy(c) <= (uint64_t)1 << (2 * bits + 10));
    assert_int_equal(dctvol_idct_fixed(c, o, bits), 0);
    assert_int_equal(dctvol_idct_fast(c, of, bits), 0); /* overflow check (UBSan) only */
    exact_idct(c, r);
    for (n = 0; n < 512; n++) {
        if (o[n] < clampd(ceil(r[n] - err), lo, hi) || o[n] > clampd(floor(r[n] + err), lo, hi)) {
            fail_msg("bits %u voxel %d: out %d, exact %.6f, bound %.4f", bits, n, o[n], r[n], err);
        }
        if (r[n] > lo + 1 && r[n] < hi - 1 && fabs(o[n] - r[n]) > worst_seen)
            worst_seen = fabs(o[n] - r[n]);
    }
}

/* c(i,j,k) = a[i] b[j] d[k] (outer product of three 8-vectors) */
static void outer(const double a[8], const double b[8], const double d[8], double p[512])
{
    int i, j, k;
    for (k = 0; k < 8; k++)
        for (j = 0; j < 8; j++)
            for (i = 0; i < 8; i++)
                p[(k * 8 + j) * 8 + i] = a[i] * b[j] * d[k];
}

static void test_worst_cases(void **state)
{
    static const unsigned bitsv[] = { 1, 8, 12, 16 };
    /* directions of the flow's largest nodes (inputs of one 8-point line):
     * the odd sum, the four pair sums and their differences, the outputs' rows */
    static const double dirs[][8] = {
        { 0, 1, 0, 1, 0, 1, 0, 1 }, { 0, 1, 0, 0, 0, 0, 0, 1 }, { 0, 0, 0, 1, 0, 1, 0, 0 },
        { 0, 0, 0, 1, 0, 0, 0, 1 }, { 0, 1, 0, 0, 0, 1, 0, 0 }, { 0, 1, 0, 0, 0, 0, 0, -1 },
        { 0, 0, 0, 1, 0, -1, 0, 0 }, { 0, 0, 1, 0, 0, 0, 1, 0 }, { 1, 0, 0, 0, 1, 0, 0, 0 },
        { 1, 0, 0, 0, -1, 0, 0, 0 }, { 0, 0, 1, 0, 0, 0, -1, 0 },
    };
    unsigned bi;
    (void)state;

    worst_seen = 0;
    for (bi = 0; bi < sizeof bitsv / sizeof bitsv[0]; bi++) {
        unsigned bits = bitsv[bi];
        double p[512], row[8][8], one[8] = { 1, 0, 0, 0, 0, 0, 0, 0 };
        int32_t c[512];
        int n, d, s, x, y, pass, pat;

        for (x = 0; x < 8; x++)
            for (n = 0; n < 8; n++)
                row[x][n] = basis1(n, x); /* row x of the 1D IDCT matrix */
        /* each coefficient alone, both signs */
        for (n = 0; n < 512; n++) {
            for (s = -1; s <= 1; s += 2) {
                memset(c, 0, sizeof c);
                c[n] = s * (1 << (bits + 5));
                check_bound(c, bits);
            }
        }
        /* a node direction in the input of pass 1, 2 or 3, the other axes
         * either DC or the row that brings output (x, y) into the line */
        for (pass = 0; pass < 3; pass++) {
            for (d = 0; d < (int)(sizeof dirs / sizeof dirs[0]) + 8; d++) {
                const double *w = d < (int)(sizeof dirs / sizeof dirs[0]) ? dirs[d] : row[d - 11];
                for (x = 0; x < 8; x += 7) {
                    for (y = 0; y < 8; y += 3) {
                        const double *a = x ? row[y] : one, *b = x ? row[(y + 5) & 7] : one;
                        for (s = -1; s <= 1; s += 2) {
                            double ws[8];
                            for (n = 0; n < 8; n++)
                                ws[n] = s * w[n];
                            if (pass == 0)
                                outer(ws, a, b, p);
                            else if (pass == 1)
                                outer(a, ws, b, p);
                            else
                                outer(a, b, ws, p);
                            scale_to_bound(p, c, bits);
                            check_bound(c, bits);
                        }
                    }
                }
            }
        }
        /* the coefficients that maximize output (x,y,z): its basis row, and
         * its sign pattern (all 512 coefficients of equal magnitude) */
        for (pat = 0; pat < 64; pat++) {
            int v = (int)(rng() % 512);
            for (n = 0; n < 512; n++) {
                double bv = basis1(n & 7, v & 7) * basis1((n >> 3) & 7, (v >> 3) & 7) *
                            basis1(n >> 6, v >> 6);
                p[n] = (pat & 1) ? bv : (bv < 0 ? -1.0 : 1.0);
            }
            scale_to_bound(p, c, bits);
            check_bound(c, bits);
        }
        /* random blocks scaled to the bound: uniform, and few large terms */
        rng_seed(77 + bits);
        for (pat = 0; pat < 300; pat++) {
            for (n = 0; n < 512; n++)
                p[n] = (pat & 1) ? rng_unit() - 0.5 : (rng() % 16 == 0 ? rng_unit() - 0.5 : 0);
            p[(int)(rng() % 512)] += 1;
            scale_to_bound(p, c, bits);
            check_bound(c, bits);
        }
    }
    printf("worst |out - exact| on unsaturated outputs at the bound: %.4f (ERR_Q8 %d = %.4f)\n",
           worst_seen, DCTVOL__IDCT_ERR_Q8, DCTVOL__IDCT_ERR_Q8 / 256.0);
    assert_true(worst_seen * 256 <= DCTVOL__IDCT_ERR_Q8);
}

/* ---- precondition ----------------------------------------------------------- */

static void test_precondition(void **state)
{
    int32_t c[512];
    int16_t o[512];
    unsigned bits;
    int n;
    (void)state;

    for (bits = 1; bits <= 16; bits++) {
        int32_t m = 1 << (bits + 5);
        /* exactly at the bound: accepted */
        memset(c, 0, sizeof c);
        c[37] = -m;
        assert_int_equal(dctvol_idct_fixed(c, o, bits), 0);
        assert_int_equal(dctvol_idct_fast(c, o, bits), 0);
        /* one above: rejected, output untouched */
        c[37] = m + 1;
        memset(o, 0x55, sizeof o);
        assert_int_equal(dctvol_idct_fixed(c, o, bits), DCTVOL_E_COEF);
        assert_int_equal(dctvol_idct_fast(c, o, bits), DCTVOL_E_COEF);
        for (n = 0; n < 512; n++)
            assert_int_equal((uint16_t)o[n], 0x5555);
        /* energy bound + 1 spread over two coefficients: 2^(2b+10) + 1 = m^2 + 1 */
        c[37] = m - 1;
        c[100] = 0;
        {
            /* (m-1)^2 + r^2 > m^2 needs r^2 >= 2m: smallest such r */
            int32_t r = (int32_t)ceil(sqrt(2.0 * m));
            while ((int64_t)r * r - 1 > 2 * (int64_t)m - 1 && (int64_t)(r - 1) * (r - 1) >= 2 * (int64_t)m)
                r--;
            c[100] = r;
            assert_true(energy(c) > (uint64_t)1 << (2 * bits + 10));
            assert_int_equal(dctvol_idct_fixed(c, o, bits), DCTVOL_E_COEF);
            c[100] = r - 1;
            if (energy(c) <= (uint64_t)1 << (2 * bits + 10))
                assert_int_equal(dctvol_idct_fixed(c, o, bits), 0);
        }
        /* extreme values: no overflow in the check */
        memset(c, 0, sizeof c);
        c[0] = INT32_MIN;
        assert_int_equal(dctvol_idct_fixed(c, o, bits), DCTVOL_E_COEF);
        for (n = 0; n < 512; n++)
            c[n] = INT32_MAX;
        assert_int_equal(dctvol_idct_fixed(c, o, bits), DCTVOL_E_COEF);
        for (n = 0; n < 512; n++)
            c[n] = (n & 1) ? -m : m; /* each fine alone, 512 times the bound */
        assert_int_equal(dctvol_idct_fast(c, o, bits), DCTVOL_E_COEF);
    }
    memset(c, 0, sizeof c);
    assert_int_equal(dctvol_idct_fixed(c, o, 0), DCTVOL_E_ARG);
    assert_int_equal(dctvol_idct_fixed(c, o, 17), DCTVOL_E_ARG);
    assert_int_equal(dctvol_idct_fast(c, o, 17), DCTVOL_E_ARG);
    assert_int_equal(dctvol_idct_fixed(NULL, o, 8), DCTVOL_E_ARG);
    assert_int_equal(dctvol_idct_fixed(c, NULL, 8), DCTVOL_E_ARG);
}

/* ---- DC only ---------------------------------------------------------------- */

static void test_dc_only(void **state)
{
    unsigned bits;
    (void)state;
    for (bits = 1; bits <= 16; bits++) {
        int32_t m = 1 << (bits + 5), c[512] = { 0 };
        double lo = -(double)(1 << (bits - 1)), hi = (double)((1 << (bits - 1)) - 1);
        int16_t o[512], of[512], r[512];
        int t, n;
        rng_seed(5 + bits);
        for (t = 0; t < 2000; t++) {
            double exact;
            c[0] = t < 10 ? m - t : t < 20 ? -m + t - 10 : rng_range(-m, m);
            exact = c[0] / sqrt(512.0);
            dctvol__idct(c, o, bits);
            dctvol__idct_fast(c, of, bits);
            ref_idct(c, r, bits);
            for (n = 0; n < 512; n++) {
                assert_int_equal(o[n], o[0]);
                assert_int_equal(of[n], of[0]);
                assert_int_equal(r[n], o[n]); /* shortcut == full transform */
            }
            assert_true(o[0] >= clampd(ceil(exact - DCTVOL__IDCT_ERR_Q8 / 256.0), lo, hi));
            assert_true(o[0] <= clampd(floor(exact + DCTVOL__IDCT_ERR_Q8 / 256.0), lo, hi));
            assert_true(fabs(of[0] - clampd(exact, lo, hi)) <= 1.5);
        }
    }
}

/* ---- shortcuts give the same bits ------------------------------------------- */

static void test_shortcuts_exact(void **state)
{
    static const unsigned bitsv[] = { 4, 8, 9, 12, 13, 16 };
    uint64_t h = 1469598103934665603ull;
    unsigned bi;
    (void)state;

    for (bi = 0; bi < sizeof bitsv / sizeof bitsv[0]; bi++) {
        unsigned bits = bitsv[bi];
        int t;
        rng_seed(99 + bits);
        for (t = 0; t < 3000; t++) {
            double p[512];
            int32_t c[512];
            int16_t a[512], b[512], fa[512], fb[512];
            int n, kind = t % 6;
            /* sparse patterns: a few rows, one plane, low frequencies only,
             * single entries, DC + one AC, or dense */
            for (n = 0; n < 512; n++) {
                int i = n & 7, j = (n >> 3) & 7, k = n >> 6;
                int on = kind == 0   ? (rng() % 40 == 0)
                         : kind == 1 ? (k == (t / 6) % 8 && rng() % 3 == 0)
                         : kind == 2 ? (i + j + k <= (t / 6) % 6 && rng() % 2)
                         : kind == 3 ? (rng() % 200 == 0)
                         : kind == 4 ? (n == 0 || n == (t * 37) % 512)
                                     : 1;
                p[n] = on ? rng_unit() - 0.5 : 0;
            }
            p[0] += 0.1;
            if (t % 2) {
                scale_to_bound(p, c, bits);
            } else {
                double s = (double)(1 << bits) * (0.5 + rng_unit()) * 4;
                for (n = 0; n < 512; n++)
                    c[n] = round_i(p[n] * s);
            }
            dctvol__idct(c, a, bits);
            ref_idct(c, b, bits);
            dctvol__idct_fast(c, fa, bits);
            ref_idct_fast(c, fb, bits);
            assert_memory_equal(a, b, sizeof a);
            assert_memory_equal(fa, fb, sizeof fa);
            h = hash16(hash16(h, a, 512), fa, 512);
        }
    }
    /* the same hash from every build (host, compiler, shift flavour) */
    printf("output hash of the shortcut test: %016llx\n", (unsigned long long)h);
}

/* ---- forward DCT -------------------------------------------------------------- */

static void test_fdct(void **state)
{
    int t, n;
    double worst = 0, worst_rt = 0;
    (void)state;
    rng_seed(4242);
    for (t = 0; t < 2000; t++) {
        int32_t v[512];
        double d[512], f1[512], f2[512], r[512], mx = 1;
        int32_t lo = t % 3 == 0 ? -32768 : t % 3 == 1 ? -2048 : -5;
        for (n = 0; n < 512; n++) {
            v[n] = rng_range(lo, -lo - 1);
            d[n] = v[n];
        }
        if (t % 7 == 0) /* smooth blocks too */
            for (n = 0; n < 512; n++)
                d[n] = v[n] = (n & 7) * 100 - ((n >> 3) & 7) * 37 + (n >> 6) * (t % 50);
        dctvol__fdct(v, f1);
        dctvol_fdct_double(d, f2);
        for (n = 0; n < 512; n++)
            if (fabs(f2[n]) > mx)
                mx = fabs(f2[n]);
        for (n = 0; n < 512; n++) {
            double e = fabs(f1[n] - f2[n]) / mx;
            if (e > worst)
                worst = e;
        }
        dctvol_idct_double(f2, r);
        for (n = 0; n < 512; n++) {
            double e = fabs(r[n] - d[n]) / (fabs(d[n]) > 1 ? fabs(d[n]) : 1);
            if (e > worst_rt)
                worst_rt = e;
        }
        /* DC is the mean times sqrt(512) */
        {
            double s = 0;
            for (n = 0; n < 512; n++)
                s += d[n];
            assert_true(fabs(f2[0] - s / sqrt(512.0)) <= 1e-9 * (fabs(s) + 1));
        }
    }
    printf("fdct vs fdct_double: %.3g relative; idct(fdct(x)) - x: %.3g relative\n", worst,
           worst_rt);
    assert_true(worst <= 1e-9);
    assert_true(worst_rt <= 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fdct),
        cmocka_unit_test(test_zero_block),
        cmocka_unit_test(test_precondition),
        cmocka_unit_test(test_dc_only),
        cmocka_unit_test(test_shortcuts_exact),
        cmocka_unit_test(test_worst_cases),
        cmocka_unit_test(test_ieee1180_3d),
        cmocka_unit_test(test_ieee1180_depths),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
