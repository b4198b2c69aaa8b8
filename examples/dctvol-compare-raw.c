/*
 * dctvol-compare-raw - compare two raw volumes of one size and type (the
 * original and the output of dctvol-decompress): max abs difference, SNR
 * (Yeo and Liu eq. 19, the first file as the reference) and PSNR. Optional
 * thresholds make it a test oracle: the exit code is 1 when one is missed.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

static void usage(void)
{
    printf("usage: dctvol-compare-raw A.raw B.raw --dims XxYxZ --type u8|u16|i16 [--bits N]\n"
           "                          [--max-err E] [--min-snr dB] [--min-psnr dB]\n"
           "\n"
           "Compares two headerless little-endian raw volumes voxel by voxel and prints\n"
           "the max |A-B|, the number of voxels that differ, SNR = 10 log10(sum A^2 /\n"
           "sum (A-B)^2) and PSNR with peak 2^bits - 1 (bits default: the whole type).\n"
           "Exits 1 when a given threshold is not met, 2 on a usage error.\n");
}

static int32_t voxel(const void *buf, unsigned type, size_t k)
{
    if (type == DCTVOL_U8)
        return ((const uint8_t *)buf)[k];
    if (type == DCTVOL_U16)
        return ((const uint16_t *)buf)[k];
    return ((const int16_t *)buf)[k];
}

static int open_raw(dctvol_raw_file *r, const char *path, const uint32_t dims[3], unsigned type,
                    uint64_t need)
{
    long long size;
    r->f = fopen(path, "rb");
    if (r->f == NULL) {
        tool_error(path, "cannot open");
        return -1;
    }
    if (fseeko(r->f, 0, SEEK_END) != 0 || (size = (long long)ftello(r->f)) < 0) {
        tool_error(path, "cannot find its size");
        return -1;
    }
    if ((uint64_t)size != need) {
        tool_error(path, "has %lld bytes, but %lux%lux%lu %s needs %llu", size,
                   (unsigned long)dims[0], (unsigned long)dims[1], (unsigned long)dims[2],
                   tool_type_name(type), (unsigned long long)need);
        return -1;
    }
    r->base = 0;
    memcpy(r->dims, dims, sizeof r->dims);
    r->type = type;
    return 0;
}

int main(int argc, char **argv)
{
    const char *v;
    uint32_t dims[3] = {0, 0, 0};
    unsigned type = 0;
    long bits = 0;
    double max_err = -1, min_snr = -HUGE_VAL, min_psnr = -HUGE_VAL;
    double sum_sq = 0, err_sq = 0, snr, psnr, peak;
    uint64_t need, differ = 0, nvox;
    uint32_t maxdiff = 0, z;
    dctvol_raw_file a, b;
    void *ba = NULL, *bb = NULL;
    size_t slice, k;
    int i, err, rc = TOOL_EXIT_FAIL;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs two input files");
    for (i = 3; i < argc; i++) {
        if (tool_opt(argc, argv, &i, "--dims", &v)) {
            if (tool_parse_dims(v, dims) != 0)
                tool_usage_error("--dims", "expected XxYxZ, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--type", &v)) {
            if (tool_parse_type(v, &type) != 0)
                tool_usage_error("--type", "expected u8, u16 or i16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--bits", &v)) {
            if (tool_parse_long(v, 1, 16, &bits) != 0)
                tool_usage_error("--bits", "expected 1..16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--max-err", &v)) {
            if (tool_parse_double(v, 0, 1e9, &max_err) != 0)
                tool_usage_error("--max-err", "expected a number >= 0, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--min-snr", &v)) {
            if (tool_parse_double(v, -1e9, 1e9, &min_snr) != 0)
                tool_usage_error("--min-snr", "expected a number, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--min-psnr", &v)) {
            if (tool_parse_double(v, -1e9, 1e9, &min_psnr) != 0)
                tool_usage_error("--min-psnr", "expected a number, not \"%s\"", v);
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    if (dims[0] == 0 || type == 0)
        tool_usage_error(NULL, "--dims and --type are required");
    if (bits == 0)
        bits = (long)tool_type_bits(type);
    if (tool_volume_bytes(dims, type, &need) != 0 ||
        (uint64_t)dims[0] * dims[1] > SIZE_MAX / 2) {
        tool_error(argv[1], "volume too large");
        return TOOL_EXIT_FAIL;
    }
    a.f = b.f = NULL;
    if (open_raw(&a, argv[1], dims, type, need) != 0 ||
        open_raw(&b, argv[2], dims, type, need) != 0)
        goto done;
    slice = (size_t)dims[0] * dims[1];
    ba = malloc(slice * tool_type_bytes(type));
    bb = malloc(slice * tool_type_bytes(type));
    if (ba == NULL || bb == NULL) {
        tool_error(argv[1], "out of memory");
        goto done;
    }
    for (z = 0; z < dims[2]; z++) {
        if ((err = dctvol_raw_read_slices(&a, z, 1, ba)) != 0) {
            tool_error_code(argv[1], err);
            goto done;
        }
        if ((err = dctvol_raw_read_slices(&b, z, 1, bb)) != 0) {
            tool_error_code(argv[2], err);
            goto done;
        }
        for (k = 0; k < slice; k++) {
            int32_t x = voxel(ba, type, k), y = voxel(bb, type, k);
            uint32_t d = (uint32_t)(x > y ? x - y : y - x);
            sum_sq += (double)x * x;
            err_sq += (double)d * d;
            differ += d != 0;
            if (d > maxdiff)
                maxdiff = d;
        }
    }
    nvox = (uint64_t)slice * dims[2];
    peak = ldexp(1.0, (int)bits) - 1.0;
    snr = err_sq > 0 ? 10.0 * log10(sum_sq / err_sq) : HUGE_VAL;
    psnr = err_sq > 0 ? 10.0 * log10(peak * peak * (double)nvox / err_sq) : HUGE_VAL;
    printf("max_abs_diff %lu differing %llu of %llu snr_db %.3f psnr_db %.3f\n",
           (unsigned long)maxdiff, (unsigned long long)differ, (unsigned long long)nvox, snr,
           psnr);
    rc = tool_stdout_done();
    if (max_err >= 0 && maxdiff > max_err) {
        tool_error(argv[2], "max error %lu exceeds %g", (unsigned long)maxdiff, max_err);
        rc = 1;
    }
    if (snr < min_snr) {
        tool_error(argv[2], "SNR %.3f dB is below %g", snr, min_snr);
        rc = 1;
    }
    if (psnr < min_psnr) {
        tool_error(argv[2], "PSNR %.3f dB is below %g", psnr, min_psnr);
        rc = 1;
    }
done:
    free(ba);
    free(bb);
    if (a.f)
        fclose(a.f);
    if (b.f)
        fclose(b.f);
    return rc;
}
