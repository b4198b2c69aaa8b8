/*
 * plot_lod.c - draws the level-of-detail trade of tests/bench_lod.sh
 * (LOD_DIR/lod.txt: "volume size level lod_chosen min_ms median_ms
 * bytes_read samples psnr_db peak_kb psnr_ss" a line) as a PNG: one panel
 * per volume, the speed-up of each level over level 0 (median render time
 * of level 0 / the level's, log scale) across, the PSNR of its picture
 * against the level-0 picture up, one line per image size through levels
 * 1, 2, 3 (points labelled with the level); a ring marks the level
 * DCTVOL_LOD_AUTO chose when it was not 0. Drawing: plot_draw.h.
 *
 *   plot_lod LOD.txt OUT.png
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 1240
#define H 470
#define PW 330 /* plot area of a panel */
#define PH 330
#define MAXV 3
#define MAXS 6

#include "plot_draw.h"

typedef struct point {
    int have;
    double ms, psnr;
} point;

typedef struct vol {
    char name[32];
    int nsize;
    int size[MAXS];
    point p[MAXS][4]; /* per size and level */
    int chosen[MAXS]; /* auto's level */
} vol;

static vol vols[MAXV];
static int nvol;

static const unsigned char colours[MAXS][3] = {{0x1f, 0x5f, 0xbf}, {0xd0, 0x40, 0x20}, {0x20, 0x90, 0x40},
                                               {0x80, 0x40, 0xa0}, {0xe0, 0xa0, 0x00}, {0x60, 0x60, 0x60}};

#define X_LO 0.0 /* log2 of the speed-up */
#define X_HI 5.0
#define Y_LO 15.0 /* dB */
#define Y_HI 50.0

static double pxof(int x0, double speedup)
{
    double l = log2(speedup);
    l = l < X_LO ? X_LO : l > X_HI ? X_HI : l;
    return x0 + (l - X_LO) / (X_HI - X_LO) * PW;
}

static double pyof(int y0, double db)
{
    db = db < Y_LO ? Y_LO : db > Y_HI ? Y_HI : db;
    return y0 + PH - (db - Y_LO) / (Y_HI - Y_LO) * PH;
}

static void panel(const vol *v, int x0, int y0)
{
    static const unsigned char black[3] = {0, 0, 0}, grey[3] = {0xc0, 0xc0, 0xc0};
    char buf[64];
    int k, s, l;
    box(x0, y0 + PH, x0 + PW, y0 + PH + 1, black);
    box(x0, y0, x0 + 1, y0 + PH, black);
    for (k = 0; k <= 5; k++) {
        const double x = x0 + (double)k / 5 * PW;
        line(x, y0, x, y0 + PH, 1, 3, grey);
        snprintf(buf, sizeof buf, "%dX", 1 << k);
        text((int)x - text_width(buf, 1) / 2, y0 + PH + 8, 1, buf, black);
    }
    for (k = 15; k <= 50; k += 5) {
        const double y = pyof(y0, k);
        line(x0, y, x0 + PW, y, 1, 3, grey);
        snprintf(buf, sizeof buf, "%d", k);
        text(x0 - text_width(buf, 1) - 6, (int)y - 3, 1, buf, black);
    }
    text(x0, y0 - 24, 2, v->name, black);
    text(x0 + PW / 2 - text_width("SPEED-UP OVER LEVEL 0", 1) / 2, y0 + PH + 24, 1, "SPEED-UP OVER LEVEL 0", black);
    text(x0 - 40, y0 - 8, 1, "PSNR DB", black);
    for (s = 0; s < v->nsize; s++) {
        const point *p0 = &v->p[s][0];
        double lx = 0, ly = 0;
        int first = 1;
        if (!p0->have || p0->ms <= 0)
            continue;
        for (l = 1; l <= 3; l++) {
            const point *p = &v->p[s][l];
            double x, y;
            if (!p->have || p->ms <= 0)
                continue;
            x = pxof(x0, p0->ms / p->ms);
            y = pyof(y0, p->psnr);
            if (!first)
                line(lx, ly, x, y, 3, 0, colours[s]);
            box((int)x - 4, (int)y - 4, (int)x + 4, (int)y + 4, colours[s]);
            snprintf(buf, sizeof buf, "%d", l);
            text((int)x + 6, (int)y - 10, 1, buf, colours[s]);
            if (v->chosen[s] == l) { /* a ring: auto's choice */
                int a;
                for (a = 0; a < 64; a++) {
                    const double t = a * 2 * 3.14159265358979 / 64;
                    box((int)(x + 9 * cos(t)), (int)(y + 9 * sin(t)), (int)(x + 9 * cos(t)) + 1,
                        (int)(y + 9 * sin(t)) + 1, black);
                }
            }
            lx = x;
            ly = y;
            first = 0;
        }
    }
}

int main(int argc, char **argv)
{
    static const unsigned char black[3] = {0, 0, 0};
    char buf[512], name[32], lev[16];
    FILE *f;
    int i, s;
    if (argc != 3) {
        fprintf(stderr, "usage: plot_lod LOD.txt OUT.png\n");
        return 2;
    }
    if ((f = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "plot_lod: cannot open %s\n", argv[1]);
        return 1;
    }
    while (fgets(buf, sizeof buf, f) != NULL) {
        int size, chosen;
        double tmin, tmed, psnr;
        char ps[32];
        vol *v = NULL;
        if (sscanf(buf, "%31s %d %15s %d %lf %lf %*s %*s %31s", name, &size, lev, &chosen, &tmin, &tmed, ps) != 7)
            continue;
        psnr = strcmp(ps, "inf") == 0 ? 99 : atof(ps);
        for (i = 0; i < nvol; i++)
            if (strcmp(vols[i].name, name) == 0)
                v = &vols[i];
        if (v == NULL) {
            if (nvol == MAXV)
                continue;
            v = &vols[nvol++];
            snprintf(v->name, sizeof v->name, "%s", name);
        }
        for (s = 0; s < v->nsize && v->size[s] != size; s++)
            ;
        if (s == v->nsize) {
            if (s == MAXS)
                continue;
            v->size[v->nsize++] = size;
        }
        if (strcmp(lev, "auto") == 0) {
            v->chosen[s] = chosen;
            continue;
        }
        i = atoi(lev);
        if (i < 0 || i > 3)
            continue;
        v->p[s][i].have = 1;
        v->p[s][i].ms = tmed;
        v->p[s][i].psnr = psnr;
    }
    fclose(f);
    if (nvol == 0) {
        fprintf(stderr, "plot_lod: no measurements in %s\n", argv[1]);
        return 1;
    }
    memset(img, 0xff, sizeof img);
    for (i = 0; i < nvol; i++)
        panel(&vols[i], 70 + i * (PW + 80), 50);
    /* the legend: the image sizes (of the first volume) */
    for (s = 0; s < vols[0].nsize; s++) {
        snprintf(buf, sizeof buf, "%dX%d", vols[0].size[s], vols[0].size[s]);
        box(70 + s * 150, H - 24, 84 + s * 150, H - 16, colours[s]);
        text(92 + s * 150, H - 24, 1, buf, black);
    }
    text(70 + 4 * 150, H - 24, 1, "RING - THE LEVEL LOD AUTO CHOSE", black);
    if (write_png(argv[2]) != 0) {
        fprintf(stderr, "plot_lod: cannot write %s\n", argv[2]);
        return 1;
    }
    return 0;
}
