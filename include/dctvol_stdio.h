/*
 * dctvol_stdio.h - optional stdio and POSIX file helpers for dctvol.
 *
 * Ready-made callbacks that connect dctvol's positional read/write and slice
 * callbacks (see dctvol.h) to FILE* streams and file descriptors. They live
 * apart from dctvol.h so that the core header needs only <stdint.h> and
 * <stddef.h>; the implementation is lib/stdio.c (uses fseeko/ftello/pread,
 * i.e. a POSIX system).
 *
 * Conventions are those of dctvol.h: 0 on success, a negative DCTVOL_E_*
 * code otherwise; the context pointer comes first. None of these helpers
 * allocates memory or keeps state of its own besides the stream position, so
 * a FILE* helper must not be used from two threads on one stream at once
 * (dctvol_fd_read may: pread does not move a shared position).
 */
#ifndef DCTVOL_STDIO_H
#define DCTVOL_STDIO_H

#include <stdio.h>

#include "dctvol.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * dctvol_read_fn over a FILE* (ctx is the FILE*): seeks to offset and reads
 * len bytes. Returns 0 when all len bytes were read, DCTVOL_E_EOF when the
 * file ends first, DCTVOL_E_IO on a read or seek error (or an offset the
 * platform's off_t cannot hold). The stream must be seekable and opened for
 * reading ("rb"); its position afterwards is unspecified.
 */
DCTVOL_API int dctvol_file_read(void *ctx, uint64_t offset, void *dst, size_t len);

/*
 * dctvol_read_fn over a file descriptor (ctx points to an int holding the
 * descriptor): pread() in a loop, retrying on EINTR and short reads. Same
 * return values as dctvol_file_read. Does not move the descriptor's offset,
 * so it may serve several decoders on several threads at once.
 */
DCTVOL_API int dctvol_fd_read(void *ctx, uint64_t offset, void *dst, size_t len);

/*
 * Fill src to read from the seekable stream f through dctvol_file_read, with
 * src->size set to the length of the file (found with fseeko/ftello; the
 * stream position is restored). f must outlive every use of src. Returns 0,
 * DCTVOL_E_ARG for NULL arguments, DCTVOL_E_IO when the length cannot be
 * found (e.g. a pipe).
 */
DCTVOL_API int dctvol_source_file(dctvol_source *src, FILE *f);

/*
 * Fill src to read from the descriptor *fd through dctvol_fd_read, with
 * src->size from fstat() (0 when it is not a regular file). fd must outlive
 * every use of src. Returns 0, DCTVOL_E_ARG or DCTVOL_E_IO.
 */
DCTVOL_API int dctvol_source_fd(dctvol_source *src, int *fd);

/*
 * dctvol_write_fn over a FILE* (ctx is the FILE*) opened for writing ("wb"):
 * writes len bytes at offset (seeking only when the stream is not already
 * there, so sequential writes stay buffered). Returns 0 or DCTVOL_E_IO. The
 * caller still has to fflush/fclose the stream and check for errors there:
 * a buffered write can fail late.
 */
DCTVOL_API int dctvol_file_write(void *ctx, uint64_t offset, const void *src, size_t len);

/*
 * A headerless raw volume in a file, for dctvol_raw_read_slices: voxels of
 * the given type, little-endian, x fastest then y then z, starting at byte
 * base of f. The caller fills every field; f must be seekable and outlive the
 * use.
 */
typedef struct dctvol_raw_file {
    FILE *f;
    uint64_t base;       /* byte offset of voxel (0, 0, 0) */
    uint32_t dims[3];    /* X, Y, Z, each >= 1 */
    unsigned type;       /* DCTVOL_U8, DCTVOL_U16 or DCTVOL_I16 */
} dctvol_raw_file;

/*
 * dctvol_slices_fn over a dctvol_raw_file (ctx points to it): reads slices
 * z..z+nz-1 at base + z*X*Y*bytes into dst, converted from little-endian to
 * host order (the host's byte order is found at run time). dst holds
 * nz*X*Y voxels of the type. Returns 0, DCTVOL_E_ARG for a bad context or a
 * range outside the volume (or sizes that overflow), DCTVOL_E_EOF when the
 * file is shorter than the volume, DCTVOL_E_IO on a read error.
 */
DCTVOL_API int dctvol_raw_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_STDIO_H */
