/*
 * dctvol-slice - one axis-aligned slice of a .dcv volume as an 8-bit grey
 * PNG. Only the macro-blocks that the slice crosses are decoded: the slice
 * index N on the chosen axis belongs to one grid coordinate g (eq. 13,
 * dctvol_part_owner), and every pixel is taken from the macro-block of
 * that grid layer that owns it.
 *
 * Orientation (docs/GEOMETRY.md): --axis x|y|z shows the slice as the
 * renderer's camera looking along +axis sees it (z: x right, y down; y: x
 * right, z up; x: -y right, z up); --axis axial|coronal|sagittal, for a
 * file with a patient space whose storage axes follow the patient's, as
 * radiology shows them (axial from the feet, coronal from the front: the
 * patient's left on the right; sagittal from the left: anterior on the
 * left; superior up). Pixels are made square by the spacing (linear
 * interpolation along the coarser axis) unless --native-pixels.
 *
 * --reduce N (2, 4, 8): the slice of the volume at level log2 N
 * (dctvol_decode_mb_level) through the cell that holds voxel N of the axis:
 * a preview N times smaller on each side, decoded from the low-frequency
 * coefficients (N = 8: the DC section alone).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "tool_http.h"

static void usage(void)
{
    printf("usage: dctvol-slice IN.dcv OUT.png --axis x|y|z|axial|coronal|sagittal --index N\n"
           "                    [--window W --level L | --declared-window] [--native-pixels]\n"
           "                    [--reduce N]\n"
           "\n"
           "Writes slice N across the given axis as an 8-bit greyscale PNG. Axes x, y, z\n"
           "are storage axes, shown as the renderer looking along +axis sees them: z gives\n"
           "x right and y down, y gives x right and z up, x gives -y right and z up.\n"
           "axial, coronal and sagittal need a file with a patient space (LPS or RAS)\n"
           "whose storage axes follow the patient's; N is then the index along the storage\n"
           "axis across the plane. They are shown as radiology shows them: axial from the\n"
           "feet (anterior up) and coronal from the front (superior up), the patient's\n"
           "left on the right; sagittal from the left (anterior on the left, superior up).\n"
           "Pixels are square: the coarser axis is interpolated to the finer spacing\n"
           "(--native-pixels: one pixel per voxel).\n"
           "Values L - W/2 .. L + W/2 map to black .. white. The default window runs from\n"
           "the slice's 0.5th to its 99.5th percentile (nearest rank over its voxels);\n"
           "--window or --level alone replaces that one; --declared-window takes the\n"
           "file's declared value range [vmin, vmax] instead. Only the macro-blocks the\n"
           "slice crosses are decoded.\n"
           "--reduce N (2, 4 or 8): the slice at 1/N of the resolution through the cell\n"
           "holding voxel N of the axis, from the DCT's low frequencies (8: the DC section\n"
           "alone); an image N times smaller on each side, for previews and thumbnails.\n"
           "IN may be an http:// or https:// URL (docs/REMOTE.md). --max-voxels N refuses\n"
           "a file of more voxels (default 2^36).\n");
}

/* The default window: the slice's nearest-rank percentiles P_LO and P_HI
 * (tool_hist_percentile over its values). */
#define P_LO 0.5
#define P_HI 99.5
static int slice_percentiles(const int32_t *val, size_t n, int32_t vmin, int32_t vmax, double *plo, double *phi)
{
    const size_t bins = (size_t)((int64_t)vmax - vmin + 1);
    uint32_t *hist = tool_value_hist(val, n, vmin, vmax);
    if (hist == NULL)
        return -1;
    *plo = (double)vmin + (double)tool_hist_percentile(hist, bins, 0, P_LO);
    *phi = (double)vmin + (double)tool_hist_percentile(hist, bins, 0, P_HI);
    free(hist);
    return 0;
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
    int have_w = 0, have_l = 0, i, err, plane = 0, native = 0, declared = 0;
    int col_axis, row_axis, col_flip, row_flip;
    tool_dcv_input in;
    dctvol_info h;
    dctvol_mb_info m;
    uint32_t g, r, mb, ua, va, wimg, himg, u, w, p[3], sd[3];
    unsigned lod = 0; /* --reduce: the level */
    uint8_t *img = NULL;
    int32_t *val = NULL; /* the slice's values, storage order (ua across, va down) */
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
        if (tool_limits_opt(argc, argv, &i) || tool_reduce_opt(argc, argv, &i, &lod)) {
            continue;
        } else if (tool_opt(argc, argv, &i, "--axis", &v)) {
            if (strcmp(v, "axial") == 0)
                plane = 1;
            else if (strcmp(v, "coronal") == 0)
                plane = 2;
            else if (strcmp(v, "sagittal") == 0)
                plane = 3;
            else if (strlen(v) != 1 || strchr("xyz", v[0]) == NULL)
                tool_usage_error("--axis", "expected x, y, z, axial, coronal or sagittal, not \"%s\"", v);
            else
                axis = v[0] - 'x';
            if (plane)
                axis = 3; /* chosen from the file's directions */
        } else if (strcmp(argv[i], "--native-pixels") == 0) {
            native = 1;
        } else if (strcmp(argv[i], "--declared-window") == 0) {
            declared = 1;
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
    if (declared && (have_w || have_l))
        tool_usage_error("--declared-window", "takes the place of --window and --level");

    if (tool_dcv_open(&in, in_path) != 0)
        return TOOL_EXIT_FAIL;
    if ((err = dctvol_decoder_open(&dec, &in.src, &tool_dcv_limits)) != 0 ||
        (err = dctvol_decoder_info(&dec, &h)) != 0) {
        tool_error_code(in_path, err);
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    if (plane) {
        /* the plane's normal and the image's right and down, in LPS */
        static const double normal[4][3] = {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}, {1, 0, 0}};
        static const double right[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0}};
        static const double down[4][3] = {{0, 0, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, -1}};
        dctvol_geometry geo;
        int b;
        if ((err = dctvol_decoder_geometry(&dec, &geo)) != 0) {
            tool_error_code(in_path, err);
            tool_dcv_close(&in);
            return TOOL_EXIT_FAIL;
        }
        if (h.format_minor == 0 || geo.space == DCTVOL_SPACE_NONE) {
            tool_error(in_path, "--axis axial, coronal and sagittal need a file with a patient space (LPS or RAS; "
                                "dctvol-compress --space, or a NRRD, NIfTI or MetaImage input); use x, y or z");
            tool_dcv_close(&in);
            return TOOL_EXIT_FAIL;
        }
        col_axis = row_axis = -1;
        col_flip = row_flip = 0;
        for (b = 0; b < 3; b++) {
            double d[3], dn, dr, dd;
            d[0] = geo.space == DCTVOL_SPACE_RAS ? -geo.direction[b][0] : geo.direction[b][0];
            d[1] = geo.space == DCTVOL_SPACE_RAS ? -geo.direction[b][1] : geo.direction[b][1];
            d[2] = geo.direction[b][2];
            dn = d[0] * normal[plane][0] + d[1] * normal[plane][1] + d[2] * normal[plane][2];
            dr = d[0] * right[plane][0] + d[1] * right[plane][1] + d[2] * right[plane][2];
            dd = d[0] * down[plane][0] + d[1] * down[plane][1] + d[2] * down[plane][2];
            if (fabs(dn) > 0.99)
                axis = b;
            else if (fabs(dr) > 0.99) {
                col_axis = b;
                col_flip = dr < 0;
            } else if (fabs(dd) > 0.99) {
                row_axis = b;
                row_flip = dd < 0;
            }
        }
        if (axis > 2 || col_axis < 0 || row_axis < 0) {
            tool_error(in_path, "the storage axes are oblique to the patient's (within 8 degrees needed): "
                                "slices along storage axes only (--axis x, y or z)");
            tool_dcv_close(&in);
            return TOOL_EXIT_FAIL;
        }
    } else {
        /* the renderer's camera looking along +axis: z -> x right, y down; y -> x right, z up;
         * x -> -y right, z up */
        col_axis = axis == 0 ? 1 : 0;
        row_axis = axis == 2 ? 1 : 2;
        col_flip = axis == 0;
        row_flip = axis != 2;
    }
    if ((uint32_t)index >= h.dims[axis]) {
        tool_error(in_path, "--index %ld is outside 0..%lu of axis %c", index,
                   (unsigned long)h.dims[axis] - 1, (int)('x' + axis));
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    /* Image axes: u across (columns), v down (rows); sd the slice's volume
     * (the level's with --reduce) */
    ua = axis == 0 ? 1 : 0;
    va = axis == 2 ? 1 : 2;
    for (g = 0; g < 3; g++)
        sd[g] = lod ? dctvol_level_dim(h.dims[g], lod) : h.dims[g];
    wimg = sd[ua];
    himg = sd[va];
    if ((uint64_t)wimg * himg > SIZE_MAX / sizeof(int32_t) ||
        (img = (uint8_t *)malloc((size_t)wimg * himg)) == NULL ||
        (val = (int32_t *)calloc((size_t)wimg * himg, sizeof(int32_t))) == NULL) {
        free(img);
        tool_error(in_path, "out of memory for a %lux%lu image", (unsigned long)wimg,
                   (unsigned long)himg);
        tool_dcv_close(&in);
        return TOOL_EXIT_FAIL;
    }
    if (lod) {
        /* the level's cells of the plane through cell index >> lod */
        const uint32_t cell = (uint32_t)index >> lod;
        for (p[2] = 0; p[2] < h.mb_count[2]; p[2]++)
            for (p[1] = 0; p[1] < h.mb_count[1]; p[1]++)
                for (p[0] = 0; p[0] < h.mb_count[0]; p[0]++) {
                    uint32_t clo[3], chi[3], n[3], a;
                    int none = 0;
                    for (a = 0; a < 3; a++) {
                        dctvol_part_level_owned(h.dims[a], p[a], dctvol_info_overlap(&h), lod, &clo[a], &chi[a]);
                        if (a == (uint32_t)axis && clo[a] <= cell && cell <= chi[a])
                            clo[a] = chi[a] = cell;
                        else if (a == (uint32_t)axis)
                            none = 1;
                        none |= clo[a] > chi[a];
                        n[a] = chi[a] - clo[a] + 1;
                    }
                    if (none)
                        continue;
                    mb = dctvol_mb_index(&dec, p[0], p[1], p[2]);
                    if (chi[ua] >= wimg || chi[va] >= himg) {
                        tool_error(in_path, "macro-block %lu: inconsistent geometry", (unsigned long)mb);
                        goto fail;
                    }
                    if ((err = dctvol_decode_mb_level(&dec, mb, lod, clo, n, mbuf, sizeof mbuf)) != 0) {
                        tool_error_decoder(in_path, &dec, err, mb);
                        goto fail;
                    }
                    for (w = clo[va]; w <= chi[va]; w++)
                        for (u = clo[ua]; u <= chi[ua]; u++) {
                            uint32_t l[3];
                            l[axis] = 0;
                            l[ua] = u - clo[ua];
                            l[va] = w - clo[va];
                            val[(size_t)w * wimg + u] = voxel(mbuf, h.type, ((size_t)l[2] * n[1] + l[1]) * n[0] + l[0]);
                        }
                }
        goto have_values;
    }
    dctvol_part_owner(h.dims[axis], (uint32_t)index, dctvol_info_overlap(&h), &g, &r);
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
                        l[axis] = (uint32_t)index - m.origin[axis];
                        l[ua] = u - m.origin[ua];
                        l[va] = w - m.origin[va];
                        val[(size_t)w * wimg + u] =
                            voxel(mbuf, h.type, ((size_t)l[2] * DCTVOL_MB + l[1]) * DCTVOL_MB + l[0]);
                    }
            }
have_values:
    if (!declared && (!have_w || !have_l)) {
        double plo, phi;
        if (slice_percentiles(val, (size_t)wimg * himg, h.vmin, h.vmax, &plo, &phi) != 0) {
            tool_error(in_path, "out of memory for the slice's histogram");
            goto fail;
        }
        if (!have_w)
            window = phi > plo ? phi - plo : 1;
        if (!have_l)
            level = (plo + phi) / 2;
    } else if (declared) {
        window = (double)h.vmax - h.vmin;
        level = ((double)h.vmax + h.vmin) / 2;
    }
    lo = level - window / 2;
    scale = 255.0 / window;
    {
        size_t k, n = (size_t)wimg * himg;
        for (k = 0; k < n; k++) {
            const double t = (val[k] - lo) * scale + 0.5;
            img[k] = (uint8_t)(t <= 0 ? 0 : t >= 255 ? 255 : (int)t);
        }
    }
    free(val);
    val = NULL;

    {
        /* the picture: the storage slice (u = ua across, v = va down) turned and
         * flipped to the orientation, then made square by the spacing */
        const double sc = h.spacing[col_axis], sr = h.spacing[row_axis], smin = sc < sr ? sc : sr;
        const uint32_t nc = sd[col_axis], nr = sd[row_axis];
        const uint32_t oc = native || nc < 2 ? nc : (uint32_t)floor((nc - 1) * sc / smin + 0.5) + 1;
        const uint32_t orr = native || nr < 2 ? nr : (uint32_t)floor((nr - 1) * sr / smin + 0.5) + 1;
        uint8_t *pic;
        uint32_t x, y;
        if ((uint64_t)oc * orr > ((uint64_t)1 << 31) || (pic = (uint8_t *)malloc((size_t)oc * orr)) == NULL) {
            tool_error(in_path, "out of memory for a %lux%lu image", (unsigned long)oc, (unsigned long)orr);
            goto fail;
        }
        for (y = 0; y < orr; y++)
            for (x = 0; x < oc; x++) {
                /* the position along each in-plane axis, in voxels of that axis */
                const double fc = oc > 1 ? (double)x * (nc - 1) / (oc - 1) : 0;
                const double fr = orr > 1 ? (double)y * (nr - 1) / (orr - 1) : 0;
                const uint32_t c0 = (uint32_t)fc, r0 = (uint32_t)fr;
                const uint32_t c1 = c0 + 1 < nc ? c0 + 1 : c0, r1 = r0 + 1 < nr ? r0 + 1 : r0;
                const double tc = fc - c0, tr = fr - r0;
                double acc = 0;
                unsigned q;
                for (q = 0; q < 4; q++) {
                    uint32_t cc = q & 1 ? c1 : c0, rr = q & 2 ? r1 : r0, st[3];
                    const double wgt = (q & 1 ? tc : 1 - tc) * (q & 2 ? tr : 1 - tr);
                    if (wgt == 0)
                        continue;
                    st[col_axis] = col_flip ? nc - 1 - cc : cc;
                    st[row_axis] = row_flip ? nr - 1 - rr : rr;
                    st[axis] = 0;
                    acc += wgt * img[(size_t)st[va] * wimg + st[ua]];
                }
                pic[(size_t)y * oc + x] = (uint8_t)(acc + 0.5 > 255 ? 255 : acc + 0.5);
            }
        free(img);
        img = pic;
        wimg = oc;
        himg = orr;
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
    free(val);
    free(img);
    tool_dcv_close(&in);
    return TOOL_EXIT_FAIL;
}
