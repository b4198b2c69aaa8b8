/*
 * decode.c - the random-access decoder: open and validate a .dcv file, read
 * one macro-block's index entry, DC segment and AC segment, and decode its
 * 8^3 blocks (entropy decoding, dequantization, fixed-point IDCT), or their
 * transform-domain statistics (paper Section VII: mean eq. 16, standard
 * deviation eq. 18, last non-zero zigzag index of Section VIII.C, and a
 * rigorous range of the decoded voxels), or the DC-only preview.
 *
 * No heap, no floating point: everything lives in the caller's
 * dctvol_decoder. Every value read from the file is checked before use;
 * coded data is read through a bounded buffer and a bit reader that cannot
 * run past the segment.
 */
#include <string.h>

#include "internal.h"
#include "huffman.h"

#define OPEN_MAGIC DCTVOL__DEC_MAGIC

typedef char dcbuf_size_check[sizeof(((dctvol_decoder *)0)->dcbuf) == DCTVOL__DC_SEG_MAX ? 1 : -1];

/* ---- source access --------------------------------------------------------- */

int dctvol__src_read(dctvol_decoder *dec, uint64_t off, void *dst, size_t len)
{
    int r;
    if (dec->src.size && (off > dec->src.size || len > dec->src.size - off))
        return DCTVOL_E_EOF;
    dec->reads++;
    dec->bytes_read += len;
    r = dec->src.read(dec->src.ctx, off, dst, len);
    if (r == 0)
        return 0;
    return r < 0 ? r : DCTVOL_E_IO;
}

/* ---- header ------------------------------------------------------------------ */

static int f32_positive(uint32_t u)
{
    /* sign 0, finite, non-zero */
    return (u >> 31) == 0 && ((u >> 23) & 0xffu) != 0xffu && u != 0;
}

static int f64_positive(uint64_t u)
{
    return (u >> 63) == 0 && ((u >> 52) & 0x7ffu) != 0x7ffu && u != 0;
}

static int add_ok(uint64_t a, uint64_t b, uint64_t *sum)
{
    if (a > UINT64_MAX - b)
        return 0;
    *sum = a + b;
    return 1;
}

static int check_tables(const dctvol__huff_table *dc, const dctvol__huff_table *ac)
{
    unsigned n;
    for (n = 0; n < dc->nsym; n++)
        if (dc->sym[n] > DCTVOL_MAX_SIZE)
            return DCTVOL_E_HUFF_TABLE;
    for (n = 0; n < ac->nsym; n++) {
        unsigned size = ac->sym[n] & 31u, run = ac->sym[n] >> 5;
        if (size > DCTVOL_MAX_SIZE || (size == 0 && run != 0 && run != 15))
            return DCTVOL_E_HUFF_TABLE;
    }
    return 0;
}

static int parse_header(dctvol_decoder *dec, const uint8_t *h, const dctvol_limits *lim,
                        uint32_t *dctab, uint32_t *actab)
{
    dctvol_info *in = &dec->info;
    uint64_t nmb, end, voxels;
    int32_t shift;
    unsigned a, c, maxbits, ov;

    if (memcmp(h + DCTVOL__H_MAGIC, dctvol__magic, 8) != 0)
        return DCTVOL_E_MAGIC;
    in->format_major = dctvol__rd16(h + DCTVOL__H_MAJOR);
    in->format_minor = dctvol__rd16(h + DCTVOL__H_MINOR);
    if (in->format_major < DCTVOL_FORMAT_MAJOR || in->format_major > DCTVOL_FORMAT_MAJOR_MAX)
        return DCTVOL_E_VERSION;
    ov = dctvol_info_overlap(in);
    if (dctvol_crc32(0, h, DCTVOL__H_CRC) != dctvol__rd32(h + DCTVOL__H_CRC))
        return DCTVOL_E_HEADER_CRC;

    for (a = 0; a < 3; a++) {
        uint32_t sp = dctvol__rd32(h + DCTVOL__H_SPACING + 4 * a);
        in->dims[a] = dctvol__rd32(h + DCTVOL__H_DIMS + 4 * a);
        if (in->dims[a] < 1 || in->dims[a] > DCTVOL_MAX_DIM)
            return DCTVOL_E_DIMS;
        if (!f32_positive(sp))
            return DCTVOL_E_HEADER;
        memcpy(&in->spacing[a], &sp, 4);
        in->mb_count[a] = dctvol_part_count(in->dims[a], ov);
    }
    in->type = h[DCTVOL__H_TYPE];
    in->bits = h[DCTVOL__H_BITS];
    if (in->type < DCTVOL_U8 || in->type > DCTVOL_I16)
        return DCTVOL_E_HEADER;
    maxbits = in->type == DCTVOL_U8 ? 8u : 16u;
    if (in->bits < 1 || in->bits > maxbits)
        return DCTVOL_E_HEADER;
    if (h[DCTVOL__H_BLOCK] != DCTVOL_BLOCK || h[DCTVOL__H_MBSIZE] != DCTVOL_MB ||
        h[DCTVOL__H_OVERLAP] != ov || h[DCTVOL__H_FLAGS] != 0 ||
        dctvol__rd16(h + DCTVOL__H_RES0) != 0)
        return DCTVOL_E_HEADER;
    for (a = DCTVOL__H_RES1; a < DCTVOL__H_CRC; a++)
        if (h[a] != 0)
            return DCTVOL_E_HEADER;
    {
        uint64_t su = dctvol__rd64(h + DCTVOL__H_SCALE);
        if (!f64_positive(su))
            return DCTVOL_E_HEADER;
        memcpy(&in->scale, &su, 8);
    }
    for (c = 0; c < DCTVOL_QPLANES; c++) {
        in->qstep[c] = dctvol__rd32(h + DCTVOL__H_QSTEP + 4 * c);
        if (in->qstep[c] < 1 || in->qstep[c] > DCTVOL_QSTEP_MAX)
            return DCTVOL_E_HEADER;
    }
    dctvol__range(in->type, in->bits, &shift, &in->vmin, &in->vmax);
    in->level_shift = (int32_t)dctvol__rd32(h + DCTVOL__H_SHIFT);
    if (in->level_shift != shift)
        return DCTVOL_E_HEADER;

    nmb = (uint64_t)in->mb_count[0] * in->mb_count[1] * in->mb_count[2];
    if (nmb > DCTVOL_MAX_MB || dctvol__rd32(h + DCTVOL__H_NMB) != nmb)
        return DCTVOL_E_DIMS;
    in->mb_total = (uint32_t)nmb;
    voxels = (uint64_t)in->dims[0] * in->dims[1] * in->dims[2];
    if (lim && lim->max_voxels && voxels > lim->max_voxels)
        return DCTVOL_E_LIMIT;

    /* sections: exactly [header+tables][index][DC][AC], nothing between */
    *dctab = dctvol__rd32(h + DCTVOL__H_DCTAB);
    *actab = dctvol__rd32(h + DCTVOL__H_ACTAB);
    if (*dctab < 34 || *dctab > DCTVOL__DC_TABLE_BYTES_MAX || *actab < 34 ||
        *actab > DCTVOL__AC_TABLE_BYTES_MAX)
        return DCTVOL_E_HUFF_TABLE;
    in->index_offset = dctvol__rd64(h + DCTVOL__H_INDEX);
    in->dc_offset = dctvol__rd64(h + DCTVOL__H_DCOFF);
    in->dc_size = dctvol__rd64(h + DCTVOL__H_DCSIZE);
    in->ac_offset = dctvol__rd64(h + DCTVOL__H_ACOFF);
    in->ac_size = dctvol__rd64(h + DCTVOL__H_ACSIZE);
    in->file_size = dctvol__rd64(h + DCTVOL__H_FSIZE);
    if (dctvol__rd32(h + DCTVOL__H_HSIZE) != DCTVOL__HEADER_SIZE + *dctab + *actab + 4u ||
        in->index_offset != DCTVOL__HEADER_SIZE + (uint64_t)*dctab + *actab + 4u)
        return DCTVOL_E_HEADER;
    if (!add_ok(in->index_offset, nmb * DCTVOL__INDEX_ENTRY, &end) || in->dc_offset != end ||
        !add_ok(in->dc_offset, in->dc_size, &end) || in->ac_offset != end ||
        !add_ok(in->ac_offset, in->ac_size, &end) || in->file_size != end)
        return DCTVOL_E_RANGE;
    /* every macro-block has at least one byte in each section */
    if (in->dc_size < nmb || in->ac_size < nmb || in->dc_size > nmb * DCTVOL__DC_SEG_MAX ||
        in->ac_size > nmb * DCTVOL__AC_SEG_MAX)
        return DCTVOL_E_RANGE;
    if (dec->src.size && dec->src.size < in->file_size)
        return DCTVOL_E_EOF;
    /* a 1.0 file ends with its AC section (a 1.1 file's end is checked with
     * its geometry block, dctvol_decoder_geometry; a later minor's is its own) */
    if (dec->src.size && in->format_minor == 0 && dec->src.size != in->file_size)
        return DCTVOL_E_TRAILING;
    if (lim && lim->max_file_size && in->file_size > lim->max_file_size)
        return DCTVOL_E_LIMIT;
    return 0;
}

int dctvol_decoder_open(dctvol_decoder *dec, const dctvol_source *src, const dctvol_limits *lim)
{
    uint32_t dct, act, crc;
    size_t used;
    int r;
    if (!dec)
        return DCTVOL_E_ARG;
    memset(dec, 0, offsetof(dctvol_decoder, coef));
    dec->status = DCTVOL_E_STATE;
    dec->error_mb = UINT32_MAX;
    if (!src || !src->read)
        return DCTVOL_E_ARG;
    dec->src = *src;
    r = dctvol__src_read(dec, 0, dec->io, DCTVOL__HEADER_SIZE);
    if (!r)
        r = parse_header(dec, dec->io, lim, &dct, &act);
    if (!r)
        r = dctvol__src_read(dec, DCTVOL__HEADER_SIZE, dec->io, (size_t)dct + act + 4u);
    if (!r) {
        crc = dctvol__rd32(dec->io + dct + act);
        if (dctvol_crc32(0, dec->io, (size_t)dct + act) != crc)
            r = DCTVOL_E_HEADER_CRC;
    }
    if (!r) {
        r = dctvol__huff_parse(&dec->dc_table, dec->io, dct, DCTVOL_DC_SYMBOLS, &used);
        if (!r && used != dct)
            r = DCTVOL_E_HUFF_TABLE;
    }
    if (!r) {
        r = dctvol__huff_parse(&dec->ac_table, dec->io + dct, act, DCTVOL_AC_SYMBOLS, &used);
        if (!r && used != act)
            r = DCTVOL_E_HUFF_TABLE;
    }
    if (!r)
        r = check_tables(&dec->dc_table, &dec->ac_table);
    if (r) {
        dec->status = r;
        return r;
    }
    memset(dec->coef, 0, sizeof dec->coef);
    {
        unsigned n;
        for (n = 0; n < 512; n++)
            dec->zstep[n] = dec->info.qstep[dctvol__plane_of[dctvol_zigzag[n]]];
    }
    dec->status = 0;
    dec->magic_open = OPEN_MAGIC;
    return 0;
}

int dctvol__dec_ready(const dctvol_decoder *dec)
{
    if (!dec || dec->magic_open != OPEN_MAGIC)
        return DCTVOL_E_STATE;
    return dec->status ? DCTVOL_E_STATE : 0;
}

int dctvol_decoder_info(const dctvol_decoder *dec, dctvol_info *info)
{
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (!info)
        return DCTVOL_E_ARG;
    *info = dec->info;
    return 0;
}

int dctvol_decoder_set_idct(dctvol_decoder *dec, unsigned kind)
{
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (kind != DCTVOL_IDCT_ACCURATE && kind != DCTVOL_IDCT_FAST)
        return DCTVOL_E_ARG;
    dec->idct = kind;
    return 0;
}

uint32_t dctvol_decoder_error_mb(const dctvol_decoder *dec)
{
    return dec ? dec->error_mb : UINT32_MAX;
}

uint64_t dctvol_decoder_bytes_read(const dctvol_decoder *dec)
{
    return dec ? dec->bytes_read : 0;
}

uint32_t dctvol_mb_index(const dctvol_decoder *dec, uint32_t px, uint32_t py, uint32_t pz)
{
    const dctvol_info *in = &dec->info;
    return (pz * in->mb_count[1] + py) * in->mb_count[0] + px;
}

/* ---- index entries ------------------------------------------------------------ */

static void mb_geometry(const dctvol_info *in, uint32_t mb, dctvol_mb_info *o)
{
    const unsigned ov = dctvol_info_overlap(in);
    unsigned a;
    o->pos[0] = mb % in->mb_count[0];
    o->pos[1] = mb / in->mb_count[0] % in->mb_count[1];
    o->pos[2] = mb / in->mb_count[0] / in->mb_count[1];
    for (a = 0; a < 3; a++) {
        o->origin[a] = dctvol_part_origin(o->pos[a], ov);
        o->size[a] = dctvol_part_size(in->dims[a], o->pos[a], ov);
        dctvol_part_owned(in->dims[a], o->pos[a], ov, &o->own_lo[a], &o->own_hi[a]);
    }
    o->blocks = o->size[0] / 8 * (o->size[1] / 8) * (o->size[2] / 8);
}

static int parse_entry(const dctvol_info *in, uint32_t mb, const uint8_t *e, dctvol_mb_info *o)
{
    uint64_t end;
    mb_geometry(in, mb, o);
    if (dctvol_crc32(0, e, DCTVOL__E_CRC) != dctvol__rd32(e + DCTVOL__E_CRC))
        return DCTVOL_E_INDEX_CRC;
    o->dc_offset = dctvol__rd64(e + DCTVOL__E_DCOFF);
    o->ac_offset = dctvol__rd64(e + DCTVOL__E_ACOFF);
    o->dc_size = dctvol__rd32(e + DCTVOL__E_DCSIZE);
    o->ac_size = dctvol__rd32(e + DCTVOL__E_ACSIZE);
    o->dc_crc = dctvol__rd32(e + DCTVOL__E_DCCRC);
    o->ac_crc = dctvol__rd32(e + DCTVOL__E_ACCRC);
    o->vmin = (int32_t)dctvol__rd32(e + DCTVOL__E_VMIN);
    o->vmax = (int32_t)dctvol__rd32(e + DCTVOL__E_VMAX);
    if (dctvol__rd32(e + DCTVOL__E_RES) != 0 || o->vmin > o->vmax || o->vmin < in->vmin ||
        o->vmax > in->vmax)
        return DCTVOL_E_INDEX;
    if (o->dc_size < 1 || o->dc_size > o->blocks * 5u || o->ac_size < 1 ||
        o->ac_size > o->blocks * (DCTVOL__AC_SEG_MAX / 64u))
        return DCTVOL_E_INDEX;
    if (o->dc_offset < in->dc_offset || !add_ok(o->dc_offset, o->dc_size, &end) ||
        end > in->dc_offset + in->dc_size)
        return DCTVOL_E_RANGE;
    if (o->ac_offset < in->ac_offset || !add_ok(o->ac_offset, o->ac_size, &end) ||
        end > in->ac_offset + in->ac_size)
        return DCTVOL_E_RANGE;
    return 0;
}

int dctvol_mb_info_get(dctvol_decoder *dec, uint32_t mb, dctvol_mb_info *out)
{
    uint8_t e[DCTVOL__INDEX_ENTRY];
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (!out)
        return DCTVOL_E_ARG;
    if (mb >= dec->info.mb_total)
        return DCTVOL_E_MB;
    r = dctvol__src_read(dec, dec->info.index_offset + (uint64_t)mb * DCTVOL__INDEX_ENTRY, e, sizeof e);
    if (!r)
        r = parse_entry(&dec->info, mb, e, out);
    if (r)
        dec->error_mb = mb;
    return r;
}

/* ---- coded segments -------------------------------------------------------------- */

/* Bit reader hook for the AC segment: the next chunk, with its CRC. */
static int ac_refill(void *ctx, const uint8_t **p, const uint8_t **end)
{
    dctvol_decoder *dec = (dctvol_decoder *)ctx;
    size_t n;
    int r;
    if (dec->seg_left == 0)
        return 1;
    n = dec->seg_left < DCTVOL_IO_BUF ? (size_t)dec->seg_left : DCTVOL_IO_BUF;
    r = dctvol__src_read(dec, dec->seg_pos, dec->io, n);
    if (r)
        return r;
    dec->seg_crc = dctvol_crc32(dec->seg_crc, dec->io, n);
    dec->seg_pos += n;
    dec->seg_left -= n;
    *p = dec->io;
    *end = dec->io + n;
    return 0;
}

/* Bits of the segment consumed by the reader; 'fetched' bytes were given to it. */
static uint64_t bits_used(const dctvol__bitreader *br, uint64_t fetched)
{
    return 8u * (fetched - (uint64_t)(br->end - br->p) + br->pad_bytes) - br->nbits;
}

/* The segment must end in the last byte that holds a used bit, and the rest
 * of that byte must be zero (FORMAT.md sections 8, 9). That byte was buffered
 * whole when its first bit was used, so its padding bits are the next ones. */
static int segment_done(const dctvol__bitreader *br, uint64_t fetched, uint64_t size)
{
    uint64_t used;
    unsigned pad;
    if (dctvol__br_overrun(br))
        return DCTVOL_E_SEGMENT;
    used = bits_used(br, fetched);
    if ((used + 7u) / 8u != size)
        return DCTVOL_E_SEGMENT;
    pad = (unsigned)((8u - used % 8u) % 8u);
    if (pad > br->nbits)
        return DCTVOL_E_SEGMENT;
    return pad && dctvol__br_peek(br, pad) != 0 ? DCTVOL_E_SYNTAX : 0;
}

/* Per-block callback of the decode loop. */
typedef int (*block_fn)(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by,
                        unsigned bz, unsigned nnz, unsigned last, int64_t ss_ac);

/* Decode the DC segment value of one block. */
static int decode_dc(dctvol_decoder *dec, dctvol__bitreader *br, int32_t *pred)
{
    int sym;
    unsigned size;
    int64_t v, f;
    dctvol__br_fill(br);
    sym = dctvol__huff_decode(br, &dec->dc_table);
    if (sym < 0)
        return DCTVOL_E_HUFF_CODE;
    size = (unsigned)sym;
    v = *pred;
    if (size)
        v += dctvol__extend(dctvol__br_get(br, size), size);
    f = dctvol__dequant((int32_t)(v < -(1 << 30) ? -(1 << 30) : v > (1 << 30) ? (1 << 30) : v),
                        dec->info.qstep[0]);
    if (f > dctvol__coef_max(dec->info.bits) || f < -dctvol__coef_max(dec->info.bits))
        return DCTVOL_E_COEF;
    *pred = (int32_t)v;
    dec->coef[0] = (int32_t)f;
    return 0;
}

/* Decode the AC coefficients of one block into dec->coef (zero elsewhere).
 * The hot loop of the decoder: the bit reader lives in locals. */
static int decode_ac(dctvol_decoder *dec, dctvol__bitreader *brp, unsigned *nnz, unsigned *last,
                     int64_t *ss_ac)
{
    const dctvol__huff_table *t = &dec->ac_table;
    const uint64_t lim = (uint64_t)dctvol__coef_max(dec->info.bits);
    const uint32_t *zstep = dec->zstep;
    int32_t *coef = dec->coef;
    uint16_t *nzpos = dec->nzpos;
    dctvol__bitreader br = *brp;
    int64_t ss = 0;
    unsigned n = 1, k = 0, lastn = 0;
    int r = 0;
    while (n < 512) {
        int sym;
        unsigned run, size, z;
        int32_t v;
        uint64_t a;
        dctvol__br_fill(&br);
        sym = dctvol__huff_decode(&br, t);
        if (sym < 0) {
            r = DCTVOL_E_HUFF_CODE;
            break;
        }
        run = (unsigned)sym >> 5;
        size = (unsigned)sym & 31u;
        if (size == 0) {
            if (run == 0)
                break; /* EOB */
            n += 16;   /* ZRL (the only other size-0 symbol a table may hold) */
            if (n > 512) {
                r = DCTVOL_E_OVERRUN;
                break;
            }
            continue;
        }
        n += run;
        if (n >= 512) {
            r = DCTVOL_E_OVERRUN;
            break;
        }
        v = dctvol__extend(dctvol__br_get(&br, size), size);
        /* dequantize: round(|v| step / 256), halves away from zero */
        a = ((uint64_t)(v < 0 ? -(int64_t)v : v) * zstep[n] + DCTVOL_QSTEP_ONE / 2) >> 8;
        if (a > lim) {
            r = DCTVOL_E_COEF;
            break;
        }
        z = dctvol_zigzag[n];
        coef[z] = v < 0 ? -(int32_t)a : (int32_t)a;
        nzpos[k++] = (uint16_t)z;
        ss += (int64_t)(a * a);
        lastn = n;
        n++;
    }
    /* a ZRL must have a value after it in its block: not an EOB, not the end */
    if (!r && n != lastn + 1u)
        r = DCTVOL_E_SYNTAX;
    *brp = br;
    *nnz = k;
    *last = lastn;
    *ss_ac = ss;
    return r;
}

/*
 * Decode every block of a macro-block, calling fn for each with dec->coef
 * holding its dequantized coefficients. The segments' CRCs are checked; a
 * decode error in a segment whose CRC fails is reported as DCTVOL_E_CRC.
 */
static int decode_blocks_dc(dctvol_decoder *dec, uint32_t mb, dctvol_mb_info *mi, block_fn fn, void *ctx,
                            int dc_only)
{
    dctvol__bitreader dcbr, acbr;
    const int64_t lim2 = (int64_t)1 << (2 * dec->info.bits + 10);
    unsigned bx, by, bz, b = 0, nnz = 0, k;
    int32_t pred = 0;
    int r;

    r = dctvol_mb_info_get(dec, mb, mi);
    if (r)
        return r;
    r = dctvol__src_read(dec, mi->dc_offset, dec->dcbuf, mi->dc_size);
    if (r)
        goto fail;
    if (dctvol_crc32(0, dec->dcbuf, mi->dc_size) != mi->dc_crc) {
        r = DCTVOL_E_CRC;
        goto fail;
    }
    dctvol__br_init(&dcbr, dec->dcbuf, dec->dcbuf + mi->dc_size, NULL, NULL);
    if (dc_only) {
        /* the DC segment alone (level 3): the AC segment is not read */
        for (b = 0; b < mi->blocks; b++) {
            r = decode_dc(dec, &dcbr, &pred);
            if (!r && dctvol__br_overrun(&dcbr))
                r = DCTVOL_E_SEGMENT;
            if (!r)
                r = fn(dec, ctx, b, b % (mi->size[0] / 8), b / (mi->size[0] / 8) % (mi->size[1] / 8),
                       b / (mi->size[0] / 8) / (mi->size[1] / 8), 0, 0, 0);
            if (r)
                break;
        }
        if (!r)
            r = segment_done(&dcbr, mi->dc_size, mi->dc_size);
        dec->coef[0] = 0;
        if (!r)
            return 0;
        goto fail;
    }
    dec->seg_pos = mi->ac_offset;
    dec->seg_left = mi->ac_size;
    dec->seg_crc = 0;
    dctvol__br_init(&acbr, dec->io, dec->io, ac_refill, dec);

    for (bz = 0; bz < mi->size[2] / 8; bz++)
        for (by = 0; by < mi->size[1] / 8; by++)
            for (bx = 0; bx < mi->size[0] / 8; bx++, b++) {
                unsigned last = 0;    /* last and ss_ac are set by decode_ac before */
                int64_t ss_ac = 0, f0; /* any use; zeroed for gcc -Wmaybe-uninitialized */
                for (k = 0; k < nnz; k++)
                    dec->coef[dec->nzpos[k]] = 0;
                nnz = 0;
                r = decode_dc(dec, &dcbr, &pred);
                if (!r)
                    r = decode_ac(dec, &acbr, &nnz, &last, &ss_ac);
                /* a failed read of the AC segment wins over whatever the
                 * zero bits shifted in after it decoded to */
                if (acbr.err)
                    r = acbr.err;
                if (!r && (dctvol__br_overrun(&dcbr) || dctvol__br_overrun(&acbr)))
                    r = DCTVOL_E_SEGMENT;
                f0 = dec->coef[0];
                if (!r && ss_ac + f0 * f0 > lim2)
                    r = DCTVOL_E_COEF;
                if (!r)
                    r = fn(dec, ctx, b, bx, by, bz, nnz, last, ss_ac);
                if (r)
                    goto drain;
            }
    r = segment_done(&dcbr, mi->dc_size, mi->dc_size);
    if (!r)
        r = segment_done(&acbr, mi->ac_size - dec->seg_left, mi->ac_size);
drain:
    for (k = 0; k < nnz; k++)
        dec->coef[dec->nzpos[k]] = 0;
    dec->coef[0] = 0;
    if (r == DCTVOL_E_IO || r == DCTVOL_E_EOF || acbr.err)
        goto fail;
    /* read what is left of the AC segment to settle its checksum */
    while (dec->seg_left > 0) {
        const uint8_t *p, *e;
        int rr = ac_refill(dec, &p, &e);
        if (rr < 0) {
            r = rr;
            goto fail;
        }
    }
    if (dec->seg_crc != mi->ac_crc)
        r = DCTVOL_E_CRC;
    if (!r)
        return 0;
fail:
    dec->error_mb = mb;
    return r;
}

static int decode_blocks(dctvol_decoder *dec, uint32_t mb, dctvol_mb_info *mi, block_fn fn, void *ctx)
{
    return decode_blocks_dc(dec, mb, mi, fn, ctx, 0);
}

/* ---- whole macro-blocks ---------------------------------------------------------------- */

typedef struct out_ctx {
    void *dst;
} out_ctx;

static int put_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                     unsigned nnz, unsigned last, int64_t ss_ac)
{
    const int16_t *s = dec->block;
    const int32_t shift = dec->info.level_shift;
    size_t base = ((size_t)(8 * bz) * DCTVOL_MB + 8 * by) * DCTVOL_MB + 8 * bx;
    unsigned y, z, x;
    (void)b;
    (void)nnz;
    (void)last;
    (void)ss_ac;
    if (dec->idct == DCTVOL_IDCT_FAST)
        dctvol__idct_fast(dec->coef, dec->block, dec->info.bits);
    else
        dctvol__idct(dec->coef, dec->block, dec->info.bits);
    switch (dec->info.type) {
    case DCTVOL_U8: {
        uint8_t *d = (uint8_t *)((out_ctx *)ctx)->dst + base;
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++, s += 8) {
                uint8_t *row = d + (z * DCTVOL_MB + y) * DCTVOL_MB;
                for (x = 0; x < 8; x++)
                    row[x] = (uint8_t)(s[x] + shift);
            }
        break;
    }
    case DCTVOL_U16: {
        uint16_t *d = (uint16_t *)((out_ctx *)ctx)->dst + base;
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++, s += 8) {
                uint16_t *row = d + (z * DCTVOL_MB + y) * DCTVOL_MB;
                for (x = 0; x < 8; x++)
                    row[x] = (uint16_t)(s[x] + shift);
            }
        break;
    }
    default: {
        int16_t *d = (int16_t *)((out_ctx *)ctx)->dst + base;
        for (z = 0; z < 8; z++)
            for (y = 0; y < 8; y++, s += 8)
                memcpy(d + (z * DCTVOL_MB + y) * DCTVOL_MB, s, 8 * sizeof *s);
        break;
    }
    }
    return 0;
}

static void block_stats(const dctvol_decoder *dec, unsigned nnz, unsigned last, int64_t ss_ac,
                        dctvol_block_stats *o);

typedef struct ex_ctx {
    out_ctx oc;
    dctvol_block_fn decide;
    void *ctx;
} ex_ctx;

/* Store value v (in the type's range) as element i of dst, of the file's
 * storage type. */
static void put_value(void *dst, unsigned type, size_t i, int32_t v)
{
    if (type == DCTVOL_U8)
        ((uint8_t *)dst)[i] = (uint8_t)v;
    else if (type == DCTVOL_U16)
        ((uint16_t *)dst)[i] = (uint16_t)v;
    else
        ((int16_t *)dst)[i] = (int16_t)v;
}

/* Fill a block of the output with one value. */
static void fill_block(dctvol_decoder *dec, void *dst, unsigned bx, unsigned by, unsigned bz, int32_t v)
{
    size_t base = ((size_t)(8 * bz) * DCTVOL_MB + 8 * by) * DCTVOL_MB + 8 * bx;
    unsigned y, z, x;
    for (z = 0; z < 8; z++)
        for (y = 0; y < 8; y++) {
            size_t o = base + (z * DCTVOL_MB + y) * DCTVOL_MB;
            for (x = 0; x < 8; x++)
                put_value(dst, dec->info.type, o + x, v);
        }
}

static int ex_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                    unsigned nnz, unsigned last, int64_t ss_ac)
{
    ex_ctx *x = (ex_ctx *)ctx;
    dctvol_block_stats st;
    unsigned act;
    int64_t m;
    block_stats(dec, nnz, last, ss_ac, &st);
    act = x->decide(x->ctx, b, &st);
    if (act == DCTVOL_BLOCK_NONE)
        return 0;
    if (act != DCTVOL_BLOCK_MEAN)
        return put_block(dec, &x->oc, b, bx, by, bz, nnz, last, ss_ac);
    m = st.mean_q8 >= 0 ? (st.mean_q8 + 128) / 256 : -((-(int64_t)st.mean_q8 + 127) / 256);
    m = m < dec->info.vmin ? dec->info.vmin : m > dec->info.vmax ? dec->info.vmax : m;
    fill_block(dec, x->oc.dst, bx, by, bz, (int32_t)m);
    return 0;
}

int dctvol_decode_mb_ex(dctvol_decoder *dec, uint32_t mb, void *dst, size_t dst_bytes, dctvol_block_fn decide,
                        void *ctx)
{
    dctvol_mb_info mi;
    ex_ctx x;
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (!dst || dst_bytes < (size_t)DCTVOL_MB_VOXELS * (dec->info.type == DCTVOL_U8 ? 1u : 2u))
        return DCTVOL_E_ARG;
    if (mb >= dec->info.mb_total)
        return DCTVOL_E_MB;
    x.oc.dst = dst;
    x.decide = decide;
    x.ctx = ctx;
    return decode_blocks(dec, mb, &mi, decide ? ex_block : put_block, decide ? (void *)&x : (void *)&x.oc);
}

int dctvol_decode_mb(dctvol_decoder *dec, uint32_t mb, void *dst, size_t dst_bytes)
{
    return dctvol_decode_mb_ex(dec, mb, dst, dst_bytes, NULL, NULL);
}

/* For the tests: each block's dequantized coefficients, as the decoder
 * hands them to its inverse transforms. */
typedef struct coef_ctx {
    void (*fn)(void *ctx, unsigned b, const int32_t coef[512]);
    void *ctx;
} coef_ctx;

static int coef_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                      unsigned nnz, unsigned last, int64_t ss_ac)
{
    const coef_ctx *cc = (const coef_ctx *)ctx;
    (void)bx, (void)by, (void)bz, (void)nnz, (void)last, (void)ss_ac;
    cc->fn(cc->ctx, b, dec->coef);
    return 0;
}

int dctvol__decode_mb_coefs(dctvol_decoder *dec, uint32_t mb, void (*fn)(void *ctx, unsigned b, const int32_t coef[512]),
                            void *ctx)
{
    dctvol_mb_info mi;
    coef_ctx cc;
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (mb >= dec->info.mb_total || !fn)
        return DCTVOL_E_ARG;
    cc.fn = fn;
    cc.ctx = ctx;
    return decode_blocks(dec, mb, &mi, coef_block, &cc);
}

/* ---- levels: the volume at 1/2, 1/4, 1/8 of its resolution -------------------------------- */

/*
 * Level l has cells of f = 2^l voxels; cell g of an axis is centred at voxel
 * position c = f g + (f - 1)/2, on one grid for the whole file. Twice that,
 * 2c = f (2g + 1) - 1, is an odd integer: every centre is a half-integer,
 * between two voxels. Its value is taken in the 8^3 block of the macro-block
 * that holds voxel floor(c) (the first or last block when c is outside the
 * macro-block), at t = c - (origin + 8 b), the position within that block:
 * the block's first 8/f harmonics per axis evaluated there
 * (dctvol__idct_at), i.e. the block low-passed to the level's band and
 * sampled at the cell's centre; at level 3 that is the block mean.
 */

uint32_t dctvol_level_dim(uint32_t L, unsigned level)
{
    if (level > 3)
        return 0;
    return (uint32_t)(((uint64_t)L + (1u << level) - 1) >> level);
}

void dctvol_level_owned(uint32_t L, uint32_t i, unsigned level, uint32_t *lo, uint32_t *hi)
{
    dctvol_part_level_owned(L, i, DCTVOL_MB_OVERLAP, level, lo, hi);
}

void dctvol_part_level_owned(uint32_t L, uint32_t i, unsigned overlap, unsigned level, uint32_t *lo, uint32_t *hi)
{
    uint32_t olo, ohi, f, n;
    uint64_t g0, g1;
    dctvol_part_owned(L, i, overlap, &olo, &ohi);
    if (level == 0 || level > 3) {
        *lo = level ? 1 : olo;
        *hi = level ? 0 : ohi;
        return;
    }
    f = 1u << level;
    n = dctvol_level_dim(L, level);
    /* cell g's voxel floor(c) = f g + f/2 - 1, capped at L - 1 */
    g0 = olo + 1u >= f / 2 ? ((uint64_t)olo + 1u - f / 2 + f - 1) / f : 0;
    g1 = i + 1 >= dctvol_part_count(L, overlap) ? (uint64_t)n - 1 : ((uint64_t)ohi + 1u - f / 2) / f;
    if (g1 > (uint64_t)n - 1)
        g1 = (uint64_t)n - 1;
    *lo = (uint32_t)g0;
    *hi = (uint32_t)g1;
    if (g0 > g1) { /* none: an empty range */
        *lo = 1;
        *hi = 0;
    }
}

#if !DCTVOL_NO_LOD
static int64_t shift_round(int64_t v, unsigned s);
static int64_t block_mean_q8(const dctvol_decoder *dec);

typedef struct level_ctx {
    void *dst;
    unsigned n;                 /* harmonics per axis: 8 / f */
    uint32_t box[3];            /* cells per axis of dst */
    const dctvol_mb_info *mi;   /* its index entry ([vmin, vmax]), read by the loop */
    uint8_t p0[3][4], cnt[3][4];/* per axis and block: first cell of dst, count */
    uint8_t m[3][4][8];         /* and their positions in the block (dctvol__idct_at) */
    int64_t mean_q8[DCTVOL_MB_BLOCKS]; /* level 3: the block means, 1/256 */
} level_ctx;

/* Level 3: keep the block's mean (eq. 16, as dctvol_block_stats). */
static int level3_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                        unsigned nnz, unsigned last, int64_t ss_ac)
{
    level_ctx *lc = (level_ctx *)ctx;
    (void)bx, (void)by, (void)bz, (void)nnz, (void)last, (void)ss_ac;
    lc->mean_q8[b] = block_mean_q8(dec);
    return 0;
}

/* Level 3's cells: the block means are the volume's band-limited samples
 * at the block centres (o + 8 b + 7/2); a cell centre lies an integer
 * number d of voxels past one of them, so its value is the trilinear
 * interpolation with weights (8 - d)/8 and d/8 per axis, exact in
 * integers, clamped at the outermost centres (no extrapolation). */
static void level3_cells(const dctvol_decoder *dec, const level_ctx *lc, const dctvol_mb_info *mi,
                         const uint32_t g0[3], unsigned f)
{
    uint8_t b0[3][DCTVOL_MB], w[3][DCTVOL_MB];
    const unsigned nb[3] = {mi->size[0] / 8, mi->size[1] / 8, mi->size[2] / 8};
    unsigned a, x, y, z;
    size_t o = 0;
    for (a = 0; a < 3; a++)
        for (x = 0; x < lc->box[a]; x++) {
            /* centre - 7/2 - origin, an integer: (2c - 7)/2 - o */
            int64_t d = ((int64_t)f * (2 * ((int64_t)g0[a] + x) + 1) - 8) / 2 - (int64_t)mi->origin[a];
            int64_t bb = d < 0 ? 0 : d / 8;
            if (d < 0 || bb >= (int64_t)nb[a] - 1) {
                b0[a][x] = (uint8_t)(d < 0 ? 0 : nb[a] - 1);
                w[a][x] = 0;
            } else {
                b0[a][x] = (uint8_t)bb;
                w[a][x] = (uint8_t)(d - 8 * bb);
            }
        }
    for (z = 0; z < lc->box[2]; z++)
        for (y = 0; y < lc->box[1]; y++)
            for (x = 0; x < lc->box[0]; x++, o++) {
                const unsigned bx = b0[0][x], by = b0[1][y], bz = b0[2][z];
                const unsigned sx = w[0][x] ? 1u : 0u, sy = w[1][y] ? nb[0] : 0u, sz = w[2][z] ? nb[0] * nb[1] : 0u;
                const int64_t wx = w[0][x], wy = w[1][y], wz = w[2][z];
                const int64_t *m = lc->mean_q8 + (bz * nb[1] + by) * nb[0] + bx;
                int64_t v = (8 - wz) * ((8 - wy) * ((8 - wx) * m[0] + wx * m[sx]) +
                                        wy * ((8 - wx) * m[sy] + wx * m[sy + sx])) +
                            wz * ((8 - wy) * ((8 - wx) * m[sz] + wx * m[sz + sx]) +
                                  wy * ((8 - wx) * m[sz + sy] + wx * m[sz + sy + sx]));
                v = shift_round(v, 17); /* 512 x 256 */
                put_value(lc->dst, dec->info.type, o, (int32_t)(v < mi->vmin ? mi->vmin : v > mi->vmax ? mi->vmax : v));
            }
}

static int level_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                       unsigned nnz, unsigned last, int64_t ss_ac)
{
    const level_ctx *lc = (const level_ctx *)ctx;
    const int32_t shift = dec->info.level_shift;
    const unsigned bb[3] = {bx, by, bz};
    uint8_t m[3][8];
    unsigned cnt[3], a, x, y, z, k = 0;
    int32_t lo = lc->mi->vmin, hi = lc->mi->vmax;
    int16_t out[512];
    (void)b;
    for (a = 0; a < 3; a++) {
        cnt[a] = lc->cnt[a][bb[a]];
        if (!cnt[a])
            return 0; /* no cell of the box in this block */
        memcpy(m[a], lc->m[a][bb[a]], 8);
    }
    {
        /* clamp to the block's rigorous range as well (levels 1 and 2: level
         * 3 has level3_block): a transparent block stays provably
         * transparent at every level */
        dctvol_block_stats st;
        block_stats(dec, nnz, last, ss_ac, &st);
        lo = st.lo > lo ? st.lo : lo;
        hi = st.hi < hi ? st.hi : hi;
        if (lo > hi) /* cannot happen for legal data; keep the index range */
            lo = lc->mi->vmin, hi = lc->mi->vmax;
    }
    dctvol__idct_at(dec->coef, lc->n, (const uint8_t(*)[8])m, cnt, out, dec->info.bits);
    for (z = 0; z < cnt[2]; z++)
        for (y = 0; y < cnt[1]; y++) {
            size_t o = ((size_t)(lc->p0[2][bz] + z) * lc->box[1] + lc->p0[1][by] + y) * lc->box[0] + lc->p0[0][bx];
            for (x = 0; x < cnt[0]; x++, k++) {
                const int32_t v = out[k] + shift;
                put_value(lc->dst, dec->info.type, o + x, v < lo ? lo : v > hi ? hi : v);
            }
        }
    return 0;
}

/* Assign the cells g0..g0+n-1 of one axis to the blocks of a macro-block
 * (origin o, nb blocks); 0 if a cell is out of reach. */
static int level_axis(level_ctx *lc, unsigned a, uint32_t o, unsigned nb, unsigned f, uint32_t g0, uint32_t n)
{
    uint32_t k;
    memset(lc->cnt[a], 0, sizeof lc->cnt[a]);
    for (k = 0; k < n; k++) {
        /* 2c - 2o for cell g = g0 + k: f (2g + 1) - 1 - 2o */
        int64_t c2 = (int64_t)f * (2 * ((int64_t)g0 + k) + 1) - 1 - 2 * (int64_t)o;
        int64_t vb = c2 < 0 ? -1 : c2 / 2; /* floor(c - o), voxel within the macro-block */
        unsigned blk;
        if (c2 < -4 * (int64_t)f || c2 > 16 * (int64_t)nb - 2 + 4 * (int64_t)f) /* more than 2f voxels outside */
            return 0;
        blk = vb < 0 ? 0u : (unsigned)(vb / 8 >= nb ? nb - 1 : vb / 8);
        if (lc->cnt[a][blk] == 0)
            lc->p0[a][blk] = (uint8_t)k;
        if (lc->cnt[a][blk] >= 8) /* cannot happen within the reach (at most 8 / f + 4) */
            return 0;
        /* u = 2t + 1 = 2c - 2o - 16 blk + 1 */
        lc->m[a][blk][lc->cnt[a][blk]++] = (uint8_t)dctvol__fold_pos((int32_t)(c2 - 16 * (int64_t)blk + 1));
    }
    return 1;
}

#endif /* !DCTVOL_NO_LOD */

int dctvol_decode_mb_level(dctvol_decoder *dec, uint32_t mb, unsigned level, const uint32_t g0[3],
                           const uint32_t n[3], void *dst, size_t dst_bytes)
{
#if DCTVOL_NO_LOD
    int r = dctvol__dec_ready(dec);
    (void)mb, (void)level, (void)g0, (void)n, (void)dst, (void)dst_bytes;
    return r ? r : DCTVOL_E_ARG; /* built without levels */
#else
    dctvol_mb_info mi;
    level_ctx lc;
    uint64_t cells = 1;
    unsigned a;
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (level < 1 || level > 3 || !g0 || !n || !dst)
        return DCTVOL_E_ARG;
    if (mb >= dec->info.mb_total)
        return DCTVOL_E_MB;
    for (a = 0; a < 3; a++) {
        if (n[a] < 1 || n[a] > DCTVOL_MB)
            return DCTVOL_E_ARG;
        cells *= n[a];
    }
    if (dst_bytes / (dec->info.type == DCTVOL_U8 ? 1u : 2u) < cells)
        return DCTVOL_E_ARG;
    mb_geometry(&dec->info, mb, &mi);
    for (a = 0; a < 3; a++)
        if (!level_axis(&lc, a, mi.origin[a], mi.size[a] / 8, 1u << level, g0[a], n[a]))
            return DCTVOL_E_ARG;
    lc.dst = dst;
    lc.n = 8u >> level;
    lc.mi = &mi;
    for (a = 0; a < 3; a++)
        lc.box[a] = n[a];
    if (level < 3)
        return decode_blocks_dc(dec, mb, &mi, level_block, &lc, 0);
    r = decode_blocks_dc(dec, mb, &mi, level3_block, &lc, 1);
    if (!r)
        level3_cells(dec, &lc, &mi, g0, 8);
    return r;
#endif
}

/* ---- statistics in the transform domain ---------------------------------------------------- */

/*
 * B[i] = max over l of |sqrt(2/8) k(i) cos((2l+1) i pi / 16)|, the largest
 * magnitude of the 1D basis function i (eq. 6), in Q16 rounded up:
 * 1/sqrt(8) = 0.353553, cos(pi/16)/2 = 0.490393, cos(pi/8)/2 = 0.461940.
 * A voxel differs from the block mean by at most sum |F(i,j,k)| B[i]B[j]B[k]
 * over the AC coefficients.
 */
static const uint32_t basis_max_q16[8] = {23171, 32139, 30274, 32139, 23171, 32139, 30274, 32139};

static int64_t shift_round(int64_t v, unsigned s)
{
    /* round half away from zero of v / 2^s, without shifting negatives */
    int64_t h = (int64_t)1 << (s - 1);
    return v >= 0 ? (v + h) / ((int64_t)1 << s) : -((-v + h) / ((int64_t)1 << s));
}

static int64_t floor_div256(int64_t v)
{
    return v >= 0 ? v / 256 : -((-v + 255) / 256);
}

/* Stats of the block in dec->coef (nzpos lists its non-zero AC positions). */
/* The block's mean (eq. 16) in 1/256 voxel, level shift added back, from
 * its DC coefficient in dec->coef[0]. */
static int64_t block_mean_q8(const dctvol_decoder *dec)
{
    /* 256 / sqrt(512) = 11.3137084989847604 in Q24 */
    return shift_round((int64_t)dec->coef[0] * 189812532, 24) + (int64_t)dec->info.level_shift * 256;
}

static void block_stats(const dctvol_decoder *dec, unsigned nnz, unsigned last, int64_t ss_ac,
                        dctvol_block_stats *o)
{
    const dctvol_info *in = &dec->info;
    int64_t mean_q8 = block_mean_q8(dec);
    uint64_t dev_q24 = 0, dev_q8;
    int64_t lo, hi;
    unsigned k;
    for (k = 0; k < nnz; k++) {
        unsigned n = dec->nzpos[k];
        int32_t f = dec->coef[n];
        uint64_t w = (uint64_t)basis_max_q16[n & 7] * basis_max_q16[(n >> 3) & 7];
        w = (w * basis_max_q16[n >> 6] + ((1u << 24) - 1)) >> 24; /* Q24, rounded up */
        dev_q24 += (uint64_t)(f < 0 ? -(int64_t)f : f) * w;
    }
    dev_q8 = (dev_q24 + 0xffffu) >> 16;
    o->mean_q8 = (int32_t)mean_q8;
    o->sd_q8 = (uint32_t)dctvol__isqrt64((uint64_t)ss_ac * 128u);
    /* +1/256 for the rounding of mean_q8 */
    lo = floor_div256(mean_q8 - (int64_t)dev_q8 - DCTVOL__IDCT_ERR_Q8 - 1);
    hi = -floor_div256(-(mean_q8 + (int64_t)dev_q8 + DCTVOL__IDCT_ERR_Q8 + 1));
    if (dec->idct != DCTVOL_IDCT_ACCURATE) {
        lo = in->vmin;
        hi = in->vmax;
    }
    o->lo = (int32_t)(lo < in->vmin ? in->vmin : lo > in->vmax ? in->vmax : lo);
    o->hi = (int32_t)(hi < in->vmin ? in->vmin : hi > in->vmax ? in->vmax : hi);
    o->last_nz = (uint16_t)last;
    o->reserved = 0;
}

static int stats_block(dctvol_decoder *dec, void *ctx, unsigned b, unsigned bx, unsigned by, unsigned bz,
                       unsigned nnz, unsigned last, int64_t ss_ac)
{
    (void)bx;
    (void)by;
    (void)bz;
    block_stats(dec, nnz, last, ss_ac, (dctvol_block_stats *)ctx + b);
    return 0;
}

int dctvol_mb_block_stats(dctvol_decoder *dec, uint32_t mb, dctvol_block_stats *out, size_t n)
{
    dctvol_mb_info mi;
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    if (!out)
        return DCTVOL_E_ARG;
    if (mb >= dec->info.mb_total)
        return DCTVOL_E_MB;
    mb_geometry(&dec->info, mb, &mi);
    if (n < mi.blocks)
        return DCTVOL_E_ARG;
    return decode_blocks(dec, mb, &mi, stats_block, out);
}

/* ---- DC-only preview ------------------------------------------------------------------ */

/* A window on the file in part of dec->io. */
typedef struct window {
    uint8_t *buf;
    size_t cap, have;
    uint64_t pos;
} window;

static int window_get(dctvol_decoder *dec, window *w, uint64_t off, size_t len, uint64_t limit,
                      const uint8_t **p)
{
    size_t n;
    int r;
    if (off >= w->pos && off - w->pos <= w->have && len <= w->have - (size_t)(off - w->pos)) {
        *p = w->buf + (off - w->pos);
        return 0;
    }
    if (len > w->cap || off > limit || len > limit - off)
        return DCTVOL_E_RANGE;
    n = limit - off < w->cap ? (size_t)(limit - off) : w->cap;
    r = dctvol__src_read(dec, off, w->buf, n);
    if (r) {
        w->have = 0;
        return r;
    }
    w->pos = off;
    w->have = n;
    *p = w->buf;
    return 0;
}

/* Preview voxels u along an axis whose sample point min(8u+4, L-1) is owned by p. */
static void preview_range(uint32_t L, uint32_t p, unsigned ov, uint32_t *u0, uint32_t *u1)
{
    uint32_t pd = (L + 7) / 8, lo, hi, u;
    dctvol_part_owned(L, p, ov, &lo, &hi);
    u = lo >= 4 ? (lo - 4 + 7) / 8 : 0;
    *u0 = u;
    while (u < pd) {
        uint32_t g = 8 * u + 4 < L ? 8 * u + 4 : L - 1;
        if (g > hi)
            break;
        u++;
    }
    *u1 = u; /* exclusive */
}

int dctvol_decode_dc_preview(dctvol_decoder *dec, int32_t *dst, size_t count)
{
    const dctvol_info *in;
    window wi, wd;
    uint32_t pd[3], mb;
    int r = dctvol__dec_ready(dec);
    if (r)
        return r;
    in = &dec->info;
    pd[0] = (in->dims[0] + 7) / 8;
    pd[1] = (in->dims[1] + 7) / 8;
    pd[2] = (in->dims[2] + 7) / 8;
    if (!dst || count < (uint64_t)pd[0] * pd[1] * pd[2])
        return DCTVOL_E_ARG;
    wi.buf = dec->io;
    wi.cap = DCTVOL_IO_BUF / 2 / DCTVOL__INDEX_ENTRY * DCTVOL__INDEX_ENTRY;
    wi.have = 0;
    wi.pos = 0;
    wd.buf = dec->io + DCTVOL_IO_BUF / 2;
    wd.cap = DCTVOL_IO_BUF / 2;
    wd.have = 0;
    wd.pos = 0;
    for (mb = 0; mb < in->mb_total; mb++) {
        dctvol_mb_info mi;
        dctvol__bitreader br;
        const uint8_t *e, *seg;
        uint32_t u0[3], u1[3], u, v, w;
        int32_t pred = 0;
        unsigned b = 0, bx, by, bz;
        r = window_get(dec, &wi, in->index_offset + (uint64_t)mb * DCTVOL__INDEX_ENTRY, DCTVOL__INDEX_ENTRY,
                       in->dc_offset, &e);
        if (!r)
            r = parse_entry(in, mb, e, &mi);
        if (!r)
            /* cppcheck-suppress uninitStructMember ; parse_entry returned 0: mi is set */
            r = window_get(dec, &wd, mi.dc_offset, mi.dc_size, in->ac_offset, &seg);
        /* cppcheck-suppress uninitvar ; as above, mi is read only when r == 0 */
        if (!r && dctvol_crc32(0, seg, mi.dc_size) != mi.dc_crc)
            r = DCTVOL_E_CRC;
        if (r) {
            dec->error_mb = mb;
            return r;
        }
        memcpy(dec->dcbuf, seg, mi.dc_size);
        dctvol__br_init(&br, dec->dcbuf, dec->dcbuf + mi.dc_size, NULL, NULL);
        for (u = 0; u < 3; u++)
            preview_range(in->dims[u], mi.pos[u], dctvol_info_overlap(in), &u0[u], &u1[u]);
        for (bz = 0; bz < mi.size[2] / 8; bz++)
            for (by = 0; by < mi.size[1] / 8; by++)
                for (bx = 0; bx < mi.size[0] / 8; bx++, b++) {
                    dctvol_block_stats st;
                    r = decode_dc(dec, &br, &pred);
                    if (!r && dctvol__br_overrun(&br))
                        r = DCTVOL_E_SEGMENT;
                    if (r) {
                        dec->coef[0] = 0;
                        dec->error_mb = mb;
                        return r;
                    }
                    dec->nzpos[0] = 0;
                    block_stats(dec, 0, 0, 0, &st);
                    dec->coef[0] = 0;
                    /* preview voxels whose sample point falls in this block */
                    for (w = u0[2]; w < u1[2]; w++) {
                        uint32_t gz = 8 * w + 4 < in->dims[2] ? 8 * w + 4 : in->dims[2] - 1;
                        if ((gz - mi.origin[2]) / 8 != bz)
                            continue;
                        for (v = u0[1]; v < u1[1]; v++) {
                            uint32_t gy = 8 * v + 4 < in->dims[1] ? 8 * v + 4 : in->dims[1] - 1;
                            if ((gy - mi.origin[1]) / 8 != by)
                                continue;
                            for (u = u0[0]; u < u1[0]; u++) {
                                uint32_t gx = 8 * u + 4 < in->dims[0] ? 8 * u + 4 : in->dims[0] - 1;
                                if ((gx - mi.origin[0]) / 8 != bx)
                                    continue;
                                dst[((size_t)w * pd[1] + v) * pd[0] + u] =
                                    (int32_t)shift_round(st.mean_q8, 8);
                            }
                        }
                    }
                }
        r = segment_done(&br, mi.dc_size, mi.dc_size);
        if (r) {
            dec->error_mb = mb;
            return r;
        }
    }
    return 0;
}
