/*
 * fuzz_common.h - shared pieces of the fuzz harnesses in fuzz/.
 *
 * Each harness is one fuzz/fuzz_NAME.c defining LLVMFuzzerTestOneInput. The
 * same file links with libFuzzer (make fuzz), with AFL++'s libFuzzer-
 * compatible driver (make fuzz-afl) and with fuzz/replay.c, a plain main()
 * that replays fuzz/regress/NAME/ under the normal build (make test).
 *
 * What is here:
 *  - a positional read callback over memory, bounds-checked, that can fail
 *    on a chosen call (I/O error injection) and poisons the caller's buffer
 *    when it fails;
 *  - caps that keep one execution short: a harness looks at the header's
 *    dimensions BEFORE opening and skips files with more macro-blocks than
 *    it is willing to decode (the library itself must refuse absurd sizes:
 *    it checks every size against the source length; the caps only keep
 *    the executions per second high);
 *  - fuzz_fix_crcs: a copy of a .dcv with every CRC (header, tables, index
 *    entries, segments) recomputed, so that the mutations reach the parsers
 *    behind the checksums; the harnesses run the input as it is AND the fixed
 *    copy (when it differs);
 *  - FUZZ_CHECK: an invariant of the library's documented contract; a
 *    violation aborts (the fuzzer then keeps the input as a crash).
 *
 * The harnesses never allocate memory sized by the input: every buffer is
 * static and of fixed size; inputs larger than FUZZ_MAX_INPUT are ignored.
 */
#ifndef DCTVOL_FUZZ_COMMON_H
#define DCTVOL_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol.h"

/* The libFuzzer entry point (a prototype for -Wmissing-prototypes). */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* ---- caps -------------------------------------------------------------------- */

#define FUZZ_MAX_INPUT (1u << 20)     /* larger inputs are ignored */
#define FUZZ_MAX_VOXELS (4u << 20)    /* dctvol_limits.max_voxels given to the decoder */
#define FUZZ_OPEN_MAX_MB 4096u        /* index entries fuzz_open walks */
#define FUZZ_DECODE_MAX_MB 27u        /* macro-blocks fuzz_decode / fuzz_preview decode ... */
#define FUZZ_DECODE_MAX_WORK 65536u   /* ... and voxels fuzz_decode decodes (2 full ones: 33^3) */
#define FUZZ_PREVIEW_MAX_WORK 131072u /* ... fuzz_preview (statistics only, no IDCT) */
#define FUZZ_RENDER_MAX_MB 8u         /* macro-blocks fuzz_render renders ... */
#define FUZZ_RENDER_MAX_WORK 65536u   /* ... and voxels it decodes per frame */

/* ---- invariants ---------------------------------------------------------------- */

#define FUZZ_CHECK(cond)                                                                   \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #cond);   \
            abort();                                                                       \
        }                                                                                  \
    } while (0)

/* ---- little-endian fields (docs/FORMAT.md: all integers little-endian) ------------ */

static inline uint32_t fuzz_rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline uint64_t fuzz_rd64(const uint8_t *p)
{
    return (uint64_t)fuzz_rd32(p) | ((uint64_t)fuzz_rd32(p + 4) << 32);
}

static inline void fuzz_wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* ---- memory source ----------------------------------------------------------------- */

typedef struct fuzz_mem {
    const uint8_t *data;
    size_t size;
    unsigned long calls;    /* read calls so far */
    unsigned long fail_at;  /* 1-based call that fails; 0 = never */
    int fail_code;          /* what it returns: DCTVOL_E_IO or DCTVOL_E_EOF */
} fuzz_mem;

/* dctvol_read_fn: 0 when all len bytes at offset exist, DCTVOL_E_EOF past the
 * end (no overflow in the check), the injected error on call fail_at. On any
 * failure dst is filled with a pattern so that a caller that used it anyway
 * would decode garbage deterministically. */
static inline int fuzz_mem_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    fuzz_mem *m = (fuzz_mem *)ctx;
    int r = 0;
    FUZZ_CHECK(m != NULL);
    FUZZ_CHECK(dst != NULL || len == 0);
    m->calls++;
    if (m->fail_at != 0 && m->calls == m->fail_at)
        r = m->fail_code;
    else if (offset > m->size || len > m->size - (size_t)offset)
        r = DCTVOL_E_EOF;
    if (r != 0) {
        if (len > 0)
            memset(dst, 0xA5, len);
        return r;
    }
    if (len > 0)
        memcpy(dst, m->data + (size_t)offset, len);
    return 0;
}

/* A source over m; size_known 0 gives src.size = 0 (length not told). */
static inline void fuzz_source(dctvol_source *src, fuzz_mem *m, const uint8_t *data, size_t size,
                               int size_known)
{
    m->data = data;
    m->size = size;
    m->calls = 0;
    m->fail_at = 0;
    m->fail_code = DCTVOL_E_IO;
    src->ctx = m;
    src->read = fuzz_mem_read;
    src->size = size_known ? (uint64_t)size : 0;
}

/* ---- header peek, before the library sees the file --------------------------------- */

static const uint8_t fuzz_dcv_magic[8] = {0x89, 'D', 'C', 'V', 0x0D, 0x0A, 0x1A, 0x0A};

/* Macro-blocks the header's dimensions imply (what the decoder would use),
 * or 0 when the bytes do not start like a .dcv header; *work (may be NULL)
 * gets the voxels that decoding all of them produces (their sizes, 8..32
 * per axis, multiplied). */
static inline uint64_t fuzz_header_mbs(const uint8_t *d, size_t size, uint64_t *work)
{
    uint64_t n = 1, w = 1;
    unsigned a;
    if (work)
        *work = 0;
    if (size < 256 || memcmp(d, fuzz_dcv_magic, 8) != 0)
        return 0;
    for (a = 0; a < 3; a++) {
        uint32_t L = fuzz_rd32(d + 16 + 4 * a), m;
        if (L < 1 || L > DCTVOL_MAX_DIM)
            return 0; /* the library refuses it: cheap, let it */
        /* the partition of the header's major (2: no overlap; else format 1's) */
        m = dctvol_part_count(L, d[8] == 2 && d[9] == 0 ? 0 : DCTVOL_MB_OVERLAP);
        n *= m;
        w *= (uint64_t)DCTVOL_MB * (m - 1) + dctvol_part_size(L, m - 1, d[8] == 2 && d[9] == 0 ? 0 : DCTVOL_MB_OVERLAP);
    }
    if (work)
        *work = w;
    return n;
}

/* 1 when the header declares more than max_mb macro-blocks, or more than
 * max_work voxels of them: skip the input. */
static inline int fuzz_too_big(const uint8_t *d, size_t size, uint64_t max_mb, uint64_t max_work)
{
    uint64_t work;
    return fuzz_header_mbs(d, size, &work) > max_mb || work > max_work;
}

/* Offset of index entry k after the layout of docs/FORMAT.md, from the
 * table sizes the header gives (UINT64_MAX when they are absurd). */
static inline uint64_t fuzz_entry_offset(const uint8_t *d, size_t size, uint64_t k)
{
    uint32_t dct, act;
    if (size < 256)
        return UINT64_MAX;
    dct = fuzz_rd32(d + 200);
    act = fuzz_rd32(d + 204);
    if (dct > 4096 || act > 4096)
        return UINT64_MAX;
    return 256u + (uint64_t)dct + act + 4u + 48u * k;
}

/* 1 when index entry k differs between a and b (both size bytes), or
 * does not lie in them: a macro-block whose checksums fuzz_fix_crcs changed. */
static inline int fuzz_entry_differs(const uint8_t *a, const uint8_t *b, size_t size, uint64_t k)
{
    uint64_t e = fuzz_entry_offset(a, size, k);
    if (e == UINT64_MAX || e > size || size - e < 48)
        return 1;
    return memcmp(a + e, b + e, 48) != 0;
}

/* ---- CRC fix-up -------------------------------------------------------------------- */

/*
 * Copy in[0..size) to out (capacity cap >= size) and recompute, after the
 * layout of docs/FORMAT.md, the header CRC (bytes 252..255), the tables CRC
 * (after the two tables whose sizes the header gives), and for each index
 * entry that lies in the data, the DC and AC segment CRCs (when the segment
 * the entry points to lies in the data) and the entry CRC. Fields are taken
 * as they are, valid or not. Returns 1 when the copy differs from the input,
 * 0 otherwise (no .dcv magic, or every CRC already right).
 */
static inline int fuzz_fix_crcs(const uint8_t *in, size_t size, uint8_t *out, size_t cap)
{
    uint64_t nmb, k, h;
    if (size > cap || size < 256 || memcmp(in, fuzz_dcv_magic, 8) != 0)
        return 0;
    memcpy(out, in, size);
    fuzz_wr32(out + 252, dctvol_crc32(0, out, 252));
    h = fuzz_entry_offset(out, size, 0); /* index offset H */
    if (h == UINT64_MAX)
        return memcmp(in, out, size) != 0;
    if (h <= size)
        fuzz_wr32(out + h - 4, dctvol_crc32(0, out + 256, (size_t)(h - 260)));
    nmb = fuzz_header_mbs(out, size, NULL);
    for (k = 0; k < nmb && h + 48 * (k + 1) <= size; k++) {
        uint8_t *e = out + h + 48 * k;
        uint64_t dco = fuzz_rd64(e), aco = fuzz_rd64(e + 8);
        uint32_t dcs = fuzz_rd32(e + 16), acs = fuzz_rd32(e + 20);
        if (dco <= size && dcs <= size - dco)
            fuzz_wr32(e + 24, dctvol_crc32(0, out + dco, dcs));
        if (aco <= size && acs <= size - aco)
            fuzz_wr32(e + 28, dctvol_crc32(0, out + aco, acs));
        fuzz_wr32(e + 44, dctvol_crc32(0, e, 44));
    }
    return memcmp(in, out, size) != 0;
}

/* ---- small helpers ------------------------------------------------------------------ */

/* Every error code the library may return has a name. */
static inline void fuzz_check_error(int err)
{
    const char *s = dctvol_strerror(err);
    FUZZ_CHECK(s != NULL);
    FUZZ_CHECK(err <= 0 && err >= DCTVOL_E_LAST);
}

/* Bytes of one voxel of a storage type. */
static inline size_t fuzz_type_bytes(unsigned type)
{
    return type == DCTVOL_U8 ? 1u : 2u;
}

/* Voxel (x, y, z) of a decoded macro-block buffer (dctvol_decode_mb layout). */
static inline int32_t fuzz_mb_voxel(const void *buf, unsigned type, unsigned x, unsigned y, unsigned z)
{
    size_t i = ((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + x;
    if (type == DCTVOL_U8)
        return ((const uint8_t *)buf)[i];
    if (type == DCTVOL_U16)
        return ((const uint16_t *)buf)[i];
    return ((const int16_t *)buf)[i];
}

#endif /* DCTVOL_FUZZ_COMMON_H */
