/*
 * peers_common.h - what the C programs of `make bench-peers` share
 * (bench/peers/ref_render.c, vp_render.c): loading a raw volume, reading a
 * transfer-function file, and dctvol's view (docs/RENDER.md section 1) in
 * double precision. Not part of the library.
 */
#ifndef PEERS_COMMON_H
#define PEERS_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "tool.h"

#define PEERS_PI 3.14159265358979323846

typedef struct pvol {
    uint32_t dims[3];
    unsigned type, bits;
    double sp[3];        /* spacing */
    uint16_t *v;         /* voxels as stored (u8 widened), x fastest */
    double vmin, vmax;   /* value range of the type and bits */
} pvol;

static inline double peers_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Load a headerless little-endian u8/u16 volume; exits on error. */
static inline void pvol_load(pvol *p, const char *path)
{
    size_t n = (size_t)p->dims[0] * p->dims[1] * p->dims[2], i;
    size_t vb = p->type == DCTVOL_U8 ? 1 : 2;
    uint8_t *b = (uint8_t *)malloc(n * vb);
    FILE *f = fopen(path, "rb");
    p->v = (uint16_t *)malloc(n * sizeof *p->v);
    if (p->type != DCTVOL_U8 && p->type != DCTVOL_U16) {
        fprintf(stderr, "%s: only u8 and u16 volumes\n", tool_name());
        exit(2);
    }
    if (f == NULL || b == NULL || p->v == NULL || fread(b, 1, n * vb, f) != n * vb) {
        fprintf(stderr, "%s: cannot read %zu bytes from %s\n", tool_name(), n * vb, path);
        exit(1);
    }
    fclose(f);
    for (i = 0; i < n; i++)
        p->v[i] = vb == 1 ? b[i] : (uint16_t)(b[2 * i] | (b[2 * i + 1] << 8));
    free(b);
    if (p->bits == 0)
        p->bits = p->type == DCTVOL_U8 ? 8 : 16;
    p->vmin = 0;
    p->vmax = (double)((1u << p->bits) - 1);
}

/* A transfer-function file parsed for the volume's value range (the tools'
 * parser, examples/tool_tf.c); exits on error. */
static inline void peers_load_tf(const char *path, const pvol *p, dctvol_transfer *tf)
{
    static char text[1 << 16];
    char err[256];
    size_t len;
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fprintf(stderr, "%s: cannot open %s\n", tool_name(), path);
        exit(1);
    }
    len = fread(text, 1, sizeof text, f);
    fclose(f);
    if (tool_tf_parse_range(text, len, p->vmin, p->vmax, tf, err, sizeof err) != 0) {
        fprintf(stderr, "%s: %s: %s\n", tool_name(), path, err);
        exit(1);
    }
}

/* Piecewise-linear map, constant beyond the first and last point. */
static inline double peers_pl(const double *x, const double *y, unsigned n, size_t ystride, double v)
{
    unsigned j;
    if (v <= x[0])
        return y[0];
    for (j = 1; j < n; j++)
        if (v < x[j])
            return y[(j - 1) * ystride] +
                   (y[j * ystride] - y[(j - 1) * ystride]) * (v - x[j - 1]) / (x[j] - x[j - 1]);
    return y[(n - 1) * ystride];
}

/* dctvol's camera in double (docs/RENDER.md section 1): rows R, U, D, the
 * volume centre C and pixels per world unit. */
typedef struct pview {
    double R[3], U[3], D[3], C[3];
    double scale, diam;
    uint32_t w, h;
} pview;

static inline void pview_init(pview *vw, const pvol *p, double az, double el, double roll, double zoom,
                              uint32_t w, uint32_t h)
{
    double a = az * PEERS_PI / 180, e = el * PEERS_PI / 180, r = roll * PEERS_PI / 180;
    double R0[3], U0[3], ext[3];
    int k;
    vw->D[0] = -sin(a) * cos(e);
    vw->D[1] = cos(a) * cos(e);
    vw->D[2] = sin(e);
    R0[0] = cos(a);
    R0[1] = sin(a);
    R0[2] = 0;
    U0[0] = sin(a) * sin(e);
    U0[1] = -cos(a) * sin(e);
    U0[2] = cos(e);
    for (k = 0; k < 3; k++) {
        vw->R[k] = cos(r) * R0[k] + sin(r) * U0[k];
        vw->U[k] = -sin(r) * R0[k] + cos(r) * U0[k];
        ext[k] = (p->dims[k] - 1.0) * p->sp[k];
        vw->C[k] = ext[k] / 2;
    }
    vw->diam = sqrt(ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]);
    if (vw->diam == 0)
        vw->diam = 1;
    vw->scale = zoom * (w < h ? w : h) / vw->diam;
    vw->w = w;
    vw->h = h;
}

/* "az,el[,roll]" */
static inline int peers_parse_view(const char *s, double v[3])
{
    char *end;
    int k;
    v[0] = v[1] = v[2] = 0;
    for (k = 0; k < 3; k++) {
        v[k] = strtod(s, &end);
        if (end == s || !isfinite(v[k]))
            return -1;
        s = end;
        if (*s == 0)
            return k >= 1 ? 0 : -1;
        if (*s++ != ',')
            return -1;
    }
    return -1;
}

/* "WxH" */
static inline int peers_parse_size(const char *s, uint32_t *w, uint32_t *h)
{
    unsigned long a, b;
    char *end;
    a = strtoul(s, &end, 10);
    if (end == s || (*end != 'x' && *end != 'X'))
        return -1;
    s = end + 1;
    b = strtoul(s, &end, 10);
    if (end == s || *end || a < 1 || b < 1 || a > 16384 || b > 16384)
        return -1;
    *w = (uint32_t)a;
    *h = (uint32_t)b;
    return 0;
}

/* Write 8-bit RGB rows (top to bottom) as PNG; exits on error. */
static inline void peers_write_png(const char *path, const uint8_t *rgb, uint32_t w, uint32_t h)
{
    char msg[256];
    FILE *f = fopen(path, "wb");
    if (f == NULL || tool_png_write_rgb8(f, rgb, w, h, 3, msg, sizeof msg) != 0 || fclose(f) != 0) {
        fprintf(stderr, "%s: cannot write %s\n", tool_name(), path);
        exit(1);
    }
}

#endif
