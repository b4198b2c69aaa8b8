/*
 * tool.h - helpers shared by the dctvol command-line tools (examples/).
 *
 * Not part of the library: these are the small pieces every tool needs
 * (messages, strict option parsing, voxel types, an output file written
 * under a temporary name and renamed at the end, a progress bar, NRRD and
 * raw input, PNG output). Each tool stays a page or two of dctvol calls.
 *
 * Messages follow one format, on one line of stderr:
 *     dctvol-NAME: <file or option>: <what went wrong>
 */
#ifndef DCTVOL_TOOL_H
#define DCTVOL_TOOL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "dctvol.h"
#include "dctvol_stdio.h"

#define TOOL_EXIT_FAIL 1   /* the job failed (I/O, corrupt data, ...) */
#define TOOL_MAX_THREADS 256 /* --threads: dctvol_encode_mt's limit */
#define TOOL_EXIT_USAGE 2  /* bad command line */

/* ---- messages, tool_util.c ---------------------------------------------- */

/* Set the program name used in messages (call first in main). */
void tool_set_name(const char *name);
const char *tool_name(void);
/* "name: what: <printf message>" on stderr. */
/* Flush stdout: 0, or TOOL_EXIT_FAIL after saying the report was lost. */
int tool_stdout_done(void);
void tool_error(const char *what, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* A source callback's reason for failing (HTTP: "file changed on the
 * server", ...), kept until the tool reports the error that follows: the
 * next tool_error_code / tool_error_decoder of DCTVOL_E_IO or DCTVOL_E_EOF
 * prints it instead of the generic text, so the error is one line. */
void tool_source_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
/* "name: what: <dctvol_strerror(err)>" (or the source's reason, above). */
void tool_error_code(const char *what, int err);
/* As tool_error_code, naming the macro-block of a decoder data error
 * (dctvol_decoder_error_mb), or else mb unless it is UINT32_MAX. */
void tool_error_decoder(const char *what, const dctvol_decoder *dec, int err, uint32_t mb);
/* The same with the macro-block given (UINT32_MAX: none), e.g. from
 * dctvol_pool_error_mb. */
void tool_error_mb(const char *what, int err, uint32_t mb);
/* Usage error: message and a hint to --help, then exit(TOOL_EXIT_USAGE). */
void tool_usage_error(const char *what, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3), noreturn))
#endif
    ;

/* 1 if any argument is -h or --help. */
int tool_wants_help(int argc, char **argv);

/*
 * Option scanner: if argv[*i] is `name` (value in the next argument) or
 * `name=value`, set *value, advance *i past it and return 1; otherwise 0.
 * A missing value is a usage error (exits).
 */
int tool_opt(int argc, char **argv, int *i, const char *name, const char **value);

/* The phantom's options, shared by dctvol-phantom and dctvol-phantom-raw:
 * tool_phantom_opt takes --dims, --type or --bits at argv[*i] (1 if it did,
 * exits on a bad value); tool_phantom_check then requires --dims and fills
 * the default bits (8 for u8, else 12). Start with type DCTVOL_U16, bits -1. */
int tool_phantom_opt(int argc, char **argv, int *i, uint32_t dims[3], unsigned *type, long *bits);
void tool_phantom_check(const uint32_t dims[3], unsigned type, long *bits);
/* --kind shepp|ct, --noise HU and --seed N of the phantom tools:
 * tool_phantom_kind_opt takes one at argv[*i] (1 if it did, exits on a bad
 * value); tool_phantom_kind_check refuses --noise/--seed without --kind ct.
 * Start with {0, 0, 0, NULL}. */
typedef struct tool_phantom_kind {
    int ct;             /* 0 Shepp-Logan, 1 CT-like */
    int noise;          /* dctvol_ct_phantom.noise: 0 default, -1 none */
    uint32_t seed;
    const char *ct_opt; /* --noise or --seed if given */
} tool_phantom_kind;
int tool_phantom_kind_opt(int argc, char **argv, int *i, tool_phantom_kind *k);
void tool_phantom_kind_check(const tool_phantom_kind *k);

/* ---- strict parsing, tool_util.c: 0 on success, -1 on any malformation - */

/* "XxYxZ", each 1..DCTVOL_MAX_DIM, no sign, no space, nothing after. */
int tool_parse_dims(const char *s, uint32_t dims[3]);
/* The one rule for a voxel spacing, wherever it enters (--spacing, NRRD
 * spacings and space directions, NIfTI pixdim and affine, MetaImage
 * ElementSpacing): finite and within TOOL_SPACING_MIN .. TOOL_SPACING_MAX,
 * the renderer's range (DCTVOL_RENDER_SPACING_MIN/MAX), so that what
 * dctvol-compress accepts dctvol-render renders. 1 if v is one. */
#define TOOL_SPACING_MIN 1e-12
#define TOOL_SPACING_MAX 1e12
int tool_spacing_ok(double v);
/* ... and the three of a volume within a ratio of TOOL_SPACING_RATIO of each
 * other (0 = not given counts as 1): far beyond (1e6 still renders from
 * every side, tests/test_hostile.sh) the renderer's fixed-point camera
 * refuses oblique views (docs/RENDER.md section 1). 1 if they are. */
#define TOOL_SPACING_RATIO 1e4
int tool_spacings_ok(const float sp[3]);
/* A number in decimal notation at s (sign, digits, point, exponent; no hex
 * float, inf or nan), as strtod reads it; *end after it. 0, or -1 if there
 * is none or it overflows. */
int tool_parse_decimal(const char *s, const char **end, double *out);
/* The histogram of n values clamped to [vmin, vmax], one bin per value,
 * vmin first (calloc'd; NULL without memory). */
uint32_t *tool_value_hist(const int32_t *val, size_t n, int32_t vmin, int32_t vmax);
/* The bin of the nearest-rank p-th percentile of hist[from..bins): the
 * smallest bin with at least ceil(p m / 100) of their m counts at or below
 * it; from when they hold none. */
size_t tool_hist_percentile(const uint32_t *hist, size_t bins, size_t from, double p);
/* The limits every tool opens a .dcv with (dctvol_decoder_open): at most
 * TOOL_MAX_VOXELS_DEFAULT voxels unless --max-voxels N (tool_limits_opt)
 * says otherwise; the file's size is not limited (huge files are the point). */
#define TOOL_MAX_VOXELS_DEFAULT ((uint64_t)1 << 36)
extern dctvol_limits tool_dcv_limits;
/* --max-voxels N at argv[*i] into tool_dcv_limits; 1 if it was that option. */
int tool_limits_opt(int argc, char **argv, int *i);
/* "x,y,z": three numbers that tool_spacing_ok and tool_spacings_ok take. */
int tool_parse_spacing(const char *s, float sp[3]);
/* Decimal integer in [lo, hi]. */
int tool_parse_long(const char *s, long lo, long hi, long *out);
/* Finite number in [lo, hi]. */
int tool_parse_double(const char *s, double lo, double hi, double *out);
/* Unsigned decimal digits at *s (at least one) up to max; advances *s. 0 or -1. */
int tool_parse_digits(const char **s, unsigned long max, unsigned long *out);
/* "a,b,...": nmin..nmax numbers in lo..hi into out, their count in *n; -1 if not. */
int tool_parse_list(const char *s, unsigned nmin, unsigned nmax, double lo, double hi, double *out, unsigned *n);
/* "u8", "u16", "i16" -> DCTVOL_U8, DCTVOL_U16, DCTVOL_I16. */
int tool_parse_type(const char *s, unsigned *type);
/* A byte count: a decimal integer with an optional K, M or G (powers of
 * 1024), at most 2^62. */
int tool_parse_bytes(const char *s, uint64_t *out);

/* --threads N (1..256) at argv[*i]: 1 if taken (exits on a bad value).
 * tool_threads(n) is n, or the online processors for 0 (not given). */
int tool_threads_opt(int argc, char **argv, int *i, unsigned *n);
unsigned tool_threads(unsigned n);
/* --reduce N (1, 2, 4, 8) at argv[*i]: the level log2 N; 1 if taken (exits
 * on a bad value). */
int tool_reduce_opt(int argc, char **argv, int *i, unsigned *level);

/* A source whose reads are serialized by a mutex, so that a source that is
 * not thread-safe (an HTTP connection, a FILE*) can feed several decoders:
 * tool_locked_init wraps inner into out (lk must outlive out). */
typedef struct tool_locked {
    dctvol_source inner;
    void *mutex; /* pthread_mutex_t, malloc'd */
} tool_locked;
int tool_locked_init(tool_locked *lk, const dctvol_source *inner, dctvol_source *out);
void tool_locked_close(tool_locked *lk);

/* ---- voxel types, tool_util.c ---------------------------------------------- */

const char *tool_type_name(unsigned type);  /* "u8", "u16", "i16", "?" */
unsigned tool_type_bytes(unsigned type);    /* 1, 2, 0 if unknown */
unsigned tool_type_bits(unsigned type);     /* 8, 16, 0 if unknown */
/* dims product times bytes per voxel into *bytes: 0, or -1 for a zero or
 * too large dimension, an unknown type, or a product over 2^63. */
int tool_volume_bytes(const uint32_t dims[3], unsigned type, uint64_t *bytes);
/* 1 when the host is little-endian (checked at run time). */
int tool_host_le(void);
/* Swap the bytes of n 16-bit values in place. */
void tool_swap16(void *buf, size_t n);
/* Host-order voxels to little-endian file order, in place. */
void tool_host_to_le(void *buf, size_t n, unsigned type);

/* ---- output file: temporary name, renamed on success, tool_out.c -------- */

typedef struct tool_out {
    FILE *f;
    const char *path;  /* the final name */
    char *tmp;         /* temporary name in the same directory, or NULL when
                        * path is not a regular file (a device, a FIFO) and is
                        * written in place */
    int slot;          /* which of the exit handler's names is tmp (two may be in flight) */
} tool_out;

/*
 * Create the output. The temporary file is removed by tool_out_abort, at
 * exit without a commit, and on SIGINT/SIGTERM/SIGHUP. Prints the error and
 * returns -1 on failure.
 */
int tool_out_open(tool_out *o, const char *path);
/* Flush, close and rename over path. Prints the error and returns -1 (the
 * temporary file is then removed) on failure. */
int tool_out_commit(tool_out *o);
/* A file of the tool's input is mapped (mmap): if it shrinks while mapped,
 * reading it raises SIGBUS; print "what: the file shrank while it was being
 * read", remove the pending output and exit 1 instead of crashing. */
void tool_out_guard_map(const char *what);
/* Close and remove the temporary file (no message). */
void tool_out_abort(tool_out *o);

/* ---- progress bar on stderr, tool_out.c ------------------------------------ */

typedef struct tool_progress {
    int enabled;       /* stderr is a terminal and not --quiet */
    int shown;         /* last permille drawn, -1 for none */
    const char *label;
    double base, span; /* fraction f of a step maps to base + span * f */
} tool_progress;

void tool_progress_init(tool_progress *p, int quiet, const char *label);
/* dctvol_progress_fn: ctx is a tool_progress. Never cancels. */
int tool_progress_cb(void *ctx, double fraction);
/* Erase the bar (if drawn). */
void tool_progress_end(tool_progress *p);

/* ---- volume input: raw, NRRD, NIfTI, MetaImage (readers/) ------------------ */

#include "readers/readers.h"

/* ---- PNG output, tool_render_png.c --------------------------------------------------- */

/*
 * Write an 8-bit greyscale PNG of w x h pixels (rows top to bottom, each w
 * bytes) to f with libpng. Returns 0, or -1 with a message in msg.
 */
int tool_png_write_gray8(FILE *f, const uint8_t *pix, uint32_t w, uint32_t h, char *msg,
                         size_t msg_size);

/* ---- PNG colour output and input, tool_render_png.c ---------------------------- */

/*
 * Write an 8-bit RGB (channels 3) or RGBA (channels 4) PNG of w x h pixels,
 * rows top to bottom, each w * channels bytes. Returns 0, or -1 with a
 * message in msg.
 */
/* Row source of tool_png_write_rows: point *row at row y (w * channels
 * bytes), valid until the next call; non-zero (after printing the error)
 * aborts the write. Rows are asked for in order y = 0, 1, ... */
typedef int (*tool_png_row_fn)(void *ctx, uint32_t y, const uint8_t **row);
/* Write a w x h RGB/RGBA PNG row by row, pulling the rows from a callback,
 * so that no whole image needs to be in memory. 0, -1 with a message in
 * msg for a PNG error, -2 when the callback failed (msg empty). */
int tool_png_write_rows(FILE *f, uint32_t w, uint32_t h, unsigned channels, tool_png_row_fn rows,
                        void *ctx, char *msg, size_t msg_size);
int tool_png_write_rgb8(FILE *f, const uint8_t *pix, uint32_t w, uint32_t h, unsigned channels,
                        char *msg, size_t msg_size);

/*
 * Read a PNG of at most max_edge pixels per side as 8-bit RGBA (grey and
 * palette images expanded, 16-bit samples scaled to 8 bits, a missing alpha
 * channel filled with 255). *pix is malloc'd (w * h * 4 bytes; the caller
 * frees it); *has_alpha tells whether the file had an alpha channel or a
 * tRNS chunk. Returns 0, or -1 with a message in msg.
 */
int tool_png_read_rgba8(FILE *f, uint32_t max_edge, uint8_t **pix, uint32_t *w, uint32_t *h,
                        int *has_alpha, char *msg, size_t msg_size);

/* ---- transfer functions, tool_tf.c ------------------------------------------------ */

struct dctvol_transfer;

/*
 * Parse a transfer-function text (len bytes, need not be NUL-terminated;
 * any bytes may occur) into *tf, checked as dctvol_render_init checks it.
 * Lines "keyword arguments", blanks and tabs between fields, '#' to the end
 * of the line is a comment, CR LF accepted:
 *
 *     mode composite|mip          (default composite)
 *     units value|fraction|HU|physical
 *                                 value positions below are voxel values
 *                                 (default), fractions of [vmin, vmax], or
 *                                 the volume's physical values (slope v +
 *                                 intercept of its geometry block; HU: its
 *                                 unit must be HU); before the first of them
 *     alpha VALUE A               opacity A (0..1, per unit path length)
 *     color VALUE R G B           colour, each 0..1 ("colour" too)
 *     gradient on [FULL] | off    eq. 1 weighting, FULL = |grad| of full
 *                                 weight per world unit (0: the library's
 *                                 default); default off
 *     shading on|off              Blinn-Phong (default on)
 *     two-sided on|off            shading lights both sides of a surface,
 *                                 |n.l| and |n.h| (default off)
 *     ambient X, diffuse X, specular X   0..16 (0.3, 0.7, 0.2)
 *     shininess X                 0..1000 (16)
 *     light X Y Z                 direction towards a light, view space
 *                                 (x right, y up, z to the viewer), up to 4;
 *                                 none: one light from the viewer
 *     mip-window LO HI            values shown black..white in mip mode
 *
 * alpha and color points must increase in value, at most DCTVOL_TF_MAX of
 * each; composite mode needs an alpha point; no color point means white.
 * Single-valued keywords may appear once. Fractions become vmin + x (vmax -
 * vmin) (FULL: x (vmax - vmin)). Returns 0, or -1 with "line N: what" in err
 * (err may be NULL); *tf is written only on success.
 */
int tool_tf_parse_range(const char *text, size_t len, double vmin, double vmax,
                        struct dctvol_transfer *tf, char *err, size_t errlen);
/* tool_tf_parse_range for a volume whose values have a rescale and unit (g,
 * or NULL): "units HU" (the volume's unit must be HU) and "units physical"
 * take positions as slope v + intercept and turn them into stored values. */
int tool_tf_parse_geom(const char *text, size_t len, double vmin, double vmax, const dctvol_geometry *g,
                       struct dctvol_transfer *tf, char *err, size_t errlen);
/* tool_tf_parse_range over [0, 1]: fractions stay as written. */
int tool_tf_parse(const char *text, size_t len, struct dctvol_transfer *tf, char *err,
                  size_t errlen);

/* The built-in presets: name, one-line description and their text in the
 * format above, for k = 0, 1, ...; returns -1 past the last. */
int tool_tf_preset_at(unsigned k, const char **name, const char **desc, const char **text);
/* The text of the preset called name, or NULL. */
const char *tool_tf_preset(const char *name);

#endif /* DCTVOL_TOOL_H */
