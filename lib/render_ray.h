/*
 * render_ray.h - the ray stepping shared by both paths (not installed):
 * the integer sample positions of a ray (docs/RENDER.md section 1, jitter
 * included), which of its samples the current macro-block owns (section 2,
 * eqs. 13-14), and the walk along those samples that steps over transparent
 * 4^3 bricks and cells. Integer arithmetic only, the same in both paths: it
 * decides which samples are taken and where, and the paths supply what is
 * done at a sample (interpolation and compositing, or the MIP maximum).
 * Below the paths and render_view.c; it calls nothing of the renderer.
 *
 * Sample positions. Every sample of the frame is the integer triple
 * (px, py, k), and its position in voxel coordinates is the integer
 * q = p(px, py) + k qk in Q32 (int64), where p = q0 + (px - px0) qx +
 * (py - py0) qy is computed with 16 more fraction bits and then floored,
 * plus, with jitter, floor(j qk / 2^16) for the pixel's hash j in
 * [0, 2^16) on every axis of more than one voxel (on a flat axis a sample
 * is inside only at q = 0 exactly, where the ray without jitter crosses
 * it): a function of (px, py, k) alone, the same number in every
 * macro-block and in both paths. Ownership (docs/RENDER.md section 2) is
 * tested on that number: the samples of a macro-block are those with
 * lo_q <= q <= hi_q on every axis, where lo_q = own_lo 2^32 and
 * hi_q = (own_hi + 1) 2^32 - 1, or (L - 1) 2^32 for the last macro-block of
 * the axis. These boxes tile the volume's box [0, L-1]^3 without overlap, so
 * every sample is taken exactly once. Along a ray the condition holds for a
 * contiguous range of k: it is estimated per ray (increments along the row,
 * conservative by one sample, and by one more for the jitter, which the
 * increments leave out), then trimmed with the exact test.
 *
 * Empty space. Classification leaves a bit mask of non-transparent voxels
 * per row, turned into cell masks (a cell is transparent when its 8 corners
 * are) and 4^3 bricks of cells (render_view.c); a walk jumps over a
 * transparent brick in one step (a lower bound of the samples left in it,
 * from 2^48 / |qk|) and steps over a transparent cell without stopping.
 * Samples skipped this way contribute exactly 0, so the image does not
 * depend on it. In MIP the bricks are skipped whose largest value cannot
 * raise the pixel.
 */
#ifndef DCTVOL_RENDER_RAY_H
#define DCTVOL_RENDER_RAY_H

#include <stdint.h>

#include "dctvol_render.h"

/* The current macro-block's level (0 when built with DCTVOL_NO_LOD, so
 * that the compiler drops the levels' code). */
#define DCTVOL__LVL(r) (DCTVOL_NO_LOD ? 0u : (r)->lvl)

/* For the walk's helpers, which the compilers otherwise may leave out of
 * line inside the paths' sample loops. */
#if defined(__GNUC__) || defined(__clang__)
#define DCTVOL__ALWAYS_INLINE static inline __attribute__((always_inline))
#else
#define DCTVOL__ALWAYS_INLINE static inline
#endif

/* A ray of the current row: its position at k = 0 and its k-bound estimates. */
typedef struct dctvol__ray {
    int64_t p[3];          /* q at k = 0, Q32: base + floor(low / 2^16) + jitter */
    int64_t base[3], low[3];
    int64_t ka[3], kb[3];  /* k of lo_q and of hi_q on linear axes (without jitter), Q16 */
    int32_t px, py;        /* the pixel, image coordinates */
} dctvol__ray;

/* floor(x / 2^16) without shifting a negative number. */
static inline int64_t dctvol__floor16(int64_t x)
{
    return x >= 0 ? x >> 16 : -(int64_t)((uint64_t)(-(x + 1)) >> 16) - 1;
}

/* n * 2^16 / d, truncated, for d != 0 and |d| < 2^46; saturated at +-2^52
 * when the quotient is far outside any ray's k range. */
static inline int64_t dctvol__div16(int64_t n, int64_t d)
{
    int64_t q = n / d, rem = n % d;
    if (q > ((int64_t)1 << 36))
        return (int64_t)1 << 52;
    if (q < -((int64_t)1 << 36))
        return -((int64_t)1 << 52);
    return q * 65536 + rem * 65536 / d;
}

/* The jitter of pixel (px, py), j in [0, 2^16) (j / 2^16 of a sample
 * spacing): the high half of a 32-bit integer hash of the coordinates
 * (docs/RENDER.md section 1 gives it; the test reference has its own copy). */
static inline uint32_t dctvol__jitter16(int32_t px, int32_t py)
{
    uint32_t h = (uint32_t)px * 0x9e3779b1u + (uint32_t)py * 0x85ebca77u;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return h >> 16;
}

/* p of the ray from base and low, plus the jitter. */
static inline void dctvol__ray_pos(const dctvol_renderer *r, dctvol__ray *ray)
{
    const int64_t j = r->jitter ? (int64_t)dctvol__jitter16(ray->px, ray->py) : 0;
    unsigned a;
    for (a = 0; a < 3; a++)
        ray->p[a] = ray->base[a] + dctvol__floor16(ray->low[a]) + dctvol__floor16(j * r->v.jq[a]);
}

/* Start a row at pixel (px, py). */
static inline void dctvol__ray_row(const dctvol_renderer *r, dctvol__ray *ray, int32_t px, int32_t py)
{
    unsigned a;
    ray->px = px;
    ray->py = py;
    for (a = 0; a < 3; a++) {
        const int64_t dx = (int64_t)px - r->v.px0, dy = (int64_t)py - r->v.py0;
        ray->base[a] = r->v.q0[a] + dx * r->v.qx[a] + dy * r->v.qy[a];
        ray->low[a] = r->v.q0l[a] + dx * r->v.qxl[a] + dy * r->v.qyl[a];
        if (r->v.kind[a] == 1) {
            const int64_t p = ray->base[a] + dctvol__floor16(ray->low[a]);
            ray->ka[a] = dctvol__div16(r->lo_q[a] - p, r->v.qk[a]);
            ray->kb[a] = dctvol__div16(r->hi_q[a] - p, r->v.qk[a]);
        } else {
            ray->ka[a] = ray->kb[a] = 0; /* unused, but dctvol__ray_next adds to them */
        }
    }
    dctvol__ray_pos(r, ray);
}

/* Move to the next pixel of the row. */
static inline void dctvol__ray_next(const dctvol_renderer *r, dctvol__ray *ray)
{
    unsigned a;
    ray->px++;
    for (a = 0; a < 3; a++) {
        ray->base[a] += r->v.qx[a];
        ray->low[a] += r->v.qxl[a];
        ray->ka[a] += r->v.gx[a];
        ray->kb[a] += r->v.gx[a];
    }
    dctvol__ray_pos(r, ray);
}

/* Exact ownership test of sample k of the ray. */
static inline int dctvol__ray_inside(const dctvol_renderer *r, const dctvol__ray *ray, int64_t k)
{
    unsigned a;
    for (a = 0; a < 3; a++) {
        int64_t q = ray->p[a] + k * r->v.qk[a];
        if (q < r->lo_q[a] || q > r->hi_q[a])
            return 0;
    }
    return 1;
}

/* The samples k0..k1 of the ray owned by the current macro-block; 0 if none. */
static inline int dctvol__ray_range(const dctvol_renderer *r, const dctvol__ray *ray, int32_t *k0, int32_t *k1)
{
    int64_t lo = -(int64_t)r->v.kmax * 65536, hi = (int64_t)r->v.kmax * 65536, a0, b0;
    unsigned a;
    for (a = 0; a < 3; a++) {
        switch (r->v.kind[a]) {
        case 0:
            if (ray->p[a] < r->lo_q[a] || ray->p[a] > r->hi_q[a])
                return 0;
            continue;
        case 1:
            a0 = ray->ka[a];
            b0 = ray->kb[a];
            break;
        default:
            a0 = dctvol__div16(r->lo_q[a] - ray->p[a], r->v.qk[a]);
            b0 = dctvol__div16(r->hi_q[a] - ray->p[a], r->v.qk[a]);
            break;
        }
        if (a0 > b0) {
            int64_t t = a0;
            a0 = b0;
            b0 = t;
        }
        if (a0 > lo)
            lo = a0;
        if (b0 < hi)
            hi = b0;
    }
    if (lo > hi + 3 * 65536)
        return 0;
    /* the jitter moves the bounds of linear axes down by less than one sample */
    lo = dctvol__floor16(lo) - 1 - (r->jitter ? 1 : 0);
    hi = dctvol__floor16(hi) + 1;
    if (lo < -(int64_t)r->v.kmax)
        lo = -(int64_t)r->v.kmax;
    if (hi > (int64_t)r->v.kmax)
        hi = r->v.kmax;
    while (lo <= hi && !dctvol__ray_inside(r, ray, lo))
        lo++;
    while (hi >= lo && !dctvol__ray_inside(r, ray, hi))
        hi--;
    if (lo > hi)
        return 0;
    *k0 = (int32_t)lo;
    *k1 = (int32_t)hi;
    return 1;
}

/* Samples a brick may skip from local position l (Q32 voxels, cells of
 * 2^(sh - 32) voxels) on one axis; a lower bound of the samples left inside
 * the 4^3 brick holding cell c. */
static inline int64_t dctvol__brick_left(int64_t l, uint32_t c, unsigned sh, int64_t qk, int64_t rq)
{
    int64_t d;
    if (qk > 0)
        d = ((int64_t)((c >> 2) + 1) << (sh + 2)) - l;
    else if (qk < 0)
        d = l - ((int64_t)(c >> 2) << (sh + 2));
    else
        return INT64_MAX;
    if (d <= 0)
        return 0;
    return (int64_t)(((uint64_t)d >> 16) * (uint64_t)rq >> 32);
}

/* ---- the walk along the owned samples of one ray ---- */

/* The current macro-block's constants of a walk, copied once per call of a
 * path so that they stay in registers. */
typedef struct dctvol__walker {
    int64_t qk0, qk1, qk2, rq0, rq1, rq2, o0, o1, o2; /* sample step, brick reciprocals, origin (Q32) */
    uint32_t c1x, c1y, c1z;                          /* last owned cell, local */
    unsigned sh;                                     /* 32 + level: a cell is 2^sh in Q32 */
} dctvol__walker;

/* The current sample of a walk: k, its local position l (Q32 voxels,
 * relative to the macro-block's origin, or at a level to the position of
 * its arrays' index 0: docs/RENDER.md section 8), its cell c (local, clamped to the owned cells)
 * and the cell's index i in the macro-block's voxel arrays. */
typedef struct dctvol__walk {
    int64_t k0, k, k1;     /* first, current and last owned sample */
    int64_t lx, ly, lz;
    uint32_t cx, cy, cz;
    int32_t i;
} dctvol__walk;

DCTVOL__ALWAYS_INLINE void dctvol__walker_init(const dctvol_renderer *r, dctvol__walker *g)
{
    g->qk0 = r->v.qk[0];
    g->qk1 = r->v.qk[1];
    g->qk2 = r->v.qk[2];
    g->rq0 = r->v.rq[0];
    g->rq1 = r->v.rq[1];
    g->rq2 = r->v.rq[2];
    g->o0 = DCTVOL__LVL(r) ? r->lv_org[0] : (int64_t)r->mb.origin[0] << 32;
    g->o1 = DCTVOL__LVL(r) ? r->lv_org[1] : (int64_t)r->mb.origin[1] << 32;
    g->o2 = DCTVOL__LVL(r) ? r->lv_org[2] : (int64_t)r->mb.origin[2] << 32;
    g->sh = 32 + DCTVOL__LVL(r);
    g->c1x = (uint32_t)r->c1[0];
    g->c1y = (uint32_t)r->c1[1];
    g->c1z = (uint32_t)r->c1[2];
}

/* Start the walk over the samples of the ray owned by the macro-block; 0 if
 * there are none. */
DCTVOL__ALWAYS_INLINE int dctvol__walk_begin(const dctvol_renderer *r, const dctvol__walker *g, const dctvol__ray *ray,
                                     dctvol__walk *w)
{
    int32_t k0, k1;
    if (!dctvol__ray_range(r, ray, &k0, &k1))
        return 0;
    w->k0 = w->k = k0;
    w->k1 = k1;
    w->lx = ray->p[0] + k0 * g->qk0 - g->o0;
    w->ly = ray->p[1] + k0 * g->qk1 - g->o1;
    w->lz = ray->p[2] + k0 * g->qk2 - g->o2;
    return 1;
}

/* Advance by m samples. */
DCTVOL__ALWAYS_INLINE void dctvol__walk_step(const dctvol__walker *g, dctvol__walk *w, int64_t m)
{
    w->k += m;
    w->lx += m * g->qk0;
    w->ly += m * g->qk1;
    w->lz += m * g->qk2;
}

/* The cell of the current sample (the last owned cell holds the samples on
 * the volume's far face). */
DCTVOL__ALWAYS_INLINE void dctvol__walk_cell(const dctvol__walker *g, dctvol__walk *w)
{
    const uint32_t cx = (uint32_t)((uint64_t)w->lx >> g->sh), cy = (uint32_t)((uint64_t)w->ly >> g->sh),
                   cz = (uint32_t)((uint64_t)w->lz >> g->sh);
    w->cx = cx > g->c1x ? g->c1x : cx;
    w->cy = cy > g->c1y ? g->c1y : cy;
    w->cz = cz > g->c1z ? g->c1z : cz;
}

/* Jump over the rest of the current sample's brick (at least one sample,
 * at most to the end of the segment). */
DCTVOL__ALWAYS_INLINE void dctvol__walk_skip_brick(const dctvol__walker *g, dctvol__walk *w)
{
    int64_t m = dctvol__brick_left(w->lx, w->cx, g->sh, g->qk0, g->rq0),
            m1 = dctvol__brick_left(w->ly, w->cy, g->sh, g->qk1, g->rq1),
            m2 = dctvol__brick_left(w->lz, w->cz, g->sh, g->qk2, g->rq2);
    m = m1 < m ? m1 : m;
    m = m2 < m ? m2 : m;
    m = m < 1 ? 1 : m > w->k1 - w->k + 1 ? w->k1 - w->k + 1 : m;
    dctvol__walk_step(g, w, m);
}

/* Composite: move to the first sample at or after the current one whose
 * cell is not transparent; 0 when the segment has none left. */
DCTVOL__ALWAYS_INLINE int dctvol__walk_next(const dctvol_renderer *r, const dctvol__walker *g, dctvol__walk *w)
{
    while (w->k <= w->k1) {
        dctvol__walk_cell(g, w);
        if (!((r->brick[(w->cz >> 2) * 8 + (w->cy >> 2)] >> (w->cx >> 2)) & 1u)) {
            dctvol__walk_skip_brick(g, w);
            continue;
        }
        if (!((r->mask[w->cz * DCTVOL_MB + w->cy] >> w->cx) & 1u)) {
            dctvol__walk_step(g, w, 1);
            continue;
        }
        w->i = ((int32_t)w->cz * DCTVOL_MB + (int32_t)w->cy) * DCTVOL_MB + (int32_t)w->cx;
        return 1;
    }
    return 0;
}

/* MIP: move to the first sample at or after the current one whose brick
 * holds a value above cur (r->bmax, in the path's 16-bit display values);
 * 0 when the segment has none left. */
DCTVOL__ALWAYS_INLINE int dctvol__walk_next_mip(const dctvol_renderer *r, const dctvol__walker *g, dctvol__walk *w,
                                        uint32_t cur)
{
    while (w->k <= w->k1) {
        dctvol__walk_cell(g, w);
        if (r->bmax[((w->cz >> 2) * 8 + (w->cy >> 2)) * 8 + (w->cx >> 2)] <= cur) {
            dctvol__walk_skip_brick(g, w);
            continue;
        }
        w->i = ((int32_t)w->cz * DCTVOL_MB + (int32_t)w->cy) * DCTVOL_MB + (int32_t)w->cx;
        return 1;
    }
    return 0;
}

/* The fraction of the current sample within its cell (of 2^sh in Q32),
 * Q(bits). */
DCTVOL__ALWAYS_INLINE uint32_t dctvol__frac(int64_t l, uint32_t c, unsigned sh, unsigned bits)
{
    return (uint32_t)((uint64_t)(l - ((int64_t)c << sh)) >> (sh - bits));
}

#endif /* DCTVOL_RENDER_RAY_H */
