/*
 * dctvol-info - print what a .dcv file holds: its header, a summary of its
 * macro-block index and one line per macro-block. Reads the header and the
 * index entries only, unless --check asks it to decode every macro-block.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "tool_http.h"

static void usage(void)
{
    printf("usage: dctvol-info IN.dcv [--summary] [--check] [--max-voxels N]\n"
           "\n"
           "Prints the header (dimensions, type, bits, spacing, scale, quantization steps,\n"
           "level shift, format version, section offsets and sizes), a summary of the\n"
           "macro-block index and, unless --summary, one line per macro-block: number,\n"
           "grid position, size, coded bytes (DC + AC), CRCs and value range [vmin,vmax].\n"
           "Nothing is decoded (index entries only) unless --check is given, which checks\n"
           "that the segments follow each other in macro-block order without gaps, decodes\n"
           "every macro-block and fails on the first error, or on the first whose decoded\n"
           "values do not span the [vmin, vmax] of its index entry: what a decoder of one\n"
           "macro-block cannot see (docs/FORMAT.md section 10). IN may be an http:// or\n"
           "https:// URL (docs/REMOTE.md). --max-voxels N refuses a file of more voxels\n"
           "(default 2^36, as every tool).\n");
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

static void print_header(const char *path, const dctvol_info *h)
{
    unsigned c;
    /* 1.1 and later: the geometry block follows the coded data */
    const uint64_t total = h->file_size + (h->format_minor ? (uint64_t)DCTVOL_GEOMETRY_BYTES : 0);
    printf("file       %s: %llu bytes, format %u.%u\n", path, (unsigned long long)total, h->format_major,
           h->format_minor);
    printf("volume     %lu x %lu x %lu voxels, %s, %u bits used, values [%ld, %ld]\n",
           (unsigned long)h->dims[0], (unsigned long)h->dims[1], (unsigned long)h->dims[2],
           tool_type_name(h->type), h->bits, (long)h->vmin, (long)h->vmax);
    printf("spacing    %g, %g, %g\n", h->spacing[0], h->spacing[1], h->spacing[2]);
    printf("scale      s = %g, level shift %ld\n", h->scale, (long)h->level_shift);
    printf("steps      q(c), c = i+j+k = 0..%d:", DCTVOL_QPLANES - 1);
    for (c = 0; c < DCTVOL_QPLANES; c++)
        printf(" %g", (double)h->qstep[c] / DCTVOL_QSTEP_ONE);
    printf("\n");
    printf("sections   header+tables 0 (%llu bytes), index %llu", (unsigned long long)h->index_offset,
           (unsigned long long)h->index_offset);
    if (h->dc_offset >= h->index_offset)
        printf(" (%llu bytes)", (unsigned long long)(h->dc_offset - h->index_offset));
    printf(", DC %llu (%llu bytes), AC %llu (%llu bytes)\n", (unsigned long long)h->dc_offset,
           (unsigned long long)h->dc_size, (unsigned long long)h->ac_offset,
           (unsigned long long)h->ac_size);
}

int main(int argc, char **argv)
{
    static dctvol_decoder dec;
    static uint16_t mbuf[DCTVOL_MB_VOXELS];
    const char *path;
    int summary = 0, check = 0, i, err;
    tool_dcv_input in;
    dctvol_info h;
    dctvol_mb_info m;
    uint32_t mb, *sizes = NULL, full = 0;
    uint64_t dc_min = UINT64_MAX, dc_max = 0, ac_min = UINT64_MAX, ac_max = 0;
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    uint64_t dc_next, ac_next;    /* where the next segments must start (FORMAT.md section 1) */
    uint32_t layout_bad = UINT32_MAX; /* the first macro-block whose segments are elsewhere */
    dctvol_residual res;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 2 || argv[1][0] == '-')
        tool_usage_error(NULL, "needs an input file");
    path = argv[1];
    for (i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--summary") == 0)
            summary = 1;
        else if (strcmp(argv[i], "--check") == 0)
            check = 1;
        else if (tool_limits_opt(argc, argv, &i))
            continue;
        else
            tool_usage_error(argv[i], "unknown option");
    }

    if (tool_dcv_open(&in, path) != 0)
        return TOOL_EXIT_FAIL;
    if ((err = dctvol_decoder_open(&dec, &in.src, &tool_dcv_limits)) != 0 ||
        (err = dctvol_decoder_info(&dec, &h)) != 0) {
        tool_error_code(path, err);
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    print_header(path, &h);
    {
        static const char *const spaces[] = {"none (storage axes)", "LPS", "RAS"};
        dctvol_geometry g;
        if ((err = dctvol_decoder_geometry(&dec, &g)) != 0) {
            tool_error_code(path, err);
            tool_dcv_close(&in);
            return TOOL_EXIT_FAIL;
        }
        if (h.format_minor == 0) {
            printf("geometry   none (format 1.0): storage axes, stored values\n");
        } else {
            printf("geometry   space %s, origin (%.17g, %.17g, %.17g)\n", spaces[g.space], g.origin[0], g.origin[1],
                   g.origin[2]);
            for (i = 0; i < 3; i++)
                printf("%s %c axis (%.17g, %.17g, %.17g)\n", i ? "          " : "directions", "xyz"[i],
                       g.direction[i][0], g.direction[i][1], g.direction[i][2]);
            printf("values     stored v means %.17g v + %.17g%s%s\n", g.slope, g.intercept, g.unit[0] ? " " : "",
                   g.unit);
        }
    }

    memset(&res, 0, sizeof res);
    if (h.format_minor >= 2) {
        if ((err = dctvol_decoder_residual(&dec, &res)) != 0) {
            tool_error_code(path, err);
            tool_dcv_close(&in);
            return TOOL_EXIT_FAIL;
        }
        if (res.max_error == 0)
            printf("residual   lossless (format 1.2): %llu bytes of residual segments at %llu\n",
                   (unsigned long long)res.data_size, (unsigned long long)res.data_offset);
        else
            printf("residual   every voxel within %lu (format 1.2): %llu bytes of residual segments at %llu\n",
                   (unsigned long)res.max_error, (unsigned long long)res.data_size,
                   (unsigned long long)res.data_offset);
    }

    sizes = (uint32_t *)malloc((size_t)h.mb_total * sizeof *sizes);
    if (sizes == NULL) {
        tool_error(path, "out of memory");
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    if (!summary)
        printf("%-8s %-14s %-8s %8s %8s %8s %-10s %-10s %s\n", "mb", "grid", "size", "bytes", "dc",
               "ac", "dc_crc", "ac_crc", "range");
    dc_next = h.dc_offset;
    ac_next = h.ac_offset;
    for (mb = 0; mb < h.mb_total; mb++) {
        if ((err = dctvol_mb_info_get(&dec, mb, &m)) != 0) {
            tool_error_decoder(path, &dec, err, mb);
            goto fail;
        }
        if (layout_bad == UINT32_MAX && (m.dc_offset != dc_next || m.ac_offset != ac_next))
            layout_bad = mb;
        dc_next = m.dc_offset + m.dc_size;
        ac_next = m.ac_offset + m.ac_size;
        sizes[mb] = m.dc_size + m.ac_size;
        dc_min = m.dc_size < dc_min ? m.dc_size : dc_min;
        dc_max = m.dc_size > dc_max ? m.dc_size : dc_max;
        ac_min = m.ac_size < ac_min ? m.ac_size : ac_min;
        ac_max = m.ac_size > ac_max ? m.ac_size : ac_max;
        lo = m.vmin < lo ? m.vmin : lo;
        hi = m.vmax > hi ? m.vmax : hi;
        full += m.blocks == DCTVOL_MB_BLOCKS;
        if (!summary) {
            char grid[40], size[40];
            snprintf(grid, sizeof grid, "(%lu,%lu,%lu)", (unsigned long)m.pos[0],
                     (unsigned long)m.pos[1], (unsigned long)m.pos[2]);
            snprintf(size, sizeof size, "%lux%lux%lu", (unsigned long)m.size[0],
                     (unsigned long)m.size[1], (unsigned long)m.size[2]);
            printf("%-8lu %-14s %-8s %8lu %8lu %8lu 0x%08lx 0x%08lx [%ld,%ld]\n",
                   (unsigned long)mb, grid, size, (unsigned long)sizes[mb],
                   (unsigned long)m.dc_size, (unsigned long)m.ac_size, (unsigned long)m.dc_crc,
                   (unsigned long)m.ac_crc, (long)m.vmin, (long)m.vmax);
        }
    }
    qsort(sizes, h.mb_total, sizeof *sizes, cmp_u32);
    printf("index      %lu x %lu x %lu = %lu macro-blocks (%lu of 32^3), %llu voxels\n",
           (unsigned long)h.mb_count[0], (unsigned long)h.mb_count[1],
           (unsigned long)h.mb_count[2], (unsigned long)h.mb_total, (unsigned long)full,
           (unsigned long long)h.dims[0] * h.dims[1] * h.dims[2]);
    printf("mb bytes   min %lu, median %lu, max %lu (DC %llu..%llu, AC %llu..%llu)\n",
           (unsigned long)sizes[0], (unsigned long)sizes[h.mb_total / 2],
           (unsigned long)sizes[h.mb_total - 1], (unsigned long long)dc_min,
           (unsigned long long)dc_max, (unsigned long long)ac_min, (unsigned long long)ac_max);
    printf("mb ranges  decoded values within [%ld, %ld]\n", (long)lo, (long)hi);

    if (check) {
        /* the one valid layout: segments one after another in macro-block order,
         * ending at their sections' ends; a decoder of one macro-block cannot see it */
        if (layout_bad == UINT32_MAX && (dc_next != h.dc_offset + h.dc_size || ac_next != h.ac_offset + h.ac_size))
            layout_bad = h.mb_total;
        if (layout_bad != UINT32_MAX) {
            if (layout_bad == h.mb_total)
                tool_error(path, "the segments leave a gap at the end of a section (FORMAT.md section 1)");
            else
                tool_error(path, "macro-block %lu: its segments are not right after those of the one before "
                           "(FORMAT.md section 1)", (unsigned long)layout_bad);
            goto fail;
        }
        for (mb = 0; mb < h.mb_total; mb++) {
            dctvol_mb_info e;
            int32_t dlo = INT32_MAX, dhi = INT32_MIN;
            uint32_t x, y, z;
            if ((err = dctvol_mb_info_get(&dec, mb, &e)) != 0 ||
                (err = dctvol_decode_mb(&dec, mb, mbuf, sizeof mbuf)) != 0) {
                tool_error_decoder(path, &dec, err, mb);
                goto fail;
            }
            /* the range of every voxel decoded (the 8^3 blocks whole, past
             * the volume's edge too), which the encoder recorded from the
             * same reconstruction */
            for (z = 0; z < e.size[2]; z++)
                for (y = 0; y < e.size[1]; y++)
                    for (x = 0; x < e.size[0]; x++) {
                        const size_t k = ((size_t)z * DCTVOL_MB + y) * DCTVOL_MB + x;
                        const int32_t v = h.type == DCTVOL_U8    ? ((const uint8_t *)mbuf)[k]
                                          : h.type == DCTVOL_U16 ? ((const uint16_t *)mbuf)[k]
                                                                 : ((const int16_t *)mbuf)[k];
                        if (v < dlo)
                            dlo = v;
                        if (v > dhi)
                            dhi = v;
                    }
            if (res.present && (err = dctvol_decode_mb_exact(&dec, &res, mb, mbuf, sizeof mbuf)) != 0) {
                tool_error_decoder(path, &dec, err, mb);
                goto fail;
            }
            if (dlo != e.vmin || dhi != e.vmax) {
                tool_error(path, "macro-block %lu: its index entry says values [%ld, %ld], it decodes to [%ld, %ld]",
                           (unsigned long)mb, (long)e.vmin, (long)e.vmax, (long)dlo, (long)dhi);
                goto fail;
            }
        }
        printf("check      segments in order without gaps; all %lu macro-blocks decode, to the value ranges "
               "their index entries state\n",
               (unsigned long)h.mb_total);
    }
    free(sizes);
    tool_dcv_close(&in);
    return tool_stdout_done();

fail:
    free(sizes);
    tool_dcv_close(&in);
    return TOOL_EXIT_FAIL;
}
