/*
 * test_cov_api.c - the documented error codes of the entry points that the
 * other tests leave unexercised, and two entry points checked against an
 * equivalent path:
 *  - dctvol_render_init, dctvol_tile_clear, dctvol_render(_mb),
 *    dctvol_render_finish, dctvol_render_get_stats: every argument rule of
 *    include/dctvol_render.h gives DCTVOL_E_ARG (or _E_MB, _E_STATE), and a
 *    renderer whose init failed stays unusable;
 *  - dctvol_render_mb_raw, one macro-block at a time in
 *    dctvol_render_order_at order, gives exactly the picture of
 *    dctvol_render_raw, and so do two tiles side by side; dctvol_raw_info's
 *    rules; a raw source that fails;
 *  - dctvol_render_order_at is a permutation of the macro-blocks;
 *  - the stdio helpers (dctvol_stdio.h) on offsets beyond off_t, pipes and
 *    closed descriptors;
 *  - the memory callbacks of dctvol.h on bad arguments.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_render.h"
#include "dctvol_stdio.h"
#include "util.h"

#define W 40u
#define H 32u

static dctvol_renderer g_r;
static dctvol_decoder g_dec;

/* A phantom u16/12 of X x Y x Z, encoded at s = 1. */
typedef struct fixture {
    tvol t;
    uint8_t *file;
    size_t size;
    uint8_t *raw;        /* the voxels little-endian, for raw rendering */
    dctvol_mem_reader mem, raw_mem;
    dctvol_source src;
    dctvol_info info;
} fixture;

static void fixture_make(fixture *f, uint32_t X, uint32_t Y, uint32_t Z)
{
    size_t i, n;
    memset(f, 0, sizeof *f);
    tvol_make(&f->t, VOL_PHANTOM, X, Y, Z, DCTVOL_U16, 12, 0);
    assert_int_equal(t_encode(&f->t, 1.0, &f->file, &f->size, NULL), 0);
    n = (size_t)X * Y * Z;
    f->raw = (uint8_t *)malloc(2 * n);
    assert_non_null(f->raw);
    for (i = 0; i < n; i++) {
        f->raw[2 * i] = (uint8_t)(f->t.v[i] & 0xff);
        f->raw[2 * i + 1] = (uint8_t)((uint32_t)f->t.v[i] >> 8);
    }
    dctvol_source_memory(&f->src, &f->mem, f->file, f->size);
    assert_int_equal(dctvol_decoder_open(&g_dec, &f->src, NULL), 0);
    assert_int_equal(dctvol_decoder_info(&g_dec, &f->info), 0);
    f->raw_mem.data = f->raw;
    f->raw_mem.size = 2 * n;
}

static void fixture_free(fixture *f)
{
    tvol_free(&f->t);
    free(f->file);
    free(f->raw);
}

static void raw_volume(const fixture *f, dctvol_raw_volume *v)
{
    memset(v, 0, sizeof *v);
    v->src.ctx = (void *)(uintptr_t)&f->raw_mem;
    v->src.read = dctvol_mem_read;
    v->src.size = f->raw_mem.size;
    memcpy(v->dims, f->t.dims, sizeof v->dims);
    v->type = DCTVOL_U16;
    v->bits = 12;
}

static void camera(dctvol_camera *c, float az, float el)
{
    memset(c, 0, sizeof *c);
    c->azimuth = az;
    c->elevation = el;
    c->width = W;
    c->height = H;
}

/* Opacity rising over the value range, colour from blue to white, shaded. */
static void transfer(dctvol_transfer *tf, double lo, double hi)
{
    memset(tf, 0, sizeof *tf);
    tf->nalpha = 3;
    tf->alpha[0].value = (float)(lo + 0.15 * (hi - lo));
    tf->alpha[1].value = (float)(lo + 0.40 * (hi - lo));
    tf->alpha[1].alpha = 0.2f;
    tf->alpha[2].value = (float)hi;
    tf->alpha[2].alpha = 0.6f;
    tf->ncolor = 2;
    tf->color[0].value = (float)lo;
    tf->color[0].rgb[2] = 1;
    tf->color[1].value = (float)hi;
    tf->color[1].rgb[0] = tf->color[1].rgb[1] = tf->color[1].rgb[2] = 1;
    tf->shading = 1;
    tf->ambient = 0.4f;
    tf->diffuse = 0.6f;
}

static void tile_of(dctvol_tile *t, uint16_t *buf, uint32_t x0, uint32_t y0, uint32_t w, uint32_t h)
{
    memset(t, 0, sizeof *t);
    t->x0 = x0;
    t->y0 = y0;
    t->width = w;
    t->height = h;
    t->rgba = buf;
}

/* Number of pixels with some opacity: a picture must show something. */
static unsigned covered(const uint8_t *img, size_t n)
{
    unsigned c = 0;
    size_t i;
    for (i = 0; i < n; i++)
        c += img[4 * i + 3] != 0;
    return c;
}

static void test_render_init_rules(void **state)
{
    fixture f;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts o;
    dctvol_info bad;
    dctvol_tile t;
    dctvol_render_stats st;
    uint16_t buf[W * H * 4];
    uint8_t img[W * H * 4];
    unsigned k;
    (void)state;

    fixture_make(&f, 35, 30, 33);
    camera(&cam, 30, 20);
    transfer(&tf, f.info.vmin, f.info.vmax);
    assert_int_equal(dctvol_render_init(NULL, &f.info, &cam, &tf, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_init(&g_r, NULL, &cam, &tf, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_init(&g_r, &f.info, NULL, &tf, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, NULL, NULL), DCTVOL_E_ARG);

    /* each field of info that must agree with the rest */
    for (k = 0; k < 9; k++) {
        bad = f.info;
        switch (k) {
        case 0: bad.type = 0; break;
        case 1: bad.bits = 0; break;
        case 2: bad.type = DCTVOL_U8; break; /* 12 bits in u8 */
        case 3: bad.dims[1] = 0; break;
        case 4: bad.spacing[2] = NAN; break;
        case 5: bad.spacing[0] = 0; break;
        case 6: bad.mb_count[0]++; break;
        case 7: bad.mb_total++; break;
        default: bad.vmax--; break;
        }
        assert_int_equal(dctvol_render_init(&g_r, &bad, &cam, &tf, NULL), DCTVOL_E_ARG);
    }
    /* options */
    for (k = 0; k < 5; k++) {
        memset(&o, 0, sizeof o);
        switch (k) {
        case 0: o.path = 2; break;
        case 1: o.termination = NAN; break;
        case 2: o.termination = -0.5f; break;
        case 3: o.dc_approx = 1; o.dc_sd = NAN; break;
        default: o.dc_approx = 1; o.dc_sd = -1; break;
        }
        assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, &o), DCTVOL_E_ARG);
    }
    /* camera: step too long, a matrix with a non-finite entry */
    cam.step = 20000;
    assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, NULL), DCTVOL_E_ARG);
    camera(&cam, 30, 20);
    cam.use_matrix = 1;
    cam.matrix[0] = cam.matrix[4] = cam.matrix[8] = 1;
    cam.matrix[5] = INFINITY;
    assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, NULL), DCTVOL_E_ARG);
    camera(&cam, 30, 20);
    cam.roll = NAN;
    assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, NULL), DCTVOL_E_ARG);
    camera(&cam, 30, 20);

    /* after a failed init the renderer is unusable */
    tile_of(&t, buf, 0, 0, W, H);
    assert_int_equal(dctvol_tile_clear(&t), 0);
    assert_int_equal(dctvol_render(&g_r, &g_dec, &t), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_mb(&g_r, &g_dec, 0, &t), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_get_stats(&g_r, &st), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_finish(&g_r, &t, img, W * 4), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_get_stats(NULL, &st), DCTVOL_E_ARG);

    /* tiles */
    assert_int_equal(dctvol_tile_clear(NULL), DCTVOL_E_ARG);
    tile_of(&t, NULL, 0, 0, W, H);
    assert_int_equal(dctvol_tile_clear(&t), DCTVOL_E_ARG);
    tile_of(&t, buf, 0, 0, 0, H);
    assert_int_equal(dctvol_tile_clear(&t), DCTVOL_E_ARG);
    tile_of(&t, buf, 0, 0, W, H);
    t.stride = W - 1;
    assert_int_equal(dctvol_tile_clear(&t), DCTVOL_E_ARG);

    assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, NULL), 0);
    assert_int_equal(dctvol_render_get_stats(&g_r, NULL), DCTVOL_E_ARG);
    /* tiles that leave the image */
    for (k = 0; k < 4; k++) {
        switch (k) {
        case 0: tile_of(&t, buf, W, 0, 1, 1); break;
        case 1: tile_of(&t, buf, 1, 0, W, 1); break;
        case 2: tile_of(&t, buf, 0, H, 1, 1); break;
        default: tile_of(&t, buf, 0, 1, 1, H); break;
        }
        assert_int_equal(dctvol_render(&g_r, &g_dec, &t), DCTVOL_E_ARG);
        assert_int_equal(dctvol_render_finish(&g_r, &t, img, W * 4), DCTVOL_E_ARG);
    }
    tile_of(&t, buf, 0, 0, W, H);
    assert_int_equal(dctvol_tile_clear(&t), 0);
    assert_int_equal(dctvol_render_mb(&g_r, &g_dec, f.info.mb_total, &t), DCTVOL_E_MB);
    assert_int_equal(dctvol_render_mb(&g_r, NULL, 0, &t), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render(&g_r, NULL, &t), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_finish(&g_r, &t, NULL, W * 4), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_finish(&g_r, &t, img, W * 4 - 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_order_at(&g_r, f.info.mb_total), UINT32_MAX);
    {
        /* a decoder that is not open, and one of another file */
        static dctvol_decoder other;
        fixture g;
        memset(&other, 0, sizeof other);
        assert_int_equal(dctvol_render_mb(&g_r, &other, 0, &t), DCTVOL_E_STATE);
        assert_int_equal(dctvol_render(&g_r, &other, &t), DCTVOL_E_STATE);
        fixture_make(&g, 36, 30, 33); /* leaves g_dec open on g */
        assert_int_equal(dctvol_render_mb(&g_r, &g_dec, 0, &t), DCTVOL_E_ARG);
        assert_int_equal(dctvol_render(&g_r, &g_dec, &t), DCTVOL_E_ARG);
        fixture_free(&g);
    }
    fixture_free(&f);
}

/* dctvol_render_order_at visits every macro-block once. */
static void test_order_is_permutation(void **state)
{
    fixture f;
    dctvol_camera cam;
    dctvol_transfer tf;
    uint8_t seen[64];
    unsigned v;
    uint32_t k;
    (void)state;
    fixture_make(&f, 70, 40, 62);
    assert_true(f.info.mb_total <= sizeof seen);
    transfer(&tf, f.info.vmin, f.info.vmax);
    for (v = 0; v < 8; v++) {
        camera(&cam, (float)(45 * v + 10), v & 1 ? -30.0f : 40.0f);
        assert_int_equal(dctvol_render_init(&g_r, &f.info, &cam, &tf, NULL), 0);
        memset(seen, 0, sizeof seen);
        for (k = 0; k < f.info.mb_total; k++) {
            uint32_t mb = dctvol_render_order_at(&g_r, k);
            assert_true(mb < f.info.mb_total);
            assert_int_equal(seen[mb], 0);
            seen[mb] = 1;
        }
    }
    fixture_free(&f);
}

/* dctvol_render_mb_raw in order, and two tiles, against dctvol_render_raw. */
static void test_render_mb_raw(void **state)
{
    fixture f;
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_raw_volume v;
    dctvol_info ri;
    dctvol_tile t;
    dctvol_render_stats st;
    static uint16_t buf[W * H * 4];
    static uint8_t whole[W * H * 4], bymb[W * H * 4], tiles[W * H * 4];
    unsigned path;
    uint32_t k;
    (void)state;

    fixture_make(&f, 61, 40, 35);
    raw_volume(&f, &v);
    assert_int_equal(dctvol_raw_info(&v, &ri), 0);
    assert_int_equal(ri.mb_total, f.info.mb_total);
    transfer(&tf, ri.vmin, ri.vmax);
    camera(&cam, 200, -25);
    for (path = 0; path < 2; path++) {
        dctvol_render_opts o;
        memset(&o, 0, sizeof o);
        o.path = path;
        assert_int_equal(dctvol_render_init(&g_r, &ri, &cam, &tf, &o), 0);
        tile_of(&t, buf, 0, 0, W, H);
        assert_int_equal(dctvol_tile_clear(&t), 0);
        assert_int_equal(dctvol_render_raw(&g_r, &v, &t), 0);
        assert_int_equal(dctvol_render_finish(&g_r, &t, whole, W * 4), 0);
        assert_true(covered(whole, W * H) > W * H / 8);
        assert_int_equal(dctvol_render_get_stats(&g_r, &st), 0);
        assert_int_equal(st.mb_rendered + st.mb_culled, ri.mb_total);

        assert_int_equal(dctvol_render_init(&g_r, &ri, &cam, &tf, &o), 0);
        assert_int_equal(dctvol_tile_clear(&t), 0);
        for (k = 0; k < ri.mb_total; k++)
            assert_int_equal(dctvol_render_mb_raw(&g_r, &v, dctvol_render_order_at(&g_r, k), &t), 0);
        assert_int_equal(dctvol_render_finish(&g_r, &t, bymb, W * 4), 0);
        assert_memory_equal(whole, bymb, sizeof whole);

        /* left and right halves, each its own tile with a wider stride */
        assert_int_equal(dctvol_render_init(&g_r, &ri, &cam, &tf, &o), 0);
        tile_of(&t, buf, 0, 0, W / 2, H);
        t.stride = W;
        assert_int_equal(dctvol_tile_clear(&t), 0);
        assert_int_equal(dctvol_render_raw(&g_r, &v, &t), 0);
        assert_int_equal(dctvol_render_finish(&g_r, &t, tiles, W * 4), 0);
        tile_of(&t, buf, W / 2, 0, W / 2, H);
        t.stride = W;
        assert_int_equal(dctvol_tile_clear(&t), 0);
        assert_int_equal(dctvol_render_raw(&g_r, &v, &t), 0);
        assert_int_equal(dctvol_render_finish(&g_r, &t, tiles + W / 2 * 4, W * 4), 0);
        assert_memory_equal(whole, tiles, sizeof whole);
    }

    /* the raw volume must match the one the renderer was set up for */
    tile_of(&t, buf, 0, 0, W, H);
    assert_int_equal(dctvol_render_mb_raw(&g_r, NULL, 0, &t), DCTVOL_E_ARG);
    assert_int_equal(dctvol_render_mb_raw(&g_r, &v, ri.mb_total, &t), DCTVOL_E_MB);
    for (k = 0; k < 4; k++) {
        dctvol_raw_volume w = v;
        switch (k) {
        case 0: w.src.read = NULL; break;
        case 1: w.dims[2]++; break;
        case 2: w.type = DCTVOL_I16; break;
        default: w.bits = 0; break; /* 16 bits, not 12 */
        }
        assert_int_equal(dctvol_render_mb_raw(&g_r, &w, 0, &t), DCTVOL_E_ARG);
        assert_int_equal(dctvol_render_raw(&g_r, &w, &t), DCTVOL_E_ARG);
    }
    {
        /* a source shorter than the volume: its error comes back */
        dctvol_mem_reader shortm = f.raw_mem;
        dctvol_raw_volume w = v;
        shortm.size /= 2;
        w.src.ctx = &shortm;
        w.src.size = shortm.size;
        assert_int_equal(dctvol_render_init(&g_r, &ri, &cam, &tf, NULL), 0);
        assert_int_equal(dctvol_tile_clear(&t), 0);
        assert_int_equal(dctvol_render_raw(&g_r, &w, &t), DCTVOL_E_EOF);
    }
    fixture_free(&f);
}

static void test_raw_info_rules(void **state)
{
    dctvol_mem_reader m = {NULL, 0};
    dctvol_raw_volume v;
    dctvol_info info;
    unsigned k;
    (void)state;
    memset(&v, 0, sizeof v);
    v.src.ctx = &m;
    v.src.read = dctvol_mem_read;
    v.dims[0] = v.dims[1] = v.dims[2] = 10;
    v.type = DCTVOL_U8;
    assert_int_equal(dctvol_raw_info(&v, &info), 0);
    assert_int_equal(info.bits, 8);
    assert_true(info.spacing[0] == 1.0f);
    assert_int_equal(dctvol_raw_info(NULL, &info), DCTVOL_E_ARG);
    assert_int_equal(dctvol_raw_info(&v, NULL), DCTVOL_E_ARG);
    for (k = 0; k < 9; k++) {
        dctvol_raw_volume w = v;
        int want = DCTVOL_E_ARG;
        switch (k) {
        case 0: w.src.read = NULL; break;
        case 1: w.type = 0; break;
        case 2: w.type = 4; break;
        case 3: w.bits = 9; break;
        case 4: w.dims[0] = 0; want = DCTVOL_E_DIMS; break;
        case 5: w.dims[2] = DCTVOL_MAX_DIM + 1; want = DCTVOL_E_DIMS; break;
        case 6: w.spacing[1] = NAN; break;
        case 7: w.spacing[2] = -1; break;
        default: /* every axis at its largest: too many macro-blocks */
            w.dims[0] = w.dims[1] = w.dims[2] = DCTVOL_MAX_DIM;
            want = DCTVOL_E_DIMS;
            break;
        }
        assert_int_equal(dctvol_raw_info(&w, &info), want);
    }
}

/* A FILE* and a descriptor that cannot seek: the read end of a pipe. */
static void test_stdio_unseekable(void **state)
{
    int p[2], fd;
    FILE *r, *w;
    dctvol_source src;
    uint8_t b[8] = {0};
    (void)state;
    assert_int_equal(pipe(p), 0);
    r = fdopen(p[0], "rb");
    w = fdopen(p[1], "wb");
    assert_non_null(r);
    assert_non_null(w);
    assert_int_equal(dctvol_source_file(&src, r), DCTVOL_E_IO);
    assert_int_equal(dctvol_file_read(r, 0, b, sizeof b), DCTVOL_E_IO);
    /* a write that would need a seek */
    assert_int_equal(dctvol_file_write(w, 100, b, sizeof b), DCTVOL_E_IO);
    /* not a regular file: size unknown (0), reads still go through pread */
    fd = p[0];
    assert_int_equal(dctvol_source_fd(&src, &fd), 0);
    assert_true(src.size == 0);
    assert_int_equal(dctvol_fd_read(&fd, 0, b, sizeof b), DCTVOL_E_IO); /* ESPIPE */
    assert_int_equal(fclose(r), 0);
    assert_int_equal(fclose(w), 0);
}

static void test_stdio_limits(void **state)
{
    FILE *f = tmpfile();
    uint8_t b[16] = {0};
    int fd, closed;
    dctvol_source src;
    dctvol_raw_file rf;
    (void)state;
    assert_non_null(f);
    assert_int_equal(dctvol_file_write(f, 0, b, sizeof b), 0);
    assert_int_equal(fflush(f), 0);
    /* offsets that off_t cannot hold are I/O errors, not wrapped */
    assert_int_equal(dctvol_file_read(f, UINT64_MAX - 4, b, 4), DCTVOL_E_IO);
    assert_int_equal(dctvol_file_read(f, (uint64_t)INT64_MAX, b, 1), DCTVOL_E_IO);
    assert_int_equal(dctvol_file_write(f, UINT64_MAX, b, 1), DCTVOL_E_IO);
    fd = fileno(f);
    assert_int_equal(dctvol_fd_read(&fd, UINT64_MAX - 4, b, 4), DCTVOL_E_IO);
    assert_int_equal(dctvol_fd_read(&fd, 0, b, sizeof b), 0);
    assert_int_equal(dctvol_fd_read(&fd, 8, b, sizeof b), DCTVOL_E_EOF);
    /* a descriptor that is no longer open */
    closed = dup(fd);
    assert_true(closed >= 0);
    assert_int_equal(close(closed), 0);
    assert_int_equal(dctvol_source_fd(&src, &closed), DCTVOL_E_IO);
    assert_int_equal(dctvol_fd_read(&closed, 0, b, 4), DCTVOL_E_IO);
    /* the raw reader: a base so large that base + start overflows */
    memset(&rf, 0, sizeof rf);
    rf.f = f;
    rf.base = UINT64_MAX - 2;
    rf.dims[0] = rf.dims[1] = 2;
    rf.dims[2] = 4;
    rf.type = DCTVOL_U16;
    assert_int_equal(dctvol_raw_read_slices(&rf, 1, 1, b), DCTVOL_E_ARG);
    assert_int_equal(dctvol_raw_read_slices(&rf, 1, 0, b), 0);
    assert_int_equal(fclose(f), 0);
}

static void test_memory_callbacks(void **state)
{
    uint8_t data[8] = {1, 2, 3, 4, 5, 6, 7, 8}, out[8];
    dctvol_mem_reader r = {data, sizeof data};
    dctvol_mem_writer w = {out, sizeof out, 0};
    dctvol_mem_volume v;
    (void)state;
    assert_int_equal(dctvol_mem_read(NULL, 0, out, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_read(&r, 0, NULL, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_read(&r, 0, NULL, 0), 0);
    assert_int_equal(dctvol_mem_read(&r, 9, out, 0), DCTVOL_E_EOF);
    assert_int_equal(dctvol_mem_write(NULL, 0, data, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_write(&w, 0, NULL, 1), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_write(&w, 0, NULL, 0), 0);
    assert_int_equal(dctvol_mem_write(&w, 4, data, 5), DCTVOL_E_NOSPACE);
    assert_int_equal(w.size, 0);
    memset(&v, 0, sizeof v);
    v.voxels = data;
    v.dims[0] = 2;
    v.dims[1] = 2;
    v.dims[2] = 2;
    v.type = DCTVOL_U8;
    assert_int_equal(dctvol_mem_read_slices(&v, 1, 1, out), 0);
    assert_memory_equal(out, data + 4, 4);
    assert_int_equal(dctvol_mem_read_slices(NULL, 0, 1, out), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_read_slices(&v, 0, 1, NULL), DCTVOL_E_ARG);
    assert_int_equal(dctvol_mem_read_slices(&v, 1, 2, out), DCTVOL_E_EOF);
    assert_int_equal(dctvol_mem_read_slices(&v, 3, 0, out), DCTVOL_E_EOF);
    v.type = 7;
    assert_int_equal(dctvol_mem_read_slices(&v, 0, 1, out), DCTVOL_E_ARG);
    /* a macro-block beyond the axis: the smallest edge, never 0 */
    assert_int_equal(dctvol_mb_size(10, 5), DCTVOL_BLOCK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_render_init_rules),
        cmocka_unit_test(test_order_is_permutation),
        cmocka_unit_test(test_render_mb_raw),
        cmocka_unit_test(test_raw_info_rules),
        cmocka_unit_test(test_stdio_unseekable),
        cmocka_unit_test(test_stdio_limits),
        cmocka_unit_test(test_memory_callbacks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
