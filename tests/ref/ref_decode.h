/*
 * ref_decode.h - a second .dcv decoder, written from docs/FORMAT.md alone.
 *
 * It shares no code and no header with lib/: its CRC, its Huffman decoder,
 * its zigzag table, its inverse transform (the normative integer IDCT of
 * FORMAT.md section 6, computed as the three matrix products the text
 * defines, not through the library's flow graph) and its partition are its
 * own, each the plainest reading of the text, and so is its decoding of the
 * residual layer of 1.2 and 2.2 files (section 14). It reads both majors,
 * format 1 (overlapping macro-blocks) and format 2 (no overlap), taking the
 * partition from the major. It is slow on purpose: clear
 * before fast. tests/test_refdec.c and tests/test_residual.c hold it against
 * the library bit for bit and on what it rejects, fuzz/fuzz_refdec.c on
 * mutated files; build/tests/ref_decode is its command line.
 *
 * It checks everything the text makes checkable from the whole file,
 * including what a one-macro-block decoder cannot see: that the segments
 * are laid out one after another in macro-block order (section 1), that
 * every index entry's [vmin, vmax] is exactly the range its macro-block
 * decodes to (section 4), and that nothing follows the last part.
 */
#ifndef REF_DECODE_H
#define REF_DECODE_H

#include <stddef.h>
#include <stdint.h>

typedef struct ref_volume {
    uint32_t dims[3];
    unsigned type;  /* 1 u8, 2 u16, 3 i16 */
    unsigned bits;
    unsigned major; /* format major version: 1 or 2 (the partition of section 3) */
    unsigned minor; /* format minor version */
    int32_t *vox;   /* dims[0] * dims[1] * dims[2] values, x fastest (malloc) */
} ref_volume;

/*
 * Decode the whole file f[0..size) into v. Returns 0, or a non-zero
 * REF_E_* naming the first rule broken, with a one-line reason in
 * why[0..why_len) (why may be NULL). v->vox is freed on error.
 */
int ref_decode(const uint8_t *f, size_t size, ref_volume *v, char *why, size_t why_len);
void ref_volume_free(ref_volume *v);

/* The classes of broken rules (the tests compare them with the library's codes). */
enum {
    REF_OK = 0,
    REF_E_EOF = 1,     /* the file is shorter than its parts */
    REF_E_MAGIC,       /* magic or major version */
    REF_E_HEADER,      /* a header field, header CRC */
    REF_E_TABLE,       /* a Huffman table, tables CRC */
    REF_E_INDEX,       /* an index entry field or its CRC, segment placement */
    REF_E_CRC,         /* a segment CRC */
    REF_E_CODE,        /* coded data: code words, runs, coefficient bounds, segment sizes */
    REF_E_SYNTAX,      /* coded data: padding bits, a ZRL with no value after it */
    REF_E_RANGE,       /* an index entry's [vmin, vmax] is not the decoded range */
    REF_E_TRAILING,    /* bytes after the last part */
    REF_E_GEOMETRY,    /* the geometry block of a 1.1 file */
    REF_E_RESIDUAL,    /* the residual header of a 1.2 file */
    REF_E_NOMEM
};

/* The normative inverse transform of FORMAT.md section 6 on one block:
 * F[(k*8 + j)*8 + i] to the level-shifted, clamped values v[(n*8 + m)*8 + l]. */
void ref_idct(const int32_t F[512], int32_t v[512], unsigned bits);

#endif
