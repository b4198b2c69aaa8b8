/*
 * ref_render.c - the reference ray caster of `make bench-peers`: renders a raw
 * volume with dctvol's view (docs/RENDER.md section 1) and transfer function
 * (section 3) in double precision, with a fine step (1/8 of the smallest
 * spacing by default), no early ray termination, the whole volume in memory
 * and trilinear interpolation, in one of two classification models:
 *
 *   --model pre   classify every voxel (opacity, gradient weighting, Blinn-Phong
 *                 colour), then interpolate opacity and opacity-weighted colour
 *                 at each sample: Levoy 1988, dctvol's model (RENDER.md section 4);
 *   --model post  interpolate the value and the voxels' gradients at each
 *                 sample, then classify and shade the sample (VTK's model).
 *
 * Samples lie at t_k = k dt along each ray, where the sample position in voxel
 * coordinates is inside [0, X-1] x [0, Y-1] x [0, Z-1], as in dctvol. Cells
 * whose 8 corners are all transparent contribute nothing and are skipped
 * (exactly: per 8^3 brick of cells, from the corners' opacities or value range).
 * Output: 8-bit RGB PNG, the picture over black, rounded.
 *
 *   ref_render IN.raw OUT.png --dims XxYxZ --type u8|u16 [--bits N] [--spacing x,y,z]
 *              --tf FILE [--view az,el[,roll]] [--size WxH] [--zoom z] [--model pre|post]
 *              [--step s] [--threads N]
 *   ref_render --resolve-tf FILE --type T [--bits N]   print FILE in voxel values,
 *              with the default gradient_full filled in (for bench/peers/vtk_render.py)
 */
#define _POSIX_C_SOURCE 200809L

#include <pthread.h>

#include "peers_common.h"

typedef struct ref {
    const pvol *p;
    pview vw;
    dctvol_transfer tf;
    int post;
    double dt, expo;          /* sample spacing; alpha correction exponent dt / unit */
    double ax[DCTVOL_TF_MAX], ay[DCTVOL_TF_MAX], cx[DCTVOL_TF_MAX], cy[DCTVOL_TF_MAX][3];
    double gfull;             /* 0: no gradient weighting */
    double lw[DCTVOL_MAX_LIGHTS][3], hv[DCTVOL_MAX_LIGHTS][3];
    unsigned nl;
    double *g;                /* voxel gradients (3 per voxel) */
    double *cls;              /* pre: alpha, alpha r, alpha g, alpha b per voxel */
    uint8_t *brick;           /* per 8^3 brick of cells: 1 = may be non-transparent */
    uint32_t nb[3];
    uint8_t *out;
    unsigned threads;
} ref;

static size_t vidx(const pvol *p, uint32_t x, uint32_t y, uint32_t z)
{
    return ((size_t)z * p->dims[1] + y) * p->dims[0] + x;
}

/* eq. 2 at voxel (x, y, z): central differences, one-sided at the faces, per
 * world unit (0 along an axis of one voxel) */
static void voxel_grad(const pvol *p, uint32_t x, uint32_t y, uint32_t z, double g[3])
{
    uint32_t q[3], k;
    q[0] = x;
    q[1] = y;
    q[2] = z;
    for (k = 0; k < 3; k++) {
        uint32_t a[3], b[3];
        memcpy(a, q, sizeof a);
        memcpy(b, q, sizeof b);
        a[k] = q[k] + 1 < p->dims[k] ? q[k] + 1 : p->dims[k] - 1;
        b[k] = q[k] > 0 ? q[k] - 1 : 0;
        g[k] = a[k] == b[k] ? 0
                            : ((double)p->v[vidx(p, a[0], a[1], a[2])] - p->v[vidx(p, b[0], b[1], b[2])]) /
                                  ((a[k] - b[k]) * p->sp[k]);
    }
}

/* Opacity (corrected to dt) and colour of value v with gradient g. */
static void classify(const ref *r, double v, const double g[3], double *alpha, double rgb[3])
{
    double a = peers_pl(r->ax, r->ay, r->tf.nalpha, 1, v), gm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    unsigned c, l;
    if (r->gfull > 0)
        a *= gm / r->gfull < 1 ? gm / r->gfull : 1;
    *alpha = a >= 1 ? 1 : 1 - pow(1 - a, r->expo);
    for (c = 0; c < 3; c++)
        rgb[c] = peers_pl(r->cx, &r->cy[0][c], r->tf.ncolor, 3, v);
    if (!r->tf.shading)
        return;
    {
        double n[3], dif = 0, spec = 0;
        if (gm > 0) {
            for (c = 0; c < 3; c++)
                n[c] = -g[c] / gm;
            for (l = 0; l < r->nl; l++) {
                double nl = n[0] * r->lw[l][0] + n[1] * r->lw[l][1] + n[2] * r->lw[l][2];
                double nh = n[0] * r->hv[l][0] + n[1] * r->hv[l][1] + n[2] * r->hv[l][2];
                dif += nl > 0 ? nl : 0;
                spec += nh > 0 ? pow(nh, r->tf.shininess) : 0;
            }
        }
        for (c = 0; c < 3; c++) {
            double x = rgb[c] * (r->tf.ambient + r->tf.diffuse * dif) + r->tf.specular * spec;
            rgb[c] = x < 0 ? 0 : x > 1 ? 1 : x;
        }
    }
}

/* g_map is zero everywhere on [lo, hi] */
static int transparent_range(const ref *r, double lo, double hi)
{
    unsigned j;
    if (peers_pl(r->ax, r->ay, r->tf.nalpha, 1, lo) > 0 || peers_pl(r->ax, r->ay, r->tf.nalpha, 1, hi) > 0)
        return 0;
    for (j = 0; j < r->tf.nalpha; j++)
        if (r->ax[j] > lo && r->ax[j] < hi && r->ay[j] > 0)
            return 0;
    return 1;
}

/* Cells c..c+7 of a brick use voxels c..c+8 on each axis. */
static void bricks(ref *r)
{
    const pvol *p = r->p;
    uint32_t b[3], k, x, y, z, lo[3], hi[3];
    for (k = 0; k < 3; k++)
        r->nb[k] = (p->dims[k] + 6) / 8 + 1;
    r->brick = (uint8_t *)calloc((size_t)r->nb[0] * r->nb[1] * r->nb[2], 1);
    for (b[2] = 0; b[2] < r->nb[2]; b[2]++)
        for (b[1] = 0; b[1] < r->nb[1]; b[1]++)
            for (b[0] = 0; b[0] < r->nb[0]; b[0]++) {
                double vlo = 1e300, vhi = -1e300;
                int any = 0;
                for (k = 0; k < 3; k++) {
                    lo[k] = 8 * b[k];
                    hi[k] = 8 * b[k] + 8;
                    if (hi[k] > p->dims[k] - 1)
                        hi[k] = p->dims[k] - 1;
                }
                if (lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2])
                    continue;
                for (z = lo[2]; z <= hi[2] && !any; z++)
                    for (y = lo[1]; y <= hi[1] && !any; y++)
                        for (x = lo[0]; x <= hi[0]; x++) {
                            size_t i = vidx(p, x, y, z);
                            if (r->post) {
                                vlo = p->v[i] < vlo ? p->v[i] : vlo;
                                vhi = p->v[i] > vhi ? p->v[i] : vhi;
                            } else if (r->cls[4 * i] > 0) {
                                any = 1;
                                break;
                            }
                        }
                if (r->post)
                    any = !transparent_range(r, vlo, vhi);
                r->brick[((size_t)b[2] * r->nb[1] + b[1]) * r->nb[0] + b[0]] = (uint8_t)any;
            }
}

static void render_pixel(const ref *r, uint32_t px, uint32_t py, uint8_t out[3])
{
    const pvol *p = r->p;
    const pview *vw = &r->vw;
    double u = (px + 0.5 - vw->w / 2.0) / vw->scale, v = (vw->h / 2.0 - (py + 0.5)) / vw->scale;
    double o[3], dq[3], tmin = -1e300, tmax = 1e300, C[3] = {0, 0, 0}, acc = 0;
    long k, k0, k1;
    int a;
    for (a = 0; a < 3; a++) {
        double L = p->dims[a] - 1.0;
        o[a] = (vw->C[a] + u * vw->R[a] + v * vw->U[a]) / p->sp[a]; /* voxel coordinates at t = 0 */
        dq[a] = vw->D[a] / p->sp[a];
        if (fabs(dq[a]) < 1e-300) {
            if (o[a] < -1e-9 || o[a] > L + 1e-9)
                tmax = -1e300;
        } else {
            double t0 = (0 - o[a]) / dq[a], t1 = (L - o[a]) / dq[a];
            if (t0 > t1) {
                double s = t0;
                t0 = t1;
                t1 = s;
            }
            tmin = t0 > tmin ? t0 : tmin;
            tmax = t1 < tmax ? t1 : tmax;
        }
    }
    out[0] = out[1] = out[2] = 0;
    if (tmin > tmax)
        return;
    k0 = (long)ceil(tmin / r->dt - 1e-9);
    k1 = (long)floor(tmax / r->dt + 1e-9);
    for (k = k0; k <= k1; k++) {
        double t = k * r->dt, q[3], f[3], w[8], A = 0, Cp[3] = {0, 0, 0};
        uint32_t c[3];
        size_t base, step[3];
        int j;
        for (a = 0; a < 3; a++) {
            double L = p->dims[a] - 1.0;
            q[a] = o[a] + t * dq[a];
            if (q[a] < 0)
                q[a] = 0; /* within 1e-9 of the face: rounding */
            if (q[a] > L)
                q[a] = L;
            if (p->dims[a] == 1) {
                c[a] = 0;
                f[a] = 0;
            } else {
                c[a] = (uint32_t)floor(q[a]);
                if (c[a] > p->dims[a] - 2)
                    c[a] = p->dims[a] - 2;
                f[a] = q[a] - c[a];
            }
        }
        if (!r->brick[((size_t)(c[2] / 8) * r->nb[1] + c[1] / 8) * r->nb[0] + c[0] / 8])
            continue;
        base = vidx(p, c[0], c[1], c[2]);
        step[0] = p->dims[0] > 1 ? 1 : 0;
        step[1] = p->dims[1] > 1 ? p->dims[0] : 0;
        step[2] = p->dims[2] > 1 ? (size_t)p->dims[0] * p->dims[1] : 0;
        for (j = 0; j < 8; j++)
            w[j] = (j & 1 ? f[0] : 1 - f[0]) * (j & 2 ? f[1] : 1 - f[1]) * (j & 4 ? f[2] : 1 - f[2]);
        if (!r->post) {
            for (j = 0; j < 8; j++) {
                const double *cl = r->cls + 4 * (base + (j & 1 ? step[0] : 0) + (j & 2 ? step[1] : 0) +
                                                 (j & 4 ? step[2] : 0));
                A += w[j] * cl[0];
                Cp[0] += w[j] * cl[1];
                Cp[1] += w[j] * cl[2];
                Cp[2] += w[j] * cl[3];
            }
        } else {
            double val = 0, g[3] = {0, 0, 0}, rgb[3];
            for (j = 0; j < 8; j++) {
                size_t i = base + (j & 1 ? step[0] : 0) + (j & 2 ? step[1] : 0) + (j & 4 ? step[2] : 0);
                val += w[j] * p->v[i];
                g[0] += w[j] * r->g[3 * i];
                g[1] += w[j] * r->g[3 * i + 1];
                g[2] += w[j] * r->g[3 * i + 2];
            }
            classify(r, val, g, &A, rgb);
            for (a = 0; a < 3; a++)
                Cp[a] = A * rgb[a];
        }
        for (a = 0; a < 3; a++)
            C[a] += (1 - acc) * Cp[a];
        acc += (1 - acc) * A;
    }
    for (a = 0; a < 3; a++) {
        double x = C[a] < 0 ? 0 : C[a] > 1 ? 1 : C[a];
        out[a] = (uint8_t)floor(255 * x + 0.5);
    }
}

typedef struct job {
    const ref *r;
    unsigned id;
} job;

static void *rows(void *arg)
{
    const job *jb = (const job *)arg;
    const ref *r = jb->r;
    uint32_t y, x;
    for (y = jb->id; y < r->vw.h; y += r->threads)
        for (x = 0; x < r->vw.w; x++)
            render_pixel(r, x, y, r->out + 3 * ((size_t)y * r->vw.w + x));
    return NULL;
}

static void resolve_tf(const char *path, pvol *p)
{
    dctvol_transfer tf;
    unsigned j;
    p->vmin = 0;
    p->vmax = (double)((1u << p->bits) - 1);
    peers_load_tf(path, p, &tf);
    printf("# %s resolved for values %g..%g by ref_render --resolve-tf\n", path, p->vmin, p->vmax);
    printf("mode %s\nunits value\n", tf.mode == DCTVOL_MODE_MIP ? "mip" : "composite");
    for (j = 0; j < tf.nalpha; j++)
        printf("alpha %.9g %.9g\n", tf.alpha[j].value, tf.alpha[j].alpha);
    for (j = 0; j < tf.ncolor; j++)
        printf("color %.9g %.9g %.9g %.9g\n", tf.color[j].value, tf.color[j].rgb[0], tf.color[j].rgb[1],
               tf.color[j].rgb[2]);
    if (tf.gradient_weight)
        printf("gradient on %.9g\n", tf.gradient_full > 0 ? tf.gradient_full : (p->vmax - p->vmin) / 8);
    else
        printf("gradient off\n");
    printf("shading %s\nambient %.9g\ndiffuse %.9g\nspecular %.9g\nshininess %.9g\n", tf.shading ? "on" : "off",
           tf.ambient, tf.diffuse, tf.specular, tf.shininess);
    for (j = 0; j < tf.nlights; j++)
        printf("light %.9g %.9g %.9g\n", tf.light[j][0], tf.light[j][1], tf.light[j][2]);
}

static void usage(void)
{
    fprintf(stderr, "usage: ref_render IN.raw OUT.png --dims XxYxZ --type u8|u16 [--bits N] [--spacing x,y,z]\n"
                    "       --tf FILE [--view az,el[,roll]] [--size WxH] [--zoom z] [--model pre|post]\n"
                    "       [--step s] [--threads N]\n"
                    "       ref_render --resolve-tf FILE --type u8|u16 [--bits N]\n");
    exit(2);
}

int main(int argc, char **argv)
{
    static ref r;
    pvol p;
    const char *in = NULL, *outp = NULL, *tfp = NULL, *resolve = NULL, *v;
    double view[3] = {0, 0, 0}, zoom = 1, step = 0.125, smin, t0 = peers_now();
    long bits = 0, threads = 1;
    float sp[3] = {1, 1, 1};
    pthread_t th[64];
    job jobs[64];
    unsigned l;
    int i, c;
    size_t n, x;

    tool_set_name("ref_render");
    memset(&p, 0, sizeof p);
    memset(&r, 0, sizeof r);
    r.vw.w = r.vw.h = 512;
    for (i = 1; i < argc; i++) {
        if (tool_opt(argc, argv, &i, "--dims", &v)) {
            if (tool_parse_dims(v, p.dims))
                usage();
        } else if (tool_opt(argc, argv, &i, "--type", &v)) {
            if (tool_parse_type(v, &p.type))
                usage();
        } else if (tool_opt(argc, argv, &i, "--bits", &v)) {
            if (tool_parse_long(v, 1, 16, &bits))
                usage();
        } else if (tool_opt(argc, argv, &i, "--spacing", &v)) {
            if (tool_parse_spacing(v, sp))
                usage();
        } else if (tool_opt(argc, argv, &i, "--tf", &v)) {
            tfp = v;
        } else if (tool_opt(argc, argv, &i, "--resolve-tf", &v)) {
            resolve = v;
        } else if (tool_opt(argc, argv, &i, "--view", &v)) {
            if (peers_parse_view(v, view))
                usage();
        } else if (tool_opt(argc, argv, &i, "--size", &v)) {
            if (peers_parse_size(v, &r.vw.w, &r.vw.h))
                usage();
        } else if (tool_opt(argc, argv, &i, "--zoom", &v)) {
            if (tool_parse_double(v, 1e-3, 1e3, &zoom))
                usage();
        } else if (tool_opt(argc, argv, &i, "--step", &v)) {
            if (tool_parse_double(v, 1e-3, 100, &step))
                usage();
        } else if (tool_opt(argc, argv, &i, "--threads", &v)) {
            if (tool_parse_long(v, 1, 64, &threads))
                usage();
        } else if (tool_opt(argc, argv, &i, "--model", &v)) {
            if (strcmp(v, "pre") && strcmp(v, "post"))
                usage();
            r.post = strcmp(v, "post") == 0;
        } else if (argv[i][0] == '-') {
            usage();
        } else if (!in) {
            in = argv[i];
        } else if (!outp) {
            outp = argv[i];
        } else {
            usage();
        }
    }
    p.bits = (unsigned)bits;
    if (resolve) {
        if (!p.type)
            usage();
        if (!p.bits)
            p.bits = p.type == DCTVOL_U8 ? 8 : 16;
        resolve_tf(resolve, &p);
        return 0;
    }
    if (!in || !outp || !tfp || !p.type || !p.dims[0])
        usage();
    for (c = 0; c < 3; c++)
        p.sp[c] = sp[c];
    pvol_load(&p, in);
    peers_load_tf(tfp, &p, &r.tf);
    if (r.tf.mode != DCTVOL_MODE_COMPOSITE) {
        fprintf(stderr, "ref_render: composite transfer functions only\n");
        return 2;
    }
    r.p = &p;
    pview_init(&r.vw, &p, view[0], view[1], view[2], zoom, r.vw.w, r.vw.h);
    smin = p.sp[0] < p.sp[1] ? p.sp[0] : p.sp[1];
    smin = p.sp[2] < smin ? p.sp[2] : smin;
    r.dt = step * smin;
    r.expo = step;
    for (l = 0; l < r.tf.nalpha; l++) {
        r.ax[l] = r.tf.alpha[l].value;
        r.ay[l] = r.tf.alpha[l].alpha;
    }
    for (l = 0; l < r.tf.ncolor; l++) {
        r.cx[l] = r.tf.color[l].value;
        for (c = 0; c < 3; c++)
            r.cy[l][c] = r.tf.color[l].rgb[c];
    }
    r.gfull = !r.tf.gradient_weight ? 0 : r.tf.gradient_full > 0 ? r.tf.gradient_full : (p.vmax - p.vmin) / 8;
    r.nl = r.tf.nlights ? r.tf.nlights : 1;
    for (l = 0; l < r.nl; l++) {
        double lv[3] = {0, 0, 1}, len = 0, hl = 0;
        if (r.tf.nlights)
            for (c = 0; c < 3; c++)
                lv[c] = r.tf.light[l][c];
        for (c = 0; c < 3; c++) { /* world lw = x R + y U - z D */
            r.lw[l][c] = lv[0] * r.vw.R[c] + lv[1] * r.vw.U[c] - lv[2] * r.vw.D[c];
            len += r.lw[l][c] * r.lw[l][c];
        }
        for (c = 0; c < 3; c++) {
            r.lw[l][c] /= sqrt(len);
            r.hv[l][c] = r.lw[l][c] - r.vw.D[c];
            hl += r.hv[l][c] * r.hv[l][c];
        }
        for (c = 0; c < 3; c++)
            r.hv[l][c] = hl > 0 ? r.hv[l][c] / sqrt(hl) : 0;
    }
    n = (size_t)p.dims[0] * p.dims[1] * p.dims[2];
    if (r.post)
        r.g = (double *)malloc(3 * n * sizeof *r.g);
    else
        r.cls = (double *)malloc(4 * n * sizeof *r.cls);
    if (!r.g && !r.cls) {
        fprintf(stderr, "ref_render: out of memory\n");
        return 1;
    }
    for (x = 0; x < n; x++) {
        double g[3], a, rgb[3];
        voxel_grad(&p, (uint32_t)(x % p.dims[0]), (uint32_t)(x / p.dims[0] % p.dims[1]),
                   (uint32_t)(x / p.dims[0] / p.dims[1]), g);
        if (r.post) {
            memcpy(r.g + 3 * x, g, sizeof g);
            continue;
        }
        classify(&r, p.v[x], g, &a, rgb);
        r.cls[4 * x] = a;
        for (c = 0; c < 3; c++)
            r.cls[4 * x + 1 + c] = a * rgb[c];
    }
    bricks(&r);
    r.out = (uint8_t *)malloc(3 * (size_t)r.vw.w * r.vw.h);
    r.threads = (unsigned)threads;
    for (l = 0; l < r.threads; l++) {
        jobs[l].r = &r;
        jobs[l].id = l;
        if (pthread_create(&th[l], NULL, rows, &jobs[l]) != 0) {
            fprintf(stderr, "ref_render: cannot start a thread\n");
            return 1;
        }
    }
    for (l = 0; l < r.threads; l++)
        pthread_join(th[l], NULL);
    peers_write_png(outp, r.out, r.vw.w, r.vw.h);
    printf("ref_render: %s, model %s, step %g, %ux%u, %.1f s\n", outp, r.post ? "post" : "pre", step, r.vw.w,
           r.vw.h, peers_now() - t0);
    return 0;
}
