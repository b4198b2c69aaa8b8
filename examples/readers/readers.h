/*
 * readers/readers.h - one interface for the volume formats dctvol-compress
 * reads: headerless raw data, NRRD (nrrd.c), NIfTI-1 and NIfTI-2 (nifti.c),
 * MetaImage (metaimage.c). A format's reader parses its header into a
 * tool_input; readers/input.c chooses the reader, opens the voxels (raw or
 * gzip, either byte order) and delivers them slice by slice. A new format is
 * a new reader function and a line in input.c's table.
 *
 * Everything a header says is checked before use; nothing is allocated in
 * proportion to it but the data file's name.
 */
#ifndef DCTVOL_READERS_H
#define DCTVOL_READERS_H

#include <stdint.h>
#include <stdio.h>

#include "dctvol.h"
#include "dctvol_stdio.h"

enum tool_format { TOOL_FMT_RAW = 0, TOOL_FMT_NRRD, TOOL_FMT_NIFTI, TOOL_FMT_METAIMAGE };

typedef struct tool_input {
    const char *path;     /* as given */
    enum tool_format format;
    uint32_t dims[3];     /* from the header, or set by the caller for raw */
    unsigned type;        /* idem; 0 = unknown */
    float spacing[3];     /* from the header; 0 = not given */
    int has_geom;         /* the header gave a frame, a space or a rescale */
    dctvol_geometry geom; /* from it (directions normalized; the rest the default) */
    /* data */
    char *data_path;      /* file holding the voxels (malloc'd) */
    int data_named;       /* data_path is a name the header gave (reader_data_file) */
    int any_data_file;    /* TOOL_INPUT_ANY_DATA_FILE */
    uint64_t data_offset; /* where the voxels (or the gzip stream) start */
    uint64_t skip;        /* bytes to skip after decompression (gzip) */
    int gzip;
    int big_endian;       /* the data's byte order */
    FILE *f;
    dctvol_raw_file raw;
    struct gzFile_s *gz;
    uint32_t next_z;      /* gzip: next slice the stream will deliver */
    char msg[160];        /* detail of the last error of tool_input_read_slices */
} tool_input;

/*
 * Look at path and parse its header: NRRD (.nrrd, .nhdr, or "NRRD000..."),
 * NIfTI (.nii, .nii.gz, .hdr, or the magic at byte 344 / 4), MetaImage
 * (.mha, .mhd); anything else is headerless raw data at offset 0 (dims and
 * type must then be set by the caller before tool_input_start). Prints the
 * error and returns -1 on failure.
 */
#define TOOL_INPUT_ANY_DATA_FILE 1u /* flags: a header may name any data file (--any-data-file) */
int tool_input_probe(tool_input *in, const char *path, unsigned flags);
/*
 * Open the data with in->dims and in->type; checks that the data is long
 * enough for the volume (headerless raw: exactly as long). Prints the error
 * and returns -1 on failure.
 */
int tool_input_start(tool_input *in);
/* dctvol_slices_fn over a started tool_input (any z order; the gzip stream
 * restarts when z goes back). On failure in->msg says why. */
int tool_input_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);
void tool_input_close(tool_input *in);
/* The formats read, for messages: "raw (with --dims and --type), NRRD, ..." */
extern const char tool_input_formats[];

/* ---- for the readers ---------------------------------------------------------- */

/* Each parses its header from f (positioned at the start of path) into in;
 * prints the error and returns -1 on failure. */
int reader_nrrd(tool_input *in, FILE *f);
int reader_nifti(tool_input *in, FILE *f);
int reader_metaimage(tool_input *in, FILE *f);

int reader_ends_with(const char *s, const char *suffix); /* case-insensitive */
const char *reader_skip_blanks(const char *s);
/* One header line without its newline (and CR); -1 at end of file, -2 too long. */
int reader_read_line(FILE *f, char *buf, size_t size, uint64_t *consumed);
/* name relative to the directory of header_path (malloc'd), or NULL. */
char *reader_join_dir(const char *header_path, const char *name);
/*
 * The data file a header names, the policy for paths from input files
 * (docs/LIMITS.md): relative to the header's folder, no absolute name and no
 * ".." component, and (checked when opened) resolving inside that folder,
 * unless in->any_data_file. Sets in->data_path; prints the error (naming
 * the header field) and returns -1 on failure.
 */
int reader_data_file(tool_input *in, const char *field, const char *name);
/*
 * Open in->data_path for reading: a regular file only (a device, FIFO or
 * socket is refused without blocking or reading), and for a name from the
 * header inside the header's folder. The file descriptor, or -1 (error
 * printed).
 */
int reader_open_data(tool_input *in);
char *reader_dup_str(const char *s);

#endif /* DCTVOL_READERS_H */
