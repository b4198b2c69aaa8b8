/*
 * dctvol-slice - one axis-aligned slice of a .dcv volume as an 8-bit grey
 * PNG. Only the macro-blocks that the slice crosses are decoded: the slice
 * index N on the chosen axis belongs to one grid coordinate g (eq. 13,
 * dctvol_global_to_local), and every pixel is taken from the macro-block of
 * that grid layer that owns it.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "tool_http.h"

static void usage(void)
{
    printf("usage: dctvol-slice IN.dcv OUT.png --axis x|y|z --index N [--window W --level L]\n"
           "\n"
           "Writes slice N across the given axis as an 8-bit greyscale PNG, one pixel per\n"
           "voxel (voxel spacing is not applied). Axis z gives an X x Y image, axis y an\n"
           "X x Z image and axis x a Y x Z image; image row 0 is y = 0 (axis z) or z = 0.\n"
           "Values L - W/2 .. L + W/2 map to black .. white; the default window is the\n"
           "file's declared value range [vmin, vmax]. Only the macro-blocks the slice\n"
           "crosses are decoded.\n"
           "IN may be an http:// or https:// URL (docs/REMOTE.md).\n");
}

static int32_t voxel(const void *buf, unsigned type, size_t k)
{
    if (type == DCTVOL_U8)
        return ((const uint8_t *)buf)[k];
    if (type == DCTVOL_U16)
        return ((const uint16_t *)buf)[k];
    return ((const int16_t *)buf)[k];
}

int main(int argc, char **argv)
{
    static dctvol_decoder dec;
    static uint16_t mbuf[DCTVOL_MB_VOXELS];
    const char *in_path, *out_path, *v;
    long axis = -1, index = -1;
    double window = 0, level = 0, lo, scale;
    int have_w = 0, have_l = 0, i, err;
    tool_dcv_input in;
    dctvol_info h;
    dctvol_mb_info m;
    uint32_t g, r, mb, ua, va, wimg, himg, u, w, p[3];
    uint8_t *img = NULL;
    char msg[200];
    tool_out out;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs an input and an output file");
    in_path = argv[1];
    out_path = argv[2];
    for (i = 3; i < argc; i++) {
        if (tool_opt(argc, argv, &i, "--axis", &v)) {
            if (strlen(v) != 1 || strchr("xyz", v[0]) == NULL)
                tool_usage_error("--axis", "expected x, y or z, not \"%s\"", v);
            axis = v[0] - 'x';
        } else if (tool_opt(argc, argv, &i, "--index", &v)) {
            if (tool_parse_long(v, 0, (long)DCTVOL_MAX_DIM - 1, &index) != 0)
                tool_usage_error("--index", "expected a voxel index, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--window", &v)) {
            if (tool_parse_double(v, 1e-9, 1e9, &window) != 0)
                tool_usage_error("--window", "expected a positive width, not \"%s\"", v);
            have_w = 1;
        } else if (tool_opt(argc, argv, &i, "--level", &v)) {
            if (tool_parse_double(v, -1e9, 1e9, &level) != 0)
                tool_usage_error("--level", "expected a number, not \"%s\"", v);
            have_l = 1;
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    if (axis < 0 || index < 0)
        tool_usage_error(NULL, "--axis and --index are required");

    if (tool_dcv_open(&in, in_path) != 0)
        return TOOL_EXIT_FAIL;
    if ((err = dctvol_decoder_open(&dec, &in.src, NULL)) != 0 ||
        (err = dctvol_decoder_info(&dec, &h)) != 0) {
        tool_error_code(in_path, err);
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    if ((uint32_t)index >= h.dims[axis]) {
        tool_error(in_path, "--index %ld is outside 0..%lu of axis %c", index,
                   (unsigned long)h.dims[axis] - 1, (int)('x' + axis));
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    /* Image axes: u across (columns), v down (rows). */
    ua = axis == 0 ? 1 : 0;
    va = axis == 2 ? 1 : 2;
    wimg = h.dims[ua];
    himg = h.dims[va];
    if ((uint64_t)wimg * himg > SIZE_MAX || (img = (uint8_t *)malloc((size_t)wimg * himg)) == NULL) {
        tool_error(in_path, "out of memory for a %lux%lu image", (unsigned long)wimg,
                   (unsigned long)himg);
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    if (!have_w)
        window = (double)h.vmax - h.vmin;
    if (!have_l)
        level = ((double)h.vmax + h.vmin) / 2;
    lo = level - window / 2;
    scale = 255.0 / window;

    dctvol_global_to_local(h.dims[axis], (uint32_t)index, &g, &r);
    (void)r;
    for (p[2] = 0; p[2] < h.mb_count[2]; p[2]++)
        for (p[1] = 0; p[1] < h.mb_count[1]; p[1]++)
            for (p[0] = 0; p[0] < h.mb_count[0]; p[0]++) {
                if (p[axis] != g)
                    continue;
                mb = dctvol_mb_index(&dec, p[0], p[1], p[2]);
                if ((err = dctvol_mb_info_get(&dec, mb, &m)) != 0 ||
                    (err = dctvol_decode_mb(&dec, mb, mbuf, sizeof mbuf)) != 0) {
                    tool_error_decoder(in_path, &dec, err, mb);
                    goto fail;
                }
                if (m.own_hi[ua] >= wimg || m.own_hi[va] >= himg ||
                    m.own_lo[ua] < m.origin[ua] || m.own_lo[va] < m.origin[va] ||
                    m.own_hi[ua] - m.origin[ua] >= DCTVOL_MB ||
                    m.own_hi[va] - m.origin[va] >= DCTVOL_MB ||
                    (uint32_t)index - m.origin[axis] >= DCTVOL_MB) {
                    tool_error(in_path, "macro-block %lu: inconsistent geometry",
                               (unsigned long)mb);
                    goto fail;
                }
                for (w = m.own_lo[va]; w <= m.own_hi[va]; w++)
                    for (u = m.own_lo[ua]; u <= m.own_hi[ua]; u++) {
                        uint32_t l[3];
                        double t;
                        l[axis] = (uint32_t)index - m.origin[axis];
                        l[ua] = u - m.origin[ua];
                        l[va] = w - m.origin[va];
                        t = (voxel(mbuf, h.type, ((size_t)l[2] * DCTVOL_MB + l[1]) * DCTVOL_MB +
                                                     l[0]) -
                             lo) * scale + 0.5;
                        img[(size_t)w * wimg + u] =
                            (uint8_t)(t <= 0 ? 0 : t >= 255 ? 255 : (int)t);
                    }
            }

    if (tool_out_open(&out, out_path) != 0)
        goto fail;
    if (tool_png_write_gray8(out.f, img, wimg, himg, msg, sizeof msg) != 0) {
        tool_error(out_path, "%s", msg);
        tool_out_abort(&out);
        goto fail;
    }
    free(img);
    tool_dcv_close(&in);
    return tool_out_commit(&out) == 0 ? 0 : TOOL_EXIT_FAIL;

fail:
    free(img);
    tool_dcv_close(&in);
    return TOOL_EXIT_FAIL;
}
