/*
 * util.h - helpers shared by the tests: volumes made in code, encoding to
 * memory, whole-volume decoding, a counting/failing source.
 */
#ifndef DCTVOL_TEST_UTIL_H
#define DCTVOL_TEST_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"

enum vol_kind { VOL_CONST, VOL_RAMP, VOL_CHECKER, VOL_IMPULSE, VOL_NOISE, VOL_PHANTOM, VOL_SMOOTH };

/* A volume in memory, voxels as int32 (whatever the type), x fastest. */
typedef struct tvol {
    uint32_t dims[3];
    unsigned type, bits;
    unsigned qbits; /* dctvol_enc_params.qbits for t_encode (0: bits) */
    unsigned major; /* the format the t_encode* helpers write (0: DCTVOL_FORMAT_MAJOR) */
    int32_t *v;
} tvol;

/* Deterministic PRNG (xorshift64*). */
uint64_t t_rand(uint64_t *state);

/* Make a volume of a kind; for VOL_CONST 'param' is the value. */
void tvol_make(tvol *t, enum vol_kind kind, uint32_t x, uint32_t y, uint32_t z, unsigned type,
               unsigned bits, int64_t param);
void tvol_free(tvol *t);
int32_t tvol_min_value(const tvol *t);
int32_t tvol_max_value(const tvol *t);

/* Encode t at scale s into a malloc'd buffer; returns 0 or an error. */
int t_encode(const tvol *t, double s, uint8_t **out, size_t *out_size, dctvol_enc_stats *st);
/* The same with a voxel spacing (NULL: 1, 1, 1). */
int t_encode_sp(const tvol *t, const float spacing[3], double s, uint8_t **out, size_t *out_size,
                dctvol_enc_stats *st);

/* Encode through any slice reader (ctx only read) into a malloc'd buffer;
 * the encoder's memory from malloc, so it may run in several threads. */
int t_encode_slices(const dctvol_enc_params *p, dctvol_slices_fn read_slices, const void *ctx,
                    uint8_t **out, size_t *out_size, dctvol_enc_stats *st);

/* Decode a whole file into a malloc'd int32 volume, each voxel from its
 * owning macro-block. Returns 0 or an error. */
/* t's volume with a geometry block (g NULL: none), by dctvol_encode_ex
 * (threads 0) or dctvol_encode_mt_ex, into a malloc'd buffer. */
int t_encode_geom(const tvol *t, double s, const dctvol_geometry *g, unsigned threads, uint8_t **out,
                  size_t *out_size);
/* The same quantized as tune says (dctvol_encode_tuned / dctvol_encode_mt_tuned). */
int t_encode_tuned(const tvol *t, double s, const dctvol_enc_tuning *tune, const dctvol_geometry *g,
                   unsigned threads, uint8_t **out, size_t *out_size);
int t_decode_all(const uint8_t *file, size_t size, int32_t **out, dctvol_info *info);
/* malloc and free as a dctvol_allocator. */
void t_malloc_allocator(dctvol_allocator *a);
/* The slice reader of t (a tvol *) for dctvol_encoder_io.read_slices. */
int t_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);
/* Append the residual layer of t at max_error to the file (*file, *size: malloc'd, grown);
 * *added (may be NULL) gets the bytes added. */
int t_residual(const tvol *t, uint32_t max_error, uint8_t **file, size_t *size, uint64_t *added);
/* The same by dctvol_residual_append_mt on threads threads (0: dctvol_residual_append). */
int t_residual_mt(const tvol *t, uint32_t max_error, unsigned threads, uint8_t **file, size_t *size, uint64_t *added);
/* t_decode_all through dctvol_decode_mb_exact (the residual layer applied when the file has one). */
int t_decode_exact(const uint8_t *file, size_t size, int32_t **out, dctvol_info *info);

/* A memory source that logs reads and can fail. */
typedef struct t_source {
    const uint8_t *data;
    size_t size;
    unsigned calls;
    uint64_t bytes;
    unsigned fail_at;         /* 1-based call number that fails; 0 never */
    int short_read;           /* failing call returns EOF instead of IO */
    unsigned nlog;
    uint64_t log_off[64];
    size_t log_len[64];
} t_source;
int t_source_read(void *ctx, uint64_t off, void *dst, size_t len);
void t_source_init(t_source *ts, dctvol_source *src, const uint8_t *data, size_t size);

/* n voxels of a storage type as the bytes of a raw file (little-endian,
 * whatever the host) into out (n bytes for u8, 2 n else). */
void t_le_bytes(const int32_t *v, size_t n, unsigned type, uint8_t *out);
/* Element i of a buffer of the storage type as int32; voxel (x, y, z) of a
 * decoded macro-block buffer (32^3, storage type of info). */
int32_t t_value(const void *buf, unsigned type, size_t i);
int32_t t_mb_voxel(const void *buf, unsigned type, unsigned x, unsigned y, unsigned z);
/* The cells macro-block mi owns at level 1..3 (dctvol_level_owned on each
 * axis) as the box g0, n of dctvol_decode_mb_level; 0 if it owns none. */
int t_level_box(const dctvol_info *in, const dctvol_mb_info *mi, unsigned level, uint32_t g0[3], uint32_t n[3]);

/* Rewrite the header CRC / tables CRC / an index entry CRC after a patch. */
void t_fix_header_crc(uint8_t *file);
void t_fix_tables_crc(uint8_t *file);
void t_fix_entry_crc(uint8_t *file, uint32_t mb);

#endif
