/*
 * render_float.c - the floating-point path: classification and shading of
 * the voxels of one macro-block, and its ray segments (docs/RENDER.md
 * sections 3-4; Yeo and Liu, Fig. 5 and eqs. 1-5).
 *
 * Precision: single precision throughout. The opacity correction
 * 1 - (1 - a)^step and the specular power use exp2/log2 built here from
 * short series (relative error below 3e-7), not pow(). Classified voxels are
 * stored as 16-bit opacity and 8-bit colour (shared with the fixed path);
 * samples interpolate in float and composite in float within a macro-block,
 * and the accumulation buffer is read and written once per ray segment.
 */
#include <math.h>
#include <string.h>

#include "render_internal.h"

/* log2(x) for a normal x > 0: exponent, then atanh series of the mantissa
 * brought into [sqrt(1/2), sqrt(2)) (error below 1e-7). */
static inline float flog2(float x)
{
    uint32_t b;
    int e;
    float m, z, z2, ln;
    memcpy(&b, &x, sizeof b);
    e = (int)((b >> 23) & 255u) - 127;
    b = (b & 0x7fffffu) | 0x3f800000u;
    memcpy(&m, &b, sizeof m);
    if (m > 1.41421356f) {
        m *= 0.5f;
        e++;
    }
    z = (m - 1.0f) / (m + 1.0f);
    z2 = z * z;
    ln = 2.0f * z * (1.0f + z2 * (1.0f / 3 + z2 * (1.0f / 5 + z2 * (1.0f / 7 + z2 * (1.0f / 9)))));
    return (float)e + ln * 1.44269504f;
}

/* 2^t for t <= 0: 2^f, f = t - i in [-1/2, 1/2], by a degree-6 series of
 * e^(f ln 2) (error below 1.3e-7), times 2^i through the exponent bits. */
static inline float fexp2(float t)
{
    int i;
    float f, p, s;
    uint32_t b;
    if (t < -126.0f)
        return 0.0f;
    i = (int)(t - 0.5f); /* towards 0 */
    f = (t - (float)i) * 0.693147181f;
    p = 1.0f + f * (1.0f + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 + f * (1.0f / 720))))));
    b = (uint32_t)(i + 127) << 23;
    memcpy(&s, &b, sizeof s);
    return p * s;
}

/* x^s for x in [0, 1], s >= 0, with 0^0 = 1 as pow() has it. */
static inline float fpow01(float x, float s)
{
    if (s == 0.0f)
        return 1.0f;
    if (x <= 1e-30f)
        return 0.0f;
    if (x >= 1.0f)
        return 1.0f;
    return fexp2(s * flog2(x));
}

static inline unsigned seg_of(const dctvol__map *m, int32_t u)
{
    unsigned j = m->bucket[u >> m->bshift] & 0x7fu;
    while (u >= m->start[j + 1])
        j++;
    return j;
}

static uint16_t to16(float x)
{
    x = x < 0 ? 0 : x > 1 ? 1 : x;
    return (uint16_t)(x * 65535.0f + 0.5f);
}

void dctvol__classify_float(dctvol_renderer *r)
{
    const uint16_t *vox = r->w.v.vox;
    uint16_t *alpha = r->w.c.alpha;
    uint8_t(*rgb)[3] = r->w.c.rgb;
    const dctvol__map *am = &r->amap, *cm = &r->cmap;
    const int gw = (int)r->gw, shade = (int)r->shade, grad = gw || shade;
    const float ex = r->f_ex, ginv = r->f_gfull_inv;
    int32_t x, y, z;
    unsigned ax;

    for (ax = 0; ax < 3; ax++)
        for (x = r->v0[ax]; x <= r->v1[ax]; x++)
            r->gwf[ax][x] = r->gd[ax][x] == 2 ? 0.5f * r->f_grad[ax] : r->gd[ax][x] == 1 ? r->f_grad[ax] : 0.0f;
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            const int32_t base = (z * DCTVOL_MB + y) * DCTVOL_MB;
            uint8_t nz[DCTVOL_MB];
            uint32_t bits = 0;
            memset(alpha + base + r->v0[0], 0, (size_t)(r->v1[0] - r->v0[0] + 1) * sizeof *alpha);
            r->mask[z * DCTVOL_MB + y] = 0;
            if (!dctvol__row_flags(r, vox + base, nz))
                continue;
            for (x = r->v0[0]; x <= r->v1[0]; x++) {
                const int32_t i = base + x;
                int32_t u;
                unsigned j, c;
                float g, gx = 0, gy = 0, gz = 0, m2 = 0, a, col[3];
                uint16_t a16;
                if (!nz[x])
                    continue;
                u = vox[i];
                j = am->bucket[u >> am->bshift] & 0x7fu;
                while (u >= am->start[j + 1])
                    j++;
                if (am->zero[j]) {
                    continue;
                }
                g = am->fy[j][0] + ((float)u - am->fx[j]) * am->fs[j][0];
                if (!(g > 0)) {
                    continue;
                }
                if (g > 1)
                    g = 1;
                if (grad) {
                    gx = (float)((int32_t)vox[i + r->gp[0][x]] - (int32_t)vox[i - r->gm[0][x]]) * r->gwf[0][x];
                    gy = (float)((int32_t)vox[i + r->gp[1][y]] - (int32_t)vox[i - r->gm[1][y]]) * r->gwf[1][y];
                    gz = (float)((int32_t)vox[i + r->gp[2][z]] - (int32_t)vox[i - r->gm[2][z]]) * r->gwf[2][z];
                    m2 = gx * gx + gy * gy + gz * gz;
                }
                if (gw) {
                    float w = sqrtf(m2) * ginv;
                    if (w < 1)
                        g *= w;
                    if (!(g > 0)) {
                        alpha[i] = 0;
                        continue;
                    }
                }
                /* 1 - (1 - g)^step; step 1/2 (the default) is g / (1 + sqrt(1 - g)) */
                if (g >= 1)
                    a = 1.0f;
                else if (ex == 0.5f)
                    a = g / (1.0f + sqrtf(1.0f - g));
                else if (ex == 1.0f)
                    a = g;
                else
                    a = 1.0f - fexp2(ex * flog2(1.0f - g));
                a16 = to16(a);
                if (a16 == 0)
                    continue;
                alpha[i] = a16;
                bits |= 1u << x;
                j = seg_of(cm, u);
                for (c = 0; c < 3; c++) {
                    float v = cm->fy[j][c] + ((float)u - cm->fx[j]) * cm->fs[j][c];
                    col[c] = v < 0 ? 0 : v > 1 ? 1 : v;
                }
                if (shade) {
                    float diff = 0, spec = 0, k;
                    if (m2 > 0) {
                        float inv = 1.0f / sqrtf(m2), nx = -gx * inv, ny = -gy * inv, nzz = -gz * inv;
                        unsigned l;
                        for (l = 0; l < r->nlights; l++) {
                            float d = nx * r->f_light[l][0] + ny * r->f_light[l][1] + nzz * r->f_light[l][2];
                            float h = nx * r->f_half[l][0] + ny * r->f_half[l][1] + nzz * r->f_half[l][2];
                            if (d > 0)
                                diff += d;
                            spec += fpow01(h > 0 ? h : 0, r->f_shin);
                        }
                        k = r->f_amb + r->f_kd * diff;
                        spec *= r->f_ks;
                    } else {
                        k = r->f_amb;
                    }
                    for (c = 0; c < 3; c++) {
                        float v = col[c] * k + spec;
                        col[c] = v < 0 ? 0 : v > 1 ? 1 : v;
                    }
                }
                for (c = 0; c < 3; c++)
                    rgb[i][c] = (uint8_t)(col[c] * 255.0f + 0.5f);
            }
            r->mask[z * DCTVOL_MB + y] = bits;
        }
    }
}

/* Front-to-back compositing of the segments of every ray of rc. */
void dctvol__segments_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *alpha = r->w.c.alpha;
    const uint8_t(*rgb)[3] = (const uint8_t(*)[3])r->w.c.rgb;
    const int64_t qk0 = r->v.qk[0], qk1 = r->v.qk[1], qk2 = r->v.qk[2];
    const int64_t rq0 = r->v.rq[0], rq1 = r->v.rq[1], rq2 = r->v.rq[2];
    const int64_t o0 = (int64_t)r->mb.origin[0] << 32, o1 = (int64_t)r->mb.origin[1] << 32,
                  o2 = (int64_t)r->mb.origin[2] << 32;
    const uint32_t c1x = (uint32_t)r->c1[0], c1y = (uint32_t)r->c1[1], c1z = (uint32_t)r->c1[2];
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    const float term = r->term, s1 = 1.0f / 65535.0f, s2 = 1.0f / (65535.0f * 255.0f);
    const uint32_t term16 = r->term16;
    uint64_t ns = 0;
    int32_t px, py;

    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            int32_t k0, k1;
            int64_t k, lx, ly, lz;
            float acc = 0, cr = 0, cg = 0, cb = 0;
            int loaded = 0;
            if (pix[3] >= term16 || !dctvol__ray_range(r, &ray, &k0, &k1))
                continue;
            lx = ray.p[0] + k0 * qk0 - o0;
            ly = ray.p[1] + k0 * qk1 - o1;
            lz = ray.p[2] + k0 * qk2 - o2;
            for (k = k0; k <= k1;) {
                uint32_t cx = (uint32_t)((uint64_t)lx >> 32), cy = (uint32_t)((uint64_t)ly >> 32),
                         cz = (uint32_t)((uint64_t)lz >> 32);
                float fx, fy, fz, w[8], A, R, G, B, T;
                int32_t i;
                unsigned n;
                cx = cx > c1x ? c1x : cx;
                cy = cy > c1y ? c1y : cy;
                cz = cz > c1z ? c1z : cz;
                if (!((r->brick[(cz >> 2) * 8 + (cy >> 2)] >> (cx >> 2)) & 1u)) {
                    int64_t m = dctvol__brick_left(lx, cx, qk0, rq0), m1 = dctvol__brick_left(ly, cy, qk1, rq1),
                            m2 = dctvol__brick_left(lz, cz, qk2, rq2);
                    m = m1 < m ? m1 : m;
                    m = m2 < m ? m2 : m;
                    m = m < 1 ? 1 : m > k1 - k + 1 ? k1 - k + 1 : m;
                    k += m;
                    lx += m * qk0;
                    ly += m * qk1;
                    lz += m * qk2;
                    continue;
                }
                if (!((r->mask[cz * DCTVOL_MB + cy] >> cx) & 1u)) {
                    k++;
                    lx += qk0;
                    ly += qk1;
                    lz += qk2;
                    continue;
                }
                if (!loaded) {
                    cr = pix[0] * s1;
                    cg = pix[1] * s1;
                    cb = pix[2] * s1;
                    acc = pix[3] * s1;
                    loaded = 1;
                }
                fx = (float)(uint32_t)((uint64_t)(lx - ((int64_t)cx << 32)) >> 8) * (1.0f / 16777216.0f);
                fy = (float)(uint32_t)((uint64_t)(ly - ((int64_t)cy << 32)) >> 8) * (1.0f / 16777216.0f);
                fz = (float)(uint32_t)((uint64_t)(lz - ((int64_t)cz << 32)) >> 8) * (1.0f / 16777216.0f);
                {
                    float y0z0 = (1 - fy) * (1 - fz), y1z0 = fy * (1 - fz), y0z1 = (1 - fy) * fz, y1z1 = fy * fz;
                    w[0] = (1 - fx) * y0z0;
                    w[1] = fx * y0z0;
                    w[2] = (1 - fx) * y1z0;
                    w[3] = fx * y1z0;
                    w[4] = (1 - fx) * y0z1;
                    w[5] = fx * y0z1;
                    w[6] = (1 - fx) * y1z1;
                    w[7] = fx * y1z1;
                }
                i = ((int32_t)cz * DCTVOL_MB + (int32_t)cy) * DCTVOL_MB + (int32_t)cx;
                {
                    const int32_t off[8] = {0, dx, dy, dx + dy, dz, dx + dz, dy + dz, dx + dy + dz};
                    A = R = G = B = 0;
                    for (n = 0; n < 8; n++) {
                        const int32_t j = i + off[n];
                        const float wa = w[n] * (float)alpha[j];
                        A += wa;
                        R += wa * (float)rgb[j][0];
                        G += wa * (float)rgb[j][1];
                        B += wa * (float)rgb[j][2];
                    }
                }
                T = 1.0f - acc;
                cr += T * R * s2;
                cg += T * G * s2;
                cb += T * B * s2;
                acc += T * A * s1;
                ns++;
                k++;
                lx += qk0;
                ly += qk1;
                lz += qk2;
                if (acc >= term)
                    break;
            }
            if (loaded) {
                pix[0] = to16(cr);
                pix[1] = to16(cg);
                pix[2] = to16(cb);
                pix[3] = to16(acc);
            }
        }
    }
    r->stats.samples += ns;
}

/* MIP: the 16-bit value shown for voxel value u (value - vmin) or a sample
 * of that value; monotone in u. */
static inline uint16_t mip16(const dctvol_renderer *r, float u)
{
    return to16((u - r->mip_w0) * r->mip_scale);
}

uint32_t dctvol__mip_map_float(const dctvol_renderer *r, int32_t u)
{
    return mip16(r, (float)u);
}

/* Maximum intensity projection of the segments of rc. Samples in a 4^3
 * brick whose largest voxel cannot raise the pixel are skipped. */
void dctvol__mip_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *vox = r->w.v.vox;
    const int64_t qk0 = r->v.qk[0], qk1 = r->v.qk[1], qk2 = r->v.qk[2];
    const int64_t rq0 = r->v.rq[0], rq1 = r->v.rq[1], rq2 = r->v.rq[2];
    const int64_t o0 = (int64_t)r->mb.origin[0] << 32, o1 = (int64_t)r->mb.origin[1] << 32,
                  o2 = (int64_t)r->mb.origin[2] << 32;
    const uint32_t c1x = (uint32_t)r->c1[0], c1y = (uint32_t)r->c1[1], c1z = (uint32_t)r->c1[2];
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    uint64_t ns = 0;
    int32_t px, py;
    unsigned b;

    for (b = 0; b < 512; b++)
        r->bmax[b] = mip16(r, (float)r->bmax[b]);
    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            int32_t k0, k1;
            int64_t k, lx, ly, lz;
            float best = -1.0f;
            uint16_t cur = pix[0];
            if (!dctvol__ray_range(r, &ray, &k0, &k1))
                continue;
            lx = ray.p[0] + k0 * qk0 - o0;
            ly = ray.p[1] + k0 * qk1 - o1;
            lz = ray.p[2] + k0 * qk2 - o2;
            for (k = k0; k <= k1;) {
                uint32_t cx = (uint32_t)((uint64_t)lx >> 32), cy = (uint32_t)((uint64_t)ly >> 32),
                         cz = (uint32_t)((uint64_t)lz >> 32);
                float fx, fy, fz, v00, v10, v01, v11, v;
                int32_t i;
                cx = cx > c1x ? c1x : cx;
                cy = cy > c1y ? c1y : cy;
                cz = cz > c1z ? c1z : cz;
                if (r->bmax[((cz >> 2) * 8 + (cy >> 2)) * 8 + (cx >> 2)] <= cur) {
                    int64_t m = dctvol__brick_left(lx, cx, qk0, rq0), m1 = dctvol__brick_left(ly, cy, qk1, rq1),
                            m2 = dctvol__brick_left(lz, cz, qk2, rq2);
                    m = m1 < m ? m1 : m;
                    m = m2 < m ? m2 : m;
                    m = m < 1 ? 1 : m > k1 - k + 1 ? k1 - k + 1 : m;
                    k += m;
                    lx += m * qk0;
                    ly += m * qk1;
                    lz += m * qk2;
                    continue;
                }
                fx = (float)(uint32_t)((uint64_t)(lx - ((int64_t)cx << 32)) >> 8) * (1.0f / 16777216.0f);
                fy = (float)(uint32_t)((uint64_t)(ly - ((int64_t)cy << 32)) >> 8) * (1.0f / 16777216.0f);
                fz = (float)(uint32_t)((uint64_t)(lz - ((int64_t)cz << 32)) >> 8) * (1.0f / 16777216.0f);
                i = ((int32_t)cz * DCTVOL_MB + (int32_t)cy) * DCTVOL_MB + (int32_t)cx;
                v00 = vox[i] + fx * ((float)vox[i + dx] - (float)vox[i]);
                v10 = vox[i + dy] + fx * ((float)vox[i + dy + dx] - (float)vox[i + dy]);
                v01 = vox[i + dz] + fx * ((float)vox[i + dz + dx] - (float)vox[i + dz]);
                v11 = vox[i + dz + dy] + fx * ((float)vox[i + dz + dy + dx] - (float)vox[i + dz + dy]);
                v00 += fy * (v10 - v00);
                v01 += fy * (v11 - v01);
                v = v00 + fz * (v01 - v00);
                if (v > best) {
                    uint16_t m16;
                    best = v;
                    m16 = mip16(r, v);
                    cur = m16 > cur ? m16 : cur;
                }
                k++;
                lx += qk0;
                ly += qk1;
                lz += qk2;
            }
            ns += (uint64_t)(k1 - k0 + 1);
            if (cur > pix[0])
                pix[0] = pix[1] = pix[2] = cur;
            pix[3] = 65535;
        }
    }
    r->stats.samples += ns;
}
