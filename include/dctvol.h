/*
 * dctvol.h - block 3D-DCT compression of scalar volumes, decodable one
 * 32x32x32 macro-block at a time with fixed-size memory.
 *
 * The scheme is Yeo and Liu, "Volume Rendering of DCT-Based Compressed 3D
 * Scalar Data", IEEE TVCG 1(1), 1995: 8x8x8 DCT blocks grouped into
 * overlapping 32^3 macro-blocks (the 3-space-filling arrangement of their
 * Section VI), JPEG-like quantization, zigzag, run-length and Huffman coding
 * (Section III). docs/FORMAT.md specifies the file format.
 *
 * Conventions
 *  - Every function that can fail returns int: 0 (DCTVOL_OK) on success or a
 *    negative DCTVOL_E_* code; dctvol_strerror() names it. Results go through
 *    out-parameters.
 *  - The decoder never allocates: dctvol_decoder is a complete type of fixed
 *    size that the caller places (static, stack, heap). The encoder takes a
 *    caller buffer or caller allocator hooks.
 *  - Input and output go through callbacks whose context pointer comes first.
 *    A callback returns 0 only when it did all that was asked.
 *  - This header needs only <stdint.h> and <stddef.h>. FILE* and file
 *    descriptor helpers are in dctvol_stdio.h.
 *  - Thread safety (tests/test_threads.c checks it under ThreadSanitizer,
 *    `make tsan`):
 *    . The library has no global mutable state: no writable static data, no
 *      lazy initialisation (the x86-64 AVX2 and AVX-512 choices read the CPU
 *      model the C runtime sets up before main). Every function is reentrant;
 *      dctvol_strerror() and dctvol_version() return constants.
 *    . One object, one thread at a time: a dctvol_decoder, a dctvol_renderer,
 *      a tile's buffer and a dctvol_mem_writer are changed by the calls that
 *      take them, so each needs its own thread or an external lock.
 *      dctvol_render_mb() and dctvol_render() use the decoder they are given
 *      for the duration of the call: the renderer and that decoder are both
 *      busy. The renderer keeps no pointer to the decoder, so several
 *      renderers may use one decoder in turn.
 *    . Shared read-only, between any number of threads: the bytes of a file
 *      in memory and ONE dctvol_mem_reader over them (dctvol_mem_read only
 *      reads it); a dctvol_source whose read callback is thread-safe, e.g.
 *      dctvol_fd_read on ONE descriptor (pread), but not dctvol_file_read on
 *      one FILE*; the const structs given to open and init (dctvol_limits,
 *      dctvol_info, camera, transfer function, options), which are only read
 *      during the call and not kept. Results are plain values.
 *    . Encoders: concurrent dctvol_encode() calls are independent when each
 *      has its own workspace (or allocator hooks that are thread-safe, such
 *      as malloc) and its own output; their input context may be shared if
 *      the slice callback only reads it (dctvol_phantom, dctvol_mem_volume).
 *      dctvol_encode_mt() (dctvol_thread.h) runs one encode on several
 *      threads and says from which threads it calls the callbacks.
 */
#ifndef DCTVOL_H
#define DCTVOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- export macro -------------------------------------------------------- */

/*
 * DCTVOL_API marks every public function and object. The shared library is
 * compiled with -fvisibility=hidden (and DCTVOL_BUILD), so these are all it
 * exports; the dctvol__* internals stay hidden. Under _WIN32 define
 * DCTVOL_SHARED when using (or building, with DCTVOL_BUILD) a DLL (untested).
 * A user may predefine DCTVOL_API (e.g. empty) to override all of this.
 * An installed libdctvol (make install, docs/LINKING.md) is always the
 * default configuration: a program linking it must not define
 * DCTVOL_IO_BUF, DCTVOL_HUFF_LUT_BITS or DCTVOL_NO_FLOAT, which change the
 * sizes of dctvol_decoder and dctvol_renderer (build from source for those).
 */
#ifndef DCTVOL_API
#if defined(_WIN32) && defined(DCTVOL_SHARED)
#ifdef DCTVOL_BUILD
#define DCTVOL_API __declspec(dllexport)
#else
#define DCTVOL_API __declspec(dllimport)
#endif
#elif defined(__GNUC__)
#define DCTVOL_API __attribute__((visibility("default")))
#else
#define DCTVOL_API
#endif
#endif

/* ---- versions ---------------------------------------------------------- */

#define DCTVOL_VERSION_MAJOR 2
#define DCTVOL_VERSION_MINOR 3
#define DCTVOL_VERSION_PATCH 0
#define DCTVOL_VERSION_STRING "2.3.0"
#define DCTVOL_VERSION_NUMBER \
    (DCTVOL_VERSION_MAJOR * 10000 + DCTVOL_VERSION_MINOR * 100 + DCTVOL_VERSION_PATCH)

/* Library version, DCTVOL_VERSION_NUMBER of the compiled library. */
DCTVOL_API unsigned dctvol_version(void);

/* Version of the .dcv file format: the decoder accepts majors
 * DCTVOL_FORMAT_MAJOR .. DCTVOL_FORMAT_MAJOR_MAX and any minor of them. The
 * encoder writes DCTVOL_FORMAT_MAJOR unless told otherwise
 * (dctvol_encode_format), minor 1 when it writes a geometry block
 * (dctvol_encode_ex), else minor 0, the same bytes as before 1.1. Format 2
 * (since 2.3.0) is format 1 with every voxel coded once (no overlap). */
#define DCTVOL_FORMAT_MAJOR 1
#define DCTVOL_FORMAT_MINOR 1
#define DCTVOL_FORMAT_MAJOR_MAX 2

/* ---- geometry constants (fixed by the format) ---------------------------- */

#define DCTVOL_BLOCK 8              /* DCT block edge */
#define DCTVOL_BLOCK_VOXELS 512     /* 8^3 */
#define DCTVOL_MB 32                /* macro-block edge (largest) */
#define DCTVOL_MB_OVERLAP 3         /* layers shared by neighbours (eq. 10) */
#define DCTVOL_MB_STRIDE 29         /* DCTVOL_MB - DCTVOL_MB_OVERLAP */
#define DCTVOL_MB_VOXELS 32768      /* 32^3: size of a decode buffer, in voxels */
#define DCTVOL_MB_BLOCKS 64         /* 8^3 blocks in a full macro-block */
#define DCTVOL_QPLANES 22           /* zigzag planes c = i+j+k = 0..21 (Table I) */
#define DCTVOL_QSTEP_ONE 256        /* quantization steps are stored in 1/256 */
#define DCTVOL_QSTEP_MAX (1u << 25) /* largest step, in 1/256 */

/* Voxel storage types. */
#define DCTVOL_U8 1
#define DCTVOL_U16 2
#define DCTVOL_I16 3

/* ---- compile-time knobs --------------------------------------------------- */

/* Bytes of coded data the decoder buffers per read call (>= 1024). Larger
 * values mean fewer read calls per macro-block (one per segment when a
 * segment fits). */
#ifndef DCTVOL_IO_BUF
#define DCTVOL_IO_BUF 16384
#endif
#if DCTVOL_IO_BUF < 1024
#error "DCTVOL_IO_BUF must be at least 1024"
#endif

/* Bits of the first-level Huffman decode look-up table (8..12). */
#ifndef DCTVOL_HUFF_LUT_BITS
#define DCTVOL_HUFF_LUT_BITS 10
#endif
#if DCTVOL_HUFF_LUT_BITS < 8 || DCTVOL_HUFF_LUT_BITS > 12
#error "DCTVOL_HUFF_LUT_BITS must be in 8..12"
#endif

/* ---- limits ----------------------------------------------------------------- */

#define DCTVOL_MAX_DIM 16777216u    /* 2^24 voxels per axis at most */
#define DCTVOL_MAX_MB 0x7fffffffu   /* macro-blocks per file at most */
#define DCTVOL_MAX_SIZE 24          /* largest amplitude size (bits) of any symbol */
#define DCTVOL_AC_SYMBOLS 512       /* AC alphabet: (run << 5) | size, run 0..15 */
#define DCTVOL_DC_SYMBOLS 32        /* DC alphabet: size 0..DCTVOL_MAX_SIZE */
#define DCTVOL_HUFF_MAXLEN 16       /* longest Huffman code */
#define DCTVOL_SCALE_MIN (1.0 / 64) /* accepted quantization scales */
#define DCTVOL_SCALE_MAX 1024.0

/* ---- errors ----------------------------------------------------------------- */

#define DCTVOL_ERROR_LIST(X)                                                            \
    X(DCTVOL_OK, 0, "success")                                                           \
    X(DCTVOL_E_ARG, -1, "invalid argument")                                              \
    X(DCTVOL_E_IO, -2, "I/O error in a callback")                                        \
    X(DCTVOL_E_EOF, -3, "unexpected end of data (truncated file)")                       \
    X(DCTVOL_E_MAGIC, -4, "not a dctvol file (bad magic number)")                        \
    X(DCTVOL_E_VERSION, -5, "unsupported format version")                                \
    X(DCTVOL_E_HEADER, -6, "invalid header field")                                       \
    X(DCTVOL_E_DIMS, -7, "dimensions out of range or too large")                         \
    X(DCTVOL_E_HEADER_CRC, -8, "header checksum mismatch")                               \
    X(DCTVOL_E_HUFF_TABLE, -9, "invalid Huffman table")                                  \
    X(DCTVOL_E_INDEX, -10, "invalid index entry")                                        \
    X(DCTVOL_E_INDEX_CRC, -11, "index entry checksum mismatch")                          \
    X(DCTVOL_E_RANGE, -12, "offset or length outside the file")                          \
    X(DCTVOL_E_CRC, -13, "macro-block checksum mismatch (corrupt data)")                 \
    X(DCTVOL_E_HUFF_CODE, -14, "invalid Huffman code in coded data")                     \
    X(DCTVOL_E_OVERRUN, -15, "coefficients run past the end of a block")                 \
    X(DCTVOL_E_COEF, -16, "coefficient out of range for the bit depth")                  \
    X(DCTVOL_E_SEGMENT, -17, "coded segment ends early or has trailing bytes")           \
    X(DCTVOL_E_MB, -18, "macro-block number out of range")                               \
    X(DCTVOL_E_STATE, -19, "object not opened, or unusable after an earlier error")     \
    X(DCTVOL_E_NOMEM, -20, "out of memory, or workspace too small")                      \
    X(DCTVOL_E_VOXEL, -21, "input voxel outside the declared bit depth")                 \
    X(DCTVOL_E_SCALE, -22, "quantization scale out of range")                            \
    X(DCTVOL_E_CANCELED, -23, "canceled by the progress callback")                       \
    X(DCTVOL_E_NOSPACE, -24, "output buffer too small")                                  \
    X(DCTVOL_E_LIMIT, -25, "file exceeds a limit set by the caller")                    \
    X(DCTVOL_E_TF, -26, "invalid transfer function")                                     \
    X(DCTVOL_E_GEOMETRY, -27, "invalid geometry block")                                  \
    X(DCTVOL_E_TRAILING, -28, "bytes after the end of the file")                         \
    X(DCTVOL_E_SYNTAX, -29, "coded data breaks a rule of the format (padding, ZRL)")                          \
    X(DCTVOL_E_RESIDUAL, -30, "invalid residual layer")

enum dctvol_error {
#define DCTVOL__ENUM(name, value, text) name = value,
    DCTVOL_ERROR_LIST(DCTVOL__ENUM)
#undef DCTVOL__ENUM
    DCTVOL_E_LAST = -30
};

/* A static string naming the code (never NULL; "unknown error" if unknown). */
DCTVOL_API const char *dctvol_strerror(int err);

/* ---- partition: eqs. 10, 12-14 and Section VI.C, one axis at a time -------- */

/* Macro-blocks along an axis of L voxels (L >= 1): max(1, ceil((L-3)/29)). */
DCTVOL_API uint32_t dctvol_mb_count(uint32_t L);
/* First global voxel of macro-block i (eq. 12 with r = 0): 29*i. */
DCTVOL_API uint32_t dctvol_mb_origin(uint32_t i);
/* Edge of macro-block i along the axis: the smallest multiple of 8 that covers
 * voxels origin..L-1, at most 32 (Section VI.C). */
DCTVOL_API uint32_t dctvol_mb_size(uint32_t L, uint32_t i);
/* eq. 12: global position of local voxel r of macro-block i. */
DCTVOL_API uint32_t dctvol_local_to_global(uint32_t i, uint32_t r);
/* eq. 13: the macro-block that owns global voxel x (x < L) and its local
 * index; a voxel useful to two macro-blocks belongs to the higher index. */
DCTVOL_API void dctvol_global_to_local(uint32_t L, uint32_t x, uint32_t *i, uint32_t *r);
/* eq. 14: global range [lo, hi] of the voxels owned by macro-block i. */
DCTVOL_API void dctvol_mb_owned(uint32_t L, uint32_t i, uint32_t *lo, uint32_t *hi);

/*
 * The same for either partition of the format (docs/FORMAT.md section 3),
 * named by its overlap: DCTVOL_MB_OVERLAP (format 1, the functions above)
 * or 0 (format 2: macro-block i at 32 i, every voxel coded once and owned
 * by the macro-block that holds it; any other value is taken as 3). A
 * file's overlap is dctvol_info_overlap(info). Since 2.3.0.
 */
DCTVOL_API uint32_t dctvol_part_count(uint32_t L, unsigned overlap);
DCTVOL_API uint32_t dctvol_part_origin(uint32_t i, unsigned overlap);
DCTVOL_API uint32_t dctvol_part_size(uint32_t L, uint32_t i, unsigned overlap);
DCTVOL_API void dctvol_part_owner(uint32_t L, uint32_t x, unsigned overlap, uint32_t *i, uint32_t *r);
DCTVOL_API void dctvol_part_owned(uint32_t L, uint32_t i, unsigned overlap, uint32_t *lo, uint32_t *hi);

/* ---- transforms on one 8x8x8 block ----------------------------------------- */
/*
 * Layout of a block: element (x, y, z), or coefficient (i, j, k) with i the
 * frequency along x, is at index (z*8 + y)*8 + x. The transforms are the
 * orthonormal 3D DCT-II of eq. 6-7 and its inverse. Voxel values are
 * level-shifted (centred on 0).
 */
DCTVOL_API void dctvol_fdct_double(const double in[512], double out[512]);
DCTVOL_API void dctvol_idct_double(const double in[512], double out[512]);

/*
 * Integer IDCT, the decoder's default: integer coefficients in, voxels out,
 * rounded to nearest and saturated to [-2^(bits-1), 2^(bits-1) - 1], for
 * bits in 1..16. Integer arithmetic only. Coefficients must satisfy
 * sum(coef^2) <= 2^(2*bits + 10), which any block of bits-bit data gives
 * after quantization; otherwise DCTVOL_E_COEF and out is not written.
 * docs/ACCURACY.md gives its accuracy against dctvol_idct_double.
 */
DCTVOL_API int dctvol_idct_fixed(const int32_t coef[512], int16_t out[512], unsigned bits);

/* Faster, less precise variant with the same contract. NOT IEEE 1180-
 * conformant: outside the 1180 limits at every depth where it differs from
 * dctvol_idct_fixed (bits 1..12; peak error 3 at 12 bits); from 13 bits on it
 * is dctvol_idct_fixed. docs/ACCURACY.md gives its error at every depth. */
DCTVOL_API int dctvol_idct_fast(const int32_t coef[512], int16_t out[512], unsigned bits);

/* ---- zigzag and quantization (Section III.A) -------------------------------- */

/* Natural index (k*8+j)*8+i of the n-th coefficient in 3D zigzag order. */
DCTVOL_API extern const uint16_t dctvol_zigzag[512];
/* Table I: step q(c) for c = i+j+k = 0..21. */
DCTVOL_API extern const uint8_t dctvol_qtable[DCTVOL_QPLANES];

/* ---- I/O callbacks ------------------------------------------------------------ */

/*
 * Positional read: copy len bytes at offset into dst. Return 0 when all len
 * bytes were delivered, DCTVOL_E_EOF when the source ends before
 * offset + len, any other negative code for an I/O error.
 */
typedef int (*dctvol_read_fn)(void *ctx, uint64_t offset, void *dst, size_t len);

typedef struct dctvol_source {
    void *ctx;
    dctvol_read_fn read;
    uint64_t size;  /* total bytes when known (checked against the header), 0 if not */
} dctvol_source;

/* Positional write: store len bytes at offset. 0 on success. */
typedef int (*dctvol_write_fn)(void *ctx, uint64_t offset, const void *src, size_t len);

/*
 * Slice reader for the encoder: deliver nz whole slices starting at slice z
 * (each dims[0]*dims[1] voxels, x fastest, in the storage type, host byte
 * order) into dst. The encoder reads the volume two or three times (once
 * per pass); each pass starts at z = 0 and each request starts where the
 * previous one ended, so a reader may stream (e.g. restart a gzip stream
 * when z is 0 again).
 */
typedef int (*dctvol_slices_fn)(void *ctx, uint32_t z, uint32_t nz, void *dst);

/* Progress: fraction of the job done, 0..1. A non-zero return cancels. */
typedef int (*dctvol_progress_fn)(void *ctx, double fraction);

/* Ready-made memory callbacks. */
typedef struct dctvol_mem_reader {
    const uint8_t *data;
    size_t size;
} dctvol_mem_reader;
DCTVOL_API int dctvol_mem_read(void *ctx, uint64_t offset, void *dst, size_t len);
/* Fill src to read from memory through m (both must outlive the use). */
DCTVOL_API void dctvol_source_memory(dctvol_source *src, dctvol_mem_reader *m, const void *data, size_t size);

typedef struct dctvol_mem_writer {
    uint8_t *data;    /* caller buffer */
    size_t capacity;
    size_t size;      /* highest offset written so far */
} dctvol_mem_writer;
/* Writes into data[0..capacity); DCTVOL_E_NOSPACE beyond it. */
DCTVOL_API int dctvol_mem_write(void *ctx, uint64_t offset, const void *src, size_t len);

typedef struct dctvol_mem_volume {
    const void *voxels;   /* dims[0]*dims[1]*dims[2] voxels, x fastest */
    uint32_t dims[3];
    unsigned type;        /* DCTVOL_U8, DCTVOL_U16, DCTVOL_I16 */
} dctvol_mem_volume;
DCTVOL_API int dctvol_mem_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);

/*
 * Built-in test volume: the 3D Shepp-Logan head phantom (the ten
 * ellipsoids of the usual 3D extension of Kak and Slaney's Table 3.1, with
 * Toft's "modified" densities so that the inner structures stay visible at
 * 8 bits), sampled procedurally slice by slice and scaled to the bit depth:
 * background at the type's minimum (0, or -2^(bits-1) for i16), skull at
 * the maximum. A dctvol_slices_fn; ctx is a dctvol_phantom. Uses floating
 * point (encoder side only).
 */
typedef struct dctvol_phantom {
    uint32_t dims[3];
    unsigned type;       /* DCTVOL_U8, DCTVOL_U16, DCTVOL_I16 */
    unsigned bits;       /* 0 = the whole type */
} dctvol_phantom;
DCTVOL_API int dctvol_phantom_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);

/*
 * Built-in CT-like test volume: a head of nested ellipsoid shells (skin,
 * fat, skull, grey and white matter) with ventricles, a lesion, three
 * contrast-filled vessels and a hollow bone rod along the axes, in
 * Hounsfield units (air -1000, water 0) stored as HU + 1024 at 12 bits
 * (scaled by (2^bits - 1) / 4095 at other depths; offset by -2^(bits-1)
 * for i16), plus uniform noise of +-noise HU from an integer hash of the
 * voxel's (x, y, z) and seed, so any slab order gives the same voxels.
 * lib/phantom.c gives the geometry. A dctvol_slices_fn; ctx is a
 * dctvol_ct_phantom (zero fields but dims and type mean default). Uses
 * floating point (encoder side only).
 */
#define DCTVOL_CT_NOISE 20 /* default noise amplitude, HU */
typedef struct dctvol_ct_phantom {
    uint32_t dims[3];
    unsigned type;       /* DCTVOL_U8, DCTVOL_U16, DCTVOL_I16 */
    unsigned bits;       /* 0 = the whole type */
    int noise;           /* amplitude in HU: 0 = DCTVOL_CT_NOISE, < 0 = none */
    uint32_t seed;       /* of the noise */
} dctvol_ct_phantom;
DCTVOL_API int dctvol_ct_phantom_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);

/* ---- encoder --------------------------------------------------------------- */

typedef struct dctvol_allocator {
    void *ctx;
    void *(*alloc)(void *ctx, size_t size);
    void (*free)(void *ctx, void *ptr);
} dctvol_allocator;

/* Zero means default for every field but dims and type. */
typedef struct dctvol_enc_params {
    uint32_t dims[3];     /* X, Y, Z in voxels, each 1..DCTVOL_MAX_DIM */
    unsigned type;        /* DCTVOL_U8, DCTVOL_U16 or DCTVOL_I16 */
    unsigned bits;        /* bits used, 1..8 or 1..16; 0 = the whole type */
    float spacing[3];     /* voxel spacing; 0 = 1 */
    double scale;         /* s of eq. 8, DCTVOL_SCALE_MIN..MAX; 0 = 1 */
    unsigned qbits;       /* the bit depth the steps are made for: step(c) =
                             s * Table I(c) * 2^(qbits - 12), Table I being the
                             paper's, for its 12-bit data. 0 = bits used, so s
                             means the same quality at every depth; 12 = Table
                             I's absolute steps at any depth. 0 or
                             bits - 4 .. 16 */
} dctvol_enc_params;

typedef struct dctvol_encoder_io {
    void *in_ctx;
    dctvol_slices_fn read_slices;
    void *out_ctx;
    dctvol_write_fn write;           /* may be NULL: measure only, write nothing */
    void *progress_ctx;
    dctvol_progress_fn progress;     /* may be NULL */
    void *workspace;                 /* caller memory, or NULL to use alloc */
    size_t workspace_size;           /* >= dctvol_encoder_workspace_size() */
    dctvol_allocator alloc;          /* used when workspace is NULL; NULL alloc = none */
} dctvol_encoder_io;

/* What the encoder measured, over every voxel of the volume exactly once. */
typedef struct dctvol_enc_stats {
    uint64_t file_size;       /* bytes of the .dcv */
    uint64_t header_bytes;    /* header and Huffman tables */
    uint64_t index_bytes;
    uint64_t dc_bytes;        /* DC section */
    uint64_t ac_bytes;        /* AC sections */
    uint64_t voxels;          /* dims[0]*dims[1]*dims[2] */
    uint64_t blocks;          /* 8^3 blocks coded (all macro-blocks) */
    uint64_t zero_ac_blocks;  /* blocks whose quantized AC are all zero */
    uint32_t macroblocks;
    uint32_t max_dc_size;     /* largest DC-difference size symbol used */
    uint32_t max_ac_size;     /* largest AC amplitude size used */
    uint32_t max_mb_bytes;    /* largest coded macro-block (DC + AC) */
    double sum_sq;            /* sum of x^2 (x as stored, not level-shifted) */
    double err_sq;            /* sum of (x - x')^2 */
    uint32_t max_err;         /* max |x - x'| */
    double snr_db;            /* eq. 19 (infinite when exact) */
    double psnr_db;           /* peak 2^bits - 1 */
} dctvol_enc_stats;

/* Workspace bytes dctvol_encode() needs for these parameters (0 if invalid).
 * It grows with dims[0]*dims[1], not with dims[2]. */
DCTVOL_API size_t dctvol_encoder_workspace_size(const dctvol_enc_params *p);

/* Largest possible .dcv size for these parameters (0 if invalid). */
DCTVOL_API uint64_t dctvol_compress_bound(const dctvol_enc_params *p);

/*
 * Compress a volume: three passes over the input (symbol statistics, DC
 * section sizes, coding), writing the file through io->write. stats may be
 * NULL. Returns 0 or a DCTVOL_E_* code; on error the output is incomplete.
 */
DCTVOL_API int dctvol_encode(const dctvol_enc_params *p, const dctvol_encoder_io *io,
                             dctvol_enc_stats *stats);

/* ---- where the voxels are, what their values mean (format 1.1) ------------- */

#define DCTVOL_SPACE_NONE 0 /* storage axes only: no patient or scanner space */
#define DCTVOL_SPACE_LPS 1  /* DICOM patient space: +x left, +y posterior, +z superior */
#define DCTVOL_SPACE_RAS 2  /* +x right, +y anterior, +z superior (NIfTI, 3D Slicer) */
#define DCTVOL_GEOMETRY_BYTES 160 /* the geometry block after the AC section */

/*
 * The volume in world space and its values in physical units. Voxel
 * (i, j, k) has its centre at origin + i s0 d[0] + j s1 d[1] + k s2 d[2]
 * (s the spacing of dctvol_info, d = direction, rows of unit vectors, in
 * the space's axes, millimetres); a stored value v means slope v +
 * intercept in unit (e.g. "HU").
 */
typedef struct dctvol_geometry {
    unsigned space;          /* DCTVOL_SPACE_* */
    double origin[3];        /* finite, |.| <= 1e12 */
    double direction[3][3];  /* direction[a]: axis a; unit length within 1e-6, |det| >= 1e-3 */
    double slope, intercept; /* finite, 1e-30 <= |slope| <= 1e30, |intercept| <= 1e30 */
    char unit[16];           /* printable ASCII, NUL-terminated (at most 15 characters) */
} dctvol_geometry;

/* Space none, origin 0, identity directions, slope 1, intercept 0, no unit:
 * what a file without a geometry block (format 1.0) means. */
DCTVOL_API void dctvol_geometry_default(dctvol_geometry *g);

/* 0 if g holds what a geometry block may hold, else DCTVOL_E_GEOMETRY. */
DCTVOL_API int dctvol_geometry_check(const dctvol_geometry *g);

/*
 * dctvol_encode, with a geometry block (g not NULL): the file is format 1.1,
 * the block (DCTVOL_GEOMETRY_BYTES) right after the AC section, where
 * readers of 1.0 stop reading; the rest is the bytes dctvol_encode writes
 * but for the header's minor version and CRC. g NULL is dctvol_encode.
 * DCTVOL_E_GEOMETRY if dctvol_geometry_check fails. The file is at most
 * dctvol_compress_bound() + DCTVOL_GEOMETRY_BYTES bytes.
 */
DCTVOL_API int dctvol_encode_ex(const dctvol_enc_params *p, const dctvol_geometry *g, const dctvol_encoder_io *io,
                                dctvol_enc_stats *stats);

/*
 * How the encoder quantizes, beyond the paper (docs/ACCURACY.md "Quantization
 * profiles"). Any file it makes is an ordinary 1.0/1.1 file: every reader
 * decodes it, nothing in the format changes. All zero is the paper's coder
 * (what dctvol_encode does), which `make eval` holds to Table VII.
 *
 * steps: DCTVOL_STEPS_PAPER: step(c) = s * Table I(c) * 2^(qbits - 12);
 *        DCTVOL_STEPS_FLAT: step(c) = s * 16 * 2^(qbits - 12) on every plane
 *        c (Table I's DC step everywhere). The orthonormal DCT keeps squared
 *        errors (Parseval), so one step on every coefficient is what
 *        minimizes the mean squared error at a given rate; Table I's larger
 *        high-frequency steps weigh what the eye sees in 2D images.
 * dead_zone: 0..127, in 1/256 of a step: an AC coefficient f is quantized to
 *        sign(f) floor(|f| / step + 1/2 - dead_zone / 256) instead of rounded
 *        (halves away from zero), i.e. down by one where |f| / step lies
 *        less than dead_zone / 256 above a rounding boundary. Values near a
 *        boundary cost bits for little error (the coefficients are roughly
 *        Laplacian); the DC is always rounded.
 * DCTVOL_TUNING_MSE is the profile at the knee: flat steps, dead zone 51
 * (0.2 of a step).
 */
#define DCTVOL_STEPS_PAPER 0u
#define DCTVOL_STEPS_FLAT 1u
#define DCTVOL_DEAD_ZONE_MAX 127u
#define DCTVOL_DEAD_ZONE_MSE 51u
typedef struct dctvol_enc_tuning {
    unsigned steps;     /* DCTVOL_STEPS_PAPER or DCTVOL_STEPS_FLAT */
    unsigned dead_zone; /* 0 .. DCTVOL_DEAD_ZONE_MAX */
} dctvol_enc_tuning;

/* dctvol_encode_ex quantizing as t says (t NULL: the paper's coder, as
 * dctvol_encode_ex). DCTVOL_E_ARG if a field of t is out of range. */
DCTVOL_API int dctvol_encode_tuned(const dctvol_enc_params *p, const dctvol_enc_tuning *t, const dctvol_geometry *g,
                                   const dctvol_encoder_io *io, dctvol_enc_stats *stats);

/*
 * dctvol_encode_tuned writing format major: DCTVOL_FORMAT_MAJOR (1, the
 * paper's overlapping macro-blocks, what every dctvol release reads) or 2
 * (macro-blocks on a 32-voxel stride, every voxel coded once: 25-30% fewer
 * coded voxels; read by dctvol 2.3.0 and later; docs/FORMAT.md section 3).
 * Everything else (steps, tables, index, geometry, the residual layer) is
 * the same in both. DCTVOL_E_ARG for another major. Since 2.3.0.
 */
DCTVOL_API int dctvol_encode_format(const dctvol_enc_params *p, const dctvol_enc_tuning *t, unsigned major,
                                    const dctvol_geometry *g, const dctvol_encoder_io *io,
                                    dctvol_enc_stats *stats);

/* ---- decoder ---------------------------------------------------------------- */

/* Limits a caller may tighten for untrusted files; zero means no extra limit. */
typedef struct dctvol_limits {
    uint64_t max_voxels;      /* dims product */
    uint64_t max_file_size;
} dctvol_limits;

/* What the header says. */
typedef struct dctvol_info {
    uint32_t dims[3];
    unsigned type;            /* DCTVOL_U8, DCTVOL_U16, DCTVOL_I16 */
    unsigned bits;            /* bits used */
    float spacing[3];
    double scale;             /* s as given to the encoder (informative) */
    uint32_t qstep[DCTVOL_QPLANES]; /* steps actually used, in 1/256 */
    int32_t level_shift;      /* subtracted before the DCT */
    int32_t vmin, vmax;       /* range of a voxel of this type and bit depth */
    uint32_t mb_count[3];     /* macro-blocks per axis */
    uint32_t mb_total;
    uint64_t file_size;
    uint64_t index_offset;
    uint64_t dc_offset, dc_size;  /* DC section */
    uint64_t ac_offset, ac_size;  /* AC sections */
    unsigned format_major, format_minor;
} dctvol_info;

/* The overlap of the file's partition: 3 for format 1 (and NULL), 0 for
 * format 2. */
DCTVOL_API unsigned dctvol_info_overlap(const dctvol_info *in);

/* One macro-block, from its index entry. */
typedef struct dctvol_mb_info {
    uint32_t pos[3];          /* grid position */
    uint32_t origin[3];       /* global voxel of local (0,0,0) */
    uint32_t size[3];         /* 8, 16, 24 or 32 */
    uint32_t blocks;          /* 8^3 blocks: size[0]*size[1]*size[2]/512 */
    uint32_t own_lo[3], own_hi[3]; /* owned global voxels, inclusive (eq. 14) */
    uint64_t dc_offset, ac_offset; /* absolute file offsets */
    uint32_t dc_size, ac_size;     /* bytes */
    uint32_t dc_crc, ac_crc;       /* CRC-32 of each segment */
    int32_t vmin, vmax;       /* range of its reconstructed voxels */
} dctvol_mb_info;

/* Per 8^3 block statistics from the transform domain (no IDCT). Fixed point. */
typedef struct dctvol_block_stats {
    int32_t mean_q8;      /* eq. 16, in 1/256 voxel, level shift added back */
    uint32_t sd_q8;       /* eq. 18, in 1/256 voxel */
    int32_t lo, hi;       /* rigorous: every voxel the decoder outputs for this
                           * block lies in [lo, hi] (from the coefficient
                           * magnitudes and the IDCT's error bound) */
    uint16_t last_nz;     /* zigzag index of the last non-zero coefficient (0: DC only) */
    uint16_t reserved;
} dctvol_block_stats;

/* Huffman decode table: private, here so that the state has a fixed size. */
typedef struct dctvol__huff_table {
    uint16_t lut[1 << DCTVOL_HUFF_LUT_BITS]; /* (len << 9) | symbol; len 0 = longer code */
    int32_t maxcode[DCTVOL_HUFF_MAXLEN + 2]; /* largest code of each length, -1 if none */
    int32_t valoff[DCTVOL_HUFF_MAXLEN + 1];  /* symbol index offset of each length */
    uint16_t sym[DCTVOL_AC_SYMBOLS];         /* symbols in code order */
    uint16_t nsym;
    uint16_t max_symbol;                     /* alphabet size of this table */
} dctvol__huff_table;

/*
 * Decoder state. A complete type so the caller can place it; every field is
 * private. sizeof(dctvol_decoder) is about 30 KiB with the default knobs.
 */
typedef struct dctvol_decoder {
    /* private: */
    dctvol_source src;
    dctvol_info info;
    int status;                 /* 0 ready, < 0 sticky error */
    uint32_t magic_open;        /* set by open */
    uint32_t idct;              /* DCTVOL_IDCT_ACCURATE or DCTVOL_IDCT_FAST */
    uint32_t error_mb;          /* macro-block of the last data error */
    uint32_t seg_crc;           /* running CRC of the segment being read */
    uint64_t seg_pos;           /* next file offset of the segment */
    uint64_t seg_left;          /* bytes of it not yet buffered */
    uint64_t bytes_read;        /* total bytes requested from the source */
    uint64_t reads;             /* read calls made */
    dctvol__huff_table dc_table;
    dctvol__huff_table ac_table;
    int32_t coef[DCTVOL_BLOCK_VOXELS];
    int16_t block[DCTVOL_BLOCK_VOXELS];
    uint16_t nzpos[DCTVOL_BLOCK_VOXELS];  /* natural indices set in coef */
    uint32_t zstep[DCTVOL_BLOCK_VOXELS];  /* quantization step of each zigzag position */
    uint8_t dcbuf[320];                   /* one DC segment (64 blocks x 5 bytes) */
    uint8_t io[DCTVOL_IO_BUF];
} dctvol_decoder;

/*
 * Read and check the header, the Huffman tables and the section layout of
 * src. src is copied; its ctx must outlive the decoder. lim may be NULL.
 */
DCTVOL_API int dctvol_decoder_open(dctvol_decoder *dec, const dctvol_source *src, const dctvol_limits *lim);

/* Copy of the header information (after a successful open). */
DCTVOL_API int dctvol_decoder_info(const dctvol_decoder *dec, dctvol_info *info);

/*
 * The file's geometry block (format 1.1 and later; one read of
 * DCTVOL_GEOMETRY_BYTES at info.file_size), checked: magic, size, CRC, then
 * dctvol_geometry_check. A 1.0 file gives dctvol_geometry_default. Errors:
 * DCTVOL_E_EOF (the block is missing), DCTVOL_E_GEOMETRY, I/O errors; they
 * do not make the decoder unusable.
 */
DCTVOL_API int dctvol_decoder_geometry(dctvol_decoder *dec, dctvol_geometry *out);

/*
 * The residual layer of format 1.2 (docs/FORMAT.md section 14): for every
 * voxel a macro-block owns, the difference to the lossy layer, quantized
 * with the step 2 max_error + 1, so that the refined voxels are within
 * max_error of the original (0: lossless). dctvol_decoder_residual reads and
 * checks the section's header (two reads): a file before 1.2 gives
 * present = 0. Errors: DCTVOL_E_RESIDUAL, DCTVOL_E_GEOMETRY (its block's
 * size), DCTVOL_E_EOF, DCTVOL_E_TRAILING, I/O errors; the decoder stays
 * usable.
 */
#define DCTVOL_MAX_ERROR_MAX 65535u
typedef struct dctvol_residual {
    uint64_t offset;       /* of the section */
    uint64_t index_offset; /* its index: 24 bytes per macro-block */
    uint64_t data_offset, data_size; /* its segments */
    uint32_t max_error;    /* E: every refined voxel within E of the original */
    uint32_t present;      /* 0: the file has no residual layer */
} dctvol_residual;
DCTVOL_API int dctvol_decoder_residual(dctvol_decoder *dec, dctvol_residual *out);

/*
 * dctvol_decode_mb with the accurate IDCT (whatever dctvol_decoder_set_idct
 * chose), then the voxels the macro-block owns refined by the residual
 * layer res (from dctvol_decoder_residual; res->present 0 decodes the lossy
 * layer alone). The voxels it does not own (the overlap) stay lossy: the
 * renderer reads the lossy layer, the exact volume is the owned voxels of
 * every macro-block. Errors as dctvol_decode_mb's, and for the residual
 * segment DCTVOL_E_INDEX_CRC, DCTVOL_E_INDEX, DCTVOL_E_RANGE, DCTVOL_E_CRC,
 * DCTVOL_E_SYNTAX, DCTVOL_E_SEGMENT.
 */
DCTVOL_API int dctvol_decode_mb_exact(dctvol_decoder *dec, const dctvol_residual *res, uint32_t mb, void *dst,
                                      size_t dst_bytes);

/*
 * A decoded volume as a source of bytes: the bytes dctvol-decompress writes
 * (X*Y*Z voxels of the file's type, little-endian, x fastest, each voxel
 * from the macro-block that owns it), read through dctvol_decoded_read, a
 * dctvol_read_fn, at any offset and length. Macro-blocks are decoded when
 * a read first needs them into slots of caller memory, DCTVOL_DECODED_SLOT
 * bytes each, the least recently used one replaced: memory is what the
 * caller gives, whatever the volume. With res (from dctvol_decoder_residual,
 * present) the exact or error-bounded voxels (dctvol_decode_mb_exact), else
 * the lossy layer. One use: a format 2 file rendered as a raw volume
 * (dctvol_render_decoded, dctvol_render.h), the picture of the decoded
 * volume; a renderer macro-block meets up to two of the file's per axis,
 * and with dctvol_decoded_slots slots each is decoded about once a frame
 * (the pelvis of ../shared/data: 1,146 decodes of its 1,280 for 1,944
 * renderer macro-blocks, 72 slots; dctvol-render --stats). Not thread-safe: callers sharing
 * one serialize their calls. dec and res must outlive d; mem must be
 * aligned to 16 bytes. Since 2.3.0.
 */
#define DCTVOL_DECODED_SLOT (DCTVOL_MB_VOXELS * 2u + 16u)
typedef struct dctvol_decoded {
    dctvol_decoder *dec;
    const dctvol_residual *res;
    uint8_t *mem;
    uint32_t slots;
    uint32_t last, prev;      /* slots of the last two macro-blocks served */
    uint64_t tick;            /* use counter, for the replacement */
    uint64_t hits, misses;    /* slots found, macro-blocks decoded */
    uint64_t size;            /* bytes of the decoded volume */
    dctvol_info info;
    unsigned magic;
} dctvol_decoded;

/* Set d up over the open decoder dec (res NULL or not present: lossy) with
 * mem_size / DCTVOL_DECODED_SLOT slots (at least 1). DCTVOL_E_ARG for a
 * NULL or misaligned argument, DCTVOL_E_NOMEM for less than one slot,
 * DCTVOL_E_STATE for a decoder not open. */
DCTVOL_API int dctvol_decoded_init(dctvol_decoded *d, dctvol_decoder *dec, const dctvol_residual *res, void *mem,
                                   size_t mem_size);
/* The slots a renderer of the file in wants (dctvol-render and the pool use
 * it): two rows of macro-blocks of the widest grid axis in two layers, and
 * 8, at most DCTVOL_DECODED_SLOTS_MAX; 0 for NULL. */
#define DCTVOL_DECODED_SLOTS_MAX 1024u
DCTVOL_API uint32_t dctvol_decoded_slots(const dctvol_info *in);
/* ctx is a dctvol_decoded: len bytes at offset of the decoded volume into
 * dst. DCTVOL_E_EOF past its end, the decoder's errors (the macro-block is
 * then decoded again at the next read). */
DCTVOL_API int dctvol_decoded_read(void *ctx, uint64_t offset, void *dst, size_t len);
/* The union of the index ranges (dctvol_mb_info vmin, vmax) of the file's
 * macro-blocks that own a voxel of the box lo..hi (global, inclusive, inside
 * the volume): bounds of every voxel there as decoded with the accurate
 * IDCT (not the residual layer's). Reads their index entries. */
DCTVOL_API int dctvol_decoded_range(dctvol_decoded *d, const uint32_t lo[3], const uint32_t hi[3], int32_t *vmin,
                                    int32_t *vmax);

/*
 * Make a .dcv lossless (max_error 0) or error-bounded: append the residual
 * layer to the finished 1.0 or 1.1 file that 'file' reads (a 1.0 file gets a
 * default geometry block first), and set its header to 1.2. The volume is
 * read again through io->read_slices (from z = 0, in order, each macro-block
 * row's owned slices, at most 32), output goes through io->write at offsets
 * past the file's end and, last, to the header; io->progress is called per
 * row. Memory: one allocation through io->alloc of 32 slices plus about
 * 1.1 MB, and the decoder (io->workspace is not used). *residual_bytes (may
 * be NULL) gets the bytes added. Errors: DCTVOL_E_ARG (no alloc, a file that
 * has a residual layer already, max_error past DCTVOL_MAX_ERROR_MAX), the
 * decoder's and the callbacks' codes, DCTVOL_E_VOXEL for an input voxel
 * outside the file's bit depth.
 */
DCTVOL_API int dctvol_residual_append(const dctvol_source *file, uint32_t max_error, const dctvol_encoder_io *io,
                                      uint64_t *residual_bytes);

/* Read and check the index entry of macro-block mb (file order: x fastest). */
DCTVOL_API int dctvol_mb_info_get(dctvol_decoder *dec, uint32_t mb, dctvol_mb_info *out);

/* Macro-block number of grid position (px, py, pz). */
DCTVOL_API uint32_t dctvol_mb_index(const dctvol_decoder *dec, uint32_t px, uint32_t py, uint32_t pz);

/*
 * Decode macro-block mb into dst: DCTVOL_MB_VOXELS voxels of the file's
 * storage type (uint8_t, uint16_t or int16_t), host order, element (x,y,z)
 * of the macro-block at dst[(z*32 + y)*32 + x]; only x < size[0], y <
 * size[1], z < size[2] is written. dst_bytes must be at least
 * 32768 * bytes-per-voxel. Reads the index entry, the DC segment and the AC
 * segment of mb only. On DCTVOL_E_CRC and other data errors,
 * dctvol_decoder_error_mb() tells which macro-block failed and dst holds
 * garbage; the decoder stays usable for other macro-blocks.
 */
DCTVOL_API int dctvol_decode_mb(dctvol_decoder *dec, uint32_t mb, void *dst, size_t dst_bytes);

/* Per-block decisions of dctvol_decode_mb_ex. */
#define DCTVOL_BLOCK_IDCT 0  /* inverse transform, as dctvol_decode_mb */
#define DCTVOL_BLOCK_MEAN 1  /* fill with the block's mean (rounded, clamped): no IDCT */
#define DCTVOL_BLOCK_NONE 2  /* leave the block's voxels in dst untouched */
/* Called for each block b (raster order in the macro-block) with its
 * transform-domain statistics, before its IDCT; returns a decision. */
typedef unsigned (*dctvol_block_fn)(void *ctx, unsigned b, const dctvol_block_stats *st);

/* dctvol_decode_mb with a decision per block (decide may be NULL: all IDCT). */
DCTVOL_API int dctvol_decode_mb_ex(dctvol_decoder *dec, uint32_t mb, void *dst, size_t dst_bytes, dctvol_block_fn decide,
                                   void *ctx);

/* Transform-domain statistics of the blocks of mb, in block raster order
 * within the macro-block (x fastest); n >= its block count. */
DCTVOL_API int dctvol_mb_block_stats(dctvol_decoder *dec, uint32_t mb, dctvol_block_stats *out, size_t n);

/*
 * DC-only preview: a volume of pdims = ceil(dims/8) voxels, x fastest, where
 * voxel (u,v,w) is the mean (rounded, in voxel units) of the 8^3 block that
 * holds global voxel (min(8u+4, X-1), ...) in the macro-block that owns it.
 * Reads the DC section only. count >= pdims product.
 */
DCTVOL_API int dctvol_decode_dc_preview(dctvol_decoder *dec, int32_t *dst, size_t count);

/*
 * Levels of detail (docs/ACCURACY.md "Levels"): the volume at level l = 1,
 * 2, 3 has cells of 2^l voxels per axis, dctvol_level_dim(L, l) =
 * ceil(L / 2^l) of them along an axis of L voxels, cell g centred at voxel
 * position 2^l g + (2^l - 1)/2 (one grid for the whole file). A cell's
 * value is the 8^3 block holding voxel floor(centre), in the macro-block
 * that owns that voxel, low-passed to its first 8 / 2^l harmonics per axis
 * and evaluated at the centre (the DCT's own pyramid: the reduced-size
 * IDCT of the low-frequency coefficients, at the position of that block
 * where the cell falls), rounded, and clamped to the block's rigorous
 * range (dctvol_block_stats lo, hi) and the macro-block's [vmin, vmax]: so
 * every level lies within the index's ranges, and skipping by them stays
 * exact. Level 3 uses the block means only (Yeo and Liu's DC
 * approximation, the first harmonic) and reads the DC segment alone: the
 * means are the band-limited volume at the block centres, which the odd
 * macro-block origins put up to 4 voxels off the cell centres, so a
 * cell's value is their trilinear interpolation at its centre (clamped at
 * the outermost block centres), rounded and clamped to [vmin, vmax].
 */
/*
 * DCTVOL_NO_LOD: define it to 1 when compiling the library to leave the
 * levels of detail out (about 7 KiB of code; docs/EMBEDDED.md): init then
 * fails with DCTVOL_E_ARG for a lod other than 0, dctvol_render_mb_level
 * (dctvol_render.h) for a level other than 0 and dctvol_decode_mb_level
 * always. The state is
 * the same, so callers need not know.
 */
#ifndef DCTVOL_NO_LOD
#define DCTVOL_NO_LOD 0
#endif
DCTVOL_API uint32_t dctvol_level_dim(uint32_t L, unsigned level);
/* The cells [lo, hi] of an axis (eq. 14's ownership of floor(centre), capped
 * at L - 1) that macro-block i owns at level 1..3; lo > hi if none. */
DCTVOL_API void dctvol_level_owned(uint32_t L, uint32_t i, unsigned level, uint32_t *lo, uint32_t *hi);
/* The same for either partition (overlap as dctvol_part_count's). */
DCTVOL_API void dctvol_part_level_owned(uint32_t L, uint32_t i, unsigned overlap, unsigned level, uint32_t *lo,
                                        uint32_t *hi);
/*
 * Decode the cells g0[a] <= g < g0[a] + n[a] (n[a] = 1..32) of macro-block
 * mb at level 1..3 into dst, cell (x, y, z) of the box at
 * dst[((z - g0[2]) n[1] + y - g0[1]) n[0] + x - g0[0]], the file's storage
 * type. A macro-block evaluates its own cells and, for ray segments that
 * interpolate and take differences across its faces, cells centred up to
 * 2^(l+1) voxels beyond its extent (from its outermost blocks, whose cosine series extends evenly);
 * a cell further away is DCTVOL_E_ARG, as is a dst_bytes below the box. Errors otherwise
 * as dctvol_decode_mb.
 */
DCTVOL_API int dctvol_decode_mb_level(dctvol_decoder *dec, uint32_t mb, unsigned level, const uint32_t g0[3],
                                      const uint32_t n[3], void *dst, size_t dst_bytes);

/* IDCT used by dctvol_decode_mb. */
#define DCTVOL_IDCT_ACCURATE 0  /* dctvol_idct_fixed: within 1 of the exact IDCT (default) */
#define DCTVOL_IDCT_FAST 1      /* dctvol_idct_fast: about 2x faster for bits <= 12, less
                                 * accurate and not IEEE 1180-conformant at bits <= 12
                                 * (docs/ACCURACY.md); with it the lo/hi of
                                 * dctvol_block_stats are the whole value range, since no
                                 * rigorous error bound is known for it */
/* Select the IDCT; DCTVOL_E_ARG for an unknown kind. */
DCTVOL_API int dctvol_decoder_set_idct(dctvol_decoder *dec, unsigned kind);

/* The macro-block involved in the last data error (index entry or coded
 * data), or UINT32_MAX (none yet, or the error was in the header). */
DCTVOL_API uint32_t dctvol_decoder_error_mb(const dctvol_decoder *dec);

/* Source bytes and read calls so far (for measurements). */
DCTVOL_API uint64_t dctvol_decoder_bytes_read(const dctvol_decoder *dec);

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of len bytes, continuing crc. */
DCTVOL_API uint32_t dctvol_crc32(uint32_t crc, const void *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_H */
