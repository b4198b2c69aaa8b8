/*
 * dctvol-phantom - compress a built-in phantom (the 3D Shepp-Logan head,
 * dctvol_phantom_read_slices, or the CT-like head, dctvol_ct_phantom_read_
 * slices) of any size straight into a .dcv: the encoder pulls the slices it
 * needs from the procedural phantom, so the raw volume is never stored, in
 * memory or on disk (the encoder's workspace is 32 slices).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol_thread.h"
#include "tool.h"

static void usage(void)
{
    printf("usage: dctvol-phantom OUT.dcv --dims XxYxZ [--kind shepp|ct] [--type u8|u16|i16]\n"
           "                      [--bits N] [--noise HU] [--seed N] [--scale s]\n"
           "                      [--spacing x,y,z] [--threads N] [--quiet]\n"
           "\n"
           "Compresses a built-in phantom (as dctvol-phantom-raw writes it) without\n"
           "storing it raw: memory is the encoder's workspace, 32 slices of X*Y 16-bit\n"
           "values, whatever Z.\n"
           "\n"
           "  --dims XxYxZ   size in voxels (required)\n"
           "  --kind K       shepp (default): the 3D Shepp-Logan head; ct: a CT-like head\n"
           "                 in Hounsfield units + 1024 with noise\n"
           "  --noise HU     ct: amplitude of the uniform noise, 0..4095 HU (default %d)\n"
           "  --seed N       ct: seed of the noise, 0..2147483647 (default 0)\n"
           "  --type T       u8, u16 (default) or i16\n"
           "  --bits N       bits used, 1..8 or 1..16 (default 8 for u8, else 12)\n"
           "  --scale s      quantization scale, %g..%g (default 1)\n"
           "  --spacing x,y,z voxel spacing (default 1,1,1)\n"
           "  --threads N    code on N threads, 1..%d (default: the online CPUs, %u\n"
           "                 here); the same file for every N\n"
           "  --quiet        print nothing but errors\n",
           DCTVOL_CT_NOISE, DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, TOOL_MAX_THREADS, dctvol_cpu_count());
}

int main(int argc, char **argv)
{
    static dctvol_phantom ph;
    static dctvol_ct_phantom ct;
    tool_phantom_kind kind = {0, 0, 0, NULL};
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_enc_stats st;
    tool_progress prog;
    tool_out out;
    const char *out_path, *v;
    uint32_t dims[3] = {0, 0, 0};
    unsigned type = DCTVOL_U16;
    long bits = -1, threads = (long)dctvol_cpu_count();
    double scale = 1.0;
    float spacing[3] = {0, 0, 0};
    size_t ws_size;
    int i, err, quiet = 0;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 2 || argv[1][0] == '-')
        tool_usage_error(NULL, "missing output file");
    out_path = argv[1];
    for (i = 2; i < argc; i++) {
        if (tool_phantom_opt(argc, argv, &i, dims, &type, &bits) ||
            tool_phantom_kind_opt(argc, argv, &i, &kind))
            continue;
        if (tool_opt(argc, argv, &i, "--scale", &v)) {
            if (tool_parse_double(v, DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, &scale) != 0)
                tool_usage_error("--scale", "expected a number in %g..%g, not \"%s\"",
                                 DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, v);
        } else if (tool_opt(argc, argv, &i, "--spacing", &v)) {
            if (tool_parse_spacing(v, spacing) != 0)
                tool_usage_error("--spacing", "expected three numbers x,y,z within 1e-12..1e12 and 1e4 of each other, not \"%s\"",
                                 v);
        } else if (tool_opt(argc, argv, &i, "--threads", &v)) {
            if (tool_parse_long(v, 1, TOOL_MAX_THREADS, &threads) != 0)
                tool_usage_error("--threads", "expected 1..%d, not \"%s\"", TOOL_MAX_THREADS, v);
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            quiet = 1;
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    tool_phantom_check(dims, type, &bits);
    tool_phantom_kind_check(&kind);

    memcpy(ph.dims, dims, sizeof ph.dims);
    ph.type = type;
    ph.bits = (unsigned)bits;
    memcpy(ct.dims, dims, sizeof ct.dims);
    ct.type = type;
    ct.bits = (unsigned)bits;
    ct.noise = kind.noise;
    ct.seed = kind.seed;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, dims, sizeof p.dims);
    memcpy(p.spacing, spacing, sizeof p.spacing);
    p.type = type;
    p.bits = (unsigned)bits;
    p.scale = scale;
    ws_size = threads > 1 ? dctvol_encoder_workspace_size_mt(&p, (unsigned)threads) : dctvol_encoder_workspace_size(&p);
    if (ws_size == 0) {
        tool_error(out_path, "%s", dctvol_strerror(DCTVOL_E_DIMS));
        return TOOL_EXIT_FAIL;
    }
    memset(&io, 0, sizeof io);
    io.workspace = malloc(ws_size);
    io.workspace_size = ws_size;
    if (io.workspace == NULL) {
        tool_error(out_path, "out of memory (%llu bytes of workspace)", (unsigned long long)ws_size);
        return TOOL_EXIT_FAIL;
    }
    io.in_ctx = kind.ct ? (void *)&ct : (void *)&ph;
    io.read_slices = kind.ct ? dctvol_ct_phantom_read_slices : dctvol_phantom_read_slices;
    io.progress = tool_progress_cb;
    io.progress_ctx = &prog;
    tool_progress_init(&prog, quiet, "compressing the phantom");
    if (tool_out_open(&out, out_path) != 0) {
        free(io.workspace);
        return TOOL_EXIT_FAIL;
    }
    io.out_ctx = out.f;
    io.write = dctvol_file_write;
    err = threads > 1 ? dctvol_encode_mt(&p, &io, (unsigned)threads, &st) : dctvol_encode(&p, &io, &st);
    tool_progress_end(&prog);
    free(io.workspace);
    if (err != 0) {
        tool_error_code(out_path, err);
        tool_out_abort(&out);
        return TOOL_EXIT_FAIL;
    }
    if (tool_out_commit(&out) != 0)
        return TOOL_EXIT_FAIL;
    if (!quiet) {
        double vox = (double)st.voxels;
        printf("%s: %llu bytes, %lux%lux%lu %s (%ld bits), s = %g, %lu macro-blocks, %.4f bits/voxel\n",
               out_path, (unsigned long long)st.file_size, (unsigned long)dims[0], (unsigned long)dims[1],
               (unsigned long)dims[2], tool_type_name(type), bits, scale, (unsigned long)st.macroblocks,
               8.0 * (double)st.file_size / vox);
        printf("  SNR %.2f dB (eq. 19), PSNR %.2f dB, max error %lu; workspace %llu bytes\n", st.snr_db,
               st.psnr_db, (unsigned long)st.max_err, (unsigned long long)ws_size);
    }
    return tool_stdout_done();
}
