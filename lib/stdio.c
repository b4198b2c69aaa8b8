/*
 * stdio.c - FILE* and file-descriptor callbacks (dctvol_stdio.h).
 *
 * Thin adapters from dctvol's positional callbacks to fseeko/fread/fwrite
 * and pread. Every size product and offset sum is checked before use; an
 * offset that the host's off_t cannot represent is an I/O error rather than
 * a silent wrap. The raw slice reader converts little-endian 16-bit voxels to
 * host order, with the host's byte order found at run time so that the same
 * object code is right on big-endian machines.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "dctvol_stdio.h"

/* Largest value of off_t (a signed integer type of sizeof(off_t) bytes). */
static uint64_t off_max(void)
{
    return ((uint64_t)1 << (sizeof(off_t) * CHAR_BIT - 1)) - 1;
}

/* offset and offset + len both fit in off_t. */
static int range_ok(uint64_t offset, size_t len)
{
    uint64_t m = off_max();
    return offset <= m && (uint64_t)len <= m - offset;
}

/* Seek f to offset unless it is already there. */
static int seek_to(FILE *f, uint64_t offset)
{
    off_t cur = ftello(f);
    if (cur >= 0 && (uint64_t)cur == offset)
        return 0;
    return fseeko(f, (off_t)offset, SEEK_SET) == 0 ? 0 : -1;
}

int dctvol_file_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    FILE *f = (FILE *)ctx;
    size_t got;

    if (f == NULL || (dst == NULL && len > 0))
        return DCTVOL_E_ARG;
    if (len == 0)
        return 0;
    if (!range_ok(offset, len))
        return DCTVOL_E_IO;
    /* fseeko also clears an end-of-file indicator left by an earlier read. */
    if (fseeko(f, (off_t)offset, SEEK_SET) != 0)
        return DCTVOL_E_IO;
    got = fread(dst, 1, len, f);
    if (got == len)
        return 0;
    return ferror(f) ? DCTVOL_E_IO : DCTVOL_E_EOF;
}

int dctvol_fd_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    const int *fdp = (const int *)ctx;
    uint8_t *p = (uint8_t *)dst;

    if (fdp == NULL || *fdp < 0 || (dst == NULL && len > 0))
        return DCTVOL_E_ARG;
    if (!range_ok(offset, len))
        return DCTVOL_E_IO;
    while (len > 0) {
        /* pread's count is limited to SSIZE_MAX. */
        size_t chunk = len > (size_t)SSIZE_MAX ? (size_t)SSIZE_MAX : len;
        ssize_t n = pread(*fdp, p, chunk, (off_t)offset);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return DCTVOL_E_IO;
        }
        if (n == 0)
            return DCTVOL_E_EOF;
        p += n;
        len -= (size_t)n;
        offset += (uint64_t)n;
    }
    return 0;
}

int dctvol_source_file(dctvol_source *src, FILE *f)
{
    off_t here, end;

    if (src == NULL || f == NULL)
        return DCTVOL_E_ARG;
    here = ftello(f);
    if (here < 0 || fseeko(f, 0, SEEK_END) != 0)
        return DCTVOL_E_IO;
    end = ftello(f);
    if (fseeko(f, here, SEEK_SET) != 0 || end < 0)
        return DCTVOL_E_IO;
    src->ctx = f;
    src->read = dctvol_file_read;
    src->size = (uint64_t)end;
    return 0;
}

int dctvol_source_fd(dctvol_source *src, int *fd)
{
    struct stat st;

    if (src == NULL || fd == NULL || *fd < 0)
        return DCTVOL_E_ARG;
    if (fstat(*fd, &st) != 0)
        return DCTVOL_E_IO;
    src->ctx = fd;
    src->read = dctvol_fd_read;
    src->size = (S_ISREG(st.st_mode) && st.st_size > 0) ? (uint64_t)st.st_size : 0;
    return 0;
}

int dctvol_file_write(void *ctx, uint64_t offset, const void *src, size_t len)
{
    FILE *f = (FILE *)ctx;

    if (f == NULL || (src == NULL && len > 0))
        return DCTVOL_E_ARG;
    if (len == 0)
        return 0;
    if (!range_ok(offset, len))
        return DCTVOL_E_IO;
    if (seek_to(f, offset) != 0)
        return DCTVOL_E_IO;
    return fwrite(src, 1, len, f) == len ? 0 : DCTVOL_E_IO;
}

/* 1 when the host stores the low byte of a uint16_t first. */
static int host_little_endian(void)
{
    uint16_t probe = 1;
    uint8_t first;
    memcpy(&first, &probe, 1);
    return first == 1;
}

int dctvol_raw_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const dctvol_raw_file *r = (const dctvol_raw_file *)ctx;
    uint64_t bytes, slice, start, total;
    int err;

    if (r == NULL || r->f == NULL || dst == NULL)
        return DCTVOL_E_ARG;
    if (r->type == DCTVOL_U8)
        bytes = 1;
    else if (r->type == DCTVOL_U16 || r->type == DCTVOL_I16)
        bytes = 2;
    else
        return DCTVOL_E_ARG;
    if (r->dims[0] == 0 || r->dims[1] == 0 || r->dims[2] == 0)
        return DCTVOL_E_ARG;
    if (nz == 0)
        return 0;
    if (z >= r->dims[2] || nz > r->dims[2] - z)
        return DCTVOL_E_ARG;

    /* X*Y*bytes < 2^24 * 2^24 * 2 cannot overflow 64 bits; the products with
     * z and nz can, and the byte count must also fit in size_t. */
    slice = (uint64_t)r->dims[0] * r->dims[1] * bytes;
    if (slice > UINT64_MAX / r->dims[2])
        return DCTVOL_E_ARG;
    start = slice * z;
    total = slice * nz;
    if (total > (uint64_t)SIZE_MAX || start > UINT64_MAX - r->base)
        return DCTVOL_E_ARG;

    err = dctvol_file_read(r->f, r->base + start, dst, (size_t)total);
    if (err != 0)
        return err;

    if (bytes == 2 && !host_little_endian()) {
        /* The bytes are (lo, hi) pairs; rebuild each value arithmetically. */
        uint8_t *p = (uint8_t *)dst;
        uint64_t i, n = total / 2;
        for (i = 0; i < n; i++, p += 2) {
            uint16_t v = (uint16_t)(p[0] | (p[1] << 8));
            memcpy(p, &v, 2);
        }
    }
    return 0;
}
