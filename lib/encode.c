/*
 * encode.c - the streaming encoder (paper Section III, layout of Section VI).
 *
 * The volume is read slab by slab: a slab is one z-row of macro-blocks, 32
 * slices (29 new ones and the 3 shared with the previous slab), so memory
 * grows with X*Y and not with Z. Three passes over the input:
 *   1. DCT, quantization, symbol frequencies -> the two Huffman tables
 *      (the paper's two-pass scheme);
 *   2. block sums only -> the byte size of every macro-block's DC segment,
 *      so that the DC section can precede the AC sections in the file;
 *   3. DCT, quantization, coding; each block is also reconstructed with the
 *      decoder's own IDCT to get the exact [min, max] of the macro-block and
 *      the error statistics.
 * Output goes through a positional write callback: index entries and DC
 * segments are written at offsets known from pass 2, AC segments in order,
 * the header last.
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "huffman.h"

typedef struct enc {
    const dctvol_encoder_io *io;
    uint32_t dims[3];
    unsigned type, bits, vbytes;
    int32_t shift, vmin, vmax;
    uint32_t qstep[DCTVOL_QPLANES];
    double qeff[512];              /* step of each natural index, in voxels */
    uint32_t nmb[3], total_mb;
    size_t slice_voxels;

    int16_t *slab;                 /* 32 slices, level-shifted */
    uint8_t *acseg;                /* one macro-block's AC segment */
    uint8_t *slab_index;           /* index entries of one slab of macro-blocks */
    uint8_t *slab_dc;              /* DC segments of one slab */

    uint64_t dcfreq[DCTVOL_DC_SYMBOLS], acfreq[DCTVOL_AC_SYMBOLS];
    uint8_t dclen[DCTVOL_DC_SYMBOLS], aclen[DCTVOL_AC_SYMBOLS];
    uint16_t dccode[DCTVOL_DC_SYMBOLS], accode[DCTVOL_AC_SYMBOLS];

    uint64_t index_off, dc_off, dc_size, ac_off, ac_pos;
    uint64_t dc_pos;               /* pass 3: next DC segment offset */
    int pass;                      /* 1, 2, 3 */
    int writing;
    double progress_base, progress_span;
    dctvol_enc_stats st;
} enc;

/* ---- workspace ----------------------------------------------------------- */

static size_t align16(size_t n)
{
    return (n + 15u) & ~(size_t)15u;
}

static int check_params(const dctvol_enc_params *p, unsigned *bits)
{
    unsigned b;
    int i;
    if (!p)
        return DCTVOL_E_ARG;
    for (i = 0; i < 3; i++)
        if (p->dims[i] < 1 || p->dims[i] > DCTVOL_MAX_DIM)
            return DCTVOL_E_DIMS;
    if (p->type < DCTVOL_U8 || p->type > DCTVOL_I16)
        return DCTVOL_E_ARG;
    b = p->bits ? p->bits : (p->type == DCTVOL_U8 ? 8u : 16u);
    if (b < 1 || b > (p->type == DCTVOL_U8 ? 8u : 16u))
        return DCTVOL_E_ARG;
    for (i = 0; i < 3; i++)
        if (!(p->spacing[i] == 0 || (p->spacing[i] > 0 && p->spacing[i] < 1e30f)))
            return DCTVOL_E_ARG;
    if (p->scale != 0 && !(p->scale >= DCTVOL_SCALE_MIN && p->scale <= DCTVOL_SCALE_MAX))
        return DCTVOL_E_SCALE;
    if (p->qbits != 0 && (p->qbits > 16 || p->qbits + 4 < b))
        return DCTVOL_E_SCALE;
    if (dctvol_mb_count(p->dims[0]) * (uint64_t)dctvol_mb_count(p->dims[1]) *
            dctvol_mb_count(p->dims[2]) > DCTVOL_MAX_MB)
        return DCTVOL_E_DIMS;
    *bits = b;
    return 0;
}

/* Sizes of the workspace parts; 0 when the parameters are invalid or the
 * total does not fit in size_t. */
static size_t layout(const dctvol_enc_params *p, size_t *slab, size_t *ac, size_t *idx, size_t *dc)
{
    unsigned bits;
    uint64_t plane, row_mb, total;
    if (check_params(p, &bits))
        return 0;
    plane = (uint64_t)p->dims[0] * p->dims[1];
    row_mb = (uint64_t)dctvol_mb_count(p->dims[0]) * dctvol_mb_count(p->dims[1]);
    *slab = (size_t)align16((size_t)(plane * DCTVOL_MB * sizeof(int16_t)));
    *ac = align16(DCTVOL__AC_SEG_MAX + 8);
    *idx = (size_t)align16((size_t)(row_mb * DCTVOL__INDEX_ENTRY));
    *dc = (size_t)align16((size_t)(row_mb * DCTVOL__DC_SEG_MAX + 8));
    total = (uint64_t)*slab + *ac + *idx + *dc + 16;
    if (plane > ((uint64_t)SIZE_MAX / 4) / DCTVOL_MB || total > SIZE_MAX)
        return 0;
    return (size_t)total;
}

size_t dctvol_encoder_workspace_size(const dctvol_enc_params *p)
{
    size_t a, b, c, d;
    return layout(p, &a, &b, &c, &d);
}

uint64_t dctvol_compress_bound(const dctvol_enc_params *p)
{
    unsigned bits;
    uint64_t nmb;
    if (check_params(p, &bits))
        return 0;
    nmb = (uint64_t)dctvol_mb_count(p->dims[0]) * dctvol_mb_count(p->dims[1]) *
          dctvol_mb_count(p->dims[2]);
    return DCTVOL__HEADER_SIZE + 2u * DCTVOL__TABLE_MAX + 4u +
           nmb * (DCTVOL__INDEX_ENTRY + DCTVOL__DC_SEG_MAX + DCTVOL__AC_SEG_MAX);
}

/* ---- input ------------------------------------------------------------------ */

/* Read slices [z, z + n) into slab positions [at, at + n), level-shifted. */
static int read_slices(enc *e, uint32_t z, uint32_t n, uint32_t at)
{
    int16_t *dst = e->slab + (size_t)at * e->slice_voxels;
    size_t count = (size_t)n * e->slice_voxels, k;
    int r = e->io->read_slices(e->io->in_ctx, z, n, dst);
    if (r)
        return r < 0 ? r : DCTVOL_E_IO;
    if (e->type == DCTVOL_U8) {
        const uint8_t *s = (const uint8_t *)dst;
        /* widen in place, from the end so that no byte is overwritten unread */
        for (k = count; k-- > 0;) {
            int32_t v = s[k];
            if (v > e->vmax)
                return DCTVOL_E_VOXEL;
            dst[k] = (int16_t)(v - e->shift);
        }
    } else if (e->type == DCTVOL_U16) {
        const uint16_t *s = (const uint16_t *)(void *)dst;
        for (k = 0; k < count; k++) {
            int32_t v = s[k];
            if (v > e->vmax)
                return DCTVOL_E_VOXEL;
            dst[k] = (int16_t)(v - e->shift);
        }
    } else {
        for (k = 0; k < count; k++)
            if (dst[k] < e->vmin || dst[k] > e->vmax)
                return DCTVOL_E_VOXEL;
    }
    return 0;
}

/* Make the slab hold the 32 slices of macro-block row pz (edge-repeated). */
static int load_slab(enc *e, uint32_t pz)
{
    uint32_t Z = e->dims[2], o = dctvol_mb_origin(pz), at, z, end;
    int r;
    if (pz == 0) {
        at = 0;
    } else {
        /* the 3 shared slices: positions 29..31 of the previous slab */
        memmove(e->slab, e->slab + (size_t)DCTVOL_MB_STRIDE * e->slice_voxels,
                (size_t)DCTVOL_MB_OVERLAP * e->slice_voxels * sizeof(int16_t));
        at = DCTVOL_MB_OVERLAP;
    }
    end = o + DCTVOL_MB < Z ? o + DCTVOL_MB : Z;
    if (o + at < end) {
        r = read_slices(e, o + at, end - (o + at), at);
        if (r)
            return r;
    }
    /* repeat the last slice to fill the slab */
    for (z = end - o; z < DCTVOL_MB; z++)
        memcpy(e->slab + (size_t)z * e->slice_voxels, e->slab + (size_t)(end - o - 1) * e->slice_voxels,
               e->slice_voxels * sizeof(int16_t));
    return 0;
}

/* ---- one block -------------------------------------------------------------- */

typedef struct mbctx {
    uint32_t pos[3], size[3], origin[3];
    uint32_t own_lo[3], own_hi[3];
    uint32_t xi[DCTVOL_MB], yi[DCTVOL_MB]; /* clamped global x, y */
    int32_t pred;                          /* DC predictor */
    int32_t vmin, vmax;                    /* reconstructed range */
    dctvol__bitwriter dcw, acw;
    uint64_t dcbits;
} mbctx;

static void gather(const enc *e, const mbctx *m, unsigned bx, unsigned by, unsigned bz, int32_t blk[512],
                   int64_t *sum)
{
    unsigned x, y, z;
    int64_t s = 0;
    for (z = 0; z < 8; z++) {
        for (y = 0; y < 8; y++) {
            const int16_t *row = e->slab + ((size_t)(8 * bz + z) * e->dims[1] + m->yi[8 * by + y]) * e->dims[0];
            int32_t *o = blk + (z * 8 + y) * 8;
            for (x = 0; x < 8; x++) {
                o[x] = row[m->xi[8 * bx + x]];
                s += o[x];
            }
        }
    }
    *sum = s;
}

static int32_t round_half_away(double t)
{
    return (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
}

/* Quantized DC from the exact block sum: f000 = sum / sqrt(512) (eq. 15). */
static int32_t quant_dc(const enc *e, int64_t sum)
{
    return round_half_away((double)sum * 0.044194173824159216 / e->qeff[0]);
}

static void count_dc(enc *e, mbctx *m, int32_t dcq)
{
    unsigned size = dctvol__size_of(dcq - m->pred);
    m->pred = dcq;
    if (e->pass == 1)
        e->dcfreq[size]++;
    else
        m->dcbits += e->dclen[size] + size;
    if (size > e->st.max_dc_size)
        e->st.max_dc_size = size;
}

static void put_dc(enc *e, mbctx *m, int32_t dcq)
{
    int32_t d = dcq - m->pred;
    unsigned size = dctvol__size_of(d);
    m->pred = dcq;
    if (size > e->st.max_dc_size)
        e->st.max_dc_size = size;
    dctvol__bw_put(&m->dcw, e->dccode[size], e->dclen[size]);
    dctvol__bw_put(&m->dcw, dctvol__amp_bits(d, size), size);
}

/* AC symbols of q (natural order) in zigzag order: count or emit. */
static unsigned code_ac(enc *e, mbctx *m, const int32_t q[512])
{
    unsigned n, run = 0, last = 0;
    for (n = 1; n < 512; n++) {
        int32_t v = q[dctvol_zigzag[n]];
        unsigned size, sym;
        if (v == 0) {
            run++;
            continue;
        }
        while (run >= 16) {
            if (e->pass == 1)
                e->acfreq[0x1E0]++;
            else
                dctvol__bw_put(&m->acw, e->accode[0x1E0], e->aclen[0x1E0]);
            run -= 16;
        }
        size = dctvol__size_of(v);
        if (size > e->st.max_ac_size)
            e->st.max_ac_size = size;
        sym = (run << 5) | size;
        if (e->pass == 1) {
            e->acfreq[sym]++;
        } else {
            dctvol__bw_put(&m->acw, e->accode[sym], e->aclen[sym]);
            dctvol__bw_put(&m->acw, dctvol__amp_bits(v, size), size);
        }
        run = 0;
        last = n;
    }
    if (run > 0) {
        if (e->pass == 1)
            e->acfreq[0]++;
        else
            dctvol__bw_put(&m->acw, e->accode[0], e->aclen[0]);
    }
    return last;
}

/* Reconstruct the block exactly as the decoder will, and measure. */
static int reconstruct(enc *e, mbctx *m, const int32_t q[512], const int32_t orig[512], unsigned bx,
                       unsigned by, unsigned bz)
{
    int32_t coef[512];
    int16_t out[512];
    int64_t ss = 0, lim = dctvol__coef_max(e->bits);
    unsigned n, x, y, z;
    for (n = 0; n < 512; n++) {
        int64_t f = dctvol__dequant(q[n], e->qstep[dctvol__plane_of[n]]);
        if (f > lim || f < -lim)
            return DCTVOL_E_COEF;
        coef[n] = (int32_t)f;
        ss += f * f;
    }
    if (ss > ((int64_t)1 << (2 * e->bits + 10)))
        return DCTVOL_E_COEF;
    dctvol__idct(coef, out, e->bits);
    for (z = 0; z < 8; z++) {
        uint32_t gz = m->origin[2] + 8 * bz + z;
        int zin = gz >= m->own_lo[2] && gz <= m->own_hi[2];
        for (y = 0; y < 8; y++) {
            uint32_t gy = m->origin[1] + 8 * by + y;
            int yin = zin && gy >= m->own_lo[1] && gy <= m->own_hi[1];
            for (x = 0; x < 8; x++) {
                unsigned i = (z * 8 + y) * 8 + x;
                int32_t v = out[i] + e->shift;
                uint32_t gx = m->origin[0] + 8 * bx + x;
                if (v < m->vmin)
                    m->vmin = v;
                if (v > m->vmax)
                    m->vmax = v;
                if (yin && gx >= m->own_lo[0] && gx <= m->own_hi[0]) {
                    int32_t o = orig[i] + e->shift, d = o - v;
                    uint32_t ad = (uint32_t)(d < 0 ? -d : d);
                    e->st.sum_sq += (double)o * o;
                    e->st.err_sq += (double)d * d;
                    if (ad > e->st.max_err)
                        e->st.max_err = ad;
                }
            }
        }
    }
    return 0;
}

static int code_block(enc *e, mbctx *m, unsigned bx, unsigned by, unsigned bz)
{
    int32_t blk[512], q[512];
    double f[512];
    int64_t sum;
    unsigned n;
    gather(e, m, bx, by, bz, blk, &sum);
    if (e->pass == 2) {
        count_dc(e, m, quant_dc(e, sum));
        return 0;
    }
    dctvol__fdct(blk, f);
    q[0] = quant_dc(e, sum);
    for (n = 1; n < 512; n++)
        q[n] = round_half_away(f[n] / e->qeff[n]);
    if (e->pass == 1) {
        count_dc(e, m, q[0]);
        code_ac(e, m, q);
        return 0;
    }
    put_dc(e, m, q[0]);
    if (code_ac(e, m, q) == 0)
        e->st.zero_ac_blocks++;
    e->st.blocks++;
    return reconstruct(e, m, q, blk, bx, by, bz);
}

/* ---- macro-blocks and passes --------------------------------------------------- */

static int write_out(enc *e, uint64_t off, const void *src, size_t len)
{
    int r;
    if (!e->writing || len == 0)
        return 0;
    r = e->io->write(e->io->out_ctx, off, src, len);
    return r == 0 ? 0 : (r < 0 ? r : DCTVOL_E_IO);
}

static void mb_setup(const enc *e, mbctx *m, uint32_t px, uint32_t py, uint32_t pz)
{
    uint32_t p[3], a, k;
    p[0] = px;
    p[1] = py;
    p[2] = pz;
    for (a = 0; a < 3; a++) {
        m->pos[a] = p[a];
        m->size[a] = dctvol_mb_size(e->dims[a], p[a]);
        m->origin[a] = dctvol_mb_origin(p[a]);
        dctvol_mb_owned(e->dims[a], p[a], &m->own_lo[a], &m->own_hi[a]);
    }
    for (k = 0; k < DCTVOL_MB; k++) {
        uint32_t gx = m->origin[0] + k, gy = m->origin[1] + k;
        m->xi[k] = gx < e->dims[0] ? gx : e->dims[0] - 1;
        m->yi[k] = gy < e->dims[1] ? gy : e->dims[1] - 1;
    }
    m->pred = 0;
    m->vmin = INT32_MAX;
    m->vmax = INT32_MIN;
    m->dcbits = 0;
}

static int code_mb(enc *e, uint32_t px, uint32_t py, uint32_t pz, size_t slot, size_t *dc_used)
{
    mbctx m;
    unsigned bx, by, bz;
    int r;
    mb_setup(e, &m, px, py, pz);
    if (e->pass == 3) {
        dctvol__bw_init(&m.dcw, e->slab_dc + *dc_used, DCTVOL__DC_SEG_MAX);
        dctvol__bw_init(&m.acw, e->acseg, DCTVOL__AC_SEG_MAX);
    }
    for (bz = 0; bz < m.size[2] / 8; bz++)
        for (by = 0; by < m.size[1] / 8; by++)
            for (bx = 0; bx < m.size[0] / 8; bx++) {
                r = code_block(e, &m, bx, by, bz);
                if (r)
                    return r;
            }
    if (e->pass == 2) {
        e->dc_size += (m.dcbits + 7) / 8;
    } else if (e->pass == 3) {
        uint8_t *ent = e->slab_index + slot * DCTVOL__INDEX_ENTRY;
        size_t dclen, aclen;
        dctvol__bw_align(&m.dcw);
        dctvol__bw_align(&m.acw);
        if (m.dcw.overflow || m.acw.overflow)
            return DCTVOL_E_NOSPACE; /* cannot happen: buffers hold the worst case */
        dclen = (size_t)(m.dcw.p - (e->slab_dc + *dc_used));
        aclen = (size_t)(m.acw.p - e->acseg);
        r = write_out(e, e->ac_pos, e->acseg, aclen);
        if (r)
            return r;
        memset(ent, 0, DCTVOL__INDEX_ENTRY);
        dctvol__wr64(ent + DCTVOL__E_DCOFF, e->dc_pos);
        dctvol__wr64(ent + DCTVOL__E_ACOFF, e->ac_pos);
        dctvol__wr32(ent + DCTVOL__E_DCSIZE, (uint32_t)dclen);
        dctvol__wr32(ent + DCTVOL__E_ACSIZE, (uint32_t)aclen);
        dctvol__wr32(ent + DCTVOL__E_DCCRC, dctvol_crc32(0, e->slab_dc + *dc_used, dclen));
        dctvol__wr32(ent + DCTVOL__E_ACCRC, dctvol_crc32(0, e->acseg, aclen));
        dctvol__wr32(ent + DCTVOL__E_VMIN, (uint32_t)m.vmin);
        dctvol__wr32(ent + DCTVOL__E_VMAX, (uint32_t)m.vmax);
        dctvol__wr32(ent + DCTVOL__E_CRC, dctvol_crc32(0, ent, DCTVOL__E_CRC));
        e->dc_pos += dclen;
        e->ac_pos += aclen;
        *dc_used += dclen;
        e->st.dc_bytes += dclen;
        e->st.ac_bytes += aclen;
        if (dclen + aclen > e->st.max_mb_bytes)
            e->st.max_mb_bytes = (uint32_t)(dclen + aclen);
    }
    return 0;
}

static int progress(enc *e, double frac)
{
    if (e->io->progress && e->io->progress(e->io->progress_ctx, e->progress_base + e->progress_span * frac))
        return DCTVOL_E_CANCELED;
    return 0;
}

static int run_pass(enc *e, int pass)
{
    uint32_t px, py, pz;
    int r;
    e->pass = pass;
    for (pz = 0; pz < e->nmb[2]; pz++) {
        size_t slot = 0, dc_used = 0;
        uint64_t dc_start = e->dc_pos, index_at;
        r = load_slab(e, pz);
        if (r)
            return r;
        for (py = 0; py < e->nmb[1]; py++)
            for (px = 0; px < e->nmb[0]; px++) {
                r = code_mb(e, px, py, pz, slot++, &dc_used);
                if (r)
                    return r;
            }
        if (pass == 3) {
            index_at = e->index_off + (uint64_t)pz * e->nmb[0] * e->nmb[1] * DCTVOL__INDEX_ENTRY;
            r = write_out(e, index_at, e->slab_index, slot * DCTVOL__INDEX_ENTRY);
            if (!r)
                r = write_out(e, dc_start, e->slab_dc, dc_used);
            if (r)
                return r;
        }
        r = progress(e, (double)(pz + 1) / e->nmb[2]);
        if (r)
            return r;
    }
    return 0;
}

/* ---- tables and header -------------------------------------------------------- */

static int build_tables(enc *e)
{
    int r = dctvol__huff_lengths(e->dcfreq, DCTVOL_DC_SYMBOLS, e->dclen);
    if (!r)
        r = dctvol__huff_lengths(e->acfreq, DCTVOL_AC_SYMBOLS, e->aclen);
    if (r)
        return r;
    dctvol__huff_codes(e->dclen, DCTVOL_DC_SYMBOLS, e->dccode);
    dctvol__huff_codes(e->aclen, DCTVOL_AC_SYMBOLS, e->accode);
    return 0;
}

static void put_f32(uint8_t *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    dctvol__wr32(p, u);
}

static void put_f64(uint8_t *p, double d)
{
    uint64_t u;
    memcpy(&u, &d, 8);
    dctvol__wr64(p, u);
}

static size_t make_header(const enc *e, const dctvol_enc_params *p, double s, uint8_t *h,
                          size_t cap)
{
    size_t dct, act, n;
    unsigned c, a;
    uint8_t *tab = h + DCTVOL__HEADER_SIZE;
    dct = dctvol__huff_write_table(e->dclen, DCTVOL_DC_SYMBOLS, tab, cap - DCTVOL__HEADER_SIZE);
    act = dctvol__huff_write_table(e->aclen, DCTVOL_AC_SYMBOLS, tab + dct,
                                   cap - DCTVOL__HEADER_SIZE - dct);
    if (!dct || !act)
        return 0;
    n = DCTVOL__HEADER_SIZE + dct + act;
    dctvol__wr32(h + n, dctvol_crc32(0, tab, dct + act));
    n += 4;
    memset(h, 0, DCTVOL__HEADER_SIZE);
    memcpy(h + DCTVOL__H_MAGIC, dctvol__magic, 8);
    dctvol__wr16(h + DCTVOL__H_MAJOR, DCTVOL_FORMAT_MAJOR);
    dctvol__wr16(h + DCTVOL__H_MINOR, DCTVOL_FORMAT_MINOR);
    dctvol__wr32(h + DCTVOL__H_HSIZE, (uint32_t)n);
    for (a = 0; a < 3; a++) {
        dctvol__wr32(h + DCTVOL__H_DIMS + 4 * a, e->dims[a]);
        put_f32(h + DCTVOL__H_SPACING + 4 * a, p->spacing[a] > 0 ? p->spacing[a] : 1.0f);
    }
    h[DCTVOL__H_TYPE] = (uint8_t)e->type;
    h[DCTVOL__H_BITS] = (uint8_t)e->bits;
    h[DCTVOL__H_BLOCK] = DCTVOL_BLOCK;
    h[DCTVOL__H_MBSIZE] = DCTVOL_MB;
    h[DCTVOL__H_OVERLAP] = DCTVOL_MB_OVERLAP;
    put_f64(h + DCTVOL__H_SCALE, s);
    for (c = 0; c < DCTVOL_QPLANES; c++)
        dctvol__wr32(h + DCTVOL__H_QSTEP + 4 * c, e->qstep[c]);
    dctvol__wr32(h + DCTVOL__H_SHIFT, (uint32_t)e->shift);
    dctvol__wr32(h + DCTVOL__H_NMB, e->total_mb);
    dctvol__wr64(h + DCTVOL__H_INDEX, e->index_off);
    dctvol__wr64(h + DCTVOL__H_DCOFF, e->dc_off);
    dctvol__wr64(h + DCTVOL__H_DCSIZE, e->dc_size);
    dctvol__wr64(h + DCTVOL__H_ACOFF, e->ac_off);
    dctvol__wr64(h + DCTVOL__H_ACSIZE, e->ac_pos - e->ac_off);
    dctvol__wr64(h + DCTVOL__H_FSIZE, e->ac_pos);
    dctvol__wr32(h + DCTVOL__H_DCTAB, (uint32_t)dct);
    dctvol__wr32(h + DCTVOL__H_ACTAB, (uint32_t)act);
    dctvol__wr32(h + DCTVOL__H_CRC, dctvol_crc32(0, h, DCTVOL__H_CRC));
    return n;
}

/* ---- entry point ------------------------------------------------------------------- */

int dctvol_encode(const dctvol_enc_params *p, const dctvol_encoder_io *io, dctvol_enc_stats *stats)
{
    enc e;
    size_t need, s_slab, s_ac, s_idx, s_dc, hsize;
    uint8_t *ws, *own = NULL, hdr[DCTVOL__HEADER_SIZE + 2 * DCTVOL__TABLE_MAX + 4];
    double s;
    unsigned c, n;
    int r;

    if (!p || !io || !io->read_slices)
        return DCTVOL_E_ARG;
    memset(&e, 0, sizeof e);
    r = check_params(p, &e.bits);
    if (r)
        return r;
    need = layout(p, &s_slab, &s_ac, &s_idx, &s_dc);
    if (!need)
        return DCTVOL_E_NOMEM;
    if (io->workspace) {
        if (io->workspace_size < need)
            return DCTVOL_E_NOMEM;
        ws = (uint8_t *)io->workspace;
    } else {
        if (!io->alloc.alloc)
            return DCTVOL_E_ARG;
        own = (uint8_t *)io->alloc.alloc(io->alloc.ctx, need);
        if (!own)
            return DCTVOL_E_NOMEM;
        ws = own;
    }
    ws = (uint8_t *)(((uintptr_t)ws + 15u) & ~(uintptr_t)15u);
    e.slab = (int16_t *)(void *)ws;
    e.acseg = ws + s_slab;
    e.slab_index = e.acseg + s_ac;
    e.slab_dc = e.slab_index + s_idx;

    e.io = io;
    e.writing = io->write != NULL;
    e.type = p->type;
    e.vbytes = p->type == DCTVOL_U8 ? 1 : 2;
    for (n = 0; n < 3; n++) {
        e.dims[n] = p->dims[n];
        e.nmb[n] = dctvol_mb_count(p->dims[n]);
    }
    e.total_mb = e.nmb[0] * e.nmb[1] * e.nmb[2];
    e.slice_voxels = (size_t)p->dims[0] * p->dims[1];
    dctvol__range(e.type, e.bits, &e.shift, &e.vmin, &e.vmax);
    s = p->scale != 0 ? p->scale : 1.0;
    for (c = 0; c < DCTVOL_QPLANES; c++)
        e.qstep[c] = dctvol__qstep(c, s, p->qbits ? p->qbits : e.bits);
    for (n = 0; n < 512; n++)
        e.qeff[n] = (double)e.qstep[dctvol__plane_of[n]] / DCTVOL_QSTEP_ONE;

    /* pass 1: statistics */
    e.progress_base = 0;
    e.progress_span = e.writing ? 0.45 : 0.5;
    r = run_pass(&e, 1);
    if (!r)
        r = build_tables(&e);
    /* pass 2: DC segment sizes (only needed to place the sections) */
    if (!r) {
        uint8_t scratch[2 * DCTVOL__TABLE_MAX];
        size_t dct = dctvol__huff_write_table(e.dclen, DCTVOL_DC_SYMBOLS, scratch, sizeof scratch);
        size_t act = dctvol__huff_write_table(e.aclen, DCTVOL_AC_SYMBOLS, scratch, sizeof scratch);
        e.index_off = DCTVOL__HEADER_SIZE + dct + act + 4;
        e.dc_off = e.index_off + (uint64_t)e.total_mb * DCTVOL__INDEX_ENTRY;
        if (e.writing) {
            e.progress_base = 0.45;
            e.progress_span = 0.1;
            e.st.max_dc_size = 0;
            r = run_pass(&e, 2);
        }
    }
    /* pass 3: coding */
    if (!r) {
        e.ac_off = e.dc_off + e.dc_size;
        e.dc_pos = e.dc_off;
        e.ac_pos = e.ac_off;
        e.progress_base = e.writing ? 0.55 : 0.5;
        e.progress_span = e.writing ? 0.45 : 0.5;
        e.st.max_dc_size = e.st.max_ac_size = 0;
        r = run_pass(&e, 3);
    }
    if (!r && e.writing && e.dc_pos != e.dc_off + e.dc_size)
        r = DCTVOL_E_ARG; /* pass 2 and 3 disagree: a bug, never a silent bad file */
    if (!r) {
        if (!e.writing) {
            /* measure only: the sections as they would be laid out */
            e.dc_size = e.st.dc_bytes;
            e.ac_off = e.dc_off + e.dc_size;
            e.ac_pos = e.ac_off + e.st.ac_bytes;
        }
        hsize = make_header(&e, p, s, hdr, sizeof hdr);
        r = hsize ? write_out(&e, 0, hdr, hsize) : DCTVOL_E_NOMEM;
    }
    if (own && io->alloc.free)
        io->alloc.free(io->alloc.ctx, own);
    if (r)
        return r;

    e.st.file_size = e.ac_pos;
    e.st.header_bytes = e.index_off;
    e.st.index_bytes = (uint64_t)e.total_mb * DCTVOL__INDEX_ENTRY;
    e.st.voxels = (uint64_t)e.dims[0] * e.dims[1] * e.dims[2];
    e.st.macroblocks = e.total_mb;
    e.st.snr_db = e.st.err_sq > 0 ? 10.0 * log10(e.st.sum_sq / e.st.err_sq) : HUGE_VAL;
    {
        double peak = (double)((1u << e.bits) - 1u);
        double mse = e.st.err_sq / (double)e.st.voxels;
        e.st.psnr_db = mse > 0 ? 10.0 * log10(peak * peak / mse) : HUGE_VAL;
    }
    if (stats)
        *stats = e.st;
    return 0;
}
