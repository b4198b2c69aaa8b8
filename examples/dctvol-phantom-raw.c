/*
 * dctvol-phantom-raw - write a built-in phantom (the 3D Shepp-Logan head,
 * dctvol_phantom_read_slices, or the CT-like head, dctvol_ct_phantom_read_
 * slices) as a headerless little-endian raw volume.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

static void usage(void)
{
    printf("usage: dctvol-phantom-raw OUT.raw --dims XxYxZ [--kind shepp|ct] [--type u8|u16|i16]\n"
           "                          [--bits N] [--noise HU] [--seed N]\n"
           "\n"
           "Writes a built-in head phantom as a raw volume: X*Y*Z voxels, x fastest,\n"
           "little-endian. It fills the whole box (stretched to its aspect).\n"
           "\n"
           "  --dims XxYxZ   size in voxels (required)\n"
           "  --kind K       shepp (default): the 3D Shepp-Logan head phantom; ct: a\n"
           "                 CT-like head (skin, fat, skull, brain, ventricles, vessels,\n"
           "                 a bone rod), Hounsfield units + 1024 at 12 bits, with noise\n"
           "  --noise HU     ct: amplitude of the uniform noise, 0..4095 HU (default %d)\n"
           "  --seed N       ct: seed of the noise, 0..2147483647 (default 0)\n"
           "  --type T       u8, u16 (default) or i16\n"
           "  --bits N       bits used, 1..8 or 1..16 (default 8 for u8, else 12);\n"
           "                 shepp: background 0 (i16: the lowest value), skull the\n"
           "                 highest\n",
           DCTVOL_CT_NOISE);
}

int main(int argc, char **argv)
{
    dctvol_phantom ph;
    dctvol_ct_phantom ct;
    tool_phantom_kind kind = {0, 0, 0, NULL};
    const char *out_path;
    uint32_t dims[3] = {0, 0, 0};
    unsigned type = DCTVOL_U16;
    long bits = -1;
    size_t slice_vox;
    uint64_t total;
    void *buf;
    tool_out out;
    uint32_t z;
    int i, err;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 2 || argv[1][0] == '-')
        tool_usage_error(NULL, "missing output file");
    out_path = argv[1];
    for (i = 2; i < argc; i++) {
        if (!tool_phantom_opt(argc, argv, &i, dims, &type, &bits) && !tool_phantom_kind_opt(argc, argv, &i, &kind))
            tool_usage_error(argv[i], "unknown option");
    }
    tool_phantom_check(dims, type, &bits);
    tool_phantom_kind_check(&kind);
    if (tool_volume_bytes(dims, type, &total) != 0 ||
        (uint64_t)dims[0] * dims[1] > SIZE_MAX / tool_type_bytes(type)) {
        tool_error(out_path, "volume too large");
        return TOOL_EXIT_FAIL;
    }

    ph.dims[0] = dims[0];
    ph.dims[1] = dims[1];
    ph.dims[2] = dims[2];
    ph.type = type;
    ph.bits = (unsigned)bits;
    memcpy(ct.dims, dims, sizeof ct.dims);
    ct.type = type;
    ct.bits = (unsigned)bits;
    ct.noise = kind.noise;
    ct.seed = kind.seed;
    slice_vox = (size_t)dims[0] * dims[1];
    if (slice_vox == 0) /* not reached: tool_phantom_check requires --dims (said for the analyzers) */
        return TOOL_EXIT_USAGE;
    buf = malloc(slice_vox * tool_type_bytes(type));
    if (buf == NULL) {
        tool_error(out_path, "out of memory");
        return TOOL_EXIT_FAIL;
    }
    if (tool_out_open(&out, out_path) != 0) {
        free(buf);
        return TOOL_EXIT_FAIL;
    }
    for (z = 0; z < dims[2]; z++) {
        err = kind.ct ? dctvol_ct_phantom_read_slices(&ct, z, 1, buf)
                      : dctvol_phantom_read_slices(&ph, z, 1, buf);
        if (err != 0) {
            tool_error_code(out_path, err);
            goto fail;
        }
        tool_host_to_le(buf, slice_vox, type);
        if (fwrite(buf, tool_type_bytes(type), slice_vox, out.f) != slice_vox) {
            tool_error(out_path, "write failed");
            goto fail;
        }
    }
    free(buf);
    return tool_out_commit(&out) == 0 ? 0 : TOOL_EXIT_FAIL;

fail:
    free(buf);
    tool_out_abort(&out);
    return TOOL_EXIT_FAIL;
}
