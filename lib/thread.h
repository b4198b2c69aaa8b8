/*
 * thread.h - the thread layer of the optional parallel module (not
 * installed): mutexes, condition variables and a way to run a job on
 * several workers, over POSIX threads.
 *
 * Only the parallel module (lib/thread*.c) includes this; the decoder, the
 * encoder's core and the renderer never create a thread or take a lock.
 * With -DDCTVOL_NO_THREADS the same functions exist but run everything on
 * the calling thread: dctvol__run() calls the job once, as worker 0, and the
 * locks do nothing. A job must therefore hand out its work dynamically (a
 * counter under the mutex) and never wait for a worker that may not exist:
 * one worker alone must be able to finish it, in order.
 */
#ifndef DCTVOL_THREAD_INTERNAL_H
#define DCTVOL_THREAD_INTERNAL_H

#include "dctvol.h"

#ifndef DCTVOL_NO_THREADS
#define DCTVOL_NO_THREADS 0
#endif

#if !DCTVOL_NO_THREADS
#include <pthread.h>
typedef pthread_mutex_t dctvol__mutex;
typedef pthread_cond_t dctvol__cond;
#else
typedef int dctvol__mutex;
typedef int dctvol__cond;
#endif

/* Most workers dctvol__run starts (the calling thread included). */
#define DCTVOL__MAX_THREADS 256

/* 0, or DCTVOL_E_NOMEM when the system cannot make one. */
int dctvol__mutex_init(dctvol__mutex *m);
void dctvol__mutex_lock(dctvol__mutex *m);
void dctvol__mutex_unlock(dctvol__mutex *m);
void dctvol__mutex_destroy(dctvol__mutex *m);
int dctvol__cond_init(dctvol__cond *c);
void dctvol__cond_wait(dctvol__cond *c, dctvol__mutex *m);
void dctvol__cond_broadcast(dctvol__cond *c);
void dctvol__cond_destroy(dctvol__cond *c);

/*
 * Run fn(ctx, w) on n workers w = 0..n-1 at once, worker 0 on the calling
 * thread, and wait for all of them. n is clamped to 1..DCTVOL__MAX_THREADS.
 * If the system refuses a thread, the job runs on the workers already
 * started (at least worker 0). Returns the number of workers that ran.
 */
unsigned dctvol__run(unsigned n, void (*fn)(void *ctx, unsigned worker), void *ctx);

#endif /* DCTVOL_THREAD_INTERNAL_H */
