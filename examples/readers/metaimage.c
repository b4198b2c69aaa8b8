/*
 * readers/metaimage.c - MetaImage headers (ITK's MetaIO: .mha with the
 * voxels after the header, .mhd with them in a file of their own), the
 * "Key = Value" lines of one 3D scalar image:
 *
 *   ObjectType = Image; NDims = 3; DimSize = X Y Z; ElementType =
 *   MET_UCHAR | MET_USHORT | MET_SHORT; ElementSpacing (or ElementSize);
 *   Offset (or Origin, Position); TransformMatrix (or Rotation,
 *   Orientation: nine numbers, the first three the x axis's direction);
 *   BinaryDataByteOrderMSB / ElementByteOrderMSB; HeaderSize (bytes to skip
 *   in the data file, -1 = the data is at its end); ElementNumberOfChannels
 *   = 1; CompressedData = False; ElementDataFile = LOCAL or a file name
 *   (relative to the header), the last line. Other keys (AnatomicalOrientation,
 *   CenterOfRotation, ...) are informative and ignored.
 *
 * ITK's physical space is LPS: a header with a frame gives the geometry
 * space LPS. Compressed MetaImage data (zlib streams, not gzip) is not read.
 */
#define _POSIX_C_SOURCE 200809L

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

#include "readers.h"

#define LINE_MAX_BYTES 8192
#define HEADER_MAX_BYTES (1u << 20)

static int key_is(const char *key, const char *name)
{
    for (; *key && *name; key++, name++)
        if (tolower((unsigned char)*key) != tolower((unsigned char)*name))
            return 0;
    return *key == '\0' && *name == '\0';
}

/* n numbers separated by blanks, each finite and within +-lim. */
static int numbers(const char *v, unsigned n, double lim, double *out)
{
    unsigned k;
    for (k = 0; k < n; k++) {
        const char *e;
        v = reader_skip_blanks(v);
        if (tool_parse_decimal(v, &e, &out[k]) != 0 || !(fabs(out[k]) <= lim))
            return -1;
        v = e;
    }
    return *reader_skip_blanks(v) == '\0' ? 0 : -1;
}

static int truth(const char *v, int *out)
{
    if (key_is(v, "True") || key_is(v, "1")) {
        *out = 1;
        return 0;
    }
    if (key_is(v, "False") || key_is(v, "0")) {
        *out = 0;
        return 0;
    }
    return -1;
}

int reader_metaimage(tool_input *in, FILE *f)
{
    char line[LINE_MAX_BYTES];
    const char *p = in->path;
    uint64_t pos = 0;
    long header_size = 0;
    int have_ndims = 0, have_size = 0, have_file = 0, local = 0, rc, k, c;
    double d[9];

    while ((rc = reader_read_line(f, line, sizeof line, &pos)) == 0) {
        char *eq = strchr(line, '='), *key = line, *val, *end;
        if (pos > HEADER_MAX_BYTES) {
            tool_error(p, "MetaImage header longer than %u bytes", HEADER_MAX_BYTES);
            return -1;
        }
        if (*reader_skip_blanks(line) == '\0')
            continue;
        if (eq == NULL) {
            tool_error(p, "MetaImage header line without \"=\": \"%.40s\"", line);
            return -1;
        }
        /* key and value without the blanks around them */
        end = eq;
        while (end > key && (end[-1] == ' ' || end[-1] == '\t'))
            end--;
        *end = '\0';
        while (*key == ' ' || *key == '\t')
            key++;
        val = eq + 1;
        while (*val == ' ' || *val == '\t')
            val++;
        end = val + strlen(val);
        while (end > val && (end[-1] == ' ' || end[-1] == '\t'))
            *--end = '\0';

        if (key_is(key, "ObjectType")) {
            if (!key_is(val, "Image")) {
                tool_error(p, "MetaImage ObjectType %s: only Image is read", val);
                return -1;
            }
        } else if (key_is(key, "NDims")) {
            if (strcmp(val, "3") != 0) {
                tool_error(p, "MetaImage NDims %s: only 3D volumes are read", val);
                return -1;
            }
            have_ndims = 1;
        } else if (key_is(key, "DimSize")) {
            if (numbers(val, 3, (double)DCTVOL_MAX_DIM, d) != 0) {
                tool_error(p, "bad MetaImage DimSize \"%s\" (three of 1..%lu)", val, (unsigned long)DCTVOL_MAX_DIM);
                return -1;
            }
            for (k = 0; k < 3; k++) {
                if (d[k] < 1 || d[k] != floor(d[k])) {
                    tool_error(p, "bad MetaImage DimSize \"%s\" (three of 1..%lu)", val,
                               (unsigned long)DCTVOL_MAX_DIM);
                    return -1;
                }
                in->dims[k] = (uint32_t)d[k];
            }
            have_size = 1;
        } else if (key_is(key, "ElementType")) {
            if (strcmp(val, "MET_UCHAR") == 0)
                in->type = DCTVOL_U8;
            else if (strcmp(val, "MET_USHORT") == 0)
                in->type = DCTVOL_U16;
            else if (strcmp(val, "MET_SHORT") == 0)
                in->type = DCTVOL_I16;
            else {
                tool_error(p, "MetaImage ElementType %s not supported (MET_UCHAR, MET_USHORT, MET_SHORT)", val);
                return -1;
            }
        } else if (key_is(key, "ElementSpacing") || key_is(key, "ElementSize")) {
            if (numbers(val, 3, 1e30, d) != 0 || !tool_spacing_ok(d[0]) || !tool_spacing_ok(d[1]) ||
                !tool_spacing_ok(d[2])) {
                tool_error(p, "bad MetaImage %s \"%s\" (three decimal spacings within 1e-12..1e12)", key, val);
                return -1;
            }
            for (k = 0; k < 3; k++)
                in->spacing[k] = (float)d[k];
        } else if (key_is(key, "Offset") || key_is(key, "Origin") || key_is(key, "Position")) {
            if (numbers(val, 3, 1e12, d) != 0) {
                tool_error(p, "bad MetaImage %s \"%s\"", key, val);
                return -1;
            }
            memcpy(in->geom.origin, d, sizeof in->geom.origin);
            in->geom.space = DCTVOL_SPACE_LPS;
            in->has_geom = 1;
        } else if (key_is(key, "TransformMatrix") || key_is(key, "Rotation") || key_is(key, "Orientation")) {
            if (numbers(val, 9, 1e30, d) != 0) {
                tool_error(p, "bad MetaImage %s \"%s\" (nine numbers)", key, val);
                return -1;
            }
            for (k = 0; k < 3; k++) {
                const double len = sqrt(d[3 * k] * d[3 * k] + d[3 * k + 1] * d[3 * k + 1] + d[3 * k + 2] * d[3 * k + 2]);
                if (!(len > 0) || !(fabs(len - 1) <= 1e-3)) {
                    tool_error(p, "MetaImage %s: axis %d's vector has length %g, not 1", key, k, len);
                    return -1;
                }
                for (c = 0; c < 3; c++)
                    in->geom.direction[k][c] = d[3 * k + c] / len;
            }
            in->geom.space = DCTVOL_SPACE_LPS;
            in->has_geom = 1;
        } else if (key_is(key, "BinaryDataByteOrderMSB") || key_is(key, "ElementByteOrderMSB")) {
            if (truth(val, &in->big_endian) != 0) {
                tool_error(p, "bad MetaImage %s \"%s\"", key, val);
                return -1;
            }
        } else if (key_is(key, "CompressedData")) {
            int z;
            if (truth(val, &z) != 0 || z) {
                tool_error(p, "compressed MetaImage data is not read (write it with CompressedData = False)");
                return -1;
            }
        } else if (key_is(key, "ElementNumberOfChannels")) {
            if (strcmp(val, "1") != 0) {
                tool_error(p, "MetaImage ElementNumberOfChannels %s: only scalar volumes are read", val);
                return -1;
            }
        } else if (key_is(key, "BinaryData")) {
            int bin;
            if (truth(val, &bin) != 0 || !bin) {
                tool_error(p, "MetaImage BinaryData %s: only binary data is read", val);
                return -1;
            }
        } else if (key_is(key, "HeaderSize")) {
            if (tool_parse_long(val, -1, 1L << 40, &header_size) != 0) {
                tool_error(p, "bad MetaImage HeaderSize \"%s\"", val);
                return -1;
            }
        } else if (key_is(key, "ElementDataFile")) {
            if (key_is(val, "LOCAL")) {
                local = 1;
                in->data_path = reader_dup_str(p);
            } else if (strncmp(val, "LIST", 4) == 0 || strchr(val, '%') != NULL || val[0] == '\0') {
                tool_error(p, "MetaImage ElementDataFile \"%s\": lists and patterns are not read", val);
                return -1;
            } else if (reader_data_file(in, "MetaImage ElementDataFile", val) != 0) {
                return -1;
            }
            if (in->data_path == NULL) {
                tool_error(p, "out of memory");
                return -1;
            }
            have_file = 1;
            break; /* the last line of the header */
        }
    }
    if (rc == -2) {
        tool_error(p, "MetaImage header line longer than %u bytes", LINE_MAX_BYTES);
        return -1;
    }
    if (!have_ndims || !have_size || in->type == 0 || !have_file) {
        tool_error(p, "MetaImage header lacks %s", !have_ndims  ? "NDims"
                                                  : !have_size  ? "DimSize"
                                                  : in->type == 0 ? "ElementType"
                                                                  : "ElementDataFile");
        return -1;
    }
    if (local) {
        if (header_size == -1) {
            tool_error(p, "MetaImage HeaderSize -1 needs a separate data file");
            return -1;
        }
        in->data_offset = pos + (uint64_t)header_size;
    } else {
        in->data_offset = header_size == -1 ? UINT64_MAX : (uint64_t)header_size; /* -1: at the end */
    }
    return 0;
}
