/*
 * plot_scaling.c - draws the medians of `make scaling` (SCALE_DIR/medians.txt:
 * "size step seconds peak_KB bytes_read render_ms file_bytes cpu_s runs" a
 * line)
 * as a PNG of two panels against the volume's edge N (N^3 voxels, log
 * scale): CPU time in seconds (user + system, "cpu_s"; elapsed seconds for
 * lines without it) and peak resident memory in MiB, both on log
 * scales, one line per step, with the 4 MiB and 16 MiB targets
 * dashed. Drawing and the PNG: plot_draw.h.
 *
 *   plot_scaling MEDIANS.txt OUT.png
 */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 1000
#define H 520
#define MAXPTS 16
#define PW 400 /* plot area of a panel */
#define PH 380

#include "plot_draw.h"

typedef struct series {
    const char *step, *label;
    int panel_time, panel_mem; /* drawn in the time / memory panel */
    unsigned char rgb[3];
    int n;
    double x[MAXPTS], t[MAXPTS], m[MAXPTS];
} series;

static series ser[] = {
    {"compress", "COMPRESS", 1, 1, {0x1f, 0x5f, 0xbf}, 0, {0}, {0}, {0}},
    {"band1k", "RENDER 1024^2 (1 TILE ACROSS)", 1, 1, {0xd0, 0x40, 0x20}, 0, {0}, {0}, {0}},
    {"whole1k", "RENDER 1024^2 WHOLE", 1, 1, {0xe0, 0xa0, 0x00}, 0, {0}, {0}, {0}},
    {"spill4k", "RENDER 4096^2 TILES 256^2, BAND FILE", 1, 1, {0x20, 0x90, 0x40}, 0, {0}, {0}, {0}},
    {"memory4k", "RENDER 4096^2 TILES 256^2, BAND MEMORY", 1, 1, {0x80, 0x40, 0xa0}, 0, {0}, {0}, {0}},
    {"http", "RENDER 1024^2 FROM NGINX", 1, 1, {0x60, 0x60, 0x60}, 0, {0}, {0}, {0}},
};
#define NSER (sizeof ser / sizeof ser[0])

/* One panel: log-log axes from (x0, y0) top left, decades lo..hi. */
typedef struct panel {
    int x0, y0;
    double nmin, nmax, lo, hi; /* log10 of the value range */
} panel;

static double px(const panel *p, double n)
{
    double a = p->nmax > p->nmin ? (log2(n) - log2(p->nmin)) / (log2(p->nmax) - log2(p->nmin)) : 0.5;
    return p->x0 + 30 + a * (PW - 60);
}

static double py(const panel *p, double v)
{
    return p->y0 + PH - (log10(v) - p->lo) / (p->hi - p->lo) * PH;
}

static void axes(const panel *p, const char *title, const double *sizes, int nsizes)
{
    static const unsigned char black[3] = {0, 0, 0}, grid[3] = {0xdd, 0xdd, 0xdd};
    char buf[32];
    int d, k;
    for (d = (int)p->lo; d <= (int)p->hi; d++) {
        double y = py(p, pow(10, d));
        line(p->x0, y, p->x0 + PW, y, 1, 0, grid);
        snprintf(buf, sizeof buf, "%.*f", d < 0 ? -d : 0, pow(10, d));
        text(p->x0 - text_width(buf, 2) - 6, (int)y - 7, 2, buf, black);
    }
    for (k = 0; k < nsizes; k++) {
        double x = px(p, sizes[k]);
        line(x, p->y0, x, p->y0 + PH, 1, 0, grid);
        snprintf(buf, sizeof buf, "%.0f^3", sizes[k]);
        text((int)x - text_width(buf, 2) / 2, p->y0 + PH + 8, 2, buf, black);
    }
    line(p->x0, p->y0, p->x0, p->y0 + PH, 2, 0, black);
    line(p->x0, p->y0 + PH, p->x0 + PW, p->y0 + PH, 2, 0, black);
    text(p->x0, p->y0 - 24, 2, title, black);
}

static void curve(const panel *p, const series *s, const double *v)
{
    int k;
    for (k = 0; k < s->n; k++) {
        double x = px(p, s->x[k]), y = py(p, v[k]);
        if (k > 0)
            line(px(p, s->x[k - 1]), py(p, v[k - 1]), x, y, 3, 0, s->rgb);
        box((int)x - 4, (int)y - 4, (int)x + 4, (int)y + 4, s->rgb);
    }
}

int main(int argc, char **argv)
{
    static const unsigned char black[3] = {0, 0, 0}, grey[3] = {0x70, 0x70, 0x70};
    char line_buf[256], step[32];
    double sizes[MAXPTS], tmin = 1e30, tmax = 0, mmin = 1e30, mmax = 0, mib;
    int nsizes = 0, k, j;
    size_t s;
    panel pt, pm;
    FILE *f;

    if (argc != 3) {
        fprintf(stderr, "usage: plot_scaling MEDIANS.txt OUT.png\n");
        return 2;
    }
    if ((f = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "plot_scaling: cannot open %s\n", argv[1]);
        return 1;
    }
    while (fgets(line_buf, sizeof line_buf, f) != NULL) {
        double n, sec, kb, br, ms, fb, cpu;
        int got = sscanf(line_buf, "%lf %31s %lf %lf %lf %lf %lf %lf", &n, step, &sec, &kb, &br, &ms, &fb, &cpu);
        if (got < 4 || n < 1 || sec <= 0 || kb <= 0)
            continue;
        if (got == 8 && cpu > 0) /* CPU time when the file has it */
            sec = cpu;
        for (s = 0; s < NSER; s++)
            if (strcmp(ser[s].step, step) == 0 && ser[s].n < MAXPTS) {
                ser[s].x[ser[s].n] = n;
                ser[s].t[ser[s].n] = sec;
                ser[s].m[ser[s].n] = kb / 1024.0;
                ser[s].n++;
                tmin = sec < tmin ? sec : tmin;
                tmax = sec > tmax ? sec : tmax;
                mmin = kb / 1024 < mmin ? kb / 1024 : mmin;
                mmax = kb / 1024 > mmax ? kb / 1024 : mmax;
                for (k = 0; k < nsizes && sizes[k] != n; k++)
                    ;
                if (k == nsizes && nsizes < MAXPTS)
                    sizes[nsizes++] = n;
            }
    }
    fclose(f);
    if (nsizes == 0) {
        fprintf(stderr, "plot_scaling: no measurements in %s\n", argv[1]);
        return 1;
    }
    for (k = 1; k < nsizes; k++) /* insertion sort, few points */
        for (j = k; j > 0 && sizes[j - 1] > sizes[j]; j--) {
            double t = sizes[j];
            sizes[j] = sizes[j - 1];
            sizes[j - 1] = t;
        }
    memset(img, 0xff, sizeof img);
    pt.x0 = 90;
    pt.y0 = 40;
    pm.x0 = 90 + PW + 100;
    pm.y0 = 40;
    pt.nmin = pm.nmin = sizes[0];
    pt.nmax = pm.nmax = sizes[nsizes - 1];
    pt.lo = floor(log10(tmin));
    pt.hi = ceil(log10(tmax));
    pm.lo = floor(log10(mmin < 4 ? mmin : 4));
    pm.hi = ceil(log10(mmax > 16 ? mmax : 16));
    if (pt.hi <= pt.lo)
        pt.hi = pt.lo + 1;
    axes(&pt, "CPU TIME, USER + SYSTEM (S)", sizes, nsizes);
    axes(&pm, "PEAK RSS (MIB)", sizes, nsizes);
    for (mib = 4; mib <= 16; mib *= 4) {
        line(pm.x0, py(&pm, mib), pm.x0 + PW, py(&pm, mib), 2, 4, grey);
        const char *t = mib < 10 ? "4 MIB" : "16 MIB";
        text(pm.x0 + PW - text_width(t, 1) - 4, (int)py(&pm, mib) - 11, 1, t, grey);
    }
    for (s = 0, k = 0; s < NSER; s++) {
        if (ser[s].n == 0)
            continue;
        curve(&pt, &ser[s], ser[s].t);
        curve(&pm, &ser[s], ser[s].m);
        box(pt.x0 + 10 + (k % 2) * 450, H - 50 + (k / 2) * 16, pt.x0 + 24 + (k % 2) * 450,
            H - 50 + (k / 2) * 16 + 8, ser[s].rgb);
        text(pt.x0 + 32 + (k % 2) * 450, H - 50 + (k / 2) * 16, 1, ser[s].label, black);
        k++;
    }
    if (write_png(argv[2]) != 0) {
        fprintf(stderr, "plot_scaling: cannot write %s\n", argv[2]);
        return 1;
    }
    return 0;
}
