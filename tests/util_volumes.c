/* util_volumes.c - see util.h */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol_thread.h"
#include "util.h"

uint64_t t_rand(uint64_t *s)
{
    uint64_t x = *s ? *s : 0x9E3779B97F4A7C15ull;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

static void range_of(unsigned type, unsigned bits, int32_t *lo, int32_t *hi)
{
    if (type == DCTVOL_I16) {
        *lo = -(1 << (bits - 1));
        *hi = (1 << (bits - 1)) - 1;
    } else {
        *lo = 0;
        *hi = (1 << bits) - 1;
    }
}

void tvol_make(tvol *t, enum vol_kind kind, uint32_t X, uint32_t Y, uint32_t Z, unsigned type,
               unsigned bits, int64_t param)
{
    size_t n = (size_t)X * Y * Z, i;
    int32_t lo, hi;
    uint64_t rs = 12345u + (uint64_t)param * 7919u;
    uint32_t x, y, z;
    t->dims[0] = X;
    t->dims[1] = Y;
    t->dims[2] = Z;
    t->type = type;
    t->bits = bits ? bits : (type == DCTVOL_U8 ? 8 : 16);
    t->qbits = 0;
    t->major = 0;
    t->v = (int32_t *)malloc(n * sizeof(int32_t));
    range_of(type, t->bits, &lo, &hi);
    if (kind == VOL_PHANTOM) {
        dctvol_phantom ph;
        void *buf = malloc(n * 2 + 1);
        ph.dims[0] = X;
        ph.dims[1] = Y;
        ph.dims[2] = Z;
        ph.type = type;
        ph.bits = t->bits;
        dctvol_phantom_read_slices(&ph, 0, Z, buf);
        for (i = 0; i < n; i++)
            t->v[i] = type == DCTVOL_U8 ? ((uint8_t *)buf)[i]
                      : type == DCTVOL_U16 ? ((uint16_t *)buf)[i] : ((int16_t *)buf)[i];
        free(buf);
        return;
    }
    for (z = 0, i = 0; z < Z; z++)
        for (y = 0; y < Y; y++)
            for (x = 0; x < X; x++, i++) {
                int64_t v;
                switch (kind) {
                case VOL_CONST:
                    v = param;
                    break;
                case VOL_RAMP:
                    v = lo + (int64_t)(hi - lo) * (x + 2 * y + 3 * z) / (X + 2 * Y + 3 * Z);
                    break;
                case VOL_CHECKER: {
                    /* cells of 'param' voxels (0 or 1: single voxels) */
                    uint32_t c = param > 1 ? (uint32_t)param : 1u;
                    v = ((x / c + y / c + z / c) & 1) ? hi : lo;
                    break;
                }
                case VOL_IMPULSE:
                    v = (x == X / 2 && y == Y / 2 && z == Z / 2) ? hi : lo;
                    break;
                case VOL_NOISE:
                    v = lo + (int64_t)(t_rand(&rs) % (uint64_t)(hi - lo + 1));
                    break;
                case VOL_SMOOTH:
                default: {
                    double f = sin(x * 0.21) * cos(y * 0.17) + sin(z * 0.13 + x * 0.05);
                    v = (int64_t)(lo + (hi - lo) * (0.5 + 0.24 * f));
                    break;
                }
                }
                t->v[i] = (int32_t)(v < lo ? lo : v > hi ? hi : v);
            }
}

void tvol_free(tvol *t)
{
    free(t->v);
    t->v = NULL;
}

int32_t tvol_min_value(const tvol *t)
{
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    int32_t m = t->v[0];
    for (i = 1; i < n; i++)
        if (t->v[i] < m)
            m = t->v[i];
    return m;
}

int32_t tvol_max_value(const tvol *t)
{
    size_t n = (size_t)t->dims[0] * t->dims[1] * t->dims[2], i;
    int32_t m = t->v[0];
    for (i = 1; i < n; i++)
        if (t->v[i] > m)
            m = t->v[i];
    return m;
}

/* Slice reader straight from the int32 volume. */
static int tvol_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const tvol *t = (const tvol *)ctx;
    size_t plane = (size_t)t->dims[0] * t->dims[1], i, n = plane * nz;
    const int32_t *s = t->v + plane * z;
    if (z + nz > t->dims[2])
        return DCTVOL_E_EOF;
    for (i = 0; i < n; i++) {
        if (t->type == DCTVOL_U8)
            ((uint8_t *)dst)[i] = (uint8_t)s[i];
        else if (t->type == DCTVOL_U16)
            ((uint16_t *)dst)[i] = (uint16_t)s[i];
        else
            ((int16_t *)dst)[i] = (int16_t)s[i];
    }
    return 0;
}

static void *t_alloc(void *ctx, size_t n)
{
    (void)ctx;
    return malloc(n);
}

static void t_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

void t_malloc_allocator(dctvol_allocator *a)
{
    a->ctx = NULL;
    a->alloc = t_alloc;
    a->free = t_free;
}

static int encode_slices(const dctvol_enc_params *p, unsigned major, dctvol_slices_fn read_slices, const void *ctx,
                         uint8_t **out, size_t *out_size, dctvol_enc_stats *st);

int t_encode(const tvol *t, double s, uint8_t **out, size_t *out_size, dctvol_enc_stats *st)
{
    return t_encode_sp(t, NULL, s, out, out_size, st);
}

int t_encode_sp(const tvol *t, const float spacing[3], double s, uint8_t **out, size_t *out_size,
                dctvol_enc_stats *st)
{
    dctvol_enc_params p;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, t->dims, sizeof p.dims);
    p.type = t->type;
    p.bits = t->bits;
    p.qbits = t->qbits;
    p.scale = s;
    if (spacing)
        memcpy(p.spacing, spacing, sizeof p.spacing);
    return encode_slices(&p, t->major ? t->major : DCTVOL_FORMAT_MAJOR, tvol_slices, t, out, out_size, st);
}

int t_encode_slices(const dctvol_enc_params *p, dctvol_slices_fn read_slices, const void *ctx,
                    uint8_t **out, size_t *out_size, dctvol_enc_stats *st)
{
    return encode_slices(p, DCTVOL_FORMAT_MAJOR, read_slices, ctx, out, out_size, st);
}

static int encode_slices(const dctvol_enc_params *p, unsigned major, dctvol_slices_fn read_slices, const void *ctx,
                         uint8_t **out, size_t *out_size, dctvol_enc_stats *st)
{
    dctvol_encoder_io io;
    dctvol_mem_writer w;
    uint64_t bound;
    int r;
    memset(&io, 0, sizeof io);
    bound = dctvol_compress_bound(p); /* 0 for bad parameters: encode says why */
    if (!bound)
        bound = 1024;
    w.capacity = (size_t)(bound < (64u << 20) ? bound : (64u << 20));
    w.data = (uint8_t *)malloc(w.capacity);
    w.size = 0;
    io.in_ctx = (void *)(uintptr_t)ctx; /* read only: the slice readers take it as const */
    io.read_slices = read_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.alloc.alloc = t_alloc;
    io.alloc.free = t_free;
    r = dctvol_encode_format(p, NULL, major, NULL, &io, st);
    if (r) {
        free(w.data);
        return r;
    }
    *out = w.data;
    *out_size = w.size;
    return 0;
}

int t_encode_geom(const tvol *t, double s, const dctvol_geometry *g, unsigned threads, uint8_t **out,
                  size_t *out_size)
{
    return t_encode_tuned(t, s, NULL, g, threads, out, out_size);
}

int t_encode_tuned(const tvol *t, double s, const dctvol_enc_tuning *tune, const dctvol_geometry *g,
                   unsigned threads, uint8_t **out, size_t *out_size)
{
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_mem_writer w;
    uint64_t bound;
    int r;
    memset(&p, 0, sizeof p);
    memcpy(p.dims, t->dims, sizeof p.dims);
    p.type = t->type;
    p.bits = t->bits;
    p.qbits = t->qbits;
    p.scale = s;
    memset(&io, 0, sizeof io);
    bound = dctvol_compress_bound(&p);
    if (!bound)
        bound = 1024;
    bound += DCTVOL_GEOMETRY_BYTES;
    w.capacity = (size_t)(bound < (64u << 20) ? bound : (64u << 20));
    w.data = (uint8_t *)malloc(w.capacity);
    w.size = 0;
    io.in_ctx = (void *)(uintptr_t)t;
    io.read_slices = tvol_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.alloc.alloc = t_alloc;
    io.alloc.free = t_free;
    {
        const unsigned major = t->major ? t->major : DCTVOL_FORMAT_MAJOR;
        r = threads ? dctvol_encode_mt_format(&p, tune, major, g, &io, threads, NULL)
                    : dctvol_encode_format(&p, tune, major, g, &io, NULL);
    }
    if (r) {
        free(w.data);
        return r;
    }
    *out = w.data;
    *out_size = w.size;
    return 0;
}

void t_le_bytes(const int32_t *v, size_t n, unsigned type, uint8_t *out)
{
    size_t i;
    for (i = 0; i < n; i++) {
        const uint32_t u = (uint32_t)v[i];
        if (type == DCTVOL_U8) {
            out[i] = (uint8_t)(u & 0xffu);
        } else {
            out[2 * i] = (uint8_t)(u & 0xffu);
            out[2 * i + 1] = (uint8_t)(u >> 8 & 0xffu);
        }
    }
}

int32_t t_value(const void *buf, unsigned type, size_t i)
{
    if (type == DCTVOL_U8)
        return ((const uint8_t *)buf)[i];
    if (type == DCTVOL_U16)
        return ((const uint16_t *)buf)[i];
    return ((const int16_t *)buf)[i];
}

int32_t t_mb_voxel(const void *buf, unsigned type, unsigned x, unsigned y, unsigned z)
{
    return t_value(buf, type, ((size_t)z * 32 + y) * 32 + x);
}

int t_level_box(const dctvol_info *in, const dctvol_mb_info *mi, unsigned level, uint32_t g0[3], uint32_t n[3])
{
    unsigned a;
    int any = 1;
    for (a = 0; a < 3; a++) {
        uint32_t hi;
        dctvol_part_level_owned(in->dims[a], mi->pos[a], dctvol_info_overlap(in), level, &g0[a], &hi);
        any &= g0[a] <= hi;
        n[a] = g0[a] <= hi ? hi - g0[a] + 1 : 0;
    }
    return any;
}

/* The owned voxels of every macro-block; exact: through the residual layer. */
static int decode_whole(const uint8_t *file, size_t size, int exact, int32_t **out, dctvol_info *info)
{
    static dctvol_decoder dec; /* ~35 KiB: not on the stack of every test */
    dctvol_source src;
    dctvol_mem_reader m;
    dctvol_residual res;
    int32_t *v;
    void *buf;
    uint32_t mb;
    int r;
    dctvol_source_memory(&src, &m, file, size);
    r = dctvol_decoder_open(&dec, &src, NULL);
    if (r)
        return r;
    dctvol_decoder_info(&dec, info);
    memset(&res, 0, sizeof res);
    if (exact && (r = dctvol_decoder_residual(&dec, &res)) != 0)
        return r;
    v = (int32_t *)malloc((size_t)info->dims[0] * info->dims[1] * info->dims[2] * sizeof(int32_t));
    buf = malloc(DCTVOL_MB_VOXELS * 2);
    for (mb = 0; mb < info->mb_total; mb++) {
        dctvol_mb_info mi;
        uint32_t x, y, z;
        r = exact ? dctvol_decode_mb_exact(&dec, &res, mb, buf, DCTVOL_MB_VOXELS * 2)
                  : dctvol_decode_mb(&dec, mb, buf, DCTVOL_MB_VOXELS * 2);
        if (!r)
            r = dctvol_mb_info_get(&dec, mb, &mi);
        if (r)
            break;
        for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
            for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
                for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++)
                    v[((size_t)z * info->dims[1] + y) * info->dims[0] + x] =
                        t_mb_voxel(buf, info->type, x - mi.origin[0], y - mi.origin[1], z - mi.origin[2]);
    }
    free(buf);
    if (r) {
        free(v);
        return r;
    }
    *out = v;
    return 0;
}

int t_decode_all(const uint8_t *file, size_t size, int32_t **out, dctvol_info *info)
{
    return decode_whole(file, size, 0, out, info);
}

int t_source_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    t_source *ts = (t_source *)ctx;
    ts->calls++;
    if (ts->fail_at && ts->calls == ts->fail_at)
        return ts->short_read ? DCTVOL_E_EOF : DCTVOL_E_IO;
    if (ts->nlog < 64) {
        ts->log_off[ts->nlog] = off;
        ts->log_len[ts->nlog] = len;
        ts->nlog++;
    }
    if (off > ts->size || len > ts->size - off)
        return DCTVOL_E_EOF;
    memcpy(dst, ts->data + off, len);
    ts->bytes += len;
    return 0;
}

void t_source_init(t_source *ts, dctvol_source *src, const uint8_t *data, size_t size)
{
    memset(ts, 0, sizeof *ts);
    ts->data = data;
    ts->size = size;
    src->ctx = ts;
    src->read = t_source_read;
    src->size = size;
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

void t_fix_header_crc(uint8_t *file)
{
    wr32(file + 252, dctvol_crc32(0, file, 252));
}

void t_fix_tables_crc(uint8_t *file)
{
    uint32_t h = rd32(file + 12);
    wr32(file + h - 4, dctvol_crc32(0, file + 256, h - 260));
}

void t_fix_entry_crc(uint8_t *file, uint32_t mb)
{
    uint32_t h = rd32(file + 12);
    uint8_t *e = file + h + (size_t)mb * 48;
    wr32(e + 44, dctvol_crc32(0, e, 44));
}

int t_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    return tvol_slices(ctx, z, nz, dst);
}

int t_residual(const tvol *t, uint32_t max_error, uint8_t **file, size_t *size, uint64_t *added)
{
    return t_residual_mt(t, max_error, 0, file, size, added);
}

int t_residual_mt(const tvol *t, uint32_t max_error, unsigned threads, uint8_t **file, size_t *size, uint64_t *added)
{
    dctvol_encoder_io io;
    dctvol_mem_writer w;
    dctvol_source src;
    dctvol_mem_reader m;
    size_t own = (size_t)t->dims[0] * t->dims[1] * t->dims[2], cap;
    uint8_t *buf;
    int r;
    /* room for the layer's worst case: 30 bytes per voxel, 16 + 24 per macro-block, the blocks */
    cap = *size + 30 * own + 64 * 1024 + 16384;
    buf = (uint8_t *)realloc(*file, cap);
    if (!buf)
        return DCTVOL_E_NOMEM;
    *file = buf;
    memset(&io, 0, sizeof io);
    memset(&w, 0, sizeof w);
    w.data = buf;
    w.capacity = cap;
    w.size = *size;
    io.in_ctx = (void *)(uintptr_t)t;
    io.read_slices = tvol_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.alloc.alloc = t_alloc;
    io.alloc.free = t_free;
    dctvol_source_memory(&src, &m, buf, *size);
    r = threads ? dctvol_residual_append_mt(&src, max_error, &io, threads, added)
                : dctvol_residual_append(&src, max_error, &io, added);
    if (!r)
        *size = w.size;
    return r;
}

int t_decode_exact(const uint8_t *file, size_t size, int32_t **out, dctvol_info *info)
{
    return decode_whole(file, size, 1, out, info);
}
