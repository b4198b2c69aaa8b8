/*
 * encode.h - the encoder's internal entry points (private to lib/), shared
 * by dctvol_encode (encode.c, one thread) and dctvol_encode_mt
 * (thread_encode.c, several), so that both run the same coding code and
 * write the same bytes.
 *
 * A job (dctvol__enc) holds the parameters, the quantization tables, the
 * Huffman codes (after pass 1), the file layout and the totals. It is
 * changed only between passes and by the in-order steps below (reading a
 * slab, committing a macro-block or a slab); during a pass the coding of
 * macro-blocks only reads it, so that any number of threads may code
 * macro-blocks of loaded slabs at once, each into its own dctvol__enc_part
 * and dctvol__enc_mb.
 *
 * The order of one pass (dctvol_encode's, which a parallel encoder must
 * keep for the callbacks):
 *   for each slab pz (a z-row of macro-blocks):
 *     dctvol__enc_load_slab      (read_slices; one thread at a time, in order)
 *     for each macro-block of the slab, in file order:
 *       dctvol__enc_code_mb      (any thread, any order)
 *       dctvol__enc_commit_mb    (pass 3: in file order; calls write)
 *     dctvol__enc_commit_slab    (pass 3: index entries and DC segments; write)
 *     dctvol__enc_progress       (progress)
 * with dctvol__enc_begin_pass / dctvol__enc_end_pass around each pass and
 * dctvol__enc_finish after the last.
 */
#ifndef DCTVOL_ENCODE_H
#define DCTVOL_ENCODE_H

#include <stddef.h>
#include <stdint.h>

#include "internal.h"

/* Exact unsigned 128-bit sum (lo + 2^64 hi): the error statistics are sums
 * of integer squares, accumulated exactly so that their value does not
 * depend on the order of the terms (or on the number of threads). */
typedef struct dctvol__u128 {
    uint64_t lo, hi;
} dctvol__u128;

static inline void dctvol__u128_add(dctvol__u128 *a, uint64_t v)
{
    a->lo += v;
    a->hi += a->lo < v;
}

static inline void dctvol__u128_addu(dctvol__u128 *a, const dctvol__u128 *b)
{
    dctvol__u128_add(a, b->lo);
    a->hi += b->hi;
}

/* Pass 1 symbol statistics and per-pass sums of one worker (summed over
 * workers at the end of a pass: the sums do not depend on the order). */
typedef struct dctvol__enc_part {
    uint64_t dcfreq[DCTVOL_DC_SYMBOLS];
    uint64_t acfreq[DCTVOL_AC_SYMBOLS];
    uint64_t dc_bytes;           /* pass 2: DC segment bytes */
    uint32_t max_dc_size, max_ac_size;
} dctvol__enc_part;

/* One coded macro-block (pass 3), into the caller's buffers. */
typedef struct dctvol__enc_mb {
    uint8_t *dc;                 /* >= DCTVOL__ENC_DC_BUF bytes (or the slab's DC
                                  * buffer at the commit position) */
    uint8_t *ac;                 /* >= DCTVOL__ENC_AC_BUF bytes */
    size_t dc_len, ac_len;       /* bytes coded */
    int32_t vmin, vmax;          /* range of the reconstructed voxels */
    uint32_t blocks, zero_ac_blocks;
    uint32_t max_dc_size, max_ac_size, max_err;
    dctvol__u128 err_sq;         /* sum of squared errors over its owned voxels */
} dctvol__enc_mb;

/* Buffer sizes for dctvol__enc_mb (the worst case plus the bit writer's
 * 8-byte slack). */
#define DCTVOL__ENC_DC_BUF (DCTVOL__DC_SEG_MAX + 8u)
#define DCTVOL__ENC_AC_BUF (DCTVOL__AC_SEG_MAX + 8u)

typedef struct dctvol__enc {
    const dctvol_encoder_io *io;
    const dctvol_geometry *geom;  /* NULL: format 1.0, else 1.1 with its block */
    uint32_t dims[3];
    unsigned type, bits;
    int32_t shift, vmin, vmax;
    uint32_t qstep[DCTVOL_QPLANES];
    double scale;
    int simd;                        /* dctvol__enc_simd(): 0, 1 AVX2, 2 AVX-512 FDCT */
    uint32_t nmb[3], total_mb;
    unsigned major, ov;              /* format major written; its overlap (3 or 0) */
    size_t slice_voxels;

    /* quantization of natural index n (0 = DC) */
    double qeff[512];                /* step in voxels */
    double qrecip[512];              /* 1 / qeff */
    double qzero[512];               /* |f| below it quantizes to 0 for sure */
    uint32_t nstep[512];             /* qstep of the plane of n */
    uint16_t zzpos[512];             /* zigzag position of n */
    double dz;                       /* dead zone in steps (dctvol_enc_tuning / 256); 0: none */
    double skip_e512;                /* 512 * sum((v - mean)^2) below it: all AC zero */

    /* Huffman codes, from pass 1 */
    uint8_t dclen[DCTVOL_DC_SYMBOLS], aclen[DCTVOL_AC_SYMBOLS];
    uint16_t dccode[DCTVOL_DC_SYMBOLS], accode[DCTVOL_AC_SYMBOLS];

    /* layout and in-order state */
    uint64_t index_off, dc_off, dc_size, ac_off, ac_pos, dc_pos;
    int writing;
    double progress_base, progress_span;
    dctvol__enc_part part;           /* dctvol_encode's own worker part */
    dctvol__u128 sum_sq;             /* pass 3: sum of x^2, added by load_slab */
    dctvol__u128 err_sq;             /* pass 3: added by commit_mb */
    dctvol_enc_stats st;
} dctvol__enc;

/* Bytes of one slab (32 slices of int16) and of one slab's index entries
 * and DC segments (+ 8), each rounded up to 16; returns 1, or 0 when the
 * parameters are invalid or the sizes would not fit in size_t. */
size_t dctvol__enc_sizes(const dctvol_enc_params *p, size_t *slab, size_t *idx, size_t *dc);

/* Check p and io, fill e (no memory is touched but e). 0 or DCTVOL_E_*. */
int dctvol__enc_init(dctvol__enc *e, const dctvol_enc_params *p, const dctvol_enc_tuning *t, unsigned major,
                     const dctvol_encoder_io *io);

/* Passes are 1, 2 (only when writing: e->writing) and 3. */
void dctvol__enc_begin_pass(dctvol__enc *e, int pass);

/* After the last slab of a pass, with the workers' parts summed into
 * e->part: builds the Huffman codes (pass 1), places the sections (after
 * pass 1 or 2). 0 or DCTVOL_E_*. */
int dctvol__enc_end_pass(dctvol__enc *e, int pass);

/* Sum a worker's part into e->part (any order). */
void dctvol__enc_add_part(dctvol__enc *e, const dctvol__enc_part *w);

/*
 * Make slab hold the 32 slices of macro-block row pz, level-shifted (the
 * last slice repeated past the volume's end): the 3 shared slices are
 * copied from prev (the previous row's slab; may be slab itself), the rest
 * read through io->read_slices. In pass 3 the squares of the voxels read
 * are added to *sum_sq (each voxel of the volume is read once a pass).
 */
int dctvol__enc_load_slab(const dctvol__enc *e, int pass, uint32_t pz, int16_t *slab, const int16_t *prev,
                          dctvol__u128 *sum_sq);

/*
 * Code macro-block (px, py, pz) of the loaded slab: pass 1 counts its
 * symbols into part, pass 2 adds its DC segment size to part, pass 3 codes
 * it into mb (and reconstructs it with the decoder's IDCT for its range and
 * errors). Only reads e. 0 or DCTVOL_E_COEF.
 */
int dctvol__enc_code_mb(const dctvol__enc *e, int pass, const int16_t *slab, uint32_t px, uint32_t py, uint32_t pz,
                        dctvol__enc_part *part, dctvol__enc_mb *mb);

/*
 * Pass 3, in file order: write mb's AC segment, make its index entry at
 * slot of slab_index, append its DC segment to slab_dc at *dc_used, add its
 * statistics. 0 or the write callback's error.
 */
int dctvol__enc_commit_mb(dctvol__enc *e, const dctvol__enc_mb *mb, uint8_t *slab_index, size_t slot,
                          uint8_t *slab_dc, size_t *dc_used);

/* Pass 3, after the slab's last commit_mb: write its index entries and DC
 * segments. */
int dctvol__enc_commit_slab(dctvol__enc *e, uint32_t pz, const uint8_t *slab_index, const uint8_t *slab_dc,
                            size_t dc_used);

/* Progress after slab pz of the current pass; DCTVOL_E_CANCELED. */
int dctvol__enc_progress(const dctvol__enc *e, uint32_t pz);

/* After pass 3: the header (written last) and the statistics. */
int dctvol__enc_finish(dctvol__enc *e, const dctvol_enc_params *p, dctvol_enc_stats *stats);

/* ---- kernels (encode_block.c, fdct.c), exposed for the tests ------------------ */

/* The encoder's code path: 0 portable C; 1 AVX2 (built in, and the CPU has
 * it); 2 AVX2 and the AVX-512F forward DCT. Every path gives the same bits. */
int dctvol__enc_simd(void);

/*
 * dctvol__fdct of the 8x8x8 int16 voxels at p + z*zs + y*ys + x: the same
 * bits as dctvol__fdct (the same operations on every coefficient, in the
 * same order), simd the code path (dctvol__enc_simd()).
 */
void dctvol__fdct16(const int16_t *p, size_t ys, size_t zs, double out[512], int simd);

/*
 * Quantize the AC coefficients f[1..511]: q[n] = round(f[n] / qeff[n]),
 * halves away from zero, exactly as the division gives it, for the
 * non-zero ones, whose bits it sets in nz[8] (bit n & 63 of word n >> 6;
 * bit 0, the DC, never); q of a clear bit may or may not be written (as 0).
 * simd selects the code path (the same results).
 */
void dctvol__quantize(const dctvol__enc *e, const double f[512], int32_t q[512], uint64_t nz[8], int simd);

/* dctvol__fdct16 into f, then dctvol__quantize (the AVX2 code quantizes
 * each vector of coefficients as the transform makes it: the same q). */
void dctvol__fdct_quant(const dctvol__enc *e, const int16_t *p, size_t ys, size_t zs, double f[512], int32_t q[512],
                        uint64_t nz[8], int simd);

#endif /* DCTVOL_ENCODE_H */
