/*
 * tool_render_png.c - 8-bit grey, RGB and RGBA PNG output (whole images or
 * row by row) and PNG input through libpng, for the tools.
 *
 * libpng reports errors by longjmp to the setjmp point; the error callback
 * copies the message first. Locals of a setjmp frame that change after
 * setjmp() are volatile or live in memory reached through a pointer.
 */
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

typedef struct png_err {
    char *msg;
    size_t size;
} png_err;

static void on_error(png_structp png, png_const_charp text)
{
    png_err *e = (png_err *)png_get_error_ptr(png);
    if (e != NULL && e->msg != NULL && e->size > 0)
        snprintf(e->msg, e->size, "PNG: %s", text ? text : "libpng error");
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp text)
{
    (void)png;
    (void)text;
}

static void set_msg(char *msg, size_t size, const char *text)
{
    if (msg != NULL && size > 0)
        snprintf(msg, size, "%s", text);
}

/* ---- output ------------------------------------------------------------------------- */

typedef struct full_image {
    const uint8_t *pix;
    size_t row_bytes;
} full_image;

static int full_row(void *ctx, uint32_t y, const uint8_t **row)
{
    const full_image *im = (const full_image *)ctx;
    *row = im->pix + (size_t)y * im->row_bytes;
    return 0;
}

int tool_png_write_gray8(FILE *f, const uint8_t *pix, uint32_t w, uint32_t h, char *msg,
                         size_t msg_size)
{
    full_image im;
    im.pix = pix;
    im.row_bytes = w;
    return tool_png_write_rows(f, w, h, 1, full_row, &im, msg, msg_size);
}

int tool_png_write_rgb8(FILE *f, const uint8_t *pix, uint32_t w, uint32_t h, unsigned channels,
                        char *msg, size_t msg_size)
{
    full_image im;
    im.pix = pix;
    im.row_bytes = (size_t)w * channels;
    return tool_png_write_rows(f, w, h, channels, full_row, &im, msg, msg_size);
}

int tool_png_write_rows(FILE *f, uint32_t w, uint32_t h, unsigned channels, tool_png_row_fn rows,
                        void *ctx, char *msg, size_t msg_size)
{
    png_err err;
    png_structp png;
    png_infop info;
    /* volatile: modified between setjmp and a longjmp */
    volatile uint32_t y = 0;
    volatile int failed = 0;

    err.msg = msg;
    err.size = msg_size;
    if (msg_size > 0)
        msg[0] = '\0';
    if (channels != 1 && channels != 3 && channels != 4) {
        set_msg(msg, msg_size, "PNG: 1, 3 or 4 channels");
        return -1;
    }
    if (w == 0 || h == 0 || w > PNG_UINT_31_MAX / 4 || h > PNG_UINT_31_MAX) {
        if (msg_size > 0)
            snprintf(msg, msg_size, "PNG: image size %lux%lu not allowed", (unsigned long)w,
                     (unsigned long)h);
        return -1;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, on_error, on_warning);
    if (png == NULL) {
        set_msg(msg, msg_size, "PNG: out of memory");
        return -1;
    }
    info = png_create_info_struct(png);
    if (info == NULL) {
        png_destroy_write_struct(&png, NULL);
        set_msg(msg, msg_size, "PNG: out of memory");
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, w, h, 8,
                 channels == 4 ? PNG_COLOR_TYPE_RGB_ALPHA : channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (y = 0; y < h && !failed; y++) {
        const uint8_t *row = NULL;
        if (rows(ctx, y, &row) != 0 || row == NULL)
            failed = 1; /* the callback printed its error */
        else
            png_write_row(png, row);
    }
    if (!failed)
        png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    if (failed) {
        set_msg(msg, msg_size, "");
        return -2;
    }
    return 0;
}

/* ---- input -------------------------------------------------------------------------- */

typedef struct png_in {
    uint32_t max_edge;
    uint8_t *pix;     /* malloc'd; freed here on failure */
    png_bytep *rows;  /* malloc'd */
    uint32_t w, h;
    int has_alpha;
    int rc;           /* -1 until read_all succeeds (survives a longjmp) */
    png_err err;
} png_in;

static int read_all(png_structp png, png_infop info, png_in *in)
{
    png_uint_32 w, h;
    int depth, ctype, interlace;
    uint32_t y;

    png_read_info(png, info);
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, &interlace, NULL, NULL);
    if (w == 0 || h == 0 || w > in->max_edge || h > in->max_edge) {
        snprintf(in->err.msg, in->err.size, "PNG: %lux%lu pixels, more than %lu on a side",
                 (unsigned long)w, (unsigned long)h, (unsigned long)in->max_edge);
        return -1;
    }
    in->has_alpha = (ctype & PNG_COLOR_MASK_ALPHA) != 0 || png_get_valid(png, info, PNG_INFO_tRNS);
    png_set_expand(png); /* palette -> RGB, grey < 8 bits -> 8 bits, tRNS -> alpha */
#ifdef PNG_READ_SCALE_16_TO_8_SUPPORTED
    png_set_scale_16(png);
#else
    png_set_strip_16(png);
#endif
    if ((ctype & PNG_COLOR_MASK_COLOR) == 0)
        png_set_gray_to_rgb(png);
    if (!in->has_alpha)
        png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
    (void)png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != (size_t)w * 4) {
        snprintf(in->err.msg, in->err.size, "PNG: unexpected row size after conversion");
        return -1;
    }
    in->pix = (uint8_t *)malloc((size_t)w * h * 4);
    in->rows = (png_bytep *)malloc(sizeof(png_bytep) * h);
    if (in->pix == NULL || in->rows == NULL) {
        snprintf(in->err.msg, in->err.size, "out of memory for %lux%lu pixels", (unsigned long)w,
                 (unsigned long)h);
        return -1;
    }
    for (y = 0; y < h; y++)
        in->rows[y] = in->pix + (size_t)y * w * 4;
    png_read_image(png, in->rows);
    png_read_end(png, NULL);
    in->w = w;
    in->h = h;
    return 0;
}

/* The setjmp frame: nothing here changes after setjmp(). */
static void guarded_read(png_structp png, png_infop info, FILE *f, png_in *in)
{
    if (setjmp(png_jmpbuf(png)) == 0) {
        png_set_user_limits(png, in->max_edge, in->max_edge);
        png_init_io(png, f);
        png_set_sig_bytes(png, 8);
        in->rc = read_all(png, info, in);
    }
}

int tool_png_read_rgba8(FILE *f, uint32_t max_edge, uint8_t **pix, uint32_t *w, uint32_t *h,
                        int *has_alpha, char *msg, size_t msg_size)
{
    static char dummy[2];
    unsigned char sig[8];
    png_in *in;
    png_structp png;
    png_infop info;
    int rc;

    *pix = NULL;
    if (msg == NULL || msg_size == 0) {
        msg = dummy;
        msg_size = sizeof dummy;
    }
    msg[0] = '\0';
    if (fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
        set_msg(msg, msg_size, "not a PNG file");
        return -1;
    }
    in = (png_in *)calloc(1, sizeof *in);
    if (in == NULL) {
        set_msg(msg, msg_size, "out of memory");
        return -1;
    }
    in->max_edge = max_edge > 65535 ? 65535 : max_edge; /* w * h * 4 < 2^34 */
    in->rc = -1;
    in->err.msg = msg;
    in->err.size = msg_size;
    png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &in->err, on_error, on_warning);
    info = png ? png_create_info_struct(png) : NULL;
    if (info == NULL) {
        if (png)
            png_destroy_read_struct(&png, NULL, NULL);
        free(in);
        set_msg(msg, msg_size, "PNG: out of memory");
        return -1;
    }
    guarded_read(png, info, f, in);
    png_destroy_read_struct(&png, &info, NULL);
    free(in->rows);
    rc = in->rc;
    if (rc == 0) {
        *pix = in->pix;
        *w = in->w;
        *h = in->h;
        *has_alpha = in->has_alpha;
    } else {
        free(in->pix);
        if (msg[0] == '\0')
            set_msg(msg, msg_size, "PNG: read error");
    }
    free(in);
    return rc;
}
