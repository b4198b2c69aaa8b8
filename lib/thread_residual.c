/*
 * thread_residual.c - dctvol_residual_append on several threads
 * (dctvol_thread.h): the same file, byte for byte, as the one-thread
 * appender (residual.c), the macro-blocks of each row of the volume coded by
 * all the workers at once.
 *
 * Per macro-block row pz (the input's slices it owns, read on the calling
 * thread between rows): the workers take macro-blocks in order under one
 * mutex, code each with their own decoder and work area (the expensive part:
 * the lossy layer decoded, three codings of the residual), then write it in
 * macro-block order: a worker that has coded macro-block k waits for its
 * turn (every macro-block before k written) and writes segment and index
 * entry at the running offset under the mutex. One worker alone takes the
 * macro-blocks in order and never waits, as thread.h requires.
 *
 * Errors: a failure is recorded at the failing macro-block's turn, so the
 * first failing macro-block in file order decides, as in the one-thread
 * appender; after it nothing is written. Memory: per worker a decoder and
 * dctvol__res_work_size() bytes (about 2.5 MB), one slab of 32 slices.
 */
#include <string.h>

#include "internal.h"
#include "dctvol_thread.h"
#include "thread.h"

typedef struct rjob {
    const dctvol_info *in;
    const dctvol_encoder_io *io;
    uint32_t max_error;
    uint64_t ioff;
    const uint8_t *slab;
    uint32_t zlo, first, count; /* this row's macro-blocks: first .. first + count - 1 */
    dctvol_decoder **dec;
    uint8_t **work;
    dctvol__mutex mu;
    dctvol__cond turn_cv;
    uint32_t next, turn; /* next to hand out, next to write (relative to first) */
    uint64_t dpos;
    int err;
} rjob;

static void row_worker(void *ctx, unsigned w)
{
    rjob *j = (rjob *)ctx;
    for (;;) {
        const uint8_t *seg = NULL;
        size_t len = 0;
        uint32_t k;
        int r;
        dctvol__mutex_lock(&j->mu);
        if (j->err || j->next == j->count) {
            dctvol__mutex_unlock(&j->mu);
            return;
        }
        k = j->next++;
        dctvol__mutex_unlock(&j->mu);
        r = dctvol__res_code_mb(j->dec[w], j->in, j->first + k, j->slab, j->zlo, j->max_error, j->work[w], &seg,
                                &len);
        dctvol__mutex_lock(&j->mu);
        while (j->turn != k && !j->err)
            dctvol__cond_wait(&j->turn_cv, &j->mu);
        if (!j->err) {
            if (!r)
                r = dctvol__res_put_mb(j->io, j->ioff, j->first + k, j->dpos, seg, len);
            if (r)
                j->err = r;
            else
                j->dpos += len;
            j->turn++;
        }
        dctvol__cond_broadcast(&j->turn_cv);
        dctvol__mutex_unlock(&j->mu);
    }
}

int dctvol_residual_append_mt(const dctvol_source *file, uint32_t max_error, const dctvol_encoder_io *io,
                              unsigned threads, uint64_t *residual_bytes)
{
    dctvol_decoder *decs[DCTVOL__MAX_THREADS];
    uint8_t *works[DCTVOL__MAX_THREADS];
    dctvol_info in;
    rjob j;
    uint8_t *slab = NULL;
    uint64_t roff, doff;
    unsigned n, t;
    uint32_t pz;
    int r;
    if (residual_bytes)
        *residual_bytes = 0;
    if (!file || !io || !io->read_slices || !io->write || max_error > DCTVOL_MAX_ERROR_MAX || !io->alloc.alloc)
        return DCTVOL_E_ARG;
    /* as the pool: one worker where no thread can run (DCTVOL_NO_THREADS), so
     * no decoder or work area is made for workers that cannot exist */
    n = !dctvol_threads_available() ? 1 : threads ? threads : dctvol_cpu_count();
    n = n < 1 ? 1 : n > DCTVOL__MAX_THREADS ? DCTVOL__MAX_THREADS : n;
    memset(&j, 0, sizeof j);
    memset(&in, 0, sizeof in);
    memset(decs, 0, sizeof decs);
    memset(works, 0, sizeof works);
    for (t = 0; t < n; t++) {
        decs[t] = (dctvol_decoder *)io->alloc.alloc(io->alloc.ctx, sizeof *decs[t]);
        works[t] = (uint8_t *)io->alloc.alloc(io->alloc.ctx, dctvol__res_work_size());
        if (!decs[t] || !works[t]) {
            r = DCTVOL_E_NOMEM;
            goto out;
        }
        if ((r = dctvol_decoder_open(decs[t], file, NULL)) != 0)
            goto out;
    }
    if ((r = dctvol_decoder_info(decs[0], &in)) != 0)
        goto out;
    slab = (uint8_t *)io->alloc.alloc(io->alloc.ctx, dctvol__res_slab_size(&in));
    if (!slab) {
        r = DCTVOL_E_NOMEM;
        goto out;
    }
    if ((r = dctvol__mutex_init(&j.mu)) != 0)
        goto out;
    if ((r = dctvol__cond_init(&j.turn_cv)) != 0) {
        dctvol__mutex_destroy(&j.mu);
        goto out;
    }
    j.in = &in;
    j.io = io;
    j.max_error = max_error;
    j.slab = slab;
    j.dec = decs;
    j.work = works;
    r = dctvol__res_begin(decs[0], &in, io, &roff, &j.ioff, &doff);
    j.dpos = doff;
    for (pz = 0; pz < in.mb_count[2] && !r; pz++) {
        if ((r = dctvol__res_read_slab(&in, io, pz, slab, &j.zlo)) != 0)
            break;
        j.first = pz * in.mb_count[1] * in.mb_count[0];
        j.count = in.mb_count[1] * in.mb_count[0];
        j.next = j.turn = 0;
        dctvol__run(n, row_worker, &j);
        r = j.err;
        if (!r && io->progress && io->progress(io->progress_ctx, (double)(pz + 1) / in.mb_count[2]))
            r = DCTVOL_E_CANCELED;
    }
    if (!r)
        r = dctvol__res_finish(decs[0], &in, io, max_error, roff, doff, j.dpos, residual_bytes);
    dctvol__cond_destroy(&j.turn_cv);
    dctvol__mutex_destroy(&j.mu);
out:
    if (io->alloc.free) {
        if (slab)
            io->alloc.free(io->alloc.ctx, slab);
        for (t = 0; t < n; t++) {
            if (works[t])
                io->alloc.free(io->alloc.ctx, works[t]);
            if (decs[t])
                io->alloc.free(io->alloc.ctx, decs[t]);
        }
    }
    return r;
}
