/*
 * bench_idct.h - single-thread speed of the block transforms, included by
 * tests/bench.c (which defines _POSIX_C_SOURCE 199309L before any include,
 * for clock_gettime). Not part of the library.
 *
 * bench_idct() prints, for dctvol__idct (default) and dctvol__idct_fast at
 * bits 12 and 16, ns per 8^3 block and Mvoxels/s on
 *   dense:  random coefficients scaled close to the precondition bound
 *           sum(c^2) = 2^(2 bits + 10) (every row and plane non-zero);
 *   sparse: blocks of a synthetic CT-like volume (air with a little noise
 *           around a body of soft tissue, texture and bone), through
 *           dctvol__fdct, quantized with the paper's Table I steps
 *           (dctvol_qtable, step q(i+j+k), s = 1; at 16 bits the data and
 *           the steps times 16) and dequantized, as the decoder sees them;
 * and the forward DCTs dctvol__fdct (the double reference) and
 * dctvol__fdct16 (the encoder's, AVX2 where the CPU has it: the same
 * bits). Each figure is the median of
 * BENCH_IDCT_RUNS timed passes over BENCH_IDCT_BLOCKS blocks.
 */
#ifndef DCTVOL_BENCH_IDCT_H
#define DCTVOL_BENCH_IDCT_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "dctvol.h"
#include "internal.h"
#include "encode.h"

#define BENCH_IDCT_BLOCKS 4096
#define BENCH_IDCT_RUNS 9

static volatile int32_t bench_idct_sink; /* keeps results alive */

static double bench_idct_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bench_idct_median(double *v, unsigned n)
{
    unsigned i, j;
    for (i = 1; i < n; i++)
        for (j = i; j > 0 && v[j - 1] > v[j]; j--) {
            double t = v[j];
            v[j] = v[j - 1];
            v[j - 1] = t;
        }
    return v[n / 2];
}

static uint64_t bench_idct_rng(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return *s = x;
}

/* value in [-1, 1) */
static double bench_idct_noise(uint64_t *s)
{
    return (double)(bench_idct_rng(s) >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

/*
 * Synthetic 12-bit CT voxel (unsigned, 0..4095) at (x, y, z) of a
 * 512 x 512 x 150 volume: air (about 20) outside an elliptic body, soft
 * tissue with a smooth texture inside, two bones, Gaussian-like noise.
 */
static double bench_idct_ct(int x, int y, int z, uint64_t *s)
{
    double u = (x - 256) / 250.0, v = (y - 256) / 232.0, w = (z - 75) / 400.0, r = u * u + v * v + w * w;
    double n = bench_idct_noise(s) + bench_idct_noise(s) + bench_idct_noise(s);
    double val;
    if (r > 1.0)
        return 20 + 1.5 * n;
    val = 1040 + 60 * sin(x * 0.09) * cos(y * 0.07 + z * 0.4) + 30 * sin((x + y) * 0.35 + z) + 20 * n;
    if (r > 0.93)
        val -= 120 * (1 - (r - 0.93) / 0.07); /* fat under the skin */
    {
        double b1 = ((x - 170) * (x - 170) + (y - 290) * (y - 290)) / 1600.0;
        double b2 = ((x - 342) * (x - 342) + (y - 290) * (y - 290)) / 1600.0;
        if (b1 < 1 || b2 < 1)
            val = 1500 + 400 * (1 - (b1 < b2 ? b1 : b2)) + 15 * n;
    }
    return val < 0 ? 0 : val > 4095 ? 4095 : val;
}

/* One sparse block: voxels of block (bx, by, bz), level-shifted, times mul,
 * forward DCT, quantized with steps mul * q(i+j+k), dequantized. */
static void bench_idct_sparse_block(int32_t c[512], int bx, int by, int bz, int mul, uint64_t *s)
{
    int32_t v[512];
    double f[512];
    int n;
    for (n = 0; n < 512; n++)
        v[n] = (int32_t)floor(bench_idct_ct(8 * bx + (n & 7), 8 * by + ((n >> 3) & 7), 8 * bz + (n >> 6), s) +
                              0.5) * mul - 2048 * mul;
    dctvol__fdct(v, f);
    for (n = 0; n < 512; n++) {
        double q = (double)dctvol_qtable[(n & 7) + ((n >> 3) & 7) + (n >> 6)] * mul;
        double r = f[n] / q;
        c[n] = (int32_t)(r < 0 ? -floor(-r + 0.5) : floor(r + 0.5)) * (int32_t)q;
    }
}

static double bench_idct_time(void (*fn)(const int32_t *, int16_t *, unsigned), const int32_t *blocks,
                              unsigned bits, int16_t *out)
{
    double t[BENCH_IDCT_RUNS];
    unsigned r, b;
    for (r = 0; r < BENCH_IDCT_RUNS; r++) {
        double t0 = bench_idct_now();
        for (b = 0; b < BENCH_IDCT_BLOCKS; b++)
            fn(blocks + 512 * b, out + 512 * (b & 15), bits);
        t[r] = (bench_idct_now() - t0) / BENCH_IDCT_BLOCKS;
    }
    return bench_idct_median(t, BENCH_IDCT_RUNS);
}

static void bench_idct(void)
{
    static int32_t dense[2][BENCH_IDCT_BLOCKS * 512], sparse[2][BENCH_IDCT_BLOCKS * 512];
    static int16_t out[16 * 512];
    static const unsigned bitsv[2] = { 12, 16 };
    uint64_t seed = 0x2545F4914F6CDD1Dull;
    unsigned bi, b, n, dc_only = 0, nnz = 0;
    double tf[BENCH_IDCT_RUNS];
    unsigned r;

    for (bi = 0; bi < 2; bi++) {
        double lim = ldexp(1.0, (int)(2 * bitsv[bi] + 10));
        for (b = 0; b < BENCH_IDCT_BLOCKS; b++) {
            int32_t *c = dense[bi] + 512 * b;
            double e = 0, sc;
            for (n = 0; n < 512; n++) {
                c[n] = (int32_t)(bench_idct_rng(&seed) % 20001) - 10000;
                e += (double)c[n] * c[n];
            }
            sc = sqrt(lim / e) * 0.999;
            for (n = 0; n < 512; n++)
                c[n] = (int32_t)(c[n] * sc);
            bench_idct_sparse_block(sparse[bi] + 512 * b, (int)(bench_idct_rng(&seed) % 64),
                                    (int)(bench_idct_rng(&seed) % 64), (int)(bench_idct_rng(&seed) % 18),
                                    bi ? 16 : 1, &seed);
            if (bi == 0) {
                unsigned ac = 0;
                for (n = 0; n < 512; n++) {
                    nnz += sparse[0][512 * b + n] != 0;
                    ac += n && sparse[0][512 * b + n] != 0;
                }
                dc_only += ac == 0;
            }
        }
    }
    printf("IDCT, one 8^3 block (median of %d runs over %d blocks; sparse: %.0f%% DC-only, "
           "%.1f non-zero coefficients a block)\n",
           BENCH_IDCT_RUNS, BENCH_IDCT_BLOCKS, 100.0 * dc_only / BENCH_IDCT_BLOCKS,
           (double)nnz / BENCH_IDCT_BLOCKS);
    printf("  %-8s %4s %22s %22s\n", "variant", "bits", "dense ns (Mvox/s)", "sparse ns (Mvox/s)");
    for (bi = 0; bi < 2; bi++) {
        unsigned v;
        for (v = 0; v < 2; v++) {
            void (*fn)(const int32_t *, int16_t *, unsigned) = v ? dctvol__idct_fast : dctvol__idct;
            double td = bench_idct_time(fn, dense[bi], bitsv[bi], out) * 1e9;
            double ts = bench_idct_time(fn, sparse[bi], bitsv[bi], out) * 1e9;
            printf("  %-8s %4u %10.0f (%8.1f) %10.0f (%8.1f)\n", v ? "fast" : "default", bitsv[bi], td,
                   512e3 / td, ts, 512e3 / ts);
        }
    }
    for (r = 0; r < BENCH_IDCT_RUNS; r++) {
        int32_t vox[512];
        double f[512], t0;
        for (n = 0; n < 512; n++)
            vox[n] = (int32_t)(bench_idct_rng(&seed) % 4096) - 2048;
        t0 = bench_idct_now();
        for (b = 0; b < BENCH_IDCT_BLOCKS; b++) {
            vox[b & 511] ^= 1;
            dctvol__fdct(vox, f);
            bench_idct_sink += (int32_t)f[b & 511];
        }
        tf[r] = (bench_idct_now() - t0) / BENCH_IDCT_BLOCKS * 1e9;
    }
    printf("  forward DCT (dctvol__fdct, double): %.0f ns a block (%.1f Mvox/s)\n",
           bench_idct_median(tf, BENCH_IDCT_RUNS), 512e3 / bench_idct_median(tf, BENCH_IDCT_RUNS));
    {
        static const char *const path[3] = {"portable C", "AVX2", "AVX-512"};
        int simd;
        for (simd = 0; simd <= dctvol__enc_simd(); simd++) {
            for (r = 0; r < BENCH_IDCT_RUNS; r++) {
                int16_t vox[512];
                double f[512], t0;
                for (n = 0; n < 512; n++)
                    vox[n] = (int16_t)((int32_t)(bench_idct_rng(&seed) % 4096) - 2048);
                t0 = bench_idct_now();
                for (b = 0; b < BENCH_IDCT_BLOCKS; b++) {
                    vox[b & 511] ^= 1;
                    dctvol__fdct16(vox, 8, 64, f, simd);
                    bench_idct_sink += (int32_t)f[b & 511];
                }
                tf[r] = (bench_idct_now() - t0) / BENCH_IDCT_BLOCKS * 1e9;
            }
            printf("  forward DCT of the encoder (dctvol__fdct16, %s, same bits): %.0f ns a block (%.1f Mvox/s)\n",
                   path[simd], bench_idct_median(tf, BENCH_IDCT_RUNS), 512e3 / bench_idct_median(tf, BENCH_IDCT_RUNS));
        }
    }
    for (n = 0; n < 16 * 512; n++)
        bench_idct_sink += out[n];
}

#endif /* DCTVOL_BENCH_IDCT_H */
