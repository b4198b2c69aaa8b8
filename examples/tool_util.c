/*
 * tool_util.c - messages, strict argument parsing and voxel-type helpers
 * shared by the dctvol tools.
 */
#include <errno.h>
#include <pthread.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol_thread.h"
#include "tool.h"

static const char *prog = "dctvol";

void tool_set_name(const char *name)
{
    const char *slash = strrchr(name, '/');
    prog = slash ? slash + 1 : name;
}

const char *tool_name(void)
{
    return prog;
}

/* A printable copy of s in out (size > 0): a message quotes file names and
 * header fields that a file chose, so control bytes (C0, DEL, and C1 as
 * UTF-8 or alone), bytes of no valid UTF-8 sequence, and the line breaks
 * become '?': one line, no terminal escapes. Valid UTF-8 text is kept. */
static void printable(const char *s, char *out, size_t size)
{
    const unsigned char *p = (const unsigned char *)s;
    size_t o = 0;
    while (*p && o + 1 < size) {
        unsigned len = *p < 0x80 ? 1 : (*p & 0xe0) == 0xc0 ? 2 : (*p & 0xf0) == 0xe0 ? 3 : (*p & 0xf8) == 0xf0 ? 4 : 0;
        unsigned k;
        int ok = len > 0 && !(len == 2 && *p < 0xc2);
        for (k = 1; ok && k < len; k++)
            ok = (p[k] & 0xc0) == 0x80;
        if (ok && len == 1 && (*p < 0x20 || *p == 0x7f))
            ok = 0;
        if (ok && len == 2 && p[0] == 0xc2 && p[1] < 0xa0) /* U+0080..U+009F: C1 controls */
            ok = 0;
        if (!ok || o + len >= size) {
            out[o++] = '?';
            p++; /* a bad lead byte, or one byte of a cut sequence */
            continue;
        }
        for (k = 0; k < len; k++)
            out[o++] = (char)p[k];
        p += len;
    }
    out[o] = '\0';
}

static void vmessage(const char *what, const char *fmt, va_list ap)
{
    char text[512], clean_text[512], clean_what[512];

    vsnprintf(text, sizeof text, fmt, ap);
    printable(text, clean_text, sizeof clean_text);
    if (what != NULL && *what != '\0') {
        printable(what, clean_what, sizeof clean_what);
        fprintf(stderr, "%s: %s: %s\n", prog, clean_what, clean_text);
    } else {
        fprintf(stderr, "%s: %s\n", prog, clean_text);
    }
}

void tool_error(const char *what, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vmessage(what, fmt, ap);
    va_end(ap);
}

int tool_phantom_opt(int argc, char **argv, int *i, uint32_t dims[3], unsigned *type, long *bits)
{
    const char *v;
    if (tool_opt(argc, argv, i, "--dims", &v)) {
        if (tool_parse_dims(v, dims) != 0)
            tool_usage_error("--dims", "expected XxYxZ, each 1..%lu, not \"%s\"", (unsigned long)DCTVOL_MAX_DIM, v);
    } else if (tool_opt(argc, argv, i, "--type", &v)) {
        if (tool_parse_type(v, type) != 0)
            tool_usage_error("--type", "expected u8, u16 or i16, not \"%s\"", v);
    } else if (tool_opt(argc, argv, i, "--bits", &v)) {
        if (tool_parse_long(v, 1, 16, bits) != 0)
            tool_usage_error("--bits", "expected 1..16, not \"%s\"", v);
    } else {
        return 0;
    }
    return 1;
}

int tool_phantom_kind_opt(int argc, char **argv, int *i, tool_phantom_kind *k)
{
    const char *v;
    long n;
    if (tool_opt(argc, argv, i, "--kind", &v)) {
        if (strcmp(v, "ct") == 0)
            k->ct = 1;
        else if (strcmp(v, "shepp") == 0)
            k->ct = 0;
        else
            tool_usage_error("--kind", "expected shepp or ct, not \"%s\"", v);
    } else if (tool_opt(argc, argv, i, "--noise", &v)) {
        if (tool_parse_long(v, 0, 4095, &n) != 0)
            tool_usage_error("--noise", "expected 0..4095 HU, not \"%s\"", v);
        k->noise = n == 0 ? -1 : (int)n;
        k->ct_opt = "--noise";
    } else if (tool_opt(argc, argv, i, "--seed", &v)) {
        if (tool_parse_long(v, 0, 2147483647L, &n) != 0)
            tool_usage_error("--seed", "expected 0..2147483647, not \"%s\"", v);
        k->seed = (uint32_t)n;
        k->ct_opt = "--seed";
    } else {
        return 0;
    }
    return 1;
}

void tool_phantom_kind_check(const tool_phantom_kind *k)
{
    if (k->ct_opt != NULL && !k->ct)
        tool_usage_error(k->ct_opt, "is for --kind ct");
}

void tool_phantom_check(const uint32_t dims[3], unsigned type, long *bits)
{
    if (dims[0] == 0)
        tool_usage_error("--dims", "is required");
    if (*bits < 0)
        *bits = type == DCTVOL_U8 ? 8 : 12;
    if ((unsigned long)*bits > tool_type_bits(type))
        tool_usage_error("--bits", "%ld is more than %s holds", *bits, tool_type_name(type));
}

int tool_stdout_done(void)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        tool_error(NULL, "cannot write to standard output: %s", errno ? strerror(errno) : "write error");
        return TOOL_EXIT_FAIL;
    }
    return 0;
}

static char source_reason[400];

void tool_source_error(const char *fmt, ...)
{
    va_list ap;
    if (source_reason[0] != '\0')
        return; /* the first reason is the cause */
    va_start(ap, fmt);
    vsnprintf(source_reason, sizeof source_reason, fmt, ap);
    va_end(ap);
}

/* The text of err: the source's reason for an I/O error if it gave one. */
static const char *error_text(int err)
{
    static char text[sizeof source_reason];
    if ((err == DCTVOL_E_IO || err == DCTVOL_E_EOF) && source_reason[0] != '\0') {
        memcpy(text, source_reason, sizeof text);
        source_reason[0] = '\0';
        return text;
    }
    return dctvol_strerror(err);
}

void tool_error_code(const char *what, int err)
{
    if (err == DCTVOL_E_LIMIT) /* the tools set one limit (tool_dcv_limits) */
        tool_error(what, "%s: more voxels than --max-voxels %llu", error_text(err),
                   (unsigned long long)tool_dcv_limits.max_voxels);
    else
        tool_error(what, "%s", error_text(err));
}

void tool_error_decoder(const char *what, const dctvol_decoder *dec, int err, uint32_t mb)
{
    uint32_t bad = dctvol_decoder_error_mb(dec);
    if (bad != UINT32_MAX)
        mb = bad;
    if (mb != UINT32_MAX)
        tool_error(what, "macro-block %lu: %s", (unsigned long)mb, error_text(err));
    else
        tool_error(what, "%s", error_text(err));
}

void tool_error_mb(const char *what, int err, uint32_t mb)
{
    if (mb != UINT32_MAX)
        tool_error(what, "macro-block %lu: %s", (unsigned long)mb, error_text(err));
    else
        tool_error(what, "%s", error_text(err));
}

void tool_usage_error(const char *what, const char *fmt, ...)
{
    char text[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    tool_error(what, "%s (see %s --help)", text, prog);
    exit(TOOL_EXIT_USAGE);
}

int tool_wants_help(int argc, char **argv)
{
    int i;
    for (i = 1; i < argc; i++)
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0)
            return 1;
    return 0;
}

int tool_opt(int argc, char **argv, int *i, const char *name, const char **value)
{
    const char *a = argv[*i];
    size_t n = strlen(name);

    if (strncmp(a, name, n) != 0)
        return 0;
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (a[n] != '\0')
        return 0;
    if (*i + 1 >= argc)
        tool_usage_error(name, "needs a value");
    *i += 1;
    *value = argv[*i];
    return 1;
}

/* Unsigned decimal digits at *s (at least one) up to max; advances *s. */
int tool_parse_digits(const char **s, unsigned long max, unsigned long *out)
{
    const char *p = *s;
    unsigned long v = 0;

    if (*p < '0' || *p > '9')
        return -1;
    for (; *p >= '0' && *p <= '9'; p++) {
        unsigned d = (unsigned)(*p - '0');
        if (v > (max - d) / 10)
            return -1;
        v = v * 10 + d;
    }
    *s = p;
    *out = v;
    return 0;
}

int tool_parse_dims(const char *s, uint32_t dims[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        unsigned long v;
        if (tool_parse_digits(&s, DCTVOL_MAX_DIM, &v) != 0 || v == 0)
            return -1;
        dims[k] = (uint32_t)v;
        if (k < 2) {
            if (*s != 'x' && *s != 'X')
                return -1;
            s++;
        }
    }
    return *s == '\0' ? 0 : -1;
}

/* strtod on the whole of [s, end-of-number) without leading blanks. */
int tool_parse_decimal(const char *s, const char **end, double *out)
{
    const char *c = s;
    char *e;
    double v;

    /* decimal notation only: strtod would also read 0x1p3 (8), inf and nan */
    if (*c == '+' || *c == '-')
        c++;
    if (!((*c >= '0' && *c <= '9') || (*c == '.' && c[1] >= '0' && c[1] <= '9')))
        return -1;
    while ((*c >= '0' && *c <= '9') || *c == '.')
        c++;
    if (*c == 'x' || *c == 'X')
        return -1;
    errno = 0;
    v = strtod(s, &e);
    if (e == s || errno == ERANGE || !isfinite(v))
        return -1;
    *end = e;
    *out = v;
    return 0;
}

static int parse_number(const char *s, const char **end, double *out)
{
    return tool_parse_decimal(s, end, out);
}

/* (the bounds with a relative slack of 1e-6: a spacing passes through float,
 * whose rounding of 1e-12 or 1e-4 must not refuse the value written) */
dctvol_limits tool_dcv_limits = {TOOL_MAX_VOXELS_DEFAULT, 0};

int tool_limits_opt(int argc, char **argv, int *i)
{
    const char *v;
    uint64_t n;
    if (!tool_opt(argc, argv, i, "--max-voxels", &v))
        return 0;
    if (tool_parse_bytes(v, &n) != 0 || n == 0)
        tool_usage_error("--max-voxels", "expected a positive count (K, M, G suffixes), not \"%s\"", v);
    tool_dcv_limits.max_voxels = n;
    return 1;
}

uint32_t *tool_value_hist(const int32_t *val, size_t n, int32_t vmin, int32_t vmax)
{
    uint32_t *hist = (uint32_t *)calloc((size_t)((int64_t)vmax - vmin + 1), sizeof *hist);
    size_t k;
    if (hist == NULL)
        return NULL;
    for (k = 0; k < n; k++) {
        const int32_t v = val[k] < vmin ? vmin : val[k] > vmax ? vmax : val[k];
        hist[v - vmin]++;
    }
    return hist;
}

size_t tool_hist_percentile(const uint32_t *hist, size_t bins, size_t from, double p)
{
    size_t k, m = 0, seen = 0;
    double rank;
    for (k = from; k < bins; k++)
        m += hist[k];
    rank = ceil(p / 100 * (double)m);
    for (k = from; k < bins; k++) {
        seen += hist[k];
        if (seen > 0 && (double)seen >= rank)
            return k;
    }
    return from;
}

int tool_spacing_ok(double v)
{
    return v >= TOOL_SPACING_MIN * (1 - 1e-6) && v <= TOOL_SPACING_MAX * (1 + 1e-6);
}

int tool_spacings_ok(const float sp[3])
{
    double lo = 0, hi = 0;
    int k;
    for (k = 0; k < 3; k++) {
        const double v = sp[k] > 0 ? sp[k] : 1.0;
        if (!tool_spacing_ok(v))
            return 0;
        if (k == 0 || v < lo)
            lo = v;
        if (k == 0 || v > hi)
            hi = v;
    }
    return hi <= lo * TOOL_SPACING_RATIO * (1 + 1e-6);
}

int tool_parse_spacing(const char *s, float sp[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        double v;
        if (parse_number(s, &s, &v) != 0 || !tool_spacing_ok(v))
            return -1;
        sp[k] = (float)v;
        if (k == 2 && !tool_spacings_ok(sp))
            return -1;
        if (k < 2) {
            if (*s != ',')
                return -1;
            s++;
        }
    }
    return *s == '\0' ? 0 : -1;
}

int tool_parse_long(const char *s, long lo, long hi, long *out)
{
    unsigned long v;
    long r;
    int neg = 0;

    if (*s == '-') {
        neg = 1;
        s++;
    }
    if (tool_parse_digits(&s, (unsigned long)LONG_MAX, &v) != 0 || *s != '\0')
        return -1;
    r = neg ? -(long)v : (long)v;
    if (r < lo || r > hi)
        return -1;
    *out = r;
    return 0;
}

int tool_parse_double(const char *s, double lo, double hi, double *out)
{
    const char *e;
    double v;

    if (parse_number(s, &e, &v) != 0 || *e != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int tool_parse_list(const char *s, unsigned nmin, unsigned nmax, double lo, double hi,
                    double *out, unsigned *n)
{
    char buf[64];
    unsigned k = 0;

    for (;;) {
        const char *comma = strchr(s, ',');
        size_t len = comma ? (size_t)(comma - s) : strlen(s);
        if (k == nmax || len == 0 || len >= sizeof buf)
            return -1;
        memcpy(buf, s, len);
        buf[len] = '\0';
        if (tool_parse_double(buf, lo, hi, &out[k]) != 0)
            return -1;
        k++;
        if (comma == NULL)
            break;
        s = comma + 1;
    }
    if (k < nmin)
        return -1;
    *n = k;
    return 0;
}

int tool_parse_type(const char *s, unsigned *type)
{
    if (strcmp(s, "u8") == 0)
        *type = DCTVOL_U8;
    else if (strcmp(s, "u16") == 0)
        *type = DCTVOL_U16;
    else if (strcmp(s, "i16") == 0)
        *type = DCTVOL_I16;
    else
        return -1;
    return 0;
}

const char *tool_type_name(unsigned type)
{
    switch (type) {
    case DCTVOL_U8:
        return "u8";
    case DCTVOL_U16:
        return "u16";
    case DCTVOL_I16:
        return "i16";
    default:
        return "?";
    }
}

unsigned tool_type_bytes(unsigned type)
{
    return type == DCTVOL_U8 ? 1u : (type == DCTVOL_U16 || type == DCTVOL_I16) ? 2u : 0u;
}

unsigned tool_type_bits(unsigned type)
{
    return 8u * tool_type_bytes(type);
}

int tool_volume_bytes(const uint32_t dims[3], unsigned type, uint64_t *bytes)
{
    uint64_t n = tool_type_bytes(type);
    int k;

    if (n == 0)
        return -1;
    for (k = 0; k < 3; k++) {
        if (dims[k] == 0 || dims[k] > DCTVOL_MAX_DIM)
            return -1;
        if (n > (UINT64_MAX / 2) / dims[k])
            return -1;
        n *= dims[k];
    }
    *bytes = n;
    return 0;
}

int tool_host_le(void)
{
    uint16_t probe = 1;
    unsigned char first;
    memcpy(&first, &probe, 1);
    return first == 1;
}

void tool_swap16(void *buf, size_t n)
{
    unsigned char *p = (unsigned char *)buf;
    size_t i;
    for (i = 0; i < n; i++, p += 2) {
        unsigned char t = p[0];
        p[0] = p[1];
        p[1] = t;
    }
}

void tool_host_to_le(void *buf, size_t n, unsigned type)
{
    if (tool_type_bytes(type) == 2 && !tool_host_le())
        tool_swap16(buf, n);
}

int tool_parse_bytes(const char *s, uint64_t *out)
{
    char buf[32];
    size_t n = strlen(s);
    long v;
    uint64_t mul = 1;
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, s, n + 1);
    switch (buf[n - 1]) {
    case 'K': case 'k': mul = (uint64_t)1 << 10; break;
    case 'M': case 'm': mul = (uint64_t)1 << 20; break;
    case 'G': case 'g': mul = (uint64_t)1 << 30; break;
    default: mul = 0; break;
    }
    if (mul)
        buf[n - 1] = '\0';
    else
        mul = 1;
    if (buf[0] == '-' || buf[0] == '+' || tool_parse_long(buf, 0, LONG_MAX, &v) != 0)
        return -1;
    if ((uint64_t)v > ((uint64_t)1 << 62) / mul)
        return -1;
    *out = (uint64_t)v * mul;
    return 0;
}

int tool_threads_opt(int argc, char **argv, int *i, unsigned *n)
{
    const char *v;
    long t;
    if (!tool_opt(argc, argv, i, "--threads", &v))
        return 0;
    if (tool_parse_long(v, 1, 256, &t) != 0)
        tool_usage_error("--threads", "expected 1..256, not \"%s\"", v);
    *n = (unsigned)t;
    return 1;
}

int tool_reduce_opt(int argc, char **argv, int *i, unsigned *level)
{
    const char *v;
    long t;
    if (!tool_opt(argc, argv, i, "--reduce", &v))
        return 0;
    if (tool_parse_long(v, 1, 8, &t) != 0 || (t & (t - 1)) != 0)
        tool_usage_error("--reduce", "expected 1, 2, 4 or 8, not \"%s\"", v);
    *level = t == 8 ? 3u : t == 4 ? 2u : t == 2 ? 1u : 0u;
    return 1;
}

unsigned tool_threads(unsigned n)
{
    return n ? n : dctvol_cpu_count();
}

static int locked_read(void *ctx, uint64_t off, void *dst, size_t len)
{
    tool_locked *lk = (tool_locked *)ctx;
    int r;
    pthread_mutex_lock((pthread_mutex_t *)lk->mutex);
    r = lk->inner.read(lk->inner.ctx, off, dst, len);
    pthread_mutex_unlock((pthread_mutex_t *)lk->mutex);
    return r;
}

int tool_locked_init(tool_locked *lk, const dctvol_source *inner, dctvol_source *out)
{
    lk->inner = *inner;
    lk->mutex = malloc(sizeof(pthread_mutex_t));
    if (lk->mutex == NULL || pthread_mutex_init((pthread_mutex_t *)lk->mutex, NULL) != 0) {
        free(lk->mutex);
        lk->mutex = NULL;
        return -1;
    }
    out->ctx = lk;
    out->read = locked_read;
    out->size = inner->size;
    return 0;
}

void tool_locked_close(tool_locked *lk)
{
    if (lk->mutex != NULL) {
        pthread_mutex_destroy((pthread_mutex_t *)lk->mutex);
        free(lk->mutex);
    }
    lk->mutex = NULL;
}
