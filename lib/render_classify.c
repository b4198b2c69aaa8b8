/*
 * render_classify.c - transfer function checks and the constants of
 * classification and shading (docs/RENDER.md section 3; Levoy 1988, Yeo and
 * Liu eq. 1), computed once per frame in double precision.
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
#include <math.h>
#include <string.h>

#include "render_internal.h"

static int finite(double x)
{
    return x == x && x - x == 0.0;
}

static int64_t round64(double x)
{
    return (int64_t)(x < 0 ? x - 0.5 : x + 0.5);
}

static int32_t clamp32(double x, int32_t lo, int32_t hi)
{
    return x <= lo ? lo : x >= hi ? hi : (int32_t)x;
}

/* A piecewise-linear map of n points at v, constant beyond the ends. */
static double pl_eval(unsigned n, const double *x, const double *y, double v)
{
    unsigned j;
    if (v <= x[0])
        return y[0];
    for (j = 1; j < n; j++)
        if (v <= x[j])
            return v == x[j] ? y[j] : y[j - 1] + (v - x[j - 1]) * ((y[j] - y[j - 1]) / (x[j] - x[j - 1]));
    return y[n - 1];
}

/* The opacity and colour maps as one map of 4 channels over the union of
 * their points: linear in every channel between consecutive points. */
static void map_build(dctvol__map *m, unsigned na, const double *ax, const double *ay, unsigned nc, const double *cx,
                      double (*cy)[3], int32_t vmin, int32_t vrange)
{
    const double q40 = 1099511627776.0;
    double x[2 * DCTVOL_TF_MAX], y[2 * DCTVOL_TF_MAX][4];
    unsigned n = 0, i = 0, k = 0, j, c, b;
    if (na < 1 || nc < 1)
        return; /* not reached: dctvol__tf_init checked both (said for the analyzers) */
    while (i < na || k < nc) {
        double v = k >= nc || (i < na && ax[i] <= cx[k]) ? ax[i] : cx[k];
        if (i < na && ax[i] == v)
            i++;
        if (k < nc && cx[k] == v)
            k++;
        x[n++] = v;
    }
    for (j = 0; j < n; j++) {
        double cc[DCTVOL_TF_MAX];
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
        m->start[j] = clamp32(ceil(x[j - 1] - vmin), 0, vrange + 1);
    m->start[n + 1] = INT32_MAX;
    for (j = 0; j <= n; j++) {
        int flat = j == 0 || j == n;
        unsigned p = j == 0 ? 0 : j - 1;
        m->fx[j] = flat ? 0.0f : (float)(x[p] - vmin);
        for (c = 0; c < 4; c++) {
            double slope = 0, y0;
            if (!flat)
                slope = (y[j][c] - y[p][c]) / (x[j] - x[p]);
            if (slope > 1e30)
                slope = 1e30;
            if (slope < -1e30)
                slope = -1e30;
            m->fy[j][c] = (float)y[p][c];
            m->fs[j][c] = (float)slope;
            /* the fixed line at its first integer value */
            y0 = flat ? y[p][c] : y[p][c] + ((double)m->start[j] - (x[p] - vmin)) * slope;
            if (!flat && y[p][c] == 0 && y[j][c] == 0)
                y0 = 0;
            /* a segment with no integer value in it is never evaluated, and
             * its y0 may be anything: kept where y0 * 2^40 fits int64 */
            if (y0 > 4194304.0)
                y0 = 4194304.0;
            if (y0 < -4194304.0)
                y0 = -4194304.0;
            m->iy[j][c] = round64(y0 * q40);
            slope *= q40;
            m->is[j][c] = round64(slope > 2199023255552.0 ? 2199023255552.0 : slope < -2199023255552.0 ? -2199023255552.0
                                                                                                        : slope);
        }
        m->zero[j] = (uint8_t)(y[p][0] == 0 && (flat || y[j][0] == 0));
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
static void zero_build(dctvol_renderer *r, unsigned n, const double *x, const double *y, int32_t vrange)
{
    double lo[2 * DCTVOL_TF_MAX + 2], hi[2 * DCTVOL_TF_MAX + 2];
    unsigned k = 0, j, i;
    const double inf = 1e300;
    /* real intervals, in increasing order of their start */
    for (j = 0; j < n; j++) {
        if (y[j] != 0)
            continue;
        lo[k] = j == 0 ? -inf : x[j];
        hi[k] = j + 1 == n ? inf : (y[j + 1] == 0 ? x[j + 1] : x[j]);
        k++;
    }
    r->nzero = 0;
    for (i = 0; i < k; i++) {
        double a = lo[i] <= -inf ? 0 : ceil(lo[i] - r->vmin), b = hi[i] >= inf ? vrange : floor(hi[i] - r->vmin);
        int32_t ia, ib;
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

static int unit(double x)
{
    return finite(x) && x >= 0 && x <= 1;
}

static int in_range(double x, double lo, double hi)
{
    return x >= lo && x <= hi; /* false for NaN */
}

static void normalize(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    unsigned a;
    for (a = 0; a < 3; a++)
        v[a] = n > 1e-12 ? v[a] / n : 0;
}

int dctvol__tf_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_transfer *tf, const double rot[9],
                    double step)
{
    double ax[DCTVOL_TF_MAX], ay1[DCTVOL_TF_MAX], cx[DCTVOL_TF_MAX], cy[DCTVOL_TF_MAX][3];
    const int32_t vrange = r->vmax - r->vmin;
    double gfull, smin, e;
    unsigned j, c, a, nl;

    if (tf->mode != DCTVOL_MODE_COMPOSITE && tf->mode != DCTVOL_MODE_MIP)
        return DCTVOL_E_TF;
    if (tf->nalpha < 1 || tf->nalpha > DCTVOL_TF_MAX || tf->ncolor < 1 || tf->ncolor > DCTVOL_TF_MAX)
        return DCTVOL_E_TF;
    for (j = 0; j < tf->nalpha; j++) {
        ax[j] = tf->alpha[j].value;
        ay1[j] = tf->alpha[j].alpha;
        if (!finite(ax[j]) || !unit(ay1[j]) || (j > 0 && !(ax[j] > ax[j - 1])))
            return DCTVOL_E_TF;
    }
    for (j = 0; j < tf->ncolor; j++) {
        cx[j] = tf->color[j].value;
        if (!finite(cx[j]) || (j > 0 && !(cx[j] > cx[j - 1])))
            return DCTVOL_E_TF;
        for (c = 0; c < 3; c++) {
            cy[j][c] = tf->color[j].rgb[c];
            if (!unit(cy[j][c]))
                return DCTVOL_E_TF;
        }
    }
    /* the ranges both paths represent (RENDER.md): the fixed path holds the
     * shading terms in Q16 int32, gradient_full's reciprocal and the MIP
     * window's in float and Q24 */
    if (!finite(tf->gradient_full) || !(tf->gradient_full == 0 || in_range(tf->gradient_full, DCTVOL_TF_EPS, DCTVOL_TF_BIG)) ||
        !in_range(tf->ambient, -DCTVOL_TF_SHADE_MAX, DCTVOL_TF_SHADE_MAX) ||
        !in_range(tf->diffuse, -DCTVOL_TF_SHADE_MAX, DCTVOL_TF_SHADE_MAX) ||
        !in_range(tf->specular, -DCTVOL_TF_SHADE_MAX, DCTVOL_TF_SHADE_MAX) ||
        !in_range(tf->shininess, 0, DCTVOL_TF_SHADE_MAX) || tf->nlights > DCTVOL_MAX_LIGHTS ||
        !in_range(tf->mip_window[0], -DCTVOL_TF_BIG, DCTVOL_TF_BIG) ||
        !in_range(tf->mip_window[1], -DCTVOL_TF_BIG, DCTVOL_TF_BIG))
        return DCTVOL_E_TF;
    if ((tf->mip_window[0] != 0 || tf->mip_window[1] != 0) &&
        !((double)tf->mip_window[1] - tf->mip_window[0] >= DCTVOL_TF_EPS))
        return DCTVOL_E_TF;
    nl = tf->nlights ? tf->nlights : 1;
    for (j = 0; j < tf->nlights; j++) {
        for (a = 0; a < 3; a++)
            if (!finite(tf->light[j][a]))
                return DCTVOL_E_TF;
        if (tf->light[j][0] == 0 && tf->light[j][1] == 0 && tf->light[j][2] == 0)
            return DCTVOL_E_TF;
    }

    r->mode = tf->mode;
    r->gw = tf->gradient_weight != 0;
    r->shade = tf->shading != 0;
    r->nlights = nl;
    map_build(&r->map, tf->nalpha, ax, ay1, tf->ncolor, cx, cy, r->vmin, vrange);
    zero_build(r, tf->nalpha, ax, ay1, vrange);

    /* gradient constants */
    smin = info->spacing[0];
    for (a = 1; a < 3; a++)
        if (info->spacing[a] < smin)
            smin = info->spacing[a];
    for (a = 0; a < 3; a++) {
        r->f_grad[a] = (float)(1.0 / info->spacing[a]);
        r->i_grad[a] = (int32_t)round64(16384.0 * smin / info->spacing[a]);
    }
    /* a constant volume (vrange 0) has no gradient: any G will do but 0 */
    gfull = tf->gradient_full > 0 ? tf->gradient_full : vrange > 0 ? (double)vrange / 8 : 1.0;
    r->f_gfull_inv = (float)(1.0 / gfull);
    e = 32768.0 * smin * gfull;
    r->i_efull = e >= 4e18 ? (uint64_t)4e18 : e < 1 ? 1 : (uint64_t)ceil(e);
    {
        double w = 281474976710656.0 / e;
        r->i_wrecip = w >= 4e18 ? (uint64_t)4e18 : (uint64_t)w;
    }
    r->f_ex = (float)step;
    r->i_ex16 = (int32_t)round64(step * 65536);
    r->f_amb = tf->ambient;
    r->f_kd = tf->diffuse;
    r->f_ks = tf->specular;
    r->f_shin = tf->shininess;
    r->i_amb = clamp32(round64(tf->ambient * 65536.0), -(1 << 30), 1 << 30);
    r->i_kd = clamp32(round64(tf->diffuse * 65536.0), -(1 << 30), 1 << 30);
    r->i_ks = clamp32(round64(tf->specular * 65536.0), -(1 << 30), 1 << 30);
    r->i_shin16 = clamp32(round64(tf->shininess * 65536.0), 0, INT32_MAX);
    /* x^shininess by linear interpolation in a table of 1025 values: the error
     * is below s (s - 1) / (8 N^2) = 1.2e-4 for s <= 32; beyond, log and exp */
    r->spec_lut = tf->shininess <= 32;
    if (r->spec_lut) {
        for (j = 0; j <= DCTVOL__SPEC_N + 1; j++) {
            double v = pow((double)(j <= DCTVOL__SPEC_N ? j : DCTVOL__SPEC_N) / DCTVOL__SPEC_N, tf->shininess);
            if (r->path == DCTVOL_PATH_FIXED)
                r->spec.i[j] = (uint32_t)(v * 65536 + 0.5);
            else
                r->spec.f[j] = (float)v;
        }
    }

    /* lights: view space to world, half vectors with the view direction */
    for (j = 0; j < nl; j++) {
        double l[3] = {0, 0, 1}, w[3], h[3];
        if (tf->nlights)
            for (a = 0; a < 3; a++)
                l[a] = tf->light[j][a];
        for (a = 0; a < 3; a++)
            w[a] = l[0] * rot[a] + l[1] * rot[3 + a] - l[2] * rot[6 + a];
        normalize(w);
        for (a = 0; a < 3; a++)
            h[a] = w[a] - rot[6 + a];
        normalize(h);
        for (a = 0; a < 3; a++) {
            r->f_light[j][a] = (float)w[a];
            r->f_half[j][a] = (float)h[a];
            r->i_light[j][a] = (int32_t)round64(w[a] * 65536);
            r->i_half[j][a] = (int32_t)round64(h[a] * 65536);
        }
    }

    /* MIP window */
    {
        double w0 = tf->mip_window[0], w1 = tf->mip_window[1], sc;
        if (w0 == 0 && w1 == 0) {
            w0 = r->vmin;
            w1 = r->vmax;
        }
        r->mip_w0 = (float)(w0 - r->vmin);
        r->mip_scale = (float)(1.0 / (w1 - w0));
        r->mip_i0 = round64((w0 - r->vmin) * 65536);
        r->mip_d1 = (int64_t)ceil((w1 - w0) * 65536);
        sc = 65535.0 * 16777216.0 / (w1 - w0);
        r->mip_iscale = sc > 4e18 ? (int64_t)4e18 : round64(sc);
    }
    return 0;
}
