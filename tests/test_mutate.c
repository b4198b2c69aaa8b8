/*
 * test_mutate.c - exhaustive small mutations of valid files, and the limits
 * of every field a hostile file can set.
 *
 * Mutations: for a small valid file of each voxel type (u8, u16/12, i16/16
 * phantoms of 40x16x8, 8x40x12 and 8x8x40: 1.7 to 3.3 KB, 2 macro-blocks
 * each, split along x, y and z respectively):
 *  - truncation at every byte offset L, three ways: the source's size is L
 *    (open must say DCTVOL_E_EOF); the size is unknown; the size claims the
 *    whole file but the bytes end at L (a file that shrank). In the last two
 *    open fails with DCTVOL_E_EOF exactly when the header and tables are cut,
 *    and then every macro-block whose index entry and segments lie before L
 *    decodes to the reference voxels, every other one gives DCTVOL_E_EOF
 *    naming itself, and the DC preview fails exactly when the DC section is
 *    cut;
 *  - every single-bit flip of the whole file. docs/FORMAT.md covers every
 *    byte with a checksum (header, tables, each index entry, each segment;
 *    the file has no padding and no field outside them), so every flip must
 *    be caught, with the code of the part it hit: magic DCTVOL_E_MAGIC, major
 *    version DCTVOL_E_VERSION, the rest of the header and the tables
 *    DCTVOL_E_HEADER_CRC at open; an index entry DCTVOL_E_INDEX_CRC, a DC or
 *    AC segment DCTVOL_E_CRC, for that macro-block only (dctvol_decoder_error_mb
 *    names it; the other macro-blocks decode to the reference voxels; the
 *    DC preview fails for index entries and DC segments, and is unchanged
 *    by a flip in an AC segment). The informative fields (scale, minor
 *    version) are under the header checksum too, so no flip may succeed.
 * The copies are heap buffers of exactly the mutated size, so that an
 * over-read shows under ASan. DCTVOL_MUTATE_STRIDE=n in the environment
 * tries every n-th offset and bit only (for slow sanitizer builds);
 * the default is exhaustive. Prints, per type,
 * "truncations: N tried, N passed; bit flips: N tried, N passed".
 *
 * Limits: header fields that would overflow a size, an offset or a loop
 * (dimensions 0, 2^24 + 1 and 2^32 - 1 on each axis, products of 2^72
 * voxels and of more than 2^31 - 1 macro-blocks, a consistent layout of 2^30
 * macro-blocks in a 3 KB file, section sizes and offsets past their bounds
 * or the file, overflowing sums), index entries pointing before their
 * section, into the index or across the end, Huffman tables that are empty,
 * overfull, unsorted, duplicated, too long or hold forbidden symbols (DC and
 * AC sizes above 24, size-0 AC symbols other than EOB and ZRL), and, in files
 * built here symbol by symbol, runs past the end of a block, more and fewer
 * EOBs than blocks, unused codes of incomplete tables, coefficients at and
 * past the bounds of docs/FORMAT.md section 6, quantization steps at and past
 * 2^25. Each is rejected with its specific code, checksums mended so that
 * the checks themselves are reached. What the decoder accepts by design is
 * pinned down too: overlapping index entries (each entry is checked on its
 * own) and padding bits that are not zero. And a failed or short read of an
 * AC segment is reported as such even when the zero bits the bit reader
 * supplies after it decode to an error of their own (it was not, before
 * issue 4: a file cut in an AC segment said DCTVOL_E_OVERRUN).
 * tests/test_badinput.c has further cases (one axis each, other fields);
 * docs/LIMITS.md lists them all.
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
#include "util.h"

#define MBBYTES ((size_t)DCTVOL_MB_VOXELS * 2)
#define MAXMB 4

static dctvol_decoder dec;
static uint8_t mbbuf[MBBYTES];
static dctvol_block_stats stbuf[DCTVOL_MB_BLOCKS];

static unsigned g_bad;

#define CHECK(ok, cond, ...)                \
    do {                                    \
        if (!(cond)) {                      \
            (ok) = 0;                       \
            if (g_bad++ < 25)               \
                print_message(__VA_ARGS__); \
        }                                   \
    } while (0)

/* ---- little-endian fields -------------------------------------------------- */

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void wr16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static void wr64(uint8_t *p, uint64_t v)
{
    wr32(p, (uint32_t)v);
    wr32(p + 4, (uint32_t)(v >> 32));
}

/* ---- the small files ------------------------------------------------------ */

typedef struct mfile {
    char name[40];
    uint8_t *file;
    size_t size;
    dctvol_info info;
    dctvol_mb_info mi[MAXMB];
    uint8_t *ref_mb;   /* decoded over a 0x5A fill */
    int32_t *ref_prev;
    size_t prev_n;
    uint64_t end[MAXMB]; /* last byte + 1 of the entry and both segments */
} mfile;

static mfile mf[3];

static void mfile_make(mfile *m, unsigned type, unsigned bits, uint32_t X, uint32_t Y, uint32_t Z)
{
    dctvol_source src;
    dctvol_mem_reader mem;
    tvol t;
    uint32_t k;
    snprintf(m->name, sizeof m->name, "%s/%u %ux%ux%u", type == DCTVOL_U8 ? "u8" : type == DCTVOL_U16 ? "u16" : "i16",
             bits, X, Y, Z);
    tvol_make(&t, VOL_PHANTOM, X, Y, Z, type, bits, 0);
    assert_int_equal(t_encode(&t, 1.0, &m->file, &m->size, NULL), 0);
    tvol_free(&t);
    dctvol_source_memory(&src, &mem, m->file, m->size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&dec, &m->info), 0);
    assert_true(m->info.mb_total >= 2 && m->info.mb_total <= MAXMB);
    assert_true(m->size >= 1024 && m->size <= 8192);
    m->ref_mb = (uint8_t *)malloc(m->info.mb_total * MBBYTES);
    for (k = 0; k < m->info.mb_total; k++) {
        dctvol_mb_info *mi = &m->mi[k];
        uint64_t e;
        assert_int_equal(dctvol_mb_info_get(&dec, k, mi), 0);
        memset(m->ref_mb + k * MBBYTES, 0x5A, MBBYTES);
        assert_int_equal(dctvol_decode_mb(&dec, k, m->ref_mb + k * MBBYTES, MBBYTES), 0);
        e = m->info.index_offset + 48u * (k + 1);
        if (mi->dc_offset + mi->dc_size > e)
            e = mi->dc_offset + mi->dc_size;
        if (mi->ac_offset + mi->ac_size > e)
            e = mi->ac_offset + mi->ac_size;
        m->end[k] = e;
    }
    m->prev_n = (size_t)((X + 7) / 8) * ((Y + 7) / 8) * ((Z + 7) / 8);
    m->ref_prev = (int32_t *)malloc(m->prev_n * sizeof *m->ref_prev);
    assert_int_equal(dctvol_decode_dc_preview(&dec, m->ref_prev, m->prev_n), 0);
}

static int setup(void **state)
{
    (void)state;
    g_bad = 0;
    mfile_make(&mf[0], DCTVOL_U8, 8, 40, 16, 8);
    mfile_make(&mf[1], DCTVOL_U16, 12, 8, 40, 12);
    mfile_make(&mf[2], DCTVOL_I16, 16, 8, 8, 40);
    return 0;
}

static int teardown(void **state)
{
    unsigned k;
    (void)state;
    g_bad = 0;
    for (k = 0; k < 3; k++) {
        free(mf[k].file);
        free(mf[k].ref_mb);
        free(mf[k].ref_prev);
    }
    return 0;
}

static unsigned stride_from_env(void)
{
    const char *s = getenv("DCTVOL_MUTATE_STRIDE");
    long v = s ? strtol(s, NULL, 10) : 1;
    return v >= 1 && v <= 1000000 ? (unsigned)v : 1u;
}

/* Open data[0..have) with the source claiming 'declared' bytes (0: unknown). */
static int open_mem(const uint8_t *data, size_t have, uint64_t declared, dctvol_mem_reader *mem)
{
    dctvol_source src;
    dctvol_source_memory(&src, mem, data, have);
    src.size = declared;
    return dctvol_decoder_open(&dec, &src, NULL);
}

/* Decode macro-block k: 0 and the reference voxels, or the error. */
static int decode_cmp(const mfile *m, uint32_t k, int *same)
{
    int r;
    memset(mbbuf, 0x5A, sizeof mbbuf);
    r = dctvol_decode_mb(&dec, k, mbbuf, sizeof mbbuf);
    *same = !r && memcmp(mbbuf, m->ref_mb + k * MBBYTES, MBBYTES) == 0;
    return r;
}

static int preview_cmp(const mfile *m, int32_t *buf, int *same)
{
    int r;
    memset(buf, 0x5A, m->prev_n * sizeof *buf);
    r = dctvol_decode_dc_preview(&dec, buf, m->prev_n);
    *same = !r && memcmp(buf, m->ref_prev, m->prev_n * sizeof *buf) == 0;
    return r;
}

/* ---- truncation ---------------------------------------------------------------- */

static void truncations(const mfile *m, unsigned stride, unsigned *tried, unsigned *passed)
{
    int32_t *pv = (int32_t *)malloc(m->prev_n * sizeof *pv);
    size_t L;
    for (L = 0; L < m->size; L += stride) {
        uint8_t *c = (uint8_t *)malloc(L ? L : 1);
        dctvol_mem_reader mem;
        int way, ok = 1;
        memcpy(c, m->file, L);
        /* the size is known: open sees it */
        {
            int r = open_mem(c, L, L, &mem);
            CHECK(ok, r == DCTVOL_E_EOF, "%s cut at %zu, size known: open %s\n", m->name, L, dctvol_strerror(r));
            CHECK(ok, dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf) == DCTVOL_E_STATE,
                  "%s cut at %zu: decoder usable after a failed open\n", m->name, L);
        }
        /* unknown size, or a size that claims the whole file */
        for (way = 0; way < 2; way++) {
            int r = open_mem(c, L, way ? m->size : 0, &mem), same;
            uint32_t k;
            if (L < m->info.index_offset) {
                CHECK(ok, r == DCTVOL_E_EOF, "%s cut at %zu (%s): open %s\n", m->name, L,
                      way ? "size claimed" : "size unknown", dctvol_strerror(r));
                continue;
            }
            CHECK(ok, r == 0, "%s cut at %zu (%s): open %s\n", m->name, L, way ? "size claimed" : "size unknown",
                  dctvol_strerror(r));
            if (r)
                continue;
            for (k = 0; k < m->info.mb_total; k++) {
                dctvol_mb_info mi;
                int want = m->end[k] > L ? DCTVOL_E_EOF : 0;
                int wi = m->info.index_offset + 48u * (k + 1) > L ? DCTVOL_E_EOF : 0;
                r = dctvol_mb_info_get(&dec, k, &mi);
                CHECK(ok, r == wi, "%s cut at %zu: mb_info %u: %s\n", m->name, L, k, dctvol_strerror(r));
                r = decode_cmp(m, k, &same);
                CHECK(ok, r == want && (r || same), "%s cut at %zu: macro-block %u: %s, want %s%s\n", m->name, L, k,
                      dctvol_strerror(r), dctvol_strerror(want), r || same ? "" : ", voxels differ");
                if (want)
                    CHECK(ok, dctvol_decoder_error_mb(&dec) == k, "%s cut at %zu: error_mb %u, want %u\n", m->name,
                          L, (unsigned)dctvol_decoder_error_mb(&dec), k);
                r = dctvol_mb_block_stats(&dec, k, stbuf, DCTVOL_MB_BLOCKS);
                CHECK(ok, r == want, "%s cut at %zu: block stats %u: %s\n", m->name, L, k, dctvol_strerror(r));
            }
            r = preview_cmp(m, pv, &same);
            {
                int want = L < m->info.ac_offset ? DCTVOL_E_EOF : 0;
                CHECK(ok, r == want && (r || same), "%s cut at %zu: preview %s, want %s\n", m->name, L,
                      dctvol_strerror(r), dctvol_strerror(want));
                if (want)
                    CHECK(ok, dctvol_decoder_error_mb(&dec) < m->info.mb_total, "%s cut at %zu: preview error_mb %u\n",
                          m->name, L, (unsigned)dctvol_decoder_error_mb(&dec));
            }
        }
        free(c);
        (*tried)++;
        *passed += (unsigned)ok;
    }
    free(pv);
}

/* ---- bit flips ------------------------------------------------------------------ */

enum { P_MAGIC, P_MAJOR, P_HEADER, P_ENTRY, P_DC, P_AC, P_NONE };

/* The part of the file byte off belongs to, and its macro-block. */
static int part_of(const mfile *m, uint64_t off, uint32_t *mb)
{
    uint32_t k;
    *mb = UINT32_MAX;
    if (off < 8)
        return P_MAGIC;
    if (off < 10)
        return P_MAJOR;
    if (off < m->info.index_offset)
        return P_HEADER; /* the rest of the header, the tables, their CRC */
    if (off < m->info.dc_offset) {
        *mb = (uint32_t)((off - m->info.index_offset) / 48);
        return P_ENTRY;
    }
    for (k = 0; k < m->info.mb_total; k++) {
        *mb = k;
        if (off >= m->mi[k].dc_offset && off < m->mi[k].dc_offset + m->mi[k].dc_size)
            return P_DC;
        if (off >= m->mi[k].ac_offset && off < m->mi[k].ac_offset + m->mi[k].ac_size)
            return P_AC;
    }
    *mb = UINT32_MAX;
    return P_NONE;
}

static void bit_flips(const mfile *m, unsigned stride, unsigned *tried, unsigned *passed, unsigned count[P_NONE + 1])
{
    uint8_t *c = (uint8_t *)malloc(m->size);
    int32_t *pv = (int32_t *)malloc(m->prev_n * sizeof *pv);
    uint64_t bit;
    memcpy(c, m->file, m->size);
    for (bit = 0; bit < 8u * (uint64_t)m->size; bit += stride) {
        const size_t off = (size_t)(bit / 8);
        dctvol_mem_reader mem;
        uint32_t bad, k;
        int part = part_of(m, off, &bad), ok = 1, r, same;
        c[off] ^= (uint8_t)(1u << (bit % 8));
        count[part]++;
        r = open_mem(c, m->size, m->size, &mem);
        if (part == P_MAGIC || part == P_MAJOR || part == P_HEADER) {
            int want = part == P_MAGIC ? DCTVOL_E_MAGIC : part == P_MAJOR ? DCTVOL_E_VERSION : DCTVOL_E_HEADER_CRC;
            CHECK(ok, r == want, "%s bit %llu (byte %zu): open %s, want %s\n", m->name, (unsigned long long)bit, off,
                  dctvol_strerror(r), dctvol_strerror(want));
            CHECK(ok, dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf) == DCTVOL_E_STATE,
                  "%s bit %llu: decoder usable after a failed open\n", m->name, (unsigned long long)bit);
        } else {
            CHECK(ok, r == 0 && part != P_NONE, "%s bit %llu (byte %zu): open %s, part %d\n", m->name,
                  (unsigned long long)bit, off, dctvol_strerror(r), part);
            for (k = 0; r == 0 && k < m->info.mb_total; k++) {
                int want = k != bad ? 0 : part == P_ENTRY ? DCTVOL_E_INDEX_CRC : DCTVOL_E_CRC, rr;
                dctvol_mb_info mi;
                rr = dctvol_mb_info_get(&dec, k, &mi);
                CHECK(ok, rr == (k == bad && part == P_ENTRY ? DCTVOL_E_INDEX_CRC : 0),
                      "%s bit %llu: mb_info %u: %s\n", m->name, (unsigned long long)bit, k, dctvol_strerror(rr));
                rr = decode_cmp(m, k, &same);
                CHECK(ok, rr == want && (rr || same), "%s bit %llu (byte %zu, part %d of mb %u): mb %u: %s, want %s%s\n",
                      m->name, (unsigned long long)bit, off, part, bad, k, dctvol_strerror(rr),
                      dctvol_strerror(want), rr || same ? "" : ", voxels differ");
                if (want) {
                    CHECK(ok, dctvol_decoder_error_mb(&dec) == k, "%s bit %llu: error_mb %u, want %u\n", m->name,
                          (unsigned long long)bit, (unsigned)dctvol_decoder_error_mb(&dec), k);
                    rr = dctvol_mb_block_stats(&dec, k, stbuf, DCTVOL_MB_BLOCKS);
                    CHECK(ok, rr == want, "%s bit %llu: block stats %u: %s\n", m->name, (unsigned long long)bit, k,
                          dctvol_strerror(rr));
                }
            }
            if (r == 0) {
                int want = part == P_ENTRY ? DCTVOL_E_INDEX_CRC : part == P_DC ? DCTVOL_E_CRC : 0;
                r = preview_cmp(m, pv, &same);
                CHECK(ok, r == want && (r || same), "%s bit %llu (part %d): preview %s, want %s\n", m->name,
                      (unsigned long long)bit, part, dctvol_strerror(r), dctvol_strerror(want));
                if (want)
                    CHECK(ok, dctvol_decoder_error_mb(&dec) == bad, "%s bit %llu: preview error_mb %u, want %u\n",
                          m->name, (unsigned long long)bit, (unsigned)dctvol_decoder_error_mb(&dec), bad);
            }
        }
        c[off] ^= (uint8_t)(1u << (bit % 8));
        (*tried)++;
        *passed += (unsigned)ok;
    }
    free(c);
    free(pv);
}

static void test_mutations(void **state)
{
    unsigned stride = stride_from_env(), k;
    (void)state;
    g_bad = 0;
    if (stride > 1)
        print_message("DCTVOL_MUTATE_STRIDE=%u: every %u-th offset and bit only\n", stride, stride);
    for (k = 0; k < 3; k++) {
        unsigned tt = 0, tp = 0, bt = 0, bp = 0, count[P_NONE + 1] = {0, 0, 0, 0, 0, 0, 0};
        /* bit strides coprime to 8 visit every bit position of a byte */
        truncations(&mf[k], stride, &tt, &tp);
        bit_flips(&mf[k], stride, &bt, &bp, count);
        print_message("%s, %zu bytes, %u macro-blocks: truncations: %u tried, %u passed; bit flips: %u tried, %u "
                      "passed (magic %u, version %u, header+tables %u, index %u, DC %u, AC %u)\n",
                      mf[k].name, mf[k].size, mf[k].info.mb_total, tt, tp, bt, bp, count[P_MAGIC], count[P_MAJOR],
                      count[P_HEADER], count[P_ENTRY], count[P_DC], count[P_AC]);
        assert_int_equal(count[P_NONE], 0);
    }
    assert_int_equal(g_bad, 0);
}

/* ---- header limits ----------------------------------------------------------------- */

static uint8_t *dup_file(const mfile *m)
{
    uint8_t *c = (uint8_t *)malloc(m->size);
    memcpy(c, m->file, m->size);
    return c;
}

/* Open a patched copy (header CRC mended); size: 1 known, 0 unknown. */
static int open_patched(uint8_t *c, size_t size, int known, const dctvol_limits *lim)
{
    static dctvol_mem_reader mem;
    dctvol_source src;
    t_fix_header_crc(c);
    dctvol_source_memory(&src, &mem, c, size);
    if (!known)
        src.size = 0;
    return dctvol_decoder_open(&dec, &src, lim);
}

/* Set the section sizes and chain the offsets and the file size after them. */
static void set_layout(uint8_t *c, uint32_t nmb, uint64_t dc_size, uint64_t ac_size)
{
    uint64_t h = rd32(c + 12), dco = h + 48u * (uint64_t)nmb;
    wr32(c + 148, nmb);
    wr64(c + 152, h);
    wr64(c + 160, dco);
    wr64(c + 168, dc_size);
    wr64(c + 176, dco + dc_size);
    wr64(c + 184, ac_size);
    wr64(c + 192, dco + dc_size + ac_size);
}

static void test_header_limits(void **state)
{
    const mfile *m = &mf[0];
    const uint32_t nmb = m->info.mb_total;
    const uint64_t dcs = m->info.dc_size, acs = m->info.ac_size;
    uint8_t *c;
    unsigned a, k, n = 0;
    int ok = 1, r;
    (void)state;
    g_bad = 0;

    /* each axis: 0, 2^24 + 1, 2^32 - 1 */
    for (a = 0; a < 3; a++) {
        static const uint32_t bad_dims[3] = {0, DCTVOL_MAX_DIM + 1, 0xffffffffu};
        for (k = 0; k < 3; k++) {
            c = dup_file(m);
            wr32(c + 16 + 4 * a, bad_dims[k]);
            r = open_patched(c, m->size, 1, NULL);
            CHECK(ok, r == DCTVOL_E_DIMS, "axis %u = %u: %s\n", a, bad_dims[k], dctvol_strerror(r));
            free(c);
            n++;
        }
    }
    /* 2^24 on every axis: 2^72 voxels, 578525^3 macro-blocks; the count field
     * holding the product's low 32 bits, 0, or the largest count */
    {
        uint64_t nm = (uint64_t)dctvol_mb_count(DCTVOL_MAX_DIM);
        const uint32_t fields[3] = {(uint32_t)(nm * nm * nm), 0, DCTVOL_MAX_MB};
        for (k = 0; k < 3; k++) {
            c = dup_file(m);
            for (a = 0; a < 3; a++)
                wr32(c + 16 + 4 * a, DCTVOL_MAX_DIM);
            wr32(c + 148, fields[k]);
            r = open_patched(c, m->size, 0, NULL);
            CHECK(ok, r == DCTVOL_E_DIMS, "2^24 cubed, count field %u: %s\n", fields[k], dctvol_strerror(r));
            free(c);
            n++;
        }
    }
    /* 2^31 macro-blocks (2048 x 1024 x 1024): one more than the maximum, also
     * with a layout that is otherwise consistent */
    {
        const uint32_t d[3] = {29 * 2048 + 3, 29 * 1024 + 3, 29 * 1024 + 3};
        assert_int_equal(dctvol_mb_count(d[0]), 2048);
        assert_int_equal(dctvol_mb_count(d[1]), 1024);
        c = dup_file(m);
        for (a = 0; a < 3; a++)
            wr32(c + 16 + 4 * a, d[a]);
        set_layout(c, 0x80000000u, 0x80000000u, 0x80000000u);
        r = open_patched(c, m->size, 0, NULL);
        CHECK(ok, r == DCTVOL_E_DIMS, "2^31 macro-blocks: %s\n", dctvol_strerror(r));
        free(c);
        n++;
    }
    /* 2^30 macro-blocks with a consistent layout: a 52 GB index in a 3 KB
     * file. Open reads the header only, so it is rejected by the size of the
     * source, or by the caller's limits, or else found out entry by entry. */
    {
        const uint32_t d = 29 * 1024 + 3, big = 1u << 30;
        dctvol_limits lim;
        dctvol_mb_info mi;
        int32_t pv[4];
        c = dup_file(m);
        for (a = 0; a < 3; a++)
            wr32(c + 16 + 4 * a, d);
        set_layout(c, big, big, big);
        r = open_patched(c, m->size, 1, NULL);
        CHECK(ok, r == DCTVOL_E_EOF, "2^30 macro-blocks, size known: %s\n", dctvol_strerror(r));
        memset(&lim, 0, sizeof lim);
        lim.max_file_size = 1u << 30;
        r = open_patched(c, m->size, 0, &lim);
        CHECK(ok, r == DCTVOL_E_LIMIT, "2^30 macro-blocks, max_file_size: %s\n", dctvol_strerror(r));
        memset(&lim, 0, sizeof lim);
        lim.max_voxels = (uint64_t)1 << 40;
        r = open_patched(c, m->size, 0, &lim);
        CHECK(ok, r == DCTVOL_E_LIMIT, "2^30 macro-blocks, max_voxels 2^40: %s\n", dctvol_strerror(r));
        r = open_patched(c, m->size, 0, NULL);
        CHECK(ok, r == 0, "2^30 macro-blocks, size unknown: open %s\n", dctvol_strerror(r));
        if (r == 0) {
            r = dctvol_mb_info_get(&dec, big - 1, &mi);
            CHECK(ok, r == DCTVOL_E_EOF && dctvol_decoder_error_mb(&dec) == big - 1,
                  "2^30 macro-blocks: the last entry: %s\n", dctvol_strerror(r));
            r = dctvol_decode_mb(&dec, big - 1, mbbuf, sizeof mbbuf);
            CHECK(ok, r == DCTVOL_E_EOF, "2^30 macro-blocks: decode the last: %s\n", dctvol_strerror(r));
            r = dctvol_decode_mb(&dec, big, mbbuf, sizeof mbbuf);
            CHECK(ok, r == DCTVOL_E_MB, "2^30 macro-blocks: decode one past: %s\n", dctvol_strerror(r));
            /* entry 0 is the real one: its segments are before the (huge) DC section */
            r = dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf);
            CHECK(ok, r == DCTVOL_E_RANGE, "2^30 macro-blocks: decode 0: %s\n", dctvol_strerror(r));
            r = dctvol_decode_dc_preview(&dec, pv, 4);
            CHECK(ok, r == DCTVOL_E_ARG, "2^30 macro-blocks: preview into 4 voxels: %s\n", dctvol_strerror(r));
        }
        free(c);
        n += 8;
    }
    /* section sizes just past their bounds, the chain kept consistent */
    {
        const struct {
            const char *what;
            uint64_t dc, ac;
        } cs[] = {
            {"DC section below 1 byte per macro-block", nmb - 1, acs},
            {"DC section above 320 bytes per macro-block", 320u * (uint64_t)nmb + 1, acs},
            {"AC section below 1 byte per macro-block", dcs, nmb - 1},
            {"AC section above 173760 bytes per macro-block", dcs, 173760u * (uint64_t)nmb + 1},
        };
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            c = dup_file(m);
            set_layout(c, nmb, cs[k].dc, cs[k].ac);
            r = open_patched(c, m->size, 0, NULL);
            CHECK(ok, r == DCTVOL_E_RANGE, "%s: %s\n", cs[k].what, dctvol_strerror(r));
            free(c);
            n++;
        }
        /* at the bounds: accepted by the header checks (the file is then too short) */
        c = dup_file(m);
        set_layout(c, nmb, 320u * (uint64_t)nmb, 173760u * (uint64_t)nmb);
        r = open_patched(c, m->size, 1, NULL);
        CHECK(ok, r == DCTVOL_E_EOF, "sections at their largest: %s\n", dctvol_strerror(r));
        free(c);
        n++;
    }
    /* consistent, but 1000 bytes more than the source holds */
    c = dup_file(m);
    set_layout(c, nmb, dcs, acs + 1000);
    r = open_patched(c, m->size, 1, NULL);
    CHECK(ok, r == DCTVOL_E_EOF, "file size past the source: %s\n", dctvol_strerror(r));
    /* size unknown: no entry points there, every macro-block decodes */
    r = open_patched(c, m->size, 0, NULL);
    for (k = 0; r == 0 && k < nmb; k++)
        r = dctvol_decode_mb(&dec, k, mbbuf, sizeof mbbuf);
    CHECK(ok, r == 0, "file size past the source, size unknown: %s\n", dctvol_strerror(r));
    free(c);
    n += 2;
    /* sums that overflow 64 bits, offsets and sizes at 2^64 - 1 */
    {
        const uint64_t aco = m->info.ac_offset;
        const struct {
            const char *what;
            unsigned off;
            uint64_t v;
            int fix_total;
            int want;
        } cs[] = {
            {"AC size wrapping the file size to 0", 184, 0 - aco, 1, DCTVOL_E_RANGE},
            {"AC size 2^64 - 1", 184, UINT64_MAX, 1, DCTVOL_E_RANGE},
            {"DC offset 2^64 - 1", 160, UINT64_MAX, 0, DCTVOL_E_RANGE},
            {"AC offset 2^64 - 1", 176, UINT64_MAX, 0, DCTVOL_E_RANGE},
            {"file size 2^64 - 1", 192, UINT64_MAX, 0, DCTVOL_E_RANGE},
            {"index offset 2^64 - 1", 152, UINT64_MAX, 0, DCTVOL_E_HEADER},
            {"header size 2^32 - 1", 12, 0xffffffffu, 0, DCTVOL_E_HEADER},
        };
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            c = dup_file(m);
            if (cs[k].off == 12)
                wr32(c + 12, (uint32_t)cs[k].v);
            else
                wr64(c + cs[k].off, cs[k].v);
            if (cs[k].fix_total)
                wr64(c + 192, aco + cs[k].v);
            r = open_patched(c, m->size, 0, NULL);
            CHECK(ok, r == cs[k].want, "%s: %s, want %s\n", cs[k].what, dctvol_strerror(r),
                  dctvol_strerror(cs[k].want));
            free(c);
            n++;
        }
    }
    /* table sizes just past their bounds (34..96, 34..1056) */
    {
        const struct {
            unsigned off;
            uint32_t v;
        } cs[] = {{200, 33}, {200, 97}, {204, 33}, {204, 1057}, {200, 0xffffffffu}, {204, 0xffffffffu}};
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            c = dup_file(m);
            wr32(c + cs[k].off, cs[k].v);
            r = open_patched(c, m->size, 0, NULL);
            CHECK(ok, r == DCTVOL_E_HUFF_TABLE, "table size field %u = %u: %s\n", cs[k].off, cs[k].v,
                  dctvol_strerror(r));
            free(c);
            n++;
        }
    }
    /* quantization steps: 1 and 2^25 accepted, 0 and 2^25 + 1 not, on every plane */
    for (k = 0; k < DCTVOL_QPLANES; k++) {
        static const uint32_t steps[4] = {1, 1u << 25, 0, (1u << 25) + 1};
        unsigned s;
        for (s = 0; s < 4; s++) {
            int want = s < 2 ? 0 : DCTVOL_E_HEADER;
            c = dup_file(m);
            wr32(c + 56 + 4 * k, steps[s]);
            r = open_patched(c, m->size, 1, NULL);
            CHECK(ok, r == want, "step %u of plane %u: %s\n", steps[s], k, dctvol_strerror(r));
            free(c);
            n++;
        }
    }
    /* bits past the type, other types */
    {
        const struct {
            unsigned type, bits;
            int want;
        } cs[] = {{DCTVOL_U8, 9, DCTVOL_E_HEADER}, {DCTVOL_U8, 8, 0},   {DCTVOL_U16, 16, DCTVOL_E_HEADER},
                  {0, 8, DCTVOL_E_HEADER},         {255, 8, DCTVOL_E_HEADER}};
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            c = dup_file(m);
            c[28] = (uint8_t)cs[k].type;
            c[29] = (uint8_t)cs[k].bits;
            /* u16/16 needs the level shift 32768, so the u8 file's 128 is wrong */
            r = open_patched(c, m->size, 1, NULL);
            CHECK(ok, r == cs[k].want, "type %u bits %u: %s\n", cs[k].type, cs[k].bits, dctvol_strerror(r));
            free(c);
            n++;
        }
    }
    print_message("header limits: %u cases\n", n);
    assert_true(ok);
}

/* ---- index entry limits ------------------------------------------------------------ */

static void test_entry_limits(void **state)
{
    const mfile *m = &mf[0];
    const dctvol_info *in = &m->info;
    const dctvol_mb_info *m0 = &m->mi[0], *m1 = &m->mi[1];
    const uint64_t dc_end = in->dc_offset + in->dc_size;
    const struct {
        const char *what;
        unsigned off, width;
        uint64_t v;
        int want, want_preview; /* the preview reads every entry and DC segment, no AC */
    } cs[] = {
        {"DC offset 0", 0, 8, 0, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC offset in the header", 0, 8, 100, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC offset in the index", 0, 8, in->index_offset, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC offset one before the DC section", 0, 8, in->dc_offset - 1, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC segment across the end of the DC section", 0, 8, dc_end - m1->dc_size + 1, DCTVOL_E_RANGE,
         DCTVOL_E_RANGE},
        {"DC offset in the AC section", 0, 8, in->ac_offset, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC offset 2^64 - 1", 0, 8, UINT64_MAX, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"AC offset 0", 8, 8, 0, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"AC offset in the DC section", 8, 8, in->dc_offset, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"AC offset one before the AC section", 8, 8, in->ac_offset - 1, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"AC segment across the end of the file", 8, 8, in->file_size - m1->ac_size + 1, DCTVOL_E_RANGE,
         DCTVOL_E_RANGE},
        {"AC offset 2^64 - 1", 8, 8, UINT64_MAX, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC size 5 x blocks (past the DC section)", 16, 4, 5u * m1->blocks, DCTVOL_E_RANGE, DCTVOL_E_RANGE},
        {"DC size 5 x blocks + 1", 16, 4, 5u * m1->blocks + 1, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"DC size 2^32 - 1", 16, 4, 0xffffffffu, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"AC size 0", 20, 4, 0, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"AC size 2715 x blocks + 1", 20, 4, 2715u * m1->blocks + 1, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"vmin below the type's range", 32, 4, (uint32_t)(in->vmin - 1), DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"vmax above the type's range", 36, 4, (uint32_t)(in->vmax + 1), DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"vmin INT32_MIN", 32, 4, 0x80000000u, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"vmax INT32_MAX", 36, 4, 0x7fffffffu, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"vmin above vmax", 32, 4, (uint32_t)(m1->vmax + 1), DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        {"reserved", 40, 4, 0x80000000u, DCTVOL_E_INDEX, DCTVOL_E_INDEX},
        /* within the bounds, but the bytes no longer match: the segment CRC */
        {"DC size one byte short", 16, 4, m1->dc_size - 1, DCTVOL_E_CRC, DCTVOL_E_CRC},
        {"AC size one byte short", 20, 4, m1->ac_size - 1, DCTVOL_E_CRC, 0},
        {"AC segment at macro-block 0's", 8, 8, m0->ac_offset, DCTVOL_E_CRC, 0},
        {"DC CRC", 24, 4, m1->dc_crc ^ 1u, DCTVOL_E_CRC, DCTVOL_E_CRC},
        {"AC CRC", 28, 4, m1->ac_crc ^ 0x80000000u, DCTVOL_E_CRC, 0},
    };
    size_t k;
    int ok = 1;
    (void)state;
    g_bad = 0;
    assert_true(m1->dc_size >= 2 && m1->ac_size >= 2);
    for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
        uint8_t *c = dup_file(m), *e = c + in->index_offset + 48;
        int32_t *pv = (int32_t *)malloc(m->prev_n * sizeof *pv);
        dctvol_mb_info mi;
        unsigned b;
        int r, same;
        for (b = 0; b < cs[k].width; b++)
            e[cs[k].off + b] = (uint8_t)(cs[k].v >> (8 * b));
        t_fix_entry_crc(c, 1);
        r = open_patched(c, m->size, 1, NULL);
        CHECK(ok, r == 0, "%s: open %s\n", cs[k].what, dctvol_strerror(r));
        r = dctvol_mb_info_get(&dec, 1, &mi);
        CHECK(ok, r == (cs[k].want == DCTVOL_E_CRC ? 0 : cs[k].want), "%s: mb_info %s\n", cs[k].what,
              dctvol_strerror(r));
        r = dctvol_decode_mb(&dec, 1, mbbuf, sizeof mbbuf);
        CHECK(ok, r == cs[k].want && dctvol_decoder_error_mb(&dec) == 1, "%s: decode %s, want %s\n", cs[k].what,
              dctvol_strerror(r), dctvol_strerror(cs[k].want));
        r = dctvol_mb_block_stats(&dec, 1, stbuf, DCTVOL_MB_BLOCKS);
        CHECK(ok, r == cs[k].want, "%s: block stats %s, want %s\n", cs[k].what, dctvol_strerror(r),
              dctvol_strerror(cs[k].want));
        r = dctvol_decode_dc_preview(&dec, pv, m->prev_n);
        CHECK(ok, r == cs[k].want_preview && (r == 0 || dctvol_decoder_error_mb(&dec) == 1),
              "%s: preview %s, want %s\n", cs[k].what, dctvol_strerror(r), dctvol_strerror(cs[k].want_preview));
        /* macro-block 0 is not affected */
        r = decode_cmp(m, 0, &same);
        CHECK(ok, r == 0 && same, "%s: macro-block 0: %s\n", cs[k].what, dctvol_strerror(r));
        free(pv);
        free(c);
    }
    /*
     * Overlapping entries: entry 1 describing macro-block 0's segments, with
     * their checksums. The format places segment k after segment k - 1, but
     * a decoder that reads one entry cannot see where the others point: this
     * is accepted at the entry level (docs/LIMITS.md) and must only decode
     * cleanly, here as segments of the wrong number of blocks.
     */
    {
        uint8_t *c = dup_file(m), *e0 = c + in->index_offset, *e1 = e0 + 48;
        dctvol_mb_info mi;
        int r;
        memcpy(e1, e0, 32); /* offsets, sizes, CRCs */
        t_fix_entry_crc(c, 1);
        r = open_patched(c, m->size, 1, NULL);
        CHECK(ok, r == 0, "overlap: open %s\n", dctvol_strerror(r));
        r = dctvol_mb_info_get(&dec, 1, &mi);
        CHECK(ok, r == 0 && mi.dc_offset == m0->dc_offset, "overlap: mb_info %s\n", dctvol_strerror(r));
        r = dctvol_decode_mb(&dec, 1, mbbuf, sizeof mbbuf);
        print_message("entry 1 overlapping entry 0 (%u vs %u blocks): decode %s\n", m1->blocks, m0->blocks,
                      dctvol_strerror(r));
        CHECK(ok, m1->blocks == m0->blocks || r == DCTVOL_E_SEGMENT || r == DCTVOL_E_OVERRUN,
              "overlap: decode %s\n", dctvol_strerror(r));
        free(c);
    }
    print_message("index entry limits: %zu cases\n", sizeof cs / sizeof cs[0] + 1);
    assert_true(ok);
}

/* ---- files built symbol by symbol ------------------------------------------------- */

/* MSB-first bit writer into a zeroed buffer. */
typedef struct bits {
    uint8_t buf[8192];
    size_t n; /* bits */
} bits;

static void put(bits *b, uint32_t v, unsigned n)
{
    while (n-- > 0) {
        if ((v >> n) & 1u)
            b->buf[b->n / 8] |= (uint8_t)(0x80u >> (b->n % 8));
        b->n++;
    }
}

static uint32_t nbytes(const bits *b)
{
    return (uint32_t)((b->n + 7) / 8);
}

/*
 * A synthetic file: up to 2 macro-blocks, u8/8 unless changed, steps 1.
 * Standard tables: DC sizes 0..24 as 5-bit codes (code = size; 25..31
 * unused), AC every legal symbol (EOB, ZRL, run 0..15 x size 1..24: 386) as
 * 9-bit codes in symbol order (126 codes unused).
 */
typedef struct syn {
    uint32_t dims[3];
    unsigned type, bits;
    uint32_t qstep[DCTVOL_QPLANES];
    uint16_t dcc[16], acc[16];     /* counts */
    uint16_t dcs[64], acs[600];    /* listed symbols */
    unsigned ndc, nac;             /* listed */
    bits dc[2], ac[2];
    uint16_t accode[DCTVOL_AC_SYMBOLS]; /* 9-bit code of each legal AC symbol */
} syn;

static syn S;

static int ac_legal(unsigned v)
{
    unsigned size = v & 31u, run = v >> 5;
    return v == 0 || v == 0x1E0 || (size >= 1 && size <= 24 && run <= 15);
}

static void syn_init(syn *s, uint32_t X, uint32_t Y, uint32_t Z)
{
    unsigned v, c;
    memset(s, 0, sizeof *s);
    s->dims[0] = X;
    s->dims[1] = Y;
    s->dims[2] = Z;
    s->type = DCTVOL_U8;
    s->bits = 8;
    for (c = 0; c < DCTVOL_QPLANES; c++)
        s->qstep[c] = DCTVOL_QSTEP_ONE;
    s->dcc[4] = 25;
    for (v = 0; v < 25; v++)
        s->dcs[s->ndc++] = (uint16_t)v;
    for (v = 0; v < DCTVOL_AC_SYMBOLS; v++)
        if (ac_legal(v)) {
            s->accode[v] = (uint16_t)s->nac;
            s->acs[s->nac++] = (uint16_t)v;
        }
    s->acc[8] = (uint16_t)s->nac;
}

/* Amplitude bits of a value (T.81 F.1.2.1). */
static unsigned size_of(int32_t v)
{
    uint32_t a = v < 0 ? (uint32_t)(-(int64_t)v) : (uint32_t)v;
    unsigned n = 0;
    while (a) {
        n++;
        a >>= 1;
    }
    return n;
}

static void put_amp(bits *b, int32_t v, unsigned size)
{
    if (size)
        put(b, (uint32_t)(v < 0 ? v - 1 : v) & ((1u << size) - 1u), size);
}

static void dc(bits *b, int32_t diff)
{
    unsigned size = size_of(diff);
    put(b, size, 5);
    put_amp(b, diff, size);
}

static void ac(bits *b, unsigned run, int32_t v)
{
    unsigned size = size_of(v);
    put(b, S.accode[(run << 5) | size], 9);
    put_amp(b, v, size);
}

static void eob(bits *b)
{
    put(b, S.accode[0], 9);
}

static void zrl(bits *b)
{
    put(b, S.accode[0x1E0], 9);
}

/* Write the file of s (malloc'd) and its size. */
static uint8_t *syn_build(const syn *s, size_t *size)
{
    uint32_t nmb = dctvol_mb_count(s->dims[0]) * dctvol_mb_count(s->dims[1]) * dctvol_mb_count(s->dims[2]);
    uint32_t dct = 32 + 2 * s->ndc, act = 32 + 2 * s->nac, h = 256 + dct + act + 4, k;
    uint64_t dcsize = 0, acsize = 0, dco, aco, pos;
    int32_t shift, vmin, vmax;
    uint8_t *f;
    assert_true(nmb <= 2);
    for (k = 0; k < nmb; k++) {
        dcsize += nbytes(&s->dc[k]);
        acsize += nbytes(&s->ac[k]);
    }
    dco = h + 48u * nmb;
    aco = dco + dcsize;
    *size = (size_t)(aco + acsize);
    f = (uint8_t *)calloc(1, *size);
    memcpy(f, "\x89" "DCV\r\n\x1a\n", 8);
    wr16(f + 8, DCTVOL_FORMAT_MAJOR);
    wr32(f + 12, h);
    for (k = 0; k < 3; k++) {
        wr32(f + 16 + 4 * k, s->dims[k]);
        wr32(f + 36 + 4 * k, 0x3f800000u); /* 1.0f */
    }
    f[28] = (uint8_t)s->type;
    f[29] = (uint8_t)s->bits;
    f[30] = 8;
    f[31] = 32;
    f[32] = 3;
    wr64(f + 48, 0x3ff0000000000000ull); /* 1.0 */
    for (k = 0; k < DCTVOL_QPLANES; k++)
        wr32(f + 56 + 4 * k, s->qstep[k]);
    vmin = s->type == DCTVOL_I16 ? -(1 << (s->bits - 1)) : 0;
    vmax = s->type == DCTVOL_I16 ? (1 << (s->bits - 1)) - 1 : (1 << s->bits) - 1;
    shift = s->type == DCTVOL_I16 ? 0 : 1 << (s->bits - 1);
    wr32(f + 144, (uint32_t)shift);
    wr32(f + 148, nmb);
    wr64(f + 152, h);
    wr64(f + 160, dco);
    wr64(f + 168, dcsize);
    wr64(f + 176, aco);
    wr64(f + 184, acsize);
    wr64(f + 192, aco + acsize);
    wr32(f + 200, dct);
    wr32(f + 204, act);
    for (k = 0; k < 16; k++) {
        wr16(f + 256 + 2 * k, s->dcc[k]);
        wr16(f + 256 + dct + 2 * k, s->acc[k]);
    }
    for (k = 0; k < s->ndc; k++)
        wr16(f + 256 + 32 + 2 * k, s->dcs[k]);
    for (k = 0; k < s->nac; k++)
        wr16(f + 256 + dct + 32 + 2 * k, s->acs[k]);
    wr32(f + h - 4, dctvol_crc32(0, f + 256, dct + act));
    wr32(f + 252, dctvol_crc32(0, f, 252));
    for (k = 0, pos = 0; k < nmb; k++) {
        uint8_t *e = f + h + 48 * k;
        uint32_t dn = nbytes(&s->dc[k]), an = nbytes(&s->ac[k]);
        uint64_t dpos = dco, apos = aco;
        uint32_t j;
        for (j = 0; j < k; j++) {
            dpos += nbytes(&s->dc[j]);
            apos += nbytes(&s->ac[j]);
        }
        memcpy(f + dpos, s->dc[k].buf, dn);
        memcpy(f + apos, s->ac[k].buf, an);
        wr64(e, dpos);
        wr64(e + 8, apos);
        wr32(e + 16, dn);
        wr32(e + 20, an);
        wr32(e + 24, dctvol_crc32(0, f + dpos, dn));
        wr32(e + 28, dctvol_crc32(0, f + apos, an));
        wr32(e + 32, (uint32_t)vmin);
        wr32(e + 36, (uint32_t)vmax);
        wr32(e + 44, dctvol_crc32(0, e, 44));
        pos += dn;
    }
    (void)pos;
    return f;
}

/* Build S, open it (size known), decode macro-block 0: the first error. */
static int syn_run(int *open_err)
{
    dctvol_mem_reader mem;
    size_t size;
    uint8_t *f = syn_build(&S, &size);
    int r = open_mem(f, size, size, &mem);
    *open_err = r;
    if (!r)
        r = dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf);
    if (!r)
        r = dctvol_mb_block_stats(&dec, 0, stbuf, DCTVOL_MB_BLOCKS);
    free(f);
    return r;
}

/* One block (8x8x8): the DC difference d and the AC symbols given. */
static void one_block(int32_t d)
{
    syn_init(&S, 8, 8, 8);
    dc(&S.dc[0], d);
}

static void test_coded_limits(void **state)
{
    int ok = 1, oe, r;
    unsigned k, n = 0;
    (void)state;
    g_bad = 0;

    /* the baseline: a flat block, F(0,0,0) = 226, i.e. 128 + 226 / sqrt(512) = 138 */
    one_block(226);
    eob(&S.ac[0]);
    r = syn_run(&oe);
    CHECK(ok, r == 0 && mbbuf[0] == 138 && mbbuf[7 * 32 * 32 + 7 * 32 + 7] == 138, "baseline: %s, voxel %u\n",
          dctvol_strerror(r), mbbuf[0]);
    n++;

    /* zero runs: the last coefficient at 511 is fine, one more is not */
    {
        const struct {
            const char *what;
            unsigned zrls, run, extra_run;
            int want;
        } cs[] = {
            {"31 ZRL + run 14: position 511, no EOB needed", 31, 14, 99, 0},
            {"31 ZRL + run 14 + EOB: an EOB after position 511", 31, 14, 100, DCTVOL_E_SEGMENT},
            {"31 ZRL + run 15: position 512", 31, 15, 99, DCTVOL_E_OVERRUN},
            {"32 ZRL: 513 zeros", 32, 99, 99, DCTVOL_E_OVERRUN},
            {"31 ZRL + run 3 + run 15: a run longer than what is left", 31, 3, 15, DCTVOL_E_OVERRUN},
        };
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            unsigned z;
            one_block(0);
            for (z = 0; z < cs[k].zrls; z++)
                zrl(&S.ac[0]);
            if (cs[k].run < 16)
                ac(&S.ac[0], cs[k].run, 1);
            if (cs[k].extra_run < 16)
                ac(&S.ac[0], cs[k].extra_run, 1);
            if (cs[k].extra_run == 100)
                eob(&S.ac[0]);
            r = syn_run(&oe);
            CHECK(ok, oe == 0 && r == cs[k].want, "%s: %s, want %s\n", cs[k].what, dctvol_strerror(r),
                  dctvol_strerror(cs[k].want));
            n++;
        }
    }
    /* EOBs and segment ends */
    {
        int want;
        /* one block, two EOBs: whole bytes left after the last block */
        one_block(0);
        eob(&S.ac[0]);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, r == DCTVOL_E_SEGMENT, "more EOBs than blocks: %s\n", dctvol_strerror(r));
        /* two blocks, one EOB: the zero padding is read as more symbols, past the end */
        syn_init(&S, 16, 8, 8);
        dc(&S.dc[0], 0);
        dc(&S.dc[0], 0);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, r == DCTVOL_E_SEGMENT, "fewer EOBs than blocks: %s\n", dctvol_strerror(r));
        /* two blocks, one DC */
        syn_init(&S, 16, 8, 8);
        dc(&S.dc[0], 3);
        eob(&S.ac[0]);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, r == DCTVOL_E_SEGMENT, "fewer DC values than blocks: %s\n", dctvol_strerror(r));
        /* a DC segment with a whole byte left over */
        one_block(0);
        put(&S.dc[0], 0, 8);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, r == DCTVOL_E_SEGMENT, "a DC byte too many: %s\n", dctvol_strerror(r));
        /* an empty AC segment is not allowed (size 0): one zero byte is 8 bits
         * of EOB's 9-bit code, i.e. the segment ends inside a symbol */
        one_block(0);
        put(&S.ac[0], 0, 8);
        r = syn_run(&oe);
        CHECK(ok, r == DCTVOL_E_SEGMENT, "the AC segment ending inside a code: %s\n", dctvol_strerror(r));
        /* unused codes of the incomplete tables */
        one_block(0);
        S.dc[0].n = 0;
        put(&S.dc[0], 31, 5);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_HUFF_CODE, "unused DC code: %s\n", dctvol_strerror(r));
        one_block(0);
        put(&S.ac[0], 511, 9);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_HUFF_CODE, "unused AC code: %s\n", dctvol_strerror(r));
        /* padding bits that are not zero (docs/FORMAT.md sections 8, 9: they
         * are zero), in both segments, then one bit in each */
        one_block(0);
        eob(&S.ac[0]);
        put(&S.ac[0], 0x7f, 7);
        put(&S.dc[0], 7, 3);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_SYNTAX, "padding bits of ones: %s\n", dctvol_strerror(r));
        one_block(0);
        eob(&S.ac[0]);
        put(&S.dc[0], 1, 3);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_SYNTAX, "the last DC padding bit set: %s\n", dctvol_strerror(r));
        one_block(0);
        eob(&S.ac[0]);
        put(&S.ac[0], 1, 7);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_SYNTAX, "the last AC padding bit set: %s\n", dctvol_strerror(r));
        want = 0;
        (void)want;
        n += 8;
    }
    /* coefficient bounds, 8 bits: |F| <= 2^13, sum F^2 <= 2^26 (steps of 1) */
    {
        const struct {
            const char *what;
            int32_t dcv, a1, a2, a3;
            int want;
        } cs[] = {
            {"DC 2^13", 8192, 0, 0, 0, 0},
            {"DC -2^13", -8192, 0, 0, 0, 0},
            {"DC 2^13 + 1", 8193, 0, 0, 0, DCTVOL_E_COEF},
            {"DC -(2^13 + 1)", -8193, 0, 0, 0, DCTVOL_E_COEF},
            {"DC of size 24", (1 << 24) - 1, 0, 0, 0, DCTVOL_E_COEF},
            {"DC of size 24, negative", -((1 << 24) - 1), 0, 0, 0, DCTVOL_E_COEF},
            {"AC 2^13", 0, 8192, 0, 0, 0},
            {"AC 2^13 + 1", 0, 8193, 0, 0, DCTVOL_E_COEF},
            {"AC of size 24", 0, -((1 << 24) - 1), 0, 0, DCTVOL_E_COEF},
            {"DC and AC 2^13: sum of squares 2^27", 8192, 8192, 0, 0, DCTVOL_E_COEF},
            {"three AC of 4729: sum of squares just below 2^26", 0, 4729, -4729, 4729, 0},
            {"three AC of 4730: sum of squares just above 2^26", 0, 4730, -4730, 4730, DCTVOL_E_COEF},
        };
        for (k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            one_block(cs[k].dcv);
            if (cs[k].a1)
                ac(&S.ac[0], 0, cs[k].a1);
            if (cs[k].a2)
                ac(&S.ac[0], 0, cs[k].a2);
            if (cs[k].a3)
                ac(&S.ac[0], 0, cs[k].a3);
            eob(&S.ac[0]);
            r = syn_run(&oe);
            CHECK(ok, oe == 0 && r == cs[k].want, "%s: %s, want %s\n", cs[k].what, dctvol_strerror(r),
                  dctvol_strerror(cs[k].want));
            n++;
        }
    }
    /* quantization steps at the maximum: a quantized 1 is already too large
     * for 8 bits (2^17 > 2^13), fine for 16 bits up to 16 (2^21) */
    {
        one_block(1);
        S.qstep[0] = 1u << 25;
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_COEF, "DC 1 at step 2^17, 8 bits: %s\n", dctvol_strerror(r));
        syn_init(&S, 8, 8, 8);
        S.type = DCTVOL_U16;
        S.bits = 16;
        S.qstep[0] = 1u << 25;
        dc(&S.dc[0], 16);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == 0, "DC 16 at step 2^17, 16 bits (F = 2^21): %s\n", dctvol_strerror(r));
        syn_init(&S, 8, 8, 8);
        S.type = DCTVOL_U16;
        S.bits = 16;
        S.qstep[0] = 1u << 25;
        dc(&S.dc[0], 17);
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, oe == 0 && r == DCTVOL_E_COEF, "DC 17 at step 2^17, 16 bits: %s\n", dctvol_strerror(r));
        one_block(0);
        S.qstep[21] = (1u << 25) + 1;
        eob(&S.ac[0]);
        r = syn_run(&oe);
        CHECK(ok, oe == DCTVOL_E_HEADER, "step 2^25 + 1: %s\n", dctvol_strerror(oe));
        n += 4;
    }
    print_message("coded data limits: %u cases\n", n);
    assert_true(ok);
}

/* Tables: each variation of the standard ones must be rejected at open. */
static void test_table_limits(void **state)
{
    int ok = 1, oe, r;
    unsigned k, n = 0;
    (void)state;
    g_bad = 0;
#define TABLE_CASE(what, change, want_open)                                                               \
    do {                                                                                                  \
        one_block(0);                                                                                     \
        eob(&S.ac[0]);                                                                                    \
        change;                                                                                           \
        r = syn_run(&oe);                                                                                 \
        (void)r;                                                                                          \
        CHECK(ok, oe == (want_open), "%s: open %s, want %s\n", what, dctvol_strerror(oe),                 \
              dctvol_strerror(want_open));                                                                \
        n++;                                                                                              \
    } while (0)

    TABLE_CASE("standard tables", (void)0, 0);
    TABLE_CASE("DC: no codes", (S.dcc[4] = 0, S.ndc = 1), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: no codes", (S.acc[8] = 0, S.nac = 1), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: counts need more symbols than listed", S.dcc[4] = 26, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: fewer counted than listed", S.dcc[4] = 24, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: fewer counted than listed", S.acc[8] = (uint16_t)(S.nac - 1), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: 3 codes of length 1", (S.dcc[4] = 0, S.dcc[0] = 3, S.ndc = 3), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: 2 of length 1 and 1 of length 2", (S.dcc[4] = 0, S.dcc[0] = 2, S.dcc[1] = 1, S.ndc = 3),
               DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: 33 codes of length 5", (S.dcc[4] = 33, S.ndc = 33), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: 513 codes of length 9", (S.acc[8] = 513, S.nac = 513), DCTVOL_E_HUFF_TABLE);
    {
        /* one code of each length 1..15 and 2 or 3 of length 16: complete, overfull */
        unsigned l;
        for (l = 2; l <= 3; l++) {
            one_block(0);
            eob(&S.ac[0]);
            memset(S.dcc, 0, sizeof S.dcc);
            for (k = 0; k < 15; k++)
                S.dcc[k] = 1;
            S.dcc[15] = (uint16_t)l;
            S.ndc = 15 + l;
            for (k = 0; k < S.ndc; k++)
                S.dcs[k] = (uint16_t)k;
            r = syn_run(&oe);
            CHECK(ok, oe == (l == 2 ? 0 : DCTVOL_E_HUFF_TABLE), "DC: lengths 1..15 and %u of 16: %s\n", l,
                  dctvol_strerror(oe));
            n++;
        }
    }
    TABLE_CASE("DC: symbols not increasing", (S.dcs[3] = 5, S.dcs[5] = 3), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: a duplicate", S.dcs[3] = 2, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: a duplicate across lengths",
               (S.dcc[4] = 24, S.dcc[5] = 1, S.dcs[24] = 0), DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: symbols not increasing", (S.acs[10] = S.acs[11], S.acs[11] = S.acs[9]), DCTVOL_E_HUFF_TABLE);
    for (k = 25; k < 32; k++)
        TABLE_CASE("DC: a size of 25..31", S.dcs[24] = (uint16_t)k, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: symbol 32", S.dcs[24] = 32, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("DC: symbol 65535", S.dcs[24] = 65535, DCTVOL_E_HUFF_TABLE);
    /* AC: the last symbol (run 15, size 24 = 0x1F8) replaced by forbidden ones,
     * all above the one before it (0x1F7) */
    for (k = 25; k < 32; k++)
        TABLE_CASE("AC: run 15 with a size of 25..31", S.acs[S.nac - 1] = (uint16_t)(0x1E0 | k),
                   DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: symbol 512", S.acs[S.nac - 1] = 512, DCTVOL_E_HUFF_TABLE);
    TABLE_CASE("AC: symbol 65535", S.acs[S.nac - 1] = 65535, DCTVOL_E_HUFF_TABLE);
    {
        /* run r > 0 with size 0 (other than ZRL): in place of (r, 1) */
        unsigned run;
        for (run = 1; run < 15; run++)
            TABLE_CASE("AC: (run 1..14, size 0)", S.acs[S.accode[(run << 5) | 1]] = (uint16_t)(run << 5),
                       DCTVOL_E_HUFF_TABLE);
        for (k = 25; k < 32; k++) /* run 0, size 25..31: in place of (0, 24), below (1, 1) */
            TABLE_CASE("AC: (run 0, size 25..31)", S.acs[S.accode[24]] = (uint16_t)k, DCTVOL_E_HUFF_TABLE);
    }
#undef TABLE_CASE
    print_message("Huffman table limits: %u cases\n", n);
    assert_true(ok);
}

/*
 * I/O errors take precedence over what the decoder makes of the bytes it
 * did not get: an AC table whose all-zero code is ZRL (code 0), a read of
 * the AC segment failing. The bit reader shifts in zero bits after the
 * failure, which decode as 32 ZRLs, a run past the end of the block: the
 * result must still be the read's error, not DCTVOL_E_OVERRUN.
 */
typedef struct failsrc {
    const uint8_t *data;
    size_t size;
    uint64_t fail_from; /* reads at or past this offset fail */
    int code;
} failsrc;

static int failsrc_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    failsrc *s = (failsrc *)ctx;
    if (off + len > s->fail_from)
        return s->code;
    if (off > s->size || len > s->size - off)
        return DCTVOL_E_EOF;
    memcpy(dst, s->data + off, len);
    return 0;
}

static void test_io_error_precedence(void **state)
{
    static const int codes[3] = {DCTVOL_E_IO, DCTVOL_E_EOF, -1000};
    int ok = 1;
    unsigned k;
    (void)state;
    g_bad = 0;
    syn_init(&S, 8, 8, 8);
    /* AC: ZRL "0", EOB "10", (0, 1) "11" */
    memset(S.acc, 0, sizeof S.acc);
    S.acc[0] = 1;
    S.acc[1] = 2;
    S.acs[0] = 0x1E0;
    S.acs[1] = 0x000;
    S.acs[2] = 0x001;
    S.nac = 3;
    dc(&S.dc[0], 0);
    put(&S.ac[0], 2, 2); /* EOB */
    for (k = 0; k < 3; k++) {
        size_t size;
        uint8_t *f = syn_build(&S, &size);
        failsrc fs;
        dctvol_source src;
        dctvol_mb_info mi;
        int r;
        fs.data = f;
        fs.size = size;
        fs.fail_from = UINT64_MAX;
        fs.code = codes[k];
        src.ctx = &fs;
        src.read = failsrc_read;
        src.size = size;
        assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
        assert_int_equal(dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf), 0);
        assert_int_equal(dctvol_mb_info_get(&dec, 0, &mi), 0);
        fs.fail_from = mi.ac_offset; /* the AC segment only */
        r = dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf);
        CHECK(ok, r == codes[k], "AC read failing with %d (%s): decode gives %d (%s)\n", codes[k],
              dctvol_strerror(codes[k]), r, dctvol_strerror(r));
        r = dctvol_mb_block_stats(&dec, 0, stbuf, DCTVOL_MB_BLOCKS);
        CHECK(ok, r == codes[k], "AC read failing with %d (%s): block stats give %d (%s)\n", codes[k],
              dctvol_strerror(codes[k]), r, dctvol_strerror(r));
        /* truncated inside the AC segment, size unknown: the source's EOF */
        if (codes[k] == DCTVOL_E_EOF) {
            dctvol_mem_reader mem;
            r = open_mem(f, size - 1, 0, &mem);
            if (r == 0)
                r = dctvol_decode_mb(&dec, 0, mbbuf, sizeof mbbuf);
            CHECK(ok, r == DCTVOL_E_EOF, "file cut in its AC segment, size unknown: %s\n", dctvol_strerror(r));
        }
        free(f);
    }
    assert_true(ok);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mutations),     cmocka_unit_test(test_header_limits),
        cmocka_unit_test(test_entry_limits),  cmocka_unit_test(test_coded_limits),
        cmocka_unit_test(test_table_limits),  cmocka_unit_test(test_io_error_precedence),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
