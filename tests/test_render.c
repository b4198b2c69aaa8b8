/*
 * test_render.c - the block-wise renderer (include/dctvol_render.h) against
 * an independent whole-volume double-precision reference ray caster written
 * from docs/RENDER.md alone (not from lib/render*.c), and against analytic
 * answers: macro-block order by ray traversal, seam-free rendering, early
 * termination, a constant slab and an opaque box, tiles, MIP, exact
 * skipping, the DC approximation, the raw ("original") path, argument
 * checks and degenerate volumes and images.
 *
 * The reference renders an int32 volume (t_decode_all: every voxel from its
 * owning macro-block) with no notion of macro-blocks: same view, same global
 * samples t_k = k dt, same cells, trilinear opacity and opacity-weighted
 * colour, classification, gradient, opacity correction, Blinn-Phong shading,
 * front-to-back compositing in double, output round(255 x).
 *
 * On lossy data a macro-block renders the cells at its owned boundary with
 * its own decoded copy of the overlap voxels (RENDER.md section 2), which
 * differs from the owner's copy: no single volume reproduces that. The
 * whole-volume comparisons therefore use 16-bit data at the smallest scale
 * (the copies agree within 3 of 65535). Shading without gradient weighting
 * still turns those few units into different normals in flat regions, so
 * there, and on lossy 8-bit data, the figures against the whole volume are
 * reported and the exact check is against the owner-copy mode of the same
 * reference: every sample reads the decoded copy of the macro-block owning
 * its cell (dctvol_decode_mb), nothing else changes.
 *
 * Pixels whose ray has a sample within NEAR_EPS of a face of the volume are
 * left out of image comparisons: whether such a sample is in the closed box
 * is float noise (the renderer's sample grid is Q32 fixed point).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "dctvol_thread.h"
#include "util.h"

#define PI 3.14159265358979323846
#define SCALE_FINE (1.0 / 64) /* the smallest quantization scale, with the finest qbits */
#define NEAR_EPS 1e-4         /* a sample this close (voxels) to a face: in or out is float noise */

/* DCTVOL_TEST_QUICK=1 skips the slowest tests (cross builds under qemu-user,
 * mk/cross.mk; test_golden shows there that the fixed-point renderer gives the host's bits). */
static void skip_if_quick(void)
{
    const char *e = getenv("DCTVOL_TEST_QUICK");
    if (e && e[0] == '1')
        skip();
}

static double urand(uint64_t *s)
{
    return (double)(t_rand(s) >> 11) * (1.0 / 9007199254740992.0);
}

static double dmin(double a, double b)
{
    return a < b ? a : b;
}

static double dmax(double a, double b)
{
    return a > b ? a : b;
}

/* ---- volumes and files ------------------------------------------------------ */

/* t_encode with a voxel spacing. */
static uint8_t *encode_vol(const tvol *t, const float sp[3], double s, size_t *size)
{
    uint8_t *file = NULL;
    assert_int_equal(t_encode_sp(t, sp, s, &file, size, NULL), 0);
    return file;
}

/* A test volume: original, its file, the decoded whole volume and the info. */
typedef struct tcase {
    tvol t;
    uint8_t *file;
    size_t size;
    int32_t *dec;
    dctvol_info info;
} tcase;

static void tcase_from(tcase *c, const float sp[3], double s)
{
    int r;
    /* SCALE_FINE: the finest steps the depth allows (qbits = bits - 4) */
    c->t.qbits = s == SCALE_FINE && c->t.bits > 4 ? c->t.bits - 4 : 0;
    c->file = encode_vol(&c->t, sp, s, &c->size);
    r = t_decode_all(c->file, c->size, &c->dec, &c->info);
    assert_int_equal(r, 0);
}

static void tcase_make(tcase *c, enum vol_kind kind, uint32_t X, uint32_t Y, uint32_t Z, unsigned type,
                       unsigned bits, int64_t param, const float sp[3], double s)
{
    memset(c, 0, sizeof *c);
    tvol_make(&c->t, kind, X, Y, Z, type, bits, param);
    tcase_from(c, sp, s);
}

static void tcase_free(tcase *c)
{
    tvol_free(&c->t);
    free(c->file);
    free(c->dec);
    memset(c, 0, sizeof *c);
}

/* Largest difference between any macro-block's decoded copy of a voxel and
 * the owner's copy (t_decode_all): how far the data are from "one volume". */
static int32_t overlap_disagreement(const tcase *c)
{
    static dctvol_decoder dec;
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    dctvol_mem_reader m;
    const uint32_t *L = c->info.dims;
    int32_t worst = 0;
    uint32_t mb;
    dctvol_source_memory(&src, &m, c->file, c->size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    for (mb = 0; mb < c->info.mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t x, y, z;
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, buf, sizeof buf), 0);
        for (z = 0; z < mi.size[2] && mi.origin[2] + z < L[2]; z++)
            for (y = 0; y < mi.size[1] && mi.origin[1] + y < L[1]; y++)
                for (x = 0; x < mi.size[0] && mi.origin[0] + x < L[0]; x++) {
                    size_t g = ((size_t)(mi.origin[2] + z) * L[1] + mi.origin[1] + y) * L[0] + mi.origin[0] + x;
                    int32_t d = t_mb_voxel(buf, c->info.type, x, y, z) - c->dec[g];
                    if (d < 0)
                        d = -d;
                    if (d > worst)
                        worst = d;
                }
    }
    return worst;
}

/* ---- the reference ray caster (docs/RENDER.md) ------------------------------- */

/* Image right, up and view direction per RENDER.md section 1, in double. */
static void view_axes(const dctvol_camera *cam, double R[3], double U[3], double D[3])
{
    double a, e, r, R0[3], U0[3];
    int i;
    if (cam->use_matrix) {
        for (i = 0; i < 3; i++) {
            R[i] = cam->matrix[i];
            U[i] = cam->matrix[3 + i];
            D[i] = cam->matrix[6 + i];
        }
        return;
    }
    a = cam->azimuth * (PI / 180);
    e = cam->elevation * (PI / 180);
    r = cam->roll * (PI / 180);
    D[0] = -sin(a) * cos(e);
    D[1] = cos(a) * cos(e);
    D[2] = sin(e);
    R0[0] = cos(a);
    R0[1] = sin(a);
    R0[2] = 0;
    U0[0] = sin(a) * sin(e);
    U0[1] = -cos(a) * sin(e);
    U0[2] = cos(e);
    for (i = 0; i < 3; i++) {
        R[i] = cos(r) * R0[i] + sin(r) * U0[i];
        U[i] = -sin(r) * R0[i] + cos(r) * U0[i];
    }
}

/* Parameter interval [t0, t1] of the line o + t d inside the box [lo, hi];
 * 0 if the line misses it. */
static int line_box(const double o[3], const double d[3], const double lo[3], const double hi[3], double *t0,
                    double *t1)
{
    double a = -INFINITY, b = INFINITY;
    int i;
    for (i = 0; i < 3; i++) {
        double ta, tb;
        if (fabs(d[i]) < 1e-14) {
            if (o[i] < lo[i] || o[i] > hi[i])
                return 0;
            continue;
        }
        ta = (lo[i] - o[i]) / d[i];
        tb = (hi[i] - o[i]) / d[i];
        if (ta > tb) {
            double x = ta;
            ta = tb;
            tb = x;
        }
        a = dmax(a, ta);
        b = dmin(b, tb);
    }
    *t0 = a;
    *t1 = b;
    return a <= b;
}

static double map_alpha(const dctvol_transfer *tf, double v)
{
    unsigned i, n = tf->nalpha;
    if (v <= tf->alpha[0].value)
        return tf->alpha[0].alpha;
    if (v >= tf->alpha[n - 1].value)
        return tf->alpha[n - 1].alpha;
    for (i = 1; i < n; i++)
        if (v <= tf->alpha[i].value) {
            double x0 = tf->alpha[i - 1].value, x1 = tf->alpha[i].value;
            double f = (v - x0) / (x1 - x0);
            return tf->alpha[i - 1].alpha + f * ((double)tf->alpha[i].alpha - tf->alpha[i - 1].alpha);
        }
    return tf->alpha[n - 1].alpha;
}

static void map_color(const dctvol_transfer *tf, double v, double rgb[3])
{
    unsigned i, k, n = tf->ncolor;
    if (v <= tf->color[0].value) {
        for (k = 0; k < 3; k++)
            rgb[k] = tf->color[0].rgb[k];
        return;
    }
    for (i = 1; i < n; i++)
        if (v <= tf->color[i].value) {
            double x0 = tf->color[i - 1].value, x1 = tf->color[i].value;
            double f = (v - x0) / (x1 - x0);
            for (k = 0; k < 3; k++)
                rgb[k] = tf->color[i - 1].rgb[k] + f * ((double)tf->color[i].rgb[k] - tf->color[i - 1].rgb[k]);
            return;
        }
    for (k = 0; k < 3; k++)
        rgb[k] = tf->color[n - 1].rgb[k];
}

static void normalize3(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0) {
        v[0] /= l;
        v[1] /= l;
        v[2] /= l;
    }
}

/* One macro-block's own decoded copy of its voxels (owner-copy mode). */
typedef struct ref_mb {
    uint32_t org[3], ext[3]; /* global origin; voxels in the volume (level: cells of the extended grid) */
    unsigned lvl;            /* level of detail of the copy (RENDER.md section 8) */
    int32_t *v;
    double *alpha, *rgb;
} ref_mb;

/* Levels of detail in the reference (RENDER.md section 8): the frame's
 * level (its step is 2^level times the camera's), and per macro-block the
 * level of its copy (NULL: the frame's). Set by the tests around
 * ref_render_ex. */
static unsigned g_ref_lod;
static const unsigned *g_ref_levels;

typedef struct ref_ctx {
    uint32_t L[3], W, H;
    double s[3], C[3], R[3], U[3], D[3];
    double scale, dt, step, pan[2];
    unsigned mode;
    double term;        /* < 1: a ray stops before a sample once Acc >= term */
    double w0, w1;      /* MIP window */
    double G;           /* gradient of full weight */
    double lw[DCTVOL_MAX_LIGHTS][3], hv[DCTVOL_MAX_LIGHTS][3];
    unsigned nl;
    /* one volume (whole-volume mode) ... */
    const int32_t *v;
    double *alpha;      /* per voxel: corrected opacity */
    double *rgb;        /* per voxel: shaded colour, 3 each */
    /* ... or every macro-block's own copy (owner-copy mode, mbs != NULL) */
    uint32_t nmb[3];
    ref_mb *mbs;
} ref_ctx;

/* Classification (RENDER.md section 3) of the voxels of an array v of vd[]
 * voxels whose first voxel is global voxel off[]; neighbours outside the
 * array are clamped to it (only voxels no cell of the array's owner uses). */
static void ref_classify(const ref_ctx *c, const dctvol_transfer *tf, const int32_t *v, const uint32_t off[3],
                         const uint32_t vd[3], double *alpha_out, double *rgb_out)
{
    uint32_t p[3];
    unsigned l, k;
    for (p[2] = 0; p[2] < vd[2]; p[2]++)
        for (p[1] = 0; p[1] < vd[1]; p[1]++)
            for (p[0] = 0; p[0] < vd[0]; p[0]++) {
                size_t i = ((size_t)p[2] * vd[1] + p[1]) * vd[0] + p[0];
                double val = v[i], g[3], gl, a, col[3];
                unsigned ax;
                for (ax = 0; ax < 3; ax++) {
                    /* global neighbours i+ = min(i+1, L-1), i- = max(i-1, 0) */
                    uint32_t gi = off[ax] + p[ax];
                    uint32_t ip = gi + 1 < c->L[ax] ? gi + 1 : c->L[ax] - 1, im = gi > 0 ? gi - 1 : 0;
                    uint32_t q[3];
                    size_t jp, jm;
                    if (ip >= off[ax] + vd[ax])
                        ip = off[ax] + vd[ax] - 1;
                    if (im < off[ax])
                        im = off[ax];
                    if (ip == im) {
                        g[ax] = 0;
                        continue;
                    }
                    memcpy(q, p, sizeof q);
                    q[ax] = ip - off[ax];
                    jp = ((size_t)q[2] * vd[1] + q[1]) * vd[0] + q[0];
                    q[ax] = im - off[ax];
                    jm = ((size_t)q[2] * vd[1] + q[1]) * vd[0] + q[0];
                    g[ax] = ((double)v[jp] - v[jm]) / ((double)(ip - im) * c->s[ax]);
                }
                gl = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
                a = map_alpha(tf, val);
                if (tf->gradient_weight)
                    a *= dmin(1, gl / c->G);
                if (a == 0) { /* a transparent voxel's colour never matters */
                    alpha_out[i] = 0;
                    rgb_out[3 * i] = rgb_out[3 * i + 1] = rgb_out[3 * i + 2] = 0;
                    continue;
                }
                alpha_out[i] = 1 - pow(1 - a, c->step);
                map_color(tf, val, col);
                if (tf->shading) {
                    double diff = 0, spec = 0;
                    if (gl > 0) {
                        double nv[3] = {-g[0] / gl, -g[1] / gl, -g[2] / gl};
                        for (l = 0; l < c->nl; l++) {
                            double nd = nv[0] * c->lw[l][0] + nv[1] * c->lw[l][1] + nv[2] * c->lw[l][2];
                            double nh = nv[0] * c->hv[l][0] + nv[1] * c->hv[l][1] + nv[2] * c->hv[l][2];
                            /* two-sided lighting: |n.l| and |n.h| */
                            diff += tf->two_sided ? fabs(nd) : dmax(0, nd);
                            spec += pow(tf->two_sided ? fabs(nh) : dmax(0, nh), tf->shininess);
                        }
                    }
                    for (k = 0; k < 3; k++) {
                        double x = col[k] * (tf->ambient + tf->diffuse * diff) + tf->specular * spec;
                        col[k] = x < 0 ? 0 : x > 1 ? 1 : x;
                    }
                }
                for (k = 0; k < 3; k++)
                    rgb_out[3 * i + k] = col[k];
            }
}

/* The copy of macro-block mb at level b->lvl: the cells of the level's grid
 * extended by a copy of its first cell before it and of its last after it
 * (extended index e = g + 1, 0 .. D + 1), every cell the macro-block can
 * evaluate (centres within 2^(l+1) voxels of its extent; the copies where
 * that reaches past the grid), classified as a volume of D + 2 cells of
 * 2^l times the spacing. */
static void ref_load_level(ref_ctx *c, dctvol_decoder *dec, const dctvol_info *info, uint32_t mb, ref_mb *b,
                           const dctvol_transfer *tf)
{
    static uint16_t buf[DCTVOL_MB_VOXELS];
    const unsigned l = b->lvl;
    const double f = (double)(1u << l);
    dctvol_mb_info mi;
    uint32_t g0[3], n[3], D[3], L0[3], x, y, z, a;
    int64_t e0[3], e1[3];
    double s0[3];
    size_t cnt;
    assert_int_equal(dctvol_mb_info_get(dec, mb, &mi), 0);
    for (a = 0; a < 3; a++) {
        double lo = ceil((mi.origin[a] - 2 * f - (f - 1) / 2) / f), hi = floor((mi.origin[a] + mi.size[a] - 1 + 2 * f - (f - 1) / 2) / f);
        D[a] = dctvol_level_dim(info->dims[a], l);
        lo = lo < 0 ? 0 : lo;
        hi = hi > D[a] - 1.0 ? D[a] - 1.0 : hi;
        if (hi - lo + 1 > DCTVOL_MB)
            hi = lo + DCTVOL_MB - 1;
        g0[a] = (uint32_t)lo;
        n[a] = (uint32_t)(hi - lo + 1);
        /* the extended cells of the copy: the real ones, and the copies at the grid's ends */
        e0[a] = (int64_t)g0[a] + 1 - (g0[a] == 0);
        e1[a] = (int64_t)g0[a] + n[a] + (g0[a] + n[a] == D[a]);
        b->org[a] = (uint32_t)e0[a];
        b->ext[a] = (uint32_t)(e1[a] - e0[a] + 1);
    }
    assert_int_equal(dctvol_decode_mb_level(dec, mb, l, g0, n, buf, sizeof buf), 0);
    cnt = (size_t)b->ext[0] * b->ext[1] * b->ext[2];
    b->v = (int32_t *)malloc(cnt * sizeof(int32_t));
    b->alpha = (double *)malloc(cnt * sizeof(double));
    b->rgb = (double *)malloc(3 * cnt * sizeof(double));
    for (z = 0; z < b->ext[2]; z++)
        for (y = 0; y < b->ext[1]; y++)
            for (x = 0; x < b->ext[0]; x++) {
                const uint32_t p[3] = {x, y, z};
                uint32_t q[3];
                size_t k;
                for (a = 0; a < 3; a++) {
                    int64_t g = (int64_t)b->org[a] + p[a] - 1; /* the cell, -1 .. D */
                    g = g < 0 ? 0 : g > (int64_t)D[a] - 1 ? (int64_t)D[a] - 1 : g;
                    q[a] = (uint32_t)(g - g0[a]);
                }
                k = ((size_t)q[2] * n[1] + q[1]) * n[0] + q[0];
                b->v[((size_t)z * b->ext[1] + y) * b->ext[0] + x] = t_value(buf, info->type, k);
            }
    if (c->mode == DCTVOL_MODE_COMPOSITE) {
        for (a = 0; a < 3; a++) {
            L0[a] = c->L[a];
            s0[a] = c->s[a];
            c->L[a] = info->dims[a] == 1 ? 1 : D[a] + 2; /* a flat axis stays one cell */
            c->s[a] = s0[a] * f;
        }
        ref_classify(c, tf, b->v, b->org, b->ext, b->alpha, b->rgb);
        for (a = 0; a < 3; a++) {
            c->L[a] = L0[a];
            c->s[a] = s0[a];
        }
    }
}

/* Every macro-block's own decoded copy of its voxels (dctvol_decode_mb),
 * classified: a sample in macro-block m reads m's copy (RENDER.md section 2),
 * which on lossy data differs from the owner's copy in the overlap. */
static void ref_load_copies(ref_ctx *c, const uint8_t *file, size_t size, const dctvol_transfer *tf)
{
    static dctvol_decoder dec;
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    uint32_t mb, total;
    dctvol_source_memory(&src, &m, file, size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    dctvol_decoder_info(&dec, &info);
    memcpy(c->nmb, info.mb_count, sizeof c->nmb);
    total = info.mb_total;
    c->mbs = (ref_mb *)calloc(total, sizeof(ref_mb));
    for (mb = 0; mb < total; mb++) {
        ref_mb *b = &c->mbs[mb];
        dctvol_mb_info mi;
        uint32_t x, y, z, a;
        size_t n;
        b->lvl = g_ref_levels ? g_ref_levels[mb] : g_ref_lod;
        if (b->lvl) {
            ref_load_level(c, &dec, &info, mb, b, tf);
            continue;
        }
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, buf, sizeof buf), 0);
        for (a = 0; a < 3; a++) {
            b->org[a] = mi.origin[a];
            assert_int_equal(mi.origin[a], 29 * mi.pos[a]);
            b->ext[a] = c->L[a] - mi.origin[a] < mi.size[a] ? c->L[a] - mi.origin[a] : mi.size[a];
        }
        assert_int_equal(mb, (mi.pos[2] * c->nmb[1] + mi.pos[1]) * c->nmb[0] + mi.pos[0]);
        n = (size_t)b->ext[0] * b->ext[1] * b->ext[2];
        b->v = (int32_t *)malloc(n * sizeof(int32_t));
        b->alpha = (double *)malloc(n * sizeof(double));
        b->rgb = (double *)malloc(3 * n * sizeof(double));
        for (z = 0; z < b->ext[2]; z++)
            for (y = 0; y < b->ext[1]; y++)
                for (x = 0; x < b->ext[0]; x++)
                    b->v[((size_t)z * b->ext[1] + y) * b->ext[0] + x] = t_mb_voxel(buf, info.type, x, y, z);
        if (c->mode == DCTVOL_MODE_COMPOSITE)
            ref_classify(c, tf, b->v, b->org, b->ext, b->alpha, b->rgb);
    }
}

/* Set up the view (RENDER.md section 1) and classify: the whole volume vol,
 * or, when file is not NULL, every macro-block's copy from file. */
static void ref_setup_ex(ref_ctx *c, const int32_t *vol, const uint8_t *file, size_t size, const dctvol_info *info,
                         const dctvol_camera *cam, const dctvol_transfer *tf, float termination)
{
    double diam = 0;
    unsigned l, k;
    int a;
    memset(c, 0, sizeof *c);
    c->v = vol;
    for (a = 0; a < 3; a++) {
        c->L[a] = info->dims[a];
        c->s[a] = info->spacing[a];
        c->C[a] = (c->L[a] - 1) * c->s[a] / 2;
        diam += ((c->L[a] - 1) * c->s[a]) * ((c->L[a] - 1) * c->s[a]);
    }
    diam = sqrt(diam);
    if (diam == 0)
        diam = 1;
    view_axes(cam, c->R, c->U, c->D);
    c->W = cam->width;
    c->H = cam->height;
    c->scale = (cam->zoom == 0 ? 1.0 : (double)cam->zoom) * (double)(c->W < c->H ? c->W : c->H) / diam;
    c->pan[0] = cam->pan[0];
    c->pan[1] = cam->pan[1];
    c->step = (cam->step == 0 ? 0.5 : (double)cam->step) * (double)(1u << g_ref_lod);
    c->dt = c->step * dmin(c->s[0], dmin(c->s[1], c->s[2]));
    c->term = termination == 0 ? 0.98 : (double)termination; /* the default */
    c->mode = tf->mode;
    if (tf->mode == DCTVOL_MODE_MIP) {
        if (tf->mip_window[0] == 0 && tf->mip_window[1] == 0) {
            c->w0 = info->vmin;
            c->w1 = info->vmax;
        } else {
            c->w0 = tf->mip_window[0];
            c->w1 = tf->mip_window[1];
        }
    } else {
        c->G = tf->gradient_full != 0 ? tf->gradient_full : (info->vmax - (double)info->vmin) / 8;
        c->nl = tf->nlights ? tf->nlights : 1;
        for (l = 0; l < c->nl; l++) {
            double lv[3] = {0, 0, 1};
            if (tf->nlights)
                for (k = 0; k < 3; k++)
                    lv[k] = tf->light[l][k];
            for (k = 0; k < 3; k++)
                c->lw[l][k] = lv[0] * c->R[k] + lv[1] * c->U[k] - lv[2] * c->D[k];
            normalize3(c->lw[l]);
            for (k = 0; k < 3; k++)
                c->hv[l][k] = c->lw[l][k] - c->D[k];
            normalize3(c->hv[l]);
        }
    }
    if (file) {
        ref_load_copies(c, file, size, tf);
    } else if (tf->mode == DCTVOL_MODE_COMPOSITE) {
        static const uint32_t zero[3] = {0, 0, 0};
        size_t n = (size_t)c->L[0] * c->L[1] * c->L[2];
        c->alpha = (double *)malloc(n * sizeof(double));
        c->rgb = (double *)malloc(3 * n * sizeof(double));
        ref_classify(c, tf, vol, zero, c->L, c->alpha, c->rgb);
    }
}

static void ref_setup(ref_ctx *c, const int32_t *vol, const dctvol_info *info, const dctvol_camera *cam,
                      const dctvol_transfer *tf, float termination)
{
    ref_setup_ex(c, vol, NULL, 0, info, cam, tf, termination);
}

static void ref_release(ref_ctx *c)
{
    uint32_t mb;
    free(c->alpha);
    free(c->rgb);
    c->alpha = c->rgb = NULL;
    if (c->mbs) {
        for (mb = 0; mb < c->nmb[0] * c->nmb[1] * c->nmb[2]; mb++) {
            free(c->mbs[mb].v);
            free(c->mbs[mb].alpha);
            free(c->mbs[mb].rgb);
        }
        free(c->mbs);
        c->mbs = NULL;
    }
}

/* Jitter of the ray starts (RENDER.md section 1): 1 = on; opts_make asks
 * the renderer for the same (DCTVOL_JITTER_ON or _OFF; test_jitter checks
 * the default). */
static int g_jitter = 1;

/* The ray start of pixel (px, py) in units of dt: j = (hash >> 16) / 2^16,
 * the hash written out here from RENDER.md, or 0 without jitter. */
static double ref_jitter(uint32_t px, uint32_t py)
{
    uint32_t h = px * 0x9e3779b1u + py * 0x85ebca77u;
    if (!g_jitter)
        return 0;
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return (double)(h >> 16) / 65536.0;
}

/* Ray of pixel (px, py): its origin on the plane through the volume centre. */
static void ref_origin(const ref_ctx *c, uint32_t px, uint32_t py, double o[3])
{
    double u = (px + 0.5 - c->W / 2.0 - c->pan[0]) / c->scale;
    double v = (c->H / 2.0 + c->pan[1] - (py + 0.5)) / c->scale;
    int a;
    for (a = 0; a < 3; a++)
        o[a] = c->C[a] + u * c->R[a] + v * c->U[a];
}

/* The macro-block owning global voxel x of an axis with n macro-blocks
 * (eq. 13: [0, 29] for the first, [29 i + 1, 29 i + 29], the rest for the last). */
static uint32_t owner_of(uint32_t x, uint32_t n)
{
    uint32_t i = x == 0 ? 0 : (x - 1) / 29;
    return i < n ? i : n - 1;
}

/* One ray: out = premultiplied RGB and Acc (composite) or grey, grey, grey,
 * coverage (MIP); *ns = samples taken; *near = some sample candidate lies
 * within NEAR_EPS of a face of the box (its inclusion is float noise). */
static void ref_ray(const ref_ctx *c, uint32_t px, uint32_t py, double out[4], uint32_t *ns, int *near)
{
    double o[3], lo[3], hi[3], t0, t1, acc = 0, col[3] = {0, 0, 0}, mx = -INFINITY, jt = ref_jitter(px, py);
    long k, kmin, kmax;
    int a, any = 0;
    *ns = 0;
    *near = 0;
    out[0] = out[1] = out[2] = out[3] = 0;
    ref_origin(c, px, py, o);
    for (a = 0; a < 3; a++) {
        lo[a] = -1e-3 * c->s[a];
        hi[a] = (c->L[a] - 1 + 1e-3) * c->s[a];
    }
    if (!line_box(o, c->D, lo, hi, &t0, &t1))
        return;
    kmin = (long)ceil(t0 / c->dt) - 2;
    kmax = (long)floor(t1 / c->dt) + 1;
    for (k = kmin; k <= kmax; k++) {
        /* t = (k + j) dt; no jitter along a flat axis (RENDER.md section 1) */
        double t = k * c->dt, tj = (k + jt) * c->dt, q[3], f[3], A = 0, Cp[3] = {0, 0, 0}, val = 0;
        const int32_t *vv = c->v;
        const double *al = c->alpha, *rgb = c->rgb;
        uint32_t c0[3], c1[3], org[3] = {0, 0, 0}, ext[3];
        int inside = 1, close = 0, far = 0, i;
        for (a = 0; a < 3; a++) {
            double top = c->L[a] - 1.0;
            q[a] = (o[a] + (c->L[a] > 1 ? tj : t) * c->D[a]) / c->s[a];
            if (q[a] < 0 || q[a] > top)
                inside = 0;
            if (c->L[a] == 1) { /* a flat axis: exactly 0 is certain, anything else is out */
                if (q[a] != 0 && fabs(q[a]) < NEAR_EPS)
                    close = 1;
            } else if (fabs(q[a]) < NEAR_EPS || fabs(q[a] - top) < NEAR_EPS) {
                close = 1;
            }
            if (q[a] < -NEAR_EPS || q[a] > top + NEAR_EPS)
                far = 1;
        }
        if (close && !far)
            *near = 1;
        if (!inside)
            continue;
        if (c->mode == DCTVOL_MODE_COMPOSITE && c->term < 1 && acc >= c->term)
            break;
        (*ns)++;
        for (a = 0; a < 3; a++) {
            if (c->L[a] == 1) {
                c0[a] = c1[a] = 0;
                f[a] = 0;
            } else {
                double fl = floor(q[a]);
                c0[a] = fl > c->L[a] - 2.0 ? c->L[a] - 2 : (uint32_t)fl;
                c1[a] = c0[a] + 1;
                f[a] = q[a] - c0[a];
            }
        }
        memcpy(ext, c->L, sizeof ext);
        if (c->mbs) { /* the macro-block owning the cell, and its copy */
            const ref_mb *b = &c->mbs[(owner_of(c0[2], c->nmb[2]) * c->nmb[1] + owner_of(c0[1], c->nmb[1])) *
                                          c->nmb[0] +
                                      owner_of(c0[0], c->nmb[0])];
            if (b->lvl) {
                /* a level: the cell of the extended grid (e = g + 1) between
                 * whose centres the sample lies */
                const double fl = (double)(1u << b->lvl);
                for (a = 0; a < 3; a++) {
                    if (c->L[a] == 1) {
                        c0[a] = c1[a] = 1;
                        f[a] = 0;
                    } else {
                        const double De = dctvol_level_dim(c->L[a], b->lvl) + 2.0;
                        double e = (q[a] - (fl - 1) / 2) / fl + 1, fe = floor(e);
                        fe = fe > De - 2 ? De - 2 : fe < 0 ? 0 : fe;
                        c0[a] = (uint32_t)fe;
                        c1[a] = c0[a] + 1;
                        f[a] = e - fe;
                    }
                }
            }
            vv = b->v;
            al = b->alpha;
            rgb = b->rgb;
            memcpy(org, b->org, sizeof org);
            memcpy(ext, b->ext, sizeof ext);
            for (a = 0; a < 3; a++)
                assert_true(c1[a] - org[a] < ext[a]); /* the 8 corners lie in the macro-block */
        }
        for (i = 0; i < 8; i++) {
            uint32_t x = (i & 1 ? c1[0] : c0[0]) - org[0], y = (i & 2 ? c1[1] : c0[1]) - org[1],
                     z = (i & 4 ? c1[2] : c0[2]) - org[2];
            double w = (i & 1 ? f[0] : 1 - f[0]) * (i & 2 ? f[1] : 1 - f[1]) * (i & 4 ? f[2] : 1 - f[2]);
            size_t j = ((size_t)z * ext[1] + y) * ext[0] + x;
            if (c->mode == DCTVOL_MODE_MIP) {
                val += w * vv[j];
            } else {
                double wa = w * al[j];
                A += wa;
                Cp[0] += wa * rgb[3 * j];
                Cp[1] += wa * rgb[3 * j + 1];
                Cp[2] += wa * rgb[3 * j + 2];
            }
        }
        if (c->mode == DCTVOL_MODE_MIP) {
            mx = dmax(mx, val);
            any = 1;
        } else {
            for (a = 0; a < 3; a++)
                col[a] += (1 - acc) * Cp[a];
            acc += (1 - acc) * A;
        }
    }
    if (c->mode == DCTVOL_MODE_MIP) {
        if (any) {
            double g = (mx - c->w0) / (c->w1 - c->w0);
            g = g < 0 ? 0 : g > 1 ? 1 : g;
            out[0] = out[1] = out[2] = g;
            out[3] = 1;
        }
    } else {
        out[0] = col[0];
        out[1] = col[1];
        out[2] = col[2];
        out[3] = acc;
    }
}

static uint8_t to8(double x)
{
    x = x < 0 ? 0 : x > 1 ? 1 : x;
    return (uint8_t)floor(255 * x + 0.5);
}

/* A reference image. */
typedef struct rimg {
    uint32_t W, H;
    double *px;        /* 4 per pixel */
    uint8_t *rgba8;    /* round(255 x) */
    uint8_t *near;     /* 1: the pixel's ray has a sample within NEAR_EPS of a face */
    uint32_t *ns;      /* samples per pixel */
    uint64_t samples;
    uint32_t near_px;
} rimg;

/* Reference image: of the volume vol, or (file not NULL) of every
 * macro-block's own copy in file. */
static void ref_render_ex(const int32_t *vol, const uint8_t *file, size_t size, const dctvol_info *info,
                          const dctvol_camera *cam, const dctvol_transfer *tf, float termination, rimg *out)
{
    ref_ctx c;
    uint32_t x, y;
    size_t n;
    ref_setup_ex(&c, vol, file, size, info, cam, tf, termination);
    out->W = cam->width;
    out->H = cam->height;
    n = (size_t)out->W * out->H;
    out->px = (double *)malloc(4 * n * sizeof(double));
    out->rgba8 = (uint8_t *)malloc(4 * n);
    out->near = (uint8_t *)malloc(n);
    out->ns = (uint32_t *)malloc(n * sizeof(uint32_t));
    out->samples = 0;
    out->near_px = 0;
    for (y = 0; y < out->H; y++)
        for (x = 0; x < out->W; x++) {
            size_t i = (size_t)y * out->W + x;
            int k, nr;
            ref_ray(&c, x, y, out->px + 4 * i, &out->ns[i], &nr);
            out->near[i] = (uint8_t)nr;
            out->near_px += (uint32_t)nr;
            out->samples += out->ns[i];
            for (k = 0; k < 4; k++)
                out->rgba8[4 * i + k] = to8(out->px[4 * i + k]);
        }
    ref_release(&c);
}

static void ref_render(const int32_t *vol, const dctvol_info *info, const dctvol_camera *cam,
                       const dctvol_transfer *tf, float termination, rimg *out)
{
    ref_render_ex(vol, NULL, 0, info, cam, tf, termination, out);
}

static void rimg_free(rimg *r)
{
    free(r->px);
    free(r->rgba8);
    free(r->near);
    free(r->ns);
    memset(r, 0, sizeof *r);
}

/* ---- comparing 8-bit images -------------------------------------------------- */

typedef struct cmp8 {
    int maxd;             /* largest |a - b| of any channel */
    double psnr;          /* over all four channels; 99 when identical */
    uint32_t excluded;    /* pixels left out (mask) */
    uint32_t differ;      /* pixels with any difference */
    uint32_t wx, wy, wc;  /* where the largest difference is */
} cmp8;

static void compare8(const uint8_t *a, const uint8_t *b, const uint8_t *mask, uint32_t W, uint32_t H, cmp8 *r)
{
    double se = 0;
    size_t cnt = 0;
    uint32_t x, y, k;
    memset(r, 0, sizeof *r);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            size_t i = (size_t)y * W + x;
            int any = 0;
            if (mask && mask[i]) {
                r->excluded++;
                continue;
            }
            for (k = 0; k < 4; k++) {
                int d = abs((int)a[4 * i + k] - (int)b[4 * i + k]);
                se += (double)d * d;
                cnt++;
                any |= d != 0;
                if (d > r->maxd) {
                    r->maxd = d;
                    r->wx = x;
                    r->wy = y;
                    r->wc = k;
                }
            }
            r->differ += (uint32_t)any;
        }
    r->psnr = se == 0 || cnt == 0 ? 99.0 : 10 * log10(255.0 * 255.0 / (se / (double)cnt));
}

/* ---- driving the renderer ---------------------------------------------------- */

static dctvol_renderer g_r;   /* ~250 KiB: not on the stack */
static dctvol_decoder g_dec;

static void opts_make(dctvol_render_opts *o, unsigned path, float termination)
{
    memset(o, 0, sizeof *o);
    o->path = path;
    o->termination = termination;
    o->jitter = g_jitter ? DCTVOL_JITTER_ON : DCTVOL_JITTER_OFF;
    o->lod = g_ref_lod; /* the reference's frame level (0 unless a level test sets it) */
}

/* Render the tile (x0, y0, w, h) of c's file, accumulation rows of stride_px
 * pixels, finish into out (rows of out_stride bytes). */
static int render_tile(const tcase *c, const dctvol_camera *cam, const dctvol_transfer *tf,
                       const dctvol_render_opts *o, uint32_t x0, uint32_t y0, uint32_t w, uint32_t h,
                       size_t stride_px, uint8_t *out, size_t out_stride, dctvol_render_stats *st)
{
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_tile tile;
    uint16_t *buf;
    int rc;
    dctvol_source_memory(&src, &m, c->file, c->size);
    rc = dctvol_decoder_open(&g_dec, &src, NULL);
    if (rc)
        return rc;
    dctvol_decoder_info(&g_dec, &info);
    rc = dctvol_render_init(&g_r, &info, cam, tf, o);
    if (rc)
        return rc;
    buf = (uint16_t *)malloc(((stride_px ? stride_px : w) * h + 1) * 4 * sizeof(uint16_t));
    memset(&tile, 0, sizeof tile);
    tile.x0 = x0;
    tile.y0 = y0;
    tile.width = w;
    tile.height = h;
    tile.stride = stride_px;
    tile.rgba = buf;
    rc = dctvol_tile_clear(&tile);
    if (!rc)
        rc = dctvol_render(&g_r, &g_dec, &tile);
    if (!rc)
        rc = dctvol_render_finish(&g_r, &tile, out, out_stride);
    if (!rc && st)
        rc = dctvol_render_get_stats(&g_r, st);
    free(buf);
    return rc;
}

static int render_full(const tcase *c, const dctvol_camera *cam, const dctvol_transfer *tf,
                       const dctvol_render_opts *o, uint8_t *out, dctvol_render_stats *st)
{
    return render_tile(c, cam, tf, o, 0, 0, cam->width, cam->height, 0, out, (size_t)cam->width * 4, st);
}

/* The whole image with macro-block mb at levels[mb] (dctvol_render_mb_level,
 * in the view's order). */
static int render_levels(const tcase *c, const dctvol_camera *cam, const dctvol_transfer *tf,
                         const dctvol_render_opts *o, const unsigned *levels, uint8_t *out)
{
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_info info;
    dctvol_tile tile;
    uint16_t *buf;
    uint32_t k;
    int rc;
    dctvol_source_memory(&src, &m, c->file, c->size);
    if ((rc = dctvol_decoder_open(&g_dec, &src, NULL)) != 0)
        return rc;
    dctvol_decoder_info(&g_dec, &info);
    if ((rc = dctvol_render_init(&g_r, &info, cam, tf, o)) != 0)
        return rc;
    buf = (uint16_t *)malloc((size_t)cam->width * cam->height * 4 * sizeof(uint16_t));
    memset(&tile, 0, sizeof tile);
    tile.width = cam->width;
    tile.height = cam->height;
    tile.rgba = buf;
    rc = dctvol_tile_clear(&tile);
    for (k = 0; !rc && k < info.mb_total; k++) {
        const uint32_t mb = dctvol_render_order_at(&g_r, k);
        rc = dctvol_render_mb_level(&g_r, &g_dec, mb, levels[mb], &tile);
    }
    if (!rc)
        rc = dctvol_render_finish(&g_r, &tile, out, (size_t)cam->width * 4);
    free(buf);
    return rc;
}

/* ---- cameras and transfer functions ------------------------------------------ */

static void cam_angles(dctvol_camera *cam, double az, double el, double roll, uint32_t W, uint32_t H)
{
    memset(cam, 0, sizeof *cam);
    cam->azimuth = (float)az;
    cam->elevation = (float)el;
    cam->roll = (float)roll;
    cam->width = W;
    cam->height = H;
    cam->zoom = 1;
    cam->step = 0.5f;
}

/* The same view as a matrix (rows R, U, D). */
static void cam_to_matrix(dctvol_camera *cam)
{
    double R[3], U[3], D[3];
    int i;
    view_axes(cam, R, U, D);
    for (i = 0; i < 3; i++) {
        cam->matrix[i] = (float)R[i];
        cam->matrix[3 + i] = (float)U[i];
        cam->matrix[6 + i] = (float)D[i];
    }
    cam->use_matrix = 1;
}

/* A uniformly random rotation (quaternion); rows R, U, D; D flipped with
 * probability 1/2, so both handednesses occur. */
static void cam_random_matrix(dctvol_camera *cam, uint64_t *rs)
{
    double q[4], l = 0, m[9];
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = urand(rs) * 2 - 1;
        l += q[i] * q[i];
    }
    l = sqrt(l);
    for (i = 0; i < 4; i++)
        q[i] /= l;
    m[0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
    m[1] = 2 * (q[1] * q[2] - q[0] * q[3]);
    m[2] = 2 * (q[1] * q[3] + q[0] * q[2]);
    m[3] = 2 * (q[1] * q[2] + q[0] * q[3]);
    m[4] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
    m[5] = 2 * (q[2] * q[3] - q[0] * q[1]);
    m[6] = 2 * (q[1] * q[3] - q[0] * q[2]);
    m[7] = 2 * (q[2] * q[3] + q[0] * q[1]);
    m[8] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
    if (t_rand(rs) & 1)
        for (i = 6; i < 9; i++)
            m[i] = -m[i];
    for (i = 0; i < 9; i++)
        cam->matrix[i] = (float)m[i];
    cam->use_matrix = 1;
}

/* A random view: angles, zoom 0.8..1.4, pan +-4 pixels, step 0.4..0.9. */
static void cam_random(dctvol_camera *cam, uint64_t *rs, uint32_t W, uint32_t H)
{
    cam_angles(cam, urand(rs) * 360, urand(rs) * 170 - 85, urand(rs) * 360, W, H);
    cam->zoom = (float)(0.8 + 0.6 * urand(rs));
    cam->pan[0] = (float)(urand(rs) * 8 - 4);
    cam->pan[1] = (float)(urand(rs) * 8 - 4);
    cam->step = (float)(0.4 + 0.5 * urand(rs));
}

enum { TF_SHADE_GW, TF_PLAIN, TF_GW, TF_SHADE, TF_NCONF };
static const char *const tf_names[TF_NCONF] = {"gw+shading", "plain", "gw", "shading"};

/* A composite transfer function over [lo, hi] (the value range): transparent
 * below 10 %, rising through the phantom's soft tissues, skull translucent;
 * colour ramp; conf chooses gradient weighting and shading. */
static void tf_make(dctvol_transfer *tf, double lo, double hi, int conf)
{
    double F = hi - lo;
    memset(tf, 0, sizeof *tf);
    tf->mode = DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 5;
    tf->alpha[0].value = (float)(lo + 0.10 * F);
    tf->alpha[0].alpha = 0;
    tf->alpha[1].value = (float)(lo + 0.18 * F);
    tf->alpha[1].alpha = 0.05f;
    tf->alpha[2].value = (float)(lo + 0.32 * F);
    tf->alpha[2].alpha = 0.25f;
    tf->alpha[3].value = (float)(lo + 0.60 * F);
    tf->alpha[3].alpha = 0.35f;
    tf->alpha[4].value = (float)(lo + 0.95 * F);
    tf->alpha[4].alpha = 0.45f;
    tf->ncolor = 3;
    tf->color[0].value = (float)(lo + 0.05 * F);
    tf->color[0].rgb[0] = 0.2f;
    tf->color[0].rgb[1] = 0.4f;
    tf->color[0].rgb[2] = 0.9f;
    tf->color[1].value = (float)(lo + 0.30 * F);
    tf->color[1].rgb[0] = 0.9f;
    tf->color[1].rgb[1] = 0.5f;
    tf->color[1].rgb[2] = 0.2f;
    tf->color[2].value = (float)(lo + 1.00 * F);
    tf->color[2].rgb[0] = 1.0f;
    tf->color[2].rgb[1] = 1.0f;
    tf->color[2].rgb[2] = 0.85f;
    tf->gradient_weight = conf == TF_SHADE_GW || conf == TF_GW;
    tf->gradient_full = (float)(F / 6);
    tf->shading = conf == TF_SHADE_GW || conf == TF_SHADE;
    tf->ambient = 0.3f;
    tf->diffuse = 0.6f;
    tf->specular = 0.25f;
    tf->shininess = 12;
    if (conf == TF_SHADE_GW) {
        tf->nlights = 2;
        tf->light[0][2] = 1;
        tf->light[1][0] = 0.6f;
        tf->light[1][1] = 0.5f;
        tf->light[1][2] = 0.6f;
    }
}

/* One constant opacity and colour everywhere: gradient weighting and shading off. */
static void tf_const(dctvol_transfer *tf, float alpha, float r, float g, float b)
{
    memset(tf, 0, sizeof *tf);
    tf->nalpha = 1;
    tf->alpha[0].alpha = alpha;
    tf->ncolor = 1;
    tf->color[0].rgb[0] = r;
    tf->color[0].rgb[1] = g;
    tf->color[0].rgb[2] = b;
}

static void tf_mip(dctvol_transfer *tf, float w0, float w1)
{
    tf_const(tf, 0.5f, 1, 1, 1);
    tf->mode = DCTVOL_MODE_MIP;
    tf->mip_window[0] = w0;
    tf->mip_window[1] = w1;
}

/* ---- order ------------------------------------------------------------------ */

/* World interval of the cells owned by macro-block i of n along an axis of L
 * voxels (eq. 14; the last cell L-2 ends at L-1). */
static void owned_interval(uint32_t L, uint32_t i, uint32_t n, double s, double *lo, double *hi)
{
    uint32_t olo = i == 0 ? 0 : 29 * i + 1, ohi = i + 1 == n ? L - 1 : 29 * i + 29, a, b;
    dctvol_mb_owned(L, i, &a, &b);
    assert_int_equal(a, olo);
    assert_int_equal(b, ohi);
    *lo = olo * s;
    *hi = (i + 1 == n ? (double)(L - 1) : (double)ohi + 1) * s;
}

static void test_order(void **state)
{
    static const struct {
        uint32_t d[3];
        float sp[3];
    } shapes[] = {
        {{37, 35, 33}, {1, 1, 1}},    {{61, 33, 62}, {1, 1, 2}},    {{90, 20, 45}, {0.7f, 1.3f, 1}},
        {{8, 70, 33}, {1, 1, 1}},     {{33, 90, 61}, {2, 1, 0.5f}}, {{64, 64, 64}, {1, 1, 1}},
        {{90, 90, 90}, {1, 1, 1}},    {{2, 40, 3}, {1, 1, 1}},      {{1, 61, 33}, {1, 1, 1}},
        {{70, 40, 67}, {0.7f, 1.3f, 1}},
    };
    static const float fixed_views[][3] = {{0, 0, 0},   {90, 0, 0},   {180, 0, 30}, {270, 0, 0},
                                           {0, 90, 0},  {0, -90, 0},  {45, 45, 0},  {225, -35, 10},
                                           {135, 20, 0}, {315, -60, 200}};
    uint64_t rs = 77;
    size_t si;
    unsigned nviews = 0, nrays = 0, ncross = 0;
    (void)state;
    for (si = 0; si < sizeof shapes / sizeof shapes[0]; si++) {
        tvol t;
        uint8_t *file;
        size_t size;
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_info info;
        dctvol_transfer tf;
        uint32_t rank[27], total, k, v;
        tvol_make(&t, VOL_CONST, shapes[si].d[0], shapes[si].d[1], shapes[si].d[2], DCTVOL_U8, 8, 7);
        file = encode_vol(&t, shapes[si].sp, 1, &size);
        dctvol_source_memory(&src, &m, file, size);
        assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
        dctvol_decoder_info(&g_dec, &info);
        total = info.mb_total;
        assert_true(total <= 27);
        tf_const(&tf, 0.1f, 1, 1, 1);
        for (v = 0; v < 28; v++) {
            dctvol_camera cam;
            double R[3], U[3], D[3], ext[3];
            unsigned ray, a;
            if (v < 10)
                cam_angles(&cam, fixed_views[v][0], fixed_views[v][1], fixed_views[v][2], 32, 32);
            else
                cam_random(&cam, &rs, 32, 32);
            if (v >= 22 && v < 25)
                cam_to_matrix(&cam);
            else if (v >= 25)
                cam_random_matrix(&cam, &rs);
            assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, NULL), 0);
            for (k = 0; k < total; k++)
                rank[k] = UINT32_MAX;
            for (k = 0; k < total; k++) {
                uint32_t mb = dctvol_render_order_at(&g_r, k);
                assert_true(mb < total);
                assert_int_equal(rank[mb], UINT32_MAX); /* a permutation */
                rank[mb] = k;
            }
            view_axes(&cam, R, U, D);
            nviews++;
            for (a = 0; a < 3; a++)
                ext[a] = (info.dims[a] - 1) * (double)info.spacing[a];
            for (ray = 0; ray < 300; ray++) {
                double o[3], tin[27];
                uint32_t seq[27], nseq = 0, px, py, pz, j;
                for (a = 0; a < 3; a++)
                    o[a] = info.dims[a] == 1 ? 0 : (urand(&rs) * 1.1 - 0.05) * ext[a];
                for (pz = 0; pz < info.mb_count[2]; pz++)
                    for (py = 0; py < info.mb_count[1]; py++)
                        for (px = 0; px < info.mb_count[0]; px++) {
                            uint32_t p[3] = {px, py, pz};
                            double lo[3], hi[3], t0, t1;
                            for (a = 0; a < 3; a++) {
                                if (info.dims[a] == 1) { /* a flat axis: no crossing along it */
                                    lo[a] = -INFINITY;
                                    hi[a] = INFINITY;
                                } else {
                                    owned_interval(info.dims[a], p[a], info.mb_count[a], info.spacing[a], &lo[a],
                                                   &hi[a]);
                                }
                            }
                            if (line_box(o, D, lo, hi, &t0, &t1) && t1 - t0 > 1e-9) {
                                /* insert by entry depth */
                                j = nseq++;
                                while (j > 0 && tin[j - 1] > t0) {
                                    tin[j] = tin[j - 1];
                                    seq[j] = seq[j - 1];
                                    j--;
                                }
                                tin[j] = t0;
                                seq[j] = (pz * info.mb_count[1] + py) * info.mb_count[0] + px;
                            }
                        }
                nrays++;
                ncross += nseq > 1;
                for (j = 1; j < nseq; j++) {
                    if (rank[seq[j]] <= rank[seq[j - 1]]) {
                        print_message("order: dims %ux%ux%u spacing %g:%g:%g view %u (az %g el %g roll %g "
                                      "matrix %d): ray meets mb %u (rank %u) after mb %u (rank %u)\n",
                                      info.dims[0], info.dims[1], info.dims[2], info.spacing[0], info.spacing[1],
                                      info.spacing[2], v, cam.azimuth, cam.elevation, cam.roll, cam.use_matrix,
                                      seq[j], rank[seq[j]], seq[j - 1], rank[seq[j - 1]]);
                        fail();
                    }
                }
            }
        }
        free(file);
        tvol_free(&t);
    }
    print_message("order: %u views, %u rays (%u crossing >= 2 macro-blocks): depth order increasing in rank\n",
                  nviews, nrays, ncross);
}

/* ---- seam-free: block-wise rendering vs the whole-volume reference ------------- */

typedef struct figs {
    double min_psnr;
    int maxd;
    uint32_t images, excluded, pixels;
} figs;

static void figs_init(figs *f)
{
    memset(f, 0, sizeof *f);
    f->min_psnr = 99;
}

/* Render c with the renderer and compare with the reference image ref
 * (pixels whose rays have a sample within NEAR_EPS of a face left out).
 * maxd_ok < 0: no bound on the largest difference. */
static void check_one(const tcase *c, const rimg *ref, const dctvol_camera *cam, const dctvol_transfer *tf,
                      unsigned path, float term, double psnr_ok, int maxd_ok, figs *f, const char *what)
{
    dctvol_render_opts o;
    dctvol_render_stats st;
    uint8_t *img = (uint8_t *)malloc((size_t)cam->width * cam->height * 4);
    cmp8 r;
    int rc;
    opts_make(&o, path, term);
    rc = render_full(c, cam, tf, &o, img, &st);
    assert_int_equal(rc, 0);
    assert_int_equal(st.mb_total, c->info.mb_total);
    compare8(img, ref->rgba8, ref->near, cam->width, cam->height, &r);
    f->images++;
    f->excluded += r.excluded;
    f->pixels += cam->width * cam->height;
    if (r.psnr < f->min_psnr)
        f->min_psnr = r.psnr;
    if (r.maxd > f->maxd)
        f->maxd = r.maxd;
    if (r.psnr < psnr_ok || (maxd_ok >= 0 && r.maxd > maxd_ok)) {
        size_t i = (size_t)r.wy * cam->width + r.wx;
        print_message("%s: %s path %s, dims %ux%ux%u spacing %g:%g:%g, view az %g el %g roll %g matrix %d zoom %g "
                      "pan %g,%g step %g, %ux%u: PSNR %.2f dB, max diff %d at pixel (%u,%u) channel %u: "
                      "renderer %d,%d,%d,%d reference %d,%d,%d,%d (%.5f %.5f %.5f %.5f), %u pixels differ\n",
                      what, path ? "fixed" : "float", tf->mode == DCTVOL_MODE_MIP ? "MIP" : "composite",
                      c->info.dims[0], c->info.dims[1], c->info.dims[2], c->info.spacing[0], c->info.spacing[1],
                      c->info.spacing[2], cam->azimuth, cam->elevation, cam->roll, cam->use_matrix, cam->zoom,
                      cam->pan[0], cam->pan[1], cam->step, cam->width, cam->height, r.psnr, r.maxd, r.wx, r.wy,
                      r.wc, img[4 * i], img[4 * i + 1], img[4 * i + 2], img[4 * i + 3], ref->rgba8[4 * i],
                      ref->rgba8[4 * i + 1], ref->rgba8[4 * i + 2], ref->rgba8[4 * i + 3], ref->px[4 * i],
                      ref->px[4 * i + 1], ref->px[4 * i + 2], ref->px[4 * i + 3], r.differ);
        free(img);
        fail();
    }
    free(img);
}

/* Both paths against one reference image: float within maxd_float and
 * psnr_float, fixed within psnr_fixed. The reference renders vol, or with
 * copies set every macro-block's own copy from c's file. */
static void check_paths(const tcase *c, const int32_t *vol, int copies, const dctvol_camera *cam,
                        const dctvol_transfer *tf, float term, double psnr_float, int maxd_float, double psnr_fixed,
                        figs *ffl, figs *ffx, const char *what)
{
    rimg ref;
    ref_render_ex(vol, copies ? c->file : NULL, c->size, &c->info, cam, tf, term, &ref);
    check_one(c, &ref, cam, tf, DCTVOL_PATH_FLOAT, term, psnr_float, maxd_float, ffl, what);
    check_one(c, &ref, cam, tf, DCTVOL_PATH_FIXED, term, psnr_fixed, -1, ffx, what);
    rimg_free(&ref);
}

static void test_seam_free(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        float sp[3];
    } vols[] = {
        {VOL_PHANTOM, {37, 35, 33}, {1, 1, 1}},      {VOL_PHANTOM, {61, 33, 62}, {1, 1, 2}},
        {VOL_PHANTOM, {29, 29, 29}, {0.7f, 1.3f, 1}}, {VOL_PHANTOM, {70, 40, 67}, {1, 1, 1}},
        {VOL_PHANTOM, {70, 40, 67}, {0.7f, 1.3f, 1}}, {VOL_SMOOTH, {61, 33, 62}, {0.7f, 1.3f, 1}},
        {VOL_SMOOTH, {37, 35, 33}, {1, 1, 2}},
    };
    static const uint32_t sizes[3][2] = {{48, 40}, {41, 47}, {64, 64}};
    uint64_t rs = 2024;
    figs ffl, ffx, fsh, fsx, cfl, cfx;
    size_t vi;
    int32_t worst_overlap = 0;
    (void)state;
    skip_if_quick();
    figs_init(&ffl);
    figs_init(&ffx);
    figs_init(&fsh);
    figs_init(&fsx);
    figs_init(&cfl);
    figs_init(&cfx);
    for (vi = 0; vi < sizeof vols / sizeof vols[0]; vi++) {
        tcase c;
        unsigned view;
        int32_t dis;
        tcase_make(&c, vols[vi].kind, vols[vi].d[0], vols[vi].d[1], vols[vi].d[2], DCTVOL_U16, 16, 0, vols[vi].sp,
                   SCALE_FINE);
        dis = overlap_disagreement(&c);
        assert_true(dis <= 4); /* the premise of the strict bound: copies agree to 4 of 65535 */
        if (dis > worst_overlap)
            worst_overlap = dis;
        for (view = 0; view < 3; view++) {
            dctvol_camera cam;
            int conf;
            cam_random(&cam, &rs, sizes[view][0], sizes[view][1]);
            if (view == 2)
                cam_to_matrix(&cam);
            for (conf = 0; conf < TF_NCONF; conf++) {
                dctvol_transfer tf;
                tf_make(&tf, c.info.vmin, c.info.vmax, conf);
                /* whole-volume reference on the owner's voxels; without gradient weighting,
                 * shading of (near) flat regions turns the overlap copies' differences of a
                 * few units into different normals: there PSNR only */
                if (conf == TF_SHADE)
                    check_paths(&c, c.dec, 0, &cam, &tf, 1.0f, 50, -1, 50, &fsh, &fsx, tf_names[conf]);
                else
                    check_paths(&c, c.dec, 0, &cam, &tf, 1.0f, 50, 1, 50, &ffl, &ffx, tf_names[conf]);
                /* the owner-copy reference: exact for every configuration */
                check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &cfl, &cfx, tf_names[conf]);
            }
        }
        tcase_free(&c);
    }
    print_message("seam-free (16-bit, s = 1/64, overlap copies within %d) vs whole-volume reference: float %u "
                  "images min PSNR %.2f dB max diff %d, fixed min PSNR %.2f dB max diff %d; shading without "
                  "gradient weighting: float min PSNR %.2f dB max diff %d, fixed %.2f dB max %d; %u of %u pixels "
                  "left out (sample within %g of a face)\n",
                  worst_overlap, ffl.images, ffl.min_psnr, ffl.maxd, ffx.min_psnr, ffx.maxd, fsh.min_psnr, fsh.maxd,
                  fsx.min_psnr, fsx.maxd, ffl.excluded + fsh.excluded, ffl.pixels + fsh.pixels, NEAR_EPS);
    print_message("seam-free vs owner-copy reference (all 4 configurations): float %u images min PSNR %.2f dB max "
                  "diff %d, fixed min PSNR %.2f dB max diff %d\n",
                  cfl.images, cfl.min_psnr, cfl.maxd, cfx.min_psnr, cfx.maxd);
}

/* Levels of detail (RENDER.md section 8) against the reference's level
 * mode: every macro-block's copy of its cells at the level, on the level's
 * grid extended at the volume's faces, classified with 2^l times the
 * spacing, sampled at 2^l times the step; exact for both paths, every
 * configuration, MIP, early termination, levels 1-3, anisotropic spacing and
 * a flat axis. */
static void test_lod_reference(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        float sp[3];
        unsigned type, bits;
        double s;
    } vols[] = {
        {VOL_PHANTOM, {37, 35, 33}, {1, 1, 1}, DCTVOL_U16, 16, SCALE_FINE},
        {VOL_PHANTOM, {70, 40, 67}, {0.7f, 1.3f, 1}, DCTVOL_U16, 12, 1.0},
        {VOL_SMOOTH, {61, 33, 62}, {1, 1, 2}, DCTVOL_U8, 8, 1.0},
        {VOL_PHANTOM, {45, 1, 38}, {1, 1, 1}, DCTVOL_I16, 16, 0.5},
    };
    static const uint32_t sizes[2][2] = {{48, 40}, {41, 47}};
    uint64_t rs = 1414;
    figs ffl, ffx, ftl, ftx;
    size_t vi;
    (void)state;
    skip_if_quick();
    figs_init(&ffl);
    figs_init(&ffx);
    figs_init(&ftl);
    figs_init(&ftx);
    for (vi = 0; vi < sizeof vols / sizeof vols[0]; vi++) {
        tcase c;
        unsigned lvl, view;
        tcase_make(&c, vols[vi].kind, vols[vi].d[0], vols[vi].d[1], vols[vi].d[2], vols[vi].type, vols[vi].bits, 0,
                   vols[vi].sp, vols[vi].s);
        for (lvl = 1; lvl <= 3; lvl++)
            for (view = 0; view < 2; view++) {
                dctvol_camera cam;
                int conf;
                cam_random(&cam, &rs, sizes[view][0], sizes[view][1]);
                if (view == 1)
                    cam_to_matrix(&cam);
                g_ref_lod = lvl;
                for (conf = 0; conf <= TF_NCONF; conf++) {
                    dctvol_transfer tf;
                    if (conf == TF_NCONF)
                        tf_mip(&tf, 0, 0);
                    else
                        tf_make(&tf, c.info.vmin, c.info.vmax, conf);
                    check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &ffl, &ffx,
                                conf == TF_NCONF ? "lod MIP" : tf_names[conf]);
                    /* early termination (0.98): the rows behind terminated
                     * rays are left out at a level too (dctvol__live_rows); a
                     * ray may stop one sample apart from the reference's at
                     * the threshold, as at level 0 (test_termination's bound) */
                    if (conf == TF_SHADE_GW || conf == TF_PLAIN)
                        check_paths(&c, NULL, 1, &cam, &tf, 0.98f, 40, (int)ceil(0.02 * 255) + 1, 40, &ftl, &ftx,
                                    "lod, termination 0.98");
                }
                g_ref_lod = 0;
            }
        tcase_free(&c);
    }
    print_message("levels 1-3 vs the reference's level mode: float %u images min PSNR %.2f dB max diff %d, fixed "
                  "min PSNR %.2f dB max diff %d; with termination 0.98: float %u images min PSNR %.2f dB max diff "
                  "%d, fixed min PSNR %.2f dB\n",
                  ffl.images, ffl.min_psnr, ffl.maxd, ffx.min_psnr, ffx.maxd, ftl.images, ftl.min_psnr, ftl.maxd,
                  ftx.min_psnr);
}

/* Macro-blocks at different levels in one frame (dctvol_render_mb_level):
 * exact against the reference with the same level per macro-block, and no
 * seam: against the full-resolution reference the mixed picture is no
 * worse than the coarser level alone (its error is the levels', not the
 * boundaries'). */
static void test_lod_mixed(void **state)
{
    static const unsigned pairs[3][3] = {{0, 2, 0}, {1, 3, 1}, {0, 1, 0}}; /* fine, coarse, frame level */
    uint64_t rs = 77;
    size_t pi;
    (void)state;
    skip_if_quick();
    for (pi = 0; pi < 3; pi++) {
        static const float sp[3] = {1, 1, 1};
        tcase c;
        unsigned view;
        tcase_make(&c, VOL_PHANTOM, 90, 64, 61, DCTVOL_U16, 12, 0, sp, 1.0);
        for (view = 0; view < 2; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            dctvol_render_opts o;
            rimg ref, full;
            unsigned *lv = (unsigned *)malloc(c.info.mb_total * sizeof *lv), *coarse = (unsigned *)malloc(c.info.mb_total * sizeof *lv);
            uint8_t *img = (uint8_t *)malloc((size_t)64 * 64 * 4), *imgc = (uint8_t *)malloc((size_t)64 * 64 * 4);
            uint32_t mb;
            cmp8 r, rm, rc;
            unsigned path;
            cam_random(&cam, &rs, 64, 64);
            tf_make(&tf, c.info.vmin, c.info.vmax, view ? TF_SHADE_GW : TF_PLAIN);
            for (mb = 0; mb < c.info.mb_total; mb++) {
                const uint32_t px = mb % c.info.mb_count[0], py = mb / c.info.mb_count[0] % c.info.mb_count[1],
                               pz = mb / c.info.mb_count[0] / c.info.mb_count[1];
                lv[mb] = (px + py + pz) & 1 ? pairs[pi][1] : pairs[pi][0]; /* a checkerboard of levels */
                coarse[mb] = pairs[pi][1];
            }
            /* the full-resolution reference, at the frame's step */
            g_ref_lod = pairs[pi][2];
            g_ref_levels = NULL;
            {
                static unsigned zero[64];
                memset(zero, 0, sizeof zero);
                assert_true(c.info.mb_total <= 64);
                g_ref_levels = zero;
                ref_render_ex(NULL, c.file, c.size, &c.info, &cam, &tf, 1.0f, &full);
            }
            g_ref_levels = lv;
            ref_render_ex(NULL, c.file, c.size, &c.info, &cam, &tf, 1.0f, &ref);
            g_ref_levels = NULL;
            for (path = 0; path < 2; path++) {
                opts_make(&o, path, 1.0f);
                assert_int_equal(render_levels(&c, &cam, &tf, &o, lv, img), 0);
                compare8(img, ref.rgba8, ref.near, 64, 64, &r);
                if (r.psnr < 50 || (path == DCTVOL_PATH_FLOAT && r.maxd > 1))
                    fail_msg("mixed levels %u/%u, %s path: PSNR %.2f dB, max diff %d against the reference", pairs[pi][0],
                             pairs[pi][1], path ? "fixed" : "float", r.psnr, r.maxd);
                assert_int_equal(render_levels(&c, &cam, &tf, &o, coarse, imgc), 0);
                compare8(img, full.rgba8, full.near, 64, 64, &rm);
                compare8(imgc, full.rgba8, full.near, 64, 64, &rc);
                print_message("levels %u and %u in a checkerboard (frame level %u, %s, %s path): %.2f dB against the "
                              "full-resolution reference; level %u alone %.2f dB\n",
                              pairs[pi][0], pairs[pi][1], pairs[pi][2], view ? "gw+shading" : "plain",
                              path ? "fixed" : "float", rm.psnr, pairs[pi][1], rc.psnr);
                assert_true(rm.psnr >= rc.psnr - 0.5);
            }
            g_ref_lod = 0;
            rimg_free(&ref);
            rimg_free(&full);
            free(lv);
            free(coarse);
            free(img);
            free(imgc);
        }
        tcase_free(&c);
    }
}

/* Lossy 8-bit data: the overlap copies differ, so the block-wise image can
 * not equal a whole-volume one (measured, reported); it equals the
 * owner-copy reference. */
static void test_seam_lossy_figures(void **state)
{
    static const float one[3] = {1, 1, 1};
    uint64_t rs = 99;
    figs ffl, ffx, cfl, cfx;
    tcase c;
    unsigned view;
    int32_t dis;
    (void)state;
    skip_if_quick();
    figs_init(&ffl);
    figs_init(&ffx);
    figs_init(&cfl);
    figs_init(&cfx);
    tcase_make(&c, VOL_PHANTOM, 70, 40, 67, DCTVOL_U8, 8, 0, one, 1.0);
    dis = overlap_disagreement(&c);
    for (view = 0; view < 3; view++) {
        dctvol_camera cam;
        int conf;
        cam_random(&cam, &rs, 48, 48);
        for (conf = 0; conf < TF_NCONF; conf++) {
            dctvol_transfer tf;
            tf_make(&tf, c.info.vmin, c.info.vmax, conf);
            check_paths(&c, c.dec, 0, &cam, &tf, 1.0f, 20, -1, 20, &ffl, &ffx, tf_names[conf]);
            check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &cfl, &cfx, tf_names[conf]);
        }
    }
    print_message("lossy u8 phantom s = 1 (overlap copies differ by up to %d): vs whole-volume reference (owner's "
                  "voxels) float min PSNR %.2f dB max diff %d, fixed min PSNR %.2f dB max diff %d; vs owner-copy "
                  "reference float min PSNR %.2f dB max diff %d, fixed min PSNR %.2f dB max diff %d\n",
                  dis, ffl.min_psnr, ffl.maxd, ffx.min_psnr, ffx.maxd, cfl.min_psnr, cfl.maxd, cfx.min_psnr,
                  cfx.maxd);
    tcase_free(&c);
}

/* dctvol_render_mb one at a time in dctvol_render_order_at order is
 * dctvol_render. */
static void test_render_mb_sequence(void **state)
{
    static const float sp[3] = {1, 1, 2};
    uint64_t rs = 5;
    tcase c;
    unsigned view;
    (void)state;
    tcase_make(&c, VOL_PHANTOM, 61, 33, 62, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
    for (view = 0; view < 4; view++) {
        dctvol_camera cam;
        dctvol_transfer tf;
        dctvol_render_opts o;
        dctvol_source src;
        dctvol_mem_reader m;
        dctvol_tile tile;
        uint8_t *a = (uint8_t *)malloc(40 * 36 * 4), *b = (uint8_t *)malloc(40 * 36 * 4);
        uint32_t k;
        cam_random(&cam, &rs, 40, 36);
        tf_make(&tf, c.info.vmin, c.info.vmax, view & 1 ? TF_SHADE_GW : TF_PLAIN);
        opts_make(&o, view >> 1, 0);
        assert_int_equal(render_full(&c, &cam, &tf, &o, a, NULL), 0);
        dctvol_source_memory(&src, &m, c.file, c.size);
        assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
        assert_int_equal(dctvol_render_init(&g_r, &c.info, &cam, &tf, &o), 0);
        memset(&tile, 0, sizeof tile);
        tile.width = 40;
        tile.height = 36;
        tile.rgba = (uint16_t *)malloc(40 * 36 * 8);
        assert_int_equal(dctvol_tile_clear(&tile), 0);
        for (k = 0; k < c.info.mb_total; k++)
            assert_int_equal(dctvol_render_mb(&g_r, &g_dec, dctvol_render_order_at(&g_r, k), &tile), 0);
        assert_true(dctvol_render_mb(&g_r, &g_dec, c.info.mb_total, &tile) < 0); /* no such macro-block */
        assert_true(dctvol_render_mb(&g_r, &g_dec, 0, NULL) < 0);
        assert_int_equal(dctvol_render_finish(&g_r, &tile, b, 40 * 4), 0);
        assert_memory_equal(a, b, 40 * 36 * 4);
        free(tile.rgba);
        free(a);
        free(b);
    }
    tcase_free(&c);
}

/* ---- early termination --------------------------------------------------------- */

static void test_termination(void **state)
{
    static const float sp[3] = {1, 1, 1};
    uint64_t rs = 31;
    tcase c;
    unsigned view;
    int worst = 0;
    double min_psnr = 99;
    uint64_t s_term = 0, s_all = 0;
    const int bound = (int)ceil(0.02 * 255) + 1; /* 1 - the default termination */
    (void)state;
    tcase_make(&c, VOL_PHANTOM, 70, 40, 67, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
    for (view = 0; view < 4; view++) {
        dctvol_camera cam;
        dctvol_transfer tf;
        unsigned path;
        cam_random(&cam, &rs, 48, 44);
        tf_make(&tf, c.info.vmin, c.info.vmax, view & 1 ? TF_SHADE_GW : TF_PLAIN);
        /* fairly opaque, so that many rays terminate */
        tf.alpha[2].alpha = 0.6f;
        tf.alpha[3].alpha = 0.8f;
        tf.alpha[4].alpha = 0.9f;
        for (path = 0; path < 2; path++) {
            dctvol_render_opts o;
            dctvol_render_stats st1, st0;
            uint8_t *a = (uint8_t *)malloc(48 * 44 * 4), *b = (uint8_t *)malloc(48 * 44 * 4);
            rimg ref;
            cmp8 r;
            opts_make(&o, path, 0); /* default: 0.98 */
            assert_int_equal(render_full(&c, &cam, &tf, &o, a, &st0), 0);
            opts_make(&o, path, 1.0f);
            assert_int_equal(render_full(&c, &cam, &tf, &o, b, &st1), 0);
            compare8(a, b, NULL, 48, 44, &r);
            if (r.maxd > worst)
                worst = r.maxd;
            if (r.maxd > bound)
                print_message("termination: path %u view %u: pixel (%u,%u) channel %u differs by %d > %d\n", path,
                              view, r.wx, r.wy, r.wc, r.maxd, bound);
            assert_true(r.maxd <= bound);
            assert_true(st0.samples < st1.samples);
            s_term += st0.samples;
            s_all += st1.samples;
            /* and against the reference with termination */
            ref_render(c.dec, &c.info, &cam, &tf, 0, &ref);
            compare8(a, ref.rgba8, ref.near, 48, 44, &r);
            if (r.psnr < min_psnr)
                min_psnr = r.psnr;
            assert_true(r.maxd <= bound);
            rimg_free(&ref);
            free(a);
            free(b);
        }
    }
    print_message("termination 0.98 (default): max diff vs no termination %d (bound %d), samples %.1f %% of all; PSNR vs "
                  "reference with termination >= %.2f dB\n",
                  worst, bound, 100.0 * (double)s_term / (double)s_all, min_psnr);
    tcase_free(&c);
}

/* Opaque volume: one sample per ray, and macro-blocks behind opaque ones are
 * culled (not read). */
static void test_termination_culls(void **state)
{
    static const float sp[3] = {1, 1, 1};
    tcase c;
    dctvol_camera cam;
    dctvol_transfer tf;
    unsigned path;
    (void)state;
    tcase_make(&c, VOL_CONST, 70, 70, 70, DCTVOL_U8, 8, 100, sp, 1.0);
    cam_angles(&cam, 23, 17, 5, 40, 40);
    tf_const(&tf, 1, 1, 0.6f, 0.2f);
    for (path = 0; path < 2; path++) {
        dctvol_render_opts o;
        dctvol_render_stats st;
        uint8_t img[40 * 40 * 4];
        rimg ref;
        cmp8 r;
        uint32_t i, hit = 0, nearhit = 0;
        opts_make(&o, path, 0);
        assert_int_equal(render_full(&c, &cam, &tf, &o, img, &st), 0);
        ref_render(c.dec, &c.info, &cam, &tf, 0, &ref);
        compare8(img, ref.rgba8, ref.near, 40, 40, &r);
        assert_true(r.maxd <= 1);
        for (i = 0; i < 40 * 40; i++) {
            hit += ref.ns[i] > 0 && !ref.near[i];
            nearhit += ref.near[i];
        }
        print_message("opaque volume, path %u: %llu samples for %u rays (+%u uncertain), mb culled %u of %u, "
                      "rendered %u\n",
                      path, (unsigned long long)st.samples, hit, nearhit, st.mb_culled, st.mb_total, st.mb_rendered);
        assert_true(st.samples >= hit && st.samples <= hit + nearhit);
        assert_true(st.mb_culled > 0);
        rimg_free(&ref);
    }
    tcase_free(&c);
}

/* ---- analytic answers ------------------------------------------------------------- */

/* Constant volume, constant opacity and colour: a ray taking n samples gives
 * alpha 1 - (1 - a_s)^n, colour c times that, with a_s = 1 - (1 - a)^step
 * and n counted from the ray's chord through the box. */
static void test_slab_analytic(void **state)
{
    static const float sps[2][3] = {{1, 1, 1}, {0.7f, 1.3f, 1}};
    static const float rgb[3] = {1.0f, 0.6f, 0.2f}; /* exact in 8 bits */
    uint64_t rs = 4242;
    unsigned si, exact = 0, total = 0, skipped = 0;
    int worst[2] = {0, 0};
    (void)state;
    skip_if_quick();
    for (si = 0; si < 2; si++) {
        tcase c;
        unsigned view;
        tcase_make(&c, VOL_CONST, 61, 47, 70, DCTVOL_U16, 12, 1000, sps[si], 1.0);
        for (view = 0; view < 5; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            ref_ctx rc;
            double as;
            unsigned path;
            if (view == 0) {
                cam_angles(&cam, 0, 0, 0, 45, 37);
                cam.step = 0.37f; /* no sample on the faces y = 0, Y-1 */
            } else if (view == 1) {
                cam_angles(&cam, 90, 0, 0, 45, 37);
                cam.step = 0.41f;
            } else {
                cam_random(&cam, &rs, 45, 37);
            }
            tf_const(&tf, 0.05f, rgb[0], rgb[1], rgb[2]);
            ref_setup(&rc, c.dec, &c.info, &cam, &tf, 1.0f); /* geometry only */
            as = 1 - pow(1 - 0.05, rc.step);
            for (path = 0; path < 2; path++) {
                dctvol_render_opts o;
                dctvol_render_stats st;
                uint8_t img[45 * 37 * 4];
                uint64_t nsum = 0, nearsum = 0, nnear = 0;
                uint32_t x, y;
                opts_make(&o, path, 1.0f);
                assert_int_equal(render_full(&c, &cam, &tf, &o, img, &st), 0);
                for (y = 0; y < 37; y++)
                    for (x = 0; x < 45; x++) {
                        double o3[3], lo[3] = {0, 0, 0}, hi[3], t0, t1, acc, out[4];
                        long n = 0;
                        uint32_t ns;
                        int a, nr, k;
                        uint8_t want[4];
                        const uint8_t *got = img + 4 * ((size_t)y * 45 + x);
                        for (a = 0; a < 3; a++)
                            hi[a] = (c.info.dims[a] - 1) * (double)c.info.spacing[a];
                        ref_origin(&rc, x, y, o3);
                        if (line_box(o3, rc.D, lo, hi, &t0, &t1)) {
                            const double jt = ref_jitter(x, y); /* samples at (k + jt) dt */
                            double k0 = ceil(t0 / rc.dt - jt), k1 = floor(t1 / rc.dt - jt);
                            n = k1 >= k0 ? (long)(k1 - k0) + 1 : 0;
                        }
                        /* left out: a sample within NEAR_EPS of a face */
                        ref_ray(&rc, x, y, out, &ns, &nr);
                        if (nr) {
                            nearsum += ns;
                            nnear++;
                            skipped += path == 0;
                            continue;
                        }
                        assert_int_equal(ns, n); /* the reference agrees with the chord */
                        nsum += (uint64_t)n;
                        acc = 1 - pow(1 - as, (double)n);
                        for (k = 0; k < 3; k++)
                            want[k] = to8(rgb[k] * acc);
                        want[3] = to8(acc);
                        for (k = 0; k < 4; k++) {
                            int d = abs((int)got[k] - want[k]);
                            if (d > worst[path])
                                worst[path] = d;
                            if (d > 1)
                                print_message("slab: path %u spacing %g:%g:%g view %u pixel (%u,%u): n = %ld, "
                                              "channel %d is %d, analytic %d\n",
                                              path, sps[si][0], sps[si][1], sps[si][2], view, x, y, n, k, got[k],
                                              want[k]);
                            assert_true(d <= 1);
                        }
                        total += path == 0;
                        exact += path == 0 && !memcmp(got, want, 4);
                    }
                /* every sample composited, no skipping possible (alpha > 0 everywhere); rays
                 * with a sample on a face may differ by 2 */
                if (!(st.samples + 2 * nnear >= nsum + nearsum && st.samples <= nsum + nearsum + 2 * nnear))
                    print_message("slab: path %u view %u: renderer composited %llu samples, analytic %llu "
                                  "(+%llu on %llu uncertain rays)\n",
                                  path, view, (unsigned long long)st.samples, (unsigned long long)nsum,
                                  (unsigned long long)nearsum, (unsigned long long)nnear);
                assert_true(st.samples + 2 * nnear >= nsum + nearsum && st.samples <= nsum + nearsum + 2 * nnear);
            }
            ref_release(&rc);
        }
        tcase_free(&c);
    }
    print_message("slab 1-(1-a_s)^n: %u pixels, %u exact (float), max diff float %d fixed %d; %u left out\n",
                  total, exact, worst[0], worst[1], skipped);
}

/* Opaque box: alpha 255 where the ray's chord through the box of voxels of
 * opacity 1 is longer than dt (a sample with A = 1), 0 where the ray misses
 * the box grown by one voxel (every sample's cell has 8 transparent
 * corners), anything in between. */
static void test_opaque_box(void **state)
{
    static const float sps[3][3] = {{1, 1, 1}, {1, 1, 2}, {0.7f, 1.3f, 1}};
    static const uint32_t b0[3] = {12, 20, 9}, b1[3] = {50, 44, 40};
    uint64_t rs = 8;
    unsigned si, n255 = 0, n0 = 0, nfree = 0;
    (void)state;
    skip_if_quick();
    for (si = 0; si < 3; si++) {
        tcase c;
        unsigned view;
        uint32_t x, y, z;
        memset(&c, 0, sizeof c);
        tvol_make(&c.t, VOL_CONST, 64, 64, 64, DCTVOL_U8, 8, 0);
        for (z = b0[2]; z <= b1[2]; z++)
            for (y = b0[1]; y <= b1[1]; y++)
                for (x = b0[0]; x <= b1[0]; x++)
                    c.t.v[((size_t)z * 64 + y) * 64 + x] = 200;
        tcase_from(&c, sps[si], SCALE_FINE);
        for (view = 0; view < 5; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            ref_ctx rc;
            unsigned path;
            if (view == 0)
                cam_angles(&cam, 0, 0, 0, 48, 48);
            else
                cam_random(&cam, &rs, 48, 48);
            tf_const(&tf, 0, 1.0f, 0.6f, 0.2f);
            tf.nalpha = 2;
            tf.alpha[0].value = 99;
            tf.alpha[0].alpha = 0;
            tf.alpha[1].value = 100;
            tf.alpha[1].alpha = 1;
            ref_setup(&rc, c.dec, &c.info, &cam, &tf, 1.0f);
            for (path = 0; path < 2; path++) {
                dctvol_render_opts o;
                uint8_t img[48 * 48 * 4];
                opts_make(&o, path, 1.0f);
                assert_int_equal(render_full(&c, &cam, &tf, &o, img, NULL), 0);
                for (y = 0; y < 48; y++)
                    for (x = 0; x < 48; x++) {
                        double o3[3], ilo[3], ihi[3], olo[3], ohi[3], t0, t1;
                        const uint8_t *got = img + 4 * ((size_t)y * 48 + x);
                        int a, want;
                        for (a = 0; a < 3; a++) {
                            double s = c.info.spacing[a];
                            ilo[a] = b0[a] * s;
                            ihi[a] = b1[a] * s;
                            olo[a] = (b0[a] - 1) * s - 1e-4;
                            ohi[a] = (b1[a] + 1) * s + 1e-4;
                        }
                        ref_origin(&rc, x, y, o3);
                        if (line_box(o3, rc.D, ilo, ihi, &t0, &t1) && t1 - t0 > 1.05 * rc.dt)
                            want = 255;
                        else if (!line_box(o3, rc.D, olo, ohi, &t0, &t1))
                            want = 0;
                        else
                            want = -1;
                        if (path == 0) {
                            n255 += want == 255;
                            n0 += want == 0;
                            nfree += want < 0;
                        }
                        if (want < 0)
                            continue;
                        if (got[3] != want)
                            print_message("box: path %u spacing %g:%g:%g view %u pixel (%u,%u): alpha %d, "
                                          "expected %d\n",
                                          path, sps[si][0], sps[si][1], sps[si][2], view, x, y, got[3], want);
                        assert_int_equal(got[3], want);
                        if (want == 0) {
                            assert_int_equal(got[0] | got[1] | got[2], 0);
                        } else {
                            if (!(abs(got[0] - 255) <= 1 && abs(got[1] - 153) <= 1 && abs(got[2] - 51) <= 1))
                                print_message("box: path %u spacing %g:%g:%g view %u pixel (%u,%u): colour %d,%d,%d, "
                                              "expected 255,153,51\n",
                                              path, sps[si][0], sps[si][1], sps[si][2], view, x, y, got[0], got[1],
                                              got[2]);
                            assert_true(abs(got[0] - 255) <= 1 && abs(got[1] - 153) <= 1 && abs(got[2] - 51) <= 1);
                        }
                    }
            }
            ref_release(&rc);
        }
        tcase_free(&c);
    }
    print_message("opaque box: %u pixels 255, %u pixels 0, %u near the edge left free (float path)\n", n255, n0,
                  nfree);
}

/* ---- tiles ----------------------------------------------------------------------- */

static void check_tile(const tcase *c, const dctvol_camera *cam, const dctvol_transfer *tf,
                       const dctvol_render_opts *o, const uint8_t *full, uint32_t x0, uint32_t y0, uint32_t w,
                       uint32_t h, size_t stride_px)
{
    size_t ostride = (size_t)w * 4 + 12; /* output rows with padding too */
    uint8_t *out = (uint8_t *)malloc(ostride * h);
    uint32_t y;
    int rc = render_tile(c, cam, tf, o, x0, y0, w, h, stride_px, out, ostride, NULL);
    assert_int_equal(rc, 0);
    for (y = 0; y < h; y++) {
        const uint8_t *want = full + ((size_t)(y0 + y) * cam->width + x0) * 4;
        if (memcmp(out + y * ostride, want, (size_t)w * 4)) {
            print_message("tile (%u,%u) %ux%u stride %zu path %u: row %u differs from the full render\n", x0, y0, w,
                          h, stride_px, o->path, y);
            fail();
        }
    }
    free(out);
}

static void test_tiles(void **state)
{
    static const float sp[3] = {1, 1, 1};
    static const uint32_t tsz[][2] = {{7, 5}, {16, 16}, {40, 1}, {13, 31}, {40, 31}};
    uint64_t rs = 17;
    tcase c;
    unsigned path, ntiles = 0;
    (void)state;
    tcase_make(&c, VOL_PHANTOM, 37, 35, 33, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
    for (path = 0; path < 2; path++) {
        dctvol_camera cam;
        dctvol_transfer tf;
        dctvol_render_opts o;
        uint8_t full[40 * 31 * 4];
        size_t ti;
        unsigned k;
        cam_random(&cam, &rs, 40, 31);
        tf_make(&tf, c.info.vmin, c.info.vmax, path ? TF_SHADE_GW : TF_GW);
        opts_make(&o, path, 0);
        assert_int_equal(render_full(&c, &cam, &tf, &o, full, NULL), 0);
        for (ti = 0; ti < sizeof tsz / sizeof tsz[0]; ti++) {
            uint32_t x0, y0;
            for (y0 = 0; y0 < 31; y0 += tsz[ti][1])
                for (x0 = 0; x0 < 40; x0 += tsz[ti][0]) {
                    uint32_t w = 40 - x0 < tsz[ti][0] ? 40 - x0 : tsz[ti][0];
                    uint32_t h = 31 - y0 < tsz[ti][1] ? 31 - y0 : tsz[ti][1];
                    check_tile(&c, &cam, &tf, &o, full, x0, y0, w, h, ti == 1 ? w + 3 : 0);
                    ntiles++;
                }
        }
        for (k = 0; k < 40; k++) { /* 1x1 tiles: corners and random pixels */
            uint32_t x = k < 4 ? (k & 1) * 39 : (uint32_t)(t_rand(&rs) % 40);
            uint32_t y = k < 4 ? (k >> 1) * 30 : (uint32_t)(t_rand(&rs) % 31);
            check_tile(&c, &cam, &tf, &o, full, x, y, 1, 1, 0);
            ntiles++;
        }
        { /* one frame (one init), several tiles: clear, render, finish each */
            dctvol_source src;
            dctvol_mem_reader m;
            dctvol_tile tile;
            uint16_t acc[11 * 9 * 4];
            uint8_t out[11 * 9 * 4];
            uint32_t x0, y0, y;
            dctvol_source_memory(&src, &m, c.file, c.size);
            assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
            assert_int_equal(dctvol_render_init(&g_r, &c.info, &cam, &tf, &o), 0);
            for (y0 = 0; y0 < 31; y0 += 9)
                for (x0 = 0; x0 < 40; x0 += 11) {
                    memset(&tile, 0, sizeof tile);
                    tile.x0 = x0;
                    tile.y0 = y0;
                    tile.width = 40 - x0 < 11 ? 40 - x0 : 11;
                    tile.height = 31 - y0 < 9 ? 31 - y0 : 9;
                    tile.rgba = acc;
                    assert_int_equal(dctvol_tile_clear(&tile), 0);
                    assert_int_equal(dctvol_render(&g_r, &g_dec, &tile), 0);
                    assert_int_equal(dctvol_render_finish(&g_r, &tile, out, (size_t)tile.width * 4), 0);
                    for (y = 0; y < tile.height; y++)
                        if (memcmp(out + (size_t)y * tile.width * 4, full + ((size_t)(y0 + y) * 40 + x0) * 4,
                                   (size_t)tile.width * 4)) {
                            print_message("tiles of one frame: tile (%u,%u) row %u differs (path %u)\n", x0, y0,
                                          y, path);
                            fail();
                        }
                    ntiles++;
                }
        }
    }
    print_message("tiles: %u tiles (1x1 to 40x31, widths not dividing the image, padded strides) equal the full "
                  "render\n",
                  ntiles);
    tcase_free(&c);
}

/* ---- MIP -------------------------------------------------------------------------- */

static void test_mip(void **state)
{
    static const float sp[3] = {1, 1, 2};
    uint64_t rs = 303;
    unsigned vk;
    figs ff;
    (void)state;
    figs_init(&ff);
    for (vk = 0; vk < 2; vk++) {
        tcase c;
        unsigned view;
        tcase_make(&c, vk ? VOL_SMOOTH : VOL_PHANTOM, 61, 33, 62, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
        for (view = 0; view < 4; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            unsigned path;
            cam_random(&cam, &rs, 44, 40);
            if (view & 1)
                tf_mip(&tf, 0, 0); /* the value range */
            else if (vk)
                tf_mip(&tf, (float)(0.45 * 65535), (float)(0.95 * 65535));
            else
                tf_mip(&tf, (float)(0.15 * 65535), (float)(0.45 * 65535));
            for (path = 0; path < 2; path++) {
                uint8_t img[44 * 40 * 4];
                dctvol_render_opts o;
                rimg ref;
                cmp8 r;
                uint32_t i;
                opts_make(&o, path, 0);
                assert_int_equal(render_full(&c, &cam, &tf, &o, img, NULL), 0);
                ref_render(c.dec, &c.info, &cam, &tf, 0, &ref);
                compare8(img, ref.rgba8, ref.near, 44, 40, &r);
                for (i = 0; i < 44 * 40; i++) {
                    assert_true(img[4 * i] == img[4 * i + 1] && img[4 * i] == img[4 * i + 2]);
                    assert_true(img[4 * i + 3] == 0 || img[4 * i + 3] == 255);
                    if (!ref.near[i])
                        assert_int_equal(img[4 * i + 3], ref.rgba8[4 * i + 3]); /* coverage exact */
                }
                if (r.maxd > 1)
                    print_message("MIP: %s path %u view %u: max diff %d at (%u,%u): %d vs reference %d (%.5f)\n",
                                  vk ? "smooth" : "phantom", path, view, r.maxd, r.wx, r.wy,
                                  img[4 * ((size_t)r.wy * 44 + r.wx)], ref.rgba8[4 * ((size_t)r.wy * 44 + r.wx)],
                                  ref.px[4 * ((size_t)r.wy * 44 + r.wx)]);
                assert_true(r.maxd <= 1);
                if (r.psnr < ff.min_psnr)
                    ff.min_psnr = r.psnr;
                if (r.maxd > ff.maxd)
                    ff.maxd = r.maxd;
                ff.excluded += r.excluded;
                rimg_free(&ref);
            }
        }
        tcase_free(&c);
    }
    print_message("MIP vs brute-force maximum over the reference samples (both paths): max diff %d, min PSNR "
                  "%.2f dB, %u pixels left out\n",
                  ff.maxd, ff.min_psnr, ff.excluded);
}

/* ---- exact skipping --------------------------------------------------------------- */

/* Ramps of transparent values in the 8^3 blocks x < 16 (of macro-block 0's
 * grid), not constant, next to translucent material at x >= 16: filling the
 * blocks x = 8..15 with their means changes the gradients, hence the shading,
 * of the voxels x = 16; the blocks x = 0..7 have transparent face
 * neighbours only. */
static void make_ramp_volume(tvol *t)
{
    const double F = 65535;
    uint32_t x, y, z;
    tvol_make(t, VOL_CONST, 64, 40, 40, DCTVOL_U16, 16, 0);
    for (z = 0; z < 40; z++)
        for (y = 0; y < 40; y++)
            for (x = 0; x < 64; x++) {
                double v = x < 16 ? 0.01 * F + 0.04 * F * (x % 8) / 7.0
                                  : (0.62 + 0.2 * sin(y * 0.2) * cos(z * 0.15)) * F;
                t->v[((size_t)z * 40 + y) * 64 + x] = (int32_t)v;
            }
}

static void test_skipping_exact(void **state)
{
    static const float sp[3] = {1, 1, 1};
    static const struct {
        unsigned type, bits;
        double s;
    } data[3] = {{DCTVOL_U16, 16, SCALE_FINE}, {DCTVOL_U8, 8, 1.0}, {DCTVOL_U16, 16, 1.0}};
    uint64_t rs = 64;
    unsigned di;
    uint32_t mbs = 0;
    uint64_t bs = 0, bytes_skip = 0, bytes_all = 0, ramp_bs[TF_NCONF] = {0, 0, 0, 0};
    (void)state;
    for (di = 0; di < 3; di++) {
        tcase c;
        uint32_t x, y, z;
        unsigned view;
        memset(&c, 0, sizeof c);
        if (di == 2) {
            make_ramp_volume(&c.t);
        } else {
            tvol_make(&c.t, VOL_PHANTOM, 70, 40, 67, data[di].type, data[di].bits, 0);
            for (z = 0; z < 67; z++) /* a background slab: whole transparent macro-blocks */
                for (y = 0; y < 40; y++)
                    for (x = 40; x < 70; x++)
                        c.t.v[((size_t)z * 40 + y) * 70 + x] = 0;
        }
        tcase_from(&c, sp, data[di].s);
        for (view = 0; view < 2; view++) {
            dctvol_camera cam;
            int conf;
            if (di == 2) /* looking at the face x = 16 */
                cam_angles(&cam, view ? 290 : 260, view ? -15 : 10, 0, 40, 40);
            else
                cam_random(&cam, &rs, 40, 40);
            for (conf = 0; conf < TF_NCONF; conf++) {
                dctvol_transfer tf;
                unsigned path;
                tf_make(&tf, c.info.vmin, c.info.vmax, conf);
                for (path = 0; path < 4; path++) {
                    /* paths 2, 3: with early termination, which also leaves out
                     * the voxel rows only terminated rays reach (dctvol__live_rows) */
                    dctvol_render_opts o;
                    dctvol_render_stats s0, s1;
                    uint8_t a[40 * 40 * 4], b[40 * 40 * 4];
                    cmp8 r;
                    opts_make(&o, path & 1, path > 1 ? 0.9f : 1.0f);
                    assert_int_equal(render_full(&c, &cam, &tf, &o, a, &s0), 0);
                    o.no_skip = 1;
                    assert_int_equal(render_full(&c, &cam, &tf, &o, b, &s1), 0);
                    assert_int_equal(s1.mb_skipped, 0);
                    assert_int_equal(s1.blocks_skipped, 0);
                    assert_true(s0.mb_skipped > 0 || s0.blocks_skipped > 0);
                    if (di == 2)
                        ramp_bs[conf] += s0.blocks_skipped;
                    mbs += s0.mb_skipped;
                    bs += s0.blocks_skipped;
                    bytes_skip += s0.bytes_read;
                    bytes_all += s1.bytes_read;
                    compare8(a, b, NULL, 40, 40, &r);
                    if (r.maxd)
                        print_message("skipping: %s data (s = %g), %s, path %u, view %u: %u pixels differ, max %d "
                                      "at (%u,%u) channel %u (mb skipped %u, blocks skipped %llu)\n",
                                      di == 2 ? "u16 ramp" : di ? "u8" : "u16", data[di].s, tf_names[conf], path,
                                      view, r.differ, r.maxd,
                                      r.wx, r.wy, r.wc, s0.mb_skipped, (unsigned long long)s0.blocks_skipped);
                    assert_int_equal(r.maxd, 0);
                }
            }
        }
        tcase_free(&c);
    }
    for (di = 0; di < TF_NCONF; di++) /* blocks with transparent neighbours only, in every configuration */
        assert_true(ramp_bs[di] > 0);
    print_message("skipping exact: %u macro-blocks and %llu blocks skipped in all, bytes read %.1f %% of "
                  "no-skip; ramp volume blocks skipped per configuration: %llu %llu %llu %llu\n",
                  mbs, (unsigned long long)bs, 100.0 * (double)bytes_skip / (double)bytes_all,
                  (unsigned long long)ramp_bs[0], (unsigned long long)ramp_bs[1], (unsigned long long)ramp_bs[2],
                  (unsigned long long)ramp_bs[3]);
}

/* ---- DC approximation --------------------------------------------------------------- */

/* Whether every block the (0, 0) rule picks (DC only, sd 0) decodes to a
 * constant; counts them. */
static int dc_only_blocks_constant(const tcase *c, uint64_t *count)
{
    static dctvol_decoder dec;
    static uint16_t buf[DCTVOL_MB_VOXELS];
    dctvol_block_stats bst[DCTVOL_MB_BLOCKS];
    dctvol_source src;
    dctvol_mem_reader m;
    uint32_t mb;
    int ok = 1;
    *count = 0;
    dctvol_source_memory(&src, &m, c->file, c->size);
    assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
    for (mb = 0; mb < c->info.mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t b, nb[3], k;
        assert_int_equal(dctvol_mb_info_get(&dec, mb, &mi), 0);
        assert_int_equal(dctvol_mb_block_stats(&dec, mb, bst, DCTVOL_MB_BLOCKS), 0);
        assert_int_equal(dctvol_decode_mb(&dec, mb, buf, sizeof buf), 0);
        for (k = 0; k < 3; k++)
            nb[k] = mi.size[k] / 8;
        for (b = 0; b < mi.blocks; b++) {
            uint32_t bx = b % nb[0], by = b / nb[0] % nb[1], bz = b / (nb[0] * nb[1]), i;
            int32_t v0;
            if (bst[b].last_nz != 0 || bst[b].sd_q8 != 0)
                continue;
            (*count)++;
            v0 = t_mb_voxel(buf, c->info.type, bx * 8, by * 8, bz * 8);
            for (i = 0; i < 512; i++)
                if (t_mb_voxel(buf, c->info.type, bx * 8 + i % 8, by * 8 + i / 8 % 8, bz * 8 + i / 64) != v0)
                    ok = 0;
        }
    }
    return ok;
}

static void test_dc_approx(void **state)
{
    static const float sp[3] = {1, 1, 1};
    static const struct {
        unsigned type, bits;
        double s;
    } data[2] = {{DCTVOL_U16, 16, SCALE_FINE}, {DCTVOL_U8, 8, 1.0}};
    uint64_t rs = 11;
    unsigned di;
    (void)state;
    for (di = 0; di < 2; di++) {
        tcase c;
        uint64_t ndc;
        int constant;
        unsigned view;
        double psnr00 = 99, psnr_lossy = 99;
        uint64_t dc00 = 0, dcl = 0, idct = 0;
        tcase_make(&c, VOL_PHANTOM, 70, 40, 67, data[di].type, data[di].bits, 0, sp, data[di].s);
        constant = dc_only_blocks_constant(&c, &ndc);
        for (view = 0; view < 2; view++) {
            dctvol_camera cam;
            int conf;
            cam_random(&cam, &rs, 40, 40);
            for (conf = 0; conf < TF_NCONF; conf++) {
                dctvol_transfer tf;
                unsigned path;
                tf_make(&tf, c.info.vmin, c.info.vmax, conf);
                for (path = 0; path < 2; path++) {
                    dctvol_render_opts o;
                    dctvol_render_stats s0, s1, s2;
                    uint8_t a[40 * 40 * 4], b[40 * 40 * 4], d[40 * 40 * 4];
                    cmp8 r;
                    opts_make(&o, path, 1.0f);
                    assert_int_equal(render_full(&c, &cam, &tf, &o, a, &s0), 0);
                    o.dc_approx = 1;
                    o.dc_n = 0;
                    o.dc_sd = 0;
                    assert_int_equal(render_full(&c, &cam, &tf, &o, b, &s1), 0);
                    assert_true(s1.blocks_dc > 0);
                    assert_int_equal(s0.blocks_dc, 0);
                    dc00 += s1.blocks_dc;
                    idct += s0.blocks_idct;
                    compare8(a, b, NULL, 40, 40, &r);
                    if (r.psnr < psnr00)
                        psnr00 = r.psnr;
                    if (constant && r.maxd)
                        print_message("DC (0,0): %s, %s, path %u: %u pixels differ (max %d at (%u,%u)) although "
                                      "every DC-only block is constant\n",
                                      di ? "u8" : "u16", tf_names[conf], path, r.differ, r.maxd, r.wx, r.wy);
                    if (constant)
                        assert_int_equal(r.maxd, 0);
                    assert_true(r.psnr >= 40);
                    o.dc_n = 20;
                    o.dc_sd = (float)(di ? 2.0 : 300.0);
                    assert_int_equal(render_full(&c, &cam, &tf, &o, d, &s2), 0);
                    assert_true(s2.blocks_dc >= s1.blocks_dc);
                    dcl += s2.blocks_dc;
                    compare8(a, d, NULL, 40, 40, &r);
                    if (r.psnr < psnr_lossy)
                        psnr_lossy = r.psnr;
                }
            }
        }
        print_message("DC approx on %s phantom (s = %g): %llu DC-only blocks (constant: %s); (0,0): %llu blocks "
                      "DC, min PSNR vs exact %.2f dB; (20, %g): %llu blocks DC (vs %llu IDCT exact), min PSNR %.2f "
                      "dB\n",
                      di ? "u8" : "u16", data[di].s, (unsigned long long)ndc, constant ? "yes" : "no",
                      (unsigned long long)dc00, psnr00, di ? 2.0 : 300.0, (unsigned long long)dcl,
                      (unsigned long long)idct, psnr_lossy);
        tcase_free(&c);
    }
}

/* ---- raw ("original") path ------------------------------------------------------------ */

static void test_raw(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        unsigned type, bits;
        float sp[3];
        uint64_t offset;
    } vols[] = {
        {VOL_PHANTOM, {45, 38, 33}, DCTVOL_U16, 12, {0.7f, 1.3f, 1}, 7},
        {VOL_SMOOTH, {37, 35, 33}, DCTVOL_I16, 12, {1, 1, 2}, 0},
        {VOL_PHANTOM, {61, 33, 62}, DCTVOL_I16, 16, {1, 1, 1}, 256},
        {VOL_PHANTOM, {29, 29, 29}, DCTVOL_U8, 8, {1, 1, 1}, 3},
    };
    uint64_t rs = 1234;
    size_t vi;
    figs ffl, ffx;
    (void)state;
    skip_if_quick();
    figs_init(&ffl);
    figs_init(&ffx);
    for (vi = 0; vi < sizeof vols / sizeof vols[0]; vi++) {
        tvol t;
        size_t n, bpv = vols[vi].type == DCTVOL_U8 ? 1 : 2;
        uint8_t *bytes;
        dctvol_raw_volume rv;
        dctvol_mem_reader m;
        dctvol_info info;
        int32_t lo, hi;
        unsigned view;
        tvol_make(&t, vols[vi].kind, vols[vi].d[0], vols[vi].d[1], vols[vi].d[2], vols[vi].type, vols[vi].bits, 0);
        n = (size_t)t.dims[0] * t.dims[1] * t.dims[2];
        bytes = (uint8_t *)malloc(vols[vi].offset + n * bpv);
        memset(bytes, 0xA5, vols[vi].offset);
        t_le_bytes(t.v, n, t.type, bytes + vols[vi].offset);
        memset(&rv, 0, sizeof rv);
        dctvol_source_memory(&rv.src, &m, bytes, vols[vi].offset + n * bpv);
        rv.offset = vols[vi].offset;
        memcpy(rv.dims, t.dims, sizeof rv.dims);
        rv.type = t.type;
        rv.bits = t.bits;
        memcpy(rv.spacing, vols[vi].sp, sizeof rv.spacing);
        assert_int_equal(dctvol_raw_info(&rv, &info), 0);
        assert_memory_equal(info.dims, t.dims, sizeof info.dims);
        assert_int_equal(info.type, t.type);
        assert_true(info.spacing[0] == vols[vi].sp[0] && info.spacing[1] == vols[vi].sp[1] &&
                    info.spacing[2] == vols[vi].sp[2]);
        lo = t.type == DCTVOL_I16 ? -(1 << (t.bits - 1)) : 0;
        hi = t.type == DCTVOL_I16 ? (1 << (t.bits - 1)) - 1 : (1 << t.bits) - 1;
        for (view = 0; view < 2; view++) {
            dctvol_camera cam;
            int conf;
            cam_random(&cam, &rs, 44, 40);
            for (conf = 0; conf < TF_NCONF; conf++) {
                dctvol_transfer tf;
                unsigned path;
                tf_make(&tf, lo, hi, conf);
                for (path = 0; path < 2; path++) {
                    dctvol_render_opts o;
                    dctvol_tile tile;
                    uint16_t acc[44 * 40 * 4];
                    uint8_t img[44 * 40 * 4];
                    rimg ref;
                    cmp8 r;
                    figs *f = path ? &ffx : &ffl;
                    opts_make(&o, path, 1.0f);
                    assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, &o), 0);
                    memset(&tile, 0, sizeof tile);
                    tile.width = 44;
                    tile.height = 40;
                    tile.rgba = acc;
                    assert_int_equal(dctvol_tile_clear(&tile), 0);
                    assert_int_equal(dctvol_render_raw(&g_r, &rv, &tile), 0);
                    assert_int_equal(dctvol_render_finish(&g_r, &tile, img, 44 * 4), 0);
                    ref_render(t.v, &info, &cam, &tf, 1.0f, &ref);
                    compare8(img, ref.rgba8, ref.near, 44, 40, &r);
                    if (r.psnr < f->min_psnr)
                        f->min_psnr = r.psnr;
                    if (r.maxd > f->maxd)
                        f->maxd = r.maxd;
                    f->excluded += r.excluded;
                    if ((path == 0 && r.maxd > 1) || r.psnr < 50) {
                        size_t k = (size_t)r.wy * 44 + r.wx;
                        print_message("raw: type %u bits %u dims %ux%ux%u, %s, path %u: max diff %d at (%u,%u) "
                                      "channel %u (%d vs %d), PSNR %.2f\n",
                                      t.type, t.bits, t.dims[0], t.dims[1], t.dims[2], tf_names[conf], path, r.maxd,
                                      r.wx, r.wy, r.wc, img[4 * k + r.wc], ref.rgba8[4 * k + r.wc], r.psnr);
                    }
                    if (path == 0)
                        assert_true(r.maxd <= 1);
                    assert_true(r.psnr >= 50);
                    rimg_free(&ref);
                }
            }
        }
        free(bytes);
        tvol_free(&t);
    }
    print_message("raw path vs reference on the original voxels: float max diff %d min PSNR %.2f dB; fixed max "
                  "diff %d min PSNR %.2f dB; %u pixels left out\n",
                  ffl.maxd, ffl.min_psnr, ffx.maxd, ffx.min_psnr, ffl.excluded);
}

/* Format 2 (every voxel coded once): dctvol_render_init refuses the file's
 * info; dctvol_render_decoded draws the decoded volume, the same
 * accumulation buffer as dctvol_render_raw on the whole decode in memory
 * (each voxel from its owner, t_decode_all), on both paths, with
 * macro-blocks skipped on the index's ranges where the transfer function
 * makes them transparent; the pool gives the same buffer on 1-3 threads. */
static void test_format2(void **state)
{
    static const struct {
        enum vol_kind kind;
        uint32_t d[3];
        unsigned type, bits;
    } vols[] = {{VOL_PHANTOM, {70, 66, 40}, DCTVOL_U16, 12}, {VOL_SMOOTH, {37, 35, 33}, DCTVOL_I16, 12},
                {VOL_PHANTOM, {33, 64, 35}, DCTVOL_U8, 8}, {VOL_IMPULSE, {96, 70, 40}, DCTVOL_U16, 16}};
    static dctvol_decoder dec;
    uint64_t rs = 777, skipped = 0;
    size_t vi;
    (void)state;
    skip_if_quick();
    for (vi = 0; vi < sizeof vols / sizeof vols[0]; vi++) {
        tvol t;
        uint8_t *file, *bytes, *slots;
        void *slot_mem;
        size_t size, n, bpv = vols[vi].type == DCTVOL_U8 ? 1 : 2;
        int32_t *v;
        dctvol_info fin, info;
        dctvol_raw_volume rv, dv;
        dctvol_mem_reader m, mf;
        dctvol_source src;
        dctvol_decoded d;
        unsigned view;
        tvol_make(&t, vols[vi].kind, vols[vi].d[0], vols[vi].d[1], vols[vi].d[2], vols[vi].type, vols[vi].bits, 0);
        t.major = 2;
        assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
        assert_int_equal(t_decode_all(file, size, &v, &fin), 0);
        n = (size_t)t.dims[0] * t.dims[1] * t.dims[2];
        bytes = (uint8_t *)malloc(n * bpv);
        t_le_bytes(v, n, t.type, bytes);
        memset(&rv, 0, sizeof rv);
        dctvol_source_memory(&rv.src, &m, bytes, n * bpv);
        memcpy(rv.dims, t.dims, sizeof rv.dims);
        rv.type = t.type;
        rv.bits = t.bits;
        dctvol_source_memory(&src, &mf, file, size);
        assert_int_equal(dctvol_decoder_open(&dec, &src, NULL), 0);
        slot_mem = malloc(9 * DCTVOL_DECODED_SLOT + 16);
        slots = (uint8_t *)(((uintptr_t)slot_mem + 15u) & ~(uintptr_t)15u);
        assert_int_equal(dctvol_decoded_init(&d, &dec, NULL, slots, 9 * DCTVOL_DECODED_SLOT), 0);
        assert_int_equal(dctvol_decoded_raw(&d, &dv), 0);
        assert_int_equal(dctvol_raw_info(&dv, &info), 0);
        for (view = 0; view < 3; view++) {
            dctvol_camera cam;
            int conf;
            cam_random(&cam, &rs, 40, 36);
            for (conf = 0; conf < TF_NCONF; conf++) {
                dctvol_transfer tf;
                unsigned path;
                tf_make(&tf, (double)fin.vmin, (double)fin.vmax, conf);
                assert_int_equal(dctvol_render_init(&g_r, &fin, &cam, &tf, NULL), DCTVOL_E_VERSION);
                for (path = 0; path < 2; path++) {
                    static uint16_t acc[2][40 * 36 * 4];
                    dctvol_render_opts o;
                    dctvol_render_stats st;
                    dctvol_tile tile;
                    unsigned k;
                    opts_make(&o, path, 1.0f);
                    for (k = 0; k < 2; k++) {
                        assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, &o), 0);
                        memset(&tile, 0, sizeof tile);
                        tile.width = 40;
                        tile.height = 36;
                        tile.rgba = acc[k];
                        assert_int_equal(dctvol_tile_clear(&tile), 0);
                        assert_int_equal(k ? dctvol_render_decoded(&g_r, &d, &tile) : dctvol_render_raw(&g_r, &rv, &tile),
                                         0);
                    }
                    assert_memory_equal(acc[0], acc[1], sizeof acc[0]);
                    assert_int_equal(dctvol_render_get_stats(&g_r, &st), 0);
                    skipped += st.mb_skipped;
                    if (view == 0 && conf == 0) {
                        /* the pool, from the file: the same buffer */
                        unsigned th;
                        for (th = 1; th <= 3; th++) {
                            static uint16_t pacc[40 * 36 * 4];
                            dctvol_pool *pool;
                            dctvol_tile pt = tile;
                            pt.rgba = pacc;
                            assert_int_equal(dctvol_pool_new(&pool, &src, NULL, th, NULL), 0);
                            assert_int_equal(dctvol_tile_clear(&pt), 0);
                            assert_int_equal(dctvol_pool_render(pool, NULL, &cam, &tf, &o, NULL, &pt, NULL), 0);
                            assert_memory_equal(pacc, acc[1], sizeof pacc);
                            dctvol_pool_free(pool);
                        }
                    }
                }
            }
        }
        free(slot_mem);
        free(bytes);
        free(v);
        free(file);
        tvol_free(&t);
    }
    print_message("format 2: the decoded source renders as the decoded volume, bit for bit, %llu macro-blocks "
                  "skipped on the index's ranges\n",
                  (unsigned long long)skipped);
    assert_true(skipped > 0);
}

/* ---- argument checks ---------------------------------------------------------------- */

static void small_info(dctvol_info *info)
{
    static const float sp[3] = {1, 1, 1};
    tcase c;
    tcase_make(&c, VOL_SMOOTH, 20, 18, 9, DCTVOL_U8, 8, 0, sp, 1.0);
    *info = c.info;
    tcase_free(&c);
}

static void test_invalid_camera(void **state)
{
    dctvol_info info;
    dctvol_camera cam, good;
    dctvol_transfer tf;
    unsigned k;
    (void)state;
    small_info(&info);
    tf_make(&tf, info.vmin, info.vmax, TF_SHADE_GW);
    cam_angles(&good, 30, 20, 10, 32, 24);
    assert_int_equal(dctvol_render_init(&g_r, &info, &good, &tf, NULL), 0);
    for (k = 0;; k++) {
        cam = good;
        switch (k) {
        case 0: cam.width = 0; break;
        case 1: cam.height = 0; break;
        case 2: cam.height = DCTVOL_MAX_IMAGE + 1; break;
        case 3: cam.width = DCTVOL_MAX_IMAGE + 1; break;
        case 4: cam.azimuth = NAN; break;
        case 5: cam.elevation = INFINITY; break;
        case 6: cam.roll = NAN; break;
        case 7: cam.zoom = -1; break;
        case 8: cam.zoom = NAN; break;
        case 9: cam.step = -0.5f; break;
        case 10: cam.step = NAN; break;
        case 11: cam.pan[0] = NAN; break;
        case 12: /* not orthonormal: a scaled row */
            cam_to_matrix(&cam);
            cam.matrix[0] *= 1.01f;
            cam.matrix[1] *= 1.01f;
            cam.matrix[2] *= 1.01f;
            break;
        case 13: /* not orthonormal: two equal rows */
            cam_to_matrix(&cam);
            memcpy(cam.matrix + 3, cam.matrix, 3 * sizeof(float));
            break;
        case 14:
            cam_to_matrix(&cam);
            cam.matrix[4] = NAN;
            break;
        case 15: /* skewed by 0.01 rad */
            cam_to_matrix(&cam);
            cam.matrix[3] += 0.01f * cam.matrix[0];
            cam.matrix[4] += 0.01f * cam.matrix[1];
            cam.matrix[5] += 0.01f * cam.matrix[2];
            break;
        default: goto done;
        }
        if (dctvol_render_init(&g_r, &info, &cam, &tf, NULL) != DCTVOL_E_ARG) {
            print_message("camera case %u not rejected with DCTVOL_E_ARG\n", k);
            fail();
        }
    }
done:
    /* valid edge cases */
    cam = good;
    cam.width = DCTVOL_MAX_IMAGE;
    cam.height = 1;
    assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, NULL), 0);
    cam = good;
    cam_to_matrix(&cam); /* float rounding of an exact rotation is well within 1e-3 */
    assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, NULL), 0);
    /* NULL arguments */
    assert_int_equal(dctvol_render_init(&g_r, &info, NULL, &tf, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_init(&g_r, NULL, &good, &tf, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_init(NULL, &info, &good, &tf, NULL), DCTVOL_E_ARG);
    assert_true(dctvol_render_init(&g_r, &info, &good, NULL, NULL) < 0);
}

static void test_invalid_tf(void **state)
{
    dctvol_info info;
    dctvol_camera cam;
    dctvol_transfer tf, good;
    unsigned k;
    (void)state;
    small_info(&info);
    cam_angles(&cam, 30, 20, 10, 32, 24);
    tf_make(&good, info.vmin, info.vmax, TF_SHADE_GW);
    assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &good, NULL), 0);
    for (k = 0;; k++) {
        tf = good;
        switch (k) {
        case 0: tf.alpha[2].value = tf.alpha[1].value - 1; break;          /* unsorted */
        case 1: tf.alpha[2].value = tf.alpha[1].value; break;              /* not strictly increasing */
        case 2: tf.color[1].value = tf.color[0].value; break;
        case 3: tf.color[2].value = tf.color[0].value - 5; break;
        case 4: tf.alpha[1].alpha = NAN; break;
        case 5: tf.alpha[3].value = NAN; break;
        case 6: tf.color[1].rgb[2] = NAN; break;
        case 7: tf.color[0].value = INFINITY; break;
        case 8: tf.alpha[2].alpha = 1.01f; break;
        case 9: tf.alpha[2].alpha = -0.01f; break;
        case 10: tf.color[1].rgb[0] = 1.5f; break;
        case 11: tf.color[1].rgb[1] = -0.1f; break;
        case 12: tf.nalpha = 0; break;
        case 13: tf.ncolor = 0; break;
        case 14: tf.nalpha = DCTVOL_TF_MAX + 1; break;
        case 15: tf.ncolor = DCTVOL_TF_MAX + 1; break;
        /* beyond the ranges both paths represent (found by fuzz_render) */
        case 16: tf.gradient_full = 1e-40f; break;
        case 17: tf.gradient_full = 1e20f; break;
        case 18: tf.ambient = 1e20f; break;
        case 19: tf.specular = -(float)DCTVOL_TF_SHADE_MAX * 2; break;
        case 20: tf.shininess = 1e9f; break;
        case 21: tf.shininess = -1; break;
        case 22: tf.mip_window[0] = 0; tf.mip_window[1] = 1e-40f; break;
        case 23: tf.mip_window[0] = -1e30f; tf.mip_window[1] = 1; break;
        case 24: tf.mip_window[0] = 5; tf.mip_window[1] = 5; break;
        case 25: tf.diffuse = NAN; break;
        default: goto done;
        }
        if (dctvol_render_init(&g_r, &info, &cam, &tf, NULL) != DCTVOL_E_TF) {
            print_message("transfer function case %u not rejected with DCTVOL_E_TF\n", k);
            fail();
        }
    }
done:
    /* the edges of those ranges are valid, in both paths; and a dc_sd that
     * is not a number is not looked at unless dc_approx is on */
    for (k = 0; k < 2; k++) {
        dctvol_render_opts o;
        opts_make(&o, k ? DCTVOL_PATH_FIXED : DCTVOL_PATH_FLOAT, 0);
        o.dc_sd = NAN;
        tf = good;
        tf.gradient_full = (float)DCTVOL_TF_EPS;
        tf.ambient = (float)DCTVOL_TF_SHADE_MAX;
        tf.shininess = (float)DCTVOL_TF_SHADE_MAX;
        tf.mip_window[0] = -(float)DCTVOL_TF_BIG;
        tf.mip_window[1] = (float)DCTVOL_TF_BIG;
        assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, &o), 0);
        o.dc_approx = 1;
        assert_true(dctvol_render_init(&g_r, &info, &cam, &tf, &o) < 0);
    }
    /* the largest tables are valid */
    tf = good;
    tf.nalpha = DCTVOL_TF_MAX;
    tf.ncolor = DCTVOL_TF_MAX;
    for (k = 0; k < DCTVOL_TF_MAX; k++) {
        tf.alpha[k].value = (float)(k * 8);
        tf.alpha[k].alpha = (float)(k % 3) / 2;
        tf.color[k].value = (float)(k * 8);
        tf.color[k].rgb[0] = tf.color[k].rgb[1] = tf.color[k].rgb[2] = (float)k / DCTVOL_TF_MAX;
    }
    assert_int_equal(dctvol_render_init(&g_r, &info, &cam, &tf, NULL), 0);
    /* unknown mode, too many lights, unknown path: some error */
    tf = good;
    tf.mode = 7;
    assert_true(dctvol_render_init(&g_r, &info, &cam, &tf, NULL) < 0);
    tf = good;
    tf.nlights = DCTVOL_MAX_LIGHTS + 1;
    assert_true(dctvol_render_init(&g_r, &info, &cam, &tf, NULL) < 0);
    {
        dctvol_render_opts o;
        opts_make(&o, 2, 0);
        assert_true(dctvol_render_init(&g_r, &info, &cam, &good, &o) < 0);
    }
}

/* Zero means default: zoom 1, step 0.5, termination 0.98, jitter off (at step 0.5), gradient_full
 * (vmax - vmin) / 8, one light from the viewer, MIP window = value range. */
static void test_defaults(void **state)
{
    static const float sp[3] = {1, 1, 1};
    tcase c;
    dctvol_camera cam, cam0;
    dctvol_transfer tf, tf0;
    dctvol_render_opts o, o0;
    uint8_t a[32 * 30 * 4], b[32 * 30 * 4];
    (void)state;
    tcase_make(&c, VOL_PHANTOM, 37, 35, 33, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
    cam_angles(&cam, 40, 25, 15, 32, 30);
    tf_make(&tf, c.info.vmin, c.info.vmax, TF_SHADE_GW);
    tf.nlights = 1;
    tf.light[0][0] = 0;
    tf.light[0][1] = 0;
    tf.light[0][2] = 1;
    tf.gradient_full = (float)((c.info.vmax - (double)c.info.vmin) / 8);
    opts_make(&o, 0, 0.98f);
    o.jitter = DCTVOL_JITTER_OFF;
    assert_int_equal(render_full(&c, &cam, &tf, &o, a, NULL), 0);
    cam0 = cam;
    cam0.zoom = 0;
    cam0.step = 0;
    tf0 = tf;
    tf0.nlights = 0;
    tf0.gradient_full = 0;
    o0 = o;
    o0.termination = 0;
    o0.jitter = DCTVOL_JITTER_DEFAULT;
    assert_int_equal(render_full(&c, &cam0, &tf0, &o0, b, NULL), 0);
    assert_memory_equal(a, b, sizeof a);
    tf_mip(&tf, (float)c.info.vmin, (float)c.info.vmax);
    assert_int_equal(render_full(&c, &cam, &tf, &o, a, NULL), 0);
    tf_mip(&tf0, 0, 0);
    assert_int_equal(render_full(&c, &cam, &tf0, &o, b, NULL), 0);
    assert_memory_equal(a, b, sizeof a);
    tcase_free(&c);
}

/* ---- degenerate volumes and images --------------------------------------------------- */

/* Counts the largest offset read. */
typedef struct max_src {
    const uint8_t *data;
    size_t size;
    uint64_t max_end;
} max_src;

static int max_src_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    max_src *s = (max_src *)ctx;
    if (off > s->size || len > s->size - off)
        return DCTVOL_E_EOF;
    memcpy(dst, s->data + off, len);
    if (off + len > s->max_end)
        s->max_end = off + len;
    return 0;
}

/* 1x1x1: only the centre pixel's ray meets the single voxel (u = v = 0), with
 * one sample at t_0 = 0, in every view. */
static void test_degenerate_1x1x1(void **state)
{
    static const float sp[3] = {1, 1, 1};
    uint64_t rs = 555;
    (void)state;
    {
        tcase c;
        unsigned view;
        tcase_make(&c, VOL_CONST, 1, 1, 1, DCTVOL_U8, 8, 200, sp, 1.0);
        for (view = 0; view < 3; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            unsigned path, W = view == 2 ? 1 : 3;
            if (view == 0)
                cam_angles(&cam, 0, 0, 0, W, W);
            else
                cam_random(&cam, &rs, W, W);
            cam.pan[0] = cam.pan[1] = 0;
            tf_const(&tf, 0.5f, 1.0f, 0.6f, 0.2f);
            for (path = 0; path < 2; path++) {
                dctvol_render_opts o;
                uint8_t img[9 * 4];
                double as = 1 - pow(0.5, cam.step);
                uint32_t i, centre = W == 1 ? 0 : 4;
                opts_make(&o, path, 0);
                assert_int_equal(render_full(&c, &cam, &tf, &o, img, NULL), 0);
                for (i = 0; i < W * W; i++) {
                    if (i == centre) {
                        if (abs(img[4 * i + 3] - to8(as)) > 1 || abs(img[4 * i] - to8(as)) > 1 ||
                            abs(img[4 * i + 1] - to8(0.6 * as)) > 1 || abs(img[4 * i + 2] - to8(0.2 * as)) > 1)
                            print_message("1x1x1 view %u path %u: centre pixel %d,%d,%d,%d, expected %d,%d,%d,%d\n",
                                          view, path, img[4 * i], img[4 * i + 1], img[4 * i + 2], img[4 * i + 3],
                                          to8(as), to8(0.6 * as), to8(0.2 * as), to8(as));
                        assert_true(abs(img[4 * i + 3] - to8(as)) <= 1);
                        assert_true(abs(img[4 * i] - to8(as)) <= 1);
                        assert_true(abs(img[4 * i + 1] - to8(0.6 * as)) <= 1);
                        assert_true(abs(img[4 * i + 2] - to8(0.2 * as)) <= 1);
                    } else {
                        assert_true(!img[4 * i] && !img[4 * i + 1] && !img[4 * i + 2] && !img[4 * i + 3]);
                    }
                }
            }
        }
        tcase_free(&c);
    }
}

/* 3x3x3 (one-sided gradients everywhere), a 1x1 image, and 1x20x20 (a flat
 * axis: samples only where q_x is exactly 0, here the centre column of views
 * with azimuth 0). */
static void test_degenerate_small(void **state)
{
    static const float sp[3] = {1, 1, 1};
    uint64_t rs = 556;
    (void)state;
    {
        static const uint32_t dims[3][3] = {{3, 3, 3}, {37, 35, 33}, {1, 20, 20}};
        unsigned di;
        for (di = 0; di < 3; di++) {
            tcase c;
            unsigned view;
            figs ff, ffx;
            figs_init(&ff);
            figs_init(&ffx);
            tcase_make(&c, di == 1 ? VOL_PHANTOM : VOL_NOISE, dims[di][0], dims[di][1], dims[di][2], DCTVOL_U16, 16,
                       3, sp, SCALE_FINE);
            for (view = 0; view < 4; view++) {
                dctvol_camera cam;
                dctvol_transfer tf;
                if (di == 2) { /* the plane x = 0 seen edge-on: only the centre column meets it */
                    cam_angles(&cam, 0, view * 25.0 - 20, 0, 21, 21); /* azimuth 0: R, U, D have exact zeros in x */
                    cam.step = 0.37f; /* no sample on the faces y = 0, 19 */
                } else if (di == 1) {
                    cam_random(&cam, &rs, 1, 1);
                } else {
                    cam_random(&cam, &rs, 24, 24);
                }
                tf_make(&tf, c.info.vmin, c.info.vmax, view & 1 ? TF_SHADE_GW : TF_PLAIN);
                check_paths(&c, c.dec, 0, &cam, &tf, 1.0f, di == 1 ? 0 : 50, 1, di == 1 ? 0 : 45, &ff, &ffx,
                            "degenerate");
            }
            tcase_free(&c);
        }
    }
}

/* A constant volume with gradient weighting (zero gradient) and an all-zero
 * alpha map (nothing read beyond the index) are transparent. */
static void test_transparent(void **state)
{
    static const float sp[3] = {1, 1, 1};
    uint64_t rs = 557;
    (void)state;
    { /* constant volume, gradient weighting: zero gradient, transparent */
        tcase c;
        dctvol_camera cam;
        dctvol_transfer tf;
        unsigned path;
        tcase_make(&c, VOL_CONST, 40, 33, 35, DCTVOL_U16, 12, 1500, sp, 1.0);
        cam_random(&cam, &rs, 32, 32);
        tf_const(&tf, 0.8f, 1, 1, 1);
        tf.gradient_weight = 1;
        tf.shading = 1;
        tf.ambient = 1;
        for (path = 0; path < 2; path++) {
            dctvol_render_opts o;
            uint8_t img[32 * 32 * 4], zero[32 * 32 * 4];
            memset(zero, 0, sizeof zero);
            opts_make(&o, path, 0);
            assert_int_equal(render_full(&c, &cam, &tf, &o, img, NULL), 0);
            assert_memory_equal(img, zero, sizeof img);
        }
        tcase_free(&c);
    }
    { /* all-zero alpha map: transparent, nothing read beyond the index */
        tcase c;
        dctvol_camera cam;
        dctvol_transfer tf;
        unsigned path, k;
        tcase_make(&c, VOL_PHANTOM, 70, 40, 67, DCTVOL_U16, 12, 0, sp, 1.0);
        cam_random(&cam, &rs, 32, 32);
        for (k = 0; k < 2; k++) {
            tf_make(&tf, c.info.vmin, c.info.vmax, k ? TF_SHADE_GW : TF_PLAIN);
            tf.alpha[1].alpha = tf.alpha[2].alpha = tf.alpha[3].alpha = tf.alpha[4].alpha = 0;
            for (path = 0; path < 2; path++) {
                dctvol_render_opts o;
                dctvol_render_stats st;
                dctvol_source src;
                dctvol_tile tile;
                max_src ms;
                uint16_t acc[32 * 32 * 4];
                uint8_t img[32 * 32 * 4], zero[32 * 32 * 4];
                memset(zero, 0, sizeof zero);
                ms.data = c.file;
                ms.size = c.size;
                ms.max_end = 0;
                src.ctx = &ms;
                src.read = max_src_read;
                src.size = c.size;
                assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
                ms.max_end = 0;
                opts_make(&o, path, 0);
                assert_int_equal(dctvol_render_init(&g_r, &c.info, &cam, &tf, &o), 0);
                memset(&tile, 0, sizeof tile);
                tile.width = tile.height = 32;
                tile.rgba = acc;
                assert_int_equal(dctvol_tile_clear(&tile), 0);
                assert_int_equal(dctvol_render(&g_r, &g_dec, &tile), 0);
                assert_int_equal(dctvol_render_finish(&g_r, &tile, img, 32 * 4), 0);
                assert_int_equal(dctvol_render_get_stats(&g_r, &st), 0);
                assert_memory_equal(img, zero, sizeof img);
                if (ms.max_end > c.info.dc_offset)
                    print_message("zero alpha map: read up to offset %llu, index ends at %llu\n",
                                  (unsigned long long)ms.max_end, (unsigned long long)c.info.dc_offset);
                assert_true(ms.max_end <= c.info.dc_offset);
                assert_int_equal(st.mb_rendered, 0);
                assert_int_equal(st.mb_skipped + st.mb_culled, st.mb_total);
                assert_int_equal(st.samples, 0);
            }
        }
        tcase_free(&c);
    }
}

/* Jitter (RENDER.md section 1): both paths against the reference with the
 * jitter on and off; the two images differ, and an image with jitter is
 * far from a reference without it (the comparison sees the sample
 * positions); tiles of a jittered image are the whole image's pixels. */
static void test_jitter(void **state)
{
    static const float sp[3] = {1, 1, 2};
    uint64_t rs = 77;
    figs f0, f1, x0, x1;
    unsigned view, differ = 0, tried = 0;
    double worst_cross = 0; /* the highest PSNR of any view's jittered image vs the reference without */
    tcase c;
    (void)state;
    figs_init(&f0);
    figs_init(&f1);
    figs_init(&x0);
    figs_init(&x1);
    tcase_make(&c, VOL_PHANTOM, 45, 38, 33, DCTVOL_U16, 16, 0, sp, SCALE_FINE);
    for (view = 0; view < 3; view++) {
        dctvol_camera cam;
        dctvol_transfer tf;
        dctvol_render_opts o;
        uint8_t *a = (uint8_t *)malloc(40 * 36 * 4), *b = (uint8_t *)malloc(40 * 36 * 4), *t = (uint8_t *)malloc(40 * 36 * 4);
        rimg ref0;
        cmp8 cr;
        uint32_t y;
        cam_random(&cam, &rs, 40, 36);
        cam.step = 2.5f; /* coarse: the sample positions show */
        tf_make(&tf, c.info.vmin, c.info.vmax, TF_SHADE_GW);
        g_jitter = 0;
        check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &f0, &x0, "jitter off");
        ref_render_ex(NULL, c.file, c.size, &c.info, &cam, &tf, 1.0f, &ref0);
        g_jitter = 1;
        check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &f1, &x1, "jitter on");
        opts_make(&o, DCTVOL_PATH_FIXED, 1.0f);
        assert_int_equal(o.jitter, DCTVOL_JITTER_ON);
        assert_int_equal(render_full(&c, &cam, &tf, &o, a, NULL), 0);
        /* the default: on from step 0.75 (here 2.5) */
        o.jitter = DCTVOL_JITTER_DEFAULT;
        assert_int_equal(render_full(&c, &cam, &tf, &o, t, NULL), 0);
        assert_memory_equal(a, t, 40 * 36 * 4);
        o.jitter = DCTVOL_JITTER_ON;
        /* the image with jitter against the reference without it */
        compare8(a, ref0.rgba8, ref0.near, 40, 36, &cr);
        worst_cross = cr.psnr > worst_cross ? cr.psnr : worst_cross;
        o.jitter = DCTVOL_JITTER_OFF;
        assert_int_equal(render_full(&c, &cam, &tf, &o, b, NULL), 0);
        differ += memcmp(a, b, 40 * 36 * 4) != 0;
        tried++;
        /* a tile of the jittered image (the hash takes image coordinates) */
        o.jitter = DCTVOL_JITTER_ON;
        assert_int_equal(render_tile(&c, &cam, &tf, &o, 7, 5, 20, 17, 0, t, 20 * 4, NULL), 0);
        for (y = 0; y < 17; y++)
            assert_memory_equal(t + (size_t)y * 20 * 4, a + ((size_t)(y + 5) * 40 + 7) * 4, 20 * 4);
        rimg_free(&ref0);
        free(a);
        free(b);
        free(t);
    }
    assert_int_equal(differ, tried);
    assert_true(worst_cross < 45); /* far below the 50 dB both paths keep against their own reference */
    {
        /* the default below step 0.75 (0.5, 0.74) is off, from 0.75 on */
        static const float steps[4] = {0, 0.74f, 0.75f, 1.0f};
        dctvol_camera cam;
        dctvol_transfer tf;
        dctvol_render_opts o;
        uint8_t *a = (uint8_t *)malloc(24 * 20 * 4), *b = (uint8_t *)malloc(24 * 20 * 4);
        unsigned i;
        cam_angles(&cam, 30, 20, 0, 24, 20);
        tf_make(&tf, c.info.vmin, c.info.vmax, TF_SHADE_GW);
        for (i = 0; i < 4; i++) {
            cam.step = steps[i];
            opts_make(&o, DCTVOL_PATH_FIXED, 0);
            o.jitter = DCTVOL_JITTER_DEFAULT;
            assert_int_equal(render_full(&c, &cam, &tf, &o, a, NULL), 0);
            o.jitter = i < 2 ? DCTVOL_JITTER_OFF : DCTVOL_JITTER_ON;
            assert_int_equal(render_full(&c, &cam, &tf, &o, b, NULL), 0);
            assert_memory_equal(a, b, 24 * 20 * 4);
            o.jitter = i < 2 ? DCTVOL_JITTER_ON : DCTVOL_JITTER_OFF;
            assert_int_equal(render_full(&c, &cam, &tf, &o, b, NULL), 0);
            assert_true(memcmp(a, b, 24 * 20 * 4) != 0);
        }
        free(a);
        free(b);
        opts_make(&o, DCTVOL_PATH_FLOAT, 0);
        o.jitter = DCTVOL_JITTER_OFF + 1;
        assert_int_equal(dctvol_render_init(&g_r, &c.info, &cam, &tf, &o), DCTVOL_E_ARG);
    }
    tcase_free(&c);
    print_message("jitter off: float min PSNR %.2f dB max diff %d, fixed min PSNR %.2f dB; on: float %.2f dB max "
                  "diff %d, fixed %.2f dB; jittered image vs reference without jitter: %.2f dB at most\n",
                  f0.min_psnr, f0.maxd, x0.min_psnr, f1.min_psnr, f1.maxd, x1.min_psnr, worst_cross);
}

/* Two-sided lighting (RENDER.md section 3): a ramp along y seen along +y
 * has normals -y, towards the viewer; a light from behind the volume
 * (view space (0, 0, -1)) lights it only with two-sided lighting. Ambient
 * 0 and no specular term: dark without, the colour map's colour with it;
 * both paths against the reference in both cases, with random views too. */
static void test_two_sided(void **state)
{
    static const float sp[3] = {1, 1, 1};
    uint64_t rs = 5150;
    tcase c;
    unsigned ts, view;
    uint32_t x, y, z;
    figs ffl, ffx;
    int lit[2] = {0, 0};
    (void)state;
    figs_init(&ffl);
    figs_init(&ffx);
    memset(&c, 0, sizeof c);
    tvol_make(&c.t, VOL_CONST, 40, 40, 40, DCTVOL_U16, 12, 0);
    for (z = 0; z < 40; z++)
        for (y = 0; y < 40; y++)
            for (x = 0; x < 40; x++)
                c.t.v[((size_t)z * 40 + y) * 40 + x] = (int32_t)(500 + 60 * y);
    tcase_from(&c, sp, SCALE_FINE);
    for (ts = 0; ts < 2; ts++)
        for (view = 0; view < 4; view++) {
            dctvol_camera cam;
            dctvol_transfer tf;
            dctvol_render_opts o;
            uint8_t img[24 * 24 * 4];
            tf_const(&tf, 0.3f, 1.0f, 0.8f, 0.6f);
            tf.shading = 1;
            tf.ambient = 0;
            tf.diffuse = 1;
            tf.specular = view == 0 ? 0 : 0.3f;
            tf.shininess = 8;
            tf.nlights = 1;
            tf.light[0][2] = -1; /* from behind */
            tf.two_sided = (int)ts;
            if (view == 0)
                cam_angles(&cam, 0, 0, 0, 24, 24);
            else
                cam_random(&cam, &rs, 24, 24);
            check_paths(&c, NULL, 1, &cam, &tf, 1.0f, 50, 1, 50, &ffl, &ffx, ts ? "two-sided" : "one-sided");
            if (view == 0) {
                unsigned path;
                for (path = 0; path < 2; path++) {
                    opts_make(&o, path, 1.0f);
                    assert_int_equal(render_full(&c, &cam, &tf, &o, img, NULL), 0);
                    /* the centre pixel: the ramp's normal is exactly -y there */
                    x = 4 * (12 * 24 + 12);
                    if (ts)
                        assert_true(img[x] > 200 && img[x + 1] > 150);
                    else
                        assert_true(img[x] == 0 && img[x + 1] == 0 && img[x + 2] == 0);
                    lit[ts] += img[x];
                }
            }
        }
    tcase_free(&c);
    print_message("two-sided lighting: centre pixel red %d (one-sided) vs %d (two-sided), sum of both paths; "
                  "vs reference float min PSNR %.2f dB max diff %d, fixed %.2f dB\n",
                  lit[0], lit[1], ffl.min_psnr, ffl.maxd, ffx.min_psnr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_order),
        cmocka_unit_test(test_seam_free),
        cmocka_unit_test(test_lod_reference),
        cmocka_unit_test(test_lod_mixed),
        cmocka_unit_test(test_seam_lossy_figures),
        cmocka_unit_test(test_render_mb_sequence),
        cmocka_unit_test(test_termination),
        cmocka_unit_test(test_termination_culls),
        cmocka_unit_test(test_slab_analytic),
        cmocka_unit_test(test_opaque_box),
        cmocka_unit_test(test_tiles),
        cmocka_unit_test(test_mip),
        cmocka_unit_test(test_skipping_exact),
        cmocka_unit_test(test_dc_approx),
        cmocka_unit_test(test_raw),
        cmocka_unit_test(test_format2),
        cmocka_unit_test(test_invalid_camera),
        cmocka_unit_test(test_invalid_tf),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_degenerate_1x1x1),
        cmocka_unit_test(test_degenerate_small),
        cmocka_unit_test(test_transparent),
        cmocka_unit_test(test_jitter),
        cmocka_unit_test(test_two_sided),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
