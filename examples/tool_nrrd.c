/*
 * tool_nrrd.c - volume input for dctvol-compress: headerless raw data, or a
 * NRRD file (http://teem.sourceforge.net/nrrd/format.html) of the subset
 * that holds one scalar volume:
 *
 *   NRRD0001..NRRD0005 magic, "field: value" lines, "#" comments,
 *   "key:=value" pairs (ignored), a blank line before attached data;
 *   dimension: 3; sizes: X Y Z; type: uchar/unsigned char/uint8/uint8_t,
 *   ushort/unsigned short [int]/uint16/uint16_t, short/short int/
 *   signed short [int]/int16/int16_t; endian: little|big; encoding: raw or
 *   gzip|gz; spacings: or space directions: (voxel spacing and, with
 *   space: and space origin:, the frame in patient space: LPS and RAS kept,
 *   LAS turned into RAS); data file:
 *   (detached data, relative to the header's directory); line skip:,
 *   byte skip: (-1 = data at the end of the file, raw only).
 *
 * Gzip data is streamed with zlib's gzread: the encoder reads the volume in
 * several passes of increasing z, so the stream is rewound (gzrewind) when a
 * request goes back, and skipped forward when it jumps ahead.
 */
#define _POSIX_C_SOURCE 200809L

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

#define LINE_MAX_BYTES 8192
#define HEADER_MAX_BYTES (1u << 20)

static int ends_with(const char *s, const char *suffix)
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

static const char *skip_blanks(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* Strict unsigned decimal at *s; advances past it. */
static int read_uint(const char **s, uint64_t max, uint64_t *out)
{
    const char *p = *s;
    uint64_t v = 0;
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

static int parse_nrrd_type(const char *v, unsigned *type)
{
    static const char *const u8[] = {"uchar", "unsigned char", "uint8", "uint8_t"};
    static const char *const u16[] = {"ushort", "unsigned short", "unsigned short int", "uint16",
                                      "uint16_t"};
    static const char *const i16[] = {"short", "short int", "signed short", "signed short int",
                                      "int16", "int16_t"};
    size_t k;
    for (k = 0; k < sizeof u8 / sizeof u8[0]; k++)
        if (strcmp(v, u8[k]) == 0)
            return *type = DCTVOL_U8, 0;
    for (k = 0; k < sizeof u16 / sizeof u16[0]; k++)
        if (strcmp(v, u16[k]) == 0)
            return *type = DCTVOL_U16, 0;
    for (k = 0; k < sizeof i16 / sizeof i16[0]; k++)
        if (strcmp(v, i16[k]) == 0)
            return *type = DCTVOL_I16, 0;
    return -1;
}

/* "sizes: X Y Z" */
static int parse_sizes(const char *v, uint32_t dims[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        uint64_t n;
        v = skip_blanks(v);
        if (read_uint(&v, DCTVOL_MAX_DIM, &n) != 0 || n == 0)
            return -1;
        dims[k] = (uint32_t)n;
    }
    return *skip_blanks(v) == '\0' ? 0 : -1;
}

/* "spacings: a b c" (nan for an unknown one). */
static int parse_spacings(const char *v, float sp[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        char *e;
        double d;
        v = skip_blanks(v);
        if (strncmp(v, "nan", 3) == 0 || strncmp(v, "NaN", 3) == 0) {
            sp[k] = 0;
            v += 3;
            continue;
        }
        d = strtod(v, &e);
        if (e == v || !(fabs(d) < 1e30)) /* the encoder's limit; also no inf as float */
            return -1;
        sp[k] = (float)fabs(d);
        v = e;
    }
    return *skip_blanks(v) == '\0' ? 0 : -1;
}

/* "(a,b,c)": three finite numbers of magnitude below 1e30; the text after it. */
static const char *parse_vector(const char *v, double out[3])
{
    int c;
    v = skip_blanks(v);
    if (*v++ != '(')
        return NULL;
    for (c = 0; c < 3; c++) {
        char *e;
        double d = strtod(v, &e);
        if (e == v || !(fabs(d) < 1e30))
            return NULL;
        out[c] = d;
        v = skip_blanks(e);
        if (*v++ != (c < 2 ? ',' : ')'))
            return NULL;
    }
    return v;
}

/* "space directions: (a,b,c) (d,e,f) (g,h,i)": spacing = vector lengths,
 * directions the vectors over them (signs and rotations kept). */
static int parse_directions(const char *v, float sp[3], double dir[3][3])
{
    int k, c;
    for (k = 0; k < 3; k++) {
        double d[3], len;
        v = skip_blanks(v);
        if (strncmp(v, "none", 4) == 0)
            return -1;
        if ((v = parse_vector(v, d)) == NULL)
            return -1;
        len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > 0 && len < 1e30) || !((float)len > 0))
            return -1;
        sp[k] = (float)len;
        for (c = 0; c < 3; c++)
            dir[k][c] = d[c] / len;
    }
    return *skip_blanks(v) == '\0' ? 0 : -1;
}

/* "space: ..." of a 3D space: DCTVOL_SPACE_*, and whether x is left-right
 * flipped against it (LAS is RAS with x mirrored); -1 if not known. */
static int parse_space(const char *v, int *flip_x)
{
    static const struct {
        const char *name;
        int space, flip;
    } spaces[] = {
        {"left-posterior-superior", DCTVOL_SPACE_LPS, 0}, {"LPS", DCTVOL_SPACE_LPS, 0},
        {"right-anterior-superior", DCTVOL_SPACE_RAS, 0}, {"RAS", DCTVOL_SPACE_RAS, 0},
        {"left-anterior-superior", DCTVOL_SPACE_RAS, 1},  {"LAS", DCTVOL_SPACE_RAS, 1},
        {"scanner-xyz", DCTVOL_SPACE_NONE, 0},            {"3D-right-handed", DCTVOL_SPACE_NONE, 0},
        {"3D-left-handed", DCTVOL_SPACE_NONE, 0},
    };
    size_t k;
    for (k = 0; k < sizeof spaces / sizeof spaces[0]; k++)
        if (strcmp(v, spaces[k].name) == 0) {
            *flip_x = spaces[k].flip;
            return spaces[k].space;
        }
    return -1;
}

/* Read one header line into buf without its newline; -1 at end of file,
 * -2 for a line too long. */
static int read_line(FILE *f, char *buf, size_t size, uint64_t *consumed)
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

static char *join_dir(const char *header_path, const char *name)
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

static char *dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = (char *)malloc(n);
    if (p != NULL)
        memcpy(p, s, n);
    return p;
}

static int parse_header(tool_input *in, FILE *f)
{
    char line[LINE_MAX_BYTES];
    uint64_t pos = 0;
    int have_dim = 0, have_sizes = 0, have_enc = 0, attached = 0, rc, flip_x = 0;
    long line_skip = 0, byte_skip = 0;
    const char *p = in->path;

    dctvol_geometry_default(&in->geom);

    rc = read_line(f, line, sizeof line, &pos);
    if (rc != 0 || strncmp(line, "NRRD000", 7) != 0 || line[7] < '1' || line[7] > '5' ||
        line[8] != '\0') {
        tool_error(p, "not a NRRD file (no NRRD0001..NRRD0005 magic line)");
        return -1;
    }
    for (;;) {
        char *val;
        rc = read_line(f, line, sizeof line, &pos);
        if (rc == -2 || pos > HEADER_MAX_BYTES) {
            tool_error(p, "NRRD header line too long");
            return -1;
        }
        if (rc == -1)
            break; /* end of file: a detached header */
        if (line[0] == '\0') {
            attached = 1;
            break;
        }
        if (line[0] == '#')
            continue;
        val = strstr(line, ": ");
        if (val == NULL) {
            if (strstr(line, ":=") != NULL)
                continue; /* key/value pair */
            tool_error(p, "bad NRRD header line \"%.60s\"", line);
            return -1;
        }
        if (strstr(line, ":=") != NULL && strstr(line, ":=") < val)
            continue;
        *val = '\0';
        val += 2;
        while (*val == ' ' || *val == '\t')
            val++;
        {
            size_t n = strlen(val);
            while (n > 0 && (val[n - 1] == ' ' || val[n - 1] == '\t'))
                val[--n] = '\0';
        }

        if (strcmp(line, "dimension") == 0) {
            if (strcmp(val, "3") != 0) {
                tool_error(p, "NRRD dimension %s: only 3D volumes are supported", val);
                return -1;
            }
            have_dim = 1;
        } else if (strcmp(line, "sizes") == 0) {
            if (parse_sizes(val, in->dims) != 0) {
                tool_error(p, "bad NRRD sizes \"%s\" (want three of 1..%lu)", val,
                           (unsigned long)DCTVOL_MAX_DIM);
                return -1;
            }
            have_sizes = 1;
        } else if (strcmp(line, "type") == 0) {
            if (parse_nrrd_type(val, &in->type) != 0) {
                tool_error(p, "NRRD type \"%s\" not supported (uint8, uint16 or int16)", val);
                return -1;
            }
        } else if (strcmp(line, "endian") == 0) { /* little when not given */
            if (strcmp(val, "little") == 0)
                in->big_endian = 0;
            else if (strcmp(val, "big") == 0)
                in->big_endian = 1;
            else {
                tool_error(p, "bad NRRD endian \"%s\"", val);
                return -1;
            }
        } else if (strcmp(line, "encoding") == 0) {
            if (strcmp(val, "raw") == 0)
                in->gzip = 0;
            else if (strcmp(val, "gzip") == 0 || strcmp(val, "gz") == 0)
                in->gzip = 1;
            else {
                tool_error(p, "NRRD encoding \"%s\" not supported (raw or gzip)", val);
                return -1;
            }
            have_enc = 1;
        } else if (strcmp(line, "spacings") == 0) {
            if (parse_spacings(val, in->spacing) != 0) {
                tool_error(p, "bad NRRD spacings \"%s\"", val);
                return -1;
            }
        } else if (strcmp(line, "space directions") == 0) {
            if (parse_directions(val, in->spacing, in->geom.direction) != 0) {
                tool_error(p, "bad NRRD space directions \"%s\"", val);
                return -1;
            }
            in->has_geom = 1;
        } else if (strcmp(line, "space origin") == 0) {
            const char *e = parse_vector(val, in->geom.origin);
            if (e == NULL || *skip_blanks(e) != '\0') {
                tool_error(p, "bad NRRD space origin \"%s\"", val);
                return -1;
            }
            in->has_geom = 1;
        } else if (strcmp(line, "space") == 0) {
            int sp = parse_space(val, &flip_x);
            if (sp < 0) {
                tool_error(p, "NRRD space \"%s\" not supported (a 3D space: LPS, RAS, LAS, scanner-xyz, "
                              "3D-right-handed, 3D-left-handed)",
                           val);
                return -1;
            }
            in->geom.space = (unsigned)sp;
            in->has_geom = 1;
        } else if (strcmp(line, "space dimension") == 0) {
            if (strcmp(val, "3") != 0) {
                tool_error(p, "NRRD space dimension %s: only 3 is supported", val);
                return -1;
            }
        } else if (strcmp(line, "data file") == 0 || strcmp(line, "datafile") == 0) {
            if (strncmp(val, "LIST", 4) == 0 || strchr(val, '%') != NULL) {
                tool_error(p, "NRRD data file lists are not supported");
                return -1;
            }
            free(in->data_path);
            in->data_path = join_dir(in->path, val);
            if (in->data_path == NULL) {
                tool_error(p, "out of memory");
                return -1;
            }
        } else if (strcmp(line, "line skip") == 0 || strcmp(line, "lineskip") == 0) {
            if (tool_parse_long(val, 0, 1L << 30, &line_skip) != 0) {
                tool_error(p, "bad NRRD line skip \"%s\"", val);
                return -1;
            }
        } else if (strcmp(line, "byte skip") == 0 || strcmp(line, "byteskip") == 0) {
            if (tool_parse_long(val, -1, LONG_MAX, &byte_skip) != 0) {
                tool_error(p, "bad NRRD byte skip \"%s\"", val);
                return -1;
            }
        }
        /* Other fields (kinds, space units, content, ...) do not matter here. */
    }
    if (flip_x) { /* LAS: the same vectors in RAS with x negated */
        int k;
        in->geom.origin[0] = -in->geom.origin[0];
        for (k = 0; k < 3; k++)
            in->geom.direction[k][0] = -in->geom.direction[k][0];
    }
    if (in->has_geom && dctvol_geometry_check(&in->geom) != 0) {
        tool_error(p, "NRRD space directions and origin do not make a valid frame (degenerate, or out of range)");
        return -1;
    }

    if (!have_dim || !have_sizes || in->type == 0 || !have_enc) {
        tool_error(p, "NRRD header lacks %s", !have_dim ? "dimension" : !have_sizes ? "sizes"
                                                 : in->type == 0             ? "type"
                                                                             : "encoding");
        return -1;
    }
    if (in->data_path == NULL) {
        if (!attached) {
            tool_error(p, "NRRD header has neither attached data nor a data file");
            return -1;
        }
        in->data_path = dup_str(in->path);
        if (in->data_path == NULL) {
            tool_error(p, "out of memory");
            return -1;
        }
        in->data_offset = pos;
    } else {
        in->data_offset = 0;
    }
    /* line skip counts lines of the data file before the data. */
    if (line_skip > 0) {
        FILE *d = attached ? f : fopen(in->data_path, "rb");
        long k = 0;
        int c;
        if (d == NULL) {
            tool_error(in->data_path, "cannot open: %s", strerror(errno));
            return -1;
        }
        while (k < line_skip && (c = getc(d)) != EOF) {
            in->data_offset++;
            if (c == '\n')
                k++;
        }
        if (d != f)
            fclose(d);
        if (k < line_skip) {
            tool_error(in->data_path, "NRRD line skip goes past the end of the file");
            return -1;
        }
    }
    if (byte_skip == -1) {
        if (in->gzip) {
            tool_error(p, "NRRD byte skip -1 needs raw encoding");
            return -1;
        }
        in->data_offset = UINT64_MAX; /* resolved in tool_input_start */
    } else if (in->gzip) {
        in->skip = (uint64_t)byte_skip;
    } else {
        in->data_offset += (uint64_t)byte_skip;
    }
    return 0;
}

int tool_input_probe(tool_input *in, const char *path)
{
    char magic[7];
    FILE *f;
    int rc = 0;

    memset(in, 0, sizeof *in);
    dctvol_geometry_default(&in->geom);
    in->path = path;
    f = fopen(path, "rb");
    if (f == NULL) {
        tool_error(path, "cannot open: %s", strerror(errno));
        return -1;
    }
    if (ends_with(path, ".nrrd") || ends_with(path, ".nhdr") ||
        (fread(magic, 1, 7, f) == 7 && memcmp(magic, "NRRD000", 7) == 0)) {
        in->is_nrrd = 1;
        rewind(f);
        rc = parse_header(in, f);
    } else {
        in->data_path = dup_str(path);
        if (in->data_path == NULL) {
            tool_error(path, "out of memory");
            rc = -1;
        }
    }
    fclose(f);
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
        int fd = open(dp, O_RDONLY);
        if (fd < 0) {
            tool_error(dp, "cannot open: %s", strerror(errno));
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

    in->f = fopen(dp, "rb");
    if (in->f == NULL) {
        tool_error(dp, "cannot open: %s", strerror(errno));
        return -1;
    }
    if (fstat(fileno(in->f), &st) != 0 || !S_ISREG(st.st_mode)) {
        tool_error(dp, "not a regular file");
        return -1;
    }
    if (in->data_offset == UINT64_MAX) /* NRRD byte skip -1: data at the end */
        in->data_offset = (uint64_t)st.st_size >= need ? (uint64_t)st.st_size - need : 0;
    if ((uint64_t)st.st_size < in->data_offset ||
        (uint64_t)st.st_size - in->data_offset < need ||
        (!in->is_nrrd && (uint64_t)st.st_size != need)) {
        uint64_t have = (uint64_t)st.st_size > in->data_offset
                            ? (uint64_t)st.st_size - in->data_offset
                            : 0;
        if (in->is_nrrd)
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
