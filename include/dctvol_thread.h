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

#ifdef __cplusplus
extern "C" {
#endif

/* Processors online (sysconf(_SC_NPROCESSORS_ONLN)), at least 1; 1 when
 * built with DCTVOL_NO_THREADS. The tools' default for --threads. */
DCTVOL_API unsigned dctvol_cpu_count(void);

/* 1 if this build runs work on several threads, 0 with DCTVOL_NO_THREADS. */
DCTVOL_API int dctvol_threads_available(void);

/* ---- encoder (lib/thread_encode.c) ---------------------------------------- */

/* ---- decoder and renderer (lib/thread_render.c) --------------------------- */

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_THREAD_H */
