/*
 * internal.h - declarations shared by the modules of lib/ (not installed).
 */
#ifndef DCTVOL_INTERNAL_H
#define DCTVOL_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"
#include "bitio.h"

/* ---- little-endian field access (any host) ---------------------------- */

/* floor(sqrt(v)), exact for every 64-bit v (bit-by-bit square root; used by
 * the decoder's block statistics and the renderer's integer set-up). */
static inline uint64_t dctvol__isqrt64(uint64_t v)
{
    uint64_t r = 0, bit = (uint64_t)1 << 62;
    while (bit > v)
        bit >>= 2;
    while (bit) {
        if (v >= r + bit) {
            v -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
        bit >>= 2;
    }
    return r;
}

static inline uint16_t dctvol__rd16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}
static inline uint32_t dctvol__rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t dctvol__rd64(const uint8_t *p)
{
    return (uint64_t)dctvol__rd32(p) | ((uint64_t)dctvol__rd32(p + 4) << 32);
}
static inline void dctvol__wr16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void dctvol__wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}
static inline void dctvol__wr64(uint8_t *p, uint64_t v)
{
    dctvol__wr32(p, (uint32_t)v);
    dctvol__wr32(p + 4, (uint32_t)(v >> 32));
}

/* ---- transforms (fdct.c, idct.c) --------------------------------------- */

/*
 * Forward DCT used by the encoder: level-shifted integer voxels in, double
 * coefficients out, same layout and scaling as dctvol_fdct_double (agrees
 * with it to about 1e-9 relative). Deterministic: the same bits on every
 * IEEE-754 host.
 */
void dctvol__fdct(const int32_t in[512], double out[512]);

/*
 * The decoder's IDCT without the precondition check of dctvol_idct_fixed
 * (the caller has checked sum(coef^2) <= 2^(2*bits+10)). Bit-identical to
 * dctvol_idct_fixed on every host.
 */
void dctvol__idct(const int32_t coef[512], int16_t out[512], unsigned bits);

/* Same for dctvol_idct_fast. */
void dctvol__idct_fast(const int32_t coef[512], int16_t out[512], unsigned bits);

/*
 * Reduced-size IDCT (idct_reduced.c): the block at n^3 (n = 4, 2 or 1)
 * from its coefficients with i, j, k < n, out[(z n + y) n + x], saturated
 * as dctvol__idct; the same precondition on coef. A constant block gives
 * the same constant as dctvol__idct at every n.
 */
void dctvol__idct_reduced(const int32_t coef[512], int16_t *out, unsigned n, unsigned bits);

/*
 * The general form: the block's first n harmonics per axis (n <= 8) at the
 * positions t = m[a][p] + 1/2 (m in 0..7, cnt[a] <= 8 of them on axis a),
 * out[(z cnt[1] + y) cnt[0] + x], saturated; the same precondition on coef.
 */
void dctvol__idct_at(const int32_t coef[512], unsigned n, const uint8_t m[3][8], const unsigned cnt[3], int16_t *out,
                     unsigned bits);

/*
 * The row of dctvol__idct_at for the position t with u = 2t + 1 (an even
 * integer): m = u/2 - 1 for u = 2..16, 8 for u = 0 (t = -1/2), any other u
 * folded there (the cosine basis is even in u with period 32), so that a
 * block's band-limited field can be evaluated beyond its faces.
 */
unsigned dctvol__fold_pos(int32_t u);

/*
 * Analytic bound, in 1/256 voxel, on |dctvol__idct(coef) - exact IDCT| for
 * any legal coef, before saturation, rounding included. Used for the
 * rigorous bounds of dctvol_block_stats. 132/256 = 0.5156: 0.5 for the
 * final rounding, 0.0087 for the two intermediate roundings and 0.0047 for
 * the 29-bit constants at the largest legal norm (bits = 16); derivation
 * in lib/idct.c. Not a bound for dctvol__idct_fast.
 */
#ifndef DCTVOL__IDCT_ERR_Q8
#define DCTVOL__IDCT_ERR_Q8 132
#endif

/* decode.c, for the tests: fn(ctx, b, coef) for every block b of mb with
 * its dequantized coefficients (level shift not applied to the DC). */
int dctvol__decode_mb_coefs(dctvol_decoder *dec, uint32_t mb,
                            void (*fn)(void *ctx, unsigned b, const int32_t coef[512]), void *ctx);

/* ---- format (format.c) ---------------------------------------------------- */

#define DCTVOL__HEADER_SIZE 256u   /* fixed part of the header */
#define DCTVOL__INDEX_ENTRY 48u    /* bytes per index entry */
#define DCTVOL__TABLE_MAX (32u + 2u * DCTVOL_AC_SYMBOLS) /* room for one serialized table */
/* The largest valid tables (FORMAT.md section 5): 32 + 2 n bytes, n at most the
 * symbols a table may hold: DC sizes 0..24, AC 16 runs x sizes 1..24 + EOB + ZRL */
#define DCTVOL__DC_TABLE_BYTES_MAX (32u + 2u * 25u)
#define DCTVOL__AC_TABLE_BYTES_MAX (32u + 2u * (16u * 24u + 2u))

extern const uint8_t dctvol__magic[8];

/* Zigzag plane c = i+j+k of each natural index. */
extern const uint8_t dctvol__plane_of[512];

/* Level shift and value range of a type and bit depth. */
void dctvol__range(unsigned type, unsigned bits, int32_t *shift, int32_t *vmin, int32_t *vmax);

/* Quantization step (1/256 units) for plane c and scale s; 0 if s invalid. */
uint32_t dctvol__qstep(unsigned c, double s, unsigned qbits);

/* Amplitude "size" of v: bits of |v| (0 for 0). JPEG's SSSS. Without a
 * branch on the sign (it is not predictable). */
static inline unsigned dctvol__size_of(int32_t v)
{
    uint32_t m = 0u - ((uint32_t)v >> 31), a = ((uint32_t)v ^ m) - m;
#if defined(__GNUC__)
    return 32u - (unsigned)__builtin_clz(a | 1u) - (a == 0);
#else
    unsigned n = 0;
    while (a) {
        n++;
        a >>= 1;
    }
    return n;
#endif
}

/* Amplitude bits of v for size n (JPEG F.1.2.1: negative values are v - 1),
 * without a branch on the sign. */
static inline uint32_t dctvol__amp_bits(int32_t v, unsigned n)
{
    uint32_t u = (uint32_t)v - ((uint32_t)v >> 31);
    return u & ((n >= 32 ? 0u : (1u << n)) - 1u);
}

/* Inverse of dctvol__amp_bits (JPEG's EXTEND). n in 1..24. */
static inline int32_t dctvol__extend(uint32_t bits, unsigned n)
{
    /* branch-free: the sign of a coefficient is not predictable */
    uint32_t neg = ((bits >> (n - 1)) & 1u) - 1u; /* all ones when the top bit is 0 */
    return (int32_t)bits - (int32_t)(neg & ((1u << n) - 1u));
}


/* ---- header and index layout (docs/FORMAT.md) ---------------------------- */

/* dctvol_decoder.magic_open of an opened decoder (decode.c, geometry.c) */
#define DCTVOL__DEC_MAGIC 0x44435644u /* "DVCD" */

/* geometry.c: the geometry block (docs/FORMAT.md section 12), checked */
/* decode.c: read len bytes at off from the decoder's source, counted in its
 * statistics (DCTVOL_E_EOF past a known size, the callback's code, or
 * DCTVOL_E_IO for a positive one); 0 when the decoder is open and usable,
 * else DCTVOL_E_STATE. For the readers of the later parts (geometry.c,
 * residual.c). */
int dctvol__src_read(dctvol_decoder *dec, uint64_t off, void *dst, size_t len);
int dctvol__dec_ready(const dctvol_decoder *dec);
int dctvol__geometry_put(const dctvol_geometry *g, uint8_t out[DCTVOL_GEOMETRY_BYTES]);
int dctvol__geometry_get(const uint8_t in[DCTVOL_GEOMETRY_BYTES], dctvol_geometry *g);

/* residual.c: the appender of the residual layer in steps, for
 * dctvol_residual_append and its threaded form (thread_residual.c):
 * begin (geometry block, offsets), per macro-block row a slab of the input
 * (res_slab_size bytes), per macro-block its segment coded in a work area of
 * res_work_size bytes (code_mb; any order, one work area and decoder each) and
 * written with its index entry (put_mb; in order, dpos the running offset
 * from doff), then finish (residual header, the header at minor 2). */
size_t dctvol__res_work_size(void);
size_t dctvol__res_slab_size(const dctvol_info *in);
int dctvol__res_read_slab(const dctvol_info *in, const dctvol_encoder_io *io, uint32_t pz, uint8_t *slab, uint32_t *zlo);
int dctvol__res_begin(dctvol_decoder *dec, const dctvol_info *in, const dctvol_encoder_io *io, uint64_t *roff,
                      uint64_t *ioff, uint64_t *doff);
int dctvol__res_code_mb(dctvol_decoder *dec, const dctvol_info *in, uint32_t mb, const uint8_t *slab, uint32_t zlo,
                        uint32_t max_error, uint8_t *work, const uint8_t **seg, size_t *len);
int dctvol__res_put_mb(const dctvol_encoder_io *io, uint64_t ioff, uint32_t mb, uint64_t dpos, const uint8_t *seg,
                       size_t len);
int dctvol__res_finish(dctvol_decoder *dec, const dctvol_info *in, const dctvol_encoder_io *io, uint32_t max_error,
                       uint64_t roff, uint64_t doff, uint64_t dend, uint64_t *residual_bytes);

enum {
    DCTVOL__H_MAGIC = 0,     /* 8 bytes */
    DCTVOL__H_MAJOR = 8,     /* u16 */
    DCTVOL__H_MINOR = 10,    /* u16 */
    DCTVOL__H_HSIZE = 12,    /* u32: header + tables + tables CRC = index offset */
    DCTVOL__H_DIMS = 16,     /* 3 x u32 */
    DCTVOL__H_TYPE = 28,     /* u8 */
    DCTVOL__H_BITS = 29,     /* u8 */
    DCTVOL__H_BLOCK = 30,    /* u8: 8 */
    DCTVOL__H_MBSIZE = 31,   /* u8: 32 */
    DCTVOL__H_OVERLAP = 32,  /* u8: 3 */
    DCTVOL__H_FLAGS = 33,    /* u8: 0 */
    DCTVOL__H_RES0 = 34,     /* u16: 0 */
    DCTVOL__H_SPACING = 36,  /* 3 x binary32 */
    DCTVOL__H_SCALE = 48,    /* binary64 */
    DCTVOL__H_QSTEP = 56,    /* 22 x u32 */
    DCTVOL__H_SHIFT = 144,   /* i32 */
    DCTVOL__H_NMB = 148,     /* u32 */
    DCTVOL__H_INDEX = 152,   /* u64 */
    DCTVOL__H_DCOFF = 160,   /* u64 */
    DCTVOL__H_DCSIZE = 168,  /* u64 */
    DCTVOL__H_ACOFF = 176,   /* u64 */
    DCTVOL__H_ACSIZE = 184,  /* u64 */
    DCTVOL__H_FSIZE = 192,   /* u64 */
    DCTVOL__H_DCTAB = 200,   /* u32 */
    DCTVOL__H_ACTAB = 204,   /* u32 */
    DCTVOL__H_RES1 = 208,    /* 44 bytes: 0 */
    DCTVOL__H_CRC = 252      /* u32: CRC-32 of bytes 0..251 */
};

enum {
    DCTVOL__E_DCOFF = 0,     /* u64 */
    DCTVOL__E_ACOFF = 8,     /* u64 */
    DCTVOL__E_DCSIZE = 16,   /* u32 */
    DCTVOL__E_ACSIZE = 20,   /* u32 */
    DCTVOL__E_DCCRC = 24,    /* u32 */
    DCTVOL__E_ACCRC = 28,    /* u32 */
    DCTVOL__E_VMIN = 32,     /* i32 */
    DCTVOL__E_VMAX = 36,     /* i32 */
    DCTVOL__E_RES = 40,      /* u32: 0 */
    DCTVOL__E_CRC = 44       /* u32: CRC-32 of bytes 0..43 */
};

/* Largest coded segments of one macro-block (64 blocks). A DC symbol costs
 * at most 16 + 24 bits; a block's AC at most 511 coefficients + 31 ZRL + EOB
 * symbols of 16 + 24 bits each, i.e. 2715 bytes. */
#define DCTVOL__DC_SEG_MAX (64u * 5u)
#define DCTVOL__AC_SEG_MAX (64u * 2715u)

/* ---- quantization ---------------------------------------------------------- */

/* Dequantized coefficient round(q * step / 256), halves away from zero. */
static inline int64_t dctvol__dequant(int32_t q, uint32_t step)
{
    int64_t a = (q < 0 ? -(int64_t)q : (int64_t)q) * (int64_t)step;
    a = (a + DCTVOL_QSTEP_ONE / 2) / DCTVOL_QSTEP_ONE;
    return q < 0 ? -a : a;
}

/* Legal dequantized coefficients of bits-bit data: |F| <= 2^(bits+5) and
 * sum(F^2) <= 2^(2 bits + 10) (dctvol_idct_fixed's precondition). */
static inline int64_t dctvol__coef_max(unsigned bits)
{
    return (int64_t)1 << (bits + 5);
}

#endif /* DCTVOL_INTERNAL_H */
