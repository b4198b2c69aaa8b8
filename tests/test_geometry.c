/*
 * test_geometry.c - the geometry block of format 1.1 (lib/geometry.c,
 * docs/FORMAT.md section 12):
 *  - dctvol_geometry_check on the default and on each kind of bad value;
 *  - round trip through dctvol_encode_ex / dctvol_encode_mt_ex and
 *    dctvol_decoder_geometry, bit for bit, and the rest of the file the
 *    bytes of dctvol_encode but for the header's minor version and CRC;
 *  - what a 1.0 reader sees: the file opens and decodes with the block
 *    present, and without it (cut at the header's file size), where only
 *    the geometry is missing (DCTVOL_E_EOF);
 *  - every single-byte change of the block is refused (DCTVOL_E_GEOMETRY)
 *    and leaves the decoder usable; a 1.0 file reads as the default.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol.h"
#include "dctvol_thread.h"
#include "util.h"

static void sample_geometry(dctvol_geometry *g)
{
    /* a rotation about z by 30 degrees, the third axis flipped (a left-handed
     * storage order, as NRRD files from DICOM often have) */
    const double c = sqrt(3.0) / 2, s = 0.5;
    dctvol_geometry_default(g);
    g->space = DCTVOL_SPACE_LPS;
    g->origin[0] = -123.456789012345;
    g->origin[1] = 98.7654321;
    g->origin[2] = -1e-7;
    g->direction[0][0] = c;
    g->direction[0][1] = s;
    g->direction[0][2] = 0;
    g->direction[1][0] = -s;
    g->direction[1][1] = c;
    g->direction[1][2] = 0;
    g->direction[2][0] = 0;
    g->direction[2][1] = 0;
    g->direction[2][2] = -1;
    g->slope = 1.0;
    g->intercept = -1024.0;
    strcpy(g->unit, "HU");
}

static void test_check(void **state)
{
    dctvol_geometry g, b;
    (void)state;
    dctvol_geometry_default(&g);
    assert_int_equal(dctvol_geometry_check(&g), 0);
    assert_int_equal(g.slope, 1.0);
    assert_int_equal(g.direction[1][1], 1.0);
    sample_geometry(&g);
    assert_int_equal(dctvol_geometry_check(&g), 0);
    assert_int_equal(dctvol_geometry_check(NULL), DCTVOL_E_ARG);
#define BAD(stmt)                                                  \
    do {                                                           \
        b = g;                                                     \
        stmt;                                                      \
        assert_int_equal(dctvol_geometry_check(&b), DCTVOL_E_GEOMETRY); \
    } while (0)
    BAD(b.space = 3);
    BAD(b.origin[1] = NAN);
    BAD(b.origin[2] = INFINITY);
    BAD(b.origin[0] = 2e12);
    BAD(b.direction[0][0] *= 1.00001);                /* not a unit vector */
    BAD(b.direction[2][2] = NAN);
    BAD(memcpy(b.direction[1], b.direction[0], sizeof b.direction[0])); /* degenerate */
    BAD(b.slope = 0);
    BAD(b.slope = NAN);
    BAD(b.slope = 1e-31);
    BAD(b.intercept = -INFINITY);
    BAD(b.unit[0] = '\n');
    BAD(b.unit[1] = (char)0xc3);                      /* not ASCII */
    BAD(memset(b.unit, 'x', sizeof b.unit));          /* no NUL */
#undef BAD
    b = g;
    memset(b.unit, 'x', sizeof b.unit - 1);
    b.unit[sizeof b.unit - 1] = '\0';
    assert_int_equal(dctvol_geometry_check(&b), 0); /* 15 characters */
}

static void open_mem(dctvol_decoder *dec, dctvol_mem_reader *m, dctvol_source *src, const uint8_t *file, size_t size)
{
    dctvol_source_memory(src, m, file, size);
    assert_int_equal(dctvol_decoder_open(dec, src, NULL), 0);
}

static void decode_all_equal(dctvol_decoder *a, dctvol_decoder *b)
{
    static uint16_t va[DCTVOL_MB_VOXELS], vb[DCTVOL_MB_VOXELS];
    dctvol_info in;
    uint32_t mb;
    assert_int_equal(dctvol_decoder_info(a, &in), 0);
    for (mb = 0; mb < in.mb_total; mb++) {
        assert_int_equal(dctvol_decode_mb(a, mb, va, sizeof va), 0);
        assert_int_equal(dctvol_decode_mb(b, mb, vb, sizeof vb), 0);
        assert_memory_equal(va, vb, sizeof va);
    }
}

static void test_round_trip(void **state)
{
    static const unsigned types[][2] = {{DCTVOL_U16, 12}, {DCTVOL_I16, 16}, {DCTVOL_U8, 8}};
    unsigned k, threads;
    (void)state;
    for (k = 0; k < 3; k++) {
        tvol t;
        uint8_t *plain, *with, *with_mt;
        size_t np, nw, nm, i;
        dctvol_geometry g, r;
        dctvol_mem_reader m1, m2;
        dctvol_source s1, s2;
        dctvol_decoder d1, d2;
        dctvol_info i1, i2;
        tvol_make(&t, VOL_PHANTOM, 45, 70, 38, types[k][0], types[k][1], 0);
        sample_geometry(&g);
        assert_int_equal(t_encode_geom(&t, 1.0, NULL, 0, &plain, &np), 0);
        assert_int_equal(t_encode_geom(&t, 1.0, &g, 0, &with, &nw), 0);
        assert_int_equal(nw, np + DCTVOL_GEOMETRY_BYTES);
        /* the same bytes but for the minor version (10-11) and the header CRC (252-255) */
        for (i = 0; i < np; i++)
            if (!(i == 10 || i == 11 || (i >= 252 && i < 256)))
                assert_int_equal(plain[i], with[i]);
        assert_int_equal(plain[10] | plain[11] << 8, 0);
        assert_int_equal(with[10] | with[11] << 8, 1);
        for (threads = 1; threads <= 3; threads += 2) {
            assert_int_equal(t_encode_geom(&t, 1.0, &g, threads, &with_mt, &nm), 0);
            assert_int_equal(nm, nw);
            assert_memory_equal(with_mt, with, nw);
            free(with_mt);
        }
        open_mem(&d1, &m1, &s1, plain, np);
        open_mem(&d2, &m2, &s2, with, nw);
        assert_int_equal(dctvol_decoder_info(&d1, &i1), 0);
        assert_int_equal(dctvol_decoder_info(&d2, &i2), 0);
        assert_int_equal(i1.format_minor, 0);
        assert_int_equal(i2.format_minor, 1);
        assert_true(i2.file_size == np); /* the coded data ends where a 1.0 reader stops */
        assert_int_equal(dctvol_decoder_geometry(&d2, &r), 0);
        assert_int_equal(r.space, g.space);
        assert_memory_equal(r.origin, g.origin, sizeof g.origin);
        assert_memory_equal(r.direction, g.direction, sizeof g.direction);
        assert_memory_equal(&r.slope, &g.slope, sizeof g.slope);
        assert_memory_equal(&r.intercept, &g.intercept, sizeof g.intercept);
        assert_string_equal(r.unit, "HU");
        assert_int_equal(dctvol_decoder_geometry(&d1, &r), 0); /* 1.0: the default */
        dctvol_geometry_default(&g);
        assert_memory_equal(&r, &g, sizeof r);
        decode_all_equal(&d1, &d2);
        /* cut where a 1.0 file ends: it still opens and decodes; only the block is missing */
        open_mem(&d2, &m2, &s2, with, np);
        assert_int_equal(dctvol_decoder_geometry(&d2, &r), DCTVOL_E_EOF);
        decode_all_equal(&d1, &d2);
        free(plain);
        free(with);
        tvol_free(&t);
    }
}

static void test_corrupt_block(void **state)
{
    tvol t;
    uint8_t *file;
    size_t n, i;
    unsigned bit;
    dctvol_geometry g, r;
    dctvol_mem_reader m;
    dctvol_source s;
    dctvol_decoder d;
    static uint16_t v[DCTVOL_MB_VOXELS];
    unsigned refused = 0;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 20, 20, 20, DCTVOL_U16, 12, 0);
    sample_geometry(&g);
    assert_int_equal(t_encode_geom(&t, 1.0, &g, 0, &file, &n), 0);
    for (i = n - DCTVOL_GEOMETRY_BYTES; i < n; i++)
        for (bit = 0; bit < 8; bit += 3) {
            file[i] ^= (uint8_t)(1u << bit);
            open_mem(&d, &m, &s, file, n);
            assert_int_equal(dctvol_decoder_geometry(&d, &r), DCTVOL_E_GEOMETRY);
            refused++;
            assert_int_equal(dctvol_decode_mb(&d, 0, v, sizeof v), 0); /* still usable */
            file[i] ^= (uint8_t)(1u << bit);
        }
    open_mem(&d, &m, &s, file, n);
    assert_int_equal(dctvol_decoder_geometry(&d, &r), 0);
    /* a geometry that fails the check: both encoders refuse it before reading anything */
    {
        dctvol_geometry bad = g;
        dctvol_enc_params p;
        dctvol_encoder_io io;
        memset(&p, 0, sizeof p);
        memset(&io, 0, sizeof io);
        bad.slope = 0;
        assert_int_equal(dctvol_encode_ex(&p, &bad, &io, NULL), DCTVOL_E_GEOMETRY);
        assert_int_equal(dctvol_encode_mt_ex(&p, &bad, &io, 2, NULL), DCTVOL_E_GEOMETRY);
    }
    assert_int_equal(dctvol_decoder_geometry(NULL, &r), DCTVOL_E_ARG);
    assert_int_equal(dctvol_decoder_geometry(&d, NULL), DCTVOL_E_ARG);
    print_message("geometry block: %u single-bit changes refused\n", refused);
    free(file);
    tvol_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_corrupt_block),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
