/*
 * huffman.h - canonical, length-limited Huffman codes (private to lib/).
 *
 * The entropy coder of Yeo and Liu, Section III.A, is JPEG's (ITU T.81):
 * symbols are coded with canonical Huffman codes of at most 16 bits
 * (DCTVOL_HUFF_MAXLEN), the amplitude bits follow each symbol.
 *  - AC alphabet (DCTVOL_AC_SYMBOLS = 512): symbol (run << 5) | size, run
 *    0..15, size 0..24; EOB = 0x000, ZRL (16 zeros) = 0x1E0.
 *  - DC alphabet (DCTVOL_DC_SYMBOLS = 32): the size 0..24 of the DC
 *    difference.
 *
 * Canonical codes (T.81 Annex C): symbols are ordered by (code length,
 * symbol value) and codes are assigned in that order, increasing, the first
 * code of each length being (last code of the previous length + 1) << 1.
 * A table is therefore fully described by its code lengths.
 *
 * Serialized table (little endian, at most DCTVOL__TABLE_MAX = 1056 bytes):
 *   16 x uint16  counts[l-1] = number of codes of length l = 1..16
 *    n x uint16  the symbols in (length, symbol value) order, n = sum counts
 *
 * Encoder side (huffbuild.c, may use the stack, no heap) builds lengths,
 * codes and the serialized table. Decoder side (huffman.c: no heap, no
 * floating point) parses a table into a dctvol__huff_table and decodes.
 */
#ifndef DCTVOL_HUFFMAN_H
#define DCTVOL_HUFFMAN_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"
#include "bitio.h"

/* ---- encoder side (huffbuild.c) ---------------------------------------- */

/*
 * Optimal code lengths of at most DCTVOL_HUFF_MAXLEN bits for the nsym
 * (<= DCTVOL_AC_SYMBOLS) frequencies freq[], written to len[nsym]: the
 * lengths minimise sum(freq[i] * len[i]) among all prefix codes with lengths
 * <= 16 (package-merge, Larmore and Hirschberg 1990). Symbols of frequency 0
 * get length 0; a single used symbol gets length 1; no used symbol: all
 * lengths 0. With two or more used symbols the code is complete (Kraft sum
 * exactly 1). Deterministic: ties are broken by symbol value (of two symbols
 * of equal frequency the lower value never gets the shorter code).
 * Frequencies may be up to 2^48 each (their sum at most 2^59).
 * Returns 0, or DCTVOL_E_ARG (NULL pointer, nsym > 512, sum too large; len
 * is then all zero when it can be written).
 */
int dctvol__huff_lengths(const uint64_t *freq, unsigned nsym, uint8_t *len);

/*
 * Canonical codes of the lengths len[nsym] (each 0..16, Kraft sum <= 1, as
 * dctvol__huff_lengths gives): code[i] holds the len[i] low bits to send,
 * most significant first (dctvol__bw_put(bw, code[i], len[i])); 0 for
 * unused symbols.
 */
void dctvol__huff_codes(const uint8_t *len, unsigned nsym, uint16_t *code);

/*
 * Serialize the table of lengths len[nsym] into out[0..cap). Returns the
 * bytes written, 32 + 2 * (number of used symbols), or 0 when cap is too
 * small or the arguments are invalid (nsym > 512, a length > 16). A table
 * with no used symbol (32 zero bytes) is written but does not parse: the
 * encoder must code at least one symbol with every table.
 */
size_t dctvol__huff_write_table(const uint8_t *len, unsigned nsym, uint8_t *out, size_t cap);

/* ---- decoder side (huffman.c) -------------------------------------------- */

/*
 * Parse and check the serialized table at buf[0..len) for an alphabet of
 * nsym symbols (1..DCTVOL_AC_SYMBOLS) into *t, and set *used to the bytes it
 * takes (used may be NULL). Errors, DCTVOL_E_HUFF_TABLE: buf shorter than 32
 * or than 32 + 2n; n == 0 or n > nsym; a symbol >= nsym; a duplicate symbol;
 * symbols of one length not in increasing order (so that a table has exactly
 * one serialization, the canonical one); an overfull code (Kraft sum > 1).
 * An incomplete code is accepted: its unused code space decodes as -1.
 * DCTVOL_E_ARG for a NULL pointer or an nsym out of range. On error *t is
 * left safe to use but decodes every bit pattern as -1 (nsym 0), and *used
 * is not written.
 */
int dctvol__huff_parse(dctvol__huff_table *t, const uint8_t *buf, size_t len, unsigned nsym,
                       size_t *used);

/*
 * Slow path of dctvol__huff_decode, T.81 F.2.2.3: codes longer than
 * DCTVOL_HUFF_LUT_BITS and invalid codes. bits16 is the next 16 bits of the
 * stream, first bit most significant. Returns an entry in the LUT format,
 * (length << 9) | symbol, or 0 when no code of t is a prefix of bits16.
 * It takes the bits rather than the reader so that the reader's address
 * does not escape the caller's loop (compilers then keep it in registers).
 */
unsigned dctvol__huff_decode_slow(const dctvol__huff_table *t, uint32_t bits16);

/*
 * Decode one symbol. Precondition: br->nbits >= 16 (the caller filled).
 * Returns the symbol and consumes its code, or -1 when the next bits are no
 * code of t (only possible with an incomplete table; nothing is consumed;
 * the caller reports DCTVOL_E_HUFF_CODE). Codes of at most
 * DCTVOL_HUFF_LUT_BITS bits take one table look-up, entry
 * (length << 9) | symbol; entry 0 sends longer and invalid codes to the
 * slow path.
 */
static inline int dctvol__huff_decode(dctvol__bitreader *br, const dctvol__huff_table *t)
{
    unsigned e = t->lut[br->bits >> (64 - DCTVOL_HUFF_LUT_BITS)];

    if (e == 0) {
        e = dctvol__huff_decode_slow(t, (uint32_t)(br->bits >> (64 - DCTVOL_HUFF_MAXLEN)));
        if (e == 0)
            return -1;
    }
    dctvol__br_skip(br, e >> 9);
    return (int)(e & 0x1FFu);
}

#endif /* DCTVOL_HUFFMAN_H */
