/*
 * format.c - constants of the .dcv format, the partition of the volume into
 * macro-blocks (paper Section VI, eqs. 10 and 12-14), error names, version,
 * and the ready-made memory callbacks.
 */
#include <string.h>

#include "internal.h"

unsigned dctvol_version(void)
{
    return DCTVOL_VERSION_NUMBER;
}

const char *dctvol_strerror(int err)
{
    switch (err) {
#define DCTVOL__NAME(name, value, text) \
    case value:                        \
        return text;
        DCTVOL_ERROR_LIST(DCTVOL__NAME)
#undef DCTVOL__NAME
    default:
        return "unknown error";
    }
}

/* PNG-like signature: a non-ASCII byte, the name, CR LF, ^Z, LF. */
const uint8_t dctvol__magic[8] = {0x89, 'D', 'C', 'V', 0x0d, 0x0a, 0x1a, 0x0a};

/* Table I of the paper: q(i,j,k) as a function of c = i+j+k. */
const uint8_t dctvol_qtable[DCTVOL_QPLANES] = {
    16, 12, 12, 14, 17, 26, 34, 55, 64, 80, 85,
    90, 100, 100, 100, 100, 100, 100, 100, 100, 100, 100,
};

/*
 * 3D zigzag order (Section III.A.2): planes c = i+j+k in increasing c; inside
 * a plane, rows of constant i, in increasing i for even c and decreasing i
 * for odd c; inside a row, j increasing on the plane's even-numbered rows and
 * decreasing on its odd-numbered rows (a snake). Entry n is the natural index
 * (k*8 + j)*8 + i. docs/FORMAT.md gives the same rule; tests/test_format.c
 * rebuilds the table from it.
 */
const uint16_t dctvol_zigzag[512] = {
      0,   1,   8,  64, 128,  72,  16,   9,  65,   2,   3,  10,  66, 129,  73,  17,
     24,  80, 136, 192, 256, 200, 144,  88,  32,  25,  81, 137, 193, 130,  74,  18,
     11,  67,   4,   5,  12,  68, 131,  75,  19,  26,  82, 138, 194, 257, 201, 145,
     89,  33,  40,  96, 152, 208, 264, 320, 384, 328, 272, 216, 160, 104,  48,  41,
     97, 153, 209, 265, 321, 258, 202, 146,  90,  34,  27,  83, 139, 195, 132,  76,
     20,  13,  69,   6,   7,  14,  70, 133,  77,  21,  28,  84, 140, 196, 259, 203,
    147,  91,  35,  42,  98, 154, 210, 266, 322, 385, 329, 273, 217, 161, 105,  49,
     56, 112, 168, 224, 280, 336, 392, 448, 456, 400, 344, 288, 232, 176, 120,  57,
    113, 169, 225, 281, 337, 393, 449, 386, 330, 274, 218, 162, 106,  50,  43,  99,
    155, 211, 267, 323, 260, 204, 148,  92,  36,  29,  85, 141, 197, 134,  78,  22,
     15,  71, 135,  79,  23,  30,  86, 142, 198, 261, 205, 149,  93,  37,  44, 100,
    156, 212, 268, 324, 387, 331, 275, 219, 163, 107,  51,  58, 114, 170, 226, 282,
    338, 394, 450, 457, 401, 345, 289, 233, 177, 121, 184, 240, 296, 352, 408, 464,
    472, 416, 360, 304, 248, 185, 241, 297, 353, 409, 465, 458, 402, 346, 290, 234,
    178, 122,  59, 115, 171, 227, 283, 339, 395, 451, 388, 332, 276, 220, 164, 108,
     52,  45, 101, 157, 213, 269, 325, 262, 206, 150,  94,  38,  31,  87, 143, 199,
    263, 207, 151,  95,  39,  46, 102, 158, 214, 270, 326, 389, 333, 277, 221, 165,
    109,  53,  60, 116, 172, 228, 284, 340, 396, 452, 459, 403, 347, 291, 235, 179,
    123, 186, 242, 298, 354, 410, 466, 473, 417, 361, 305, 249, 312, 368, 424, 480,
    488, 432, 376, 313, 369, 425, 481, 474, 418, 362, 306, 250, 187, 243, 299, 355,
    411, 467, 460, 404, 348, 292, 236, 180, 124,  61, 117, 173, 229, 285, 341, 397,
    453, 390, 334, 278, 222, 166, 110,  54,  47, 103, 159, 215, 271, 327, 391, 335,
    279, 223, 167, 111,  55,  62, 118, 174, 230, 286, 342, 398, 454, 461, 405, 349,
    293, 237, 181, 125, 188, 244, 300, 356, 412, 468, 475, 419, 363, 307, 251, 314,
    370, 426, 482, 489, 433, 377, 440, 496, 504, 441, 497, 490, 434, 378, 315, 371,
    427, 483, 476, 420, 364, 308, 252, 189, 245, 301, 357, 413, 469, 462, 406, 350,
    294, 238, 182, 126,  63, 119, 175, 231, 287, 343, 399, 455, 463, 407, 351, 295,
    239, 183, 127, 190, 246, 302, 358, 414, 470, 477, 421, 365, 309, 253, 316, 372,
    428, 484, 491, 435, 379, 442, 498, 505, 506, 443, 499, 492, 436, 380, 317, 373,
    429, 485, 478, 422, 366, 310, 254, 191, 247, 303, 359, 415, 471, 479, 423, 367,
    311, 255, 318, 374, 430, 486, 493, 437, 381, 444, 500, 507, 508, 445, 501, 494,
    438, 382, 319, 375, 431, 487, 495, 439, 383, 446, 502, 509, 510, 447, 503, 511,
};

/* c = i+j+k for each natural index. */
const uint8_t dctvol__plane_of[512] = {
    0, 1, 2, 3, 4, 5, 6, 7, 1, 2, 3, 4, 5, 6, 7, 8, 2, 3, 4, 5, 6, 7, 8, 9, 3, 4, 5, 6, 7, 8, 9, 10,
    4, 5, 6, 7, 8, 9, 10, 11, 5, 6, 7, 8, 9, 10, 11, 12, 6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14,
    1, 2, 3, 4, 5, 6, 7, 8, 2, 3, 4, 5, 6, 7, 8, 9, 3, 4, 5, 6, 7, 8, 9, 10, 4, 5, 6, 7, 8, 9, 10, 11,
    5, 6, 7, 8, 9, 10, 11, 12, 6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15,
    2, 3, 4, 5, 6, 7, 8, 9, 3, 4, 5, 6, 7, 8, 9, 10, 4, 5, 6, 7, 8, 9, 10, 11, 5, 6, 7, 8, 9, 10, 11, 12,
    6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15, 9, 10, 11, 12, 13, 14, 15, 16,
    3, 4, 5, 6, 7, 8, 9, 10, 4, 5, 6, 7, 8, 9, 10, 11, 5, 6, 7, 8, 9, 10, 11, 12, 6, 7, 8, 9, 10, 11, 12, 13,
    7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15, 9, 10, 11, 12, 13, 14, 15, 16, 10, 11, 12, 13, 14, 15, 16, 17,
    4, 5, 6, 7, 8, 9, 10, 11, 5, 6, 7, 8, 9, 10, 11, 12, 6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14,
    8, 9, 10, 11, 12, 13, 14, 15, 9, 10, 11, 12, 13, 14, 15, 16, 10, 11, 12, 13, 14, 15, 16, 17, 11, 12, 13, 14, 15, 16, 17, 18,
    5, 6, 7, 8, 9, 10, 11, 12, 6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15,
    9, 10, 11, 12, 13, 14, 15, 16, 10, 11, 12, 13, 14, 15, 16, 17, 11, 12, 13, 14, 15, 16, 17, 18, 12, 13, 14, 15, 16, 17, 18, 19,
    6, 7, 8, 9, 10, 11, 12, 13, 7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15, 9, 10, 11, 12, 13, 14, 15, 16,
    10, 11, 12, 13, 14, 15, 16, 17, 11, 12, 13, 14, 15, 16, 17, 18, 12, 13, 14, 15, 16, 17, 18, 19, 13, 14, 15, 16, 17, 18, 19, 20,
    7, 8, 9, 10, 11, 12, 13, 14, 8, 9, 10, 11, 12, 13, 14, 15, 9, 10, 11, 12, 13, 14, 15, 16, 10, 11, 12, 13, 14, 15, 16, 17,
    11, 12, 13, 14, 15, 16, 17, 18, 12, 13, 14, 15, 16, 17, 18, 19, 13, 14, 15, 16, 17, 18, 19, 20, 14, 15, 16, 17, 18, 19, 20, 21,
};

void dctvol__range(unsigned type, unsigned bits, int32_t *shift, int32_t *vmin, int32_t *vmax)
{
    int32_t half = (int32_t)1 << (bits - 1);
    if (type == DCTVOL_I16) {
        *shift = 0;
        *vmin = -half;
        *vmax = half - 1;
    } else {
        *shift = half;
        *vmin = 0;
        *vmax = 2 * half - 1;
    }
}

/* Table I times s, scaled from the paper's 12-bit data to qbits-bit data
 * (x 2^(qbits - 12), exact in binary), in 1/256 units, rounded and kept in
 * the format's range [1, DCTVOL_QSTEP_MAX]. Encoder side: compiled out in
 * the float-free configuration (docs/EMBEDDED.md). */
#if !defined(DCTVOL_NO_FLOAT) || !DCTVOL_NO_FLOAT
uint32_t dctvol__qstep(unsigned c, double s, unsigned qbits)
{
    double v;
    if (c >= DCTVOL_QPLANES || !(s >= DCTVOL_SCALE_MIN && s <= DCTVOL_SCALE_MAX) || qbits < 1 || qbits > 16)
        return 0;
    v = (double)dctvol_qtable[c] * s * DCTVOL_QSTEP_ONE;
    v = qbits >= 12 ? v * (double)(1u << (qbits - 12)) : v / (double)(1u << (12 - qbits));
    v += 0.5;
    if (v < 1.0)
        return 1u;
    return v >= (double)DCTVOL_QSTEP_MAX ? DCTVOL_QSTEP_MAX : (uint32_t)v;
}
#endif

/* ---- partition --------------------------------------------------------- */

/*
 * Format 1 (overlap 3): the paper's 3-space-filling arrangement, macro-block
 * i at 29 i, eqs. 12-14. Format 2 (overlap 0): macro-block i at 32 i, every
 * voxel in one macro-block, which owns it. Any overlap other than 0 is read
 * as 3 (the two partitions the format has; docs/FORMAT.md section 3).
 */
#define OV(o) ((o) ? DCTVOL_MB_OVERLAP : 0u)
#define STRIDE(o) (DCTVOL_MB - OV(o))

unsigned dctvol_info_overlap(const dctvol_info *in)
{
    return in && in->format_major >= 2 ? 0u : DCTVOL_MB_OVERLAP;
}

uint32_t dctvol_part_count(uint32_t L, unsigned overlap)
{
    if (L <= DCTVOL_MB)
        return 1;
    return (L - OV(overlap) + STRIDE(overlap) - 1) / STRIDE(overlap);
}

uint32_t dctvol_part_origin(uint32_t i, unsigned overlap)
{
    return i * STRIDE(overlap);
}

uint32_t dctvol_part_size(uint32_t L, uint32_t i, unsigned overlap)
{
    uint32_t o = dctvol_part_origin(i, overlap), left;
    if (o >= L)
        return DCTVOL_BLOCK;
    left = L - o;
    if (left >= DCTVOL_MB)
        return DCTVOL_MB;
    return (left + DCTVOL_BLOCK - 1) / DCTVOL_BLOCK * DCTVOL_BLOCK;
}

void dctvol_part_owner(uint32_t L, uint32_t x, unsigned overlap, uint32_t *i, uint32_t *r)
{
    const uint32_t N = DCTVOL_MB;
    uint32_t n = dctvol_part_count(L, overlap), bi, br;
    if (!OV(overlap)) {
        bi = x / N;
        br = x % N;
    } else if (x < N - 2) {
        bi = 0;
        br = x;
    } else {
        bi = (x - N + 2) / (N - 3) + 1;
        br = (x - N + 2) % (N - 3) + 1;
    }
    /* the last macro-block also owns what eq. 13 would give to one past it */
    if (bi >= n) {
        bi = n - 1;
        br = x - dctvol_part_origin(bi, overlap);
    }
    *i = bi;
    *r = br;
}

void dctvol_part_owned(uint32_t L, uint32_t i, unsigned overlap, uint32_t *lo, uint32_t *hi)
{
    uint32_t n = dctvol_part_count(L, overlap), o = dctvol_part_origin(i, overlap);
    if (!OV(overlap)) {
        *lo = o;
        *hi = i + 1 >= n ? L - 1 : o + DCTVOL_MB - 1;
        return;
    }
    *lo = i == 0 ? 0 : o + 1;
    *hi = i + 1 >= n ? L - 1 : dctvol_part_origin(i + 1, overlap);
}

uint32_t dctvol_mb_count(uint32_t L)
{
    return dctvol_part_count(L, DCTVOL_MB_OVERLAP);
}

uint32_t dctvol_mb_origin(uint32_t i)
{
    return dctvol_part_origin(i, DCTVOL_MB_OVERLAP);
}

uint32_t dctvol_mb_size(uint32_t L, uint32_t i)
{
    return dctvol_part_size(L, i, DCTVOL_MB_OVERLAP);
}

uint32_t dctvol_local_to_global(uint32_t i, uint32_t r)
{
    return i * DCTVOL_MB_STRIDE + r;
}

void dctvol_global_to_local(uint32_t L, uint32_t x, uint32_t *i, uint32_t *r)
{
    dctvol_part_owner(L, x, DCTVOL_MB_OVERLAP, i, r);
}

void dctvol_mb_owned(uint32_t L, uint32_t i, uint32_t *lo, uint32_t *hi)
{
    dctvol_part_owned(L, i, DCTVOL_MB_OVERLAP, lo, hi);
}

/* ---- memory callbacks ---------------------------------------------------- */

int dctvol_mem_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    const dctvol_mem_reader *m = (const dctvol_mem_reader *)ctx;
    if (!m || (!dst && len))
        return DCTVOL_E_ARG;
    if (offset > m->size || len > m->size - offset)
        return DCTVOL_E_EOF;
    if (len)
        memcpy(dst, m->data + offset, len);
    return 0;
}

void dctvol_source_memory(dctvol_source *src, dctvol_mem_reader *m, const void *data, size_t size)
{
    m->data = (const uint8_t *)data;
    m->size = size;
    src->ctx = m;
    src->read = dctvol_mem_read;
    src->size = size;
}

int dctvol_mem_write(void *ctx, uint64_t offset, const void *src, size_t len)
{
    dctvol_mem_writer *m = (dctvol_mem_writer *)ctx;
    if (!m || (!src && len))
        return DCTVOL_E_ARG;
    if (offset > m->capacity || len > m->capacity - offset)
        return DCTVOL_E_NOSPACE;
    if (len)
        memcpy(m->data + offset, src, len);
    if (offset + len > m->size)
        m->size = (size_t)(offset + len);
    return 0;
}

static unsigned type_bytes(unsigned type)
{
    return type == DCTVOL_U8 ? 1u : 2u;
}

int dctvol_mem_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const dctvol_mem_volume *v = (const dctvol_mem_volume *)ctx;
    uint64_t slice;
    if (!v || !dst || (v->type < DCTVOL_U8 || v->type > DCTVOL_I16))
        return DCTVOL_E_ARG;
    if (z > v->dims[2] || nz > v->dims[2] - z)
        return DCTVOL_E_EOF;
    slice = (uint64_t)v->dims[0] * v->dims[1] * type_bytes(v->type);
    memcpy(dst, (const uint8_t *)v->voxels + slice * z, (size_t)(slice * nz));
    return 0;
}
