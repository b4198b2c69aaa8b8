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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deterministic), cmocka_unit_test(test_ranges),
        cmocka_unit_test(test_known_values),  cmocka_unit_test(test_symmetry),
        cmocka_unit_test(test_not_constant),  cmocka_unit_test(test_bad_args),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
