/*
 * ac_model.c - how many bytes a context-adaptive binary arithmetic coder
 * would give a .dcv file's AC coefficients (issue 15: the lever "better
 * entropy coding than static Huffman"), measured offline on an existing file.
 * Not part of the library or the format: an estimate for the plan of a
 * later format, printed beside the file's AC section (static Huffman).
 *
 * For every macro-block it decodes the dequantized coefficients
 * (dctvol__decode_mb_coefs), recovers the quantized values from the header's
 * steps, and adds -log2 p over this binarization, block by block in raster
 * order, coefficients in zigzag order:
 *   - a "block has AC" flag, context: how many of the left, upper and front
 *     neighbour blocks in the macro-block have AC (0..3);
 *   - for positions 1..last: a significance flag, context: plane c
 *     (capped at 15) and how many of the three neighbour blocks have the same
 *     coefficient non-zero (0..3); after each non-zero value a "last" flag
 *     (context: plane);
 *   - |q| > 1 (context: plane class, capped at 7, and how many values above
 *     one came before in the block, 0..2); |q| - 2 as Exp-Golomb order 0
 *     with an adaptive unary prefix (context: plane class and bit index) and
 *     raw suffix bits; the sign as a raw bit.
 * Models are binary probabilities (16-bit, updated by p += (1 - p) >> SHIFT)
 * reset at every macro-block, so that every macro-block still decodes alone:
 * either to 1/2, or (INIT = 1) to the volume's own frequencies from a first
 * pass (a writer would store them in the header: 2 bytes per context, under
 * 1 KB). Each macro-block's estimate is rounded up to whole bytes plus two
 * bytes of coder flush.
 *
 * Usage: ac_model FILE.dcv [SHIFT 5] [INIT 1]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol.h"
#include "dctvol_stdio.h"
#include "internal.h"

#define NCTX 512

typedef struct model {
    int pass;             /* 0: count (INIT = 1's first pass), 1: estimate */
    unsigned shift;
    unsigned short p[NCTX]; /* probability of a 0, in 1/65536 */
    double c0[NCTX], c1[NCTX];
    double bits;
} model;

static int32_t g_q[DCTVOL_MB_BLOCKS][512];
static uint32_t g_step[DCTVOL_QPLANES];
static unsigned g_plane[512];

static void bin(model *m, unsigned ctx, int b)
{
    double p0 = m->p[ctx] / 65536.0;
    if (m->pass == 0) {
        if (b)
            m->c1[ctx]++;
        else
            m->c0[ctx]++;
        return;
    }
    m->bits += -log2(b ? 1 - p0 : p0);
    if (b)
        m->p[ctx] = (unsigned short)(m->p[ctx] - (m->p[ctx] >> m->shift));
    else
        m->p[ctx] = (unsigned short)(m->p[ctx] + ((65536u - m->p[ctx]) >> m->shift));
    if (m->p[ctx] < 32)
        m->p[ctx] = 32;
    if (m->p[ctx] > 65504)
        m->p[ctx] = 65504;
}

static void raw_bits(model *m, unsigned n)
{
    if (m->pass)
        m->bits += n;
}

/* The quantized value whose dequantization (section 6) is F. */
static int32_t requant(int32_t F, uint32_t Q)
{
    int64_t a = F < 0 ? -(int64_t)F : F, q = (int64_t)floor((double)a * 256.0 / Q + 0.5);
    while (q > 0 && (q * Q + 128) / 256 > a)
        q--;
    while ((q * Q + 128) / 256 < a)
        q++;
    return (int32_t)(F < 0 ? -q : q);
}

static void keep(void *ctx, unsigned b, const int32_t coef[512])
{
    unsigned n;
    (void)ctx;
    for (n = 0; n < 512; n++)
        g_q[b][n] = requant(coef[n], g_step[g_plane[n]]);
}

static unsigned plane_at(unsigned k)
{
    unsigned c = g_plane[dctvol_zigzag[k]];
    return c > 15 ? 15 : c;
}

static int has_ac(const int32_t *q)
{
    unsigned n;
    for (n = 1; n < 512; n++)
        if (q[n])
            return 1;
    return 0;
}

static void code_mb(model *m, const dctvol_mb_info *mi)
{
    unsigned nbx = mi->size[0] / 8, nby = mi->size[1] / 8, b;
    for (b = 0; b < mi->blocks; b++) {
        unsigned bx = b % nbx, by = b / nbx % nby, bz = b / (nbx * nby), k, last = 0, ngt1 = 0, i, cn = 0;
        const int32_t *q = g_q[b], *nb[3];
        nb[0] = bx ? g_q[b - 1] : NULL;
        nb[1] = by ? g_q[b - nbx] : NULL;
        nb[2] = bz ? g_q[b - nbx * nby] : NULL;
        for (k = 1; k < 512; k++)
            if (q[dctvol_zigzag[k]])
                last = k;
        for (i = 0; i < 3; i++)
            cn += nb[i] && has_ac(nb[i]);
        bin(m, cn, last != 0);
        for (k = 1; k <= last; k++) {
            unsigned n = dctvol_zigzag[k], pc = plane_at(k), cls = pc > 7 ? 7 : pc, same = 0, e = 0;
            int32_t a;
            for (i = 0; i < 3; i++)
                same += nb[i] && nb[i][n] != 0;
            bin(m, 4 + pc * 4 + same, q[n] != 0);
            if (!q[n])
                continue;
            bin(m, 68 + pc, k == last);
            a = q[n] < 0 ? -q[n] : q[n];
            bin(m, 84 + cls * 3 + (ngt1 > 2 ? 2 : ngt1), a > 1);
            if (a > 1) {
                uint32_t v = (uint32_t)a - 2;
                ngt1++;
                while (v >= (1u << (e + 1)) - 1) {
                    bin(m, 108 + cls * 20 + (e > 19 ? 19 : e), 1);
                    e++;
                }
                bin(m, 108 + cls * 20 + (e > 19 ? 19 : e), 0);
                raw_bits(m, e);
            }
            raw_bits(m, 1);
        }
    }
}

int main(int argc, char **argv)
{
    static dctvol_decoder dec;
    static model m;
    dctvol_source src;
    dctvol_info in;
    FILE *f;
    uint32_t mb, i;
    int init = argc > 3 ? atoi(argv[3]) : 1;
    double ac = 0;
    if (argc < 2) {
        fprintf(stderr, "usage: ac_model FILE.dcv [SHIFT] [INIT]\n");
        return 2;
    }
    m.shift = argc > 2 ? (unsigned)atoi(argv[2]) : 5;
    if (m.shift < 1 || m.shift > 12)
        m.shift = 5;
    for (i = 0; i < 512; i++)
        g_plane[i] = (i & 7) + ((i >> 3) & 7) + (i >> 6);
    f = fopen(argv[1], "rb");
    if (!f || dctvol_source_file(&src, f) || dctvol_decoder_open(&dec, &src, NULL) || dctvol_decoder_info(&dec, &in)) {
        fprintf(stderr, "ac_model: cannot open %s\n", argv[1]);
        return 1;
    }
    memcpy(g_step, in.qstep, sizeof g_step);
    for (m.pass = init ? 0 : 1; m.pass < 2; m.pass++) {
        m.bits = 0;
        ac = 0;
        for (mb = 0; mb < in.mb_total; mb++) {
            dctvol_mb_info mi;
            double before = m.bits;
            if (dctvol_mb_info_get(&dec, mb, &mi) || dctvol__decode_mb_coefs(&dec, mb, keep, NULL)) {
                fprintf(stderr, "ac_model: %s: macro-block %u does not decode\n", argv[1], (unsigned)mb);
                return 1;
            }
            for (i = 0; i < NCTX; i++) {
                double p = init ? (m.c0[i] + 0.4) / (m.c0[i] + m.c1[i] + 0.8) : 0.5;
                p *= 65536;
                m.p[i] = (unsigned short)(p < 32 ? 32 : p > 65504 ? 65504 : p);
            }
            code_mb(&m, &mi);
            if (m.pass)
                m.bits = before + ceil((m.bits - before) / 8) * 8 + 16;
            ac += mi.ac_size;
        }
    }
    printf("%s: AC section %.0f bytes (static Huffman), context model %.0f bytes (%+.1f%%), shift %u, init %s\n",
           argv[1], ac, m.bits / 8, 100.0 * (m.bits / 8 / ac - 1), m.shift, init ? "trained" : "1/2");
    fclose(f);
    return 0;
}
