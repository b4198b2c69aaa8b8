/*
 * test_stdio.c - the FILE* and file-descriptor callbacks of dctvol_stdio.h:
 * positional write/read round trips on tmpfile(), end-of-file and error
 * codes, source setup, and the raw slice reader on little-endian files of
 * each voxel type (byte order checked from explicitly laid-out bytes).
 */
#define _POSIX_C_SOURCE 200809L

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_stdio.h"

static FILE *make_tmp(void)
{
    FILE *f = tmpfile();
    assert_non_null(f);
    return f;
}

/* Bytes 0..n-1 with a pattern that differs at every offset mod 251. */
static void pattern(uint8_t *p, size_t n, unsigned seed)
{
    size_t i;
    for (i = 0; i < n; i++)
        p[i] = (uint8_t)((i * 7 + seed) % 251);
}

static void test_write_read_round_trip(void **state)
{
    uint8_t a[1000], b[3000], got[4000];
    FILE *f = make_tmp();
    (void)state;

    pattern(a, sizeof a, 1);
    pattern(b, sizeof b, 2);
    /* Out of order, as an encoder that writes its header last. */
    assert_int_equal(dctvol_file_write(f, 1000, b, sizeof b), 0);
    assert_int_equal(dctvol_file_write(f, 0, a, sizeof a), 0);
    assert_int_equal(dctvol_file_write(f, 4000, a, 0), 0);
    assert_int_equal(fflush(f), 0);

    assert_int_equal(dctvol_file_read(f, 0, got, 4000), 0);
    assert_memory_equal(got, a, sizeof a);
    assert_memory_equal(got + 1000, b, sizeof b);
    /* Any window, read twice (the position does not matter). */
    memset(got, 0, sizeof got);
    assert_int_equal(dctvol_file_read(f, 1500, got, 17), 0);
    assert_memory_equal(got, b + 500, 17);
    assert_int_equal(dctvol_file_read(f, 3, got, 5), 0);
    assert_memory_equal(got, a + 3, 5);
    assert_int_equal(dctvol_file_read(f, 3999, got, 1), 0);
    assert_int_equal(got[0], b[2999]);
    fclose(f);
}

static void test_overwrite_and_hole(void **state)
{
    uint8_t x[8] = {1, 2, 3, 4, 5, 6, 7, 8}, y[2] = {9, 9}, got[20];
    FILE *f = make_tmp();
    (void)state;

    assert_int_equal(dctvol_file_write(f, 12, x, 8), 0); /* bytes 0..11 a hole */
    assert_int_equal(dctvol_file_write(f, 13, y, 2), 0);
    fflush(f);
    assert_int_equal(dctvol_file_read(f, 0, got, 20), 0);
    assert_int_equal(got[0], 0);
    assert_int_equal(got[11], 0);
    assert_int_equal(got[12], 1);
    assert_int_equal(got[13], 9);
    assert_int_equal(got[14], 9);
    assert_int_equal(got[15], 4);
    assert_int_equal(got[19], 8);
    fclose(f);
}

static void test_eof(void **state)
{
    uint8_t a[100], got[200];
    FILE *f = make_tmp();
    (void)state;

    pattern(a, sizeof a, 3);
    assert_int_equal(dctvol_file_write(f, 0, a, sizeof a), 0);
    fflush(f);
    assert_int_equal(dctvol_file_read(f, 0, got, 100), 0);
    assert_int_equal(dctvol_file_read(f, 0, got, 101), DCTVOL_E_EOF);
    assert_int_equal(dctvol_file_read(f, 99, got, 2), DCTVOL_E_EOF);
    assert_int_equal(dctvol_file_read(f, 100, got, 1), DCTVOL_E_EOF);
    assert_int_equal(dctvol_file_read(f, 1u << 20, got, 1), DCTVOL_E_EOF);
    assert_int_equal(dctvol_file_read(f, 100, got, 0), 0);
    /* A read after an end-of-file still works. */
    assert_int_equal(dctvol_file_read(f, 50, got, 50), 0);
    assert_memory_equal(got, a + 50, 50);
    /* Offsets no off_t can hold are I/O errors, not wrapped positions. */
    assert_int_equal(dctvol_file_read(f, UINT64_MAX - 1, got, 4), DCTVOL_E_IO);
    fclose(f);
}

static void test_bad_args_and_io_errors(void **state)
{
    uint8_t buf[16] = {0};
    FILE *f = make_tmp(), *ro;
    int fd;
    (void)state;

    assert_int_equal(dctvol_file_read(NULL, 0, buf, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_file_read(f, 0, NULL, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_file_write(NULL, 0, buf, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_fd_read(NULL, 0, buf, 1), DCTVOL_E_ARG);
    fd = -1;
    assert_int_equal(dctvol_fd_read(&fd, 0, buf, 1), DCTVOL_E_ARG);

    /* Writing through a read-only stream fails as an I/O error. */
    fd = dup(fileno(f));
    assert_true(fd >= 0);
    ro = fdopen(fd, "rb");
    assert_non_null(ro);
    assert_int_equal(dctvol_file_write(ro, 0, buf, sizeof buf), DCTVOL_E_IO);
    fclose(ro);
    /* A closed descriptor fails as an I/O error. */
    assert_int_equal(dctvol_fd_read(&fd, 0, buf, 1), DCTVOL_E_IO);
    fclose(f);
}

static void test_fd_read(void **state)
{
    uint8_t a[5000], got[5000];
    FILE *f = make_tmp();
    int fd = fileno(f);
    dctvol_source src;
    (void)state;

    pattern(a, sizeof a, 4);
    assert_int_equal(dctvol_file_write(f, 0, a, sizeof a), 0);
    assert_int_equal(fflush(f), 0);
    assert_int_equal(dctvol_fd_read(&fd, 0, got, sizeof a), 0);
    assert_memory_equal(got, a, sizeof a);
    assert_int_equal(dctvol_fd_read(&fd, 4000, got, 1000), 0);
    assert_memory_equal(got, a + 4000, 1000);
    assert_int_equal(dctvol_fd_read(&fd, 4000, got, 1001), DCTVOL_E_EOF);
    assert_int_equal(dctvol_fd_read(&fd, 9000, got, 1), DCTVOL_E_EOF);
    assert_int_equal(dctvol_fd_read(&fd, 9000, got, 0), 0);

    assert_int_equal(dctvol_source_fd(&src, &fd), 0);
    assert_int_equal(src.size, sizeof a);
    assert_ptr_equal(src.ctx, &fd);
    assert_int_equal(src.read(src.ctx, 10, got, 10), 0);
    assert_memory_equal(got, a + 10, 10);
    assert_int_equal(dctvol_source_fd(NULL, &fd), DCTVOL_E_ARG);
    fclose(f);
}

static void test_source_file(void **state)
{
    uint8_t a[777], got[10];
    FILE *f = make_tmp();
    dctvol_source src;
    (void)state;

    pattern(a, sizeof a, 5);
    assert_int_equal(dctvol_file_write(f, 0, a, sizeof a), 0);
    fflush(f);
    assert_int_equal(fseek(f, 123, SEEK_SET), 0);
    assert_int_equal(dctvol_source_file(&src, f), 0);
    assert_int_equal(src.size, 777);
    assert_ptr_equal(src.ctx, f);
    assert_true(src.read == dctvol_file_read);
    assert_int_equal(ftell(f), 123); /* position restored */
    assert_int_equal(src.read(src.ctx, 770, got, 7), 0);
    assert_memory_equal(got, a + 770, 7);
    assert_int_equal(src.read(src.ctx, 770, got, 8), DCTVOL_E_EOF);
    assert_int_equal(dctvol_source_file(NULL, f), DCTVOL_E_ARG);
    assert_int_equal(dctvol_source_file(&src, NULL), DCTVOL_E_ARG);
    fclose(f);
}

/* Value of voxel k of a test volume; spans the 16-bit range, negative too. */
static int32_t value(unsigned type, size_t k)
{
    uint32_t v = (uint32_t)(k * 40503u + 12345u) & 0xffffu;
    if (type == DCTVOL_U8)
        return (int32_t)(v & 0xff);
    if (type == DCTVOL_I16)
        return (int32_t)v - 32768;
    return (int32_t)v;
}

/* Write a little-endian volume of dims after 'base' junk bytes. */
static FILE *write_raw(const uint32_t dims[3], unsigned type, unsigned base, size_t drop)
{
    FILE *f = make_tmp();
    size_t n = (size_t)dims[0] * dims[1] * dims[2], k;
    unsigned j;
    for (j = 0; j < base; j++)
        fputc(0xAA, f);
    for (k = 0; k < n; k++) {
        uint32_t v = (uint32_t)value(type, k);
        if (type == DCTVOL_U8) {
            fputc((int)(v & 0xff), f);
        } else {
            fputc((int)(v & 0xff), f); /* low byte first */
            fputc((int)((v >> 8) & 0xff), f);
        }
    }
    fflush(f);
    if (drop) {
        /* Shorten the file by 'drop' bytes. */
        long size = ftell(f);
        assert_int_equal(ftruncate(fileno(f), (off_t)(size - (long)drop)), 0);
    }
    return f;
}

static void check_slices(unsigned type, const uint32_t dims[3], unsigned base)
{
    dctvol_raw_file r;
    int16_t buf[4096];
    size_t slice = (size_t)dims[0] * dims[1], k;
    uint32_t z, nz;

    r.f = write_raw(dims, type, base, 0);
    r.base = base;
    memcpy(r.dims, dims, sizeof r.dims);
    r.type = type;
    for (z = 0; z < dims[2]; z++)
        for (nz = 1; z + nz <= dims[2] && nz <= 3; nz++) {
            assert_true(slice * nz <= 4096);
            memset(buf, 0x55, sizeof buf);
            assert_int_equal(dctvol_raw_read_slices(&r, z, nz, buf), 0);
            for (k = 0; k < slice * nz; k++) {
                int32_t want = value(type, (size_t)z * slice + k), got;
                if (type == DCTVOL_U8)
                    got = ((const uint8_t *)(void *)buf)[k];
                else if (type == DCTVOL_U16)
                    got = ((const uint16_t *)(void *)buf)[k];
                else
                    got = buf[k];
                assert_int_equal(got, want);
            }
        }
    fclose(r.f);
}

static void test_raw_slices(void **state)
{
    static const uint32_t d1[3] = {7, 5, 6}, d2[3] = {1, 1, 9}, d3[3] = {32, 3, 4};
    (void)state;
    check_slices(DCTVOL_U8, d1, 0);
    check_slices(DCTVOL_U16, d1, 0);
    check_slices(DCTVOL_I16, d1, 0);
    check_slices(DCTVOL_U16, d2, 13);
    check_slices(DCTVOL_I16, d3, 352);
    check_slices(DCTVOL_U8, d3, 1);
}

static void test_raw_byte_order(void **state)
{
    /* 0x1234 and 0xFFFE stored as 34 12 FE FF; i16 -2 as FE FF. */
    static const uint8_t bytes[] = {0x34, 0x12, 0xFE, 0xFF};
    dctvol_raw_file r;
    uint16_t u[2];
    int16_t s[2];
    (void)state;

    r.f = make_tmp();
    assert_int_equal(fwrite(bytes, 1, 4, r.f), 4);
    fflush(r.f);
    r.base = 0;
    r.dims[0] = 2;
    r.dims[1] = 1;
    r.dims[2] = 1;
    r.type = DCTVOL_U16;
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 1, u), 0);
    assert_int_equal(u[0], 0x1234);
    assert_int_equal(u[1], 0xFFFE);
    r.type = DCTVOL_I16;
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 1, s), 0);
    assert_int_equal(s[0], 0x1234);
    assert_int_equal(s[1], -2);
    fclose(r.f);
}

static void test_raw_errors(void **state)
{
    static const uint32_t dims[3] = {4, 3, 5};
    dctvol_raw_file r;
    uint16_t buf[256];
    (void)state;

    r.f = write_raw(dims, DCTVOL_U16, 0, 1); /* last byte missing */
    r.base = 0;
    memcpy(r.dims, dims, sizeof r.dims);
    r.type = DCTVOL_U16;
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 4, buf), 0);
    assert_int_equal(dctvol_raw_read_slices(&r, 4, 1, buf), DCTVOL_E_EOF);
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 5, buf), DCTVOL_E_EOF);
    assert_int_equal(dctvol_raw_read_slices(&r, 5, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_raw_read_slices(&r, 2, 4, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 0, buf), 0);
    assert_int_equal(dctvol_raw_read_slices(NULL, 0, 1, buf), DCTVOL_E_ARG);
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 1, NULL), DCTVOL_E_ARG);
    r.type = 9;
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 1, buf), DCTVOL_E_ARG);
    r.type = DCTVOL_U16;
    r.dims[1] = 0;
    assert_int_equal(dctvol_raw_read_slices(&r, 0, 1, buf), DCTVOL_E_ARG);
    /* Offsets that overflow: huge slices at a huge base. */
    r.dims[0] = r.dims[1] = r.dims[2] = DCTVOL_MAX_DIM;
    r.base = UINT64_MAX - 10;
    assert_int_equal(dctvol_raw_read_slices(&r, 1, 1, buf), DCTVOL_E_ARG);
    fclose(r.f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_write_read_round_trip),
        cmocka_unit_test(test_overwrite_and_hole),
        cmocka_unit_test(test_eof),
        cmocka_unit_test(test_bad_args_and_io_errors),
        cmocka_unit_test(test_fd_read),
        cmocka_unit_test(test_source_file),
        cmocka_unit_test(test_raw_slices),
        cmocka_unit_test(test_raw_byte_order),
        cmocka_unit_test(test_raw_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
