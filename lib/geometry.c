/*
 * geometry.c - where the voxels are and what their values mean: the
 * geometry block of format 1.1 (docs/FORMAT.md section 12), its checks,
 * and its reading from a decoder's source.
 *
 * The block follows the AC section, at the offset the header gives as the
 * file size, so that a 1.0 reader, which stops there, reads the file as
 * before. Not part of the paper. Doubles throughout (the origin in
 * millimetres of a scanner's space needs more than binary32's 24 bits);
 * nothing here is in the float-free decoder of docs/EMBEDDED.md.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

static const uint8_t geom_magic[4] = {'D', 'C', 'V', 'G'};

enum {
    G_MAGIC = 0,      /* 4 bytes "DCVG" */
    G_SIZE = 4,       /* u16: 160 */
    G_SPACE = 6,      /* u8 */
    G_FLAGS = 7,      /* u8: 0 */
    G_ORIGIN = 8,     /* 3 x binary64 */
    G_DIR = 32,       /* 9 x binary64, row a = axis a */
    G_SLOPE = 104,    /* binary64 */
    G_INTERCEPT = 112, /* binary64 */
    G_UNIT = 120,     /* 16 bytes */
    G_RES = 136,      /* 20 bytes: 0 */
    G_CRC = 156       /* u32: CRC-32 of bytes 0..155 */
};

typedef char geom_size_check[DCTVOL_GEOMETRY_BYTES == G_CRC + 4 ? 1 : -1];

void dctvol_geometry_default(dctvol_geometry *g)
{
    unsigned a;
    if (!g)
        return;
    memset(g, 0, sizeof *g);
    g->space = DCTVOL_SPACE_NONE;
    for (a = 0; a < 3; a++)
        g->direction[a][a] = 1.0;
    g->slope = 1.0;
    g->intercept = 0.0;
}

static int finite_within(double x, double lim)
{
    return x == x && x >= -lim && x <= lim; /* false for NaN and infinities */
}

int dctvol_geometry_check(const dctvol_geometry *g)
{
    double det;
    unsigned a, c;
    size_t n;
    if (!g)
        return DCTVOL_E_ARG;
    if (g->space > DCTVOL_SPACE_RAS)
        return DCTVOL_E_GEOMETRY;
    for (a = 0; a < 3; a++) {
        double len = 0;
        if (!finite_within(g->origin[a], 1e12))
            return DCTVOL_E_GEOMETRY;
        for (c = 0; c < 3; c++) {
            if (!finite_within(g->direction[a][c], 2.0))
                return DCTVOL_E_GEOMETRY;
            len += g->direction[a][c] * g->direction[a][c];
        }
        /* |len - 1| <= 2e-6 is |sqrt(len) - 1| <= 1e-6 to first order */
        if (!(fabs(len - 1.0) <= 2e-6))
            return DCTVOL_E_GEOMETRY;
    }
    det = g->direction[0][0] * (g->direction[1][1] * g->direction[2][2] - g->direction[1][2] * g->direction[2][1]) -
          g->direction[0][1] * (g->direction[1][0] * g->direction[2][2] - g->direction[1][2] * g->direction[2][0]) +
          g->direction[0][2] * (g->direction[1][0] * g->direction[2][1] - g->direction[1][1] * g->direction[2][0]);
    if (!(fabs(det) >= 1e-3))
        return DCTVOL_E_GEOMETRY;
    if (!finite_within(g->slope, 1e30) || !(fabs(g->slope) >= 1e-30) || !finite_within(g->intercept, 1e30))
        return DCTVOL_E_GEOMETRY;
    for (n = 0; n < sizeof g->unit && g->unit[n] != '\0'; n++)
        if ((unsigned char)g->unit[n] < 0x20 || (unsigned char)g->unit[n] > 0x7e)
            return DCTVOL_E_GEOMETRY;
    return n < sizeof g->unit ? 0 : DCTVOL_E_GEOMETRY;
}

static void put_f64(uint8_t *p, double d)
{
    uint64_t u;
    memcpy(&u, &d, 8);
    dctvol__wr64(p, u);
}

static double get_f64(const uint8_t *p)
{
    uint64_t u = dctvol__rd64(p);
    double d;
    memcpy(&d, &u, 8);
    return d;
}

int dctvol__geometry_put(const dctvol_geometry *g, uint8_t out[DCTVOL_GEOMETRY_BYTES])
{
    unsigned a, c;
    size_t n;
    int r = dctvol_geometry_check(g);
    if (r)
        return r;
    memset(out, 0, DCTVOL_GEOMETRY_BYTES);
    memcpy(out + G_MAGIC, geom_magic, 4);
    dctvol__wr16(out + G_SIZE, DCTVOL_GEOMETRY_BYTES);
    out[G_SPACE] = (uint8_t)g->space;
    for (a = 0; a < 3; a++) {
        put_f64(out + G_ORIGIN + 8 * a, g->origin[a]);
        for (c = 0; c < 3; c++)
            put_f64(out + G_DIR + 8 * (3 * a + c), g->direction[a][c]);
    }
    put_f64(out + G_SLOPE, g->slope);
    put_f64(out + G_INTERCEPT, g->intercept);
    for (n = 0; n < sizeof g->unit && g->unit[n] != '\0'; n++)
        out[G_UNIT + n] = (uint8_t)g->unit[n];
    dctvol__wr32(out + G_CRC, dctvol_crc32(0, out, G_CRC));
    return 0;
}

int dctvol__geometry_get(const uint8_t in[DCTVOL_GEOMETRY_BYTES], dctvol_geometry *g)
{
    unsigned a, c;
    size_t n;
    if (memcmp(in + G_MAGIC, geom_magic, 4) != 0 || dctvol__rd16(in + G_SIZE) < DCTVOL_GEOMETRY_BYTES ||
        dctvol_crc32(0, in, G_CRC) != dctvol__rd32(in + G_CRC) || in[G_FLAGS] != 0)
        return DCTVOL_E_GEOMETRY;
    for (n = G_RES; n < G_CRC; n++)
        if (in[n] != 0)
            return DCTVOL_E_GEOMETRY;
    memset(g, 0, sizeof *g);
    g->space = in[G_SPACE];
    for (a = 0; a < 3; a++) {
        g->origin[a] = get_f64(in + G_ORIGIN + 8 * a);
        for (c = 0; c < 3; c++)
            g->direction[a][c] = get_f64(in + G_DIR + 8 * (3 * a + c));
    }
    g->slope = get_f64(in + G_SLOPE);
    g->intercept = get_f64(in + G_INTERCEPT);
    /* the unit: characters, then only NULs (the last byte is always one) */
    for (n = 0; n < sizeof g->unit && in[G_UNIT + n] != 0; n++)
        g->unit[n] = (char)in[G_UNIT + n];
    if (n == sizeof g->unit)
        return DCTVOL_E_GEOMETRY;
    for (; n < sizeof g->unit; n++)
        if (in[G_UNIT + n] != 0)
            return DCTVOL_E_GEOMETRY;
    return dctvol_geometry_check(g);
}

int dctvol_decoder_geometry(dctvol_decoder *dec, dctvol_geometry *out)
{
    uint8_t b[DCTVOL_GEOMETRY_BYTES];
    dctvol_geometry g;
    uint64_t off;
    int r;
    if (!dec || !out)
        return DCTVOL_E_ARG;
    if (dctvol__dec_ready(dec) != 0)
        return DCTVOL_E_STATE;
    if (dec->info.format_minor == 0) {
        dctvol_geometry_default(out);
        return 0;
    }
    off = dec->info.file_size;
    if ((r = dctvol__src_read(dec, off, b, DCTVOL_GEOMETRY_BYTES)) != 0)
        return r;
    if ((r = dctvol__geometry_get(b, &g)) != 0)
        return r;
    /* a 1.1 file ends with its geometry block (a later minor may add more) */
    if (dec->src.size && dec->info.format_minor == 1 &&
        dec->src.size - off != (uint64_t)b[4] + ((uint64_t)b[5] << 8))
        return DCTVOL_E_TRAILING;
    *out = g;
    return 0;
}
