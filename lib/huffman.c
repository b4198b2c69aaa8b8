/*
 * huffman.c - Huffman table parsing and the slow decode path (decoder side).
 *
 * A serialized table (see huffman.h) gives the number of codes of each
 * length 1..16 and the symbols in code order. The decode tables are those of
 * ITU T.81 Annex F.2.2.3 (Figure F.16, DECODE) plus a first-level look-up
 * table in the manner of libjpeg:
 *  - lut[2^B] (B = DCTVOL_HUFF_LUT_BITS): indexed by the next B bits, entry
 *    (length << 9) | symbol for a code of length <= B (every index starting
 *    with that code holds it), 0 for the prefix of a longer code and for an
 *    invalid prefix. Valid entries are never 0 since length >= 1.
 *  - maxcode[l]: largest code of length l, -1 if none (T.81 MAXCODE).
 *  - valoff[l]: index in sym[] of the first code of length l minus that
 *    code, so that the symbol of code c of length l is sym[valoff[l] + c]
 *    (T.81 VALPTR - MINCODE).
 * Canonical codes make the test "c <= maxcode[l]" sufficient: the prefixes
 * of l bits below the first code of length l are exactly the codes shorter
 * than l (padded), which were already rejected.
 *
 * No heap, no floating point, no writable globals.
 */
#include <stddef.h>
#include <stdint.h>

#include "internal.h"
#include "huffman.h"

/* Make t decode every bit pattern as -1 and report a bad table. */
static int huff_reject(dctvol__huff_table *t)
{
    unsigned i;

    for (i = 0; i < (1u << DCTVOL_HUFF_LUT_BITS); i++)
        t->lut[i] = 0;
    for (i = 0; i < DCTVOL_HUFF_MAXLEN + 2; i++)
        t->maxcode[i] = -1;
    for (i = 0; i < DCTVOL_HUFF_MAXLEN + 1; i++)
        t->valoff[i] = 0;
    t->nsym = 0;
    t->max_symbol = 0;
    return DCTVOL_E_HUFF_TABLE;
}

int dctvol__huff_parse(dctvol__huff_table *t, const uint8_t *buf, size_t len, unsigned nsym,
                       size_t *used)
{
    unsigned count[DCTVOL_HUFF_MAXLEN + 1];
    uint32_t seen[DCTVOL_AC_SYMBOLS / 32];
    uint32_t code, n, k, l, i;
    const uint8_t *s;

    if (t == NULL)
        return DCTVOL_E_ARG;
    if (buf == NULL || nsym == 0 || nsym > DCTVOL_AC_SYMBOLS) {
        huff_reject(t);
        return DCTVOL_E_ARG;
    }
    if (len < 32)
        return huff_reject(t);

    n = 0;
    count[0] = 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        count[l] = dctvol__rd16(buf + 2 * (l - 1));
        n += count[l];
    }
    if (n == 0 || n > nsym || len - 32 < 2 * (size_t)n)
        return huff_reject(t);

    /* Kraft: the codes of length l must fit in the 2^l code space left. */
    code = 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        code = (code + count[l - 1]) << 1;
        if (code + count[l] > (1u << l))
            return huff_reject(t);
    }

    for (i = 0; i < DCTVOL_AC_SYMBOLS / 32; i++)
        seen[i] = 0;
    s = buf + 32;
    k = 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        unsigned prev = 0;
        for (i = 0; i < count[l]; i++, k++) {
            unsigned v = dctvol__rd16(s + 2 * k);
            if (v >= nsym || (i > 0 && v <= prev) || (seen[v >> 5] >> (v & 31)) & 1u)
                return huff_reject(t);
            seen[v >> 5] |= 1u << (v & 31);
            t->sym[k] = (uint16_t)v;
            prev = v;
        }
    }
    for (; k < DCTVOL_AC_SYMBOLS; k++)
        t->sym[k] = 0;

    for (i = 0; i < (1u << DCTVOL_HUFF_LUT_BITS); i++)
        t->lut[i] = 0;
    code = 0;
    k = 0;
    t->maxcode[0] = -1;
    t->valoff[0] = 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        code <<= 1;
        t->valoff[l] = (int32_t)k - (int32_t)code;
        for (i = 0; i < count[l]; i++, k++, code++) {
            if (l <= DCTVOL_HUFF_LUT_BITS) {
                unsigned shift = DCTVOL_HUFF_LUT_BITS - l;
                unsigned e = (l << 9) | t->sym[k];
                unsigned j = code << shift, end = (code + 1) << shift;
                for (; j < end; j++)
                    t->lut[j] = (uint16_t)e;
            }
        }
        t->maxcode[l] = count[l] ? (int32_t)code - 1 : -1;
    }
    t->maxcode[DCTVOL_HUFF_MAXLEN + 1] = -1;
    t->nsym = (uint16_t)n;
    t->max_symbol = (uint16_t)nsym;
    if (used != NULL)
        *used = 32 + 2 * (size_t)n;
    return 0;
}

unsigned dctvol__huff_decode_slow(const dctvol__huff_table *t, uint32_t bits16)
{
    unsigned l;

    for (l = DCTVOL_HUFF_LUT_BITS + 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        int32_t c = (int32_t)(bits16 >> (DCTVOL_HUFF_MAXLEN - l));
        if (c <= t->maxcode[l])
            return (l << 9) | t->sym[t->valoff[l] + c];
    }
    return 0;
}
