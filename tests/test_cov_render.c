/*
 * test_cov_render.c - renderer paths that the other tests do not take,
 * each checked against a path that must give the same picture:
 *  - the specular power for shininess above 32 (computed with exp2/log2 in
 *    both paths, not from the table): shininess 32 (table) and 32.002
 *    (computed) must give nearly the same picture, a specular term must
 *    show, and the fixed and float paths must agree at shininess 64;
 *  - rays whose step along an axis is tiny but not zero (the per-ray
 *    division of the sample bounds): azimuth 0.0001 degrees against 0;
 *  - transfer-function points outside the value range, with zero-opacity
 *    runs that start below the range and end above it: the same picture as
 *    the function restricted to the range.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "util.h"

#define W 64u
#define H 48u
#define NPX (W * H)

static dctvol_renderer g_r;
static dctvol_decoder g_dec;
static uint16_t g_tile[NPX * 4];

typedef struct fixture {
    tvol t;
    uint8_t *file;
    size_t size;
    dctvol_mem_reader mem;
    dctvol_source src;
    dctvol_info info;
} fixture;

static void fixture_make(fixture *f, uint32_t X, uint32_t Y, uint32_t Z)
{
    memset(f, 0, sizeof *f);
    tvol_make(&f->t, VOL_PHANTOM, X, Y, Z, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&f->t, 1.0, &f->file, &f->size, NULL), 0);
    dctvol_source_memory(&f->src, &f->mem, f->file, f->size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &f->src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, &f->info), 0);
}

static void fixture_free(fixture *f)
{
    tvol_free(&f->t);
    free(f->file);
}

static void camera(dctvol_camera *c, float az, float el)
{
    memset(c, 0, sizeof *c);
    c->azimuth = az;
    c->elevation = el;
    c->width = W;
    c->height = H;
    c->zoom = 1.3f;
}

/* Shaded, opacity rising through the phantom's tissues; white colour. */
static void transfer(dctvol_transfer *tf, double lo, double hi, float specular, float shininess)
{
    const double F = hi - lo;
    memset(tf, 0, sizeof *tf);
    tf->nalpha = 3;
    tf->alpha[0].value = (float)(lo + 0.15 * F);
    tf->alpha[1].value = (float)(lo + 0.35 * F);
    tf->alpha[1].alpha = 0.3f;
    tf->alpha[2].value = (float)hi;
    tf->alpha[2].alpha = 0.8f;
    tf->ncolor = 1;
    tf->color[0].rgb[0] = 0.9f;
    tf->color[0].rgb[1] = 0.8f;
    tf->color[0].rgb[2] = 0.7f;
    tf->shading = 1;
    tf->ambient = 0.2f;
    tf->diffuse = 0.5f;
    tf->specular = specular;
    tf->shininess = shininess;
}

static void render(const fixture *f, const dctvol_camera *cam, const dctvol_transfer *tf, unsigned path,
                   uint8_t *out)
{
    dctvol_render_opts o;
    dctvol_tile t;
    memset(&o, 0, sizeof o);
    o.path = path;
    memset(&t, 0, sizeof t);
    t.width = W;
    t.height = H;
    t.rgba = g_tile;
    assert_int_equal(dctvol_render_init(&g_r, &f->info, cam, tf, &o), 0);
    assert_int_equal(dctvol_tile_clear(&t), 0);
    assert_int_equal(dctvol_render(&g_r, &g_dec, &t), 0);
    assert_int_equal(dctvol_render_finish(&g_r, &t, out, W * 4), 0);
}

/* Largest channel difference and the number of pixels with some opacity. */
static int maxdiff(const uint8_t *a, const uint8_t *b)
{
    int m = 0;
    size_t i;
    for (i = 0; i < NPX * 4; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        m = d > m ? d : m;
    }
    return m;
}

static double psnr(const uint8_t *a, const uint8_t *b)
{
    double se = 0;
    size_t i;
    for (i = 0; i < NPX * 4; i++)
        se += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return se == 0 ? 99.0 : 10 * log10(255.0 * 255 / (se / (NPX * 4)));
}

static unsigned covered(const uint8_t *img)
{
    unsigned c = 0;
    size_t i;
    for (i = 0; i < NPX; i++)
        c += img[4 * i + 3] != 0;
    return c;
}

static void test_specular_power_computed(void **state)
{
    static uint8_t lut[NPX * 4], pw[NPX * 4], none[NPX * 4], fl[NPX * 4], fx[NPX * 4];
    fixture f;
    dctvol_camera cam;
    dctvol_transfer tf;
    unsigned path;
    (void)state;
    fixture_make(&f, 48, 44, 40);
    camera(&cam, 35, 25);
    for (path = 0; path < 2; path++) {
        transfer(&tf, f.info.vmin, f.info.vmax, 0.9f, 32.0f); /* table */
        render(&f, &cam, &tf, path, lut);
        transfer(&tf, f.info.vmin, f.info.vmax, 0.9f, 32.002f); /* exp2/log2 */
        render(&f, &cam, &tf, path, pw);
        transfer(&tf, f.info.vmin, f.info.vmax, 0.0f, 32.0f);
        render(&f, &cam, &tf, path, none);
        assert_true(covered(lut) > NPX / 8);
        /* x^32 and x^32.002 differ by at most 0.2 % of the highlight */
        assert_true(maxdiff(lut, pw) <= 2);
        /* ... and the highlight is there: specular 0 looks different */
        assert_true(maxdiff(lut, none) >= 20);
    }
    /* the two paths compute the power independently (float exp2/log2, Q16 tables) */
    transfer(&tf, f.info.vmin, f.info.vmax, 0.9f, 64.0f);
    render(&f, &cam, &tf, DCTVOL_PATH_FLOAT, fl);
    render(&f, &cam, &tf, DCTVOL_PATH_FIXED, fx);
    assert_true(psnr(fl, fx) >= 40);
    transfer(&tf, f.info.vmin, f.info.vmax, 0.9f, 0.0f); /* x^0 = 1 everywhere */
    render(&f, &cam, &tf, DCTVOL_PATH_FLOAT, fl);
    render(&f, &cam, &tf, DCTVOL_PATH_FIXED, fx);
    assert_true(psnr(fl, fx) >= 40);
    fixture_free(&f);
}

static void test_tiny_axis_step(void **state)
{
    static uint8_t a[NPX * 4], b[NPX * 4];
    fixture f;
    dctvol_camera cam;
    dctvol_transfer tf;
    unsigned path;
    (void)state;
    fixture_make(&f, 40, 42, 37);
    transfer(&tf, f.info.vmin, f.info.vmax, 0.3f, 10.0f);
    for (path = 0; path < 2; path++) {
        camera(&cam, 0, 0);
        render(&f, &cam, &tf, path, a);
        /* the view direction's x component is about -1.7e-6: the step along
         * x is tiny but not zero */
        camera(&cam, 0.0001f, 0.0001f);
        render(&f, &cam, &tf, path, b);
        assert_true(covered(a) > NPX / 8);
        assert_true(psnr(a, b) >= 45);
    }
    fixture_free(&f);
}

static void test_tf_beyond_range(void **state)
{
    static uint8_t a[NPX * 4], b[NPX * 4];
    fixture f;
    dctvol_camera cam;
    dctvol_transfer ta, tb;
    unsigned path;
    (void)state;
    fixture_make(&f, 44, 40, 36);
    camera(&cam, 120, -30);
    /* 0 on [vmin, 700], up to 0.4 at 1500, flat to 3000, 0 from 3700 on,
     * given with points beyond [0, 4095] on both sides ... */
    memset(&ta, 0, sizeof ta);
    ta.nalpha = 8;
    ta.alpha[0].value = -1000;
    ta.alpha[0].alpha = 0.3f;
    ta.alpha[1].value = -500;
    ta.alpha[2].value = 700;
    ta.alpha[3].value = 1500;
    ta.alpha[3].alpha = 0.4f;
    ta.alpha[4].value = 3000;
    ta.alpha[4].alpha = 0.4f;
    ta.alpha[5].value = 3700;
    ta.alpha[6].value = 5000;
    ta.alpha[7].value = 6000;
    ta.alpha[7].alpha = 0.2f;
    ta.ncolor = 2;
    ta.color[0].value = 0;
    ta.color[0].rgb[0] = 1;
    ta.color[1].value = 4095;
    ta.color[1].rgb[1] = 1;
    ta.color[1].rgb[2] = 0.5f;
    /* ... and the same function within the range only */
    tb = ta;
    tb.nalpha = 6;
    tb.alpha[0].value = 0;
    tb.alpha[0].alpha = 0;
    tb.alpha[1].value = 700;
    tb.alpha[1].alpha = 0;
    tb.alpha[2].value = 1500;
    tb.alpha[2].alpha = 0.4f;
    tb.alpha[3].value = 3000;
    tb.alpha[3].alpha = 0.4f;
    tb.alpha[4].value = 3700;
    tb.alpha[4].alpha = 0;
    tb.alpha[5].value = 4095;
    tb.alpha[5].alpha = 0;
    for (path = 0; path < 2; path++) {
        render(&f, &cam, &ta, path, a);
        render(&f, &cam, &tb, path, b);
        assert_true(covered(a) > NPX / 8);
        assert_true(maxdiff(a, b) <= 1);
    }
    fixture_free(&f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_specular_power_computed),
        cmocka_unit_test(test_tiny_axis_step),
        cmocka_unit_test(test_tf_beyond_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
