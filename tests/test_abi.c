/*
 * test_abi.c - the ABI of dctvol pinned (issue 6, item 4): the sizes of the
 * caller-placed structs, the offsets of the fields of the public structs,
 * the error codes and the values of the format and API constants, so that a
 * change to any of them is a decision and not an accident.
 *
 * What counts as ABI (a program built against the headers of one release
 * and linked to the shared library of another with the same SONAME major
 * must keep working):
 *  - sizeof of every struct the caller places or fills, private fields
 *    included (dctvol_decoder, dctvol_renderer: the caller allocates them,
 *    so a new private field is an ABI change), and the offset of every public
 *    field;
 *  - the numeric values of the DCTVOL_E_* codes and of every constant a
 *    caller passes or compares (types, modes, paths, IDCT kinds, block
 *    decisions, limits, the format geometry and version).
 * What may change in a minor release: function bodies, the text of
 * dctvol_strerror(), new functions, new constants, new error codes appended
 * after DCTVOL_E_LAST (DCTVOL_E_LAST itself then moves: it is pinned here so
 * that the move is seen), new structs. Removing or renumbering anything,
 * and any size or offset change, needs a new SONAME major. The SONAME is
 * libdctvol.so.MAJOR (mk/install.mk); while MAJOR is 0, a 0.x minor may
 * still break the ABI (as is usual before 1.0), but only through an edit of
 * this table and of its version.
 *
 * How to change it deliberately: edit the table below, set
 * ABI_VERSION_MAJOR / ABI_VERSION_MINOR to the version that will ship the
 * change, bump DCTVOL_VERSION_* in include/dctvol.h to the same, and append
 * that version's line to ABI_HISTORY with the fingerprint the test prints.
 * The test fails when the header's version differs from the table's, and
 * when the table does not hash to its version's recorded fingerprint: so a
 * table edit without a new version, and a version bump without a table
 * review, both fail. The values of the table were printed by the compilers themselves
 * (gcc for x86-64, aarch64 and s390x, arm-none-eabi-gcc -mcpu=cortex-m4
 * for ILP32) when the table was made, and the two state sizes agree with
 * docs/EMBEDDED.md, which the test reads to check.
 *
 * Data models: LP64 (x86-64, aarch64, s390x: `make cross-test`) and the
 * ILP32 of the 32-bit ARM EABI (Cortex-M4, uint64_t aligned to 8). Another
 * model (i386, where uint64_t is aligned to 4, Windows LLP64) has no column:
 * the size and offset tests are skipped there. The default configuration is
 * pinned; with -DDCTVOL_NO_FLOAT=1 the renderer has its own size, and a
 * non-default DCTVOL_IO_BUF or DCTVOL_HUFF_LUT_BITS leaves the decoder's
 * size unchecked.
 *
 * Built with -DDCTVOL_ABI_STATIC (no cmocka, no libc needed) the file is
 * only the table as compile-time checks: `make abi-m4` compiles it with
 * arm-none-eabi-gcc so that the ILP32 column is checked against the real
 * target compiler without running anything.
 */
#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"
#include "dctvol_render.h"

/* The version this table describes. */
#define ABI_VERSION_MAJOR 2
#define ABI_VERSION_MINOR 3

/*
 * Each version's fingerprint of the table (FNV-1a 64 of its text, see
 * table_fingerprint()), append-only: the test fails unless the table hashes
 * to the entry of the header's version, so editing the table means adding a
 * new version's line here (test_version prints the value to add).
 */
#define ABI_HISTORY(X) \
    X(0, 1, 0x6a5aaa6fe0cb9520) \
    X(1, 0, 0xb1bbaa88623c0530) \
    X(1, 1, 0xf9fdc7858129b8f5) \
    X(2, 0, 0x41245d2fa9b96ad0) \
    X(2, 1, 0x88e363e53ad0fc43) \
    X(2, 2, 0x45a52c1e0c8cdd28) \
    X(2, 3, 0xc06557c0da9240cb)

/* Renderer: its float fields go with DCTVOL_NO_FLOAT (docs/EMBEDDED.md). */
#define ABI_RENDERER_FLOAT_LP64 190240
#define ABI_RENDERER_FLOAT_ILP32 190240
#define ABI_RENDERER_NOFLOAT_LP64 187704
#define ABI_RENDERER_NOFLOAT_ILP32 187704
#if DCTVOL_NO_FLOAT
#define ABI_RENDERER_LP64 ABI_RENDERER_NOFLOAT_LP64
#define ABI_RENDERER_ILP32 ABI_RENDERER_NOFLOAT_ILP32
#else
#define ABI_RENDERER_LP64 ABI_RENDERER_FLOAT_LP64
#define ABI_RENDERER_ILP32 ABI_RENDERER_FLOAT_ILP32
#endif

/* The decoder's size depends on two knobs; it is pinned for their defaults. */
#define ABI_DECODER_DEFAULT (DCTVOL_IO_BUF == 16384 && DCTVOL_HUFF_LUT_BITS == 10)

/* X(type, sizeof on LP64, sizeof on ILP32) */
#define ABI_SIZES(X) \
    X(dctvol_decoder, 29576, 29568) \
    X(dctvol_renderer, ABI_RENDERER_LP64, ABI_RENDERER_ILP32) \
    X(dctvol_info, 216, 216) \
    X(dctvol_mb_info, 104, 104) \
    X(dctvol_block_stats, 20, 20) \
    X(dctvol_source, 24, 16) \
    X(dctvol_limits, 16, 16) \
    X(dctvol_mem_reader, 16, 8) \
    X(dctvol_mem_writer, 24, 12) \
    X(dctvol_mem_volume, 24, 20) \
    X(dctvol_phantom, 20, 20) \
    X(dctvol_ct_phantom, 28, 28) \
    X(dctvol_allocator, 24, 12) \
    X(dctvol_enc_params, 48, 48) \
    X(dctvol_encoder_io, 88, 44) \
    X(dctvol_enc_stats, 120, 120) \
    X(dctvol_camera, 76, 76) \
    X(dctvol_alpha_point, 8, 8) \
    X(dctvol_color_point, 16, 16) \
    X(dctvol_transfer, 872, 872) \
    X(dctvol_render_opts, 36, 36) \
    X(dctvol_tile, 32, 24) \
    X(dctvol_render_stats, 64, 64) \
    X(dctvol_raw_volume, 64, 56) \
    X(dctvol_cache_stats, 56, 56) \
    X(dctvol_mb_cache, 200, 176) \
    X(dctvol_geometry, 136, 136) \
    X(dctvol_residual, 40, 40) \
    X(dctvol_enc_tuning, 8, 8) \
    X(dctvol_decoded, 296, 280)

#define ABI_OFFSETS(X) \
    X(dctvol_info, dims, 0, 0) \
    X(dctvol_info, type, 12, 12) \
    X(dctvol_info, bits, 16, 16) \
    X(dctvol_info, spacing, 20, 20) \
    X(dctvol_info, scale, 32, 32) \
    X(dctvol_info, qstep, 40, 40) \
    X(dctvol_info, level_shift, 128, 128) \
    X(dctvol_info, vmin, 132, 132) \
    X(dctvol_info, vmax, 136, 136) \
    X(dctvol_info, mb_count, 140, 140) \
    X(dctvol_info, mb_total, 152, 152) \
    X(dctvol_info, file_size, 160, 160) \
    X(dctvol_info, index_offset, 168, 168) \
    X(dctvol_info, dc_offset, 176, 176) \
    X(dctvol_info, dc_size, 184, 184) \
    X(dctvol_info, ac_offset, 192, 192) \
    X(dctvol_info, ac_size, 200, 200) \
    X(dctvol_info, format_major, 208, 208) \
    X(dctvol_info, format_minor, 212, 212) \
    X(dctvol_mb_info, pos, 0, 0) \
    X(dctvol_mb_info, origin, 12, 12) \
    X(dctvol_mb_info, size, 24, 24) \
    X(dctvol_mb_info, blocks, 36, 36) \
    X(dctvol_mb_info, own_lo, 40, 40) \
    X(dctvol_mb_info, own_hi, 52, 52) \
    X(dctvol_mb_info, dc_offset, 64, 64) \
    X(dctvol_mb_info, ac_offset, 72, 72) \
    X(dctvol_mb_info, dc_size, 80, 80) \
    X(dctvol_mb_info, ac_size, 84, 84) \
    X(dctvol_mb_info, dc_crc, 88, 88) \
    X(dctvol_mb_info, ac_crc, 92, 92) \
    X(dctvol_mb_info, vmin, 96, 96) \
    X(dctvol_mb_info, vmax, 100, 100) \
    X(dctvol_block_stats, mean_q8, 0, 0) \
    X(dctvol_block_stats, sd_q8, 4, 4) \
    X(dctvol_block_stats, lo, 8, 8) \
    X(dctvol_block_stats, hi, 12, 12) \
    X(dctvol_block_stats, last_nz, 16, 16) \
    X(dctvol_block_stats, reserved, 18, 18) \
    X(dctvol_source, ctx, 0, 0) \
    X(dctvol_source, read, 8, 4) \
    X(dctvol_source, size, 16, 8) \
    X(dctvol_limits, max_voxels, 0, 0) \
    X(dctvol_limits, max_file_size, 8, 8) \
    X(dctvol_mem_reader, data, 0, 0) \
    X(dctvol_mem_reader, size, 8, 4) \
    X(dctvol_mem_writer, data, 0, 0) \
    X(dctvol_mem_writer, capacity, 8, 4) \
    X(dctvol_mem_writer, size, 16, 8) \
    X(dctvol_mem_volume, voxels, 0, 0) \
    X(dctvol_mem_volume, dims, 8, 4) \
    X(dctvol_mem_volume, type, 20, 16) \
    X(dctvol_phantom, dims, 0, 0) \
    X(dctvol_phantom, type, 12, 12) \
    X(dctvol_phantom, bits, 16, 16) \
    X(dctvol_ct_phantom, dims, 0, 0) \
    X(dctvol_ct_phantom, type, 12, 12) \
    X(dctvol_ct_phantom, bits, 16, 16) \
    X(dctvol_ct_phantom, noise, 20, 20) \
    X(dctvol_ct_phantom, seed, 24, 24) \
    X(dctvol_allocator, ctx, 0, 0) \
    X(dctvol_allocator, alloc, 8, 4) \
    X(dctvol_allocator, free, 16, 8) \
    X(dctvol_enc_params, dims, 0, 0) \
    X(dctvol_enc_params, type, 12, 12) \
    X(dctvol_enc_params, bits, 16, 16) \
    X(dctvol_enc_params, spacing, 20, 20) \
    X(dctvol_enc_params, scale, 32, 32) \
    X(dctvol_enc_params, qbits, 40, 40) \
    X(dctvol_encoder_io, in_ctx, 0, 0) \
    X(dctvol_encoder_io, read_slices, 8, 4) \
    X(dctvol_encoder_io, out_ctx, 16, 8) \
    X(dctvol_encoder_io, write, 24, 12) \
    X(dctvol_encoder_io, progress_ctx, 32, 16) \
    X(dctvol_encoder_io, progress, 40, 20) \
    X(dctvol_encoder_io, workspace, 48, 24) \
    X(dctvol_encoder_io, workspace_size, 56, 28) \
    X(dctvol_encoder_io, alloc, 64, 32) \
    X(dctvol_enc_stats, file_size, 0, 0) \
    X(dctvol_enc_stats, header_bytes, 8, 8) \
    X(dctvol_enc_stats, index_bytes, 16, 16) \
    X(dctvol_enc_stats, dc_bytes, 24, 24) \
    X(dctvol_enc_stats, ac_bytes, 32, 32) \
    X(dctvol_enc_stats, voxels, 40, 40) \
    X(dctvol_enc_stats, blocks, 48, 48) \
    X(dctvol_enc_stats, zero_ac_blocks, 56, 56) \
    X(dctvol_enc_stats, macroblocks, 64, 64) \
    X(dctvol_enc_stats, max_dc_size, 68, 68) \
    X(dctvol_enc_stats, max_ac_size, 72, 72) \
    X(dctvol_enc_stats, max_mb_bytes, 76, 76) \
    X(dctvol_enc_stats, sum_sq, 80, 80) \
    X(dctvol_enc_stats, err_sq, 88, 88) \
    X(dctvol_enc_stats, max_err, 96, 96) \
    X(dctvol_enc_stats, snr_db, 104, 104) \
    X(dctvol_enc_stats, psnr_db, 112, 112) \
    X(dctvol_camera, azimuth, 0, 0) \
    X(dctvol_camera, elevation, 4, 4) \
    X(dctvol_camera, roll, 8, 8) \
    X(dctvol_camera, use_matrix, 12, 12) \
    X(dctvol_camera, matrix, 16, 16) \
    X(dctvol_camera, width, 52, 52) \
    X(dctvol_camera, height, 56, 56) \
    X(dctvol_camera, zoom, 60, 60) \
    X(dctvol_camera, pan, 64, 64) \
    X(dctvol_camera, step, 72, 72) \
    X(dctvol_alpha_point, value, 0, 0) \
    X(dctvol_alpha_point, alpha, 4, 4) \
    X(dctvol_color_point, value, 0, 0) \
    X(dctvol_color_point, rgb, 4, 4) \
    X(dctvol_transfer, mode, 0, 0) \
    X(dctvol_transfer, nalpha, 4, 4) \
    X(dctvol_transfer, alpha, 8, 8) \
    X(dctvol_transfer, ncolor, 264, 264) \
    X(dctvol_transfer, color, 268, 268) \
    X(dctvol_transfer, gradient_weight, 780, 780) \
    X(dctvol_transfer, gradient_full, 784, 784) \
    X(dctvol_transfer, shading, 788, 788) \
    X(dctvol_transfer, ambient, 792, 792) \
    X(dctvol_transfer, diffuse, 796, 796) \
    X(dctvol_transfer, specular, 800, 800) \
    X(dctvol_transfer, shininess, 804, 804) \
    X(dctvol_transfer, nlights, 808, 808) \
    X(dctvol_transfer, light, 812, 812) \
    X(dctvol_transfer, mip_window, 860, 860) \
    X(dctvol_transfer, two_sided, 868, 868) \
    X(dctvol_render_opts, path, 0, 0) \
    X(dctvol_render_opts, termination, 4, 4) \
    X(dctvol_render_opts, dc_approx, 8, 8) \
    X(dctvol_render_opts, dc_n, 12, 12) \
    X(dctvol_render_opts, dc_sd, 16, 16) \
    X(dctvol_render_opts, no_skip, 20, 20) \
    X(dctvol_render_opts, jitter, 24, 24) \
    X(dctvol_render_opts, lod, 28, 28) \
    X(dctvol_render_opts, lod_bias, 32, 32) \
    X(dctvol_tile, x0, 0, 0) \
    X(dctvol_tile, y0, 4, 4) \
    X(dctvol_tile, width, 8, 8) \
    X(dctvol_tile, height, 12, 12) \
    X(dctvol_tile, stride, 16, 16) \
    X(dctvol_tile, rgba, 24, 20) \
    X(dctvol_render_stats, mb_total, 0, 0) \
    X(dctvol_render_stats, mb_rendered, 4, 4) \
    X(dctvol_render_stats, mb_skipped, 8, 8) \
    X(dctvol_render_stats, mb_culled, 12, 12) \
    X(dctvol_render_stats, blocks_idct, 16, 16) \
    X(dctvol_render_stats, blocks_dc, 24, 24) \
    X(dctvol_render_stats, blocks_skipped, 32, 32) \
    X(dctvol_render_stats, samples, 40, 40) \
    X(dctvol_render_stats, bytes_read, 48, 48) \
    X(dctvol_render_stats, mb_cached, 56, 56) \
    X(dctvol_render_stats, mb_lod, 60, 60) \
    X(dctvol_cache_stats, hits, 0, 0) \
    X(dctvol_cache_stats, misses, 8, 8) \
    X(dctvol_cache_stats, inserts, 16, 16) \
    X(dctvol_cache_stats, evictions, 24, 24) \
    X(dctvol_cache_stats, bytes_total, 32, 32) \
    X(dctvol_cache_stats, bytes_used, 40, 40) \
    X(dctvol_cache_stats, entries, 48, 48) \
    X(dctvol_cache_stats, capacity_blocks, 52, 52) \
    X(dctvol_raw_volume, src, 0, 0) \
    X(dctvol_raw_volume, offset, 24, 16) \
    X(dctvol_raw_volume, dims, 32, 24) \
    X(dctvol_raw_volume, type, 44, 36) \
    X(dctvol_raw_volume, bits, 48, 40) \
    X(dctvol_raw_volume, spacing, 52, 44) \
    X(dctvol_geometry, space, 0, 0) \
    X(dctvol_geometry, origin, 8, 8) \
    X(dctvol_geometry, direction, 32, 32) \
    X(dctvol_geometry, slope, 104, 104) \
    X(dctvol_geometry, intercept, 112, 112) \
    X(dctvol_geometry, unit, 120, 120) \
    X(dctvol_residual, offset, 0, 0) \
    X(dctvol_residual, index_offset, 8, 8) \
    X(dctvol_residual, data_offset, 16, 16) \
    X(dctvol_residual, data_size, 24, 24) \
    X(dctvol_residual, max_error, 32, 32) \
    X(dctvol_residual, present, 36, 36) \
    X(dctvol_enc_tuning, steps, 0, 0) \
    X(dctvol_enc_tuning, dead_zone, 4, 4) \
    X(dctvol_decoded, dec, 0, 0) \
    X(dctvol_decoded, res, 8, 4) \
    X(dctvol_decoded, mem, 16, 8) \
    X(dctvol_decoded, slots, 24, 12) \
    X(dctvol_decoded, last, 28, 16) \
    X(dctvol_decoded, prev, 32, 20) \
    X(dctvol_decoded, tick, 40, 24) \
    X(dctvol_decoded, hits, 48, 32) \
    X(dctvol_decoded, misses, 56, 40) \
    X(dctvol_decoded, size, 64, 48) \
    X(dctvol_decoded, info, 72, 56) \
    X(dctvol_decoded, magic, 288, 272)

/* X(name, value): integer constants and error codes, exact. */
#define ABI_INTS(X) \
    X(DCTVOL_FORMAT_MAJOR, 1) \
    X(DCTVOL_FORMAT_MINOR, 1) \
    X(DCTVOL_FORMAT_MAJOR_MAX, 2) \
    X(DCTVOL_DECODED_SLOT, 65552) \
    X(DCTVOL_DECODED_SLOTS_MAX, 1024) \
    X(DCTVOL_BLOCK, 8) \
    X(DCTVOL_BLOCK_VOXELS, 512) \
    X(DCTVOL_MB, 32) \
    X(DCTVOL_MB_OVERLAP, 3) \
    X(DCTVOL_MB_STRIDE, 29) \
    X(DCTVOL_MB_VOXELS, 32768) \
    X(DCTVOL_MB_BLOCKS, 64) \
    X(DCTVOL_QPLANES, 22) \
    X(DCTVOL_QSTEP_ONE, 256) \
    X(DCTVOL_QSTEP_MAX, 33554432) \
    X(DCTVOL_U8, 1) \
    X(DCTVOL_U16, 2) \
    X(DCTVOL_I16, 3) \
    X(DCTVOL_MAX_DIM, 16777216) \
    X(DCTVOL_MAX_MB, 2147483647) \
    X(DCTVOL_MAX_SIZE, 24) \
    X(DCTVOL_AC_SYMBOLS, 512) \
    X(DCTVOL_DC_SYMBOLS, 32) \
    X(DCTVOL_HUFF_MAXLEN, 16) \
    X(DCTVOL_CT_NOISE, 20) \
    X(DCTVOL_BLOCK_IDCT, 0) \
    X(DCTVOL_BLOCK_MEAN, 1) \
    X(DCTVOL_BLOCK_NONE, 2) \
    X(DCTVOL_IDCT_ACCURATE, 0) \
    X(DCTVOL_IDCT_FAST, 1) \
    X(DCTVOL_TF_MAX, 32) \
    X(DCTVOL_MAX_LIGHTS, 4) \
    X(DCTVOL_STEPS_PAPER, 0) \
    X(DCTVOL_STEPS_FLAT, 1) \
    X(DCTVOL_DEAD_ZONE_MAX, 127) \
    X(DCTVOL_DEAD_ZONE_MSE, 51) \
    X(DCTVOL_MAX_IMAGE, 16384) \
    X(DCTVOL_MODE_COMPOSITE, 0) \
    X(DCTVOL_MODE_MIP, 1) \
    X(DCTVOL_PATH_FLOAT, 0) \
    X(DCTVOL_PATH_FIXED, 1) \
    X(DCTVOL_JITTER_DEFAULT, 0) \
    X(DCTVOL_JITTER_ON, 1) \
    X(DCTVOL_JITTER_OFF, 2) \
    X(DCTVOL_OK, 0) \
    X(DCTVOL_E_ARG, -1) \
    X(DCTVOL_E_IO, -2) \
    X(DCTVOL_E_EOF, -3) \
    X(DCTVOL_E_MAGIC, -4) \
    X(DCTVOL_E_VERSION, -5) \
    X(DCTVOL_E_HEADER, -6) \
    X(DCTVOL_E_DIMS, -7) \
    X(DCTVOL_E_HEADER_CRC, -8) \
    X(DCTVOL_E_HUFF_TABLE, -9) \
    X(DCTVOL_E_INDEX, -10) \
    X(DCTVOL_E_INDEX_CRC, -11) \
    X(DCTVOL_E_RANGE, -12) \
    X(DCTVOL_E_CRC, -13) \
    X(DCTVOL_E_HUFF_CODE, -14) \
    X(DCTVOL_E_OVERRUN, -15) \
    X(DCTVOL_E_COEF, -16) \
    X(DCTVOL_E_SEGMENT, -17) \
    X(DCTVOL_E_MB, -18) \
    X(DCTVOL_E_STATE, -19) \
    X(DCTVOL_E_NOMEM, -20) \
    X(DCTVOL_E_VOXEL, -21) \
    X(DCTVOL_E_SCALE, -22) \
    X(DCTVOL_E_CANCELED, -23) \
    X(DCTVOL_E_NOSPACE, -24) \
    X(DCTVOL_E_LIMIT, -25) \
    X(DCTVOL_E_TF, -26) \
    X(DCTVOL_E_GEOMETRY, -27) \
    X(DCTVOL_E_TRAILING, -28) \
    X(DCTVOL_E_SYNTAX, -29) \
    X(DCTVOL_E_RESIDUAL, -30) \
    X(DCTVOL_E_LAST, -30) \
    X(DCTVOL_SPACE_NONE, 0) \
    X(DCTVOL_SPACE_LPS, 1) \
    X(DCTVOL_SPACE_RAS, 2) \
    X(DCTVOL_GEOMETRY_BYTES, 160) \
    X(DCTVOL_MAX_ERROR_MAX, 65535)

/* X(name, value): floating-point limits, compared exactly as double. */
#define ABI_REALS(X) \
    X(DCTVOL_SCALE_MIN, 0.015625) \
    X(DCTVOL_SCALE_MAX, 1024.0) \
    X(DCTVOL_RENDER_SPACING_MIN, 1e-12f) \
    X(DCTVOL_RENDER_SPACING_MAX, 1e12f) \
    X(DCTVOL_TF_SHADE_MAX, 16384.0) \
    X(DCTVOL_TF_BIG, 16777216.0) \
    X(DCTVOL_TF_EPS, 0.0000152587890625) \
    X(DCTVOL_TERMINATION_DEFAULT, 0.98f)

/* The data model: 2 LP64, 1 ILP32 with 8-byte uint64_t, 0 another one. */
struct abi_align64 {
    char c;
    uint64_t u;
};
#define ABI_MODEL                                                                 \
    ((sizeof(void *) == 8 && sizeof(long) == 8 && sizeof(size_t) == 8) ? 2        \
     : (sizeof(void *) == 4 && sizeof(long) == 4 && sizeof(size_t) == 4 &&        \
        offsetof(struct abi_align64, u) == 8)                                     \
         ? 1                                                                      \
         : 0)
#define ABI_PICK(lp64, ilp32) (ABI_MODEL == 2 ? (size_t)(lp64) : (size_t)(ilp32))
#define ABI_SIZE_SKIP(type) (sizeof(type) == sizeof(dctvol_decoder) && !ABI_DECODER_DEFAULT)

#ifdef DCTVOL_ABI_STATIC

/* Compile-time form: a bit-field of negative width is an error, and the
 * compiler's message shows the table entry it came from. */
#define ABI_BIT(cond) unsigned int : ((cond) ? 1 : -1);
#define S_CHECK(type, lp64, ilp32) ABI_BIT(ABI_SIZE_SKIP(type) || sizeof(type) == ABI_PICK(lp64, ilp32))
#define O_CHECK(type, field, lp64, ilp32) ABI_BIT(offsetof(type, field) == ABI_PICK(lp64, ilp32))
#define I_CHECK(name, value) ABI_BIT((name) == (value))
struct abi_static_checks {
    char model_has_a_column[ABI_MODEL != 0 ? 1 : -1];
    char version_is_the_table_s[DCTVOL_VERSION_MAJOR == ABI_VERSION_MAJOR &&
                                DCTVOL_VERSION_MINOR == ABI_VERSION_MINOR ? 1 : -1];
    ABI_SIZES(S_CHECK)
    ABI_OFFSETS(O_CHECK)
    ABI_INTS(I_CHECK)
};
/* ISO C wants at least one declaration. */
extern const int dctvol_abi_static_checked;
const int dctvol_abi_static_checked = (int)sizeof(struct abi_static_checks);

#else /* the cmocka test */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "internal.h" /* DCTVOL__HEADER_SIZE, DCTVOL__INDEX_ENTRY, dctvol__magic */

/* Where the docs are: DCTVOL_SRCDIR, else the current directory (make test
 * and make cross-test run from the top of the tree). */
static char *read_doc(const char *name)
{
    const char *dir = getenv("DCTVOL_SRCDIR");
    char path[1024];
    FILE *f;
    char *buf;
    long n;
    snprintf(path, sizeof path, "%s/docs/%s", dir ? dir : ".", name);
    f = fopen(path, "rb");
    if (f == NULL) {
        print_error("cannot open %s (set DCTVOL_SRCDIR to the source tree)\n", path);
        fail();
    }
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    n = ftell(f);
    assert_true(n > 0 && n < (1L << 24));
    rewind(f);
    buf = (char *)malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    buf[n] = 0;
    fclose(f);
    return buf;
}

/* The number after the first occurrence of key, digits with single spaces
 * between groups ("29 568"); -1 if key is absent or no number follows. */
static long doc_number(const char *doc, const char *key)
{
    const char *p = strstr(doc, key);
    long v = 0;
    int any = 0;
    if (p == NULL)
        return -1;
    p += strlen(key);
    while (*p == ' ' || *p == '|' || *p == '`')
        p++;
    for (; *p; p++) {
        if (*p >= '0' && *p <= '9') {
            v = v * 10 + (*p - '0');
            any = 1;
        } else if (!(*p == ' ' && any && p[1] >= '0' && p[1] <= '9')) {
            break;
        }
    }
    return any ? v : -1;
}

static void test_version(void **state)
{
    char s[32];
    (void)state;
    if (DCTVOL_VERSION_MAJOR != ABI_VERSION_MAJOR || DCTVOL_VERSION_MINOR != ABI_VERSION_MINOR)
        print_error("include/dctvol.h says %d.%d, the ABI table of tests/test_abi.c describes %d.%d:\n"
                    "re-check the table against this release and set ABI_VERSION_* (see the top of the file)\n",
                    DCTVOL_VERSION_MAJOR, DCTVOL_VERSION_MINOR, ABI_VERSION_MAJOR, ABI_VERSION_MINOR);
    assert_int_equal(DCTVOL_VERSION_MAJOR, ABI_VERSION_MAJOR);
    assert_int_equal(DCTVOL_VERSION_MINOR, ABI_VERSION_MINOR);
    /* the library linked is the one of these headers */
    assert_int_equal(dctvol_version(), DCTVOL_VERSION_NUMBER);
    snprintf(s, sizeof s, "%d.%d.%d", DCTVOL_VERSION_MAJOR, DCTVOL_VERSION_MINOR, DCTVOL_VERSION_PATCH);
    assert_string_equal(s, DCTVOL_VERSION_STRING);
}

/* FNV-1a 64 of the table as written: every entry's arguments, unexpanded,
 * and the renderer sizes, so any edit of a value or a name changes it. */
static uint64_t fnv(uint64_t h, const char *s)
{
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
    return (h ^ 0xff) * 0x100000001b3ull;
}

static uint64_t table_fingerprint(void)
{
    uint64_t h = 0xcbf29ce484222325ull;
    char buf[96];
#define FP_S(type, lp64, ilp32) h = fnv(h, #type "," #lp64 "," #ilp32);
#define FP_O(type, field, lp64, ilp32) h = fnv(h, #type "." #field "," #lp64 "," #ilp32);
#define FP_V(name, value) h = fnv(h, #name "=" #value);
    ABI_SIZES(FP_S)
    ABI_OFFSETS(FP_O)
    ABI_INTS(FP_V)
    ABI_REALS(FP_V)
#undef FP_S
#undef FP_O
#undef FP_V
    snprintf(buf, sizeof buf, "renderer %d %d %d %d", ABI_RENDERER_FLOAT_LP64, ABI_RENDERER_FLOAT_ILP32,
             ABI_RENDERER_NOFLOAT_LP64, ABI_RENDERER_NOFLOAT_ILP32);
    return fnv(h, buf);
}

static void test_fingerprint(void **state)
{
    static const struct {
        int major, minor;
        uint64_t fp;
    } history[] = {
#define H_ROW(major, minor, fp) {major, minor, fp},
        ABI_HISTORY(H_ROW)
#undef H_ROW
    };
    const uint64_t fp = table_fingerprint();
    size_t i, found = 0;
    (void)state;
    for (i = 0; i < sizeof history / sizeof history[0]; i++) {
        if (history[i].major != ABI_VERSION_MAJOR || history[i].minor != ABI_VERSION_MINOR)
            continue;
        found++;
        if (history[i].fp != fp)
            print_error("the ABI table changed, its fingerprint is now 0x%016llx, not 0x%016llx as\n"
                        "recorded for %d.%d: a deliberate change needs a new version (ABI_VERSION_*,\n"
                        "DCTVOL_VERSION_*) and a new line X(MAJOR, MINOR, 0x%016llx) in ABI_HISTORY\n",
                        (unsigned long long)fp, (unsigned long long)history[i].fp, ABI_VERSION_MAJOR,
                        ABI_VERSION_MINOR, (unsigned long long)fp);
        assert_true(history[i].fp == fp);
    }
    if (found != 1)
        print_error("ABI_HISTORY needs exactly one line for %d.%d: X(%d, %d, 0x%016llx)\n", ABI_VERSION_MAJOR,
                    ABI_VERSION_MINOR, ABI_VERSION_MAJOR, ABI_VERSION_MINOR, (unsigned long long)fp);
    assert_int_equal(found, 1);
    /* the last line is the table's version: the history only grows */
    i = sizeof history / sizeof history[0] - 1;
    assert_int_equal(history[i].major, ABI_VERSION_MAJOR);
    assert_int_equal(history[i].minor, ABI_VERSION_MINOR);
}

typedef struct size_row {
    const char *name;
    size_t actual, lp64, ilp32;
    int skip;
} size_row;

typedef struct offset_row {
    const char *type, *field;
    size_t actual, lp64, ilp32, type_size;
} offset_row;

#define S_ROW(type, lp64, ilp32) {#type, sizeof(type), (lp64), (ilp32), ABI_SIZE_SKIP(type)},
#define O_ROW(type, field, lp64, ilp32) {#type, #field, offsetof(type, field), (lp64), (ilp32), sizeof(type)},
static const size_row size_rows[] = {ABI_SIZES(S_ROW)};
static const offset_row offset_rows[] = {ABI_OFFSETS(O_ROW)};
#define NELEM(a) (sizeof(a) / sizeof((a)[0]))

static void skip_unknown_model(void)
{
    if (ABI_MODEL == 0) {
        print_message("data model without a column (void * %u, long %u, uint64_t aligned to %u): skipped\n",
                      (unsigned)sizeof(void *), (unsigned)sizeof(long),
                      (unsigned)offsetof(struct abi_align64, u));
        skip();
    }
}

static void test_sizes(void **state)
{
    size_t i, bad = 0, n = 0;
    (void)state;
    skip_unknown_model();
    for (i = 0; i < NELEM(size_rows); i++) {
        const size_row *r = &size_rows[i];
        const size_t want = ABI_PICK(r->lp64, r->ilp32);
        if (r->skip)
            continue;
        n++;
        if (r->actual != want) {
            print_error("sizeof(%s) is %lu, the table says %lu\n", r->name, (unsigned long)r->actual,
                        (unsigned long)want);
            bad++;
        }
    }
    print_message("%s: %lu struct sizes checked\n", ABI_MODEL == 2 ? "LP64" : "ILP32", (unsigned long)n);
    assert_int_equal(bad, 0);
    assert_true(n >= NELEM(size_rows) - 1);
}

static void test_offsets(void **state)
{
    size_t i, bad = 0;
    (void)state;
    skip_unknown_model();
    for (i = 0; i < NELEM(offset_rows); i++) {
        const offset_row *r = &offset_rows[i];
        const size_t want = ABI_PICK(r->lp64, r->ilp32);
        if (r->actual != want) {
            print_error("offsetof(%s, %s) is %lu, the table says %lu\n", r->type, r->field,
                        (unsigned long)r->actual, (unsigned long)want);
            bad++;
        }
        /* the table lists fields in declaration order, so offsets grow */
        if (i > 0 && strcmp(offset_rows[i - 1].type, r->type) == 0 && offset_rows[i - 1].actual >= r->actual) {
            print_error("%s: %s is not after %s\n", r->type, r->field, offset_rows[i - 1].field);
            bad++;
        }
        assert_true(r->actual < r->type_size);
    }
    assert_int_equal(bad, 0);
}

/* The table's two state sizes against the numbers docs/EMBEDDED.md reports
 * for the Cortex-M4 build (`make cross-size`, DCTVOL_NO_FLOAT) and x86-64. */
static void test_sizes_documented(void **state)
{
    char *doc = read_doc("EMBEDDED.md");
    const char *p;
    size_t i, dec_ilp32 = 0;
    (void)state;
    for (i = 0; i < NELEM(size_rows); i++)
        if (strcmp(size_rows[i].name, "dctvol_decoder") == 0)
            dec_ilp32 = size_rows[i].ilp32;
    assert_int_equal(doc_number(doc, "`sizeof(dctvol_decoder)` |"), (long)dec_ilp32);
    assert_int_equal(doc_number(doc, "`sizeof(dctvol_renderer)` |"), (long)ABI_RENDERER_NOFLOAT_ILP32);
    p = strstr(doc, "`sizeof(dctvol_renderer)` |");
    assert_non_null(p);
    /* "... | 187 544 (190 032 on x86-64 with the float path)" */
    p = strstr(p + 1, " (");
    assert_non_null(p);
    assert_int_equal(doc_number(p, " ("), (long)ABI_RENDERER_FLOAT_LP64);
    /* the decoder + renderer line */
    assert_int_equal(doc_number(doc, "| decoder + renderer |"), (long)(dec_ilp32 + ABI_RENDERER_NOFLOAT_ILP32));
    free(doc);
}

typedef struct int_row {
    const char *name;
    long long actual, pinned;
} int_row;

#define I_ROW(name, value) {#name, (long long)(name), (long long)(value)},
static const int_row int_rows[] = {ABI_INTS(I_ROW)};

static void test_constants(void **state)
{
    size_t i, bad = 0;
    (void)state;
    for (i = 0; i < NELEM(int_rows); i++)
        if (int_rows[i].actual != int_rows[i].pinned) {
            print_error("%s is %lld, the table says %lld\n", int_rows[i].name, int_rows[i].actual,
                        int_rows[i].pinned);
            bad++;
        }
#define R_CHECK(name, value)                                                                   \
    if ((double)(name) != (double)(value)) {                                                   \
        print_error("%s is %.17g, the table says %.17g\n", #name, (double)(name), (double)(value)); \
        bad++;                                                                                 \
    }
    ABI_REALS(R_CHECK)
#undef R_CHECK
    assert_int_equal(bad, 0);
}

/* Every code of the header's list is in the table with its value, the list
 * is 0, -1, ..., DCTVOL_E_LAST without a gap, and each has its own text. */
static void test_error_codes(void **state)
{
    static const struct {
        const char *name;
        int value;
        const char *text;
    } list[] = {
#define E_ROW(name, value, text) {#name, value, text},
        DCTVOL_ERROR_LIST(E_ROW)
#undef E_ROW
    };
    size_t i, j, pinned = 0;
    (void)state;
    for (j = 0; j < NELEM(int_rows); j++)
        if (strncmp(int_rows[j].name, "DCTVOL_E_", 9) == 0 || strcmp(int_rows[j].name, "DCTVOL_OK") == 0)
            pinned += strcmp(int_rows[j].name, "DCTVOL_E_LAST") != 0;
    assert_int_equal(NELEM(list), pinned);
    assert_int_equal((long)NELEM(list), 1 - (long)DCTVOL_E_LAST);
    for (i = 0; i < NELEM(list); i++) {
        int found = 0;
        assert_int_equal(list[i].value, -(int)i);
        for (j = 0; j < NELEM(int_rows); j++)
            if (strcmp(int_rows[j].name, list[i].name) == 0) {
                assert_int_equal(int_rows[j].pinned, list[i].value);
                found = 1;
            }
        if (!found)
            print_error("%s is not in the table\n", list[i].name);
        assert_true(found);
        assert_string_equal(dctvol_strerror(list[i].value), list[i].text);
        assert_string_not_equal(list[i].text, "unknown error");
        for (j = 0; j < i; j++)
            assert_string_not_equal(list[i].text, list[j].text);
    }
    assert_string_equal(dctvol_strerror(DCTVOL_E_LAST - 1), "unknown error");
    assert_string_equal(dctvol_strerror(1), "unknown error");
}

/* Little-endian reads of the encoded file. */
static unsigned get16(const uint8_t *p)
{
    return (unsigned)p[0] | (unsigned)p[1] << 8;
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void *t_alloc(void *ctx, size_t n)
{
    (void)ctx;
    return malloc(n);
}

static void t_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

/* The format constants against docs/FORMAT.md, read here, and against a file
 * the encoder writes: magic, version, header size, index entry size, the
 * geometry bytes of the header and the section layout H, H + 48 M. */
static void test_format_constants(void **state)
{
    char *doc = read_doc("FORMAT.md");
    const char *p;
    uint8_t magic[8];
    unsigned i;
    dctvol_phantom ph;
    dctvol_enc_params ep;
    dctvol_encoder_io io;
    dctvol_mem_writer w;
    dctvol_source src;
    dctvol_mem_reader mem;
    static dctvol_decoder dec;
    dctvol_info info;
    (void)state;

    /* "# The .dcv file format, versions 1.2 and 2.2": the majors read, each
     * with a minor at least the one the writer uses */
    p = strstr(doc, "format, versions ");
    assert_non_null(p);
    p += strlen("format, versions ");
    assert_int_equal(strtol(p, NULL, 10), DCTVOL_FORMAT_MAJOR);
    p = strchr(p, '.');
    assert_non_null(p);
    assert_true(strtol(p + 1, NULL, 10) >= DCTVOL_FORMAT_MINOR);
    p = strstr(p, " and ");
    assert_non_null(p);
    assert_int_equal(strtol(p + 5, NULL, 10), DCTVOL_FORMAT_MAJOR_MAX);
    p = strchr(p, '.');
    assert_non_null(p);
    assert_true(strtol(p + 1, NULL, 10) >= DCTVOL_FORMAT_MINOR);
    assert_int_equal(doc_number(doc, "## 2. Header ("), (long)DCTVOL__HEADER_SIZE);
    assert_int_equal(doc_number(doc, "## 4. Index entry ("), (long)DCTVOL__INDEX_ENTRY);
    assert_int_equal(DCTVOL__HEADER_SIZE, 256);
    assert_int_equal(DCTVOL__INDEX_ENTRY, 48);
    /* "| magic | `89 44 43 56 0D 0A 1A 0A`" */
    p = strstr(doc, "| magic |");
    assert_non_null(p);
    p = strchr(p, '`');
    assert_non_null(p);
    for (i = 0; i < 8; i++) {
        char *end;
        magic[i] = (uint8_t)strtoul(p + 1, &end, 16);
        assert_true(end == p + 3);
        p = end;
    }
    assert_memory_equal(magic, dctvol__magic, 8);
    free(doc);

    memset(&ph, 0, sizeof ph);
    ph.dims[0] = 40;
    ph.dims[1] = 33;
    ph.dims[2] = 9;
    ph.type = DCTVOL_U8;
    memset(&ep, 0, sizeof ep);
    memcpy(ep.dims, ph.dims, sizeof ep.dims);
    ep.type = DCTVOL_U8;
    memset(&io, 0, sizeof io);
    memset(&w, 0, sizeof w);
    w.capacity = (size_t)dctvol_compress_bound(&ep);
    assert_true(w.capacity > 0);
    w.data = (uint8_t *)malloc(w.capacity);
    assert_non_null(w.data);
    io.in_ctx = &ph;
    io.read_slices = dctvol_phantom_read_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.alloc.alloc = t_alloc;
    io.alloc.free = t_free;
    assert_int_equal(dctvol_encode(&ep, &io, NULL), 0);
    assert_true(w.size > DCTVOL__HEADER_SIZE);
    assert_memory_equal(w.data, magic, 8);
    assert_int_equal(get16(w.data + 8), DCTVOL_FORMAT_MAJOR);
    assert_int_equal(get16(w.data + 10), 0); /* no geometry block: format 1.0, as before 1.1 */
    assert_int_equal(w.data[28], DCTVOL_U8);
    assert_int_equal(w.data[30], DCTVOL_BLOCK);
    assert_int_equal(w.data[31], DCTVOL_MB);
    assert_int_equal(w.data[32], DCTVOL_MB_OVERLAP);
    dctvol_source_memory(&src, &mem, w.data, w.size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&dec, &info), 0);
    assert_int_equal(info.mb_total, 2 * 2 * 1);
    assert_true(info.index_offset == get32(w.data + 12));
    assert_true(info.dc_offset == info.index_offset + (uint64_t)DCTVOL__INDEX_ENTRY * info.mb_total);
    assert_int_equal(info.format_major, DCTVOL_FORMAT_MAJOR);
    assert_int_equal(info.format_minor, 0);
    {
        /* with a geometry block: the format's current minor */
        dctvol_geometry g;
        dctvol_geometry_default(&g);
        w.size = 0;
        free(w.data);
        w.capacity = (size_t)dctvol_compress_bound(&ep) + DCTVOL_GEOMETRY_BYTES;
        w.data = (uint8_t *)malloc(w.capacity);
        assert_non_null(w.data);
        assert_int_equal(dctvol_encode_ex(&ep, &g, &io, NULL), 0);
        assert_int_equal(get16(w.data + 10), DCTVOL_FORMAT_MINOR);
        dctvol_source_memory(&src, &mem, w.data, w.size);
        assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
        assert_int_equal(dctvol_decoder_info(&dec, &info), 0);
        assert_int_equal(info.format_minor, DCTVOL_FORMAT_MINOR);
        assert_true(info.file_size + DCTVOL_GEOMETRY_BYTES == w.size);
    }
    free(w.data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version),
        cmocka_unit_test(test_fingerprint),
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_offsets),
        cmocka_unit_test(test_sizes_documented),
        cmocka_unit_test(test_constants),
        cmocka_unit_test(test_error_codes),
        cmocka_unit_test(test_format_constants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

#endif /* DCTVOL_ABI_STATIC */
