/*
 * render_view.c - camera, macro-block order (Yeo and Liu, Section V),
 * footprints and sample regions of macro-blocks (eqs. 13-14), cell masks.
 *
 * The camera is turned into integer form once, at init (docs/RENDER.md
 * section 1), with the integer-only numbers of render_fixmath.c (62-bit
 * mantissas, no floating point, the same bits on every host): the sample
 * (px, py, k) lies at voxel coordinates q = q0 + px qx + py qy + k qk, Q32
 * (2^-32 voxel, about 1e-9 of a voxel per term from rounding), and a voxel
 * position q projects to pixel coordinates fx0 + sum q_a fx_a (Q16).
 * Everything per macro-block and per ray is integer arithmetic on these
 * numbers, shared by the float and the fixed path, so that both take the
 * same samples in the same macro-blocks. Init rejects views whose numbers
 * would not fit in 63 bits (docs/RENDER.md section 6).
 */
#include <string.h>

#include "render_internal.h"

typedef dctvol__xf X;

#define XI dctvol__xf_i
#define XQ dctvol__xf_q
#define ADD dctvol__xf_add
#define SUB dctvol__xf_sub
#define MUL dctvol__xf_mul
#define DIV dctvol__xf_div
#define ABS dctvol__xf_abs
#define CMP dctvol__xf_cmp
#define LDX dctvol__xf_ldexp

/* x = h + l / 2^16 with h = floor(x), 0 <= l < 2^16, for |x| < 2^62 */
static void split48(X x, int64_t *h, int32_t *l)
{
    int64_t f = dctvol__xf_floor(x), lo = dctvol__xf_floor(ADD(LDX(SUB(x, XI(f)), 16), XQ(1, 1)));
    if (lo >= 65536) {
        lo -= 65536;
        f += 1;
    }
    *h = f;
    *l = (int32_t)lo;
}

static X dot3(const X *a, const X *b)
{
    return ADD(ADD(MUL(a[0], b[0]), MUL(a[1], b[1])), MUL(a[2], b[2]));
}

int dctvol__view_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam, X rot[9],
                      X *step_out)
{
    const X lim62 = XQ(1, -62), one = XI(1), half = XQ(1, 1);
    X s[3], c[3], ext[3], diam, smin, zoom, step, scale, dt, u0, v0, m, kmaxx, pan[2];
    X *R = rot, *U = rot + 3, *D = rot + 6;
    uint32_t W = cam->width, H = cam->height;
    int64_t kmax;
    unsigned a, b, i;

    if (W < 1 || W > DCTVOL_MAX_IMAGE || H < 1 || H > DCTVOL_MAX_IMAGE)
        return DCTVOL_E_ARG;
    if (dctvol__xf_f32(cam->zoom, &zoom) || dctvol__xf_sign(zoom) < 0 || dctvol__xf_f32(cam->step, &step) ||
        dctvol__xf_sign(step) < 0 || dctvol__xf_f32(cam->pan[0], &pan[0]) || dctvol__xf_f32(cam->pan[1], &pan[1]))
        return DCTVOL_E_ARG;
    if (cam->use_matrix) {
        const X tol = DIV(one, XI(1000));
        for (i = 0; i < 9; i++)
            if (dctvol__xf_f32(cam->matrix[i], &rot[i]))
                return DCTVOL_E_ARG;
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                if (CMP(ABS(SUB(dot3(rot + 3 * a, rot + 3 * b), XI(a == b))), tol) > 0)
                    return DCTVOL_E_ARG;
    } else {
        X az, el, rl, sa, ca, se, ce, sr, cr, R0[3], U0[3];
        if (dctvol__xf_f32(cam->azimuth, &az) || dctvol__xf_f32(cam->elevation, &el) ||
            dctvol__xf_f32(cam->roll, &rl))
            return DCTVOL_E_ARG;
        dctvol__xf_sincos_deg(az, &sa, &ca);
        dctvol__xf_sincos_deg(el, &se, &ce);
        dctvol__xf_sincos_deg(rl, &sr, &cr);
        D[0] = dctvol__xf_neg(MUL(sa, ce));
        D[1] = MUL(ca, ce);
        D[2] = se;
        R0[0] = ca;
        R0[1] = sa;
        R0[2] = XI(0);
        U0[0] = MUL(sa, se);
        U0[1] = dctvol__xf_neg(MUL(ca, se));
        U0[2] = ce;
        for (a = 0; a < 3; a++) {
            R[a] = ADD(MUL(cr, R0[a]), MUL(sr, U0[a]));
            U[a] = SUB(MUL(cr, U0[a]), MUL(sr, R0[a]));
        }
    }
    zoom = dctvol__xf_sign(zoom) > 0 ? zoom : one;
    step = dctvol__xf_sign(step) > 0 ? step : half;
    if (CMP(step, XI(16384)) > 0)
        return DCTVOL_E_ARG;
    /* jitter: on, off, or by default on from step 3/4 (docs/ACCURACY.md) */
    r->jitter = r->opts.jitter == DCTVOL_JITTER_ON ||
                (r->opts.jitter == DCTVOL_JITTER_DEFAULT && CMP(step, XQ(3, 2)) >= 0);
    /* the level's samples are 2^lod times as far apart (in cells of the
     * level, the step is the one asked for: the jitter rule above holds) */
    step = LDX(step, (int)r->lod);
    if (CMP(step, XI(16384)) > 0)
        return DCTVOL_E_ARG;

    for (a = 0; a < 3; a++) {
        if (dctvol__xf_f32(info->spacing[a], &s[a])) /* checked by render_init: not reached */
            return DCTVOL_E_ARG;
        ext[a] = MUL(XI((int64_t)info->dims[a] - 1), s[a]);
        c[a] = LDX(ext[a], -1);
    }
    smin = CMP(s[0], s[1]) < 0 ? s[0] : s[1];
    smin = CMP(smin, s[2]) < 0 ? smin : s[2];
    diam = dctvol__xf_sqrt(dot3(ext, ext));
    if (diam.m == 0)
        diam = one;
    scale = DIV(MUL(zoom, XI(W < H ? W : H)), diam);
    /* the footprint for DCTVOL_LOD_AUTO: log2 of the voxels per pixel,
     * voxels of the geometric mean spacing, -log2(scale) - sum log2(s_a) / 3 */
    if (dctvol__xf_sign(scale) > 0) {
        X l = dctvol__xf_neg(dctvol__xf_log2(scale));
        for (a = 0; a < 3; a++)
            l = SUB(l, DIV(dctvol__xf_log2(s[a]), XI(3)));
        l = LDX(l, 16);
        r->lod_q16 = CMP(l, XI(INT32_MAX / 2)) > 0    ? INT32_MAX / 2
                     : CMP(l, XI(-(INT32_MAX / 2))) < 0 ? -(INT32_MAX / 2)
                                                       : (int32_t)dctvol__xf_floor(l);
    }
    /* dt = step * max(smin, 1 / (16 max_a |D_a| / s_a)): steps of the
     * smallest spacing, unless they are more than 16 times finer than a step
     * that advances `step` voxels along the axis the ray crosses fastest.
     * That never happens for spacings within a factor 16 of each other (any
     * view), and it bounds a ray at 16 (max_a dims_a - 1) / step + 1
     * samples whatever the spacing (docs/RENDER.md section 1, "Work"). The
     * opacity correction follows the step taken, dt / smin, at most 16384. */
    dt = MUL(step, smin);
    {
        X mfast = XI(0);
        for (a = 0; a < 3; a++) {
            const X f = DIV(ABS(D[a]), s[a]);
            mfast = CMP(f, mfast) > 0 ? f : mfast;
        }
        if (dctvol__xf_sign(mfast) > 0) {
            const X dfloor = DIV(step, MUL(XI(16), mfast));
            if (CMP(dfloor, dt) > 0) {
                dt = dfloor;
                step = DIV(dt, smin);
                if (CMP(step, XI(16384)) > 0)
                    step = XI(16384);
            }
        }
    }
    if (dctvol__xf_sign(scale) <= 0 || dctvol__xf_sign(dt) <= 0)
        return DCTVOL_E_ARG;
    kmaxx = DIV(diam, LDX(dt, 1));
    if (CMP(kmaxx, XQ(1, -30)) > 0)
        return DCTVOL_E_ARG;
    kmax = dctvol__xf_floor(kmaxx) + 2;
    if (kmax > 1073741824)
        return DCTVOL_E_ARG;
    r->v.kmax = (int32_t)kmax;

    /* Pixel (px, py) has u = (px - pcx) / scale, v = (pcy - py) / scale. The
     * integer positions count from pixel (px0, py0), the one nearest to
     * (pcx, pcy) in the image, so that u or v is exactly 0 there when pcx or
     * pcy is a whole number (a ray in the plane of a one-voxel-thick volume). */
    {
        X pcx = SUB(ADD(XQ(W, 1), pan[0]), half), pcy = SUB(ADD(XQ(H, 1), pan[1]), half);
        int64_t x0 = dctvol__xf_floor(ADD(pcx, half)), y0 = dctvol__xf_floor(ADD(pcy, half));
        x0 = x0 < 0 ? 0 : x0 > (int64_t)W - 1 ? (int64_t)W - 1 : x0;
        y0 = y0 < 0 ? 0 : y0 > (int64_t)H - 1 ? (int64_t)H - 1 : y0;
        r->v.px0 = (int32_t)x0;
        r->v.py0 = (int32_t)y0;
        u0 = DIV(SUB(XI(x0), pcx), scale);
        v0 = DIV(SUB(pcy, XI(y0)), scale);
    }
    for (a = 0; a < 3; a++) {
        const X ss = MUL(scale, s[a]);
        X q0 = ADD(XQ((int64_t)info->dims[a] - 1, 1), DIV(ADD(MUL(u0, R[a]), MUL(v0, U[a])), s[a]));
        X qx = DIV(R[a], ss), qy = dctvol__xf_neg(DIV(U[a], ss)), qk = DIV(MUL(dt, D[a]), s[a]);
        m = ADD(ADD(ABS(q0), MUL(XI(W), ABS(qx))), ADD(MUL(XI(H), ABS(qy)), MUL(XI(kmax + 2), ABS(qk))));
        if (CMP(LDX(m, 32), lim62) >= 0 || CMP(LDX(ABS(qk), 32), XQ(1, -46)) >= 0)
            return DCTVOL_E_ARG;
        split48(LDX(q0, 32), &r->v.q0[a], &r->v.q0l[a]);
        split48(LDX(qx, 32), &r->v.qx[a], &r->v.qxl[a]);
        split48(LDX(qy, 32), &r->v.qy[a], &r->v.qyl[a]);
        r->v.qk[a] = dctvol__xf_round(LDX(qk, 32));
        r->v.jq[a] = r->jitter && info->dims[a] > 1 ? r->v.qk[a] : 0;
        r->v.gx[a] = r->v.gy[a] = 0;
        r->v.rq[a] = 0;
        if (r->v.qk[a] == 0) {
            r->v.kind[a] = 0;
            continue;
        }
        {
            const int64_t k = r->v.qk[a];
            const uint64_t ak = k < 0 ? (uint64_t)(-k) : (uint64_t)k;
            const uint64_t rq = ak ? ((uint64_t)1 << 48) / ak : 0; /* floor(2^48 / |qk|); qk != 0 here */
            X gx = DIV(XQ(-r->v.qx[a], -16), XI(k)), gy = DIV(XQ(-r->v.qy[a], -16), XI(k));
            r->v.rq[a] = rq > ((uint64_t)1 << 44) ? (int64_t)1 << 44 : (int64_t)rq; /* 2^44 cap */
            if (ak >= 4096 && CMP(ADD(MUL(ABS(gx), XI(W)), MUL(ABS(gy), XI(H))), XQ(1, -50)) < 0) {
                r->v.kind[a] = 1;
                r->v.gx[a] = dctvol__xf_round(gx);
                r->v.gy[a] = dctvol__xf_round(gy);
            } else {
                r->v.kind[a] = 2;
            }
        }
    }

    /* pixel coordinates of voxel position q: centre of pixel px is at px */
    {
        const X lim60 = XQ(1, -60);
        X cr = dot3(c, R), cu = dot3(c, U), mx, my;
        X fx0 = SUB(SUB(ADD(XQ(W, 1), pan[0]), half), MUL(scale, cr));
        X fy0 = ADD(SUB(ADD(XQ(H, 1), pan[1]), half), MUL(scale, cu));
        mx = ABS(fx0);
        my = ABS(fy0);
        for (a = 0; a < 3; a++) {
            mx = ADD(mx, MUL(ABS(MUL(MUL(scale, s[a]), R[a])), XI(info->dims[a])));
            my = ADD(my, MUL(ABS(MUL(MUL(scale, s[a]), U[a])), XI(info->dims[a])));
        }
        if (CMP(LDX(mx, 16), lim60) >= 0 || CMP(LDX(my, 16), lim60) >= 0)
            return DCTVOL_E_ARG;
        r->v.fx[3] = dctvol__xf_round(LDX(fx0, 16));
        r->v.fy[3] = dctvol__xf_round(LDX(fy0, 16));
        for (a = 0; a < 3; a++) {
            r->v.fx[a] = dctvol__xf_round(LDX(MUL(MUL(scale, s[a]), R[a]), 16));
            r->v.fy[a] = -dctvol__xf_round(LDX(MUL(MUL(scale, s[a]), U[a]), 16));
        }
    }

    /* order: each axis in the direction of D; the outer loop along the
     * axis most parallel to D (slabs of macro-blocks nearest first) */
    {
        int ax[3] = {0, 1, 2}, t;
        for (a = 0; a < 3; a++)
            r->order_sign[a] = dctvol__xf_sign(D[a]) >= 0 ? 1 : -1;
        for (a = 0; a < 2; a++)
            for (b = a + 1; b < 3; b++)
                if (CMP(ABS(D[ax[b]]), ABS(D[ax[a]])) > 0) {
                    t = ax[a];
                    ax[a] = ax[b];
                    ax[b] = t;
                }
        for (a = 0; a < 3; a++)
            r->order_axes[a] = ax[a];
    }
    r->width = W;
    r->height = H;
    *step_out = step;
    return 0;
}

uint32_t dctvol_render_order_at(const dctvol_renderer *r, uint32_t k)
{
    uint32_t idx[3], n0, n1, n2, rest;
    const uint32_t *n;
    unsigned a;
    if (!r || r->magic != DCTVOL__RENDER_MAGIC || k >= r->mb_total)
        return UINT32_MAX;
    n = r->mb_count;
    n0 = n[r->order_axes[0]];
    n1 = n[r->order_axes[1]];
    n2 = n[r->order_axes[2]];
    idx[r->order_axes[2]] = k % n2;
    rest = k / n2;
    idx[r->order_axes[1]] = rest % n1;
    idx[r->order_axes[0]] = rest / n1;
    (void)n0;
    for (a = 0; a < 3; a++)
        if (r->order_sign[a] < 0)
            idx[a] = n[a] - 1 - idx[a];
    return (idx[2] * n[1] + idx[1]) * n[0] + idx[0];
}

#if !DCTVOL_NO_LOD
/* floor(a / b), b > 0 */
static int64_t floor_div(int64_t a, int64_t b)
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/*
 * The arrays of a macro-block at level l = r->lvl > 0 (docs/RENDER.md
 * section 8): the level's cells g (centred at voxel position f g + (f-1)/2,
 * f = 2^l) whose interval between centres holds one of the macro-block's
 * samples, gA..gB per axis, and one more on each side for the central
 * differences, at array indices g - g0. The sample ownership (lo_q, hi_q)
 * stays that of eq. 14 on voxel positions. At the volume's faces samples
 * lie beyond the outermost cell centres: the grid is extended by cell -1,
 * a copy of cell 0, and cell D (the level's dims), a copy of cell D - 1,
 * and classified as a volume of D + 2 cells (central differences, one-sided
 * at cells -1 and D), so that every sample has its 8 corners.
 */
static void level_setup(dctvol_renderer *r)
{
    static const int32_t stride[3] = {1, DCTVOL_MB, DCTVOL_MB * DCTVOL_MB};
    const dctvol_mb_info *m = &r->mb;
    const int64_t f = (int64_t)1 << r->lvl;
    unsigned a;
    for (a = 0; a < 3; a++) {
        const uint32_t L = r->dims[a];
        const int64_t D = (int64_t)dctvol_level_dim(L, r->lvl);
        int64_t xlo = m->own_lo[a], xhi = m->pos[a] + 1 == r->mb_count[a] ? (int64_t)L - 1 : (int64_t)m->own_hi[a] + 1;
        int64_t ga, gb, b0, b1, g;
        int32_t i;
        if (L == 1) { /* a flat axis: the one cell, at position 0 */
            r->lv_g0[a] = 0;
            r->lv_n[a] = 1;
            r->lv_org[a] = 0;
            continue; /* c0 = c1 = v0 = v1 = 0, corner 0: as set */
        }
        /* the cell of position X: floor((2X - f + 1) / 2f) */
        ga = floor_div(2 * xlo - f + 1, 2 * f);
        gb = floor_div(2 * xhi - f + 1, 2 * f) + 1;
        ga = ga < -1 ? -1 : ga;
        gb = gb > D ? D : gb;
        /* one more on each side for the differences, within -1..D (ga is -1
         * for the first macro-block of an axis, gb < D for all but the last) */
        /* cppcheck-suppress knownConditionTrueFalse ; not for every macro-block (above) */
        b0 = ga > -1 ? ga - 1 : -1;
        /* cppcheck-suppress knownConditionTrueFalse ; not for every macro-block (above) */
        b1 = gb < D ? gb + 1 : D;
        r->lv_g0[a] = (int32_t)b0;
        r->lv_n[a] = (int32_t)(b1 - b0 + 1);
        r->lv_org[a] = (2 * f * b0 + f - 1) * ((int64_t)1 << 31);
        r->c0[a] = (int32_t)(ga - b0);
        r->c1[a] = (int32_t)(gb - 1 - b0);
        r->v0[a] = r->c0[a];
        r->v1[a] = (int32_t)(gb - b0);
        r->corner[a] = stride[a];
        for (i = 0; i < DCTVOL_MB; i++)
            r->gm[a][i] = r->gp[a][i] = 0, r->gd[a][i] = 0;
        for (i = r->v0[a]; i <= r->v1[a]; i++) {
            /* central differences on the grid -1..D, one-sided at its ends */
            int64_t im, ip;
            g = b0 + i;
            im = g > -1 ? g - 1 : g;
            ip = g < D ? g + 1 : g;
            r->gm[a][i] = (int16_t)((i - (im - b0)) * stride[a]);
            r->gp[a][i] = (int16_t)(((ip - b0) - i) * stride[a]);
            r->gd[a][i] = (uint8_t)(ip - im);
        }
    }
}

#endif /* !DCTVOL_NO_LOD */

void dctvol__mb_setup(dctvol_renderer *r, uint32_t mb)
{
    static const int32_t stride[3] = {1, DCTVOL_MB, DCTVOL_MB * DCTVOL_MB};
    dctvol_mb_info *m = &r->mb;
    unsigned a;
    int32_t i;
    r->mb_no = mb;
    m->pos[0] = mb % r->mb_count[0];
    m->pos[1] = mb / r->mb_count[0] % r->mb_count[1];
    m->pos[2] = mb / r->mb_count[0] / r->mb_count[1];
    for (a = 0; a < 3; a++) {
        uint32_t L = r->dims[a];
        int32_t org;
        m->origin[a] = dctvol_mb_origin(m->pos[a]);
        m->size[a] = dctvol_mb_size(L, m->pos[a]);
        dctvol_mb_owned(L, m->pos[a], &m->own_lo[a], &m->own_hi[a]);
        org = (int32_t)m->origin[a];
        r->lo_q[a] = (int64_t)m->own_lo[a] << 32;
        if (m->pos[a] + 1 == r->mb_count[a])
            r->hi_q[a] = (int64_t)(L - 1) << 32;
        else
            r->hi_q[a] = ((int64_t)m->own_hi[a] + 1) * DCTVOL__Q32 - 1;
        r->c0[a] = (int32_t)m->own_lo[a] - org;
        if (L == 1) {
            r->c1[a] = r->c0[a];
            r->v1[a] = r->c0[a];
            r->corner[a] = 0;
        } else {
            uint32_t hi = m->own_hi[a] < L - 2 ? m->own_hi[a] : L - 2;
            r->c1[a] = (int32_t)hi - org;
            r->v1[a] = r->c1[a] + 1;
            r->corner[a] = stride[a];
        }
        r->v0[a] = r->c0[a];
        for (i = r->v0[a]; i <= r->v1[a]; i++) {
            int32_t g = org + i, im = g > 0 ? i - 1 : i, ip = g + 1 < (int32_t)L ? i + 1 : i;
            int32_t d = ip - im;
            r->gm[a][i] = (int16_t)((i - im) * stride[a]);
            r->gp[a][i] = (int16_t)((ip - i) * stride[a]);
            r->gd[a][i] = (uint8_t)d;
        }
    }
    m->blocks = m->size[0] / 8 * (m->size[1] / 8) * (m->size[2] / 8);
#if !DCTVOL_NO_LOD
    if (r->lvl)
        level_setup(r);
#endif
    for (i = 0; i < DCTVOL_MB; i++)
        r->rowmask[i] = (uint16_t)(i >= r->v0[0] && i <= r->v1[0] ? 0xffffu : 0u);
#if !DCTVOL_NO_FLOAT
    memcpy(r->f_grad, r->f_grad_l[DCTVOL__LVL(r)], sizeof r->f_grad);
#endif
    memcpy(r->i_grad, r->i_grad_l[DCTVOL__LVL(r)], sizeof r->i_grad);
}

int dctvol__footprint(const dctvol_renderer *r, const dctvol_tile *t, dctvol__rect *rc)
{
    int64_t lo[3], hi[3], xmin = INT64_MAX, xmax = INT64_MIN, ymin = INT64_MAX, ymax = INT64_MIN;
    unsigned a, c;
    for (a = 0; a < 3; a++) {
        lo[a] = r->lo_q[a] >> 32;
        hi[a] = (r->hi_q[a] + DCTVOL__Q32 - 1) >> 32;
    }
    for (c = 0; c < 8; c++) {
        int64_t x = r->v.fx[3], y = r->v.fy[3];
        for (a = 0; a < 3; a++) {
            int64_t q = (c >> a) & 1 ? hi[a] : lo[a];
            x += q * r->v.fx[a];
            y += q * r->v.fy[a];
        }
        xmin = x < xmin ? x : xmin;
        xmax = x > xmax ? x : xmax;
        ymin = y < ymin ? y : ymin;
        ymax = y > ymax ? y : ymax;
    }
    xmin = dctvol__floor16(xmin);
    ymin = dctvol__floor16(ymin);
    xmax = dctvol__floor16(xmax) + 1;
    ymax = dctvol__floor16(ymax) + 1;
    if (xmin < (int64_t)t->x0)
        xmin = t->x0;
    if (ymin < (int64_t)t->y0)
        ymin = t->y0;
    if (xmax > (int64_t)t->x0 + t->width - 1)
        xmax = (int64_t)t->x0 + t->width - 1;
    if (ymax > (int64_t)t->y0 + t->height - 1)
        ymax = (int64_t)t->y0 + t->height - 1;
    if (xmin > xmax || ymin > ymax)
        return 0;
    rc->x0 = (int32_t)xmin;
    rc->x1 = (int32_t)xmax;
    rc->y0 = (int32_t)ymin;
    rc->y1 = (int32_t)ymax;
    return 1;
}

int dctvol__all_terminated(const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    int32_t x, y, k0, k1;
    if (r->term16 > 65535)
        return 0;
    for (y = rc->y0; y <= rc->y1; y++) {
        const uint16_t *p = t->rgba + ((size_t)(y - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray ray;
        dctvol__ray_row(r, &ray, rc->x0, y);
        for (x = rc->x0; x <= rc->x1; x++, p += 4, dctvol__ray_next(r, &ray))
            if (p[3] < r->term16 && dctvol__ray_range(r, &ray, &k0, &k1))
                return 0;
    }
    return 1;
}

/*
 * r->mask holds, per voxel row (z, y), bit x set when voxel (x, y, z) is not
 * transparent. Turn it in place into the cell mask: bit x of row (z, y) set
 * when any of the 8 corners of cell (x, y, z) is not transparent. Row (z, y)
 * reads rows (z, y), (z, y+1), (z+1, y), (z+1, y+1), none of which has been
 * rewritten when rows are taken in increasing z*32 + y. Then the bricks.
 */
void dctvol__build_masks(dctvol_renderer *r)
{
    const int32_t oy = r->corner[1] ? 1 : 0, oz = r->corner[2] ? 1 : 0, ox = r->corner[0] ? 1 : 0;
    uint32_t xbits, *mk = r->mask;
    int32_t y, z, bz, by;
    xbits = (r->c1[0] - r->c0[0] == 31 ? 0xffffffffu : ((1u << (r->c1[0] - r->c0[0] + 1)) - 1u)) << r->c0[0];
    for (z = 0; z < DCTVOL_MB; z++) {
        for (y = 0; y < DCTVOL_MB; y++) {
            uint32_t m;
            if (z >= r->c0[2] && z <= r->c1[2] && y >= r->c0[1] && y <= r->c1[1]) {
                const uint32_t *row = mk + z * DCTVOL_MB + y;
                m = row[0] | row[oy] | row[oz * DCTVOL_MB] | row[oz * DCTVOL_MB + oy];
                m = (m | (m >> ox)) & xbits;
                mk[z * DCTVOL_MB + y] = m;
            } else if (z > r->c1[2] + 1 || y > r->c1[1] + 1 || z < r->c0[2] || y < r->c0[1]) {
                mk[z * DCTVOL_MB + y] = 0;
            }
        }
    }
    /* the voxel rows just past the cells: no longer needed */
    for (z = 0; z < DCTVOL_MB; z++)
        for (y = 0; y < DCTVOL_MB; y++)
            if (z > r->c1[2] || y > r->c1[1])
                mk[z * DCTVOL_MB + y] = 0;
    for (bz = 0; bz < 8; bz++)
        for (by = 0; by < 8; by++) {
            uint32_t m = 0, b = 0;
            unsigned bx;
            for (z = 4 * bz; z < 4 * bz + 4; z++)
                for (y = 4 * by; y < 4 * by + 4; y++)
                    m |= mk[z * DCTVOL_MB + y];
            for (bx = 0; bx < 8; bx++)
                if ((m >> (4 * bx)) & 15u)
                    b |= 1u << bx;
            r->brick[bz * 8 + by] = (uint8_t)b;
        }
}

/* MIP: the largest voxel value (value - vmin) each 4^3 brick of cells reads
 * (voxels 4b..4b+4 on each axis), separably: rows, then y, then z. */
void dctvol__brick_max(dctvol_renderer *r)
{
    const uint16_t *vox = r->w.v.vox;
    int32_t z, y, b, x;
    memset(r->bmax, 0, sizeof r->bmax);
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        uint16_t ym[8][8];
        memset(ym, 0, sizeof ym);
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            const uint16_t *row = vox + (z * DCTVOL_MB + y) * DCTVOL_MB;
            uint16_t v[DCTVOL_MB + 1], rm[8];
            for (x = 0; x < DCTVOL_MB; x++)
                v[x] = (uint16_t)(row[x] & r->rowmask[x]);
            v[DCTVOL_MB] = 0;
            for (b = 0; b < 8; b++) {
                uint16_t m = v[4 * b];
                for (x = 1; x <= 4; x++)
                    m = v[4 * b + x] > m ? v[4 * b + x] : m;
                rm[b] = m;
            }
            /* row y serves brick rows y/4 and, when y % 4 == 0, (y - 1)/4 */
            for (b = 0; b < 8; b++) {
                if ((y >> 2) < 8)
                    ym[y >> 2][b] = rm[b] > ym[y >> 2][b] ? rm[b] : ym[y >> 2][b];
                if (y > 0 && (y & 3) == 0)
                    /* cppcheck-suppress negativeIndex ; y > 0 and y % 4 == 0 give y >= 4 */
                    ym[(y >> 2) - 1][b] = rm[b] > ym[(y >> 2) - 1][b] ? rm[b] : ym[(y >> 2) - 1][b];
            }
        }
        for (b = 0; b < 64; b++) {
            uint16_t m = ym[b >> 3][b & 7];
            if ((z >> 2) < 8 && m > r->bmax[(z >> 2) * 64 + b])
                r->bmax[(z >> 2) * 64 + b] = m;
            if (z > 0 && (z & 3) == 0 && m > r->bmax[((z >> 2) - 1) * 64 + b])
                r->bmax[((z >> 2) - 1) * 64 + b] = m;
        }
    }
}

/* MIP: 1 if every ray of rc that meets the region already shows m16 or more. */
int dctvol__mip_covered(const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *rc, uint32_t m16)
{
    const size_t stride = dctvol__tile_stride(t);
    int32_t x, y, k0, k1;
    for (y = rc->y0; y <= rc->y1; y++) {
        const uint16_t *p = t->rgba + ((size_t)(y - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray ray;
        dctvol__ray_row(r, &ray, rc->x0, y);
        for (x = rc->x0; x <= rc->x1; x++, p += 4, dctvol__ray_next(r, &ray))
            if ((p[3] != 65535 || p[0] < m16) && dctvol__ray_range(r, &ray, &k0, &k1))
                return 0;
    }
    return 1;
}

/* ---- rows that rays still taking samples can reach -------------------------- */

void dctvol__live_init(dctvol__live *lv, const dctvol__rect *rc)
{
    /* cells of 2^sx x 2^sy pixels, the fewest that take at most 32 a side */
    lv->rc = *rc;
    for (lv->sx = 0; ((rc->x1 - rc->x0) >> lv->sx) >= DCTVOL__LIVE_N; lv->sx++)
        ;
    for (lv->sy = 0; ((rc->y1 - rc->y0) >> lv->sy) >= DCTVOL__LIVE_N; lv->sy++)
        ;
    lv->cw = (int32_t)1 << lv->sx;
    lv->ch = (int32_t)1 << lv->sy;
    memset(lv->bits, 0, sizeof lv->bits);
}

/* The cells of lv that s (clipped to lv->rc) touches, as inclusive ranges;
 * 0 if it touches none. */
static int live_cells(const dctvol__live *lv, int64_t x0, int64_t x1, int64_t y0, int64_t y1, int32_t c[4])
{
    x0 = x0 > lv->rc.x0 ? x0 : lv->rc.x0;
    y0 = y0 > lv->rc.y0 ? y0 : lv->rc.y0;
    x1 = x1 < lv->rc.x1 ? x1 : lv->rc.x1;
    y1 = y1 < lv->rc.y1 ? y1 : lv->rc.y1;
    if (x0 > x1 || y0 > y1)
        return 0;
    c[0] = (int32_t)((x0 - lv->rc.x0) >> lv->sx);
    c[1] = (int32_t)((x1 - lv->rc.x0) >> lv->sx);
    c[2] = (int32_t)((y0 - lv->rc.y0) >> lv->sy);
    c[3] = (int32_t)((y1 - lv->rc.y0) >> lv->sy);
    return 1;
}

static uint32_t cell_bits(int32_t c0, int32_t c1)
{
    return (c1 - c0 == 31 ? 0xffffffffu : ((1u << (c1 - c0 + 1)) - 1u)) << c0;
}

void dctvol__live_mark(dctvol__live *lv, const dctvol__rect *s)
{
    int32_t c[4], y;
    if (!live_cells(lv, s->x0, s->x1, s->y0, s->y1, c))
        return;
    for (y = c[2]; y <= c[3]; y++)
        lv->bits[y] |= cell_bits(c[0], c[1]);
}

void dctvol__live_scan(dctvol__live *lv, const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *s)
{
    const size_t stride = dctvol__tile_stride(t);
    int32_t c[4], cx, cy, x, y;
    if (r->term16 > 65535) {
        dctvol__live_mark(lv, s);
        return;
    }
    if (!live_cells(lv, s->x0, s->x1, s->y0, s->y1, c))
        return;
    for (cy = c[2]; cy <= c[3]; cy++) {
        const int32_t ya = lv->rc.y0 + cy * lv->ch, yb = ya + lv->ch - 1;
        const int32_t y0 = ya > s->y0 ? ya : s->y0, y1 = yb < s->y1 ? yb : s->y1;
        for (cx = c[0]; cx <= c[1]; cx++) {
            const int32_t xa = lv->rc.x0 + cx * lv->cw, xb = xa + lv->cw - 1;
            const int32_t x0 = xa > s->x0 ? xa : s->x0, x1 = xb < s->x1 ? xb : s->x1;
            int live = 0;
            if ((lv->bits[cy] >> cx) & 1u)
                continue;
            for (y = y0; y <= y1 && !live; y++) {
                const uint16_t *p = t->rgba + ((size_t)(y - (int32_t)t->y0) * stride + (size_t)(x0 - (int32_t)t->x0)) * 4;
                for (x = x0; x <= x1; x++, p += 4)
                    if (p[3] < r->term16) {
                        live = 1;
                        break;
                    }
            }
            if (live)
                lv->bits[cy] |= 1u << cx;
        }
    }
}

/* Range of q * f over q in [q0, q1], Q16. */
static void span(int64_t q0, int64_t q1, int64_t f, int64_t *lo, int64_t *hi)
{
    int64_t a = q0 * f, b = q1 * f;
    *lo = a < b ? a : b;
    *hi = a < b ? b : a;
}

/* The voxel positions (integers, conservative) of the samples that array
 * index i of axis a serves: its voxel +- 1, or at a level its cell's centre
 * f (g0 + i) + (f - 1)/2 +- f, i.e. f (g0 + i) - f/2 - 1 .. f (g0 + i) + 3f/2. */
static int64_t row_lo(const dctvol_renderer *r, unsigned a, int64_t org, int32_t i)
{
    const int64_t f = (int64_t)1 << DCTVOL__LVL(r);
    return DCTVOL__LVL(r) ? f * ((int64_t)r->lv_g0[a] + i) - f / 2 - 1 : org + i - 1;
}

static int64_t row_hi(const dctvol_renderer *r, unsigned a, int64_t org, int32_t i)
{
    const int64_t f = (int64_t)1 << DCTVOL__LVL(r);
    return DCTVOL__LVL(r) ? f * ((int64_t)r->lv_g0[a] + i) + 3 * f / 2 : org + i + 1;
}

/*
 * r->mask[z * 32 + y] = 1 for the voxel rows of the macro-block set up
 * whose classification a ray of lv's live cells (NULL: any ray) may read,
 * else 0. A sample reads the 8 corners of its cell, so voxel (x, y, z)
 * serves only samples within one voxel of it on each axis: the row serves
 * samples in the box [x0 - 1, x1 + 1] x [y - 1, y + 1] x [z - 1, z + 1],
 * and a ray (orthographic: the points that project to its pixel) meets the
 * box only if its pixel lies in the box's projection, bounded here with
 * the margins of dctvol__footprint and one pixel more. Rows no such pixel
 * can reach are left out of classification; the rays that would read them
 * have terminated (a pixel's alpha only grows), so the picture is the same.
 * At a level a row of cells serves samples within a cell (2^level voxels)
 * of its centres (row_lo, row_hi).
 */
void dctvol__live_rows(dctvol_renderer *r, const dctvol__live *lv)
{
    const int64_t ox = r->mb.origin[0], oy = r->mb.origin[1], oz = r->mb.origin[2];
    int64_t xl, xh, yl, yh, al, ah, bl, bh, cl, ch;
    int32_t y, z, k, all[4];
    int full = 1;
    if (lv && live_cells(lv, lv->rc.x0, lv->rc.x1, lv->rc.y0, lv->rc.y1, all)) {
        const uint32_t cb = cell_bits(all[0], all[1]);
        for (k = all[2]; k <= all[3] && full; k++)
            full = (lv->bits[k] & cb) == cb;
    }
    if (!lv || full) { /* every pixel live: every row */
        for (z = r->v0[2]; z <= r->v1[2]; z++)
            for (y = r->v0[1]; y <= r->v1[1]; y++)
                r->mask[z * DCTVOL_MB + y] = 1;
        return;
    }
    span(row_lo(r, 0, ox, r->v0[0]), row_hi(r, 0, ox, r->v1[0]), r->v.fx[0], &xl, &xh);
    span(row_lo(r, 0, ox, r->v0[0]), row_hi(r, 0, ox, r->v1[0]), r->v.fy[0], &yl, &yh);
    xl += r->v.fx[3];
    xh += r->v.fx[3];
    yl += r->v.fy[3];
    yh += r->v.fy[3];
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        span(row_lo(r, 2, oz, z), row_hi(r, 2, oz, z), r->v.fx[2], &al, &ah);
        span(row_lo(r, 2, oz, z), row_hi(r, 2, oz, z), r->v.fy[2], &bl, &bh);
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            int32_t c[4];
            int64_t dl, dh;
            uint32_t m = 0, cb;
            span(row_lo(r, 1, oy, y), row_hi(r, 1, oy, y), r->v.fx[1], &cl, &ch);
            span(row_lo(r, 1, oy, y), row_hi(r, 1, oy, y), r->v.fy[1], &dl, &dh);
            if (live_cells(lv, dctvol__floor16(xl + al + cl) - 1, dctvol__floor16(xh + ah + ch) + 2,
                           dctvol__floor16(yl + bl + dl) - 1, dctvol__floor16(yh + bh + dh) + 2, c)) {
                cb = cell_bits(c[0], c[1]);
                for (k = c[2]; k <= c[3] && !m; k++)
                    m = lv->bits[k] & cb;
            }
            r->mask[z * DCTVOL_MB + y] = m != 0;
        }
    }
}
