/*
 * render_classify.c - transfer function checks and the constants of
 * classification and shading (docs/RENDER.md section 3; Levoy 1988, Yeo and
 * Liu eq. 1), computed once per frame with the integer-only numbers of
 * render_fixmath.c (the same bits on every host); the float path's own
 * constants are those numbers converted to float (pow in double for its
 * specular table), compiled out with DCTVOL_NO_FLOAT.
 *
 * The opacity and colour maps are merged into one map of 4 channels over the
 * union of their points, split into segments over integer voxel values
 * u = value - vmin: segment 0 below the first point, segment j between
 * points j-1 and j, segment n above the last; u belongs to the last segment
 * whose first value ceil(x - vmin) is <= u. Each segment holds the float form
 * (y = fy + (u - fx) fs) and the fixed form (Q40: y = iy + (u - start) is) of
 * the same lines. A bucket table over u >> bshift gives the segment of a
 * bucket's first value, so that a look-up is one load and rarely a step.
 *
 * Zero intervals: the integer values where the opacity map is exactly 0
 * (flat zero segments, zero points, zero ends). Both paths compute exactly
 * 0 there: a flat zero segment has y = 0 and slope 0; a zero point x is a
 * segment's first value, where the line starts at y = 0 with u - fx = 0. The
 * exact skipping tests (docs/RENDER.md section 5) ask whether a range of
 * values lies inside one interval; when it does, every voxel in it
 * classifies to alpha 0 in either path, so skipping changes no bit.
 */
#include <string.h>

#include "render_internal.h"
#if !DCTVOL_NO_FLOAT
#include <math.h>
#endif

typedef dctvol__xf X;

#define XI dctvol__xf_i
#define XQ dctvol__xf_q
#define ADD dctvol__xf_add
#define SUB dctvol__xf_sub
#define MUL dctvol__xf_mul
#define DIV dctvol__xf_div
#define CMP dctvol__xf_cmp
#define LDX dctvol__xf_ldexp
#define SGN dctvol__xf_sign

#if !DCTVOL_NO_FLOAT
static double to_d(X a)
{
    return ldexp((double)a.m, a.e);
}
#endif

static int32_t clamp32(int64_t x, int32_t lo, int32_t hi)
{
    return x <= lo ? lo : x >= hi ? hi : (int32_t)x;
}

static X clampx(X x, X lim)
{
    if (CMP(x, lim) > 0)
        return lim;
    if (CMP(x, dctvol__xf_neg(lim)) < 0)
        return dctvol__xf_neg(lim);
    return x;
}

/* A piecewise-linear map of n points at v, constant beyond the ends. */
static X pl_eval(unsigned n, const X *x, const X *y, X v)
{
    unsigned j;
    if (CMP(v, x[0]) <= 0)
        return y[0];
    for (j = 1; j < n; j++)
        if (CMP(v, x[j]) <= 0)
            return CMP(v, x[j]) == 0 ? y[j]
                                     : ADD(y[j - 1], MUL(SUB(v, x[j - 1]), DIV(SUB(y[j], y[j - 1]), SUB(x[j], x[j - 1]))));
    return y[n - 1];
}

/* The opacity and colour maps as one map of 4 channels over the union of
 * their points: linear in every channel between consecutive points. */
static void map_build(dctvol__map *m, unsigned na, const X *ax, const X *ay, unsigned nc, const X *cx, X (*cy)[3],
                      int32_t vmin, int32_t vrange)
{
    const X big = MUL(XI(1000000000000000), XI(1000000000000000)); /* 1e30 */
    const X lim22 = XQ(1, -22), lim41 = XQ(1, -41), xvmin = XI(vmin);
    X x[2 * DCTVOL_TF_MAX], y[2 * DCTVOL_TF_MAX][4];
    unsigned n = 0, i = 0, k = 0, j, c, b;
    if (na < 1 || nc < 1)
        return; /* not reached: dctvol__tf_init checked both (said for the analyzers) */
    while (i < na || k < nc) {
        X v = k >= nc || (i < na && CMP(ax[i], cx[k]) <= 0) ? ax[i] : cx[k];
        if (i < na && CMP(ax[i], v) == 0)
            i++;
        if (k < nc && CMP(cx[k], v) == 0)
            k++;
        x[n++] = v;
    }
    for (j = 0; j < n; j++) {
        X cc[DCTVOL_TF_MAX];
        y[j][0] = pl_eval(na, ax, ay, x[j]);
        for (c = 0; c < 3; c++) {
            for (k = 0; k < nc; k++)
                cc[k] = cy[k][c];
            y[j][1 + c] = pl_eval(nc, cx, cc, x[j]);
        }
    }
    m->nseg = n + 1;
    m->start[0] = 0;
    for (j = 1; j <= n; j++)
        m->start[j] = clamp32(dctvol__xf_ceil(SUB(x[j - 1], xvmin)), 0, vrange + 1);
    m->start[n + 1] = INT32_MAX;
    for (j = 0; j <= n; j++) {
        int flat = j == 0 || j == n;
        unsigned p = j == 0 ? 0 : j - 1;
#if !DCTVOL_NO_FLOAT
        m->fx[j] = flat ? 0.0f : (float)to_d(SUB(x[p], xvmin));
#endif
        for (c = 0; c < 4; c++) {
            X slope = XI(0), y0;
            if (!flat)
                slope = clampx(DIV(SUB(y[j][c], y[p][c]), SUB(x[j], x[p])), big);
#if !DCTVOL_NO_FLOAT
            m->fy[j][c] = (float)to_d(y[p][c]);
            m->fs[j][c] = (float)to_d(slope);
#endif
            /* the fixed line at its first integer value */
            y0 = flat ? y[p][c] : ADD(y[p][c], MUL(SUB(XI(m->start[j]), SUB(x[p], xvmin)), slope));
            if (!flat && SGN(y[p][c]) == 0 && SGN(y[j][c]) == 0)
                y0 = XI(0);
            /* a segment with no integer value in it is never evaluated, and
             * its y0 may be anything: kept where y0 * 2^40 fits int64 */
            m->iy[j][c] = dctvol__xf_round(LDX(clampx(y0, lim22), 40));
            m->is[j][c] = dctvol__xf_round(clampx(LDX(slope, 40), lim41));
        }
        m->zero[j] = (uint8_t)(SGN(y[p][0]) == 0 && (flat || SGN(y[j][0]) == 0));
    }
    m->bshift = 0;
    while ((vrange >> m->bshift) >= DCTVOL__BUCKETS)
        m->bshift++;
    for (b = 0, j = 0; b < DCTVOL__BUCKETS; b++) {
        int32_t u = (int32_t)b << m->bshift;
        while (u >= m->start[j + 1])
            j++;
        m->bucket[b] = (uint8_t)j;
    }
}

/* Integer zero intervals of the opacity map. */
static void zero_build(dctvol_renderer *r, unsigned n, const X *x, const X *y, int32_t vrange)
{
    const X xvmin = XI(r->vmin);
    unsigned j;
    r->nzero = 0;
    /* real intervals, in increasing order of their start */
    for (j = 0; j < n; j++) {
        int64_t a, b;
        int32_t ia, ib;
        if (SGN(y[j]) != 0)
            continue;
        a = j == 0 ? 0 : dctvol__xf_ceil(SUB(x[j], xvmin));
        b = j + 1 == n ? vrange : dctvol__xf_floor(SUB(SGN(y[j + 1]) == 0 ? x[j + 1] : x[j], xvmin));
        if (a < 0)
            a = 0;
        if (b > vrange)
            b = vrange;
        if (a > b)
            continue;
        ia = (int32_t)a;
        ib = (int32_t)b;
        if (r->nzero > 0 && ia <= r->zhi[r->nzero - 1] + 1) {
            if (ib > r->zhi[r->nzero - 1])
                r->zhi[r->nzero - 1] = ib;
        } else {
            r->zlo[r->nzero] = ia;
            r->zhi[r->nzero] = ib;
            r->nzero++;
        }
    }
}

int dctvol__zero_range(const dctvol_renderer *r, int32_t lo, int32_t hi)
{
    return dctvol__zero_u(r, lo - r->vmin, hi - r->vmin);
}

/* f as a number in [lo, hi]; 0 if it is not (NaN and infinities are not) */
static int get_in(float f, X lo, X hi, X *out)
{
    return dctvol__xf_f32(f, out) == 0 && CMP(*out, lo) >= 0 && CMP(*out, hi) <= 0;
}

static void normalize(X v[3])
{
    const X n = dctvol__xf_sqrt(ADD(ADD(MUL(v[0], v[0]), MUL(v[1], v[1])), MUL(v[2], v[2])));
    const int ok = CMP(n, DIV(XI(1), XI(1000000000000))) > 0; /* 1e-12 */
    unsigned a;
    for (a = 0; a < 3; a++)
        v[a] = ok ? DIV(v[a], n) : XI(0);
}

int dctvol__tf_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_transfer *tf, const X rot[9], X step)
{
    const X zero = XI(0), one = XI(1), eps = XQ(1, 16), tbig = XQ(1, -24), smax = XI(16384), lim = XI(4000000000000000000);
    X ax[DCTVOL_TF_MAX], ay1[DCTVOL_TF_MAX], cx[DCTVOL_TF_MAX], cy[DCTVOL_TF_MAX][3];
    X gfull, smin, e, amb, kd, ks, shin, mw[2], sp[3];
    const int32_t vrange = r->vmax - r->vmin;
    unsigned j, c, a, nl;

    if (tf->mode != DCTVOL_MODE_COMPOSITE && tf->mode != DCTVOL_MODE_MIP)
        return DCTVOL_E_TF;
    if (tf->nalpha < 1 || tf->nalpha > DCTVOL_TF_MAX || tf->ncolor < 1 || tf->ncolor > DCTVOL_TF_MAX)
        return DCTVOL_E_TF;
    for (j = 0; j < tf->nalpha; j++) {
        if (dctvol__xf_f32(tf->alpha[j].value, &ax[j]) || !get_in(tf->alpha[j].alpha, zero, one, &ay1[j]) ||
            (j > 0 && CMP(ax[j], ax[j - 1]) <= 0))
            return DCTVOL_E_TF;
    }
    for (j = 0; j < tf->ncolor; j++) {
        if (dctvol__xf_f32(tf->color[j].value, &cx[j]) || (j > 0 && CMP(cx[j], cx[j - 1]) <= 0))
            return DCTVOL_E_TF;
        for (c = 0; c < 3; c++)
            if (!get_in(tf->color[j].rgb[c], zero, one, &cy[j][c]))
                return DCTVOL_E_TF;
    }
    /* the ranges both paths represent (RENDER.md): the fixed path holds the
     * shading terms in Q16 int32, gradient_full's reciprocal and the MIP
     * window's in float and Q24 */
    if (dctvol__xf_f32(tf->gradient_full, &gfull) || !(SGN(gfull) == 0 || (CMP(gfull, eps) >= 0 && CMP(gfull, tbig) <= 0)) ||
        !get_in(tf->ambient, dctvol__xf_neg(smax), smax, &amb) || !get_in(tf->diffuse, dctvol__xf_neg(smax), smax, &kd) ||
        !get_in(tf->specular, dctvol__xf_neg(smax), smax, &ks) || !get_in(tf->shininess, zero, smax, &shin) ||
        tf->nlights > DCTVOL_MAX_LIGHTS || !get_in(tf->mip_window[0], dctvol__xf_neg(tbig), tbig, &mw[0]) ||
        !get_in(tf->mip_window[1], dctvol__xf_neg(tbig), tbig, &mw[1]))
        return DCTVOL_E_TF;
    if ((SGN(mw[0]) != 0 || SGN(mw[1]) != 0) && CMP(SUB(mw[1], mw[0]), eps) < 0)
        return DCTVOL_E_TF;
    nl = tf->nlights ? tf->nlights : 1;
    for (j = 0; j < tf->nlights; j++) {
        X l;
        int nonzero = 0;
        for (a = 0; a < 3; a++) {
            if (dctvol__xf_f32(tf->light[j][a], &l))
                return DCTVOL_E_TF;
            nonzero |= SGN(l) != 0;
        }
        if (!nonzero)
            return DCTVOL_E_TF;
    }

    r->mode = tf->mode;
    r->gw = tf->gradient_weight != 0;
    r->shade = tf->shading != 0;
    r->two_sided = tf->two_sided != 0;
    r->nlights = nl;
    map_build(&r->map, tf->nalpha, ax, ay1, tf->ncolor, cx, cy, r->vmin, vrange);
    zero_build(r, tf->nalpha, ax, ay1, vrange);

    /* gradient constants (spacings checked by render_init) */
    for (a = 0; a < 3; a++)
        if (dctvol__xf_f32(info->spacing[a], &sp[a]))
            return DCTVOL_E_ARG;
    smin = sp[0];
    for (a = 1; a < 3; a++)
        if (CMP(sp[a], smin) < 0)
            smin = sp[a];
    for (a = 0; a < 3; a++) {
        unsigned l;
        /* at level l the neighbours of a central difference are 2^l voxels
         * apart: the weights of each level (dctvol__mb_setup takes its
         * macro-block's) */
        for (l = 0; l < DCTVOL_LOD_LEVELS; l++) {
#if !DCTVOL_NO_FLOAT
            r->f_grad_l[l][a] = (float)(1.0 / ((double)info->spacing[a] * (double)(1u << l)));
#endif
            r->i_grad_l[l][a] = (int32_t)dctvol__xf_round(DIV(MUL(XI(16384 >> l), smin), sp[a]));
        }
#if !DCTVOL_NO_FLOAT
        r->f_grad[a] = r->f_grad_l[0][a];
#endif
        r->i_grad[a] = r->i_grad_l[0][a];
    }
    /* a constant volume (vrange 0) has no gradient: any G will do but 0 */
    if (SGN(gfull) == 0)
        gfull = vrange > 0 ? XQ(vrange, 3) : one;
    e = MUL(MUL(XI(32768), smin), gfull);
    r->i_efull = CMP(e, lim) >= 0 ? (uint64_t)4000000000000000000 : CMP(e, one) < 0 ? 1 : (uint64_t)dctvol__xf_ceil(e);
    {
        X w = DIV(XQ(1, -48), e);
        r->i_wrecip = CMP(w, lim) >= 0 ? (uint64_t)4000000000000000000 : (uint64_t)dctvol__xf_floor(w);
    }
    r->i_ex16 = (int32_t)dctvol__xf_round(LDX(step, 16));
    r->i_amb = clamp32(dctvol__xf_round(LDX(amb, 16)), -(1 << 30), 1 << 30);
    r->i_kd = clamp32(dctvol__xf_round(LDX(kd, 16)), -(1 << 30), 1 << 30);
    r->i_ks = clamp32(dctvol__xf_round(LDX(ks, 16)), -(1 << 30), 1 << 30);
    r->i_shin16 = clamp32(dctvol__xf_round(LDX(shin, 16)), 0, INT32_MAX);
#if !DCTVOL_NO_FLOAT
    r->f_gfull_inv = (float)(1.0 / to_d(gfull));
    r->f_ex = (float)to_d(step);
    r->f_amb = tf->ambient;
    r->f_kd = tf->diffuse;
    r->f_ks = tf->specular;
    r->f_shin = tf->shininess;
#endif
    /* x^shininess by linear interpolation in a table of 1025 values: the error
     * is below s (s - 1) / (8 N^2) = 1.2e-4 for s <= 32; beyond, log and exp */
    r->spec_lut = CMP(shin, XI(32)) <= 0;
    if (r->spec_lut) {
        for (j = 0; j <= DCTVOL__SPEC_N + 1; j++) {
            const unsigned i = j <= DCTVOL__SPEC_N ? j : DCTVOL__SPEC_N;
#if !DCTVOL_NO_FLOAT
            if (r->path != DCTVOL_PATH_FIXED) {
                r->spec.f[j] = (float)pow((double)i / DCTVOL__SPEC_N, tf->shininess);
                continue;
            }
#endif
            {
                X v = dctvol__xf_pow(XQ(i, 10), shin); /* DCTVOL__SPEC_N = 2^10 */
                r->spec.i[j] = (uint32_t)dctvol__xf_floor(ADD(LDX(v, 16), XQ(1, 1)));
            }
        }
    }

    /* lights: view space to world, half vectors with the view direction */
    for (j = 0; j < nl; j++) {
        X l[3], w[3], h[3];
        l[0] = l[1] = zero;
        l[2] = one;
        if (tf->nlights)
            for (a = 0; a < 3; a++)
                (void)dctvol__xf_f32(tf->light[j][a], &l[a]); /* finite: checked above */
        for (a = 0; a < 3; a++)
            w[a] = SUB(ADD(MUL(l[0], rot[a]), MUL(l[1], rot[3 + a])), MUL(l[2], rot[6 + a]));
        normalize(w);
        for (a = 0; a < 3; a++)
            h[a] = SUB(w[a], rot[6 + a]);
        normalize(h);
        for (a = 0; a < 3; a++) {
#if !DCTVOL_NO_FLOAT
            r->f_light[j][a] = (float)to_d(w[a]);
            r->f_half[j][a] = (float)to_d(h[a]);
#endif
            r->i_light[j][a] = (int32_t)dctvol__xf_round(LDX(w[a], 16));
            r->i_half[j][a] = (int32_t)dctvol__xf_round(LDX(h[a], 16));
        }
    }

    /* MIP window */
    {
        X w0 = mw[0], w1 = mw[1], d, sc;
        if (SGN(w0) == 0 && SGN(w1) == 0) {
            w0 = XI(r->vmin);
            w1 = XI(r->vmax);
        }
        d = SUB(w1, w0);
#if !DCTVOL_NO_FLOAT
        r->mip_w0 = (float)to_d(SUB(w0, XI(r->vmin)));
        r->mip_scale = (float)(1.0 / to_d(d));
#endif
        r->mip_i0 = dctvol__xf_round(LDX(SUB(w0, XI(r->vmin)), 16));
        r->mip_d1 = dctvol__xf_ceil(LDX(d, 16));
        sc = DIV(XI((int64_t)65535 << 24), d);
        r->mip_iscale = CMP(sc, lim) > 0 ? (int64_t)4000000000000000000 : dctvol__xf_round(sc);
    }
    return 0;
}
