/*
 * tool_http.h - the tools' .dcv input: a local file or an http:// (https://)
 * URL read with HTTP/1.1 Range requests (tool_http.c, libcurl).
 *
 * Not part of the library. A URL becomes a dctvol_source whose positional
 * read callback asks the server for exactly the bytes the decoder wants
 * ("Range: bytes=a-b") on one kept-alive connection (one CURL easy handle),
 * optionally through a small read-ahead cache. The state has a fixed size:
 * the cache is allocated once at open with the configured size, and no
 * buffer is ever sized by what the server says.
 *
 * Rules the source enforces (each failure prints one line naming the URL,
 * then the read returns DCTVOL_E_IO, or DCTVOL_E_EOF past the end, and
 * every later read fails the same way without another request):
 *  - every answer must be "206 Partial Content" with exactly the asked
 *    Content-Range; a 200 (the server ignores Range) is refused before its
 *    body is read, so a whole file is never downloaded;
 *  - the file must not change: the first answer's ETag (or Last-Modified)
 *    and total size are kept, later requests carry If-Range, and every
 *    answer is compared ("file changed on the server");
 *  - time limits: the connect timeout, and a transfer that receives no byte
 *    for the timeout (a stopped or hung server) is ended.
 *
 * Environment (read at open):
 *  DCTVOL_HTTP_TIMEOUT    seconds, 1..3600 (default 10): connect timeout and
 *                         longest wait for the next byte of an answer
 *  DCTVOL_HTTP_READAHEAD  bytes, 0..1048576 (default 4096): page size of the
 *                         cache of the index and DC sections (a small read
 *                         there fetches its whole page: fewer requests, a few
 *                         more bytes); 0 = no cache at all, every read is one
 *                         request for exactly its bytes
 *  DCTVOL_HTTP_CACHE      bytes of those pages, 1..268435456 (default 1048576;
 *                         at most 1024 pages); 8 more buffers of 16 KiB keep
 *                         the last other reads for a repeat
 *  DCTVOL_HTTP_STATS      1: print the counters on stderr at close
 *
 * Built without libcurl (TOOL_HTTP 0, see mk/http.mk), a URL gives the error
 * "built without HTTP support".
 */
#ifndef DCTVOL_TOOL_HTTP_H
#define DCTVOL_TOOL_HTTP_H

#include <stdint.h>
#include <stdio.h>

#include "dctvol.h"

/* Counters of one HTTP source, over its whole life. */
typedef struct tool_http_stats {
    uint64_t requests;     /* HTTP requests sent (the probe included) */
    uint64_t bytes;        /* body bytes received */
    uint64_t header_bytes; /* response header bytes received */
    uint64_t connections;  /* TCP connections opened (1 when kept alive) */
    uint64_t reads;        /* read callback calls */
    uint64_t cache_hits;   /* reads served by the read-ahead cache */
} tool_http_stats;

struct tool_http;

/* An opened .dcv input, file or URL. */
typedef struct tool_dcv_input {
    const char *path;        /* as given */
    FILE *f;                 /* local file, or NULL */
    struct tool_http *http;  /* URL, or NULL (malloc'd, fixed size) */
    dctvol_source src;       /* reads either; size is the file's length */
} tool_dcv_input;

/* 1 when path starts with http:// or https:// (case-insensitive). */
int tool_is_url(const char *path);

/*
 * Open path, a local file or a URL, and fill in->src. For a URL this sends
 * the first request (the file's first bytes), which gives the size, the
 * ETag and the Last-Modified date. Prints the error and returns -1 on
 * failure (in is then closed).
 */
int tool_dcv_open(tool_dcv_input *in, const char *path);

/* Close (any state, also a zeroed or failed one). With DCTVOL_HTTP_STATS=1
 * prints a URL's counters on stderr first. */
void tool_dcv_close(tool_dcv_input *in);

/* A URL's counters into *st: 1, or 0 (st zeroed) for a local file. */
int tool_dcv_http_stats(const tool_dcv_input *in, tool_http_stats *st);

/* For a URL, "key: value" lines http_requests, http_bytes,
 * http_header_bytes, http_connections, http_reads, http_cache_hits,
 * http_readahead on out; nothing for a local file. */
void tool_dcv_print_stats(const tool_dcv_input *in, FILE *out);

#endif /* DCTVOL_TOOL_HTTP_H */
