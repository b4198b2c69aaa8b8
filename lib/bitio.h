/*
 * bitio.h - MSB-first bit writer and bit reader (private to lib/).
 *
 * Bits are packed most significant bit first, as in JPEG (ITU T.81 F.1.2.3),
 * without byte stuffing: every coded segment of a .dcv file has its length in
 * the index, so no marker escape is needed. Segments end with zero padding
 * bits up to the next byte boundary.
 *
 * The reader keeps up to 64 bits left-aligned in a register. It never reads
 * past the bytes it was given: when the segment is exhausted it shifts in
 * zero bytes and counts them, so that the caller can tell, after decoding a
 * block, whether the symbols ran past the end of the segment (a corrupt or
 * truncated segment) instead of reading out of bounds.
 */
#ifndef DCTVOL_BITIO_H
#define DCTVOL_BITIO_H

#include <stddef.h>
#include <stdint.h>

/* Inline for the hot loops even where the compiler's heuristics say no. */
#if defined(__GNUC__) || defined(__clang__)
#define DCTVOL__HOT static inline __attribute__((always_inline))
#else
#define DCTVOL__HOT static inline
#endif

/* ---- writer ---------------------------------------------------------- */

typedef struct dctvol__bitwriter {
    uint64_t acc;  /* pending bits: the low 'n' ones (higher bits are stale) */
    unsigned n;    /* 0..31 between calls */
    uint8_t *p;    /* next output byte */
    uint8_t *end;  /* one past the last usable byte */
    int overflow;  /* set when output did not fit; bytes are then dropped */
} dctvol__bitwriter;

static inline void dctvol__bw_init(dctvol__bitwriter *bw, uint8_t *buf, size_t cap)
{
    bw->acc = 0;
    bw->n = 0;
    bw->p = buf;
    bw->end = buf + cap;
    bw->overflow = 0;
}

/* Store the byte b, or note that it did not fit. */
static inline void dctvol__bw_byte(dctvol__bitwriter *bw, unsigned b)
{
    if (bw->p < bw->end)
        *bw->p++ = (uint8_t)b;
    else
        bw->overflow = 1;
}

/*
 * Append the low 'n' bits of 'v' (n <= 32). Whole bytes go out 32 bits at
 * a time (the bytes and the overflow flag are those of a byte at a time).
 */
static inline void dctvol__bw_put(dctvol__bitwriter *bw, uint32_t v, unsigned n)
{
    bw->acc = (bw->acc << n) | ((uint64_t)v & ((((uint64_t)1) << n) - 1u));
    bw->n += n;
    if (bw->n >= 32) {
        uint32_t o;
        bw->n -= 32;
        o = (uint32_t)(bw->acc >> bw->n);
        if (bw->end - bw->p >= 4) {
            bw->p[0] = (uint8_t)(o >> 24);
            bw->p[1] = (uint8_t)(o >> 16);
            bw->p[2] = (uint8_t)(o >> 8);
            bw->p[3] = (uint8_t)o;
            bw->p += 4;
        } else {
            dctvol__bw_byte(bw, o >> 24);
            dctvol__bw_byte(bw, (o >> 16) & 0xFFu);
            dctvol__bw_byte(bw, (o >> 8) & 0xFFu);
            dctvol__bw_byte(bw, o & 0xFFu);
        }
    }
}

/* Pad with zero bits to a byte boundary, and store the pending bytes. */
static inline void dctvol__bw_align(dctvol__bitwriter *bw)
{
    if (bw->n & 7u)
        dctvol__bw_put(bw, 0, 8u - (bw->n & 7u));
    while (bw->n >= 8) {
        bw->n -= 8;
        dctvol__bw_byte(bw, (unsigned)(bw->acc >> bw->n) & 0xFFu);
    }
    bw->acc = 0;
}

/* ---- reader ---------------------------------------------------------- */

/*
 * Refill hook: called when the buffered bytes [p, end) are used up. It
 * returns 0 after pointing *p and *end at more bytes of the segment (at least
 * one), 1 when the segment has no more bytes, or a negative DCTVOL_E_* code
 * (I/O error, checksum state, ...). The hook owns its buffer.
 */
typedef int (*dctvol__refill_fn)(void *ctx, const uint8_t **p, const uint8_t **end);

typedef struct dctvol__bitreader {
    uint64_t bits;          /* left-aligned: the next bit is bit 63 */
    unsigned nbits;         /* valid bits in 'bits' (0..64) */
    const uint8_t *p;       /* next unread byte of the current buffer */
    const uint8_t *end;     /* end of the current buffer */
    uint32_t pad_bytes;     /* zero bytes shifted in after the segment ended */
    int err;                /* first error returned by the refill hook */
    int eos;                /* the refill hook said: no more bytes */
    dctvol__refill_fn refill;
    void *ctx;
} dctvol__bitreader;

static inline void dctvol__br_init(dctvol__bitreader *br, const uint8_t *p,
                                   const uint8_t *end, dctvol__refill_fn refill, void *ctx)
{
    br->bits = 0;
    br->nbits = 0;
    br->p = p;
    br->end = end;
    br->pad_bytes = 0;
    br->err = 0;
    br->eos = (refill == NULL);
    br->refill = refill;
    br->ctx = ctx;
}

/* Slow path of the fill: get more bytes from the hook, or shift in zeros. */
static inline void dctvol__br_fill_slow(dctvol__bitreader *br)
{
    while (br->nbits <= 56) {
        if (br->p < br->end) {
            br->bits |= (uint64_t)*br->p++ << (56u - br->nbits);
            br->nbits += 8;
            continue;
        }
        if (!br->eos) {
            int r = br->refill(br->ctx, &br->p, &br->end);
            if (r == 0 && br->p < br->end)
                continue;
            br->eos = 1;
            if (r < 0 && br->err == 0)
                br->err = r;
            continue;
        }
        /* past the end of the segment: zeros, counted */
        br->pad_bytes++;
        br->nbits += 8;
    }
}

/* Make sure at least 57 bits are buffered. */
DCTVOL__HOT void dctvol__br_fill(dctvol__bitreader *br)
{
    if (br->nbits > 56)
        return;
    if (br->end - br->p >= 8) {
        /*
         * Fast path: one 8-byte big-endian load, keep the whole bytes that
         * fit. The bits below 'nbits' that the load also sets are the
         * leading bits of the next unread byte, and the next fill ORs that
         * same byte at the same place, so they never corrupt anything.
         */
        const uint8_t *p = br->p;
        uint64_t w = ((uint64_t)p[0] << 56) | ((uint64_t)p[1] << 48) | ((uint64_t)p[2] << 40) |
                     ((uint64_t)p[3] << 32) | ((uint64_t)p[4] << 24) | ((uint64_t)p[5] << 16) |
                     ((uint64_t)p[6] << 8) | (uint64_t)p[7];
        br->bits |= w >> br->nbits;
        br->p += (63u - br->nbits) >> 3;
        br->nbits |= 56u;
        return;
    }
    dctvol__br_fill_slow(br);
}

/* Look at the next n bits (1 <= n <= 32); needs nbits >= n (call fill). */
DCTVOL__HOT uint32_t dctvol__br_peek(const dctvol__bitreader *br, unsigned n)
{
    return (uint32_t)(br->bits >> (64u - n));
}

DCTVOL__HOT void dctvol__br_skip(dctvol__bitreader *br, unsigned n)
{
    br->bits <<= n;
    br->nbits -= n;
}

/* Read n bits (0 <= n <= 32); needs nbits >= n. */
DCTVOL__HOT uint32_t dctvol__br_get(dctvol__bitreader *br, unsigned n)
{
    uint32_t v;
    if (n == 0)
        return 0;
    v = dctvol__br_peek(br, n);
    dctvol__br_skip(br, n);
    return v;
}

/*
 * Bits consumed beyond the real end of the segment. Zero for a well-formed
 * segment. Valid whatever the fill state: pad_bytes counts zero bytes shifted
 * in, nbits what is still unread.
 */
static inline int dctvol__br_overrun(const dctvol__bitreader *br)
{
    return (uint64_t)br->pad_bytes * 8u > br->nbits;
}

#endif /* DCTVOL_BITIO_H */
