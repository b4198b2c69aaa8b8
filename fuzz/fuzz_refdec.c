/*
 * fuzz_refdec.c - differential: the library against the second decoder of
 * docs/FORMAT.md (tests/ref/ref_decode.c, written from the text alone) on
 * the same bytes.
 *
 * Input: a .dcv; it is run with its CRCs recomputed (fuzz_fix_crcs), so that
 * the mutations reach the rules behind the checksums. The library decodes
 * the whole file (open with the length told, the geometry block, the
 * residual layer of a 1.2 file, every macro-block exactly, the owned voxels
 * assembled); the reference decodes it as
 * well. The contract:
 *  - what the reference accepts the library accepts, to the same voxels;
 *  - what the library rejects the reference rejects;
 *  - the library may accept only what the text says a decoder of one
 *    macro-block cannot see: a segment layout other than the chain of
 *    section 1, or an index range that is not the decoded range
 *    (REF_E_INDEX with the library's entries all valid, REF_E_RANGE).
 * Which error each reports first is not compared: inside one macro-block
 * the two may meet different broken rules first.
 * Files over fuzz_decode's caps (macro-blocks, voxels) are skipped.
 */
#include "fuzz_common.h"

#include "../tests/ref/ref_decode.c"

static dctvol_decoder dec;
static uint8_t fixed[FUZZ_MAX_INPUT];
static uint16_t mbuf[DCTVOL_MB_VOXELS];
static int32_t vol[FUZZ_DECODE_MAX_WORK];

/* The library on the whole file: 0 and vol[] filled, or the first error. */
static int lib_whole(const uint8_t *d, size_t size, dctvol_info *h)
{
    dctvol_source src;
    fuzz_mem m;
    dctvol_limits lim;
    dctvol_geometry g;
    dctvol_residual res;
    uint32_t mb;
    int r;
    memset(&lim, 0, sizeof lim);
    lim.max_voxels = FUZZ_DECODE_MAX_WORK;
    fuzz_source(&src, &m, d, size, 1);
    if ((r = dctvol_decoder_open(&dec, &src, &lim)) != 0)
        return r;
    FUZZ_CHECK(dctvol_decoder_info(&dec, h) == 0);
    if ((r = dctvol_decoder_geometry(&dec, &g)) != 0 || (r = dctvol_decoder_residual(&dec, &res)) != 0)
        return r;
    for (mb = 0; mb < h->mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t x, y, z;
        if ((r = dctvol_mb_info_get(&dec, mb, &mi)) != 0 ||
            (r = dctvol_decode_mb_exact(&dec, &res, mb, mbuf, sizeof mbuf)) != 0)
            return r;
        for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
            for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
                for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++)
                    vol[((size_t)z * h->dims[1] + y) * h->dims[0] + x] =
                        fuzz_mb_voxel(mbuf, h->type, x - mi.origin[0], y - mi.origin[1], z - mi.origin[2]);
    }
    return 0;
}

static void one(const uint8_t *d, size_t size)
{
    dctvol_info h;
    ref_volume rv;
    int l, r;
    if (fuzz_too_big(d, size, FUZZ_DECODE_MAX_MB, FUZZ_DECODE_MAX_WORK))
        return;
    l = lib_whole(d, size, &h);
    fuzz_check_error(l);
    if (l == DCTVOL_E_LIMIT)
        return;
    r = ref_decode(d, size, &rv, NULL, 0);
    if (r == 0) {
        size_t i, n = (size_t)rv.dims[0] * rv.dims[1] * rv.dims[2];
        FUZZ_CHECK(l == 0);
        FUZZ_CHECK(rv.dims[0] == h.dims[0] && rv.dims[1] == h.dims[1] && rv.dims[2] == h.dims[2]);
        for (i = 0; i < n; i++)
            FUZZ_CHECK(rv.vox[i] == vol[i]);
        ref_volume_free(&rv);
        return;
    }
    FUZZ_CHECK(r != REF_E_NOMEM);
    if (l == 0)
        FUZZ_CHECK(r == REF_E_INDEX || r == REF_E_RANGE);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    if (fuzz_fix_crcs(data, size, fixed, sizeof fixed))
        one(fixed, size);
    else
        one(data, size);
    return 0;
}
