/*
 * thread.c - the thread layer of the parallel module (lib/thread.h): POSIX
 * mutexes, condition variables and workers, or their serial stand-ins with
 * -DDCTVOL_NO_THREADS.
 *
 * Errors of pthread_mutex_lock/unlock and of the condition variables
 * cannot happen for the default mutex type used correctly (POSIX lists
 * only EINVAL, EAGAIN for recursive locks and EDEADLK/EPERM for error-
 * checking ones), so those calls return nothing; creation can fail
 * (ENOMEM, EAGAIN) and says so.
 */
#define _POSIX_C_SOURCE 200809L

#include "dctvol_thread.h"
#include "thread.h"

#if !DCTVOL_NO_THREADS
#include <unistd.h>

int dctvol__mutex_init(dctvol__mutex *m)
{
    return pthread_mutex_init(m, NULL) == 0 ? 0 : DCTVOL_E_NOMEM;
}

void dctvol__mutex_lock(dctvol__mutex *m)
{
    (void)pthread_mutex_lock(m);
}

void dctvol__mutex_unlock(dctvol__mutex *m)
{
    (void)pthread_mutex_unlock(m);
}

void dctvol__mutex_destroy(dctvol__mutex *m)
{
    (void)pthread_mutex_destroy(m);
}

int dctvol__cond_init(dctvol__cond *c)
{
    return pthread_cond_init(c, NULL) == 0 ? 0 : DCTVOL_E_NOMEM;
}

void dctvol__cond_wait(dctvol__cond *c, dctvol__mutex *m)
{
    (void)pthread_cond_wait(c, m);
}

void dctvol__cond_broadcast(dctvol__cond *c)
{
    (void)pthread_cond_broadcast(c);
}

void dctvol__cond_destroy(dctvol__cond *c)
{
    (void)pthread_cond_destroy(c);
}

typedef struct worker {
    pthread_t id;
    void (*fn)(void *ctx, unsigned worker);
    void *ctx;
    unsigned index;
} worker;

static void *worker_main(void *arg)
{
    worker *w = (worker *)arg;
    w->fn(w->ctx, w->index);
    return NULL;
}

/* The workers' records live on the caller's stack: DCTVOL__MAX_THREADS of
 * them (a few KiB); no allocation. */
unsigned dctvol__run(unsigned n, void (*fn)(void *ctx, unsigned worker), void *ctx)
{
    worker w[DCTVOL__MAX_THREADS];
    unsigned started = 1, i;
    n = n < 1 ? 1 : n > DCTVOL__MAX_THREADS ? DCTVOL__MAX_THREADS : n;
    for (i = 1; i < n; i++) {
        w[i].fn = fn;
        w[i].ctx = ctx;
        w[i].index = i;
        if (pthread_create(&w[i].id, NULL, worker_main, &w[i]) != 0)
            break;
        started++;
    }
    fn(ctx, 0);
    for (i = 1; i < started; i++)
        (void)pthread_join(w[i].id, NULL);
    return started;
}

unsigned dctvol_cpu_count(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1u : n > DCTVOL__MAX_THREADS ? DCTVOL__MAX_THREADS : (unsigned)n;
}

int dctvol_threads_available(void)
{
    return 1;
}

#else /* DCTVOL_NO_THREADS: everything on the calling thread */

int dctvol__mutex_init(dctvol__mutex *m)
{
    *m = 0;
    return 0;
}

void dctvol__mutex_lock(dctvol__mutex *m)
{
    (void)m;
}

void dctvol__mutex_unlock(dctvol__mutex *m)
{
    (void)m;
}

void dctvol__mutex_destroy(dctvol__mutex *m)
{
    (void)m;
}

int dctvol__cond_init(dctvol__cond *c)
{
    *c = 0;
    return 0;
}

/* Never reached by a correct job with one worker (it has nobody to wait
 * for); returning lets the caller's loop re-test its condition. */
void dctvol__cond_wait(dctvol__cond *c, dctvol__mutex *m)
{
    (void)c;
    (void)m;
}

void dctvol__cond_broadcast(dctvol__cond *c)
{
    (void)c;
}

void dctvol__cond_destroy(dctvol__cond *c)
{
    (void)c;
}

unsigned dctvol__run(unsigned n, void (*fn)(void *ctx, unsigned worker), void *ctx)
{
    (void)n;
    fn(ctx, 0);
    return 1;
}

unsigned dctvol_cpu_count(void)
{
    return 1;
}

int dctvol_threads_available(void)
{
    return 0;
}

#endif
