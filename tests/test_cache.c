/*
 * test_cache.c - frame reuse (lib/cache.c, dctvol_render_cached): a cache of
 * decoded macro-blocks must not change a single pixel, and must save the
 * decoding it promises.
 *  - Against the renderer without a cache (the independent path: every
 *    macro-block decoded again): a turntable of views, both paths, shaded
 *    with gradient weighting (the two-pass plan), unshaded (single-pass
 *    skipping), MIP, the DC approximation, the fast IDCT; identical
 *    accumulation buffers frame after frame.
 *  - Warm frames: every macro-block rendered comes from the cache, no block
 *    is inverse transformed and nothing is read.
 *  - A transfer function that needs blocks an earlier one filled with their
 *    mean decodes those macro-blocks again (and the picture is right).
 *  - Budgets below the working set: a stable part is kept (the frame's own
 *    entries are not replaced), the pictures are still identical; budget 0
 *    and tiny budgets cache nothing and break nothing.
 *  - Another file through the same cache empties it first.
 *  - The tables (hash with backward-shift removal, LRU, chunk free list)
 *    against a brute-force model under random reserve/publish/find.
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
#include "render_internal.h"
#include "util.h"

#define W 72u
#define H 56u
#define NPX (W * H)

static dctvol_renderer g_r;
static dctvol_decoder g_dec;
static uint16_t g_a[NPX * 4], g_b[NPX * 4];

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

enum tf_kind { TF_SHADED_GW, TF_PLAIN, TF_LOW, TF_MIP };

/* Transfer functions over the value range: opacity from frac of it. */
static void make_tf(dctvol_transfer *tf, const dctvol_info *in, enum tf_kind k)
{
    const float lo = (float)in->vmin, span = (float)(in->vmax - in->vmin);
    memset(tf, 0, sizeof *tf);
    tf->mode = k == TF_MIP ? DCTVOL_MODE_MIP : DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 2;
    tf->alpha[0].value = lo + (k == TF_LOW ? 0.05f : 0.45f) * span;
    tf->alpha[1].value = lo + (k == TF_LOW ? 0.3f : 0.9f) * span;
    tf->alpha[1].alpha = 0.6f;
    tf->ncolor = 2;
    tf->color[0].value = lo;
    tf->color[0].rgb[0] = 0.9f;
    tf->color[0].rgb[1] = 0.4f;
    tf->color[1].value = lo + span;
    tf->color[1].rgb[0] = tf->color[1].rgb[1] = tf->color[1].rgb[2] = 1;
    if (k == TF_SHADED_GW) {
        tf->gradient_weight = 1;
        tf->shading = 1;
        tf->ambient = 0.3f;
        tf->diffuse = 0.7f;
        tf->specular = 0.2f;
        tf->shininess = 16;
    }
}

static void make_cam(dctvol_camera *c, float az, float el)
{
    memset(c, 0, sizeof *c);
    c->azimuth = az;
    c->elevation = el;
    c->width = W;
    c->height = H;
    c->zoom = 1.2f;
}

/* One frame into buf, through c (NULL: none). */
static void frame(const fixture *f, const dctvol_camera *cam, const dctvol_transfer *tf,
                  const dctvol_render_opts *o, dctvol_mb_cache *c, uint16_t *buf, dctvol_render_stats *st)
{
    dctvol_tile tile;
    memset(&tile, 0, sizeof tile);
    tile.width = W;
    tile.height = H;
    tile.rgba = buf;
    assert_int_equal(dctvol_render_init(&g_r, &f->info, cam, tf, o), 0);
    assert_int_equal(dctvol_tile_clear(&tile), 0);
    if (c)
        assert_int_equal(dctvol_cache_frame(c), 0);
    assert_int_equal(dctvol_render_cached(&g_r, &g_dec, c, &tile), 0);
    assert_int_equal(dctvol_render_get_stats(&g_r, st), 0);
}

static void *cache_mem(const fixture *f, dctvol_mb_cache *c, size_t *bytes)
{
    uint64_t need = dctvol_cache_bytes(&f->info);
    void *mem;
    assert_true(need > 0);
    if (*bytes == 0 || *bytes > need)
        *bytes = (size_t)need;
    mem = malloc(*bytes + 7);
    assert_non_null(mem);
    /* an odd start: init aligns it */
    assert_int_equal(dctvol_cache_init(c, (uint8_t *)mem + 3, *bytes), 0);
    return mem;
}

/* A turntable through a cache of `bytes` (0: the whole file) against the
 * renderer without one; warm frames must decode nothing when it holds the
 * whole file. */
static void turntable(const fixture *f, enum tf_kind k, unsigned path, int dc, size_t bytes, int expect_full)
{
    dctvol_mb_cache c;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts o;
    dctvol_render_stats sa, sb;
    size_t b = bytes;
    void *mem = cache_mem(f, &c, &b);
    unsigned fno;
    memset(&o, 0, sizeof o);
    o.path = path;
    if (dc) {
        o.dc_approx = 1;
        o.dc_n = 4;
        o.dc_sd = 3.0f;
    }
    make_tf(&tf, &f->info, k);
    o.jitter = dc ? DCTVOL_JITTER_ON : DCTVOL_JITTER_DEFAULT; /* jittered starts too */
    tf.two_sided = dc;
    for (fno = 0; fno < 6; fno++) {
        make_cam(&cam, 30.0f + 25.0f * (float)fno, 20.0f - 7.0f * (float)fno);
        frame(f, &cam, &tf, &o, NULL, g_a, &sa);
        frame(f, &cam, &tf, &o, &c, g_b, &sb);
        assert_memory_equal(g_a, g_b, sizeof g_a);
        assert_int_equal(sa.samples, sb.samples);
        assert_true(sb.mb_cached <= sb.mb_rendered);
        if (expect_full && fno > 0) {
            /* everything the view needs was decoded by an earlier view of
             * a turntable about the same centre? not necessarily: count only
             * what was seen before as cached */
            assert_true(sb.blocks_idct <= sa.blocks_idct);
        }
        if (fno == 0) {
            assert_int_equal(sb.mb_cached, 0);
        }
    }
    /* the same view again: all from the cache when it holds the file */
    frame(f, &cam, &tf, &o, &c, g_b, &sb);
    frame(f, &cam, &tf, &o, NULL, g_a, &sa);
    assert_memory_equal(g_a, g_b, sizeof g_a);
    if (expect_full) {
        assert_int_equal(sb.mb_cached, sb.mb_rendered);
        assert_int_equal(sb.blocks_idct, 0);
        assert_int_equal(sb.bytes_read, 0);
        assert_true(sa.bytes_read > 0);
    }
    free(mem);
}

/* DCTVOL_TEST_QUICK=1 (cross builds under qemu-user): one voxel type. */
static int quick(void)
{
    const char *e = getenv("DCTVOL_TEST_QUICK");
    return e && e[0] == '1';
}

static void test_turntables(void **state)
{
    fixture f;
    static const unsigned types[][2] = {{DCTVOL_U16, 12}, {DCTVOL_U8, 8}, {DCTVOL_I16, 16}};
    unsigned t, path, k;
    (void)state;
    for (t = 0; t < (quick() ? 1u : 3u); t++) {
        fixture_make(&f, VOL_PHANTOM, 70, 61, 45, types[t][0], types[t][1]);
        for (path = 0; path < 2; path++)
            for (k = TF_SHADED_GW; k <= TF_MIP; k++)
                turntable(&f, (enum tf_kind)k, path, 0, 0, 1);
        turntable(&f, TF_PLAIN, DCTVOL_PATH_FIXED, 1, 0, 1);
        turntable(&f, TF_SHADED_GW, DCTVOL_PATH_FLOAT, 1, 0, 1);
        fixture_free(&f);
    }
}

/*
 * MIP culls a macro-block when every ray of it already shows what its
 * index maximum would: that depends on the view. A bright half in front
 * of a dim one, then behind it: the dim macro-blocks skipped by one frame
 * (the cache keeps their index entries only) are read by a later one, which
 * must decode them rather than take voxels the entry does not hold.
 */
static void test_mip_covered(void **state)
{
    fixture f;
    dctvol_mb_cache c;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts o;
    dctvol_render_stats sa, sb;
    size_t b = 0;
    void *mem;
    uint32_t x, y, z, culled = 0, cached = 0;
    unsigned fno;
    (void)state;
    memset(&f, 0, sizeof f);
    tvol_make(&f.t, VOL_PHANTOM, 96, 40, 40, DCTVOL_U8, 8, 0);
    for (z = 0; z < 40; z++)
        for (y = 0; y < 40; y++)
            for (x = 0; x < 96; x++)
                f.t.v[((size_t)z * 40 + y) * 96 + x] = x < 40 ? 250 : 40 + (x + y + z) % 7;
    assert_int_equal(t_encode(&f.t, 1.0, &f.file, &f.size, NULL), 0);
    dctvol_source_memory(&f.src, &f.mem, f.file, f.size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &f.src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, &f.info), 0);
    mem = cache_mem(&f, &c, &b);
    make_tf(&tf, &f.info, TF_MIP);
    memset(&o, 0, sizeof o);
    for (fno = 0; fno < 8; fno++) {
        make_cam(&cam, 45.0f * (float)fno, 10.0f);
        frame(&f, &cam, &tf, &o, NULL, g_a, &sa);
        frame(&f, &cam, &tf, &o, &c, g_b, &sb);
        assert_memory_equal(g_a, g_b, sizeof g_a);
        culled += sb.mb_culled;
        if (fno > 0)
            cached += sb.mb_cached;
    }
    print_message("mip covered: %u macro-blocks culled, %u from the cache over 8 frames\n", culled, cached);
    assert_true(culled > 0); /* the case happened */
    assert_true(cached > 0);
    free(mem);
    fixture_free(&f);
}

static void test_fast_idct(void **state)
{
    fixture f;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 50, 40, 33, DCTVOL_U16, 12);
    assert_int_equal(dctvol_decoder_set_idct(&g_dec, DCTVOL_IDCT_FAST), 0);
    turntable(&f, TF_SHADED_GW, DCTVOL_PATH_FIXED, 0, 0, 1);
    turntable(&f, TF_MIP, DCTVOL_PATH_FLOAT, 0, 0, 1);
    fixture_free(&f);
}

/* A transfer function that needs more blocks than the first one decoded. */
static void test_tf_change(void **state)
{
    fixture f;
    dctvol_mb_cache c;
    dctvol_camera cam;
    dctvol_transfer hi, lo;
    dctvol_render_stats s1, s2, s3, ref;
    size_t b = 0;
    void *mem;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 64, 64, 64, DCTVOL_U16, 12);
    mem = cache_mem(&f, &c, &b);
    make_cam(&cam, 40, 25);
    make_tf(&hi, &f.info, TF_PLAIN); /* skips blocks below 45 % */
    make_tf(&lo, &f.info, TF_LOW);
    frame(&f, &cam, &hi, NULL, &c, g_b, &s1);
    assert_true(s1.blocks_skipped > 0);
    frame(&f, &cam, &lo, NULL, &c, g_b, &s2);
    frame(&f, &cam, &lo, NULL, NULL, g_a, &ref);
    assert_memory_equal(g_a, g_b, sizeof g_a);
    /* macro-blocks with blocks filled by their mean were decoded again */
    assert_true(s2.mb_cached < s2.mb_rendered);
    assert_true(s2.blocks_idct > 0);
    /* and now hold every block: the high function is served from them */
    frame(&f, &cam, &hi, NULL, &c, g_b, &s3);
    frame(&f, &cam, &hi, NULL, NULL, g_a, &ref);
    assert_memory_equal(g_a, g_b, sizeof g_a);
    assert_int_equal(s3.mb_cached, s3.mb_rendered);
    assert_int_equal(s3.blocks_idct, 0);
    free(mem);
    fixture_free(&f);
}

static void test_small_budgets(void **state)
{
    fixture f;
    dctvol_mb_cache c;
    dctvol_cache_stats cs;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_stats s1, s2, ref;
    size_t b, full;
    void *mem;
    (void)state;
    fixture_make(&f, VOL_PHANTOM, 100, 90, 80, DCTVOL_U16, 12);
    full = (size_t)dctvol_cache_bytes(&f.info);
    /* a third of the file: frames are still right */
    turntable(&f, TF_SHADED_GW, DCTVOL_PATH_FIXED, 0, full / 3, 0);
    turntable(&f, TF_MIP, DCTVOL_PATH_FLOAT, 0, full / 3, 0);
    /* the stable part: the same view twice keeps what the first frame put */
    b = full / 3;
    mem = cache_mem(&f, &c, &b);
    make_cam(&cam, 10, 10);
    make_tf(&tf, &f.info, TF_LOW);
    frame(&f, &cam, &tf, NULL, &c, g_b, &s1);
    frame(&f, &cam, &tf, NULL, &c, g_b, &s2);
    frame(&f, &cam, &tf, NULL, NULL, g_a, &ref);
    assert_memory_equal(g_a, g_b, sizeof g_a);
    assert_int_equal(dctvol_cache_get_stats(&c, &cs), 0);
    assert_true(s1.mb_rendered > cs.entries);  /* it could not hold the frame */
    assert_true(s2.mb_cached > 0);
    /* what it held, it served: the decoded ones, and the index entries of
     * the skipped ones */
    assert_true(cs.entries <= s2.mb_cached + s2.mb_skipped + s2.mb_culled);
    assert_true(cs.bytes_used <= cs.bytes_total);
    assert_true(cs.capacity_blocks * (uint64_t)DCTVOL__CACHE_CHUNK <= cs.bytes_total);
    free(mem);
    /* budgets that hold nothing */
    for (b = 0; b < 3000; b += 1000) {
        mem = malloc(b + 1);
        assert_int_equal(dctvol_cache_init(&c, mem, b), 0);
        frame(&f, &cam, &tf, NULL, &c, g_b, &s1);
        assert_memory_equal(g_a, g_b, sizeof g_a);
        assert_int_equal(s1.mb_cached, 0);
        frame(&f, &cam, &tf, NULL, &c, g_b, &s1);
        assert_int_equal(s1.mb_cached, 0);
        free(mem);
    }
    assert_int_equal(dctvol_cache_init(&c, NULL, 0), 0);
    assert_int_equal(dctvol_cache_init(&c, NULL, 10), DCTVOL_E_ARG);
    assert_int_equal(dctvol_cache_init(NULL, g_a, 10), DCTVOL_E_ARG);
    fixture_free(&f);
}

/* Another file through the same cache: emptied, and right. */
static void test_rebind(void **state)
{
    fixture f1, f2;
    dctvol_mb_cache c;
    dctvol_cache_stats cs;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_stats st, ref;
    size_t b = 1u << 22;
    void *mem = malloc(b);
    (void)state;
    assert_int_equal(dctvol_cache_init(&c, mem, b), 0);
    make_cam(&cam, 20, 20);
    fixture_make(&f1, VOL_PHANTOM, 60, 60, 60, DCTVOL_U16, 12);
    make_tf(&tf, &f1.info, TF_LOW);
    frame(&f1, &cam, &tf, NULL, &c, g_b, &st);
    assert_int_equal(dctvol_cache_get_stats(&c, &cs), 0);
    assert_true(cs.entries > 0);
    /* same shape and type, other voxels: a different file */
    fixture_make(&f2, VOL_SMOOTH, 60, 60, 60, DCTVOL_U16, 12);
    frame(&f2, &cam, &tf, NULL, &c, g_b, &st);
    frame(&f2, &cam, &tf, NULL, NULL, g_a, &ref);
    assert_memory_equal(g_a, g_b, sizeof g_a);
    assert_int_equal(st.mb_cached, 0);
    assert_int_equal(dctvol_cache_clear(&c), 0);
    assert_int_equal(dctvol_cache_get_stats(&c, &cs), 0);
    assert_int_equal(cs.entries, 0);
    assert_int_equal(cs.bytes_used, 0);
    fixture_free(&f1);
    fixture_free(&f2);
    free(mem);
}

/* The tables against a model: random reserve / publish / find / release. */
static void test_tables(void **state)
{
    enum { NMB = 300 };
    dctvol_mb_cache c;
    static uint8_t mem[200000];
    int8_t present[NMB];
    uint32_t blocks[NMB];
    uint64_t rng = 12345;
    unsigned it, mb;
    (void)state;
    assert_int_equal(dctvol_cache_init(&c, mem, sizeof mem), 0);
    memset(present, 0, sizeof present);
    for (it = 0; it < 20000; it++) {
        dctvol_mb_info mi;
        uint64_t ex;
        uint32_t h, n, used = 0, ents = 0;
        mb = (unsigned)(t_rand(&rng) % NMB);
        if (it % 97 == 0)
            assert_int_equal(dctvol_cache_frame(&c), 0);
        h = dctvol__cache_find(&c, mb, &mi, &ex);
        assert_int_equal(h != DCTVOL__CACHE_NONE, present[mb]);
        if (h != DCTVOL__CACHE_NONE) {
            uint8_t *ch[DCTVOL_MB_BLOCKS];
            unsigned k;
            assert_int_equal(mi.pos[0], mb);
            assert_int_equal(ex, (uint64_t)mb * 0x9e3779b97f4a7c15u);
            dctvol__cache_chunks(&c, h, ch);
            for (k = 0; k < blocks[mb]; k++)
                assert_int_equal(ch[k][0], (uint8_t)(mb + k));
            dctvol__cache_release(&c, h, 1);
            if (t_rand(&rng) % 2)
                continue;
        }
        n = 1 + (uint32_t)(t_rand(&rng) % 64);
        h = dctvol__cache_reserve(&c, mb, n);
        /* no room: the old entry of mb (if any) is gone all the same */
        if (h != DCTVOL__CACHE_NONE) {
            uint8_t *ch[DCTVOL_MB_BLOCKS];
            unsigned k;
            memset(&mi, 0, sizeof mi);
            mi.pos[0] = mb;
            dctvol__cache_chunks(&c, h, ch);
            for (k = 0; k < n; k++)
                memset(ch[k], (uint8_t)(mb + k), DCTVOL__CACHE_CHUNK);
            dctvol__cache_publish(&c, h, &mi, (uint64_t)mb * 0x9e3779b97f4a7c15u);
            blocks[mb] = n;
        }
        /* the model: which are present now (evictions are invisible to it,
         * so re-derive from find without counting) */
        for (mb = 0; mb < NMB; mb++) {
            uint32_t g = dctvol__cache_find(&c, mb, &mi, &ex);
            present[mb] = g != DCTVOL__CACHE_NONE;
            if (present[mb]) {
                used += blocks[mb];
                ents++;
                dctvol__cache_release(&c, g, 1);
            }
        }
        {
            dctvol_cache_stats cs;
            assert_int_equal(dctvol_cache_get_stats(&c, &cs), 0);
            assert_int_equal(cs.entries, ents);
            assert_int_equal(cs.bytes_used, (uint64_t)used * DCTVOL__CACHE_CHUNK);
            assert_true(used <= cs.capacity_blocks);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_turntables),
        cmocka_unit_test(test_mip_covered), cmocka_unit_test(test_fast_idct), cmocka_unit_test(test_tf_change),
        cmocka_unit_test(test_small_budgets), cmocka_unit_test(test_rebind), cmocka_unit_test(test_tables),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
