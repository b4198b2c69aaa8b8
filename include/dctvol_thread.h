/*
 * dctvol_thread.h - the optional parallel module: the encoder, the decoder
 * and the renderer on several threads (POSIX threads), with the same bytes
 * and the same pictures as on one.
 *
 * The cores of the library (dctvol.h, dctvol_render.h) never create a
 * thread and never allocate in the decoder or the renderer; this module
 * (lib/thread*.c) does both, on top of them. Built with -DDCTVOL_NO_THREADS
 * it keeps every function but runs on the calling thread only, and
 * dctvol_cpu_count() returns 1. Programs that use it link with -pthread
 * (pkg-config --libs --static dctvol says so).
 */
#ifndef DCTVOL_THREAD_H
#define DCTVOL_THREAD_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"
#include "dctvol_render.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Processors online (sysconf(_SC_NPROCESSORS_ONLN)), at least 1; 1 when
 * built with DCTVOL_NO_THREADS. The tools' default for --threads. */
DCTVOL_API unsigned dctvol_cpu_count(void);

/* 1 if this build runs work on several threads, 0 with DCTVOL_NO_THREADS. */
DCTVOL_API int dctvol_threads_available(void);

/* ---- encoder (lib/thread_encode.c) ---------------------------------------- */

/*
 * Workspace bytes dctvol_encode_mt() needs for these parameters and this
 * many threads (0 = dctvol_cpu_count()), or 0 if the parameters are
 * invalid: two slabs of 32 slices as int16 (the next slab is read while
 * the current one is coded; one slab with one thread), the coded bytes of
 * 2 threads + 4 macro-blocks (174,208 bytes each, mostly untouched), one
 * slab's index entries and DC segments, 4,368 bytes of symbol counts per
 * thread: for 512 x 512 voxels a slice, 35.1 MB with 2 threads
 * (dctvol_encode: 17.1 MB). It
 * grows with dims[0]*dims[1] and with threads, not with dims[2].
 */
DCTVOL_API size_t dctvol_encoder_workspace_size_mt(const dctvol_enc_params *p, unsigned threads);

/*
 * dctvol_encode on threads threads (0 = dctvol_cpu_count(); at most 256;
 * the calling thread is one of them): the same file, byte for byte, and
 * the same *stats, for every thread count. The macro-blocks of a slab are
 * coded in parallel while the next slab is read.
 *
 * Callbacks: io->read_slices, io->write and io->progress are each called
 * in the same order as dctvol_encode calls them; read_slices never while
 * another read_slices call runs, write and progress never while another
 * write or progress call runs; from any of the threads (the calling one or
 * the encoder's). So a context needs no lock, but must not depend on the
 * thread (thread-local state, a FILE* locked by the caller). A read may
 * run while a write or progress call runs. After an error the encoder may
 * have read one slab (32 slices) more than dctvol_encode would have (it
 * reads ahead), never anything after a failed read.
 *
 * io->workspace: at least dctvol_encoder_workspace_size_mt(p, threads)
 * bytes, or NULL to make one allocation with io->alloc (freed before
 * returning). Returns 0 or the DCTVOL_E_* code dctvol_encode would return
 * for the same callbacks (the first failing step in dctvol_encode's
 * order), DCTVOL_E_NOMEM also when a mutex cannot be made. The threads are
 * joined before it returns, on success and on error. Built with
 * DCTVOL_NO_THREADS it runs on the calling thread only (same result).
 */
DCTVOL_API int dctvol_encode_mt(const dctvol_enc_params *p, const dctvol_encoder_io *io, unsigned threads,
                                dctvol_enc_stats *stats);

/* dctvol_encode_mt with a geometry block (dctvol_encode_ex); g NULL is
 * dctvol_encode_mt. The same file as dctvol_encode_ex. */
DCTVOL_API int dctvol_encode_mt_ex(const dctvol_enc_params *p, const dctvol_geometry *g, const dctvol_encoder_io *io,
                                   unsigned threads, dctvol_enc_stats *stats);

/* dctvol_encode_mt_ex quantizing as t says (dctvol_encode_tuned); the same
 * file as dctvol_encode_tuned. */
DCTVOL_API int dctvol_encode_mt_tuned(const dctvol_enc_params *p, const dctvol_enc_tuning *t, const dctvol_geometry *g,
                                      const dctvol_encoder_io *io, unsigned threads, dctvol_enc_stats *stats);
/* dctvol_encode_mt_tuned writing format major (dctvol_encode_format); the
 * same file as dctvol_encode_format. Since 2.3.0. */
DCTVOL_API int dctvol_encode_mt_format(const dctvol_enc_params *p, const dctvol_enc_tuning *t, unsigned major,
                                       const dctvol_geometry *g, const dctvol_encoder_io *io, unsigned threads,
                                       dctvol_enc_stats *stats);

/* ---- residual layer (lib/thread_residual.c) -------------------------------- */

/*
 * dctvol_residual_append on threads threads (0 = dctvol_cpu_count(); at
 * most 256; the calling thread is one of them): the same file, byte for
 * byte, and the same *residual_bytes, for every thread count. file's read
 * callback must be thread-safe (dctvol_fd_read on one descriptor,
 * dctvol_mem_read; not dctvol_file_read): each worker opens its own decoder
 * on it. io->read_slices and io->progress are called on the calling thread,
 * in dctvol_residual_append's order; io->write from the workers, one call
 * at a time, in the same order. Memory from io->alloc: per thread a decoder
 * and about 2.5 MB of work area, one slab of 32 slices. Returns what
 * dctvol_residual_append would for the same callbacks (the first failing
 * macro-block in file order decides), DCTVOL_E_NOMEM also when a mutex
 * cannot be made. With DCTVOL_NO_THREADS it runs on the calling thread.
 */
DCTVOL_API int dctvol_residual_append_mt(const dctvol_source *file, uint32_t max_error, const dctvol_encoder_io *io,
                                         unsigned threads, uint64_t *residual_bytes);

/* ---- decoder and renderer (lib/thread_render.c) --------------------------- */

/*
 * A pool: one decoder and one renderer state per worker over ONE source
 * whose read callback is thread-safe (dctvol_fd_read on one descriptor,
 * dctvol_mem_read on one dctvol_mem_reader; not dctvol_file_read), or over
 * one raw volume (the same rule for its source). Made once, used for any
 * number of frames and decodes; a call uses the pool's workers and returns
 * when all are done (threads are started per call, at most `threads`).
 * About 220 KiB a worker, from alloc (NULL: malloc and free).
 */
typedef struct dctvol_pool dctvol_pool;

/* src or raw (exactly one of them). threads 0 = dctvol_cpu_count(). The
 * decoders are opened here (the header and tables are read once per
 * worker): the errors of dctvol_decoder_open. */
DCTVOL_API int dctvol_pool_new(dctvol_pool **out, const dctvol_source *src, const dctvol_raw_volume *raw,
                               unsigned threads, const dctvol_allocator *alloc);
DCTVOL_API void dctvol_pool_free(dctvol_pool *p);
DCTVOL_API unsigned dctvol_pool_threads(const dctvol_pool *p);
/* The IDCT of every worker's decoder (dctvol_decoder_set_idct). */
DCTVOL_API int dctvol_pool_set_idct(dctvol_pool *p, unsigned kind);
/* The macro-block of the last error of a decode or a frame (UINT32_MAX if
 * none, or if the error was not about one). */
DCTVOL_API uint32_t dctvol_pool_error_mb(const dctvol_pool *p);
/* dctvol_pool_decode through dctvol_decode_mb_exact with res (from
 * dctvol_decoder_residual on the same file; copied), or the lossy layer for
 * NULL (the default). DCTVOL_E_ARG for a raw pool. */
DCTVOL_API int dctvol_pool_set_residual(dctvol_pool *p, const dctvol_residual *res);

/*
 * Decode macro-blocks first .. first + count - 1 and give each to put, from
 * the worker that decoded it: calls run at the same time on different
 * workers, in no set order, each with its own voxels (storage type, the
 * layout of dctvol_decode_mb) valid during the call. A non-zero return of
 * put stops the job and is returned; a decoder error is returned as it is
 * (dctvol_pool_error_mb tells which macro-block). Not for raw pools.
 */
typedef int (*dctvol_mb_put_fn)(void *ctx, uint32_t mb, const dctvol_mb_info *mi, const void *voxels);
DCTVOL_API int dctvol_pool_decode(dctvol_pool *p, uint32_t first, uint32_t count, dctvol_mb_put_fn put, void *ctx);

/*
 * One frame into tile, as dctvol_render_init + dctvol_render_cached (or
 * dctvol_render_raw) on one thread would make it (info: that of the
 * pool's file, or NULL for it; e.g. with another voxel spacing): the same accumulation
 * buffer, bit for bit, on both paths, for any number of threads. The
 * workers take macro-blocks in front-to-back order and decode and classify
 * them at the same time; a worker traces its macro-block one screen tile at
 * a time, each tile only when no macro-block before it in the order still
 * has to trace that tile, so every pixel sees its macro-blocks in the
 * single-thread order. cache may be NULL; the workers share it (its lock
 * callbacks are set for the call and put back after). stats (may be NULL):
 * the sum over the workers; samples are the single-thread figure, the
 * other counters may differ (culling sees pixels at other times). A format
 * 2 file renders as dctvol_render_decoded would (each worker with its own
 * dctvol_decoded: about 4 x the widest grid axis + 8 slots of
 * DCTVOL_DECODED_SLOT bytes from the pool's allocator), the info given or
 * the file's taken as its raw volume's (dctvol_decoded_raw).
 */
DCTVOL_API int dctvol_pool_render(dctvol_pool *p, const dctvol_info *info, const dctvol_camera *cam,
                                  const dctvol_transfer *tf, const dctvol_render_opts *opts, dctvol_mb_cache *cache,
                                  dctvol_tile *tile, dctvol_render_stats *stats);

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_THREAD_H */
