/*
 * test_huffman.c - canonical length-limited Huffman codes: lengths
 * (optimality against independent references), codes, table serialization
 * and parsing, and decoding (fast and slow paths, invalid codes).
 *
 * References used here, written independently of lib/huffbuild.c:
 *  - unlimited Huffman (two lightest merged, O(m^2)): its cost, when its
 *    depth is <= 16, must equal the package-merge cost;
 *  - an exact dynamic program over depths for the length-limited optimum
 *    (lengths of an optimal code are monotone in the sorted weights).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "internal.h"
#include "huffman.h"

/* ---- helpers ------------------------------------------------------------ */

static uint64_t rng_state = 0x9E3779B97F4A7C15u;

static uint64_t rnd(void)
{
    /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Du;
}

static unsigned rnd_below(unsigned n)
{
    return (unsigned)(rnd() % n);
}

/* Kraft sum scaled by 2^16. */
static uint64_t kraft16(const uint8_t *len, unsigned nsym)
{
    uint64_t k = 0;
    unsigned i;
    for (i = 0; i < nsym; i++)
        if (len[i])
            k += (uint64_t)1 << (16 - len[i]);
    return k;
}

static uint64_t cost(const uint64_t *freq, const uint8_t *len, unsigned nsym)
{
    uint64_t c = 0;
    unsigned i;
    for (i = 0; i < nsym; i++)
        c += freq[i] * len[i];
    return c;
}

/* Unlimited Huffman: cost (sum of merged weights) and maximum depth. */
static uint64_t huffman_cost(const uint64_t *freq, unsigned nsym, unsigned *maxdepth)
{
    uint64_t w[DCTVOL_AC_SYMBOLS];
    unsigned d[DCTVOL_AC_SYMBOLS];
    unsigned m = 0, i;
    uint64_t c = 0;

    for (i = 0; i < nsym; i++)
        if (freq[i]) {
            w[m] = freq[i];
            d[m++] = 0;
        }
    *maxdepth = m == 1 ? 1 : 0;
    if (m == 1)
        return w[0];
    while (m > 1) {
        unsigned a = 0, b = 1, t;
        if (w[b] < w[a]) {
            a = 1;
            b = 0;
        }
        for (i = 2; i < m; i++) {
            if (w[i] < w[a]) {
                b = a;
                a = i;
            } else if (w[i] < w[b]) {
                b = i;
            }
        }
        c += w[a] + w[b];
        w[a] += w[b];
        d[a] = (d[a] > d[b] ? d[a] : d[b]) + 1;
        if (d[a] > *maxdepth)
            *maxdepth = d[a];
        t = m - 1;
        w[b] = w[t];
        d[b] = d[t];
        m = t;
    }
    return c;
}

/*
 * Exact optimum of sum(w * len) with len <= limit, by dynamic programming.
 * Weights sorted decreasing; at each depth some of the heaviest remaining
 * leaves end, the other open nodes split. State: (depth, placed, open).
 * Cost is counted as the weight of the leaves still unplaced per level.
 */
#define DP_MAX 80
static uint64_t dp_memo[DCTVOL_HUFF_MAXLEN + 2][DP_MAX + 1][DP_MAX + 1];
static unsigned char dp_done[DCTVOL_HUFF_MAXLEN + 2][DP_MAX + 1][DP_MAX + 1];
static uint64_t dp_rest[DP_MAX + 1]; /* weight of leaves i..m-1 */
static unsigned dp_m, dp_limit;

static uint64_t dp(unsigned depth, unsigned placed, unsigned open)
{
    uint64_t best = UINT64_MAX;
    unsigned k;

    if (placed == dp_m)
        return open == 0 ? 0 : UINT64_MAX;
    if (open == 0 || open > dp_m - placed || depth > dp_limit)
        return UINT64_MAX;
    if (dp_done[depth][placed][open])
        return dp_memo[depth][placed][open];
    for (k = 0; k <= open && placed + k <= dp_m; k++) {
        unsigned r = open - k;
        uint64_t sub;
        if (depth == 0 && k > 0)
            break; /* the root is no leaf when m >= 2 */
        if (r == 0) {
            sub = placed + k == dp_m ? 0 : UINT64_MAX;
        } else {
            if (depth + 1 > dp_limit || 2 * r > dp_m - placed - k)
                continue;
            sub = dp(depth + 1, placed + k, 2 * r);
            if (sub != UINT64_MAX)
                sub += dp_rest[placed + k];
        }
        if (sub < best)
            best = sub;
    }
    dp_done[depth][placed][open] = 1;
    dp_memo[depth][placed][open] = best;
    return best;
}

static uint64_t limited_optimum(const uint64_t *freq, unsigned nsym, unsigned limit)
{
    uint64_t w[DP_MAX];
    unsigned m = 0, i, j;

    for (i = 0; i < nsym; i++) {
        if (!freq[i])
            continue;
        assert_true(m < DP_MAX);
        for (j = m++; j > 0 && w[j - 1] < freq[i]; j--)
            w[j] = w[j - 1];
        w[j] = freq[i];
    }
    if (m == 1)
        return w[0];
    dp_rest[m] = 0;
    for (i = m; i-- > 0;)
        dp_rest[i] = dp_rest[i + 1] + w[i];
    dp_m = m;
    dp_limit = limit;
    memset(dp_done, 0, sizeof dp_done);
    return dp(0, 0, 1);
}

/* Lengths of freq, with every property of the contract checked. */
static void build_checked(const uint64_t *freq, unsigned nsym, uint8_t *len)
{
    unsigned i, m = 0, j;

    assert_int_equal(dctvol__huff_lengths(freq, nsym, len), 0);
    for (i = 0; i < nsym; i++) {
        assert_true(len[i] <= DCTVOL_HUFF_MAXLEN);
        assert_true((freq[i] == 0) == (len[i] == 0));
        m += freq[i] != 0;
    }
    if (m >= 2)
        assert_true(kraft16(len, nsym) == 65536);
    else if (m == 1)
        assert_true(kraft16(len, nsym) == 32768);
    /* monotone, ties by symbol: higher frequency never longer; equal
     * frequency: the lower symbol value is never shorter */
    for (i = 0; i < nsym; i++)
        for (j = 0; j < nsym; j++)
            if (freq[i] && freq[j]) {
                if (freq[i] > freq[j])
                    assert_true(len[i] <= len[j]);
                if (freq[i] == freq[j] && i < j)
                    assert_true(len[i] >= len[j]);
            }
}

/* Serialize len and parse it back into t. */
static void table_of(const uint8_t *len, unsigned nsym, dctvol__huff_table *t)
{
    uint8_t buf[DCTVOL__TABLE_MAX + 8];
    size_t n, used = 0;
    unsigned i, m = 0;

    for (i = 0; i < nsym; i++)
        m += len[i] != 0;
    n = dctvol__huff_write_table(len, nsym, buf, sizeof buf);
    assert_int_equal(n, 32 + 2 * m);
    assert_int_equal(dctvol__huff_parse(t, buf, n, nsym, &used), 0);
    assert_int_equal(used, n);
    assert_int_equal(t->nsym, m);
    assert_int_equal(t->max_symbol, nsym);
}

/* Decode every 16-bit pattern and compare with a direct prefix search of
 * the canonical codes: covers the LUT, the slow path and invalid codes. */
static void check_exhaustive(const uint8_t *len, unsigned nsym, const dctvol__huff_table *t)
{
    uint16_t code[DCTVOL_AC_SYMBOLS];
    uint32_t pat;

    dctvol__huff_codes(len, nsym, code);
    for (pat = 0; pat < 65536; pat++) {
        uint8_t bytes[2];
        dctvol__bitreader br;
        int want = -1, got;
        unsigned wantlen = 0, i;

        for (i = 0; i < nsym; i++) {
            if (len[i] && (pat >> (16 - len[i])) == code[i]) {
                assert_int_equal(want, -1); /* prefix-free */
                want = (int)i;
                wantlen = len[i];
            }
        }
        bytes[0] = (uint8_t)(pat >> 8);
        bytes[1] = (uint8_t)pat;
        dctvol__br_init(&br, bytes, bytes + 2, NULL, NULL);
        dctvol__br_fill(&br);
        got = dctvol__huff_decode(&br, t);
        assert_int_equal(got, want);
        if (want >= 0)
            assert_int_equal(br.nbits, 64 - wantlen);
        else
            assert_int_equal(br.nbits, 64);
    }
}

/* Encode nsyms symbols drawn by draw() with their amplitude bits, decode,
 * compare. Returns the number of coded symbols longer than the LUT bits. */
#define RT_MAX 200000
static uint16_t rt_syms[RT_MAX];
static uint32_t rt_amps[RT_MAX];
static uint8_t rt_buf[RT_MAX * 8 + 64];

static unsigned round_trip(const uint16_t *syms, unsigned n, unsigned nsym, int ac)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS] = {0};
    uint8_t len[DCTVOL_AC_SYMBOLS];
    uint16_t code[DCTVOL_AC_SYMBOLS];
    dctvol__huff_table t;
    dctvol__bitwriter bw;
    dctvol__bitreader br;
    unsigned i, longcodes = 0;
    size_t bytes;

    for (i = 0; i < n; i++)
        freq[syms[i]]++;
    build_checked(freq, nsym, len);
    dctvol__huff_codes(len, nsym, code);
    table_of(len, nsym, &t);

    dctvol__bw_init(&bw, rt_buf, sizeof rt_buf);
    for (i = 0; i < n; i++) {
        unsigned size = ac ? (syms[i] & 31u) : syms[i];
        dctvol__bw_put(&bw, code[syms[i]], len[syms[i]]);
        rt_amps[i] = size ? (uint32_t)(rnd() & ((1u << size) - 1u)) : 0;
        dctvol__bw_put(&bw, rt_amps[i], size);
        longcodes += len[syms[i]] > DCTVOL_HUFF_LUT_BITS;
    }
    dctvol__bw_align(&bw);
    assert_false(bw.overflow);
    bytes = (size_t)(bw.p - rt_buf);

    dctvol__br_init(&br, rt_buf, rt_buf + bytes, NULL, NULL);
    for (i = 0; i < n; i++) {
        unsigned size;
        int s;
        dctvol__br_fill(&br);
        s = dctvol__huff_decode(&br, &t);
        assert_int_equal(s, syms[i]);
        size = ac ? ((unsigned)s & 31u) : (unsigned)s;
        assert_int_equal(dctvol__br_get(&br, size), rt_amps[i]);
    }
    assert_false(dctvol__br_overrun(&br));
    /* only the padding of the last byte is left */
    assert_true((uint64_t)(br.end - br.p) * 8u + br.nbits < (uint64_t)br.pad_bytes * 8u + 8u);
    return longcodes;
}

/* AC symbol with size <= 24 and run <= 15 from arbitrary numbers. */
static uint16_t ac_sym(unsigned run, unsigned size)
{
    if (run > 15)
        run = 15;
    if (size > DCTVOL_MAX_SIZE)
        size = DCTVOL_MAX_SIZE;
    return (uint16_t)((run << 5) | size);
}

/* ---- code lengths --------------------------------------------------------- */

static void test_lengths_trivial(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS] = {0};
    uint8_t len[DCTVOL_AC_SYMBOLS];
    unsigned i;
    (void)state;

    memset(len, 0xAA, sizeof len);
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS, len), 0);
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        assert_int_equal(len[i], 0);

    freq[0x1E0] = 12345;
    memset(len, 0xAA, sizeof len);
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS, len), 0);
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        assert_int_equal(len[i], i == 0x1E0 ? 1 : 0);

    freq[3] = 1;
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS, len), 0);
    assert_int_equal(len[3], 1);
    assert_int_equal(len[0x1E0], 1);

    /* ties by symbol value: three equal symbols, the highest gets 1 bit */
    memset(freq, 0, sizeof freq);
    freq[4] = freq[5] = freq[6] = 7;
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_DC_SYMBOLS, len), 0);
    assert_int_equal(len[4], 2);
    assert_int_equal(len[5], 2);
    assert_int_equal(len[6], 1);

    /* golden: of two optimal codes for {2,1,2,1} the flatter one (a leaf
     * goes before a package of equal weight); guards the encoder output */
    memset(freq, 0, sizeof freq);
    freq[0] = 2;
    freq[1] = 1;
    freq[2] = 2;
    freq[3] = 1;
    assert_int_equal(dctvol__huff_lengths(freq, 4, len), 0);
    for (i = 0; i < 4; i++)
        assert_int_equal(len[i], 2);

    assert_int_equal(dctvol__huff_lengths(freq, 0, len), 0);
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS + 1, len), DCTVOL_E_ARG);
    assert_int_equal(dctvol__huff_lengths(freq, 4, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol__huff_lengths(NULL, 4, len), DCTVOL_E_ARG);
}

static void test_lengths_fibonacci(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    unsigned m, i, depth, maxlen;
    (void)state;

    /* Fibonacci weights give an unlimited Huffman depth of m - 1. */
    for (m = 18; m <= 70; m += 4) {
        memset(freq, 0, sizeof freq);
        freq[0] = 1;
        freq[1] = 1;
        for (i = 2; i < m; i++)
            freq[i] = freq[i - 1] + freq[i - 2];
        huffman_cost(freq, m, &depth);
        assert_true(depth > DCTVOL_HUFF_MAXLEN);
        build_checked(freq, DCTVOL_AC_SYMBOLS, len);
        maxlen = 0;
        for (i = 0; i < m; i++)
            if (len[i] > maxlen)
                maxlen = len[i];
        assert_int_equal(maxlen, DCTVOL_HUFF_MAXLEN);
        assert_true(cost(freq, len, m) == limited_optimum(freq, m, DCTVOL_HUFF_MAXLEN));
    }
    /* the same, scattered over the AC alphabet and reversed */
    memset(freq, 0, sizeof freq);
    {
        uint64_t a = 1, b = 2;
        for (i = 0; i < 40; i++) {
            uint64_t c = a + b;
            freq[511 - 13 * i] = a;
            a = b;
            b = c;
        }
    }
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    assert_true(cost(freq, len, DCTVOL_AC_SYMBOLS) ==
                limited_optimum(freq, DCTVOL_AC_SYMBOLS, DCTVOL_HUFF_MAXLEN));
}

static void test_lengths_optimal_random(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    unsigned iter, i, depth, nsym, binding = 0, free_ = 0;
    (void)state;

    for (iter = 0; iter < 400; iter++) {
        unsigned kind = iter % 5;
        nsym = (iter & 1) ? DCTVOL_AC_SYMBOLS : DCTVOL_DC_SYMBOLS;
        for (i = 0; i < nsym; i++) {
            switch (kind) {
            case 0: /* uniform random, some zeros */
                freq[i] = rnd_below(4) ? 1 + rnd_below(1000) : 0;
                break;
            case 1: /* geometric-ish: heavy skew */
                freq[i] = rnd_below(3) ? ((uint64_t)1 << rnd_below(40)) + rnd_below(7) : 0;
                break;
            case 2: /* few symbols */
                freq[i] = rnd_below(nsym) < 5 ? 1 + rnd_below(50) : 0;
                break;
            case 3: /* Zipf-like */
                freq[i] = rnd_below(2) ? 1000000u / (1 + rnd_below(nsym)) : 0;
                break;
            default: /* all equal */
                freq[i] = 77;
                break;
            }
        }
        build_checked(freq, nsym, len);
        {
            uint64_t hc = huffman_cost(freq, nsym, &depth);
            unsigned m = 0;
            for (i = 0; i < nsym; i++)
                m += freq[i] != 0;
            if (m >= 2 && depth <= DCTVOL_HUFF_MAXLEN) {
                assert_true(cost(freq, len, nsym) == hc);
                free_++;
            } else if (m >= 2) {
                /* this Huffman tree is too deep (another optimal one may
                 * not be): the limited cost is >= */
                assert_true(cost(freq, len, nsym) >= hc);
                if (m <= DP_MAX)
                    assert_true(cost(freq, len, nsym) ==
                                limited_optimum(freq, nsym, DCTVOL_HUFF_MAXLEN));
                binding++;
            }
        }
    }
    assert_true(free_ > 100);
    assert_true(binding > 10);

    /* the DP reference itself agrees with Huffman when the limit is loose */
    for (iter = 0; iter < 50; iter++) {
        for (i = 0; i < 30; i++)
            freq[i] = 1 + rnd_below(100000);
        huffman_cost(freq, 30, &depth);
        assert_true(depth <= DCTVOL_HUFF_MAXLEN);
        assert_true(limited_optimum(freq, 30, DCTVOL_HUFF_MAXLEN) == huffman_cost(freq, 30, &depth));
    }
}

static void test_lengths_all_512(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    unsigned i, depth;
    (void)state;

    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = 5;
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        assert_int_equal(len[i], 9);

    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = (1u << 16) + rnd_below(1u << 20);
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    assert_true(cost(freq, len, DCTVOL_AC_SYMBOLS) == huffman_cost(freq, DCTVOL_AC_SYMBOLS, &depth));
    assert_true(depth <= DCTVOL_HUFF_MAXLEN);

    /* steep: 2^i, limit binds, every symbol used */
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = (uint64_t)1 << (i % 48);
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
}

static void test_lengths_2_48(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    const uint64_t big = (uint64_t)1 << 48;
    unsigned i, depth;
    (void)state;

    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = big - i;
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    assert_true(cost(freq, len, DCTVOL_AC_SYMBOLS) == huffman_cost(freq, DCTVOL_AC_SYMBOLS, &depth));

    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = i < 3 ? big : 1;
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);

    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = rnd_below(2) ? big - rnd_below(1000) : 1 + (rnd() & (big - 1));
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    huffman_cost(freq, DCTVOL_AC_SYMBOLS, &depth);
    if (depth <= DCTVOL_HUFF_MAXLEN)
        assert_true(cost(freq, len, DCTVOL_AC_SYMBOLS) ==
                    huffman_cost(freq, DCTVOL_AC_SYMBOLS, &depth));

    /* powers of two up to 2^48 over 49 symbols: the limit binds */
    memset(freq, 0, sizeof freq);
    for (i = 0; i <= 48; i++)
        freq[i * 10] = (uint64_t)1 << i;
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    assert_true(cost(freq, len, DCTVOL_AC_SYMBOLS) ==
                limited_optimum(freq, DCTVOL_AC_SYMBOLS, DCTVOL_HUFF_MAXLEN));

    /* sum 2^59 is the limit */
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = (uint64_t)1 << 50;
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    freq[0]++;
    assert_int_equal(dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS, len), DCTVOL_E_ARG);
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        assert_int_equal(len[i], 0);
    freq[0] = UINT64_MAX;
    assert_int_equal(dctvol__huff_lengths(freq, 2, len), DCTVOL_E_ARG);
}

/* ---- codes and tables ----------------------------------------------------- */

static void test_codes_canonical(void **state)
{
    /* T.81 Annex K.3 Table K.3 (luminance DC): counts 0 1 5 1 1 1 1 1 1,
     * symbols 0..11 in order: codes 00, 010, 011, 100, 101, 110, 1110, ... */
    static const uint8_t len[12] = {2, 3, 3, 3, 3, 3, 4, 5, 6, 7, 8, 9};
    static const uint16_t want[12] = {0x0, 0x2, 0x3, 0x4, 0x5, 0x6, 0xE, 0x1E, 0x3E, 0x7E, 0xFE, 0x1FE};
    uint16_t code[12];
    uint8_t buf[64];
    unsigned i;
    (void)state;

    dctvol__huff_codes(len, 12, code);
    for (i = 0; i < 12; i++)
        assert_int_equal(code[i], want[i]);

    assert_int_equal(dctvol__huff_write_table(len, 12, buf, sizeof buf), 32 + 24);
    assert_int_equal(dctvol__rd16(buf + 0), 0);
    assert_int_equal(dctvol__rd16(buf + 2), 1);
    assert_int_equal(dctvol__rd16(buf + 4), 5);
    assert_int_equal(dctvol__rd16(buf + 16), 1);
    assert_int_equal(dctvol__rd16(buf + 18), 0);
    for (i = 0; i < 12; i++)
        assert_int_equal(dctvol__rd16(buf + 32 + 2 * i), i);
    assert_int_equal(dctvol__huff_write_table(len, 12, buf, 55), 0);
    assert_int_equal(dctvol__huff_write_table(len, 12, buf, 56), 56);

    /* order is (length, symbol), not symbol */
    {
        static const uint8_t l2[5] = {3, 1, 3, 0, 2};
        uint16_t c2[5];
        dctvol__huff_codes(l2, 5, c2);
        assert_int_equal(c2[1], 0x0);
        assert_int_equal(c2[4], 0x2);
        assert_int_equal(c2[0], 0x6);
        assert_int_equal(c2[2], 0x7);
        assert_int_equal(c2[3], 0);
        assert_int_equal(dctvol__huff_write_table(l2, 5, buf, sizeof buf), 32 + 8);
        assert_int_equal(dctvol__rd16(buf + 32), 1);
        assert_int_equal(dctvol__rd16(buf + 34), 4);
        assert_int_equal(dctvol__rd16(buf + 36), 0);
        assert_int_equal(dctvol__rd16(buf + 38), 2);
    }
    {
        uint8_t bad[2] = {17, 1};
        assert_int_equal(dctvol__huff_write_table(bad, 2, buf, sizeof buf), 0);
    }
}

static size_t put_table(uint8_t *buf, const unsigned *counts, const unsigned *syms)
{
    unsigned l, n = 0;
    for (l = 0; l < 16; l++) {
        dctvol__wr16(buf + 2 * l, (uint16_t)counts[l]);
        n += counts[l];
    }
    for (l = 0; l < n; l++)
        dctvol__wr16(buf + 32 + 2 * l, (uint16_t)syms[l]);
    return 32 + 2 * (size_t)n;
}

static void test_parse_bad(void **state)
{
    uint8_t buf[DCTVOL__TABLE_MAX + 64];
    dctvol__huff_table t;
    unsigned counts[16], syms[DCTVOL_AC_SYMBOLS + 8], i;
    size_t n, used = 12345;
    (void)state;

    memset(counts, 0, sizeof counts);
    memset(buf, 0, sizeof buf);
    /* shorter than 32 */
    assert_int_equal(dctvol__huff_parse(&t, buf, 31, 32, &used), DCTVOL_E_HUFF_TABLE);
    assert_int_equal(dctvol__huff_parse(&t, buf, 0, 32, &used), DCTVOL_E_HUFF_TABLE);
    /* n == 0 */
    assert_int_equal(dctvol__huff_parse(&t, buf, 32, 32, &used), DCTVOL_E_HUFF_TABLE);
    assert_int_equal(used, 12345);

    /* valid: 2 symbols of length 1 */
    counts[0] = 2;
    syms[0] = 3;
    syms[1] = 9;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), 0);
    assert_int_equal(used, 36);
    /* shorter than 32 + 2n */
    assert_int_equal(dctvol__huff_parse(&t, buf, n - 1, 32, &used), DCTVOL_E_HUFF_TABLE);
    /* symbol >= nsym */
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 9, &used), DCTVOL_E_HUFF_TABLE);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 10, &used), 0);
    /* duplicate within a length, and out of order */
    syms[1] = 3;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), DCTVOL_E_HUFF_TABLE);
    syms[0] = 9;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), DCTVOL_E_HUFF_TABLE);
    /* duplicate across lengths */
    counts[0] = 1;
    counts[1] = 1;
    syms[0] = 5;
    syms[1] = 5;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), DCTVOL_E_HUFF_TABLE);
    syms[1] = 4; /* decreasing across lengths is fine */
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), 0);

    /* overfull: three codes of length 1 */
    memset(counts, 0, sizeof counts);
    counts[0] = 3;
    for (i = 0; i < 3; i++)
        syms[i] = i;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), DCTVOL_E_HUFF_TABLE);
    /* overfull by one code of length 16 after a complete code */
    memset(counts, 0, sizeof counts);
    counts[0] = 1;
    counts[1] = 1;
    counts[2] = 2;
    counts[15] = 1;
    for (i = 0; i < 5; i++)
        syms[i] = i;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), DCTVOL_E_HUFF_TABLE);
    counts[15] = 0; /* complete: fine */
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 32, &used), 0);
    /* 512 codes of length 9 is complete; 513 is more than nsym */
    memset(counts, 0, sizeof counts);
    counts[8] = 512;
    for (i = 0; i < 512; i++)
        syms[i] = i;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 512, &used), 0);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 511, &used), DCTVOL_E_HUFF_TABLE);
    counts[8] = 513;
    syms[512] = 0;
    n = put_table(buf, counts, syms);
    assert_int_equal(dctvol__huff_parse(&t, buf, n, 512, &used), DCTVOL_E_HUFF_TABLE);
    /* huge counts (n overflow attempts) */
    for (i = 0; i < 16; i++)
        dctvol__wr16(buf + 2 * i, 0xFFFF);
    assert_int_equal(dctvol__huff_parse(&t, buf, sizeof buf, 512, &used), DCTVOL_E_HUFF_TABLE);
    /* a count of 2^16 - 1 at length 16 alone: n > nsym */
    memset(buf, 0, 32);
    dctvol__wr16(buf + 30, 0xFFFF);
    assert_int_equal(dctvol__huff_parse(&t, buf, sizeof buf, 512, &used), DCTVOL_E_HUFF_TABLE);

    /* after a failure the table decodes nothing */
    {
        uint8_t ones[8];
        dctvol__bitreader br;
        memset(ones, 0, sizeof ones);
        dctvol__br_init(&br, ones, ones + sizeof ones, NULL, NULL);
        dctvol__br_fill(&br);
        assert_int_equal(dctvol__huff_decode(&br, &t), -1);
        assert_int_equal(t.nsym, 0);
    }

    /* arguments */
    assert_int_equal(dctvol__huff_parse(NULL, buf, 64, 32, &used), DCTVOL_E_ARG);
    assert_int_equal(dctvol__huff_parse(&t, NULL, 64, 32, &used), DCTVOL_E_ARG);
    assert_int_equal(dctvol__huff_parse(&t, buf, 64, 0, &used), DCTVOL_E_ARG);
    assert_int_equal(dctvol__huff_parse(&t, buf, 64, 513, &used), DCTVOL_E_ARG);
}

static void test_parse_truncated(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    uint8_t buf[DCTVOL__TABLE_MAX + 16];
    dctvol__huff_table t;
    unsigned i, nsym, round;
    size_t n, cut, used;
    (void)state;

    for (round = 0; round < 3; round++) {
        nsym = round == 0 ? DCTVOL_DC_SYMBOLS : DCTVOL_AC_SYMBOLS;
        for (i = 0; i < nsym; i++)
            freq[i] = round == 2 || rnd_below(3) ? 1 + rnd_below(100000) : 0;
        build_checked(freq, nsym, len);
        n = dctvol__huff_write_table(len, nsym, buf, sizeof buf);
        assert_true(n > 32);
        if (round == 2)
            assert_int_equal(n, DCTVOL__TABLE_MAX);
        memset(buf + n, 0xEE, sizeof buf - n); /* trailing bytes are not read */
        for (cut = 0; cut < n; cut++)
            assert_int_equal(dctvol__huff_parse(&t, buf, cut, nsym, &used), DCTVOL_E_HUFF_TABLE);
        assert_int_equal(dctvol__huff_parse(&t, buf, n, nsym, &used), 0);
        assert_int_equal(used, n);
        assert_int_equal(dctvol__huff_parse(&t, buf, sizeof buf, nsym, &used), 0);
        assert_int_equal(used, n);
        assert_int_equal(dctvol__huff_parse(&t, buf, n, nsym, NULL), 0);
    }
}

static void test_parse_lut(void **state)
{
    static const uint8_t len[4] = {1, 2, 3, 0};
    dctvol__huff_table t;
    unsigned i;
    (void)state;

    table_of(len, 4, &t);
    /* codes 0 -> sym 0, 10 -> sym 1, 110 -> sym 2, 111 invalid */
    for (i = 0; i < (1u << DCTVOL_HUFF_LUT_BITS); i++) {
        unsigned top3 = i >> (DCTVOL_HUFF_LUT_BITS - 3);
        unsigned want = top3 < 4 ? (1u << 9) | 0 : top3 < 6 ? (2u << 9) | 1 : top3 == 6 ? (3u << 9) | 2 : 0;
        assert_int_equal(t.lut[i], want);
    }
    assert_int_equal(t.maxcode[1], 0);
    assert_int_equal(t.maxcode[2], 2);
    assert_int_equal(t.maxcode[3], 6);
    assert_int_equal(t.maxcode[4], -1);
    assert_int_equal(t.maxcode[16], -1);
}

/* ---- decoding ------------------------------------------------------------ */

static void test_decode_exhaustive(void **state)
{
    uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    dctvol__huff_table t;
    unsigned i;
    (void)state;

    /* complete, with long codes: 2^-i weights over 20 symbols */
    memset(freq, 0, sizeof freq);
    for (i = 0; i < 20; i++)
        freq[i * 7] = (uint64_t)1 << (20 - i);
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    table_of(len, DCTVOL_AC_SYMBOLS, &t);
    check_exhaustive(len, DCTVOL_AC_SYMBOLS, &t);

    /* incomplete: drop the longest codes of that code (one of each length
     * 16 removed leaves a hole at the end of the code space) */
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        if (len[i] == 16) {
            len[i] = 0;
            break;
        }
    table_of(len, DCTVOL_AC_SYMBOLS, &t);
    check_exhaustive(len, DCTVOL_AC_SYMBOLS, &t);

    /* incomplete in the LUT range and in the slow range */
    {
        uint8_t l2[DCTVOL_DC_SYMBOLS] = {0};
        l2[0] = 2;
        l2[1] = 2;
        l2[5] = 3;
        l2[7] = 12;
        l2[9] = 14;
        l2[10] = 16;
        l2[31] = 16;
        table_of(l2, DCTVOL_DC_SYMBOLS, &t);
        check_exhaustive(l2, DCTVOL_DC_SYMBOLS, &t);
    }
    /* a single symbol: code 0, pattern 1... invalid */
    {
        uint8_t l3[DCTVOL_DC_SYMBOLS] = {0};
        l3[17] = 1;
        table_of(l3, DCTVOL_DC_SYMBOLS, &t);
        check_exhaustive(l3, DCTVOL_DC_SYMBOLS, &t);
    }
    /* all 512 symbols, random lengths */
    for (i = 0; i < DCTVOL_AC_SYMBOLS; i++)
        freq[i] = 1 + (rnd() & ((1u << rnd_below(24)) - 1u));
    build_checked(freq, DCTVOL_AC_SYMBOLS, len);
    table_of(len, DCTVOL_AC_SYMBOLS, &t);
    check_exhaustive(len, DCTVOL_AC_SYMBOLS, &t);
}

static void test_decode_invalid_stream(void **state)
{
    uint8_t len[DCTVOL_AC_SYMBOLS] = {0};
    uint16_t code[DCTVOL_AC_SYMBOLS];
    uint8_t buf[64];
    dctvol__huff_table t;
    dctvol__bitwriter bw;
    dctvol__bitreader br;
    unsigned i;
    (void)state;

    /* EOB 00, (0,1) 01, ZRL 10, (1,1) 110000000000000 (15 bits): every
     * other pattern starting 11 is a hole */
    len[0x000] = 2;
    len[0x1E0] = 2;
    len[0x001] = 2;
    len[0x021] = 15;
    dctvol__huff_codes(len, DCTVOL_AC_SYMBOLS, code);
    table_of(len, DCTVOL_AC_SYMBOLS, &t);

    dctvol__bw_init(&bw, buf, sizeof buf);
    dctvol__bw_put(&bw, code[0x000], 2);
    dctvol__bw_put(&bw, code[0x021], 15);
    dctvol__bw_put(&bw, 1, 1); /* amplitude bit */
    dctvol__bw_put(&bw, code[0x1E0], 2);
    dctvol__bw_put(&bw, 0x7, 3); /* 111 then 1: no code */
    dctvol__bw_put(&bw, 0xFFFF, 16);
    dctvol__bw_align(&bw);

    dctvol__br_init(&br, buf, bw.p, NULL, NULL);
    dctvol__br_fill(&br);
    assert_int_equal(dctvol__huff_decode(&br, &t), 0x000);
    assert_int_equal(dctvol__huff_decode(&br, &t), 0x021);
    assert_int_equal(dctvol__br_get(&br, 1), 1);
    assert_int_equal(dctvol__huff_decode(&br, &t), 0x1E0);
    i = br.nbits;
    assert_int_equal(dctvol__huff_decode(&br, &t), -1);
    assert_int_equal(br.nbits, i);
    assert_int_equal(dctvol__huff_decode(&br, &t), -1);

    /* random garbage through an incomplete table: every result is -1 or a
     * used symbol, and each decoded code consumed its length */
    for (i = 0; i < sizeof buf; i++)
        buf[i] = (uint8_t)rnd();
    dctvol__br_init(&br, buf, buf + sizeof buf, NULL, NULL);
    for (i = 0; i < 100; i++) {
        unsigned before;
        int s;
        dctvol__br_fill(&br);
        before = br.nbits;
        s = dctvol__huff_decode(&br, &t);
        if (s < 0) {
            assert_int_equal(br.nbits, before);
            dctvol__br_skip(&br, 1);
        } else {
            assert_true(len[s] != 0);
            assert_int_equal(before - br.nbits, len[s]);
        }
    }
}

static void test_round_trips(void **state)
{
    unsigned dist, i, n, longtotal = 0;
    (void)state;

    for (dist = 0; dist < 12; dist++) {
        n = dist < 6 ? RT_MAX : 5000 + rnd_below(20000);
        for (i = 0; i < n; i++) {
            unsigned run, size;
            switch (dist % 6) {
            case 0: /* realistic AC: ~10% EOB, short runs, small sizes */
                if (rnd_below(10) == 0) {
                    rt_syms[i] = 0x000;
                    break;
                }
                run = 0;
                while (run < 15 && rnd_below(3) == 0)
                    run++;
                size = 1;
                while (size < 24 && rnd_below(2) == 0)
                    size++;
                rt_syms[i] = ac_sym(run, size);
                if (rnd_below(200) == 0)
                    rt_syms[i] = 0x1E0;
                break;
            case 1: /* uniform over the whole AC alphabet (size 0 only
                     * for EOB and ZRL) */
                run = rnd_below(16);
                size = rnd_below(25);
                if (size == 0)
                    run = rnd_below(2) ? 15 : 0;
                rt_syms[i] = ac_sym(run, size);
                break;
            case 2: /* very skewed AC: long codes, slow path */
                size = 1;
                while (size < 24 && rnd_below(4) != 0)
                    size++;
                run = 0;
                while (run < 15 && rnd_below(4) != 0)
                    run++;
                rt_syms[i] = ac_sym(run, size);
                break;
            case 3: /* two symbols */
                rt_syms[i] = rnd_below(100) ? 0x001 : 0x000;
                break;
            case 4: /* one symbol */
                rt_syms[i] = 0x000;
                break;
            default: /* every symbol value, uniform (symbol sizes 0..31
                      * as amplitude bits: fine for the test) */
                rt_syms[i] = (uint16_t)rnd_below(DCTVOL_AC_SYMBOLS);
                break;
            }
        }
        longtotal += round_trip(rt_syms, n, DCTVOL_AC_SYMBOLS, 1);
    }
    assert_true(longtotal > 0); /* slow path exercised */

    /* DC alphabet: sizes 0..24, geometric and uniform */
    for (dist = 0; dist < 4; dist++) {
        n = 50000;
        for (i = 0; i < n; i++) {
            unsigned size = 0;
            if (dist & 1) {
                size = rnd_below(25);
            } else {
                while (size < 24 && rnd_below(dist ? 8 : 2) != 0)
                    size++;
            }
            rt_syms[i] = (uint16_t)size;
        }
        round_trip(rt_syms, n, DCTVOL_DC_SYMBOLS, 0);
    }
}

static void test_round_trip_long_codes(void **state)
{
    unsigned i, n = 0, k, longc;
    (void)state;

    /* symbol k appears ~2^(19-k) times: lengths run up to 16 */
    for (k = 0; k < 20; k++) {
        unsigned reps = (1u << (19 - k)) / 8 + 1;
        for (i = 0; i < reps; i++)
            rt_syms[n++] = (uint16_t)(k * 25 + 1);
    }
    for (i = n; i > 1; i--) { /* shuffle */
        unsigned j = rnd_below(i);
        uint16_t s = rt_syms[i - 1];
        rt_syms[i - 1] = rt_syms[j];
        rt_syms[j] = s;
    }
    longc = round_trip(rt_syms, n, DCTVOL_AC_SYMBOLS, 1);
    assert_true(longc >= 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lengths_trivial),
        cmocka_unit_test(test_lengths_fibonacci),
        cmocka_unit_test(test_lengths_optimal_random),
        cmocka_unit_test(test_lengths_all_512),
        cmocka_unit_test(test_lengths_2_48),
        cmocka_unit_test(test_codes_canonical),
        cmocka_unit_test(test_parse_bad),
        cmocka_unit_test(test_parse_truncated),
        cmocka_unit_test(test_parse_lut),
        cmocka_unit_test(test_decode_exhaustive),
        cmocka_unit_test(test_decode_invalid_stream),
        cmocka_unit_test(test_round_trips),
        cmocka_unit_test(test_round_trip_long_codes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
