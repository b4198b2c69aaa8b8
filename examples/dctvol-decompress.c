/*
 * dctvol-decompress - decode a whole .dcv volume back to raw little-endian
 * voxels. Macro-blocks are decoded one at a time in file order; each voxel
 * is taken from the macro-block that owns it (eq. 13-14: own_lo..own_hi of
 * dctvol_mb_info).
 *
 * Output. A regular output file is written positionally: the owned voxels of
 * a run of macro-blocks along x (one row of the grid, or a part of it that
 * fits ROW_BUF_MAX bytes) are gathered and written where they belong, so
 * memory does not depend on the size of the volume. A pipe, a device or
 * standard output ("-") needs raster order (x fastest, slice by slice): a
 * slab of owned slices (at most 32 x X x Y voxels) is gathered and written
 * when its last macro-block is done, so memory is one slab whatever the
 * depth of the volume.
 *
 * --reduce N (2, 4, 8) writes the volume at level log2 N instead
 * (dctvol_decode_mb_level): ceil(dims / N) cells, each taken from the
 * macro-block that owns it (dctvol_part_level_owned), through the same writers.
 *
 * Input. A .dcv file is read positionally. Standard input ("-"), a pipe, a
 * FIFO or a socket is read once, front to back, through tool_stream.h: the
 * index and DC section are spooled (memory, or a temporary file when large)
 * and the AC section streams through a forward window.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#include "dctvol_thread.h"
#include "tool.h"
#include "tool_stream.h"

/* Largest gathering buffer of the positional writer (4 MiB): a whole row of
 * macro-blocks fits for X up to 2234 (u16) or 4496 (u8), so that each slice
 * of the row is one write; wider rows are cut into runs of macro-blocks. */
#ifndef ROW_BUF_MAX
#define ROW_BUF_MAX (4u << 20)
#endif
/* Owned voxels of a macro-block along an axis, at most (format 1: 30 for
 * the first of several, 29 for the others, a lone one up to 32; format 2:
 * 32). */
#define OWN_MAX DCTVOL_MB

static void usage(void)
{
    printf("usage: dctvol-decompress IN.dcv|- OUT.raw|- [--reduce N] [--threads N] [--lossy] [--max-voxels N]\n"
           "\n"
           "Decodes every macro-block of IN.dcv and writes the volume as a headerless raw\n"
           "file: X*Y*Z voxels of the file's type, x fastest, little-endian (use\n"
           "dctvol-info to see the dimensions and type). --max-voxels N refuses a file of\n"
           "more voxels (default 2^36).\n"
           "\n"
           "--reduce N (2, 4 or 8) writes the volume at 1/N of its resolution, a preview\n"
           "from the DCT itself: ceil(X/N)*ceil(Y/N)*ceil(Z/N) voxels, each the 8^3 block\n"
           "under the cell's centre low-passed to its first 8/N harmonics (N = 8: block\n"
           "means, from the DC section alone). Its spacing is N times the file's, its\n"
           "first voxel's centre (N-1)/2 voxels in (docs/ACCURACY.md, Levels).\n"
           "\n"
           "IN \"-\" reads the .dcv from standard input, once and front to back (a pipe,\n"
           "FIFO or socket given by name is read the same way): the index and DC section\n"
           "(about 1-3%% of the file) are kept in memory up to 1 MiB, beyond that in a\n"
           "temporary file in $TMPDIR, removed at once. OUT \"-\" writes to standard output.\n"
           "\n"
           "Memory: writing a regular file takes at most a few MiB whatever the volume;\n"
           "writing a pipe, device or standard output needs raster order, hence one slab\n"
           "of up to 32 slices (32*X*Y voxels). See docs/STREAMING.md.\n"
           "\n"
           "--threads N decodes on N workers (1..256; default: the online processors),\n"
           "each with its own decoder (about 100 KiB); the output is the same for every N.\n"
           "A stream (IN \"-\", a pipe) is read once in order, so it is decoded on one.\n"
           "\n"
           "A lossless or error-bounded file (dctvol-compress --lossless, --max-error; format\n"
           "1.2) is written exact or within its bound, from its residual layer (from a\n"
           "file, not a stream); --lossy writes its lossy layer instead, as --reduce does.\n");
}

/* The level written (--reduce): 0 full resolution, else 1..3; the file's
 * partition (dctvol_info_overlap). */
static unsigned g_level, g_overlap;

/* What macro-blocks i0..i1 own along an axis of L voxels at g_level:
 * voxels or cells [lo, hi]; 0 if none (a run may own no cell at a level). */
static int run_owned(uint32_t L, uint32_t i0, uint32_t i1, uint32_t *lo, uint32_t *hi)
{
    uint32_t i, a, b;
    int any = 0;
    for (i = i0; i <= i1; i++) {
        if (g_level)
            dctvol_part_level_owned(L, i, g_overlap, g_level, &a, &b);
        else
            dctvol_part_owned(L, i, g_overlap, &a, &b);
        if (a > b)
            continue;
        if (!any)
            *lo = a;
        *hi = b;
        any = 1;
    }
    return any;
}

/* Most voxels (cells) along an axis of L voxels (n macro-blocks) that runs
 * of `run` consecutive macro-blocks own. */
static uint32_t max_owned(uint32_t L, uint32_t n, uint32_t run)
{
    uint32_t i, lo, hi, end, most = 1;
    for (i = 0; i < n; i += run) {
        end = i + run < n ? i + run : n;
        if (run_owned(L, i, end - 1, &lo, &hi) && hi - lo + 1 > most)
            most = hi - lo + 1;
    }
    return most;
}

#define PUT_GEOMETRY 1 /* put's own error: a positive code, not a DCTVOL_E_* */

/* A box of voxels in memory, x fastest: [x0, x0+w) x [y0, y0+h) x [z0, z0+d). */
typedef struct box {
    void *buf;
    uint32_t x0, y0, z0, w, h, d;
} box;

/* The owned box lies inside the macro-block and inside b. */
static int geometry_ok(const dctvol_mb_info *m, const uint32_t dims[3], const box *b)
{
    const uint32_t lo[3] = {b->x0, b->y0, b->z0}, ext[3] = {b->w, b->h, b->d};
    int k;
    for (k = 0; k < 3; k++)
        if (m->own_lo[k] > m->own_hi[k] || m->own_hi[k] >= dims[k] ||
            m->own_lo[k] < m->origin[k] || m->own_hi[k] - m->origin[k] >= m->size[k] ||
            m->size[k] > DCTVOL_MB || m->own_lo[k] < lo[k] || m->own_hi[k] - lo[k] >= ext[k])
            return 0;
    return 1;
}

/* Copy the owned part of a decoded macro-block into the box. */
static void place(const dctvol_mb_info *m, const void *mb, const box *b, unsigned bytes)
{
    size_t row = (size_t)(m->own_hi[0] - m->own_lo[0] + 1) * bytes;
    uint32_t y, z;
    for (z = m->own_lo[2]; z <= m->own_hi[2]; z++)
        for (y = m->own_lo[1]; y <= m->own_hi[1]; y++) {
            size_t src = (((size_t)(z - m->origin[2]) * DCTVOL_MB + (y - m->origin[1])) *
                              DCTVOL_MB +
                          (m->own_lo[0] - m->origin[0])) *
                         bytes;
            size_t dst = (((size_t)(z - b->z0) * b->h + (y - b->y0)) * b->w + (m->own_lo[0] - b->x0)) *
                         bytes;
            memcpy((unsigned char *)b->buf + dst, (const unsigned char *)mb + src, row);
        }
}

/* dctvol_pool_decode's put: the owned voxels of a decoded macro-block into
 * the box (the macro-blocks of one call own disjoint parts of it, so the
 * workers' calls need no lock). */
typedef struct put_ctx {
    const dctvol_info *info;
    box *b;
    unsigned bytes;
    uint32_t bad_mb; /* geometry outside the box */
} put_ctx;


static int put_mb(void *ctx, uint32_t mb, const dctvol_mb_info *m, const void *voxels)
{
    put_ctx *pc = (put_ctx *)ctx;
    if (!geometry_ok(m, pc->info->dims, pc->b)) {
        pc->bad_mb = mb;
        return PUT_GEOMETRY;
    }
    place(m, voxels, pc->b, pc->bytes);
    return 0;
}

/* Macro-block mb at g_level into the box: its owned cells (if any). */
static int place_level(dctvol_decoder *dec, const dctvol_info *info, uint32_t mb, void *buf, size_t size,
                       const box *b, unsigned bytes)
{
    const uint32_t pos[3] = {mb % info->mb_count[0], mb / info->mb_count[0] % info->mb_count[1],
                             mb / info->mb_count[0] / info->mb_count[1]};
    const uint32_t blo[3] = {b->x0, b->y0, b->z0}, ext[3] = {b->w, b->h, b->d};
    uint32_t lo[3], hi[3], n[3], y, z, a;
    int err;
    for (a = 0; a < 3; a++) {
        dctvol_part_level_owned(info->dims[a], pos[a], dctvol_info_overlap(info), g_level, &lo[a], &hi[a]);
        if (lo[a] > hi[a])
            return 0;
        if (lo[a] < blo[a] || hi[a] - blo[a] >= ext[a])
            return PUT_GEOMETRY;
        n[a] = hi[a] - lo[a] + 1;
    }
    if ((err = dctvol_decode_mb_level(dec, mb, g_level, lo, n, buf, size)) != 0)
        return err;
    for (z = 0; z < n[2]; z++)
        for (y = 0; y < n[1]; y++)
            memcpy((unsigned char *)b->buf +
                       (((size_t)(lo[2] + z - b->z0) * b->h + (lo[1] + y - b->y0)) * b->w + (lo[0] - b->x0)) * bytes,
                   (const unsigned char *)buf + ((size_t)z * n[1] + y) * n[0] * bytes, (size_t)n[0] * bytes);
    return 0;
}

/* pwrite all of n bytes at off: 0, or -1 with errno set. */
static int put_at(int fd, const void *p, size_t n, uint64_t off)
{
    const unsigned char *c = (const unsigned char *)p;
    while (n > 0) {
        ssize_t w;
        if ((uint64_t)(off_t)off != off || (off_t)off < 0) {
            errno = EFBIG; /* a 32-bit off_t */
            return -1;
        }
        w = pwrite(fd, c, n, (off_t)off);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = EIO;
            return -1;
        }
        c += w;
        n -= (size_t)w;
        off += (uint64_t)w;
    }
    return 0;
}

/* Write box b (converted to little-endian in place) where it belongs in a raw
 * file of dims: one write per slice when b spans whole rows, else per row. */
static int write_box(int fd, box *b, const uint32_t dims[3], unsigned type, unsigned bytes)
{
    size_t rowb = (size_t)b->w * bytes;
    uint32_t y, z;
    tool_host_to_le(b->buf, (size_t)b->w * b->h * b->d, type);
    for (z = 0; z < b->d; z++) {
        const unsigned char *p = (const unsigned char *)b->buf + (size_t)z * b->h * rowb;
        uint64_t off = (((uint64_t)(b->z0 + z) * dims[1] + b->y0) * dims[0] + b->x0) * bytes;
        if (b->w == dims[0]) {
            if (put_at(fd, p, rowb * b->h, off) != 0)
                return -1;
            continue;
        }
        for (y = 0; y < b->h; y++, p += rowb, off += (uint64_t)dims[0] * bytes)
            if (put_at(fd, p, rowb, off) != 0)
                return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static dctvol_decoder dec;
    static uint16_t mbuf[DCTVOL_MB_VOXELS]; /* one macro-block, either type */
    static tool_stream ts;
    const char *in_path, *out_path, *in_name;
    dctvol_source src;
    dctvol_info info;
    dctvol_mb_info m;
    tool_out out;
    box b;
    unsigned bytes;
    uint32_t pz, py, px, px_end, lo, hi, depth = 1, mb, group, k;
    size_t bufsize;
    FILE *f = NULL, *of;
    int err, streaming = 0, positional, to_stdout, rc = TOOL_EXIT_FAIL, fd = -1, i;
    uint64_t vol_bytes;
    uint32_t odims[3] = {0, 0, 0}; /* of the output: dims, or the level's (set below) */
    unsigned threads = 0;
    int lossy = 0;
    dctvol_residual res;
    dctvol_pool *pool = NULL;
    put_ctx pc;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 3 || (argv[1][0] == '-' && argv[1][1] != '\0') ||
        (argv[2][0] == '-' && argv[2][1] != '\0'))
        tool_usage_error(NULL, "needs an input and an output file (or -)");
    for (i = 3; i < argc; i++)
        if (strcmp(argv[i], "--lossy") == 0)
            lossy = 1;
        else if (!tool_threads_opt(argc, argv, &i, &threads) && !tool_limits_opt(argc, argv, &i) &&
                 !tool_reduce_opt(argc, argv, &i, &g_level))
            tool_usage_error(argv[i], "unknown option");
    in_path = argv[1];
    out_path = argv[2];
    to_stdout = strcmp(out_path, "-") == 0;
    ts.spool_fd = -1;
    memset(&b, 0, sizeof b);

    if (strcmp(in_path, "-") == 0) {
        in_name = "stdin";
        streaming = 1;
        if (tool_stream_init(&ts, 0, in_name) != 0)
            goto fail_stream;
    } else {
        in_name = in_path;
        f = fopen(in_path, "rb");
        if (f == NULL) {
            tool_error(in_path, "cannot open");
            return TOOL_EXIT_FAIL;
        }
        if (tool_stream_wanted(fileno(f))) {
            streaming = 1;
            if (tool_stream_init(&ts, fileno(f), in_name) != 0)
                goto fail_stream;
        }
    }
    /* a file: positional reads on its descriptor (pread), which several
     * decoders may share */
    if (streaming)
        tool_stream_source(&ts, &src);
    else if ((fd = fileno(f)) < 0 || (err = dctvol_source_fd(&src, &fd)) != 0) {
        tool_error_code(in_name, fd < 0 ? DCTVOL_E_IO : err);
        goto done;
    }
    if ((err = dctvol_decoder_open(&dec, &src, &tool_dcv_limits)) != 0 ||
        (err = dctvol_decoder_info(&dec, &info)) != 0) {
        if (streaming && ts.msg[0])
            goto fail_stream;
        tool_error_code(in_name, err);
        goto done;
    }
    if (streaming && tool_stream_layout(&ts, &info) != 0)
        goto fail_stream;
    /* the residual layer (format 1.2): the exact voxels, unless --lossy or a level */
    memset(&res, 0, sizeof res);
    if (!lossy && !g_level && info.format_minor >= 2) {
        if (streaming) {
            tool_error(in_name, "the residual layer (lossless or error-bounded voxels) is at the file's end: "
                                "decode from a file, or give --lossy for the lossy layer");
            goto done;
        }
        if ((err = dctvol_decoder_residual(&dec, &res)) != 0) {
            tool_error_code(in_name, err);
            goto done;
        }
    }
    /* the workers decode whole macro-blocks (with the residual layer if any): a level is decoded on one */
    threads = streaming || g_level ? 1 : tool_threads(threads);
    if (threads > 1 && ((err = dctvol_pool_new(&pool, &src, NULL, threads, NULL)) != 0 ||
                        (res.present && (err = dctvol_pool_set_residual(pool, &res)) != 0))) {
        tool_error_code(in_name, err);
        goto done;
    }
    bytes = tool_type_bytes(info.type);
    for (k = 0; k < 3; k++)
        odims[k] = g_level ? dctvol_level_dim(info.dims[k], g_level) : info.dims[k];
    if (tool_volume_bytes(odims, info.type, &vol_bytes) != 0) {
        tool_error(in_name, "volume too large");
        goto done;
    }

    if (to_stdout) {
        of = stdout;
        positional = 0;
        out.f = NULL;
        out.tmp = NULL;
    } else {
        if (tool_out_open(&out, out_path) != 0)
            goto done;
        of = out.f;
        positional = out.tmp != NULL; /* a regular file of our own */
    }

    /* The box: a run of up to `group` macro-blocks of a grid row
     * (positional), or a slab of whole slices. */
    g_overlap = dctvol_info_overlap(&info);
    depth = max_owned(info.dims[2], info.mb_count[2], 1);
    if (positional) {
        uint32_t height = max_owned(info.dims[1], info.mb_count[1], 1);
        group = (uint32_t)(ROW_BUF_MAX / ((size_t)OWN_MAX * height * depth * bytes));
        if (group < 1)
            group = 1;
        if (group > info.mb_count[0])
            group = info.mb_count[0];
        bufsize = (size_t)max_owned(info.dims[0], info.mb_count[0], group) * height * depth * bytes;
    } else {
        size_t slice = (size_t)odims[0] * odims[1];
        group = info.mb_count[0];
        if (slice > SIZE_MAX / bytes / depth) {
            tool_error(in_name, "out of memory for a slab of %lu slices", (unsigned long)depth);
            goto fail;
        }
        bufsize = slice * bytes * depth;
    }
    b.buf = malloc(bufsize);
    if (b.buf == NULL) {
        tool_error(in_name, "out of memory for %s of %lu bytes", positional ? "a row" : "a slab",
                   (unsigned long)bufsize);
        goto fail;
    }

    for (pz = 0; pz < info.mb_count[2]; pz++) {
        if (!run_owned(info.dims[2], pz, pz, &lo, &hi))
            continue; /* owns no cell at the level */
        b.z0 = lo;
        b.d = hi - lo + 1;
        if (!positional) {
            b.x0 = b.y0 = 0;
            b.w = odims[0];
            b.h = odims[1];
        }
        /* File order is x fastest, then y, then z. */
        for (py = 0; py < info.mb_count[1]; py++) {
            for (px = 0; px < info.mb_count[0]; px = px_end) {
                px_end = px + group < info.mb_count[0] ? px + group : info.mb_count[0];
                if (positional) {
                    uint32_t xlo, xhi, ylo, yhi;
                    if (!run_owned(info.dims[0], px, px_end - 1, &xlo, &xhi) ||
                        !run_owned(info.dims[1], py, py, &ylo, &yhi))
                        continue;
                    b.x0 = xlo;
                    b.w = xhi - xlo + 1;
                    b.y0 = ylo;
                    b.h = yhi - ylo + 1;
                }
                if (pool != NULL) {
                    /* the run on the workers */
                    pc.info = &info;
                    pc.b = &b;
                    pc.bytes = bytes;
                    pc.bad_mb = UINT32_MAX;
                    mb = (pz * info.mb_count[1] + py) * info.mb_count[0] + px;
                    err = dctvol_pool_decode(pool, mb, px_end - px, put_mb, &pc);
                    if (err == PUT_GEOMETRY) {
                        tool_error(in_name, "macro-block %lu: owned voxels outside the slab",
                                   (unsigned long)pc.bad_mb);
                        goto fail;
                    }
                    if (err != 0) {
                        tool_error_mb(in_name, err, dctvol_pool_error_mb(pool));
                        goto fail;
                    }
                }
                for (k = px; pool == NULL && k < px_end; k++) {
                    mb = (pz * info.mb_count[1] + py) * info.mb_count[0] + k;
                    if (g_level) {
                        err = place_level(&dec, &info, mb, mbuf, sizeof mbuf, &b, bytes);
                        if (err == PUT_GEOMETRY) {
                            tool_error(in_name, "macro-block %lu: owned cells outside the slab", (unsigned long)mb);
                            goto fail;
                        }
                        if (err != 0) {
                            if (streaming && ts.msg[0])
                                tool_error(in_name, "macro-block %lu: %s", (unsigned long)mb, ts.msg);
                            else
                                tool_error_decoder(in_name, &dec, err, mb);
                            goto fail;
                        }
                        continue;
                    }
                    if ((err = dctvol_mb_info_get(&dec, mb, &m)) != 0 ||
                        (err = res.present ? dctvol_decode_mb_exact(&dec, &res, mb, mbuf, sizeof mbuf)
                                           : dctvol_decode_mb(&dec, mb, mbuf, sizeof mbuf)) != 0) {
                        if (streaming && ts.msg[0])
                            tool_error(in_name, "macro-block %lu: %s", (unsigned long)mb, ts.msg);
                        else
                            tool_error_decoder(in_name, &dec, err, mb);
                        goto fail;
                    }
                    if (!geometry_ok(&m, info.dims, &b)) {
                        tool_error(in_name, "macro-block %lu: owned voxels outside the slab",
                                   (unsigned long)mb);
                        goto fail;
                    }
                    place(&m, mbuf, &b, bytes);
                }
                if (positional && write_box(fileno(of), &b, odims, info.type, bytes) != 0) {
                    tool_error(out_path, "write failed: %s", strerror(errno));
                    goto fail;
                }
            }
        }
        if (!positional) {
            size_t n = (size_t)odims[0] * odims[1] * b.d;
            tool_host_to_le(b.buf, n, info.type);
            if (fwrite(b.buf, bytes, n, of) != n) {
                tool_error(to_stdout ? "stdout" : out_path, "write failed");
                goto fail;
            }
        }
    }
    free(b.buf);
    memset(&b, 0, sizeof b);
    if (to_stdout) {
        if (fflush(stdout) != 0 || ferror(stdout)) {
            tool_error("stdout", "write failed: %s", strerror(errno));
            goto done;
        }
        rc = 0;
    } else {
        rc = tool_out_commit(&out) == 0 ? 0 : TOOL_EXIT_FAIL;
    }
    goto done;

fail_stream:
    tool_error(in_name, "%s", ts.msg);
    goto done;
fail:
    if (!to_stdout)
        tool_out_abort(&out);
    free(b.buf);
done:
    dctvol_pool_free(pool);
    if (streaming)
        tool_stream_close(&ts);
    if (f != NULL)
        fclose(f);
    return rc;
}
