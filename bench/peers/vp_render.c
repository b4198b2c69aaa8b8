/*
 * vp_render.c - VolPack's pre-classified shear-warp renderer (Lacroute and
 * Levoy 1994; vpClassifyVolume, vpRenderClassifiedVolume) on a raw volume with
 * dctvol's view and transfer function, for `make bench-peers`. Renders a
 * turntable of N frames (azimuth DEG apart) in one process and prints the
 * time of each step as "key: value" lines.
 *
 * How dctvol's model is expressed (docs/ACCURACY.md, "Peers"):
 * - voxel fields: a 13-bit encoded normal (vpNormalIndex of n = -grad/|grad|,
 *   central differences with the voxel spacing, as dctvol's eq. 2), the value
 *   (16 bits), and |grad| quantized to 8 bits (code = |grad| / G * 128, G the
 *   transfer function's gradient_full);
 * - opacity = scalar table(value) x gradient table(code) (vpSetClassifierTable),
 *   opacity per unit length of the smallest spacing; VolPack corrects it for the
 *   distance between slices along the ray in voxel units (exact for isotropic
 *   voxels) and stores it in 8 bits;
 * - colour: one VolPack material per colour point of the map, each voxel a mix
 *   of the materials (the weight table = the map's linear interpolation weights,
 *   for 256 steps over the map's span: the weight field must be one byte); the
 *   shading table (vpSetLookupShader) is filled here per
 *   frame with dctvol's Blinn-Phong terms for each encoded normal, in 0..255;
 * - view: VP_VIEW and VP_PROJECT are the identity and VP_MODEL the matrix that
 *   takes VolPack's object coordinates to the image position dctvol gives a
 *   voxel (vp_view.c: object = (index - len / 2) / max len; image pixel i is
 *   sampled at i, dctvol's pixel centre is i + 0.5).
 *
 *   vp_render IN.raw OUTPREFIX --dims XxYxZ --type u8|u16 [--bits N] [--spacing x,y,z]
 *             --tf FILE [--view az,el] [--frames N] [--orbit DEG] [--size WxH] [--zoom z]
 * writes OUTPREFIX-0000.png, OUTPREFIX-0001.png, ...
 */
#define _POSIX_C_SOURCE 200809L

#include <stddef.h>
#include <volpack.h>

#include "peers_common.h"

#define GSTEPS 128 /* gradient codes per G */

#define WCODES 256 /* material-weight codes over the colour map's span */

typedef struct vox {
    uint16_t normal; /* field 0: encoded normal (shading) */
    uint8_t wcode;   /* field 1: position in the colour map (material weights; VolPack
                      * wants a 1-byte weight field) */
    uint8_t grad;    /* field 2: |grad| code (opacity) */
    uint16_t value;  /* field 3: value (opacity) */
} vox;

static void vp_check(vpContext *vpc, vpResult r, const char *what)
{
    if (r != VP_OK) {
        fprintf(stderr, "vp_render: %s: %s\n", what, vpGetErrorString(vpGetError(vpc)));
        exit(1);
    }
}

static void mat_mul(double out[4][4], double a[4][4], double b[4][4])
{
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            out[i][j] = 0;
            for (k = 0; k < 4; k++)
                out[i][j] += a[i][k] * b[k][j];
        }
}

/* VP_MODEL for dctvol's view: viewport^-1 * T * prematrix^-1 (vp_view.c). */
static void model_matrix(const pvol *p, const pview *vw, double M[4][4])
{
    double T[4][4], Vi[4][4], Pi[4][4], tmp[4][4], cr = 0, cu = 0, cd = 0;
    uint32_t maxdim = p->dims[0];
    int a;
    memset(T, 0, sizeof T);
    memset(Vi, 0, sizeof Vi);
    memset(Pi, 0, sizeof Pi);
    for (a = 0; a < 3; a++) {
        maxdim = p->dims[a] > maxdim ? p->dims[a] : maxdim;
        cr += vw->C[a] * vw->R[a];
        cu += vw->C[a] * vw->U[a];
        cd += vw->C[a] * vw->D[a];
    }
    /* voxel index -> image x (right), y (down), depth; VolPack composites the
     * slices in the order of decreasing image z (with the other sign the
     * pictures show the back faces: tested on an asymmetric phantom) */
    for (a = 0; a < 3; a++) {
        T[0][a] = vw->scale * vw->R[a] * p->sp[a];
        T[1][a] = -vw->scale * vw->U[a] * p->sp[a];
        T[2][a] = -vw->D[a] * p->sp[a] / (2 * vw->diam); /* depth grows towards the viewer */
        Pi[a][a] = maxdim;
        Pi[a][3] = p->dims[a] * 0.5;
    }
    T[0][3] = vw->w / 2.0 - 0.5 - vw->scale * cr;
    T[1][3] = vw->h / 2.0 - 0.5 + vw->scale * cu;
    T[2][3] = 0.5 + cd / (2 * vw->diam);
    T[3][3] = Pi[3][3] = Vi[3][3] = 1;
    Vi[0][0] = 2.0 / vw->w;
    Vi[0][3] = -1;
    Vi[1][1] = 2.0 / vw->h;
    Vi[1][3] = -1;
    Vi[2][2] = -2;
    Vi[2][3] = 1;
    mat_mul(tmp, T, Pi);
    mat_mul(M, Vi, tmp);
}

int main(int argc, char **argv)
{
    pvol p;
    pview vw;
    dctvol_transfer tf;
    const char *in = NULL, *prefix = NULL, *tfp = NULL, *v;
    double view[3] = {0, 0, 0}, zoom = 1, orbit = 45, gfull, t0 = peers_now(), t;
    double nrm[VP_NORM_MAX + 1][3], lw[DCTVOL_MAX_LIGHTS][3], hv[DCTVOL_MAX_LIGHTS][3];
    long bits = 0, frames = 1;
    float sp[3] = {1, 1, 1}, *scalar_tab, *grad_tab, *weight_tab, *shade_tab;
    uint32_t w = 512, h = 512, x, y, z;
    unsigned nmat, m, l, nl, vmaxi;
    size_t n, i;
    vox *vx;
    uint8_t *img;
    vpContext *vpc;
    int k, c, f;

    tool_set_name("vp_render");
    memset(&p, 0, sizeof p);
    for (k = 1; k < argc; k++) {
        if (tool_opt(argc, argv, &k, "--dims", &v)) {
            if (tool_parse_dims(v, p.dims))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--type", &v)) {
            if (tool_parse_type(v, &p.type))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--bits", &v)) {
            if (tool_parse_long(v, 1, 16, &bits))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--spacing", &v)) {
            if (tool_parse_spacing(v, sp))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--tf", &v)) {
            tfp = v;
        } else if (tool_opt(argc, argv, &k, "--view", &v)) {
            if (peers_parse_view(v, view))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--size", &v)) {
            if (peers_parse_size(v, &w, &h))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--zoom", &v)) {
            if (tool_parse_double(v, 1e-3, 1e3, &zoom))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--frames", &v)) {
            if (tool_parse_long(v, 1, 100000, &frames))
                goto usage;
        } else if (tool_opt(argc, argv, &k, "--orbit", &v)) {
            if (tool_parse_double(v, -360, 360, &orbit))
                goto usage;
        } else if (argv[k][0] == '-') {
            goto usage;
        } else if (!in) {
            in = argv[k];
        } else if (!prefix) {
            prefix = argv[k];
        } else {
            goto usage;
        }
    }
    if (!in || !prefix || !tfp || !p.type || !p.dims[0])
        goto usage;
    p.bits = (unsigned)bits;
    for (c = 0; c < 3; c++)
        p.sp[c] = sp[c];
    pvol_load(&p, in);
    peers_load_tf(tfp, &p, &tf);
    if (tf.mode != DCTVOL_MODE_COMPOSITE || tf.ncolor > VP_MAX_MATERIAL) {
        fprintf(stderr, "vp_render: composite transfer functions with at most %d colour points only\n",
                VP_MAX_MATERIAL);
        return 2;
    }
    t = peers_now();
    printf("load_ms: %.3f\n", 1e3 * (t - t0));

    /* voxel fields: normal, value, gradient code (dctvol's eq. 2 with the spacing) */
    n = (size_t)p.dims[0] * p.dims[1] * p.dims[2];
    vmaxi = (unsigned)p.vmax;
    gfull = !tf.gradient_weight ? 0 : tf.gradient_full > 0 ? tf.gradient_full : (p.vmax - p.vmin) / 8;
    vx = (vox *)malloc(n * sizeof *vx);
    if (!vx) {
        fprintf(stderr, "vp_render: out of memory\n");
        return 1;
    }
    for (z = 0, i = 0; z < p.dims[2]; z++)
        for (y = 0; y < p.dims[1]; y++)
            for (x = 0; x < p.dims[0]; x++, i++) {
                uint32_t q[3], lo, hi;
                double g[3], gm;
                size_t st[3];
                q[0] = x;
                q[1] = y;
                q[2] = z;
                st[0] = 1;
                st[1] = p.dims[0];
                st[2] = (size_t)p.dims[0] * p.dims[1];
                for (c = 0; c < 3; c++) {
                    lo = q[c] > 0 ? q[c] - 1 : 0;
                    hi = q[c] + 1 < p.dims[c] ? q[c] + 1 : p.dims[c] - 1;
                    g[c] = hi == lo ? 0
                                    : ((double)p.v[i + (hi - q[c]) * st[c]] - p.v[i - (q[c] - lo) * st[c]]) /
                                          ((hi - lo) * p.sp[c]);
                }
                gm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
                vx[i].normal = (uint16_t)(gm > 0 ? vpNormalIndex(-g[0] / gm, -g[1] / gm, -g[2] / gm) : 0);
                vx[i].value = p.v[i] > vmaxi ? (uint16_t)vmaxi : p.v[i];
                vx[i].grad = (uint8_t)(gfull > 0 ? (gm / gfull * GSTEPS > 255 ? 255 : floor(gm / gfull * GSTEPS + 0.5))
                                                 : 0);
                if (tf.ncolor > 1) {
                    double c0 = tf.color[0].value, c1 = tf.color[tf.ncolor - 1].value;
                    double u = (p.v[i] - c0) / (c1 - c0) * (WCODES - 1);
                    vx[i].wcode = (uint8_t)(u <= 0 ? 0 : u >= WCODES - 1 ? WCODES - 1 : floor(u + 0.5));
                } else {
                    vx[i].wcode = 0;
                }
            }
    free(p.v);
    t0 = peers_now();
    printf("normals_ms: %.3f\n", 1e3 * (t0 - t));

    /* tables */
    nmat = tf.ncolor;
    scalar_tab = (float *)malloc((vmaxi + 1) * sizeof *scalar_tab);
    grad_tab = (float *)malloc(256 * sizeof *grad_tab);
    weight_tab = (float *)calloc((size_t)WCODES * nmat, sizeof *weight_tab);
    shade_tab = (float *)malloc((size_t)(VP_NORM_MAX + 1) * nmat * 3 * sizeof *shade_tab);
    img = (uint8_t *)malloc((size_t)w * h * 3);
    if (!scalar_tab || !grad_tab || !weight_tab || !shade_tab || !img) {
        fprintf(stderr, "vp_render: out of memory\n");
        return 1;
    }
    {
        double ax[DCTVOL_TF_MAX], ay[DCTVOL_TF_MAX];
        for (m = 0; m < tf.nalpha; m++) {
            ax[m] = tf.alpha[m].value;
            ay[m] = tf.alpha[m].alpha;
        }
        for (i = 0; i <= vmaxi; i++)
            scalar_tab[i] = (float)peers_pl(ax, ay, tf.nalpha, 1, (double)i);
        for (i = 0; i < WCODES && nmat > 1; i++) { /* linear interpolation weights of the colour map */
            double c0 = tf.color[0].value, c1 = tf.color[nmat - 1].value;
            double val = c0 + (c1 - c0) * (double)i / (WCODES - 1);
            for (m = 1; m < nmat - 1 && val >= tf.color[m].value; m++)
                ;
            weight_tab[i * nmat + m] =
                (float)((val - tf.color[m - 1].value) / (tf.color[m].value - tf.color[m - 1].value));
            if (weight_tab[i * nmat + m] > 1)
                weight_tab[i * nmat + m] = 1;
            weight_tab[i * nmat + m - 1] = 1 - weight_tab[i * nmat + m];
        }
        for (i = 0; i < 256; i++)
            grad_tab[i] = gfull > 0 ? (float)(i >= GSTEPS ? 1.0 : (double)i / GSTEPS) : 1.0f;
        for (i = 0; i <= VP_NORM_MAX; i++)
            if (i < 2 || vpNormal((int)i, &nrm[i][0], &nrm[i][1], &nrm[i][2]) != VP_OK)
                nrm[i][0] = nrm[i][1] = nrm[i][2] = 0;
    }

    vpc = vpCreateContext();
    vp_check(vpc, vpSetVolumeSize(vpc, (int)p.dims[0], (int)p.dims[1], (int)p.dims[2]), "vpSetVolumeSize");
    vp_check(vpc, vpSetVoxelSize(vpc, sizeof(vox), 4, 2, 2), "vpSetVoxelSize");
    vp_check(vpc, vpSetVoxelField(vpc, 0, sizeof(uint16_t), offsetof(vox, normal), VP_NORM_MAX), "normal field");
    vp_check(vpc, vpSetVoxelField(vpc, 1, sizeof(uint8_t), offsetof(vox, wcode), WCODES - 1), "weight field");
    vp_check(vpc, vpSetVoxelField(vpc, 2, sizeof(uint8_t), offsetof(vox, grad), 255), "gradient field");
    vp_check(vpc, vpSetVoxelField(vpc, 3, sizeof(uint16_t), offsetof(vox, value), (int)vmaxi), "value field");
    vp_check(vpc,
             vpSetRawVoxels(vpc, vx, (int)(n * sizeof(vox)), sizeof(vox), (int)(p.dims[0] * sizeof(vox)),
                            (int)((size_t)p.dims[0] * p.dims[1] * sizeof(vox))),
             "vpSetRawVoxels");
    vp_check(vpc, vpSetClassifierTable(vpc, 0, 2, grad_tab, 256 * sizeof(float)), "gradient table");
    vp_check(vpc, vpSetClassifierTable(vpc, 1, 3, scalar_tab, (int)((vmaxi + 1) * sizeof(float))), "value table");
    /* voxels below 1/255 are stored with opacity 0 anyway (vp_rle.c: 8 bits,
     * truncated); leaving them out of the run-length volume changes no pixel */
    vp_check(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.99 / 255), "VP_MIN_VOXEL_OPACITY");
    vp_check(vpc,
             vpSetLookupShader(vpc, 3, (int)nmat, 0, shade_tab, (int)((VP_NORM_MAX + 1) * nmat * 3 * sizeof(float)),
                               nmat > 1 ? 1 : 0, nmat > 1 ? weight_tab : NULL,
                               nmat > 1 ? (int)(WCODES * nmat * sizeof(float)) : 0),
             "vpSetLookupShader");
    vp_check(vpc, vpSetImage(vpc, img, (int)w, (int)h, (int)(w * 3), VP_RGB), "vpSetImage");
    vp_check(vpc, vpClassifyVolume(vpc), "vpClassifyVolume");
    free(vx); /* the classified (run-length) volume is VolPack's own copy */
    t = peers_now();
    printf("classify_ms: %.3f\n", 1e3 * (t - t0));

    nl = tf.nlights ? tf.nlights : 1;
    for (f = 0; f < frames; f++) {
        double M[4][4];
        char path[4096];
        pview_init(&vw, &p, view[0] + f * orbit, view[1], view[2], zoom, w, h);
        model_matrix(&p, &vw, M);
        t0 = peers_now();
        for (l = 0; l < nl; l++) { /* dctvol's lights: view space, world lw = x R + y U - z D */
            double lv[3] = {0, 0, 1}, len = 0, hl = 0;
            if (tf.nlights)
                for (c = 0; c < 3; c++)
                    lv[c] = tf.light[l][c];
            for (c = 0; c < 3; c++) {
                lw[l][c] = lv[0] * vw.R[c] + lv[1] * vw.U[c] - lv[2] * vw.D[c];
                len += lw[l][c] * lw[l][c];
            }
            for (c = 0; c < 3; c++) {
                lw[l][c] /= sqrt(len);
                hv[l][c] = lw[l][c] - vw.D[c];
                hl += hv[l][c] * hv[l][c];
            }
            for (c = 0; c < 3; c++)
                hv[l][c] = hl > 0 ? hv[l][c] / sqrt(hl) : 0;
        }
        for (i = 0; i <= VP_NORM_MAX; i++) {
            double dif = 0, spec = 0;
            int zero = nrm[i][0] == 0 && nrm[i][1] == 0 && nrm[i][2] == 0;
            for (l = 0; l < nl && !zero; l++) {
                double nd = nrm[i][0] * lw[l][0] + nrm[i][1] * lw[l][1] + nrm[i][2] * lw[l][2];
                double nh = nrm[i][0] * hv[l][0] + nrm[i][1] * hv[l][1] + nrm[i][2] * hv[l][2];
                dif += nd > 0 ? nd : 0;
                spec += nh > 0 ? pow(nh, tf.shininess) : 0;
            }
            for (m = 0; m < nmat; m++)
                for (c = 0; c < 3; c++) {
                    double col = tf.color[m].rgb[c];
                    if (tf.shading)
                        col = col * (tf.ambient + tf.diffuse * dif) + tf.specular * spec;
                    col = col < 0 ? 0 : col > 1 ? 1 : col;
                    shade_tab[(i * nmat + m) * 3 + c] = (float)(255 * col);
                }
        }
        vp_check(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
        vp_check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
        vp_check(vpc, vpCurrentMatrix(vpc, VP_PROJECT), "vpCurrentMatrix");
        vp_check(vpc, vpIdentityMatrix(vpc), "vpIdentityMatrix");
        vp_check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
        vp_check(vpc, vpSetMatrix(vpc, M), "vpSetMatrix");
        vp_check(vpc, vpRenderClassifiedVolume(vpc), "vpRenderClassifiedVolume");
        t = peers_now();
        printf("frame: %d\nazimuth: %g\ntime_ms: %.3f\n", f, view[0] + f * orbit, 1e3 * (t - t0));
        snprintf(path, sizeof path, "%s-%04d.png", prefix, f);
        peers_write_png(path, img, w, h);
    }
    fflush(stdout);
    return 0;
usage:
    fprintf(stderr, "usage: vp_render IN.raw OUTPREFIX --dims XxYxZ --type u8|u16 [--bits N] [--spacing x,y,z]\n"
                    "       --tf FILE [--view az,el] [--frames N] [--orbit DEG] [--size WxH] [--zoom z]\n");
    return 2;
}
