/*
 * encode.c - the streaming encoder's job: passes, slabs, file layout,
 * header (paper Section III, layout of Section VI); the coding of one
 * macro-block is in encode_block.c.
 *
 * The volume is read slab by slab: a slab is one z-row of macro-blocks, 32
 * slices (format 1: 29 new ones and the 3 shared with the previous slab;
 * format 2: 32 new ones), so memory grows with X*Y and not with Z. Three passes over the input:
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
 *
 * The steps are the internal entry points of encode.h, which the parallel
 * encoder (thread_encode.c) calls in the same order from several threads;
 * dctvol_encode below is the one-thread driver.
 *
 * Statistics: sum(x^2) and sum((x - x')^2) are exact integer sums (128-bit)
 * turned into double once at the end, so they do not depend on the order
 * of the terms. (The encoder before 1.0 summed in double, voxel by voxel:
 * the same values whenever that sum was exact, i.e. below 2^53, as for
 * every volume of ../shared/data.) sum(x^2) is taken over the voxels as
 * they are read in pass 3 (each voxel of the volume once), sum((x - x')^2)
 * and max |x - x'| over the voxels each macro-block owns (eq. 14).
 */
#include <math.h>
#include <string.h>

#include "internal.h"
#include "encode.h"
#include "huffman.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(DCTVOL_NO_SIMD)
#include <immintrin.h>
#define DCTVOL__ENC_AVX2 1
#define AVX2 __attribute__((target("avx2")))
#endif

/* ---- parameters and workspace ------------------------------------------------- */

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

size_t dctvol__enc_sizes(const dctvol_enc_params *p, size_t *slab, size_t *idx, size_t *dc)
{
    unsigned bits;
    uint64_t plane, row_mb;
    if (check_params(p, &bits))
        return 0;
    plane = (uint64_t)p->dims[0] * p->dims[1];
    row_mb = (uint64_t)dctvol_mb_count(p->dims[0]) * dctvol_mb_count(p->dims[1]);
    if (plane > ((uint64_t)SIZE_MAX / 4) / DCTVOL_MB || row_mb > ((uint64_t)SIZE_MAX / 4) / DCTVOL__DC_SEG_MAX)
        return 0;
    *slab = align16((size_t)(plane * DCTVOL_MB * sizeof(int16_t)));
    *idx = align16((size_t)(row_mb * DCTVOL__INDEX_ENTRY));
    *dc = align16((size_t)(row_mb * DCTVOL__DC_SEG_MAX + 8));
    return 1;
}

/* Workspace: one slab, one macro-block's AC buffer, the index entries and
 * DC segments of one slab (each macro-block's DC segment is coded in place
 * there), 16 bytes of alignment slack. */
static size_t layout(const dctvol_enc_params *p, size_t *slab, size_t *idx, size_t *dc)
{
    uint64_t total;
    if (!dctvol__enc_sizes(p, slab, idx, dc))
        return 0;
    total = (uint64_t)*slab + align16(DCTVOL__ENC_AC_BUF) + *idx + *dc + 16;
    return total > SIZE_MAX ? 0 : (size_t)total;
}

size_t dctvol_encoder_workspace_size(const dctvol_enc_params *p)
{
    size_t a, b, c;
    return layout(p, &a, &b, &c);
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

int dctvol__enc_init(dctvol__enc *e, const dctvol_enc_params *p, const dctvol_enc_tuning *tune, unsigned major,
                     const dctvol_encoder_io *io)
{
    unsigned c, n, qbits;
    double min_ac;
    int r;
    if (!p || !io || !io->read_slices)
        return DCTVOL_E_ARG;
    memset(e, 0, sizeof *e);
    r = check_params(p, &e->bits);
    if (r)
        return r;
    if (tune && (tune->steps > DCTVOL_STEPS_FLAT || tune->dead_zone > DCTVOL_DEAD_ZONE_MAX))
        return DCTVOL_E_ARG;
    if (major < DCTVOL_FORMAT_MAJOR || major > DCTVOL_FORMAT_MAJOR_MAX)
        return DCTVOL_E_ARG;
    e->major = major;
    e->ov = major >= 2 ? 0u : DCTVOL_MB_OVERLAP;
    e->io = io;
    e->writing = io->write != NULL;
    e->type = p->type;
    e->simd = dctvol__enc_simd();
    for (n = 0; n < 3; n++) {
        e->dims[n] = p->dims[n];
        e->nmb[n] = dctvol_part_count(p->dims[n], e->ov);
    }
    e->total_mb = e->nmb[0] * e->nmb[1] * e->nmb[2];
    e->slice_voxels = (size_t)p->dims[0] * p->dims[1];
    dctvol__range(e->type, e->bits, &e->shift, &e->vmin, &e->vmax);
    e->scale = p->scale != 0 ? p->scale : 1.0;
    qbits = p->qbits ? p->qbits : e->bits;
    /* flat steps: Table I's DC step (plane 0) on every plane */
    for (c = 0; c < DCTVOL_QPLANES; c++)
        e->qstep[c] = dctvol__qstep(tune && tune->steps == DCTVOL_STEPS_FLAT ? 0 : c, e->scale, qbits);
    e->dz = tune ? tune->dead_zone / 256.0 : 0;
    min_ac = HUGE_VAL;
    for (n = 0; n < 512; n++) {
        e->nstep[n] = e->qstep[dctvol__plane_of[n]];
        e->qeff[n] = (double)e->nstep[n] / DCTVOL_QSTEP_ONE;
        e->qrecip[n] = 1.0 / e->qeff[n];
        /* |f| < qeff (0.5 - 2^-20): f / qeff rounds to 0 however it is
         * computed (encode_block.c) */
        e->qzero[n] = e->qeff[n] * (0.5 - 1.0 / 1048576);
        e->zzpos[dctvol_zigzag[n]] = (uint16_t)n;
        if (n > 0 && e->qeff[n] < min_ac)
            min_ac = e->qeff[n];
    }
    /*
     * Blocks whose AC energy is below the square of T = (0.5 - 2^-20)
     * min step - 2^-20 have every AC coefficient below T in magnitude
     * (Parseval: the AC coefficients' squares sum to the energy), so below
     * qzero[n] even after the FDCT's rounding error (under 1e-9 for any
     * legal block: relative 1e-15 of the block norm, at most 2^15
     * sqrt(512)): they quantize to zero, no transform needed.
     * 512 * energy = 512 sum(v^2) - sum(v)^2 is an exact integer.
     */
    {
        double t = min_ac * (0.5 - 1.0 / 1048576) - 1.0 / 1048576;
        e->skip_e512 = t > 0 ? 512.0 * t * t : 0;
    }
    return 0;
}

/* ---- passes ------------------------------------------------------------------------ */

void dctvol__enc_begin_pass(dctvol__enc *e, int pass)
{
    if (pass == 1) {
        e->progress_base = 0;
        e->progress_span = e->writing ? 0.45 : 0.5;
    } else if (pass == 2) {
        e->progress_base = 0.45;
        e->progress_span = 0.1;
        e->dc_size = 0;
    } else {
        e->ac_off = e->dc_off + e->dc_size;
        e->dc_pos = e->dc_off;
        e->ac_pos = e->ac_off;
        e->progress_base = e->writing ? 0.55 : 0.5;
        e->progress_span = e->writing ? 0.45 : 0.5;
    }
    memset(&e->part, 0, sizeof e->part);
}

void dctvol__enc_add_part(dctvol__enc *e, const dctvol__enc_part *w)
{
    unsigned k;
    for (k = 0; k < DCTVOL_DC_SYMBOLS; k++)
        e->part.dcfreq[k] += w->dcfreq[k];
    for (k = 0; k < DCTVOL_AC_SYMBOLS; k++)
        e->part.acfreq[k] += w->acfreq[k];
    e->part.dc_bytes += w->dc_bytes;
    if (w->max_dc_size > e->part.max_dc_size)
        e->part.max_dc_size = w->max_dc_size;
    if (w->max_ac_size > e->part.max_ac_size)
        e->part.max_ac_size = w->max_ac_size;
}

static int build_tables(dctvol__enc *e)
{
    int r = dctvol__huff_lengths(e->part.dcfreq, DCTVOL_DC_SYMBOLS, e->dclen);
    if (!r)
        r = dctvol__huff_lengths(e->part.acfreq, DCTVOL_AC_SYMBOLS, e->aclen);
    if (r)
        return r;
    dctvol__huff_codes(e->dclen, DCTVOL_DC_SYMBOLS, e->dccode);
    dctvol__huff_codes(e->aclen, DCTVOL_AC_SYMBOLS, e->accode);
    return 0;
}

int dctvol__enc_end_pass(dctvol__enc *e, int pass)
{
    if (pass == 1) {
        uint8_t scratch[2 * DCTVOL__TABLE_MAX];
        size_t dct, act;
        int r = build_tables(e);
        if (r)
            return r;
        dct = dctvol__huff_write_table(e->dclen, DCTVOL_DC_SYMBOLS, scratch, sizeof scratch);
        act = dctvol__huff_write_table(e->aclen, DCTVOL_AC_SYMBOLS, scratch, sizeof scratch);
        e->index_off = DCTVOL__HEADER_SIZE + dct + act + 4;
        e->dc_off = e->index_off + (uint64_t)e->total_mb * DCTVOL__INDEX_ENTRY;
    } else if (pass == 2) {
        e->dc_size = e->part.dc_bytes;
    } else {
        e->st.max_dc_size = e->part.max_dc_size;
        e->st.max_ac_size = e->part.max_ac_size;
        if (e->writing && e->dc_pos != e->dc_off + e->dc_size)
            return DCTVOL_E_ARG; /* pass 2 and 3 disagree: a bug, never a silent bad file */
    }
    return 0;
}

/* ---- input ------------------------------------------------------------------------- */

/*
 * Conversion of the slices just read: range check, level shift, and in
 * pass 3 the sum of the squares of the stored values x = v + shift,
 * sum(x^2) = sum(v^2) + 2 shift sum(v) + n shift^2 (exact). In chunks of
 * CHUNK voxels so that the per-chunk sums fit 64 bits; u8 is widened in
 * place from the end, one chunk through a copy.
 */
#define CHUNK 4096u

/* Squares of the chunk of level-shifted v added to *sq. */
static void chunk_squares(const int16_t *v, size_t n, int32_t shift, dctvol__u128 *sq)
{
    int64_t s = 0;
    uint64_t s2 = 0;
    size_t k;
    for (k = 0; k < n; k++) {
        int32_t a = v[k];
        s += a;
        s2 += (uint64_t)(a * a);
    }
    dctvol__u128_add(sq, (uint64_t)((int64_t)s2 + 2 * (int64_t)shift * s + (int64_t)n * shift * shift));
}

/* Portable: convert n voxels (the storage type, at v) to level-shifted
 * int16 at v; 0 or DCTVOL_E_VOXEL. */
static int convert_c(const dctvol__enc *e, int16_t *v, size_t n, dctvol__u128 *sq)
{
    const int32_t shift = e->shift, vmin = e->vmin, vmax = e->vmax;
    size_t at = n, k, m;
    while (at > 0) {
        int32_t lo = 0, hi = 0;
        m = at % CHUNK ? at % CHUNK : CHUNK;
        at -= m;
        if (e->type == DCTVOL_U8) {
            uint8_t tmp[CHUNK];
            memcpy(tmp, (const uint8_t *)v + at, m);
            for (k = 0; k < m; k++) {
                hi = tmp[k] > hi ? tmp[k] : hi;
                v[at + k] = (int16_t)(tmp[k] - shift);
            }
        } else if (e->type == DCTVOL_U16) {
            uint16_t *u = (uint16_t *)(void *)(v + at);
            for (k = 0; k < m; k++) {
                hi = u[k] > hi ? u[k] : hi;
                v[at + k] = (int16_t)(u[k] - shift);
            }
        } else {
            lo = vmin;
            for (k = 0; k < m; k++) {
                lo = v[at + k] < lo ? v[at + k] : lo;
                hi = v[at + k] > hi ? v[at + k] : hi;
            }
        }
        if (hi > vmax || lo < vmin)
            return DCTVOL_E_VOXEL;
        if (sq)
            chunk_squares(v + at, m, shift, sq);
    }
    return 0;
}

#ifdef DCTVOL__ENC_AVX2
/* The same with AVX2, 16 voxels a step (the tail of each chunk in C). */
static AVX2 void chunk_squares_avx2(const int16_t *v, size_t n, int32_t shift, dctvol__u128 *sq)
{
    const __m256i one = _mm256_set1_epi16(1);
    __m256i s = _mm256_setzero_si256(), s2 = _mm256_setzero_si256();
    int64_t ts = 0;
    uint64_t ts2 = 0, l[4];
    int32_t ls[8];
    size_t k, m = n & ~(size_t)15;
    for (k = 0; k < m; k += 16) {
        __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(v + k));
        __m256i q = _mm256_madd_epi16(a, a); /* pairs: <= 2^31, unsigned */
        s = _mm256_add_epi32(s, _mm256_madd_epi16(a, one));
        s2 = _mm256_add_epi64(s2, _mm256_cvtepu32_epi64(_mm256_castsi256_si128(q)));
        s2 = _mm256_add_epi64(s2, _mm256_cvtepu32_epi64(_mm256_extracti128_si256(q, 1)));
    }
    _mm256_storeu_si256((__m256i *)(void *)l, s2);
    _mm256_storeu_si256((__m256i *)(void *)ls, s);
    ts2 = l[0] + l[1] + l[2] + l[3];
    for (k = 0; k < 8; k++)
        ts += ls[k];
    for (k = m; k < n; k++) {
        int32_t a = v[k];
        ts += a;
        ts2 += (uint64_t)(a * a);
    }
    dctvol__u128_add(sq, (uint64_t)((int64_t)ts2 + 2 * (int64_t)shift * ts + (int64_t)n * shift * shift));
}

static AVX2 int convert_avx2(const dctvol__enc *e, int16_t *v, size_t n, dctvol__u128 *sq)
{
    const int32_t shift = e->shift, vmin = e->vmin, vmax = e->vmax;
    const __m256i sh = _mm256_set1_epi16((int16_t)shift);
    size_t at = n, k, m, m16;
    while (at > 0) {
        int32_t lo = 0, hi = 0;
        m = at % CHUNK ? at % CHUNK : CHUNK;
        at -= m;
        m16 = m & ~(size_t)15;
        if (e->type == DCTVOL_U8) {
            uint8_t tmp[CHUNK];
            __m128i mx = _mm_setzero_si128();
            uint8_t b[16];
            memcpy(tmp, (const uint8_t *)v + at, m);
            for (k = 0; k < m16; k += 16) {
                __m128i a = _mm_loadu_si128((const __m128i *)(const void *)(tmp + k));
                mx = _mm_max_epu8(mx, a);
                _mm256_storeu_si256((__m256i *)(void *)(v + at + k), _mm256_sub_epi16(_mm256_cvtepu8_epi16(a), sh));
            }
            _mm_storeu_si128((__m128i *)(void *)b, mx);
            for (k = 0; k < 16; k++)
                hi = b[k] > hi ? b[k] : hi;
            for (k = m16; k < m; k++) {
                hi = tmp[k] > hi ? tmp[k] : hi;
                v[at + k] = (int16_t)(tmp[k] - shift);
            }
        } else if (e->type == DCTVOL_U16) {
            uint16_t *u = (uint16_t *)(void *)(v + at), b[16];
            __m256i mx = _mm256_setzero_si256();
            for (k = 0; k < m16; k += 16) {
                __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(u + k));
                mx = _mm256_max_epu16(mx, a);
                _mm256_storeu_si256((__m256i *)(void *)(u + k), _mm256_sub_epi16(a, sh));
            }
            _mm256_storeu_si256((__m256i *)(void *)b, mx);
            for (k = 0; k < 16; k++)
                hi = b[k] > hi ? b[k] : hi;
            for (k = m16; k < m; k++) {
                hi = u[k] > hi ? u[k] : hi;
                v[at + k] = (int16_t)(u[k] - shift);
            }
        } else {
            __m256i mn = _mm256_set1_epi16(INT16_MAX), mx = _mm256_set1_epi16(INT16_MIN);
            int16_t b1[16], b2[16];
            lo = vmin;
            for (k = 0; k < m16; k += 16) {
                __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(v + at + k));
                mn = _mm256_min_epi16(mn, a);
                mx = _mm256_max_epi16(mx, a);
            }
            _mm256_storeu_si256((__m256i *)(void *)b1, mn);
            _mm256_storeu_si256((__m256i *)(void *)b2, mx);
            for (k = 0; k < 16; k++) {
                lo = b1[k] < lo ? b1[k] : lo;
                hi = b2[k] > hi ? b2[k] : hi;
            }
            for (k = m16; k < m; k++) {
                lo = v[at + k] < lo ? v[at + k] : lo;
                hi = v[at + k] > hi ? v[at + k] : hi;
            }
        }
        if (hi > vmax || lo < vmin)
            return DCTVOL_E_VOXEL;
        if (sq)
            chunk_squares_avx2(v + at, m, shift, sq);
    }
    return 0;
}
#endif

/* Read slices [z, z + n) into slab positions [at, at + n), level-shifted. */
static int read_slices(const dctvol__enc *e, int16_t *slab, uint32_t z, uint32_t n, uint32_t at, dctvol__u128 *sq)
{
    int16_t *dst = slab + (size_t)at * e->slice_voxels;
    size_t count = (size_t)n * e->slice_voxels;
    int r = e->io->read_slices(e->io->in_ctx, z, n, dst);
    if (r)
        return r < 0 ? r : DCTVOL_E_IO;
#ifdef DCTVOL__ENC_AVX2
    if (e->simd)
        return convert_avx2(e, dst, count, sq);
#endif
    return convert_c(e, dst, count, sq);
}

#define READ_BYTES (512u * 1024u)

int dctvol__enc_load_slab(const dctvol__enc *e, int pass, uint32_t pz, int16_t *slab, const int16_t *prev,
                          dctvol__u128 *sum_sq)
{
    uint32_t Z = e->dims[2], o = dctvol_part_origin(pz, e->ov), at, z, end;
    int r;
    if (pz == 0 || !e->ov) {
        at = 0;
    } else {
        /* format 1's 3 shared slices: positions 29..31 of the previous slab */
        memmove(slab, prev + (size_t)DCTVOL_MB_STRIDE * e->slice_voxels,
                (size_t)DCTVOL_MB_OVERLAP * e->slice_voxels * sizeof(int16_t));
        at = DCTVOL_MB_OVERLAP;
    }
    end = o + DCTVOL_MB < Z ? o + DCTVOL_MB : Z;
    while (o + at < end) {
        /* at most READ_BYTES (at least one slice) a call, converted while
         * they are still in the cache */
        uint32_t n = end - (o + at), k = (uint32_t)(READ_BYTES / (e->slice_voxels * 2));
        n = k < 1 ? 1 : k < n ? k : n;
        r = read_slices(e, slab, o + at, n, at, pass == 3 ? sum_sq : NULL);
        if (r)
            return r;
        at += n;
    }
    /* repeat the last slice to fill the slab */
    for (z = end - o; z < DCTVOL_MB; z++)
        memcpy(slab + (size_t)z * e->slice_voxels, slab + (size_t)(end - o - 1) * e->slice_voxels,
               e->slice_voxels * sizeof(int16_t));
    return 0;
}

/* ---- output ------------------------------------------------------------------------ */

static int write_out(const dctvol__enc *e, uint64_t off, const void *src, size_t len)
{
    int r;
    if (!e->writing || len == 0)
        return 0;
    r = e->io->write(e->io->out_ctx, off, src, len);
    return r == 0 ? 0 : (r < 0 ? r : DCTVOL_E_IO);
}

int dctvol__enc_commit_mb(dctvol__enc *e, const dctvol__enc_mb *mb, uint8_t *slab_index, size_t slot,
                          uint8_t *slab_dc, size_t *dc_used)
{
    uint8_t *ent = slab_index + slot * DCTVOL__INDEX_ENTRY;
    int r = write_out(e, e->ac_pos, mb->ac, mb->ac_len);
    if (r)
        return r;
    if (mb->dc != slab_dc + *dc_used)
        memcpy(slab_dc + *dc_used, mb->dc, mb->dc_len);
    memset(ent, 0, DCTVOL__INDEX_ENTRY);
    dctvol__wr64(ent + DCTVOL__E_DCOFF, e->dc_pos);
    dctvol__wr64(ent + DCTVOL__E_ACOFF, e->ac_pos);
    dctvol__wr32(ent + DCTVOL__E_DCSIZE, (uint32_t)mb->dc_len);
    dctvol__wr32(ent + DCTVOL__E_ACSIZE, (uint32_t)mb->ac_len);
    dctvol__wr32(ent + DCTVOL__E_DCCRC, dctvol_crc32(0, mb->dc, mb->dc_len));
    dctvol__wr32(ent + DCTVOL__E_ACCRC, dctvol_crc32(0, mb->ac, mb->ac_len));
    dctvol__wr32(ent + DCTVOL__E_VMIN, (uint32_t)mb->vmin);
    dctvol__wr32(ent + DCTVOL__E_VMAX, (uint32_t)mb->vmax);
    dctvol__wr32(ent + DCTVOL__E_CRC, dctvol_crc32(0, ent, DCTVOL__E_CRC));
    e->dc_pos += mb->dc_len;
    e->ac_pos += mb->ac_len;
    *dc_used += mb->dc_len;
    e->st.dc_bytes += mb->dc_len;
    e->st.ac_bytes += mb->ac_len;
    if (mb->dc_len + mb->ac_len > e->st.max_mb_bytes)
        e->st.max_mb_bytes = (uint32_t)(mb->dc_len + mb->ac_len);
    e->st.blocks += mb->blocks;
    e->st.zero_ac_blocks += mb->zero_ac_blocks;
    if (mb->max_err > e->st.max_err)
        e->st.max_err = mb->max_err;
    if (mb->max_dc_size > e->part.max_dc_size)
        e->part.max_dc_size = mb->max_dc_size;
    if (mb->max_ac_size > e->part.max_ac_size)
        e->part.max_ac_size = mb->max_ac_size;
    dctvol__u128_addu(&e->err_sq, &mb->err_sq);
    return 0;
}

int dctvol__enc_commit_slab(dctvol__enc *e, uint32_t pz, const uint8_t *slab_index, const uint8_t *slab_dc,
                            size_t dc_used)
{
    uint64_t row = (uint64_t)e->nmb[0] * e->nmb[1];
    int r = write_out(e, e->index_off + (uint64_t)pz * row * DCTVOL__INDEX_ENTRY, slab_index,
                      (size_t)row * DCTVOL__INDEX_ENTRY);
    if (!r)
        r = write_out(e, e->dc_pos - dc_used, slab_dc, dc_used);
    return r;
}

int dctvol__enc_progress(const dctvol__enc *e, uint32_t pz)
{
    double frac = (double)(pz + 1) / e->nmb[2];
    if (e->io->progress && e->io->progress(e->io->progress_ctx, e->progress_base + e->progress_span * frac))
        return DCTVOL_E_CANCELED;
    return 0;
}

/* ---- header and statistics ----------------------------------------------------------- */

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

static size_t make_header(const dctvol__enc *e, const dctvol_enc_params *p, uint8_t *h, size_t cap)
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
    dctvol__wr16(h + DCTVOL__H_MAJOR, (uint16_t)e->major);
    dctvol__wr16(h + DCTVOL__H_MINOR, e->geom ? 1 : 0);
    dctvol__wr32(h + DCTVOL__H_HSIZE, (uint32_t)n);
    for (a = 0; a < 3; a++) {
        dctvol__wr32(h + DCTVOL__H_DIMS + 4 * a, e->dims[a]);
        put_f32(h + DCTVOL__H_SPACING + 4 * a, p->spacing[a] > 0 ? p->spacing[a] : 1.0f);
    }
    h[DCTVOL__H_TYPE] = (uint8_t)e->type;
    h[DCTVOL__H_BITS] = (uint8_t)e->bits;
    h[DCTVOL__H_BLOCK] = DCTVOL_BLOCK;
    h[DCTVOL__H_MBSIZE] = DCTVOL_MB;
    h[DCTVOL__H_OVERLAP] = (uint8_t)e->ov;
    put_f64(h + DCTVOL__H_SCALE, e->scale);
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

static double u128_double(const dctvol__u128 *a)
{
    return (double)a->hi * 18446744073709551616.0 + (double)a->lo;
}

int dctvol__enc_finish(dctvol__enc *e, const dctvol_enc_params *p, dctvol_enc_stats *stats)
{
    uint8_t hdr[DCTVOL__HEADER_SIZE + 2 * DCTVOL__TABLE_MAX + 4];
    size_t hsize;
    int r;
    if (!e->writing) {
        /* measure only: the sections as they would be laid out */
        e->dc_size = e->st.dc_bytes;
        e->ac_off = e->dc_off + e->dc_size;
        e->ac_pos = e->ac_off + e->st.ac_bytes;
    }
    hsize = make_header(e, p, hdr, sizeof hdr);
    r = hsize ? write_out(e, 0, hdr, hsize) : DCTVOL_E_NOMEM;
    if (!r && e->geom) {
        /* format 1.1: the geometry block where a 1.0 reader stops */
        uint8_t gb[DCTVOL_GEOMETRY_BYTES];
        r = dctvol__geometry_put(e->geom, gb);
        if (!r)
            r = write_out(e, e->ac_pos, gb, sizeof gb);
    }
    if (r)
        return r;
    e->st.file_size = e->ac_pos + (e->geom ? DCTVOL_GEOMETRY_BYTES : 0);
    e->st.header_bytes = e->index_off;
    e->st.index_bytes = (uint64_t)e->total_mb * DCTVOL__INDEX_ENTRY;
    e->st.voxels = (uint64_t)e->dims[0] * e->dims[1] * e->dims[2];
    e->st.macroblocks = e->total_mb;
    e->st.sum_sq = u128_double(&e->sum_sq);
    e->st.err_sq = u128_double(&e->err_sq);
    e->st.snr_db = e->st.err_sq > 0 ? 10.0 * log10(e->st.sum_sq / e->st.err_sq) : HUGE_VAL;
    {
        double peak = (double)((1u << e->bits) - 1u);
        double mse = e->st.err_sq / (double)e->st.voxels;
        e->st.psnr_db = mse > 0 ? 10.0 * log10(peak * peak / mse) : HUGE_VAL;
    }
    if (stats)
        *stats = e->st;
    return 0;
}

/* ---- the one-thread encoder ------------------------------------------------------------ */

int dctvol_encode(const dctvol_enc_params *p, const dctvol_encoder_io *io, dctvol_enc_stats *stats)
{
    return dctvol_encode_ex(p, NULL, io, stats);
}

int dctvol_encode_ex(const dctvol_enc_params *p, const dctvol_geometry *g, const dctvol_encoder_io *io,
                     dctvol_enc_stats *stats)
{
    return dctvol_encode_tuned(p, NULL, g, io, stats);
}

int dctvol_encode_tuned(const dctvol_enc_params *p, const dctvol_enc_tuning *tune, const dctvol_geometry *g,
                        const dctvol_encoder_io *io, dctvol_enc_stats *stats)
{
    return dctvol_encode_format(p, tune, DCTVOL_FORMAT_MAJOR, g, io, stats);
}

int dctvol_encode_format(const dctvol_enc_params *p, const dctvol_enc_tuning *tune, unsigned major,
                         const dctvol_geometry *g, const dctvol_encoder_io *io, dctvol_enc_stats *stats)
{
    dctvol__enc e;
    dctvol__enc_mb mb;
    size_t need, s_slab, s_idx, s_dc;
    uint8_t *ws, *own = NULL, *slab_index, *slab_dc;
    int16_t *slab;
    int pass, r;

    if (g && dctvol_geometry_check(g) != 0)
        return DCTVOL_E_GEOMETRY;
    r = dctvol__enc_init(&e, p, tune, major, io);
    if (r)
        return r;
    e.geom = g;
    need = layout(p, &s_slab, &s_idx, &s_dc);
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
    slab = (int16_t *)(void *)ws;
    memset(&mb, 0, sizeof mb);
    mb.ac = ws + s_slab;
    slab_index = mb.ac + align16(DCTVOL__ENC_AC_BUF);
    slab_dc = slab_index + s_idx;

    for (pass = 1; pass <= 3 && !r; pass++) {
        uint32_t px, py, pz;
        if (pass == 2 && !e.writing)
            continue;
        dctvol__enc_begin_pass(&e, pass);
        for (pz = 0; pz < e.nmb[2] && !r; pz++) {
            size_t slot = 0, dc_used = 0;
            r = dctvol__enc_load_slab(&e, pass, pz, slab, slab, &e.sum_sq);
            for (py = 0; py < e.nmb[1] && !r; py++)
                for (px = 0; px < e.nmb[0] && !r; px++) {
                    mb.dc = slab_dc + dc_used; /* in place: commit_mb has nothing to copy */
                    r = dctvol__enc_code_mb(&e, pass, slab, px, py, pz, &e.part, &mb);
                    if (!r && pass == 3)
                        r = dctvol__enc_commit_mb(&e, &mb, slab_index, slot++, slab_dc, &dc_used);
                }
            if (!r && pass == 3)
                r = dctvol__enc_commit_slab(&e, pz, slab_index, slab_dc, dc_used);
            if (!r)
                r = dctvol__enc_progress(&e, pz);
        }
        if (!r)
            r = dctvol__enc_end_pass(&e, pass);
    }
    if (!r)
        r = dctvol__enc_finish(&e, p, stats);
    if (own && io->alloc.free)
        io->alloc.free(io->alloc.ctx, own);
    return r;
}
