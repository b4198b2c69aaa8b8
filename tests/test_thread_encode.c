/*
 * test_thread_encode.c - the parallel encoder (dctvol_encode_mt,
 * lib/thread_encode.c) against the one-thread encoder (dctvol_encode,
 * whose files tests/test_golden.c pins by hash).
 *
 *  - Identity: for volumes of every type, several bit depths, scales,
 *    qbits, odd shapes (1x1x1 to several slabs of several macro-blocks,
 *    partial macro-blocks on every axis) and 1, 2, 3, 4, 7 and 64 threads
 *    (more than the macro-blocks), through the allocator, through a caller
 *    workspace and measure-only (no write): the file byte for byte and the
 *    statistics bit for bit (memcmp of the struct).
 *  - Workspace: dctvol_encoder_workspace_size_mt grows with X*Y and with
 *    the threads, not with Z; 0 threads is dctvol_cpu_count(); too small a
 *    workspace or a failing allocator: DCTVOL_E_NOMEM before any callback.
 *  - Faults, differential: read_slices, write and progress failing at
 *    their k-th call (an I/O error, a sticky one, a code the library does
 *    not know; progress cancels), every k from 1 to the calls of a clean
 *    run plus one, on volumes of 3 slabs, 1, 2, 3 and 4 threads; the same
 *    fault given to dctvol_encode. The results must agree: the same code,
 *    the same write calls (offset, length) and bytes written, the same
 *    progress values, the same read calls in the same order (the parallel
 *    encoder may have read one slab more, one call here, after
 *    dctvol_encode's last read, but never after a failed read); read_slices never runs
 *    twice at once, nor write/progress; every allocation freed; a clean
 *    run afterwards gives the file again. (No deadlock: every run ends.)
 * Prints the number of faults. Run under ThreadSanitizer by `make tsan`.
 * DCTVOL_TEST_QUICK=1 (the cross tests under qemu) tries 1 and 2 threads
 * and, of the failing calls, the first two, the middle one and the last.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "dctvol.h"
#include "dctvol_thread.h"
#include "thread.h"
#include "util.h"

/* ---- volumes ----------------------------------------------------------------------- */

typedef struct vcase {
    const char *name;
    enum vol_kind kind;
    uint32_t x, y, z;
    unsigned type, bits, qbits;
    double scale;
    int64_t param;
} vcase;

static const vcase cases[] = {
    {"phantom-u16b12-70x61x50", VOL_PHANTOM, 70, 61, 50, DCTVOL_U16, 12, 0, 1.0, 0},
    {"noise-u8-37x33x35-s0.5", VOL_NOISE, 37, 33, 35, DCTVOL_U8, 8, 0, 0.5, 3},
    {"smooth-i16b16-40x96x64-s2", VOL_SMOOTH, 40, 96, 64, DCTVOL_I16, 16, 0, 2.0, 0},
    {"checker-u16b16-33x1x40-q12-s8", VOL_CHECKER, 33, 1, 40, DCTVOL_U16, 16, 12, 8.0, 3},
    {"phantom-u8b5-7x13x2", VOL_PHANTOM, 7, 13, 2, DCTVOL_U8, 5, 0, 1.0, 0},
    {"const-u16b10-1x1x1", VOL_CONST, 1, 1, 1, DCTVOL_U16, 10, 0, 1.0, 700},
    {"ramp-i16b12-150x32x100-s0.25", VOL_RAMP, 150, 32, 100, DCTVOL_I16, 12, 0, 0.25, 0},
    {"impulse-u16b14-61x30x9", VOL_IMPULSE, 61, 30, 9, DCTVOL_U16, 14, 0, 1.0, 0},
    {"noise-u16b16-35x34x33-smin", VOL_NOISE, 35, 34, 33, DCTVOL_U16, 16, 0, 1.0 / 64, 9},
};

/* Host-order voxels of the storage type, for dctvol_mem_read_slices. */
static void *host_voxels(const tvol *t)
{
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    void *v = malloc(n * 2 + 1);
    assert_non_null(v);
    for (i = 0; i < n; i++) {
        if (t->type == DCTVOL_U8)
            ((uint8_t *)v)[i] = (uint8_t)t->v[i];
        else if (t->type == DCTVOL_U16)
            ((uint16_t *)v)[i] = (uint16_t)t->v[i];
        else
            ((int16_t *)v)[i] = (int16_t)t->v[i];
    }
    return v;
}

/* ---- callbacks that log, check exclusion and can fail ---------------------------------- */

#define FOREIGN_CODE (-1000)
#define MAXLOG 4096
enum { M_IO, M_STICKY, M_FOREIGN, M_NMODES };
static const char *const mode_name[M_NMODES] = {"I/O error", "sticky I/O error", "foreign code"};

typedef struct fio {
    dctvol_mem_volume v;
    dctvol_mem_writer w;
    dctvol__mutex mu;
    unsigned rcalls, wcalls, pcalls;
    unsigned rfail, wfail, pfail;   /* 1-based call that fails; 0 never */
    int mode;
    int rbusy, obusy, overlap;      /* read_slices / write+progress running; a violation */
    uint32_t rlog[MAXLOG][2];
    uint64_t wlog[MAXLOG][2];
    double plog[MAXLOG];
    unsigned alloc_calls, frees, live;
} fio;

static int fails(unsigned call, unsigned at, int mode)
{
    return at && (call == at || (mode == M_STICKY && call > at));
}

static int fault_code(int mode)
{
    return mode == M_FOREIGN ? FOREIGN_CODE : DCTVOL_E_IO;
}

static unsigned enter(fio *f, int *busy, unsigned *calls)
{
    unsigned n;
    dctvol__mutex_lock(&f->mu);
    if (*busy)
        f->overlap = 1;
    *busy = 1;
    n = ++*calls;
    dctvol__mutex_unlock(&f->mu);
    return n;
}

static void leave(fio *f, int *busy)
{
    dctvol__mutex_lock(&f->mu);
    *busy = 0;
    dctvol__mutex_unlock(&f->mu);
}

static int f_read(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    fio *f = (fio *)ctx;
    unsigned n = enter(f, &f->rbusy, &f->rcalls);
    int r;
    if (n <= MAXLOG) {
        f->rlog[n - 1][0] = z;
        f->rlog[n - 1][1] = nz;
    }
    r = fails(n, f->rfail, f->mode) ? fault_code(f->mode) : dctvol_mem_read_slices(&f->v, z, nz, dst);
    leave(f, &f->rbusy);
    return r;
}

static int f_write(void *ctx, uint64_t off, const void *src, size_t len)
{
    fio *f = (fio *)ctx;
    unsigned n = enter(f, &f->obusy, &f->wcalls);
    int r;
    if (n <= MAXLOG) {
        f->wlog[n - 1][0] = off;
        f->wlog[n - 1][1] = len;
    }
    r = fails(n, f->wfail, f->mode) ? fault_code(f->mode) : dctvol_mem_write(&f->w, off, src, len);
    leave(f, &f->obusy);
    return r;
}

static int f_progress(void *ctx, double frac)
{
    fio *f = (fio *)ctx;
    unsigned n = enter(f, &f->obusy, &f->pcalls);
    int r = f->pfail && n == f->pfail;
    if (n <= MAXLOG)
        f->plog[n - 1] = frac;
    leave(f, &f->obusy);
    return r;
}

static void *f_alloc(void *ctx, size_t n)
{
    fio *f = (fio *)ctx;
    void *p = malloc(n ? n : 1);
    f->alloc_calls++;
    if (p) {
        memset(p, 0xC3, n); /* not zeroed: the encoder must not rely on it */
        f->live++;
    }
    return p;
}

static void f_free(void *ctx, void *p)
{
    fio *f = (fio *)ctx;
    f->frees++;
    if (p) {
        f->live--;
        free(p);
    }
}

static void fio_init(fio *f, const tvol *t, const void *vox, size_t cap)
{
    memset(f, 0, sizeof *f);
    assert_int_equal(dctvol__mutex_init(&f->mu), 0);
    f->v.voxels = vox;
    memcpy(f->v.dims, t->dims, sizeof f->v.dims);
    f->v.type = t->type;
    f->w.capacity = cap;
    f->w.data = (uint8_t *)malloc(cap);
    assert_non_null(f->w.data);
}

static void fio_reset(fio *f)
{
    f->rcalls = f->wcalls = f->pcalls = 0;
    f->rbusy = f->obusy = f->overlap = 0;
    f->alloc_calls = f->frees = f->live = 0;
    f->w.size = 0;
    memset(f->w.data, 0x5A, f->w.capacity);
}

static void fio_free(fio *f)
{
    dctvol__mutex_destroy(&f->mu);
    free(f->w.data);
}

static void params_of(const tvol *t, const vcase *c, dctvol_enc_params *p)
{
    memset(p, 0, sizeof *p);
    memcpy(p->dims, t->dims, sizeof p->dims);
    p->type = t->type;
    p->bits = t->bits;
    p->qbits = c->qbits;
    p->scale = c->scale;
}

/* threads 0: dctvol_encode; else dctvol_encode_mt with that many. */
static int run_enc(const dctvol_enc_params *p, fio *f, unsigned threads, int measure, void *ws, size_t ws_size,
                   dctvol_enc_stats *st)
{
    dctvol_encoder_io io;
    memset(&io, 0, sizeof io);
    fio_reset(f);
    io.in_ctx = f;
    io.read_slices = f_read;
    io.out_ctx = f;
    io.write = measure ? NULL : f_write;
    io.progress_ctx = f;
    io.progress = f_progress;
    io.workspace = ws;
    io.workspace_size = ws_size;
    io.alloc.ctx = f;
    io.alloc.alloc = f_alloc;
    io.alloc.free = f_free;
    return threads ? dctvol_encode_mt(p, &io, threads, st) : dctvol_encode(p, &io, st);
}

/* ---- identity --------------------------------------------------------------------------- */

static void test_identity(void **state)
{
    static const unsigned threads[] = {1, 2, 3, 4, 7, 64};
    unsigned c, k, runs = 0;
    (void)state;
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const vcase *vc = &cases[c];
        tvol t;
        void *vox;
        fio ref, f;
        dctvol_enc_params p;
        dctvol_enc_stats rst, rst_m, st;
        size_t ref_size;
        uint8_t *ref_file;
        tvol_make(&t, vc->kind, vc->x, vc->y, vc->z, vc->type, vc->bits, vc->param);
        t.qbits = vc->qbits;
        vox = host_voxels(&t);
        params_of(&t, vc, &p);
        fio_init(&ref, &t, vox, (size_t)dctvol_compress_bound(&p));
        fio_init(&f, &t, vox, (size_t)dctvol_compress_bound(&p));
        assert_int_equal(run_enc(&p, &ref, 0, 0, NULL, 0, &rst), 0);
        ref_size = ref.w.size;
        assert_int_equal(ref_size, rst.file_size);
        ref_file = (uint8_t *)malloc(ref_size);
        assert_non_null(ref_file);
        memcpy(ref_file, ref.w.data, ref_size);
        assert_int_equal(run_enc(&p, &ref, 0, 1, NULL, 0, &rst_m), 0);
        for (k = 0; k < sizeof threads / sizeof threads[0]; k++) {
            size_t need = dctvol_encoder_workspace_size_mt(&p, threads[k]);
            void *ws = malloc(need);
            int how;
            assert_non_null(ws);
            for (how = 0; how < 3; how++) { /* allocator, caller workspace, measure only */
                int r = run_enc(&p, &f, threads[k], how == 2, how == 1 ? ws : NULL, how == 1 ? need : 0, &st);
                if (r || (how < 2 && (f.w.size != ref_size || memcmp(f.w.data, ref_file, ref_size) != 0)) ||
                    memcmp(&st, how == 2 ? &rst_m : &rst, sizeof st) != 0 || f.overlap || f.live ||
                    f.alloc_calls != (how == 1 ? 0u : 1u))
                    fail_msg("%s, %u threads, %s: %s, %zu bytes (want %zu), %s, overlap %d, %u live", vc->name,
                             threads[k], how == 0 ? "allocator" : how == 1 ? "workspace" : "measure only",
                             dctvol_strerror(r), f.w.size, ref_size,
                             memcmp(&st, how == 2 ? &rst_m : &rst, sizeof st) ? "stats differ" : "same stats",
                             f.overlap, f.live);
                runs++;
            }
            free(ws);
        }
        free(ref_file);
        fio_free(&ref);
        fio_free(&f);
        free(vox);
        tvol_free(&t);
    }
    print_message("identity: %u parallel encodes, each the same file and statistics as dctvol_encode\n", runs);
}

/* ---- workspace and parameters ------------------------------------------------------------ */

static void test_workspace(void **state)
{
    dctvol_enc_params p;
    tvol t;
    void *vox, *ws;
    fio f;
    size_t a, b, c, d;
    const vcase vc = {"ws", VOL_PHANTOM, 40, 33, 70, DCTVOL_U16, 12, 0, 1.0, 0};
    (void)state;
    memset(&p, 0, sizeof p);
    p.dims[0] = 40;
    p.dims[1] = 33;
    p.dims[2] = 70;
    p.type = DCTVOL_U16;
    a = dctvol_encoder_workspace_size_mt(&p, 1);
    b = dctvol_encoder_workspace_size_mt(&p, 2);
    assert_true(a > 0 && b > a);
    assert_true(a > dctvol_encoder_workspace_size(&p));
    assert_int_equal(dctvol_encoder_workspace_size_mt(&p, 0), dctvol_encoder_workspace_size_mt(&p, dctvol_cpu_count()));
    p.dims[2] = 7000;
    assert_int_equal(dctvol_encoder_workspace_size_mt(&p, 2), b); /* not with Z */
    p.dims[0] = 80;
    c = dctvol_encoder_workspace_size_mt(&p, 2);
    assert_true(c > b + 2 * 2 * 32 * 40 * 33 - 1); /* two slabs of 32 slices, int16, grow with X */
    d = dctvol_encoder_workspace_size_mt(&p, 1000); /* clamped to 256 threads */
    assert_int_equal(d, dctvol_encoder_workspace_size_mt(&p, 256));
    p.type = 9;
    assert_int_equal(dctvol_encoder_workspace_size_mt(&p, 2), 0);
    assert_int_equal(dctvol_encoder_workspace_size_mt(NULL, 2), 0);

    /* too small a workspace, no allocator, bad parameters: nothing called */
    tvol_make(&t, vc.kind, vc.x, vc.y, vc.z, vc.type, vc.bits, 0);
    vox = host_voxels(&t);
    params_of(&t, &vc, &p);
    fio_init(&f, &t, vox, (size_t)dctvol_compress_bound(&p));
    a = dctvol_encoder_workspace_size_mt(&p, 3);
    ws = malloc(a);
    assert_int_equal(run_enc(&p, &f, 3, 0, ws, a - 1, NULL), DCTVOL_E_NOMEM);
    assert_int_equal(f.rcalls + f.wcalls + f.pcalls, 0);
    {
        dctvol_encoder_io io;
        memset(&io, 0, sizeof io);
        io.read_slices = f_read;
        io.in_ctx = &f;
        assert_int_equal(dctvol_encode_mt(&p, &io, 2, NULL), DCTVOL_E_ARG); /* neither workspace nor allocator */
        assert_int_equal(dctvol_encode_mt(&p, NULL, 2, NULL), DCTVOL_E_ARG);
        assert_int_equal(dctvol_encode_mt(NULL, &io, 2, NULL), DCTVOL_E_ARG);
        p.scale = 1e9;
        assert_int_equal(dctvol_encode_mt(&p, &io, 2, NULL), DCTVOL_E_SCALE);
        p.scale = 1;
    }
    /* the exact size is enough; 0 threads (the CPUs) works */
    assert_int_equal(run_enc(&p, &f, 3, 0, ws, a, NULL), 0);
    assert_int_equal(run_enc(&p, &f, 0 + dctvol_cpu_count(), 0, NULL, 0, NULL), 0);
    {
        dctvol_encoder_io io;
        dctvol_enc_stats s1, s2;
        memset(&io, 0, sizeof io);
        fio_reset(&f);
        io.in_ctx = &f;
        io.read_slices = f_read;
        io.alloc.ctx = &f;
        io.alloc.alloc = f_alloc;
        io.alloc.free = f_free;
        assert_int_equal(dctvol_encode_mt(&p, &io, 0, &s1), 0);
        assert_int_equal(dctvol_encode(&p, &io, &s2), 0);
        assert_memory_equal(&s1, &s2, sizeof s1);
    }
    free(ws);
    fio_free(&f);
    free(vox);
    tvol_free(&t);
    assert_true(dctvol_cpu_count() >= 1);
    assert_true(dctvol_threads_available() == 0 || dctvol_threads_available() == 1);
}

/* ---- faults, against dctvol_encode --------------------------------------------------------- */

enum { C_READ, C_WRITE, C_PROGRESS, C_READ_MEASURE, C_N };
static const char *const cat_name[C_N] = {"read_slices", "write", "progress", "read_slices (measure only)"};

static unsigned g_faults, g_bad;

#define CHECK(cond, ...)                     \
    do {                                     \
        if (!(cond)) {                       \
            if (g_bad++ < 20)                \
                print_message(__VA_ARGS__);  \
        }                                    \
    } while (0)

static void arm(fio *f, int cat, unsigned k, int mode)
{
    f->rfail = cat == C_READ || cat == C_READ_MEASURE ? k : 0;
    f->wfail = cat == C_WRITE ? k : 0;
    f->pfail = cat == C_PROGRESS ? k : 0;
    f->mode = mode;
}

static unsigned calls_of(const fio *f, int cat)
{
    return cat == C_WRITE ? f->wcalls : cat == C_PROGRESS ? f->pcalls : f->rcalls;
}

/* The parallel run b against the one-thread run a of the same fault. */
static void compare(const char *name, const char *what, unsigned threads, int ra, const fio *a, int rb, const fio *b)
{
    unsigned n;
    CHECK(ra == rb, "%s: %s, %u threads: %d (%s), dctvol_encode %d (%s)\n", name, what, threads, rb,
          dctvol_strerror(rb), ra, dctvol_strerror(ra));
    CHECK(a->wcalls == b->wcalls && memcmp(a->wlog, b->wlog, sizeof a->wlog[0] * (a->wcalls < MAXLOG ? a->wcalls : MAXLOG)) == 0,
          "%s: %s, %u threads: write calls differ (%u, dctvol_encode %u)\n", name, what, threads, b->wcalls, a->wcalls);
    CHECK(a->w.size == b->w.size && memcmp(a->w.data, b->w.data, a->w.capacity) == 0,
          "%s: %s, %u threads: bytes written differ\n", name, what, threads);
    CHECK(a->pcalls == b->pcalls && memcmp(a->plog, b->plog, sizeof a->plog[0] * (a->pcalls < MAXLOG ? a->pcalls : MAXLOG)) == 0,
          "%s: %s, %u threads: progress calls differ (%u, dctvol_encode %u)\n", name, what, threads, b->pcalls, a->pcalls);
    n = a->rcalls < MAXLOG ? a->rcalls : MAXLOG;
    CHECK(b->rcalls >= a->rcalls && b->rcalls <= a->rcalls + 1 && memcmp(a->rlog, b->rlog, sizeof a->rlog[0] * n) == 0,
          "%s: %s, %u threads: read calls %u, dctvol_encode %u (or another order)\n", name, what, threads, b->rcalls,
          a->rcalls);
    CHECK(!b->overlap, "%s: %s, %u threads: two read_slices or two write/progress calls at once\n", name, what, threads);
    CHECK(b->live == 0 && b->frees == b->alloc_calls && b->alloc_calls == 1, "%s: %s, %u threads: %u allocations, %u frees\n",
          name, what, threads, b->alloc_calls, b->frees);
}

/* DCTVOL_TEST_QUICK (the cross tests under qemu): fewer calls and threads. */
static int quick(void)
{
    const char *q = getenv("DCTVOL_TEST_QUICK");
    return q && q[0] && strcmp(q, "0") != 0;
}

static void test_faults(void **state)
{
    static const vcase fx[] = {
        {"phantom-u16b12-40x33x70", VOL_PHANTOM, 40, 33, 70, DCTVOL_U16, 12, 0, 1.0, 0},  /* 4 a slab, 3 slabs */
        {"noise-u8-20x12x70", VOL_NOISE, 20, 12, 70, DCTVOL_U8, 8, 0, 1.0, 5},            /* 1 a slab */
        {"smooth-i16b12-70x61x33", VOL_SMOOTH, 70, 61, 33, DCTVOL_I16, 12, 0, 2.0, 0},    /* 6 a slab, 2 slabs */
    };
    static const unsigned threads[] = {1, 2, 3, 4};
    unsigned c, before = g_faults, nthreads = quick() ? 2 : 4;
    (void)state;
    for (c = 0; c < sizeof fx / sizeof fx[0]; c++) {
        tvol t;
        void *vox;
        fio a, b;
        dctvol_enc_params p;
        uint8_t *ref;
        size_t ref_size;
        int cat;
        tvol_make(&t, fx[c].kind, fx[c].x, fx[c].y, fx[c].z, fx[c].type, fx[c].bits, fx[c].param);
        vox = host_voxels(&t);
        params_of(&t, &fx[c], &p);
        fio_init(&a, &t, vox, (size_t)dctvol_compress_bound(&p));
        fio_init(&b, &t, vox, (size_t)dctvol_compress_bound(&p));
        arm(&a, C_READ, 0, M_IO);
        assert_int_equal(run_enc(&p, &a, 0, 0, NULL, 0, NULL), 0);
        ref_size = a.w.size;
        ref = (uint8_t *)malloc(ref_size);
        memcpy(ref, a.w.data, ref_size);
        for (cat = 0; cat < C_N; cat++) {
            unsigned n, k, ti;
            int mode;
            arm(&a, cat, 0, M_IO);
            assert_int_equal(run_enc(&p, &a, 0, cat == C_READ_MEASURE, NULL, 0, NULL), 0);
            n = calls_of(&a, cat);
            assert_true(n > 0);
            for (mode = 0; mode < M_NMODES; mode++) {
                if (cat == C_PROGRESS && mode > 0)
                    break; /* one way to cancel */
                for (k = 1; k <= n + 1; k++) {
                    char what[96];
                    int ra, rb;
                    if (quick() && k > 2 && k != n / 2 && k < n)
                        continue;
                    snprintf(what, sizeof what, "%s %s at call %u of %u", cat_name[cat], mode_name[mode], k, n);
                    arm(&a, cat, k, mode);
                    ra = run_enc(&p, &a, 0, cat == C_READ_MEASURE, NULL, 0, NULL);
                    CHECK(k > n ? ra == 0 : ra != 0, "%s: %s: dctvol_encode gave %d\n", fx[c].name, what, ra);
                    for (ti = 0; ti < nthreads; ti++) {
                        arm(&b, cat, k, mode);
                        rb = run_enc(&p, &b, threads[ti], cat == C_READ_MEASURE, NULL, 0, NULL);
                        compare(fx[c].name, what, threads[ti], ra, &a, rb, &b);
                        if (k <= n && mode != M_STICKY)
                            CHECK(calls_of(&b, cat) == k, "%s: %s, %u threads: %u calls after the failure\n",
                                  fx[c].name, what, threads[ti], calls_of(&b, cat) - k);
                        if (cat == C_READ || cat == C_READ_MEASURE)
                            CHECK(b.rcalls == a.rcalls, "%s: %s, %u threads: %u reads, dctvol_encode %u\n", fx[c].name,
                                  what, threads[ti], b.rcalls, a.rcalls);
                        g_faults++;
                    }
                }
            }
        }
        /* and clean again: the same file */
        arm(&b, C_READ, 0, M_IO);
        assert_int_equal(run_enc(&p, &b, 4, 0, NULL, 0, NULL), 0);
        assert_int_equal(b.w.size, ref_size);
        assert_memory_equal(b.w.data, ref, ref_size);
        free(ref);
        fio_free(&a);
        fio_free(&b);
        free(vox);
        tvol_free(&t);
    }
    print_message("faults: %u parallel runs with a failing callback, each as dctvol_encode with the same fault\n",
                  g_faults - before);
    assert_int_equal(g_bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_workspace),
        cmocka_unit_test(test_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
