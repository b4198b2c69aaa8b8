/*
 * dctvol-decompress - decode a whole .dcv volume back to raw little-endian
 * voxels. Macro-blocks are decoded one at a time in file order; each voxel
 * is taken from the macro-block that owns it (eq. 13-14: own_lo..own_hi of
 * dctvol_mb_info), and a slab of owned slices (at most 32 x X x Y voxels) is
 * written out when its last macro-block is done: memory stays bounded by one
 * slab, whatever the depth of the volume.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

static void usage(void)
{
    printf("usage: dctvol-decompress IN.dcv OUT.raw\n"
           "\n"
           "Decodes every macro-block of IN.dcv and writes the volume as a headerless raw\n"
           "file: X*Y*Z voxels of the file's type, x fastest, little-endian (use\n"
           "dctvol-info to see the dimensions and type).\n");
}

/* The owned box lies inside the macro-block and inside slab [zlo, zhi]. */
static int geometry_ok(const dctvol_mb_info *m, const uint32_t dims[3], uint32_t zlo, uint32_t zhi)
{
    int k;
    for (k = 0; k < 3; k++)
        if (m->own_lo[k] > m->own_hi[k] || m->own_hi[k] >= dims[k] ||
            m->own_lo[k] < m->origin[k] || m->own_hi[k] - m->origin[k] >= m->size[k] ||
            m->size[k] > DCTVOL_MB)
            return 0;
    return m->own_lo[2] >= zlo && m->own_hi[2] <= zhi;
}

/* Copy the owned part of a decoded macro-block into the slab (slices zlo..). */
static void place(const dctvol_mb_info *m, const void *mb, void *slab, const uint32_t dims[3],
                  uint32_t zlo, unsigned bytes)
{
    size_t row = (size_t)(m->own_hi[0] - m->own_lo[0] + 1) * bytes;
    uint32_t y, z;
    for (z = m->own_lo[2]; z <= m->own_hi[2]; z++)
        for (y = m->own_lo[1]; y <= m->own_hi[1]; y++) {
            size_t src = (((size_t)(z - m->origin[2]) * DCTVOL_MB + (y - m->origin[1])) *
                              DCTVOL_MB +
                          (m->own_lo[0] - m->origin[0])) *
                         bytes;
            size_t dst = (((size_t)(z - zlo) * dims[1] + y) * dims[0] + m->own_lo[0]) * bytes;
            memcpy((unsigned char *)slab + dst, (const unsigned char *)mb + src, row);
        }
}

int main(int argc, char **argv)
{
    static dctvol_decoder dec;
    static uint16_t mbuf[DCTVOL_MB_VOXELS]; /* one macro-block, either type */
    const char *in_path, *out_path;
    dctvol_source src;
    dctvol_info info;
    dctvol_mb_info m;
    tool_out out;
    unsigned bytes;
    uint32_t pz, lo, hi, depth = 1, mb, per_slab; /* depth: the tallest slab, >= 1 */
    size_t slice;
    void *slab = NULL;
    FILE *f;
    int err;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc != 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs an input and an output file");
    in_path = argv[1];
    out_path = argv[2];

    f = fopen(in_path, "rb");
    if (f == NULL) {
        tool_error(in_path, "cannot open");
        return TOOL_EXIT_FAIL;
    }
    if ((err = dctvol_source_file(&src, f)) != 0 ||
        (err = dctvol_decoder_open(&dec, &src, NULL)) != 0 ||
        (err = dctvol_decoder_info(&dec, &info)) != 0) {
        tool_error_code(in_path, err);
        fclose(f);
        return TOOL_EXIT_FAIL;
    }
    bytes = tool_type_bytes(info.type);
    for (pz = 0; pz < info.mb_count[2]; pz++) {
        dctvol_mb_owned(info.dims[2], pz, &lo, &hi);
        if (hi - lo + 1 > depth)
            depth = hi - lo + 1;
    }
    slice = (size_t)info.dims[0] * info.dims[1];
    if (slice > SIZE_MAX / bytes / depth || (slab = malloc(slice * bytes * depth)) == NULL) {
        tool_error(in_path, "out of memory for a slab of %lu slices", (unsigned long)depth);
        fclose(f);
        return TOOL_EXIT_FAIL;
    }
    if (tool_out_open(&out, out_path) != 0)
        goto fail_in;

    per_slab = info.mb_count[0] * info.mb_count[1];
    for (pz = 0; pz < info.mb_count[2]; pz++) {
        dctvol_mb_owned(info.dims[2], pz, &lo, &hi);
        /* File order is x fastest, then y, then z: slab pz is one run of it. */
        for (mb = pz * per_slab; mb < (pz + 1) * per_slab; mb++) {
            if ((err = dctvol_mb_info_get(&dec, mb, &m)) != 0 ||
                (err = dctvol_decode_mb(&dec, mb, mbuf, sizeof mbuf)) != 0) {
                tool_error_decoder(in_path, &dec, err, mb);
                goto fail;
            }
            if (!geometry_ok(&m, info.dims, lo, hi)) {
                tool_error(in_path, "macro-block %lu: owned voxels outside the slab",
                           (unsigned long)mb);
                goto fail;
            }
            place(&m, mbuf, slab, info.dims, lo, bytes);
        }
        tool_host_to_le(slab, slice * (hi - lo + 1), info.type);
        if (fwrite(slab, bytes, slice * (hi - lo + 1), out.f) != slice * (hi - lo + 1)) {
            tool_error(out_path, "write failed");
            goto fail;
        }
    }
    free(slab);
    fclose(f);
    return tool_out_commit(&out) == 0 ? 0 : TOOL_EXIT_FAIL;

fail:
    tool_out_abort(&out);
fail_in:
    free(slab);
    fclose(f);
    return TOOL_EXIT_FAIL;
}
