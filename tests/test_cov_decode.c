/*
 * test_cov_decode.c - a DC segment whose bits are wrong but whose checksums
 * are right (every CRC recomputed after the change), so that the decoder's
 * own checks of the coded data, not the CRC, must catch what can be caught:
 * every byte of every macro-block's DC segment, XORed with a few masks.
 * For each such file:
 *  - dctvol_decode_dc_preview either fails with a data error naming that
 *    macro-block (dctvol_decoder_error_mb), or succeeds and every preview
 *    voxel owned by another macro-block is exactly as in the original (a
 *    macro-block decodes from its own bytes only);
 *  - dctvol_mb_block_stats and dctvol_decode_mb of that macro-block agree:
 *    both succeed or both fail with the same code;
 *  - the other macro-blocks still decode exactly as in the original.
 * Both outcomes must occur, so that the test cannot pass vacuously.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "internal.h"
#include "util.h"

static dctvol_decoder g_dec;
static uint16_t g_mb[DCTVOL_MB_VOXELS];

static void wr32le(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static int is_data_error(int e)
{
    return e == DCTVOL_E_HUFF_CODE || e == DCTVOL_E_SEGMENT || e == DCTVOL_E_OVERRUN || e == DCTVOL_E_COEF ||
           e == DCTVOL_E_SYNTAX;
}

static void test_dc_segment_checked_past_crc(void **state)
{
    static const uint8_t masks[] = {0x01, 0x08, 0x40, 0xff};
    tvol t;
    uint8_t *file, *bad;
    size_t size, n, i;
    dctvol_source src;
    dctvol_mem_reader mem;
    dctvol_info info;
    dctvol_mb_info *mi;
    uint16_t *ref_mb;
    int32_t *ref_prev, *prev;
    uint32_t *owner, mb, m, k;
    unsigned failed = 0, passed = 0, checked_others = 0;
    (void)state;

    tvol_make(&t, VOL_PHANTOM, 40, 36, 30, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    dctvol_source_memory(&src, &mem, file, size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, &info), 0);
    assert_true(info.mb_total >= 4);

    /* the original: index entries, macro-blocks, preview, owner of each preview voxel */
    mi = (dctvol_mb_info *)calloc(info.mb_total, sizeof *mi);
    ref_mb = (uint16_t *)calloc((size_t)info.mb_total * DCTVOL_MB_VOXELS, sizeof *ref_mb);
    n = (size_t)((info.dims[0] + 7) / 8) * ((info.dims[1] + 7) / 8) * ((info.dims[2] + 7) / 8);
    ref_prev = (int32_t *)calloc(n, sizeof *ref_prev);
    prev = (int32_t *)calloc(n, sizeof *prev);
    owner = (uint32_t *)calloc(n, sizeof *owner);
    bad = (uint8_t *)malloc(size);
    assert_non_null(mi);
    assert_non_null(ref_mb);
    assert_non_null(ref_prev);
    assert_non_null(prev);
    assert_non_null(owner);
    assert_non_null(bad);
    for (mb = 0; mb < info.mb_total; mb++) {
        assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi[mb]), 0);
        assert_int_equal(dctvol_decode_mb(&g_dec, mb, ref_mb + (size_t)mb * DCTVOL_MB_VOXELS,
                                          DCTVOL_MB_VOXELS * sizeof(uint16_t)),
                         0);
    }
    assert_int_equal(dctvol_decode_dc_preview(&g_dec, ref_prev, n), 0);
    {
        const uint32_t pd0 = (info.dims[0] + 7) / 8, pd1 = (info.dims[1] + 7) / 8, pd2 = (info.dims[2] + 7) / 8;
        uint32_t u, v, w, a, c[3], ix[3], r;
        for (w = 0; w < pd2; w++)
            for (v = 0; v < pd1; v++)
                for (u = 0; u < pd0; u++) {
                    c[0] = 8 * u + 4;
                    c[1] = 8 * v + 4;
                    c[2] = 8 * w + 4;
                    for (a = 0; a < 3; a++) {
                        if (c[a] > info.dims[a] - 1)
                            c[a] = info.dims[a] - 1;
                        dctvol_global_to_local(info.dims[a], c[a], &ix[a], &r);
                    }
                    owner[((size_t)w * pd1 + v) * pd0 + u] = dctvol_mb_index(&g_dec, ix[0], ix[1], ix[2]);
                }
    }

    for (mb = 0; mb < info.mb_total; mb++) {
        const size_t entry = (size_t)info.index_offset + (size_t)mb * DCTVOL__INDEX_ENTRY;
        for (i = 0; i < mi[mb].dc_size; i++)
            for (k = 0; k < sizeof masks; k++) {
                dctvol_block_stats st[DCTVOL_MB_BLOCKS];
                int p, s, d;
                memcpy(bad, file, size);
                bad[mi[mb].dc_offset + i] ^= masks[k];
                wr32le(bad + entry + DCTVOL__E_DCCRC, dctvol_crc32(0, bad + mi[mb].dc_offset, mi[mb].dc_size));
                t_fix_entry_crc(bad, mb);
                dctvol_source_memory(&src, &mem, bad, size);
                assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);

                p = dctvol_decode_dc_preview(&g_dec, prev, n);
                if (p != 0) {
                    assert_true(is_data_error(p));
                    assert_int_equal(dctvol_decoder_error_mb(&g_dec), mb);
                    failed++;
                } else {
                    size_t j;
                    for (j = 0; j < n; j++)
                        if (owner[j] != mb) {
                            assert_int_equal(prev[j], ref_prev[j]);
                            checked_others++;
                        }
                    passed++;
                }
                s = dctvol_mb_block_stats(&g_dec, mb, st, DCTVOL_MB_BLOCKS);
                d = dctvol_decode_mb(&g_dec, mb, g_mb, sizeof g_mb);
                assert_int_equal(s, d);
                if (s != 0) {
                    assert_true(is_data_error(s));
                    assert_int_equal(dctvol_decoder_error_mb(&g_dec), mb);
                }
                /* a DC segment the preview rejects, the full decode rejects too */
                if (p != 0)
                    assert_true(d != 0);
                /* the other macro-blocks are untouched */
                for (m = 0; m < info.mb_total; m++) {
                    if (m == mb)
                        continue;
                    memset(g_mb, 0, sizeof g_mb); /* only the voxels inside are written */
                    assert_int_equal(dctvol_decode_mb(&g_dec, m, g_mb, sizeof g_mb), 0);
                    assert_memory_equal(g_mb, ref_mb + (size_t)m * DCTVOL_MB_VOXELS, sizeof g_mb);
                }
            }
    }
    assert_true(failed > 0);
    assert_true(passed > 0);
    assert_true(checked_others > 0);
    free(mi);
    free(ref_mb);
    free(ref_prev);
    free(prev);
    free(owner);
    free(bad);
    free(file);
    tvol_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dc_segment_checked_past_crc),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
