/*
 * render.c - the renderer's API: frame set-up, the macro-block driver with
 * exact skipping and the DC approximation (Yeo and Liu, Sections IV, VII and
 * VIII.C; docs/RENDER.md section 5), tiles and statistics.
 *
 * One macro-block of a compressed file goes through these steps, each of
 * which may end it early (docs/RENDER.md):
 *  1. its footprint on the tile, from the geometry alone: empty, or every
 *     pixel of it terminated -> culled, nothing read;
 *  2. its index entry: [vmin, vmax] fully transparent -> skipped;
 *  3. the blocks: each 8^3 block is inverse transformed, filled with its mean
 *     because it is provably transparent (exact), or filled with its mean by
 *     the (n, sd) DC approximation. The exact test needs the face
 *     neighbours' ranges when gradients or shading read across blocks; the
 *     decoder then runs twice (statistics, then values), but only when some
 *     block of the macro-block can be transparent at all;
 *  4. values to uint16 (value - vmin), classification, cell masks, rays.
 */
#include <string.h>

#include "internal.h"
#include "render_internal.h"

/*
 * The statistics pass of the exact skipping entropy-decodes a macro-block's
 * coded data a second time. It can pay only when the inverse transforms it
 * may save cost more: DCTVOL_RENDER_IDCT_BYTES is the number of coded bytes
 * the decoder entropy-decodes in the time of one block's inverse transform.
 * docs/ACCURACY.md: 94 MB/s of coded data, 60-660 ns per block (AVX2), i.e.
 * about 6-60 bytes; the default takes the middle. Raise it for processors
 * where the IDCT is costlier (no SIMD, no fast 64-bit multiplies).
 */
/*
 * DCTVOL_LOD_AUTO takes level floor(log2(voxels per pixel) + bias + knee),
 * clamped to 0..3: the knee, in 1/65536, moves the switch between levels
 * (0: level l from 2^l voxels per pixel; docs/ACCURACY.md, "Level of detail",
 * gives the measurements behind the default).
 */
#ifndef DCTVOL_LOD_KNEE_Q16
#define DCTVOL_LOD_KNEE_Q16 0
#endif

#ifndef DCTVOL_RENDER_IDCT_BYTES
#define DCTVOL_RENDER_IDCT_BYTES 32
#endif

/* f as a number, 0 if it is finite and within [lo, hi] (read as bits, no
 * floating-point arithmetic: docs/EMBEDDED.md) */
static int get_float(float f, dctvol__xf lo, dctvol__xf hi, dctvol__xf *out)
{
    if (dctvol__xf_f32(f, out) || dctvol__xf_cmp(*out, lo) < 0 || dctvol__xf_cmp(*out, hi) > 0)
        return -1;
    return 0;
}

static int check_info(const dctvol_info *in)
{
    unsigned a;
    uint64_t total = 1;
    dctvol__xf smin, smax, sp;
    (void)dctvol__xf_f32(DCTVOL_RENDER_SPACING_MIN, &smin);
    (void)dctvol__xf_f32(DCTVOL_RENDER_SPACING_MAX, &smax);
    if (in->type < DCTVOL_U8 || in->type > DCTVOL_I16 || in->bits < 1 ||
        in->bits > (in->type == DCTVOL_U8 ? 8u : 16u))
        return DCTVOL_E_ARG;
    /* format 2 (no overlap): a macro-block alone lacks the layers its
     * samples and gradients read across its faces; not rendered yet */
    if (dctvol_info_overlap(in) != DCTVOL_MB_OVERLAP)
        return DCTVOL_E_VERSION;
    for (a = 0; a < 3; a++) {
        /* spacing within 1e-12..1e12 keeps the float gradients (1 / spacing
         * per level) and their squares finite */
        if (in->dims[a] < 1 || in->dims[a] > DCTVOL_MAX_DIM || get_float(in->spacing[a], smin, smax, &sp))
            return DCTVOL_E_ARG;
        if (in->mb_count[a] != dctvol_mb_count(in->dims[a]))
            return DCTVOL_E_ARG;
        total *= in->mb_count[a];
    }
    if (total != in->mb_total || total > DCTVOL_MAX_MB)
        return DCTVOL_E_ARG;
    {
        int32_t shift, vmin, vmax;
        dctvol__range(in->type, in->bits, &shift, &vmin, &vmax);
        if (in->vmin != vmin || in->vmax != vmax)
            return DCTVOL_E_ARG;
    }
    return 0;
}

int dctvol_render_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam,
                       const dctvol_transfer *tf, const dctvol_render_opts *opts)
{
    static const dctvol_render_opts defaults = {DCTVOL_PATH_FLOAT, DCTVOL_TERMINATION_DEFAULT, 0, 0, 0.0f, 0,
                                                DCTVOL_JITTER_DEFAULT, 0, 0.0f};
    const dctvol__xf zero = dctvol__xf_i(0);
    dctvol__xf rot[9], step, term, sd = zero, bias;
    int err;
    unsigned a;

    if (!r)
        return DCTVOL_E_ARG;
    memset(r, 0, offsetof(dctvol_renderer, mb));
    if (!info || !cam || !tf)
        return DCTVOL_E_ARG;
    if ((err = check_info(info)) != 0)
        return err;
    r->opts = opts ? *opts : defaults;
#if DCTVOL_NO_FLOAT
    if (r->opts.path != DCTVOL_PATH_FIXED) /* the float path is compiled out */
        return DCTVOL_E_ARG;
#else
    if (r->opts.path != DCTVOL_PATH_FLOAT && r->opts.path != DCTVOL_PATH_FIXED)
        return DCTVOL_E_ARG;
#endif
    if (r->opts.jitter > DCTVOL_JITTER_OFF) /* r->jitter: dctvol__view_init, with the step */
        return DCTVOL_E_ARG;
    if (r->opts.lod > DCTVOL_LOD_AUTO || get_float(r->opts.lod_bias, dctvol__xf_i(-8), dctvol__xf_i(8), &bias))
        return DCTVOL_E_ARG;
#if DCTVOL_NO_LOD
    if (r->opts.lod != 0) /* the levels are compiled out */
        return DCTVOL_E_ARG;
#endif
    /* finite and >= 0 */
    if (dctvol__xf_f32(r->opts.termination, &term) || dctvol__xf_sign(term) < 0 ||
        (r->opts.dc_approx && get_float(r->opts.dc_sd, zero, dctvol__xf_q(1, -128), &sd)))
        return DCTVOL_E_ARG;
    if (dctvol__xf_sign(term) == 0) {
        r->opts.termination = DCTVOL_TERMINATION_DEFAULT;
        (void)dctvol__xf_f32(r->opts.termination, &term);
    }
    for (a = 0; a < 3; a++) {
        r->dims[a] = info->dims[a];
        r->mb_count[a] = info->mb_count[a];
    }
    r->mb_total = info->mb_total;
    r->type = info->type;
    r->bits = info->bits;
    r->vmin = info->vmin;
    r->vmax = info->vmax;
    r->path = r->opts.path;
    r->lod = 0;
    if ((err = dctvol__view_init(r, info, cam, rot, &step)) != 0)
        return err;
    /* the level of detail: asked for, or from the footprint (docs/RENDER.md
     * section 8); the step follows it, so the view is set up again */
    if (r->opts.lod == DCTVOL_LOD_AUTO) {
        int64_t l = (int64_t)r->lod_q16 + dctvol__xf_floor(dctvol__xf_ldexp(bias, 16)) + DCTVOL_LOD_KNEE_Q16;
        r->lod = l < 65536 ? 0u : l >= 3 * 65536 ? 3u : (unsigned)(l >> 16);
    } else {
        r->lod = r->opts.lod;
    }
    if (r->lod > 0 && (err = dctvol__view_init(r, info, cam, rot, &step)) != 0)
        return err;
    if ((err = dctvol__tf_init(r, info, tf, rot, step)) != 0)
        return err;
    if (r->path == DCTVOL_PATH_FIXED)
        dctvol__fixed_tables(r);

    if (dctvol__xf_cmp(term, dctvol__xf_i(1)) >= 0) {
        r->term16 = 65536;
        r->term24 = UINT32_MAX;
#if !DCTVOL_NO_FLOAT
        r->term = 2.0f;
#endif
    } else {
        r->term16 = (uint32_t)dctvol__xf_ceil(dctvol__xf_mul(term, dctvol__xf_i(65535)));
        r->term24 = (uint32_t)dctvol__xf_ceil(dctvol__xf_ldexp(term, 24));
#if !DCTVOL_NO_FLOAT
        r->term = r->opts.termination;
#endif
    }
    /* dc_sd checked only with dc_approx */
    sd = r->opts.dc_approx ? dctvol__xf_ldexp(sd, 8) : zero;
    r->dc_sd_q8 = dctvol__xf_cmp(sd, dctvol__xf_i(4294967295)) >= 0 ? UINT32_MAX
                  : dctvol__xf_sign(sd) > 0                          ? (uint32_t)dctvol__xf_floor(sd)
                                                                    : 0;
    r->stats.mb_total = r->mb_total;
    /* Sampling reads the classified colour at all 8 corners of a cell, those
     * of transparent voxels with weight 0, but classification writes it only
     * where the opacity is not 0: clear the voxel storage once, so that a
     * renderer placed in uninitialised memory (malloc) never reads
     * uninitialised bytes. The picture does not depend on them. */
    memset(&r->w, 0, sizeof r->w);
    r->magic = DCTVOL__RENDER_MAGIC;
    return 0;
}

int dctvol_tile_clear(dctvol_tile *t)
{
    size_t stride, y;
    if (!t || !t->rgba || t->width < 1 || t->height < 1)
        return DCTVOL_E_ARG;
    stride = dctvol__tile_stride(t);
    if (stride < t->width)
        return DCTVOL_E_ARG;
    for (y = 0; y < t->height; y++)
        memset(t->rgba + y * stride * 4, 0, (size_t)t->width * 4 * sizeof(uint16_t));
    return 0;
}

static int check_tile(const dctvol_renderer *r, const dctvol_tile *t)
{
    if (!t || !t->rgba || t->width < 1 || t->height < 1 || dctvol__tile_stride(t) < t->width)
        return DCTVOL_E_ARG;
    if (t->x0 >= r->width || t->width > r->width - t->x0 || t->y0 >= r->height || t->height > r->height - t->y0)
        return DCTVOL_E_ARG;
    return 0;
}

int dctvol_render_get_stats(const dctvol_renderer *r, dctvol_render_stats *out)
{
    if (!r || !out || r->magic != DCTVOL__RENDER_MAGIC)
        return DCTVOL_E_ARG;
    *out = r->stats;
    return 0;
}

int dctvol_render_finish(const dctvol_renderer *r, const dctvol_tile *tile, uint8_t *rgba8, size_t stride)
{
    size_t ts, y, x;
    if (!r || r->magic != DCTVOL__RENDER_MAGIC || !rgba8 || check_tile(r, tile) != 0)
        return DCTVOL_E_ARG;
    if (stride < (size_t)tile->width * 4)
        return DCTVOL_E_ARG;
    ts = dctvol__tile_stride(tile);
    for (y = 0; y < tile->height; y++) {
        const uint16_t *s = tile->rgba + y * ts * 4;
        uint8_t *d = rgba8 + y * stride;
        for (x = 0; x < (size_t)tile->width * 4; x++)
            d[x] = (uint8_t)(((uint32_t)s[x] * 255u + 32767u) / 65535u);
    }
    return 0;
}

/* ---- one macro-block ------------------------------------------------------------ */

/*
 * Shrink the sample region to the box of the cells that are not transparent
 * (the samples left out contribute exactly nothing) and the footprint with
 * it. 0 if every cell is transparent.
 */
static int shrink_region(dctvol_renderer *r, const dctvol_tile *t, dctvol__rect *rc)
{
    int32_t y, z, lo[3] = {DCTVOL_MB, DCTVOL_MB, DCTVOL_MB}, hi[3] = {-1, -1, -1};
    uint32_t any = 0;
    unsigned a;
    dctvol__rect s;
    for (z = r->c0[2]; z <= r->c1[2]; z++)
        for (y = r->c0[1]; y <= r->c1[1]; y++) {
            uint32_t m = r->mask[z * DCTVOL_MB + y];
            if (!m)
                continue;
            any |= m;
            lo[1] = y < lo[1] ? y : lo[1];
            hi[1] = y > hi[1] ? y : hi[1];
            lo[2] = z < lo[2] ? z : lo[2];
            hi[2] = z > hi[2] ? z : hi[2];
        }
    if (!any)
        return 0;
    for (lo[0] = 0; !((any >> lo[0]) & 1u); lo[0]++)
        ;
    for (hi[0] = DCTVOL_MB - 1; !((any >> hi[0]) & 1u); hi[0]--)
        ;
    for (a = 0; a < 3; a++) {
        /* the cells' positions: voxels of the macro-block, or at a level
         * 2^(32 + level) apart from lv_org (Q32) */
        const unsigned sh = 32 + DCTVOL__LVL(r);
        const int64_t org = DCTVOL__LVL(r) ? r->lv_org[a] : (int64_t)r->mb.origin[a] << 32;
        if (lo[a] > r->c0[a])
            r->lo_q[a] = org + ((int64_t)lo[a] << sh);
        if (hi[a] < r->c1[a])
            r->hi_q[a] = org + ((int64_t)(hi[a] + 1) << sh) - 1;
    }
    if (!dctvol__footprint(r, t, &s))
        return 0;
    rc->x0 = s.x0 > rc->x0 ? s.x0 : rc->x0;
    rc->y0 = s.y0 > rc->y0 ? s.y0 : rc->y0;
    rc->x1 = s.x1 < rc->x1 ? s.x1 : rc->x1;
    rc->y1 = s.y1 < rc->y1 ? s.y1 : rc->y1;
    return rc->x0 <= rc->x1 && rc->y0 <= rc->y1;
}

int dctvol__mb_classify(dctvol_renderer *r, const dctvol_tile *t, dctvol__rect *rc, int cull_done,
                        const dctvol__live *lv)
{
    dctvol__live own;
    if (r->mode == DCTVOL_MODE_MIP) {
        unsigned b;
        dctvol__brick_max(r);
        /* the bricks' largest voxels as the values they show, for the tests
         * of the MIP loops (monotone maps: the largest stays the largest) */
        for (b = 0; b < 512; b++)
#if !DCTVOL_NO_FLOAT
            r->bmax[b] = (uint16_t)(r->path != DCTVOL_PATH_FIXED ? dctvol__mip_map_float(r, r->bmax[b])
                                                                 : dctvol__mip_map_fixed(r, r->bmax[b]));
#else
            r->bmax[b] = (uint16_t)dctvol__mip_map_fixed(r, r->bmax[b]);
#endif
        return 1;
    }
    if (r->opts.no_skip) /* every row, as a reference for the tests */
        lv = NULL;
    else if (!lv && cull_done && r->term16 <= 65535) {
        dctvol__live_init(&own, rc);
        dctvol__live_scan(&own, r, t, rc);
        lv = &own;
    }
    dctvol__live_rows(r, lv);
#if !DCTVOL_NO_FLOAT
    if (r->path != DCTVOL_PATH_FIXED)
        dctvol__classify_float(r);
    else
#endif
        dctvol__classify_fixed(r);
    dctvol__build_masks(r);
    return shrink_region(r, t, rc);
}

void dctvol__mb_segments(dctvol_renderer *r, dctvol_tile *t, const dctvol__rect *rc)
{
    if (r->mode == DCTVOL_MODE_MIP) {
#if !DCTVOL_NO_FLOAT
        if (r->path != DCTVOL_PATH_FIXED) {
            dctvol__mip_float(r, t, rc);
            return;
        }
#endif
        dctvol__mip_fixed(r, t, rc);
        return;
    }
#if !DCTVOL_NO_FLOAT
    if (r->path != DCTVOL_PATH_FIXED)
        dctvol__segments_float(r, t, rc);
    else
#endif
        dctvol__segments_fixed(r, t, rc);
}

/* The value the decoder fills a block with (its rounded, clamped mean). */
static int32_t block_mean(const dctvol_renderer *r, const dctvol_block_stats *st)
{
    int64_t m = st->mean_q8 >= 0 ? (st->mean_q8 + 128) / 256 : -((-(int64_t)st->mean_q8 + 127) / 256);
    return (int32_t)(m < r->vmin ? r->vmin : m > r->vmax ? r->vmax : m);
}

/* Every value the block decodes to, and its mean, has g_map = 0. */
static int block_transparent(const dctvol_renderer *r, const dctvol_block_stats *st)
{
    int32_t lo = st->lo, hi = st->hi, m = block_mean(r, st);
    if (r->mb_exact) {
        int32_t l2 = lo > r->mb.vmin ? lo : r->mb.vmin, h2 = hi < r->mb.vmax ? hi : r->mb.vmax;
        if (l2 <= h2) {
            lo = l2;
            hi = h2;
        }
    }
    lo = m < lo ? m : lo;
    hi = m > hi ? m : hi;
    return dctvol__zero_range(r, lo, hi);
}

static int dc_ok(const dctvol_renderer *r, const dctvol_block_stats *st)
{
    return r->opts.dc_approx && st->last_nz <= r->opts.dc_n && st->sd_q8 <= r->dc_sd_q8;
}

/* Single-pass decisions: exact skipping needs no neighbours, or is off. */
static int skip_single(const dctvol_renderer *r)
{
    return r->mode == DCTVOL_MODE_COMPOSITE && !r->opts.no_skip && !r->gw && !r->shade;
}

/* The decision for block b from its statistics, without the two-pass
 * plan: exact skipping that needs no neighbours, else the DC approximation. */
static unsigned single_action(const dctvol_renderer *r, const dctvol_block_stats *st)
{
    if (skip_single(r) && block_transparent(r, st))
        return DCTVOL__ACT_SKIP;
    return dc_ok(r, st) ? DCTVOL__ACT_DC : DCTVOL__ACT_IDCT;
}

/* dctvol_block_fn of the decoder: the statistics and the decision of each
 * block are kept (bstats, bact) for the cache. */
static unsigned decide(void *ctx, unsigned b, const dctvol_block_stats *st)
{
    dctvol_renderer *r = (dctvol_renderer *)ctx;
    unsigned act = r->two_pass ? r->bact[b] : single_action(r, st);
    r->bstats[b] = *st;
    r->bact[b] = (uint8_t)act;
    if (act == DCTVOL__ACT_IDCT) {
        r->stats.blocks_idct++;
        return DCTVOL_BLOCK_IDCT;
    }
    if (act == DCTVOL__ACT_SKIP)
        r->stats.blocks_skipped++;
    else
        r->stats.blocks_dc++;
    return DCTVOL_BLOCK_MEAN;
}

/* Decisions of the two-pass mode from the statistics in r->bstats. */
static void plan_blocks(dctvol_renderer *r)
{
    const unsigned nx = r->mb.size[0] / 8, ny = r->mb.size[1] / 8, nz = r->mb.size[2] / 8;
    uint8_t tr[DCTVOL_MB_BLOCKS] = {0}; /* all set below (blocks = nx ny nz); zeroed for the analyzers */
    unsigned bx, by, bz, b;
    for (b = 0; b < r->mb.blocks; b++)
        tr[b] = (uint8_t)block_transparent(r, &r->bstats[b]);
    for (bz = 0, b = 0; bz < nz; bz++)
        for (by = 0; by < ny; by++)
            for (bx = 0; bx < nx; bx++, b++) {
                int ok = tr[b];
                if (ok && bx > 0 && !tr[b - 1])
                    ok = 0;
                if (ok && bx + 1 < nx && !tr[b + 1])
                    ok = 0;
                if (ok && by > 0 && !tr[b - nx])
                    ok = 0;
                if (ok && by + 1 < ny && !tr[b + nx])
                    ok = 0;
                if (ok && bz > 0 && !tr[b - nx * ny])
                    ok = 0;
                if (ok && bz + 1 < nz && !tr[b + nx * ny])
                    ok = 0;
                r->bact[b] = ok ? DCTVOL__ACT_SKIP : dc_ok(r, &r->bstats[b]) ? DCTVOL__ACT_DC : DCTVOL__ACT_IDCT;
            }
}

/* The decoded macro-block (file type, in vox's storage) as value - vmin. */
static void to_u16(dctvol_renderer *r)
{
    uint16_t *v = r->w.v.vox;
    size_t i;
    if (r->type == DCTVOL_U8) {
        const unsigned char *b = (const unsigned char *)v;
        for (i = DCTVOL_MB_VOXELS; i-- > 0;)
            v[i] = b[i];
    } else if (r->type == DCTVOL_I16) {
        const uint16_t half = (uint16_t)(1u << (r->bits - 1));
        for (i = 0; i < DCTVOL_MB_VOXELS; i++)
            v[i] = (uint16_t)(v[i] + half);
    }
}

static int check_ready(const dctvol_renderer *r, uint32_t mb, const dctvol_tile *t)
{
    if (!r || r->magic != DCTVOL__RENDER_MAGIC)
        return DCTVOL_E_ARG;
    if (mb >= r->mb_total)
        return DCTVOL_E_MB;
    return check_tile(r, t);
}

/* Step 1 (geometry, culling) of a macro-block; 1 when it must be read. */
static int mb_begin(dctvol_renderer *r, uint32_t mb, const dctvol_tile *t, int cull_done, dctvol__rect *rc)
{
    dctvol__mb_setup(r, mb);
    if (!dctvol__footprint(r, t, rc) ||
        (cull_done && r->mode == DCTVOL_MODE_COMPOSITE && dctvol__all_terminated(r, t, rc))) {
        r->stats.mb_culled++;
        return 0;
    }
    return 1;
}

int dctvol__match_decoder(const dctvol_renderer *r, const dctvol_decoder *dec)
{
    dctvol_info in;
    if (dctvol_decoder_info(dec, &in) != 0)
        return DCTVOL_E_STATE;
    if (in.dims[0] != r->dims[0] || in.dims[1] != r->dims[1] || in.dims[2] != r->dims[2] || in.type != r->type ||
        in.bits != r->bits)
        return DCTVOL_E_ARG;
    return 0;
}

/* Step 2 on the index entry in r->mb: 1 when the macro-block is skipped
 * (fully transparent) or cannot change any pixel (MIP). */
static int mb_skipped(dctvol_renderer *r, const dctvol_tile *t, int cull_done, const dctvol__rect *rc)
{
    if (r->mode == DCTVOL_MODE_COMPOSITE && !r->opts.no_skip && r->mb_exact &&
        dctvol__zero_range(r, r->mb.vmin, r->mb.vmax)) {
        r->stats.mb_skipped++;
        return 1;
    }
    if (r->mode == DCTVOL_MODE_MIP && r->mb_exact && cull_done) {
        int32_t u = r->mb.vmax - r->vmin;
#if DCTVOL_NO_FLOAT
        uint32_t m16 = dctvol__mip_map_fixed(r, u);
#else
        uint32_t m16 = r->path == DCTVOL_PATH_FIXED ? dctvol__mip_map_fixed(r, u) : dctvol__mip_map_float(r, u);
#endif
        if (dctvol__mip_covered(r, t, rc, m16)) {
            r->stats.mb_culled++;
            return 1;
        }
    }
    return 0;
}

/* Whether the exact skipping of the blocks needs the two-pass plan (the
 * face neighbours' ranges) and it can pay. */
static int want_two_pass(const dctvol_renderer *r)
{
    int32_t ulo = r->mb.vmin - r->vmin, uhi = r->mb.vmax - r->vmin;
    unsigned k;
    int any = 0;
    if (r->mode != DCTVOL_MODE_COMPOSITE || r->opts.no_skip || skip_single(r) || !r->mb_exact)
        return 0;
    /* can any block be transparent? only if a zero interval meets [vmin, vmax] */
    for (k = 0; k < r->nzero; k++)
        if (r->zlo[k] <= uhi && r->zhi[k] >= ulo)
            any = 1;
    /* ... and only if the pass costs less than the inverse transforms it
     * could save at best */
    return any && (uint64_t)r->mb.ac_size + r->mb.dc_size < (uint64_t)r->mb.blocks * DCTVOL_RENDER_IDCT_BYTES;
}

/* Origin of block b (raster order, x fastest) in vox. */
static size_t block_at(const dctvol_renderer *r, unsigned b)
{
    const unsigned nx = r->mb.size[0] / 8, ny = r->mb.size[1] / 8;
    const unsigned bx = b % nx, by = b / nx % ny, bz = b / (nx * ny);
    return ((size_t)(8 * bz) * DCTVOL_MB + 8 * by) * DCTVOL_MB + 8 * bx;
}

/*
 * The macro-block from a cache entry h (pinned), if it serves this frame:
 * the decisions are made from its statistics exactly as from the decoder's,
 * and every block to be inverse transformed must hold decoded voxels; the
 * others get the mean the decoder would fill them with. 1 if served.
 */
static int from_cache(dctvol_renderer *r, dctvol_mb_cache *c, uint32_t h, uint64_t exact)
{
    uint8_t *chunk[DCTVOL_MB_BLOCKS];
    unsigned b;
    int decisions = r->two_pass || r->opts.dc_approx || skip_single(r);
    /* an entry of the index entry only, kept for a macro-block a frame
     * skipped: MIP's culling of covered macro-blocks depends on the view,
     * so a later frame may need its voxels */
    if (dctvol__cache_chunks(c, h, chunk) != r->mb.blocks)
        return 0;
    for (b = 0; b < r->mb.blocks; b++)
        memcpy(&r->bstats[b], chunk[b] + DCTVOL_BLOCK_VOXELS * 2, sizeof r->bstats[b]);
    if (r->two_pass)
        plan_blocks(r);
    for (b = 0; b < r->mb.blocks; b++) {
        if (!r->two_pass)
            r->bact[b] = (uint8_t)(decisions ? single_action(r, &r->bstats[b]) : DCTVOL__ACT_IDCT);
        if (r->bact[b] == DCTVOL__ACT_IDCT && !((exact >> b) & 1u))
            return 0;
    }
    for (b = 0; b < r->mb.blocks; b++) {
        uint16_t *d = r->w.v.vox + block_at(r, b);
        unsigned y, z, x;
        if (r->bact[b] == DCTVOL__ACT_IDCT) {
            const uint16_t *s = (const uint16_t *)(const void *)chunk[b];
            for (z = 0; z < 8; z++)
                for (y = 0; y < 8; y++)
                    memcpy(d + (z * DCTVOL_MB + y) * DCTVOL_MB, s + (z * 8 + y) * 8, 8 * sizeof *s);
        } else {
            const uint16_t m = (uint16_t)(block_mean(r, &r->bstats[b]) - r->vmin);
            for (z = 0; z < 8; z++)
                for (y = 0; y < 8; y++)
                    for (x = 0; x < 8; x++)
                        d[(z * DCTVOL_MB + y) * DCTVOL_MB + x] = m;
        }
    }
    return 1;
}

/* Keep the decoded macro-block (vox, bstats, bact) in the cache. */
static void to_cache(const dctvol_renderer *r, dctvol_mb_cache *c, uint32_t mb)
{
    uint8_t *chunk[DCTVOL_MB_BLOCKS];
    uint64_t exact = 0;
    uint32_t h = dctvol__cache_reserve(c, mb, r->mb.blocks);
    unsigned b, y, z;
    if (h == DCTVOL__CACHE_NONE)
        return;
    dctvol__cache_chunks(c, h, chunk);
    for (b = 0; b < r->mb.blocks; b++) {
        const uint16_t *s = r->w.v.vox + block_at(r, b);
        uint16_t *d = (uint16_t *)(void *)chunk[b];
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++)
                memcpy(d + (z * 8 + y) * 8, s + (z * DCTVOL_MB + y) * DCTVOL_MB, 8 * sizeof *s);
        memcpy(chunk[b] + DCTVOL_BLOCK_VOXELS * 2, &r->bstats[b], sizeof r->bstats[b]);
        if (r->bact[b] == DCTVOL__ACT_IDCT)
            exact |= (uint64_t)1 << b;
    }
    dctvol__cache_publish(c, h, &r->mb, exact);
}

#if !DCTVOL_NO_LOD
/*
 * The macro-block at level r->lvl > 0 into vox as value - vmin (what
 * to_u16 makes of a full macro-block): its cells (level_setup's arrays,
 * lib/render_view.c) decoded by dctvol_decode_mb_level into the opacity
 * storage, which classification overwrites later, then spread to vox's
 * layout with the copies of the outermost cells at the volume's faces.
 */
static int level_fill(dctvol_renderer *r, dctvol_decoder *dec)
{
    void *cells = r->w.c.alpha;
    uint32_t g0[3], n[3], D[3], x, y, z;
    const unsigned bpv = r->type == DCTVOL_U8 ? 1u : 2u;
    /* i16: value - vmin = value + 2^(bits-1), as to_u16 */
    const uint16_t half = r->type == DCTVOL_I16 ? (uint16_t)(1u << (r->bits - 1)) : 0u;
    unsigned a;
    int err;
    for (a = 0; a < 3; a++) {
        int32_t lo = r->lv_g0[a] < 0 ? 0 : r->lv_g0[a], hi = r->lv_g0[a] + r->lv_n[a] - 1;
        D[a] = dctvol_level_dim(r->dims[a], r->lvl);
        hi = hi > (int32_t)D[a] - 1 ? (int32_t)D[a] - 1 : hi;
        g0[a] = (uint32_t)lo;
        n[a] = (uint32_t)(hi - lo + 1);
    }
    if ((err = dctvol_decode_mb_level(dec, r->mb_no, r->lvl, g0, n, cells, sizeof r->w.c.alpha)) != 0)
        return err;
    for (z = 0; z < (uint32_t)r->lv_n[2]; z++)
        for (y = 0; y < (uint32_t)r->lv_n[1]; y++)
            for (x = 0; x < (uint32_t)r->lv_n[0]; x++) {
                const uint32_t b[3] = {x, y, z};
                uint32_t s[3];
                size_t from, to = ((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + x;
                for (a = 0; a < 3; a++) {
                    int64_t g = (int64_t)r->lv_g0[a] + b[a];
                    g = g < 0 ? 0 : g > (int64_t)D[a] - 1 ? (int64_t)D[a] - 1 : g; /* the copies */
                    s[a] = (uint32_t)(g - g0[a]);
                }
                from = ((size_t)s[2] * n[1] + s[1]) * n[0] + s[0];
                if (bpv == 1)
                    r->w.v.vox[to] = ((const uint8_t *)cells)[from];
                else
                    r->w.v.vox[to] = (uint16_t)(((const uint16_t *)cells)[from] + half);
            }
    return 0;
}

#endif /* !DCTVOL_NO_LOD */

int dctvol__mb_prepare(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, uint32_t mb,
                       const dctvol_tile *t, int cull_done, const dctvol__live *lv, dctvol__rect *rc)
{
    uint64_t b0 = dctvol_decoder_bytes_read(dec), exact = 0;
    uint32_t h = DCTVOL__CACHE_NONE;
    int err, decisions;
    if (DCTVOL__LVL(r))
        c = NULL; /* the cache holds full-resolution voxels */
    if (!mb_begin(r, mb, t, cull_done, rc))
        return 0;
    if (c) {
        if ((err = dctvol__cache_bind(c, &dec->info, dec->idct)) != 0)
            return err;
        h = dctvol__cache_find(c, mb, &r->mb, &exact);
    }
    if (h == DCTVOL__CACHE_NONE) {
        /* keep the geometry of mb_setup; take the entry's ranges and offsets */
        dctvol_mb_info mi;
        err = dctvol_mb_info_get(dec, mb, &mi);
        r->stats.bytes_read += dctvol_decoder_bytes_read(dec) - b0;
        if (err)
            return err;
        r->mb = mi;
    }
    /* ranges of the index and of the block statistics bound the decoded
     * values only with the accurate IDCT */
    r->mb_exact = dec->idct == DCTVOL_IDCT_ACCURATE;
    if (mb_skipped(r, t, cull_done, rc)) {
        if (h != DCTVOL__CACHE_NONE) {
            dctvol__cache_release(c, h, 1);
        } else if (c) {
            /* keep its index entry: the next frame need not read it */
            uint32_t e = dctvol__cache_reserve(c, mb, 0);
            if (e != DCTVOL__CACHE_NONE)
                dctvol__cache_publish(c, e, &r->mb, 0);
        }
        return 0;
    }
#if !DCTVOL_NO_LOD
    if (r->lvl) {
        /* a level: no block decisions (the level is the approximation);
         * its values lie in the index range, so the skipping above held */
        b0 = dctvol_decoder_bytes_read(dec);
        err = level_fill(r, dec);
        r->stats.bytes_read += dctvol_decoder_bytes_read(dec) - b0;
        if (err)
            return err;
        r->stats.mb_rendered++;
        r->stats.mb_lod++;
        return dctvol__mb_classify(r, t, rc, cull_done, lv);
    }
#endif
    r->two_pass = want_two_pass(r);
    if (h != DCTVOL__CACHE_NONE) {
        int served = from_cache(r, c, h, exact);
        dctvol__cache_release(c, h, served);
        if (served) {
            r->stats.mb_cached++;
            r->stats.mb_rendered++;
            return dctvol__mb_classify(r, t, rc, cull_done, lv);
        }
    } else if (c) {
        dctvol__cache_release(c, DCTVOL__CACHE_NONE, 0);
    }
    b0 = dctvol_decoder_bytes_read(dec);
    err = 0;
    if (r->two_pass && (err = dctvol_mb_block_stats(dec, mb, r->bstats, DCTVOL_MB_BLOCKS)) == 0)
        plan_blocks(r);
    if (!err) {
        /* without decisions to make (and nothing to keep), the decoder need
         * not compute statistics */
        decisions = r->two_pass || r->opts.dc_approx || skip_single(r) || c != NULL;
        err = dctvol_decode_mb_ex(dec, mb, r->w.v.vox, sizeof r->w.v.vox, decisions ? decide : NULL, r);
        if (!err && !decisions)
            r->stats.blocks_idct += r->mb.blocks;
    }
    r->stats.bytes_read += dctvol_decoder_bytes_read(dec) - b0;
    if (err)
        return err;
    to_u16(r);
    if (c)
        to_cache(r, c, mb);
    r->stats.mb_rendered++;
    return dctvol__mb_classify(r, t, rc, cull_done, lv);
}

static int render_mb(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, uint32_t mb, dctvol_tile *t)
{
    dctvol__rect rc;
    int n;
    r->lvl = r->lod;
    n = dctvol__mb_prepare(r, dec, c, mb, t, 1, NULL, &rc);
    if (n > 0)
        dctvol__mb_segments(r, t, &rc);
    return n < 0 ? n : 0;
}

int dctvol_render_mb_cached(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, uint32_t mb,
                            dctvol_tile *tile)
{
    int err = check_ready(r, mb, tile);
    if (err)
        return err;
    if (!dec)
        return DCTVOL_E_ARG;
    if ((err = dctvol__match_decoder(r, dec)) != 0)
        return err;
    return render_mb(r, dec, c, mb, tile);
}

int dctvol_render_cached(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, dctvol_tile *tile)
{
    uint32_t k;
    int err = check_ready(r, 0, tile);
    if (err)
        return err;
    if (!dec)
        return DCTVOL_E_ARG;
    if ((err = dctvol__match_decoder(r, dec)) != 0)
        return err;
    for (k = 0; k < r->mb_total; k++)
        if ((err = render_mb(r, dec, c, dctvol_render_order_at(r, k), tile)) != 0)
            return err;
    return 0;
}

int dctvol_render_mb(dctvol_renderer *r, dctvol_decoder *dec, uint32_t mb, dctvol_tile *tile)
{
    return dctvol_render_mb_cached(r, dec, NULL, mb, tile);
}

unsigned dctvol_render_lod(const dctvol_renderer *r)
{
    return r && r->magic == DCTVOL__RENDER_MAGIC ? r->lod : 0u;
}

int dctvol_render_mb_level(dctvol_renderer *r, dctvol_decoder *dec, uint32_t mb, unsigned level, dctvol_tile *tile)
{
    dctvol__rect rc;
    int n, err = check_ready(r, mb, tile);
    if (err)
        return err;
    if (!dec || level >= DCTVOL_LOD_LEVELS || (DCTVOL_NO_LOD && level != 0))
        return DCTVOL_E_ARG;
    if ((err = dctvol__match_decoder(r, dec)) != 0)
        return err;
    r->lvl = level;
    n = dctvol__mb_prepare(r, dec, NULL, mb, tile, 1, NULL, &rc);
    if (n > 0)
        dctvol__mb_segments(r, tile, &rc);
    return n < 0 ? n : 0;
}

int dctvol_render(dctvol_renderer *r, dctvol_decoder *dec, dctvol_tile *tile)
{
    return dctvol_render_cached(r, dec, NULL, tile);
}

/* ---- raw volumes (render_raw.c fills vox), and decoded ones (format 2) ---------- */

/*
 * A macro-block of the raw volume v: geometry, culling, filling, classifying.
 * With d (v then reads d's decoded volume, a format 2 file's) it is first
 * skipped as dctvol__mb_prepare would skip it, on the union of the file's
 * index ranges it meets, when those bound its voxels (the lossy layer, the
 * accurate IDCT).
 */
static int raw_prepare(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_decoded *d, uint32_t mb,
                       const dctvol_tile *t, int cull_done, const dctvol__live *lv, dctvol__rect *rc)
{
    int err;
    r->lvl = 0; /* no levels: the raw or decoded voxels, at the frame's step */
    if (!mb_begin(r, mb, t, cull_done, rc))
        return 0;
    r->mb_exact = d && !d->res && d->dec->idct == DCTVOL_IDCT_ACCURATE;
    if (r->mb_exact) {
        uint32_t lo[3], hi[3];
        unsigned a;
        uint64_t b0 = dctvol_decoder_bytes_read(d->dec);
        for (a = 0; a < 3; a++) {
            lo[a] = r->mb.origin[a];
            hi[a] = r->mb.origin[a] + r->mb.size[a] - 1 < r->dims[a] ? r->mb.origin[a] + r->mb.size[a] - 1
                                                                      : r->dims[a] - 1;
        }
        err = dctvol_decoded_range(d, lo, hi, &r->mb.vmin, &r->mb.vmax);
        r->stats.bytes_read += dctvol_decoder_bytes_read(d->dec) - b0;
        if (err)
            return err;
        if (mb_skipped(r, t, cull_done, rc))
            return 0;
    }
    if ((err = dctvol__raw_fill(r, v)) != 0)
        return err;
    r->stats.mb_rendered++;
    return dctvol__mb_classify(r, t, rc, cull_done, lv);
}

int dctvol__mb_prepare_raw(dctvol_renderer *r, const dctvol_raw_volume *v, uint32_t mb, const dctvol_tile *t,
                           int cull_done, const dctvol__live *lv, dctvol__rect *rc)
{
    return raw_prepare(r, v, NULL, mb, t, cull_done, lv, rc);
}

int dctvol_decoded_raw(const dctvol_decoded *d, dctvol_raw_volume *out)
{
    if (!d || !out || !d->dec)
        return DCTVOL_E_ARG;
    memset(out, 0, sizeof *out);
    out->src.ctx = (void *)(uintptr_t)d; /* read only through dctvol_decoded_read, which updates its slots */
    out->src.read = dctvol_decoded_read;
    out->src.size = d->size;
    memcpy(out->dims, d->info.dims, sizeof out->dims);
    out->type = d->info.type;
    out->bits = d->info.bits;
    memcpy(out->spacing, d->info.spacing, sizeof out->spacing);
    return 0;
}

int dctvol__mb_prepare_decoded(dctvol_renderer *r, dctvol_decoded *d, uint32_t mb, const dctvol_tile *t,
                               int cull_done, const dctvol__live *lv, dctvol__rect *rc)
{
    dctvol_raw_volume v;
    int err = dctvol_decoded_raw(d, &v);
    return err ? err : raw_prepare(r, &v, d, mb, t, cull_done, lv, rc);
}

int dctvol__match_raw(const dctvol_renderer *r, const dctvol_raw_volume *v)
{
    unsigned bits;
    if (!v || !v->src.read)
        return DCTVOL_E_ARG;
    bits = v->bits ? v->bits : (v->type == DCTVOL_U8 ? 8u : 16u);
    if (v->dims[0] != r->dims[0] || v->dims[1] != r->dims[1] || v->dims[2] != r->dims[2] || v->type != r->type ||
        bits != r->bits)
        return DCTVOL_E_ARG;
    return 0;
}

static int render_mb_raw(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_decoded *d, uint32_t mb,
                         dctvol_tile *t)
{
    dctvol__rect rc;
    int n = raw_prepare(r, v, d, mb, t, 1, NULL, &rc);
    if (n > 0)
        dctvol__mb_segments(r, t, &rc);
    return n < 0 ? n : 0;
}

/* The checks, then macro-block mb, or all of them in order. */
static int render_raw_mbs(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_decoded *d, int all, uint32_t mb,
                          dctvol_tile *tile)
{
    uint32_t k;
    int err = check_ready(r, all ? 0 : mb, tile);
    if (err)
        return err;
    if ((err = dctvol__match_raw(r, v)) != 0)
        return err;
    if (!all)
        return render_mb_raw(r, v, d, mb, tile);
    for (k = 0; k < r->mb_total; k++)
        if ((err = render_mb_raw(r, v, d, dctvol_render_order_at(r, k), tile)) != 0)
            return err;
    return 0;
}

int dctvol_render_mb_raw(dctvol_renderer *r, const dctvol_raw_volume *v, uint32_t mb, dctvol_tile *tile)
{
    return render_raw_mbs(r, v, NULL, 0, mb, tile);
}

int dctvol_render_raw(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_tile *tile)
{
    return render_raw_mbs(r, v, NULL, 1, 0, tile);
}

int dctvol_render_mb_decoded(dctvol_renderer *r, dctvol_decoded *d, uint32_t mb, dctvol_tile *tile)
{
    dctvol_raw_volume v;
    int err = dctvol_decoded_raw(d, &v);
    return err ? err : render_raw_mbs(r, &v, d, 0, mb, tile);
}

int dctvol_render_decoded(dctvol_renderer *r, dctvol_decoded *d, dctvol_tile *tile)
{
    dctvol_raw_volume v;
    int err = dctvol_decoded_raw(d, &v);
    return err ? err : render_raw_mbs(r, &v, d, 1, 0, tile);
}
