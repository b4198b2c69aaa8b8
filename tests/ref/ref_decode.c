/*
 * ref_decode.c - the reference decoder of docs/FORMAT.md (see ref_decode.h).
 *
 * Written from the text, section by section; the section numbers below are
 * FORMAT.md's. It reads both majors: format 1 (the overlapping macro-blocks,
 * stride 29) and format 2 (stride 32, no overlap), each with minors 0..2; the
 * major picks the partition of section 3 (counts, edges, ownership) and
 * everything that follows from it, the rest is one text for both. Plain C99,
 * no library code: its own CRC (bit by bit), its own
 * canonical Huffman decoder (one bit at a time against the code lengths),
 * its own zigzag (built from the rule of section 7), the integer IDCT as the
 * three matrix products of section 6 with the two tables printed there, and
 * for 1.2 and 2.2 files the residual layer of section 14 (its own range decoder and
 * the three predictions, applied in a copy of each macro-block's window).
 * Build with -DREF_DECODE_MAIN for the command line
 * `ref_decode IN.dcv [OUT.raw]` (OUT: the voxels as little-endian u8, u16
 * or i16, x fastest, as dctvol-decompress writes raw).
 */
#include "ref_decode.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- errors ------------------------------------------------------------ */

typedef struct rctx {
    char *why;
    size_t why_len;
} rctx;

static int rfail(rctx *c, int code, const char *fmt, ...)
{
    if (c->why && c->why_len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(c->why, c->why_len, fmt, ap);
        va_end(ap);
    }
    return code;
}

/* ---- little-endian fields (preamble) ------------------------------------ */

static uint32_t le16(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t le32(const uint8_t *p) { return le16(p) | le16(p + 2) << 16; }
static uint64_t le64(const uint8_t *p) { return (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32; }

/* f32 / f64 from their bit patterns, without assuming the host's float layout
 * beyond IEEE 754 (only finiteness and sign are needed here). */
static int f32_finite_pos(uint32_t b)
{
    unsigned e = (b >> 23) & 0xff;
    return e != 0xff && !(b >> 31) && (b & 0x7fffffffu) != 0;
}
static int f64_finite(uint64_t b) { return ((b >> 52) & 0x7ff) != 0x7ff; }

/* ---- CRC-32 (section 2): reflected 0xEDB88320, init and final complement */

static uint32_t crc32_ref(const uint8_t *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    size_t i;
    unsigned k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}

/* ---- section 6: the normative inverse DCT ------------------------------- */

/* W1[l][i]: pass 1 (along x), W2[m][j]: passes 2 and 3, copied from the
 * tables of FORMAT.md section 6. */
static const int64_t W1[8][8] = {
    {379625062, 526555088, 496004047, 446391849, 379625062, 298269498, 205451603, 104738319},
    {379625062, 446391849, 205451603, -104738319, -379625062, -526555088, -496004048, -298269498},
    {379625062, 298269498, -205451603, -526555088, -379625062, 104738319, 496004048, 446391849},
    {379625062, 104738319, -496004047, -298269498, 379625062, 446391849, -205451603, -526555088},
    {379625062, -104738319, -496004047, 298269498, 379625062, -446391849, -205451603, 526555088},
    {379625062, -298269498, -205451603, 526555088, -379625062, -104738319, 496004048, -446391849},
    {379625062, -446391849, 205451603, 104738319, -379625062, 526555088, -496004048, 298269498},
    {379625062, -526555088, 496004047, -446391849, 379625062, -298269498, 205451603, -104738319},
};
static const int64_t W2[8][8] = {
    {536870912, 744661347, 701455651, 631293407, 536870912, 421816769, 290552444, 148122351},
    {536870912, 631293407, 290552444, -148122352, -536870912, -744661347, -701455650, -421816769},
    {536870912, 421816769, -290552444, -744661347, -536870912, 148122351, 701455650, 631293407},
    {536870912, 148122351, -701455651, -421816769, 536870912, 631293407, -290552444, -744661347},
    {536870912, -148122351, -701455651, 421816769, 536870912, -631293407, -290552444, 744661347},
    {536870912, -421816769, -290552444, 744661347, -536870912, -148122351, 701455650, -631293407},
    {536870912, -631293407, 290552444, 148122352, -536870912, 744661347, -701455650, 421816769},
    {536870912, -744661347, 701455651, -631293407, 536870912, -421816769, 290552444, -148122351},
};

/* floor(v / 2^s): written with a division so that it does not depend on how
 * the host shifts negative values */
static int64_t floor_div_pow2(int64_t v, unsigned s)
{
    int64_t d = (int64_t)1 << s;
    int64_t q = v / d;
    if (v % d != 0 && v < 0)
        q--;
    return q;
}

void ref_idct(const int32_t F[512], int32_t v[512], unsigned bits)
{
    static int64_t a[512], b[512]; /* a(l,j,k), b(l,m,k): x fastest */
    const int64_t lo = -((int64_t)1 << (bits - 1)), hi = ((int64_t)1 << (bits - 1)) - 1;
    unsigned l, m, n, i, j, k;
    for (k = 0; k < 8; k++)
        for (j = 0; j < 8; j++)
            for (l = 0; l < 8; l++) {
                int64_t s = (int64_t)1 << 20;
                for (i = 0; i < 8; i++)
                    s += W1[l][i] * F[(k * 8 + j) * 8 + i];
                a[(k * 8 + j) * 8 + l] = floor_div_pow2(s, 21);
            }
    for (k = 0; k < 8; k++)
        for (m = 0; m < 8; m++)
            for (l = 0; l < 8; l++) {
                int64_t s = (int64_t)1 << 29;
                for (j = 0; j < 8; j++)
                    s += W2[m][j] * a[(k * 8 + j) * 8 + l];
                b[(k * 8 + m) * 8 + l] = floor_div_pow2(s, 30);
            }
    for (n = 0; n < 8; n++)
        for (m = 0; m < 8; m++)
            for (l = 0; l < 8; l++) {
                int64_t s = (int64_t)1 << 39, t;
                for (k = 0; k < 8; k++)
                    s += W2[n][k] * b[(k * 8 + m) * 8 + l];
                t = floor_div_pow2(s, 40);
                v[(n * 8 + m) * 8 + l] = (int32_t)(t < lo ? lo : t > hi ? hi : t);
            }
}

/* ---- section 7: zigzag -------------------------------------------------- */

static void make_zigzag(unsigned zz[512])
{
    unsigned pos = 0;
    int c;
    for (c = 0; c <= 21; c++) {
        int r = 0, i, step = (c % 2 == 0) ? 1 : -1;
        int i0 = (c % 2 == 0) ? 0 : 7;
        for (i = i0; i >= 0 && i <= 7; i += step) {
            int jlo = c - i - 7 > 0 ? c - i - 7 : 0, jhi = c - i < 7 ? c - i : 7, j;
            if (jlo > jhi)
                continue; /* no (i, j, k) of this row in the cube */
            if (r % 2 == 0)
                for (j = jlo; j <= jhi; j++)
                    zz[pos++] = (unsigned)(((c - i - j) * 8 + j) * 8 + i);
            else
                for (j = jhi; j >= jlo; j--)
                    zz[pos++] = (unsigned)(((c - i - j) * 8 + j) * 8 + i);
            r++;
        }
    }
}

/* ---- section 5: Huffman tables ------------------------------------------- */

typedef struct rhtab {
    unsigned count[17]; /* count[l], l = 1..16 */
    unsigned sym[512];
    unsigned n;
} rhtab;

static int valid_symbol(unsigned s, int ac)
{
    if (!ac)
        return s <= 24;
    if (s == 0x000 || s == 0x1e0)
        return 1;
    return (s >> 5) <= 15 && (s & 31) >= 1 && (s & 31) <= 24;
}

static int parse_table(rctx *c, const uint8_t *p, uint32_t size, int ac, rhtab *t)
{
    unsigned l, k = 0, alphabet = ac ? 512 : 32;
    uint64_t kraft = 0; /* in units of 2^-16 */
    static unsigned char seen[512];
    if (size < 32)
        return rfail(c, REF_E_TABLE, "table of %u bytes", (unsigned)size);
    t->n = 0;
    for (l = 1; l <= 16; l++) {
        t->count[l] = le16(p + 2 * (l - 1));
        t->n += t->count[l];
        kraft += (uint64_t)t->count[l] << (16 - l);
    }
    if (t->n < 1 || t->n > alphabet)
        return rfail(c, REF_E_TABLE, "%u symbols", t->n);
    if (size != 32 + 2 * t->n)
        return rfail(c, REF_E_TABLE, "table size %u, not 32 + 2 x %u", (unsigned)size, t->n);
    if (kraft > 65536)
        return rfail(c, REF_E_TABLE, "Kraft sum above 1");
    memset(seen, 0, sizeof seen);
    for (l = 1; l <= 16; l++) {
        unsigned i, prev = 0;
        for (i = 0; i < t->count[l]; i++, k++) {
            unsigned s = le16(p + 32 + 2 * k);
            if (s >= alphabet || !valid_symbol(s, ac) || seen[s])
                return rfail(c, REF_E_TABLE, "symbol 0x%x invalid or repeated", s);
            if (i > 0 && s <= prev)
                return rfail(c, REF_E_TABLE, "symbols not increasing within length %u", l);
            seen[s] = 1;
            prev = s;
            t->sym[k] = s;
        }
    }
    return 0;
}

/* ---- bits of a segment, most significant first (preamble) ----------------- */

typedef struct rbits {
    const uint8_t *p;
    uint64_t nbits; /* bits in the segment */
    uint64_t pos;   /* bits used */
} rbits;

static int get_bit(rbits *b, unsigned *v)
{
    if (b->pos >= b->nbits)
        return -1;
    *v = (b->p[b->pos >> 3] >> (7 - (b->pos & 7))) & 1u;
    b->pos++;
    return 0;
}

static int get_bits(rbits *b, unsigned n, uint32_t *v)
{
    unsigned i, x;
    *v = 0;
    for (i = 0; i < n; i++) {
        if (get_bit(b, &x))
            return -1;
        *v = *v << 1 | x;
    }
    return 0;
}

/* canonical decoding (T.81 Annex C, as section 5 describes): the codes of
 * length l are first(l) .. first(l) + count[l] - 1 */
static int get_symbol(rctx *c, rbits *b, const rhtab *t, unsigned *s)
{
    uint32_t code = 0, first = 0;
    unsigned l, idx = 0, x;
    for (l = 1; l <= 16; l++) {
        if (get_bit(b, &x))
            return rfail(c, REF_E_CODE, "segment ends inside a code word");
        code = code << 1 | x;
        if (code - first < t->count[l]) {
            *s = t->sym[idx + (code - first)];
            return 0;
        }
        idx += t->count[l];
        first = (first + t->count[l]) << 1;
    }
    return rfail(c, REF_E_CODE, "code word not in the table");
}

/* amplitude bits (section 8, T.81 F.1.2.1) */
static int get_amp(rctx *c, rbits *b, unsigned size, int64_t *v)
{
    uint32_t a;
    if (get_bits(b, size, &a))
        return rfail(c, REF_E_CODE, "segment ends inside amplitude bits");
    *v = (a >> (size - 1)) ? (int64_t)a : (int64_t)a - (((int64_t)1 << size) - 1);
    return 0;
}

/* the end of a segment: its size is the bytes holding a used bit, and the
 * rest of the last byte is zero (sections 8, 9) */
static int seg_end(rctx *c, const rbits *b)
{
    uint64_t i;
    if ((b->pos + 7) / 8 != b->nbits / 8)
        return rfail(c, REF_E_CODE, "segment of %llu bytes, its data ends in byte %llu",
                    (unsigned long long)(b->nbits / 8), (unsigned long long)((b->pos + 7) / 8));
    for (i = b->pos; i < b->nbits; i++)
        if ((b->p[i >> 3] >> (7 - (i & 7))) & 1u)
            return rfail(c, REF_E_SYNTAX, "non-zero padding bit");
    return 0;
}

/* ---- section 12: the geometry block's fields -------------------------------------- */

static double f64_at(const uint8_t *p)
{
    uint64_t u = le64(p);
    double d;
    memcpy(&d, &u, sizeof d); /* binary64 on the host (C99 Annex F) */
    return d;
}

static int within(double x, double lim) { return x == x && x >= -lim && x <= lim; }

static int geometry_fields(rctx *c, const uint8_t *g)
{
    double d[3][3], det;
    unsigned a, k, n;
    for (a = 0; a < 3; a++) {
        double len = 0;
        if (!within(f64_at(g + 8 + 8 * a), 1e12))
            return rfail(c, REF_E_GEOMETRY, "origin");
        for (k = 0; k < 3; k++) {
            d[a][k] = f64_at(g + 32 + 8 * (3 * a + k));
            len += d[a][k] * d[a][k];
        }
        if (!(fabs(len - 1.0) <= 2e-6))
            return rfail(c, REF_E_GEOMETRY, "direction %u not of unit length", a);
    }
    det = d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1]) - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0]) +
          d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]);
    if (!(fabs(det) >= 1e-3))
        return rfail(c, REF_E_GEOMETRY, "degenerate directions");
    if (!within(f64_at(g + 104), 1e30) || !(fabs(f64_at(g + 104)) >= 1e-30) || !within(f64_at(g + 112), 1e30))
        return rfail(c, REF_E_GEOMETRY, "rescale");
    for (n = 0; n < 16 && g[120 + n] != 0; n++)
        if (g[120 + n] < 0x20 || g[120 + n] > 0x7e)
            return rfail(c, REF_E_GEOMETRY, "unit not printable");
    if (n == 16)
        return rfail(c, REF_E_GEOMETRY, "unit without a NUL");
    for (; n < 16; n++)
        if (g[120 + n] != 0)
            return rfail(c, REF_E_GEOMETRY, "unit: bytes after the NUL");
    return 0;
}

/* ---- section 14: the residual layer ------------------------------------------------ */

typedef struct rrc {
    uint32_t range, code;
    const uint8_t *p;
    uint64_t size, taken;
} rrc;

static unsigned rrc_byte(rrc *d)
{
    unsigned b = d->taken < d->size ? d->p[d->taken] : 0;
    d->taken++;
    return b;
}

static void rrc_norm(rrc *d)
{
    while (d->range < (1u << 24)) {
        d->range <<= 8;
        d->code = (d->code << 8) | rrc_byte(d);
    }
}

static unsigned rrc_bit(rrc *d, uint16_t *p)
{
    uint32_t bound = (d->range >> 15) * *p;
    unsigned bit;
    if (d->code < bound) {
        d->range = bound;
        *p = (uint16_t)(*p + ((32768 - *p) >> 5));
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        *p = (uint16_t)(*p - (*p >> 5));
        bit = 1;
    }
    rrc_norm(d);
    return bit;
}

static unsigned rrc_bypass(rrc *d)
{
    unsigned bit = 0;
    d->range >>= 1;
    if (d->code >= d->range) {
        d->code -= d->range;
        bit = 1;
    }
    rrc_norm(d);
    return bit;
}

/*
 * Refine the owned box (size nx x ny x nz at local l0 of the macro-block's
 * window win, which holds the lossy layer) in win, then copy it to the volume;
 * major picks the M = 2 prediction where a local coordinate is 0.
 */
static int residual_mb(rctx *c, const uint8_t *seg, uint32_t size, unsigned major, uint32_t nx, uint32_t ny,
                       uint32_t nz, uint32_t E, int64_t vlo, int64_t vhi, int32_t *win, const uint32_t l0[3],
                       int32_t *vox, const uint32_t o0[3], uint32_t X, uint32_t Y)
{
    static uint16_t Zm[12], Pm[12][16];
    static int64_t qv[32 * 32];   /* q of the current z-slice of the box */
    static unsigned gv[32 * 32];  /* min(|d|, 255) of the same */
    rrc d;
    uint32_t x, y, z;
    unsigned i, j, M;
    for (i = 0; i < 12; i++) {
        Zm[i] = 16384;
        for (j = 0; j < 16; j++)
            Pm[i][j] = 16384;
    }
    d.range = 0xffffffffu;
    d.code = 0;
    d.p = seg;
    d.size = size;
    d.taken = 0;
    for (i = 0; i < 5; i++)
        d.code = (d.code << 8) | rrc_byte(&d);
    M = rrc_bypass(&d) << 1;
    M |= rrc_bypass(&d);
    if (M == 3)
        return rfail(c, REF_E_SYNTAX, "residual: prediction 3");
    for (z = 0; z < nz; z++)
        for (y = 0; y < ny; y++)
            for (x = 0; x < nx; x++) {
                int64_t a = x > 0 ? qv[y * 32 + x - 1] : 0, b = y > 0 ? qv[(y - 1) * 32 + x] : 0;
                int64_t cq = x > 0 && y > 0 ? qv[(y - 1) * 32 + x - 1] : 0, p = 0, e = 0, q, val;
                unsigned g = x > 0 ? gv[y * 32 + x - 1] : 0, h = y > 0 ? gv[(y - 1) * 32 + x] : 0;
                unsigned u = (y > 0 && x + 1 < nx) ? gv[(y - 1) * 32 + x + 1] : 0, t = g + h + u, C = 0, k, n = 0;
                size_t at;
                if (M == 1) {
                    int64_t mx = a > b ? a : b, mn = a < b ? a : b;
                    p = cq >= mx ? mn : cq <= mn ? mx : a + b - cq;
                }
                if (t > 0) {
                    unsigned l = 0;
                    while ((t >> (l + 1)) != 0)
                        l++;
                    C = 1 + l < 11 ? 1 + l : 11;
                }
                if (rrc_bit(&d, &Zm[C])) {
                    unsigned neg = rrc_bypass(&d);
                    uint64_t w = 0, low = 0;
                    k = C > 3 ? C - 3 : 0;
                    while (rrc_bit(&d, &Pm[C][n < 15 ? n : 15])) {
                        w += (uint64_t)1 << k;
                        k++;
                        if (++n >= 20)
                            return rfail(c, REF_E_SYNTAX, "residual: Exp-Golomb prefix of 20 ones");
                    }
                    while (k > 0) {
                        k--;
                        low |= (uint64_t)rrc_bypass(&d) << k;
                    }
                    w += low;
                    if (w + 1 > ((uint64_t)1 << 19))
                        return rfail(c, REF_E_SYNTAX, "residual: |d| above 2^19");
                    e = neg ? -(int64_t)(w + 1) : (int64_t)(w + 1);
                }
                q = p + e;
                if (q > 65535 || q < -65535)
                    return rfail(c, REF_E_SYNTAX, "residual: |q| above 65535");
                qv[y * 32 + x] = q;
                gv[y * 32 + x] = (unsigned)((e < 0 ? -e : e) > 255 ? 255 : (e < 0 ? -e : e));
                {
                    /* the window position; the base: the lossy value, or (M = 2) the Lorenzo
                     * prediction from the window (refined inside the box, lossy outside): 3D
                     * where no local coordinate is 0. Where any is: format 1, the lossy value
                     * (a local 0 is owned only by the first macro-block along that axis, as
                     * global voxel 0); format 2 (the box starts at local 0 on every axis, so
                     * these read refined owned voxels only), the 2D rule over the other two
                     * axes where one is 0, the previous voxel along the third where two are,
                     * the lossy value at the corner. The 3D and 2D sums are clamped to the
                     * value range; the previous voxel, refined, is in it already. */
                    const int lx = (int)(x + l0[0]), ly = (int)(y + l0[1]), lz = (int)(z + l0[2]);
                    const int zeros = (lx == 0) + (ly == 0) + (lz == 0);
                    int64_t base = win[(lz * 32 + ly) * 32 + lx];
#define W_(dx, dy, dz) ((int64_t)win[((lz - (dz)) * 32 + ly - (dy)) * 32 + lx - (dx)])
                    if (M == 2 && (zeros == 0 || (major == 2 && zeros == 1))) {
                        if (zeros == 0)
                            base = W_(1, 0, 0) + W_(0, 1, 0) + W_(0, 0, 1) - W_(1, 1, 0) - W_(1, 0, 1) -
                                   W_(0, 1, 1) + W_(1, 1, 1);
                        else if (lx == 0)
                            base = W_(0, 1, 0) + W_(0, 0, 1) - W_(0, 1, 1);
                        else if (ly == 0)
                            base = W_(1, 0, 0) + W_(0, 0, 1) - W_(1, 0, 1);
                        else
                            base = W_(1, 0, 0) + W_(0, 1, 0) - W_(1, 1, 0);
                        base = base < vlo ? vlo : base > vhi ? vhi : base;
                    } else if (M == 2 && major == 2 && zeros == 2) {
                        base = lx > 0 ? W_(1, 0, 0) : ly > 0 ? W_(0, 1, 0) : W_(0, 0, 1);
                    }
#undef W_
                    val = base + q * (2 * (int64_t)E + 1);
                    win[(lz * 32 + ly) * 32 + lx] = (int32_t)(val < vlo ? vlo : val > vhi ? vhi : val);
                    at = ((size_t)(z + o0[2]) * Y + y + o0[1]) * X + x + o0[0];
                    vox[at] = win[(lz * 32 + ly) * 32 + lx];
                }
            }
    if (d.taken != size)
        return rfail(c, REF_E_CODE, "residual: %llu bytes taken of a %u-byte segment", (unsigned long long)d.taken,
                     size);
    return 0;
}

/* ---- the file -------------------------------------------------------------- */

/* section 3: macro-blocks along an axis of L voxels; format 1 starts them
 * every 29 voxels (3 of overlap), format 2 every 32 */
static uint32_t mb_count(uint32_t L, unsigned major)
{
    if (major == 2)
        return (L + 31) / 32;
    return L <= 32 ? 1 : (L - 3 + 28) / 29;
}

static int64_t dequant(int64_t fq, uint32_t q)
{
    int64_t a = fq < 0 ? -fq : fq;
    a = (a * q + 128) / 256;
    return fq < 0 ? -a : a;
}

void ref_volume_free(ref_volume *v)
{
    free(v->vox);
    v->vox = NULL;
}

int ref_decode(const uint8_t *f, size_t size, ref_volume *v, char *why, size_t why_len)
{
    static const uint8_t magic[8] = {0x89, 0x44, 0x43, 0x56, 0x0d, 0x0a, 0x1a, 0x0a};
    rctx c;
    rhtab dct, act;
    unsigned zz[512];
    uint32_t X, Y, Z, H, dcts, acts, nmb, n[3], Q[22], B, type, major, st;
    int64_t S, lo, hi;
    uint64_t idx, dco, dcs, aco, acs, fsize, dc_next, ac_next, end, roff, rD = 0, r_next = 0;
    uint32_t rE = 0, nmb_r = 0;
    uint32_t mb;
    int r, i;
    int32_t *F = NULL, *blk = NULL, *mbv = NULL;
    c.why = why;
    c.why_len = why_len;
    memset(v, 0, sizeof *v);
    if (why && why_len)
        why[0] = 0;

    /* section 2: the header */
    if (size < 256)
        return rfail(&c, REF_E_EOF, "%lu bytes, shorter than a header", (unsigned long)size);
    major = le16(f + 8);
    if (memcmp(f, magic, 8) != 0 || (major != 1 && major != 2))
        return rfail(&c, REF_E_MAGIC, "not a .dcv file of major version 1 or 2");
    if (crc32_ref(f, 252) != le32(f + 252))
        return rfail(&c, REF_E_HEADER, "header CRC");
    v->major = major;
    v->minor = le16(f + 10);
    st = major == 1 ? 29 : 32; /* section 3: the stride of the macro-blocks */
    H = le32(f + 12);
    X = le32(f + 16), Y = le32(f + 20), Z = le32(f + 24);
    type = f[28], B = f[29];
    if (X < 1 || X > (1u << 24) || Y < 1 || Y > (1u << 24) || Z < 1 || Z > (1u << 24))
        return rfail(&c, REF_E_HEADER, "dimensions");
    if (type < 1 || type > 3 || B < 1 || B > (type == 1 ? 8u : 16u))
        return rfail(&c, REF_E_HEADER, "voxel type %u, bits %u", type, B);
    if (f[30] != 8 || f[31] != 32 || f[33] != 0 || le16(f + 34) != 0)
        return rfail(&c, REF_E_HEADER, "block geometry or flags");
    if (f[32] != (major == 1 ? 3 : 0)) /* sections 2 and 11: the overlap must match the major */
        return rfail(&c, REF_E_HEADER, "overlap %u in a format %u file", (unsigned)f[32], major);
    for (i = 0; i < 3; i++)
        if (!f32_finite_pos(le32(f + 36 + 4 * i)))
            return rfail(&c, REF_E_HEADER, "spacing");
    {
        uint64_t sb = le64(f + 48);
        if (!f64_finite(sb) || (sb >> 63) || (sb & ~((uint64_t)1 << 63)) == 0)
            return rfail(&c, REF_E_HEADER, "scale");
    }
    for (i = 0; i < 22; i++) {
        Q[i] = le32(f + 56 + 4 * i);
        if (Q[i] < 1 || Q[i] > (1u << 25))
            return rfail(&c, REF_E_HEADER, "step %d", i);
    }
    S = (int32_t)le32(f + 144);
    if (S != (type == 3 ? 0 : (int64_t)1 << (B - 1)))
        return rfail(&c, REF_E_HEADER, "level shift");
    n[0] = mb_count(X, major), n[1] = mb_count(Y, major), n[2] = mb_count(Z, major);
    if ((uint64_t)n[0] * n[1] * n[2] > 0x7fffffffu || le32(f + 148) != n[0] * n[1] * n[2])
        return rfail(&c, REF_E_HEADER, "macro-block count");
    nmb = le32(f + 148);
    for (i = 208; i < 252; i++)
        if (f[i])
            return rfail(&c, REF_E_HEADER, "reserved byte %d", i);
    dcts = le32(f + 200), acts = le32(f + 204);
    if (dcts < 34 || dcts > 82 || acts < 34 || acts > 804)
        return rfail(&c, REF_E_TABLE, "table sizes %u, %u", dcts, acts);
    if (H != 256 + dcts + acts + 4)
        return rfail(&c, REF_E_HEADER, "header size");
    idx = le64(f + 152), dco = le64(f + 160), dcs = le64(f + 168);
    aco = le64(f + 176), acs = le64(f + 184), fsize = le64(f + 192);
    if (idx != H || dco != H + 48 * (uint64_t)nmb || dcs < nmb || dcs > 320 * (uint64_t)nmb ||
        aco != dco + dcs || acs < nmb || acs > 173760 * (uint64_t)nmb || fsize != aco + acs)
        return rfail(&c, REF_E_HEADER, "section offsets and sizes");
    if (fsize > size)
        return rfail(&c, REF_E_EOF, "file of %llu bytes, its parts need %llu", (unsigned long long)size,
                    (unsigned long long)fsize);

    /* section 12 and section 1: what follows the AC section */
    end = fsize;
    if (v->minor >= 1) {
        const uint8_t *g = f + fsize;
        uint32_t gs;
        if (size - fsize < 160)
            return rfail(&c, REF_E_EOF, "geometry block missing");
        gs = le16(g + 4);
        if (memcmp(g, "DCVG", 4) != 0 || gs < 160 || gs > size - fsize ||
            crc32_ref(g, 156) != le32(g + 156) || g[6] > 2 || g[7] != 0)
            return rfail(&c, REF_E_GEOMETRY, "geometry block");
        for (i = 136; i < 156; i++)
            if (g[i])
                return rfail(&c, REF_E_GEOMETRY, "geometry reserved byte");
        if ((r = geometry_fields(&c, g)) != 0)
            return r;
        end = fsize + gs;
    }
    roff = end;
    if (v->minor >= 2) {
        /* section 14: the residual header (a later minor keeps it, section 11) */
        const uint8_t *h = f + roff;
        if (size - roff < 32)
            return rfail(&c, REF_E_EOF, "residual header missing");
        if (memcmp(h, "DCVR", 4) != 0 || le16(h + 4) != 32 || h[6] != 1 || h[7] != 0 || le32(h + 12) != 0 ||
            le32(h + 24) != 0 || crc32_ref(h, 28) != le32(h + 28) || le32(h + 8) > 65535)
            return rfail(&c, REF_E_RESIDUAL, "residual header");
        rE = le32(h + 8);
        rD = le64(h + 16);
        nmb_r = le32(f + 148);
        if (rD < 5 * (uint64_t)nmb_r || rD > (30 * 32768 + 16) * (uint64_t)nmb_r)
            return rfail(&c, REF_E_RESIDUAL, "residual data size");
        if ((size - roff - 32) / 24 < nmb_r || size - roff - 32 - 24 * (uint64_t)nmb_r < rD)
            return rfail(&c, REF_E_EOF, "residual section past the end");
        end = roff + 32 + 24 * (uint64_t)nmb_r + rD;
    }
    if (v->minor <= 2 && size != end)
        return rfail(&c, REF_E_TRAILING, "%llu bytes after the end of the file's last part",
                    (unsigned long long)(size - end));

    /* section 5 */
    if (crc32_ref(f + 256, dcts + acts) != le32(f + 256 + dcts + acts))
        return rfail(&c, REF_E_TABLE, "tables CRC");
    if ((r = parse_table(&c, f + 256, dcts, 0, &dct)) != 0 ||
        (r = parse_table(&c, f + 256 + dcts, acts, 1, &act)) != 0)
        return r;

    make_zigzag(zz);
    lo = -((int64_t)1 << (B - 1));
    hi = ((int64_t)1 << (B - 1)) - 1;
    v->dims[0] = X, v->dims[1] = Y, v->dims[2] = Z;
    v->type = type, v->bits = B;
    v->vox = malloc((size_t)X * Y * Z * sizeof *v->vox);
    F = malloc(512 * sizeof *F);
    blk = malloc(512 * sizeof *blk);
    mbv = malloc(32 * 32 * 32 * sizeof *mbv);
    if (!v->vox || !F || !blk || !mbv) {
        r = rfail(&c, REF_E_NOMEM, "out of memory");
        goto out;
    }

    dc_next = dco, ac_next = aco;
    for (mb = 0; mb < nmb; mb++) {
        const uint8_t *e = f + idx + 48 * (uint64_t)mb;
        uint32_t p[3], ed[3], nb, b, dsz, asz;
        uint64_t doff, aoff;
        int32_t vmin, vmax, dlo = INT32_MAX, dhi = INT32_MIN;
        int64_t pred = 0;
        rbits db, ab;
        p[0] = mb % n[0], p[1] = mb / n[0] % n[1], p[2] = mb / n[0] / n[1];
        for (i = 0; i < 3; i++) {
            uint32_t L = v->dims[i];
            ed[i] = (p[i] + 1 < n[i]) ? 32 : (L - st * p[i] + 7) / 8 * 8;
        }
        nb = (ed[0] / 8) * (ed[1] / 8) * (ed[2] / 8);

        /* section 4 */
        if (crc32_ref(e, 44) != le32(e + 44)) {
            r = rfail(&c, REF_E_INDEX, "macro-block %u: entry CRC", mb);
            goto out;
        }
        doff = le64(e), aoff = le64(e + 8), dsz = le32(e + 16), asz = le32(e + 20);
        vmin = (int32_t)le32(e + 32), vmax = (int32_t)le32(e + 36);
        if (dsz < 1 || dsz > 5 * nb || asz < 1 || asz > 2715 * nb || le32(e + 40) != 0 ||
            vmin > vmax || vmin < lo + S || vmax > hi + S) {
            r = rfail(&c, REF_E_INDEX, "macro-block %u: entry fields", mb);
            goto out;
        }
        /* section 1: segments one after another, in macro-block order */
        if (doff != dc_next || aoff != ac_next || doff + dsz > dco + dcs || aoff + asz > aco + acs) {
            r = rfail(&c, REF_E_INDEX, "macro-block %u: segments not where the layout puts them", mb);
            goto out;
        }
        dc_next += dsz, ac_next += asz;
        if (crc32_ref(f + doff, dsz) != le32(e + 24) || crc32_ref(f + aoff, asz) != le32(e + 28)) {
            r = rfail(&c, REF_E_CRC, "macro-block %u: segment CRC", mb);
            goto out;
        }
        db.p = f + doff, db.nbits = 8 * (uint64_t)dsz, db.pos = 0;
        ab.p = f + aoff, ab.nbits = 8 * (uint64_t)asz, ab.pos = 0;

        for (b = 0; b < nb; b++) {
            unsigned bx = b % (ed[0] / 8), by = b / (ed[0] / 8) % (ed[1] / 8), bz = b / (ed[0] / 8) / (ed[1] / 8);
            unsigned s, k = 1, x, y, z, zrl;
            int64_t d, fq, ss, cmax = (int64_t)1 << (B + 5);
            memset(F, 0, 512 * sizeof *F);
            /* section 8: the DC */
            if ((r = get_symbol(&c, &db, &dct, &s)) != 0)
                goto out;
            d = 0;
            if (s && (r = get_amp(&c, &db, s, &d)) != 0)
                goto out;
            fq = pred + d;
            pred = fq;
            {
                int64_t g = dequant(fq, Q[0]);
                if (g > cmax || g < -cmax) {
                    r = rfail(&c, REF_E_CODE, "macro-block %u: DC out of range", mb);
                    goto out;
                }
                F[0] = (int32_t)g;
                ss = g * g;
            }
            /* section 9: the AC, zigzag positions 1..511 */
            zrl = 0;
            while (k < 512) {
                unsigned run, sz;
                int64_t a, g;
                if ((r = get_symbol(&c, &ab, &act, &s)) != 0)
                    goto out;
                run = s >> 5, sz = s & 31;
                if (s == 0x000) {
                    if (zrl) {
                        r = rfail(&c, REF_E_SYNTAX, "macro-block %u: ZRL just before EOB", mb);
                        goto out;
                    }
                    break; /* EOB */
                }
                if (s == 0x1e0) {
                    /* ZRL: sixteen zeros; a value must follow in this block */
                    k += 16;
                    zrl = 1;
                    if (k >= 512) {
                        r = rfail(&c, k > 512 ? REF_E_CODE : REF_E_SYNTAX,
                                 "macro-block %u: ZRL reaches the end of the block", mb);
                        goto out;
                    }
                    continue;
                }
                k += run;
                if (k > 511) {
                    r = rfail(&c, REF_E_CODE, "macro-block %u: coefficient past position 511", mb);
                    goto out;
                }
                if ((r = get_amp(&c, &ab, sz, &a)) != 0)
                    goto out;
                {
                    unsigned z0 = zz[k], pc = z0 % 8 + z0 / 8 % 8 + z0 / 64;
                    g = dequant(a, Q[pc]);
                    if (g > cmax || g < -cmax) {
                        r = rfail(&c, REF_E_CODE, "macro-block %u: coefficient out of range", mb);
                        goto out;
                    }
                    F[z0] = (int32_t)g;
                    ss += g * g;
                }
                k++;
                zrl = 0;
            }
            if (ss > (int64_t)1 << (2 * B + 10)) {
                r = rfail(&c, REF_E_CODE, "macro-block %u: block energy out of range", mb);
                goto out;
            }
            ref_idct(F, blk, B);
            for (z = 0; z < 8; z++)
                for (y = 0; y < 8; y++)
                    for (x = 0; x < 8; x++) {
                        int32_t val = (int32_t)(blk[(z * 8 + y) * 8 + x] + S);
                        mbv[((8 * bz + z) * 32 + 8 * by + y) * 32 + 8 * bx + x] = val;
                        dlo = val < dlo ? val : dlo;
                        dhi = val > dhi ? val : dhi;
                    }
        }
        if ((r = seg_end(&c, &db)) != 0 || (r = seg_end(&c, &ab)) != 0)
            goto out;
        if (dlo != vmin || dhi != vmax) {
            r = rfail(&c, REF_E_RANGE, "macro-block %u: entry says [%ld, %ld], decodes to [%ld, %ld]", mb,
                     (long)vmin, (long)vmax, (long)dlo, (long)dhi);
            goto out;
        }
        /* section 3: the voxels this macro-block owns */
        {
            uint32_t o0[3], o1[3], gx, gy, gz;
            for (i = 0; i < 3; i++) {
                /* format 1: 0..29, then 29 p + 1 .. 29 p + 29; format 2: 32 p .. 32 p + 31;
                 * the last macro-block up to L - 1 */
                if (major == 1) {
                    o0[i] = p[i] == 0 ? 0 : 29 * p[i] + 1;
                    o1[i] = p[i] + 1 == n[i] ? v->dims[i] - 1 : 29 * p[i] + 29;
                } else {
                    o0[i] = 32 * p[i];
                    o1[i] = p[i] + 1 == n[i] ? v->dims[i] - 1 : 32 * p[i] + 31;
                }
            }
            for (gz = o0[2]; gz <= o1[2]; gz++)
                for (gy = o0[1]; gy <= o1[1]; gy++)
                    for (gx = o0[0]; gx <= o1[0]; gx++)
                        v->vox[((size_t)gz * Y + gy) * X + gx] =
                            mbv[((gz - st * p[2]) * 32 + gy - st * p[1]) * 32 + gx - st * p[0]];
            if (v->minor >= 2) {
                const uint8_t *re = f + roff + 32 + 24 * (uint64_t)mb;
                uint64_t so = le64(re);
                uint32_t ss = le32(re + 8), nx = o1[0] - o0[0] + 1, ny = o1[1] - o0[1] + 1, nz = o1[2] - o0[2] + 1;
                if (r_next == 0)
                    r_next = roff + 32 + 24 * (uint64_t)nmb_r;
                if (crc32_ref(re, 20) != le32(re + 20) || le32(re + 16) != 0 || ss < 5 ||
                    ss > 30 * (uint64_t)nx * ny * nz + 16 || so != r_next || so + ss > end) {
                    r = rfail(&c, REF_E_INDEX, "macro-block %u: residual entry", mb);
                    goto out;
                }
                if (crc32_ref(f + so, ss) != le32(re + 12)) {
                    r = rfail(&c, REF_E_CRC, "macro-block %u: residual segment CRC", mb);
                    goto out;
                }
                r_next = so + ss;
                {
                    uint32_t l0[3];
                    for (i = 0; i < 3; i++)
                        l0[i] = o0[i] - st * p[i];
                    if ((r = residual_mb(&c, f + so, ss, major, nx, ny, nz, rE, lo + S, hi + S, mbv, l0, v->vox, o0, X,
                                         Y)) != 0)
                        goto out;
                }
            }
        }
    }
    if (v->minor >= 2 && r_next != end) {
        r = rfail(&c, REF_E_INDEX, "gap after the last residual segment");
        goto out;
    }
    if (dc_next != dco + dcs || ac_next != aco + acs) {
        r = rfail(&c, REF_E_INDEX, "gap after the last segment");
        goto out;
    }
    r = 0;
out:
    free(F);
    free(blk);
    free(mbv);
    if (r)
        ref_volume_free(v);
    return r;
}

#ifdef REF_DECODE_MAIN
int main(int argc, char **argv)
{
    FILE *fp;
    uint8_t *buf = NULL;
    size_t n = 0, cap = 0, got;
    ref_volume v;
    char why[200];
    int r;
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: ref_decode IN.dcv [OUT.raw]\n");
        return 2;
    }
    if (!(fp = fopen(argv[1], "rb"))) {
        fprintf(stderr, "ref_decode: %s: cannot open\n", argv[1]);
        return 1;
    }
    do {
        if (n == cap) {
            uint8_t *nb = realloc(buf, cap = cap ? 2 * cap : 1 << 20);
            if (!nb) {
                fprintf(stderr, "ref_decode: out of memory\n");
                return 1;
            }
            buf = nb;
        }
        got = fread(buf + n, 1, cap - n, fp);
        n += got;
    } while (got > 0);
    fclose(fp);
    r = ref_decode(buf, n, &v, why, sizeof why);
    free(buf);
    if (r) {
        fprintf(stderr, "ref_decode: %s: rule %d broken: %s\n", argv[1], r, why);
        return 1;
    }
    if (argc == 3) {
        size_t i, nv = (size_t)v.dims[0] * v.dims[1] * v.dims[2];
        if (!(fp = fopen(argv[2], "wb"))) {
            fprintf(stderr, "ref_decode: %s: cannot create\n", argv[2]);
            return 1;
        }
        for (i = 0; i < nv; i++) {
            uint32_t u = (uint32_t)v.vox[i];
            putc((int)(u & 0xff), fp);
            if (v.type != 1)
                putc((int)((u >> 8) & 0xff), fp);
        }
        if (fclose(fp) != 0) {
            fprintf(stderr, "ref_decode: %s: write error\n", argv[2]);
            return 1;
        }
    }
    printf("%s: %ux%ux%u, type %u, %u bits, format %u.%u: valid, every rule checked\n", argv[1], v.dims[0],
           v.dims[1], v.dims[2], v.type, v.bits, v.major, v.minor);
    ref_volume_free(&v);
    return 0;
}
#endif
