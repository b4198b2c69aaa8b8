/*
 * imgstat.c - picture comparisons for `make bench-peers`:
 *
 *   imgstat psnr REF.png IMG.png
 *       PSNR in dB over the 8-bit RGB channels (peak 255), "inf" when equal.
 *   imgstat align REF.png IMG.png [--thresh T]
 *       the alignment of two silhouettes: each picture's mask is its pixels of
 *       luminance (R + G + B) / 3 >= T (default 128); prints the masks' pixel
 *       counts, intersection over union, the offset of IMG's mask centroid from
 *       REF's (dx right, dy down, in pixels), the offsets of the bounding boxes'
 *       edges, and the shift of IMG that minimises the squared luminance
 *       difference to REF over the masks' bounding box (+4 pixels): whole pixels
 *       within +-3, then steps of 1/16 pixel within +-1 of the best (bilinear
 *       resampling of IMG).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

typedef struct img {
    uint32_t w, h;
    double *lum;  /* luminance 0..255 */
    uint8_t *rgb; /* RGBA 8-bit */
} img;

static void load(img *m, const char *path)
{
    char msg[256];
    int alpha;
    size_t i, n;
    FILE *f = fopen(path, "rb");
    if (f == NULL || tool_png_read_rgba8(f, 16384, &m->rgb, &m->w, &m->h, &alpha, msg, sizeof msg) != 0) {
        fprintf(stderr, "imgstat: cannot read %s\n", path);
        exit(1);
    }
    fclose(f);
    n = (size_t)m->w * m->h;
    m->lum = (double *)malloc(n * sizeof *m->lum);
    for (i = 0; i < n; i++)
        m->lum[i] = (m->rgb[4 * i] + m->rgb[4 * i + 1] + m->rgb[4 * i + 2]) / 3.0;
}

static double lum_at(const img *m, double x, double y) /* bilinear, 0 outside */
{
    double fx = floor(x), fy = floor(y), ax = x - fx, ay = y - fy, s = 0;
    int dx, dy;
    for (dy = 0; dy < 2; dy++)
        for (dx = 0; dx < 2; dx++) {
            long px = (long)fx + dx, py = (long)fy + dy;
            double wgt = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
            if (px >= 0 && py >= 0 && px < (long)m->w && py < (long)m->h)
                s += wgt * m->lum[(size_t)py * m->w + (size_t)px];
        }
    return s;
}

static void mask_stats(const img *m, double t, double *n, double c[2], long box[4])
{
    uint32_t x, y;
    *n = c[0] = c[1] = 0;
    box[0] = box[1] = 1L << 30;
    box[2] = box[3] = -1;
    for (y = 0; y < m->h; y++)
        for (x = 0; x < m->w; x++)
            if (m->lum[(size_t)y * m->w + x] >= t) {
                *n += 1;
                c[0] += x;
                c[1] += y;
                box[0] = (long)x < box[0] ? (long)x : box[0];
                box[1] = (long)y < box[1] ? (long)y : box[1];
                box[2] = (long)x > box[2] ? (long)x : box[2];
                box[3] = (long)y > box[3] ? (long)y : box[3];
            }
    if (*n > 0) {
        c[0] /= *n;
        c[1] /= *n;
    }
}

int main(int argc, char **argv)
{
    img a, b;
    double t = 128;
    size_t i, n;
    tool_set_name("imgstat");
    if (argc < 4 || (strcmp(argv[1], "psnr") && strcmp(argv[1], "align"))) {
        fprintf(stderr, "usage: imgstat psnr|align REF.png IMG.png [--thresh T]\n");
        return 2;
    }
    if (argc == 6 && strcmp(argv[4], "--thresh") == 0)
        t = atof(argv[5]);
    load(&a, argv[2]);
    load(&b, argv[3]);
    if (a.w != b.w || a.h != b.h) {
        fprintf(stderr, "imgstat: %s and %s differ in size\n", argv[2], argv[3]);
        return 1;
    }
    n = (size_t)a.w * a.h;
    if (strcmp(argv[1], "psnr") == 0) {
        double se = 0;
        for (i = 0; i < n; i++) {
            int c;
            for (c = 0; c < 3; c++) {
                double d = (double)a.rgb[4 * i + c] - b.rgb[4 * i + c];
                se += d * d;
            }
        }
        if (se == 0)
            printf("psnr_db: inf\n");
        else
            printf("psnr_db: %.2f\n", 10 * log10(255.0 * 255.0 / (se / (3.0 * n))));
        return 0;
    }
    {
        double na, nb, ca[2], cb[2], inter = 0, uni = 0, best = 1e300, bx = 0, by = 0;
        long ba[4], bb[4];
        int sx, sy;
        mask_stats(&a, t, &na, ca, ba);
        mask_stats(&b, t, &nb, cb, bb);
        for (i = 0; i < n; i++) {
            int ma = a.lum[i] >= t, mb = b.lum[i] >= t;
            inter += ma && mb;
            uni += ma || mb;
        }
        {
            long x0 = (ba[0] < bb[0] ? ba[0] : bb[0]) - 4, y0 = (ba[1] < bb[1] ? ba[1] : bb[1]) - 4;
            long x1 = (ba[2] > bb[2] ? ba[2] : bb[2]) + 4, y1 = (ba[3] > bb[3] ? ba[3] : bb[3]) + 4;
            int pass;
            x0 = x0 < 0 ? 0 : x0;
            y0 = y0 < 0 ? 0 : y0;
            x1 = x1 >= (long)a.w ? (long)a.w - 1 : x1;
            y1 = y1 >= (long)a.h ? (long)a.h - 1 : y1;
            for (pass = 0; pass < 2; pass++) { /* IMG(x + dx, y + dy) against REF(x, y) */
                double cx = bx, cy = by, st = pass ? 1 / 16.0 : 1;
                int lim = pass ? 16 : 3;
                for (sy = -lim; sy <= lim; sy++)
                    for (sx = -lim; sx <= lim; sx++) {
                        double se = 0, dx = cx + sx * st, dy = cy + sy * st;
                        long xx, yy;
                        for (yy = y0; yy <= y1; yy++)
                            for (xx = x0; xx <= x1; xx++) {
                                double d = a.lum[(size_t)yy * a.w + (size_t)xx] - lum_at(&b, xx + dx, yy + dy);
                                se += d * d;
                            }
                        if (se < best) {
                            best = se;
                            bx = dx;
                            by = dy;
                        }
                    }
            }
        }
        printf("mask_ref: %.0f\nmask_img: %.0f\niou: %.4f\ncentroid_dx: %.3f\ncentroid_dy: %.3f\n", na, nb,
               uni > 0 ? inter / uni : 0, cb[0] - ca[0], cb[1] - ca[1]);
        printf("bbox_ref: %ld %ld %ld %ld\nbbox_img: %ld %ld %ld %ld\n", ba[0], ba[1], ba[2], ba[3], bb[0], bb[1],
               bb[2], bb[3]);
        /* IMG shows REF's content displaced by -(bx, by) */
        printf("shift_dx: %.4f\nshift_dy: %.4f\n", bx == 0 ? 0.0 : -bx, by == 0 ? 0.0 : -by);
    }
    return 0;
}
