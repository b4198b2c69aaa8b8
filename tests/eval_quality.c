/*
 * eval_quality.c - `make eval-termination` and `make eval-jitter`: the
 * renderer's sampling knobs against a fine-step reference, on the original
 * volumes of ../shared/data (rendered raw, so that compression plays no
 * part), float path.
 *
 * Reference: step 0.05 (a tenth of the default), no early termination,
 * jitter on (at that step its noise is far below the differences measured).
 *  termination: PSNR (RGB, 8-bit) of renders at the default step 0.5 with
 *    termination 0.90 .. 1.0 against the reference, the samples composited
 *    and the seconds (one frame each, the views and values interleaved);
 *  jitter: PSNR of renders with jitter off and on against the reference at
 *    steps 0.5 (default), 0.75, 1 and 2.
 * Presets ct-bone, ct-skin, ct-bone-skin on both CT volumes and mri-brain on
 * the MRI, views 30,20  200,-40  90,0  (azimuth, elevation).
 * Usage: build/eval-quality termination|jitter [DATA_DIR] [SIZE]
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>

#include "bench_common.h"
#include "dctvol_render.h"
#include "tool.h"

#define MAXIMG 1024
#define NVIEWS 3

static dctvol_renderer ren;
static uint16_t acc[MAXIMG * MAXIMG * 4];
static uint32_t g_size = 512;

typedef struct shot {
    float step, term;
    unsigned jitter;
    double seconds;
    uint64_t samples;
} shot;

static int render(const bvol *v, const char *preset, float az, float el, shot *s, uint8_t *img)
{
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_info info;
    dctvol_tile tile;
    dctvol_mem_reader m;
    dctvol_raw_volume rv;
    dctvol_render_opts o;
    dctvol_render_stats st;
    const char *text = tool_tf_preset(preset);
    char err[200];
    double t0;
    int r;
    memset(&o, 0, sizeof o);
    o.path = DCTVOL_PATH_FLOAT;
    o.termination = s->term;
    o.jitter = s->jitter;
    memset(&rv, 0, sizeof rv);
    dctvol_source_memory(&rv.src, &m, v->data, v->bytes); /* little-endian host assumed here */
    memcpy(rv.dims, v->dims, sizeof rv.dims);
    rv.type = v->type;
    rv.bits = v->bits;
    memcpy(rv.spacing, v->spacing, sizeof rv.spacing);
    r = dctvol_raw_info(&rv, &info);
    if (r)
        return r;
    if (!text || tool_tf_parse_range(text, strlen(text), info.vmin, info.vmax, &tf, err, sizeof err))
        return DCTVOL_E_TF;
    memset(&cam, 0, sizeof cam);
    cam.azimuth = az;
    cam.elevation = el;
    cam.width = cam.height = g_size;
    cam.step = s->step;
    t0 = now_s();
    r = dctvol_render_init(&ren, &info, &cam, &tf, &o);
    memset(&tile, 0, sizeof tile);
    tile.width = tile.height = g_size;
    tile.rgba = acc;
    if (!r)
        r = dctvol_tile_clear(&tile);
    if (!r)
        r = dctvol_render_raw(&ren, &rv, &tile);
    if (!r)
        r = dctvol_render_finish(&ren, &tile, img, (size_t)g_size * 4);
    s->seconds = now_s() - t0;
    if (!r)
        r = dctvol_render_get_stats(&ren, &st);
    s->samples = r ? 0 : st.samples;
    return r;
}

static double psnr(const uint8_t *a, const uint8_t *b)
{
    double mse = 0;
    size_t i, n = (size_t)g_size * g_size * 4;
    for (i = 0; i < n; i++)
        if (i % 4 != 3)
            mse += (double)(a[i] - b[i]) * (a[i] - b[i]);
    mse /= (double)g_size * g_size * 3;
    return mse > 0 ? 10 * log10(255.0 * 255.0 / mse) : 99.0;
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "";
    const char *dir = argc > 2 ? argv[2] : "../shared/data";
    static const struct {
        const char *file, *name;
        uint32_t d[3];
        unsigned type, bits;
        float sp[3];
        const char *presets[3];
    } vols[] = {
        {"cthead8_256x256x99_u8.raw", "CT head", {256, 256, 99}, DCTVOL_U8, 8, {1, 1, 2},
         {"ct-bone", "ct-skin", "ct-bone-skin"}},
        {"pelvis_512x512x150_u16.raw", "pelvis", {512, 512, 150}, DCTVOL_U16, 12, {1, 1, 1},
         {"ct-bone", "ct-skin", "ct-bone-skin"}},
        {"mri_ch2_181x217x181_u8.raw", "MRI", {181, 217, 181}, DCTVOL_U8, 8, {1, 1, 1}, {"mri-brain", NULL, NULL}},
    };
    static const float views[NVIEWS][2] = {{30, 20}, {200, -40}, {90, 0}};
    static const float terms[] = {0.90f, 0.92f, 0.94f, 0.95f, 0.96f, 0.97f, 0.98f, 0.99f, 1.0f};
    enum { NT = sizeof terms / sizeof terms[0] };
    static uint8_t ref[MAXIMG * MAXIMG * 4], img[MAXIMG * MAXIMG * 4];
    const int term_mode = strcmp(mode, "termination") == 0;
    double t0 = now_s();
    unsigned v;
    if (!term_mode && strcmp(mode, "jitter") != 0) {
        fprintf(stderr, "usage: eval-quality termination|jitter [DATA_DIR] [SIZE]\n");
        return 2;
    }
    if (argc > 3) {
        g_size = (uint32_t)atoi(argv[3]);
        if (g_size < 16 || g_size > MAXIMG)
            g_size = 512;
    }
    printf("dctvol %s, %s against a reference at step 0.05 without early termination (jitter on),\n"
           "original volumes (raw), float path, %ux%u, views 30,20  200,-40  90,0\n\n",
           DCTVOL_VERSION_STRING, term_mode ? "early ray termination" : "jitter", g_size, g_size);
    if (term_mode) {
        unsigned i;
        printf("PSNR in dB (mean over the views; min in brackets) and samples relative to termination 0.95, step 0.5, "
               "jitter on\n\n| volume | preset |");
        for (i = 0; i < NT; i++)
            printf(" %.2f |", (double)terms[i]);
        printf("\n|---|---|");
        for (i = 0; i < NT; i++)
            printf("---|");
        printf("\n");
    } else {
        printf("PSNR in dB (mean over the views; min in brackets), jitter off / on\n\n"
               "| volume | preset | step 0.5 | step 0.75 | step 1 | step 2 |\n|---|---|---|---|---|---|\n");
    }
    for (v = 0; v < 3; v++) {
        bvol bv;
        unsigned p;
        if (bvol_load(&bv, dir, vols[v].file, vols[v].d[0], vols[v].d[1], vols[v].d[2], vols[v].type, vols[v].bits,
                      vols[v].sp[0], vols[v].sp[1], vols[v].sp[2]))
            return 1;
        for (p = 0; p < 3 && vols[v].presets[p]; p++) {
            double sum[NT], mn[NT], sec[NT];
            uint64_t ns[NT];
            static const float jsteps[4] = {0.5f, 0.75f, 1.0f, 2.0f};
            unsigned w, i, n = term_mode ? NT : 8;
            for (i = 0; i < NT; i++) {
                sum[i] = sec[i] = 0;
                mn[i] = 1e9;
                ns[i] = 0;
            }
            for (w = 0; w < NVIEWS; w++) {
                shot s = {0.05f, 1.0f, DCTVOL_JITTER_ON, 0, 0};
                if (render(&bv, vols[v].presets[p], views[w][0], views[w][1], &s, ref)) {
                    fprintf(stderr, "reference render failed\n");
                    return 1;
                }
                for (i = 0; i < n; i++) {
                    double q;
                    if (term_mode) {
                        s.step = 0.5f;
                        s.term = terms[i];
                        s.jitter = DCTVOL_JITTER_ON;
                    } else {
                        s.step = jsteps[i / 2];
                        s.term = 0;
                        s.jitter = i % 2 ? DCTVOL_JITTER_ON : DCTVOL_JITTER_OFF;
                    }
                    if (render(&bv, vols[v].presets[p], views[w][0], views[w][1], &s, img))
                        return 1;
                    q = psnr(ref, img);
                    sum[i] += q;
                    mn[i] = q < mn[i] ? q : mn[i];
                    sec[i] += s.seconds;
                    ns[i] += s.samples;
                }
            }
            printf("| %s | %s |", vols[v].name, vols[v].presets[p]);
            for (i = 0; i < n; i++) {
                if (term_mode)
                    printf(" %.2f (%.2f), %.3f |", sum[i] / NVIEWS, mn[i], (double)ns[i] / (double)ns[3]);
                else if (i % 2 == 0)
                    printf(" %.2f (%.2f) /", sum[i] / NVIEWS, mn[i]);
                else
                    printf(" %.2f (%.2f) |", sum[i] / NVIEWS, mn[i]);
            }
            printf("\n");
            if (term_mode) {
                printf("| | seconds |");
                for (i = 0; i < n; i++)
                    printf(" %.3f |", sec[i] / NVIEWS);
                printf("\n");
            }
            fflush(stdout);
        }
        free(bv.data);
    }
    fprintf(stderr, "eval-quality %s: %.0f s\n", mode, now_s() - t0);
    return 0;
}
