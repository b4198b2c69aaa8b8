/*
 * bench_huffman.h - single-thread speed of the Huffman decoder and of
 * CRC-32, included by tests/bench.c (which defines _POSIX_C_SOURCE 199309L
 * before any include, for clock_gettime).
 *
 * Decode: a stream of AC symbols with a realistic distribution (about 10%
 * EOB, runs mostly 0-2, sizes mostly 1-3, some ZRL), each followed by its
 * amplitude bits, decoded as the block decoder does: fill, one table
 * decode, read and extend the amplitude. Reported: millions of symbols per
 * second and MB/s of coded input. CRC-32: MB/s over the coded buffer.
 * Each figure is the median of BENCH_HUFF_RUNS timed runs.
 */
#ifndef DCTVOL_BENCH_HUFFMAN_H
#define DCTVOL_BENCH_HUFFMAN_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "dctvol.h"
#include "internal.h"
#include "huffman.h"

#define BENCH_HUFF_SYMS (1u << 20)   /* symbols per run */
#define BENCH_HUFF_RUNS 9

static uint8_t bench_huff_buf[BENCH_HUFF_SYMS * 5 + 64]; /* <= 40 bits a symbol */

static double bench_huff_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bench_huff_median(double *v, unsigned n)
{
    unsigned i, j;
    for (i = 1; i < n; i++) {
        double x = v[i];
        for (j = i; j > 0 && v[j - 1] > x; j--)
            v[j] = v[j - 1];
        v[j] = x;
    }
    return v[n / 2];
}

static uint64_t bench_huff_rng(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 0x2545F4914F6CDD1Du;
}

/* Realistic AC symbol: ~10% EOB, geometric runs and sizes, rare ZRL. */
static unsigned bench_huff_symbol(uint64_t *s)
{
    uint64_t r = bench_huff_rng(s);
    unsigned run = 0, size = 1;

    if (r % 10 == 0)
        return 0x000;
    if ((r >> 8) % 128 == 0)
        return 0x1E0;
    r >>= 16;
    while (run < 15 && (r & 3) == 0) { /* P(run >= k) = 4^-k */
        run++;
        r >>= 2;
    }
    r = bench_huff_rng(s);
    while (size < 16 && (r & 1)) { /* P(size >= k) = 2^-(k-1) */
        size++;
        r >>= 1;
    }
    return (run << 5) | size;
}

static void bench_huffman(void)
{
    static uint64_t freq[DCTVOL_AC_SYMBOLS];
    uint8_t len[DCTVOL_AC_SYMBOLS];
    uint16_t code[DCTVOL_AC_SYMBOLS];
    uint8_t table[DCTVOL__TABLE_MAX];
    dctvol__huff_table t;
    dctvol__bitwriter bw;
    double tdec[BENCH_HUFF_RUNS], tsym[BENCH_HUFF_RUNS], tcrc[BENCH_HUFF_RUNS], sec;
    uint64_t seed, aseed = 999, want = 0;
    size_t bytes, tlen;
    unsigned i, run, longcodes = 0;
    uint32_t crc = 0;

    /* statistics, code, table, then the coded stream */
    memset(freq, 0, sizeof freq);
    seed = 12345;
    for (i = 0; i < BENCH_HUFF_SYMS; i++)
        freq[bench_huff_symbol(&seed)]++;
    if (dctvol__huff_lengths(freq, DCTVOL_AC_SYMBOLS, len) != 0)
        return;
    dctvol__huff_codes(len, DCTVOL_AC_SYMBOLS, code);
    tlen = dctvol__huff_write_table(len, DCTVOL_AC_SYMBOLS, table, sizeof table);
    if (tlen == 0 || dctvol__huff_parse(&t, table, tlen, DCTVOL_AC_SYMBOLS, NULL) != 0) {
        printf("huffman: table error\n");
        return;
    }
    seed = 12345;
    dctvol__bw_init(&bw, bench_huff_buf, sizeof bench_huff_buf);
    for (i = 0; i < BENCH_HUFF_SYMS; i++) {
        unsigned s = bench_huff_symbol(&seed), size = s & 31u;
        uint32_t amp = (uint32_t)bench_huff_rng(&aseed) & ((1u << size) - 1u);
        dctvol__bw_put(&bw, code[s], len[s]);
        dctvol__bw_put(&bw, amp, size);
        longcodes += len[s] > DCTVOL_HUFF_LUT_BITS;
        want += s + (size ? (uint64_t)(int64_t)dctvol__extend(amp, size) : 0);
    }
    dctvol__bw_align(&bw);
    bytes = (size_t)(bw.p - bench_huff_buf);

    for (run = 0; run < BENCH_HUFF_RUNS; run++) {
        dctvol__bitreader br;
        uint64_t got = 0;
        double t0 = bench_huff_now();

        dctvol__br_init(&br, bench_huff_buf, bench_huff_buf + bytes, NULL, NULL);
        for (i = 0; i < BENCH_HUFF_SYMS; i++) {
            int s;
            unsigned size;
            dctvol__br_fill(&br);
            s = dctvol__huff_decode(&br, &t);
            if (s < 0)
                break;
            size = (unsigned)s & 31u;
            got += (unsigned)s;
            if (size)
                got += (uint64_t)(int64_t)dctvol__extend(dctvol__br_get(&br, size), size);
        }
        tdec[run] = bench_huff_now() - t0;
        if (got != want || dctvol__br_overrun(&br)) {
            printf("huffman: decode mismatch\n");
            return;
        }

        /* symbols only: the amplitude bits are skipped, not extended */
        t0 = bench_huff_now();
        dctvol__br_init(&br, bench_huff_buf, bench_huff_buf + bytes, NULL, NULL);
        got = 0;
        for (i = 0; i < BENCH_HUFF_SYMS; i++) {
            int s;
            dctvol__br_fill(&br);
            s = dctvol__huff_decode(&br, &t);
            if (s < 0)
                break;
            got += (unsigned)s;
            dctvol__br_skip(&br, (unsigned)s & 31u);
        }
        tsym[run] = bench_huff_now() - t0;
        if (i != BENCH_HUFF_SYMS || got == 0) {
            printf("huffman: decode mismatch\n");
            return;
        }

        t0 = bench_huff_now();
        crc = dctvol_crc32(crc, bench_huff_buf, bytes);
        tcrc[run] = bench_huff_now() - t0;
    }
    sec = bench_huff_median(tdec, BENCH_HUFF_RUNS);
    printf("huffman decode (LUT %d bits): %.1f M symbols/s, %.1f MB/s coded "
           "(%.2f bits/symbol incl. amplitude, %.2f%% codes > LUT bits)\n",
           DCTVOL_HUFF_LUT_BITS, BENCH_HUFF_SYMS / sec * 1e-6, (double)bytes / sec * 1e-6,
           8.0 * (double)bytes / BENCH_HUFF_SYMS, 100.0 * longcodes / BENCH_HUFF_SYMS);
    sec = bench_huff_median(tsym, BENCH_HUFF_RUNS);
    printf("huffman decode, symbols only (amplitude bits skipped): %.1f M symbols/s\n",
           BENCH_HUFF_SYMS / sec * 1e-6);
    sec = bench_huff_median(tcrc, BENCH_HUFF_RUNS);
    printf("crc32: %.0f MB/s (%zu bytes, crc %08lx)\n", (double)bytes / sec * 1e-6, bytes,
           (unsigned long)crc);
}

#endif /* DCTVOL_BENCH_HUFFMAN_H */
