/*
 * bench_common.h - helpers for the benchmark and evaluation programs
 * (tests/bench.c, tests/eval.c): loading the shared volumes, timing,
 * encoding to memory. Not part of the library.
 */
#ifndef DCTVOL_BENCH_COMMON_H
#define DCTVOL_BENCH_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dctvol.h"
#include "dctvol_thread.h"

typedef struct bvol {
    const char *name;
    uint32_t dims[3];
    unsigned type, bits;
    float spacing[3];
    unsigned qbits; /* dctvol_enc_params.qbits: 0 = bits */
    void *data; /* host-order voxels */
    size_t bytes;
} bvol;

static inline double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static inline int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static inline double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Load a raw little-endian volume; returns 0 on success. */
static inline int bvol_load(bvol *v, const char *dir, const char *file, uint32_t x, uint32_t y, uint32_t z,
                     unsigned type, unsigned bits, float sx, float sy, float sz)
{
    char path[1024];
    FILE *f;
    size_t n = (size_t)x * y * z, vb = type == DCTVOL_U8 ? 1 : 2, i;
    snprintf(path, sizeof path, "%s/%s", dir, file);
    v->name = file;
    v->dims[0] = x;
    v->dims[1] = y;
    v->dims[2] = z;
    v->type = type;
    v->bits = bits;
    v->qbits = 0;
    v->spacing[0] = sx;
    v->spacing[1] = sy;
    v->spacing[2] = sz;
    v->bytes = n * vb;
    v->data = malloc(v->bytes);
    f = fopen(path, "rb");
    if (!f || !v->data || fread(v->data, 1, v->bytes, f) != v->bytes) {
        fprintf(stderr, "cannot read %s\n", path);
        if (f)
            fclose(f);
        free(v->data);
        v->data = NULL;
        return -1;
    }
    fclose(f);
    if (vb == 2) { /* little-endian file to host order */
        uint8_t *b = (uint8_t *)v->data;
        uint16_t *w = (uint16_t *)v->data;
        for (i = 0; i < n; i++)
            w[i] = (uint16_t)(b[2 * i] | (b[2 * i + 1] << 8));
    }
    return 0;
}

static inline void *b_alloc(void *ctx, size_t n)
{
    (void)ctx;
    return malloc(n);
}

static inline void b_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

/* Encode v at scale s with dctvol_encode (threads 0) or dctvol_encode_mt;
 * into *out (malloc'd) unless out is NULL. */
static inline int bvol_encode_mt(const bvol *v, double s, unsigned threads, uint8_t **out, size_t *size,
                                 dctvol_enc_stats *st)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_volume mv;
    dctvol_mem_writer w;
    int r;
    memset(&p, 0, sizeof p);
    memset(&io, 0, sizeof io);
    memcpy(p.dims, v->dims, sizeof p.dims);
    memcpy(p.spacing, v->spacing, sizeof p.spacing);
    p.type = v->type;
    p.bits = v->bits;
    p.scale = s;
    p.qbits = v->qbits;
    mv.voxels = v->data;
    memcpy(mv.dims, v->dims, sizeof mv.dims);
    mv.type = v->type;
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.alloc.alloc = b_alloc;
    io.alloc.free = b_free;
    if (out) {
        w.capacity = v->bytes * 3 + (1u << 20);
        w.data = (uint8_t *)malloc(w.capacity);
        w.size = 0;
        io.out_ctx = &w;
        io.write = dctvol_mem_write;
    }
    r = threads ? dctvol_encode_mt(&p, &io, threads, st) : dctvol_encode(&p, &io, st);
    if (out) {
        if (r) {
            free(w.data);
            return r;
        }
        *out = w.data;
        *size = w.size;
    }
    return r;
}

/* Encoding into buffers kept from one call to the next: the workspace
 * (for up to 'threads' threads) and the output, as a program that encodes
 * many volumes keeps them; a fresh allocation of the 17 MB workspace costs
 * its page faults, 10 to 40 us a 4 KiB page on the project's VM. */
typedef struct benc {
    void *ws;
    size_t ws_size;
    dctvol_mem_writer w;
    double t0, t_pass1, t_pass2; /* when passes 1 and 2 ended (progress 0.45, 0.55) */
} benc;

static inline int benc_progress(void *ctx, double f)
{
    benc *b = (benc *)ctx;
    if (f > 0.45 - 1e-9 && f < 0.45 + 1e-9)
        b->t_pass1 = now_s() - b->t0;
    if (f > 0.55 - 1e-9 && f < 0.55 + 1e-9)
        b->t_pass2 = now_s() - b->t0;
    return 0;
}

static inline int benc_init(benc *b, const bvol *v, unsigned threads)
{
    dctvol_enc_params p;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, v->dims, sizeof p.dims);
    p.type = v->type;
    p.bits = v->bits;
    b->ws_size = dctvol_encoder_workspace_size_mt(&p, threads);
    if (dctvol_encoder_workspace_size(&p) > b->ws_size)
        b->ws_size = dctvol_encoder_workspace_size(&p);
    b->ws = malloc(b->ws_size);
    b->w.capacity = v->bytes * 3 + (1u << 20);
    b->w.data = (uint8_t *)malloc(b->w.capacity);
    b->w.size = 0;
    return b->ws && b->w.data ? 0 : -1;
}

static inline void benc_free(benc *b)
{
    free(b->ws);
    free(b->w.data);
}

/* Encode v at scale s into b (dctvol_encode for threads 0, else
 * dctvol_encode_mt); the file is b->w.data[0 .. b->w.size). */
static inline int benc_encode(benc *b, const bvol *v, double s, unsigned threads, dctvol_enc_stats *st)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_volume mv;
    memset(&p, 0, sizeof p);
    memset(&io, 0, sizeof io);
    memcpy(p.dims, v->dims, sizeof p.dims);
    memcpy(p.spacing, v->spacing, sizeof p.spacing);
    p.type = v->type;
    p.bits = v->bits;
    p.scale = s;
    p.qbits = v->qbits;
    mv.voxels = v->data;
    memcpy(mv.dims, v->dims, sizeof mv.dims);
    mv.type = v->type;
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.workspace = b->ws;
    io.workspace_size = b->ws_size;
    b->w.size = 0;
    io.out_ctx = &b->w;
    io.write = dctvol_mem_write;
    io.progress = benc_progress;
    io.progress_ctx = b;
    b->t0 = now_s();
    return threads ? dctvol_encode_mt(&p, &io, threads, st) : dctvol_encode(&p, &io, st);
}

/* Encode v at scale s (dctvol_encode). */
static inline int bvol_encode(const bvol *v, double s, uint8_t **out, size_t *size, dctvol_enc_stats *st)
{
    return bvol_encode_mt(v, s, 0, out, size, st);
}

#endif
