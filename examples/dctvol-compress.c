/*
 * dctvol-compress - compress a raw, NRRD, NIfTI or MetaImage volume into a
 * .dcv file with dctvol_encode, at a given quantization scale s (eq. 8) or
 * at the largest s that still reaches a target SNR (eq. 19).
 */
#define _POSIX_C_SOURCE 200809L /* sysconf */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dctvol_thread.h"
#include "tool.h"

#define DEFAULT_MAX_VOXELS ((uint64_t)1 << 36)

/* Half the physical memory (at least 256 MiB; 4 GiB when it cannot be told). */
static uint64_t default_max_memory(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    uint64_t half = pages > 0 && page > 0 ? (uint64_t)pages * (uint64_t)page / 2 : (uint64_t)4 << 30;
    return half < ((uint64_t)256 << 20) ? (uint64_t)256 << 20 : half;
}

static void usage(void)
{
    printf("usage: dctvol-compress IN OUT.dcv [--dims XxYxZ --type u8|u16|i16] [--bits N]\n"
           "                       [--spacing x,y,z] [--scale s | --target-snr dB] [--qbits N]\n"
           "                       [--lossless | --max-error E]\n"
           "                       [--profile paper|mse] [--steps paper|flat] [--dead-zone F]\n"
           "                       [--format 1|2] [--threads N] [--quiet] [--space none|LPS|RAS]\n"
           "                       [--origin x,y,z] [--direction a,b,c,d,e,f,g,h,i]\n"
           "                       [--rescale slope,intercept] [--unit NAME] [--any-data-file]\n"
           "                       [--max-voxels N] [--max-memory BYTES]\n"
           "\n"
           "IN is a headerless little-endian raw volume (x fastest; --dims and --type\n"
           "required, and the file must be exactly that long), a NRRD file (.nrrd/.nhdr\n"
           "or starting with NRRD000; raw or gzip encoding, attached or detached data),\n"
           "NIfTI-1 or NIfTI-2 (.nii, .nii.gz, .hdr/.img) or MetaImage (.mha, .mhd).\n"
           "A data file a header names (NRRD data file, MetaImage ElementDataFile) is read\n"
           "only inside the header's folder (no absolute name, no .., no symbolic link\n"
           "out of it) and only if it is a regular file (docs/LIMITS.md).\n"
           "\n"
           "  --bits N          bits used by the data, 1..8 or 1..16 (default: the type);\n"
           "                    e.g. 12 for CT stored in u16\n"
           "  --spacing x,y,z   voxel spacing (default: the NRRD header's, else 1,1,1)\n"
           "  --scale s         quantization scale, %g..%g (default 1): larger is smaller\n"
           "  --target-snr dB   largest s whose SNR (eq. 19) is at least dB (bisection),\n"
           "                    with --profile mse unless a profile is given;\n"
           "                    a target the smallest s misses gives a lossless file\n"
           "  --lossless        add the residual layer (format 1.2): every voxel exact\n"
           "                    (lossy layer: --profile mse at s = 1024 unless told);\n"
           "                    renderers and older readers see the lossy layer, whose\n"
           "                    --scale is 1024 by default here (the smallest file;\n"
           "                    give 1..4 for a lossy layer that renders well: larger\n"
           "                    files, docs/ACCURACY.md \"Lossless and error-bounded\")\n"
           "  --max-error E     the same with every voxel within E (0..65535) of the\n"
           "                    original, guaranteed (E = 0 is --lossless); without\n"
           "                    --scale or --profile it makes two lossy layers, the\n"
           "                    paper's at s = 1024 and flat steps of 4 E, and keeps\n"
           "                    the smaller file (twice the time); --profile mse alone\n"
           "                    uses flat steps of 4 E\n"
           "  --profile P       paper (default): Table I's steps, rounded (the paper's\n"
           "                    coder, Table VII); mse: flat steps and a dead zone of\n"
           "                    0.2, 0.3-1.5 dB more SNR at the same size\n"
           "                    (docs/ACCURACY.md \"Quantization profiles\"); any\n"
           "                    reader decodes both\n"
           "  --steps S         paper (Table I) or flat (one step, Table I's DC step,\n"
           "                    on every frequency)\n"
           "  --dead-zone F     quantize AC coefficients as floor(|f|/step + 0.5 - F),\n"
           "                    F in 0..0.496 (default 0: rounding)\n"
           "  --qbits N         make the steps for N-bit data: s x Table I x 2^(N-12)\n"
           "                    (default: --bits, so s = 1 is the same quality at every\n"
           "                    depth; 12 = Table I's absolute steps, the paper's)\n"
           "  --threads N       code on N threads, 1..%d (default: the online CPUs,\n"
           "                    %u here); the same file for every N\n"
           "  --quiet           print nothing but errors\n"
           "  --any-data-file   let the header name a data file anywhere (still a regular\n"
           "                    file): for headers you wrote yourself\n"
           "  --max-voxels N    refuse a volume of more voxels (default 2^36, 6.9e10)\n"
           "  --max-memory B    refuse to take more than B bytes of workspace (a slab of\n"
           "                    32 slices per thread; K, M, G suffixes; default half the\n"
           "                    physical memory, %llu MiB here)\n"
           "\n",
           DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, TOOL_MAX_THREADS, dctvol_cpu_count(),
           (unsigned long long)(default_max_memory() >> 20));
    fputs("  --format F        1 (default): the paper's overlapping macro-blocks, read\n"
          "                    and rendered by every dctvol release; 2: every voxel\n"
          "                    coded once, 0.7-5.6 dB more SNR at the same size\n"
          "                    (docs/ACCURACY.md \"Format 2\"), read by dctvol 2.3.0 and\n"
          "                    later; dctvol-render draws it from its decoded\n"
          "                    macro-blocks (1.1-3x format 1's time)\n\n",
          stdout);
    fputs("Where the voxels are and what they mean (a geometry block: format 1.1; from a\n"
           "NRRD's space, space directions and space origin when given there; these\n"
           "options override them):\n"
           "  --space S         none, LPS (DICOM patient space) or RAS (NIfTI, 3D Slicer)\n"
           "  --origin x,y,z    centre of voxel (0,0,0) in the space, millimetres\n"
           "  --direction ...   the unit vectors of the x, y and z axes in the space, nine\n"
           "                    numbers (each vector of length 1 within 0.001: normalized)\n"
           "  --rescale m,b     a stored value v means m v + b (e.g. 1,-1024 for HU)\n"
           "  --unit NAME       unit of m v + b, at most 15 printable characters (\"HU\")\n",
          stdout);
}

/* --lossless / --max-error without --scale: the lossy layer's s */
#define BOUND_DEFAULT_SCALE 1024.0

typedef struct job {
    dctvol_enc_params p;
    dctvol_encoder_io io;
    unsigned threads;
    tool_input in;
    tool_progress prog;
    int32_t lo, hi;         /* the data's range, from the slices read */
    const dctvol_geometry *geom; /* NULL: no geometry block (format 1.0) */
    long max_error;         /* the residual layer's E, or -1 for none */
    dctvol_enc_tuning tune; /* --profile, --steps, --dead-zone */
    unsigned major;         /* --format */
} job;

static void *tool_malloc(void *ctx, size_t n)
{
    (void)ctx;
    return malloc(n);
}

static void tool_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

static int read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst);

/* The residual layer onto the lossy file just written to out (a regular
 * file: read back through its temporary name). *added: its bytes. */
static int add_residual(job *j, tool_out *out, uint64_t *added)
{
    dctvol_encoder_io io;
    dctvol_source src;
    FILE *rf;
    int err, fd;
    if (out->tmp == NULL) {
        tool_error(out->path, "--lossless and --max-error need a regular output file");
        return -1;
    }
    if (fflush(out->f) != 0 || (rf = fopen(out->tmp, "rb")) == NULL) {
        tool_error(out->path, "cannot read back the file written: %s", strerror(errno));
        return -1;
    }
    memset(&io, 0, sizeof io);
    io.in_ctx = j;
    io.read_slices = read_slices;
    io.out_ctx = out->f;
    io.write = dctvol_file_write;
    io.progress = tool_progress_cb;
    io.progress_ctx = &j->prog;
    io.alloc.alloc = tool_malloc;
    io.alloc.free = tool_free;
    /* through the descriptor (positional reads): the threaded appender's
     * workers read the file at once */
    fd = fileno(rf);
    err = j->threads > 1 ? dctvol_source_fd(&src, &fd) : dctvol_source_file(&src, rf);
    if (!err)
        err = j->threads > 1 ? dctvol_residual_append_mt(&src, (uint32_t)j->max_error, &io, j->threads, added)
                             : dctvol_residual_append(&src, (uint32_t)j->max_error, &io, added);
    fclose(rf);
    if (err == 0)
        return 0;
    tool_progress_end(&j->prog);
    if (j->in.msg[0] != '\0')
        tool_error(j->in.path, "%s", j->in.msg);
    else
        tool_error_code(err == DCTVOL_E_IO ? out->path : j->in.path, err);
    return -1;
}

/* The input's slices, and the range of their values on the way (the bits
 * the data needs are known after the encoder's first pass). */
static int read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    job *j = (job *)ctx;
    const size_t n = (size_t)j->p.dims[0] * j->p.dims[1] * nz;
    int32_t lo = j->lo, hi = j->hi;
    size_t i;
    int err = tool_input_read_slices(&j->in, z, nz, dst);
    if (err)
        return err;
    if (j->p.type == DCTVOL_U8) {
        const uint8_t *v = (const uint8_t *)dst;
        for (i = 0; i < n; i++) {
            lo = v[i] < lo ? v[i] : lo;
            hi = v[i] > hi ? v[i] : hi;
        }
    } else if (j->p.type == DCTVOL_U16) {
        const uint16_t *v = (const uint16_t *)dst;
        for (i = 0; i < n; i++) {
            lo = v[i] < lo ? v[i] : lo;
            hi = v[i] > hi ? v[i] : hi;
        }
    } else {
        const int16_t *v = (const int16_t *)dst;
        for (i = 0; i < n; i++) {
            lo = v[i] < lo ? v[i] : lo;
            hi = v[i] > hi ? v[i] : hi;
        }
    }
    j->lo = lo;
    j->hi = hi;
    return 0;
}

/* The fewest bits that hold lo..hi in the type (at least 1). */
static unsigned bits_needed(unsigned type, int32_t lo, int32_t hi)
{
    unsigned b = 1;
    if (type == DCTVOL_I16)
        while (b < 16 && (lo < -(1L << (b - 1)) || hi > (1L << (b - 1)) - 1))
            b++;
    else
        while (b < 16 && hi > (1L << b) - 1)
            b++;
    return b;
}

/* One encode at scale s; out NULL measures only. Prints the error. */
static int encode(job *j, double s, FILE *out, const char *out_path, dctvol_enc_stats *st)
{
    int err;
    j->p.scale = s;
    j->io.out_ctx = out;
    j->io.write = out ? dctvol_file_write : NULL;
    err = j->threads > 1 ? dctvol_encode_mt_format(&j->p, &j->tune, j->major, j->geom, &j->io, j->threads, st)
                         : dctvol_encode_format(&j->p, &j->tune, j->major, j->geom, &j->io, st);
    if (err == 0)
        return 0;
    tool_progress_end(&j->prog);
    if (j->in.msg[0] != '\0')
        tool_error(j->in.path, "%s", j->in.msg);
    else if (err == DCTVOL_E_VOXEL)
        tool_error(j->in.path, "%s (is --bits %u right?)", dctvol_strerror(err),
                   j->p.bits ? j->p.bits : tool_type_bits(j->p.type));
    else
        tool_error_code(err == DCTVOL_E_IO && out ? out_path : j->in.path, err);
    return -1;
}

/* Largest s in [SCALE_MIN, SCALE_MAX] with SNR >= target: bisection on log s. */
static int search_scale(job *j, double target, int quiet, double *best)
{
    double lo = log(DCTVOL_SCALE_MIN), hi = log(DCTVOL_SCALE_MAX);
    dctvol_enc_stats st;
    int step, steps = 12;

    j->prog.span = 1.0 / (steps + 3);
    j->prog.base = 0;
    if (encode(j, DCTVOL_SCALE_MIN, NULL, NULL, &st) != 0)
        return -1;
    if (st.snr_db < target) {
        /* past what the lossy layer reaches: lossless, with the default lossy layer */
        tool_progress_end(&j->prog);
        if (!quiet)
            fprintf(stderr, "%s: %s: SNR %.2f dB at the smallest s (%g) is below the target %g "
                            "dB; writing a lossless file (the residual layer on s = %g)\n",
                    tool_name(), j->in.path, st.snr_db, DCTVOL_SCALE_MIN, target, BOUND_DEFAULT_SCALE);
        *best = BOUND_DEFAULT_SCALE;
        j->max_error = 0;
        return 0;
    }
    j->prog.base += j->prog.span;
    if (encode(j, DCTVOL_SCALE_MAX, NULL, NULL, &st) != 0)
        return -1;
    if (st.snr_db >= target) {
        *best = DCTVOL_SCALE_MAX;
        return 0;
    }
    for (step = 0; step < steps; step++) {
        double mid = 0.5 * (lo + hi);
        j->prog.base += j->prog.span;
        if (encode(j, exp(mid), NULL, NULL, &st) != 0)
            return -1;
        if (st.snr_db >= target)
            lo = mid;
        else
            hi = mid;
    }
    *best = exp(lo);
    /* exp(log(x)) may land a hair outside the range at the ends. */
    if (*best < DCTVOL_SCALE_MIN)
        *best = DCTVOL_SCALE_MIN;
    return 0;
}

/* One file: the lossy layer at scale s with j->tune, then the residual layer
 * when j->max_error >= 0. Prints the error; aborts out on failure. */
static int write_file(job *j, tool_out *out, const char *out_path, double s, dctvol_enc_stats *st, uint64_t *added)
{
    j->prog.label = "compressing";
    *added = 0;
    if (encode(j, s, out->f, out_path, st) != 0) {
        tool_out_abort(out);
        return -1;
    }
    if (j->max_error >= 0) {
        j->prog.label = j->max_error ? "residual layer" : "lossless layer";
        j->prog.base = 0;
        j->prog.span = 1;
        if (add_residual(j, out, added) != 0) {
            tool_out_abort(out);
            return -1;
        }
    }
    return 0;
}

/* --max-error E's second candidate lossy layer: flat steps of 4 E voxels
 * (step = 16 s 2^(qbits - 12)), within the scale's range. */
static double bound_mse_scale(const job *j)
{
    const unsigned qb = j->p.qbits ? j->p.qbits : j->p.bits ? j->p.bits : tool_type_bits(j->p.type);
    double s = 4.0 * (double)j->max_error / (16.0 * ldexp(1.0, (int)qb - 12));
    return s < DCTVOL_SCALE_MIN ? DCTVOL_SCALE_MIN : s > DCTVOL_SCALE_MAX ? DCTVOL_SCALE_MAX : s;
}

static void report(const job *j, const char *out_path, double s, const dctvol_enc_stats *st, uint64_t added)
{
    unsigned bytes = tool_type_bytes(j->p.type);
    unsigned bits = j->p.bits ? j->p.bits : tool_type_bits(j->p.type);
    double size = (double)st->file_size + (double)added, vox = (double)st->voxels;

    printf("%s: %llu bytes, %lux%lux%lu %s (%u bits), s = %.6g (steps for %u bits), %lu macro-blocks\n",
           out_path, (unsigned long long)st->file_size + (unsigned long long)added, (unsigned long)j->p.dims[0],
           (unsigned long)j->p.dims[1], (unsigned long)j->p.dims[2], tool_type_name(j->p.type),
           bits, s, j->p.qbits ? j->p.qbits : bits, (unsigned long)st->macroblocks);
    if (j->tune.steps != DCTVOL_STEPS_PAPER || j->tune.dead_zone != 0)
        printf("  quantization: %s steps, dead zone %.3f of a step\n",
               j->tune.steps == DCTVOL_STEPS_FLAT ? "flat" : "Table I", j->tune.dead_zone / 256.0);
    printf("  ratio %.2f vs %u-bit storage, %.2f vs %u bits used; %.4f bits/voxel\n",
           vox * bytes / size, 8 * bytes, vox * bits / 8.0 / size, bits, size * 8.0 / vox);
    if (j->max_error >= 0) {
        const double lossy = (double)st->file_size;
        printf("  lossy layer %llu bytes (%.4f bits/voxel): SNR %.2f dB, max error %lu; residual layer %llu "
               "bytes (%.4f bits/voxel)\n",
               (unsigned long long)st->file_size, lossy * 8.0 / vox, st->snr_db, (unsigned long)st->max_err,
               (unsigned long long)added, (double)added * 8.0 / vox);
        if (j->max_error == 0)
            printf("  lossless: every voxel exact\n");
        else
            printf("  every voxel within %ld of the original (guaranteed by the residual layer)\n", j->max_error);
        return;
    }
    printf("  SNR %.2f dB (eq. 19), PSNR %.2f dB, max error %lu\n", st->snr_db, st->psnr_db,
           (unsigned long)st->max_err);
    if (j->lo <= j->hi) {
        /* PSNR against what the data spans, beside the declared peak 2^bits - 1 */
        const double range = (double)j->hi - (double)j->lo, mse = vox > 0 ? st->err_sq / vox : 0;
        printf("  data %ld..%ld, %u of the %u bits declared needed; PSNR ", (long)j->lo, (long)j->hi,
               bits_needed(j->p.type, j->lo, j->hi), bits);
        if (mse > 0 && range > 0)
            printf("%.2f dB against the data's range (%.0f)\n", 10 * log10(range * range / mse), range);
        else
            printf("inf (exact) against the data's range\n");
    }
}

/* Warn (stderr) when the steps are for the declared bits and the data
 * needs 2 or more fewer: the steps are then 4x or more too coarse. */
static void check_bits(const job *j, int quiet)
{
    const unsigned bits = j->p.bits ? j->p.bits : tool_type_bits(j->p.type);
    unsigned need;
    if (quiet || j->p.qbits || j->lo > j->hi)
        return;
    need = bits_needed(j->p.type, j->lo, j->hi);
    if (bits >= need + 2)
        tool_error(j->in.path,
                   "warning: the data (%ld..%ld) needs %u bits of the %u declared: steps for %u bits are %lux "
                   "those for %u (--bits %u, or --qbits %u for the paper's absolute steps)",
                   (long)j->lo, (long)j->hi, need, bits, bits, 1ul << (bits - need), need, need, need);
}

int main(int argc, char **argv)
{
    static job j;
    const char *in_path, *out_path, *v;
    uint32_t dims[3] = {0, 0, 0};
    unsigned type = 0;
    float spacing[3] = {0, 0, 0};
    long bits = 0, qbits = 0, threads = (long)dctvol_cpu_count();
    double scale = 1.0, target = 0;
    int have_scale = 0, have_target = 0, have_bound = 0, have_tune = 0, auto_bound, quiet = 0, i, k;
    uint64_t added = 0;
    unsigned in_flags = 0;
    uint64_t max_voxels = DEFAULT_MAX_VOXELS, max_memory = default_max_memory();
    /* geometry options: given[] for space, origin, direction, rescale, unit */
    int given[5] = {0, 0, 0, 0, 0};
    dctvol_geometry gopt;
    const dctvol_geometry *geom = NULL;
    size_t ws_size;
    dctvol_enc_stats st;
    tool_out out;

    tool_set_name(argv[0]);
    j.major = DCTVOL_FORMAT_MAJOR;
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs an input and an output file");
    in_path = argv[1];
    out_path = argv[2];
    dctvol_geometry_default(&gopt);
    j.max_error = -1;
    for (i = 3; i < argc; i++) {
        double d[9];
        unsigned n;
        if (tool_opt(argc, argv, &i, "--dims", &v)) {
            if (tool_parse_dims(v, dims) != 0)
                tool_usage_error("--dims", "expected XxYxZ, each 1..%lu, not \"%s\"",
                                 (unsigned long)DCTVOL_MAX_DIM, v);
        } else if (tool_opt(argc, argv, &i, "--type", &v)) {
            if (tool_parse_type(v, &type) != 0)
                tool_usage_error("--type", "expected u8, u16 or i16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--bits", &v)) {
            if (tool_parse_long(v, 1, 16, &bits) != 0)
                tool_usage_error("--bits", "expected 1..16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--qbits", &v)) {
            if (tool_parse_long(v, 1, 16, &qbits) != 0)
                tool_usage_error("--qbits", "expected 1..16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--profile", &v)) {
            have_tune = 1;
            if (strcmp(v, "paper") == 0) {
                j.tune.steps = DCTVOL_STEPS_PAPER;
                j.tune.dead_zone = 0;
            } else if (strcmp(v, "mse") == 0) {
                j.tune.steps = DCTVOL_STEPS_FLAT;
                j.tune.dead_zone = DCTVOL_DEAD_ZONE_MSE;
            } else
                tool_usage_error("--profile", "expected paper or mse, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--format", &v)) {
            long f;
            if (tool_parse_long(v, DCTVOL_FORMAT_MAJOR, DCTVOL_FORMAT_MAJOR_MAX, &f) != 0)
                tool_usage_error("--format", "expected %d or %d, not \"%s\"", DCTVOL_FORMAT_MAJOR,
                                 DCTVOL_FORMAT_MAJOR_MAX, v);
            j.major = (unsigned)f;
        } else if (tool_opt(argc, argv, &i, "--steps", &v)) {
            have_tune = 1;
            if (strcmp(v, "paper") == 0)
                j.tune.steps = DCTVOL_STEPS_PAPER;
            else if (strcmp(v, "flat") == 0)
                j.tune.steps = DCTVOL_STEPS_FLAT;
            else
                tool_usage_error("--steps", "expected paper or flat, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--dead-zone", &v)) {
            have_tune = 1;
            double dz;
            if (tool_parse_double(v, 0, DCTVOL_DEAD_ZONE_MAX / 256.0, &dz) != 0)
                tool_usage_error("--dead-zone", "expected a fraction of a step in 0..%.4f, not \"%s\"",
                                 DCTVOL_DEAD_ZONE_MAX / 256.0, v);
            j.tune.dead_zone = (unsigned)(dz * 256 + 0.5);
        } else if (tool_opt(argc, argv, &i, "--spacing", &v)) {
            if (tool_parse_spacing(v, spacing) != 0)
                tool_usage_error("--spacing", "expected three numbers x,y,z within 1e-12..1e12 and 1e4 of each other, not \"%s\"",
                                 v);
        } else if (tool_opt(argc, argv, &i, "--scale", &v)) {
            if (tool_parse_double(v, DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, &scale) != 0)
                tool_usage_error("--scale", "expected a number in %g..%g, not \"%s\"",
                                 DCTVOL_SCALE_MIN, DCTVOL_SCALE_MAX, v);
            have_scale = 1;
        } else if (tool_opt(argc, argv, &i, "--target-snr", &v)) {
            if (tool_parse_double(v, -1000, 1000, &target) != 0)
                tool_usage_error("--target-snr", "expected a number of dB, not \"%s\"", v);
            have_target = 1;
        } else if (strcmp(argv[i], "--lossless") == 0) {
            if (j.max_error > 0)
                tool_usage_error("--lossless", "cannot be combined with --max-error");
            j.max_error = 0;
            have_bound = 1;
        } else if (tool_opt(argc, argv, &i, "--max-error", &v)) {
            long e;
            char *end;
            errno = 0;
            e = strtol(v, &end, 10);
            if (errno || end == v || *end || e < 0 || e > (long)DCTVOL_MAX_ERROR_MAX)
                tool_usage_error("--max-error", "expected an integer 0..%lu, not \"%s\"",
                                 (unsigned long)DCTVOL_MAX_ERROR_MAX, v);
            if (have_bound && j.max_error != e)
                tool_usage_error("--max-error", "cannot be combined with --lossless");
            j.max_error = e;
            have_bound = 1;
        } else if (tool_opt(argc, argv, &i, "--threads", &v)) {
            if (tool_parse_long(v, 1, TOOL_MAX_THREADS, &threads) != 0)
                tool_usage_error("--threads", "expected 1..%d, not \"%s\"", TOOL_MAX_THREADS, v);
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            quiet = 1;
        } else if (strcmp(argv[i], "--any-data-file") == 0) {
            in_flags |= TOOL_INPUT_ANY_DATA_FILE;
        } else if (tool_opt(argc, argv, &i, "--max-voxels", &v)) {
            if (tool_parse_bytes(v, &max_voxels) != 0 || max_voxels == 0)
                tool_usage_error("--max-voxels", "expected a positive count (K, M, G suffixes), not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--max-memory", &v)) {
            if (tool_parse_bytes(v, &max_memory) != 0 || max_memory == 0)
                tool_usage_error("--max-memory", "expected a byte count (K, M, G suffixes), not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--space", &v)) {
            if (strcmp(v, "none") == 0)
                gopt.space = DCTVOL_SPACE_NONE;
            else if (strcmp(v, "LPS") == 0 || strcmp(v, "lps") == 0)
                gopt.space = DCTVOL_SPACE_LPS;
            else if (strcmp(v, "RAS") == 0 || strcmp(v, "ras") == 0)
                gopt.space = DCTVOL_SPACE_RAS;
            else
                tool_usage_error("--space", "expected none, LPS or RAS, not \"%s\"", v);
            given[0] = 1;
        } else if (tool_opt(argc, argv, &i, "--origin", &v)) {
            if (tool_parse_list(v, 3, 3, -1e12, 1e12, d, &n) != 0)
                tool_usage_error("--origin", "expected three numbers x,y,z within +-1e12, not \"%s\"", v);
            memcpy(gopt.origin, d, sizeof gopt.origin);
            given[1] = 1;
        } else if (tool_opt(argc, argv, &i, "--direction", &v)) {
            int a;
            if (tool_parse_list(v, 9, 9, -2, 2, d, &n) != 0)
                tool_usage_error("--direction", "expected nine numbers (the x, y, z axes' unit vectors), not \"%s\"",
                                 v);
            for (a = 0; a < 3; a++) {
                const double len = sqrt(d[3 * a] * d[3 * a] + d[3 * a + 1] * d[3 * a + 1] + d[3 * a + 2] * d[3 * a + 2]);
                if (!(fabs(len - 1) <= 1e-3))
                    tool_usage_error("--direction", "the %c axis' vector has length %g, not 1", "xyz"[a], len);
                for (k = 0; k < 3; k++)
                    gopt.direction[a][k] = d[3 * a + k] / len;
            }
            given[2] = 1;
        } else if (tool_opt(argc, argv, &i, "--rescale", &v)) {
            if (tool_parse_list(v, 2, 2, -1e30, 1e30, d, &n) != 0 || !(fabs(d[0]) >= 1e-30))
                tool_usage_error("--rescale", "expected slope,intercept with a slope of magnitude 1e-30..1e30, "
                                              "not \"%s\"",
                                 v);
            gopt.slope = d[0];
            gopt.intercept = d[1];
            given[3] = 1;
        } else if (tool_opt(argc, argv, &i, "--unit", &v)) {
            size_t len = strlen(v), c;
            for (c = 0; c < len; c++)
                if ((unsigned char)v[c] < 0x20 || (unsigned char)v[c] > 0x7e)
                    break;
            if (len >= sizeof gopt.unit || c < len)
                tool_usage_error("--unit", "expected at most %u printable ASCII characters, not \"%s\"",
                                 (unsigned)sizeof gopt.unit - 1, v);
            memset(gopt.unit, 0, sizeof gopt.unit);
            memcpy(gopt.unit, v, len);
            given[4] = 1;
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    j.threads = (unsigned)threads;
    if (have_scale && have_target)
        tool_usage_error("--target-snr", "cannot be combined with --scale");
    if (have_bound && have_target)
        tool_usage_error("--target-snr", "cannot be combined with --lossless or --max-error");
    /* lossless / error-bounded: the lossy layer's scale at the knee of the total size
     * (docs/ACCURACY.md, "Lossless and error-bounded files") unless --scale says */
    if (have_bound && !have_scale)
        scale = BOUND_DEFAULT_SCALE;
    /* --max-error E > 0 without --scale or a quantization option: two lossy
     * layers are tried (the paper's steps at s = 1024, and flat steps at 4 E)
     * and the smaller file is kept */
    auto_bound = have_bound && !have_scale && !have_tune && j.max_error > 0;
    /* --lossless alone: the coarse lossy layer with flat steps and the dead zone (0.1-0.9%
     * smaller files than Table I's at the same s, docs/ACCURACY.md), one encode */
    if (have_bound && !have_scale && !have_tune && j.max_error == 0) {
        j.tune.steps = DCTVOL_STEPS_FLAT;
        j.tune.dead_zone = DCTVOL_DEAD_ZONE_MSE;
    }

    if (tool_input_probe(&j.in, in_path, in_flags) != 0)
        return TOOL_EXIT_FAIL;
    if (j.in.format != TOOL_FMT_RAW) {
        if ((dims[0] && memcmp(dims, j.in.dims, sizeof dims) != 0) ||
            (type && type != j.in.type)) {
            tool_error(in_path, "--dims/--type disagree with the file's header (%lux%lux%lu %s)",
                       (unsigned long)j.in.dims[0], (unsigned long)j.in.dims[1],
                       (unsigned long)j.in.dims[2], tool_type_name(j.in.type));
            tool_input_close(&j.in);
            return TOOL_EXIT_FAIL;
        }
    } else {
        if (dims[0] == 0 || type == 0) {
            tool_input_close(&j.in);
            tool_usage_error(in_path, "is none of the formats read (%s): a raw input needs --dims and --type", tool_input_formats);
        }
        memcpy(j.in.dims, dims, sizeof dims);
        j.in.type = type;
    }
    if ((unsigned long)bits > tool_type_bits(j.in.type)) {
        tool_input_close(&j.in);
        tool_usage_error("--bits", "%ld is more than %s holds", bits, tool_type_name(j.in.type));
    }
    if (qbits && qbits + 4 < (bits ? bits : (long)tool_type_bits(j.in.type))) {
        tool_input_close(&j.in);
        tool_usage_error("--qbits", "%ld is more than 4 below the bits used", qbits);
    }
    /* The budget, from the header's claims alone, before any data is read
     * (tool_input_start checks that the data is there: the file's size, or
     * one pass over gzip data) or any workspace taken. */
    {
        const uint64_t nvox = (uint64_t)j.in.dims[0] * j.in.dims[1] * j.in.dims[2];
        dctvol_enc_params q = j.p;
        size_t need;
        if (nvox > max_voxels) {
            tool_error(in_path, "%lux%lux%lu is %llu voxels, more than --max-voxels %llu", (unsigned long)j.in.dims[0],
                       (unsigned long)j.in.dims[1], (unsigned long)j.in.dims[2], (unsigned long long)nvox,
                       (unsigned long long)max_voxels);
            tool_input_close(&j.in);
            return TOOL_EXIT_FAIL;
        }
        memcpy(q.dims, j.in.dims, sizeof q.dims);
        q.type = j.in.type;
        q.bits = (unsigned)bits;
        need = j.threads > 1 ? dctvol_encoder_workspace_size_mt(&q, j.threads) : dctvol_encoder_workspace_size(&q);
        if (need > max_memory) {
            tool_error(in_path, "%lux%lux%lu needs %llu MiB of workspace on %u thread(s), more than --max-memory %llu MiB",
                       (unsigned long)j.in.dims[0], (unsigned long)j.in.dims[1], (unsigned long)j.in.dims[2],
                       (unsigned long long)(need >> 20), j.threads, (unsigned long long)(max_memory >> 20));
            tool_input_close(&j.in);
            return TOOL_EXIT_FAIL;
        }
    }
    if (tool_input_start(&j.in) != 0) {
        tool_input_close(&j.in);
        return TOOL_EXIT_FAIL;
    }
    /* the geometry block: the NRRD's frame, then the options over it */
    if (j.in.has_geom || given[0] || given[1] || given[2] || given[3] || given[4]) {
        dctvol_geometry *g = &j.in.geom;
        if (given[0])
            g->space = gopt.space;
        if (given[1])
            memcpy(g->origin, gopt.origin, sizeof g->origin);
        if (given[2])
            memcpy(g->direction, gopt.direction, sizeof g->direction);
        if (given[3]) {
            g->slope = gopt.slope;
            g->intercept = gopt.intercept;
        }
        if (given[4])
            memcpy(g->unit, gopt.unit, sizeof g->unit);
        if (dctvol_geometry_check(g) != 0) {
            tool_input_close(&j.in);
            tool_usage_error("--direction", "the three axes do not make a frame (determinant below 0.001)");
        }
        geom = g;
    }
    j.geom = geom;

    memcpy(j.p.dims, j.in.dims, sizeof j.p.dims);
    j.p.type = j.in.type;
    j.p.bits = (unsigned)bits;
    j.p.qbits = (unsigned)qbits;
    for (k = 0; k < 3; k++)
        j.p.spacing[k] = spacing[0] > 0 ? spacing[k] : j.in.spacing[k];
    j.p.scale = scale;
    ws_size = j.threads > 1 ? dctvol_encoder_workspace_size_mt(&j.p, j.threads) : dctvol_encoder_workspace_size(&j.p);
    if (ws_size == 0) {
        tool_error(in_path, "%s", dctvol_strerror(DCTVOL_E_DIMS));
        tool_input_close(&j.in);
        return TOOL_EXIT_FAIL;
    }
    j.io.workspace = malloc(ws_size);
    j.io.workspace_size = ws_size;
    if (j.io.workspace == NULL) {
        tool_error(in_path, "out of memory (%llu bytes of workspace)",
                   (unsigned long long)ws_size);
        tool_input_close(&j.in);
        return TOOL_EXIT_FAIL;
    }
    j.io.in_ctx = &j;
    j.io.read_slices = read_slices;
    j.lo = INT32_MAX;
    j.hi = INT32_MIN;
    j.io.progress = tool_progress_cb;
    j.io.progress_ctx = &j.prog;
    tool_progress_init(&j.prog, quiet, have_target ? "searching s" : "compressing");

    /* --target-snr asks for the smallest file at an SNR: the profile made for
     * it (mse: 8-27% smaller at equal SNR on ../shared/data, docs/ACCURACY.md)
     * unless one is given */
    if (have_target && !have_tune) {
        j.tune.steps = DCTVOL_STEPS_FLAT;
        j.tune.dead_zone = DCTVOL_DEAD_ZONE_MSE;
    }
    if (have_target && search_scale(&j, target, quiet, &scale) != 0)
        goto fail_early;
    if (have_bound && !have_scale && have_tune && j.tune.steps == DCTVOL_STEPS_FLAT && j.max_error > 0)
        scale = bound_mse_scale(&j); /* flat steps asked for: at 4 E */
    if (tool_out_open(&out, out_path) != 0)
        goto fail_early;
    if (have_target)
        j.prog.base = 1.0 - j.prog.span;
    if (write_file(&j, &out, out_path, scale, &st, &added) != 0)
        goto fail_early;
    if (auto_bound) {
        /* the second candidate: flat steps at 4 E (docs/ACCURACY.md) */
        tool_out out2;
        dctvol_enc_stats st2;
        uint64_t added2 = 0;
        const dctvol_enc_tuning first = j.tune;
        const double s2 = bound_mse_scale(&j);
        if (tool_out_open(&out2, out_path) != 0) {
            tool_out_abort(&out);
            goto fail_early;
        }
        j.tune.steps = DCTVOL_STEPS_FLAT;
        j.tune.dead_zone = DCTVOL_DEAD_ZONE_MSE;
        if (write_file(&j, &out2, out_path, s2, &st2, &added2) != 0) {
            tool_out_abort(&out);
            goto fail_early;
        }
        if (st2.file_size + added2 < st.file_size + added) {
            tool_out_abort(&out);
            out = out2;
            st = st2;
            added = added2;
            scale = s2;
        } else {
            tool_out_abort(&out2);
            j.tune = first;
        }
    }
    tool_progress_end(&j.prog);
    if (tool_out_commit(&out) != 0)
        goto fail_early;
    free(j.io.workspace);
    tool_input_close(&j.in);
    if (!quiet)
        report(&j, out_path, scale, &st, added);
    check_bits(&j, quiet);
    return tool_stdout_done();

fail_early:
    free(j.io.workspace);
    tool_input_close(&j.in);
    return TOOL_EXIT_FAIL;
}
