/*
 * render_raw.c - the "original" input: an uncompressed volume read one
 * macro-block at a time, one row of voxels per read call, into the same
 * buffer the decoder fills, so that classification and ray segments are the
 * code used for compressed data. There is no index here, hence no skipping:
 * this is the baseline that the compressed path is measured against.
 */
#include <string.h>

#include "internal.h"
#include "render_internal.h"

int dctvol_raw_info(const dctvol_raw_volume *v, dctvol_info *info)
{
    unsigned a, bits;
    uint64_t total = 1;
    if (!v || !info || !v->src.read)
        return DCTVOL_E_ARG;
    if (v->type < DCTVOL_U8 || v->type > DCTVOL_I16)
        return DCTVOL_E_ARG;
    bits = v->bits ? v->bits : (v->type == DCTVOL_U8 ? 8u : 16u);
    if (bits > (v->type == DCTVOL_U8 ? 8u : 16u))
        return DCTVOL_E_ARG;
    memset(info, 0, sizeof *info);
    for (a = 0; a < 3; a++) {
        if (v->dims[a] < 1 || v->dims[a] > DCTVOL_MAX_DIM)
            return DCTVOL_E_DIMS;
        dctvol__xf s; /* finite and >= 0, read as bits (no floating-point arithmetic) */
        if (dctvol__xf_f32(v->spacing[a], &s) || dctvol__xf_sign(s) < 0)
            return DCTVOL_E_ARG;
        info->dims[a] = v->dims[a];
        info->spacing[a] = dctvol__xf_sign(s) > 0 ? v->spacing[a] : 1.0f;
        info->mb_count[a] = dctvol_mb_count(v->dims[a]);
        total *= info->mb_count[a];
    }
    if (total > DCTVOL_MAX_MB)
        return DCTVOL_E_DIMS;
    info->mb_total = (uint32_t)total;
    info->type = v->type;
    info->bits = bits;
    dctvol__range(v->type, bits, &info->level_shift, &info->vmin, &info->vmax);
    return 0;
}

/* Fill r->w.v.vox (value - vmin) for the macro-block set up in r->mb. */
int dctvol__raw_fill(dctvol_renderer *r, const dctvol_raw_volume *v)
{
    const unsigned bpv = v->type == DCTVOL_U8 ? 1u : 2u;
    const uint32_t *o = r->mb.origin, *sz = r->mb.size;
    const int32_t vmin = r->vmin, vrange = r->vmax - r->vmin;
    uint32_t n[3], x, y, z, a;
    uint16_t *vox = r->w.v.vox;
    uint8_t row[DCTVOL_MB * 2];
    for (a = 0; a < 3; a++)
        n[a] = r->dims[a] - o[a] < sz[a] ? r->dims[a] - o[a] : sz[a]; /* rows inside the volume */
    for (z = 0; z < n[2]; z++) {
        for (y = 0; y < n[1]; y++) {
            uint16_t *d = vox + (z * DCTVOL_MB + y) * DCTVOL_MB;
            uint64_t off = v->offset + (((uint64_t)(o[2] + z) * r->dims[1] + o[1] + y) * r->dims[0] + o[0]) * bpv;
            int err = v->src.read(v->src.ctx, off, row, (size_t)n[0] * bpv);
            if (err)
                return err < 0 ? err : DCTVOL_E_IO;
            r->stats.bytes_read += (uint64_t)n[0] * bpv;
            /* value - vmin, clamped to the declared bit depth */
            for (x = 0; x < n[0]; x++) {
                int32_t u = bpv == 1 ? row[x] : (int32_t)(row[2 * x] | (row[2 * x + 1] << 8));
                if (v->type == DCTVOL_I16 && u >= 32768)
                    u -= 65536;
                u -= vmin;
                d[x] = (uint16_t)(u < 0 ? 0 : u > vrange ? vrange : u);
            }
            /* values past the volume repeat its last voxel, as the codec does */
            for (; x < sz[0]; x++)
                d[x] = d[n[0] - 1];
        }
        for (; y < sz[1]; y++)
            memcpy(vox + (z * DCTVOL_MB + y) * DCTVOL_MB, vox + (z * DCTVOL_MB + n[1] - 1) * DCTVOL_MB,
                   sz[0] * sizeof *vox);
    }
    for (; z < sz[2]; z++)
        memcpy(vox + z * DCTVOL_MB * DCTVOL_MB, vox + (n[2] - 1) * DCTVOL_MB * DCTVOL_MB,
               DCTVOL_MB * DCTVOL_MB * sizeof *vox);
    return 0;
}
