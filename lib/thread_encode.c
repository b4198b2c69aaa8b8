/*
 * thread_encode.c - dctvol_encode on several threads (dctvol_thread.h):
 * the same steps as dctvol_encode (encode.h), the macro-blocks of a slab
 * coded by all the workers at once, with the same bytes and statistics.
 *
 * The job is dctvol_encode's sequence of steps, numbered in its order:
 * for each slab s (pass 1, 2 if writing, 3; z-rows pz within each), with
 * R macro-blocks a slab,
 *     READ(s)  CODE(s,0) COMMIT(s,0) ... CODE(s,R-1) COMMIT(s,R-1)
 *     COMMIT_SLAB(s) PROGRESS(s) [END_PASS after a pass's last slab]
 * and FINISH (the header) at the end; COMMIT and COMMIT_SLAB only in pass
 * 3. Step k of slab s has the key s (2R + 4) + k. The workers take steps
 * under one mutex and run them outside it:
 *   - READ(s), one at a time, in order, into the slab buffer s & 1 (two
 *     buffers: the next slab is read while the workers code the current
 *     one), when slab s - 2 is coded and slab s - 1's chain done (so at
 *     most one slab is read beyond the chain's); with one thread, one
 *     buffer, and READ(s) when slab s - 1 is coded;
 *   - CODE(s,i), any number at once, in order of hand-out: the pass's
 *     tables are ready (its first slab waits for the previous END_PASS),
 *     the slab is read, and in pass 3 a slot for its coded bytes is free
 *     (slots = 2 workers + 4, a ring over the pass's macro-blocks);
 *   - the chain, one step at a time, in key order: COMMIT (write, index
 *     entry, statistics; once CODE is done), COMMIT_SLAB, PROGRESS (in
 *     passes 1 and 2 once every CODE of the slab is done), END_PASS (the
 *     workers' symbol counts summed, the Huffman codes built), FINISH.
 * So read_slices, write and progress are each called in dctvol_encode's
 * order (from whichever worker runs the step), read_slices never while
 * another read_slices runs, write and progress never while another write
 * or progress runs (a read may overlap a write); the coding only reads the
 * job; every sum is exact or of integers, so the order of the workers
 * changes nothing.
 *
 * Errors: the first failing step in key order decides, as in
 * dctvol_encode: after a step with key K fails, steps with a key above K
 * are not started (one may be running: its result is dropped), steps
 * below K are still done (their prerequisites have smaller keys, so they
 * can always finish), then the job ends with the code of the smallest
 * failing key. A failed callback is not called again.
 *
 * With one worker (1 thread, or DCTVOL_NO_THREADS) a step is always
 * available until the end: the job runs serially in the same order, and
 * dctvol__cond_wait is never reached.
 */
#include <string.h>

#include "dctvol_thread.h"
#include "encode.h"
#include "thread.h"

typedef struct mtslot {
    dctvol__enc_mb mb;
    uint64_t g;   /* pass-3 macro-block it holds */
    int done;     /* coded, waiting for its COMMIT */
} mtslot;

enum { OP_NONE, OP_READ, OP_CODE, OP_CHAIN };

typedef struct mtop {
    int kind;
    uint32_t s, i; /* slab job and macro-block (CODE) or chain position */
    uint64_t key;
} mtop;

typedef struct mtjob {
    dctvol__enc e;
    const dctvol_enc_params *p;
    dctvol_enc_stats *stats;
    dctvol__mutex mu;
    dctvol__cond cv;
    int16_t *buf[2];
    unsigned nbuf;                /* slab buffers: 2, or 1 with one thread */
    uint8_t *slab_index, *slab_dc;
    size_t dc_used;
    mtslot *slots;
    unsigned nslots, nparts;
    dctvol__enc_part *parts;      /* one per worker */
    uint32_t R, npz, S;           /* macro-blocks a slab, slabs a pass, slab jobs */
    int pass[3];
    /* state, under mu */
    uint32_t loaded;              /* slab jobs read */
    int reading;
    uint32_t cnt[4];              /* CODE steps done, of slab job s at s & 3 */
    uint32_t code_s, code_i;      /* the next CODE step */
    uint32_t begun;               /* passes begun (dctvol__enc_begin_pass) */
    uint32_t chain_s, chain_i;    /* the next chain step */
    int chaining;
    uint64_t committed;           /* pass-3 macro-blocks committed */
    unsigned running;
    int finished, over;
    int err;
    uint64_t err_key;
} mtjob;

/* ---- sizes ---------------------------------------------------------------------------- */

/* Coded macro-blocks waiting for their commit: enough that a worker can
 * run ahead of one slower macro-block (dense tissue codes 3x slower than
 * air) without waiting for its commit. */
#define NSLOTS(t) (2 * (t) + 4)

static size_t al16(size_t n)
{
    return (n + 15u) & ~(size_t)15u;
}

static unsigned nthreads(unsigned threads)
{
    unsigned t = threads ? threads : dctvol_cpu_count();
    return t > DCTVOL__MAX_THREADS ? DCTVOL__MAX_THREADS : t;
}

/* Bytes of the workspace: two slabs (one with one thread), the slots' DC and AC buffers, one
 * slab's index entries and DC segments, the workers' parts, 16 of
 * alignment; 0 when invalid or too large for size_t. */
static size_t mt_layout(const dctvol_enc_params *p, unsigned t, size_t *slab, size_t *idx, size_t *dc, size_t *slot)
{
    uint64_t total;
    if (!dctvol__enc_sizes(p, slab, idx, dc))
        return 0;
    *slot = al16(DCTVOL__ENC_DC_BUF) + al16(DCTVOL__ENC_AC_BUF);
    total = (t > 1 ? 2 : 1) * (uint64_t)*slab + (uint64_t)NSLOTS(t) * (*slot + al16(sizeof(mtslot))) + *idx + *dc +
            (uint64_t)t * al16(sizeof(dctvol__enc_part)) + 16;
    return total > SIZE_MAX ? 0 : (size_t)total;
}

size_t dctvol_encoder_workspace_size_mt(const dctvol_enc_params *p, unsigned threads)
{
    size_t a, b, c, d;
    return mt_layout(p, nthreads(threads), &a, &b, &c, &d);
}

/* ---- steps --------------------------------------------------------------------------------- */

static int slab_pass(const mtjob *j, uint32_t s)
{
    return j->pass[s / j->npz];
}

static uint64_t key_of(const mtjob *j, uint32_t s, uint32_t k)
{
    return (uint64_t)s * (2 * (uint64_t)j->R + 4) + k;
}

/* The chain's steps of slab s: COMMIT i (pass 3) at position i < R,
 * COMMIT_SLAB at R, PROGRESS at R + 1, END_PASS at R + 2 (last slab of a
 * pass); keys 2 + 2i, 2R + 1, 2R + 2, 2R + 3. */
static uint64_t chain_key(const mtjob *j, uint32_t s, uint32_t i)
{
    return key_of(j, s, i < j->R ? 2 + 2 * i : j->R + 1 + i);
}

static int allowed(const mtjob *j, uint64_t key)
{
    return !j->err || key < j->err_key;
}

static uint32_t chain_first(const mtjob *j, uint32_t s)
{
    return s < j->S && slab_pass(j, s) == 3 ? 0 : j->R + 1;
}

/* Pick a step (under mu); OP_NONE when none can start now. */
static mtop pick(mtjob *j)
{
    mtop op;
    uint32_t s;
    op.kind = OP_NONE;
    op.s = op.i = 0;
    op.key = 0;
    /* the chain */
    if (!j->chaining && !j->finished) {
        s = j->chain_s;
        if (s == j->S) {
            op.key = key_of(j, s, 0);
            if (allowed(j, op.key)) {
                op.kind = OP_CHAIN;
                op.s = s;
                return op;
            }
        } else {
            uint32_t i = j->chain_i;
            int ready;
            if (i < j->R) {
                uint64_t g = (uint64_t)(s % j->npz) * j->R + i;
                const mtslot *sl = &j->slots[g % j->nslots];
                ready = s < j->loaded && sl->done && sl->g == g;
            } else if (i == j->R + 1 && slab_pass(j, s) != 3) {
                ready = s < j->loaded && j->cnt[s & 3] == j->R;
            } else {
                ready = 1;
            }
            op.key = chain_key(j, s, i);
            if (ready && allowed(j, op.key)) {
                op.kind = OP_CHAIN;
                op.s = s;
                op.i = i;
                return op;
            }
        }
    }
    /* the next read */
    s = j->loaded;
    if (!j->reading && s < j->S && (s < j->nbuf || (j->cnt[(s - j->nbuf) & 3] == j->R && j->chain_s + 1 >= s))) {
        op.key = key_of(j, s, 0);
        if (allowed(j, op.key)) {
            op.kind = OP_READ;
            op.s = s;
            return op;
        }
    }
    /* the next macro-block */
    s = j->code_s;
    if (s < j->loaded && (uint32_t)(s / j->npz) < j->begun) {
        uint64_t g = (uint64_t)(s % j->npz) * j->R + j->code_i;
        op.key = key_of(j, s, 1 + 2 * j->code_i);
        if ((slab_pass(j, s) != 3 || g < j->committed + j->nslots) && allowed(j, op.key)) {
            op.kind = OP_CODE;
            op.s = s;
            op.i = j->code_i;
            if (++j->code_i == j->R) {
                j->code_s++;
                j->code_i = 0;
            }
            return op;
        }
    }
    return op;
}

/* Run a step (without the lock); returns 0 or an error code. */
static int run(mtjob *j, const mtop *op, unsigned wk)
{
    dctvol__enc *e = &j->e;
    uint32_t s = op->s, pz = s < j->S ? s % j->npz : 0, nx = e->nmb[0];
    int pass = s < j->S ? slab_pass(j, s) : 0;
    switch (op->kind) {
    case OP_READ:
        return dctvol__enc_load_slab(e, pass, pz, j->buf[s % j->nbuf], j->buf[(s + 1) % j->nbuf], &e->sum_sq);
    case OP_CODE: {
        uint64_t g = (uint64_t)pz * j->R + op->i;
        mtslot *sl = &j->slots[g % j->nslots];
        return dctvol__enc_code_mb(e, pass, j->buf[s % j->nbuf], op->i % nx, op->i / nx, pz, &j->parts[wk], &sl->mb);
    }
    default:
        break;
    }
    /* the chain */
    if (s == j->S)
        return dctvol__enc_finish(e, j->p, j->stats);
    if (op->i < j->R) {
        uint64_t g = (uint64_t)pz * j->R + op->i;
        if (op->i == 0)
            j->dc_used = 0;
        return dctvol__enc_commit_mb(e, &j->slots[g % j->nslots].mb, j->slab_index, op->i, j->slab_dc, &j->dc_used);
    }
    if (op->i == j->R)
        return dctvol__enc_commit_slab(e, pz, j->slab_index, j->slab_dc, j->dc_used);
    if (op->i == j->R + 1)
        return dctvol__enc_progress(e, pz);
    {
        /* END_PASS: the workers' parts (all of this pass's CODE steps
         * are done, the next pass's have not started) */
        unsigned w;
        int r;
        for (w = 0; w < j->nparts; w++) {
            dctvol__enc_add_part(e, &j->parts[w]);
            memset(&j->parts[w], 0, sizeof j->parts[w]);
        }
        r = dctvol__enc_end_pass(e, pass);
        if (!r && s + 1 < j->S)
            dctvol__enc_begin_pass(e, slab_pass(j, s + 1));
        return r;
    }
}

/* Record the end of a step (under mu). */
static void complete(mtjob *j, const mtop *op, int r)
{
    uint32_t s = op->s;
    if (r && (!j->err || op->key < j->err_key)) {
        j->err = r;
        j->err_key = op->key;
    }
    switch (op->kind) {
    case OP_READ:
        j->reading = 0;
        if (!r) {
            j->cnt[s & 3] = 0;
            j->loaded = s + 1;
        }
        break;
    case OP_CODE:
        if (!r) {
            j->cnt[s & 3]++;
            if (slab_pass(j, s) == 3) {
                uint64_t g = (uint64_t)(s % j->npz) * j->R + op->i;
                j->slots[g % j->nslots].g = g;
                j->slots[g % j->nslots].done = 1;
            }
        }
        break;
    default:
        j->chaining = 0;
        if (r)
            break;
        if (s == j->S) {
            j->finished = 1;
            break;
        }
        if (op->i < j->R) {
            uint64_t g = (uint64_t)(s % j->npz) * j->R + op->i;
            j->slots[g % j->nslots].done = 0;
            j->committed++;
        } else if (op->i == j->R + 2) {
            j->begun++;
        }
        if (op->i < j->R && op->i + 1 < j->R) {
            j->chain_i = op->i + 1;
        } else if (op->i < j->R) {
            j->chain_i = j->R; /* COMMIT_SLAB */
        } else if (op->i == j->R) {
            j->chain_i = j->R + 1;
        } else if (op->i == j->R + 1 && (s + 1) % j->npz == 0) {
            j->chain_i = j->R + 2; /* END_PASS */
        } else {
            j->chain_s = s + 1;
            j->chain_i = chain_first(j, s + 1);
        }
        break;
    }
}

static void worker_main(void *ctx, unsigned wk)
{
    mtjob *j = (mtjob *)ctx;
    dctvol__mutex_lock(&j->mu);
    for (;;) {
        mtop op;
        int r;
        if (j->over)
            break;
        op = pick(j);
        if (op.kind == OP_NONE) {
            if (j->running == 0) {
                /* nothing can start and nothing runs: the end */
                j->over = 1;
                dctvol__cond_broadcast(&j->cv);
                break;
            }
            dctvol__cond_wait(&j->cv, &j->mu);
            continue;
        }
        if (op.kind == OP_READ)
            j->reading = 1;
        else if (op.kind == OP_CHAIN)
            j->chaining = 1;
        j->running++;
        dctvol__mutex_unlock(&j->mu);
        r = run(j, &op, wk);
        dctvol__mutex_lock(&j->mu);
        j->running--;
        complete(j, &op, r);
        dctvol__cond_broadcast(&j->cv);
    }
    dctvol__mutex_unlock(&j->mu);
}

/* ---- entry point --------------------------------------------------------------------------------- */

int dctvol_encode_mt(const dctvol_enc_params *p, const dctvol_encoder_io *io, unsigned threads,
                     dctvol_enc_stats *stats)
{
    return dctvol_encode_mt_ex(p, NULL, io, threads, stats);
}

int dctvol_encode_mt_ex(const dctvol_enc_params *p, const dctvol_geometry *g, const dctvol_encoder_io *io,
                        unsigned threads, dctvol_enc_stats *stats)
{
    return dctvol_encode_mt_tuned(p, NULL, g, io, threads, stats);
}

int dctvol_encode_mt_tuned(const dctvol_enc_params *p, const dctvol_enc_tuning *tune, const dctvol_geometry *g,
                           const dctvol_encoder_io *io, unsigned threads, dctvol_enc_stats *stats)
{
    return dctvol_encode_mt_format(p, tune, DCTVOL_FORMAT_MAJOR, g, io, threads, stats);
}

int dctvol_encode_mt_format(const dctvol_enc_params *p, const dctvol_enc_tuning *tune, unsigned major,
                            const dctvol_geometry *g, const dctvol_encoder_io *io, unsigned threads,
                            dctvol_enc_stats *stats)
{
    mtjob j;
    size_t need, s_slab, s_idx, s_dc, s_slot, k;
    uint8_t *ws, *own = NULL;
    unsigned t = nthreads(threads), n;
    int r;

    memset(&j, 0, sizeof j);
    if (g && dctvol_geometry_check(g) != 0)
        return DCTVOL_E_GEOMETRY;
    r = dctvol__enc_init(&j.e, p, tune, major, io);
    if (r)
        return r;
    j.e.geom = g;
    need = mt_layout(p, t, &s_slab, &s_idx, &s_dc, &s_slot);
    if (!need)
        return DCTVOL_E_NOMEM;
    if (io->workspace) {
        if (io->workspace_size < need)
            return DCTVOL_E_NOMEM;
        ws = (uint8_t *)io->workspace;
    } else {
        if (!io->alloc.alloc)
            return DCTVOL_E_ARG;
        own = (uint8_t *)io->alloc.alloc(io->alloc.ctx, need);
        if (!own)
            return DCTVOL_E_NOMEM;
        ws = own;
    }
    ws = (uint8_t *)(((uintptr_t)ws + 15u) & ~(uintptr_t)15u);
    j.nbuf = t > 1 ? 2 : 1;
    j.buf[0] = (int16_t *)(void *)ws;
    j.buf[1] = (int16_t *)(void *)(ws + s_slab);
    ws += j.nbuf * s_slab;
    j.nslots = NSLOTS(t);
    j.slots = (mtslot *)(void *)ws;
    ws += (size_t)j.nslots * al16(sizeof(mtslot));
    for (n = 0; n < j.nslots; n++) {
        memset(&j.slots[n], 0, sizeof j.slots[n]);
        j.slots[n].mb.dc = ws;
        j.slots[n].mb.ac = ws + al16(DCTVOL__ENC_DC_BUF);
        ws += s_slot;
    }
    j.slab_index = ws;
    j.slab_dc = ws + s_idx;
    ws += s_idx + s_dc;
    j.parts = (dctvol__enc_part *)(void *)ws;
    j.nparts = t;
    for (k = 0; k < t; k++)
        memset(&j.parts[k], 0, sizeof j.parts[k]);

    j.p = p;
    j.stats = stats;
    j.R = j.e.nmb[0] * j.e.nmb[1];
    j.npz = j.e.nmb[2];
    n = 0;
    j.pass[n++] = 1;
    if (j.e.writing)
        j.pass[n++] = 2;
    j.pass[n++] = 3;
    j.S = n * j.npz;
    j.chain_i = chain_first(&j, 0);
    dctvol__enc_begin_pass(&j.e, 1);
    j.begun = 1;

    r = dctvol__mutex_init(&j.mu);
    if (!r) {
        r = dctvol__cond_init(&j.cv);
        if (!r) {
            dctvol__run(t, worker_main, &j);
            r = j.err ? j.err : j.finished ? 0 : DCTVOL_E_ARG; /* not finished without an error: a bug */
            dctvol__cond_destroy(&j.cv);
        }
        dctvol__mutex_destroy(&j.mu);
    }
    if (own && io->alloc.free)
        io->alloc.free(io->alloc.ctx, own);
    return r;
}
