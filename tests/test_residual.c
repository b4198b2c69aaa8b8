/*
 * test_residual.c - the residual layer (format 1.2, docs/FORMAT.md section
 * 14): lossless and error-bounded files, issue 15.
 *
 * Checked against the original volume itself (the analytic answer: every
 * voxel within E, E = 0 every voxel equal), at the extremes: every type and
 * depth, 16-bit full-range noise and checkerboards of the two extreme
 * values (the largest residuals there are), a constant volume, odd sizes,
 * the coarsest and finest lossy scales, E = 0, 1, 3, 100 and the largest
 * E (65535, where the lossy layer alone is kept); and against the second
 * decoder of tests/ref/ (written from the text): the same voxels. Damage:
 * a flipped residual byte is a checksum error, a byte after the end
 * DCTVOL_E_TRAILING, a 1.2 file cannot get a second layer.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "util.h"

#include "ref/ref_decode.c"

static unsigned long cases, voxels_checked;

static int ref_code_of(const uint8_t *f, size_t size)
{
    ref_volume rv;
    int r = ref_decode(f, size, &rv, NULL, 0);
    if (!r)
        ref_volume_free(&rv);
    return r;
}

/* Encode t at scale s, append the layer at E, decode exactly with the library and the
 * reference, check the bound; returns bits per voxel of the whole file. */
static double one(const tvol *t, double s, uint32_t E, const char *what)
{
    uint8_t *f = NULL;
    size_t size, i, n = (size_t)t->dims[0] * t->dims[1] * t->dims[2];
    uint64_t added = 0;
    int32_t *v = NULL;
    dctvol_info in;
    ref_volume rv;
    char why[200];
    int64_t worst = 0;
    int r;
    assert_int_equal(t_encode(t, s, &f, &size, NULL), 0);
    r = t_residual(t, E, &f, &size, &added);
    if (r)
        fail_msg("%s: append: %s", what, dctvol_strerror(r));
    r = t_decode_exact(f, size, &v, &in);
    if (r)
        fail_msg("%s: exact decode: %s", what, dctvol_strerror(r));
    assert_int_equal(in.format_minor, 2);
    for (i = 0; i < n; i++) {
        int64_t d = (int64_t)v[i] - t->v[i];
        d = d < 0 ? -d : d;
        worst = d > worst ? d : worst;
    }
    if (worst > (int64_t)E)
        fail_msg("%s: E = %u, a voxel off by %lld", what, E, (long long)worst);
    r = ref_decode(f, size, &rv, why, sizeof why);
    if (r)
        fail_msg("%s: the reference rejects it: rule %d: %s", what, r, why);
    for (i = 0; i < n; i++)
        if (rv.vox[i] != v[i])
            fail_msg("%s: voxel %lu: library %ld, reference %ld", what, (unsigned long)i, (long)v[i],
                     (long)rv.vox[i]);
    ref_volume_free(&rv);
    cases++;
    voxels_checked += n;
    free(v);
    free(f);
    return 8.0 * (double)size / (double)n;
}

static void test_bound_extremes(void **state)
{
    static const struct {
        unsigned type, bits;
    } td[] = {{DCTVOL_U8, 8}, {DCTVOL_U8, 1}, {DCTVOL_U16, 12}, {DCTVOL_U16, 16}, {DCTVOL_I16, 16}, {DCTVOL_I16, 9}};
    static const enum vol_kind kinds[] = {VOL_NOISE, VOL_CHECKER, VOL_PHANTOM, VOL_CONST, VOL_IMPULSE, VOL_SMOOTH};
    static const uint32_t E[] = {0, 1, 3, 100, 65535};
    static const double scales[] = {1.0 / 64, 1, 1024};
    unsigned t, k, n = 0;
    (void)state;
    for (t = 0; t < sizeof td / sizeof td[0]; t++)
        for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++, n++) {
            tvol v;
            char what[160];
            const uint32_t e = E[n % 5];
            const double s = scales[n % 3];
            tvol_make(&v, kinds[k], n % 2 ? 37 : 61, n % 3 ? 33 : 9, n % 2 ? 30 : 35, td[t].type, td[t].bits,
                      kinds[k] == VOL_CONST ? ((int64_t)1 << (td[t].bits - 1)) - 1 : 0);
            snprintf(what, sizeof what, "type %u bits %u kind %u s %g E %u", td[t].type, td[t].bits,
                     (unsigned)kinds[k], s, e);
            one(&v, s, e, what);
            if (e != 0) {
                snprintf(what, sizeof what, "type %u bits %u kind %u s %g E 0", td[t].type, td[t].bits,
                         (unsigned)kinds[k], s);
                one(&v, s, 0, what); /* and lossless, every case */
            }
            tvol_free(&v);
        }
    printf("%lu files, %lu voxels: every voxel within E of the original (E = 0: equal), the reference decoder "
           "agreeing\n",
           cases, voxels_checked);
}

/* 16-bit full range: noise over all of [-32768, 32767] and a checkerboard of the two
 * extremes, coarse lossy layer (the largest residuals), lossless and E = 1. */
static void test_full_range(void **state)
{
    tvol v;
    size_t i, n;
    uint64_t rng = 0x5eed;
    unsigned pass;
    (void)state;
    for (pass = 0; pass < 2; pass++) {
        tvol_make(&v, VOL_CONST, 45, 40, 34, DCTVOL_I16, 16, 0);
        n = (size_t)45 * 40 * 34;
        for (i = 0; i < n; i++) {
            if (pass == 0)
                v.v[i] = (int32_t)(t_rand(&rng) % 65536) - 32768;
            else
                v.v[i] = ((i % 45) + (i / 45 % 40) + (i / 1800)) % 2 ? 32767 : -32768;
        }
        one(&v, 1024, 0, pass ? "i16 extreme checkerboard, s 1024, lossless" : "i16 full-range noise, s 1024, lossless");
        one(&v, 1024, 1, pass ? "i16 extreme checkerboard, s 1024, E 1" : "i16 full-range noise, s 1024, E 1");
        one(&v, 1.0 / 64, 0, "s 1/64, lossless");
        tvol_free(&v);
    }
}

/* Bits against E on a smooth phantom: more error allowed, fewer bits (a test that the
 * quantization of the residual is used), and E = 65535 adds about nothing. */
static void test_rate_follows_bound(void **state)
{
    tvol v;
    double b0, b1, b7, bmax;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 64, 64, 40, DCTVOL_U16, 12, 0);
    b0 = one(&v, 1, 0, "phantom E 0");
    b1 = one(&v, 1, 1, "phantom E 1");
    b7 = one(&v, 1, 7, "phantom E 7");
    bmax = one(&v, 1, 65535, "phantom E 65535");
    printf("phantom 64x64x40 u16/12, lossy s = 1: %.3f bpv lossless, %.3f at E 1, %.3f at E 7, %.3f at E 65535\n",
           b0, b1, b7, bmax);
    assert_true(b0 > b1 && b1 > b7 && b7 > bmax);
    tvol_free(&v);
}

static void test_damage(void **state)
{
    tvol v;
    uint8_t *f = NULL, *g;
    size_t size;
    int32_t *out = NULL;
    dctvol_info in;
    dctvol_residual res;
    dctvol_decoder *dec = malloc(sizeof *dec);
    dctvol_source src;
    dctvol_mem_reader m;
    (void)state;
    tvol_make(&v, VOL_PHANTOM, 40, 40, 40, DCTVOL_U8, 8, 0);
    assert_int_equal(t_encode(&v, 1, &f, &size, NULL), 0);
    assert_int_equal(t_residual(&v, 0, &f, &size, NULL), 0);
    /* a second layer is refused */
    assert_int_equal(t_residual(&v, 0, &f, &size, NULL), DCTVOL_E_ARG);
    g = malloc(size + 1);
    /* a byte after the end */
    memcpy(g, f, size);
    g[size] = 0;
    dctvol_source_memory(&src, &m, g, size + 1);
    assert_int_equal(dctvol_decoder_open(dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_residual(dec, &res), DCTVOL_E_TRAILING);
    assert_int_equal(ref_code_of(g, size + 1), REF_E_TRAILING);
    /* a flipped byte in the last residual segment: its checksum */
    memcpy(g, f, size);
    g[size - 3] ^= 0x10;
    assert_int_equal(t_decode_exact(g, size, &out, &in), DCTVOL_E_CRC);
    assert_int_equal(ref_code_of(g, size), REF_E_CRC);
    /* the lossy layer still decodes (an older reader's view) */
    assert_int_equal(t_decode_all(g, size, &out, &in), 0);
    free(out);
    free(g);
    free(f);
    free(dec);
    tvol_free(&v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bound_extremes),
        cmocka_unit_test(test_full_range),
        cmocka_unit_test(test_rate_follows_bound),
        cmocka_unit_test(test_damage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
