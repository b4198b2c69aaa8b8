/*
 * render_view.c - camera, macro-block order (Yeo and Liu, Section V),
 * footprints and sample regions of macro-blocks (eqs. 13-14), cell masks.
 *
 * The camera is turned into integer form once, in double precision, at
 * init (docs/RENDER.md section 1): the sample (px, py, k) lies at voxel
 * coordinates q = q0 + px qx + py qy + k qk, Q32 (2^-32 voxel, about 1e-9
 * of a voxel per term from rounding), and a voxel position q projects to
 * pixel coordinates fx0 + sum q_a fx_a (Q16). Everything per macro-block
 * and per ray is integer arithmetic on these numbers, shared by the float
 * and the fixed path, so that both take the same samples in the same
 * macro-blocks. Init rejects views whose numbers would not fit in 63 bits
 * (docs/RENDER.md section 6).
 */
#include <math.h>
#include <string.h>

#include "render_internal.h"

static int finite(double x)
{
    return x == x && x - x == 0.0;
}

/* round(x) as int64 for |x| < 2^62 */
static int64_t round64(double x)
{
    return (int64_t)(x < 0 ? x - 0.5 : x + 0.5);
}

/* x = h + l / 2^16 with h = floor(x), 0 <= l < 2^16, for |x| < 2^62 */
static void split48(double x, int64_t *h, int32_t *l)
{
    double f = floor(x), lo = floor((x - f) * 65536.0 + 0.5);
    *h = (int64_t)f;
    if (lo >= 65536.0) {
        lo -= 65536.0;
        *h += 1;
    }
    *l = (int32_t)lo;
}

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

int dctvol__view_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam, double rot[9],
                      double *step_out)
{
    const double lim62 = 4611686018427387904.0; /* 2^62 */
    const double q32 = 4294967296.0, q16 = 65536.0;
    double s[3], c[3], ext[3], diam, smin, zoom, step, scale, dt, u0, v0, kmax, m;
    double *R = rot, *U = rot + 3, *D = rot + 6;
    uint32_t W = cam->width, H = cam->height;
    unsigned a, b, i;

    if (W < 1 || W > DCTVOL_MAX_IMAGE || H < 1 || H > DCTVOL_MAX_IMAGE)
        return DCTVOL_E_ARG;
    if (!finite(cam->zoom) || cam->zoom < 0 || !finite(cam->step) || cam->step < 0 || !finite(cam->pan[0]) ||
        !finite(cam->pan[1]))
        return DCTVOL_E_ARG;
    if (cam->use_matrix) {
        for (i = 0; i < 9; i++) {
            if (!finite(cam->matrix[i]))
                return DCTVOL_E_ARG;
            rot[i] = cam->matrix[i];
        }
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                if (fabs(dot3(rot + 3 * a, rot + 3 * b) - (a == b)) > 1e-3)
                    return DCTVOL_E_ARG;
    } else {
        double az, el, rl, R0[3], U0[3];
        if (!finite(cam->azimuth) || !finite(cam->elevation) || !finite(cam->roll))
            return DCTVOL_E_ARG;
        az = cam->azimuth * (3.14159265358979323846 / 180);
        el = cam->elevation * (3.14159265358979323846 / 180);
        rl = cam->roll * (3.14159265358979323846 / 180);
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
        }
    }
    zoom = cam->zoom > 0 ? cam->zoom : 1.0;
    step = cam->step > 0 ? cam->step : 0.5;
    if (step > 16384)
        return DCTVOL_E_ARG;

    for (a = 0; a < 3; a++) {
        s[a] = info->spacing[a];
        ext[a] = (double)(info->dims[a] - 1) * s[a];
        c[a] = ext[a] / 2;
    }
    smin = s[0] < s[1] ? s[0] : s[1];
    smin = smin < s[2] ? smin : s[2];
    diam = sqrt(dot3(ext, ext));
    if (diam == 0)
        diam = 1;
    scale = zoom * (W < H ? W : H) / diam;
    dt = step * smin;
    if (!finite(scale) || !(scale > 0))
        return DCTVOL_E_ARG;
    kmax = floor(diam / (2 * dt)) + 2;
    if (!(kmax <= 1073741824.0))
        return DCTVOL_E_ARG;
    r->v.kmax = (int32_t)kmax;

    /* Pixel (px, py) has u = (px - pcx) / scale, v = (pcy - py) / scale. The
     * integer positions count from pixel (px0, py0), the one nearest to
     * (pcx, pcy) in the image, so that u or v is exactly 0 there when pcx or
     * pcy is a whole number (a ray in the plane of a one-voxel-thick volume). */
    {
        double pcx = W / 2.0 + cam->pan[0] - 0.5, pcy = H / 2.0 + cam->pan[1] - 0.5;
        double x0 = floor(pcx + 0.5), y0 = floor(pcy + 0.5);
        x0 = x0 < 0 ? 0 : x0 > W - 1 ? W - 1 : x0;
        y0 = y0 < 0 ? 0 : y0 > H - 1 ? H - 1 : y0;
        r->v.px0 = (int32_t)x0;
        r->v.py0 = (int32_t)y0;
        u0 = (x0 - pcx) / scale;
        v0 = (pcy - y0) / scale;
    }
    for (a = 0; a < 3; a++) {
        double q0 = (double)(info->dims[a] - 1) / 2 + (u0 * R[a] + v0 * U[a]) / s[a];
        double qx = R[a] / (scale * s[a]), qy = -U[a] / (scale * s[a]), qk = dt * D[a] / s[a];
        m = (fabs(q0) + W * fabs(qx) + H * fabs(qy) + (kmax + 2) * fabs(qk)) * q32;
        if (!(m < lim62) || !(fabs(qk) * q32 < 70368744177664.0)) /* 2^46 */
            return DCTVOL_E_ARG;
        split48(q0 * q32, &r->v.q0[a], &r->v.q0l[a]);
        split48(qx * q32, &r->v.qx[a], &r->v.qxl[a]);
        split48(qy * q32, &r->v.qy[a], &r->v.qyl[a]);
        r->v.qk[a] = round64(qk * q32);
        r->v.gx[a] = r->v.gy[a] = 0;
        r->v.rq[a] = 0;
        if (r->v.qk[a] == 0) {
            r->v.kind[a] = 0;
            continue;
        }
        {
            double k = (double)r->v.qk[a], gx = -(double)r->v.qx[a] * q16 / k, gy = -(double)r->v.qy[a] * q16 / k;
            double rq = floor(281474976710656.0 / fabs(k)); /* 2^48 / |qk| */
            r->v.rq[a] = rq > 17592186044416.0 ? (int64_t)17592186044416 : (int64_t)rq; /* 2^44 cap */
            if (fabs(k) >= 4096 && fabs(gx) * W + fabs(gy) * H < 1125899906842624.0) { /* 2^50 */
                r->v.kind[a] = 1;
                r->v.gx[a] = round64(gx);
                r->v.gy[a] = round64(gy);
            } else {
                r->v.kind[a] = 2;
            }
        }
    }

    /* pixel coordinates of voxel position q: centre of pixel px is at px */
    {
        double cr = dot3(c, R), cu = dot3(c, U), mx, my;
        double fx0 = W / 2.0 + cam->pan[0] - 0.5 - scale * cr, fy0 = H / 2.0 + cam->pan[1] - 0.5 + scale * cu;
        mx = fabs(fx0);
        my = fabs(fy0);
        for (a = 0; a < 3; a++) {
            mx += fabs(scale * s[a] * R[a]) * info->dims[a];
            my += fabs(scale * s[a] * U[a]) * info->dims[a];
        }
        if (!(mx * q16 < lim62 / 4) || !(my * q16 < lim62 / 4))
            return DCTVOL_E_ARG;
        r->v.fx[3] = round64(fx0 * q16);
        r->v.fy[3] = round64(fy0 * q16);
        for (a = 0; a < 3; a++) {
            r->v.fx[a] = round64(scale * s[a] * R[a] * q16);
            r->v.fy[a] = round64(-scale * s[a] * U[a] * q16);
        }
    }

    /* order: each axis in the direction of D; the outer loop along the
     * axis most parallel to D (slabs of macro-blocks nearest first) */
    {
        int ax[3] = {0, 1, 2}, t;
        for (a = 0; a < 3; a++)
            r->order_sign[a] = D[a] >= 0 ? 1 : -1;
        for (a = 0; a < 2; a++)
            for (b = a + 1; b < 3; b++)
                if (fabs(D[ax[b]]) > fabs(D[ax[a]])) {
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
    for (i = 0; i < DCTVOL_MB; i++)
        r->rowmask[i] = (uint16_t)(i >= r->v0[0] && i <= r->v1[0] ? 0xffffu : 0u);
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
