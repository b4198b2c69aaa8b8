/*
 * fuzz_nrrd.c - the volume readers of dctvol-compress (examples/readers/:
 * NRRD, and NIfTI and MetaImage for inputs with their magic):
 * tool_input_probe (header parser), then for a header it accepts and a
 * small enough volume tool_input_start and tool_input_read_slices (raw and
 * gzip data, attached or detached, line and byte skips, both byte orders).
 *
 * Input: the whole NRRD file. The reader takes a path, not a FILE*, and
 * opens the detached data file a header names with the real open calls, so
 * each execution builds a sandbox in a private temporary directory (made
 * and removed in each execution): box/in.nrrd (the input), and beside it
 * what a hostile header would name: d.raw and d.gz (data), sub/e.raw, a
 * FIFO "fifo" (no writer: a blocking open or read would hang the run, which
 * libFuzzer's -timeout reports), "zero" -> /dev/zero, "out" -> ../secret
 * (outside the box), and the secret itself one level up. The nrrd.dict
 * tokens name them. Messages go to a buffer instead of stderr (tool_error is
 * redirected by a macro, the readers being compiled into this file).
 *
 * Checks: a header accepted gives dims, type and a data file; the data file
 * a started input reads resolves into the box (docs/LIMITS.md: never the
 * secret, a device or a FIFO); slices read back fail only with the
 * documented codes, with a message when they fail for a data reason.
 */
#define _POSIX_C_SOURCE 200809L
#define _XOPEN_SOURCE 700 /* realpath, as examples/readers/input.c */

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>
#include <zlib.h>

/* tool.h is read with tool_error renamed: the messages of the readers come
 * here, not to stderr. */
#define tool_error fuzz_nrrd_error
#include "tool.h"

#include "fuzz_common.h"

#define NRRD_MAX_INPUT (1u << 18)
#define VOLUME_MAX (1u << 20)    /* bytes of voxels read back at most */
#define SKIP_MAX (1u << 20)      /* gzip bytes skipped at most */
#define SLICE_BUF (1u << 18)

static char dir_path[512];
static char box_path[600];
static char file_path[700];
static uint8_t slices[SLICE_BUF];
static char last_msg[600];

void fuzz_nrrd_error(const char *what, const char *fmt, ...)
{
    va_list ap;
    char text[512];
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    snprintf(last_msg, sizeof last_msg, "%s: %s", what ? what : "", text);
}

#include "readers/input.c"
#include "readers/metaimage.c"
#include "readers/nifti.c"
#include "readers/nrrd.c"

/* The sandbox's entries, relative to dir_path, made in this order and
 * removed in the reverse one. */
static const char *const box_files[] = {"secret", "box/d.raw", "box/d.gz", "box/sub/e.raw"};
static const char *const box_links[][2] = {{"box/zero", "/dev/zero"}, {"box/out", "../secret"}};

static void sub_path(char *out, size_t n, const char *rel)
{
    snprintf(out, n, "%s/%s", dir_path, rel);
}

/* The directory lives for one execution only (the fuzzers end a process
 * without running atexit handlers). */
static void cleanup(void)
{
    char p[700];
    size_t k;
    if (dir_path[0] == '\0')
        return;
    if (file_path[0])
        unlink(file_path);
    for (k = 0; k < sizeof box_links / sizeof box_links[0]; k++) {
        sub_path(p, sizeof p, box_links[k][0]);
        unlink(p);
    }
    sub_path(p, sizeof p, "box/fifo");
    unlink(p);
    for (k = sizeof box_files / sizeof box_files[0]; k-- > 0;) {
        sub_path(p, sizeof p, box_files[k]);
        unlink(p);
    }
    sub_path(p, sizeof p, "box/sub");
    rmdir(p);
    rmdir(box_path);
    rmdir(dir_path);
    file_path[0] = dir_path[0] = box_path[0] = '\0';
}

static void put_file(const char *rel, unsigned char fill, int gz)
{
    static unsigned char buf[4096];
    char p[700];
    memset(buf, fill, sizeof buf);
    sub_path(p, sizeof p, rel);
    if (gz) {
        gzFile g = gzopen(p, "wb");
        if (g == NULL || gzwrite(g, buf, sizeof buf) != (int)sizeof buf || gzclose(g) != Z_OK) {
            perror("fuzz_nrrd: writing the sandbox");
            abort();
        }
        return;
    }
    {
        FILE *f = fopen(p, "wb");
        if (f == NULL || fwrite(buf, 1, sizeof buf, f) != sizeof buf || fclose(f) != 0) {
            perror("fuzz_nrrd: writing the sandbox");
            abort();
        }
    }
}

static void setup(void)
{
    const char *tmp = getenv("TMPDIR");
    char p[700];
    size_t k;
    if (tmp == NULL || tmp[0] == '\0' || strlen(tmp) > 400)
        tmp = "/tmp";
    snprintf(dir_path, sizeof dir_path, "%s/dctvol-fuzz-nrrd-XXXXXX", tmp);
    if (mkdtemp(dir_path) == NULL) {
        perror("fuzz_nrrd: mkdtemp");
        abort();
    }
    sub_path(box_path, sizeof box_path, "box");
    sub_path(p, sizeof p, "box/sub");
    if (mkdir(box_path, 0700) != 0 || mkdir(p, 0700) != 0) {
        perror("fuzz_nrrd: mkdir");
        abort();
    }
    put_file(box_files[0], 0xa5, 0); /* the secret: a byte no other file has */
    put_file(box_files[1], 0x11, 0);
    put_file(box_files[2], 0x22, 1);
    put_file(box_files[3], 0x33, 0);
    for (k = 0; k < sizeof box_links / sizeof box_links[0]; k++) {
        sub_path(p, sizeof p, box_links[k][0]);
        if (symlink(box_links[k][1], p) != 0) {
            perror("fuzz_nrrd: symlink");
            abort();
        }
    }
    sub_path(p, sizeof p, "box/fifo");
    if (mkfifo(p, 0600) != 0) {
        perror("fuzz_nrrd: mkfifo");
        abort();
    }
}

/* 1 if path resolves to a regular file inside the box. */
static int in_box(const char *path)
{
    char *r = realpath(path, NULL), *rb = realpath(box_path, NULL);
    struct stat st;
    int ok = r != NULL && rb != NULL && strncmp(r, rb, strlen(rb)) == 0 && r[strlen(rb)] == '/' &&
             stat(r, &st) == 0 && S_ISREG(st.st_mode);
    free(r);
    free(rb);
    return ok;
}

/* The input's name: by its magic, so that each reader gets the inputs of
 * its format (NRRD for everything else, as before the other readers). */
static void name_input(const uint8_t *data, size_t size)
{
    const char *ext = ".nrrd";
    if ((size >= 348 && (memcmp(data + 344, "n+1", 4) == 0 || memcmp(data + 344, "ni1", 4) == 0)) ||
        (size >= 8 && memcmp(data + 4, "n+2", 4) == 0))
        ext = ".nii";
    else if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b)
        ext = ".nii.gz";
    else if ((size >= 5 && memcmp(data, "NDims", 5) == 0) || (size >= 10 && memcmp(data, "ObjectType", 10) == 0))
        ext = ".mha";
    snprintf(file_path, sizeof file_path, "%s/in%s", box_path, ext);
}

static void write_input(const uint8_t *data, size_t size)
{
    FILE *f = fopen(file_path, "wb");
    if (f == NULL || (size > 0 && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror("fuzz_nrrd: writing the input");
        abort();
    }
}

static void read_back(tool_input *in)
{
    uint64_t slice = (uint64_t)in->dims[0] * in->dims[1] * tool_type_bytes(in->type);
    uint32_t Z = in->dims[2], z, nz;
    int err;

    if (slice == 0 || slice > SLICE_BUF)
        return;
    nz = (uint32_t)(SLICE_BUF / slice);
    /* the last slice first (a gzip stream skips forward), then in order,
     * then the first again (a gzip stream rewinds) */
    err = tool_input_read_slices(in, Z - 1, 1, slices);
    FUZZ_CHECK(err == 0 || err == DCTVOL_E_EOF || err == DCTVOL_E_IO);
    if (err)
        FUZZ_CHECK(in->msg[0] != '\0' && memchr(in->msg, '\0', sizeof in->msg) != NULL);
    for (z = 0; z < Z; z += nz) {
        uint32_t n = Z - z < nz ? Z - z : nz;
        err = tool_input_read_slices(in, z, n, slices);
        FUZZ_CHECK(err == 0 || err == DCTVOL_E_EOF || err == DCTVOL_E_IO);
        if (err)
            break;
    }
    (void)tool_input_read_slices(in, 0, 1, slices);
    /* outside the volume */
    FUZZ_CHECK(tool_input_read_slices(in, Z, 1, slices) == DCTVOL_E_ARG);
    FUZZ_CHECK(tool_input_read_slices(in, 0, Z + 1, slices) == DCTVOL_E_ARG);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    tool_input in;
    uint64_t bytes;
    int rc;

    if (size > NRRD_MAX_INPUT)
        return 0;
    setup();
    name_input(data, size);
    write_input(data, size);
    last_msg[0] = '\0';
    rc = tool_input_probe(&in, file_path, 0);
    FUZZ_CHECK(rc == 0 || rc == -1);
    if (rc != 0) {
        FUZZ_CHECK(last_msg[0] != '\0');
        tool_input_close(&in);
        cleanup();
        return 0;
    }
    FUZZ_CHECK(in.format != TOOL_FMT_RAW);
    FUZZ_CHECK(!in.has_geom || dctvol_geometry_check(&in.geom) == 0);
    FUZZ_CHECK(in.type >= DCTVOL_U8 && in.type <= DCTVOL_I16);
    FUZZ_CHECK(in.dims[0] >= 1 && in.dims[1] >= 1 && in.dims[2] >= 1);
    FUZZ_CHECK(in.dims[0] <= DCTVOL_MAX_DIM && in.dims[1] <= DCTVOL_MAX_DIM && in.dims[2] <= DCTVOL_MAX_DIM);
    FUZZ_CHECK(in.data_path != NULL);
    FUZZ_CHECK(in.spacing[0] >= 0 && in.spacing[1] >= 0 && in.spacing[2] >= 0);
    if (tool_volume_bytes(in.dims, in.type, &bytes) == 0 && bytes <= VOLUME_MAX && in.skip <= SKIP_MAX) {
        last_msg[0] = '\0';
        if (tool_input_start(&in) == 0) {
            FUZZ_CHECK(in_box(in.data_path)); /* never the secret, a device or a FIFO */
            read_back(&in);
        }
        else
            FUZZ_CHECK(last_msg[0] != '\0');
    }
    tool_input_close(&in);
    cleanup();
    return 0;
}
