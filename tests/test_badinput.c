/*
 * test_badinput.c - the decoder on damaged and hostile files: truncation,
 * bad header fields (with their checksums mended so that the field checks
 * themselves are reached), bad Huffman tables, bad index entries, flipped
 * bits in coded data, coded garbage with a valid checksum, failing reads.
 * Each case must give its specific error code; none may crash (this file
 * runs under ASan/UBSan in CI).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "util.h"

static dctvol_decoder dec;
static uint16_t mbbuf[DCTVOL_MB_VOXELS];

static uint8_t *file;
static size_t fsize;

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t rd64(const uint8_t *p)
{
    return rd32(p) | ((uint64_t)rd32(p + 4) << 32);
}

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static int setup(void **state)
{
    tvol t;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 40, 35, 33, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, 1.0, &file, &fsize, NULL), 0);
    tvol_free(&t);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    free(file);
    return 0;
}

/* Open a patched copy; returns the open result. */
static int open_copy(uint8_t *copy, size_t size, uint64_t declared)
{
    dctvol_source src;
    static dctvol_mem_reader m;
    dctvol_source_memory(&src, &m, copy, size);
    src.size = declared;
    return dctvol_decoder_open(&dec, &src, NULL);
}

static uint8_t *dup(void)
{
    uint8_t *c = (uint8_t *)malloc(fsize);
    memcpy(c, file, fsize);
    return c;
}

/* Decode every macro-block; the first error, or 0. */
static int decode_all(void)
{
    dctvol_info info;
    uint32_t mb;
    int r = dctvol_decoder_info(&dec, &info);
    if (r)
        return r;
    for (mb = 0; mb < info.mb_total; mb++) {
        r = dctvol_decode_mb(&dec, mb, mbbuf, sizeof mbbuf);
        if (r)
            return r;
    }
    return 0;
}

static void test_valid(void **state)
{
    uint8_t *c = dup();
    (void)state;
    assert_int_equal(open_copy(c, fsize, fsize), 0);
    assert_int_equal(decode_all(), 0);
    free(c);
}

static void test_truncated(void **state)
{
    size_t L;
    unsigned eof_open = 0, eof_decode = 0;
    (void)state;
    for (L = 0; L < fsize; L++) {
        int r;
        /* size known: caught at open */
        r = open_copy(file, L, L);
        assert_int_equal(r, DCTVOL_E_EOF);
        /* size unknown: the read callback reports the end */
        r = open_copy(file, L, 0);
        if (r) {
            assert_int_equal(r, DCTVOL_E_EOF);
            eof_open++;
            assert_int_equal(dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf), DCTVOL_E_STATE);
        } else {
            assert_int_equal(decode_all(), DCTVOL_E_EOF);
            eof_decode++;
        }
    }
    fprintf(stderr, "  %zu truncations: %u caught at open, %u at decode\n", fsize, eof_open, eof_decode);
    assert_true(eof_decode > 0);
}

typedef struct patch {
    const char *what;
    unsigned off, width; /* bytes: 1, 2, 4, 8 */
    uint64_t value;
    int fix_crc;
    int expect;
} patch;

static void test_header_fields(void **state)
{
    uint64_t nan32 = 0x7fc00000u, neg32 = 0xbf800000u;
    uint32_t hsize = rd32(file + 12);
    uint64_t fs = rd64(file + 192), dcsz = rd64(file + 168);
    const patch cases[] = {
        {"magic", 1, 1, 'X', 0, DCTVOL_E_MAGIC},
        {"major version 3", 8, 2, 3, 0, DCTVOL_E_VERSION},
        {"major version 0", 8, 2, 0, 0, DCTVOL_E_VERSION},
        /* format 2 is format 1 with overlap 0: each major has its overlap */
        {"major 2 with overlap 3", 8, 2, 2, 1, DCTVOL_E_HEADER},
        {"overlap 0 at major 1", 32, 1, 0, 1, DCTVOL_E_HEADER},
        {"header crc", 100, 1, 0x55, 0, DCTVOL_E_HEADER_CRC},
        {"dim x 0", 16, 4, 0, 1, DCTVOL_E_DIMS},
        {"dim y 2^32-1", 20, 4, 0xffffffffu, 1, DCTVOL_E_DIMS},
        {"dim z 2^24+1", 24, 4, (1u << 24) + 1, 1, DCTVOL_E_DIMS},
        {"mb count", 148, 4, 999, 1, DCTVOL_E_DIMS},
        {"type", 28, 1, 4, 1, DCTVOL_E_HEADER},
        {"bits 0", 29, 1, 0, 1, DCTVOL_E_HEADER},
        {"bits 17", 29, 1, 17, 1, DCTVOL_E_HEADER},
        {"block 16", 30, 1, 16, 1, DCTVOL_E_HEADER},
        {"mb 64", 31, 1, 64, 1, DCTVOL_E_HEADER},
        {"overlap 1", 32, 1, 1, 1, DCTVOL_E_HEADER},
        {"flags", 33, 1, 1, 1, DCTVOL_E_HEADER},
        {"reserved", 230, 1, 1, 1, DCTVOL_E_HEADER},
        {"spacing NaN", 36, 4, nan32, 1, DCTVOL_E_HEADER},
        {"spacing negative", 40, 4, neg32, 1, DCTVOL_E_HEADER},
        {"spacing zero", 44, 4, 0, 1, DCTVOL_E_HEADER},
        {"scale zero", 48, 8, 0, 1, DCTVOL_E_HEADER},
        {"qstep zero", 60, 4, 0, 1, DCTVOL_E_HEADER},
        {"qstep huge", 64, 4, 0x80000000u, 1, DCTVOL_E_HEADER},
        {"level shift", 144, 4, 7, 1, DCTVOL_E_HEADER},
        {"header size", 12, 4, hsize + 2, 1, DCTVOL_E_HEADER},
        {"index offset", 152, 8, hsize + 48, 1, DCTVOL_E_HEADER},
        {"file size", 192, 8, fs + 1, 1, DCTVOL_E_RANGE},
        {"dc size", 168, 8, dcsz + 1, 1, DCTVOL_E_RANGE},
        {"dc size 2^64-1", 168, 8, UINT64_MAX, 1, DCTVOL_E_RANGE},
        {"ac offset", 176, 8, 1, 1, DCTVOL_E_RANGE},
        {"dc table size", 200, 4, 1000, 1, DCTVOL_E_HUFF_TABLE},
        {"ac table size", 204, 4, 2, 1, DCTVOL_E_HUFF_TABLE},
    };
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        uint8_t *c = dup();
        unsigned b;
        for (b = 0; b < cases[k].width; b++)
            c[cases[k].off + b] = (uint8_t)(cases[k].value >> (8 * b));
        if (cases[k].fix_crc)
            t_fix_header_crc(c);
        if (open_copy(c, fsize, fsize) != cases[k].expect)
            fail_msg("%s: got %s, want %s", cases[k].what, dctvol_strerror(open_copy(c, fsize, fsize)),
                     dctvol_strerror(cases[k].expect));
        free(c);
    }
    /* a newer minor version is still read */
    {
        uint8_t *c = dup();
        c[10] = 9;
        t_fix_header_crc(c);
        assert_int_equal(open_copy(c, fsize, fsize), 0);
        free(c);
    }
    /* the caller's limits */
    {
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_limits lim;
        dctvol_source_memory(&src, &m, file, fsize);
        memset(&lim, 0, sizeof lim);
        lim.max_voxels = 40 * 35 * 33 - 1;
        assert_int_equal(dctvol_decoder_open(&dec, &src, &lim), DCTVOL_E_LIMIT);
        lim.max_voxels = 0;
        lim.max_file_size = fsize - 1;
        assert_int_equal(dctvol_decoder_open(&dec, &src, &lim), DCTVOL_E_LIMIT);
        lim.max_file_size = fsize;
        assert_int_equal(dctvol_decoder_open(&dec, &src, &lim), 0);
    }
}

/* Rewrite one table (0 = DC, 1 = AC) with new counts and symbols. */
static void set_table(uint8_t *c, int which, const uint16_t counts[16], const uint16_t *syms, unsigned n)
{
    uint32_t dct = rd32(c + 200), off = 256 + (which ? dct : 0), old = rd32(c + 200 + 4 * which);
    unsigned k;
    assert_int_equal(old, 32 + 2 * n); /* same size: layout unchanged */
    for (k = 0; k < 16; k++) {
        c[off + 2 * k] = (uint8_t)counts[k];
        c[off + 2 * k + 1] = (uint8_t)(counts[k] >> 8);
    }
    for (k = 0; k < n; k++) {
        c[off + 32 + 2 * k] = (uint8_t)syms[k];
        c[off + 33 + 2 * k] = (uint8_t)(syms[k] >> 8);
    }
    t_fix_tables_crc(c);
}

static void test_huffman_tables(void **state)
{
    uint32_t dct = rd32(file + 200);
    unsigned n = (dct - 32) / 2, k;
    uint16_t counts[16], syms[64];
    uint8_t *c;
    (void)state;
    assert_true(n >= 3 && n <= 25);
    for (k = 0; k < n; k++)
        syms[k] = (uint16_t)k;
    /* overfull: n codes of length 1 */
    memset(counts, 0, sizeof counts);
    counts[0] = (uint16_t)n;
    c = dup();
    set_table(c, 0, counts, syms, n);
    assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_HUFF_TABLE);
    free(c);
    /* duplicate symbol in a valid length profile */
    c = dup();
    memcpy(counts, c + 256, 0);
    for (k = 0; k < 16; k++)
        counts[k] = (uint16_t)(c[256 + 2 * k] | (c[257 + 2 * k] << 8));
    for (k = 0; k < n; k++)
        syms[k] = (uint16_t)(c[288 + 2 * k] | (c[289 + 2 * k] << 8));
    syms[1] = syms[0];
    set_table(c, 0, counts, syms, n);
    assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_HUFF_TABLE);
    free(c);
    /* a DC size past 24 (a symbol the decoder could not use) */
    c = dup();
    for (k = 0; k < n; k++)
        syms[k] = (uint16_t)(c[288 + 2 * k] | (c[289 + 2 * k] << 8));
    for (k = 0; k < n; k++)
        if (syms[k] == 0)
            break;
    if (k < n) {
        uint16_t prev = syms[k];
        syms[k] = 31; /* still < 32 symbols, but size 31 */
        set_table(c, 0, counts, syms, n);
        assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_HUFF_TABLE);
        syms[k] = prev;
    }
    free(c);
    /* an AC symbol with size 0 and a run other than 0 and 15 */
    {
        uint32_t act = rd32(file + 204), na = (act - 32) / 2;
        uint16_t *as = (uint16_t *)malloc(na * sizeof *as);
        uint16_t ac_counts[16];
        c = dup();
        for (k = 0; k < 16; k++)
            ac_counts[k] = (uint16_t)(c[256 + dct + 2 * k] | (c[257 + dct + 2 * k] << 8));
        for (k = 0; k < na; k++)
            as[k] = (uint16_t)(c[256 + dct + 32 + 2 * k] | (c[257 + dct + 32 + 2 * k] << 8));
        for (k = 0; k < na; k++)
            if (as[k] == 0) /* EOB -> (run 3, size 0) */
                as[k] = 3 << 5;
        set_table(c, 1, ac_counts, as, na);
        assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_HUFF_TABLE);
        /* tables checksum */
        c[300] ^= 1;
        assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_HEADER_CRC);
        free(as);
        free(c);
    }
}

static void test_index_entries(void **state)
{
    uint32_t h = rd32(file + 12);
    uint8_t *c;
    dctvol_mb_info mi;
    (void)state;
    /* a flipped bit: the entry's checksum */
    c = dup();
    c[h + 48 * 2 + 5] ^= 0x10;
    assert_int_equal(open_copy(c, fsize, fsize), 0);
    assert_int_equal(dctvol_decode_mb(&dec, 2, mbbuf, sizeof mbbuf), DCTVOL_E_INDEX_CRC);
    assert_int_equal(dctvol_decoder_error_mb(&dec), 2);
    assert_int_equal(dctvol_decode_mb(&dec, 1, mbbuf, sizeof mbbuf), 0); /* others still decode */
    free(c);
    /* mended checksums, bad values */
    {
        const struct {
            unsigned off, width;
            uint64_t value;
            int expect;
        } cases[] = {
            {0, 8, 0, DCTVOL_E_RANGE},                 /* DC offset before the DC section */
            {8, 8, UINT64_MAX - 3, DCTVOL_E_RANGE},    /* AC offset overflowing */
            {8, 8, rd64(file + 192), DCTVOL_E_RANGE},  /* AC at the end of the file */
            {16, 4, 0, DCTVOL_E_INDEX},                /* empty DC segment */
            {16, 4, 100000, DCTVOL_E_INDEX},           /* DC segment larger than possible */
            {20, 4, 0xffffffffu, DCTVOL_E_INDEX},      /* AC segment larger than possible */
            {32, 4, 5000, DCTVOL_E_INDEX},             /* vmin past vmax and the range */
            {36, 4, 0xffffffffu, DCTVOL_E_INDEX},      /* vmax -1 */
            {40, 4, 1, DCTVOL_E_INDEX},                /* reserved */
        };
        size_t k;
        for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
            unsigned b;
            c = dup();
            for (b = 0; b < cases[k].width; b++)
                c[h + 48 * 3 + cases[k].off + b] = (uint8_t)(cases[k].value >> (8 * b));
            t_fix_entry_crc(c, 3);
            assert_int_equal(open_copy(c, fsize, fsize), 0);
            if (dctvol_mb_info_get(&dec, 3, &mi) != cases[k].expect)
                fail_msg("entry case %zu: got %s", k, dctvol_strerror(dctvol_mb_info_get(&dec, 3, &mi)));
            assert_int_equal(dctvol_decode_mb(&dec, 3, mbbuf, sizeof mbbuf), cases[k].expect);
            free(c);
        }
    }
    /* calls out of range or on a failed decoder */
    c = dup();
    assert_int_equal(open_copy(c, fsize, fsize), 0);
    assert_int_equal(dctvol_decode_mb(&dec, 1000, mbbuf, sizeof mbbuf), DCTVOL_E_MB);
    assert_int_equal(dctvol_decode_mb(&dec, 0, mbbuf, 100), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mb_info_get(&dec, 1000, &mi), DCTVOL_E_MB);
    c[0] = 0;
    assert_int_equal(open_copy(c, fsize, fsize), DCTVOL_E_MAGIC);
    assert_int_equal(dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf), DCTVOL_E_STATE);
    assert_int_equal(dctvol_mb_info_get(&dec, 0, &mi), DCTVOL_E_STATE);
    free(c);
}

/* Every bit of some segments flipped: the checksum names the macro-block. */
static void test_flipped_bits(void **state)
{
    dctvol_info info;
    uint32_t mb;
    unsigned tried = 0;
    (void)state;
    assert_int_equal(open_copy(file, fsize, fsize), 0);
    dctvol_decoder_info(&dec, &info);
    for (mb = 0; mb < info.mb_total; mb += 3) {
        dctvol_mb_info mi;
        uint64_t bit;
        assert_int_equal(open_copy(file, fsize, fsize), 0);
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        for (bit = 0; bit < 8u * (mi.dc_size + mi.ac_size); bit += 7) {
            uint8_t *c = dup();
            uint64_t byte = bit / 8 < mi.dc_size ? mi.dc_offset + bit / 8 : mi.ac_offset + bit / 8 - mi.dc_size;
            c[byte] ^= (uint8_t)(1u << (bit % 8));
            assert_int_equal(open_copy(c, fsize, fsize), 0);
            assert_int_equal(dctvol_decode_mb(&dec, mb, mbbuf, sizeof mbbuf), DCTVOL_E_CRC);
            assert_int_equal(dctvol_decoder_error_mb(&dec), mb);
            free(c);
            tried++;
        }
    }
    fprintf(stderr, "  %u bit flips in coded data: all reported as checksum errors\n", tried);
}

/* Garbage coded data with a valid checksum reaches the entropy decoder. */
static void test_garbage_with_valid_crc(void **state)
{
    uint32_t h = rd32(file + 12);
    unsigned seen[32], trial, k;
    uint64_t rs = 4242;
    dctvol_mb_info mi;
    (void)state;
    memset(seen, 0, sizeof seen);
    assert_int_equal(open_copy(file, fsize, fsize), 0);
    assert_int_equal(dctvol_mb_info_get(&dec, 4, &mi), 0);
    for (trial = 0; trial < 600; trial++) {
        uint8_t *c = dup();
        uint8_t *e = c + h + 48 * 4;
        int r;
        unsigned mode = trial % 4;
        for (k = 0; k < mi.ac_size; k++) {
            uint8_t v = (uint8_t)t_rand(&rs);
            if (mode == 0)
                c[mi.ac_offset + k] = v;                  /* noise */
            else if (mode == 1)
                c[mi.ac_offset + k] = 0;                  /* the shortest code, forever */
            else if (mode == 2 && (v & 15) == 0)
                c[mi.ac_offset + k] ^= (uint8_t)(1u << (v >> 5)); /* sparse flips */
            else if (mode == 3)
                c[mi.ac_offset + k] = 0xff;
        }
        if (trial % 8 == 5) /* DC segment noise too */
            for (k = 0; k < mi.dc_size; k++)
                c[mi.dc_offset + k] = (uint8_t)t_rand(&rs);
        wr32(e + 24, dctvol_crc32(0, c + mi.dc_offset, mi.dc_size));
        wr32(e + 28, dctvol_crc32(0, c + mi.ac_offset, mi.ac_size));
        t_fix_entry_crc(c, 4);
        assert_int_equal(open_copy(c, fsize, fsize), 0);
        r = dctvol_decode_mb(&dec, 4, mbbuf, sizeof mbbuf);
        assert_true(r == 0 || r == DCTVOL_E_HUFF_CODE || r == DCTVOL_E_OVERRUN || r == DCTVOL_E_COEF ||
                    r == DCTVOL_E_SEGMENT || r == DCTVOL_E_SYNTAX);
        seen[-r]++;
        if (r)
            assert_int_equal(dctvol_decoder_error_mb(&dec), 4);
        r = dctvol_mb_block_stats(&dec, 4, (dctvol_block_stats *)(void *)mbbuf, 64);
        assert_true(r == 0 || r == DCTVOL_E_HUFF_CODE || r == DCTVOL_E_OVERRUN || r == DCTVOL_E_COEF ||
                    r == DCTVOL_E_SEGMENT || r == DCTVOL_E_SYNTAX);
        free(c);
    }
    fprintf(stderr, "  600 garbage segments: ok %u, overrun %u, segment end %u, coefficient %u, code %u, syntax %u\n",
            seen[0], seen[-DCTVOL_E_OVERRUN], seen[-DCTVOL_E_SEGMENT], seen[-DCTVOL_E_COEF], seen[-DCTVOL_E_HUFF_CODE],
            seen[-DCTVOL_E_SYNTAX]);
    assert_true(seen[-DCTVOL_E_OVERRUN] > 0);
    assert_true(seen[-DCTVOL_E_SEGMENT] > 0);
}

/* Reads that fail at the k-th call, or come back short. */
static void test_failing_reads(void **state)
{
    unsigned k, mode;
    (void)state;
    for (mode = 0; mode < 2; mode++)
        for (k = 1; k < 40; k++) {
            dctvol_source src;
            t_source ts;
            int r;
            t_source_init(&ts, &src, file, fsize);
            ts.fail_at = k;
            ts.short_read = (int)mode;
            r = dctvol_decoder_open(&dec, &src, NULL);
            if (!r)
                r = decode_all();
            if (ts.calls >= k)
                assert_int_equal(r, mode ? DCTVOL_E_EOF : DCTVOL_E_IO);
            else
                assert_int_equal(r, 0);
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_valid),          cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_header_fields),  cmocka_unit_test(test_huffman_tables),
        cmocka_unit_test(test_index_entries),  cmocka_unit_test(test_flipped_bits),
        cmocka_unit_test(test_garbage_with_valid_crc), cmocka_unit_test(test_failing_reads),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
