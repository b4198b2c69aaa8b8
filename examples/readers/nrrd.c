/*
 * readers/nrrd.c - the NRRD header (http://teem.sourceforge.net/nrrd/format.html)
 * of the subset that holds one scalar volume:
 *
 *   NRRD0001..NRRD0005 magic, "field: value" lines, "#" comments,
 *   "key:=value" pairs (ignored), a blank line before attached data;
 *   dimension: 3; sizes: X Y Z; type: uchar/unsigned char/uint8/uint8_t,
 *   ushort/unsigned short [int]/uint16/uint16_t, short/short int/
 *   signed short [int]/int16/int16_t; endian: little|big; encoding: raw or
 *   gzip|gz; spacings: or space directions: (voxel spacing and, with
 *   space: and space origin:, the frame in patient space: LPS and RAS kept,
 *   LAS turned into RAS); data file: (detached data, relative to the
 *   header's directory); line skip:, byte skip: (-1 = data at the end of
 *   the file, raw only).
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

#include "readers.h"

#define LINE_MAX_BYTES 8192
#define HEADER_MAX_BYTES (1u << 20)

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
        unsigned long n;
        v = reader_skip_blanks(v);
        if (tool_parse_digits(&v, DCTVOL_MAX_DIM, &n) != 0 || n == 0)
            return -1;
        dims[k] = (uint32_t)n;
    }
    return *reader_skip_blanks(v) == '\0' ? 0 : -1;
}

/* "spacings: a b c" (nan for an unknown one; the sign is dropped): each
 * a spacing tool_spacing_ok takes. */
static int parse_spacings(const char *v, float sp[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        const char *e;
        double d;
        v = reader_skip_blanks(v);
        if (strncmp(v, "nan", 3) == 0 || strncmp(v, "NaN", 3) == 0) {
            sp[k] = 0;
            v += 3;
            continue;
        }
        if (tool_parse_decimal(v, &e, &d) != 0 || !tool_spacing_ok(fabs(d)))
            return -1;
        sp[k] = (float)fabs(d);
        v = e;
    }
    return *reader_skip_blanks(v) == '\0' ? 0 : -1;
}

/* "(a,b,c)": three finite numbers of magnitude below 1e30; the text after it. */
static const char *parse_vector(const char *v, double out[3])
{
    int c;
    v = reader_skip_blanks(v);
    if (*v++ != '(')
        return NULL;
    for (c = 0; c < 3; c++) {
        const char *e;
        double d;
        if (tool_parse_decimal(v, &e, &d) != 0 || !(fabs(d) < 1e30))
            return NULL;
        out[c] = d;
        v = reader_skip_blanks(e);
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
        v = reader_skip_blanks(v);
        if (strncmp(v, "none", 4) == 0)
            return -1;
        if ((v = parse_vector(v, d)) == NULL)
            return -1;
        len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!tool_spacing_ok(len)) /* also a zero vector */
            return -1;
        sp[k] = (float)len;
        for (c = 0; c < 3; c++)
            dir[k][c] = d[c] / len;
    }
    return *reader_skip_blanks(v) == '\0' ? 0 : -1;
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

int reader_nrrd(tool_input *in, FILE *f)
{
    char line[LINE_MAX_BYTES];
    uint64_t pos = 0;
    int have_dim = 0, have_sizes = 0, have_enc = 0, attached = 0, rc, flip_x = 0;
    long line_skip = 0, byte_skip = 0;
    const char *p = in->path;

    dctvol_geometry_default(&in->geom);

    rc = reader_read_line(f, line, sizeof line, &pos);
    if (rc != 0 || strncmp(line, "NRRD000", 7) != 0 || line[7] < '1' || line[7] > '5' ||
        line[8] != '\0') {
        tool_error(p, "not a NRRD file (no NRRD0001..NRRD0005 magic line)");
        return -1;
    }
    for (;;) {
        char *val;
        rc = reader_read_line(f, line, sizeof line, &pos);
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
                tool_error(p, "bad NRRD spacings \"%s\" (each a decimal number or nan; a spacing within 1e-12..1e12)",
                           val);
                return -1;
            }
        } else if (strcmp(line, "space directions") == 0) {
            if (parse_directions(val, in->spacing, in->geom.direction) != 0) {
                tool_error(p, "bad NRRD space directions \"%s\" (three decimal vectors, each of length within 1e-12..1e12)",
                           val);
                return -1;
            }
            in->has_geom = 1;
        } else if (strcmp(line, "space origin") == 0) {
            const char *e = parse_vector(val, in->geom.origin);
            if (e == NULL || *reader_skip_blanks(e) != '\0') {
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
            if (reader_data_file(in, "NRRD data file", val) != 0)
                return -1;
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
        in->data_path = reader_dup_str(in->path);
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
        int fd = attached ? -1 : reader_open_data(in); /* a regular file: getc ends */
        FILE *d = attached ? f : fd >= 0 ? fdopen(fd, "rb") : NULL;
        long k = 0;
        int c;
        if (d == NULL) {
            if (fd >= 0) {
                tool_error(in->data_path, "cannot open: %s", strerror(errno));
                close(fd);
            }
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

