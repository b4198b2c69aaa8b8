/*
 * render_internal.h - declarations shared by the renderer's modules (not
 * installed). Calls go one way, down this list, never up:
 *   render.c           the API and the macro-block driver (skipping, DC
 *                      approximation, the dispatch to a path);
 *   render_raw.c       uncompressed input into the same voxel buffer;
 *   render_float.c,    classification and ray segments of each path;
 *   render_fixed.c
 *   render_view.c      camera, order, footprints, cell and brick masks;
 *   render_classify.c  transfer-function checks and constants;
 *   render_ray.h       sample positions, ownership and the walk along a
 *                      ray's samples, shared by both paths (its comment
 *                      gives the sample model);
 *   render_fixmath.c   the integer-only numbers of the set-up;
 * and the leaf helpers defined in this header.
 *
 * Voxel storage of one macro-block (dctvol_renderer.w). vox (value - vmin)
 * starts at byte 102400; alpha (2 bytes a voxel) at byte 0, rgb (3 bytes) at
 * byte 65536. Classification runs up in z and writes the rgb of slice z, the
 * highest byte of which is 65536 + 3 (1024 z + 1023) + 2, while it still reads
 * vox slices z - 1 and up, the lowest byte of which is 102400 + 2048 (z - 1):
 * the first stays below the second for every z <= 31. So the classified
 * arrays may overlap vox, and the state is 64 KiB smaller.
 */
#ifndef DCTVOL_RENDER_INTERNAL_H
#define DCTVOL_RENDER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol_render.h"
#include "render_ray.h"

#define DCTVOL__RENDER_MAGIC 0x52445643u /* "CVDR" */

/* Q32 voxel positions */
#define DCTVOL__Q32 ((int64_t)1 << 32)

/* Per-block decisions kept in bact[]. */
#define DCTVOL__ACT_IDCT 0
#define DCTVOL__ACT_DC 1   /* DC approximation (not exact) */
#define DCTVOL__ACT_SKIP 2 /* provably transparent: mean, exact */

typedef char dctvol__overlay_check[offsetof(dctvol_renderer, w.v.vox) - offsetof(dctvol_renderer, w) == 102400 &&
                                           offsetof(dctvol_renderer, w.c.rgb) - offsetof(dctvol_renderer, w) == 65536
                                       ? 1
                                       : -1];

/* Pixels [x0, x1] x [y0, y1], inclusive, in image coordinates. */
typedef struct dctvol__rect {
    int32_t x0, x1, y0, y1;
} dctvol__rect;

/* 1 if every voxel value u (value - vmin) in [ulo, uhi] has g_map = 0. */
static inline int dctvol__zero_u(const dctvol_renderer *r, int32_t ulo, int32_t uhi)
{
    unsigned k;
    for (k = 0; k < r->nzero; k++)
        if (r->zlo[k] <= ulo && uhi <= r->zhi[k])
            return 1;
    return 0;
}

/* nz[x] = 1 for the voxels v0[0] <= x <= v1[0] of a row whose value is not
 * in a zero interval (the others are transparent); 0 if there is none.
 * Loops of fixed length 32, which compilers vectorize. */
static inline int dctvol__row_flags(const dctvol_renderer *r, const uint16_t *row, uint8_t nz[DCTVOL_MB])
{
    uint16_t lo = 65535, hi = 0;
    uint8_t any = 0;
    unsigned x, k;
    for (x = 0; x < DCTVOL_MB; x++) {
        uint16_t a = (uint16_t)(row[x] | (uint16_t)~r->rowmask[x]), b = (uint16_t)(row[x] & r->rowmask[x]);
        lo = a < lo ? a : lo;
        hi = b > hi ? b : hi;
    }
    if (dctvol__zero_u(r, lo, hi))
        return 0;
    for (x = 0; x < DCTVOL_MB; x++)
        nz[x] = (uint8_t)(r->rowmask[x] & 1u);
    for (k = 0; k < r->nzero; k++) {
        const uint16_t zl = (uint16_t)r->zlo[k], zh = (uint16_t)r->zhi[k];
        for (x = 0; x < DCTVOL_MB; x++)
            nz[x] &= (uint8_t)(row[x] < zl || row[x] > zh);
    }
    for (x = 0; x < DCTVOL_MB; x++)
        any |= nz[x];
    return any;
}

/* Stride of the accumulation buffer. */
static inline size_t dctvol__tile_stride(const dctvol_tile *t)
{
    return t->stride ? t->stride : t->width;
}

/* ---- render_fixmath.c: integer-only numbers for the set-up ---- */

/* m 2^e: m = 0 (e = 0) or 2^61 <= |m| < 2^62; every operation rounds to 62
 * bits (relative error below 2^-61). No floating point. */
typedef struct dctvol__xf {
    int64_t m;
    int32_t e;
} dctvol__xf;

/* The exact value of a float from its bit pattern; -1 for NaN or infinity. */
int dctvol__xf_f32(float f, dctvol__xf *out);
dctvol__xf dctvol__xf_i(int64_t v);           /* v */
dctvol__xf dctvol__xf_q(int64_t v, int frac); /* v / 2^frac */
dctvol__xf dctvol__xf_ldexp(dctvol__xf a, int k);
dctvol__xf dctvol__xf_neg(dctvol__xf a);
dctvol__xf dctvol__xf_abs(dctvol__xf a);
int dctvol__xf_sign(dctvol__xf a);
int dctvol__xf_cmp(dctvol__xf a, dctvol__xf b); /* exact: -1, 0, 1 */
dctvol__xf dctvol__xf_add(dctvol__xf a, dctvol__xf b);
dctvol__xf dctvol__xf_sub(dctvol__xf a, dctvol__xf b);
dctvol__xf dctvol__xf_mul(dctvol__xf a, dctvol__xf b);
dctvol__xf dctvol__xf_div(dctvol__xf a, dctvol__xf b); /* 0 if b = 0 */
dctvol__xf dctvol__xf_sqrt(dctvol__xf a);              /* 0 if a <= 0 */
/* to int64: floor, ceil, round half away from zero; saturated at +-(2^63-1) */
int64_t dctvol__xf_floor(dctvol__xf a);
int64_t dctvol__xf_ceil(dctvol__xf a);
int64_t dctvol__xf_round(dctvol__xf a);
/* sin and cos of an angle in degrees (absolute error below 2^-59) */
void dctvol__xf_sincos_deg(dctvol__xf deg, dctvol__xf *s, dctvol__xf *c);
dctvol__xf dctvol__xf_log2(dctvol__xf a);                 /* a > 0; absolute error below 2^-57 */
dctvol__xf dctvol__xf_exp2(dctvol__xf t);                 /* |t| < 2^20; relative error below 2^-57 */
dctvol__xf dctvol__xf_pow(dctvol__xf x, dctvol__xf s);    /* x >= 0, s >= 0 */

/* ---- render_view.c ---- */

/* Camera and view: validate, fill r->v, width, height, order; the rows R, U,
 * D of the rotation in rot and the step (units of the smallest spacing),
 * for the lights and the opacity correction. Integer arithmetic only. */
int dctvol__view_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam, dctvol__xf rot[9],
                      dctvol__xf *step);
/* Geometry of macro-block mb (no I/O): r->mb's geometry fields, cells,
 * sample region, corner and gradient steps. */
void dctvol__mb_setup(dctvol_renderer *r, uint32_t mb);
/* Pixels of the tile the current macro-block's region may cover; 0 if none. */
int dctvol__footprint(const dctvol_renderer *r, const dctvol_tile *t, dctvol__rect *rc);
/* 1 if every pixel of rc has terminated. */
int dctvol__all_terminated(const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *rc);
/* Cell and brick masks from the per-row voxel masks in r->mask. */
void dctvol__build_masks(dctvol_renderer *r);
/* Pixels of a macro-block's footprint whose rays may still take samples,
 * on a grid of at most 32 x 32 cells of cw = 2^sx x ch = 2^sy pixels: bit
 * cx of bits[cy] set when a pixel of cell (cx, cy) has not terminated (or
 * may not have). */
#define DCTVOL__LIVE_N 32
typedef struct dctvol__live {
    dctvol__rect rc;
    int32_t cw, ch;
    unsigned sx, sy;
    uint32_t bits[DCTVOL__LIVE_N];
} dctvol__live;
/* No cell of rc live yet. */
void dctvol__live_init(dctvol__live *lv, const dctvol__rect *rc);
/* The cells of s live, unread (pixels another thread may still change). */
void dctvol__live_mark(dctvol__live *lv, const dctvol__rect *s);
/* The cells of s with a pixel that has not terminated live (reads t). */
void dctvol__live_scan(dctvol__live *lv, const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *s);
/* Before classification: r->mask[z * 32 + y] = 1 for the voxel rows a ray
 * of a live cell of lv (NULL: every row) may read, else 0. */
void dctvol__live_rows(dctvol_renderer *r, const dctvol__live *lv);
/* MIP: r->bmax from vox. */
void dctvol__brick_max(dctvol_renderer *r);
/* MIP: 1 if no ray of rc that meets the region can change (m16: the largest
 * value the macro-block can show). */
int dctvol__mip_covered(const dctvol_renderer *r, const dctvol_tile *t, const dctvol__rect *rc, uint32_t m16);

/* ---- render_classify.c ---- */

/* Maps, zero intervals, lights: validate tf (DCTVOL_E_TF) and precompute. */
int dctvol__tf_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_transfer *tf, const dctvol__xf rot[9],
                    dctvol__xf step);
/* 1 if g_map is 0 at every value in [lo, hi] (values as stored). */
int dctvol__zero_range(const dctvol_renderer *r, int32_t lo, int32_t hi);

/* ---- render_float.c / render_fixed.c ---- */

#if !DCTVOL_NO_FLOAT
void dctvol__classify_float(dctvol_renderer *r);
void dctvol__segments_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc);
void dctvol__mip_float(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc);
uint32_t dctvol__mip_map_float(const dctvol_renderer *r, int32_t u);
#endif

void dctvol__fixed_tables(dctvol_renderer *r);
void dctvol__classify_fixed(dctvol_renderer *r);
void dctvol__segments_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc);
void dctvol__mip_fixed(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc);
uint32_t dctvol__mip_map_fixed(const dctvol_renderer *r, int32_t u);

/* ---- render_raw.c ---- */

/* Fill vox from the raw volume for the macro-block set up by mb_setup. */
int dctvol__raw_fill(dctvol_renderer *r, const dctvol_raw_volume *v);

/* ---- render.c ---- */

/* Classification of the macro-block in r->w.v.vox and everything a ray
 * segment needs (cell masks and the sample region shrunk to them; MIP: the
 * brick maxima as shown values); rc, the pixels its region may cover, is
 * narrowed. Only the voxel rows that rays of live pixels may read are
 * classified: those of lv, else with cull_done those of the pixels of rc in
 * t that have not terminated, else all. 0 when no pixel can change. */
int dctvol__mb_classify(dctvol_renderer *r, const dctvol_tile *t, dctvol__rect *rc, int cull_done,
                        const dctvol__live *lv);
/* The ray segments of the classified macro-block for the pixels of rc (any
 * sub-rectangle of the classified rc: each pixel's segment depends on the
 * pixel alone, so a macro-block may be traced a piece at a time). */
void dctvol__mb_segments(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc);
/* A macro-block up to classification: geometry and culling (cull_done: skip
 * it when every pixel of its footprint has terminated, or for MIP already
 * shows more than it can, reading the tile; 0: never read the tile),
 * index entry or cache entry, skipping, decoding or the cache's voxels,
 * classification (lv as dctvol__mb_classify's). 1 with rc set when it has
 * segments to trace, 0 when not, < 0 for an error of the decoder. */
int dctvol__mb_prepare(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, uint32_t mb,
                       const dctvol_tile *t, int cull_done, const dctvol__live *lv, dctvol__rect *rc);
/* The same for a macro-block of a raw volume. */
int dctvol__mb_prepare_raw(dctvol_renderer *r, const dctvol_raw_volume *v, uint32_t mb, const dctvol_tile *t,
                           int cull_done, const dctvol__live *lv, dctvol__rect *rc);
/* The same for a macro-block of a dctvol_decoded source (render.c): the raw
 * path, skipped on the union of the file's index ranges it meets. */
int dctvol__mb_prepare_decoded(dctvol_renderer *r, dctvol_decoded *d, uint32_t mb, const dctvol_tile *t,
                               int cull_done, const dctvol__live *lv, dctvol__rect *rc);
/* 0 if dec / v holds the volume r was set up for. */
int dctvol__match_decoder(const dctvol_renderer *r, const dctvol_decoder *dec);
int dctvol__match_raw(const dctvol_renderer *r, const dctvol_raw_volume *v);

/* ---- cache.c ---- */

#define DCTVOL__CACHE_CHUNK (DCTVOL_BLOCK_VOXELS * 2 + 24) /* one block's voxels, then its dctvol_block_stats */
#define DCTVOL__CACHE_NONE UINT32_MAX
typedef char dctvol__cache_chunk_check[sizeof(dctvol_block_stats) <= 24 ? 1 : -1];

/* Bind c to the file of in (and IDCT kind), emptying it if it held another. */
int dctvol__cache_bind(dctvol_mb_cache *c, const dctvol_info *in, unsigned idct);
/* The ready entry of mb, pinned (its index entry and exact-block mask
 * copied out), or DCTVOL__CACHE_NONE. */
uint32_t dctvol__cache_find(dctvol_mb_cache *c, uint32_t mb, dctvol_mb_info *mi, uint64_t *exact);
/* The chunks of a pinned entry, in block order; their number (0 for an
 * entry that holds the index entry only). */
uint32_t dctvol__cache_chunks(const dctvol_mb_cache *c, uint32_t h, uint8_t *chunk[DCTVOL_MB_BLOCKS]);
/* Unpin h (if not NONE) and count a hit or a miss. */
void dctvol__cache_release(dctvol_mb_cache *c, uint32_t h, int hit);
/* A new entry of nblocks chunks (0: the index entry only) for mb, pinned
 * and not yet visible (it replaces mb's old entry, which is dropped even if
 * the new one finds no room), or DCTVOL__CACHE_NONE when there is none. */
uint32_t dctvol__cache_reserve(dctvol_mb_cache *c, uint32_t mb, uint32_t nblocks);
/* Make a reserved entry visible and unpin it. */
void dctvol__cache_publish(dctvol_mb_cache *c, uint32_t h, const dctvol_mb_info *mi, uint64_t exact);

#endif /* DCTVOL_RENDER_INTERNAL_H */
