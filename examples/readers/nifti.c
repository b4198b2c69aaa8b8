/*
 * readers/nifti.c - NIfTI-1 and NIfTI-2 headers (https://nifti.nimh.nih.gov/nifti-1,
 * the nifti1.h and nifti2.h field tables): single files (.nii, magic "n+1"
 * / "n+2"), gzip-compressed single files (.nii.gz: the header is read
 * through zlib, the data follows it in the same stream), and header/image
 * pairs (.hdr + .img, magic "ni1" / "ni2"); either byte order (told by
 * sizeof_hdr).
 *
 * Voxels: datatype 2 (uint8), 512 (uint16) and 4 (int16) of a 3D volume
 * (dim[0] = 3, or more with every further dimension 1). Geometry: the
 * sform when sform_code > 0, else the qform (quaternion, qfac in pixdim[0])
 * when qform_code > 0, in NIfTI's RAS+ world, millimetres (xyzt_units
 * metres and micrometres converted); spacing = the lengths of the affine's
 * columns. scl_slope / scl_inter as the rescale when the slope is finite and
 * not 0 (the NIfTI rule). The value's unit is not in the header: --unit.
 *
 * Our own small reader rather than Debian's libnifti: only a fixed-layout
 * header is parsed (no allocation sized by the file), the voxels are
 * streamed through the same path as every other format, and the tools keep
 * to zlib and libpng.
 */
#define _POSIX_C_SOURCE 200809L

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "tool.h"

#include "readers.h"

typedef struct hdr {
    const unsigned char *b;
    int swap; /* the file's byte order is not little-endian */
} hdr;

static uint64_t rd(const hdr *h, size_t off, unsigned n)
{
    uint64_t v = 0;
    unsigned k;
    for (k = 0; k < n; k++)
        v |= (uint64_t)h->b[off + (h->swap ? n - 1 - k : k)] << (8 * k);
    return v;
}

static int64_t i16(const hdr *h, size_t off)
{
    return (int16_t)(uint16_t)rd(h, off, 2);
}

static int64_t i32(const hdr *h, size_t off)
{
    return (int32_t)(uint32_t)rd(h, off, 4);
}

static int64_t i64(const hdr *h, size_t off)
{
    return (int64_t)rd(h, off, 8);
}

static double f32(const hdr *h, size_t off)
{
    uint32_t u = (uint32_t)rd(h, off, 4);
    float f;
    memcpy(&f, &u, 4);
    return (double)f;
}

static double f64(const hdr *h, size_t off)
{
    uint64_t u = rd(h, off, 8);
    double d;
    memcpy(&d, &u, 8);
    return d;
}

/* The fields used, from either version. */
typedef struct fields {
    int64_t dim[8];
    int datatype, bitpix;
    double pixdim[8];
    double vox_offset;
    double slope, inter;
    int units;
    int qform, sform;
    double qb, qc, qd, qx, qy, qz;
    double srow[3][4];
} fields;

static void read_v1(const hdr *h, fields *f)
{
    unsigned k;
    for (k = 0; k < 8; k++) {
        f->dim[k] = i16(h, 40 + 2 * k);
        f->pixdim[k] = f32(h, 76 + 4 * k);
    }
    f->datatype = (int)i16(h, 70);
    f->bitpix = (int)i16(h, 72);
    f->vox_offset = f32(h, 108);
    f->slope = f32(h, 112);
    f->inter = f32(h, 116);
    f->units = h->b[123];
    f->qform = (int)i16(h, 252);
    f->sform = (int)i16(h, 254);
    f->qb = f32(h, 256);
    f->qc = f32(h, 260);
    f->qd = f32(h, 264);
    f->qx = f32(h, 268);
    f->qy = f32(h, 272);
    f->qz = f32(h, 276);
    for (k = 0; k < 12; k++)
        f->srow[k / 4][k % 4] = f32(h, 280 + 4 * k);
}

static void read_v2(const hdr *h, fields *f)
{
    unsigned k;
    for (k = 0; k < 8; k++) {
        f->dim[k] = i64(h, 16 + 8 * k);
        f->pixdim[k] = f64(h, 104 + 8 * k);
    }
    f->datatype = (int)i16(h, 12);
    f->bitpix = (int)i16(h, 14);
    f->vox_offset = (double)i64(h, 168);
    f->slope = f64(h, 176);
    f->inter = f64(h, 184);
    f->units = (int)(i32(h, 500) & 0xff);
    f->qform = (int)i32(h, 344);
    f->sform = (int)i32(h, 348);
    f->qb = f64(h, 352);
    f->qc = f64(h, 360);
    f->qd = f64(h, 368);
    f->qx = f64(h, 376);
    f->qy = f64(h, 384);
    f->qz = f64(h, 392);
    for (k = 0; k < 12; k++)
        f->srow[k / 4][k % 4] = f64(h, 400 + 8 * k);
}

/* The first n bytes of the file, through zlib when it is gzip. */
static int read_start(const tool_input *in, FILE *f, int gz, unsigned char *b, size_t cap, size_t *n)
{
    if (!gz) {
        *n = fread(b, 1, cap, f);
        return 0;
    }
    {
        int fd = open(in->path, O_RDONLY), got;
        gzFile z = fd < 0 ? NULL : gzdopen(fd, "rb");
        if (z == NULL) {
            if (fd >= 0)
                close(fd);
            tool_error(in->path, "cannot start gzip decoding");
            return -1;
        }
        got = gzread(z, b, (unsigned)cap);
        gzclose(z);
        if (got < 0) {
            tool_error(in->path, "gzip data: read error");
            return -1;
        }
        *n = (size_t)got;
    }
    return 0;
}


int reader_nifti(tool_input *in, FILE *f)
{
    unsigned char b[544];
    const char *p = in->path;
    size_t n = 0, hsize;
    hdr h;
    fields fl;
    int version, gz, pair, k, c;
    double unit_mm = 1.0, col[3][3], len[3];

    memset(&fl, 0, sizeof fl);
    {
        unsigned char m[2] = {0, 0};
        gz = fread(m, 1, 2, f) == 2 && m[0] == 0x1f && m[1] == 0x8b;
        rewind(f);
    }
    if (read_start(in, f, gz, b, sizeof b, &n) != 0)
        return -1;
    if (n < 348) {
        tool_error(p, "NIfTI header cut short (%lu bytes, at least 348 needed)", (unsigned long)n);
        return -1;
    }
    h.b = b;
    h.swap = 0;
    hsize = (size_t)rd(&h, 0, 4);
    if (hsize != 348 && hsize != 540) {
        h.swap = 1;
        hsize = (size_t)rd(&h, 0, 4);
    }
    if (hsize == 348 && (memcmp(b + 344, "n+1", 4) == 0 || memcmp(b + 344, "ni1", 4) == 0)) {
        version = 1;
        pair = b[345] == 'i';
    } else if (hsize == 540 && n >= 540 && (memcmp(b + 4, "n+2\0\r\n\032\n", 8) == 0 ||
                                             memcmp(b + 4, "ni2\0\r\n\032\n", 8) == 0)) {
        version = 2;
        pair = b[5] == 'i';
    } else {
        tool_error(p, "not a NIfTI-1 or NIfTI-2 file (sizeof_hdr %lu, or no \"n+1\"/\"n+2\" magic)",
                   (unsigned long)hsize);
        return -1;
    }
    in->big_endian = h.swap; /* the file is big-endian when its header had to be swapped */
    if (version == 1)
        read_v1(&h, &fl);
    else
        read_v2(&h, &fl);

    /* a 3D volume: dim[0] >= 3 and every dimension past the third 1 */
    if (fl.dim[0] < 3 || fl.dim[0] > 7) {
        tool_error(p, "NIfTI dim[0] = %lld: a 3D volume is needed", (long long)fl.dim[0]);
        return -1;
    }
    for (k = 4; k <= fl.dim[0]; k++)
        if (fl.dim[k] != 1) {
            tool_error(p, "NIfTI dimension %d is %lld: only 3D volumes (further dimensions 1) are read", k,
                       (long long)fl.dim[k]);
            return -1;
        }
    for (k = 0; k < 3; k++) {
        if (fl.dim[k + 1] < 1 || fl.dim[k + 1] > (int64_t)DCTVOL_MAX_DIM) {
            tool_error(p, "NIfTI dim[%d] = %lld out of 1..%lu", k + 1, (long long)fl.dim[k + 1],
                       (unsigned long)DCTVOL_MAX_DIM);
            return -1;
        }
        in->dims[k] = (uint32_t)fl.dim[k + 1];
    }
    if (fl.datatype == 2 && fl.bitpix == 8)
        in->type = DCTVOL_U8;
    else if (fl.datatype == 512 && fl.bitpix == 16)
        in->type = DCTVOL_U16;
    else if (fl.datatype == 4 && fl.bitpix == 16)
        in->type = DCTVOL_I16;
    else {
        tool_error(p, "NIfTI datatype %d (bitpix %d) not supported (2 uint8, 512 uint16, 4 int16)", fl.datatype,
                   fl.bitpix);
        return -1;
    }
    switch (fl.units & 7) {
    case 1: /* metres */
        unit_mm = 1000.0;
        break;
    case 3: /* micrometres */
        unit_mm = 0.001;
        break;
    default: /* millimetres, or not given */
        unit_mm = 1.0;
        break;
    }
    for (k = 0; k < 3; k++) {
        double s = fabs(fl.pixdim[k + 1]) * unit_mm;
        if (!tool_spacing_ok(s)) {
            tool_error(p, "NIfTI pixdim[%d] = %g: not a voxel spacing (1e-12..1e12 mm)", k + 1, fl.pixdim[k + 1]);
            return -1;
        }
        in->spacing[k] = (float)s;
    }

    /* the frame: sform, else qform (columns = the axes' vectors, times spacing) */
    if (fl.sform > 0) {
        for (k = 0; k < 3; k++) {
            for (c = 0; c < 3; c++)
                col[k][c] = fl.srow[c][k] * unit_mm;
            in->geom.origin[k] = fl.srow[k][3] * unit_mm;
        }
    } else if (fl.qform > 0) {
        const double bq = fl.qb, cq = fl.qc, dq = fl.qd, s2 = bq * bq + cq * cq + dq * dq;
        const double aq = s2 < 1 ? sqrt(1 - s2) : 0;
        const double qfac = fl.pixdim[0] < 0 ? -1.0 : 1.0;
        const double r[3][3] = {{aq * aq + bq * bq - cq * cq - dq * dq, 2 * (bq * cq - aq * dq), 2 * (bq * dq + aq * cq)},
                                {2 * (bq * cq + aq * dq), aq * aq + cq * cq - bq * bq - dq * dq, 2 * (cq * dq - aq * bq)},
                                {2 * (bq * dq - aq * cq), 2 * (cq * dq + aq * bq), aq * aq + dq * dq - cq * cq - bq * bq}};
        if (!(s2 <= 1 + 1e-6)) {
            tool_error(p, "NIfTI quaternion (%g, %g, %g) longer than 1", bq, cq, dq);
            return -1;
        }
        for (k = 0; k < 3; k++)
            for (c = 0; c < 3; c++)
                col[k][c] = r[c][k] * in->spacing[k] * (k == 2 ? qfac : 1.0);
        in->geom.origin[0] = fl.qx * unit_mm;
        in->geom.origin[1] = fl.qy * unit_mm;
        in->geom.origin[2] = fl.qz * unit_mm;
    }
    if (fl.sform > 0 || fl.qform > 0) {
        for (k = 0; k < 3; k++) {
            len[k] = sqrt(col[k][0] * col[k][0] + col[k][1] * col[k][1] + col[k][2] * col[k][2]);
            if (!tool_spacing_ok(len[k])) {
                tool_error(p, "NIfTI %s: axis %d has length %g, not a voxel spacing (1e-12..1e12 mm)",
                           fl.sform > 0 ? "sform" : "qform", k, len[k]);
                return -1;
            }
            for (c = 0; c < 3; c++)
                in->geom.direction[k][c] = col[k][c] / len[k];
            in->spacing[k] = (float)len[k];
        }
        in->geom.space = DCTVOL_SPACE_RAS;
        in->has_geom = 1;
    }
    if (fl.slope == fl.slope && fl.slope != 0 && fabs(fl.slope) < 1e30 &&
        !(fl.slope == 1 && (fl.inter == 0 || fl.inter != fl.inter))) {
        if (!(fl.inter == fl.inter) || !(fabs(fl.inter) <= 1e30)) {
            tool_error(p, "NIfTI scl_inter = %g", fl.inter);
            return -1;
        }
        in->geom.slope = fl.slope;
        in->geom.intercept = fl.inter;
        in->has_geom = 1;
    }

    /* the voxels */
    if (!(fl.vox_offset >= 0 && fl.vox_offset <= 1e12) || fl.vox_offset != floor(fl.vox_offset) ||
        (!pair && fl.vox_offset < (double)hsize)) {
        tool_error(p, "NIfTI vox_offset %g: not a whole number of bytes past the header", fl.vox_offset);
        return -1;
    }
    if (pair) {
        /* .hdr + .img: the image file beside the header */
        size_t len_p = strlen(p);
        if (gz || !reader_ends_with(p, ".hdr")) {
            tool_error(p, "a NIfTI header of a pair (magic \"ni1\"/\"ni2\") must be an uncompressed .hdr");
            return -1;
        }
        in->data_path = (char *)malloc(len_p + 1);
        if (in->data_path == NULL) {
            tool_error(p, "out of memory");
            return -1;
        }
        memcpy(in->data_path, p, len_p + 1);
        memcpy(in->data_path + len_p - 3, p[len_p - 3] == 'H' ? "IMG" : "img", 3);
        in->data_offset = (uint64_t)fl.vox_offset;
    } else {
        in->data_path = reader_dup_str(p);
        if (in->data_path == NULL) {
            tool_error(p, "out of memory");
            return -1;
        }
        if (gz) {
            in->gzip = 1;
            in->skip = (uint64_t)fl.vox_offset;
        } else {
            in->data_offset = (uint64_t)fl.vox_offset;
        }
    }
    return 0;
}
