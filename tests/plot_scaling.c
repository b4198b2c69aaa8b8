/*
 * plot_scaling.c - draws the medians of `make scaling` (SCALE_DIR/medians.txt:
 * "size step seconds peak_KB bytes_read render_ms file_bytes cpu_s runs" a
 * line)
 * as a PNG of two panels against the volume's edge N (N^3 voxels, log
 * scale): CPU time in seconds (user + system, "cpu_s"; elapsed seconds for
 * lines without it) and peak resident memory in MiB, both on log
 * scales, one line per step, with the 4 MiB and 16 MiB targets
 * dashed. Text is a built-in 5x7 capital font. No dependency but libpng.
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

static unsigned char img[H][W][3];

typedef struct glyph {
    char c;
    unsigned char rows[7];
} glyph;

static const glyph font[] = {
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}},
    {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}},
    {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}},
    {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}},
    {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}},
    {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'A', {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
    {'B', {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e}},
    {'C', {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e}},
    {'D', {0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c}},
    {'E', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f}},
    {'F', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10}},
    {'G', {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f}},
    {'H', {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
    {'I', {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}},
    {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f}},
    {'M', {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
    {'P', {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10}},
    {'Q', {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d}},
    {'R', {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11}},
    {'S', {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e}},
    {'T', {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
    {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a}},
    {'X', {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0a, 0x04, 0x04, 0x04}},
    {'Z', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}},
    {'^', {0x04, 0x0a, 0x11, 0x00, 0x00, 0x00, 0x00}},
    {'/', {0x01, 0x02, 0x02, 0x04, 0x08, 0x08, 0x10}},
    {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
    {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08}},
    {'x', {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11}},
    {'<', {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02}},
};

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

static void dot(int x, int y, const unsigned char c[3])
{
    if (x >= 0 && x < W && y >= 0 && y < H)
        memcpy(img[y][x], c, 3);
}

static void box(int x0, int y0, int x1, int y1, const unsigned char c[3])
{
    int x, y;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++)
            dot(x, y, c);
}

/* A line of the given width; dash > 0 leaves every other dash pixels out. */
static void line(double xa, double ya, double xb, double yb, int width, int dash, const unsigned char c[3])
{
    double len = hypot(xb - xa, yb - ya), s;
    int k = 0;
    for (s = 0; s <= len; s += 0.5, k++) {
        double f = len > 0 ? s / len : 0;
        int x = (int)floor(xa + f * (xb - xa) + 0.5), y = (int)floor(ya + f * (yb - ya) + 0.5);
        if (dash > 0 && (k / (2 * dash)) % 2 == 1)
            continue;
        box(x - width / 2, y - width / 2, x + (width - 1) / 2, y + (width - 1) / 2, c);
    }
}

static const glyph *find(char c)
{
    size_t k;
    if (c >= 'a' && c <= 'z' && c != 'x')
        c = (char)(c - 'a' + 'A');
    for (k = 0; k < sizeof font / sizeof font[0]; k++)
        if (font[k].c == c)
            return &font[k];
    return NULL;
}

/* Text with its top left at (x, y), scale pixels per font pixel; returns
 * the x after it. Characters the font lacks are spaces. */
static int text(int x, int y, int scale, const char *s, const unsigned char c[3])
{
    for (; *s; s++, x += 6 * scale) {
        const glyph *g = find(*s);
        int r, b;
        if (g == NULL)
            continue;
        for (r = 0; r < 7; r++)
            for (b = 0; b < 5; b++)
                if (g->rows[r] & (0x10 >> b))
                    box(x + b * scale, y + r * scale, x + b * scale + scale - 1, y + r * scale + scale - 1, c);
    }
    return x;
}

static int text_width(const char *s, int scale)
{
    return (int)strlen(s) * 6 * scale;
}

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

static int write_png(const char *path)
{
    FILE *f = fopen(path, "wb");
    png_structp png;
    png_infop info;
    int y;
    if (f == NULL)
        return -1;
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    info = png ? png_create_info_struct(png) : NULL;
    if (info == NULL || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, info ? &info : NULL);
        fclose(f);
        return -1;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, W, H, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (y = 0; y < H; y++)
        png_write_row(png, img[y][0]);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return fclose(f) == 0 ? 0 : -1;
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
