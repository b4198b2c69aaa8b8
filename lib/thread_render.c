/*
 * thread_render.c - the decoder and the renderer on several threads
 * (dctvol_thread.h: dctvol_pool_*), with the pictures of one thread.
 *
 * Decoding (dctvol_pool_decode): macro-blocks are handed out one at a time
 * from a counter; each worker decodes into its own buffer and calls the
 * caller's put. Nothing is ordered, nothing is shared but the counter.
 *
 * Rendering (dctvol_pool_render). A pixel's colour is the front-to-back
 * composite of the segments of its ray in the macro-blocks it crosses, in
 * the order dctvol_render_order_at gives; the composite of one segment
 * reads and writes the pixel (rounding to the 16-bit accumulation buffer
 * between macro-blocks), so the order must be kept per pixel to keep the
 * bits. The workers take macro-blocks in that order from a counter. A
 * worker first computes its macro-block's footprint (geometry only) and
 * publishes it in screen tiles (TILE x TILE pixels of the caller's tile);
 * then it reads, decodes and classifies the macro-block, which depends on
 * no other; then it traces the segments one screen tile at a time, a tile
 * only when no macro-block earlier in the order that is still in flight
 * covers it and has not traced it yet ("blocked"). Macro-blocks not in
 * flight are either done or later, and later ones wait for this one, so
 * every pixel sees its segments in the single-thread order, and the
 * accumulation buffer ends bit-identical. The earliest macro-block in
 * flight is never blocked, so the job cannot deadlock; with one worker it
 * is the single-thread loop.
 *
 * Taking ahead: a worker has two slots (a renderer state and a macro-block
 * in flight each). When every tile its macro-block still has to trace is
 * blocked and the other slot is empty, it takes the next macro-block of
 * the order into the other slot (footprint, culling without waiting,
 * decoding, classification) instead of waiting, then goes back to the
 * first; it traces the later one when the first is done. Its own earlier
 * slot is then one of the macro-blocks the later one waits for, which it
 * never waits on while culling (it would wait for itself). The earliest
 * macro-block in flight still never waits, and its worker traces it as
 * soon as a take-ahead in progress ends. Measured: 2 workers 1.82-2.00x
 * one on every configuration of make bench-render (1.25-1.98x without).
 *
 * MIP keeps the largest sample of each pixel, which does not depend on the
 * order, so there a tile waits only while another worker is tracing it.
 *
 * Early termination: before decoding, a worker skips its macro-block when
 * every pixel of the footprint whose ray meets it has terminated, as the
 * one-thread renderer does. Tiles an earlier macro-block is still busy
 * with are not final; when every other tile (one at least) has terminated,
 * the worker waits for the busy ones and tests them too, so that it culls
 * what one thread culls rather than decoding it. The picture never
 * depends on this; the counters then match one thread's in the common
 * case (and the MIP "already covered" skipping is left out: it would read
 * busy pixels).
 *
 * Memory: per worker two renderers, a decoder (or nothing for raw volumes),
 * and for rendering two bytes per screen tile of the frame, from the pool's
 * allocator. The cache, when given, is shared under its own mutex.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>

#include "dctvol_thread.h"
#include "internal.h"
#include "render_internal.h"
#include "thread.h"

#define POOL_MAGIC 0x4c4f4f50u /* "POOL" */
#define TILE 16                /* screen tile edge, pixels */
#define MAX_TILES 65536        /* more screen tiles than this: larger tiles */
#define NOK UINT32_MAX

/* A macro-block in flight and the renderer that holds it classified. */
typedef struct slot {
    dctvol_renderer r;
    dctvol__rect rc;                /* the pixels it has segments for */
    uint32_t k;                     /* its place in the order, NOK if none */
    int32_t tx0, tx1, ty0, ty1;     /* its screen tiles (empty: tx0 > tx1) */
    uint8_t *done;                  /* per screen tile of the frame: traced by it */
    int32_t cur;                    /* MIP: the screen tile it is tracing, -1 if none */
} slot;

/* A worker: two slots, so that while the earlier macro-block waits for
 * screen tiles it can read and classify the next one into the other. */
typedef struct wstate {
    slot s[2];
    dctvol_decoder dec;
    dctvol_decoded dd;              /* format 2: the decoded volume over dec */
    uint16_t vox[DCTVOL_MB_VOXELS]; /* dctvol_pool_decode's buffer */
} wstate;

struct dctvol_pool {
    uint32_t magic;
    unsigned n;
    int raw;
    dctvol_source src;
    dctvol_raw_volume rawv;
    dctvol_info info;
    dctvol_allocator alloc;
    void *block;          /* the allocation that holds it all */
    wstate *w;            /* n workers */
    uint32_t error_mb;
    dctvol_residual res;  /* dctvol_pool_set_residual: present 0 decodes the lossy layer */
    int f2;               /* a format 2 file: rendered from the workers' dctvol_decoded */
    void *f2mem;          /* their slots, dctvol_decoded_slots each */
};

static void *default_alloc(void *ctx, size_t size)
{
    (void)ctx;
    return malloc(size);
}

static void default_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

void dctvol_pool_free(dctvol_pool *p)
{
    if (!p || p->magic != POOL_MAGIC)
        return;
    p->magic = 0;
    if (p->f2mem)
        p->alloc.free(p->alloc.ctx, p->f2mem);
    p->alloc.free(p->alloc.ctx, p->block);
}

int dctvol_pool_new(dctvol_pool **out, const dctvol_source *src, const dctvol_raw_volume *raw, unsigned threads,
                    const dctvol_allocator *alloc)
{
    dctvol_allocator a;
    dctvol_pool *p;
    uint8_t *block;
    size_t head;
    unsigned i;
    int err = 0;
    if (!out || (!src) == (!raw) || (alloc && (!alloc->alloc || !alloc->free)))
        return DCTVOL_E_ARG;
    *out = NULL;
    if (alloc) {
        a = *alloc;
    } else {
        a.ctx = NULL;
        a.alloc = default_alloc;
        a.free = default_free;
    }
    if (threads == 0)
        threads = dctvol_cpu_count();
    if (!dctvol_threads_available())
        threads = 1;
    if (threads > DCTVOL__MAX_THREADS)
        threads = DCTVOL__MAX_THREADS;
    /* one block: the pool, then the workers' states (aligned to 64) */
    head = (sizeof *p + 63) / 64 * 64;
    if ((block = (uint8_t *)a.alloc(a.ctx, head + threads * sizeof(wstate) + 64)) == NULL)
        return DCTVOL_E_NOMEM;
    p = (dctvol_pool *)(void *)(block + (64 - (uintptr_t)block % 64) % 64);
    memset(p, 0, head + threads * sizeof(wstate));
    p->magic = POOL_MAGIC;
    p->alloc = a;
    p->block = block;
    p->error_mb = UINT32_MAX;
    p->raw = raw != NULL;
    p->w = (wstate *)(void *)((uint8_t *)p + head);
    p->n = threads;
    if (raw) {
        p->rawv = *raw;
        err = dctvol_raw_info(raw, &p->info);
    } else {
        p->src = *src;
    }
    if (!raw) {
        /* read the header and tables once: a worker's decoder is a copy of
         * the first (the state holds no pointers into itself), so a remote
         * source sees one open, not one per worker */
        err = dctvol_decoder_open(&p->w[0].dec, &p->src, NULL);
        if (!err)
            err = dctvol_decoder_info(&p->w[0].dec, &p->info);
        for (i = 1; i < threads && !err; i++)
            p->w[i].dec = p->w[0].dec;
        if (!err && dctvol_info_overlap(&p->info) == 0) {
            /* format 2: each worker renders from its own decoded volume */
            const size_t each = (size_t)dctvol_decoded_slots(&p->info) * DCTVOL_DECODED_SLOT;
            uint8_t *m16 = NULL;
            p->f2 = 1;
            if ((p->f2mem = a.alloc(a.ctx, each * threads + 16)) == NULL)
                err = DCTVOL_E_NOMEM;
            else
                m16 = (uint8_t *)p->f2mem + (16 - (uintptr_t)p->f2mem % 16) % 16;
            for (i = 0; i < threads && !err; i++)
                err = dctvol_decoded_init(&p->w[i].dd, &p->w[i].dec, NULL, m16 + each * i, each);
        }
    }
    if (err) {
        dctvol_pool_free(p);
        return err;
    }
    *out = p;
    return 0;
}

static int pool_ok(const dctvol_pool *p)
{
    return p && p->magic == POOL_MAGIC;
}

unsigned dctvol_pool_threads(const dctvol_pool *p)
{
    return pool_ok(p) ? p->n : 0;
}

int dctvol_pool_set_idct(dctvol_pool *p, unsigned kind)
{
    unsigned i;
    int err = 0;
    if (!pool_ok(p) || p->raw)
        return DCTVOL_E_ARG;
    for (i = 0; i < p->n && !err; i++)
        err = dctvol_decoder_set_idct(&p->w[i].dec, kind);
    return err;
}

int dctvol_pool_set_residual(dctvol_pool *p, const dctvol_residual *res)
{
    if (!pool_ok(p) || p->raw)
        return DCTVOL_E_ARG;
    if (res)
        p->res = *res;
    else
        memset(&p->res, 0, sizeof p->res);
    return 0;
}

uint32_t dctvol_pool_error_mb(const dctvol_pool *p)
{
    return pool_ok(p) ? p->error_mb : UINT32_MAX;
}

/* ---- decoding ---------------------------------------------------------------------- */

typedef struct decode_job {
    dctvol_pool *p;
    dctvol__mutex mu;
    uint32_t next, end;
    int err;
    uint32_t err_mb;
    dctvol_mb_put_fn put;
    void *ctx;
} decode_job;

static void decode_worker(void *ctx, unsigned wi)
{
    decode_job *j = (decode_job *)ctx;
    wstate *w = &j->p->w[wi];
    for (;;) {
        dctvol_mb_info mi;
        uint32_t mb;
        int err;
        dctvol__mutex_lock(&j->mu);
        if (j->err || j->next >= j->end) {
            dctvol__mutex_unlock(&j->mu);
            return;
        }
        mb = j->next++;
        dctvol__mutex_unlock(&j->mu);
        err = dctvol_mb_info_get(&w->dec, mb, &mi);
        if (!err)
            err = j->p->res.present ? dctvol_decode_mb_exact(&w->dec, &j->p->res, mb, w->vox, sizeof w->vox)
                                    : dctvol_decode_mb(&w->dec, mb, w->vox, sizeof w->vox);
        if (err) {
            dctvol__mutex_lock(&j->mu);
            if (!j->err) {
                j->err = err;
                j->err_mb = dctvol_decoder_error_mb(&w->dec);
            }
            dctvol__mutex_unlock(&j->mu);
            return;
        }
        if ((err = j->put(j->ctx, mb, &mi, w->vox)) != 0) {
            dctvol__mutex_lock(&j->mu);
            if (!j->err) {
                j->err = err;
                j->err_mb = mb;
            }
            dctvol__mutex_unlock(&j->mu);
            return;
        }
    }
}

int dctvol_pool_decode(dctvol_pool *p, uint32_t first, uint32_t count, dctvol_mb_put_fn put, void *ctx)
{
    decode_job j;
    int err;
    if (!pool_ok(p) || p->raw || !put || first > p->info.mb_total || count > p->info.mb_total - first)
        return DCTVOL_E_ARG;
    p->error_mb = UINT32_MAX;
    memset(&j, 0, sizeof j);
    if ((err = dctvol__mutex_init(&j.mu)) != 0)
        return err;
    j.p = p;
    j.next = first;
    j.end = first + count;
    j.put = put;
    j.ctx = ctx;
    j.err_mb = UINT32_MAX;
    (void)dctvol__run(count < p->n ? (count ? count : 1) : p->n, decode_worker, &j);
    dctvol__mutex_destroy(&j.mu);
    if (j.err)
        p->error_mb = j.err_mb;
    return j.err;
}

/* ---- rendering -------------------------------------------------------------------- */

typedef struct render_job {
    dctvol_pool *p;
    dctvol_tile *tile;
    dctvol_mb_cache *cache;
    dctvol__mutex mu, cache_mu;
    dctvol__cond cv;
    uint32_t next, total;
    int32_t tile_px;            /* screen tile edge */
    int32_t ntx, nty;           /* screen tiles across and down */
    int mip;                    /* MIP: the order of macro-blocks on a pixel does not matter */
    int err;
    uint32_t err_mb;
} render_job;

static void cache_lock(void *ctx)
{
    dctvol__mutex_lock((dctvol__mutex *)ctx);
}

static void cache_unlock(void *ctx)
{
    dctvol__mutex_unlock((dctvol__mutex *)ctx);
}

/*
 * Under j->mu: 1 if screen tile (tx, ty) waits for a macro-block before k.
 * MIP keeps the largest value of the samples on a pixel, whatever their
 * order: there a tile waits only while another slot is tracing it.
 */
static int blocked(const render_job *j, uint32_t k, int32_t tx, int32_t ty)
{
    unsigned i, h;
    if (j->mip) {
        const int32_t t = ty * j->ntx + tx;
        for (i = 0; i < j->p->n; i++)
            for (h = 0; h < 2; h++)
                if (j->p->w[i].s[h].k != k && j->p->w[i].s[h].cur == t)
                    return 1;
        return 0;
    }
    for (i = 0; i < j->p->n; i++)
        for (h = 0; h < 2; h++) {
            const slot *o = &j->p->w[i].s[h];
            if (o->k != NOK && o->k < k && tx >= o->tx0 && tx <= o->tx1 && ty >= o->ty0 && ty <= o->ty1 &&
                !o->done[ty * j->ntx + tx])
                return 1;
        }
    return 0;
}

/* The pixels of screen tile (tx, ty) within rc. */
static dctvol__rect tile_rect(const render_job *j, int32_t tx, int32_t ty, const dctvol__rect *rc)
{
    dctvol__rect s;
    const int32_t x0 = (int32_t)j->tile->x0 + tx * j->tile_px, y0 = (int32_t)j->tile->y0 + ty * j->tile_px;
    s.x0 = x0 > rc->x0 ? x0 : rc->x0;
    s.y0 = y0 > rc->y0 ? y0 : rc->y0;
    s.x1 = x0 + j->tile_px - 1 < rc->x1 ? x0 + j->tile_px - 1 : rc->x1;
    s.y1 = y0 + j->tile_px - 1 < rc->y1 ? y0 + j->tile_px - 1 : rc->y1;
    return s;
}

/* Publish the screen tiles of rc for slot s, none traced (under j->mu). */
static void set_tiles(const render_job *j, slot *s, const dctvol__rect *rc)
{
    int32_t tx, ty;
    s->tx0 = (rc->x0 - (int32_t)j->tile->x0) / j->tile_px;
    s->tx1 = (rc->x1 - (int32_t)j->tile->x0) / j->tile_px;
    s->ty0 = (rc->y0 - (int32_t)j->tile->y0) / j->tile_px;
    s->ty1 = (rc->y1 - (int32_t)j->tile->y0) / j->tile_px;
    for (ty = s->ty0; ty <= s->ty1; ty++)
        for (tx = s->tx0; tx <= s->tx1; tx++)
            s->done[ty * j->ntx + tx] = 0;
}

/* Leave the macro-block in flight: nothing waits for it any more. */
static void finish_mb(render_job *j, slot *s)
{
    dctvol__mutex_lock(&j->mu);
    s->k = NOK;
    dctvol__cond_broadcast(&j->cv);
    dctvol__mutex_unlock(&j->mu);
}

static void fail(render_job *j, slot *s, int err, uint32_t mb)
{
    dctvol__mutex_lock(&j->mu);
    if (!j->err) {
        j->err = err;
        j->err_mb = mb;
    }
    s->k = NOK;
    dctvol__cond_broadcast(&j->cv);
    dctvol__mutex_unlock(&j->mu);
}

/* blocked() for slot sl's tile (tx, ty), taking j->mu. */
static int tile_busy(render_job *j, const slot *sl, int32_t tx, int32_t ty)
{
    int busy;
    dctvol__mutex_lock(&j->mu);
    busy = blocked(j, sl->k, tx, ty);
    dctvol__mutex_unlock(&j->mu);
    return busy;
}

/*
 * Composite: 1 if every pixel of rc whose ray meets the macro-block has
 * terminated. Screen tiles that an earlier macro-block is still busy with
 * are not final: when every other tile (one at least) has terminated, wait for those
 * (earlier macro-blocks never wait for this one) and test them too, so
 * that the workers cull what one thread culls instead of decoding it. A
 * slot taken ahead (may_wait 0) does not wait: the busy tiles may be its
 * own worker's other slot's.
 */
static int terminated(render_job *j, slot *sl, const dctvol__rect *rc, int may_wait)
{
    int32_t tx, ty;
    int nbusy = 0, err;
    for (ty = sl->ty0; ty <= sl->ty1; ty++)
        for (tx = sl->tx0; tx <= sl->tx1; tx++) {
            dctvol__rect s = tile_rect(j, tx, ty, rc);
            if (tile_busy(j, sl, tx, ty))
                nbusy++;
            else if (!dctvol__all_terminated(&sl->r, j->tile, &s))
                return 0;
        }
    if (nbusy == 0)
        return 1;
    if (!may_wait || nbusy == (sl->tx1 - sl->tx0 + 1) * (sl->ty1 - sl->ty0 + 1))
        return 0; /* nothing known: do not wait */
    dctvol__mutex_lock(&j->mu);
    for (;;) {
        int any = 0;
        for (ty = sl->ty0; ty <= sl->ty1 && !any; ty++)
            for (tx = sl->tx0; tx <= sl->tx1 && !any; tx++)
                any = blocked(j, sl->k, tx, ty);
        if (!any || j->err)
            break;
        dctvol__cond_wait(&j->cv, &j->mu);
    }
    err = j->err;
    dctvol__mutex_unlock(&j->mu);
    if (err)
        return 0;
    for (ty = sl->ty0; ty <= sl->ty1; ty++)
        for (tx = sl->tx0; tx <= sl->tx1; tx++) {
            dctvol__rect s = tile_rect(j, tx, ty, rc);
            if (!dctvol__all_terminated(&sl->r, j->tile, &s))
                return 0;
        }
    return 1;
}

/* Composite: the pixels of rc whose rays may still take samples, for
 * classification (dctvol__live_rows): read in the tiles no earlier
 * macro-block is busy with, the busy ones taken as live. */
static void live_pixels(render_job *j, slot *sl, const dctvol__rect *rc, dctvol__live *lv)
{
    int32_t tx, ty;
    dctvol__live_init(lv, rc);
    for (ty = sl->ty0; ty <= sl->ty1; ty++)
        for (tx = sl->tx0; tx <= sl->tx1; tx++) {
            dctvol__rect s = tile_rect(j, tx, ty, rc);
            if (tile_busy(j, sl, tx, ty))
                dctvol__live_mark(lv, &s);
            else
                dctvol__live_scan(lv, &sl->r, j->tile, &s);
        }
}

/*
 * Take the next macro-block of the order that has segments to trace into
 * slot s: footprint and publication, culling, reading, decoding and
 * classification. 1 when s holds one, 0 when none is left or on an error.
 */
static int take(render_job *j, wstate *w, slot *s, int may_wait)
{
    dctvol_pool *p = j->p;
    dctvol_renderer *r = &s->r;
    for (;;) {
        dctvol__live lv;
        const dctvol__live *lvp = NULL;
        uint32_t k, mb;
        int n;
        dctvol__mutex_lock(&j->mu);
        if (j->err || j->next >= j->total) {
            dctvol__mutex_unlock(&j->mu);
            return 0;
        }
        k = j->next++;
        mb = dctvol_render_order_at(r, k);
        /* the footprint, from the geometry alone, before anyone can look */
        r->lvl = p->raw || p->f2 ? 0 : r->lod;
        dctvol__mb_setup(r, mb);
        if (!dctvol__footprint(r, j->tile, &s->rc)) {
            r->stats.mb_culled++;
            dctvol__mutex_unlock(&j->mu);
            continue;
        }
        s->k = k;
        set_tiles(j, s, &s->rc);
        dctvol__mutex_unlock(&j->mu);
        if (r->mode == DCTVOL_MODE_COMPOSITE) {
            if (terminated(j, s, &s->rc, may_wait)) {
                r->stats.mb_culled++;
                finish_mb(j, s);
                continue;
            }
            if (r->term16 <= 65535) {
                live_pixels(j, s, &s->rc, &lv);
                lvp = &lv;
            }
        }
        n = p->raw  ? dctvol__mb_prepare_raw(r, &p->rawv, mb, j->tile, 0, lvp, &s->rc)
            : p->f2 ? dctvol__mb_prepare_decoded(r, &w->dd, mb, j->tile, 0, lvp, &s->rc)
                    : dctvol__mb_prepare(r, &w->dec, j->cache, mb, j->tile, 0, lvp, &s->rc);
        if (n < 0) {
            fail(j, s, n, p->raw ? mb : dctvol_decoder_error_mb(&w->dec));
            return 0;
        }
        if (n == 0) {
            finish_mb(j, s);
            continue;
        }
        /* classification narrowed rc: publish the tiles it still has */
        dctvol__mutex_lock(&j->mu);
        set_tiles(j, s, &s->rc);
        dctvol__cond_broadcast(&j->cv);
        dctvol__mutex_unlock(&j->mu);
        return 1;
    }
}

/*
 * Trace the classified macro-block of slot s a screen tile at a time, each
 * when it is not blocked. When every tile left is blocked and the other
 * slot is empty, take the next macro-block into it instead of waiting.
 */
static void trace(render_job *j, wstate *w, slot *s, slot *other)
{
    int32_t left, tx, ty;
    int ahead = 1;
    dctvol__mutex_lock(&j->mu);
    left = (s->tx1 - s->tx0 + 1) * (s->ty1 - s->ty0 + 1);
    while (left > 0 && !j->err) {
        int any = 0;
        for (ty = s->ty0; ty <= s->ty1; ty++)
            for (tx = s->tx0; tx <= s->tx1; tx++) {
                dctvol__rect t;
                if (s->done[ty * j->ntx + tx] || blocked(j, s->k, tx, ty))
                    continue;
                s->cur = ty * j->ntx + tx;
                dctvol__mutex_unlock(&j->mu);
                t = tile_rect(j, tx, ty, &s->rc);
                if (t.x0 <= t.x1 && t.y0 <= t.y1)
                    dctvol__mb_segments(&s->r, j->tile, &t);
                dctvol__mutex_lock(&j->mu);
                s->cur = -1;
                s->done[ty * j->ntx + tx] = 1;
                left--;
                any = 1;
                dctvol__cond_broadcast(&j->cv);
            }
        if (any || left == 0 || j->err)
            continue;
        if (ahead && other->k == NOK && j->next < j->total) {
            dctvol__mutex_unlock(&j->mu);
            ahead = take(j, w, other, 0);
            dctvol__mutex_lock(&j->mu);
            continue;
        }
        dctvol__cond_wait(&j->cv, &j->mu);
    }
    s->k = NOK;
    dctvol__cond_broadcast(&j->cv);
    dctvol__mutex_unlock(&j->mu);
}

static void render_worker(void *ctx, unsigned wi)
{
    render_job *j = (render_job *)ctx;
    wstate *w = &j->p->w[wi];
    unsigned c = 0;
    for (;;) {
        /* the slot taken ahead, if any, is later than the one just traced */
        if (w->s[c].k == NOK) {
            if (w->s[c ^ 1].k != NOK)
                c ^= 1;
            else if (!take(j, w, &w->s[c], 1))
                return;
        }
        trace(j, w, &w->s[c], &w->s[c ^ 1]);
        if (j->err)
            return;
        c ^= 1;
    }
}

int dctvol_pool_render(dctvol_pool *p, const dctvol_info *info, const dctvol_camera *cam,
                       const dctvol_transfer *tf, const dctvol_render_opts *opts, dctvol_mb_cache *cache,
                       dctvol_tile *tile, dctvol_render_stats *stats)
{
    render_job j;
    dctvol_renderer *r0;
    void (*old_lock)(void *) = NULL, (*old_unlock)(void *) = NULL;
    void *old_ctx = NULL;
    uint8_t *done = NULL;
    size_t ntiles;
    unsigned i, nw;
    int err;

    if (!pool_ok(p) || !tile)
        return DCTVOL_E_ARG;
    p->error_mb = UINT32_MAX;
    r0 = &p->w[0].s[0].r;
    if (p->f2 && (!info || dctvol_info_overlap(info) == 0)) {
        /* a format 2 file's info: the renderer takes its decoded volume's (raw) */
        dctvol_raw_volume v;
        dctvol_info ri;
        if ((err = dctvol_decoded_raw(&p->w[0].dd, &v)) != 0)
            return err;
        if (info)
            memcpy(v.spacing, info->spacing, sizeof v.spacing);
        if ((err = dctvol_raw_info(&v, &ri)) != 0)
            return err;
        err = dctvol_render_init(r0, &ri, cam, tf, opts);
    } else {
        err = dctvol_render_init(r0, info ? info : &p->info, cam, tf, opts);
    }
    if (err)
        return err;
    if (!tile->rgba || tile->width < 1 || tile->height < 1 || (tile->stride && tile->stride < tile->width) ||
        tile->x0 >= r0->width || tile->width > r0->width - tile->x0 || tile->y0 >= r0->height ||
        tile->height > r0->height - tile->y0)
        return DCTVOL_E_ARG;
    if (p->f2) {
        dctvol_raw_volume v;
        if ((err = dctvol_decoded_raw(&p->w[0].dd, &v)) != 0 || (err = dctvol__match_raw(r0, &v)) != 0)
            return err;
    } else if (p->raw ? (err = dctvol__match_raw(r0, &p->rawv)) != 0
                      : (err = dctvol__match_decoder(r0, &p->w[0].dec)) != 0) {
        return err;
    }
    memset(&j, 0, sizeof j);
    j.p = p;
    j.tile = tile;
    j.cache = p->raw || p->f2 ? NULL : cache;
    j.total = r0->mb_total;
    j.err_mb = UINT32_MAX;
    for (j.tile_px = TILE;; j.tile_px *= 2) {
        j.ntx = (int32_t)((tile->width + (uint32_t)j.tile_px - 1) / (uint32_t)j.tile_px);
        j.nty = (int32_t)((tile->height + (uint32_t)j.tile_px - 1) / (uint32_t)j.tile_px);
        if ((size_t)j.ntx * (size_t)j.nty <= MAX_TILES)
            break;
    }
    ntiles = (size_t)j.ntx * (size_t)j.nty;
    j.mip = r0->mode == DCTVOL_MODE_MIP;
    nw = p->n < r0->mb_total ? p->n : (r0->mb_total ? r0->mb_total : 1);
    if ((done = (uint8_t *)p->alloc.alloc(p->alloc.ctx, ntiles * nw * 2)) == NULL)
        return DCTVOL_E_NOMEM;
    if ((err = dctvol__mutex_init(&j.mu)) != 0) {
        p->alloc.free(p->alloc.ctx, done);
        return err;
    }
    if ((err = dctvol__cond_init(&j.cv)) != 0) {
        dctvol__mutex_destroy(&j.mu);
        p->alloc.free(p->alloc.ctx, done);
        return err;
    }
    if (j.cache && dctvol__mutex_init(&j.cache_mu) != 0)
        j.cache = NULL; /* no lock for it: the frame goes without the cache */
    if (j.cache) {
        old_lock = j.cache->lock;
        old_unlock = j.cache->unlock;
        old_ctx = j.cache->lock_ctx;
        (void)dctvol_cache_set_lock(j.cache, cache_lock, cache_unlock, &j.cache_mu);
    }
    /* the same frame set-up for all: the state holds no pointer */
    for (i = 0; i < p->n; i++) {
        unsigned h;
        for (h = 0; h < 2; h++) {
            slot *s = &p->w[i].s[h];
            if (i > 0 || h > 0)
                memcpy(&s->r, r0, offsetof(dctvol_renderer, mb));
            s->k = NOK;
            s->cur = -1;
            s->tx0 = 0;
            s->tx1 = -1;
            s->ty0 = 0;
            s->ty1 = -1;
            s->done = i < nw ? done + ((size_t)i * 2 + h) * ntiles : NULL;
        }
    }
    (void)dctvol__run(nw, render_worker, &j);
    if (j.cache) {
        (void)dctvol_cache_set_lock(j.cache, old_lock, old_unlock, old_ctx);
        dctvol__mutex_destroy(&j.cache_mu);
    }
    dctvol__cond_destroy(&j.cv);
    dctvol__mutex_destroy(&j.mu);
    p->alloc.free(p->alloc.ctx, done);
    if (j.err) {
        p->error_mb = j.err_mb;
        return j.err;
    }
    if (stats) {
        dctvol_render_stats s;
        memset(&s, 0, sizeof s);
        for (i = 0; i < nw * 2; i++) {
            const dctvol_render_stats *t = &p->w[i / 2].s[i % 2].r.stats;
            s.mb_rendered += t->mb_rendered;
            s.mb_skipped += t->mb_skipped;
            s.mb_culled += t->mb_culled;
            s.mb_cached += t->mb_cached;
            s.mb_lod += t->mb_lod;
            s.blocks_idct += t->blocks_idct;
            s.blocks_dc += t->blocks_dc;
            s.blocks_skipped += t->blocks_skipped;
            s.samples += t->samples;
            s.bytes_read += t->bytes_read;
        }
        s.mb_total = r0->mb_total;
        *stats = s;
    }
    return 0;
}
