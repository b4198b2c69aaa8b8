/*
 * bench_render.c - `make bench-render`: the paper's Table VIII (render time
 * of the original raw volume vs the compressed one, warm and cold page
 * cache), render speed of the float and fixed paths, Table X (DC
 * approximation: time and % DC blocks), and the renderer's memory, on
 * ../shared/data. Single thread, medians of several runs.
 * Usage: build/bench-render [DATA_DIR] [--quick]
 */
#define _POSIX_C_SOURCE 200809L

#include <fcntl.h>
#include <math.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench_common.h"
#include "dctvol_render.h"
#include "dctvol_stdio.h"
#include "dctvol_thread.h"
#include "tool.h"

static dctvol_decoder dec;
static dctvol_renderer ren;

typedef struct job {
    const char *dcv;          /* compressed file, or NULL */
    const char *raw;          /* raw file, or NULL */
    uint32_t dims[3];
    unsigned type, bits;
    float spacing[3];
    const char *preset;
    uint32_t size;
    unsigned path;
    dctvol_render_opts opts;
} job;

static void evict(const char *path)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return;
    fdatasync(fd);
    posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    close(fd);
}

static int make_tf(const char *preset, const dctvol_info *in, dctvol_transfer *tf)
{
    const char *text = tool_tf_preset(preset);
    char err[200];
    if (!text || tool_tf_parse_range(text, strlen(text), in->vmin, in->vmax, tf, err, sizeof err)) {
        fprintf(stderr, "preset %s: %s\n", preset, text ? err : "unknown");
        return -1;
    }
    return 0;
}

/* One frame; returns seconds (or -1), the image in img (size*size*4) when given. */
static double render_once(const job *j, float az, float el, uint8_t *img, dctvol_render_stats *st)
{
    static uint16_t *acc;
    static size_t acc_n;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_info info;
    dctvol_tile tile;
    dctvol_source src;
    dctvol_raw_volume rv;
    dctvol_render_opts o = j->opts;
    double t0 = now_s(), t;
    void *map = NULL;
    size_t map_len = 0;
    dctvol_mem_reader mr;
    struct stat stt;
    int fd, r;
    size_t n = (size_t)j->size * j->size * 4;
    if (acc_n < n) {
        free(acc);
        acc = (uint16_t *)malloc(n * sizeof *acc);
        acc_n = n;
    }
    fd = open(j->dcv ? j->dcv : j->raw, O_RDONLY);
    if (fd < 0 || dctvol_source_fd(&src, &fd))
        return -1;
    if (j->dcv) {
        r = dctvol_decoder_open(&dec, &src, NULL);
        if (!r)
            r = dctvol_decoder_info(&dec, &info);
    } else {
        /* the original where it lies, mapped as dctvol-render does: a
         * macro-block's rows are copies, not a seek and a read each */
        memset(&rv, 0, sizeof rv);
        rv.src = src;
        if (fstat(fd, &stt) == 0 && stt.st_size > 0 &&
            (map = mmap(NULL, (size_t)stt.st_size, PROT_READ, MAP_PRIVATE, fd, 0)) != MAP_FAILED) {
            map_len = (size_t)stt.st_size;
            dctvol_source_memory(&rv.src, &mr, map, map_len);
        } else {
            map = NULL;
        }
        memcpy(rv.dims, j->dims, sizeof rv.dims);
        rv.type = j->type;
        rv.bits = j->bits;
        memcpy(rv.spacing, j->spacing, sizeof rv.spacing);
        r = dctvol_raw_info(&rv, &info);
    }
    memset(&cam, 0, sizeof cam);
    cam.azimuth = az;
    cam.elevation = el;
    cam.width = cam.height = j->size;
    if (!r)
        r = make_tf(j->preset, &info, &tf);
    o.path = j->path;
    if (!r)
        r = dctvol_render_init(&ren, &info, &cam, &tf, &o);
    memset(&tile, 0, sizeof tile);
    tile.width = tile.height = j->size;
    tile.rgba = acc;
    if (!r)
        r = dctvol_tile_clear(&tile);
    if (!r)
        r = j->dcv ? dctvol_render(&ren, &dec, &tile) : dctvol_render_raw(&ren, &rv, &tile);
    if (!r && img)
        r = dctvol_render_finish(&ren, &tile, img, (size_t)j->size * 4);
    t = now_s() - t0;
    if (!r && st)
        dctvol_render_get_stats(&ren, st);
    if (map)
        munmap(map, map_len);
    close(fd);
    if (r) {
        fprintf(stderr, "render %s: %s\n", j->dcv ? j->dcv : j->raw, dctvol_strerror(r));
        return -1;
    }
    return t;
}

static double timed(const job *j, int cold, int runs)
{
    double t[9];
    int k;
    if (!cold)
        render_once(j, 30, 20, NULL, NULL); /* warm the page cache */
    for (k = 0; k < runs; k++) {
        if (cold) {
            if (j->dcv)
                evict(j->dcv);
            if (j->raw)
                evict(j->raw);
        }
        t[k] = render_once(j, 30, 20, NULL, NULL);
    }
    return median(t, runs);
}

static int write_dcv(const bvol *v, const char *path, double s)
{
    uint8_t *file;
    size_t size;
    FILE *f;
    if (bvol_encode(v, s, &file, &size, NULL))
        return -1;
    f = fopen(path, "wb");
    if (!f || fwrite(file, 1, size, f) != size) {
        free(file);
        return -1;
    }
    fclose(f);
    free(file);
    return 0;
}

/* ---- threads and frame reuse (dctvol_thread.h, the cache) -------------------------- */

typedef struct pjob {
    dctvol_pool *pool;
    dctvol_info info;
    dctvol_mb_cache *cache;
    uint16_t *acc;
    uint32_t size;
    dctvol_transfer tf;
    dctvol_render_opts opts;
} pjob;

static int pjob_open(pjob *p, const char *dcv, int *fd, unsigned threads, const char *preset, unsigned path,
                     uint32_t size)
{
    dctvol_source src;
    memset(p, 0, sizeof *p);
    *fd = open(dcv, O_RDONLY);
    if (*fd < 0 || dctvol_source_fd(&src, fd) || dctvol_pool_new(&p->pool, &src, NULL, threads, NULL))
        return -1;
    if (dctvol_decoder_open(&dec, &src, NULL) || dctvol_decoder_info(&dec, &p->info) ||
        make_tf(preset, &p->info, &p->tf))
        return -1;
    p->opts.path = path;
    p->size = size;
    p->acc = (uint16_t *)malloc((size_t)size * size * 4 * sizeof *p->acc);
    return p->acc ? 0 : -1;
}

static void pjob_close(pjob *p, int fd)
{
    dctvol_pool_free(p->pool);
    free(p->acc);
    close(fd);
}

/* One frame at azimuth az on the pool; seconds. */
static double pframe(pjob *p, float az, dctvol_render_stats *st)
{
    dctvol_camera cam;
    dctvol_tile tile;
    double t0 = now_s();
    memset(&cam, 0, sizeof cam);
    cam.azimuth = az;
    cam.elevation = 20;
    cam.width = cam.height = p->size;
    memset(&tile, 0, sizeof tile);
    tile.width = tile.height = p->size;
    tile.rgba = p->acc;
    if (p->cache)
        dctvol_cache_frame(p->cache);
    if (dctvol_tile_clear(&tile) || dctvol_pool_render(p->pool, NULL, &cam, &p->tf, &p->opts, p->cache, &tile, st)) {
        fprintf(stderr, "pool render failed\n");
        return -1;
    }
    return now_s() - t0;
}

static double minimum(const double *v, int n)
{
    double m = v[0];
    int i;
    for (i = 1; i < n; i++)
        m = v[i] < m ? v[i] : m;
    return m;
}

/* 1 worker against 2, the same frame, runs interleaved (1 2 1 2 ...). */
static void bench_threads(const char *cthead, const char *pelvis, int runs)
{
    static const char *presets[] = {"ct-bone", "ct-bone-skin", "mip"};
    const char *files[2] = {cthead, pelvis};
    unsigned f, p, path;
    printf("\nThreads: seconds per frame at 512x512, view 30,20, warm page cache, no macro-block cache;\n"
           "dctvol_pool_render with 1 and 2 workers, runs interleaved (1 2 1 2 ...), %d each; speed-up =\n"
           "median of the per-pair ratios (%u processors online)\n\n", runs, dctvol_cpu_count());
    printf("| volume | preset | path | 1 thread min / median | 2 threads min / median | speed-up (median, min-max) |\n"
           "|---|---|---|---|---|---|\n");
    for (f = 0; f < 2; f++)
        for (p = 0; p < 3; p++)
            for (path = 0; path < 2; path++) {
                pjob a, b;
                int fa, fb, k;
                double t1[9], t2[9], q[9], qmin = 1e9, qmax = 0;
                if (pjob_open(&a, files[f], &fa, 1, presets[p], path, 512) ||
                    pjob_open(&b, files[f], &fb, 2, presets[p], path, 512)) {
                    fprintf(stderr, "bench_threads: cannot open %s\n", files[f]);
                    return;
                }
                pframe(&a, 30, NULL);
                pframe(&b, 30, NULL);
                for (k = 0; k < runs; k++) {
                    t1[k] = pframe(&a, 30, NULL);
                    t2[k] = pframe(&b, 30, NULL);
                    q[k] = t1[k] / t2[k];
                    qmin = q[k] < qmin ? q[k] : qmin;
                    qmax = q[k] > qmax ? q[k] : qmax;
                }
                printf("| %s | %s | %s | %.3f / %.3f |", f ? "pelvis" : "CT head", presets[p], path ? "fixed" : "float",
                       minimum(t1, runs), median(t1, runs));
                printf(" %.3f / %.3f | %.2f (%.2f-%.2f) |\n", minimum(t2, runs), median(t2, runs), median(q, runs), qmin,
                       qmax);
                fflush(stdout);
                pjob_close(&a, fa);
                pjob_close(&b, fb);
            }
}

/* A turntable: frame 0 decodes, later frames take their macro-blocks from
 * the cache. Per-frame seconds without and with the cache, 1 and 2 workers. */
static void bench_frames(const char *cthead, const char *pelvis, int quick)
{
    const char *files[2] = {cthead, pelvis};
    const int nf = quick ? 6 : 13;
    unsigned f, th;
    printf("\nFrame reuse: a turntable of %d frames at 512x512, 10 degrees of azimuth apart, elevation 20,\n"
           "ct-bone-skin, float path; seconds per frame: the first, and min / median of the others;\n"
           "cache = the whole file's decoded size (dctvol_cache_bytes)\n\n", nf);
    printf("| volume | threads | cache | first frame | later frames min / median | later mb_cached / mb_rendered |\n"
           "|---|---|---|---|---|---|\n");
    for (f = 0; f < 2; f++)
        for (th = 1; th <= 2; th++) {
            unsigned c;
            for (c = 0; c < 2; c++) {
                pjob a;
                int fd, k;
                double t[16], first;
                dctvol_render_stats st;
                dctvol_mb_cache cache;
                void *mem = NULL;
                uint64_t cached = 0, rendered = 0;
                if (pjob_open(&a, files[f], &fd, th, "ct-bone-skin", DCTVOL_PATH_FLOAT, 512))
                    return;
                if (c) {
                    size_t bytes = (size_t)dctvol_cache_bytes(&a.info);
                    mem = malloc(bytes);
                    if (!mem || dctvol_cache_init(&cache, mem, bytes))
                        return;
                    a.cache = &cache;
                }
                first = pframe(&a, 0, &st);
                for (k = 1; k < nf; k++) {
                    t[k - 1] = pframe(&a, 10.0f * (float)k, &st);
                    cached += st.mb_cached;
                    rendered += st.mb_rendered;
                }
                printf("| %s | %u | %s | %.3f | %.3f / %.3f | %llu / %llu |\n", f ? "pelvis" : "CT head", th,
                       c ? "yes" : "no", first, minimum(t, nf - 1), median(t, nf - 1), (unsigned long long)cached,
                       (unsigned long long)rendered);
                fflush(stdout);
                free(mem);
                pjob_close(&a, fd);
            }
        }
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 && argv[1][0] != '-' ? argv[1] : "../shared/data";
    int quick = argc > 2 && strcmp(argv[2], "--quick") == 0, runs = quick ? 3 : 5;
    static const struct {
        const char *file, *dcv;
        uint32_t d[3];
        unsigned type, bits;
        float sp[3];
    } vols[] = {
        {"cthead8_256x256x99_u8.raw", "build/bench-cthead8-s1.dcv", {256, 256, 99}, DCTVOL_U8, 8, {1, 1, 2}},
        {"pelvis_512x512x150_u16.raw", "build/bench-pelvis-s1.dcv", {512, 512, 150}, DCTVOL_U16, 12, {1, 1, 1}},
    };
    static const uint32_t sizes[] = {256, 512};
    char raw[2][1024];
    unsigned v, s;

    printf("dctvol %s render benchmark, single thread, preset ct-bone-skin, view 30,20\n\n", DCTVOL_VERSION_STRING);
    printf("state: sizeof(dctvol_renderer) = %zu bytes, sizeof(dctvol_decoder) = %zu bytes\n\n",
           sizeof(dctvol_renderer), sizeof(dctvol_decoder));
    for (v = 0; v < 2; v++) {
        bvol bv;
        snprintf(raw[v], sizeof raw[v], "%s/%s", dir, vols[v].file);
        if (bvol_load(&bv, dir, vols[v].file, vols[v].d[0], vols[v].d[1], vols[v].d[2], vols[v].type, vols[v].bits,
                      vols[v].sp[0], vols[v].sp[1], vols[v].sp[2]) ||
            write_dcv(&bv, vols[v].dcv, 1.0))
            return 1;
        free(bv.data);
    }

    printf("Table VIII: seconds per frame, original raw volume vs compressed (s = 1), float path,\n"
           "medians of %d runs; cold = the files' pages evicted (posix_fadvise DONTNEED) before each run\n\n",
           runs);
    printf("| volume | image | original warm | compressed warm | speed-up | original cold | compressed cold | speed-up |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    for (v = 0; v < 2; v++)
        for (s = 0; s < 2; s++) {
            job jo, jc;
            double ow, cw, oc, cc;
            memset(&jo, 0, sizeof jo);
            jo.raw = raw[v];
            memcpy(jo.dims, vols[v].d, sizeof jo.dims);
            jo.type = vols[v].type;
            jo.bits = vols[v].bits;
            memcpy(jo.spacing, vols[v].sp, sizeof jo.spacing);
            jo.preset = "ct-bone-skin";
            jo.size = sizes[s];
            jc = jo;
            jc.raw = NULL;
            jc.dcv = vols[v].dcv;
            ow = timed(&jo, 0, runs);
            cw = timed(&jc, 0, runs);
            oc = timed(&jo, 1, runs);
            cc = timed(&jc, 1, runs);
            printf("| %s | %ux%u | %.3f | %.3f | %.2f | %.3f | %.3f | %.2f |\n", vols[v].file, sizes[s], sizes[s], ow, cw,
                   ow / cw, oc, cc, oc / cc);
            fflush(stdout);
        }

    printf("\nPaths: seconds per frame at 512x512, pelvis s = 1, warm, view 30,20\n\n");
    printf("| preset | float | fixed | fixed / float | float, no skipping |\n|---|---|---|---|---|\n");
    {
        static const char *presets[] = {"ct-bone", "ct-skin", "ct-bone-skin", "mip"};
        unsigned p;
        for (p = 0; p < 4; p++) {
            job j;
            double tf_, tx, tn;
            memset(&j, 0, sizeof j);
            j.dcv = vols[1].dcv;
            j.preset = presets[p];
            j.size = 512;
            tf_ = timed(&j, 0, runs);
            j.path = DCTVOL_PATH_FIXED;
            tx = timed(&j, 0, runs);
            j.path = DCTVOL_PATH_FLOAT;
            j.opts.no_skip = 1;
            tn = timed(&j, 0, runs);
            printf("| %s | %.3f | %.3f | %.2f | %.3f |\n", presets[p], tf_, tx, tx / tf_, tn);
            fflush(stdout);
        }
    }

    printf("\nTable X: DC approximation, CT head s = 1 at 512x512, ct-bone-skin, float path\n\n");
    printf("| n | sd | seconds | %% DC blocks | blocks transformed | PSNR vs exact (dB) |\n|---|---|---|---|---|---|\n");
    {
        static const struct {
            int on;
            unsigned n;
            float sd;
        } dcs[] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 1e9f}, {1, 40, 4}, {1, 200, 12}, {1, 511, 1e9f}};
        size_t npx = (size_t)512 * 512 * 4;
        uint8_t *ref = (uint8_t *)malloc(npx), *img = (uint8_t *)malloc(npx);
        unsigned k;
        for (k = 0; k < sizeof dcs / sizeof dcs[0]; k++) {
            job j;
            dctvol_render_stats st;
            double t, mse = 0, total;
            size_t i;
            memset(&j, 0, sizeof j);
            j.dcv = vols[0].dcv;
            j.preset = "ct-bone-skin";
            j.size = 512;
            j.opts.dc_approx = dcs[k].on;
            j.opts.dc_n = dcs[k].n;
            j.opts.dc_sd = dcs[k].sd;
            t = timed(&j, 0, runs);
            render_once(&j, 30, 20, k == 0 ? ref : img, &st);
            if (k == 0)
                memcpy(img, ref, npx);
            for (i = 0; i < npx; i++)
                if (i % 4 != 3)
                    mse += (double)(img[i] - ref[i]) * (img[i] - ref[i]);
            mse /= (double)npx * 3 / 4;
            total = (double)(st.blocks_idct + st.blocks_dc + st.blocks_skipped);
            if (dcs[k].on)
                printf("| %u | %g | %.3f | %.1f | %llu | %.2f |\n", dcs[k].n, dcs[k].sd, t,
                       total > 0 ? 100.0 * st.blocks_dc / total : 0, (unsigned long long)st.blocks_idct,
                       mse > 0 ? 10 * log10(255.0 * 255.0 / mse) : INFINITY);
            else
                printf("| - | - | %.3f | 0 | %llu | exact |\n", t, (unsigned long long)st.blocks_idct);
            fflush(stdout);
        }
        free(ref);
        free(img);
    }
    bench_threads(vols[0].dcv, vols[1].dcv, runs);
    bench_frames(vols[0].dcv, vols[1].dcv, quick);
    return 0;
}
