/*
 * test_phantom.c - the built-in Shepp-Logan phantom (dctvol_phantom_read_
 * slices): deterministic and independent of how the slices are requested,
 * inside the bit range of each type and depth with background at the bottom
 * and skull at the top, known values at known points, mirror-symmetric in x
 * where only the centred ellipsoids reach, and argument checks.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"

static int32_t get(const void *buf, unsigned type, size_t k)
{
    if (type == DCTVOL_U8)
        return ((const uint8_t *)buf)[k];
    if (type == DCTVOL_U16)
        return ((const uint16_t *)buf)[k];
    return ((const int16_t *)buf)[k];
}

/* The whole volume, read in one call. */
static void *make(dctvol_phantom *ph)
{
    size_t n = (size_t)ph->dims[0] * ph->dims[1] * ph->dims[2];
    void *buf = malloc(n * 2);
    assert_non_null(buf);
    assert_int_equal(dctvol_phantom_read_slices(ph, 0, ph->dims[2], buf), 0);
    return buf;
}

static void range_of(unsigned type, unsigned bits, int32_t *lo, int32_t *hi)
{
    if (bits == 0)
        bits = type == DCTVOL_U8 ? 8 : 16;
    if (type == DCTVOL_I16) {
        *lo = -(1 << (bits - 1));
        *hi = (1 << (bits - 1)) - 1;
    } else {
        *lo = 0;
        *hi = (1 << bits) - 1;
    }
}

static void test_deterministic(void **state)
{
    dctvol_phantom ph = {{37, 29, 23}, DCTVOL_U16, 12};
    size_t slice = 37 * 29, n = slice * 23;
    uint16_t *a, *b = malloc(n * 2);
    uint32_t z;
    (void)state;

    assert_non_null(b);
    a = make(&ph);
    /* Slice by slice, and in uneven chunks, in reverse order: the same. */
    for (z = 23; z-- > 0;)
        assert_int_equal(dctvol_phantom_read_slices(&ph, z, 1, b + z * slice), 0);
    assert_memory_equal(a, b, n * 2);
    memset(b, 0, n * 2);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 5, b), 0);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 5, 17, b + 5 * slice), 0);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 22, 1, b + 22 * slice), 0);
    assert_memory_equal(a, b, n * 2);
    free(a);
    free(b);
}

static void test_ranges(void **state)
{
    static const struct {
        unsigned type, bits;
    } cases[] = {{DCTVOL_U8, 0}, {DCTVOL_U8, 8}, {DCTVOL_U8, 5}, {DCTVOL_U16, 12},
                 {DCTVOL_U16, 0}, {DCTVOL_I16, 12}, {DCTVOL_I16, 16}, {DCTVOL_U16, 1}};
    size_t c, k, n = 64 * 64 * 64;
    (void)state;

    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        dctvol_phantom ph = {{64, 64, 64}, cases[c].type, cases[c].bits};
        int32_t lo, hi, mn = INT32_MAX, mx = INT32_MIN;
        void *v = make(&ph);
        range_of(ph.type, ph.bits, &lo, &hi);
        for (k = 0; k < n; k++) {
            int32_t x = get(v, ph.type, k);
            assert_true(x >= lo && x <= hi);
            mn = x < mn ? x : mn;
            mx = x > mx ? x : mx;
        }
        assert_int_equal(mn, lo); /* background */
        assert_int_equal(mx, hi); /* skull */
        free(v);
    }
}

static void test_known_values(void **state)
{
    /* Odd sizes put a voxel centre on (0,0,0): skull 1 - brain 0.8 = 0.2. */
    dctvol_phantom ph = {{65, 65, 65}, DCTVOL_U16, 12};
    dctvol_phantom pi = {{65, 65, 65}, DCTVOL_I16, 12};
    uint16_t *v = make(&ph);
    int16_t *w = make(&pi);
    size_t centre = (32 * 65 + 32) * 65 + 32;
    (void)state;

    assert_int_equal(v[centre], 819); /* round(0.2 * 4095) */
    assert_int_equal(w[centre], 819 - 2048);
    assert_int_equal(v[0], 0);        /* a corner: outside the head */
    assert_int_equal(w[0], -2048);
    /* Along the x axis through the centre: brain, then skull, then air. */
    assert_int_equal(v[centre + 20], 819);  /* x = 40/65 < 0.6624 */
    assert_int_equal(v[centre + 22], 4095); /* x = 44/65 = 0.677, in the shell */
    assert_int_equal(v[centre + 23], 0);    /* x = 46/65 = 0.708 > 0.69 */
    free(v);
    free(w);
}

static void test_symmetry(void **state)
{
    static const uint32_t sizes[][3] = {{64, 48, 40}, {65, 33, 41}, {17, 16, 9}};
    size_t c;
    (void)state;

    for (c = 0; c < sizeof sizes / sizeof sizes[0]; c++) {
        dctvol_phantom ph = {{sizes[c][0], sizes[c][1], sizes[c][2]}, DCTVOL_U16, 12};
        uint32_t X = ph.dims[0], Y = ph.dims[1], Z = ph.dims[2], i, j, k, checked = 0;
        uint16_t *v = make(&ph);
        for (k = 0; k < Z; k++) {
            double z = ((double)(2 * k + 1) - Z) / Z;
            /* The two tilted ellipsoids and the small ones off the midline
             * reach |z| <= 0.28; above that all is centred and unrotated. */
            if (z > -0.3 && z < 0.3)
                continue;
            for (j = 0; j < Y; j++)
                for (i = 0; i < X / 2; i++) {
                    size_t row = ((size_t)k * Y + j) * X;
                    assert_int_equal(v[row + i], v[row + X - 1 - i]);
                    checked++;
                }
        }
        assert_true(checked > 0);
        free(v);
    }
}

static void test_not_constant(void **state)
{
    dctvol_phantom ph = {{96, 96, 96}, DCTVOL_U16, 12};
    static unsigned char seen[4096];
    size_t k, n = 96 * 96 * 96;
    unsigned distinct = 0;
    uint16_t *v = make(&ph);
    (void)state;

    memset(seen, 0, sizeof seen);
    for (k = 0; k < n; k++)
        seen[v[k]] = 1;
    for (k = 0; k < 4096; k++)
        distinct += seen[k];
    /* air and ventricles 0, brain 0.2, the +0.1 structures 0.3, skull 1 */
    assert_true(distinct >= 4);
    assert_true(seen[0] && seen[819] && seen[4095]);
    assert_true(seen[1229]); /* round(0.3 * 4095) = round(1228.5) */
    free(v);
}

static void test_bad_args(void **state)
{
    dctvol_phantom ph = {{8, 8, 8}, DCTVOL_U8, 0};
    uint8_t buf[8 * 8 * 9];
    (void)state;

    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 8, buf), 0);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 7, 1, buf), 0);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 8, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 1, 8, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 0, buf), 0);
    assert_int_equal(dctvol_phantom_read_slices(NULL, 0, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 1, NULL), DCTVOL_E_ARG);
    ph.bits = 9;
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.bits = 0;
    ph.type = 0;
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.type = DCTVOL_U16;
    ph.bits = 17;
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.bits = 16;
    ph.dims[1] = 0;
    assert_int_equal(dctvol_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
}

/* ---- the CT-like phantom ------------------------------------------------------ */

static void *make_ct(dctvol_ct_phantom *ph)
{
    size_t n = (size_t)ph->dims[0] * ph->dims[1] * ph->dims[2];
    void *buf = malloc(n * 2);
    assert_non_null(buf);
    assert_int_equal(dctvol_ct_phantom_read_slices(ph, 0, ph->dims[2], buf), 0);
    return buf;
}

static void test_ct_slab_order(void **state)
{
    dctvol_ct_phantom ph = {{37, 29, 23}, DCTVOL_U16, 12, 0, 7};
    size_t slice = 37 * 29, n = slice * 23;
    uint16_t *a, *b = malloc(n * 2), *c;
    uint32_t z;
    (void)state;

    assert_non_null(b);
    a = make_ct(&ph);
    for (z = 23; z-- > 0;)
        assert_int_equal(dctvol_ct_phantom_read_slices(&ph, z, 1, b + z * slice), 0);
    assert_memory_equal(a, b, n * 2);
    memset(b, 0, n * 2);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 11, 12, b + 11 * slice), 0);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 3, b), 0);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 3, 8, b + 3 * slice), 0);
    assert_memory_equal(a, b, n * 2);
    /* Another seed gives other noise; no noise makes the seed irrelevant. */
    ph.seed = 8;
    c = make_ct(&ph);
    assert_memory_not_equal(a, c, n * 2);
    free(c);
    ph.noise = -1;
    c = make_ct(&ph);
    ph.seed = 7;
    free(a);
    a = make_ct(&ph);
    assert_memory_equal(a, c, n * 2);
    free(a);
    free(b);
    free(c);
}

/* Index of the voxel whose centre is nearest to the normalized coordinate u
 * on an axis of n voxels (u = (2i+1-n)/n; y is flipped by the caller). */
static uint32_t voxel_at(double u, uint32_t n)
{
    double i = (u * n + n - 1) / 2;
    return (uint32_t)(i + 0.5);
}

static void test_ct_known_values(void **state)
{
    /* Points inside one object each, the nearest voxel centre being at most
     * 1/201 away per axis, and their HU from the table: the first object
     * of the table that contains the point. */
    static const struct {
        double x, y, z;
        int hu;
        const char *what;
    } pts[] = {
        {0, 0, 0, 28, "white matter (centre)"},
        {0, 0, 0.70, 40, "grey matter (0.64 < z < 0.82)"},
        {0.70, 0, 0, 40, "grey matter (0.60 < x < 0.78)"},
        {0, 0, 0.85, 1100, "skull (0.82 < z < 0.88)"},
        {0, 0.83, 0, 1100, "skull (0.80 < y < 0.86)"},
        {0, 0, 0.90, -90, "fat (0.88 < z < 0.92)"},
        {-0.86, 0, 0, -90, "fat (0.84 < |x| < 0.88)"},
        {0, 0, 0.93, 40, "skin (0.92 < z < 0.94)"},
        {0, 0, 0.97, -1000, "air above the head"},
        {0.95, 0.95, 0.95, -1000, "air in a corner"},
        {0.12, 0.10, 0.05, 8, "right ventricle"},
        {-0.12, 0.25, 0.05, 8, "left ventricle, 0.15 above its centre"},
        {0, 0.10, 0.05, 28, "white matter between the ventricles"},
        {0.35, -0.20, 0.25, 150, "lesion"},
        {0.30, -0.35, -0.30, 350, "right vessel"},
        {-0.30, -0.35, 0.15, 350, "left vessel near its top end (z 0.2)"},
        {-0.30, -0.35, 0.25, 28, "above the left vessel"},
        {0, 0.55, 0.45, 300, "vessel along y"},
        {0, 0.66, 0.45, 40, "beyond the end of the vessel along y (0.6)"},
        {0.10, -0.30, -0.75, 250, "marrow of the rod"},
        {0.10, -0.245, -0.75, 1400, "wall of the rod (0.04 < r < 0.07)"},
        {0.24, -0.30, -0.75, 1400, "cap of the rod (0.23 < x < 0.25)"},
    };
    const uint32_t N = 201;
    dctvol_ct_phantom ph = {{201, 201, 201}, DCTVOL_U16, 12, -1, 0};
    dctvol_ct_phantom p8 = {{201, 201, 201}, DCTVOL_U8, 8, -1, 0};
    dctvol_ct_phantom pi = {{201, 201, 201}, DCTVOL_I16, 12, -1, 0};
    dctvol_ct_phantom p16 = {{201, 201, 201}, DCTVOL_U16, 0, -1, 0};
    uint16_t *v = make_ct(&ph), *v16 = make_ct(&p16);
    uint8_t *v8 = make_ct(&p8);
    int16_t *vi = make_ct(&pi);
    size_t c;
    (void)state;

    for (c = 0; c < sizeof pts / sizeof pts[0]; c++) {
        uint32_t i = voxel_at(pts[c].x, N), j = voxel_at(-pts[c].y, N), k = voxel_at(pts[c].z, N);
        size_t at = ((size_t)k * N + j) * N + i;
        int32_t want = pts[c].hu + 1024;
        if (v[at] != want)
            fail_msg("%s: %d, not %d", pts[c].what, v[at], want);
        assert_int_equal(vi[at], want - 2048);
        assert_int_equal(v8[at], (want * 255 * 2 + 4095) / 8190);
        assert_int_equal(v16[at], (int32_t)((want * 65535LL * 2 + 4095) / 8190));
    }
    /* Worked by hand: 1052 * 255 / 4095 = 65.51 -> 66; 1052 * 65535 / 4095 =
     * 16835.85 -> 16836; air 24 -> 1.49 -> 1 at 8 bits. */
    assert_int_equal(v8[((size_t)100 * N + 100) * N + 100], 66);
    assert_int_equal(v16[((size_t)100 * N + 100) * N + 100], 16836);
    assert_int_equal(v8[0], 1);
    free(v);
    free(v8);
    free(vi);
    free(v16);
}

static void test_ct_noise(void **state)
{
    dctvol_ct_phantom clean = {{128, 96, 80}, DCTVOL_U16, 12, -1, 3};
    dctvol_ct_phantom noisy = {{128, 96, 80}, DCTVOL_U16, 12, 0, 3};
    size_t k, n = 128 * 96 * 80, count[2 * DCTVOL_CT_NOISE + 1];
    uint16_t *a = make_ct(&clean), *b = make_ct(&noisy);
    double sum = 0, sum2 = 0, cross = 0, var;
    int d, prev = 0;
    (void)state;

    memset(count, 0, sizeof count);
    for (k = 0; k < n; k++) {
        d = (int)b[k] - (int)a[k];
        /* Never clamped: the table's values lie in -1000..1400 HU. */
        assert_true(d >= -DCTVOL_CT_NOISE && d <= DCTVOL_CT_NOISE);
        count[d + DCTVOL_CT_NOISE]++;
        sum += d;
        sum2 += (double)d * d;
        if (k % 128 != 0)
            cross += (double)d * prev;
        prev = d;
    }
    /* Uniform on the 41 integers -20..20: mean 0, variance (41^2 - 1) / 12
     * = 140; the sample's mean has a standard deviation of 0.012, its
     * variance about 0.1, the neighbours' correlation about 0.001. */
    for (d = 0; d < 2 * DCTVOL_CT_NOISE + 1; d++)
        assert_true(count[d] > n / 41 * 9 / 10 && count[d] < n / 41 * 11 / 10);
    var = sum2 / n - (sum / n) * (sum / n);
    assert_true(sum / n > -0.06 && sum / n < 0.06);
    assert_true(var > 139 && var < 141);
    assert_true(cross / n / var > -0.01 && cross / n / var < 0.01);
    free(a);
    free(b);
}

static void test_ct_ranges(void **state)
{
    static const struct {
        unsigned type, bits;
        int noise;
    } cases[] = {{DCTVOL_U8, 0, 0}, {DCTVOL_U8, 5, 4095}, {DCTVOL_U16, 12, 0}, {DCTVOL_U16, 12, 4095},
                 {DCTVOL_U16, 0, 4095}, {DCTVOL_I16, 12, 4095}, {DCTVOL_I16, 16, 0}, {DCTVOL_U16, 1, 0}};
    size_t c, k, n = 48 * 40 * 32;
    (void)state;

    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        dctvol_ct_phantom ph = {{48, 40, 32}, cases[c].type, cases[c].bits, cases[c].noise, 1};
        int32_t lo, hi, mn = INT32_MAX, mx = INT32_MIN;
        void *v = make_ct(&ph);
        range_of(ph.type, ph.bits, &lo, &hi);
        for (k = 0; k < n; k++) {
            int32_t x = get(v, ph.type, k);
            assert_true(x >= lo && x <= hi);
            mn = x < mn ? x : mn;
            mx = x > mx ? x : mx;
        }
        /* Noise of +-4095 HU reaches both clamps. */
        if (cases[c].noise == 4095) {
            assert_int_equal(mn, lo);
            assert_int_equal(mx, hi);
        }
        free(v);
    }
}

static void test_ct_bad_args(void **state)
{
    dctvol_ct_phantom ph = {{8, 8, 8}, DCTVOL_U8, 0, 0, 0};
    uint8_t buf[8 * 8 * 9];
    (void)state;

    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 8, buf), 0);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 8, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 1, 8, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 0, buf), 0);
    assert_int_equal(dctvol_ct_phantom_read_slices(NULL, 0, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, NULL), DCTVOL_E_ARG);
    ph.noise = 4096;
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.noise = 4095;
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, buf), 0);
    ph.bits = 9;
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.bits = 0;
    ph.type = 0;
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
    ph.type = DCTVOL_U16;
    ph.dims[2] = DCTVOL_MAX_DIM + 1;
    assert_int_equal(dctvol_ct_phantom_read_slices(&ph, 0, 1, buf), DCTVOL_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deterministic), cmocka_unit_test(test_ranges),
        cmocka_unit_test(test_known_values),  cmocka_unit_test(test_symmetry),
        cmocka_unit_test(test_not_constant),  cmocka_unit_test(test_bad_args),
        cmocka_unit_test(test_ct_slab_order), cmocka_unit_test(test_ct_known_values),
        cmocka_unit_test(test_ct_noise),      cmocka_unit_test(test_ct_ranges),
        cmocka_unit_test(test_ct_bad_args),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
