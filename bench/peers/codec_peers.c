/*
 * codec_peers.c - `make bench-codec-peers`: dctvol's codec against ZFP 1.0 on
 * the same volumes, one thread each, in memory:
 *   - dctvol (dctvol_encode to memory; dctvol_decoder_open + dctvol_decode_mb of
 *     every macro-block, owned voxels copied into the volume in its own type) at
 *     s = 0.5, 1 (the default), 2, 4, 8, and s = 16 .. 512 for the interpolation
 *     below (for 8-bit data s = 16 is Table I's absolute steps, --qbits 12, at s = 1);
 *   - ZFP on the voxels as floats (exact), fixed accuracy (tolerance 2^k) and
 *     fixed rate (its random-access mode, unaligned blocks); the decoded floats
 *     are rounded to the nearest integer and clamped to the type's range before
 *     the errors are counted (what a user storing integers gets).
 * For each: bits per voxel over every byte of the stream (dctvol's .dcv; ZFP's
 * stream with its full header), SNR = 10 log10(sum x^2 / sum e^2) (eq. 19), max
 * |error|, encode and decode speed in Mvoxels/s of the volume: medians of REPS
 * interleaved runs (every configuration encoded and decoded once per round),
 * the float conversion and the rounding outside the timed part. Then the SZ3
 * rows of REFERENCE-NUMBERS.md for the volume (measured elsewhere: sizes and
 * errors only) beside dctvol's SNR interpolated at their bpv (log bpv, linear dB,
 * within dctvol's measured points only). Markdown on stdout.
 *
 *   codec_peers [--reps N] [--ref REFERENCE-NUMBERS.md] PATH:XxYxZ:u8|u16:BITS ...
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <zfp.h>

#include "bench_common.h"

#define MAXCFG 48
#define MAXREPS 15

typedef struct cfg {
    int zfp;        /* 0 dctvol, 1 ZFP accuracy, 2 ZFP rate */
    double param;   /* s, tolerance or rate */
    int extra;      /* dctvol: only for the interpolation */
    size_t bytes;
    double snr, maxerr, enc[MAXREPS], dec[MAXREPS];
} cfg;

static dctvol_decoder dec;

/* a headerless little-endian volume, host-order voxels in v->data */
static int load(bvol *v, const char *path, uint32_t x, uint32_t y, uint32_t z, unsigned type, unsigned bits)
{
    size_t n = (size_t)x * y * z, vb = type == DCTVOL_U8 ? 1 : 2, i;
    FILE *f = fopen(path, "rb");
    memset(v, 0, sizeof *v);
    v->dims[0] = x;
    v->dims[1] = y;
    v->dims[2] = z;
    v->type = type;
    v->bits = bits;
    v->spacing[0] = v->spacing[1] = v->spacing[2] = 1;
    v->bytes = n * vb;
    v->data = malloc(v->bytes);
    if (!f || !v->data || fread(v->data, 1, v->bytes, f) != v->bytes) {
        fprintf(stderr, "codec_peers: cannot read %zu bytes from %s\n", v->bytes, path);
        return -1;
    }
    fclose(f);
    for (i = 0; vb == 2 && i < n; i++) {
        const uint8_t *b = (const uint8_t *)v->data + 2 * i;
        ((uint16_t *)v->data)[i] = (uint16_t)(b[0] | (b[1] << 8));
    }
    return 0;
}

/* eq. 19 and max error of y against x (voxels as doubles) */
static void errors(const bvol *v, const double *y, double *snr, double *maxerr)
{
    size_t n = (size_t)v->dims[0] * v->dims[1] * v->dims[2], i;
    double sx = 0, se = 0, me = 0;
    for (i = 0; i < n; i++) {
        double x = v->type == DCTVOL_U8 ? ((const uint8_t *)v->data)[i] : ((const uint16_t *)v->data)[i];
        double e = x - y[i];
        sx += x * x;
        se += e * e;
        me = fabs(e) > me ? fabs(e) : me;
    }
    *snr = se > 0 ? 10 * log10(sx / se) : INFINITY;
    *maxerr = me;
}

/* decode every macro-block into vol (the voxel type, x fastest), each voxel from its owner */
static int dctvol_decode_all(const uint8_t *file, size_t size, const bvol *v, void *vol)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_mb_info mi;
    uint32_t mb, y, z;
    size_t vb = v->type == DCTVOL_U8 ? 1 : 2;
    int r;
    dctvol_source_memory(&src, &m, file, size);
    if ((r = dctvol_decoder_open(&dec, &src, NULL)) != 0 || (r = dctvol_decoder_info(&dec, &info)) != 0)
        return r;
    for (mb = 0; mb < info.mb_total; mb++) {
        if ((r = dctvol_mb_info_get(&dec, mb, &mi)) != 0 || (r = dctvol_decode_mb(&dec, mb, buf, sizeof buf)) != 0)
            return r;
        for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
            for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++) {
                size_t o = ((size_t)z * v->dims[1] + y) * v->dims[0] + mi.own_lo[0];
                size_t l = ((size_t)(z - mi.origin[2]) * 32 + (y - mi.origin[1])) * 32 + mi.own_lo[0] - mi.origin[0];
                memcpy((uint8_t *)vol + o * vb, (const uint8_t *)buf + l * vb, (mi.own_hi[0] - mi.own_lo[0] + 1) * vb);
            }
    }
    return 0;
}

static void dctvol_run(const bvol *v, cfg *c, void *vol, double *out, int first, double *tenc, double *tdec)
{
    uint8_t *file = NULL;
    size_t size = 0, n = (size_t)v->dims[0] * v->dims[1] * v->dims[2], i;
    dctvol_enc_stats st;
    double t0 = now_s();
    int r = bvol_encode(v, c->param, &file, &size, &st);
    *tenc = now_s() - t0;
    t0 = now_s();
    if (r || dctvol_decode_all(file, size, v, vol)) {
        fprintf(stderr, "codec_peers: dctvol failed at s = %g\n", c->param);
        exit(1);
    }
    *tdec = now_s() - t0;
    c->bytes = size;
    if (first) {
        for (i = 0; i < n; i++)
            out[i] = v->type == DCTVOL_U8 ? ((const uint8_t *)vol)[i] : ((const uint16_t *)vol)[i];
        errors(v, out, &c->snr, &c->maxerr);
    }
    free(file);
}

static void zfp_run(const bvol *v, const float *f, float *g, cfg *c, double *out, double *tenc, double *tdec)
{
    size_t n = (size_t)v->dims[0] * v->dims[1] * v->dims[2], i, cap;
    zfp_field *fi = zfp_field_3d((void *)(uintptr_t)f, zfp_type_float, v->dims[0], v->dims[1], v->dims[2]);
    zfp_field *fo = zfp_field_3d(g, zfp_type_float, v->dims[0], v->dims[1], v->dims[2]);
    zfp_stream *zs = zfp_stream_open(NULL);
    bitstream *bs;
    void *buf;
    double t0, vmax = (double)((1u << v->bits) - 1);
    zfp_stream_set_execution(zs, zfp_exec_serial);
    if (c->zfp == 1)
        zfp_stream_set_accuracy(zs, c->param);
    else
        zfp_stream_set_rate(zs, c->param, zfp_type_float, 3, zfp_false);
    cap = zfp_stream_maximum_size(zs, fi);
    buf = malloc(cap);
    bs = stream_open(buf, cap);
    zfp_stream_set_bit_stream(zs, bs);
    t0 = now_s();
    zfp_stream_rewind(zs);
    if (!zfp_write_header(zs, fi, ZFP_HEADER_FULL) || (c->bytes = zfp_compress(zs, fi)) == 0) {
        fprintf(stderr, "codec_peers: zfp_compress failed\n");
        exit(1);
    }
    *tenc = now_s() - t0;
    t0 = now_s();
    zfp_stream_rewind(zs);
    if (!zfp_read_header(zs, fo, ZFP_HEADER_FULL) || !zfp_decompress(zs, fo)) {
        fprintf(stderr, "codec_peers: zfp_decompress failed\n");
        exit(1);
    }
    *tdec = now_s() - t0;
    for (i = 0; i < n; i++) {
        double y = floor(g[i] + 0.5);
        out[i] = y < 0 ? 0 : y > vmax ? vmax : y;
    }
    stream_close(bs);
    free(buf);
    zfp_stream_close(zs);
    zfp_field_free(fi);
    zfp_field_free(fo);
}

/* dctvol's SNR at bpv b, interpolated in log bpv over its measured points; NAN outside */
static double dctvol_snr_at(const cfg *c, int nc, double voxels, double b)
{
    double lo_b = 0, lo_s = 0, hi_b = 1e300, hi_s = 0;
    int i;
    for (i = 0; i < nc; i++) {
        double bi;
        if (c[i].zfp)
            continue;
        bi = 8.0 * c[i].bytes / voxels;
        if (bi <= b && bi > lo_b) {
            lo_b = bi;
            lo_s = c[i].snr;
        }
        if (bi >= b && bi < hi_b) {
            hi_b = bi;
            hi_s = c[i].snr;
        }
    }
    if (lo_b == 0 || hi_b == 1e300)
        return NAN;
    if (hi_b == lo_b)
        return lo_s;
    return lo_s + (hi_s - lo_s) * (log(b) - log(lo_b)) / (log(hi_b) - log(lo_b));
}

static void print_dsnr(double s)
{
    if (isnan(s))
        printf(" outside dctvol's points |");
    else
        printf(" %.2f |", s);
}

/* SZ3 rows of the reference file's section for this volume */
static void sz3_rows(const char *ref, const char *name, const cfg *c, int nc, double voxels)
{
    char line[1024];
    int in = 0, any = 0;
    FILE *f = ref ? fopen(ref, "r") : NULL;
    if (f == NULL) {
        printf("\n(no %s: SZ3 points left out)\n", ref ? ref : "reference file");
        return;
    }
    while (fgets(line, sizeof line, f)) {
        char eb[64];
        double b, s, me;
        if (strncmp(line, "### ", 4) == 0)
            in = strncmp(line + 4, name, strlen(name)) == 0 && line[4 + strlen(name)] == ' ';
        if (!in || sscanf(line, "| SZ3 | %63s | %lf | %lf | %lf |", eb, &b, &s, &me) != 4)
            continue;
        if (!any) {
            printf("\nSZ3 (absolute error bound, no random access), from %s (measured elsewhere: sizes and "
                   "errors only), beside dctvol's SNR at the same bpv (interpolated):\n\n",
                   ref);
            printf("| SZ3 setting | bpv | SNR dB | max error | dctvol SNR dB at this bpv | dctvol - SZ3 dB |\n");
            printf("|---|---|---|---|---|---|\n");
            any = 1;
        }
        printf("| %s | %.4f | %.2f | %.0f |", eb, b, s, me);
        {
            double d = dctvol_snr_at(c, nc, voxels, b);
            print_dsnr(d);
            if (isnan(d))
                printf(" - |\n");
            else
                printf(" %+.2f |\n", d - s);
        }
    }
    fclose(f);
    if (!any)
        printf("\n(no SZ3 rows for %s in %s)\n", name, ref);
}

int main(int argc, char **argv)
{
    const char *ref = NULL;
    int reps = 5, a;
    printf("dctvol codec vs ZFP %d.%d.%d, one thread, in memory\n", ZFP_VERSION_MAJOR, ZFP_VERSION_MINOR,
           ZFP_VERSION_PATCH);
    for (a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--reps") == 0 && a + 1 < argc) {
            reps = atoi(argv[++a]);
            reps = reps < 1 ? 1 : reps > MAXREPS ? MAXREPS : reps;
        } else if (strcmp(argv[a], "--ref") == 0 && a + 1 < argc) {
            ref = argv[++a];
        } else {
            static cfg c[MAXCFG];
            char path[1000], *p, *q, name[1024];
            unsigned x, y, z, bits;
            char type[8];
            bvol v;
            double voxels, *out, *tenc, *tdec;
            void *vol;
            float *f, *g;
            size_t n, i;
            int nc = 0, k, r, j;
            snprintf(path, sizeof path, "%s", argv[a]);
            p = strchr(path, ':');
            if (!p || sscanf(p + 1, "%ux%ux%u:%7[^:]:%u", &x, &y, &z, type, &bits) != 5 ||
                (strcmp(type, "u8") && strcmp(type, "u16"))) {
                fprintf(stderr, "usage: codec_peers [--reps N] [--ref FILE] PATH:XxYxZ:u8|u16:BITS ...\n");
                return 2;
            }
            *p = 0;
            q = strrchr(path, '/');
            snprintf(name, sizeof name, "%s", q ? q + 1 : path);
            if ((q = strstr(name, ".raw")) != NULL)
                *q = 0;
            if (load(&v, path, x, y, z, strcmp(type, "u8") ? DCTVOL_U16 : DCTVOL_U8, bits))
                return 1;
            n = (size_t)x * y * z;
            voxels = (double)n;
            memset(c, 0, sizeof c);
            for (k = -1; k <= 9; k++) { /* s = 0.5 .. 512 */
                c[nc].param = ldexp(1, k);
                c[nc++].extra = k > 3;
            }
            for (k = -1; k <= (int)bits + 2; k++) { /* tolerances 2^-1 .. 2^(bits+2) */
                c[nc].zfp = 1;
                c[nc++].param = ldexp(1, k);
            }
            {
                static const double rates[] = {0.25, 0.5, 1, 1.5, 2, 3, 4, 6, 8};
                for (k = 0; k < (int)(sizeof rates / sizeof rates[0]); k++) {
                    c[nc].zfp = 2;
                    c[nc++].param = rates[k];
                }
            }
            out = (double *)malloc(n * sizeof *out);
            vol = malloc(n * 2);
            f = (float *)malloc(n * sizeof *f);
            g = (float *)malloc(n * sizeof *g);
            tenc = (double *)malloc(sizeof *tenc * MAXREPS);
            tdec = (double *)malloc(sizeof *tdec * MAXREPS);
            if (!out || !vol || !f || !g || !tenc || !tdec)
                return 1;
            for (i = 0; i < n; i++)
                f[i] = v.type == DCTVOL_U8 ? ((const uint8_t *)v.data)[i] : ((const uint16_t *)v.data)[i];
            for (r = 0; r < reps; r++)
                for (j = 0; j < nc; j++) {
                    if (!c[j].zfp) {
                        dctvol_run(&v, &c[j], vol, out, r == 0, &c[j].enc[r], &c[j].dec[r]);
                    } else {
                        zfp_run(&v, f, g, &c[j], out, &c[j].enc[r], &c[j].dec[r]);
                        if (r == 0)
                            errors(&v, out, &c[j].snr, &c[j].maxerr);
                    }
                }
            printf("\n#### %s (%ux%ux%u %s, %u bits): %d interleaved runs, medians\n\n", name, x, y, z, type, bits,
                   reps);
            printf("| codec | setting | bpv | ratio vs %u bits | SNR dB | max error | encode Mvox/s | decode Mvox/s | "
                   "dctvol SNR dB at this bpv |\n",
                   bits);
            printf("|---|---|---|---|---|---|---|---|---|\n");
            for (j = 0; j < nc; j++) {
                double b = 8.0 * c[j].bytes / voxels, te, td;
                for (k = 0; k < reps; k++) {
                    tenc[k] = c[j].enc[k];
                    tdec[k] = c[j].dec[k];
                }
                te = median(tenc, reps);
                td = median(tdec, reps);
                if (!c[j].zfp)
                    printf("| dctvol | s = %g%s |", c[j].param,
                           c[j].param == 1 ? " (default)" : c[j].extra ? " (extra)" : "");
                else if (c[j].zfp == 1)
                    printf("| ZFP fixed accuracy | tol = %g |", c[j].param);
                else
                    printf("| ZFP fixed rate | rate = %g |", c[j].param);
                printf(" %.4f | %.1f | %.2f | %.0f | %.1f | %.1f |", b, bits / b, c[j].snr, c[j].maxerr,
                       voxels / te / 1e6, voxels / td / 1e6);
                if (c[j].zfp)
                    print_dsnr(dctvol_snr_at(c, nc, voxels, b));
                else
                    printf(" - |");
                printf("\n");
            }
            sz3_rows(ref, name, c, nc, voxels);
            free(out);
            free(vol);
            free(f);
            free(g);
            free(tenc);
            free(tdec);
            free(v.data);
            fflush(stdout);
        }
    }
    return 0;
}
