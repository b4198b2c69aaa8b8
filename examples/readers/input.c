/*
 * readers/input.c - volume input for dctvol-compress, whatever the format:
 * the format is chosen from the name or the first bytes (readers.h), the
 * format's reader (nrrd.c, nifti.c, metaimage.c) parses its header into a
 * tool_input (dimensions, type, spacing, geometry, where the voxels are and
 * how: raw or gzip, byte order), and this file opens the voxels and hands
 * them to the encoder slice by slice. Headerless raw data is the format
 * without a header.
 *
 * Gzip data is streamed with zlib's gzread: the encoder reads the volume in
 * several passes of increasing z, so the stream is rewound (gzrewind) when a
 * request goes back, and skipped forward when it jumps ahead.
 */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with realpath */

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>
#include <zlib.h>

#include "tool.h"

#include "readers.h"

int reader_ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    size_t k;
    if (n < m)
        return 0;
    for (k = 0; k < m; k++) {
        char c = s[n - m + k];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != suffix[k])
            return 0;
    }
    return 1;
}

const char *reader_skip_blanks(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* Read one header line into buf without its newline; -1 at end of file,
 * -2 for a line too long. */
int reader_read_line(FILE *f, char *buf, size_t size, uint64_t *consumed)
{
    size_t n;
    if (fgets(buf, (int)size, f) == NULL)
        return -1;
    n = strlen(buf);
    *consumed += n;
    if (n > 0 && buf[n - 1] == '\n')
        buf[--n] = '\0';
    else if (!feof(f))
        return -2;
    if (n > 0 && buf[n - 1] == '\r')
        buf[--n] = '\0';
    return 0;
}

char *reader_join_dir(const char *header_path, const char *name)
{
    const char *slash = strrchr(header_path, '/');
    size_t dl = (name[0] == '/' || slash == NULL) ? 0 : (size_t)(slash - header_path) + 1;
    size_t nl = strlen(name);
    char *p = (char *)malloc(dl + nl + 1);
    if (p != NULL) {
        memcpy(p, header_path, dl);
        memcpy(p + dl, name, nl + 1);
    }
    return p;
}

/* 1 if name has a component "..". */
static int has_dotdot(const char *name)
{
    const char *c = name;
    while (*c) {
        const char *e = strchr(c, '/');
        size_t n = e ? (size_t)(e - c) : strlen(c);
        if (n == 2 && c[0] == '.' && c[1] == '.')
            return 1;
        if (e == NULL)
            break;
        c = e + 1;
    }
    return 0;
}

/* The directory part of path ("." when it has none), malloc'd. */
static char *dir_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    if (slash == NULL)
        return reader_dup_str(".");
    if (slash == path)
        return reader_dup_str("/");
    {
        size_t n = (size_t)(slash - path);
        char *d = (char *)malloc(n + 1);
        if (d != NULL) {
            memcpy(d, path, n);
            d[n] = '\0';
        }
        return d;
    }
}

int reader_data_file(tool_input *in, const char *field, const char *name)
{
    const char *hp = in->path;
    free(in->data_path);
    in->data_path = NULL;
    if (name[0] == '\0') {
        tool_error(hp, "%s is empty", field);
        return -1;
    }
    if (!in->any_data_file && (name[0] == '/' || has_dotdot(name))) {
        tool_error(hp, "%s \"%s\" is outside the header's folder (%s): not read without --any-data-file", field,
                   name, name[0] == '/' ? "an absolute name" : "it climbs with ..");
        return -1;
    }
    in->data_path = reader_join_dir(hp, name);
    if (in->data_path == NULL) {
        tool_error(hp, "out of memory");
        return -1;
    }
    in->data_named = 1;
    return 0;
}

int reader_open_data(tool_input *in)
{
    const char *dp = in->data_path;
    struct stat st;
    /* O_NONBLOCK: a FIFO must not block the open; it is refused below */
    int fd = open(dp, O_RDONLY | O_NONBLOCK | O_NOCTTY), fl;
    if (fd < 0) {
        tool_error(dp, "cannot open: %s", strerror(errno));
        return -1;
    }
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        tool_error(dp, "is not a regular file (a device, FIFO, socket or directory): not read as voxels");
        close(fd);
        return -1;
    }
    if ((fl = fcntl(fd, F_GETFL)) == -1 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) == -1) {
        tool_error(dp, "cannot read: %s", strerror(errno));
        close(fd);
        return -1;
    }
    if (in->data_named && !in->any_data_file) {
        /* named by the header: it must resolve (symbolic links followed) into the header's folder */
        char *dir = dir_of(in->path), *rdir = NULL, *rdata = NULL;
        int inside = 0;
        if (dir != NULL && (rdir = realpath(dir, NULL)) != NULL && (rdata = realpath(dp, NULL)) != NULL) {
            size_t n = strlen(rdir);
            inside = strncmp(rdata, rdir, n) == 0 && (rdata[n] == '/' || (n == 1 && rdir[0] == '/'));
        }
        free(dir);
        free(rdir);
        free(rdata);
        if (!inside) {
            tool_error(dp, "the data file the header names leads outside the header's folder (a symbolic link): not "
                           "read without --any-data-file");
            close(fd);
            return -1;
        }
    }
    return fd;
}

char *reader_dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = (char *)malloc(n);
    if (p != NULL)
        memcpy(p, s, n);
    return p;
}


const char tool_input_formats[] =
    "NRRD (.nrrd, .nhdr), NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr/.img), MetaImage (.mha, .mhd), or headerless raw "
    "with --dims and --type";

/* The format from the name, else from the first bytes. */
static enum tool_format guess(const char *path, FILE *f)
{
    unsigned char b[352];
    size_t n;
    if (reader_ends_with(path, ".nrrd") || reader_ends_with(path, ".nhdr"))
        return TOOL_FMT_NRRD;
    if (reader_ends_with(path, ".nii") || reader_ends_with(path, ".nii.gz") || reader_ends_with(path, ".hdr"))
        return TOOL_FMT_NIFTI;
    if (reader_ends_with(path, ".mha") || reader_ends_with(path, ".mhd"))
        return TOOL_FMT_METAIMAGE;
    n = fread(b, 1, sizeof b, f);
    rewind(f);
    if (n >= 7 && memcmp(b, "NRRD000", 7) == 0)
        return TOOL_FMT_NRRD;
    if ((n >= 348 && (memcmp(b + 344, "n+1", 4) == 0 || memcmp(b + 344, "ni1", 4) == 0)) ||
        (n >= 12 && (memcmp(b + 4, "n+2", 4) == 0 || memcmp(b + 4, "ni2", 4) == 0)) ||
        (n >= 2 && b[0] == 0x1f && b[1] == 0x8b && reader_ends_with(path, ".gz")))
        return TOOL_FMT_NIFTI;
    if (n >= 5 && (memcmp(b, "NDims", 5) == 0 || memcmp(b, "ObjectType", 10) == 0))
        return TOOL_FMT_METAIMAGE;
    return TOOL_FMT_RAW;
}

int tool_input_probe(tool_input *in, const char *path, unsigned flags)
{
    FILE *f;
    int rc = 0;

    memset(in, 0, sizeof *in);
    in->any_data_file = (flags & TOOL_INPUT_ANY_DATA_FILE) != 0;
    dctvol_geometry_default(&in->geom);
    in->path = path;
    f = fopen(path, "rb");
    if (f == NULL) {
        tool_error(path, "cannot open: %s", strerror(errno));
        return -1;
    }
    in->format = guess(path, f);
    switch (in->format) {
    case TOOL_FMT_NRRD:
        rc = reader_nrrd(in, f);
        break;
    case TOOL_FMT_NIFTI:
        rc = reader_nifti(in, f);
        break;
    case TOOL_FMT_METAIMAGE:
        rc = reader_metaimage(in, f);
        break;
    default:
        in->data_path = reader_dup_str(path);
        if (in->data_path == NULL) {
            tool_error(path, "out of memory");
            rc = -1;
        }
        break;
    }
    fclose(f);
    if (rc == 0 && in->format != TOOL_FMT_RAW && !tool_spacings_ok(in->spacing)) {
        tool_error(path, "the header's voxel spacings %g, %g, %g are more than %g apart (the largest over the smallest)",
                   (double)in->spacing[0], (double)in->spacing[1], (double)in->spacing[2], TOOL_SPACING_RATIO);
        rc = -1;
    }
    if (rc == 0 && in->has_geom && dctvol_geometry_check(&in->geom) != 0) {
        tool_error(path, "the header's frame or rescale is not valid (degenerate axes, or values out of range)");
        rc = -1;
    }
    return rc;
}

/* A gzip skip (NRRD byte skip, NIfTI vox_offset of a .nii.gz) of at most the
 * volume's bytes plus this: the decompression work stays a function of the
 * volume's size. */
#define GZIP_SKIP_SLACK (1u << 20)

/*
 * The gzip data from in->data_offset of fd, checked in one pass before the
 * encoder reads it: gzip members (RFC 1952; several in a row are one stream,
 * as gzip -d takes them) whose output is exactly in->skip + need bytes, and
 * nothing after them. Data that is not gzip (zlib's gzread would pass it on
 * as it is), a stream that ends early or goes on, and bytes after the last
 * member are refused. Decompresses at most skip + need + 1 bytes.
 */
static int gzip_check(tool_input *in, int fd, uint64_t need)
{
    static unsigned char ibuf[1 << 16], obuf[1 << 16];
    const uint64_t want = in->skip + need;
    uint64_t out = 0;
    z_stream zs;
    int zr = Z_OK, member = 0, rc = -1;
    const char *why = NULL;

    if (lseek(fd, (off_t)in->data_offset, SEEK_SET) < 0) {
        tool_error(in->data_path, "cannot seek to the data: %s", strerror(errno));
        return -1;
    }
    memset(&zs, 0, sizeof zs);
    if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) {
        tool_error(in->data_path, "cannot start gzip decoding");
        return -1;
    }
    for (;;) {
        if (zs.avail_in == 0) {
            ssize_t n = read(fd, ibuf, sizeof ibuf);
            if (n < 0) {
                why = "read error";
                break;
            }
            if (n == 0) { /* end of the file */
                if (zr == Z_STREAM_END && member > 0)
                    rc = 0;
                else
                    why = out == 0 && zs.total_in == 0 ? "no gzip data" : "the gzip data ends before the volume does";
                break;
            }
            zs.next_in = ibuf;
            zs.avail_in = (uInt)n;
        }
        if (member == 0 || zr == Z_STREAM_END) { /* the first member, another one, or junk */
            if (zs.next_in[0] != 0x1f || (zs.avail_in > 1 && zs.next_in[1] != 0x8b)) {
                why = member == 0 ? "the data is not gzip (encoding gzip)" : "bytes after the gzip data";
                break;
            }
            if (member > 0)
                inflateReset(&zs);
            member++;
        }
        do {
            zs.next_out = obuf;
            zs.avail_out = sizeof obuf;
            zr = inflate(&zs, Z_NO_FLUSH);
            if (zr != Z_OK && zr != Z_STREAM_END && zr != Z_BUF_ERROR) {
                why = zs.msg != NULL ? zs.msg : "corrupt gzip data";
                break;
            }
            out += sizeof obuf - zs.avail_out;
            if (out > want) {
                why = "the gzip data is longer than the volume";
                break;
            }
        } while (zr != Z_STREAM_END && zs.avail_in > 0);
        if (why != NULL)
            break;
    }
    inflateEnd(&zs);
    if (rc == 0 && out != want) {
        why = "the gzip data ends before the volume does";
        rc = -1;
    }
    if (rc != 0)
        tool_error(in->data_path, "%s", why ? why : "corrupt gzip data");
    return rc;
}

int tool_input_start(tool_input *in)
{
    const char *dp = in->data_path;
    uint64_t need;
    struct stat st;

    if (tool_volume_bytes(in->dims, in->type, &need) != 0) {
        tool_error(in->path, "volume size overflows");
        return -1;
    }
    if (in->gzip) {
        int fd = reader_open_data(in);
        if (fd < 0)
            return -1;
        if (in->skip > need + GZIP_SKIP_SLACK) {
            tool_error(in->path, "skips %llu bytes of the gzip data, more than the volume's %llu + %u",
                       (unsigned long long)in->skip, (unsigned long long)need, GZIP_SKIP_SLACK);
            close(fd);
            return -1;
        }
        if (gzip_check(in, fd, need) != 0) {
            close(fd);
            return -1;
        }
        if (lseek(fd, (off_t)in->data_offset, SEEK_SET) < 0) {
            tool_error(dp, "cannot seek to the data: %s", strerror(errno));
            close(fd);
            return -1;
        }
        /* gzdopen remembers this position: gzrewind comes back to it. */
        in->gz = gzdopen(fd, "rb");
        if (in->gz == NULL) {
            tool_error(dp, "cannot start gzip decoding");
            close(fd);
            return -1;
        }
        gzbuffer(in->gz, 1u << 17);
        in->next_z = UINT32_MAX; /* not positioned */
        return 0;
    }

    {
        int fd = reader_open_data(in);
        if (fd < 0)
            return -1;
        if ((in->f = fdopen(fd, "rb")) == NULL) {
            tool_error(dp, "cannot open: %s", strerror(errno));
            close(fd);
            return -1;
        }
    }
    if (fstat(fileno(in->f), &st) != 0) {
        tool_error(dp, "cannot read: %s", strerror(errno));
        return -1;
    }
    if (in->data_offset == UINT64_MAX) /* NRRD byte skip -1: data at the end */
        in->data_offset = (uint64_t)st.st_size >= need ? (uint64_t)st.st_size - need : 0;
    if ((uint64_t)st.st_size < in->data_offset ||
        (uint64_t)st.st_size - in->data_offset < need ||
        (in->format == TOOL_FMT_RAW && (uint64_t)st.st_size != need)) {
        uint64_t have = (uint64_t)st.st_size > in->data_offset
                            ? (uint64_t)st.st_size - in->data_offset
                            : 0;
        if (in->format != TOOL_FMT_RAW)
            tool_error(dp, "has %llu bytes of data, but %lux%lux%lu %s needs %llu",
                       (unsigned long long)have, (unsigned long)in->dims[0],
                       (unsigned long)in->dims[1], (unsigned long)in->dims[2],
                       tool_type_name(in->type), (unsigned long long)need);
        else
            tool_error(dp, "is %llu bytes, but --dims %lux%lux%lu --type %s needs %llu",
                       (unsigned long long)have, (unsigned long)in->dims[0],
                       (unsigned long)in->dims[1], (unsigned long)in->dims[2],
                       tool_type_name(in->type), (unsigned long long)need);
        return -1;
    }
    in->raw.f = in->f;
    in->raw.base = in->data_offset;
    memcpy(in->raw.dims, in->dims, sizeof in->dims);
    in->raw.type = in->type;
    return 0;
}

/* Read exactly len bytes from the gzip stream (or fail with in->msg). */
static int gz_read_all(tool_input *in, void *dst, uint64_t len)
{
    unsigned char *p = (unsigned char *)dst;
    while (len > 0) {
        unsigned chunk = len > (1u << 30) ? (1u << 30) : (unsigned)len;
        int n = gzread(in->gz, p, chunk);
        if (n < 0) {
            int zerr;
            const char *m = gzerror(in->gz, &zerr);
            snprintf(in->msg, sizeof in->msg, "gzip data: %s", m ? m : "read error");
            return DCTVOL_E_IO;
        }
        if (n == 0) {
            snprintf(in->msg, sizeof in->msg, "gzip data ends before the volume does");
            return DCTVOL_E_EOF;
        }
        p += n;
        len -= (uint64_t)n;
    }
    return 0;
}

/* Discard len bytes of the gzip stream. */
static int gz_skip(tool_input *in, uint64_t len)
{
    unsigned char tmp[16384];
    while (len > 0) {
        uint64_t c = len > sizeof tmp ? sizeof tmp : len;
        int err = gz_read_all(in, tmp, c);
        if (err)
            return err;
        len -= c;
    }
    return 0;
}

/* Bytes in file order (in->big_endian) to host-order 16-bit values. */
static void to_host16(const tool_input *in, void *buf, size_t n)
{
    if (in->big_endian == !tool_host_le())
        return;
    tool_swap16(buf, n);
}

int tool_input_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    tool_input *in = (tool_input *)ctx;
    uint64_t slice = (uint64_t)in->dims[0] * in->dims[1] * tool_type_bytes(in->type);
    uint64_t total;
    int err;

    in->msg[0] = '\0';
    if (z >= in->dims[2] || nz > in->dims[2] - z)
        return DCTVOL_E_ARG;
    total = slice * nz; /* fits: the caller's buffer holds it */
    if (total > SIZE_MAX)
        return DCTVOL_E_ARG;

    if (in->gz == NULL) {
        err = dctvol_raw_read_slices(&in->raw, z, nz, dst);
        if (err == DCTVOL_E_EOF)
            snprintf(in->msg, sizeof in->msg, "file ends before the volume does");
        else if (err != 0)
            snprintf(in->msg, sizeof in->msg, "read error");
        /* dctvol_raw_read_slices gives host order from little-endian data. */
        if (err == 0 && in->big_endian && tool_type_bytes(in->type) == 2)
            tool_swap16(dst, (size_t)(total / 2));
        return err;
    }

    if (in->next_z == UINT32_MAX || z < in->next_z) {
        if (gzrewind(in->gz) != 0) {
            snprintf(in->msg, sizeof in->msg, "cannot rewind the gzip data");
            return DCTVOL_E_IO;
        }
        in->next_z = 0;
        if ((err = gz_skip(in, in->skip)) != 0)
            return err;
    }
    if (z > in->next_z) {
        if ((err = gz_skip(in, slice * (z - in->next_z))) != 0)
            return err;
    }
    in->next_z = UINT32_MAX; /* unknown until this read succeeds */
    if ((err = gz_read_all(in, dst, total)) != 0)
        return err;
    in->next_z = z + nz;
    if (in->next_z == in->dims[2]) {
        /* the last slice: the stream must end here, its CRC-32 and length
         * trailer read and checked by zlib */
        unsigned char extra;
        int n = gzread(in->gz, &extra, 1), zerr = Z_OK;
        const char *m = gzerror(in->gz, &zerr);
        if (n < 0 || zerr != Z_OK) { /* zlib reports a cut stream as 0 and Z_BUF_ERROR */
            snprintf(in->msg, sizeof in->msg, "gzip data: %s", m && *m ? m : "read error");
            return zerr == Z_BUF_ERROR ? DCTVOL_E_EOF : DCTVOL_E_IO;
        }
        if (n > 0) {
            snprintf(in->msg, sizeof in->msg, "gzip data is longer than the volume");
            return DCTVOL_E_IO;
        }
    }
    if (tool_type_bytes(in->type) == 2)
        to_host16(in, dst, (size_t)(total / 2));
    return 0;
}

void tool_input_close(tool_input *in)
{
    if (in->f != NULL)
        fclose(in->f);
    if (in->gz != NULL)
        gzclose(in->gz);
    free(in->data_path);
    in->f = NULL;
    in->gz = NULL;
    in->data_path = NULL;
}

