/*
 * test_golden.c - the same bits on every host: 64-bit FNV-1a hashes of what
 * the library produces from volumes made in code, compared with a table.
 *
 * Hashed, over bytes in a fixed order (every integer as little-endian bytes,
 * never a host-order memory dump):
 *  - the .dcv file bytes of each volume (fixed encoder parameters);
 *  - the decoded voxels of every macro-block, accurate and fast IDCT (the
 *    whole 32^3 extent each macro-block writes, as int32);
 *  - the transform-domain block statistics of every macro-block;
 *  - the DC-only preview (dctvol_decode_dc_preview);
 *  - the volume at levels 1, 2 and 3 (dctvol_decode_mb_level);
 *  - the same volumes coded with the mse profile and with the largest dead
 *    zone (dctvol_encode_tuned): the file bytes and their decode;
 *  - format 1.2 (every other case): the file with the residual layer at
 *    E = 0 and E = 3 (dctvol_residual_append) and its exact decode at E = 3
 *    (the one at E = 0 is checked equal to the volume instead);
 *  - format 2 (dctvol_encode_format): the file bytes, decode, DC preview and
 *    levels 1 and 3 of every case, the mse profile's file and decode, and
 *    (every other case) the file with a residual layer at E = 3 and its
 *    exact decode;
 *  - fixed-point renders (DCTVOL_PATH_FIXED): several cameras (angles, a
 *    matrix, zoom and pan), composite transfer functions with and without
 *    gradient weighting, Blinn-Phong shading with one and two lights and
 *    both specular paths, MIP, the DC approximation, levels of detail 1-3,
 *    a tiled frame; the
 *    uint16 accumulation buffer and the 8-bit RGBA of dctvol_render_finish.
 * Float-path renders are not in the table (libm and FMA contraction may
 * change their last bits from host to host); one float render is checked
 * against the fixed one with a tolerance instead.
 *
 * Where the expected values come from: they were computed once on x86-64
 * (gcc, Debian 12) and are independent only in that aarch64 and big-endian
 * s390x, with other compilers' code generation and the other byte order,
 * give the same ones: `make cross-test-all` (mk/cross.mk) runs this test
 * under qemu-user on both and compares with this very table. The hash
 * itself is checked against the published FNV-1a test vectors.
 *
 * Regenerating the table (after an intended change of the encoder, the
 * decoder or the fixed-point renderer):
 *     DCTVOL_GOLDEN_PRINT=1 build/tests/test_golden
 * prints both tables in the C syntax below, each block between its
 * "golden_...: begin" and "end" marker comments as here: replace the block
 * of golden_codec[] and/or golden_render[] with it (they are independent: a
 * renderer change only touches golden_render[]), then run `make -j2
 * cross-test-all` to see aarch64 and s390x agree. Printing never fails.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "util.h"

typedef struct golden {
    const char *name;
    uint64_t hash;
} golden;

/* ---- expected values (DCTVOL_GOLDEN_PRINT=1 prints these) ----------------- */

/* golden_codec: begin */
static const golden golden_codec[] = {
    {"u8-37x33x35/dcv", 0xb0b70e074bbbebf3ull},
    {"u8-37x33x35/decode", 0x57d54404af002bafull},
    {"u8-37x33x35/decode-fast", 0xa633eb55e4245357ull},
    {"u8-37x33x35/block-stats", 0x00f37053cc0526aaull},
    {"u8-37x33x35/dc-preview", 0xf879afd1769d09f0ull},
    {"u8-37x33x35/level1", 0xf6fe927caf970481ull},
    {"u8-37x33x35/level2", 0x6da873ef8307765aull},
    {"u8-37x33x35/level3", 0x8a321170b9a67c40ull},
    {"u8-37x33x35/dcv-mse", 0xba67e669ca47b5e8ull},
    {"u8-37x33x35/decode-mse", 0x739a9d57c6440ac5ull},
    {"u8-37x33x35/dcv-dz127", 0x4eed43dc35e6beeeull},
    {"u8-37x33x35/decode-dz127", 0x959195a885dfcea6ull},
    {"u8-37x33x35/dcv-e0", 0x52d60c1414da2510ull},
    {"u8-37x33x35/dcv-e3", 0x4a9ce66c6dc50ce5ull},
    {"u8-37x33x35/exact-e3", 0x858e0639924f08e5ull},
    {"u16b12-64x40x36/dcv", 0x292fc2231bbea9c1ull},
    {"u16b12-64x40x36/decode", 0xc4d3738eb56c0b6dull},
    {"u16b12-64x40x36/decode-fast", 0x350d5ae64245db29ull},
    {"u16b12-64x40x36/block-stats", 0x7570e0c56fd23925ull},
    {"u16b12-64x40x36/dc-preview", 0xddb56ccf5dc24057ull},
    {"u16b12-64x40x36/level1", 0x64770d2f9e117478ull},
    {"u16b12-64x40x36/level2", 0xf9eebc5cda198f01ull},
    {"u16b12-64x40x36/level3", 0x91afaf561959a901ull},
    {"u16b12-64x40x36/dcv-mse", 0x720be7baa0b46c9eull},
    {"u16b12-64x40x36/decode-mse", 0x8ff050998b570f9aull},
    {"u16b12-64x40x36/dcv-dz127", 0xa6c114f90920eb04ull},
    {"u16b12-64x40x36/decode-dz127", 0x4f472b2c1a913feaull},
    {"u16b12-64x40x36-s4/dcv", 0x329b655fffa3a4c9ull},
    {"u16b12-64x40x36-s4/decode", 0x0b737d01ba325ad1ull},
    {"u16b12-64x40x36-s4/decode-fast", 0x3c5c6d29a6799b35ull},
    {"u16b12-64x40x36-s4/block-stats", 0xd8d482a5716c1963ull},
    {"u16b12-64x40x36-s4/dc-preview", 0x8b5d09849ebf4008ull},
    {"u16b12-64x40x36-s4/level1", 0xe7184970e93c5cedull},
    {"u16b12-64x40x36-s4/level2", 0xd148a7aea7415c80ull},
    {"u16b12-64x40x36-s4/level3", 0x9a3e0438d49797b7ull},
    {"u16b12-64x40x36-s4/dcv-mse", 0x07754231687d191eull},
    {"u16b12-64x40x36-s4/decode-mse", 0x547a0ec2d4f8cad8ull},
    {"u16b12-64x40x36-s4/dcv-dz127", 0xf0fa7b464340d26eull},
    {"u16b12-64x40x36-s4/decode-dz127", 0x4422c00030e9934eull},
    {"u16b12-64x40x36-s4/dcv-e0", 0xde567e15acf8664full},
    {"u16b12-64x40x36-s4/dcv-e3", 0x7e920d2ae36f0151ull},
    {"u16b12-64x40x36-s4/exact-e3", 0xfee916ac445f503dull},
    {"u16b16-37x33x35/dcv", 0xb47ae48473032c01ull},
    {"u16b16-37x33x35/decode", 0x565bbe810db13d3eull},
    {"u16b16-37x33x35/decode-fast", 0x565bbe810db13d3eull},
    {"u16b16-37x33x35/block-stats", 0x9329f66a5c9058ddull},
    {"u16b16-37x33x35/dc-preview", 0x3509cd1ee194e4e0ull},
    {"u16b16-37x33x35/level1", 0x83ed971e02d777e8ull},
    {"u16b16-37x33x35/level2", 0xf685851cb4f06094ull},
    {"u16b16-37x33x35/level3", 0xa0e76deb1f8411c4ull},
    {"u16b16-37x33x35/dcv-mse", 0x09c5784e70e23a71ull},
    {"u16b16-37x33x35/decode-mse", 0x9446e1ec73f8ad46ull},
    {"u16b16-37x33x35/dcv-dz127", 0xede525efec08bffcull},
    {"u16b16-37x33x35/decode-dz127", 0x402e57116dae2406ull},
    {"u16b16-37x33x35-q12/dcv", 0x9cce307936d55e73ull},
    {"u16b16-37x33x35-q12/decode", 0x7dfad18c349df199ull},
    {"u16b16-37x33x35-q12/decode-fast", 0x7dfad18c349df199ull},
    {"u16b16-37x33x35-q12/block-stats", 0x405ad37b0aa63b87ull},
    {"u16b16-37x33x35-q12/dc-preview", 0x3ca55f8dbd6b2ef7ull},
    {"u16b16-37x33x35-q12/level1", 0xfc5d1a15d3f80061ull},
    {"u16b16-37x33x35-q12/level2", 0x83842408f8960efeull},
    {"u16b16-37x33x35-q12/level3", 0xfbf751fb6408a3bfull},
    {"u16b16-37x33x35-q12/dcv-mse", 0x029984f08a6f8b23ull},
    {"u16b16-37x33x35-q12/decode-mse", 0x7d8694b832a88ddbull},
    {"u16b16-37x33x35-q12/dcv-dz127", 0x07edd11deca197b9ull},
    {"u16b16-37x33x35-q12/decode-dz127", 0xc64b507b0520dce5ull},
    {"u16b16-37x33x35-q12/dcv-e0", 0x9a129c255be2ab9aull},
    {"u16b16-37x33x35-q12/dcv-e3", 0x14b4a45cc5552f46ull},
    {"u16b16-37x33x35-q12/exact-e3", 0x6caf272a38fad565ull},
    {"i16b16-37x33x35/dcv", 0x7eaf749d8fdc80b2ull},
    {"i16b16-37x33x35/decode", 0x8d6f79994a42dde0ull},
    {"i16b16-37x33x35/decode-fast", 0x8d6f79994a42dde0ull},
    {"i16b16-37x33x35/block-stats", 0x9d97229868931fb4ull},
    {"i16b16-37x33x35/dc-preview", 0x0d87898a5da73020ull},
    {"i16b16-37x33x35/level1", 0xe8fdfa5a8cfb0293ull},
    {"i16b16-37x33x35/level2", 0xb9227492ec98777full},
    {"i16b16-37x33x35/level3", 0x497797e169f4f3e0ull},
    {"i16b16-37x33x35/dcv-mse", 0xf2d230f3403e4cb0ull},
    {"i16b16-37x33x35/decode-mse", 0x04586f3949b44ab3ull},
    {"i16b16-37x33x35/dcv-dz127", 0xf7b6c6cfc77e53bcull},
    {"i16b16-37x33x35/decode-dz127", 0xde0a6ec72e08e029ull},
    {"i16b12-30x61x9/dcv", 0x17c7778d25b2b22aull},
    {"i16b12-30x61x9/decode", 0xb6798c3823ff5e60ull},
    {"i16b12-30x61x9/decode-fast", 0x1bcef77dd3a60907ull},
    {"i16b12-30x61x9/block-stats", 0x9c0b152876992babull},
    {"i16b12-30x61x9/dc-preview", 0x1d9763cbe86eca05ull},
    {"i16b12-30x61x9/level1", 0x7044bd7ec384e5f0ull},
    {"i16b12-30x61x9/level2", 0xbda8fbe2ab28d0a5ull},
    {"i16b12-30x61x9/level3", 0xd1a01c1c498ace83ull},
    {"i16b12-30x61x9/dcv-mse", 0x13b60184e68600f0ull},
    {"i16b12-30x61x9/decode-mse", 0x9a62fe13e4e2eae0ull},
    {"i16b12-30x61x9/dcv-dz127", 0xa41cb41daa414690ull},
    {"i16b12-30x61x9/decode-dz127", 0xe947b5e814e0e9d2ull},
    {"i16b12-30x61x9/dcv-e0", 0xe0066d5fec3147bbull},
    {"i16b12-30x61x9/dcv-e3", 0xdd56ff9bbe2b7ab4ull},
    {"i16b12-30x61x9/exact-e3", 0xb028e6d72fab9e3bull},
    {"u8-1x1x1/dcv", 0x7aa3a08e2fecb136ull},
    {"u8-1x1x1/decode", 0x38045c858674d5adull},
    {"u8-1x1x1/decode-fast", 0x38045c858674d5adull},
    {"u8-1x1x1/block-stats", 0x83837acb264ac0c3ull},
    {"u8-1x1x1/dc-preview", 0xaad60e1cff1ad6d4ull},
    {"u8-1x1x1/level1", 0xbe30d78e58fc33b5ull},
    {"u8-1x1x1/level2", 0xbe30d78e58fc33b5ull},
    {"u8-1x1x1/level3", 0xbe30d78e58fc33b5ull},
    {"u8-1x1x1/dcv-mse", 0x84dce95da793c3a4ull},
    {"u8-1x1x1/decode-mse", 0x38045c858674d5adull},
    {"u8-1x1x1/dcv-dz127", 0x7aa3a08e2fecb136ull},
    {"u8-1x1x1/decode-dz127", 0x38045c858674d5adull},
    {"u16b10-3x2x1/dcv", 0xf3d3d271cd717aebull},
    {"u16b10-3x2x1/decode", 0x7af7d36f616e6d70ull},
    {"u16b10-3x2x1/decode-fast", 0xfd8e84e361a58e50ull},
    {"u16b10-3x2x1/block-stats", 0x5d381f8d09c5946eull},
    {"u16b10-3x2x1/dc-preview", 0xc2672ec145e3bdeeull},
    {"u16b10-3x2x1/level1", 0x0012569ba421793aull},
    {"u16b10-3x2x1/level2", 0xe7ea0ce5312fa17dull},
    {"u16b10-3x2x1/level3", 0xa675172cc3e13123ull},
    {"u16b10-3x2x1/dcv-mse", 0x025b6b03f1f9e65dull},
    {"u16b10-3x2x1/decode-mse", 0xea30454df40faf62ull},
    {"u16b10-3x2x1/dcv-dz127", 0xd23af348226b3fc7ull},
    {"u16b10-3x2x1/decode-dz127", 0x2bf65c102041f7ecull},
    {"u16b10-3x2x1/dcv-e0", 0x8be58132fd6b8f20ull},
    {"u16b10-3x2x1/dcv-e3", 0x418c7e1022e0c487ull},
    {"u16b10-3x2x1/exact-e3", 0x62528b461e4b5f29ull},
    {"i16b16-9x1x8/dcv", 0xacb4e0a32d5951f3ull},
    {"i16b16-9x1x8/decode", 0xa0c1d4bfa20a1784ull},
    {"i16b16-9x1x8/decode-fast", 0xa0c1d4bfa20a1784ull},
    {"i16b16-9x1x8/block-stats", 0x495eab8e6e3acd8eull},
    {"i16b16-9x1x8/dc-preview", 0xb832a8c1d6c5d0bdull},
    {"i16b16-9x1x8/level1", 0xd094bea13f0bf104ull},
    {"i16b16-9x1x8/level2", 0x9c76e42a535d7b6cull},
    {"i16b16-9x1x8/level3", 0x7ff8c1436d98e337ull},
    {"i16b16-9x1x8/dcv-mse", 0x60933c87f9937c23ull},
    {"i16b16-9x1x8/decode-mse", 0x73fe6314c0e4f2c4ull},
    {"i16b16-9x1x8/dcv-dz127", 0x4fba0053318264deull},
    {"i16b16-9x1x8/decode-dz127", 0xb16118e4e2d670feull},
    {"u8b5-7x13x2/dcv", 0xb91a16899e86a59aull},
    {"u8b5-7x13x2/decode", 0x9c01f3a22aa08d69ull},
    {"u8b5-7x13x2/decode-fast", 0xdee57f0c9aaccbe1ull},
    {"u8b5-7x13x2/block-stats", 0x4bd11cafb1dd79a0ull},
    {"u8b5-7x13x2/dc-preview", 0x21c8b537192d18b5ull},
    {"u8b5-7x13x2/level1", 0x66e1cdd4d63f7d7dull},
    {"u8b5-7x13x2/level2", 0x7520c255ff3f1b52ull},
    {"u8b5-7x13x2/level3", 0xe85ec43fbca901f7ull},
    {"u8b5-7x13x2/dcv-mse", 0x10ebd2748d0279efull},
    {"u8b5-7x13x2/decode-mse", 0xb3533cdf8b663c26ull},
    {"u8b5-7x13x2/dcv-dz127", 0xd1486fb8330bf55cull},
    {"u8b5-7x13x2/decode-dz127", 0x1b357a6a797ad601ull},
    {"u8b5-7x13x2/dcv-e0", 0xc34aeb838b75f852ull},
    {"u8b5-7x13x2/dcv-e3", 0x6f5226164ccbeea7ull},
    {"u8b5-7x13x2/exact-e3", 0x91bd2f57a0f2bb89ull},
    {"u16b12-const-40x40x40/dcv", 0xf812f294e1ec353dull},
    {"u16b12-const-40x40x40/decode", 0x59b9344dc83152e5ull},
    {"u16b12-const-40x40x40/decode-fast", 0x59b9344dc83152e5ull},
    {"u16b12-const-40x40x40/block-stats", 0xf82c0c5fda2fe935ull},
    {"u16b12-const-40x40x40/dc-preview", 0x3cb627d48c6d9b3bull},
    {"u16b12-const-40x40x40/level1", 0xa174f3f396615bd5ull},
    {"u16b12-const-40x40x40/level2", 0xf44e01a4b11222a5ull},
    {"u16b12-const-40x40x40/level3", 0x3a66a6153bdcc43bull},
    {"u16b12-const-40x40x40/dcv-mse", 0x60c0627e213c206cull},
    {"u16b12-const-40x40x40/decode-mse", 0x59b9344dc83152e5ull},
    {"u16b12-const-40x40x40/dcv-dz127", 0xf812f294e1ec353dull},
    {"u16b12-const-40x40x40/decode-dz127", 0x59b9344dc83152e5ull},
    {"phantom-u16b12-48x40x36/dcv", 0x0ab0b4da87cbcbabull},
    {"phantom-u16b12-48x40x36/decode", 0xef18fd41dd33987full},
    {"phantom-u16b12-48x40x36/decode-fast", 0x3f30210870c474a7ull},
    {"phantom-u16b12-48x40x36/block-stats", 0x834f3b8d5ffa5b3aull},
    {"phantom-u16b12-48x40x36/dc-preview", 0x945d72a811b36eacull},
    {"phantom-u16b12-48x40x36/level1", 0xbfc2739831917fd3ull},
    {"phantom-u16b12-48x40x36/level2", 0x029abd794ff003a4ull},
    {"phantom-u16b12-48x40x36/level3", 0x41066881ce2601dfull},
    {"phantom-u16b12-48x40x36/dcv-mse", 0x98834943cfb7f092ull},
    {"phantom-u16b12-48x40x36/decode-mse", 0x8d5d7253f6675035ull},
    {"phantom-u16b12-48x40x36/dcv-dz127", 0xe0d083bfa5060db6ull},
    {"phantom-u16b12-48x40x36/decode-dz127", 0xd75230adec783f30ull},
    {"phantom-u16b12-48x40x36/dcv-e0", 0x44457582e54e30ccull},
    {"phantom-u16b12-48x40x36/dcv-e3", 0xdc56b32bfebf71b7ull},
    {"phantom-u16b12-48x40x36/exact-e3", 0x8ca945d227e86fb9ull},
    {"u8-37x33x35/f2-dcv", 0xf05e9f1198ba9749ull},
    {"u8-37x33x35/f2-decode", 0x093606f970cd5640ull},
    {"u8-37x33x35/f2-dc-preview", 0x6e970ed3dfc494d8ull},
    {"u8-37x33x35/f2-level1", 0x1bf9ea4899bacc77ull},
    {"u8-37x33x35/f2-level3", 0x07b4446a333a6ed8ull},
    {"u8-37x33x35/f2-dcv-e3", 0x598ce509ce9803b9ull},
    {"u8-37x33x35/f2-exact-e3", 0xc018b7afea06b099ull},
    {"u8-37x33x35/f2-dcv-mse", 0x8823a25680d55943ull},
    {"u8-37x33x35/f2-decode-mse", 0x1c7376c8694ded4eull},
    {"u16b12-64x40x36/f2-dcv", 0x97b798f387c9ada8ull},
    {"u16b12-64x40x36/f2-decode", 0x34a68d015c22c207ull},
    {"u16b12-64x40x36/f2-dc-preview", 0x63d398278b1e8414ull},
    {"u16b12-64x40x36/f2-level1", 0x0b76befc0e6d4b3aull},
    {"u16b12-64x40x36/f2-level3", 0xca75fc0b7b0e5c78ull},
    {"u16b12-64x40x36/f2-dcv-mse", 0x5e33d6b8183a7bddull},
    {"u16b12-64x40x36/f2-decode-mse", 0x19f948ccebd8bbdeull},
    {"u16b12-64x40x36-s4/f2-dcv", 0x992735fa9120c6b0ull},
    {"u16b12-64x40x36-s4/f2-decode", 0x03abcaeccafea7b9ull},
    {"u16b12-64x40x36-s4/f2-dc-preview", 0xd2668cd5250458b6ull},
    {"u16b12-64x40x36-s4/f2-level1", 0xbb51c0ea2c5413c1ull},
    {"u16b12-64x40x36-s4/f2-level3", 0x12cae33295664972ull},
    {"u16b12-64x40x36-s4/f2-dcv-e3", 0xe039b88f6971cfd8ull},
    {"u16b12-64x40x36-s4/f2-exact-e3", 0x724d3c4df5d8e216ull},
    {"u16b12-64x40x36-s4/f2-dcv-mse", 0x4c757e242c13707full},
    {"u16b12-64x40x36-s4/f2-decode-mse", 0xe58971bef2e747cdull},
    {"u16b16-37x33x35/f2-dcv", 0xa52ccec227ffca72ull},
    {"u16b16-37x33x35/f2-decode", 0x62c6a2ba35f99042ull},
    {"u16b16-37x33x35/f2-dc-preview", 0xed4cb1f38d1f38d4ull},
    {"u16b16-37x33x35/f2-level1", 0xc2dfa769f43d543full},
    {"u16b16-37x33x35/f2-level3", 0xbd34c3f2404f2b34ull},
    {"u16b16-37x33x35/f2-dcv-mse", 0x97568e769409cd07ull},
    {"u16b16-37x33x35/f2-decode-mse", 0x1981d183781c8483ull},
    {"u16b16-37x33x35-q12/f2-dcv", 0xe6ac39c750c40580ull},
    {"u16b16-37x33x35-q12/f2-decode", 0x1605412075559f84ull},
    {"u16b16-37x33x35-q12/f2-dc-preview", 0xdfc91e4bcd7057c7ull},
    {"u16b16-37x33x35-q12/f2-level1", 0x458a5d27ed7c2590ull},
    {"u16b16-37x33x35-q12/f2-level3", 0x52a300a90a3f749full},
    {"u16b16-37x33x35-q12/f2-dcv-e3", 0xfea05589c03256d6ull},
    {"u16b16-37x33x35-q12/f2-exact-e3", 0xcfa97d0ef5fbe5d2ull},
    {"u16b16-37x33x35-q12/f2-dcv-mse", 0x46bc8cefaaecfa11ull},
    {"u16b16-37x33x35-q12/f2-decode-mse", 0x6af1ad3b1946e0a7ull},
    {"i16b16-37x33x35/f2-dcv", 0xb5052335cfbd6614ull},
    {"i16b16-37x33x35/f2-decode", 0xf72fa122f36e6ecaull},
    {"i16b16-37x33x35/f2-dc-preview", 0xf2d03e758b96d255ull},
    {"i16b16-37x33x35/f2-level1", 0xac9b093f65f132b0ull},
    {"i16b16-37x33x35/f2-level3", 0x0de6a6df1f89fc79ull},
    {"i16b16-37x33x35/f2-dcv-mse", 0xac21aefbc74f4df5ull},
    {"i16b16-37x33x35/f2-decode-mse", 0x29d6b913f42aee9dull},
    {"i16b12-30x61x9/f2-dcv", 0x14dd67eaf484a2dcull},
    {"i16b12-30x61x9/f2-decode", 0xa3c5441a1fdb47c1ull},
    {"i16b12-30x61x9/f2-dc-preview", 0xce079ad0c54e56b7ull},
    {"i16b12-30x61x9/f2-level1", 0x1ee449bd5dad7fbdull},
    {"i16b12-30x61x9/f2-level3", 0xf127fda112e01547ull},
    {"i16b12-30x61x9/f2-dcv-e3", 0xeab3f6f9fc89ae0full},
    {"i16b12-30x61x9/f2-exact-e3", 0x8fa7c49a0c0869f7ull},
    {"i16b12-30x61x9/f2-dcv-mse", 0x205c0acae8f11e79ull},
    {"i16b12-30x61x9/f2-decode-mse", 0xe6c178126309b189ull},
    {"u8-1x1x1/f2-dcv", 0x93510ab7c5f7697aull},
    {"u8-1x1x1/f2-decode", 0x38045c858674d5adull},
    {"u8-1x1x1/f2-dc-preview", 0xaad60e1cff1ad6d4ull},
    {"u8-1x1x1/f2-level1", 0xbe30d78e58fc33b5ull},
    {"u8-1x1x1/f2-level3", 0xbe30d78e58fc33b5ull},
    {"u8-1x1x1/f2-dcv-mse", 0x6db671d4324d3d64ull},
    {"u8-1x1x1/f2-decode-mse", 0x38045c858674d5adull},
    {"u16b10-3x2x1/f2-dcv", 0x9e08666119c0e957ull},
    {"u16b10-3x2x1/f2-decode", 0x7af7d36f616e6d70ull},
    {"u16b10-3x2x1/f2-dc-preview", 0xc2672ec145e3bdeeull},
    {"u16b10-3x2x1/f2-level1", 0x0012569ba421793aull},
    {"u16b10-3x2x1/f2-level3", 0xa675172cc3e13123ull},
    {"u16b10-3x2x1/f2-dcv-e3", 0xd429c3772d5308a3ull},
    {"u16b10-3x2x1/f2-exact-e3", 0x62528b461e4b5f29ull},
    {"u16b10-3x2x1/f2-dcv-mse", 0x144ec0537749f5f1ull},
    {"u16b10-3x2x1/f2-decode-mse", 0xea30454df40faf62ull},
    {"i16b16-9x1x8/f2-dcv", 0x604efacff27ec30full},
    {"i16b16-9x1x8/f2-decode", 0xa0c1d4bfa20a1784ull},
    {"i16b16-9x1x8/f2-dc-preview", 0xb832a8c1d6c5d0bdull},
    {"i16b16-9x1x8/f2-level1", 0xd094bea13f0bf104ull},
    {"i16b16-9x1x8/f2-level3", 0x7ff8c1436d98e337ull},
    {"i16b16-9x1x8/f2-dcv-mse", 0x1dd504cc63b302bfull},
    {"i16b16-9x1x8/f2-decode-mse", 0x73fe6314c0e4f2c4ull},
    {"u8b5-7x13x2/f2-dcv", 0x862cfd9ef61aa012ull},
    {"u8b5-7x13x2/f2-decode", 0x9c01f3a22aa08d69ull},
    {"u8b5-7x13x2/f2-dc-preview", 0x21c8b537192d18b5ull},
    {"u8b5-7x13x2/f2-level1", 0x66e1cdd4d63f7d7dull},
    {"u8b5-7x13x2/f2-level3", 0xe85ec43fbca901f7ull},
    {"u8b5-7x13x2/f2-dcv-e3", 0x288f01c3687e6de7ull},
    {"u8b5-7x13x2/f2-exact-e3", 0x91bd2f57a0f2bb89ull},
    {"u8b5-7x13x2/f2-dcv-mse", 0xf8dd641106de70f7ull},
    {"u8b5-7x13x2/f2-decode-mse", 0xb3533cdf8b663c26ull},
    {"u16b12-const-40x40x40/f2-dcv", 0x14115475a2e7dcd0ull},
    {"u16b12-const-40x40x40/f2-decode", 0xf60df2debba8c525ull},
    {"u16b12-const-40x40x40/f2-dc-preview", 0x3cb627d48c6d9b3bull},
    {"u16b12-const-40x40x40/f2-level1", 0x616d775d91d7a8a5ull},
    {"u16b12-const-40x40x40/f2-level3", 0x3a66a6153bdcc43bull},
    {"u16b12-const-40x40x40/f2-dcv-mse", 0xa9dd8118a5a23a85ull},
    {"u16b12-const-40x40x40/f2-decode-mse", 0xf60df2debba8c525ull},
    {"phantom-u16b12-48x40x36/f2-dcv", 0x7cab023719fdd93aull},
    {"phantom-u16b12-48x40x36/f2-decode", 0xdbfd8c6144afc758ull},
    {"phantom-u16b12-48x40x36/f2-dc-preview", 0xec471fbf77f4f69bull},
    {"phantom-u16b12-48x40x36/f2-level1", 0x756235ed15664599ull},
    {"phantom-u16b12-48x40x36/f2-level3", 0x885b6d2904f1a327ull},
    {"phantom-u16b12-48x40x36/f2-dcv-e3", 0xbbd6a9dab1c68460ull},
    {"phantom-u16b12-48x40x36/f2-exact-e3", 0xc9b24fdf06007d55ull},
    {"phantom-u16b12-48x40x36/f2-dcv-mse", 0xf64f8976cc886242ull},
    {"phantom-u16b12-48x40x36/f2-decode-mse", 0xf95a289afe3e1fc4ull},
    {NULL, 0}
};
/* golden_codec: end */

/* golden_render: begin */
static const golden golden_render[] = {
    {"u8-37x33x35/fixed/az30el20/gw-shade", 0x1abd64dcd603f51dull},
    {"u8-37x33x35/fixed/az200el-40r15z1.25/gw-shade", 0x59cd0ef016c715f1ull},
    {"u8-37x33x35/fixed/axis/gw-shade", 0x3ea982aa5a6ea1b1ull},
    {"u8-37x33x35/fixed/matrix/gw-shade", 0xf271e725d907311cull},
    {"u8-37x33x35/fixed/az30el20/plain", 0x57f88c87157f8414ull},
    {"u8-37x33x35/fixed/az30el20/shade-2lights", 0xd3ecc9c445e89badull},
    {"u8-37x33x35/fixed/az30el20/shiny", 0xf920eb08e0deeaafull},
    {"u8-37x33x35/fixed/az200el-40r15z1.25/mip", 0x5f6050eca750e7acull},
    {"u8-37x33x35/fixed/az30el20/shade-2lights/dc-approx", 0x06f2e044dabb4b72ull},
    {"u8-37x33x35/fixed/az30el20/gw-shade/lod1", 0x34fb779a72321ac5ull},
    {"u8-37x33x35/fixed/az30el20/gw-shade/lod2", 0xf89ec4eba9b42c60ull},
    {"u8-37x33x35/fixed/az30el20/gw-shade/lod3", 0x1c185ed13ff17f11ull},
    {"u8-37x33x35/fixed/az200el-40r15z1.25/mip/lod2", 0x18fa3a03b9e88aa0ull},
    {"u8-37x33x35/fixed/matrix/plain/no-skip-no-term", 0x69ffea1e32aca8d6ull},
    {"u8-37x33x35/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0xce71a2ef9fa54c17ull},
    {"u8-37x33x35/fixed/az30el20/gw-shade/jitter", 0x5ab3b9384f445f90ull},
    {"u8-37x33x35/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x8dffcd4548bd54fcull},
    {"u16b12-64x40x36/fixed/az30el20/gw-shade", 0x3634b80c76726b49ull},
    {"u16b12-64x40x36/fixed/az200el-40r15z1.25/gw-shade", 0x5b5a9092c62ea6d1ull},
    {"u16b12-64x40x36/fixed/axis/gw-shade", 0xbae39eb42831475eull},
    {"u16b12-64x40x36/fixed/matrix/gw-shade", 0x9fff634e8d7c397cull},
    {"u16b12-64x40x36/fixed/az30el20/plain", 0x6b5a967103ab42f1ull},
    {"u16b12-64x40x36/fixed/az30el20/shade-2lights", 0x7c5e2bfaac06f867ull},
    {"u16b12-64x40x36/fixed/az30el20/shiny", 0x18f1fce14fe502bbull},
    {"u16b12-64x40x36/fixed/az200el-40r15z1.25/mip", 0x96aac0e445e24ea2ull},
    {"u16b12-64x40x36/fixed/az30el20/shade-2lights/dc-approx", 0xef091d2379ba6371ull},
    {"u16b12-64x40x36/fixed/az30el20/gw-shade/lod1", 0x7e6cdb5842e4d39aull},
    {"u16b12-64x40x36/fixed/az30el20/gw-shade/lod2", 0xff92283836b1324aull},
    {"u16b12-64x40x36/fixed/az30el20/gw-shade/lod3", 0x03db99d63618e369ull},
    {"u16b12-64x40x36/fixed/az200el-40r15z1.25/mip/lod2", 0xace584a98664605dull},
    {"u16b12-64x40x36/fixed/matrix/plain/no-skip-no-term", 0x1d1d31cdb68262d5ull},
    {"u16b12-64x40x36/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0x2f1d35fdf50bb04eull},
    {"u16b12-64x40x36/fixed/az30el20/gw-shade/jitter", 0xed2f90da76d6e788ull},
    {"u16b12-64x40x36/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x378274246cc5dd98ull},
    {"u16b16-37x33x35/fixed/az30el20/gw-shade", 0x2c3ebd731b86b0d7ull},
    {"u16b16-37x33x35/fixed/az200el-40r15z1.25/gw-shade", 0x00da60d11c0bc6ceull},
    {"u16b16-37x33x35/fixed/axis/gw-shade", 0x1bc98bde7ee42b5aull},
    {"u16b16-37x33x35/fixed/matrix/gw-shade", 0xc5b624c6254e31d7ull},
    {"u16b16-37x33x35/fixed/az30el20/plain", 0x9a2a4770db17f140ull},
    {"u16b16-37x33x35/fixed/az30el20/shade-2lights", 0x223b5e621ab48794ull},
    {"u16b16-37x33x35/fixed/az30el20/shiny", 0x092fc0c2dedf738eull},
    {"u16b16-37x33x35/fixed/az200el-40r15z1.25/mip", 0xa402c0fe667d0709ull},
    {"u16b16-37x33x35/fixed/az30el20/shade-2lights/dc-approx", 0x42aab5af473b580eull},
    {"u16b16-37x33x35/fixed/az30el20/gw-shade/lod1", 0x8287a1167970c3e3ull},
    {"u16b16-37x33x35/fixed/az30el20/gw-shade/lod2", 0x535c9ca83f8e886bull},
    {"u16b16-37x33x35/fixed/az30el20/gw-shade/lod3", 0x0b672f9ef82e4766ull},
    {"u16b16-37x33x35/fixed/az200el-40r15z1.25/mip/lod2", 0xcd78af2df260b4b0ull},
    {"u16b16-37x33x35/fixed/matrix/plain/no-skip-no-term", 0x06477468ba720a4eull},
    {"u16b16-37x33x35/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0x16db5fbd1910cd77ull},
    {"u16b16-37x33x35/fixed/az30el20/gw-shade/jitter", 0x9d8b203b087c39f2ull},
    {"u16b16-37x33x35/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x930dc70869ce747dull},
    {"i16b16-37x33x35/fixed/az30el20/gw-shade", 0x29791e3e3fc37bc9ull},
    {"i16b16-37x33x35/fixed/az200el-40r15z1.25/gw-shade", 0xec7677b2248ae8e7ull},
    {"i16b16-37x33x35/fixed/axis/gw-shade", 0xcb9b5e7e54fec416ull},
    {"i16b16-37x33x35/fixed/matrix/gw-shade", 0xb685f467b138dd3bull},
    {"i16b16-37x33x35/fixed/az30el20/plain", 0xc17b80151831f0a1ull},
    {"i16b16-37x33x35/fixed/az30el20/shade-2lights", 0xd3001027c843da28ull},
    {"i16b16-37x33x35/fixed/az30el20/shiny", 0x99eb72fb25d5fac8ull},
    {"i16b16-37x33x35/fixed/az200el-40r15z1.25/mip", 0xb5cb02ab8da14d46ull},
    {"i16b16-37x33x35/fixed/az30el20/shade-2lights/dc-approx", 0x99dbd4dbb898905aull},
    {"i16b16-37x33x35/fixed/az30el20/gw-shade/lod1", 0xaa31d30f912364c3ull},
    {"i16b16-37x33x35/fixed/az30el20/gw-shade/lod2", 0x811086d1547a5cc1ull},
    {"i16b16-37x33x35/fixed/az30el20/gw-shade/lod3", 0x11d9105898d16153ull},
    {"i16b16-37x33x35/fixed/az200el-40r15z1.25/mip/lod2", 0xf6fcf14eeea70341ull},
    {"i16b16-37x33x35/fixed/matrix/plain/no-skip-no-term", 0xd719e694adaf0e70ull},
    {"i16b16-37x33x35/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0xd9b111ae1f11f77bull},
    {"i16b16-37x33x35/fixed/az30el20/gw-shade/jitter", 0xc52a870e7014049dull},
    {"i16b16-37x33x35/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x10802bc05b0c62ecull},
    {"u16b12-const-40x40x40/fixed/az30el20/gw-shade", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az200el-40r15z1.25/gw-shade", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/axis/gw-shade", 0xd5f692c37536b0d5ull},
    {"u16b12-const-40x40x40/fixed/matrix/gw-shade", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az30el20/plain", 0x2b2b5cfdbf4ddf7eull},
    {"u16b12-const-40x40x40/fixed/az30el20/shade-2lights", 0xa06928ab44cf5a17ull},
    {"u16b12-const-40x40x40/fixed/az30el20/shiny", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az200el-40r15z1.25/mip", 0x9122f868cb34e4feull},
    {"u16b12-const-40x40x40/fixed/az30el20/shade-2lights/dc-approx", 0xa06928ab44cf5a17ull},
    {"u16b12-const-40x40x40/fixed/az30el20/gw-shade/lod1", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az30el20/gw-shade/lod2", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az30el20/gw-shade/lod3", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az200el-40r15z1.25/mip/lod2", 0xd57516452400e519ull},
    {"u16b12-const-40x40x40/fixed/matrix/plain/no-skip-no-term", 0x68f735141b7dd3f6ull},
    {"u16b12-const-40x40x40/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az30el20/gw-shade/jitter", 0x2e12471f8680d325ull},
    {"u16b12-const-40x40x40/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x982400d1545f5778ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/gw-shade", 0xaf6e19badd3a49bfull},
    {"phantom-u16b12-48x40x36/fixed/az200el-40r15z1.25/gw-shade", 0xe220805b1049aef3ull},
    {"phantom-u16b12-48x40x36/fixed/axis/gw-shade", 0x495125823d5e8f94ull},
    {"phantom-u16b12-48x40x36/fixed/matrix/gw-shade", 0x9b00fdb58bf7e725ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/plain", 0x8363c112148c5192ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/shade-2lights", 0x1efb33c1c1ad22e4ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/shiny", 0x1b637bc374e13294ull},
    {"phantom-u16b12-48x40x36/fixed/az200el-40r15z1.25/mip", 0x95684519949a7bffull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/shade-2lights/dc-approx", 0x1efb33c1c1ad22e4ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/gw-shade/lod1", 0x3877d37d14ea9585ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/gw-shade/lod2", 0xd67c4920cfcf3988ull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/gw-shade/lod3", 0x5589c3f3cf485f43ull},
    {"phantom-u16b12-48x40x36/fixed/az200el-40r15z1.25/mip/lod2", 0x00997a8e034caf75ull},
    {"phantom-u16b12-48x40x36/fixed/matrix/plain/no-skip-no-term", 0x3fce999e388c59dbull},
    {"phantom-u16b12-48x40x36/fixed/az200el-40r15z1.25/shiny/tiles-13x9", 0x2a924961c6a3a70bull},
    {"phantom-u16b12-48x40x36/fixed/az30el20/gw-shade/jitter", 0xde6dc3bebcf9edf2ull},
    {"phantom-u16b12-48x40x36/fixed/az200el-40r15z1.25/shade-2lights/two-sided/jitter", 0x9b4d925a71ee09ebull},
    {NULL, 0}
};
/* golden_render: end */

/* ---- FNV-1a, 64 bits, over explicitly ordered bytes ----------------------- */

#define FNV_OFFSET 0xcbf29ce484222325ull
#define FNV_PRIME 0x100000001b3ull

static uint64_t fnv_bytes(uint64_t h, const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= FNV_PRIME;
    }
    return h;
}

static uint64_t fnv_u32(uint64_t h, uint32_t v)
{
    uint8_t b[4];
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
    b[2] = (uint8_t)(v >> 16);
    b[3] = (uint8_t)(v >> 24);
    return fnv_bytes(h, b, 4);
}

static uint64_t fnv_i32(uint64_t h, int32_t v)
{
    return fnv_u32(h, (uint32_t)v);
}

static uint64_t fnv_u16(uint64_t h, uint16_t v)
{
    uint8_t b[2];
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
    return fnv_bytes(h, b, 2);
}

/* ---- comparing with the table ---------------------------------------------- */

static int g_print;            /* DCTVOL_GOLDEN_PRINT=1 */
static unsigned g_mismatch;    /* in the current test */

static void golden_check(const golden *table, const char *name, uint64_t h)
{
    const golden *g;
    if (g_print) {
        printf("    {\"%s\", 0x%016llxull},\n", name, (unsigned long long)h);
        return;
    }
    for (g = table; g->name; g++)
        if (strcmp(g->name, name) == 0)
            break;
    if (!g->name) {
        print_message("golden: %s = 0x%016llx is not in the table\n", name, (unsigned long long)h);
        g_mismatch++;
    } else if (g->hash != h) {
        print_message("golden: %s = 0x%016llx, expected 0x%016llx\n", name, (unsigned long long)h,
                      (unsigned long long)g->hash);
        g_mismatch++;
    }
}

/* ---- volumes made in code (integer arithmetic only) ----------------------- */

/* Voxel of a test volume: a smooth quadratic bowl, a ball with a sharp edge,
 * a slab, and noise of amplitude 'noise' (fraction 1/64 of the range each),
 * scaled to [lo, hi]. All integer: the same on every host. */
static void vol_make(tvol *t, uint32_t X, uint32_t Y, uint32_t Z, unsigned type, unsigned bits,
                     unsigned noise, uint64_t seed)
{
    int64_t lo, hi, range;
    uint64_t rs = seed;
    uint32_t x, y, z;
    size_t i = 0;
    t->dims[0] = X;
    t->dims[1] = Y;
    t->dims[2] = Z;
    t->type = type;
    t->bits = bits;
    t->qbits = 0;
    t->major = 0;
    t->v = (int32_t *)malloc((size_t)X * Y * Z * sizeof(int32_t));
    assert_non_null(t->v);
    lo = type == DCTVOL_I16 ? -((int64_t)1 << (bits - 1)) : 0;
    hi = type == DCTVOL_I16 ? ((int64_t)1 << (bits - 1)) - 1 : ((int64_t)1 << bits) - 1;
    range = hi - lo;
    for (z = 0; z < Z; z++)
        for (y = 0; y < Y; y++)
            for (x = 0; x < X; x++, i++) {
                int64_t dx = 2 * (int64_t)x - X, dy = 2 * (int64_t)y - Y, dz = 2 * (int64_t)z - Z;
                int64_t r2 = dx * dx + dy * dy + dz * dz;
                int64_t rmax = (int64_t)X * X + (int64_t)Y * Y + (int64_t)Z * Z; /* > 0 */
                int64_t v = lo + range / 8 + range * 3 / 8 * r2 / rmax;    /* bowl */
                if (4 * r2 < rmax / 4)
                    v += range * 3 / 8;                                     /* ball */
                if ((x + 2 * z) % 23 < 3)
                    v += range / 5;                                         /* slabs */
                if (noise)
                    v += (int64_t)(t_rand(&rs) % (uint64_t)(range / 64 * noise + 1)) - range / 128 * noise;
                t->v[i] = (int32_t)(v < lo ? lo : v > hi ? hi : v);
            }
}

/* ---- the cases -------------------------------------------------------------- */

typedef struct gcase {
    const char *name;
    uint32_t dims[3];
    unsigned type, bits;
    int kind;              /* 0 vol_make, 1 constant (value = seed), 2 the library's phantom */
    unsigned noise;
    uint64_t seed;
    double scale;
    unsigned qbits;
    int render;            /* 1: also the renders */
} gcase;

static const gcase g_cases[] = {
    {"u8-37x33x35", {37, 33, 35}, DCTVOL_U8, 8, 0, 2, 11, 1.0, 0, 1},
    {"u16b12-64x40x36", {64, 40, 36}, DCTVOL_U16, 12, 0, 1, 12, 1.0, 0, 1},
    {"u16b12-64x40x36-s4", {64, 40, 36}, DCTVOL_U16, 12, 0, 1, 12, 4.0, 0, 0},
    {"u16b16-37x33x35", {37, 33, 35}, DCTVOL_U16, 16, 0, 2, 13, 0.5, 0, 1},
    {"u16b16-37x33x35-q12", {37, 33, 35}, DCTVOL_U16, 16, 0, 3, 14, 1.0, 12, 0},
    {"i16b16-37x33x35", {37, 33, 35}, DCTVOL_I16, 16, 0, 2, 15, 1.0, 0, 1},
    {"i16b12-30x61x9", {30, 61, 9}, DCTVOL_I16, 12, 0, 1, 16, 2.0, 0, 0},
    {"u8-1x1x1", {1, 1, 1}, DCTVOL_U8, 8, 0, 0, 17, 1.0, 0, 0},
    {"u16b10-3x2x1", {3, 2, 1}, DCTVOL_U16, 10, 0, 4, 18, 1.0, 0, 0},
    {"i16b16-9x1x8", {9, 1, 8}, DCTVOL_I16, 16, 0, 4, 19, 0.25, 0, 0},
    {"u8b5-7x13x2", {7, 13, 2}, DCTVOL_U8, 5, 0, 8, 20, 1.0, 0, 0},
    {"u16b12-const-40x40x40", {40, 40, 40}, DCTVOL_U16, 12, 1, 0, 1234, 1.0, 0, 1},
    {"phantom-u16b12-48x40x36", {48, 40, 36}, DCTVOL_U16, 12, 2, 0, 0, 1.0, 0, 1},
};
#define NCASES (sizeof g_cases / sizeof g_cases[0])

static dctvol_decoder g_dec;
static dctvol_renderer g_r;

static void case_volume(const gcase *c, tvol *t)
{
    if (c->kind == 1)
        tvol_make(t, VOL_CONST, c->dims[0], c->dims[1], c->dims[2], c->type, c->bits, (int64_t)c->seed);
    else if (c->kind == 2)
        tvol_make(t, VOL_PHANTOM, c->dims[0], c->dims[1], c->dims[2], c->type, c->bits, 0);
    else
        vol_make(t, c->dims[0], c->dims[1], c->dims[2], c->type, c->bits, c->noise, c->seed);
    t->qbits = c->qbits;
}

static uint8_t *case_encode(const gcase *c, size_t *size)
{
    tvol t;
    uint8_t *file = NULL;
    case_volume(c, &t);
    assert_int_equal(t_encode(&t, c->scale, &file, size, NULL), 0);
    tvol_free(&t);
    return file;
}

static unsigned get_major(const uint8_t *file)
{
    return (unsigned)file[8] | (unsigned)file[9] << 8;
}

static void open_dec(const uint8_t *file, size_t size, dctvol_mem_reader *m, dctvol_info *info)
{
    dctvol_source src;
    dctvol_source_memory(&src, m, file, size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, info), 0);
}

/* A file's bytes and size. */
static uint64_t hash_file(const uint8_t *file, size_t size)
{
    return fnv_u32(fnv_bytes(FNV_OFFSET, file, size), (uint32_t)size);
}

/* The residual layer of t at E appended to the lossy file *file (both
 * formats): its bytes (case/PREdcv-eE) and, for E > 0, its exact decode
 * (case/PREexact-eE; at E = 0 the decode is t itself), every voxel checked
 * within E of t. */
static void check_residual(const gcase *c, const tvol *t, uint8_t **file, size_t *size, uint32_t E, const char *pre)
{
    const size_t n = (size_t)c->dims[0] * c->dims[1] * c->dims[2];
    const unsigned major = get_major(*file);
    char name[96];
    int32_t *v = NULL;
    dctvol_info in;
    uint64_t hv = FNV_OFFSET;
    size_t i;
    assert_int_equal(t_residual(t, E, file, size, NULL), 0);
    snprintf(name, sizeof name, "%s/%sdcv-e%u", c->name, pre, (unsigned)E);
    golden_check(golden_codec, name, hash_file(*file, *size));
    assert_int_equal(t_decode_exact(*file, *size, &v, &in), 0);
    assert_int_equal(in.format_major, major);
    for (i = 0; i < n; i++) {
        int32_t d = v[i] - t->v[i];
        assert_true(d <= (int32_t)E && -d <= (int32_t)E);
        hv = fnv_i32(hv, v[i]);
    }
    if (E) {
        snprintf(name, sizeof name, "%s/%sexact-e%u", c->name, pre, (unsigned)E);
        golden_check(golden_codec, name, hv);
    }
    free(v);
}

/* Every macro-block decoded with the IDCT 'kind': its whole written extent. */
static uint64_t hash_decode(const uint8_t *file, size_t size, unsigned kind)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_mem_reader m;
    dctvol_info info;
    uint64_t h = FNV_OFFSET;
    uint32_t mb;
    open_dec(file, size, &m, &info);
    assert_int_equal(dctvol_decoder_set_idct(&g_dec, kind), 0);
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        unsigned x, y, z;
        assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi), 0);
        assert_int_equal(dctvol_decode_mb(&g_dec, mb, buf, sizeof buf), 0);
        h = fnv_u32(h, mi.size[0]);
        h = fnv_u32(h, mi.size[1]);
        h = fnv_u32(h, mi.size[2]);
        h = fnv_i32(h, mi.vmin);
        h = fnv_i32(h, mi.vmax);
        for (z = 0; z < mi.size[2]; z++)
            for (y = 0; y < mi.size[1]; y++)
                for (x = 0; x < mi.size[0]; x++)
                    h = fnv_i32(h, t_mb_voxel(buf, info.type, x, y, z));
    }
    return h;
}

static uint64_t hash_block_stats(const uint8_t *file, size_t size)
{
    static dctvol_block_stats st[DCTVOL_MB_BLOCKS];
    dctvol_mem_reader m;
    dctvol_info info;
    uint64_t h = FNV_OFFSET;
    uint32_t mb, b;
    open_dec(file, size, &m, &info);
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi), 0);
        assert_int_equal(dctvol_mb_block_stats(&g_dec, mb, st, DCTVOL_MB_BLOCKS), 0);
        for (b = 0; b < mi.blocks; b++) {
            h = fnv_i32(h, st[b].mean_q8);
            h = fnv_u32(h, st[b].sd_q8);
            h = fnv_i32(h, st[b].lo);
            h = fnv_i32(h, st[b].hi);
            h = fnv_u32(h, st[b].last_nz);
        }
    }
    return h;
}

static uint64_t hash_preview(const uint8_t *file, size_t size)
{
    dctvol_mem_reader m;
    dctvol_info info;
    int32_t *pv;
    size_t n, i;
    uint64_t h = FNV_OFFSET;
    open_dec(file, size, &m, &info);
    n = (size_t)((info.dims[0] + 7) / 8) * ((info.dims[1] + 7) / 8) * ((info.dims[2] + 7) / 8);
    pv = (int32_t *)malloc(n * sizeof *pv);
    assert_non_null(pv);
    assert_int_equal(dctvol_decode_dc_preview(&g_dec, pv, n), 0);
    for (i = 0; i < n; i++)
        h = fnv_i32(h, pv[i]);
    free(pv);
    return h;
}

/* The volume at a level (dctvol_decode_mb_level), assembled from the owned
 * cells of every macro-block in file order, each box's cells hashed with
 * the box. */
static uint64_t hash_level(const uint8_t *file, size_t size, unsigned level)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_mem_reader m;
    dctvol_info info;
    uint64_t h = FNV_OFFSET;
    uint32_t mb;
    open_dec(file, size, &m, &info);
    for (mb = 0; mb < info.mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t lo[3], n[3], a, k, total;
        assert_int_equal(dctvol_mb_info_get(&g_dec, mb, &mi), 0);
        if (!t_level_box(&info, &mi, level, lo, n))
            continue;
        total = n[0] * n[1] * n[2];
        assert_int_equal(dctvol_decode_mb_level(&g_dec, mb, level, lo, n, buf, sizeof buf), 0);
        for (a = 0; a < 3; a++) {
            h = fnv_u32(h, lo[a]);
            h = fnv_u32(h, n[a]);
        }
        for (k = 0; k < total; k++)
            h = fnv_i32(h, t_value(buf, info.type, k));
    }
    return h;
}

/* The library's own answers must not depend on the host either; a decoded
 * volume is also checked against its original (the bound of the coarsest
 * case is loose: this is a sanity check, the hashes are the test). */
static void test_codec(void **state)
{
    size_t k;
    char name[96];
    (void)state;
    g_mismatch = 0;
    for (k = 0; k < NCASES; k++) {
        const gcase *c = &g_cases[k];
        size_t size;
        uint8_t *file = case_encode(c, &size);
        uint64_t h;
        snprintf(name, sizeof name, "%s/dcv", c->name);
        golden_check(golden_codec, name, hash_file(file, size));
        snprintf(name, sizeof name, "%s/decode", c->name);
        h = hash_decode(file, size, DCTVOL_IDCT_ACCURATE);
        assert_true(h == hash_decode(file, size, DCTVOL_IDCT_ACCURATE)); /* no state leaks */
        golden_check(golden_codec, name, h);
        snprintf(name, sizeof name, "%s/decode-fast", c->name);
        golden_check(golden_codec, name, hash_decode(file, size, DCTVOL_IDCT_FAST));
        snprintf(name, sizeof name, "%s/block-stats", c->name);
        golden_check(golden_codec, name, hash_block_stats(file, size));
        snprintf(name, sizeof name, "%s/dc-preview", c->name);
        golden_check(golden_codec, name, hash_preview(file, size));
        {
            unsigned level;
            for (level = 1; level <= 3; level++) {
                snprintf(name, sizeof name, "%s/level%u", c->name, level);
                golden_check(golden_codec, name, hash_level(file, size, level));
            }
        }
        free(file);
        {
            /* the mse profile (flat steps, dead zone 51) and the largest dead zone on
             * Table I's steps: the encoder's dead-zone choices on every host */
            static const dctvol_enc_tuning tunes[2] = {{DCTVOL_STEPS_FLAT, DCTVOL_DEAD_ZONE_MSE},
                                                       {DCTVOL_STEPS_PAPER, DCTVOL_DEAD_ZONE_MAX}};
            static const char *const tnames[2] = {"mse", "dz127"};
            unsigned it;
            tvol t;
            case_volume(c, &t);
            for (it = 0; it < 2; it++) {
                assert_int_equal(t_encode_tuned(&t, c->scale, &tunes[it], NULL, 0, &file, &size), 0);
                snprintf(name, sizeof name, "%s/dcv-%s", c->name, tnames[it]);
                golden_check(golden_codec, name, hash_file(file, size));
                snprintf(name, sizeof name, "%s/decode-%s", c->name, tnames[it]);
                golden_check(golden_codec, name, hash_decode(file, size, DCTVOL_IDCT_ACCURATE));
                free(file);
            }
            tvol_free(&t);
        }
        if (k % 2 == 0) {
            /* format 1.2: the residual layer at E = 0 (the file's bytes; the decode is the
             * volume itself, checked) and at E = 3 (bytes and the exact decode) */
            static const uint32_t es[2] = {0, 3};
            unsigned ie;
            tvol t;
            case_volume(c, &t);
            for (ie = 0; ie < 2; ie++) {
                file = case_encode(c, &size);
                check_residual(c, &t, &file, &size, es[ie], "");
                free(file);
            }
            tvol_free(&t);
        }
    }
    if (g_mismatch)
        fail_msg("%u codec hashes differ from the table (DCTVOL_GOLDEN_PRINT=1 prints them)", g_mismatch);
}

/* Format 2 of every case: the same volumes, every voxel coded once. */
static void test_codec_format2(void **state)
{
    static const dctvol_enc_tuning mse = {DCTVOL_STEPS_FLAT, DCTVOL_DEAD_ZONE_MSE};
    size_t k;
    char name[96];
    (void)state;
    g_mismatch = 0;
    for (k = 0; k < NCASES; k++) {
        const gcase *c = &g_cases[k];
        size_t size;
        uint8_t *file;
        tvol t;
        case_volume(c, &t);
        t.major = 2;
        assert_int_equal(t_encode(&t, c->scale, &file, &size, NULL), 0);
        assert_int_equal(get_major(file), 2);
        snprintf(name, sizeof name, "%s/f2-dcv", c->name);
        golden_check(golden_codec, name, hash_file(file, size));
        snprintf(name, sizeof name, "%s/f2-decode", c->name);
        golden_check(golden_codec, name, hash_decode(file, size, DCTVOL_IDCT_ACCURATE));
        snprintf(name, sizeof name, "%s/f2-dc-preview", c->name);
        golden_check(golden_codec, name, hash_preview(file, size));
        snprintf(name, sizeof name, "%s/f2-level1", c->name);
        golden_check(golden_codec, name, hash_level(file, size, 1));
        snprintf(name, sizeof name, "%s/f2-level3", c->name);
        golden_check(golden_codec, name, hash_level(file, size, 3));
        if (k % 2 == 0)
            check_residual(c, &t, &file, &size, 3, "f2-");
        free(file);
        assert_int_equal(t_encode_tuned(&t, c->scale, &mse, NULL, 0, &file, &size), 0);
        snprintf(name, sizeof name, "%s/f2-dcv-mse", c->name);
        golden_check(golden_codec, name, hash_file(file, size));
        snprintf(name, sizeof name, "%s/f2-decode-mse", c->name);
        golden_check(golden_codec, name, hash_decode(file, size, DCTVOL_IDCT_ACCURATE));
        free(file);
        tvol_free(&t);
    }
    if (g_mismatch)
        fail_msg("%u format 2 hashes differ from the table (DCTVOL_GOLDEN_PRINT=1 prints them)", g_mismatch);
}

/* ---- renders ------------------------------------------------------------------- */

enum { TF_PLAIN, TF_GW_SHADE, TF_SHADE2, TF_SHINY, TF_MIP, TF_N };
static const char *const tf_names[TF_N] = {"plain", "gw-shade", "shade-2lights", "shiny", "mip"};

/* Transfer functions over [lo, hi]: every value a multiple of 1/64 of the
 * range rounded to an integer, so the floats are exact on every host. */
static void tf_make(dctvol_transfer *tf, int32_t lo, int32_t hi, int kind)
{
    int64_t F = (int64_t)hi - lo;
#define AT(n64) ((float)(lo + F * (n64) / 64))
    memset(tf, 0, sizeof *tf);
    if (kind == TF_MIP) {
        tf->mode = DCTVOL_MODE_MIP;
        tf->nalpha = 1;
        tf->alpha[0].alpha = 1;
        tf->ncolor = 1;
        tf->color[0].rgb[0] = tf->color[0].rgb[1] = tf->color[0].rgb[2] = 1;
        tf->mip_window[0] = AT(8);
        tf->mip_window[1] = AT(56);
        return;
    }
    tf->mode = DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 4;
    tf->alpha[0].value = AT(10);
    tf->alpha[0].alpha = 0;
    tf->alpha[1].value = AT(20);
    tf->alpha[1].alpha = 0.0625f;
    tf->alpha[2].value = AT(40);
    tf->alpha[2].alpha = 0.25f;
    tf->alpha[3].value = AT(60);
    tf->alpha[3].alpha = 0.5f;
    tf->ncolor = 3;
    tf->color[0].value = AT(8);
    tf->color[0].rgb[0] = 0.25f;
    tf->color[0].rgb[1] = 0.5f;
    tf->color[0].rgb[2] = 1;
    tf->color[1].value = AT(32);
    tf->color[1].rgb[0] = 1;
    tf->color[1].rgb[1] = 0.5f;
    tf->color[1].rgb[2] = 0.25f;
    tf->color[2].value = AT(63);
    tf->color[2].rgb[0] = 1;
    tf->color[2].rgb[1] = 1;
    tf->color[2].rgb[2] = 0.875f;
#undef AT
    if (kind == TF_PLAIN)
        return;
    tf->shading = 1;
    tf->ambient = 0.25f;
    tf->diffuse = 0.75f;
    tf->specular = 0.25f;
    tf->shininess = 16;
    if (kind == TF_GW_SHADE) {
        tf->gradient_weight = 1;
        tf->gradient_full = 0; /* default (vmax - vmin) / 8 */
    }
    if (kind == TF_SHADE2) {
        tf->nlights = 2;
        tf->light[0][0] = 0.5f;
        tf->light[0][1] = 0.5f;
        tf->light[0][2] = 1;
        tf->light[1][0] = -1;
        tf->light[1][1] = 0;
        tf->light[1][2] = 0.25f;
    }
    if (kind == TF_SHINY) {
        tf->shininess = 50; /* beyond the power table (shininess > 32) */
        tf->specular = 0.5f;
        tf->gradient_weight = 1;
        tf->gradient_full = (float)(F / 16 + 1);
    }
}

enum { CAM_A, CAM_B, CAM_AXIS, CAM_MATRIX, CAM_N };
static const char *const cam_names[CAM_N] = {"az30el20", "az200el-40r15z1.25", "axis", "matrix"};

static void cam_make(dctvol_camera *cam, int kind)
{
    memset(cam, 0, sizeof *cam);
    cam->width = 40;
    cam->height = 32;
    cam->zoom = 1;
    cam->step = 0.5f;
    switch (kind) {
    case CAM_A:
        cam->azimuth = 30;
        cam->elevation = 20;
        break;
    case CAM_B:
        cam->azimuth = 200;
        cam->elevation = -40;
        cam->roll = 15;
        cam->zoom = 1.25f;
        cam->pan[0] = 2.5f;
        cam->pan[1] = -1.5f;
        cam->step = 0.75f;
        break;
    case CAM_AXIS:
        cam->azimuth = 90;
        cam->width = 33;
        cam->height = 29;
        break;
    default: {
        /* rows: image right, image up, view direction; exact in float:
         * a rotation by the 3-4-5 triangle's angle about z, then about x */
        static const float m[9] = {0.8f, 0.6f, 0, -0.36f, 0.48f, 0.8f, 0.48f, -0.64f, 0.6f};
        cam->use_matrix = 1;
        memcpy(cam->matrix, m, sizeof m);
        cam->step = 0.625f;
        break;
    }
    }
}

/* Render a frame into tiles of tw x th pixels (0: one tile), the
 * accumulation of every tile kept at its place in acc (whole image) and the
 * finished RGBA in rgba8; returns the hash of both. */
static uint64_t render_hash(const uint8_t *file, size_t size, const dctvol_camera *cam,
                            const dctvol_transfer *tf, const dctvol_render_opts *o, uint32_t tw,
                            uint32_t th, uint8_t *rgba8_out)
{
    dctvol_mem_reader m;
    dctvol_info info;
    uint32_t W = cam->width, H = cam->height, x0, y0, x, y;
    uint16_t *acc = (uint16_t *)calloc((size_t)W * H * 4, sizeof(uint16_t));
    uint8_t *rgba8 = (uint8_t *)calloc((size_t)W * H * 4, 1);
    uint64_t h = FNV_OFFSET;
    size_t i;
    assert_non_null(acc);
    assert_non_null(rgba8);
    open_dec(file, size, &m, &info);
    assert_int_equal(dctvol_render_init(&g_r, &info, cam, tf, o), 0);
    if (!tw)
        tw = W;
    if (!th)
        th = H;
    for (y0 = 0; y0 < H; y0 += th)
        for (x0 = 0; x0 < W; x0 += tw) {
            dctvol_tile t;
            memset(&t, 0, sizeof t);
            t.x0 = x0;
            t.y0 = y0;
            t.width = W - x0 < tw ? W - x0 : tw;
            t.height = H - y0 < th ? H - y0 : th;
            t.stride = W; /* the tile in place in the whole-image buffer */
            t.rgba = acc + ((size_t)y0 * W + x0) * 4;
            assert_int_equal(dctvol_tile_clear(&t), 0);
            assert_int_equal(dctvol_render(&g_r, &g_dec, &t), 0);
            assert_int_equal(dctvol_render_finish(&g_r, &t, rgba8 + ((size_t)y0 * W + x0) * 4, (size_t)W * 4), 0);
        }
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            for (i = 0; i < 4; i++)
                h = fnv_u16(h, acc[((size_t)y * W + x) * 4 + i]);
    h = fnv_bytes(h, rgba8, (size_t)W * H * 4);
    if (rgba8_out)
        memcpy(rgba8_out, rgba8, (size_t)W * H * 4);
    free(acc);
    free(rgba8);
    return h;
}

/* The fixed path without jitter and with termination 0.95, the defaults
 * before issue 11 (these hashes date from then); the cases with /jitter in
 * their names have jitter on and today's default termination (0.98). */
static void opts_fixed(dctvol_render_opts *o)
{
    memset(o, 0, sizeof *o);
    o->path = DCTVOL_PATH_FIXED;
    o->jitter = DCTVOL_JITTER_OFF;
    o->termination = 0.95f;
}

static void test_render_fixed(void **state)
{
    size_t k;
    char name[128];
    (void)state;
    g_mismatch = 0;
    for (k = 0; k < NCASES; k++) {
        const gcase *c = &g_cases[k];
        size_t size;
        uint8_t *file;
        dctvol_mem_reader m;
        dctvol_info info;
        dctvol_render_opts o;
        dctvol_camera cam;
        dctvol_transfer tf;
        int ci, ti;
        if (!c->render)
            continue;
        file = case_encode(c, &size);
        open_dec(file, size, &m, &info);
        /* every camera with the shaded TF, every TF with the first camera */
        for (ci = 0; ci < CAM_N; ci++) {
            opts_fixed(&o);
            cam_make(&cam, ci);
            tf_make(&tf, info.vmin, info.vmax, TF_GW_SHADE);
            snprintf(name, sizeof name, "%s/fixed/%s/%s", c->name, cam_names[ci], tf_names[TF_GW_SHADE]);
            golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        }
        for (ti = 0; ti < TF_N; ti++) {
            if (ti == TF_GW_SHADE)
                continue;
            opts_fixed(&o);
            cam_make(&cam, ti == TF_MIP ? CAM_B : CAM_A);
            tf_make(&tf, info.vmin, info.vmax, ti);
            snprintf(name, sizeof name, "%s/fixed/%s/%s", c->name, cam_names[ti == TF_MIP ? CAM_B : CAM_A],
                     tf_names[ti]);
            golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        }
        /* DC approximation; no skipping with early termination off; tiles */
        opts_fixed(&o);
        o.dc_approx = 1;
        o.dc_n = c->noise ? 511 : 60; /* noise leaves no block with few coefficients */
        o.dc_sd = (float)((info.vmax - info.vmin) / 16);
        cam_make(&cam, CAM_A);
        tf_make(&tf, info.vmin, info.vmax, TF_SHADE2);
        snprintf(name, sizeof name, "%s/fixed/%s/%s/dc-approx", c->name, cam_names[CAM_A], tf_names[TF_SHADE2]);
        golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        {
            dctvol_render_stats st;
            assert_int_equal(dctvol_render_get_stats(&g_r, &st), 0);
            assert_true(st.blocks_dc > 0); /* the approximation did something */
        }
        /* levels of detail: each level with the shaded TF, MIP at level 2 */
        {
            unsigned lv;
            for (lv = 1; lv <= 3; lv++) {
                opts_fixed(&o);
                o.lod = lv;
                cam_make(&cam, CAM_A);
                tf_make(&tf, info.vmin, info.vmax, TF_GW_SHADE);
                snprintf(name, sizeof name, "%s/fixed/%s/%s/lod%u", c->name, cam_names[CAM_A], tf_names[TF_GW_SHADE],
                         lv);
                golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
            }
            opts_fixed(&o);
            o.lod = 2;
            cam_make(&cam, CAM_B);
            tf_make(&tf, info.vmin, info.vmax, TF_MIP);
            snprintf(name, sizeof name, "%s/fixed/%s/%s/lod2", c->name, cam_names[CAM_B], tf_names[TF_MIP]);
            golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        }
        opts_fixed(&o);
        o.no_skip = 1;
        o.termination = 1;
        cam_make(&cam, CAM_MATRIX);
        tf_make(&tf, info.vmin, info.vmax, TF_PLAIN);
        snprintf(name, sizeof name, "%s/fixed/%s/%s/no-skip-no-term", c->name, cam_names[CAM_MATRIX],
                 tf_names[TF_PLAIN]);
        golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        {
            /* a tiled frame: the same picture as the whole one (RENDER.md) */
            uint64_t whole, tiled;
            opts_fixed(&o);
            cam_make(&cam, CAM_B);
            tf_make(&tf, info.vmin, info.vmax, TF_SHINY);
            whole = render_hash(file, size, &cam, &tf, &o, 0, 0, NULL);
            tiled = render_hash(file, size, &cam, &tf, &o, 13, 9, NULL);
            assert_true(whole == tiled);
            snprintf(name, sizeof name, "%s/fixed/%s/%s/tiles-13x9", c->name, cam_names[CAM_B], tf_names[TF_SHINY]);
            golden_check(golden_render, name, tiled);
        }
        /* the default ray starts (jitter on); two-sided lighting with the
         * second light behind the volume */
        opts_fixed(&o);
        o.jitter = DCTVOL_JITTER_ON;
        o.termination = 0;
        cam_make(&cam, CAM_A);
        tf_make(&tf, info.vmin, info.vmax, TF_GW_SHADE);
        snprintf(name, sizeof name, "%s/fixed/%s/%s/jitter", c->name, cam_names[CAM_A], tf_names[TF_GW_SHADE]);
        golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        cam_make(&cam, CAM_B);
        tf_make(&tf, info.vmin, info.vmax, TF_SHADE2);
        tf.light[1][2] = -1;
        tf.two_sided = 1;
        snprintf(name, sizeof name, "%s/fixed/%s/%s/two-sided/jitter", c->name, cam_names[CAM_B],
                 tf_names[TF_SHADE2]);
        golden_check(golden_render, name, render_hash(file, size, &cam, &tf, &o, 0, 0, NULL));
        free(file);
    }
    if (g_mismatch)
        fail_msg("%u fixed-render hashes differ from the table (DCTVOL_GOLDEN_PRINT=1 prints them)", g_mismatch);
}

/* The float path is not hashed: its pictures are checked against the fixed
 * path's with a tolerance (the two paths agree within a few levels). */
static void test_render_float_close(void **state)
{
    const gcase *c = &g_cases[1];
    size_t size, i, n, far = 0;
    uint8_t *file = case_encode(c, &size);
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_render_opts o;
    dctvol_camera cam;
    dctvol_transfer tf;
    uint8_t *a, *b;
    int maxd = 0;
    (void)state;
    open_dec(file, size, &m, &info);
    cam_make(&cam, CAM_A);
    tf_make(&tf, info.vmin, info.vmax, TF_GW_SHADE);
    n = (size_t)cam.width * cam.height * 4;
    a = (uint8_t *)malloc(n);
    b = (uint8_t *)malloc(n);
    assert_non_null(a);
    assert_non_null(b);
    opts_fixed(&o);
    (void)render_hash(file, size, &cam, &tf, &o, 0, 0, a);
    o.path = DCTVOL_PATH_FLOAT;
    (void)render_hash(file, size, &cam, &tf, &o, 0, 0, b);
    for (i = 0; i < n; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > maxd)
            maxd = d;
        if (d > 2)
            far++;
    }
    print_message("float vs fixed path: max difference %d of 255, %lu of %lu channels differ by more than 2\n",
                  maxd, (unsigned long)far, (unsigned long)n);
    assert_true(maxd <= 8);
    assert_true(far * 100 <= n);
    free(a);
    free(b);
    free(file);
}

/* The hash against the published FNV-1a 64 test vectors, and the byte
 * order of the integer feeds. */
static void test_fnv(void **state)
{
    static const uint8_t le[4] = {0x78, 0x56, 0x34, 0x12};
    (void)state;
    assert_true(fnv_bytes(FNV_OFFSET, (const uint8_t *)"", 0) == 0xcbf29ce484222325ull);
    assert_true(fnv_bytes(FNV_OFFSET, (const uint8_t *)"a", 1) == 0xaf63dc4c8601ec8cull);
    assert_true(fnv_bytes(FNV_OFFSET, (const uint8_t *)"foobar", 6) == 0x85944171f73967e8ull);
    assert_true(fnv_u32(FNV_OFFSET, 0x12345678u) == fnv_bytes(FNV_OFFSET, le, 4));
    assert_true(fnv_u16(FNV_OFFSET, 0x5678u) == fnv_bytes(FNV_OFFSET, le, 2));
    assert_true(fnv_i32(FNV_OFFSET, -1) == fnv_u32(FNV_OFFSET, 0xffffffffu));
}

int main(void)
{
    const char *e = getenv("DCTVOL_GOLDEN_PRINT");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fnv),
        cmocka_unit_test(test_codec),
        cmocka_unit_test(test_codec_format2),
        cmocka_unit_test(test_render_fixed),
        cmocka_unit_test(test_render_float_close),
    };
    g_print = e && e[0] == '1';
    if (g_print) {
        /* both tables, each block ready to replace the one above */
        printf("/* %s: begin */\nstatic const golden %s[] = {\n", "golden_codec", "golden_codec");
        test_codec(NULL);
        test_codec_format2(NULL);
        printf("    {NULL, 0}\n};\n/* %s: end */\n\n", "golden_codec");
        printf("/* %s: begin */\nstatic const golden %s[] = {\n", "golden_render", "golden_render");
        test_render_fixed(NULL);
        printf("    {NULL, 0}\n};\n/* %s: end */\n", "golden_render");
        return 0;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
