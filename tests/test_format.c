/*
 * test_format.c - the partition of eqs. 10, 12-14 and Section VI.C checked
 * by brute force, the zigzag table rebuilt from its definition, error names,
 * memory callbacks.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "internal.h"

static void check_axis(uint32_t L)
{
    uint32_t n = dctvol_mb_count(L), i, x, owner_prev = 0;
    /* eq. 10: ceil((L - 3) / (N - 3)), at least one */
    uint32_t expect = L <= 3 ? 1 : (uint32_t)(((uint64_t)L - 3 + 28) / 29);
    if (expect == 0)
        expect = 1;
    assert_int_equal(n, expect);
    for (i = 0; i < n; i++) {
        uint32_t lo, hi, s = dctvol_mb_size(L, i);
        assert_int_equal(dctvol_mb_origin(i), 29 * i);
        /* Section VI.C: the smallest multiple of 8 covering what is left */
        assert_int_equal(s % 8, 0);
        assert_true(s >= 8 && s <= 32);
        if (i + 1 < n) {
            assert_int_equal(s, 32);
        } else {
            assert_true(29 * i + s >= L);
            assert_true(s == 8 || 29 * i + s - 8 < L);
        }
        dctvol_mb_owned(L, i, &lo, &hi);
        /* eq. 14 with the higher-index rule: owned ranges tile [0, L) */
        assert_int_equal(lo, i == 0 ? 0 : 29 * i + 1);
        if (i + 1 < n)
            assert_int_equal(hi, 29 * (i + 1));
        else
            assert_int_equal(hi, L - 1);
        assert_true(lo <= hi);
    }
    for (x = 0; x < L; x++) {
        uint32_t bi, r, lo, hi, s, owners = 0, j;
        dctvol_global_to_local(L, x, &bi, &r);
        assert_true(bi < n);
        assert_true(bi >= owner_prev); /* monotonic */
        owner_prev = bi;
        /* eq. 12 inverts eq. 13 */
        assert_int_equal(dctvol_local_to_global(bi, r), x);
        s = dctvol_mb_size(L, bi);
        assert_true(r < s);
        dctvol_mb_owned(L, bi, &lo, &hi);
        assert_true(x >= lo && x <= hi);
        for (j = 0; j < n; j++) {
            dctvol_mb_owned(L, j, &lo, &hi);
            owners += x >= lo && x <= hi;
        }
        assert_int_equal(owners, 1);
        /* eq. 13 literally, where it names an existing macro-block */
        if (x < 30) {
            assert_int_equal(bi, 0);
            assert_int_equal(r, x);
        } else if ((x - 30) / 29 + 1 < n) {
            assert_int_equal(bi, (x - 30) / 29 + 1);
            assert_int_equal(r, (x - 30) % 29 + 1);
        }
        /* locality: what a sample in the cell [x, x+1] needs for its
         * gradients (x-1 .. x+2, eq. 2) is inside the owning macro-block */
        if (x >= 1)
            assert_true(r >= 1);
        if (x + 2 < L)
            assert_true(r + 2 < s);
        else
            assert_true(r + (L - 1 - x) < s);
    }
}

/* Format 2's partition (docs/FORMAT.md section 3) by brute force: macro-
 * block i at 32 i, the last one's edge the smallest multiple of 8 covering
 * the rest, each voxel owned once by the macro-block that holds it; and the
 * dctvol_part_* functions at overlap 3 equal format 1's. */
static void check_axis2(uint32_t L)
{
    uint32_t n = dctvol_part_count(L, 0), i, x;
    assert_int_equal(n, L <= 32 ? 1 : (uint32_t)(((uint64_t)L + 31) / 32));
    for (i = 0; i < n; i++) {
        uint32_t lo, hi, s = dctvol_part_size(L, i, 0);
        assert_int_equal(dctvol_part_origin(i, 0), 32 * i);
        assert_int_equal(s % 8, 0);
        assert_true(s >= 8 && s <= 32);
        if (i + 1 < n)
            assert_int_equal(s, 32);
        else
            assert_true(32 * i + s >= L && (s == 8 || 32 * i + s - 8 < L));
        dctvol_part_owned(L, i, 0, &lo, &hi);
        assert_int_equal(lo, 32 * i);
        assert_int_equal(hi, i + 1 < n ? 32 * i + 31 : L - 1);
        /* what the holder's blocks cover is what it owns, padding aside */
        assert_true(hi - lo < s);
    }
    for (x = 0; x < L; x++) {
        uint32_t bi, r, lo, hi, owners = 0, j;
        dctvol_part_owner(L, x, 0, &bi, &r);
        assert_int_equal(bi, x / 32);
        assert_int_equal(r, x % 32);
        for (j = 0; j < n; j++) {
            dctvol_part_owned(L, j, 0, &lo, &hi);
            owners += x >= lo && x <= hi;
        }
        assert_int_equal(owners, 1);
    }
    /* overlap 3 (and any non-zero value) is format 1's partition */
    for (i = 0; i < dctvol_mb_count(L); i++) {
        uint32_t a, b, c, d;
        assert_int_equal(dctvol_part_count(L, 3), dctvol_mb_count(L));
        assert_int_equal(dctvol_part_count(L, 7), dctvol_mb_count(L));
        assert_int_equal(dctvol_part_origin(i, 3), dctvol_mb_origin(i));
        assert_int_equal(dctvol_part_size(L, i, 3), dctvol_mb_size(L, i));
        dctvol_part_owned(L, i, 3, &a, &b);
        dctvol_mb_owned(L, i, &c, &d);
        assert_int_equal(a, c);
        assert_int_equal(b, d);
    }
    for (x = 0; x < L; x++) {
        uint32_t a, b, c, d;
        dctvol_part_owner(L, x, 3, &a, &b);
        dctvol_global_to_local(L, x, &c, &d);
        assert_int_equal(a, c);
        assert_int_equal(b, d);
    }
}

static void test_partition(void **state)
{
    static const uint32_t big[] = {255, 256, 257, 511, 512, 513, 1000, 1024, 4097, 65535, 65536};
    uint32_t L;
    size_t k;
    (void)state;
    /* both partitions on every length */
    for (L = 1; L <= 300; L++) {
        check_axis(L);
        check_axis2(L);
    }
    for (k = 0; k < sizeof big / sizeof big[0]; k++) {
        check_axis(big[k]);
        check_axis2(big[k]);
    }
    /* examples: x = 5 in a 1D volume of 64 is local 5 of block 0; x = 59 is
     * useful to blocks 1 and 2 and belongs to 2 (the higher index) */
    {
        uint32_t i, r;
        dctvol_global_to_local(64, 59, &i, &r);
        assert_int_equal(i, 2);
        assert_int_equal(r, 1);
        dctvol_global_to_local(64, 58, &i, &r);
        assert_int_equal(i, 1);
        assert_int_equal(r, 29);
    }
    assert_int_equal(dctvol_mb_count(DCTVOL_MAX_DIM), (DCTVOL_MAX_DIM - 3 + 28) / 29);
}

static void test_partition2(void **state)
{
    dctvol_info in;
    uint32_t L;
    (void)state;
    assert_int_equal(dctvol_part_count(DCTVOL_MAX_DIM, 0), DCTVOL_MAX_DIM / 32);
    /* never more macro-blocks than format 1 (workspaces and bounds sized by
     * format 1 hold format 2) */
    for (L = 1; L <= 5000; L++)
        assert_true(dctvol_part_count(L, 0) <= dctvol_mb_count(L));
    memset(&in, 0, sizeof in);
    assert_int_equal(dctvol_info_overlap(NULL), DCTVOL_MB_OVERLAP);
    in.format_major = 1;
    assert_int_equal(dctvol_info_overlap(&in), DCTVOL_MB_OVERLAP);
    in.format_major = 2;
    assert_int_equal(dctvol_info_overlap(&in), 0);
}

/* The zigzag order rebuilt from the rule in docs/FORMAT.md. */
static void test_zigzag(void **state)
{
    uint16_t ref[512];
    unsigned n = 0, c, seen[512];
    (void)state;
    for (c = 0; c <= 21; c++) {
        int rows[8], nr = 0, r, i;
        for (i = 0; i < 8; i++)
            if (c >= (unsigned)i && c - (unsigned)i <= 14)
                rows[nr++] = i;
        if (c & 1) /* decreasing i in odd planes */
            for (r = 0; r < nr / 2; r++) {
                int tmp = rows[r];
                rows[r] = rows[nr - 1 - r];
                rows[nr - 1 - r] = tmp;
            }
        for (r = 0; r < nr; r++) {
            int jlo = (int)c - rows[r] - 7 > 0 ? (int)c - rows[r] - 7 : 0;
            int jhi = (int)c - rows[r] < 7 ? (int)c - rows[r] : 7, j;
            for (j = 0; j <= jhi - jlo; j++) {
                int jj = (r & 1) ? jhi - j : jlo + j;
                int k = (int)c - rows[r] - jj;
                ref[n++] = (uint16_t)((k * 8 + jj) * 8 + rows[r]);
            }
        }
    }
    assert_int_equal(n, 512);
    assert_memory_equal(ref, dctvol_zigzag, sizeof ref);
    memset(seen, 0, sizeof seen);
    for (n = 0; n < 512; n++) {
        unsigned z = dctvol_zigzag[n], p = z % 8 + z / 8 % 8 + z / 64;
        seen[z]++;
        if (n > 0) {
            unsigned y = dctvol_zigzag[n - 1];
            assert_true(p >= y % 8 + y / 8 % 8 + y / 64); /* planes in increasing c */
        }
    }
    for (n = 0; n < 512; n++)
        assert_int_equal(seen[n], 1);
    assert_int_equal(dctvol_zigzag[0], 0);
    assert_int_equal(dctvol_qtable[0], 16);
    assert_int_equal(dctvol_qtable[21], 100);
}

static void test_errors(void **state)
{
    int e, f;
    (void)state;
    for (e = DCTVOL_E_LAST; e <= 0; e++) {
        const char *s = dctvol_strerror(e);
        assert_non_null(s);
        assert_true(strlen(s) > 3);
        assert_string_not_equal(s, "unknown error");
        for (f = DCTVOL_E_LAST; f < e; f++)
            assert_string_not_equal(s, dctvol_strerror(f));
    }
    assert_string_equal(dctvol_strerror(1), "unknown error");
    assert_string_equal(dctvol_strerror(DCTVOL_E_LAST - 1), "unknown error");
    assert_int_equal(dctvol_version(), DCTVOL_VERSION_NUMBER);
}

static void test_mem_callbacks(void **state)
{
    uint8_t data[100], out[100];
    dctvol_mem_reader m;
    dctvol_source src;
    dctvol_mem_writer w;
    unsigned i;
    (void)state;
    for (i = 0; i < 100; i++)
        data[i] = (uint8_t)i;
    dctvol_source_memory(&src, &m, data, sizeof data);
    assert_int_equal(src.size, 100);
    assert_int_equal(src.read(src.ctx, 90, out, 10), 0);
    assert_int_equal(out[0], 90);
    assert_int_equal(src.read(src.ctx, 91, out, 10), DCTVOL_E_EOF);
    assert_int_equal(src.read(src.ctx, UINT64_MAX, out, 1), DCTVOL_E_EOF);
    assert_int_equal(src.read(src.ctx, 100, out, 0), 0);
    w.data = out;
    w.capacity = 50;
    w.size = 0;
    assert_int_equal(dctvol_mem_write(&w, 40, data, 10), 0);
    assert_int_equal(w.size, 50);
    assert_int_equal(dctvol_mem_write(&w, 41, data, 10), DCTVOL_E_NOSPACE);
    assert_int_equal(dctvol_mem_write(&w, UINT64_MAX - 1, data, 10), DCTVOL_E_NOSPACE);
}

/* JPEG's size categories and amplitude bits (Section III.A.3, T.81
 * F.1.2.1), widened to 24 bits, and the dequantization rounding. */
static void test_amplitude_coding(void **state)
{
    int32_t v;
    unsigned k;
    (void)state;
    for (v = -70000; v <= 70000; v++) {
        unsigned n = dctvol__size_of(v);
        assert_true(v == 0 ? n == 0 : n >= 1);
        if (v != 0)
            assert_int_equal(dctvol__extend(dctvol__amp_bits(v, n), n), v);
    }
    for (k = 0; k < 24; k++) {
        int32_t p = (int32_t)1 << k;
        assert_int_equal(dctvol__size_of(p), k + 1);
        assert_int_equal(dctvol__size_of(-p), k + 1);
        assert_int_equal(dctvol__size_of(p - 1), k);
        assert_int_equal(dctvol__extend(dctvol__amp_bits(-(2 * p - 1), k + 1), k + 1), -(2 * p - 1));
        assert_int_equal(dctvol__extend(dctvol__amp_bits(2 * p - 1, k + 1), k + 1), 2 * p - 1);
    }
    /* round(q * step / 256), halves away from zero, symmetric */
    assert_int_equal(dctvol__dequant(1, 384), 2);   /* 1.5 -> 2 */
    assert_int_equal(dctvol__dequant(-1, 384), -2);
    assert_int_equal(dctvol__dequant(1, 383), 1);
    assert_int_equal(dctvol__dequant(-3, 4096), -48);
    assert_int_equal(dctvol__dequant((1 << 24) - 1, 1u << 25), (int64_t)((1 << 24) - 1) << 17);
    /* Table I x s x 2^(qbits - 12), in 1/256 */
    assert_int_equal(dctvol__qstep(0, 1.0, 12), 16 * 256);
    assert_int_equal(dctvol__qstep(21, 0.5, 12), 100 * 128);
    assert_int_equal(dctvol__qstep(0, 1.0, 8), 16 * 256 / 16);
    assert_int_equal(dctvol__qstep(1, 1.0, 8), 12 * 256 / 16);
    assert_int_equal(dctvol__qstep(7, 3.0, 16), 55 * 3 * 256 * 16);
    assert_int_equal(dctvol__qstep(21, DCTVOL_SCALE_MAX, 16), DCTVOL_QSTEP_MAX);  /* clamped */
    assert_int_equal(dctvol__qstep(1, DCTVOL_SCALE_MIN, 1), 1);                 /* 0.0234 -> 1 */
    assert_int_equal(dctvol__qstep(2, 1.0, 5), 24);                             /* 12*256/128 */
    assert_int_equal(dctvol__qstep(22, 1.0, 12), 0);
    assert_int_equal(dctvol__qstep(0, DCTVOL_SCALE_MIN / 2, 12), 0);
    assert_int_equal(dctvol__qstep(0, 1.0, 0), 0);
    assert_int_equal(dctvol__qstep(0, 1.0, 17), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_partition),
        cmocka_unit_test(test_partition2), cmocka_unit_test(test_zigzag), cmocka_unit_test(test_errors),
        cmocka_unit_test(test_mem_callbacks), cmocka_unit_test(test_amplitude_coding),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
