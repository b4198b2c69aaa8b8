/*
 * test_thread_render.c - the parallel decoder and renderer (dctvol_pool_*,
 * lib/thread_render.c) against the one-thread library, which is the
 * independent path here: for 1, 2, 3, 4 and 7 workers,
 *  - frames: the accumulation buffer must equal dctvol_render's bit for bit
 *    on both paths (shaded with gradient weighting, unshaded, the DC
 *    approximation, MIP, early termination, a tile that is not the whole
 *    image), with and without a shared cache, and dctvol_render_raw's for a
 *    raw volume; composite sample counts equal;
 *  - decoding: every macro-block given to put exactly once, equal to
 *    dctvol_decode_mb's voxels;
 *  - errors: a corrupt macro-block fails every frame and decode with its
 *    code and number, without a hang; an error of put is returned;
 *  - arguments: bad pools and tiles are refused.
 * Runs under ThreadSanitizer in `make tsan`.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "dctvol_thread.h"
#include "util.h"

#define W 96u
#define H 80u
#define NPX (W * H)

static dctvol_renderer g_r;
static dctvol_decoder g_dec;
static uint16_t g_a[NPX * 4], g_b[NPX * 4];
static const unsigned nthreads[] = {1, 2, 3, 4, 7};
static unsigned n_nthreads = sizeof nthreads / sizeof nthreads[0];

/* DCTVOL_TEST_QUICK=1 (cross builds under qemu-user, mk/cross.mk): 1, 2
 * and 3 workers and one voxel type; the pictures are still checked. */
static int quick(void)
{
    const char *e = getenv("DCTVOL_TEST_QUICK");
    return e && e[0] == '1';
}

typedef struct fixture {
    tvol t;
    uint8_t *file;
    size_t size;
    dctvol_mem_reader mem;
    dctvol_source src;
    dctvol_info info;
} fixture;

static void fixture_make(fixture *f, enum vol_kind kind, uint32_t X, uint32_t Y, uint32_t Z, unsigned type,
                         unsigned bits)
{
    memset(f, 0, sizeof *f);
    tvol_make(&f->t, kind, X, Y, Z, type, bits, 0);
    assert_int_equal(t_encode(&f->t, 1.0, &f->file, &f->size, NULL), 0);
    dctvol_source_memory(&f->src, &f->mem, f->file, f->size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &f->src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, &f->info), 0);
}

static void fixture_free(fixture *f)
{
    tvol_free(&f->t);
    free(f->file);
}

enum tf_kind { TF_SHADED_GW, TF_PLAIN, TF_OPAQUE, TF_MIP };

static void make_tf(dctvol_transfer *tf, const dctvol_info *in, enum tf_kind k)
{
    const float lo = (float)in->vmin, span = (float)(in->vmax - in->vmin);
    memset(tf, 0, sizeof *tf);
    tf->mode = k == TF_MIP ? DCTVOL_MODE_MIP : DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 2;
    tf->alpha[0].value = lo + (k == TF_OPAQUE ? 0.05f : 0.4f) * span;
    tf->alpha[1].value = lo + (k == TF_OPAQUE ? 0.15f : 0.9f) * span;
    tf->alpha[1].alpha = k == TF_OPAQUE ? 1.0f : 0.5f;
    tf->ncolor = 2;
    tf->color[0].value = lo;
    tf->color[0].rgb[0] = 1;
    tf->color[0].rgb[2] = 0.5f;
    tf->color[1].value = lo + span;
    tf->color[1].rgb[0] = tf->color[1].rgb[1] = tf->color[1].rgb[2] = 1;
    if (k == TF_SHADED_GW) {
        tf->gradient_weight = 1;
        tf->shading = 1;
        tf->ambient = 0.25f;
        tf->diffuse = 0.75f;
        tf->specular = 0.3f;
        tf->shininess = 12;
    }
}

static void make_cam(dctvol_camera *c, float az, float el, float zoom)
{
    memset(c, 0, sizeof *c);
    c->azimuth = az;
    c->elevation = el;
    c->width = W;
    c->height = H;
    c->zoom = zoom;
}

static void set_tile(dctvol_tile *t, uint16_t *buf, uint32_t x0, uint32_t y0, uint32_t w, uint32_t h)
{
    memset(t, 0, sizeof *t);
    t->x0 = x0;
    t->y0 = y0;
    t->width = w;
    t->height = h;
    t->stride = W;
    t->rgba = buf;
    memset(buf, 0, NPX * 4 * sizeof *buf);
}

/* One thread, the library's own loop. */
static void ref_frame(const fixture *f, const dctvol_raw_volume *raw, const dctvol_camera *cam,
                      const dctvol_transfer *tf, const dctvol_render_opts *o, dctvol_tile *t, dctvol_render_stats *st)
{
    if (raw) {
        dctvol_info ri;
        assert_int_equal(dctvol_raw_info(raw, &ri), 0);
        assert_int_equal(dctvol_render_init(&g_r, &ri, cam, tf, o), 0);
        assert_int_equal(dctvol_render_raw(&g_r, raw, t), 0);
    } else {
        assert_int_equal(dctvol_render_init(&g_r, &f->info, cam, tf, o), 0);
        assert_int_equal(dctvol_render(&g_r, &g_dec, t), 0);
    }
    assert_int_equal(dctvol_render_get_stats(&g_r, st), 0);
}

static int g_jitter, g_two_sided; /* options of the next compare_frames */

static void compare_frames(const fixture *f, const dctvol_raw_volume *raw, enum tf_kind k, unsigned path,
                           const dctvol_camera *cam, int dc, float term, int sub)
{
    dctvol_transfer tf;
    dctvol_render_opts o;
    dctvol_render_stats sa, sb;
    dctvol_tile ta, tb;
    unsigned ti;
    uint32_t x0 = sub ? 13 : 0, y0 = sub ? 9 : 0, w = sub ? 61 : W, h = sub ? 50 : H;
    make_tf(&tf, &f->info, k);
    tf.two_sided = g_two_sided;
    memset(&o, 0, sizeof o);
    o.path = path;
    o.termination = term;
    o.jitter = g_jitter ? DCTVOL_JITTER_ON : DCTVOL_JITTER_DEFAULT;
    if (dc) {
        o.dc_approx = 1;
        o.dc_n = 5;
        o.dc_sd = 4.0f;
    }
    set_tile(&ta, g_a, x0, y0, w, h);
    ref_frame(f, raw, cam, &tf, &o, &ta, &sa);
    for (ti = 0; ti < n_nthreads; ti++) {
        dctvol_pool *p;
        unsigned c;
        assert_int_equal(dctvol_pool_new(&p, raw ? NULL : &f->src, raw, nthreads[ti], NULL), 0);
        assert_true(dctvol_pool_threads(p) >= 1);
        for (c = 0; c < (raw ? 1u : 2u); c++) {
            dctvol_mb_cache cache;
            void *mem = NULL;
            unsigned rep;
            if (c) {
                size_t bytes = (size_t)dctvol_cache_bytes(&f->info);
                mem = malloc(bytes);
                assert_int_equal(dctvol_cache_init(&cache, mem, bytes), 0);
            }
            for (rep = 0; rep < (c ? 2u : 1u); rep++) {
                set_tile(&tb, g_b, x0, y0, w, h);
                if (c)
                    assert_int_equal(dctvol_cache_frame(&cache), 0);
                assert_int_equal(dctvol_pool_render(p, NULL, cam, &tf, &o, c ? &cache : NULL, &tb, &sb), 0);
                assert_memory_equal(g_a, g_b, sizeof g_a);
                if (k != TF_MIP)
                    assert_int_equal(sa.samples, sb.samples);
                assert_int_equal(sb.mb_total, sa.mb_total);
                if (rep == 1)
                    assert_true(sb.mb_cached > 0 || sb.mb_rendered == 0);
            }
            free(mem);
        }
        dctvol_pool_free(p);
    }
}

static void test_frames(void **state)
{
    fixture f;
    dctvol_camera cam;
    static const unsigned types[][2] = {{DCTVOL_U16, 12}, {DCTVOL_U8, 8}, {DCTVOL_I16, 16}};
    unsigned t, path, k;
    (void)state;
    for (t = 0; t < (quick() ? 1u : 3u); t++) {
        fixture_make(&f, VOL_PHANTOM, 75, 64, 52, types[t][0], types[t][1]);
        for (path = 0; path < 2; path++)
            for (k = TF_SHADED_GW; k <= TF_MIP; k++) {
                make_cam(&cam, 35.0f + 40.0f * (float)k, 15.0f + 10.0f * (float)path, 1.3f);
                compare_frames(&f, NULL, (enum tf_kind)k, path, &cam, 0, 0, 0);
            }
        make_cam(&cam, 200, -30, 2.5f); /* zoomed in: macro-blocks span many screen tiles */
        compare_frames(&f, NULL, TF_SHADED_GW, DCTVOL_PATH_FIXED, &cam, 1, 0, 1);
        compare_frames(&f, NULL, TF_OPAQUE, DCTVOL_PATH_FLOAT, &cam, 0, 0.8f, 1);
        /* jittered ray starts, two-sided lighting */
        g_jitter = g_two_sided = 1;
        compare_frames(&f, NULL, TF_SHADED_GW, DCTVOL_PATH_FIXED, &cam, 0, 0, 1);
        compare_frames(&f, NULL, TF_SHADED_GW, DCTVOL_PATH_FLOAT, &cam, 0, 0, 0);
        g_jitter = g_two_sided = 0;
        make_cam(&cam, 0, 90, 0.7f);
        compare_frames(&f, NULL, TF_OPAQUE, DCTVOL_PATH_FIXED, &cam, 0, 0.99f, 0);
        compare_frames(&f, NULL, TF_PLAIN, DCTVOL_PATH_FLOAT, &cam, 0, 1.0f, 0);
        fixture_free(&f);
    }
}

/* A format 2 file: the pool (each worker its own dctvol_decoded) gives the
 * buffer of dctvol_render_decoded on one thread, for every thread count. */
static void test_format2(void **state)
{
    static const enum tf_kind kinds[] = {TF_SHADED_GW, TF_PLAIN, TF_MIP};
    static uint64_t slots[(12 * DCTVOL_DECODED_SLOT + 16) / 8];
    uint8_t *m16 = (uint8_t *)slots + (16 - (uintptr_t)slots % 16) % 16;
    dctvol_decoded d;
    dctvol_raw_volume dv;
    dctvol_info ri;
    tvol t;
    uint8_t *file;
    size_t size;
    dctvol_mem_reader m;
    dctvol_source src;
    dctvol_camera cam;
    unsigned k, ti;
    (void)state;
    tvol_make(&t, VOL_PHANTOM, 70, 45, 66, DCTVOL_U16, 12, 0);
    t.major = 2;
    assert_int_equal(t_encode(&t, 1.0, &file, &size, NULL), 0);
    dctvol_source_memory(&src, &m, file, size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &src, NULL), 0);
    assert_int_equal(dctvol_decoded_init(&d, &g_dec, NULL, m16, 12 * DCTVOL_DECODED_SLOT), 0);
    assert_int_equal(dctvol_decoded_raw(&d, &dv), 0);
    assert_int_equal(dctvol_raw_info(&dv, &ri), 0);
    make_cam(&cam, 35, 20, 1.1f);
    for (k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        dctvol_transfer tf;
        dctvol_render_stats sa, sb;
        dctvol_tile ta, tb;
        make_tf(&tf, &ri, kinds[k]);
        set_tile(&ta, g_a, 0, 0, W, H);
        assert_int_equal(dctvol_render_init(&g_r, &ri, &cam, &tf, NULL), 0);
        assert_int_equal(dctvol_render_decoded(&g_r, &d, &ta), 0);
        assert_int_equal(dctvol_render_get_stats(&g_r, &sa), 0);
        for (ti = 0; ti < n_nthreads; ti++) {
            dctvol_pool *p;
            assert_int_equal(dctvol_pool_new(&p, &src, NULL, nthreads[ti], NULL), 0);
            set_tile(&tb, g_b, 0, 0, W, H);
            assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &tb, &sb), 0);
            assert_memory_equal(g_a, g_b, sizeof g_a);
            if (kinds[k] != TF_MIP)
                assert_int_equal(sa.samples, sb.samples);
            assert_int_equal(sb.mb_total, sa.mb_total);
            dctvol_pool_free(p);
        }
    }
    free(file);
    tvol_free(&t);
}

static void test_raw(void **state)
{
    fixture f;
    dctvol_camera cam;
    dctvol_raw_volume raw;
    dctvol_mem_reader m;
    uint16_t *vox;
    size_t n, i;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 70, 50, 40, DCTVOL_U16, 12);
    n = (size_t)70 * 50 * 40;
    vox = (uint16_t *)malloc(n * 2);
    for (i = 0; i < n; i++) {
        uint8_t *b = (uint8_t *)(vox + i); /* little-endian file */
        b[0] = (uint8_t)f.t.v[i];
        b[1] = (uint8_t)(f.t.v[i] >> 8);
    }
    memset(&raw, 0, sizeof raw);
    dctvol_source_memory(&raw.src, &m, vox, n * 2);
    raw.dims[0] = 70;
    raw.dims[1] = 50;
    raw.dims[2] = 40;
    raw.type = DCTVOL_U16;
    raw.bits = 12;
    make_cam(&cam, 60, 30, 1.2f);
    compare_frames(&f, &raw, TF_SHADED_GW, DCTVOL_PATH_FIXED, &cam, 0, 0, 0);
    compare_frames(&f, &raw, TF_MIP, DCTVOL_PATH_FLOAT, &cam, 0, 0, 1);
    free(vox);
    fixture_free(&f);
}

typedef struct dctx {
    const fixture *f;
    uint8_t *seen;
    int fail_at;
    int calls;
} dctx;

static int put_check(void *ctx, uint32_t mb, const dctvol_mb_info *mi, const void *voxels)
{
    dctx *d = (dctx *)ctx;
    uint16_t *ref = (uint16_t *)malloc(DCTVOL_MB_VOXELS * sizeof *ref);
    dctvol_decoder *dec = (dctvol_decoder *)malloc(sizeof *dec);
    dctvol_source src;
    dctvol_mem_reader m;
    uint32_t x, y, z;
    int bad = 0;
    if (d->fail_at >= 0 && (int)mb == d->fail_at) {
        free(dec);
        free(ref);
        return -7777;
    }
    dctvol_source_memory(&src, &m, d->f->file, d->f->size);
    if (!dec || !ref || dctvol_decoder_open(dec, &src, NULL) ||
        dctvol_decode_mb(dec, mb, ref, DCTVOL_MB_VOXELS * sizeof *ref))
        bad = 1;
    for (z = 0; !bad && z < mi->size[2]; z++)
        for (y = 0; y < mi->size[1]; y++)
            for (x = 0; x < mi->size[0]; x++)
                if (t_mb_voxel(voxels, d->f->info.type, x, y, z) != t_mb_voxel(ref, d->f->info.type, x, y, z))
                    bad = 1;
    free(dec);
    free(ref);
    if (bad)
        return -9999;
    d->seen[mb]++; /* each macro-block by one worker: distinct bytes */
    return 0;
}

static void test_decode(void **state)
{
    fixture f;
    unsigned ti;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 100, 61, 70, DCTVOL_U8, 8);
    for (ti = 0; ti < n_nthreads; ti++) {
        dctvol_pool *p;
        dctx d;
        uint32_t mb;
        memset(&d, 0, sizeof d);
        d.f = &f;
        d.fail_at = -1;
        d.seen = (uint8_t *)calloc(f.info.mb_total, 1);
        assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, nthreads[ti], NULL), 0);
        assert_int_equal(dctvol_pool_decode(p, 0, f.info.mb_total, put_check, &d), 0);
        for (mb = 0; mb < f.info.mb_total; mb++)
            assert_int_equal(d.seen[mb], 1);
        /* a part, and nothing */
        memset(d.seen, 0, f.info.mb_total);
        assert_int_equal(dctvol_pool_decode(p, 3, 5, put_check, &d), 0);
        for (mb = 0; mb < f.info.mb_total; mb++)
            assert_int_equal(d.seen[mb], mb >= 3 && mb < 8);
        assert_int_equal(dctvol_pool_decode(p, f.info.mb_total, 0, put_check, &d), 0);
        assert_int_equal(dctvol_pool_decode(p, 1, f.info.mb_total, put_check, &d), DCTVOL_E_ARG);
        /* put fails */
        d.fail_at = 4;
        assert_int_equal(dctvol_pool_decode(p, 0, f.info.mb_total, put_check, &d), -7777);
        assert_int_equal(dctvol_pool_error_mb(p), 4);
        /* raw pools do not decode */
        assert_int_equal(dctvol_pool_set_idct(p, DCTVOL_IDCT_FAST), 0);
        assert_int_equal(dctvol_pool_set_idct(p, 9), DCTVOL_E_ARG);
        dctvol_pool_free(p);
        free(d.seen);
    }
    fixture_free(&f);
}

static int put_none(void *ctx, uint32_t mb, const dctvol_mb_info *mi, const void *voxels)
{
    (void)ctx;
    (void)mb;
    (void)mi;
    (void)voxels;
    return 0;
}

/* A macro-block with a corrupt AC segment: every decode and frame fails
 * with DCTVOL_E_CRC and its number, whatever the number of workers. */
static void test_errors(void **state)
{
    fixture f;
    dctvol_mb_info mi;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_tile t;
    uint32_t bad;
    unsigned ti, rep;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 90, 90, 60, DCTVOL_U16, 12);
    bad = f.info.mb_total / 2;
    assert_int_equal(dctvol_mb_info_get(&g_dec, bad, &mi), 0);
    assert_true(mi.ac_size > 4);
    f.file[mi.ac_offset + mi.ac_size / 2] ^= 0x5a;
    make_tf(&tf, &f.info, TF_PLAIN);
    make_cam(&cam, 10, 10, 1.0f);
    for (ti = 0; ti < n_nthreads; ti++) {
        dctvol_pool *p;
        assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, nthreads[ti], NULL), 0);
        for (rep = 0; rep < 3; rep++) {
            set_tile(&t, g_b, 0, 0, W, H);
            assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &t, NULL), DCTVOL_E_CRC);
            assert_int_equal(dctvol_pool_error_mb(p), bad);
            assert_int_equal(dctvol_pool_decode(p, 0, f.info.mb_total, put_none, NULL), DCTVOL_E_CRC);
            assert_int_equal(dctvol_pool_error_mb(p), bad);
        }
        /* a tile outside the image, no tile, a bad camera */
        set_tile(&t, g_b, W, 0, 4, 4);
        assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &t, NULL), DCTVOL_E_ARG);
        assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, NULL, NULL), DCTVOL_E_ARG);
        cam.width = 0;
        set_tile(&t, g_b, 0, 0, W, H);
        assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &t, NULL), DCTVOL_E_ARG);
        cam.width = W;
        dctvol_pool_free(p);
    }
    {
        dctvol_pool *p = NULL;
        dctvol_raw_volume raw;
        memset(&raw, 0, sizeof raw);
        assert_int_equal(dctvol_pool_new(NULL, &f.src, NULL, 2, NULL), DCTVOL_E_ARG);
        assert_int_equal(dctvol_pool_new(&p, NULL, NULL, 2, NULL), DCTVOL_E_ARG);
        assert_int_equal(dctvol_pool_new(&p, &f.src, &raw, 2, NULL), DCTVOL_E_ARG);
        assert_int_equal(dctvol_pool_new(&p, NULL, &raw, 2, NULL), DCTVOL_E_ARG); /* no read callback */
        f.file[0] ^= 1;                                                             /* not a .dcv */
        assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, 2, NULL), DCTVOL_E_MAGIC);
        assert_null(p);
        assert_int_equal(dctvol_pool_threads(NULL), 0);
        assert_int_equal(dctvol_pool_error_mb(NULL), UINT32_MAX);
        dctvol_pool_free(NULL);
    }
    assert_true(dctvol_cpu_count() >= 1);
    fixture_free(&f);
}

/* Allocator hooks: the pool's memory comes from them, and a refusal is
 * DCTVOL_E_NOMEM, not a crash (the n-th call fails). */
typedef struct counting {
    unsigned calls, fail_at;
    long live;
} counting;

static void *c_alloc(void *ctx, size_t n)
{
    counting *c = (counting *)ctx;
    if (++c->calls == c->fail_at)
        return NULL;
    c->live++;
    return malloc(n);
}

static void c_free(void *ctx, void *p)
{
    counting *c = (counting *)ctx;
    if (p)
        c->live--;
    free(p);
}

static void test_allocator(void **state)
{
    fixture f;
    dctvol_allocator a;
    counting c;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_tile t;
    dctvol_pool *p;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 40, 40, 40, DCTVOL_U16, 12);
    make_tf(&tf, &f.info, TF_PLAIN);
    make_cam(&cam, 10, 10, 1.0f);
    a.ctx = &c;
    a.alloc = c_alloc;
    a.free = c_free;
    memset(&c, 0, sizeof c);
    c.fail_at = 1;
    assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, 3, &a), DCTVOL_E_NOMEM);
    assert_int_equal(c.live, 0);
    memset(&c, 0, sizeof c);
    c.fail_at = 2; /* the frame's screen-tile table */
    assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, 3, &a), 0);
    set_tile(&t, g_b, 0, 0, W, H);
    assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &t, NULL), DCTVOL_E_NOMEM);
    assert_int_equal(dctvol_pool_render(p, NULL, &cam, &tf, NULL, NULL, &t, NULL), 0);
    dctvol_pool_free(p);
    assert_int_equal(c.live, 0);
    a.free = NULL;
    assert_int_equal(dctvol_pool_new(&p, &f.src, NULL, 3, &a), DCTVOL_E_ARG);
    fixture_free(&f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frames),
        cmocka_unit_test(test_raw),
        cmocka_unit_test(test_format2),
        cmocka_unit_test(test_decode),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_allocator),
    };
    if (quick())
        n_nthreads = 3;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
