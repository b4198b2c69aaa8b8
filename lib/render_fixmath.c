/*
 * render_fixmath.c - integer-only arithmetic for the fixed path's set-up
 * (docs/RENDER.md section 7, docs/EMBEDDED.md): a small binary "extended"
 * number m 2^e with a 62-bit integer mantissa, and sin/cos of degrees,
 * log2, 2^x and x^s on it. No floating-point operation anywhere, not even a
 * conversion: a float of the public API is read as its IEEE-754 binary32
 * bit pattern (memcpy). So the fixed path's constants are the same bits on
 * every host and compiler, and the set-up builds for processors without an
 * FPU with no floating-point helper routine (-mfloat-abi=soft).
 *
 * Numbers: m = 0 (e = 0), or 2^61 <= |m| < 2^62. Every operation rounds
 * its exact result to 62 bits: relative error below 2^-61 (4.3e-19) for
 * add, sub, mul, div; sqrt below 2^-60 after three Newton steps from a
 * 32-bit integer square root. Conversions to integers round as stated at
 * each one and saturate at +-(2^63 - 1) (callers check ranges first).
 *
 * Functions (error bounds against the exact value; tests/test_render_fx.c
 * checks them against libm's doubles, which are the limit of that test):
 *  - sin, cos of degrees: exact reduction modulo 360 of the float's exact
 *    value (so sin 180 = 0, cos 90 = 0 exactly), to an octant, Taylor
 *    series to degree 23 in Q62 (pi/180 in Q66): absolute error below
 *    2^-59 (1.7e-18);
 *  - log2 x: exponent plus the fraction bits of the mantissa by repeated
 *    squaring (60 bits): absolute error below 2^-60, plus the rounding of
 *    the sum to 62 bits (2^-57 for |log2 x| < 32);
 *  - 2^t: 2^floor(t) times the Taylor series of e^(f ln 2), 0 <= f < 1, to
 *    degree 20 in Q62 (divisions as products with 2^64 / k): relative
 *    error below 2^-57, for |t| < 2^20;
 *  - x^s = 2^(s log2 x): relative error below 2^-57 (1 + |s log2 x|) + the
 *    rounding of the product, for x > 0 (0^s = 0 for s > 0, 1 for s = 0).
 */
#include <string.h>

#include "internal.h"
#include "render_internal.h"

#define TOP ((uint64_t)1 << 62)
#define HALFTOP ((uint64_t)1 << 61)

/* 64 x 64 -> 128-bit unsigned product. */
static void mul128(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    const uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
    *lo = (mid << 32) | (p00 & 0xffffffffu);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/* (a b) / 2^s rounded to nearest, for s in 1..63 and a result below 2^64. */
static uint64_t mulshr(uint64_t a, uint64_t b, unsigned s)
{
    uint64_t hi, lo, q;
    mul128(a, b, &hi, &lo);
    q = (hi << (64 - s)) | (lo >> s);
    return q + ((lo >> (s - 1)) & 1u);
}

static dctvol__xf norm(uint64_t mag, int neg, int32_t e)
{
    dctvol__xf r;
    if (mag == 0) {
        r.m = 0;
        r.e = 0;
        return r;
    }
    while (mag >= TOP) {
        /* one bit at a time, rounding to nearest (ties up) */
        mag = (mag >> 1) + (mag & 1u);
        e++;
    }
    while (mag < HALFTOP) {
        mag <<= 1;
        e--;
    }
    r.m = neg ? -(int64_t)mag : (int64_t)mag;
    r.e = e;
    return r;
}

static uint64_t mag_of(dctvol__xf a)
{
    return a.m < 0 ? (uint64_t)(-a.m) : (uint64_t)a.m;
}

int dctvol__xf_f32(float f, dctvol__xf *out)
{
    uint32_t u, ex, fr;
    memcpy(&u, &f, sizeof u);
    ex = (u >> 23) & 255u;
    fr = u & 0x7fffffu;
    if (ex == 255)
        return -1; /* infinity or NaN */
    if (ex == 0)
        *out = norm(fr, (int)(u >> 31), -149);
    else
        *out = norm(fr | 0x800000u, (int)(u >> 31), (int32_t)ex - 150);
    return 0;
}

dctvol__xf dctvol__xf_i(int64_t v)
{
    return norm(v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v, v < 0, 0);
}

dctvol__xf dctvol__xf_q(int64_t v, int frac)
{
    dctvol__xf r = dctvol__xf_i(v);
    if (r.m)
        r.e -= frac;
    return r;
}

dctvol__xf dctvol__xf_ldexp(dctvol__xf a, int k)
{
    if (a.m)
        a.e += k;
    return a;
}

dctvol__xf dctvol__xf_neg(dctvol__xf a)
{
    a.m = -a.m;
    return a;
}

dctvol__xf dctvol__xf_abs(dctvol__xf a)
{
    a.m = a.m < 0 ? -a.m : a.m;
    return a;
}

int dctvol__xf_sign(dctvol__xf a)
{
    return a.m > 0 ? 1 : a.m < 0 ? -1 : 0;
}

int dctvol__xf_cmp(dctvol__xf a, dctvol__xf b)
{
    int sa = dctvol__xf_sign(a), sb = dctvol__xf_sign(b), c;
    if (sa != sb)
        return sa < sb ? -1 : 1;
    if (sa == 0)
        return 0;
    if (a.e != b.e)
        c = a.e < b.e ? -1 : 1;
    else
        c = mag_of(a) < mag_of(b) ? -1 : mag_of(a) > mag_of(b) ? 1 : 0;
    return sa > 0 ? c : -c;
}

dctvol__xf dctvol__xf_add(dctvol__xf a, dctvol__xf b)
{
    uint64_t bm;
    int64_t s;
    uint32_t d;
    if (b.m == 0)
        return a;
    if (a.m == 0)
        return b;
    if (a.e < b.e) {
        dctvol__xf t = a;
        a = b;
        b = t;
    }
    d = (uint32_t)(a.e - b.e);
    bm = mag_of(b);
    bm = d >= 63 ? 0 : d == 0 ? bm : (bm >> d) + ((bm >> (d - 1)) & 1u);
    s = a.m + (b.m < 0 ? -(int64_t)bm : (int64_t)bm); /* |s| < 2^63 */
    return norm(s < 0 ? (uint64_t)(-s) : (uint64_t)s, s < 0, a.e);
}

dctvol__xf dctvol__xf_sub(dctvol__xf a, dctvol__xf b)
{
    return dctvol__xf_add(a, dctvol__xf_neg(b));
}

dctvol__xf dctvol__xf_mul(dctvol__xf a, dctvol__xf b)
{
    if (a.m == 0 || b.m == 0)
        return dctvol__xf_i(0);
    /* the product is below 2^124: its top bits from >> 60 */
    return norm(mulshr(mag_of(a), mag_of(b), 60), (a.m < 0) != (b.m < 0), a.e + b.e + 60);
}

dctvol__xf dctvol__xf_div(dctvol__xf a, dctvol__xf b)
{
    uint64_t x, y, q = 0;
    unsigned i;
    if (a.m == 0 || b.m == 0)
        return dctvol__xf_i(0); /* x / 0 is not asked for; 0 keeps it defined */
    x = mag_of(a);
    y = mag_of(b);
    for (i = 0; i < 63; i++) { /* q = floor(x / y 2^62), x < 2y throughout */
        q <<= 1;
        if (x >= y) {
            x -= y;
            q |= 1;
        }
        x <<= 1;
    }
    q += x >= y; /* round to nearest */
    return norm(q, (a.m < 0) != (b.m < 0), a.e - b.e - 62);
}

dctvol__xf dctvol__xf_sqrt(dctvol__xf a)
{
    uint64_t m;
    int32_t e;
    dctvol__xf g;
    unsigned i;
    if (a.m <= 0)
        return dctvol__xf_i(0);
    m = (uint64_t)a.m;
    e = a.e;
    if (e & 1) {
        m <<= 1;
        e--;
    }
    g = norm(dctvol__isqrt64(m), 0, e / 2);
    for (i = 0; i < 3; i++)
        g = dctvol__xf_ldexp(dctvol__xf_add(g, dctvol__xf_div(a, g)), -1);
    return g;
}

/* floor (mode 0), ceil (1) or round half away from zero (2) to int64 */
static int64_t to_int(dctvol__xf a, int mode)
{
    const int neg = a.m < 0;
    uint64_t mag = mag_of(a), q, rem;
    uint32_t s;
    if (a.m == 0)
        return 0;
    if (a.e >= 2)
        return neg ? -INT64_MAX : INT64_MAX;
    if (a.e >= 0)
        return neg ? -(int64_t)(mag << a.e) : (int64_t)(mag << a.e);
    s = (uint32_t)(-a.e);
    if (mode == 2) {
        q = s > 63 ? 0 : (mag + ((uint64_t)1 << (s - 1))) >> s;
        return neg ? -(int64_t)q : (int64_t)q;
    }
    q = s > 63 ? 0 : mag >> s;
    rem = s > 63 ? mag : mag & (((uint64_t)1 << s) - 1);
    if (rem && (mode == 1) != neg)
        q++;
    return neg ? -(int64_t)q : (int64_t)q;
}

int64_t dctvol__xf_floor(dctvol__xf a)
{
    return to_int(a, 0);
}

int64_t dctvol__xf_ceil(dctvol__xf a)
{
    return to_int(a, 1);
}

int64_t dctvol__xf_round(dctvol__xf a)
{
    return to_int(a, 2);
}

/* ---- functions ----------------------------------------------------------- */

#define PI_180_Q66 UINT64_C(1287825681435932950) /* pi / 180 = 0.0174532925199432958, Q66 */
#define PI_2_Q62 UINT64_C(7244019458077122842)    /* pi / 2 = 1.57079632679489662 */
#define PI_4_Q62 UINT64_C(3622009729038561421)    /* pi / 4 = 0.785398163397448310 */
#define LN2_Q62 UINT64_C(3196577161300663915)     /* ln 2 = 0.693147180559945309 */

/* sin and cos of x (Q62, 0 <= x <= pi/4): Taylor series, Horner form. */
static void sincos_q62(uint64_t x, uint64_t *s, uint64_t *c)
{
    const uint64_t x2 = mulshr(x, x, 62);
    uint64_t ps = TOP, pc = TOP;
    int n;
    /* sin x = x (1 - x^2/(2 3) (1 - x^2/(4 5) (...))), terms to x^23 */
    for (n = 22; n >= 2; n -= 2)
        ps = TOP - mulshr(x2, ps, 62) / ((uint64_t)n * (uint64_t)(n + 1));
    /* cos x = 1 - x^2/(1 2) (1 - x^2/(3 4) (...)), terms to x^24 */
    for (n = 23; n >= 1; n -= 2)
        pc = TOP - mulshr(x2, pc, 62) / ((uint64_t)n * (uint64_t)(n + 1));
    *s = mulshr(x, ps, 62);
    *c = pc;
}

void dctvol__xf_sincos_deg(dctvol__xf deg, dctvol__xf *sn, dctvol__xf *cs)
{
    const int neg = deg.m < 0;
    uint64_t mag = mag_of(deg), frac = 0, x, s, c, r56;
    uint32_t ip = 0, quad, sh;
    int swap = 0, ns, nc;
    if (deg.m != 0 && deg.e >= 0) {
        uint32_t p = 1, i;
        for (i = 0; i < (uint32_t)deg.e && i < 4096; i++)
            p = p * 2 % 360;
        ip = (uint32_t)(mag % 360 * p % 360);
    } else if (deg.m != 0) {
        sh = (uint32_t)(-deg.e);
        if (sh <= 62) {
            ip = (uint32_t)((mag >> sh) % 360);
            frac = (mag & (((uint64_t)1 << sh) - 1)) << (62 - sh);
        } else {
            frac = sh - 62 < 64 ? mag >> (sh - 62) : 0;
        }
    }
    if (neg) { /* 360 - angle */
        if (frac) {
            ip = 359 - ip;
            frac = TOP - frac;
        } else {
            ip = (360 - ip) % 360;
        }
    }
    quad = ip / 90;
    r56 = ((uint64_t)(ip % 90) << 56) + (frac >> 6); /* degrees in the quadrant, Q56 */
    x = mulshr(r56, PI_180_Q66, 60);                 /* radians, Q62 */
    x = x > PI_2_Q62 ? PI_2_Q62 : x; /* r56 just below 90 degrees may round up */
    if (x > PI_4_Q62) {
        x = PI_2_Q62 - x;
        swap = 1;
    }
    sincos_q62(x, &s, &c);
    if (swap) {
        uint64_t t = s;
        s = c;
        c = t;
    }
    /* quadrant q: sin(90q + r), cos(90q + r) from sin r = s, cos r = c */
    ns = nc = 0;
    if (quad == 1 || quad == 3) {
        uint64_t t = s;
        s = c;
        c = t;
    }
    if (quad == 1)
        nc = 1;
    else if (quad == 2)
        ns = nc = 1;
    else if (quad == 3)
        ns = 1;
    *sn = norm(s, ns, -62);
    *cs = norm(c, nc, -62);
}

dctvol__xf dctvol__xf_log2(dctvol__xf a)
{
    uint64_t y, f = 0;
    unsigned i;
    if (a.m <= 0)
        return dctvol__xf_i(0); /* not asked for */
    y = (uint64_t)a.m << 1;      /* the mantissa in [1, 2), Q62 */
    for (i = 0; i < 60; i++) {
        y = mulshr(y, y, 62);
        f <<= 1;
        if (y >= ((uint64_t)2 << 62)) {
            y = (y >> 1) + (y & 1u);
            f |= 1;
        }
    }
    return dctvol__xf_add(dctvol__xf_i((int64_t)a.e + 61), dctvol__xf_q((int64_t)f, 60));
}

/* round(2^64 / k) for k = 2..20: the Taylor series' divisions as products
 * (a 64-bit division is a slow library call on a 32-bit core) */
static const uint64_t inv_k[21] = {
    0, 0,
    UINT64_C(9223372036854775808), /* 2^64 / 2 */
    UINT64_C(6148914691236517205), /* 2^64 / 3 */
    UINT64_C(4611686018427387904), /* 2^64 / 4 */
    UINT64_C(3689348814741910323), /* 2^64 / 5 */
    UINT64_C(3074457345618258603), /* 2^64 / 6 */
    UINT64_C(2635249153387078802), /* 2^64 / 7 */
    UINT64_C(2305843009213693952), /* 2^64 / 8 */
    UINT64_C(2049638230412172402), /* 2^64 / 9 */
    UINT64_C(1844674407370955162), /* 2^64 / 10 */
    UINT64_C(1676976733973595601), /* 2^64 / 11 */
    UINT64_C(1537228672809129301), /* 2^64 / 12 */
    UINT64_C(1418980313362273201), /* 2^64 / 13 */
    UINT64_C(1317624576693539401), /* 2^64 / 14 */
    UINT64_C(1229782938247303441), /* 2^64 / 15 */
    UINT64_C(1152921504606846976), /* 2^64 / 16 */
    UINT64_C(1085102592571150095), /* 2^64 / 17 */
    UINT64_C(1024819115206086201), /* 2^64 / 18 */
    UINT64_C(970881267037344822), /* 2^64 / 19 */
    UINT64_C(922337203685477581), /* 2^64 / 20 */
};

dctvol__xf dctvol__xf_exp2(dctvol__xf t)
{
    int64_t n = dctvol__xf_floor(t), fq;
    uint64_t z, p = TOP;
    unsigned k;
    if (n > (1 << 20))
        n = 1 << 20;
    if (n < -(1 << 20))
        return dctvol__xf_i(0);
    fq = dctvol__xf_floor(dctvol__xf_ldexp(dctvol__xf_sub(t, dctvol__xf_i(n)), 62));
    fq = fq < 0 ? 0 : fq >= (int64_t)TOP ? (int64_t)TOP - 1 : fq;
    z = mulshr((uint64_t)fq, LN2_Q62, 62); /* f ln 2 in [0, ln 2), Q62 */
    /* e^z = 1 + z (1 + z/2 (1 + z/3 (...))); z^21 / 21! < 2^-75 for z < ln 2 */
    for (k = 20; k >= 1; k--) {
        const uint64_t zp = mulshr(z, p, 62);
        uint64_t hi, lo;
        mul128(zp, inv_k[k], &hi, &lo);
        p = TOP + (k == 1 ? zp : hi + (lo >> 63));
    }
    return norm(p, 0, (int32_t)n - 62);
}

dctvol__xf dctvol__xf_pow(dctvol__xf x, dctvol__xf s)
{
    if (s.m == 0)
        return dctvol__xf_i(1);
    if (x.m <= 0)
        return dctvol__xf_i(0);
    return dctvol__xf_exp2(dctvol__xf_mul(s, dctvol__xf_log2(x)));
}
