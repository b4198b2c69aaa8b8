/*
 * fuzz_preview.c - dctvol_decode_dc_preview on a .dcv held in memory.
 *
 * Input: a .dcv file as it is; run as it is and with its CRCs recomputed.
 * Checks (include/dctvol.h): a count below the preview's size is refused;
 * when the preview and the statistics pass of a macro-block both succeed,
 * each preview voxel whose sample point that macro-block owns is the
 * rounded mean of the block holding the point (dctvol_mb_block_stats).
 */
#include "fuzz_common.h"

#define PREVIEW_MAX 8192 /* voxels; FUZZ_DECODE_MAX_MB macro-blocks need at most 6859 */

static dctvol_decoder dec;
static uint8_t fixed[FUZZ_MAX_INPUT];
static int32_t preview[PREVIEW_MAX + 1];
static dctvol_block_stats stats[FUZZ_DECODE_MAX_MB][DCTVOL_MB_BLOCKS];
static int stats_ok[FUZZ_DECODE_MAX_MB];

/* Round half away from zero of v / 256. */
static int32_t round_q8(int32_t v)
{
    return v >= 0 ? (int32_t)(((int64_t)v + 128) / 256) : (int32_t)-((-(int64_t)v + 128) / 256);
}

static void check_against_stats(const dctvol_info *h, const uint32_t pd[3])
{
    uint32_t u[3], mb;
    for (mb = 0; mb < h->mb_total; mb++) {
        dctvol_mb_info m;
        stats_ok[mb] = dctvol_mb_info_get(&dec, mb, &m) == 0 &&
                       dctvol_mb_block_stats(&dec, mb, stats[mb], DCTVOL_MB_BLOCKS) == 0;
    }
    for (u[2] = 0; u[2] < pd[2]; u[2]++)
        for (u[1] = 0; u[1] < pd[1]; u[1]++)
            for (u[0] = 0; u[0] < pd[0]; u[0]++) {
                uint32_t i[3], r[3], a, b, nb[3];
                for (a = 0; a < 3; a++) {
                    uint32_t g = 8 * u[a] + 4 < h->dims[a] ? 8 * u[a] + 4 : h->dims[a] - 1;
                    dctvol_part_owner(h->dims[a], g, dctvol_info_overlap(h), &i[a], &r[a]);
                    nb[a] = dctvol_part_size(h->dims[a], i[a], dctvol_info_overlap(h)) / 8;
                }
                mb = dctvol_mb_index(&dec, i[0], i[1], i[2]);
                FUZZ_CHECK(mb < h->mb_total);
                if (!stats_ok[mb])
                    continue;
                b = (r[2] / 8 * nb[1] + r[1] / 8) * nb[0] + r[0] / 8;
                FUZZ_CHECK(preview[((size_t)u[2] * pd[1] + u[1]) * pd[0] + u[0]] ==
                           round_q8(stats[mb][b].mean_q8));
            }
}

static void one_file(const uint8_t *data, size_t size)
{
    dctvol_source src;
    fuzz_mem fm;
    dctvol_info h;
    uint32_t pd[3];
    size_t count;
    int err;

    fuzz_source(&src, &fm, data, size, 1);
    if (dctvol_decoder_open(&dec, &src, NULL) != 0)
        return;
    FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
    if (h.mb_total > FUZZ_DECODE_MAX_MB)
        return;
    pd[0] = (h.dims[0] + 7) / 8;
    pd[1] = (h.dims[1] + 7) / 8;
    pd[2] = (h.dims[2] + 7) / 8;
    count = (size_t)pd[0] * pd[1] * pd[2];
    FUZZ_CHECK(count <= PREVIEW_MAX);

    FUZZ_CHECK(dctvol_decode_dc_preview(&dec, preview, count - 1) == DCTVOL_E_ARG);
    FUZZ_CHECK(dctvol_decode_dc_preview(&dec, NULL, count) == DCTVOL_E_ARG);
    {
        size_t i;
        for (i = 0; i <= count; i++)
            preview[i] = INT32_MIN; /* no preview value is that far out */
    }
    err = dctvol_decode_dc_preview(&dec, preview, count);
    fuzz_check_error(err);
    FUZZ_CHECK(preview[count] == INT32_MIN);
    if (err) {
        FUZZ_CHECK(dctvol_decoder_error_mb(&dec) < h.mb_total);
        return;
    }
    check_against_stats(&h, pd);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT || fuzz_too_big(data, size, FUZZ_DECODE_MAX_MB, FUZZ_PREVIEW_MAX_WORK))
        return 0;
    one_file(data, size);
    if (fuzz_fix_crcs(data, size, fixed, sizeof fixed))
        one_file(fixed, size);
    return 0;
}
