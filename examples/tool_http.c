/*
 * tool_http.c - the tools' .dcv input: a local file, or a URL read with
 * HTTP/1.1 Range requests through libcurl (tool_http.h says what the source
 * guarantees and which environment variables tune it).
 *
 * One CURL easy handle does every request, so libcurl keeps the connection
 * alive between them. Each request asks for "bytes=a-b"; the header callback
 * reads the status line, Content-Range, ETag and Last-Modified of the answer
 * into fixed buffers and stops the transfer at the end of the headers unless
 * the answer is a 206 for exactly a-b; the write callback copies the body
 * into the caller's buffer and refuses any byte beyond the asked length.
 * The cache (allocated once at open) has two parts, each replacing its
 * least recently used buffer:
 *  - pages of the index and DC sections (DCTVOL_HTTP_CACHE bytes of pages of
 *    DCTVOL_HTTP_READAHEAD bytes, at most PAGES_MAX), which hold the small
 *    reads (a 48-byte index entry, a DC segment of tens of bytes) in the
 *    order the renderer visits the macro-blocks: a read there is served from
 *    the one or two aligned pages it lies in, each page fetched whole;
 *  - SEG_SLOTS buffers of SEG_SIZE bytes keeping other reads as they were
 *    asked for (exact bytes, no read-ahead), so that a read repeated soon
 *    after is served again (the renderer reads each index entry twice, and
 *    its block-statistics pass reads a macro-block's AC data, then its
 *    decode reads it again).
 * Longer reads go straight to the server. The sections come from the
 * header: tool_dcv_open opens a decoder of its own once.
 *
 * Compiled without libcurl (TOOL_HTTP 0) only the local-file half remains.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tool.h"
#include "tool_http.h"

#ifndef TOOL_HTTP
#define TOOL_HTTP 0
#endif

/* Case-insensitive: does s start with prefix? */
static int starts_ci(const char *s, const char *prefix)
{
    for (; *prefix; s++, prefix++) {
        int a = (unsigned char)*s, b = (unsigned char)*prefix;
        if (a >= 'A' && a <= 'Z')
            a += 'a' - 'A';
        if (a != b)
            return 0;
    }
    return 1;
}

int tool_is_url(const char *path)
{
    return path != NULL && (starts_ci(path, "http://") || starts_ci(path, "https://"));
}

static int open_file(tool_dcv_input *in, const char *path)
{
    int err;
    in->f = fopen(path, "rb");
    if (in->f == NULL) {
        tool_error(path, "cannot open: %s", strerror(errno));
        return -1;
    }
    if ((err = dctvol_source_file(&in->src, in->f)) != 0) {
        tool_error_code(path, err);
        fclose(in->f);
        in->f = NULL;
        return -1;
    }
    return 0;
}

#if TOOL_HTTP

#include <curl/curl.h>
#include <dlfcn.h>

/*
 * libcurl is loaded when the first URL is opened (dlopen), not linked: its
 * 30-odd shared libraries cost every tool run about 6 MB of resident memory
 * at start-up (measured: a "hello" program 1.1 MB, linked with -lcurl
 * 7.5 MB), which a local-file render that must stay under 4 MiB cannot pay.
 * The headers still give the types and constants; the calls below go through
 * this table, filled by curl_load().
 */
static struct {
    int loaded;
    CURLcode (*global_init)(long);
    void (*global_cleanup)(void);
    CURL *(*easy_init)(void);
    CURLcode (*easy_setopt)(CURL *, CURLoption, ...);
    CURLcode (*easy_perform)(CURL *);
    CURLcode (*easy_getinfo)(CURL *, CURLINFO, ...);
    void (*easy_cleanup)(CURL *);
    const char *(*easy_strerror)(CURLcode);
    struct curl_slist *(*slist_append)(struct curl_slist *, const char *);
    void (*slist_free_all)(struct curl_slist *);
} curl_fn;

/* curl.h defines some of these names as type-checking macros */
#undef curl_easy_setopt
#undef curl_easy_getinfo
#define curl_global_init (curl_fn.global_init)
#define curl_global_cleanup (curl_fn.global_cleanup)
#define curl_easy_init (curl_fn.easy_init)
#define curl_easy_setopt (curl_fn.easy_setopt)
#define curl_easy_perform (curl_fn.easy_perform)
#define curl_easy_getinfo (curl_fn.easy_getinfo)
#define curl_easy_cleanup (curl_fn.easy_cleanup)
#define curl_easy_strerror (curl_fn.easy_strerror)
#define curl_slist_append (curl_fn.slist_append)
#define curl_slist_free_all (curl_fn.slist_free_all)

/* dlsym gives an object pointer; copying its bits is POSIX's way to a function pointer. */
static int curl_sym(void *lib, const char *name, void *fn, size_t size)
{
    void *p = dlsym(lib, name);
    if (p == NULL || size != sizeof p)
        return -1;
    memcpy(fn, &p, size);
    return 0;
}

/* Load libcurl once (the library stays loaded until exit); 0 or -1 with a message. */
static int curl_load(const char *url)
{
    static const char *const names[] = {"libcurl.so.4", "libcurl.so"};
    void *lib = NULL;
    size_t i;
    if (curl_fn.loaded)
        return 0;
    for (i = 0; i < sizeof names / sizeof names[0] && lib == NULL; i++)
        lib = dlopen(names[i], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        tool_error(url, "HTTP needs libcurl (libcurl.so.4), which cannot be loaded: %s", dlerror());
        return -1;
    }
    if (curl_sym(lib, "curl_global_init", &curl_fn.global_init, sizeof curl_fn.global_init) != 0 ||
        curl_sym(lib, "curl_global_cleanup", &curl_fn.global_cleanup, sizeof curl_fn.global_cleanup) != 0 ||
        curl_sym(lib, "curl_easy_init", &curl_fn.easy_init, sizeof curl_fn.easy_init) != 0 ||
        curl_sym(lib, "curl_easy_setopt", &curl_fn.easy_setopt, sizeof curl_fn.easy_setopt) != 0 ||
        curl_sym(lib, "curl_easy_perform", &curl_fn.easy_perform, sizeof curl_fn.easy_perform) != 0 ||
        curl_sym(lib, "curl_easy_getinfo", &curl_fn.easy_getinfo, sizeof curl_fn.easy_getinfo) != 0 ||
        curl_sym(lib, "curl_easy_cleanup", &curl_fn.easy_cleanup, sizeof curl_fn.easy_cleanup) != 0 ||
        curl_sym(lib, "curl_easy_strerror", &curl_fn.easy_strerror, sizeof curl_fn.easy_strerror) != 0 ||
        curl_sym(lib, "curl_slist_append", &curl_fn.slist_append, sizeof curl_fn.slist_append) != 0 ||
        curl_sym(lib, "curl_slist_free_all", &curl_fn.slist_free_all, sizeof curl_fn.slist_free_all) != 0) {
        tool_error(url, "the libcurl found lacks a function this tool needs");
        dlclose(lib);
        return -1;
    }
    curl_fn.loaded = 1;
    return 0;
}

#define PAGE_DEFAULT 4096          /* bytes per page of the index and DC sections */
#define PAGE_MAX (1L << 20)
#define CACHE_DEFAULT (1L << 20)   /* bytes of pages */
#define CACHE_MAX (256L << 20)
#define PAGES_MAX 1024             /* pages kept at most */
#define SEG_SLOTS 8                /* recent reads elsewhere, kept exact */
#define SEG_SIZE DCTVOL_IO_BUF     /* the longest read kept: the decoder's chunk */
#define SLOTS_MAX (PAGES_MAX + SEG_SLOTS)
#define TIMEOUT_DEFAULT 10         /* seconds */
#define DEADLINE_DEFAULT 60        /* seconds a request may take in all */
#define PROBE_BYTES 256            /* first request: the fixed part of the header */
#define FIELD_MAX 256              /* longest ETag / Last-Modified / status line kept */

/* Why the callbacks stopped a transfer. */
enum { REFUSE_NONE, REFUSE_STATUS, REFUSE_RANGE, REFUSE_MORE };

/* What the current answer said; reset at each status line. */
typedef struct answer {
    long status;
    char status_line[FIELD_MAX];
    int have_range, total_known;
    uint64_t first, last, total; /* Content-Range: bytes first-last/total */
    char etag[FIELD_MAX], lastmod[FIELD_MAX];
    int etag_long, lastmod_long; /* longer than FIELD_MAX - 1: kept cut */
} answer;

struct tool_http {
    CURL *curl;
    struct curl_slist *if_range; /* "If-Range: <validator>", after the first answer */
    const char *url;
    long timeout;
    size_t page;                 /* page size, 0 = no cache at all */
    unsigned npages;             /* slots 0..npages-1 are pages, then SEG_SLOTS */
    uint8_t *cache;              /* npages * page + SEG_SLOTS * SEG_SIZE bytes */
    uint64_t slot_off[SLOTS_MAX];
    size_t slot_len[SLOTS_MAX];  /* 0 = empty */
    uint64_t slot_used[SLOTS_MAX], tick;
    uint64_t ra_lo, ra_hi;       /* paged region: the index and DC sections */
    uint8_t probe[PROBE_BYTES];  /* the file's first bytes, from the first request */
    size_t probe_len;
    uint64_t size;               /* from the first answer's Content-Range */
    char etag[FIELD_MAX];        /* of the first answer, "" if none */
    char lastmod[FIELD_MAX];
    int failed;                  /* sticky error code once a request failed */
    int opened;                  /* open_url done: failures are told by the tool's error line */
    /* the request in progress */
    answer a;
    uint8_t *dst;
    uint64_t off;
    size_t want, got;
    int probe_mode;              /* first request: a shorter answer is fine */
    int refused;
    double last_data;            /* when the last byte of the answer came, s */
    int stalled;                 /* on_progress stopped it: no data for timeout s */
    double started;              /* when the request began, s */
    long deadline;               /* DCTVOL_HTTP_DEADLINE: seconds a request may take in all */
    int overdue;                 /* on_progress stopped it: past the deadline */
    char errbuf[CURL_ERROR_SIZE];
    tool_http_stats st;
};

/* Printable copy of a header value: no control bytes, one line. */
static void clean(char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || (unsigned char)*s >= 0x7f)
            *s = '?';
}

/* Copy the value of a header line (after the colon) without the blanks
 * around it into out; 1 if it had to be cut. */
static int header_value(const char *v, size_t n, char *out)
{
    size_t k;
    int cut;
    while (n > 0 && (*v == ' ' || *v == '\t')) {
        v++;
        n--;
    }
    while (n > 0 && (v[n - 1] == '\r' || v[n - 1] == '\n' || v[n - 1] == ' ' || v[n - 1] == '\t'))
        n--;
    cut = n > FIELD_MAX - 1;
    k = cut ? FIELD_MAX - 1 : n;
    memcpy(out, v, k);
    out[k] = '\0';
    return cut;
}

/* Decimal number of at most 19 digits at *p; 0 or -1. */
static int parse_u64(const char **p, const char *end, uint64_t *out)
{
    const char *s = *p;
    uint64_t v = 0;
    int digits = 0;
    while (s < end && *s >= '0' && *s <= '9' && digits < 19) {
        v = v * 10 + (uint64_t)(*s - '0');
        s++;
        digits++;
    }
    if (digits == 0 || (s < end && *s >= '0' && *s <= '9'))
        return -1;
    *p = s;
    *out = v;
    return 0;
}

/* Content-Range "bytes FIRST-LAST/TOTAL", TOTAL may be a star, or "bytes STAR/TOTAL". */
static void parse_content_range(answer *a, const char *v, const char *end)
{
    while (v < end && (*v == ' ' || *v == '\t'))
        v++;
    /* cppcheck-suppress knownConditionTrueFalse ; false positive: more may follow */
    if (end - v < 6 || !starts_ci(v, "bytes") || (v[5] != ' ' && v[5] != '\t'))
        return;
    v += 6;
    while (v < end && *v == ' ')
        v++;
    if (v < end && *v == '*') {
        v++;
    } else {
        if (parse_u64(&v, end, &a->first) != 0 || v >= end || *v++ != '-' ||
            parse_u64(&v, end, &a->last) != 0 || a->last < a->first)
            return;
        a->have_range = 1;
    }
    if (v >= end || *v++ != '/')
        return;
    if (v < end && *v == '*')
        return;
    if (parse_u64(&v, end, &a->total) == 0)
        a->total_known = 1;
    if (a->have_range && (!a->total_known || a->last >= a->total))
        a->have_range = 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec / 1e9;
}

/* Called by libcurl about once a second and on progress: stop a transfer
 * that received nothing for the timeout (a stopped or hung server). */
static int on_progress(void *ctx, curl_off_t dltotal, curl_off_t dlnow, curl_off_t ultotal,
                       curl_off_t ulnow)
{
    struct tool_http *h = (struct tool_http *)ctx;
    (void)dltotal;
    (void)dlnow;
    (void)ultotal;
    (void)ulnow;
    if (now_s() - h->last_data >= (double)h->timeout) {
        h->stalled = 1;
        return 1;
    }
    /* a server that trickles (a byte, a header line, a "100 Continue" now
     * and then) is never stalled: the deadline ends it */
    if (now_s() - h->started >= (double)h->deadline) {
        h->overdue = 1;
        return 1;
    }
    return 0;
}

static size_t on_header(char *buf, size_t size, size_t n, void *ctx)
{
    struct tool_http *h = (struct tool_http *)ctx;
    size_t len = size * n;
    const char *end = buf + len, *colon;
    answer *a = &h->a;

    h->last_data = now_s();
    if (len >= 5 && memcmp(buf, "HTTP/", 5) == 0) {
        const char *s = memchr(buf, ' ', len);
        uint64_t code = 0;
        memset(a, 0, sizeof *a);
        if (s != NULL) {
            s++;
            if (parse_u64(&s, end, &code) != 0 || code > 999)
                code = 0;
        }
        a->status = (long)code;
        header_value(buf, len, a->status_line);
        clean(a->status_line);
        return len;
    }
    if (len <= 2 && (buf[0] == '\r' || buf[0] == '\n')) {
        /* end of the headers of an answer */
        if (a->status >= 100 && a->status < 200)
            return len;
        if (a->status != 206) {
            h->refused = REFUSE_STATUS;
            return 0;
        }
        /* exactly the asked bytes; the first request may get fewer when the
         * file is shorter; a different total size is a change, said later */
        if (!a->have_range || a->first != h->off ||
            !(a->last == h->off + h->want - 1 ||
              (h->probe_mode && a->last < h->off + h->want - 1 && a->last + 1 == a->total)) ||
            (!h->probe_mode && a->total != h->size)) {
            h->refused = REFUSE_RANGE;
            return 0;
        }
        return len;
    }
    colon = memchr(buf, ':', len);
    if (colon == NULL)
        return len;
    if (starts_ci(buf, "content-range:"))
        parse_content_range(a, colon + 1, end);
    else if (starts_ci(buf, "etag:"))
        a->etag_long = header_value(colon + 1, (size_t)(end - colon - 1), a->etag);
    else if (starts_ci(buf, "last-modified:"))
        a->lastmod_long = header_value(colon + 1, (size_t)(end - colon - 1), a->lastmod);
    return len;
}

static size_t on_body(char *buf, size_t size, size_t n, void *ctx)
{
    struct tool_http *h = (struct tool_http *)ctx;
    size_t len = size * n;
    h->last_data = now_s();
    if (h->a.status != 206 || len > h->want - h->got) {
        h->refused = h->a.status != 206 ? REFUSE_STATUS : REFUSE_MORE;
        return 0;
    }
    memcpy(h->dst + h->got, buf, len);
    h->got += len;
    h->st.bytes += len;
    return len;
}

/* Print the failure once and make it sticky. */
static int fail(struct tool_http *h, int err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static int fail(struct tool_http *h, int err, const char *fmt, ...)
{
    char text[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (h->opened)
        tool_source_error("%s", text); /* the tool's own error line will say it */
    else
        tool_error(h->url, "%s", text);
    h->failed = err;
    return err;
}

/* Did the answer show another version of the file? Prints it and returns
 * the error, or 0. Only answers about the file (200, 206, 416) count. */
static int check_changed(struct tool_http *h)
{
    answer *a = &h->a;
    if (h->probe_mode || (a->status != 200 && a->status != 206 && a->status != 416))
        return 0;
    clean(a->etag);
    clean(a->lastmod);
    if (h->etag[0] != '\0') {
        if (a->etag_long || strcmp(a->etag, h->etag) != 0)
            return fail(h, DCTVOL_E_IO, "file changed on the server (ETag %s, now %s)", h->etag,
                        a->etag[0] ? a->etag : "none");
    } else if (h->lastmod[0] != '\0') {
        if (a->lastmod_long || strcmp(a->lastmod, h->lastmod) != 0)
            return fail(h, DCTVOL_E_IO, "file changed on the server (Last-Modified %s, now %s)",
                        h->lastmod, a->lastmod[0] ? a->lastmod : "none");
    }
    if (a->total_known && a->total != h->size)
        return fail(h, DCTVOL_E_IO, "file changed on the server (%llu bytes, now %llu)",
                    (unsigned long long)h->size, (unsigned long long)a->total);
    return 0;
}

/* One request for bytes off..off+len-1 into dst (len >= 1). */
static int http_get(struct tool_http *h, uint64_t off, void *dst, size_t len)
{
    char range[48];
    CURLcode rc;
    long conns = 0, hsize = 0;
    int err;

    snprintf(range, sizeof range, "%llu-%llu", (unsigned long long)off,
             (unsigned long long)(off + len - 1));
    memset(&h->a, 0, sizeof h->a);
    h->dst = (uint8_t *)dst;
    h->off = off;
    h->want = len;
    h->got = 0;
    h->refused = REFUSE_NONE;
    h->stalled = 0;
    h->overdue = 0;
    h->last_data = h->started = now_s();
    h->errbuf[0] = '\0';
    curl_easy_setopt(h->curl, CURLOPT_RANGE, range);
    h->st.requests++;
    rc = curl_easy_perform(h->curl);
    if (curl_easy_getinfo(h->curl, CURLINFO_NUM_CONNECTS, &conns) == CURLE_OK && conns > 0)
        h->st.connections += (uint64_t)conns;
    if (curl_easy_getinfo(h->curl, CURLINFO_HEADER_SIZE, &hsize) == CURLE_OK && hsize > 0)
        h->st.header_bytes += (uint64_t)hsize;

    if ((err = check_changed(h)) != 0)
        return err;
    if (rc == CURLE_OK && h->a.status == 206 && h->got == h->a.last - h->a.first + 1)
        return 0;
    if (rc == CURLE_OK || h->refused == REFUSE_STATUS) {
        if (h->a.status == 200)
            return fail(h, DCTVOL_E_IO,
                        "the server ignores Range requests (it answered HTTP 200 for bytes %s): "
                        "it must answer 206 Partial Content; nothing more was downloaded",
                        range);
        if (h->a.status == 416)
            return h->probe_mode ? fail(h, DCTVOL_E_EOF, "the file is empty (HTTP 416 for "
                                                         "bytes %s)", range)
                                 : DCTVOL_E_EOF;
        if (h->a.status == 206)
            return fail(h, DCTVOL_E_IO, "answer to bytes %s ends after %lu bytes", range,
                        (unsigned long)h->got);
        return fail(h, DCTVOL_E_IO, "the server answered \"%s\"",
                    h->a.status_line[0] ? h->a.status_line : "(no status line)");
    }
    if (h->refused == REFUSE_RANGE) {
        if (h->a.have_range)
            return fail(h, DCTVOL_E_IO, "asked for bytes %s, the answer has bytes %llu-%llu/%llu",
                        range, (unsigned long long)h->a.first, (unsigned long long)h->a.last,
                        (unsigned long long)h->a.total);
        return fail(h, DCTVOL_E_IO, "asked for bytes %s, the answer has no valid Content-Range",
                    range);
    }
    if (h->refused == REFUSE_MORE)
        return fail(h, DCTVOL_E_IO, "asked for bytes %s, the server sent more", range);
    if (h->overdue)
        return fail(h, DCTVOL_E_IO,
                    "the answer to bytes %s took more than %ld s: the server is too slow or never "
                    "finishes (DCTVOL_HTTP_DEADLINE sets the limit)",
                    range, h->deadline);
    if (h->stalled || rc == CURLE_OPERATION_TIMEDOUT)
        return fail(h, DCTVOL_E_IO,
                    "no data for %ld s: the server is stopped or hung (DCTVOL_HTTP_TIMEOUT "
                    "sets the limit)",
                    h->timeout);
    if (rc == CURLE_COULDNT_CONNECT || rc == CURLE_COULDNT_RESOLVE_HOST)
        return fail(h, DCTVOL_E_IO, "cannot connect: %s",
                    h->errbuf[0] ? h->errbuf : curl_easy_strerror(rc));
    return fail(h, DCTVOL_E_IO, "transfer of bytes %s failed: %s", range,
                h->errbuf[0] ? h->errbuf : curl_easy_strerror(rc));
}

/* Slot among first..first+count-1 holding bytes off..off+len-1, or -1;
 * *lru is then the one to replace. */
static int find_slot(struct tool_http *h, unsigned first, unsigned count, uint64_t off, size_t len,
                     unsigned *lru)
{
    unsigned k;
    *lru = first;
    for (k = first; k < first + count; k++) {
        if (h->slot_len[k] >= len && off >= h->slot_off[k] &&
            off - h->slot_off[k] <= h->slot_len[k] - len) {
            h->slot_used[k] = ++h->tick;
            return (int)k;
        }
        if (h->slot_used[k] < h->slot_used[*lru])
            *lru = k;
    }
    return -1;
}

static uint8_t *slot_buf(const struct tool_http *h, unsigned k)
{
    return k < h->npages ? h->cache + (size_t)k * h->page
                         : h->cache + (size_t)h->npages * h->page + (size_t)(k - h->npages) * SEG_SIZE;
}

/* Fetch bytes off..off+n-1 into slot k (n <= its size). */
static int fill_slot(struct tool_http *h, unsigned k, uint64_t off, size_t n)
{
    int err;
    h->slot_len[k] = 0;
    if ((err = http_get(h, off, slot_buf(h, k), n)) != 0)
        return err;
    h->slot_off[k] = off;
    h->slot_len[k] = n;
    h->slot_used[k] = ++h->tick;
    return 0;
}

/* A read inside ra_lo..ra_hi-1 shorter than a page: from the one or two
 * pages ra_lo + p*ra .. it lies in. */
static int read_paged(struct tool_http *h, uint64_t off, uint8_t *d, size_t len)
{
    uint64_t p, p0 = (off - h->ra_lo) / h->page, p1 = (off + len - 1 - h->ra_lo) / h->page;
    for (p = p0; p <= p1; p++) {
        uint64_t start = h->ra_lo + p * h->page;
        uint64_t lo = p == p0 ? off : start;
        uint64_t hi = p == p1 ? off + len : start + h->page;
        unsigned lru;
        int k = find_slot(h, 0, h->npages, start, 1, &lru), err;
        if (k < 0) {
            size_t n = h->ra_hi - start < h->page ? (size_t)(h->ra_hi - start) : h->page;
            if ((err = fill_slot(h, lru, start, n)) != 0)
                return err;
            k = (int)lru;
        }
        memcpy(d, slot_buf(h, (unsigned)k) + (lo - start), (size_t)(hi - lo));
        d += hi - lo;
    }
    return 0;
}

static int http_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    struct tool_http *h = (struct tool_http *)ctx;
    uint64_t requests = h->st.requests;
    unsigned lru;
    int k, err;

    h->st.reads++;
    if (h->failed)
        return h->failed;
    if (len == 0)
        return 0;
    if (off > h->size || len > h->size - off)
        return DCTVOL_E_EOF;
    if (len <= h->probe_len && off <= h->probe_len - len) {
        memcpy(dst, h->probe + off, len);
        h->st.cache_hits++;
        return 0;
    }
    if (h->page != 0 && off >= h->ra_lo && off + len <= h->ra_hi && len <= h->page) {
        if ((err = read_paged(h, off, (uint8_t *)dst, len)) != 0)
            return err;
    } else if (h->page != 0 && len <= SEG_SIZE) {
        if ((k = find_slot(h, h->npages, SEG_SLOTS, off, len, &lru)) < 0) {
            if ((err = fill_slot(h, lru, off, len)) != 0)
                return err;
            k = (int)lru;
        }
        memcpy(dst, slot_buf(h, (unsigned)k) + (off - h->slot_off[k]), len);
    } else {
        return http_get(h, off, dst, len);
    }
    if (h->st.requests == requests)
        h->st.cache_hits++;
    return 0;
}

/* The paged region: the index and DC sections, from the header (a decoder
 * of our own, opened once; on failure no region, and the tool's decoder
 * will say what is wrong). */
static void find_sections(struct tool_http *h, dctvol_source *src)
{
    static dctvol_decoder dec;
    dctvol_info info;
    if (h->page == 0 || dctvol_decoder_open(&dec, src, NULL) != 0 ||
        dctvol_decoder_info(&dec, &info) != 0)
        return;
    if (info.index_offset < info.dc_offset && info.dc_offset <= info.ac_offset &&
        info.dc_size <= info.ac_offset - info.dc_offset && info.ac_offset <= h->size) {
        h->ra_lo = info.index_offset;
        h->ra_hi = info.dc_offset + info.dc_size;
    }
}

/* Environment value in [lo, hi], or def when unset; -1 (printed) if bad. */
static int env_long(const char *name, long lo, long hi, long def, long *out)
{
    const char *v = getenv(name);
    if (v == NULL || *v == '\0') {
        *out = def;
        return 0;
    }
    if (tool_parse_long(v, lo, hi, out) != 0) {
        tool_error(name, "expected %ld..%ld, not \"%s\"", lo, hi, v);
        return -1;
    }
    return 0;
}

static void http_free(struct tool_http *h)
{
    if (h == NULL)
        return;
    if (h->curl != NULL)
        curl_easy_cleanup(h->curl);
    curl_slist_free_all(h->if_range);
    free(h->cache);
    free(h);
    curl_global_cleanup();
}

static int open_url(tool_dcv_input *in, const char *url)
{
    struct tool_http *h;
    long timeout, deadline, page, cache;
    char line[FIELD_MAX + 16];

    if (env_long("DCTVOL_HTTP_TIMEOUT", 1, 3600, TIMEOUT_DEFAULT, &timeout) != 0 ||
        env_long("DCTVOL_HTTP_DEADLINE", 1, 86400, DEADLINE_DEFAULT, &deadline) != 0 ||
        env_long("DCTVOL_HTTP_READAHEAD", 0, PAGE_MAX, PAGE_DEFAULT, &page) != 0 ||
        env_long("DCTVOL_HTTP_CACHE", 1, CACHE_MAX, CACHE_DEFAULT, &cache) != 0)
        return -1;
    if (curl_load(url) != 0)
        return -1;
    if (curl_global_init(CURL_GLOBAL_DEFAULT) != CURLE_OK) {
        tool_error(url, "cannot initialise libcurl");
        return -1;
    }
    h = (struct tool_http *)calloc(1, sizeof *h);
    if (h != NULL && page > 0) {
        h->page = (size_t)page;
        h->npages = cache / page < 1 ? 1 : cache / page > PAGES_MAX ? PAGES_MAX : (unsigned)(cache / page);
    }
    if (h == NULL ||
        (page > 0 && (h->cache = (uint8_t *)malloc(h->npages * h->page + SEG_SLOTS * SEG_SIZE)) ==
                         NULL)) {
        tool_error(url, "out of memory");
        if (h == NULL)
            curl_global_cleanup();
        http_free(h);
        return -1;
    }
    in->http = h;
    h->url = url;
    h->timeout = timeout;
    h->deadline = deadline;
    if ((h->curl = curl_easy_init()) == NULL) {
        tool_error(url, "cannot initialise libcurl");
        return -1;
    }
    if (curl_easy_setopt(h->curl, CURLOPT_URL, url) != CURLE_OK ||
#if LIBCURL_VERSION_NUM >= 0x075500
        curl_easy_setopt(h->curl, CURLOPT_PROTOCOLS_STR, "http,https") != CURLE_OK ||
#else
        curl_easy_setopt(h->curl, CURLOPT_PROTOCOLS, (long)(CURLPROTO_HTTP | CURLPROTO_HTTPS)) !=
            CURLE_OK ||
#endif
        curl_easy_setopt(h->curl, CURLOPT_HTTP_VERSION, (long)CURL_HTTP_VERSION_1_1) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_NOSIGNAL, 1L) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_FOLLOWLOCATION, 0L) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_CONNECTTIMEOUT, timeout) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_NOPROGRESS, 0L) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_XFERINFOFUNCTION, on_progress) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_XFERINFODATA, (void *)h) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_USERAGENT, "dctvol/" DCTVOL_VERSION_STRING) !=
            CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_ERRORBUFFER, h->errbuf) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_HEADERFUNCTION, on_header) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_HEADERDATA, (void *)h) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_WRITEFUNCTION, on_body) != CURLE_OK ||
        curl_easy_setopt(h->curl, CURLOPT_WRITEDATA, (void *)h) != CURLE_OK) {
        tool_error(url, "libcurl refuses the URL or an option (https without TLS support?)");
        return -1;
    }

    /* The first request: the file's first bytes, its size and validators. */
    h->probe_mode = 1;
    if (http_get(h, 0, h->probe, PROBE_BYTES) != 0)
        return -1;
    h->probe_mode = 0;
    h->probe_len = h->got;
    h->size = h->a.total;
    clean(h->a.etag);
    clean(h->a.lastmod);
    if (!h->a.etag_long)
        memcpy(h->etag, h->a.etag, sizeof h->etag);
    if (!h->a.lastmod_long)
        memcpy(h->lastmod, h->a.lastmod, sizeof h->lastmod);
    /* If-Range needs a strong validator: an ETag not marked W/, else the date. */
    line[0] = '\0';
    if (h->etag[0] == '"')
        snprintf(line, sizeof line, "If-Range: %s", h->etag);
    else if (h->lastmod[0] != '\0')
        snprintf(line, sizeof line, "If-Range: %s", h->lastmod);
    if (line[0] != '\0') {
        if ((h->if_range = curl_slist_append(NULL, line)) == NULL) {
            tool_error(url, "out of memory");
            return -1;
        }
        curl_easy_setopt(h->curl, CURLOPT_HTTPHEADER, h->if_range);
    }
    in->src.ctx = h;
    in->src.read = http_read;
    in->src.size = h->size;
    find_sections(h, &in->src);
    if (h->failed)
        return -1;
    h->opened = 1;
    return 0;
}

int tool_dcv_http_stats(const tool_dcv_input *in, tool_http_stats *st)
{
    if (in == NULL || in->http == NULL) {
        memset(st, 0, sizeof *st);
        return 0;
    }
    *st = in->http->st;
    return 1;
}

static size_t http_readahead(const tool_dcv_input *in)
{
    return in->http->page;
}

static void close_url(tool_dcv_input *in)
{
    http_free(in->http);
    in->http = NULL;
}

#else /* !TOOL_HTTP */

static int open_url(tool_dcv_input *in, const char *url)
{
    (void)in;
    tool_error(url, "built without HTTP support (libcurl): install libcurl4-openssl-dev and "
                    "rebuild");
    return -1;
}

int tool_dcv_http_stats(const tool_dcv_input *in, tool_http_stats *st)
{
    (void)in;
    memset(st, 0, sizeof *st);
    return 0;
}

static size_t http_readahead(const tool_dcv_input *in)
{
    (void)in;
    return 0;
}

static void close_url(tool_dcv_input *in)
{
    in->http = NULL;
}

#endif /* TOOL_HTTP */

int tool_dcv_open(tool_dcv_input *in, const char *path)
{
    memset(in, 0, sizeof *in);
    in->path = path;
    if (!tool_is_url(path))
        return open_file(in, path);
    if (open_url(in, path) != 0) {
        tool_dcv_close(in);
        return -1;
    }
    return 0;
}

void tool_dcv_close(tool_dcv_input *in)
{
    tool_http_stats st;
    const char *v = getenv("DCTVOL_HTTP_STATS");

    if (in == NULL)
        return;
    if (v != NULL && strcmp(v, "1") == 0 && tool_dcv_http_stats(in, &st))
        fprintf(stderr,
                "%s: %s: %llu requests, %llu bytes (%llu of headers), %llu connection(s), "
                "%llu reads, %llu from the cache\n",
                tool_name(), in->path, (unsigned long long)st.requests,
                (unsigned long long)st.bytes, (unsigned long long)st.header_bytes,
                (unsigned long long)st.connections, (unsigned long long)st.reads,
                (unsigned long long)st.cache_hits);
    if (in->f != NULL)
        fclose(in->f);
    in->f = NULL;
    if (in->http != NULL)
        close_url(in);
}

void tool_dcv_print_stats(const tool_dcv_input *in, FILE *out)
{
    tool_http_stats st;
    if (!tool_dcv_http_stats(in, &st))
        return;
    fprintf(out, "http_requests: %llu\n", (unsigned long long)st.requests);
    fprintf(out, "http_bytes: %llu\n", (unsigned long long)st.bytes);
    fprintf(out, "http_header_bytes: %llu\n", (unsigned long long)st.header_bytes);
    fprintf(out, "http_connections: %llu\n", (unsigned long long)st.connections);
    fprintf(out, "http_reads: %llu\n", (unsigned long long)st.reads);
    fprintf(out, "http_cache_hits: %llu\n", (unsigned long long)st.cache_hits);
    fprintf(out, "http_readahead: %lu\n", (unsigned long)http_readahead(in));
}
