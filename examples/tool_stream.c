/*
 * tool_stream.c - the forward-only source of tool_stream.h: a .dcv read once,
 * front to back, from a pipe, FIFO or socket, served to the decoder's
 * positional reads from a header buffer, a spool (memory or an unlinked
 * temporary file) for the index and DC section, and a forward window over
 * the AC section.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "tool.h"
#include "tool_stream.h"

static int say(tool_stream *s, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Keep the first message: it names the cause, later ones the consequences. */
static int say(tool_stream *s, int code, const char *fmt, ...)
{
    va_list ap;
    if (s->msg[0] == '\0') {
        va_start(ap, fmt);
        vsnprintf(s->msg, sizeof s->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

int tool_stream_wanted(int fd)
{
    struct stat st;
    if (fstat(fd, &st) != 0)
        return 0;
    return S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode) || S_ISCHR(st.st_mode);
}

/* One read(2) of at most n bytes: the count, 0 at the end of the stream, -1
 * (message set) on an error. */
static long read_some(tool_stream *s, void *dst, size_t n)
{
    ssize_t r;
    do
        r = read(s->fd, dst, n);
    while (r < 0 && errno == EINTR);
    if (r < 0) {
        say(s, -1, "read error: %s", strerror(errno));
        return -1;
    }
    s->pos += (uint64_t)r;
    return (long)r;
}

/* Exactly n bytes from the stream: 0, DCTVOL_E_EOF or DCTVOL_E_IO. */
static int read_full(tool_stream *s, uint8_t *dst, size_t n)
{
    while (n > 0) {
        long r = read_some(s, dst, n);
        if (r < 0)
            return DCTVOL_E_IO;
        if (r == 0)
            return DCTVOL_E_EOF;
        dst += r;
        n -= (size_t)r;
    }
    return 0;
}

int tool_stream_init(tool_stream *s, int fd, const char *name)
{
    memset(s, 0, sizeof *s);
    s->fd = fd;
    s->name = name;
    s->spool_fd = -1;
    s->spool_mem_max = TOOL_STREAM_SPOOL_MEM;
    s->win = (uint8_t *)malloc(TOOL_STREAM_WINDOW);
    if (s->win == NULL)
        return say(s, -1, "out of memory for the stream window");
    {
        const char *v = getenv("DCTVOL_STREAM_SPOOL_MEM");
        long cap;
        if (v != NULL) {
            if (tool_parse_long(v, 0, 1L << 30, &cap) != 0)
                return say(s, -1, "DCTVOL_STREAM_SPOOL_MEM: expected 0..1073741824 bytes, not \"%s\"", v);
            s->spool_mem_max = (size_t)cap;
        }
    }
    return 0;
}

void tool_stream_source(tool_stream *s, dctvol_source *src)
{
    src->ctx = s;
    src->read = tool_stream_read;
    src->size = 0;
}

/* An anonymous file in $TMPDIR (or /tmp): created, then unlinked at once. */
static int spool_file(tool_stream *s)
{
    const char *dir = getenv("TMPDIR");
    char path[4096];
    int fd;

    if (dir == NULL || dir[0] == '\0')
        dir = "/tmp";
    if ((size_t)snprintf(path, sizeof path, "%s/dctvol-spool.XXXXXX", dir) >= sizeof path)
        return say(s, -1, "temporary spool file: $TMPDIR too long");
    fd = mkstemp(path);
    if (fd < 0)
        return say(s, -1, "cannot create a temporary spool file in %s: %s", dir, strerror(errno));
    if (unlink(path) != 0) {
        int e = errno;
        close(fd);
        unlink(path);
        return say(s, -1, "cannot unlink the temporary spool file %s: %s", path, strerror(e));
    }
    s->spool_fd = fd;
    return 0;
}

int tool_stream_layout(tool_stream *s, const dctvol_info *info)
{
    if (info->index_offset > TOOL_STREAM_HEADER_MAX || info->index_offset < s->head_len ||
        info->ac_offset < info->index_offset || info->file_size < info->ac_offset)
        return say(s, -1, "stream layout inconsistent with what was read");
    s->h = info->index_offset;
    s->ac_off = info->ac_offset;
    s->end = info->file_size;
    s->spool_size = s->ac_off - s->h;
    s->spooled = 0;
    s->wbase = s->ac_off;
    s->wlen = 0;
    if (s->spool_size <= s->spool_mem_max) {
        s->spool_mem = (uint8_t *)malloc(s->spool_size ? (size_t)s->spool_size : 1);
        if (s->spool_mem == NULL)
            return say(s, -1, "out of memory for the index and DC section");
    } else if (spool_file(s) != 0) {
        return -1;
    }
    s->have_layout = 1;
    return 0;
}

/* Write all n bytes to the spool file at its end. */
static int spool_write(tool_stream *s, const uint8_t *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(s->spool_fd, p, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return say(s, DCTVOL_E_IO, "temporary spool file: write failed: %s",
                       w < 0 ? strerror(errno) : "no progress");
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

/* Store the spool up to byte upto (relative to h) from the stream. The
 * header must have been read to h first. */
static int spool_to(tool_stream *s, uint64_t upto)
{
    int r;
    if (s->pos < s->h) {
        /* the header was not all asked for (the decoder asks for all of it) */
        size_t n = (size_t)(s->h - s->pos);
        if ((r = read_full(s, s->head + s->head_len, n)) != 0)
            return r;
        s->head_len += n;
    }
    while (s->spooled < upto) {
        uint64_t left = upto - s->spooled;
        size_t n = left < TOOL_STREAM_WINDOW ? (size_t)left : TOOL_STREAM_WINDOW;
        if (s->spool_mem != NULL) {
            if ((r = read_full(s, s->spool_mem + s->spooled, n)) != 0)
                return r;
        } else {
            if ((r = read_full(s, s->win, n)) != 0 || (r = spool_write(s, s->win, n)) != 0)
                return r;
        }
        s->spooled += n;
    }
    return 0;
}

static int from_spool(tool_stream *s, uint64_t rel, uint8_t *dst, size_t len)
{
    int r;
    if (rel + len > s->spooled) {
        /* read ahead a window's worth, so that the index and the DC section
         * arrive in large reads */
        uint64_t want = rel + len;
        if (want < s->spooled + TOOL_STREAM_WINDOW)
            want = s->spooled + TOOL_STREAM_WINDOW;
        if (want > s->spool_size)
            want = s->spool_size;
        if ((r = spool_to(s, want)) != 0)
            return r;
    }
    if (s->spool_mem != NULL) {
        memcpy(dst, s->spool_mem + rel, len);
        return 0;
    }
    while (len > 0) {
        ssize_t g;
        if ((uint64_t)(off_t)rel != rel || (off_t)rel < 0)
            return say(s, DCTVOL_E_IO, "temporary spool file: offset too large for this system");
        g = pread(s->spool_fd, dst, len, (off_t)rel);
        if (g < 0 && errno == EINTR)
            continue;
        if (g <= 0)
            return say(s, DCTVOL_E_IO, "temporary spool file: read failed: %s",
                       g < 0 ? strerror(errno) : "file shorter than written");
        dst += g;
        len -= (size_t)g;
        rel += (uint64_t)g;
    }
    return 0;
}

static int from_window(tool_stream *s, uint64_t off, uint8_t *dst, size_t len)
{
    int r;
    if (s->spooled < s->spool_size && (r = spool_to(s, s->spool_size)) != 0)
        return r;
    if (off < s->wbase)
        return say(s, DCTVOL_E_IO,
                   "offset %llu lies before the data already passed (the file's AC segments are not "
                   "in file order: decompress it from a file)",
                   (unsigned long long)off);
    if (len > TOOL_STREAM_WINDOW)
        return say(s, DCTVOL_E_IO, "read of %lu bytes is larger than the stream window",
                   (unsigned long)len);
    if (off + len > s->wbase + s->wlen) {
        if (off + len > s->wbase + TOOL_STREAM_WINDOW) {
            /* slide: the window restarts at off */
            uint64_t have_end = s->wbase + s->wlen;
            if (off >= have_end) {
                uint64_t skip = off - have_end;
                while (skip > 0) {
                    size_t n = skip < TOOL_STREAM_WINDOW ? (size_t)skip : TOOL_STREAM_WINDOW;
                    if ((r = read_full(s, s->win, n)) != 0)
                        return r;
                    skip -= n;
                }
                s->wlen = 0;
            } else {
                size_t keep = (size_t)(have_end - off);
                memmove(s->win, s->win + (off - s->wbase), keep);
                s->wlen = keep;
            }
            s->wbase = off;
        }
        while (s->wbase + s->wlen < off + len) {
            /* one read(2) at a time, never past the end of the file */
            size_t room = TOOL_STREAM_WINDOW - s->wlen;
            uint64_t left = s->end - (s->wbase + s->wlen);
            long g;
            if (left < room)
                room = (size_t)left;
            g = read_some(s, s->win + s->wlen, room);
            if (g < 0)
                return DCTVOL_E_IO;
            if (g == 0)
                return DCTVOL_E_EOF;
            s->wlen += (size_t)g;
        }
    }
    memcpy(dst, s->win + (off - s->wbase), len);
    return 0;
}

int tool_stream_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    tool_stream *s = (tool_stream *)ctx;
    uint8_t *d = (uint8_t *)dst;
    int r;

    while (len > 0) {
        size_t n = len;
        if (!s->have_layout || offset < s->h) {
            /* the header: read exactly as far as asked */
            uint64_t lim = s->have_layout ? s->h : TOOL_STREAM_HEADER_MAX;
            if (offset >= lim)
                return say(s, DCTVOL_E_IO, "read at %llu past the header before the layout is known",
                           (unsigned long long)offset);
            if (n > lim - offset)
                n = (size_t)(lim - offset);
            if (offset + n > s->head_len) {
                size_t more = (size_t)(offset + n - s->head_len);
                if ((r = read_full(s, s->head + s->head_len, more)) != 0)
                    return r;
                s->head_len += more;
            }
            memcpy(d, s->head + offset, n);
        } else if (offset < s->ac_off) {
            if (n > s->ac_off - offset)
                n = (size_t)(s->ac_off - offset);
            if ((r = from_spool(s, offset - s->h, d, n)) != 0)
                return r;
        } else {
            if (offset >= s->end || n > s->end - offset)
                return DCTVOL_E_EOF;
            if ((r = from_window(s, offset, d, n)) != 0)
                return r;
        }
        d += n;
        offset += n;
        len -= n;
    }
    return 0;
}

void tool_stream_close(tool_stream *s)
{
    free(s->win);
    s->win = NULL;
    free(s->spool_mem);
    s->spool_mem = NULL;
    if (s->spool_fd >= 0)
        close(s->spool_fd);
    s->spool_fd = -1;
}
