/*
 * tool_stream.h - a forward-only dctvol_source over a pipe, FIFO or socket.
 *
 * The decoder reads through a positional callback (dctvol_read_fn). A pipe
 * can only be read once, front to back, and a .dcv in file order is
 *
 *     [header + tables: H bytes][index: 48 M][DC section][AC section]
 *
 * while decoding macro-block k needs index entry k, DC segment k and AC
 * segment k: the whole index and DC section go by before the first AC
 * segment. So this source keeps
 *   - the header and tables in a fixed buffer (H is at most
 *     TOOL_STREAM_HEADER_MAX by the format);
 *   - the index and DC section ("the spool", 48 M + DC size bytes, 1-3 % of
 *     a file) in memory when it is at most the spool cap (1 MiB by
 *     default), otherwise in an anonymous temporary file in $TMPDIR (created
 *     with mkstemp and unlinked at once, so nothing is left behind even if
 *     the process is killed);
 *   - the AC section through a window of TOOL_STREAM_WINDOW bytes that only
 *     moves forward.
 * Memory is therefore bounded whatever the size of the volume. The caller
 * must read the AC section in increasing offsets (decode the macro-blocks in
 * file order, as a valid file stores their AC segments in that order); a
 * read behind the window fails with a message saying so.
 */
#ifndef DCTVOL_TOOL_STREAM_H
#define DCTVOL_TOOL_STREAM_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"

/* Largest header + tables + CRC: 256 + 96 (DC table) + 1056 (AC table) + 4. */
#define TOOL_STREAM_HEADER_MAX 1412
/* Bytes of the forward window over the AC section (and of the staging
 * buffer that fills the spool file): more than the largest read the decoder
 * makes (DCTVOL_IO_BUF) and than the largest AC segment (173760 bytes). */
#define TOOL_STREAM_WINDOW (256u * 1024u)
/* Default largest spool kept in memory; DCTVOL_STREAM_SPOOL_MEM (bytes, in
 * the environment) overrides it, 0 sends every spool to a file. */
#define TOOL_STREAM_SPOOL_MEM (1024u * 1024u)

typedef struct tool_stream {
    int fd;                  /* read forward only */
    const char *name;        /* for messages ("stdin", a path) */
    uint64_t pos;            /* bytes taken from fd so far */
    uint8_t head[TOOL_STREAM_HEADER_MAX];
    size_t head_len;         /* bytes of the header held, from offset 0 */
    /* layout, set by tool_stream_layout after dctvol_decoder_open */
    int have_layout;
    uint64_t h;              /* header size = index offset */
    uint64_t ac_off;         /* AC section offset = end of the spool */
    uint64_t end;            /* file size */
    /* spool of [h, ac_off) */
    uint64_t spool_size;
    uint64_t spooled;        /* bytes of it stored so far */
    size_t spool_mem_max;    /* the cap */
    uint8_t *spool_mem;      /* the spool in memory, or NULL */
    int spool_fd;            /* the spool file, or -1 */
    /* window over the AC section: file bytes [wbase, wbase + wlen) */
    uint8_t *win;            /* TOOL_STREAM_WINDOW bytes */
    uint64_t wbase;
    size_t wlen;
    char msg[240];           /* why the last read failed, "" if the decoder knows */
} tool_stream;

/*
 * Set s up to read fd (not closed by tool_stream_close). name is used in
 * messages only. Allocates the window. 0, or -1 with s->msg set.
 */
int tool_stream_init(tool_stream *s, int fd, const char *name);

/* Fill src with tool_stream_read over s (size unknown: 0). */
void tool_stream_source(tool_stream *s, dctvol_source *src);

/*
 * Give s the section layout that dctvol_decoder_open checked (info of the
 * decoder reading through s) and set up the spool: memory when it fits the
 * cap, else a temporary file. 0, or -1 with s->msg set.
 */
int tool_stream_layout(tool_stream *s, const dctvol_info *info);

/*
 * dctvol_read_fn over a tool_stream (ctx). Serves the header, the spool and
 * the window, reading fd forward as far as needed. DCTVOL_E_EOF when the
 * stream ends before offset + len; DCTVOL_E_IO with s->msg set for a read
 * error, a spool file error, or a read behind the window.
 */
int tool_stream_read(void *ctx, uint64_t offset, void *dst, size_t len);

/* True when the source's fd is a pipe, FIFO, socket or character device:
 * something to read with a tool_stream rather than positionally. */
int tool_stream_wanted(int fd);

/* Free the window and the spool (closing the spool file removes it). */
void tool_stream_close(tool_stream *s);

#endif /* DCTVOL_TOOL_STREAM_H */
