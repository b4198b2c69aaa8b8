/*
 * test_threads.c - the library used from several threads at once (the
 * "Thread safety" paragraph of include/dctvol.h), built and run under
 * ThreadSanitizer by `make tsan`, and as an ordinary test by `make test`.
 *
 * NTHREADS threads, each with its own dctvol_decoder and dctvol_renderer
 * (caller-placed, here on the heap) and its own accumulation tile, work on
 * ONE shared in-memory .dcv (one dctvol_mem_reader shared by all) and on ONE
 * shared file descriptor (dctvol_fd_read, which is pread-based), half of the
 * threads on each at any time: they decode every macro-block with both
 * IDCTs, read the index entries, the block statistics and the DC preview,
 * and render every view (float and fixed paths, composite, MIP, the DC
 * approximation) from the .dcv and from the raw original (dctvol_render_raw
 * on one shared memory source), each thread in its own order, all with ONE
 * shared const camera, transfer function and options struct per view. Every
 * result must be bit-identical to the single-threaded one computed first.
 *
 * The first test starts its threads before anything else in the process has
 * called the library: each encodes the same phantom (one shared
 * dctvol_phantom context), then decodes and renders its own copy; the
 * single-threaded reference is computed after the threads have joined. If
 * the library kept lazily initialised global state (tables built on first
 * use, a cached CPU-feature dispatch), the threads would be the ones to
 * initialise it, concurrently, and ThreadSanitizer would report the race.
 * It must therefore stay the first test of the group.
 *
 * The last test has the threads render the bands of ONE image into one
 * shared accumulation buffer and one shared output (each its own tile).
 */
#define _POSIX_C_SOURCE 200809L

#include <pthread.h>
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
#include "dctvol_stdio.h"
#include "util.h"

#define NTHREADS 4
#define ROUNDS 2            /* each thread's rounds; the source alternates */
#define VX 70u              /* 3 x 2 x 2 macro-blocks, partial ones on every axis */
#define VY 61u
#define VZ 50u
#define BITS 12u
#define IMG 48u             /* rendered image edge */
#define NVIEWS 4

typedef struct view {
    float az, el;
    unsigned path, mode;
    int dc_approx;
} view;

static const view views[NVIEWS] = {
    {30, 20, DCTVOL_PATH_FLOAT, DCTVOL_MODE_COMPOSITE, 0},
    {120, -35, DCTVOL_PATH_FIXED, DCTVOL_MODE_COMPOSITE, 0},
    {200, 60, DCTVOL_PATH_FLOAT, DCTVOL_MODE_MIP, 0},
    {300, 10, DCTVOL_PATH_FIXED, DCTVOL_MODE_COMPOSITE, 1},
};

/* Everything one run computes; compared with memcmp. */
typedef struct results {
    uint32_t mb_total;
    uint16_t *mb[2];             /* per IDCT kind: mb_total x 32^3 voxels */
    dctvol_mb_info *mbi;         /* mb_total index entries */
    dctvol_block_stats *bstats;  /* mb_total x 64 */
    int32_t *preview;            /* DC preview, ceil(dims / 8) voxels */
    size_t preview_n;
    uint8_t *img[NVIEWS];        /* from the .dcv */
    uint8_t *img_raw[NVIEWS];    /* from the raw original (if given) */
} results;

/* One thread's own state: nothing here is shared. */
typedef struct worker_mem {
    dctvol_decoder *dec;
    dctvol_renderer *rend;
    uint16_t *tile;              /* accumulation buffer, IMG x IMG */
} worker_mem;

/* What all threads share (read only while they run). */
typedef struct shared {
    dctvol_phantom ph;           /* the encoder's input, one context for all */
    uint8_t *dcv;
    size_t dcv_size;
    dctvol_mem_reader mem;       /* ONE memory reader for all threads */
    int fd;                      /* ONE descriptor for all threads */
    uint8_t *raw;                /* the original, little-endian u16 */
    size_t raw_size;
    dctvol_mem_reader raw_mem;
    results ref;                 /* the single-threaded results */
    pthread_barrier_t start;
} shared;

typedef struct worker {
    shared *sh;
    unsigned id;
    int cold;                    /* first test: encode own copy, no reference yet */
    worker_mem m;
    results res;
    uint8_t *own_dcv;            /* cold: this thread's encoding */
    size_t own_size;
    int err;                     /* first library error, 0 if none */
    unsigned rounds_done;
    unsigned compared, mismatches;
} worker;

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (p == NULL) {
        fprintf(stderr, "test_threads: out of memory\n");
        abort();
    }
    return p;
}

static void phantom_init(dctvol_phantom *ph)
{
    memset(ph, 0, sizeof *ph);
    ph->dims[0] = VX;
    ph->dims[1] = VY;
    ph->dims[2] = VZ;
    ph->type = DCTVOL_U16;
    ph->bits = BITS;
}

/* Encode the phantom into a malloc'd buffer (tests/util_volumes.c). */
static int encode_phantom(const dctvol_phantom *ph, uint8_t **out, size_t *size)
{
    dctvol_enc_params p;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, ph->dims, sizeof p.dims);
    p.type = ph->type;
    p.bits = ph->bits;
    p.scale = 1;
    return t_encode_slices(&p, dctvol_phantom_read_slices, ph, out, size, NULL);
}

static void mem_alloc(worker_mem *m)
{
    m->dec = (dctvol_decoder *)xmalloc(sizeof *m->dec);
    m->rend = (dctvol_renderer *)xmalloc(sizeof *m->rend);
    m->tile = (uint16_t *)xmalloc((size_t)IMG * IMG * 4 * sizeof(uint16_t));
}

static void mem_free(worker_mem *m)
{
    free(m->dec);
    free(m->rend);
    free(m->tile);
}

static void results_alloc(results *r, const dctvol_info *in)
{
    unsigned k;
    r->mb_total = in->mb_total;
    r->mb[0] = (uint16_t *)xmalloc((size_t)in->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t));
    r->mb[1] = (uint16_t *)xmalloc((size_t)in->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t));
    /* decode writes only the voxels inside a macro-block: clear the rest */
    memset(r->mb[0], 0, (size_t)in->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t));
    memset(r->mb[1], 0, (size_t)in->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t));
    r->mbi = (dctvol_mb_info *)xmalloc(in->mb_total * sizeof *r->mbi);
    memset(r->mbi, 0, in->mb_total * sizeof *r->mbi);
    r->bstats = (dctvol_block_stats *)xmalloc((size_t)in->mb_total * DCTVOL_MB_BLOCKS * sizeof *r->bstats);
    memset(r->bstats, 0, (size_t)in->mb_total * DCTVOL_MB_BLOCKS * sizeof *r->bstats);
    r->preview_n = (size_t)((in->dims[0] + 7) / 8) * ((in->dims[1] + 7) / 8) * ((in->dims[2] + 7) / 8);
    r->preview = (int32_t *)xmalloc(r->preview_n * sizeof(int32_t));
    for (k = 0; k < NVIEWS; k++) {
        r->img[k] = (uint8_t *)xmalloc((size_t)IMG * IMG * 4);
        r->img_raw[k] = (uint8_t *)xmalloc((size_t)IMG * IMG * 4);
        memset(r->img_raw[k], 0, (size_t)IMG * IMG * 4);
    }
}

static void results_free(results *r)
{
    unsigned k;
    free(r->mb[0]);
    free(r->mb[1]);
    free(r->mbi);
    free(r->bstats);
    free(r->preview);
    for (k = 0; k < NVIEWS; k++) {
        free(r->img[k]);
        free(r->img_raw[k]);
    }
    memset(r, 0, sizeof *r);
}

/* Number of differing parts of a and b (0 when bit-identical); *n counts the comparisons. */
static unsigned results_diff(const results *a, const results *b, int with_raw, unsigned *n)
{
    const size_t img = (size_t)IMG * IMG * 4;
    unsigned d = 0, k;
    if (a->mb_total != b->mb_total || a->preview_n != b->preview_n)
        return 1;
    d += memcmp(a->mb[0], b->mb[0], (size_t)a->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t)) != 0;
    d += memcmp(a->mb[1], b->mb[1], (size_t)a->mb_total * DCTVOL_MB_VOXELS * sizeof(uint16_t)) != 0;
    d += memcmp(a->mbi, b->mbi, a->mb_total * sizeof *a->mbi) != 0;
    d += memcmp(a->bstats, b->bstats, (size_t)a->mb_total * DCTVOL_MB_BLOCKS * sizeof *a->bstats) != 0;
    d += memcmp(a->preview, b->preview, a->preview_n * sizeof(int32_t)) != 0;
    *n += 5;
    for (k = 0; k < NVIEWS; k++) {
        d += memcmp(a->img[k], b->img[k], img) != 0;
        ++*n;
        if (with_raw) {
            d += memcmp(a->img_raw[k], b->img_raw[k], img) != 0;
            ++*n;
        }
    }
    return d;
}

static void make_camera(dctvol_camera *cam, const view *v)
{
    memset(cam, 0, sizeof *cam);
    cam->azimuth = v->az;
    cam->elevation = v->el;
    cam->width = IMG;
    cam->height = IMG;
    cam->zoom = 1.2f;
    cam->step = 0.5f;
}

/* A transfer function over the value range [lo, hi]. */
static void make_tf(dctvol_transfer *tf, const view *v, double lo, double hi)
{
    const double F = hi - lo;
    memset(tf, 0, sizeof *tf);
    if (v->mode == DCTVOL_MODE_MIP) {
        tf->mode = DCTVOL_MODE_MIP;
        tf->nalpha = 1;
        tf->alpha[0].alpha = 0.5f;
        tf->ncolor = 1;
        tf->color[0].rgb[0] = tf->color[0].rgb[1] = tf->color[0].rgb[2] = 1;
        tf->mip_window[0] = (float)(lo + 0.1 * F);
        tf->mip_window[1] = (float)(lo + 0.9 * F);
        return;
    }
    tf->mode = DCTVOL_MODE_COMPOSITE;
    tf->nalpha = 4;
    tf->alpha[0].value = (float)(lo + 0.10 * F);
    tf->alpha[1].value = (float)(lo + 0.25 * F);
    tf->alpha[1].alpha = 0.1f;
    tf->alpha[2].value = (float)(lo + 0.60 * F);
    tf->alpha[2].alpha = 0.3f;
    tf->alpha[3].value = (float)(lo + 0.95 * F);
    tf->alpha[3].alpha = 0.5f;
    tf->ncolor = 2;
    tf->color[0].value = (float)lo;
    tf->color[0].rgb[0] = 0.2f;
    tf->color[0].rgb[1] = 0.4f;
    tf->color[0].rgb[2] = 0.9f;
    tf->color[1].value = (float)hi;
    tf->color[1].rgb[0] = 1.0f;
    tf->color[1].rgb[1] = 0.9f;
    tf->color[1].rgb[2] = 0.7f;
    tf->gradient_weight = 1;
    tf->gradient_full = (float)(F / 6);
    tf->shading = 1;
    tf->ambient = 0.3f;
    tf->diffuse = 0.6f;
    tf->specular = 0.3f;
    tf->shininess = 10;
}

/*
 * The camera, transfer function and options of every view: made once by
 * main() before any thread starts, then only read, by every thread at once
 * (the header says the structs given to init may be shared). Made without
 * calling the library, for the cold start; the value range is that of
 * BITS-bit u16 data, which render_view checks against the info.
 */
static dctvol_camera g_cam[NVIEWS];
static dctvol_transfer g_tf[NVIEWS];
static dctvol_render_opts g_opt[NVIEWS];

static void make_views(void)
{
    unsigned k;
    for (k = 0; k < NVIEWS; k++) {
        make_camera(&g_cam[k], &views[k]);
        make_tf(&g_tf[k], &views[k], 0, (double)((1u << BITS) - 1));
        memset(&g_opt[k], 0, sizeof g_opt[k]);
        g_opt[k].path = views[k].path;
        g_opt[k].dc_approx = views[k].dc_approx;
        g_opt[k].dc_n = 9;
        g_opt[k].dc_sd = 40;
    }
}

/* Render view k into out: from dec when raw is NULL, else from the raw volume. */
static int render_view(worker_mem *m, const dctvol_info *info, const dctvol_raw_volume *raw, unsigned k,
                       uint8_t *out)
{
    const dctvol_camera *cam = &g_cam[k];
    const dctvol_transfer *tf = &g_tf[k];
    const dctvol_render_opts *o = &g_opt[k];
    dctvol_tile t;
    int r;

    if (info->vmin != 0 || info->vmax != (int32_t)((1u << BITS) - 1))
        return DCTVOL_E_STATE;
    memset(&t, 0, sizeof t);
    t.width = IMG;
    t.height = IMG;
    t.rgba = m->tile;
    r = dctvol_render_init(m->rend, info, cam, tf, o);
    if (!r)
        r = dctvol_tile_clear(&t);
    if (!r)
        r = raw ? dctvol_render_raw(m->rend, raw, &t) : dctvol_render(m->rend, m->dec, &t);
    if (!r)
        r = dctvol_render_finish(m->rend, &t, out, (size_t)IMG * 4);
    return r;
}

/*
 * Everything, into res (allocated here when res->mb_total is 0): open src,
 * decode every macro-block with both IDCTs starting at macro-block 'start'
 * (so that threads visit them in different orders), index entries, block
 * statistics, DC preview, every view; and, when raw_src is given, every
 * view of the raw original. Returns the first error.
 */
static int compute(results *res, worker_mem *m, const dctvol_source *src, const dctvol_source *raw_src,
                   unsigned start)
{
    dctvol_info info;
    uint32_t k;
    unsigned kind, v;
    int r = dctvol_decoder_open(m->dec, src, NULL);
    if (!r)
        r = dctvol_decoder_info(m->dec, &info);
    if (r)
        return r;
    if (res->mb_total == 0)
        results_alloc(res, &info);
    if (res->mb_total != info.mb_total)
        return DCTVOL_E_STATE;
    for (kind = 0; kind < 2 && !r; kind++) {
        const unsigned idct = ((kind + start) & 1) ? DCTVOL_IDCT_FAST : DCTVOL_IDCT_ACCURATE;
        r = dctvol_decoder_set_idct(m->dec, idct);
        for (k = 0; k < info.mb_total && !r; k++) {
            const uint32_t mb = (k + start * 5) % info.mb_total;
            r = dctvol_decode_mb(m->dec, mb, res->mb[idct == DCTVOL_IDCT_FAST] + (size_t)mb * DCTVOL_MB_VOXELS,
                                 DCTVOL_MB_VOXELS * sizeof(uint16_t));
        }
    }
    if (!r)
        r = dctvol_decoder_set_idct(m->dec, DCTVOL_IDCT_ACCURATE);
    for (k = 0; k < info.mb_total && !r; k++) {
        const uint32_t mb = (info.mb_total - 1 - k + start) % info.mb_total;
        r = dctvol_mb_info_get(m->dec, mb, &res->mbi[mb]);
        if (!r)
            r = dctvol_mb_block_stats(m->dec, mb, res->bstats + (size_t)mb * DCTVOL_MB_BLOCKS, DCTVOL_MB_BLOCKS);
    }
    if (!r)
        r = dctvol_decode_dc_preview(m->dec, res->preview, res->preview_n);
    for (v = 0; v < NVIEWS && !r; v++) {
        const unsigned i = (v + start) % NVIEWS;
        r = render_view(m, &info, NULL, i, res->img[i]);
    }
    if (raw_src != NULL && !r) {
        dctvol_raw_volume rv;
        dctvol_info rinfo;
        memset(&rv, 0, sizeof rv);
        rv.src = *raw_src;
        rv.dims[0] = VX;
        rv.dims[1] = VY;
        rv.dims[2] = VZ;
        rv.type = DCTVOL_U16;
        rv.bits = BITS;
        r = dctvol_raw_info(&rv, &rinfo);
        for (v = 0; v < NVIEWS && !r; v++) {
            const unsigned i = (v + 3 * start) % NVIEWS;
            r = render_view(m, &rinfo, &rv, i, res->img_raw[i]);
        }
    }
    return r;
}

static void *worker_main(void *arg)
{
    worker *w = (worker *)arg;
    shared *sh = w->sh;
    dctvol_source src_mem, src_fd, src_own, raw;
    unsigned round;
    int r;

    mem_alloc(&w->m);
    src_mem.ctx = &sh->mem;
    src_mem.read = dctvol_mem_read;
    src_mem.size = sh->mem.size;
    src_fd.ctx = &sh->fd;
    src_fd.read = dctvol_fd_read;
    src_fd.size = sh->dcv_size;
    raw.ctx = &sh->raw_mem;
    raw.read = dctvol_mem_read;
    raw.size = sh->raw_mem.size;

    pthread_barrier_wait(&sh->start);
    if (w->cold) {
        /* first use of the library in this process, on every thread at once */
        r = encode_phantom(&sh->ph, &w->own_dcv, &w->own_size);
        if (!r) {
            dctvol_mem_reader own;
            own.data = w->own_dcv;
            own.size = w->own_size;
            dctvol_source_memory(&src_own, &own, w->own_dcv, w->own_size);
            r = compute(&w->res, &w->m, &src_own, NULL, w->id);
        }
        w->err = r;
        w->rounds_done = r == 0;
    } else {
        for (round = 0; round < ROUNDS; round++) {
            /* threads 0, 2 start on the memory source, 1, 3 on the descriptor */
            const dctvol_source *src = ((w->id + round) & 1) ? &src_fd : &src_mem;
            results mine;
            memset(&mine, 0, sizeof mine);
            r = compute(&mine, &w->m, src, &raw, w->id + round);
            if (r) {
                w->err = r;
                results_free(&mine);
                break;
            }
            w->mismatches += results_diff(&mine, &sh->ref, 1, &w->compared);
            w->rounds_done++;
            results_free(&mine);
        }
    }
    mem_free(&w->m);
    return NULL;
}

static void run_workers(shared *sh, worker *w, int cold)
{
    pthread_t th[NTHREADS];
    unsigned i;
    assert_int_equal(pthread_barrier_init(&sh->start, NULL, NTHREADS), 0);
    for (i = 0; i < NTHREADS; i++) {
        memset(&w[i], 0, sizeof w[i]);
        w[i].sh = sh;
        w[i].id = i;
        w[i].cold = cold;
        assert_int_equal(pthread_create(&th[i], NULL, worker_main, &w[i]), 0);
    }
    for (i = 0; i < NTHREADS; i++)
        assert_int_equal(pthread_join(th[i], NULL), 0);
    assert_int_equal(pthread_barrier_destroy(&sh->start), 0);
    for (i = 0; i < NTHREADS; i++) {
        if (w[i].err)
            print_error("thread %u: %s\n", i, dctvol_strerror(w[i].err));
        assert_int_equal(w[i].err, 0);
    }
}

/* Threads first, reference afterwards (see the top of the file). */
static void test_cold_start(void **state)
{
    static shared sh;
    worker w[NTHREADS];
    worker_mem m;
    dctvol_source src;
    dctvol_mem_reader mem;
    unsigned i, n = 0;
    (void)state;

    memset(&sh, 0, sizeof sh);
    phantom_init(&sh.ph);
    run_workers(&sh, w, 1);

    /* now single-threaded: the same encoding, decoding and renders */
    assert_int_equal(encode_phantom(&sh.ph, &sh.dcv, &sh.dcv_size), 0);
    mem_alloc(&m);
    dctvol_source_memory(&src, &mem, sh.dcv, sh.dcv_size);
    assert_int_equal(compute(&sh.ref, &m, &src, NULL, 0), 0);
    mem_free(&m);
    for (i = 0; i < NTHREADS; i++) {
        assert_int_equal(w[i].rounds_done, 1);
        assert_int_equal(w[i].own_size, sh.dcv_size);
        assert_memory_equal(w[i].own_dcv, sh.dcv, sh.dcv_size);
        assert_int_equal(results_diff(&w[i].res, &sh.ref, 0, &n), 0);
        free(w[i].own_dcv);
        results_free(&w[i].res);
    }
    assert_int_equal(n, NTHREADS * (5 + NVIEWS));
    results_free(&sh.ref);
    free(sh.dcv);
}

/* The little-endian bytes of the phantom, for dctvol_render_raw. */
static void make_raw(shared *sh)
{
    const size_t slice = (size_t)VX * VY;
    uint16_t *s = (uint16_t *)xmalloc(slice * sizeof(uint16_t));
    uint32_t z;
    size_t i;
    sh->raw_size = slice * VZ * 2;
    sh->raw = (uint8_t *)xmalloc(sh->raw_size);
    for (z = 0; z < VZ; z++) {
        assert_int_equal(dctvol_phantom_read_slices(&sh->ph, z, 1, s), 0);
        for (i = 0; i < slice; i++) {
            sh->raw[2 * (z * slice + i)] = (uint8_t)(s[i] & 0xff);
            sh->raw[2 * (z * slice + i) + 1] = (uint8_t)(s[i] >> 8);
        }
    }
    free(s);
    sh->raw_mem.data = sh->raw;
    sh->raw_mem.size = sh->raw_size;
}

/* Reference first, then the threads on one shared .dcv in memory and one shared fd. */
static void test_shared_sources(void **state)
{
    static shared sh;
    worker w[NTHREADS];
    worker_mem m;
    dctvol_source src, raw;
    FILE *f;
    unsigned i;
    (void)state;

    memset(&sh, 0, sizeof sh);
    phantom_init(&sh.ph);
    assert_int_equal(encode_phantom(&sh.ph, &sh.dcv, &sh.dcv_size), 0);
    make_raw(&sh);
    sh.mem.data = sh.dcv;
    sh.mem.size = sh.dcv_size;
    f = tmpfile();
    assert_non_null(f);
    assert_int_equal(fwrite(sh.dcv, 1, sh.dcv_size, f), sh.dcv_size);
    assert_int_equal(fflush(f), 0);
    sh.fd = fileno(f);
    assert_true(sh.fd >= 0);

    /* single-threaded reference, through the shared memory reader */
    mem_alloc(&m);
    src.ctx = &sh.mem;
    src.read = dctvol_mem_read;
    src.size = sh.mem.size;
    raw.ctx = &sh.raw_mem;
    raw.read = dctvol_mem_read;
    raw.size = sh.raw_mem.size;
    assert_int_equal(compute(&sh.ref, &m, &src, &raw, 0), 0);
    /* the descriptor gives the same, single-threaded too */
    {
        results viafd;
        unsigned n = 0;
        dctvol_source sfd;
        assert_int_equal(dctvol_source_fd(&sfd, &sh.fd), 0);
        assert_true(sfd.size == sh.dcv_size);
        memset(&viafd, 0, sizeof viafd);
        assert_int_equal(compute(&viafd, &m, &sfd, &raw, 1), 0);
        assert_int_equal(results_diff(&viafd, &sh.ref, 1, &n), 0);
        results_free(&viafd);
    }
    mem_free(&m);

    run_workers(&sh, w, 0);
    for (i = 0; i < NTHREADS; i++) {
        assert_int_equal(w[i].rounds_done, ROUNDS);
        assert_int_equal(w[i].compared, ROUNDS * (5 + 2 * NVIEWS));
        assert_int_equal(w[i].mismatches, 0);
    }
    assert_int_equal(fclose(f), 0);
    results_free(&sh.ref);
    free(sh.dcv);
    free(sh.raw);
}

/*
 * One image, one accumulation buffer and one 8-bit output for all threads:
 * thread i renders the i-th band of rows with its own decoder and renderer
 * (one shared memory reader, the shared const views), writing only its own
 * tile of the shared buffers. The image must be the single-threaded one.
 */
typedef struct band {
    const dctvol_mem_reader *mem;
    uint16_t *acc;               /* the whole image's accumulation buffer, shared */
    uint8_t *img;                /* the whole image's RGBA8, shared */
    unsigned id, view;
    pthread_barrier_t *start;
    int err;
} band;

static void *band_main(void *arg)
{
    band *b = (band *)arg;
    const uint32_t h = IMG / NTHREADS, y0 = b->id * h;
    worker_mem m;
    dctvol_source src;
    dctvol_info info;
    dctvol_tile t;
    int r;

    mem_alloc(&m);
    src.ctx = (void *)(uintptr_t)b->mem; /* dctvol_mem_read only reads it */
    src.read = dctvol_mem_read;
    src.size = b->mem->size;
    memset(&t, 0, sizeof t);
    t.x0 = 0;
    t.y0 = y0;
    t.width = IMG;
    t.height = h;
    t.stride = IMG;
    t.rgba = b->acc + (size_t)y0 * IMG * 4;
    pthread_barrier_wait(b->start);
    r = dctvol_decoder_open(m.dec, &src, NULL);
    if (!r)
        r = dctvol_decoder_info(m.dec, &info);
    if (!r)
        r = dctvol_render_init(m.rend, &info, &g_cam[b->view], &g_tf[b->view], &g_opt[b->view]);
    if (!r)
        r = dctvol_tile_clear(&t);
    if (!r)
        r = dctvol_render(m.rend, m.dec, &t);
    if (!r)
        r = dctvol_render_finish(m.rend, &t, b->img + (size_t)y0 * IMG * 4, (size_t)IMG * 4);
    b->err = r;
    mem_free(&m);
    return NULL;
}

static void test_tiles_one_buffer(void **state)
{
    static shared sh;
    worker_mem m;
    dctvol_source src;
    uint16_t *acc = (uint16_t *)xmalloc((size_t)IMG * IMG * 4 * sizeof(uint16_t));
    uint8_t *img = (uint8_t *)xmalloc((size_t)IMG * IMG * 4);
    pthread_barrier_t start;
    unsigned v, i;
    (void)state;

    assert_int_equal(IMG % NTHREADS, 0);
    memset(&sh, 0, sizeof sh);
    phantom_init(&sh.ph);
    assert_int_equal(encode_phantom(&sh.ph, &sh.dcv, &sh.dcv_size), 0);
    sh.mem.data = sh.dcv;
    sh.mem.size = sh.dcv_size;
    mem_alloc(&m);
    src.ctx = &sh.mem;
    src.read = dctvol_mem_read;
    src.size = sh.mem.size;
    assert_int_equal(compute(&sh.ref, &m, &src, NULL, 0), 0); /* whole images, one thread */
    mem_free(&m);
    for (v = 0; v < NVIEWS; v++) {
        pthread_t th[NTHREADS];
        band b[NTHREADS];
        memset(img, 0, (size_t)IMG * IMG * 4);
        assert_int_equal(pthread_barrier_init(&start, NULL, NTHREADS), 0);
        for (i = 0; i < NTHREADS; i++) {
            b[i].mem = &sh.mem;
            b[i].acc = acc;
            b[i].img = img;
            b[i].id = i;
            b[i].view = v;
            b[i].start = &start;
            b[i].err = 0;
            assert_int_equal(pthread_create(&th[i], NULL, band_main, &b[i]), 0);
        }
        for (i = 0; i < NTHREADS; i++)
            assert_int_equal(pthread_join(th[i], NULL), 0);
        assert_int_equal(pthread_barrier_destroy(&start), 0);
        for (i = 0; i < NTHREADS; i++)
            assert_int_equal(b[i].err, 0);
        assert_memory_equal(img, sh.ref.img[v], (size_t)IMG * IMG * 4);
    }
    results_free(&sh.ref);
    free(sh.dcv);
    free(acc);
    free(img);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cold_start), /* must stay first: see the top of the file */
        cmocka_unit_test(test_shared_sources),
        cmocka_unit_test(test_tiles_one_buffer),
    };
    make_views();
    return cmocka_run_group_tests(tests, NULL, NULL);
}
