/*
 * fuzz_decode.c - open a .dcv and decode every macro-block three ways:
 * dctvol_decode_mb, dctvol_mb_block_stats and dctvol_decode_mb_ex with a
 * block callback whose IDCT / MEAN / NONE decisions come from the input,
 * with either IDCT (dctvol_decoder_set_idct), and check the results against
 * the contract of include/dctvol.h:
 *  - the three calls fail or succeed alike on the same macro-block, and a
 *    failure names it (dctvol_decoder_error_mb);
 *  - the statistics the callback sees are those of dctvol_mb_block_stats;
 *  - with the accurate IDCT every decoded voxel of a block lies in its
 *    rigorous range [lo, hi] (the renderer's exact skipping rests on it);
 *  - a MEAN block is one value inside [lo, hi], a NONE block is untouched,
 *    an IDCT block equals dctvol_decode_mb's, and nothing outside the
 *    macro-block's size is written;
 *  - dctvol_decode_mb_level at levels 1, 2 and 3, on the owned cells and
 *    on the whole reach (centres up to 2^(l+1) voxels beyond the macro-block):
 *    levels 1 and 2 fail or succeed as dctvol_decode_mb, level 3 (the DC
 *    segment alone) succeeds whenever it does; every cell lies in the
 *    macro-block's [vmin, vmax]; nothing past the box is written; a box
 *    one cell further out is DCTVOL_E_ARG.
 *
 * Input: 8 control bytes, then the .dcv.
 *   c[0] bit 0: IDCT of dctvol_decode_mb and the statistics (1 = fast)
 *        bit 1: IDCT of dctvol_decode_mb_ex
 *        bit 2: open with the source length not told (src.size = 0)
 *        bit 3: macro-blocks in reverse order
 *        bits 4-7 all set: the read call c[1] + 1 fails (EOF if c[1] >= 128)
 *   c[2..7]: 48 bits, two per block (block b uses bits 2b mod 48):
 *        0 IDCT, 1 MEAN, 2 NONE, 3 MEAN when sd <= 4 voxels else IDCT.
 * The .dcv is run with its CRCs recomputed (fuzz_fix_crcs) and, when that
 * changed it, as it is on the macro-blocks whose checksums were wrong.
 */
#include "fuzz_common.h"

#define CTL_BYTES 8
#define SENTINEL 0x5A

static dctvol_decoder dec;
static uint8_t fixed[FUZZ_MAX_INPUT];
static uint16_t out_plain[DCTVOL_MB_VOXELS];
static uint16_t out_ex[DCTVOL_MB_VOXELS];
static dctvol_block_stats stats[DCTVOL_MB_BLOCKS];
static uint16_t out_level[DCTVOL_MB_VOXELS];

/* The level decodes of mb (see the top); r_plain: dctvol_decode_mb's verdict. */
static void level_one(const dctvol_info *h, uint32_t mb, int r_plain, int injected)
{
    dctvol_mb_info m;
    unsigned level, box, a;
    if (dctvol_mb_info_get(&dec, mb, &m) != 0)
        return;
    for (level = 1; level <= 3; level++)
        for (box = 0; box < 2; box++) {
            const uint32_t f = 1u << level;
            uint32_t g0[3], n[3], lo, hi, total = 1, k;
            size_t bpv = fuzz_type_bytes(h->type), i;
            int r, none = 0;
            for (a = 0; a < 3; a++) {
                if (box == 0) {
                    dctvol_part_level_owned(h->dims[a], m.pos[a], dctvol_info_overlap(h), level, &lo, &hi);
                    none |= lo > hi;
                } else {
                    /* centres f g + (f-1)/2 within [origin - 2f, origin + size - 1 + 2f] */
                    int64_t l = ((int64_t)m.origin[a] * 2 - 4 * f - (f - 1) + 2 * f - 1) / (2 * f);
                    int64_t u = ((int64_t)m.origin[a] * 2 + 2 * ((int64_t)m.size[a] - 1 + 2 * f) - (f - 1)) / (2 * f);
                    lo = (uint32_t)(l < 0 ? 0 : l);
                    hi = (uint32_t)u;
                    if (hi - lo + 1 > DCTVOL_MB)
                        hi = lo + DCTVOL_MB - 1;
                }
                g0[a] = lo;
                n[a] = hi - lo + 1;
                total *= n[a];
            }
            if (none)
                continue;
            memset(out_level, SENTINEL, sizeof out_level);
            r = dctvol_decode_mb_level(&dec, mb, level, g0, n, out_level, sizeof out_level);
            fuzz_check_error(r);
            FUZZ_CHECK(r != DCTVOL_E_ARG);
            if (r)
                FUZZ_CHECK(dctvol_decoder_error_mb(&dec) == mb);
            if (!injected) {
                if (level < 3)
                    FUZZ_CHECK(r == r_plain);
                else if (r_plain == 0)
                    FUZZ_CHECK(r == 0);
            }
            if (r)
                continue;
            for (k = 0; k < total; k++) {
                int32_t v = h->type == DCTVOL_U8    ? ((const uint8_t *)out_level)[k]
                            : h->type == DCTVOL_U16 ? ((const uint16_t *)out_level)[k]
                                                    : ((const int16_t *)out_level)[k];
                FUZZ_CHECK(v >= m.vmin && v <= m.vmax);
            }
            for (i = (size_t)total * bpv; i < sizeof out_level; i++)
                FUZZ_CHECK(((const uint8_t *)out_level)[i] == SENTINEL);
            if (box == 1) {
                /* one cell further out on the high side: out of reach */
                uint32_t far[3];
                far[0] = g0[0] + n[0];
                far[1] = g0[1];
                far[2] = g0[2];
                if (n[0] < DCTVOL_MB) {
                    const uint32_t one[3] = {1, 1, 1};
                    FUZZ_CHECK(dctvol_decode_mb_level(&dec, mb, level, far, one, out_level, sizeof out_level) ==
                               DCTVOL_E_ARG);
                }
            }
        }
}

typedef struct decide_ctx {
    uint64_t bits;
    unsigned n;                                  /* callbacks so far */
    unsigned act[DCTVOL_MB_BLOCKS];
    dctvol_block_stats st[DCTVOL_MB_BLOCKS];
    int32_t vmin, vmax;
} decide_ctx;

static unsigned decide(void *ctx, unsigned b, const dctvol_block_stats *st)
{
    decide_ctx *c = (decide_ctx *)ctx;
    unsigned a;
    FUZZ_CHECK(b == c->n && b < DCTVOL_MB_BLOCKS);
    FUZZ_CHECK(st->lo <= st->hi && st->lo >= c->vmin && st->hi <= c->vmax);
    FUZZ_CHECK(st->last_nz < 512);
    a = (unsigned)(c->bits >> ((2 * b) % 48)) & 3u;
    if (a == 3)
        a = st->sd_q8 <= 4u * 256u ? DCTVOL_BLOCK_MEAN : DCTVOL_BLOCK_IDCT;
    c->act[b] = a;
    c->st[b] = *st;
    c->n++;
    return a;
}

static int same_stats(const dctvol_block_stats *a, const dctvol_block_stats *b)
{
    return a->mean_q8 == b->mean_q8 && a->sd_q8 == b->sd_q8 && a->lo == b->lo && a->hi == b->hi &&
           a->last_nz == b->last_nz;
}

/* Check the block b (raster order in m) of buf against [lo, hi]; 1 if all in. */
static int block_in_range(const void *buf, unsigned type, const dctvol_mb_info *m, unsigned b, int32_t lo,
                          int32_t hi)
{
    unsigned nbx = m->size[0] / 8, nby = m->size[1] / 8;
    unsigned bx = b % nbx, by = b / nbx % nby, bz = b / nbx / nby, x, y, z;
    for (z = 8 * bz; z < 8 * bz + 8; z++)
        for (y = 8 * by; y < 8 * by + 8; y++)
            for (x = 8 * bx; x < 8 * bx + 8; x++) {
                int32_t v = fuzz_mb_voxel(buf, type, x, y, z);
                if (v < lo || v > hi)
                    return 0;
            }
    return 1;
}

/* Compare block b of two buffers (what = 0), or check it is the sentinel
 * (what = 1) or one value (what = 2). */
static int block_is(const void *a, const void *ref, unsigned type, const dctvol_mb_info *m, unsigned b, int what)
{
    unsigned nbx = m->size[0] / 8, nby = m->size[1] / 8;
    unsigned bx = b % nbx, by = b / nbx % nby, bz = b / nbx / nby, y, z;
    size_t bpv = fuzz_type_bytes(type);
    int32_t v0 = fuzz_mb_voxel(a, type, 8 * bx, 8 * by, 8 * bz);
    for (z = 8 * bz; z < 8 * bz + 8; z++)
        for (y = 8 * by; y < 8 * by + 8; y++) {
            size_t off = (((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + 8 * bx) * bpv;
            const uint8_t *p = (const uint8_t *)a + off;
            unsigned k;
            if (what == 0 && memcmp(p, (const uint8_t *)ref + off, 8 * bpv) != 0)
                return 0;
            for (k = 0; what == 1 && k < 8 * bpv; k++)
                if (p[k] != SENTINEL)
                    return 0;
            for (k = 0; what == 2 && k < 8; k++)
                if (fuzz_mb_voxel(a, type, 8 * bx + k, y, z) != v0)
                    return 0;
        }
    return 1;
}

/* Nothing outside x < size[0], y < size[1], z < size[2] was written. */
static int outside_untouched(const void *buf, unsigned type, const dctvol_mb_info *m)
{
    size_t bpv = fuzz_type_bytes(type), i;
    const uint8_t *p = (const uint8_t *)buf;
    unsigned x, y, z;
    for (z = 0; z < DCTVOL_MB; z++)
        for (y = 0; y < DCTVOL_MB; y++) {
            int inside_row = z < m->size[2] && y < m->size[1];
            for (x = inside_row ? m->size[0] : 0; x < DCTVOL_MB; x++)
                for (i = 0; i < bpv; i++)
                    if (p[(((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + x) * bpv + i] != SENTINEL)
                        return 0;
        }
    return 1;
}

static void decode_one(const dctvol_info *h, uint32_t mb, const uint8_t *ctl, int injected)
{
    static decide_ctx dc;
    unsigned kind_plain = ctl[0] & 1u, kind_ex = (ctl[0] >> 1) & 1u, b;
    int r_plain, r_stats, r_ex;
    dctvol_mb_info m;

    FUZZ_CHECK(dctvol_decoder_set_idct(&dec, kind_plain) == 0);
    r_plain = dctvol_decode_mb(&dec, mb, out_plain, sizeof out_plain);
    fuzz_check_error(r_plain);
    if (r_plain)
        FUZZ_CHECK(dctvol_decoder_error_mb(&dec) == mb);

    r_stats = dctvol_mb_block_stats(&dec, mb, stats, DCTVOL_MB_BLOCKS);
    fuzz_check_error(r_stats);
    if (r_stats)
        FUZZ_CHECK(dctvol_decoder_error_mb(&dec) == mb);

    FUZZ_CHECK(dctvol_decoder_set_idct(&dec, kind_ex) == 0);
    memset(&dc, 0, sizeof dc);
    dc.bits = 0;
    for (b = 0; b < 6; b++)
        dc.bits |= (uint64_t)ctl[2 + b] << (8 * b);
    dc.vmin = h->vmin;
    dc.vmax = h->vmax;
    memset(out_ex, SENTINEL, sizeof out_ex);
    r_ex = dctvol_decode_mb_ex(&dec, mb, out_ex, sizeof out_ex, decide, &dc);
    fuzz_check_error(r_ex);
    if (r_ex)
        FUZZ_CHECK(dctvol_decoder_error_mb(&dec) == mb);

    if (!injected) {
        /* same bytes, same verdict */
        FUZZ_CHECK(r_plain == r_stats && r_stats == r_ex);
    }
    level_one(h, mb, r_plain, injected);
    if (r_ex != 0 || dctvol_mb_info_get(&dec, mb, &m) != 0)
        return;
    FUZZ_CHECK(dc.n == m.blocks);
    FUZZ_CHECK(outside_untouched(out_ex, h->type, &m));
    for (b = 0; b < m.blocks; b++) {
        const dctvol_block_stats *st = &dc.st[b];
        if (r_stats == 0 && kind_plain == kind_ex)
            FUZZ_CHECK(same_stats(st, &stats[b]));
        switch (dc.act[b]) {
        case DCTVOL_BLOCK_NONE:
            FUZZ_CHECK(block_is(out_ex, NULL, h->type, &m, b, 1));
            break;
        case DCTVOL_BLOCK_MEAN:
            FUZZ_CHECK(block_is(out_ex, NULL, h->type, &m, b, 2));
            FUZZ_CHECK(block_in_range(out_ex, h->type, &m, b, st->lo, st->hi));
            break;
        default:
            if (kind_ex == DCTVOL_IDCT_ACCURATE)
                FUZZ_CHECK(block_in_range(out_ex, h->type, &m, b, st->lo, st->hi));
            if (r_plain == 0 && kind_plain == kind_ex)
                FUZZ_CHECK(block_is(out_ex, out_plain, h->type, &m, b, 0));
            break;
        }
        /* the plain decode against the statistics pass */
        if (r_plain == 0 && r_stats == 0 && kind_plain == DCTVOL_IDCT_ACCURATE)
            FUZZ_CHECK(block_in_range(out_plain, h->type, &m, b, stats[b].lo, stats[b].hi));
    }
}

/* only: NULL, or the CRC-fixed copy of data; then only the macro-blocks whose
 * index entries differ from it are decoded (the others decode the same in
 * the fixed copy's run). */
static void one_file(const uint8_t *data, size_t size, const uint8_t *ctl, const uint8_t *only)
{
    dctvol_source src;
    fuzz_mem fm;
    dctvol_info h;
    dctvol_mb_info m;
    uint32_t k;
    int injected = (ctl[0] >> 4) == 0xF;

    fuzz_source(&src, &fm, data, size, !(ctl[0] & 4u));
    if (injected) {
        fm.fail_at = (unsigned long)ctl[1] + 1;
        fm.fail_code = ctl[1] >= 128 ? DCTVOL_E_EOF : DCTVOL_E_IO;
    }
    if (dctvol_decoder_open(&dec, &src, NULL) != 0)
        return;
    FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
    if (h.mb_total > FUZZ_DECODE_MAX_MB)
        return; /* fuzz_too_big let it through: cannot happen */

    for (k = 0; k < h.mb_total; k++) {
        uint32_t mb = (ctl[0] & 8u) ? h.mb_total - 1 - k : k;
        if (only == NULL || fuzz_entry_differs(data, only, size, mb))
            decode_one(&h, mb, ctl, injected);
    }

    /* misuse */
    FUZZ_CHECK(dctvol_decode_mb(&dec, h.mb_total, out_plain, sizeof out_plain) == DCTVOL_E_MB);
    FUZZ_CHECK(dctvol_decode_mb(&dec, 0, NULL, sizeof out_plain) == DCTVOL_E_ARG);
    FUZZ_CHECK(dctvol_decode_mb(&dec, 0, out_plain, DCTVOL_MB_VOXELS * fuzz_type_bytes(h.type) - 1) ==
               DCTVOL_E_ARG);
    FUZZ_CHECK(dctvol_mb_block_stats(&dec, h.mb_total, stats, DCTVOL_MB_BLOCKS) == DCTVOL_E_MB);
    if (dctvol_mb_info_get(&dec, 0, &m) == 0)
        FUZZ_CHECK(dctvol_mb_block_stats(&dec, 0, stats, m.blocks - 1) == DCTVOL_E_ARG);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *ctl = data, *dcv = data + CTL_BYTES;
    size_t n;
    if (size < CTL_BYTES || size > FUZZ_MAX_INPUT)
        return 0;
    n = size - CTL_BYTES;
    if (fuzz_too_big(dcv, n, FUZZ_DECODE_MAX_MB, FUZZ_DECODE_MAX_WORK))
        return 0;
    if (fuzz_fix_crcs(dcv, n, fixed, sizeof fixed)) {
        one_file(dcv, n, ctl, fixed);
        one_file(fixed, n, ctl, NULL);
    } else {
        one_file(dcv, n, ctl, NULL);
    }
    return 0;
}
