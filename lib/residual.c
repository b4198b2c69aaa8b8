/*
 * residual.c - the residual layer of format 1.2 (docs/FORMAT.md section 14):
 * lossless and error-bounded files on top of the lossy DCT layer.
 *
 * What: every voxel a macro-block owns (eq. 14) refined to within E of the
 * original x (E = 0: exact). The refinement is q (2E + 1) added to a base:
 * the lossy layer's x' (the normative integer IDCT of section 6.1 makes x'
 * the same in every decoder) or a prediction from already refined
 * neighbours, with q = sign(x - base) floor((|x - base| + E) / (2E + 1)).
 * Integer arithmetic only, so the bound holds by construction.
 *
 * How: per macro-block, one of three predictions, the shortest kept by the
 * writer: none (q codes the residual x - x' as it is), the median of the
 * neighbours' q (LOCO-I's median edge detector, for a coarse lossy layer),
 * or the value prediction (3D Lorenzo from the refined neighbours, the
 * lossy layer standing in outside the owned box). The coded values go
 * through an adaptive binary range coder (the carry-propagating coder of
 * G. N. N. Martin, "Range encoding", 1979, in the arrangement LZMA made
 * common) with 15-bit probabilities adapted by 1/32 per bit (a near-certain
 * zero costs 0.0014 bits, not the 0.022 of 11 bits: error-bounded files at
 * large E are mostly zeros). Context: the class of the left, upper and
 * upper-right neighbours' coded magnitudes; a zero flag per class, the sign
 * bypass, the magnitude as an Exp-Golomb code whose order follows the class
 * and whose prefix bits have a model per class and position: 12 x 17
 * probabilities.
 *
 * Precision trade: none in the layer (it is exact to E); the lossy layer's
 * scale decides how the bits split between the layers (docs/ACCURACY.md,
 * "Lossless and error-bounded files": the coarsest lossy layer gives the
 * smallest files, a finer one a better picture for renderers).
 *
 * Memory: the decoder keeps its models in dctvol_decoder.nzpos and two rows
 * of q and of coded magnitudes in dctvol_decoder.coef (cleared again after),
 * and the value prediction reads the caller's macro-block buffer, so the
 * decoder state does not grow; the appender allocates once (a slab of owned
 * slices, a decoded macro-block and its refined copy, the q of both
 * codings, two segment buffers) through the caller's allocator.
 */
#include <string.h>

#include "internal.h"

/* ---- range coder -------------------------------------------------------------- */

#define RC_PROB_BITS 15
#define RC_PROB_ONE (1u << RC_PROB_BITS)
#define RC_MOVE 5
#define RC_TOP (1u << 24)

typedef struct rc_enc {
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t pending; /* bytes held back: the cache and the 0xFF bytes after it */
    uint8_t *out;
    size_t cap, n;
    int overflow;
} rc_enc;

static void rc_put(rc_enc *e, unsigned b)
{
    if (e->n < e->cap)
        e->out[e->n] = (uint8_t)b;
    else
        e->overflow = 1;
    e->n++;
}

static void rc_shift(rc_enc *e)
{
    if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
        unsigned carry = (unsigned)(e->low >> 32);
        unsigned b = e->cache;
        do {
            rc_put(e, (b + carry) & 0xFFu);
            b = 0xFF;
        } while (--e->pending != 0);
        e->cache = (uint8_t)(e->low >> 24);
    }
    e->pending++;
    e->low = (e->low & 0x00FFFFFFu) << 8;
}

static void rc_enc_init(rc_enc *e, uint8_t *out, size_t cap)
{
    e->low = 0;
    e->range = 0xFFFFFFFFu;
    e->cache = 0;
    e->pending = 1;
    e->out = out;
    e->cap = cap;
    e->n = 0;
    e->overflow = 0;
}

static void rc_bit(rc_enc *e, uint16_t *p, unsigned bit)
{
    uint32_t bound = (e->range >> RC_PROB_BITS) * *p;
    if (!bit) {
        e->range = bound;
        *p = (uint16_t)(*p + ((RC_PROB_ONE - *p) >> RC_MOVE));
    } else {
        e->low += bound;
        e->range -= bound;
        *p = (uint16_t)(*p - (*p >> RC_MOVE));
    }
    while (e->range < RC_TOP) {
        e->range <<= 8;
        rc_shift(e);
    }
}

static void rc_bypass(rc_enc *e, unsigned bit)
{
    e->range >>= 1;
    if (bit)
        e->low += e->range;
    while (e->range < RC_TOP) {
        e->range <<= 8;
        rc_shift(e);
    }
}

static void rc_flush(rc_enc *e)
{
    unsigned i;
    for (i = 0; i < 5; i++)
        rc_shift(e);
}

/* The decoder pulls bytes from a refill hook (the segment through the
 * decoder's I/O buffer, or memory); past the segment's end it reads zeros
 * and counts them. */
typedef struct rc_dec {
    uint32_t range, code;
    const uint8_t *p, *end;
    uint64_t taken;     /* bytes taken, zeros past the end included */
    int (*refill)(void *ctx, const uint8_t **p, const uint8_t **end);
    void *ctx;
    int err;
} rc_dec;

static unsigned rc_byte(rc_dec *d)
{
    d->taken++;
    if (d->p == d->end && d->refill && !d->err) {
        int r = d->refill(d->ctx, &d->p, &d->end);
        if (r < 0)
            d->err = r;
        else if (r > 0)
            d->refill = NULL; /* the segment has no more bytes */
    }
    if (d->p < d->end)
        return *d->p++;
    return 0;
}

static void rc_dec_init(rc_dec *d)
{
    unsigned i;
    d->range = 0xFFFFFFFFu;
    d->code = 0;
    d->taken = 0;
    d->err = 0;
    for (i = 0; i < 5; i++)
        d->code = (d->code << 8) | rc_byte(d);
}

static unsigned rc_dbit(rc_dec *d, uint16_t *p)
{
    uint32_t bound = (d->range >> RC_PROB_BITS) * *p;
    unsigned bit;
    if (d->code < bound) {
        d->range = bound;
        *p = (uint16_t)(*p + ((RC_PROB_ONE - *p) >> RC_MOVE));
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        *p = (uint16_t)(*p - (*p >> RC_MOVE));
        bit = 1;
    }
    while (d->range < RC_TOP) {
        d->range <<= 8;
        d->code = (d->code << 8) | rc_byte(d);
    }
    return bit;
}

static unsigned rc_dbypass(rc_dec *d)
{
    unsigned bit = 0;
    d->range >>= 1;
    if (d->code >= d->range) {
        d->code -= d->range;
        bit = 1;
    }
    while (d->range < RC_TOP) {
        d->range <<= 8;
        d->code = (d->code << 8) | rc_byte(d);
    }
    return bit;
}

/* ---- the residual model ---------------------------------------------------------- */

#define RES_CLASSES 12
#define RES_PREFIX 16 /* prefix positions with their own model; later ones share the last */
#define RES_MODELS (RES_CLASSES * (1 + RES_PREFIX))
#define RES_MAX_PREFIX 20 /* |d| - 1 < 2^19 needs at most 19 prefix ones: 20 is corrupt */
#define RES_Q_MAX 65535   /* |q| of a valid file: |r| <= 65535 */
#define RES_D_MAX (1 << 19)
/* The prediction of a segment (its first two bypass bits) */
#define RES_MODE_NONE 0  /* q coded as it is: the residual of the lossy layer */
#define RES_MODE_MED 1   /* q predicted by the median of its neighbours' q */
#define RES_MODE_VALUE 2 /* the voxel predicted from its refined neighbours (3D Lorenzo), not from the lossy layer */

/*
 * The value prediction (RES_MODE_VALUE) of voxel (x, y, z) of a macro-block
 * buffer (local coordinates): the 3D Lorenzo predictor of S. Ibarria et al.
 * (2003; SZ's), a + b + c - ab - ac - bc + abc over the seven neighbours
 * with smaller coordinates, which hold refined values inside the owned box
 * and the lossy layer outside it; where one of them is outside the
 * macro-block (a coordinate 0), the voxel's own lossy value. Clamped to
 * [lo, hi]. get(buf, k) reads voxel k of the buffer.
 */
static int32_t lorenzo(const void *buf, int32_t (*get)(const void *, size_t), unsigned x, unsigned y, unsigned z,
                       int32_t lo, int32_t hi, int faces)
{
    const size_t sx = 1, sy = DCTVOL_MB, sz = (size_t)DCTVOL_MB * DCTVOL_MB, k = z * sz + y * sy + x;
    int64_t p;
    if (x == 0 || y == 0 || z == 0) {
        /* on a face at local 0: format 1 keeps the lossy value, format 2
         * predicts over the dimensions left */
        const size_t s1 = x ? sx : y ? sy : sz;                 /* first axis with a neighbour */
        const size_t s2 = x && y ? sy : (x || y) && z ? sz : 0; /* second, if any */
        const unsigned nz = (x != 0) + (y != 0) + (z != 0);
        if (!faces || nz == 0)
            return get(buf, k);
        if (nz == 1)
            return get(buf, k - s1);
        p = (int64_t)get(buf, k - s1) + get(buf, k - s2) - get(buf, k - s1 - s2);
        return (int32_t)(p < lo ? lo : p > hi ? hi : p);
    }
    p = (int64_t)get(buf, k - sx) + get(buf, k - sy) + get(buf, k - sz) - get(buf, k - sx - sy) -
        get(buf, k - sx - sz) - get(buf, k - sy - sz) + get(buf, k - sx - sy - sz);
    return (int32_t)(p < lo ? lo : p > hi ? hi : p);
}

typedef char res_models_fit[RES_MODELS <= DCTVOL_BLOCK_VOXELS ? 1 : -1];
typedef char res_rows_fit[4 * 32 <= DCTVOL_BLOCK_VOXELS ? 1 : -1];

static void models_init(uint16_t *m)
{
    unsigned i;
    for (i = 0; i < RES_MODELS; i++)
        m[i] = RC_PROB_ONE / 2;
}

static unsigned ilog2u(uint32_t t)
{
    unsigned n = 0;
    while (t >>= 1)
        n++;
    return n;
}

/*
 * The rows of the current z-slice of the box: q (the values) and g (the
 * magnitudes of the prediction errors d, clipped to 255) of the row above
 * and of this row, 32 each; 0 outside the box. Borrowed from the decoder's
 * coef[] when decoding (4 x 32 int32).
 */
typedef struct res_rows {
    int32_t *w; /* w[0..63]: q of rows y-1 / y (by parity), w[64..127]: g of the same */
} res_rows;

/* The prediction of q at (x, y) (LOCO-I's median edge detector on the left,
 * upper and upper-left q) and the class of the neighbours' error magnitudes
 * (left, upper, upper-right). */
static int32_t res_predict(const res_rows *r, unsigned x, unsigned y, unsigned nx, unsigned mode, unsigned *cls)
{
    const int32_t *qc = r->w + 32 * (y & 1), *qu = r->w + 32 * ((y & 1) ^ 1);
    const int32_t *gc = qc + 64, *gu = qu + 64;
    int32_t a = x ? qc[x - 1] : 0, b = y ? qu[x] : 0, c = x && y ? qu[x - 1] : 0;
    uint32_t t = (uint32_t)(x ? gc[x - 1] : 0) + (uint32_t)(y ? gu[x] : 0) + (uint32_t)(y && x + 1 < nx ? gu[x + 1] : 0);
    int32_t mx = a > b ? a : b, mn = a < b ? a : b;
    if (t == 0)
        *cls = 0;
    else {
        unsigned k = 1 + ilog2u(t);
        *cls = k < RES_CLASSES ? k : RES_CLASSES - 1;
    }
    if (mode != RES_MODE_MED)
        return 0;
    return c >= mx ? mn : c <= mn ? mx : a + b - c;
}

static void res_store(res_rows *r, unsigned x, unsigned y, int32_t q, int32_t d)
{
    int32_t *qc = r->w + 32 * (y & 1);
    uint32_t g = (uint32_t)(d < 0 ? -(int64_t)d : d);
    qc[x] = q;
    qc[x + 64] = (int32_t)(g > 255 ? 255 : g);
}

/* Code the q values of an nx x ny x nz box (x fastest) into out; returns the
 * length, or 0 when out (cap bytes) is too small. */
static size_t res_encode_with(const int32_t *q, unsigned nx, unsigned ny, unsigned nz, unsigned mode, uint8_t *out,
                              size_t cap)
{
    uint16_t m[RES_MODELS];
    int32_t w[128];
    res_rows rows;
    rc_enc e;
    unsigned x, y, z;
    rows.w = w;
    rc_enc_init(&e, out, cap);
    models_init(m);
    rc_bypass(&e, mode >> 1);
    rc_bypass(&e, mode & 1u);
    for (z = 0; z < nz; z++)
        for (y = 0; y < ny; y++)
            for (x = 0; x < nx; x++) {
                const int32_t v = q[((size_t)z * ny + y) * nx + x];
                unsigned c;
                const int32_t d = v - res_predict(&rows, x, y, nx, mode, &c);
                const uint32_t a = (uint32_t)(d < 0 ? -(int64_t)d : d);
                uint16_t *pm = m + c * (1 + RES_PREFIX);
                rc_bit(&e, &pm[0], a != 0);
                if (a) {
                    unsigned k = c > 3 ? c - 3 : 0, i = 0;
                    uint32_t t = a - 1;
                    rc_bypass(&e, d < 0);
                    while (t >= ((uint32_t)1 << k)) {
                        rc_bit(&e, &pm[1 + (i < RES_PREFIX ? i : RES_PREFIX - 1)], 1);
                        t -= (uint32_t)1 << k;
                        k++;
                        i++;
                    }
                    rc_bit(&e, &pm[1 + (i < RES_PREFIX ? i : RES_PREFIX - 1)], 0);
                    while (k--)
                        rc_bypass(&e, (t >> k) & 1u);
                }
                res_store(&rows, x, y, v, d);
            }
    rc_flush(&e);
    return e.overflow ? 0 : e.n;
}

/* Code q (modes none and median) and q2 (the value prediction's, mode
 * RES_MODE_VALUE) and keep the shortest in out; scratch: cap more bytes. */
static size_t res_encode(const int32_t *q, const int32_t *q2, unsigned nx, unsigned ny, unsigned nz, uint8_t *out,
                         uint8_t *scratch, size_t cap)
{
    size_t best = res_encode_with(q, nx, ny, nz, RES_MODE_NONE, out, cap), n;
    unsigned mode;
    for (mode = RES_MODE_MED; mode <= RES_MODE_VALUE; mode++) {
        n = res_encode_with(mode == RES_MODE_VALUE ? q2 : q, nx, ny, nz, mode, scratch, cap);
        if (n && (!best || n < best)) {
            memcpy(out, scratch, n);
            best = n;
        }
    }
    return best;
}

/*
 * Decode the q values of an nx x ny x nz box and apply them: put(ctx, i, q)
 * for voxel i of the box in raster order. m: RES_MODELS models, w: 128
 * int32 of scratch. Returns 0, DCTVOL_E_SYNTAX for an Exp-Golomb prefix of
 * RES_MAX_PREFIX ones or a |q| past RES_Q_MAX, DCTVOL_E_SEGMENT when the
 * decoder did not take exactly size bytes, or a read error.
 */
static int res_decode(rc_dec *d, uint16_t *m, int32_t *w, unsigned nx, unsigned ny, unsigned nz, uint64_t size,
                      void (*put)(void *ctx, size_t i, int32_t q, unsigned mode), void *ctx)
{
    res_rows rows;
    unsigned x, y, z;
    size_t i = 0;
    unsigned mode;
    rows.w = w;
    models_init(m);
    rc_dec_init(d);
    mode = rc_dbypass(d) << 1;
    mode |= rc_dbypass(d);
    if (mode > RES_MODE_VALUE)
        return d->err ? d->err : DCTVOL_E_SYNTAX;
    for (z = 0; z < nz; z++)
        for (y = 0; y < ny; y++)
            for (x = 0; x < nx; x++, i++) {
                unsigned c;
                const int32_t p = res_predict(&rows, x, y, nx, mode, &c);
                uint16_t *pm = m + c * (1 + RES_PREFIX);
                int32_t v, e = 0;
                if (rc_dbit(d, &pm[0])) {
                    unsigned k = c > 3 ? c - 3 : 0, n = 0, neg = rc_dbypass(d);
                    uint32_t t = 0, low = 0;
                    while (rc_dbit(d, &pm[1 + (n < RES_PREFIX ? n : RES_PREFIX - 1)])) {
                        t += (uint32_t)1 << k;
                        k++;
                        if (++n >= RES_MAX_PREFIX)
                            return d->err ? d->err : DCTVOL_E_SYNTAX;
                    }
                    while (k--) /* the suffix: k bits after the prefix's sum */
                        low |= (uint32_t)rc_dbypass(d) << k;
                    t += low;
                    if (t + 1 > RES_D_MAX)
                        return d->err ? d->err : DCTVOL_E_SYNTAX;
                    e = neg ? -(int32_t)(t + 1) : (int32_t)(t + 1);
                }
                v = p + e;
                if (v > RES_Q_MAX || v < -RES_Q_MAX)
                    return d->err ? d->err : DCTVOL_E_SYNTAX;
                put(ctx, i, v, mode);
                res_store(&rows, x, y, v, e);
            }
    if (d->err)
        return d->err;
    return d->taken == size ? 0 : DCTVOL_E_SEGMENT;
}

/* ---- the section (FORMAT.md section 14) --------------------------------------------- */

enum {
    R_MAGIC = 0,   /* "DCVR" */
    R_SIZE = 4,    /* u16: 32 */
    R_MODE = 6,    /* u8: 1 */
    R_FLAGS = 7,   /* u8: 0 */
    R_E = 8,       /* u32: max error E, 0..65535 */
    R_RES1 = 12,   /* u32: 0 */
    R_DSIZE = 16,  /* u64: bytes of the segments */
    R_RES2 = 24,   /* u32: 0 */
    R_CRC = 28,    /* u32: CRC-32 of bytes 0..27 */
    R_BYTES = 32
};
enum {
    RE_OFF = 0,   /* u64: segment offset */
    RE_SIZE = 8,  /* u32 */
    RE_CRC = 12,  /* u32: CRC-32 of the segment */
    RE_RES = 16,  /* u32: 0 */
    RE_ECRC = 20, /* u32: CRC-32 of bytes 0..19 */
    RE_BYTES = 24
};
static const uint8_t res_magic[4] = {'D', 'C', 'V', 'R'};

/* Largest segment of a macro-block that owns n voxels (FORMAT.md section 14). */
static uint64_t seg_max(uint64_t n)
{
    return 30u * n + 16u;
}

int dctvol_decoder_residual(dctvol_decoder *dec, dctvol_residual *out)
{
    uint8_t g[6], h[R_BYTES];
    uint64_t gsize, off, end;
    int r;
    if (!out)
        return DCTVOL_E_ARG;
    memset(out, 0, sizeof *out);
    if ((r = dctvol__dec_ready(dec)) != 0)
        return r;
    if (dec->info.format_minor < 2)
        return 0; /* no residual layer */
    /* the geometry block's size (the block itself: dctvol_decoder_geometry) */
    if ((r = dctvol__src_read(dec, dec->info.file_size, g, sizeof g)) != 0)
        return r;
    gsize = (uint64_t)g[4] | (uint64_t)g[5] << 8;
    if (memcmp(g, "DCVG", 4) != 0 || gsize < DCTVOL_GEOMETRY_BYTES)
        return DCTVOL_E_GEOMETRY;
    off = dec->info.file_size + gsize;
    if ((r = dctvol__src_read(dec, off, h, sizeof h)) != 0)
        return r;
    if (memcmp(h + R_MAGIC, res_magic, 4) != 0 || dctvol__rd16(h + R_SIZE) != R_BYTES ||
        dctvol_crc32(0, h, R_CRC) != dctvol__rd32(h + R_CRC))
        return DCTVOL_E_RESIDUAL;
    if (h[R_MODE] != 1 || h[R_FLAGS] != 0 || dctvol__rd32(h + R_RES1) != 0 || dctvol__rd32(h + R_RES2) != 0 ||
        dctvol__rd32(h + R_E) > DCTVOL_MAX_ERROR_MAX)
        return DCTVOL_E_RESIDUAL;
    out->data_size = dctvol__rd64(h + R_DSIZE);
    /* each segment is 5 .. seg_max(32^3) bytes */
    if (out->data_size < 5u * dec->info.mb_total || out->data_size > seg_max(32768) * dec->info.mb_total)
        return DCTVOL_E_RESIDUAL;
    out->offset = off;
    out->index_offset = off + R_BYTES;
    out->data_offset = out->index_offset + (uint64_t)RE_BYTES * dec->info.mb_total;
    out->max_error = dctvol__rd32(h + R_E);
    end = out->data_offset + out->data_size;
    if (dec->src.size && dec->src.size < end)
        return DCTVOL_E_EOF;
    /* a 1.2 file ends here; a later minor keeps this section and may add parts after it */
    if (dec->src.size && dec->src.size > end && dec->info.format_minor == 2)
        return DCTVOL_E_TRAILING;
    out->present = 1;
    return 0;
}

/* the segment through the decoder's I/O buffer, CRC as it goes */
typedef struct seg_reader {
    dctvol_decoder *dec;
    uint64_t pos, left;
    uint32_t crc;
} seg_reader;

static int seg_refill(void *ctx, const uint8_t **p, const uint8_t **end)
{
    seg_reader *s = (seg_reader *)ctx;
    size_t n;
    int r;
    if (s->left == 0)
        return 1;
    n = s->left < DCTVOL_IO_BUF ? (size_t)s->left : DCTVOL_IO_BUF;
    if ((r = dctvol__src_read(s->dec, s->pos, s->dec->io, n)) != 0)
        return r;
    s->crc = dctvol_crc32(s->crc, s->dec->io, n);
    s->pos += n;
    s->left -= n;
    *p = s->dec->io;
    *end = s->dec->io + n;
    return 0;
}

typedef struct apply_ctx {
    void *dst;
    unsigned type;
    int32_t lo, hi, step;
    unsigned nx, ny, x0, y0, z0;
    int faces; /* format 2: the faces' prediction (lorenzo) */
} apply_ctx;

static int32_t get_u8(const void *b, size_t k) { return ((const uint8_t *)b)[k]; }
static int32_t get_u16(const void *b, size_t k) { return ((const uint16_t *)b)[k]; }
static int32_t get_i16(const void *b, size_t k) { return ((const int16_t *)b)[k]; }
static int32_t get_i32(const void *b, size_t k) { return ((const int32_t *)b)[k]; }

/* the reader of a buffer of a storage type */
typedef int32_t (*get_fn)(const void *, size_t);
static get_fn getter(unsigned type)
{
    return type == DCTVOL_U8 ? get_u8 : type == DCTVOL_U16 ? get_u16 : get_i16;
}

static void apply_q(void *ctx, size_t i, int32_t q, unsigned mode)
{
    const apply_ctx *a = (const apply_ctx *)ctx;
    unsigned x = (unsigned)(i % a->nx) + a->x0, y = (unsigned)(i / a->nx % a->ny) + a->y0;
    unsigned z = (unsigned)(i / a->nx / a->ny) + a->z0;
    size_t k = ((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + x;
    const get_fn get = getter(a->type);
    int64_t v = mode == RES_MODE_VALUE ? lorenzo(a->dst, get, x, y, z, a->lo, a->hi, a->faces) : get(a->dst, k);
    v += (int64_t)q * a->step;
    v = v < a->lo ? a->lo : v > a->hi ? a->hi : v;
    if (a->type == DCTVOL_U8)
        ((uint8_t *)a->dst)[k] = (uint8_t)v;
    else if (a->type == DCTVOL_U16)
        ((uint16_t *)a->dst)[k] = (uint16_t)v;
    else
        ((int16_t *)a->dst)[k] = (int16_t)v;
}

int dctvol_decode_mb_exact(dctvol_decoder *dec, const dctvol_residual *res, uint32_t mb, void *dst, size_t dst_bytes)
{
    uint8_t e[RE_BYTES];
    dctvol_mb_info mi;
    uint32_t kind;
    uint64_t off, size, n;
    seg_reader s;
    rc_dec d;
    apply_ctx a;
    unsigned i;
    int r;
    if (!res)
        return DCTVOL_E_ARG;
    if ((r = dctvol__dec_ready(dec)) != 0)
        return r;
    kind = dec->idct;
    if (kind != DCTVOL_IDCT_ACCURATE && (r = dctvol_decoder_set_idct(dec, DCTVOL_IDCT_ACCURATE)) != 0)
        return r;
    r = dctvol_decode_mb(dec, mb, dst, dst_bytes);
    if (kind != DCTVOL_IDCT_ACCURATE)
        dctvol_decoder_set_idct(dec, kind);
    if (r || !res->present)
        return r;
    if ((r = dctvol_mb_info_get(dec, mb, &mi)) != 0)
        return r;
    if ((r = dctvol__src_read(dec, res->index_offset + (uint64_t)RE_BYTES * mb, e, sizeof e)) != 0)
        goto fail;
    if (dctvol_crc32(0, e, RE_ECRC) != dctvol__rd32(e + RE_ECRC)) {
        r = DCTVOL_E_INDEX_CRC;
        goto fail;
    }
    off = dctvol__rd64(e + RE_OFF);
    size = dctvol__rd32(e + RE_SIZE);
    for (i = 0, n = 1; i < 3; i++)
        n *= (uint64_t)(mi.own_hi[i] - mi.own_lo[i] + 1);
    if (dctvol__rd32(e + RE_RES) != 0 || size < 5 || size > seg_max(n)) {
        r = DCTVOL_E_INDEX;
        goto fail;
    }
    if (off < res->data_offset || off > res->data_offset + res->data_size ||
        size > res->data_offset + res->data_size - off) {
        r = DCTVOL_E_RANGE;
        goto fail;
    }
    s.dec = dec;
    s.pos = off;
    s.left = size;
    s.crc = 0;
    d.p = d.end = NULL;
    d.refill = seg_refill;
    d.ctx = &s;
    a.dst = dst;
    a.type = dec->info.type;
    a.lo = dec->info.vmin;
    a.hi = dec->info.vmax;
    a.step = 2 * (int32_t)res->max_error + 1;
    a.nx = mi.own_hi[0] - mi.own_lo[0] + 1;
    a.ny = mi.own_hi[1] - mi.own_lo[1] + 1;
    a.x0 = mi.own_lo[0] - mi.origin[0];
    a.y0 = mi.own_lo[1] - mi.origin[1];
    a.z0 = mi.own_lo[2] - mi.origin[2];
    a.faces = dec->info.format_major >= 2;
    r = res_decode(&d, dec->nzpos, dec->coef, a.nx, a.ny, mi.own_hi[2] - mi.own_lo[2] + 1, size, apply_q, &a);
    for (i = 0; i < 128; i++)
        dec->coef[i] = 0; /* the rows: coef is all zero between blocks */
    if (r == DCTVOL_E_IO || r == DCTVOL_E_EOF || (r < 0 && d.err))
        goto fail;
    /* the rest of the segment, for its checksum; a mismatch wins over the decoding error */
    while (s.left > 0) {
        const uint8_t *p, *q;
        int rr = seg_refill(&s, &p, &q);
        if (rr < 0) {
            r = rr;
            goto fail;
        }
    }
    if (s.crc != dctvol__rd32(e + RE_CRC))
        r = DCTVOL_E_CRC;
    if (!r)
        return 0;
fail:
    dec->error_mb = mb;
    return r;
}

/* ---- the appender -------------------------------------------------------------- */

static int put_out(const dctvol_encoder_io *io, uint64_t off, const void *p, size_t n)
{
    int r = io->write(io->out_ctx, off, p, n);
    return r == 0 ? 0 : r < 0 ? r : DCTVOL_E_IO;
}

static int32_t voxel_at(const void *p, unsigned type, size_t k)
{
    return getter(type)(p, k);
}

size_t dctvol__res_work_size(void)
{
    return (size_t)DCTVOL_MB_VOXELS * 2 + 3 * (size_t)DCTVOL_MB_VOXELS * sizeof(int32_t) +
           2 * (size_t)seg_max(DCTVOL_MB_VOXELS) + 64;
}

size_t dctvol__res_slab_size(const dctvol_info *in)
{
    return (size_t)32 * in->dims[0] * in->dims[1] * (in->type == DCTVOL_U8 ? 1u : 2u);
}

int dctvol__res_read_slab(const dctvol_info *in, const dctvol_encoder_io *io, uint32_t pz, uint8_t *slab, uint32_t *zlo)
{
    uint32_t zhi;
    int r;
    dctvol_part_owned(in->dims[2], pz, dctvol_info_overlap(in), zlo, &zhi);
    r = io->read_slices(io->in_ctx, *zlo, zhi - *zlo + 1, slab);
    return r == 0 ? 0 : r < 0 ? r : DCTVOL_E_IO;
}

/*
 * One macro-block's residual segment: its owned voxels from the slab (the
 * input's slices of macro-block row pz, from slice zlo) against the lossy
 * layer's, quantized to E both ways (the lossy residual, and the value
 * prediction on a copy refined as the decoder will), the cheaper coding in
 * *seg (inside work), *len bytes.
 */
int dctvol__res_code_mb(dctvol_decoder *dec, const dctvol_info *in, uint32_t mb, const uint8_t *slab, uint32_t zlo,
                        uint32_t max_error, uint8_t *work, const uint8_t **seg, size_t *len)
{
    const uint32_t step = 2u * max_error + 1u;
    const size_t s_seg = (size_t)seg_max(DCTVOL_MB_VOXELS);
    uint16_t *mbuf = (uint16_t *)(void *)(((uintptr_t)work + 15u) & ~(uintptr_t)15u);
    int32_t *q = (int32_t *)(void *)((uint8_t *)mbuf + DCTVOL_MB_VOXELS * 2), *q2 = q + DCTVOL_MB_VOXELS,
            *xt = q2 + DCTVOL_MB_VOXELS;
    uint8_t *out = (uint8_t *)(xt + DCTVOL_MB_VOXELS);
    dctvol_mb_info mi;
    uint32_t x, y, z, nx, ny, nz;
    size_t i = 0, kk;
    int r;
    if ((r = dctvol_decode_mb(dec, mb, mbuf, DCTVOL_MB_VOXELS * 2)) != 0 || (r = dctvol_mb_info_get(dec, mb, &mi)) != 0)
        return r;
    nx = mi.own_hi[0] - mi.own_lo[0] + 1;
    ny = mi.own_hi[1] - mi.own_lo[1] + 1;
    nz = mi.own_hi[2] - mi.own_lo[2] + 1;
    for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
        for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
            for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++, i++) {
                int32_t xo = voxel_at(slab, in->type, ((size_t)(z - zlo) * in->dims[1] + y) * in->dims[0] + x);
                int32_t xl = voxel_at(mbuf, in->type,
                                      ((size_t)(z - mi.origin[2]) * DCTVOL_MB + y - mi.origin[1]) * DCTVOL_MB + x -
                                              mi.origin[0]);
                int32_t d = xo - xl, a = d < 0 ? -d : d;
                if (xo < in->vmin || xo > in->vmax)
                    return DCTVOL_E_VOXEL;
                a = (int32_t)(((uint32_t)a + max_error) / step);
                q[i] = d < 0 ? -a : a;
            }
    /* the value prediction's q, on a copy of the macro-block refined as the decoder will */
    for (kk = 0; kk < DCTVOL_MB_VOXELS; kk++)
        xt[kk] = voxel_at(mbuf, in->type, kk);
    i = 0;
    for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
        for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
            for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++, i++) {
                const unsigned lx = x - mi.origin[0], ly = y - mi.origin[1], lz = z - mi.origin[2];
                const size_t at = ((size_t)lz * DCTVOL_MB + ly) * DCTVOL_MB + lx;
                const int32_t xo = voxel_at(slab, in->type, ((size_t)(z - zlo) * in->dims[1] + y) * in->dims[0] + x);
                const int32_t p = lorenzo(xt, get_i32, lx, ly, lz, in->vmin, in->vmax, in->format_major >= 2);
                int32_t d = xo - p, a = d < 0 ? -d : d;
                int64_t t;
                a = (int32_t)(((uint32_t)a + max_error) / step);
                q2[i] = d < 0 ? -a : a;
                t = (int64_t)p + (int64_t)q2[i] * step;
                xt[at] = (int32_t)(t < in->vmin ? in->vmin : t > in->vmax ? in->vmax : t);
            }
    *len = res_encode(q, q2, nx, ny, nz, out, out + s_seg, s_seg);
    if (*len == 0)
        return DCTVOL_E_NOSPACE; /* cannot happen: seg_max bounds the coder */
    *seg = out;
    return 0;
}

/*
 * Before the first segment: the geometry block kept (1.1) or a default one
 * written (1.0); *roff the residual header's offset, *ioff its index's,
 * *doff the first segment's.
 */
int dctvol__res_begin(dctvol_decoder *dec, const dctvol_info *in, const dctvol_encoder_io *io, uint64_t *roff,
                      uint64_t *ioff, uint64_t *doff)
{
    uint8_t ge[DCTVOL_GEOMETRY_BYTES];
    uint64_t gsize;
    int r;
    if (in->format_minor >= 2)
        return DCTVOL_E_ARG; /* it has one already */
    if (in->format_minor == 1) {
        if ((r = dctvol__src_read(dec, in->file_size, ge, 6)) != 0)
            return r;
        gsize = (uint64_t)ge[4] | (uint64_t)ge[5] << 8;
    } else {
        dctvol_geometry g;
        dctvol_geometry_default(&g);
        if ((r = dctvol__geometry_put(&g, ge)) != 0 || (r = put_out(io, in->file_size, ge, sizeof ge)) != 0)
            return r;
        gsize = DCTVOL_GEOMETRY_BYTES;
    }
    *roff = in->file_size + gsize;
    *ioff = *roff + R_BYTES;
    *doff = *ioff + (uint64_t)RE_BYTES * in->mb_total;
    return 0;
}

/* Macro-block mb's segment at dpos and its index entry. */
int dctvol__res_put_mb(const dctvol_encoder_io *io, uint64_t ioff, uint32_t mb, uint64_t dpos, const uint8_t *seg,
                       size_t len)
{
    uint8_t e[RE_BYTES];
    int r;
    if ((r = put_out(io, dpos, seg, len)) != 0)
        return r;
    memset(e, 0, sizeof e);
    dctvol__wr64(e + RE_OFF, dpos);
    dctvol__wr32(e + RE_SIZE, (uint32_t)len);
    dctvol__wr32(e + RE_CRC, dctvol_crc32(0, seg, len));
    dctvol__wr32(e + RE_ECRC, dctvol_crc32(0, e, RE_ECRC));
    return put_out(io, ioff + (uint64_t)RE_BYTES * mb, e, sizeof e);
}

/* After the last segment (at dend): the residual header, then the file's
 * header at minor 2 with its CRC. */
int dctvol__res_finish(dctvol_decoder *dec, const dctvol_info *in, const dctvol_encoder_io *io, uint32_t max_error,
                       uint64_t roff, uint64_t doff, uint64_t dend, uint64_t *residual_bytes)
{
    uint8_t hdr[DCTVOL__HEADER_SIZE], rh[R_BYTES];
    int r;
    memset(rh, 0, sizeof rh);
    memcpy(rh + R_MAGIC, res_magic, 4);
    dctvol__wr16(rh + R_SIZE, R_BYTES);
    rh[R_MODE] = 1;
    dctvol__wr32(rh + R_E, max_error);
    dctvol__wr64(rh + R_DSIZE, dend - doff);
    dctvol__wr32(rh + R_CRC, dctvol_crc32(0, rh, R_CRC));
    if ((r = put_out(io, roff, rh, sizeof rh)) != 0)
        return r;
    if ((r = dctvol__src_read(dec, 0, hdr, sizeof hdr)) != 0)
        return r;
    dctvol__wr16(hdr + DCTVOL__H_MINOR, 2);
    dctvol__wr32(hdr + 252, dctvol_crc32(0, hdr, 252));
    if ((r = put_out(io, 0, hdr, sizeof hdr)) != 0)
        return r;
    if (residual_bytes)
        *residual_bytes = (in->format_minor == 0 ? DCTVOL_GEOMETRY_BYTES : 0) + (dend - roff);
    return 0;
}

int dctvol_residual_append(const dctvol_source *file, uint32_t max_error, const dctvol_encoder_io *io,
                           uint64_t *residual_bytes)
{
    dctvol_decoder *dec;
    dctvol_info in;
    uint8_t *ws = NULL, *slab, *work;
    uint64_t roff, ioff, doff, dpos;
    uint32_t pz, py, px, zlo;
    int r;
    if (residual_bytes)
        *residual_bytes = 0;
    if (!file || !io || !io->read_slices || !io->write || max_error > DCTVOL_MAX_ERROR_MAX)
        return DCTVOL_E_ARG;
    if (!io->alloc.alloc)
        return DCTVOL_E_ARG;
    dec = (dctvol_decoder *)io->alloc.alloc(io->alloc.ctx, sizeof *dec);
    if (!dec)
        return DCTVOL_E_NOMEM;
    memset(&in, 0, sizeof in);
    if ((r = dctvol_decoder_open(dec, file, NULL)) != 0 || (r = dctvol_decoder_info(dec, &in)) != 0)
        goto out;
    ws = (uint8_t *)io->alloc.alloc(io->alloc.ctx, dctvol__res_slab_size(&in) + dctvol__res_work_size());
    if (!ws) {
        r = DCTVOL_E_NOMEM;
        goto out;
    }
    work = ws;
    slab = ws + dctvol__res_work_size();
    if ((r = dctvol__res_begin(dec, &in, io, &roff, &ioff, &doff)) != 0)
        goto out;
    dpos = doff;
    for (pz = 0; pz < in.mb_count[2]; pz++) {
        if ((r = dctvol__res_read_slab(&in, io, pz, slab, &zlo)) != 0)
            goto out;
        for (py = 0; py < in.mb_count[1]; py++)
            for (px = 0; px < in.mb_count[0]; px++) {
                const uint32_t mb = (pz * in.mb_count[1] + py) * in.mb_count[0] + px;
                const uint8_t *seg;
                size_t len;
                if ((r = dctvol__res_code_mb(dec, &in, mb, slab, zlo, max_error, work, &seg, &len)) != 0 ||
                    (r = dctvol__res_put_mb(io, ioff, mb, dpos, seg, len)) != 0)
                    goto out;
                dpos += len;
            }
        if (io->progress && io->progress(io->progress_ctx, (double)(pz + 1) / in.mb_count[2])) {
            r = DCTVOL_E_CANCELED;
            goto out;
        }
    }
    r = dctvol__res_finish(dec, &in, io, max_error, roff, doff, dpos, residual_bytes);
out:
    if (ws && io->alloc.free)
        io->alloc.free(io->alloc.ctx, ws);
    if (io->alloc.free)
        io->alloc.free(io->alloc.ctx, dec);
    return r;
}
