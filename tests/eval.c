/*
 * eval.c - `make eval`: the paper's Table VII (and Table V's layout cost)
 * for the volumes in ../shared/data, printed as Markdown for
 * docs/ACCURACY.md.
 *
 * (b) is dctvol's file: 3-space-filling 32^3 macro-blocks with adaptive
 * boundary sizes, per-macro-block DC prediction, byte-aligned segments,
 * CRCs and the 48-byte index entries, every byte of the file counted.
 * (a) is a model of plain non-overlapping 8^3 blocks over the volume with
 * the same quantization, zigzag, symbols and optimal 16-bit-limited Huffman
 * codes, one DC prediction chain in raster block order, bits counted
 * exactly from the code lengths (tables included, nothing byte-aligned):
 * the paper's "non-overlapping block" column.
 * Usage: build/eval [DATA_DIR]
 */
#define _POSIX_C_SOURCE 199309L

#include <math.h>

#include "bench_common.h"
#include "internal.h"
#include "huffman.h"

static int32_t voxel(const bvol *v, uint32_t x, uint32_t y, uint32_t z)
{
    size_t i = ((size_t)z * v->dims[1] + y) * v->dims[0] + x;
    return v->type == DCTVOL_U8 ? ((const uint8_t *)v->data)[i]
           : v->type == DCTVOL_U16 ? ((const uint16_t *)v->data)[i] : ((const int16_t *)v->data)[i];
}

/* Size in bytes of layout (a) at scale s. */
static double plain_blocks_bytes(const bvol *v, double s)
{
    static uint64_t dcf[DCTVOL_DC_SYMBOLS], acf[DCTVOL_AC_SYMBOLS];
    uint8_t dcl[DCTVOL_DC_SYMBOLS], acl[DCTVOL_AC_SYMBOLS];
    double qeff[512], amp_bits = 0, bits = 0;
    int32_t shift, vmin, vmax, pred = 0;
    uint32_t bx, by, bz, n;
    memset(dcf, 0, sizeof dcf);
    memset(acf, 0, sizeof acf);
    dctvol__range(v->type, v->bits, &shift, &vmin, &vmax);
    for (n = 0; n < 512; n++)
        qeff[n] = dctvol__qstep(dctvol__plane_of[n], s, v->qbits ? v->qbits : v->bits) / 256.0;
    for (bz = 0; bz < (v->dims[2] + 7) / 8; bz++)
        for (by = 0; by < (v->dims[1] + 7) / 8; by++)
            for (bx = 0; bx < (v->dims[0] + 7) / 8; bx++) {
                int32_t blk[512], q;
                double f[512];
                int64_t sum = 0;
                unsigned x, y, z, run = 0, size;
                for (z = 0; z < 8; z++)
                    for (y = 0; y < 8; y++)
                        for (x = 0; x < 8; x++) {
                            uint32_t gx = 8 * bx + x, gy = 8 * by + y, gz = 8 * bz + z;
                            gx = gx < v->dims[0] ? gx : v->dims[0] - 1;
                            gy = gy < v->dims[1] ? gy : v->dims[1] - 1;
                            gz = gz < v->dims[2] ? gz : v->dims[2] - 1;
                            blk[(z * 8 + y) * 8 + x] = voxel(v, gx, gy, gz) - shift;
                            sum += blk[(z * 8 + y) * 8 + x];
                        }
                dctvol__fdct(blk, f);
                {
                    double t = (double)sum * 0.044194173824159216 / qeff[0];
                    q = (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
                }
                size = dctvol__size_of(q - pred);
                dcf[size]++;
                amp_bits += size;
                pred = q;
                for (n = 1; n < 512; n++) {
                    double t = f[dctvol_zigzag[n]] / qeff[dctvol_zigzag[n]];
                    q = (int32_t)(t < 0 ? t - 0.5 : t + 0.5);
                    if (q == 0) {
                        run++;
                        continue;
                    }
                    while (run >= 16) {
                        acf[0x1E0]++;
                        run -= 16;
                    }
                    size = dctvol__size_of(q);
                    acf[(run << 5) | size]++;
                    amp_bits += size;
                    run = 0;
                }
                if (run)
                    acf[0]++;
            }
    dctvol__huff_lengths(dcf, DCTVOL_DC_SYMBOLS, dcl);
    dctvol__huff_lengths(acf, DCTVOL_AC_SYMBOLS, acl);
    for (n = 0; n < DCTVOL_DC_SYMBOLS; n++)
        bits += (double)dcf[n] * dcl[n] + (dcl[n] ? 16 : 0);
    for (n = 0; n < DCTVOL_AC_SYMBOLS; n++)
        bits += (double)acf[n] * acl[n] + (acl[n] ? 16 : 0);
    return (bits + amp_bits) / 8 + 2 * 32 + 256;
}

/* SNR (eq. 19) and max error of decoding file with the given IDCT. */
static void decoded_quality(const bvol *v, const uint8_t *file, size_t size, unsigned idct, double *snr,
                            uint32_t *maxe)
{
    static dctvol_decoder dec;
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    uint32_t mb;
    double s2 = 0, e2 = 0;
    *maxe = 0;
    dctvol_source_memory(&src, &m, file, size);
    if (dctvol_decoder_open(&dec, &src, NULL) || dctvol_decoder_set_idct(&dec, idct))
        return;
    dctvol_decoder_info(&dec, &info);
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t x, y, z;
        if (dctvol_mb_info_get(&dec, mb, &mi) || dctvol_decode_mb(&dec, mb, buf, sizeof buf))
            return;
        for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
            for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
                for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++) {
                    size_t i = ((size_t)(z - mi.origin[2]) * 32 + (y - mi.origin[1])) * 32 + (x - mi.origin[0]);
                    int32_t d = v->type == DCTVOL_U8 ? ((const uint8_t *)buf)[i] : buf[i];
                    int32_t o = voxel(v, x, y, z);
                    uint32_t ae = (uint32_t)(o > d ? o - d : d - o);
                    s2 += (double)o * o;
                    e2 += (double)(o - d) * (o - d);
                    *maxe = ae > *maxe ? ae : *maxe;
                }
    }
    *snr = 10 * log10(s2 / e2);
}

static void table(bvol *v)
{
    static const double scales[] = {1, 2, 4, 8};
    double voxels = (double)v->dims[0] * v->dims[1] * v->dims[2];
    double store_bits = v->type == DCTVOL_U8 ? 8 : 16;
    int k;
    printf("\n### %s (%ux%ux%u, %u bits used of %g; steps for %u-bit data%s)\n\n", v->name, v->dims[0], v->dims[1],
           v->dims[2], v->bits, store_bits, v->qbits ? v->qbits : v->bits,
           v->qbits == 12 && v->bits != 12 ? ": Table I's absolute steps" : "");
    printf("| s | bpv (b) | ratio vs %g bits | ratio vs %u bits | SNR dB | PSNR dB | max error | bpv (a) | (b) over (a) |\n",
           store_bits, v->bits);
    printf("|---|---|---|---|---|---|---|---|---|\n");
    for (k = 0; k < 4; k++) {
        dctvol_enc_stats st;
        double bpv, a_bpv;
        if (bvol_encode(v, scales[k], NULL, NULL, &st)) {
            printf("| %g | encode failed |\n", scales[k]);
            continue;
        }
        bpv = 8.0 * st.file_size / voxels;
        a_bpv = 8.0 * plain_blocks_bytes(v, scales[k]) / voxels;
        printf("| %g | %.4f | %.1f | %.1f | %.2f | %.2f | %u | %.4f | +%.1f%% |\n", scales[k], bpv, store_bits / bpv,
               v->bits / bpv, st.snr_db, st.psnr_db, st.max_err, a_bpv, 100 * (bpv / a_bpv - 1));
        fflush(stdout);
    }
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    double t0 = now_s();
    bvol v;
    printf("Table VII for the shared volumes (generated by `make eval`; dctvol %s)\n", DCTVOL_VERSION_STRING);
    if (bvol_load(&v, dir, "cthead8_256x256x99_u8.raw", 256, 256, 99, DCTVOL_U8, 8, 1, 1, 2) == 0) {
        table(&v);
        v.qbits = 12;
        table(&v);
        v.qbits = 0;
        {
            /* the same values times 16: a 12-bit range, as the paper's data */
            size_t i, n = (size_t)256 * 256 * 99;
            uint16_t *w = (uint16_t *)malloc(n * 2);
            dctvol_enc_stats st;
            for (i = 0; i < n; i++)
                w[i] = (uint16_t)(((uint8_t *)v.data)[i] * 16);
            free(v.data);
            v.data = w;
            v.type = DCTVOL_U16;
            v.bits = 12;
            v.bytes = n * 2;
            if (bvol_encode(&v, 1.0, NULL, NULL, &st) == 0)
                printf("\ncthead8 values x 16 (12-bit range, 12-bit steps), s = 1: %.4f bpv, SNR %.2f dB, PSNR %.2f dB\n",
                       8.0 * st.file_size / n, st.snr_db, st.psnr_db);
        }
        free(v.data);
    }
    if (bvol_load(&v, dir, "pelvis_512x512x150_u16.raw", 512, 512, 150, DCTVOL_U16, 12, 1, 1, 1) == 0) {
        uint8_t *file;
        size_t size;
        dctvol_enc_stats st;
        table(&v);
        if (bvol_encode(&v, 1.0, &file, &size, &st) == 0) {
            double sa = 0, sf = 0;
            uint32_t ma = 0, mf = 0;
            decoded_quality(&v, file, size, DCTVOL_IDCT_ACCURATE, &sa, &ma);
            decoded_quality(&v, file, size, DCTVOL_IDCT_FAST, &sf, &mf);
            printf("\npelvis s = 1, decoded with each IDCT: accurate SNR %.3f dB (max error %u), fast SNR %.3f dB"
                   " (max error %u)\n", sa, ma, sf, mf);
            free(file);
        }
        free(v.data);
    }
    if (bvol_load(&v, dir, "mri_ch2_181x217x181_u8.raw", 181, 217, 181, DCTVOL_U8, 8, 1, 1, 1) == 0) {
        table(&v);
        v.qbits = 12;
        table(&v);
        free(v.data);
    }
    fprintf(stderr, "eval: %.1f s\n", now_s() - t0);
    return 0;
}
