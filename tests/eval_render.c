/*
 * eval_render.c - `make eval-render`: the paper's Fig. 13 for our data: PSNR
 * (over RGB, 8-bit) of images rendered from the compressed volume at s = 1,
 * 2, 4, 8 against images rendered from the original, averaged over 64 views
 * (16 azimuths x 4 elevations), for ct-bone, ct-skin, ct-bone-skin on both
 * CT volumes and mri-brain on the MRI. Also the fixed-point path against the
 * float path on the original. Images 256x256, float path.
 * Usage: build/eval-render [DATA_DIR] [VIEWS]
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>

#include "bench_common.h"
#include "dctvol_render.h"
#include "tool.h"

#define IMG 256

static dctvol_decoder dec;
static dctvol_renderer ren;
static uint16_t acc[IMG * IMG * 4];

static int render(const uint8_t *dcv, size_t dcv_size, const bvol *v, const char *preset, float az, float el,
                  unsigned path, uint8_t *img)
{
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_info info;
    dctvol_tile tile;
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_raw_volume rv;
    dctvol_render_opts o;
    const char *text = tool_tf_preset(preset);
    char err[200];
    int r;
    memset(&o, 0, sizeof o);
    o.path = path;
    if (dcv) {
        dctvol_source_memory(&src, &m, dcv, dcv_size);
        r = dctvol_decoder_open(&dec, &src, NULL);
        if (!r)
            r = dctvol_decoder_info(&dec, &info);
    } else {
        memset(&rv, 0, sizeof rv);
        dctvol_source_memory(&rv.src, &m, v->data, v->bytes); /* little-endian host assumed here */
        memcpy(rv.dims, v->dims, sizeof rv.dims);
        rv.type = v->type;
        rv.bits = v->bits;
        memcpy(rv.spacing, v->spacing, sizeof rv.spacing);
        r = dctvol_raw_info(&rv, &info);
    }
    if (r)
        return r;
    if (!text || tool_tf_parse_range(text, strlen(text), info.vmin, info.vmax, &tf, err, sizeof err))
        return DCTVOL_E_TF;
    memset(&cam, 0, sizeof cam);
    cam.azimuth = az;
    cam.elevation = el;
    cam.width = cam.height = IMG;
    r = dctvol_render_init(&ren, &info, &cam, &tf, &o);
    memset(&tile, 0, sizeof tile);
    tile.width = tile.height = IMG;
    tile.rgba = acc;
    if (!r)
        r = dctvol_tile_clear(&tile);
    if (!r)
        r = dcv ? dctvol_render(&ren, &dec, &tile) : dctvol_render_raw(&ren, &rv, &tile);
    if (!r)
        r = dctvol_render_finish(&ren, &tile, img, IMG * 4);
    return r;
}

static double psnr(const uint8_t *a, const uint8_t *b)
{
    double mse = 0;
    size_t i;
    for (i = 0; i < (size_t)IMG * IMG * 4; i++)
        if (i % 4 != 3)
            mse += (double)(a[i] - b[i]) * (a[i] - b[i]);
    mse /= (double)IMG * IMG * 3;
    return mse > 0 ? 10 * log10(255.0 * 255.0 / mse) : 99.0; /* identical: capped at 99 dB */
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../shared/data";
    int nviews = argc > 2 ? atoi(argv[2]) : 64;
    static const struct {
        const char *file;
        uint32_t d[3];
        unsigned type, bits;
        float sp[3];
        const char *presets[3];
    } vols[] = {
        {"cthead8_256x256x99_u8.raw", {256, 256, 99}, DCTVOL_U8, 8, {1, 1, 2}, {"ct-bone", "ct-skin", "ct-bone-skin"}},
        {"pelvis_512x512x150_u16.raw", {512, 512, 150}, DCTVOL_U16, 12, {1, 1, 1}, {"ct-bone", "ct-skin", "ct-bone-skin"}},
        {"mri_ch2_181x217x181_u8.raw", {181, 217, 181}, DCTVOL_U8, 8, {1, 1, 1}, {"mri-brain", NULL, NULL}},
    };
    static const double scales[] = {1, 2, 4, 8, 1};
    static uint8_t orig[IMG * IMG * 4], comp[IMG * IMG * 4], fixd[IMG * IMG * 4];
    double t0 = now_s();
    unsigned v;
    if (nviews < 1 || nviews > 64)
        nviews = 64;
    printf("Fig. 13 for our data: mean PSNR (dB, RGB) of renders from the compressed volume against renders of\n"
           "the original, over %d views (azimuths 0..337.5 by 22.5, elevations -30, 0, 30, 60), %dx%d, float path\n\n",
           nviews, IMG, IMG);
    printf("| volume | preset | ratio s=1 | s = 1 | s = 2 | s = 4 | s = 8 | min over views, s = 1 | s = 1, Table I's absolute steps (qbits 12) | fixed vs float, original |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (v = 0; v < 3; v++) {
        bvol bv;
        uint8_t *dcv[5];
        size_t dsz[5];
        unsigned k, p;
        if (bvol_load(&bv, dir, vols[v].file, vols[v].d[0], vols[v].d[1], vols[v].d[2], vols[v].type, vols[v].bits,
                      vols[v].sp[0], vols[v].sp[1], vols[v].sp[2]))
            continue;
        for (k = 0; k < 5; k++) {
            bv.qbits = k == 4 ? 12 : 0; /* the last: Table I's absolute steps */
            if (bvol_encode(&bv, scales[k], &dcv[k], &dsz[k], NULL))
                return 1;
        }
        bv.qbits = 0;
        for (p = 0; p < 3 && vols[v].presets[p]; p++) {
            double sum[5] = {0, 0, 0, 0, 0}, minv = 1e9, fsum = 0;
            int w;
            for (w = 0; w < nviews; w++) {
                float az = 22.5f * (float)(w % 16), el = -30.0f + 30.0f * (float)(w / 16);
                if (render(NULL, 0, &bv, vols[v].presets[p], az, el, DCTVOL_PATH_FLOAT, orig) ||
                    render(NULL, 0, &bv, vols[v].presets[p], az, el, DCTVOL_PATH_FIXED, fixd)) {
                    fprintf(stderr, "render failed\n");
                    return 1;
                }
                fsum += psnr(orig, fixd);
                for (k = 0; k < 5; k++) {
                    double q;
                    if (render(dcv[k], dsz[k], &bv, vols[v].presets[p], az, el, DCTVOL_PATH_FLOAT, comp))
                        return 1;
                    q = psnr(orig, comp);
                    sum[k] += q;
                    if (k == 0 && q < minv)
                        minv = q;
                }
            }
            printf("| %s | %s | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", vols[v].file,
                   vols[v].presets[p], (double)bv.bytes / dsz[0], sum[0] / nviews, sum[1] / nviews, sum[2] / nviews,
                   sum[3] / nviews, minv, sum[4] / nviews, fsum / nviews);
            fflush(stdout);
        }
        for (k = 0; k < 5; k++)
            free(dcv[k]);
        free(bv.data);
    }
    fprintf(stderr, "eval-render: %.0f s\n", now_s() - t0);
    return 0;
}
