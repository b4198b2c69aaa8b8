/*
 * tool_png.c - 8-bit greyscale PNG output through libpng.
 *
 * libpng reports errors by longjmp to the setjmp point of png_jmpbuf(); our
 * error callback copies the message first so that the tool can print it on
 * its one error line. Everything that changes after setjmp() lives in a
 * separate function, so no local variable of the setjmp frame needs to be
 * volatile.
 */
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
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

static void write_all(png_structp png, png_infop info, const uint8_t *pix, uint32_t w, uint32_t h)
{
    uint32_t y;
    png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (y = 0; y < h; y++)
        png_write_row(png, pix + (size_t)y * w);
    png_write_end(png, info);
}

int tool_png_write_gray8(FILE *f, const uint8_t *pix, uint32_t w, uint32_t h, char *msg,
                         size_t msg_size)
{
    png_err err;
    png_structp png;
    png_infop info;

    err.msg = msg;
    err.size = msg_size;
    if (msg_size > 0)
        msg[0] = '\0';
    if (w == 0 || h == 0 || w > PNG_UINT_31_MAX || h > PNG_UINT_31_MAX) {
        snprintf(msg, msg_size, "PNG: image size %lux%lu not allowed", (unsigned long)w,
                 (unsigned long)h);
        return -1;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, on_error, on_warning);
    if (png == NULL) {
        snprintf(msg, msg_size, "PNG: out of memory");
        return -1;
    }
    info = png_create_info_struct(png);
    if (info == NULL) {
        png_destroy_write_struct(&png, NULL);
        snprintf(msg, msg_size, "PNG: out of memory");
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_init_io(png, f);
    write_all(png, info, pix, w, h);
    png_destroy_write_struct(&png, &info);
    return 0;
}
