/*
 * bench.c - `make bench`: single-thread speed of the codec on
 * ../shared/data/pelvis_512x512x150_u16.raw (12-bit CT) at s = 1: encode,
 * full decode (entropy + IDCT), entropy decoding alone, and the IDCT and
 * Huffman kernels; the decoder's state size. Medians of several runs.
 * The encoder runs interleaved with the parallel encoder (dctvol_encode_mt)
 * on 1 and 2 threads (0 1 2 0 1 2 ...): min and median of each, the ratio of
 * 2 threads to 1 in the same run, every file checked against the first.
 * Then the parallel decoder (dctvol_pool_decode) on 1 and 2 workers,
 * interleaved, every macro-block's voxels checked against the one-thread
 * decoder's (a checksum per macro-block).
 * Usage: build/bench [DATA_DIR] [--quick]
 */
#define _POSIX_C_SOURCE 199309L

#include "bench_common.h"
#include "bench_huffman.h"
#include "bench_idct.h"

static dctvol_decoder dec;

/* ---- the parallel decoder (dctvol_pool_decode) ---------------------------------- */

/* FNV-1a of the macro-block's voxels inside its size (x fastest). */
static uint32_t mb_hash(const dctvol_mb_info *mi, const void *voxels, unsigned bytes)
{
    const uint8_t *b = (const uint8_t *)voxels;
    uint32_t h = 2166136261u, y, z;
    size_t i;
    for (z = 0; z < mi->size[2]; z++)
        for (y = 0; y < mi->size[1]; y++) {
            const uint8_t *row = b + ((size_t)z * 32 + y) * 32 * bytes;
            for (i = 0; i < (size_t)mi->size[0] * bytes; i++)
                h = (h ^ row[i]) * 16777619u;
        }
    return h;
}

typedef struct pdec {
    uint32_t *sum;   /* per macro-block, or NULL: timing only */
    unsigned bytes;
} pdec;

static int put_mb(void *ctx, uint32_t mb, const dctvol_mb_info *mi, const void *voxels)
{
    pdec *d = (pdec *)ctx;
    if (d->sum)
        d->sum[mb] = mb_hash(mi, voxels, d->bytes);
    return 0;
}

/* The pool decodes the file on 1 and 2 workers, interleaved, runs times
 * each; first checked macro-block by macro-block against dctvol_decode_mb. */
static void bench_pool_decode(const uint8_t *file, size_t size, int runs, double voxels)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_pool *p[2] = {NULL, NULL};
    pdec d;
    uint32_t *ref, mb;
    double t[2][7], q[7];
    int k, w, same = 1;
    dctvol_source_memory(&src, &m, file, size);
    if (dctvol_decoder_open(&dec, &src, NULL) || dctvol_decoder_info(&dec, &info))
        return;
    d.bytes = info.type == DCTVOL_U8 ? 1 : 2;
    ref = (uint32_t *)malloc(info.mb_total * sizeof *ref);
    d.sum = (uint32_t *)malloc(info.mb_total * sizeof *d.sum);
    if (!ref || !d.sum || dctvol_pool_new(&p[0], &src, NULL, 1, NULL) || dctvol_pool_new(&p[1], &src, NULL, 2, NULL)) {
        fprintf(stderr, "bench: pool failed\n");
        return;
    }
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        if (dctvol_mb_info_get(&dec, mb, &mi) || dctvol_decode_mb(&dec, mb, buf, sizeof buf))
            return;
        ref[mb] = mb_hash(&mi, buf, d.bytes);
    }
    for (w = 0; w < 2; w++) {
        memset(d.sum, 0, info.mb_total * sizeof *d.sum);
        if (dctvol_pool_decode(p[w], 0, info.mb_total, put_mb, &d) ||
            memcmp(d.sum, ref, info.mb_total * sizeof *ref) != 0)
            same = 0;
    }
    d.sum = NULL;
    for (k = 0; k < runs; k++)
        for (w = 0; w < 2; w++) {
            double t0 = now_s();
            if (dctvol_pool_decode(p[w], 0, info.mb_total, put_mb, &d))
                return;
            t[w][k] = now_s() - t0;
        }
    for (k = 0; k < runs; k++)
        q[k] = t[0][k] / t[1][k];
    printf("\nparallel decoder (dctvol_pool_decode, every macro-block), %d runs each, 1 and 2 workers interleaved:\n",
           runs);
    {
        double m1 = median(t[0], runs), m2 = median(t[1], runs), mq = median(q, runs);
        printf("  1 worker   min %6.3f s (%6.1f Mvoxels/s)  median %6.3f s (%6.1f Mvoxels/s)\n", t[0][0],
               voxels / t[0][0] / 1e6, m1, voxels / m1 / 1e6);
        printf("  2 workers  min %6.3f s (%6.1f Mvoxels/s)  median %6.3f s (%6.1f Mvoxels/s)\n", t[1][0],
               voxels / t[1][0] / 1e6, m2, voxels / m2 / 1e6);
        printf("  2 workers / 1: %.2fx (median of the per-pair ratios, min %.2fx max %.2fx); voxels %s dctvol_decode_mb's\n",
               mq, q[0], q[runs - 1], same ? "identical to" : "DIFFERENT from");
        printf("  parallel target: 2 workers >= 1.8x 1: %s\n", mq >= 1.8 ? "met" : "NOT met");
    }
    dctvol_pool_free(p[0]);
    dctvol_pool_free(p[1]);
    free(ref);
    free(d.sum);
}

typedef struct timing {
    double seconds;
    uint64_t bytes_read;
} timing;

/* stats_only: 0 decode, 1 entropy + block stats, 2 decode with the fast IDCT */
static int decode_all(const uint8_t *file, size_t size, int stats_only, timing *t)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    static dctvol_block_stats st[64];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    uint32_t mb;
    double t0 = now_s();
    int r;
    dctvol_source_memory(&src, &m, file, size);
    r = dctvol_decoder_open(&dec, &src, NULL);
    if (r)
        return r;
    dctvol_decoder_info(&dec, &info);
    if (stats_only == 2)
        dctvol_decoder_set_idct(&dec, DCTVOL_IDCT_FAST);
    for (mb = 0; mb < info.mb_total; mb++) {
        r = stats_only == 1 ? dctvol_mb_block_stats(&dec, mb, st, 64) : dctvol_decode_mb(&dec, mb, buf, sizeof buf);
        if (r)
            return r;
    }
    t->seconds = now_s() - t0;
    t->bytes_read = dctvol_decoder_bytes_read(&dec);
    return 0;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 && argv[1][0] != '-' ? argv[1] : "../shared/data";
    int quick = argc > 2 && strcmp(argv[2], "--quick") == 0, runs = quick ? 3 : 7, k;
    bvol v;
    uint8_t *file = NULL;
    size_t size = 0;
    dctvol_enc_stats st;
    double t_enc[7], t_fresh[7], t_dec[7], t_ent[7], t_fast[7], t_mt[2][7], t_p[3][7], voxels, blocks_voxels;
    benc be;
    int same = 1;
    timing tm;

    printf("dctvol %s benchmark, single thread (the parallel encoder last)\n\n", DCTVOL_VERSION_STRING);
    printf("decoder state: sizeof(dctvol_decoder) = %zu bytes (DCTVOL_IO_BUF = %d), no heap\n\n",
           sizeof(dctvol_decoder), DCTVOL_IO_BUF);

    bench_idct();
    printf("\n");
    bench_huffman();
    printf("\n");

    if (bvol_load(&v, dir, "pelvis_512x512x150_u16.raw", 512, 512, 150, DCTVOL_U16, 12, 1, 1, 1))
        return 1;
    voxels = (double)v.dims[0] * v.dims[1] * v.dims[2];
    /* Encodes into a workspace and an output buffer kept from run to run
     * (their pages touched once, by a first run not timed), interleaved:
     * dctvol_encode, dctvol_encode_mt on 1 thread, on 2 threads, and again,
     * so that the three see the same load of this shared machine; every
     * file checked against the first. Then dctvol_encode with the
     * workspace and output allocated afresh for each run. */
    if (benc_init(&be, &v, 2) || benc_encode(&be, &v, 1.0, 0, &st)) {
        fprintf(stderr, "encode failed\n");
        return 1;
    }
    size = be.w.size;
    file = (uint8_t *)malloc(size);
    if (!file)
        return 1;
    memcpy(file, be.w.data, size);
    for (k = 0; k < runs; k++) {
        unsigned th;
        for (th = 0; th <= 2; th++) {
            double t0 = now_s(), t;
            if (benc_encode(&be, &v, 1.0, th, th ? NULL : &st)) {
                fprintf(stderr, "encode failed\n");
                return 1;
            }
            t = now_s() - t0;
            same &= be.w.size == size && memcmp(be.w.data, file, size) == 0;
            if (th) {
                t_mt[th - 1][k] = t;
                continue;
            }
            t_enc[k] = t;
            t_p[0][k] = be.t_pass1;
            t_p[1][k] = be.t_pass2 - be.t_pass1;
            t_p[2][k] = t - be.t_pass2;
        }
    }
    for (k = 0; k < runs; k++) {
        uint8_t *f2 = NULL;
        size_t s2 = 0;
        double t0 = now_s();
        if (bvol_encode(&v, 1.0, &f2, &s2, NULL)) {
            fprintf(stderr, "encode failed\n");
            return 1;
        }
        t_fresh[k] = now_s() - t0;
        free(f2);
    }
    blocks_voxels = (double)st.blocks * 512;
    for (k = 0; k < runs; k++) {
        if (decode_all(file, size, 0, &tm))
            return 1;
        t_dec[k] = tm.seconds;
        if (decode_all(file, size, 1, &tm))
            return 1;
        t_ent[k] = tm.seconds;
        if (decode_all(file, size, 2, &tm))
            return 1;
        t_fast[k] = tm.seconds;
    }
    printf("pelvis_512x512x150_u16 (12-bit CT), s = 1: %zu bytes, %.4f bits/voxel, SNR %.2f dB\n", size,
           8.0 * size / voxels, st.snr_db);
    printf("  %u macro-blocks, %llu 8^3 blocks (%.1f%% more voxels than the volume: the 3-voxel overlap),"
           " %.1f%% with all AC zero\n",
           st.macroblocks, (unsigned long long)st.blocks, 100.0 * (blocks_voxels / voxels - 1),
           100.0 * st.zero_ac_blocks / st.blocks);
    printf("  medians of %d runs; Mvoxels/s counts the volume's %.0f voxels\n", runs, voxels);
    {
        double e = median(t_enc, runs), d = median(t_dec, runs), h = median(t_ent, runs), fa = median(t_fast, runs);
        double fr = median(t_fresh, runs);
        printf("  encode (3 passes)            %8.3f s  %8.1f Mvoxels/s  (workspace and output kept; min %.3f s, %.1f)\n", e,
               voxels / e / 1e6, t_enc[0], voxels / t_enc[0] / 1e6);
        printf("    passes (medians): 1 statistics %.3f s, 2 DC sizes %.3f s, 3 coding + reconstruction %.3f s\n",
               median(t_p[0], runs), median(t_p[1], runs), median(t_p[2], runs));
        printf("  encode, workspace and output allocated for each run  %.3f s  %.1f Mvoxels/s (their page faults)\n", fr,
               voxels / fr / 1e6);
        printf("  decode (entropy + IDCT)      %8.3f s  %8.1f Mvoxels/s  (%.1f Mvoxels/s of decoded blocks)\n", d,
               voxels / d / 1e6, blocks_voxels / d / 1e6);
        printf("  decode with the fast IDCT    %8.3f s  %8.1f Mvoxels/s  (%.2fx the default, same run)\n", fa,
               voxels / fa / 1e6, d / fa);
        printf("  entropy decode + block stats %8.3f s  %8.1f Mvoxels/s\n", h, voxels / h / 1e6);
        printf("  decode target: >= 200 Mvoxels/s per core: %s\n", voxels / d / 1e6 >= 200 ? "met" : "NOT met");
        printf("  encode target: >= 100 Mvoxels/s per core: %s\n", voxels / e / 1e6 >= 100 ? "met" : "NOT met");
    }
    {
        double m1, m2, d1, d2;
        m1 = median(t_mt[0], runs);
        m2 = median(t_mt[1], runs);
        d1 = t_mt[0][0]; /* sorted by median() */
        d2 = t_mt[1][0];
        printf("\nparallel encoder (dctvol_encode_mt), %d runs each, interleaved with the encodes above, %u CPUs online:\n",
               runs, dctvol_cpu_count());
        printf("  1 thread   min %6.3f s (%6.1f Mvoxels/s)  median %6.3f s (%6.1f Mvoxels/s)\n", d1, voxels / d1 / 1e6,
               m1, voxels / m1 / 1e6);
        printf("  2 threads  min %6.3f s (%6.1f Mvoxels/s)  median %6.3f s (%6.1f Mvoxels/s)\n", d2, voxels / d2 / 1e6,
               m2, voxels / m2 / 1e6);
        printf("  2 threads / 1 thread: %.2fx (min), %.2fx (median); files %s dctvol_encode's\n", d1 / d2, m1 / m2,
               same ? "identical to" : "DIFFERENT from");
        printf("  parallel target: 2 threads >= 1.8x 1 thread: %s\n", m1 / m2 >= 1.8 ? "met" : "NOT met");
    }
    bench_pool_decode(file, size, runs, voxels);
    benc_free(&be);
    free(file);
    free(v.data);
    return 0;
}
