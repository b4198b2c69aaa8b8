/*
 * render_float.c - the floating-point path: classification and shading of
 * the voxels of one macro-block, and its ray segments (docs/RENDER.md
 * sections 3-4; Yeo and Liu, Fig. 5 and eqs. 1-5).
 *
 * Precision: single precision throughout. The opacity correction
 * 1 - (1 - a)^step is g / (1 + sqrt(1 - g)) for the default step 1/2, else
 * exp2/log2 built here from short series (relative error below 3e-7), never
 * pow(); square roots by a Newton reciprocal square root (1e-7), x^shininess
 * from a table for shininess <= 32 (error below 1.2e-4). Classification runs
 * a row of 32 voxels at a time in branch-free loops that compilers vectorize.
 * Classified voxels are stored as 16-bit opacity and 8-bit colour (shared
 * with the fixed path); samples interpolate and composite in float within a
 * macro-block, and the accumulation buffer is read and written once per ray
 * segment.
 */
#include <string.h>

#include "render_internal.h"

#if DCTVOL_NO_FLOAT
/* compiled out (docs/EMBEDDED.md); ISO C wants a declaration in a file */
typedef int dctvol__no_float_path;
#else
#include <math.h>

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

static uint16_t to16(float x)
{
    x = !(x > 0) ? 0 : x > 1 ? 1 : x; /* NaN to 0 */
    return (uint16_t)(x * 65535.0f + 0.5f);
}

/* 1 / sqrt(x) for x >= 0 without a branch: a first guess from the bits, then
 * three Newton steps (relative error below 1e-7). For x = 0 it returns a
 * large finite number, so that x / sqrt(x) = x * rsq(x) is 0 as it should. */
static inline float rsq(float x)
{
    uint32_t i;
    float y;
    memcpy(&i, &x, sizeof i);
    i = 0x5f375a86u - (i >> 1);
    memcpy(&y, &i, sizeof y);
    y = y * (1.5f - 0.5f * x * y * y);
    y = y * (1.5f - 0.5f * x * y * y);
    y = y * (1.5f - 0.5f * x * y * y);
    return y;
}

/* min(x, 1), max(x, 0), written without branches so that loops of them
 * vectorize: exact up to one rounding of 1 for |x| < 2^24 (beyond, min1
 * gives 0 or 2), max0 always exact (x + |x| is 2x or 0) */
static inline float min1(float x)
{
    return 0.5f * (x + 1.0f - fabsf(x - 1.0f));
}

/* min(x, 1) for any finite x (a compare and a blend, which gcc -O2
 * vectorizes in fewer loops): for |grad| / G, up to about 2^74 */
static inline float min1_any(float x)
{
    return x < 1.0f ? x : 1.0f;
}

static inline float max0(float x)
{
    return 0.5f * (x + fabsf(x));
}

/*
 * Opacity and shaded colour of the voxels the macro-block's cells use. A row
 * of 32 voxels at a time: the maps are read per voxel (a table walk), the
 * rest in loops of fixed length 32 without branches over local arrays,
 * which compilers vectorize at -O2 (hence the square roots by rsq: sqrtf
 * may set errno, which stops vectorization). Constants are copied to locals
 * first: the colour stores are byte stores, which may alias anything.
 */
void dctvol__classify_float(dctvol_renderer *r)
{
    const uint16_t *vox = r->w.v.vox;
    uint16_t *alpha = r->w.c.alpha;
    uint8_t(*rgb)[3] = r->w.c.rgb;
    const dctvol__map *am = &r->map;
    const int gw = (int)r->gw, shade = (int)r->shade, lut = r->spec_lut;
    const int ts = (int)r->two_sided;
    const float ex = r->f_ex, ginv = r->f_gfull_inv, amb = r->f_amb, kd = r->f_kd, ks = r->f_ks, shin = r->f_shin;
    const float *spec_t = r->spec.f;
    const unsigned nl = r->nlights, bshift = am->bshift;
    const int32_t x0 = r->v0[0], x1 = r->v1[0];
    float L[DCTVOL_MAX_LIGHTS][3], Hv[DCTVOL_MAX_LIGHTS][3], wx[DCTVOL_MB];
    int32_t x, y, z;
    unsigned l, c;

    for (l = 0; l < nl; l++)
        for (c = 0; c < 3; c++) {
            L[l][c] = r->f_light[l][c];
            Hv[l][c] = r->f_half[l][c];
        }
    for (x = 0; x < DCTVOL_MB; x++)
        wx[x] = x < x0 || x > x1 ? 0.0f : r->gd[0][x] == 2 ? 0.5f * r->f_grad[0] : r->gd[0][x] == 1 ? r->f_grad[0] : 0.0f;
    for (z = r->v0[2]; z <= r->v1[2]; z++) {
        const int32_t zp = r->gp[2][z], zm = r->gm[2][z];
        const float wz = r->gd[2][z] == 2 ? 0.5f * r->f_grad[2] : r->gd[2][z] == 1 ? r->f_grad[2] : 0.0f;
        for (y = r->v0[1]; y <= r->v1[1]; y++) {
            const int32_t base = (z * DCTVOL_MB + y) * DCTVOL_MB, yp = r->gp[1][y], ym = r->gm[1][y];
            const float wy = r->gd[1][y] == 2 ? 0.5f * r->f_grad[1] : r->gd[1][y] == 1 ? r->f_grad[1] : 0.0f;
            const uint16_t *row = vox + base, *ryp = row + yp, *rym = row - ym, *rzp = row + zp, *rzm = row - zm;
            uint8_t nz[DCTVOL_MB];
            uint16_t t[DCTVOL_MB + 2];
            int32_t a16[DCTVOL_MB], q[3][DCTVOL_MB];
            float g0[DCTVOL_MB], c0[3][DCTVOL_MB], gx[DCTVOL_MB], gy[DCTVOL_MB], gz[DCTVOL_MB];
            float iv[DCTVOL_MB], g[DCTVOL_MB], a[DCTVOL_MB], k[DCTVOL_MB], sp[DCTVOL_MB];
            float hl[DCTVOL_MAX_LIGHTS][DCTVOL_MB];
            uint32_t bits = 0;
            const uint32_t need = r->mask[z * DCTVOL_MB + y]; /* dctvol__live_rows */
            r->mask[z * DCTVOL_MB + y] = 0;
            if (!need || !dctvol__row_flags(r, row, nz)) {
                memset(alpha + base + x0, 0, (size_t)(x1 - x0 + 1) * sizeof *alpha);
                continue;
            }
            /* the maps, per voxel */
            memset(g0, 0, sizeof g0);
            memset(c0, 0, sizeof c0);
            for (x = x0; x <= x1; x++) {
                int32_t u = row[x];
                unsigned j;
                float f, v;
                if (!nz[x])
                    continue;
                j = am->bucket[u >> bshift];
                while (u >= am->start[j + 1])
                    j++;
                if (am->zero[j])
                    continue;
                f = (float)u - am->fx[j];
                v = am->fy[j][0] + f * am->fs[j][0];
                g0[x] = v > 0 ? (v < 1 ? v : 1.0f) : 0.0f;
                c0[0][x] = am->fy[j][1] + f * am->fs[j][1];
                c0[1][x] = am->fy[j][2] + f * am->fs[j][2];
                c0[2][x] = am->fy[j][3] + f * am->fs[j][3];
            }
            /* gradient: central differences, one-sided at the faces of the
             * volume (fixed below at the high face: the padding voxel past it
             * is not the repeated voxel after lossy coding) */
            memcpy(t + 1, row, sizeof t - 2 * sizeof *t);
            t[0] = t[1];
            t[DCTVOL_MB + 1] = t[DCTVOL_MB];
            for (x = 0; x < DCTVOL_MB; x++) {
                gx[x] = ((float)t[x + 2] - (float)t[x]) * wx[x];
                gy[x] = ((float)ryp[x] - (float)rym[x]) * wy;
                gz[x] = ((float)rzp[x] - (float)rzm[x]) * wz;
            }
            if (r->gd[0][x1] == 1 && x1 > x0)
                gx[x1] = ((float)row[x1] - (float)row[x1 - 1]) * wx[x1];
            for (x = 0; x < DCTVOL_MB; x++)
                iv[x] = rsq(gx[x] * gx[x] + gy[x] * gy[x] + gz[x] * gz[x]); /* 1 / |grad| */
            if (gw) {
                for (x = 0; x < DCTVOL_MB; x++) {
                    float m2 = gx[x] * gx[x] + gy[x] * gy[x] + gz[x] * gz[x];
                    g[x] = g0[x] * min1_any(m2 * iv[x] * ginv);
                }
            } else {
                memcpy(g, g0, sizeof g);
            }
            /* 1 - (1 - g)^step; for step 1/2 (the default) g / (1 + sqrt(1 - g)) */
            if (ex == 0.5f) {
                for (x = 0; x < DCTVOL_MB; x++) {
                    float w = 1.0f - g[x];
                    a[x] = g[x] / (1.0f + w * rsq(w));
                }
            } else if (ex == 1.0f) {
                memcpy(a, g, sizeof a);
            } else {
                for (x = 0; x < DCTVOL_MB; x++)
                    a[x] = g[x] <= 0 ? 0.0f : g[x] >= 1 ? 1.0f : 1.0f - fexp2(ex * flog2(1.0f - g[x]));
            }
            for (x = 0; x < DCTVOL_MB; x++)
                a16[x] = (int32_t)(min1(max0(a[x])) * 65535.0f + 0.5f);
            for (x = x0; x <= x1; x++) {
                alpha[base + x] = (uint16_t)a16[x];
                bits |= (uint32_t)(a16[x] != 0) << x;
            }
            r->mask[z * DCTVOL_MB + y] = bits;
            if (!bits)
                continue;
            if (shade) {
                /* n = -grad / |grad|; nothing from the lights where |grad| = 0 */
                for (x = 0; x < DCTVOL_MB; x++)
                    k[x] = 0;
                for (l = 0; l < nl; l++) {
                    if (ts) { /* two-sided: |n.l|, |n.h| */
                        for (x = 0; x < DCTVOL_MB; x++) {
                            float s = -iv[x];
                            float d = s * (gx[x] * L[l][0] + gy[x] * L[l][1] + gz[x] * L[l][2]);
                            float h = s * (gx[x] * Hv[l][0] + gy[x] * Hv[l][1] + gz[x] * Hv[l][2]);
                            k[x] += fabsf(d);
                            hl[l][x] = min1(fabsf(h));
                        }
                        continue;
                    }
                    for (x = 0; x < DCTVOL_MB; x++) {
                        float s = -iv[x];
                        float d = s * (gx[x] * L[l][0] + gy[x] * L[l][1] + gz[x] * L[l][2]);
                        float h = s * (gx[x] * Hv[l][0] + gy[x] * Hv[l][1] + gz[x] * Hv[l][2]);
                        k[x] += max0(d);
                        hl[l][x] = min1(max0(h));
                    }
                }
                memset(sp, 0, sizeof sp);
                for (l = 0; l < nl; l++) {
                    if (lut) {
                        /* table index and fraction in a vector loop, then the look-ups */
                        int32_t ti[DCTVOL_MB];
                        float tf[DCTVOL_MB];
                        for (x = 0; x < DCTVOL_MB; x++) {
                            float tt = hl[l][x] * (float)DCTVOL__SPEC_N; /* <= N, table has N + 2 */
                            ti[x] = (int32_t)tt;
                            tf[x] = tt - (float)ti[x];
                        }
                        for (x = x0; x <= x1; x++) {
                            const float *e = spec_t + ti[x];
                            sp[x] += e[0] + tf[x] * (e[1] - e[0]);
                        }
                    } else {
                        for (x = x0; x <= x1; x++)
                            if ((bits >> x) & 1u)
                                sp[x] += fpow01(hl[l][x], shin);
                    }
                }
                /* no specular term where |grad| = 0 (0^0 would be 1) */
                for (x = 0; x < DCTVOL_MB; x++)
                    sp[x] = gx[x] == 0 && gy[x] == 0 && gz[x] == 0 ? 0.0f : ks * sp[x];
                for (c = 0; c < 3; c++)
                    for (x = 0; x < DCTVOL_MB; x++)
                        q[c][x] = (int32_t)(min1(max0(c0[c][x] * (amb + kd * k[x]) + sp[x])) * 255.0f + 0.5f);
            } else {
                for (c = 0; c < 3; c++)
                    for (x = 0; x < DCTVOL_MB; x++)
                        q[c][x] = (int32_t)(min1(max0(c0[c][x])) * 255.0f + 0.5f);
            }
            for (x = x0; x <= x1; x++)
                if ((bits >> x) & 1u) {
                    uint8_t *o = rgb[base + x];
                    o[0] = (uint8_t)q[0][x];
                    o[1] = (uint8_t)q[1][x];
                    o[2] = (uint8_t)q[2][x];
                }
        }
    }
}

/* Front-to-back compositing of the segments of every ray of rc: the walk
 * (render_ray.h) stops at each sample in a cell that is not transparent. */
void dctvol__segments_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *alpha = r->w.c.alpha;
    const uint8_t(*rgb)[3] = (const uint8_t(*)[3])r->w.c.rgb;
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    const float term = r->term, s1 = 1.0f / 65535.0f, s2 = 1.0f / (65535.0f * 255.0f);
    const uint32_t term16 = r->term16;
    dctvol__walker g;
    uint64_t ns = 0;
    int32_t px, py;

    dctvol__walker_init(r, &g);
    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            dctvol__walk w;
            float acc, cr, cg, cb;
            if (pix[3] >= term16 || !dctvol__walk_begin(r, &g, &ray, &w) || !dctvol__walk_next(r, &g, &w))
                continue;
            cr = pix[0] * s1;
            cg = pix[1] * s1;
            cb = pix[2] * s1;
            acc = pix[3] * s1;
            do {
                const int32_t i = w.i;
                const float fx = (float)dctvol__frac(w.lx, w.cx, g.sh, 24) * (1.0f / 16777216.0f),
                            fy = (float)dctvol__frac(w.ly, w.cy, g.sh, 24) * (1.0f / 16777216.0f),
                            fz = (float)dctvol__frac(w.lz, w.cz, g.sh, 24) * (1.0f / 16777216.0f);
                float wt[8], A, R, G, B, T;
                {
                    float y0z0 = (1 - fy) * (1 - fz), y1z0 = fy * (1 - fz), y0z1 = (1 - fy) * fz, y1z1 = fy * fz;
                    wt[0] = (1 - fx) * y0z0;
                    wt[1] = fx * y0z0;
                    wt[2] = (1 - fx) * y1z0;
                    wt[3] = fx * y1z0;
                    wt[4] = (1 - fx) * y0z1;
                    wt[5] = fx * y0z1;
                    wt[6] = (1 - fx) * y1z1;
                    wt[7] = fx * y1z1;
                }
                {
                    /* the 8 corners, summed as a tree (short dependency chains) */
                    const int32_t j1 = i + dx, j2 = i + dy, j3 = i + dx + dy, j4 = i + dz, j5 = i + dx + dz,
                                  j6 = i + dy + dz, j7 = i + dx + dy + dz;
                    const float a0 = wt[0] * (float)alpha[i], a1 = wt[1] * (float)alpha[j1],
                                a2 = wt[2] * (float)alpha[j2], a3 = wt[3] * (float)alpha[j3],
                                a4 = wt[4] * (float)alpha[j4], a5 = wt[5] * (float)alpha[j5],
                                a6 = wt[6] * (float)alpha[j6], a7 = wt[7] * (float)alpha[j7];
#define DCTVOL__SUM(c)                                                                                     \
    (((a0 * (float)rgb[i][c] + a1 * (float)rgb[j1][c]) + (a2 * (float)rgb[j2][c] + a3 * (float)rgb[j3][c])) + \
     ((a4 * (float)rgb[j4][c] + a5 * (float)rgb[j5][c]) + (a6 * (float)rgb[j6][c] + a7 * (float)rgb[j7][c])))
                    A = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7));
                    R = DCTVOL__SUM(0);
                    G = DCTVOL__SUM(1);
                    B = DCTVOL__SUM(2);
#undef DCTVOL__SUM
                }
                T = 1.0f - acc;
                cr += T * R * s2;
                cg += T * G * s2;
                cb += T * B * s2;
                acc += T * A * s1;
                ns++;
                dctvol__walk_step(&g, &w, 1);
            } while (acc < term && dctvol__walk_next(r, &g, &w));
            pix[0] = to16(cr);
            pix[1] = to16(cg);
            pix[2] = to16(cb);
            pix[3] = to16(acc);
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

/* Maximum intensity projection of the segments of rc (r->bmax holds the
 * bricks' shown values, dctvol__mb_classify). Samples in a 4^3
 * brick whose largest voxel cannot raise the pixel are skipped. */
void dctvol__mip_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    const size_t stride = dctvol__tile_stride(t);
    const uint16_t *vox = r->w.v.vox;
    const int32_t dx = r->corner[0], dy = r->corner[1], dz = r->corner[2];
    dctvol__walker g;
    uint64_t ns = 0;
    int32_t px, py;

    dctvol__walker_init(r, &g);
    for (py = rc->y0; py <= rc->y1; py++) {
        dctvol__ray ray;
        uint16_t *pix = t->rgba + ((size_t)(py - (int32_t)t->y0) * stride + (size_t)(rc->x0 - (int32_t)t->x0)) * 4;
        dctvol__ray_row(r, &ray, rc->x0, py);
        for (px = rc->x0; px <= rc->x1; px++, pix += 4, dctvol__ray_next(r, &ray)) {
            dctvol__walk w;
            float best = -1.0f;
            uint16_t cur = pix[0];
            if (!dctvol__walk_begin(r, &g, &ray, &w))
                continue;
            while (dctvol__walk_next_mip(r, &g, &w, cur)) {
                const int32_t i = w.i;
                const float fx = (float)dctvol__frac(w.lx, w.cx, g.sh, 24) * (1.0f / 16777216.0f),
                            fy = (float)dctvol__frac(w.ly, w.cy, g.sh, 24) * (1.0f / 16777216.0f),
                            fz = (float)dctvol__frac(w.lz, w.cz, g.sh, 24) * (1.0f / 16777216.0f);
                float v00, v10, v01, v11, v;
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
                dctvol__walk_step(&g, &w, 1);
            }
            ns += (uint64_t)(w.k1 - w.k0 + 1);
            if (cur > pix[0])
                pix[0] = pix[1] = pix[2] = cur;
            pix[3] = 65535;
        }
    }
    r->stats.samples += ns;
}

#endif /* !DCTVOL_NO_FLOAT */
