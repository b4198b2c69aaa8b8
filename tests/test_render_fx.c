/*
 * test_render_fx.c - the integer-only set-up of the renderer
 * (lib/render_fixmath.c, docs/EMBEDDED.md) against libm in long double
 * (double where long double is no wider): the 62-bit numbers and their
 * rounding to integers, sin/cos of degrees (with the exact cases at
 * multiples of 90 degrees), log2, 2^x, x^s, the fixed path's tables against
 * their defining formulas evaluated in double, and the integer view against
 * the same view computed in double from docs/RENDER.md section 1.
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "render_internal.h"

typedef long double ld;

/* the unit of the reference's last place: long double's, or double's where
 * long double is no wider or is computed as double (valgrind's x87) */
static ld REF_EPS;

static ld ref_eps(void)
{
    volatile ld one = 1, e = LDBL_EPSILON;
    return one + e != one ? LDBL_EPSILON : DBL_EPSILON;
}

static uint64_t rng = 0x9e3779b97f4a7c15u;

static uint64_t next64(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* a random finite float with a random exponent in [-e, e] */
static float rand_float(int e)
{
    float m = (float)(next64() >> 40) / 16777216.0f; /* [0, 1) */
    int x = (int)(next64() % (uint64_t)(2 * e + 1)) - e;
    float f = ldexpf(0.5f + m / 2, x);
    return (next64() & 1) ? -f : f;
}

static ld xd(dctvol__xf a)
{
    return ldexpl((ld)a.m, a.e);
}

static dctvol__xf xf_of(float f)
{
    dctvol__xf x;
    assert_int_equal(dctvol__xf_f32(f, &x), 0);
    return x;
}

static void check_rel(ld got, ld want, ld tol, const char *what, ld arg)
{
    ld err = fabsl(got - want), scale = fabsl(want) > 1 ? fabsl(want) : 1;
    if (!(err <= tol * scale)) {
        fprintf(stderr, "%s(%.20Lg): got %.20Lg want %.20Lg\n", what, arg, got, want);
        fail();
    }
}

static void test_numbers(void **state)
{
    unsigned i;
    (void)state;
    /* floats convert exactly; NaN and infinities are refused */
    {
        dctvol__xf x;
        float nan = NAN, inf = INFINITY, sub = 1e-45f, mx = FLT_MAX;
        assert_int_not_equal(dctvol__xf_f32(nan, &x), 0);
        assert_int_not_equal(dctvol__xf_f32(inf, &x), 0);
        assert_int_not_equal(dctvol__xf_f32(-inf, &x), 0);
        assert_true(xd(xf_of(sub)) == (ld)sub);
        assert_true(xd(xf_of(mx)) == (ld)mx);
        assert_true(xd(xf_of(-0.0f)) == 0 && xf_of(-0.0f).m == 0);
    }
    for (i = 0; i < 20000; i++) {
        float fa = rand_float(40), fb = rand_float(40);
        dctvol__xf a = xf_of(fa), b = xf_of(fb);
        ld da = fa, db = fb;
        assert_true(xd(a) == da);
        check_rel(xd(dctvol__xf_mul(a, b)), da * db, 4.4e-19L + REF_EPS, "mul", da);
        check_rel(xd(dctvol__xf_div(a, b)), da / db, 4.4e-19L + REF_EPS, "div", da);
        /* sums: relative to the larger operand (cancellation is exact anyway) */
        {
            ld s = xd(dctvol__xf_add(a, b)), w = da + db, big = fabsl(da) > fabsl(db) ? fabsl(da) : fabsl(db);
            assert_true(fabsl(s - w) <= big * (4.4e-19L + REF_EPS));
        }
        check_rel(xd(dctvol__xf_sqrt(dctvol__xf_abs(a))), sqrtl(fabsl(da)), 4.4e-19L + REF_EPS, "sqrt", da);
        assert_int_equal(dctvol__xf_cmp(a, b), da < db ? -1 : da > db ? 1 : 0);
        assert_int_equal(dctvol__xf_cmp(a, a), 0);
    }
    /* rounding to integers against libm on values with fractions */
    for (i = 0; i < 20000; i++) {
        float f = rand_float(30);
        dctvol__xf x = xf_of(f);
        assert_true((ld)dctvol__xf_floor(x) == floorl(f));
        assert_true((ld)dctvol__xf_ceil(x) == ceill(f));
        assert_true((ld)dctvol__xf_round(x) == roundl(f)); /* half away from zero */
    }
    assert_int_equal(dctvol__xf_round(xf_of(2.5f)), 3);
    assert_int_equal(dctvol__xf_round(xf_of(-2.5f)), -3);
    assert_int_equal(dctvol__xf_floor(xf_of(-1e-30f)), -1);
    assert_int_equal(dctvol__xf_ceil(xf_of(1e-30f)), 1);
    assert_true(dctvol__xf_floor(xf_of(1e30f)) == INT64_MAX);
    assert_true(dctvol__xf_floor(dctvol__xf_i(INT64_MIN + 1)) == INT64_MIN + 1);
}

static void test_sincos(void **state)
{
    const ld pi = 3.14159265358979323846264338327950288L;
    ld worst = 0;
    unsigned i;
    int k;
    (void)state;
    /* exact at multiples of 90 degrees, any number of turns */
    for (k = -12; k <= 12; k++) {
        dctvol__xf s, c;
        float deg = (float)(90 * k) + 360.0f * 1000.0f * (float)k;
        static const int sv[4] = {0, 1, 0, -1}, cv[4] = {1, 0, -1, 0};
        int q = ((k % 4) + 4) % 4;
        dctvol__xf_sincos_deg(xf_of(deg), &s, &c);
        assert_true(xd(s) == sv[q]);
        assert_true(xd(c) == cv[q]);
    }
    for (i = 0; i < 20000; i++) {
        float deg = i < 10000 ? rand_float(9) : rand_float(60); /* up to about 1e18 degrees */
        ld r = fmodl((ld)deg, 360.0L) * (pi / 180);        /* fmod is exact */
        dctvol__xf s, c;
        ld es, ec;
        dctvol__xf_sincos_deg(xf_of(deg), &s, &c);
        es = fabsl(xd(s) - sinl(r));
        ec = fabsl(xd(c) - cosl(r));
        worst = es > worst ? es : worst;
        worst = ec > worst ? ec : worst;
    }
    print_message("sin/cos of degrees: worst absolute error vs libm %.3Lg (bound 2^-59 = 1.7e-18 + libm's)\n", worst);
    assert_true(worst <= 1.8e-18L + 8 * REF_EPS);
}

static void test_log_exp_pow(void **state)
{
    ld wl = 0, we = 0, wp = 0;
    unsigned i;
    (void)state;
    assert_true(xd(dctvol__xf_log2(dctvol__xf_i(1))) == 0);
    assert_true(xd(dctvol__xf_log2(dctvol__xf_i(1024))) == 10);
    assert_true(xd(dctvol__xf_exp2(dctvol__xf_i(-7))) == 1.0L / 128);
    assert_true(xd(dctvol__xf_pow(dctvol__xf_i(0), dctvol__xf_i(3))) == 0);
    assert_true(xd(dctvol__xf_pow(dctvol__xf_i(0), dctvol__xf_i(0))) == 1);
    for (i = 0; i < 20000; i++) {
        float x = fabsf(rand_float(60)), t = rand_float(6), s = fabsf(rand_float(5));
        float b = (float)(next64() % 1025) / 1024.0f;
        ld e;
        e = fabsl(xd(dctvol__xf_log2(xf_of(x))) - log2l(x));
        wl = e > wl ? e : wl;
        e = fabsl(xd(dctvol__xf_exp2(xf_of(t))) / exp2l(t) - 1);
        we = e > we ? e : we;
        if (b > 0) {
            ld want = powl(b, s);
            e = fabsl(xd(dctvol__xf_pow(xf_of(b), xf_of(s))) - want) / (want > LDBL_MIN ? want : LDBL_MIN);
            if (want > 1e-300L)
                wp = e > wp ? e : wp;
        }
    }
    print_message("log2: worst absolute error %.3Lg; 2^x (|x| < 64): worst relative %.3Lg; x^s (s < 32): worst "
                  "relative %.3Lg\n", wl, we, wp);
    assert_true(wl <= 7e-18L + 128 * REF_EPS); /* log2l's last place at |log2 x| <= 64 */
    assert_true(we <= 7e-18L + 8 * REF_EPS);
    /* x^s: 2^-57 (1 + |s log2 x|), |s log2 x| < 32 * 10 here */
    assert_true(wp <= 7e-18L * 321 + 400 * REF_EPS);
}

/* a small volume's info, as dctvol_raw_info gives it */
static void raw_info(dctvol_info *info, uint32_t nx, uint32_t ny, uint32_t nz, float s0, float s1, float s2)
{
    dctvol_raw_volume v;
    memset(&v, 0, sizeof v);
    v.src.read = (int (*)(void *, uint64_t, void *, size_t))1; /* never called */
    v.dims[0] = nx;
    v.dims[1] = ny;
    v.dims[2] = nz;
    v.type = DCTVOL_U16;
    v.spacing[0] = s0;
    v.spacing[1] = s1;
    v.spacing[2] = s2;
    assert_int_equal(dctvol_raw_info(&v, info), 0);
}

static void basic_tf(dctvol_transfer *tf, float shin)
{
    memset(tf, 0, sizeof *tf);
    tf->mode = DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 2;
    tf->alpha[0].value = 1000;
    tf->alpha[1].value = 40000.5f;
    tf->alpha[1].alpha = 0.75f;
    tf->ncolor = 1;
    tf->color[0].rgb[0] = tf->color[0].rgb[1] = tf->color[0].rgb[2] = 1;
    tf->shading = 1;
    tf->ambient = 0.2f;
    tf->diffuse = 0.7f;
    tf->specular = 0.3f;
    tf->shininess = shin;
}

/* The fixed path's tables against their formulas in double: equal, except
 * where the double value lies within 1e-9 of a rounding boundary. */
static void test_tables(void **state)
{
    static dctvol_renderer r;
    dctvol_info info;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts o;
    unsigned i, near = 0;
    float shins[3] = {0, 7.25f, 32};
    unsigned t;
    (void)state;
    raw_info(&info, 40, 30, 20, 1, 1, 1);
    memset(&cam, 0, sizeof cam);
    cam.width = cam.height = 16;
    memset(&o, 0, sizeof o);
    o.path = DCTVOL_PATH_FIXED;
    for (t = 0; t < 3; t++) {
        basic_tf(&tf, shins[t]);
        assert_int_equal(dctvol_render_init(&r, &info, &cam, &tf, &o), 0);
        for (i = 0; i <= 256; i++) {
            double l = log2(1.0 + i / 256.0) * 16777216.0 + 0.5, e = pow(2.0, i / 256.0) * 1073741824.0 + 0.5;
            if (fabs(l - floor(l) - 0.5) > 0.5 - 1e-9 || fabs(e - floor(e) - 0.5) > 0.5 - 1e-9) {
                near++;
                continue;
            }
            assert_int_equal(r.log2t[i], (uint32_t)l);
            assert_int_equal(r.exp2t[i], (uint32_t)e);
        }
        for (i = 0; i < 48; i++)
            assert_int_equal(r.rsq[i], (uint32_t)(1073741824.0 / sqrt((i + 16.5) / 64.0) + 0.5));
        assert_int_equal(r.spec_lut, 1);
        for (i = 0; i <= DCTVOL__SPEC_N; i++) {
            double v = pow((double)i / DCTVOL__SPEC_N, shins[t]) * 65536 + 0.5;
            if (fabs(v - floor(v) - 0.5) > 0.5 - 1e-9) {
                near++;
                continue;
            }
            assert_int_equal(r.spec.i[i], (uint32_t)v);
        }
        assert_int_equal(r.spec.i[DCTVOL__SPEC_N + 1], r.spec.i[DCTVOL__SPEC_N]);
        assert_int_equal(r.i_shin16, (int32_t)(shins[t] * 65536));
        assert_int_equal(r.i_amb, (int32_t)floor(0.2f * 65536.0 + 0.5));
        /* segments: start at ceil(value - vmin) */
        assert_int_equal(r.map.start[1], 0); /* the colour point at 0 */
        assert_int_equal(r.map.start[2], 1000);
        assert_int_equal(r.map.start[3], 40001);
        assert_int_equal(r.map.start[4], INT32_MAX);
    }
    print_message("tables: log2, 2^x, 1/sqrt, x^s equal to their formulas in double (%u entries at a rounding tie "
                  "left out)\n", near);
}

/* The view in double from docs/RENDER.md section 1 (rotation, scale,
 * sample grid, projection), against the integer set-up. */
static void view_double(const dctvol_info *info, const dctvol_camera *cam, double q0[3], double qx[3], double qy[3],
                        double qk[3], double fx[4])
{
    const double pi = 3.14159265358979323846;
    double az = cam->azimuth * pi / 180, el = cam->elevation * pi / 180, rl = cam->roll * pi / 180;
    double D[3], R0[3], U0[3], R[3], U[3], s[3], ext[3], diam = 0, smin, scale, dt, u0, v0, cr = 0;
    double pcx = cam->width / 2.0 + cam->pan[0] - 0.5, pcy = cam->height / 2.0 + cam->pan[1] - 0.5, x0, y0;
    double zoom = cam->zoom > 0 ? cam->zoom : 1, step = cam->step > 0 ? cam->step : 0.5;
    unsigned a;
    D[0] = -sin(az) * cos(el);
    D[1] = cos(az) * cos(el);
    D[2] = sin(el);
    R0[0] = cos(az);
    R0[1] = sin(az);
    R0[2] = 0;
    U0[0] = sin(az) * sin(el);
    U0[1] = -cos(az) * sin(el);
    U0[2] = cos(el);
    for (a = 0; a < 3; a++) {
        R[a] = cos(rl) * R0[a] + sin(rl) * U0[a];
        U[a] = -sin(rl) * R0[a] + cos(rl) * U0[a];
        s[a] = info->spacing[a];
        ext[a] = (info->dims[a] - 1) * s[a];
        diam += ext[a] * ext[a];
    }
    diam = sqrt(diam);
    smin = fmin(s[0], fmin(s[1], s[2]));
    scale = zoom * fmin(cam->width, cam->height) / diam;
    dt = step * smin;
    { /* docs/RENDER.md section 1: at least 1/16 of a step of `step` voxels along the fastest axis */
        double mfast = 0;
        for (a = 0; a < 3; a++)
            mfast = fmax(mfast, fabs(D[a]) / s[a]);
        if (mfast > 0)
            dt = fmax(dt, step / (16 * mfast));
    }
    x0 = fmin(fmax(floor(pcx + 0.5), 0), cam->width - 1);
    y0 = fmin(fmax(floor(pcy + 0.5), 0), cam->height - 1);
    u0 = (x0 - pcx) / scale;
    v0 = (pcy - y0) / scale;
    for (a = 0; a < 3; a++) {
        q0[a] = (info->dims[a] - 1) / 2.0 + (u0 * R[a] + v0 * U[a]) / s[a];
        qx[a] = R[a] / (scale * s[a]);
        qy[a] = -U[a] / (scale * s[a]);
        qk[a] = dt * D[a] / s[a];
        fx[a] = scale * s[a] * R[a];
        cr += ext[a] / 2 * R[a];
    }
    fx[3] = pcx - scale * cr;
}

static void test_view(void **state)
{
    static dctvol_renderer r;
    dctvol_info info;
    dctvol_camera cam;
    dctvol_transfer tf;
    double worst = 0;
    unsigned i, a;
    (void)state;
    basic_tf(&tf, 10);
    for (i = 0; i < 300; i++) {
        double q0[3], qx[3], qy[3], qk[3], fx[4];
        float sp[3];
        for (a = 0; a < 3; a++)
            sp[a] = i % 3 == 0 ? 1.0f : 0.25f + (float)(next64() % 1000) / 250.0f;
        raw_info(&info, 5 + (uint32_t)(next64() % 200), 1 + (uint32_t)(next64() % 200), 2 + (uint32_t)(next64() % 90),
                 sp[0], sp[1], sp[2]);
        memset(&cam, 0, sizeof cam);
        cam.width = 1 + (uint32_t)(next64() % 300);
        cam.height = 1 + (uint32_t)(next64() % 300);
        cam.azimuth = rand_float(9);
        cam.elevation = (float)(next64() % 1801) / 10.0f - 90.0f;
        cam.roll = i % 2 ? rand_float(7) : 0.0f;
        cam.zoom = i % 4 ? 0.5f + (float)(next64() % 100) / 25.0f : 0.0f;
        cam.pan[0] = (float)(next64() % 41) - 20.5f;
        cam.step = i % 5 ? 0.25f + (float)(next64() % 16) / 8.0f : 0.0f;
        assert_int_equal(dctvol_render_init(&r, &info, &cam, &tf, NULL), 0);
        view_double(&info, &cam, q0, qx, qy, qk, fx);
        for (a = 0; a < 3; a++) {
            /* Q32 positions to 1e-9 of a voxel over the whole image (the double
             * reference itself is good to about 1e-13) */
            double e0 = fabs(((double)r.v.q0[a] + r.v.q0l[a] / 65536.0) / 4294967296.0 - q0[a]);
            double e1 = fabs(((double)r.v.qx[a] + r.v.qxl[a] / 65536.0) / 4294967296.0 - qx[a]) * cam.width;
            double e2 = fabs(((double)r.v.qy[a] + r.v.qyl[a] / 65536.0) / 4294967296.0 - qy[a]) * cam.height;
            double e3 = fabs((double)r.v.qk[a] / 4294967296.0 - qk[a]) * r.v.kmax;
            double e4 = fabs((double)r.v.fx[a] / 65536.0 - fx[a]);
            double e = fmax(fmax(e0, e1), e2);
            worst = e > worst ? e : worst;
            /* qk and fx are rounded to Q32 and Q16: half a unit, plus double's noise */
            assert_true(e3 <= r.v.kmax * (0.5 + 1e-3) / 4294967296.0 + 1e-10);
            assert_true(e4 <= 0.5 / 65536 + 1e-9);
        }
        assert_true(fabs((double)r.v.fx[3] / 65536.0 - fx[3]) < 1e-4);
    }
    print_message("integer view vs double: worst error of q0, qx W, qy H %.3g voxels\n", worst);
    assert_true(worst < 1e-10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_numbers),
        cmocka_unit_test(test_sincos),
        cmocka_unit_test(test_log_exp_pow),
        cmocka_unit_test(test_tables),
        cmocka_unit_test(test_view),
    };
    REF_EPS = ref_eps();
    return cmocka_run_group_tests(tests, NULL, NULL);
}
