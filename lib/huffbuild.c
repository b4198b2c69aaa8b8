/*
 * huffbuild.c - optimal length-limited Huffman codes (encoder side).
 *
 * Code lengths: the package-merge algorithm of L. L. Larmore and D. S.
 * Hirschberg, "A fast algorithm for optimal length-restricted Huffman codes",
 * J. ACM 37(3), 1990. It gives the minimum of sum(freq * length) over all
 * prefix codes with lengths <= L = DCTVOL_HUFF_MAXLEN = 16, unlike the
 * heuristic length adjustment of ITU T.81 Annex K.2, which is not optimal.
 *
 * With the m used symbols sorted by increasing frequency (the "leaves"):
 *   list[0]  = the leaves (coins of denomination 2^-16),
 *   list[j]  = merge(leaves, packages of list[j-1]), j = 1..15, where the
 *              packages pair consecutive items of list[j-1] (an odd last
 *              item is dropped) and weigh the sum of the pair;
 *   select the 2m - 2 lightest items of list[15] (denomination 2^-1); a
 *   selected package at list[j] selects the two items of list[j-1] it is
 *   made of. The code length of a symbol is the number of lists in which
 *   its leaf is selected.
 * Every list is sorted and every selection is a prefix of its list, so the
 * selected leaves of a list are the k lightest: only the per-list flags
 * "item is a package" are kept (2 KiB) and the lengths are counted at the
 * end. Time O(16 m) after an O(m^2) worst case insertion sort (m <= 512).
 * Stack: about 20 KiB, no heap.
 *
 * Determinism: leaves are sorted by (frequency, symbol value) and a leaf
 * goes before a package of equal weight, so the result depends only on the
 * frequencies. Weights: a list weighs at most 16 times the sum of the
 * frequencies, so sums up to 2^59 cannot overflow 64 bits.
 *
 * Canonical codes and the serialized table follow T.81 Annex C (huffman.h).
 */
#include <stddef.h>
#include <stdint.h>

#include "internal.h"
#include "huffman.h"

#define HB_MAXSUM ((uint64_t)1 << 59)  /* largest accepted sum of frequencies */
#define HB_ITEMS (2 * DCTVOL_AC_SYMBOLS) /* items of one list: at most 2m - 1 */

int dctvol__huff_lengths(const uint64_t *freq, unsigned nsym, uint8_t *len)
{
    uint16_t leaf[DCTVOL_AC_SYMBOLS];
    uint64_t wbuf[2][HB_ITEMS];
    uint32_t ispkg[DCTVOL_HUFF_MAXLEN][HB_ITEMS / 32];
    unsigned size[DCTVOL_HUFF_MAXLEN];
    unsigned m, i, j, sel;
    uint64_t sum = 0;

    if (len == NULL || nsym > DCTVOL_AC_SYMBOLS)
        return DCTVOL_E_ARG;
    for (i = 0; i < nsym; i++)
        len[i] = 0;
    if (freq == NULL)
        return nsym == 0 ? 0 : DCTVOL_E_ARG;

    /* the used symbols, stably sorted by frequency (ties: symbol value) */
    m = 0;
    for (i = 0; i < nsym; i++) {
        uint64_t f = freq[i];
        if (f == 0)
            continue;
        if (f > HB_MAXSUM - sum)
            return DCTVOL_E_ARG;
        sum += f;
        j = m++;
        while (j > 0 && freq[leaf[j - 1]] > f) {
            leaf[j] = leaf[j - 1];
            j--;
        }
        leaf[j] = (uint16_t)i;
    }
    if (m == 0)
        return 0;
    if (m == 1) {
        len[leaf[0]] = 1;
        return 0;
    }

    /* list[0]: the leaves */
    for (i = 0; i < m; i++)
        wbuf[0][i] = freq[leaf[i]];
    for (i = 0; i < HB_ITEMS / 32; i++)
        ispkg[0][i] = 0;
    size[0] = m;

    /* list[j] = merge(leaves, packages of list[j-1]) */
    for (j = 1; j < DCTVOL_HUFF_MAXLEN; j++) {
        const uint64_t *prev = wbuf[(j - 1) & 1];
        uint64_t *cur = wbuf[j & 1];
        unsigned npkg = size[j - 1] / 2, a = 0, b = 0, n = 0;

        for (i = 0; i < HB_ITEMS / 32; i++)
            ispkg[j][i] = 0;
        while (a < m || b < npkg) {
            uint64_t pw = b < npkg ? prev[2 * b] + prev[2 * b + 1] : 0;
            if (b >= npkg || (a < m && freq[leaf[a]] <= pw)) {
                cur[n++] = freq[leaf[a++]];
            } else {
                ispkg[j][n >> 5] |= 1u << (n & 31);
                cur[n++] = pw;
                b++;
            }
        }
        size[j] = n;
    }

    /* select 2m - 2 items of the top list, follow packages down */
    sel = 2 * m - 2;
    for (j = DCTVOL_HUFF_MAXLEN; j-- > 0;) {
        unsigned leaves = 0, pkgs = 0;
        for (i = 0; i < sel && i < size[j]; i++) {
            if ((ispkg[j][i >> 5] >> (i & 31)) & 1u)
                pkgs++;
            else
                leaves++;
        }
        for (i = 0; i < leaves; i++)
            len[leaf[i]]++;
        sel = 2 * pkgs;
    }
    return 0;
}

void dctvol__huff_codes(const uint8_t *len, unsigned nsym, uint16_t *code)
{
    unsigned count[DCTVOL_HUFF_MAXLEN + 1] = {0};
    unsigned next[DCTVOL_HUFF_MAXLEN + 1];
    unsigned i, l, c = 0;

    for (i = 0; i < nsym; i++)
        if (len[i] >= 1 && len[i] <= DCTVOL_HUFF_MAXLEN)
            count[len[i]]++;
    next[0] = 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        c = (c + count[l - 1]) << 1;
        next[l] = c;
    }
    for (i = 0; i < nsym; i++) {
        l = len[i];
        code[i] = (l >= 1 && l <= DCTVOL_HUFF_MAXLEN) ? (uint16_t)next[l]++ : 0;
    }
}

size_t dctvol__huff_write_table(const uint8_t *len, unsigned nsym, uint8_t *out, size_t cap)
{
    unsigned count[DCTVOL_HUFF_MAXLEN + 1] = {0};
    unsigned i, l, n = 0;
    size_t pos;

    if (len == NULL || out == NULL || nsym > DCTVOL_AC_SYMBOLS)
        return 0;
    for (i = 0; i < nsym; i++) {
        if (len[i] > DCTVOL_HUFF_MAXLEN)
            return 0;
        if (len[i] != 0) {
            count[len[i]]++;
            n++;
        }
    }
    if (cap < 32 + 2 * (size_t)n)
        return 0;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++)
        dctvol__wr16(out + 2 * (l - 1), (uint16_t)count[l]);
    pos = 32;
    for (l = 1; l <= DCTVOL_HUFF_MAXLEN; l++) {
        if (count[l] == 0)
            continue;
        for (i = 0; i < nsym; i++) {
            if (len[i] == l) {
                dctvol__wr16(out + pos, (uint16_t)i);
                pos += 2;
            }
        }
    }
    return pos;
}
